"""Fig. 13: the helical gear's mesh stiffness k(t), a rectangular wave (spec section 3).

Paper preset: k_max = 2e8 N/m (two tooth pairs, share epsilon - 1 = 0.6 of each period,
first), k_min = 1e8 N/m (one pair, share 0.4), mean 1.6e8 N/m. Shown at the two operating
points of Figs. 14-16 (4 and 12 rad/s disc speed), three mesh periods each.

Writes ``analyses/out/fig13_mesh_stiffness.png`` and ``fig13_mesh_stiffness.csv``
(t, k at each speed on a common relative grid: columns speed_rad_s, time_s, k_n_m).
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

import brakectl
from brakectl import plot
from brakectl.plot.responses import plot_mesh_stiffness

OUT = Path(__file__).resolve().parent / "out"
SPEEDS = (4.0, 12.0)  # rad/s, the operating points of Figs. 14-16


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    params = brakectl.preset("paper")
    with plot.style():
        fig, axes = plot.subplots(len(SPEEDS), 1, figsize=(plot.A4_WIDTH, 0.7 * plot.A4_WIDTH),
                                  layout="constrained")
        rows = []
        for ax, speed in zip(axes, SPEEDS, strict=True):
            ms = brakectl.mesh_stiffness(params, speed)
            plot_mesh_stiffness(ms, ax=ax)
            t = np.linspace(0.0, 3 * ms.period, 601)
            rows += [(speed, float(ti), float(ki)) for ti, ki in zip(t, ms.k(t), strict=True)]
            print(f"speed {speed:g} rad/s: period {ms.period * 1e3:.4f} ms, mesh frequency "
                  f"{ms.frequency_hz:.3f} Hz, k_mean {ms.k_mean:.4g} N/m")
        plot.save(fig, str(OUT / "fig13_mesh_stiffness"))
    with open(OUT / "fig13_mesh_stiffness.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["speed_rad_s", "time_s", "k_n_m"])
        w.writerows(rows)


if __name__ == "__main__":
    main()
