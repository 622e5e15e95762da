"""Disc speeds in rpm wherever the command line reads a speed (``--speed 600rpm``, ``--range
10rpm:1000rpm``, ``--speeds``, ``NAME=speed`` ranges), as angles accept ``deg``.

Reference: the conversion typed here, 1 rpm = 2 pi / 60 rad/s (one revolution, 2 pi rad, per
60 s), applied by hand to give the same command in rad/s; both runs must agree. Parameter
files and ``--set`` hold no speed (a speed is an argument of each command, not a parameter of
the model), so there is nothing to convert there.
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from brakectl.cli import main
from brakectl.cli.study import speeds_arg
from brakectl.models.family import SPEED_LIMITS
from brakectl.models.paramfile import parse_speed

RPM = 2 * math.pi / 60
"""rad/s per rpm, by hand."""


def _json(capsys, argv) -> dict:
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 0, err
    return json.loads(out)


def _rad_s(rpm: float) -> str:
    """``rpm`` in rad/s as typed on the command line (repr: every digit, so that both runs
    get the same float and their results agree exactly)."""
    return repr(rpm * RPM)


@pytest.mark.parametrize(("text", "expected"), [
    ("60rpm", 2 * math.pi), ("600 rpm", 20 * math.pi), ("1.5e3RPM", 50 * math.pi),
    ("12.5", 12.5), ("12.5 rad/s", 12.5), (" 3rad/s ", 3.0), (7, 7.0),
])
def test_parse_speed(text, expected):
    assert parse_speed(text) == pytest.approx(expected, rel=1e-15)


@pytest.mark.parametrize("text", ["600rps", "600 r/min", "rpm", "6 0rpm", "60 deg", "", True])
def test_parse_speed_refuses_other_units(text):
    with pytest.raises(ValueError, match=re.escape(repr(text))) as info:
        parse_speed(text, "--speed")
    assert "\n" not in str(info.value) and "rpm" in str(info.value)


def test_poles_at_600_rpm_are_the_poles_at_20_pi_rad_s(capsys):
    a = _json(capsys, ["poles", "--speed", "600rpm", "--json"])
    b = _json(capsys, ["poles", "--speed", _rad_s(600), "--json"])
    assert a["speed"] == pytest.approx(20 * math.pi, rel=1e-15)
    za = np.array([p["re"] + 1j * p["im"] for p in a["poles"]])
    zb = np.array([p["re"] + 1j * p["im"] for p in b["poles"]])
    np.testing.assert_allclose(za, zb, rtol=0)


def test_critical_speed_range_in_rpm_is_the_run_in_rad_s(capsys):
    a = _json(capsys, ["critical-speed", "--range", "10rpm:1000rpm", "--json"])
    b = _json(capsys, ["critical-speed", "--range", f"{_rad_s(10)}:{_rad_s(1000)}", "--json"])
    np.testing.assert_allclose(a["speed_range"], [10 * RPM, 1000 * RPM], rtol=0)
    sa = [c["speed"] for c in a["crossings"]]
    sb = [c["speed"] for c in b["crossings"]]
    assert sa and len(sa) == len(sb)
    np.testing.assert_allclose(sa, sb, rtol=0)
    assert [c["direction"] for c in a["crossings"]] == [c["direction"] for c in b["crossings"]]


def test_mixed_units_in_one_range(capsys):
    a = _json(capsys, ["critical-speed", "--range", "1:1000rpm", "--json"])
    np.testing.assert_allclose(a["speed_range"], [1.0, 1000 * RPM], rtol=0)


def test_critical_value_over_speed_in_rpm(capsys):
    a = _json(capsys, ["critical-value", "--vary", "speed=60rpm:3000rpm", "--json"])
    b = _json(capsys, ["critical-value", "--vary", f"speed={_rad_s(60)}:{_rad_s(3000)}",
                       "--json"])
    np.testing.assert_allclose(a["value_range"], [60 * RPM, 3000 * RPM], rtol=0)
    assert a["crossings"] and len(a["crossings"]) == len(b["crossings"])
    np.testing.assert_allclose([c["value"] for c in a["crossings"]],
                               [c["value"] for c in b["crossings"]], rtol=0)


def test_mac_and_modes_at_speeds_in_rpm(capsys):
    a = _json(capsys, ["mac", "--speeds", "600rpm,1200rpm", "--json"])
    b = _json(capsys, ["mac", "--speeds", f"{_rad_s(600)},{_rad_s(1200)}", "--json"])
    np.testing.assert_allclose(a["mac"], b["mac"], rtol=0, atol=0)
    a = _json(capsys, ["modes", "--speed", "900rpm", "--json"])
    b = _json(capsys, ["modes", "--speed", _rad_s(900), "--json"])
    assert a["speed"] == pytest.approx(30 * math.pi, rel=1e-15)
    np.testing.assert_allclose([m["frequency_hz"] for m in a["modes"]],
                               [m["frequency_hz"] for m in b["modes"]], rtol=0)


def test_study_speeds_in_rpm():
    np.testing.assert_allclose(speeds_arg("60rpm:600rpm:4"),
                               np.linspace(2 * math.pi, 20 * math.pi, 4), rtol=1e-15)


def test_rpm_is_checked_against_the_speed_limits_in_rad_s(capsys):
    hi = SPEED_LIMITS[1]
    code = main(["poles", "--speed", f"{hi / RPM * 1.01}rpm"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "outside" in err


@pytest.mark.parametrize(("argv", "bad"), [
    (["poles", "--speed", "600rps"], "600rps"),
    (["floquet", "--speed", "10 rad"], "10 rad"),
    (["simulate", "--speed", "10hz", "--duration", "0.01", "--out", "-"], "10hz"),
    (["critical-speed", "--range", "10rpm:1000rps"], "1000rps"),
    (["boundary", "--vary", "k=1e6:1e7:3", "--range", "1:1krpm"], "1krpm"),
    (["study", "--scatter", "s.toml", "--out", "s.nc", "--speeds", "1rpm:10rps:3"], "10rps"),
    (["mac", "--speeds", "600rpm,1200rmp"], "1200rmp"),
    (["critical-value", "--vary", "speed=1rpm:10hz"], "10hz"),
    (["chart", "--x", "speed=1rpm:2rps", "--y", "mu=0:1"], "2rps"),
])
def test_bad_speed_unit_is_one_line_naming_the_value(argv, bad, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("brakectl: error: ")
    assert bad in err
