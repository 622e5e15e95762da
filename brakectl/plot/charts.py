"""Stability charts: the crossing set in the plane of two parameters."""

from __future__ import annotations

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.colors import Normalize

from brakectl.plot.style import get_axes, style

FREQUENCY_CMAP = "plasma"
"""Colour map of the squeal frequency along the curves."""
UNSTABLE_SHADE = "#D55E00"
"""Colour of the shaded unstable regions (darker for more unstable poles)."""


def _label(chart, name: str) -> str:
    """``disc speed Ω (rad/s)``, ``friction coefficient mu`` (a field's meaning), ``k (N/m)``."""
    if name == "speed":
        return "disc speed Ω (rad/s)"
    unit = chart.unit(name)
    text = name
    from brakectl.models.params import Params, field_info

    if isinstance(chart.model, Params):
        try:
            text = f"{field_info(chart.model, name)['doc']} {name}"
        except (KeyError, ValueError):
            pass
    return text if unit == "-" else f"{text} ({unit})"


def plot_chart(chart, ax=None, *, colorbar=True, labels=True):
    """The crossing set of a :class:`~brakectl.StabilityChart`: regions with unstable
    poles shaded (darker for more), each curve coloured by its squeal frequency (Hz) with
    a colour bar, each region's unstable count written at its sample point.

    Parameters
    ----------
    chart : StabilityChart
    ax : matplotlib Axes, optional
    colorbar : bool
        Add the colour bar of the frequency.
    labels : bool
        Write each region's number of unstable poles at its sample point.

    Returns
    -------
    matplotlib Axes
    """
    with style():
        ax = get_axes(ax)
        xs, ys, poles = chart.raster
        top = int(poles.max()) if poles.size else 0
        if top > 0:  # one band per count of unstable poles, darker for more
            from matplotlib.colors import to_rgb

            levels = np.arange(0, top + 1) + 0.5
            rgb = to_rgb(UNSTABLE_SHADE)
            shades = [(*rgb, min(0.75, 0.18 * (k + 1) ** 0.8)) for k in range(top)]
            ax.contourf(xs, ys, poles.T, levels=levels, colors=shades, antialiased=True)
        freqs = [c.frequency_hz for c in chart.curves]
        if freqs:
            allf = np.concatenate(freqs)
            lo, hi = float(allf.min()), float(allf.max())
            norm = Normalize(vmin=lo, vmax=hi if hi > lo else lo + 1e-9 * max(lo, 1.0))
            line = None
            for c in chart.curves:
                pts = np.column_stack([c.x, c.y])
                segs = np.stack([pts[:-1], pts[1:]], axis=1)
                mid = 0.5 * (c.frequency_hz[:-1] + c.frequency_hz[1:])
                line = LineCollection(segs, cmap=FREQUENCY_CMAP, norm=norm, linewidths=2.0)
                line.set_array(mid)
                ax.add_collection(line)
            if colorbar and line is not None:
                cb = ax.figure.colorbar(line, ax=ax, pad=0.02, aspect=30)
                cb.set_label("squeal frequency (Hz)")
                cb.formatter.set_useOffset(False)
                cb.update_ticks()
        if labels:
            for r in chart.regions:
                if r.area >= 0.01:
                    ax.annotate(f"{r.unstable_poles}", (r.x, r.y), ha="center", va="center",
                                fontsize=8, color="0.15",
                                bbox=dict(boxstyle="round,pad=0.2", fc="white", ec="0.6",
                                          lw=0.5, alpha=0.8))
        if chart.log[0]:
            ax.set_xscale("log")
        if chart.log[1]:
            ax.set_yscale("log")
        ax.set_xlim(*chart.x_range)
        ax.set_ylim(*chart.y_range)
        ax.set_xlabel(_label(chart, chart.x_name))
        ax.set_ylabel(_label(chart, chart.y_name))
        ax.grid(False)
        if chart.speed is not None:
            ax.set_title(f"at {chart.speed:g} rad/s", fontsize=8)
    return ax
