"""The bounds of the certified interval scan, each against a direct computation of what it bounds.

``brakectl.stability.engines.interval_certificate`` proves statements about whole speed
intervals from one eigen-decomposition; each statement is checked here on samples where the
bound is nearly tight, against dense numpy eigenvalues (or the exact projected matrix
``X^-1 A(s) X``) at many speeds, real and complex. The state matrices are built here from the
family's matrices (``[[0, I], [-M^-1 K(s), -M^-1 C(s)]]``, or ``A0 + A1/s + s A2 + s^2 A3``),
not by the module.

Models:

* ``two_modes(...)``: a first-order family of two oscillators of the same frequency
  ``omega``, the first with growth rate ``g (s - s*)`` (or ``a - b/s``: a 1/speed term), the
  second damped (``-sigma``), coupled by ``eps (s - s*)``. In complex coordinates it is the 2x2
  ``[[a1(s) + i omega, eps (s - s*)], [eps (s - s*), -sigma + i omega]]`` (and its conjugate),
  so it crosses at ``s*`` exactly; the coupling makes the Gershgorin radius second order and
  within a factor 1.5 of the true eigenvalue displacement (measured 1.2..1.4), so the
  Cauchy-estimate step of the crossing certificate binds.
* the paper's brake (a quadratic family with ``1/speed``, ``speed`` and ``speed^2`` parts).

A sample whose decomposition is deliberately wrong (eigenvalues moved by ``delta``: the
``rounding residual`` ``R0 = X^-1 A X - diag(w)`` then holds ``-delta``) checks that every
statement still holds with the residual counted: the theory is exact for any invertible ``X``
and any ``w``.
"""

from __future__ import annotations

import contextlib

import numpy as np
import pytest

import brakectl
from brakectl.models.state_family import StateFamily
from brakectl.stability.engines import interval_certificate as ic

I2 = np.eye(2)
J = np.array([[0.0, -1.0], [1.0, 0.0]])


def two_modes(omega=100.0, sigma=10.0, g=0.05, s_star=100.0, eps=0.1, a=None, b=None,
              kappa=0.0):
    """The two-oscillator family of the module docstring (``a, b``: growth ``a - b/s``;
    ``kappa``: growth ``g (s - s*) + kappa (s - s*)^2``, a speed^2 part)."""
    Z = np.zeros((4, 4))
    A0 = np.block([[omega * J, -eps * s_star * I2], [-eps * s_star * I2, -sigma * I2 + omega * J]])
    A1, A2 = Z.copy(), np.block([[0 * I2, eps * I2], [eps * I2, 0 * I2]])
    if a is None:
        A0[:2, :2] += -g * s_star * I2
        A2[:2, :2] += g * I2
    else:
        A0[:2, :2] += a * I2
        A1[:2, :2] -= b * I2
    A3 = Z.copy()
    A3[:2, :2] = kappa * I2
    A0[:2, :2] += kappa * s_star**2 * I2
    A2[:2, :2] -= 2 * kappa * s_star * I2
    return StateFamily(A0, A1, A2, A3, states=("x1", "y1", "x2", "y2"))


def near_exceptional_point(g):
    """Two modes of one frequency through an exceptional point at 60 rad/s: in complex form
    ``[[c + 2 + i w, 0.2 (s - 50)], [-0.2 (s - 50), c - 2 + i w]]``, ``c = -1 + g (s - 50)``,
    eigenvalues ``c + i w +- sqrt(4 - 0.04 (s - 50)^2)``; next to 60 rad/s the eigenvectors are
    nearly parallel and the sample keeps the two as one non-normal 2x2 block."""
    Z, w, s1, eps = np.zeros((4, 4)), 100.0, 50.0, 0.2
    A0 = np.block([[(1 - g * s1) * I2 + w * J, -eps * s1 * I2],
                   [eps * s1 * I2, (-3 - g * s1) * I2 + w * J]])
    A2 = np.block([[g * I2, eps * I2], [-eps * I2, g * I2]])
    return StateFamily(A0, Z, A2, Z, states=("x1", "y1", "x2", "y2"))


def state_matrix(family, s):
    """``A(s)`` for real or complex ``s``, built here from the family's matrices."""
    if isinstance(family, StateFamily):
        return family.A0 + family.A1 / s + s * family.A2 + s * s * family.A3
    n = family.n
    Mi = np.linalg.inv(family.M)
    A = np.zeros((2 * n, 2 * n), dtype=complex)
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -Mi @ (family.K0 + s * s * family.K2)
    A[n:, n:] = -Mi @ (family.C0 + family.C1 / s + s * family.G)
    return A


def unstable(family, s) -> int:
    return int(np.sum(np.linalg.eigvals(state_matrix(family, s)).real > 0))


@contextlib.contextmanager
def moved_eigenvalues(monkeypatch, pick, delta):
    """``np.linalg.eig`` returning the eigenvalues chosen by ``pick(w)`` moved by ``delta``:
    the sample's decomposition is then off by ``delta`` (its residual ``R0`` holds it)."""
    real_eig = np.linalg.eig

    def eig(A):
        w, X = real_eig(A)
        w = w.copy()
        w[pick(w)] += delta
        return w, X

    with monkeypatch.context() as m:
        m.setattr(np.linalg, "eig", eig)
        yield


def projected(S, family, s):
    """``F(s) = X^-1 A(s) X - diag(w)`` exactly (for a sample without close pairs)."""
    assert S.pairs == ()
    return np.linalg.solve(S.X, state_matrix(family, s) @ S.X) - np.diag(S.w)


def rounding(S, family):
    """The rounding of :func:`projected` itself (64 units in the last place of ``|A|``): the
    entries of ``B`` that are rounding alone (1e-14) are compared up to it."""
    return 64 * np.finfo(float).eps * np.linalg.norm(state_matrix(family, S.s), 2)


def speeds_around(s0, h, k=64):
    """Real speeds in ``[s0 - h, s0 + h]`` (both ends) and complex ones on ``|s - s0| = h``."""
    return np.r_[np.linspace(s0 - h, s0 + h, k), s0 + h * np.exp(2j * np.pi * np.arange(k) / k)]


# --- B(h): the entrywise bound of the projected speed dependence ---------------------------


def test_bound_is_exact_for_a_1_over_speed_family_at_the_lower_end():
    # with a 1/speed part alone, F(s) - R0 = (1/s - 1/s0) F_-1 exactly, and
    # B(h) - |R0| = |F_-1| h / (s0 (s0 - h)) is attained at s = s0 - h: the bound is tight
    fam = two_modes(a=5.0, b=50.0, eps=0.0)
    S = ic.sample(ic.Parts.of(fam), 12.0)
    for h in (1.0, 4.0, 6.0):
        B = ic._bound(S, h)
        F = projected(S, fam, S.s - h)
        big = B > 1e-9 * B.max()
        ratio = np.abs(F)[big] / B[big]
        assert ratio.max() <= 1 + 1e-12, h  # sound
        assert ratio.max() >= 1 - 1e-12, h  # and attained (measured 1 - 2e-16)


@pytest.mark.parametrize("case", ["paper", "coupled", "friction", "curved"])
def test_bound_holds_on_the_complex_disc_and_is_nearly_tight(case):
    fam, s0 = {"paper": (brakectl.brake_family(brakectl.preset("paper")), 6.0),
               "coupled": (two_modes(), 90.0),
               "curved": (two_modes(kappa=0.004), 90.0),
               "friction": (two_modes(a=5.0, b=50.0), 12.0)}[case]
    S = ic.sample(ic.Parts.of(fam), s0)
    for h in (1e-3 * s0, 0.1 * s0, 0.45 * s0):
        B = ic._bound(S, h)
        worst = np.zeros_like(B)
        for s in speeds_around(s0, h):
            worst = np.maximum(worst, np.abs(projected(S, fam, s)))
        big = B > 1e-6 * B.max()
        assert np.all(worst <= B * (1 + 1e-9) + rounding(S, fam)), (case, h)
        # every entry of the bound is attained somewhere on the circle (measured: at least
        # 0.998 of it, the paper's brake at 0.45 s0; 1 - 1e-13 for the two-mode families)
        assert (worst[big] / B[big]).min() >= 0.995, (case, h)


def test_bound_counts_the_rounding_residual(monkeypatch):
    # a decomposition off by delta: R0 holds -delta on the diagonal, and B must cover it
    fam = two_modes()
    with moved_eigenvalues(monkeypatch, lambda w: w.imag > 0, 0.3):
        S = ic.sample(ic.Parts.of(fam), 90.0)
    for h in (0.01, 1.0):
        B = ic._bound(S, h)
        for s in speeds_around(90.0, h, 16):
            assert np.all(np.abs(projected(S, fam, s)) <= B * (1 + 1e-9) + rounding(S, fam))


# --- the Gershgorin radius of an isolated eigenvalue ---------------------------------------


def nearest(family, s, c):
    ev = np.linalg.eigvals(state_matrix(family, s))
    return ev[np.argmin(np.abs(ev - c))]


def true_deviation(S, family, i, rho, k=360):
    """``max |lambda_i(s) - c_i(s)|`` over ``|s - s0| <= rho`` (on the circle: maximum
    modulus principle), by dense eigenvalues."""
    pts = S.s + rho * np.exp(2j * np.pi * np.arange(k) / k)
    return max(abs(nearest(family, s, S.centre(i, s)) - S.centre(i, s)) for s in pts)


def crossing_index(S, omega):
    return int(np.argmin(np.abs(S.w - 1j * omega)))


@pytest.mark.parametrize("rho", [2.0, 10.0, 20.0])
def test_radius_bounds_the_eigenvalue_displacement_on_the_complex_disc(rho):
    fam = two_modes()
    S = ic.sample(ic.Parts.of(fam), 100.0)
    i = crossing_index(S, 100.0)
    t, B = ic._scaling(S, rho, (i,))
    radius = ic._radius(t[:, 1], B, i)
    true = true_deviation(S, fam, i, rho)
    assert true <= radius  # sound
    assert radius <= 1.6 * true  # nearly tight (measured 1.39..1.49)


# --- the crossing certificate --------------------------------------------------------------


def check_crossing_claim(S, family, i, rho, g):
    """What ``crossing_radius`` claims on ``[s0 - rho/2, s0 + rho/2]``, checked directly.

    * the Cauchy step as the module states it, ``min |Re c'| > 2 R / rho`` with the Gershgorin
      radius ``R`` over the disc ``|s - s0| <= rho`` (itself checked against dense eigenvalues
      in :func:`test_radius_bounds_the_eigenvalue_displacement_on_the_complex_disc`), and
      with the true maximum ``max |lambda - c|`` over the disc (dense eigenvalues);
    * ``Re lambda`` is strictly monotone there (401 speeds);
    * one pair crosses: the eigenvalue next to ``c`` has real parts of opposite signs at the
      two ends, of the sign of ``g`` above, and the unstable count changes by 2 once.
    """
    lo, hi = S.s - rho / 2, S.s + rho / 2
    re = np.diff([nearest(family, x, S.centre(i, x)).real for x in np.linspace(lo, hi, 401)])
    assert np.all(re * g > 0)
    ss = np.linspace(lo, hi, 201)
    dc = [(S.centre(i, x + 1e-7 * S.s) - S.centre(i, x - 1e-7 * S.s)).real / (2e-7 * S.s)
          for x in ss]
    t, B = ic._scaling(S, rho, (i,))
    assert min(map(abs, dc)) > 2 * ic._radius(t[:, 1], B, i) / rho
    assert min(map(abs, dc)) > 2 * true_deviation(S, family, i, rho) / rho
    ends = [nearest(family, x, S.centre(i, x)).real for x in (lo, hi)]
    assert ends[0] * g < 0 < ends[1] * g
    counts = [unstable(family, x) for x in ss]
    assert abs(counts[-1] - counts[0]) == 2
    assert sum(a != b for a, b in zip(counts, counts[1:], strict=False)) == 1


@pytest.mark.parametrize("g", [0.02, 0.05])
def test_crossing_radius_where_the_cauchy_estimate_binds(g):
    fam = two_modes(g=g)
    S = ic.sample(ic.Parts.of(fam), 100.0)
    i = crossing_index(S, 100.0)
    rho, slope = ic.crossing_radius(S, i)
    assert slope == pytest.approx(g, rel=1e-9)  # d Re lambda / ds at s*: g, exactly
    check_crossing_claim(S, fam, i, rho, slope)
    # nearly tight: the largest rho for which the Cauchy step holds with the true deviation
    # (bisection on it) is at most 1.7 times the certified one (measured 1.37, 1.54)
    good, bad = rho, 0.5 * S.s
    for _ in range(12):
        mid = 0.5 * (good + bad)
        if abs(g) > 2 * true_deviation(S, fam, i, mid, 180) / mid:
            good = mid
        else:
            bad = mid
    assert good <= 1.7 * rho


@pytest.mark.parametrize("eps, kappa", [(0.001, 0.0025), (0.1, 0.004), (0.05, -0.001)])
def test_crossing_radius_of_a_curved_growth_rate(eps, kappa):
    # growth 0.05 (s - 100) + kappa (s - 100)^2: the slope changes sign at 100 - 0.025/kappa
    # rad/s: with a weak coupling the certified interval stops just short of it; with a
    # strong one both the curvature (var) and the Gershgorin radius limit it
    fam = two_modes(g=0.05, kappa=kappa, eps=eps)
    S = ic.sample(ic.Parts.of(fam), 100.0)
    i = crossing_index(S, 100.0)
    rho, g = ic.crossing_radius(S, i)
    turn = 0.025 / abs(kappa)
    assert rho < 2 * turn
    if eps < 0.01:
        assert rho >= 0.95 * 2 * turn  # measured: 0.987
    check_crossing_claim(S, fam, i, rho, g)


def test_crossing_radius_of_the_paper_brake():
    fam = brakectl.brake_family(brakectl.preset("paper"))
    cs = brakectl.critical_speeds(fam, (1.0, 100.0))
    S = ic.sample(ic.Parts.of(fam), cs[0].speed)
    i = crossing_index(S, 2 * np.pi * cs[0].frequency_hz)
    rho, g = ic.crossing_radius(S, i)
    assert rho > 0.1 * S.s
    check_crossing_claim(S, fam, i, rho, g)


def test_crossing_radius_counts_the_rounding_residual(monkeypatch):
    # the crossing pair is reported on the axis at 110 rad/s (moved left by its growth rate
    # there, 0.094 1/s): the sample believes it crosses at 110, it crosses at 100. Any
    # interval the certificate claims must still hold the true crossing (here none can be
    # proven: rho = 0 is the honest answer)
    fam = two_modes()
    delta = -ic.sample(ic.Parts.of(fam), 110.0).w.real.max()
    with moved_eigenvalues(monkeypatch, lambda w: (w.real > 0), delta):
        S = ic.sample(ic.Parts.of(fam), 110.0)
    i = crossing_index(S, 100.0)
    assert abs(S.w[i].real) < 1e-9  # the sample's (wrong) eigenvalue on the axis
    rho, g = ic.crossing_radius(S, i)
    if rho > 0:
        check_crossing_claim(S, fam, i, rho, g)


# --- clear intervals -------------------------------------------------------------------------


def check_clear(family, s0, h, count):
    """No eigenvalue on the axis for real ``|s - s0| <= h``: the unstable count is ``count``
    at every one of 400 speeds there (both ends included)."""
    assert all(unstable(family, x) == count for x in np.linspace(s0 - h, s0 + h, 400))


@pytest.mark.parametrize("case", ["friction", "coupled", "paper"])
def test_clear_radius_stops_short_of_the_crossing_and_close_to_it(case):
    fam, s0, s_star, tight = {
        # growth a - b/s: the linear prediction plus the 1/speed remainder bound is exact
        "friction": (two_modes(a=5.0, b=50.0, eps=0.0, s_star=10.0), 14.0, 10.0, 0.95),
        "coupled": (two_modes(), 130.0, 100.0, 0.6),
        "paper": (brakectl.brake_family(brakectl.preset("paper")), 9.0, 6.658, 0.6)}[case]
    S = ic.sample(ic.Parts.of(fam), s0)
    h = ic.clear_radius(S, 0.05 * s0)
    check_clear(fam, s0, h, S.count)
    # measured: 0.99 (exact but for the bisection's resolution), 0.67, 0.70 of the distance
    assert tight * abs(s0 - s_star) <= h < abs(s0 - s_star)


@pytest.mark.parametrize("g, s0", [(0.2, 59.8), (0.2, 60.2), (0.05, 60.2)])
def test_clear_radius_next_to_an_exceptional_point(g, s0):
    fam = near_exceptional_point(g)
    S = ic.sample(ic.Parts.of(fam), s0)
    assert len(S.pairs) == 2  # the pair and its conjugate, each one block
    assert min(abs(x) for _, _, x in S.pairs) > 3.9  # strongly non-normal
    h = ic.clear_radius(S, 0.05 * s0)
    check_clear(fam, s0, h, S.count)
    ss = np.linspace(s0 - 0.4 * s0, s0 + 0.4 * s0, 4001)
    dist = min(abs(x - s0) for x in ss if unstable(fam, x) != S.count)
    assert h >= 0.3 * dist  # measured: 0.35..0.65


def test_clear_counts_the_rounding_residual(monkeypatch):
    # the unstable pair reported 1 1/s further right than it is: the true one reaches the
    # axis at 10 rad/s; what the sample believes (growth 1 + 5 - 50/s) would reach it at 8.33
    fam = two_modes(a=5.0, b=50.0, eps=0.0, s_star=10.0)
    with moved_eigenvalues(monkeypatch, lambda w: w.real > 0, 1.0):
        S = ic.sample(ic.Parts.of(fam), 12.0)
    h = ic.clear_radius(S, 0.6)
    check_clear(fam, 12.0, h, S.count)
    assert h > 0.5  # still a useful interval, only shorter


def test_nothing_is_clear_next_to_an_eigenvalue_on_the_axis():
    fam = two_modes(a=5.0, b=50.0, eps=0.0, s_star=10.0)
    S = ic.sample(ic.Parts.of(fam), 10.0)  # the pair exactly on the axis
    assert ic.clear_radius(S, 0.5) == 0.0


# --- Byers' distance test -------------------------------------------------------------------


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_axis_free_against_the_distance_to_the_axis(seed):
    # the distance of A to the nearest matrix with an imaginary eigenvalue is
    # min_omega sigma_min(i omega I - A): a dense frequency grid, refined by golden section
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(6, 6)) - 2.5 * np.eye(6)
    ws = np.linspace(-15, 15, 6001)
    sig = [np.linalg.svd(1j * w * np.eye(6) - A, compute_uv=False)[-1] for w in ws]
    k = int(np.argmin(sig))
    a, b = ws[max(k - 1, 0)], ws[min(k + 1, len(ws) - 1)]
    f = lambda w: np.linalg.svd(1j * w * np.eye(6) - A, compute_uv=False)[-1]  # noqa: E731
    for _ in range(60):
        m1, m2 = a + 0.382 * (b - a), a + 0.618 * (b - a)
        a, b = (a, m2) if f(m1) < f(m2) else (m1, b)
    dist = f(0.5 * (a + b))
    assert ic.axis_free(A, 0.999 * dist)
    assert not ic.axis_free(A, 1.001 * dist)


@pytest.mark.parametrize("case", ["paper", "friction", "curved"])
def test_norm_bound_covers_the_change_of_the_state_matrix(case):
    # the triangle inequality over the 1/speed, speed and speed^2 parts; measured ratios
    # 1.0..1.21 (paper), 1.0..1.08 (friction), 1.03..2.2 (curved: its speed and speed^2
    # parts cancel in part, a growth rate kappa (s - 100)^2)
    fam, tight = {"paper": (brakectl.brake_family(brakectl.preset("paper")), 1.3),
                  "friction": (two_modes(a=5.0, b=50.0), 1.15),
                  "curved": (two_modes(kappa=0.004), 2.4)}[case]
    for a, b in [(1.0, 1.5), (5.0, 9.0), (100.0, 400.0)]:
        bound = ic.Parts.of(fam).norm_bound(a, b)
        change = max(np.linalg.norm(state_matrix(fam, s) - state_matrix(fam, a), 2)
                     for s in np.linspace(a, b, 200))
        assert change <= bound <= tight * change, (a, b, bound / change)


# --- the scan: two crossings close together, refusals ------------------------------------


@pytest.mark.parametrize("gap", [1e-2, 1e-6, 1e-8])
def test_scan_separates_two_crossings_close_together(gap):
    # growth 0.05 (s - 100) of one mode pair, -0.05 (s - 100 - gap) of another (130 rad/s):
    # two crossings gap rad/s apart (down to 1e-10 relative), both found and certified
    f1 = two_modes(g=0.05, eps=0.02)
    f2 = two_modes(g=-0.05, s_star=100.0 + gap, omega=130.0, eps=0.02)
    Z = np.zeros((4, 4))
    A = [np.block([[X, Z], [Z, Y]]) for X, Y in zip(f1.terms, f2.terms, strict=True)]
    fam = StateFamily(*A, states=tuple(f"x{k}" for k in range(8)))
    cs = brakectl.critical_speeds(fam, (60.0, 200.0), method="scan")
    speeds = [c.speed for c in cs.crossings]
    assert speeds == pytest.approx([100.0, 100.0 + gap], rel=1e-13, abs=0)
    assert [c.direction for c in cs.crossings] == ["destabilising", "stabilising"]
    assert cs.unstable_poles == (2, 2)


def test_scan_refuses_an_eigenvalue_that_stays_on_the_axis():
    # an undamped oscillator in a first-order family: on the axis at every speed
    Z = np.zeros((2, 2))
    fam = StateFamily(100.0 * J, Z, Z, Z, states=("x", "y"))
    with pytest.raises(brakectl.CertificationError, match="on or touches the imaginary axis"):
        brakectl.critical_speeds(fam, (1.0, 10.0), method="scan")


def test_undecidable_count_at_the_origin_is_said_so():
    """disk_brake100 near 6924 rad/s: an eigenvalue of size ~5e-5 next to ones of ~1e5 sits at
    the origin, so the sign of its real part is rounding and the unstable count flips with no
    crossing. Reference, independent of the scan: numpy's eigenvalues of the state matrix there
    hold one of relative size below sqrt(eps). The error must say the count is undecidable
    rather than that a crossing was missed."""
    from brakectl.stability.certification import CertificationError

    fam = brakectl.load_model("disk_brake100")
    w = np.linalg.eigvals(fam.state_matrix(6924.1677))
    assert np.abs(w).min() < np.sqrt(np.finfo(float).eps) * np.abs(w).max()
    with pytest.raises(CertificationError, match="not decidable in double precision"):
        brakectl.critical_speeds(fam, (6900, 6950))
