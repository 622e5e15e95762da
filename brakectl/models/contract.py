"""The model contract: what every model kind offers an analysis that varies one parameter.

Three kinds of model go into every analysis: the paper's brake (:class:`~brakectl.Params`),
a quadratic speed family (:class:`~brakectl.SpeedFamily`, e.g. a model file) and a
first-order family (:class:`~brakectl.StateFamily`, e.g. a closed loop). Each names its
parameters, gives the value and the SI unit of one, and builds a copy with one changed;
that is all a sweep over a parameter needs (:mod:`brakectl.models.sweep`), so it is written
down once here as a :class:`typing.Protocol`. This module is the room's front door: it
also turns any model into the family every analysis works on (:func:`as_family`) and
gives a parameter's unit (:func:`parameter_unit`), above the model kinds it names.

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

from brakectl.models.brake import brake_family
from brakectl.models.family import SpeedFamily
from brakectl.models.params import Params, field_info
from brakectl.models.state_family import StateFamily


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


@runtime_checkable
class NonlinearModel(Protocol):
    """A model with nonlinear forces: ``M q'' + C(s) q' + K(s) q + f(q, q', s) = 0``.

    ``q = 0`` is the equilibrium, ``f(0, 0, s) = 0`` and ``f`` has no linear part there, so
    that :meth:`linear_family` is the exact linearisation every linear analysis uses
    (:func:`as_family` returns it). The limit-cycle analyses (:mod:`brakectl.nonlinear`) use
    nothing else: they build ``x' = F(x, s)``, ``x = [q; q']``, once from
    :meth:`linear_family` and :meth:`force`. The contract in full, with how a nonsmooth
    model (pad lift-off) joins, is in ``docs/nonlinear.md``. Model kinds: the cubic springs
    of a model file (:class:`~brakectl.models.cubic.NonlinearFamily`).

    Optional: ``dof_units``, the unit of each DOF (e.g. ``("rad", "rad")``), for the axes of
    the bifurcation diagram; without it the DOFs are in "model units".
    """

    smooth: bool
    """``True`` if ``f`` is three times differentiable at ``q = 0`` (the first Lyapunov
    coefficient is then computed from its derivatives)."""

    @property
    def dofs(self) -> tuple[str, ...]:
        """The DOF names (those of :meth:`linear_family`)."""
        ...

    def linear_family(self) -> SpeedFamily:
        """The linearisation at the equilibrium, a :class:`SpeedFamily`."""
        ...

    def force(self, q, v, speed):
        """``f(q, v, speed)`` (n x 1) as a CasADi expression of column vectors ``q``, ``v``
        and a scalar ``speed``, all SX or all MX (or numbers, DM)."""
        ...


def as_family(model):
    """The speed family of ``model``: a :class:`~brakectl.Params` (the paper's brake, via
    :func:`brakectl.brake_family`), or already a :class:`SpeedFamily` or a first-order
    :class:`~brakectl.StateFamily` (e.g. a closed loop, :func:`brakectl.closed_loop`),
    returned unchanged, or the linearisation of a :class:`NonlinearModel` at its
    equilibrium (e.g. a model file with cubic springs).

    Every analysis calls this on its ``model`` argument, so each takes any kind.

    Raises
    ------
    ValueError
        For anything else.

    Examples
    --------
    >>> import brakectl
    >>> from brakectl.models.contract import as_family
    >>> as_family(brakectl.preset("paper")).dofs
    ('q1', 'q2')
    """
    if isinstance(model, SpeedFamily | StateFamily):
        return model
    if isinstance(model, NonlinearModel):
        return model.linear_family()
    if isinstance(model, Params):
        return brake_family(model)
    raise ValueError("expected a model (Params, SpeedFamily, StateFamily or a nonlinear "
                     "model), got "
                     f"{type(model).__name__}")


def parameter_unit(model, name: str) -> str:
    """SI unit of the parameter ``name`` of ``model``: the field's unit for
    :class:`~brakectl.Params`, ``"-"`` for a named factor of a :class:`SpeedFamily`
    (factors are dimensionless multipliers), the recorded unit of a factor of a
    :class:`~brakectl.StateFamily` (a closed loop's ``actuator_lag`` is in s). Unknown names
    raise ``ValueError``."""
    if isinstance(model, StateFamily):
        return model.unit(name)
    if isinstance(model, SpeedFamily | NonlinearModel):
        model.value(name)
        return "-"
    return field_info(model, name)["unit"]
