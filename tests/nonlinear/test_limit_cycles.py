"""Limit cycles of a 2-DOF model file with cubic springs, against independent references.

The model (tests/cubic_model.py) has a closed-form critical speed (10 rad/s, 100 Hz) and is
written out there a second time as a numpy right-hand side. References:

- the first Lyapunov coefficient from Kuznetsov's formula (Elements of Applied Bifurcation
  Theory, eq. 3.20) evaluated with finite differences of that numpy right-hand side, the
  eigenvectors of its closed-form Jacobian from scipy and ``dlambda/ds`` from the closed-form
  characteristic equation (nothing of brakectl);
- the normal form's amplitude law ``a_k^2 = 4 |q_k|^2 (-Re dlambda/ds)(s - s_c) / (w l1)``
  with that coefficient;
- one-harmonic balance (scipy ``fsolve`` on the first-harmonic equations, the cubic's first
  harmonic ``(3/4) |D|^2 D`` in closed form) for amplitude, period and the fold;
- long ``solve_ivp`` (DOP853) integrations of the numpy right-hand side started near a
  computed stable cycle, converging to it.
"""

from __future__ import annotations

import json
import math

import cubic_model as cm
import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, fsolve, minimize_scalar

import brakectl
from brakectl.cli import main

HARDENING = [(0, None, 1e12)]
SOFTENING = [(0, None, -1e12)]
MIXED = [(0, 1, 1e12), (1, None, 5e11)]


@pytest.fixture
def model_file(tmp_path):
    def make(springs, **kw):
        return cm.write_model(tmp_path, springs, **kw)
    return make


# ---- the independent first Lyapunov coefficient ---------------------------------------------

def _jacobian(s):
    """Closed-form Jacobian of ``F`` at ``x = 0``."""
    return np.block([[np.zeros((2, 2)), np.eye(2)], [-cm.K, -cm.damping(s) * np.eye(2)]])


def _trilinear(F, a, b, c, h=1.0):
    """``d^3 F(t1 a + t2 b + t3 c) / dt1 dt2 dt3`` at 0 by the 8-point central difference
    (exact for a cubic ``F``: the linear part cancels, every cubic monomial is resolved)."""
    out = 0.0
    for sa in (1, -1):
        for sb in (1, -1):
            for sc in (1, -1):
                out = out + sa * sb * sc * F(0.0, h * (sa * a + sb * b + sc * c))
    return out / (8 * h**3)


def reference_hopf(springs, s=cm.S_C):
    """``(l1, q, Re dlambda/ds)``: Kuznetsov 3.20 with ``B = 0`` (cubic forces), ``|q| = 1``,
    ``p^H q = 1``; ``C(q, q, qb) = C(a,a,a) + C(a,b,b) + i (C(a,a,b) + C(b,b,b))`` for ``q = a +
    i b`` (symmetric trilinear form)."""
    A = _jacobian(s)
    lam, VL, VR = scipy.linalg.eig(A, left=True)
    k = int(np.argmin(np.abs(lam - 1j * cm.W)))
    q = VR[:, k] / np.linalg.norm(VR[:, k])
    p = VL[:, k]                      # left: p^H A = lam p^H, i.e. A^H p = conj(lam) p
    p = p / np.conj(np.vdot(p, q))
    F = cm.rhs(s, springs)
    a, b = q.real, q.imag

    def C(u, v, w):
        # unit steps: |q_k| ~ 1/W, so the cubic force outweighs the linear part's rounding
        return _trilinear(lambda t, x: F(t, x) - A @ x, u, v, w, h=1.0)

    g = np.vdot(p, C(a, a, a) + C(a, b, b) + 1j * (C(a, a, b) + C(b, b, b)))
    l1 = float(np.real(g)) / (2 * cm.W)
    # lambda^2 + c lambda + kappa = 0, kappa fixed: dlambda/dc = -lambda / (2 lambda + c)
    lam0 = 1j * cm.W
    dc_ds = -cm.E / s**2
    slope = float(np.real(-lam0 / (2 * lam0 + cm.damping(s)) * dc_ds))
    return l1, q, slope


@pytest.mark.parametrize("springs", [HARDENING, SOFTENING, MIXED],
                         ids=["hardening", "softening", "mixed"])
def test_hopf_point_and_lyapunov_coefficient(model_file, springs):
    m = brakectl.load_model(model_file(springs))
    (h,) = brakectl.hopf_points(m, (1.0, 50.0))
    l1, q, slope = reference_hopf(springs)
    # the critical speed and frequency in closed form (tests/cubic_model.py)
    assert h.speed == pytest.approx(cm.S_C, rel=1e-10)
    assert h.frequency_hz == pytest.approx(100.0, rel=1e-10)
    # measured: 3e-11 and 1e-13 (the crossing speed is solved to about 5e-14)
    assert h.growth_slope == pytest.approx(slope, rel=1e-9)
    assert h.lyapunov_coefficient == pytest.approx(l1, rel=1e-10)
    assert h.kind == ("supercritical" if l1 < 0 else "subcritical")


def test_softening_is_subcritical_hardening_supercritical(model_file):
    # the sign of a grounded cubic spring flips l1 (it enters linearly)
    hard = brakectl.hopf_points(brakectl.load_model(model_file(HARDENING)), (1.0, 50.0))[0]
    soft = brakectl.hopf_points(brakectl.load_model(model_file(SOFTENING)), (1.0, 50.0))[0]
    assert (hard.kind, soft.kind) == ("supercritical", "subcritical")
    assert soft.lyapunov_coefficient == pytest.approx(-hard.lyapunov_coefficient, rel=1e-12)


@pytest.mark.parametrize("springs", [HARDENING, SOFTENING], ids=["super", "sub"])
def test_amplitude_law_near_hopf_matches_normal_form(model_file, springs):
    m = brakectl.load_model(model_file(springs))
    lc = brakectl.limit_cycles(m, (9.0, 11.0), points=6, step=0.01, max_step=0.01)
    b = lc.branches[0]
    l1, q, slope = reference_hopf(springs)
    ds = b.speed - cm.S_C
    assert np.all(np.sign(ds) == -np.sign(l1))          # cycles on the side the kind says
    for k in range(2):
        predicted = 4 * abs(q[k]) ** 2 * (-slope) / (cm.W * l1)
        # a^2 = c1 ds + c2 ds^2 + ...: c1 from a quadratic fit through the first points
        c1 = np.polyfit(ds, b.amplitude[:, k] ** 2, 2)[1]
        assert c1 == pytest.approx(predicted, rel=1.5e-5)   # measured 8e-6


# ---- one-harmonic balance -------------------------------------------------------------------

def _hb_residual(X, w, s, springs):
    """First-harmonic balance of ``x = Re(X e^{i w t})``: ``(-w^2 + i w c + K) X + f1 = 0``,
    ``f1`` the cubic springs' first harmonic ``(3/4) k3 |D|^2 D`` on ``i`` (minus on ``j``)."""
    Z = (-w**2 + 1j * w * cm.damping(s)) * np.eye(2) + cm.K
    r = Z @ X
    for i, j, k3 in springs:
        Dd = X[i] - (X[j] if j is not None else 0.0)
        g = 0.75 * k3 * abs(Dd) ** 2 * Dd
        r[i] += g
        if j is not None:
            r[j] -= g
    return r


def harmonic_balance(s, springs, guess):
    """``(|X1|, |X2|, period)`` of the one-harmonic cycle at speed ``s`` (``X1`` real)."""
    sc = 1e-4

    def eqs(u):
        X = np.array([u[0], u[1] + 1j * u[2]]) * sc
        r = _hb_residual(X, u[3] * cm.W, s, springs) / (cm.W**2 * sc)
        return [r[0].real, r[0].imag, r[1].real, r[1].imag]

    u = fsolve(eqs, guess, xtol=1e-13, full_output=True)[0]  # judged by the residual below
    assert np.max(np.abs(eqs(u))) < 1e-10
    return abs(u[0]) * sc, abs(u[1] + 1j * u[2]) * sc, 2 * math.pi / (u[3] * cm.W), u


def _first_harmonic_guess(branch, i):
    """A start for ``fsolve``: the first Fourier coefficient of the computed orbit, turned so
    that ``X1`` is real (only a start: the balance is solved on its own)."""
    t, x = branch.orbit(i)
    X = 2 * np.fft.fft(x[:2], axis=1)[:, 1] / x.shape[1]
    X = X * np.exp(-1j * np.angle(X[0]))
    return [X[0].real / 1e-4, X[1].real / 1e-4, X[1].imag / 1e-4,
            2 * math.pi / branch.period[i] / cm.W]


@pytest.mark.parametrize("springs, amp_tol, period_tol", [(MIXED, 3e-3, 5e-6),
                                                          (HARDENING, 5e-4, 1e-7)],
                         ids=["mixed", "hardening"])
def test_cycles_match_one_harmonic_balance(model_file, springs, amp_tol, period_tol):
    m = brakectl.load_model(model_file(springs))
    b = brakectl.limit_cycles(m, (1.0, 30.0), points=40).branches[0]
    checked = 0
    for i in range(0, len(b), 3):
        h1, h2, T, _ = harmonic_balance(b.speed[i], springs, _first_harmonic_guess(b, i))
        # the one-harmonic solution leaves out the third harmonic: agreement to about its
        # share (measured: 2.3e-3 / 3e-6 mixed, 3.7e-4 / 4e-8 hardening)
        assert b.amplitude[i, 0] == pytest.approx(h1, rel=amp_tol)
        assert b.amplitude[i, 1] == pytest.approx(h2, rel=amp_tol)
        assert b.period[i] == pytest.approx(T, rel=period_tol)
        checked += 1
    assert checked >= 5


def test_subcritical_fold_matches_harmonic_balance(model_file):
    m = brakectl.load_model(model_file(SOFTENING))
    lc = brakectl.limit_cycles(m, (1.0, 50.0))
    (h,), (b,), (fold,) = lc.hopf, lc.branches, lc.folds
    assert h.kind == "subcritical"
    assert fold.speed < cm.S_C
    # unstable cycles from the Hopf point to the fold, stable beyond it (saddle-node)
    before = b.speed < cm.S_C
    i_fold = int(np.argmin(b.speed))
    assert not b.stable[:i_fold].any() and b.stable[i_fold + 1:].all()
    assert before[:i_fold].all()

    # the fold by harmonic balance: the least speed over the amplitude of x1
    def speed_at(a1):
        def eqs(u):
            X = np.array([a1, (u[0] + 1j * u[1]) * 1e-4])
            r = _hb_residual(X, u[2] * cm.W, u[3], SOFTENING) / (cm.W**2 * 1e-4)
            return [r[0].real, r[0].imag, r[1].real, r[1].imag]
        g = [fold.amplitude["x2"] / 1e-4, 0.0, 1.0, fold.speed]
        u = fsolve(eqs, g, xtol=1e-13, full_output=True)[0]
        assert np.max(np.abs(eqs(u))) < 1e-10
        return u[3]

    a_fold = fold.amplitude["x1"]
    res = minimize_scalar(speed_at, bounds=(0.7 * a_fold, 1.3 * a_fold), method="bounded",
                          options={"xatol": 1e-12})
    # measured: 1.6e-6 in speed, 2.3e-4 in amplitude (the third harmonic's share; the
    # amplitude at a fold is ill-determined by the speed, which is flat there)
    assert fold.speed == pytest.approx(res.fun, rel=5e-6)
    assert a_fold == pytest.approx(res.x, rel=1e-3)


# ---- long integrations converge to the computed cycle ---------------------------------------

def _period_and_amplitude(sol, t0, t1, k):
    """Period (upward zero crossings of DOF ``k``) and half peak-to-peak over ``[t0, t1]``,
    from the dense output, every extremum refined."""
    t = np.linspace(t0, t1, 20001)
    x = sol.sol(t)[k]
    up = np.nonzero((x[:-1] < 0) & (x[1:] >= 0))[0]
    zeros = [brentq(lambda tt: sol.sol(tt)[k], t[i], t[i + 1], xtol=1e-15) for i in up]
    period = (zeros[-1] - zeros[0]) / (len(zeros) - 1)
    last = (t >= zeros[-2]) & (t <= zeros[-1])
    tt, xx = t[last], x[last]
    ext = []
    for sign in (1, -1):
        i = int(np.argmax(sign * xx))
        r = minimize_scalar(lambda u, sign=sign: -sign * sol.sol(u)[k],
                            bounds=(tt[i - 1], tt[i + 1]),
                            method="bounded", options={"xatol": 1e-14})
        ext.append(sol.sol(r.x)[k])
    return period, (ext[0] - ext[1]) / 2


def test_solve_ivp_converges_to_the_computed_cycle(model_file):
    m = brakectl.load_model(model_file(HARDENING))
    lc = brakectl.limit_cycles(m, (1.0, 20.0))
    b = lc.branches[0]
    i = int(np.argmin(b.max_floquet_exponent))          # the most strongly attracting cycle
    assert b.stable[i] and b.max_floquet_exponent[i] < -3
    t, x = b.orbit(i)
    x0 = x[:, 0] * (1 + 1e-4)                            # near the cycle, not on it
    s = float(b.speed[i])
    duration = 12.0 / -b.max_floquet_exponent[i]          # perturbation decays by e^-12
    sol = solve_ivp(cm.rhs(s, HARDENING), (0, duration), x0, method="DOP853", rtol=1e-12,
                    atol=1e-18, dense_output=True)
    for k in range(2):
        T, amp = _period_and_amplitude(sol, duration - 10 * b.period[i], duration, k)
        # the issue asks for 1e-6; measured 2e-11 (period) and 5e-10 (amplitude: what is
        # left of the start's 1e-4 after e^-12)
        assert T == pytest.approx(b.period[i], rel=1e-10)
        assert amp == pytest.approx(b.amplitude[i, k], rel=2e-9)


def test_simulate_model_file_converges_to_stable_cycle(model_file):
    # brakectl.simulate of a nonlinear model file (cvodes) against the computed cycle
    m = brakectl.load_model(model_file(HARDENING))
    b = brakectl.limit_cycles(m, (1.0, 20.0)).branches[0]
    i = int(np.argmin(b.max_floquet_exponent))
    t, x = b.orbit(i)
    res = brakectl.simulate(m, float(b.speed[i]), 12.0 / -b.max_floquet_exponent[i],
                            x0=x[:, 0] * 1.05, sample_rate=2e5)
    tail = res.time >= res.time[-1] - 3 * b.period[i]
    for k, dof in enumerate(("x1", "x2")):
        y = res.state(dof)[tail]
        # sampled peaks: 2e5 Hz on a 100 Hz cycle resolves a peak to (pi/2000)^2/2 ~ 1e-6 at
        # worst (measured 2e-7)
        assert (y.max() - y.min()) / 2 == pytest.approx(b.amplitude[i, k], rel=1e-6)


@pytest.mark.parametrize("k3, speed, x0", [(1e3, 15.0, [0.05, 0.0]),
                                          (-1e3, 12.0, [0.02, 0.0, 0.0, 0.1])],
                         ids=["hard", "soft"])
def test_simulate_model_file_accuracy_over_thirty_periods(tmp_path, k3, speed, x0):
    # review of issue 21, #5: with cvodes at rtol 1e-10 the response drifted 1e-9 after 1 s
    # and 1e-7 after 20 s from a DOP853 reference; rtol is now 1e-12 (1.5-1.7 times the
    # cost) and docs/nonlinear.md states the accuracy measured here. The model: the 2-DOF
    # follower-force model (_near_fold_model) with the cubic spring k3 on u, 1.6 Hz, 20 s;
    # the reference: solve_ivp DOP853 at rtol 1e-13 of a numpy rhs written here
    path = _near_fold_model(tmp_path)
    path.write_text(path.read_text().replace("k3 = -1e3", f"k3 = {k3!r}"))
    model = brakectl.load_model(path)
    M, C = np.diag([1.0, 1.5]), np.diag([0.5, 0.8])
    K = np.array([[100.0, 10.0 + speed], [10.0 - speed, 150.0]])

    def rhs(t, x):
        q, v = x[:2], x[2:]
        return np.concatenate([v, -np.linalg.solve(M, C @ v + K @ q
                                                   + np.array([k3 * q[0]**3, 0.0]))])

    res = brakectl.simulate(model, speed, 20.0, x0=x0, sample_rate=200)
    start = np.concatenate([x0, np.zeros(4 - len(x0))])
    ref = solve_ivp(rhs, (0, 20.0), start, method="DOP853", rtol=1e-13, atol=1e-16,
                    t_eval=res.time).y
    err = np.abs(res.states[:2] - ref[:2]).max(axis=0) / np.abs(ref[:2]).max()
    # measured: 3.4e-11 (hard) and 1.4e-10 (soft) up to 1 s, 2.2e-9 (both) over 20 s; at
    # the old rtol 1e-10: 3e-9 and 1e-7
    assert err[res.time <= 1.0].max() < 2e-10
    assert err.max() < 4e-9


def test_simulate_linear_model_file_against_matrix_exponential(tmp_path):
    # a linear family: x(t) = expm(A t) x0 (scipy), independent of the integrator
    fam = brakectl.SpeedFamily.from_terms({"M": np.eye(2), "C0": cm.C0 * np.eye(2),
                                           "C1": cm.E * np.eye(2), "K0": cm.K})
    x0 = np.array([1e-5, 0.0, 0.0, 0.0])
    res = brakectl.simulate(fam, 12.0, 0.05, x0=x0, sample_rate=1000)
    ref = scipy.linalg.expm(_jacobian(12.0) * 0.05) @ x0
    # cvodes at rtol 1e-12 over five periods: measured 1.6e-10 of each kind of state (at
    # rtol 1e-10 it was about 1e-8)
    for part in (slice(0, 2), slice(2, 4)):
        got, want = res.states[part, -1], ref[part]
        assert np.abs(got - want).max() < 3e-10 * np.abs(want).max()


# ---- result, CLI, refusals -------------------------------------------------------------------

def test_result_json_shape_and_csv(model_file, tmp_path):
    m = brakectl.load_model(model_file(SOFTENING))
    lc = brakectl.limit_cycles(m, (1.0, 50.0), points=30)
    d = json.loads(json.dumps(lc.to_dict()))
    assert set(d["hopf"][0]) == {"speed", "frequency_hz", "lyapunov_coefficient", "kind"}
    pt = d["branches"][0]["points"][0]
    assert set(pt) == {"speed", "period", "amplitude", "stable", "max_floquet_exponent"}
    assert set(pt["amplitude"]) == {"x1", "x2"}
    assert set(d["folds"][0]) == {"speed", "amplitude"}
    # half peak-to-peak of the stored orbit over one period (an independent reading)
    t, x = lc.branches[0].orbit(3)
    assert pt["amplitude"]["x1"] == pytest.approx(
        lc.branches[0].amplitude[0, 0], rel=1e-15)
    assert (x[0].max() - x[0].min()) / 2 == pytest.approx(lc.branches[0].amplitude[3, 0],
                                                          rel=1e-3)
    lc.to_csv(tmp_path / "c.csv")
    rows = (tmp_path / "c.csv").read_text().splitlines()
    assert len(rows) == 1 + len(lc.branches[0])
    assert "persists down to" in lc.summary


def test_cli_limit_cycles_json_and_plot(model_file, tmp_path, capsys):
    path = model_file(SOFTENING)
    assert main(["limit-cycles", "--model", str(path), "--range", "1:50", "--points", "30",
                 "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["hopf"][0]["kind"] == "subcritical"
    assert d["folds"][0]["speed"] < cm.S_C
    png = tmp_path / "cycles.png"
    assert main(["limit-cycles", "--model", str(path), "--range", "1:50", "--points", "30",
                 "--plot", str(png)]) == 0
    assert png.stat().st_size > 1000


@pytest.mark.parametrize("argv, text", [
    (["limit-cycles", "--model", "disk_brake100", "--range", "1:50"], "linear model"),
], ids=["linear-file"])
def test_cli_refusals(argv, text, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert text in err and len(err.strip().splitlines()) == 1


# ---- a 4-DOF model with a full mass matrix, two Hopf points ---------------------------------

FOUR_DOF_SPRINGS = [(0, 3, 1e12), (1, None, -5e11), (2, None, 2e12)]
"""The springs of the 4-DOF test's model file (x1-y2, y1 to ground, DOF 2 by index)."""


def test_four_dof_mixed_model_two_branches(tmp_path):
    import two_mode_model as tm

    path = tm.write_model(tmp_path)           # two 2-DOF blocks behind a congruence
    path.write_text(path.read_text() + '[nonlinear]\ncubic = [{ between = ["x1", "y2"], '
                    'k3 = 1e12 }, { between = ["y1"], k3 = -5e11 }, { between = [2], '
                    'k3 = 2e12 }]\n')
    model = brakectl.load_model(path)
    lc = brakectl.limit_cycles(model, (1.0, 200.0), points=20)
    # Hopf points at the closed-form crossings of the blocks (tests/two_mode_model.py)
    ref = tm.closed_form(0.4)
    assert [h.speed for h in lc.hopf] == pytest.approx([ref["A"][0], ref["B"][0]], rel=1e-10)
    mats = tm.matrices(True)
    M = mats["M"]
    C1 = mats["C1"] + 0.4 * mats["C1R"]
    K0 = mats["K0"] + 0.4 * mats["KR"]
    Minv = np.linalg.inv(M)

    def rhs(s):
        C = mats["C0"] + C1 / s

        def F(t, x):
            q, v = x[:4], x[4:]
            f = np.zeros(4)
            for i, j, k3 in FOUR_DOF_SPRINGS:
                dd = q[i] - (q[j] if j is not None else 0.0)
                f[i] += k3 * dd**3
                if j is not None:
                    f[j] -= k3 * dd**3
            return np.concatenate([v, -Minv @ (C @ v + K0 @ q + f)])

        return F

    for b in lc.branches:
        for i in (0, len(b) // 2, len(b) - 1):
            t, x = b.orbit(i)
            sol = solve_ivp(rhs(b.speed[i]), (0, b.period[i]), x[:, 0], method="DOP853",
                            rtol=1e-12, atol=1e-18)
            # one period of an independent integration returns to the start
            for part in (slice(0, 4), slice(4, 8)):
                scale = np.abs(x[part]).max()
                assert np.abs(sol.y[part, -1] - x[part, 0]).max() < 2e-12 * scale  # 7e-13
    # at the second Hopf point the 592 Hz mode of the equilibrium is already unstable: the
    # small cycle inherits its growth rate as its largest Floquet exponent (the equilibrium's
    # poles from numpy; the cycle's amplitude shifts it by O(a^2), i.e. O(s - s_c): a cycle
    # 2e-4 rad/s from the Hopf point)
    assert not lc.branches[1].stable[0] and lc.branches[0].stable[0]
    (b,) = brakectl.limit_cycles(model, (6.1, 6.3), points=3).branches
    poles = brakectl.as_family(model).poles(b.speed[0])
    other = poles[np.abs(np.abs(poles.imag) / (2 * math.pi) - 592.0) < 20]
    assert b.max_floquet_exponent[0] == pytest.approx(other.real.max(), rel=4e-4)  # 2e-4


@pytest.mark.parametrize("kwargs, message", [
    ({"points": 1}, "points must be an integer >= 2"),
    ({"intervals": 2}, "intervals must be an integer >= 4"),
    ({"step": -0.1}, "step must be a positive number"),
    ({"max_step": float("nan")}, "max_step must be a positive number"),
], ids=["points", "intervals", "step", "max_step"])
def test_bad_arguments_are_one_line_errors(model_file, kwargs, message):
    m = brakectl.load_model(model_file(HARDENING))
    with pytest.raises(ValueError, match=message):
        brakectl.limit_cycles(m, (1.0, 50.0), **kwargs)


def test_linear_models_and_params_are_refused():
    with pytest.raises(ValueError, match="a linear model has no limit cycles"):
        brakectl.limit_cycles(brakectl.load_model("disk_brake100"), (1.0, 50.0))
    with pytest.raises(ValueError, match="cannot analyse a dict"):
        brakectl.limit_cycles({}, (1.0, 50.0))
    with pytest.raises(ValueError, match="hopf_points: a linear model"):
        brakectl.hopf_points(brakectl.load_model("disk_brake100"), (1.0, 50.0))
    with pytest.raises(ValueError, match="x0 is for a model file"):
        brakectl.simulate(brakectl.preset("paper"), 10.0, 0.01, x0=[0.0])
    fam = brakectl.SpeedFamily.from_terms({"M": np.eye(2), "K0": cm.K})
    with pytest.raises(ValueError, match="needs x0"):
        brakectl.simulate(fam, 10.0, 0.01)
    with pytest.raises(ValueError, match="x0 must hold 2 DOFs or 4"):
        brakectl.simulate(fam, 10.0, 0.01, x0=[1.0, 2.0, 3.0])


def test_no_hopf_point_in_range(model_file):
    # the closed-form crossing is at 10 rad/s: none in 1..9
    lc = brakectl.limit_cycles(brakectl.load_model(model_file(HARDENING)), (1.0, 9.0))
    assert (lc.hopf, lc.branches, lc.folds) == ((), (), ())
    assert lc.summary.startswith("no Hopf point")


def test_plot_draws_stable_solid_unstable_dashed(model_file):
    import matplotlib.pyplot as plt

    lc = brakectl.limit_cycles(brakectl.load_model(model_file(SOFTENING)), (1.0, 50.0))
    ax = lc.plot(dof="x1")
    # a model file does not name its DOFs' unit (review of issue 21, #2: the axis had none)
    assert ax.get_ylabel() == "amplitude of x1 (model units, half peak-to-peak)"
    styles = {ln.get_label(): ln.get_linestyle() for ln in ax.get_lines()}
    assert styles["stable cycles"] == "-" and styles["unstable cycles"] == "--"
    marks = {ln.get_label(): (ln.get_xdata()[0], ln.get_ydata()[0]) for ln in ax.get_lines()}
    assert marks["Hopf point"] == (lc.hopf[0].speed, 0.0)
    assert marks["fold"] == (lc.folds[0].speed, lc.folds[0].amplitude["x1"])
    with pytest.raises(ValueError, match="unknown DOF 'x7'"):
        lc.plot(dof="x7")
    plt.close("all")


def test_nonsmooth_contract_path_gives_the_same_cycles(model_file):
    # the contract's path for a nonsmooth model (no l1: the model names the kind and the first
    # amplitude), exercised with the cubic model dressed as one: same F, so the same cycles
    from dataclasses import dataclass

    from brakectl.models.cubic import NonlinearFamily

    @dataclass(frozen=True, eq=False)
    class Dressed(NonlinearFamily):
        smooth = False

        def hopf_kind(self, crossing):
            return "supercritical"

        def start_amplitude(self, hopf):
            return 1e-3

    m = brakectl.load_model(model_file(HARDENING))
    rough = brakectl.limit_cycles(Dressed(m.family, m.springs), (1.0, 20.0))
    (h,) = rough.hopf
    assert math.isnan(h.lyapunov_coefficient) and h.kind == "supercritical"
    assert json.loads(json.dumps(rough.to_dict(), allow_nan=False))["hopf"][0][
        "lyapunov_coefficient"] is None
    b = rough.branches[0]
    assert len(b) > 5
    for i in range(0, len(b), 2):
        # a cycle of the model: one-harmonic balance at its speed (as for the smooth path)
        h1, h2, T, _ = harmonic_balance(b.speed[i], HARDENING, _first_harmonic_guess(b, i))
        assert b.amplitude[i] == pytest.approx([h1, h2], rel=5e-4)
        assert b.period[i] == pytest.approx(T, rel=1e-7)


def test_branch_stays_inside_the_range(model_file):
    # the Hopf point (10 rad/s) a hair inside the range's lower end, subcritical: the cycles
    # lie below it, so the branch has no room; every cycle found lies in the range
    m = brakectl.load_model(model_file(SOFTENING))
    lc = brakectl.limit_cycles(m, (9.9999, 50.0), points=10)
    b = lc.branches[0]
    assert np.all((b.speed >= 9.9999) & (b.speed <= 50.0))


@pytest.mark.parametrize("springs, speed_range, end", [
    (HARDENING, (1.0, 20.0), 20.0),      # supercritical: the branch leaves at the upper end
    (SOFTENING, (9.7, 50.0), 9.7),       # subcritical, the lower end between the fold (9.34
], ids=["upper-end", "lower-end"])       # rad/s by harmonic balance) and the Hopf point
def test_branch_reaches_the_end_of_the_range(model_file, springs, speed_range, end):
    # review of issue 21, #1: the step that overshot the end was thrown away, so a branch
    # stopped up to 8 % of the range short of it while saying "speed range"
    b = brakectl.limit_cycles(brakectl.load_model(model_file(springs)), speed_range
                              ).branches[0]
    assert b.end == "speed range"
    assert b.speed[-1] == end
    assert np.all((b.speed >= speed_range[0]) & (b.speed <= speed_range[1]))
    # the last cycle is a cycle of the model at exactly that speed: one period of an
    # independent integration (the numpy rhs of tests/cubic_model.py) returns to its start
    t, x = b.orbit(len(b) - 1)
    assert np.abs(x[0]).max() > 1e-6                      # a cycle, not the equilibrium
    sol = solve_ivp(cm.rhs(end, springs), (0, b.period[-1]), x[:, 0], method="DOP853",
                    rtol=1e-12, atol=1e-18)
    for part in (slice(0, 2), slice(2, 4)):
        scale = np.abs(x[part]).max()
        assert np.abs(sol.y[part, -1] - x[part, 0]).max() < 2e-12 * scale  # measured 7e-13


QUADRATIC = 3e8
"""``k2`` (N/m^2) of a quadratic spring ``k2 q1^2`` on ``x1``, added to the hardening model."""


def test_amplitude_of_an_asymmetric_cycle_is_half_peak_to_peak(model_file):
    # review of issue 21, planted bug P3: amplitude = max|x| instead of half the peak-to-peak
    # passed, as every cycle of the other tests is symmetric (x -> -x: odd forces). The brake
    # with pad lift-off does not help: its contact law is odd as well (pad B mirrors pad A),
    # so its cycles are symmetric too (max + min of q1 is 1e-16 of the range). A quadratic
    # spring, through the nonlinear model contract (the [nonlinear] table has none), shifts
    # the cycle's mean: max|x1| is 2.6 % above the half peak-to-peak at 20 rad/s.
    from dataclasses import dataclass

    import casadi as ca

    from brakectl.models.cubic import NonlinearFamily

    @dataclass(frozen=True, eq=False)
    class WithQuadratic(NonlinearFamily):
        def force(self, q, v, speed):
            return super().force(q, v, speed) + ca.vertcat(QUADRATIC * q[0]**2, 0 * q[0])

    m = brakectl.load_model(model_file(HARDENING))
    b = brakectl.limit_cycles(WithQuadratic(m.family, m.springs), (1.0, 20.0)).branches[0]

    def rhs(s):
        # the numpy rhs of tests/cubic_model.py plus the quadratic spring (nothing of brakectl)
        F = cm.rhs(s, HARDENING)

        def G(t, x):
            r = F(t, x)
            r[2] -= QUADRATIC * x[0]**2
            return r

        return G

    checked = 0
    for i in (len(b) // 2, len(b) - 1):
        t, x = b.orbit(i)
        T = b.period[i]
        sol = solve_ivp(rhs(b.speed[i]), (0, T), x[:, 0], method="DOP853", rtol=1e-12,
                        atol=1e-18, dense_output=True)
        grid = np.linspace(0, T, 4001)
        for k in range(2):
            q = sol.sol(grid)[k]
            ext = []
            for sign in (1, -1):      # each extremum refined on the dense output
                j = int(np.argmax(sign * q))
                r = minimize_scalar(lambda u, k=k, sign=sign, sol=sol: -sign * sol.sol(u)[k],
                                    bounds=(grid[max(j - 1, 0)], grid[min(j + 1, 4000)]),
                                    method="bounded", options={"xatol": 1e-14})
                ext.append(float(sol.sol(r.x)[k]))
            half = (ext[0] - ext[1]) / 2
            # measured 1.3e-10 (the collocation's error; sampled peaks would add 1e-7)
            assert b.amplitude[i, k] == pytest.approx(half, rel=5e-10)
            if k == 0:
                # the definitions differ here by far more than the tolerance (measured 1.3 %
                # and 2.7 %; with max|x| as the amplitude this test fails)
                assert max(abs(ext[0]), abs(ext[1])) > 1.01 * half
            checked += 1
    assert checked == 4


def _near_fold_model(folder):
    """A 2-DOF follower-force model (the review of issue 21's): ``M = diag(1, 1.5)``, ``C0 =
    diag(0.5, 0.8)``, ``K(s) = [[k1, kc + s], [kc - s, k2]]`` with ``k1, k2, kc = 100, 150,
    10``, a softening cubic spring ``k3 = -1e3`` on ``u``: its fold lies 0.01 % below the
    Hopf point."""
    np.save(folder / "M.npy", np.diag([1.0, 1.5]))
    np.save(folder / "C0.npy", np.diag([0.5, 0.8]))
    np.save(folder / "K0.npy", np.array([[100.0, 10.0], [10.0, 150.0]]))
    np.save(folder / "K1.npy", np.array([[0.0, 1.0], [-1.0, 0.0]]))
    path = folder / "near_fold.toml"
    path.write_text('dofs = ["u", "w"]\n[matrices]\nM = "M.npy"\nC0 = "C0.npy"\n'
                    'K0 = "K0.npy"\nK1 = "K1.npy"\n[nonlinear]\n'
                    'cubic = [{ between = ["u"], k3 = -1e3 }]\n')
    return path


def _hurwitz_speed(k1, m=(1.0, 1.5), c=(0.5, 0.8), k2=150.0, kc=10.0):
    """Critical speed of ``det(l^2 M + l C + K(s))`` with the stiffness ``k1`` on ``u``:
    ``a0 = k1 k2 - kc^2 + s^2`` is the only speed-dependent coefficient, and the Hurwitz
    boundary ``a1 a2 a3 - a0 a3^2 - a1^2 a4 = 0`` gives ``s^2`` in closed form."""
    a4, a3 = m[0] * m[1], m[0] * c[1] + m[1] * c[0]
    a2 = m[0] * k2 + m[1] * k1 + c[0] * c[1]
    a1 = c[0] * k2 + c[1] * k1
    return math.sqrt((a1 * a2 * a3 - a1**2 * a4) / a3**2 - (k1 * k2 - kc**2))


def test_summary_separates_a_fold_close_to_the_critical_speed(tmp_path):
    # review of issue 21, #3: "persists down to 11.83 rad/s, 0.0102 % below the certified
    # critical speed 11.83 rad/s" -- both speeds printed alike
    import re

    lc = brakectl.limit_cycles(brakectl.load_model(_near_fold_model(tmp_path)), (5.0, 20.0))
    low, crit = re.search(r"persists down to ([\d.]+) rad/s, .* critical speed ([\d.]+) "
                          r"rad/s", lc.summary).groups()
    assert low != crit
    assert len(low.replace(".", "").lstrip("0")) >= 4
    # references: the Hurwitz critical speed sqrt(140) (closed form), and the fold by
    # one-harmonic balance in closed form (u = A cos wt: the spring adds (3/4) k3 A^2 to k1,
    # the fold is the least critical speed over A; 11.8309575 rad/s); the printed digits
    # are the references rounded to them
    decimals = len(low.split(".")[1])
    assert _hurwitz_speed(100.0) == pytest.approx(math.sqrt(140.0), rel=1e-14)
    fold = minimize_scalar(lambda k1: _hurwitz_speed(k1), bounds=(50.0, 100.0),
                           method="bounded", options={"xatol": 1e-12}).fun
    assert float(crit) == round(math.sqrt(140.0), decimals)
    assert float(low) == round(fold, decimals)


def _monodromy(s, springs, x0, T):
    """Monodromy of the numpy rhs along the cycle from ``x0``: the variational equations with
    a finite-difference-free Jacobian written out by hand (cubic springs: ``3 k3 d^2``)."""
    c = cm.damping(s)
    F = cm.rhs(s, springs)

    def jac(q):
        Kt = cm.K.copy()
        for i, j, k3 in springs:
            d = q[i] - (q[j] if j is not None else 0.0)
            g = 3 * k3 * d**2
            Kt[i, i] += g
            if j is not None:
                Kt[i, j] -= g
                Kt[j, i] -= g
                Kt[j, j] += g
        return np.block([[np.zeros((2, 2)), np.eye(2)], [-Kt, -c * np.eye(2)]])

    def f(t, z):
        x, Phi = z[:4], z[4:].reshape(4, 4)
        return np.concatenate([F(t, x), (jac(x[:2]) @ Phi).ravel()])

    sol = solve_ivp(f, (0, T), np.concatenate([x0, np.eye(4).ravel()]), method="DOP853",
                    rtol=1e-12, atol=1e-14)
    return sol.y[4:, -1].reshape(4, 4)


@pytest.mark.parametrize("springs, index", [(HARDENING, 5), (SOFTENING, 2)],
                         ids=["stable", "unstable"])
def test_floquet_multipliers_against_integrated_monodromy(model_file, springs, index):
    b = brakectl.limit_cycles(brakectl.load_model(model_file(springs)), (1.0, 50.0)
                              ).branches[0]
    t, x = b.orbit(index)
    mu = np.linalg.eigvals(_monodromy(b.speed[index], springs, x[:, 0], b.period[index]))
    mu = np.delete(mu, int(np.argmin(np.abs(mu - 1))))     # the trivial multiplier
    ours = b.multipliers[index]
    # measured 1.3e-12 (multipliers) and 1.3e-10 1/s (exponent)
    assert np.sort_complex(ours) == pytest.approx(np.sort_complex(mu), abs=5e-12)
    assert b.max_floquet_exponent[index] == pytest.approx(
        np.log(np.abs(mu)).max() / b.period[index], abs=5e-10)
    assert b.stable[index] == (springs is HARDENING)


def test_simulate_refuses_a_response_that_blows_up(model_file):
    # a softening spring: x'' ~ -W^2 x + |k3| x^3 escapes to infinity in finite time from an
    # x0 far beyond sqrt(W^2 / |k3|) = 6e-4 m; one line, no hang, no NaN
    m = brakectl.load_model(model_file(SOFTENING))
    with pytest.raises(ValueError, match="grows without bound") as err:
        brakectl.simulate(m, 12.0, 0.1, x0=[1e-2, 0.0])
    assert "\n" not in str(err.value)
