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

import dataclasses

import numpy as np
import pytest
from reference_crossings import reference_crossings, unstable_count

import brakectl
from brakectl.models.state_family import StateFamily
from brakectl.stability.certification import CertificationError
from brakectl.stability.engines import block_scan as bs
from brakectl.stability.engines.interval_certificate import _Parts

RTOL = 1e-9  # the issue's accuracy for every crossing
RANGE = (0.5, 3000.0)  # rad/s, as the issue's F400
INBAND = {"seed": 19, "speed_range": RANGE, "frequency_band": (30.0, 5000.0),
          "extra_hz": (50.0, 5000.0)}


def brakes_reference(brakes, lo, hi):
    blocks = [(dataclasses.asdict(p.brake), p.model) for p in brakes]
    ref = sorted((c for v, m in blocks for c in reference_crossings(v, m, lo, hi)),
                 key=lambda c: c.speed)
    ends = tuple(sum(unstable_count(v, m, s) for v, m in blocks) for s in (lo, hi))
    return ref, ends


def assert_crossings(found, ref):
    assert len(found) == len(ref), [c.speed for c in found]
    for c, r in zip(found, ref, strict=True):
        assert abs(c.speed - r.speed) <= RTOL * r.speed, (c.speed, r.speed)
        assert abs(2 * np.pi * c.frequency_hz - r.omega) <= RTOL * r.omega
        assert c.direction == r.direction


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
    parts = _Parts.of(fam.dense())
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
    parts = _Parts.of(fam.dense())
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
