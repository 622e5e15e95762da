"""``critical-value``: every crossing as one parameter varies at a fixed disc speed."""

from __future__ import annotations

import json
import sys

from brakectl.cli.arguments import (
    add_cluster_options,
    add_controller_option,
    add_params_options,
    check_outputs,
    cluster_from,
    cluster_note,
    model_from,
    model_label,
    parameter_range,
    parameter_range_arg,
    set_text,
    speed_arg,
    with_controller,
)
from brakectl.cli.outputs import add_plot_option, write_outputs


def _cmd_critical_value(args) -> int:
    from brakectl.stability.critical_values import critical_values

    name, lo, hi = args.vary
    if name == "alpha" and args.alpha is not None:
        raise ValueError("--alpha cannot be combined with --vary alpha=...")
    base = model_from(args, varied=(name,))
    model = with_controller(args, base)
    value_range = parameter_range(model, args.vary, "--vary")
    check_outputs(args)
    scheduler, workers = cluster_from(args)
    result = critical_values(model, name, value_range, speed=args.speed, scheduler=scheduler,
                             workers=workers)
    cluster_note(args, result.cluster is not None, model)
    if result.note:
        print(f"brakectl: note: {result.note}", file=sys.stderr)
    write_outputs(result, args)
    if args.json:
        print(json.dumps(result.to_dict()))
        return 0
    unit = "" if result.unit == "-" else f" {result.unit}"
    at = f" at {result.speed:g} rad/s" if result.speed is not None else ""
    label = model_label(base) + (f" with controller {args.controller}" if args.controller
                                 else "")
    r0, r1 = result.value_range
    print(f"crossings of the {label}{set_text(args)} in {name} = {r0:g}..{r1:g}{unit}{at}")
    if result.crossings:
        head = f"{name}{' (' + result.unit + ')' if result.unit != '-' else ''}"
        print(f"{head:>20} {'direction':>15} {'frequency (Hz)':>15}")
        for c in result.crossings:
            print(f"{c.value:20.12g} {c.direction:>15} {c.frequency_hz:15.8g}")
    print(result.summary)
    return 0


def register(sub) -> None:
    p = sub.add_parser("critical-value",
                       help="every crossing as one parameter varies at a fixed disc speed "
                       "(critical friction, gain, stiffness, ...)")
    add_params_options(p, model=True)
    p.add_argument("--vary", type=parameter_range_arg("--vary"), required=True,
                   metavar="NAME=LO:HI",
                   help="the parameter and its range: a field of --params/--preset "
                   "(mu=0:1, alpha=10deg:90deg), a named factor of --model (friction=0:2), "
                   "with --controller gain or actuator_lag, or speed")
    p.add_argument("--speed", type=speed_arg,
                   help="disc speed (rad/s or e.g. 600rpm) at which the parameter varies "
                   "(needed when the model depends on the speed)")
    add_controller_option(p)
    add_cluster_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--csv", metavar="FILE", help="also write the crossings as CSV")
    add_plot_option(p, "the growth rate over the range")
    p.set_defaults(func=_cmd_critical_value)
