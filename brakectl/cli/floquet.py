"""``floquet``: Floquet multipliers of the coupled brake-gear model at a speed."""

from __future__ import annotations

import json

import numpy as np

from brakectl.cli.arguments import add_params_options, params_from, speed_arg


def _cmd_floquet(args) -> int:
    from brakectl.dynamics.floquet import floquet

    res = floquet(params_from(args), args.speed)
    if args.json:
        d = res.to_dict()
        print(json.dumps({key: d[key] for key in ("speed", "period", "max_exponent", "stable",
                                                  "multipliers")}))
        return 0
    print(f"Floquet multipliers of the coupled model at speed {res.speed:g} rad/s "
          f"(mesh period {res.period:.6g} s): {'stable' if res.stable else 'UNSTABLE'}, "
          f"largest exponent {res.max_exponent:.6g} 1/s")
    print(f"{'block':>10} {'|m|':>12} {'arg m (rad)':>12} {'growth (1/s)':>14} "
          f"{'freq (Hz, mod 1/T)':>19}")
    for m, g, f, b, n in zip(res.multipliers, res.growth_rates, res.frequencies_hz, res.blocks,
                             res.neutral, strict=True):
        note = "  rigid body (neutral)" if n else ""
        print(f"{b:>10} {abs(m):12.6g} {float(np.angle(m)):12.5g} "
              f"{g:14.7g} {f:19.6g}{note}")
    return 0


def register(sub) -> None:
    p = sub.add_parser("floquet", help="Floquet multipliers of the coupled model (periodic "
                       "steady state at a speed)")
    add_params_options(p)
    p.add_argument("--speed", type=speed_arg, required=True, help="disc speed (rad/s, > 0)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_floquet)
