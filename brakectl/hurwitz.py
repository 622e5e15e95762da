"""Characteristic polynomial and Hurwitz determinant of a 2-DOF speed family.

For a 2-DOF member of :class:`~brakectl.family.SpeedFamily`,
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
>>> from brakectl.hurwitz import hurwitz_numerator
>>> P = hurwitz_numerator(brakectl.brake_family(brakectl.preset("paper")))
>>> bool(P(5.0) > 0), bool(P(8.0) < 0)   # stable at 5 rad/s, not at 8 rad/s
(True, False)
"""

from __future__ import annotations

import numpy as np
from numpy.polynomial import Polynomial

from brakectl.family import SpeedFamily


def _polymul2d(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Product of two bivariate polynomials given as coefficient grids ``[i, j]``."""
    out = np.zeros((a.shape[0] + b.shape[0] - 1, a.shape[1] + b.shape[1] - 1))
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            if a[i, j] != 0.0:
                out[i : i + b.shape[0], j : j + b.shape[1]] += a[i, j] * b
    return out


def characteristic_coefficients(family: SpeedFamily) -> list[Polynomial]:
    """``[A_0, ..., A_4]`` with ``A_k(s) = s^2 a_k(s)`` (polynomials in the speed ``s``)."""
    if family.n != 2:
        raise ValueError(f"the Hurwitz count needs a 2-DOF model, this one has {family.n}")
    # s * Q_ij(lambda, s) as a grid [power of lambda, power of s]
    grids = np.zeros((2, 2, 3, 4))
    grids[:, :, 2, 1] = family.M
    grids[:, :, 1, 0] = family.C1
    grids[:, :, 1, 1] = family.C0
    grids[:, :, 1, 2] = family.G
    grids[:, :, 0, 1] = family.K0
    grids[:, :, 0, 3] = family.K2
    det = _polymul2d(grids[0, 0], grids[1, 1]) - _polymul2d(grids[0, 1], grids[1, 0])
    return [Polynomial(det[k]) for k in range(5)]


def hurwitz_numerator(family: SpeedFamily) -> Polynomial:
    """``s^6 D3(s)``: a polynomial whose positive roots are the candidate crossing speeds."""
    A0, A1, A2, A3, A4 = characteristic_coefficients(family)
    return (A1 * A2 * A3 - A4 * A1 * A1 - A0 * A3 * A3).trim()


def real_roots(poly: Polynomial, lo: float, hi: float, *, imag_tol: float = 1e-6) -> np.ndarray:
    """Sorted real parts of the roots of ``poly`` in ``[lo, hi]`` (``0 < lo < hi``).

    Roots are found as companion-matrix eigenvalues after scaling ``s = sigma t`` with
    ``sigma = sqrt(lo hi)``; roots with ``|Im| <= imag_tol |root|`` count as real (a
    near-real pair is returned once per root: the caller confirms each by a sign test).
    """
    sigma = np.sqrt(lo * hi)
    c = poly.coef * sigma ** np.arange(len(poly.coef))
    nz = np.flatnonzero(c)
    if len(nz) == 0:
        raise ValueError("the Hurwitz determinant vanishes identically: no isolated crossings")
    c = c[nz[0] : nz[-1] + 1]  # drop roots at s = 0 and trailing zeros
    if len(c) < 2:
        return np.array([])
    t = Polynomial(c / np.abs(c).max()).roots()
    r = t * sigma
    keep = (np.abs(r.imag) <= imag_tol * np.abs(r)) & (r.real >= lo) & (r.real <= hi)
    return np.sort(r.real[keep])
