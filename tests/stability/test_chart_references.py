"""The paper brake's stability chart over speed x mu against independent references.

References, none computed through the chart:

* every curve point is a crossing: the state matrix at that ``(speed, mu)`` is built here
  from the matrices typed from the model spec (:mod:`reference_crossings`, mpmath, not from
  brakectl) and LAPACK's eigenvalue nearest ``i 2 pi f`` has ``|Re|`` ~ 0 relative to ``|Im|``;
  a sample of points is also checked against the exact roots of the Hurwitz polynomial in mu
  at the point's speed (:mod:`exact_sweep`, Fractions; in ``t = tan(alpha / 2)`` for a chart
  with an alpha axis);
* the chart's crossings on its scan lines equal those of dense certified line scans
  (``critical_values`` at a fixed speed, ``critical_speeds`` at a fixed mu) to 1e-11 and those
  of the exact references (:mod:`exact_sweep` in mu, :func:`reference_crossings.reference_crossings`
  in speed, 50-digit roots of the Hurwitz polynomial in the speed);
* on lines between the scan lines, the curves cross as often as the exact references say;
* each region's unstable-pole count is the number of eigenvalues with ``Re > 0`` at its
  sample point, and on a grid of points the dense count changes between neighbours exactly
  where a curve passes between them.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from exact_sweep import TABLE1
from exact_sweep import reference_crossings as exact_crossings
from reference_crossings import reference_crossings, state_matrix

import brakectl

BOXES = {"wide": (("speed", 1.0, 100.0), ("mu", 0.05, 1.0)),
         "narrow": (("speed", 4.0, 10.0), ("mu", 0.05, 1.0))}
"""Two boxes: the issue's (its default scan lines at 1, 25.75, ... rad/s miss the curve, which
lies in 5.3..8.5 rad/s) and a narrow one whose lines of fixed speed cross it."""
POINT_RTOL = 1e-12
"""|Re| of the crossing eigenvalue at a curve point, relative to its |Im| (achieved: 1e-16)."""
LINE_RTOL = 1e-11
"""Crossings on scan lines and sampled points against the certified scans and the exact
roots (achieved: 2e-13)."""
CHORD = 1e-3
"""Polyline crossings between scan lines: relative to the range (achieved: 1.5e-4)."""


@pytest.fixture(scope="module", params=sorted(BOXES))
def chart(request):
    x, y = BOXES[request.param]
    return brakectl.stability_chart(brakectl.preset("paper"), x, y)


def box(chart):
    return ("speed", *chart.x_range), ("mu", *chart.y_range)


def spec_A(speed: float, mu: float) -> np.ndarray:
    return state_matrix({**TABLE1, "mu": mu}, "four_contact", speed)


def points(chart):
    for c in chart.curves:
        yield from zip(c.x, c.y, c.frequency_hz, strict=True)


def test_chart_has_one_curve_inside_the_box(chart):
    """The crossing set in both boxes is one curve from edge to edge: each line of fixed mu
    in the box meets it exactly once (the exact references in speed, below), so it is the
    graph of one continuous function of mu -- one component, traced once (no second curve
    repeating it)."""
    X, Y = box(chart)
    for mu in np.linspace(*Y[1:], 7):
        assert len(reference_crossings({**TABLE1, "mu": float(mu)}, "four_contact",
                                       *X[1:])) == 1
    assert len(chart.curves) == 1
    (c,) = chart.curves
    assert not c.closed and tuple(c.ends) == ("edge", "edge")
    for x, y, f in points(chart):
        assert X[1] <= x <= X[2] and Y[1] <= y <= Y[2]
        assert f > 0


def test_every_curve_point_is_a_crossing(chart):
    """At every curve point an eigenvalue of the spec's state matrix sits on the imaginary
    axis at the point's frequency."""
    worst_re, worst_f = 0.0, 0.0
    for x, y, f in points(chart):
        ev = np.linalg.eigvals(spec_A(float(x), float(y)))
        w = 2 * math.pi * f
        e = ev[np.argmin(np.abs(ev - 1j * w))]
        worst_re = max(worst_re, abs(e.real) / abs(e.imag))
        worst_f = max(worst_f, abs(abs(e.imag) - w) / w)
    assert worst_re <= POINT_RTOL
    assert worst_f <= POINT_RTOL


def test_curve_points_are_exact_roots_in_mu(chart):
    """A sample of curve points (about 12 per curve): the point's mu is a root of the exact
    Hurwitz polynomial in mu at the point's speed, at the same frequency."""
    for c in chart.curves:
        for i in np.unique(np.linspace(0, len(c.x) - 1, 12).astype(int)):
            x, y, f = float(c.x[i]), float(c.y[i]), float(c.frequency_hz[i])
            roots, _ = exact_crossings("mu", x, 0.0, 2.0)
            near = min(roots, key=lambda r: abs(r[0] - y))
            assert near[0] == pytest.approx(y, rel=LINE_RTOL)
            assert near[2] == pytest.approx(f, rel=LINE_RTOL)


def on_line(chart, axis: int, value: float) -> list[tuple[float, float]]:
    """Curve points lying on the scan line where coordinate ``axis`` is ``value``:
    ``[(other coordinate, frequency_hz)]``, sorted."""
    out = []
    for c in chart.curves:
        fixed, other = (c.x, c.y) if axis == 0 else (c.y, c.x)
        hit = np.abs(fixed - value) <= 1e-12 * max(abs(value), 1.0)
        out += list(zip(other[hit].tolist(), c.frequency_hz[hit].tolist(), strict=True))
    # a closed curve repeats its first point; one crossing is one point
    uniq = []
    for u, f in sorted(out):
        if not uniq or abs(u - uniq[-1][0]) > 1e-12 * max(abs(u), 1.0):
            uniq.append((u, f))
    return uniq


def assert_same(found, expected, span):
    assert len(found) == len(expected), (found, expected)
    for (u, f), (v, g) in zip(found, expected, strict=True):
        assert u == pytest.approx(v, rel=LINE_RTOL, abs=LINE_RTOL * span)
        assert f == pytest.approx(g, rel=LINE_RTOL)


def line_references(box_xy, axis: int, value: float) -> tuple[list, list]:
    """``(certified, exact)`` crossings ``[(other coordinate, frequency_hz)]`` on the line
    where coordinate ``axis`` is ``value``: a line of fixed speed (axis 0) is scanned in mu
    by ``critical_values`` and by the exact Hurwitz polynomial in mu; a line of fixed mu
    (axis 1) in speed by ``critical_speeds`` and by the 50-digit roots in the speed."""
    X, Y = box_xy
    paper = brakectl.preset("paper")
    if axis == 0:
        cv = brakectl.critical_values(paper, "mu", Y[1:], speed=value)
        exact, _ = exact_crossings("mu", value, *Y[1:])
        return [(c.value, c.frequency_hz) for c in cv], [(v, f) for v, _, f in exact]
    cs = brakectl.critical_speeds(paper.with_value("mu", value), X[1:])
    exact = reference_crossings({**TABLE1, "mu": value}, "four_contact", *X[1:])
    return ([(c.speed, c.frequency_hz) for c in cs],
            [(c.speed, c.frequency_hz) for c in exact])


@pytest.mark.parametrize("axis", [0, 1], ids=["fixed_speed", "fixed_mu"])
def test_crossings_on_scan_lines(chart, axis):
    """The chart's points on each of its scan lines are the crossings of the certified
    line scan and of the exact reference on that line (:func:`line_references`)."""
    xy = box(chart)
    lines = chart.lines[axis]
    assert len(lines) >= 2 and (min(lines), max(lines)) == xy[axis][1:]
    span = xy[1 - axis][2] - xy[1 - axis][1]
    for value in lines:
        found = on_line(chart, axis, value)
        certified, exact = line_references(xy, axis, value)
        assert_same(found, certified, span)
        assert_same(found, exact, span)


def polyline_crossings(chart, axis: int, value: float) -> list[float]:
    """Where the curves (as polylines) cross the line ``coordinate axis = value``: the other
    coordinate, by linear interpolation between the two curve points around it."""
    out = []
    for c in chart.curves:
        fixed, other = (c.x, c.y) if axis == 0 else (c.y, c.x)
        d = fixed - value
        for i in range(len(d) - 1):
            if d[i] == 0:
                out.append(float(other[i]))
            elif d[i] * d[i + 1] < 0:
                t = d[i] / (d[i] - d[i + 1])
                out.append(float(other[i] + t * (other[i + 1] - other[i])))
        if len(d) and d[-1] == 0 and not c.closed:
            out.append(float(other[-1]))
    return sorted(out)


def test_vertical_lines_between_scan_lines(chart):
    """Between the scan lines the curves cross a line of fixed speed as often as the exact
    polynomial in mu has crossings on it, each within the polyline's chord error."""
    X, Y = box(chart)
    for speed in (3.0, 5.6, 6.658, 7.3, 8.1, 9.5, 30.0):
        if not X[1] < speed < X[2]:
            continue
        exact, _ = exact_crossings("mu", speed, *Y[1:])
        found = polyline_crossings(chart, 0, speed)
        assert len(found) == len(exact), (speed, found, exact)
        for u, (v, _, _) in zip(found, exact, strict=True):
            assert abs(u - v) <= CHORD * (Y[2] - Y[1])


def test_horizontal_lines_between_scan_lines(chart):
    """The same for lines of fixed mu against the exact crossings in speed."""
    X, _ = box(chart)
    for mu in (0.1, 0.3, 0.55, 0.9):
        exact = reference_crossings({**TABLE1, "mu": mu}, "four_contact", *X[1:])
        found = polyline_crossings(chart, 1, mu)
        assert len(found) == len(exact), (mu, found, exact)
        for u, c in zip(found, exact, strict=True):
            assert abs(u - c.speed) <= CHORD * c.speed


def dense_count(speed: float, mu: float) -> int:
    return int(np.sum(np.linalg.eigvals(spec_A(speed, mu)).real > 0))


def test_region_counts_are_dense_counts(chart):
    """Each region's label is the dense unstable count at its sample point, and the labels
    are the counts seen on a grid of points (the paper brake: 0 and 2)."""
    X, Y = box(chart)
    assert len(chart.regions) == 2  # one curve from edge to edge cuts the box in two
    for r in chart.regions:
        assert r.unstable_poles == dense_count(r.x, r.y)
    grid = {dense_count(s, m) for s in np.geomspace(*X[1:], 15) for m in np.linspace(*Y[1:], 15)}
    assert {r.unstable_poles for r in chart.regions} == grid == {0, 2}
    assert sum(r.area for r in chart.regions) == pytest.approx(1.0, abs=0.05)


def test_counts_change_only_across_curves(chart):
    """On a grid of points along lines of fixed speed, the dense count changes between two
    neighbours exactly when an odd number of curve crossings lies between them (each
    crossing moves one pair: the count changes by 2)."""
    X, Y = box(chart)
    for s in np.geomspace(X[1] * 1.01, X[2] * 0.99, 9):
        cuts = polyline_crossings(chart, 0, float(s))
        mus = np.linspace(*Y[1:], 25)
        counts = [dense_count(float(s), float(m)) for m in mus]
        for a, b, na, nb in zip(mus, mus[1:], counts, counts[1:], strict=False):
            between = sum(a < u < b for u in cuts)
            assert (na != nb) == (between % 2 == 1), (s, a, b, na, nb, cuts)
            assert abs(na - nb) in (0, 2)


def test_chart_over_the_phase_angle():
    """A chart with the non-polynomial parameter alpha on an axis (speed 1..100 x alpha
    0.2..2.5 rad): a sample of curve points are exact roots of ``(1 + t^2)^4 D3`` in
    ``t = tan(alpha / 2)`` at the point's speed (:mod:`exact_sweep`), at the same
    frequency; the region labels are dense counts at their sample points."""
    paper = brakectl.preset("paper")
    ch = brakectl.stability_chart(paper, ("speed", 1.0, 100.0), ("alpha", 0.2, 2.5))
    assert ch.curves
    for c in ch.curves:
        for i in np.unique(np.linspace(0, len(c.x) - 1, 12).astype(int)):
            roots, _ = exact_crossings("alpha", float(c.x[i]), 0.05, 3.0)
            near = min(roots, key=lambda r: abs(r[0] - c.y[i]))
            assert near[0] == pytest.approx(float(c.y[i]), rel=LINE_RTOL)
            assert near[2] == pytest.approx(float(c.frequency_hz[i]), rel=LINE_RTOL)
    for r in ch.regions:
        A = state_matrix({**TABLE1, "alpha": r.y}, "four_contact", r.x)
        assert r.unstable_poles == int(np.sum(np.linalg.eigvals(A).real > 0))
