"""What every result object shares: a short description of its model, and the sequence
behaviour of a result that is a list of things (crossings, boundary points, modes).

Results are frozen dataclasses with ``.model`` (the :class:`~brakectl.Params` or speed
family that was analysed), ``to_dict()``, ``to_csv(path)`` where tabular (writes, returns
``None``), ``.plot(ax=None)`` and a one-line ``repr`` that never prints arrays or the model.
"""

from __future__ import annotations

from collections.abc import Sequence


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
