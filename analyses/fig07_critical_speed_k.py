"""Fig. 7: critical speed against the contact stiffness k, one panel per alpha.

``paper`` preset (Table 1), alpha in {pi/6, pi/4, pi/3, pi/2}. k from 1e5 to 1e8 N/m
(91 log-spaced values plus the nominal 6e6 N/m, refined at every transition, see
``boundary_sweeps``); speeds searched from 0.01 to 1e4 rad/s at every k. Every crossing
is certified by :func:`brakectl.stability_boundary`: solid lines are the critical speed
(destabilising crossing), dashed ones the speed at which the brake becomes stable again;
grey shading marks the values of k with no crossing in the range.

Writes to ``analyses/out/``: ``fig07_critical_speed_k.png``, ``fig07_critical_speed_k.csv``
(one row per crossing, or per value with none, for each alpha) and
``fig07_transitions.csv`` (where branches appear or disappear, bracketed to 1e-7).
"""

from __future__ import annotations

import math

import boundary_sweeps as bs
import numpy as np
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

import brakectl
from brakectl import plot
from brakectl.plot.boundaries import shade_no_crossing

NAME = "k"
VALUES = np.geomspace(1e5, 1e8, 91)  # N/m


def main() -> None:
    bs.OUT.mkdir(parents=True, exist_ok=True)
    base = brakectl.preset("paper")
    nominal = base.value(NAME)
    lo, hi = bs.SPEED_RANGE
    fig, axes = plot.subplots(2, 2, sharex=True, sharey=True,
                              figsize=(plot.A4_WIDTH, 0.78 * plot.A4_WIDTH))
    rows, events = [], []
    for i, (ax, (label, alpha)) in enumerate(zip(axes.flat, bs.ALPHAS.items(), strict=True)):
        params = base.with_value("alpha", alpha)
        b, transitions = bs.refined_boundary(params, NAME, np.r_[VALUES, nominal], log=True)
        rows.append(("four_contact", alpha, b))
        events.append(("four_contact", alpha, transitions))
        colour = plot.PALETTE[i]
        with plot.style():
            ax.set_xscale("log")
            ax.set_yscale("log")
            b.plot(ax=ax, color=colour, markers=False)
            shade_no_crossing(b, ax=ax, text=False)
            ax.axvline(nominal, color="0.4", lw=0.8, ls=":")
            cs = bs.value_at(b, nominal).critical_speed
            ax.plot(nominal, cs, "o", ms=4, color=colour)
            ax.annotate(f"{cs:#.3g} rad/s", (nominal, cs), xytext=(4, 5),
                        textcoords="offset points", fontsize=7, color=colour)
            for t in transitions:
                if "throughout" in t.change:  # the fold: no crossing below k*
                    ax.annotate(f"k* = {bs.sci(t.hi)} N/m", (t.hi, 1.0), xytext=(3, 4),
                                textcoords="offset points", fontsize=7, color="0.25")
            ax.set_title(f"α = {label} ({math.degrees(alpha):.0f}°)")
            ax.set_ylim(1.0, hi)
            ax.set_xlim(VALUES[0], VALUES[-1])
            if ax.get_legend():
                ax.get_legend().remove()
        print(f"alpha = {label}: critical speed {bs.describe(b.results[0])} at k = "
              f"{b.values[0]:.3g}, {bs.describe(bs.value_at(b, nominal))} at nominal "
              f"k = {nominal:.3g}, {bs.describe(b.results[-1])} at k = {b.values[-1]:.3g} N/m")
        for t in transitions:
            print(f"    k in [{t.lo:.8g}, {t.hi:.8g}] N/m: {t.change}")
    with plot.style():
        for ax in axes[:, 0]:
            ax.set_ylabel("disc speed Ω (rad/s)")
        for ax in axes[0]:
            ax.set_xlabel("")
        for ax in axes[-1]:
            ax.set_xlabel("contact stiffness k (N/m)")
        for ax in axes[:, 1]:
            ax.set_ylabel("")
        handles = [
            Line2D([], [], color="0.25", ls="-", label="critical speed (destabilising)"),
            Line2D([], [], color="0.25", ls="--", label="re-stabilising speed"),
            Patch(color="0.9", label=f"k < k*: no crossing in {lo:g}–{hi:g} rad/s, stable"),
            Line2D([], [], color="0.4", ls=":", marker="o", ms=4,
                   label=f"nominal k = {bs.sci(nominal)} N/m"),
        ]
        fig.legend(handles=handles, loc="outside lower center", ncols=2, fontsize=7)
        fig.suptitle("Fig. 7  Critical speed against contact stiffness k (paper preset); "
                     f"speeds searched {lo:g}–{hi:g} rad/s", fontsize=9)
    plot.save(fig, bs.OUT / "fig07_critical_speed_k")
    bs.write_boundaries(bs.OUT / "fig07_critical_speed_k.csv", rows, NAME)
    bs.write_transitions(bs.OUT / "fig07_transitions.csv", NAME, events)
    print(f"wrote {bs.OUT}/fig07_critical_speed_k.png, .csv and fig07_transitions.csv")


if __name__ == "__main__":
    main()
