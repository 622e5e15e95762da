"""The best design within bounds and engineering constraints.

Two objectives, each an NLP (IPOPT) on the crossing equations of
:mod:`brakectl.design.equations`, started from the best points of a certified sample of the
box (:mod:`brakectl.design.search`) and certified by :func:`brakectl.critical_speeds` at its
answer:

* ``"critical_speed"``: maximise the critical speed;
* ``"stable"``: make the brake stable over the whole ``speed_range`` with the smallest
  relative change of the varied parameters, ``sqrt(sum(((p - p0) / p0)^2))`` (``|p0|``, or 1
  where ``p0 = 0``; 0.26 is a 26 % change of one parameter), two ways: the tracked crossing
  pushed to at least ``(1 + 1e-6)`` times the range's upper end, and, where the instability
  is a speed window (a destabilising crossing, then a stabilising one), the window closed
  at its **fold** (the two crossings merged, :func:`brakectl.design.equations.fold_nlp`),
  the answer stepped 1e-6 of its change past the fold to the stable side and certified.

``Design.found_by`` says what the answer is: ``"nlp"`` (an NLP answer, certified),
``"fold"`` (the fold NLP's answer, certified just past the fold) or ``"sample"`` (a
certified sample of the box was best: no NLP answer beat it, so it is no optimum).
A box that excludes the model as given gets the best design in the box (it may be worse
than the model as given).

Engineering constraints (``constraints=``) of the paper's brake:

* ``braking_torque_min`` (N m): ``mu N0 r >= value`` (friction torque of one contact pair);
* ``pad_damping_max`` (N s/m): ``d <= value`` (narrows the bound of ``d`` when varied; a
  fixed ``d`` above it is an error).

A design whose certified critical speed differs from the NLP's (another crossing is lower
there) is still a certified design; the NLP is restarted from that lower crossing and the
best certified design is returned.

Examples
--------
>>> import brakectl
>>> best = brakectl.optimize(brakectl.preset("paper"), vary={"d": (0.0, 10.0)},
...                          constraints={"pad_damping_max": 8.0})
>>> best.values, best.active
({'d': 8.0}, {'pad_damping_max': 'max'})
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from brakectl.design.search import (
    END_MARGIN,
    SAME_SPEED,
    Evaluations,
    active_bounds,
    check_box,
    evaluate,
    evaluate_or_skip,
    evaluate_samples,
    multistart,
    run_fold,
)
from brakectl.design.space import design_space, relative_size
from brakectl.models.family import SpeedFamily
from brakectl.models.params import Params
from brakectl.stability.range import DEFAULT_RANGE, check_range

OBJECTIVES = ("critical_speed", "stable")
ENGINEERING = {"braking_torque_min": "mu N0 r >= value (N m)",
               "pad_damping_max": "d <= value (N s/m)"}
_FEASIBLE_TOL = 1e-9

FOLD_STEP = (1e-6, 1e-5, 1e-4)
"""Steps (relative to the change) past a fold to the stable side, tried in turn until the
design certifies stable: on the fold itself the merged crossing is a double root."""


@dataclass(frozen=True, eq=False)
class Design:
    """An optimised, certified design.

    Attributes
    ----------
    values : dict
        The varied parameters of the design.
    critical_speed : float or None
        Its certified critical speed (rad/s); ``None``: stable over the whole range.
    nominal_speed : float or None
        Certified critical speed of the model as given.
    objective : str
    change : float
        Relative change from the model as given, ``sqrt(sum(((p - p0) / p0)^2))`` over the
        varied parameters (``|p0|``, or 1 where ``p0 = 0``).
    found_by : str
        ``"nlp"``, ``"fold"`` or ``"sample"`` (see the module doc).
    active : dict
        Bounds (``"lower"``/``"upper"``) and engineering constraints (``"min"``/``"max"``)
        the design sits on (``d`` on ``pad_damping_max`` below its own upper bound is
        ``pad_damping_max: "max"``, not ``d: "upper"``).
    vary, constraints : dict
    speed_range : (float, float)
    crossings : CriticalSpeeds
        The certified crossings of the design.
    design : Params or SpeedFamily
        The model at the design.
    evaluations : Evaluations
    model : Params or SpeedFamily
        The model as given.
    """

    values: dict
    critical_speed: float | None
    nominal_speed: float | None
    objective: str
    change: float
    found_by: str
    active: dict
    vary: dict
    constraints: dict
    speed_range: tuple[float, float]
    crossings: object
    design: Params | SpeedFamily
    evaluations: Evaluations
    model: Params | SpeedFamily

    def __repr__(self) -> str:
        where = ", ".join(f"{k}={v:.6g}" for k, v in self.values.items())
        speed = ("stable over the range" if self.critical_speed is None
                 else f"critical speed {self.critical_speed:.8g} rad/s")
        return f"Design({speed} at {where}, found by {self.found_by})"

    def to_dict(self) -> dict:
        return {"objective": self.objective, "values": dict(self.values),
                "critical_speed": self.critical_speed,
                "unstable_poles": [int(x) for x in self.crossings.unstable_poles],
                "nominal_speed": self.nominal_speed,
                "change": self.change, "found_by": self.found_by,
                "active": dict(self.active),
                "vary": {k: list(v) for k, v in self.vary.items()},
                "constraints": dict(self.constraints), "speed_range": list(self.speed_range),
                "crossings": self.crossings.to_dict()["crossings"],
                "evaluations": self.evaluations.to_dict()}

    def plot(self, ax=None, **kwargs):
        """Where the design sits in each bound (0 = lower, 1 = upper)."""
        from brakectl.plot.design import plot_box_point

        title = ("stable over the range" if self.critical_speed is None
                 else f"critical speed {self.critical_speed:.6g} rad/s")
        return plot_box_point(self.values, self.vary, title, ax=ax, **kwargs)


def _engineering(space, box: dict, constraints: dict) -> tuple[dict, dict]:
    """Box narrowed by ``pad_damping_max`` and the NLP's inequality bounds."""
    constraints = dict(constraints or {})
    if constraints and space.key[0] != "brake":
        raise ValueError("engineering constraints apply to the paper's brake (Params) only; "
                         "bound the factors instead")
    g_bounds = {}
    for name, value in constraints.items():
        if name not in ENGINEERING:
            raise ValueError(f"unknown constraint {name!r}; constraints are: "
                             f"{', '.join(f'{k} ({v})' for k, v in ENGINEERING.items())}")
        try:
            value = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"constraint {name} must be a number, got {value!r}") from None
        if not np.isfinite(value) or value < 0:
            raise ValueError(f"constraint {name} must be a finite number >= 0, got {value!r}")
        if name == "braking_torque_min":
            g_bounds["braking_torque"] = (value, np.inf)
        elif "d" in box:
            lo, hi = box["d"]
            if value < lo:
                raise ValueError(f"pad_damping_max = {value:g} N s/m is below the lower bound "
                                 f"of d ({lo:g}): no design is feasible")
            box["d"] = (lo, min(hi, value))
        elif space.model.value("d") > value:
            raise ValueError(f"d = {space.model.value('d'):g} N s/m exceeds pad_damping_max = "
                             f"{value:g}; add d to vary")
    return box, g_bounds


def _torque(model) -> float:
    return model.value("mu") * model.value("N0") * model.value("r")


def _feasible(space, values: dict, g_bounds: dict) -> bool:
    if "braking_torque" not in g_bounds:
        return True
    return _torque(space.with_values(values)) >= g_bounds["braking_torque"][0] * (
        1 - _FEASIBLE_TOL)


def _has_window(c) -> bool:
    """The critical crossing is followed by a stabilising one in the range: the
    instability is a speed window, which may close at a fold."""
    first = c.critical_crossing()
    return first is not None and any(x.direction == "stabilising" and x.speed > first.speed
                                     for x in c.result.crossings)


def _folds(space, seeds, box, base, speed_range, g_bounds, evals) -> list:
    """Certified designs just past the fold nearest to the model as given, from every seed
    whose instability is a window (see the module doc)."""
    out = []
    inner = (speed_range[0] * (1 + END_MARGIN), speed_range[1] * (1 - END_MARGIN))
    for seed in seeds:
        if not _has_window(seed):
            continue
        answer = run_fold(space, seed, box, inner, g_bounds=g_bounds, evals=evals)
        if answer is None:
            continue
        for step in FOLD_STEP:
            values = {k: float(np.clip(base[k] + (v - base[k]) * (1 + step), *box[k]))
                      for k, v in answer[0].items()}
            cand = evaluate_or_skip(space, values, speed_range, evals)
            if cand is not None and cand.critical_speed is None:
                out.append(cand)
                break
    return out


def optimize(model: Params | SpeedFamily, vary: dict, objective: str = "critical_speed",
             constraints: dict | None = None, speed_range=DEFAULT_RANGE, *,
             samples: int = 8, starts: int = 3) -> Design:
    """The design within ``vary`` that maximises the critical speed (or is stable cheapest).

    Parameters
    ----------
    model : Params or SpeedFamily
        The starting design (a family with named factors for FE-reduced models).
    vary : dict
        ``{name: (lo, hi)}`` of the design variables; the rest keep their values.
    objective : {"critical_speed", "stable"}
        Maximise the critical speed, or reach stability over the whole ``speed_range``
        with the smallest relative change of the varied parameters.
    constraints : dict, optional
        ``braking_torque_min`` (N m) and ``pad_damping_max`` (N s/m); see module doc.
    speed_range : (float, float)
    samples, starts : int
        Halton samples of the box (besides centre and corners); NLP starts.

    Returns
    -------
    Design

    Raises
    ------
    ValueError
        Unknown parameter, objective or constraint; bounds outside a field's physical
        range; no feasible design; an objective that cannot be improved (already stable
        over the range, or no design better than the given one, when the box holds the
        model as given).
    """
    if objective not in OBJECTIVES:
        raise ValueError(f"objective must be one of {', '.join(OBJECTIVES)}, got {objective!r}")
    space = design_space(model)
    speed_range = check_range(speed_range)
    vary = check_box(space, vary, "vary")
    box, g_bounds = _engineering(space, dict(vary), constraints)
    evals = Evaluations()
    nominal = evaluate(space, {}, speed_range, evals)
    base = {k: space.model.value(k) for k in box}
    inside = all(lo <= base[k] <= hi for k, (lo, hi) in box.items())
    if nominal.critical_speed is None and inside:
        raise ValueError(f"the model is already stable over {speed_range[0]:g}.."
                         f"{speed_range[1]:g} rad/s: nothing to improve")
    pts = [(c, "sample") for c in evaluate_samples(space, box, samples, speed_range, evals)
           if _feasible(space, c.values, g_bounds)]
    ref = dict(zip(space.names, relative_size(space.values), strict=True))

    def change(values):
        return math.sqrt(sum(((values[k] - base[k]) / ref[k]) ** 2 for k in box))

    if objective == "critical_speed":
        def better(found):  # sort key, smaller is better
            c = found[0]
            return (-np.inf, change(c.values)) if c.critical_speed is None else (
                -c.critical_speed, 0.0)
        # inside the range's ends: a crossing on an end could not be certified (the NLP
        # may walk round a fold onto a stabilising branch and up to the upper end)
        a, b = -1.0, 0.0
        bounds = (speed_range[0] * (1 + END_MARGIN), speed_range[1] * (1 - END_MARGIN))
    else:
        def better(found):
            c = found[0]
            return (0 if c.critical_speed is None else 1, change(c.values))
        a, b = 0.0, 1.0
        bounds = (speed_range[1] * (1 + END_MARGIN), np.inf)
    feasible = sorted(pts, key=better)
    seeds = [c for c, _ in feasible if c.critical_crossing() is not None][:starts]
    if objective == "stable" and inside and nominal.critical_crossing() is not None:
        seeds = [nominal, *seeds[: starts - 1]]
    found = [(c, "nlp") for c in multistart(space, seeds, box, bounds, speed_range, a=a, b=b,
                                            g_bounds=g_bounds, evals=evals)
             if _feasible(space, c.values, g_bounds)]
    if objective == "stable":
        found += [(c, "fold") for c in _folds(space, seeds, box, base, speed_range, g_bounds,
                                              evals) if _feasible(space, c.values, g_bounds)]
    found += feasible  # last: a sample wins only where it is strictly better
    if not found:
        raise ValueError("no sampled design and no NLP answer meets the constraints: the "
                         "constraints are infeasible within the bounds")
    best, found_by = min(found, key=better)
    if objective == "stable" and best.critical_speed is not None:
        raise ValueError(f"no design within the bounds found stable over {speed_range[0]:g}.."
                         f"{speed_range[1]:g} rad/s (best critical speed "
                         f"{best.critical_speed:.6g} rad/s)")
    if objective == "critical_speed" and inside and best.critical_speed is not None and (
            best.critical_speed <= nominal.critical_speed * (1 + SAME_SPEED)):
        raise ValueError(f"the critical speed cannot be improved within these bounds: "
                         f"{nominal.critical_speed:.8g} rad/s of the model as given is the "
                         "best found")
    active = active_bounds(best.values, box)
    design = space.with_values(best.values)
    if "braking_torque" in g_bounds and set(box) & {"mu", "N0", "r"} and _torque(
            design) <= g_bounds["braking_torque"][0] * (1 + 1e-6):
        active["braking_torque_min"] = "min"
    if active.get("d") == "upper" and box["d"][1] < vary["d"][1]:
        del active["d"]  # on the limit pad_damping_max, not on the bound given for d
        active["pad_damping_max"] = "max"
    return Design(values=dict(best.values), critical_speed=best.critical_speed,
                  nominal_speed=nominal.critical_speed, objective=objective,
                  change=change(best.values), found_by=found_by, active=active, vary=vary,
                  constraints=dict(constraints or {}), speed_range=tuple(speed_range),
                  crossings=best.result, design=design, evaluations=evals, model=model)
