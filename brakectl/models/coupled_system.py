"""The coupled brake-gear model as interconnected python-control subsystems.

Seven blocks with named signals, joined by ``control.interconnect`` (signals of the same
name are connected):

- ``bearings`` (StateSpace): bearing blocks y1, y2 with the pad guide; in ``F_y1, F_y2``.
- ``motor`` (StateSpace): theta_M with bearing damping ``C_p1``; in ``T_m, T_s1_M``.
- ``shaft1`` (StateSpace, static): spring-damper theta_M - theta_P; out ``T_s1_M, T_s1_P``.
- ``gear`` (NonlinearIOSystem, linear time-varying): pinion and wheel theta_P, theta_R,
  meshing through ``k(t)`` and ``c_m``; out the bearing forces ``F_y1, F_y2``.
- ``shaft2`` (StateSpace, static): spring-damper theta_R - q3; out ``T_s2_R, T_s2_D``.
- ``disc`` (StateSpace): disc rotation q3 with bearing damping ``C_p2``; in ``T_L, T_s2_D``.
- ``brake`` (NonlinearIOSystem): disc tilts q1, q2, driven by ``q3_dot`` through
  ``W = speed + q3'``; linearised about ``q3' = 0`` it is :func:`brakectl.brake_system`.

Examples
--------
>>> import brakectl
>>> sys = brakectl.coupled_system(brakectl.preset("paper"), 4.0)
>>> sys.ninputs, sys.nstates, sys.input_labels
(2, 16, ['T_m', 'T_L'])
"""

from __future__ import annotations

import control as ct
import numpy as np

from brakectl.models.brake import brake_family
from brakectl.models.coupled import DOFS, linear_matrices, mesh_vector
from brakectl.models.family import check_speed_limits
from brakectl.models.mesh_stiffness import mesh_stiffness
from brakectl.models.params import Params

OUTPUTS = (*DOFS, *(f"{q}_dot" for q in DOFS))
"""Outputs of the coupled system: every coordinate and velocity."""


def _mass_block(name, masses, stiffness, damping, dofs, inputs, force_map):
    """``M q'' + C q' + K q = B u`` as a StateSpace with outputs q and q'."""
    n = len(dofs)
    Minv = np.diag(1.0 / np.asarray(masses, dtype=float))
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-Minv @ np.asarray(stiffness), -Minv @ np.asarray(damping)]])
    B = np.vstack([np.zeros((n, len(inputs))), Minv @ np.asarray(force_map, dtype=float)])
    states = [*dofs, *(f"{q}_dot" for q in dofs)]
    return ct.ss(A, B, np.eye(2 * n), np.zeros((2 * n, len(inputs))), name=name,
                 states=states, inputs=list(inputs), outputs=states)


def _shaft(name, k, c, a, b, torque_a, torque_b):
    """Static spring-damper between rotations ``a`` and ``b``: torques on each end."""
    D = -np.array([[k, -k, c, -c], [-k, k, -c, c]])
    return ct.ss(np.zeros((0, 0)), np.zeros((0, 4)), np.zeros((2, 0)), D, name=name,
                 inputs=[a, b, f"{a}_dot", f"{b}_dot"], outputs=[torque_a, torque_b])


def gear_system(params: Params, speed: float, k: float | None = None) -> ct.NonlinearIOSystem:
    """Pinion and wheel meshing through the time-varying stiffness (an LTV system).

    States ``theta_P, theta_R`` and velocities; inputs the bearing motion ``y1, y2,
    y1_dot, y2_dot`` and the shaft torques ``T_s1_P, T_s2_R``; outputs the rotations and
    velocities and the mesh forces on the bearings ``F_y1, F_y2``. The update depends on
    ``t`` through ``k(t)`` of :func:`brakectl.mesh_stiffness`; ``k`` (N/m) fixes it instead.
    """
    g = params.gear
    L = mesh_vector(params)
    s1, s2, s3 = L[0], L[3], L[4]
    wave = mesh_stiffness(params, speed)
    k_of_t = wave.k if k is None else (lambda t: k)
    c_m = g.damping("c_m")

    def force(t, x, u):
        delta = s1 * u[0] - s1 * u[1] + s2 * x[0] + s3 * x[1]
        ddelta = s1 * u[2] - s1 * u[3] + s2 * x[2] + s3 * x[3]
        return float(k_of_t(t)) * delta + c_m * ddelta

    def update(t, x, u, params_):
        f = force(t, x, u)
        return np.array([
            x[2], x[3],
            (u[4] - g.C_p1 * x[2] - s2 * f) / g.I_P,
            (u[5] - g.C_p2 * x[3] - s3 * f) / g.I_R,
        ])

    def output(t, x, u, params_):
        f = force(t, x, u)
        return np.array([x[0], x[1], x[2], x[3], -s1 * f, s1 * f])

    return ct.nlsys(update, output, name="gear",
                    states=["theta_P", "theta_R", "theta_P_dot", "theta_R_dot"],
                    inputs=["y1", "y2", "y1_dot", "y2_dot", "T_s1_P", "T_s2_R"],
                    outputs=["theta_P", "theta_R", "theta_P_dot", "theta_R_dot",
                             "F_y1", "F_y2"])


def nonlinear_brake_system(params: Params, speed: float) -> ct.NonlinearIOSystem:
    """The brake with the actual disc speed ``W = speed + q3_dot`` (input ``q3_dot``).

    ``M q'' + (C0 + C1 / W + W G) q' + K0 q = 0`` with the matrices of
    :func:`brakectl.brake_family`; states ``q1, q2, q1_dot, q2_dot``.
    """
    speed = float(check_speed_limits(speed))
    fam = brake_family(params)
    Minv = np.linalg.inv(fam.M)

    def update(t, x, u, params_):
        W = speed + u[0]
        C = fam.C0 + fam.C1 / W + W * fam.G
        return np.concatenate([x[2:], -Minv @ (fam.K0 @ x[:2] + C @ x[2:])])

    states = ["q1", "q2", "q1_dot", "q2_dot"]
    return ct.nlsys(update, lambda t, x, u, params_: x, name="brake", states=states,
                    inputs=["q3_dot"], outputs=states)


def coupled_subsystems(params: Params, speed: float, k: float | None = None) -> list:
    """The seven blocks of the coupled model (see the module docstring)."""
    speed = float(check_speed_limits(speed))
    g, b = params.gear, params.brake
    bearings = _mass_block(
        "bearings", [g.m_b1, g.m_b2], np.diag([g.k_y1, g.k_y2 + 4 * b.k * g.cst]),
        np.diag([g.damping("C_y1"), g.damping("C_y2") + 4 * b.d * g.cst]), ["y1", "y2"],
        ["F_y1", "F_y2"], np.eye(2))
    motor = _mass_block("motor", [g.I_M], [[0.0]], [[g.C_p1]], ["theta_M"],
                        ["T_m", "T_s1_M"], [[1.0, 1.0]])
    disc = _mass_block("disc", [b.I_D3], [[0.0]], [[g.C_p2]], ["q3"], ["T_L", "T_s2_D"],
                       [[1.0, 1.0]])
    shaft1 = _shaft("shaft1", g.k_s1, g.C_s1, "theta_M", "theta_P", "T_s1_M", "T_s1_P")
    shaft2 = _shaft("shaft2", g.k_s2, g.C_s2, "theta_R", "q3", "T_s2_R", "T_s2_D")
    return [bearings, motor, shaft1, gear_system(params, speed, k), shaft2, disc,
            nonlinear_brake_system(params, speed)]


def coupled_system(params: Params, speed: float, k: float | None = None) -> ct.InterconnectedSystem:
    """The coupled model as one interconnected python-control system.

    Parameters
    ----------
    params : Params
    speed : float
        Nominal disc speed (rad/s > 0).
    k : float, optional
        A constant mesh stiffness (N/m) instead of the wave ``k(t)``.

    Returns
    -------
    control.InterconnectedSystem
        Inputs ``T_m`` (on theta_M) and ``T_L`` (on q3), N m; outputs every coordinate and
        velocity (:data:`OUTPUTS`); states named ``block_state`` (see :func:`state_order`).
        It is nonlinear, so ``control.poles`` does not apply: take the poles of its
        linearisation :func:`coupled_state_space` (or of ``sys.linearize(x0, u0)``).
    """
    return ct.interconnect(coupled_subsystems(params, speed, k), inplist=["T_m", "T_L"],
                           inputs=["T_m", "T_L"], outlist=list(OUTPUTS), outputs=list(OUTPUTS),
                           name="coupled")


def coupled_state_space(params: Params, speed: float, k: float | None = None) -> ct.StateSpace:
    """The coupled model linearised about ``q3' = 0`` as a ``control.StateSpace``.

    :func:`coupled_system` is a nonlinear interconnection (the disc speed ``W = speed +
    q3'`` multiplies the brake's velocities, and ``k(t)`` varies), so ``control.poles``
    does not apply to it. This is its linearisation at a constant mesh stiffness, built
    from :func:`brakectl.linear_matrices`: the same as python-control's own
    ``coupled_system(params, speed, k=k).linearize(x0, u0)`` about the static equilibrium,
    but exact and with states named after the coordinates.

    Parameters
    ----------
    params : Params
    speed : float
        Disc speed Omega (rad/s > 0).
    k : float, optional
        Mesh stiffness (N/m); default the mean stiffness ``k_mean``.

    Returns
    -------
    control.StateSpace
        States ``y1, ..., q3, y1_dot, ..., q3_dot``; inputs ``T_m`` (on theta_M) and ``T_L``
        (on q3), N m; outputs every coordinate and velocity (:data:`OUTPUTS`).

    Examples
    --------
    >>> import control as ct, brakectl
    >>> sys = brakectl.coupled_state_space(brakectl.preset("paper"), 12.0)
    >>> bool(max(ct.poles(sys).real) > 0)   # squeal above the critical speed 6.658 rad/s
    True
    """
    M, C, K = linear_matrices(params, speed, k)
    n = len(DOFS)
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]])
    force = np.zeros((n, 2))
    force[DOFS.index("theta_M"), 0] = 1.0
    force[DOFS.index("q3"), 1] = 1.0
    B = np.vstack([np.zeros((n, 2)), Minv @ force])
    return ct.ss(A, B, np.eye(2 * n), np.zeros((2 * n, 2)), states=list(OUTPUTS),
                 inputs=["T_m", "T_L"], outputs=list(OUTPUTS), name="coupled_linear")


def state_order(sys: ct.InterconnectedSystem) -> np.ndarray:
    """Index of each coupled-model state ``[q, q_dot]`` (``DOFS`` order) in ``sys``'s states."""
    labels = [name for block in sys.syslist for name in block.state_labels]
    return np.array([labels.index(name) for name in OUTPUTS])
