"""Coupled brake-gear model with a controller in the loop (issue 13 item 4).

References: a static velocity feedback ``M = -g q_dot`` on the tilts is exactly a tilt
damping ``d_t + g`` in the coupled model (docs/model.md: the brake rows' damping is the
2-DOF ``C0``, which holds ``d_t I``), so the controlled run must equal the plain
``brakectl.simulate`` with ``d_t + g`` — a different code path (no controller, no sensor or
actuator matrices); before ``switch_on`` it must equal the open-loop run. A dynamic
controller is checked against ``scipy.integrate.solve_ivp`` (DOP853) of the linear closed
loop assembled by ``control.feedback`` from the 2-DOF brake, over a run short enough that
the disc speed stays near its nominal value (the tilts are then linear).
"""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import brakectl

RATES = ("q1_dot", "q2_dot")


def test_velocity_feedback_equals_added_tilt_damping(paper):
    g = 4.0
    loop = brakectl.closed_loop(paper, g * np.eye(2), sensors=RATES)
    got = brakectl.simulate_closed_loop(loop, 12.0, 0.02)
    ref = brakectl.simulate(paper.with_value("d_t", paper.brake.d_t + g), 12.0, 0.02)
    q, q_ref = got.response.states[:8], ref.states[:8]  # the eight coordinates
    scale = np.abs(q_ref).max(axis=1, keepdims=True) + 1e-300
    # achieved: 5.5e-8 of each coordinate's largest value: the closed loop integrates all
    # 16 + controller states with the order-14 step (50 us), while simulate now propagates
    # the drivetrain exactly (both agreed to 3e-14 while both used the same step)
    assert np.max(np.abs(q - q_ref) / scale) < 1e-7
    # the applied moments are -g q_dot of the tilts
    rates = np.column_stack([got.response.state(r) for r in RATES])
    assert np.allclose(got.moments, -g * rates, rtol=1e-13, atol=0)


def test_before_switch_on_it_is_the_open_loop(paper):
    loop = brakectl.closed_loop(paper, 5.0 * np.eye(2), sensors=RATES)
    got = brakectl.simulate_closed_loop(loop, 12.0, 0.02, switch_on=0.01)
    ref = brakectl.simulate(paper, 12.0, 0.01)
    before = got.time <= 0.01
    # the open-loop run before switch-on: simulate propagates the drivetrain exactly, the
    # closed loop integrates every state with the order-14 step (50 us) -- achieved 2.6e-7
    # of each state's largest value (the closed loop's own step error)
    q, q_ref = got.response.states[:, before], ref.states
    scale = np.abs(q_ref).max(axis=1, keepdims=True) + 1e-300
    assert np.max(np.abs(q - q_ref) / scale) < 5e-7
    assert not np.any(got.moments[got.time < 0.01])
    assert np.all(np.abs(got.moments[got.time > 0.0101]).max(axis=0) > 0)


def test_saturation_bounds_the_moments(paper):
    loop = brakectl.closed_loop(paper, 5e3 * np.eye(2), sensors=RATES)
    got = brakectl.simulate_closed_loop(loop, 12.0, 0.005, saturation=1e-3)
    peak = np.abs(got.moments).max(axis=0)
    assert np.all(peak <= 1e-3) and np.all(peak == pytest.approx(1e-3, rel=1e-12))


def test_dynamic_controller_against_solve_ivp_of_the_linear_loop(paper):
    """Tilts under a first-order controller on ``q1, q2`` with a lag, against the linear
    closed loop ``control.feedback(lag * brake, K)`` integrated by DOP853."""
    speed, tau = 12.0, 3e-4
    K = ct.ss(-2000.0 * np.eye(2), 2000.0 * np.eye(2), np.array([[4e4, 0], [1e4, 3e4]]),
              np.zeros((2, 2)), inputs=["q1", "q2"], outputs=["M1", "M2"])
    loop = brakectl.closed_loop(paper, K, actuator_lag=tau)
    got = brakectl.simulate_closed_loop(loop, speed, 0.004, max_step=2e-5)
    P = brakectl.brake_system(paper, speed)  # outputs q1, q2
    lag = ct.ss(-np.eye(2) / tau, np.eye(2) / tau, np.eye(2), 0)
    cl = ct.feedback(P * lag, ct.ss(K.A, K.B, K.C, K.D))
    # initial state of the linear loop: tilts (q1(0), 0), rates, lag and controller at rest
    x0 = np.zeros(cl.nstates)
    x0[: P.nstates + 2] = np.linalg.lstsq((P * lag).C, [paper.initial.q1, 0.0], rcond=None)[0]
    sol = solve_ivp(lambda t, x: cl.A @ x, (0, got.time[-1]), x0, method="DOP853",
                    t_eval=got.time, rtol=1e-12, atol=1e-18)
    y = (cl.C @ sol.y).T  # q1, q2
    # achieved: 2.6e-6 of the largest tilt; the coupled model's disc speed speed + q3'
    # moves a little with the drivetrain (C1/W, W G), the linear reference holds it fixed
    tilts = np.column_stack([got.response.state("q1"), got.response.state("q2")])
    assert np.max(np.abs(tilts - y)) < 1e-5 * np.abs(y).max()


def test_bad_arguments(paper):
    loop = brakectl.closed_loop(paper, np.eye(2), sensors=RATES)
    with pytest.raises(ValueError, match="switch_on"):
        brakectl.simulate_closed_loop(loop, 12.0, 0.01, switch_on=-1)
    with pytest.raises(ValueError, match="switch_on = 0.01 s is not before the end"):
        brakectl.simulate_closed_loop(loop, 12.0, 0.01, switch_on=0.01)  # would never act
    with pytest.raises(ValueError, match="saturation"):
        brakectl.simulate_closed_loop(loop, 12.0, 0.01, saturation=0)
    with pytest.raises(ValueError, match="paper brake"):
        brakectl.simulate_closed_loop(brakectl.brake_family(paper), 12.0, 0.01)
