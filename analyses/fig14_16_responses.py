"""Figs. 14-16: time responses of the brake coupled with the helical gear stage.

Rows: motor and disc angular velocity (Fig. 14), pinion and wheel angular velocity
(Fig. 15), bearing displacements (Fig. 16); left the time signal (deviation from the
nominal rotation), right the amplitude spectrum (Hann window, from t = 0.5 s on, after the
start-up transient of the 247 Hz motor mode has decayed) with the mesh frequency, its
harmonics and, when the brake is unstable, the squeal frequency.

Two operating points around the brake's critical speed 6.658 rad/s (paper preset,
alpha = pi/6): 4 rad/s (0.6 x critical; stable, mesh frequency 28 Hz) and 12 rad/s
(1.8 x critical; unstable, mesh frequency 84 Hz). Far enough from the crossing that the
brake is clearly stable or unstable, close enough that the mesh harmonics stay below the
drivetrain modes. 2 s of simulated time each (0.5 Hz resolution).

Writes ``analyses/out/fig14_16_speed<S>.png`` and ``fig14_16_speed<S>.csv`` (the full time
response, :meth:`SimulationResult.to_csv`), and ``fig14_16_peaks.csv``.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

import brakectl
from brakectl import plot

OUT = Path(__file__).resolve().parent / "out"
SPEEDS = (4.0, 12.0)  # rad/s: below and above the critical speed 6.658 rad/s
DURATION = 2.0  # s
SPECTRUM_START = 0.5  # s
FMAX = 2200.0  # Hz, above the disc-tilt modes near 1725-1743 Hz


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
            fig = plot.plt.figure(figsize=(plot.A4_WIDTH, 0.95 * plot.A4_WIDTH),
                                  layout="constrained")
            axes = plot.plot_response_report(res, fig=fig, squeal_hz=squeal, harmonics=4)
            for ax_t, ax_f in axes:
                ax_f.cla()
                for i, name in enumerate(n.get_label() for n in ax_t.get_lines()):
                    sp = res.spectrum(name, start=SPECTRUM_START)
                    plot.plot_spectrum(sp, ax=ax_f, color=plot.PALETTE[i], fmax=FMAX)
                    j = np.argmax(sp.amplitude[1:]) + 1
                    peaks.append((speed, name, float(sp.frequency_hz[j]), float(sp.amplitude[j])))
                f_mesh = res.mesh.frequency_hz
                for h in range(1, int(FMAX / f_mesh) + 1):
                    ax_f.axvline(h * f_mesh, color="0.6", ls=":", lw=0.6,
                                 label=f"mesh {f_mesh:.1f} Hz and harmonics" if h == 1 else None)
                if squeal is not None:
                    ax_f.axvline(squeal, color=plot.PALETTE[1], ls="--", lw=1.0,
                                 label=f"squeal {squeal:.0f} Hz")
                ax_f.legend(loc="upper right", fontsize=6)
            state = "unstable (squeal)" if squeal else "stable brake"
            fig.suptitle(f"disc speed {speed:g} rad/s: {state}", fontsize=9)
            plot.save(fig, str(OUT / f"fig14_16_speed{speed:g}"))
        print(f"speed {speed:g} rad/s: mesh {res.mesh.frequency_hz:.3f} Hz, squeal "
              f"{'none' if squeal is None else f'{squeal:.1f} Hz'}, max |q1| "
              f"{np.abs(res.q[:, 5]).max():.3g} rad, q1 at end {res.q[-1, 5]:.3g} rad")
    with open(OUT / "fig14_16_peaks.csv", "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["speed_rad_s", "signal", "peak_frequency_hz", "peak_amplitude"])
        w.writerows(peaks)
    for row in peaks:
        print("  peak", *row)


if __name__ == "__main__":
    main()
