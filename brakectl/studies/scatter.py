"""Scatter files (TOML): which parameters scatter, how, and the seeded samples.

A scatter file mirrors the parameter file's tables::

    [sampling]
    method = "sobol"            # "random", "lhs" or "sobol" (scipy.stats.qmc), seeded
    n = 1024
    seed = 1
    [scatter.brake]
    mu    = { dist = "uniform", low = 0.25, high = 0.45 }
    k     = { dist = "normal", mean = 6e6, std = 6e5, low = 0.0 }
    alpha = { dist = "uniform", low = "25 deg", high = "35 deg" }
    d     = { dist = "lognormal", median = 5.0, sigma = 0.3 }

``[scatter.<table>]`` scatters the fields of a parameter set (``brake``, ``gear``, ``load``,
``initial``); ``[scatter.factors]`` scatters the named factors of a model file
(:attr:`SpeedFamily.parameters`). Every value the distribution can take must be allowed for
its field: a normal distribution has unbounded support, so a normal for a field with a bound
(a stiffness >= 0, a friction coefficient <= 2) needs truncation bounds ``low`` / ``high``
on that side (it is then truncated there, renormalised); the file is refused otherwise rather
than clipped silently, because clipping would change the distribution the user wrote.

Samples are a pure function of ``(seed, first index, last index)``: sample ``i`` is the same
number whichever batch it is drawn in (Sobol' by fast-forwarding, ``random`` by advancing the
PCG64 stream, ``lhs`` by drawing the whole design and slicing it).

Examples
--------
>>> s = scatter_from_dict({"sampling": {"method": "random", "n": 4, "seed": 1},
...                        "scatter": {"brake": {"mu": {"dist": "uniform", "low": 0.2,
...                                                     "high": 0.4}}}})
>>> s
Scatter(random, n=4, seed=1: mu ~ uniform(low=0.2, high=0.4))
>>> bool(((s.values(0, 4)["mu"] >= 0.2) & (s.values(0, 4)["mu"] <= 0.4)).all())
True
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import warnings
from pathlib import Path

import numpy as np

from brakectl.models.paramfile import parse_angle, read_toml
from brakectl.models.params import field_info, preset

METHODS = ("random", "lhs", "sobol")
"""Sampling designs: independent uniform draws, Latin hypercube, scrambled Sobol'."""

DISTRIBUTIONS = {
    "uniform": ("low", "high"),
    "loguniform": ("low", "high"),
    "normal": ("mean", "std"),
    "lognormal": ("median", "sigma"),
    "triangular": ("low", "mode", "high"),
}
"""Distribution name -> its required keys (``normal`` and ``lognormal`` also take the
optional truncation bounds ``low`` / ``high``)."""

_TRUNCATABLE = ("normal", "lognormal")
_DIMENSIONLESS = ("sigma",)  # never an angle, even for an angle field
_PARAM_TABLES = tuple(preset("paper").tables)
FACTORS = "factors"
"""The scatter table of a model file's named factors."""

_U_EDGE = 2.0**-54
"""Unit samples are kept in ``[edge, 1 - edge]``, so that a normal's ppf stays finite."""


@dataclasses.dataclass(frozen=True)
class Factor:
    """One scattered parameter: its table, name, distribution and the distribution's support.

    Attributes
    ----------
    table : str
        ``brake``, ``gear``, ``load``, ``initial`` or ``factors`` (a model file's factor).
    name : str
    dist : str
        One of :data:`DISTRIBUTIONS`.
    args : tuple of (str, float)
        The distribution's parameters (SI units, angles in rad), truncation bounds included.
    """

    table: str
    name: str
    dist: str
    args: tuple[tuple[str, float], ...]

    @property
    def arg(self) -> dict[str, float]:
        return dict(self.args)

    @property
    def support(self) -> tuple[float, bool, float, bool]:
        """``(lo, lo_open, hi, hi_open)``: the values the distribution can take."""
        a = self.arg
        if self.dist in ("uniform", "loguniform", "triangular"):
            return a["low"], False, a["high"], False
        lo, lo_open = (a["low"], False) if "low" in a else (
            (0.0, True) if self.dist == "lognormal" else (-math.inf, True))
        hi, hi_open = (a["high"], False) if "high" in a else (math.inf, True)
        return lo, lo_open, hi, hi_open

    def ppf(self, u: np.ndarray) -> np.ndarray:
        """Values at the unit samples ``u`` (inverse of the cumulative distribution)."""
        from scipy import special

        a = self.arg
        u = np.clip(np.asarray(u, dtype=float), _U_EDGE, 1 - _U_EDGE)
        if self.dist == "uniform":
            return a["low"] + u * (a["high"] - a["low"])
        if self.dist == "loguniform":
            return a["low"] * (a["high"] / a["low"]) ** u
        if self.dist == "triangular":
            lo, mode, hi = a["low"], a["mode"], a["high"]
            c = (mode - lo) / (hi - lo)
            return np.where(u < c, lo + np.sqrt(u * (hi - lo) * (mode - lo)),
                            hi - np.sqrt((1 - u) * (hi - lo) * (hi - mode)))
        if self.dist == "normal":
            centre, scale, to_z = a["mean"], a["std"], (lambda x: (x - a["mean"]) / a["std"])
        else:  # lognormal: log(x) ~ normal(log median, sigma)
            centre, scale = math.log(a["median"]), a["sigma"]
            to_z = lambda x: (math.log(x) - centre) / scale if x > 0 else -math.inf  # noqa: E731
        p_lo = special.ndtr(to_z(a["low"])) if "low" in a else 0.0
        p_hi = special.ndtr(to_z(a["high"])) if "high" in a else 1.0
        z = special.ndtri(p_lo + u * (p_hi - p_lo))
        x = centre + scale * z
        x = np.exp(x) if self.dist == "lognormal" else x
        lo, _, hi, _ = self.support
        return np.clip(x, lo, hi)  # rounding at a truncation bound, never more than 1 ulp

    def describe(self) -> str:
        return f"{self.name} ~ {self.dist}({', '.join(f'{k}={v:g}' for k, v in self.args)})"


@dataclasses.dataclass(frozen=True)
class Scatter:
    """A sampling design and the scattered parameters (see the module docs for the file).

    Attributes
    ----------
    method : {"random", "lhs", "sobol"}
    n : int
        Number of samples.
    seed : int
    factors : tuple of Factor
    source : str
        The file it was read from (empty when built in code).
    text : str
        The file's text (kept in a study's attributes).
    """

    method: str
    n: int
    seed: int
    factors: tuple[Factor, ...]
    source: str = ""
    text: str = dataclasses.field(default="", repr=False)

    def __repr__(self) -> str:
        parts = "; ".join(f.describe() for f in self.factors)
        return f"Scatter({self.method}, n={self.n}, seed={self.seed}: {parts})"

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.factors)

    def with_n(self, n: int) -> Scatter:
        """The same design with ``n`` samples."""
        return Scatter(self.method, _count(n, "n"), self.seed, self.factors, self.source,
                       self.text)

    def unit(self, start: int, stop: int) -> np.ndarray:
        """Unit-cube samples ``start .. stop - 1``, shape ``(stop - start, d)``."""
        from scipy.stats import qmc

        d = len(self.factors)
        if not 0 <= start <= stop <= self.n:
            raise ValueError(f"samples {start}..{stop} are outside 0..{self.n}")
        if self.method == "random":
            bits = np.random.PCG64(self.seed)
            bits.advance(start * d)  # one 64-bit draw per double: sample i never moves
            return np.random.Generator(bits).random((stop - start, d))
        if self.method == "lhs":
            return qmc.LatinHypercube(d, rng=self.seed).random(self.n)[start:stop]
        sobol = qmc.Sobol(d, scramble=True, rng=self.seed)
        if start:
            sobol.fast_forward(start)
        with warnings.catch_warnings():  # balance needs n = 2^m overall, not per batch
            warnings.filterwarnings("ignore", message=".*balance properties of Sobol")
            return sobol.random(stop - start)

    def values(self, start: int, stop: int) -> dict[str, np.ndarray]:
        """The parameter values of samples ``start .. stop - 1``, by name (SI units)."""
        u = self.unit(start, stop)
        return {f.name: f.ppf(u[:, j]) for j, f in enumerate(self.factors)}

    def check(self, model) -> None:
        """``ValueError`` unless every factor can be set on ``model`` (a Params or a family)."""
        from brakectl.models.params import Params

        tables = {f.table for f in self.factors}
        if isinstance(model, Params):
            if FACTORS in tables:
                raise ValueError(f"{self.source or 'scatter'}: [scatter.factors] scatters the "
                                 "named factors of a model file, but the model is a parameter "
                                 "set; scatter its fields in [scatter.brake], [scatter.gear], ...")
            return
        if tables - {FACTORS}:
            raise ValueError(f"{self.source or 'scatter'}: the model is a model file; scatter "
                             "its named factors in [scatter.factors], not "
                             f"{', '.join(f'[scatter.{t}]' for t in sorted(tables - {FACTORS}))}")
        known = getattr(model, "parameters", None) or {}
        for f in self.factors:
            if f.name not in known:
                raise ValueError(f"{self.source or 'scatter'}: unknown factor {f.name!r} in "
                                 f"[scatter.factors]; the model's factors are: "
                                 f"{', '.join(known) or 'none'}")


def _count(value, what: str, minimum: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < minimum:
        raise ValueError(f"{what} must be a whole number >= {minimum}, got {value!r}")
    return int(value)


def _number(value, what: str, angle: bool) -> float:
    if angle and isinstance(value, str):
        return parse_angle(value, what)
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        unit = " (or an angle like '30 deg')" if angle else ""
        raise ValueError(f"{what} must be a number{unit}, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise ValueError(f"{what} = {value!r} is not finite")
    return x


def _factor(table: str, name: str, spec, where: str) -> Factor:
    if table == FACTORS:
        angle, allowed = False, None
    else:
        params = preset("paper")
        try:
            owner = params.table_of(name)
        except ValueError:
            owner = None
        if owner != table:
            known = ", ".join(f.name for f in dataclasses.fields(params.tables[table]))
            raise ValueError(f"{where}: unknown field {name!r} in [scatter.{table}]; known "
                             f"fields: {known}")
        info = field_info(params, name)
        angle, allowed = info["unit"] == "rad", info
    what = f"{where}: [scatter.{table}] {name}"
    if not isinstance(spec, dict):
        raise ValueError(f"{what} must be a table like {{ dist = \"uniform\", low = 1, high = 2 }}"
                         f", got {spec!r}")
    dist = spec.get("dist")
    if dist not in DISTRIBUTIONS:
        raise ValueError(f"{what}: unknown distribution {dist!r}; use one of "
                         f"{', '.join(DISTRIBUTIONS)}")
    required = DISTRIBUTIONS[dist]
    optional = ("low", "high") if dist in _TRUNCATABLE else ()
    for key in spec:
        if key != "dist" and key not in required + optional:
            raise ValueError(f"{what}: unknown key {key!r} for a {dist} distribution; its keys "
                             f"are {', '.join(required + optional)}")
    missing = [k for k in required if k not in spec]
    if missing:
        raise ValueError(f"{what}: a {dist} distribution needs {', '.join(missing)}")
    args = {k: _number(spec[k], f"{what}.{k}", angle and k not in _DIMENSIONLESS)
            for k in (*required, *optional) if k in spec}
    _check_shape(dist, args, what)
    factor = Factor(table, name, dist, tuple(args.items()))
    if allowed is not None:
        _check_physical(factor, allowed, what)
    return factor


def _check_shape(dist: str, a: dict, what: str) -> None:
    """Bounds in order and scales > 0."""
    for key in ("std", "sigma", "median"):
        if key in a and a[key] <= 0:
            raise ValueError(f"{what}: {key} = {a[key]:g} must be > 0")
    if dist == "loguniform" and a["low"] <= 0:
        raise ValueError(f"{what}: a loguniform distribution needs low > 0, got {a['low']:g}")
    if dist == "triangular" and not a["low"] <= a["mode"] <= a["high"]:
        raise ValueError(f"{what}: a triangular distribution needs low <= mode <= high")
    if "low" in a and "high" in a and not a["low"] < a["high"]:
        raise ValueError(f"{what}: low = {a['low']:g} must be below high = {a['high']:g}")
    if dist == "lognormal" and "high" in a and a["high"] <= 0:
        raise ValueError(f"{what}: a lognormal distribution's high must be > 0")


def _check_physical(factor: Factor, info: dict, what: str) -> None:
    """Every value of the distribution's support lies in the field's allowed range."""
    lo, hi, lo_open, hi_open = info["range"]
    a, a_open, b, b_open = factor.support
    unit = "" if info["unit"] == "-" else f" {info['unit']}"
    below = a < lo or (a == lo and lo_open and not a_open)
    above = b > hi or (b == hi and hi_open and not b_open)
    if not (below or above):
        return
    side, bound = ("low", lo) if below else ("high", hi)
    limit = f"{'>' if lo_open else '>='} {lo:g}" if below else f"{'<' if hi_open else '<='} {hi:g}"
    if factor.dist in _TRUNCATABLE and side not in factor.arg:
        raise ValueError(f"{what}: a {factor.dist} distribution reaches {factor.name} "
                         f"{'<' if below else '>'} {bound:g}{unit}, but {info['doc']} must be "
                         f"{limit}{unit}; give the truncation bound {side} = ...")
    value = a if below else b
    raise ValueError(f"{what}: the distribution reaches {factor.name} = {value:g}{unit}, but "
                     f"{info['doc']} must be {limit}{unit}")


def scatter_from_dict(data: dict, source: str = "scatter") -> Scatter:
    """Build a :class:`Scatter` from a parsed scatter file; errors name the problem."""
    if not isinstance(data, dict):
        raise ValueError(f"{source}: expected a table")
    for key in data:
        if key not in ("sampling", "scatter"):
            raise ValueError(f"{source}: unknown key {key!r}; expected [sampling] and "
                             "[scatter.<table>]")
    sampling = data.get("sampling")
    if not isinstance(sampling, dict):
        raise ValueError(f"{source}: missing table [sampling] (method, n, seed)")
    for key in sampling:
        if key not in ("method", "n", "seed"):
            raise ValueError(f"{source}: unknown key {key!r} in [sampling]; known keys: "
                             "method, n, seed")
    method = sampling.get("method", "sobol")
    if method not in METHODS:
        raise ValueError(f"{source}: [sampling] method = {method!r} is unknown; use one of "
                         f"{', '.join(METHODS)}")
    if "n" not in sampling:
        raise ValueError(f"{source}: [sampling] needs n, the number of samples")
    n = _count(sampling["n"], f"{source}: [sampling] n")
    seed = _count(sampling.get("seed", 0), f"{source}: [sampling] seed", minimum=0)
    tables = data.get("scatter")
    if not isinstance(tables, dict) or not tables:
        raise ValueError(f"{source}: no [scatter.<table>] with a scattered parameter")
    factors = []
    for table, specs in tables.items():
        if table not in (*_PARAM_TABLES, FACTORS):
            raise ValueError(f"{source}: unknown table [scatter.{table}]; use "
                             f"{', '.join(f'[scatter.{t}]' for t in (*_PARAM_TABLES, FACTORS))}")
        if not isinstance(specs, dict):
            raise ValueError(f"{source}: [scatter.{table}] must be a table")
        factors.extend(_factor(table, name, spec, source) for name, spec in specs.items())
    if not factors:
        raise ValueError(f"{source}: no scattered parameter")
    return Scatter(method, n, seed, tuple(factors), source)


def load_scatter(path: str | Path) -> Scatter:
    """Read a TOML scatter file (see the module docs).

    Raises
    ------
    ValueError
        Missing file, invalid TOML, unknown table, field or distribution, a malformed bound,
        or a distribution that reaches non-physical values; the message names the problem.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "s.toml"
    >>> _ = p.write_text('[sampling]\\nn = 8\\n[scatter.brake]\\n'
    ...                  'alpha = { dist = "uniform", low = "25 deg", high = "35 deg" }\\n')
    >>> load_scatter(p).factors[0].arg["high"] == math.radians(35)
    True
    """
    text, data = read_toml(path, "scatter file")
    s = scatter_from_dict(data, str(path))
    return Scatter(s.method, s.n, s.seed, s.factors, s.source, text)
