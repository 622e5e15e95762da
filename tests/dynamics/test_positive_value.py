"""The one check of a time response's positive settings (brakectl/dynamics/positive.py).

The coupled simulation, a model file's response (cvodes) and the linear time response each
had their own copy, with three different messages for the same bad value (tidy19, item 1).
The reference here is the rule itself, written out: a finite number > 0 passes as that float;
anything else is one line that names the setting, the value as given and its unit, and every
simulator says the same words for the same value.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import brakectl
from brakectl.dynamics.positive import positive_value

MODEL = str(Path(__file__).resolve().parents[2] / "examples" / "my_brake.toml")
"""A 4-DOF model file (examples/README.md): simulated by cvodes, or exactly by time_response."""

BAD = [0, 0.0, -1.0, math.nan, math.inf, -math.inf, "abc", None, "1e400"]


@pytest.mark.parametrize("value", [0.5, "0.5", 1e-300, 7, 1e300])
def test_a_finite_positive_number_passes_as_its_float(value):
    got = positive_value(value, "duration", "s")
    assert type(got) is float and got == float(value)


@pytest.mark.parametrize("value", BAD, ids=repr)
def test_anything_else_is_one_line_naming_the_setting_the_value_and_the_unit(value):
    with pytest.raises(ValueError) as err:
        positive_value(value, "sample_rate", "Hz")
    text = str(err.value)
    assert "\n" not in text and text.startswith("sample_rate")
    assert repr(value) in text and "(Hz)" in text


@pytest.mark.parametrize("value, shown", [(np.float64(0.0), "0.0"), (np.int64(-3), "-3"),
                                          (np.float32("nan"), "nan")], ids=repr)
def test_a_numpy_scalar_is_shown_as_its_number(value, shown):
    # np.linspace(...)[0] is np.float64: its repr "np.float64(0.0)" is not what a user typed
    with pytest.raises(ValueError) as err:
        positive_value(value, "duration", "s")
    assert str(err.value) == f"duration = {shown} must be a finite number > 0 (s)"


def _message(call) -> str:
    with pytest.raises(ValueError) as err:
        call()
    return str(err.value)


@pytest.mark.parametrize("value", BAD, ids=repr)
def test_every_simulator_says_the_same_about_the_same_duration(paper, value):
    model = brakectl.load_model(MODEL)
    expected = _message(lambda: positive_value(value, "duration", "s"))
    calls = {
        "coupled simulate": lambda: brakectl.simulate(paper, 4.0, value),
        "model file simulate (cvodes)": lambda: brakectl.simulate(model, 40.0, value,
                                                                   x0=[1e-6, 0, 0, 0]),
        "time_response": lambda: brakectl.time_response(model, 40.0, value, x0={"q1": 1e-6}),
    }
    got = {name: _message(call) for name, call in calls.items()}
    assert got == dict.fromkeys(calls, expected)


@pytest.mark.parametrize("value", [0.0, -5.0, math.nan], ids=repr)
def test_every_simulator_says_the_same_about_the_same_sample_rate(paper, value):
    model = brakectl.load_model(MODEL)
    expected = _message(lambda: positive_value(value, "sample_rate", "Hz"))
    got = {_message(lambda: brakectl.simulate(paper, 4.0, 0.01, sample_rate=value)),
           _message(lambda: brakectl.simulate(model, 40.0, 0.01, x0=[1e-6, 0, 0, 0],
                                              sample_rate=value)),
           _message(lambda: brakectl.time_response(model, 40.0, 0.01, x0={"q1": 1e-6},
                                                   sample_rate=value))}
    assert got == {expected}


def test_the_check_and_the_linear_response_load_no_casadi():
    # a fresh interpreter's sys.modules: checking a number must not pay for CasADi (the
    # coupled simulation imports it at module level, which is why the check is not there)
    code = ("import sys, json, brakectl.dynamics.positive, brakectl.feedback.response\n"
            "print(json.dumps(sorted(sys.modules)))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, check=True)
    modules = json.loads(proc.stdout)
    assert "brakectl.dynamics.positive" in modules
    assert not [m for m in modules if m.split(".")[0] == "casadi"]
