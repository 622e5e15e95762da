"""``chart``: the stability chart of a model in two parameters."""

from __future__ import annotations

import json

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


def _cmd_chart(args) -> int:
    from brakectl.stability.chart import stability_chart

    names = (args.x[0], args.y[0])
    if "alpha" in names and args.alpha is not None:
        raise ValueError("--alpha cannot be combined with an alpha axis")
    base = model_from(args, varied=tuple(n for n in names if n != "speed"))
    model = with_controller(args, base)
    x = (args.x[0], *parameter_range(model, args.x, "--x"))
    y = (args.y[0], *parameter_range(model, args.y, "--y"))
    check_outputs(args)
    log = [a[0] for a, flag in ((x, args.logx), (y, args.logy)) if flag]
    scheduler, workers = cluster_from(args)
    chart = stability_chart(model, x, y, speed=args.speed, lines=args.lines, log=log,
                            scheduler=scheduler, workers=workers)
    from brakectl.models.contract import as_family
    from brakectl.stability.engines.distributed import pays

    cluster_note(args, pays(as_family(model)), model)
    write_outputs(chart, args)
    if args.json:
        print(json.dumps(chart.to_dict()))
        return 0
    print(f"stability chart of the {model_label(base)}{set_text(args)}: {x[0]} x {y[0]}")
    for i, c in enumerate(chart.curves):
        print(f"curve {i}: {len(c.x)} points, {x[0]} {c.x.min():.6g}..{c.x.max():.6g}, "
              f"{y[0]} {c.y.min():.6g}..{c.y.max():.6g}, {c.frequency_hz.min():.6g}.."
              f"{c.frequency_hz.max():.6g} Hz" + (", closed" if c.closed else ""))
    for r in sorted(chart.regions, key=lambda r: -r.area):
        print(f"region at {x[0]} = {r.x:.6g}, {y[0]} = {r.y:.6g}: {r.unstable_poles} unstable "
              f"poles ({100 * r.area:.3g}% of the box)")
    print(chart.summary)
    return 0


def register(sub) -> None:
    p = sub.add_parser("chart", help="stability chart in two parameters: every curve of "
                       "the crossing set and the unstable poles of each region")
    add_params_options(p, model=True)
    p.add_argument("--x", type=parameter_range_arg("--x"), required=True, metavar="NAME=LO:HI",
                   help="horizontal axis: speed (rad/s, or rpm: speed=10rpm:1000rpm) or a "
                   "parameter, e.g. speed=1:100")
    p.add_argument("--y", type=parameter_range_arg("--y"), required=True, metavar="NAME=LO:HI",
                   help="vertical axis, e.g. mu=0:1.5 or friction=0:2")
    p.add_argument("--speed", type=speed_arg,
                   help="disc speed (rad/s or e.g. 600rpm) of a chart of two other parameters "
                   "(needed when the model depends on the speed)")
    p.add_argument("--logx", action="store_true", help="logarithmic x axis (LO > 0)")
    p.add_argument("--logy", action="store_true", help="logarithmic y axis (LO > 0)")
    p.add_argument("--lines", type=int, default=5, metavar="N",
                   help="certified scan lines per axis, the edges included (default 5)")
    add_controller_option(p)
    add_cluster_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--csv", metavar="PATH", help="write one row per curve point")
    add_plot_option(p, "the chart")
    p.set_defaults(func=_cmd_chart)
