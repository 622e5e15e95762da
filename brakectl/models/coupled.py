"""The brake coupled with a helical gear stage: 8-DOF matrices (paper section 5; docs/model.md).

Degrees of freedom ``q = [y1, y2, theta_M, theta_P, theta_R, q1, q2, q3]``: the two
bearing-block displacements (m), motor, pinion and wheel rotation, the disc tilts and the
disc rotation (rad; rotations are deviations from the nominal rotation). The equations are

    M q'' + C(W) q' + (K_s + k(t) L^T L) q = F,        W = speed + q3',

with ``C(W) = C_s + c_m L^T L + C1/W + W G``: ``C1`` the brake's friction-direction damping
and ``G`` its gyroscopic matrix, both acting on the tilts only. Linearised about ``q3' = 0``
the brake rows are exactly the 2-DOF brake of :mod:`brakectl.models.brake`.

Examples
--------
>>> import brakectl
>>> cm = brakectl.coupled_matrices(brakectl.preset("paper"))
>>> cm.dofs[5], cm.M.shape
('q1', (8, 8))
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from brakectl.models.brake import brake_family
from brakectl.models.contact import contact_data
from brakectl.models.family import check_speed_limits
from brakectl.models.mesh_stiffness import mesh_stiffness
from brakectl.models.params import Params

DOFS = ("y1", "y2", "theta_M", "theta_P", "theta_R", "q1", "q2", "q3")
"""Degrees of freedom of the coupled model, in matrix order."""

STATES = (*DOFS, *(f"{q}_dot" for q in DOFS))
"""State names: the coordinates, then their velocities (suffix ``_dot``)."""

BRAKE = slice(5, 7)
"""Rows and columns of the disc tilts q1, q2."""

DRIVETRAIN = (0, 1, 2, 3, 4, 7)
"""Indices of the drivetrain coordinates (all but the tilts, which do not feed back)."""

I_Q3 = 7
"""Index of the disc rotation q3."""

DRIVE = np.array([*DRIVETRAIN, *(8 + i for i in DRIVETRAIN)])
"""Drivetrain coordinates and velocities in the state vector ``[q; q']`` (16)."""

TILT = np.array([BRAKE.start, BRAKE.start + 1, 8 + BRAKE.start, 8 + BRAKE.start + 1])
"""Tilts ``q1, q2`` and their velocities in the state vector (the 2-DOF brake's states)."""


def mesh_vector(params: Params) -> np.ndarray:
    """``L`` with mesh deflection ``delta = L q``: ``[s1, -s1, 0, s2, s3, 0, 0, 0]``.

    ``s1 = cos(beta) cos(alpha_g)``, ``s2 = R_p cos(beta)``, ``s3 = R_r cos(beta)`` (paper
    Table 2, eq. 37).
    """
    g = params.gear
    s1 = math.cos(g.beta) * math.cos(g.alpha_g)
    cb = math.cos(g.beta)
    return np.array([s1, -s1, 0.0, g.R_p * cb, g.R_r * cb, 0.0, 0.0, 0.0])


@dataclass(frozen=True, eq=False)
class CoupledMatrices:
    """The parts of the coupled 8-DOF equations of motion.

    Attributes
    ----------
    M : ndarray (8, 8)
        ``diag(m_b1, m_b2, I_M, I_P, I_R, I_D1, I_D2, I_D3)``.
    C_s : ndarray (8, 8)
        Speed-independent damping: bearings and pad guide, shafts, bearing torsional
        damping, and the brake's tilt and contact damping. Mesh damping not included.
    K_s : ndarray (8, 8)
        Stiffness without the mesh: bearings and pad guide, shafts, brake tilt rows.
    L : ndarray (8,)
        Mesh vector, ``delta = L q``.
    c_m : float
        Mesh damping (N s/m), acting as ``c_m L^T L``.
    C1 : ndarray (8, 8)
        Friction-direction damping times speed: the brake term is ``C1 / W``.
    G : ndarray (8, 8)
        Gyroscopic matrix per rad/s: the brake term is ``W G``.
    F : ndarray (8,)
        Constant generalised forces: ``T_m`` on theta_M, ``T_L = T_m R_r / R_p`` on q3.
    dofs : tuple of str
    contact : ndarray or None
        The brake's unilateral contact law (:func:`brakectl.models.contact.contact_data`):
        the tilt rows carry the lift-off remainder ``f(q1, q2, q1', q2')`` of the 2-DOF
        brake on top of the linear rows (``None``: bilateral, linear contact).
    """

    M: np.ndarray
    C_s: np.ndarray
    K_s: np.ndarray
    L: np.ndarray
    c_m: float
    C1: np.ndarray
    G: np.ndarray
    F: np.ndarray
    dofs: tuple[str, ...] = DOFS
    contact: np.ndarray | None = None

    def damping(self, W: float) -> np.ndarray:
        """``C(W) = C_s + c_m L^T L + C1 / W + W G`` at disc speed ``W`` (rad/s)."""
        return self.C_s + self.c_m * np.outer(self.L, self.L) + self.C1 / W + W * self.G

    def stiffness(self, k: float) -> np.ndarray:
        """``K_s + k L^T L`` at mesh stiffness ``k`` (N/m)."""
        return self.K_s + k * np.outer(self.L, self.L)

    def state_matrix(self, speed: float, k: float) -> np.ndarray:
        """``A = [[0, I], [-M^-1 K, -M^-1 C]]`` linearised about ``q3' = 0``."""
        Minv = np.diag(1.0 / np.diag(self.M))
        A = np.zeros((16, 16))
        A[:8, 8:] = np.eye(8)
        A[8:, :8] = -Minv @ self.stiffness(k)
        A[8:, 8:] = -Minv @ self.damping(speed)
        return A

    def input_vector(self) -> np.ndarray:
        """``b = [0, M^-1 F]``: the constant forcing of the first-order form."""
        return np.concatenate([np.zeros(8), self.F / np.diag(self.M)])


def coupled_matrices(params: Params) -> CoupledMatrices:
    """Assemble the coupled model's matrices as written in docs/model.md.

    Examples
    --------
    >>> import brakectl
    >>> cm = brakectl.coupled_matrices(brakectl.preset("paper"))
    >>> float(cm.K_s[4, 7]) # shaft 2 couples the wheel and the disc rotation
    -100000.0
    """
    g, b = params.gear, params.brake
    M = np.diag([g.m_b1, g.m_b2, g.I_M, g.I_P, g.I_R, b.I_D1, b.I_D2, b.I_D3])
    fam = brake_family(params)

    K = np.zeros((8, 8))
    C = np.zeros((8, 8))
    K[0, 0] = g.k_y1
    C[0, 0] = g.damping("C_y1")
    K[1, 1] = g.k_y2 + 4 * b.k * g.cst
    C[1, 1] = g.damping("C_y2") + 4 * b.d * g.cst
    for i, j, ks, cs in ((2, 3, g.k_s1, g.C_s1), (4, 7, g.k_s2, g.C_s2)):
        K[np.ix_([i, j], [i, j])] += ks * np.array([[1.0, -1.0], [-1.0, 1.0]])
        C[np.ix_([i, j], [i, j])] += cs * np.array([[1.0, -1.0], [-1.0, 1.0]])
    for i, cp in ((2, g.C_p1), (3, g.C_p1), (4, g.C_p2), (7, g.C_p2)):
        C[i, i] += cp
    K[BRAKE, BRAKE] = fam.K0
    C[BRAKE, BRAKE] = fam.C0
    C1 = np.zeros((8, 8))
    C1[BRAKE, BRAKE] = fam.C1
    G = np.zeros((8, 8))
    G[BRAKE, BRAKE] = fam.G

    F = np.zeros(8)
    F[2] = params.load.T_m
    F[I_Q3] = params.load.T_m * g.R_r / g.R_p
    return CoupledMatrices(M=M, C_s=C, K_s=K, L=mesh_vector(params), c_m=g.damping("c_m"),
                           C1=C1, G=G, F=F, contact=contact_data(params))


def linear_matrices(params: Params, speed: float, k: float | None = None):
    """``(M, C, K)`` of the coupled model linearised about ``q3' = 0``.

    Parameters
    ----------
    params : Params
    speed : float
        Disc speed Omega (rad/s > 0).
    k : float, optional
        Mesh stiffness (N/m); default the mean stiffness ``k_mean``.

    Examples
    --------
    >>> import brakectl
    >>> M, C, K = brakectl.linear_matrices(brakectl.preset("paper"), 10.0)
    >>> float(C[5, 6])   # gyroscopic term speed * I_D3
    3.2
    """
    speed = float(check_speed_limits(speed))
    if k is None:
        k = mesh_stiffness(params, speed).k_mean
    cm = coupled_matrices(params)
    return cm.M.copy(), cm.damping(speed), cm.stiffness(k)


def static_equilibrium(params: Params, k: float | None = None) -> np.ndarray:
    """Coordinates ``q`` (8,) of the static equilibrium under the torques, ``theta_M = 0``.

    The drivetrain turns freely (rigid-body mode), so ``K q = F`` fixes ``q`` only up to
    a rigid rotation of all angles; ``theta_M = 0`` picks one. The tilts are zero.

    Parameters
    ----------
    params : Params
    k : float, optional
        Mesh stiffness (N/m); default ``k_mean``.

    Examples
    --------
    >>> import brakectl
    >>> q = brakectl.static_equilibrium(brakectl.preset("paper"))
    >>> float(q[2]), float(q[5])
    (0.0, 0.0)
    """
    cm = coupled_matrices(params)
    if k is None:
        g = params.gear
        k = (g.epsilon - 1.0) * g.k_max + (2.0 - g.epsilon) * g.k_min
    K = cm.stiffness(k)
    free = [i for i in DRIVETRAIN if i != 2]
    sub = K[np.ix_(DRIVETRAIN, free)]
    rhs = cm.F[list(DRIVETRAIN)]
    sol, *_ = np.linalg.lstsq(sub, rhs, rcond=None)
    residual = np.linalg.norm(sub @ sol - rhs)
    if residual > 1e-9 * max(np.linalg.norm(rhs), 1e-300):
        raise ValueError(
            "the torques have a component along the drivetrain's rigid-body rotation; "
            "no static equilibrium exists"
        )
    q = np.zeros(8)
    q[free] = sol
    return q
