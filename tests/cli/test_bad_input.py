"""What a newcomer types, from the README: bad input on every sub-command ends with exit
status 2 and one stderr line; the report never deletes files that are not its own."""

from __future__ import annotations

import json

import pytest

from brakectl import cli
from brakectl.report.sections.brake import SECTIONS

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


@pytest.fixture
def small_report(monkeypatch):
    monkeypatch.setattr("brakectl.report.sections.brake.SECTIONS", SECTIONS[:2])


def test_report_into_a_folder_with_other_files_keeps_them(tmp_path, capsys, small_report):
    # it used to replace the whole folder: `brakectl report --out .` deleted the working
    # directory's contents, `--out ~/results` every result in it
    (tmp_path / "brake.toml").write_text("[brake]\nmu = 0.4\n")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "keep.txt").write_text("mine")
    (tmp_path / "report.html").write_text("old report")
    rc, out, err = _run(capsys, ["report", "--params", str(tmp_path / "brake.toml"),
                                 "--out", str(tmp_path), "--quick"])
    assert rc == 0, err
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "brake.toml", "report.html", "report.pdf", "sub"]
    assert (tmp_path / "sub" / "keep.txt").read_text() == "mine"
    assert (tmp_path / "report.html").read_text() != "old report"


def test_report_out_dot(tmp_path, capsys, monkeypatch, small_report):
    (tmp_path / "notes.txt").write_text("mine")
    monkeypatch.chdir(tmp_path)
    rc, out, err = _run(capsys, ["report", "--out", ".", "--quick"])
    assert rc == 0, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt", "report.html",
                                                           "report.pdf"]


def test_report_replaces_a_previous_report_folder(tmp_path, capsys, small_report):
    out = tmp_path / "r"
    out.mkdir()
    (out / "report.html").write_text("old")
    rc, _, err = _run(capsys, ["report", "--out", str(out), "--quick"])
    assert rc == 0, err
    assert sorted(p.name for p in out.iterdir()) == ["report.html", "report.pdf"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r"]


def test_report_out_is_a_file(tmp_path, capsys, small_report):
    # it used to delete the file and put a folder of that name in its place
    f = tmp_path / "brake.toml"
    f.write_text("[brake]\n")
    rc, _, err = _run(capsys, ["report", "--out", str(f), "--quick"])
    _one_line_error(rc, err, "is a file")
    assert f.read_text() == "[brake]\n"


def test_boundary_empty_csv_path_is_an_error(capsys):
    # `--csv "$OUT"` with OUT unset used to print the table and exit 0
    rc, out, err = _run(capsys, ["boundary", "--vary", "k=1e5:1e8:2", "--csv", ""])
    _one_line_error(rc, err, "--csv")
    assert out == ""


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
