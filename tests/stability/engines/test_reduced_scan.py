"""The reduced-model path of ``critical_speeds`` (``method="reduced"``) against independent
references, on large hidden-brake families (:func:`brakectl.hidden_brakes`).

References:

* ``coupling = 0``: the union of the hidden 2-DOF brakes' crossings, each from the 50-digit
  mpmath roots of its Hurwitz numerator (``reference_crossings``, which imports nothing of
  brakectl), and the sum of the brakes' unstable counts (numpy eigenvalues of each typed 2x2
  block). The congruence leaves the eigenvalues unchanged, so these are the family's exactly.
* ``coupling > 0``: the dense certified interval scan of the whole family
  (``method="scan"``: every eigenvalue of the full state matrix at every sample, no modal
  basis) — a different algorithm.
* the mode shapes: the residual of the full quadratic matrix ``Q(i omega, s) v``, built here
  from the family's matrices with numpy / scipy.sparse.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.sparse
from reference_crossings import reference_crossings, unstable_count

import brakectl

RANGE = (1.0, 1e3)  # rad/s, hidden_brakes' default: every brake crosses inside it
BAND = (500.0, 8000.0)  # Hz, hidden_brakes' default: every brake pole lies inside it


def block_reference(brakes, lo, hi):
    """The brakes' crossings (50-digit reference), in increasing speed."""
    return sorted((c for p in brakes
                   for c in reference_crossings(dataclasses.asdict(p.brake), p.model, lo, hi)),
                  key=lambda c: c.speed)


def block_unstable(brakes, s) -> int:
    return sum(unstable_count(dataclasses.asdict(p.brake), p.model, s) for p in brakes)


def residual(family, speed, omega, v) -> float:
    """``|Q(i omega, s) v| / ((omega^2 |M| + omega |C| + |K|) |v|)`` (1-norms), from the
    family's own matrices (sparse or dense), not from the path's code."""
    def mat(X):
        return scipy.sparse.csr_matrix(X)

    M, C0, C1, G, K0, K2 = (mat(getattr(family, k)) for k in ("M", "C0", "C1", "G", "K0", "K2"))
    C = C0 + C1 / speed + speed * G
    K = K0 + speed**2 * K2
    r = -(omega**2) * (M @ v) + 1j * omega * (C @ v) + K @ v

    def norm(X):
        return float(abs(X).sum(axis=0).max())

    scale = omega**2 * norm(M) + omega * norm(C) + norm(K)
    return float(np.linalg.norm(r, 1) / (scale * np.linalg.norm(v, 1)))


def assert_blocks(result, family, brakes, lo, hi, rel, rel_hz):
    """``result`` has exactly the brakes' crossings (speed to ``rel``, frequency to ``rel_hz``,
    same directions), full-length mode shapes with a full-model residual at rounding level,
    and the sum of the brakes' unstable counts at the range ends."""
    ref = block_reference(brakes, lo, hi)
    assert len(result.crossings) == len(ref), result.summary
    for c, r in zip(result.crossings, ref, strict=True):
        assert c.speed == pytest.approx(r.speed, rel=rel)
        assert c.frequency_hz == pytest.approx(r.frequency_hz, rel=rel_hz)
        assert c.direction == r.direction
        assert c.mode_shape.shape == (family.n,)
        # achieved: 6.1e-15 (400 DOF), 1.5e-14 (2000 DOF); the path accepts 1e-12
        assert residual(family, c.speed, 2 * math.pi * c.frequency_hz, c.mode_shape) < 1e-13
    assert result.unstable_poles == (block_unstable(brakes, lo), block_unstable(brakes, hi))
    return ref


@pytest.fixture(scope="module")
def dense400():
    """400 DOF: 10 brakes (12 crossings, 2 of them stabilising) in 380 extra modes."""
    fam, brakes = brakectl.hidden_brakes(10, 380, seed=9)
    assert not fam.is_sparse and fam.n == 400
    return fam, brakes


def test_dense_400_dof_has_the_hidden_brakes_crossings(dense400):
    fam, brakes = dense400
    # method "auto" takes the reduced path above 150 DOF when a band is given and its cutoff
    # (16 kHz, below every extra mode) keeps fewer than a quarter of the modes (20 of 400)
    result = brakectl.critical_speeds(fam, RANGE, frequency_band=BAND)
    assert result.method == "reduced"
    # achieved: speeds within 2.4e-12 relative of the 50-digit reference (shallow crossings
    # above 300 rad/s; 6.4e-12 before the merge), frequencies 2.8e-13. The dense scan on the
    # same kind of model: 1e-14.
    ref = assert_blocks(result, fam, brakes, *RANGE, rel=1e-11, rel_hz=1e-12)
    assert {c.direction for c in ref} == {"destabilising", "stabilising"}
    assert len(ref) >= 10
    assert result.unstable_outside_band == (0, 0)  # every brake pole lies in the band


def test_sparse_2000_dof_has_the_hidden_brakes_crossings():
    """2000 DOF, CSR with about 0.37 % non-zeros: 20 brakes (23 crossings, 3 stabilising)."""
    fam, brakes = brakectl.hidden_brakes(20, 1960, seed=4, sparse=True)
    assert fam.is_sparse and fam.n == 2000
    for key in ("M", "C0", "C1", "G", "K0", "K2"):
        X = getattr(fam, key)
        assert scipy.sparse.issparse(X) and X.format == "csr"
    assert fam.K0.nnz / fam.n**2 < 0.01
    # a cutoff without a band: every crossing, no band counts
    result = brakectl.critical_speeds(fam, RANGE, method="reduced", cutoff_hz=16000.0)
    assert result.method == "reduced" and result.frequency_band is None
    # achieved: speeds 9.3e-13, frequencies 7.3e-15
    ref = assert_blocks(result, fam, brakes, *RANGE, rel=3e-12, rel_hz=1e-13)
    assert sum(c.direction == "stabilising" for c in ref) == 3 and len(ref) == 23


def test_weakly_coupled_200_dof_agrees_with_the_dense_scan():
    """Brakes coupled to the extra modes: the crossings move (by up to 2 % here) and only the
    dense certified scan of the whole family is a reference."""
    lo, hi = 10.0, 100.0
    fam, brakes = brakectl.hidden_brakes(4, 192, seed=0, coupling=0.02, speed_range=(lo, hi))
    ref = brakectl.critical_speeds(fam, (lo, hi), method="scan", frequency_band=BAND)
    result = brakectl.critical_speeds(fam, (lo, hi), method="reduced", frequency_band=BAND)
    assert len(result.crossings) == len(ref.crossings) == 4
    for c, r in zip(result.crossings, ref.crossings, strict=True):
        # achieved: speeds 1.1e-13, frequencies 6e-16 (both solve the full model's crossing
        # equations, from different brackets: the dense scan's and the repaired basis's)
        assert c.speed == pytest.approx(r.speed, rel=5e-13)
        assert c.frequency_hz == pytest.approx(r.frequency_hz, rel=1e-14)
        assert c.direction == r.direction
        assert residual(fam, c.speed, 2 * math.pi * c.frequency_hz, c.mode_shape) < 1e-13
    assert result.unstable_poles == ref.unstable_poles
    assert result.unstable_outside_band == ref.unstable_outside_band
    # the coupling matters: the uncoupled brakes' crossings are off by more than 1e-4
    blocks = block_reference(brakes, lo, hi)
    assert len(blocks) == 4
    assert max(abs(c.speed / b.speed - 1) for c, b in zip(result, blocks, strict=True)) > 1e-4


def test_band_drops_the_crossings_outside_it(dense400):
    """A band that leaves out the brakes below 1 kHz: their crossings are dropped and their
    unstable poles counted outside the band (reference: the brakes' own poles)."""
    fam, brakes = dense400
    band = (1000.0, 8000.0)
    result = brakectl.critical_speeds(fam, RANGE, method="reduced", frequency_band=band)
    ref = block_reference(brakes, *RANGE)
    kept = [c for c in ref if band[0] <= c.frequency_hz <= band[1]]
    assert 0 < len(kept) < len(ref)
    # achieved: 2.4e-12, as in the test without the band
    assert [c.speed for c in result.crossings] == pytest.approx([c.speed for c in kept],
                                                                rel=1e-11)
    for k, s in enumerate(RANGE):
        p = np.concatenate([np.linalg.eigvals(brakectl.brake_family(b).state_matrix(s))
                            for b in brakes])
        f = np.abs(p.imag) / (2 * math.pi)
        inside = (f >= band[0]) & (f <= band[1])
        assert result.unstable_poles[k] == int(np.sum((p.real > 0) & inside))
        assert result.unstable_outside_band[k] == int(np.sum((p.real > 0) & ~inside))
    assert result.unstable_outside_band[1] > 0


@pytest.fixture(scope="module")
def small():
    fam, _ = brakectl.hidden_brakes(2, 20, seed=1)
    return fam


@pytest.mark.parametrize("cutoff", [-1000.0, 0.0, math.nan, math.inf],
                         ids=["negative", "zero", "nan", "inf"])
def test_a_non_physical_cutoff_is_refused(small, cutoff):
    with pytest.raises(ValueError, match="cutoff") as err:
        brakectl.critical_speeds(small, RANGE, method="reduced", cutoff_hz=cutoff)
    assert "\n" not in str(err.value)


def test_reduced_needs_a_band_or_a_cutoff(small):
    with pytest.raises(ValueError, match="cutoff") as err:
        brakectl.critical_speeds(small, RANGE, method="reduced")
    assert "\n" not in str(err.value)


def test_a_cutoff_below_every_mode_is_refused(small):
    """Every brake pole lies above 500 Hz (hidden_brakes' band): no mode below 100 Hz."""
    with pytest.raises(ValueError, match="cutoff") as err:
        brakectl.critical_speeds(small, RANGE, method="reduced", cutoff_hz=100.0)
    assert "\n" not in str(err.value)
