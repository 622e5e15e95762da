"""Planted-bug run for the issue-18 review: each plant is one textual change to a scratch copy
of brakectl (/tmp/plant18), applied alone; the listed tests run against it (PYTHONPATH puts the
copy first) and the result is recorded. The worktree itself is never edited.

Run: .venv/bin/python review/plant18.py [--only N,M] [--tests FILE ...] [--out review/plant18.json]
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCRATCH = Path("/tmp/plant18")

PLANTS = [
    (1, "brakectl/models/sweep.py", "wrong shift sign in the exact affine family",
     "A0 = base - sw_shift * T if sw_shift else base",
     "A0 = base + sw_shift * T if sw_shift else base"),
    (2, "brakectl/models/sweep.py", "dropped scale on the affine term",
     "return (A0, Z, scale * T, Z)", "return (A0, Z, T, Z)"),
    (3, "brakectl/models/sweep.py", "1/value power dropped from the Laurent fit",
     "powers = (-1, 0, 1, 2) if sw.shift == 0 else (0, 1, 2)", "powers = (0, 1, 2)"),
    (4, "brakectl/stability/critical_values.py", "dropped det(C) term of a2",
     "return [det(K), cross(C, K), P.polyadd(cross(M, K), det(C)), cross(M, C), det(M)]",
     "return [det(K), cross(C, K), cross(M, K), cross(M, C), det(M)]"),
    (5, "brakectl/stability/critical_values.py", "critical_value = last destabilising crossing",
     "return first[0] if first else None", "return first[-1] if first else None"),
    (6, "brakectl/stability/critical_values.py", "scan growth_slope multiplied by scale",
     "c.growth_slope / sw.scale, c.poles", "c.growth_slope * sw.scale, c.poles"),
    (7, "brakectl/stability/critical_values.py", "net count check one-sided (Hurwitz path)",
     "if ends[0] + sum(map(_signed, crossings)) != ends[1]:",
     "if ends[0] + sum(map(_signed, crossings)) > ends[1]:"),
    (8, "brakectl/stability/hurwitz.py", "speed pencil: M s^2 instead of M s (off-by-one power)",
     "return np.stack([zero, M, zero, zero], axis=-3)",
     "return np.stack([zero, zero, M, zero], axis=-3)"),
    (9, "brakectl/models/model_file.py", "speed = p term into power p - 1 (off by one)",
     "target = key if speed is None else _BY_SPEED[key][speed + 1]",
     "target = key if speed is None else _BY_SPEED[key][speed]"),
    (10, "brakectl/models/model_file.py", "times list: only its first factor kept",
     "times = tuple(times)", "times = tuple(times[:1])"),
    (11, "brakectl/models/family.py", "derivative of a squared factor loses its factor 2",
     "d = t.factors.count(f) * _coefficient(rest, params) * t.value",
     "d = _coefficient(rest, params) * t.value"),
    (12, "brakectl/models/family.py", "K1 missing from SPEED_TERMS",
     'SPEED_TERMS = ("C1", "G", "C2", "Km1", "K1", "K2")',
     'SPEED_TERMS = ("C1", "G", "C2", "Km1", "K2")'),
    (13, "brakectl/stability/interval_certificate.py", "complex scan tracks only Im > 0",
     "return self.w.imag > 0 if self.mirror else np.ones(len(self.w), dtype=bool)",
     "return self.w.imag > 0"),
    (14, "brakectl/stability/critical_values.py", "checkpoint count check one-sided",
     "if _unstable(sw.state_matrix(v)) != expected:",
     "if _unstable(sw.state_matrix(v)) > expected:"),
    (15, "brakectl/stability/critical_values.py", "crossing direction from the lower side",
     "direction=DESTABILISING if re[1] > 0 else STABILISING",
     "direction=DESTABILISING if re[0] > 0 else STABILISING"),
]

DEFAULT_TESTS = ["tests/test_critical_values.py", "tests/test_speed_terms.py",
                 "tests/test_complex_matrices.py", "tests/test_cli_set.py",
                 "tests/test_model_file.py"]


def fresh_copy() -> None:
    if SCRATCH.exists():
        shutil.rmtree(SCRATCH)
    shutil.copytree(ROOT, SCRATCH, ignore=shutil.ignore_patterns(".git", ".venv", "__pycache__",
                                                                  "*.png"))


def run(plant, tests) -> dict:
    num, path, what, old, new = plant
    fresh_copy()
    f = SCRATCH / path
    text = f.read_text()
    assert text.count(old) == 1, (num, text.count(old))
    f.write_text(text.replace(old, new))
    env = dict(os.environ, PYTHONPATH=str(SCRATCH))
    r = subprocess.run([str(ROOT / ".venv/bin/python"), "-m", "pytest", "-q", "-p",
                        "no:cacheprovider", "--no-header", "-rfE", *tests],
                       cwd=SCRATCH, env=env, capture_output=True, text=True)
    fails = [ln.split(" ")[1] for ln in r.stdout.splitlines()
             if ln.startswith(("FAILED", "ERROR"))]
    r2 = [ln for ln in r.stdout.splitlines() if " failed" in ln or " passed" in ln]
    return {"plant": num, "file": path, "what": what, "returncode": r.returncode,
            "tail": r2[-1] if r2 else r.stdout[-300:], "failed": fails}


def main() -> None:
    global SCRATCH
    ap = argparse.ArgumentParser()
    ap.add_argument("--only", default="")
    ap.add_argument("--tests", nargs="*", default=DEFAULT_TESTS)
    ap.add_argument("--out", default=str(ROOT / "review/plant18.json"))
    ap.add_argument("--scratch", default="/tmp/plant18")
    a = ap.parse_args()
    SCRATCH = Path(a.scratch)
    only = {int(x) for x in a.only.split(",") if x}
    out = []
    for p in PLANTS:
        if only and p[0] not in only:
            continue
        res = run(p, [str(SCRATCH / t) for t in a.tests])
        print(f"plant {res['plant']:2d} ({res['what']}): rc={res['returncode']} {res['tail']}",
              flush=True)
        out.append(res)
    Path(a.out).write_text(json.dumps(out, indent=1))
    shutil.rmtree(SCRATCH, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
