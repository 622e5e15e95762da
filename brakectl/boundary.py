"""Stability boundaries: critical speeds as a function of a second parameter.

The parameter steps through ``values``; at each value the certified crossings of
:func:`brakectl.critical_speeds` are computed with Newton warm-started from the previous
value's solutions (continuation). Crossings of neighbouring values are joined into
branches by direction and nearest speed. Where a branch appears or disappears, or no
crossing lies in the range, the result says so at that value — there is no silent NaN
and no interpolation across a gap.

Examples
--------
>>> import numpy as np, brakectl
>>> b = brakectl.stability_boundary(brakectl.preset("paper"), "mu", np.linspace(0.2, 0.4, 5),
...                                 speed_range=(0.01, 1e4))
>>> [round(s, 2) for s in b.critical_speed]
[6.2, 6.44, 6.66, 6.85, 7.04]
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from brakectl.critical_speed import DEFAULT_RANGE, CriticalSpeeds, check_range, critical_speeds
from brakectl.params import Params, field_info
from brakectl.progress import progress


@dataclass(frozen=True, eq=False)
class StabilityBoundary:
    """Crossing speeds over a second parameter.

    Attributes
    ----------
    name : str
        The parameter that was varied.
    values : ndarray, shape (m,)
        Its values, in the order given.
    results : tuple of CriticalSpeeds
        The certified crossings at each value.
    branch_ids : tuple of tuple of int
        For each value, the branch number of each of its crossings (same order).
    params : Params
        The base parameters (``name`` replaced by each value in turn).
    """

    name: str
    values: np.ndarray
    results: tuple[CriticalSpeeds, ...]
    branch_ids: tuple[tuple[int, ...], ...]
    params: Params

    @property
    def speed_range(self) -> tuple[float, float]:
        return self.results[0].speed_range

    @property
    def critical_speed(self) -> list[float | None]:
        """Lowest destabilising speed at each value (``None`` where stable throughout)."""
        return [r.critical_speed for r in self.results]

    @property
    def n_branches(self) -> int:
        return 1 + max((b for ids in self.branch_ids for b in ids), default=-1)

    def branch(self, j: int) -> tuple[np.ndarray, np.ndarray]:
        """``(values, speeds)`` of branch ``j`` where it exists (no filling of gaps)."""
        vs, ss = [], []
        for v, r, ids in zip(self.values, self.results, self.branch_ids, strict=True):
            for c, b in zip(r.crossings, ids, strict=True):
                if b == j:
                    vs.append(v)
                    ss.append(c.speed)
        return np.array(vs), np.array(ss)

    def branch_direction(self, j: int) -> str:
        for r, ids in zip(self.results, self.branch_ids, strict=True):
            for c, b in zip(r.crossings, ids, strict=True):
                if b == j:
                    return c.direction
        raise ValueError(f"no branch {j}")

    @property
    def events(self) -> list[str]:
        """Each value where a branch appears or disappears, or where no crossing is in range."""
        out = []
        prev = None
        for v, r, ids in zip(self.values, self.results, self.branch_ids, strict=True):
            cur = set(ids)
            label = f"{self.name} = {v:.6g}"
            if prev is not None:
                for b in sorted(cur - prev):
                    out.append(f"{label}: branch {b} ({self.branch_direction(b)}) appears")
                for b in sorted(prev - cur):
                    out.append(f"{label}: branch {b} ({self.branch_direction(b)}) disappears")
            if not cur:
                out.append(f"{label}: {r.summary}")
            prev = cur
        return out

    def status(self, i: int) -> str:
        """What was found at ``values[i]``, in words."""
        return self.results[i].summary

    CSV_HEADER = ("branch", "speed_rad_s", "direction", "frequency_hz", "status")

    def rows(self):
        """CSV rows ``[value, branch, speed, direction, frequency_hz, status]``: one per
        crossing, and one with an empty speed and the reason where a value has none."""
        for v, r, ids in zip(self.values, self.results, self.branch_ids, strict=True):
            if not r.crossings:
                yield [repr(float(v)), "", "", "", "", r.summary]
            for c, b in zip(r.crossings, ids, strict=True):
                yield [repr(float(v)), b, repr(c.speed), c.direction, repr(c.frequency_hz),
                       "crossing"]

    def to_csv(self, path: str | Path) -> None:
        """Write :meth:`rows` under a header naming the varied parameter."""
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow([self.name, *self.CSV_HEADER])
            w.writerows(self.rows())

    def to_dict(self) -> dict:
        """JSON-ready: ``{"name", "speed_range", "points": [{"value", "crossings", ...}]}``."""
        points = []
        for v, r, ids in zip(self.values, self.results, self.branch_ids, strict=True):
            cr = [dict(c.to_dict(), branch=b) for c, b in zip(r.crossings, ids, strict=True)]
            points.append({"value": float(v), "crossings": cr, "summary": r.summary})
        return {"name": self.name, "speed_range": list(self.speed_range), "points": points,
                "events": self.events}

    def plot(self, ax=None, **kwargs):
        """Critical speed(s) against the parameter; see :func:`brakectl.plot.plot_boundary`."""
        from brakectl.plot import plot_boundary

        return plot_boundary(self, ax=ax, **kwargs)


def _assign_branches(prev_c, prev_ids, cur_c, next_id: int) -> tuple[tuple[int, ...], int]:
    """Continue a branch when the direction matches and the speed is the nearest one."""
    ids = [-1] * len(cur_c)
    taken = set()
    pairs = sorted(
        ((abs(np.log(c.speed / p.speed)), i, k)
         for i, c in enumerate(cur_c) for k, p in enumerate(prev_c)
         if c.direction == p.direction),
    )
    for _, i, k in pairs:
        if ids[i] == -1 and k not in taken:
            ids[i] = prev_ids[k]
            taken.add(k)
    for i in range(len(ids)):
        if ids[i] == -1:
            ids[i] = next_id
            next_id += 1
    return tuple(ids), next_id


def stability_boundary(params: Params, name: str, values, speed_range=DEFAULT_RANGE, *,
                       show_progress: bool = True) -> StabilityBoundary:
    """Crossing speeds in ``speed_range`` for each value of parameter ``name``.

    Parameters
    ----------
    params : Params
        Base parameters.
    name : str
        Any numeric parameter (``k``, ``d``, ``d_t``, ``mu``, ``alpha``, ``N0``, ...).
    values : array_like
        Values of ``name`` (in the units of the field; ``alpha`` in rad), visited in order.
    speed_range : (float, float)
        Disc speed range (rad/s).
    show_progress : bool
        Show a progress bar (on a terminal only).

    Returns
    -------
    StabilityBoundary
    """
    field_info(params, name)  # unknown name -> ValueError naming the known ones
    vals = np.atleast_1d(np.asarray(values, dtype=float))
    if vals.ndim != 1 or vals.size == 0:
        raise ValueError(f"values of {name} must be a non-empty 1-D list of numbers")
    if not np.all(np.isfinite(vals)):
        raise ValueError(f"values of {name} must be finite, got {values!r}")
    lo, hi = check_range(speed_range)
    variants = [params.with_value(name, v) for v in vals]  # validates every value first
    results, branch_ids = [], []
    prev, prev_ids, next_id = None, (), 0
    bar = progress(variants, desc=f"boundary over {name}", unit="pt") if show_progress \
        else variants
    for p in bar:
        r = critical_speeds(p, (lo, hi), previous=prev)
        ids, next_id = _assign_branches(prev.crossings if prev else (), prev_ids,
                                        r.crossings, next_id)
        results.append(r)
        branch_ids.append(ids)
        prev, prev_ids = r, ids
    return StabilityBoundary(name=name, values=vals, results=tuple(results),
                             branch_ids=tuple(branch_ids), params=params)
