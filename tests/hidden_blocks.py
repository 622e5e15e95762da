"""Large speed families with known crossings: 2-DOF brakes and damped modes, hidden.

Several copies of the paper's 2-DOF brake with different parameters (each with its exact
crossings from :mod:`reference_crossings`) and strongly damped extra modes are put on the
diagonal and mixed by one random congruence ``T^T (.) T`` applied to all six matrices:
``det(T^T Q(lambda, s) T) = det(T)^2 det Q(lambda, s)``, so the eigenvalues, and hence the
crossings, are those of the blocks, while no matrix shows the blocks any more.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.sparse

import brakectl

NAMES = ("M", "C0", "C1", "G", "K0", "K2")


def damped_modes(n: int, rng, omega=(50.0, 5e3), zeta=(0.5, 3.0)):
    """``n`` unit-mass modes, frequencies log-uniform in ``omega`` (rad/s), damping ratios
    in ``zeta``: every eigenvalue has ``Re <= -0.5 omega_min`` (far from the axis)."""
    w = np.exp(rng.uniform(*np.log(omega), n))
    z = rng.uniform(*zeta, n)
    return np.eye(n), np.diag(2 * z * w), np.diag(w**2)


def hidden_family(blocks, n_damped: int, seed: int, sparse: bool = False,
                  undamped: float | None = None) -> brakectl.SpeedFamily:
    """Block-diagonal family of ``blocks`` (Params) plus ``n_damped`` damped modes (and one
    undamped mode of frequency ``undamped`` rad/s if given), mixed by ``T = I + E``.

    ``E`` is random with norm about 0.3 (dense), or a sparse band of width 3 (``sparse``).
    """
    rng = np.random.default_rng(seed)
    fams = [brakectl.brake_family(p) for p in blocks]
    mats = {k: [getattr(f, k) for f in fams] for k in NAMES}
    Md, Cd, Kd = damped_modes(n_damped, rng)
    extra = {"M": Md, "C0": Cd, "C1": 0 * Md, "G": 0 * Md, "K0": Kd, "K2": 0 * Md}
    if undamped is not None:
        for k in NAMES:
            extra[k] = scipy.linalg.block_diag(extra[k], [[{"M": 1.0, "K0": undamped**2}
                                                          .get(k, 0.0)]])
    for k in NAMES:
        mats[k].append(extra[k])
    n = sum(m.shape[0] for m in mats["M"])
    if sparse:
        E = scipy.sparse.random(n, n, density=3.0 / n, random_state=seed, format="csr")
        T = scipy.sparse.identity(n, format="csr") + 0.3 * E
        full = {k: (T.T @ scipy.sparse.block_diag(mats[k], format="csr") @ T).tocsr()
                for k in NAMES}
    else:
        T = np.eye(n) + 0.3 * rng.standard_normal((n, n)) / np.sqrt(n)
        full = {k: T.T @ scipy.linalg.block_diag(*mats[k]) @ T for k in NAMES}
    return brakectl.SpeedFamily(**full, dofs=tuple(f"q{i}" for i in range(n)))
