"""Design plots: the tornado chart of elasticities and a design point within its bounds."""

from __future__ import annotations

import numpy as np

from brakectl.plot.style import PALETTE, get_axes, style


def plot_sensitivity(sensitivity, ax=None, *, crossing: int = 0, top: int | None = None):
    """Tornado chart: elasticities ``(p / speed) d speed / d p`` of one crossing.

    Bars sorted by size, largest on top; blue raises the crossing speed when the parameter
    grows, orange lowers it. ``top`` keeps only the largest ones.
    """
    ax = get_axes(ax)
    if not len(sensitivity):
        with style():
            ax.text(0.5, 0.5, "no crossing in range", ha="center", va="center",
                    transform=ax.transAxes)
        return ax
    c = sensitivity[crossing]
    names = c.ranked()[:top] if top else c.ranked()
    e = np.array([c.elasticity[k] for k in names])[::-1]
    with style():
        colors = [PALETTE[0] if x >= 0 else PALETTE[1] for x in e]
        ax.barh(np.arange(len(e)), e, color=colors)
        ax.set_yticks(np.arange(len(e)), names[::-1])
        ax.axvline(0.0, color="0.3", lw=0.8)
        ax.set_xlabel("elasticity (p / Ω_c) dΩ_c/dp  (% per %)")
        ax.set_title(f"{c.direction} crossing at {c.speed:.5g} rad/s "
                     f"({c.frequency_hz:.5g} Hz)")
    return ax


def plot_box_point(values: dict, bounds: dict, title: str, ax=None):
    """Position of a worst case or design in each of its bounds: 0 = lower, 1 = upper."""
    ax = get_axes(ax)
    names = list(bounds)
    pos = []
    for k in names:
        lo, hi = bounds[k]
        pos.append(0.5 if hi == lo else (values[k] - lo) / (hi - lo))
    y = np.arange(len(names))
    with style():
        ax.hlines(y, 0, 1, color="0.8", lw=4)
        ax.plot(pos, y, "o", color=PALETTE[1])
        for yi, k in zip(y, names, strict=True):
            lo, hi = bounds[k]
            ax.text(0, yi + 0.2, f"{lo:.4g}", ha="left", fontsize=7)
            ax.text(1, yi + 0.2, f"{hi:.4g}", ha="right", fontsize=7)
            ax.text(pos[yi], yi - 0.3, f"{values[k]:.5g}", ha="center", fontsize=7)
        ax.set_yticks(y, names)
        ax.set_xlim(-0.05, 1.05)
        ax.set_ylim(-0.7, len(names) - 0.3)
        ax.set_xlabel("position within the bounds (0: lower, 1: upper)")
        ax.set_title(title)
    return ax
