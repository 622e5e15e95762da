"""Bad input on every sub-command, as a newcomer types it from the README: exit status 2 and one
stderr line, and nothing written. (The report-folder checks of the same origin are in
``report/test_report_folder.py``.)"""

from __future__ import annotations

import pytest

from brakectl import cli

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
], ids=lambda v: " ".join(v) if isinstance(v, list) else None)
def test_bad_arguments(capsys, argv, match):
    rc, out, err = _run(capsys, argv)
    _one_line_error(rc, err, match)
    assert out == ""
