"""Benchmark behind ``method="auto"``'s choice between the reduced path and the block scan
(``brakectl/stability/engines/table.py``, ``REDUCE_BELOW_SHARE``; docs/stability.md, "When
`auto` reduces").

Families: ``hidden_brakes(3, n - 6, seed=19, frequency_band=(30, 5000), extra_hz=(f_lo, f_hi),
gyroscopic=0.05)``, the extra modes' upper frequency chosen so that a given share of all modes
lies below the 10 kHz cutoff (twice the band's upper end); each row is certified over
1..1000 rad/s with ``frequency_band=(30, 5000)`` by ``method="reduced"`` and by
``method="block"`` (the whole model), each in a child process of its own with one BLAS
thread, CPU seconds around the call only. Prints one row per family: DOF, modes below the
cutoff (by the inertia count ``modes_below``), both CPU times, the number of crossings of
each, and what ``method="auto"`` picks.

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 .venv/bin/python analyses/benchmark_auto_choice.py

About 5 minutes on the shared 2-core machine (load 5-7).
"""

from __future__ import annotations

import json
import subprocess
import sys

ROWS = [  # (DOF, lowest extra frequency Hz, highest)
    (250, 10001.0, 1e5), (250, 5000.0, 5e6), (250, 5000.0, 1.6e5), (250, 50.0, 2e8),
    (250, 50.0, 2e6), (250, 50.0, 2e5),
    (500, 5000.0, 1.6e5), (500, 50.0, 2e8), (500, 5000.0, 3.4e4), (500, 50.0, 2e6),
    (500, 50.0, 2e5),
]
BAND = (30.0, 5000.0)

CHILD = """
import json, sys, time
import brakectl
from brakectl.models.reduction import modes_below
from brakectl.stability.engines.table import Problem, choose
n, f_lo, f_hi, method = int(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
fam, _ = brakectl.hidden_brakes(3, n - 6, seed=19, frequency_band=(30.0, 5000.0),
                                extra_hz=(f_lo, f_hi), gyroscopic=0.05)
t = time.process_time()
res = brakectl.critical_speeds(fam, (1.0, 1e3), method=method, frequency_band=(30.0, 5000.0))
cpu = time.process_time() - t
print(json.dumps({"modes": modes_below(fam, 10000.0), "cpu": cpu, "crossings": len(res),
                  "auto": choose("auto", Problem(fam, 1.0, 1e3, 10000.0)).name}))
"""


def run(n, f_lo, f_hi, method) -> dict:
    out = subprocess.run([sys.executable, "-c", CHILD, str(n), str(f_lo), str(f_hi), method],
                         capture_output=True, text=True, check=True).stdout
    return json.loads(out.splitlines()[-1])


def main() -> None:
    print("DOF  modes below 10 kHz  reduced CPU s  block CPU s  crossings  auto")
    for n, f_lo, f_hi in ROWS:
        red, blk = run(n, f_lo, f_hi, "reduced"), run(n, f_lo, f_hi, "block")
        share = red["modes"] / n
        print(f"{n:4d}  {red['modes']:4d} ({share:4.0%})        {red['cpu']:8.1f}     "
              f"{blk['cpu']:8.1f}   {red['crossings']}/{blk['crossings']}      {red['auto']}",
              flush=True)


if __name__ == "__main__":
    main()
