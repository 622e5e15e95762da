"""``brakectl.hidden_brakes``: large families whose poles and crossings are known.

References: the hidden brakes' poles from numpy eigenvalues of each 2x2 block typed from the
model spec (``reference_crossings.state_matrix``), their crossings from the 50-digit Hurwitz
roots (``reference_crossings``); the extra modes' poles from the stated ranges (an oscillator's
pole has ``|lambda| = w`` and ``-Re lambda / |lambda| = zeta``).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.sparse
from reference_crossings import reference_crossings, state_matrix

import brakectl

RANGE = (1.0, 1e3)
BAND = (500.0, 8000.0)


def block_poles(brakes, s) -> np.ndarray:
    return np.concatenate([np.linalg.eigvals(state_matrix(dataclasses.asdict(p.brake), p.model,
                                                          s)) for p in brakes])


def split_poles(fam, brakes, s):
    """The family's poles at ``s`` nearest each brake pole (with the distance), and the rest."""
    p = np.linalg.eigvals(fam.dense().state_matrix(s))
    free = np.ones(p.size, bool)
    dist = []
    for z in block_poles(brakes, s):
        i = int(np.argmin(np.where(free, np.abs(p - z), np.inf)))
        free[i] = False
        dist.append(abs(p[i] - z) / abs(z))
    return np.array(dist), p[free]


@pytest.mark.parametrize("sparse", [False, True], ids=["dense", "sparse"])
def test_poles_are_the_brakes_and_the_stated_extra_modes(sparse):
    fam, brakes = brakectl.hidden_brakes(3, 60, seed=5, sparse=sparse)
    assert fam.n == 66 and len(brakes) == 3 and fam.is_sparse == sparse
    for s in (RANGE[0], 30.0, RANGE[1]):
        dist, extra = split_poles(fam, brakes, s)
        assert dist.max() < 1e-11  # achieved: about 1e-14 (rounding of the congruence)
        assert extra.size == 2 * 60
        w, zeta = np.abs(extra), -extra.real / np.abs(extra)
        # default extra frequencies 2x..20x the band's upper end, damping ratios 0.01..0.2
        assert np.all(w / (2 * math.pi) >= 2 * BAND[1] * (1 - 1e-9))
        assert np.all(w / (2 * math.pi) <= 20 * BAND[1] * (1 + 1e-9))
        assert np.all(zeta >= 0.01 * (1 - 1e-6)) and np.all(zeta <= 0.2 * (1 + 1e-6))
        f = np.abs(block_poles(brakes, s).imag) / (2 * math.pi)
        assert np.all((f > BAND[0]) & (f < BAND[1]))


def test_every_brake_crosses_inside_the_range():
    _, brakes = brakectl.hidden_brakes(6, 0, seed=2)
    for p in brakes:
        ref = reference_crossings(dataclasses.asdict(p.brake), p.model, *RANGE)
        assert ref, p
        assert all(RANGE[0] < c.speed < RANGE[1] for c in ref)
        assert all(BAND[0] < c.frequency_hz < BAND[1] for c in ref)


def test_sparse_family_stays_sparse_with_fe_like_fill():
    fam, _ = brakectl.hidden_brakes(20, 1960, seed=4, sparse=True)
    assert fam.n == 2000 and fam.is_sparse
    for key in ("M", "C0", "K0"):
        X = getattr(fam, key)
        assert scipy.sparse.issparse(X) and X.format == "csr"
        assert 2 * fam.n < X.nnz < 0.01 * fam.n**2  # mixed (not diagonal), under 1 % filled
    assert abs(fam.M - fam.M.T).max() == 0.0


def test_same_seed_same_family_other_seed_other():
    a, pa = brakectl.hidden_brakes(2, 10, seed=11)
    b, pb = brakectl.hidden_brakes(2, 10, seed=11)
    c, _ = brakectl.hidden_brakes(2, 10, seed=12)
    assert pa == pb and np.array_equal(a.K0, b.K0) and np.array_equal(a.C0, b.C0)
    assert not np.allclose(a.K0, c.K0)


def test_coupling_moves_the_poles_and_keeps_the_stiffness_definite():
    fam0, brakes = brakectl.hidden_brakes(2, 30, seed=3)
    fam, brakes_c = brakectl.hidden_brakes(2, 30, seed=3, coupling=0.05)
    assert brakes_c == brakes  # the same brakes, now coupled to the extra modes
    dist0, _ = split_poles(fam0, brakes, 50.0)
    dist, _ = split_poles(fam, brakes, 50.0)
    assert dist0.max() < 1e-11 and dist.max() > 1e-5
    K = fam.K0
    assert np.linalg.eigvalsh(0.5 * (K + K.T))[0] > 0


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"n_brakes": 0}, "n_brakes"),
    ({"n_extra": -1}, "n_extra"),
    ({"coupling": 0.5}, "coupling"),
    ({"coupling": math.nan}, "coupling"),
    ({"coupling": 0.01, "n_extra": 0}, "n_extra"),
    ({"frequency_band": (8000.0, 500.0)}, "frequency_band"),
    ({"speed_range": (0.0, 10.0)}, "speed_range"),
    ({"damping_ratio": (0.1, 1.5)}, "damping_ratio"),
    ({"speed_range": (1e5, 2e5)}, "no random brake"),
], ids=["no-brakes", "negative-extra", "strong-coupling", "nan-coupling", "nothing-to-couple",
        "inverted-band", "zero-speed", "overdamped", "no-crossing"])
def test_bad_input_is_one_line(kwargs, match):
    args = {"n_brakes": 1, "n_extra": 2, "seed": 0} | kwargs
    with pytest.raises(ValueError, match=match) as err:
        brakectl.hidden_brakes(args.pop("n_brakes"), args.pop("n_extra"), **args)
    assert "\n" not in str(err.value)
