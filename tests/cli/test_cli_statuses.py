"""Exit statuses mean one thing, and every error line starts ``brakectl: error:``.

Issue 17, point 10: 2 is bad input only, 1 a result that cannot be certified, 3 an internal
error (an exception brakectl did not raise on purpose, e.g. numpy's "matmul: dimension
mismatch" from a sparse matrix), in one line that says so and how to see the traceback
(``--debug``, before or after the sub-command). Point 12's CLI wording: one error prefix,
"1 point" (not "1 points"), a clear message for a matrix of the wrong shape, the
``[parameters]`` table named as it is spelled, and a note when ``--cutoff`` is not used.

The internal error is provoked by calling numpy with mismatched shapes from inside the
command (what the sparse model did before issue 17's point 2 was fixed), so this test keeps
checking the status once that model works.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import brakectl
from brakectl.cli import main
from brakectl.stability.certification import CertificationError

PREFIX = "brakectl: error: "


def _run(capsys, argv):
    rc = main(argv)
    out, err = capsys.readouterr()
    return rc, out, err


def _numpy_failure(*args, **kwargs):
    return np.ones((4, 4)) @ np.ones((1, 1))  # ValueError raised inside numpy


def _bug(*args, **kwargs):
    return {}["missing"]  # KeyError: a plain bug


@pytest.mark.parametrize("fail", [_numpy_failure, _bug], ids=["numpy-valueerror", "keyerror"])
def test_internal_error_is_status_3_in_one_line(capsys, monkeypatch, fail):
    monkeypatch.setattr("brakectl.stability.critical_speed.critical_speeds", fail)
    rc, out, err = _run(capsys, ["critical-speed"])
    assert rc == 3 and out == ""
    assert err.count("\n") == 1 and err.startswith(PREFIX + "internal error")
    assert "--debug" in err and "Traceback" not in err


@pytest.mark.parametrize("where", ["before", "after"])
def test_debug_shows_the_traceback(capsys, monkeypatch, where):
    monkeypatch.setattr("brakectl.stability.critical_speed.critical_speeds", _numpy_failure)
    argv = ["--debug", "critical-speed"] if where == "before" else ["critical-speed", "--debug"]
    rc, out, err = _run(capsys, argv)
    assert rc == 3
    assert err.startswith("Traceback (most recent call last):")
    assert "_numpy_failure" in err  # the frame that failed
    assert err.splitlines()[-1].startswith(PREFIX + "internal error")


def test_bad_input_is_status_2_even_with_debug(capsys, tmp_path):
    rc, out, err = _run(capsys, ["critical-speed", "--model", str(tmp_path / "none.toml")])
    assert (rc, out) == (2, "") and err.count("\n") == 1
    assert err.startswith(PREFIX) and "no such file" in err.lower()
    rc, _, err = _run(capsys, ["--debug", "critical-speed", "--model",
                               str(tmp_path / "none.toml")])
    assert rc == 2 and err.splitlines()[-1].startswith(PREFIX)


def test_uncertified_result_is_status_1(capsys, monkeypatch):
    def refuse(*args, **kwargs):
        raise CertificationError("two crossings closer than double precision resolves")

    monkeypatch.setattr("brakectl.stability.critical_speed.critical_speeds", refuse)
    rc, out, err = _run(capsys, ["critical-speed"])
    assert (rc, out) == (1, "")
    assert err == (PREFIX + "uncertified result, nothing reported: two crossings closer "
                   "than double precision resolves\n")


@pytest.mark.parametrize("argv", [
    ["critical-speed", "--range", "3"],            # sub-command's argparse error
    ["poles", "--speed", "5", "--bogus"],          # unrecognised argument
    ["nosuchcommand"],                             # top-level argparse error
    ["poles", "--speed", "5", "--preset", "paper", "--params", "x.toml"],  # exclusive
    ["critical-speed", "--params", "none.toml"],   # a ValueError of brakectl
    ["poles"],                                     # a required option missing
])
def test_every_error_line_starts_the_same_way(capsys, argv):
    rc, out, err = _run(capsys, argv)
    assert rc == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith(PREFIX), err


def test_report_and_simulate_cannot_write_use_the_same_prefix(capsys, tmp_path):
    rc, _, err = _run(capsys, ["simulate", "--speed", "5", "--duration", "0.01", "--out",
                               str(tmp_path / "no" / "such" / "x.csv")])
    assert rc == 2 and err.startswith(PREFIX + "simulate: cannot write"), err


def test_installed_script_internal_error_status(tmp_path):
    """A sparse mass matrix in a model file, through the real script: whatever the analysis
    answers, it is never an internal error disguised as bad input (status 2)."""
    import scipy.io
    import scipy.sparse

    scipy.io.mmwrite(tmp_path / "M.mtx", scipy.sparse.csr_matrix(np.diag([1.0, 1.2])))
    np.savez(tmp_path / "k.npz", K0=np.array([[400.0, 30.0], [-30.0, 500.0]]),
             C0=0.4 * np.eye(2), C1=0.02 * np.eye(2))
    (tmp_path / "m.toml").write_text(
        '[parameters]\nfriction = 1.0\n[matrices]\nM = "M.mtx"\nC0 = "k.npz:C0"\n'
        'C1 = "k.npz:C1"\nK0 = { file = "k.npz:K0", times = "friction" }\n')
    proc = subprocess.run([sys.executable, "-m", "brakectl.cli", "sensitivity", "--model",
                           str(tmp_path / "m.toml")], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode in (0, 3), proc.stderr
    if proc.returncode == 3:
        assert proc.stderr.startswith(PREFIX + "internal error") and "--debug" in proc.stderr


def test_one_point_is_singular():
    b = brakectl.stability_boundary(brakectl.preset("paper"), "mu", [0.3], progress=False)
    text = repr(b)
    assert "1 point," in text and "1 branch," in text and "1 points" not in text


def test_matrix_of_the_wrong_shape_says_which_and_what(capsys, tmp_path):
    path = tmp_path / "vec.npz"
    np.savez(path, M=np.ones(2))
    rc, _, err = _run(capsys, ["critical-speed", "--model", str(path)])
    assert rc == 2
    assert err == (PREFIX + f"{path}: M must be a square matrix (n x n), got a vector of 2 "
                   "entries\n")
    np.savez(path, M=np.eye(2), K0=np.eye(3))
    rc, _, err = _run(capsys, ["critical-speed", "--model", str(path)])
    assert err == (PREFIX + f"{path}: K0 must be a square matrix (2 x 2, the size of M), got "
                   "shape 3 x 3\n")


def test_no_factors_names_the_parameters_table(capsys, tmp_path):
    path = tmp_path / "plain.npz"
    np.savez(path, M=np.eye(2), K0=np.array([[4.0, 1.0], [-1.0, 9.0]]), C0=0.1 * np.eye(2))
    rc, _, err = _run(capsys, ["sensitivity", "--model", str(path)])
    assert rc == 2 and err.startswith(PREFIX)
    assert "[parameters]" in err and "[factors]" not in err


def test_cutoff_on_a_small_model_is_said_on_stderr(capsys):
    rc, plain, err0 = _run(capsys, ["critical-speed", "--json"])
    rc1, out, err = _run(capsys, ["critical-speed", "--json", "--cutoff", "550"])
    assert (rc, rc1, err0) == (0, 0, "")
    assert json.loads(out) == json.loads(plain)  # the whole model, as without --cutoff
    assert err.count("\n") == 1
    assert err.startswith("brakectl: note: --cutoff 550 Hz not used") and "2 DOF" in err


def test_counts_of_one_are_singular_in_other_reprs():
    sens = brakectl.sensitivity(brakectl.preset("paper"))
    assert len(sens) == 1 and repr(sens).startswith("Sensitivity(1 crossing in ")
