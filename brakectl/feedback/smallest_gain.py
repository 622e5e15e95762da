"""The smallest velocity feedback that keeps the brake stable over a speed range.

Velocity feedback ``M = -t G q_dot`` with a fixed gain pattern ``G = diag(direction)`` (the
tilt rate ``q_i_dot`` drives the moment ``M_i``) and a scalar size ``t >= 0``. The closed loop
is ``A(s; t) = A(s; 0) + t dA``. Its crossings ``(A(s; t) - i omega I) v = 0``, ``c^H v = 1``
(:func:`brakectl.stability.engines.crossing.state_crossing_equations`) form curves in the
``(t, s)`` plane; more feedback removes the unstable speeds, so the smallest ``t`` that leaves
no crossing in ``[lo, hi]`` is the largest ``t`` on those curves with ``lo <= s <= hi``:

    maximise t   over (t, s, omega, v)   subject to the crossing equations, lo <= s <= hi,

a CasADi NLP solved by IPOPT from each open-loop crossing. The optimum is either a fold
(the crossing curve turns back: an unstable window closes inside the range) or a crossing at
a range end. The answer is then certified by :func:`brakectl.critical_speeds` of the closed
loop: stable throughout the range at ``t (1 + margin)`` and unstable somewhere in it at
``t (1 - margin)``.

Examples
--------
>>> import brakectl
>>> res = brakectl.smallest_velocity_gain(brakectl.preset("paper"), (0.01, 1000.0))
>>> res.certified, round(res.scale, 4), res.active
(True, 4.5958, 'fold')
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from brakectl.feedback.closed_loop import ClosedLoop, closed_loop
from brakectl.models.brake import INPUTS
from brakectl.models.family import SpeedFamily
from brakectl.stability.critical_speed import CriticalSpeeds, critical_speeds
from brakectl.stability.engines.crossing import (
    null_vectors,
    pack_parameters,
    qep_matrix,
    residual_scale,
    state_crossing_equations,
    unpack_symbols,
)
from brakectl.stability.range import check_range

if TYPE_CHECKING:
    import casadi as ca

RATES = ("q1_dot", "q2_dot")


@dataclass(frozen=True, eq=False)
class SmallestGain:
    """The smallest velocity feedback ``t G`` that keeps the brake stable over a range.

    Attributes
    ----------
    gains : ndarray
        ``t * direction``: the gain of each tilt rate onto its moment (N m s/rad).
    direction : ndarray
        The gain pattern ``G`` (diagonal).
    scale : float
        ``t``.
    speed, frequency_hz : float
        Where the limiting crossing sits (rad/s) and its frequency (Hz).
    active : {"fold", "range end"}
        Whether an unstable window closes inside the range, or a crossing sits at its end.
    speed_range : (float, float)
    above, below : CriticalSpeeds
        Certified crossings of the closed loop at ``t (1 + margin)`` and ``t (1 - margin)``.
    certified : bool
        ``above`` is stable throughout the range and ``below`` is not.
    loop : ClosedLoop
        The closed loop at ``t``.
    """

    gains: np.ndarray
    direction: np.ndarray
    scale: float
    speed: float
    frequency_hz: float
    active: str
    speed_range: tuple[float, float]
    above: CriticalSpeeds
    below: CriticalSpeeds
    certified: bool
    loop: ClosedLoop

    def __repr__(self) -> str:
        return (f"SmallestGain(gains={np.round(self.gains, 6).tolist()}, {self.active} at "
                f"{self.speed:.6g} rad/s, certified={self.certified})")

    @property
    def model(self):
        return self.loop.model

    def to_dict(self) -> dict:
        return {"gains": [float(g) for g in self.gains], "scale": self.scale,
                "speed": self.speed, "frequency_hz": self.frequency_hz, "active": self.active,
                "speed_range": list(self.speed_range), "certified": self.certified,
                "above": self.above.summary, "below": self.below.summary}


@functools.cache
def _solver(n: int) -> ca.Function:
    """IPOPT for ``max t`` s.t. the crossing equations of ``A(s; 0) + t dA`` (built once)."""
    import casadi as ca

    x = ca.SX.sym("x", 2 * n + 3)  # t, s, omega, Re v, Im v
    p = ca.SX.sym("p", 4 * n * n + 2 * n + 1 + n * n)  # the open loop packed, then dA
    (A0, *rest), c, scale = unpack_symbols(p, n, 4)
    dA = ca.reshape(p[4 * n * n + 2 * n + 1:], n, n)
    g = state_crossing_equations(x[1:], (A0 + x[0] * dA, *rest), c, scale)
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
            "show_eval_warnings": False,  # a NaN trial point is IPOPT's to reject, quietly
            "ipopt.tol": 1e-12, "ipopt.max_iter": 500}
    return ca.nlpsol("smallest_gain", "ipopt", {"x": x, "p": p, "f": -x[0], "g": g}, opts)


def _maximise(n: int, x0, p, s_lo: float, s_hi: float) -> np.ndarray | None:
    """IPOPT from ``x0`` with ``s_lo <= s <= s_hi``; ``None`` if it does not converge."""
    lbx = np.full(2 * n + 3, -np.inf)
    ubx = np.full(2 * n + 3, np.inf)
    lbx[:3], ubx[1] = (0.0, s_lo, 0.0), s_hi
    solver = _solver(n)
    sol = solver(x0=x0, p=p, lbx=lbx, ubx=ubx, lbg=0, ubg=0)
    return np.asarray(sol["x"]).ravel() if solver.stats()["success"] else None


def smallest_velocity_gain(model, speed_range, *, direction=None, sensors=None,
                           actuators=None, margin: float = 1e-5) -> SmallestGain:
    """The smallest ``t`` with ``M = -t diag(direction) q_dot`` stable over ``speed_range``.

    Parameters
    ----------
    model : Params or SpeedFamily
        The brake, or a model file's family with ``[io]`` inputs and sensors (any model
        :func:`brakectl.closed_loop` takes).
    speed_range : (float, float)
        ``(lo, hi)`` in rad/s over which the closed loop must be stable.
    direction : sequence of float, optional
        Gain pattern: ``direction[i]`` weights the feedback of ``sensors[i]`` onto
        ``actuators[i]`` (non-negative, not all zero; default all ones).
    sensors, actuators : sequence of str, optional
        The velocities fed back and the inputs they drive, in pairs. Default: the paper
        brake's ``q1_dot, q2_dot`` onto ``M1, M2``; a family's ``[io]`` outputs onto its
        ``[io]`` inputs (as many of each).
    margin : float
        Relative step in ``t`` for the certification on both sides.

    Returns
    -------
    SmallestGain

    Raises
    ------
    ValueError
        For a bad direction, or when the open loop has no crossing in the range to start
        from (it is then stable or unstable throughout; the message says which).
    """
    lo, hi = check_range(speed_range)
    sensors, actuators = _pairs(model, sensors, actuators)
    d = np.ones(len(sensors)) if direction is None else np.asarray(direction, dtype=float)
    if d.ndim != 1 or len(d) != len(sensors) or not np.all(np.isfinite(d)) or np.any(d < 0) \
            or not np.any(d):
        raise ValueError(f"direction must be {len(sensors)} non-negative numbers, not all zero; "
                         f"got {direction!r}")
    base = closed_loop(model, np.diag(d), sensors=sensors, actuators=actuators)
    open_loop = base.with_value("gain", 0.0)
    dA = base.A0 - open_loop.A0
    start = critical_speeds(open_loop, (lo, hi))
    if not start.crossings:
        state = "unstable" if start.unstable_poles[0] else "stable"
        raise ValueError(f"the open loop has no crossing in {lo:g}..{hi:g} rad/s: it is "
                         f"{state} throughout the range (nothing to start the search from)")
    n = base.n
    best = None
    for c in start.crossings:
        v0, _ = null_vectors(qep_matrix(open_loop, 2j * math.pi * c.frequency_hz, c.speed))
        v0 = v0 / np.linalg.norm(v0)
        w0 = 2 * math.pi * c.frequency_hz
        scale = residual_scale(open_loop, c.speed, w0)
        p = np.concatenate([pack_parameters(open_loop, v0, scale), dA.ravel(order="F")])
        x = _maximise(n, np.concatenate([[0.0, c.speed, w0], v0.real, v0.imag]), p, lo, hi)
        if x is None:
            continue
        end = lo if abs(x[1] - lo) < abs(x[1] - hi) else hi
        if abs(x[1] - end) < 1e-6 * end:  # IPOPT stays inside the bounds: pin s to the end
            x = _maximise(n, x, p, end, end)
        if x is not None and (best is None or x[0] > best[0]):
            best = (x, p)
    if best is None:
        raise ValueError("IPOPT found no crossing curve to follow from the open-loop crossings")
    t, s, w = (float(v) for v in best[0][:3])
    at_end = s in (lo, hi)
    above = critical_speeds(base.with_value("gain", t * (1 + margin)), (lo, hi))
    below = critical_speeds(base.with_value("gain", t * (1 - margin)), (lo, hi))
    certified = above.critical_speed is None and below.critical_speed is not None
    return SmallestGain(gains=t * d, direction=d, scale=t, speed=s,
                        frequency_hz=w / (2 * math.pi),
                        active="range end" if at_end else "fold", speed_range=(lo, hi),
                        above=above, below=below, certified=certified,
                        loop=base.with_value("gain", t))


def _pairs(model, sensors, actuators) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """The sensors and actuators of the feedback (see :func:`smallest_velocity_gain`)."""
    if isinstance(model, SpeedFamily):
        default = tuple(model.outputs), tuple(model.inputs)
    else:
        default = RATES, INPUTS
    sensors = default[0] if sensors is None else tuple(sensors)
    actuators = default[1] if actuators is None else tuple(actuators)
    if not sensors or len(sensors) != len(actuators):
        raise ValueError(f"velocity feedback needs one sensor per actuator, got "
                         f"{len(sensors)} sensors ({', '.join(sensors) or 'none'}) and "
                         f"{len(actuators)} actuators ({', '.join(actuators) or 'none'}); "
                         "name them with sensors=(...) and actuators=(...)")
    return sensors, actuators
