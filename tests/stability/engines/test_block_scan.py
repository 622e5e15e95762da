"""The certified block scan (``method="block"``, :mod:`brakectl.stability.engines.block_scan`).

References:

* in-band hidden families (:func:`brakectl.hidden_brakes`, extra modes inside the band,
  gyroscopic pairs): the union of the hidden brakes' crossings from the 50-digit Hurwitz
  roots of each 2-DOF brake typed from the model spec (``reference_crossings``, which imports
  nothing of brakectl), their unstable counts from numpy eigenvalues of the spec-typed blocks;
* a weakly coupled family (crossings no longer the brakes'): the dense certified scan
  (``method="scan"``), a different algorithm (a full eigen-decomposition at every sample);
* the far bound: the quantities it bounds computed directly, by numpy, from the full matrix
  in the anchor's basis (``X^-1 A(s) X``), at speeds and axis points of the interval;
* a pole on the axis at every speed: no certificate can exist, so the scan must refuse.
"""

from __future__ import annotations

import numpy as np
import pytest
from reference_crossings import assert_crossings, brakes_reference

import brakectl
from brakectl.models.state_family import StateFamily
from brakectl.stability.certification import CertificationError
from brakectl.stability.engines import block_scan as bs
from brakectl.stability.engines.interval_certificate import Parts

RTOL = 1e-9  # the issue's accuracy for every crossing
RANGE = (0.5, 3000.0)  # rad/s, as the issue's F400
INBAND = {"seed": 19, "speed_range": RANGE, "frequency_band": (30.0, 5000.0),
          "extra_hz": (50.0, 5000.0)}


@pytest.fixture(scope="module")
def f68():
    """4 brakes + 60 in-band extra modes in gyroscopic pairs: 68 DOF, 136 states (a small
    F400: same seed, band and range)."""
    return brakectl.hidden_brakes(4, 60, gyroscopic=0.05, **INBAND)


def test_in_band_family_over_the_issue_range(f68):
    fam, brakes = f68
    ref, ends = brakes_reference(brakes, *RANGE)
    res = brakectl.critical_speeds(fam, RANGE, method="block")
    assert res.method == "block"
    # achieved: about 3e-11 relative (the Newton solve on the mixed 68-DOF model)
    assert_crossings(res.crossings, ref)
    assert tuple(res.unstable_poles) == ends and len(ref) == 4


def test_the_block_is_small_and_anchors_few(f68):
    """What the engine is for: far fewer full decompositions than samples, near blocks much
    smaller than the model (no timing asserted: the counts of work), on the high speeds
    where the extra poles move most; the end counts are the brakes'."""
    fam, brakes = f68
    lo, hi = 100.0, 3000.0
    scan = bs.block_scan(fam.dense(), lo, hi)
    ref, ends = brakes_reference(brakes, lo, hi)
    assert scan.crossings == () and ref == [] and scan.ends == ends
    assert scan.dense_pieces == 0
    assert scan.anchors < scan.near_samples / 10


def test_fast_extras_and_a_sub_range():
    """Extra poles moving four times as fast (``gyroscopic=0.2``), on a range whose ends lie
    between crossings (counts at the ends nonzero)."""
    fam, brakes = brakectl.hidden_brakes(3, 50, gyroscopic=0.2, **INBAND)
    lo, hi = 3.0, 400.0
    ref, ends = brakes_reference(brakes, lo, hi)
    res = brakectl.critical_speeds(fam, (lo, hi), method="block")
    assert_crossings(res.crossings, ref)
    assert tuple(res.unstable_poles) == ends and len(ref) >= 2


def test_weakly_coupled_family_against_the_dense_scan():
    fam, _ = brakectl.hidden_brakes(2, 50, gyroscopic=0.05, coupling=0.02, **INBAND)
    lo, hi = 1.0, 200.0
    dense = brakectl.critical_speeds(fam, (lo, hi), method="scan")
    res = brakectl.critical_speeds(fam, (lo, hi), method="block")
    assert len(dense.crossings) >= 2
    assert [c.speed for c in res.crossings] == pytest.approx(
        [c.speed for c in dense.crossings], rel=RTOL)
    assert [c.direction for c in res.crossings] == [c.direction for c in dense.crossings]
    assert tuple(res.unstable_poles) == tuple(dense.unstable_poles)


def test_far_bound_holds_against_the_full_matrix(f68):
    """For speeds in the interval and points ``i omega`` of the axis (at the far
    eigenvalues' frequencies, where the far resolvent is largest), from the full matrix
    ``T = X^-1 A(s) X`` by numpy: ``|T_jl| <= B_jl`` off the diagonal, the centres ``T_jj``
    at least ``m_j`` from the half-axis, and the Schur term ``|T_NF (z - T_FF)^-1 T_FN|
    <= P`` entrywise (to the rounding of ``T`` itself)."""
    fam, _ = f68
    parts = Parts.of(fam.dense())
    lo, hi = 1650.0, 1950.0  # a long interval at high speed: a real near/far split
    an = bs.anchor(parts, 1800.0)
    blk = bs.block(an, lo, hi, kmax=parts.size)
    m, B = bs.far_margins(an, lo, hi)
    near = blk.near
    far = np.setdiff1d(np.arange(parts.size), near)
    assert 0 < len(near) < parts.size / 3
    Y = np.linalg.inv(an.X)
    worst = 0.0
    for s in np.linspace(lo, hi, 5):
        A = parts.state_matrix(s)
        T = Y @ A @ an.X
        # the rounding of a triple product: cond(X) is about 5e4 here, so T (and the
        # anchor's R0) are known to about 1e-10 absolute, far below every margin
        noise = 4 * len(T) * np.finfo(float).eps * (np.abs(Y) @ np.abs(A) @ np.abs(an.X))
        # and of the inverse: numpy's complex Y here, the anchor's real one (block_scan's
        # _real_anchor) there; X^-1 = (I - delta)^-1 Y with delta = I - Y X, so T is
        # X^-1 A X to |delta| |T| (about 1e-12 relative here)
        noise += np.abs(np.eye(len(Y)) - Y @ an.X) @ np.abs(T)
        off = np.abs(T)
        np.fill_diagonal(off, 0.0)
        assert np.all(off <= B + noise)
        d = np.diagonal(T)[far]
        dist = np.where(d.imag >= 0, np.abs(d.real), np.abs(d))  # to {i omega, omega >= 0}
        assert np.all(dist >= m[far] * (1 - 1e-12))
        for w in np.abs(an.w[far].imag[::7]):
            z = 1j * w
            TFF = T[np.ix_(far, far)]
            phi = T[np.ix_(near, far)] @ np.linalg.solve(z * np.eye(len(far)) - TFF,
                                                         T[np.ix_(far, near)])
            assert np.all(np.abs(phi) <= blk.extra + 1e-9 * blk.extra.max())
            worst = max(worst, float((np.abs(phi) / blk.extra).max()))
    assert worst > 1e-3  # the bound is exercised, not vacuous (achieved: about 0.1)


def test_block_failure_falls_back_to_the_dense_scan(f68, monkeypatch):
    """Where no near block can be formed (forced here on 15.5..16.5 rad/s, where two of the
    brakes cross), the pieces go to the dense scan and the answer is unchanged."""
    fam, brakes = f68
    real_block = bs.block

    def no_block(an, lo, hi, kmax):
        return None if lo < 16.5 and hi > 15.5 else real_block(an, lo, hi, kmax)

    monkeypatch.setattr(bs, "block", no_block)
    monkeypatch.setattr(bs, "_SMALLEST", 0.02)
    lo, hi = 12.0, 20.0
    scan = bs.block_scan(fam.dense(), lo, hi)
    ref, ends = brakes_reference(brakes, lo, hi)
    assert scan.dense_pieces > 0
    assert [c.value for c in scan.crossings] == pytest.approx([c.speed for c in ref],
                                                             rel=RTOL)
    assert scan.ends == ends


def test_a_pole_on_the_axis_is_refused():
    """An undamped oscillator (poles +-10i at every speed) added to a family: nothing can
    be certified, so the block scan (through its dense fallback) raises."""
    fam, _ = brakectl.hidden_brakes(1, 6, gyroscopic=0.05, **INBAND)
    parts = Parts.of(fam.dense())
    N = parts.size

    def grow(A, extra):
        out = np.zeros((N + 2, N + 2))
        out[:N, :N] = A
        out[N:, N:] = extra
        return out

    terms = []
    for t in parts.terms:  # the full matrices of A1, A2, A3 from their nonzero blocks
        T = np.zeros((N, N))
        if t is not None:
            T[t[0], t[2]] = t[1]
        terms.append(grow(T, np.zeros((2, 2))))
    osc = np.array([[0.0, 10.0], [-10.0, 0.0]])
    sf = StateFamily(grow(parts.a0, osc), *terms, states=tuple(f"x{i}" for i in range(N + 2)))
    with pytest.raises(CertificationError):
        bs.block_scan(sf, 5.0, 8.0)


def test_a_friction_sweep_by_the_block_scan():
    """The block engine on a sweep's first-order family (``critical_values``' problem): each
    brake's critical friction (its 2-DOF Hurwitz pencil, ``critical_values(p, "mu", ...)``)
    divided by its ``mu``, as ``tests/test_inband_families.py`` takes it."""
    from brakectl.models.sweep import sweep
    from brakectl.stability.engines.table import ENGINES, Problem

    fam, brakes = brakectl.hidden_brakes(3, 24, gyroscopic=0.05, friction_factor=True,
                                         **{**INBAND, "seed": 4, "speed_range": (1.0, 100.0)})
    lo, hi, speed = 0.05, 3.3, 15.6
    own = [(brakectl.critical_values(p, "mu", (lo * p.brake.mu, hi * p.brake.mu), speed=speed),
            p.brake.mu) for p in brakes]
    ref = sorted(c.value / mu for r, mu in own for c in r.crossings)
    run = ENGINES["block"].run(Problem.of_sweep(sweep(fam, "friction", (lo, hi), speed)))
    assert len(ref) == 2
    # achieved: 2.4e-9 relative, as the dense scan (the sweep's Laurent fit in the factor,
    # tests/test_inband_families.py)
    assert [c.value for c in run.crossings] == pytest.approx(ref, rel=5 * RTOL)


# -- what the proof needs, checked where the engine uses it (review of issue 19, sections 1
# and 5: five planted bugs left every answer unchanged and passed the tests above) ----------

SPY_RANGE = (3.0, 20.0)  # rad/s: the four crossings of f68


@pytest.fixture(scope="module")
def spied(f68):
    """``block_scan`` of f68 on ``SPY_RANGE`` with every block it formed, every near sample
    (the ``parts`` and ``extra`` passed to ``sample``) and every ``crossing_radius`` call
    (its sample's speed and the radius) recorded; the engine itself is unchanged."""
    fam, brakes = f68
    blocks, samples, radii = [], [], []
    real_block, real_sample, real_radius = bs.block, bs.sample, bs.crossing_radius

    def block(an, lo, hi, kmax):
        blk = real_block(an, lo, hi, kmax)
        if blk is not None:
            blocks.append(blk)
        return blk

    def sample(parts, s, origin=0, extra=None):
        samples.append((parts, s, extra))
        return real_sample(parts, s, origin, extra)

    def crossing_radius(S, i, **options):
        rho, g = real_radius(S, i, **options)
        radii.append((S.s, rho))
        return rho, g

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(bs, "block", block)
        mp.setattr(bs, "sample", sample)
        mp.setattr(bs, "crossing_radius", crossing_radius)
        scan = bs.block_scan(fam.dense(), *SPY_RANGE)
    return fam, brakes, scan, blocks, samples, radii


def schur_term(T, near, far, z):
    """``|T_NF (z - T_FF)^-1 T_FN|`` of the full matrix ``T`` in the anchor's basis (numpy)."""
    TFF = T[np.ix_(far, far)]
    return np.abs(T[np.ix_(near, far)] @ np.linalg.solve(z * np.eye(len(far)) - TFF,
                                                         T[np.ix_(far, near)]))


def test_near_samples_carry_the_far_bound(spied):
    """Catches the planted bug B1 of the review (near samples taken with ``extra=None``,
    the far modes' Schur term dropped): every near sample is taken on a block's own family
    with that block's bound ``extra``; and that bound dominates the true Schur complement
    ``|T_NF (z - T_FF)^-1 T_FN|``, ``T = X^-1 A(s) X`` computed densely by numpy, at speeds
    of each block's interval and axis points at its near eigenvalues' frequencies (where the
    near discs are tested)."""
    fam, _, scan, blocks, samples, _ = spied
    by_parts = {id(b.parts): b for b in blocks if b.parts is not None}
    assert samples and len(scan.crossings) == 4
    for parts, _, extra in samples:
        blk = by_parts[id(parts)]  # a near sample is always of a block's family
        assert extra is blk.extra
    parts = Parts.of(fam.dense())
    used = {id(p) for p, _, _ in samples}
    worst = 0.0
    for blk in (b for b in blocks if id(b.parts) in used):
        far = np.setdiff1d(np.arange(parts.size), blk.near)
        an = blk.anchor
        Y = np.linalg.inv(an.X)
        for s in (blk.lo, 0.5 * (blk.lo + blk.hi), blk.hi):
            T = Y @ parts.state_matrix(s) @ an.X
            for w in np.abs(an.w[blk.near].imag)[:3]:
                phi = schur_term(T, blk.near, far, 1j * w)
                # rounding of T itself (cond(X) about 1e4..1e5): 1e-9 of the bound's size
                assert np.all(phi <= blk.extra + 1e-9 * blk.extra.max())
                worst = max(worst, float((phi / blk.extra).max()))
    assert worst > 1e-3, worst  # the bound is exercised, not vacuous


def test_a_lost_crossing_is_refused_by_the_count_check(f68, monkeypatch):
    """Catches the planted bug B3 of the review (``_check_counts`` skipped): a certified
    crossing dropped from the record after its interval was covered (the engine losing it
    silently, as a bookkeeping bug would) must make ``block_scan`` itself refuse: the exact
    counts of its anchors (numpy eigenvalues of the full matrix) and the brakes' count at
    the range's end (reference) no longer follow from the crossings found. Only the count
    check guards this; ``critical_speeds``' check of the ends is not on this path."""
    fam, brakes = f68
    ref, ends = brakes_reference(brakes, *SPY_RANGE)
    lost = ref[1].speed  # the second of the four (7.82 rad/s)
    real_use = bs._BlockCover.use

    def use(self, blk, a, b, left, right, depth, c, half, an):
        real_use(self, blk, a, b, left, right, depth, c, half, an)
        self.found = [x for x in self.found if abs(x.value - lost) > 1e-6 * lost]

    monkeypatch.setattr(bs._BlockCover, "use", use)
    with pytest.raises(CertificationError, match="not resolved"):
        bs.block_scan(fam.dense(), *SPY_RANGE)
    assert len(ref) == 4 and ends == (0, 8)


def test_every_crossing_has_a_certified_bracket(spied):
    """Catches the planted bug B4 of the review (a Newton crossing accepted without
    ``crossing_radius``): every returned crossing's bracket is the one ``crossing_radius``
    proved (``rho > 0``) on a sample at the crossing; independently, the bracket has positive
    width, holds exactly one of the hidden brakes' Hurwitz crossings (50 digits, the
    reference), and the unstable count at its ends (numpy eigenvalues of the full matrix)
    changes by the crossing's signed poles."""
    fam, brakes, scan, _, _, radii = spied
    ref, ends = brakes_reference(brakes, *SPY_RANGE)
    assert len(scan.crossings) == len(ref) == 4 and scan.ends == ends
    proved = {s: rho for s, rho in radii if rho > 0}
    A = fam.dense().state_matrix
    for c, r in zip(scan.crossings, ref, strict=True):
        a, b = c.bracket
        assert c.value in proved, c.value
        assert (a, b) == pytest.approx((c.value - proved[c.value] / 2,
                                        c.value + proved[c.value] / 2), rel=1e-15)
        assert a < r.speed < b and b > a
        assert sum(a < q.speed < b for q in ref) == 1
        na, nb = (int(np.sum(np.linalg.eigvals(A(x)).real > 0)) for x in (a, b))
        assert nb - na == c.signed_poles == (2 if r.direction == "destabilising" else -2)


def test_far_rows_are_dominated_on_the_true_matrix(monkeypatch):
    """Catches the planted bug B2 of the review (``_FAR_SHARE = 2.0``). The far exclusion's
    proof takes ``t = 1`` as a Collatz-Wielandt vector: every far row's coupling to the other
    far rows is below its centre's distance to the half-axis ``{i omega, omega >= 0}``, so
    ``(M - B_FF) 1 > 0`` and the Neumann series of ``(z - T_FF)^-1`` converges with the
    rounding bound it uses. Checked here on the true matrix: for every block the scan formed
    (fast extras, ``gyroscopic=0.2``, where far rows are strongly coupled), at nine speeds of
    its interval, from ``T = X^-1 A(s) X`` by numpy, ``sum_{l in F, l != j} |T_jl| <
    dist(T_jj, half-axis)`` for every far row ``j``. Achieved: at most 0.5 of the distance
    (the engine's share); with the planted share 2.0, rows at 1.85 of it are kept far."""
    fam, _ = brakectl.hidden_brakes(3, 50, gyroscopic=0.2, **INBAND)
    blocks = []
    real_block = bs.block

    def block(an, lo, hi, kmax):
        blk = real_block(an, lo, hi, kmax)
        if blk is not None:
            blocks.append(blk)
        return blk

    monkeypatch.setattr(bs, "block", block)
    bs.block_scan(fam.dense(), 50.0, 400.0)
    parts = Parts.of(fam.dense())
    worst, tested = 0.0, 0
    for blk in blocks:
        far = np.setdiff1d(np.arange(parts.size), blk.near)
        Y = np.linalg.inv(blk.anchor.X)
        for s in np.linspace(blk.lo, blk.hi, 9):
            T = Y @ parts.state_matrix(s) @ blk.anchor.X
            d = np.diagonal(T)[far]
            dist = np.where(d.imag >= 0, np.abs(d.real), np.abs(d))
            off = np.abs(T[np.ix_(far, far)])
            np.fill_diagonal(off, 0.0)
            worst = max(worst, float((off.sum(axis=1) / dist).max()))
            tested += 1
    assert tested > 20 and worst < 1.0, worst


def test_auto_takes_the_block_scan_above_its_threshold():
    """Review of issue 19, section 5: every family above was below ``BLOCK_ABOVE_STATES``, so
    ``method="auto"`` never reached the block engine. 2 brakes + 200 in-band extra modes (408
    states), on a sub-range with one crossing (kept quick): ``auto`` runs ``block`` and gives
    the hidden brakes' Hurwitz crossing (50 digits) and their unstable counts at the ends."""
    fam, brakes = brakectl.hidden_brakes(2, 200, gyroscopic=0.05, **INBAND)
    lo, hi = 3.0, 10.0
    assert fam.dense().state_matrix(lo).shape[0] > bs.BLOCK_ABOVE_STATES
    ref, ends = brakes_reference(brakes, lo, hi)
    res = brakectl.critical_speeds(fam, (lo, hi), method="auto")
    assert res.method == "block"
    assert_crossings(res.crossings, ref)
    assert tuple(res.unstable_poles) == ends and len(ref) == 1


def test_far_margins_are_lower_bounds_in_exact_arithmetic(f68):
    """The far margins ``m_j`` are lower bounds of the distance of the centre boxes to the
    half-axis with their rounding included: the boxes recomputed in exact rational
    arithmetic (``fractions``, from the anchor's float ``w``, ``R0``, ``P`` and the
    interval's ends; the coefficient ranges exact) give ``m_j <= exact distance`` for every
    far row. Achieved: the float boxes err by at most about 1.3 eps |c_j| (the engine's slack
    is 8 eps |c_j|; a slack of 0 fails here). The review's planted bug B5 (slack halved to
    4 eps |c_j|) is NOT caught, and cannot be by any exact check: the first-order rounding of
    these sums is at most about 2.5 eps |c_j| (five roundings of unit roundoff eps/2 on
    terms of size at most |c_j|), so the halved slack is still a valid bound; it lowers a
    safety factor, it does not break the proof."""
    from fractions import Fraction as Fr

    fam, _ = f68
    parts = Parts.of(fam.dense())
    for s0, lo, hi in ((1800.0, 1650.0, 1950.0), (10.0, 7.0, 14.0)):
        an = bs.anchor(parts, s0)
        m, _ = bs.far_margins(an, lo, hi)
        S0, L, H = Fr(s0), Fr(lo), Fr(hi)
        ranges = ((1 / H - 1 / S0, 1 / L - 1 / S0), (L - S0, H - S0),
                  (L * L - S0 * S0, H * H - S0 * S0))
        assert np.count_nonzero(m) > parts.size / 2
        for j in np.flatnonzero(m):
            c = an.w[j] + an.R0[j, j]  # the centre at s0 (its float sum is part of the box)
            re = [Fr(an.w[j].real) + Fr(an.R0[j, j].real)] * 2
            im = [Fr(an.w[j].imag) + Fr(an.R0[j, j].imag)] * 2
            for (a, b), P in zip(ranges, an.P, strict=True):
                if P is None:
                    continue
                for box, x in ((re, Fr(P[j, j].real)), (im, Fr(P[j, j].imag))):
                    box[0] += min(a * x, b * x)
                    box[1] += max(a * x, b * x)
            low = re[0] if re[0] > 0 else (-re[1] if re[1] < 0 else Fr(0))
            dist2 = low * low + (im[1] * im[1] if an.mirror and im[1] < 0 else 0)
            assert Fr(m[j]) ** 2 <= dist2, (j, c)


def _complex_anchor(parts, s):
    """The anchor's matrices by the complex route (numpy's complex eigenvectors, their
    complex inverse, complex products of the full matrices): the reference of the real one."""
    A = parts.state_matrix(s)
    w, X = np.linalg.eig(A)
    Y = np.linalg.inv(X)
    N = parts.size
    full = []
    for t in parts.terms:
        T = np.zeros((N, N))
        if t is not None:
            T[t[0], t[2]] = t[1]
        full.append(T)
    return A, w, X, Y, [Y @ T @ X for T in full], full


@pytest.mark.parametrize("kind", ["quadratic", "first order"])
def test_the_real_anchor_is_the_complex_decomposition(f68, kind):
    """The anchor of a real family (real inverse, real projections mapped to the eigenbasis
    by the pair transforms) against the complex route (``_complex_anchor``): the same
    eigenvectors (numpy's), ``P_k = X^-1 A_k X`` and ``X^-1 A X = diag(w) + R0`` to the
    rounding of the complex route itself. On F68 (quadratic: lower-block-row terms) and a
    random real first-order family (full terms, real eigenvalues among the pairs)."""
    if kind == "quadratic":
        parts, s = Parts.of(f68[0].dense()), 900.0
    else:
        rng = np.random.default_rng(7)
        n = 30
        A0, A1, A2, A3 = (rng.standard_normal((n, n)) * c for c in (1.0, 0.3, 0.01, 1e-4))
        parts = Parts.of(StateFamily(A0 - 3 * np.eye(n), A1, A2, A3,
                                     states=tuple(f"x{i}" for i in range(n))))
        s = 5.0
    assert parts.mirror
    an = bs.anchor(parts, s)
    A, w, X, Y, P, full = _complex_anchor(parts, s)
    if kind == "first order":
        assert np.any(w.imag == 0) and np.any(w.imag != 0)
    np.testing.assert_array_equal(an.w, w)
    np.testing.assert_array_equal(an.X, X)
    eps, N = np.finfo(float).eps, parts.size
    # the two routes' inverses differ by their rounding (about cond(X) eps each): the
    # reference's Y, and the real route's T^-1 inv(X_r) (X_r: the real and imaginary parts
    # of X, T^-1 = [[1, -i], [1, i]] / 2 on each pair's rows), so the matrices agree to
    # |I - Y X| |T| + |I - Y_r X| |T| (X^-1 = (I - delta)^-1 Y for delta = I - Y X)
    u = np.flatnonzero(w.imag > 0)
    Xr = X.real.copy()
    Xr[:, u + 1] = X[:, u].imag
    Yr = np.linalg.inv(Xr).astype(complex)
    Yr[u], Yr[u + 1] = 0.5 * (Yr[u] - 1j * Yr[u + 1]), 0.5 * (Yr[u] + 1j * Yr[u + 1])
    delta = np.abs(np.eye(N) - Y @ X) + np.abs(np.eye(N) - Yr @ X)

    def close(mine, ref, M):
        noise = 4 * N * eps * (np.abs(Y) @ np.abs(M) @ np.abs(X)) + delta @ np.abs(ref)
        assert np.all(np.abs(mine - ref) <= 2 * noise)

    close(an.R0 + np.diag(an.w), Y @ A @ X, A)
    for mine, ref, M in zip(an.P, P, full, strict=True):
        assert (mine is None) == (not M.any())
        if mine is not None:
            close(mine, ref, M)
            # achieved: about 1e-12 of the largest entry (cond(X) of about 1e4)
            assert np.abs(mine - ref).max() <= 1e-10 * np.abs(ref).max()


def test_numpy_newton_reaches_the_hidden_brakes_crossings(f68):
    """The block scan's crossing solver (a numpy Newton on the crossing equations) from
    perturbed seeds, on the quadratic family and on its first-order form, against the
    hidden brakes' exact crossings (50-digit Hurwitz roots, ``reference_crossings``)."""
    from brakectl.models.state_family import first_order
    from brakectl.stability.engines.crossing import newton_crossing, null_vectors, qep_matrix

    fam, brakes = f68
    ref, _ = brakes_reference(brakes, *RANGE)
    sf = first_order(fam.dense())
    assert len(ref) == 4
    for r in ref:
        s0, w0 = r.speed * (1 + 1e-3), r.omega * (1 - 3e-4)
        v0, _ = null_vectors(qep_matrix(fam, 1j * w0, s0))
        for family, v in ((fam, v0), (sf, np.concatenate([v0, 1j * w0 * v0]))):
            c = newton_crossing(family, s0, w0, v)
            assert c is not None
            # achieved: about 1e-13 relative (the Newton solve on the mixed 68-DOF model)
            assert abs(c.value - r.speed) <= RTOL * r.speed
            assert abs(c.omega - r.omega) <= RTOL * r.omega
            assert c.residual <= 1e-13
