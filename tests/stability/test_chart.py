"""Stability charts (brakectl.stability_chart) against independent references.

References:
- the paper brake: the state matrix typed from model spec section 1 and its exact crossing
  speeds from the Hurwitz polynomial in 50-digit arithmetic (``tests/reference_crossings.py``,
  no brakectl): every curve point is checked on dense eigenvalues of that matrix, the
  chart's crossings of lines of fixed friction against the exact crossing speeds there, and
  each region's count against the eigenvalues at its point and at random points;
- a first-order family whose crossing set is two ellipses (``tests/isola_model.py``, a
  closed form): curve points on the ellipses, closed curves, the small one met by no scan
  line (found by the raster check and the lines it adds), counts 0 / 2 / 4;
- the Hoffmann-type 2-DOF mode-coupling model (mass on a belt, two inclined springs, a
  contact spring, friction force mu k3 y; Hoffmann et al. 2002): its Hurwitz determinant is
  linear in the friction coefficient, so the critical friction at each damping has a closed
  form, typed here.
"""

from __future__ import annotations

import json
import math

import isola_model
import numpy as np
import pytest
import reference_crossings as ref

import brakectl
from brakectl.stability.certification import CertificationError
from brakectl.stability.engines.crossing_curve import Plane, Tracer

PAPER = {k: getattr(brakectl.preset("paper").brake, k) for k in ref.BRAKE_KEYS}


def _on_axis_gap(A, f_hz):
    """Distance (relative to the spectrum's size) from i 2 pi f to the nearest eigenvalue."""
    ev = np.linalg.eigvals(A)
    return np.min(np.abs(ev - 2j * np.pi * f_hz)) / max(np.abs(ev).max(), 1.0)


# --- the continuation alone (certified seeds from critical_speeds) ------------------------


def test_tracer_follows_a_closed_ellipse_through_its_fold_points():
    """Seeded at a crossing of the line g = 1.1, the curve turns through the ellipse's four
    folds (dg/ds = 0 and ds/dg = 0) and closes; every point on sigma1 = 0."""
    fam = isola_model.family()
    plane = Plane(fam, ("speed", 1.0, 10.0), ("g", -1.0, 3.2))
    tracer = Tracer(plane, (np.linspace(0, 1, 5), np.linspace(0, 1, 5)))
    cs = brakectl.critical_speeds(fam.with_value("g", 1.1), (1.0, 10.0))
    assert len(cs) == 2  # the ellipse at g = 1.1: s = 5 -+ 2 sqrt(1 - 0.01)
    start = tracer.seed(cs[0].speed, 1.1, 2 * math.pi * cs[0].frequency_hz, 1)
    curve = tracer.trace(start)
    assert curve.closed
    X = np.array([p.X for p in curve.points])
    Y = np.array([p.Y for p in curve.points])
    s, g = plane.from_box(X, Y)
    assert np.max(np.abs(isola_model.sigma(s, g)[0])) < 1e-9
    assert s.min() < 3.01 and s.max() > 6.99 and g.min() < 0.01 and g.max() > 1.99
    f = np.array([p.omega for p in curve.points]) / (2 * math.pi)
    assert np.allclose(f, 10.0, rtol=1e-9)


def test_tracer_meets_the_lines_of_fixed_friction_at_the_exact_crossing_speeds():
    """The paper brake's curve from the crossing at mu = 0.75 passes every other line of
    fixed mu at the speed of the exact (50-digit Hurwitz) crossing there."""
    p = brakectl.preset("paper")
    plane = Plane(p, ("speed", 1.0, 100.0), ("mu", 0.0, 1.5))
    mus = np.linspace(0.0, 1.5, 5)
    tracer = Tracer(plane, (np.linspace(0, 1, 5), np.linspace(0, 1, 5)))
    exact = ref.reference_crossings({**PAPER, "mu": 0.75}, "four_contact", 1.0, 100.0)
    start = tracer.seed(exact[0].speed, 0.75, exact[0].omega, 1)
    curve = tracer.trace(start)
    assert curve.ends == ("edge", "edge")
    on_lines = {h.line: h.point for h in curve.hits if h.axis == 1}
    assert sorted(on_lines) == [0, 1, 3, 4]
    for k, pt in on_lines.items():
        speed = float(plane.from_box(pt.X, pt.Y)[0])
        cr = ref.reference_crossings({**PAPER, "mu": float(mus[k])}, "four_contact", 1.0, 100.0)
        assert len(cr) == 1
        assert abs(speed - cr[0].speed) <= 1e-9 * cr[0].speed
        assert abs(pt.omega - cr[0].omega) <= 1e-9 * cr[0].omega


# --- charts --------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def paper_chart():
    return brakectl.stability_chart(brakectl.preset("paper"), ("speed", 1.0, 100.0),
                                    ("mu", 0.0, 1.5))


def test_paper_chart_every_point_is_on_the_imaginary_axis(paper_chart):
    """Each point: an eigenvalue of the spec's state matrix at (speed, mu) within 1e-9 of
    i 2 pi f (relative to the spectrum), f the point's frequency."""
    (curve,) = paper_chart.curves
    gaps = [_on_axis_gap(ref.state_matrix({**PAPER, "mu": float(m)}, "four_contact", float(s)),
                         f) for s, m, f in zip(curve.x, curve.y, curve.frequency_hz, strict=True)]
    assert max(gaps) < 1e-9
    assert curve.x.size > 20 and curve.ends == ("edge", "edge")


def test_paper_chart_crossings_on_lines_match_the_exact_crossing_speeds(paper_chart):
    """On its scan lines of fixed mu the curve passes at the exact crossing speed; between
    them (mu = 0.2, 0.6, 1.3) the polyline is within 1e-3 of it."""
    (curve,) = paper_chart.curves
    for mu in paper_chart.lines[1]:
        exact = ref.reference_crossings({**PAPER, "mu": mu}, "four_contact", 1.0, 100.0)
        at = np.flatnonzero(curve.y == mu)
        assert len(exact) == 1 and at.size == 1
        assert abs(curve.x[at[0]] - exact[0].speed) <= 1e-9 * exact[0].speed
    order = np.argsort(curve.y)
    for mu in (0.2, 0.6, 1.3):
        exact = ref.reference_crossings({**PAPER, "mu": mu}, "four_contact", 1.0, 100.0)
        s = np.interp(mu, curve.y[order], curve.x[order])
        assert abs(s - exact[0].speed) <= 1e-3 * exact[0].speed


def test_paper_chart_region_counts_match_dense_eigenvalues(paper_chart):
    regions = paper_chart.regions
    assert sorted(r.unstable_poles for r in regions) == [0, 2]
    for r in regions:
        assert ref.unstable_count({**PAPER, "mu": r.y}, "four_contact", r.x) == r.unstable_poles
    xs, ys, poles = paper_chart.raster
    rng = np.random.default_rng(3)
    (curve,) = paper_chart.curves
    for i, j in rng.integers(0, len(xs), size=(40, 2)):
        near = np.min(np.hypot((curve.x - xs[i]) / 99.0, (curve.y - ys[j]) / 1.5))
        if near < 0.02:
            continue  # within a raster cell of the curve
        count = ref.unstable_count({**PAPER, "mu": float(ys[j])}, "four_contact", float(xs[i]))
        assert poles[i, j] == count


def test_alpha_chart_on_a_log_speed_axis_matches_the_exact_crossings():
    """Fig. 11's plane, alpha 0..pi x speed 0.1..1e4 rad/s (log axis): on every scan line
    of fixed alpha the curves pass at the exact (50-digit Hurwitz) crossing speeds, and
    nowhere else; every point is on the spec's imaginary axis."""
    ch = brakectl.stability_chart(brakectl.preset("paper"), ("alpha", 0.0, math.pi),
                                  ("speed", 0.1, 1e4), log=("speed",))
    assert ch.log == (False, True)
    for a in ch.lines[0]:
        exact = ref.reference_crossings({**PAPER, "alpha": a}, "four_contact", 0.1, 1e4)
        got = sorted(float(c.y[i]) for c in ch.curves for i in np.flatnonzero(c.x == a))
        assert len(got) == len(exact)
        for s, e in zip(got, sorted(e.speed for e in exact), strict=True):
            assert abs(s - e) <= 1e-9 * e
    for c in ch.curves:
        for a, s, f in zip(c.x, c.y, c.frequency_hz, strict=True):
            A = ref.state_matrix({**PAPER, "alpha": float(a)}, "four_contact", float(s))
            assert _on_axis_gap(A, f) < 1e-9


def test_a_component_no_scan_line_meets_is_found_by_the_raster_check():
    """The small ellipse (s 8.3..8.7, g 2.5..2.7) lies inside one cell of the 5 x 5 lines: the
    raster's count there disagrees, lines are added through it and both ellipses are
    traced, closed, on their closed forms; counts 2 outside, 0 inside, 4 in the small one."""
    ch = brakectl.stability_chart(isola_model.family(), ("speed", 1.0, 10.0), ("g", -1.0, 3.2))
    assert len(ch.curves) == 2 and all(c.closed for c in ch.curves)
    assert len(ch.lines[0]) == 6 and len(ch.lines[1]) == 6  # one line added per axis
    big, small = sorted(ch.curves, key=lambda c: c.frequency_hz[0])
    assert np.max(np.abs(isola_model.sigma(big.x, big.y)[0])) < 1e-9
    assert np.max(np.abs(isola_model.sigma(small.x, small.y)[1])) < 1e-9
    assert np.allclose(small.frequency_hz, 20.0, rtol=1e-9)
    for r in ch.regions:
        assert isola_model.unstable_count(r.x, r.y) == r.unstable_poles
    assert sorted(r.unstable_poles for r in ch.regions) == [0, 2, 4]


def _hoffmann(cx: float = 1.0):
    """Hoffmann-type model: m = 1 kg, k1 = 1e6 N/m at 30 deg, k2 = 5e5 N/m at 150 deg,
    contact spring k3 = 1e6 N/m; friction force mu k3 y on the tangential DOF; dampers
    c_x (fixed) and c_y (a factor)."""
    k1, k2, k3 = 1e6, 5e5, 1e6
    a1, a2 = math.radians(30), math.radians(150)
    k11 = k1 * math.cos(a1) ** 2 + k2 * math.cos(a2) ** 2
    k12 = k1 * math.cos(a1) * math.sin(a1) + k2 * math.cos(a2) * math.sin(a2)
    k22 = k1 * math.sin(a1) ** 2 + k2 * math.sin(a2) ** 2 + k3
    fam = brakectl.SpeedFamily.from_terms(
        {"M": np.eye(2), "K0": np.array([[k11, k12], [k12, k22]]), "C0": np.diag([cx, 0.0])},
        factors={"friction": {"K0": np.array([[0.0, -k3], [0.0, 0.0]])},
                 "c_y": {"C0": np.diag([0.0, 1.0])}},
        parameters={"friction": 0.3, "c_y": 1.0})
    return fam, (k11, k12, k22, k3)


def _hoffmann_critical_friction(cx, cy, k):
    """Zero of the Hurwitz determinant a3 a2 a1 - a4 a1^2 - a0 a3^2 (m = 1): only a0 =
    k11 k22 - k12 (k12 - mu k3) depends on mu, linearly."""
    k11, k12, k22, k3 = k
    a4, a3 = 1.0, cx + cy
    a2 = k11 + k22 + cx * cy
    a1 = cx * k22 + cy * k11
    a00 = k11 * k22 - k12**2
    return (a3 * a2 * a1 - a4 * a1**2 - a00 * a3**2) / (a3**2 * k12 * k3)


def test_hoffmann_chart_critical_friction_over_damping_matches_the_hurwitz_closed_form():
    """A chart of two parameters of a speed-independent model (no speed needed): its curve
    is mu_c(c_y) of the closed form at every point, through the fold near c_y = c_x."""
    fam, k = _hoffmann()
    ch = brakectl.stability_chart(fam, ("friction", 0.0, 1.0), ("c_y", 0.05, 5.0))
    assert ch.speed is None
    (curve,) = ch.curves
    mu = np.array([_hoffmann_critical_friction(1.0, cy, k) for cy in curve.y])
    assert np.max(np.abs(curve.x - mu)) < 1e-9
    assert sorted(r.unstable_poles for r in ch.regions) == [0, 2]


def test_bad_input_is_a_one_line_value_error():
    p = brakectl.preset("paper")
    with pytest.raises(ValueError, match="unknown|no field|not a"):
        brakectl.stability_chart(p, ("speed", 1, 100), ("nonsense", 0, 1))
    with pytest.raises(ValueError, match="lo < hi"):
        brakectl.stability_chart(p, ("speed", 1, 100), ("mu", 1, 0))
    with pytest.raises(ValueError, match="speed is an axis"):
        brakectl.stability_chart(p, ("speed", 1, 100), ("mu", 0, 1), speed=10.0)
    with pytest.raises(ValueError, match="give speed="):
        brakectl.stability_chart(p, ("mu", 0, 1), ("k", 1e6, 1e7))
    with pytest.raises(ValueError, match="lines"):
        brakectl.stability_chart(p, ("speed", 1, 100), ("mu", 0, 1), lines=1)
    fam, _ = _hoffmann()
    with pytest.raises(ValueError, match="does not depend on the speed"):
        brakectl.stability_chart(fam, ("speed", 1, 100), ("friction", 0, 1))


def test_result_exports(paper_chart, tmp_path):
    d = json.loads(json.dumps(paper_chart.to_dict()))
    assert d["x"] == {"name": "speed", "range": [1.0, 100.0], "unit": "rad/s", "log": False}
    assert d["y"]["name"] == "mu" and d["speed"] is None
    assert len(d["curves"][0]["x"]) == len(paper_chart.curves[0].x)
    assert {r["unstable_poles"] for r in d["regions"]} == {0, 2}
    path = tmp_path / "chart.csv"
    paper_chart.to_csv(path)
    rows = path.read_text().splitlines()
    assert rows[0] == "curve,speed_rad_s,mu,frequency_hz"
    assert len(rows) == 1 + len(paper_chart.curves[0].x)
    assert "1 curve" in paper_chart.summary and "each on a traced curve" in paper_chart.summary


def test_cli_chart(tmp_path, capsys):
    from brakectl.cli import main

    png, csv = tmp_path / "chart.png", tmp_path / "chart.csv"
    assert main(["chart", "--preset", "paper", "--x", "speed=1:100", "--y", "mu=0:1.5",
                 "--json", "--plot", str(png), "--csv", str(csv)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["y"]["name"] == "mu" and len(out["curves"]) == 1
    assert png.stat().st_size > 10_000 and csv.read_text().startswith("curve,speed_rad_s,mu")
    assert main(["chart", "--preset", "paper", "--x", "speed=1:100", "--y", "bogus=0:1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "bogus" in err
    assert main(["chart", "--preset", "paper", "--x", "speed=1:100", "--y", "mu=0:1.5",
                 "--speed", "5"]) == 2
    assert main(["chart", "--preset", "paper", "--x", "speed", "--y", "mu=0:1.5"]) == 2
    capsys.readouterr()
    assert main(["chart", "--preset", "paper", "--x", "speed=1:100", "--y", "mu=0:1.5",
                 "--logx", "--set", "alpha=45deg", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["x"]["log"] and abs(min(out["curves"][0]["x"]) - 2.935) < 1e-3  # alpha = pi/4


def test_uncertified_when_a_line_scan_cannot_be_certified():
    """An undamped model (no C0, C1) cannot be certified on a line: a CertificationError
    (exit status 1 on the CLI), not a chart."""
    fam, _ = _hoffmann(cx=0.0)
    with pytest.raises(CertificationError):
        brakectl.stability_chart(fam.with_value("c_y", 0.0), ("friction", 0.0, 1.0),
                                 ("c_y", 0.0, 1.0))


def test_analysis_and_benchmark_scripts_run(monkeypatch, tmp_path):
    """Smoke run of analyses/fig_critical_friction.py (one alpha) and benchmark_chart.py
    (quick): they write their figures and data; the analysis's Hoffmann curve is the closed
    form (its own check, printed)."""
    import importlib
    from pathlib import Path

    import matplotlib.pyplot as plt

    monkeypatch.syspath_prepend(str(Path(__file__).resolve().parents[2] / "analyses"))
    fig = importlib.import_module("fig_critical_friction")
    monkeypatch.setattr(fig, "OUT", tmp_path)
    monkeypatch.setattr(fig, "ALPHAS", {"π/6": math.pi / 6})
    fig.main()
    for name in ("fig_critical_friction_paper.png", "fig_critical_friction_paper.csv",
                 "fig_critical_friction_hoffmann.png", "fig_critical_friction_hoffmann.csv"):
        assert (tmp_path / name).stat().st_size > 0, name
    text = (tmp_path / "fig_critical_friction.txt").read_text()
    err = float(text.split("largest difference ")[1].split()[0])
    assert err < 1e-9
    bench = importlib.import_module("benchmark_chart")
    monkeypatch.setattr(bench, "OUT", tmp_path)
    rows = bench.main(quick=True)
    assert rows and (tmp_path / "benchmark_chart.csv").is_file()
    plt.close("all")
