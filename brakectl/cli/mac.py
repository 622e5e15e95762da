"""``mac``: the modal assurance criterion between the modes of a model at two speeds."""

from __future__ import annotations

import argparse
import json

from brakectl.cli.arguments import (
    add_params_options,
    check_outputs,
    model_from,
    model_label,
    set_text,
    speed_arg,
)
from brakectl.cli.outputs import add_plot_option, write_outputs


def _two_speeds(text: str) -> tuple[float, float]:
    parts = text.split(",")
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"--speeds {text!r} is not two speeds A,B (rad/s or rpm), "
                                         "e.g. 10,20")
    return speed_arg(parts[0].strip()), speed_arg(parts[1].strip())


def _cmd_mac(args) -> int:
    from brakectl.stability.poles.mac import mac
    from brakectl.stability.poles.modes import modes

    model = model_from(args)
    check_outputs(args)
    sa, sb = args.speeds
    table = mac(modes(model, sa), modes(model, sb))
    write_outputs(table, args)
    if args.json:
        print(json.dumps(table.to_dict()))
        return 0
    print(f"MAC of the modes of the {model_label(model)}{set_text(args)} at {sa:g} and "
          f"{sb:g} rad/s (best one-to-one pairs)")
    print(f"{'Hz at ' + format(sa, 'g'):>16} {'Hz at ' + format(sb, 'g'):>16} {'MAC':>8}")
    for i, j, m in table.pairs:
        print(f"{table.frequency_hz_a[i]:16.6g} {table.frequency_hz_b[j]:16.6g} {m:8.4f}")
    print(table.summary)
    return 0


def register(sub) -> None:
    p = sub.add_parser("mac", help="modal assurance criterion (MAC) between the modes of a "
                       "model at two disc speeds")
    add_params_options(p, model=True)
    p.add_argument("--speeds", type=_two_speeds, required=True, metavar="A,B",
                   help="the two disc speeds (rad/s or rpm), e.g. 10,20 or 600rpm,1200rpm")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--csv", metavar="FILE", help="also write the MAC table as CSV")
    add_plot_option(p, "the MAC matrix (heat map)")
    p.set_defaults(func=_cmd_mac)
