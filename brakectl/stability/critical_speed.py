"""Critical speeds: every crossing of an eigenvalue through the imaginary axis in a range.

Two stages, both certified:

1. **Bracketing.** For a 2-DOF model the Hurwitz determinant ``D3(s)`` is a rational
   function of the speed (:mod:`brakectl.stability.hurwitz`): crossings of a pair ``+-i omega`` are
   exactly the sign changes of the polynomial ``s^6 D3(s)`` with ``a1/a3 > 0``, so its
   real roots give an exact count. For larger models an adaptive eigenvalue scan tracks
   every branch with its derivative along speed and refines an interval until no branch
   can reach the axis inside it (see :func:`_scan`).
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

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import scipy.linalg
from scipy.optimize import brentq

from brakectl.models.brake import brake_family
from brakectl.models.family import SpeedFamily
from brakectl.models.params import Params
from brakectl.stability.certification import CertificationError
from brakectl.stability.crossing import CrossingSolution, eigenvalue_slope, solve_crossing
from brakectl.stability.hurwitz import (
    characteristic_coefficients,
    hurwitz_numerator,
    polyval,
    real_roots,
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
    """

    speed: float
    direction: str
    frequency_hz: float
    growth_slope: float
    mode_shape: np.ndarray = field(default=None, repr=False, compare=False)

    def to_dict(self) -> dict:
        return {"speed": self.speed, "direction": self.direction,
                "frequency_hz": self.frequency_hz}


@dataclass(frozen=True, eq=False)
class CriticalSpeeds:
    """Every crossing in ``speed_range``, in increasing speed.

    Attributes
    ----------
    crossings : tuple of Crossing
    speed_range : (float, float)
    unstable_poles : (int, int)
        Number of poles with positive real part at the two ends of the range.
    method : {"hurwitz", "scan"}
        How the brackets were found.
    family : SpeedFamily
        The model that was analysed.
    frequency_band : (float, float) or None
        ``(lo, hi)`` in Hz when only modes in that band are reported: ``crossings`` and
        ``unstable_poles`` then count modes with ``lo <= |Im lambda| / 2 pi <= hi`` only.
    unstable_outside_band : (int, int) or None
        With a band: unstable poles outside it at the two ends of the range.
    """

    crossings: tuple[Crossing, ...]
    speed_range: tuple[float, float]
    unstable_poles: tuple[int, int]
    method: str
    family: SpeedFamily
    frequency_band: tuple[float, float] | None = None
    unstable_outside_band: tuple[int, int] | None = None

    @property
    def critical_speed(self) -> float | None:
        """Lowest speed at which the model loses stability in the range (``None``: never)."""
        if self.unstable_poles[0] > 0:
            return float(self.speed_range[0])
        first = [c.speed for c in self.crossings if c.direction == DESTABILISING]
        return first[0] if first else None

    @property
    def summary(self) -> str:
        """One sentence: the crossings, or plainly that there is none in range."""
        lo, hi = self.speed_range
        parts = [f"{c.direction} at {c.speed:.10g} rad/s ({c.frequency_hz:.6g} Hz)"
                 for c in self.crossings]
        if self.frequency_band is not None:
            (a, b), (o0, o1) = self.frequency_band, self.unstable_outside_band
            u0, u1 = self.unstable_poles
            found = "; ".join(parts) or f"no crossing in {lo:g}..{hi:g} rad/s"
            return (f"band {a:g}..{b:g} Hz: {found}; unstable poles in the band {u0} at "
                    f"{lo:g}, {u1} at {hi:g} rad/s, outside it {o0} and {o1}")
        if not parts:
            state = "unstable" if self.unstable_poles[0] else "stable"
            return f"no crossing in {lo:g}..{hi:g} rad/s: {state} throughout the range"
        return "; ".join(parts)

    def to_dict(self) -> dict:
        """``{"crossings": [...], "speed_range": [lo, hi], "summary": ...}`` (JSON-ready);
        with a band also ``"frequency_band": [lo, hi]`` (Hz), ``"unstable_poles"`` (in the
        band) and ``"unstable_outside_band"`` (each ``[at lo, at hi]``)."""
        out = {"crossings": [c.to_dict() for c in self.crossings],
               "speed_range": [float(x) for x in self.speed_range],
               "summary": self.summary}
        if self.frequency_band is not None:
            out["frequency_band"] = [float(x) for x in self.frequency_band]
            out["unstable_poles"] = [int(x) for x in self.unstable_poles]
            out["unstable_outside_band"] = [int(x) for x in self.unstable_outside_band]
        return out

    def plot(self, ax=None, **kwargs):
        """Largest growth rate over the range with the crossings marked."""
        from brakectl.plot.boundaries import plot_critical_speeds

        return plot_critical_speeds(self, ax=ax, **kwargs)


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


def restrict_to_band(result: CriticalSpeeds, band) -> CriticalSpeeds:
    """``result`` with only the crossings and unstable poles of modes in ``band`` (Hz).

    The crossings are those of the whole certified result (nothing is searched again);
    the unstable poles at the range ends are split into those in and outside the band.
    """
    lo_hz, hi_hz = check_band(band)
    counts = []
    for s in result.speed_range:
        p = result.family.poles(s)
        f = np.abs(p.imag) / (2 * math.pi)
        inside = (f >= lo_hz) & (f <= hi_hz)
        counts.append((int(np.sum((p.real > 0) & inside)), int(np.sum((p.real > 0) & ~inside))))
    kept = tuple(c for c in result.crossings if lo_hz <= c.frequency_hz <= hi_hz)
    return CriticalSpeeds(crossings=kept, speed_range=result.speed_range,
                          unstable_poles=(counts[0][0], counts[1][0]), method=result.method,
                          family=result.family, frequency_band=(lo_hz, hi_hz),
                          unstable_outside_band=(counts[0][1], counts[1][1]))


def model_family(model: Params | SpeedFamily) -> SpeedFamily:
    """The speed family of ``model`` (a :class:`Params` or already a :class:`SpeedFamily`)."""
    if isinstance(model, SpeedFamily):
        return model
    if isinstance(model, Params):
        return brake_family(model)
    raise ValueError(f"expected Params or SpeedFamily, got {type(model).__name__}")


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
                     ) -> tuple[list[list[Bracket]], list[list[float]]]:
    """Every crossing of a pair ``+-i omega`` in ``[lo, hi]``, bracketed, for ``m`` models.

    ``P`` (m, L) are the coefficients of ``s^6 D3`` and ``A`` (m, 5, 7) those of
    ``s^2 a_k`` (:mod:`brakectl.stability.hurwitz`). Each candidate root of ``P`` gets the bracket
    between the midpoints to its neighbours (or the range ends); it is a crossing iff ``P``
    changes sign across the bracket and ``omega^2 = a1/a3 > 0`` there (else ``D3 = 0``
    comes from a pair of real roots ``+-a``). A double root (touching, no sign change) is
    no crossing — but in floating point it may also be two crossings closer together than
    the polynomial resolves, so those speeds are returned as *touches*, to be checked
    against the eigenvalues (:func:`certified_result`).

    Returns
    -------
    brackets, touches : list (one per model) of lists of Bracket, and of speeds
    """
    roots = real_roots(P, lo, hi)
    k = max((len(r) for r in roots), default=0)
    if k == 0:
        return [[] for _ in roots], [[] for _ in roots]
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
    return brackets, touches


def _hurwitz_crossings(family: SpeedFamily, lo: float, hi: float
                       ) -> tuple[list[Crossing], list[float]]:
    A = characteristic_coefficients(family)
    P = hurwitz_numerator(family)

    def sign_p(s):
        return np.sign(polyval(P, s))

    def omega_of(s):
        return math.sqrt(abs(polyval(A[1], s) / polyval(A[3], s)))

    brackets, touches = hurwitz_brackets(P[None], A[None], lo, hi)
    out = [_solve_in_bracket(family, (br.lo, br.hi), br.speed, omega_of, sign_p)
           for br in brackets[0]]
    out.extend(divergences(family, lo, hi))
    return out, touches[0]


def divergences(family, lo, hi) -> list[Crossing]:
    """Real eigenvalues through 0: speeds where ``det K(s) = 0``, ``K(s) = K0 + s^2 K2``.

    Every such ``s^2`` is an eigenvalue of the pencil ``K0 v = -s^2 K2 v``, so all are found
    at once however close two lie (a grid of ``det K`` signs misses a pair between two
    samples, e.g. a narrow stable window). Each real one in range is kept where ``det K``
    changes sign across it and polished by ``brentq``. ``K`` is constant for every brake.
    """
    if not np.any(family.K2):
        return []
    t = scipy.linalg.eigvals(family.K0, -family.K2)
    t = t[np.isfinite(t)]
    cands = np.sqrt(np.sort(t.real[(np.abs(t.imag) <= 1e-6 * np.abs(t)) & (t.real > 0)]))
    cands = cands[(cands >= lo) & (cands <= hi)]

    def det(x):
        return np.linalg.det(family.stiffness(x))

    out = []
    for i, s0 in enumerate(cands):
        others = np.abs(np.delete(cands, i) - s0)
        d = min(1e-6 * s0, others.min() / 3 if len(others) else math.inf)
        a, b = max(lo, s0 - d), min(hi, s0 + d)
        if not det(a) * det(b) < 0:
            continue  # a touching (double) root or a near-real complex pair: no crossing
        s = brentq(det, a, b, xtol=1e-14, rtol=1e-14)
        slope = float(eigenvalue_slope(family, 0.0, s).real)
        out.append(Crossing(speed=s, direction=DESTABILISING if slope > 0 else STABILISING,
                            frequency_hz=0.0, growth_slope=slope))
    return out


# --- any size: certified interval scan ---------------------------------------------------


def _scan_crossings(family: SpeedFamily, lo: float, hi: float
                    ) -> tuple[list[Crossing], tuple[int, int]]:
    """Every crossing in ``[lo, hi]`` by the interval certificate of
    :mod:`brakectl.stability.interval_certificate`, and the unstable counts at the ends."""
    from brakectl.stability.interval_certificate import certified_scan

    divs = divergences(family, lo, hi)
    scan = certified_scan(family, lo, hi, [c.speed for c in divs], [_signed(c) for c in divs],
                          solve=lambda s0, w0, v0: solve_crossing(family, s0, w0, v0))
    out = [Crossing(speed=c.speed, direction=DESTABILISING if c.slope > 0 else STABILISING,
                    frequency_hz=c.omega / (2 * math.pi), growth_slope=c.slope,
                    mode_shape=c.v / np.linalg.norm(c.v))
           for c in scan.crossings]
    return out + divs, scan.ends

def critical_speeds(model: Params | SpeedFamily, speed_range=DEFAULT_RANGE, *,
                    method: str = "auto", frequency_band=None) -> CriticalSpeeds:
    """Every crossing of an eigenvalue through the imaginary axis in ``speed_range``.

    Parameters
    ----------
    model : Params or SpeedFamily
        The brake parameters, or any speed family (e.g. a finite-element-reduced brake).
    speed_range : (float, float)
        ``(lo, hi)`` in rad/s, ``0 < lo < hi``.
    method : {"auto", "hurwitz", "scan"}
        ``auto`` uses the exact Hurwitz count for 2-DOF models, the certified interval
        scan (:mod:`brakectl.stability.interval_certificate`) else.
    frequency_band : (float, float), optional
        ``(lo, hi)`` in Hz: report crossings and unstable poles of modes in this band only
        (squeal practice: the audible band); the result also says how many unstable poles
        lie outside it at the range ends. Every crossing is still certified.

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
    family = model_family(model)
    lo, hi = check_range(speed_range)
    if frequency_band is not None:
        check_band(frequency_band)
    if method == "auto":
        method = "hurwitz" if family.n == 2 else "scan"
    checkpoints: list[float] = []
    ends = None
    if method == "hurwitz":
        crossings, checkpoints = _hurwitz_crossings(family, lo, hi)
    elif method == "scan":
        crossings, ends = _scan_crossings(family, lo, hi)
    else:
        raise ValueError(f"method must be 'auto', 'hurwitz' or 'scan', got {method!r}")
    result = certified_result(family, crossings, (lo, hi), method, ends=ends,
                              checkpoints=checkpoints)
    return result if frequency_band is None else restrict_to_band(result, frequency_band)


def _signed(c: Crossing) -> int:
    """Change of the unstable-pole count at a crossing (a pair unless a divergence)."""
    return (2 if c.frequency_hz > 0 else 1) * (1 if c.direction == DESTABILISING else -1)


def certified_result(family: SpeedFamily, crossings, speed_range, method: str,
                     ends: tuple[int, int] | None = None, checkpoints=()) -> CriticalSpeeds:
    """Sort the crossings and check they account for the unstable poles.

    The net count of crossings (a pair for an oscillatory crossing, one for a divergence,
    signed by direction) must turn the unstable-pole count at ``lo`` into the one at ``hi``,
    and give the count of the eigenvalues at every speed of ``checkpoints`` (e.g. the
    Hurwitz polynomial's touching roots, where two crossings could hide).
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
                          family=family)
