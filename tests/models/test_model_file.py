"""Model files: load_model against the matrices written, numpy sums, scipy.io.loadmat and
scipy.linalg.eig of the quadratic pencil; every bad file (ValueError, CLI exit 2, one line).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.io
import scipy.linalg
import scipy.sparse as sp

import brakectl
from brakectl.cli import main
from brakectl.models.model_file import bundled_model

rng = np.random.default_rng(90)
N = 4


def _spd(n=N):
    Q = rng.standard_normal((n, n))
    return Q @ Q.T + n * np.eye(n)


def _skew(n=N):
    A = rng.standard_normal((n, n))
    return A - A.T


@pytest.fixture
def mats():
    """Six matrices of a random speed family (M symmetric positive definite)."""
    return {"M": _spd(), "C0": rng.standard_normal((N, N)), "C1": rng.standard_normal((N, N)),
            "G": _skew(), "K0": 10 * _spd(), "K2": rng.standard_normal((N, N))}


def test_npz_gives_the_matrices_written(tmp_path, mats):
    path = tmp_path / "fe.npz"
    np.savez(path, **mats)
    fam = brakectl.load_model(path)
    for k, v in mats.items():
        np.testing.assert_array_equal(getattr(fam, k), v)  # read back bit for bit
    assert fam.name == "fe" and fam.dofs == ("q1", "q2", "q3", "q4") and not fam.parameters


def test_mat_missing_names_are_zero(tmp_path, mats):
    path = tmp_path / "fe.mat"
    scipy.io.savemat(path, {"M": mats["M"], "K0": sp.csc_matrix(mats["K0"])})
    fam = brakectl.load_model(path)
    np.testing.assert_array_equal(fam.M, mats["M"])
    assert sp.issparse(fam.K0)  # a sparse matrix in the .mat file stays sparse
    np.testing.assert_array_equal(fam.K0.toarray(), mats["K0"])
    for k in ("C0", "C1", "G", "K2"):
        np.testing.assert_array_equal(getattr(fam, k), np.zeros((N, N)))


def _write_parts(tmp_path, mats):
    """The parts of a TOML model in three formats: .npz (named), .npy, sparse .mtx."""
    folder = tmp_path / "fe"
    folder.mkdir()
    parts = {"Ka": 10 * _spd(), "Kb": rng.standard_normal((N, N)),
             "Kf": rng.standard_normal((N, N)), "Cf": rng.standard_normal((N, N))}
    np.savez(folder / "parts.npz", M=mats["M"], Ka=parts["Ka"], G=mats["G"])
    np.save(folder / "kb.npy", parts["Kb"])
    Kf = parts["Kf"] * (np.abs(parts["Kf"]) > 0.5)  # make it sparse
    parts["Kf"] = Kf
    scipy.io.mmwrite(folder / "kf.mtx", sp.coo_matrix(Kf))
    np.save(folder / "cf.npy", parts["Cf"])
    return folder, parts


TOML = """
name = "composite"
dofs = ["a", "b", "c", "d"]
[parameters]
friction = 0.8
pad = 2.0
[matrices]
M = "parts.npz:M"
G = { file = "parts.npz:G" }
C1 = [{ file = "cf.npy", times = "friction" }, { file = "cf.npy", times = "pad" }]
K0 = ["parts.npz:Ka", "kb.npy", { file = "kf.mtx", times = "friction" }]
"""


def test_toml_sums_and_factors_equal_numpy(tmp_path, mats, monkeypatch):
    folder, parts = _write_parts(tmp_path, mats)
    (folder / "model.toml").write_text(TOML)
    monkeypatch.chdir(tmp_path)  # paths are relative to the TOML file, not the cwd
    fam = brakectl.load_model(folder / "model.toml")
    assert fam.name == "composite" and fam.dofs == ("a", "b", "c", "d")
    assert dict(fam.parameters) == {"friction": 0.8, "pad": 2.0}
    K0 = parts["Ka"] + parts["Kb"] + 0.8 * parts["Kf"]
    np.testing.assert_allclose(np.asarray(fam.dense().K0), K0, rtol=0, atol=1e-14)
    np.testing.assert_allclose(fam.C1, 2.8 * parts["Cf"], rtol=0, atol=1e-14)
    np.testing.assert_array_equal(fam.G, mats["G"])
    np.testing.assert_array_equal(fam.C0, np.zeros((N, N)))
    varied = fam.with_value("friction", 1.5)
    np.testing.assert_allclose(np.asarray(varied.dense().K0),
                               parts["Ka"] + parts["Kb"] + 1.5 * parts["Kf"], rtol=0, atol=1e-14)
    np.testing.assert_allclose(varied.C1, 3.5 * parts["Cf"], rtol=0, atol=1e-14)


def test_disk_brake100_toml_equals_loadmat_assembly():
    raw = scipy.io.loadmat(bundled_model("disk_brake100").parent / "disk_brake100.mat")
    fam = brakectl.load_model("disk_brake100")
    assert fam.n == 100 and dict(fam.parameters) == {"friction": 1.0}
    np.testing.assert_array_equal(fam.M, raw["M"])
    np.testing.assert_array_equal(fam.C0, raw["D1"])
    np.testing.assert_array_equal(fam.C1, raw["DR"])
    np.testing.assert_array_equal(fam.G, raw["DG"])
    np.testing.assert_array_equal(fam.K0, raw["K1"] + raw["KR"])
    np.testing.assert_array_equal(fam.K2, np.zeros((100, 100)))
    f2 = fam.with_value("friction", 1.3)
    np.testing.assert_array_equal(f2.C1, 1.3 * raw["DR"])
    np.testing.assert_array_equal(f2.K0, raw["K1"] + 1.3 * raw["KR"])


@pytest.mark.parametrize("speed", [8 * np.pi])
def test_disk_brake100_poles_against_companion_pencil(speed):
    """Eigenvalues of the quadratic pencil from ``scipy.linalg.eig(A, B)`` of the companion
    linearisation ``A = [[0, I], [-K, -C]]``, ``B = diag(I, M)`` (QZ on the pencil; brakectl
    forms ``M^-1`` and runs QR on the state matrix)."""
    raw = scipy.io.loadmat(bundled_model("disk_brake100").parent / "disk_brake100.mat")
    n = 100
    C = raw["D1"] + raw["DR"] / speed + speed * raw["DG"]
    K = raw["K1"] + raw["KR"]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-K, -C]])
    B = scipy.linalg.block_diag(np.eye(n), raw["M"])
    ref = scipy.linalg.eigvals(A, B)
    got = brakectl.load_model("disk_brake100").poles(speed)
    # match each reference eigenvalue to its nearest computed one (one to one)
    cost = np.abs(ref[:, None] - got[None, :])
    _, col = scipy.optimize.linear_sum_assignment(cost)
    err = np.abs(got[col] - ref)
    scale = np.abs(ref).max()
    assert err.max() < 1e-9 * scale, err.max() / scale  # achieved ~1e-12 of the largest
    # the rightmost eigenvalues (those that decide stability) agree to their own size
    right = np.argsort(-ref.real)[:6]
    np.testing.assert_allclose(got[col][right], ref[right], rtol=1e-7)


# --- bad files --------------------------------------------------------------------------


def _bad_files(tmp_path, mats):
    good = tmp_path / "good.npz"
    np.savez(good, **mats)
    bad_M = dict(mats, M=np.diag([1.0, -1.0, 1.0, 1.0]))
    np.savez(tmp_path / "indefinite.npz", **bad_M)
    np.savez(tmp_path / "shape.npz", **dict(mats, K0=np.eye(3)))
    np.savez(tmp_path / "nan.npz", **dict(mats, C1=np.full((N, N), np.nan)))
    np.savez(tmp_path / "extra.npz", **dict(mats, K3=np.eye(N)))
    np.savez(tmp_path / "nomass.npz", K0=np.eye(N))
    (tmp_path / "garbage.mat").write_bytes(b"this is not a MATLAB file at all" * 8)
    (tmp_path / "garbage.npz").write_bytes(b"PK\x03\x04 broken zip")
    (tmp_path / "unsym.npz").write_bytes(b"")
    np.savez(tmp_path / "unsym.npz", **dict(mats, M=mats["M"] + np.triu(np.ones((N, N)), 1)))

    def toml(name, text):
        (tmp_path / name).write_text(text)
        return name

    cases = {
        "missing-file": ("nofile.npz", r"nofile.npz: cannot read .*no such file"),
        "unreadable-mat": ("garbage.mat", r"garbage.mat: cannot read 'garbage.mat'|"
                                          r"garbage.mat: cannot read .*garbage.mat"),
        "unreadable-npz": ("garbage.npz", r"garbage.npz: cannot read"),
        "wrong-suffix": ("good.txt", r"good.txt: not a model file"),
        "M-indefinite": ("indefinite.npz", r"indefinite.npz: M is not positive definite"),
        "M-unsymmetric": ("unsym.npz", r"unsym.npz: M is not symmetric"),
        "wrong-shape": ("shape.npz", r"shape.npz: K0 must be a square matrix \(4 x 4, the "
                        r"size of M\), got shape 3 x 3"),
        "non-finite": ("nan.npz", r"nan.npz: C1 has non-finite entries"),
        "unknown-matrix-npz": ("extra.npz", r"extra.npz: unknown matrix name 'K3'"),
        "no-mass": ("nomass.npz", r"nomass.npz: no matrix 'M'"),
        "invalid-toml": (toml("t1.toml", "name = \n"), r"t1.toml: invalid TOML"),
        "unknown-top-key": (toml("t2.toml", 'nme = "x"\n[matrices]\nM = "good.npz:M"\n'),
                            r"t2.toml: unknown key 'nme'"),
        "unknown-matrix-key": (toml("t3.toml", '[matrices]\nM = "good.npz:M"\nK3 = '
                                    '"good.npz:K0"\n'), r"t3.toml: unknown matrix 'K3'"),
        "unknown-term-key": (toml("t4.toml", '[matrices]\nM = "good.npz:M"\nK0 = { file = '
                                  '"good.npz:K0", scale = 2 }\n'),
                             r"t4.toml: K0: unknown key 'scale' in a term"),
        "missing-name": (toml("t5.toml", '[matrices]\nM = "good.npz:M"\nK0 = "good.npz:KK"\n'),
                         r"t5.toml: K0: .*good.npz' has no matrix 'KK'; it holds: C0, C1, G,"),
        "missing-part-file": (toml("t6.toml", '[matrices]\nM = "good.npz:M"\nK0 = "kk.npy"\n'),
                              r"t6.toml: K0: cannot read .*kk.npy': no such file"),
        "unknown-factor": (toml("t7.toml", '[parameters]\nfriction = 1.0\n[matrices]\nM = '
                                '"good.npz:M"\nK0 = { file = "good.npz:K0", times = "mu" }\n'),
                           r"t7.toml: K0: unknown factor 'mu' in times; \[parameters\] names: "
                           "friction"),
        "unused-factor": (toml("t8.toml", '[parameters]\nfriction = 1.0\n[matrices]\nM = '
                               '"good.npz:M"\n'), r"t8.toml: factor 'friction' .*multiplies no"),
        "no-M": (toml("t9.toml", '[matrices]\nK0 = "good.npz:K0"\n'), r"t9.toml: .*no M"),
        "name-needed": (toml("t10.toml", '[matrices]\nM = "good.npz"\n'),
                        r"t10.toml: M: 'good.npz' holds several matrices"),
        "shape-in-toml": (toml("t11.toml", '[matrices]\nM = "good.npz:M"\nK0 = '
                               '"shape.npz:K0"\n'),
                          r"t11.toml: K0 \(shape.npz:K0\) must be a square matrix \(4 x 4"),
        "nan-in-toml": (toml("t12.toml", '[matrices]\nM = "good.npz:M"\nC1 = "nan.npz:C1"\n'),
                        r"t12.toml: C1 \(nan.npz:C1\) has non-finite entries"),
        "M-indefinite-toml": (toml("t13.toml", '[matrices]\nM = "indefinite.npz:M"\n'),
                              r"t13.toml: M is not positive definite"),
        "bad-factor-value": (toml("t14.toml", '[parameters]\nfriction = "high"\n[matrices]\n'
                                  'M = "good.npz:M"\n'),
                             r"t14.toml: \[parameters\] friction must be a finite number"),
        "bad-dofs": (toml("t15.toml", 'dofs = ["a"]\n[matrices]\nM = "good.npz:M"\n'),
                     r"t15.toml: dofs must be a list of 4 names"),
    }
    return cases


CASE_IDS = ["missing-file", "unreadable-mat", "unreadable-npz", "wrong-suffix", "M-indefinite",
            "M-unsymmetric", "wrong-shape", "non-finite", "unknown-matrix-npz", "no-mass",
            "invalid-toml", "unknown-top-key", "unknown-matrix-key", "unknown-term-key",
            "missing-name", "missing-part-file", "unknown-factor", "unused-factor", "no-M",
            "name-needed", "shape-in-toml", "nan-in-toml", "M-indefinite-toml",
            "bad-factor-value", "bad-dofs"]


@pytest.mark.parametrize("case", CASE_IDS)
def test_bad_file_is_a_one_line_value_error(tmp_path, mats, monkeypatch, case):
    cases = _bad_files(tmp_path, mats)
    assert sorted(cases) == sorted(CASE_IDS)
    name, pattern = cases[case]
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ValueError, match=pattern) as err:
        brakectl.load_model(name)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("case", ["missing-file", "unreadable-mat", "M-indefinite",
                                  "wrong-shape", "non-finite", "unknown-top-key",
                                  "missing-name", "unknown-factor"])
@pytest.mark.parametrize("command", [["poles", "--speed", "5"], ["critical-speed"],
                                     ["boundary", "--vary", "friction=0.5:1.5:3"],
                                     ["report", "--quick"]],
                         ids=["poles", "critical-speed", "boundary", "report"])
def test_bad_file_on_the_cli_exits_2_with_one_line(tmp_path, mats, monkeypatch, capsys, case,
                                                   command):
    cases = _bad_files(tmp_path, mats)
    name, pattern = cases[case]
    monkeypatch.chdir(tmp_path)
    assert main([command[0], "--model", name, *command[1:]]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err.count("\n") == 1 and err.startswith("brakectl: error: ")
    assert __import__("re").search(pattern, err)
