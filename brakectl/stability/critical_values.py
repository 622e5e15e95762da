"""Critical values of any parameter: every crossing of the imaginary axis as one parameter
varies at a fixed disc speed (the critical friction of a brake, a loop gain, a stiffness).

The model is turned into its family in the swept parameter (:func:`brakectl.models.sweep.sweep`:
engine variable ``s = (value + shift) / scale``) and the certified engines of
:func:`brakectl.critical_speeds` run on it:

* a 2-DOF quadratic model (the paper's brake): the Hurwitz determinant of the pencil
  ``w(t) (lambda^2 M(t) + lambda C(t) + K(t))``, a polynomial in ``t``, counts every crossing
  of a pair ``+-i omega`` exactly (its real roots with a sign change and
  ``omega^2 = a1/a3 > 0``), ``det K(t)`` every divergence; each root is polished on the
  eigenvalues and verified on the model's own matrices (``with_value``): an eigenvalue at
  ``i omega`` there, and its real part changing sign across. For ``alpha`` the variable is
  ``t = tan(alpha/2)``;
* any other model: the certified interval scan of the first-order family in ``s``
  (:mod:`brakectl.stability.interval_certificate`), as for the speed;
* ``name="speed"``: :func:`brakectl.critical_speeds` itself.

In every case the net count of the crossings must turn the unstable poles at the range's
lower end into those at its upper end (eigenvalues of the model's own matrices), and in
the Hurwitz case also give the count between consecutive crossings; else nothing is
returned (:class:`~brakectl.stability.certification.CertificationError`).

Examples
--------
>>> import brakectl
>>> cv = brakectl.critical_values(brakectl.preset("paper"), "mu", (0.0, 1.0), speed=7.0)
>>> [(round(c.value, 4), c.direction) for c in cv]   # friction damping stabilises
[(0.39, 'stabilising')]
>>> cv.critical_value, cv.unstable_poles   # unstable at mu = 0 already
(0.0, (2, 0))
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.polynomial import polynomial as P

from brakectl.models.params import Params
from brakectl.models.sweep import Sweep, check_name, depends_on_speed, sweep
from brakectl.results import ResultSequence, count, describe_model
from brakectl.stability.certification import CertificationError

DESTABILISING = "destabilising"
STABILISING = "stabilising"


@dataclass(frozen=True)
class ValueCrossing:
    """An eigenvalue crossing the imaginary axis as the parameter rises.

    Attributes
    ----------
    value : float
        The parameter's value at the crossing (its unit).
    direction : {"destabilising", "stabilising"}
        Into (``destabilising``) or out of the right half-plane as the value rises.
    frequency_hz : float
        ``omega / 2 pi`` of the crossing mode (Hz); 0 for a divergence.
    growth_slope : float
        ``d Re(lambda) / d value`` at the crossing (1/s per unit of the parameter).
    poles : int
        2 for a pair ``+-i omega``, 1 for a real pole through 0.
    """

    value: float
    direction: str
    frequency_hz: float
    growth_slope: float
    poles: int = 0
    name: str = field(default="value", compare=False)
    unit: str = field(default="-", compare=False)

    def __post_init__(self):
        if not self.poles:
            object.__setattr__(self, "poles", 2 if self.frequency_hz > 0 else 1)

    def to_dict(self) -> dict:
        return {"value": self.value, "direction": self.direction,
                "frequency_hz": self.frequency_hz}

    @property
    def summary(self) -> str:
        """``"destabilising at mu = 0.3302 (1741 Hz)"``."""
        how = (f"{self.frequency_hz:.6g} Hz" if self.frequency_hz > 0 else
               "0 Hz: a real pole through the origin")
        return f"{self.direction} at {self.name} = {_fmt(self.value, self.unit)} ({how})"


def _fmt(value: float, unit: str) -> str:
    return f"{value:.10g}" + ("" if unit == "-" else f" {unit}")


def _signed(c: ValueCrossing) -> int:
    return c.poles * (1 if c.direction == DESTABILISING else -1)


@dataclass(frozen=True, eq=False)
class CriticalValues(ResultSequence):
    """Every crossing as ``name`` rises through ``value_range`` (at ``speed``); a sequence.

    Attributes
    ----------
    crossings : tuple of ValueCrossing
        In increasing value.
    name, unit : str
        The swept parameter and its unit.
    value_range : (float, float)
    speed : float or None
        The fixed disc speed (rad/s); ``None`` for a model that does not depend on it (and
        for ``name="speed"``).
    unstable_poles : (int, int)
        Poles with positive real part at the two ends of the range.
    method : {"hurwitz", "scan", "reduced"}
        The engine (``hurwitz``: the 2-DOF Hurwitz determinant in the swept parameter).
    dependence : str
        How the model depends on ``name`` (:class:`brakectl.models.sweep.Sweep`;
        ``"speed"`` for the speed).
    model : Params, SpeedFamily or StateFamily
    note : str or None
        E.g. that a speed was given for a model that does not depend on it.
    """

    crossings: tuple[ValueCrossing, ...]
    name: str
    unit: str
    value_range: tuple[float, float]
    speed: float | None
    unstable_poles: tuple[int, int]
    method: str
    dependence: str
    model: object
    note: str | None = None
    sweep: Sweep | None = field(default=None, repr=False)

    def _items(self) -> tuple:
        return self.crossings

    def __repr__(self) -> str:
        return f"CriticalValues({self.summary}, model={describe_model(self.model)})"

    @property
    def critical_value(self) -> float | None:
        """Lowest value at which the model is unstable in the range: the lower end if it is
        unstable there, else the first destabilising crossing (``None``: stable throughout)."""
        if self.unstable_poles[0] > 0:
            return float(self.value_range[0])
        first = [c.value for c in self.crossings if c.direction == DESTABILISING]
        return first[0] if first else None

    @property
    def lower_end(self) -> str | None:
        """``"unstable at the range's lower end, mu = 0 (2 unstable poles)"``, or ``None``."""
        n = self.unstable_poles[0]
        if not n:
            return None
        return (f"unstable at the range's lower end, {self.name} = "
                f"{_fmt(self.value_range[0], self.unit)} ({count(n, 'unstable pole')})")

    @property
    def summary(self) -> str:
        """One sentence: where the range is swept, then the instability at its lower end,
        then the crossings, or plainly that there is none."""
        lo, hi = self.value_range
        unit = "" if self.unit == "-" else f" {self.unit}"
        at = f" at {self.speed:g} rad/s" if self.speed is not None else ""
        parts = ([self.lower_end] if self.lower_end else []) + [c.summary for c in self.crossings]
        if not self.crossings:
            state = "unstable" if self.unstable_poles[0] else "stable"
            parts.append(f"no crossing in {lo:g}..{hi:g}{unit}: {state} throughout the range")
        text = f"{self.name}{at}: " + "; ".join(parts)
        return text if self.note is None else f"{text} ({self.note})"

    def to_dict(self) -> dict:
        """``{"name", "speed", "value_range", "critical_value", "unstable_poles",
        "crossings": [{"value", "direction", "frequency_hz"}], "summary"}`` (JSON-ready)."""
        return {"name": self.name, "speed": self.speed,
                "value_range": [float(x) for x in self.value_range],
                "critical_value": self.critical_value,
                "unstable_poles": [int(x) for x in self.unstable_poles],
                "crossings": [c.to_dict() for c in self.crossings],
                "summary": self.summary}

    @property
    def csv_header(self) -> tuple[str, ...]:
        unit = "" if self.unit == "-" else "_" + self.unit.replace(" ", "_").replace("/", "_per_")
        return (f"{self.name}{unit}", "direction", "frequency_hz", "growth_slope")

    def to_csv(self, path: str | Path) -> None:
        """One row per crossing under :attr:`csv_header`."""
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(self.csv_header)
            w.writerows([repr(c.value), c.direction, repr(c.frequency_hz), repr(c.growth_slope)]
                        for c in self.crossings)

    def growth_rate(self, values) -> np.ndarray:
        """Largest real part of the poles (1/s) at each of ``values`` (the model's own
        matrices, by ``with_value``)."""
        from brakectl.models.family import as_family

        if self.name == "speed":
            return as_family(self.model).poles(np.asarray(values, float)).real.max(axis=-1)
        S = 1.0 if self.speed is None else self.speed
        return np.array([as_family(self.model.with_value(self.name, float(v))).poles(S)
                         .real.max() for v in np.atleast_1d(values)])

    def plot(self, ax=None, **kwargs):
        """Largest growth rate over the range with the crossings marked."""
        from brakectl.plot.boundaries import plot_critical_values

        return plot_critical_values(self, ax=ax, **kwargs)


def critical_values(model, name: str, value_range, *, speed: float | None = None
                    ) -> CriticalValues:
    """Every crossing of an eigenvalue through the imaginary axis as ``name`` varies.

    Parameters
    ----------
    model : Params, SpeedFamily or StateFamily
        The paper's brake, a model file's family, or a closed loop.
    name : str
        A field of ``Params`` (``"mu"``, ``"k"``, ``"alpha"``, ...), a named factor of a
        model file (``"friction"``), a closed loop's ``gain``, ``actuator_lag`` or model
        parameter, or ``"speed"``.
    value_range : (float, float)
        ``lo < hi`` in the unit of ``name``, both valid values of the model.
    speed : float, optional
        The disc speed (rad/s) at which ``name`` is swept: required when the model depends
        on the speed; ignored, with a note, when it does not; not given for ``"speed"``.

    Returns
    -------
    CriticalValues

    Raises
    ------
    ValueError
        Unknown name, bad range or speed, or a parameter that cannot be swept (the
        message says why).
    CertificationError
        If the crossings cannot be solved and verified.
    """
    if name == "speed":
        return _speed(model, value_range, speed)
    note = None
    if speed is not None and not depends_on_speed(model):
        check_name(model, name)
        note = f"the model does not depend on the speed: speed = {speed:g} rad/s not used"
    with _blas_for(model):
        sw = sweep(model, name, value_range, speed)
        if sw.pieces is not None:
            crossings, ends = _pencil_crossings(sw)
            method = "hurwitz"
        else:
            crossings, ends, method = _scanned(sw)
    return CriticalValues(crossings=tuple(crossings), name=name, unit=sw.unit,
                          value_range=sw.value_range, speed=sw.speed, unstable_poles=ends,
                          method=method, dependence=sw.dependence, model=model, note=note,
                          sweep=sw)


def _blas_for(model):
    """One BLAS thread for a model larger than a few states (its eigen-decompositions and
    solves of size 2n are too small for threads to pay; on a loaded machine OpenBLAS's
    waiting threads made the two end eigenvalue problems of disk_brake100 0.7 s instead of
    0.04 s), nothing for a small one (the limit itself costs a fraction of a millisecond)."""
    import contextlib

    from brakectl.models.family import as_family, one_blas_thread

    if isinstance(model, Params) or as_family(model).n <= 8:
        return contextlib.nullcontext()
    return one_blas_thread()


def _speed(model, value_range, speed) -> CriticalValues:
    from brakectl.stability.critical_speed import critical_speeds

    if speed is not None:
        raise ValueError("name='speed' sweeps the speed itself: leave speed out")
    cs = critical_speeds(model, value_range)
    crossings = tuple(ValueCrossing(c.speed, c.direction, c.frequency_hz, c.growth_slope,
                                    c.poles, "speed", "rad/s") for c in cs.crossings)
    return CriticalValues(crossings=crossings, name="speed", unit="rad/s",
                          value_range=cs.speed_range, speed=None,
                          unstable_poles=cs.unstable_poles, method=cs.method,
                          dependence="speed", model=model)


def _scanned(sw: Sweep):
    """The certified scan of the first-order family in ``s``, mapped back to values.

    As :func:`brakectl.critical_speeds` with ``method="scan"``, except the rigid-body test:
    a vector in the null space of ``A(s)`` at every ``s`` is in that of ``A`` at the middle
    of the range (or an end), so one SVD there (instead of that of the stacked terms,
    :func:`~brakectl.stability.critical_speed.rigid_body_modes`) clears the model when that
    matrix is well away from singular; only otherwise the full test runs.
    """
    from brakectl.stability.critical_speed import (
        RIGID_RTOL,
        certified_result,
        check_no_rigid_body,
        scan_crossings,
    )

    end_counts(sw)  # no pole on the axis at an end (the scan's counts there are its own)
    fam = sw.family
    a, b = sw.variable_range
    where = (f"{sw.name} swept as the variable s = ({sw.name} + {sw.shift:g}) / {sw.scale:g} "
             "(its values shown as rad/s): ")
    # |A(s) v| <= 2 |[A0; A1/a; b A2; b^2 A3] v| on [a, b]: a smallest singular value of
    # A(s) at one s (the middle or an end) above 4 RIGID_RTOL times the stack's Frobenius
    # norm (>= its largest singular value) leaves no vector the full test would count
    stack = math.sqrt(sum(np.linalg.norm(X) ** 2 for X in
                          (fam.A0, fam.A1 / a, b * fam.A2, b * b * fam.A3)))
    cleared = any(np.linalg.svd(fam.state_matrix(x), compute_uv=False)[-1]
                  > 4 * RIGID_RTOL * stack for x in (0.5 * (a + b), b, a))
    if not cleared:
        check_no_rigid_body(fam, a, b, where=where)
    try:
        crossings, ends = scan_crossings(fam, a, b)
        cs = certified_result(fam, crossings, (a, b), "scan", ends=ends)
    except np.linalg.LinAlgError as exc:
        raise CertificationError(f"{where}a linear-algebra step failed ({exc})") from None
    except CertificationError as exc:
        raise CertificationError(f"{where}{exc}") from None
    crossings = [ValueCrossing(float(sw.value_of(c.speed)), c.direction, c.frequency_hz,
                               c.growth_slope / sw.scale, c.poles, sw.name, sw.unit)
                 for c in cs.crossings]
    _check_not_at_ends(sw, crossings)
    return crossings, tuple(int(x) for x in cs.unstable_poles), cs.method


# --- 2-DOF: the Hurwitz determinant in the swept parameter ----------------------------


def _entry(X, i, j):
    return X[:, i, j]


def _char_polys(M, C, K) -> list[np.ndarray]:
    """``[a0, ..., a4]``: coefficients of ``det(lambda^2 M + lambda C + K)`` in ``lambda``,
    each a polynomial in ``t`` (increasing powers) from the polynomial matrices."""
    def cross(X, Y):  # X00 Y11 + Y00 X11 - X01 Y10 - Y01 X10 (= 2 det X for X = Y)
        return P.polysub(P.polyadd(P.polymul(X[:, 0, 0], Y[:, 1, 1]),
                                   P.polymul(Y[:, 0, 0], X[:, 1, 1])),
                         P.polyadd(P.polymul(X[:, 0, 1], Y[:, 1, 0]),
                                   P.polymul(Y[:, 0, 1], X[:, 1, 0])))

    def det(X):
        return P.polysub(P.polymul(X[:, 0, 0], X[:, 1, 1]), P.polymul(X[:, 0, 1], X[:, 1, 0]))

    return [det(K), cross(C, K), P.polyadd(cross(M, K), det(C)), cross(M, C), det(M)]


def _trim(c: np.ndarray, tmax: float) -> np.ndarray:
    """``c`` without leading coefficients below rounding over ``|t| <= tmax``."""
    reach = np.abs(c) * max(tmax, 1e-300) ** np.arange(len(c))
    keep = np.flatnonzero(reach > 1e-13 * reach.max()) if reach.max() > 0 else []
    return c[: keep[-1] + 1] if len(keep) else c[:1] * 0


def _real_roots(c: np.ndarray, a: float, b: float) -> np.ndarray:
    c = _trim(c, max(abs(a), abs(b)))
    if len(c) < 2:
        return np.array([])
    r = P.polyroots(c)
    width = b - a
    r = r[np.abs(r.imag) <= 1e-6 * np.maximum(np.abs(r), width)].real
    return np.sort(r[(r >= a) & (r <= b)])


def _pencil_state(piece, t: float) -> np.ndarray:
    M, C, K = (P.polyval(t, X) for X in (piece.M, piece.C, piece.K))
    n = M.shape[0]
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -np.linalg.solve(M, K)
    A[n:, n:] = -np.linalg.solve(M, C)
    return A


def _nearest(A: np.ndarray, target: complex) -> complex:
    p = np.linalg.eigvals(A)
    return complex(p[np.argmin(np.abs(p - target))])


def _polish(piece, t0: float, omega: float, a: float, b: float) -> tuple[float, float]:
    """``t`` where the eigenvalue of the pencil near ``i omega`` has real part 0 (secant
    from ``t0``, kept in ``[a, b]``), and its ``omega``."""
    def f(t):
        lam = _nearest(_pencil_state(piece, t), 1j * omega)
        return lam.real, abs(lam.imag)

    x0, (f0, w0) = t0, f(t0)
    x1 = t0 + 1e-7 * max(abs(t0), b - a)
    f1, w1 = f(x1)
    best = (abs(f0), x0, w0)
    for _ in range(12):
        if f1 == f0:
            break
        x2 = x1 - f1 * (x1 - x0) / (f1 - f0)
        if not a <= x2 <= b:
            break
        x0, f0, (f1, w1), x1 = x1, f1, f(x2), x2
        omega = w1
        if abs(f1) < best[0]:
            best = (abs(f1), x1, w1)
        if abs(x1 - x0) <= 4e-16 * max(abs(x1), 1e-300):
            break
    return best[1], best[2]


def _bisect(c: np.ndarray, a: float, b: float) -> float:
    """A sign change of the polynomial ``c`` in ``[a, b]`` to ``1e-10`` of the bracket (the
    eigenvalue polish takes it from there)."""
    fa = np.sign(P.polyval(a, c))
    tol = 1e-10 * (b - a)
    for _ in range(200):
        m = 0.5 * (a + b)
        if b - a <= tol or m in (a, b):
            break
        fm = np.sign(P.polyval(m, c))
        if fm == 0:
            return m
        if fm == fa:
            a = m
        else:
            b = m
    return 0.5 * (a + b)


def _unstable(A: np.ndarray) -> int:
    return int(np.sum(np.linalg.eigvals(A).real > 0))


AXIS_RTOL = 1e-16
"""A pole at a range end with ``|Re| <= AXIS_RTOL |A|_F`` is on the imaginary axis up to the
rounding of its computation (about half a unit in the last place of the largest entries):
the unstable count there, which the crossings must account for, would be decided by
rounding. Measured: the undamped pad mode of ``examples/my_brake.toml`` at ``damping = 0``
has ``|Re| = 1.1e-18 |A|_F``; the smallest genuine growth rate at ``d_t = 0`` of 150 random
brake parameter sets (``benchmark_boundary.draw_brake``, speeds 1..1000 rad/s) was
``6e-15 |A|_F``. A pole closer to the axis than rounding but above this shows instead as a
crossing at the range's end, which is refused too (:func:`_check_not_at_ends`)."""


def _check_not_at_ends(sw: Sweep, crossings) -> None:
    """``CertificationError`` for a crossing within ``1e-9`` of the range's width of one of
    its ends: the unstable count at that end would be decided by rounding."""
    lo, hi = sw.value_range
    for c in crossings:
        if min(c.value - lo, hi - c.value) <= 1e-9 * (hi - lo):
            raise CertificationError(
                f"a crossing lies at an end of the range ({sw.name} = {c.value:.10g}, "
                f"{c.frequency_hz:.6g} Hz): the unstable count at that end would be decided "
                "by rounding; start or end the range elsewhere")


def end_counts(sw: Sweep) -> tuple[int, int]:
    """Unstable poles of the model's own matrices at both ends of the range, or a
    ``CertificationError`` where a pole lies on the axis within rounding (e.g. an undamped
    mode at ``damping = 0``)."""
    out = []
    for v in sw.value_range:
        A = sw.state_matrix(v)
        p = np.linalg.eigvals(A)
        tol = AXIS_RTOL * np.linalg.norm(A)
        on = p[np.abs(p.real) <= tol]
        if on.size:
            z = on[np.argmax(np.abs(on.imag))]
            raise CertificationError(
                f"at {sw.name} = {v:g} (an end of the range) a pole lies on the imaginary axis "
                f"within rounding (Re = {z.real:.2g} 1/s at {abs(z.imag) / (2 * math.pi):.6g} "
                "Hz; an undamped mode?): the unstable count there would be decided by rounding;"
                f" start or end the range elsewhere")
        out.append(int(np.sum(p.real > 0)))
    return out[0], out[1]


def _step(sw: Sweep, v: float) -> float:
    lo, hi = sw.value_range
    return min(1e-6 * max(abs(v), hi - lo), 0.5 * (v - lo) if v > lo else math.inf,
               0.5 * (hi - v) if v < hi else math.inf)


def _verified(sw: Sweep, v: float, omega: float, poles: int) -> ValueCrossing:
    """The crossing at ``v``, checked on the model's own matrices: an eigenvalue at
    ``i omega`` (at 0 for a divergence), whose real part changes sign across ``v``."""
    target = 1j * omega
    lam = _nearest(sw.state_matrix(v), target)
    A_scale = max(omega, 1.0)
    if abs(lam - target) > 1e-7 * A_scale:
        raise CertificationError(f"the crossing of {sw.name} near {v:.10g} does not verify: "
                                 f"nearest eigenvalue {lam:.6g}, expected {target:.6g}")
    d = _step(sw, v)
    re = [_nearest(sw.state_matrix(x), lam).real for x in (v - d, v + d)]
    if not re[0] * re[1] < 0:
        raise CertificationError(f"the crossing of {sw.name} near {v:.10g} does not verify: "
                                 "the real part of its eigenvalue does not change sign across it")
    return ValueCrossing(value=v, direction=DESTABILISING if re[1] > 0 else STABILISING,
                         frequency_hz=abs(lam.imag) / (2 * math.pi) if poles == 2 else 0.0,
                         growth_slope=(re[1] - re[0]) / (2 * d), poles=poles, name=sw.name,
                         unit=sw.unit)


def _pencil_crossings(sw: Sweep) -> tuple[list[ValueCrossing], tuple[int, int]]:
    """Every crossing of a 2-DOF pencil sweep by its Hurwitz determinant in ``t``."""
    crossings: list[ValueCrossing] = []
    checks: list[float] = []
    for piece in sw.pieces:
        a, b = piece.t_lo, piece.t_hi
        a0, a1, a2, a3, a4 = _char_polys(piece.M, piece.C, piece.K)
        D3 = P.polysub(P.polymul(P.polymul(a3, a2), a1),
                       P.polyadd(P.polymul(a4, P.polymul(a1, a1)),
                                 P.polymul(a0, P.polymul(a3, a3))))
        if not np.any(_trim(D3, max(abs(a), abs(b)))):
            raise CertificationError(f"the Hurwitz determinant vanishes identically in "
                                     f"{sw.name}: poles stay on the imaginary axis (no damping?)"
                                     ", so no crossing is isolated")
        for c, poles in ((D3, 2), (a0, 1)):
            roots = _real_roots(c, a, b)
            pts = np.concatenate([[a], 0.5 * (roots[1:] + roots[:-1]), [b]])
            signs = np.sign(P.polyval(pts, c))
            for j, r in enumerate(roots):
                w2 = P.polyval(r, a1) / P.polyval(r, a3) if poles == 2 else 0.0
                if poles == 2 and not w2 > 0:
                    continue  # D3 = 0 from a pair of real roots +-a, not +-i omega
                if not signs[j] * signs[j + 1] < 0:
                    checks.append(float(piece.value(r)))  # a touch: checked on eigenvalues
                    continue
                t = _bisect(c, pts[j], pts[j + 1])
                omega = math.sqrt(w2)
                t, omega = _polish(piece, t, omega, pts[j], pts[j + 1]) if poles == 2 else \
                    (t, 0.0)
                crossings.append(_verified(sw, float(piece.value(t)), omega, poles))
    crossings.sort(key=lambda c: c.value)
    crossings = [c for i, c in enumerate(crossings)  # a crossing at the joint of two pieces
                 if not (i and abs(c.value - crossings[i - 1].value)
                         <= 1e-12 * max(abs(c.value), 1.0))]
    lo, hi = sw.value_range
    ends = end_counts(sw)
    _check_not_at_ends(sw, crossings)
    if ends[0] + sum(map(_signed, crossings)) != ends[1]:
        raise CertificationError(
            f"crossings found ({len(crossings)}) do not account for the unstable poles at the "
            f"range ends ({ends[0]} at {sw.name} = {lo:g}, {ends[1]} at {hi:g})")
    values = [c.value for c in crossings]
    checks += [0.5 * (x + y) for x, y in zip(values[:-1], values[1:], strict=True)]
    for v in checks:
        if any(abs(v - x) <= 1e-9 * max(abs(x), hi - lo) for x in values):
            continue
        expected = ends[0] + sum(_signed(c) for c in crossings if c.value < v)
        if _unstable(sw.state_matrix(v)) != expected:
            raise CertificationError(
                f"near {sw.name} = {v:.10g} the eigenvalues show {_unstable(sw.state_matrix(v))}"
                f" unstable poles, the Hurwitz count {expected}: two crossings closer together "
                "than double precision resolves")
    return crossings, ends
