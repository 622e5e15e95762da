"""The ``brakectl`` command line.

Every sub-command reads a parameter file (``--params FILE``) or a preset (``--preset``,
default ``paper``). Bad input ends with exit status 2 and one line on stderr naming the
problem, never a traceback. ``--json`` prints exactly one JSON object on stdout.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

import numpy as np

from brakectl import __version__
from brakectl.critical_speed import DEFAULT_RANGE, CertificationError, check_range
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


def _params(args, override_alpha: bool = True) -> Params:
    params = load_params(args.params) if args.params else preset(args.preset or "paper")
    if override_alpha and getattr(args, "alpha", None) is not None:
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


def _range(text: str) -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"range {text!r} is not LO:HI in rad/s (e.g. 0.01:1e4)") from None
    try:
        check_range((lo, hi))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return lo, hi


def _angles(text: str) -> list[float]:
    return [_angle(part) for part in text.split(",") if part.strip()] or [_angle(text)]


def _vary(text: str) -> tuple[str, str, str, int]:
    name, sep, spec = text.partition("=")
    parts = spec.split(":")
    if not sep or not name.strip() or len(parts) != 3:
        raise argparse.ArgumentTypeError(f"--vary {text!r} is not NAME=LO:HI:N (e.g. k=1e5:1e8:60)")
    try:
        n = int(parts[2])
    except ValueError:
        raise argparse.ArgumentTypeError(f"--vary {text!r}: N must be a whole number") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"--vary {text!r}: N must be >= 1")
    return name.strip(), parts[0], parts[1], n


def _cmd_critical_speed(args) -> int:
    from brakectl.critical_speed import critical_speeds

    params = _params(args)
    result = critical_speeds(params, args.range)
    if args.json:
        print(json.dumps(result.to_dict()))
        return 0
    lo, hi = result.speed_range
    print(f"crossings of the {params.model.replace('_', '-')} brake in {lo:g}..{hi:g} rad/s")
    if result.crossings:
        print(f"{'speed (rad/s)':>20} {'direction':>15} {'frequency (Hz)':>15}")
        for c in result.crossings:
            print(f"{c.speed:20.12g} {c.direction:>15} {c.frequency_hz:15.8g}")
    print(result.summary)
    return 0


def _grid(params: Params, name: str, lo: str, hi: str, n: int, log: bool) -> np.ndarray:
    from brakectl.params import field_info

    unit = field_info(params, name)["unit"]  # unknown name -> ValueError
    conv = (lambda t: parse_angle(t, name)) if unit == "rad" else float
    try:
        a, b = conv(lo), conv(hi)
    except ValueError:
        raise ValueError(f"--vary {name}: {lo!r}:{hi!r} are not numbers ({unit})") from None
    if log:
        if a <= 0 or b <= 0:
            raise ValueError(f"--vary {name} with --log needs LO and HI > 0")
        return np.geomspace(a, b, n)
    return np.linspace(a, b, n)


def _cmd_boundary(args) -> int:
    import csv

    from brakectl.boundary import StabilityBoundary, stability_boundary

    params = _params(args, override_alpha=False)
    name, lo, hi, n = args.vary
    values = _grid(params, name, lo, hi, n, args.log)
    if name == "alpha" and args.alpha is not None:
        raise ValueError("--alpha cannot be combined with --vary alpha=...")
    alphas = args.alpha if args.alpha is not None else [params.brake.alpha]
    bases = [params.with_value("alpha", a) for a in alphas]
    for b in bases:  # validate every parameter set before any work is done
        for v in values:
            b.with_value(name, v)
    if args.csv is not None:  # '' too: an empty path is an error, not "no --csv"
        # fail now, not after the computation; an existing file keeps its content and a
        # new one is not left behind (empty) if the computation fails
        try:
            existed = os.path.exists(args.csv)
            open(args.csv, "a").close()
            if not existed:
                os.remove(args.csv)
        except OSError as exc:
            raise ValueError(f"cannot write --csv {args.csv!r}: {exc.strerror}") from None
    results = [stability_boundary(b, name, values, args.range) for b in bases]
    if args.csv is not None:
        with open(args.csv, "w", newline="") as out:
            w = csv.writer(out)
            if name == "alpha":
                w.writerow([name, *StabilityBoundary.CSV_HEADER])
                w.writerows(results[0].rows())
            else:
                w.writerow(["alpha_rad", name, *StabilityBoundary.CSV_HEADER])
                for a, r in zip(alphas, results, strict=True):
                    w.writerows([repr(a), *row] for row in r.rows())
        print(f"wrote {args.csv}", file=sys.stderr)
        return 0
    if args.json:
        print(json.dumps({"name": name, "boundaries": [
            dict(alpha=None if name == "alpha" else a, **r.to_dict())
            for a, r in zip(alphas, results, strict=True)]}))
        return 0
    for a, r in zip(alphas, results, strict=True):
        fixed = "" if name == "alpha" else f"alpha = {np.degrees(a):.6g} deg, "
        print(f"critical speed over {name} ({fixed}"
              f"range {r.speed_range[0]:g}..{r.speed_range[1]:g} rad/s)")
        print(f"{name:>14} {'speed (rad/s)':>18} {'direction':>15} {'frequency (Hz)':>15}")
        for v, res in zip(r.values, r.results, strict=True):
            if not res.crossings:
                print(f"{v:14.6g}   {res.summary}")
            for c in res.crossings:
                print(f"{v:14.6g} {c.speed:18.10g} {c.direction:>15} {c.frequency_hz:15.8g}")
        for e in r.events:
            print(f"  note: {e}")
    return 0


def _cmd_report(args) -> int:
    from pathlib import Path

    from brakectl.report import ReportSettings, build_report

    params = _params(args)
    out = Path(args.out).resolve()
    settings = ReportSettings.quick() if args.quick else ReportSettings()
    source = args.params or f"preset {args.preset or 'paper'}"
    try:
        folder = build_report(params, out.parent, settings=settings, source=source,
                              name=out.name)
    except OSError as exc:
        raise UsageError(f"brakectl report: cannot write {str(out)!r}: "
                         f"{exc.strerror or exc}") from None
    print(f"wrote {folder / 'report.html'} and {folder / 'report.pdf'}")
    return 0


def _positive(what: str, unit: str):
    """An argparse type: a finite number > 0 (``what`` in ``unit``)."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{what} {text!r} is not a number ({unit})") from None
        if not np.isfinite(value) or value <= 0:
            raise argparse.ArgumentTypeError(f"{what} = {text} {unit} must be a finite number > 0")
        return value

    return parse


def _cmd_modes(args) -> int:
    from brakectl.modal import modal_table

    table = modal_table(_params(args), args.speed)
    if args.json:
        print(json.dumps({"speed": args.speed, **table.to_dict()}))
        return 0
    print(f"modes of the coupled brake-gear model at speed {args.speed:g} rad/s, "
          f"mean mesh stiffness {table.k:.4g} N/m")
    print(f"{'mode':>4} {'frequency (Hz)':>15} {'damping ratio':>14} {'dominant DOF':>13}")
    for i, (f, z, d) in enumerate(zip(table.frequency_hz, table.damping_ratio,
                                      table.dominant_dof, strict=True)):
        zeta = "rigid body" if np.isnan(z) else f"{z:.4g}"
        print(f"{i + 1:4d} {f:15.6g} {zeta:>14} {d:>13}")
    return 0


def _cmd_simulate(args) -> int:
    from pathlib import Path

    from brakectl.simulate import SimulationError, simulate

    out = Path(args.out)
    # fail now, not after the run: open for appending (an existing file keeps its content)
    # and remove the file again if this created it
    try:
        if out.is_dir() or not out.parent.is_dir():
            raise UsageError(f"brakectl simulate: cannot write {str(out)!r}: "
                             "no such folder or it is a folder")
        existed = out.exists()
        open(out, "a", encoding="utf-8").close()
        if not existed:
            out.unlink()
    except OSError as exc:
        raise UsageError(f"brakectl simulate: cannot write {str(out)!r}: "
                         f"{exc.strerror or exc}") from None
    params = _params(args)
    stopped = None
    try:
        result = simulate(params, args.speed, args.duration, sample_rate=args.sample_rate,
                          max_step=args.max_step)
    except SimulationError as exc:  # keep what was computed up to the stop
        stopped, result = exc, exc.partial
    try:
        result.to_csv(out)
    except OSError as exc:
        raise UsageError(f"brakectl simulate: cannot write {str(out)!r}: "
                         f"{exc.strerror or exc}") from None
    if stopped is not None:
        print(f"brakectl simulate: {stopped}; wrote the {result.t.size} samples up to "
              f"t = {result.t[-1]:g} s to {out}", file=sys.stderr)
        return 1
    print(f"wrote {out} ({result.t.size} samples, {result.t[-1]:g} s)")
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

    p = sub.add_parser("critical-speed",
                       help="every crossing of an eigenvalue through the imaginary axis")
    _add_params_options(p)
    p.add_argument("--range", type=_range, default=DEFAULT_RANGE, metavar="LO:HI",
                   help="disc speed range in rad/s (default 0.01:1e4)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_critical_speed)

    p = sub.add_parser("boundary", help="critical speeds as a function of a second parameter")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--params", metavar="FILE", help="TOML parameter file")
    src.add_argument("--preset", choices=sorted(PRESETS), default=None,
                     help="built-in parameter set (default: paper)")
    p.add_argument("--vary", type=_vary, required=True, metavar="NAME=LO:HI:N",
                   help="parameter and its grid, e.g. k=1e5:1e8:60 (angles: alpha=10deg:90deg:30)")
    p.add_argument("--log", action="store_true", help="geometric instead of linear grid")
    p.add_argument("--alpha", type=_angles, metavar="A1[,A2...]",
                   help="one boundary per phase angle, e.g. 30deg,45deg")
    p.add_argument("--range", type=_range, default=DEFAULT_RANGE, metavar="LO:HI",
                   help="disc speed range in rad/s (default 0.01:1e4)")
    out = p.add_mutually_exclusive_group()
    out.add_argument("--json", action="store_true", help="print one JSON object")
    out.add_argument("--csv", metavar="PATH", help="write the boundary as CSV")
    p.set_defaults(func=_cmd_boundary)

    p = sub.add_parser("report", help="engineering report (HTML and PDF) of a brake design")
    _add_params_options(p, alpha=False)
    p.add_argument("--out", metavar="DIR", default="report",
                   help="report folder to write report.html and report.pdf to (default: report)")
    p.add_argument("--quick", action="store_true",
                   help="coarser grids and shorter simulations (a fast preview)")
    p.set_defaults(func=_cmd_report)

    p = sub.add_parser("modes", help="modes of the coupled brake-gear model (paper Table 4)")
    _add_params_options(p)
    p.add_argument("--speed", type=_speed, required=True, help="disc speed (rad/s, > 0)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_modes)

    p = sub.add_parser("simulate", help="time response of the coupled brake-gear model (CSV)")
    _add_params_options(p)
    p.add_argument("--speed", type=_speed, required=True, help="disc speed (rad/s, > 0)")
    p.add_argument("--duration", type=_positive("duration", "s"), required=True,
                   help="simulated time (s, > 0)")
    p.add_argument("--sample-rate", type=_positive("sample rate", "Hz"), default=20000.0,
                   metavar="HZ", help="output samples per second (default 20000)")
    p.add_argument("--max-step", type=_positive("max step", "s"), default=5e-5, metavar="S",
                   help="longest integration step (s, default 5e-5); stiffer parameters "
                   "need a shorter one (the error names the longest admissible)")
    p.add_argument("--out", metavar="PATH.csv", required=True,
                   help="CSV file: t, the eight coordinates and their velocities (_dot)")
    p.set_defaults(func=_cmd_simulate)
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
    except CertificationError as exc:
        print(f"brakectl: uncertified result, nothing reported: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("brakectl: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
