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


def subplots(nrows=1, ncols=1, **kwargs):
    """``(fig, axes)`` of ``plt.subplots`` in the brakectl style, constrained layout."""
    with style():
        kwargs.setdefault("layout", "constrained")
        return plt.subplots(nrows, ncols, **kwargs)


def speed_norm(speeds) -> LogNorm:
    """Colour normalisation of disc speeds (log scale) shared by the pole-map plots."""
    s = np.asarray(speeds, dtype=float)
    lo, hi = float(s.min()), float(s.max())
    return LogNorm(vmin=lo, vmax=hi if hi > lo else lo * 1.001)


def speed_colorbar(speeds, ax):
    """A colour bar of disc speed (rad/s) for the pole-map plots on ``ax`` (one or many).

    Returns
    -------
    matplotlib Colorbar
    """
    axes = np.atleast_1d(ax).ravel().tolist()
    with style():
        mappable = mpl.cm.ScalarMappable(norm=speed_norm(speeds), cmap=SPEED_CMAP)
        cb = axes[0].figure.colorbar(mappable, ax=axes, pad=0.02, aspect=30)
        cb.set_label("disc speed Ω (rad/s)")
    return cb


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
    sets in), an open one where it leaves it.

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
        ax = _axes(ax)
        s = pole_map.speeds
        norm = speed_norm(s)
        poles = pole_map.poles
        keep = [j for j in range(poles.shape[1])
                if not (upper and np.median(poles[:, j].imag) < 0)]
        shown = poles[:, keep]
        scale = (np.ptp(shown.real) or 1.0, np.ptp(shown.imag / (2 * np.pi)) or 1.0)
        labels = {1: "enters Re λ > 0 (squeal)", -1: "leaves Re λ > 0"}
        lc = None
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
        if colorbar and lc is not None:
            speed_colorbar(s, ax)
        if legend and len(labels) < 2:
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


def _two_column_grid(fig, count):
    """``count`` panels in two columns on ``fig`` (a new A4-wide figure when ``None``);
    unused cells are hidden. Returns the figure and the flat array of all axes."""
    if fig is None:
        fig = plt.figure(figsize=(A4_WIDTH, 0.8 * A4_WIDTH), layout="constrained")
    axes = np.atleast_1d(fig.subplots((count + 1) // 2, 2, squeeze=False)).ravel()
    for ax in axes[count:]:
        ax.set_visible(False)
    return fig, axes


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
        fig, axes = _two_column_grid(fig, len(pole_maps))
        for ax, pm, title in zip(axes, pole_maps, titles, strict=False):
            pm.plot(ax=ax, colorbar=False, arrows=2)
            ax.set_title(title)
        s = pole_maps[0].speeds
        sm = mpl.cm.ScalarMappable(norm=LogNorm(vmin=s.min(), vmax=s.max()), cmap=SPEED_CMAP)
        cb = fig.colorbar(sm, ax=axes[: len(pole_maps)].tolist(), pad=0.02, shrink=0.8)
        cb.set_label("disc speed Ω (rad/s)")
    return axes



def plot_critical_speeds(critical, ax=None, *, n=600):
    """Largest growth rate (1/s) over the speed range, with each certified crossing marked.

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
    g = critical.family.poles(s).real.max(axis=1)
    with style():
        ax = _axes(ax)
        ax.plot(s, g, color=PALETTE[0], label="largest growth rate")
        ax.axhline(0.0, color="0.3", lw=0.8, ls="--")
        for c in critical.crossings:
            colour = PALETTE[1] if c.direction == "destabilising" else PALETTE[2]
            ax.axvline(c.speed, color=colour, lw=1.0, ls=":")
            ax.plot(c.speed, 0.0, "o", color=colour,
                    label=f"{c.direction} {c.speed:.4g} rad/s, {c.frequency_hz:.0f} Hz")
        ax.set_xscale("log")
        ax.set_yscale("symlog", linthresh=max(1e-3, float(np.percentile(np.abs(g), 10))))
        ax.set_xlabel("disc speed Ω (rad/s)")
        ax.set_ylabel("growth rate max Re(λ) (1/s)")
        ax.legend(loc="best")
    return ax


def plot_boundary(boundary, ax=None, *, label=None, color=None, markers=True):
    """Crossing speed against the varied parameter, one line per branch.

    Destabilising branches are solid, stabilising (re-stabilising) ones dashed. A line
    is drawn only between neighbouring values that both have the branch: gaps stay
    gaps. Axes are logarithmic where the values (speeds) span more than a decade.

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
    from brakectl.params import field_info

    b = boundary
    with style():
        ax = _axes(ax)
        colour = color or PALETTE[0]
        index = {float(v): i for i, v in enumerate(b.values)}
        first = {"destabilising": True, "stabilising": True}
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
        vals = np.asarray(b.values, dtype=float)
        if np.all(vals > 0) and vals.max() / vals.min() > 10:
            ax.set_xscale("log")
        speeds = [c.speed for r in b.results for c in r.crossings]
        if speeds and max(speeds) / min(speeds) > 10:
            ax.set_yscale("log")
        unit = field_info(b.params, b.name)["unit"]
        ax.set_xlabel(f"{b.name}" + ("" if unit == "-" else f" ({unit})"))
        ax.set_ylabel("critical speed Ω (rad/s)")
        if any(first[k] is False for k in first):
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
        fig, axes = _two_column_grid(fig, len(curves))
        for ax, (name, by_label) in zip(axes, curves.items(), strict=False):
            for i, (label, b) in enumerate(by_label.items()):
                b.plot(ax=ax, label=str(label), color=PALETTE[i % len(PALETTE)], markers=False)
            ax.set_title(f"critical speed against {name}")
    return axes


RESPONSE_PANELS = (("theta_M_dot",), ("q3_dot",), ("theta_P_dot", "theta_R_dot"), ("y1", "y2"),
                   ("q1",))
"""Rows of the response figure: motor, disc (paper Fig. 14), pinion and wheel (Fig. 15),
bearings (Fig. 16), disc tilt (where squeal shows)."""

SIGNAL_NAMES = {
    "theta_M_dot": r"motor $\dot\theta_M$", "q3_dot": r"disc $\dot q_3$",
    "theta_P_dot": r"pinion $\dot\theta_P$", "theta_R_dot": r"wheel $\dot\theta_R$",
    "y1": r"bearing $y_1$", "y2": r"bearing $y_2$", "q1": r"disc tilt $q_1$",
    "q2": r"disc tilt $q_2$",
}
"""Plot labels of the coupled model's signals (others are shown by their name)."""

_DISPLAY = {"m": (1e6, "µm"), "rad": (1e6, "µrad")}
"""Units shown in the response figure: displacements in µm, tilts in µrad."""


def _is_tilt(name):
    return name.removesuffix("_dot") in ("q1", "q2")


def _deviation(result, name):
    """Signal ``name`` about the static equilibrium (coordinates) or as it is (velocities)."""
    from brakectl.coupled import DOFS, static_equilibrium

    x = result.signal(name)
    if name in DOFS:
        x = x - static_equilibrium(result.params)[DOFS.index(name)]
    return x


def plot_envelope(t, x, ax=None, *, bins=500, color=None, label=None, fill=True):
    """Signal ``x(t)`` as the band between its minimum and maximum over ``bins`` equal
    stretches of time (a plain line when there are few samples per stretch).

    ``fill=False`` draws only the band's two edges (for a second signal on the same axes).

    Returns
    -------
    matplotlib artist or list of them
        The band (``PolyCollection``), its two edge lines, or the plain line.
    """
    t, x = np.asarray(t), np.asarray(x)
    with style():
        ax = _axes(ax)
        if x.size < 4 * bins:
            return ax.plot(t, x, color=color, lw=0.8, label=label)[0]
        start = np.linspace(0, x.size, bins + 1).astype(int)
        lo, hi = np.minimum.reduceat(x, start[:-1]), np.maximum.reduceat(x, start[:-1])
        edges = np.append(t[start[:-1]], t[-1])
        lo, hi = np.append(lo, lo[-1]), np.append(hi, hi[-1])
        if not fill:
            return [ax.step(edges, y, where="post", color=color, lw=0.7,
                            label=label if y is hi else None)[0] for y in (hi, lo)]
        return ax.fill_between(edges, lo, hi, step="post", color=color, alpha=0.55, lw=0,
                               label=label)


def mark_mesh_orders(ax, f_mesh, orders, *, fmin=0.0, fmax=np.inf, color="0.3"):
    """Ticks on top of a spectrum's frame at the mesh harmonics ``n f_mesh``, labelled
    ``f_m`` for the mesh frequency and with the order ``n`` for the others.

    Returns
    -------
    matplotlib SecondaryAxis
        The top axis carrying the ticks.
    """
    from matplotlib.ticker import NullLocator

    f = [n * f_mesh for n in orders if fmin <= n * f_mesh <= fmax]
    top = ax.secondary_xaxis("top")
    top.xaxis.set_minor_locator(NullLocator())
    top.set_xticks(f, ["$f_m$" if n == 1 else f"{n}" for n in orders
                       if fmin <= n * f_mesh <= fmax])
    top.tick_params(axis="x", direction="in", length=4, width=1.0, pad=1.5, labelsize=6,
                    color=color, labelcolor=color)
    return top


def label_peaks(ax, freqs, amps, f_mesh=None, *, scale=1.0, fmax=None, tol_hz=0.0,
                color="k", side=None):
    """Mark peaks and label each with its frequency (and mesh order ``n f_m`` when it is
    within ``tol_hz`` of a harmonic).

    ``side`` puts the labels ``"left"`` or ``"right"`` of their peaks; default: right,
    except near the right end of a logarithmic axis.

    Returns
    -------
    list of matplotlib Text
    """
    texts = []
    right = fmax if fmax is not None else ax.get_xlim()[1]
    for f, a in zip(freqs, amps, strict=True):
        text = f"{f:.0f} Hz"
        if f_mesh:
            n = round(f / f_mesh)
            if n >= 1 and abs(f - n * f_mesh) <= tol_hz:
                text = f"${n if n > 1 else ''}f_m$\n{f:.0f} Hz"
        ax.plot(f, a * scale, "o", ms=3, mfc="none", mec=color, mew=0.8)
        near_right = (side == "left" if side is not None else
                      np.log(right / f) < 0.25 * np.log(right / ax.get_xlim()[0]))
        texts.append(ax.annotate(text, (f, a * scale), xytext=(-4 if near_right else 4, 2),
                                 textcoords="offset points", fontsize=6, color=color,
                                 ha="right" if near_right else "left", va="bottom",
                                 bbox=dict(boxstyle="square,pad=0.1", fc="white", ec="none",
                                           alpha=0.8)))
    return texts


def _declutter(fig, groups, step=7.0):
    """In each group of annotation texts, move texts down (``step`` points at a time)
    until none overlaps an earlier one of its group; needs a renderer (Agg), otherwise
    leaves them as they are. The figure is laid out once for all groups."""
    root = fig.get_figure(root=True)
    if not hasattr(root.canvas, "get_renderer"):
        return
    root.draw_without_rendering()
    renderer = root.canvas.get_renderer()
    pad = 6.0 * root.dpi / 72  # keep 6 points between labels
    for texts in groups:
        placed = []
        for text in texts:
            for _ in range(8):
                box = text.get_window_extent(renderer).padded(pad)
                if not any(box.overlaps(other) for other in placed):
                    break
                x, y = text.xyann
                text.xyann = (x, y - step)
            placed.append(text.get_window_extent(renderer))


def plot_response_report(result, fig=None, *, panels=RESPONSE_PANELS, titles=None,
                         squeal_hz=None, harmonics=3, spectrum_start=0.0, frange=(10.0, None),
                         zoom_periods=2.0, peaks=2):
    """Coupled time response, one row per group of signals: the whole run (envelope),
    a zoom at its end and the amplitude spectrum.

    Coordinates are shown about the static equilibrium, displacements in µm and tilts in
    µrad. The zoom shows the last ``zoom_periods`` mesh periods, with the two-pair
    (``k_max``) parts shaded; where the row's largest spectral peak would give more than
    30 cycles there (the tilts at 1.7 kHz) it shows the last 8 of its cycles instead. The
    spectra (from ``spectrum_start`` on, log-log) carry ticks at the first ``harmonics``
    mesh harmonics and labels at the row's ``peaks`` largest peaks; the squeal frequency
    is marked only on the brake-tilt rows, the only place it can appear (the tilts do not
    act back on the drivetrain).

    Parameters
    ----------
    result : SimulationResult
    fig : matplotlib Figure or SubFigure, optional
    panels : sequence of tuple of str
        Signals drawn together in one row (state or output names of the result).
    titles : sequence of str, optional
        Row titles; default: the signals' names (:data:`SIGNAL_NAMES`).
    squeal_hz : float, optional
        Frequency (Hz) of the brake's growing pole, marked on the tilt spectra.
    harmonics : int
        Number of mesh harmonics ticked on the spectra (1, 2, ...).
    spectrum_start : float
        Start (s) of the stretch the spectra are taken over (after the start-up transient).
    frange : (float, float or None)
        Frequency range (Hz) of the spectra and of the labelled peaks; None: Nyquist.
    zoom_periods : float
        Length of the zoom in mesh periods.
    peaks : int
        Peaks labelled per spectrum.

    Returns
    -------
    ndarray of Axes, shape (len(panels), 3)
        Per row: whole run, zoom, spectrum.
    """
    mesh = result.mesh
    f_mesh = mesh.frequency_hz
    t = result.t
    fmin, fmax = frange[0], frange[1] or 0.5 / (t[1] - t[0])
    with style(), mpl.rc_context({"axes.titlesize": 8, "axes.labelsize": 7.5,
                                  "xtick.labelsize": 7, "ytick.labelsize": 7,
                                  "legend.fontsize": 7}):
        if fig is None:
            fig = plt.figure(figsize=(A4_WIDTH, 1.6 * len(panels) + 0.4), layout="constrained")
        rows = fig.subfigures(len(panels), 1)
        rows = np.atleast_1d(rows)
        axes = np.empty((len(panels), 3), dtype=object)
        labels = []
        # envelope stretches of one mesh period: the band shows the amplitude over time
        bins = int(np.clip(round((t[-1] - t[0]) / mesh.period), 20, 500))
        for r, (row, names) in enumerate(zip(rows, panels, strict=True)):
            ax_t, ax_z, ax_f = row.subplots(1, 3, width_ratios=(1.0, 1.0, 1.15))
            axes[r] = ax_t, ax_z, ax_f
            spectra = [result.spectrum(n, start=spectrum_start) for n in names]
            scale, unit = _DISPLAY.get(spectra[0].unit, (1.0, spectra[0].unit))
            # zoom window: the last zoom_periods mesh periods, or 8 cycles of a fast row
            f_dom = spectra[0].peaks(1, fmin, fmax)[0]
            length = zoom_periods * mesh.period
            if f_dom.size and f_dom[0] * length > 30:
                length = 8.0 / f_dom[0]
            t0 = max(t[-1] - length, t[0])
            inside = t >= t0
            for i, (name, sp) in enumerate(zip(names, spectra, strict=True)):
                colour = PALETTE[i % len(PALETTE)]
                label = SIGNAL_NAMES.get(name, name)
                x = _deviation(result, name) * scale
                plot_envelope(t, x, ax=ax_t, bins=bins, color=colour, label=label,
                              fill=i == 0)
                ax_z.plot((t[inside] - t0) * 1e3, x[inside], color=colour, lw=0.8, label=label)
                keep = (sp.frequency_hz >= fmin) & (sp.frequency_hz <= fmax)
                ax_f.loglog(sp.frequency_hz[keep], sp.amplitude[keep] * scale, color=colour,
                            lw=0.7, label=label)
            ax_t.axvspan(t0, t[-1], color=PALETTE[4], alpha=0.5, lw=0, zorder=0)
            ax_t.plot(0.5 * (t0 + t[-1]), 1.0, "v", color=PALETTE[4], ms=5, clip_on=False,
                      transform=mpl.transforms.blended_transform_factory(ax_t.transData,
                                                                         ax_t.transAxes))
            # two-pair (k_max) parts of the mesh wave inside the zoom
            by_mesh = length == zoom_periods * mesh.period
            sw = np.concatenate([[t0], mesh.switching_times(t[-1], t0), [t[-1]]])
            for a, b in zip(sw[:-1], sw[1:], strict=True):
                if by_mesh and mesh.k(0.5 * (a + b)) == mesh.k_max != mesh.k_min:
                    ax_z.axvspan((a - t0) * 1e3, (b - t0) * 1e3, color="0.88", lw=0,
                                 zorder=0)
            ax_z.set_xlim(0, (t[-1] - t0) * 1e3)
            ax_t.set_xlim(t[0], t[-1])
            ax_t.set_ylabel(unit)
            ax_z.set_xlabel(f"t − {t0:.4g} s (ms)" + ("" if by_mesh else
                                                        f": last 8 cycles ({f_dom[0]:.0f} Hz)"))
            if r == len(panels) - 1:
                ax_t.set_xlabel("time t (s)")
                ax_f.set_xlabel("frequency (Hz)")
            ax_f.set_ylabel(f"amplitude ({unit})")
            # spectrum: range, mesh ticks, labelled peaks, squeal only on tilt rows
            top = max(float(sp.peaks(1, fmin, fmax)[1].max(initial=0)) for sp in spectra)
            top = top * scale or 1.0
            ax_f.set_xlim(fmin, fmax)
            ax_f.set_ylim(top * 1e-7, top * 1e3)
            tilt = any(_is_tilt(n) for n in names)
            if not tilt:  # the tilts carry no mesh harmonics worth marking
                mark_mesh_orders(ax_f, f_mesh, range(1, harmonics + 1), fmin=fmin, fmax=fmax)
            # the largest peaks of the row, at least a quarter decade apart
            best = []
            for a, f, i in sorted(((a, f, i) for i, sp in enumerate(spectra)
                                   for f, a in zip(*sp.peaks(20, fmin, fmax), strict=True)),
                                  reverse=True):
                if len(best) < peaks and all(abs(np.log10(f / g)) > 0.25 for _, g, _ in best):
                    best.append((a, f, i))
            df = spectra[0].frequency_hz[1]
            # a label goes left of its peak when another labelled peak is close on the right
            texts = [text for a, f, i in best
                     for text in label_peaks(
                         ax_f, [f], [a], None if tilt else f_mesh, scale=scale, fmax=fmax,
                         tol_hz=1.5 * df, color=PALETTE[i % len(PALETTE)],
                         side="left" if any(1 < g / f < 10 ** 0.45 for _, g, _ in best)
                         else None)]
            labels.append(texts)
            if squeal_hz is not None and tilt:
                ax_f.axvline(squeal_hz, color=PALETTE[1], ls="--", lw=0.8, zorder=0)
                at = [tx for tx, (_, f, _) in zip(texts, best, strict=True)
                      if abs(f - squeal_hz) <= 2 * df]
                if at:  # the peak is the squeal: say so on its label
                    at[0].set_text(f"squeal {squeal_hz:.0f} Hz")
                    at[0].set_color(PALETTE[1])
                else:
                    ax_f.text(squeal_hz, 0.97, f"squeal {squeal_hz:.0f} Hz ", color=PALETTE[1],
                              fontsize=6, ha="right", va="top",
                              transform=mpl.transforms.blended_transform_factory(
                                  ax_f.transData, ax_f.transAxes))
            ax_f.grid(True, which="major", alpha=0.3)
            if r == 0:  # column headers
                ax_t.set_title("whole run (envelope; orange: zoom)", loc="left", fontsize=7)
                ax_z.set_title(f"zoom, last {zoom_periods:g} mesh periods (grey: $k_{{max}}$)",
                               loc="left", fontsize=7)
                ax_f.set_title(f"amplitude spectrum from t = {spectrum_start:g} s", loc="left",
                               fontsize=7)
            title = (titles[r] if titles is not None
                     else " and ".join(SIGNAL_NAMES.get(n, n) for n in names))
            row.suptitle(title, x=0.005, ha="left", fontsize=8.5, fontweight="bold")
            if len(names) > 1:
                row.legend(*ax_z.get_legend_handles_labels(), loc="outside upper right",
                           ncols=len(names), frameon=False, handlelength=1.5,
                           columnspacing=1.0)
        _declutter(fig, labels)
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
        ax = _axes(ax)
        for v0, v1, state in runs:
            ax.axvspan(v0, v1, color=color if state == "stable" else "#F4CCCC", lw=0, zorder=0)
            if text:
                log = ax.get_xscale() == "log"
                mid = float(np.sqrt(v0 * v1)) if log else 0.5 * (v0 + v1)
                ax.text(mid, 0.5, f"no crossing in\n{lo:g}–{hi:g} rad/s:\n{state}\nthroughout",
                        transform=ax.get_xaxis_transform(), ha="center", va="center",
                        fontsize=fontsize, color="0.3")
    return [tuple(run) for run in runs]


def degree_ticks(ax, axis="x", step=30.0, minor=None):
    """Label an axis whose data are angles in rad in degrees (ticks every ``step``°).

    The data stay in rad; only the tick positions and labels change.

    Parameters
    ----------
    ax : matplotlib Axes
    axis : {"x", "y"}
    step : float
        Major tick spacing (degrees).
    minor : float, optional
        Minor tick spacing (degrees).
    """
    from matplotlib.ticker import FuncFormatter, MultipleLocator

    target = ax.xaxis if axis == "x" else ax.yaxis
    target.set_major_locator(MultipleLocator(np.radians(step)))
    if minor:
        target.set_minor_locator(MultipleLocator(np.radians(minor)))
    target.set_major_formatter(FuncFormatter(lambda x, _: f"{np.degrees(x):.0f}°"))
    return ax


def plot_mesh_stiffness(mesh, ax=None, *, periods=3.0, n=4000):
    """The rectangular mesh-stiffness wave k(t) over ``periods`` mesh periods (paper Fig. 13).

    Parameters
    ----------
    mesh : MeshStiffness
    ax : matplotlib Axes, optional
    periods : float
        Length of the plotted interval in mesh periods.
    n : int
        Samples of the curve (the jumps are drawn vertical).
    """
    with style():
        ax = _axes(ax)
        t_end = periods * mesh.period
        t = np.union1d(np.linspace(0.0, t_end, n), mesh.switching_times(t_end))
        # sample just before each switch too, so each jump is a vertical edge
        t = np.union1d(t, mesh.switching_times(t_end) - 1e-12 * t_end)
        ax.plot(t * 1e3, mesh.k(t) / 1e6, color=PALETTE[0], label="k(t)")
        ax.axhline(mesh.k_mean / 1e6, color=PALETTE[1], ls="--", lw=1.0,
                   label=f"mean {mesh.k_mean / 1e6:.0f} MN/m")
        ax.set_xlabel("time t (ms)")
        ax.set_ylabel("mesh stiffness (MN/m)")
        span = mesh.k_max - mesh.k_min
        ax.set_ylim((mesh.k_min - 0.25 * span - 1) / 1e6, (mesh.k_max + 0.6 * span + 1) / 1e6)
        ax.set_title(f"speed {mesh.speed:g} rad/s: period {mesh.period * 1e3:.3g} ms, "
                     f"mesh frequency {mesh.frequency_hz:.1f} Hz")
        ax.legend(loc="upper center", ncol=2)
    return ax


def plot_spectrum(spectrum, ax=None, *, label=None, color=None, fmax=None, log=True):
    """Amplitude spectrum (:class:`brakectl.simulate.Spectrum`) against frequency (Hz)."""
    with style():
        ax = _axes(ax)
        f, a = spectrum.frequency_hz[1:], spectrum.amplitude[1:]
        (ax.semilogy if log else ax.plot)(f, a, color=color, lw=0.9,
                                          label=label or spectrum.signal)
        ax.set_xlabel("frequency (Hz)")
        ax.set_ylabel(f"amplitude ({spectrum.unit})")
        if fmax is not None:
            ax.set_xlim(0, fmax)
    return ax


def plot_response(result, names=("theta_M_dot", "q3_dot", "q1"), ax=None):
    """Time signals of a :class:`brakectl.simulate.SimulationResult`, one line per name."""
    with style():
        ax = _axes(ax)
        for i, name in enumerate(names):
            ax.plot(result.t, result.signal(name), color=PALETTE[i % len(PALETTE)], lw=0.9,
                    label=name)
        ax.set_xlabel("time t (s)")
        ax.set_ylabel("signal (SI units)")
        ax.legend(loc="upper right")
    return ax


def plot_modal_table(table, ax=None):
    """Kinetic-energy share of each DOF in each mode (stacked bars), labelled in Hz."""
    from brakectl.coupled import DOFS

    with style():
        ax = _axes(ax)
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
    ...                                   show_progress=False) for a in (0.5, 1.0)]
    >>> ax = plot_boundary_overlay(bs, ["α = 0.5 rad", "α = 1 rad"])
    >>> [t.get_text() for t in ax.get_legend().get_texts()]
    ['α = 0.5 rad', 'α = 1 rad', 'critical speed (destabilising)']
    """
    colors = list(colors) if colors is not None else list(PALETTE)
    with style():
        ax = _axes(ax)
        for b, lab, c in zip(boundaries, labels, colors, strict=False):
            plot_boundary(b, ax=ax, color=c, markers=markers, label=lab)
        restab = any(b.branch_direction(j) == "stabilising"
                     for b in boundaries for j in range(b.n_branches))
        boundary_legend(ax, list(zip(labels, colors, strict=False)), restabilising=restab,
                        **legend)
    return ax
