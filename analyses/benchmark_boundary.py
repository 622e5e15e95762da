"""Benchmark: certified CasADi boundary engine against a dense eigenvalue sweep + brentq.

Per boundary point (one parameter value), every side starts from the parameters and
returns the critical speeds in 0.01..1e4 rad/s:

* brakectl: ``stability_boundary`` (Hurwitz brackets, CasADi Newton continuation in one
  ``mapaccum`` call per branch, batched verification);
* the alternative a competent user would write (the baseline the ratio is quoted
  against): batched ``numpy.linalg.eigvals`` of the state matrix on 200 log-spaced speeds
  (about 33 per decade), then ``scipy.optimize.brentq`` on the largest real part in each
  bracket with a sign change, to 1e-11 relative (the same accuracy);
* for comparison, the weaker sweep of earlier versions of this benchmark: 1000 speeds and
  bisection to the same accuracy.

Every side is timed the same way: the best of ``ROUNDS`` interleaved rounds, each round
the whole grid of 120 values. All are compared with an exact reference, the real roots of
the Hurwitz determinant's numerator polynomial in speed, computed with mpmath at 50 digits
from the same matrices. The risk a grid carries (two crossings between neighbouring
speeds go unseen, and nothing tells) is measured, not asserted: on ``N_RANDOM`` random
brake parameter sets (the distribution of ``tests/stability/test_critical_speed.py``: log-uniform
over decades) the number of sets where a 100-, 200- or 1000-point grid counts a different
number of crossings than the exact roots.

Run: ``python analyses/benchmark_boundary.py`` (about a minute; prints tables and ratios);
``main(quick=True)`` is the few-second smoke run of the tests.
"""

from __future__ import annotations

import time

import mpmath as mp
import numpy as np
from scipy.optimize import brentq

import brakectl

RANGE = (0.01, 1e4)
RTOL = 1e-11
ROUNDS = 5
N_RANDOM = 400
SEED = 2031
GRIDS = (100, 200, 1000)  # for the missed-crossing count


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
    try:
        roots = mp.polyroots(P, asc=True, maxsteps=400, extraprec=400)
    except TypeError:  # mpmath < 1.4 takes the coefficients highest power first
        roots = mp.polyroots(P[::-1], maxsteps=400, extraprec=400)

    def val(p, s):
        return mp.fsum(c * s**i for i, c in enumerate(p))  # increasing powers

    out = []
    for r in roots:
        if abs(mp.im(r)) > 1e-30 * abs(r) or not RANGE[0] <= mp.re(r) <= RANGE[1]:
            continue
        s = mp.re(r)
        d = s * mp.mpf(10) ** -20
        if val(P, s - d) * val(P, s + d) < 0 and val(A[1], s) / val(A[3], s) > 0:
            out.append(float(s))
    return sorted(out)


def _state_matrices(fam):
    M_inv = np.linalg.inv(fam.M)

    def state(s):
        s = np.atleast_1d(s)[:, None, None]
        A = np.zeros((s.shape[0], 4, 4))
        A[:, :2, 2:] = np.eye(2)
        A[:, 2:, :2] = -M_inv @ (fam.K0 + s**2 * fam.K2)
        A[:, 2:, 2:] = -M_inv @ (fam.C0 + fam.C1 / s + s * fam.G)
        return A

    return state


def grid_brackets(fam, points):
    """The state-matrix function and the grid cells where the largest real part changes sign."""
    state = _state_matrices(fam)
    s = np.geomspace(*RANGE, points)
    g = np.linalg.eigvals(state(s)).real.max(axis=1)
    cells = np.flatnonzero(np.sign(g[:-1]) != np.sign(g[1:]))
    return state, s, g, cells


def dense_brentq(fam, points=200) -> list[float]:
    """Dense batched eigenvalue sweep, then brentq on the largest real part (the baseline)."""
    state, s, _, cells = grid_brackets(fam, points)

    def growth(x):
        return np.linalg.eigvals(state(x)[0]).real.max()

    return [brentq(growth, s[i], s[i + 1], xtol=1e-3 * RTOL * s[i], rtol=RTOL) for i in cells]


def dense_bisection(fam, points=1000) -> list[float]:
    """Dense batched eigenvalue sweep, then bisection on the largest real part (weaker)."""
    state, s, g, cells = grid_brackets(fam, points)
    out = []
    for i in cells:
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


def draw_brake(rng) -> dict:
    """Brake parameters far from the presets (log-uniform over decades where they span).

    The distribution of ``tests/stability/test_critical_speed.py``, written out again on purpose: an
    analysis script imports the installed package only, never the tests.
    """

    def lu(a, b):
        return float(np.exp(rng.uniform(np.log(a), np.log(b))))

    return {"r": float(rng.uniform(0.05, 0.3)), "h": float(rng.uniform(0.005, 0.05)),
            "I_D1": lu(0.02, 2), "I_D2": lu(0.02, 2), "I_D3": lu(0.02, 2),
            "k_t": lu(1e5, 1e8), "d_t": lu(1e-3, 10), "k": lu(1e4, 1e8), "d": lu(0.1, 1e3),
            "N0": lu(1e2, 3e4), "mu": float(rng.uniform(0.05, 0.8)),
            "alpha": float(rng.uniform(0.1, 3.0))}


def missed_by_grids(n_sets: int) -> tuple[int, int, dict[int, int], int]:
    """``(sets, sets with crossings, {grid points: sets miscounted}, brakectl miscounted)``."""
    rng = np.random.default_rng(SEED)
    missed = dict.fromkeys(GRIDS, 0)
    with_crossings = ours_missed = 0
    for i in range(n_sets):
        model = ("four_contact", "two_contact")[i % 2]
        params = brakectl.Params(model=model, brake=brakectl.BrakeParams(**draw_brake(rng)))
        fam = brakectl.brake_family(params)
        exact = exact_crossings(fam)
        with_crossings += bool(exact)
        for points in GRIDS:
            missed[points] += len(grid_brackets(fam, points)[3]) != len(exact)
        ours_missed += len(brakectl.critical_speeds(params, RANGE).crossings) != len(exact)
    return n_sets, with_crossings, missed, ours_missed


def missed_near_fold(n_values: int) -> tuple[float, list[tuple[float, dict[int, bool]]]]:
    """Where each grid starts to miss the narrow unstable window next to the fold in k.

    The paper preset's contact stiffness ``k*`` where two crossings are born (about 2.9e5
    N/m, Fig. 7) by bisection on the exact count; then at ``k = k* (1 + offset)`` whether
    each grid sees both crossings. Returns ``(k*, [(offset, {points: missed})])``.
    """
    params = brakectl.preset("paper")

    def count(k):
        return len(exact_crossings(brakectl.brake_family(params.with_value("k", k))))

    a, b = 2e5, 3e5
    while b - a > 1e-12 * b:
        m = 0.5 * (a + b)
        a, b = (a, m) if count(m) else (m, b)
    rows = []
    for offset in np.geomspace(1e-8, 1e-1, n_values):
        fam = brakectl.brake_family(params.with_value("k", b * (1 + offset)))
        n = len(exact_crossings(fam))
        rows.append((float(offset), {p: len(grid_brackets(fam, p)[3]) != n for p in GRIDS}))
    return b, rows


def timed(fn) -> tuple[float, object]:
    """Wall time of one call, and its result."""
    t = time.perf_counter()
    out = fn()
    return time.perf_counter() - t, out


def max_rel_error(found, exact) -> float:
    if len(found) != len(exact):
        return float("inf")
    return max((abs(f - e) / e for f, e in zip(found, exact, strict=True)), default=0.0)


def main(quick: bool = False) -> dict:
    """Run the benchmark; ``quick`` (a smoke run): 6 values, 1 round, 6 random sets."""
    params = brakectl.preset("paper")
    n, rounds, n_random = (6, 1, 6) if quick else (120, ROUNDS, N_RANDOM)
    cases = [("k", np.geomspace(1e5, 1e8, n)), ("mu", np.linspace(0.05, 1.0, n)),
             ("d", np.geomspace(0.1, 1e3, n)), ("alpha", np.linspace(0.05, np.pi, n))]
    sides = {"brentq200": dense_brentq, "bisect1000": dense_bisection}
    print(f"per boundary point, range {RANGE[0]:g}..{RANGE[1]:g} rad/s, best of {rounds} "
          f"rounds; brentq200: 200 speeds + brentq, bisect1000: 1000 speeds + bisection, "
          f"both to {RTOL:g}")
    print(f"{'parameter':>9} {'points':>6} {'brakectl ms':>12} {'brentq200 ms':>13} "
          f"{'bisect1000 ms':>14} {'ratio':>6} {'ratio1000':>9} {'brakectl err':>13} "
          f"{'brentq200 err':>14} {'bisect1000 err':>15} {'missed 200/1000':>16}")
    total = dict.fromkeys(["brakectl", *sides], 0.0)
    for name, values in cases:
        brakectl.stability_boundary(params, name, values[:4], RANGE)  # build CasADi once
        fams = [brakectl.brake_family(params.with_value(name, v)) for v in values]
        exact = [exact_crossings(f) for f in fams]
        times = dict.fromkeys(total, float("inf"))
        found = {}
        for _ in range(rounds):  # best of interleaved rounds: load hits every side alike
            t, b = timed(lambda name=name, values=values: brakectl.stability_boundary(
                params, name, values, RANGE, progress=False))
            times["brakectl"] = min(times["brakectl"], t)
            found["brakectl"] = [[c.speed for c in r.crossings] for r in b.results]
            for side, fn in sides.items():
                t, found[side] = timed(lambda name=name, values=values, fn=fn: [
                    fn(brakectl.brake_family(params.with_value(name, v))) for v in values])
                times[side] = min(times[side], t)
        err = {k: max((max_rel_error(f, e) for f, e in zip(v, exact, strict=True)
                       if len(f) == len(e)), default=0.0) for k, v in found.items()}
        missed = {k: sum(len(f) != len(e) for f, e in zip(v, exact, strict=True))
                  for k, v in found.items()}
        for k in total:
            total[k] += times[k]
        ms = {k: 1e3 * t / len(values) for k, t in times.items()}
        print(f"{name:>9} {len(values):>6} {ms['brakectl']:>12.3f} {ms['brentq200']:>13.3f} "
              f"{ms['bisect1000']:>14.3f} {times['brentq200'] / times['brakectl']:>6.1f} "
              f"{times['bisect1000'] / times['brakectl']:>9.1f} {err['brakectl']:>13.1e} "
              f"{err['brentq200']:>14.1e} {err['bisect1000']:>15.1e} "
              f"{missed['brentq200']:>8}/{missed['bisect1000']:<7}"
              + (f"  brakectl missed {missed['brakectl']}" if missed["brakectl"] else ""))
    ratio = total["brentq200"] / total["brakectl"]
    print(f"overall ratio against 200 speeds + brentq: {ratio:.1f}x "
          f"(against 1000 speeds + bisection: {total['bisect1000'] / total['brakectl']:.1f}x)")
    sets, with_crossings, missed, ours = missed_by_grids(n_random)
    print(f"{sets} random parameter sets ({with_crossings} with crossings in range): sets whose "
          "crossing count a grid gets wrong: "
          + ", ".join(f"{p} speeds {m} ({100 * m / sets:.1f} %)" for p, m in missed.items())
          + f"; brakectl {ours}")
    k_fold, rows = missed_near_fold(4 if quick else 29)
    print(f"next to the fold at k* = {k_fold:.10g} N/m (paper preset), {len(rows)} values "
          f"k = k* (1 + offset), offsets {rows[0][0]:.0e}..{rows[-1][0]:.0e} (log-spaced): "
          "windows missed: " + ", ".join(
              f"{p} speeds {sum(m[p] for _, m in rows)} (largest offset missed "
              + (f"{max(o for o, m in rows if m[p]):.1e})" if any(m[p] for _, m in rows)
                 else "none)") for p in GRIDS) + "; brakectl counts every one exactly or "
          "refuses")
    return {"ratio": ratio, "missed": missed, "brakectl_missed": ours, "fold": rows}
