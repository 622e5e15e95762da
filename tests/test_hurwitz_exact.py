"""The exact-arithmetic part of the Hurwitz count (used next to folds) on known cases."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

import brakectl
from brakectl.stability.hurwitz import (
    ENTRY_RTOL,
    ExactRoot,
    exact_numerator,
    exact_roots,
    exact_value,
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
