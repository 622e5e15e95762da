"""Benchmark: the certified scan on 2 local dask workers against the serial scan (issue 19).

Family (:func:`brakectl.hidden_brakes`, seed 19, ``gyroscopic=0.05``): four hidden 2-DOF
brakes plus 392 (F400, 800 states) or 996 (F1000, 2000 states) extra modes between 50 Hz and
5 kHz, mixed by one random congruence; ``--family F100`` (96 extra modes) for a quick run.

Both sides answer the same question the same way: ``brakectl.critical_speeds(family, range,
method=METHOD)``, every certified crossing in the range and the unstable counts at its ends;
serially in this process, and with ``scheduler=client`` on a warm local cluster of
``--workers`` single-threaded worker processes (brakectl's own local cluster, as
``scheduler="local"`` starts it; started before the clock, brakectl imported in every
worker; the clock includes the family's transfer, the pilot and the pieces). One
BLAS thread everywhere (the scan's own setting; the fair one on a shared machine). Serial and
distributed runs alternate (``--repeat`` rounds) so that both see the same load; the best of
each is compared. The answers must agree: the same crossings (1e-9 relative: the issue's
accuracy) with the same directions and the same end counts, and the crossings of the hidden
brakes (their own 2-DOF Hurwitz counts, exact) are checked too.

Printed per run: wall seconds, this process's CPU seconds (serial) or the workers' CPU
seconds of each piece (distributed), with the system seconds and minor page faults among
them (the cost of dask's default ``MALLOC_TRIM_THRESHOLD_``, which brakectl's local cluster
leaves unset: ``docs/distributed.md``), the 1-minute load average before and after, and the
ratio serial / distributed of the best runs. Two load-independent figures besides:

* work ratio: the serial scan's CPU seconds over the sum of the pieces' CPU seconds (below 1:
  the pieces' extra samples at their ends and their steps started afresh);
* CPU-bound speed-up: the serial CPU seconds over the pilot's CPU time (its samples in rounds
  of ``--workers``, each the CPU seconds of a pilot sample here) plus the makespan of the
  pieces' CPU seconds on ``--workers`` free cores (each piece to the first idle worker, in
  submission order, as the scheduler hands them out): what the wall ratio would be on an
  otherwise idle machine, transfers and scheduling aside.

The serial run also counts the dense scan's samples (``interval_certificate.sample``) and
compares them with the pilot's estimate (:func:`~brakectl.stability.engines.distributed.
work_profile`, from :data:`PILOT_SPEEDS` speeds), the estimate ``--estimate`` uses.

``--estimate``: the inputs of the cluster estimate in ``docs/distributed.md``, no scan:

* the CPU seconds of ``numpy.linalg.eig`` (eigenvectors too, as a scan sample) of a random
  ``n x n`` matrix at :data:`EIG_SIZES` (best of 2), and the fit ``t = c n^3``;
* for F400 and F1000 over the whole range 0.5..3000 rad/s: the CPU seconds of one scan sample
  with its clear radius (a pilot sample) and the pilot's expected samples of the range.

Run: ``python analyses/benchmark_distributed.py --family F400 --range 5 20`` (minutes on a
free machine); the default is F1000 on 0.5..3000 rad/s. Results in
``analyses/out/benchmark_distributed.csv`` (``--estimate``: ``benchmark_distributed_estimate.csv``).
"""

from __future__ import annotations

import argparse
import contextlib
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
PILOT_SPEEDS = 9
"""Pilot speeds (log-spaced, ends included) of the sample estimate."""
EIG_SIZES = (250, 500, 1000, 1500, 2000, 3000)


def family(name: str):
    return brakectl.hidden_brakes(4, EXTRA[name], **COMMON)


def makespan(costs, workers: int) -> float:
    """Finish time of ``costs`` handed in order to the first idle of ``workers``."""
    idle = [0.0] * workers
    for c in costs:
        heapq.heappush(idle, heapq.heappop(idle) + c)
    return max(idle)


def faults() -> int:
    """Minor page faults of this process so far."""
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt


@contextlib.contextmanager
def count_samples():
    """A counter of the dense certified scan's samples in the ``with`` block (wraps
    ``interval_certificate.sample``; this process only)."""
    from brakectl.stability.engines import interval_certificate as ic

    count = [0]
    original = ic.sample

    def counting(*args, **kwargs):
        count[0] += 1
        return original(*args, **kwargs)

    ic.sample = counting
    try:
        yield count
    finally:
        ic.sample = original


def pilot(fam, lo: float, hi: float, points: int = PILOT_SPEEDS):
    """``(expected samples, CPU seconds per pilot sample)`` of the scan of ``fam`` on
    ``[lo, hi]`` from ``points`` pilot samples here."""
    from brakectl.stability.engines.distributed import pilot_sample, split_points, work_profile

    speeds = split_points(lo, hi, points - 1)
    c0 = time.process_time()
    density = [pilot_sample(fam, s)[0] for s in speeds]
    per = (time.process_time() - c0) / len(speeds)
    return float(work_profile(lo, hi, speeds, density)[1][-1]), per


def eig_seconds(n: int, repeat: int = 2) -> float:
    import numpy as np

    A = np.random.default_rng(n).standard_normal((n, n))
    best = float("inf")
    for _ in range(repeat):
        c0 = time.process_time()
        np.linalg.eig(A)
        best = min(best, time.process_time() - c0)
    return best


def estimate() -> None:
    import numpy as np

    rows = []
    for n in EIG_SIZES:
        t = eig_seconds(n)
        rows.append({"what": "eig", "n": n, "cpu_s": t, "load": os.getloadavg()[0]})
        print(f"eig {n:5d} x {n:<5d} {t:8.3f} s cpu  load {rows[-1]['load']:.1f}", flush=True)
    n = np.array([r["n"] for r in rows], float)
    t = np.array([r["cpu_s"] for r in rows])
    big = n >= 1000  # below, the cubic term does not dominate yet
    c = float(np.exp(np.mean(np.log(t[big] / n[big] ** 3))))
    slope = float(np.polyfit(np.log(n[big]), np.log(t[big]), 1)[0])
    print(f"fit t = c n^3 over n >= 1000: c = {c:.3e} s (free slope {slope:.2f}); "
          f"n = 10000: {c * 1e12:.0f} s")
    lo, hi = COMMON["speed_range"]
    for name in ("F400", "F1000"):
        fam = family(name)[0].dense()
        samples, per = pilot(fam, lo, hi)
        rows.append({"what": name, "n": 2 * fam.n, "cpu_s": per, "samples": samples,
                     "load": os.getloadavg()[0]})
        print(f"{name}: {2 * fam.n} states, {per:.2f} s cpu per scan sample "
              f"({per / (c * (2 * fam.n) ** 3):.2f} eig), pilot's expected samples over "
              f"{lo:g}..{hi:g} rad/s: {samples:.0f}  load {rows[-1]['load']:.1f}", flush=True)
    OUT.mkdir(exist_ok=True)
    with open(OUT / "benchmark_distributed_estimate.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(dict.fromkeys(k for x in rows for k in x)))
        w.writeheader()
        w.writerows(rows)


def check(result, reference, exact) -> None:
    got = [(c.value, c.direction) for c in result.crossings]
    ref = [(c.value, c.direction) for c in reference.crossings]
    if len(got) != len(ref) or result.unstable_poles != reference.unstable_poles or any(
            d1 != d2 or abs(v1 - v2) > RTOL * v2
            for (v1, d1), (v2, d2) in zip(got, ref, strict=True)):
        raise SystemExit(f"the answers differ: {got} {result.unstable_poles} against "
                         f"{ref} {reference.unstable_poles}")
    if len(got) != len(exact) or any(abs(v - x) > RTOL * x
                                     for (v, _), x in zip(got, exact, strict=True)):
        raise SystemExit(f"crossings {got} are not the hidden brakes' {exact}")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--family", choices=sorted(EXTRA), default="F1000")
    ap.add_argument("--range", nargs=2, type=float, default=COMMON["speed_range"],
                    metavar=("LO", "HI"))
    ap.add_argument("--method", default="auto", help="critical_speeds(method=...)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--no-pilot-check", action="store_true",
                    help="skip the pilot's sample estimate at the end (9 full samples here)")
    ap.add_argument("--estimate", action="store_true",
                    help="the inputs of the cluster estimate only (eig times, pilot samples)")
    args = ap.parse_args(argv)
    if args.estimate:
        from brakectl.models.family import one_blas_thread

        with one_blas_thread():
            return estimate()
    from brakectl.stability.engines.cluster import close, local_cluster

    lo, hi = args.range
    fam, brakes = family(args.family)
    exact = sorted(c.speed for p in brakes for c in brakectl.critical_speeds(p, (lo, hi)))
    fam = fam.dense()
    print(f"{args.family}: {fam.n} DOF ({2 * fam.n} states), {lo:g}..{hi:g} rad/s, "
          f"method={args.method}, {args.workers} workers, {os.cpu_count()} cores; "
          f"hidden brakes' crossings {[f'{x:.6g}' for x in exact]}")
    rows = []
    client = local_cluster(args.workers)  # brakectl's own: what scheduler="local" starts
    try:
        client.run(lambda: __import__("brakectl.stability.engines.interval_certificate"))
        reference = None
        for r in range(args.repeat):
            for mode in ("serial", "distributed"):
                load0 = os.getloadavg()[0]
                with count_samples() if mode == "serial" else contextlib.nullcontext() as n:
                    t0, c0 = time.perf_counter(), time.process_time()
                    s0, f0 = os.times().system, faults()
                    res = brakectl.critical_speeds(fam, (lo, hi), method=args.method,
                                                   scheduler=client if mode != "serial" else None)
                    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
                    sys_s, flt = os.times().system - s0, faults() - f0
                load1 = os.getloadavg()[0]
                reference = reference or res
                check(res, reference, exact)
                row = {"round": r, "mode": mode, "method": res.method, "wall_s": wall,
                       "load_before": load0, "load_after": load1, "crossings": len(res.crossings),
                       "ends": res.unstable_poles}
                if mode == "serial":
                    row.update(cpu_s=cpu, samples=n[0], sys_s=sys_s, page_faults=flt)
                else:
                    info = res.cluster
                    if info is None:
                        raise SystemExit("the scan ran here, not on the cluster (model too "
                                         "small: DISTRIBUTE_ABOVE_STATES)")
                    row.update(cpu_s=sum(info["piece_cpu_seconds"]), pieces=info["pieces"],
                               sys_s=sum(info["piece_system_seconds"]),
                               page_faults=sum(info["piece_page_faults"]),
                               blas_threads=max(info["piece_blas_threads"]),
                               tasks=info["tasks_run"], pilot_s=info["pilot_seconds"],
                               pilot_cpu=sum(info["pilot_cpu_seconds"]),
                               piece_cpu=[round(x, 2) for x in info["piece_cpu_seconds"]],
                               piece_wall=[round(x, 2) for x in info["piece_seconds"]],
                               pilot_speeds=len(info["pilot_speeds"]),
                               split_points=[round(x, 6) for x in info["split_points"]],
                               makespan_cpu=makespan(info["piece_cpu_seconds"], args.workers))
                rows.append(row)
                print(f"round {r} {mode:<12} {wall:8.2f} s wall  {row['cpu_s']:8.2f} s cpu "
                      f"({row['sys_s']:.2f} s system, {row['page_faults']} page faults)  "
                      f"load {load0:.1f} -> {load1:.1f}"
                      + (f"  pilot {row['pilot_s']:.2f} s, {row['pieces']} pieces, cpu "
                         f"{row['piece_cpu']} s, wall {row['piece_wall']} s"
                         if mode != "serial" else ""), flush=True)
    finally:
        close(client)
    if args.no_pilot_check:  # the CPU seconds of a pilot sample from the cluster's pilot
        per = rows[1]["pilot_cpu"] / rows[1]["pilot_speeds"]
    else:
        expected, per = pilot(fam, lo, hi)
        print(f"samples of the serial scan: {rows[0]['samples']} counted, {expected:.0f} "
              f"expected by the pilot ({PILOT_SPEEDS} speeds; {per:.2f} s cpu per pilot "
              "sample)")
    serial = min((x for x in rows if x["mode"] == "serial"), key=lambda x: x["wall_s"])
    dist = min((x for x in rows if x["mode"] != "serial"), key=lambda x: x["wall_s"])
    scpu = min(x["cpu_s"] for x in rows if x["mode"] == "serial")
    print(f"speed-up (best wall): {serial['wall_s']:.2f} s / {dist['wall_s']:.2f} s = "
          f"{serial['wall_s'] / dist['wall_s']:.2f}x on {args.workers} workers")
    print(f"work ratio (serial cpu / pieces' cpu): {scpu:.2f} / {dist['cpu_s']:.2f} = "
          f"{scpu / dist['cpu_s']:.2f}")
    pilot_cpu = -(-dist["pilot_speeds"] // args.workers) * per
    bound = scpu / (pilot_cpu + dist["makespan_cpu"])
    print(f"CPU-bound speed-up (serial cpu / (pilot cpu + makespan of the pieces' cpu)): "
          f"{scpu:.2f} / ({pilot_cpu:.2f} + {dist['makespan_cpu']:.2f}) = {bound:.2f}x")
    OUT.mkdir(exist_ok=True)
    keys = list(dict.fromkeys(k for x in rows for k in x))
    with open(OUT / "benchmark_distributed.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        for x in rows:
            w.writerow(x)


if __name__ == "__main__":
    main()
