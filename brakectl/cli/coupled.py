"""``modes`` and ``simulate``: the coupled brake-gear model, or with ``--model`` a model
file (its modes and linear time response at one speed)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from brakectl.cli.arguments import (
    UsageError,
    add_controller_option,
    add_params_options,
    check_outputs,
    model_from,
    model_label,
    params_from,
    positive_arg,
    set_text,
    speed_arg,
    with_controller,
)
from brakectl.cli.outputs import add_plot_option, write_plot


def _cmd_modes(args) -> int:
    if args.csv is not None:
        _check_writable(Path(args.csv), "modes")
    if args.model is not None:
        from brakectl.stability.poles.modes import modes

        model = model_from(args)
        check_outputs(args)
        result = modes(model, args.speed)
    else:
        from brakectl.stability.poles.modal import modal_table

        params = params_from(args)
        check_outputs(args)
        result = modal_table(params, args.speed)
    if args.csv is not None:
        result.to_csv(args.csv)
        print(f"wrote {args.csv}", file=sys.stderr)
    write_plot(result.plot, args)
    if args.json:
        print(json.dumps(result.to_dict()))
    elif args.model is not None:
        _print_model_modes(result, args)
    else:
        print(f"modes of the coupled brake-gear model at speed {args.speed:g} rad/s, "
              f"mean mesh stiffness {result.k:.4g} N/m")
        print(f"{'mode':>4} {'frequency (Hz)':>15} {'damping ratio':>14} {'dominant DOF':>13}")
        for i, (f, z, d) in enumerate(zip(result.frequency_hz, result.damping_ratio,
                                          result.dominant_dof, strict=True)):
            zeta = "rigid body" if np.isnan(z) else f"{z:.4g}"
            print(f"{i + 1:4d} {f:15.6g} {zeta:>14} {d:>13}")
    return 0


def _print_model_modes(result, args) -> None:
    print(f"modes of the {model_label(result.model)}{set_text(args)} at speed "
          f"{args.speed:g} rad/s")
    print(f"{'mode':>4} {'frequency (Hz)':>15} {'damping ratio':>14} {'growth rate (1/s)':>18}"
          "  DOFs taking part (share)")
    for i, m in enumerate(result):
        zeta = "-" if np.isnan(m.damping_ratio) else f"{m.damping_ratio:.4g}"
        part = " ".join(f"{d}:{s:.2f}" for d, s in m.participating[:4])
        print(f"{i + 1:4d} {m.frequency_hz:15.6g} {zeta:>14} {m.growth_rate:18.6g}  {part}")
    unstable = len(result.unstable)
    print("stable" if not unstable else f"unstable: {unstable} growing mode"
          f"{'s' if unstable > 1 else ''}")


def _model_response(args):
    """The linear time response of ``--model`` (or its closed loop with ``--controller``);
    a model file with ``[nonlinear]`` terms integrated as it is."""
    from brakectl.feedback.response import time_response
    from brakectl.models.family import SpeedFamily

    for option, value in (("--switch-on", args.switch_on), ("--saturation", args.saturation),
                          ("--max-step", args.max_step)):
        if value is not None:
            raise ValueError(f"{option} is for the coupled brake-gear model; with --model the "
                             "response is linear and exact (no integration step)")
    nonlinear = model_from(args, nonlinear=True)
    if not isinstance(nonlinear, SpeedFamily):  # a [nonlinear] table: integrate it as it is
        return _nonlinear_response(args, nonlinear)
    model = with_controller(args, model_from(args))
    x0 = dict(args.x0 or ())
    inputs = {}
    for name, text in args.input or ():
        if name in inputs:
            raise ValueError(f"--input {name} given twice")
        inputs[name] = _signal(name, text)
    if len(x0) < len(args.x0 or ()):
        names = [name for name, _ in args.x0]
        twice = next(n for i, n in enumerate(names) if n in names[:i])
        raise ValueError(f"--x0: {twice} given twice")
    if not x0 and not inputs:
        raise ValueError("simulate --model needs --x0 NAME=VALUE (an initial displacement or "
                         "velocity) or --input NAME=SIGNAL (a force on an [io] input)")
    return time_response(model, args.speed, args.duration, x0=x0, inputs=inputs,
                         sample_rate=args.sample_rate)


def _nonlinear_response(args, model):
    """The response of a model file with ``[nonlinear]`` terms from ``--x0`` (cvodes,
    :func:`brakectl.dynamics.model_response.simulate_model`)."""
    from brakectl.dynamics.model_response import simulate_model

    if args.controller is not None or args.input:
        raise ValueError("--controller and --input act on a linear model; a model file with "
                         "[nonlinear] terms is simulated from --x0 only")
    dofs = tuple(model.dofs)
    labels = (*dofs, *(f"{d}_dot" for d in dofs))
    x0 = np.zeros(len(labels))
    given = set()
    for name, value in args.x0 or ():
        if name not in labels:
            raise ValueError(f"--x0 {name}: unknown state; the states are {', '.join(labels)}")
        if name in given:
            raise ValueError(f"--x0: {name} given twice")
        given.add(name)
        x0[labels.index(name)] = value
    if not given:
        raise ValueError("simulate --model needs --x0 NAME=VALUE (an initial displacement or "
                         "velocity)")
    return simulate_model(model, args.speed, args.duration, x0=x0,
                          sample_rate=args.sample_rate)


def _signal(name: str, text: str):
    """``VALUE`` (a constant from t = 0), ``step:VALUE:T0`` or ``sine:AMPLITUDE:HZ``."""
    kind, _, rest = text.partition(":")
    try:
        if kind == "sine":
            amp, hz = (float(x) for x in rest.split(":"))
            return lambda t: amp * np.sin(2 * np.pi * hz * t)
        if kind == "step":
            value, t0 = (float(x) for x in rest.split(":"))
            if not t0 >= 0:
                raise UsageError(f"--input {name}={text}: the step time T0 = {t0:g} s must be "
                                 ">= 0 (the response starts at t = 0)")
            return lambda t: np.where(t >= t0, value, 0.0)
        value = float(text)
    except ValueError:
        raise ValueError(f"--input {name}={text}: a signal is VALUE (constant from t = 0), "
                         "step:VALUE:T0 or sine:AMPLITUDE:HZ") from None
    return value


def _cmd_simulate(args) -> int:
    from brakectl.dynamics.simulation import simulate
    from brakectl.dynamics.simulation_result import SimulationError

    out = None if args.out == "-" else Path(args.out)  # "-": the CSV on stdout
    # fail now, not after the run: open for appending (an existing file keeps its content)
    # and remove the file again if this created it
    if out is not None:
        _check_writable(out)
    check_outputs(args)
    if args.model is None and (args.x0 or args.input):
        raise ValueError("--x0 and --input are for --model FILE (the coupled brake-gear model "
                         "starts from its static equilibrium)")
    stopped = None
    try:
        if args.model is not None:
            result = _model_response(args)
        elif args.controller is None:
            if args.switch_on is not None or args.saturation is not None:
                raise ValueError("--switch-on and --saturation need --controller FILE")
            result = simulate(params_from(args), args.speed, args.duration,
                              sample_rate=args.sample_rate,
                              max_step=args.max_step or MAX_STEP)
        else:
            from brakectl.feedback.simulation import simulate_closed_loop

            result = simulate_closed_loop(
                with_controller(args, params_from(args)), args.speed, args.duration,
                switch_on=args.switch_on or 0.0, saturation=args.saturation,
                sample_rate=args.sample_rate, max_step=args.max_step or MAX_STEP)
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
    write_plot(result.plot, args)
    if stopped is not None:
        print(f"brakectl: error: simulate: {stopped}; wrote the {result.time.size} samples "
              f"up to t = {result.time[-1]:g} s to {out or 'stdout'}", file=sys.stderr)
        return 1
    print(f"wrote {out or 'stdout'} ({result.time.size} samples, {result.time[-1]:g} s)",
          file=sys.stderr if out is None else sys.stdout)
    return 0


def _check_writable(out, command: str = "simulate") -> None:
    try:
        if out.is_dir() or not out.parent.is_dir():
            raise UsageError(f"{command}: cannot write {str(out)!r}: "
                             "no such folder or it is a folder")
        existed = out.exists()
        open(out, "a", encoding="utf-8").close()
        if not existed:
            out.unlink()
    except OSError as exc:
        raise UsageError(f"{command}: cannot write {str(out)!r}: "
                         f"{exc.strerror or exc}") from None


def _csv_to_stdout(result) -> None:
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "response.csv"
        result.to_csv(path)
        sys.stdout.write(path.read_text(encoding="utf-8"))


def _state_value(text: str) -> tuple[str, float]:
    import argparse

    name, sep, value = text.partition("=")
    try:
        v = float(value)
    except ValueError:
        v = float("nan")
    if not sep or not name.strip() or not np.isfinite(v):
        raise argparse.ArgumentTypeError(f"--x0 {text!r} is not NAME=VALUE with a finite "
                                         "number (e.g. x3=1e-6, x3_dot=0.01)")
    return name.strip(), v


def _input_signal(text: str) -> tuple[str, str]:
    import argparse

    name, sep, value = text.partition("=")
    if not sep or not name.strip() or not value.strip():
        raise argparse.ArgumentTypeError(f"--input {text!r} is not NAME=SIGNAL (e.g. F_pad=10,"
                                         " F_pad=step:10:0.001, F_pad=sine:10:1500)")
    return name.strip(), value.strip()


MAX_STEP = 5e-5
"""Default longest integration step (s) of the coupled model's simulation."""


def register(sub) -> None:
    p = sub.add_parser("modes", help="modes of the coupled brake-gear model (paper Table 4), "
                       "or with --model of a model file")
    add_params_options(p, model=True)
    p.add_argument("--speed", type=speed_arg, required=True,
                   help="disc speed (rad/s, > 0; or e.g. 600rpm)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--csv", metavar="FILE",
                   help="also write the modes as CSV (with --model: frequency, damping ratio, "
                   "growth rate, DOFs taking part and the mode shapes)")
    add_plot_option(p, "the modes (with --model: growth rate against frequency; else each "
                    "mode's energy share by DOF)")
    p.set_defaults(func=_cmd_modes)

    p = sub.add_parser("simulate", help="time response of the coupled brake-gear model, or "
                       "with --model the linear response of a model file (CSV)")
    add_params_options(p, model=True)
    p.add_argument("--speed", type=speed_arg, required=True,
                   help="disc speed (rad/s, > 0; or e.g. 600rpm)")
    p.add_argument("--duration", type=positive_arg("duration", "s"), required=True,
                   help="simulated time (s, > 0)")
    p.add_argument("--sample-rate", type=positive_arg("sample rate", "Hz"), default=20000.0,
                   metavar="HZ", help="output samples per second (default 20000)")
    p.add_argument("--max-step", type=positive_arg("max step", "s"), metavar="S",
                   help="longest integration step (s, default 5e-5) of the coupled model; "
                   "stiffer parameters need a shorter one (the error names the longest "
                   "admissible)")
    p.add_argument("--out", metavar="PATH.csv", required=True,
                   help="CSV file (- for stdout): time_s, the eight coordinates with their "
                   "units (y1_m, y2_m, theta_M_rad, ..., q3_rad) and their velocities "
                   "(y1_dot_m_s, ..., q3_dot_rad_s); with --controller also the applied "
                   "moments (M1_n_m, ...); with --model time_s, the states, sensors and "
                   "inputs")
    p.add_argument("--x0", type=_state_value, action="append", metavar="NAME=VALUE",
                   help="with --model: initial value of a state (a DOF's displacement, or "
                   "NAME_dot its velocity; repeatable; the others start at 0)")
    p.add_argument("--input", type=_input_signal, action="append", metavar="NAME=SIGNAL",
                   help="with --model: a force on an [io] input, VALUE (constant from t = 0), "
                   "step:VALUE:T0 or sine:AMPLITUDE:HZ (repeatable)")
    add_controller_option(p)
    p.add_argument("--switch-on", type=positive_arg("switch-on time", "s"), metavar="S",
                   help="with --controller: apply its moments from this time on (default 0)")
    p.add_argument("--saturation", type=positive_arg("saturation", "N m"), metavar="NM",
                   help="with --controller: largest moment each actuator applies (N m)")
    add_plot_option(p, "the response over time, one axes per kind of signal (with --model: "
                    "the [io] sensors, split into displacements and velocities, and with "
                    "--controller the actuator forces on a third; without sensors, and for a "
                    "[nonlinear] file, the DOFs' displacements; the coupled model: "
                    "theta_M_dot and q3_dot (rad/s) above q1 (rad); with --controller: q1 and "
                    "the applied moments on a second scale)")
    p.set_defaults(func=_cmd_simulate)
