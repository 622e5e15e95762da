"""The reduced path of ``critical_speeds`` where the reduced model must be repaired.

References, none through the reduced path: the divergence speed of a family from scipy's
generalized eigenvalues of the pencil ``(K0, -K2)`` (``det K(s) = 0`` iff ``s^2`` is one);
the oscillatory crossings from the dense certified scan (``method="scan"``, a different
algorithm) of the same small model; inertia counts from numpy's ``eigvalsh``.
"""

import json
import math

import numpy as np
import pytest
import scipy.linalg
import scipy.sparse
from hidden_blocks import NAMES

import brakectl
from brakectl.cli import main
from brakectl.models.reduction import _count_below, undamped_modes
from brakectl.stability.engines.divergence import divergences


def _coupled_with_divergence(seed=3, s_div=500.0, w_div=2 * math.pi * 1500, n_stiff=0):
    """Two paper brakes, 12 damped modes 50..4e4 rad/s and one softening DOF
    (``K = w^2 (1 - s^2 / s_div^2)``), with stiffness couplings of the softening DOF and of a
    brake DOF to the highest damped mode (above the cutoff, so the modal basis misses part of
    both mode shapes), and ``n_stiff`` more damped modes 1.5e4..4e4 rad/s, mixed by a random
    congruence."""
    rng = np.random.default_rng(seed)
    p = brakectl.preset("paper")
    fams = [brakectl.brake_family(q) for q in (p, p.with_value("mu", 0.5))]
    w = np.concatenate([np.geomspace(1.5e4, 4e4, n_stiff), np.geomspace(50.0, 4e4, 12)])
    z = rng.uniform(0.5, 3.0, 12)
    z = np.concatenate([rng.uniform(0.5, 3.0, n_stiff), z])
    high = {"M": np.eye(len(w)), "C0": np.diag(2 * z * w), "K0": np.diag(w**2)}
    soft = {"M": 1.0, "C0": 2 * 0.05 * w_div, "K0": w_div**2, "K2": -w_div**2 / s_div**2}
    mats = {k: scipy.linalg.block_diag(*[getattr(f, k) for f in fams],
                                       high.get(k, 0 * high["M"]), [[soft.get(k, 0.0)]])
            for k in NAMES}
    K0 = mats["K0"]
    K0[-1, -2] = K0[-2, -1] = 0.2 * w_div * w[-1]
    K0[0, -2] = K0[-2, 0] = 0.05 * math.sqrt(abs(K0[0, 0])) * w[-1]
    n = K0.shape[0]
    T = np.eye(n) + 0.3 * rng.standard_normal((n, n)) / np.sqrt(n)
    return brakectl.SpeedFamily(**{k: T.T @ mats[k] @ T for k in NAMES})


def test_a_divergence_is_repaired_on_the_full_model():
    fam = _coupled_with_divergence()
    cutoff = 1800.0
    ev = scipy.linalg.eigvals(fam.K0, -fam.K2)
    ref_div = np.sqrt(ev[np.isfinite(ev) & (ev.real > 0)].real)  # 489.87 rad/s
    assert len(ref_div) == 1
    # the modal basis alone misses the divergence (so the repair is what finds it)
    red = fam.project(undamped_modes(fam, cutoff).vectors)
    (d0,) = [c.speed for c in divergences(red, 1.0, 1000.0)]
    assert abs(d0 / ref_div[0] - 1) > 1e-6
    scan = brakectl.critical_speeds(fam, (1.0, 1000.0), method="scan")
    got = brakectl.critical_speeds(fam, (1.0, 1000.0), method="reduced", cutoff_hz=cutoff)
    assert got.reduction["rounds"] >= 2 and got.reduction["basis"] > got.reduction["modes"]
    assert got.reduction["backward_error"] < 1e-12  # achieved 4e-17
    assert got.unstable_poles == scan.unstable_poles == (0, 5)
    assert len(got.crossings) == len(scan.crossings) == 3
    for c, r in zip(got.crossings, scan.crossings, strict=True):
        assert c.direction == r.direction
        assert c.speed == pytest.approx(r.speed, rel=1e-11)  # achieved 2.4e-12
        assert c.frequency_hz == pytest.approx(r.frequency_hz, rel=1e-12, abs=1e-12)
        # d Re lambda / ds from the full mode shapes against the dense scan's (the state
        # matrix's eigenvectors): achieved 1e-12
        assert c.growth_slope == pytest.approx(r.growth_slope, rel=1e-9)
    div = got.crossings[-1]
    assert div.frequency_hz == 0.0 and div.direction == "destabilising"
    assert div.speed == pytest.approx(ref_div[0], rel=1e-13)  # achieved 0 (equal floats)


def test_cli_cutoff_reduces_a_large_model_and_writes_the_reduction_to_json(tmp_path, capsys):
    """167 DOF (above REDUCE_ABOVE_DOF): ``--cutoff`` alone takes the reduced path; the
    crossings are the dense scan's of the same model; a bad cutoff is one line, status 2."""
    fam = _coupled_with_divergence(n_stiff=150)
    path = tmp_path / "m.npz"
    np.savez(path, **{k: getattr(fam, k) for k in NAMES})
    assert main(["critical-speed", "--model", str(path), "--range", "1:1000",
                 "--cutoff", "1800", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["reduction"]["modes"] == 14 and out["reduction"]["backward_error"] < 1e-12
    small = brakectl.critical_speeds(_coupled_with_divergence(), (1.0, 1000.0), method="scan")
    # the 150 stiff modes are uncoupled from the rest (before the congruence): same crossings
    assert [c["speed"] for c in out["crossings"]] == pytest.approx(
        [c.speed for c in small.crossings], rel=1e-11)
    # between the crossings (30..400 rad/s: none in the dense scan's list) no backward error
    assert not [c for c in small.crossings if 30 <= c.speed <= 400]
    assert main(["critical-speed", "--model", str(path), "--range", "30:400",
                 "--cutoff", "1800", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["crossings"] == [] and out["reduction"]["backward_error"] is None
    for bad in ("abc", "-1", "nan", "0"):
        assert main(["critical-speed", "--model", str(path), "--range", "1:1000",
                     "--cutoff", bad]) == 2, bad
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "cutoff" in err[0]


@pytest.mark.parametrize("cutoff", ["abc", -1.0, float("nan")])
def test_a_bad_cutoff_is_refused_whatever_the_method(cutoff):
    with pytest.raises(ValueError, match="cutoff_hz"):
        brakectl.critical_speeds(brakectl.preset("paper"), (1.0, 100.0), cutoff_hz=cutoff)


def test_sparse_inertia_with_and_without_symmetric_pivots():
    """Negative inertia of sparse ``K - shift M`` against numpy's eigvalsh: a chain (the
    symmetric-pivoting LU), one with zero diagonal entries (no pivot on the diagonal: the
    dense Bunch-Kaufman fallback) and a shift on an eigenvalue (exactly singular)."""
    n = 60
    K = scipy.sparse.diags([2 * np.ones(n), -np.ones(n - 1), -np.ones(n - 1)], [0, 1, -1],
                           format="csc")
    M = scipy.sparse.identity(n, format="csc")
    w = np.linalg.eigvalsh(K.toarray())
    for shift in (0.5 * (w[9] + w[10]), -1.0, 5.0):
        assert _count_below(K, M, shift) == int(np.sum(w < shift))
    Z = scipy.sparse.kron(scipy.sparse.identity(n // 2), [[0.0, 1.0], [1.0, 0.0]], format="csc")
    assert _count_below(Z, M, 0.0) == n // 2  # eigenvalues +-1, half negative
    D = scipy.sparse.diags(np.arange(n, dtype=float), format="csc")  # shift 3 is eigenvalue 3
    assert _count_below(D, M, 3.0) == 3


@pytest.mark.parametrize("n, sparse", [(40, False), (1100, True)])  # eigh; Lanczos
@pytest.mark.parametrize("error", [-1, 1])
def test_the_eigensolver_confirms_the_inertia_count(monkeypatch, n, sparse, error):
    """A wrong count (one mode fewer or more than below the cutoff) is refused by the
    eigensolver's one extra value, on the dense and the Lanczos path."""
    import brakectl.models.reduction as reduction

    main_ = scipy.sparse.diags([np.full(n, 2e6), -1e6 * np.ones(n - 1), -1e6 * np.ones(n - 1)],
                               [0, 1, -1], format="csr")
    M = scipy.sparse.identity(n, format="csr")
    mats = {"M": M, "C0": 0.01 * main_, "K0": main_}
    fam = brakectl.SpeedFamily.from_terms(mats if sparse else
                                          {k: X.toarray() for k, X in mats.items()})
    w = np.linalg.eigvalsh(main_.toarray())
    cutoff = math.sqrt(0.5 * (w[9] + w[10])) / (2 * math.pi)  # 10 modes below
    assert undamped_modes(fam, cutoff).count == 10
    true_count = reduction._count_below
    monkeypatch.setattr(reduction, "_count_below",
                        lambda K, M, shift: true_count(K, M, shift) + (error if shift > 0 else 0))
    with pytest.raises(ValueError, match="counts 1[01]|counts 9"):
        undamped_modes(fam, cutoff)


def test_a_static_closed_loop_takes_the_reduced_path_as_a_quadratic_model():
    """Rate feedback on the paper brake is quadratic again (``second_order``); its crossing
    against the first-order scan of the closed loop's state matrix (a different family)."""
    cl = brakectl.closed_loop(brakectl.preset("paper"), np.eye(2), sensors=("q1_dot", "q2_dot"))
    ref = brakectl.critical_speeds(cl, (1.0, 100.0), method="scan")
    got = brakectl.critical_speeds(cl, (1.0, 100.0), method="reduced", cutoff_hz=3000.0)
    assert got.method == "reduced" and len(got.crossings) == len(ref.crossings) == 1
    # achieved 2e-13 relative (16.6202378489 rad/s)
    assert got.crossings[0].speed == pytest.approx(ref.crossings[0].speed, rel=1e-11)


def test_lanczos_with_negative_stiffness_modes_against_closed_form():
    """A sparse fixed-free chain (1100 DOF: the Lanczos path) softened by ``c M`` so that its
    three lowest modes have negative stiffness (indefinite ``K0``): eigenvalues
    ``4 (k/m) sin^2((2j - 1) pi / (2 (2n + 1))) - c`` in closed form."""
    n, k, m = 1100, 1e6, 0.5
    j = np.arange(1, n + 1)
    lam = 4 * k / m * np.sin((2 * j - 1) * math.pi / (2 * (2 * n + 1))) ** 2
    c = 0.5 * (lam[2] + lam[3])
    main_ = np.full(n, 2 * k)
    main_[-1] = k
    K = scipy.sparse.diags([main_, -k * np.ones(n - 1), -k * np.ones(n - 1)], [0, 1, -1],
                           format="csr") - c * m * scipy.sparse.identity(n, format="csr")
    M = m * scipy.sparse.identity(n, format="csr")
    fam = brakectl.SpeedFamily.from_terms({"M": M, "C0": 1e-3 * M, "K0": K})
    w = lam - c
    f = np.sign(w) * np.sqrt(np.abs(w)) / (2 * math.pi)
    modes = undamped_modes(fam, 0.5 * (f[19] + f[20]))
    assert modes.count == 20 and np.sum(modes.frequencies_hz < 0) == 3
    # achieved 3.3e-12 Hz absolute on the softened lowest modes (|f| 1.1..1.9 Hz), 2.8e-12
    # relative on the others (K's condition ~ n^2)
    np.testing.assert_allclose(modes.frequencies_hz, f[:20], rtol=1e-11, atol=1e-11)


def test_enrich_keeps_a_direction_down_to_rounding_and_drops_one_in_the_span():
    """``_enrich`` against explicit linear algebra: a vector in the span adds nothing; one
    with a 1e-10 component out of the span adds exactly that direction (M-normalised)."""
    from brakectl.stability.engines.reduced_scan import _enrich

    rng = np.random.default_rng(0)
    n = 50
    R = rng.standard_normal((n, n))
    M = R @ R.T + n * np.eye(n)  # symmetric positive definite
    L = np.linalg.cholesky(M)
    Q = np.linalg.qr(rng.standard_normal((n, 6)))[0]
    B = scipy.linalg.solve_triangular(L.T, Q)  # B^T M B = I
    V, u = B[:, :5], B[:, 5]
    x = V @ rng.standard_normal(5)
    assert _enrich(V, M, [x + 0j]).shape[1] == 5
    W = _enrich(V, M, [x + 1e-10 * u + 1j * x])
    assert W.shape[1] == 6
    np.testing.assert_allclose(W.T @ M @ W, np.eye(6), atol=1e-14)  # achieved 4.4e-16
    # the new column is +-u: achieved 3.3e-12 (the 1e-10 component, after two passes)
    assert abs(abs(float(W[:, 5] @ M @ u)) - 1) < 1e-10


def test_a_cutoff_below_the_band_is_refused():
    """The band's modes above the cutoff would be missing from the basis: one line."""
    fam = _coupled_with_divergence()
    with pytest.raises(ValueError, match="below the band's upper end") as err:
        brakectl.critical_speeds(fam, (1.0, 100.0), method="reduced", cutoff_hz=1500.0,
                                 frequency_band=(1000.0, 2000.0))
    assert "\n" not in str(err.value)


def test_boundary_over_a_factor_of_a_large_sparse_model_takes_the_reduced_path():
    """stability_boundary with cutoff_hz on a 154-DOF sparse model: every member on the reduced
    path; the member at friction 1.1 against the dense certified scan of that member (an
    independent algorithm: the whole state matrix, no modal basis)."""
    fam, _ = brakectl.hidden_brakes(2, 150, seed=9, sparse=True)
    base = {k: getattr(fam, k) for k in ("M", "C0", "G", "K0", "K2")}
    fam = brakectl.SpeedFamily.from_terms(base, {"friction": {"C1": fam.C1}}, {"friction": 1.0})
    b = brakectl.stability_boundary(fam, "friction", [0.9, 1.1], (1.0, 1e3), progress=False,
                                    cutoff_hz=16000.0)
    assert [r.method for r in b.results] == ["reduced", "reduced"]
    ref = brakectl.critical_speeds(fam.with_value("friction", 1.1), (1.0, 1e3), method="scan")
    got = b.results[1]
    assert len(got) == len(ref) > 0
    # achieved: 3.0e-14 relative (both solve the full model's crossing equations)
    assert [c.speed for c in got] == pytest.approx([c.speed for c in ref], rel=1e-13)
    assert [c.direction for c in got] == [c.direction for c in ref]


def test_mixed_sparse_and_dense_storage():
    """A family with some matrices sparse and some dense (a model file's missing matrix is a
    dense zero) on the reduced path, against the dense certified scan of the same model (it
    raised AttributeError on the dense ones before)."""
    fam, _ = brakectl.hidden_brakes(2, 150, seed=9, sparse=True)
    mixed = brakectl.SpeedFamily(M=fam.M, C0=fam.C0.toarray(), C1=fam.C1, G=fam.G, K0=fam.K0,
                                 K2=np.zeros((fam.n, fam.n)))
    got = brakectl.critical_speeds(mixed, (1.0, 1e3), cutoff_hz=16000.0)
    ref = brakectl.critical_speeds(mixed, (1.0, 1e3), method="scan")
    assert got.method == "reduced" and len(got) == len(ref) > 0
    # achieved: 2.3e-14 relative
    assert [c.speed for c in got] == pytest.approx([c.speed for c in ref], rel=1e-13)
