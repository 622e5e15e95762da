"""Figs. 14-16: time responses of the brake coupled with the helical gear stage.

One figure per operating point, one row per signal group: motor and disc angular velocity
(paper Fig. 14), pinion and wheel angular velocity (Fig. 15), bearing displacements
(Fig. 16), and the disc tilt q1, the only place the squeal shows (the tilts do not act
back on the drivetrain). Per row: the whole 2 s run as an envelope (deviation from the
nominal rotation; coordinates about the static equilibrium), a zoom on its last two mesh
periods (two-pair parts shaded; the tilt: its last 8 cycles) and the amplitude spectrum
(Hann window, from t = 0.5 s on, after the start-up transient of the 247 Hz motor mode
has decayed; 10 Hz - 3.5 kHz, log-log) with the first mesh harmonics ticked, the largest
peaks labelled and, on the tilt at 12 rad/s, the squeal frequency.

Two operating points around the brake's critical speed 6.658 rad/s (paper preset,
alpha = pi/6): 4 rad/s (0.6 x critical; stable, mesh frequency 28 Hz) and 12 rad/s
(1.8 x critical; unstable, mesh frequency 84 Hz). 2 s each (0.67 Hz resolution).

Writes ``analyses/out/fig14_16_speed<S>.png`` and ``fig14_16_speed<S>.csv`` (the full time
response, :meth:`SimulationResult.to_csv`), and ``fig14_16_peaks.csv`` (the three largest
spectral peaks of every signal in the plotted range FMIN-FMAX, with their mesh order).
"""

from __future__ import annotations

import csv
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import brakectl
from brakectl import plot
from brakectl.plot.responses import RESPONSE_PANELS, plot_response_report

OUT = Path(__file__).resolve().parent / "out"
SPEEDS = (4.0, 12.0)  # rad/s: below and above the critical speed 6.658 rad/s
DURATION = 2.0  # s
SPECTRUM_START = 0.5  # s
FMIN, FMAX = 10.0, 3500.0  # Hz: the mesh frequency up to above the 3.0 kHz pinion mode
TITLES = ("Fig. 14: motor angular velocity", "Fig. 14: disc angular velocity",
          "Fig. 15: pinion and wheel angular velocity", "Fig. 16: bearing displacements",
          "disc tilt q1: the brake mode, where squeal shows")


def squeal_frequency(params, speed):
    """Frequency (Hz) of the brake's growing pole, or None when the brake is stable."""
    poles = np.linalg.eigvals(brakectl.brake_system(params, speed).A)
    up = poles[(poles.real > 0) & (poles.imag > 0)]
    return float(up.imag.max() / (2 * np.pi)) if up.size else None


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    params = brakectl.preset("paper")
    peaks = []
    for speed in SPEEDS:
        res = brakectl.simulate(params, speed, DURATION)
        squeal = squeal_frequency(params, speed)
        res.to_csv(OUT / f"fig14_16_speed{speed:g}.csv")
        with plot.style():
            fig = plt.figure(figsize=(plot.A4_WIDTH, 8.6), layout="constrained")
            plot_response_report(res, fig=fig, titles=TITLES, squeal_hz=squeal,
                                 spectrum_start=SPECTRUM_START, frange=(FMIN, FMAX))
            state = (f"brake unstable, squeal {squeal:.0f} Hz" if squeal
                     else "brake stable")
            fig.suptitle(f"Disc speed {speed:g} rad/s ({speed / 6.658:.1f} x critical): "
                         f"{state}; mesh frequency $f_m$ = {res.mesh.frequency_hz:.2f} Hz",
                         fontsize=9)
            plot.save(fig, str(OUT / f"fig14_16_speed{speed:g}"))
            plt.close(fig)
        f_mesh = res.mesh.frequency_hz
        for names in RESPONSE_PANELS:
            for name in names:
                sp = res.spectrum(name, start=SPECTRUM_START)
                for rank, (f, a) in enumerate(zip(*sp.peaks(3, FMIN, FMAX), strict=True)):
                    n = round(f / f_mesh)
                    order = n if abs(f - n * f_mesh) <= 1.5 * sp.frequency_hz[1] else ""
                    peaks.append((speed, name, rank + 1, float(f), float(a), sp.unit, order))
        print(f"speed {speed:g} rad/s: mesh {f_mesh:.3f} Hz, squeal "
              f"{'none' if squeal is None else f'{squeal:.1f} Hz'}, max |q1| "
              f"{np.abs(res.state('q1')).max():.3g} rad, q1 at end {res.state('q1')[-1]:.3g} rad")
    with open(OUT / "fig14_16_peaks.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["speed_rad_s", "signal", "rank", "peak_frequency_hz", "peak_amplitude",
                    "unit", "mesh_order", "range_hz"])
        w.writerows([*row, f"{FMIN:g}-{FMAX:g}"] for row in peaks)
    for row in peaks:
        print("  peak", *row)


if __name__ == "__main__":
    main()
