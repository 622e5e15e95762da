"""``sensitivity``, ``worst-case`` and ``optimize``: design questions as CasADi NLPs."""

from __future__ import annotations

import argparse
import json

from brakectl.cli.arguments import add_params_options, model_from, range_arg
from brakectl.stability.range import DEFAULT_RANGE


def bound_arg(text: str) -> tuple[str, str, str]:
    """``NAME=LO:HI`` (numbers checked against the model later)."""
    name, sep, spec = text.partition("=")
    parts = spec.split(":")
    if not sep or not name.strip() or len(parts) != 2:
        raise argparse.ArgumentTypeError(f"{text!r} is not NAME=LO:HI (e.g. mu=0.25:0.35)")
    return name.strip(), parts[0], parts[1]


def _box(model, items, option: str) -> dict:
    """``{name: (lo, hi)}`` in SI units; angles of the brake may be given as ``15deg``."""
    from brakectl.design.space import design_space
    from brakectl.models.paramfile import parse_angle
    from brakectl.models.params import Params, field_info

    space = design_space(model)
    box = {}
    for name, lo, hi in items:
        if name in box:
            raise ValueError(f"{option} {name} given twice")
        space.index(name)  # unknown name, or one that does not enter the model -> ValueError
        unit = field_info(model, name)["unit"] if isinstance(model, Params) else "1"
        conv = (lambda t, n=name: parse_angle(t, n)) if unit == "rad" else float
        try:
            box[name] = (conv(lo), conv(hi))
        except ValueError:
            raise ValueError(f"{option} {name}: {lo!r}:{hi!r} are not numbers ({unit})") from None
    return box


def _print_values(values: dict) -> None:
    for k, v in values.items():
        print(f"  {k:>8} = {v:.10g}")


def _cmd_sensitivity(args) -> int:
    from brakectl.design.sensitivity import sensitivity

    result = sensitivity(model_from(args), args.range)
    if args.json:
        print(json.dumps(result.to_dict()))
        return 0
    if not len(result):
        print(f"no crossing in {result.speed_range[0]:g}..{result.speed_range[1]:g} rad/s")
    for c in result:
        print(f"{c.direction} crossing at {c.speed:.10g} rad/s ({c.frequency_hz:.6g} Hz)")
        print(f"{'parameter':>10} {'value':>12} {'d speed/d p':>14} {'elasticity':>11} "
              f"{'d f/d p (Hz)':>14}")
        for k in c.ranked():
            print(f"{k:>10} {result.values[k]:12.6g} {c.gradient[k]:14.6g} "
                  f"{c.elasticity[k]:11.4g} {c.frequency_gradient[k]:14.6g}")
    return 0


def _cmd_worst_case(args) -> int:
    from brakectl.design.worst_case import worst_case

    model = model_from(args)
    result = worst_case(model, _box(model, args.bound, "--bound"), args.range)
    if args.json:
        print(json.dumps(result.to_dict()))
        return 0
    if result.speed is None:
        print("no point found loses stability in the range")
    elif result.unstable_at_lowest:
        print(f"unstable already at the lowest speed of the range ({result.speed:g} rad/s) at")
    else:
        nominal = ("stable over the range" if result.nominal_speed is None
                   else f"{result.nominal_speed:.10g} rad/s")
        print(f"lowest critical speed {result.speed:.10g} rad/s (nominal: {nominal}) at")
    _print_values(result.values)
    if result.active:
        print("active bounds: " + ", ".join(f"{k} {v}" for k, v in result.active.items()))
    print(result.note)
    return 0


def _constraints(args) -> dict:
    out = {}
    if args.min_torque is not None:
        out["braking_torque_min"] = args.min_torque
    if args.max_pad_damping is not None:
        out["pad_damping_max"] = args.max_pad_damping
    return out


def _cmd_optimize(args) -> int:
    from brakectl.design.optimize import optimize

    model = model_from(args)
    result = optimize(model, _box(model, args.vary, "--vary"), args.objective,
                      _constraints(args), args.range)
    if args.json:
        print(json.dumps(result.to_dict()))
        return 0
    lo = result.speed_range[0]
    speed = ("stable over the whole range" if result.critical_speed is None
             else result.crossings.lower_end or
             f"critical speed {result.critical_speed:.10g} rad/s")
    given = ("stable over the range" if result.nominal_speed is None
             else "unstable at the range's lower end" if result.nominal_speed == lo
             else f"{result.nominal_speed:.10g} rad/s")
    print(f"design ({result.objective}): {speed} (given: {given}), relative change "
          f"{result.change:.4g}, found by {_FOUND_BY[result.found_by]}")
    _print_values(result.values)
    if result.active:
        print("active: " + ", ".join(f"{k} {v}" for k, v in result.active.items()))
    return 0


_FOUND_BY = {"nlp": "the NLP (certified)",
             "fold": "the fold NLP (certified just past the fold)",
             "sample": "sampling (no NLP answer was better: not an optimum)"}


def _range_and_json(p) -> None:
    p.add_argument("--range", type=range_arg, default=DEFAULT_RANGE, metavar="LO:HI",
                   help="speed range in rad/s or rpm (default 0.01:1e4; e.g. 10rpm:1000rpm)")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def register(sub) -> None:
    p = sub.add_parser("sensitivity",
                       help="derivatives of every crossing speed with respect to each parameter")
    add_params_options(p, model=True)
    _range_and_json(p)
    p.set_defaults(func=_cmd_sensitivity)

    p = sub.add_parser("worst-case", help="lowest critical speed within parameter tolerances")
    add_params_options(p, model=True)
    p.add_argument("--bound", type=bound_arg, action="append", required=True,
                   metavar="NAME=LO:HI", help="tolerance box of one parameter (repeatable)")
    _range_and_json(p)
    p.set_defaults(func=_cmd_worst_case)

    p = sub.add_parser("optimize", help="best design within bounds and engineering limits")
    add_params_options(p, model=True)
    p.add_argument("--vary", type=bound_arg, action="append", required=True,
                   metavar="NAME=LO:HI", help="design variable and its bounds (repeatable)")
    p.add_argument("--objective", choices=("critical_speed", "stable"),
                   default="critical_speed",
                   help="maximise the critical speed (default), or stable over --range with "
                   "the smallest change")
    p.add_argument("--min-torque", type=float, metavar="NM",
                   help="minimum braking torque mu N0 r per contact pair (N m)")
    p.add_argument("--max-pad-damping", type=float, metavar="NS_M",
                   help="maximum pad damping d (N s/m)")
    _range_and_json(p)
    p.set_defaults(func=_cmd_optimize)
