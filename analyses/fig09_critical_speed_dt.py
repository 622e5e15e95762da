"""Fig. 9: critical speed against the tilt (rotational) damping d_t, four alphas on one axes.

``paper`` preset (Table 1), alpha in {pi/6, pi/4, pi/3, pi/2}. d_t from 0 to 10 N m s/rad
(201 values plus the nominal 0.1 N m s/rad, refined at every transition, see
``boundary_sweeps``): wide enough that every alpha reaches the damping above which no
crossing is left in the searched speed range 0.01 to 1e4 rad/s. Every crossing is
certified by :func:`brakectl.stability_boundary`; solid: critical speed, dashed:
re-stabilising speed, diamond: the last value with a crossing.

Writes to ``analyses/out/``: ``fig09_critical_speed_dt.png``, ``fig09_critical_speed_dt.csv``
(one row per crossing, or per value with none, for each alpha) and
``fig09_transitions.csv`` (where branches appear or disappear, bracketed to 1e-7).
"""

from __future__ import annotations

import boundary_sweeps as bs
import numpy as np

from brakectl import plot

NAME = "d_t"
VALUES = np.linspace(0.0, 10.0, 201)  # N m s/rad


def main() -> None:
    bs.OUT.mkdir(parents=True, exist_ok=True)
    fig, _, rows, events = bs.overlay_figure(9, NAME, VALUES, symbol="d_t", unit=" N m s/rad",
                                             quantity="tilt damping")
    stem = bs.OUT / "fig09_critical_speed_dt"
    plot.save(fig, stem)
    bs.write_boundaries(f"{stem}.csv", rows, NAME)
    bs.write_transitions(bs.OUT / "fig09_transitions.csv", NAME, events)
    print(f"wrote {stem}.png, .csv and fig09_transitions.csv")


if __name__ == "__main__":
    main()
