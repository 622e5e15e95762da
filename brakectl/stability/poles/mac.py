"""The modal assurance criterion (MAC) between two sets of mode shapes.

``MAC_ij = |a_i^H b_j|^2 / ((a_i^H a_i)(b_j^H b_j))`` compares shape ``a_i`` of one set
with shape ``b_j`` of the other: 1 for the same shape up to a complex factor (any scale and
phase), 0 for orthogonal shapes (Allemang & Brown, "A correlation coefficient for modal
vector analysis", 1982). A table of it between the modes of two speeds (or two friction
values, or a model and a test) shows which mode became which; its best one-to-one matching
is :attr:`MacTable.pairs`.

Examples
--------
>>> import brakectl
>>> model = brakectl.preset("paper")
>>> t = brakectl.mac(brakectl.modes(model, 5.0), brakectl.modes(model, 6.0))
>>> t.matrix.shape, [(i, j) for i, j, _ in t.pairs]
((2, 2), [(0, 0), (1, 1)])
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from brakectl.results import write_csv


def mac_matrix(a, b) -> np.ndarray:
    """``MAC_ij`` of the columns ``a[:, i]`` and ``b[:, j]`` (a 1-D array is one shape).

    Raises
    ------
    ValueError
        For shapes of different lengths, an empty set, a non-finite entry or a zero shape.
    """
    a, b = _columns(a, "first"), _columns(b, "second")
    if a.shape[0] != b.shape[0]:
        raise ValueError(f"mode shapes of different lengths: {a.shape[0]} and {b.shape[0]} "
                         "entries (compare shapes of the same model's coordinates)")
    cross = np.abs(a.conj().T @ b) ** 2
    na = np.einsum("ij,ij->j", a.conj(), a).real
    nb = np.einsum("ij,ij->j", b.conj(), b).real
    return np.clip(cross / np.outer(na, nb), 0.0, 1.0)


def _columns(x, which: str) -> np.ndarray:
    x = np.asarray(x)
    if x.ndim == 1:
        x = x[:, None]
    if x.ndim != 2 or x.size == 0:
        raise ValueError(f"the {which} set of mode shapes must be a non-empty vector or a matrix "
                         f"with one shape per column, not shape {x.shape}")
    if not np.issubdtype(x.dtype, np.number):
        raise ValueError(f"the {which} set of mode shapes is not numeric (dtype {x.dtype})")
    if not np.all(np.isfinite(x)):
        raise ValueError(f"the {which} set of mode shapes has a non-finite entry")
    zero = np.flatnonzero(~np.any(x != 0, axis=0))
    if zero.size:
        raise ValueError(f"shape {int(zero[0])} of the {which} set is zero (no MAC is defined)")
    return x.astype(complex)


@dataclass(frozen=True, eq=False, repr=False)
class MacTable:
    """The MAC between every mode of set ``a`` (rows) and every mode of set ``b`` (columns).

    Attributes
    ----------
    matrix : ndarray, shape (len(a), len(b))
        ``MAC_ij`` in [0, 1].
    frequency_hz_a, frequency_hz_b : ndarray
        Frequencies of the modes (Hz); NaN for shapes given as arrays.
    damping_ratio_a, damping_ratio_b : ndarray
        Damping ratios ``-Re lambda / |lambda|``; NaN for shapes given as arrays (or at
        ``lambda = 0``).
    speed_a, speed_b : float or None
        Disc speeds (rad/s) of :class:`~brakectl.Modes` inputs; ``None`` for arrays.
    model : (model_a, model_b)
        The models of the two sets (each ``None`` for shapes given as an array).
    """

    matrix: np.ndarray
    frequency_hz_a: np.ndarray
    frequency_hz_b: np.ndarray
    damping_ratio_a: np.ndarray
    damping_ratio_b: np.ndarray
    speed_a: float | None = None
    speed_b: float | None = None
    model: tuple = (None, None)
    _pairs: tuple = field(default=None, init=False, repr=False)

    def __repr__(self) -> str:
        return f"MacTable({self.summary})"

    @property
    def pairs(self) -> tuple[tuple[int, int, float], ...]:
        """The one-to-one matching ``(i, j, MAC_ij)`` of largest total MAC
        (``linear_sum_assignment`` on ``1 - MAC``): ``min(len(a), len(b))`` pairs, by ``i``."""
        if self._pairs is None:
            from scipy.optimize import linear_sum_assignment

            rows, cols = linear_sum_assignment(1.0 - self.matrix)
            object.__setattr__(self, "_pairs", tuple(
                (int(i), int(j), float(self.matrix[i, j])) for i, j in zip(rows, cols,
                                                                           strict=True)))
        return self._pairs

    @property
    def summary(self) -> str:
        """One line: sizes, speeds, how many pairs are clearly the same mode (MAC >= 0.9),
        the weakest pair."""
        na, nb = self.matrix.shape
        where = ("" if self.speed_a is None or self.speed_b is None else
                 f" ({self.speed_a:g} vs {self.speed_b:g} rad/s)")
        strong = sum(m >= 0.9 for _, _, m in self.pairs)
        i, j, weakest = min(self.pairs, key=lambda p: p[2])
        return (f"{na} x {nb} modes{where}: {strong} of {len(self.pairs)} pairs with "
                f"MAC >= 0.9, weakest pair {weakest:.3f} (a{i} - b{j})")

    def to_dict(self) -> dict:
        """JSON-ready: ``{"speed_a", "speed_b", "modes_a": [{"frequency_hz",
        "damping_ratio"}], "modes_b": [...], "mac": [[...]], "pairs": [{"a", "b", "mac"}]}``
        (NaN labels as ``null``)."""
        def labels(f, z):
            return [{"frequency_hz": _num(x), "damping_ratio": _num(y)}
                    for x, y in zip(f, z, strict=True)]
        return {"speed_a": self.speed_a, "speed_b": self.speed_b,
                "modes_a": labels(self.frequency_hz_a, self.damping_ratio_a),
                "modes_b": labels(self.frequency_hz_b, self.damping_ratio_b),
                "mac": self.matrix.tolist(),
                "pairs": [{"a": i, "b": j, "mac": m} for i, j, m in self.pairs]}

    def to_csv(self, path: str | Path) -> None:
        """One row per (mode a, mode b): ``mode_a, frequency_a_hz, damping_ratio_a, mode_b,
        frequency_b_hz, damping_ratio_b, mac, paired`` (``paired``: 1 for :attr:`pairs`);
        utf-8, ``\\n`` line ends, empty cells for missing labels."""
        paired = {(i, j) for i, j, _ in self.pairs}
        write_csv(path, ["mode_a", "frequency_a_hz", "damping_ratio_a", "mode_b",
                         "frequency_b_hz", "damping_ratio_b", "mac", "paired"],
                  ([i, self.frequency_hz_a[i], self.damping_ratio_a[i], j,
                    self.frequency_hz_b[j], self.damping_ratio_b[j], self.matrix[i, j],
                    (i, j) in paired] for i, j in np.ndindex(*self.matrix.shape)))

    def plot(self, ax=None, **kwargs):
        """MAC matrix as a heat map; see :func:`brakectl.plot.mac.plot_mac`."""
        from brakectl.plot.mac import plot_mac

        return plot_mac(self, ax=ax, **kwargs)


def _num(x) -> float | None:
    return None if math.isnan(x) else float(x)


def _shapes(modes, which: str):
    """``(shapes as columns, frequencies, damping ratios, speed, model)`` of a
    :class:`Modes` or an array of shapes."""
    from brakectl.stability.poles.modes import Modes

    if isinstance(modes, Modes):
        if not len(modes):
            raise ValueError(f"the {which} set of modes is empty")
        return (np.column_stack([m.shape for m in modes]), modes.frequency_hz,
                modes.damping_ratio, modes.speed, modes.model)
    shapes = _columns(modes, which)
    nan = np.full(shapes.shape[1], math.nan)
    return shapes, nan, nan.copy(), None, None


def mac(modes_a, modes_b) -> MacTable:
    """The MAC table between two sets of modes.

    Parameters
    ----------
    modes_a, modes_b : Modes or array_like
        Results of :func:`brakectl.modes` (the displacement shapes of their modes), or
        arrays with one (complex) mode shape per column, or one of each.

    Returns
    -------
    MacTable
        ``MAC_ij`` between mode ``i`` of ``modes_a`` and mode ``j`` of ``modes_b``.

    Raises
    ------
    ValueError
        For shapes of different lengths, an empty set, a non-finite or a zero shape.
    """
    a, fa, za, sa, ma = _shapes(modes_a, "first")
    b, fb, zb, sb, mb = _shapes(modes_b, "second")
    return MacTable(matrix=mac_matrix(a, b), frequency_hz_a=fa, frequency_hz_b=fb,
                    damping_ratio_a=za, damping_ratio_b=zb, speed_a=sa, speed_b=sb,
                    model=(ma, mb))
