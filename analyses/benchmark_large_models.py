"""Benchmark: certified critical speeds of large models against the alternatives a user has.

Every method returns the crossings in a speed range:

* brakectl: ``critical_speeds`` — for the small models the certified interval scan
  (:mod:`brakectl.stability.engines.interval_certificate`); for the large ones (``--large``) the
  reduced-model path (``frequency_band=`` given, more than 150 DOF: modal basis below twice the
  band's upper end, certified scan of the reduced model, every crossing repaired on the full
  model);
* the dense certified scan (``method="scan"``) on the large models: one run at 400 DOF; at
  2000 DOF an *estimate*: the cost of one of its samples (one dense eigen-decomposition of the
  4000 x 4000 state matrix with eigenvectors, timed once) times the 400-DOF run's sample count;
* the previous dense scan (kept here only, for this comparison, small models): first-order
  adaptive eigenvalue scan with left and right eigenvectors at every sample;
* the alternative a user would write: ``numpy.linalg.eigvals`` of the state matrix on a
  200-point log grid of speeds, then ``brentq`` wherever the number of unstable poles changes
  between two grid speeds, on the ``c+1``-th largest real part (``c`` the count at the cell's
  left end; an order statistic is continuous, and unlike the largest real part it still sees
  a second mode crossing while a first one is unstable). At 2000 DOF dense eigenvalues are out
  of reach (one 4000 x 4000 ``eigvals`` takes about a minute), so the user's grid takes the
  poles in the band from ``scipy.sparse.linalg.eigs`` in shift-invert mode (shift on the axis
  at the band's centre, ``k`` doubled until the farthest pole found lies beyond the band's
  ends), and ``brentq`` the real part of the pole nearest ``i omega`` of the crossing mode
  (``eigs`` with that shift, ``k = 1``).

Models (:func:`brakectl.hidden_brakes`): 2-DOF brakes with seeded random parameters and stable
extra modes, mixed by one random congruence (eigenvalues unchanged), so the reference crossings
are the brakes' own (2-DOF Hurwitz count, ``critical_speeds`` of each brake's ``Params``); and
the NLEVP ``disk_brake100`` (100 DOF, 2 pi..8 pi rad/s; no crossing).

Printed: seconds (best of ``REPEAT`` for brakectl on the small models, best of 2 on the large
ones, one run for everything else), ratios to brakectl, and how many reference crossings each
found. Everything runs with one BLAS thread (as brakectl's scans do): on this shared 2-core
machine that is the fair and the stable setting.
Run: ``python analyses/benchmark_large_models.py`` (``--quick``: skip the old scan;
``--large``: add the 400-DOF dense and 2000-DOF sparse models, more than an hour: the
dense certified scan of the 400-DOF model alone ran for more than 35 min at load 4-5).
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
from brakectl.stability.crossing_record import Crossing
from brakectl.stability.engines.divergence import divergences
from brakectl.stability.engines.hurwitz_crossings import _solve_in_bracket
from brakectl.stability.engines.interval_certificate import axis_free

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


# -- the baseline: dense eigenvalues on a grid, brentq on the largest real part --------------


def _brackets(s, counts):
    """Grid cells where the unstable count changes: ``(a, b, smaller count at a or b)``."""
    return [(a, b, int(min(ca, cb))) for a, b, ca, cb in zip(s[:-1], s[1:], counts[:-1],
                                                             counts[1:], strict=True) if ca != cb]


def grid_brentq(family, lo, hi, points=GRID) -> list[float]:
    """Dense ``eigvals`` on a log grid, ``brentq`` on the ``c+1``-th largest real part (``c``
    the smaller unstable count at the cell's ends: that order statistic changes sign whether
    the crossing destabilises or stabilises)."""
    s = np.geomspace(lo, hi, points)
    counts = np.sum(family.poles(s).real > 0, axis=1)

    def f(x, c):
        return np.sort(np.linalg.eigvals(family.state_matrix(x)).real)[::-1][c]

    out = []
    for a, b, c in _brackets(s, counts):
        fa, fb = f(a, c), f(b, c)
        if fa * fb < 0:
            out.append(brentq(f, a, b, args=(c,), xtol=1e-14, rtol=1e-12))
    return out


def _pencil(family, s):
    """Sparse ``A - lambda B`` of the first-order form ``[[0, I], [-K, -C]]``, ``diag(I, M)``."""
    import scipy.sparse as sp

    n = family.n
    eye = sp.identity(n, format="csr")
    A = sp.bmat([[None, eye], [-(family.K0 + s * s * family.K2),
                               -(family.C0 + family.C1 / s + s * family.G)]], format="csc")
    return A, sp.block_diag([eye, family.M], format="csc")


def _eigs_near(family, s, sigma, k):
    """The ``k`` poles nearest ``sigma`` (shift-invert ``eigs``, complex LU of ``A - sigma B``)."""
    import scipy.sparse.linalg as sla

    A, B = _pencil(family, s)
    lu = sla.splu((A - sigma * B).astype(complex))
    op = sla.LinearOperator(A.shape, matvec=lambda x: lu.solve(B @ x), dtype=complex)
    mu = sla.eigs(op, k=k, which="LM", return_eigenvectors=False)
    return sigma + 1 / mu


class BandPoles:
    """The poles in a frequency band by shift-invert ``eigs`` at the band's centre, ``k``
    doubled until the farthest pole found lies beyond both band ends (then no pole within the
    band's reach of the axis is left out)."""

    def __init__(self, band):
        lo, hi = (2 * math.pi * f for f in band)
        self.band = band
        self.sigma = 0.5j * (lo + hi)
        self.reach = 0.5 * (hi - lo)
        self.k = 16

    def __call__(self, family, s):
        while True:
            lam = _eigs_near(family, s, self.sigma, self.k)
            if np.abs(lam - self.sigma).max() > self.reach or self.k >= 2 * family.n - 2:
                break
            self.k *= 2
        f = np.abs(lam.imag) / (2 * math.pi)
        near = np.abs(lam - self.sigma) <= self.reach
        return lam[near & (f >= self.band[0]) & (f <= self.band[1]) & (lam.imag > 0)]


def sparse_grid_brentq(family, lo, hi, band, points=GRID, poles=None, rtol=1e-12
                       ) -> list[float]:
    """``eigs`` of the poles in the band on a log grid; in each cell where their unstable count
    changes, ``brentq`` (to ``rtol``) on the real part of the pole nearest ``i omega`` of the
    crossing mode (``omega`` interpolated between the mode's frequencies at the cell's ends).
    ``poles(family, s)``: the poles in the band with ``Im > 0`` (default :class:`BandPoles`)."""
    s = np.geomspace(lo, hi, points)
    poles = BandPoles(band) if poles is None else poles
    at = [poles(family, x) for x in s]
    counts = [int(np.sum(p.real > 0)) for p in at]
    out = []
    for a, b, _ in _brackets(s, counts):
        pa, pb = at[int(np.searchsorted(s, a))], at[int(np.searchsorted(s, b))]
        # the crossing mode: a pole at a whose nearest pole at b has the other sign of Re
        near_b = pb[np.argmin(np.abs(pa[:, None] - pb[None, :]), axis=1)]
        for za, zb in zip(pa, near_b, strict=True):
            if np.sign(za.real) == np.sign(zb.real):
                continue

            def f(x, za=za, zb=zb, a=a, b=b):  # shift on the axis at the mode's frequency
                omega = za.imag + (x - a) / (b - a) * (zb.imag - za.imag)
                return float(_eigs_near(family, x, 1j * omega, 1)[0].real)

            if f(a) * f(b) < 0:
                out.append(brentq(f, a, b, xtol=1e-14, rtol=rtol))
    return sorted(out)


def dense_scan_samples(family, lo, hi):
    """One run of the dense certified scan, and how many samples (dense eigen-decompositions)
    it took (counted by wrapping the scan's sample function)."""
    from unittest import mock

    from brakectl.stability.engines import interval_certificate as ic

    count = [0]
    original = ic.sample

    def counting(parts, s):
        count[0] += 1
        return original(parts, s)

    with mock.patch.object(ic, "sample", counting):
        t = time.perf_counter()
        res = brakectl.critical_speeds(family, (lo, hi), method="scan")
        t = time.perf_counter() - t
    return t, res, count[0]


def one_sample_seconds(family, s) -> float:
    """Seconds of one sample of the dense certified scan of ``family`` at speed ``s``."""
    from brakectl.stability.engines import interval_certificate as ic

    parts = ic._Parts.of(family.dense())
    t = time.perf_counter()
    ic.sample(parts, s)
    return time.perf_counter() - t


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


def found_of(expected, found) -> str:
    """How many reference crossings ``found`` holds (to 1e-6 relative), and any extra."""
    hit = sum(any(abs(x - y) < 1e-6 * x for y in found) for x in expected)
    extra = len(found) - hit
    return f"found {hit} of {len(expected)}" + (f", {extra} not in the reference" if extra else "")


def run_model(name, family, lo, hi, expected, old: bool) -> list[Row]:
    rows = []
    t, res = best(lambda: brakectl.critical_speeds(family, (lo, hi)), REPEAT)
    found = [c.speed for c in res.crossings]
    rows.append(Row(name, family.n, "brakectl", t, found,
                    f"{found_of(expected, found)}; certified; unstable poles "
                    f"{res.unstable_poles}"))
    t, found = best(lambda: grid_brentq(family, lo, hi), REPEAT)
    rows.append(Row(name, family.n, f"grid {GRID} + brentq", t, found,
                    found_of(expected, found)))
    if old:
        try:
            t, found = best(lambda: sorted(c.speed for c in old_scan(family, lo, hi)), 1)
            rows.append(Row(name, family.n, "old dense scan", t, found,
                            f"{found_of(expected, found)}; one run"))
        except CertificationError as exc:
            rows.append(Row(name, family.n, "old dense scan", math.nan, [], str(exc)))
    return rows


LARGE = {"dense": {"n_brakes": 10, "n_extra": 380, "seed": 9},
         "sparse": {"n_brakes": 20, "n_extra": 1960, "seed": 4, "sparse": True}}
"""The large models: 400 DOF dense (12 crossings) and 2000 DOF sparse CSR (23 crossings)."""
LARGE_RANGE = (1.0, 1e3)  # rad/s
BAND = (500.0, 8000.0)  # Hz: every hidden brake's poles lie in it


def run_large(name, family, lo, hi, expected, samples: int | None):
    """brakectl's reduced path, the dense certified scan (one run, or with ``samples`` given
    an estimate: one sample's cost times that count) and the user's grid + brentq."""
    t, res = best(lambda: brakectl.critical_speeds(family, (lo, hi), frequency_band=BAND), 2)
    found = [c.speed for c in res.crossings]
    rows = [Row(name, family.n, "brakectl", t, found,
                f"{found_of(expected, found)}; method {res.method}; unstable poles "
                f"{res.unstable_poles}; best of 2")]
    if samples is None:
        t, scan, samples = dense_scan_samples(family, lo, hi)
        found = [c.speed for c in scan.crossings]
        rows.append(Row(name, family.n, "dense certified scan", t, found,
                        f"{found_of(expected, found)}; one run, {samples} samples "
                        f"({t / samples:.3g} s each)"))
    else:
        one = one_sample_seconds(family, math.sqrt(lo * hi))
        rows.append(Row(name, family.n, "dense certified scan", one * samples, [],
                        f"ESTIMATE: one sample {one:.3g} s x {samples} samples (the 400-DOF "
                        "run's count)"))
    if family.is_sparse:
        t, found = best(lambda: sparse_grid_brentq(family, lo, hi, BAND), 1)
        method = f"grid {GRID} eigs + brentq"
    else:
        t, found = best(lambda: grid_brentq(family, lo, hi), 1)
        method = f"grid {GRID} + brentq"
    rows.append(Row(name, family.n, method, t, found, f"{found_of(expected, found)}; one run"))
    return rows, samples


class Table:
    """Rows printed as they come (a ``--large`` run takes more than an hour), with the ratio
    to the model's brakectl row."""

    def __init__(self):
        self.rows, self.base = [], {}
        print(f"{'model':<20} {'dof':>5} {'method':<24} {'seconds':>9} {'ratio':>8}  note",
              flush=True)

    def add(self, rows):
        for r in rows:
            if r.method == "brakectl":
                self.base[r.model] = r.seconds
            ratio = r.seconds / self.base[r.model]
            print(f"{r.model:<20} {r.dof:>5} {r.method:<24} {r.seconds:9.3f} {ratio:8.1f}  "
                  f"{r.note}", flush=True)
            self.rows.append(r)


def main(argv=None) -> None:
    from threadpoolctl import threadpool_limits

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="skip the old dense scan")
    ap.add_argument("--large", action="store_true",
                    help="also the 400-DOF dense and 2000-DOF sparse hidden-brake models")
    args = ap.parse_args(argv)
    OUT.mkdir(exist_ok=True)
    table = Table()
    with threadpool_limits(limits=1, user_api="blas"):
        if DISK_BRAKE.exists():
            table.add(run_model("disk_brake100", disk_brake100(), 2 * math.pi, 8 * math.pi, [],
                                not args.quick))
        lo, hi = LARGE_RANGE
        family, brakes = brakectl.hidden_brakes(5, 15, seed=7)
        expected = sorted(c.speed for p in brakes for c in brakectl.critical_speeds(p, (lo, hi)))
        table.add(run_model("hidden brakes x5", family, lo, hi, expected, not args.quick))
        samples = None
        for kind in (("dense", "sparse") if args.large else ()):
            family, brakes = brakectl.hidden_brakes(**LARGE[kind])
            expected = sorted(c.speed for p in brakes
                              for c in brakectl.critical_speeds(p, (lo, hi)))
            rows, samples = run_large(f"hidden x{len(brakes)} {kind}", family, lo, hi, expected,
                                      samples)
            table.add(rows)
    with open(OUT / "benchmark_large_models.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["model", "dof", "method", "seconds", "crossings", "note"])
        for r in table.rows:
            w.writerow([r.model, r.dof, r.method, f"{r.seconds:.4g}",
                        " ".join(f"{x:.12g}" for x in r.crossings), r.note])


if __name__ == "__main__":
    main()
