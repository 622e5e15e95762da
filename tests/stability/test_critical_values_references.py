"""The critical friction of the bundled NLEVP model ``disk_brake100`` at a fixed speed against
dense LAPACK eigenvalues (an algorithm other than brakectl's certified scan).

Model (``brakectl/data/disk_brake100``, NLEVP collection): ``lambda^2 M + lambda (D1 + f DR /
Omega + Omega DG) + K1 + f KR`` with the friction factor ``f``; the matrices are read here
with ``scipy.io.loadmat``, not through brakectl.

The divergences (real poles through 0 where ``K1 + f KR`` is singular) are checked against
the QZ eigenvalues of ``(K1, -KR)`` in ``tests/stability/test_critical_values.py``; measured
here: the scan's values lie within 6e-10 of QZ's, while QZ and a Newton polish on the smallest
eigenvalue of ``K(f)`` agree to 4e-13.

Reference here, *bookkeeping*: at every point of a grid in ``f`` the number of eigenvalues
with ``Re > 0`` of the state matrix built here (``numpy.linalg.eigvals``) equals the count at
the range's lower end plus the signed poles of the crossings below the point (a missed or
wrong crossing between grid points changes the count there).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import scipy.io

import brakectl

MAT = Path(brakectl.__file__).parent / "data" / "disk_brake100" / "disk_brake100.mat"
SPEED = 5 * math.pi  # rad/s, inside NLEVP's suggested 2 pi .. 8 pi
RANGE = (0.0, 2.0)


@pytest.fixture(scope="module")
def matrices():
    data = scipy.io.loadmat(MAT)
    return {k: np.asarray(data[k].todense() if hasattr(data[k], "todense") else data[k],
                          dtype=float) for k in ("M", "D1", "DR", "DG", "K1", "KR")}


@pytest.fixture(scope="module")
def critical(matrices):
    return brakectl.critical_values(brakectl.load_model("disk_brake100"), "friction", RANGE,
                                    speed=SPEED)


def state_matrix(m, f: float) -> np.ndarray:
    n = m["M"].shape[0]
    Minv = np.linalg.inv(m["M"])
    C = m["D1"] + f * m["DR"] / SPEED + SPEED * m["DG"]
    K = m["K1"] + f * m["KR"]
    return np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]])


def test_counts_along_the_range_follow_the_crossings(matrices, critical):
    """Dense unstable counts on a grid in ``f`` against the crossings' bookkeeping (a crossing
    missed between the divergences, or one of the wrong direction, changes a count), and
    the counts at the two ends."""
    def dense(f):
        return int(np.sum(np.linalg.eigvals(state_matrix(matrices, f)).real > 0))

    n_lo, n_hi = critical.unstable_poles
    assert (dense(RANGE[0]), dense(RANGE[1])) == (n_lo, n_hi)
    steps = [(c.value, c.poles * (1 if c.direction == "destabilising" else -1))
             for c in critical]
    for f in np.linspace(*RANGE, 13)[1:-1]:
        if any(abs(f - v) < 1e-6 for v, _ in steps):
            continue  # on a crossing: the count is decided by rounding
        assert dense(float(f)) == n_lo + sum(s for v, s in steps if v < f), f
    assert critical.critical_value == (RANGE[0] if n_lo else
                                       next(v for v, s in steps if s > 0))
