"""Benchmark: ``critical_values`` (certified crossings in any parameter at a fixed speed)
against the eigenvalue grid a competent user would write.

Every side starts from the model, the parameter's name, its range and the speed, and
returns the crossing values:

* brakectl: ``brakectl.critical_values(model, name, (lo, hi), speed=S)`` (the 2-DOF Hurwitz
  determinant in the parameter for the paper's brake, the certified scan of the derived
  family for ``disk_brake100``);
* the baseline (the ratio is quoted against it): the state matrices at ``N`` equally spaced
  values (log-spaced for a range over two decades or more) from the model's own
  ``with_value`` (the only general way to a parameter's matrices: the parameter may enter
  in any way), their eigenvalues in one batched
  ``numpy.linalg.eigvals`` call, then ``scipy.optimize.brentq`` on the largest real part in
  each grid cell where its sign changes, to ``RTOL`` relative (brakectl's crossings agree with
  independent references to 1.6e-12, ``tests/stability/test_critical_values.py``).

Both are timed the same way: the best of ``ROUNDS`` interleaved rounds (``time.perf_counter``
around the whole call), both with one BLAS thread for the 100-DOF model. The baseline's
missed crossings are counted against brakectl's certified ones (a grid sees only sign
changes of the largest real part: a narrow unstable window between two grid values, and a
crossing while another mode is already unstable, go unseen, and nothing tells).

Run: ``python analyses/benchmark_critical_values.py`` (about a minute on a quiet machine);
``main(quick=True)`` is the few-second smoke run of the tests.
"""

from __future__ import annotations

import math
import time

import numpy as np
from benchmark_boundary import draw_brake
from scipy.optimize import brentq

import brakectl
from brakectl.models.family import one_blas_thread

RTOL = 1e-11
ROUNDS = 3
PAPER_GRIDS = (20, 50, 200)
BRAKE100_GRIDS = (50, 200)
BRAKE100_SPEED = 4 * math.pi  # rad/s, inside the NLEVP collection's 2 pi .. 8 pi
N_RANDOM = 100
SEED = 2035


def baseline(model, name: str, lo: float, hi: float, speed: float, points: int) -> list[float]:
    """``points`` values, batched eigenvalues, ``brentq`` on the largest real part (with one
    BLAS thread, as brakectl runs a large model: on the shared machine OpenBLAS's threads
    made the 50-point grid of disk_brake100 3 to 10 s from run to run)."""
    with one_blas_thread():
        return _baseline(model, name, lo, hi, speed, points)


def _baseline(model, name, lo, hi, speed, points):
    def state(v):
        return brakectl.models.contract.as_family(model.with_value(name, float(v))
                                                 ).state_matrix(speed)

    geometric = lo > 0 and hi / lo >= 100  # a range over decades: log-spaced, as a user would
    grid = np.geomspace(lo, hi, points) if geometric else np.linspace(lo, hi, points)
    g = np.linalg.eigvals(np.stack([state(v) for v in grid])).real.max(axis=1)
    cells = np.flatnonzero(np.sign(g[:-1]) != np.sign(g[1:]))

    def growth(v):
        return np.linalg.eigvals(state(v)).real.max()

    scale = max(abs(lo), abs(hi))
    return [brentq(growth, grid[i], grid[i + 1], xtol=RTOL * scale, rtol=RTOL) for i in cells]


def timed(fn) -> tuple[float, object]:
    t = time.perf_counter()
    out = fn()
    return time.perf_counter() - t, out


def _case(model, name, lo, hi, speed, grids, rounds):
    """Best-of-``rounds`` times (s) and results of brakectl and each grid."""
    brakectl.critical_values(model, name, (lo, hi), speed=speed)  # imports, first calls
    times = {"brakectl": math.inf, **dict.fromkeys(grids, math.inf)}
    found = {}
    for _ in range(rounds):
        t, cv = timed(lambda: brakectl.critical_values(model, name, (lo, hi), speed=speed))
        times["brakectl"], found["brakectl"] = min(times["brakectl"], t), [c.value for c in cv]
        for n in grids:
            t, found[n] = timed(lambda n=n: baseline(model, name, lo, hi, speed, n))
            times[n] = min(times[n], t)
    return times, found, cv


def _missed(ours: list[float], theirs: list[float], span: float) -> int:
    """Crossings of ``ours`` with no baseline value within 1e-6 of the range."""
    return sum(not any(abs(o - t) <= 1e-6 * span for t in theirs) for o in ours)


def _error(ours: list[float], theirs: list[float]) -> float:
    """Largest relative difference of the baseline's values from the nearest of ours."""
    return max((min(abs(t - o) for o in ours) / max(abs(t), 1e-300) for t in theirs),
               default=0.0) if ours else math.nan


def missed_on_random(n_sets: int, grids=PAPER_GRIDS) -> dict[str, tuple[int, int, dict]]:
    """On random brake parameter sets (``benchmark_boundary.draw_brake``) at a speed
    log-uniform in 1..100 rad/s, ``mu`` over 0..2 and ``k`` over 1e4..1e8 N/m: per parameter
    ``(sets, sets with crossings, {grid points: sets where the grid misses one of brakectl's
    crossings})``."""
    rng = np.random.default_rng(SEED)
    out = {}
    for name, lo, hi in (("mu", 0.0, 2.0), ("k", 1e4, 1e8)):
        missed = dict.fromkeys(grids, 0)
        with_crossings = 0
        for i in range(n_sets):
            params = brakectl.Params(model=("four_contact", "two_contact")[i % 2],
                                     brake=brakectl.BrakeParams(**draw_brake(rng)))
            speed = float(np.exp(rng.uniform(0.0, math.log(100.0))))
            ours = [c.value for c in brakectl.critical_values(params, name, (lo, hi),
                                                              speed=speed)]
            with_crossings += bool(ours)
            for n in grids:
                theirs = baseline(params, name, lo, hi, speed, n)
                missed[n] += any(not any(abs(o - t) <= 1e-6 * abs(o) for t in theirs)
                                 for o in ours)
        out[name] = (n_sets, with_crossings, missed)
    return out


def main(quick: bool = False) -> dict:
    """Run the benchmark; ``quick``: one round, small grids, short ranges."""
    rounds = 1 if quick else ROUNDS
    paper = brakectl.preset("paper")
    cases = [("paper brake", paper, "mu", 0.0, 2.0, 7.0, PAPER_GRIDS),
             ("paper brake", paper, "k", 0.0, 1e7, 10.0, PAPER_GRIDS),
             ("paper brake", paper, "I_D1", 0.1, 0.3, 5.0, PAPER_GRIDS),
             ("paper brake", paper, "alpha", 0.02, 3.12, 5.0, PAPER_GRIDS)]
    model100 = brakectl.load_model("disk_brake100")
    cases.append(("disk_brake100", model100, "friction", 0.0, 1.5, BRAKE100_SPEED,
                  (20,) if quick else BRAKE100_GRIDS))
    if quick:
        cases = [cases[0], cases[2], cases[-1]]
        cases[-1] = (*cases[-1][:3], 0.5, 1.0, *cases[-1][5:])
    print(f"best of {rounds} rounds; baseline: N values + batched eigvals + brentq to "
          f"{RTOL:g}; missed: brakectl's certified crossings the baseline does not find")
    print(f"{'model':>14} {'parameter':>9} {'speed':>7} {'crossings':>9} {'brakectl ms':>12} "
          + " ".join(f"{f'N={n} ms':>10} {'ratio':>6} {'missed':>6}" for n in (20, 50, 200)))
    out = {}
    for label, model, name, lo, hi, speed, grids in cases:
        times, found, cv = _case(model, name, lo, hi, speed, grids, rounds)
        ours = found["brakectl"]
        cols = []
        for n in (20, 50, 200):
            if n in grids:
                cols.append(f"{1e3 * times[n]:>10.1f} {times[n] / times['brakectl']:>6.1f} "
                            f"{_missed(ours, found[n], hi - lo):>6}")
            else:
                cols.append(f"{'-':>10} {'-':>6} {'-':>6}")
        print(f"{label:>14} {name:>9} {speed:>7.3g} {len(ours):>9} "
              f"{1e3 * times['brakectl']:>12.2f} " + " ".join(cols))
        out[(label, name)] = {"brakectl_s": times["brakectl"], "crossings": ours,
                              "baseline_s": {n: times[n] for n in grids},
                              "missed": {n: _missed(ours, found[n], hi - lo) for n in grids},
                              "error": {n: _error(ours, found[n]) for n in grids},
                              "summary": cv.summary}
    for (label, name), r in out.items():
        print(f"{label}, {name}: {r['summary']}; baseline's largest difference from it "
              + ", ".join(f"N={n}: {e:.1e}" for n, e in r["error"].items()))
    for name, (sets, with_crossings, missed) in missed_on_random(
            4 if quick else N_RANDOM, PAPER_GRIDS).items():
        print(f"{sets} random brake parameter sets, {name} at a random speed in 1..100 rad/s "
              f"({with_crossings} with crossings): sets where a grid misses a crossing: "
              + ", ".join(f"N={n}: {m} ({100 * m / sets:.0f} %)" for n, m in missed.items()))
        out[f"random {name}"] = {"sets": sets, "with_crossings": with_crossings,
                                 "missed": missed}
    return out


if __name__ == "__main__":
    main()
