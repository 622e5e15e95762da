"""``report``: the engineering report of one brake design."""

from __future__ import annotations

from brakectl.cli.arguments import UsageError, add_params_options, model_from, range_arg


def _cmd_report(args) -> int:
    import dataclasses
    import sys
    import warnings
    from pathlib import Path

    from brakectl.report.build import build_report
    from brakectl.report.settings import ReportSettings
    from brakectl.report.study import UncheckedStudyWarning

    params = model_from(args, brake_only=False)
    out = Path(args.out).resolve()
    settings = ReportSettings.quick() if args.quick else ReportSettings()
    if args.range is not None:
        settings = dataclasses.replace(settings, speed_range=args.range)
    source = (args.model or args.params or f"preset {args.preset or 'paper'}") + (
        f", with --set {' '.join(f'{n}={v}' for n, v in args.set)}" if args.set else "")
    shown = warnings.showwarning

    def one_line(message, category, *rest, **kwargs):  # ours: one line, at once
        if issubclass(category, UncheckedStudyWarning):
            print(f"brakectl: warning: {message}", file=sys.stderr)
        else:
            shown(message, category, *rest, **kwargs)

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("always", UncheckedStudyWarning)
            warnings.showwarning = one_line
            folder = build_report(params, out, settings=settings, source=source,
                                  study=args.study,
                                  set_by_user=tuple(n for n, _ in args.set or ()))
    except OSError as exc:
        raise UsageError(f"report: cannot write {str(out)!r}: "
                         f"{exc.strerror or exc}") from None
    print(f"wrote {folder / 'report.html'} and {folder / 'report.pdf'}")
    return 0


def register(sub) -> None:
    p = sub.add_parser("report", help="engineering report (HTML and PDF) of a brake design")
    add_params_options(p, alpha=False, model=True)
    p.add_argument("--range", type=range_arg, default=None, metavar="LO:HI",
                   help="disc speed range in rad/s or rpm of the crossings (default 0.01:1e4; for "
                   "--model also of the root locus and the stability map)")
    p.add_argument("--out", metavar="DIR", default="report",
                   help="report folder to write report.html and report.pdf to (default: report)")
    p.add_argument("--quick", action="store_true",
                   help="coarser grids and shorter simulations (a fast preview)")
    p.add_argument("--study", metavar="FILE",
                   help="a study file (brakectl study --out FILE): adds a section on squeal "
                   "propensity under scatter")
    p.set_defaults(func=_cmd_report)
