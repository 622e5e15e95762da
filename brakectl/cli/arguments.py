"""Argument types and the parameter options shared by the sub-commands."""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys

import numpy as np

from brakectl.models.family import SpeedFamily, check_speed_limits
from brakectl.models.paramfile import load_params, parse_angle, parse_speed
from brakectl.models.params import PRESETS, Params, field_info, preset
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
    """A disc speed in rad/s, or with a unit (``600rpm``), inside the model's limits."""
    try:
        return check_speed_limits(parse_speed(text))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def angle_arg(text: str) -> float:
    try:
        return parse_angle(text.strip(), "alpha")
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def range_arg(text: str) -> tuple[float, float]:
    """``LO:HI`` in rad/s, each end also with a unit (``10rpm:1000rpm``)."""
    parts = text.split(":")
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(
            f"range {text!r} is not LO:HI in rad/s (e.g. 0.01:1e4 or 10rpm:1000rpm)")
    try:
        return check_range([parse_speed(p, "range end") for p in parts])
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"range {text!r}: {exc}") from None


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


def set_arg(text: str) -> tuple[str, str]:
    """``NAME=VALUE`` of ``--set`` (the value is read against the model later)."""
    name, sep, value = text.partition("=")
    name, value = name.strip(), value.strip()
    if not sep or not name or not value or "=" in value:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not NAME=VALUE (e.g. mu=0.4, alpha=30deg, friction=0.45)")
    return name, value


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
                         ".npz or .mat with M, C1, C0, G, C2, Km1, K0, K1, K2 (any of "
                         "them), or a bundled model "
                         "(disk_brake100)")
    if alpha:
        p.add_argument("--alpha", type=angle_arg, metavar="ANGLE",
                       help="override the phase angle alpha (radians or e.g. 30deg)")
    p.add_argument("--set", type=set_arg, action="append", metavar="NAME=VALUE",
                   help="change one value of the model without editing a file (repeatable): "
                   "a parameter of --params/--preset in SI units (mu=0.4, k=8e6, "
                   "alpha=30deg), a named factor of --model (friction=1.2), or with "
                   "--controller the loop's gain or actuator_lag (s)")


LOOP_VALUES = {"gain": "-", "actuator_lag": "s"}
"""Values of a closed loop that ``--set`` changes with ``--controller`` (name: unit)."""


def set_values(args, varied: tuple[str, ...] = ()) -> dict[str, str]:
    """The ``--set`` values by name (as typed), in the order given.

    A name given twice, a name the command also varies (``varied``, e.g. ``boundary
    --vary``) and ``--set alpha`` with ``--alpha`` are refused (``ValueError``)."""
    out: dict[str, str] = {}
    for name, text in getattr(args, "set", None) or ():
        if name in out:
            raise ValueError(f"--set {name} given twice ({name}={out[name]} and {name}={text})")
        out[name] = text
    for name in varied:
        if name in out:
            raise ValueError(f"--set {name}={out[name]}: {name} is also varied by this command "
                             "(--vary); give it in one place")
    if "alpha" in out and getattr(args, "alpha", None) is not None:
        raise ValueError(f"--set alpha={out['alpha']} and --alpha both set alpha; give one")
    return out


def _number(name: str, text: str, unit: str) -> float:
    """The value ``text`` of ``--set name=text`` in ``unit`` (an angle also as ``30deg``)."""
    if unit == "rad":
        return parse_angle(text, f"--set {name}")
    try:
        return float(text)
    except ValueError:
        raise ValueError(f"--set {name}={text}: {text!r} is not a number "
                         f"({'dimensionless' if unit == '-' else unit})") from None


def set_params(params: Params, values: dict[str, str], *, brake_only: bool,
               command: str = "this command") -> Params:
    """``params`` with the ``--set`` values (all at once, so that e.g. ``k_min`` and
    ``k_max`` may be raised together) and checked as a parameter file is.

    ``brake_only``: the command analyses the brake alone, so a gear, load or initial-state
    value (which it does not depend on) is refused."""
    tables: dict[str, dict[str, float]] = {}
    for name, text in values.items():
        if name in LOOP_VALUES:
            raise ValueError(f"--set {name}={text}: {name} is a value of a closed loop; it "
                             "needs --controller FILE")
        try:
            table = params.table_of(name)
        except ValueError:
            known = _known_names(params, brake_only)
            raise ValueError(f"--set {name}={text}: unknown parameter {name!r}; the "
                             f"parameters are: {known}") from None
        if brake_only and table != "brake":
            raise ValueError(f"--set {name}={text}: {name} is a [{table}] parameter of the "
                             f"coupled brake-gear model; {command} analyses the brake alone, "
                             "which does not depend on it")
        if name == "alpha" and params.model == "two_contact":
            raise ValueError("--set alpha: the two_contact model has no phase angle (one "
                             "contact per disc face), so it would change nothing")
        tables.setdefault(table, {})[name] = _number(name, text, field_info(params, name)["unit"])
    try:
        for table, changed in tables.items():
            new = dataclasses.replace(params.tables[table], **changed)
            params = dataclasses.replace(params, **{table: new})
    except ValueError as exc:
        raise ValueError(f"--set {_culprit(params, tables, values)}: {exc}") from None
    return params


def _culprit(params: Params, tables: dict[str, dict[str, float]], values: dict[str, str]) -> str:
    """``NAME=VALUE`` of the ``--set`` value that is out of range by itself (else the
    values together break a rule, e.g. ``k_min <= k_max``: all of them)."""
    for table, changed in tables.items():
        for name, v in changed.items():
            try:
                dataclasses.replace(params.tables[table], **{name: v})
            except ValueError:
                return f"{name}={values[name]}"
    return " ".join(f"{n}={v}" for n, v in values.items())


def _known_names(params: Params, brake_only: bool) -> str:
    from brakectl.models.params import numeric_fields

    names = ([f.name for f in dataclasses.fields(params.brake)] if brake_only
             else numeric_fields(params))
    return ", ".join(names) + " (with --controller also gain, actuator_lag)"


def set_factors(family: SpeedFamily, values: dict[str, str]) -> SpeedFamily:
    """``family`` with the ``--set`` values of its named factors."""
    for name, text in values.items():
        try:
            family.value(name)
        except ValueError as exc:
            raise ValueError(f"--set {name}={text}: {exc}") from None
        try:
            family = family.with_value(name, _number(name, text, "-"))
        except ValueError as exc:
            raise ValueError(f"--set {name}={text}: {exc}") from None
    return family


def model_from(args, override_alpha: bool = True, *, brake_only: bool = True,
               varied: tuple[str, ...] = (), nonlinear: bool = False) -> Params | SpeedFamily:
    """The ``--model`` file's speed family, else the parameters of :func:`params_from`;
    with the ``--set`` values (see :func:`params_from` for ``brake_only`` and
    ``varied``). A model file with a ``[nonlinear]`` table gives its linearisation (the
    family of its matrices), or with ``nonlinear=True`` the nonlinear model itself
    (``limit-cycles``)."""
    if getattr(args, "model", None) is None:
        return params_from(args, override_alpha, brake_only=brake_only, varied=varied)
    if override_alpha and getattr(args, "alpha", None) is not None:
        raise ValueError("--alpha is a parameter of the paper's brake; it does not apply to "
                         "--model (vary a named factor of the model file instead)")
    from brakectl.models.model_file import load_model

    values = set_values(args, varied)
    if getattr(args, "controller", None) is not None:  # gain, actuator_lag: the loop's
        values = {k: v for k, v in values.items() if k not in LOOP_VALUES}
    model = set_factors(load_model(args.model), values)
    if not nonlinear and not isinstance(model, SpeedFamily):
        return model.linear_family()
    return model


def model_label(model: Params | SpeedFamily) -> str:
    """``four-contact brake`` / ``model disk_brake100 (100 DOF)`` for headings."""
    if isinstance(model, Params):
        return f"{model.model.replace('_', '-')} brake"
    return f"model {model.name or 'from file'} ({model.n} DOF)"


def params_from(args, override_alpha: bool = True, *, brake_only: bool = False,
                varied: tuple[str, ...] = ()) -> Params:
    """The ``--params`` file or ``--preset``, with ``--alpha`` and the ``--set`` values.

    ``brake_only``: the command analyses the brake alone (a ``--set`` of a gear value is
    refused); ``varied``: names the command varies (a ``--set`` of one is refused). The
    loop values ``gain``, ``actuator_lag`` are left to :func:`with_controller`."""
    values = set_values(args, varied)
    params = load_params(args.params) if args.params else preset(args.preset or "paper")
    if getattr(args, "alpha", None) is not None and params.model == "two_contact":
        raise ValueError("--alpha: the two_contact model has no phase angle (one contact "
                         "per disc face), so --alpha would change nothing")
    if override_alpha and getattr(args, "alpha", None) is not None:
        params = params.with_value("alpha", args.alpha)
    if getattr(args, "controller", None) is not None:
        values = {k: v for k, v in values.items() if k not in LOOP_VALUES}
    return set_params(params, values, brake_only=brake_only,
                      command=getattr(args, "command", None) or "this command")


def set_text(args) -> str:
    """`` (set mu=0.45, k=8e6)`` for headings when ``--set`` is given, else ``""``."""
    values = getattr(args, "set", None)
    return f" (set {', '.join(f'{n}={v}' for n, v in values)})" if values else ""


def add_controller_option(p: argparse.ArgumentParser) -> None:
    """``--controller FILE``: close the loop with the controller of a TOML file."""
    p.add_argument("--controller", metavar="FILE",
                   help="close the loop with the LTI controller in this TOML file "
                   "(u = -(C x + D y), x' = A x + B y; see README, 'Feedback')")


def with_controller(args, model: Params | SpeedFamily):
    """``model``, or with ``--controller FILE`` the closed loop of the brake and that
    controller (:func:`brakectl.closed_loop`), with the ``--set`` values of ``gain`` and
    ``actuator_lag``; a bad file or value is a one-line ``ValueError``."""
    if getattr(args, "controller", None) is None:
        return model
    if not isinstance(model, Params) and not model.inputs:
        raise ValueError(f"--controller: the {model_label(model)} declares no "
                         "actuators; add an [io] table (inputs = { NAME = \"B.npy\" }, "
                         "docs/model_files.md)")
    from brakectl.feedback.closed_loop import closed_loop
    from brakectl.feedback.controller_file import load_controller

    controller = load_controller(args.controller)
    try:
        loop = closed_loop(model, controller)
    except ValueError as exc:
        raise ValueError(f"controller file {args.controller!r}: {exc}") from None
    values = set_values(args)
    changed = {name: _number(name, values[name], unit)
               for name, unit in LOOP_VALUES.items() if name in values}
    if not changed:
        return loop
    try:  # as loop.with_value(name, v), which for actuator_lag needs a lag in the loop
        return closed_loop(model, controller, **changed)
    except ValueError as exc:
        raise ValueError(f"--set: {exc}") from None


def parameter_range_arg(option: str):
    """An argparse type for ``NAME=LO:HI`` of ``option`` (``--vary``, ``--x``): the name and the
    two texts, read against the model later (:func:`parameter_range`: angles may carry a unit,
    e.g. ``alpha=10deg:90deg``)."""
    def parse(text: str) -> tuple[str, str, str]:
        name, sep, spec = text.partition("=")
        parts = spec.split(":")
        if not sep or not name.strip() or len(parts) != 2 or not all(p.strip() for p in parts):
            raise argparse.ArgumentTypeError(
                f"{option} {text!r} is not NAME=LO:HI (e.g. speed=1:100, mu=0:1, friction=0:2, "
                "alpha=10deg:90deg)")
        return name.strip(), parts[0].strip(), parts[1].strip()

    return parse


def parameter_range(model, spec: tuple[str, str, str], option: str) -> tuple[float, float]:
    """``(lo, hi)`` of a ``NAME=LO:HI`` ``spec`` of ``option`` in the unit of the parameter of
    ``model`` (``rad/s`` for the speed, also as ``600rpm``; an angle also as ``30deg``); an
    unknown name or a bad number is a one-line ``ValueError``."""
    name, lo, hi = spec
    unit = "rad/s" if name == "speed" else model.unit(name)  # unknown name: ValueError
    conv = {"rad": lambda t: parse_angle(t, name),
            "rad/s": lambda t: parse_speed(t, name)}.get(unit, float)
    try:
        return conv(lo), conv(hi)
    except ValueError:
        shown = {"-": "dimensionless", "rad/s": "rad/s, or e.g. 600rpm"}.get(unit, unit)
        raise ValueError(f"{option} {name}={lo}:{hi}: LO and HI must be numbers ({shown})"
                         ) from None


def _check_writable(path: str, option: str) -> None:
    """Fail before the computation when ``path`` cannot be written (an existing file keeps its
    content, a new one is not left behind)."""
    try:
        existed = os.path.exists(path)
        open(path, "a").close()
        if not existed:
            os.remove(path)
    except OSError as exc:
        raise ValueError(f"cannot write {option} {path!r}: {exc.strerror}") from None


def check_outputs(args) -> None:
    """Fail before the computation when ``--csv`` or ``--plot`` cannot be written."""
    for option in ("--csv", "--plot"):
        path = getattr(args, option[2:], None)
        if path is not None:
            _check_writable(path, option)


def count_arg(text: str) -> int:
    """A count option (``--workers``, ``--n``, ``--batch-size``): a whole number >= 1."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"{text} must be >= 1")
    return n


def add_cluster_options(p: argparse.ArgumentParser) -> None:
    """``--scheduler ADDRESS`` and ``--workers N``: the certified scan of a large model on a
    dask cluster (sub-intervals of the range as tasks)."""
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="scan a large model on the dask scheduler at ADDRESS (tcp://host:8786), "
                   "or 'local' for a local cluster; default: no cluster")
    p.add_argument("--workers", type=count_arg, metavar="N",
                   help="worker processes of a local cluster (alone: a local cluster of N)")


def cluster_from(args) -> tuple[object, int | None]:
    """``(scheduler, workers)`` of the API from ``--scheduler`` and ``--workers``."""
    if args.workers is not None and args.scheduler not in (None, "local"):
        raise ValueError(f"--workers {args.workers} sets the size of a local cluster; the "
                         f"scheduler at {args.scheduler!r} has its own workers")
    if args.workers is not None:
        return "local", args.workers
    return args.scheduler, None


def cluster_note(args, distributed: bool, model) -> None:
    """One stderr line when a cluster was asked for but the scan ran here (a model too small
    for sub-intervals to pay, the 2-DOF Hurwitz count, or the reduced path)."""
    if distributed or (args.scheduler is None and args.workers is None):
        return
    from brakectl.models.contract import as_family
    from brakectl.stability.engines.distributed import DISTRIBUTE_ABOVE_STATES, states

    fam = as_family(model)
    print(f"brakectl: note: no cluster used: the model ({states(fam)} states) is analysed "
          f"here (the certified scan is distributed above {DISTRIBUTE_ABOVE_STATES} states, "
          "not the 2-DOF Hurwitz count or the reduced path)", file=sys.stderr)
