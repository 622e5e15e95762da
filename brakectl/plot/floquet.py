"""Floquet multipliers, stability charts with labelled tongues, the brake's critical speed."""

from __future__ import annotations

import numpy as np

from brakectl.plot.style import PALETTE, get_axes, is_geometric, style


def plot_multipliers(result, ax=None):
    """Floquet multipliers in the complex plane with the unit circle (rigid body hollow).

    Returns
    -------
    matplotlib Axes
    """
    with style():
        ax = get_axes(ax)
        phi = np.linspace(0, 2 * np.pi, 400)
        ax.plot(np.cos(phi), np.sin(phi), color="0.5", lw=0.8, label="|m| = 1")
        m = result.multipliers
        blocks = result.blocks or ("",) * m.size
        for i, name in enumerate(dict.fromkeys(blocks)):
            sel = (np.asarray(blocks) == name) & ~result.neutral
            ax.plot(m[sel].real, m[sel].imag, "o", ms=4, color=PALETTE[i], label=name or None)
        if result.neutral.any():
            n = m[result.neutral]
            ax.plot(n.real, n.imag, "o", ms=7, mfc="none", color="k", label="rigid body")
        ax.set_aspect("equal")
        ax.set_xlabel("Re m")
        ax.set_ylabel("Im m")
        where = f" at {result.speed:g} rad/s" if result.speed is not None else ""
        ax.set_title(f"Floquet multipliers{where}: {result.verdict}")
        ax.legend(loc="upper left", fontsize=7)
    return ax


def plot_floquet_chart(chart, ax=None):
    """Largest drivetrain exponent over speed (a line) or over speed and a parameter (a map
    with its zero contour); every tongue labelled by its resonance type.

    Returns
    -------
    matplotlib Axes
    """
    with style():
        ax = get_axes(ax)
        if chart.values is None:
            ax.plot(chart.speeds, chart.max_exponent, lw=0.9)
            ax.axhline(0.0, color="k", lw=0.7)
            ax.set_yscale("symlog", linthresh=1.0)
            ax.set_ylabel("largest drivetrain Floquet exponent (1/s)")
            for t in chart.tongues:
                ax.annotate(t.label, (t.peak_speed, t.peak_exponent), xytext=(0, 6),
                            textcoords="offset points", ha="center", fontsize=7, rotation=90)
        else:
            g = chart.max_exponent
            lim = max(float(np.abs(g).max()), 1e-12)
            mesh = ax.pcolormesh(chart.speeds, chart.values, np.clip(g, -lim, lim),
                                 shading="nearest", cmap="RdBu_r", rasterized=True,
                                 norm=_symlog(lim))
            if g.min() < 0 < g.max():
                ax.contour(chart.speeds, chart.values, g, levels=[0.0], colors="k",
                           linewidths=0.8)
            ax.figure.colorbar(mesh, ax=ax, label="largest drivetrain exponent (1/s)")
            # label the row with the most tongues (one label per tongue, not per row)
            rows = [t.value for t in chart.tongues]
            top = max(set(rows), key=rows.count) if rows else None
            for t in chart.tongues:
                if t.value == top:
                    ax.annotate(t.label, (t.peak_speed, t.value), xytext=(0, -4),
                                textcoords="offset points", ha="center", va="top",
                                fontsize=6, rotation=90)
            ax.set_ylabel(chart.name)
            if is_geometric(chart.values):
                ax.set_yscale("log")
            ax.grid(False)
        if is_geometric(chart.speeds):
            ax.set_xscale("log")
        ax.set_xlabel("disc speed Ω (rad/s)")
    return ax


def _symlog(lim):
    from matplotlib.colors import SymLogNorm

    return SymLogNorm(linthresh=1.0, vmin=-lim, vmax=lim)


def plot_brake_shift(shift, ax=None):
    """The tilt block's largest Floquet exponent and the brake-alone growth rate over speed.

    Returns
    -------
    matplotlib Axes
    """
    with style():
        ax = get_axes(ax)
        ax.plot(shift.speeds, shift.alone_growth, "-", label="brake alone: max Re λ")
        ax.plot(shift.speeds, shift.coupled_growth, "o", ms=3,
                label="coupled: tilt Floquet exponent")
        ax.axhline(0.0, color="k", lw=0.7)
        ax.axvline(shift.coupled, color="0.5", lw=0.7, ls="--")
        ax.set_xlabel("disc speed Ω (rad/s)")
        ax.set_ylabel("growth rate (1/s)")
        ax.set_title(f"critical speed {shift.brake_alone:.7g} (alone), {shift.coupled:.7g} "
                     f"rad/s (coupled): shift {shift.shift:.2g} rad/s")
        ax.legend(fontsize=7)
    return ax
