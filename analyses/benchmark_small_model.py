"""Benchmark: the fixed cost of ``critical_speeds`` on the smallest model (2 DOF).

For the paper preset (its speed family built once), in one run:

* brakectl: ``brakectl.critical_speeds(fam)`` (Hurwitz brackets, CasADi Newton, verified
  counts; range 0.01..1e4 rad/s);
* the baseline a competent user would write (``dense_brentq`` of ``benchmark_boundary.py``):
  batched ``numpy.linalg.eigvals`` on 200 log-spaced speeds, then ``scipy.optimize.brentq``
  on the largest real part in each bracket with a sign change, to 1e-11 relative;
* what pinning BLAS to one thread costs per use: ``threadpoolctl.threadpool_limits`` (which
  finds the loaded libraries again on every call; brakectl made three such calls per 2-DOF
  result before issue 17) against brakectl's ``one_blas_thread`` (one cached
  ``ThreadpoolController``, ``controller.limit``).

Each timing is the best of ``RUNS`` interleaved runs (best, not mean: the machine is shared).
Both crossing speeds are compared with the exact roots of the Hurwitz determinant's numerator
(mpmath, ``benchmark_boundary.exact_crossings``). Timings are never asserted anywhere.

Run: ``.venv/bin/python analyses/benchmark_small_model.py``; ``main(quick=True)`` is the smoke
run of the tests.
"""

from __future__ import annotations

import os
import time

from benchmark_boundary import RANGE, dense_brentq, exact_crossings, max_rel_error

import brakectl
from brakectl.models.family import one_blas_thread

RUNS = 300


def best_of(fns: dict, runs: int) -> dict:
    """Best wall time (s) of each callable over ``runs`` interleaved runs."""
    best = dict.fromkeys(fns, float("inf"))
    for _ in range(runs):
        for name, fn in fns.items():
            t = time.perf_counter()
            fn()
            best[name] = min(best[name], time.perf_counter() - t)
    return best


def main(quick: bool = False) -> dict:
    from threadpoolctl import threadpool_limits

    fam = brakectl.brake_family(brakectl.preset("paper"))

    def ours():
        return [c.speed for c in brakectl.critical_speeds(fam, RANGE)]

    def pin_rescan():
        with threadpool_limits(limits=1, user_api="blas"):
            pass

    def pin_cached():
        with one_blas_thread():
            pass

    ours()  # CasADi's rootfinder is built once per size: not part of a call's cost
    t = best_of({"brakectl": ours, "brentq200": lambda: dense_brentq(fam),
                 "threadpool_limits": pin_rescan, "one_blas_thread": pin_cached},
                runs=5 if quick else RUNS)
    exact = exact_crossings(fam)
    out = {"brakectl_ms": 1e3 * t["brakectl"], "brentq200_ms": 1e3 * t["brentq200"],
           "ratio": t["brentq200"] / t["brakectl"],
           "threadpool_limits_ms": 1e3 * t["threadpool_limits"],
           "one_blas_thread_ms": 1e3 * t["one_blas_thread"],
           "brakectl_err": max_rel_error(ours(), exact),
           "brentq200_err": max_rel_error(dense_brentq(fam), exact)}
    print(f"2-DOF paper preset, critical speeds in {RANGE[0]:g}..{RANGE[1]:g} rad/s, best of "
          f"{5 if quick else RUNS} runs, load average {os.getloadavg()[0]:.1f}")
    print(f"  brakectl critical_speeds  {out['brakectl_ms']:8.3f} ms   "
          f"error {out['brakectl_err']:.1e}")
    print(f"  brentq200 baseline        {out['brentq200_ms']:8.3f} ms   "
          f"error {out['brentq200_err']:.1e}")
    print(f"  ratio baseline / brakectl {out['ratio']:8.2f}")
    print(f"  pin BLAS once: threadpool_limits {out['threadpool_limits_ms']:.3f} ms, "
          f"one_blas_thread {out['one_blas_thread_ms']:.4f} ms")
    return out


if __name__ == "__main__":
    main()
