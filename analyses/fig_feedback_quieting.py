"""A squealing brake quieted when the controller switches on (issue 13, item 4).

The coupled brake-gear model (paper preset) at 100 rad/s, where the open brake squeals
(growth rate 12.8 1/s, 1.75 kHz), seeded by ``q1(0) = 1e-5 rad``. At ``t = 0.3 s`` velocity
feedback ``M = -g q_dot`` on both tilts switches on, ``g`` = 10 N m s/rad (twice the
smallest uniform gain that is stable up to 1000 rad/s, 4.6), without a moment limit and
with actuator saturation at 20 N m and at 5 N m. When the squeal has grown to a tilt-rate
amplitude ``a`` (3.7 rad/s at switch-on), a limit ``M_max`` acts like the gain
``4 M_max / (pi a)`` (describing function): 6.9 N m s/rad for 20 N m, above the 4.07
needed at 100 rad/s, so the squeal decays; 1.7 for 5 N m, below it, so it keeps growing.
The controller runs in the CasADi right-hand side of the coupled model
(``brakectl.simulate_closed_loop``).

Writes ``analyses/out/fig_feedback_quieting.png`` and ``fig_feedback_quieting.csv``
(t, q1 and the applied M1 of each run, every 10th sample).
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

import brakectl
from brakectl import plot

OUT = Path(__file__).resolve().parent / "out"
SPEED = 100.0
DURATION = 0.6
SWITCH_ON = 0.3
GAIN = 10.0
SATURATIONS = (20.0, 5.0)  # N m


def main(out: Path = OUT) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    params = brakectl.preset("paper")
    loop = brakectl.closed_loop(params, GAIN * np.eye(2), sensors=("q1_dot", "q2_dot"))
    runs = {"unlimited": brakectl.simulate_closed_loop(loop, SPEED, DURATION,
                                                        switch_on=SWITCH_ON)}
    for limit in SATURATIONS:
        runs[f"saturated at {limit:g} N m"] = brakectl.simulate_closed_loop(
            loop, SPEED, DURATION, switch_on=SWITCH_ON, saturation=limit)
    with plot.style():
        fig, axes = plot.subplots(len(runs), 1, figsize=(plot.A4_WIDTH, 0.9 * plot.A4_WIDTH),
                                  sharex=True)
        for ax, run in zip(axes, runs.values(), strict=True):
            run.plot(ax=ax)
            limit = "" if run.saturation is None else f", |M| <= {run.saturation:g} N m"
            ax.set_title(f"{SPEED:g} rad/s, g = {GAIN:g} N m s/rad from t = {SWITCH_ON:g} s"
                         f"{limit}", fontsize="small")
        plot.save(fig, str(out / "fig_feedback_quieting"))
    t = runs["unlimited"].time
    with open(out / "fig_feedback_quieting.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["time_s", *(f"{col}_{name.replace(' ', '_')}" for name in runs
                             for col in ("q1_rad", "M1_n_m"))])
        cols = [t]
        for run in runs.values():
            cols += [run.response.state("q1"), run.moments[:, 0]]
        w.writerows(np.column_stack(cols)[::10])
    summary = {}
    for name, run in runs.items():
        q1 = np.abs(run.response.state("q1"))
        before = q1[(t > SWITCH_ON - 0.02) & (t <= SWITCH_ON)].max()
        end = q1[t > DURATION - 0.02].max()
        summary[name] = {"q1_peak_before_rad": float(before), "q1_peak_end_rad": float(end),
                         "rms_M_after_N_m": run.rms_moment(SWITCH_ON).tolist(),
                         "peak_M_N_m": float(np.abs(run.moments).max())}
        print(f"{name}: |q1| {before:.3g} rad before switch-on, {end:.3g} rad at the end; "
              f"RMS moment after {np.round(run.rms_moment(SWITCH_ON), 4).tolist()} N m, "
              f"peak {np.abs(run.moments).max():.3g} N m")
    return summary


if __name__ == "__main__":
    main()
