"""Critical speeds, stability boundaries and stability maps."""

from __future__ import annotations

import numpy as np
from matplotlib.colors import Normalize, TwoSlopeNorm

from brakectl.plot.style import PALETTE, get_axes, is_geometric, style, two_column_grid

GROWTH_CMAP = "RdBu_r"
"""Diverging colour map of growth rates: blue stable, red squeal, white at zero."""


def _growth_norm(g):
    lo, hi = float(np.nanmin(g)), float(np.nanmax(g))
    if lo < 0 < hi:
        return TwoSlopeNorm(vcenter=0.0, vmin=lo, vmax=hi)
    m = max(abs(lo), abs(hi), 1e-12)
    return Normalize(vmin=-m, vmax=m)


def plot_stability_map(stability_map, ax=None, *, boundary=None, colorbar=True):
    """Growth rate (1/s) of the least stable mode over parameter value x disc speed.

    The map is drawn with a diverging colour map centred at zero (blue: stable, red:
    squeal), the zero contour as a black line and, optionally, a certified stability
    boundary on top. Axes are logarithmic where the grid is geometric.

    Parameters
    ----------
    stability_map : StabilityMap
    ax : matplotlib Axes, optional
    boundary : object with ``.plot(ax=...)``, optional
        A stability boundary in the same parameter (``brakectl.stability_boundary``);
        drawn with its own ``plot`` on these axes.
    colorbar : bool
        Add a colour bar of the growth rate.

    Returns
    -------
    matplotlib Axes
    """
    sm = stability_map
    with style():
        ax = get_axes(ax)
        g = sm.growth_rate.T  # rows: speeds, columns: values
        mesh = ax.pcolormesh(sm.values, sm.speeds, g, shading="nearest", cmap=GROWTH_CMAP,
                             norm=_growth_norm(g), rasterized=True)
        if np.nanmin(g) < 0 < np.nanmax(g):
            ax.contour(sm.values, sm.speeds, g, levels=[0.0], colors="k", linewidths=1.2)
            ax.plot([], [], color="k", lw=1.2, label="zero contour of the map")
        if is_geometric(sm.speeds):
            ax.set_yscale("log")
        if is_geometric(sm.values):
            ax.set_xscale("log")
        unit = "" if sm.unit == "-" else f" ({sm.unit})"
        ax.set_xlabel(f"{sm.name}{unit}")
        ax.set_ylabel("disc speed Ω (rad/s)")
        ax.grid(False)
        if boundary is not None:
            keep = (ax.get_xscale(), ax.get_yscale(), ax.get_xlim(), ax.get_ylim(),
                    ax.get_xlabel(), ax.get_ylabel())
            boundary.plot(ax=ax, label="certified boundary", color="#E69F00")
            ax.set_xscale(keep[0])
            ax.set_yscale(keep[1])
            ax.set(xlim=keep[2], ylim=keep[3], xlabel=keep[4], ylabel=keep[5])
        if colorbar:
            cb = ax.figure.colorbar(mesh, ax=ax, pad=0.02)
            cb.set_label("growth rate max Re(λ) (1/s)")
        ax.legend(loc="upper left")
    return ax


LOWER_END_COLOUR = "#C0392B"
"""Marker colour of a model that is unstable at the range's lower end (a downward triangle
at that speed: its critical speed)."""


def _growth_with_crossings(ax, x, g, lower_end, marks, xlabel, ylabel):
    """The largest growth rate ``g`` over ``x``, a triangle at ``x[0]`` labelled
    ``lower_end`` (if any; first in the legend), and each crossing of ``marks`` (``(position,
    direction, label)``) as a dotted line and a dot on the axis."""
    if lower_end:  # first in the legend: the critical value is the lower end
        ax.plot(x[0], g[0], "v", color=LOWER_END_COLOUR, ms=8, zorder=5, label=lower_end)
    ax.plot(x, g, color=PALETTE[0], label="largest growth rate")
    ax.axhline(0.0, color="0.3", lw=0.8, ls="--")
    for at, direction, label in marks:
        colour = PALETTE[1] if direction == "destabilising" else PALETTE[2]
        ax.axvline(at, color=colour, lw=1.0, ls=":")
        ax.plot(at, 0.0, "o", color=colour, label=label)
    ax.set_yscale("symlog", linthresh=max(1e-3, float(np.percentile(np.abs(g), 10))))
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.legend(loc="best")
    return ax


def plot_critical_speeds(critical, ax=None, *, n=600):
    """Largest growth rate (1/s) over the speed range, with each certified crossing marked;
    a model unstable at the range's lower end gets a triangle there, first in the legend.

    Parameters
    ----------
    critical : CriticalSpeeds
    ax : matplotlib Axes, optional
    n : int
        Number of log-spaced speeds for the growth-rate curve (for the eye only: the
        crossings come from the certified solver, not from this curve).
    """
    lo, hi = critical.speed_range
    s = np.geomspace(lo, hi, n)
    marks = [(c.speed, c.direction,
              f"{c.direction} {c.speed:.4g} rad/s, {c.frequency_hz:.0f} Hz")
             for c in critical.crossings]
    with style():
        ax = get_axes(ax)
        ax.set_xscale("log")
        return _growth_with_crossings(ax, s, critical.growth_rate(s), critical.lower_end, marks,
                                      "disc speed Ω (rad/s)", "growth rate max Re(λ) (1/s)")


def plot_critical_values(critical, ax=None, *, n=300):
    """Largest growth rate (1/s) over the swept parameter at the fixed speed, with each
    certified crossing marked (:func:`brakectl.critical_values`); a model unstable at the
    range's lower end gets a triangle there.

    Parameters
    ----------
    critical : CriticalValues
    ax : matplotlib Axes, optional
    n : int
        Number of values for the growth-rate curve (for the eye only: the crossings come
        from the certified engines, not from this curve).
    """
    lo, hi = critical.value_range
    geometric = lo > 0 and hi / lo >= 100  # a range over decades (the speed): log axis
    v = np.geomspace(lo, hi, n) if geometric else np.linspace(lo, hi, n)
    unit = "" if critical.unit == "-" else f" ({critical.unit})"
    per = "" if critical.unit == "-" else f" {critical.unit}"
    marks = [(c.value, c.direction, f"{c.direction} {c.value:.4g}{per}, {c.frequency_hz:.0f} Hz")
             for c in critical.crossings]
    at = f" at {critical.speed:g} rad/s" if critical.speed is not None else ""
    with style():
        ax = get_axes(ax)
        if geometric:
            ax.set_xscale("log")
        return _growth_with_crossings(ax, v, critical.growth_rate(v),
                                      critical.lower_end, marks, f"{critical.name}{unit}",
                                      f"growth rate max Re(λ){at} (1/s)")


def plot_boundary(boundary, ax=None, *, label=None, color=None, markers=True):
    """Crossing speed against the varied parameter, one line per branch.

    Destabilising branches are solid, stabilising (re-stabilising) ones dashed. A line
    is drawn only between neighbouring values that both have the branch: gaps stay
    gaps. Each branch follows one mode (:class:`StabilityBoundary`); a cross (``X``) marks
    each branch switch, the value where the critical speed moves to another branch.
    Values where the model is unstable at the range's lower end (its critical speed
    there) are marked by triangles at that speed, first in the legend. Axes are
    logarithmic where the values (speeds) span more than a decade.

    Parameters
    ----------
    boundary : StabilityBoundary
    ax : matplotlib Axes, optional
    label : str, optional
        Legend label of the destabilising branches (e.g. ``"α = π/6"``).
    color : colour, optional
    markers : bool
        Mark every computed point.
    """
    b = boundary
    with style():
        ax = get_axes(ax)
        colour = color or PALETTE[0]
        index = {float(v): i for i, v in enumerate(b.values)}
        first = {"destabilising": True, "stabilising": True}
        low = [v for v, r in zip(b.values, b.results, strict=True) if r.unstable_poles[0]]
        if low:
            where = f" ({label})" if label else ""
            ax.plot(low, [b.speed_range[0]] * len(low), "v", ls="none", ms=5,
                    color=LOWER_END_COLOUR if color is None else colour,
                    label=f"unstable at the range's lower end{where}")
        for j in range(b.n_branches):
            vs, ss = b.branch(j)
            direction = b.branch_direction(j)
            # break the line where the branch skips a value of the grid
            pos = np.array([index[float(v)] for v in vs])
            runs = np.split(np.arange(len(vs)), np.flatnonzero(np.diff(pos) > 1) + 1)
            for run in runs:
                lab = None
                if first[direction]:
                    lab = (label or "critical speed") if direction == "destabilising" else \
                        "re-stabilising speed" + (f" ({label})" if label else "")
                    first[direction] = False
                ax.plot(vs[run], ss[run], ls="-" if direction == "destabilising" else "--",
                        marker="." if markers else None, ms=3, color=colour, label=lab)
        switches = b.switches  # an X where the critical speed moves to another branch
        if switches:
            ax.scatter([s.value for s in switches], [s.speed for s in switches], marker="X",
                       s=40, color=colour, edgecolors="k", linewidths=0.5, zorder=5,
                       label="branch switch" + (f" ({label})" if label else ""))
        vals = np.asarray(b.values, dtype=float)
        if np.all(vals > 0) and vals.max() / vals.min() > 10:
            ax.set_xscale("log")
        speeds = [c.speed for r in b.results for c in r.crossings]
        speeds += [b.speed_range[0]] if low else []
        if speeds and max(speeds) / min(speeds) > 10:
            ax.set_yscale("log")
        unit = b.unit
        ax.set_xlabel(f"{b.name}" + ("" if unit == "-" else f" ({unit})"))
        ax.set_ylabel("critical speed Ω (rad/s)")
        if low or any(first[k] is False for k in first):
            ax.legend(loc="best")
    return ax


def plot_boundaries(curves, fig=None):
    """Stability boundaries in a grid, one panel per parameter, one curve per label.

    Parameters
    ----------
    curves : dict
        ``{parameter name: {label: StabilityBoundary}}`` (e.g. one boundary per alpha).
    fig : matplotlib Figure or SubFigure, optional

    Returns
    -------
    ndarray of Axes
    """
    with style():
        fig, axes = two_column_grid(fig, len(curves))
        for ax, (name, by_label) in zip(axes, curves.items(), strict=False):
            for i, (label, b) in enumerate(by_label.items()):
                b.plot(ax=ax, label=str(label), color=PALETTE[i % len(PALETTE)], markers=False)
            ax.set_title(f"critical speed against {name}")
    return axes


def boundary_legend(ax, entries, *, restabilising=True, extra=(), **kwargs):
    """A legend for several stability boundaries drawn on one axes.

    One colour entry per boundary, then the line-style key shared by all of them
    (:func:`plot_boundary`: solid destabilising, dashed re-stabilising).

    Parameters
    ----------
    ax : matplotlib Axes
    entries : sequence of (str, colour)
        Label and colour of each boundary (e.g. ``("α = π/6", PALETTE[0])``).
    restabilising : bool
        Add the dashed re-stabilising key.
    extra : sequence of matplotlib Artist
        More handles (with labels) appended at the end.
    **kwargs
        Passed to ``ax.legend`` (``loc``, ``ncols``, ...).

    Returns
    -------
    matplotlib Legend
    """
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], color=c, lw=2.0, label=lab) for lab, c in entries]
    handles.append(Line2D([], [], color="0.25", ls="-", label="critical speed (destabilising)"))
    if restabilising:
        handles.append(Line2D([], [], color="0.25", ls="--", label="re-stabilising speed"))
    handles.extend(extra)
    with style():
        return ax.legend(handles=handles, **kwargs)


def shade_no_crossing(boundary, ax=None, *, color="0.9", text=True, fontsize=7):
    """Shade each run of values of ``boundary`` with no crossing in its speed range.

    A run is shaded from its first to its last computed value, never beyond (the state
    between the last value with a crossing and the first without is not known from the
    grid). Each run is labelled *stable throughout* or *unstable throughout* with the
    speed range that was searched.

    Parameters
    ----------
    boundary : StabilityBoundary
    ax : matplotlib Axes, optional
    color : colour
        Fill of a stable run; an unstable run is filled in a light red.
    text : bool
        Write the state inside each run.
    fontsize : float

    Returns
    -------
    list of (float, float, str)
        ``(first value, last value, "stable" | "unstable")`` of each run.
    """
    b = boundary
    lo, hi = b.speed_range
    runs, start = [], None
    for i, r in enumerate(b.results):
        empty = not r.crossings
        state = "unstable" if r.unstable_poles[0] else "stable"
        if empty and (start is None or state != runs[-1][2]):
            runs.append([b.values[i], b.values[i], state])
            start = i
        elif empty:
            runs[-1][1] = b.values[i]
        else:
            start = None
    with style():
        ax = get_axes(ax)
        for v0, v1, state in runs:
            ax.axvspan(v0, v1, color=color if state == "stable" else "#F4CCCC", lw=0, zorder=0)
            if text:
                log = ax.get_xscale() == "log"
                mid = float(np.sqrt(v0 * v1)) if log else 0.5 * (v0 + v1)
                ax.text(mid, 0.5, f"no crossing in\n{lo:g}–{hi:g} rad/s:\n{state}\nthroughout",
                        transform=ax.get_xaxis_transform(), ha="center", va="center",
                        fontsize=fontsize, color="0.3")
    return [tuple(run) for run in runs]


def plot_boundary_overlay(boundaries, labels, ax=None, *, colors=None, markers=False,
                          **legend):
    """Several stability boundaries on one axes, one colour each, with a shared legend.

    Each is drawn by :func:`plot_boundary` (solid destabilising, dashed re-stabilising,
    gaps kept); the legend (:func:`boundary_legend`) names the colours once and the line
    styles once.

    Parameters
    ----------
    boundaries : sequence of StabilityBoundary
        Over the same parameter.
    labels : sequence of str
        One per boundary (e.g. ``"α = π/6"``).
    ax : matplotlib Axes, optional
    colors : sequence of colours, optional
        Default: :data:`PALETTE` in order.
    markers : bool
        Mark every computed point.
    **legend
        Passed to :func:`boundary_legend` (``loc``, ``extra``, ...).

    Returns
    -------
    matplotlib Axes

    Examples
    --------
    >>> import numpy as np, brakectl
    >>> p = brakectl.preset("paper")
    >>> bs = [brakectl.stability_boundary(p.with_value("alpha", a), "d", np.linspace(0, 50, 6),
    ...                                   progress=False) for a in (0.5, 1.0)]
    >>> ax = plot_boundary_overlay(bs, ["α = 0.5 rad", "α = 1 rad"])
    >>> [t.get_text() for t in ax.get_legend().get_texts()]
    ['α = 0.5 rad', 'α = 1 rad', 'critical speed (destabilising)']
    """
    colors = list(colors) if colors is not None else list(PALETTE)
    with style():
        ax = get_axes(ax)
        for b, lab, c in zip(boundaries, labels, colors, strict=False):
            plot_boundary(b, ax=ax, color=c, markers=markers, label=lab)
        restab = any(b.branch_direction(j) == "stabilising"
                     for b in boundaries for j in range(b.n_branches))
        if any(r.unstable_poles[0] for b in boundaries for r in b.results):
            from matplotlib.lines import Line2D

            legend["extra"] = [Line2D([], [], marker="v", ls="none", color="0.25",
                                      label="unstable at the range's lower end"),
                               *legend.get("extra", ())]
        boundary_legend(ax, list(zip(labels, colors, strict=False)), restabilising=restab,
                        **legend)
    return ax
