"""Benchmark: a certified stability chart against the eigenvalue grid a user would write.

Both sides start from the model and return the curves of the crossing set in a box of two
parameters:

* brakectl: ``stability_chart`` (certified line scans on 5 + 5 lines, pseudo-arclength
  continuation of each curve, every point verified on dense eigenvalues, regions counted);
* the baseline: the state matrices on an ``n x n`` grid over the box, batched
  ``numpy.linalg.eigvals``, and the zero contour of the largest real part (marching
  squares, ``contourpy`` as matplotlib's ``contour`` uses it), at n = 50, 200 and 800.

Both are timed the same way (the best of ``ROUNDS`` rounds, each from the model). The
baseline's curves are compared with ours in box units (each axis scaled to 0..1): the
distance from each of our (exact) points to the baseline's curves, its largest value where
the baseline has the piece (the baseline's error), and the "missed" share: our points
farther than ``MISS`` from every baseline curve. Two models:

* the paper brake, speed 1..100 rad/s x mu 0..1.5 (issue 18: under 5 s);
* ``tests/isola_model.py``: a crossing set of two ellipses, the small one inside a region
  already unstable (its pair adds 2 unstable poles to 2): the largest real part is > 0 on
  both sides of it, so its zero contour never shows it, at any grid.

Run: ``python analyses/benchmark_chart.py`` (about half a minute); ``main(quick=True)`` is
the smoke run of the tests.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

import brakectl
from brakectl.models.contract import as_family

ROUNDS = 3
GRIDS = (50, 200, 800)
MISS = 1e-3
"""Box units: a piece of our curve farther than this from every baseline curve is missed."""
OUT = Path(__file__).resolve().parent / "out"
TESTS = Path(__file__).resolve().parent.parent / "tests"


def _best(f, rounds):
    best, out = np.inf, None
    for _ in range(rounds):
        t = time.perf_counter()
        out = f()
        best = min(best, time.perf_counter() - t)
    return best, out


def _grid_counts_and_growth(model, x, y, n):
    """Largest real part on an n x n grid (x: speed, y: a parameter): one family per y
    value, its state matrices over every speed, one batched eigvals per row."""
    xs = np.linspace(x[1], x[2], n)
    ys = np.linspace(y[1], y[2], n)
    g = np.empty((n, n))
    for j, v in enumerate(ys):
        fam = as_family(model.with_value(y[0], float(v)))
        g[:, j] = np.linalg.eigvals(fam.state_matrix(xs)).real.max(axis=-1)
    return xs, ys, g


def baseline(model, x, y, n):
    """The zero contour of the largest real part on the grid: a list of (k, 2) polylines."""
    import contourpy

    xs, ys, g = _grid_counts_and_growth(model, x, y, n)
    gen = contourpy.contour_generator(xs, ys, g.T, name="serial")
    return [np.asarray(line) for line in gen.lines(0.0)]


def _box(lines, x, y):
    out = []
    for L in lines:
        L = np.asarray(L, dtype=float)
        out.append(np.column_stack([(L[:, 0] - x[1]) / (x[2] - x[1]),
                                    (L[:, 1] - y[1]) / (y[2] - y[1])]))
    return out


def _distance(points, lines):
    """Distance from each point to the nearest segment of the polylines (box units)."""
    if not lines:
        return np.full(len(points), np.inf)
    segs = np.concatenate([np.stack([L[:-1], L[1:]], axis=1) for L in lines if len(L) > 1])
    a, d = segs[:, 0], segs[:, 1] - segs[:, 0]
    out = np.empty(len(points))
    for i, p in enumerate(points):
        u = np.clip(np.sum((p - a) * d, axis=1) / np.maximum(np.sum(d * d, axis=1), 1e-300),
                    0.0, 1.0)
        out[i] = np.sqrt(np.min(np.sum((a + u[:, None] * d - p) ** 2, axis=1)))
    return out


def compare(ours, theirs):
    """``(largest distance from one of our points to the baseline's curves where it has the
    piece, fraction of our points farther than MISS from them: missed)`` in box units. Our
    points are exact (verified to 1e-9 on eigenvalues): the distance is the baseline's
    error."""
    d = _distance(np.concatenate(ours), theirs)
    return float(d[d <= MISS].max(initial=0.0)), float(np.mean(d > MISS))


def run(label, model, x, y, grids, rounds):
    t_ours, chart = _best(lambda: brakectl.stability_chart(model, x, y), rounds)
    ours = _box([np.column_stack([c.x, c.y]) for c in chart.curves], x, y)
    print(f"\n{label}: {x[0]} {x[1]:g}..{x[2]:g} x {y[0]} {y[1]:g}..{y[2]:g}")
    print(f"  brakectl stability_chart: {t_ours:.3f} s, {len(chart.curves)} curves, "
          f"{sum(len(c.x) for c in chart.curves)} points, regions "
          f"{sorted(r.unstable_poles for r in chart.regions)}")
    print(f"  {'baseline grid':>14} {'time (s)':>9} {'speed-up':>9} {'error':>10} "
          f"{'missed':>8}   (speed-up: baseline time / brakectl time)")
    rows = []
    for n in grids:
        t_base, lines = _best(lambda n=n: baseline(model, x, y, n), rounds)
        far, missed = compare(ours, _box(lines, x, y))
        rows.append((label, n, t_base, t_ours, far, missed))
        print(f"  {f'{n} x {n}':>14} {t_base:9.3f} {t_base / t_ours:9.2f} {far:10.2e} "
              f"{100 * missed:7.1f}%")
    return rows


def main(quick: bool = False) -> list:
    sys.path.insert(0, str(TESTS))
    import isola_model

    grids = (30,) if quick else GRIDS
    rounds = 1 if quick else ROUNDS
    rows = run("paper brake", brakectl.preset("paper"), ("speed", 1.0, 100.0),
               ("mu", 0.0, 1.5), grids, rounds)
    if not quick:
        rows += run("two ellipses (tests/isola_model.py)", isola_model.family(),
                    ("speed", 1.0, 10.0), ("g", -1.0, 3.2), grids, rounds)
    OUT.mkdir(parents=True, exist_ok=True)
    with open(OUT / "benchmark_chart.csv", "w") as fh:
        fh.write("model,grid,baseline_s,brakectl_s,max_distance_box,missed_fraction\n")
        for r in rows:
            fh.write(",".join(str(v) for v in r) + "\n")
    return rows


if __name__ == "__main__":
    main()
