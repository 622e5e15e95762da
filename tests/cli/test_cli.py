"""The ``brakectl`` command line, in process (``main(argv)``) and as the installed script.

Poles printed by the CLI are checked against the roots of the characteristic quartic of
the spec's matrices (``conftest``), never against the package's own functions.
"""

from __future__ import annotations

import importlib.metadata
import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from brakectl.cli import main


def _no_constants(name):
    raise AssertionError(f"JSON output contains {name}")


def _run(capsys, argv):
    rc = main(argv)
    out, err = capsys.readouterr()
    return rc, out, err


def _json_poles(out: str) -> tuple[dict, np.ndarray]:
    """The single JSON object on stdout, and its poles as a complex array."""
    assert out.endswith("\n") and out.count("\n") == 1, out  # one line, one object
    obj = json.loads(out, parse_constant=_no_constants)
    assert isinstance(obj, dict)
    assert set(obj) == {"speed", "poles"}
    assert all(set(p) == {"re", "im"} for p in obj["poles"])
    assert all(isinstance(p["re"], float) and isinstance(p["im"], float) for p in obj["poles"])
    return obj, np.array([complex(p["re"], p["im"]) for p in obj["poles"]])


# -- poles --json ---------------------------------------------------------------------


def test_poles_json(capsys, spec):
    rc, out, err = _run(capsys, ["poles", "--speed", "5", "--json"])
    assert (rc, err) == (0, "")
    obj, poles = _json_poles(out)
    assert obj["speed"] == 5.0 and isinstance(obj["speed"], float)
    assert len(poles) == 4
    spec.assert_same_poles(poles, spec.roots(spec.TABLE1, 5.0), rtol=1e-11)
    assert '"speed": 5.0' in out


@pytest.mark.parametrize(
    ("alpha_arg", "alpha"),
    [("30deg", math.pi / 6), ("30 deg", math.pi / 6), ("90deg", math.pi / 2),
     ("1.0471975511965976", math.pi / 3)],
    ids=["30deg", "30-space-deg", "90deg", "radians"],
)
def test_poles_json_alpha(capsys, spec, alpha_arg, alpha):
    rc, out, err = _run(capsys, ["poles", "--speed", "4", "--alpha", alpha_arg, "--json"])
    assert (rc, err) == (0, "")
    _, poles = _json_poles(out)
    spec.assert_same_poles(poles, spec.roots(dict(spec.TABLE1, alpha=alpha), 4.0), rtol=1e-11)
    if alpha != math.pi / 6:  # the option really changes the model
        assert spec.set_distance(poles, spec.roots(spec.TABLE1, 4.0)) > 1.0


def test_poles_json_from_params_file(capsys, spec, write_toml):
    path = write_toml('model = "four_contact"\n[brake]\nmu = 0.45\nalpha = "45 deg"\nd = 7.5\n')
    rc, out, err = _run(capsys, ["poles", "--params", str(path), "--speed", "3.5", "--json"])
    assert (rc, err) == (0, "")
    obj, poles = _json_poles(out)
    assert obj["speed"] == 3.5
    values = dict(spec.TABLE1, mu=0.45, alpha=math.pi / 4, d=7.5)
    spec.assert_same_poles(poles, spec.roots(values, 3.5), rtol=1e-11)


def test_alpha_option_overrides_file(capsys, spec, write_toml):
    path = write_toml('[brake]\nalpha = "45 deg"\n')
    rc, out, _ = _run(capsys, ["poles", "--params", str(path), "--alpha", "60deg",
                               "--speed", "2", "--json"])
    assert rc == 0
    _, poles = _json_poles(out)
    spec.assert_same_poles(poles, spec.roots(dict(spec.TABLE1, alpha=math.pi / 3), 2.0),
                           rtol=1e-11)


def test_poles_json_two_contact_preset(capsys, spec):
    rc, out, _ = _run(capsys, ["poles", "--preset", "two_contact", "--speed", "30", "--json"])
    assert rc == 0
    _, poles = _json_poles(out)
    roots = spec.roots(spec.TABLE1, 30.0, "two_contact")
    spec.assert_same_poles(poles, roots, rtol=1e-11)
    assert np.sum(poles.real > 0) == np.sum(roots.real > 0) == 2


# -- the human-readable table -----------------------------------------------------------


@pytest.mark.parametrize(("speed", "unstable"), [(5.0, 0), (10.0, 2)], ids=["stable", "unstable"])
def test_poles_table(capsys, spec, speed, unstable):
    rc, out, err = _run(capsys, ["poles", "--speed", f"{speed:g}"])
    assert (rc, err) == (0, "")
    lines = out.strip().splitlines()
    assert "four-contact" in lines[0] and f"{speed:g} rad/s" in lines[0]
    header = lines[1]
    for word in ("growth rate (1/s)", "Im (rad/s)", "frequency (Hz)", "damping ratio"):
        assert word in header
    rows = np.array([[float(x) for x in line.split()] for line in lines[2:6]])
    assert rows.shape == (4, 4)
    poles = rows[:, 0] + 1j * rows[:, 1]
    roots = spec.roots(spec.TABLE1, speed)
    # printed to 6 significant digits (growth rate) and 8 (Im): at most 5e-6 of each off
    spec.assert_same_poles(poles, roots, rtol=5e-6)
    np.testing.assert_allclose(rows[:, 2], rows[:, 1] / (2 * np.pi), rtol=1e-7)
    np.testing.assert_allclose(rows[:, 3], -poles.real / np.abs(poles), rtol=5e-4)  # 4 digits
    assert lines[6:] == (["stable"] if unstable == 0
                         else [f"unstable: {unstable} poles with growth rate > 0"])
    assert np.sum(roots.real > 0) == unstable


# -- help and version -------------------------------------------------------------------


def test_help(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    out, err = capsys.readouterr()
    assert "usage: brakectl" in out and "poles" in out and err == ""


def test_poles_help(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["poles", "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for option in ("--speed", "--params", "--preset", "--alpha", "--json"):
        assert option in out


def test_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert out.strip() == f"brakectl {importlib.metadata.version('brakectl')}"


def test_no_command_prints_usage(capsys):
    rc, out, _ = _run(capsys, [])
    assert rc == 2
    assert "usage: brakectl" in out


# -- bad input: status 2, one line on stderr, no traceback ------------------------------------

BAD = {
    # id: (parameter file text or None, argv after "poles", text the message must contain)
    "missing-file": (None, ["--params", "{missing}", "--speed", "5"], "does not exist"),
    "bad-toml": ("[brake\nmu = 0.3\n", ["--params", "{file}", "--speed", "5"], "TOML"),
    "unknown-top-key": ("colour = 1\n", ["--params", "{file}", "--speed", "5"], "'colour'"),
    "unknown-brake-key": ("[brake]\nkt = 1\n", ["--params", "{file}", "--speed", "5"], "'kt'"),
    "invalid-value": ("[brake]\nmu = 5\n", ["--params", "{file}", "--speed", "5"], "brake.mu"),
    "wrong-type": ('[brake]\nk = "stiff"\n', ["--params", "{file}", "--speed", "5"], "brake.k"),
    "bad-alpha-in-file": ('[brake]\nalpha = "30 furlongs"\n', ["--params", "{file}", "--speed",
                                                               "5"], "furlongs"),
    "speed-0": (None, ["--speed", "0"], "standstill"),
    "speed-negative": (None, ["--speed", "-5"], "> 0"),
    "speed-nan": (None, ["--speed", "nan"], "finite"),
    "speed-inf": (None, ["--speed", "inf"], "finite"),
    "speed-missing": (None, ["--json"], "--speed"),
    "speed-not-a-number": (None, ["--speed", "fast"], "'fast'"),
    "alpha-not-an-angle": (None, ["--speed", "5", "--alpha", "wide"], "alpha"),
    "alpha-out-of-range": (None, ["--speed", "5", "--alpha", "300deg"], "brake.alpha"),
    "unknown-preset": (None, ["--speed", "5", "--preset", "wet_road"], "wet_road"),
    "params-and-preset": ("", ["--params", "{file}", "--preset", "paper", "--speed", "5"],
                          "not allowed"),
    "unknown-option": (None, ["--speed", "5", "--bogus"], "--bogus"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_input_exits_2_with_one_line(capsys, tmp_path, case):
    text, args, needle = BAD[case]
    file = tmp_path / "p.toml"
    if text is not None:
        file.write_text(text, encoding="utf-8")
    argv = ["poles"] + [a.format(file=file, missing=tmp_path / "missing.toml") for a in args]
    rc, out, err = _run(capsys, argv)
    assert rc == 2
    assert out == ""
    assert err.endswith("\n") and err.count("\n") == 1, err
    assert "Traceback" not in err
    assert needle in err, err
    if "{missing}" in args:
        assert str(tmp_path / "missing.toml") in err


def test_unknown_command(capsys):
    rc, out, err = _run(capsys, ["frobnicate"])
    assert rc == 2 and out == ""
    assert err.count("\n") == 1 and "frobnicate" in err


# -- the installed console script --------------------------------------------------------


def _script() -> str:
    candidate = Path(sys.executable).parent / "brakectl"
    found = str(candidate) if candidate.exists() else shutil.which("brakectl")
    if found is None:
        pytest.fail("the brakectl console script is not installed next to the interpreter")
    return found


def test_console_script_json(spec):
    proc = subprocess.run([_script(), "poles", "--speed", "5", "--json"],
                          capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    obj, poles = _json_poles(proc.stdout)
    assert obj["speed"] == 5.0
    spec.assert_same_poles(poles, spec.roots(spec.TABLE1, 5.0), rtol=1e-11)


def test_console_script_bad_input(tmp_path):
    missing = tmp_path / "missing.toml"
    proc = subprocess.run([_script(), "poles", "--params", str(missing), "--speed", "5"],
                          capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert proc.stderr.count("\n") == 1 and str(missing) in proc.stderr
    assert "Traceback" not in proc.stderr


# From the outside review of issue 8 (formerly tests/test_review_issue8.py):
def test_simulate_out_dash_writes_the_csv_to_stdout(capsys, tmp_path, monkeypatch):
    # '-' is stdout, as for most command-line tools; it created a file named '-' before.
    # Reference: the CSV that --out FILE writes for the same run (a deterministic
    # fixed-step integration)
    from brakectl.cli import main

    monkeypatch.chdir(tmp_path)
    argv = ["simulate", "--speed", "12", "--duration", "0.002"]
    assert main([*argv, "--out", "-"]) == 0
    out, err = capsys.readouterr()
    assert main([*argv, "--out", "file.csv"]) == 0
    capsys.readouterr()
    assert out == (tmp_path / "file.csv").read_text()
    assert out.startswith("time_s,y1_m,y2_m,")
    assert len(out.splitlines()) == 41 + 1  # 0..2 ms at 20 kHz
    assert err == "wrote stdout (41 samples, 0.002 s)\n"
    assert not (tmp_path / "-").exists()
