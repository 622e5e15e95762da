"""Studies under scatter: propensity over speed, tornado chart, critical-speed scatter."""

from __future__ import annotations

import numpy as np

from brakectl.plot.style import PALETTE, get_axes, style


def plot_propensity(propensity, ax=None, *, label=None, color=None):
    """Squeal propensity (%) over disc speed with its confidence band.

    Parameters
    ----------
    propensity : Propensity
    ax : matplotlib Axes, optional
    label : str, optional
    color : str, optional

    Returns
    -------
    matplotlib Axes
    """
    p = propensity
    with style():
        ax = get_axes(ax)
        c = color or PALETTE[1]
        ax.fill_between(p.speeds, 100 * p.lower, 100 * p.upper, color=c, alpha=0.25, lw=0,
                        label=f"{100 * p.confidence:g} % Wilson interval")
        ax.plot(p.speeds, 100 * p.fraction, color=c,
                label=label or f"squeal propensity ({p.n_ok} samples)")
        ax.set_xlabel("disc speed Ω (rad/s)")
        ax.set_ylabel("samples that squeal (%)")
        ax.set_ylim(-2, 102)
        ax.legend(loc="center right")
    return ax


def plot_tornado(sensitivity, ax=None):
    """Horizontal bars of Spearman's rho of the critical speed, strongest on top.

    Returns
    -------
    matplotlib Axes
    """
    s = sensitivity
    with style():
        ax = get_axes(ax)
        y = np.arange(len(s.names))[::-1]
        colours = [PALETTE[1] if r < 0 else PALETTE[0] for r in s.rho]
        ax.barh(y, s.rho, color=colours)
        ax.set_yticks(y, s.names)
        ax.axvline(0.0, color="k", lw=0.8)
        ax.set_xlim(-1.05, 1.05)
        ax.set_xlabel("Spearman rank correlation with the critical speed")
        ax.grid(True, axis="x")
    return ax


def plot_critical_speed_scatter(sensitivity, name: str, ax=None):
    """Critical speed of each certified sample against parameter ``name``.

    Samples stable throughout the speed range (critical speed inf) are drawn at the top
    edge as triangles.

    Returns
    -------
    matplotlib Axes
    """
    s = sensitivity
    if name not in s.values:
        raise ValueError(f"{name!r} was not scattered; scattered: {', '.join(s.names)}")
    x, cs = s.values[name], s.critical_speed
    finite = np.isfinite(cs)
    with style():
        ax = get_axes(ax)
        ax.scatter(x[finite], cs[finite], s=6, color=PALETTE[0], alpha=0.6, lw=0,
                   label="critical speed")
        if (~finite).any():
            top = np.max(cs[finite]) * 1.05 if finite.any() else 1.0
            ax.scatter(x[~finite], np.full((~finite).sum(), top), marker="^", s=10,
                       color=PALETTE[2], label="stable throughout the range")
        unit = s.units.get(name, "")
        ax.set_xlabel(f"{name}" + (f" ({unit})" if unit and unit != "-" else ""))
        ax.set_ylabel("critical speed (rad/s)")
        rho = dict(zip(s.names, s.rho, strict=True))[name]
        ax.set_title(f"Spearman ρ = {rho:+.2f}")
        ax.legend(loc="best")
    return ax
