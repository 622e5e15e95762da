"""Pole maps (root loci over speed) and modal tables."""

from __future__ import annotations

import matplotlib as mpl
import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.colors import LogNorm

from brakectl.plot.style import (
    PALETTE,
    SPEED_CMAP,
    get_axes,
    is_geometric,
    speed_colorbar,
    speed_norm,
    style,
    two_column_grid,
)

UNSTABLE_LABEL = "unstable (Re > 0)"
"""Legend entry of the growing poles of a one-speed pole map."""


def _crossings(x, y, s):
    """Zero crossings of ``x`` along a branch: ``(speed, y, +1 entering / -1 leaving)``."""
    out = []
    for i in np.nonzero((x[:-1] <= 0) != (x[1:] <= 0))[0]:
        t = -x[i] / (x[i + 1] - x[i])
        out.append((s[i] + t * (s[i + 1] - s[i]), y[i] + t * (y[i + 1] - y[i]),
                    1 if x[i + 1] > 0 else -1))
    return out


def _arrow_indices(x, y, scale, count):
    """``count`` indices spread evenly along the (axis-scaled) arc length of a branch."""
    step = np.hypot(np.diff(x) / scale[0], np.diff(y) / scale[1])
    arc = np.concatenate([[0.0], np.cumsum(step)])
    if count < 1 or arc[-1] == 0:
        return []
    targets = arc[-1] * (np.arange(count) + 0.5) / count
    return np.clip(np.searchsorted(arc, targets), 0, len(x) - 2).tolist()


def plot_pole_map(pole_map, ax=None, *, upper=True, arrows=3, colorbar=True, mark_crossing=True,
                  legend=True):
    """Root locus over speed: growth rate (1/s) against frequency (Hz), coloured by speed.

    Each branch is a line coloured by disc speed (log scale, :func:`speed_norm`) with
    arrowheads pointing towards increasing speed. Where a branch crosses the imaginary
    axis the crossing is marked and labelled with its speed (interpolated linearly
    between grid points): a filled marker where it enters the right half-plane (squeal
    sets in), an open one where it leaves it. A map of one speed (``poles --plot``) draws
    a dot per pole and, only when a pole grows, marks each growing one (``Re λ > 0``) with
    a larger filled vermilion dot, "unstable (Re > 0)" in the legend.

    Parameters
    ----------
    pole_map : PoleMap
    ax : matplotlib Axes, optional
    upper : bool
        Show only the upper half-plane (branches with positive frequency).
    arrows : int
        Arrowheads per branch, spread along its length.
    colorbar : bool
        Add a colour bar of the speed (rad/s); use :func:`speed_colorbar` to share one
        between several axes.
    mark_crossing : bool
        Mark and label where a branch crosses into (or out of) the right half-plane.
    legend : bool
        Add a legend of the crossing markers.

    Returns
    -------
    matplotlib Axes

    Examples
    --------
    >>> import numpy as np, brakectl
    >>> pm = brakectl.pole_map(brakectl.preset("paper"), np.geomspace(1, 100, 300))
    >>> ax = pm.plot()
    >>> ax.get_xlabel()
    'growth rate Re(λ) (1/s)'
    """
    with style():
        ax = get_axes(ax)
        s = pole_map.speeds
        norm = speed_norm(s)
        poles = pole_map.poles
        keep = [j for j in range(poles.shape[1])
                if not (upper and np.median(poles[:, j].imag) < 0)]
        shown = poles[:, keep]
        scale = (np.ptp(shown.real) or 1.0, np.ptp(shown.imag / (2 * np.pi)) or 1.0)
        labels = {1: "enters Re λ > 0 (squeal)", -1: "leaves Re λ > 0"}
        lc = None
        unstable = False
        for j in keep:
            p = poles[:, j]
            x, y = p.real, p.imag / (2 * np.pi)
            pts = np.column_stack([x, y])[:, None, :]
            segs = np.concatenate([pts[:-1], pts[1:]], axis=1)
            lc = LineCollection(segs, cmap=SPEED_CMAP, norm=norm, linewidth=2.0,
                                capstyle="round")
            lc.set_array(np.sqrt(s[:-1] * s[1:]))
            ax.add_collection(lc)
            ax.plot(x, y, lw=0)  # invisible twin: lets legend(loc="best") avoid the branch
            if s.size == 1:  # one speed (e.g. ``poles --plot``): no segment, a dot per pole
                ax.scatter(x, y, c=s, cmap=SPEED_CMAP, norm=norm, s=30, zorder=4)
                if x[0] > 0:  # a growing pole: marked, the legend says what the mark is
                    ax.scatter(x, y, s=70, color=PALETTE[1], edgecolors="k", linewidths=0.6,
                               zorder=5, label=None if unstable else UNSTABLE_LABEL)
                    unstable = True
            for i in _arrow_indices(x, y, scale, arrows):
                ax.annotate("", xy=(x[i + 1], y[i + 1]), xytext=(x[i], y[i]),
                            arrowprops=dict(arrowstyle="-|>", color="k", lw=0.8,
                                            mutation_scale=11, shrinkA=0, shrinkB=0))
            if not mark_crossing:
                continue
            for speed, freq, direction in _crossings(x, y, s):
                ax.plot(0.0, freq, "o", ms=7, mew=1.5, mec=PALETTE[1], zorder=5,
                        mfc=PALETTE[1] if direction > 0 else "white",
                        label=labels.pop(direction, None))
                ax.annotate(f"Ω = {speed:#.3g} rad/s", (0.0, freq), xytext=(-6, 7),
                            textcoords="offset points", ha="right", va="bottom",
                            fontsize=8, color=PALETTE[1],
                            bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none",
                                      alpha=0.8))
        ax.axvline(0.0, color="0.3", lw=0.8, ls="--", zorder=1)
        ax.autoscale_view()
        ax.set_xlabel("growth rate Re(λ) (1/s)")
        ax.set_ylabel("frequency Im(λ)/2π (Hz)")
        ax.ticklabel_format(axis="y", useOffset=False, style="plain")
        if colorbar and lc is not None and s.size > 1:
            speed_colorbar(s, ax)
        elif s.size == 1:
            ax.set_title(f"poles at {s[0]:g} rad/s", fontsize=8)
        if legend and (len(labels) < 2 or unstable):
            ax.legend(loc="best")
    return ax


def plot_root_loci(pole_maps, titles, fig=None):
    """Root loci over speed side by side (two columns), one shared speed colour bar.

    Parameters
    ----------
    pole_maps : sequence of PoleMap
        Computed over the same speeds (e.g. one per alpha, paper Fig. 6-a).
    titles : sequence of str
        Panel titles.
    fig : matplotlib Figure or SubFigure, optional

    Returns
    -------
    ndarray of Axes
    """
    with style():
        fig, axes = two_column_grid(fig, len(pole_maps))
        for ax, pm, title in zip(axes, pole_maps, titles, strict=False):
            pm.plot(ax=ax, colorbar=False, arrows=2)
            ax.set_title(title)
        s = pole_maps[0].speeds
        sm = mpl.cm.ScalarMappable(norm=LogNorm(vmin=s.min(), vmax=s.max()), cmap=SPEED_CMAP)
        cb = fig.colorbar(sm, ax=axes[: len(pole_maps)].tolist(), pad=0.02, shrink=0.8)
        cb.set_label("disc speed Ω (rad/s)")
    return axes


def plot_modal_table(table, ax=None):
    """Kinetic-energy share of each DOF in each mode (stacked bars), labelled in Hz."""
    from brakectl.models.coupled import DOFS

    with style():
        ax = get_axes(ax)
        x = np.arange(len(table.frequency_hz))
        bottom = np.zeros(x.size)
        for j, dof in enumerate(DOFS):
            ax.bar(x, table.energy_share[:, j], bottom=bottom, color=PALETTE[j % len(PALETTE)],
                   label=dof, width=0.7)
            bottom += table.energy_share[:, j]
        ax.set_xticks(x, [f"{f:.0f}" for f in table.frequency_hz])
        ax.set_xlabel("mode frequency (Hz)")
        ax.set_ylabel("kinetic-energy share")
        ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=7)
    return ax


def plot_modes(modes, ax=None, *, label_unstable=5):
    """Growth rate against frequency of every mode at one speed; unstable ones labelled.

    The legend names what is drawn: "stable" for the modes with growth rate <= 0 and
    "growing (squeal)" for those > 0, each only when there is such a mode.

    Parameters
    ----------
    modes : Modes
    ax : matplotlib Axes, optional
    label_unstable : int
        Label this many of the least stable growing modes with frequency and dominant DOF.

    Returns
    -------
    matplotlib Axes
    """
    with style():
        ax = get_axes(ax)
        f, g = modes.frequency_hz, modes.growth_rate
        for grows, size, colour, label in ((g <= 0, 12, PALETTE[0], "stable"),
                                           (g > 0, 18, PALETTE[1], "growing (squeal)")):
            if grows.any():  # no legend entry for what is not drawn
                ax.scatter(f[grows], g[grows], s=size, color=colour, label=label)
        for m in modes.unstable[:label_unstable]:
            ax.annotate(f"{m.frequency_hz:.0f} Hz, {m.dominant_dof}",
                        (m.frequency_hz, m.growth_rate), xytext=(4, 4),
                        textcoords="offset points", fontsize=7, color=PALETTE[1])
        ax.axhline(0.0, color="0.3", lw=0.8, ls="--")
        ax.set_xlabel("frequency Im(λ)/2π (Hz)")
        ax.set_ylabel("growth rate Re(λ) (1/s)")
        ax.set_title(f"modes at Ω = {modes.speed:g} rad/s")
        ax.legend(loc="best")
    return ax


def least_stable_branches(pole_map, count: int) -> np.ndarray:
    """Indices of the ``count`` branches of ``pole_map`` with the largest growth rate in the
    upper half-plane (``Im >= 0``) anywhere over its speeds, least stable first.

    A tracked branch may pass through the real axis into the lower half-plane (where a
    pair meets on the real axis and splits again); only its points with ``Im >= 0`` count,
    and a branch with none (the conjugate of an upper branch) is left out."""
    poles = pole_map.poles
    upper = poles.imag >= 0
    keep = np.flatnonzero(upper.any(axis=0))
    peak = np.where(upper[:, keep], poles[:, keep].real, -np.inf).max(axis=0)
    return keep[np.argsort(-peak, kind="stable")[:count]]


def oscillatory(poles) -> np.ndarray:
    """Which ``poles`` have ``Im > 0`` beyond rounding (``1e-9 max(|lambda|, 1)``): an
    oscillation, not a real (overdamped or divergent) pole."""
    p = np.asarray(poles)
    return p.imag > 1e-9 * np.maximum(np.abs(p), 1.0)


def growth_limits(growth, pad: float = 0.05) -> tuple[float, float] | None:
    """Growth-rate axis limits spanning ``growth`` (1/s) and 0, padded by ``pad`` of the
    span; ``None`` for no finite value."""
    g = np.asarray(growth, dtype=float)
    g = g[np.isfinite(g)]
    if g.size == 0:
        return None
    lo, hi = min(float(g.min()), 0.0), max(float(g.max()), 0.0)
    span = (hi - lo) or max(abs(lo), 1.0)
    return lo - pad * span, hi + pad * span


def plot_campbell(pole_map, fig=None, *, count=8, crossings=None):
    """Campbell diagram: frequency and growth rate of the least stable modes over speed.

    Two panels sharing the speed axis: the frequency ``Im(λ)/2π`` (Hz) and the growth rate
    ``Re(λ)`` (1/s) of the ``count`` branches that come closest to (or go furthest into)
    the right half-plane; a branch is drawn bold where it grows.

    Only the upper half-plane is drawn (``Im λ >= 0``: no negative frequencies; a branch
    that passes through the real axis into the lower half is drawn where it is in the
    upper one), and the frequency axis starts at 0. The growth-rate axis spans the
    oscillatory poles drawn (``Im λ > 0``) and 0: a real pole (0 Hz; an overdamped
    coordinate can sit at -2e6 1/s) is drawn where it lies in that span and otherwise
    runs off the axis, so that it cannot squeeze the modes that can squeal into a line
    at zero; the axes' title then says how far down the real poles go. With no
    oscillatory pole drawn, the axis spans every pole drawn. The speed axis is logarithmic
    where the speeds are geometric.

    Parameters
    ----------
    pole_map : PoleMap
    fig : matplotlib Figure or SubFigure, optional
    count : int
        How many branches to draw.
    crossings : CriticalSpeeds, optional
        Certified crossings, marked on both panels.

    Returns
    -------
    ndarray of Axes
        ``(frequency axes, growth-rate axes)``.
    """
    import matplotlib.pyplot as plt

    with style():
        if fig is None:
            fig = plt.figure(figsize=(6.3, 5.0))
        ax_f, ax_g = fig.subplots(2, 1, sharex=True)
        s = pole_map.speeds
        drawn, waving = [], []  # growth rates drawn: all, and of the oscillatory poles
        for k, j in enumerate(least_stable_branches(pole_map, count)):
            p = pole_map.poles[:, j]
            colour = PALETTE[k % len(PALETTE)]
            upper = p.imag >= 0
            f = np.where(upper, p.imag / (2 * np.pi), np.nan)
            g = np.where(upper, p.real, np.nan)
            grows = np.where(g > 0, f, np.nan)
            ax_f.plot(s, f, color=colour, lw=1.0)
            ax_f.plot(s, grows, color=colour, lw=3.0)
            ax_g.plot(s, g, color=colour, lw=1.2, label=f"{np.nanmedian(f):.3g} Hz")
            drawn.append(g[upper])
            waving.append(p.real[oscillatory(p)])
        if crossings is not None:
            for c in crossings.crossings:
                filled = c.direction == "destabilising"
                for ax, y in ((ax_f, c.frequency_hz), (ax_g, 0.0)):
                    ax.plot(c.speed, y, "o", ms=6, mec="k", mfc="k" if filled else "white",
                            zorder=5)
        ax_g.axhline(0.0, color="0.3", lw=0.8, ls="--")
        waving = np.concatenate(waving) if waving else np.zeros(0)
        drawn = np.concatenate(drawn) if drawn else np.zeros(0)
        limits = growth_limits(waving if waving.size else drawn)
        if limits is not None:
            ax_g.set_ylim(*limits)
            below = drawn[drawn < limits[0]]
            if below.size:
                ax_g.set_title(f"real poles down to {below.min():.3g} 1/s below the axis",
                               fontsize=8, loc="right")
        ax_f.set_ylim(bottom=0.0)
        if is_geometric(s):
            ax_g.set_xscale("log")  # shared with the frequency panel
        ax_f.set_ylabel("frequency (Hz)")
        ax_g.set_ylabel("growth rate Re(λ) (1/s)")
        ax_g.set_xlabel("disc speed Ω (rad/s)")
        ax_f.set_title("Campbell diagram of the least stable modes (bold: growing)")
        ax_g.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=7)
    return np.array([ax_f, ax_g])
