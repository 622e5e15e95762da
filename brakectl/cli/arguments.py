"""Argument types and the parameter options shared by the sub-commands."""

from __future__ import annotations

import argparse

import numpy as np

from brakectl.models.family import SpeedFamily, check_speed_limits
from brakectl.models.paramfile import load_params, parse_angle
from brakectl.models.params import PRESETS, Params, preset
from brakectl.stability.range import check_range

EXIT_USAGE = 2


class UsageError(Exception):
    """Bad input on the command line: reported in one line (``brakectl: error: ...``), exit
    status 2."""


class Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump; the sub-command named
        command = self.prog.partition(" ")[2]
        raise UsageError(f"{command}: {message}" if command else message)


def speed_arg(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"speed {text!r} is not a number (rad/s)") from None
    try:
        check_speed_limits(value)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return value


def angle_arg(text: str) -> float:
    try:
        return parse_angle(text.strip(), "alpha")
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def range_arg(text: str) -> tuple[float, float]:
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


def angles_arg(text: str) -> list[float]:
    return [angle_arg(part) for part in text.split(",") if part.strip()] or [angle_arg(text)]


def vary_arg(text: str) -> tuple[str, str, str, int]:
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


def positive_arg(what: str, unit: str):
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


def add_params_options(p: argparse.ArgumentParser, alpha: bool = True,
                       model: bool = False) -> None:
    """``--params FILE`` | ``--preset NAME`` (| ``--model FILE`` with ``model=True``),
    and ``--alpha`` with ``alpha=True``."""
    src = p.add_mutually_exclusive_group()
    src.add_argument("--params", metavar="FILE", help="TOML parameter file")
    src.add_argument("--preset", choices=sorted(PRESETS), default=None,
                     help="built-in parameter set (default: paper)")
    if model:
        src.add_argument("--model", metavar="FILE",
                         help="model file instead of the paper's brake: .toml model file, "
                         ".npz or .mat with M, C0, C1, G, K0, K2, or a bundled model "
                         "(disk_brake100)")
    if alpha:
        p.add_argument("--alpha", type=angle_arg, metavar="ANGLE",
                       help="override the phase angle alpha (radians or e.g. 30deg)")


def model_from(args, override_alpha: bool = True) -> Params | SpeedFamily:
    """The ``--model`` file's speed family, else the parameters of :func:`params_from`."""
    if getattr(args, "model", None) is None:
        return params_from(args, override_alpha)
    if override_alpha and getattr(args, "alpha", None) is not None:
        raise ValueError("--alpha is a parameter of the paper's brake; it does not apply to "
                         "--model (vary a named factor of the model file instead)")
    from brakectl.models.model_file import load_model

    return load_model(args.model)


def model_label(model: Params | SpeedFamily) -> str:
    """``four-contact brake`` / ``model disk_brake100 (100 DOF)`` for headings."""
    if isinstance(model, Params):
        return f"{model.model.replace('_', '-')} brake"
    return f"model {model.name or 'from file'} ({model.n} DOF)"


def params_from(args, override_alpha: bool = True) -> Params:
    params = load_params(args.params) if args.params else preset(args.preset or "paper")
    if getattr(args, "alpha", None) is not None and params.model == "two_contact":
        raise ValueError("--alpha: the two_contact model has no phase angle (one contact "
                         "per disc face), so --alpha would change nothing")
    if override_alpha and getattr(args, "alpha", None) is not None:
        params = params.with_value("alpha", args.alpha)
    return params


def add_controller_option(p: argparse.ArgumentParser) -> None:
    """``--controller FILE``: close the loop with the controller of a TOML file."""
    p.add_argument("--controller", metavar="FILE",
                   help="close the loop with the LTI controller in this TOML file "
                   "(u = -(C x + D y), x' = A x + B y; see README, 'Feedback')")


def with_controller(args, model: Params | SpeedFamily):
    """``model``, or with ``--controller FILE`` the closed loop of the brake and that
    controller (:func:`brakectl.closed_loop`); a bad file is a one-line ``ValueError``."""
    if getattr(args, "controller", None) is None:
        return model
    if not isinstance(model, Params):
        raise ValueError("--controller closes the loop of the paper's brake (actuators M1, M2);"
                         " a --model file names no actuator inputs")
    from brakectl.feedback.closed_loop import closed_loop
    from brakectl.feedback.controller_file import load_controller

    controller = load_controller(args.controller)
    try:
        return closed_loop(model, controller)
    except ValueError as exc:
        raise ValueError(f"controller file {args.controller!r}: {exc}") from None
