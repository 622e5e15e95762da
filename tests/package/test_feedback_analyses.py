"""Smoke runs of the feedback analyses (issue 13) on small grids, each checked against
something independent of the script: the exact crossings with ``d_t + g`` (50-digit
reference) for the velocity-feedback boundary; ``control.lqr`` and numpy eigenvalues for
the fixed LQR loop's growth rate; the describing-function argument of the quieting script
(a moment limit above ``pi a g_min / 4`` quiets the squeal, one far below does not)."""

from __future__ import annotations

import csv
import importlib.util
from pathlib import Path

import control as ct
import numpy as np
import pytest
from reference_crossings import reference_crossings

import brakectl

ANALYSES = Path(__file__).resolve().parents[2] / "analyses"


def _load(name):
    spec = importlib.util.spec_from_file_location(name, ANALYSES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _rows(path):
    return list(csv.reader(path.read_text().splitlines()))


def test_velocity_feedback_script(tmp_path, monkeypatch, spec):
    mod = _load("fig_feedback_velocity")
    monkeypatch.setattr(mod, "GAINS", np.array([0.5, 2.0]))
    monkeypatch.setattr(mod, "ANGLES", np.array([0.0, 45.0]))
    monkeypatch.setattr(mod, "REFINE_TOL", None)
    monkeypatch.setattr(mod, "SPEEDS", np.geomspace(1.0, 1e4, 20))
    monkeypatch.setattr(mod, "PERF_SPEEDS", np.array([30.0]))
    summary = mod.main(tmp_path)
    assert summary["uniform_certified"]
    rows = _rows(tmp_path / "fig_feedback_velocity_boundary.csv")[1:]
    for g in (0.5, 2.0):
        ref = reference_crossings(dict(spec.TABLE1, d_t=spec.TABLE1["d_t"] + g), lo=0.01,
                                  hi=1e4)
        got = [float(r[2]) for r in rows if float(r[0]) == g]
        assert got == pytest.approx([c.speed for c in ref], rel=1e-11)
    assert (tmp_path / "fig_feedback_velocity.png").stat().st_size > 0


def test_lqr_script(tmp_path, monkeypatch, paper):
    mod = _load("fig_feedback_lqr")
    monkeypatch.setattr(mod, "SPEEDS", np.array([3.0, 300.0]))
    monkeypatch.setattr(mod, "EDGES", np.array([1.0, 10.0, 1e3, 1e4]))
    monkeypatch.setattr(mod, "PERF_SPEEDS", np.array([300.0]))
    mod.main(tmp_path)
    rows = np.array(_rows(tmp_path / "fig_feedback_lqr_growth.csv")[1:], dtype=float)
    P = brakectl.brake_system(paper, 100.0)
    b = paper.brake
    K, _, _ = ct.lqr(P.A, P.B, np.diag([b.k_t, b.k_t, b.I_D1, b.I_D2]), 1e-2 * np.eye(2))
    for s, fixed in zip(rows[:, 0], rows[:, 2], strict=True):
        Ps = brakectl.brake_system(paper, s)
        # achieved 0 (the same A - B K, built here from brake_system and ct.lqr)
        assert fixed == pytest.approx(np.linalg.eigvals(Ps.A - Ps.B @ K).real.max(),
                                      rel=1e-12, abs=0)


def test_observer_script(tmp_path, monkeypatch):
    mod = _load("fig_feedback_observer")
    monkeypatch.setattr(mod, "SPEEDS", np.array([3.0, 100.0]))
    monkeypatch.setattr(mod, "EDGES", np.array([1.0, 1e4]))
    monkeypatch.setattr(mod, "PERF_SPEEDS", np.array([100.0]))
    summary = mod.main(tmp_path)
    rows = np.array(_rows(tmp_path / "fig_feedback_observer_growth.csv")[1:], dtype=float)
    # at the design speed the observer loop's poles are the LQR's and the Kalman filter's
    # (separation principle): its growth rate is the larger of the two sets' largest
    params = brakectl.preset("paper")
    from brakectl.feedback.designs import lqr_gain

    P = brakectl.closed_loop(params, np.zeros((2, 1)), sensors=("w_rim",), rim_angle=mod.PHI)
    A = P.plant.family.state_matrix(100.0)
    B, C = P.plant.B, P.plant.C[[P.plant.outputs.index("w_rim")]]
    L, _, _ = ct.lqe(A, B, C, mod.W * np.eye(2), mod.V * np.eye(1))
    K = lqr_gain(params, 100.0)
    sep = max(np.linalg.eigvals(A - B @ K).real.max(), np.linalg.eigvals(A - L @ C).real.max())
    assert rows[1, 3] == pytest.approx(sep, rel=1e-12, abs=0)  # achieved 1.3e-13
    assert "crossings (observer, fixed)" in summary


def test_quieting_script(tmp_path, monkeypatch):
    mod = _load("fig_feedback_quieting")
    monkeypatch.setattr(mod, "DURATION", 0.12)
    monkeypatch.setattr(mod, "SWITCH_ON", 0.06)
    monkeypatch.setattr(mod, "SATURATIONS", (20.0, 0.1))
    summary = mod.main(tmp_path)
    # switch-on at a tilt-rate amplitude a = 0.18 rad/s: limits above pi a g_min / 4 = 0.58
    # N m (g_min = 4.07: the gain whose critical speed is 100 rad/s) quiet the squeal;
    # 0.1 N m (an effective gain of 0.7) does not
    for name in ("unlimited", "saturated at 20 N m"):
        assert summary[name]["q1_peak_end_rad"] < 0.5 * summary[name]["q1_peak_before_rad"]
    weak = summary["saturated at 0.1 N m"]
    assert weak["q1_peak_end_rad"] > weak["q1_peak_before_rad"]
    assert weak["peak_M_N_m"] == pytest.approx(0.1, rel=1e-12)
