"""Nothing dropped silently, every refusal one line, advice in the model's own terms.

Complex matrices (hysteretic damping ``K (1 + i eta)``, a common FE export) are refused by
every loader and by the family built from arrays, never cut to their real part. A refused
scan prints exactly one line on stderr (no CasADi "NaN detected" lines, no numpy
RuntimeWarnings): checked on the isotropic rotor in rotating coordinates hidden in 160 DOF
(its pole pair goes through the origin at 20 rad/s, where the reduced path's Newton solves
go non-finite), and on the fold of the 4-DOF test model within rounding. A model file's
``G`` must be skew-symmetric (docs/model_files.md). The undamped-model advice names the
model's own damping: the paper's fields only for the paper's brake.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.io
import scipy.sparse as sp
from test_sparse_models import write_model

import brakectl
from brakectl.cli import main

K = np.array([[2.0, -1.0], [-1.0, 2.0]])
HYSTERETIC = K * (1 + 0.02j)  # largest |Im| = 0.04


def _files(tmp_path):
    """The same complex stiffness in each format a model file can read."""
    np.save(tmp_path / "k.npy", HYSTERETIC)
    scipy.io.mmwrite(tmp_path / "k.mtx", sp.coo_matrix(HYSTERETIC))
    np.savez(tmp_path / "m.npz", M=np.eye(2), C0=0.1 * np.eye(2), K0=HYSTERETIC)
    scipy.io.savemat(tmp_path / "m.mat", {"M": np.eye(2), "C0": 0.1 * np.eye(2),
                                          "K0": HYSTERETIC})
    scipy.io.savemat(tmp_path / "parts.mat", {"K": sp.csc_matrix(HYSTERETIC)})
    cases = {"npz": "m.npz", "mat": "m.mat"}
    for ref in ("k.npy", "k.mtx", "parts.mat:K", "m.npz:K0"):
        name = "t_" + ref.replace(":", "_").replace(".", "_") + ".toml"
        (tmp_path / name).write_text(f'[matrices]\nM = "m.npz:M"\nC0 = "m.npz:C0"\n'
                                     f'K0 = "{ref}"\n')
        cases[f"toml {ref}"] = name
    return cases


CASES = ["npz", "mat", "toml k.npy", "toml k.mtx", "toml parts.mat:K", "toml m.npz:K0"]


@pytest.mark.parametrize("case", CASES)
def test_a_complex_stiffness_is_read_by_every_loader(tmp_path, capsys, case):
    """Hysteretic damping is a complex stiffness (tests/stability/test_complex_matrices.py analyses
    it): every loader keeps it complex, none cuts it to its real part."""
    name = _files(tmp_path)[case]
    fam = brakectl.load_model(tmp_path / name)
    assert fam.is_complex
    K0 = fam.K0.toarray() if sp.issparse(fam.K0) else fam.K0
    np.testing.assert_array_equal(K0, HYSTERETIC)
    assert main(["poles", "--model", str(tmp_path / name), "--speed", "1"]) == 0
    capsys.readouterr()


@pytest.mark.parametrize("a", [HYSTERETIC, HYSTERETIC.tolist(), sp.csr_matrix(HYSTERETIC)],
                         ids=["ndarray", "list", "sparse"])
def test_a_complex_mass_or_loop_matrix_is_refused(a):
    Z = np.zeros((2, 2))
    with pytest.raises(ValueError, match=r"M is complex \(largest \|imaginary part\| 0.04\): "
                                         "complex matrices are supported in the damping and "
                                         "stiffness of a speed family only"):
        brakectl.SpeedFamily(M=a, C0=np.eye(2), C1=Z, G=Z, K0=K, K2=Z)
    fam = brakectl.SpeedFamily(M=np.eye(2), C0=np.eye(2), C1=Z, G=Z, K0=K, K2=Z)
    with pytest.raises(ValueError, match="B is complex"):
        brakectl.closed_loop(fam, np.eye(1), sensors=["q1_dot"], actuators=["u1"],
                             B=np.array([[1j], [0.0]]))


def test_a_complex_mass_in_a_model_file_is_a_one_line_error(tmp_path):
    np.savez(tmp_path / "cm.npz", M=np.eye(2) * (1 + 0.01j), K0=K)
    with pytest.raises(ValueError, match=r"cm.npz: M is complex") as e:
        brakectl.load_model(tmp_path / "cm.npz")
    assert "\n" not in str(e.value)


def test_a_complex_type_with_zero_imaginary_parts_is_real():
    """Nothing is lost: accepted, equal to the real matrix (and no ComplexWarning)."""
    Z = np.zeros((2, 2))
    fam = brakectl.SpeedFamily(M=np.eye(2), C0=np.eye(2), C1=Z, G=Z,
                               K0=K.astype(complex), K2=Z)
    assert fam.K0.dtype == float
    np.testing.assert_array_equal(fam.K0, K)


def _hidden_rotor(path, n=160):
    """``M = 2I, C0 = 3I, G = 4J, K0 = 800I, K2 = -2I`` (a pair through lambda = 0 at
    20 rad/s) plus ``n - 2`` stiff, damped DOFs, mixed by a random orthogonal congruence."""
    J = np.array([[0.0, 1.0], [-1.0, 0.0]])
    extra = n - 2

    def block(a, fill):
        out = np.zeros((n, n))
        out[:2, :2], out[2:, 2:] = a, fill * np.eye(extra)
        return out

    Q, _ = np.linalg.qr(np.random.default_rng(3).standard_normal((n, n)))
    mats = {"M": block(2 * np.eye(2), 1.0), "C0": block(3 * np.eye(2), 50.0),
            "G": block(4 * J, 0.0), "K0": block(800 * np.eye(2), 1e8),
            "K2": block(-2 * np.eye(2), 0.0)}
    np.savez(path, **{k: Q.T @ a @ Q for k, a in mats.items()})
    return path


def test_a_reduced_scan_through_the_origin_writes_nothing_to_stderr(capfd):
    """The 2-DOF rotor on the reduced path: its Newton solves near the pair through the
    origin went non-finite, and the code before this test printed two CasADi 'NaN detected'
    lines and a numpy RuntimeWarning (an error under pytest) around the refusal. Now the
    answer (a refusal, or 20 rad/s once the pair is certified) is all there is."""
    J = np.array([[0.0, 1.0], [-1.0, 0.0]])
    I2, Z = np.eye(2), np.zeros((2, 2))
    rotor = brakectl.SpeedFamily(M=2 * I2, C0=3 * I2, C1=Z, G=4 * J, K0=800 * I2, K2=-2 * I2)
    try:
        cs = brakectl.critical_speeds(rotor, (1.0, 100.0), method="reduced", cutoff_hz=100.0)
        assert abs(cs.critical_speed - 20.0) <= 1e-9 * 20
    except brakectl.CertificationError as exc:
        assert "\n" not in str(exc)
    assert capfd.readouterr().err == ""


def test_a_refused_large_model_prints_one_line(tmp_path, capfd):
    """The same rotor hidden in 160 DOF, on the command line's reduced path."""
    path = _hidden_rotor(tmp_path / "rotor160.npz")
    status = main(["critical-speed", "--model", str(path), "--range", "1:100",
                   "--cutoff", "100"])
    out, err = capfd.readouterr()  # CasADi writes from C++: capture the file descriptor
    if status == 0:  # auto's reduced path refuses (the divergence at 20 rad/s), the whole
        # model answers, and one note line says so
        assert "20 rad/s" in out and err.count("\n") == 1, err
        assert err.startswith("brakectl: note: the reduced path (cutoff 100 Hz) could not "
                              "certify this model"), err
    else:
        assert status == 1 and err.count("\n") == 1, err


def test_a_fold_within_rounding_is_refused_in_one_line(tmp_path, capfd):
    """The 4-DOF test model at the friction where its two crossings near 51.25 rad/s merge
    (found by bisection on the boundary): not decidable in double precision."""
    path = write_model(tmp_path / "fold", "mixed")
    path.write_text(path.read_text().replace("friction = 1.0",
                                             "friction = 0.9427884025182265"))
    status = main(["critical-speed", "--model", str(path), "--range", "0.1:100"])
    out, err = capfd.readouterr()
    assert status == 1 and out == "" and err.count("\n") == 1, err


def test_a_model_file_with_a_symmetric_g_is_refused(tmp_path):
    np.savez(tmp_path / "g.npz", M=np.eye(2), C0=0.1 * np.eye(2), K0=K, G=np.eye(2))
    with pytest.raises(ValueError, match=r"g.npz: G is not skew-symmetric \(largest "
                                         r"\|G \+ G\^T\| = 2, largest \|G\| = 1\)"):
        brakectl.load_model(tmp_path / "g.npz")
    skew = np.array([[0.0, 1.0], [-1.0, 1e-12]])  # rounding: accepted
    np.savez(tmp_path / "ok.npz", M=np.eye(2), C0=0.1 * np.eye(2), K0=K, G=skew)
    assert brakectl.load_model(tmp_path / "ok.npz").G[0, 1] == 1.0


def test_undamped_advice_names_the_models_own_damping(tmp_path):
    """A model file whose damping factor is 0 is told about that factor, one without
    factors about C0 and C1; only the paper's brake about d, d_t, mu and N0."""
    path = write_model(tmp_path / "toy", "sparse")
    path.write_text(path.read_text().replace("damping = 1.0", "damping = 0.0"))
    with pytest.raises(brakectl.CertificationError) as e:
        brakectl.critical_speeds(brakectl.load_model(path), (0.1, 100.0))
    assert "named factor damping = 0 (scales C0, C1)" in str(e.value)
    assert "d_t" not in str(e.value) and "mu" not in str(e.value)
    with pytest.raises(brakectl.CertificationError, match="at friction = 1: .*factor damping"):
        brakectl.stability_boundary(brakectl.load_model(path), "friction", [1.0], (0.1, 100))
    np.savez(tmp_path / "bare.npz", M=np.eye(3), K0=np.diag([1.0, 2.0, 3.0]))
    with pytest.raises(brakectl.CertificationError, match="damping matrix C0 or a friction") \
            as e:
        brakectl.critical_speeds(brakectl.load_model(tmp_path / "bare.npz"))
    assert "d_t" not in str(e.value)
    paper = brakectl.preset("paper")
    for name in ("d", "d_t", "N0"):
        paper = paper.with_value(name, 0.0)
    with pytest.raises(brakectl.CertificationError, match=r"damping \(d, d_t\)"):
        brakectl.critical_speeds(paper)
