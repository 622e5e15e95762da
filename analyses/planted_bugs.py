"""Planted bugs: does the test suite see a small wrong edit of a certificate?

Each entry of :data:`BUGS` is one small source edit (a find/replace on one file of the
package) of the kind a tired developer makes: a sign, a factor, a bound at the wrong end, a
check dropped. The script copies the repository (its tracked and untracked, not ignored,
files) to a temporary folder, verifies that the tests named for the bugs pass there, then
plants each bug on its own in that copy, runs the bug's test files (``pytest -x``, the copy
first on ``PYTHONPATH``, so the working tree is never touched) and restores the file. A bug
is *caught* when a test fails; the share caught is printed at the end (and, with ``--json``,
one JSON object). A find string that no longer occurs exactly once (the code changed) is
reported as ``stale``, never silently skipped.

Usage (from the repository root; about five minutes for the full list on 2 cores)::

    .venv/bin/python analyses/planted_bugs.py            # every bug
    .venv/bin/python analyses/planted_bugs.py --only bound_1_over_speed_end,cauchy_factor_2
    .venv/bin/python analyses/planted_bugs.py --list     # the bugs, without running anything

The result is recorded in ``analyses/README.md`` ("Planted bugs").
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

CERT = "tests/stability/engines/test_interval_certificate.py"
CRIT = "tests/stability/test_critical_speed.py"
HURWITZ = "tests/stability/engines/test_hurwitz_exact.py"
CERTIFICATION = "tests/stability/test_certification.py"
FOLDS = "tests/stability/test_critical_speed.py::test_fold_answer_is_the_reference_or_a_refusal"
REDUCTION = "tests/models/test_reduction.py"
BOUNDARY = "tests/stability/test_boundary.py"
CROSSING = "tests/stability/engines/test_crossing_verification.py"
JUMP = "tests/stability/test_boundary_continuation.py"
REDUCED = "tests/stability/engines/test_reduced_counts.py"
REDUCED_PATH = "tests/stability/engines/test_reduced_path.py"


@dataclass(frozen=True)
class Bug:
    """One planted bug: replace ``find`` (which must occur exactly once) by ``replace`` in
    ``path``, then run ``tests``. ``why`` says what the edit breaks."""

    name: str
    path: str
    find: str
    replace: str
    tests: tuple[str, ...]
    why: str
    equivalent: str = ""
    """Why this edit changes neither an answer nor a bound (an equivalent mutant), if so."""


IC = "brakectl/stability/engines/interval_certificate.py"
HW = "brakectl/stability/engines/hurwitz.py"
HC = "brakectl/stability/engines/hurwitz_crossings.py"
EN = "brakectl/stability/engines/table.py"
REC = "brakectl/stability/crossing_record.py"
CR = "brakectl/stability/engines/crossing.py"
RD = "brakectl/models/reduction.py"
RS = "brakectl/stability/engines/reduced_scan.py"
BD = "brakectl/stability/boundary.py"

BUGS: tuple[Bug, ...] = (
    # --- interval_certificate.py: the three named in issue 17 ---------------------------
    Bug("residual_dropped_from_crossing_margin", IC,
        "slack = radius + S.absF[0][i, i]", "slack = radius", (CERT,),
        "the crossing certificate's end test forgets the decomposition's residual"),
    Bug("bound_1_over_speed_end", IC,
        "B += h * h / (s0 * s0 * (s0 - h)) * S.absF[2]",
        "B += h * h / (s0 * s0 * (s0 + h)) * S.absF[2]", (CERT,),
        "the 1/speed remainder bounded at the upper end of the step, where it is smallest"),
    Bug("cauchy_factor_2", IC,
        "if not abs(g) - var > 2 * radius / rho:", "if not abs(g) - var > radius / rho:",
        (CERT,), "Cauchy's estimate |f'| <= 2 R / rho on the half disc taken as R / rho"),
    # --- interval_certificate.py: more --------------------------------------------------
    Bug("residual_dropped_from_clear_margin", IC,
        "> radius + S.absF[0][crit, crit]))", "> radius))", (CERT,),
        "a clear interval's sign test forgets the decomposition's residual"),
    Bug("clear_1_over_speed_end", IC,
        "q += np.abs(f_m1[crit].real) / (s0 * s0 * (s0 - h))",
        "q += np.abs(f_m1[crit].real) / (s0 * s0 * (s0 + h))", (CERT,),
        "the centre's 1/speed remainder in a clear interval bounded at the wrong end"),
    Bug("residual_dropped_from_bound", IC,
        "B = S.absF[0].copy()", "B = np.zeros_like(S.absF[0])", (CERT,),
        "the Gershgorin bound B(h) without the rounding residual |R0|"),
    Bug("first_order_term_halved", IC,
        "B += h * S.absF[1]", "B += 0.5 * h * S.absF[1]", (CERT,),
        "the first-order term of B(h) halved"),
    Bug("quadratic_term_dropped", IC,
        "B += h * h * S.absF[3]", "B += h * S.absF[3] * 0", (CERT,),
        "the speed^2 part of B(h) dropped"),
    Bug("derivative_sign_of_1_over_speed", IC,
        "    coef = (-1 / s**2, 1.0, 2 * s)\n    dF =",
        "    coef = (1 / s**2, 1.0, 2 * s)\n    dF =", (CERT,),
        "d(1/s)/ds = +1/s^2 in the projected derivative F'"),
    Bug("isolation_margin_half", IC,
        "beta = S.dist.min(axis=1) / 3\n    iso = beta > np.abs(w.real)",
        "beta = S.dist.min(axis=1) / 2\n    iso = beta > np.abs(w.real)", (CERT,),
        "an isolated eigenvalue's disc may reach half way to its neighbour (they can then "
        "touch)"),
    Bug("collatz_check_dropped", IC,
        "if not (np.all(t > 0) and np.all(t - N @ t > 0)):", "if not np.all(t > 0):", (CERT,),
        "the Perron-root certificate without its Collatz-Wielandt inequality",
        equivalent="t solves (I - N) t = e, so t - N t = e > 0 up to the solve's rounding: the "
                   "check re-verifies the solve, and t > 0 alone is the certificate (a "
                   "residual of 100 % of e would be needed for the two to differ)"),
    Bug("positivity_check_dropped", IC,
        "if not (np.all(t > 0) and np.all(t - N @ t > 0)):", "if not np.all(t - N @ t > 0):",
        (CERT,), "a scaling with negative entries (Perron root above 1) accepted"),
    Bug("pair_coupling_dropped", IC,
        "1 / m[b] ** 2 + abs(x) ** 2\n                                     / (m[a] * m[b]) ** 2)",
        "1 / m[b] ** 2)", (CERT,),
        "a close pair's block margin without its coupling x (the block is not normal)"),
    Bug("variation_of_slope_halved", IC,
        "var += 2 * abs(f_2[i].real) * half", "var += abs(f_2[i].real) * half", (CERT,),
        "the change of d Re c / ds over the crossing interval from the speed^2 part halved"),
    Bug("byers_norm_bound_linear", IC,
        "k2 * (b * b - a * a)", "k2 * (b - a)", (CERT,),
        "|A(s) - A(a)| from the speed^2 part bounded as if linear"),
    Bug("byers_no_margin", IC,
        "return not np.any(np.abs(mu.real) <= margin)", "return not np.any(mu.real == 0)",
        (CERT,), "Byers' test: an eigenvalue within rounding of the axis taken as off it"),
    Bug("crossing_count_sign", IC,
        "below = others + (2 if g < 0 else 0)", "below = others + (2 if g > 0 else 0)",
        (CERT, CRIT), "the unstable count below a certified crossing of the wrong direction"),
    Bug("divergence_net_sign", IC,
        "net = cb - ca - self.div_net(xa, xb)", "net = cb - ca + self.div_net(xa, xb)",
        (CRIT,), "divergences through 0 counted with the wrong sign in a gap"),
    # --- hurwitz.py ---------------------------------------------------------------------
    Bug("sign_margin_without_abs", HW,
        "bound = Fraction(ENTRY_RTOL) * sum(abs(g) for g in d3[1])",
        "bound = Fraction(ENTRY_RTOL) * abs(sum(g for g in d3[1]))", (HURWITZ, FOLDS),
        "the rounding bound of D3 lets the perturbations of the entries cancel"),
    Bug("sign_margin_product_rule", HW,
        "return (u[0] * v[0], [u[0] * q + v[0] * p for p, q",
        "return (u[0] * v[0], [u[0] * q for p, q", (HURWITZ, FOLDS),
        "the first-order perturbation of a product forgets one factor's"),
    Bug("near_double_not_widened", HW,
        "a, b = max(lo, x[i] * (1 - 2 * rel)), min(hi, x[j] * (1 + 2 * rel))",
        "a, b = max(lo, x[i]), min(hi, x[j])", (HURWITZ, FOLDS),
        "a near-double window ends exactly at its two roots (their float error is outside)"),
    Bug("near_double_tolerance", HW,
        'NEAR_DOUBLE = 1e-3\n', 'NEAR_DOUBLE = 1e-6\n', (HURWITZ, FOLDS, CRIT),
        "roots within 1e-3 (relative) no longer decided exactly"),
    Bug("hurwitz_d3_sign", HW,
        "- _pmul(_pmul(A0, A3), A3)", "+ _pmul(_pmul(A0, A3), A3)", (CRIT,),
        "D3 = a3 a2 a1 - a4 a1^2 + a0 a3^2"),
    # --- critical_speed.py --------------------------------------------------------------
    Bug("window_margin_not_checked", HC,
        "if not abs(d3) > bound:", "if not abs(d3) > 0:", (FOLDS,),
        "the exact fold decision taken even where the rounding of the entries could flip it"),
    Bug("window_extrema_skipped", HC,
        "for s in [a, b, *(e.speed for e in extrema)]:", "for s in [a, b]:", (FOLDS,),
        "the rounding margin checked at the window's ends only, not at D3's extrema inside"),
    Bug("touch_checkpoints_ignored", EN,
        "        if unstable_count(family, s) != expected:",
        "        if False:", (CERTIFICATION, CRIT),
        "a touching root of D3 (two crossings closer than resolved) not checked"),
    Bug("omega2_sign_not_required", HC,
        "crossing = (signs[:, :-1] * signs[:, 1:] < 0) & (w2 > 0)",
        "crossing = signs[:, :-1] * signs[:, 1:] < 0", (CROSSING, CRIT),
        "a sign change of D3 from a pair of real roots +-a taken as a crossing"),
    Bug("verification_tolerance_loose", HC,
        "if near > 1e-7 * max(sol.omega, 1.0):", "if near > 1e-1 * max(sol.omega, 1.0):",
        (CROSSING,), "a solution 10 % off any eigenvalue accepted as a crossing"),
    Bug("divergence_single_count", REC,
        'object.__setattr__(self, "poles", 2 if self.frequency_hz > 0 else 1)',
        'object.__setattr__(self, "poles", 2)', (CRIT, "tests/stability/test_origin_crossing.py"),
        "a divergence (one real eigenvalue) counted as a pair"),
    # --- crossing.py --------------------------------------------------------------------
    Bug("residual_tolerance_loose", CR,
        "RESIDUAL_TOL = 1e-13\n", "RESIDUAL_TOL = 1e-6\n", (CROSSING,),
        "a Newton iterate with residual 1e-6 accepted as a solution"),
    Bug("slope_sign_of_1_over_speed", CR,
        "dQ_ds = lam * (-C1 / s**2 + G) + 2 * s * K2", "dQ_ds = lam * (C1 / s**2 + G) + 2 * s * K2",
        (CRIT,), "d(C1/s)/ds = +C1/s^2 in the eigenvalue slope (directions of crossings)"),
    # --- reduction.py -------------------------------------------------------------------
    Bug("inertia_counts_zero", RD,
        "return int(np.sum(scipy.linalg.eigvalsh(D) < 0)) if D.shape[0] else 0",
        "return int(np.sum(scipy.linalg.eigvalsh(D) < 0)) - 1 if D.shape[0] else 0",
        (REDUCTION,), "Sylvester's count of modes below the cutoff one short"),
    Bug("symmetric_part_dropped", RD,
        "    return 0.5 * (X + X.T)", "    return X", (REDUCTION,),
        "the undamped modes of a non-symmetric K0 (friction) taken from its lower triangle"),
    Bug("frequency_in_rad_per_s", RD,
        "f = np.sign(w) * np.sqrt(np.abs(w)) / (2 * math.pi)",
        "f = np.sign(w) * np.sqrt(np.abs(w)) / math.pi", (REDUCTION,),
        "undamped frequencies off by a factor 2"),
    # --- reduced_scan.py (the reduced path; listed by r17, who checked them by hand) -------
    Bug("reduced_tolerance_loose", RS, "TOL = 1e-12", "TOL = 1e-11", (REDUCED,),
        "the full model's backward error 1e-11 accepted when repairing a reduced crossing"),
    Bug("reduced_count_check_skipped", RS,
        "missing = full_count_check(family, full, red, V, speeds, cutoff_hz)", "missing = []",
        (REDUCED,), "the full model's unstable counts at the checkpoints never checked"),
    Bug("reduced_slope_k2_factor_2", RS, "+ 2 * s * (K2 @ x)", "+ s * (K2 @ x)",
        (REDUCED, REDUCED_PATH),
        "d lambda / ds on the full model: the speed^2 stiffness term without its factor 2"),
    Bug("reduced_backward_error_scale", RS, "abs(lam) ** 2 * self._norm(M)",
        "abs(lam) * self._norm(M)", (REDUCED,),
        "the backward error scaled by |lambda| |M| instead of |lambda|^2 |M|"),
    Bug("reduced_full_model_k2_linear", RS, "K0 + (s * s) * K2", "K0 + s * K2",
        (REDUCED, REDUCED_PATH),
        "the full model's stiffness K0 + s K2 instead of K0 + s^2 K2"),
    Bug("reduced_no_checkpoint_in_stretch", RS, "out.append(math.sqrt(a * b))", "pass",
        (REDUCED,), "no count checkpoint inside a stretch between crossings without one"),
    Bug("reduced_negative_stiffness_sign", RD,
        "f = np.sign(w) * np.sqrt(np.abs(w)) / (2 * math.pi)",
        "f = np.sqrt(np.abs(w)) / (2 * math.pi)", (REDUCTION, REDUCED_PATH),
        "a negative-stiffness mode's undamped frequency loses its sign"),
    # --- Floquet and worst case (listed by f17, who checked them by hand) ----------------
    Bug("coupled_floquet_q3_sign", "brakectl/dynamics/coupled_floquet.py",
        "W[sel] += np.real(", "W[sel] -= np.real(", ("tests/dynamics/test_floquet.py",),
        "the coupled Floquet tilts see the disc speed W = speed - q3' instead of + q3'"),
    Bug("worst_case_one_start_fewer", "brakectl/design/worst_case.py",
        "c.critical_crossing() is not None][:starts]",
        "c.critical_crossing() is not None][:starts - 1]", ("tests/design/test_design.py",),
        "the worst-case search makes one NLP start fewer than asked"),
    # --- boundary.py --------------------------------------------------------------------
    Bug("continuation_sides_unchecked", BD,
        "ok &= (d > 0) & (sides[:, 0] * sides[:, 1] < 0)", "ok &= d > 0", (BOUNDARY, JUMP),
        "a continued crossing accepted without D3 changing sign across it",
        equivalent="a bracket holds one real root of D3 (the crossing; near-doubles are "
        "windows, redone alone), so an answer in it with residual <= 1e-13 and i omega an "
        "eigenvalue lies within rounding of that root, where D3 changes sign across +-1e-6 s"),
    Bug("continuation_bracket_unchecked", BD,
        "ok = np.all(np.isfinite(X), axis=0) & (s > a) & (s < b)",
        "ok = np.all(np.isfinite(X), axis=0)", (BOUNDARY, JUMP),
        "a continued crossing accepted outside its bracket (it may be a neighbour's)",
        equivalent="the sign-change step d = min(1e-6 s, (s - a) / 2, (b - s) / 2) must be > 0, "
        "which is s in (a, b) again: an answer outside its bracket is still refused"),
    Bug("continuation_bracket_ignored", BD,
        "ok = np.all(np.isfinite(X), axis=0) & (s > a) & (s < b)",
        "ok = np.all(np.isfinite(X), axis=0); a, b = np.zeros_like(a), np.full_like(b, np.inf)",
        (BOUNDARY, JUMP),
        "the bracket dropped from both the bracket test and the sign-change step: Newton's "
        "jump to the neighbour crossing is accepted"),
    Bug("continuation_direction_sign", BD,
        "direction=DESTABILISING if slope[k] > 0 else STABILISING",
        "direction=DESTABILISING if slope[k] < 0 else STABILISING", (BOUNDARY,),
        "the continued crossings' directions reversed"),
    Bug("continuation_frequency", BD,
        "frequency_hz=float(w[k] / (2 * math.pi))", "frequency_hz=float(w[k] / math.pi)",
        (BOUNDARY,), "the continued crossings' frequencies in rad/s / pi"),
)


def _copy_repository(dest: Path) -> None:
    files = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard"],
                           cwd=ROOT, check=True, capture_output=True, text=True).stdout.split()
    for f in files:
        src = ROOT / f
        if src.is_file():
            (dest / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / f)


def _pytest(copy: Path, tests) -> tuple[bool, str]:
    """Run ``tests`` in ``copy`` (its package first on the path); ``(passed, last line)``."""
    env = dict(os.environ, PYTHONPATH=str(copy), MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider",
                           "--no-header", *tests], cwd=copy, env=env, capture_output=True,
                          text=True)
    lines = [x for x in proc.stdout.splitlines() if x.strip()]
    return proc.returncode == 0, (lines[-1] if lines else proc.stderr.strip()[-200:])


def run(bugs, verbose=True) -> dict:
    with tempfile.TemporaryDirectory(prefix="planted_bugs_") as tmp:
        copy = Path(tmp)
        _copy_repository(copy)
        probe = subprocess.run([sys.executable, "-c", "import brakectl; print(brakectl.__file__)"],
                               cwd=copy, env=dict(os.environ, PYTHONPATH=str(copy)),
                               capture_output=True, text=True, check=True).stdout.strip()
        if not Path(probe).resolve().is_relative_to(copy.resolve()):
            raise SystemExit(f"planted_bugs: the copy's package is not the one imported ({probe})")
        needed = sorted({t for b in bugs for t in b.tests})
        ok, last = _pytest(copy, needed)
        if not ok:
            raise SystemExit(f"planted_bugs: the tests fail without any bug planted: {last}")
        rows = []
        for bug in bugs:
            path = copy / bug.path
            text = path.read_text()
            t0 = time.perf_counter()
            if text.count(bug.find) != 1:
                status, last = "stale", f"find string occurs {text.count(bug.find)} times"
            else:
                path.write_text(text.replace(bug.find, bug.replace))
                try:
                    passed, last = _pytest(copy, bug.tests)
                finally:
                    path.write_text(text)
                status = "caught" if not passed else "equivalent" if bug.equivalent else "missed"
            rows.append({"name": bug.name, "file": bug.path, "status": status,
                         "seconds": round(time.perf_counter() - t0, 1), "tests": list(bug.tests),
                         "last_line": last})
            if verbose:
                print(f"{status:10s} {bug.name:40s} {rows[-1]['seconds']:6.1f} s  {last}",
                      flush=True)
    live = [r for r in rows if r["status"] != "stale"]
    caught = sum(r["status"] == "caught" for r in live)
    equivalent = sum(r["status"] == "equivalent" for r in live)
    changing = len(live) - equivalent
    return {"bugs": rows, "caught": caught, "planted": len(live), "equivalent": equivalent,
            "stale": len(rows) - len(live), "share": caught / len(live) if live else None,
            "share_of_changing": caught / changing if changing else None}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", help="comma-separated bug names")
    ap.add_argument("--list", action="store_true", help="list the bugs and exit")
    ap.add_argument("--json", action="store_true", help="print one JSON object at the end")
    args = ap.parse_args(argv)
    bugs = BUGS
    if args.only:
        names = set(args.only.split(","))
        unknown = names - {b.name for b in BUGS}
        if unknown:
            ap.error(f"unknown bug(s): {', '.join(sorted(unknown))}")
        bugs = tuple(b for b in BUGS if b.name in names)
    if args.list:
        for b in bugs:
            print(f"{b.name:40s} {b.path}: {b.why}"
                  + (f" [equivalent: {b.equivalent}]" if b.equivalent else ""))
        return 0
    out = run(bugs, verbose=not args.json)
    if args.json:
        print(json.dumps(out))
    else:
        changing = out["planted"] - out["equivalent"]
        print(f"caught {out['caught']} of {out['planted']} planted bugs "
              f"({100 * out['share']:.0f} %); of the {changing} that change an answer or a "
              f"bound: {out['caught']} ({100 * out['share_of_changing']:.0f} %); "
              f"{out['equivalent']} equivalent"
              + (f", {out['stale']} stale" if out["stale"] else ""))
    return 0 if out["caught"] + out["equivalent"] == out["planted"] and not out["stale"] else 1


if __name__ == "__main__":
    sys.exit(main())
