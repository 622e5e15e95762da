"""Benchmark: ``brakectl.simulate`` (exact drivetrain, CasADi tilts) against ``solve_ivp``.

Same problem for both: the paper preset at 5 rad/s (below the critical speed), 1 s of
simulated time, 20 kHz output, the rectangular mesh-stiffness wave (70 switches). What a
user would write with scipy: DOP853 with a numpy right-hand side over the whole 16-state
model, restarted at every stiffness switch (an adaptive step across the jump would be
wrong), dense output at the sample times.

Accuracy of each is measured against a reference independent of brakectl's integrator:
``solve_ivp`` DOP853 at rtol 1e-13, restarted exactly at every switching instant, with its
own numpy right-hand side written here from the full matrices of
``brakectl.coupled_matrices`` (``M q'' = F - (K_s + k L L^T) q - (C_s + c_m L L^T + C1/W +
W G) q'``, ``W = speed + q3'``) and an absolute tolerance per state of 1e-2 rtol times the
state's excursion (from a pilot run at rtol 1e-6); its convergence is its difference from a
rerun at rtol 1e-12. The error of a run is the largest error of any of the 16 states
relative to that state's excursion in the reference. The contender's solve_ivp tolerance
is lowered in small steps (1e-10, 3e-11, 1e-11, ...; 1e-9 and 3e-10 were tried
in a first run: errors 3.4e-8 and 1.1e-8) until its error is at most
``simulate``'s error, or, if that is within 10x of the reference's convergence, at most
the larger of the two (what the reference can tell apart): matched accuracy, the loosest
tolerance that reaches it. Both are timed the same way, best of ``ROUNDS`` (``simulate``
after one warm-up call that builds and compiles the functions). About 15 min on 2 cores.

Run: ``.venv/bin/python analyses/benchmark_simulate.py``; prints the ratio.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.integrate import solve_ivp

import brakectl
from brakectl.dynamics.simulation import initial_state
from brakectl.models.coupled import I_Q3, coupled_matrices

SPEED, DURATION, RATE = 5.0, 1.0, 20000.0
ROUNDS = 3
LADDER = (1e-10, 3e-11, 1e-11, 3e-12, 1e-12, 3e-13)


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
    atol = rtol * 1e-3 * np.maximum(np.abs(x), 1e-6)
    return _piecewise(rhs, x, edges, lambda mid: K[float(ms.k(mid))], t_out, rtol, atol)


def _piecewise(rhs, x, edges, stiffness_at, t_out, rtol, atol, check=False):
    """DOP853 on each constant-stiffness segment ``[edges[i], edges[i+1]]``, restarted at
    every switch with the stiffness ``stiffness_at(midpoint)``; states at ``t_out``."""
    out = []
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        sol = solve_ivp(rhs, (a, b), x, method="DOP853", rtol=rtol, atol=atol,
                        dense_output=True, args=(stiffness_at(0.5 * (a + b)),))
        if check and not sol.success:
            raise RuntimeError(f"reference failed on [{a:g}, {b:g}] s: {sol.message}")
        inside = t_out[(t_out >= a) & (t_out < b)]
        if inside.size:
            out.append(sol.sol(inside).T)
        x = sol.y[:, -1]
    out.append(x[None, :])
    return np.vstack(out)


def reference(params, speed, t_out, rtol, atol):
    """Independent reference: DOP853 restarted exactly at every switch, right-hand side
    from the full matrices (``C1 / W`` and ``W G`` as matrices); states at ``t_out``."""
    cm = coupled_matrices(params)
    ms = brakectl.mesh_stiffness(params, speed)
    minv = 1.0 / np.diag(cm.M)
    LL = np.outer(cm.L, cm.L)
    D0 = minv[:, None] * (cm.C_s + cm.c_m * LL)
    D1, DG = minv[:, None] * cm.C1, minv[:, None] * cm.G
    f0 = minv * cm.F
    K = {k: minv[:, None] * (cm.K_s + k * LL) for k in (ms.k_min, ms.k_max)}

    def rhs(t, x, Kk):
        q, v = x[:8], x[8:]
        W = speed + v[I_Q3]
        return np.concatenate([v, f0 - Kk @ q - D0 @ v - (D1 @ v) / W - W * (DG @ v)])

    T, a2 = ms.period, ms.two_pair_duration
    n = np.arange(int(np.ceil(t_out[-1] / T)) + 1)
    switches = np.sort(np.concatenate([n * T, n * T + a2]))
    edges = np.concatenate([[0.0], switches[(switches > 0) & (switches < t_out[-1])],
                            [t_out[-1]]])
    def stiffness_at(mid):  # own phase rule, not brakectl's k(t)
        return K[ms.k_max if mid - T * np.floor(mid / T) < a2 else ms.k_min]

    return _piecewise(rhs, initial_state(params), edges, stiffness_at, t_out, rtol, atol,
                      check=True)


def excursion(X):
    return np.abs(X - X[0]).max(axis=0)


def error(X, ref):
    return float((np.abs(X - ref).max(axis=0) / excursion(ref)).max())


def main() -> None:
    params = brakectl.preset("paper")
    t_out = np.arange(int(round(DURATION * RATE)) + 1) / RATE

    t0 = time.perf_counter()
    pilot = reference(params, SPEED, t_out, 1e-6, np.full(16, 1e-12))
    atol_scale = 1e-2 * excursion(pilot)
    print(f"reference pilot (rtol 1e-6, for the per-state atol): "
          f"{time.perf_counter() - t0:.1f} s", flush=True)
    refs = {}
    for rtol in (1e-12, 1e-13):
        t0 = time.perf_counter()
        refs[rtol] = reference(params, SPEED, t_out, rtol, rtol * atol_scale)
        print(f"reference DOP853 rtol {rtol:g}: {time.perf_counter() - t0:.1f} s", flush=True)
    ref = refs[1e-13]
    e_ref = error(refs[1e-12], ref)
    print(f"reference converged? rtol 1e-12 vs 1e-13 differ by {e_ref:.1e} of the excursion")

    t0 = time.perf_counter()
    brakectl.simulate(params, SPEED, 0.001)
    print(f"first call (build + compile or load the CasADi functions): "
          f"{time.perf_counter() - t0:.2f} s")
    times = []
    for _ in range(ROUNDS):
        t0 = time.perf_counter()
        res = brakectl.simulate(params, SPEED, DURATION, sample_rate=RATE)
        times.append(time.perf_counter() - t0)
    t_casadi = min(times)
    if not np.allclose(res.time, t_out, rtol=0, atol=1e-12):
        raise RuntimeError("simulate's sample times differ from the reference's")
    e_casadi = error(res.states.T, ref)
    print(f"CasADi simulate (default 50 us step): {t_casadi:.3f} s, error {e_casadi:.2e}",
          flush=True)
    # below the reference's own floor an error cannot be measured: the contender is then
    # asked for an error at that floor (the reference's own convergence), not below
    target = max(e_casadi, e_ref)
    if e_casadi < 10 * e_ref:
        print(f"CasADi's error is within 10x of what the reference resolves "
              f"({e_ref:.1e}): the contender must reach {target:.1e}", flush=True)

    for rtol in LADDER:
        t0 = time.perf_counter()
        X = scipy_simulate(params, SPEED, t_out, rtol)
        t_scipy = time.perf_counter() - t0
        e_scipy = error(X, ref)
        print(f"solve_ivp DOP853 rtol {rtol:g}: {t_scipy:.2f} s, error {e_scipy:.2e}",
              flush=True)
        if e_scipy <= target:
            break
    for _ in range(ROUNDS - 1):  # the matched run timed like CasADi's: best of ROUNDS
        t0 = time.perf_counter()
        scipy_simulate(params, SPEED, t_out, rtol)
        t_scipy = min(t_scipy, time.perf_counter() - t0)
    print(f"solve_ivp DOP853 rtol {rtol:g}, best of {ROUNDS}: {t_scipy:.2f} s", flush=True)
    if e_scipy > target:
        raise RuntimeError(f"no solve_ivp tolerance of the ladder reaches {target:.1e}")
    print(f"speed-up at matched accuracy (rtol {rtol:g}): {t_scipy / t_casadi:.0f}x "
          f"(CasADi error {e_casadi:.1e}, solve_ivp error {e_scipy:.1e}, "
          f"reference converged to {e_ref:.0e})")


if __name__ == "__main__":
    main()
