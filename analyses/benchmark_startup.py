"""Benchmark: start-up of ``import brakectl`` and the light commands against bare numpy+scipy.

Issue 8 asks that ``import brakectl``, ``brakectl poles --speed 5`` and ``brakectl
critical-speed`` start in no more than twice ``python -c "import numpy, scipy.linalg"``:
the least a Python tool that does linear algebra pays. Each case is a fresh interpreter
(wall time of the whole process, so interpreter start-up counts on both sides); the cases
run interleaved, round after round, and each keeps its best time, so background load hits
all alike. ``import casadi`` and ``import control`` are timed for reference: the
crossing solver needs CasADi, nothing here needs python-control.

Prints a table with the ratio to the bare import and writes it to
``analyses/out/benchmark_startup.csv``. Timings are never asserted anywhere.

Run: ``.venv/bin/python analyses/benchmark_startup.py [ROUNDS]`` (default 7).
"""

from __future__ import annotations

import csv
import os
import subprocess
import sys
import time
from pathlib import Path

OUT = Path(__file__).resolve().parent / "out"
PY = sys.executable
CLI = "import sys; from brakectl.cli import main; sys.exit(main(sys.argv[1:]))"
CASES = {
    "bare: import numpy, scipy.linalg": [PY, "-c", "import numpy, scipy.linalg"],
    "import brakectl": [PY, "-c", "import brakectl"],
    "brakectl poles --speed 5": [PY, "-c", CLI, "poles", "--speed", "5"],
    "brakectl critical-speed": [PY, "-c", CLI, "critical-speed"],
    "(reference) import casadi": [PY, "-c", "import casadi"],
    "(reference) import control": [PY, "-c", "import control"],
}
BARE = "bare: import numpy, scipy.linalg"


def wall_time(argv: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(argv, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main(rounds: int = 7) -> dict[str, float]:
    for argv in CASES.values():  # warm the file cache once, untimed
        wall_time(argv)
    best = dict.fromkeys(CASES, float("inf"))
    for _ in range(rounds):
        for name, argv in CASES.items():
            best[name] = min(best[name], wall_time(argv))
    print(f"best of {rounds} fresh interpreters; load average {os.getloadavg()[0]:.2f}")
    print(f"{'case':<34} {'time (s)':>9} {'x bare':>7}")
    rows = []
    for name, t in best.items():
        ratio = t / best[BARE]
        rows.append((name, f"{t:.4f}", f"{ratio:.2f}"))
        print(f"{name:<34} {t:9.3f} {ratio:7.2f}")
    OUT.mkdir(exist_ok=True)
    with open(OUT / "benchmark_startup.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["case", "best_time_s", "ratio_to_bare"])
        w.writerows(rows)
    return best


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 7)
