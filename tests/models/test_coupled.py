"""Coupled brake-gear model: mesh stiffness, matrices, python-control subsystems."""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest
from coupled_spec import spec_coupled

import brakectl
from brakectl.models.coupled import DRIVETRAIN, coupled_matrices, static_equilibrium
from brakectl.models.coupled_system import coupled_system, nonlinear_brake_system, state_order

SPEED = 12.0


def _equilibrium_state(params, sys):
    x = np.zeros(16)
    x[state_order(sys)[:8]] = static_equilibrium(params)
    return x


def _torques(params):
    g = params.gear
    return np.array([params.load.T_m, params.load.T_m * g.R_r / g.R_p])


# ---------------------------------------------------------------- mesh stiffness

@pytest.mark.parametrize("speed", [0.7, 4.0, 12.0, 55.0])
def test_mesh_period_and_mean_closed_form(paper, speed):
    ms = brakectl.mesh_stiffness(paper, speed)
    period = 2 * math.pi / (20 * speed * 0.055 / 0.025)  # 2 pi / (Z_p Omega R_r / R_p)
    assert ms.period == pytest.approx(period, rel=1e-14)
    assert ms.frequency_hz == pytest.approx(1 / period, rel=1e-14)
    # time average over 7 periods on a fine midpoint grid
    n = 700_000
    t = (np.arange(n) + 0.5) * (7 * period / n)
    assert np.mean(ms.k(t)) == pytest.approx(0.6 * 2e8 + 0.4 * 1e8, rel=1e-5)
    assert ms.k_mean == pytest.approx(1.6e8, rel=1e-15)


def test_mesh_wave_shape_two_pair_first(paper):
    ms = brakectl.mesh_stiffness(paper, SPEED)
    T = ms.period
    assert ms.k(0.0) == 2e8 and ms.k(0.59 * T) == 2e8
    assert ms.k(0.61 * T) == 1e8 and ms.k(0.99 * T) == 1e8 and ms.k(T) == 2e8
    sw = ms.switching_times(3 * T + 1e-9)
    assert sw == pytest.approx([0.6 * T, T, 1.6 * T, 2 * T, 2.6 * T, 3 * T], rel=1e-12)


@pytest.mark.parametrize("speed, epsilon, t_start", [
    (4.0, 1.6, 0.0), (12.0, 1.6, 0.0), (7.3, 1.37, 0.0), (55.0, 1.91, 0.0),
    (12.0, 1.6, 1000.0), (0.37, 1.23, 5000.0),
], ids=lambda v: f"{v:g}")
def test_mesh_new_value_holds_at_every_switching_instant(paper, speed, epsilon, t_start):
    from fractions import Fraction

    ms = brakectl.mesh_stiffness(paper.with_value("epsilon", epsilon), speed)
    T = Fraction(ms.period)
    sw = ms.switching_times(t_start + 400 * ms.period, t_start)
    assert sw.size >= 799
    # which kind of switch each instant is, in exact rational arithmetic: within 1e-9
    # periods of a whole number of periods it starts a period (two pairs: k_max follows)
    starts = np.array([abs(Fraction(s) / T - round(Fraction(s) / T)) < 1e-9 for s in sw])
    assert np.all(starts[1:] != starts[:-1])  # the two kinds alternate
    new = np.where(starts, 2e8, 1e8)
    assert np.array_equal(ms.k(sw), new)
    assert all(ms.k(float(s)) == v for s, v in zip(sw[:50], new[:50], strict=True))
    # one ulp before a switch the old value still holds
    assert np.array_equal(ms.k(np.nextafter(sw, -np.inf)), np.where(starts, 1e8, 2e8))


# ---------------------------------------------------------------- matrices

def test_matrices_entries_from_spec(paper):
    g, b = paper.gear, paper.brake
    M, C, K = brakectl.linear_matrices(paper, SPEED)
    cb, ca_ = math.cos(g.beta), math.cos(g.alpha_g)
    L = np.array([cb * ca_, -cb * ca_, 0, g.R_p * cb, g.R_r * cb, 0, 0, 0])
    km = 1.6e8
    # damping from spec section 3's formulas at zeta = 0.05: 2 zeta sqrt(k_y2 m_b2) and
    # 2 zeta_m sqrt(k_mean m_eq), m_eq = 1/(R_p^2/I_P + R_r^2/I_R)
    C_y2 = 2 * 0.05 * math.sqrt(1e8 * 2.5)
    c_m = 2 * 0.05 * math.sqrt(km / (0.025**2 / 2.6e-4 + 0.055**2 / 4.5e-4))
    assert np.diag(M) == pytest.approx([1.8, 2.5, 4.3e-3, 2.6e-4, 4.5e-4, 0.16, 0.16, 0.32])
    assert K[1, 1] == pytest.approx(g.k_y2 + 4 * b.k * g.cst + km * L[1] ** 2)
    assert C[1, 1] == pytest.approx(C_y2 + 4 * b.d * g.cst + c_m * L[1] ** 2)
    assert K[4, 7] == -g.k_s2 and K[7, 4] == -g.k_s2
    assert K[2, 3] == -g.k_s1 and C[2, 2] == pytest.approx(g.C_s1 + g.C_p1)
    assert C[7, 7] == pytest.approx(g.C_s2 + g.C_p2)
    # mesh damping c_m L^T L: same sign convention as the mesh stiffness
    assert C[3, 4] == pytest.approx(c_m * g.R_p * g.R_r * cb**2)
    assert K[3, 4] == pytest.approx(km * g.R_p * g.R_r * cb**2)
    # brake rows are the 2-DOF brake at the nominal speed, uncoupled from the drivetrain
    Mb, Cb, Kb = brakectl.brake_matrices(paper, SPEED)
    assert C[5:7, 5:7] == pytest.approx(Cb, rel=1e-14)
    assert K[5:7, 5:7] == pytest.approx(Kb, rel=1e-14)
    assert not np.any(K[5:7, list(DRIVETRAIN)]) and not np.any(C[list(DRIVETRAIN), 5:7])


def test_static_equilibrium_solves_k_q_f(paper):
    cm = coupled_matrices(paper)
    q = static_equilibrium(paper)
    K = cm.stiffness(1.6e8)
    assert np.abs(K @ q - cm.F).max() <= 1e-9 * np.abs(cm.F).max()
    assert q[2] == 0.0
    # the pinion row: s2 k delta = k_s1 (theta_M - theta_P) = T_m
    assert 1.6e8 * (cm.L @ q) * cm.L[3] == pytest.approx(paper.load.T_m, rel=1e-9)


def test_load_is_orthogonal_to_rigid_body_mode(paper):
    cm = coupled_matrices(paper)
    K = cm.stiffness(1.6e8)
    w, v = np.linalg.eigh(K[np.ix_(DRIVETRAIN, DRIVETRAIN)])
    rigid = v[:, np.argmin(np.abs(w))]
    assert abs(rigid @ cm.F[list(DRIVETRAIN)]) <= 1e-9 * np.abs(cm.F).max()


# ---------------------------------------------------------------- python-control blocks

def test_interconnected_linearisation_equals_assembled_matrices(paper):
    k_mean = 1.6e8
    sys = coupled_system(paper, SPEED, k=k_mean)
    order = state_order(sys)
    lin = ct.linearize(sys, _equilibrium_state(paper, sys), _torques(paper))
    A = lin.A[np.ix_(order, order)]
    expected = coupled_matrices(paper).state_matrix(SPEED, k_mean)
    scale = np.abs(expected).max(axis=1, keepdims=True)
    assert np.abs(A - expected).max(axis=None) <= 1e-9 * scale.max()
    assert np.all(np.abs(A - expected) <= 1e-9 * scale)
    # B: the torques enter theta_M_dot and q3_dot rows
    B = lin.B[order]
    cm = coupled_matrices(paper)
    assert B[8 + 2, 0] == pytest.approx(1 / cm.M[2, 2]) and B[8 + 7, 1] == pytest.approx(
        1 / cm.M[7, 7])
    assert np.count_nonzero(B) == 2


def test_equilibrium_is_at_rest_in_interconnected_system(paper):
    sys = coupled_system(paper, SPEED, k=1.6e8)
    xdot = sys.dynamics(0.0, _equilibrium_state(paper, sys), _torques(paper))
    # accelerations vanish up to rounding of forces of order k * delta ~ 1e3 N
    assert np.abs(xdot).max() <= 1e-6


def test_nonlinear_brake_block_linearises_to_brake_system(paper):
    nl = nonlinear_brake_system(paper, SPEED)
    lin = ct.linearize(nl, np.zeros(4), [0.0])
    # python-control's finite differences of a block linear in the state: 2.2e-16 measured
    assert lin.A == pytest.approx(brakectl.brake_system(paper, SPEED).A, rel=1e-13, abs=0)


def test_nonlinear_brake_block_uses_actual_disc_speed(paper):
    nl = nonlinear_brake_system(paper, SPEED)
    x = np.array([1e-4, -2e-4, 0.3, 0.2])
    at_w = brakectl.brake_system(paper, SPEED + 1.5).A @ x
    assert nl.dynamics(0.0, x, [1.5]) == pytest.approx(at_w, rel=1e-12)


def test_gear_block_is_time_varying(paper):
    sys = coupled_system(paper, SPEED)
    x = _equilibrium_state(paper, sys)
    T = brakectl.mesh_stiffness(paper, SPEED).period
    a = sys.dynamics(0.1 * T, x, _torques(paper))  # two pairs: k_max
    b = sys.dynamics(0.9 * T, x, _torques(paper))  # one pair: k_min
    cm = coupled_matrices(paper)
    q = static_equilibrium(paper)
    order = state_order(sys)
    for xdot, k in ((a, 2e8), (b, 1e8)):
        expected = (cm.F - cm.stiffness(k) @ q) / np.diag(cm.M)
        assert xdot[order[8:]] == pytest.approx(expected, rel=1e-9, abs=1e-6)


# ---------------------------------------------------------------- independent transcription

ODD_GEAR = {
    "m_b1": 1.37, "m_b2": 2.91, "I_M": 3.7e-3, "I_P": 2.3e-4, "I_R": 5.1e-4, "R_p": 0.027,
    "R_r": 0.061, "k_y1": 1.3e8, "k_y2": 0.8e8, "C_y1": 1100.0, "C_y2": 1700.0,
    "C_p1": 0.004, "C_p2": 0.009, "k_s1": 1.1e5, "k_s2": 0.7e5, "C_s1": 0.003, "C_s2": 0.008,
    "c_m": 350.0, "beta": 0.31, "alpha_g": 0.37, "epsilon": 1.45, "k_min": 0.9e8,
    "k_max": 2.3e8, "cst": 0.63,
}
"""Every gear value distinct and away from the preset, so a swapped symbol or sign shows."""


def _odd_params(spec, model):
    return brakectl.Params(model=model, brake=brakectl.BrakeParams(**spec.ODD),
                           gear=brakectl.GearParams(**ODD_GEAR),
                           load=brakectl.LoadParams(T_m=13.0))


@pytest.mark.parametrize("model", ["four_contact", "two_contact"])
def test_matrices_equal_independent_transcription(spec, model):
    params = _odd_params(spec, model)
    cm = coupled_matrices(params)
    for W, k in ((0.7, ODD_GEAR["k_min"]), (9.0, ODD_GEAR["k_max"]), (31.0, 1.7e8)):
        M, C, K, F = spec_coupled(params, spec, W, k)
        assert np.abs(cm.damping(W) - C).max() <= 1e-14 * np.abs(C).max()
        assert np.abs(cm.stiffness(k) - K).max() <= 1e-14 * np.abs(K).max()
        assert np.array_equal(cm.M, M) and np.array_equal(cm.F, F)


@pytest.mark.parametrize("model", ["four_contact", "two_contact"])
def test_casadi_rhs_uses_actual_disc_speed(spec, model):
    """The CasADi right-hand side at states with q3' far from 0: every brake term takes
    ``W = speed + q3'`` (a nominal-speed ``C1 / speed`` would be far off at speed 0.8)."""
    from brakectl.dynamics.coupled_data import model_data
    from brakectl.dynamics.simulation import coupled_rhs

    params = _odd_params(spec, model)
    speed = 0.8
    rhs = coupled_rhs()
    p = model_data(coupled_matrices(params), speed)
    rng = np.random.default_rng(7)
    for k, q3_dot in ((ODD_GEAR["k_min"], -0.55), (ODD_GEAR["k_max"], 1.9), (1.2e8, 0.0)):
        x = np.concatenate([rng.normal(scale=1e-6, size=8), rng.normal(scale=1e-3, size=8)])
        x[15] = q3_dot
        M, C, K, F = spec_coupled(params, spec, speed + q3_dot, k)
        expected = np.concatenate([x[8:], np.linalg.solve(M, F - K @ x[:8] - C @ x[8:])])
        got = np.asarray(rhs(x, p, k)).ravel()
        assert np.abs(got - expected).max() <= 1e-12 * np.abs(expected).max()


def test_static_equilibrium_equals_independent_solution(spec):
    """``K q = F`` with ``theta_M = 0`` imposed by a Lagrange multiplier (which must be 0:
    the load is orthogonal to the rigid-body rotation); y1, y2 signs follow ``L``."""
    params = _odd_params(spec, "four_contact")
    g = params.gear
    k_mean = (g.epsilon - 1) * g.k_max + (2 - g.epsilon) * g.k_min
    _, _, K, F = spec_coupled(params, spec, 5.0, k_mean)
    e = np.zeros(8)
    e[2] = 1.0
    sol = np.linalg.solve(np.block([[K, e[:, None]], [e[None, :], np.zeros((1, 1))]]),
                          np.append(F, 0.0))
    assert abs(sol[8]) <= 1e-9 * np.abs(F).max()
    q = static_equilibrium(params)
    assert np.abs(q - sol[:8]).max() <= 1e-9 * np.abs(sol[:8]).max()
    assert q[0] < 0 < q[1]  # mesh force s1 k delta pushes block 1 down, block 2 up


# ---------------------------------------------------------------- the seven blocks


def test_coupled_subsystems_signals_join_up(paper):
    """Seven named blocks; every input is some block's output or one of the two torques."""
    blocks = brakectl.coupled_subsystems(paper, SPEED)
    assert [b.name for b in blocks] == ["bearings", "motor", "shaft1", "gear", "shaft2", "disc",
                                        "brake"]
    outputs = [o for b in blocks for o in b.output_labels]
    assert len(outputs) == len(set(outputs))  # no signal driven twice
    inputs = {i for b in blocks for i in b.input_labels}
    assert inputs - set(outputs) == {"T_m", "T_L"}
    states = [s for b in blocks for s in b.state_labels]
    dofs = ["y1", "y2", "theta_M", "theta_P", "theta_R", "q1", "q2", "q3"]
    assert sorted(states) == sorted([*dofs, *(f"{q}_dot" for q in dofs)])


def test_coupled_subsystems_blocks_equal_spec_closed_forms(paper):
    """Each mass block's poles are the roots of ``m s^2 + c s + k`` with the spec's values
    (the bearings with the pad guide ``4 k cst``, ``4 d cst``; motor and disc free with their
    bearing damping); each shaft's torques are ``-+(k_s (a - b) + C_s (a' - b'))``; the gear
    block at a fixed mesh stiffness linearises to the pinion and wheel rows of the assembled
    matrices (``test_matrices_entries_from_spec``)."""
    g, b = paper.gear, paper.brake
    blocks = {blk.name: blk for blk in brakectl.coupled_subsystems(paper, SPEED, k=1.6e8)}

    def roots(m, c, k):
        return np.roots([m, c, k])

    # bearing damping from the spec's assumption C_y = 2 zeta sqrt(k_y m_b) (spec table)
    C_y1 = 2 * g.zeta_y1 * np.sqrt(g.k_y1 * g.m_b1)
    C_y2 = 2 * g.zeta_y2 * np.sqrt(g.k_y2 * g.m_b2)
    expected = np.concatenate([roots(g.m_b1, C_y1, g.k_y1),
                               roots(g.m_b2, C_y2 + 4 * b.d * g.cst, g.k_y2 + 4 * b.k * g.cst)])
    np.testing.assert_allclose(np.sort_complex(blocks["bearings"].poles()),
                               np.sort_complex(expected), rtol=1e-13)
    np.testing.assert_allclose(blocks["bearings"].B[2:], np.diag([1 / g.m_b1, 1 / g.m_b2]),
                               rtol=1e-15)
    for name, inertia, damping in (("motor", g.I_M, g.C_p1), ("disc", b.I_D3, g.C_p2)):
        blk = blocks[name]
        np.testing.assert_allclose(np.sort(blk.poles().real), [-damping / inertia, 0.0],
                                   rtol=1e-14, atol=1e-300)
        np.testing.assert_allclose(blk.B[1], [1 / inertia, 1 / inertia], rtol=1e-15)
    a, bb, da, db = 1e-3, -2e-3, 0.3, 0.1  # rotations and velocities of the two ends
    for name, k_s, c_s in (("shaft1", g.k_s1, g.C_s1), ("shaft2", g.k_s2, g.C_s2)):
        torque = -(k_s * (a - bb) + c_s * (da - db))
        np.testing.assert_allclose(blocks[name].D @ [a, bb, da, db], [torque, -torque],
                                   rtol=1e-15)
    gear = blocks["gear"]
    lin = ct.linearize(gear, np.zeros(4), np.zeros(6))
    M, C, K = brakectl.linear_matrices(paper, SPEED, k=1.6e8)
    rows = [3, 4]  # theta_P, theta_R
    inertia = np.diag(M)[rows][:, None]
    # the block holds the pinion and wheel inertias, the mesh, and the bearing damping C_p;
    # the shafts' stiffness and damping sit in their own blocks
    K_pr = K[np.ix_(rows, rows)] - np.diag([g.k_s1, g.k_s2])
    C_pr = C[np.ix_(rows, rows)] - np.diag([g.C_s1, g.C_s2])
    # python-control linearises by finite differences; the block is linear: 2.2e-16 measured
    np.testing.assert_allclose(lin.A[2:, :2], -K_pr / inertia, rtol=1e-12)
    np.testing.assert_allclose(lin.A[2:, 2:], -C_pr / inertia, rtol=1e-12)
