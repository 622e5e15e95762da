"""Stability charts of the coupled brake-gear model from Floquet theory (issue 11).

Panels: (a) largest drivetrain Floquet exponent over 10,000 log-spaced disc speeds from 0.1
to 3000 rad/s (the mesh frequency, 7.00 Hz per rad/s, passes 2 f_i / j and (f_i + f_k) / j
of the drivetrain modes 247, 1101, 1310, 3012, 6483 Hz), each tongue labelled by its
resonance type; (b-d) the same over speed and a second parameter: k_max / k_min at constant
mean stiffness (1 to 4), the contact ratio epsilon (1.05 to 1.95), the mesh damping c_m
(0.1 to 10 times the paper's 418.7 N s/m); (e) the brake tilt's largest Floquet exponent in
the coupled model against the brake alone, and the two critical speeds.

Writes ``analyses/out/fig_floquet.png`` and the data: ``fig_floquet_speed.csv`` (speed,
max_exponent), ``fig_floquet_<name>.csv`` (speed, value, max_exponent),
``fig_floquet_tongues.csv`` (one row per tongue), ``fig_floquet_brake.csv``. About 1 min.
"""

from __future__ import annotations

import csv
import time
from pathlib import Path

import numpy as np

import brakectl
from brakectl import plot
from brakectl.dynamics.floquet_chart import brake_shift
from brakectl.plot.floquet import plot_brake_shift, plot_floquet_chart

OUT = Path(__file__).resolve().parent / "out"


def main(quick: bool = False) -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    params = brakectl.preset("paper")
    n_speed, n_map, n_value = (300, 100, 5) if quick else (10000, 1500, 31)
    c_m = params.value("c_m")  # derived from zeta_m unless set
    seconds = {
        "k_ratio": np.linspace(1.0, 4.0, n_value),
        "epsilon": np.linspace(1.05, 1.95, n_value),
        "c_m": c_m * np.geomspace(0.1, 10.0, n_value),
    }
    t0 = time.perf_counter()
    chart = brakectl.floquet_chart(params, np.geomspace(0.1, 3000.0, n_speed))
    print(f"(a) {n_speed} speeds in {time.perf_counter() - t0:.2f} s; drivetrain modes "
          + ", ".join(f"{f:.1f}" for f in chart.mode_frequencies_hz) + " Hz")
    chart.to_csv(OUT / "fig_floquet_speed.csv")
    maps = {}
    for name, values in seconds.items():
        t0 = time.perf_counter()
        maps[name] = brakectl.floquet_chart(params, np.geomspace(0.1, 3000.0, n_map), name,
                                            values)
        maps[name].to_csv(OUT / f"fig_floquet_{name}.csv")
        print(f"({name}) {n_value} x {n_map} grid in {time.perf_counter() - t0:.2f} s")
    t0 = time.perf_counter()
    shift = brake_shift(params, speeds=np.linspace(4.0, 12.0, 2 if quick else 9),
                        xtol=1e-3 if quick else 1e-9)
    print(f"(e) {shift!r} in {time.perf_counter() - t0:.1f} s")

    with open(OUT / "fig_floquet_tongues.csv", "w", encoding="utf-8", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(["chart", "value", "speed_lo_rad_s", "speed_hi_rad_s", "peak_speed_rad_s",
                    "peak_exponent_1_s", "label", "ratio"])
        for name, ch in (("speed", chart), *maps.items()):
            for t in ch:
                w.writerow([name, "" if t.value is None else repr(t.value), repr(t.speed_lo),
                            repr(t.speed_hi), repr(t.peak_speed), repr(t.peak_exponent),
                            t.label, f"{t.ratio:.5f}"])
    print("tongues over speed (paper preset):")
    for t in chart:
        print(f"  {t.speed_lo:9.3f} .. {t.speed_hi:9.3f} rad/s  peak {t.peak_exponent:9.4g} 1/s "
              f"at {t.peak_speed:9.3f}  {t.label:>16}  (ratio {t.ratio:.4f})")
    with open(OUT / "fig_floquet_brake.csv", "w", encoding="utf-8", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(["speed_rad_s", "tilt_floquet_exponent_1_s", "brake_alone_growth_1_s"])
        w.writerows([repr(float(s)), repr(float(a)), repr(float(b))] for s, a, b in
                    zip(shift.speeds, shift.coupled_growth, shift.alone_growth, strict=True))
        w.writerow([])
        w.writerow(["critical_speed_alone", repr(shift.brake_alone)])
        w.writerow(["critical_speed_coupled", repr(shift.coupled)])

    with plot.style():
        fig, axes = plot.subplots(5, 1, figsize=(plot.A4_WIDTH, 2.2 * plot.A4_WIDTH),
                                  layout="constrained")
        plot_floquet_chart(chart, ax=axes[0])
        for ax, ch in zip(axes[1:4], maps.values(), strict=True):
            plot_floquet_chart(ch, ax=ax)
        plot_brake_shift(shift, ax=axes[4])
        plot.save(fig, str(OUT / "fig_floquet"))
    print(f"wrote {OUT / 'fig_floquet.png'}")


if __name__ == "__main__":
    main()
