"""Benchmark: certified CasADi boundary engine against a dense eigenvalue sweep + bisection.

Per boundary point (one parameter value), both start from the parameters and return the
critical speeds in 0.01..1e4 rad/s:

* brakectl: ``stability_boundary`` (Hurwitz brackets, CasADi Newton continuation in one
  ``mapaccum`` call per branch, batched verification);
* the alternative a user would write: batched ``numpy.linalg.eigvals`` of the state matrix
  on a dense log grid of speeds, then bisection on the sign of the largest real part
  until the bracket is 1e-11 relative (the same accuracy).

Both are compared with an exact reference: the real roots of the Hurwitz determinant's
numerator polynomial in speed, computed with mpmath at 50 digits from the same matrices.
Run: ``python analyses/benchmark_boundary.py`` (prints a table and the ratios).
"""

from __future__ import annotations

import time

import mpmath as mp
import numpy as np

import brakectl

RANGE = (0.01, 1e4)
DENSE_POINTS = 1000  # ~167 per decade
RTOL = 1e-11


def exact_crossings(fam) -> list[float]:
    """Real roots in RANGE of s^6 D3(s) with a1/a3 > 0 and a sign change, mpmath 50 digits."""
    mp.mp.dps = 50

    def poly(*coefs):  # increasing powers of s
        return [mp.mpf(float(c)) for c in coefs]

    def mul(a, b):
        out = [mp.mpf(0)] * (len(a) + len(b) - 1)
        for i, x in enumerate(a):
            for j, y in enumerate(b):
                out[i + j] += x * y
        return out

    def add(a, b, sign=1):
        n = max(len(a), len(b))
        a = a + [mp.mpf(0)] * (n - len(a))
        b = b + [mp.mpf(0)] * (n - len(b))
        return [x + sign * y for x, y in zip(a, b, strict=True)]

    def entry(i, j):  # s * Q_ij as {power of lambda: polynomial in s}
        return {2: poly(0, fam.M[i, j]), 1: poly(fam.C1[i, j], fam.C0[i, j], fam.G[i, j]),
                0: poly(0, fam.K0[i, j], 0, fam.K2[i, j])}

    def emul(e, f):
        out = {}
        for la, pa in e.items():
            for lb, pb in f.items():
                out[la + lb] = add(out.get(la + lb, [mp.mpf(0)]), mul(pa, pb))
        return out

    d1, d2 = emul(entry(0, 0), entry(1, 1)), emul(entry(0, 1), entry(1, 0))
    A = [add(d1.get(k, [mp.mpf(0)]), d2.get(k, [mp.mpf(0)]), -1) for k in range(5)]
    P = add(add(mul(mul(A[1], A[2]), A[3]), mul(mul(A[4], A[1]), A[1]), -1),
            mul(mul(A[0], A[3]), A[3]), -1)
    while P and P[-1] == 0:
        P.pop()
    while P and P[0] == 0:
        P.pop(0)
    roots = mp.polyroots(P[::-1], maxsteps=400, extraprec=400)

    def val(p, s):
        return mp.polyval(p[::-1], s)

    out = []
    for r in roots:
        if abs(mp.im(r)) > 1e-30 * abs(r) or not RANGE[0] <= mp.re(r) <= RANGE[1]:
            continue
        s = mp.re(r)
        d = s * mp.mpf(10) ** -20
        if val(P, s - d) * val(P, s + d) < 0 and val(A[1], s) / val(A[3], s) > 0:
            out.append(float(s))
    return sorted(out)


def dense_sweep(fam) -> list[float]:
    """Dense batched eigenvalue sweep, then bisection on the largest real part."""
    M_inv = np.linalg.inv(fam.M)

    def state(s):
        s = np.atleast_1d(s)[:, None, None]
        A = np.zeros((s.shape[0], 4, 4))
        A[:, :2, 2:] = np.eye(2)
        A[:, 2:, :2] = -M_inv @ (fam.K0 + s**2 * fam.K2)
        A[:, 2:, 2:] = -M_inv @ (fam.C0 + fam.C1 / s + s * fam.G)
        return A

    s = np.geomspace(*RANGE, DENSE_POINTS)
    g = np.linalg.eigvals(state(s)).real.max(axis=1)
    out = []
    for i in np.flatnonzero(np.sign(g[:-1]) != np.sign(g[1:])):
        a, b, ga = s[i], s[i + 1], g[i]
        while b - a > RTOL * b:
            m = 0.5 * (a + b)
            gm = np.linalg.eigvals(state(m)).real.max()
            if np.sign(gm) == np.sign(ga):
                a, ga = m, gm
            else:
                b = m
        out.append(0.5 * (a + b))
    return out


def max_rel_error(found, exact) -> float:
    if len(found) != len(exact):
        return float("inf")
    return max((abs(f - e) / e for f, e in zip(found, exact, strict=True)), default=0.0)


def main() -> None:
    params = brakectl.preset("paper")
    cases = [("k", np.geomspace(1e5, 1e8, 120)), ("mu", np.linspace(0.05, 1.0, 120)),
             ("d", np.geomspace(0.1, 1e3, 120)), ("alpha", np.linspace(0.05, np.pi, 120))]
    print(f"per boundary point, range {RANGE[0]:g}..{RANGE[1]:g} rad/s; dense sweep: "
          f"{DENSE_POINTS} speeds + bisection to {RTOL:g}")
    print(f"{'parameter':>9} {'points':>6} {'brakectl ms':>12} {'dense ms':>9} {'ratio':>7} "
          f"{'brakectl err':>13} {'dense err':>10} {'missed by dense':>16}")
    total_ours = total_dense = 0.0
    for name, values in cases:
        brakectl.stability_boundary(params, name, values[:4], RANGE)  # build CasADi once
        t = time.perf_counter()
        b = brakectl.stability_boundary(params, name, values, RANGE, progress=False)
        t_ours = time.perf_counter() - t
        t = time.perf_counter()
        dense = [dense_sweep(brakectl.brake_family(params.with_value(name, v))) for v in values]
        t_dense = time.perf_counter() - t
        exact = [exact_crossings(brakectl.brake_family(params.with_value(name, v)))
                 for v in values]
        ours = [[c.speed for c in r.crossings] for r in b.results]
        err_ours = max(max_rel_error(f, e) for f, e in zip(ours, exact, strict=True))
        missed = sum(len(f) != len(e) for f, e in zip(dense, exact, strict=True))
        err_dense = max(max_rel_error(f, e) for f, e in zip(dense, exact, strict=True)
                        if len(f) == len(e))
        n = len(values)
        total_ours += t_ours
        total_dense += t_dense
        print(f"{name:>9} {n:>6} {1e3 * t_ours / n:>12.3f} {1e3 * t_dense / n:>9.3f} "
              f"{t_dense / t_ours:>7.1f} {err_ours:>13.1e} {err_dense:>10.1e} {missed:>16}")
    print(f"overall ratio (dense / brakectl): {total_dense / total_ours:.1f}x")


if __name__ == "__main__":
    main()
