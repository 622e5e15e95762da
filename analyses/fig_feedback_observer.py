"""Output feedback from one rim sensor with an observer (issue 13, design example c).

Sensor: the axial displacement ``w_rim`` of the disc at the contact radius, 45 deg between
the d1 and d2 axes (an eddy-current probe), white noise of intensity ``V = 5e-19 m^2 s``
(0.1 µm RMS in a 0-10 kHz band). Controller: the LQR gain of ``fig_feedback_lqr.py``
(energy weight, ``r = 1e-2``, designed at 100 rad/s) acting on a Kalman estimate
(``control.lqe``, process noise: white moments of intensity ``W = 5e-5 N^2 m^2 s`` on each
tilt), all designed at 100 rad/s:

- **full state**: ``M = -K x`` (every state measured);
- **observer, fixed**: ``M = -K xh`` with the observer of the 100 rad/s model at every speed;
- **observer, scheduled**: ``K(s)`` and ``L(s)`` designed at every speed, fitted per quarter
  decade over 1..1e4 rad/s (each piece certified over its own speeds; the largest fit error
  is printed).

For each: certified crossings, the largest growth rate over speed against the open loop,
RMS moments for the process noise and loop-at-a-time disk margins where the loop is stable.

Writes ``analyses/out/fig_feedback_observer.png``, ``fig_feedback_observer_growth.csv``
and ``fig_feedback_observer_performance.csv``.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

import brakectl
from brakectl import plot
from brakectl.feedback.designs import lqr_gain, observer_controller
from brakectl.plot.feedback import plot_growth_rates

OUT = Path(__file__).resolve().parent / "out"
STATES = ("q1", "q2", "q1_dot", "q2_dot")
S0 = 100.0
PHI = math.pi / 4
W, V = 5e-5, 5e-19
SPEEDS = np.geomspace(1.0, 1e4, 200)
EDGES = np.geomspace(1.0, 1e4, 17)  # rad/s: the schedule's pieces, a quarter decade each
PERF_SPEEDS = np.geomspace(10.0, 300.0, 6)  # where the fixed observer loop is stable


def _observer(params, speed):
    return observer_controller(params, speed, lqr_gain(params, speed), "w_rim",
                               process_noise=W, sensor_noise=V, rim_angle=PHI)


def main(out: Path = OUT) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    params = brakectl.preset("paper")
    full = brakectl.closed_loop(params, lqr_gain(params, S0), sensors=STATES)
    fixed = brakectl.closed_loop(params, _observer(params, S0), rim_angle=PHI)
    edges = EDGES
    pieces = [brakectl.closed_loop(params, lambda s: _observer(params, s), rim_angle=PHI,
                                   schedule_range=(a, b))
              for a, b in zip(edges[:-1], edges[1:], strict=True)]
    crossings = {"full state": brakectl.critical_speeds(full, (0.01, 1e4)).summary,
                 "observer, fixed": brakectl.critical_speeds(fixed, (0.01, 1e4)).summary,
                 "observer, scheduled": "; ".join(
                     f"{pc.schedule_range[0]:.3g}..{pc.schedule_range[1]:.3g}: "
                     + brakectl.critical_speeds(pc, pc.schedule_range).summary.split(":")[-1]
                     .strip() for pc in pieces)}
    which = np.clip(np.searchsorted(edges, SPEEDS, side="right") - 1, 0, len(pieces) - 1)
    growth = {"open loop": brakectl.pole_map(params, SPEEDS).growth_rate.max(axis=1),
              "full state": brakectl.pole_map(full, SPEEDS).growth_rate.max(axis=1),
              "observer, fixed": brakectl.pole_map(fixed, SPEEDS).growth_rate.max(axis=1),
              "observer, scheduled": np.array([pieces[i].poles(s).real.max()
                                               for i, s in zip(which, SPEEDS, strict=True)])}
    with open(out / "fig_feedback_observer_growth.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["speed_rad_s", *(k.replace(", ", "_").replace(" ", "_") + "_growth_1_s"
                                     for k in growth)])
        w.writerows(zip(SPEEDS, *growth.values(), strict=True))
    perfs = {"full state": brakectl.loop_performance(full, PERF_SPEEDS, intensity=W),
             "observer, fixed": brakectl.loop_performance(fixed, PERF_SPEEDS, intensity=W)}
    with open(out / "fig_feedback_observer_performance.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["design", "speed_rad_s", "actuator", "stable", "rms_moment_n_m",
                    "disk_margin"])
        for name, perf in perfs.items():
            for k, s in enumerate(perf.speeds):
                for i, a in enumerate(perf.actuators):
                    w.writerow([name, s, a, perf.stable[k], perf.rms_moment[k, i],
                                perf.disk_margin[k, i]])
    with plot.style():
        fig, axes = plot.subplots(1, 2, figsize=(plot.A4_WIDTH, 0.45 * plot.A4_WIDTH))
        ax = plot_growth_rates(SPEEDS, growth, ax=axes[0], linestyles=("-", "-", "-", "--"))
        ax.set_title("one rim sensor + observer vs full state", fontsize="small")
        ax = axes[1]
        for (name, perf), col in zip(perfs.items(), plot.PALETTE, strict=False):
            ax.plot(perf.speeds, perf.disk_margin.min(axis=1), color=col, marker="o", ms=3,
                    label=f"{name}: disk margin")
            ax.plot(perf.speeds, perf.rms_moment.max(axis=1) / 0.05, color=col, ls="--",
                    label=f"{name}: RMS moment / 0.05 N m")
        ax.set_xscale("log")
        ax.set_xlabel("disc speed Ω (rad/s)")
        ax.set_ylabel("disk margin; RMS moment / 0.05 N m")
        ax.legend(fontsize="x-small")
        ax.set_title(f"effort (W = {W:g}) and margins, 10..300 rad/s", fontsize="small")
        plot.save(fig, str(out / "fig_feedback_observer"))
    summary = {f"crossings ({k})": v for k, v in crossings.items()}
    summary["scheduled_fit_error"] = max(pc.fit_error for pc in pieces)
    for name, perf in perfs.items():
        summary[f"rms_max ({name})"] = float(np.max(perf.rms_moment))
        summary[f"disk_margin_min ({name})"] = float(np.nanmin(perf.disk_margin))
    for k, v in summary.items():
        print(f"{k}: {v}")
    return summary


if __name__ == "__main__":
    main()
