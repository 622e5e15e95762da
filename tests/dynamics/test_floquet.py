"""Floquet analysis against independent references.

- Meissner's equation ``x'' + w(t)^2 x = 0`` with ``w^2`` switching between two constants:
  the transfer matrix of each constant segment in closed form (cos/sin or cosh/sinh, typed
  here), the trace of their product, its stability boundaries ``|tr| = 2`` found by brentq on
  that closed form.
- Mathieu's equation ``x'' + (a - 2 q cos 2t) x = 0`` (period pi): the characteristic values
  ``a_n(q)``, ``b_n(q)`` of ``scipy.special.mathieu_a`` / ``mathieu_b`` are the boundaries
  (multiplier +-1, ``|tr| = 2``); stable between ``a_n`` and ``b_{n+1}``, unstable between
  ``b_n`` and ``a_n``.
- A constant system: the multipliers are ``exp(T lambda)`` of the poles (numpy eigvals).
- The coupled model: the orbit returns to itself under an independent DOP853 integration of
  the nonlinear right-hand side typed here; the drivetrain multipliers against an mpmath
  (30 digits) matrix exponential and eigen solver; the growth rates against a long
  ``simulate`` run; all 16 growth rates against the 16-state variational equation of the
  nonlinear model (Jacobian typed here, DOP853, no block splitting); the rigid body is
  neutral, the slow bearing-damped mode is not (also at 1e6 rad/s, where its multiplier is
  1 - 2e-8); a rigid body does not hide a slowly growing mode; an undamped free body (rigid
  body and drift, a Jordan pair at 1) is neutral, the rest against DOP853 of the relative
  coordinate.
"""

from __future__ import annotations

import json
import math

import casadi as ca
import mpmath
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq
from scipy.special import mathieu_a, mathieu_b

import brakectl
from brakectl.dynamics.periodic import PeriodicSystem


def _segment(w2, tau):
    """Closed-form transfer matrix of ``x'' + w2 x = 0`` over ``tau`` (state ``[x, x']``)."""
    if w2 > 0:
        w = math.sqrt(w2)
        return np.array([[math.cos(w * tau), math.sin(w * tau) / w],
                         [-w * math.sin(w * tau), math.cos(w * tau)]])
    w = math.sqrt(-w2)
    return np.array([[math.cosh(w * tau), math.sinh(w * tau) / w],
                     [w * math.sinh(w * tau), math.cosh(w * tau)]])


def _meissner_trace(delta, eps, tau1=0.5, tau2=0.5):
    return float(np.trace(_segment(delta - eps, tau2) @ _segment(delta + eps, tau1)))


def _meissner(delta, eps, tau1=0.5, tau2=0.5):
    def A(w2):
        return np.array([[0.0, 1.0], [-w2, 0.0]])

    return PeriodicSystem.piecewise([(tau1, A(delta + eps)), (tau2, A(delta - eps))])


def _boundaries(eps, lo, hi, n=2000):
    """Roots of |tr| - 2 of the closed-form trace in [lo, hi]."""
    grid = np.linspace(lo, hi, n)
    out = []
    for sign in (2.0, -2.0):
        f = np.array([_meissner_trace(d, eps) - sign for d in grid])
        for i in np.flatnonzero(np.sign(f[:-1]) != np.sign(f[1:])):
            out.append(brentq(lambda d, s=sign: _meissner_trace(d, eps) - s, grid[i],
                              grid[i + 1], xtol=1e-14))
    return sorted(out)


def test_meissner_monodromy_equals_closed_form():
    for delta, eps in ((10.0, 3.0), (40.0, 45.0), (-1.0, 0.5)):
        expected = _segment(delta - eps, 0.5) @ _segment(delta + eps, 0.5)
        Phi = _meissner(delta, eps).monodromy()
        # achieved: 4e-14 relative
        assert np.abs(Phi - expected).max() <= 1e-12 * np.abs(expected).max()


@pytest.mark.parametrize("eps", [2.0, 8.0])
def test_meissner_stability_flips_at_each_closed_form_boundary(eps):
    bounds = _boundaries(eps, 1.0, 200.0)
    assert len(bounds) >= 6  # both edges of the tongues near delta = (n pi)^2, n = 1, 2, 3
    for b in bounds:
        tr = np.trace(_meissner(b, eps).monodromy())
        assert abs(abs(tr) - 2.0) <= 1e-12  # achieved: 4e-14
        sides = [brakectl.floquet(_meissner(b + s, eps)) for s in (-1e-4 * b, 1e-4 * b)]
        # closed form: unstable where |tr| > 2
        for res, s in zip(sides, (-1e-4 * b, 1e-4 * b), strict=True):
            unstable = abs(_meissner_trace(b + s, eps)) > 2
            assert (res.max_exponent > 1e-6) == unstable
            if not unstable:  # undamped: on the unit circle
                assert abs(res.max_exponent) <= 1e-11


def _meissner_sign_cos(a, b, c=0.0):
    """``x'' + c x' + (a + b sign(cos t)) x = 0``, period 2 pi: ``a + b`` on the first and last
    quarter, ``a - b`` in between."""
    def A(w2):
        return np.array([[0.0, 1.0], [-w2, -c]])

    T = 2 * math.pi
    return PeriodicSystem.piecewise([(T / 4, A(a + b)), (T / 2, A(a - b)), (T / 4, A(a + b))])


def _closed_form_multipliers(a, b):
    """Eigenvalues of the closed-form monodromy (mpmath, 40 digits): ``det = 1`` exactly
    (undamped), so ``m = tr/2 +- sqrt(tr^2/4 - 1)``, on the unit circle when ``|tr| < 2``."""
    mpmath.mp.dps = 40

    def seg(w2, tau):
        w = mpmath.sqrt(mpmath.mpf(w2))  # complex for w2 < 0: cos/sin become cosh/sinh
        return mpmath.matrix([[mpmath.cos(w * tau), mpmath.sin(w * tau) / w],
                              [-w * mpmath.sin(w * tau), mpmath.cos(w * tau)]])

    q = mpmath.pi / 2
    Phi = seg(a + b, q / 1) * seg(a - b, 2 * q) * seg(a + b, q)
    tr = (Phi[0, 0] + Phi[1, 1]).real
    root = mpmath.sqrt(tr * tr / 4 - 1)
    return np.array([complex(tr / 2 + root), complex(tr / 2 - root)]), float(tr)


@pytest.mark.parametrize("a, b", [(2.0, 0.3), (10.0, 3.0), (40.0, 1.0), (200.0, 10.0),
                                  (5.0, -2.0), (100.0, 5.0), (1.0, 0.5)])
def test_meissner_verdict_is_decided_outside_the_error_bound(a, b):
    # x'' + (a + b sign(cos t)) x = 0: on the unit circle where |tr| < 2 (closed form):
    # "marginally stable", never "unstable" (main said so with max exponent 9.6e-15 1/s at
    # (2, 0.3)) nor "stable" (main at (40, 1), -5.6e-15 1/s)
    res = brakectl.floquet(_meissner_sign_cos(a, b))
    exact, tr = _closed_form_multipliers(a, b)
    assert abs(abs(tr) - 2) > 1e-4  # not at a tongue boundary
    got = res.multipliers
    # each computed multiplier within its error estimate of the closed form
    # (achieved: the estimate 3 to 60 times the actual error)
    dist = np.abs(got[:, None] - exact[None, :]).min(axis=1)
    assert np.all(dist <= res.errors)
    assert np.all(res.errors <= 4e-12)  # and the estimate is not loose (achieved 1.8e-12)
    if abs(tr) < 2:
        assert res.verdict == "marginally stable" and not res.stable
        lower, upper = res.growth_rate_bounds
        assert np.all(lower < 0) and np.all(upper > 0)
    else:
        assert res.verdict == "unstable"
        assert res.max_exponent == pytest.approx(math.log(max(abs(exact))) / (2 * math.pi),
                                                 rel=1e-12)


def test_meissner_with_tiny_damping_is_stable_outside_the_error():
    # damping c = 1e-9: |m| = exp(-c T / 2) = 1 - 3.1e-9 exactly (det of each segment's
    # transition is exp(-c tau)), far outside an error estimate of 1e-13
    c = 1e-9
    res = brakectl.floquet(_meissner_sign_cos(2.0, 0.3, c))
    assert res.verdict == "stable"
    assert res.growth_rates == pytest.approx([-c / 2, -c / 2], abs=1e-13)


def test_a_mode_faster_than_the_period_resolves_is_an_upper_bound():
    # x' = S diag(-2000, -1 +- 30i) S^-1 (S random, so rounding mixes the modes) over
    # T = 0.05 s: the fast mode's multiplier exp(-100) = 3.7e-44 is far below the rounding
    # of a monodromy of norm ~1; its growth rate is only bounded above (the exact -2000
    # below the bound), the slow pair is resolved and its bounds contain -1
    rng = np.random.default_rng(4)
    S = rng.normal(size=(3, 3))
    D = np.array([[-2000.0, 0, 0], [0, -1.0, 30.0], [0, -30.0, -1.0]])
    A = S @ D @ np.linalg.inv(S)
    res = brakectl.floquet(PeriodicSystem.piecewise([(0.02, A), (0.03, A)]))
    lower, upper = res.growth_rate_bounds
    fast = int(np.argmin(res.growth_rates))
    assert not res.resolved[fast] and lower[fast] == -np.inf
    assert -2000.0 < upper[fast] < -300.0  # the computed rate itself is around -750
    slow = [i for i in range(3) if i != fast]
    assert res.resolved[slow].all()
    assert np.all(lower[slow] <= -1.0) and np.all(upper[slow] >= -1.0)
    assert np.abs(res.growth_rates[slow] + 1.0).max() <= 1e-11
    d = res.to_dict()["multipliers"][fast]
    assert d["growth_rate"] is None and d["growth_rate_lower_bound"] is None
    assert d["growth_rate_upper_bound"] == pytest.approx(upper[fast])
    assert res.verdict == "stable"


def _mathieu_callable(a, q):
    def A(t):  # vectorised: a stack of matrices for an array of instants
        out = np.zeros((t.size, 2, 2))
        out[:, 0, 1] = 1.0
        out[:, 1, 0] = -(a - 2 * q * np.cos(2 * t))
        return out

    return A


def _mathieu_casadi(a, q):
    t = ca.SX.sym("t")
    A = ca.vertcat(ca.horzcat(0, 1), ca.horzcat(-(a - 2 * q * ca.cos(2 * t)), 0))
    return ca.Function("mathieu", [t], [A])


@pytest.mark.parametrize("kind", ["callable", "casadi"])
def test_mathieu_boundaries_are_the_characteristic_values(kind):
    q = 1.0
    make = _mathieu_callable if kind == "callable" else _mathieu_casadi
    # scipy.special: a_0 < b_1 < a_1 < b_2 for q > 0; unstable below a_0 and in (b_1, a_1)
    bounds = [("a", 0), ("b", 1), ("a", 1), ("b", 2)]
    for kind_, n in bounds:
        a = float(mathieu_a(n, q) if kind_ == "a" else mathieu_b(n, q))
        vec = {"vectorized": True} if kind == "callable" else {}
        sys = PeriodicSystem.smooth(make(a, q), math.pi, rtol=1e-10, **vec)
        tr = np.trace(sys.monodromy())
        # achieved: 2e-11 (Magnus), 3e-9 (CVODES)
        assert abs(abs(tr) - 2.0) <= 1e-7, (kind_, n, tr)
        # multiplier +1 for period pi (n even), -1 for period 2 pi (n odd)
        assert np.sign(tr) == (1 if n % 2 == 0 else -1)
        for s in (-1e-2, 1e-2):
            res = brakectl.floquet(PeriodicSystem.smooth(make(a + s, q), math.pi, rtol=1e-10,
                                                         **vec))
            above = s > 0
            unstable = (kind_ == "a" and not above) or (kind_ == "b" and above)
            if n == 0:
                unstable = not above  # below a_0 everything is unstable
            if unstable:
                assert res.max_exponent > 1e-3, (kind_, n, s)
            else:
                assert abs(res.max_exponent) <= 1e-7, (kind_, n, s)


def test_constant_system_multipliers_are_exp_of_the_poles():
    rng = np.random.default_rng(3)
    A = rng.normal(size=(5, 5)) - 2 * np.eye(5)
    T = 0.7
    expected = np.exp(T * np.linalg.eigvals(A))
    for sys in (PeriodicSystem.piecewise([(0.2, A), (0.5, A)]),
                PeriodicSystem.smooth(lambda t: A, T)):
        res = brakectl.floquet(sys)
        got = np.sort_complex(res.multipliers)
        # achieved: 3e-15 (expm), 2e-12 (Magnus)
        assert np.abs(got - np.sort_complex(expected)).max() <= 5e-11
        assert res.max_exponent == pytest.approx(np.linalg.eigvals(A).real.max(), abs=1e-9)
        assert res.stable == bool(np.linalg.eigvals(A).real.max() < 0)


def test_rigid_body_is_neutral_not_instability():
    # free mass with ground damping c and a spring to a second mass: x = [x1, x2, v1, v2]
    def A(k):
        return np.array([[0, 0, 1, 0], [0, 0, 0, 1], [-k, k, 0, 0], [k, -k, 0, -0.5]])

    res = brakectl.floquet(PeriodicSystem.piecewise([(0.3, A(4.0)), (0.7, A(9.0))]))
    assert res.neutral.sum() == 1
    m = res.multipliers[res.neutral][0]
    assert abs(m - 1) <= 1e-12
    assert res.stable and res.max_exponent < 0


def test_rigid_body_detection_does_not_hide_a_slow_unstable_mode():
    # block diagonal: a damped free mass (rigid body), a slowly GROWING scalar mode
    # (rate 1e-3 1/s, multiplier 1 + 2e-9 over T = 2 us) and a stiff damped oscillator that
    # makes |A| large; reference: the eigenvalues of the blocks (typed here)
    from scipy.linalg import block_diag

    w = 1e5
    A = block_diag([[0.0, 1.0], [0.0, -0.5]], [[1e-3]], [[0.0, 1.0], [-w * w, -10.0]])
    B = A.copy()
    B[4, 3] = -(2 * w) ** 2  # second segment: stiffer oscillator (decouples from the rest)
    res = brakectl.floquet(PeriodicSystem.piecewise([(1e-6, A), (1e-6, B)]))
    assert res.neutral.sum() == 1 and abs(res.multipliers[res.neutral][0] - 1) == 0
    assert not res.stable
    # achieved: 8e-11 1/s (rounding of a multiplier 1 + 2e-9 divided by T = 2e-6 s)
    assert res.max_exponent == pytest.approx(1e-3, abs=1e-8)


def _two_masses(k, c=0.3):
    """Two unit masses, spring k and damper c between them, nothing to ground: a rigid body
    with its drift (a Jordan pair at multiplier 1). State [x1, x2, v1, v2]."""
    return [[0, 0, 1, 0], [0, 0, 0, 1], [-k, k, -c, c], [k, -k, c, -c]]


@pytest.mark.parametrize("kind", ["piecewise", "callable", "casadi"])
def test_undamped_rigid_body_and_its_drift_are_neutral(kind):
    T, c = 2 * math.pi, 0.3

    def k_of(t, cos=np.cos):
        return 100 * (1 + 0.5 * cos(t))

    if kind == "piecewise":
        sys = PeriodicSystem.piecewise([(0.4 * T, np.array(_two_masses(150.0), float)),
                                        (0.6 * T, np.array(_two_masses(50.0), float))])
    elif kind == "callable":
        sys = PeriodicSystem.smooth(lambda t: np.array(_two_masses(k_of(t)), float), T)
    else:
        t = ca.SX.sym("t")
        rows = _two_masses(k_of(t, ca.cos))
        sys = PeriodicSystem.smooth(
            ca.Function("A", [t], [ca.vertcat(*[ca.horzcat(*r) for r in rows])]), T)
    res = brakectl.floquet(sys)
    assert res.neutral.sum() == 2 and np.all(res.multipliers[res.neutral] == 1)
    # reference: the relative coordinate y = x1 - x2, y'' + 2 c y' + 2 k(t) y = 0, by DOP853
    # (piecewise: k switches at 0.4 T)
    def rhs(t, z):
        k = (150.0 if t < 0.4 * T else 50.0) if kind == "piecewise" else k_of(t)
        Y = z.reshape(2, 2)
        return (np.array([[0.0, 1.0], [-2 * k, -2 * c]]) @ Y).ravel()

    Phi = np.eye(2)
    for a, b in ((0.0, 0.4 * T), (0.4 * T, T)):
        Phi = solve_ivp(rhs, (a, b), Phi.ravel(), method="DOP853", rtol=1e-12,
                        atol=1e-14).y[:, -1].reshape(2, 2)
    expected = np.sort(np.log(np.abs(np.linalg.eigvals(Phi))) / T)
    got = np.sort(res.growth_rates[~res.neutral])
    # achieved: 2e-13 (piecewise), 4e-14 (Magnus), 4e-11 (CVODES) 1/s
    assert np.abs(got - expected).max() <= 2e-10
    assert res.stable


def test_bad_systems_are_refused():
    # a period of 1.6e5 periods of its fastest eigenvalue: refused, not hours of integration
    with pytest.raises(ValueError, match="too long to integrate"):
        PeriodicSystem.smooth(lambda t: np.array([[-1e6 * (1 + 0 * t)]]), 1.0).monodromy()
    with pytest.raises(ValueError, match="square"):
        PeriodicSystem.piecewise([(1.0, np.ones((2, 3)))])
    with pytest.raises(ValueError, match="duration"):
        PeriodicSystem.piecewise([(-1.0, np.eye(2))])
    with pytest.raises(ValueError, match="period"):
        PeriodicSystem.smooth(lambda t: np.eye(2), 0.0)
    with pytest.raises(ValueError, match="speed"):
        brakectl.floquet(brakectl.preset("paper"))
    with pytest.raises(ValueError, match="speed"):
        brakectl.floquet(brakectl.preset("paper"), 0.0)
    with pytest.raises(ValueError, match="cannot analyse"):
        brakectl.floquet("paper")


# ---------------------------------------------------------------- the coupled model


@pytest.fixture(scope="module")
def paper():
    return brakectl.preset("paper")


def _nonlinear_rhs(params, speed, k):
    """The coupled model typed from docs/model.md, with full matrices."""
    cm = brakectl.coupled_matrices(params)
    Minv = np.linalg.inv(cm.M)
    LL = np.outer(cm.L, cm.L)

    def rhs(t, x):
        q, v = x[:8], x[8:]
        W = speed + v[7]
        C = cm.C_s + cm.c_m * LL + cm.C1 / W + W * cm.G
        return np.concatenate([v, Minv @ (cm.F - (cm.K_s + k * LL) @ q - C @ v)])

    return rhs


def test_orbit_is_periodic_under_an_independent_integration(paper):
    speed = 12.0
    orb = brakectl.periodic_orbit(paper, speed)
    ms = brakectl.mesh_stiffness(paper, speed)
    x = orb.x0.copy()
    for k, (a, b) in ((ms.k_max, (0, ms.two_pair_duration)),
                      (ms.k_min, (ms.two_pair_duration, ms.period))):
        sol = solve_ivp(_nonlinear_rhs(paper, speed, k), (a, b), x, method="DOP853",
                        rtol=1e-12, atol=1e-15 * np.maximum(np.abs(orb.x0), 1e-6))
        x = sol.y[:, -1]
    scale = np.abs(orb.x0).max(axis=0)
    assert orb.x0[2] == 0.0  # the phase condition theta_M(0) = 0
    assert np.abs(x - orb.x0).max() <= 1e-10 * scale  # achieved: 3e-12
    assert not np.any(orb.x0[[5, 6, 13, 14]])  # tilts zero on the orbit
    # the orbit is not the static equilibrium: the mesh modulation moves it
    assert np.abs(orb.x0[8:]).max() > 1e-6


def test_tilt_matrix_follows_the_disc_speed_on_the_orbit(paper):
    # the tilt block's A(t) carries W(t) = speed + q3'(t): against the brake's matrices with
    # W from an independent DOP853 integration of the nonlinear model along the orbit (q3'
    # oscillates by 1e-3 of the speed at 12 rad/s, so a wrong sign of q3' moves the damping
    # block by 1e-3 relative, while the growth rates move by only 1e-10)
    from brakectl.dynamics.coupled_floquet import tilt_system

    speed = 12.0
    orb = brakectl.periodic_orbit(paper, speed)
    ms = brakectl.mesh_stiffness(paper, speed)
    fam = brakectl.brake_family(paper)
    Minv = np.linalg.inv(fam.M)
    A_t = tilt_system(orb).matrix
    x, t0, worst = orb.x0.copy(), 0.0, 0.0
    for k, t1 in ((ms.k_max, ms.two_pair_duration), (ms.k_min, ms.period)):
        times = np.linspace(t0, t1, 6)[1:-1]
        sol = solve_ivp(_nonlinear_rhs(paper, speed, k), (t0, t1), x, method="DOP853",
                        rtol=1e-12, atol=1e-15 * np.maximum(np.abs(orb.x0), 1e-6),
                        t_eval=times, dense_output=False)
        for i, t in enumerate(times):
            W = speed + sol.y[15, i]
            expected = -Minv @ (fam.C0 + fam.C1 / W + W * fam.G)
            got = A_t(np.array([t]))[0, 2:, 2:]
            worst = max(worst, np.abs(got - expected).max() / np.abs(expected).max())
        x = solve_ivp(_nonlinear_rhs(paper, speed, k), (t0, t1), x, method="DOP853",
                      rtol=1e-12, atol=1e-15 * np.maximum(np.abs(orb.x0), 1e-6)).y[:, -1]
        t0 = t1
    assert np.ptp(sol.y[15]) > 1e-4 * speed  # q3' does move W
    assert worst <= 1e-10  # achieved 2e-13


def _mp_drivetrain_growth(params, speed):
    """Drivetrain growth rates from mpmath (30 digits): expm of the segment matrices typed
    from the full matrices, eigenvalues by mpmath's eig."""
    mpmath.mp.dps = 30
    cm = brakectl.coupled_matrices(params)
    ms = brakectl.mesh_stiffness(params, speed)
    idx = [0, 1, 2, 3, 4, 7]
    n = len(idx)
    Minv = np.linalg.inv(cm.M[np.ix_(idx, idx)])
    C = (cm.C_s + cm.c_m * np.outer(cm.L, cm.L))[np.ix_(idx, idx)]

    def A(k):
        K = (cm.K_s + k * np.outer(cm.L, cm.L))[np.ix_(idx, idx)]
        top = np.hstack([np.zeros((n, n)), np.eye(n)])
        return mpmath.matrix(np.vstack([top, np.hstack([-Minv @ K, -Minv @ C])]).tolist())

    t1 = mpmath.mpf(ms.two_pair_duration)
    t2 = mpmath.mpf(ms.period) - t1
    Phi = mpmath.expm(A(ms.k_min) * t2) * mpmath.expm(A(ms.k_max) * t1)
    ev = mpmath.eig(Phi, left=False, right=False)
    return sorted((float(mpmath.log(abs(e)) / ms.period) for e in ev), reverse=True)


@pytest.mark.parametrize("speed", [3.0, 70.0, 3000.0, 1e6])
def test_drivetrain_growth_rates_against_mpmath(paper, speed):
    res = brakectl.floquet(paper, speed)
    drive = np.asarray(res.blocks) == "drivetrain"
    got = np.sort(res.growth_rates[drive])[::-1]
    expected = np.array(_mp_drivetrain_growth(paper, speed))
    unresolved = ~res.resolved[drive]
    lower, upper = (np.sort(b[drive])[::-1] for b in res.growth_rate_bounds)
    if speed == 3.0:
        # the fastest pair's multipliers (1e-39) are below 30 digits too; by Liouville the
        # growth rates add up to tr A = -tr(M^-1 C) (the stiffness has no trace), so the pair (one
        # modulus) has half of what the other ten leave: -1863.7 1/s
        cm = brakectl.coupled_matrices(paper)
        idx = [0, 1, 2, 3, 4, 7]
        Minv = np.linalg.inv(cm.M[np.ix_(idx, idx)])
        trace_c = np.trace(Minv @ (cm.C_s + cm.c_m * np.outer(cm.L, cm.L))[np.ix_(idx, idx)])
        fast = (-trace_c - expected[:10].sum()) / 2  # tr A = -tr(M^-1 C), same on both
        expected[10:] = fast
        assert unresolved.sum() == 2 and fast == pytest.approx(-1863.7, abs=0.1)
        assert np.all(upper[10:] < -500)  # an informative bound (achieved -568)
    elif speed >= 70.0:
        assert not unresolved.any()  # every multiplier above 1e-3: all resolved
    # every exact rate within its bounds (sorted: a matching within bounds implies this);
    # the reference's own error is 1e-9 (its float input matrices: the rigid body comes out
    # at 8.6e-10), hence the margin
    assert np.all(expected <= upper + 2e-9) and np.all(expected >= lower - 2e-9)
    # multipliers above 1e-12 (growth > log(1e-12)/T): accurate to 1e-6 1/s (achieved
    # 1e-8 at 70 rad/s, 3e-9 at 3000); the smaller ones are below rounding of the product
    resolved = expected > math.log(1e-12) / brakectl.mesh_stiffness(paper, speed).period
    assert np.abs(got[resolved] - expected[resolved]).max() <= 1e-6
    # the rigid body (exponent 0) is neutral, the bearing-damped rotation (-0.1705) is not
    neutral = res.growth_rates[res.neutral]
    assert neutral.size == 1 and abs(neutral[0]) <= 1e-6
    slow = res.growth_rates[~res.neutral & (np.abs(res.growth_rates + 0.1705) < 1e-3)]
    assert slow.size == 1


@pytest.mark.parametrize("speed", [12.0, 70.0])
def test_all_sixteen_growth_rates_against_the_full_variational_equation(paper, speed):
    # reference: the 16-state variational equation of the nonlinear model typed here (Jacobian
    # of _nonlinear_rhs by hand, dC/dW = G - C1 / W^2 acting on the q3' row), integrated by
    # DOP853 together with the state from orb.x0 over one mesh period; no block splitting.
    # Period (20 teeth, radii 0.055 / 0.025 m) and two-pair part (epsilon - 1) T closed form.
    # 12 rad/s: the brake squeals (tilt grows); 70 rad/s: inside a drivetrain tongue.
    T = 2 * math.pi / (20 * speed * 0.055 / 0.025)
    t1 = (paper.gear.epsilon - 1.0) * T
    ms = brakectl.mesh_stiffness(paper, speed)
    assert ms.period == pytest.approx(T, rel=1e-14)
    assert ms.two_pair_duration == pytest.approx(t1, rel=1e-12)
    cm = brakectl.coupled_matrices(paper)
    Minv = np.linalg.inv(cm.M)
    LL = np.outer(cm.L, cm.L)
    res = brakectl.floquet(paper, speed)
    orb = brakectl.periodic_orbit(paper, speed)

    def make(k):
        f = _nonlinear_rhs(paper, speed, k)

        def rhs(t, z):
            x, Phi = z[:16], z[16:].reshape(16, 16)
            v = x[8:]
            W = speed + v[7]
            C = cm.C_s + cm.c_m * LL + cm.C1 / W + W * cm.G
            Jv = -Minv @ C
            Jv[:, 7] -= Minv @ ((cm.G - cm.C1 / W**2) @ v)
            J = np.block([[np.zeros((8, 8)), np.eye(8)], [-Minv @ (cm.K_s + k * LL), Jv]])
            return np.concatenate([f(t, x), (J @ Phi).ravel()])

        return rhs

    z = np.concatenate([orb.x0, np.eye(16).ravel()])
    for (a, b), k in (((0.0, t1), paper.gear.k_max), ((t1, T), paper.gear.k_min)):
        z = solve_ivp(make(k), (a, b), z, method="DOP853", rtol=1e-12, atol=1e-14).y[:, -1]
    m = np.linalg.eigvals(z[16:].reshape(16, 16))
    expected = np.sort(np.log(np.abs(m)) / T)[::-1]
    got = np.sort(res.growth_rates)[::-1]
    # the multipliers above 1e-6 (growth > log(1e-6)/T: -1161 1/s at 12 rad/s, all but the
    # fastest drivetrain pair), the neutral one included (0 against the reference's rounding);
    # achieved: 6e-10 (12 rad/s), 3e-9 (70 rad/s) 1/s; the issue asks 1e-6 1/s
    keep = expected > math.log(1e-6) / T
    assert keep.sum() >= 12
    assert np.abs(got[keep] - expected[keep]).max() <= 1e-8
    # the error bounds hold, up to the reference's own error (its rigid body at 1.6e-9)
    lower, upper = (np.sort(b)[::-1] for b in res.growth_rate_bounds)
    assert np.all(expected[keep] <= upper[keep] + 5e-9)
    assert np.all(expected[keep] >= lower[keep] - 5e-9)


def _measured_growth(t, x, start):
    """Slope of log of the window maxima of |x - mean| after ``start`` (least squares)."""
    window = 0.02
    edges = np.arange(start, t[-1], window)
    peaks = [np.abs(x[(t >= a) & (t < a + window)]).max() for a in edges[:-1]]
    mid = edges[:-1] + window / 2
    return np.polyfit(mid, np.log(peaks), 1)[0]


def test_growth_rates_against_a_long_simulation(paper):
    # brake tilt above its critical speed: tilts grow at the tilt block's exponent
    speed = 12.0
    res = brakectl.floquet(paper, speed)
    sim = brakectl.simulate(paper, speed, 1.5)
    measured = _measured_growth(sim.time, sim.states[5], 0.5)
    # envelope fit of a beating signal (achieved 2e-4 relative)
    assert measured == pytest.approx(res.block_max_exponent("tilt"), rel=1e-3)
    # inside the principal tongue of drivetrain mode 1: the drivetrain itself grows
    speed = 70.0
    res = brakectl.floquet(paper, speed)
    T = brakectl.mesh_stiffness(paper, speed).period
    sim = brakectl.simulate(paper, speed, 0.6, sample_rate=40 / T)  # the disc stops at 0.79 s
    # stroboscopic samples x(nT): their differences (Phi - I)(x_n - x_orbit) grow like the
    # largest multiplier, free of the periodic orbit itself
    strobe = sim.states[11, ::40]
    n = np.arange(strobe.size - 1)
    keep = n * T >= 0.2
    measured = np.polyfit(n[keep] * T, np.log(np.abs(np.diff(strobe)[keep])), 1)[0]
    assert res.block_max_exponent("drivetrain") > 10
    # achieved 7e-4 relative (the second multiplier of the tongue still decays in the fit)
    assert measured == pytest.approx(res.block_max_exponent("drivetrain"), rel=2e-3)


def test_cli_json(capsys):
    from brakectl.cli import main

    assert main(["floquet", "--speed", "12", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert set(d) == {"speed", "period", "max_exponent", "verdict", "stable", "multipliers"}
    assert d["period"] == pytest.approx(2 * math.pi / (20 * 12 * 0.055 / 0.025))
    assert not d["stable"] and d["verdict"] == "unstable" and len(d["multipliers"]) == 16
    m = [complex(x["re"], x["im"]) for x in d["multipliers"]]
    assert max(math.log(abs(z)) for z in m if abs(z - 1) > 1e-7) / d["period"] == \
        pytest.approx(d["max_exponent"])


def test_cli_shows_an_unresolved_growth_rate_as_a_bound(capsys, paper):
    # at 3 rad/s the fastest drivetrain pair decays at -1864 1/s (Liouville), its
    # multiplier 1e-39 is below the rounding of the product: the table and the JSON give
    # the upper bound only, never the computed -756
    from brakectl.cli import main

    expected = -1863.7  # Liouville's identity (test_drivetrain_growth_rates_against_mpmath)
    assert main(["floquet", "--speed", "3"]) == 0
    out = capsys.readouterr().out
    rows = [r for r in out.splitlines() if "not resolved" in r]
    assert len(rows) == 2 and all("< -" in r for r in rows)
    assert "-756" not in out and "stable," in out
    assert main(["floquet", "--speed", "3", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    bounds = [m["growth_rate_upper_bound"] for m in d["multipliers"] if m["growth_rate"] is None]
    assert len(bounds) == 2 and all(expected < b < -500 for b in bounds)
    assert d["verdict"] == "stable"


def test_cli_bad_speed(capsys):
    from brakectl.cli import main

    assert main(["floquet", "--speed", "0"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "speed" in err


def test_chart_equals_expm_per_speed_and_labels_the_principal_tongue(paper):
    from scipy.linalg import expm

    speeds = np.geomspace(20.0, 100.0, 400)
    chart = brakectl.floquet_chart(paper, speeds)
    cm = brakectl.coupled_matrices(paper)
    idx = [0, 1, 2, 3, 4, 7, 8, 9, 10, 11, 12, 15]
    for i in (0, 150, 260, 399):  # Pade expm per speed, rigid body (|m - 1| < 1e-7) dropped
        ms = brakectl.mesh_stiffness(paper, speeds[i])
        A1 = cm.state_matrix(speeds[i], ms.k_max)[np.ix_(idx, idx)]
        A2 = cm.state_matrix(speeds[i], ms.k_min)[np.ix_(idx, idx)]
        m = np.linalg.eigvals(expm(A2 * (ms.period - ms.two_pair_duration))
                              @ expm(A1 * ms.two_pair_duration))
        g = np.log(np.abs(m[np.abs(m - 1) > 1e-7])) / ms.period
        # achieved 6e-9 (rounding of the unbalanced reference expm at low speed)
        assert chart.max_exponent[i] == pytest.approx(g.max(), abs=2e-8)
    # principal resonance of the slowest drivetrain mode: mesh frequency 2 f_1, with f_1
    # the damped frequency at k_mean and the mesh frequency Z_p speed R_r / R_p / 2 pi
    k_mean = 0.6 * 2e8 + 0.4 * 1e8
    lam = np.linalg.eigvals(cm.state_matrix(1.0, k_mean)[np.ix_(idx, idx)])
    f1 = np.sort(lam.imag[lam.imag > 1])[0] / (2 * np.pi)
    speed_2f1 = 2 * f1 * 2 * np.pi / (20 * 0.055 / 0.025)
    principal = [t for t in chart if t.label == "2 f_1 / 1"]
    assert len(principal) == 1
    t = principal[0]
    assert t.speed_lo < speed_2f1 < t.speed_hi
    assert [t.label for t in chart if t.speed_hi < 40] == ["2 f_1 / 2"]


def test_second_parameter_k_ratio_one_is_constant_stiffness(paper):
    speeds = np.geomspace(1.0, 3000.0, 300)
    chart = brakectl.floquet_chart(paper, speeds, "k_ratio", [1.0, 2.0])
    # k_max = k_min = k_mean: no modulation, the exponents are the poles' real parts
    cm = brakectl.coupled_matrices(paper)
    idx = [0, 1, 2, 3, 4, 7, 8, 9, 10, 11, 12, 15]
    lam = np.linalg.eigvals(cm.state_matrix(1.0, 1.6e8)[np.ix_(idx, idx)])
    expected = np.sort(lam.real)[-2]  # the largest is the rigid body's 0
    # achieved 8e-9 at the highest speeds (the -0.17 1/s multiplier is 1 - 1e-8 there), 1e-12 below
    assert np.abs(chart.max_exponent[0] - expected).max() <= 3e-8
    assert not [t for t in chart if t.value == 1.0]
    assert [t for t in chart if t.value == 2.0]


def test_fig_floquet_smoke(tmp_path, monkeypatch):
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "analyses" / "fig_floquet.py"
    spec = importlib.util.spec_from_file_location("fig_floquet", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    monkeypatch.setattr(mod, "OUT", tmp_path)
    mod.main(quick=True)
    assert (tmp_path / "fig_floquet.png").stat().st_size > 10000
    rows = (tmp_path / "fig_floquet_speed.csv").read_text().splitlines()
    assert rows[0] == "speed_rad_s,max_exponent_1_s" and len(rows) == 301
    brake = (tmp_path / "fig_floquet_brake.csv").read_text()
    alone = float(brake.split("critical_speed_alone,")[1].split()[0])
    assert alone == pytest.approx(6.658, abs=5e-4)  # the spec's reference value


def test_result_plots(paper):
    import matplotlib

    matplotlib.use("Agg")
    res = brakectl.floquet(PeriodicSystem.piecewise([(1.0, -np.eye(2))]))
    ax = res.plot()
    xs = np.concatenate([ln.get_xdata() for ln in ax.lines[1:]])
    assert xs == pytest.approx([math.exp(-1.0)] * 2)
