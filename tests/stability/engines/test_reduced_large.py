"""The reduced path (``method="reduced"``) on models with many modes below the cutoff (issue 19):
:func:`brakectl.hidden_brakes` with extra modes from 10 kHz up, so that about a sixth of them
lie below the 16 kHz cutoff and the reduced model itself is large.

References:

* crossings: the union of the hidden brakes' own, from the 50-digit mpmath roots of each
  2-DOF brake's Hurwitz numerator typed from the model spec (``reference_crossings``, which
  imports nothing of brakectl); the congruence keeps the eigenvalues, and the extra modes are
  stable speed-independent oscillators, so these are the family's crossings exactly; unstable
  counts at the ends: the sum of the brakes' (numpy eigenvalues of each spec-typed block);
* the reduced poles near the cutoff: scipy's eigenvalues of the reduced state matrix, built
  here from the reduced family's quadratic matrices.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.linalg
from reference_crossings import reference_crossings, unstable_count
from threadpoolctl import threadpool_limits

import brakectl

RANGE = (1.0, 1e3)  # rad/s, hidden_brakes' default: every brake crosses inside it
CUTOFF = 16000.0  # Hz: twice the default band's upper end (8 kHz)
RTOL = 1e-9  # the accuracy for every crossing


@pytest.fixture(scope="module")
def many_modes():
    """464 DOF, sparse: 2 brakes and 460 extra modes log-uniform in 10..200 kHz."""
    return brakectl.hidden_brakes(2, 460, seed=5, sparse=True, extra_hz=(1e4, 2e5))


def state_matrix(fam, s) -> np.ndarray:
    d = fam.dense()
    C = d.C0 + d.C1 / s + s * d.G + s**2 * d.C2
    K = d.Km1 / s + d.K0 + s * d.K1 + s**2 * d.K2
    n = d.n
    return np.block([[np.zeros((n, n)), np.eye(n)],
                     [-np.linalg.solve(d.M, K), -np.linalg.solve(d.M, C)]])


def test_the_reduced_poles_in_the_count_disc_are_all_of_them(many_modes):
    """The count check's reduced poles within the disc about ``i 2 pi cutoff`` (shift-invert
    Arnoldi, enlarged until the farthest lies outside) are exactly scipy's eigenvalues of the
    reduced state matrix in that disc."""
    from brakectl.models.reduction import undamped_modes
    from brakectl.stability.engines.reduced_scan import _Full, _poles_within

    fam, _ = many_modes
    red = fam.project(undamped_modes(fam, CUTOFF).vectors)
    assert red.n > 60  # above REDUCED_DENSE_MAX_DOF: the Arnoldi branch
    sigma = 2j * math.pi * CUTOFF
    for s, radius in ((3.0, 2 * math.pi * 1500.0), (300.0, 2 * math.pi * 4000.0)):
        with threadpool_limits(limits=1, user_api="blas"):
            got = _poles_within(red, _Full(red), sigma, s, radius)
        w = scipy.linalg.eigvals(state_matrix(red, s))
        want = np.sort_complex(w[np.abs(w - sigma) < radius])
        assert len(want) >= 4
        assert len(got) == len(want)
        # achieved: 7e-15 (4 poles in the disc), 3.3e-11 (37, Arnoldi asked for 64) of |sigma|
        assert np.abs(np.sort_complex(got) - want).max() <= 1e-10 * abs(sigma)


@pytest.mark.parametrize("inner", ["scan", "block"])
def test_many_modes_below_the_cutoff_give_the_brakes_crossings(many_modes, inner, monkeypatch):
    """The reduced model (80 modes, 160 states) scanned by the dense interval scan, and by the
    block scan (its threshold lowered below 160 states, as for a reduced model with hundreds
    of modes)."""
    from brakectl.stability.engines import block_scan

    fam, brakes = many_modes
    calls = []
    original = block_scan.block_scan_crossings

    def counted(*args):
        calls.append(args[0].n)
        return original(*args)

    monkeypatch.setattr(block_scan, "block_scan_crossings", counted)
    if inner == "block":
        monkeypatch.setattr(block_scan, "BLOCK_ABOVE_STATES", 100)
    res = brakectl.critical_speeds(fam, RANGE, cutoff_hz=CUTOFF)
    assert res.method == "reduced" and res.reduction["modes"] > 50
    assert calls == ([res.reduction["basis"]] if inner == "block" else [])
    ref = sorted((c for p in brakes
                  for c in reference_crossings(dataclasses.asdict(p.brake), p.model, *RANGE)),
                 key=lambda c: c.speed)
    assert len(res.crossings) == len(ref) >= 2
    for c, r in zip(res.crossings, ref, strict=True):
        # achieved: 6e-14 in speed, 1.3e-16 in frequency (the 80-mode reduction; block 7e-15)
        assert abs(c.speed - r.speed) <= RTOL * r.speed
        assert abs(2 * math.pi * c.frequency_hz - r.omega) <= RTOL * r.omega
        assert c.direction == r.direction
    ends = tuple(sum(unstable_count(dataclasses.asdict(p.brake), p.model, s) for p in brakes)
                 for s in RANGE)
    assert tuple(res.unstable_poles) == ends
