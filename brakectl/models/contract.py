"""The model contract: what every model kind offers an analysis that varies one parameter.

Three kinds of model go into every analysis: the paper's brake (:class:`~brakectl.Params`),
a quadratic speed family (:class:`~brakectl.SpeedFamily`, e.g. a model file) and a
first-order family (:class:`~brakectl.StateFamily`, e.g. a closed loop). Each names its
parameters, gives the value and the SI unit of one, and builds a copy with one changed;
that is all a sweep over a parameter needs (:mod:`brakectl.models.sweep`), so it is written
down once here as a :class:`typing.Protocol`.

Examples
--------
>>> import brakectl
>>> from brakectl.models.contract import Model
>>> p = brakectl.preset("paper")
>>> isinstance(p, Model), p.unit("k"), p.with_value("mu", 0.4).value("mu")
(True, 'N/m', 0.4)
>>> "friction" in brakectl.load_model("disk_brake100").parameter_names()
True
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable


@runtime_checkable
class Model(Protocol):
    """A model whose named parameters an analysis may read and vary.

    ``Params``: every numeric field (``mu``, ``k``, ..., the gear's too); ``SpeedFamily``:
    its named factors (a model file's ``[parameters]``); ``StateFamily``: its recorded
    factors (a closed loop's ``gain``, ``actuator_lag`` and its model's parameters).
    ``isinstance(obj, Model)`` checks that the four methods exist (not their signatures).
    """

    def parameter_names(self) -> tuple[str, ...]:
        """Every parameter ``value`` and ``with_value`` accept, in the model's order."""
        ...

    def value(self, name: str) -> float:
        """The current value of ``name`` (SI units); ``ValueError`` naming the known ones
        for an unknown name."""
        ...

    def with_value(self, name: str, value: float) -> Model:
        """A copy with ``name`` set to ``value``, validated as the model validates its
        input (a value out of the physical range is a one-line ``ValueError``)."""
        ...

    def unit(self, name: str) -> str:
        """SI unit of ``name`` (``"-"``: dimensionless)."""
        ...
