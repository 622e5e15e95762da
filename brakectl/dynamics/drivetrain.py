"""The coupled model's drivetrain, propagated exactly (docs/model.md, "Time integration").

The drivetrain rows (``y1, y2, theta_M, theta_P, theta_R, q3`` and their velocities) contain
neither the tilts nor the disc speed ``W``: on a piece of constant mesh stiffness they are the
affine system ``z' = A(k) z + b``, propagated by the matrix exponential of the augmented
``[[A(k), b], [0, 0]]`` (:func:`_expm`, :func:`_drivetrain`), and ``q3'`` at the tilt step's
evaluation times comes from its eigen-decomposition (:func:`_q3_dot_at_nodes`).
"""

from __future__ import annotations

import math

import numpy as np

from brakectl.dynamics.codegen import NODES
from brakectl.models.coupled import BRAKE, DRIVE, DRIVETRAIN, I_Q3, CoupledMatrices

_Q3 = int(np.flatnonzero(DRIVE == 8 + I_Q3)[0])

def _augmented(cm: CoupledMatrices, k: float) -> np.ndarray:
    """The drivetrain's affine system ``[z; 1]' = [[A, b], [0, 0]] [z; 1]`` at ``k`` (13 x 13).

    ``A`` is the drivetrain block of the linearisation: the drivetrain rows do not contain
    the tilts, and ``W`` enters only the tilt rows, so it is exact for the nonlinear model.
    """
    if np.any(cm.L[BRAKE]) or np.any(cm.K_s[np.ix_(DRIVETRAIN, range(5, 7))]) or np.any(
            cm.C_s[np.ix_(DRIVETRAIN, range(5, 7))]):
        raise ValueError("the tilts act on the drivetrain: the coupled model's split fails")
    A = cm.state_matrix(1.0, k)[np.ix_(DRIVE, DRIVE)]
    aug = np.zeros((13, 13))
    aug[:12, :12] = A
    aug[:12, 12] = cm.input_vector()[DRIVE]
    return aug


def _eigen(cm, k: float):
    """``(lam, V, Vinv, x_eq)`` of the drivetrain at ``k``: ``z(tau) = x_eq + V exp(lam tau)
    Vinv (z(0) - x_eq)``."""
    aug = _augmented(cm, k)
    A, b = aug[:12, :12], aug[:12, 12]
    lam, V = np.linalg.eig(A)
    return lam, V, np.linalg.inv(V), np.linalg.lstsq(A, -b, rcond=None)[0]


BLOCK = 64
"""Equal pieces propagated per matrix product in :func:`_drivetrain` (powers 1..BLOCK)."""


def _common_length(h: np.ndarray) -> tuple[float, np.ndarray]:
    """The common piece length ``h0`` and which pieces have it (to rounding of the cuts)."""
    h0 = float(np.median(h))
    return h0, np.abs(h - h0) <= 1e-9 * h0


def _expm(aug: np.ndarray, taus: np.ndarray, dtype=np.longdouble) -> np.ndarray:
    """``expm(aug * tau)`` for every ``tau`` (m, 13, 13): balanced (a diagonal similarity,
    LAPACK ``gebal``), scaled to norm <= 1/2, Taylor series to degree 18 (truncation below
    1e-22), squared back, in ``dtype``: extended precision (``np.longdouble``) for the
    propagator applied 20,000 times in a row, so that it is right to the last bit of a
    double; ``float`` for the pieces cut by a switch (each applied once). Batched
    in numpy: ``scipy.linalg.expm`` one matrix at a time costs more than the integration on
    a loaded machine (OpenBLAS threads), and its last bits add up along the free rotation."""
    from scipy.linalg import matrix_balance

    B, T = matrix_balance(aug, permute=False)
    d = np.diag(T).astype(dtype)
    norm = np.abs(B).sum(axis=0).max() * np.max(taus)
    squarings = max(0, math.ceil(math.log2(max(norm, 1e-300) / 0.5)))
    X = B.astype(dtype)[None] * (np.asarray(taus, dtype=dtype)
                                 / dtype(2) ** squarings)[:, None, None]
    E = np.broadcast_to(np.eye(13, dtype=dtype), X.shape).copy()
    term = E.copy()
    for j in range(1, 19):
        term = term @ X / j
        E += term
    for _ in range(squarings):
        E = E @ E
    return d[None, :, None] * E / d[None, None, :]


def _drivetrain(cm, mesh, k, h, z0) -> np.ndarray:
    """Drivetrain states (n, 12) at the piece ends, exact: the propagator of a piece is the
    matrix exponential of the augmented affine system at its stiffness (:func:`_expm`): one
    per stiffness for the common length ``h0`` (runs of such pieces go by its powers,
    :data:`BLOCK` at a time), one for each piece cut by a switch."""
    n = h.size
    h0, full = _common_length(h)
    key = np.where(full, (k == mesh.k_max).astype(int), 2 + np.arange(n))
    starts = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
    ends = np.r_[starts[1:], n]
    powers, cut = {}, {}
    for kk in (mesh.k_min, mesh.k_max):
        sel = np.flatnonzero(~full & (k == kk))
        aug = _augmented(cm, kk)
        if sel.size:
            cut.update(zip(sel.tolist(), _expm(aug, h[sel], float), strict=True))
        P = np.empty((BLOCK, 13, 13), dtype=np.longdouble)
        P[0] = _expm(aug, np.array([h0]))[0]
        for i in range(1, BLOCK):
            P[i] = P[0] @ P[i - 1]
        powers[kk] = P.astype(float)
    Z = np.empty((n + 1, 13))
    Z[0] = np.append(z0, 1.0)
    for s, e in zip(starts.tolist(), ends.tolist(), strict=True):
        if not full[s]:
            Z[s + 1] = cut[s] @ Z[s]
            continue
        P = powers[k[s]]
        m = e - s
        nb = -(-m // BLOCK)
        S = np.empty((nb, 13))
        S[0] = Z[s]
        for i in range(1, nb):
            S[i] = P[-1] @ S[i - 1]
        Z[s + 1:e + 1] = np.einsum("bij,nj->nbi", P, S).reshape(-1, 13)[:m]
    return Z[1:, :12]


def _q3_dot_at_nodes(cm, mesh, k, h, Z) -> np.ndarray:
    """``q3'`` at the :data:`NODES` of every piece (n, 36) from the drivetrain state ``Z``
    at the piece starts: ``x_eq + Re sum_i c_i exp(lambda_i s h)`` with the
    eigen-decomposition of the piece's drivetrain matrix (exact up to rounding)."""
    s = np.array([float(x) for x in NODES])
    out = np.empty((h.size, s.size))
    for kk in (mesh.k_min, mesh.k_max):
        sel = k == kk
        if not sel.any():
            continue
        lam, V, Vinv, x_eq = _eigen(cm, kk)
        d = Z[sel] - x_eq
        h0, same = _common_length(h)
        same = same[sel]
        res = np.empty((d.shape[0], s.size))
        # pieces of the common length: one real (36, 12) map, built once
        rows = np.real((V[_Q3][None, :] * np.exp(np.outer(s * h0, lam))) @ Vinv)
        res[same] = _blocked_product(d[same], rows.T)
        if (~same).any():
            c = (d[~same] @ Vinv.T) * V[_Q3]
            e = np.exp(lam[None, :, None] * (h[sel][~same, None] * s)[:, None, :])
            res[~same] = np.real(np.einsum("ni,nij->nj", c, e))
        out[sel] = res + x_eq[_Q3]
    return out


def _blocked_product(a: np.ndarray, b: np.ndarray, rows: int = 512) -> np.ndarray:
    """``a @ b`` in blocks of ``rows`` rows: small enough that OpenBLAS stays on one thread
    (on a loaded machine its threads made the single product 30x slower)."""
    out = np.empty((a.shape[0], b.shape[1]))
    for i in range(0, a.shape[0], rows):
        np.matmul(a[i:i + rows], b, out=out[i:i + rows])
    return out

