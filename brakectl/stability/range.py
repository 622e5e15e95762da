"""The disc-speed range of a stability analysis: its default and its validation."""

from __future__ import annotations

from brakectl.models.family import check_speed, check_speed_limits

DEFAULT_RANGE = (0.01, 1e4)
"""Default speed range (rad/s) of critical-speed and boundary searches."""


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
