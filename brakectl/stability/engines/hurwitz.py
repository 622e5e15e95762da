"""Characteristic polynomial and Hurwitz determinant of a 2-DOF speed family.

For a 2-DOF member of :class:`~brakectl.models.family.SpeedFamily`,
``det(lambda^2 M + lambda C(s) + K(s)) = a4 lambda^4 + ... + a0`` with every ``a_k`` a
Laurent polynomial in the speed ``s`` (``C`` and ``K`` hold powers ``-1 .. 2`` of ``s``).
Multiplying the pencil by ``s`` clears the ``1/s``: ``s Q(lambda, s)`` is a polynomial
pencil of degree 3 in ``s``, so ``A_k(s) = s^2 a_k(s)`` are ordinary polynomials of degree
at most 6 and ``s^6 D3`` one of degree at most 18, computed here exactly (up to rounding of
the products of matrix entries) from the matrices.

With ``a4 > 0`` the quartic is Hurwitz-stable iff every ``a_k > 0`` and the Hurwitz
determinant ``D3 = a3 a2 a1 - a4 a1^2 - a0 a3^2 > 0``. An eigenvalue can therefore
cross the imaginary axis only where ``a0 = 0`` (through ``lambda = 0``) or ``D3 = 0``
(a pair ``+-i omega`` with ``omega^2 = a1 / a3 > 0``). ``s^6 D3`` is a polynomial in
``s``: its real roots are the only possible crossing speeds, which gives an exact count.

**Any polynomial pencil.** :func:`pencil_hurwitz` does the same for a 2-DOF pencil given by
polynomial coefficient arrays in any variable ``t`` (``M``, ``C``, ``K`` each shape
``(..., L, 2, 2)``, ascending powers of ``t``, ``M`` may vary too): it returns the Hurwitz
numerator ``D3(t)`` and the characteristic coefficients ``a_k(t)`` as polynomials in ``t``
(degrees ``2 (L - 1)`` and ``6 (L - 1)``). A sweep in another parameter builds the pencil in
that parameter (clearing its denominators first, as the speed path does with ``s``) and
calls it; :func:`characteristic_coefficients` and :func:`hurwitz_numerator` are that call
on ``s Q(lambda, s)``. Stability needs ``a4 > 0`` (``det M``) as well; a sweep where ``M``
varies checks it on the range.

Examples
--------
>>> import brakectl
>>> from brakectl.stability.engines.hurwitz import hurwitz_numerator, polyval
>>> P = hurwitz_numerator(brakectl.brake_family(brakectl.preset("paper")))
>>> bool(polyval(P, 5.0) > 0), bool(polyval(P, 8.0) < 0)   # stable at 5, not at 8 rad/s
(True, True)
>>> import numpy as np
>>> from brakectl.stability.engines.hurwitz import pencil_hurwitz
>>> M = np.eye(2)[None]                                  # constant mass, L = 2 below
>>> C = np.stack([0.1 * np.eye(2), np.zeros((2, 2))])    # C(t) = 0.1 I
>>> K = np.stack([np.diag([1.0, 4.0]), [[0.0, 1.0], [-1.0, 0.0]]])   # K(t) = K0 + t J
>>> D3, a = pencil_hurwitz(M, C, K)
>>> a.shape, D3.shape                      # degrees 2 (L - 1) and 6 (L - 1) in t
((5, 3), (7,))
>>> bool(polyval(D3, 1.0) > 0), bool(polyval(D3, 2.0) < 0)   # stable at t = 1, not at 2
(True, True)
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import NamedTuple

import numpy as np

from brakectl.models.family import SpeedFamily
from brakectl.stability.certification import CertificationError


def _pmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Product of polynomials along the last axis (coefficients in increasing powers)."""
    out = np.zeros(np.broadcast_shapes(a.shape[:-1], b.shape[:-1])
                   + (a.shape[-1] + b.shape[-1] - 1,))
    for i in range(a.shape[-1]):
        out[..., i : i + b.shape[-1]] += a[..., i : i + 1] * b
    return out


def _pmul2d(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Product of bivariate polynomials ``[..., power of lambda, power of s]``."""
    out = np.zeros(a.shape[:-2] + (a.shape[-2] + b.shape[-2] - 1, a.shape[-1] + b.shape[-1] - 1))
    for i in range(a.shape[-2]):
        out[..., i : i + b.shape[-2], :] += _pmul(a[..., i : i + 1, :], b)
    return out


def family_arrays(families) -> tuple[np.ndarray, ...]:
    """The nine matrices (:data:`~brakectl.models.family.MATRICES` order) of one family (each
    (n, n)) or a list (each (m, n, n))."""
    if isinstance(families, SpeedFamily):
        return families.arrays()
    return tuple(np.stack(x) for x in zip(*(f.arrays() for f in families), strict=True))


def _pad(a: np.ndarray, length: int) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    if a.shape[-3] == length:
        return a
    pad = [(0, 0)] * a.ndim
    pad[-3] = (0, length - a.shape[-3])
    return np.pad(a, pad)


def pencil_coefficients(M, C, K) -> np.ndarray:
    """Coefficients of ``det(lambda^2 M(t) + lambda C(t) + K(t))`` as polynomials in ``t``.

    ``M``, ``C``, ``K`` are 2-DOF polynomial matrices in ``t``, shape ``(..., L, 2, 2)``
    (ascending powers; different ``L`` are padded with zeros, leading axes broadcast).
    Returns shape ``(..., 5, 2 L - 1)``: ``[..., k, power of t]`` of ``a_k(t)``, the
    coefficient of ``lambda^k``.
    """
    L = max(np.shape(X)[-3] for X in (M, C, K))
    M, C, K = (_pad(X, L) for X in (M, C, K))
    if M.shape[-1] != 2 or M.shape[-2] != 2:
        raise ValueError(f"the Hurwitz count needs a 2-DOF model, this one has {M.shape[-1]}")
    lead = np.broadcast_shapes(M.shape[:-3], C.shape[:-3], K.shape[:-3])
    # Q_ij(lambda, t) as a grid [..., i, j, power of lambda, power of t]
    g = np.zeros(lead + (2, 2, 3, L))
    for k, X in enumerate((K, C, M)):
        g[..., k, :] = np.moveaxis(np.broadcast_to(X, lead + X.shape[-3:]), -3, -1)
    return (_pmul2d(g[..., 0, 0, :, :], g[..., 1, 1, :, :])
            - _pmul2d(g[..., 0, 1, :, :], g[..., 1, 0, :, :]))


def hurwitz_of(A: np.ndarray) -> np.ndarray:
    """``D3 = a3 a2 a1 - a4 a1^2 - a0 a3^2`` of characteristic coefficients ``A``
    (``(..., 5, D)`` polynomials, last axis ascending powers): shape ``(..., 3 D - 2)``."""
    A0, A1, A2, A3, A4 = (A[..., k, :] for k in range(5))
    return _pmul(_pmul(A1, A2), A3) - _pmul(_pmul(A4, A1), A1) - _pmul(_pmul(A0, A3), A3)


def pencil_hurwitz(M, C, K) -> tuple[np.ndarray, np.ndarray]:
    """``(D3, a)``: the Hurwitz numerator and the characteristic coefficients of a 2-DOF
    polynomial pencil ``lambda^2 M(t) + lambda C(t) + K(t)`` in any variable ``t``.

    Parameters
    ----------
    M, C, K : array_like, shape (..., L, 2, 2)
        Ascending powers of ``t`` (``M[..., l]`` multiplies ``t^l``); ``M`` may vary with
        ``t``. Leading axes batch several pencils.

    Returns
    -------
    D3 : ndarray, shape (..., 6 L - 5)
        ``a3 a2 a1 - a4 a1^2 - a0 a3^2`` as a polynomial in ``t`` (ascending powers). With
        every ``a_k > 0`` the pencil is stable iff ``D3 > 0``; a pair ``+-i omega`` crosses
        the axis only at a real root of ``D3``, with ``omega^2 = a1 / a3``.
    a : ndarray, shape (..., 5, 2 L - 1)
        ``a[..., k, :]``: the coefficient of ``lambda^k`` of the characteristic polynomial
        as a polynomial in ``t`` (``a0 = det K`` vanishes where a real pole crosses 0).
    """
    A = pencil_coefficients(M, C, K)
    return hurwitz_of(A), A


def speed_pencil(families) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``s Q(lambda, s)`` of one family or a list as polynomial coefficient arrays in the
    speed ``s`` (``(..., 4, 2, 2)`` each): ``M s``, ``C1 + C0 s + G s^2 + C2 s^3``,
    ``Km1 + K0 s + K1 s^2 + K2 s^3``."""
    from brakectl.models.family import split

    M, C, K = split(family_arrays(families))
    if M.shape[-1] != 2:
        raise ValueError(f"the Hurwitz count needs a 2-DOF model, this one has {M.shape[-1]}")
    if any(np.iscomplexobj(X) for X in (*C, *K)):
        raise ValueError("the Hurwitz count needs real matrices; a model with complex ones "
                         "(hysteretic damping) is certified by the scan")
    zero = np.zeros_like(M)
    return np.stack([zero, M, zero, zero], axis=-3), np.stack(C, axis=-3), np.stack(K, axis=-3)


def characteristic_coefficients(families) -> np.ndarray:
    """Coefficients of ``A_k(s) = s^2 a_k(s)``, shape ``(..., 5, 7)``: ``[..., k, power of s]``.

    ``families`` is one 2-DOF :class:`SpeedFamily` or a list of them (batched).
    """
    return pencil_coefficients(*speed_pencil(families))


def hurwitz_numerator(families) -> np.ndarray:
    """Coefficients of ``s^6 D3(s)`` (increasing powers), shape ``(..., 19)``.

    Its positive roots are the candidate crossing speeds.
    """
    return hurwitz_of(characteristic_coefficients(families))


def polyval(coef: np.ndarray, s) -> np.ndarray:
    """Value of the polynomial(s) ``coef`` (increasing powers, last axis) at ``s``.

    Batched Horner: ``coef`` (..., L) with ``s`` (..., k) gives (..., k); a 1-D ``coef``
    takes any shape of ``s``.
    """
    coef = np.asarray(coef, dtype=float)
    s = np.asarray(s, dtype=float)
    if coef.ndim > 1:
        coef = coef[..., None, :]
    out = np.zeros(np.broadcast_shapes(coef.shape[:-1], s.shape))
    for k in range(coef.shape[-1] - 1, -1, -1):
        out = out * s + coef[..., k]
    return out


def real_roots(coef: np.ndarray, lo: float, hi: float, *, imag_tol: float = 1e-6) -> list:
    """Sorted real parts of the roots in ``[lo, hi]`` (``0 < lo``) of each polynomial.

    ``coef`` is (L,) or (m, L) (increasing powers); returns one array, or a list of m.
    Roots are companion-matrix eigenvalues after scaling ``s = sigma t`` with
    ``sigma = sqrt(lo hi)``, batched over polynomials of the same effective degree;
    roots with ``|Im| <= imag_tol |root|`` count as real (a near-real pair is returned
    once per root: the caller confirms each by a sign test).
    """
    coef = np.asarray(coef, dtype=float)
    single = coef.ndim == 1
    c = np.atleast_2d(coef) * np.sqrt(lo * hi) ** np.arange(coef.shape[-1])
    nonzero = c != 0
    if not np.all(nonzero.any(axis=1)):
        raise ValueError("the Hurwitz determinant vanishes identically: no isolated crossings")
    first = np.argmax(nonzero, axis=1)  # roots at s = 0 are dropped
    last = c.shape[1] - 1 - np.argmax(nonzero[:, ::-1], axis=1)
    out = [np.array([])] * len(c)
    for f, e in set(zip(first.tolist(), last.tolist(), strict=True)):
        rows = np.flatnonzero((first == f) & (last == e))
        d = e - f
        if d < 1:
            continue
        monic = c[rows, f:e] / c[rows, e : e + 1]
        comp = np.zeros((len(rows), d, d))
        comp[:, 1:, :-1] = np.eye(d - 1)
        comp[:, :, -1] = -monic
        r = np.linalg.eigvals(comp) * np.sqrt(lo * hi)
        keep = (np.abs(r.imag) <= imag_tol * np.abs(r)) & (r.real >= lo) & (r.real <= hi)
        for k, row in enumerate(rows):
            out[row] = np.sort(r[k].real[keep[k]])
    return out[0] if single else out


# --- near a fold: exact arithmetic on the float matrices --------------------------------

ENTRY_RTOL = 8 * float(np.finfo(float).eps)
"""Relative uncertainty assumed for every matrix entry (about 1.8e-15).

The brake's entries are computed from its parameters in a few rounded operations each
(``2 k r^2 (1 + cos alpha)``, ...), so the float matrices are the model only to a few
units in the last place; a sign of the Hurwitz determinant that a perturbation of this
size could flip is not taken as known.
"""

NEAR_DOUBLE = 1e-3
"""Candidate roots closer than this (relative) are resolved exactly: a near-double root."""


def _all_roots(c: np.ndarray) -> np.ndarray:
    """Complex roots of one polynomial (increasing powers, roots at 0 dropped)."""
    nz = np.flatnonzero(c)
    if len(nz) == 0 or nz[-1] == nz[0]:
        return np.array([], dtype=complex)
    c = c[nz[0] : nz[-1] + 1]
    d = len(c) - 1
    comp = np.zeros((d, d))
    comp[1:, :-1] = np.eye(d - 1)
    comp[:, -1] = -c[:-1] / c[-1]
    return np.linalg.eigvals(comp)


def near_double_windows(P: np.ndarray, lo: float, hi: float, rel: float = NEAR_DOUBLE
                        ) -> list[list[tuple[float, float]]]:
    """Speed windows in ``[lo, hi]`` where ``P`` has two roots (real or complex) within ``rel``.

    There double precision cannot tell a narrow unstable window (two crossings) from a
    near miss (a complex pair of roots, no crossing): :func:`exact_roots` decides. ``P``
    is (L,) or (m, L); returns one list of ``(a, b)`` per polynomial.
    """
    P = np.atleast_2d(np.asarray(P, dtype=float))
    sigma = math.sqrt(lo * hi)
    out = []
    for c in P:
        z = _all_roots(c * sigma ** np.arange(len(c))) * sigma
        z = z[(np.abs(z.imag) <= rel * np.abs(z)) & (z.real >= lo * (1 - 2 * rel))
              & (z.real <= hi * (1 + 2 * rel))]
        x = np.sort(z.real)
        windows: list[tuple[float, float]] = []
        i = 0
        while i < len(x):
            j = i
            while j + 1 < len(x) and x[j + 1] - x[j] <= rel * x[j + 1]:
                j += 1
            if j > i:
                a, b = max(lo, x[i] * (1 - 2 * rel)), min(hi, x[j] * (1 + 2 * rel))
                if windows and a <= windows[-1][1]:
                    a = windows.pop()[0]
                if a < b:
                    windows.append((a, b))
            i = j + 1
        out.append(windows)
    return out


def _lmul(a: list, b: list) -> list:
    out = [0] * (len(a) + len(b) - 1)
    for i, x in enumerate(a):
        if x:
            for j, y in enumerate(b):
                out[i + j] += x * y
    return out


def _lsub(a: list, b: list) -> list:
    n = max(len(a), len(b))
    return [(a[i] if i < len(a) else 0) - (b[i] if i < len(b) else 0) for i in range(n)]


def exact_pencil_numerator(M, C, K) -> list[Fraction]:
    """:func:`pencil_hurwitz`'s ``D3`` of one 2-DOF pencil (``(L, 2, 2)`` float arrays) in
    exact rational arithmetic: coefficients in increasing powers of the variable."""
    L = max(len(X) for X in (M, C, K))
    M, C, K = (_pad(X, L) for X in (M, C, K))

    def q(i, j):  # Q_ij as [power of lambda][power of t]
        return [[Fraction(float(X[p, i, j])) for p in range(L)] for X in (K, C, M)]

    def bmul(x, y):
        out = [[0] * (2 * L - 1) for _ in range(5)]
        for i in range(3):
            for j in range(3):
                out[i + j] = [u + v for u, v in zip(out[i + j], _lmul(x[i], y[j]), strict=True)]
        return out

    a0, a1, a2, a3, a4 = (_lsub(u, v) for u, v in zip(bmul(q(0, 0), q(1, 1)),
                                                       bmul(q(0, 1), q(1, 0)), strict=True))
    return _lsub(_lsub(_lmul(_lmul(a1, a2), a3), _lmul(_lmul(a4, a1), a1)),
                 _lmul(_lmul(a0, a3), a3))


def exact_numerator(family: SpeedFamily) -> list[Fraction]:
    """``s^6 D3(s)`` of the float matrices of a 2-DOF family in exact rational arithmetic.

    Coefficients in increasing powers; no rounding at all, so its signs and real roots
    are those of the model exactly as stored.
    """
    return exact_pencil_numerator(*speed_pencil(family))


def exact_value(coef: list, s: float) -> Fraction:
    """Value of an exact polynomial at the float ``s`` (exact)."""
    x = Fraction(float(s))
    out = Fraction(0)
    for c in reversed(coef):
        out = out * x + c
    return out


def _sturm(p: list) -> list[list]:
    p = list(p)
    while p and p[-1] == 0:
        p.pop()
    seq = [p, [i * c for i, c in enumerate(p)][1:]]
    while len(seq[-1]) > 1 or (seq[-1] and seq[-1][0] != 0):
        r = list(seq[-2])
        b = seq[-1]
        while len(r) >= len(b):
            f = r[-1] / b[-1]
            for i, y in enumerate(b):
                r[len(r) - len(b) + i] -= f * y
            r.pop()
        while r and r[-1] == 0:
            r.pop()
        if not r:
            break
        seq.append([-x for x in r])
    return seq


def _sign_changes(seq: list[list], s: float) -> int:
    vals = [v for v in (exact_value(q, s) for q in seq) if v != 0]
    return sum(1 for u, v in zip(vals[:-1], vals[1:], strict=True) if (u > 0) != (v > 0))


class ExactRoot(NamedTuple):
    """A real root of the exact numerator: ``speed`` (float nearest) and whether it is a
    crossing of ``D3`` (odd multiplicity: the sign changes) or a touch."""

    speed: float
    sign_change: bool


def exact_roots(coef: list, a: float, b: float) -> list[ExactRoot]:
    """Every distinct real root of the exact polynomial ``coef`` in ``(a, b]``, increasing.

    Isolated by Sturm sequences, then refined by exact bisection to the float nearest.

    Raises
    ------
    CertificationError
        If two distinct roots lie closer together than float resolution.
    """
    seq = _sturm(coef)
    out = []
    stack = [(a, b, _sign_changes(seq, a), _sign_changes(seq, b))]
    while stack:
        x, y, vx, vy = stack.pop()
        n = vx - vy
        if n == 0:
            continue
        m = 0.5 * (x + y)
        if n > 1:
            if not x < m < y:
                raise CertificationError(
                    f"two roots of the Hurwitz determinant within float resolution of "
                    f"{m:.17g} rad/s")
            vm = _sign_changes(seq, m)
            stack += [(x, m, vx, vm), (m, y, vm, vy)]
            continue
        px, py = exact_value(coef, x), exact_value(coef, y)
        root = None
        while root is None and x < m < y:
            pm = exact_value(coef, m)
            if pm == 0:
                root = m
            elif _sign_changes(seq, m) == vx:
                x, px = m, pm
            else:
                y, py = m, pm
            m = 0.5 * (x + y)
        out.append(ExactRoot(float(y if root is None else root), bool(px * py < 0)))
    return sorted(out)


def sign_margin(family: SpeedFamily, s: float) -> tuple[Fraction, Fraction]:
    """``(D3(s), bound)``: the exact Hurwitz determinant of the stored matrices at ``s`` and
    the first-order bound of its change when every entry moves by ``ENTRY_RTOL`` (relative).

    The sign of ``D3(s)`` is that of every model within that rounding iff ``|D3| > bound``.
    """
    mats = [np.asarray(X, dtype=float) for X in family_arrays(family)]
    x = Fraction(float(s))
    n = len(mats) * 4

    def leaf(k, i, j):
        v = Fraction(float(mats[k][i, j]))
        g = [Fraction(0)] * n
        g[4 * k + 2 * i + j] = v
        return (v, g)

    def add(u, v, sign=1):
        return (u[0] + sign * v[0], [p + sign * q for p, q in zip(u[1], v[1], strict=True)])

    def mul(u, v):
        return (u[0] * v[0], [u[0] * q + v[0] * p for p, q in zip(u[1], v[1], strict=True)])

    def scale(u, c):
        return (u[0] * c, [p * c for p in u[1]])

    def laurent_at(terms):  # t[0] / x + t[1] + x t[2] + x^2 t[3]
        out = scale(terms[0], 1 / x)
        for t, c in zip(terms[1:], (1, x, x * x), strict=True):
            out = add(out, scale(t, c))
        return out

    def q(i, j):  # [constant, lambda, lambda^2] coefficients of Q_ij at s
        M, *rest = (leaf(k, i, j) for k in range(len(mats)))
        return [laurent_at(rest[4:]), laurent_at(rest[:4]), M]

    zero = (Fraction(0), [Fraction(0)] * n)
    a = [zero] * 5
    p00, p11, p01, p10 = q(0, 0), q(1, 1), q(0, 1), q(1, 0)
    for i in range(3):
        for j in range(3):
            a[i + j] = add(a[i + j], mul(p00[i], p11[j]))
            a[i + j] = add(a[i + j], mul(p01[i], p10[j]), -1)
    a0, a1, a2, a3, a4 = a
    d3 = add(add(mul(mul(a3, a2), a1), mul(mul(a4, a1), a1), -1), mul(mul(a0, a3), a3), -1)
    bound = Fraction(ENTRY_RTOL) * sum(abs(g) for g in d3[1])
    return d3[0], bound
