"""The paper's brake with unilateral contact (pad lift-off), against independent references.

References (none of them uses brakectl.models.contact or the collocation):

- the linear brake ``brake_family`` / ``brake_matrices`` (the existing linear code path) and
  its contact-free part ``brake_family(params, k=0, d=0)``: the Jacobian of the model's
  right-hand side and of its full contact moment at the equilibrium must be them;
- a right-hand side written here a second time in numpy from docs/model.md and
  docs/nonlinear.md: the two pads' normal forces ``N0 +- r (k q1 + d q1')``, each pad's
  moment ``-max(N, 0) b / (2 r)`` with ``b = [2 r^2 (1 + cos a), -2 r (mu h + r sin a)]``,
  integrated by ``solve_ivp`` (DOP853) restarted at every lift-off and touch-down (event
  detection), and cycles of it by shooting (Newton on the flow map);
- the first harmonic of that force along the critical mode (describing function) for the
  direction of the branch beyond lift-off.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import brakectl
from brakectl.cli import main
from brakectl.models.contact import LiftOffBrake
from brakectl.models.nonlinear_rhs import first_order_rhs

PAPER = brakectl.preset("paper")


# ---- the independent right-hand side ---------------------------------------------------------

class Reference:
    """The brake with pads that lift off, written from the docs (numpy only)."""

    def __init__(self, params, speed):
        b = params.brake
        self.M, self.C, self.K = brakectl.brake_matrices(params, speed)
        self.Minv = np.linalg.inv(self.M)
        c = 1.0 if params.model == "two_contact" else 1 + math.cos(b.alpha)
        s = 0.0 if params.model == "two_contact" else math.sin(b.alpha)
        self.pad = np.array([2 * b.r**2 * c, -2 * b.r * (b.mu * b.h + b.r * s)]) / (2 * b.r)
        self.N0, self.r, self.k, self.d = b.N0, b.r, b.k, b.d

    def normal(self, x):
        """Normal forces of pad A (face -h/2) and pad B, unclipped."""
        u = self.r * (self.k * x[0] + self.d * x[2])
        return np.array([self.N0 + u, self.N0 - u])

    def rhs(self, _t, x):
        q, v = x[:2], x[2:]
        NA, NB = self.normal(x)
        # the linear model has every pad pushing with -N (b / 2r) (A) and +N (b / 2r) (B);
        # a pad cannot pull: add back what the linear model counts where N < 0
        f = (max(-NA, 0.0) - max(-NB, 0.0)) * self.pad
        return np.concatenate([v, -self.Minv @ (self.C @ v + self.K @ q + f)])

    def jacobian(self, x):
        """``F_x``: the linear brake's, minus the stiffness and damping of a lifted pad."""
        A = np.block([[np.zeros((2, 2)), np.eye(2)], [-self.Minv @ self.K, -self.Minv @ self.C]])
        lifted = float(np.sum(self.normal(x) < 0))
        du = self.r * np.array([self.k, 0.0, self.d, 0.0])   # du/dx, u = r (k q1 + d q1')
        A[2:] += lifted * np.outer(self.Minv @ self.pad, du)
        return A

    def monodromy(self, x0, T):
        """The exact product of the pieces' ``expm(F_x dt)`` along the cycle from ``x0``
        (switch times from a dense solution; ``F_x`` constant on a piece)."""
        from scipy.linalg import expm

        sol = solve_ivp(self.rhs, (0, T), x0, method="DOP853", rtol=1e-12, atol=1e-16,
                        dense_output=True)
        t = np.linspace(0, T, 100001)
        N = self.normal(sol.sol(t))
        cuts = [0.0, T]
        for row in N:
            for j in np.flatnonzero(np.sign(row[:-1]) != np.sign(row[1:])):
                cuts.append(t[j] + (t[j + 1] - t[j]) * row[j] / (row[j] - row[j + 1]))
        cuts = np.unique(cuts)
        Phi = np.eye(4)
        for a, b in zip(cuts[:-1], cuts[1:], strict=True):
            Phi = expm(self.jacobian(sol.sol(0.5 * (a + b))) * (b - a)) @ Phi
        return Phi

    def flow(self, x0, T, dense=False):
        """``x(T)`` from ``x0`` (restarted at every switch); with ``dense``, the normal
        forces' minimum over ``[0, T]`` too."""
        evs = []
        for i in range(2):
            def ev(_t, x, i=i):
                return self.normal(x)[i]
            ev.terminal = True
            evs.append(ev)
        t, x, low = 0.0, np.asarray(x0, float), np.inf
        while t < T:
            sol = solve_ivp(self.rhs, (t, T), x, method="DOP853", rtol=1e-12,
                            atol=1e-14 * max(1.0, np.abs(x0).max()), events=evs,
                            dense_output=dense)
            if dense:
                tt = np.linspace(t, sol.t[-1], 400)
                low = min(low, float(self.normal(sol.sol(tt)).min()))
            x, t = sol.y[:, -1], float(sol.t[-1])
            if sol.status == 1:   # a switch: step just past it
                h = 1e-10 * T
                x, t = x + h * self.rhs(t, x), t + h
        return (x, low) if dense else x



def shoot(params, x0, T, s, iterations=10):
    """The cycle through ``q1 = x0[0]``, ``q1' = 0`` (an extremum of q1): Newton on
    ``x(T) - x(0) = 0`` in ``(q2(0), q2'(0), T, speed)`` (finite-difference Jacobian), so the
    speed is found for the amplitude (well conditioned: the branch is a graph over the
    amplitude; at a fixed speed the cycle's multiplier 1 + 2e-4 makes it ill-conditioned)."""
    w = 2 * math.pi / T
    A = x0[0]
    scale = np.array([A, w * A, T, 1.0])
    u = np.array([x0[1], x0[3], T, s]) / scale

    def G(u):
        q2, v2, T_, s_ = u * scale
        start = np.array([A, q2, 0.0, v2])
        r = Reference(params, s_).flow(start, T_) - start
        return r / np.array([A, A, w * A, w * A])

    for _ in range(iterations):
        g0 = G(u)
        J = np.empty((4, 4))
        for j in range(4):
            du = np.zeros(4)
            du[j] = 1e-7
            J[:, j] = (G(u + du) - g0) / 1e-7
        step = np.linalg.lstsq(J, -g0, rcond=None)[0]
        u = u + step
        if np.max(np.abs(step)) < 1e-11:
            break
    q2, v2, T_, s_ = u * scale
    return np.array([A, q2, 0.0, v2]), T_, s_


# ---- 1. the linearisation is the linear brake ------------------------------------------------

@pytest.mark.parametrize("model", ["four_contact", "two_contact"])
def test_jacobian_at_equilibrium_is_the_linear_brake(model):
    import casadi as ca

    params = PAPER if model == "four_contact" else brakectl.preset("two_contact")
    nl = LiftOffBrake(params)
    F = first_order_rhs(nl)
    x, s = ca.SX.sym("x", 4), ca.SX.sym("s")
    J = ca.Function("J", [x, s], [ca.jacobian(F(x, s), x)])
    for speed in (0.5, 3.0, 6.6577, 20.0, 250.0):
        M, C, K = brakectl.brake_matrices(params, speed)
        A = np.block([[np.zeros((2, 2)), np.eye(2)],
                      [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
        A_nl = np.asarray(J(np.zeros(4), speed))
        assert np.max(np.abs(A_nl - A)) <= 1e-15 * np.max(np.abs(A))  # measured: 0
    # the full contact moment of the points, -sum max(N_i, 0) a_i, written from the
    # points' geometry: zero at the equilibrium (the preloads balance) and its Jacobian
    # the contact terms k b e1^T, d b e1^T of the linear brake
    b = params.brake
    q, v = ca.SX.sym("q", 2), ca.SX.sym("v", 2)
    moment = 0
    for p in nl.points:
        N = b.N0 + b.k * (p.penetration[0] * q[0] + p.penetration[1] * q[1]) \
            + b.d * (p.penetration[0] * v[0] + p.penetration[1] * v[1])
        moment = moment - ca.fmax(N, 0) * ca.DM(p.arm)
    Q = ca.Function("Q", [q, v], [moment, ca.jacobian(moment, q), ca.jacobian(moment, v)])
    Q0, Jq, Jv = (np.asarray(m) for m in Q(np.zeros(2), np.zeros(2)))
    full, bare = brakectl.brake_family(params), brakectl.brake_family(params, k=0.0, d=0.0)
    assert np.max(np.abs(Q0)) <= 1e-12 * b.N0 * b.r          # measured: 5.7e-14 N m
    np.testing.assert_allclose(-Jq, full.K0 - bare.K0, rtol=1e-14, atol=0)
    np.testing.assert_allclose(-Jv, full.C0 - bare.C0, rtol=1e-14, atol=0)


# ---- 2. the lift-off amplitude and the kind ---------------------------------------------------

@pytest.fixture(scope="module")
def branch():
    nl = LiftOffBrake(PAPER)
    lc = brakectl.limit_cycles(nl, (1.0, 20.0), points=30, step=0.001, max_step=0.01)
    return nl, lc


def test_lift_off_amplitude_against_the_linear_response(branch):
    nl, lc = branch
    h = lc.hopf[0]
    a_L = nl.lift_off_amplitude(h)
    # closed form for this reading (every point's penetration is +-r q1): the q1 amplitude
    # at lift-off is N0 / (r |k + i w d|) whatever the mode shape
    b = PAPER.brake
    assert a_L[0] == pytest.approx(b.N0 / (b.r * abs(b.k + 1j * h.omega * b.d)), rel=1e-13)
    # the independent rhs at the crossing, started on the critical mode (scipy's
    # eigenvector) at the closed-form amplitude times (1 -+ 1e-4): over one period the
    # smallest normal force is just above / below zero
    ref = Reference(PAPER, h.speed)
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-ref.Minv @ ref.K, -ref.Minv @ ref.C]])
    lam, V = np.linalg.eig(A)
    k = int(np.argmin(np.abs(lam - 1j * h.omega)))
    phi = V[:, k] * np.exp(-1j * np.angle(V[0, k]))          # q1 real at t = 0
    T = 2 * math.pi / lam[k].imag
    for factor, sign in ((1 - 1e-4, 1.0), (1 + 1e-4, -1.0)):
        x0 = np.real(phi) * factor * a_L[0] / abs(phi[0])
        _, low = ref.flow(x0, T, dense=True)
        assert sign * low > 0
        assert abs(low) < 2e-4 * b.N0                          # measured: 1.0e-4 N0
    # and on the computed branch: the last cycle without and the first with lift-off
    # bracket it (q1 amplitudes)
    br = lc.branches[0]
    lifted = np.any(br.lift_off, axis=1)
    first = int(np.argmax(lifted))
    assert first > 0 and not lifted[first - 1]
    assert br.amplitude[first - 1, 0] < a_L[0] < br.amplitude[first, 0]
    np.testing.assert_allclose(br.amplitude[~lifted] / br.amplitude[~lifted][:, :1],
                               np.broadcast_to(a_L / a_L[0], br.amplitude[~lifted].shape),
                               rtol=1e-6)          # the mode shape below lift-off


def test_hopf_kind_from_the_branch_beyond_lift_off(branch):
    nl, lc = branch
    h = lc.hopf[0]
    br = lc.branches[0]
    lifted = np.any(br.lift_off, axis=1)
    # the linear stretch: every cycle without lift-off at the crossing speed
    assert np.max(np.abs(br.speed[~lifted] - h.speed)) < 1e-8 * h.speed
    # the kind the model gives (first harmonic of the lift-off force) against the
    # direction of the collocated branch: the cycles with lift-off lie below the crossing
    assert h.kind == "subcritical" and math.isnan(h.lyapunov_coefficient)
    assert np.all(br.speed[lifted] < h.speed)
    assert not np.any(br.stable[lifted])
    # describing function, written here: the speed at which the averaged growth of the
    # critical mode at amplitude a is zero, s(a) = s_c - Re<p, g1(a)> / (a' Re dlambda/ds),
    # against the branch's cycles just beyond lift-off (first order in the lift-off force)
    ref = Reference(PAPER, h.speed)
    theta = np.linspace(0, 2 * math.pi, 20000, endpoint=False)
    a_L = nl.lift_off_amplitude(h)[0]
    window = lifted & (br.amplitude[:, 0] > 1.1 * a_L) & (br.amplitude[:, 0] < 1.8 * a_L)
    assert window.sum() >= 8
    for i in np.flatnonzero(window):
        a = br.amplitude[i, 0]
        c = a / abs(h.eigenvector[0])
        x = np.real(c * h.eigenvector[:, None] * np.exp(1j * theta))
        g = np.stack([ref.rhs(0, xi) for xi in x.T], axis=1) - np.vstack(
            [x[2:], -ref.Minv @ (ref.C @ x[2:] + ref.K @ x[:2])])
        g1 = 2 * np.mean(g * np.exp(-1j * theta), axis=1)
        s_df = h.speed - np.real(np.vdot(h.adjoint, g1)) / c / h.growth_slope
        # measured: up to 3.9e-2 of the shift, scattered from point to point (the
        # collocation's error at the kinks; the averaged curve is smooth); 11 % at 1.03 a_L,
        # where the lift-off window is shorter than a mesh interval
        assert br.speed[i] - h.speed == pytest.approx(s_df - h.speed, rel=0.05), a / a_L


# ---- 3. cycles with lift-off: collocation against shooting through the switches ---------------

def test_lift_off_cycle_against_shooting_and_mesh_refinement():
    nl = LiftOffBrake(PAPER)
    # measured at q1 ~ 2.46 a_L: speed error at matched amplitude 8.5e-3 rad/s with 40
    # intervals, 3.9e-4 with 80, 2.3e-4 with 160, 4.4e-5 with 320 (the shift from the
    # crossing is 0.61 rad/s); period 1e-7 .. 2e-10; amplitude 6e-6 .. 5e-7
    bounds = {40: 1e-2, 160: 3e-4}
    for m, bound in bounds.items():
        lc = brakectl.limit_cycles(nl, (1.0, 20.0), points=12, intervals=m, max_step=0.04)
        br = lc.branches[0]
        i = len(br) - 1                       # well beyond lift-off (q1 ~ 2.46 a_L)
        s, T, amp, X = br.speed[i], br.period[i], br.amplitude[i], br.orbits[i]
        assert np.all(br.lift_off[i])
        k = int(np.argmax(X[0]))              # start near the maximum of q1
        x0, T_ref, s_ref = shoot(PAPER, X[:, k], T, s)
        ref = Reference(PAPER, s_ref)
        # shooting converged (measured 3e-9 .. 6e-12 of the state)
        assert np.max(np.abs(ref.flow(x0, T_ref) - x0)) < 1e-8 * np.abs(x0).max()
        sol = solve_ivp(ref.rhs, (0, T_ref), x0, method="DOP853", rtol=1e-12, atol=1e-16,
                        t_eval=np.linspace(0, T_ref, 4001))
        a_ref = (sol.y[0].max() - sol.y[0].min()) / 2
        assert abs(s - s_ref) < bound
        assert T == pytest.approx(T_ref, rel=3e-7)
        assert amp[0] == pytest.approx(a_ref, rel=1e-5)
        assert s_ref < lc.hopf[0].speed - 0.5     # the subcritical branch, independently
        if m == 160:
            # Floquet: the exact piecewise monodromy along the shot cycle (trivial multiplier
            # 1 to 1e-9, the amplitude's 1 + 1.3e-4: unstable) against the branch's
            mu = np.linalg.eigvals(ref.monodromy(x0, T_ref))
            trivial = int(np.argmin(np.abs(mu - 1)))
            assert abs(mu[trivial] - 1) < 1e-8
            rest = np.delete(mu, trivial)
            exponent = float(np.max(np.log(np.abs(rest)))) / T_ref
            # measured: 0.228 1/s (shot cycle) against 0.244 (collocated cycle, 160 intervals)
            assert exponent > 0.1 and not br.stable[i]
            assert br.max_floquet_exponent[i] == pytest.approx(exponent, rel=0.1)


# ---- results and CLI ------------------------------------------------------------------------

def test_json_csv_and_cli(branch, capsys, tmp_path):
    _, lc = branch
    d = json.loads(json.dumps(lc.to_dict(), allow_nan=False))
    assert d["hopf"][0]["lyapunov_coefficient"] is None
    assert d["hopf"][0]["kind"] == "subcritical"
    assert len(d["branches"][0]["points"][-1]["lift_off"]) == 4
    assert "persists down to" in lc.summary
    path = tmp_path / "cycles.csv"
    lc.to_csv(path)
    rows = path.read_text().splitlines()
    assert rows[0].endswith("lift_off_P1,lift_off_P2,lift_off_P3,lift_off_P4")
    assert len(rows) == 1 + len(lc.branches[0])
    assert main(["limit-cycles", "--range", "5:8", "--points", "12", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["hopf"][0]["speed"] == pytest.approx(6.658, abs=5e-4)  # the paper reference


def test_plot_amplitude_axis_is_in_rad(branch):
    # the brake's DOFs are disc tilts, angles (docs/model.md); review of issue 21, #2: the
    # amplitude axis had no unit
    import matplotlib.pyplot as plt

    _, lc = branch
    assert lc.plot(dof="q1").get_ylabel() == "amplitude of q1 (rad, half peak-to-peak)"
    plt.close("all")


def test_coupled_model_uses_the_same_contact_law():
    from brakectl.dynamics.coupled_data import model_data
    from brakectl.dynamics.simulation import coupled_rhs

    cm = brakectl.coupled_matrices(PAPER)
    speed = 6.0
    ref = Reference(PAPER, speed)
    rhs = coupled_rhs()
    # tilt states with pad A lifted off, then pad B, then both in contact; drivetrain at
    # rest (q3' = 0: the disc speed is the nominal one, the brake rows are the 2-DOF brake's)
    for tilt in ([6e-3, 1e-3, 3.0, 0.0], [-6e-3, 2e-3, -5.0, 1.0], [1e-3, -1e-3, 0.5, 0.2]):
        x = np.zeros(16)
        x[[5, 6, 13, 14]] = tilt
        xd = np.asarray(rhs(x, model_data(cm, speed), 1.6e8)).ravel()
        expected = ref.rhs(0.0, np.asarray(tilt))[2:]
        np.testing.assert_allclose(xd[[13, 14]], expected, rtol=1e-12,
                                   atol=1e-12 * np.abs(expected).max())


def test_below_the_critical_speed_a_disturbance_larger_than_the_cycle_grows():
    # the engineer's claim of the subcritical branch, by a different integrator (CVODES on
    # the model's rhs, brakectl.simulate) than the collocation: at 6.05 rad/s, 9 % below
    # the critical speed, a start at 0.8 times the unstable cycle decays and at 1.25 times
    # grows (measured over 0.4 s: q1 amplitude 7.54e-3 -> 7.35e-3, 11.79e-3 -> 12.00e-3)
    nl = LiftOffBrake(PAPER)
    lc = brakectl.limit_cycles(nl, (1.0, 20.0), points=12, intervals=160, max_step=0.04)
    br = lc.branches[0]
    s, X, T = br.speed[-1], br.orbits[-1], br.period[-1]
    assert s < 0.92 * lc.hopf[0].speed
    n = int(40000 * T) + 2
    for factor, grows in ((0.8, False), (1.25, True)):
        q = brakectl.simulate(nl, s, 0.4, x0=factor * X[:, 0], sample_rate=40000).states[0]
        first, last = np.ptp(q[:n]) / 2, np.ptp(q[-n:]) / 2
        assert (last > 1.01 * first) if grows else (last < 0.99 * first)
