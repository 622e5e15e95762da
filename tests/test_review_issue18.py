"""Outside review of issue 18 (critical values in any parameter, the new speed terms, product
factors, complex matrices): models written by the reviewer, each answer checked against a
reference that does not go through brakectl.

References (all independent of the code under test):

* numpy eigenvalues of state matrices assembled HERE from the matrices the test writes
  (``_state``), on a grid of the parameter, each count change located by ``brentq`` on the
  real part of the eigenvalue that crosses (a different algorithm from the certified scan
  and from the Hurwitz polynomial);
* closed forms derived here: the damped 2-DOF mode-coupling model (``_hoffmann_mu``) and the
  Jeffcott rotor with internal damping, ``Omega = omega_n (1 + c_e / c_i)`` (Genta,
  "Dynamics of Rotating Systems", Springer 2005, rotating damping);
* the slope ``d Re(lambda) / d value`` at a crossing from a central difference of numpy
  eigenvalues.

Tolerances are set just above what was measured on main at ff821cf (given at each).
Tests marked ``xfail(strict=True)`` pin defects found by the review (review/REPORT18.md on
branch review18): they fail today and will report XPASS, failing the suite, once fixed, so the
mark must be removed then.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

import brakectl
from brakectl.cli import main

J = np.array([[0.0, 1.0], [-1.0, 0.0]])


# --- models of the reviewer -------------------------------------------------------------------

def _fe4():
    """4-DOF chain (ground-1-2-3-4-ground), Rayleigh damping, a non-symmetric friction
    stiffness coupling DOF 1-3 and 2-4 (mode coupling)."""
    m = np.array([1.0, 1.5, 0.8, 1.2])
    k = [4.0e6, 2.0e6, 3.0e6, 1.5e6, 2.5e6]
    K = np.zeros((4, 4))
    for i in range(4):
        K[i, i] += k[i] + k[i + 1]
        if i < 3:
            K[i, i + 1] -= k[i + 1]
            K[i + 1, i] -= k[i + 1]
    M = np.diag(m)
    C = 2e-6 * K + 5.0 * M
    KF = np.zeros((4, 4))
    KF[0, 2], KF[2, 0] = 1.2e6, -0.36e6
    KF[1, 3], KF[3, 1] = 0.8e6, -0.16e6
    return M, C, K, KF


HOFF = {"m": 1.0, "k1": 1.0e4, "k2": 2.0e4, "k3": 5.0e3, "kn": 1.0e4, "c": 20.0}


def _hoffmann():
    """x1 tangential, x2 normal; friction force mu kn x2 on x1 (circulatory)."""
    p = HOFF
    M = p["m"] * np.eye(2)
    K = np.array([[p["k1"] + p["k3"], -p["k3"]], [-p["k3"], p["k2"] + p["k3"]]])
    KF = np.array([[0.0, p["kn"]], [0.0, 0.0]])
    return M, p["c"] * np.eye(2), K, KF


def _hoffmann_mu() -> float:
    """Critical friction of ``m x'' + c x' + (K + mu KF) x = 0`` with ``M = m I``, ``C = c I``.

    The eigenvalues of ``K(mu)/m`` are ``a +- i b`` with ``a = tr/2m``, ``b^2 = det/m^2 -
    a^2``, ``det = (k1 + k3)(k2 + k3) - k3 (k3 - mu kn)``. For each, ``lambda^2 + (c/m)
    lambda + (a + i b) = 0`` has a root ``i omega`` iff ``omega^2 = a`` and ``(c/m) omega =
    -b``: ``b^2 = (c/m)^2 a``. With ``m = 1``: ``mu kn k3 - (k1 - k2)^2/4 - k3^2 = c^2 (k1 + k2
    + 2 k3)/2``."""
    p = HOFF
    assert p["m"] == 1.0
    return ((p["k1"] - p["k2"]) ** 2 / 4 + p["k3"] ** 2
            + p["c"] ** 2 * (p["k1"] + p["k2"] + 2 * p["k3"]) / 2) / (p["kn"] * p["k3"])


def _state(M, C, K):
    n = M.shape[0]
    Mi = np.linalg.inv(M)
    return np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ K, -Mi @ C]])


def _eigs(assemble, x):
    return np.linalg.eigvals(_state(*assemble(x)))


def _reference(assemble, lo, hi, n=2001):
    """``([(value, signed count change)], count at lo, count at hi)`` by numpy + brentq."""
    grid = np.linspace(lo, hi, n)
    counts = [int(np.sum(_eigs(assemble, x).real > 0)) for x in grid]
    out = []
    for a, b, ca, cb in zip(grid[:-1], grid[1:], counts[:-1], counts[1:], strict=True):
        if ca == cb:
            continue
        z = _eigs(assemble, a)
        z = z[np.argmin(np.abs(z.real))]  # the pole that crosses: nearest the axis at a

        def f(x, z=z):
            w = _eigs(assemble, x)
            return float(w[np.argmin(np.abs(w - z))].real)

        out.append((brentq(f, a, b, xtol=1e-15, rtol=1e-15, maxiter=200), cb - ca))
    return out, counts[0], counts[-1]


def _slope(assemble, v, z, h):
    """``d Re(lambda)/d v`` of the eigenvalue near ``z`` (central difference)."""
    def re(x):
        w = _eigs(assemble, x)
        return float(w[np.argmin(np.abs(w - z))].real)
    return (re(v + h) - re(v - h)) / (2 * h)


@pytest.fixture
def files(tmp_path):
    M, C, K, KF = _fe4()
    for name, X in {"M": M, "C": C, "K": K, "KF": KF, "Kh": K * (1 + 0.02j)}.items():
        np.save(tmp_path / f"{name}.npy", X)
    Mh, Ch, Kh, KFh = _hoffmann()
    np.savez(tmp_path / "hoff.npz", M=Mh, C=Ch, K=Kh, KF=KFh, Kc=Kh * (1 + 1e-2j))
    once, twice, both = '"friction"', '["friction", "friction"]', '["friction", "pressure"]'
    models = {  # name: (mass, damping, stiffness, friction term, its times)
        "fe4": ("M.npy", "C.npy", "K.npy", "KF.npy", once),
        "prod": ("M.npy", "C.npy", "K.npy", "KF.npy", both),
        "square": ("M.npy", "C.npy", "K.npy", "KF.npy", twice),
        "hyst": ("M.npy", "C.npy", "Kh.npy", "KF.npy", once),
        "hoff": ("hoff.npz:M", "hoff.npz:C", "hoff.npz:K", "hoff.npz:KF", once),
        "hoff_complex": ("hoff.npz:M", "hoff.npz:C", "hoff.npz:Kc", "hoff.npz:KF", once),
        "hoff_square": ("hoff.npz:M", "hoff.npz:C", "hoff.npz:K", "hoff.npz:KF", twice),
    }
    for name, (m, c, k, kf, times) in models.items():
        extra = "pressure = 1.0\n" if times == both else ""
        (tmp_path / f"{name}.toml").write_text(
            f'[parameters]\nfriction = 0.3\n{extra}[matrices]\nM = "{m}"\nC0 = "{c}"\n'
            f'K0 = ["{k}", {{ file = "{kf}", times = {times} }}]\n')
    return tmp_path


# --- critical values on the reviewer's models -------------------------------------------------

@pytest.mark.parametrize("lo", [0.0, -2.0, 0.5])
def test_fe_brake_critical_friction_against_numpy_brentq(files, lo):
    """4-DOF speed-independent FE-like brake: the scan on the exact affine family, ranges
    from 0, through 0 (shifted variable) and above 0, against numpy + brentq. Measured
    (ff821cf): 2.6e-15 relative; the slope 3e-8 relative to the central difference."""
    M, C, K, KF = _fe4()

    def asm(f):
        return M, C, K + f * KF

    cv = brakectl.critical_values(brakectl.load_model(files / "fe4.toml"), "friction",
                                  (lo, 2.0))
    ref, n0, n1 = _reference(asm, lo, 2.0)
    assert cv.unstable_poles == (n0, n1)
    assert [c.poles * (1 if c.direction == "destabilising" else -1) for c in cv] == \
        [d for _, d in ref]
    for c, (v, _) in zip(cv, ref, strict=True):
        assert c.value == pytest.approx(v, rel=1e-12)
        w = _eigs(asm, v)
        z = w[np.argmin(np.abs(w.real))]
        assert c.frequency_hz == pytest.approx(abs(z.imag) / (2 * math.pi), rel=1e-10)
        assert c.growth_slope == pytest.approx(_slope(asm, v, z, 1e-6), rel=1e-6)
    assert cv.speed is None and cv.method == "scan"


def test_product_of_factors_two_destabilising_crossings_and_the_critical_value(files):
    """``times = ["friction", "pressure"]`` at pressure = 2 (``with_value`` and ``--set``):
    the friction term doubles, two pairs go unstable; ``critical_value`` is the FIRST
    destabilising value (numpy + brentq), and the CSV growth slope is the slope of numpy's
    eigenvalue (scan path with scale 2). Measured: values 5e-15, slopes 1e-8 relative."""
    M, C, K, KF = _fe4()

    def asm(f):
        return M, C, K + 2.0 * f * KF

    model = brakectl.load_model(files / "prod.toml").with_value("pressure", 2.0)
    cv = brakectl.critical_values(model, "friction", (0.0, 2.0))
    ref, n0, n1 = _reference(asm, 0.0, 2.0)
    assert [d for _, d in ref] == [2, 2] and cv.unstable_poles == (n0, n1) == (0, 4)
    assert [c.value for c in cv] == pytest.approx([v for v, _ in ref], rel=1e-12)
    assert cv.critical_value == pytest.approx(ref[0][0], rel=1e-12)
    for c, (v, _) in zip(cv, ref, strict=True):
        w = _eigs(asm, v)
        z = w[np.argmin(np.abs(w.real))]
        assert c.growth_slope == pytest.approx(_slope(asm, v, z, 1e-6), rel=1e-6)
    # the same through the product: pressure swept at friction = 0.6 crosses at p = v/0.6 * 2
    cvp = brakectl.critical_values(brakectl.load_model(files / "prod.toml")
                                   .with_value("friction", 0.6), "pressure", (0.5, 6.0))
    assert [c.value for c in cvp] == pytest.approx([2 * v / 0.6 for v, _ in ref], rel=1e-12)


def test_cli_set_pressure_gives_the_product(files, capsys):
    import json

    assert main(["critical-value", "--model", str(files / "prod.toml"), "--vary",
                 "friction=0:2", "--set", "pressure=2", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    M, C, K, KF = _fe4()
    ref, _, _ = _reference(lambda f: (M, C, K + 2.0 * f * KF), 0.0, 2.0)
    assert d["speed"] is None and d["unstable_poles"] == [0, 4]
    assert d["critical_value"] == pytest.approx(ref[0][0], rel=1e-12)


def test_damped_mode_coupling_model_against_its_closed_form(files):
    """2-DOF (the Hurwitz path in the factor): ``mu_c`` of ``_hoffmann_mu`` (1.16); the
    crossing frequency ``sqrt(a)/2 pi``. Measured: 1.4e-15 relative."""
    cv = brakectl.critical_values(brakectl.load_model(files / "hoff.toml"), "friction",
                                  (0.0, 2.0))
    assert cv.method == "hurwitz" and cv.unstable_poles == (0, 2)
    (c,) = cv
    assert c.value == pytest.approx(_hoffmann_mu(), rel=1e-13)
    p = HOFF
    assert c.frequency_hz == pytest.approx(
        math.sqrt((p["k1"] + p["k2"] + 2 * p["k3"]) / 2) / (2 * math.pi), rel=1e-12)
    M, C, K, KF = _hoffmann()
    w = _eigs(lambda f: (M, C, K + f * KF), c.value)
    z = w[np.argmin(np.abs(w.real))]
    assert c.growth_slope == pytest.approx(
        _slope(lambda f: (M, C, K + f * KF), c.value, z, 1e-7), rel=1e-6)


def test_a_factor_given_twice_enters_squared_in_a_two_dof_sweep(files):
    """``times = ["friction", "friction"]``: the critical friction is ``sqrt(mu_c)``."""
    cv = brakectl.critical_values(brakectl.load_model(files / "hoff_square.toml"), "friction",
                                  (0.0, 2.0))
    (c,) = cv
    assert c.value == pytest.approx(math.sqrt(_hoffmann_mu()), rel=1e-13)


def test_a_factor_given_twice_enters_squared_in_a_larger_model(files):
    M, C, K, KF = _fe4()
    ref, n0, n1 = _reference(lambda f: (M, C, K + f * f * KF), 0.0, 2.0)
    cv = brakectl.critical_values(brakectl.load_model(files / "square.toml"), "friction",
                                  (0.0, 2.0))
    assert cv.unstable_poles == (n0, n1)
    assert [c.value for c in cv] == pytest.approx([v for v, _ in ref], rel=1e-12)
    assert cv.critical_value == pytest.approx(math.sqrt(1.7166522168341753), rel=1e-12)


# --- the rotor with internal damping from a TOML ``speed`` term ------------------------------

@pytest.mark.parametrize("n3", [False, True], ids=["2-DOF", "3-DOF"])
def test_rotor_speed_term_in_toml_threshold_and_critical_value_speed(tmp_path, n3):
    """``K0 = [K, { file = Kr, speed = 1 }]`` with ``Kr = c_i J``: the threshold speed of
    internal damping (closed form). The 3-DOF variant (a decoupled housing DOF) takes the
    scan; the 2-DOF one the Hurwitz count. Also ``speed = -1`` and ``speed = 2`` land in
    ``Km1`` and ``K2`` (checked on the family's matrices). Measured: 2e-16."""
    m, k, c_e, c_i = 2.0, 8.0e4, 3.0, 12.0
    M, C, K, Kr = m * np.eye(2), (c_e + c_i) * np.eye(2), k * np.eye(2), c_i * J
    if n3:
        M, C, K = np.diag([m, m, 1.0]), np.diag([c_e + c_i, c_e + c_i, 4.0]), \
            np.diag([k, k, 3e5])
        Kr = np.pad(Kr, ((0, 1), (0, 1)))
    np.savez(tmp_path / "r.npz", M=M, C=C, K=K, Kr=Kr, Z=np.zeros_like(M))
    (tmp_path / "r.toml").write_text(
        '[matrices]\nM = "r.npz:M"\nC0 = "r.npz:C"\nK0 = ["r.npz:K", { file = "r.npz:Kr", '
        'speed = 1 }]\n')
    fam = brakectl.load_model(tmp_path / "r.toml")
    np.testing.assert_array_equal(fam.K1, Kr)
    np.testing.assert_array_equal(fam.K0, K)
    threshold = math.sqrt(k / m) * (1 + c_e / c_i)
    cs = brakectl.critical_speeds(fam, (1.0, 2000.0))
    assert not cs.to_dict().get("speed_independent", False)
    (c,) = cs
    assert c.speed == pytest.approx(threshold, rel=1e-12)
    assert c.direction == "destabilising"
    cv = brakectl.critical_values(fam, "speed", (1.0, 2000.0))
    assert cv.critical_value == pytest.approx(threshold, rel=1e-12)
    (tmp_path / "p.toml").write_text(
        '[matrices]\nM = "r.npz:M"\nC0 = "r.npz:C"\nK0 = ["r.npz:K", { file = "r.npz:Kr", '
        'speed = -1 }, { file = "r.npz:C", speed = 2 }]\n')
    other = brakectl.load_model(tmp_path / "p.toml")
    np.testing.assert_array_equal(other.Km1, Kr)
    np.testing.assert_array_equal(other.K2, C)
    assert not np.any(other.K1)


# --- complex (hysteretic) matrices under a factor sweep --------------------------------------

def test_hysteretic_fe_brake_friction_sweep_against_numpy(files):
    """``K (1 + 0.02 i)``: the backward branches are unstable at friction = 0 (4 poles), the
    counts and each single-pole crossing against numpy + brentq. Measured: 5e-15."""
    M, C, K, KF = _fe4()
    Kh = K * (1 + 0.02j)
    ref, n0, n1 = _reference(lambda f: (M, C, Kh + f * KF), 0.0, 2.0)
    cv = brakectl.critical_values(brakectl.load_model(files / "hyst.toml"), "friction",
                                  (0.0, 2.0))
    assert cv.unstable_poles == (n0, n1) == (4, 4)
    assert all(c.poles == 1 for c in cv)
    assert [(1 if c.direction == "destabilising" else -1) for c in cv] == [d for _, d in ref]
    assert [c.value for c in cv] == pytest.approx([v for v, _ in ref], rel=1e-12)
    assert cv.critical_value == 0.0  # unstable at the lower end


def test_two_dof_hysteretic_factor_sweep_against_numpy(files):
    M, C, K, KF = _hoffmann()
    Kc = K * (1 + 1e-2j)
    ref, n0, n1 = _reference(lambda f: (M, C, Kc + f * KF), 0.0, 2.0)
    cv = brakectl.critical_values(brakectl.load_model(files / "hoff_complex.toml"),
                                  "friction", (0.0, 2.0))
    assert cv.unstable_poles == (n0, n1)
    assert [c.value for c in cv] == pytest.approx([v for v, _ in ref], rel=1e-12)


# --- the count checks are two-sided ----------------------------------------------------------

def test_a_crossing_lost_by_the_root_finder_is_refused_not_reported(monkeypatch):
    """The net count must turn the lower end's unstable poles into the upper end's: drop
    the root of the Hurwitz determinant (a destabilising crossing in k at 7 rad/s: ends
    (0, 2), numpy) and nothing may be returned. A check ``ends[0] + net > ends[1]`` alone
    would let a lost destabilising crossing through."""
    import brakectl.stability.engines.hurwitz_crossings as cvmod

    p = brakectl.preset("paper")
    full = brakectl.critical_values(p, "k", (1e5, 2e7), speed=7.0)
    assert full.unstable_poles == (0, 2) and [c.direction for c in full] == ["destabilising"]
    monkeypatch.setattr(cvmod, "_real_roots", lambda c, a, b: np.array([]))
    with pytest.raises(brakectl.CertificationError):
        brakectl.critical_values(p, "k", (1e5, 2e7), speed=7.0)


# --- bad input on the command line: one line, status 2 ---------------------------------------

@pytest.mark.parametrize(("argv", "match"), [
    (["--model", "{d}/fe4.toml", "--vary", "frction=0:2"], "unknown factor 'frction'"),
    (["--vary", "mu=0:1"], "give the speed"),
    (["--vary", "r=0:0.2", "--speed", "5"], "must be > 0"),
    (["--vary", "mu=0:1:3", "--speed", "5"], "is not NAME=LO:HI"),
    (["--vary", "mu=a:b", "--speed", "5"], "must be numbers"),
    (["--model", "{d}/bad3.toml", "--vary", "friction=0:1"], "speed must be the integer"),
    (["--model", "{d}/badt.toml", "--vary", "friction=0:1"], "unknown factor 'pressur'"),
    (["--model", "{d}/prod.toml", "--vary", "friction=0:2", "--set", "pressur=2"],
     "unknown factor 'pressur'"),
    # D6: an overflowing range, one line naming the range (no RuntimeWarning lines)
    (["--model", "{d}/fe4.toml", "--vary", "friction=-1e308:1e308"], "range of friction"),
    (["--model", "{d}/fe4.toml", "--vary", "friction=0:1e305"], "range of friction too wide"),
])
def test_bad_input_one_line_status_2(files, capsys, argv, match):
    (files / "bad3.toml").write_text('[matrices]\nM = "M.npy"\nC0 = "C.npy"\n'
                                     'K0 = ["K.npy", { file = "KF.npy", speed = 3 }]\n')
    (files / "badt.toml").write_text(
        '[parameters]\nfriction = 0.3\n[matrices]\nM = "M.npy"\nC0 = "C.npy"\n'
        'K0 = ["K.npy", { file = "KF.npy", times = ["friction", "pressur"] }]\n')
    argv = [a.replace("{d}", str(files)) for a in argv]
    with pytest.raises(SystemExit) as e:
        raise SystemExit(main(["critical-value", *argv]))
    assert e.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and match in err and "Traceback" not in err


# --- what the output says ---------------------------------------------------------------------

def test_speed_swept_on_a_speed_independent_model_says_so(files):
    cv = brakectl.critical_values(brakectl.load_model(files / "fe4.toml"), "speed",
                                  (1.0, 100.0))
    assert "does not depend on the speed" in cv.summary
    assert cv.to_dict()["speed_independent"] is True


def test_a_complex_crossing_says_one_pole(files):
    cv = brakectl.critical_values(brakectl.load_model(files / "hyst.toml"), "friction",
                                  (0.0, 2.0))
    assert all("one pole" in c.summary for c in cv)
    # numpy (the reviewer's reference): the first a backward pole (-1205.9i), the second forward
    assert [c.omega < 0 for c in cv] == [True, False]
    assert "one pole at -i omega" in cv.summary and "one pole at +i omega" in cv.summary
    assert [c["poles"] for c in cv.to_dict()["crossings"]] == [1, 1]
    assert [c["omega"] < 0 for c in cv.to_dict()["crossings"]] == [True, False]


# --- D5: a rigid-body mode or no damping, said as critical_speeds says it --------------------

@pytest.mark.parametrize(("free", "what"), [(True, "rigid-body mode"), (False, "no damping")])
def test_a_free_or_undamped_model_is_diagnosed_as_critical_speeds_does(free, what):
    """The 4-DOF chain with its last spring to ground and its coupling to DOF 3 removed
    (DOF 4 free: ``K`` singular by construction, a rigid-body mode), or without damping:
    critical_values refuses in critical_speeds' own words, not as 'an undamped mode?'."""
    M, C, K, KF = _fe4()
    if free:
        K[3, :] = K[:, 3] = 0.0
        KF[1, 3] = KF[3, 1] = 0.0
    else:
        C = np.zeros_like(C)
    fam = brakectl.SpeedFamily.from_terms({"M": M, "C0": C, "K0": K},
                                          factors={"friction": {"K0": KF}},
                                          parameters={"friction": 0.3})
    with pytest.raises(brakectl.CertificationError) as speed_err:
        brakectl.critical_speeds(fam, (1.0, 10.0))
    with pytest.raises(brakectl.CertificationError) as value_err:
        brakectl.critical_values(fam, "friction", (0.1, 2.0))
    assert what in str(speed_err.value)
    body = str(speed_err.value).split("nothing reported: ")[-1]
    assert str(value_err.value).endswith(body) and "friction = 0.1" in str(value_err.value)


def test_a_lost_pair_of_roots_between_equal_end_counts_is_refused(monkeypatch):
    """Section 3 of the review: the root finder loses the destabilising root of the paper
    brake's Hurwitz determinant in ``r`` at 7 rad/s on 0.05..0.3 m (ends both stable, so
    the net count cannot see it). The eigenvalue count in each stretch between candidate
    roots does: nothing is returned. Reference: numpy has 2 unstable poles at r = 0.1 m."""
    import brakectl.stability.engines.hurwitz_crossings as hc
    from brakectl.models.contract import as_family

    p = brakectl.preset("paper")
    full = brakectl.critical_values(p, "r", (0.05, 0.3), speed=7.0)
    assert full.unstable_poles == (0, 0) and len(full) == 2
    A = as_family(p.with_value("r", 0.1)).state_matrix(7.0)
    assert int(np.sum(np.linalg.eigvals(A).real > 0)) == 2
    real_roots = hc._real_roots

    def lose_first(c, a, b):
        r = real_roots(c, a, b)
        return r[1:] if len(c) > 6 else r  # D3 (the determinant), not a0 = det K

    monkeypatch.setattr(hc, "_real_roots", lose_first)
    with pytest.raises(brakectl.CertificationError, match="root finder lost"):
        brakectl.critical_values(p, "r", (0.05, 0.3), speed=7.0)
