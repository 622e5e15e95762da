"""Fig. 6: root locus of the brake's poles over disc speed (paper Fig. 6-a and 6-b).

Fig. 6-a: the four-contact brake (``paper`` preset) for alpha in {pi/6, pi/4, pi/3, pi/2},
one panel each. Fig. 6-b: the two-contact variant (``two_contact`` preset, after von
Wagner et al. 2007). Upper half-plane; growth rate Re(lambda) in 1/s against frequency
Im(lambda)/2pi in Hz; colour and arrows show increasing disc speed; the crossing into the
right half-plane is marked with its speed.

Speed grid: 1 to 100 rad/s, geometric, 2000 points (dense at low speed, where the
friction damping term ``1/speed`` moves the poles fastest). It brackets every critical
speed (about 2.5-6.7 rad/s with four contacts, 26 rad/s with two).

Writes to ``analyses/out/``:

- ``fig06a_root_locus.png``, ``fig06b_root_locus.png``;
- ``fig06a_alpha_<deg>deg.csv``, ``fig06b_two_contact.csv``: the pole maps
  (``PoleMap.to_csv``: one row per speed and branch);
- ``fig06_crossings.csv``: every imaginary-axis crossing found on the grid (speed,
  frequency, direction), one row per crossing.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

import brakectl
from brakectl import plot
from brakectl.plot.style import speed_colorbar

OUT = Path(__file__).resolve().parent / "out"
SPEEDS = np.geomspace(1.0, 100.0, 2000)  # rad/s
ALPHAS = {"π/6": math.pi / 6, "π/4": math.pi / 4, "π/3": math.pi / 3, "π/2": math.pi / 2}
RANGE_TEXT = f"Ω = {SPEEDS[0]:g} to {SPEEDS[-1]:g} rad/s ({len(SPEEDS)} points, log-spaced)"


def crossings(pm: brakectl.PoleMap) -> list[tuple[float, float, str]]:
    """Imaginary-axis crossings of the upper-half-plane branches, linearly interpolated.

    Returns ``(speed rad/s, frequency Hz, "destabilising" | "stabilising")`` per crossing.
    """
    out = []
    for j in range(pm.poles.shape[1]):
        p = pm.poles[:, j]
        if np.median(p.imag) < 0:
            continue
        x, f = p.real, p.imag / (2 * np.pi)
        for i in np.nonzero((x[:-1] <= 0) != (x[1:] <= 0))[0]:
            t = -x[i] / (x[i + 1] - x[i])
            speed = pm.speeds[i] + t * (pm.speeds[i + 1] - pm.speeds[i])
            out.append((float(speed), float(f[i] + t * (f[i + 1] - f[i])),
                        "destabilising" if x[i + 1] > 0 else "stabilising"))
    return sorted(out)


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    with plot.style():
        rows = figure_6a() + figure_6b()
    with open(OUT / "fig06_crossings.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["model", "alpha_deg", "speed_rad_s", "frequency_hz", "direction"])
        w.writerows(rows)
    for model, deg, speed, freq, direction in rows:
        alpha = f", alpha = {deg} deg" if deg != "" else ""
        print(f"{model}{alpha}: {direction} crossing at {speed:.4g} rad/s, {freq:.1f} Hz")
    print(f"wrote {OUT}/fig06a_root_locus.png, fig06b_root_locus.png and their CSV data")


def figure_6a() -> list[tuple]:
    """Four panels, one per alpha; returns the crossing rows."""
    rows = []
    fig, axes = plot.subplots(2, 2, sharex=True, sharey=True,
                              figsize=(plot.A4_WIDTH, 0.85 * plot.A4_WIDTH))
    for ax, (label, alpha) in zip(axes.flat, ALPHAS.items(), strict=True):
        params = brakectl.preset("paper").with_value("alpha", alpha)
        pm = brakectl.pole_map(params, SPEEDS)
        pm.plot(ax=ax, colorbar=False, legend=False)
        deg = round(math.degrees(alpha))
        ax.set_title(f"α = {label} ({deg}°)")
        pm.to_csv(OUT / f"fig06a_alpha_{deg}deg.csv")
        rows += [("four_contact", deg, *c) for c in crossings(pm)]
    for ax in axes[0]:
        ax.set_xlabel("")
    for ax in axes[:, 1]:
        ax.set_ylabel("")
    axes[0, 0].legend(loc="center right")  # the empty band between the branches
    speed_colorbar(SPEEDS, ax=axes)
    fig.suptitle("Fig. 6-a  Poles of the four-contact brake over disc speed, upper half-plane\n"
                 f"{RANGE_TEXT}; arrows: increasing speed", fontsize=9)
    plot.save(fig, OUT / "fig06a_root_locus")
    return rows


def figure_6b() -> list[tuple]:
    """The two-contact variant in one panel; returns the crossing rows."""
    fig, ax = plot.subplots(figsize=(plot.A4_WIDTH, 0.55 * plot.A4_WIDTH))
    pm = brakectl.pole_map(brakectl.preset("two_contact"), SPEEDS)
    pm.plot(ax=ax)
    ax.set_title("Fig. 6-b  Poles of the two-contact brake (one contact per disc face) over "
                 f"disc speed, upper half-plane\n{RANGE_TEXT}; arrows: increasing speed")
    pm.to_csv(OUT / "fig06b_two_contact.csv")
    plot.save(fig, OUT / "fig06b_root_locus")
    return [("two_contact", "", *c) for c in crossings(pm)]

if __name__ == "__main__":
    main()
