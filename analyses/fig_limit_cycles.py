"""Bifurcation diagrams of limit cycles: a supercritical and a subcritical squeal onset.

The 2-DOF mode-coupling brake of ``cubic_brake.py`` (crossing at 10 rad/s, 100 Hz) with a
hardening (``k3 = 1e12 N/m^3``) and a softening (``k3 = -1e12``) cubic spring to ground on x1:
``brakectl.limit_cycles`` over 1..50 rad/s, amplitude of x1 over the speed (stable solid,
unstable dashed, Hopf point and fold marked), and the sentence of each result.

Writes ``analyses/out/fig_limit_cycles.png`` and ``fig_limit_cycles_<case>.csv`` (one row per
cycle). A few seconds.
"""

from __future__ import annotations

from pathlib import Path

from cubic_brake import write_model

import brakectl
from brakectl import plot

OUT = Path(__file__).resolve().parent / "out"
RANGE = (1.0, 50.0)
CASES = {"hardening": '[{ between = ["x1"], k3 = 1e12 }]',
         "softening": '[{ between = ["x1"], k3 = -1e12 }]'}


def main(points: int = 100) -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    fig, axes = plot.subplots(1, 2, figsize=(11, 4))
    for ax, (case, springs) in zip(axes, CASES.items(), strict=True):
        model = brakectl.load_model(write_model(OUT / "fig_limit_cycles_models", springs,
                                                case))
        lc = brakectl.limit_cycles(model, RANGE, points=points)
        lc.plot(ax=ax, dof="x1")
        ax.set_title(f"{case} spring: {lc.hopf[0].kind} onset")
        lc.to_csv(OUT / f"fig_limit_cycles_{case}.csv")
        print(f"{case}: {lc.summary}")
    plot.save(fig, str(OUT / "fig_limit_cycles"))


if __name__ == "__main__":
    main()
