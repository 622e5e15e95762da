"""The Hurwitz count: every crossing of a 2-DOF quadratic model from its Hurwitz determinant,
in the speed or in any other parameter (a polynomial pencil), exactly.

In the speed (:func:`hurwitz_crossings`): the Hurwitz determinant ``D3(s)`` is a rational
function of the speed (:mod:`brakectl.stability.engines.hurwitz`): crossings of a pair ``+-i omega``
are exactly the sign changes of the polynomial ``s^6 D3(s)`` with ``a1/a3 > 0``, so its real
roots give an exact count; where two of them nearly coincide (next to a fold) the window is
decided in exact rational arithmetic, or refused (:func:`_window_crossings`). Each bracket
seeds the CasADi Newton problem of :mod:`brakectl.stability.engines.crossing`; a root is returned
only after verification: it lies in its bracket, ``i omega`` is an eigenvalue of ``A(speed)``,
and the real part of that eigenvalue changes sign across it.

In another parameter (:func:`pencil_crossings`): the Hurwitz determinant of the pencil
``w(t) (lambda^2 M(t) + lambda C(t) + K(t))`` of a :class:`~brakectl.models.sweep.Sweep`
(:func:`~brakectl.stability.engines.hurwitz.pencil_hurwitz`), a polynomial in ``t``, counts every
crossing of a pair ``+-i omega`` exactly, ``det K(t)`` every divergence; each root is polished
on the eigenvalues and verified on the model's own matrices (``with_value``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.polynomial import polynomial as P

from brakectl.models.family import SpeedFamily
from brakectl.models.sweep import Sweep
from brakectl.stability.certification import CertificationError
from brakectl.stability.crossing_record import DESTABILISING, STABILISING, Crossing
from brakectl.stability.engines.crossing import eigenvalue_slope, solve_crossing
from brakectl.stability.engines.divergence import ORIGIN_RTOL, divergences
from brakectl.stability.engines.hurwitz import (
    characteristic_coefficients,
    exact_numerator,
    exact_roots,
    exact_value,
    hurwitz_of,
    near_double_windows,
    pencil_hurwitz,
    polyval,
    real_roots,
    sign_margin,
)
from brakectl.stability.engines.sweep_ends import (
    check_not_at_ends,
    end_counts,
    nearest,
    step,
    unstable,
)


def _crossing_from(family: SpeedFamily, sol: Crossing) -> Crossing:
    """The solver's crossing with its slope and direction."""
    return sol.directed(float(eigenvalue_slope(family, 1j * sol.omega, sol.speed).real))


def _verify_sides(family, sol: Crossing, bracket, sign_fn) -> bool:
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


def solve_in_bracket(family, bracket, guess, omega_of, sign_fn, v0=None) -> Crossing:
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
    ``s^2 a_k`` (:mod:`brakectl.stability.engines.hurwitz`). Each candidate root of ``P`` gets
    the bracket between the midpoints to its neighbours (or the range ends); it is a crossing
    iff ``P`` changes sign across the bracket and ``omega^2 = a1/a3 > 0`` there (else ``D3 = 0``
    comes from a pair of real roots ``+-a``). A double root (touching, no sign change) is
    no crossing — but in floating point it may also be two crossings closer together than
    the polynomial resolves, so those speeds are returned as *touches*, to be checked
    against the eigenvalues (:func:`certified_result`). Where two candidate roots (real or
    a complex pair) lie closer than :data:`~brakectl.stability.engines.hurwitz.NEAR_DOUBLE`, next to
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

    The roots of the exact numerator (:func:`~brakectl.stability.engines.hurwitz.exact_roots`) are
    those of the stored float matrices without rounding. They are the model's only if no
    rounding of the entries (:data:`~brakectl.stability.engines.hurwitz.ENTRY_RTOL`) could add or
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
        out.append(solve_in_bracket(family, (lo_j, hi_j), r.speed, omega_of, sign_exact))
    return out


def hurwitz_crossings(family: SpeedFamily, lo: float, hi: float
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
    out = [solve_in_bracket(family, (br.lo, br.hi), br.speed, omega_of, sign_p)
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


# --- 2-DOF: the Hurwitz determinant in a swept parameter ----------------------------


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




def _polish(piece, t0: float, omega: float, a: float, b: float) -> tuple[float, float]:
    """``t`` where the eigenvalue of the pencil near ``i omega`` has real part 0 (secant
    from ``t0``, kept in ``[a, b]``), and its ``omega``."""
    def f(t):
        lam = nearest(_pencil_state(piece, t), 1j * omega)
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
    """A sign change of the polynomial ``c`` in ``[a, b]``, to the last bit."""
    fa = np.sign(P.polyval(a, c))
    for _ in range(2100):
        m = 0.5 * (a + b)
        if m in (a, b):
            break
        fm = np.sign(P.polyval(m, c))
        if fm == 0:
            return m
        if fm == fa:
            a = m
        else:
            b = m
    return 0.5 * (a + b)




def _verified_value(sw: Sweep, v: float, omega: float, poles: int) -> Crossing:
    """The crossing at ``v``, checked on the model's own matrices: an eigenvalue at
    ``i omega`` (at 0 for a divergence), whose real part changes sign across ``v``."""
    target = 1j * omega
    lam = nearest(sw.state_matrix(v), target)
    A_scale = max(omega, 1.0)
    if abs(lam - target) > 1e-7 * A_scale:
        raise CertificationError(f"the crossing of {sw.name} near {v:.10g} does not verify: "
                                 f"nearest eigenvalue {lam:.6g}, expected {target:.6g}")
    d = step(sw, v)
    re = [nearest(sw.state_matrix(x), lam).real for x in (v - d, v + d)]
    if not re[0] * re[1] < 0:
        raise CertificationError(f"the crossing of {sw.name} near {v:.10g} does not verify: "
                                 "the real part of its eigenvalue does not change sign across it")
    return Crossing(value=v, direction=DESTABILISING if re[1] > 0 else STABILISING,
                    frequency_hz=abs(lam.imag) / (2 * math.pi) if poles == 2 else 0.0,
                    growth_slope=(re[1] - re[0]) / (2 * d), poles=poles, speed=sw.speed,
                    name=sw.name, unit=sw.unit)


def pencil_crossings(sw: Sweep) -> tuple[list[Crossing], tuple[int, int]]:
    """Every crossing of a 2-DOF pencil sweep by its Hurwitz determinant in ``t``."""
    crossings: list[Crossing] = []
    checks: list[float] = []
    for piece in sw.pieces:
        a, b = piece.t_lo, piece.t_hi
        D3, (a0, a1, _, a3, _) = pencil_hurwitz(piece.M, piece.C, piece.K)
        if not np.any(_trim(D3, max(abs(a), abs(b)))):
            raise CertificationError(f"the Hurwitz determinant vanishes identically in "
                                     f"{sw.name}: poles stay on the imaginary axis (no damping?)"
                                     ", so no crossing is isolated")
        stretch = [a, b]  # the ends and every candidate root: a count check in each stretch
        for c, poles in ((D3, 2), (a0, 1)):
            roots = _real_roots(c, a, b)
            stretch += list(roots)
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
                crossings.append(_verified_value(sw, float(piece.value(t)), omega, poles))
        stretch.sort()
        checks += [float(piece.value(0.5 * (x + y)))
                   for x, y in zip(stretch[:-1], stretch[1:], strict=True) if y > x]
    crossings.sort(key=lambda c: c.value)
    crossings = [c for i, c in enumerate(crossings)  # a crossing at the joint of two pieces
                 if not (i and abs(c.value - crossings[i - 1].value)
                         <= 1e-12 * max(abs(c.value), 1.0))]
    lo, hi = sw.value_range
    ends = end_counts(sw)
    check_not_at_ends(sw, crossings)
    if ends[0] + sum(c.signed_poles for c in crossings) != ends[1]:
        raise CertificationError(
            f"crossings found ({len(crossings)}) do not account for the unstable poles at the "
            f"range ends ({ends[0]} at {sw.name} = {lo:g}, {ends[1]} at {hi:g})")
    values = [c.value for c in crossings]
    checks += [0.5 * (x + y) for x, y in zip(values[:-1], values[1:], strict=True)]
    for v in checks:
        if any(abs(v - x) <= 1e-9 * max(abs(x), hi - lo) for x in values):
            continue
        expected = ends[0] + sum(c.signed_poles for c in crossings if c.value < v)
        if unstable(sw.state_matrix(v)) != expected:
            raise CertificationError(
                f"near {sw.name} = {v:.10g} the eigenvalues show {unstable(sw.state_matrix(v))}"
                f" unstable poles, the Hurwitz count {expected}: a root the root finder lost, or "
                "two crossings closer together than double precision resolves")
    return crossings, ends
