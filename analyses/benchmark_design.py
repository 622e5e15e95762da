"""Benchmark: the crossing NLP against a derivative-free optimiser over certified speeds.

Two design problems on the paper's brake, each solved twice:

* ``brakectl.worst_case`` / ``brakectl.optimize`` (multi-start IPOPT on the crossing
  equations, answer certified by ``critical_speeds``);
* what a user would write otherwise: ``scipy.optimize.differential_evolution`` (seed 0,
  ``tol=1e-10``, L-BFGS-B polish) on the certified ``critical_speeds(...).critical_speed``
  (a design stable over the whole range counts as the range's upper end).

Problems: the lowest critical speed for ``mu`` in [0.27, 0.33], ``I_D1`` in [0.144, 0.176]
(an interior minimum), and the highest for ``alpha`` in [15, 90] deg, ``d`` in [1, 20] N s/m,
``k`` in [3e6, 1.2e7] N/m (a corner). Both are timed the same way (best of 3 runs, one
process); printed: optimum, its difference, time, model evaluations (certified
``critical_speeds`` calls; for the NLP also its IPOPT iterations) and the time ratio.
"""

from __future__ import annotations

import math
import time

from scipy.optimize import differential_evolution

import brakectl

RUNS = 3
SAME = 1e-10
"""Relative difference of two optima counted as the same (both are certified speeds)."""
CASES = (
    ("worst case", "min", {"mu": (0.27, 0.33), "I_D1": (0.144, 0.176)}),
    ("best design", "max", {"alpha": (math.radians(15), math.radians(90)), "d": (1.0, 20.0),
                            "k": (3e6, 1.2e7)}),
)


def _best_of(fn):
    best, out = math.inf, None
    for _ in range(RUNS):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def _de(params, sense, box):
    names = list(box)
    hi_speed = 1e4
    count = [0]

    def f(x):
        count[0] += 1
        p = params
        for k, v in zip(names, x, strict=True):
            p = p.with_value(k, float(v))
        s = brakectl.critical_speeds(p).critical_speed
        s = hi_speed if s is None else s
        return s if sense == "min" else -s

    res = differential_evolution(f, [box[k] for k in names], seed=0, tol=1e-10, polish=True)
    return abs(res.fun), dict(zip(names, res.x, strict=True)), count[0]


def main() -> None:
    params = brakectl.preset("paper")
    print(f"{'problem':<12} {'method':<22} {'optimum (rad/s)':>17} {'time (s)':>9} "
          f"{'evaluations':>24}")
    for name, sense, box in CASES:
        def nlp(sense=sense, box=box):
            if sense == "min":
                return brakectl.worst_case(params, box)
            return brakectl.optimize(params, vary=box)

        t_nlp, r = _best_of(nlp)
        speed = r.speed if sense == "min" else r.critical_speed
        ev = r.evaluations
        t_de, (s_de, x_de, n_de) = _best_of(lambda sense=sense, box=box: _de(params, sense, box))
        print(f"{name:<12} {'NLP (IPOPT), certified':<22} {speed:17.12g} {t_nlp:9.3f} "
              f"{ev.critical_speeds:>6} + {ev.nlp_iterations} IPOPT its")
        print(f"{'':<12} {'differential_evolution':<22} {s_de:17.12g} {t_de:9.3f} {n_de:>6}")
        gap = (speed - s_de) / speed * (1 if sense == "min" else -1)  # > 0: NLP worse
        verdict = "same optimum" if abs(gap) <= SAME else ("NLP better" if gap < 0
                                                            else "NLP WORSE")
        print(f"{'':<12} {verdict} (relative difference {abs(gap):.1e}); time ratio "
              f"{t_de / t_nlp:.1f}x, evaluation ratio {n_de / ev.critical_speeds:.0f}x")


if __name__ == "__main__":
    main()
