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


def _study_of(squeal: np.ndarray, speeds: np.ndarray):
    """A study dataset whose sample i squeals at speed j where ``squeal[i, j]``."""
    import xarray as xr

    m = squeal.shape[0]
    rng = np.random.default_rng(1)
    return xr.Dataset({
        "mu": ("sample", rng.uniform(0.2, 0.4, m), {"units": "-"}),
        "status": ("sample", np.full(m, "ok")),
        "critical_speed": ("sample", rng.uniform(1, 10, m)),
        "unstable_poles": (("sample", "speed"), 2 * squeal.astype(np.int16)),
    }, coords={"sample": np.arange(m), "speed": speeds}, attrs={"parameters": "mu"})


def test_peak_between_the_listed_speeds():
    """A squeal window at speeds 7..8 of 50: the console line, the JSON and the report's
    table give the peak and its speed, found here by counting the squealing samples."""
    from brakectl.report.study import section_study
    from brakectl.studies.summary import propensity

    speeds = np.linspace(1.0, 50.0, 50)
    squeal = np.zeros((40, 50), dtype=bool)
    squeal[:26, 7:9] = True  # 65 % squeal at 8 and 9 rad/s
    squeal[:5, 40:] = True   # 12.5 % from 41 rad/s on
    ds = _study_of(squeal, speeds)
    frac = squeal.mean(axis=0)
    p = propensity(ds)
    assert p.peak == 7 and frac[7] == frac.max() == 0.65
    lo, hi = wilson_interval(26, 40)
    assert p.describe_peak() == (f"peak squeal propensity: 65.0 % at 2 speeds, 8..9 rad/s "
                                 f"({100 * lo:.1f}..{100 * hi:.1f} %, 95 % Wilson)")
    assert p.to_dict()["peak"] == {"fraction": 0.65, "lower": float(lo), "upper": float(hi),
                                   "speed": 8.0, "speeds": [8.0, 9.0]}
    squeal[0, 8] = False
    assert propensity(_study_of(squeal, speeds)).describe_peak().startswith(
        "peak squeal propensity: 65.0 % at 8 rad/s (")
    table = next(b for b in section_study(ds).blocks if hasattr(b, "rows"))
    assert ("8", "65.0", f"{100 * lo:.1f} .. {100 * hi:.1f}") in table.rows
    assert len(table.rows) == 13  # the 12 evenly picked speeds and the peak's
