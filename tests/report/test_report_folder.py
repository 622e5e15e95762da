"""The report's output folder: ``brakectl report --out`` never deletes files that are not its
own (moved from tests/test_user_flows.py, what a newcomer types from the README)."""

from __future__ import annotations

import pytest

from brakectl import cli
from brakectl.report.sections.brake import SECTIONS


def _run(capsys, argv):
    rc = cli.main(argv)
    out, err = capsys.readouterr()
    return rc, out, err


def _one_line_error(rc, err, match):
    assert rc == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert match in err, err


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
