"""LQR state feedback on the paper brake: one design speed against a speed schedule
(issue 13, design example b).

State feedback ``M = -K x``, ``x = (q1, q2, q1_dot, q2_dot)``, from ``control.lqr`` with the
energy weight ``Q = diag(k_t, k_t, I_D1, I_D2)`` (twice the potential and kinetic energy of
the tilts) and ``R = r I``, ``r = 1e-2 J/(N m)^2``.

- **fixed**: ``K`` designed at ``s0 = 100 rad/s`` and used at every speed;
- **scheduled**: ``K(s)`` designed at each speed, given to ``closed_loop`` as a callable.
  The LQR gain is not a Laurent polynomial in speed (one fit ``K0 + K1/s + s K2 + s^2 K3``
  over 1..1e4 rad/s misses by 38 %), so the schedule is fitted piecewise, one closed loop
  per quarter decade (fit error <= 3e-4 of the largest gain), and each piece is certified
  over its own speeds; the growth rate of the fitted pieces is compared with the exact
  schedule's at every grid speed.

For both: certified closed-loop crossings (fixed: 0.01..1e4 rad/s; scheduled: 1..1e4 rad/s,
the fitted range), largest growth rate over speed against the open loop, RMS moments for
white-noise disturbance moments of intensity ``W = 5e-5 N^2 m^2 s`` on each tilt, and
loop-at-a-time disk margins.

Writes ``analyses/out/fig_feedback_lqr.png``, ``fig_feedback_lqr_growth.csv`` (speed, open,
fixed, scheduled, exact schedule) and ``fig_feedback_lqr_performance.csv`` (design, speed,
actuator, RMS moment, margins).
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

import brakectl
from brakectl import plot
from brakectl.feedback.designs import lqr_gain
from brakectl.plot.feedback import plot_growth_rates, plot_performance

OUT = Path(__file__).resolve().parent / "out"
STATES = ("q1", "q2", "q1_dot", "q2_dot")
S0 = 100.0  # rad/s, design speed of the fixed gain
W = 5e-5
SPEEDS = np.geomspace(1.0, 1e4, 200)
EDGES = np.geomspace(1.0, 1e4, 17)  # rad/s: the schedule's pieces, a quarter decade each
PERF_SPEEDS = np.geomspace(1.0, 1e4, 9)


def _stack(parts):
    """One LoopPerformance from single-speed ones (the schedule's pieces)."""
    import dataclasses

    fields = {f.name: getattr(parts[0], f.name) for f in dataclasses.fields(parts[0])}
    for name, value in fields.items():
        if isinstance(value, np.ndarray):
            fields[name] = np.concatenate([getattr(p, name) for p in parts])
    return type(parts[0])(**fields)


def main(out: Path = OUT) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    params = brakectl.preset("paper")
    fixed = brakectl.closed_loop(params, lqr_gain(params, S0), sensors=STATES)
    edges = EDGES
    pieces = [brakectl.closed_loop(params, lambda s: lqr_gain(params, s), sensors=STATES,
                                   schedule_range=(a, b))
              for a, b in zip(edges[:-1], edges[1:], strict=True)]
    cs_fixed = brakectl.critical_speeds(fixed, (0.01, 1e4))
    cs_pieces = [brakectl.critical_speeds(pc, pc.schedule_range) for pc in pieces]
    which = np.clip(np.searchsorted(edges, SPEEDS, side="right") - 1, 0, len(pieces) - 1)
    growth = {"open": brakectl.pole_map(params, SPEEDS).growth_rate.max(axis=1),
              "fixed": brakectl.pole_map(fixed, SPEEDS).growth_rate.max(axis=1),
              "scheduled": np.array([pieces[i].poles(s).real.max()
                                     for i, s in zip(which, SPEEDS, strict=True)])}
    exact = []
    for s in SPEEDS:  # the exact schedule, speed by speed
        P = brakectl.brake_system(params, s)
        exact.append(np.linalg.eigvals(P.A - P.B @ lqr_gain(params, s)).real.max())
    growth["exact schedule"] = np.array(exact)
    with open(out / "fig_feedback_lqr_growth.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["speed_rad_s", *(f"{k.replace(' ', '_')}_growth_1_s" for k in growth)])
        w.writerows(zip(SPEEDS, *growth.values(), strict=True))
    perf_pieces = np.clip(np.searchsorted(edges, PERF_SPEEDS, side="right") - 1, 0,
                          len(pieces) - 1)
    parts = [brakectl.loop_performance(pieces[i], [s], intensity=W)
             for i, s in zip(perf_pieces, PERF_SPEEDS, strict=True)]
    perfs = {"fixed": brakectl.loop_performance(fixed, PERF_SPEEDS, intensity=W),
             "scheduled": _stack(parts)}
    with open(out / "fig_feedback_lqr_performance.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["design", "speed_rad_s", "actuator", "rms_moment_n_m", "disk_margin"])
        for name, perf in perfs.items():
            for k, s in enumerate(perf.speeds):
                for i, a in enumerate(perf.actuators):
                    w.writerow([name, s, a, perf.rms_moment[k, i], perf.disk_margin[k, i]])

    with plot.style():
        fig, axes = plot.subplots(1, 3, figsize=(plot.A4_WIDTH * 1.4, 0.45 * plot.A4_WIDTH))
        ax = plot_growth_rates(SPEEDS, growth, ax=axes[0], linestyles=("-", "-", "--", ":"))
        ax.set_title(f"LQR at {S0:g} rad/s vs scheduled", fontsize="small")
        for ax, (name, perf) in zip(axes[1:], perfs.items(), strict=True):
            plot_performance(perf, ax=ax)
            ax.set_title(f"{name}: disk margins, RMS moment (W = {W:g})", fontsize="small")
        plot.save(fig, str(out / "fig_feedback_lqr"))
    summary = {
        "fixed_gain": lqr_gain(params, S0).round(4).tolist(),
        "fixed_crossings": cs_fixed.summary,
        "scheduled_fit_error": max(pc.fit_error for pc in pieces),
        "scheduled_crossings": "; ".join(sorted({c.summary.split(":")[-1].strip()
                                                 for c in cs_pieces})),
        "scheduled_pieces_without_crossing": sum(not c.crossings for c in cs_pieces),
        "fit_vs_exact_growth_max_diff": float(np.max(np.abs(growth["scheduled"]
                                                            - growth["exact schedule"]))),
        "fixed_rms_max": float(np.max(perfs["fixed"].rms_moment)),
        "scheduled_rms_max": float(np.max(perfs["scheduled"].rms_moment)),
        "fixed_disk_margin_min": float(np.nanmin(perfs["fixed"].disk_margin)),
        "scheduled_disk_margin_min": float(np.nanmin(perfs["scheduled"].disk_margin)),
    }
    for k, v in summary.items():
        print(f"{k}: {v}")
    return summary


if __name__ == "__main__":
    main()
