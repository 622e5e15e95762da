"""``floquet``: Floquet multipliers of the coupled brake-gear model at a speed."""

from __future__ import annotations

import json

import numpy as np

from brakectl.cli.arguments import add_params_options, check_outputs, params_from, speed_arg
from brakectl.cli.outputs import add_plot_option, write_plot


def _cmd_floquet(args) -> int:
    from brakectl.dynamics.floquet import floquet

    params = params_from(args)
    check_outputs(args)
    res = floquet(params, args.speed)
    write_plot(res.plot, args)
    if args.json:
        d = res.to_dict()
        print(json.dumps({key: d[key] for key in ("speed", "period", "max_exponent", "verdict",
                                                  "stable", "multipliers")}))
        return 0
    verdict = "UNSTABLE" if res.verdict == "unstable" else res.verdict
    print(f"Floquet multipliers of the coupled model at speed {res.speed:g} rad/s "
          f"(mesh period {res.period:.6g} s): {verdict}, "
          f"largest exponent {res.max_exponent:.6g} 1/s")
    print(f"{'block':>10} {'|m|':>12} {'arg m (rad)':>12} {'growth (1/s)':>14} "
          f"{'+- (1/s)':>9} {'freq (Hz, mod 1/T)':>19}")
    lower, upper = res.growth_rate_bounds
    for i, m in enumerate(res.multipliers):
        if res.neutral[i]:
            growth, err, note = f"{0.0:14.7g}", "", "  rigid body (neutral)"
        elif res.resolved[i]:
            growth = f"{res.growth_rates[i]:14.7g}"
            err, note = f"{(upper[i] - lower[i]) / 2:9.1e}", ""
        else:  # below what the double-precision monodromy resolves: an upper bound only
            growth, err = f"{'< ' + format(upper[i], '.6g'):>14}", ""
            note = "  not resolved: upper bound"
        print(f"{res.blocks[i]:>10} {abs(m):12.6g} {float(np.angle(m)):12.5g} "
              f"{growth} {err:>9} {res.frequencies_hz[i]:19.6g}{note}")
    if not res.resolved[~res.neutral].all():
        print("'< g': a multiplier too small for the double-precision monodromy to resolve; "
              "only the growth rate's upper bound is known (docs/floquet.md)")
    return 0


def register(sub) -> None:
    p = sub.add_parser("floquet", help="Floquet multipliers of the coupled model (periodic "
                       "steady state at a speed)")
    add_params_options(p)
    p.add_argument("--speed", type=speed_arg, required=True,
                   help="disc speed (rad/s, > 0; or e.g. 600rpm)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_plot_option(p, "the multipliers and the unit circle")
    p.set_defaults(func=_cmd_floquet)
