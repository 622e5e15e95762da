"""The ``brakectl`` command line.

Every sub-command reads a parameter file (``--params FILE``) or a preset (``--preset``,
default ``paper``). ``--json`` prints exactly one JSON object on stdout. Each sub-command
lives in the module of its concept and adds itself through ``register(sub)``.

Exit statuses mean one thing each (:data:`EXIT_STATUSES`): 0 done, 1 a result that cannot
be certified (nothing is reported), 2 bad input, 3 an internal error (a bug in brakectl or a
library it calls), 130 interrupted, 141 stdout's reader went away. Every error is one line
on stderr starting ``brakectl: error:``; ``--debug`` (before or after the sub-command) adds
the traceback.
"""

from __future__ import annotations

import argparse
import linecache
import os
import re
import sys
import traceback
from pathlib import Path

from brakectl import __version__
from brakectl.cli import (
    chart,
    coupled,
    critical_value,
    design,
    floquet,
    limit_cycles,
    mac,
    report,
    stability,
    study,
)
from brakectl.cli.arguments import EXIT_USAGE, Parser, UsageError
from brakectl.stability.certification import CertificationError

EXIT_UNCERTIFIED = 1
"""Exit status of a result that cannot be certified (:class:`CertificationError`)."""

EXIT_INTERNAL = 3
"""Exit status of an internal error: an exception brakectl did not raise on purpose."""

EXIT_INTERRUPTED = 130

EXIT_BROKEN_PIPE = 141
"""Exit status when stdout's reader has closed the pipe, as for a process ended by SIGPIPE."""

EXIT_STATUSES = {0: "done", EXIT_UNCERTIFIED: "a result that cannot be certified",
                 EXIT_USAGE: "bad input", EXIT_INTERNAL: "internal error",
                 EXIT_INTERRUPTED: "interrupted", EXIT_BROKEN_PIPE: "stdout closed"}

DEBUG = "--debug"
"""Show the traceback of an error (accepted anywhere before a ``--`` argument)."""

_PACKAGE = Path(__file__).resolve().parent.parent

COMMANDS = (stability, critical_value, chart, mac, design, report, coupled, floquet, study,
            limit_cycles)
"""Modules whose ``register(sub)`` adds their sub-commands, in the order of ``--help``."""


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="brakectl",
        description="Disc-brake squeal and its coupling with a helical gear drive: poles, "
        "critical speeds, stability boundaries.",
    )
    parser.add_argument("--version", action="version", version=f"brakectl {__version__}")
    parser.add_argument(DEBUG, action="store_true",
                        help="show the traceback of an error (also after the sub-command)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)

    for module in COMMANDS:
        module.register(sub)
    return parser


def _take_debug(argv: list[str]) -> tuple[list[str], bool]:
    """``argv`` without ``--debug`` (before any ``--``), and whether it was there."""
    end = argv.index("--") if "--" in argv else len(argv)
    rest = [a for a in argv[:end] if a != DEBUG] + argv[end:]
    return rest, len(rest) < len(argv)


_NEGATIVE_VALUE = re.compile(r"-(\d|\.\d|inf|nan)", re.IGNORECASE)


def _join_negative_values(argv: list[str]) -> list[str]:
    """``--option -1:100`` as ``--option=-1:100``: argparse takes a value that starts with
    ``-`` and is not a plain negative number (``-1:100``, ``-1e3``, ``-inf``) for an option
    and says only "expected one argument"; joined, the option's own check names what is
    wrong with the value (before any ``--``)."""
    end = argv.index("--") if "--" in argv else len(argv)
    out, i = [], 0
    while i < end:
        a = argv[i]
        if (a.startswith("--") and "=" not in a and i + 1 < end
                and _NEGATIVE_VALUE.match(argv[i + 1])):
            out.append(f"{a}={argv[i + 1]}")
            i += 2
        else:
            out.append(a)
            i += 1
    return out + argv[end:]


def is_bad_input(exc: ValueError) -> bool:
    """A ``ValueError`` that brakectl raised on purpose (a ``raise`` statement of brakectl
    is its innermost frame): bad input. One raised inside numpy, scipy, CasADi, ... (e.g.
    numpy's "matmul: dimension mismatch") is an internal error, whatever its type."""
    tb = exc.__traceback__
    if tb is None:
        return True  # made, not raised: e.g. by a test
    while tb.tb_next is not None:
        tb = tb.tb_next
    path = Path(tb.tb_frame.f_code.co_filename).resolve()
    if not path.is_relative_to(_PACKAGE):
        return False
    return linecache.getline(str(path), tb.tb_lineno).lstrip().startswith("raise")


def _error(text: str, status: int, debug: bool) -> int:
    if debug:
        traceback.print_exc(file=sys.stderr)
    print(f"brakectl: error: {text}", file=sys.stderr)
    return status


def main(argv: list[str] | None = None) -> int:
    argv, debug = _take_debug(list(sys.argv[1:] if argv is None else argv))
    argv = _join_negative_values(argv)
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
        return _error(str(exc), EXIT_USAGE, debug)
    except ValueError as exc:
        if is_bad_input(exc):
            return _error(str(exc), EXIT_USAGE, debug)
        return _internal(exc, debug)
    except CertificationError as exc:
        return _error(f"uncertified result, nothing reported: {exc}", EXIT_UNCERTIFIED, debug)
    except KeyboardInterrupt:
        print("brakectl: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as exc:  # noqa: BLE001 - anything else is a bug: one line, status 3
        return _internal(exc, debug)


def _internal(exc: Exception, debug: bool) -> int:
    first = (str(exc).strip().splitlines() or [""])[0]
    how = "traceback above" if debug else f"run again with {DEBUG} for the traceback"
    return _error(f"internal error (a bug in brakectl, not in your input): "
                  f"{type(exc).__name__}: {first} ({how})", EXIT_INTERNAL, debug)


if __name__ == "__main__":
    sys.exit(main())
