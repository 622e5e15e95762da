"""Time responses of the coupled model against independent solutions.

(a) constant mesh stiffness: the drivetrain stays at its equilibrium, so ``q3' = 0`` and
    ``W = speed`` exactly; the nonlinear brake rows then are the linear 2-DOF brake, and
    the tilts must equal ``expm(A_brake t) x0``, with ``A_brake`` typed from the spec's
    matrices (``conftest.spec_matrices``), not taken from brakectl.
(b) rectangular wave: the drivetrain (all but q1, q2) is linear and piecewise constant, so
    it must equal the product of matrix exponentials over the constant-stiffness pieces.
(c) the CasADi result equals ``control.input_output_response`` of the interconnected
    python-control system (a different integrator, a different assembly).
"""

from __future__ import annotations

import csv
import importlib
import io
import math
import re
import types

import control as ct
import numpy as np
import pytest
import scipy.linalg
from conftest import TABLE1, spec_matrices
from coupled_spec import spec_coupled
from scipy.linalg import expm

import brakectl
from brakectl.dynamics.simulation_result import SimulationResult
from brakectl.models.coupled import DRIVETRAIN, static_equilibrium
from brakectl.models.coupled_system import coupled_system, state_order


def _rel_error(actual, expected):
    """Largest error of each column relative to that column's excursion from t = 0."""
    amp = np.abs(expected - expected[0]).max(axis=0)
    amp = np.where(amp > 0, amp, np.abs(expected).max(axis=0))
    return np.abs(actual - expected).max(axis=0) / amp


def test_a_constant_stiffness_tilts_equal_matrix_exponential(paper, spec):
    params = paper.with_value("k_min", 1.6e8).with_value("k_max", 1.6e8)
    speed = 4.0
    res = brakectl.simulate(params, speed, 0.04)
    M, C, K = (np.array(X, dtype=float) for X in spec.matrices(spec.TABLE1, speed))
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-Minv @ K, -Minv @ C]])
    x0 = np.array([params.initial.q1, 0.0, 0.0, 0.0])
    expected = np.array([expm(A * t) @ x0 for t in res.time])
    actual = np.vstack([res.states[5:7], res.states[13:15]]).T
    err = np.abs(actual - expected).max(axis=0) / np.abs(expected).max(axis=0)
    assert err.max() <= 1e-12, err  # measured 5.2e-13 at the default 50 us step
    # and the drivetrain never left its equilibrium (so W = speed throughout): rounding only
    assert np.abs(res.state("q3_dot")).max() <= 2e-15  # measured 4.6e-16 rad/s
    assert np.abs(res.states[3] - static_equilibrium(params)[3]).max() <= 1e-16  # 2.3e-17 rad


def _drivetrain_expm(params, speed, t_out):
    """Drivetrain states at ``t_out`` from products of matrix exponentials.

    The matrices are typed from the spec in ``coupled_spec.spec_coupled`` (not brakectl's
    ``coupled_matrices``); only the switching instants of the wave and the initial static
    equilibrium come from brakectl (each checked against closed forms in ``test_coupled``).
    """
    ms = brakectl.mesh_stiffness(params, speed)
    idx = [*DRIVETRAIN, *(8 + i for i in DRIVETRAIN)]
    spec = types.SimpleNamespace(TABLE1=TABLE1, matrices=spec_matrices)

    def augmented(k):
        M, C, K, F = spec_coupled(params, spec, speed, k)  # drivetrain rows: W not used
        Minv = np.diag(1 / np.diag(M))
        A = np.block([[np.zeros((8, 8)), np.eye(8)], [-Minv @ K, -Minv @ C]])[np.ix_(idx, idx)]
        b = np.concatenate([np.zeros(8), Minv @ F])[idx]
        return np.block([[A, b[:, None]], [np.zeros((1, 13))]])

    x = np.concatenate([static_equilibrium(params), np.zeros(8)])[idx]
    z = np.append(x, 1.0)
    edges = np.concatenate([[0.0], ms.switching_times(t_out[-1]), [t_out[-1] + 1.0]])
    out = []
    for a, e in zip(edges[:-1], edges[1:], strict=True):
        Aug = augmented(float(ms.k(0.5 * (a + min(e, t_out[-1] + 1e-3)))))
        inside = t_out[(t_out >= a) & (t_out < e)]
        out.extend(expm(Aug * (t - a)) @ z for t in inside)
        z = expm(Aug * (e - a)) @ z
    return np.array(out)[:, :12]


def test_b_rectangular_wave_drivetrain_equals_expm_product(paper):
    speed = 12.0
    # the drivetrain is exact at any step: measured 1.1e-11 at 25 us (and 1.0e-11 at the
    # default 50 us; the extrapolation step that integrated it before: 4.7e-11 and 7.8e-7)
    res = brakectl.simulate(paper, speed, 0.03, max_step=2.5e-5)
    expected = _drivetrain_expm(paper, speed, res.time)
    actual = res.states[[*DRIVETRAIN, *(8 + i for i in DRIVETRAIN)]].T
    err = _rel_error(actual, expected)
    assert err.max() <= 3e-11, err
    # the wave really switched inside the horizon
    assert brakectl.mesh_stiffness(paper, speed).switching_times(0.03).size >= 4


@pytest.mark.slow  # about 7 s: python-control's interconnected right-hand side in Python
def test_c_casadi_equals_python_control_response(paper):
    speed = 40.0  # mesh period 3.6 ms: one stiffness switch (2.1 ms) in the horizon
    duration = 0.0025
    res = brakectl.simulate(paper, speed, duration)
    sys = coupled_system(paper, speed)
    order = state_order(sys)
    x0 = np.zeros(16)
    x0[order] = np.concatenate([static_equilibrium(paper), np.zeros(8)])
    x0[order[5]] += paper.initial.q1
    g = paper.gear
    u = np.array([paper.load.T_m, paper.load.T_m * g.R_r / g.R_p])
    resp = ct.input_output_response(
        sys, res.time, np.tile(u[:, None], (1, res.time.size)), x0, solve_ivp_method="DOP853",
        solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-16})
    expected = resp.outputs.T
    actual = res.states.T
    assert list(resp.output_labels[:8]) == list(res.state_labels[:8])
    err = _rel_error(actual, expected)
    # measured 2.1e-10 with the drivetrain exact (2.55e-7 when the extrapolation step
    # integrated it): near the floor of the reference at rtol 1e-10
    assert err.max() <= 5e-10, err


def test_initial_state_is_equilibrium_plus_tilt(paper):
    res = brakectl.simulate(paper, 4.0, 0.001)
    q0 = static_equilibrium(paper)
    q0[5] += 1e-5
    assert res.states[:8, 0] == pytest.approx(q0, rel=1e-15, abs=0)
    assert not np.any(res.states[8:, 0])


def test_disc_speed_reaching_zero_is_an_error_with_partial_result(paper):
    params = paper.with_value("T_m", 1e3)
    with pytest.raises(brakectl.SimulationError, match="disc speed") as info:
        brakectl.simulate(params, 0.01, 0.05)
    err = info.value
    assert isinstance(err, ValueError)
    assert 0 < err.time < 0.05
    part = err.partial
    assert part.time.size >= 1 and part.time[-1] <= err.time
    assert np.all(0.01 + part.state("q3_dot") > 0)
    assert "diverged" not in str(err)


def _fastest_eigenvalue(params, speed, k):
    """Largest |lambda| of the linearised pencil (QZ on the first companion form)."""
    M, C, K = brakectl.linear_matrices(params, speed, k)
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-K, -C]])
    B = np.block([[np.eye(n), np.zeros((n, n))], [np.zeros((n, n)), M]])
    return float(np.abs(scipy.linalg.eig(A, B, right=False)).max())


def test_step_too_long_for_the_fastest_mode_is_refused_before_integrating(paper, monkeypatch):
    sim = importlib.import_module("brakectl.dynamics.simulation")  # the module, not the function

    stiff = paper.with_value("k_max", 5e10)  # fastest mode ~106 kHz: h |lambda| = 33 at 50 us
    lam = _fastest_eigenvalue(stiff, 4.0, 5e10)

    def never(*_):
        raise AssertionError("integrated although the step is too long")

    monkeypatch.setattr(sim, "_chunk_function", never)
    with pytest.raises(ValueError, match="too long") as info:
        brakectl.simulate(stiff, 4.0, 0.01)
    assert not isinstance(info.value, brakectl.SimulationError)
    msg = str(info.value)
    freq = float(re.search(r"\|lambda\|/2pi = ([0-9.e+-]+) Hz", msg).group(1))
    admissible = float(re.search(r"max_step <= ([0-9.e+-]+) s", msg).group(1))
    assert freq == pytest.approx(lam / (2 * np.pi), rel=1e-3)
    assert admissible == pytest.approx(3.0 / lam, rel=2e-3)


def test_step_limit_is_h_lambda_3_and_the_drivetrain_exact_there(paper):
    speed, k_max = 12.0, 5e10
    stiff = paper.with_value("k_max", k_max)
    limit = 3.0 / _fastest_eigenvalue(stiff, speed, k_max)
    # one step per sample, so the step is exactly max_step
    with pytest.raises(ValueError, match="too long"):
        brakectl.simulate(stiff, speed, 1e-3, sample_rate=1 / (1.01 * limit),
                          max_step=1.01 * limit)
    h = 0.99 * limit
    res = brakectl.simulate(stiff, speed, 0.004, sample_rate=1 / h, max_step=h)
    # the drivetrain goes by exact propagators, so at the limit it is as good as the
    # matrix-exponential reference (measured 2.9e-8 at this 106 kHz stiffness; the
    # extrapolation step that integrated it before was off by 5e-4 here)
    every = slice(None, None, 5)  # every 5th sample: fewer matrix exponentials
    expected = _drivetrain_expm(stiff, speed, res.time[every])
    actual = res.states[[*DRIVETRAIN, *(8 + i for i in DRIVETRAIN)]][:, every].T
    err = _rel_error(actual, expected)
    assert err.max() <= 1e-7, err


def test_diverging_integration_is_reported_as_divergence_not_as_disc_stop(paper, monkeypatch):
    sim = importlib.import_module("brakectl.dynamics.simulation")  # the module, not the function

    monkeypatch.setattr(sim, "STEP_LIMIT", math.inf)  # let the unstable step through
    # a tilt stiffness 5e3 times the paper's: tilt modes near 120 kHz, h |lambda| about 40
    # at 50 us, where the extrapolation step multiplies its error by ~1e5 per step
    stiff = paper.with_value("k_t", 1e11)
    with pytest.raises(brakectl.SimulationError) as info:
        brakectl.simulate(stiff, 4.0, 0.01)
    err = info.value
    assert str(err).startswith("integration diverged at t = ")
    assert "disc speed speed + q3' reached 0" not in str(err)
    # stopped where the tilts overflowed; what is kept is finite and ends there
    assert 0 < err.time < 0.01 and err.partial.time[-1] == pytest.approx(err.time, abs=1e-15)
    assert np.all(np.isfinite(err.partial.states))
    q0 = static_equilibrium(stiff) + 1e-5 * np.eye(8)[5]
    assert err.partial.states[:8, 0] == pytest.approx(q0, rel=1e-12, abs=0)


@pytest.mark.parametrize("kwargs, words", [
    ({"duration": 0.0}, "duration"), ({"duration": -1.0}, "duration"),
    ({"duration": float("nan")}, "duration"), ({"speed": 0.0}, "speed"),
    ({"sample_rate": 0.0}, "sample_rate"), ({"max_step": -1e-5}, "max_step"),
    ({"duration": 1e-6}, "shorter than one sample"),
    ({"duration": 1.0, "sample_rate": 1e9}, "more than 1e[+]07"),  # 1e9 samples: refused, not OOM
], ids=lambda v: str(v) if isinstance(v, str) else None)
def test_bad_arguments(paper, kwargs, words):
    args = {"speed": 4.0, "duration": 0.01, **kwargs}
    with pytest.raises(ValueError, match=words):
        brakectl.simulate(paper, **args)


def test_csv_columns_and_values(paper, tmp_path, capsys):
    res = brakectl.simulate(paper, 4.0, 0.002)
    path = tmp_path / "r.csv"
    res.to_csv(path)
    rows = list(csv.reader(io.StringIO(path.read_text())))
    # docs/results.md: time_s, the coordinates in m (y1, y2) or rad, velocities in m/s, rad/s
    dofs = ["y1_m", "y2_m", "theta_M_rad", "theta_P_rad", "theta_R_rad", "q1_rad", "q2_rad",
            "q3_rad"]
    rates = ["y1_dot_m_s", "y2_dot_m_s", *(f"{d}_dot_rad_s" for d in
                                           ("theta_M", "theta_P", "theta_R", "q1", "q2", "q3"))]
    assert rows[0] == ["time_s", *dofs, *rates]
    assert len(rows) == res.time.size + 1
    assert float(rows[-1][6]) == res.states[5, -1] and float(rows[-1][-1]) == res.states[15, -1]
    # the help and the README name these columns (review of issue 20, #4: they said "t, y1,
    # ..."): the help text of --out, without argparse's line breaks
    from pathlib import Path

    from brakectl.cli import main

    with pytest.raises(SystemExit):
        main(["simulate", "--help"])
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    for text in (capsys.readouterr().out, readme):
        flat = " ".join(text.replace("`", "").split())
        assert "time_s, the eight coordinates with their units" in flat
        assert "y1_m, y2_m, theta_M_rad" in flat
        assert "q3_dot_rad_s" in flat and "writes t," not in flat


def test_spectrum_of_a_known_sinusoid(paper):
    fs, n = 20000.0, 4000
    t = np.arange(n) / fs
    f0, a = 250.0, 3e-3  # 250 Hz is bin 50 at 5 Hz resolution
    states = np.zeros((16, n))
    states[8 + 3] = 1.0 + a * np.sin(2 * np.pi * f0 * t)
    res = SimulationResult(time=t, states=states, model=paper, speed=4.0,
                           mesh=brakectl.mesh_stiffness(paper, 4.0))
    sp = res.spectrum("theta_P_dot")
    i = int(np.argmax(sp.amplitude))
    assert sp.frequency_hz[i] == pytest.approx(f0)
    assert sp.amplitude[i] == pytest.approx(a, rel=2e-3)
    assert sp.unit == "rad/s"


def test_outputs_are_absolute_speeds(paper):
    res = brakectl.simulate(paper, 12.0, 0.002)
    out = dict(zip(res.output_labels, res.outputs, strict=True))
    assert out["disc_speed"] == pytest.approx(12.0 + res.state("q3_dot"))
    assert out["motor_speed"][0] == pytest.approx(12.0 * 0.055 / 0.025)
    assert res.signal("disc_speed") == pytest.approx(out["disc_speed"])


def test_sweep_reuses_the_built_functions(paper):
    from brakectl.dynamics.simulation import _chunk_function

    brakectl.simulate(paper, 4.0, 0.001)
    before = _chunk_function.cache_info()
    brakectl.simulate(paper.with_value("mu", 0.4), 9.0, 0.001)
    after = _chunk_function.cache_info()
    assert after.misses == before.misses and after.hits > before.hits


def test_cli_csv_values_at_a_sample_rate(paper, tmp_path):
    """``simulate --sample-rate``: the CSV's times are the sample grid, its drivetrain
    columns the matrix-exponential reference, and a quarter of the rate gives every 4th
    sample of the full-rate run (the same 25 us steps)."""
    from brakectl.cli import main

    out = tmp_path / "r.csv"
    argv = ["simulate", "--speed", "12", "--duration", "0.006", "--sample-rate", "5000",
            "--max-step", "2.5e-5", "--out", str(out)]
    assert main(argv) == 0
    rows = np.loadtxt(out, delimiter=",", skiprows=1)
    assert rows.shape == (31, 17)
    np.testing.assert_array_equal(rows[:, 0], np.arange(31) / 5000.0)
    expected = _drivetrain_expm(paper, 12.0, rows[:, 0])
    actual = rows[:, [1 + i for i in DRIVETRAIN] + [9 + i for i in DRIVETRAIN]]
    assert _rel_error(actual, expected).max() <= 2e-10  # measured 7.9e-11
    full = brakectl.simulate(paper, 12.0, 0.006, sample_rate=20000.0, max_step=2.5e-5)
    # the same steps in the same order, and the CSV holds every digit (repr): identical
    np.testing.assert_array_equal(rows[:, 1:9], full.states[:8].T[::4])
    np.testing.assert_array_equal(rows[:, 9:], full.states[8:].T[::4])


def test_without_a_c_compiler_casadi_interprets_the_same_steps(paper, tmp_path, monkeypatch):
    """No compiler on PATH and CC unusable: ``simulate`` falls back to CasADi's virtual
    machine on the same expression graph and gives the compiled run's numbers."""
    sim = importlib.import_module("brakectl.dynamics.simulation")
    compiled = brakectl.simulate(paper, 12.0, 0.005)
    monkeypatch.setenv("PATH", str(tmp_path))  # an empty folder: no cc, no gcc
    monkeypatch.setenv("CC", "no-such-compiler")
    sim._chunk_function.cache_clear()
    try:
        step = sim._functions()[1]
        assert sim.compiled(step) is step  # really the interpreted function
        interpreted = brakectl.simulate(paper, 12.0, 0.005)
    finally:
        sim._chunk_function.cache_clear()  # later tests load the compiled one again
    # the same operations in the same order: identical to the last bit (measured)
    np.testing.assert_array_equal(interpreted.states, compiled.states)
