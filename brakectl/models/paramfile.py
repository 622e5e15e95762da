"""Parameter files (TOML): reading, writing and angle strings with units.

A parameter file has a top-level ``model = "four_contact" | "two_contact"`` and one
table per subsystem (``[brake]``, ...). Keys left out take the ``paper`` preset's
values; an unknown key is an error that names it. Angles (fields in rad) take a
number in radians or a string with a unit: ``alpha = "30 deg"``. Disc speeds (on the
command line) take a number in rad/s or a string with a unit: ``"600 rpm"``
(:func:`parse_speed`).

Examples
--------
>>> import brakectl, tempfile, pathlib
>>> path = pathlib.Path(tempfile.mkdtemp()) / "p.toml"
>>> brakectl.save_params(brakectl.preset("paper").with_value("mu", 0.5), path)
>>> brakectl.load_params(path).brake.mu
0.5
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import re
import tomllib
from pathlib import Path

import tomli_w

from brakectl.models.params import Params, preset

_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"

_ANGLE = re.compile(rf"^\s*({_NUMBER})\s*(deg|degree|degrees|°|rad)?\s*$")

_SPEED = re.compile(rf"^\s*({_NUMBER})\s*(rpm|rad/s)?\s*$", re.IGNORECASE)

RPM = 2 * math.pi / 60
"""One revolution per minute in rad/s."""


def parse_angle(value: float | str, what: str = "angle") -> float:
    """An angle in radians from a number (radians) or a string such as ``"30 deg"``.

    Examples
    --------
    >>> round(parse_angle("90 deg"), 12) == round(math.pi / 2, 12)
    True
    >>> parse_angle(0.5)
    0.5
    """
    if isinstance(value, bool):
        raise ValueError(
            f"{what} must be an angle (radians or a string like '30 deg'), got {value!r}"
        )
    if isinstance(value, (int, float)):
        return float(value)
    if isinstance(value, str):
        m = _ANGLE.match(value)
        if m:
            number = float(m.group(1))
            unit = m.group(2) or "rad"
            return math.radians(number) if unit != "rad" else number
    raise ValueError(
        f"{what} = {value!r} is not an angle; give radians or a number with a unit, like '30 deg'"
    )


def parse_speed(value: float | str, what: str = "speed") -> float:
    """A disc speed in rad/s from a number (rad/s) or a string such as ``"600 rpm"``
    (``rpm``: revolutions per minute, 1 rpm = 2 pi / 60 rad/s; ``rad/s`` may be written).

    Only the unit is read here; the speed's limits are the model's
    (:func:`brakectl.models.family.check_speed_limits`).

    Examples
    --------
    >>> parse_speed("60rpm") == 2 * math.pi
    True
    >>> parse_speed("12.5 rad/s"), parse_speed(3)
    (12.5, 3.0)
    """
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    if isinstance(value, str):
        with contextlib.suppress(ValueError):  # a bare number ("nan" too: the limits refuse it)
            return float(value)
    m = _SPEED.match(value) if isinstance(value, str) else None
    if m is None:
        raise ValueError(f"{what} {value!r} is not a speed; give rad/s or a number with a "
                         "unit, like '600rpm'")
    number = float(m.group(1))
    return number * RPM if (m.group(2) or "").lower() == "rpm" else number


def params_from_dict(data: dict, source: str = "parameters") -> Params:
    """Build :class:`Params` from a parsed parameter file (missing keys: ``paper``)."""
    base = preset("paper")
    if not isinstance(data, dict):
        raise ValueError(f"{source}: expected a table of parameters")
    known_top = {"model", *base.tables}
    for key in data:
        if key not in known_top:
            raise ValueError(
                f"{source}: unknown key {key!r}; expected 'model' or a table among "
                f"{', '.join(f'[{t}]' for t in base.tables)}"
            )
    model = data.get("model", base.model)
    if not isinstance(model, str):
        raise ValueError(f"{source}: model must be a string, got {model!r}")
    tables = {}
    for table, default in base.tables.items():
        given = data.get(table, {})
        if not isinstance(given, dict):
            raise ValueError(f"{source}: [{table}] must be a table, got {given!r}")
        fields = {f.name: f for f in dataclasses.fields(default)}
        values = {}
        for key, value in given.items():
            if key not in fields:
                raise ValueError(
                    f"{source}: unknown key {key!r} in [{table}]; known keys: {', '.join(fields)}"
                )
            if fields[key].metadata.get("unit") == "rad":
                try:
                    value = parse_angle(value, f"{table}.{key}")
                except ValueError as exc:
                    raise ValueError(f"{source}: {exc}") from None
            values[key] = value
        try:
            tables[table] = dataclasses.replace(default, **values)
        except ValueError as exc:
            raise ValueError(f"{source}: {exc}") from None
    try:
        return Params(model=model, **tables)
    except ValueError as exc:
        raise ValueError(f"{source}: {exc}") from None


def read_toml(path: str | Path, kind: str) -> tuple[str, dict]:
    """``(text, parsed table)`` of a TOML file, or a one-line ``ValueError`` naming ``kind``
    (e.g. ``"parameter file"``) and the file: missing, a folder, unreadable, invalid TOML."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ValueError(f"{kind} {str(path)!r} does not exist") from None
    except IsADirectoryError:
        raise ValueError(f"{kind} {str(path)!r} is a directory") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{kind} {str(path)!r} cannot be read: {exc}") from None
    try:
        return text, tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{kind} {str(path)!r} is not valid TOML: {exc}") from None


def load_params(path: str | Path) -> Params:
    """Read a TOML parameter file.

    Raises
    ------
    ValueError
        If the file is missing, is not valid TOML, has an unknown key or a value out
        of range; the message names the problem.
    """
    _, data = read_toml(path, "parameter file")
    return params_from_dict(data, source=str(path))


def params_to_dict(params: Params) -> dict:
    """The parameter-file form of ``params`` (angles in radians).

    Every key is written except a damping coefficient left to be derived from its damping
    ratio (``None``): the ratio is written, so the file derives it again when read.
    """
    out: dict = {"model": params.model}
    for table, obj in params.tables.items():
        out[table] = {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)
                      if getattr(obj, f.name) is not None}
    return out


def save_params(params: Params, path: str | Path) -> None:
    """Write ``params`` as a TOML parameter file; :func:`load_params` reads it back exactly."""
    Path(path).write_text(tomli_w.dumps(params_to_dict(params)), encoding="utf-8")
