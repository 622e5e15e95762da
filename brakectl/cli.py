"""The ``brakectl`` command line.

Every sub-command reads a parameter file (``--params FILE``) or a preset (``--preset``,
default ``paper``). Bad input ends with exit status 2 and one line on stderr naming the
problem, never a traceback. ``--json`` prints exactly one JSON object on stdout.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from brakectl import __version__
from brakectl.family import check_speed
from brakectl.paramfile import load_params, parse_angle
from brakectl.params import PRESETS, Params, preset

EXIT_USAGE = 2


class UsageError(Exception):
    """Bad input on the command line: reported in one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump
        raise UsageError(f"{self.prog}: error: {message}")


def _speed(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"speed {text!r} is not a number (rad/s)") from None
    try:
        check_speed(value)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return value


def _angle(text: str) -> float:
    try:
        return parse_angle(text.strip(), "alpha")
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _add_params_options(p: argparse.ArgumentParser, alpha: bool = True) -> None:
    src = p.add_mutually_exclusive_group()
    src.add_argument("--params", metavar="FILE", help="TOML parameter file")
    src.add_argument("--preset", choices=sorted(PRESETS), default=None,
                     help="built-in parameter set (default: paper)")
    if alpha:
        p.add_argument("--alpha", type=_angle, metavar="ANGLE",
                       help="override the phase angle alpha (radians or e.g. 30deg)")


def _params(args) -> Params:
    params = load_params(args.params) if args.params else preset(args.preset or "paper")
    if getattr(args, "alpha", None) is not None:
        params = params.with_value("alpha", args.alpha)
    return params


def _cmd_poles(args) -> int:
    import control as ct

    from brakectl.brake import brake_system

    params = _params(args)
    poles = ct.poles(brake_system(params, args.speed))
    poles = sorted(poles, key=lambda z: (-z.imag, -z.real))
    if args.json:
        out = {"speed": args.speed,
               "poles": [{"re": float(z.real), "im": float(z.imag)} for z in poles]}
        print(json.dumps(out))
        return 0
    print(f"poles of the {params.model.replace('_', '-')} brake at speed {args.speed:g} rad/s")
    header = ("growth rate (1/s)", "Im (rad/s)", "frequency (Hz)", "damping ratio")
    print(" ".join(f"{h:>{w}}" for h, w in zip(header, (18, 14, 15, 14), strict=True)))
    for z in poles:
        zeta = -z.real / abs(z) if abs(z) > 0 else float("nan")
        print(f"{z.real:18.6g} {z.imag:14.8g} {z.imag / (2 * np.pi):15.8g} {zeta:14.4g}")
    unstable = sum(z.real > 0 for z in poles)
    print("stable" if unstable == 0 else f"unstable: {unstable} poles with growth rate > 0")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="brakectl",
        description="Disc-brake squeal and its coupling with a helical gear drive: poles, "
        "critical speeds, stability boundaries.",
    )
    parser.add_argument("--version", action="version", version=f"brakectl {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    p = sub.add_parser("poles", help="poles of the brake at one disc speed")
    _add_params_options(p)
    p.add_argument("--speed", type=_speed, required=True, help="disc speed (rad/s, > 0)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_poles)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        if args.command is None:
            parser.print_help()
            return EXIT_USAGE
        return args.func(args)
    except UsageError as exc:
        print(exc, file=sys.stderr)
        return EXIT_USAGE
    except ValueError as exc:
        print(f"brakectl: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("brakectl: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
