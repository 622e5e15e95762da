"""disk_brake100 as an NVH engineer looks at it: Campbell diagram, crossings, stability map.

The NLEVP finite-element-reduced disc brake (100 DOF, bundled with brakectl, BSD licence;
Graebner et al., ZAMM 96, 2016) loaded from its TOML model file, over the speed range the
collection suggests (2 pi .. 8 pi rad/s):

* a Campbell diagram: frequency and growth rate of the eight least stable modes over speed
  (a pole map at ``N_SPEEDS`` speeds, every eigenvalue of every speed);
* the certified crossings (``critical_speeds``; the time it takes is printed);
* a stability map over speed x ``friction`` (the named factor scaling the friction
  matrices DR and KR), from 0 (no friction) to 1.5 times the published friction;
* the friction values at which ``det K = det(K1 + friction KR)`` vanishes (a real
  eigenvalue through 0: divergence; ``K`` does not depend on the speed, so neither do they),
  from the generalised eigenvalues of ``(K1, -KR)`` — a check of the map independent of it.

Writes ``analyses/out/fig_disk_brake100_campbell.png`` and ``fig_disk_brake100_map.png``
and the data behind them:
``fig_disk_brake100_campbell.csv`` (speed, branch, frequency, growth rate of the drawn
branches), ``fig_disk_brake100_crossings.csv`` and ``fig_disk_brake100_map.csv``.
"""

from __future__ import annotations

import csv
import math
import time
from pathlib import Path

import numpy as np
import scipy.linalg

import brakectl
from brakectl import plot
from brakectl.plot.poles import least_stable_branches, plot_campbell

OUT = Path(__file__).resolve().parent / "out"
SPEED_RANGE = (2 * math.pi, 8 * math.pi)  # rad/s, the range NLEVP suggests
N_SPEEDS = 40  # Campbell diagram
MAP_GRID = (16, 24)  # friction values (0 .. 1.5) x speeds of the stability map
BRANCHES = 8


def main(out: Path = OUT, speed_range=SPEED_RANGE, n_speeds: int = N_SPEEDS,
         map_grid=MAP_GRID) -> dict:
    """Compute, draw and write everything; returns the numbers quoted in the README."""
    out.mkdir(parents=True, exist_ok=True)
    model = brakectl.load_model("disk_brake100")
    speeds = np.geomspace(*speed_range, n_speeds)

    t0 = time.perf_counter()
    pm = brakectl.pole_map(model, speeds)
    t_map = time.perf_counter() - t0
    t0 = time.perf_counter()
    try:
        cs = brakectl.critical_speeds(model, speed_range)
    except brakectl.CertificationError as exc:  # say so; the other panels still hold
        cs = None
        print(f"critical_speeds: not certified: {exc}")
    t_cs = time.perf_counter() - t0
    frictions = np.linspace(0.0, 1.5, map_grid[0])
    t0 = time.perf_counter()
    sm = brakectl.stability_map(model, "friction", frictions,
                                np.geomspace(*speed_range, map_grid[1]))
    t_sm = time.perf_counter() - t0
    at = brakectl.modes(model, math.sqrt(speed_range[0] * speed_range[1]))
    K1, KR = model.with_value("friction", 0.0).K0, model.factors["friction"]["K0"]
    t = scipy.linalg.eigvals(K1, -KR)
    t = t[np.isfinite(t)]
    divergence = np.sort(t.real[(np.abs(t.imag) <= 1e-9 * np.abs(t)) & (t.real > 0)])
    # the map's first sign change along friction, at each speed (linear interpolation)
    g = sm.growth_rate
    onset = []
    for j in range(g.shape[1]):
        for i in np.flatnonzero((g[:-1, j] <= 0) & (g[1:, j] > 0))[:1]:
            onset.append(frictions[i] + (frictions[i + 1] - frictions[i]) * g[i, j]
                         / (g[i, j] - g[i + 1, j]))

    with plot.style():
        axes = plot_campbell(pm, count=BRANCHES, crossings=cs)
        plot.save(axes[0].figure, str(out / "fig_disk_brake100_campbell"))
        ax = sm.plot()
        ax.set_title("disk_brake100: growth rate of the least stable mode")
        plot.save(ax.figure, str(out / "fig_disk_brake100_map"))

    branches = least_stable_branches(pm, BRANCHES)
    with open(out / "fig_disk_brake100_campbell.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["speed_rad_s", "branch", "frequency_hz", "growth_rate_1_s"])
        for j in branches:
            for s, p in zip(pm.speeds, pm.poles[:, j], strict=True):
                w.writerow([repr(float(s)), int(j), repr(p.imag / (2 * math.pi)),
                            repr(float(p.real))])
    with open(out / "fig_disk_brake100_crossings.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["speed_rad_s", "direction", "frequency_hz",
                    "growth_slope_1_s_per_rad_s"])
        for c in cs.crossings if cs is not None else ():
            w.writerow([repr(c.speed), c.direction, repr(c.frequency_hz), repr(c.growth_slope)])
    sm.to_csv(out / "fig_disk_brake100_map.csv")

    numbers = {
        "critical_speeds": cs,
        "critical_speeds_s": t_cs, "pole_map_s": t_map, "stability_map_s": t_sm,
        "least_stable": pm.poles[:, branches[0]],
        "modes_mid": at, "map_unstable_share": float(np.mean(sm.growth_rate > 0)),
        "map_growth_max": float(sm.growth_rate.max()),
        "map_unstable_by_friction": [int(np.sum(row > 0)) for row in sm.growth_rate],
        "divergence_friction": divergence, "map_onset_friction": np.array(onset),
    }
    counts = np.sum(pm.poles.real > 0, axis=1)
    print(f"disk_brake100 over {speed_range[0]:.4g}..{speed_range[1]:.4g} rad/s: "
          + (f"{cs.summary}; unstable poles at the ends {cs.unstable_poles}" if cs is not None
             else "crossings not certified")
          + f"; unstable poles on the {n_speeds} Campbell speeds: {counts.min()}..{counts.max()}")
    print(f"critical_speeds {t_cs:.2f} s, pole map ({n_speeds} speeds) {t_map:.2f} s, "
          f"stability map ({map_grid[0]} x {map_grid[1]}) {t_sm:.2f} s")
    for m in at.unstable[:5]:
        print(f"  growing at {at.speed:.4g} rad/s: {m.frequency_hz:.5g} Hz, growth "
              f"{m.growth_rate:.4g} 1/s, damping ratio {m.damping_ratio:.3g}, DOFs "
              + ", ".join(f"{d} {100 * s:.0f}%" for d, s in m.participating[:3]))
    print("  unstable map points per friction value: "
          + ", ".join(f"{f:.2f}: {k}" for f, k in zip(frictions,
                                                       numbers["map_unstable_by_friction"],
                                                       strict=True)))
    print(f"  det(K1 + friction KR) = 0 at friction {', '.join(f'{x:.6g}' for x in divergence[:3])}"
          f"; the map's sign change along friction: "
          + (f"{min(onset):.4g}..{max(onset):.4g}" if onset else "none"))
    return numbers


if __name__ == "__main__":
    main()
