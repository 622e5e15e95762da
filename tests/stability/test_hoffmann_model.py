"""Critical friction of the 2-DOF mode-coupling model against closed forms.

The model is the minimal model of Hoffmann, Fischer, Allgaier & Gaul, "A minimal model for
studying properties of the mode-coupling type instability in friction induced oscillations",
Mech. Res. Commun. 29 (2002) 197-205: a point mass ``m`` pressed onto a belt that moves at
constant speed in ``+x``, held by two oblique springs ``k1``, ``k2`` and touching the belt
through a contact spring ``k3``; Coulomb friction ``mu N`` with the normal force ``N`` of the
contact spring couples the normal motion into the tangential one.

Derivation (written here, not taken from brakectl). ``x`` is the displacement along the belt's
motion, ``y`` the displacement normal to the belt, positive towards the belt. Spring ``i``
lies along the unit vector ``e_i = (cos alpha_i, sin alpha_i)`` (``alpha_i`` measured from
``+x`` to the spring's axis); a displacement ``u = (x, y)`` stretches it by ``e_i . u`` and
it pulls the mass back with ``-k_i e_i (e_i . u)``, a stiffness ``k_i e_i e_i^T``. The contact
spring is compressed by ``y``: the normal force is ``N = N0 + k3 y``, acting on the mass in
``-y``. The belt slides faster than the mass, so friction pulls the mass along ``+x`` with
``mu N = mu N0 + mu k3 y``. About the steady sliding equilibrium the linear equations are

    m x'' + c1 x' + k11 x + (k12 - mu k3) y = 0
    m y'' + c2 y' + k21 x + k22 y           = 0

    k11 = k1 cos^2 a1 + k2 cos^2 a2,   k12 = k21 = k1 cos a1 sin a1 + k2 cos a2 sin a2,
    k22 = k1 sin^2 a1 + k2 sin^2 a2 + k3,

the paper's eq. with ``K = [[k11, k12 - mu k3], [k21, k22]]`` (the friction term makes ``K``
non-symmetric, circulatory). ``c1``, ``c2`` are dashpots along ``x`` and ``y`` (the paper's
model is undamped; the damping here is how Hoffmann & Gaul 2003, ZAMM 83:524-534, study its
effect): ``C = diag(c1, c2)``.

Closed forms (derived here). With ``M = m I`` and ``C = diag(c1, c2)`` the characteristic
polynomial ``det(lambda^2 M + lambda C + K) = a4 l^4 + a3 l^3 + a2 l^2 + a1 l + a0`` has

    a4 = m^2,   a3 = m (c1 + c2),   a2 = m (k11 + k22) + c1 c2,
    a1 = c1 k22 + c2 k11,           a0 = k11 k22 - k21 (k12 - mu k3),

only ``a0`` depending on ``mu``. *Undamped*: the polynomial is quadratic in ``L = l^2``,
``m^2 L^2 + m (k11 + k22) L + a0``; the two eigenfrequencies coalesce where its discriminant
``(k11 + k22)^2 - 4 a0`` vanishes, i.e. at

    mu0 = ((k11 - k22)^2 + 4 k12 k21) / (4 k3 k21),   omega^2 = (k11 + k22) / (2 m),

beyond which ``L`` is complex and one pole of each pair has a positive real part.
*Damped*: a pair crosses the imaginary axis where the Hurwitz determinant
``D3 = a1 a2 a3 - a0 a3^2 - a1^2 a4`` vanishes (Routh-Hurwitz for the quartic), with
``omega^2 = a1 / a3``; D3 is affine in ``mu`` (through ``a0``) with slope ``-k3 k21 a3^2 < 0``,
so the one root

    mu* = (a1 a2 / a3 - a1^2 a4 / a3^2 - k11 k22 + k12 k21) / (k3 k21)

is destabilising. With ``c1 = c2 = c`` (mass-proportional damping) ``mu* > mu0`` and
``mu* -> mu0`` as ``c -> 0``; with ``c1 != c2`` the limit of ``mu*`` as the damping vanishes
is below ``mu0``: small damping lowers the threshold (the destabilisation paradox of
mode-coupling instability, Hoffmann & Gaul 2003).
"""

from __future__ import annotations

import json
import math
from fractions import Fraction as F
from pathlib import Path

import numpy as np
import pytest
from exact_sweep import lagrange, real_roots, trim

import brakectl
from brakectl.cli import main

# Values chosen here (the paper's are dimensionless): a 1 kg mass, springs of 1e6 N/m.
M_KG = 1.0
K1, K2, K3 = 1.2e6, 0.8e6, 1.0e6           # N/m
A1, A2 = math.radians(30.0), math.radians(135.0)
NOMINAL_FRICTION = 0.3

K11 = K1 * math.cos(A1) ** 2 + K2 * math.cos(A2) ** 2
K12 = K1 * math.cos(A1) * math.sin(A1) + K2 * math.cos(A2) * math.sin(A2)
K21 = K12
K22 = K1 * math.sin(A1) ** 2 + K2 * math.sin(A2) ** 2 + K3

RTOL = 1e-12
"""Relative tolerance on the critical friction and frequency (the 2-DOF Hurwitz path achieves
about 2e-14)."""


def mu_undamped() -> float:
    """Coalescence of the two eigenfrequencies (module docstring)."""
    return ((K11 - K22) ** 2 + 4 * K12 * K21) / (4 * K3 * K21)


def hurwitz_coefficients(c1: float, c2: float, mu: float) -> tuple:
    """``(a0, a1, a2, a3, a4)`` of ``det(l^2 M + l C + K(mu))``, expanded by hand."""
    m = M_KG
    return (K11 * K22 - K21 * (K12 - mu * K3), c1 * K22 + c2 * K11,
            m * (K11 + K22) + c1 * c2, m * (c1 + c2), m * m)


def mu_damped(c1: float, c2: float) -> tuple[float, float]:
    """``(mu*, omega)``: root of the Hurwitz determinant D3 (affine in mu) and the
    crossing's angular frequency ``sqrt(a1 / a3)``."""
    _, a1, a2, a3, a4 = hurwitz_coefficients(c1, c2, 0.0)
    a0_star = a1 * a2 / a3 - a1 * a1 * a4 / (a3 * a3)
    return (a0_star - K11 * K22 + K12 * K21) / (K3 * K21), math.sqrt(a1 / a3)


def write_model(folder: Path, c1: float, c2: float) -> Path:
    """The model as a brakectl model file: ``K0 = K(0) + friction * Kf``."""
    K = np.array([[K11, K12], [K21, K22]])
    Kf = np.array([[0.0, -K3], [0.0, 0.0]])
    M = M_KG * np.eye(2)
    C = np.diag([c1, c2])
    for name, a in (("M", M), ("C", C), ("K", K), ("Kf", Kf)):
        np.save(folder / f"{name}.npy", a)
    damping = 'C0 = "C.npy"\n' if (c1 or c2) else ""
    path = folder / "hoffmann.toml"
    path.write_text('name = "hoffmann"\ndofs = ["x", "y"]\n'
                    f"[parameters]\nfriction = {NOMINAL_FRICTION!r}\n"
                    '[matrices]\nM = "M.npy"\n' + damping
                    + 'K0 = ["K.npy", { file = "Kf.npy", times = "friction" }]\n')
    return path


def state_matrix(c1: float, c2: float, mu: float) -> np.ndarray:
    """First-order form of the hand-written model (for numpy's eigenvalues)."""
    K = np.array([[K11, K12 - mu * K3], [K21, K22]])
    C = np.diag([c1, c2])
    return np.block([[np.zeros((2, 2)), np.eye(2)], [-K / M_KG, -C / M_KG]])


# Damping cases: (c1, c2) in N s/m, 2e-3 .. 4e-2 of sqrt(k m) = 1e3 N s/m.
PROPORTIONAL = (20.0, 20.0)
PARADOX = (2.0, 40.0)


def test_closed_forms_against_numpy_eigenvalues():
    """The closed forms themselves, against LAPACK's eigenvalues of the hand-built state
    matrix: purely imaginary spectrum below mu0, a pole in the right half-plane above; the
    damped root of D3 separates stable from unstable and has the predicted frequency."""
    mu0 = mu_undamped()
    assert 0.3 < mu0 < 2.0
    below = np.linalg.eigvals(state_matrix(0.0, 0.0, mu0 * (1 - 1e-6)))
    above = np.linalg.eigvals(state_matrix(0.0, 0.0, mu0 * (1 + 1e-6)))
    omega0 = math.sqrt((K11 + K22) / (2 * M_KG))
    assert np.max(np.abs(below.real)) < 1e-12 * omega0
    # just above: l^2 = -omega0^2 + i eta, eta = sqrt(k3 k21 (mu - mu0)) / m, Re l = eta / 2 omega0
    growth = math.sqrt(K3 * K21 * mu0 * 1e-6) / M_KG / (2 * omega0)
    assert np.max(above.real) == pytest.approx(growth, rel=1e-5)
    assert np.abs(above.imag) == pytest.approx(omega0, rel=1e-8)  # + O(eta^2)
    for c1, c2 in (PROPORTIONAL, PARADOX):
        mu, omega = mu_damped(c1, c2)
        lo = np.linalg.eigvals(state_matrix(c1, c2, mu * (1 - 1e-7)))
        hi = np.linalg.eigvals(state_matrix(c1, c2, mu * (1 + 1e-7)))
        at = np.linalg.eigvals(state_matrix(c1, c2, mu))
        assert np.max(lo.real) < 0 < np.max(hi.real)
        top = at[np.argmax(at.real)]
        assert abs(abs(top.imag) - omega) < 1e-9 * omega
    # the two damped thresholds lie on either side of the undamped one
    assert mu_damped(*PROPORTIONAL)[0] > mu0 * (1 + 1e-4)
    assert mu_damped(*PARADOX)[0] < mu0 * (1 - 1e-2)


@pytest.mark.parametrize("damping", [PROPORTIONAL, PARADOX], ids=["proportional", "paradox"])
def test_damped_critical_friction(tmp_path, damping):
    """``critical_values`` in the model file's factor ``friction`` against the root of the
    Hurwitz determinant (module docstring): one destabilising crossing at ``mu*`` with
    frequency ``sqrt(a1/a3) / 2 pi``, stable at 0 and unstable (one pair) at 2."""
    mu, omega = mu_damped(*damping)
    model = brakectl.load_model(write_model(tmp_path, *damping))
    cv = brakectl.critical_values(model, "friction", (0, 2))
    assert len(cv) == 1
    (c,) = cv
    assert c.direction == "destabilising"
    assert c.value == pytest.approx(mu, rel=RTOL)
    assert c.frequency_hz == pytest.approx(omega / (2 * math.pi), rel=RTOL)
    assert cv.critical_value == pytest.approx(mu, rel=RTOL)
    assert tuple(cv.unstable_poles) == (0, 2)


def test_paradox_is_below_the_undamped_threshold_and_proportional_above(tmp_path):
    """The damped thresholds bracket the undamped coalescence mu0 as the closed forms say:
    with c1 != c2 brakectl's critical friction is below mu0, with c1 = c2 above it."""
    mu0 = mu_undamped()
    found = {}
    for label, damping in (("proportional", PROPORTIONAL), ("paradox", PARADOX)):
        folder = tmp_path / label
        folder.mkdir()
        model = brakectl.load_model(write_model(folder, *damping))
        found[label] = brakectl.critical_values(model, "friction", (0, 2)).critical_value
    assert found["paradox"] < mu0 * (1 - 1e-2)
    assert found["proportional"] > mu0 * (1 + 1e-4)


def test_vanishing_proportional_damping_tends_to_the_coalescence(tmp_path):
    """With mass-proportional damping ``c`` the threshold is ``mu0 + O(c^2)``: at
    ``c = 3e-3 N s/m`` (3e-6 of critical) it is mu0 to 3e-10, so brakectl's critical friction
    of the nearly undamped model checks the undamped closed form (coalescence) too."""
    mu0 = mu_undamped()
    c = 3e-3
    mu, _ = mu_damped(c, c)
    assert 0 < mu - mu0 < 3e-10 * mu0
    model = brakectl.load_model(write_model(tmp_path, c, c))
    cv = brakectl.critical_values(model, "friction", (0, 2))
    assert cv.critical_value == pytest.approx(mu, rel=RTOL)
    assert cv.critical_value == pytest.approx(mu0, rel=1e-9)
    assert cv[0].frequency_hz == pytest.approx(
        math.sqrt((K11 + K22) / (2 * M_KG)) / (2 * math.pi), rel=1e-9)


def test_undamped_model(tmp_path):
    """The undamped model (no damping term): its poles sit on the imaginary axis below mu0,
    so no crossing is isolated. brakectl either gives the coalescence ``mu0`` (the closed
    form) or refuses in one line naming the missing damping -- never another number."""
    model = brakectl.load_model(write_model(tmp_path, 0.0, 0.0))
    try:
        cv = brakectl.critical_values(model, "friction", (0, 2))
    except (ValueError, brakectl.CertificationError) as exc:
        assert "\n" not in str(exc) and "damping" in str(exc)
        return
    assert cv.critical_value == pytest.approx(mu_undamped(), rel=RTOL)


def test_speed_is_refused_or_ignored_for_a_speed_independent_model(tmp_path):
    """The model does not depend on the speed: ``speed=`` is refused with a one-line
    ``ValueError`` or ignored (the same critical friction, the JSON speed null)."""
    mu, _ = mu_damped(*PARADOX)
    model = brakectl.load_model(write_model(tmp_path, *PARADOX))
    try:
        cv = brakectl.critical_values(model, "friction", (0, 2), speed=10.0)
    except ValueError as exc:
        assert "\n" not in str(exc) and "speed" in str(exc)
        return
    assert cv.critical_value == pytest.approx(mu, rel=RTOL)
    assert cv.to_dict()["speed"] is None


def test_cli_critical_value_json(tmp_path, capsys):
    """``brakectl critical-value --model FILE --vary friction=0:2 --json``: the issue's JSON
    keys, ``speed`` null (speed-independent model) and the closed-form critical friction."""
    mu, omega = mu_damped(*PARADOX)
    path = write_model(tmp_path, *PARADOX)
    rc = main(["critical-value", "--model", str(path), "--vary", "friction=0:2", "--json"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    obj = json.loads(out)
    assert set(obj) == {"name", "unit", "speed", "method", "value_range", "critical_value",
                        "unstable_poles", "crossings", "summary"}
    assert obj["name"] == "friction"
    assert obj["speed"] is None
    assert obj["value_range"] == [0.0, 2.0]
    assert obj["critical_value"] == pytest.approx(mu, rel=RTOL)
    assert obj["unstable_poles"] == [0, 2]
    assert len(obj["crossings"]) == 1
    (c,) = obj["crossings"]
    assert set(c) >= {"value", "direction", "frequency_hz"}
    assert c["direction"] == "destabilising"
    assert c["value"] == pytest.approx(mu, rel=RTOL)
    assert c["frequency_hz"] == pytest.approx(omega / (2 * math.pi), rel=RTOL)
    assert isinstance(obj["summary"], str) and obj["summary"]


def test_from_terms_family_matches_the_model_file(tmp_path):
    """The same model built with ``SpeedFamily.from_terms`` (no file) gives the same
    closed-form critical friction."""
    mu, _ = mu_damped(*PARADOX)
    fam = brakectl.SpeedFamily.from_terms(
        {"M": M_KG * np.eye(2), "C0": np.diag(PARADOX),
         "K0": np.array([[K11, K12], [K21, K22]])},
        {"friction": {"K0": np.array([[0.0, -K3], [0.0, 0.0]])}},
        {"friction": NOMINAL_FRICTION})
    cv = brakectl.critical_values(fam, "friction", (0, 2))
    assert cv.critical_value == pytest.approx(mu, rel=RTOL)


# -- products of named factors: the contact pressure scales k3 and the friction term ------
#
# With a pressure factor ``p`` scaling the contact stiffness (``k3 -> p k3``, as a higher
# pad pressure stiffens the contact), the model file holds
#     K0 = K_springs + p * K3n + friction * p * Kf,   K3n = [[0, 0], [0, k3]],
#     Kf = [[0, -k3], [0, 0]]   (times = ["friction", "pressure"]),
# and every closed form above holds with ``k3 -> p k3``. Swept in ``p`` at fixed friction,
# ``k22 = k22s + p k3`` enters ``a1, a2, a0``: ``D3`` is a quadratic in ``p``, found exactly
# here (Fractions, three points) and solved exactly (Sturm bisection, ``exact_sweep``).


def write_pressure_model(folder: Path, c1: float, c2: float, square: bool = False) -> Path:
    """``times = ["friction", "pressure"]`` on the friction term (or, with ``square``,
    ``["friction", "friction"]``: a friction coupling ``mu^2 k3``)."""
    Ks = np.array([[K11, K12], [K21, K22 - K3]])
    np.save(folder / "M.npy", M_KG * np.eye(2))
    np.save(folder / "C.npy", np.diag([c1, c2]))
    np.save(folder / "Ks.npy", Ks)
    np.save(folder / "K3n.npy", np.array([[0.0, 0.0], [0.0, K3]]))
    np.save(folder / "Kf.npy", np.array([[0.0, -K3], [0.0, 0.0]]))
    times = '["friction", "friction"]' if square else '["friction", "pressure"]'
    path = folder / "hoffmann_p.toml"
    path.write_text('name = "hoffmann_p"\n[parameters]\nfriction = 0.3\npressure = 1.0\n'
                    '[matrices]\nM = "M.npy"\nC0 = "C.npy"\n'
                    'K0 = ["Ks.npy", { file = "K3n.npy", times = "pressure" }, '
                    f'{{ file = "Kf.npy", times = {times} }}]\n')
    return path


def exact_d3(c1, c2, mu, p):
    """``D3`` of the pressure model, exact (Fractions), from the coefficients above."""
    m, c1, c2, mu, p, k3 = F(M_KG), F(c1), F(c2), F(mu), F(p), F(K3)
    k11, k12, k21 = F(K11), F(K12), F(K21)
    k22 = F(K22) - k3 + p * k3
    a4, a3, a2 = m * m, m * (c1 + c2), m * (k11 + k22) + c1 * c2
    a1, a0 = c1 * k22 + c2 * k11, k11 * k22 - k21 * (k12 - mu * p * k3)
    return a1 * a2 * a3 - a0 * a3 * a3 - a1 * a1 * a4


def test_product_factor_rescales_the_critical_friction(tmp_path):
    """At pressure ``p`` the critical friction is the closed form with ``k3 -> p k3``: the
    root of ``D3``, affine in mu, found exactly from two points."""
    model = brakectl.load_model(write_pressure_model(tmp_path, *PARADOX))
    for p in (0.5, 1.0, 1.5):
        d_0, d_1 = exact_d3(*PARADOX, 0, p), exact_d3(*PARADOX, 1, p)
        mu = float(-d_0 / (d_1 - d_0))
        cv = brakectl.critical_values(model.with_value("pressure", p), "friction", (0, 2))
        assert cv.critical_value == pytest.approx(mu, rel=RTOL), p
        if p == 1.0:
            assert mu == pytest.approx(mu_damped(*PARADOX)[0], rel=1e-14)


def test_critical_pressure_at_fixed_friction(tmp_path):
    """Swept in the factor ``pressure`` (which scales two terms, one of them a product with
    ``friction``): the crossings are the roots of the exact quadratic ``D3(p)``."""
    friction = 0.5
    model = brakectl.load_model(write_pressure_model(tmp_path, *PARADOX))
    xs = [F(0), F(1), F(2), F(3)]
    poly = trim(lagrange(xs, [exact_d3(*PARADOX, friction, x) for x in xs]))
    assert len(poly) == 3  # a quadratic in p
    roots = real_roots(poly, F(1, 10), F(5))
    assert len(roots) == 2  # a stiffer contact first couples the modes, then parts them
    # a0..a4 > 0 throughout, so the model is stable exactly where D3 > 0
    stable = [exact_d3(*PARADOX, friction, x) > 0 for x in (F(1, 10), sum(roots) / 2, F(5))]
    assert stable == [True, False, True]
    cv = brakectl.critical_values(model.with_value("friction", friction), "pressure", (0.1, 5))
    assert [c.direction for c in cv] == ["destabilising", "stabilising"]
    assert [c.value for c in cv] == pytest.approx([float(r) for r in roots], rel=RTOL)
    assert tuple(cv.unstable_poles) == (0, 0)


def test_factor_named_twice_is_quadratic(tmp_path):
    """``times = ["friction", "friction"]``: the coupling is ``mu^2 k3``, so the critical
    friction is the square root of the closed form's."""
    mu, omega = mu_damped(*PARADOX)
    model = brakectl.load_model(write_pressure_model(tmp_path, *PARADOX, square=True))
    cv = brakectl.critical_values(model, "friction", (0, 2))
    assert len(cv) == 1
    assert cv[0].direction == "destabilising"
    assert cv.critical_value == pytest.approx(math.sqrt(mu), rel=RTOL)
    assert cv[0].frequency_hz == pytest.approx(omega / (2 * math.pi), rel=RTOL)


def test_chart_of_friction_and_pressure_is_the_closed_form(tmp_path):
    """``stability_chart`` over friction x pressure (a speed-independent model, no speed):
    every curve point satisfies ``D3(mu, p) = 0``, i.e. ``mu = mu*(p)``, the root of the
    affine ``D3`` in mu (exact, Fractions), at ``sqrt(a1 / a3) / 2 pi`` Hz. The curve is
    U-shaped in mu (a fold: a line of fixed friction 0.5 meets it twice, at the two roots of
    the quadratic ``D3(p)``), one component from the edge p = 0.2 to the edge p = 3."""
    model = brakectl.load_model(write_pressure_model(tmp_path, *PARADOX))
    ch = brakectl.stability_chart(model, ("friction", 0.0, 2.0), ("pressure", 0.2, 3.0))
    assert ch.speed is None
    assert len(ch.curves) == 1
    (c,) = ch.curves
    worst = 0.0
    for mu, p, f in zip(c.x, c.y, c.frequency_hz, strict=True):
        d_0, d_1 = exact_d3(*PARADOX, 0, p), exact_d3(*PARADOX, 1, p)
        worst = max(worst, abs(float(-d_0 / (d_1 - d_0)) / mu - 1))
        k22 = K22 - K3 + p * K3
        omega = math.sqrt((PARADOX[0] * k22 + PARADOX[1] * K11) / (M_KG * sum(PARADOX)))
        assert f == pytest.approx(omega / (2 * math.pi), rel=1e-12)
    assert worst <= 1e-12
    assert (float(c.y.min()), float(c.y.max())) == pytest.approx((0.2, 3.0), rel=1e-12)
    fold = int(np.argmin(c.x))  # traced through the fold in friction
    assert 0 < fold < len(c.x) - 1
    assert c.x[0] > c.x[fold] < c.x[-1]
    # regions: stable below the curve (small friction), one unstable pair above it
    assert sorted(r.unstable_poles for r in ch.regions) == [0, 2]
    for r in ch.regions:
        d = exact_d3(*PARADOX, r.x, r.y)
        assert r.unstable_poles == (0 if d > 0 else 2)
