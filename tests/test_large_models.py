"""The certified scan on large families against independent references.

* Hidden brake copies (``hidden_blocks``): several 2-DOF brakes with different parameters
  and strongly damped modes, mixed by one random congruence; the crossings must be the
  union of the blocks' exact crossings (mpmath Hurwitz reference, ``reference_crossings``),
  the unstable counts at the range ends the sum of the blocks' counts.
* ``disk_brake100`` (NLEVP): the unstable-pole count at the range ends from the QZ
  eigenvalues of the companion pencil (scipy, not the package's state matrix).
* A model with an undamped mode (an eigenvalue on the axis at every speed): no
  certificate can hold, so ``CertificationError``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import scipy.io
import scipy.linalg
from hidden_blocks import hidden_family
from reference_crossings import reference_crossings, unstable_count
from test_critical_speed import ONE, TWO, params_of

import brakectl
from brakectl.stability.critical_speed import CertificationError, critical_speeds

DISK_BRAKE = Path("/work/shared/data/nlevp/disk_brake100.mat")
BLOCKS = [p.values for p in TWO[:2] + ONE[:1]]


def pencil_unstable(family, s) -> int:
    """Unstable eigenvalues of ``lambda [[I, 0], [0, M]] - [[0, I], [-K, -C]]`` (QZ)."""
    n = family.n
    M, C, K = (np.asarray(x) for x in family.matrices(s))
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-K, -C]])
    B = scipy.linalg.block_diag(np.eye(n), M)
    w = scipy.linalg.eigvals(A, B)
    return int(np.sum(w[np.isfinite(w)].real > 0))


def test_hidden_brake_copies_have_the_blocks_exact_crossings():
    lo, hi = 5.0, 1e4
    family = hidden_family([params_of(v, m) for v, m in BLOCKS], n_damped=8, seed=3)
    ref = sorted((c for v, m in BLOCKS for c in reference_crossings(v, m, lo, hi)),
                 key=lambda c: c.speed)
    assert len(ref) >= 4  # the sample holds several crossings of both directions
    result = critical_speeds(family, (lo, hi))
    assert result.method == "scan"
    assert len(result.crossings) == len(ref), result.summary
    for c, r in zip(result.crossings, ref, strict=True):
        # achieved: about 1e-12 relative (the blocks' roots, mixed by T)
        assert c.speed == pytest.approx(r.speed, rel=1e-10)
        assert c.direction == r.direction
        assert c.frequency_hz == pytest.approx(r.frequency_hz, rel=1e-9)
    assert result.unstable_poles == (sum(unstable_count(v, m, lo) for v, m in BLOCKS),
                                     sum(unstable_count(v, m, hi) for v, m in BLOCKS))


def test_an_undamped_mode_cannot_be_certified():
    """An eigenvalue on the axis at every speed: no interval certificate can hold."""
    family = hidden_family([params_of(*BLOCKS[0])], n_damped=2, seed=4, undamped=300.0)
    with pytest.raises(CertificationError):
        critical_speeds(family, (5.0, 50.0))


@pytest.mark.skipif(not DISK_BRAKE.exists(), reason="NLEVP disk_brake100 not available")
def test_disk_brake100_is_unstable_throughout_2pi_8pi():
    d = scipy.io.loadmat(DISK_BRAKE)
    n = d["M"].shape[0]
    family = brakectl.SpeedFamily(M=d["M"], C0=d["D1"], C1=d["DR"], G=d["DG"],
                                  K0=d["K1"] + d["KR"], K2=np.zeros((n, n)),
                                  dofs=tuple(f"q{i}" for i in range(n)))
    lo, hi = 2 * math.pi, 8 * math.pi
    result = critical_speeds(family, (lo, hi))
    assert result.crossings == ()
    assert result.unstable_poles == (pencil_unstable(family, lo), pencil_unstable(family, hi))
    assert result.unstable_poles == (2, 2)
