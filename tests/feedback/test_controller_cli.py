"""Controller files and ``--controller FILE`` on the CLI (issue 13 item 5).

References: a static gain ``D = g I`` on the tilt rates is the brake with ``d_t + g``
(exact crossings from the 50-digit Hurwitz reference, ``tests/reference_crossings.py``;
poles from the spec quartic in ``conftest``); a dynamic controller's poles are those of
``control.feedback`` of ``brakectl.brake_system`` and the controller; bad files end with
exit status 2 and one stderr line.
"""

from __future__ import annotations

import csv
import json

import control as ct
import numpy as np
import pytest
from reference_crossings import reference_crossings

import brakectl
from brakectl.cli import main

STATIC = """inputs = ["q1_dot", "q2_dot"]
outputs = ["M1", "M2"]
D = [[2.0, 0.0], [0.0, 2.0]]
"""


def _run(capsys, argv):
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def test_poles_with_a_static_controller(capsys, write_toml, spec):
    path = write_toml(STATIC, "k.toml")
    rc, out, _ = _run(capsys, ["poles", "--speed", 50, "--controller", path, "--json"])
    assert rc == 0
    obj = json.loads(out)
    got = np.array([p["re"] + 1j * p["im"] for p in obj["poles"]])
    # achieved: growth rates 8.2e-13 of their own size
    spec.assert_same_poles(got, spec.roots(dict(spec.TABLE1, d_t=spec.TABLE1["d_t"] + 2), 50),
                           rtol=5e-12)
    assert obj["controller"] == str(path)


def test_critical_speed_with_a_controller(capsys, write_toml, spec):
    path = write_toml(STATIC, "k.toml")
    rc, out, _ = _run(capsys, ["critical-speed", "--controller", path, "--json"])
    assert rc == 0
    got = [c["speed"] for c in json.loads(out)["crossings"]]
    ref = reference_crossings(dict(spec.TABLE1, d_t=spec.TABLE1["d_t"] + 2), lo=0.01, hi=1e4)
    assert got == pytest.approx([c.speed for c in ref], rel=1e-11)  # achieved 1e-14



def test_critical_speed_with_a_controller_in_a_band(capsys, write_toml, spec):
    """``--band`` with ``--controller``: the crossings of the brake with ``d_t + 2`` whose
    frequency lies in the band (50-digit Hurwitz reference)."""
    path = write_toml(STATIC, "k.toml")
    ref = reference_crossings(dict(spec.TABLE1, d_t=spec.TABLE1["d_t"] + 2), lo=0.01, hi=1e4)
    f = sorted(c.frequency_hz for c in ref)
    band = (0.5 * f[0], 0.5 * (f[0] + f[-1])) if f[0] < f[-1] else (0.5 * f[0], 2 * f[0])
    rc, out, _ = _run(capsys, ["critical-speed", "--controller", path,
                               "--band", f"{band[0]}:{band[1]}", "--json"])
    assert rc == 0
    obj = json.loads(out)
    inside = [c.speed for c in ref if band[0] <= c.frequency_hz <= band[1]]
    assert inside and obj["frequency_band"] == pytest.approx(list(band))
    # achieved 1e-14
    assert [c["speed"] for c in obj["crossings"]] == pytest.approx(inside, rel=1e-11)

def test_boundary_over_the_loop_gain(capsys, write_toml, spec, tmp_path):
    path = write_toml(STATIC, "k.toml")
    out_csv = tmp_path / "b.csv"
    rc, _, _ = _run(capsys, ["boundary", "--vary", "gain=0.25:1:2", "--controller", path,
                             "--csv", out_csv])
    assert rc == 0
    rows = list(csv.reader(out_csv.read_text().splitlines()))
    assert rows[0][:3] == ["alpha_rad", "gain", "branch"]
    for g in (0.25, 1.0):  # the file's D = 2 I times the loop gain
        ref = reference_crossings(dict(spec.TABLE1, d_t=spec.TABLE1["d_t"] + 2 * g),
                                  lo=0.01, hi=1e4)
        got = [float(r[3]) for r in rows[1:] if float(r[1]) == g and r[3]]
        assert got == pytest.approx([c.speed for c in ref], rel=1e-11)


def test_dynamic_controller_with_npz_matrices(capsys, write_toml, tmp_path, paper):
    A = np.array([[-900.0, 30.0], [-20.0, -1500.0]])
    B = np.array([[1.0, 0.2], [0.0, 1.0]])
    np.savez(tmp_path / "k.npz", A=A, B=B)
    path = write_toml('inputs = ["q1", "q2"]\noutputs = ["M1", "M2"]\nA = "k.npz:A"\n'
                      'B = "k.npz:B"\nC = [[3e4, 0.0], [0.0, 2e4]]\nD = [[1e3, 0], [0, 1e3]]\n',
                      "dyn.toml")
    rc, out, _ = _run(capsys, ["poles", "--speed", 30, "--controller", path, "--json"])
    assert rc == 0
    got = np.array([p["re"] + 1j * p["im"] for p in json.loads(out)["poles"]])
    K = ct.ss(A, B, [[3e4, 0.0], [0.0, 2e4]], [[1e3, 0], [0, 1e3]])
    ref = ct.feedback(brakectl.brake_system(paper, 30.0), K).poles()
    tol = 1e-9 * np.abs(ref).max()
    assert max(np.abs(ref - z).min() for z in got) < tol and len(got) == len(ref)


def test_simulate_with_a_controller(capsys, write_toml, tmp_path):
    path = write_toml(STATIC, "k.toml")
    out = tmp_path / "run.csv"
    rc, _, _ = _run(capsys, ["simulate", "--speed", 12, "--duration", 0.002, "--controller",
                             path, "--switch-on", 0.001, "--saturation", 1e-3, "--out", out])
    assert rc == 0
    rows = list(csv.reader(out.read_text().splitlines()))
    assert rows[0][-2:] == ["M1_n_m", "M2_n_m"]
    data = np.array(rows[1:], dtype=float)
    t, m = data[:, 0], data[:, -2:]
    assert not np.any(m[t < 0.001]) and np.all(np.abs(m) <= 1e-3)
    # with the gain 2 on the rates: M = -2 q_dot while below the limit
    small = np.all(np.abs(m) < 1e-3, axis=1) & (t > 0.001)
    qd = data[:, 1 + 8 + 5: 1 + 8 + 7]
    assert np.allclose(m[small], -2 * qd[small], rtol=1e-12, atol=0)
    # --out -: the same CSV on stdout, the 'wrote' line on stderr
    rc, text, err = _run(capsys, ["simulate", "--speed", 12, "--duration", 0.002,
                                  "--controller", path, "--switch-on", 0.001, "--saturation",
                                  1e-3, "--out", "-"])
    assert rc == 0 and text == out.read_text() and err.startswith("wrote stdout")


@pytest.mark.parametrize("text, match", [
    (STATIC + 'E = 1\n', "unknown key 'E'"),
    ('outputs = ["M1"]\nD = [[1.0]]\n', "'inputs' must be a non-empty list"),
    ('inputs = ["q1_dot"]\noutputs = ["M1"]\nD = [[1.0, 2.0]]\n', "D has shape (1, 2)"),
    ('inputs = ["q1_dot"]\noutputs = ["M1"]\nD = [[nan]]\n', "D has non-finite entries"),
    ('inputs = ["nope"]\noutputs = ["M1"]\nD = [[1.0]]\n', "unknown sensor 'nope'"),
    ('inputs = ["M2"]\noutputs = ["M1"]\nD = [[1.0]]\n', "measures 'M2', an input"),
    ('inputs = ["q1"]\noutputs = ["F"]\nD = [[1.0]]\n', "unknown actuator 'F'"),
    ('inputs = ["q1"]\noutputs = ["M1"]\nA = [[1.0]]\nB = [[1.0]]\n', "C is missing"),
    ('inputs = ["q1"]\noutputs = ["M1"]\nA = [[1.0]]\nB = [[1.0, 2]]\nC = [[1.0]]\n',
     "B has shape (1, 2)"),
    ('inputs = ["q1"]\noutputs = ["M1"]\nD = "none.npz:D"\n', "cannot read"),
    ('inputs = ["q1"]\noutputs = ["M1"]\nD = [[1.0], [2.0, 3.0]]\n', "list of rows"),
    ('inputs = ["q1"\n', "not valid TOML"),
], ids=["unknown-key", "no-inputs", "size", "nan", "unknown-sensor", "measures-input",
        "unknown-actuator", "incomplete", "B-size", "npz-missing", "ragged", "toml"])
@pytest.mark.parametrize("command", ["poles", "critical-speed"])
def test_bad_controller_files_exit_2(capsys, write_toml, text, match, command):
    path = write_toml(text, "bad.toml")
    argv = [command, "--controller", path] + (["--speed", 5] if command == "poles" else [])
    rc, out, err = _run(capsys, argv)
    assert rc == 2 and out == ""
    assert err.count("\n") == 1 and match in err, err
    assert "Traceback" not in err


def test_missing_controller_file_and_switch_on_without_controller(capsys, tmp_path):
    rc, _, err = _run(capsys, ["poles", "--speed", 5, "--controller", tmp_path / "no.toml"])
    assert rc == 2 and "not found" in err and err.count("\n") == 1
    rc, _, err = _run(capsys, ["simulate", "--speed", 5, "--duration", 0.001, "--switch-on",
                               0.1, "--out", tmp_path / "x.csv"])
    assert rc == 2 and "need --controller" in err and err.count("\n") == 1


def test_controller_with_a_model_file_without_io_is_refused(capsys, write_toml):
    """A model file without an [io] table names no actuator inputs: one line, exit status 2,
    nothing computed (with one, tests/feedback/test_state_space.py closes the loop)."""
    path = write_toml(STATIC, "k.toml")
    rc, out, err = _run(capsys, ["critical-speed", "--model", "disk_brake100",
                                 "--controller", path])
    assert rc == 2 and out == ""
    assert err.count("\n") == 1 and "declares no actuators; add an [io] table" in err, err


@pytest.mark.parametrize("target", ["k.npy", "notes.txt"])
def test_a_matrix_file_that_is_not_npz_is_one_line(capsys, write_toml, tmp_path, target):
    """``D = "k.npy:D"`` (a single-array .npy) or a text file: numpy returns an ndarray or
    refuses to unpickle; either is one line naming the key and the file, exit status 2."""
    np.save(tmp_path / "k.npy", np.eye(1))
    (tmp_path / "notes.txt").write_text("not an array\n", encoding="utf-8")
    path = write_toml(f'inputs = ["q1"]\noutputs = ["M1"]\nD = "{target}:D"\n', "bad.toml")
    rc, out, err = _run(capsys, ["critical-speed", "--controller", path])
    assert rc == 2 and out == ""
    assert err.count("\n") == 1 and f"D: '{tmp_path / target}' is not an .npz archive" in err, err


def test_switch_on_after_the_run_is_refused(capsys, write_toml, tmp_path):
    path = write_toml(STATIC, "k.toml")
    rc, out, err = _run(capsys, ["simulate", "--speed", 5, "--duration", 0.001, "--controller",
                                 path, "--switch-on", 0.1, "--out", tmp_path / "x.csv"])
    assert rc == 2 and err.count("\n") == 1 and "would never act" in err, err
    assert not (tmp_path / "x.csv").exists()
