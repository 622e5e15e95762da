"""The critical friction of the bundled NLEVP model ``disk_brake100`` at a fixed speed against
LAPACK, by two algorithms other than brakectl's certified scan.

Model (``brakectl/data/disk_brake100``, NLEVP collection): ``lambda^2 M + lambda (D1 + f DR /
Omega + Omega DG) + K1 + f KR`` with the friction factor ``f``; the matrices are read here
with ``scipy.io.loadmat``, not through brakectl.

References:

* *divergences*: a real pole passes through 0 exactly where ``K(f) = K1 + f KR`` is
  singular, i.e. at the real generalised eigenvalues ``f`` of the pencil ``(K1, -KR)``
  (QZ, ``scipy.linalg.eigvals``) -- independent of the speed, since the stiffness does not
  depend on it;
* *bookkeeping*: at every point of a grid in ``f`` the number of eigenvalues with
  ``Re > 0`` of the state matrix built here (``numpy.linalg.eigvals``) equals the count at the
  range's lower end plus the signed poles of the crossings below the point (a missed or
  wrong crossing between grid points changes the count there).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import scipy.io
import scipy.linalg

import brakectl

MAT = Path(brakectl.__file__).parent / "data" / "disk_brake100" / "disk_brake100.mat"
SPEED = 5 * math.pi  # rad/s, inside NLEVP's suggested 2 pi .. 8 pi
RANGE = (0.0, 2.0)
RTOL = 1e-9
"""The certified scan places the divergences within 6e-10 relative of the QZ values (QZ and a
Newton polish on the smallest eigenvalue of K(f) agree to 4e-13)."""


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


def test_divergences_are_where_the_stiffness_is_singular(matrices, critical):
    """The crossings at 0 Hz are the real generalised eigenvalues of ``(K1, -KR)`` in the
    range (QZ), to 1e-9 relative; each moves one real pole."""
    f = scipy.linalg.eigvals(matrices["K1"], -matrices["KR"])
    f = f[np.isfinite(f)]
    real = np.sort(f[np.abs(f.imag) <= 1e-9 * np.abs(f)].real)
    expected = real[(real > RANGE[0]) & (real < RANGE[1])]
    assert len(expected) >= 1
    divergences = [c for c in critical if c.frequency_hz == 0]
    assert [c.value for c in divergences] == pytest.approx(list(expected), rel=RTOL)
    assert all(c.poles == 1 for c in divergences)


def test_counts_along_the_range_follow_the_crossings(matrices, critical):
    """Dense unstable counts on a grid in ``f`` against the crossings' bookkeeping, and the
    counts at the two ends."""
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
