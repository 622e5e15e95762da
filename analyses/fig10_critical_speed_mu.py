"""Fig. 10: critical speed against the friction coefficient mu, four alphas on one axes.

``paper`` preset (Table 1), alpha in {pi/6, pi/4, pi/3, pi/2}, and for contrast the
two-contact model of Fig. 6-b (``two_contact`` preset, one contact per disc face). mu from
0 to 1 (201 values plus the nominal 0.3, refined at every transition, see
``boundary_sweeps``); speeds searched from 0.01 to 1e4 rad/s at every value. Every crossing
is certified by :func:`brakectl.stability_boundary`; solid: critical speed, dashed:
re-stabilising speed, diamond: the last value with a crossing.

Writes to ``analyses/out/``: ``fig10_critical_speed_mu.png``, ``fig10_critical_speed_mu.csv``
(one row per crossing, or per value with none, for each model and alpha) and
``fig10_transitions.csv`` (where branches appear or disappear, bracketed to 1e-7).
"""

from __future__ import annotations

import boundary_sweeps as bs
import numpy as np

from brakectl import plot

NAME = "mu"
VALUES = np.linspace(0.0, 1.0, 201)  # -


def main() -> None:
    bs.OUT.mkdir(parents=True, exist_ok=True)
    fig, _, rows, events = bs.overlay_figure(10, NAME, VALUES, symbol="μ", unit="",
                                             quantity="friction coefficient",
                                             two_contact=True, ylim=(0.5, None))
    stem = bs.OUT / "fig10_critical_speed_mu"
    plot.save(fig, stem)
    bs.write_boundaries(f"{stem}.csv", rows, NAME)
    bs.write_transitions(bs.OUT / "fig10_transitions.csv", NAME, events)
    print(f"wrote {stem}.png, .csv and fig10_transitions.csv")


if __name__ == "__main__":
    main()
