"""``poles``, ``critical-speed`` and ``boundary``: stability of the brake."""

from __future__ import annotations

import json
import sys
import warnings

import numpy as np

from brakectl.cli.arguments import (
    add_cluster_options,
    add_controller_option,
    add_params_options,
    angles_arg,
    check_outputs,
    cluster_from,
    cluster_note,
    model_from,
    model_label,
    range_arg,
    set_text,
    speed_arg,
    vary_arg,
    with_controller,
)
from brakectl.cli.outputs import add_plot_option, write_plot
from brakectl.models.contract import as_family, parameter_unit
from brakectl.models.family import SpeedFamily
from brakectl.models.paramfile import parse_angle
from brakectl.models.params import Params
from brakectl.models.state_family import StateFamily
from brakectl.stability.range import DEFAULT_RANGE


def _band_arg(text: str) -> tuple[float, float]:
    import argparse

    from brakectl.stability.critical_speed import check_band

    try:
        return check_band(float(x) for x in text.split(":"))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(
            f"band {text!r} is not LO:HI in Hz with 0 <= LO < HI (e.g. 1000:16000): {exc}"
        ) from None


def _cmd_poles(args) -> int:
    base = model_from(args)
    model = with_controller(args, base)
    check_outputs(args)
    # the eigenvalues of the state matrix (for the paper's brake: brake_system's A; for a
    # closed loop: its A(speed)), without paying for importing python-control
    if args.modes is None and args.plot is None:
        poles = as_family(model).poles(args.speed)
    else:  # the --modes least stable (Im >= 0), verified subspace poles or dense ones;
        # --plot: the pole map at this one speed draws them
        from brakectl.stability.poles.pole_map import pole_map

        at_speed = pole_map(model, [args.speed], modes=args.modes)
        poles = at_speed.poles[0]
        write_plot(at_speed.plot, args)
    poles = sorted(poles, key=(lambda z: (-z.imag, -z.real)) if args.modes is None
                   else (lambda z: -z.real))  # modes: least stable first
    if args.json:
        out = {"speed": args.speed,
               "poles": [{"re": float(z.real), "im": float(z.imag)} for z in poles]}
        if args.controller is not None:
            out["controller"] = args.controller
        print(json.dumps(out))
        return 0
    what = ("poles" if args.modes is None else
            f"{args.modes} least stable mode{'s' if args.modes > 1 else ''}")
    print(f"{what} of the {model_label(base)}{_with(args)} at speed {args.speed:g} rad/s")
    header = ("growth rate (1/s)", "Im (rad/s)", "frequency (Hz)", "damping ratio")
    print(" ".join(f"{h:>{w}}" for h, w in zip(header, (18, 14, 15, 14), strict=True)))
    for z in poles:
        zeta = -z.real / abs(z) if abs(z) > 0 else float("nan")
        print(f"{z.real:18.6g} {z.imag:14.8g} {z.imag / (2 * np.pi):15.8g} {zeta:14.4g}")
    unstable = sum(z.real > 0 for z in poles)
    kind = "poles" if args.modes is None else "of these modes"
    print("stable" if unstable == 0 and args.modes is None else
          "none of these modes grows" if unstable == 0 else
          f"unstable: {unstable} {kind} with growth rate > 0")
    return 0


def _add_cutoff(p) -> None:
    p.add_argument("--cutoff", type=float, metavar="HZ",
                   help="analyse a model above 150 DOF on its undamped modes below HZ, checked "
                   "on the full model (default with --band: twice its upper end)")


def _cutoff_note(args, results) -> None:
    """One stderr line when ``--cutoff`` was given but the model was analysed whole (at most
    150 DOF, or a first-order family such as a closed loop: the certified scan of the full
    model is exact and cheap there; or at least half its modes below the cutoff, where the
    modal basis would keep nearly all of them), so the cutoff is not used."""
    if args.cutoff is None or any(r.method == "reduced" for r in results):
        return
    from brakectl.stability.engines.table import REDUCE_ABOVE_DOF

    model = results[0].model
    if isinstance(model, SpeedFamily) and not model.is_complex and model.n > REDUCE_ABOVE_DOF:
        from brakectl.models.reduction import modes_below

        print(f"brakectl: note: --cutoff {args.cutoff:g} Hz not used: "
              f"{modes_below(model, args.cutoff)} of the model's {model.n} undamped modes lie "
              f"below it, too many for the modal basis to pay; the whole model is certified "
              f"(method {results[0].method!r})", file=sys.stderr)
        return
    size = (f"{model.n} DOF" if isinstance(model, SpeedFamily) else
            "a first-order model" if isinstance(model, StateFamily) else "2 DOF")
    print(f"brakectl: note: --cutoff {args.cutoff:g} Hz not used: the model ({size}) is "
          "analysed whole by the certified scan, exact at this size (the modal basis is "
          "for models above 150 DOF)", file=sys.stderr)


def _with(args) -> str:
    """`` with controller FILE`` when ``--controller`` is given, and the ``--set`` values."""
    return (f" with controller {args.controller}" if args.controller else "") + set_text(args)


def _cmd_critical_speed(args) -> int:
    from brakectl.stability.critical_speed import ReductionFallbackWarning, critical_speeds

    base = model_from(args)
    model = with_controller(args, base)
    check_outputs(args)
    scheduler, workers = cluster_from(args)
    with warnings.catch_warnings(record=True) as caught:  # auto's fallback: a note
        warnings.simplefilter("always", ReductionFallbackWarning)
        result = critical_speeds(model, args.range, frequency_band=args.band,
                                 cutoff_hz=args.cutoff, scheduler=scheduler, workers=workers)
    for w in caught:  # the fallback as one line; any other warning as Python shows it
        if issubclass(w.category, ReductionFallbackWarning):
            print(f"brakectl: note: {w.message}", file=sys.stderr)
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    _cutoff_note(args, [result])
    cluster_note(args, result.cluster is not None, result.model)
    write_plot(result.plot, args)
    if args.json:
        print(json.dumps(result.to_dict()))
        return 0
    lo, hi = result.speed_range
    print(f"crossings of the {model_label(base)}{_with(args)} in {lo:g}..{hi:g} rad/s")
    if result.lower_end:  # the critical speed, said before any crossing above it
        print(result.lower_end)
    if result.crossings:
        print(f"{'speed (rad/s)':>20} {'direction':>15} {'frequency (Hz)':>15}")
        for c in result.crossings:
            print(f"{c.speed:20.12g} {c.direction:>15} {c.frequency_hz:15.8g}")
    print(result.summary)
    return 0


def _grid(model: Params | SpeedFamily | StateFamily, name: str, lo: str, hi: str, n: int,
          log: bool) -> np.ndarray:
    unit = parameter_unit(model, name)  # unknown name -> ValueError; a closed loop: gain, ...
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
    from brakectl.models.brake import check_brake_parameter
    from brakectl.results import write_csv
    from brakectl.stability.boundary import StabilityBoundary, stability_boundary

    name, lo, hi, n = args.vary
    model = model_from(args, override_alpha=False, varied=(name,))
    if isinstance(model, SpeedFamily) and args.alpha is not None:
        raise ValueError("--alpha is a parameter of the paper's brake; it does not apply to "
                         "--model (vary a named factor of the model file instead)")
    loop = with_controller(args, model)  # a closed loop adds the factor "gain"
    if isinstance(model, Params) and (loop is model or name != "gain"):
        check_brake_parameter(model, name)  # T_m, Z_p, ...: refused with the reason
    values = _grid(loop, name, lo, hi, n, args.log)
    if name == "alpha" and args.alpha is not None:
        raise ValueError("--alpha cannot be combined with --vary alpha=...")
    if isinstance(model, SpeedFamily):  # one boundary; "alpha": null as when alpha varies
        alphas, bases = [None], [loop]
    else:
        alphas = args.alpha if args.alpha is not None else [model.brake.alpha]
        bases = [with_controller(args, model.with_value("alpha", a)) for a in alphas]
    for b in bases:  # validate every parameter set before any work is done
        for v in values:
            b.with_value(name, v)
    check_outputs(args)  # '' too: an empty path is an error, not "no --csv"
    scheduler, workers = cluster_from(args)
    results = [stability_boundary(b, name, values, args.range, frequency_band=args.band,
                                  cutoff_hz=args.cutoff, scheduler=scheduler, workers=workers)
               for b in bases]
    _cutoff_note(args, [r.results[0] for r in results])
    write_plot(lambda: _plot_boundaries(results, alphas), args)
    cluster_note(args, any(x.cluster is not None for r in results for x in r.results),
                 results[0].model)
    if args.csv is not None:
        first = results[0]
        if alphas == [None] or name == "alpha":
            write_csv(args.csv, [first.value_column, *StabilityBoundary.CSV_HEADER],
                      first.rows())
        else:
            write_csv(args.csv, ["alpha_rad", first.value_column, *StabilityBoundary.CSV_HEADER],
                      ([a, *row] for a, r in zip(alphas, results, strict=True)
                       for row in r.rows()))
        print(f"wrote {args.csv}", file=sys.stderr)
    if args.json:
        print(json.dumps({"name": name, "boundaries": [
            dict(alpha=None if name == "alpha" else a, **r.to_dict())
            for a, r in zip(alphas, results, strict=True)]}))
        return 0
    for a, r in zip(alphas, results, strict=True):
        fixed = "" if name == "alpha" or a is None else f"alpha = {np.degrees(a):.6g} deg, "
        print(f"critical speed over {name} ({fixed}"
              f"range {r.speed_range[0]:g}..{r.speed_range[1]:g} rad/s)")
        print(f"{name:>14} {'branch':>6} {'speed (rad/s)':>18} {'direction':>15} "
              f"{'frequency (Hz)':>15}")
        branch = {id(c): j for res, ids in zip(r.results, r.branch_ids, strict=True)
                  for c, j in zip(res.crossings, ids, strict=True)}  # the notes name them
        for v, res in zip(r.values, r.results, strict=True):
            if not res.crossings or res.lower_end:  # the lower end's instability first
                print(f"{v:14.6g}   {res.summary if not res.crossings else res.lower_end}")
            for c in res.crossings:
                print(f"{v:14.6g} {branch[id(c)]:>6} {c.speed:18.10g} {c.direction:>15} "
                      f"{c.frequency_hz:15.8g}")
        for e in r.events:
            print(f"  note: {e}")
    return 0


def _plot_boundaries(results, alphas):
    """The boundary's ``.plot()``; with several ``--alpha`` each on the same axes, labelled."""
    if len(results) == 1:
        return results[0].plot()
    from brakectl.plot.style import PALETTE

    ax = None
    for i, (a, r) in enumerate(zip(alphas, results, strict=True)):
        ax = r.plot(ax=ax, label=f"α = {np.degrees(a):.4g}°", color=PALETTE[i % len(PALETTE)])
    return ax


def register(sub) -> None:
    p = sub.add_parser("poles", help="poles of the brake (or a model file) at one disc speed")
    add_params_options(p, model=True)
    p.add_argument("--speed", type=speed_arg, required=True,
                   help="disc speed (rad/s, > 0; or e.g. 600rpm)")
    add_controller_option(p)
    p.add_argument("--modes", type=int, metavar="K",
                   help="only the K least stable modes (poles with Im >= 0, largest growth "
                   "rate)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_plot_option(p, "the poles in the complex plane (PoleMap.plot at this speed)")
    p.set_defaults(func=_cmd_poles)

    p = sub.add_parser("critical-speed",
                       help="every crossing of an eigenvalue through the imaginary axis")
    add_params_options(p, model=True)
    p.add_argument("--range", type=range_arg, default=DEFAULT_RANGE, metavar="LO:HI",
                   help="disc speed range in rad/s or rpm (default 0.01:1e4; e.g. 10rpm:1000rpm)")
    add_controller_option(p)
    p.add_argument("--band", type=_band_arg, metavar="LO:HI",
                   help="report only modes with frequency in LO..HI Hz, e.g. 1000:16000")
    _add_cutoff(p)
    add_cluster_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_plot_option(p, "the largest growth rate over the range, crossings marked")
    p.set_defaults(func=_cmd_critical_speed)

    p = sub.add_parser("boundary", help="critical speeds as a function of a second parameter")
    add_params_options(p, alpha=False, model=True)
    p.add_argument("--vary", type=vary_arg, required=True, metavar="NAME=LO:HI:N",
                   help="parameter (or named factor of --model) and its grid, e.g. "
                   "k=1e5:1e8:60, alpha=10deg:90deg:30, friction=0.5:1.5:20")
    p.add_argument("--log", action="store_true", help="geometric instead of linear grid")
    p.add_argument("--alpha", type=angles_arg, metavar="A1[,A2...]",
                   help="one boundary per phase angle, e.g. 30deg,45deg")
    p.add_argument("--range", type=range_arg, default=DEFAULT_RANGE, metavar="LO:HI",
                   help="disc speed range in rad/s or rpm (default 0.01:1e4; e.g. 10rpm:1000rpm)")
    add_controller_option(p)
    p.add_argument("--band", type=_band_arg, metavar="LO:HI",
                   help="report only modes with frequency in LO..HI Hz, e.g. 1000:16000")
    _add_cutoff(p)
    add_cluster_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--csv", metavar="PATH", help="also write the boundary as CSV")
    add_plot_option(p, "the critical speed over the parameter (one line per --alpha)")
    p.set_defaults(func=_cmd_boundary)
