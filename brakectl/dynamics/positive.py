"""The check of a time response's positive settings: a duration, a sample rate, a step.

Light on purpose (no CasADi, no python-control): the coupled simulation
(:mod:`brakectl.dynamics.simulation`), a model file's response
(:mod:`brakectl.dynamics.model_response`), the linear time response
(:mod:`brakectl.feedback.response`) and the closed-loop simulation
(:mod:`brakectl.feedback.simulation`) check their arguments with it, so that each says the
same about the same bad value.
"""

from __future__ import annotations

import math
import numbers


def positive_value(value, name: str, unit: str) -> float:
    """``value`` as a float, or a one-line ``ValueError`` naming ``name`` and its ``unit``
    when it is not a finite number > 0.

    Examples
    --------
    >>> positive_value("0.5", "duration", "s")
    0.5
    >>> positive_value(0, "duration", "s")
    Traceback (most recent call last):
    ...
    ValueError: duration = 0 must be a finite number > 0 (s)
    """
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number ({unit}), got {value!r}") from None
    if not math.isfinite(v) or v <= 0:
        # a numpy scalar as the Python number it holds (its repr is "np.float64(0.0)")
        shown = (value.item() if isinstance(value, numbers.Real) and hasattr(value, "item")
                 else value)
        raise ValueError(f"{name} = {shown!r} must be a finite number > 0 ({unit})")
    return v
