"""The lowest critical speed over a box of parameter tolerances.

An NLP (IPOPT) minimises the crossing speed with the crossing equations as equality
constraints and the parameters free within their bounds, from the best few points of a
cheap certified sample of the box (:mod:`brakectl.design.search`). The answer is certified
by :func:`brakectl.critical_speeds` at the parameters found: its critical speed must be the
NLP's speed, with no lower crossing. When a lower crossing shows up there, the NLP starts
again from it. The NLP may take the crossing below the range (down to half its lower end):
there the brake is unstable at the lowest speed of the range, which the certification
then states. A point of the box at which the brake is already unstable at the lowest
speed of the range ends the search: the worst case is then "unstable from the start".

The answer is the best of the starts: a local NLP cannot prove it global. What would
prove it: a critical speed monotone in each parameter over the box (then the worst case is
a corner, and all corners are sampled for up to six parameters), or a dense certified
search of the box with a bound on the speed's variation between its points.

Examples
--------
>>> import brakectl
>>> wc = brakectl.worst_case(brakectl.preset("paper"),
...                          bounds={"mu": (0.27, 0.33), "I_D1": (0.158, 0.162)})
>>> round(wc.speed, 3), wc.active
(3.238, {'mu': 'lower', 'I_D1': 'upper'})
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from brakectl.design.search import (
    END_MARGIN,
    SAME_SPEED,
    Evaluations,
    active_bounds,
    check_box,
    evaluate,
    evaluate_samples,
    multistart,
)
from brakectl.design.space import design_space
from brakectl.models.family import SpeedFamily
from brakectl.models.params import Params
from brakectl.stability.range import DEFAULT_RANGE, check_range


@dataclass(frozen=True, eq=False)
class WorstCase:
    """The lowest certified critical speed found over a box.

    Attributes
    ----------
    speed : float or None
        Certified critical speed at :attr:`values` (rad/s); the range's lower end when the
        brake is unstable there; ``None`` when no point found loses stability in range.
    values : dict
        The bounded parameters where it occurs.
    active : dict
        ``{name: "lower" | "upper"}`` for the bounds the worst case sits on.
    unstable_at_lowest : bool
        The brake is already unstable at the lowest speed of the range at :attr:`values`.
    proven_global : bool
        Always ``False`` for a local NLP; :attr:`note` says what the answer is and what
        would prove it.
    note : str
    nominal_speed : float or None
        Certified critical speed of the model as given.
    bounds : dict
    speed_range : (float, float)
    crossings : CriticalSpeeds
        The certified crossings at :attr:`values`.
    evaluations : Evaluations
    model : Params or SpeedFamily
    """

    speed: float | None
    values: dict
    active: dict
    unstable_at_lowest: bool
    proven_global: bool
    note: str
    nominal_speed: float | None
    bounds: dict
    speed_range: tuple[float, float]
    crossings: object
    evaluations: Evaluations
    model: Params | SpeedFamily

    def __repr__(self) -> str:
        where = ", ".join(f"{k}={v:.6g}" for k, v in self.values.items())
        state = " (unstable at the range's lower end)" if self.unstable_at_lowest else ""
        speed = "none in range" if self.speed is None else f"{self.speed:.8g} rad/s"
        return f"WorstCase({speed}{state} at {where})"

    def to_dict(self) -> dict:
        return {"speed": self.speed, "values": dict(self.values), "active": dict(self.active),
                "unstable_at_lowest": self.unstable_at_lowest,
                "unstable_poles": [int(x) for x in self.crossings.unstable_poles],
                "proven_global": self.proven_global, "note": self.note,
                "nominal_speed": self.nominal_speed,
                "bounds": {k: list(v) for k, v in self.bounds.items()},
                "speed_range": list(self.speed_range),
                "crossings": self.crossings.to_dict()["crossings"],
                "evaluations": self.evaluations.to_dict()}

    def plot(self, ax=None, **kwargs):
        """Where the worst case sits in each bound (0 = lower, 1 = upper)."""
        from brakectl.plot.design import plot_box_point

        if self.speed is None:
            title = "no loss of stability found in the range"
        elif self.unstable_at_lowest:
            title = f"unstable already at {self.speed:.6g} rad/s (lowest speed of the range)"
        else:
            title = f"lowest critical speed {self.speed:.6g} rad/s"
        return plot_box_point(self.values, self.bounds, title, ax=ax, **kwargs)


def _key(c) -> float:
    s = c.critical_speed
    return float("inf") if s is None else s


def worst_case(model: Params | SpeedFamily, bounds: dict, speed_range=DEFAULT_RANGE, *,
               samples: int = 8, starts: int = 3) -> WorstCase:
    """Lowest critical speed of ``model`` with the parameters of ``bounds`` in their box.

    Parameters
    ----------
    model : Params or SpeedFamily
        The nominal model (a family with named factors for FE-reduced models).
    bounds : dict
        ``{name: (lo, hi)}``; parameters not named keep their value.
    speed_range : (float, float)
        Speeds considered (rad/s); the critical speed is the range's lower end where the
        brake is unstable there.
    samples : int
        Halton points of the box sampled besides its centre and corners.
    starts : int
        How many of the lowest samples seed the NLP.

    Returns
    -------
    WorstCase

    Raises
    ------
    ValueError
        Unknown parameter, malformed or inverted bounds, bounds outside a field's physical
        range.
    """
    space = design_space(model)
    speed_range = check_range(speed_range)
    box = check_box(space, bounds, "bound")
    evals = Evaluations()
    given = evaluate(space, {}, speed_range, evals)
    nominal = given.critical_speed
    values = {k: space.model.value(k) for k in box}
    if given.result.unstable_poles[0] > 0 and all(
            lo <= values[k] <= hi for k, (lo, hi) in box.items()):  # a point of the box
        return _result(dataclasses.replace(given, values=values), box, speed_range, nominal,
                       evals, model, "the model as given is unstable at the lowest speed of "
                       "the range: the worst case is unstable from the start (no search "
                       "needed)")
    pts = evaluate_samples(space, box, samples, speed_range, evals)
    unstable = [c for c in pts if c.result.unstable_poles[0] > 0]
    if unstable:
        return _result(unstable[0], box, speed_range, nominal, evals, model,
                       "a sampled point is unstable at the lowest speed of the range: the "
                       "worst case is unstable from the start (no NLP needed)")
    seeds = [c for c in sorted(pts, key=_key) if c.critical_crossing() is not None][:starts]
    found = multistart(space, seeds, box,
                       (0.5 * speed_range[0], speed_range[1] * (1 - END_MARGIN)), speed_range,
                       a=1.0, b=0.0, g_bounds={}, evals=evals)
    best = min(pts + found, key=_key)
    if best.critical_speed is None:
        note = ("no sampled point and no NLP answer loses stability in the range (not "
                "proven: a dense certified search of the box would be)")
    else:
        note = (f"best of {len(seeds)} NLP starts from {len(pts)} certified samples, "
                "certified by critical_speeds at the answer; not proven global (a critical "
                "speed monotone in each bounded parameter, or a dense certified search of "
                "the box, would prove it)")
    return _result(best, box, speed_range, nominal, evals, model, note)


def _result(c, box, speed_range, nominal, evals, model, note) -> WorstCase:
    lo = speed_range[0]
    unstable = c.result.unstable_poles[0] > 0 or (
        c.critical_speed is not None and c.critical_speed <= lo * (1 + SAME_SPEED))
    return WorstCase(speed=c.critical_speed, values=dict(c.values),
                     active=active_bounds(c.values, box), unstable_at_lowest=bool(unstable),
                     proven_global=False, note=note, nominal_speed=nominal, bounds=dict(box),
                     speed_range=tuple(speed_range), crossings=c.result, evaluations=evals,
                     model=model)
