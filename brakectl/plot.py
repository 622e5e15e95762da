"""All plotting of brakectl (the only module that imports matplotlib).

Every function takes ``ax=`` (a new figure when ``None``) and returns the axes it drew
on. One figure style (:data:`RC`, :data:`PALETTE`) serves all of them: sizes for an A4
page, the Okabe-Ito colour-blind-safe palette, labelled axes with units.
"""

from __future__ import annotations

import contextlib
import io

import matplotlib as mpl
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.colors import LogNorm, Normalize, TwoSlopeNorm

PALETTE = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#F0E442",
           "#000000")
"""Okabe-Ito colours (colour-blind safe), blue first."""

A4_WIDTH = 6.3
"""Text width of an A4 page with 2.5 cm margins, inches."""

RC = {
    "figure.figsize": (A4_WIDTH, 0.62 * A4_WIDTH),
    "figure.dpi": 100,
    "savefig.dpi": 300,
    "savefig.bbox": "tight",
    "font.size": 9,
    "axes.titlesize": 9,
    "axes.labelsize": 9,
    "legend.fontsize": 8,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "lines.linewidth": 1.3,
    "axes.prop_cycle": mpl.cycler(color=PALETTE),
}
"""Matplotlib settings of the brakectl figure style."""

SPEED_CMAP = "viridis"


@contextlib.contextmanager
def style():
    """Context in which matplotlib uses the brakectl figure style."""
    with mpl.rc_context(RC):
        yield


def _axes(ax, figsize=None):
    if ax is not None:
        return ax
    with style():
        _, ax = plt.subplots(figsize=figsize)
    return ax


def save(fig, stem, formats=("png",)) -> list[str]:
    """Save ``fig`` as ``stem.png`` (300 dpi) and any of ``svg``/``pdf``; returns the paths."""
    paths = []
    with style():
        for fmt in formats:
            path = f"{stem}.{fmt}"
            fig.savefig(path)
            paths.append(path)
    return paths


def plot_pole_map(pole_map, ax=None, *, upper=True, arrows=3, colorbar=True, mark_crossing=True):
    """Root locus over speed: growth rate (1/s) against frequency (Hz), coloured by speed.

    Parameters
    ----------
    pole_map : PoleMap
    ax : matplotlib Axes, optional
    upper : bool
        Show only the upper half-plane (poles with positive frequency).
    arrows : int
        Arrowheads per branch in the direction of increasing speed.
    colorbar : bool
        Add a colour bar of the speed (rad/s, log scale).
    mark_crossing : bool
        Mark where a branch crosses into the right half-plane.
    """
    with style():
        ax = _axes(ax)
        s = pole_map.speeds
        norm = LogNorm(vmin=s.min(), vmax=s.max()) if s.min() > 0 and s.max() > s.min() else None
        lc = None
        crossing_label = "crossing into Re > 0"
        for j in range(pole_map.poles.shape[1]):
            p = pole_map.poles[:, j]
            if upper and np.median(p.imag) < 0:
                continue
            x, y = p.real, p.imag / (2 * np.pi)
            pts = np.column_stack([x, y])[:, None, :]
            segs = np.concatenate([pts[:-1], pts[1:]], axis=1)
            lc = LineCollection(segs, cmap=SPEED_CMAP, norm=norm, linewidth=2.0)
            lc.set_array(0.5 * (s[:-1] + s[1:]))
            ax.add_collection(lc)
            for i in np.linspace(0, len(s) - 2, arrows + 2)[1:-1].astype(int):
                ax.annotate("", xy=(x[i + 1], y[i + 1]), xytext=(x[i], y[i]),
                            arrowprops=dict(arrowstyle="-|>", color="k", lw=0.8,
                                            mutation_scale=10))
            if mark_crossing:
                idx = np.nonzero((x[:-1] <= 0) & (x[1:] > 0))[0]
                for i in idx:
                    t = -x[i] / (x[i + 1] - x[i])
                    ax.plot(0.0, y[i] + t * (y[i + 1] - y[i]), "o", mfc="none", mec=PALETTE[1],
                            ms=8, mew=1.5, label=crossing_label)
                    crossing_label = None
        ax.axvline(0.0, color="0.3", lw=0.8, ls="--")
        ax.autoscale_view()
        ax.set_xlabel("growth rate Re(λ) (1/s)")
        ax.set_ylabel("frequency Im(λ)/2π (Hz)")
        if colorbar and lc is not None:
            cb = ax.figure.colorbar(lc, ax=ax, pad=0.02)
            cb.set_label("disc speed Ω (rad/s)")
        if crossing_label is None:
            ax.legend(loc="best")
    return ax


GROWTH_CMAP = "RdBu_r"
"""Diverging colour map of growth rates: blue stable, red squeal, white at zero."""


def _is_geometric(x) -> bool:
    x = np.asarray(x, dtype=float)
    if x.size < 3 or np.any(x <= 0):
        return False
    r = np.diff(np.log(x))
    return bool(np.allclose(r, r[0], rtol=1e-6)) and not np.allclose(np.diff(x), x[1] - x[0])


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
        ax = _axes(ax)
        g = sm.growth_rate.T  # rows: speeds, columns: values
        mesh = ax.pcolormesh(sm.values, sm.speeds, g, shading="nearest", cmap=GROWTH_CMAP,
                             norm=_growth_norm(g), rasterized=True)
        if np.nanmin(g) < 0 < np.nanmax(g):
            ax.contour(sm.values, sm.speeds, g, levels=[0.0], colors="k", linewidths=1.2)
            ax.plot([], [], color="k", lw=1.2, label="zero contour of the map")
        if _is_geometric(sm.speeds):
            ax.set_yscale("log")
        if _is_geometric(sm.values):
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



def figure_svg_pdf(draw, width, height) -> tuple[str, bytes]:
    """Draw a figure of ``width`` x ``height`` inches and return it as SVG text and PDF bytes.

    ``draw(fig)`` fills a new constrained-layout figure in the brakectl style (it is
    drawn once, so both forms show the same thing); the figure is closed afterwards.
    Text is embedded as Type 3 font subsets in the PDF and as paths in the SVG, so
    neither needs fonts where it is opened.
    """
    with style(), mpl.rc_context({"pdf.fonttype": 3, "svg.fonttype": "path",
                                  "savefig.bbox": "standard"}):
        fig = plt.figure(figsize=(width, height), layout="constrained")
        try:
            draw(fig)
            svg, pdf = io.StringIO(), io.BytesIO()
            fig.savefig(svg, format="svg")
            fig.savefig(pdf, format="pdf")
        finally:
            plt.close(fig)
    return svg.getvalue(), pdf.getvalue()


def page_pdf(width, height, items) -> bytes:
    """One PDF page of ``width`` x ``height`` inches with text and rules, as bytes.

    Parameters
    ----------
    width, height : float
        Page size (inches).
    items : iterable of tuple
        ``("text", x, y, string, size_pt, weight, style, family)`` with ``(x, y)`` the
        top-left corner of the text in inches from the page's top-left corner, or
        ``("rule", x0, x1, y, width_pt)`` for a horizontal line.
    """
    with style(), mpl.rc_context({"pdf.fonttype": 3, "savefig.bbox": "standard"}):
        fig = plt.figure(figsize=(width, height))
        try:
            for item in items:
                if item[0] == "text":
                    _, x, y, text, size, weight, fstyle, family = item
                    fig.text(x / width, 1 - y / height, text, fontsize=size, fontweight=weight,
                             fontstyle=fstyle, family=family, ha="left", va="top")
                elif item[0] == "rule":
                    _, x0, x1, y, lw = item
                    fig.add_artist(mpl.lines.Line2D([x0 / width, x1 / width],
                                                    [1 - y / height] * 2, lw=lw, color="0.6"))
                else:
                    raise ValueError(f"unknown page item {item[0]!r}")
            out = io.BytesIO()
            fig.savefig(out, format="pdf")
        finally:
            plt.close(fig)
    return out.getvalue()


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
        if fig is None:
            fig = plt.figure(figsize=(A4_WIDTH, 0.8 * A4_WIDTH), layout="constrained")
        rows = (len(pole_maps) + 1) // 2
        axes = np.atleast_1d(fig.subplots(rows, 2, squeeze=False)).ravel()
        for ax, pm, title in zip(axes, pole_maps, titles, strict=False):
            pm.plot(ax=ax, colorbar=False, arrows=2)
            ax.set_title(title)
        for ax in axes[len(pole_maps):]:
            ax.set_visible(False)
        s = pole_maps[0].speeds
        sm = mpl.cm.ScalarMappable(norm=LogNorm(vmin=s.min(), vmax=s.max()), cmap=SPEED_CMAP)
        cb = fig.colorbar(sm, ax=axes[: len(pole_maps)].tolist(), pad=0.02, shrink=0.8)
        cb.set_label("disc speed Ω (rad/s)")
    return axes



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
        if fig is None:
            fig = plt.figure(figsize=(A4_WIDTH, 0.8 * A4_WIDTH), layout="constrained")
        rows = (len(curves) + 1) // 2
        axes = np.atleast_1d(fig.subplots(rows, 2, squeeze=False)).ravel()
        for ax, (name, by_label) in zip(axes, curves.items(), strict=False):
            for i, (label, b) in enumerate(by_label.items()):
                b.plot(ax=ax, label=str(label), color=PALETTE[i % len(PALETTE)], markers=False)
            ax.set_title(f"critical speed against {name}")
        for ax in axes[len(curves):]:
            ax.set_visible(False)
    return axes


RESPONSE_PANELS = (("theta_M_dot", "q3_dot"), ("theta_P_dot", "theta_R_dot"), ("y1", "y2"))
"""Signal pairs of the response figure: motor and disc, pinion and wheel, bearings."""


def plot_response_report(result, fig=None, *, panels=RESPONSE_PANELS, squeal_hz=None,
                         harmonics=3):
    """Time signals (left) and amplitude spectra (right) of a coupled time response.

    Parameters
    ----------
    result : SimulationResult
    fig : matplotlib Figure or SubFigure, optional
    panels : sequence of tuple of str
        Signals drawn together in one row (state or output names of the result).
    squeal_hz : float, optional
        Squeal frequency to mark on the spectra (Hz).
    harmonics : int
        Number of mesh-frequency harmonics marked on the spectra.

    Returns
    -------
    ndarray of Axes, shape (len(panels), 2)
    """
    with style():
        if fig is None:
            fig = plt.figure(figsize=(A4_WIDTH, 0.95 * A4_WIDTH), layout="constrained")
        axes = fig.subplots(len(panels), 2, squeeze=False)
        f_mesh = result.mesh.frequency_hz
        for (ax_t, ax_f), names in zip(axes, panels, strict=True):
            unit = ""
            for i, name in enumerate(names):
                colour = PALETTE[i % len(PALETTE)]
                ax_t.plot(result.t, result.signal(name), color=colour, lw=0.9, label=name)
                sp = result.spectrum(name)
                unit = sp.unit
                ax_f.semilogy(sp.frequency_hz[1:], sp.amplitude[1:], color=colour, lw=0.9,
                              label=name)
            ax_t.set_ylabel(f"deviation ({unit})")
            ax_f.set_ylabel(f"amplitude ({unit})")
            for h in range(1, harmonics + 1):
                ax_f.axvline(h * f_mesh, color="0.4", ls=":", lw=0.8,
                             label=f"mesh frequency {f_mesh:.0f} Hz, harmonics" if h == 1
                             else None)
            if squeal_hz is not None:
                ax_f.axvline(squeal_hz, color=PALETTE[1], ls="--", lw=0.9,
                             label=f"squeal {squeal_hz:.0f} Hz")
            ax_f.set_xlim(0, max(4 * f_mesh, 1.3 * (squeal_hz or 0)))
            ax_t.legend(loc="upper right", fontsize=7)
            ax_f.legend(loc="upper right", fontsize=6)
        axes[-1, 0].set_xlabel("time t (s)")
        axes[-1, 1].set_xlabel("frequency (Hz)")
    return axes
