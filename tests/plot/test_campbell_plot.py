"""The Campbell diagram draws the upper half-plane only, and real poles do not set its
growth axis.

Model: the two-mode model of ``two_mode_model`` (592 and 961 Hz squeal modes) with one more,
overdamped coordinate (``m = 1``, ``c = 2e6``, ``k = 4e6``: real poles near -2e6 and -2 1/s).
The reference poles are ``numpy.linalg.eigvals`` of the state matrix typed here from the
matrices (not brakectl's pole map). On the code before issue 17 the growth axis ran down to
-2.1e6 1/s (the squeal modes' +-20 1/s were a flat line at zero) and a branch that passes
through the real axis was drawn at negative frequencies.
"""

from __future__ import annotations

import matplotlib
import numpy as np
import pytest
import scipy.linalg
from two_mode_model import family

import brakectl
from brakectl.plot.poles import plot_campbell
from brakectl.stability.poles.pole_map import PoleMap

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

SPEEDS = np.geomspace(0.5, 30.0, 40)


def _with_overdamped():
    fam = family()
    add = {"M": 1.0, "C0": 2e6, "K0": 4e6}
    mats = {k: scipy.linalg.block_diag(getattr(fam, k), [[add.get(k, 0.0)]])
            for k in ("M", "C0", "C1", "G", "K0", "K2")}
    return brakectl.SpeedFamily(**mats)


def _reference_poles(fam, s):
    n = fam.n
    Minv = np.linalg.inv(fam.M)
    C = fam.C0 + fam.C1 / s + s * fam.G
    K = fam.K0 + s**2 * fam.K2
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]])
    return np.linalg.eigvals(A)


@pytest.fixture(scope="module")
def model():
    return _with_overdamped()


def _drawn(ax):
    return [(np.asarray(ln.get_xdata(), float), np.asarray(ln.get_ydata(), float))
            for ln in ax.get_lines()
            if len(ln.get_xdata()) > 1 and np.isfinite(np.asarray(ln.get_ydata(), float)).any()]


def test_growth_axis_spans_the_oscillatory_poles_not_the_overdamped_ones(model):
    ref = np.array([_reference_poles(model, s) for s in SPEEDS])
    assert ref.real.min() < -1.9e6  # the overdamped pole is there
    osc = ref.real[ref.imag > 1e-9 * np.abs(ref)]  # every oscillatory pole (4 pairs)
    lo, hi = min(osc.min(), 0.0), max(osc.max(), 0.0)
    pad = 0.05 * (hi - lo)
    ax_f, ax_g = plot_campbell(brakectl.pole_map(model, SPEEDS), count=8)
    try:
        np.testing.assert_allclose(ax_g.get_ylim(), (lo - pad, hi + pad), rtol=1e-9)
        assert ax_g.get_ylim()[0] > -2e4  # the oscillatory poles reach -1.65e4 at 0.5 rad/s
        assert "real poles down to -2e+06 1/s below the axis" in ax_g.get_title(loc="right")
        # the squeal modes' growth (+18 1/s at 30 rad/s) is drawn inside the axis
        g_max = max(np.nanmax(y) for _, y in _drawn(ax_g))
        assert g_max == pytest.approx(ref.real.max(), rel=1e-9)
        assert ax_g.get_ylim()[1] > g_max
    finally:
        plt.close(ax_f.figure)


def test_no_negative_frequency_even_where_a_branch_passes_the_real_axis(model):
    """A tracked branch can pass through the real axis into the lower half-plane: here the
    592 Hz branch and its conjugate swap halves above the 25th speed (as branch tracking
    does where a pair meets on the real axis and splits again)."""
    pm = brakectl.pole_map(model, SPEEDS)
    poles = pm.poles.copy()
    j = int(np.argmin(np.abs(poles[-1] - poles[-1][np.argmax(poles[-1].real)])))
    jc = int(np.argmin(np.abs(poles[-1] - np.conj(poles[-1, j]))))
    assert j != jc and poles[-1, j].imag > 0
    poles[25:, [j, jc]] = poles[25:, [jc, j]]
    ax_f, ax_g = plot_campbell(PoleMap(speeds=SPEEDS, poles=poles, model=model), count=8)
    try:
        assert ax_f.get_ylim()[0] == 0.0
        drawn = _drawn(ax_f)
        assert min(np.nanmin(y) for _, y in drawn) >= 0.0
        # every speed still shows that mode's upper pole (reference: numpy eigvals)
        for i, s in enumerate(SPEEDS):
            ref = _reference_poles(model, s)
            up = ref[np.argmin(np.abs(ref - poles[i, j]))]
            want = abs(up.imag) / (2 * np.pi)
            assert any(np.isclose(y[i], want, rtol=1e-9) for x, y in drawn if x[i] == s), s
    finally:
        plt.close(ax_f.figure)
