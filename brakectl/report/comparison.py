"""The paper's claims about the brake, checked against this model for a parameter set.

The paper-vs-model comparison of ``analyses/README.md`` is written for the ``paper``
preset and lives in the source repository only. A report is built for any parameter
file from an installed package, so it does not copy that text: each claim of the
paper (stated here, with its figure) is recomputed for the report's parameters, and
the verdict follows from the numbers.

Examples
--------
>>> import brakectl
>>> from brakectl.report.comparison import paper_comparison
>>> rows = paper_comparison(brakectl.preset("paper"))
>>> rows[0].source, rows[0].verdict
('Fig. 7, 11', 'reproduced')
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from brakectl.models.params import Params
from brakectl.stability.critical_speed import critical_speeds

ALPHAS = (math.pi / 6, math.pi / 4, math.pi / 3, math.pi / 2)
TREND_TOL = 0.01
"""A step against a claimed trend smaller than this (relative) still counts as the trend."""
TABLE4_HZ = (0.0, 94.0, 545.0, 580.0, 598.0, 729.0, 846.0, 2078.0)
"""Eigenfrequencies of the coupled system as printed in the paper's Table 4 (Hz)."""


@dataclass(frozen=True)
class ClaimCheck:
    """One claim of the paper with the model's numbers and a verdict.

    Attributes
    ----------
    source : str
        Where the paper makes it (figure or table).
    claim : str
        The claim, in the paper's sense.
    model : str
        What this model gives, with numbers.
    verdict : {"reproduced", "not reproduced", "differs"}
    """

    source: str
    claim: str
    model: str
    verdict: str


def _crit(params: Params, speed_range) -> float:
    """Lowest destabilising speed (inf: stable throughout the range)."""
    c = critical_speeds(params, speed_range).critical_speed
    return math.inf if c is None else c


def _speed_text(c: float) -> str:
    return f"{c:.4g} rad/s" if math.isfinite(c) else "stable in range"


def _trend(params, name, values, speed_range, stabilising: bool, claim, source):
    crit = [_crit(params.with_value(name, v), speed_range) for v in values]
    text = ", ".join(f"{name} = {v:.3g}: {_speed_text(c)}" for v, c in zip(values, crit,
                                                                        strict=True))
    # a trend holds when no step goes against it by more than TREND_TOL (a flat tail, such
    # as the critical speed over k above 1e7 N/m, which wiggles by 0.05 %, does not count)
    steps = list(zip(crit, crit[1:], strict=False))
    rising = all(b >= a * (1 - TREND_TOL) for a, b in steps) and crit[-1] > crit[0]
    falling = all(b <= a * (1 + TREND_TOL) for a, b in steps) and crit[-1] < crit[0]
    ok = rising if stabilising else falling
    word = ("rises" if rising else "falls" if falling
            else "does not change" if len(set(crit)) == 1 else "is not monotonic")
    return ClaimCheck(source, claim, f"critical speed {word}: {text}",
                      "reproduced" if ok else "not reproduced")


def paper_comparison(params: Params, speed_range=(0.01, 1e4),
                     modal_frequencies_hz=None) -> list[ClaimCheck]:
    """The paper's claims on the brake's stability, recomputed for ``params``.

    Parameters
    ----------
    params : Params
    speed_range : (float, float)
        Range searched for critical speeds (rad/s).
    modal_frequencies_hz : sequence of float, optional
        The coupled model's eigenfrequencies (e.g. ``modal_table(...).frequency_hz``);
        when given, a row compares them with the paper's Table 4.

    Returns
    -------
    list of ClaimCheck
    """
    rows = []
    if params.model == "four_contact":
        alpha = np.array(ALPHAS)
        rows.append(_trend(params, "alpha", alpha, speed_range, False,
                           "the zone of stability grows as the phase angle alpha decreases",
                           "Fig. 7, 11"))
    rows.append(_trend(params, "k", np.array([1e5, 1e6, 1e7, 1e8]), speed_range, False,
                       "the critical speed increases for a low contact stiffness k", "Fig. 7"))
    rows.append(_trend(params, "d", np.array([0.0, 5.0, 50.0, 500.0]), speed_range, True,
                       "increasing the pad damping d stabilises", "Fig. 8"))
    rows.append(_trend(params, "d_t", np.array([0.01, 0.1, 1.0, 10.0]), speed_range, True,
                       "increasing the rotational damping d_t stabilises", "Fig. 9"))
    mu = np.array([0.1, 0.3, 0.6])
    crit = [_crit(params.with_value("mu", m), speed_range) for m in mu]
    spread = (max(crit) - min(crit)) / min(crit)
    rows.append(ClaimCheck(
        "Fig. 10", "the critical speed is sensitive to the friction coefficient mu",
        ", ".join(f"mu = {m:.2g}: {_speed_text(c)}" for m, c in zip(mu, crit, strict=True))
        + f" (spread {100 * spread:.0f} %, rising with mu)" * (crit[-1] > crit[0]),
        "reproduced" if spread > 0.05 else "not reproduced"))
    if modal_frequencies_hz is not None:
        f = np.sort(np.asarray(modal_frequencies_hz, dtype=float))
        rows.append(ClaimCheck(
            "Table 4", "eigenfrequencies " + ", ".join(f"{x:g}" for x in TABLE4_HZ) + " Hz",
            "eigenfrequencies " + ", ".join(f"{x:.0f}" for x in f) + " Hz; with these brake "
            "parameters the disc-tilt modes sit near sqrt(k_t/I_D1)/2pi = "
            f"{math.sqrt(params.brake.k_t / params.brake.I_D1) / (2 * math.pi):.0f} Hz, so "
            "Table 4 cannot be matched as printed (docs/model.md)",
            "differs"))
    return rows
