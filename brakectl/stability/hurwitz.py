"""Characteristic polynomial and Hurwitz determinant of a 2-DOF speed family.

For a 2-DOF member of :class:`~brakectl.models.family.SpeedFamily`,
``det(lambda^2 M + lambda C(s) + K(s)) = a4 lambda^4 + ... + a0`` with every ``a_k`` a
Laurent polynomial in the speed ``s`` (``C`` holds ``1/s`` and ``s`` terms, ``K`` an
``s^2`` term). ``A_k(s) = s^2 a_k(s)`` are ordinary polynomials, computed here exactly
(up to rounding of the products of matrix entries) from the matrices.

With ``a4 > 0`` the quartic is Hurwitz-stable iff every ``a_k > 0`` and the Hurwitz
determinant ``D3 = a3 a2 a1 - a4 a1^2 - a0 a3^2 > 0``. An eigenvalue can therefore
cross the imaginary axis only where ``a0 = 0`` (through ``lambda = 0``) or ``D3 = 0``
(a pair ``+-i omega`` with ``omega^2 = a1 / a3 > 0``). ``s^6 D3`` is a polynomial in
``s``: its real roots are the only possible crossing speeds, which gives an exact count.

Examples
--------
>>> import brakectl
>>> from brakectl.stability.hurwitz import hurwitz_numerator, polyval
>>> P = hurwitz_numerator(brakectl.brake_family(brakectl.preset("paper")))
>>> bool(polyval(P, 5.0) > 0), bool(polyval(P, 8.0) < 0)   # stable at 5, not at 8 rad/s
(True, True)
"""

from __future__ import annotations

import numpy as np

from brakectl.models.family import SpeedFamily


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
    """``(M, C0, C1, G, K0, K2)`` of one family (each (n, n)) or a list (each (m, n, n))."""
    names = ("M", "C0", "C1", "G", "K0", "K2")
    if isinstance(families, SpeedFamily):
        return tuple(getattr(families, k) for k in names)
    return tuple(np.stack([getattr(f, k) for f in families]) for k in names)


def characteristic_coefficients(families) -> np.ndarray:
    """Coefficients of ``A_k(s) = s^2 a_k(s)``, shape ``(..., 5, 7)``: ``[..., k, power of s]``.

    ``families`` is one 2-DOF :class:`SpeedFamily` or a list of them (batched).
    """
    M, C0, C1, G, K0, K2 = family_arrays(families)
    if M.shape[-1] != 2:
        raise ValueError(f"the Hurwitz count needs a 2-DOF model, this one has {M.shape[-1]}")
    # s * Q_ij(lambda, s) as a grid [..., i, j, power of lambda, power of s]
    g = np.zeros(M.shape + (3, 4))
    g[..., 2, 1] = M
    g[..., 1, 0] = C1
    g[..., 1, 1] = C0
    g[..., 1, 2] = G
    g[..., 0, 1] = K0
    g[..., 0, 3] = K2
    return (_pmul2d(g[..., 0, 0, :, :], g[..., 1, 1, :, :])
            - _pmul2d(g[..., 0, 1, :, :], g[..., 1, 0, :, :]))


def hurwitz_numerator(families) -> np.ndarray:
    """Coefficients of ``s^6 D3(s)`` (increasing powers), shape ``(..., 19)``.

    Its positive roots are the candidate crossing speeds.
    """
    A = characteristic_coefficients(families)
    A0, A1, A2, A3, A4 = (A[..., k, :] for k in range(5))
    return _pmul(_pmul(A1, A2), A3) - _pmul(_pmul(A4, A1), A1) - _pmul(_pmul(A0, A3), A3)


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
