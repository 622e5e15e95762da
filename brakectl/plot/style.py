"""The brakectl figure style, new axes and figures, and saving in several formats.

One figure style (:data:`RC`, :data:`PALETTE`) serves every plot: sizes for an A4 page, the
Okabe-Ito colour-blind-safe palette, labelled axes with units.
"""

from __future__ import annotations

import contextlib

import matplotlib as mpl
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import LogNorm

PALETTE = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#F0E442",
           "#000000")
"""Okabe-Ito colours (colour-blind safe), blue first."""


A4_WIDTH = 6.3
"""Text width of an A4 page with 2.5 cm margins, inches."""


DPI = 300
"""Resolution of every saved PNG (:func:`save` and the command line's :func:`save_plot`),
dots per inch: an A4-wide figure is 1890 pixels wide, sharp in a printed report."""


RC = {
    "figure.figsize": (A4_WIDTH, 0.62 * A4_WIDTH),
    "figure.dpi": 100,
    "savefig.dpi": DPI,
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


def get_axes(ax, figsize=None):
    if ax is not None:
        return ax
    with style():
        _, ax = plt.subplots(figsize=figsize)
    return ax


def save(fig, stem, formats=("png",)) -> list[str]:
    """Save ``fig`` as ``stem.png`` (:data:`DPI`) and any of ``svg``/``pdf``; returns the paths."""
    paths = []
    with style():
        for fmt in formats:
            path = f"{stem}.{fmt}"
            fig.savefig(path)
            paths.append(path)
    return paths


def save_plot(draw, path, fmt: str) -> None:
    """Save the figure ``draw()`` makes (e.g. a result's ``.plot``: it returns the axes it
    drew on, or an array of them) to ``path`` in format ``fmt`` (``png``, ``svg``, ``pdf``).

    Headless: matplotlib is switched to the Agg backend first (no window, no display
    needed). The figure is made with the constrained layout (so that its labels fit) and
    saved at its own size and at :data:`DPI` (as :func:`save`), without a tight bounding box:
    a PNG is ``figsize * DPI`` pixels. The figure is closed afterwards.
    """
    mpl.use("Agg")
    with mpl.rc_context({"figure.constrained_layout.use": True}):
        drawn = draw()
    first = np.ravel(drawn)[0] if np.ndim(drawn) else drawn
    fig = first.get_figure(root=True)
    try:
        with style(), mpl.rc_context({"savefig.bbox": "standard"}):
            fig.savefig(path, format=fmt, dpi=DPI)
    finally:
        plt.close(fig)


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


def is_geometric(x) -> bool:
    x = np.asarray(x, dtype=float)
    if x.size < 3 or np.any(x <= 0):
        return False
    r = np.diff(np.log(x))
    return bool(np.allclose(r, r[0], rtol=1e-6)) and not np.allclose(np.diff(x), x[1] - x[0])


def two_column_grid(fig, count):
    """``count`` panels in two columns on ``fig`` (a new A4-wide figure when ``None``);
    unused cells are hidden. Returns the figure and the flat array of all axes."""
    if fig is None:
        fig = plt.figure(figsize=(A4_WIDTH, 0.8 * A4_WIDTH), layout="constrained")
    axes = np.atleast_1d(fig.subplots((count + 1) // 2, 2, squeeze=False)).ravel()
    for ax in axes[count:]:
        ax.set_visible(False)
    return fig, axes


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
