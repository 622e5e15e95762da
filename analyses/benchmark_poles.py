"""Benchmark: ``brakectl.pole_map`` against the loop a user would write with python-control.

For each grid size, in one run and on the same speed grid (``paper`` preset):

- ``loop``: per speed, build ``A`` with numpy from the brake matrices (assembled once),
  then ``control.ss(A, B, C, D)`` and ``control.poles`` -- the cheapest loop over
  python-control objects;
- ``loop_bm``: the same with ``M, C, K = brakectl.brake_matrices(params, speed)`` per
  speed, as a user of the package would most likely write it;
- ``pole_map``: ``brakectl.pole_map(params, speeds)`` (batched eigenvalues, split over
  the CPUs for large grids, plus branch tracking, which the loops do not do);
- ``pole_map_1cpu``: the same computation in one thread (``np.linalg.eigvals`` of the
  batched state matrices, then ``brakectl.track_branches``);
- ``numpy``: the strongest alternative a numpy user would write without brakectl: the
  state matrices of every speed stacked with broadcasting, one ``np.linalg.eigvals`` call
  (no branch tracking). The ratio against it says what brakectl adds beyond that, and
  what it costs (the tracking).

Then, for the bundled 100-DOF ``disk_brake100`` over 200 speeds 2 pi .. 8 pi rad/s, the
k least stable modes (k = 1, 5, 20) side by side:

- ``modes``: ``brakectl.pole_map(fam, speeds, modes=k)`` (verified subspace method, dense
  where it does not verify);
- ``numpy_top``: what a user would otherwise write: the stacked state matrices, one batched
  ``np.linalg.eigvals`` call (one BLAS thread when that is faster than OpenBLAS's default,
  which is timed once), then the ``k`` largest real parts with ``Im >= 0`` per speed;
- ``full``: ``brakectl.pole_map(fam, speeds)`` (every pole, tracked);

best of 5 each, with the ratios and the largest deviation of our ``k`` from the dense ones.

Each timing is the best over interleaved rounds (each contender for at least 0.2 s per
round, at least 3 rounds and 2 s), so background load hits all contenders alike; the
1-minute load average is printed, as timings on a busy machine are not comparable.
Prints a table with the throughput ratios and writes it to
``analyses/out/benchmark_poles.csv``. Timings are never asserted anywhere.

Run: ``make benchmark`` or ``.venv/bin/python analyses/benchmark_poles.py [N ...]``;
``--modes-only`` runs only the ``disk_brake100`` comparison (written to
``analyses/out/benchmark_poles_modes.csv``).
"""

from __future__ import annotations

import csv
import os
import platform
import sys
import time
from pathlib import Path

import control as ct
import numpy as np

import brakectl

OUT = Path(__file__).resolve().parent / "out"
GRIDS = (200, 2000, 20000)
SPEEDS = (1.0, 100.0)  # rad/s, geometric grid as in Fig. 6


def loop_poles(params, speeds):
    """Poles per speed from a python-control object, ``A`` built with numpy per speed."""
    fam = brakectl.brake_family(params)
    n = fam.n
    Minv = np.linalg.inv(fam.M)
    B = np.vstack([np.zeros((n, n)), Minv])
    C = np.hstack([np.eye(n), np.zeros((n, n))])
    D = np.zeros((n, n))
    Z, eye = np.zeros((n, n)), np.eye(n)
    out = np.empty((len(speeds), 2 * n), dtype=complex)
    for i, s in enumerate(speeds):
        damping = fam.C0 + fam.C1 / s + s * fam.G
        stiffness = fam.K0 + s**2 * fam.K2
        A = np.block([[Z, eye], [-Minv @ stiffness, -Minv @ damping]])
        out[i] = ct.poles(ct.ss(A, B, C, D))
    return out


def loop_poles_brake_matrices(params, speeds):
    """The same loop with ``brakectl.brake_matrices`` called per speed."""
    out = np.empty((len(speeds), 4), dtype=complex)
    for i, s in enumerate(speeds):
        M, Cs, K = brakectl.brake_matrices(params, s)
        A = np.block([[np.zeros((2, 2)), np.eye(2)],
                      [-np.linalg.solve(M, K), -np.linalg.solve(M, Cs)]])
        B = np.vstack([np.zeros((2, 2)), np.linalg.inv(M)])
        C = np.hstack([np.eye(2), np.zeros((2, 2))])
        out[i] = ct.poles(ct.ss(A, B, C, np.zeros((2, 2))))
    return out


def stacked_state_matrices(fam, speeds):
    """The state matrices of every speed, stacked by broadcasting (as a numpy user would)."""
    n = fam.n
    Minv = np.linalg.inv(fam.M)
    s = np.asarray(speeds)[:, None, None]
    A = np.zeros((len(speeds), 2 * n, 2 * n))
    A[:, :n, n:] = np.eye(n)
    A[:, n:, :n] = -Minv @ (fam.K0 + s**2 * fam.K2)
    A[:, n:, n:] = -Minv @ (fam.C0 + fam.C1 / s + s * fam.G)
    return A


def numpy_batched(params, speeds):
    """Stacked state matrices by broadcasting, one batched eigenvalue call (one thread)."""
    return np.linalg.eigvals(stacked_state_matrices(brakectl.brake_family(params), speeds))


def pole_map_one_cpu(params, speeds):
    """``pole_map``'s computation without the thread split of the eigenvalue call."""
    fam = brakectl.brake_family(params)
    return brakectl.track_branches(np.linalg.eigvals(fam.state_matrix(speeds)))


def best_times(fns, min_rounds=3, min_total=2.0, max_rounds=30, per_round=0.2):
    """Best wall and CPU time of each of ``fns`` over interleaved rounds.

    Each round calls every function in turn, repeatedly until it has had ``per_round``
    seconds (at least once), so background load hits all of them alike and a fast
    function gets as many samples as ``timeit`` would give it. At least ``min_rounds``
    rounds, more until ``min_total`` seconds have passed. The CPU time is the process's
    (all threads), which preemption by other processes does not inflate. Returns
    ``(wall, cpu, rounds)``.
    """
    wall, cpu = [np.inf] * len(fns), [np.inf] * len(fns)
    rounds, t_start = 0, time.perf_counter()
    while rounds < min_rounds or (time.perf_counter() - t_start < min_total
                                  and rounds < max_rounds):
        for k, fn in enumerate(fns):
            t_fn = time.perf_counter()
            while True:
                t0, c0 = time.perf_counter(), time.process_time()
                fn()
                t1 = time.perf_counter()
                wall[k] = min(wall[k], t1 - t0)
                cpu[k] = min(cpu[k], time.process_time() - c0)
                if t1 - t_fn >= per_round:
                    break
        rounds += 1
    return wall, cpu, rounds


def max_set_difference(a, b):
    """Largest distance between the pole sets of ``a`` and ``b``, row by row (1/s).

    The brake's poles are two conjugate pairs with distinct frequencies, so sorting
    each row by imaginary part pairs them up.
    """
    sa = np.take_along_axis(a, np.argsort(a.imag, axis=1), axis=1)
    sb = np.take_along_axis(b, np.argsort(b.imag, axis=1), axis=1)
    return float(np.max(np.abs(sa - sb)))


COLUMNS = ("n_speeds", "loop_ms", "loop_brake_matrices_ms", "pole_map_ms", "pole_map_1cpu_ms",
           "numpy_ms", "loop_cpu_ms", "pole_map_1cpu_cpu_ms", "numpy_cpu_ms", "ratio_wall",
           "ratio_wall_brake_matrices", "ratio_wall_1cpu", "ratio_cpu_1cpu",
           "ratio_wall_numpy", "ratio_cpu_numpy_1cpu", "max_pole_difference_1_s", "rounds",
           "load_avg_1min")


def main(grids=GRIDS):
    params = brakectl.preset("paper")
    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    print(f"brakectl {brakectl.__version__}, numpy {np.__version__}, control {ct.__version__}, "
          f"Python {platform.python_version()}, {cpus} CPUs, "
          f"OPENBLAS_CORETYPE={os.environ.get('OPENBLAS_CORETYPE', '(unset)')}")
    print(f"speed grid: geometric, {SPEEDS[0]:g} to {SPEEDS[1]:g} rad/s, paper preset; "
          "best of interleaved rounds")
    brakectl.pole_map(params, np.geomspace(*SPEEDS, 50))  # warm-up: imports, caches
    print(f"{'N':>6} {'loop ms':>9} {'loop_bm ms':>10} {'pole_map ms':>11} {'1cpu ms':>9} "
          f"{'numpy ms':>9}  {'loop/pole_map':>13} {'loop_bm/pole_map':>16} {'loop/1cpu':>9} "
          f"{'cpu loop/1cpu':>13} {'numpy/pole_map':>14} {'cpu numpy/1cpu':>14} "
          f"{'max|diff| 1/s':>13} {'rounds':>6} {'load':>5}")
    rows = []
    for n in grids:
        speeds = np.geomspace(*SPEEDS, n)
        wall, cpu, rounds = best_times([
            lambda s=speeds: loop_poles(params, s),
            lambda s=speeds: loop_poles_brake_matrices(params, s),
            lambda s=speeds: brakectl.pole_map(params, s),
            lambda s=speeds: pole_map_one_cpu(params, s),
            lambda s=speeds: numpy_batched(params, s),
        ])
        t_loop, t_bm, t_pm, t_1, t_np = wall
        diff = max(max_set_difference(loop_poles(params, speeds), p) for p in (
            brakectl.pole_map(params, speeds).poles, numpy_batched(params, speeds)))
        load = os.getloadavg()[0]
        row = dict(zip(COLUMNS, (
            n, 1e3 * t_loop, 1e3 * t_bm, 1e3 * t_pm, 1e3 * t_1, 1e3 * t_np, 1e3 * cpu[0],
            1e3 * cpu[3], 1e3 * cpu[4], t_loop / t_pm, t_bm / t_pm, t_loop / t_1,
            cpu[0] / cpu[3], t_np / t_pm, cpu[4] / cpu[3], diff, rounds, round(load, 2)),
            strict=True))
        rows.append(row)
        print(f"{n:>6d} {1e3 * t_loop:>9.4g} {1e3 * t_bm:>10.4g} {1e3 * t_pm:>11.3g} "
              f"{1e3 * t_1:>9.3g} {1e3 * t_np:>9.3g}  {t_loop / t_pm:>13.1f} "
              f"{t_bm / t_pm:>16.1f} {t_loop / t_1:>9.1f} {cpu[0] / cpu[3]:>13.1f} "
              f"{t_np / t_pm:>14.2f} {cpu[4] / cpu[3]:>14.2f} {diff:>13.2g} {rounds:>6d} "
              f"{load:>5.2f}", flush=True)
    write_csv("benchmark_poles.csv", COLUMNS, rows)

def numpy_top(fam, speeds, k, threads):
    """Dense eigenvalues of the stacked state matrices in one call, then the ``k`` largest
    real parts among the poles with ``Im >= 0`` per speed."""
    from threadpoolctl import threadpool_limits

    A = stacked_state_matrices(fam, speeds)
    with threadpool_limits(limits=threads, user_api="blas"):
        w = np.linalg.eigvals(A)
    key = np.where(w.imag >= 0, w.real, -np.inf)
    return np.take_along_axis(w, np.argsort(-key, axis=1)[:, :k], axis=1)


MODES_COLUMNS = ("modes", "modes_s", "numpy_top_s", "full_s", "numpy_top_over_modes",
                 "full_over_modes", "max_deviation_1_s", "dense_speeds", "residual",
                 "numpy_threads", "load_avg_1min")


def main_least_stable(ks=(1, 5, 20), repeats=5, n_speeds=200):
    """The k least stable modes of disk_brake100 over ``n_speeds`` speeds, three ways."""
    fam = brakectl.load_model("disk_brake100").dense()
    speeds = np.linspace(2 * np.pi, 8 * np.pi, n_speeds)
    t0 = time.perf_counter()
    numpy_top(fam, speeds, 20, None)
    t_default = time.perf_counter() - t0
    t0 = time.perf_counter()
    numpy_top(fam, speeds, 20, 1)
    t_one = time.perf_counter() - t0
    threads = 1 if t_one <= t_default else None
    print(f"\ndisk_brake100 (n = {fam.n}), {speeds.size} speeds 2pi..8pi rad/s, best of "
          f"{repeats}; numpy eigvals once: {t_default:.2f} s with OpenBLAS's default threads, "
          f"{t_one:.2f} s with one -> numpy_top uses "
          f"{'one BLAS thread' if threads == 1 else 'the default threads'}")
    print(f"{'k':>3} {'modes s':>8} {'numpy_top s':>11} {'full s':>7} {'numpy/modes':>11} "
          f"{'full/modes':>10} {'max|dev| 1/s':>12} {'dense':>5} {'residual':>9} {'load':>5}")
    rows = []
    for k in ks:
        wall, _, _ = best_times([
            lambda k=k: brakectl.pole_map(fam, speeds, modes=k),
            lambda k=k: numpy_top(fam, speeds, k, threads),
            lambda: brakectl.pole_map(fam, speeds),
        ], min_rounds=repeats, min_total=0.0, max_rounds=repeats, per_round=0.0)
        pm = brakectl.pole_map(fam, speeds, modes=k)
        dev = float(np.abs(np.sort_complex(pm.poles)
                           - np.sort_complex(numpy_top(fam, speeds, k, threads))).max())
        load = os.getloadavg()[0]
        res = "-" if pm.residual is None else f"{pm.residual:.1e}"
        row = dict(zip(MODES_COLUMNS, (
            k, wall[0], wall[1], wall[2], wall[1] / wall[0], wall[2] / wall[0], dev,
            pm.dense_speeds.size, pm.residual, 1 if threads == 1 else "default",
            round(load, 2)), strict=True))
        rows.append(row)
        print(f"{k:>3d} {wall[0]:>8.3f} {wall[1]:>11.3f} {wall[2]:>7.3f} "
              f"{wall[1] / wall[0]:>11.2f} {wall[2] / wall[0]:>10.2f} {dev:>12.2g} "
              f"{pm.dense_speeds.size:>5d} {res:>9} {load:>5.2f}", flush=True)
    write_csv("benchmark_poles_modes.csv", MODES_COLUMNS, rows)


def write_csv(name, columns, rows):
    """Write ``rows`` (dicts) to ``analyses/out/name``."""
    OUT.mkdir(parents=True, exist_ok=True)
    with open(OUT / name, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=columns)
        w.writeheader()
        w.writerows(rows)
    print(f"wrote {OUT / name}")


if __name__ == "__main__":
    args = sys.argv[1:]
    if "--modes-only" not in args:
        main(tuple(int(a) for a in args) or GRIDS)
    main_least_stable()
