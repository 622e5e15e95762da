"""The reduced path checks the full model's unstable count along the range, and every crossing
it reports is one of the full model to the documented backward error.

Models: a 2-DOF paper brake whose poles lie above the cutoff (so the modal basis cannot carry
its instability), one stable mode below it, and stable high modes, mixed by a random
congruence (dense or sparse banded); its crossings are exactly the brake's. References, none
through the reduced path:

* the brake's crossings from the 50-digit mpmath roots of its Hurwitz numerator
  (``reference_crossings``, which imports nothing of brakectl);
* numpy eigenvalues of the full state matrix, built here from the family's matrices;
* the dense certified scan of a small coupled model (``method="scan"``: every eigenvalue of
  the whole state matrix, no modal basis);
* backward errors recomputed here from the full matrices with numpy / scipy.sparse.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.linalg
import scipy.sparse
from reference_crossings import reference_crossings
from threadpoolctl import threadpool_limits

import brakectl
from brakectl.stability.certification import CertificationError

NAMES = ("M", "C0", "C1", "G", "K0", "K2")
RANGE = (1.0, 1e3)


@pytest.fixture(scope="module")
def window_brake():
    """A brake with poles near 800-960 Hz, unstable only between 38.3 and 936.3 rad/s: the
    unstable count of a model holding it is 0 at both ends of 1..1000 rad/s and at its
    geometric middle (31.6 rad/s)."""
    _, (p, _) = brakectl.hidden_brakes(2, 0, seed=2)
    ref = reference_crossings(dataclasses.asdict(p.brake), p.model, *RANGE)
    assert [c.direction for c in ref] == ["destabilising", "stabilising"]
    assert 32 < ref[0].speed < 40 and 900 < ref[1].speed < 1000
    return p, ref


def mixed(p, n_extra: int, seed: int, sparse: bool) -> brakectl.SpeedFamily:
    """The brake, one 300 Hz mode (damping ratio 0.05) and ``n_extra - 1`` modes of
    16..160 kHz, mixed by ``T^T (.) T`` (dense: ``I + 0.3 G / sqrt(n)`` after a permutation;
    sparse: unit upper triangular with three random bands after one, ``det T = 1``)."""
    rng = np.random.default_rng(seed)
    fb = brakectl.brake_family(p)
    w = 2 * math.pi * np.concatenate([[300.0], np.geomspace(1.6e4, 1.6e5, n_extra - 1)])
    zeta = np.concatenate([[0.05], rng.uniform(0.01, 0.2, n_extra - 1)])
    m = np.exp(rng.uniform(*np.log(sorted(np.diag(fb.K0))), n_extra)) / w**2
    extra = {"M": m, "C0": 2 * zeta * m * w, "K0": m * w**2}
    n = n_extra + 2
    P = np.eye(n)[rng.permutation(n)]
    if sparse:
        E = scipy.sparse.diags([0.3 * rng.standard_normal(n - k) for k in (1, 2, 3)],
                               [1, 2, 3], shape=(n, n))
        T = scipy.sparse.csr_matrix(P.T) @ (scipy.sparse.identity(n) + E)
        blocks = {k: scipy.sparse.block_diag([getattr(fb, k), scipy.sparse.diags(
            extra.get(k, np.zeros(n_extra)))], format="csr") for k in NAMES}
        mats = {k: (T.T @ blocks[k] @ T).tocsr() for k in NAMES}
    else:
        T = P.T @ (np.eye(n) + 0.3 * rng.standard_normal((n, n)) / math.sqrt(n))
        mats = {k: T.T @ scipy.linalg.block_diag(getattr(fb, k), np.diag(
            extra.get(k, np.zeros(n_extra)))) @ T for k in NAMES}
    mats["M"] = 0.5 * (mats["M"] + mats["M"].T)
    return brakectl.SpeedFamily(**mats)


def unstable(fam, s) -> int:
    """Unstable poles: numpy eigenvalues of ``[[0, I], [-M^-1 K, -M^-1 C]]`` built here."""
    M, C0, C1, G, K0, K2 = (np.asarray(X.toarray() if scipy.sparse.issparse(X) else X)
                            for X in (getattr(fam, k) for k in NAMES))
    return int(np.sum(eigenvalues(M, C0 + C1 / s + s * G, K0 + s**2 * K2).real > 0))


def eigenvalues(M, C, K) -> np.ndarray:
    """numpy eigenvalues of ``[[0, I], [-M^-1 K, -M^-1 C]]`` (one BLAS thread: on a loaded
    machine OpenBLAS's waiting threads make a 400 x 400 one take seconds)."""
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    with threadpool_limits(limits=1, user_api="blas"):
        return np.linalg.eigvals(A)


def backward_error(fam, speed, omega, v) -> float:
    """``|Q(i omega, s) v|_1 / ((omega^2 |M|_1 + omega |C|_1 + |K|_1) |v|_1)`` from the
    family's own matrices, for comparison with the documented bound 1e-12."""
    M, C0, C1, G, K0, K2 = (scipy.sparse.csr_matrix(getattr(fam, k)) for k in NAMES)
    C = C0 + C1 / speed + speed * G
    K = K0 + speed**2 * K2
    r = -(omega**2) * (M @ v) + 1j * omega * (C @ v) + K @ v

    def norm(X):
        return float(abs(X).sum(axis=0).max())

    return float(np.linalg.norm(r, 1) / ((omega**2 * norm(M) + omega * norm(C) + norm(K))
                                         * np.linalg.norm(v, 1)))


def assert_brake_crossings(got, fam, ref):
    assert got.method == "reduced"
    assert [c.direction for c in got.crossings] == [c.direction for c in ref], got.summary
    for c, r in zip(got.crossings, ref, strict=True):
        # achieved: 1.6e-14 (200 DOF dense), 1.7e-14 (602 DOF sparse) relative; 1.06e-12 for
        # the near-cutoff case in a plain process since the numpy Newton solves crossings
        # (1.6e-14 under xdist): within the 1e-9, a doubt noted on issue 19
        assert c.speed == pytest.approx(r.speed, rel=2e-12)
        assert c.frequency_hz == pytest.approx(r.frequency_hz, rel=1e-12)
        assert backward_error(fam, c.speed, 2 * math.pi * c.frequency_hz, c.mode_shape) < 1e-13


@pytest.mark.parametrize("n", [200, 300], ids=["dense-count", "near-cutoff-count"])
def test_an_instability_above_the_cutoff_between_stable_ends_is_found(window_brake, n):
    """The case of issue 17: 200 DOF, cutoff 550 Hz keeps one mode, the full model is stable
    at both ends and in the middle of the range but unstable in 38..936 rad/s. The basis used to
    answer "stable throughout"; the count checks along the range (all poles at 200 DOF, the
    poles near the cutoff inside the range at 300 DOF) enlarge it with the full model's
    unstable mode shape and the brake's two crossings are reported."""
    p, ref = window_brake
    fam = mixed(p, n - 2, seed=0, sparse=False)
    assert fam.n == n
    checks = ((RANGE[0], 0), (math.sqrt(RANGE[0] * RANGE[1]), 0), (100.0, 2), (RANGE[1], 0))
    for s, count in checks if n == 200 else checks[2:3]:  # the brake's counts, by numpy
        assert unstable(fam, s) == count
    got = brakectl.critical_speeds(fam, RANGE, cutoff_hz=550.0)
    assert got.reduction["modes"] == 1 and got.reduction["basis"] > 1
    assert_brake_crossings(got, fam, ref)
    assert got.unstable_poles == (0, 0)


def test_the_count_check_refuses_when_the_basis_may_not_grow(window_brake, monkeypatch):
    """With a single scan allowed the basis cannot be enlarged: the count check is what
    refuses, in one line that says what to do (``method="reduced"``: ``auto`` would scan the
    whole model after the refusal)."""
    import brakectl.stability.engines.reduced_scan as reduced_scan

    monkeypatch.setattr(reduced_scan, "_MAX_ROUNDS", 1)
    p, _ = window_brake
    fam = mixed(p, 198, seed=0, sparse=False)
    with pytest.raises(CertificationError, match="raise the cutoff") as err:
        brakectl.critical_speeds(fam, RANGE, cutoff_hz=550.0, method="reduced")
    msg = str(err.value)
    assert "\n" not in msg and "2 unstable poles" in msg and "has 0" in msg


def test_above_500_dof_the_poles_near_the_cutoff_are_counted(window_brake):
    """602 DOF, sparse: the shift-invert count of the poles nearest i 2 pi cutoff finds the
    brake's unstable pair (numpy: 2 unstable poles at 100 rad/s, none at the range ends)."""
    p, ref = window_brake
    fam = mixed(p, 600, seed=1, sparse=True)
    assert fam.is_sparse and fam.n == 602
    assert unstable(fam, 100.0) == 2  # and none at the ends: the brake's, as above
    got = brakectl.critical_speeds(fam, RANGE, method="reduced", cutoff_hz=550.0)
    assert got.reduction["modes"] == 1
    assert_brake_crossings(got, fam, ref)


def test_poles_near_a_shift_against_numpy_eigenvalues(window_brake):
    """The full model's poles nearest a shift on the axis (shift-invert Arnoldi through one
    LU of ``Q``) are the nearest of numpy's eigenvalues of the whole state matrix."""
    from brakectl.stability.engines.reduced_scan import _Full

    p, _ = window_brake
    for sparse in (False, True):
        fam = mixed(p, 98, seed=2, sparse=sparse)
        sigma = 2j * math.pi * 550.0
        with threadpool_limits(limits=1, user_api="blas"):  # as inside the reduced path
            got = _Full(fam).poles_near(sigma, 100.0, 12)
        d = fam.dense()
        w = eigenvalues(d.M, d.C0 + d.C1 / 100.0 + 100.0 * d.G, d.K0 + 1e4 * d.K2)
        want = w[np.argsort(np.abs(w - sigma))[:12]]
        got = got[np.argsort(np.abs(got - sigma))]
        # achieved 4e-13 relative (the 16 kHz poles' damping is resolved to 1e-12 of them)
        np.testing.assert_allclose(got, want, rtol=1e-10)


def test_every_reported_crossing_meets_the_documented_backward_error():
    """64 DOF, two hidden brakes coupled to the modes above the cutoff by 1e-8: the modal
    basis alone gives crossings with full-model backward errors between 1e-12 and 1e-11
    (computed here), so only the repair brings them below the documented 1e-12; speeds
    against the dense certified scan of the whole model."""
    from brakectl.models.reduction import undamped_modes

    fam, _ = brakectl.hidden_brakes(2, 60, seed=9, coupling=1e-8)
    cutoff = 16000.0
    V = undamped_modes(fam, cutoff).vectors
    red = brakectl.critical_speeds(fam.project(V), RANGE, method="scan")
    raw = [backward_error(fam, c.speed, 2 * math.pi * c.frequency_hz, V @ c.mode_shape)
           for c in red.crossings]
    assert len(raw) == 2 and all(1e-12 < e < 1e-11 for e in raw), raw
    got = brakectl.critical_speeds(fam, RANGE, method="reduced", cutoff_hz=cutoff)
    ref = brakectl.critical_speeds(fam, RANGE, method="scan")
    assert got.reduction["rounds"] >= 2
    eta = [backward_error(fam, c.speed, 2 * math.pi * c.frequency_hz, c.mode_shape)
           for c in got.crossings]
    assert max(eta) < 1e-12  # achieved 2e-16
    # the reported bound is the largest backward error, recomputed here (rounding level: to
    # within a factor of a few)
    assert 0.2 < got.reduction["backward_error"] / max(eta) < 5
    assert len(got.crossings) == len(ref.crossings) == 2
    for c, r in zip(got.crossings, ref.crossings, strict=True):
        assert c.direction == r.direction
        # achieved 5e-13 at the shallow crossing near 17 rad/s, 1e-15 at the other
        assert c.speed == pytest.approx(r.speed, rel=2e-12)
        assert c.growth_slope == pytest.approx(r.growth_slope, rel=1e-9)


@pytest.mark.parametrize("sparse", [False, True], ids=["dense", "sparse"])
def test_the_backward_error_is_tisseurs_on_any_vector(window_brake, sparse):
    """``_Full.backward_error`` (what the repair tolerance and the reported bound are measured
    in) against the formula evaluated here with numpy on random complex vectors and poles,
    away from any eigenvalue (so both are far above rounding)."""
    from brakectl.stability.engines.reduced_scan import _Full

    p, _ = window_brake
    fam = mixed(p, 48, seed=3, sparse=sparse)
    d = fam.dense()
    full = _Full(fam)
    rng = np.random.default_rng(5)
    for lam, s in ((2j * math.pi * 900.0, 50.0), (-30.0 + 2e4j, 3.0), (-5.0, 700.0)):
        x = rng.standard_normal(fam.n) + 1j * rng.standard_normal(fam.n)
        M, C, K = d.M, d.C0 + d.C1 / s + s * d.G, d.K0 + s**2 * d.K2
        r = lam**2 * (M @ x) + lam * (C @ x) + K @ x
        scale = (abs(lam) ** 2 * np.abs(M).sum(axis=0).max() + abs(lam) * np.abs(C).sum(
            axis=0).max() + np.abs(K).sum(axis=0).max())
        want = np.abs(r).sum() / (scale * np.abs(x).sum())
        assert full.backward_error(lam, s, x) == pytest.approx(want, rel=1e-12)


@pytest.mark.parametrize("lo, hi, cuts", [
    (1.0, 1e3, []),
    (1.0, 1e3, [1.5, 1.6, 1.7, 40.0, 10.0 ** 1.5]),  # three in one grid cell; one on the grid
    (2.0, 2.5, [2.2]),
])
def test_checkpoints_cover_every_stretch_between_crossings(lo, hi, cuts):
    """The checkpoints' contract (docs/stability.md, "Large models"): both ends, at least
    two per decade (no gap wider than a factor 10^0.5), one strictly inside every stretch
    between neighbouring crossings, none within 1e-6 (relative) of a crossing."""
    from brakectl.stability.engines.reduced_scan import checkpoints

    got = checkpoints(lo, hi, cuts)
    assert got == sorted(got) and got[0] == lo and got[-1] == hi
    assert all(b / a <= 10 ** 0.5 * (1 + 1e-12) for a, b in zip(got, got[1:], strict=False) if
               not any(a < c < b for c in cuts))
    edges = [lo, *sorted(cuts), hi]
    for a, b in zip(edges, edges[1:], strict=False):
        assert any(a < s < b for s in got), (a, b)
    assert all(abs(s - c) > 1e-6 * c for s in got for c in cuts)
