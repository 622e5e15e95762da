"""``limit-cycles``: Hopf points and branches of limit cycles of a nonlinear model file."""

from __future__ import annotations

import json
import math

from brakectl.cli.arguments import add_params_options, check_outputs, model_from, range_arg
from brakectl.cli.outputs import add_plot_option, write_outputs


def _cmd_limit_cycles(args) -> int:
    from brakectl.models.contact import LiftOffBrake
    from brakectl.models.family import SpeedFamily
    from brakectl.models.params import Params
    from brakectl.nonlinear.limit_cycles import limit_cycles

    check_outputs(args)
    model = model_from(args, nonlinear=True)
    if isinstance(model, Params):
        model = LiftOffBrake(model)   # the paper's brake with pad lift-off
    if isinstance(model, SpeedFamily):
        raise ValueError(f"limit-cycles: {args.model} is a linear model (no [nonlinear] "
                         "table): it has no limit cycles")
    lo, hi = args.range
    res = limit_cycles(model, (lo, hi), points=args.points)
    if args.json:
        print(json.dumps(res.to_dict()))
    else:
        label = getattr(model, "name", None) or "the model"
        print(f"limit cycles of {label} in {lo:g}..{hi:g} rad/s")
        for k, h in enumerate(res.hopf):
            b = res.branches[k]
            l1 = (f"l1 = {h.lyapunov_coefficient:.4g}" if math.isfinite(h.lyapunov_coefficient)
                  else "l1 undefined (nonsmooth: the kind is the lift-off's)")
            print(f"Hopf point {k + 1}: {h.speed:.6g} rad/s, {h.frequency_hz:.6g} Hz, "
                  f"{l1}, {h.kind}; branch of {len(b)} cycles (ended: {b.end})")
        for f in res.folds:
            amp = ", ".join(f"{d} {a:.4g}" for d, a in f.amplitude.items())
            print(f"fold at {f.speed:.6g} rad/s (amplitude {amp})")
        print(res.summary)
    write_outputs(res, args)
    return 0


def _points(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise ValueError(f"--points must be an integer, got {text!r}") from None
    if value < 2:
        raise ValueError(f"--points must be >= 2, got {value}")
    return value


def register(sub) -> None:
    p = sub.add_parser("limit-cycles", help="Hopf points (first Lyapunov coefficient, kind) "
                       "and branches of limit cycles of a model file with [nonlinear] terms")
    add_params_options(p, alpha=False, model=True)
    p.add_argument("--range", type=range_arg, required=True, metavar="LO:HI",
                   help="speed range (rad/s)")
    p.add_argument("--points", type=_points, default=100, help="most cycles per branch "
                   "(default 100)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--csv", metavar="FILE", help="write one row per cycle")
    add_plot_option(p, "the bifurcation diagram (amplitude over speed)")
    p.set_defaults(func=_cmd_limit_cycles)
