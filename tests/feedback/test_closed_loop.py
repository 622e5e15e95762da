"""Closed loops of the brake and a controller (issue 13): checked against independent results.

References: the exact crossings of the brake with a changed tilt damping (50-digit Hurwitz
roots typed from the spec, ``tests/reference_crossings.py``: a static velocity feedback
``M = -g q_dot`` is exactly ``d_t -> d_t + g``); a one-DOF plant with a first-order
controller whose crossing is the root of a quadratic (worked out by hand in the test);
and the poles of ``control.feedback`` of the open-loop ``StateSpace`` (built by
``brakectl.brake_system``, not by the closed-loop code) and the controller.
"""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest
from reference_crossings import reference_crossings

import brakectl
from brakectl.models.state_family import first_order

RATES = ("q1_dot", "q2_dot")


def _params(values):
    base = brakectl.preset("paper")
    for k, v in values.items():
        base = base.with_value(k, v)
    return base


@pytest.mark.parametrize("method", ["scan", "auto"])
@pytest.mark.parametrize("values", ["TABLE1", "ODD"])
@pytest.mark.parametrize("g", [0.05, 1.0, 2.0], ids=lambda g: f"g={g}")
def test_velocity_feedback_is_added_damping(spec, values, g, method):
    """Crossings of ``M = -g q_dot`` = exact crossings of the brake with ``d_t + g``, by the
    first-order scan and (``auto``: a static loop is quadratic again) the Hurwitz count."""
    vals = getattr(spec, values)
    cl = brakectl.closed_loop(_params(vals), g * np.eye(2), sensors=RATES)
    got = brakectl.critical_speeds(cl, (0.01, 1e4), method=method)
    ref = reference_crossings(dict(vals, d_t=vals["d_t"] + g), lo=0.01, hi=1e4)
    assert got.method == {"scan": "scan", "auto": "hurwitz"}[method]
    assert [c.direction for c in got.crossings] == [c.direction for c in ref]
    for c, r in zip(got.crossings, ref, strict=True):
        # achieved: 7e-15 relative in speed, 2e-16 in frequency
        assert c.speed == pytest.approx(r.speed, rel=1e-11)
        assert c.frequency_hz == pytest.approx(r.frequency_hz, rel=1e-11)


def test_first_order_form_has_the_quartic_poles(spec):
    """``first_order(family)`` poles = roots of the spec's characteristic quartic."""
    fam = first_order(brakectl.brake_family(spec.params(spec.ODD)))
    for s in (0.3, 7.0, 900.0):
        # achieved: growth rates 8.2e-13 of their own size, frequencies 1e-15
        spec.assert_same_poles(fam.poles(s), spec.roots(spec.ODD, s), rtol=5e-12)


def test_dynamic_controller_closed_form_crossing():
    """One DOF ``q'' + (b s - a) q' + k q = u``, sensor ``q_dot``, controller
    ``xc' = -p xc + p q_dot``, ``u = -kd xc``.

    Characteristic polynomial ``(l^2 + c l + k)(l + p) + kd p l`` with ``c = b s - a``. At
    ``l = i w``: real part ``p (k - w^2) = c w^2``, imaginary ``k - w^2 = -p (c + kd)``, so
    ``w^2 = -p^2 (c + kd) / c`` and ``p c^2 + (k + p^2 + p kd) c + p^2 kd = 0``: the crossing
    damping ``c`` is the root of a quadratic with ``-kd < c < 0``, the speed ``(c + a) / b``.
    """
    a, b, k, p, kd = 3.0, 0.02, 400.0, 15.0, 5.0
    z = np.zeros((1, 1))
    fam = brakectl.SpeedFamily(M=np.eye(1), C0=-a * np.eye(1), C1=z, G=b * np.eye(1),
                               K0=k * np.eye(1), K2=z, dofs=("q",))
    ctrl = ct.ss([[-p]], [[p]], [[kd]], [[0.0]], inputs=["q_dot"], outputs=["u1"])
    cl = brakectl.closed_loop(fam, ctrl, B=np.eye(1))
    roots = np.roots([p, k + p**2 + p * kd, p**2 * kd])
    c = roots[(roots < 0) & (roots > -kd)]
    assert c.size == 1
    s_ref = (c[0] + a) / b
    w_ref = math.sqrt(-(p**2) * (c[0] + kd) / c[0])
    got = brakectl.critical_speeds(cl, (1.0, 1e3))
    (cr,) = got.crossings
    assert cr.direction == "stabilising"  # the damping b s - a grows with speed
    assert cr.speed == pytest.approx(s_ref, rel=1e-12)  # achieved 2.6e-15
    assert 2 * math.pi * cr.frequency_hz == pytest.approx(w_ref, rel=1e-12)


def test_a_speed_family_loop_has_the_family_factors():
    """A loop of a speed family with a named factor ``friction``: the loop's ``with_value``
    gives the poles of the velocity feedback ``u = -g q'`` with the factor changed, and a
    boundary over the factor its crossings. Reference: the matrix
    ``[[0, I], [-(K0 + f KF), -(C0 + g I + s G)]]`` (``M = I``) written out here, its
    eigenvalues by numpy and its crossings by ``brentq`` on the largest real part (sign
    changes on a 4000-speed grid)."""
    from scipy.optimize import brentq

    K0 = np.array([[4.0, 0.0], [0.0, 9.0]])
    KF = np.array([[0.0, 1.0], [-1.0, 0.0]])  # circulatory, scaled by the factor
    C0, G, g = 0.05 * np.eye(2), np.array([[0.0, 0.3], [-0.3, 0.0]]), 0.2
    fam = brakectl.SpeedFamily.from_terms({"M": np.eye(2), "C0": C0, "G": G, "K0": K0},
                                          {"friction": {"K0": KF}}, {"friction": 1.0})
    cl = brakectl.closed_loop(fam, g * np.eye(2), B=np.eye(2), sensors=("q1_dot", "q2_dot"),
                              actuators=("u1", "u2"))
    assert cl.value("friction") == 1.0 and cl.unit("friction") == "-"

    def A(f, s):
        return np.block([[np.zeros((2, 2)), np.eye(2)],
                         [-(K0 + f * KF), -(C0 + g * np.eye(2) + s * G)]])

    for f in (0.5, 2.0):
        for s in (2.0, 20.0):
            got = np.sort_complex(cl.with_value("friction", f).poles(s))
            # achieved: 0 (eigenvalues of the same matrix, assembled two ways)
            assert np.allclose(got, np.sort_complex(np.linalg.eigvals(A(f, s))), rtol=1e-12,
                               atol=0)
    b = brakectl.stability_boundary(cl, "friction", [0.5, 2.0], (0.1, 100.0), progress=False)
    assert b.unit == "-"
    speeds = np.geomspace(0.1, 100.0, 4000)
    for f, r in zip((0.5, 2.0), b.results, strict=True):
        def growth(s, f=f):
            return np.linalg.eigvals(A(f, s)).real.max()

        gr = np.array([growth(s) for s in speeds])
        cells = np.flatnonzero(np.sign(gr[:-1]) != np.sign(gr[1:]))
        ref = [brentq(growth, speeds[i], speeds[i + 1], xtol=1e-14, rtol=1e-14) for i in cells]
        # f = 0.5: stable throughout; f = 2: two crossings (0.74, 23.9 rad/s); achieved 2.7e-15
        assert [c.speed for c in r.crossings] == pytest.approx(ref, rel=1e-12)
    assert len(b.results[1].crossings) == 2
    with pytest.raises(ValueError, match="unknown parameter 'mu'"):
        cl.value("mu")


def _rate_plant(params, speed):
    """The brake at ``speed`` with outputs ``q1_dot, q2_dot`` (from brake_system)."""
    P = brakectl.brake_system(params, speed)
    return ct.ss(P.A, P.B, np.hstack([np.zeros((2, 2)), np.eye(2)]), 0)


@pytest.mark.parametrize("lag", [None, 2e-4], ids=["no-lag", "lag"])
def test_poles_match_control_feedback(spec, lag):
    """Closed-loop poles at sample speeds = poles of ``control.feedback(P, K)``."""
    params = spec.params(spec.ODD)
    rng = np.random.default_rng(13)
    Ac = np.diag([-800.0, -3000.0]) + 50 * rng.standard_normal((2, 2))
    Bc, Cc, Dc = rng.standard_normal((2, 2)), rng.standard_normal((2, 2)), 0.3 * np.eye(2)
    K = ct.ss(Ac, Bc, Cc, Dc, inputs=list(RATES), outputs=["M1", "M2"])
    cl = brakectl.closed_loop(params, K, actuator_lag=lag, gain=1.7)
    assert cl.n == 4 + 2 + (2 if lag else 0)
    for s in (0.5, 12.0, 3000.0):
        P = _rate_plant(params, s)
        if lag:
            P = P * ct.ss(-np.eye(2) / lag, np.eye(2) / lag, np.eye(2), 0)
        ref = ct.feedback(P, 1.7 * ct.ss(Ac, Bc, Cc, Dc)).poles()
        # achieved: growth rates 2.6e-12 of their own size, frequencies 1.5e-15
        spec.assert_same_poles(cl.poles(s), ref, rtol=1e-11)
        # and the closed loop assembled by control.interconnect from named blocks
        spec.assert_same_poles(cl.system(s).poles(), ref, rtol=1e-11)


def test_signals_are_joined_by_name_not_by_position(spec):
    """A controller measuring ``(q2_dot, q1_dot)`` and driving ``(M2, M1)`` is the controller
    with its input and output permuted (``control.feedback`` with the permuted matrices),
    and a one-sensor one-actuator controller with a lag picks its plant column and row."""
    params = spec.params(spec.ODD)
    rng = np.random.default_rng(7)
    Ac = np.diag([-800.0, -3000.0]) + 50 * rng.standard_normal((2, 2))
    Bc, Cc, Dc = (rng.standard_normal((2, 2)) for _ in range(3))
    swap = np.array([[0.0, 1.0], [1.0, 0.0]])
    K = ct.ss(Ac, Bc, Cc, Dc, inputs=["q2_dot", "q1_dot"], outputs=["M2", "M1"])
    cl = brakectl.closed_loop(params, K)
    K1 = ct.ss([[-500.0]], [[1.0]], [[3.0]], [[0.7]], inputs=["q2_dot"], outputs=["M1"])
    cl1 = brakectl.closed_loop(params, K1, actuator_lag=1e-3)
    lag = ct.ss([[-1e3]], [[1e3]], [[1.0]], 0)
    for s in (1.0, 100.0):
        P = _rate_plant(params, s)
        ref = ct.feedback(P, ct.ss(Ac, Bc @ swap, swap @ Cc, swap @ Dc @ swap)).poles()
        spec.assert_same_poles(cl.poles(s), ref, rtol=1e-11)  # achieved 0
        P1 = ct.ss(P.A, P.B[:, :1], P.C[1:2], 0) * lag
        ref1 = ct.feedback(P1, ct.ss([[-500.0]], [[1.0]], [[3.0]], [[0.7]])).poles()
        # achieved 3.5e-11 (a growth rate 1e5 times smaller than the pole)
        spec.assert_same_poles(cl1.poles(s), ref1, rtol=1e-10)


def test_scheduled_gain_in_the_basis_is_exact(spec):
    """A schedule ``g(s) = 0.5 + 40/s + 0.002 s`` is fitted exactly; its poles at each
    speed are those of ``control.feedback`` with the gain of that speed."""
    params = spec.params(spec.TABLE1)

    def sched(s):
        return (0.5 + 40.0 / s + 0.002 * s) * np.eye(2)

    cl = brakectl.closed_loop(params, sched, sensors=RATES, schedule_range=(1, 1e3))
    assert cl.fit_error < 1e-12  # achieved 1.4e-15
    # the repr says the loop is a fit (a misfit of a far-from-Laurent schedule is visible)
    assert "scheduled over 1..1000 rad/s, fit_error=" in repr(cl)
    for s in (2.0, 70.0, 950.0):
        ref = ct.feedback(_rate_plant(params, s), ct.ss([], [], [], sched(s))).poles()
        spec.assert_same_poles(cl.poles(s), ref, rtol=1e-12)  # achieved 6.8e-14


def test_boundary_and_map_over_the_gain(spec):
    """Boundary over ``gain`` = reference crossings with ``d_t + g``; the map's growth
    rate = the largest real part of the spec quartic's roots with ``d_t + g``."""
    vals = spec.TABLE1
    cl = brakectl.closed_loop(spec.params(vals), np.eye(2), sensors=RATES)
    gains = [0.1, 0.5, 2.0]
    b = brakectl.stability_boundary(cl, "gain", gains, speed_range=(0.01, 1e4))
    for g, r in zip(gains, b.results, strict=True):
        ref = reference_crossings(dict(vals, d_t=vals["d_t"] + g), lo=0.01, hi=1e4)
        assert [c.speed for c in r.crossings] == pytest.approx([c.speed for c in ref],
                                                                rel=1e-11)
    speeds = [5.0, 50.0, 500.0]
    sm = brakectl.stability_map(cl, "gain", gains, speeds)
    for i, g in enumerate(gains):
        for j, s in enumerate(speeds):
            ref = spec.roots(dict(vals, d_t=vals["d_t"] + g), s).real.max()
            assert sm.growth_rate[i, j] == pytest.approx(ref, rel=1e-8, abs=1e-9)
    pm = brakectl.pole_map(cl, speeds)
    spec.assert_same_poles(pm.poles[1], spec.roots(dict(vals, d_t=vals["d_t"] + 1.0), 50.0),
                           rtol=1e-12)  # achieved 3.3e-13


def test_second_order_form_of_a_static_loop(spec):
    """A static loop on tilts and rates is quadratic: its state matrix is the loop's, and
    loops with states, a lag or a schedule are not."""
    params = spec.params(spec.ODD)
    D = np.array([[3.0, -1.0, 2e4, 0.0], [0.5, 2.0, 0.0, -3e3]])
    cl = brakectl.closed_loop(params, D, sensors=("q1_dot", "q2_dot", "q1", "w_rim"),
                              rim_angle=0.3, gain=1.3)
    fam = cl.second_order()
    for s in (0.4, 30.0, 2000.0):
        P = brakectl.brake_system(params, s)  # independent: A - B (gain D) C
        r = spec.ODD["r"]
        Cy = np.array([[0, 0, 1, 0], [0, 0, 0, 1], [1, 0, 0, 0],
                       [r * math.sin(0.3), -r * math.cos(0.3), 0, 0]])
        assert np.allclose(fam.state_matrix(s), P.A - 1.3 * P.B @ D @ Cy, rtol=1e-13,
                           atol=1e-9)
    assert brakectl.closed_loop(params, D[:, :2], sensors=RATES, actuator_lag=1e-4
                                ).second_order() is None


def test_parameters_of_the_closed_loop_rebuild_it(spec):
    cl = brakectl.closed_loop(spec.params(spec.TABLE1), np.eye(2), sensors=RATES,
                              actuator_lag=1e-4)
    assert cl.value("mu") == spec.TABLE1["mu"]
    assert cl.unit("actuator_lag") == "s"
    other = cl.with_value("mu", 0.4)
    assert other.value("mu") == 0.4 and other.value("actuator_lag") == 1e-4
    ref = brakectl.closed_loop(spec.params(dict(spec.TABLE1, mu=0.4)), np.eye(2),
                               sensors=RATES, actuator_lag=1e-4)
    assert np.array_equal(other.state_matrix(9.0), ref.state_matrix(9.0))
    with pytest.raises(ValueError, match="unknown parameter 'nope'"):
        cl.value("nope")


def test_rim_sensor_is_the_axial_displacement(spec):
    """``w_rim = r (q1 sin phi - q2 cos phi)``: feeding it back with gain g on M1 is the
    state feedback ``M1 = -g r (q1 sin phi - q2 cos phi)`` (checked with control.feedback)."""
    params = spec.params(spec.TABLE1)
    phi, g = 0.6, 2e5
    cl = brakectl.closed_loop(params, [[g]], sensors=("w_rim",), actuators=("M1",),
                              rim_angle=phi)
    P = brakectl.brake_system(params, 20.0)
    r = spec.TABLE1["r"]
    Kx = np.array([[g * r * math.sin(phi), -g * r * math.cos(phi), 0, 0], [0, 0, 0, 0]])
    ref = np.linalg.eigvals(P.A - P.B @ Kx)
    # achieved 0: the same matrix, assembled by another path, to the last bit
    spec.assert_same_poles(cl.poles(20.0), ref, rtol=1e-12)


@pytest.mark.parametrize("kwargs, match", [
    (dict(controller=np.eye(2), sensors=("q1_dot", "nope")), "unknown sensor 'nope'"),
    (dict(controller=np.eye(2), sensors=("M1", "q2")), "measures 'M1', an input"),
    (dict(controller=np.eye(2), sensors=RATES, actuators=("M1", "M3")),
     "unknown actuator 'M3'"),
    (dict(controller=np.eye(3), sensors=RATES), "3 inputs and 3 outputs"),
    (dict(controller=[[1.0, np.nan], [0, 1]], sensors=RATES), "non-finite"),
    (dict(controller=np.eye(2)), "needs sensors"),
    (dict(controller=np.eye(2), sensors=RATES, actuator_lag=0.0), "actuator_lag = 0 s"),
    (dict(controller=ct.tf([1.0], [1.0, 1.0])), r"unknown sensor 'u\[0\]'.*label the"),
    (dict(controller=ct.tf([1.0], [1.0, 1.0]), sensors=("q1_dot",)),
     r"unknown actuator 'y\[0\]'.*actuators=\(\.\.\.\)"),
    (dict(controller=np.eye(2), sensors=("q1_dot", "q1_dot")), "sensor named twice"),
    (dict(controller=[[1.0]], sensors=("w_rim",), actuators=("M1",), rim_angle=np.nan),
     "rim_angle = nan must be a finite angle"),
    (dict(controller=[[1.0]], sensors=("w_rim",), actuators=("M1",), rim_angle="left"),
     "rim_angle = 'left' must be a finite angle"),
])
def test_bad_closed_loops_are_one_line_errors(paper, kwargs, match):
    controller = kwargs.pop("controller")
    with pytest.raises(ValueError, match=match) as err:
        brakectl.closed_loop(paper, controller, **kwargs)
    assert "\n" not in str(err.value)


def test_observer_loop_crossings_against_an_eigenvalue_sweep(paper):
    """An 8-state loop (one rim sensor, Kalman observer and LQR at 100 rad/s): the scan's
    crossings against a dense sweep of ``max Re eig A(s)`` (numpy) refined by ``brentq``."""
    from scipy.optimize import brentq

    from brakectl.feedback.designs import lqr_gain, observer_controller

    ctrl = observer_controller(paper, 100.0, lqr_gain(paper, 100.0), "w_rim",
                               process_noise=5e-5, sensor_noise=5e-19, rim_angle=math.pi / 4)
    cl = brakectl.closed_loop(paper, ctrl, rim_angle=math.pi / 4)
    assert cl.n == 8
    got = brakectl.critical_speeds(cl, (0.01, 1e4))

    def growth(s):
        return np.linalg.eigvals(cl.state_matrix(s)).real.max()

    grid = np.geomspace(0.01, 1e4, 3000)
    g = np.array([growth(s) for s in grid])
    idx = np.flatnonzero(np.sign(g[:-1]) != np.sign(g[1:]))
    ref = [brentq(growth, grid[i], grid[i + 1], xtol=1e-14, rtol=1e-13) for i in idx]
    assert len(ref) == 3
    # achieved: 1.7e-12 relative (the lowest crossing, at 0.0102 rad/s)
    assert [c.speed for c in got.crossings] == pytest.approx(ref, rel=1e-10)
    assert [c.direction for c in got.crossings] == [
        "destabilising" if g[i + 1] > 0 else "stabilising" for i in idx]
