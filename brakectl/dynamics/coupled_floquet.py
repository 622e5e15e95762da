"""Periodic steady state of the coupled brake-gear model and its Floquet multipliers.

At a disc speed the mesh stiffness repeats with the mesh period ``T``; the steady state is a
``T``-periodic orbit of the nonlinear model (docs/model.md), found by **shooting**: a CasADi
Newton rootfinder on ``x(T; x0) - x0 = 0``, with the one-period map integrated by CVODES
(two constant-stiffness segments, ``k_max`` from ``t = 0`` as the spec fixes the phase) and
the row of ``theta_M`` replaced by the phase condition ``theta_M(0) = 0`` (the drivetrain's
free rotation makes the orbit unique only up to a rigid rotation, as for the initial state
of a time response). On the orbit the tilts are zero, so ``W(t) = speed + q3'(t)``.

Linearised along the orbit the model splits exactly into two blocks, because the tilts do
not act on the drivetrain and every derivative of the brake rows with respect to ``q3'``
multiplies a tilt velocity (zero on the orbit):

- the **drivetrain** (12 states): ``A`` constant on each stiffness segment, so its
  monodromy is the exact product of two matrix exponentials;
- the **tilt** (4 states): the 2-DOF brake with ``W(t)`` in place of the speed, a smooth
  periodic system whose ``A(t)`` is a CasADi function (``q3'(t)`` as a sum of exponentials
  of the drivetrain's segment matrices); its monodromy comes from CVODES.

Examples
--------
>>> import brakectl
>>> res = brakectl.floquet(brakectl.preset("paper"), 5.0)
>>> res.stable, int(res.neutral.sum())
(True, 1)
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from brakectl.dynamics.floquet_spectrum import FloquetResult, spectrum
from brakectl.dynamics.periodic import PeriodicSystem
from brakectl.models.brake import brake_family
from brakectl.models.coupled import DRIVE, DRIVETRAIN, I_Q3, TILT, coupled_matrices
from brakectl.models.family import check_speed
from brakectl.models.mesh_stiffness import MeshStiffness, mesh_stiffness
from brakectl.models.params import Params

Q3_DOT = int(np.flatnonzero(DRIVE == 8 + I_Q3)[0])
"""Index of ``q3'`` among the drivetrain states."""

THETA_M = int(np.flatnonzero(DRIVE == 2)[0])
"""Index of ``theta_M`` among the drivetrain states (its row carries the phase condition)."""

TILT_RTOL = 1e-10
"""Relative tolerance of the tilt monodromy (Magnus step doubling): growth rates to about
``1e-10 / T`` 1/s."""

ORBIT_TOL = 1e-9
"""Largest residual of the shooting equations, relative to the orbit's largest state."""


@functools.cache
def _shooting():
    """``orbit(z_guess, Phi) -> z``: Newton on the drivetrain's one-period map
    ``[z; 1] -> Phi [z; 1]`` (``Phi`` the 13 x 13 augmented monodromy, column-major)."""
    import casadi as ca

    n = DRIVE.size
    z = ca.SX.sym("z", n)
    phi = ca.SX.sym("phi", (n + 1) ** 2)
    res = ca.mtimes(ca.reshape(phi, n + 1, n + 1), ca.vertcat(z, 1))[:n] - z
    res = ca.vertcat(res[:THETA_M], z[THETA_M], res[THETA_M + 1:])
    r = ca.Function("shooting_residual", [z, phi], [res])
    newton = ca.rootfinder("orbit", "newton", r, {"abstol": 1e-30, "max_iter": 3,
                                                   "error_on_fail": False})
    return newton, r


@dataclass(frozen=True, eq=False)
class PeriodicOrbit:
    """The ``T``-periodic steady state of the coupled model at one speed.

    Attributes
    ----------
    params : Params
    speed : float
        Nominal disc speed (rad/s).
    mesh : MeshStiffness
    x0 : ndarray (16,)
        State at ``t = 0`` (start of a two-pair part), ``[q, q']`` in ``DOFS`` order.
    residual : float
        Largest shooting residual relative to the largest state (after Newton).
    """

    params: Params
    speed: float
    mesh: MeshStiffness
    x0: np.ndarray
    residual: float

    def __repr__(self) -> str:
        return (f"PeriodicOrbit(speed={self.speed:g} rad/s, period={self.mesh.period:.6g} s, "
                f"residual={self.residual:.1e})")

    def segments(self):
        """``[(t_start, duration, A, x_eq, z)]`` of the drivetrain on the two segments:
        its states are ``x_eq + expm(A tau) (z - x_eq)`` at ``t_start + tau``."""
        from scipy.linalg import expm

        cm = coupled_matrices(self.params)
        b = cm.input_vector()[DRIVE]
        ms = self.mesh
        out, z, t = [], self.x0[DRIVE], 0.0
        for k, d in ((ms.k_max, ms.two_pair_duration),
                     (ms.k_min, ms.period - ms.two_pair_duration)):
            A = drivetrain_matrix(cm, k)
            x_eq = np.linalg.lstsq(A, -b, rcond=None)[0]
            out.append((t, d, A, x_eq, z))
            z = x_eq + expm(A * d) @ (z - x_eq)
            t += d
        return out


def drivetrain_matrix(cm, k: float) -> np.ndarray:
    """The drivetrain's 12 x 12 state matrix at mesh stiffness ``k`` (independent of ``W``)."""
    return cm.state_matrix(1.0, k)[np.ix_(DRIVE, DRIVE)]


def rigid_body_vectors(cm):
    """Right and left null vectors ``(v, w)`` of every drivetrain matrix: the free rotation
    ``v`` (angles, zero velocities) and ``w = [C v, M v]`` with ``w^T A(t) = 0``."""
    angles = np.zeros(8)
    g = cm.L  # L = [s1, -s1, 0, s2, s3, 0, 0, 0]: rotation a on motor/pinion, b on wheel/disc
    a, b = 1.0, -g[3] / g[4]
    angles[[2, 3]] = a
    angles[[4, I_Q3]] = b
    u = angles[list(DRIVETRAIN)]
    M = cm.M[np.ix_(DRIVETRAIN, DRIVETRAIN)]
    C = (cm.C_s + cm.c_m * np.outer(cm.L, cm.L))[np.ix_(DRIVETRAIN, DRIVETRAIN)]
    v = np.concatenate([u, np.zeros(6)])
    w = np.concatenate([C.T @ u, M.T @ u])
    return v, w


def periodic_orbit(params: Params, speed: float) -> PeriodicOrbit:
    """The periodic steady state at ``speed`` by shooting with a CasADi rootfinder.

    On the orbit the tilts are zero (the brake rows are homogeneous in the tilts), so the
    one-period map that matters is the drivetrain's, which is affine and exact: the product
    of the two segments' augmented matrix exponentials (forcing as a constant state). Newton
    (CasADi ``rootfinder``) solves ``x(T) - x(0) = 0`` with the ``theta_M`` row replaced by
    ``theta_M(0) = 0``, from the static equilibrium under the mean stiffness. ``ValueError``
    if the residual stays above :data:`ORBIT_TOL` of the largest state.

    Examples
    --------
    >>> import brakectl
    >>> from brakectl.dynamics.coupled_floquet import periodic_orbit
    >>> orb = periodic_orbit(brakectl.preset("paper"), 5.0)
    >>> float(orb.x0[2]), orb.residual < 1e-9
    (0.0, True)
    """
    from scipy.linalg import expm

    from brakectl.models.coupled import static_equilibrium

    speed = float(check_speed(speed))
    ms = mesh_stiffness(params, speed)
    cm = coupled_matrices(params)
    b = cm.input_vector()[DRIVE]
    n = DRIVE.size
    Phi = np.eye(n + 1)
    for k, d in ((ms.k_max, ms.two_pair_duration), (ms.k_min, ms.period - ms.two_pair_duration)):
        aug = np.zeros((n + 1, n + 1))
        aug[:n, :n] = drivetrain_matrix(cm, k)
        aug[:n, n] = b
        Phi = expm(aug * d) @ Phi
    newton, r = _shooting()
    phi = Phi.reshape(-1, order="F")
    guess = np.concatenate([static_equilibrium(params), np.zeros(8)])[DRIVE]
    z = np.asarray(newton(guess, phi), dtype=float).ravel()
    z[THETA_M] = 0.0  # the phase condition, exactly (Newton leaves rounding, ~1e-17)
    scale = float(np.abs(z).max())
    residual = float(np.abs(np.asarray(r(z, phi))).max()) / scale
    if not (np.all(np.isfinite(z)) and residual <= ORBIT_TOL):
        raise ValueError(f"no periodic steady state found at speed {speed:g} rad/s "
                         f"(shooting residual {residual:.1e} of the state)")
    x0 = np.zeros(16)
    x0[DRIVE] = z
    return PeriodicOrbit(params=params, speed=speed, mesh=ms, x0=x0, residual=residual)


def drivetrain_system(params: Params, speed: float) -> PeriodicSystem:
    """The drivetrain linearised along the orbit: two constant segments (exact monodromy)."""
    ms = mesh_stiffness(params, speed)
    cm = coupled_matrices(params)
    return PeriodicSystem.piecewise([(ms.two_pair_duration, drivetrain_matrix(cm, ms.k_max)),
                                     (ms.period - ms.two_pair_duration,
                                      drivetrain_matrix(cm, ms.k_min))])


def tilt_system(orbit: PeriodicOrbit) -> PeriodicSystem:
    """The tilts linearised along the orbit: the brake with ``W(t) = speed + q3'(t)``.

    ``q3'(t)`` on each segment is ``Re sum_i c_i exp(lambda_i tau)`` from the
    eigen-decomposition of that segment's drivetrain matrix (``tau`` the time since the
    segment's start); ``A(t)`` is a vectorised Python callable (Magnus integration, rtol
    :data:`TILT_RTOL`).
    """
    fam = brake_family(orbit.params)
    Minv = np.linalg.inv(fam.M)
    expansions = []
    for t0, d, A, x_eq, z in orbit.segments():
        lam, V = np.linalg.eig(A)
        expansions.append((t0, d, lam, V[Q3_DOT, :] * np.linalg.solve(V, z - x_eq)))
    A_t = np.zeros((4, 4))
    A_t[:2, 2:] = np.eye(2)
    A_t[2:, :2] = -Minv @ fam.K0
    C0, C1, G = Minv @ fam.C0, Minv @ fam.C1, Minv @ fam.G
    speed, split = orbit.speed, expansions[1][0]

    def matrix(times):
        times = np.asarray(times, dtype=float)
        W = np.full(times.shape, speed)
        for j, (t0, _d, lam, c) in enumerate(expansions):
            sel = (times < split) if j == 0 else (times >= split)
            W[sel] += np.real(np.exp(np.outer(times[sel] - t0, lam)) @ c)
        out = np.broadcast_to(A_t, (times.size, 4, 4)).copy()
        out[:, 2:, 2:] = -(C0 + C1 / W[:, None, None] + W[:, None, None] * G)
        return out

    return PeriodicSystem.smooth(matrix, orbit.mesh.period, breaks=[split], rtol=TILT_RTOL,
                                 vectorized=True)


def coupled_floquet(params: Params, speed: float) -> FloquetResult:
    """Floquet multipliers of the coupled model linearised along its periodic orbit.

    The 12 drivetrain multipliers (exact monodromy) and the 4 tilt multipliers (Magnus,
    rtol :data:`TILT_RTOL`), each mode embedded in the 16-state vector ``[q, q']``; the
    drivetrain's free rotation is the one neutral multiplier. ``blocks`` says which block
    each belongs to.

    Examples
    --------
    >>> import brakectl
    >>> res = brakectl.floquet(brakectl.preset("paper"), 12.0)   # above the brake's 6.66 rad/s
    >>> res.stable, res.blocks[res.dominant]
    (False, 'tilt')
    """
    orbit = periodic_orbit(params, speed)
    drive = drivetrain_system(params, orbit.speed)
    tilt = tilt_system(orbit)
    parts = []
    for name, sys, idx in (("drivetrain", drive, DRIVE), ("tilt", tilt, TILT)):
        m, V, neutral, errors = spectrum(sys.factors(), sys.period, sys.sample_matrices())
        modes = np.zeros((16, m.size), dtype=complex)
        modes[idx] = V
        parts.append((m, modes, neutral, errors, [name] * m.size))
    m = np.concatenate([p[0] for p in parts])
    modes = np.hstack([p[1] for p in parts])
    neutral = np.concatenate([p[2] for p in parts])
    errors = np.concatenate([p[3] for p in parts])
    blocks = [b for p in parts for b in p[4]]
    with np.errstate(divide="ignore"):
        order = np.argsort(-np.log(np.abs(m)), kind="stable")
    return FloquetResult(model=params, period=orbit.mesh.period, multipliers=m[order],
                         modes=modes[:, order], neutral=neutral[order], errors=errors[order],
                         blocks=tuple(blocks[i] for i in order), speed=orbit.speed)

