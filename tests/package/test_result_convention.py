"""One convention for every result object (issue 20 point 5, docs/results.md).

The result classes are found, not listed: every class named in brakectl's ``_PUBLIC`` table
that can draw or write itself (``plot`` or ``to_csv``) or that an exported function
returns and that has ``to_dict``. Each must have an example below (a new result without one
fails :func:`test_every_result_class_has_an_example`), and each example is checked for the
convention: ``.model`` is the object that was analysed, ``to_dict()`` is strict JSON, and
``to_csv`` goes through the one writer (``brakectl.results.write_csv``) and writes utf-8
with ``\\n`` line ends, column names ``<quantity>_<unit>``, and floats that read back (csv
module, ``float()``) to the very double the result handed to the writer (the reference: the
values recorded on their way into the writer, compared bit for bit).
"""

from __future__ import annotations

import csv
import functools
import inspect
import json
import math
import re
import struct
from numbers import Integral, Real

import numpy as np
import pytest

import brakectl
import brakectl.results

RANGE = (0.01, 100.0)


def _result_classes() -> dict[str, type]:
    from brakectl import _PUBLIC

    objects = {n: getattr(brakectl, n) for names in _PUBLIC.values() for n in names}
    returned = set()
    for obj in objects.values():
        if inspect.isfunction(obj):
            ann = inspect.signature(obj).return_annotation
            returned.add(ann if isinstance(ann, str) else getattr(ann, "__name__", ""))
    return {n: c for n, c in objects.items() if inspect.isclass(c) and (
        hasattr(c, "to_csv") or hasattr(c, "plot")
        or (n in returned and hasattr(c, "to_dict")))}


RESULTS = _result_classes()


@functools.cache
def _paper():
    return brakectl.preset("paper")


@functools.cache
def _loop():
    return brakectl.closed_loop(_paper(), 5.0 * np.eye(2), sensors=("q1_dot", "q2_dot"))


@functools.cache
def _study():
    """A study as :func:`brakectl.study` lays it out (tests/studies/test_summary.py's layout): 40
    samples of mu, those with mu > 0.3 squealing from the 3rd of 6 speeds on."""
    import xarray as xr

    rng = np.random.default_rng(7)
    mu = rng.uniform(0.2, 0.4, 40)
    speeds = np.linspace(2.0, 12.0, 6)
    squeal = (mu[:, None] > 0.3) & (speeds[None, :] > 5.0)
    return xr.Dataset({
        "mu": ("sample", mu, {"units": "-"}),
        "status": ("sample", np.full(40, "ok")),
        "critical_speed": ("sample", np.where(mu > 0.3, 5.0 + 10 * (0.4 - mu), np.inf)),
        "unstable_poles": (("sample", "speed"), 2 * squeal.astype(np.int16)),
    }, coords={"sample": np.arange(40), "speed": speeds}, attrs={"parameters": "mu"})


def _periodic():
    from brakectl import PeriodicSystem

    A = np.array([[0.0, 1.0], [-4.0, -0.1]])
    return PeriodicSystem.piecewise([(0.3, A), (0.7, 2 * A)])


@functools.cache
def _cubic():
    """A 2-DOF mode-coupling family with a cubic spring (supercritical Hopf point)."""
    from brakectl.models.cubic import CubicSpring, NonlinearFamily

    lin = brakectl.SpeedFamily.from_terms({"M": np.eye(2), "C0": 0.02 * np.eye(2),
                                           "C1": 0.2 * np.eye(2),
                                           "K0": np.array([[1.0, 0.1], [-0.1, 1.1]])})
    return NonlinearFamily(lin, (CubicSpring(1, None, 1.0),))


# name -> () -> (result, the model it must name)
EXAMPLES = {
    "LimitCycles": lambda: (brakectl.limit_cycles(_cubic(), (1.0, 30.0), points=5), _cubic()),
    "ModelResponse": lambda: (brakectl.simulate(_cubic(), 12.0, 1.0, x0=[0.1, 0.0],
                                                sample_rate=20.0), _cubic()),
    "CriticalSpeeds": lambda: (brakectl.critical_speeds(_paper(), RANGE), _paper()),
    "CriticalValues": lambda: (brakectl.critical_values(_paper(), "mu", (0.0, 1.0), speed=7.0),
                               _paper()),
    "StabilityBoundary": lambda: (brakectl.stability_boundary(
        _paper(), "k", np.geomspace(1e5, 1e8, 4), RANGE, progress=False), _paper()),
    "StabilityMap": lambda: (brakectl.stability_map(_paper(), "k", [1e6, 6e6], [4.0, 8.0],
                                                    progress=False), _paper()),
    "StabilityChart": lambda: (brakectl.stability_chart(_paper(), ("speed", 1.0, 100.0),
                                                        ("mu", 0.05, 0.8)), _paper()),
    "PoleMap": lambda: (brakectl.pole_map(_paper(), [1.0, 5.0, 10.0]), _paper()),
    "ModalTable": lambda: (brakectl.modal_table(_paper(), 4.0), _paper()),
    "Modes": lambda: (brakectl.modes(_paper(), 6.0), _paper()),
    "MacTable": lambda: (brakectl.mac(brakectl.modes(_paper(), 6.0),
                                      brakectl.modes(_paper(), 7.0)), (_paper(), _paper())),
    "SimulationResult": lambda: (brakectl.simulate(_paper(), 12.0, 0.002, progress=False),
                                 _paper()),
    "Spectrum": lambda: (brakectl.simulate(_paper(), 12.0, 0.002, progress=False)
                         .spectrum("y1_dot"), _paper()),
    "MeshStiffness": lambda: (brakectl.mesh_stiffness(_paper(), 12.0), _paper()),
    "Sensitivity": lambda: (brakectl.sensitivity(_paper(), RANGE), _paper()),
    "WorstCase": lambda: (brakectl.worst_case(_paper(), {"mu": (0.25, 0.35)}, RANGE),
                          _paper()),
    "Design": lambda: (brakectl.optimize(_paper(), vary={"d": (2.0, 4.0)},
                                         speed_range=RANGE), _paper()),
    "FloquetResult": lambda: (lambda s: (brakectl.floquet(s), s))(_periodic()),
    "FloquetChart": lambda: (brakectl.floquet_chart(_paper(), np.geomspace(1.0, 100.0, 4),
                                                    "epsilon", [1.4, 1.6]), _paper()),
    "TimeResponse": lambda: (brakectl.time_response(_paper(), 12.0, 0.002,
                                                              x0={"q1": 1e-6}), _paper()),
    "ClosedLoopResponse": lambda: (brakectl.simulate_closed_loop(_loop(), 12.0, 0.002),
                                   _loop()),
    "LoopPerformance": lambda: (brakectl.loop_performance(_loop(), [50.0, 60.0]), _loop()),
    "SmallestGain": lambda: (brakectl.smallest_velocity_gain(_paper(), (0.01, 1000.0)),
                             _paper()),
    "Propensity": lambda: (brakectl.propensity(_study()), _study()),
    "RankCorrelation": lambda: (brakectl.rank_correlation(_study()), _study()),
}


@functools.cache
def _example(name):
    return EXAMPLES[name]()


def test_every_result_class_has_an_example():
    # the classes found are exactly the ones with an example: a new result class must be
    # added above (and so is checked below), an example of a class no longer exported fails
    assert sorted(RESULTS) == sorted(EXAMPLES)


@pytest.mark.parametrize("name", sorted(RESULTS))
def test_result_names_its_model(name):
    result, model = _example(name)
    assert isinstance(result, RESULTS[name])
    got = result.model
    if isinstance(model, tuple):
        assert all(g is m or g == m for g, m in zip(got, model, strict=True))
    else:
        assert got is model or got == model


@pytest.mark.parametrize("name", sorted(RESULTS))
def test_to_dict_is_strict_json(name):
    result, _ = _example(name)
    d = result.to_dict()
    assert isinstance(d, dict) and d
    assert json.loads(json.dumps(d, allow_nan=False)) == d


def _bits(x: float) -> bytes:
    return struct.pack("<d", x)


_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
_BARE = {"t", "time", "speed", "frequency", "growth_rate", "crossing_speed", "max_exponent",
         "growth_slope", "amplitude", "re", "im"}
"""Dimensional quantities that must carry their unit (``time_s``, ``speed_rad_s``, ...)."""


def check_written(path, cells: list) -> list[list[str]]:
    """The file at ``path`` against the values the writer was handed (``cells``, in order)."""
    raw = path.read_bytes()
    text = raw.decode("utf-8")
    assert b"\r" not in raw and raw.endswith(b"\n")
    rows = list(csv.reader(text.splitlines()))
    header, data = rows[0], rows[1:]
    assert all(_NAME.fullmatch(h) for h in header), header
    assert not _BARE & set(header), header
    assert len(set(header)) == len(header) and all(len(r) == len(header) for r in data)
    flat = [c for r in data for c in r]
    assert len(flat) == len(cells) and flat
    for value, cell in zip(cells, flat, strict=True):
        if value is None:
            assert cell == ""
        elif isinstance(value, str):
            # text stays text; a number handed over as text would be a formatted number
            assert cell == value
            with pytest.raises(ValueError):
                float(value)
        elif isinstance(value, (bool, np.bool_)):
            assert cell == ("1" if value else "0")
        elif isinstance(value, Integral):
            assert int(cell) == value
        else:
            assert isinstance(value, Real), type(value)
            x = float(value)
            if math.isnan(x):
                assert cell == ""
            else:
                assert _bits(float(cell)) == _bits(x), (cell, x)  # every bit, sign of zero too
    return rows


@pytest.fixture
def recorded(monkeypatch):
    """The values handed to the one CSV writer, cell by cell (data rows only)."""
    cells: list = []
    real = brakectl.results.csv_cell

    def spy(value):
        cells.append(value)
        return real(value)

    monkeypatch.setattr(brakectl.results, "csv_cell", spy)
    return cells


@pytest.mark.parametrize("name", sorted(n for n, c in RESULTS.items() if hasattr(c, "to_csv")))
def test_to_csv_goes_through_the_one_writer(name, recorded, tmp_path):
    result, _ = _example(name)
    path = tmp_path / f"{name}.csv"
    assert result.to_csv(path) is None
    check_written(path, recorded)


def test_cli_boundary_csv_goes_through_the_one_writer(recorded, tmp_path, capsys):
    from brakectl.cli import main

    path = tmp_path / "b.csv"
    assert main(["boundary", "--vary", "k=1e5:1e8:3", "--alpha", "30deg,45deg", "--range",
                 "0.01:100", "--csv", str(path)]) == 0
    rows = check_written(path, recorded)
    assert rows[0][:3] == ["alpha_rad", "k_n_m", "branch"]
    # the alphas as given: 30 and 45 degrees in rad (repr of the double)
    assert {float(r[0]) for r in rows[1:]} == {math.radians(30), math.radians(45)}


def test_signal_units():
    # docs/model.md: y1, y2 are bearing displacements (m), the rest rotations (rad); the
    # spectrum of y1_dot was once labelled rad/s
    from brakectl.dynamics.simulation_result import signal_unit

    assert [signal_unit(n) for n in ("y1", "y2_dot", "q1", "theta_M_dot", "disc_speed",
                                     "mesh_force")] == ["m", "m/s", "rad", "rad/s", "rad/s", "N"]
    sp, _ = _example("Spectrum")
    assert sp.unit == "m/s"


@pytest.mark.parametrize(("quantity", "unit", "name"), [
    ("time", "s", "time_s"), ("speed", "rad/s", "speed_rad_s"),
    ("growth_rate", "1/s", "growth_rate_1_s"), ("frequency", "Hz", "frequency_hz"),
    ("k", "N/m", "k_n_m"), ("I_D1", "kg m^2", "I_D1_kg_m2"), ("mu", "-", "mu"),
])
def test_column_names(quantity, unit, name):
    # the examples of docs/results.md
    assert brakectl.results.column(quantity, unit) == name
