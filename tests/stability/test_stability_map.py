"""Stability map against independent paths: per-point eigenvalues and the Hurwitz test."""

import csv

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import brakectl  # noqa: E402
from brakectl.stability.stability_map import stability_map  # noqa: E402

PAPER = brakectl.preset("paper")


def quartic(params, speed):
    """Coefficients (highest first) of det(lambda^2 M + lambda C + K), from the spec's entries."""
    b = params.brake
    c, s = 1 + np.cos(b.alpha), np.sin(b.alpha)
    C = [[b.mu * b.h**2 * b.N0 / (2 * b.r * speed) + b.d_t + 2 * b.d * b.r**2 * c, speed * b.I_D3],
         [-speed * b.I_D3 - 2 * b.d * (b.mu * b.r * b.h + b.r**2 * s), b.d_t]]
    K = [[b.k_t + 2 * b.N0 * b.h + 2 * b.k * b.r**2 * c, b.mu * b.h**2 * b.N0 / (2 * b.r)],
         [-2 * b.mu * b.r * b.N0 * c - 2 * b.k * b.r * (b.mu * b.h + b.r * s),
          b.k_t + 2 * b.N0 * (b.h + b.mu**2 * b.h + b.r * b.mu * s)]]
    M = [[b.I_D1, 0.0], [0.0, b.I_D2]]
    P = [[np.array([M[i][j], C[i][j], K[i][j]]) for j in range(2)] for i in range(2)]
    return np.polysub(np.polymul(P[0][0], P[1][1]), np.polymul(P[0][1], P[1][0]))


def hurwitz_stable(params, speed) -> bool:
    a4, a3, a2, a1, a0 = quartic(params, speed)
    positive = min(a4, a3, a2, a1, a0) > 0
    return bool(positive and a3 * a2 * a1 - a4 * a1**2 - a0 * a3**2 > 0)


def hurwitz_crossings(params, lo, hi, n=4000):
    """Speeds in [lo, hi] where the Hurwitz verdict flips, each bisected to 1e-12 relative."""
    grid = np.geomspace(lo, hi, n)
    verdict = np.array([hurwitz_stable(params, s) for s in grid])
    out = []
    for i in np.nonzero(verdict[:-1] != verdict[1:])[0]:
        a, b = grid[i], grid[i + 1]
        va = verdict[i]
        while b - a > 1e-12 * b:
            m = 0.5 * (a + b)
            if hurwitz_stable(params, m) == va:
                a = m
            else:
                b = m
        out.append(0.5 * (a + b))
    return np.array(out)


@pytest.fixture(scope="module")
def mu_map():
    speeds = np.geomspace(1.0, 40.0, 600)
    mus = np.linspace(0.1, 0.6, 26)
    return stability_map(PAPER, "mu", mus, speeds)


def test_shape_and_axes(mu_map):
    assert mu_map.growth_rate.shape == (26, 600)
    assert mu_map.frequency_hz.shape == (26, 600)
    assert mu_map.name == "mu" and mu_map.unit == "-"


@pytest.mark.parametrize("name, values", [
    ("mu", np.linspace(0.1, 0.6, 7)),
    ("k", np.geomspace(1e5, 1e8, 5)),
    ("alpha", np.linspace(0.3, np.pi / 2, 4)),
], ids=["mu", "k", "alpha"])
def test_values_equal_per_point_eigenvalues(spec, name, values):
    """Each cell against the roots of the spec's characteristic quartic (mpmath, 40 digits),
    not against brakectl's own state matrix: the growth rate relative to itself, the
    frequency relative to itself (measured: 1.3e-11 and 1e-15)."""
    speeds = np.geomspace(0.5, 100.0, 9)
    sm = stability_map(PAPER, name, values, speeds)
    for i, v in enumerate(values):
        vals = dict(spec.TABLE1, **{name: float(v)})
        for j, s in enumerate(speeds):
            ev = spec.roots(vals, float(s))
            k = np.argmax(ev.real)
            assert sm.growth_rate[i, j] == pytest.approx(ev.real[k], rel=3e-11, abs=0)
            assert sm.frequency_hz[i, j] == pytest.approx(abs(ev.imag[k]) / (2 * np.pi),
                                                          rel=1e-13, abs=0)


def test_zero_contour_matches_hurwitz_bisection(mu_map):
    crossings = mu_map.zero_crossings()
    for i in (0, 8, 16, 25):  # mu = 0.1, 0.26, 0.42, 0.6
        p = PAPER.with_value("mu", float(mu_map.values[i]))
        exact = hurwitz_crossings(p, mu_map.speeds[0], mu_map.speeds[-1])
        assert len(exact) >= 1
        # the map's zero crossings interpolate on a 0.6 % speed grid: 2.7e-6 measured
        assert crossings[i] == pytest.approx(exact, rel=6e-6)


def test_paper_reference_critical_speed():
    # spec: paper preset, alpha = pi/6 -> critical speed 6.658 rad/s
    sm = stability_map(PAPER, "mu", [0.25, 0.3, 0.35], np.geomspace(5.0, 9.0, 800))
    (crit,) = sm.zero_crossings()[1]
    assert crit == pytest.approx(6.658, abs=5e-4)


def test_drawn_zero_contour_lies_on_hurwitz_boundary(mu_map):
    ax = mu_map.plot()
    (cs,) = [c for c in ax.collections if hasattr(c, "levels") and list(c.levels) == [0.0]]
    vertices = np.concatenate([p.vertices for p in cs.get_paths()])
    assert len(vertices) > 20
    for mu, speed in vertices[:: max(1, len(vertices) // 8)]:
        exact = hurwitz_crossings(PAPER.with_value("mu", float(mu)), 1.0, 40.0, n=400)
        assert np.min(np.abs(exact - speed)) < 2e-3 * speed
    plt.close(ax.figure)


def test_to_csv(mu_map, tmp_path):
    path = tmp_path / "map.csv"
    mu_map.to_csv(path)
    with path.open(newline="") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["mu", "speed_rad_s", "growth_rate_1_s", "frequency_hz"]
    assert len(rows) == 1 + 26 * 600
    v, s, g, f = map(float, rows[1 + 3 * 600 + 17])
    assert (v, s, g, f) == (mu_map.values[3], mu_map.speeds[17], mu_map.growth_rate[3, 17],
                            mu_map.frequency_hz[3, 17])


@pytest.mark.parametrize("speeds, name, values, match", [
    ([0.0, 1.0], "mu", [0.1, 0.2], "speed"),
    ([-1.0, 1.0], "mu", [0.1, 0.2], "speed"),
    ([1.0, 2.0], "nope", [0.1, 0.2], "unknown parameter 'nope'"),
    ([1.0, 2.0], "mu", [-0.1, 0.2], "mu"),
    ([2.0, 1.0], "mu", [0.1, 0.2], "increasing"),
    ([1.0, 2.0], "mu", [0.2], "at least 2"),
], ids=["zero-speed", "negative-speed", "unknown-name", "mu-out-of-range", "unsorted",
        "one-value"])
def test_bad_input(speeds, name, values, match):
    with pytest.raises(ValueError, match=match):
        stability_map(PAPER, name, values, speeds)
