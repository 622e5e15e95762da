"""Velocity feedback ``M = -g q_dot`` on the paper brake (issue 13, design example a).

Sensors: the tilt rates ``q1_dot, q2_dot``; actuators: the moments ``M1, M2``; the gain
``g`` (N m s/rad) is the same on both loops unless a pattern is given.

1. Certified closed-loop crossings over 0.01..1e4 rad/s against ``g`` (40 log-spaced gains
   0.01..10): the critical speed rises with ``g``, a re-stabilising branch falls from the top
   of the range, and the unstable window closes at a fold.
2. The smallest gain that removes squeal up to 1000 rad/s (``smallest_velocity_gain``,
   IPOPT on the crossing equations, certified), for the uniform pattern and for patterns
   ``(cos theta, sin theta)``, theta = 0..90 deg: the smallest gain vector (2-norm).
3. For the uniform smallest gain (plus 1 %): certified crossings with a first-order
   actuator lag of 10, 30 and 100 us (``fig_feedback_velocity_lag.csv``); open- against
   closed-loop largest growth rate over speed, RMS moment per actuator for white-noise
   disturbance moments of intensity ``W = 5e-5 N^2 m^2 s`` on each tilt (1 N m RMS in a
   0-10 kHz band), and the loop-at-a-time disk margins over speed.

Writes to ``analyses/out/``: ``fig_feedback_velocity.png`` and ``fig_feedback_velocity_loci.png``
(root loci over speed, open and closed loop, with ``..._poles_open.csv`` and
``..._poles_closed.csv``: ``PoleMap.to_csv``); ``fig_feedback_velocity_boundary.csv``
(g, crossings), ``fig_feedback_velocity_patterns.csv`` (theta, gains, speed, kind, certified),
``fig_feedback_velocity_performance.csv`` (speed, actuator, RMS moment, margins),
``fig_feedback_velocity_growth.csv`` (speed, open- and closed-loop largest growth rate).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
from scipy.optimize import minimize_scalar

import brakectl
from brakectl import plot
from brakectl.plot.feedback import plot_performance, plot_pole_maps

OUT = Path(__file__).resolve().parent / "out"
RATES = ("q1_dot", "q2_dot")
RANGE = (0.01, 1e4)
TARGET = (0.01, 1000.0)
W = 5e-5  # N^2 m^2 s: 1 N m RMS in 0..10 kHz (two-sided PSD W over +-10 kHz)
SPEEDS = np.geomspace(1.0, 1e4, 400)
GAINS = np.geomspace(0.01, 10.0, 40)  # N m s/rad
ANGLES = np.linspace(0.0, 90.0, 7)  # deg, gain patterns (cos, sin)
REFINE_TOL = 0.2  # deg: bounded Brent refinement of the best pattern angle (None: skip)
PERF_SPEEDS = np.geomspace(1.0, 1e4, 17)
LAGS = (1e-5, 3e-5, 1e-4)  # s: first-order actuator time constants tried on the design


def main(out: Path = OUT) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    params = brakectl.preset("paper")
    loop = brakectl.closed_loop(params, np.eye(2), sensors=RATES)
    boundary = brakectl.stability_boundary(loop, "gain", GAINS, speed_range=RANGE)
    boundary.to_csv(out / "fig_feedback_velocity_boundary.csv")

    uniform = brakectl.smallest_velocity_gain(params, TARGET)
    rows, best = [], None

    def norm_at(deg: float) -> float:
        nonlocal best
        th = math.radians(deg)
        r = brakectl.smallest_velocity_gain(params, TARGET, direction=(math.cos(th),
                                                                        math.sin(th)))
        norm = float(np.linalg.norm(r.gains))
        rows.append([deg, *r.gains, norm, r.speed, r.active, r.certified])
        if r.certified and (best is None or norm < best[1]):
            best = (deg, norm, r)
        return norm if r.certified else math.inf

    for deg in ANGLES:
        norm_at(float(deg))
    if REFINE_TOL is not None:  # the best angle between its grid neighbours (bounded Brent)
        step = float(ANGLES[1] - ANGLES[0])
        minimize_scalar(norm_at, bounds=(max(best[0] - step, 0.0), min(best[0] + step, 90.0)),
                        method="bounded", options={"xatol": REFINE_TOL})
    rows.sort()
    with open(out / "fig_feedback_velocity_patterns.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["theta_deg", "g1_n_m_s_rad", "g2_n_m_s_rad", "norm_n_m_s_rad",
                    "limiting_speed_rad_s", "kind", "certified"])
        w.writerows(rows)

    design = brakectl.closed_loop(params, 1.01 * uniform.scale * np.eye(2), sensors=RATES)
    certified = brakectl.critical_speeds(design, RANGE)
    open_map = brakectl.pole_map(params, SPEEDS)
    closed_map = brakectl.pole_map(design, SPEEDS)
    with open(out / "fig_feedback_velocity_growth.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["speed_rad_s", "open_loop_growth_1_s", "closed_loop_growth_1_s"])
        w.writerows(zip(SPEEDS, open_map.growth_rate.max(axis=1),
                        closed_map.growth_rate.max(axis=1), strict=True))
    lagged = {tau: brakectl.critical_speeds(
        brakectl.closed_loop(params, 1.01 * uniform.scale * np.eye(2), sensors=RATES,
                             actuator_lag=tau), RANGE) for tau in LAGS}
    with open(out / "fig_feedback_velocity_lag.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["actuator_lag_s", "speed_rad_s", "direction", "frequency_hz"])
        for tau, r in lagged.items():
            w.writerows([tau, c.speed, c.direction, c.frequency_hz] for c in r.crossings)
    open_map.to_csv(out / "fig_feedback_velocity_poles_open.csv")
    closed_map.to_csv(out / "fig_feedback_velocity_poles_closed.csv")
    with plot.style():  # root loci over speed, open and closed loop
        fig, axes = plot.subplots(1, 2, figsize=(plot.A4_WIDTH, 0.42 * plot.A4_WIDTH),
                                  sharey=True)
        open_map.plot(ax=axes[0])
        axes[0].set_title("open loop", fontsize="small")
        closed_map.plot(ax=axes[1])
        axes[1].set_title(f"g = {1.01 * uniform.scale:.4g} N m s/rad", fontsize="small")
        plot.save(fig, str(out / "fig_feedback_velocity_loci"))
    perf = brakectl.loop_performance(design, PERF_SPEEDS, intensity=W)
    perf.to_csv(out / "fig_feedback_velocity_performance.csv")

    with plot.style():
        fig, axes = plot.subplots(2, 2, figsize=(plot.A4_WIDTH, 0.8 * plot.A4_WIDTH))
        ax = boundary.plot(ax=axes[0, 0])
        ax.axhline(TARGET[1], color="0.5", ls=":", lw=1)
        ax.axvline(uniform.scale, color="0.3", ls=":", lw=1)
        ax.set_xlabel("velocity-feedback gain g (N m s/rad)")
        ax.set_title(f"(a) crossings against g; squeal-free to 1000 rad/s from "
                     f"g = {uniform.scale:.4g}", fontsize="small")
        plot_pole_maps(open_map, closed_map, ax=axes[0, 1],
                       labels=("open loop", f"g = {1.01 * uniform.scale:.3g}"))
        axes[0, 1].set_title("(b) largest growth rate over speed", fontsize="small")
        plot_performance(perf, ax=axes[1, 0])
        axes[1, 0].set_title(f"(c) disk margins; RMS moment for W = {W:g} N² m² s",
                             fontsize="small")
        th = np.array([r[0] for r in rows])
        ax = axes[1, 1]
        ax.plot(th, [r[3] for r in rows], marker="o", ms=3)
        ax.set_xlabel("pattern angle θ (deg): g = t (cos θ, sin θ)")
        ax.set_ylabel("smallest |g| (N m s/rad)")
        ax.set_yscale("log")
        ax.set_title(f"(d) stable to 1000 rad/s: best θ = {best[0]:.1f} deg, "
                     f"|g| = {best[1]:.4g}",
                     fontsize="small")
        plot.save(fig, str(out / "fig_feedback_velocity"))
    summary = {"uniform_gain": uniform.scale, "uniform_kind": uniform.active,
               "uniform_speed": uniform.speed, "uniform_certified": uniform.certified,
               "best_theta_deg": best[0], "best_gains": best[2].gains.tolist(),
               "best_norm": best[1], "design_summary": certified.summary,
               "rms_moment_max": float(np.max(perf.rms_moment)),
               "disk_margin_min": float(np.nanmin(perf.disk_margin)),
               **{f"with actuator lag {tau:g} s": r.summary for tau, r in lagged.items()}}
    for k, v in summary.items():
        print(f"{k}: {v}")
    return summary


if __name__ == "__main__":
    main()
