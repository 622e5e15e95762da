"""The disc-speed range of a stability analysis: its default and its validation."""

from __future__ import annotations

from brakectl.models.family import check_speed

DEFAULT_RANGE = (0.01, 1e4)
"""Default speed range (rad/s) of critical-speed and boundary searches."""

SPEED_LIMITS = (1e-6, 1e6)
"""Disc speeds (rad/s) an analysis accepts: about one turn in 70 days to 1e7 rpm. Beyond,
the terms in ``1/speed`` (friction damping) or ``speed`` (gyroscopic) outweigh the
stiffness by so much that double precision loses the growth rates (at 1e-300 rad/s the
paper's brake shows a pole at +3e281 1/s), or ``speed^2`` overflows."""


def check_speed_limits(speed):
    """``speed`` (rad/s; a number or an array) as float(s) inside :data:`SPEED_LIMITS`, else
    a ``ValueError`` naming the first speed outside."""
    s = check_speed(speed)
    lo, hi = SPEED_LIMITS
    bad = s[(s < lo) | (s > hi)]
    if bad.size:
        raise ValueError(f"speed = {bad.flat[0]:g} rad/s is outside {lo:g}..{hi:g} rad/s, "
                         "where the model is resolved in double precision")
    return float(s) if s.ndim == 0 else s


def check_range(speed_range) -> tuple[float, float]:
    """A valid ``(lo, hi)`` speed range, or a ``ValueError`` saying what is wrong."""
    try:
        lo, hi = (float(x) for x in speed_range)
    except (TypeError, ValueError):
        raise ValueError(f"speed range must be two numbers (lo, hi), got {speed_range!r}") from None
    check_speed([lo, hi])
    if not lo < hi:
        raise ValueError(f"speed range must have lo < hi, got {lo:g}..{hi:g}")
    for s in (lo, hi):
        check_speed_limits(s)
    return lo, hi
