"""Fig. 11: critical speed against the phase angle alpha between the two contacts of a pad.

``paper`` preset (Table 1) with alpha from 0 to pi (0° to 180°, every 0.5°, plus the four
angles of Figs. 6-10, refined at every transition, see ``boundary_sweeps``); the paper
studies pi/6 to pi/2 (shaded). Speeds searched from 0.01 to 1e4 rad/s at every value;
every crossing is certified by :func:`brakectl.stability_boundary`. The two-contact model
of Fig. 6-b has no alpha: its critical speed (from ``critical_speeds``) is the horizontal
reference line.

The x axis is labelled in degrees; the data stay in rad (the CSV has both).

Writes to ``analyses/out/``: ``fig11_critical_speed_alpha.png``,
``fig11_critical_speed_alpha.csv`` (one row per crossing, or per value with none;
``alpha`` in rad and ``alpha_deg``) and ``fig11_transitions.csv``.
"""

from __future__ import annotations

import math

import boundary_sweeps as bs
import numpy as np
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

import brakectl
from brakectl import plot

NAME = "alpha"
VALUES = np.radians(np.arange(0.0, 180.25, 0.5))  # rad


def main() -> None:
    bs.OUT.mkdir(parents=True, exist_ok=True)
    lo, hi = bs.SPEED_RANGE
    grid = np.r_[VALUES, list(bs.ALPHAS.values())]
    b, transitions = bs.refined_boundary(brakectl.preset("paper"), NAME, grid)
    # alpha is unused by the two-contact model (a boundary over it is refused): one value
    ref = brakectl.critical_speeds(brakectl.preset("two_contact"), bs.SPEED_RANGE).critical_speed
    fig, ax = plot.subplots(figsize=(plot.A4_WIDTH, 0.62 * plot.A4_WIDTH))
    with plot.style():
        ax.set_yscale("log")
        ax.axvspan(math.pi / 6, math.pi / 2, color="0.92", lw=0, zorder=0)
        b.plot(ax=ax, color=plot.PALETTE[0], markers=False)
        ax.axhline(ref, color=plot.PALETTE[7], lw=1.0, ls="-.")
        ax.annotate(f"two-contact model: {ref:.4g} rad/s (no α)", (math.radians(178), ref),
                    xytext=(0, 3), textcoords="offset points", ha="right", va="bottom",
                    fontsize=7)
        for i, (label, alpha) in enumerate(bs.ALPHAS.items()):
            cs = bs.value_at(b, alpha).critical_speed
            ax.plot(alpha, cs, "o", ms=4, color=plot.PALETTE[i], zorder=5)
            ax.annotate(f"{label}: {cs:#.3g}", (alpha, cs), xytext=(4, 4),
                        textcoords="offset points", fontsize=7, color=plot.PALETTE[i])
        i_min = int(np.argmin([c if c is not None else np.inf for c in b.critical_speed]))
        a_min, s_min = b.values[i_min], b.critical_speed[i_min]
        ax.plot(a_min, s_min, "v", ms=5, color="0.25", zorder=5)
        ax.annotate(f"minimum {s_min:.3g} rad/s\nnear {math.degrees(a_min):.1f}° (0.5° grid)",
                    (a_min, s_min), xytext=(-6, 16), textcoords="offset points", ha="right",
                    va="bottom",
                    fontsize=7, color="0.25")
        for t in transitions:
            speeds = [c.speed for c in bs.value_at(b, 0.0).crossings[1:]]
            ax.annotate(f"α < {math.degrees(t.hi):.2f}°: also a re-stabilising crossing\n"
                        f"(dashed), {min(speeds):.0f} rad/s at α = 0°", (t.lo, 5e3),
                        xytext=(8, -4), textcoords="offset points",
                        fontsize=7, color=plot.PALETTE[0], va="top",
                        arrowprops=dict(arrowstyle="-", color=plot.PALETTE[0], lw=0.6))
        plot.degree_ticks(ax, step=30, minor=10)
        ax.set_xlim(0.0, math.pi)
        ax.set_ylim(0.5, hi)
        ax.set_xlabel("phase angle α between the two contacts of a pad (°)")
        ax.set_ylabel("disc speed Ω (rad/s)")
        ax.set_title("Fig. 11  Critical speed against phase angle α (paper preset)\n"
                     f"speeds searched {lo:g}–{hi:g} rad/s at every value")
        handles = [
            Line2D([], [], color=plot.PALETTE[0], label="critical speed, four contacts"),
            Line2D([], [], color=plot.PALETTE[0], ls="--", label="re-stabilising speed"),
            Line2D([], [], color=plot.PALETTE[7], ls="-.", label="critical speed, two contacts"),
            Patch(color="0.92", label="range studied in the paper (30°–90°)"),
        ]
        ax.legend(handles=handles, loc="upper right", fontsize=7)
    plot.save(fig, bs.OUT / "fig11_critical_speed_alpha")
    bs.write_boundaries(bs.OUT / "fig11_critical_speed_alpha.csv",
                        [("four_contact", "", b)], NAME, degrees=True)
    bs.write_transitions(bs.OUT / "fig11_transitions.csv", NAME,
                         [("four_contact", "", transitions)])
    for deg in (0.0, 30.0, 45.0, 60.0, 90.0, 120.0, 150.0, 180.0):
        print(f"alpha = {deg:g} deg: {bs.describe(bs.value_at(b, math.radians(deg)))}")
    print(f"minimum critical speed {s_min:.4g} rad/s at alpha = {math.degrees(a_min):.1f} deg; "
          f"two-contact model {ref:.4g} rad/s")
    for t in transitions:
        print(f"    alpha in [{math.degrees(t.lo):.6g}, {math.degrees(t.hi):.6g}] deg: {t.change}")
    print(f"wrote {bs.OUT}/fig11_critical_speed_alpha.png, .csv and fig11_transitions.csv")


if __name__ == "__main__":
    main()
