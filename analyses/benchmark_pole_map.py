"""Benchmark: the least-stable pole map with shape tracking (issue 19, point 1's last target).

``disk_brake100``, the 20 least stable modes over 200 speeds (2 pi .. 8 pi rad/s as in
``benchmark_poles.py``, and the geometric grid 1 .. 100 rad/s of docs/stability.md "Modes
followed by shape"), three ways, each giving a tracked ``(speeds, 20)`` map:

- ``pole_map``: ``brakectl.pole_map(fam, speeds, modes=20)`` (verified subspace method,
  dense where it does not verify; branches by distance, by mode shape (MAC) where poles are
  close or swap their frequency order);
- ``eigvals_lsa``: the strongest baseline a user would write: the state matrices of every
  speed stacked by broadcasting, one batched ``np.linalg.eigvals`` (with one BLAS thread or
  OpenBLAS's default, whichever was faster once), the 20 largest real parts with
  ``Im >= 0`` per speed, consecutive speeds joined by ``linear_sum_assignment`` on the
  distance;
- ``eig_mac``: the same with ``np.linalg.eig`` (eigenvectors too) and consecutive speeds
  joined by ``linear_sum_assignment`` on ``1 - MAC`` of the state-space eigenvectors.

Best of 3 interleaved rounds each (``best_times`` of ``benchmark_poles.py``), wall and CPU
time of the process (all threads), the ratios, the load average; then the largest deviation
of ``pole_map``'s poles from the dense ones at every speed and how many entries of the
tracked map differ from each baseline's (the baselines' column order at the first speed is
``pole_map``'s). Writes ``analyses/out/benchmark_pole_map.csv``. Timings are never asserted.

Run: ``nice .venv/bin/python analyses/benchmark_pole_map.py``; ``--profile`` prints a cProfile
of one ``pole_map`` call instead.
"""

from __future__ import annotations

import os
import sys

import numpy as np
from benchmark_poles import best_times, stacked_state_matrices, write_csv
from scipy.optimize import linear_sum_assignment

import brakectl

K = 20
GRIDS = {"2pi..8pi": np.linspace(2 * np.pi, 8 * np.pi, 200),
         "1..100 geometric": np.geomspace(1.0, 100.0, 200)}


def _top(w, k):
    """Indices of the ``k`` poles with ``Im >= 0`` of largest real part per row."""
    key = np.where(w.imag >= 0, w.real, -np.inf)
    return np.argsort(-key, axis=1, kind="stable")[:, :k]


def eigvals_lsa(fam, speeds, threads, k=K):
    """Batched dense eigenvalues, the ``k`` least stable, joined by distance."""
    from threadpoolctl import threadpool_limits

    A = stacked_state_matrices(fam, speeds)
    with threadpool_limits(limits=threads, user_api="blas"):
        w = np.linalg.eigvals(A)
    top = np.take_along_axis(w, _top(w, k), axis=1)
    tracked = top.copy()
    for i in range(1, len(top)):
        _, col = linear_sum_assignment(np.abs(tracked[i - 1][:, None] - top[i][None, :]))
        tracked[i] = top[i, col]
    return tracked


def eig_mac(fam, speeds, threads, k=K):
    """Batched dense eigen-decompositions, the ``k`` least stable, joined by largest MAC."""
    from threadpoolctl import threadpool_limits

    A = stacked_state_matrices(fam, speeds)
    with threadpool_limits(limits=threads, user_api="blas"):
        w, X = np.linalg.eig(A)
    idx = _top(w, k)
    top = np.take_along_axis(w, idx, axis=1)
    vec = np.take_along_axis(X, idx[:, None, :], axis=2)  # (speeds, N, k)
    vec = vec / np.linalg.norm(vec, axis=1, keepdims=True)
    tracked, shapes = top.copy(), vec.copy()
    for i in range(1, len(top)):
        mac = np.abs(shapes[i - 1].conj().T @ vec[i]) ** 2
        _, col = linear_sum_assignment(1.0 - mac)
        tracked[i], shapes[i] = top[i, col], vec[i][:, col]
    return tracked


def _in_first_order(base, ours):
    """``base`` with its columns permuted so that its first row matches ``ours``'s."""
    _, col = linear_sum_assignment(np.abs(ours[0][:, None] - base[0][None, :]))
    return base[:, col]


COLUMNS = ("grid", "pole_map_s", "eigvals_lsa_s", "eig_mac_s", "pole_map_cpu_s",
           "eigvals_lsa_cpu_s", "eig_mac_cpu_s", "eigvals_lsa_over_pole_map",
           "eig_mac_over_pole_map", "max_deviation_1_s", "differs_from_lsa",
           "differs_from_mac", "dense_speeds", "numpy_threads", "load_avg_1min")


def main():
    fam = brakectl.load_model("disk_brake100").dense()
    probe = GRIDS["2pi..8pi"][:40]
    from time import perf_counter
    t0 = perf_counter()
    eigvals_lsa(fam, probe, None)
    t_default = perf_counter() - t0
    t0 = perf_counter()
    eigvals_lsa(fam, probe, 1)
    t_one = perf_counter() - t0
    threads = 1 if t_one <= t_default else None
    print(f"disk_brake100 (n = {fam.n}, {2 * fam.n} states), {K} least stable modes, 200 "
          f"speeds; numpy on 40 speeds: {t_default:.2f} s with OpenBLAS's default threads, "
          f"{t_one:.2f} s with one -> baselines use "
          f"{'one BLAS thread' if threads == 1 else 'the default threads'}; "
          f"{len(os.sched_getaffinity(0))} CPUs, load {os.getloadavg()[0]:.2f}")
    print(f"{'grid':>17} {'pole_map s':>10} {'eigvals_lsa s':>13} {'eig_mac s':>9} "
          f"{'lsa/pm':>6} {'mac/pm':>6} {'cpu pm':>6} {'cpu lsa':>7} {'cpu mac':>7} "
          f"{'max|dev|':>8} {'!=lsa':>5} {'!=mac':>5} {'dense':>5} {'load':>5}")
    rows = []
    for name, speeds in GRIDS.items():
        wall, cpu, _ = best_times([
            lambda s=speeds: brakectl.pole_map(fam, s, modes=K),
            lambda s=speeds: eigvals_lsa(fam, s, threads),
            lambda s=speeds: eig_mac(fam, s, threads),
        ], min_rounds=3, min_total=0.0, max_rounds=3, per_round=0.0)
        pm = brakectl.pole_map(fam, speeds, modes=K)
        lsa = _in_first_order(eigvals_lsa(fam, speeds, threads), pm.poles)
        mac = _in_first_order(eig_mac(fam, speeds, threads), pm.poles)
        dev = float(np.abs(np.sort_complex(pm.poles) - np.sort_complex(lsa)).max())
        scale = 1e-6 * float(np.abs(lsa).max())
        differs = [int(np.sum(np.abs(pm.poles - b) > scale)) for b in (lsa, mac)]
        load = os.getloadavg()[0]
        row = dict(zip(COLUMNS, (name, *wall, *cpu, wall[1] / wall[0], wall[2] / wall[0], dev,
                                 *differs, pm.dense_speeds.size,
                                 1 if threads == 1 else "default", round(load, 2)),
                       strict=True))
        rows.append(row)
        print(f"{name:>17} {wall[0]:>10.3f} {wall[1]:>13.3f} {wall[2]:>9.3f} "
              f"{wall[1] / wall[0]:>6.2f} {wall[2] / wall[0]:>6.2f} {cpu[0]:>6.2f} "
              f"{cpu[1]:>7.2f} {cpu[2]:>7.2f} {dev:>8.1e} {differs[0]:>5d} {differs[1]:>5d} "
              f"{pm.dense_speeds.size:>5d} {load:>5.2f}", flush=True)
    write_csv("benchmark_pole_map.csv", COLUMNS, rows)


def profile(grid="2pi..8pi"):
    """cProfile of one ``pole_map(fam, speeds, modes=20)`` call, the 15 largest cumulative
    times, with the load average."""
    import cProfile
    import pstats

    fam = brakectl.load_model("disk_brake100").dense()
    speeds = GRIDS[grid]
    brakectl.pole_map(fam, speeds[:5], modes=K)  # imports, caches
    print(f"cProfile of pole_map(disk_brake100, {grid}, modes={K}), load "
          f"{os.getloadavg()[0]:.2f}")
    prof = cProfile.Profile()
    prof.runcall(brakectl.pole_map, fam, speeds, modes=K)
    pstats.Stats(prof).sort_stats("cumulative").print_stats(15)


if __name__ == "__main__":
    if "--profile" in sys.argv[1:]:
        profile()
    else:
        main()
