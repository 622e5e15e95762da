"""What every result object shares: a short description of its model, the sequence
behaviour of a result that is a list of things (crossings, boundary points, modes), and the
one CSV writer (:func:`write_csv`) with its column names (:func:`column`, docs/results.md).

Results are frozen dataclasses with ``.model`` (the :class:`~brakectl.Params` or speed
family that was analysed), ``to_dict()``, ``to_csv(path)`` where tabular (writes, returns
``None``), ``.plot(ax=None)`` and a one-line ``repr`` that never prints arrays or the model.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from numbers import Integral, Real

import numpy as np


def describe_model(model) -> str:
    """A few words for a repr: ``Params(four_contact)``, ``SpeedFamily(n=8)``,
    ``SpeedFamily('disk_brake100', n=100)`` (a family's name when it has one)."""
    kind = getattr(model, "model", None)
    if isinstance(kind, str):
        return f"Params({kind})"
    n = getattr(model, "n", None)
    if n is None:
        return type(model).__name__
    name = getattr(model, "name", None)
    label = f"{name!r}, " if isinstance(name, str) and name else ""
    return f"{type(model).__name__}({label}n={n})"


class ResultSequence(Sequence):
    """``len``, indexing, slicing and iteration over :meth:`_items` (a tuple)."""

    __slots__ = ()

    def _items(self) -> tuple:
        raise NotImplementedError

    def __len__(self) -> int:
        return len(self._items())

    def __getitem__(self, index):
        return self._items()[index]


def count(n: int, word: str, plural: str | None = None) -> str:
    """``"1 point"``, ``"3 points"``: ``n`` and ``word``, plural unless ``n == 1``."""
    return f"{n} {word if n == 1 else plural or word + 's'}"


# --- the one CSV writer --------------------------------------------------------------------

def unit_suffix(unit: str) -> str:
    """A unit as it ends a column name: lower case, ``/`` and spaces as ``_``; ``""`` for a
    dimensionless quantity (``"-"``, ``""``, ``"1"``).

    Examples
    --------
    >>> [unit_suffix(u) for u in ("rad/s", "1/s", "Hz", "N m", "dB", "-")]
    ['rad_s', '1_s', 'hz', 'n_m', 'db', '']
    """
    if unit in ("", "-", "1"):
        return ""
    return "_".join(unit.replace("/", " ").replace("^", "").split()).lower()


def column(quantity: str, unit: str) -> str:
    """A column name ``<quantity>_<unit>`` (docs/results.md): ``column("speed", "rad/s")``
    is ``"speed_rad_s"``, a dimensionless quantity keeps its bare name."""
    suffix = unit_suffix(unit)
    return f"{quantity}_{suffix}" if suffix else quantity


def finite_or_none(x) -> float | None:
    """``float(x)``, or ``None`` (JSON ``null``) for an infinite or NaN value: ``to_dict``
    stays strict JSON."""
    x = float(x)
    return x if math.isfinite(x) else None


def csv_cell(value) -> str:
    """One CSV cell: a float by ``repr`` (the shortest text that reads back to the same
    double), an integer as a whole number, a bool as ``1``/``0``, text as it is; ``None``
    and NaN as an empty cell (missing)."""
    if value is None:
        return ""
    if isinstance(value, str):
        return value
    if isinstance(value, (bool, np.bool_)):
        return "1" if value else "0"
    if isinstance(value, Integral):
        return str(int(value))
    if isinstance(value, Real):
        x = float(value)
        return "" if math.isnan(x) else repr(x)
    raise TypeError(f"a CSV cell must be a number or text, got {type(value).__name__}")


def write_csv(path, header, rows) -> None:
    """Write ``header`` and ``rows`` to ``path``: the one CSV writer of every result's
    ``to_csv`` (and of the command line's ``--csv``): utf-8, ``\\n`` line ends, cells by
    :func:`csv_cell` (floats round-trip bit for bit)."""
    import csv

    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(header)
        w.writerows([csv_cell(v) for v in row] for row in rows)
