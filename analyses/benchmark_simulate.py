"""Benchmark: the CasADi integrator of ``brakectl.simulate`` against ``scipy.integrate.solve_ivp``.

Same problem for both: the paper preset at 12 rad/s (above the critical speed, brake
squealing), 1 s of simulated time, 20 kHz output, the rectangular mesh-stiffness wave
(168 switches). What a user would write with scipy: DOP853 with a numpy right-hand side,
restarted at every stiffness switch (an adaptive step across the jump would be wrong),
dense output at the sample times. Accuracy of each is measured against a tight reference
(``simulate`` with a quarter of the default step, which agrees with DOP853 at rtol 1e-13 to
5e-11 on 0.05 s; see ``analyses/README.md``): the largest error of each of the 16 states
relative to its excursion. The solve_ivp tolerance is lowered until its error is at most
the CasADi error (matched accuracy), then both are timed (best of 3 for CasADi, after one
warm-up call that builds and compiles the functions).

Run: ``.venv/bin/python analyses/benchmark_simulate.py``; prints the ratio.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.integrate import solve_ivp

import brakectl
from brakectl.coupled import coupled_matrices
from brakectl.simulate import initial_state

SPEED, DURATION, RATE = 12.0, 1.0, 20000.0


def scipy_simulate(params, speed, t_out, rtol):
    """DOP853 restarted at every switch, numpy right-hand side; states at ``t_out``."""
    cm = coupled_matrices(params)
    ms = brakectl.mesh_stiffness(params, speed)
    minv = 1.0 / np.diag(cm.M)
    K = {k: minv[:, None] * cm.stiffness(k) for k in (ms.k_min, ms.k_max)}
    C0 = minv[:, None] * (cm.C_s + cm.c_m * np.outer(cm.L, cm.L))
    c1, g5, g6 = cm.C1[5, 5] * minv[5], cm.G[5, 6] * minv[5], cm.G[5, 6] * minv[6]
    f0 = minv * cm.F

    def rhs(t, x, Kk):
        q, v = x[:8], x[8:]
        W = speed + v[7]
        a = f0 - Kk @ q - C0 @ v
        a[5] -= c1 / W * v[5] + W * g5 * v[6]
        a[6] += W * g6 * v[5]
        return np.concatenate([v, a])

    edges = np.concatenate([[0.0], ms.switching_times(t_out[-1]), [t_out[-1]]])
    x = initial_state(params)
    out = []
    scale = np.maximum(np.abs(x), 1e-6)
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        Kk = K[float(ms.k(0.5 * (a + b)))]
        sol = solve_ivp(rhs, (a, b), x, method="DOP853", rtol=rtol, atol=rtol * 1e-3 * scale,
                        dense_output=True, args=(Kk,))
        inside = t_out[(t_out >= a) & (t_out < b)]
        if inside.size:
            out.append(sol.sol(inside).T)
        x = sol.y[:, -1]
    out.append(x[None, :])
    return np.vstack(out)


def error(X, ref):
    amp = np.abs(ref - ref[0]).max(axis=0)
    return float((np.abs(X - ref).max(axis=0) / amp).max())


def main() -> None:
    params = brakectl.preset("paper")
    t0 = time.perf_counter()
    brakectl.simulate(params, SPEED, 0.001)
    print(f"first call (build + compile or load the CasADi functions): "
          f"{time.perf_counter() - t0:.2f} s")
    ref_res = brakectl.simulate(params, SPEED, DURATION, sample_rate=RATE, max_step=1.25e-5)
    ref = np.column_stack([ref_res.q, ref_res.q_dot])
    t_out = ref_res.t

    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        res = brakectl.simulate(params, SPEED, DURATION, sample_rate=RATE)
        times.append(time.perf_counter() - t0)
    t_casadi = min(times)
    e_casadi = error(np.column_stack([res.q, res.q_dot]), ref)
    print(f"CasADi simulate (default 50 us step): {t_casadi:.3f} s, error {e_casadi:.2e}")

    for rtol in (1e-7, 1e-8, 1e-9, 1e-10):
        t0 = time.perf_counter()
        X = scipy_simulate(params, SPEED, t_out, rtol)
        t_scipy = time.perf_counter() - t0
        e_scipy = error(X, ref)
        print(f"solve_ivp DOP853 rtol {rtol:g}: {t_scipy:.2f} s, error {e_scipy:.2e}")
        if e_scipy <= e_casadi:
            break
    print(f"speed-up at matched accuracy: {t_scipy / t_casadi:.0f}x "
          f"(CasADi error {e_casadi:.1e}, solve_ivp error {e_scipy:.1e})")


if __name__ == "__main__":
    main()
