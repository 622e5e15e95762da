"""The ``brakectl`` command line.

Every sub-command reads a parameter file (``--params FILE``) or a preset (``--preset``,
default ``paper``). Bad input ends with exit status 2 and one line on stderr naming the
problem, never a traceback. ``--json`` prints exactly one JSON object on stdout. Each
sub-command lives in the module of its concept and adds itself through ``register(sub)``.
"""

from __future__ import annotations

import argparse
import os
import sys

from brakectl import __version__
from brakectl.cli import coupled, design, floquet, report, stability, study
from brakectl.cli.arguments import EXIT_USAGE, Parser, UsageError
from brakectl.stability.certification import CertificationError

EXIT_BROKEN_PIPE = 141
"""Exit status when stdout's reader has closed the pipe, as for a process ended by SIGPIPE."""

COMMANDS = (stability, design, report, coupled, floquet, study)
"""Modules whose ``register(sub)`` adds their sub-commands, in the order of ``--help``."""


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="brakectl",
        description="Disc-brake squeal and its coupling with a helical gear drive: poles, "
        "critical speeds, stability boundaries.",
    )
    parser.add_argument("--version", action="version", version=f"brakectl {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)

    for module in COMMANDS:
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        if args.command is None:
            parser.print_help()
            return EXIT_USAGE
        status = args.func(args)
        sys.stdout.flush()  # a closed pipe shows here, not at interpreter exit
        return status
    except BrokenPipeError:
        # the reader went away (``brakectl ... --json | head``): what it read was all it
        # wanted; leave quietly with the shell's status for a closed pipe (128 + SIGPIPE)
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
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
