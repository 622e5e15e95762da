"""Benchmark: the certified interval scan on large models against two alternatives.

For each model, all three return the crossings in a speed range:

* brakectl: ``critical_speeds`` (the interval certificate of
  :mod:`brakectl.stability.interval_certificate`);
* the previous dense scan (kept here only, for this comparison): first-order adaptive
  eigenvalue scan with left and right eigenvectors at every sample, Byers' test where needed;
* the alternative a user would write: ``numpy.linalg.eigvals`` of the state matrix on a log grid
  of speeds, then ``brentq`` on the largest real part wherever it changes sign.

Models: the NLEVP ``disk_brake100`` (100 DOF, 2 pi..8 pi rad/s) and "hidden brakes": copies of
the paper's 2-DOF brake with seeded random parameters plus damped modes, mixed by one random
congruence ``T^T (.) T`` (eigenvalues unchanged), so their crossings are the blocks' (computed
here from each 2-DOF block alone with the same grid + brentq, which is exact enough for a
2-DOF block on a fine grid).

Printed: seconds (best of ``REPEAT`` for brakectl and the grid, one run of the old scan),
ratios, and what each found — the grid's missed crossings are the risk of the baseline.
Run: ``python analyses/benchmark_large_models.py`` (``--quick``: skip the old scan;
``--large``: add the 400-DOF hidden model).
"""

from __future__ import annotations

import argparse
import csv
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.io
import scipy.linalg
from scipy.optimize import brentq, linear_sum_assignment

import brakectl
from brakectl.models.family import SpeedFamily
from brakectl.stability.certification import CertificationError
from brakectl.stability.critical_speed import (
    Crossing,
    _solve_in_bracket,
    divergences,
)
from brakectl.stability.interval_certificate import axis_free

OUT = Path(__file__).parent / "out"
DISK_BRAKE = Path("/work/shared/data/nlevp/disk_brake100.mat")
REPEAT = 3
GRID = 200  # baseline grid points per model range


# -- models --------------------------------------------------------------------------------


def disk_brake100() -> brakectl.SpeedFamily:
    d = scipy.io.loadmat(DISK_BRAKE)
    n = d["M"].shape[0]
    return brakectl.SpeedFamily(M=d["M"], C0=d["D1"], C1=d["DR"], G=d["DG"],
                                K0=d["K1"] + d["KR"], K2=np.zeros((n, n)),
                                dofs=tuple(f"q{i}" for i in range(n)))


def random_brake(rng) -> brakectl.Params:
    def lu(a, b):
        return float(np.exp(rng.uniform(np.log(a), np.log(b))))

    values = {"r": float(rng.uniform(0.05, 0.3)), "h": float(rng.uniform(0.005, 0.05)),
              "I_D1": lu(0.02, 2), "I_D2": lu(0.02, 2), "I_D3": lu(0.02, 2),
              "k_t": lu(1e5, 1e8), "d_t": lu(1e-3, 10), "k": lu(1e4, 1e8), "d": lu(0.1, 1e3),
              "N0": lu(1e2, 3e4), "mu": float(rng.uniform(0.05, 0.8)),
              "alpha": float(rng.uniform(0.1, 3.0))}
    return brakectl.Params(brake=brakectl.BrakeParams(**values))


def hidden_brakes(n_brakes: int, n_damped: int, seed: int):
    """Block family (brakes + damped modes) under a random congruence, and the brakes."""
    rng = np.random.default_rng(seed)
    brakes = [random_brake(rng) for _ in range(n_brakes)]
    fams = [brakectl.brake_family(p) for p in brakes]
    w = np.exp(rng.uniform(np.log(50.0), np.log(5e3), n_damped))
    z = rng.uniform(0.5, 3.0, n_damped)
    damped = {"M": np.eye(n_damped), "C0": np.diag(2 * z * w), "K0": np.diag(w**2)}
    n = 2 * n_brakes + n_damped
    T = np.eye(n) + 0.3 * rng.standard_normal((n, n)) / math.sqrt(n)
    mats = {}
    for k in ("M", "C0", "C1", "G", "K0", "K2"):
        blocks = [getattr(f, k) for f in fams] + [damped.get(k, np.zeros((n_damped, n_damped)))]
        mats[k] = T.T @ scipy.linalg.block_diag(*blocks) @ T
    return brakectl.SpeedFamily(**mats, dofs=tuple(f"q{i}" for i in range(n))), brakes


# -- the baseline: dense eigenvalues on a grid, brentq on the largest real part --------------


def grid_brentq(family, lo, hi, points=GRID) -> list[float]:
    s = np.geomspace(lo, hi, points)
    top = np.linalg.eigvals(family.state_matrix(s)).real.max(axis=1)

    def f(x):
        return np.linalg.eigvals(family.state_matrix(x)).real.max()

    return [brentq(f, a, b, xtol=1e-14, rtol=1e-12)
            for a, b, fa, fb in zip(s[:-1], s[1:], top[:-1], top[1:], strict=True)
            if fa * fb < 0]


# -- the previous dense scan (brakectl before the interval certificate) ----------------------
@dataclass
class _Sample:
    s: float
    w: np.ndarray  # eigenvalues of A(s)
    d: np.ndarray  # d w / d s
    vr: np.ndarray  # right eigenvectors (columns)
    kappa: np.ndarray  # eigenvalue condition numbers |y| |z| / |y^H z|


def _sample(family: SpeedFamily, s: float) -> _Sample:
    A = family.state_matrix(s)
    dA = family.state_matrix_derivative(s)
    w, vl, vr = scipy.linalg.eig(A, left=True, right=True)
    yz = np.sum(vl.conj() * vr, axis=0)
    d = np.sum(vl.conj() * (dA @ vr), axis=0) / yz
    kappa = np.linalg.norm(vl, axis=0) * np.linalg.norm(vr, axis=0) / np.abs(yz)
    return _Sample(s, w, d, vr, kappa)


@dataclass(frozen=True)
class _Increments:
    """Norms of the speed-dependent parts of ``A``: ``|A(s) - A(a)|`` over ``[a, b]`` is at
    most ``c1 (1/a - 1/b) + g (b - a) + k2 (b^2 - a^2)``."""

    c1: float
    g: float
    k2: float

    @classmethod
    def of(cls, family: SpeedFamily) -> _Increments:
        def norm(X):
            return float(np.linalg.norm(np.linalg.solve(family.M, X), 2))

        return cls(norm(family.C1), norm(family.G), norm(family.K2))

    def bound(self, a: float, b: float) -> float:
        return self.c1 * (1 / a - 1 / b) + self.g * (b - a) + self.k2 * (b * b - a * a)


def _match(sa: _Sample, sb: _Sample) -> tuple[np.ndarray, np.ndarray]:
    """``perm`` with ``sb.w[perm[j]]`` the continuation of ``sa.w[j]``, and which are sure.

    A match is sure when the first-order predictions from both ends land on one
    eigenvalue each, closer to it than a third of its distance to any other eigenvalue.
    """
    h = sb.s - sa.s
    fwd = sa.w + h * sa.d
    cost = np.abs(fwd[:, None] - sb.w[None, :])
    _, perm = linear_sum_assignment(cost)
    gaps = np.abs(sb.w[:, None] - sb.w[None, :]) + np.diag(np.full(len(sb.w), np.inf))
    gap_b = gaps.min(axis=1)[perm]
    back = sb.w[perm] - h * sb.d[perm]
    gaps_a = np.abs(sa.w[:, None] - sa.w[None, :]) + np.diag(np.full(len(sa.w), np.inf))
    sure = (np.abs(fwd - sb.w[perm]) < gap_b / 3) & (np.abs(back - sa.w) < gaps_a.min(axis=1) / 3)
    return perm, sure


def old_scan_brackets(family: SpeedFamily, lo: float, hi: float, per_decade: int = 8,
          max_samples: int = 20000):
    """Brackets ``(sa, sb, j, perm)`` where tracked branch ``j`` changes the sign of Re.

    An interval ``[a, b]`` is accepted when every eigenvalue ``j`` of ``A(a)`` is either

    * matched surely to one of ``A(b)`` (first-order predictions from both ends agree)
      and, if its real part keeps its sign, stays clear of the axis by more than twice
      the largest rate of change seen: ``min |Re| > 2 h max(|Re w'(a)|, |Re w'(b)|,
      |secant|)``; or
    * clear of the axis by more than twice its first-order perturbation bound
      ``kappa_j |A(s) - A(a)|`` from both ends, whatever the matching (this covers
      eigenvalues that collide, e.g. real pairs turning complex, where derivatives and
      identities break down).

    Failing that, an interval in which every real part keeps its sign is still accepted
    when Byers' test shows that the distance of ``A(a)`` to the nearest matrix with an
    imaginary eigenvalue exceeds the bound on ``|A(s) - A(a)|`` over ``[a, b]`` (exact,
    not first order: no eigenvalue can be on the axis anywhere in the interval; this
    certifies intervals around exceptional points, where ``kappa`` is unbounded).
    Otherwise it is bisected. A surely matched branch that changes sign gives a bracket
    (an odd number of crossings; the solver then verifies one and the net count of
    crossings must explain the unstable poles at the range ends).
    """
    n_init = max(2, int(math.ceil(per_decade * math.log10(hi / lo))) + 1)
    grid = np.geomspace(lo, hi, n_init)
    samples = [_sample(family, s) for s in grid]
    incr = _Increments.of(family)
    stack = list(zip(samples[:-1], samples[1:], strict=True))
    brackets = []
    count = len(samples)
    while stack:
        sa, sb = stack.pop()
        perm, sure = _match(sa, sb)
        h = sb.s - sa.s
        ra, rb = sa.w.real, sb.w[perm].real
        rate = np.maximum.reduce([np.abs(sa.d.real), np.abs(sb.d[perm].real),
                                  np.abs(rb - ra) / h])
        same = ra * rb > 0
        clear = np.minimum(np.abs(ra), np.abs(rb)) > 2 * h * rate
        dA = incr.bound(sa.s, sb.s)
        robust = (np.abs(ra) > 2 * sa.kappa * dA) & (np.abs(rb) > 2 * sb.kappa[perm] * dA) & same
        ok = (sure & (clear | ~same)) | robust
        if not np.all(ok) and np.all(same) and axis_free(family.state_matrix(sa.s),
                                                          1.01 * dA):
            continue  # no eigenvalue can reach the axis anywhere in [a, b]
        if np.all(ok):
            for j in np.flatnonzero(~same & (sa.w.imag >= 0)):
                brackets.append((sa, sb, j, perm))
            continue
        if h < 1e-12 * sb.s:
            raise CertificationError(
                f"cannot certify the scan near {sa.s:.10g} rad/s: an eigenvalue stays on "
                "the imaginary axis or branches cannot be told apart"
            )
        count += 1
        if count > max_samples:
            raise CertificationError(f"scan needed more than {max_samples} eigenvalue samples")
        m = math.sqrt(sa.s * sb.s) if sb.s > 2 * sa.s else 0.5 * (sa.s + sb.s)
        sm = _sample(family, m)
        stack.extend([(sa, sm), (sm, sb)])
    return sorted(brackets, key=lambda br: br[0].s), count


def old_scan(family: SpeedFamily, lo: float, hi: float) -> list[Crossing]:
    out = []
    brackets, _ = old_scan_brackets(family, lo, hi)
    for sa, sb, j, perm in brackets:
        wa, wb = sa.w[j], sb.w[perm[j]]
        t = wa.real / (wa.real - wb.real)
        guess = sa.s + t * (sb.s - sa.s)
        omega = abs((1 - t) * wa.imag + t * wb.imag)
        n = family.n
        v0 = sa.vr[:n, j] if t < 0.5 else sb.vr[:n, perm[j]]

        def sign_re(s, omega=omega):
            p = family.poles(s)
            return np.sign(p[np.argmin(np.abs(p - 1j * omega))].real)

        if omega < 1e-9 * max(1.0, np.abs(sa.w).max()):
            continue  # a real eigenvalue through 0: handled by _divergences
        out.append(_solve_in_bracket(family, (sa.s, sb.s), guess, lambda s, w=omega: w,
                                     sign_re, v0))
    out.extend(divergences(family, lo, hi))
    return out




# -- the run -----------------------------------------------------------------------------------


@dataclass
class Row:
    model: str
    dof: int
    method: str
    seconds: float
    crossings: list
    note: str = ""


def best(fn, repeat):
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return min(times), out


def run_model(name, family, lo, hi, expected, old: bool) -> list[Row]:
    rows = []
    t, res = best(lambda: brakectl.critical_speeds(family, (lo, hi)), REPEAT)
    rows.append(Row(name, family.n, "brakectl", t, [c.speed for c in res.crossings],
                    f"certified; unstable poles {res.unstable_poles}"))
    t, found = best(lambda: grid_brentq(family, lo, hi), REPEAT)
    missed = [x for x in expected if not any(abs(x - y) < 1e-6 * x for y in found)]
    rows.append(Row(name, family.n, f"grid {GRID} + brentq", t, found,
                    f"missed {len(missed)} of {len(expected)}"))
    if old:
        try:
            t, found = best(lambda: [c.speed for c in old_scan(family, lo, hi)], 1)
            rows.append(Row(name, family.n, "old dense scan", t, sorted(found), "one run"))
        except CertificationError as exc:
            rows.append(Row(name, family.n, "old dense scan", math.nan, [], str(exc)))
    return rows


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="skip the old dense scan")
    ap.add_argument("--large", action="store_true", help="also the 400-DOF hidden model")
    args = ap.parse_args(argv)
    OUT.mkdir(exist_ok=True)
    rows = []
    if DISK_BRAKE.exists():
        rows += run_model("disk_brake100", disk_brake100(), 2 * math.pi, 8 * math.pi, [],
                          not args.quick)
    models = [(5, 10, 5.0, 1e4)] + ([(10, 380, 5.0, 100.0)] if args.large else [])
    for n_brakes, n_damped, lo, hi in models:
        family, brakes = hidden_brakes(n_brakes, n_damped, seed=7)
        expected = sorted(x for p in brakes
                          for x in grid_brentq(brakectl.brake_family(p), lo, hi, 4000))
        rows += run_model(f"hidden brakes x{n_brakes}", family, lo, hi, expected,
                          not args.quick and family.n <= 100)
    with open(OUT / "benchmark_large_models.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["model", "dof", "method", "seconds", "crossings", "note"])
        for r in rows:
            w.writerow([r.model, r.dof, r.method, f"{r.seconds:.4g}",
                        " ".join(f"{x:.12g}" for x in r.crossings), r.note])
    print(f"{'model':<20} {'dof':>5} {'method':<20} {'seconds':>9} {'ratio':>8}  crossings / note")
    base = {}
    for r in rows:
        if r.method == "brakectl":
            base[r.model] = r.seconds
        ratio = r.seconds / base[r.model]
        print(f"{r.model:<20} {r.dof:>5} {r.method:<20} {r.seconds:9.3f} {ratio:8.1f}  "
              f"{len(r.crossings)}; {r.note}")


if __name__ == "__main__":
    main()
