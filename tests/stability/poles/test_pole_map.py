"""Poles over speed (``pole_map``) and branch tracking (``track_branches``).

References: the roots of the characteristic quartic at every speed, the Routh-Hurwitz
critical speed found by bisection (both in ``conftest``), and smooth curves of known
shape for the tracker.
"""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

import brakectl

ALPHAS = {"pi/6": math.pi / 6, "pi/4": math.pi / 4, "pi/3": math.pi / 3, "pi/2": math.pi / 2}
CASES = [("four_contact", a) for a in ALPHAS.values()] + [("two_contact", math.pi / 6)]
CASE_IDS = [*ALPHAS, "two-contact"]


def _crossing(pm: brakectl.PoleMap) -> float:
    """First speed where the growth rate turns positive, by linear interpolation."""
    g = pm.growth_rate.max(axis=1)
    (idx,) = np.nonzero((g[:-1] < 0) & (g[1:] > 0))
    assert idx.size == 1, idx
    i = idx[0]
    return float(pm.speeds[i] - g[i] * (pm.speeds[i + 1] - pm.speeds[i]) / (g[i + 1] - g[i]))


# -- the data object -------------------------------------------------------------------


GROWTH_RTOL = 3e-11
"""Each growth rate against the 40-digit quartic roots, relative to itself (largest measured:
1.25e-11, two-contact brake; frequencies 1.2e-15 of |lambda|)."""


def test_shape_speeds_and_params(paper):
    speeds = np.linspace(1.0, 20.0, 25)
    pm = brakectl.pole_map(paper, speeds)
    assert isinstance(pm, brakectl.PoleMap)
    assert pm.poles.shape == (25, 4)
    assert np.iscomplexobj(pm.poles)
    np.testing.assert_array_equal(pm.speeds, speeds)
    assert pm.model == paper
    assert pm.growth_rate.shape == pm.frequency_hz.shape == (25, 4)


@pytest.mark.parametrize(("model", "which"), [("four_contact", "TABLE1"), ("four_contact", "ODD"),
                                              ("two_contact", "TABLE1")],
                         ids=["paper", "odd", "two-contact"])
def test_poles_at_each_speed_are_the_quartic_roots(spec, model, which):
    values = getattr(spec, which)
    speeds = np.geomspace(0.1, 300.0, 30)
    pm = brakectl.pole_map(spec.params(values, model), speeds)
    for s, row in zip(pm.speeds, pm.poles, strict=True):
        roots = spec.roots(values, s, model)
        spec.assert_same_poles(row, roots, rtol=GROWTH_RTOL)
        assert pm.growth_rate[list(pm.speeds).index(s)].max() == pytest.approx(
            roots.real.max(), rel=GROWTH_RTOL)
    np.testing.assert_allclose(pm.frequency_hz, pm.poles.imag / (2 * np.pi), rtol=1e-15)


def test_unsorted_input_is_sorted(spec, paper):
    rng = np.random.default_rng(7)
    speeds = rng.permutation(np.linspace(0.5, 30.0, 12))
    pm = brakectl.pole_map(paper, speeds)
    np.testing.assert_array_equal(pm.speeds, np.sort(speeds))
    for s, row in zip(pm.speeds, pm.poles, strict=True):
        spec.assert_same_poles(row, spec.roots(spec.TABLE1, s), rtol=GROWTH_RTOL)


def test_single_speed(spec, paper):
    pm = brakectl.pole_map(paper, 5.0)
    assert pm.poles.shape == (1, 4)
    spec.assert_same_poles(pm.poles[0], spec.roots(spec.TABLE1, 5.0), rtol=GROWTH_RTOL)


def test_to_csv_holds_the_poles(spec, paper, tmp_path):
    pm = brakectl.pole_map(paper, [2.0, 8.0])
    path = tmp_path / "pm.csv"
    pm.to_csv(path)
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 8
    for s in (2.0, 8.0):
        got = [complex(float(r["re_1_s"]), float(r["im_rad_s"]))
               for r in rows if float(r["speed_rad_s"]) == s]
        spec.assert_same_poles(got, spec.roots(spec.TABLE1, s), rtol=GROWTH_RTOL)
        for r in rows:
            assert float(r["frequency_hz"]) == pytest.approx(float(r["im_rad_s"]) / (2 * np.pi))


# -- continuity of branches -----------------------------------------------------------------


@pytest.mark.parametrize(("model", "alpha"), CASES, ids=CASE_IDS)
def test_branches_are_continuous_in_speed(spec, model, alpha):
    params = spec.params(dict(spec.TABLE1, alpha=alpha), model)
    speeds = np.geomspace(0.2, 80.0, 600)
    pm = brakectl.pole_map(params, speeds)
    P = pm.poles
    jump = np.abs(np.diff(P, axis=0)).max()
    # distance between distinct branches at each speed
    gaps = np.abs(P[:, :, None] - P[:, None, :])
    gaps[:, np.arange(4), np.arange(4)] = np.inf
    separation = gaps.min()
    assert jump < 0.05 * separation, (jump, separation)
    # every branch stays in its half-plane, and conjugate pairs stay paired
    assert np.all(np.sign(P.imag) == np.sign(P[:1].imag))
    upper = P[:, P[0].imag > 0]
    lower = P[:, P[0].imag < 0]
    assert upper.shape[1] == 2 == lower.shape[1]
    assert spec.set_distance(upper[-1], np.conj(lower[-1])) < 1e-6


def test_low_speed_branches_pass_close_and_stay_apart(spec, paper):
    # below ~1 rad/s the friction damping mu h^2 N0/(2 r speed) dominates: growth rates of
    # the two upper branches move fast; tracking must not swap them where they come close
    speeds = np.geomspace(0.01, 1.0, 300)
    pm = brakectl.pole_map(paper, speeds)
    P = pm.poles[:, pm.poles[0].imag > 0]
    steps = np.abs(np.diff(P, axis=0))
    between = np.abs(P[:, 0] - P[:, 1])
    assert steps.max() < 0.25 * between.min()
    for s, row in zip(pm.speeds[::30], pm.poles[::30], strict=True):
        spec.assert_same_poles(row, spec.roots(spec.TABLE1, s), rtol=GROWTH_RTOL)


# -- the crossing into the right half-plane --------------------------------------------------


@pytest.mark.parametrize(("model", "alpha"), CASES, ids=CASE_IDS)
def test_growth_rate_changes_sign_at_hurwitz_critical_speed(spec, model, alpha):
    values = dict(spec.TABLE1, alpha=alpha)
    wc = spec.critical_speed(values, model)
    params = spec.params(values, model)
    pm = brakectl.pole_map(params, wc * np.array([0.5, 0.99, 0.999, 1.001, 1.01, 2.0]))
    assert np.all(pm.growth_rate[:3].max(axis=1) < 0)
    assert np.all(pm.growth_rate[3:].max(axis=1) > 0)
    # exactly one conjugate pair is unstable above the crossing, as the quartic says
    roots = spec.roots(values, wc * 1.01, model)
    assert np.sum(pm.poles[4].real > 0) == np.sum(roots.real > 0) == 2


def test_paper_reference_critical_speed(spec, paper):
    # the package's own crossing, from a pole map, is the spec's 6.658 rad/s ...
    pm = brakectl.pole_map(paper, np.linspace(6.0, 7.0, 201))
    w = _crossing(pm)
    assert f"{w:.4g}" == "6.658"
    # ... the Hurwitz determinant of the characteristic quartic changes sign across it ...
    assert spec.hurwitz_at(spec.TABLE1, w * (1 - 1e-4)) > 0
    assert spec.hurwitz_at(spec.TABLE1, w * (1 + 1e-4)) < 0
    # ... and it agrees with the bisection on the Hurwitz determinant, to the error of linear
    # interpolation on a 5 mrad/s grid (3.8e-8 measured)
    assert w == pytest.approx(spec.critical_speed(spec.TABLE1), rel=1e-7)


def test_stable_below_and_unstable_above_over_a_wide_range(spec, paper):
    wc = spec.critical_speed(spec.TABLE1)
    speeds = np.concatenate([np.geomspace(0.01, wc * 0.999, 40), np.geomspace(wc * 1.001, 1e4, 40)])
    pm = brakectl.pole_map(paper, speeds)
    expected_stable = np.array([spec.hurwitz_stable(spec.TABLE1, s) for s in pm.speeds])
    np.testing.assert_array_equal(pm.growth_rate.max(axis=1) < 0, expected_stable)
    assert expected_stable[:40].all() and not expected_stable[40:].any()


def test_larger_alpha_lowers_the_critical_speed(spec):
    speeds = np.linspace(1.0, 12.0, 1101)
    crossings = []
    for alpha in ALPHAS.values():
        values = dict(spec.TABLE1, alpha=alpha)
        w = _crossing(brakectl.pole_map(spec.params(values), speeds))
        # linear interpolation on a 10 mrad/s grid: 1.7e-6 measured (pi/2)
        assert w == pytest.approx(spec.critical_speed(values), rel=3e-6)
        crossings.append(w)
    assert all(a > b for a, b in zip(crossings, crossings[1:], strict=False)), crossings


def test_two_contact_crossing(spec, two_contact):
    w = _crossing(brakectl.pole_map(two_contact, np.linspace(10.0, 60.0, 1001)))
    # linear interpolation on a 50 mrad/s grid: 6.1e-7 measured
    assert w == pytest.approx(spec.critical_speed(spec.TABLE1, "two_contact"), rel=1.5e-6)
    assert spec.hurwitz_at(spec.TABLE1, w * (1 - 1e-3), "two_contact") > 0
    assert spec.hurwitz_at(spec.TABLE1, w * (1 + 1e-3), "two_contact") < 0


# -- invalid speeds ------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("speeds", "why"),
    [
        ([1.0, 0.0, 2.0], "> 0"),
        ([-1.0], "> 0"),
        (0.0, "> 0"),
        ([1.0, math.nan], "finite"),
        ([math.inf, 1.0], "finite"),
        ([], "no speeds"),
        ("fast", "number"),
    ],
    ids=["contains-zero", "negative", "scalar-zero", "nan", "inf", "empty", "str"],
)
def test_invalid_speeds_raise(paper, speeds, why):
    with pytest.raises(ValueError, match="speed") as exc:
        brakectl.pole_map(paper, speeds)
    assert why in str(exc.value)
    if why == "> 0":
        assert "standstill" in str(exc.value)


# -- track_branches --------------------------------------------------------------------------


def _curves(m: int, steps: int) -> np.ndarray:
    """``m`` smooth complex curves that wander, come close, and cross in real part."""
    t = np.linspace(0.0, 1.0, steps)[:, None]
    j = np.arange(m)[None, :]
    return (
        np.cos(2 * np.pi * t + j)  # real parts cross each other
        + 1j * (j + 0.3 * np.sin(3 * np.pi * t + 0.5 * j))  # imaginary parts stay apart
        + 0.2 * t**2 * (j % 3)
    )


def _scramble(curves: np.ndarray, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.array([row[rng.permutation(row.size)] for row in curves])


@pytest.mark.parametrize("m", [2, 4, 6, 8, 11], ids=lambda m: f"m={m}")
@pytest.mark.parametrize("seed", [0, 1, 2023])
def test_track_branches_unscrambles(m, seed):
    true = _curves(m, 200)
    scrambled = _scramble(true, seed)
    out = track_out = brakectl.track_branches(scrambled)
    assert out.shape == true.shape
    # the first row is kept as given; each column then follows one true curve throughout
    np.testing.assert_array_equal(track_out[0], scrambled[0])
    which = [int(np.argmin(np.abs(true[0] - z))) for z in scrambled[0]]
    np.testing.assert_array_equal(out, true[:, which])


def test_track_branches_beats_sorting():
    # sorted by real part the columns would jump where real parts cross; tracked they don't
    true = _curves(4, 300)
    scrambled = _scramble(true, 5)
    by_real = np.take_along_axis(scrambled, np.argsort(scrambled.real, axis=1), axis=1)
    assert np.abs(np.diff(by_real, axis=0)).max() > 0.5  # the naive order jumps
    out = brakectl.track_branches(scrambled)
    step = np.abs(np.diff(true, axis=0)).max()
    assert np.abs(np.diff(out, axis=0)).max() <= step * (1 + 1e-12)


def test_track_branches_keeps_input_and_handles_short_input():
    true = _curves(4, 50)
    scrambled = _scramble(true, 3)
    copy = scrambled.copy()
    brakectl.track_branches(scrambled)
    np.testing.assert_array_equal(scrambled, copy)  # input not modified
    one = brakectl.track_branches(scrambled[:1])
    np.testing.assert_array_equal(one, scrambled[:1])
    assert one is not scrambled


# From the outside review of issue 8 (formerly tests/test_review_issue8.py):
def test_pole_map_repr_says_where_it_is_unstable():
    # the paper brake: destabilising at 6.658 rad/s, stabilising at 1.076e5 rad/s (the
    # crossings of test_critical_speed); "unstable from" only if it stays unstable
    p = brakectl.preset("paper")
    assert "unstable from 10 rad/s" in repr(brakectl.pole_map(p, [1.0, 10.0, 100.0]))
    text = repr(brakectl.pole_map(p, [1.0, 10.0, 1e6]))
    assert "unstable at 1 of 3 speeds, first 10 rad/s" in text
    assert repr(brakectl.pole_map(p, 5.0)).startswith("PoleMap(5 rad/s x 4 poles, stable")
