"""Benchmark: a branch of 100 limit cycles against shooting with solve_ivp, at matched accuracy.

Problem: the 2-DOF mode-coupling brake with a hardening cubic spring to ground on x1
(M = I, C = (c0 + e / s) I, K = [[W^2 + D, a], [-a, W^2 - D]], W = 2 pi 100 Hz, Hopf point at
10 rad/s; the model of analyses/cubic_brake.py and tests/cubic_model.py), read as a model file
with a ``[nonlinear]`` table. Ours: ``brakectl.limit_cycles(model, (1, 60), points=100)``
with a step that gives 100 cycles (Hopf point, CasADi build, collocation continuation,
Floquet multipliers, all included).

What a user would write instead: single shooting at each of the same 100 speeds, natural
continuation (the previous cycle as the guess): unknowns ``q1, q2, q2', T`` with ``q1'(0) = 0``
(the phase), residual ``x(T) - x(0)`` from ``solve_ivp`` (DOP853) of the state and its
variational equations together (the exact Newton Jacobian, the monodromy also giving the
Floquet multipliers), Newton until the scaled update is below ``10 rtol``, then one more
integration of the cycle with dense output for its amplitude (ours also gives amplitude and
multipliers of every cycle).

Accuracy, against shooting at ``rtol = 1e-13`` at every 10th speed: the largest relative error
of the period and of the x1 amplitude (half peak-to-peak, refined on the dense output). The
solve_ivp tolerance is lowered until its error is at most ours; both timed best of 2.

Run: ``.venv/bin/python analyses/benchmark_limit_cycles.py``; prints the ratio.
"""

from __future__ import annotations

import math
import tempfile
import time
from pathlib import Path

import numpy as np
from cubic_brake import C0, E, K, write_model
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

import brakectl

K3 = 1e12
RANGE = (1.0, 60.0)


def ours(model):
    return brakectl.limit_cycles(model, RANGE, points=100, step=0.005, max_step=0.012)


def variational(s):
    c = C0 + E / s

    def f(t, z):
        x, Phi = z[:4], z[4:].reshape(4, 4)
        q, v = x[:2], x[2:]
        acc = -c * v - K @ q
        acc[0] -= K3 * q[0] ** 3
        J = np.zeros((4, 4))
        J[:2, 2:] = np.eye(2)
        J[2:, :2] = -K
        J[2, 0] -= 3 * K3 * q[0] ** 2
        J[2:, 2:] = -c * np.eye(2)
        return np.concatenate([v, acc, (J @ Phi).ravel()])

    return f


def shoot(s, guess, rtol):
    """``(u, monodromy)`` of the cycle at speed ``s``: ``u = (q1, q2, q2', T)``, q1'(0) = 0."""
    u = np.array(guess, dtype=float)
    f = variational(s)
    for _ in range(20):
        x0 = np.array([u[0], u[1], 0.0, u[2]])
        sol = solve_ivp(f, (0, u[3]), np.concatenate([x0, np.eye(4).ravel()]),
                        method="DOP853", rtol=rtol, atol=rtol * 1e-5)
        xT, Phi = sol.y[:4, -1], sol.y[4:, -1].reshape(4, 4)
        r = xT - x0
        dxT = f(u[3], sol.y[:, -1])[:4]
        J = np.column_stack([Phi[:, 0] - [1, 0, 0, 0], Phi[:, 1] - [0, 1, 0, 0],
                             Phi[:, 3] - [0, 0, 0, 1], dxT])
        du = np.linalg.solve(J, -r)
        u = u + du
        # converged to within what the integration resolves
        if np.max(np.abs(du / np.array([1e-4, 1e-4, 1e-1, 1e-2]))) < max(1e-12, 10 * rtol):
            return u, Phi
    raise RuntimeError(f"shooting did not converge at speed {s}")


def amplitude(s, u, rtol):
    """Half peak-to-peak of x1 over one period, extrema refined on the dense output."""
    x0 = np.array([u[0], u[1], 0.0, u[2]])
    c = C0 + E / s

    def f(t, x):
        q, v = x[:2], x[2:]
        acc = -c * v - K @ q
        acc[0] -= K3 * q[0] ** 3
        return np.concatenate([v, acc])

    sol = solve_ivp(f, (0, u[3]), x0, method="DOP853", rtol=rtol, atol=rtol * 1e-5,
                    dense_output=True)
    t = np.linspace(0, u[3], 2001)
    x = sol.sol(t)[0]
    ext = []
    for sign in (1, -1):
        i = int(np.argmax(sign * x))
        lo, hi = t[max(i - 1, 0)], t[min(i + 1, t.size - 1)]
        r = minimize_scalar(lambda tt, sign=sign: -sign * sol.sol(tt)[0], bounds=(lo, hi),
                            method="bounded", options={"xatol": 1e-14})
        ext.append(sol.sol(r.x)[0])
    return (ext[0] - ext[1]) / 2


def shooting_branch(speeds, first_guess, rtol):
    out, guess = [], first_guess
    for s in speeds:
        u, Phi = shoot(s, guess, rtol)
        mu = np.linalg.eigvals(Phi)
        out.append((u, mu, amplitude(s, u, rtol)))
        guess = u
    return out


def best_of(n, fun):
    best, value = math.inf, None
    for _ in range(n):
        t0 = time.perf_counter()
        value = fun()
        best = min(best, time.perf_counter() - t0)
    return best, value


def main():
    folder = Path(tempfile.mkdtemp())
    model = brakectl.load_model(write_model(folder, f'[{{ between = ["x1"], k3 = {K3!r} }}]'))
    t_ours, lc = best_of(2, lambda: ours(model))
    b = lc.branches[0]
    speeds = b.speed
    print(f"ours: {len(b)} cycles from {speeds[0]:.4g} to {speeds[-1]:.4g} rad/s in "
          f"{t_ours:.2f} s ({b.end})")
    # first guess for shooting: our first cycle turned to q1' = 0 (a start only)
    t, x = b.orbit(0)
    k = int(np.argmax(x[0]))
    guess = [x[0, k], x[1, k], x[3, k], b.period[0]]
    check = np.arange(0, len(b), 10)
    ref = {}
    for i in check:
        u, _ = shoot(speeds[i], guess if i == 0 else ref[check[list(check).index(i) - 1]][0],
                     1e-13)
        ref[i] = (u, amplitude(speeds[i], u, 1e-13))

    def error_of(periods, amps):
        return max(max(abs(periods[j] / ref[i][0][3] - 1), abs(amps[j] / ref[i][1] - 1))
                   for j, i in enumerate(check))

    err_ours = error_of(b.period[check], b.amplitude[check, 0])
    print(f"ours: largest relative error of period and amplitude {err_ours:.2e}")
    rtol = 1e-6
    while True:
        branch = shooting_branch(speeds, guess, rtol)
        periods = [branch[i][0][3] for i in check]
        amps = [branch[i][2] for i in check]
        err = error_of(periods, amps)
        print(f"  shooting rtol {rtol:.0e}: error {err:.2e}")
        if err <= err_ours or rtol < 1e-13:
            break
        rtol /= 10
    t_shoot, _ = best_of(2, lambda: shooting_branch(speeds, guess, rtol))
    print(f"shooting with solve_ivp (DOP853, rtol {rtol:.0e}, variational equations): "
          f"{t_shoot:.2f} s for the same {len(b)} speeds")
    print(f"ratio (shooting / ours): {t_shoot / t_ours:.1f}")


if __name__ == "__main__":
    main()
