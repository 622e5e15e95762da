"""Benchmark: the certified scan on 2 local dask workers against the serial scan (issue 19).

Family (:func:`brakectl.hidden_brakes`, seed 19, ``gyroscopic=0.05``): four hidden 2-DOF
brakes plus 392 (F400, 800 states) or 996 (F1000, 2000 states) extra modes between 50 Hz and
5 kHz, mixed by one random congruence; ``--family F100`` (96 extra modes) for a quick run.

Both sides answer the same question the same way: ``brakectl.critical_speeds(family, range,
method=METHOD)``, every certified crossing in the range and the unstable counts at its ends;
serially in this process, and with ``scheduler=client`` on a warm local cluster of
``--workers`` single-threaded worker processes (started before the clock, brakectl imported
in every worker; the clock includes the family's transfer, the pilot and the pieces). One
BLAS thread everywhere (the scan's own setting; the fair one on a shared machine). Serial and
distributed runs alternate (``--repeat`` rounds) so that both see the same load; the best of
each is compared. The answers must agree: the same crossings (1e-9 relative: the issue's
accuracy) with the same directions and the same end counts, and the crossings of the hidden
brakes (their own 2-DOF Hurwitz counts, exact) are checked too.

Printed per run: wall seconds, this process's CPU seconds (serial) or the workers' CPU
seconds of each piece (distributed), the 1-minute load average before and after, and the
ratio serial / distributed of the best runs. Two load-independent figures besides:

* work ratio: the serial scan's CPU seconds over the sum of the pieces' CPU seconds (below 1:
  the pieces' extra samples at their ends and their steps started afresh);
* CPU-bound speed-up: the serial CPU seconds over the pilot's wall time plus the makespan of
  the pieces' CPU seconds on ``--workers`` free cores (each piece to the first idle worker,
  in submission order, as the scheduler hands them out): what the wall ratio would be on an
  otherwise idle machine.

Run: ``python analyses/benchmark_distributed.py --family F400 --range 5 20`` (minutes on a
free machine); the default is F1000 on 0.5..3000 rad/s. Results in
``analyses/out/benchmark_distributed.csv``.
"""

from __future__ import annotations

import argparse
import csv
import heapq
import os
import time
from pathlib import Path

import brakectl

OUT = Path(__file__).parent / "out"
COMMON = {"seed": 19, "speed_range": (0.5, 3000.0), "frequency_band": (30.0, 5000.0),
          "extra_hz": (50.0, 5000.0), "gyroscopic": 0.05}
EXTRA = {"F100": 96, "F400": 392, "F1000": 996}
RTOL = 1e-9


def family(name: str):
    return brakectl.hidden_brakes(4, EXTRA[name], **COMMON)


def makespan(costs, workers: int) -> float:
    """Finish time of ``costs`` handed in order to the first idle of ``workers``."""
    idle = [0.0] * workers
    for c in costs:
        heapq.heappush(idle, heapq.heappop(idle) + c)
    return max(idle)


def check(result, reference, exact) -> None:
    got = [(c.value, c.direction) for c in result.crossings]
    ref = [(c.value, c.direction) for c in reference.crossings]
    if len(got) != len(ref) or result.unstable_poles != reference.unstable_poles or any(
            d1 != d2 or abs(v1 - v2) > RTOL * v2 for (v1, d1), (v2, d2) in zip(got, ref)):
        raise SystemExit(f"the answers differ: {got} {result.unstable_poles} against "
                         f"{ref} {reference.unstable_poles}")
    if len(got) != len(exact) or any(abs(v - x) > RTOL * x for (v, _), x in zip(got, exact)):
        raise SystemExit(f"crossings {got} are not the hidden brakes' {exact}")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--family", choices=sorted(EXTRA), default="F1000")
    ap.add_argument("--range", nargs=2, type=float, default=COMMON["speed_range"],
                    metavar=("LO", "HI"))
    ap.add_argument("--method", default="auto", help="critical_speeds(method=...)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args(argv)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    from distributed import Client, LocalCluster

    lo, hi = args.range
    fam, brakes = family(args.family)
    exact = sorted(c.speed for p in brakes for c in brakectl.critical_speeds(p, (lo, hi)))
    fam = fam.dense()
    print(f"{args.family}: {fam.n} DOF ({2 * fam.n} states), {lo:g}..{hi:g} rad/s, "
          f"method={args.method}, {args.workers} workers, {os.cpu_count()} cores; "
          f"hidden brakes' crossings {['%.6g' % x for x in exact]}")
    rows = []
    with LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                      dashboard_address=":0") as cluster, Client(cluster) as client:
        client.run(lambda: __import__("brakectl.stability.engines.interval_certificate"))
        reference = None
        for r in range(args.repeat):
            for mode in ("serial", "distributed"):
                load0 = os.getloadavg()[0]
                t0, c0 = time.perf_counter(), time.process_time()
                res = brakectl.critical_speeds(fam, (lo, hi), method=args.method,
                                               scheduler=client if mode != "serial" else None)
                wall, cpu = time.perf_counter() - t0, time.process_time() - c0
                load1 = os.getloadavg()[0]
                reference = reference or res
                check(res, reference, exact)
                row = {"round": r, "mode": mode, "method": res.method, "wall_s": wall,
                       "load_before": load0, "load_after": load1, "crossings": len(res.crossings),
                       "ends": res.unstable_poles}
                if mode == "serial":
                    row["cpu_s"] = cpu
                else:
                    info = res.cluster
                    if info is None:
                        raise SystemExit("the scan ran here, not on the cluster (model too "
                                         "small: DISTRIBUTE_ABOVE_STATES)")
                    row.update(cpu_s=sum(info["piece_cpu_seconds"]), pieces=info["pieces"],
                               tasks=info["tasks_run"], pilot_s=info["pilot_seconds"],
                               piece_cpu=[round(x, 2) for x in info["piece_cpu_seconds"]],
                               piece_wall=[round(x, 2) for x in info["piece_seconds"]],
                               makespan_cpu=makespan(info["piece_cpu_seconds"], args.workers))
                rows.append(row)
                print(f"round {r} {mode:<12} {wall:8.2f} s wall  {row['cpu_s']:8.2f} s cpu  "
                      f"load {load0:.1f} -> {load1:.1f}"
                      + (f"  pilot {row['pilot_s']:.2f} s, {row['pieces']} pieces, cpu "
                         f"{row['piece_cpu']} s, wall {row['piece_wall']} s"
                         if mode != "serial" else ""), flush=True)
    serial = min((x for x in rows if x["mode"] == "serial"), key=lambda x: x["wall_s"])
    dist = min((x for x in rows if x["mode"] != "serial"), key=lambda x: x["wall_s"])
    scpu = min(x["cpu_s"] for x in rows if x["mode"] == "serial")
    print(f"speed-up (best wall): {serial['wall_s']:.2f} s / {dist['wall_s']:.2f} s = "
          f"{serial['wall_s'] / dist['wall_s']:.2f}x on {args.workers} workers")
    print(f"work ratio (serial cpu / pieces' cpu): {scpu:.2f} / {dist['cpu_s']:.2f} = "
          f"{scpu / dist['cpu_s']:.2f}")
    bound = scpu / (dist["pilot_s"] + dist["makespan_cpu"])
    print(f"CPU-bound speed-up (serial cpu / (pilot + makespan of the pieces' cpu)): "
          f"{scpu:.2f} / ({dist['pilot_s']:.2f} + {dist['makespan_cpu']:.2f}) = {bound:.2f}x")
    OUT.mkdir(exist_ok=True)
    keys = list(dict.fromkeys(k for x in rows for k in x))
    with open(OUT / "benchmark_distributed.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        for x in rows:
            w.writerow(x)


if __name__ == "__main__":
    main()
