"""The ends of a sweep in a parameter at a fixed speed: the unstable counts there, which the
crossings must account for, and the refusal of a pole (or a crossing) at an end within
rounding. Both engines of :func:`brakectl.critical_values` (the Hurwitz count of the 2-DOF
pencil and the interval scan of the family in the swept parameter) use them.
"""

from __future__ import annotations

import math

import numpy as np

from brakectl.models.sweep import Sweep
from brakectl.stability.certification import CertificationError


def nearest(A: np.ndarray, target: complex) -> complex:
    p = np.linalg.eigvals(A)
    return complex(p[np.argmin(np.abs(p - target))])



def unstable(A: np.ndarray) -> int:
    return int(np.sum(np.linalg.eigvals(A).real > 0))


AXIS_RTOL = 1e-16
"""A pole at a range end with ``|Re| <= AXIS_RTOL |A|_F`` is on the imaginary axis up to the
rounding of its computation (about half a unit in the last place of the largest entries):
the unstable count there, which the crossings must account for, would be decided by
rounding. Measured: the undamped pad mode of ``examples/my_brake.toml`` at ``damping = 0``
has ``|Re| = 1.1e-18 |A|_F``; the smallest genuine growth rate at ``d_t = 0`` of 150 random
brake parameter sets (``benchmark_boundary.draw_brake``, speeds 1..1000 rad/s) was
``6e-15 |A|_F``. A pole closer to the axis than rounding but above this shows instead as a
crossing at the range's end, which is refused too (:func:`_check_not_at_ends`)."""


def check_not_at_ends(sw: Sweep, crossings) -> None:
    """``CertificationError`` for a crossing within ``1e-9`` of the range's width of one of
    its ends: the unstable count at that end would be decided by rounding."""
    lo, hi = sw.value_range
    for c in crossings:
        if min(c.value - lo, hi - c.value) <= 1e-9 * (hi - lo):
            raise CertificationError(
                f"a crossing lies at an end of the range ({sw.name} = {c.value:.10g}, "
                f"{c.frequency_hz:.6g} Hz): the unstable count at that end would be decided "
                "by rounding; start or end the range elsewhere")


def end_counts(sw: Sweep) -> tuple[int, int]:
    """Unstable poles of the model's own matrices at both ends of the range, or a
    ``CertificationError`` where a pole lies on the axis within rounding (e.g. an undamped
    mode at ``damping = 0``)."""
    out = []
    for v in sw.value_range:
        A = sw.state_matrix(v)
        with np.errstate(over="ignore"):
            tol = AXIS_RTOL * np.linalg.norm(A)
        if not math.isfinite(tol):
            raise CertificationError(f"at {sw.name} = {v:.10g} (an end of the range) the state "
                                     "matrix overflows double precision: the range is too wide")
        p = np.linalg.eigvals(A)
        on = p[np.abs(p.real) <= tol]
        if on.size:
            _diagnose(sw, v)  # a rigid-body mode or no damping: said as critical_speeds does
            z = on[np.argmax(np.abs(on.imag))]
            raise CertificationError(
                f"at {sw.name} = {v:.10g} (an end of the range) a pole lies on the imaginary axis "
                f"within rounding (Re = {z.real:.2g} 1/s at {abs(z.imag) / (2 * math.pi):.6g} "
                "Hz; an undamped mode?): the unstable count there would be decided by rounding;"
                f" start or end the range elsewhere")
        out.append(int(np.sum(p.real > 0)))
    return out[0], out[1]


def _diagnose(sw: Sweep, v: float) -> None:
    """The preconditions of :func:`brakectl.critical_speeds` on the model at the end value
    ``v`` (run once a pole there is found on the axis, so they cost nothing otherwise): a
    rigid-body mode, or no damping, is refused in its own words."""
    from brakectl.models.contract import as_family
    from brakectl.models.family import SpeedFamily
    from brakectl.stability.engines.preconditions import check_damped, check_no_rigid_body

    fam = as_family(sw.model.with_value(sw.name, v))
    if not isinstance(fam, SpeedFamily):
        return
    where = f"at {sw.name} = {v:.10g} (an end of the range): "
    S = 1.0 if sw.speed is None else sw.speed
    check_no_rigid_body(fam, S, S, where=where)
    if not fam.is_complex:
        check_damped(fam, where=where, model=sw.model.with_value(sw.name, v))


def step(sw: Sweep, v: float) -> float:
    lo, hi = sw.value_range
    return min(1e-6 * max(abs(v), hi - lo), 0.5 * (v - lo) if v > lo else math.inf,
               0.5 * (hi - v) if v < hi else math.inf)
