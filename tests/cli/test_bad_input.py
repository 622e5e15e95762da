"""Bad input on every sub-command, as a newcomer types it from the README: exit status 2 and one
stderr line, and nothing written. (The report-folder checks of the same origin are in
``report/test_report_folder.py``.)"""

from __future__ import annotations

from pathlib import Path

import pytest

from brakectl import cli

MY_BRAKE = str(Path(__file__).resolve().parents[2] / "examples" / "my_brake.toml")

BAD_FILES = {
    "malformed": ('model = "four_contact"\n[brake\nk = 1\n', "not valid TOML"),
    "unknown-key": ("[brake]\nfoo = 1\n", "unknown key 'foo'"),
    "mu-5": ("[brake]\nmu = 5\n", "brake.mu = 5.0"),
    "k-negative": ("[brake]\nk = -1\n", "brake.k = -1.0"),
    "alpha-400deg": ('[brake]\nalpha = "400 deg"\n', "brake.alpha"),
    "epsilon-3": ("[gear]\nepsilon = 3\n", "gear.epsilon = 3.0"),
    "three-contact": ('model = "three_contact"\n', "three_contact"),
}

COMMANDS = {
    "poles": ["poles", "--speed", "5"],
    "critical-speed": ["critical-speed"],
    "boundary": ["boundary", "--vary", "k=1e5:1e8:3"],
    "modes": ["modes", "--speed", "4"],
    "simulate": ["simulate", "--speed", "12", "--duration", "0.01", "--out", "{tmp}/r.csv"],
    "report": ["report", "--out", "{tmp}/report", "--quick"],
}


def _run(capsys, argv):
    rc = cli.main(argv)
    out, err = capsys.readouterr()
    return rc, out, err


def _one_line_error(rc, err, match):
    assert rc == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert match in err, err


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("case", [*BAD_FILES, "missing", "directory"])
def test_bad_parameter_file(tmp_path, capsys, command, case):
    if case == "missing":
        path, match = tmp_path / "nope.toml", "does not exist"
    elif case == "directory":
        path, match = tmp_path, "is a directory"
    else:
        text, match = BAD_FILES[case]
        path = tmp_path / "brake.toml"
        path.write_text(text)
    argv = [a.format(tmp=tmp_path) for a in COMMANDS[command]] + ["--params", str(path)]
    rc, out, err = _run(capsys, argv)
    _one_line_error(rc, err, match)
    assert not (tmp_path / "r.csv").exists() and not (tmp_path / "report").exists()


def test_boundary_empty_csv_path_is_an_error(capsys):
    # `--csv "$OUT"` with OUT unset used to print the table and exit 0
    rc, out, err = _run(capsys, ["boundary", "--vary", "k=1e5:1e8:2", "--csv", ""])
    _one_line_error(rc, err, "--csv")
    assert out == ""


@pytest.mark.parametrize("argv, match", [
    (["poles", "--speed", "0"], "speed = 0"),
    (["poles", "--speed", "-1"], "speed = -1"),
    (["poles", "--speed", "nan"], "finite"),
    (["poles", "--speed", "abc"], "'abc'"),
    (["critical-speed", "--range", "10:1"], "lo < hi"),
    (["boundary", "--vary", "k=1e5:1e8"], "NAME=LO:HI:N"),
    (["boundary", "--vary", "k=1e5:1e8:0"], "N must be >= 1"),
    (["boundary", "--vary", "nosuch=1:2:3"], "unknown parameter 'nosuch'"),
    (["modes", "--speed", "0"], "speed = 0"),
    (["simulate", "--speed", "12", "--duration", "-1", "--out", "x.csv"], "duration"),
    # review of issue 20, #7: a value starting with "-" that is not a plain negative number
    # was taken for an option ("argument --range: expected one argument")
    (["critical-speed", "--range", "-1:100"], "range '-1:100': speed = -1 rad/s is not > 0"),
    (["critical-speed", "--range", "-1e3:5"], "speed = -1000 rad/s is not > 0"),
    # the state given twice is named; a step before the response starts is refused
    (["simulate", "--model", MY_BRAKE, "--speed", "40", "--duration", "0.01",
      "--out", "x.csv", "--x0", "q1=1", "--x0", "q1=2"], "--x0: q1 given twice"),
    (["simulate", "--model", MY_BRAKE, "--speed", "40", "--duration", "0.01",
      "--out", "x.csv", "--input", "M1=step:1:-1"], "the step time T0 = -1 s must be >= 0"),
], ids=lambda v: " ".join(v) if isinstance(v, list) else None)
def test_bad_arguments(capsys, argv, match):
    rc, out, err = _run(capsys, argv)
    _one_line_error(rc, err, match)
    assert out == ""
