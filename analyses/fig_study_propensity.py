"""Squeal propensity of the paper's brake under a production-like scatter.

``paper`` preset (Table 1), 4096 samples of a scrambled Sobol' design (seed 1) of the scatter
below, each certified by :func:`brakectl.study` (every crossing in 0.01..1e4 rad/s), run on
the default local dask cluster (one worker process per core). The scatter magnitudes are
**assumptions of this project** (the paper gives nominal values only), chosen as the spread an
NVH engineer would put on a production brake:

* friction coefficient ``mu`` uniform 0.25..0.35 (the nominal 0.3 +- 17 %: pad batch, wear,
  temperature and humidity move a pad's friction coefficient by this much in service);
* contact stiffness ``k`` lognormal, median 6e6 N/m, sigma 0.15 (about +-15 %: pad
  compressibility scatter between batches);
* contact damping ``d`` lognormal, median 5 N s/m, sigma 0.3 (damping is the least certain
  parameter of a brake model);
* phase angle ``alpha`` normal, mean 30 deg, std 1 deg, truncated to 27..33 deg (pad
  geometry tolerance);
* tilt stiffness ``k_t`` normal, mean 1.88e7 N m/rad, std 5 %, truncated at +-20 %.

Operating speeds: 141 evenly spaced in 1..15 rad/s (the nominal brake loses stability at
6.66 rad/s).

Writes to ``analyses/out/``: ``fig_study_propensity.png`` (propensity with its 95 % Wilson
band, tornado chart of Spearman's rho, critical speed against the strongest parameter),
``fig_study_propensity.csv`` (propensity per speed), ``fig_study_rank_correlation.csv`` and the
study itself, ``fig_study_propensity.nc``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

import brakectl
from brakectl import plot
from brakectl.studies.scatter import scatter_from_dict

OUT = Path(__file__).resolve().parent / "out"
K_T = 1.88e7
SCATTER = {
    "sampling": {"method": "sobol", "n": 4096, "seed": 1},
    "scatter": {"brake": {
        "mu": {"dist": "uniform", "low": 0.25, "high": 0.35},
        "k": {"dist": "lognormal", "median": 6e6, "sigma": 0.15},
        "d": {"dist": "lognormal", "median": 5.0, "sigma": 0.3},
        "alpha": {"dist": "normal", "mean": "30 deg", "std": "1 deg", "low": "27 deg",
                  "high": "33 deg"},
        "k_t": {"dist": "normal", "mean": K_T, "std": 0.05 * K_T, "low": 0.8 * K_T,
                "high": 1.2 * K_T},
    }},
}
SPEEDS = np.linspace(1.0, 15.0, 141)


def main(n: int = 4096, client=None, out: Path = OUT) -> None:
    out.mkdir(parents=True, exist_ok=True)
    scatter = scatter_from_dict(SCATTER, source="fig_study_propensity.py")
    ds = brakectl.study(brakectl.preset("paper"), scatter, SPEEDS, n=n, client=client,
                        out=out / "fig_study_propensity.nc")
    p = brakectl.propensity(ds)
    s = brakectl.rank_correlation(ds)
    p.to_csv(out / "fig_study_propensity.csv")
    s.to_csv(out / "fig_study_rank_correlation.csv")
    fig, axes = plot.subplots(1, 3, figsize=(plot.A4_WIDTH * 1.5, 3.4), layout="constrained")
    axes[0].axvline(6.658, color="k", lw=0.8, ls="--", label="nominal critical speed")
    p.plot(ax=axes[0])
    s.plot(ax=axes[1])
    s.plot_scatter(ax=axes[2])
    if s.strongest == "alpha":
        plot.degree_ticks(axes[2], "x", step=1.0)
    plot.save(fig, str(out / "fig_study_propensity"))
    half = p.speeds[np.argmin(np.abs(p.fraction - 0.5))]
    cs = ds.critical_speed.values[ds.status.values == "ok"]
    print(f"{p.n_ok} of {ds.sizes['sample']} samples certified; propensity 50 % at "
          f"{half:.3g} rad/s; critical speed 5-95 %: {np.percentile(cs, 5):.3g}.."
          f"{np.percentile(cs, 95):.3g} rad/s; strongest: {s.strongest} "
          f"(rho {s.rho[0]:+.2f})")
    assert math.isfinite(half)


if __name__ == "__main__":
    main()
