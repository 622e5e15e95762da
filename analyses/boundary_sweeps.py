"""Shared by the Fig. 7-11 scripts: certified boundaries refined at their transitions.

Not a figure script (``make reproduce`` runs ``analyses/fig*.py`` only); the figure
scripts import it as a sibling module.

Every critical speed here comes from :func:`brakectl.stability_boundary`. A *transition*
is where the set of crossings in the speed range changes between two neighbouring
values of the grid (a branch appears or disappears, or none is left). It is located by
bisection on the parameter, each midpoint again a one-value ``stability_boundary``, to a
relative width of :data:`REL_TOL`; then the grid is refined towards both ends of the
transition (halving the distance :data:`CLUSTER` times) and the boundary is recomputed
on the refined grid. Nothing is interpolated: a branch ends at the last value at which
it was computed.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import brakectl

OUT = Path(__file__).resolve().parent / "out"
SPEED_RANGE = (0.01, 1e4)  # rad/s, searched at every value
ALPHAS = {"π/6": math.pi / 6, "π/4": math.pi / 4, "π/3": math.pi / 3, "π/2": math.pi / 2}
REL_TOL = 1e-7
CLUSTER = 12


@dataclass(frozen=True)
class Transition:
    """The crossings in the speed range change between ``lo`` and ``hi``.

    Attributes
    ----------
    lo, hi : float
        Bracket of the parameter value (``hi - lo <= REL_TOL * |hi|``).
    before, after : str
        What was found at ``lo`` and at ``hi`` (``CriticalSpeeds.summary``).
    change : str
        The change in words (which crossing appears or disappears, and where).
    """

    lo: float
    hi: float
    before: str
    after: str
    change: str


def _signature(r) -> tuple:
    return tuple(c.direction for c in r.crossings), tuple(int(x) for x in r.unstable_poles)


def _change(ra, rb, speed_range) -> str:
    """What differs from ``ra`` (lower value) to ``rb`` (higher value), in words."""
    mid = math.sqrt(speed_range[0] * speed_range[1])
    if not rb.crossings:
        state = "unstable" if rb.unstable_poles[0] else "stable"
        return f"crossings merge and vanish; above: {state} throughout the range"
    if not ra.crossings:
        state = "unstable" if ra.unstable_poles[0] else "stable"
        return f"below: {state} throughout the range; crossings appear above"
    dirs_a = [c.direction for c in ra.crossings]
    dirs_b = [c.direction for c in rb.crossings]
    out = []
    for d in ("destabilising", "stabilising"):
        na, nb = dirs_a.count(d), dirs_b.count(d)
        if na == nb:
            continue
        side = ra if na > nb else rb
        speed = max(c.speed for c in side.crossings if c.direction == d)
        end = "upper" if speed > mid else "lower"
        verb = "leaves" if na > nb else "enters"
        out.append(f"a {d} crossing {verb} the speed range at its {end} end")
    return "; ".join(out) or "crossings change"


def _one(params, name, value, speed_range):
    b = brakectl.stability_boundary(params, name, [value], speed_range, progress=False)
    return b.results[0]


def _bisect(params, name, a, ra, b, rb, speed_range, log) -> list[Transition]:
    """Every transition in ``[a, b]`` that the midpoints reveal, to ``REL_TOL``."""
    if b - a <= REL_TOL * max(abs(a), abs(b)):
        return [Transition(float(a), float(b), ra.summary, rb.summary,
                           _change(ra, rb, speed_range))]
    m = math.sqrt(a * b) if log else 0.5 * (a + b)
    rm = _one(params, name, m, speed_range)
    out = []
    if _signature(rm) != _signature(ra):
        out += _bisect(params, name, a, ra, m, rm, speed_range, log)
    if _signature(rm) != _signature(rb):
        out += _bisect(params, name, m, rm, b, rb, speed_range, log)
    return out


def refined_boundary(params, name, values, *, log=False, speed_range=SPEED_RANGE):
    """``stability_boundary`` on ``values`` refined at each transition.

    Parameters
    ----------
    params : brakectl.Params
    name : str
        The varied parameter.
    values : array_like
        Increasing grid (the nominal value may be included; it is kept).
    log : bool
        Bisect and cluster in log scale (for a geometric grid).
    speed_range : (float, float)

    Returns
    -------
    (StabilityBoundary, list of Transition)
    """
    vals = np.unique(np.asarray(values, dtype=float))
    coarse = brakectl.stability_boundary(params, name, vals, speed_range, progress=False)
    fwd = np.log if log else (lambda x: x)
    inv = np.exp if log else (lambda x: x)
    transitions, extra = [], []
    for i in range(len(vals) - 1):
        ra, rb = coarse.results[i], coarse.results[i + 1]
        if _signature(ra) == _signature(rb):
            continue
        found = _bisect(params, name, vals[i], ra, vals[i + 1], rb, speed_range, log)
        transitions += found
        halves = 0.5 ** np.arange(1, CLUSTER + 1)
        for t in found:
            extra += [t.lo, t.hi]
            extra += list(inv(fwd(t.lo) - (fwd(t.lo) - fwd(vals[i])) * halves))
            extra += list(inv(fwd(t.hi) + (fwd(vals[i + 1]) - fwd(t.hi)) * halves))
    if not extra:
        return coarse, transitions
    grid = np.unique(np.concatenate([vals, extra]))
    fine = brakectl.stability_boundary(params, name, grid, speed_range, progress=False)
    return fine, transitions


def sci(x: float, digits: int = 3) -> str:
    """``x`` to ``digits`` significant digits as ``2.91×10⁵`` (plain for 0.01 <= |x| < 1e4)."""
    if x == 0 or 1e-2 <= abs(x) < 1e4:
        return f"{x:.{digits}g}"
    e = math.floor(math.log10(abs(x)))
    m = f"{x / 10**e:#.{digits}g}".rstrip(".")
    sup = str(e).translate(str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹"))
    return f"{m}×10{sup}"


def value_at(boundary, value):
    """The ``CriticalSpeeds`` computed at ``value`` (which must be on the grid)."""
    i = int(np.argmin(np.abs(np.asarray(boundary.values) - value)))
    if not math.isclose(boundary.values[i], value, rel_tol=1e-12, abs_tol=1e-300):
        raise ValueError(f"{value!r} is not on the grid of {boundary.name}")
    return boundary.results[i]


def describe(result) -> str:
    """Critical speed of a ``CriticalSpeeds`` in a few words (the first crossing)."""
    cs = result.critical_speed
    if cs is None:
        return result.summary
    extra = [f"{c.direction} {c.speed:.4g}" for c in result.crossings[1:]]
    return f"{cs:.4g} rad/s" + (f" (then {', '.join(extra)} rad/s)" if extra else "")


def write_boundaries(path, boundaries, name, *, degrees=False) -> None:
    """One CSV for several boundaries: ``model, alpha_rad, <name>, ...``.

    ``boundaries`` is a sequence of ``(model, alpha, StabilityBoundary)``; ``alpha`` is
    ``""`` where it does not apply (two-contact model), and there is no ``alpha_rad``
    column when ``name`` is ``alpha``. The remaining columns are those of
    :meth:`StabilityBoundary.rows`. With ``degrees``, a column ``<name>_deg`` (the varied
    value in degrees) follows ``<name>``.
    """
    fixed_alpha = name != "alpha"  # no column of a fixed alpha when alpha is varied
    head = ["model", "alpha_rad", name] if fixed_alpha else ["model", name]
    if degrees:
        head.append(f"{name}_deg")
    head += list(brakectl.StabilityBoundary.CSV_HEADER)
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(head)
        for model, alpha, b in boundaries:
            for row in b.rows():
                value, rest = row[0], row[1:]
                cols = [model, "" if alpha == "" else repr(float(alpha)), value] \
                    if fixed_alpha else [model, value]
                if degrees:
                    cols.append(repr(math.degrees(float(value))))
                w.writerow(cols + rest)


def write_transitions(path, name, items) -> None:
    """CSV of transitions: ``model, alpha_rad, <name>_lo, <name>_hi, change, before, after``.

    ``items`` is a sequence of ``(model, alpha, list of Transition)``.
    """
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["model", "alpha_rad", f"{name}_lo", f"{name}_hi", "change", "before",
                    "after"])
        for model, alpha, transitions in items:
            for t in transitions:
                w.writerow([model, "" if alpha == "" else repr(float(alpha)), repr(t.lo),
                            repr(t.hi), t.change, t.before, t.after])



def fold_thresholds(transitions) -> list[tuple[float, bool]]:
    """``(value, above)`` of each transition to *stable throughout the range*.

    ``value`` is the last computed value with a crossing (the bracket end on the side
    with crossings); ``above`` says the brake is stable throughout above it (else below).
    """
    out = []
    for t in transitions:
        if "throughout" in t.change:
            above = "above" in t.change and "appear" not in t.change
            out.append((t.lo if above else t.hi, above))
    return out


def overlay_figure(number, name, values, *, symbol, unit, quantity, two_contact=False,
                   ylim=(1.0, None)):
    """Figs. 8-10: one boundary per alpha (and optionally the two-contact model) on one axes.

    Each curve's legend label gives its threshold ``symbol*`` where the brake becomes
    stable throughout the searched range (a diamond marks the last computed crossing).
    Returns ``(fig, ax, rows, events)`` with the CSV rows and transitions of each curve.
    """
    from matplotlib.lines import Line2D

    from brakectl import plot
    from brakectl.plot.boundaries import plot_boundary_overlay

    base = brakectl.preset("paper")
    nominal = base.value(name)
    lo, hi = SPEED_RANGE
    grid = np.r_[values, nominal]
    models = [(f"α = {label} ({math.degrees(a):.0f}°)", "four_contact", a,
               base.with_value("alpha", a)) for label, a in ALPHAS.items()]
    if two_contact:
        models.append(("two-contact model (Fig. 6-b)", "two_contact", "",
                       brakectl.preset("two_contact")))
    curves, labels, colours, rows, events = [], [], [], [], []
    for i, (label, model, alpha, params) in enumerate(models):
        b, tr = refined_boundary(params, name, grid)
        folds = fold_thresholds(tr)
        if folds:
            label += ", " + ", ".join(
                f"{symbol}* = {v:.3g}{unit}" for v, _ in folds)
        curves.append(b)
        labels.append(label)
        colours.append(plot.PALETTE[7] if model == "two_contact" else plot.PALETTE[i])
        rows.append((model, alpha, b))
        events.append((model, alpha, tr))
    fig, ax = plot.subplots(figsize=(plot.A4_WIDTH, 0.7 * plot.A4_WIDTH))
    extra = [Line2D([], [], color="0.4", ls=":", marker="o", ms=4,
                    label=f"nominal {symbol} = {nominal:g}{unit}")]
    if any(fold_thresholds(tr) for _, _, tr in events):
        extra.append(Line2D([], [], ls="none", marker="D", ms=4, color="0.6", mec="k",
                            mew=0.5, label=f"{symbol}*: the curve ends; past it none in "
                            f"{lo:g}–{hi:g} rad/s (stable throughout)"))
    with plot.style():
        ax.set_yscale("log")
        plot_boundary_overlay(curves, labels, ax=ax, colors=colours, extra=extra)
        leg = ax.get_legend()
        handles = leg.legend_handles
        leg.remove()
        fig.legend(handles=handles, loc="outside lower center", ncols=2, fontsize=7)
        ax.axvline(nominal, color="0.4", lw=0.8, ls=":", zorder=1)
        for b, (_, _, tr), c in zip(curves, events, colours, strict=True):
            cs = value_at(b, nominal).critical_speed
            if cs is not None:
                ax.plot(nominal, cs, "o", ms=4, color=c, zorder=5)
            for v, _ in fold_thresholds(tr):
                r = value_at(b, v)
                speed = math.sqrt(min(x.speed for x in r.crossings)
                                  * max(x.speed for x in r.crossings))
                ax.plot(v, speed, "D", ms=4, color=c, mec="k", mew=0.5, zorder=5)
        ax.set_xlim(values[0], values[-1])
        ax.set_ylim(ylim[0], ylim[1] or hi)
        ax.set_xlabel(f"{quantity} {symbol}" + (f" ({unit.strip()})" if unit else ""))
        ax.set_ylabel("disc speed Ω (rad/s)")
        ax.set_title(f"Fig. {number}  Critical speed against {quantity} {symbol} (paper preset"
                     + ("; black: two-contact model" if two_contact else "")
                     + f")\nspeeds searched {lo:g}–{hi:g} rad/s at every value")
    for (_, _, b), (_, _, tr), (lab, *_) in zip(rows, events, models, strict=True):
        print(f"{lab}: {describe(b.results[0])} at {symbol} = {b.values[0]:g}; "
              f"{describe(value_at(b, nominal))} at nominal {symbol} = {nominal:g}; "
              f"{describe(b.results[-1])} at {symbol} = {b.values[-1]:g}")
        for t in tr:
            print(f"    {symbol} in [{t.lo:.8g}, {t.hi:.8g}]: {t.change}")
    return fig, ax, rows, events
