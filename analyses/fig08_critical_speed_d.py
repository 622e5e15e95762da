"""Fig. 8: critical speed against the contact (pad) damping d, four alphas on one axes.

``paper`` preset (Table 1), alpha in {pi/6, pi/4, pi/3, pi/2}. d from 0 to 600 N s/m
(121 values plus the nominal 5 N s/m, refined at every transition, see
``boundary_sweeps``): wide enough that every alpha reaches the damping above which no
crossing is left in the searched speed range 0.01 to 1e4 rad/s. Every crossing is
certified by :func:`brakectl.stability_boundary`; solid: critical speed, dashed:
re-stabilising speed, diamond: the last value with a crossing.

Writes to ``analyses/out/``: ``fig08_critical_speed_d.png``, ``fig08_critical_speed_d.csv``
(one row per crossing, or per value with none, for each alpha) and
``fig08_transitions.csv`` (where branches appear or disappear, bracketed to 1e-7).
"""

from __future__ import annotations

import boundary_sweeps as bs
import numpy as np

from brakectl import plot

NAME = "d"
VALUES = np.linspace(0.0, 600.0, 121)  # N s/m


def main() -> None:
    bs.OUT.mkdir(parents=True, exist_ok=True)
    fig, _, rows, events = bs.overlay_figure(8, NAME, VALUES, symbol="d", unit=" N s/m",
                                             quantity="contact damping")
    stem = bs.OUT / "fig08_critical_speed_d"
    plot.save(fig, stem)
    bs.write_boundaries(f"{stem}.csv", rows, NAME)
    bs.write_transitions(bs.OUT / "fig08_transitions.csv", NAME, events)
    print(f"wrote {stem}.png, .csv and fig08_transitions.csv")


if __name__ == "__main__":
    main()
