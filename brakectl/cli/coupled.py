"""``modes`` and ``simulate``: the coupled brake-gear model."""

from __future__ import annotations

import json
import sys

import numpy as np

from brakectl.cli.arguments import (
    UsageError,
    add_controller_option,
    add_params_options,
    params_from,
    positive_arg,
    speed_arg,
    with_controller,
)


def _cmd_modes(args) -> int:
    from brakectl.stability.poles.modal import modal_table

    table = modal_table(params_from(args), args.speed)
    if args.json:
        print(json.dumps(table.to_dict()))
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

    from brakectl.dynamics.simulation import SimulationError, simulate

    out = None if args.out == "-" else Path(args.out)  # "-": the CSV on stdout
    # fail now, not after the run: open for appending (an existing file keeps its content)
    # and remove the file again if this created it
    if out is not None:
        _check_writable(out)
    params = params_from(args)
    stopped = None
    try:
        if args.controller is None:
            if args.switch_on is not None or args.saturation is not None:
                raise ValueError("--switch-on and --saturation need --controller FILE")
            result = simulate(params, args.speed, args.duration, sample_rate=args.sample_rate,
                              max_step=args.max_step)
        else:
            from brakectl.feedback.simulation import simulate_closed_loop

            result = simulate_closed_loop(
                with_controller(args, params), args.speed, args.duration,
                switch_on=args.switch_on or 0.0, saturation=args.saturation,
                sample_rate=args.sample_rate, max_step=args.max_step)
    except SimulationError as exc:  # keep what was computed up to the stop
        stopped, result = exc, exc.partial
    try:
        if out is None:
            _csv_to_stdout(result)
        else:
            result.to_csv(out)
    except OSError as exc:
        raise UsageError(f"simulate: cannot write {str(out)!r}: "
                         f"{exc.strerror or exc}") from None
    if stopped is not None:
        print(f"brakectl: error: simulate: {stopped}; wrote the {result.time.size} samples "
              f"up to t = {result.time[-1]:g} s to {out or 'stdout'}", file=sys.stderr)
        return 1
    print(f"wrote {out or 'stdout'} ({result.time.size} samples, {result.time[-1]:g} s)",
          file=sys.stderr if out is None else sys.stdout)
    return 0


def _check_writable(out) -> None:
    try:
        if out.is_dir() or not out.parent.is_dir():
            raise UsageError(f"simulate: cannot write {str(out)!r}: "
                             "no such folder or it is a folder")
        existed = out.exists()
        open(out, "a", encoding="utf-8").close()
        if not existed:
            out.unlink()
    except OSError as exc:
        raise UsageError(f"simulate: cannot write {str(out)!r}: "
                         f"{exc.strerror or exc}") from None


def _csv_to_stdout(result) -> None:
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "response.csv"
        result.to_csv(path)
        sys.stdout.write(path.read_text(encoding="utf-8"))


def register(sub) -> None:
    p = sub.add_parser("modes", help="modes of the coupled brake-gear model (paper Table 4)")
    add_params_options(p)
    p.add_argument("--speed", type=speed_arg, required=True, help="disc speed (rad/s, > 0)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_modes)

    p = sub.add_parser("simulate", help="time response of the coupled brake-gear model (CSV)")
    add_params_options(p)
    p.add_argument("--speed", type=speed_arg, required=True, help="disc speed (rad/s, > 0)")
    p.add_argument("--duration", type=positive_arg("duration", "s"), required=True,
                   help="simulated time (s, > 0)")
    p.add_argument("--sample-rate", type=positive_arg("sample rate", "Hz"), default=20000.0,
                   metavar="HZ", help="output samples per second (default 20000)")
    p.add_argument("--max-step", type=positive_arg("max step", "s"), default=5e-5, metavar="S",
                   help="longest integration step (s, default 5e-5); stiffer parameters "
                   "need a shorter one (the error names the longest admissible)")
    p.add_argument("--out", metavar="PATH.csv", required=True,
                   help="CSV file (- for stdout): t, the eight coordinates and their "
                   "velocities (_dot); with --controller also the applied moments")
    add_controller_option(p)
    p.add_argument("--switch-on", type=positive_arg("switch-on time", "s"), metavar="S",
                   help="with --controller: apply its moments from this time on (default 0)")
    p.add_argument("--saturation", type=positive_arg("saturation", "N m"), metavar="NM",
                   help="with --controller: largest moment each actuator applies (N m)")
    p.set_defaults(func=_cmd_simulate)
