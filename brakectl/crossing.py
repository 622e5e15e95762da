"""One imaginary-axis crossing of a speed family, solved as a CasADi root-finding problem.

At a crossing an eigenvalue is ``lambda = i omega``, so

    (-omega^2 M + i omega C(s) + K(s)) v = 0,     c^H v = 1,

split into real and imaginary parts: ``2n + 2`` real equations in the ``2n + 2``
unknowns ``(s, omega, Re v, Im v)``; ``c`` fixes the scale and phase of ``v``. The
CasADi function is built once per model size ``n`` with every matrix as a symbolic
parameter, so a sweep over parameter sets never rebuilds it.

Examples
--------
>>> import brakectl
>>> from brakectl.crossing import solve_crossing
>>> fam = brakectl.brake_family(brakectl.preset("paper"))
>>> sol = solve_crossing(fam, 6.6, 10948.0)
>>> round(sol.speed, 3)
6.658
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca
import numpy as np

from brakectl.family import SpeedFamily

_ABSTOL = 1e-14


@functools.cache
def crossing_rootfinder(n: int) -> ca.Function:
    """CasADi Newton rootfinder ``(x0, p) -> x`` for an ``n``-DOF crossing (built once)."""
    x = ca.SX.sym("x", 2 * n + 2)
    p = ca.SX.sym("p", 6 * n * n + 2 * n + 1)
    s, w = x[0], x[1]
    vr, vi = x[2 : 2 + n], x[2 + n :]
    mats = [ca.reshape(p[k * n * n : (k + 1) * n * n], n, n) for k in range(6)]
    M, C0, C1, G, K0, K2 = mats
    cr = p[6 * n * n : 6 * n * n + n]
    ci = p[6 * n * n + n : 6 * n * n + 2 * n]
    scale = p[-1]
    Qr = K0 + s**2 * K2 - w**2 * M
    Qi = w * (C0 + C1 / s + s * G)
    res = ca.vertcat(
        (ca.mtimes(Qr, vr) - ca.mtimes(Qi, vi)) / scale,
        (ca.mtimes(Qr, vi) + ca.mtimes(Qi, vr)) / scale,
        ca.dot(cr, vr) + ca.dot(ci, vi) - 1,
        ca.dot(cr, vi) - ca.dot(ci, vr),
    )
    g = ca.Function("crossing_residual", [x, p], [res])
    opts = {"abstol": _ABSTOL, "abstolStep": 1e-15, "max_iter": 50, "error_on_fail": False}
    return ca.rootfinder("crossing", "newton", g, opts)


@dataclass(frozen=True)
class CrossingSolution:
    """A solved crossing: speed (rad/s), frequency ``omega`` (rad/s), mode shape ``v``."""

    speed: float
    omega: float
    v: np.ndarray
    residual: float


def qep_matrix(family: SpeedFamily, lam: complex, speed: float) -> np.ndarray:
    """``Q(lambda, s) = lambda^2 M + lambda C(s) + K(s)``."""
    return lam**2 * family.M + lam * family.damping(speed) + family.stiffness(speed)


def _null_vector(Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Right and left singular vectors of the smallest singular value of ``Q``."""
    U, _, Vh = np.linalg.svd(Q)
    return Vh[-1].conj(), U[:, -1]


def solve_crossing(family: SpeedFamily, speed0: float, omega0: float,
                   v0: np.ndarray | None = None) -> CrossingSolution | None:
    """Newton solve of the crossing equations from ``(speed0, omega0, v0)``.

    ``v0`` defaults to the null vector of ``Q(i omega0, speed0)``. Returns ``None`` when
    Newton does not converge to a positive speed with a small residual; the caller then
    refines its bracket (nothing unverified is ever returned to a user).
    """
    n = family.n
    if v0 is None:
        v0, _ = _null_vector(qep_matrix(family, 1j * omega0, speed0))
    v0 = np.asarray(v0, dtype=complex)
    v0 = v0 / np.linalg.norm(v0)
    c = v0  # c^H v0 = 1, |v| = O(1)
    scale = max(np.abs(family.stiffness(speed0)).max(), omega0**2 * np.abs(family.M).max(),
                abs(omega0) * np.abs(family.damping(speed0)).max())
    p = np.concatenate([np.ravel(m, order="F") for m in
                        (family.M, family.C0, family.C1, family.G, family.K0, family.K2)]
                       + [c.real, c.imag, [scale]])
    x0 = np.concatenate([[speed0, omega0], v0.real, v0.imag])
    x = np.asarray(crossing_rootfinder(n)(x0, p)).ravel()
    s, w = float(x[0]), float(x[1])
    v = x[2 : 2 + n] + 1j * x[2 + n :]
    if not (np.all(np.isfinite(x)) and s > 0):
        return None
    Q = qep_matrix(family, 1j * w, s)
    residual = float(np.linalg.norm(Q @ v) / (scale * np.linalg.norm(v)))
    if residual > 1e-13:
        return None
    return CrossingSolution(speed=s, omega=abs(w), v=v if w >= 0 else v.conj(),
                            residual=residual)


def eigenvalue_slope(family: SpeedFamily, lam: complex, speed: float) -> complex:
    """``d lambda / d s`` of the simple eigenvalue ``lam`` at speed ``s``.

    From first-order perturbation of ``Q(lambda(s), s) v = 0`` with right and left null
    vectors ``v``, ``u``: ``d lambda / d s = -(u^H dQ/ds v) / (u^H dQ/dlambda v)``.
    """
    Q = qep_matrix(family, lam, speed)
    v, u = _null_vector(Q)
    dQ_ds = lam * (-family.C1 / speed**2 + family.G) + 2 * speed * family.K2
    dQ_dl = 2 * lam * family.M + family.damping(speed)
    return complex(-(u.conj() @ dQ_ds @ v) / (u.conj() @ dQ_dl @ v))
