"""``study``: squeal propensity of a brake under parameter scatter, on dask.distributed."""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from brakectl.cli.arguments import (
    add_params_options,
    check_outputs,
    count_arg,
    model_from,
    params_from,
    positive_arg,
    range_arg,
)
from brakectl.cli.outputs import add_plot_option, write_plot
from brakectl.models.paramfile import parse_speed
from brakectl.stability.range import DEFAULT_RANGE


def speeds_arg(text: str) -> np.ndarray:
    """``LO:HI:N``: N evenly spaced operating speeds (rad/s; LO and HI also e.g. ``600rpm``)."""
    parts = text.split(":")
    try:
        if len(parts) != 3:
            raise ValueError
        n = int(parts[2])
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--speeds {text!r} is not LO:HI:N in rad/s (e.g. 1:100:50 or 10rpm:900rpm:50)"
        ) from None
    try:
        lo, hi = (parse_speed(p, "--speeds end") for p in parts[:2])
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"--speeds {text!r}: {exc}") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo < hi and n >= 2):
        raise argparse.ArgumentTypeError(f"--speeds {text!r} needs 0 < LO < HI and N >= 2")
    return np.linspace(lo, hi, n)


def _cmd_study(args) -> int:
    from pathlib import Path

    from brakectl.results import count
    from brakectl.studies.study import study
    from brakectl.studies.summary import propensity, rank_correlation

    if args.model is not None:  # its named factors are scattered by [scatter.factors]
        model = model_from(args, override_alpha=False)
    elif args.params and not args.set:
        model = args.params
    else:
        model = params_from(args, override_alpha=False)
    check_outputs(args)
    parts = Path(args.out).with_name(Path(args.out).name + ".parts")
    try:
        ds = study(model, args.scatter, args.speeds, speed_range=args.range, n=args.n,
                   batch_size=args.batch_size, client=args.scheduler, out=args.out,
                   resume=args.resume, connect_timeout=args.connect_timeout,
                   model_file=args.model)
    except KeyboardInterrupt:
        kept = len(list(parts.glob("batch-*.nc"))) if parts.is_dir() else 0
        print(f"brakectl: interrupted; kept {count(kept, 'finished batch', 'finished batches')}"
              f" in {str(parts)!r}: run the same command with --resume to finish",
              file=sys.stderr)
        return 130
    prop = propensity(ds)
    write_plot(prop.plot, args)
    sens = rank_correlation(ds) if prop.n_ok >= 3 else None
    n = ds.sizes["sample"]
    batches = -(-n // args.batch_size)
    if args.json:
        out = {"out": str(args.out), "n_samples": n, "n_ok": prop.n_ok,
               "n_failed": prop.n_failed, "batches": batches,
               "batches_resumed": int(ds.attrs["batches_resumed"]),
               "propensity": prop.to_dict(),
               "spearman": sens.to_dict()["spearman"] if sens else []}
        print(json.dumps(out))
        return 0
    print(f"wrote {args.out}: {count(n, 'sample')} ({prop.n_ok} certified, {prop.n_failed} "
          f"not), {count(batches, 'batch', 'batches')} ({ds.attrs['batches_resumed']} resumed)")
    print(f"  {prop.describe_peak()}")
    for i in sorted({0, len(prop) // 2, len(prop) - 1}):
        print(f"  squeal propensity at {prop.speeds[i]:g} rad/s: {100 * prop.fraction[i]:.1f} % "
              f"({100 * prop.lower[i]:.1f}..{100 * prop.upper[i]:.1f} %, 95 % Wilson)")
    if sens:
        print("  Spearman rho of the critical speed: "
              + ", ".join(f"{k} {r:+.2f}" for k, r in zip(sens.names, sens.rho, strict=True)))
    return 0


def register(sub) -> None:
    p = sub.add_parser("study", help="squeal propensity under parameter scatter "
                       "(samples of a scatter file, on dask.distributed)")
    add_params_options(p, alpha=False, model=True)
    p.add_argument("--scatter", metavar="FILE", required=True, help="TOML scatter file")
    p.add_argument("--out", metavar="FILE", required=True, help="netCDF file to write")
    p.add_argument("--n", type=count_arg, metavar="N",
                   help="number of samples (default: the scatter file's n)")
    p.add_argument("--speeds", type=speeds_arg, metavar="LO:HI:N", default=None,
                   help="operating speeds, N evenly spaced (rad/s or rpm; default 1:100:50)")
    p.add_argument("--range", type=range_arg, metavar="LO:HI", default=DEFAULT_RANGE,
                   help="speed range searched for crossings (rad/s or rpm; default 0.01:1e4)")
    p.add_argument("--batch-size", type=count_arg, metavar="N", default=1024,
                   help="samples per task (default 1024)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="dask scheduler to run on (default: a local cluster, one worker per core)")
    p.add_argument("--connect-timeout", type=positive_arg("--connect-timeout", "s"),
                   default=10.0, metavar="SECONDS",
                   help="seconds to wait for --scheduler (default 10)")
    p.add_argument("--resume", action="store_true",
                   help="finish an interrupted study from OUT.parts/")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_plot_option(p, "the squeal propensity over the speeds, with its confidence band")
    p.set_defaults(func=_cmd_study)
