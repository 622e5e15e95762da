"""A 2-DOF mode-coupling brake with cubic springs, written out independently of brakectl.

``M = I``, ``C(s) = (c0 + e / s) I``, ``K = [[W^2 + D, a], [-a, W^2 - D]]`` (the skew part
``a`` is the friction coupling): a pole is on the imaginary axis exactly when ``omega = W`` and
``c(s) = sqrt(a^2 - D^2) / W`` (``det(lambda^2 + c lambda + kappa) = 0`` over the eigenvalues
``kappa = W^2 +- i sqrt(a^2 - D^2)`` of ``K``), so the critical speed is ``s_c = e / (g - c0)``,
``g = sqrt(a^2 - D^2) / W``, destabilising (the damping falls with the speed). Here ``c0 = g /
2`` and ``e`` is chosen for ``s_c = 10 rad/s`` at ``W = 2 pi 100 Hz``.

The cubic springs of :data:`SPRINGS` (grounded on ``x1``, between ``x1`` and ``x2``, grounded on
``x2``) are added by :func:`write_model` to a TOML model file, and :func:`rhs` is the same
model as a plain numpy right-hand side (nothing of brakectl), for scipy's ``solve_ivp`` and the
finite-difference Lyapunov coefficient of the tests.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

W = 2 * math.pi * 100.0
D = 0.005 * W**2
A = 0.02 * W**2
G = math.sqrt(A**2 - D**2) / W
C0 = 0.5 * G
S_C = 10.0
E = S_C * (G - C0)
K = np.array([[W**2 + D, A], [-A, W**2 - D]])


def damping(s: float) -> float:
    return C0 + E / s


def cubic_force(q, springs) -> np.ndarray:
    """``f(q)`` of springs ``[(i, j or None, k3)]``: ``+k3 d^3`` on ``i``, ``-k3 d^3`` on ``j``
    (``d = q_i - q_j``), as it enters ``M q'' + C q' + K q + f = 0``."""
    f = np.zeros(2)
    for i, j, k3 in springs:
        d = q[i] - (q[j] if j is not None else 0.0)
        f[i] += k3 * d**3
        if j is not None:
            f[j] -= k3 * d**3
    return f


def rhs(s: float, springs):
    """``x' = F(x)`` at speed ``s`` (numpy; ``x = [q1, q2, q1', q2']``)."""
    c = damping(s)

    def F(t, x):
        q, v = x[:2], x[2:]
        return np.concatenate([v, -c * v - K @ q - cubic_force(q, springs)])

    return F


def write_model(folder: Path, springs, *, by_index: bool = False) -> Path:
    """A TOML model file of the model with ``springs``; DOFs named x1, x2 (or by index)."""
    np.save(folder / "M.npy", np.eye(2))
    np.save(folder / "C0.npy", C0 * np.eye(2))
    np.save(folder / "C1.npy", E * np.eye(2))
    np.save(folder / "K0.npy", K)
    names = ("x1", "x2")

    def dof(i):
        return str(i) if by_index else f'"{names[i]}"'

    entries = ", ".join(
        "{ between = [" + ", ".join(dof(k) for k in ((i,) if j is None else (i, j)))
        + f"], k3 = {k3!r} }}" for i, j, k3 in springs)
    path = folder / "cubic.toml"
    path.write_text('name = "cubic2"\ndofs = ["x1", "x2"]\n[matrices]\nM = "M.npy"\n'
                    'C0 = "C0.npy"\nC1 = "C1.npy"\nK0 = "K0.npy"\n'
                    f"[nonlinear]\ncubic = [{entries}]\n")
    return path
