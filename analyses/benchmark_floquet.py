"""Benchmark: a Floquet chart of 10,000 speeds against integrating each monodromy with solve_ivp.

Problem: the largest drivetrain Floquet exponents of the paper preset at 10,000 log-spaced
disc speeds from 0.1 to 3000 rad/s (``brakectl.floquet_chart``: segment exponentials of all
speeds from one eigen-decomposition per segment matrix, one batched eigenvalue call).

What a user would write instead: for each speed, the monodromy column by column with
``scipy.integrate.solve_ivp`` (DOP853, the 12 unit vectors as initial states, restarted at
the stiffness switch), then ``numpy.linalg.eigvals``. That is far too slow for 10,000
speeds, so it is timed on 12 speeds of the same grid (every 909th) and its time per speed
compared with ours (total / 10,000); both best of 2.

Accuracy, against an independent reference per speed: ``scipy.linalg.expm`` (Pade, scaling
and squaring) of the two segment matrices, product, eigenvalues. The error of a speed is
the difference of the largest non-neutral growth rate ``log|m| / T`` (1/s), the number the
chart reports (the rigid body's multiplier, within 1e-7 of 1, left out of the reference).
The solve_ivp tolerance is lowered until its error is at most ours.

Run: ``.venv/bin/python analyses/benchmark_floquet.py``; prints the ratio.
"""

from __future__ import annotations

import math
import time

import numpy as np
from scipy.integrate import solve_ivp
from scipy.linalg import expm

import brakectl
from brakectl.dynamics.coupled_floquet import drivetrain_matrix
from brakectl.dynamics.floquet_chart import drivetrain_exponents

N = 10000
SUBSET = slice(0, None, 909)


def segments(params, speed):
    cm = brakectl.coupled_matrices(params)
    ms = brakectl.mesh_stiffness(params, speed)
    return ((ms.two_pair_duration, drivetrain_matrix(cm, ms.k_max)),
            (ms.period - ms.two_pair_duration, drivetrain_matrix(cm, ms.k_min))), ms.period


def growth(Phi, T):
    m = np.linalg.eigvals(Phi)
    return np.sort(np.log(np.abs(m)) / T)[::-1]


def reference(params, speed):
    segs, T = segments(params, speed)
    Phi = np.eye(12)
    for d, A in segs:
        Phi = expm(A * d) @ Phi
    return growth(Phi, T), T


def scipy_growth(params, speed, rtol):
    """Monodromy column by column with DOP853, restarted at the switch."""
    segs, T = segments(params, speed)
    cols = []
    for j in range(12):
        x = np.eye(12)[:, j]
        for d, A in segs:
            sol = solve_ivp(lambda t, y, A=A: A @ y, (0.0, d), x, method="DOP853", rtol=rtol,
                            atol=rtol * 1e-6)
            x = sol.y[:, -1]
        cols.append(x)
    return growth(np.column_stack(cols), T)


def largest(g, T):
    """Largest growth rate apart from the rigid body's (|m - 1| <= 1e-7)."""
    return float(g[np.abs(np.exp(g * T) - 1) > 1e-7].max())


def main() -> None:
    params = brakectl.preset("paper")
    speeds = np.geomspace(0.1, 3000.0, N)
    brakectl.floquet_chart(params, speeds[:10])  # warm-up
    times = []
    for _ in range(2):
        t0 = time.perf_counter()
        ours = drivetrain_exponents(params, speeds)
        times.append(time.perf_counter() - t0)
    t_ours = min(times)
    t0 = time.perf_counter()
    chart = brakectl.floquet_chart(params, speeds)
    t_chart = time.perf_counter() - t0
    print(f"brakectl: {N} speeds, drivetrain exponents {t_ours:.2f} s (best of 2); whole chart "
          f"with {len(chart)} labelled tongues {t_chart:.2f} s", flush=True)
    sub = speeds[SUBSET]
    refs = [reference(params, s) for s in sub]
    e_ours = max(abs(g[0] - largest(ref, T)) for g, (ref, T) in zip(ours[SUBSET], refs,
                                                                      strict=True))
    print(f"brakectl error on {sub.size} speeds against expm: {e_ours:.2e} 1/s", flush=True)
    for rtol in (1e-10, 1e-12, 1e-13):
        best = math.inf
        for _ in range(2):
            t0 = time.perf_counter()
            gs = [scipy_growth(params, s, rtol) for s in sub]
            best = min(best, time.perf_counter() - t0)
        e_scipy = max(abs(largest(g, T) - largest(ref, T))
                      for g, (ref, T) in zip(gs, refs, strict=True))
        print(f"solve_ivp DOP853 rtol {rtol:g}: {best:.2f} s for {sub.size} speeds, error "
              f"{e_scipy:.2e} 1/s", flush=True)
        if e_scipy <= e_ours:
            break
    per_ours, per_scipy = t_ours / N, best / sub.size
    print(f"per speed: brakectl {per_ours * 1e6:.1f} us, solve_ivp {per_scipy * 1e3:.1f} ms; "
          f"speed-up {per_scipy / per_ours:.0f}x (errors {e_ours:.1e} and {e_scipy:.1e} 1/s; "
          f"10,000 speeds by solve_ivp: about {per_scipy * N / 60:.0f} min)")


if __name__ == "__main__":
    main()
