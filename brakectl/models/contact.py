"""Unilateral contact of the paper's brake: pads that lift off (docs/nonlinear.md).

The linear brake (:func:`brakectl.brake_family`, docs/model.md) has its contact stiffness
``k`` and damping ``d`` only in the rank-one terms ``k b e1^T`` and ``d b e1^T``: every
contact point ``i`` carries the normal force

    N_i = N0 + k g_i . q + d g_i . q',

``g_i`` its penetration per unit tilt, and pushes on the disc with the moment ``-N_i a_i``,
``a_i`` its signed moment arm per unit normal force (normal and friction force together,
``T_i = mu N_i``). With the reading of docs/model.md (eq. 27: both points of a pad are
pressed as one piston, ``N1 = N3`` and ``N2 = N4``; rows 6-7 of eq. 34/35 for the arms):

    pad A (points 1, 3, face -h/2):  g = +r e1,  pad B (points 2, 4, face +h/2):  g = -r e1,
    a_1 = -a_2 = (r, -mu h),   a_3 = -a_4 = (r cos alpha, -r sin alpha),

so that ``sum_i N0 a_i = 0`` (the preloads balance) and ``sum_i a_i g_i^T = b e1^T`` (the
linear model exactly). A point cannot pull: its force is ``max(N_i, 0)``, and where ``N_i``
would be negative it has lifted off and carries neither normal nor friction force. In the
form ``M q'' + C q' + K q + f(q, q') = 0`` of the nonlinear model contract the remainder is

    f(q, q') = sum_i max(-N_i, 0) a_i,

zero while every point is in contact (the model is then exactly linear). The preload's own
moment terms (the ``N0`` entries of ``K`` and the friction-direction damping ``C1 / speed``)
stay linear: they are the linearisation of the preload's moment about the equilibrium and
are not switched with the contact state (docs/nonlinear.md says how large they are at
lift-off). The two-contact variant has points 1 and 2 only.

The law is written once (:func:`contact_remainder`) for numbers and for CasADi symbols; the
2-DOF :class:`LiftOffBrake` (a :class:`~brakectl.models.contract.NonlinearModel`) and the
coupled brake-gear simulation both use it.

Examples
--------
>>> import numpy as np, brakectl
>>> from brakectl.models.contact import LiftOffBrake
>>> m = LiftOffBrake(brakectl.preset("paper"))
>>> m.dofs, m.smooth
(('q1', 'q2'), False)
>>> np.asarray(m.force_values([1e-4, 0.0], [0.0, 0.0])).tolist()   # all in contact
[0.0, 0.0]
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from brakectl.models.brake import brake_family
from brakectl.models.params import Params


@dataclass(frozen=True)
class ContactPoint:
    """One contact point of a pad on the disc.

    Attributes
    ----------
    name : str
        ``"P1"`` .. ``"P4"`` (paper eq. 3-6).
    penetration : tuple of float
        ``g``: penetration per unit tilt (m/rad), ``N = N0 + k g.q + d g.q'``.
    arm : tuple of float
        ``a``: moment on the tilts per unit normal force, normal and friction together
        (N m/N); the point pushes with ``-max(N, 0) a``.
    """

    name: str
    penetration: tuple[float, float]
    arm: tuple[float, float]


def contact_points(params: Params) -> tuple[ContactPoint, ...]:
    """The contact points of the brake (module documentation): four, or two for the
    ``two_contact`` model."""
    b = params.brake
    r, h, mu = b.r, b.h, b.mu
    a12 = (r, -mu * h)
    pts = [ContactPoint("P1", (r, 0.0), a12),
           ContactPoint("P2", (-r, 0.0), (-a12[0], -a12[1]))]
    if params.model != "two_contact":
        a34 = (r * math.cos(b.alpha), -r * math.sin(b.alpha))
        pts += [ContactPoint("P3", (r, 0.0), a34),
                ContactPoint("P4", (-r, 0.0), (-a34[0], -a34[1]))]
    return tuple(pts)


def _positive_part(x):
    import casadi as ca

    if isinstance(x, ca.SX | ca.MX | ca.DM):
        return ca.fmax(x, 0)
    return np.maximum(x, 0.0)


def normal_forces(points, N0, k, d, q, v) -> list:
    """``N_i = N0 + k g_i.q + d g_i.q'`` of every point, unclipped (negative: lifted off).

    ``q``, ``v`` index as ``q[0], q[1]`` (the tilts): numpy arrays (then over any trailing
    axes) or CasADi column vectors; ``points``' numbers, ``N0``, ``k``, ``d`` may be numbers
    or CasADi symbols (the coupled simulation passes them as model data)."""
    out = []
    for p in points:
        g = p.penetration
        out.append(N0 + k * (g[0] * q[0] + g[1] * q[1]) + d * (g[0] * v[0] + g[1] * v[1]))
    return out


def contact_remainder(points, N0, k, d, q, v) -> list:
    """``f = sum_i max(-N_i, 0) a_i`` as two entries ``[f_q1, f_q2]`` (the part of the
    contact moment the linear model does not have: zero while every point is in contact)."""
    f = [0.0, 0.0]
    for p, N in zip(points, normal_forces(points, N0, k, d, q, v), strict=True):
        lost = _positive_part(-N)
        f = [f[0] + lost * p.arm[0], f[1] + lost * p.arm[1]]
    return f


MAX_POINTS = 4
"""Contact points of the brake (the two-contact variant fills two; the others are empty)."""

CONTACT_DATA = 3 + 4 * MAX_POINTS
"""Length of :func:`contact_data`: ``N0, k, d``, then ``g`` (2) and ``a`` (2) per point."""


def contact_data(params: Params) -> np.ndarray:
    """The law as numbers, for a CasADi function that takes it as data (the coupled
    simulation): ``[N0, k, d, g_1, a_1, ..., g_4, a_4]``; an absent point has ``g = a = 0``
    (its normal force stays ``N0``, its remainder zero)."""
    b = params.brake
    out = np.zeros(CONTACT_DATA)
    out[:3] = b.N0, b.k, b.d
    for i, p in enumerate(contact_points(params)):
        out[3 + 4 * i:7 + 4 * i] = (*p.penetration, *p.arm)
    return out


def remainder_from_data(data, q, v) -> list:
    """:func:`contact_remainder` with the law given as :func:`contact_data` (numbers or a
    CasADi vector)."""
    pts = [ContactPoint(f"P{i + 1}", (data[3 + 4 * i], data[4 + 4 * i]),
                        (data[5 + 4 * i], data[6 + 4 * i])) for i in range(MAX_POINTS)]
    return contact_remainder(pts, data[0], data[1], data[2], q, v)


@dataclass(frozen=True)
class _Mode:
    """The critical mode at a crossing, as :meth:`LiftOffBrake.lift_off_amplitude` and
    :meth:`LiftOffBrake.first_harmonic_drift` read it from a Hopf point."""

    omega: float
    eigenvector: np.ndarray
    adjoint: np.ndarray


@dataclass(frozen=True, eq=False)
class LiftOffBrake:
    """The paper's 2-DOF brake with unilateral contact (module documentation).

    A :class:`~brakectl.models.contract.NonlinearModel`: ``linear_family()`` is
    :func:`brakectl.brake_family` of ``params`` (the exact linearisation at the equilibrium
    ``q = 0``, where every point carries its preload), ``force`` the lift-off remainder as
    CasADi, ``smooth = False`` (the kind of its Hopf points comes from the lift-off,
    :meth:`hopf_kind`).

    Attributes
    ----------
    params : Params
    """

    params: Params

    smooth = False
    """The force has a kink where a point lifts off; it is zero near the equilibrium."""

    def __post_init__(self):
        if not isinstance(self.params, Params):
            raise ValueError("LiftOffBrake: params must be a Params, got "
                             f"{type(self.params).__name__}")

    # the nonlinear model contract
    def linear_family(self):
        return brake_family(self.params)

    @property
    def dofs(self) -> tuple[str, ...]:
        return ("q1", "q2")

    @property
    def dof_units(self) -> tuple[str, ...]:
        """The DOFs' unit: the disc tilts are angles (rad)."""
        return ("rad", "rad")

    @property
    def name(self) -> str:
        return f"paper brake with pad lift-off ({self.params.model})"

    @property
    def points(self) -> tuple[ContactPoint, ...]:
        return contact_points(self.params)

    def _law(self):
        b = self.params.brake
        return self.points, b.N0, b.k, b.d

    def force(self, q, v, speed):
        """``f(q, v)`` (2 x 1) of CasADi column vectors (the speed does not enter)."""
        import casadi as ca

        pts, N0, k, d = self._law()
        return ca.vertcat(*contact_remainder(pts, N0, k, d, q, v))

    def events(self, q, v, speed):
        """The normal forces (one per point) as CasADi: a sign change is a lift-off."""
        import casadi as ca

        pts, N0, k, d = self._law()
        return ca.vertcat(*normal_forces(pts, N0, k, d, q, v))

    def force_values(self, q, v) -> np.ndarray:
        """``f`` in numpy: ``q``, ``v`` of shape (2,) or (2, samples)."""
        pts, N0, k, d = self._law()
        return np.asarray(contact_remainder(pts, N0, k, d, np.asarray(q, float),
                                            np.asarray(v, float)))

    def normal_force_values(self, q, v) -> np.ndarray:
        """The unclipped normal forces (points, ...) in numpy (N; negative: lifted off)."""
        pts, N0, k, d = self._law()
        return np.asarray(normal_forces(pts, N0, k, d, np.asarray(q, float),
                                        np.asarray(v, float)))

    def lift_off_amplitude(self, hopf) -> np.ndarray:
        """Amplitude per DOF (half peak-to-peak) of the critical mode at the Hopf point
        ``hopf`` at which the first point's normal force reaches zero (docs/nonlinear.md).

        With ``x = Re(c phi e^{i w t})`` the normal force of point ``i`` is
        ``N_i = N0 + Re(c (k + i w d) g_i.phi_q e^{i w t})``; it first reaches zero at
        ``|c|* = N0 / max_i |(k + i w d) g_i.phi_q|``, and ``amplitude_j = |c|* |phi_qj|``.
        """
        pts, N0, k, d = self._law()
        phi = np.asarray(hopf.eigenvector)[:2]
        w = hopf.omega
        worst = max(abs((k + 1j * w * d) * (np.asarray(p.penetration) @ phi)) for p in pts)
        return N0 * np.abs(phi) / worst

    def critical_mode(self, speed: float, frequency_hz: float):
        """``(q, p, slope)`` of the linearisation at a crossing: ``A q = i w q`` (unit norm,
        states ``[q; q']``), ``A^H p = -i w p`` with ``p^H q = 1``, and ``Re dlambda/ds =
        Re p^H A'(s) q`` (central difference of ``A(s)``): the data of a Hopf point
        (:class:`brakectl.nonlinear.lyapunov.Hopf`) that :meth:`hopf_kind` works from."""
        fam = self.linear_family()
        A = fam.state_matrix(speed)
        w = 2 * math.pi * frequency_hz
        lam, V = np.linalg.eig(A)
        q = V[:, int(np.argmin(np.abs(lam - 1j * w)))]
        q = q / np.linalg.norm(q)
        lamL, W = np.linalg.eig(A.conj().T)
        p = W[:, int(np.argmin(np.abs(lamL + 1j * w)))]
        p = p / np.conj(np.vdot(p, q))
        h = 1e-6 * speed
        dA = (fam.state_matrix(speed + h) - fam.state_matrix(speed - h)) / (2 * h)
        return q, p, float(np.real(np.vdot(p, dA @ q)))

    def first_harmonic_drift(self, hopf, amplitude: float) -> float:
        """``Re <p, g_1>`` of the critical mode at q1 amplitude ``amplitude`` (rad): the
        averaged (describing-function) effect of the lift-off on the mode's growth, per
        unit of the mode's complex amplitude (1/s). Negative: lift-off damps the mode, the
        cycles' speed grows with their amplitude beyond lift-off."""
        phi = np.asarray(hopf.eigenvector)
        c = amplitude / abs(phi[0])
        theta = np.linspace(0.0, 2 * math.pi, 4096, endpoint=False)
        x = np.real(c * phi[:, None] * np.exp(1j * theta)[None, :])
        f = self.force_values(x[:2], x[2:])
        Minv = np.linalg.inv(self.linear_family().M)
        g = np.vstack([np.zeros_like(f), -Minv @ f])
        g1 = 2 * np.mean(g * np.exp(-1j * theta)[None, :], axis=1)   # x ~ Re(c phi e^{it})
        return float(np.real(np.vdot(hopf.adjoint, g1)) / c)

    def start_amplitude(self, hopf) -> float:
        """``|z|`` of the first cycle of a branch (``x = 2 Re(z q e^{i w t})``, ``q`` the
        Hopf point's unit eigenvector): half the lift-off amplitude, on the linear stretch,
        where the critical mode at the crossing is an exact cycle."""
        return 0.5 * float(self.lift_off_amplitude(hopf)[0]) / (2 * abs(hopf.eigenvector[0]))

    def hopf_kind(self, crossing) -> str:
        """The kind decided by the lift-off: the model is linear below the lift-off
        amplitude (the branch of cycles is vertical at the crossing up to it); beyond it the
        averaged first harmonic of the lift-off force along the critical mode sets the
        branch's direction: ``"supercritical"`` if the cycles move to the unstable side
        (speeds above a destabilising crossing), ``"subcritical"`` if they fold back below
        it (docs/nonlinear.md)."""
        q, p, slope = self.critical_mode(crossing.value, crossing.frequency_hz)
        h = _Mode(2 * math.pi * crossing.frequency_hz, q, p)
        drift = self.first_harmonic_drift(h, 1.05 * float(self.lift_off_amplitude(h)[0]))
        # the cycle's speed moves by -drift / slope beyond lift-off
        return "supercritical" if -drift / slope > 0 else "subcritical"

    # the model contract: the brake's parameters
    def parameter_names(self) -> tuple[str, ...]:
        return self.params.parameter_names()

    def value(self, name: str) -> float:
        return self.params.value(name)

    def with_value(self, name: str, value: float) -> LiftOffBrake:
        return LiftOffBrake(self.params.with_value(name, value))

    def unit(self, name: str) -> str:
        return self.params.unit(name)

    def __repr__(self) -> str:
        return f"LiftOffBrake({self.params.model}, N0={self.params.brake.N0:g} N)"
