"""The nine matrices of a speed family (damping and stiffness times speed^-1 .. speed^2),
product terms of named factors, model-file ``speed`` / ``times`` entries, and the summary of
a model that does not depend on the speed.

References: the threshold speed of a Jeffcott rotor with internal (rotating) damping, a
classical closed form (Genta, "Dynamics of Rotating Systems", Springer 2005, the chapter
on rotating damping; Kimball's and Newkirk's shaft whirl); state matrices and poles typed
here by hand from the definition ``A = [[0, I], [-M^-1 K(s), -M^-1 C(s)]]`` and a
generalised eigenproblem without ``M^-1``; the characteristic polynomial's coefficients
from ``numpy.poly`` of the state matrix; the exact Hurwitz count against the certified
interval scan (two different algorithms).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

import brakectl
from brakectl.models.family import MATRICES
from brakectl.models.state_family import first_order

J = np.array([[0.0, 1.0], [-1.0, 0.0]])

# a Jeffcott rotor: mass m, shaft stiffness k, external (fixed-frame) damping c_e, internal
# (rotating) damping c_i
ROTOR = {"m": 2.0, "k": 800.0, "c_e": 0.4, "c_i": 1.6}


def rotor_threshold(m, k, c_e, c_i) -> float:
    """``Omega = omega_n (1 + c_e / c_i)``, ``omega_n = sqrt(k / m)`` (Genta 2005)."""
    return math.sqrt(k / m) * (1 + c_e / c_i)


def test_jeffcott_rotor_with_internal_damping_loses_stability_at_the_closed_form_speed(
        tmp_path):
    """Threshold speed of internal damping, from a model file two ways (.npz ``K1``; TOML
    ``K0`` term with ``speed = 1``), bit-identical.

    Derivation of the sign convention: with ``z = x + i y`` in the fixed frame, the internal
    damping acts on the velocity relative to the rotating frame, ``z' - i Omega z``, so

        m z'' + c_e z' + c_i (z' - i Omega z) + k z = 0.

    The term ``-i Omega c_i z = Omega c_i y - i Omega c_i x`` puts ``+Omega c_i y`` in the
    x-equation and ``-Omega c_i x`` in the y-equation: ``K1 = c_i J``, ``J = [[0, 1], [-1,
    0]]``, with ``M = m I``, ``C0 = (c_e + c_i) I``, ``K0 = k I``. At a crossing ``z ~ exp(i
    omega t)``: the real part gives ``omega^2 = k / m``, the imaginary part ``omega (c_e +
    c_i) = Omega c_i``, so ``Omega = omega_n (1 + c_e / c_i)`` (forward whirl; the backward
    one would need ``Omega < 0``), destabilising: above it the forward whirl grows.
    """
    m, k, c_e, c_i = ROTOR.values()
    np.savez(tmp_path / "rotor.npz", M=m * np.eye(2), C0=(c_e + c_i) * np.eye(2),
             K0=k * np.eye(2), K1=c_i * J)
    np.save(tmp_path / "K.npy", k * np.eye(2))
    np.save(tmp_path / "Kr.npy", c_i * J)
    np.savez(tmp_path / "mc.npz", M=m * np.eye(2), C=(c_e + c_i) * np.eye(2))
    (tmp_path / "rotor.toml").write_text(
        '[matrices]\nM = "mc.npz:M"\nC0 = "mc.npz:C"\n'
        'K0 = ["K.npy", { file = "Kr.npy", speed = 1 }]\n')
    expected = rotor_threshold(m, k, c_e, c_i)
    omega_n = math.sqrt(k / m)
    results = []
    for path in (tmp_path / "rotor.npz", tmp_path / "rotor.toml"):
        fam = brakectl.load_model(path)
        np.testing.assert_array_equal(fam.K1, c_i * J)
        assert not fam.speed_independent
        cs = brakectl.critical_speeds(fam, (0.1, 1000.0))
        assert len(cs) == 1 and cs.unstable_poles == (0, 2)
        (c,) = cs
        assert c.speed == pytest.approx(expected, rel=1e-14)  # measured: 0
        assert c.direction == "destabilising"
        assert c.frequency_hz == pytest.approx(omega_n / (2 * math.pi), rel=1e-14)  # measured: 0
        results.append(cs.to_dict())
    assert results[0] == results[1]  # the two files make the same family, bit for bit


def test_jeffcott_threshold_by_the_scan_too():
    m, k, c_e, c_i = 1.0, 400.0, 0.3, 0.5
    fam = brakectl.SpeedFamily(M=m * np.eye(2), C0=(c_e + c_i) * np.eye(2),
                               C1=np.zeros((2, 2)), G=np.zeros((2, 2)), K0=k * np.eye(2),
                               K2=np.zeros((2, 2)), K1=c_i * J)
    (c,) = brakectl.critical_speeds(fam, (0.1, 1000.0), method="scan")
    assert c.speed == pytest.approx(rotor_threshold(m, k, c_e, c_i), rel=1e-14)  # measured: 2.2e-16
    assert c.direction == "destabilising"


def _random_family(n=3, seed=7) -> brakectl.SpeedFamily:
    rng = np.random.default_rng(seed)
    R = rng.standard_normal((n, n))
    mats = {key: 0.3 * rng.standard_normal((n, n)) for key in MATRICES if key != "M"}
    mats["M"] = R @ R.T + n * np.eye(n)
    mats["K0"] = mats["K0"] + 10 * np.eye(n)
    return brakectl.SpeedFamily(**mats)


def _by_hand(f, s):
    """``A(s)`` typed from the definition: ``K(s) = Km1/s + K0 + s K1 + s^2 K2``, ``C(s) =
    C1/s + C0 + s G + s^2 C2``."""
    n = f.n
    K = f.Km1 / s + f.K0 + s * f.K1 + s * s * f.K2
    C = f.C1 / s + f.C0 + s * f.G + s * s * f.C2
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -np.linalg.solve(f.M, K)
    A[n:, n:] = -np.linalg.solve(f.M, C)
    return A, C, K


@pytest.mark.parametrize("s", [0.3, 1.0, 4.5])
def test_every_term_in_the_state_matrix_and_poles(s):
    f = _random_family()
    A, C, K = _by_hand(f, s)
    np.testing.assert_allclose(f.state_matrix(s), A, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(first_order(f).state_matrix(s), A, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(f.damping(s), C, rtol=1e-15, atol=1e-15)
    np.testing.assert_allclose(f.stiffness(s), K, rtol=1e-15, atol=1e-15)
    # poles vs the generalised eigenproblem [[0, I], [-K, -C]] x = lambda [[I, 0], [0, M]] x
    n = f.n
    Z, E = np.zeros((n, n)), np.eye(n)
    lam = scipy.linalg.eigvals(np.block([[Z, E], [-K, -C]]), np.block([[E, Z], [Z, f.M]]))
    got = f.poles(s)
    assert np.max(np.min(np.abs(got[:, None] - lam[None, :]), axis=1)) <= 1e-12 * np.abs(
        lam).max()
    # dA/ds against a central difference of the hand-typed matrix
    h = 1e-5 * s
    fd = (_by_hand(f, s + h)[0] - _by_hand(f, s - h)[0]) / (2 * h)
    np.testing.assert_allclose(f.state_matrix_derivative(s), fd, rtol=1e-7, atol=1e-8)
    np.testing.assert_allclose(first_order(f).state_matrix_derivative(s), fd, rtol=1e-7,
                               atol=1e-8)


def test_project_and_dense_keep_every_term():
    f = _random_family(4)
    V = np.linalg.qr(np.random.default_rng(1).standard_normal((4, 2)))[0]
    red = f.project(V)
    for key in MATRICES:
        np.testing.assert_allclose(getattr(red, key), V.T @ getattr(f, key) @ V, rtol=1e-13,
                                   atol=1e-14, err_msg=key)


def _coupled_family():
    """2 DOF with every kind of term: circulatory ``K1`` (destabilising), ``Km1``, ``C2``
    (damping growing with speed^2: stabilising again at high speed), ``K2``, ``G``."""
    return brakectl.SpeedFamily(
        M=np.diag([1.0, 1.3]), C0=np.array([[0.08, 0.01], [0.01, 0.05]]),
        C1=np.zeros((2, 2)), G=0.02 * J, K0=np.array([[100.0, 5.0], [5.0, 150.0]]),
        K2=np.diag([1e-3, 2e-3]), K1=0.04 * J + np.diag([0.01, -0.02]),
        Km1=np.array([[2.0, 0.5], [0.3, 1.0]]), C2=np.diag([2e-5, 1e-5]))


def test_hurwitz_count_agrees_with_the_scan_with_every_term():
    fam = _coupled_family()
    h = brakectl.critical_speeds(fam, (0.5, 500.0), method="hurwitz")
    s = brakectl.critical_speeds(fam, (0.5, 500.0), method="scan")
    assert [c.direction for c in h] == ["destabilising", "stabilising"]
    assert [c.direction for c in s] == [c.direction for c in h]
    assert h.unstable_poles == s.unstable_poles == (0, 0)
    for a, b in zip(h, s, strict=True):
        assert a.speed == pytest.approx(b.speed, rel=1e-14)  # measured: 1.6e-15
        assert a.frequency_hz == pytest.approx(b.frequency_hz, rel=1e-14)  # measured: 1.7e-15
    # between the crossings the eigenvalues (numpy) have the unstable pair
    mid = math.sqrt(h[0].speed * h[1].speed)
    assert int(np.sum(np.linalg.eigvals(_by_hand(fam, mid)[0]).real > 0)) == 2


def test_divergence_of_a_laurent_stiffness():
    """``det K(s) = 0`` with ``K(s) = Km1/s + K0 + s K1``: a scalar-like case typed by hand.
    ``K = diag(k1, 1/s - 3 + s)`` changes sign at the roots of ``s^2 - 3 s + 1``."""
    Z = np.zeros((2, 2))
    fam = brakectl.SpeedFamily(M=np.eye(2), C0=0.5 * np.eye(2), C1=Z, G=Z,
                               K0=np.diag([4.0, -3.0]), K2=Z, Km1=np.diag([0.0, 1.0]),
                               K1=np.diag([0.0, 1.0]))
    cs = brakectl.critical_speeds(fam, (0.1, 10.0), method="scan")
    roots = sorted([(3 - math.sqrt(5)) / 2, (3 + math.sqrt(5)) / 2])
    assert [c.speed for c in cs] == pytest.approx(roots, rel=1e-12)
    assert [c.direction for c in cs] == ["destabilising", "stabilising"]
    assert all(c.frequency_hz == 0 for c in cs)
    h = brakectl.critical_speeds(fam, (0.1, 10.0), method="hurwitz")
    assert [c.speed for c in h] == pytest.approx(roots, rel=1e-12)


def test_pencil_hurwitz_against_numpy_characteristic_polynomials():
    """Any polynomial pencil in ``t`` (M varying too): ``a_k(t)`` vs ``det M(t) *
    numpy.poly(A(t))`` and ``D3`` from those numbers."""
    from brakectl.stability.engines.hurwitz import pencil_hurwitz, polyval

    rng = np.random.default_rng(3)
    L = 3
    M = 0.1 * rng.standard_normal((L, 2, 2))
    M[0] += 2 * np.eye(2)
    C, K = rng.standard_normal((L, 2, 2)), rng.standard_normal((L, 2, 2))
    K[0] += 5 * np.eye(2)
    D3, a = pencil_hurwitz(M, C, K)
    assert D3.shape == (6 * L - 5,) and a.shape == (5, 2 * L - 1)
    for t in (-0.7, 0.2, 1.3):
        Mt, Ct, Kt = (sum(t**i * X[i] for i in range(L)) for X in (M, C, K))
        A = np.block([[np.zeros((2, 2)), np.eye(2)],
                      [-np.linalg.solve(Mt, Kt), -np.linalg.solve(Mt, Ct)]])
        ref = np.linalg.det(Mt) * np.poly(A)[::-1]  # a0 .. a4
        got = polyval(a, np.array([t]))[:, 0]
        np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-12)
        a0, a1, a2, a3, a4 = ref
        d3 = a3 * a2 * a1 - a4 * a1**2 - a0 * a3**2
        assert float(polyval(D3, t)) == pytest.approx(d3, rel=1e-13)  # measured: 1.05e-14


def test_a_product_of_factors_scales_its_term_by_both(tmp_path):
    T = np.array([[0.0, 2.0], [-1.0, 0.5]])
    np.savez(tmp_path / "m.npz", M=np.eye(2), C0=0.1 * np.eye(2), K0=np.diag([4.0, 9.0]), T=T)
    (tmp_path / "p.toml").write_text(
        '[parameters]\nfriction = 0.5\npressure = 3.0\n[matrices]\nM = "m.npz:M"\n'
        'C0 = "m.npz:C0"\nK0 = ["m.npz:K0", { file = "m.npz:T", times = ["friction", '
        '"pressure"] }, { file = "m.npz:T", times = ["friction", "friction"], speed = 2 }]\n')
    fam = brakectl.load_model(tmp_path / "p.toml")
    K0 = np.diag([4.0, 9.0])
    np.testing.assert_array_equal(fam.K0, K0 + (0.5 * 3.0) * T)
    np.testing.assert_array_equal(fam.K2, 0.25 * T)  # a repeated name is a square
    for name, value, (f, p) in (("friction", 2.0, (2.0, 3.0)), ("pressure", -1.5, (0.5, -1.5))):
        moved = fam.with_value(name, value)
        np.testing.assert_allclose(moved.K0, K0 + (f * p) * T, rtol=1e-15, atol=1e-15)
        np.testing.assert_allclose(moved.K2, f * f * T, rtol=1e-15, atol=1e-15)
        back = moved.with_value(name, fam.value(name))
        np.testing.assert_allclose(back.K0, fam.K0, rtol=1e-15, atol=1e-15)
    assert dict(fam.parameters) == {"friction": 0.5, "pressure": 3.0}
    # the derivative with respect to each factor, as ``factors`` gives it
    np.testing.assert_allclose(fam.factors["friction"]["K0"], 3.0 * T)
    np.testing.assert_allclose(fam.factors["friction"]["K2"], 2 * 0.5 * T)
    np.testing.assert_allclose(fam.factors["pressure"]["K0"], 0.5 * T)


def test_design_space_carries_product_terms():
    import casadi as ca

    from brakectl.design.space import design_space

    T = np.array([[0.0, 2.0], [-1.0, 0.5]])
    fam = brakectl.SpeedFamily.from_terms(
        {"M": np.eye(2), "C0": 0.1 * np.eye(2), "K0": np.diag([4.0, 9.0])},
        terms=[("K0", ("f", "p"), T), ("K1", ("f", "f"), T)], parameters={"f": 0.5, "p": 3.0})
    space = design_space(fam)
    theta = ca.DM([1.5, -2.0])
    got = [np.asarray(ca.DM(ca.evalf(X))) for X in space.matrices(theta, ca.DM(space.data))]
    ref = fam.with_value("f", 1.5).with_value("p", -2.0)
    for key, g in zip(MATRICES, got, strict=True):
        np.testing.assert_allclose(g, getattr(ref, key), rtol=1e-15, atol=1e-15, err_msg=key)


def _constant_family(C0):
    return brakectl.SpeedFamily(M=np.diag([1.0, 2.0]), C0=C0, C1=np.zeros((2, 2)),
                                G=np.zeros((2, 2)), K0=np.array([[10.0, 3.0], [-3.0, 20.0]]),
                                K2=np.zeros((2, 2)))


@pytest.mark.parametrize("method", ["hurwitz", "scan"])
def test_a_speed_independent_model_says_so(method):
    stable = _constant_family(0.2 * np.eye(2))
    unstable = _constant_family(np.diag([-0.3, 0.1]))
    for fam in (stable, unstable):
        assert fam.speed_independent
        expected = int(np.sum(np.linalg.eigvals(_by_hand(fam, 1.0)[0]).real > 0))  # numpy
        for model in (fam, first_order(fam)):
            if method == "hurwitz" and model is not fam:
                continue
            assert model.speed_independent
            cs = brakectl.critical_speeds(model, (0.01, 1e4), method=method)
            assert len(cs) == 0 and cs.unstable_poles == (expected, expected)
            assert cs.speed_independent and cs.to_dict()["speed_independent"] is True
            state = (f"unstable at every speed ({expected} unstable poles)" if expected
                     else "stable at every speed")
            assert cs.summary == f"the model does not depend on the speed: {state}"
    assert expected == 2  # the unstable one has an unstable pair
    paper = brakectl.critical_speeds(brakectl.preset("paper"))
    assert not paper.speed_independent and paper.to_dict()["speed_independent"] is False


def test_undamped_means_every_damping_term_skew():
    Z = np.zeros((2, 2))
    gyro = brakectl.SpeedFamily(M=np.eye(2), C0=Z, C1=Z, G=0.1 * J, C2=0.01 * J, K0=np.diag(
        [1.0, 2.0]), K2=Z, K1=0.05 * J)
    with pytest.raises(brakectl.CertificationError, match="has no damping"):
        brakectl.critical_speeds(gyro, (0.1, 10.0))
    # a damping proportional to the speed squared that is not skew damps: analysed
    damped = brakectl.SpeedFamily(M=np.eye(2), C0=Z, C1=Z, G=0.1 * J, C2=0.01 * np.eye(2),
                                  K0=np.diag([1.0, 2.0]), K2=Z)
    brakectl.critical_speeds(damped, (0.1, 10.0))


def _files(tmp_path):
    np.savez(tmp_path / "m.npz", M=np.eye(2), K=np.eye(2), J=J)
    return tmp_path


@pytest.mark.parametrize("entry, message", [
    ('K0 = { file = "m.npz:K", speed = 3 }',
     r"K0: speed must be the integer -1, 0, 1 or 2 \(the power of the speed the term "
     r"multiplies\), got 3"),
    ('K0 = { file = "m.npz:K", speed = 1.0 }', r"K0: speed must be the integer .*got 1.0"),
    ('K0 = { file = "m.npz:K", speed = "1" }', r"K0: speed must be the integer .*got '1'"),
    ('K0 = { file = "m.npz:K", speed = true }', r"K0: speed must be the integer .*got True"),
    ('K2 = { file = "m.npz:K", speed = 1 }', r"K2: speed = 1 is allowed on a C0 or K0 term only"),
    ('G = { file = "m.npz:J", speed = 0 }', r"G: speed = 0 is allowed on a C0 or K0 term only"),
    ('K0 = { file = "m.npz:K", times = [] }', r"K0: times must name a factor or give a "
     r"non-empty list of factor names \(a product\), got \[\]"),
    ('K0 = { file = "m.npz:K", times = ["f", 2] }', r"K0: times must name a factor .*got "
     r"\['f', 2\]"),
    ('K0 = { file = "m.npz:K", times = ["f", "g"] }', r"K0: unknown factor 'g' in times; "
     r"\[parameters\] names: f"),
    ('G = "m.npz:K"', r"G \(m.npz:K\) is not skew-symmetric"),
])
def test_bad_speed_and_times_entries_are_one_line_errors(tmp_path, entry, message):
    folder = _files(tmp_path)
    (folder / "bad.toml").write_text('[parameters]\nf = 1.0\n[matrices]\nM = "m.npz:M"\n'
                                     'C0 = { file = "m.npz:K", times = "f" }\n' + entry + "\n")
    with pytest.raises(ValueError, match=message) as err:
        brakectl.load_model(folder / "bad.toml")
    assert "\n" not in str(err.value) and str(err.value).startswith(str(folder / "bad.toml"))


def test_npz_with_every_name_and_a_non_skew_g_is_refused(tmp_path):
    n = 2
    mats = {key: np.zeros((n, n)) for key in MATRICES}
    mats.update(M=np.eye(n), C0=np.eye(n), K0=np.eye(n), Km1=0.1 * np.eye(n), C2=np.eye(n))
    np.savez(tmp_path / "all.npz", **mats)
    fam = brakectl.load_model(tmp_path / "all.npz")
    for key in MATRICES:
        np.testing.assert_array_equal(getattr(fam, key), mats[key])
    mats["G"] = np.eye(n)
    np.savez(tmp_path / "g.npz", **mats)
    with pytest.raises(ValueError, match=r"g.npz: G is not skew-symmetric") as err:
        brakectl.load_model(tmp_path / "g.npz")
    assert "\n" not in str(err.value)


def test_study_fingerprints_of_models_without_the_new_terms_are_unchanged():
    """A study's stored ``model_fingerprint`` decides whether it may be resumed: for a model
    without ``C2``, ``Km1``, ``K1`` or product terms it must be what the code before them
    computed (the two hashes below are that code's, commit 1a43862, for these models)."""
    from brakectl.studies.study import model_fingerprint

    T = np.array([[0.0, 2.0], [-1.0, 0.5]])
    f = brakectl.SpeedFamily.from_terms(
        {"M": np.eye(2), "C0": 0.1 * np.eye(2), "K0": np.diag([4.0, 9.0])},
        {"friction": {"K0": T, "C1": 0.5 * T}, "pad": {"K0": 2 * T}},
        {"friction": 0.5, "pad": 2.0})
    assert model_fingerprint(f) == (
        "0143ddbf13a985645f0d0d613dd5eea541579115974d33809a681e22f68e8ebe")
    assert model_fingerprint(brakectl.load_model("disk_brake100")) == (
        "6cf8466953439fdbfd4e7099eff446eee4afcd1fe24e2ad53137ee1a054515bb")
    # a new term or a product changes it
    g = brakectl.SpeedFamily.from_terms({"M": np.eye(2), "K0": np.eye(2)},
                                        terms=[("K0", ("f", "p"), T)])
    h = brakectl.SpeedFamily.from_terms({"M": np.eye(2), "K0": np.eye(2)},
                                        terms=[("K0", ("f", "f"), T)], parameters={"f": 1.0})
    k1 = brakectl.SpeedFamily(M=np.eye(2), C0=np.eye(2), C1=np.zeros((2, 2)),
                              G=np.zeros((2, 2)), K0=np.eye(2), K2=np.zeros((2, 2)), K1=T)
    k0 = brakectl.SpeedFamily(M=np.eye(2), C0=np.eye(2), C1=np.zeros((2, 2)),
                              G=np.zeros((2, 2)), K0=np.eye(2), K2=np.zeros((2, 2)))
    assert len({model_fingerprint(x) for x in (g, h, k1, k0)}) == 4


# From the outside review of issue 18 (formerly tests/test_review_issue18.py): the rotor
# with internal damping from a TOML ``speed`` term, against the closed-form threshold.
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
