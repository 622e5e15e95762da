"""The fast paths of the pole map give what the plain computations give.

``SpeedFamily.poles`` splits large stacks of state matrices over threads, and
``track_branches`` composes its step assignments by a prefix scan. References here: one
``np.linalg.eigvals`` call per matrix in a Python loop, and the step-by-step matching
written out with ``itertools.permutations`` / ``linear_sum_assignment`` and a loop.
No timing is asserted.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

import brakectl
from brakectl.models.family import batched_eigvals


def _reference_tracking(values):
    """Match each row to the next by the cheapest assignment; compose step by step."""
    steps, m = values.shape
    order = [list(range(m))]
    for i in range(steps - 1):
        dist = np.abs(values[i][:, None] - values[i + 1][None, :])
        if m <= 6:
            best = min(itertools.permutations(range(m)),
                       key=lambda p: sum(dist[a, p[a]] for a in range(m)))
        else:
            best = linear_sum_assignment(dist)[1]
        order.append([best[a] for a in order[-1]])
    return np.take_along_axis(values, np.array(order), axis=1)


@pytest.mark.parametrize("n", [3, 700, 5000], ids=["small", "one-chunk", "threaded"])
def test_batched_eigvals_equal_one_call_per_matrix(n):
    rng = np.random.default_rng(n)
    A = rng.normal(size=(n, 4, 4))
    expected = np.array([np.linalg.eigvals(a) for a in A])
    got = batched_eigvals(A)
    assert got.shape == (n, 4)
    np.testing.assert_array_equal(got, expected)


def test_batched_eigvals_keeps_leading_shape_and_real_dtype():
    rng = np.random.default_rng(1)
    sym = rng.normal(size=(30, 100, 4, 4))
    sym = sym + np.swapaxes(sym, -1, -2)  # real eigenvalues only
    got = batched_eigvals(sym)
    assert got.shape == (30, 100, 4)
    assert got.dtype == np.float64
    np.testing.assert_array_equal(got[17, 42], np.linalg.eigvals(sym[17, 42]))


def test_family_poles_over_a_large_grid_equal_per_speed_eigenvalues(paper):
    fam = brakectl.brake_family(paper)
    speeds = np.geomspace(0.5, 200.0, 3000)
    expected = np.array([np.linalg.eigvals(fam.state_matrix(s)) for s in speeds])
    np.testing.assert_array_equal(fam.poles(speeds), expected)


@pytest.mark.parametrize("m", [1, 2, 4, 6, 7], ids=lambda m: f"m={m}")
def test_track_branches_equals_step_by_step_matching(m):
    rng = np.random.default_rng(10 + m)
    steps = 257  # not a power of two: the scan's last pass is partial
    walk = np.cumsum(0.3 * (rng.normal(size=(steps, m)) + 1j * rng.normal(size=(steps, m))),
                     axis=0) + 2.0 * np.arange(m)
    scrambled = np.array([row[rng.permutation(m)] for row in walk])
    np.testing.assert_array_equal(brakectl.track_branches(scrambled),
                                  _reference_tracking(scrambled))
