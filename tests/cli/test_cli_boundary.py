"""``brakectl critical-speed`` and ``brakectl boundary`` on the command line.

Printed crossings are checked against the exact reference (real roots of the Hurwitz
numerator polynomial, mpmath at 50 digits, from the spec's matrices); every bad input
must end with status 2 and one line on stderr, before any computation.
"""

from __future__ import annotations

import csv
import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from reference_crossings import reference_crossings

import brakectl.stability.boundary
from brakectl.cli import main
from brakectl.stability.critical_speed import CertificationError

RANGE = (0.01, 1e4)
RTOL = 3e-13  # largest error measured: 1.2e-13 (alpha sweep); the issue asked for 1e-10


def _run(capsys, argv):
    rc = main(argv)
    out, err = capsys.readouterr()
    return rc, out, err


def _one_json(out: str) -> dict:
    """Exactly one JSON object on one line of stdout (no NaN/Infinity constants)."""
    assert out.endswith("\n") and out.count("\n") == 1, out

    def bad_constant(name):
        raise AssertionError(f"JSON output contains {name}")

    obj = json.loads(out, parse_constant=bad_constant)
    assert isinstance(obj, dict)
    return obj


def assert_crossings(listed, values, model="four_contact", lo=RANGE[0], hi=RANGE[1]):
    """``[{speed, direction, frequency_hz}, ...]`` equals the reference in ``[lo, hi]``."""
    ref = reference_crossings(values, model, lo, hi)
    assert len(listed) == len(ref), (listed, [(c.speed, c.direction) for c in ref])
    for c, e in zip(listed, ref, strict=True):
        assert {"speed", "direction", "frequency_hz"} <= set(c)
        assert abs(c["speed"] - e.speed) <= RTOL * e.speed, (c["speed"], e.speed)
        assert c["direction"] == e.direction
        assert c["frequency_hz"] == pytest.approx(e.frequency_hz, rel=RTOL)
    return ref


@pytest.fixture
def no_computation(monkeypatch):
    """Fail the test if the CLI starts a boundary computation."""

    def refuse(*args, **kwargs):
        raise AssertionError("the boundary was computed before the input was rejected")

    monkeypatch.setattr(brakectl.stability.boundary, "stability_boundary", refuse)


# -- critical-speed --json ------------------------------------------------------------------


def test_critical_speed_json_paper(capsys, spec):
    rc, out, err = _run(capsys, ["critical-speed", "--json"])
    assert rc == 0 and err == ""
    obj = _one_json(out)
    assert all(set(c) == {"speed", "direction", "frequency_hz", "poles"} for c in obj["crossings"])
    ref = assert_crossings(obj["crossings"], spec.TABLE1)
    assert round(ref[0].speed, 3) == 6.658


@pytest.mark.parametrize(("arg", "alpha"), [("45deg", math.pi / 4), ("90 deg", math.pi / 2),
                                            ("0.3", 0.3)])
def test_critical_speed_json_alpha(capsys, spec, arg, alpha):
    rc, out, err = _run(capsys, ["critical-speed", "--alpha", arg, "--json"])
    assert rc == 0 and err == ""
    assert_crossings(_one_json(out)["crossings"], dict(spec.TABLE1, alpha=alpha))


def test_critical_speed_json_range(capsys, spec):
    rc, out, _ = _run(capsys, ["critical-speed", "--range", "0.01:1e4", "--json"])
    assert rc == 0
    obj = _one_json(out)
    assert obj["speed_range"] == [0.01, 1e4]
    assert_crossings(obj["crossings"], spec.TABLE1)


@pytest.mark.parametrize(("rng", "state"), [("0.01:6", "stable"), ("7:1e4", "unstable")])
def test_critical_speed_json_none_in_range(capsys, spec, rng, state):
    rc, out, _ = _run(capsys, ["critical-speed", "--range", rng, "--json"])
    assert rc == 0
    obj = _one_json(out)
    lo, hi = (float(x) for x in rng.split(":"))
    assert reference_crossings(spec.TABLE1, "four_contact", lo, hi) == []
    assert obj["crossings"] == []
    assert obj["summary"].endswith(f"{state} throughout the range")


def test_critical_speed_json_two_crossings_from_params_file(capsys, spec, write_toml):
    """k = 3e5: the reference has a destabilising and a re-stabilising crossing."""
    path = write_toml('model = "four_contact"\n[brake]\nk = 3.0e5\n')
    rc, out, _ = _run(capsys, ["critical-speed", "--params", str(path), "--json"])
    assert rc == 0
    ref = assert_crossings(_one_json(out)["crossings"], dict(spec.TABLE1, k=3.0e5))
    assert [c.direction for c in ref] == ["destabilising", "stabilising"]


def test_critical_speed_json_two_contact_file(capsys, spec, write_toml):
    path = write_toml('model = "two_contact"\n[brake]\nmu = 0.55\nd_t = 0.4\nN0 = 5000\n')
    rc, out, _ = _run(capsys, ["critical-speed", "--params", str(path), "--json"])
    assert rc == 0
    assert_crossings(_one_json(out)["crossings"],
                     dict(spec.TABLE1, mu=0.55, d_t=0.4, N0=5000.0), "two_contact")


def test_critical_speed_table(capsys, spec):
    rc, out, err = _run(capsys, ["critical-speed"])
    assert rc == 0 and err == ""
    ref = reference_crossings(spec.TABLE1, "four_contact", *RANGE)
    rows = [line.split() for line in out.splitlines() if line.split()[:1]
            and line.split()[0][0].isdigit()]
    assert len(rows) == len(ref)
    for row, e in zip(rows, ref, strict=True):
        assert float(row[0]) == pytest.approx(e.speed, rel=1e-11)  # printed with 12 digits
        assert row[1] == e.direction


# -- boundary --json / --csv ---------------------------------------------------------------

K_VALUES = np.geomspace(1e5, 1e8, 10)
ALPHAS = (math.pi / 6, math.pi / 4)


def test_boundary_json_two_alphas(capsys, spec):
    rc, out, err = _run(capsys, ["boundary", "--vary", "k=1e5:1e8:10", "--log",
                                 "--alpha", "30deg,45deg", "--json"])
    assert rc == 0 and err == ""  # no progress bar when not on a terminal
    obj = _one_json(out)
    assert obj["name"] == "k"
    assert len(obj["boundaries"]) == 2
    for boundary, alpha in zip(obj["boundaries"], ALPHAS, strict=True):
        assert boundary["alpha"] == pytest.approx(alpha, rel=1e-15)
        values = [p["value"] for p in boundary["points"]]
        np.testing.assert_allclose(values, K_VALUES, rtol=1e-14)
        none = 0
        for p in boundary["points"]:
            point = dict(spec.TABLE1, k=p["value"], alpha=alpha)
            ref = assert_crossings(p["crossings"], point)
            if not ref:
                none += 1
                assert p["summary"].startswith("no crossing in")
                assert any(e.startswith(f"k = {p['value']:.6g}: no crossing")
                           for e in boundary["events"])
        assert none >= 1  # the sweep starts where no crossing is in range


def test_boundary_csv(capsys, spec, tmp_path):
    path = tmp_path / "k.csv"
    rc, out, err = _run(capsys, ["boundary", "--vary", "k=1e5:1e8:10", "--log",
                                 "--alpha", "30deg,45deg", "--csv", str(path)])
    assert rc == 0 and out.startswith("critical speed over k")  # the table, as modes --csv
    assert err == f"wrote {path}\n"
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["alpha_rad", "k_n_m", "branch", "speed_rad_s", "direction",
                       "frequency_hz", "status"]
    groups: dict[tuple[float, float], list[list[str]]] = {}
    for row in rows[1:]:
        assert len(row) == 7, row
        groups.setdefault((float(row[0]), float(row[1])), []).append(row)
    assert sorted({a for a, _ in groups}) == pytest.approx(sorted(ALPHAS), rel=1e-15)
    assert len(groups) == 2 * len(K_VALUES)
    empty = 0
    for (alpha, k), got in groups.items():
        ref = reference_crossings(dict(spec.TABLE1, k=k, alpha=alpha), "four_contact", *RANGE)
        if not ref:
            empty += 1
            assert len(got) == 1
            assert got[0][2:6] == ["", "", "", ""]
            assert got[0][6] == "no crossing in 0.01..10000 rad/s: stable throughout the range"
            continue
        assert len(got) == len(ref)
        for row, e in zip(got, ref, strict=True):
            assert abs(float(row[3]) - e.speed) <= RTOL * e.speed
            assert row[4] == e.direction and row[6] == "crossing"
            assert float(row[5]) == pytest.approx(e.frequency_hz, rel=RTOL)
    assert empty >= 1


MODEL = str(Path(__file__).resolve().parents[2] / "examples" / "my_brake.toml")

CSV_COMMANDS = {
    "boundary": ["boundary", "--vary", "k=1e6:1e7:3", "--range", "1:100"],
    "boundary-alphas": ["boundary", "--vary", "k=1e6:1e7:2", "--range", "1:100", "--alpha",
                        "30deg,45deg"],
    "modes": ["modes", "--model", MODEL, "--speed", "40"],
    "critical-value": ["critical-value", "--vary", "mu=0:1", "--speed", "20"],
}
"""Commands with ``--csv FILE``; REVIEW20 7: boundary --csv printed nothing, modes --csv the
table."""


@pytest.mark.parametrize("command", sorted(CSV_COMMANDS))
@pytest.mark.parametrize("json_flag", [[], ["--json"]], ids=["table", "json"])
def test_csv_changes_nothing_on_stdout(capsys, tmp_path, command, json_flag):
    # the reference is the same command without --csv: --csv FILE adds the file and one
    # "wrote FILE" line on stderr, and stdout is what it was (the table, or the JSON object)
    argv = [*CSV_COMMANDS[command], *json_flag]
    rc, plain, plain_err = _run(capsys, argv)
    assert rc == 0 and plain_err == ""
    path = tmp_path / "out.csv"
    rc, out, err = _run(capsys, [*argv, "--csv", str(path)])
    assert rc == 0
    assert out == plain
    assert err == f"wrote {path}\n"
    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    assert rows and rows[0]  # the file was written, with its header
    if json_flag:
        _one_json(out)


def test_boundary_json_over_alpha(capsys, spec):
    rc, out, _ = _run(capsys, ["boundary", "--vary", "alpha=10deg:90deg:5", "--json"])
    assert rc == 0
    (boundary,) = _one_json(out)["boundaries"]
    values = [p["value"] for p in boundary["points"]]
    np.testing.assert_allclose(values, np.radians([10, 30, 50, 70, 90]), rtol=1e-14)
    for p in boundary["points"]:
        assert_crossings(p["crossings"], dict(spec.TABLE1, alpha=p["value"]))


def test_boundary_table_notes_events(capsys):
    rc, out, err = _run(capsys, ["boundary", "--vary", "k=1e5:1e8:4", "--log"])
    assert rc == 0 and err == ""
    assert "note: k = 100000: no crossing in 0.01..10000 rad/s: stable throughout" in out
    assert "(destabilising) appears" in out


# -- bad input: status 2, one line, no traceback, nothing computed --------------------------

BAD = {
    # id: (file text or None, argv, text the message must contain)
    "missing-file": (None, ["critical-speed", "--params", "{missing}"], "does not exist"),
    "bad-toml": ("[brake\nk = 1\n", ["critical-speed", "--params", "{file}"], "TOML"),
    "unknown-key": ("[brake]\nstiffness = 1\n", ["critical-speed", "--params", "{file}"],
                    "'stiffness'"),
    "invalid-value": ("[brake]\nmu = -0.3\n", ["critical-speed", "--params", "{file}"],
                      "brake.mu"),
    "range-reversed": (None, ["critical-speed", "--range", "5:1"], "lo < hi"),
    "range-zero": (None, ["critical-speed", "--range", "0:1"], "standstill"),
    "range-text": (None, ["critical-speed", "--range", "abc"], "'abc'"),
    "range-three": (None, ["critical-speed", "--range", "1:2:3"], "LO:HI"),
    "range-inf": (None, ["critical-speed", "--range", "1:inf"], "finite"),
    "alpha-bad": (None, ["critical-speed", "--alpha", "wide"], "alpha"),
    "alpha-out-of-range": (None, ["critical-speed", "--alpha", "200deg"], "brake.alpha"),
    "boundary-missing-file": (None, ["boundary", "--params", "{missing}", "--vary",
                                     "k=1:2:3"], "does not exist"),
    "boundary-bad-toml": ("model = \n", ["boundary", "--params", "{file}", "--vary",
                                         "k=1:2:3"], "TOML"),
    "boundary-unknown-key": ("[gear]\nteeth = 3\n", ["boundary", "--params", "{file}",
                                                     "--vary", "k=1:2:3"], "'teeth'"),
    "boundary-invalid-value": ("[brake]\nk_t = 0\n", ["boundary", "--params", "{file}",
                                                      "--vary", "k=1:2:3"], "brake.k_t"),
    "vary-two-parts": (None, ["boundary", "--vary", "k=1:2"], "NAME=LO:HI:N"),
    "vary-no-name": (None, ["boundary", "--vary", "=1:2:3"], "NAME=LO:HI:N"),
    "vary-unknown-name": (None, ["boundary", "--vary", "foo=1:2:3"], "'foo'"),
    "vary-log-zero": (None, ["boundary", "--vary", "k=0:1:3", "--log"], "--log"),
    "vary-n-zero": (None, ["boundary", "--vary", "k=1:2:0"], "N must be"),
    "vary-n-text": (None, ["boundary", "--vary", "k=1:2:many"], "whole number"),
    "vary-not-numbers": (None, ["boundary", "--vary", "k=soft:hard:3"], "not numbers"),
    "vary-out-of-range": (None, ["boundary", "--vary", "mu=-1:1:3"], "brake.mu"),
    "vary-alpha-and-alpha": (None, ["boundary", "--vary", "alpha=10deg:90deg:3", "--alpha",
                                    "30deg"], "--alpha"),
    "boundary-range-reversed": (None, ["boundary", "--vary", "k=1e5:1e6:3", "--range", "5:1"],
                                "lo < hi"),
    "boundary-vary-missing": (None, ["boundary"], "--vary"),
    "csv-no-such-dir": (None, ["boundary", "--vary", "k=1e5:1e6:3", "--csv",
                               "{dir}/nope/out.csv"], "--csv"),
    "csv-is-a-dir": (None, ["boundary", "--vary", "k=1e5:1e6:3", "--csv", "{dir}"], "--csv"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_input_exits_2_with_one_line(capsys, tmp_path, no_computation, case):
    text, args, needle = BAD[case]
    file = tmp_path / "p.toml"
    if text is not None:
        file.write_text(text, encoding="utf-8")
    missing = tmp_path / "missing.toml"
    argv = [a.format(file=file, missing=missing, dir=tmp_path) for a in args]
    before = sorted(p.name for p in tmp_path.iterdir())
    rc, out, err = _run(capsys, argv)
    assert rc == 2
    assert out == ""
    assert err.endswith("\n") and err.count("\n") == 1, err
    assert "Traceback" not in err
    assert needle in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written
    if "{missing}" in args:
        assert str(missing) in err


def test_invalid_vary_with_csv_writes_nothing(capsys, tmp_path, no_computation):
    path = tmp_path / "out.csv"
    rc, _, err = _run(capsys, ["boundary", "--vary", "mu=-1:1:3", "--csv", str(path)])
    assert rc == 2 and "brake.mu" in err
    assert not path.exists()


def test_failed_computation_leaves_no_csv(capsys, tmp_path, monkeypatch):
    """An uncertified boundary: status 1, one line, and no empty or partial CSV left."""

    def uncertified(*args, **kwargs):
        raise CertificationError("could not solve and verify the crossing in 1..2 rad/s")

    monkeypatch.setattr(brakectl.stability.boundary, "stability_boundary", uncertified)
    path = tmp_path / "out.csv"
    rc, out, err = _run(capsys, ["boundary", "--vary", "k=1e5:1e6:3", "--csv", str(path)])
    assert rc == 1 and out == ""
    assert err.count("\n") == 1 and "uncertified" in err
    assert not path.exists()


def test_failed_computation_keeps_an_existing_csv(capsys, tmp_path, monkeypatch):
    def uncertified(*args, **kwargs):
        raise CertificationError("could not solve and verify the crossing in 1..2 rad/s")

    monkeypatch.setattr(brakectl.stability.boundary, "stability_boundary", uncertified)
    path = tmp_path / "out.csv"
    path.write_text("k,previous run\n", encoding="utf-8")
    rc, _, _ = _run(capsys, ["boundary", "--vary", "k=1e5:1e6:3", "--csv", str(path)])
    assert rc == 1
    assert path.read_text(encoding="utf-8") == "k,previous run\n"


# -- the installed console script ------------------------------------------------------------


def _script() -> str:
    candidate = Path(sys.executable).parent / "brakectl"
    found = str(candidate) if candidate.exists() else shutil.which("brakectl")
    if found is None:
        pytest.fail("the brakectl console script is not installed next to the interpreter")
    return found


def test_console_script_critical_speed_json(spec):
    proc = subprocess.run([_script(), "critical-speed", "--alpha", "45deg", "--range",
                           "0.01:1e4", "--json"],
                          capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    assert_crossings(_one_json(proc.stdout)["crossings"], dict(spec.TABLE1, alpha=math.pi / 4))


def test_console_script_bad_vary():
    proc = subprocess.run([_script(), "boundary", "--vary", "k=0:1:3", "--log"],
                          capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert proc.stderr.count("\n") == 1 and "--log" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_boundary_range_and_status_of_each_value(capsys, spec):
    """``boundary --range LO:HI``: at every value the crossings inside that range only, and
    ``status`` / the JSON summary say what the reference finds there (crossings, or
    stable or unstable throughout the range)."""
    from reference_crossings import unstable_count

    lo, hi = 7.0, 5e3  # above 6.65 (the critical speed at large k), below 1e4
    values = np.geomspace(1e5, 1e7, 9)
    rc, out, err = _run(capsys, ["boundary", "--vary", "k=1e5:1e7:9", "--log",
                                 "--range", f"{lo:g}:{hi:g}", "--json"])
    assert (rc, err) == (0, "")
    (b,) = _one_json(out)["boundaries"]
    assert b["speed_range"] == [lo, hi]
    result = brakectl.stability_boundary(brakectl.preset("paper"), "k", values, (lo, hi))
    kinds, cut = set(), 0
    for i, (point, v) in enumerate(zip(b["points"], values, strict=True)):
        assert point["value"] == pytest.approx(v, rel=1e-15)
        vals = dict(spec.TABLE1, k=float(v))
        ref = assert_crossings(point["crossings"], vals, lo=lo, hi=hi)
        cut += len(reference_crossings(vals, "four_contact", *RANGE)) > len(ref)
        n_lo = unstable_count(vals, "four_contact", lo)
        poles = "pole" if n_lo == 1 else "poles"
        first = (f"unstable at the range's lower end, {lo:g} rad/s ({n_lo} unstable {poles}); "
                 if n_lo else "")  # said first: the critical speed is then lo
        assert result.status(i).startswith(first)
        assert point["critical_speed"] == (lo if n_lo else point["critical_speed"])
        if ref:
            assert [part.split(" at ")[0] for part in
                    result.status(i).removeprefix(first).split("; ")] == [
                c.direction for c in ref], result.status(i)
            kinds.add(len(ref))
        else:
            state = "unstable" if n_lo else "stable"
            expected = f"{first}no crossing in {lo:g}..{hi:g} rad/s: {state} throughout the range"
            assert result.status(i) == expected
            kinds.add(state)
        assert point["summary"] == result.status(i)
    # the range cuts crossings off, leaving values with none (stable and unstable), one, two
    assert cut >= 2 and kinds == {"stable", "unstable", 1, 2}, (cut, kinds)


# From tests/test_user_flows.py (what a newcomer types, from the README):
def test_boundary_over_alpha_claims_no_fixed_alpha(capsys):
    rc, out, _ = _run(capsys, ["boundary", "--vary", "alpha=10deg:90deg:2", "--json"])
    assert rc == 0
    (boundary,) = json.loads(out)["boundaries"]
    assert boundary["alpha"] is None
    rc, out, _ = _run(capsys, ["boundary", "--vary", "alpha=10deg:90deg:2"])
    assert rc == 0
    assert out.splitlines()[0] == "critical speed over alpha (range 0.01..10000 rad/s)"
    rc, out, _ = _run(capsys, ["boundary", "--vary", "k=1e5:1e8:2", "--alpha", "45deg"])
    assert out.splitlines()[0] == "critical speed over k (alpha = 45 deg, range 0.01..10000 rad/s)"
