"""The family of a model in one swept parameter: every sweep is a speed sweep of a derived family.

The certified engines work on a family in one real variable ``s`` with Laurent structure,
``A(s) = A0 + A1/s + s A2 + s^2 A3`` (:class:`~brakectl.StateFamily`). Nearly every
parameter a user sweeps at a fixed disc speed enters that way: a named factor of a model
file (affine: ``base + value * term``), a closed loop's gain, the paper's ``mu``, ``k``,
``d``, ``N0``, ... (powers 0..2), ``r`` (powers -1..2), ``I_D1``, ``I_D2`` (through
``M^-1``: powers 0 and -1). :func:`sweep` builds that family in the engine variable

    s = (value + shift) / scale,

``scale > 0`` bringing ``s`` to order one and ``shift`` keeping ``s > 0`` when the range
reaches 0 or below (allowed only when the model has no ``1/value`` term; a Laurent
polynomial in ``value`` with powers 0..2 is one in ``value + c`` too).

How the dependence is known (:attr:`Sweep.dependence`):

* ``"affine"``: a named factor of a :class:`~brakectl.SpeedFamily` that does not scale
  ``M`` -- the terms are the family's own (``family.factors``), exact, and the family in
  ``s`` stays second order (a :class:`SpeedFamily` in ``s``, :attr:`Sweep.exact`: half the
  states of the first-order form, and terms of the factor's own rank);
* ``"polynomial"``: the same for a factor that some terms name twice (enters squared, as
  a brake's friction coefficient does in its stiffness): ``C`` and ``K`` are quadratic in
  the value, their three coefficients built from the family's own terms, exact;
* ``"laurent"``: any other parameter, interpolated at four values and **verified** at
  three more against the model's own ``with_value(...)`` matrices, entry by entry, to
  :data:`FIT_RTOL` of each entry's size over the range; a parameter that fails is refused
  with the reason (e.g. a factor that scales part of ``M``);
* ``"tan half-angle"``: the paper's phase angle ``alpha``, which enters through
  ``cos alpha`` and ``sin alpha``. With ``t = tan(alpha/2)`` both are rational,
  ``((1 - t^2), 2 t) / (1 + t^2)``, so ``(1 + t^2) (lambda^2 M + lambda C + K)`` is a
  polynomial pencil in ``t`` (for ``alpha > pi/2`` in ``t = tan((pi - alpha)/2)``, keeping
  ``t <= 1``). Not Laurent, so it has no :attr:`Sweep.family`; the 2-DOF Hurwitz
  determinant, a polynomial in ``t``, counts its crossings exactly.

For a 2-DOF quadratic model (the paper's brake) :attr:`Sweep.pieces` also holds the
pencil ``w(t) (lambda^2 M(t) + lambda C(t) + K(t))`` as polynomial matrices in ``t``
(``w = t`` with a ``1/value`` term, ``1 + t^2`` for ``alpha``, else 1), for the exact
Hurwitz count of :func:`brakectl.critical_values`.

Examples
--------
>>> import brakectl
>>> from brakectl.models.sweep import sweep
>>> sw = sweep(brakectl.preset("paper"), "mu", (0.0, 1.0), speed=10.0)
>>> sw.dependence, sw.shift, sw.scale, sw.variable_range
('laurent', 1.0, 1.0, (1.0, 2.0))
>>> sw.family.n
4
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from brakectl.models.contract import as_family
from brakectl.models.family import MATRICES, SpeedFamily, check_speed_limits
from brakectl.models.params import Params
from brakectl.models.state_family import StateFamily

FIT_RTOL = 1e-10
"""Largest misfit allowed at the check values, per matrix entry relative to the largest
size of that entry over the fit and check values (an entry that is zero at every value
must fit to zero exactly). The fit from values rounded to double precision reaches about
1e-13 on the paper's brake and the closed loops of the tests."""

FACTOR_MATRICES = ("M", "C0", "K0")
"""The matrices of a speed family that do not depend on the speed."""


def depends_on_speed(model) -> bool:
    """Whether ``model``'s matrices change with the disc speed.

    ``Params``: always (friction damping ``~ 1/speed``, gyroscopic ``~ speed``). A
    :class:`SpeedFamily`: a nonzero matrix (or a named factor's term) other than ``M``,
    ``C0`` and ``K0``. A :class:`StateFamily`: a nonzero ``A1``, ``A2`` or ``A3``.
    """
    if isinstance(model, Params):
        return True
    if isinstance(model, StateFamily):
        return any(np.any(A) for A in model.terms[1:])
    fam = as_family(model)
    d = fam.dense()
    speed_terms = [k for k in MATRICES if k not in FACTOR_MATRICES]
    if any(np.any(getattr(d, k)) for k in speed_terms):
        return True
    return any(k not in FACTOR_MATRICES for terms in fam.factors.values() for k in terms)


@dataclass(frozen=True)
class Piece:
    """A polynomial pencil in the variable ``t`` on ``[t_lo, t_hi]``.

    ``M, C, K``: arrays ``(d + 1, 2, 2)`` of the coefficients (increasing powers of ``t``)
    of ``w(t) M``, ``w(t) C`` and ``w(t) K`` at the sweep's speed, ``w(t) > 0`` on the
    piece; ``value(t)`` maps ``t`` back to the parameter (increasing or decreasing).
    """

    t_lo: float
    t_hi: float
    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    value: Callable[[float], float]


@dataclass(frozen=True, eq=False)
class Sweep:
    """The family of ``model`` in one parameter ``name`` over ``value_range`` at ``speed``.

    Attributes
    ----------
    model : Params, SpeedFamily or StateFamily
    name, unit : str
        The swept parameter and its SI unit.
    value_range : (float, float)
    speed : float or None
        The fixed disc speed (rad/s); ``None`` for a model that does not depend on it.
    shift, scale : float
        Engine variable ``s = (value + shift) / scale``.
    dependence : {"affine", "polynomial", "laurent", "tan half-angle"}
        How the dependence on ``name`` is known (module docstring).
    fit_error : float
        Largest relative misfit at the check values (for ``"affine"`` and ``"polynomial"``:
        of the exact terms against ``with_value`` at both ends, rounding level).
    pieces : tuple of Piece or None
        For a 2-DOF quadratic model: the pencil as polynomial matrices.
    exact : SpeedFamily or None
        For ``"affine"`` and ``"polynomial"``: the model's quadratic family in ``s`` built
        from its own terms (:attr:`family`).
    """

    model: object
    name: str
    unit: str
    value_range: tuple[float, float]
    speed: float | None
    shift: float
    scale: float
    dependence: str
    fit_error: float
    pieces: tuple[Piece, ...] | None
    exact: SpeedFamily | None = None

    def __repr__(self) -> str:
        lo, hi = self.value_range
        at = f" at {self.speed:g} rad/s" if self.speed is not None else ""
        return (f"Sweep({self.name} = {lo:g}..{hi:g} {self.unit}{at}, {self.dependence}, "
                f"s = ({self.name} + {self.shift:g}) / {self.scale:g})")

    def value_of(self, s):
        """The parameter value at engine variable ``s``."""
        return np.asarray(s) * self.scale - self.shift if np.ndim(s) else \
            float(s) * self.scale - self.shift

    def variable_of(self, value):
        """The engine variable ``s`` at parameter ``value``."""
        return (np.asarray(value, dtype=float) + self.shift) / self.scale

    @property
    def variable_range(self) -> tuple[float, float]:
        """``[lo, hi]`` of the engine variable ``s``."""
        return tuple(float(self.variable_of(v)) for v in self.value_range)

    @functools.cached_property
    def family(self) -> SpeedFamily | StateFamily:
        """The engine family in ``s``: for ``"affine"`` and ``"polynomial"`` the quadratic
        :class:`SpeedFamily` ``lambda^2 M + lambda (C0 + s G + s^2 C2) + K0 + s K1 + s^2 K2``
        of the model's own terms (:attr:`exact`), else the first-order ``A(s) = A0 + A1/s + s
        A2 + s^2 A3`` of the fit (``ValueError`` for ``alpha``, which is not Laurent)."""
        if self.exact is not None:
            return self.exact
        if self.dependence == "tan half-angle":
            raise ValueError(f"{self.name} enters through its cosine and sine, not as a "
                             "Laurent polynomial: it has no first-order family in "
                             f"{self.name}; its crossings come from the Hurwitz determinant "
                             "in tan(alpha/2)")
        terms, err = _fit_state(self)
        object.__setattr__(self, "fit_error", max(self.fit_error, err))
        return StateFamily(*terms, states=_states(self.model))

    def state_matrix(self, value: float) -> np.ndarray:
        """The model's own state matrix at ``value`` (by ``with_value``)."""
        return _state_at(self.model, self.name, value, self.speed)


def _states(model) -> tuple[str, ...]:
    if isinstance(model, StateFamily):
        return model.states
    dofs = as_family(model).dofs
    return (*dofs, *(f"{q}_dot" for q in dofs))


def _matrices_at(model, name: str, value: float, speed: float | None):
    """``(M, C, K)`` of a quadratic model at ``value`` (dense; a closed loop with a static
    controller through its quadratic form, ``ClosedLoop.second_order``)."""
    fam = as_family(model.with_value(name, value))
    if isinstance(fam, StateFamily):
        fam = fam.second_order()
    return fam.matrices(1.0 if speed is None else speed)


def _two_dof_quadratic(model) -> bool:
    """The paper's brake, a real 2-DOF speed family, or a closed loop that is one (a complex
    family goes to the complex scan: the Hurwitz count is for real matrices)."""
    if isinstance(model, Params):
        return True
    if isinstance(model, StateFamily):
        model = model.second_order()
    return isinstance(model, SpeedFamily) and model.n == 2 and not model.is_complex


def _state_at(model, name: str, value: float, speed: float | None) -> np.ndarray:
    return as_family(model.with_value(name, value)).state_matrix(
        1.0 if speed is None else speed)


def _nodes(lo: float, hi: float, k: int, geometric: bool) -> np.ndarray:
    """``k`` Chebyshev points of ``[lo, hi]`` (of ``[log lo, log hi]`` when geometric)."""
    x = np.cos((2 * np.arange(k) + 1) * np.pi / (2 * k))[::-1]
    if geometric:
        a, b = math.log(lo), math.log(hi)
        return np.exp(0.5 * (a + b) + 0.5 * (b - a) * x)
    return 0.5 * (lo + hi) + 0.5 * (hi - lo) * x


def fit_powers(evaluate: Callable, nodes, checks, powers) -> tuple[np.ndarray, float]:
    """Coefficients ``X_p`` of ``evaluate(s) = sum_p s^p X_p`` from its values at ``nodes``
    (as many as ``powers``), and the largest relative misfit at ``checks`` (entrywise, see
    :data:`FIT_RTOL`); complex values keep their dtype."""
    nodes, checks = np.asarray(nodes, float), np.asarray(checks, float)
    Y = np.stack([np.asarray(evaluate(s)) for s in nodes])
    V = nodes[:, None] ** np.asarray(powers)[None, :]
    coef = np.linalg.solve(V, Y.reshape(len(nodes), -1)).reshape(Y.shape)
    R = np.stack([np.asarray(evaluate(s)) for s in checks])
    W = checks[:, None] ** np.asarray(powers)[None, :]
    F = np.tensordot(W, coef, axes=(1, 0))
    size = np.maximum(np.abs(Y).max(axis=0), np.abs(R).max(axis=0))
    miss = np.abs(F - R)
    err = np.where(size > 0, miss / np.where(size > 0, size, 1.0), np.where(miss > 0, np.inf, 0))
    # a coefficient below the rounding of the values it was fitted from is zero
    reach = np.abs(coef) * np.max(np.abs(np.concatenate([nodes, checks]))[:, None]
                                  ** np.asarray(powers)[None, :], axis=0
                                  ).reshape((-1,) + (1,) * (Y.ndim - 1))
    coef = np.where(reach <= 1e-14 * size, 0.0, coef)
    return coef, float(err.max())


def _fit_state(sw: Sweep) -> tuple[tuple[np.ndarray, ...], float]:
    """``(A0, A1, A2, A3)`` of the state matrix in ``s`` (powers 0, -1, 1, 2), verified."""
    a, b = sw.variable_range
    powers = (-1, 0, 1, 2) if sw.shift == 0 else (0, 1, 2)
    geometric = sw.shift == 0 and b / a > 10

    def evaluate(s):
        return sw.state_matrix(sw.value_of(float(s)))

    coef, err = fit_powers(evaluate, _nodes(a, b, len(powers), geometric),
                           [a, math.sqrt(a * b) if geometric else 0.5 * (a + b), b], powers)
    _check_fit(sw, err)
    by = dict(zip(powers, coef, strict=True))
    zero = np.zeros_like(coef[0])
    return (by.get(0, zero), by.get(-1, zero), by.get(1, zero), by.get(2, zero)), err


def _misfit(fit: np.ndarray, ref: np.ndarray) -> float:
    """Largest entrywise misfit relative to the largest entry of ``ref``."""
    size = np.abs(ref).max()
    return float(np.abs(fit - ref).max() / size) if size > 0 else float(np.abs(fit).max())


def _check_fit(sw: Sweep, err: float) -> None:
    if err <= FIT_RTOL:
        return
    lo, hi = sw.value_range
    if sw.shift != 0:
        why = (f"it is not a polynomial of degree 2 in {sw.name} over {lo:g}..{hi:g} (a term "
               f"in 1/{sw.name} needs a range above 0; or it enters otherwise)")
    else:
        why = (f"it does not enter as a Laurent polynomial with powers -1..2 in {sw.name} "
               "(as a factor that scales part of M, or an angle, does not)")
    raise ValueError(f"cannot sweep {sw.name}: {why}; misfit {err:.2g} at the check values "
                     f"(allowed {FIT_RTOL:g})")


def _factor_family(model: SpeedFamily, name: str, shift: float, scale: float,
                   speed: float | None) -> tuple[SpeedFamily, str]:
    """The quadratic family in ``s`` of a named factor that does not scale ``M`` and enters
    each term at most squared: exact, from the family's own terms, and still second order.

    At the speed, ``K(v) = K_b + v K_1 + v^2 K_2`` (``K_k`` the terms with ``name`` named
    ``k`` times, times the other factors' values; ``K_b`` the stiffness at ``v = 0``) and
    ``C(v)`` likewise, so with ``v = s scale - shift``

        K(s) = (K_b - shift K_1 + shift^2 K_2) + s scale (K_1 - 2 shift K_2) + s^2 scale^2 K_2,

    a :class:`SpeedFamily` in ``s`` (its ``K0, K1, K2`` and ``C0, G, C2``; ``G`` the damping
    per unit of ``s``, skew or not; ``M`` the model's). Kept second order rather than
    turned into a first-order :class:`StateFamily`: the engines then project only the lower
    block row of the state matrix, solve crossings with the matrix rootfinder, and test for
    rigid-body modes on the stiffness alone; and a factor that enters a few DOFs (a brake's
    friction among hundreds of modes) keeps terms of that rank.
    """
    fam = model.dense()
    S = 1.0 if speed is None else speed
    others = {f: v for f, v in fam.parameters.items() if f != name}
    base = model.with_value(name, 0.0).dense()  # the factor's terms times 0: exact
    parts = []
    for k in (1, 2):
        mats: dict = {}
        for t in fam.terms:
            if t.factors.count(name) == k:
                rest = [f for f in t.factors if f != name]
                X = math.prod(others[f] for f in rest) * t.value
                mats[t.matrix] = X if t.matrix not in mats else mats[t.matrix] + X
        part = SpeedFamily.from_terms({"M": fam.M, **mats}, dofs=fam.dofs)
        parts.append((part.damping(S), part.stiffness(S)) if mats else None)
    quadratic = parts[1] is not None
    zero = (np.zeros_like(base.damping(S)), np.zeros_like(base.stiffness(S)))
    (C1, K1), (C2, K2) = (zero if p is None else p for p in parts)
    Cb, Kb = base.damping(S), base.stiffness(S)
    # A = B + v T1 + v^2 T2 with v = s scale - shift
    coef = [(Xb - shift * X1 + shift**2 * X2, scale * (X1 - 2 * shift * X2), scale**2 * X2)
            for Xb, X1, X2 in ((Cb, C1, C2), (Kb, K1, K2))]
    (C0s, Gs, C2s), (K0s, K1s, K2s) = coef
    swept = SpeedFamily(M=np.array(fam.M), C0=C0s, C1=np.zeros_like(C0s), G=Gs, C2=C2s,
                        K0=K0s, K1=K1s, K2=K2s, dofs=fam.dofs, name=fam.name)
    return swept, ("polynomial" if quadratic else "affine")


def _range(name: str, value_range) -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in value_range)
    except (TypeError, ValueError):
        raise ValueError(f"range of {name} must be two numbers (lo, hi), got {value_range!r}"
                         ) from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ValueError(f"range of {name} must be finite, got {lo:g}..{hi:g}")
    if not lo < hi:
        raise ValueError(f"range of {name} must have lo < hi, got {lo:g}..{hi:g}")
    if not math.isfinite(hi - lo):
        raise ValueError(f"range of {name} is too wide for double precision: {lo:g}..{hi:g}")
    return lo, hi


def check_name(model, name: str) -> str:
    """``name`` if ``model`` has such a parameter that its matrices depend on, else a
    one-line ``ValueError`` (unknown name; a gear parameter of the paper's brake; ``alpha``
    of the two-contact model)."""
    if not isinstance(name, str) or not name:
        raise ValueError(f"the parameter name must be a non-empty string, got {name!r}")
    if isinstance(model, Params):
        from brakectl.models.brake import check_brake_parameter

        check_brake_parameter(model, name)
    else:
        model.value(name)  # unknown name -> ValueError naming the known ones
    return name


def sweep(model, name: str, value_range, speed: float | None = None) -> Sweep:
    """The family of ``model`` in the parameter ``name`` over ``value_range`` at ``speed``.

    Parameters
    ----------
    model : Params, SpeedFamily or StateFamily
    name : str
        A field of ``Params`` (``"mu"``, ``"k"``, ``"alpha"``, ...), a named factor, or a
        closed loop's ``gain``, ``actuator_lag`` or model parameter. (The speed itself is
        swept by :func:`brakectl.critical_speeds`.)
    value_range : (float, float)
        ``lo < hi`` in the unit of ``name``; both ends must be valid values of the model.
    speed : float, optional
        Disc speed (rad/s); required when the model depends on it, ignored (``None``)
        when not.

    Raises
    ------
    ValueError
        Unknown name, bad range (a value the model refuses, or a range reaching 0 for a
        parameter with a ``1/value`` term), missing speed, or a parameter that does not
        enter as a Laurent polynomial (except ``alpha`` of the paper's brake).
    """
    name = check_name(model, name)
    lo, hi = _range(name, value_range)
    if depends_on_speed(model):
        if speed is None:
            raise ValueError(f"the model depends on the disc speed: give the speed (rad/s) at "
                             f"which {name} is swept")
        speed = float(check_speed_limits(speed))
    else:
        speed = None
    for v in (lo, hi):  # the model's own validation: a one-line ValueError
        with np.errstate(over="ignore", invalid="ignore"):  # an overflow: said below
            try:
                model.with_value(name, v)
            except ValueError as exc:
                if "non-finite" not in str(exc):
                    raise
                raise ValueError(f"range of {name} too wide: at {name} = {v:g} the model's "
                                 f"matrices overflow ({exc})") from None
    unit = model.unit(name)
    quadratic = _two_dof_quadratic(model)
    brake = model if isinstance(model, Params) else getattr(model, "model", None)
    if name == "alpha" and isinstance(brake, Params) and quadratic:  # the brake or its loop
        if brake.model == "two_contact":
            raise ValueError("alpha is unused by the two_contact model")
        pieces, err = _alpha_pieces(model, lo, hi, speed)
        return Sweep(model, name, unit, (lo, hi), speed, 0.0, 1.0, "tan half-angle", err,
                     pieces)
    if lo > 0:
        shift, scale = 0.0, hi
    else:
        scale = hi - lo
        shift = scale - lo
    exact = None
    dependence = "laurent"
    if (isinstance(model, SpeedFamily) and name in model.factors
            and "M" not in model.factors[name] and not quadratic
            and all(t.factors.count(name) <= 2 for t in model.terms)):  # named once or twice
        exact, dependence = _factor_family(model, name, shift, scale, speed)
    sw = Sweep(model, name, unit, (lo, hi), speed, shift, scale, dependence, 0.0, None, exact)
    if exact is not None:  # the factor's own terms, checked against with_value at both ends:
        # M, C and K each against its own largest entry (the state matrix's largest entry is
        # a stiffness, ~omega^2, so a damping term lost would pass: REVIEW19b #2)
        err = max(_misfit(a, np.asarray(b))
                  for v in (lo, hi)
                  for a, b in zip(sw.family.matrices(float(sw.variable_of(v))),
                                  _matrices_at(model, name, v, speed), strict=True))
        object.__setattr__(sw, "fit_error", err)
        _check_fit(sw, err)
    if not quadratic:
        sw.family  # noqa: B018  (the fit and its verification, now: a refusal is early)
        return sw
    pieces, err = _laurent_pieces(sw)
    object.__setattr__(sw, "pieces", pieces)
    object.__setattr__(sw, "fit_error", err)
    return sw


def _pencil_fit(evaluate, t_lo: float, t_hi: float, powers, geometric: bool):
    """Polynomial matrices ``(M, C, K)`` (each ``(d + 1, 2, 2)``) of ``evaluate(t)``."""
    nodes = _nodes(t_lo, t_hi, len(powers), geometric)
    mid = math.sqrt(t_lo * t_hi) if geometric else 0.5 * (t_lo + t_hi)
    coef, err = fit_powers(lambda t: np.stack(evaluate(t)), nodes, [t_lo, mid, t_hi], powers)
    d = max(powers)
    out = np.zeros((d + 1, 3, 2, 2))
    for p, c in zip(powers, coef, strict=True):
        out[p] = c
    return out[:, 0], out[:, 1], out[:, 2], err


def _laurent_pieces(sw: Sweep) -> tuple[tuple[Piece, ...], float]:
    """The 2-DOF pencil in ``t = s``: ``t (M, C, K)`` as cubics when ``s`` may carry a
    ``1/s`` term (``shift = 0``), else ``(M, C, K)`` as quadratics."""
    a, b = sw.variable_range
    inverse = sw.shift == 0

    def evaluate(t):
        mats = _matrices_at(sw.model, sw.name, sw.value_of(float(t)), sw.speed)
        return [t * X for X in mats] if inverse else list(mats)

    powers = (0, 1, 2, 3) if inverse else (0, 1, 2)
    M, C, K, err = _pencil_fit(evaluate, a, b, powers, inverse and b / a > 10)
    _check_fit(sw, err)
    return (Piece(a, b, M, C, K, sw.value_of),), err


def _alpha_pieces(model, lo: float, hi: float, speed):
    """``(1 + t^2) (M, C, K)`` as quadratics in ``t = tan(alpha/2)`` on ``alpha <= pi/2``
    and in ``t = tan((pi - alpha)/2)`` above, so that ``t`` stays in ``[0, 1]``."""
    pieces, err = [], 0.0
    half = math.pi / 2
    for a, b, low in ((lo, min(hi, half), True), (max(lo, half), hi, False)):
        if not a < b:
            continue

        def to_alpha(t, low=low):
            return 2 * math.atan(t) if low else math.pi - 2 * math.atan(t)

        def evaluate(t, to_alpha=to_alpha):
            mats = _matrices_at(model, "alpha", to_alpha(float(t)), speed)
            return [(1 + t * t) * X for X in mats]

        t_a, t_b = (math.tan(x / 2) if low else math.tan((math.pi - x) / 2) for x in (a, b))
        t_lo, t_hi = min(t_a, t_b), max(t_a, t_b)
        M, C, K, e = _pencil_fit(evaluate, t_lo, t_hi, (0, 1, 2), False)
        if e > FIT_RTOL:
            raise ValueError(f"cannot sweep alpha: (1 + t^2) times the brake's matrices is "
                             f"not quadratic in t = tan(alpha/2) (misfit {e:.2g})")
        pieces.append(Piece(t_lo, t_hi, M, C, K, to_alpha))
        err = max(err, e)
    return tuple(pieces), err
