"""The exact-arithmetic part of the Hurwitz count (used next to folds) on known cases."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from reference_crossings import char_coefficients, hurwitz_d3

import brakectl
from brakectl.stability.engines.hurwitz import (
    ENTRY_RTOL,
    ExactRoot,
    exact_numerator,
    exact_roots,
    exact_value,
    family_arrays,
    hurwitz_numerator,
    near_double_windows,
    sign_margin,
)


def _poly(*roots):
    """Increasing-power coefficients of prod (x - r), exact."""
    out = [Fraction(1)]
    for r in roots:
        r = Fraction(r)
        out = [(out[i - 1] if i else 0) - r * (out[i] if i < len(out) else 0)
               for i in range(len(out) + 1)]
    return out


def test_exact_roots_separates_roots_1e_12_apart_and_finds_a_touch():
    close = Fraction(1) + Fraction(1, 10**12)
    p = _poly(1, close, 3, 3, 5)
    got = exact_roots(p, 0.5, 4.0)
    assert got == [ExactRoot(1.0, True), ExactRoot(float(close), True), ExactRoot(3.0, False)]
    assert exact_roots(p, 4.0, 6.0) == [ExactRoot(5.0, True)]
    assert exact_roots(_poly(2, 2), 1.0, 3.0) == [ExactRoot(2.0, False)]


def test_exact_numerator_equals_the_float_numerator_and_the_mpmath_determinant(spec, paper):
    fam = brakectl.brake_family(paper)
    exact = exact_numerator(fam)
    approx = hurwitz_numerator(fam)
    assert len(exact) >= np.flatnonzero(approx).max() + 1
    # the float coefficients carry the rounding of cancelling products: 1.4e-11 of the
    # largest coefficient measured (1e-8 of some small ones), none in the exact ones
    np.testing.assert_allclose([float(c) for c in exact[: len(approx)]], approx,
                               rtol=0, atol=5e-11 * np.abs(approx).max())
    for s in (3.0, 6.658, 10.0):
        d3, bound = sign_margin(fam, s)
        assert exact_value(exact, s) == d3 * Fraction(s) ** 6  # s^6 D3(s), both exact
        ref = spec.hurwitz_at(spec.TABLE1, s)  # 40 digits from the spec's formulas
        # the stored matrices differ from the spec's formulas by their rounding only
        assert abs(float(d3) - float(ref)) <= bound, (s, float(d3), float(ref), float(bound))
        assert bound > 0


def test_near_double_windows_only_where_two_roots_are_close():
    far = [float(c) for c in _poly(1, 2, 5)]
    assert near_double_windows(np.array(far), 0.5, 10.0) == [[]]
    close = [float(c) for c in _poly(2, Fraction(2) + Fraction(1, 10**5), 5)]
    ((a, b),) = near_double_windows(np.array(close), 0.5, 10.0)[0]
    assert a < 2.0 < b < 2.01
    # a near-miss: a complex pair 1e-5 off the axis is a window too (no real root there)
    miss = np.polynomial.polynomial.polyfromroots([2 + 1e-5j, 2 - 1e-5j, 5]).real
    ((a, b),) = near_double_windows(miss, 0.5, 10.0)[0]
    assert a < 2.0 < b
    assert exact_roots([Fraction(c) for c in miss], a, b) == []


def test_entry_rtol_is_a_few_units_in_the_last_place():
    assert ENTRY_RTOL == pytest.approx(8 * np.finfo(float).eps)


def _exact_d3(mats, s) -> Fraction:
    """``D3(s)`` of the nine 2x2 matrices ``(M, C1, C0, G, C2, Km1, K0, K1, K2)`` (Fractions),
    exactly: the characteristic quartic of ``reference_crossings`` (typed from the spec) in
    rationals."""
    M, C1, C0, G, C2, Km1, K0, K1, K2 = mats
    C = [[C1[i][j] / s + C0[i][j] + s * G[i][j] + s * s * C2[i][j] for j in range(2)]
         for i in range(2)]
    K = [[Km1[i][j] / s + K0[i][j] + s * K1[i][j] + s * s * K2[i][j] for j in range(2)]
         for i in range(2)]
    return hurwitz_d3(char_coefficients(M, C, K))


@pytest.mark.parametrize("s", [0.5, 6.658, 8.0, 300.0])
def test_sign_margin_is_the_first_order_change_of_d3_under_the_entry_rounding(paper, s):
    # the bound is sum_k |dD3/dv_k| |v_k| ENTRY_RTOL over the 36 entries v_k: each term is
    # the exact change of D3 when that entry alone moves by ENTRY_RTOL (relative), up to
    # second order (ENTRY_RTOL^2 relative); the signs of the changes then give the
    # perturbation that attains the bound, also to first order
    fam = brakectl.brake_family(paper)
    mats = [[[Fraction(float(x)) for x in row] for row in np.asarray(X, dtype=float)]
            for X in family_arrays(fam)]
    x = Fraction(s)
    d3 = _exact_d3(mats, x)
    got_d3, bound = sign_margin(fam, s)
    assert got_d3 == d3
    eps = Fraction(ENTRY_RTOL)
    changes = []
    for k in range(9):
        for i in range(2):
            for j in range(2):
                moved = [[list(row) for row in X] for X in mats]
                moved[k][i][j] *= 1 + eps
                changes.append(_exact_d3(moved, x) - d3)
    total = sum(abs(c) for c in changes)
    assert abs(total - bound) <= 1e-12 * bound  # measured: 1e-15 relative
    worst = [[list(row) for row in X] for X in mats]
    for (k, i, j), c in zip(((k, i, j) for k in range(9) for i in range(2) for j in range(2)),
                            changes, strict=True):
        worst[k][i][j] *= 1 + (eps if c > 0 else -eps)
    assert abs(abs(_exact_d3(worst, x) - d3) - bound) <= 1e-12 * bound


def test_near_double_window_holds_the_exact_roots_of_a_rounded_pair():
    # roots 2 and 2 (1 + 1e-9) and 5: in double precision the companion matrix puts the close
    # pair about 1e-8 off (a double root's roots move by sqrt of the rounding); the window
    # must still hold both roots of the exact polynomial of the float coefficients
    coef = [float(c) for c in _poly(2, Fraction(2) * (1 + Fraction(1, 10**9)), 5)]
    (windows,) = near_double_windows(np.array(coef), 0.5, 10.0)
    exact = [Fraction(c) for c in coef]
    found = [r for a, b in windows for r in exact_roots(exact, a, b)]
    assert [r.speed for r in found] == pytest.approx([2.0, 2.0 + 2e-9], rel=1e-12)
    assert all(r.sign_change for r in found)
