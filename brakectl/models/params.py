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
import numbers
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
        if value is None and "ratio" in f.metadata:
            continue  # derived from its damping ratio
        lo, hi, lo_open, hi_open = f.metadata["range"]
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise ValueError(f"{table}.{f.name} must be a number {_allowed(f)}, got {value!r}")
        value = float(value)
        object.__setattr__(obj, f.name, value)
        if not math.isfinite(value):
            raise ValueError(f"{table}.{f.name} = {value!r} is not finite; "
                             f"{f.metadata['doc']} must be {_allowed(f)}")
        below = value <= lo if lo_open else value < lo
        above = value >= hi if hi_open else value > hi
        if below or above:
            raise ValueError(f"{table}.{f.name} = {value!r} is out of range; "
                             f"{f.metadata['doc']} must be {_allowed(f)}")


def _allowed(f: dataclasses.Field) -> str:
    """The allowed range of a field with its unit, e.g. ``>= 0 N/m`` (for messages only)."""
    unit = "" if f.metadata["unit"] == "-" else f.metadata["unit"]
    return f"{_range_text(*f.metadata['range'])} {unit}".rstrip()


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


_CHAARI = "source: Chaari et al. 2012 (Shock and Vibration 19(4)), same research group"


def _derived(unit, doc, ratio, formula):
    """A damping coefficient: ``None`` (derived from the damping ratio ``ratio`` by
    ``formula``) unless the user sets a number, which is then used as it is."""
    return field(
        default=None,
        metadata={
            "unit": unit,
            "doc": doc,
            "range": (0.0, INF, False, False),
            "origin": f"assumption: {formula} from the damping ratio {ratio}, unless set",
            "ratio": ratio,
            "formula": formula,
        },
    )


DERIVED_DAMPING = {"C_y1": "zeta_y1", "C_y2": "zeta_y2", "c_m": "zeta_m"}
"""Damping coefficients derived from a damping ratio unless set, and their ratio fields."""


@dataclass(frozen=True)
class GearParams:
    """Helical gear stage coupled with the brake (paper section 5, Table 3; docs/model.md).

    Field names are the symbols of docs/model.md. The bearing and mesh damping ``C_y1``,
    ``C_y2`` and ``c_m`` are ``None`` by default: they are then derived from the damping
    ratios the spec assumes, ``C_yi = 2 zeta_yi sqrt(k_yi m_bi)`` and ``c_m = 2 zeta_m
    sqrt(k_mean m_eq)`` (:meth:`damping`), so they follow a change of ``k_y1``, ``m_b1``,
    ``k_min``, ... A number set for a coefficient is used as it is (its ratio is then unused).

    Examples
    --------
    >>> g = GearParams()
    >>> round(g.damping("C_y1"), 2), g.C_y1 is None
    (1341.64, True)
    >>> round(GearParams(k_y1=4e8).damping("C_y1"), 2)   # twice sqrt(k_y1): twice C_y1
    2683.28
    >>> GearParams(C_y1=1000.0).damping("C_y1")
    1000.0
    """

    m_b1: float = _f(1.8, "kg", "mass of bearing block 1", 0.0, lo_open=True, origin=_CHAARI)
    m_b2: float = _f(2.5, "kg", "mass of bearing block 2", 0.0, lo_open=True, origin=_CHAARI)
    I_M: float = _f(4.3e-3, "kg m^2", "motor inertia", 0.0, lo_open=True, origin=_CHAARI)
    I_P: float = _f(2.6e-4, "kg m^2", "pinion inertia", 0.0, lo_open=True)
    I_R: float = _f(4.5e-4, "kg m^2", "wheel inertia", 0.0, lo_open=True)
    R_p: float = _f(0.025, "m", "pinion base radius", 0.0, lo_open=True)
    R_r: float = _f(0.055, "m", "wheel base radius", 0.0, lo_open=True)
    Z_p: float = _f(20, "-", "number of pinion teeth", 1.0)
    Z_r: float = _f(40, "-", "number of wheel teeth", 1.0)
    k_y1: float = _f(1e8, "N/m", "stiffness of bearing 1", 0.0, lo_open=True, origin=_CHAARI)
    k_y2: float = _f(1e8, "N/m", "stiffness of bearing 2", 0.0, lo_open=True, origin=_CHAARI)
    zeta_y1: float = _f(0.05, "-", "damping ratio of bearing 1", 0.0,
                        origin="assumption (model spec section 3)")
    zeta_y2: float = _f(0.05, "-", "damping ratio of bearing 2", 0.0,
                        origin="assumption (model spec section 3)")
    C_y1: float | None = _derived("N s/m", "damping of bearing 1", "zeta_y1",
                                  "2 zeta_y1 sqrt(k_y1 m_b1)")
    C_y2: float | None = _derived("N s/m", "damping of bearing 2", "zeta_y2",
                                  "2 zeta_y2 sqrt(k_y2 m_b2)")
    C_p1: float = _f(0.005, "N m s/rad", "torsional bearing damping, motor and pinion", 0.0)
    C_p2: float = _f(0.005, "N m s/rad", "torsional bearing damping, wheel and disc", 0.0)
    k_s1: float = _f(1e5, "N m/rad", "torsional stiffness of shaft 1 (motor-pinion)", 0.0,
                     lo_open=True)
    k_s2: float = _f(1e5, "N m/rad", "torsional stiffness of shaft 2 (wheel-disc)", 0.0,
                     lo_open=True)
    C_s1: float = _f(0.005, "N m s/rad", "torsional damping of shaft 1", 0.0)
    C_s2: float = _f(0.005, "N m s/rad", "torsional damping of shaft 2", 0.0)
    zeta_m: float = _f(0.05, "-", "mesh damping ratio", 0.0,
                       origin="assumption (model spec section 3; the paper's c_m = 0.01 "
                       "has no usable unit)")
    c_m: float | None = _derived("N s/m", "mesh damping", "zeta_m",
                                 "2 zeta_m sqrt(k_mean m_eq), m_eq = 1/(R_p^2/I_P + R_r^2/I_R)")
    beta: float = _f(math.radians(20), "rad", "helix angle", 0.0, math.pi / 2, hi_open=True)
    alpha_g: float = _f(math.radians(20), "rad", "pressure angle", 0.0, math.pi / 2,
                        lo_open=True, hi_open=True)
    epsilon: float = _f(1.6, "-", "contact ratio", 1.0, 2.0)
    k_min: float = _f(1e8, "N/m", "mesh stiffness, one tooth pair in contact", 0.0,
                      lo_open=True,
                      origin="assumption: inside the published range for this gear size")
    k_max: float = _f(2e8, "N/m", "mesh stiffness, two tooth pairs in contact", 0.0,
                      lo_open=True,
                      origin="assumption: inside the published range for this gear size")
    cst: float = _f(0.5, "-", "pad guide factor 1 - l0/z of eq. 31", 0.0,
                    origin="assumption: eq. 31 leaves l0 and z unknown")

    def __post_init__(self):
        _validate(self, "gear")
        for name in ("Z_p", "Z_r"):
            value = getattr(self, name)
            if value != round(value):
                raise ValueError(f"gear.{name} = {value!r} is not a whole number of teeth")
        if self.k_min > self.k_max:
            raise ValueError(
                f"gear.k_min = {self.k_min:g} N/m exceeds gear.k_max = {self.k_max:g} N/m; "
                "one tooth pair cannot be stiffer than two"
            )

    @property
    def k_mean(self) -> float:
        """Mean mesh stiffness ``(epsilon - 1) k_max + (2 - epsilon) k_min`` (N/m)."""
        return (self.epsilon - 1.0) * self.k_max + (2.0 - self.epsilon) * self.k_min

    @property
    def m_eq(self) -> float:
        """Equivalent mesh mass ``1 / (R_p^2 / I_P + R_r^2 / I_R)`` (kg)."""
        return 1.0 / (self.R_p**2 / self.I_P + self.R_r**2 / self.I_R)

    def damping(self, name: str) -> float:
        """The coefficient ``name`` (``"C_y1"``, ``"C_y2"`` or ``"c_m"``) in N s/m: the
        value set, or else derived from its damping ratio."""
        value = getattr(self, name)
        if value is not None:
            return value
        stiffness, mass = {"C_y1": (self.k_y1, self.m_b1), "C_y2": (self.k_y2, self.m_b2),
                           "c_m": (self.k_mean, self.m_eq)}[name]
        return 2.0 * getattr(self, DERIVED_DAMPING[name]) * math.sqrt(stiffness * mass)

    def damping_origin(self, name: str) -> str:
        """Where the coefficient ``name`` comes from: set by the user, or derived (how)."""
        if getattr(self, name) is not None:
            return "set by the user"
        f = next(f for f in dataclasses.fields(self) if f.name == name)
        ratio = DERIVED_DAMPING[name]
        return (f"assumption: derived from the damping ratio {ratio} = "
                f"{getattr(self, ratio):g} as {f.metadata['formula']}")


@dataclass(frozen=True)
class LoadParams:
    """Torques driving the coupled model (docs/model.md; the paper prints none).

    The motor torque ``T_m`` acts on theta_M; the brake drag ``T_L = T_m R_r / R_p`` on q3
    balances it (the sign that keeps the load orthogonal to the rigid-body mode).
    """

    T_m: float = _f(20.0, "N m", "motor torque", origin="assumption (docs/model.md)")

    def __post_init__(self):
        _validate(self, "load")


@dataclass(frozen=True)
class InitialParams:
    """Initial state of a time response beyond the static equilibrium (docs/model.md)."""

    q1: float = _f(1e-5, "rad", "initial disc tilt q1(0) that seeds squeal", -math.pi / 2,
                   math.pi / 2, origin="assumption (docs/model.md)")

    def __post_init__(self):
        _validate(self, "initial")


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
    gear : GearParams
        The helical gear stage of the coupled model.
    load : LoadParams
        Torques driving the coupled model.
    initial : InitialParams
        Initial disc tilt of a time response.
    """

    model: str = "four_contact"
    brake: BrakeParams = field(default_factory=BrakeParams)
    gear: GearParams = field(default_factory=GearParams)
    load: LoadParams = field(default_factory=LoadParams)
    initial: InitialParams = field(default_factory=InitialParams)

    def __post_init__(self):
        if self.model not in MODELS:
            raise ValueError(
                f"model = {self.model!r} is unknown; use one of {', '.join(map(repr, MODELS))}"
            )
        if not isinstance(self.brake, BrakeParams):
            raise ValueError(f"brake must be a BrakeParams, got {type(self.brake).__name__}")
        for name, cls in (("gear", GearParams), ("load", LoadParams),
                          ("initial", InitialParams)):
            if not isinstance(getattr(self, name), cls):
                raise ValueError(
                    f"{name} must be a {cls.__name__}, got {type(getattr(self, name)).__name__}"
                )

    @property
    def tables(self) -> dict[str, Any]:
        """The parameter tables by their name in a parameter file."""
        return {"brake": self.brake, "gear": self.gear, "load": self.load,
                "initial": self.initial}

    def table_of(self, name: str) -> str:
        """The table (``"brake"``, ...) that holds the numeric field ``name``."""
        for table, obj in self.tables.items():
            if name in {f.name for f in dataclasses.fields(obj)}:
                return table
        known = ", ".join(numeric_fields(self))
        raise ValueError(f"unknown parameter {name!r}; numeric parameters are: {known}")

    def value(self, name: str) -> float:
        """The value of the numeric field ``name`` in whichever table holds it (a derived
        damping coefficient: the derived value, see :meth:`GearParams.damping`)."""
        table = self.tables[self.table_of(name)]
        return table.damping(name) if name in DERIVED_DAMPING else getattr(table, name)

    def with_value(self, name: str, value: float) -> Params:
        """A copy with the numeric field ``name`` set to ``value`` (validated)."""
        table = self.table_of(name)
        new_table = dataclasses.replace(self.tables[table], **{name: value})
        return dataclasses.replace(self, **{table: new_table})

    def parameter_names(self) -> tuple[str, ...]:
        """Every numeric field, in table order (the model contract,
        :class:`brakectl.models.contract.Model`)."""
        return tuple(numeric_fields(self))

    def unit(self, name: str) -> str:
        """SI unit of the numeric field ``name`` (``"-"``: dimensionless)."""
        return field_info(self, name)["unit"]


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
