"""Design questions for the paper's brake (issue 12), answered with certified NLPs.

1. Which parameter matters most? Elasticities ``(p / speed) d speed / d p`` of the critical
   crossing (``brakectl.sensitivity``: implicit differentiation, exact CasADi Jacobians).
2. How far can the critical speed fall within +-10 % tolerances? ``brakectl.worst_case``
   over two boxes: every brake field +-10 %, and the contact and friction fields
   (``mu, k, d, N0, d_t``) +-10 % with the disc's inertias and geometry at nominal.
3. The best ``alpha, d, k`` within stated limits: ``brakectl.optimize`` maximising the
   critical speed with ``alpha`` in [15, 90] deg, ``d`` in [1, 20] N s/m and ``k`` in
   [3e6, 1.2e7] N/m (the braking torque ``mu N0 r`` does not depend on them).

Speed range 0.01..1e4 rad/s. Writes ``analyses/out/fig_design.png`` (tornado chart, the two
worst cases and the design within their bounds) and ``fig_design_sensitivity.csv``,
``fig_design_cases.csv``.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import brakectl
from brakectl.plot.style import save, subplots

OUT = Path(__file__).resolve().parent / "out"
TOL = 0.10
CONTACT = ("mu", "k", "d", "N0", "d_t")
LIMITS = {"alpha": (math.radians(15), math.radians(90)), "d": (1.0, 20.0), "k": (3e6, 1.2e7)}


def _box(params, names):
    return {k: tuple(sorted((params.value(k) * (1 - TOL), params.value(k) * (1 + TOL))))
            for k in names}


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    params = brakectl.preset("paper")
    sens = brakectl.sensitivity(params)
    sens.to_csv(OUT / "fig_design_sensitivity.csv")
    fields = sens.names
    worst_all = brakectl.worst_case(params, _box(params, fields))
    worst_contact = brakectl.worst_case(params, _box(params, CONTACT))
    best = brakectl.optimize(params, vary=LIMITS)
    fig, axes = subplots(2, 2, figsize=(9.0, 7.0))
    sens.plot(ax=axes[0, 0], top=8)
    worst_contact.plot(ax=axes[0, 1])
    axes[0, 1].set_title(f"worst case, contact fields ±10 %: {worst_contact.speed:.4g} rad/s",
                         fontsize=9)
    best.plot(ax=axes[1, 0])
    axes[1, 0].set_title(f"best α, d, k: critical speed {best.critical_speed:.4g} rad/s",
                         fontsize=9)
    cases = [("nominal", sens[0].speed), ("worst, contact ±10 %", worst_contact.speed),
             ("worst, all fields ±10 %", worst_all.speed), ("best α, d, k", best.critical_speed)]
    ax = axes[1, 1]
    ax.barh(range(len(cases)), [s for _, s in cases][::-1], color="0.5")
    ax.set_yticks(range(len(cases)), [c for c, _ in cases][::-1])
    ax.set_xscale("log")
    ax.set_xlabel("critical speed (rad/s)")
    save(fig, OUT / "fig_design")
    with open(OUT / "fig_design_cases.csv", "w", newline="") as out:
        w = csv.writer(out)
        w.writerow(["case", "critical_speed_rad_s", "unstable_at_lowest", "values", "active"])
        w.writerow(["nominal", sens[0].speed, False, "", ""])
        for name, r in (("worst_contact_10pct", worst_contact), ("worst_all_10pct", worst_all)):
            w.writerow([name, r.speed, r.unstable_at_lowest, repr(r.values), repr(r.active)])
        w.writerow(["best_alpha_d_k", best.critical_speed, False, repr(best.values),
                    repr(best.active)])
    top = sens[0].ranked()[:3]
    print("most important: " + ", ".join(f"{k} {sens[0].elasticity[k]:+.3g}" for k in top))
    print(f"worst case contact +-10 %: {worst_contact!r}")
    print(f"worst case all fields +-10 %: {worst_all!r}")
    print(f"best design: {best!r}, active {best.active}")
    print(f"wrote {OUT / 'fig_design.png'} and its CSV files")


if __name__ == "__main__":
    main()
