"""The modal assurance criterion between two mode sets as a heat map."""

from __future__ import annotations

import math

import numpy as np

from brakectl.plot.style import get_axes, style


def _label(f, z) -> str:
    if math.isnan(f):
        return ""
    return f"{f:.4g} Hz" if math.isnan(z) else f"{f:.4g} Hz\n{100 * z:.2g} %"


def plot_mac(table, ax=None, *, annotate=True, colorbar=True, pairs=True):
    """MAC matrix of a :class:`~brakectl.MacTable` as a heat map (rows: set a, columns: set b,
    0 white to 1 dark), each cell annotated with its value, the best matching outlined; axis
    ticks give each mode's frequency (Hz) and damping ratio (%) where known."""
    m = table.matrix
    with style():
        ax = get_axes(ax)
        image = ax.imshow(m, cmap="Blues", vmin=0.0, vmax=1.0, origin="upper",
                          aspect="auto", interpolation="nearest")
        na, nb = m.shape
        if annotate and na * nb <= 900:
            size = 7 if max(na, nb) <= 12 else 5
            for i, j in np.ndindex(na, nb):
                ax.text(j, i, f"{m[i, j]:.2f}", ha="center", va="center", fontsize=size,
                        color="white" if m[i, j] > 0.6 else "black")
        if pairs:
            for i, j, _ in table.pairs:
                ax.add_patch(_box(i, j))
        for axis, f, z, n in ((ax.yaxis, table.frequency_hz_a, table.damping_ratio_a, na),
                              (ax.xaxis, table.frequency_hz_b, table.damping_ratio_b, nb)):
            ticks = np.arange(n)
            names = [_label(a, b) or str(k) for k, (a, b) in enumerate(zip(f, z, strict=True))]
            if n <= 30:
                axis.set_ticks(ticks, names, fontsize=6)
        where = lambda s: "" if s is None else f" at {s:g} rad/s"  # noqa: E731
        ax.set_ylabel(f"modes a{where(table.speed_a)}")
        ax.set_xlabel(f"modes b{where(table.speed_b)}")
        ax.set_title("modal assurance criterion (MAC)")
        if colorbar:
            ax.figure.colorbar(image, ax=ax, label="MAC")
    return ax


def _box(i, j):
    from matplotlib.patches import Rectangle

    return Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, edgecolor="tab:red", linewidth=1.2)
