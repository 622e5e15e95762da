"""The study summary's Wilson interval against its closed form and scipy's binomial test."""

import math

import numpy as np
import pytest
from scipy import stats

from brakectl.studies.summary import wilson_interval


@pytest.mark.parametrize("k, n", [(0, 10), (3, 10), (10, 10), (1, 1000), (999, 1000)])
def test_wilson_against_closed_form_and_scipy(k, n):
    lo, hi = wilson_interval(k, n)
    # Wilson (1927): roots in p of (p_hat - p)^2 = z^2 p (1 - p) / n, written out directly
    z = stats.norm.ppf(0.975)
    a = 1 + z * z / n
    b = -(2 * k / n + z * z / n)
    c = (k / n) ** 2
    disc = math.sqrt(b * b - 4 * a * c)
    assert float(lo) == pytest.approx(max(0.0, (-b - disc) / (2 * a)), rel=1e-13, abs=1e-15)
    assert float(hi) == pytest.approx(min(1.0, (-b + disc) / (2 * a)), rel=1e-13, abs=1e-15)
    # scipy's own Wilson interval (a different implementation)
    ci = stats.binomtest(k, n).proportion_ci(0.95, method="wilson")
    assert float(lo) == pytest.approx(ci.low, abs=1e-14)
    assert float(hi) == pytest.approx(ci.high, abs=1e-14)


def test_wilson_ends_are_exact():
    """All samples squeal: the upper end is 1, not 0.9999999999999999 (and 0 for none)."""
    lo, hi = wilson_interval(np.array([0, 7]), np.array([7, 7]))
    assert hi[1] == 1.0 and lo[0] == 0.0
