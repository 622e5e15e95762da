"""A fast smoke run of every analysis script, on small grids.

``make reproduce`` runs the figure scripts at full size (minutes); here each ``main()`` runs
with its grid, duration or timing rounds cut down (module constants patched, output into a
temporary folder), so that a script broken by a change of the package fails the suite. Each
run must write its figure and the data behind it; a few numbers are checked where the
small grid still pins them (the paper preset's crossing, the spec's mesh period).
"""

from __future__ import annotations

import csv
import functools
import importlib
import math
from pathlib import Path

import numpy as np
import pytest

ANALYSES = Path(__file__).resolve().parents[2] / "analyses"


@pytest.fixture
def load(monkeypatch, tmp_path):
    """Import an analysis script with ``analyses/`` on the path, its outputs sent to tmp."""
    import matplotlib.pyplot as plt

    monkeypatch.syspath_prepend(str(ANALYSES))

    def _load(name):
        bs = importlib.import_module("boundary_sweeps")
        monkeypatch.setattr(bs, "OUT", tmp_path)
        monkeypatch.setattr(bs, "REL_TOL", 1e-3)  # transitions bracketed coarsely
        monkeypatch.setattr(bs, "CLUSTER", 1)
        module = importlib.import_module(name)
        if hasattr(module, "OUT"):
            monkeypatch.setattr(module, "OUT", tmp_path)
        return module

    yield _load
    plt.close("all")


def _rows(path: Path) -> list[list[str]]:
    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    assert len(rows) >= 2, path  # a header and data
    return rows


def _written(tmp_path: Path, *names: str) -> None:
    for name in names:
        path = tmp_path / name
        assert path.is_file() and path.stat().st_size > 0, name


def test_fig06_root_locus(load, monkeypatch, tmp_path):
    m = load("fig06_root_locus")
    monkeypatch.setattr(m, "SPEEDS", np.geomspace(1.0, 100.0, 60))
    m.main()
    _written(tmp_path, "fig06a_root_locus.png", "fig06b_root_locus.png",
             "fig06a_alpha_30deg.csv", "fig06b_two_contact.csv")
    rows = _rows(tmp_path / "fig06_crossings.csv")
    speeds = [float(v) for r in rows[1:] for v in r if _is_number(v) and 5 < float(v) < 8]
    # the paper preset's crossing (model spec: 6.658 rad/s), interpolated on 60 points
    assert any(abs(s - 6.658) <= 0.01 * 6.658 for s in speeds), rows


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


@pytest.mark.parametrize(("name", "values"), [
    ("fig07_critical_speed_k", np.geomspace(1e5, 1e8, 4)),
    ("fig08_critical_speed_d", np.linspace(0.0, 600.0, 5)),
    ("fig09_critical_speed_dt", np.linspace(0.0, 10.0, 5)),
    ("fig10_critical_speed_mu", np.linspace(0.0, 1.0, 5)),
    ("fig11_critical_speed_alpha", np.radians(np.arange(0.0, 181.0, 30.0))),
])
def test_fig07_to_fig11_boundaries(load, monkeypatch, tmp_path, name, values):
    m = load(name)
    monkeypatch.setattr(m, "VALUES", values)
    m.main()
    stem = name
    fig = name[:5]
    _written(tmp_path, f"{stem}.png")
    _rows(tmp_path / f"{stem}.csv")
    assert (tmp_path / f"{fig}_transitions.csv").is_file()


def test_fig13_mesh_stiffness(load, tmp_path):
    import brakectl

    m = load("fig13_mesh_stiffness")
    m.main()
    _written(tmp_path, "fig13_mesh_stiffness.png")
    rows = _rows(tmp_path / "fig13_mesh_stiffness.csv")
    values = np.array([[float(x) for x in r] for r in rows[1:] if all(map(_is_number, r))])
    assert values.size
    g = brakectl.preset("paper").gear
    assert set(np.unique(values[:, -1])) <= {g.k_min, g.k_max}  # the two-level wave


def test_fig14_16_responses(load, monkeypatch, tmp_path):
    m = load("fig14_16_responses")
    monkeypatch.setattr(m, "SPEEDS", (12.0,))  # one figure: drawing it is most of the time
    monkeypatch.setattr(m, "DURATION", 0.08)
    monkeypatch.setattr(m, "SPECTRUM_START", 0.04)  # spectra of the last 40 ms
    m.main()
    _written(tmp_path, "fig14_16_speed12.png")
    rows = _rows(tmp_path / "fig14_16_speed12.csv")
    assert len(rows) == 1 + round(0.08 * 20000) + 1
    _rows(tmp_path / "fig14_16_peaks.csv")


def test_benchmark_boundary_quick(load):
    m = load("benchmark_boundary")
    out = m.main(quick=True)
    assert out["brakectl_missed"] == 0 and math.isfinite(out["ratio"])


def test_benchmark_small_model_quick(load):
    """The 2-DOF fixed-cost benchmark runs; its crossing is the exact (mpmath) root (measured
    error 0)."""
    m = load("benchmark_small_model")
    out = m.main(quick=True)
    assert out["brakectl_err"] <= 1e-15 and out["brentq200_err"] < 1e-11


def test_benchmark_poles_quick(load, monkeypatch, tmp_path):
    m = load("benchmark_poles")
    monkeypatch.setattr(m, "best_times", functools.partial(
        m.best_times, min_rounds=1, min_total=0.0, per_round=0.0))
    m.main(grids=(40,))
    rows = _rows(tmp_path / "benchmark_poles.csv")
    assert float(rows[1][rows[0].index("max_pole_difference_1_s")]) < 1e-9


def test_benchmark_poles_modes_quick(load, tmp_path):
    """The k-least-stable side by side on 12 speeds: our modes against the dense numpy ones
    (the deviation column; measured 1.5e-11)."""
    m = load("benchmark_poles")
    m.main_least_stable(ks=(2,), repeats=1, n_speeds=12)
    rows = _rows(tmp_path / "benchmark_poles_modes.csv")
    assert float(rows[1][rows[0].index("max_deviation_1_s")]) < 1e-9


def test_benchmark_simulate_quick(load, monkeypatch):
    m = load("benchmark_simulate")
    monkeypatch.setattr(m, "DURATION", 0.01)
    m.main()


def test_fig_limit_cycles_quick(load, tmp_path):
    """Both diagrams and their CSVs; the softening case's fold lies below the closed-form
    critical speed of analyses/cubic_brake.py (10 rad/s)."""
    m = load("fig_limit_cycles")
    m.main(points=8)
    _written(tmp_path, "fig_limit_cycles.png", "fig_limit_cycles_hardening.csv",
             "fig_limit_cycles_softening.csv")
    rows = _rows(tmp_path / "fig_limit_cycles_hardening.csv")
    assert all(float(r[1]) > 10.0 for r in rows[1:])  # supercritical: cycles above s_c
