"""``--csv FILE`` and ``--plot FILE`` of the sub-commands: a result written as CSV and its
``.plot()`` figure saved as PNG, SVG or PDF (the format from the suffix), once for all."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

PLOT_FORMATS = ("png", "svg", "pdf")
"""Formats of ``--plot FILE``, named by the file's suffix."""


def plot_file_arg(text: str) -> str:
    """The path of ``--plot``: its suffix must name a format of :data:`PLOT_FORMATS`."""
    if _plot_format(text) not in PLOT_FORMATS:
        raise argparse.ArgumentTypeError(
            f"{text!r} must end in .png, .svg or .pdf (the suffix names the image format)")
    return text


def _plot_format(path: str) -> str:
    return Path(path).suffix.lower().removeprefix(".")


def add_plot_option(p: argparse.ArgumentParser, what: str) -> None:
    """``--plot FILE``: also draw ``what`` (the result's ``.plot()``) to FILE."""
    p.add_argument("--plot", type=plot_file_arg, metavar="FILE",
                   help=f"also draw {what} (the format from the suffix: .png, .svg, .pdf)")


def write_plot(draw, args) -> None:
    """With ``--plot FILE``: save the figure ``draw()`` makes (a result's ``.plot``) there."""
    if getattr(args, "plot", None) is None:
        return
    from brakectl.plot.style import save_plot

    save_plot(draw, args.plot, _plot_format(args.plot))
    print(f"wrote {args.plot}", file=sys.stderr)


def write_outputs(result, args) -> None:
    """Write ``result`` to ``--csv`` and its ``plot()`` to ``--plot`` where given."""
    if getattr(args, "csv", None) is not None:
        result.to_csv(args.csv)
        print(f"wrote {args.csv}", file=sys.stderr)
    write_plot(result.plot, args)
