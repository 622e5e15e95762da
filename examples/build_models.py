"""Writes the matrices of the two example model files (run from anywhere; deterministic).

* ``my_brake.toml``: a 4-DOF model of the kind a user brings: the paper's brake (Table 1)
  as its first two DOFs, with its friction terms (the change of every matrix from
  ``mu = 0`` to ``mu = 0.3``) under the factor ``friction`` and its damping ``C0`` at
  ``mu = 0`` under ``damping``, plus two pad modes (3 and 4 kHz, 2 % damping) coupled to
  the disc tilts by weak springs; dense ``.npy`` matrices. Friction makes ``K0``
  non-symmetric; ``C1`` is the ``1/speed`` friction damping. With both factors 1 it crosses
  at 6.658 rad/s (1742 Hz), as the paper's brake alone. Its ``[io]`` table names the moments
  ``M1, M2`` on the tilts and the rim velocity sensor ``w_rim_dot``.
* ``big_brake.toml``: a 200-DOF sparse model (MatrixMarket files, kilobytes): the same brake
  plus 198 modes of 20..100 kHz (2 % damping) on a chain of weak springs, for the reduced path
  (above 150 DOF: analysed on its undamped modes below the cutoff, checked on the full model).
"""

from pathlib import Path

import numpy as np
import scipy.io
import scipy.sparse

import brakectl

HERE = Path(__file__).resolve().parent
NAMES = ("M", "C0", "C1", "G", "K0", "K2")


def brake_parts():
    p = brakectl.preset("paper")
    with_mu, without = (brakectl.brake_family(q) for q in (p, p.with_value("mu", 0.0)))
    base = {k: np.asarray(getattr(without, k), dtype=float) for k in NAMES}
    friction = {k: np.asarray(getattr(with_mu, k), dtype=float) - base[k] for k in NAMES}
    return base, friction


def extra_modes(freqs_hz, mass=0.16, zeta=0.02):
    k = mass * (2 * np.pi * np.asarray(freqs_hz)) ** 2
    return mass * np.ones(len(k)), 2 * zeta * np.sqrt(k * mass), k


def embed(n, block2):
    out = np.zeros((n, n))
    out[:2, :2] = block2
    return out


def my_brake():
    base, friction = brake_parts()
    m, c, k = extra_modes([3000.0, 4000.0])
    n = 4
    M = embed(n, base["M"]) + np.diag(np.r_[0, 0, m])
    K0 = embed(n, base["K0"]) + np.diag(np.r_[0, 0, k])
    spring = 2e4  # N m/rad between tilt q_i and pad mode i
    for i in (0, 1):
        K0[[i, i + 2, i, i + 2], [i, i + 2, i + 2, i]] += [spring, spring, -spring, -spring]
    out = HERE / "my_brake"
    out.mkdir(exist_ok=True)
    np.save(out / "M.npy", M)
    np.save(out / "C0_damping.npy", embed(n, base["C0"]) + np.diag(np.r_[0, 0, c]))
    np.save(out / "G.npy", embed(n, base["G"]))
    np.save(out / "K0.npy", K0)
    for name in ("C0", "C1", "K0"):
        np.save(out / f"{name}_friction.npy", embed(n, friction[name]))
    # [io]: the moments M1, M2 on the tilts (columns of B) and the axial velocity of the rim
    # point on the d1 axis, w_rim_dot = -r q2_dot (paper's Table 1 radius), a sensor row
    np.save(out / "B_M1.npy", np.eye(n)[:, :1])
    np.save(out / "B_M2.npy", np.eye(n)[:, 1:2])
    np.save(out / "C_rim.npy", -brakectl.preset("paper").brake.r * np.eye(n)[1:2])


def big_brake(n=200):
    base = brakectl.brake_family(brakectl.preset("paper"))
    m, c, k = extra_modes(np.geomspace(2e4, 1e5, n - 2))
    mats = {}
    for name in NAMES:
        X = scipy.sparse.lil_matrix((n, n))
        X[:2, :2] = np.asarray(getattr(base, name), dtype=float)
        mats[name] = X
    mats["M"].setdiag(np.r_[0.16, 0.16, m])
    c0 = mats["C0"].diagonal()
    c0[2:] = c
    mats["C0"].setdiag(c0)
    k0 = mats["K0"].diagonal()
    k0[2:] = k
    mats["K0"].setdiag(k0)
    # a weak chain of springs q1 - mode 1 - mode 2 - ... (symmetric: K0's symmetric part
    # stays positive definite), 1e-3 of the stiffer mode's own stiffness each
    K = mats["K0"]
    for i, j in zip([0, *range(2, n - 1)], range(2, n), strict=True):
        sp = 1e-3 * k[j - 2]
        K[i, i] += sp
        K[j, j] += sp
        K[i, j] -= sp
        K[j, i] -= sp
    out = HERE / "big_brake"
    out.mkdir(exist_ok=True)
    for name, X in mats.items():
        if X.nnz:
            scipy.io.mmwrite(out / f"{name}.mtx", X.tocoo(), precision=17)


if __name__ == "__main__":
    my_brake()
    big_brake()
