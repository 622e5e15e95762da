"""Critical speeds: every crossing of an eigenvalue through the imaginary axis in a range.

Two stages, both certified:

1. **Bracketing.** For a 2-DOF model the Hurwitz determinant ``D3(s)`` is a rational
   function of the speed (:mod:`brakectl.stability.hurwitz`): crossings of a pair ``+-i omega`` are
   exactly the sign changes of the polynomial ``s^6 D3(s)`` with ``a1/a3 > 0``, so its
   real roots give an exact count; where two of them nearly coincide (next to a fold) the
   window is decided in exact rational arithmetic, or refused (:func:`_window_crossings`).
   For larger models and first-order families (closed loops with controller states) the
   certified interval scan of :mod:`brakectl.stability.interval_certificate` proves whole
   speed intervals free of crossings and isolates each crossing in an interval of its own.
2. **Solving.** Each bracket seeds the CasADi Newton problem of :mod:`brakectl.stability.crossing`
   in ``(speed, omega, v)``. A root is returned only after verification: it lies in its
   bracket, ``i omega`` is an eigenvalue of ``A(speed)``, and the real part of that
   eigenvalue changes sign across it (Hurwitz determinant or eigenvalues on both sides).

Examples
--------
>>> import brakectl
>>> cs = brakectl.critical_speeds(brakectl.preset("paper"), speed_range=(0.01, 1e4))
>>> [(round(c.speed, 3), c.direction) for c in cs.crossings]
[(6.658, 'destabilising')]
>>> band = brakectl.critical_speeds(brakectl.preset("paper"), (0.01, 1e4),
...                               frequency_band=(2000, 16000))
>>> band.crossings, band.unstable_poles, band.unstable_outside_band  # enters the band unstable
((), (0, 2), (0, 0))
"""

from __future__ import annotations

import csv
import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import NamedTuple

import numpy as np
import scipy.linalg

from brakectl.models.family import (
    DAMPING,
    SpeedFamily,
    as_family,
    one_blas_thread,
    polynomial_speeds,
)
from brakectl.models.params import Params
from brakectl.models.state_family import StateFamily
from brakectl.results import ResultSequence, count, describe_model
from brakectl.stability.certification import CertificationError
from brakectl.stability.crossing import (
    CrossingSolution,
    eigenvalue_slope,
    is_complex,
    solve_crossing,
)
from brakectl.stability.hurwitz import (
    characteristic_coefficients,
    exact_numerator,
    exact_roots,
    exact_value,
    hurwitz_of,
    near_double_windows,
    polyval,
    real_roots,
    sign_margin,
)
from brakectl.stability.range import DEFAULT_RANGE, check_range

DESTABILISING = "destabilising"
STABILISING = "stabilising"
@dataclass(frozen=True)
class Crossing:
    """An eigenvalue crossing the imaginary axis as the speed increases.

    Attributes
    ----------
    speed : float
        Disc speed of the crossing (rad/s).
    direction : {"destabilising", "stabilising"}
        Whether the eigenvalue moves into (``destabilising``) or out of the right
        half-plane with increasing speed.
    frequency_hz : float
        Frequency of the crossing mode ``omega / 2 pi`` (Hz); 0 for a divergence.
    growth_slope : float
        ``d Re(lambda) / d speed`` at the crossing (1/s per rad/s).
    mode_shape : ndarray, complex
        Right eigenvector ``v`` of the crossing mode (normalised, unit length).
    poles : int
        How many poles cross: 2 for a pair ``+-i omega``, 1 for a real pole through 0 (a
        divergence), 2 (or more) for poles through the origin together, as a pair of an
        isotropic rotor does (frequency 0). Default: from the frequency.
    """

    speed: float
    direction: str
    frequency_hz: float
    growth_slope: float
    mode_shape: np.ndarray = field(default=None, repr=False, compare=False)
    poles: int = 0

    def __post_init__(self):
        if not self.poles:
            object.__setattr__(self, "poles", 2 if self.frequency_hz > 0 else 1)

    def to_dict(self) -> dict:
        return {"speed": self.speed, "direction": self.direction,
                "frequency_hz": self.frequency_hz, "poles": self.poles}

    @property
    def summary(self) -> str:
        """``"destabilising at 6.658 rad/s (1741 Hz)"``; a crossing at 0 Hz says how many
        poles pass through the origin (a divergence, or a pair together)."""
        if self.frequency_hz > 0 and self.poles == 1:  # a complex model's: no mirror image
            how = f"{self.frequency_hz:.6g} Hz, one pole"
        elif self.frequency_hz > 0:
            how = f"{self.frequency_hz:.6g} Hz"
        elif self.poles == 1:
            how = "0 Hz: a real pole through the origin"
        else:
            how = f"0 Hz: {self.poles} poles through the origin together"
        return f"{self.direction} at {self.speed:.10g} rad/s ({how})"


@dataclass(frozen=True, eq=False)
class CriticalSpeeds(ResultSequence):
    """Every crossing in ``speed_range``, in increasing speed; a sequence of them.

    ``len(cs)``, ``cs[0]``, ``for c in cs`` go over the crossings (like python-control's
    response lists); an empty result (no crossing) is falsy.

    Attributes
    ----------
    crossings : tuple of Crossing
    speed_range : (float, float)
    unstable_poles : (int, int)
        Number of poles with positive real part at the two ends of the range.
    method : {"hurwitz", "scan", "reduced"}
        How the crossings were found (``reduced``: on a modal basis checked on the full
        model, :mod:`brakectl.stability.reduced_scan`).
    model : Params, SpeedFamily or StateFamily
        The model that was analysed.
    frequency_band : (float, float) or None
        ``(lo, hi)`` in Hz when only modes in that band are reported: ``crossings`` and
        ``unstable_poles`` then count modes with ``lo <= |Im lambda| / 2 pi <= hi`` only.
    unstable_outside_band : (int, int) or None
        With a band: unstable poles outside it at the two ends of the range.
    reduction : mapping or None
        For ``method="reduced"``: ``cutoff_hz``, ``modes`` (undamped modes below it),
        ``basis`` (size of the final basis, with the full-model mode shapes added),
        ``rounds`` (scans of the reduced model) and ``backward_error`` (largest of the
        crossings on the full model; ``None`` without a crossing).

    Examples
    --------
    >>> import brakectl
    >>> cs = brakectl.critical_speeds(brakectl.preset("paper"))
    >>> len(cs), round(cs[0].speed, 3)
    (1, 6.658)
    >>> cs
    CriticalSpeeds(destabilising at 6.658 rad/s (1 crossing in 0.01..10000 rad/s), \
model=Params(four_contact))
    """

    crossings: tuple[Crossing, ...]
    speed_range: tuple[float, float]
    unstable_poles: tuple[int, int]
    method: str
    model: Params | SpeedFamily | StateFamily
    frequency_band: tuple[float, float] | None = None
    unstable_outside_band: tuple[int, int] | None = None
    reduction: Mapping | None = None

    def _items(self) -> tuple:
        return self.crossings

    def __repr__(self) -> str:
        lo, hi = self.speed_range
        n = len(self.crossings)
        what = [f"{c.direction} at {c.speed:.4g} rad/s" for c in self.crossings[:3]]
        what += ["..."] if n > 3 else []
        found = f"{count(n, 'crossing')} in {lo:g}..{hi:g} rad/s"
        body = (f"{', '.join(what)} ({found})" if n
                else f"{found}: {self.summary.split(': ')[-1]}")
        if self.lower_end:  # said first: it is the critical speed, whatever crosses above
            body = f"{self.lower_end}; {body}"
        return f"CriticalSpeeds({body}, model={describe_model(self.model)})"

    @property
    def speed_independent(self) -> bool:
        """True when the model does not depend on the speed (no matrix multiplying a power
        of it is nonzero): its poles, and so its stability, are the same at every speed."""
        return bool(getattr(as_family(self.model), "speed_independent", False))

    @property
    def lower_end(self) -> str | None:
        """``"unstable at the range's lower end, 0.01 rad/s (2 unstable poles)"`` when the
        model is unstable where the range starts (then that is its critical speed, whatever
        the crossings above), else ``None``. With a band, poles of the band's modes."""
        n = self.unstable_poles[0]
        if not n:
            return None
        where = " in the band" if self.frequency_band is not None else ""
        return (f"unstable at the range's lower end, {self.speed_range[0]:g} rad/s "
                f"({count(n, 'unstable pole')}{where})")

    def growth_rate(self, speeds) -> np.ndarray:
        """Largest real part of the poles (1/s) at each of ``speeds`` (rad/s)."""
        return as_family(self.model).poles(np.asarray(speeds, dtype=float)).real.max(axis=-1)

    CSV_HEADER = ("speed_rad_s", "direction", "frequency_hz", "growth_slope")

    def to_csv(self, path: str | Path) -> None:
        """Write one row per crossing under :attr:`CSV_HEADER`."""
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(self.CSV_HEADER)
            w.writerows([repr(c.speed), c.direction, repr(c.frequency_hz), repr(c.growth_slope)]
                        for c in self.crossings)

    @property
    def critical_speed(self) -> float | None:
        """Lowest speed at which the model loses stability in the range (``None``: never)."""
        if self.unstable_poles[0] > 0:
            return float(self.speed_range[0])
        first = [c.speed for c in self.crossings if c.direction == DESTABILISING]
        return first[0] if first else None

    @property
    def summary(self) -> str:
        """One sentence: instability at the range's lower end first (:attr:`lower_end`),
        then the crossings, or plainly that there is none in range."""
        lo, hi = self.speed_range
        parts = [c.summary for c in self.crossings]
        first = [self.lower_end] if self.lower_end else []
        if self.frequency_band is not None:
            (a, b), (o0, o1) = self.frequency_band, self.unstable_outside_band
            u0, u1 = self.unstable_poles
            found = "; ".join(first + parts) or f"no crossing in {lo:g}..{hi:g} rad/s"
            if first and not parts:
                found += f"; no crossing in {lo:g}..{hi:g} rad/s"
            return (f"band {a:g}..{b:g} Hz: {found}; unstable poles in the band {u0} at "
                    f"{lo:g}, {u1} at {hi:g} rad/s, outside it {o0} and {o1}")
        if not parts and self.speed_independent:
            n = self.unstable_poles[0]
            state = f"unstable at every speed ({count(n, 'unstable pole')})" if n else \
                "stable at every speed"
            return f"the model does not depend on the speed: {state}"
        if not parts:
            state = "unstable" if self.unstable_poles[0] else "stable"
            return "; ".join(first + [f"no crossing in {lo:g}..{hi:g} rad/s: {state} "
                                      "throughout the range"])
        return "; ".join(first + parts)

    def to_dict(self) -> dict:
        """``{"critical_speed": ..., "unstable_poles": [at lo, at hi], "crossings": [...],
        "speed_range": [lo, hi], "summary": ..., "speed_independent": ...}`` (JSON-ready;
        ``critical_speed`` is ``None`` when stable throughout, the range's lower end when
        unstable there; ``speed_independent`` true for a model whose poles do not depend on
        the speed); with a
        band also ``"frequency_band": [lo, hi]`` (Hz) and ``"unstable_outside_band"``
        (``unstable_poles`` then counts the band's modes)."""
        out = {"critical_speed": self.critical_speed,
               "unstable_poles": [int(x) for x in self.unstable_poles],
               "crossings": [c.to_dict() for c in self.crossings],
               "speed_range": [float(x) for x in self.speed_range],
               "summary": self.summary,
               "speed_independent": self.speed_independent}
        if self.frequency_band is not None:
            out["frequency_band"] = [float(x) for x in self.frequency_band]
            out["unstable_outside_band"] = [int(x) for x in self.unstable_outside_band]
        if self.reduction is not None:
            out["reduction"] = dict(self.reduction)
        return out

    def plot(self, ax=None, **kwargs):
        """Largest growth rate over the range with the crossings marked."""
        from brakectl.plot.boundaries import plot_critical_speeds

        return plot_critical_speeds(self, ax=ax, **kwargs)


SKEW_RTOL = 1e-10
"""A damping matrix with ``|X + X^T| <= SKEW_RTOL max |X|`` is skew (gyroscopic): it adds no
damping (the tolerance of :func:`~brakectl.models.family.check_gyroscopic`)."""


def _damps(X) -> bool:
    """True when ``X`` is not skew-symmetric (to :data:`SKEW_RTOL`): it damps."""
    size = abs(X).max() if X.shape[0] else 0.0
    if not size > 0:
        return False
    return bool(abs(X + X.T).max() > SKEW_RTOL * size)


def check_damped(family: SpeedFamily, where: str = "", model=None) -> None:
    """``CertificationError`` for a model without damping: every damping term (``C1``,
    ``C0``, ``G``, ``C2``, at the current factor values) skew-symmetric.

    With a skew (gyroscopic) damping alone the characteristic polynomial is even in
    ``lambda``: the poles are symmetric about the imaginary axis, so the model is at best
    marginally stable, its poles on the axis over whole speed intervals, and no crossing
    is isolated -- a count would be decided by rounding. The advice names what gives this
    model damping: the paper's fields for a ``Params`` ``model``, else the family's named
    factors that scale a non-skew damping term, or its matrices ``C0``, ``C1``.
    """
    if not any(_damps(getattr(family, k)) for k in DAMPING):
        raise CertificationError(
            f"{where}the model has no damping (C0 = C1 = 0, every damping term skew): it is "
            "at best marginally stable, with poles on the imaginary axis over whole speed "
            f"intervals, so no crossing is isolated; {_damping_advice(family, model)}")


RIGID_RTOL = 1e-9
"""A common null vector of the stiffness terms within this (relative to the largest singular
value of the stacked terms, see :func:`check_no_rigid_body`) is a rigid-body mode: entries
written with 9 significant digits (an FE export) leave a true null vector about this far from
exact, and a mode that much stiffer has its pole decided by the data, not by rounding."""


RIGID_DENSE_MAX_DOF = 2000
"""Up to this size :func:`critical_speeds` looks for a rigid-body mode on the full model (a
dense SVD of a 2n x n matrix); above it only the reduced path runs, and it checks its
modal basis, which holds every 0 Hz undamped mode
(:func:`~brakectl.stability.reduced_scan.reduced_scan`)."""


def rigid_body_modes(family: SpeedFamily | StateFamily, lo: float, hi: float) -> int:
    """Number of modes whose pole stays at 0 at every speed of ``[lo, hi]`` (rad/s).

    ``lambda = 0`` is a pole at speed ``s`` iff ``K(s) = Km1/s + K0 + s K1 + s^2 K2`` is
    singular (a first-order family: ``A(s)``). A vector ``v`` (or a left one ``w``) with
    ``K_k v = 0`` for every stiffness term keeps it there at every speed: the dimension of
    the common null space, from the singular values of ``[Km1/lo; K0; hi K1; hi^2 K2]`` (its
    columns for a left null vector) below :data:`RIGID_RTOL` times the largest. Scaling by
    the range's speeds makes the test bound ``|K(s) v|`` over the whole range; a first-order
    family stacks ``A0, A1/lo, hi A2, hi^2 A3``.
    """
    if isinstance(family, StateFamily):
        terms = [family.A0, family.A1 / lo, hi * family.A2, hi**2 * family.A3]
    else:
        d = family.dense()
        terms = [np.asarray(d.K0), hi**2 * np.asarray(d.K2)]
        terms += [c * np.asarray(X) for c, X in ((1 / lo, d.Km1), (hi, d.K1)) if np.any(X)]
    n = terms[0].shape[0]
    out = 0
    for stacked in (np.vstack(terms), np.hstack(terms)):  # right and left null vectors
        sv = np.linalg.svd(stacked, compute_uv=False)
        if not sv[0] > 0:
            return n  # no stiffness at all: every mode is free
        out = max(out, int(np.sum(sv <= RIGID_RTOL * sv[0])))
    return out


def check_no_rigid_body(family: SpeedFamily | StateFamily, lo: float, hi: float,
                        where: str = "") -> None:
    """``CertificationError`` for a model with a rigid-body (free) mode in ``[lo, hi]``.

    Such a mode (:func:`rigid_body_modes`) puts a pole at exactly 0 at every speed, so the
    model is at best marginally stable and any unstable-pole count would be decided by the
    rounding of that pole (``Re ~ +-1e-16``). Refused rather than deflated: see
    ``docs/stability.md`` (Limits).
    """
    r = rigid_body_modes(family, lo, hi)
    if not r:
        return
    if isinstance(family, StateFamily):
        what = "A0..A3 share a null vector"
    else:
        names = ["K0", *(k for k in ("Km1", "K1") if np.any(getattr(family.dense(), k))), "K2"]
        what = f"{', '.join(names[:-1])} and {names[-1]} share a null vector"
    if r > 1:
        what = what.replace("a null vector", f"{r} null vectors")
    raise CertificationError(
        f"{where}the model has {count(r, 'rigid-body mode')} ({what}): a pole stays at 0 at "
        "every speed, so stability is marginal at best; constrain the free DOF or remove the "
        "mode")


def _damping_advice(family: SpeedFamily, model) -> str:
    """How to give an undamped ``model`` (its ``family``) damping, in its own terms."""
    if isinstance(model, Params):
        return "give it damping (d, d_t) or friction (mu and N0 > 0)"
    scaling = []
    for f, terms in family.factors.items():
        damped = [k for k in ("C0", "C1", "G", "C2") if k in terms and _damps(terms[k])]
        if damped:
            scaling.append(f"{f} = {family.parameters[f]:g} (scales {', '.join(damped)})")
    if scaling:
        return (f"its damping comes from the named factor{'s' if len(scaling) > 1 else ''} "
                f"{'; '.join(scaling)}: give {'one' if len(scaling) > 1 else 'it'} a nonzero "
                "value")
    return ("give it a damping matrix C0 or a friction-direction damping C1 (in a model "
            "file: C0 or C1 in [matrices])")


def check_band(band) -> tuple[float, float]:
    """A valid frequency band ``(lo, hi)`` in Hz (``0 <= lo < hi``), or a ``ValueError``."""
    try:
        lo, hi = (float(x) for x in band)
    except (TypeError, ValueError):
        raise ValueError(f"frequency band must be two numbers (lo, hi) in Hz, got {band!r}"
                         ) from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo < hi):
        raise ValueError(f"frequency band must have 0 <= lo < hi (Hz), got {lo:g}..{hi:g}")
    return lo, hi


def restrict_to_band(result: CriticalSpeeds, band, family=None) -> CriticalSpeeds:
    """``result`` with only the crossings and unstable poles of modes in ``band`` (Hz).

    The crossings are those of the whole certified result (nothing is searched again);
    the unstable poles at the range ends (poles of ``family``, default the result's model)
    are split into those in and outside the band.
    """
    lo_hz, hi_hz = check_band(band)
    family = as_family(result.model) if family is None else family
    counts = []
    for s in result.speed_range:
        p = family.poles(s)
        f = np.abs(p.imag) / (2 * math.pi)
        inside = (f >= lo_hz) & (f <= hi_hz)
        counts.append((int(np.sum((p.real > 0) & inside)), int(np.sum((p.real > 0) & ~inside))))
    kept = tuple(c for c in result.crossings if lo_hz <= c.frequency_hz <= hi_hz)
    return CriticalSpeeds(crossings=kept, speed_range=result.speed_range,
                          unstable_poles=(counts[0][0], counts[1][0]), method=result.method,
                          model=result.model, frequency_band=(lo_hz, hi_hz),
                          unstable_outside_band=(counts[0][1], counts[1][1]),
                          reduction=result.reduction)




def _unstable_count(family: SpeedFamily, s: float) -> int:
    return int(np.sum(family.poles(s).real > 0))


def _crossing_from(family: SpeedFamily, sol: CrossingSolution) -> Crossing:
    slope = float(eigenvalue_slope(family, 1j * sol.omega, sol.speed).real)
    return Crossing(speed=sol.speed, direction=DESTABILISING if slope > 0 else STABILISING,
                    frequency_hz=sol.omega / (2 * math.pi), growth_slope=slope,
                    mode_shape=sol.v / np.linalg.norm(sol.v))


def _verify_sides(family, sol: CrossingSolution, bracket, sign_fn) -> bool:
    """The real part of the crossing eigenvalue changes sign across ``sol.speed``.

    ``sign_fn(s)`` is the sign of a certificate function (Hurwitz determinant) or ``None``
    to use the eigenvalue nearest ``i omega`` directly.
    """
    a, b = bracket
    s = sol.speed
    d = min(1e-6 * s, 0.5 * (s - a), 0.5 * (b - s))
    if d <= 0:
        return False
    if sign_fn is not None:
        return sign_fn(s - d) * sign_fn(s + d) < 0
    re = []
    for x in (s - d, s + d):
        p = family.poles(x)
        re.append(p[np.argmin(np.abs(p - 1j * sol.omega))].real)
    return re[0] * re[1] < 0


def _verified(family, sol, bracket, sign_fn) -> bool:
    if sol is None or not bracket[0] <= sol.speed <= bracket[1]:
        return False
    p = family.poles(sol.speed)
    near = np.min(np.abs(p - 1j * sol.omega))
    if near > 1e-7 * max(sol.omega, 1.0):
        return False
    return _verify_sides(family, sol, bracket, sign_fn)


def _solve_in_bracket(family, bracket, guess, omega_of, sign_fn, v0=None) -> Crossing:
    """Newton from ``guess``; on failure bisect the sign certificate and retry."""
    a, b = bracket
    s0 = guess
    for _ in range(8):
        sol = solve_crossing(family, s0, omega_of(s0), v0)
        if _verified(family, sol, bracket, sign_fn):
            return _crossing_from(family, sol)
        # shrink the bracket around the sign change and start again from its middle
        for _ in range(6):
            m = 0.5 * (a + b)
            if sign_fn(a) * sign_fn(m) <= 0:
                b = m
            else:
                a = m
        s0, v0 = 0.5 * (a + b), None
    raise CertificationError(
        f"could not solve and verify the crossing in {bracket[0]:.10g}..{bracket[1]:.10g} rad/s"
    )


# --- 2-DOF: exact brackets from the Hurwitz determinant --------------------------------


class Bracket(NamedTuple):
    """A speed interval ``[lo, hi]`` that holds exactly one crossing of a pair ``+-i omega``.

    ``speed`` and ``omega`` are the starting guesses; ``kind`` is the sign of the Hurwitz
    determinant above the crossing (+1: stable above, -1: unstable above, for one mode).
    """

    lo: float
    hi: float
    speed: float
    omega: float
    kind: int


def hurwitz_brackets(P: np.ndarray, A: np.ndarray, lo: float, hi: float
                     ) -> tuple[list[list[Bracket]], list[list[float]],
                                list[list[tuple[float, float]]]]:
    """Every crossing of a pair ``+-i omega`` in ``[lo, hi]``, bracketed, for ``m`` models.

    ``P`` (m, L) are the coefficients of ``s^6 D3`` and ``A`` (m, 5, 7) those of
    ``s^2 a_k`` (:mod:`brakectl.stability.hurwitz`). Each candidate root of ``P`` gets the bracket
    between the midpoints to its neighbours (or the range ends); it is a crossing iff ``P``
    changes sign across the bracket and ``omega^2 = a1/a3 > 0`` there (else ``D3 = 0``
    comes from a pair of real roots ``+-a``). A double root (touching, no sign change) is
    no crossing — but in floating point it may also be two crossings closer together than
    the polynomial resolves, so those speeds are returned as *touches*, to be checked
    against the eigenvalues (:func:`certified_result`). Where two candidate roots (real or
    a complex pair) lie closer than :data:`~brakectl.stability.hurwitz.NEAR_DOUBLE`, next to
    a fold, double precision cannot decide: those *windows* are returned too, and the
    brackets inside them are not to be trusted (:func:`_window_crossings` decides exactly).

    Returns
    -------
    brackets, touches, windows : list (one per model) of lists of Bracket, of speeds and
        of ``(a, b)`` speed windows
    """
    windows = near_double_windows(P, lo, hi)
    roots = real_roots(P, lo, hi)
    k = max((len(r) for r in roots), default=0)
    if k == 0:
        return [[] for _ in roots], [[] for _ in roots], windows
    cands = np.full((len(roots), k), np.sqrt(lo * hi))  # padding, never used
    for i, r in enumerate(roots):
        cands[i, : len(r)] = r
    pts = np.concatenate([np.full((len(roots), 1), lo), 0.5 * (cands[:, 1:] + cands[:, :-1]),
                          np.full((len(roots), 1), hi)], axis=1)
    for i, r in enumerate(roots):
        pts[i, len(r)] = hi
    signs = np.sign(polyval(P, pts))
    w2 = polyval(A[:, 1], cands) / polyval(A[:, 3], cands)
    crossing = (signs[:, :-1] * signs[:, 1:] < 0) & (w2 > 0)
    brackets = [[Bracket(pts[i, j], pts[i, j + 1], cands[i, j], math.sqrt(w2[i, j]),
                         int(signs[i, j + 1])) for j in range(len(r)) if crossing[i, j]]
                for i, r in enumerate(roots)]
    touches = [[float(cands[i, j]) for j in range(len(r)) if not crossing[i, j] and w2[i, j] > 0]
               for i, r in enumerate(roots)]
    return brackets, touches, windows


def _outside(br: Bracket, windows) -> Bracket | None:
    """``br`` clipped to stay out of every window, or ``None`` if its root lies in one."""
    lo, hi = br.lo, br.hi
    for a, b in windows:
        if a <= br.speed <= b:
            return None
        if br.speed < a:
            hi = min(hi, a)
        else:
            lo = max(lo, b)
    return br._replace(lo=lo, hi=hi)


def _window_crossings(family: SpeedFamily, exact: list, a: float, b: float,
                      omega2) -> list[Crossing]:
    """The crossings in a near-double window ``[a, b]``, decided in exact arithmetic.

    The roots of the exact numerator (:func:`~brakectl.stability.hurwitz.exact_roots`) are
    those of the stored float matrices without rounding. They are the model's only if no
    rounding of the entries (:data:`~brakectl.stability.hurwitz.ENTRY_RTOL`) could add or
    remove a pair: ``|D3|`` must exceed its first-order perturbation bound at the window's
    ends and at every local extremum of ``D3`` inside (the roots of its derivative that
    are not roots of ``D3``). Otherwise a :class:`CertificationError` says so.
    """
    roots = exact_roots(exact, a, b)
    extrema = exact_roots([k * c for k, c in enumerate(exact)][1:], a, b)
    for s in [a, b, *(e.speed for e in extrema)]:
        d3, bound = sign_margin(family, s)
        if not abs(d3) > bound:
            raise CertificationError(
                f"near {s:.10g} rad/s the model is within the rounding of its matrix entries "
                "of a fold (two crossings about to merge or to appear): whether the narrow "
                "unstable window between them exists cannot be decided")

    def sign_exact(s):
        return int(np.sign(exact_value(exact, s)))

    def omega_of(s):
        return math.sqrt(abs(omega2(s)))

    out = []
    speeds = [r.speed for r in roots]
    for j, r in enumerate(roots):
        if not r.sign_change or not omega2(r.speed) > 0:
            continue
        lo_j = 0.5 * (speeds[j - 1] + r.speed) if j else a
        hi_j = 0.5 * (speeds[j + 1] + r.speed) if j + 1 < len(roots) else b
        out.append(_solve_in_bracket(family, (lo_j, hi_j), r.speed, omega_of, sign_exact))
    return out


def _hurwitz_crossings(family: SpeedFamily, lo: float, hi: float
                       ) -> tuple[list[Crossing], list[float]]:
    A = characteristic_coefficients(family)
    P = hurwitz_of(A)

    def sign_p(s):
        return np.sign(polyval(P, s))

    def omega2(s):
        return polyval(A[1], s) / polyval(A[3], s)

    def omega_of(s):
        return math.sqrt(abs(omega2(s)))

    brackets, touches, windows = (x[0] for x in hurwitz_brackets(P[None], A[None], lo, hi))
    divs = divergences(family, lo, hi)
    # where poles pass through the origin together, a1 = a0 = 0 and so D3 = 0 too, with
    # omega^2 = a1/a3 = 0: that root of D3 is theirs, not a pair +-i omega
    at = [c.speed for c in divs if c.poles > 1]
    kept = [br for br in (_outside(br, windows) for br in brackets)
            if br is not None and not _near_any(br.speed, at)]
    out = [_solve_in_bracket(family, (br.lo, br.hi), br.speed, omega_of, sign_p)
           for br in kept]
    if windows:
        exact = exact_numerator(family)
        for a, b in windows:
            out.extend(_window_crossings(family, exact, a, b, omega2))
    out.extend(divs)
    return out, [t for t in touches if not _near_any(t, at)
                 and not any(a <= t <= b for a, b in windows)]


def _near_any(s: float, speeds) -> bool:
    return any(abs(s - x) <= ORIGIN_RTOL * x for x in speeds)


ORIGIN_RTOL = 1e-11
"""Speeds of ``det K(s) = 0`` closer together than this (relative) are one event: as many
poles at the origin at once (a pair through it, e.g. an isotropic rotor at its critical
speed, where ``K(s)`` vanishes on a plane; ``det K`` touches zero, so its sign cannot tell)."""


def divergences(family, lo, hi) -> list[Crossing]:
    """Real eigenvalues through 0: speeds where ``det K(s) = 0``,
    ``K(s) = Km1/s + K0 + s K1 + s^2 K2``.

    ``s K(s) = Km1 + s K0 + s^2 K1 + s^3 K2`` is a matrix polynomial: every such ``s`` is an
    eigenvalue of its companion pencil (:func:`~brakectl.models.family.polynomial_speeds`;
    with ``K2`` alone, ``s^2`` of the pencil ``K0 v = -s^2 K2 v``), so all are found
    at once however close two lie (a grid of ``det K`` signs misses a pair between two
    samples, e.g. a narrow stable window). Each real one in range is kept where ``det K``
    changes sign across it and polished by ``brentq``. ``K`` is constant for every brake.
    Several at one speed (within :data:`ORIGIN_RTOL`, below the scan's
    :data:`~brakectl.stability.interval_certificate.ORIGIN_WINDOW`) are poles through the
    origin together (:func:`_origin_crossing`).

    A first-order family (:class:`StateFamily`) has an eigenvalue at 0 where
    ``det A(s) = 0``: the candidates are :meth:`StateFamily.singular_speeds`.
    """
    if is_complex(family):
        return []  # no mirror image: a pole through 0 is a crossing like any other (scan)
    if isinstance(family, StateFamily):
        cands = family.singular_speeds()

        def det(x):
            return np.linalg.det(family.state_matrix(x))
    else:
        laurent_terms = np.any(family.Km1) or np.any(family.K1)
        if not (laurent_terms or np.any(family.K2)):
            return []
        if laurent_terms:
            cands = polynomial_speeds([family.Km1, family.K0, family.K1, family.K2])
        else:
            t = scipy.linalg.eigvals(family.K0, -family.K2)
            t = t[np.isfinite(t)]
            cands = np.sqrt(np.sort(t.real[(np.abs(t.imag) <= 1e-6 * np.abs(t))
                                           & (t.real > 0)]))

        def det(x):
            return np.linalg.det(family.stiffness(x))
    cands = cands[(cands >= lo) & (cands <= hi)]
    if not cands.size:
        return []
    from scipy.optimize import brentq  # scipy.optimize costs ~0.2 s to import: only here

    groups = np.split(cands, np.flatnonzero(np.diff(cands) > ORIGIN_RTOL * cands[1:]) + 1)
    cands = np.array([g.mean() for g in groups])
    out = []
    for i, s0 in enumerate(cands):
        others = np.abs(np.delete(cands, i) - s0)
        d = min(1e-6 * s0, others.min() / 3 if len(others) else math.inf)
        a, b = max(lo, s0 - d), min(hi, s0 + d)
        if len(groups[i]) > 1:
            out.extend(_origin_crossing(family, float(s0), len(groups[i]), a, b))
            continue
        if not det(a) * det(b) < 0:
            continue  # a touching (double) root or a near-real complex pair: no crossing
        s = brentq(det, a, b, xtol=1e-14, rtol=1e-14)
        slope = float(eigenvalue_slope(family, 0.0, s).real)
        out.append(Crossing(speed=s, direction=DESTABILISING if slope > 0 else STABILISING,
                            frequency_hz=0.0, growth_slope=slope))
    return out


def _origin_crossing(family, s0: float, r: int, a: float, b: float) -> list[Crossing]:
    """The crossing of ``r`` poles at the origin at speed ``s0`` (``[a, b]`` around it holds
    no other zero of ``det K``), or none where as many leave as enter.

    Its direction is the change of the unstable count from ``a`` to ``b`` (a pair of an
    isotropic rotor: +2, both poles at once; the scan or the Hurwitz count then checks it).
    Its slope is first-order perturbation theory of the semisimple eigenvalue 0 of ``A(s0)``:
    the poles leave the origin as ``lambda = (s - s0) mu`` with ``mu`` the eigenvalues of
    ``(W^H Z)^-1 W^H A'(s0) Z``, ``Z`` and ``W`` its right and left null spaces.
    """
    net = _unstable_count(family, b) - _unstable_count(family, a)
    if net == 0:
        return []  # as many poles leave the right half-plane as enter it: a touch
    U, _, Vh = np.linalg.svd(family.state_matrix(s0))
    Z, W = Vh[-r:].conj().T, U[:, -r:]
    mu = np.linalg.eigvals(np.linalg.solve(W.conj().T @ Z,
                                           W.conj().T @ family.state_matrix_derivative(s0) @ Z))
    along = mu.real[np.sign(mu.real) == np.sign(net)]
    slope = float(along.mean()) if along.size else 0.0
    return [Crossing(speed=s0, direction=DESTABILISING if net > 0 else STABILISING,
                     frequency_hz=0.0, growth_slope=slope, poles=abs(net))]


# --- any size: certified interval scan ---------------------------------------------------


def scan_crossings(family: SpeedFamily | StateFamily, lo: float, hi: float
                    ) -> tuple[list[Crossing], tuple[int, int]]:
    """Every crossing in ``[lo, hi]`` by the interval certificate of
    :mod:`brakectl.stability.interval_certificate`, and the unstable counts at the ends.

    The scan runs with one BLAS thread: its matrices (2n = 200 for a 100-DOF model) are too
    small for threads to pay, and on a loaded machine OpenBLAS's waiting threads made the
    ``disk_brake100`` scan 48 s instead of 0.9 s (2 cores, load 10).
    """
    from brakectl.stability.interval_certificate import certified_scan

    with one_blas_thread():
        divs = divergences(family, lo, hi)
        scan = certified_scan(family, lo, hi, [c.speed for c in divs],
                              [_signed(c) for c in divs],
                              solve=lambda s0, w0, v0: solve_crossing(family, s0, w0, v0))
    poles = 1 if is_complex(family) else 0  # no mirror image: one pole crosses
    return [_from_solved(c, poles) for c in scan.crossings] + divs, scan.ends


def _from_solved(c, poles: int = 0) -> Crossing:
    """A :class:`Crossing` from a solved one with ``speed``, ``omega`` (rad/s), slope
    ``d Re lambda / ds`` and mode shape ``v`` (a scan's or the reduced path's); ``poles``
    as :class:`Crossing` (default: from the frequency)."""
    return Crossing(speed=c.speed, direction=DESTABILISING if c.slope > 0 else STABILISING,
                    frequency_hz=abs(c.omega) / (2 * math.pi), growth_slope=c.slope,
                    mode_shape=c.v / np.linalg.norm(c.v), poles=poles)


def critical_speeds(model: Params | SpeedFamily | StateFamily, speed_range=DEFAULT_RANGE, *,
                    method: str = "auto", frequency_band=None,
                    cutoff_hz: float | None = None) -> CriticalSpeeds:
    """Every crossing of an eigenvalue through the imaginary axis in ``speed_range``.

    Parameters
    ----------
    model : Params, SpeedFamily or StateFamily
        The brake parameters, or any speed family (e.g. a finite-element-reduced brake),
        or a first-order family such as a closed loop (:func:`brakectl.closed_loop`).
    speed_range : (float, float)
        ``(lo, hi)`` in rad/s, ``0 < lo < hi``.
    method : {"auto", "hurwitz", "scan", "reduced"}
        ``auto`` uses the exact Hurwitz count for 2-DOF quadratic models; for a quadratic
        model of more than :data:`REDUCE_ABOVE_DOF` DOFs with a band or a cutoff, the
        reduced path; the certified interval scan
        (:mod:`brakectl.stability.interval_certificate`) else. A first-order family is
        scanned unless it is a closed loop with a static controller
        (``ClosedLoop.second_order()``), which is quadratic again (also for ``reduced``,
        which needs a quadratic model). ``reduced`` analyses the
        model on its undamped modes below ``cutoff_hz``, with every crossing repaired and
        checked on the full model (:mod:`brakectl.stability.reduced_scan`; what it proves
        and assumes is in ``docs/stability.md``).
    frequency_band : (float, float), optional
        ``(lo, hi)`` in Hz: report crossings and unstable poles of modes in this band only
        (squeal practice: the audible band); the result also says how many unstable poles
        lie outside it at the range ends. Every crossing is still certified.
    cutoff_hz : float, optional
        Highest undamped mode (Hz) of the reduced path's modal basis; default twice the
        band's upper end. Not used by ``method="auto"`` for a model of at most
        :data:`REDUCE_ABOVE_DOF` DOF or a first-order family (scanned whole, exactly; the
        CLI says so on stderr); ``method="reduced"`` uses it whatever the size.

    Returns
    -------
    CriticalSpeeds
        Each crossing with speed, direction and frequency; ``summary`` says plainly
        when there is none in range.

    Raises
    ------
    ValueError
        For an invalid range or model.
    CertificationError
        If a crossing cannot be solved and verified.
    """
    family = as_family(model)
    lo, hi = check_range(speed_range)
    if method in ("auto", "reduced") and isinstance(family, StateFamily):
        family = family.second_order() or family  # static feedback: quadratic again
    if frequency_band is not None:
        check_band(frequency_band)
    if cutoff_hz is not None:  # checked whatever the method: a bad value is never ignored
        from brakectl.models.reduction import check_cutoff

        cutoff_hz = check_cutoff(cutoff_hz)
    elif frequency_band is not None:
        cutoff_hz = 2 * float(frequency_band[1])
    if is_complex(family) and method in ("hurwitz", "reduced"):
        raise ValueError(f"method={method!r} needs real matrices; a model with complex ones "
                         "(hysteretic damping) is certified by method='scan'")
    if method == "auto":
        quadratic = isinstance(family, SpeedFamily)
        if is_complex(family):
            method = "scan"
        elif quadratic and family.n == 2:
            method = "hurwitz"
        elif quadratic and family.n > REDUCE_ABOVE_DOF and cutoff_hz is not None:
            method = "reduced"
        else:
            method = "scan"
    if method not in ("hurwitz", "scan", "reduced"):
        raise ValueError(f"method must be 'auto', 'hurwitz', 'scan' or 'reduced', got "
                         f"{method!r}")
    if family.n <= RIGID_DENSE_MAX_DOF:  # larger: the reduced path checks its modal basis
        check_no_rigid_body(family, lo, hi)  # every path: a pole pinned at 0 decides no count
    if method == "reduced":
        return _reduced_result(model, family, lo, hi, cutoff_hz, frequency_band)
    family = family.dense()  # the scan and the solver are dense algorithms
    if isinstance(family, SpeedFamily) and not family.is_complex:  # complex: not mirrored
        check_damped(family, model=model)  # a first-order family has no C0, C1: its scan decides
    if method == "hurwitz" and isinstance(family, StateFamily):
        raise ValueError("the Hurwitz count needs a 2-DOF quadratic model; use method='scan' "
                         "for a first-order family")
    checkpoints: list[float] = []
    ends = None
    try:
        if method == "hurwitz":
            crossings, checkpoints = _hurwitz_crossings(family, lo, hi)
        else:
            crossings, ends = scan_crossings(family, lo, hi)
    except np.linalg.LinAlgError as exc:  # e.g. an SVD of a non-finite Newton iterate
        raise CertificationError(f"a linear-algebra step failed ({exc}) in {lo:g}..{hi:g} "
                                 "rad/s: no crossing could be verified") from None
    result = certified_result(family, crossings, (lo, hi), method, ends=ends,
                              checkpoints=checkpoints, model=model)
    return result if frequency_band is None else restrict_to_band(result, frequency_band)


REDUCE_ABOVE_DOF = 150
"""``method="auto"`` takes the reduced path above this size when a band or cutoff is given
(the dense scan of the 100-DOF ``disk_brake100`` takes about 1 s; of 400 DOF about a
minute)."""


def _reduced_result(model, family, lo, hi, cutoff_hz, band) -> CriticalSpeeds:
    """:func:`critical_speeds` by :func:`brakectl.stability.reduced_scan.reduced_scan`."""
    if not isinstance(family, SpeedFamily):
        raise ValueError("method='reduced' needs a quadratic model (a SpeedFamily); a "
                         "first-order family is scanned whole (method='scan')")
    if cutoff_hz is None:
        raise ValueError("method='reduced' needs a cutoff_hz (the highest undamped mode kept) "
                         "or a frequency_band (the cutoff is then twice its upper end)")
    if band is not None and cutoff_hz < float(band[1]):
        raise ValueError(f"cutoff_hz = {cutoff_hz:g} Hz lies below the band's upper end "
                         f"({float(band[1]):g} Hz): the modes of the band above it would be "
                         "missing from the modal basis; give a cutoff of at least the band's "
                         "upper end (default twice it)")
    from brakectl.stability.reduced_scan import reduced_scan

    scan = reduced_scan(family, lo, hi, cutoff_hz)
    result = certified_result(scan.reduced, [_from_solved(c) for c in scan.crossings], (lo, hi),
                              "reduced", ends=scan.ends, model=model)
    result = dataclasses.replace(result, reduction=MappingProxyType({
        "cutoff_hz": scan.modes.cutoff_hz, "modes": scan.modes.count,
        "basis": int(scan.basis.shape[1]), "rounds": scan.rounds,
        "backward_error": max((c.backward_error for c in scan.crossings), default=None)}))
    return result if band is None else restrict_to_band(result, band, scan.reduced)


def _signed(c: Crossing) -> int:
    """Change of the unstable-pole count at a crossing (its poles, signed by direction)."""
    return c.poles * (1 if c.direction == DESTABILISING else -1)


def certified_result(family: SpeedFamily, crossings, speed_range, method: str,
                     ends: tuple[int, int] | None = None, checkpoints=(),
                     model=None) -> CriticalSpeeds:
    """Sort the crossings and check they account for the unstable poles.

    The net count of crossings (a pair for an oscillatory crossing, one for a divergence,
    signed by direction) must turn the unstable-pole count at ``lo`` into the one at ``hi``,
    and give the count of the eigenvalues at every speed of ``checkpoints`` (e.g. the
    Hurwitz polynomial's touching roots, where two crossings could hide). ``model`` is what
    the result names as analysed (default ``family``).
    """
    lo, hi = speed_range
    crossings = sorted(crossings, key=lambda c: c.speed)
    if ends is None:
        ends = (_unstable_count(family, lo), _unstable_count(family, hi))
    if ends[0] + sum(map(_signed, crossings)) != ends[1]:
        raise CertificationError(
            f"crossings found ({len(crossings)}) do not account for the unstable poles at the "
            f"range ends ({ends[0]} at {lo:g}, {ends[1]} at {hi:g} rad/s)"
        )
    for s in checkpoints:
        expected = ends[0] + sum(_signed(c) for c in crossings if c.speed < s)
        if _unstable_count(family, s) != expected:
            raise CertificationError(
                f"near {s:.10g} rad/s the Hurwitz determinant only touches zero but the "
                "eigenvalues show an unstable window there: two crossings closer together "
                "than double precision resolves"
            )
    return CriticalSpeeds(crossings=tuple(crossings), speed_range=(lo, hi),
                          unstable_poles=tuple(int(e) for e in ends), method=method,
                          model=family if model is None else model)
