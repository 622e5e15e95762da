"""Benchmark: certified crossings of modal families whose modes all lie in the band (issue 19).

Families (:func:`brakectl.hidden_brakes`, seed 19, ``gyroscopic=0.05``): four hidden 2-DOF
brakes plus 392 (F400, 800 states) or 996 (F1000, 2000 states) extra modes between 50 Hz and
5 kHz, in pairs coupled by a skew speed-proportional term (a disc's doublets: the extra poles
move with the speed), mixed by one random congruence; F400 also sparse (``sparse=True``, CSR);
F400 also with the brakes' friction as the named factor ``friction`` (``friction_factor=True``;
value 1 the drawn friction coefficients). R350, the reduced path's case: ``hidden_brakes(10,
1990, seed=3, sparse=True, extra_hz=(1e4, 2e5))`` (2010 DOF, CSR), ten brakes in 500 Hz..8 kHz
and extra modes from 10 kHz up, so that 374 undamped modes lie below the 16 kHz cutoff and
1636 above it (the issue's "reduced model with about 350 modes below the cutoff"), over
1..1000 rad/s.

Reference (exact, independent of the large model): the union of the hidden brakes' own
crossings, each from its 2-DOF Hurwitz count (``critical_speeds(p, range)``; for the friction,
``critical_values(p, "mu", ...)`` divided by the brake's ``mu``), and the sum of their
unstable counts at the range ends.

Methods, each in a child process of its own (timed inside it, around the call only, wall and
CPU seconds; the child's peak resident memory ``ru_maxrss`` before and after the call):

* brakectl: ``critical_speeds(family, range)`` (``method="auto"``; R350 with
  ``cutoff_hz=16000``, so the reduced path), and
  ``critical_values(family, "friction", FRICTION_RANGE, speed=FRICTION_SPEED)``; the number of
  samples of the dense certified scan (``interval_certificate.sample``) it took, if any, or
  the block scan's full decompositions and near-block samples;
* the user's grid: ``numpy.linalg.eigvals`` of the state matrices on a log grid of the
  variable, in batches of at most :data:`CHUNK_BYTES`, then ``brentq`` to :data:`RTOL` on the
  ``c+1``-th largest real part in every grid cell where the unstable count changes (``c`` the
  smaller count at the cell's ends: that order statistic changes sign whether the crossing
  destabilises or stabilises; two crossings in one cell give one root: a miss);
* for the sparse family, the user's grid by shift-invert ``scipy.sparse.linalg.eigs`` near the
  axis (:class:`SlicedPoles`: the band sliced into segments, the poles nearest each segment's
  centre on the axis; :func:`benchmark_large_models.sparse_grid_brentq` for the cells and the
  ``brentq`` on the crossing mode's real part).

Everything runs with one BLAS thread: on this shared 2-core machine that is the stable and the
fair setting (brakectl's scans use one). A crossing counts as found when it agrees with the
reference to 1e-9 relative (the accuracy both sides are asked for). The F1000 brakectl run over
the full range takes hours with the dense scan (before the block engine of issue 19): with
``--f1000-range LO HI`` it runs on a shorter range and the full-range time is ESTIMATED as its
cost per sample times the F400 run's sample count (printed as such).

Run: ``python analyses/benchmark_inband.py`` (all families, a 400-point grid: more than an
hour, the F1000 grid alone 400 eigenvalue problems of size 2000) or ``--quick`` (F400 only, on
5..20 rad/s, which holds its four crossings, a 50-point grid); ``--f1000-grid 40`` runs the F1000
baseline on 40 points and estimates its 400-point time and ratio from its time per point).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from benchmark_large_models import _brackets, _eigs_near, sparse_grid_brentq
from scipy.optimize import brentq

import brakectl

OUT = Path(__file__).parent / "out"
RANGE = (0.5, 3000.0)  # rad/s
BAND = (30.0, 5000.0)  # Hz
COMMON = {"seed": 19, "speed_range": RANGE, "frequency_band": BAND,
          "extra_hz": (50.0, 5000.0), "gyroscopic": 0.05}
EXTRA = {"F400": 392, "F1000": 996}
"""Extra modes next to the four hidden brakes."""
REDUCED = {"n_brakes": 10, "n_extra": 1990, "seed": 3, "sparse": True,
           "extra_hz": (1e4, 2e5)}
"""R350: 2010 DOF, 374 undamped modes below :data:`REDUCED_CUTOFF` (hidden_brakes' default band
500 Hz..8 kHz and speed range 1..1000 rad/s)."""
REDUCED_RANGE = (1.0, 1000.0)  # rad/s
REDUCED_BAND = (500.0, 8000.0)  # Hz: the brakes' poles (the baseline's eigs slices)
REDUCED_CUTOFF = 16000.0  # Hz: twice the band's upper end
FRICTION_SPEED = 16.5  # rad/s: two of the brakes cross in friction there (0.42, 2.47)
FRICTION_RANGE = (0.05, 3.3)  # times the drawn friction coefficients (mu stays in 0..2)
RTOL = 1e-9
GRID = 400
QUICK = {"range": (5.0, 20.0), "grid": 50}
CHUNK_BYTES = 256 * 2**20
"""Largest batch of state matrices the user's grid builds at once."""
STRIP = 0.1
"""Half-width of the strip about the axis that :class:`SlicedPoles` covers, relative to the
frequency (poles with damping ratios up to about 0.1 either side of the axis)."""


def family(name: str, sparse: bool = False, friction: bool = False):
    if name == "R350":
        kw = dict(REDUCED)
        return brakectl.hidden_brakes(kw.pop("n_brakes"), kw.pop("n_extra"), **kw)
    return brakectl.hidden_brakes(4, EXTRA[name], sparse=sparse, friction_factor=friction,
                                  **COMMON)


def reference(brakes, lo, hi, friction: bool):
    """``(values, ends)``: the hidden brakes' own crossings (2-DOF Hurwitz) in ``[lo, hi]``
    (speeds, or friction factors at :data:`FRICTION_SPEED`) and their unstable counts summed."""
    if friction:
        runs = [(brakectl.critical_values(p, "mu", (lo * p.brake.mu, hi * p.brake.mu),
                                          speed=FRICTION_SPEED), 1 / p.brake.mu)
                for p in brakes]
    else:
        runs = [(brakectl.critical_speeds(p, (lo, hi)), 1.0) for p in brakes]
    values = sorted(c.value * k for r, k in runs for c in r.crossings)
    ends = tuple(int(sum(r.unstable_poles[i] for r, _ in runs)) for i in (0, 1))
    return values, ends


# -- the user's grids ----------------------------------------------------------------------------


def eigvals_batched(state, x) -> np.ndarray:
    """Eigenvalues of ``state(x)`` (a stack) in batches of at most :data:`CHUNK_BYTES`."""
    size = state(x[:1]).shape[-1]
    per = max(1, CHUNK_BYTES // (8 * size * size))
    return np.concatenate([np.linalg.eigvals(state(x[i:i + per]))
                           for i in range(0, len(x), per)])


GRID_SECONDS: list[float] = []
"""Wall seconds of each grid's batched eigenvalues (without its ``brentq``): a shorter grid's
time at :data:`GRID` points is estimated from them."""


def grid_brentq(state, lo, hi, points, rtol=RTOL):
    """Crossings from the unstable counts on a log grid and ``brentq`` on the ``c+1``-th
    largest real part (module docstring), and the counts at the ends."""
    x = np.geomspace(lo, hi, points)
    t0 = time.perf_counter()
    counts = np.sum(eigvals_batched(state, x).real > 0, axis=1)
    GRID_SECONDS.append(time.perf_counter() - t0)

    def f(v, c):
        return np.sort(np.linalg.eigvals(state(np.array([v]))[0]).real)[::-1][c]

    # c poles unstable at one end, c + 2 at the other: the (c+1)-th real part changes sign
    out = [brentq(f, a, b, args=(c,), xtol=1e-3 * rtol * lo, rtol=rtol)
           for a, b, c in _brackets(x, counts)]
    return out, (int(counts[0]), int(counts[-1]))


def friction_state(fam, speed):
    """``A(f) = A0 + f A1 + f^2 A2`` of the friction factor at ``speed``, from three values
    (the state matrix is quadratic in it), batched over an array of ``f``."""
    A = [fam.with_value("friction", v).state_matrix(speed) for v in (0.0, 1.0, 2.0)]
    A0, A1, A2 = A[0], 0.5 * (4 * A[1] - A[2] - 3 * A[0]), 0.5 * (A[2] - 2 * A[1] + A[0])

    def state(f):
        f = np.asarray(f, dtype=float)[:, None, None]
        return A0 + f * A1 + (f * f) * A2

    return state


class SlicedPoles:
    """The poles with ``Im`` in the band by shift-invert ``eigs``: the band's frequencies cut
    into segments; for each, the ``k`` poles nearest its centre ``i c`` on the axis. A segment
    ``[a, b]`` is done when the farthest of them lies beyond the disc over the rectangle
    ``[a, b] x |Re| <= STRIP b`` (then no pole of it is left out); else it is split (or, once
    narrower than the strip, ``k`` is doubled). Splits are kept for later speeds."""

    def __init__(self, band, k=24, segments=16):
        edges = np.geomspace(2 * math.pi * band[0], 2 * math.pi * band[1], segments + 1)
        self.segments = list(zip(edges[:-1], edges[1:], strict=True))
        self.k = k

    def __call__(self, fam, s):
        todo, done, out = list(self.segments), [], []
        while todo:
            a, b = todo.pop()
            c, h = 0.5 * (a + b), 0.5 * (b - a)
            reach = math.hypot(h, STRIP * b)
            lam = _eigs_near(fam, s, 1j * c, min(self.k, 2 * fam.n - 2))
            dist = np.abs(lam - 1j * c)
            if dist.max() < reach and self.k < 2 * fam.n - 2:
                if h > STRIP * b:
                    todo += [(a, c), (c, b)]
                else:
                    self.k *= 2
                    todo.append((a, b))
                continue
            done.append((a, b))
            out.append(lam[(lam.imag >= a) & (lam.imag < b) & (dist <= reach)])
        self.segments = sorted(done)
        return np.concatenate(out)


# -- one measurement in a child process -----------------------------------------------------------


def _count_samples():
    """Counters ``[samples, anchors]``: the certified scans' samples (wraps
    ``interval_certificate.sample``: the dense scan's full samples, the block scan's near-block
    samples) and the block scan's full decompositions (wraps ``block_scan.anchor``)."""
    from brakectl.stability.engines import block_scan as bs
    from brakectl.stability.engines import interval_certificate as ic

    count = [0, 0]

    def counting(original, k):
        def wrapped(*args, **kwargs):
            count[k] += 1
            return original(*args, **kwargs)
        return wrapped

    ic.sample = counting(ic.sample, 0)
    bs.sample = counting(bs.sample, 0)
    bs.anchor = counting(bs.anchor, 1)
    return count


def child(spec: dict) -> dict:
    """Run one measurement (``spec``: job, family, sparse, friction, lo, hi, method, grid)."""
    from threadpoolctl import threadpool_limits

    fam, _ = family(spec["family"], spec["sparse"], spec["friction"])
    lo, hi = spec["lo"], spec["hi"]
    samples = _count_samples()
    with threadpool_limits(limits=1, user_api="blas"):
        before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        wall, cpu = time.perf_counter(), time.process_time()
        ends, method = None, spec["job"]
        if spec["job"] == "grid":  # the state matrices' parts are part of the user's work
            state = (friction_state(fam, FRICTION_SPEED) if spec["friction"]
                     else fam.state_matrix)
        if spec["job"] == "brakectl" and spec["friction"]:
            res = brakectl.critical_values(fam, "friction", (lo, hi), speed=FRICTION_SPEED)
            values, ends, method = [c.value for c in res.crossings], res.unstable_poles, res.method
        elif spec["job"] == "brakectl":
            res = brakectl.critical_speeds(fam, (lo, hi), method=spec["method"],
                                           cutoff_hz=spec.get("cutoff_hz"))
            values, ends, method = [c.value for c in res.crossings], res.unstable_poles, res.method
        elif spec["job"] == "grid":
            values, ends = grid_brentq(state, lo, hi, spec["grid"])
        else:  # "eigs"
            band = tuple(spec.get("band", BAND))
            values = sparse_grid_brentq(fam, lo, hi, band, spec["grid"], poles=SlicedPoles(band),
                                        rtol=RTOL)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return {"seconds": wall, "cpu": cpu, "values": [float(v) for v in values],
            "ends": None if ends is None else [int(e) for e in ends], "method": method,
            "samples": samples[0], "anchors": samples[1], "rss_before_mb": before / 1024,
            "grid_seconds": sum(GRID_SECONDS),
            "rss_peak_mb": peak / 1024}


def measure(spec: dict, timeout: float | None = None) -> dict:
    """:func:`child` in a fresh interpreter (its own memory peak), or ``{"error": ...}``."""
    cmd = [sys.executable, str(Path(__file__).resolve()), "--child", json.dumps(spec)]
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False)
    except subprocess.TimeoutExpired:
        return {"error": f"stopped after {timeout:g} s"}
    if done.returncode != 0:
        lines = done.stderr.strip().splitlines() or ["no output"]
        return {"error": lines[-1]}
    return json.loads(done.stdout.strip().splitlines()[-1])


# -- the run ---------------------------------------------------------------------------------------


def found_of(expected, found) -> tuple[int, int]:
    """``(hits, extra)``: reference values matched to :data:`RTOL` relative, others found."""
    hit = sum(any(abs(x - y) <= RTOL * abs(x) for y in found) for x in expected)
    return hit, len(found) - hit


class Table:
    """Rows printed as they come, with the baseline / brakectl ratio of each case."""

    HEAD = (f"{'case':<26} {'method':<22} {'seconds':>9} {'cpu s':>8} {'ratio':>7} "
            f"{'found':>7} {'peak MB':>8}  note")

    def __init__(self):
        self.rows, self.base = [], {}
        print(self.HEAD, flush=True)

    def add(self, case, label, out, expected, ends_ref, note=""):
        if "error" in out:
            print(f"{case:<26} {label:<22} {'-':>9} {'-':>8} {'-':>7} {'-':>7} {'-':>8}  "
                  f"{out['error']}", flush=True)
            self.rows.append([case, label, "", "", "", "", "", out["error"]])
            return
        if label.startswith("brakectl"):
            self.base[case] = out["seconds"]
        ratio = out["seconds"] / self.base[case] if case in self.base else math.nan
        hit, extra = found_of(expected, out["values"])
        notes = [note] if note else []
        if out["values"] and expected:
            err = max(min(abs(v - x) / abs(x) for v in out["values"]) for x in expected)
            notes.append(f"largest error {err:.1g}")
        if out["method"] not in ("grid", "eigs"):
            notes.append(f"method {out['method']}")
        if out.get("anchors"):
            notes.append(f"{out['anchors']} full decompositions, {out['samples']} near-block "
                         "samples")
        elif out["samples"]:
            notes.append(f"{out['samples']} scan samples "
                         f"({out['seconds'] / out['samples']:.3g} s each)")
        if out["ends"] is not None:
            ok = "" if tuple(out["ends"]) == tuple(ends_ref) else f" (reference {ends_ref})"
            notes.append(f"unstable at ends {tuple(out['ends'])}{ok}")
        if extra:
            notes.append(f"{extra} not in the reference")
        print(f"{case:<26} {label:<22} {out['seconds']:9.2f} {out['cpu']:8.2f} {ratio:7.2f} "
              f"{hit:>3}/{len(expected):<3} {out['rss_peak_mb']:8.0f}  {'; '.join(notes)}",
              flush=True)
        self.rows.append([case, label, f"{out['seconds']:.4g}", f"{out['cpu']:.4g}",
                          f"{ratio:.3g}", f"{hit}/{len(expected)}",
                          f"{out['rss_peak_mb']:.0f}", "; ".join(notes),
                          " ".join(f"{v:.15g}" for v in out["values"]),
                          " ".join(f"{v:.15g}" for v in expected)])


def run_case(table, case, name, lo, hi, grid, *, sparse=False, friction=False,
             brakectl_range=None, timeout=None, estimate_grid=None, cutoff_hz=None,
             band=BAND):
    """brakectl and the user's grid on one family; returns brakectl's measurement. A grid
    shorter than ``estimate_grid`` has its time at that grid ESTIMATED (per point)."""
    _, brakes = family(name, sparse=False)  # the brakes only depend on the seed
    expected, ends = reference(brakes, lo, hi, friction)
    spec = {"family": name, "sparse": sparse, "friction": friction, "lo": lo, "hi": hi,
            "method": "auto", "grid": grid, "cutoff_hz": cutoff_hz, "band": list(band)}
    blo, bhi = brakectl_range or (lo, hi)
    short = (blo, bhi) != (lo, hi)
    if short:
        exp_short, ends_short = reference(brakes, blo, bhi, friction)
        out = measure({**spec, "job": "brakectl", "lo": blo, "hi": bhi}, timeout)
        table.add(f"{case} {blo:g}..{bhi:g}", "brakectl (short range)", out, exp_short,
                  ends_short)
    else:
        out = measure({**spec, "job": "brakectl"}, timeout)
        table.add(case, "brakectl", out, expected, ends)
    job = "eigs" if sparse else "grid"
    label = f"grid {grid} {'eigs' if sparse else 'eigvals'} + brentq"
    base = measure({**spec, "job": job})
    table.add(case, label, base, expected, ends)
    if estimate_grid and grid < estimate_grid and "error" not in base:
        # the grid's eigenvalues scale with the points, its brentq hardly (a few more
        # evaluations in wider cells)
        g = base.get("grid_seconds") or base["seconds"]
        full = g / grid * estimate_grid + (base["seconds"] - g)
        ratio = f" = {full / out['seconds']:.2f} x brakectl" if "error" not in out and \
            not short else ""
        print(f"{case} {label} at {estimate_grid} points ESTIMATE: {full:.0f} s{ratio}",
              flush=True)
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true",
                    help="F400 only, on 5..20 rad/s, a 50-point grid")
    ap.add_argument("--short-range", nargs=2, type=float, metavar=("LO", "HI"),
                    help="brakectl's F1000 and sparse F400 runs on this speed range (the "
                         "F1000 full-range time estimated)")
    ap.add_argument("--sparse-grid", type=int, default=GRID,
                    help="grid points of the sparse eigs baseline (its 400-point time is then "
                         "estimated from its time per point)")
    ap.add_argument("--f1000-grid", type=int, default=GRID,
                    help="grid points of the F1000 eigvals baseline (its 400-point time, and "
                         "its ratio to brakectl, then estimated from its time per point: 400 "
                         "eigenvalue problems of size 2000 take about 20 CPU minutes)")
    ap.add_argument("--only", nargs="+",
                    choices=("dense", "sparse", "friction", "F1000", "reduced"),
                    help="run these cases only")
    ap.add_argument("--timeout", type=float, default=None,
                    help="stop a brakectl run after this many seconds")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        print(json.dumps(child(json.loads(args.child))))
        return
    OUT.mkdir(exist_ok=True)
    lo, hi = QUICK["range"] if args.quick else RANGE
    grid = QUICK["grid"] if args.quick else GRID
    cases = ("dense",) if args.quick else tuple(args.only or
                                                ("dense", "F1000", "friction", "sparse",
                                                 "reduced"))
    table = Table()
    f400 = None
    if "dense" in cases:
        f400 = run_case(table, "F400", "F400", lo, hi, grid, timeout=args.timeout)
    if "friction" in cases:
        run_case(table, f"F400 friction @{FRICTION_SPEED:g}", "F400", *FRICTION_RANGE, grid,
                 friction=True, timeout=args.timeout)
    if "F1000" in cases:
        out = run_case(table, "F1000", "F1000", lo, hi,
                       grid if args.quick else args.f1000_grid,
                       brakectl_range=args.short_range, timeout=args.timeout,
                       estimate_grid=grid)
        if args.short_range and f400 and "error" not in f400 and "error" not in out \
                and out["samples"] and f400["samples"]:
            per = out["seconds"] / out["samples"]
            print(f"F1000 brakectl full range ESTIMATE: {per:.3g} s per sample x "
                  f"{f400['samples']} samples (the F400 run's) = {per * f400['samples']:.0f} s",
                  flush=True)
    if "sparse" in cases:
        run_case(table, "F400 sparse", "F400", lo, hi, args.sparse_grid if not args.quick else
                 grid, sparse=True, brakectl_range=args.short_range, timeout=args.timeout,
                 estimate_grid=grid)
    if "reduced" in cases:
        run_case(table, "R350 (reduced, 374 modes)", "R350", *REDUCED_RANGE, args.sparse_grid,
                 sparse=True, timeout=args.timeout, estimate_grid=GRID,
                 cutoff_hz=REDUCED_CUTOFF, band=REDUCED_BAND)
    with open(OUT / "benchmark_inband.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["case", "method", "seconds", "cpu_seconds", "ratio", "found",
                    "peak_rss_mb", "note", "values", "reference"])
        w.writerows(table.rows)


if __name__ == "__main__":
    main()
