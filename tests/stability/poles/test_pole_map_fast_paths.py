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


def test_blas_is_pinned_through_one_controller_found_once(monkeypatch):
    """Issue 17 (11): the loaded libraries are looked up once per process, not on every use.

    Counted with a spy on ``threadpoolctl.ThreadpoolController`` (``threadpool_limits``, used
    before, builds one per call: three per 2-DOF ``critical_speeds``). Inside the pinning,
    every BLAS that threadpoolctl itself reports runs one thread (its own fresh lookup, the
    independent check that the cached controller saw the libraries)."""
    import threadpoolctl

    from brakectl.models import family as family_module

    made = []

    class Spy(threadpoolctl.ThreadpoolController):
        def __init__(self):
            made.append(self)
            super().__init__()

    monkeypatch.setattr(threadpoolctl, "ThreadpoolController", Spy)
    monkeypatch.setattr(family_module, "_BLAS_CONTROLLER", None, raising=False)
    rng = np.random.default_rng(3)
    small = brakectl.brake_family(brakectl.preset("paper"))
    three = brakectl.SpeedFamily(M=np.eye(3), C0=0.5 * np.eye(3), C1=np.zeros((3, 3)),
                                 G=np.zeros((3, 3)), K0=np.diag([4.0, 9.0, 16.0]),
                                 K2=np.zeros((3, 3)))
    for _ in range(3):
        brakectl.critical_speeds(small)  # 2 DOF: nothing to pin (4x4 eigenproblems)
        brakectl.critical_speeds(three, (1.0, 10.0))  # the scan pins BLAS
        batched_eigvals(rng.normal(size=(2000, 8, 8)))  # a large stack: pinned
    assert len(made) == 1
    with family_module.one_blas_thread():
        blas = threadpoolctl.ThreadpoolController().select(user_api="blas").info()
    assert blas and all(lib["num_threads"] == 1 for lib in blas)
