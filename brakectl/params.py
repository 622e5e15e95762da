"""Model parameters: frozen dataclasses in SI units, validated at construction.

Every field carries its unit, its meaning, the range physics allows and where its
value comes from (``paper``, a cited ``source`` or an ``assumption`` of this project)
in the dataclass field metadata. :class:`Params` bundles the subsystems; it is the
object every analysis function takes.

Examples
--------
>>> import brakectl
>>> p = brakectl.preset("paper")
>>> p.brake.k_t
18800000.0
>>> p.with_value("mu", 0.4).brake.mu
0.4
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

MODELS = ("four_contact", "two_contact")
"""Brake model variants: four contact points (two per pad) or one per disc face."""

INF = math.inf


def _f(default, unit, doc, lo=-INF, hi=INF, lo_open=False, hi_open=False, origin="paper"):
    """A float field with its unit, meaning, allowed range and origin in the metadata."""
    return field(
        default=float(default),
        metadata={
            "unit": unit,
            "doc": doc,
            "range": (lo, hi, lo_open, hi_open),
            "origin": origin,
        },
    )


def _range_text(lo, hi, lo_open, hi_open) -> str:
    if hi == INF:
        return f"{'>' if lo_open else '>='} {lo:g}"
    if lo == -INF:
        return f"{'<' if hi_open else '<='} {hi:g}"
    return f"in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"


def _validate(obj: Any, table: str) -> None:
    """Check every float field of a parameter dataclass against its metadata range."""
    for f in dataclasses.fields(obj):
        if "range" not in f.metadata:
            continue
        value = getattr(obj, f.name)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(
                f"{table}.{f.name} must be a number ({f.metadata['unit']}), got {value!r}"
            )
        value = float(value)
        object.__setattr__(obj, f.name, value)
        lo, hi, lo_open, hi_open = f.metadata["range"]
        allowed = _range_text(lo, hi, lo_open, hi_open)
        unit = "" if f.metadata["unit"] == "-" else f.metadata["unit"]
        if not math.isfinite(value):
            raise ValueError(
                f"{table}.{f.name} = {value!r} is not finite; {f.metadata['doc']} "
                f"must be {allowed} {unit}".rstrip()
            )
        below = value <= lo if lo_open else value < lo
        above = value >= hi if hi_open else value > hi
        if below or above:
            raise ValueError(
                f"{table}.{f.name} = {value!r} is out of range; {f.metadata['doc']} "
                f"must be {allowed} {unit}".rstrip()
            )


@dataclass(frozen=True)
class BrakeParams:
    """Wobbling-disc brake of paper Table 1 (SI units; angles in rad).

    The tilt stiffness ``k_t`` is the paper's ``k_r`` and the tilt damping ``d_t`` its
    ``d_r`` / ``d_i``: one parameter each.
    """

    r: float = _f(0.13, "m", "radius of the contact points", 0.0, lo_open=True)
    h: float = _f(0.02, "m", "disc thickness", 0.0, lo_open=True)
    I_D1: float = _f(0.16, "kg m^2", "disc inertia about d1", 0.0, lo_open=True)
    I_D2: float = _f(0.16, "kg m^2", "disc inertia about d2", 0.0, lo_open=True)
    I_D3: float = _f(0.32, "kg m^2", "disc inertia about the spin axis d3", 0.0, lo_open=True)
    k_t: float = _f(1.88e7, "N m/rad", "tilt stiffness", 0.0, lo_open=True)
    d_t: float = _f(0.1, "N m s/rad", "tilt damping", 0.0)
    k: float = _f(6e6, "N/m", "contact stiffness", 0.0)
    d: float = _f(5.0, "N s/m", "contact damping", 0.0)
    N0: float = _f(3000.0, "N", "pad preload", 0.0)
    mu: float = _f(0.3, "-", "friction coefficient", 0.0, 2.0)
    alpha: float = _f(
        math.pi / 6,
        "rad",
        "phase angle between the two contact points of a pad",
        0.0,
        math.pi,
    )

    def __post_init__(self):
        _validate(self, "brake")


@dataclass(frozen=True)
class Params:
    """All parameters of a brakectl model; what every analysis function takes.

    Parameters
    ----------
    model : {"four_contact", "two_contact"}
        Brake variant: two contact points per pad shifted by ``alpha`` (the paper's
        model) or one per disc face (von Wagner et al. 2007; ``alpha`` is unused).
    brake : BrakeParams
        The disc brake.
    """

    model: str = "four_contact"
    brake: BrakeParams = field(default_factory=BrakeParams)

    def __post_init__(self):
        if self.model not in MODELS:
            raise ValueError(
                f"model = {self.model!r} is unknown; use one of {', '.join(map(repr, MODELS))}"
            )
        if not isinstance(self.brake, BrakeParams):
            raise ValueError(f"brake must be a BrakeParams, got {type(self.brake).__name__}")

    @property
    def tables(self) -> dict[str, Any]:
        """The parameter tables by their name in a parameter file."""
        return {"brake": self.brake}

    def table_of(self, name: str) -> str:
        """The table (``"brake"``, ...) that holds the numeric field ``name``."""
        for table, obj in self.tables.items():
            if name in {f.name for f in dataclasses.fields(obj)}:
                return table
        known = ", ".join(numeric_fields(self))
        raise ValueError(f"unknown parameter {name!r}; numeric parameters are: {known}")

    def value(self, name: str) -> float:
        """The value of the numeric field ``name`` in whichever table holds it."""
        return getattr(self.tables[self.table_of(name)], name)

    def with_value(self, name: str, value: float) -> Params:
        """A copy with the numeric field ``name`` set to ``value`` (validated)."""
        table = self.table_of(name)
        new_table = dataclasses.replace(self.tables[table], **{name: value})
        return dataclasses.replace(self, **{table: new_table})


def numeric_fields(params: Params) -> list[str]:
    """Names of every numeric parameter, in table order."""
    return [f.name for obj in params.tables.values() for f in dataclasses.fields(obj)]


def field_info(params: Params, name: str) -> dict[str, Any]:
    """Unit, meaning, allowed range and origin of the numeric field ``name``."""
    obj = params.tables[params.table_of(name)]
    (f,) = [f for f in dataclasses.fields(obj) if f.name == name]
    return dict(f.metadata)


PRESETS = {
    "paper": Params(model="four_contact"),
    "two_contact": Params(model="two_contact"),
}


def preset(name: str) -> Params:
    """A named parameter set: ``"paper"`` (Table 1, four contacts) or ``"two_contact"``.

    Examples
    --------
    >>> preset("two_contact").model
    'two_contact'
    """
    try:
        return PRESETS[name]
    except KeyError:
        raise ValueError(
            f"unknown preset {name!r}; presets are: {', '.join(PRESETS)}"
        ) from None
