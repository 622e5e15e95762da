"""The brake model (spec section 1): matrices, StateSpace, eigenvalues, stability, speeds.

References, all computed here from the spec's equations and never from brakectl:
the 2x2 ``C`` and ``K`` typed from the spec (``conftest.spec_matrices``), the roots of
``det(lambda^2 M + lambda C + K)``, its Routh-Hurwitz determinant, the frequency
response ``(s^2 M + s C + K)^-1`` and the static gain ``K^-1``.
"""

from __future__ import annotations

import math
import warnings

import control as ct
import numpy as np
import pytest

import brakectl

SPEEDS = [0.3, 2.0, 6.0, 7.5, 40.0, 500.0]
ALPHAS = {"pi/6": math.pi / 6, "pi/4": math.pi / 4, "pi/3": math.pi / 3, "pi/2": math.pi / 2}
BAD_SPEEDS = [
    (0.0, "> 0"),
    (-5.0, "> 0"),
    (math.nan, "finite"),
    (math.inf, "finite"),
    (-math.inf, "finite"),
]
BAD_IDS = ["zero", "negative", "nan", "inf", "-inf"]


def _cases(spec):
    """(values, model) pairs: Table 1, the odd set, both models."""
    return [(v, m) for v in (spec.TABLE1, spec.ODD) for m in spec.MODELS]


# -- matrices -----------------------------------------------------------------------------


@pytest.mark.parametrize("speed", SPEEDS, ids=lambda s: f"speed={s:g}")
@pytest.mark.parametrize("model", ["four_contact", "two_contact"])
@pytest.mark.parametrize("which", ["TABLE1", "ODD"])
def test_matrices_equal_spec_transcription(spec, which, model, speed):
    values = getattr(spec, which)
    M, C, K = brakectl.brake_matrices(spec.params(values, model), speed)
    Mr, Cr, Kr = (np.array(a, dtype=float) for a in spec.matrices(values, speed, model))
    for name, got, want in (("M", M, Mr), ("C", C, Cr), ("K", K, Kr)):
        assert got.shape == (2, 2), name
        np.testing.assert_allclose(got, want, rtol=1e-14, atol=0, err_msg=name)


@pytest.mark.parametrize("alpha", [0.2, 1.0, math.pi], ids=["0.2", "1.0", "pi"])
def test_two_contact_ignores_alpha(spec, alpha):
    values = dict(spec.ODD, alpha=alpha)
    got = brakectl.brake_matrices(spec.params(values, "two_contact"), 3.0)
    want = spec.matrices(spec.ODD, 3.0, "two_contact")
    for g, w in zip(got, want, strict=True):
        np.testing.assert_allclose(g, np.array(w), rtol=1e-14, atol=0)


@pytest.mark.parametrize("model", ["four_contact", "two_contact"])
def test_contact_direction_is_the_k_and_d_column(spec, model):
    values = spec.ODD
    b = brakectl.contact_direction(spec.params(values, model))
    # d K / d k and d C / d d from the spec transcription (exact: both are linear)
    zero_k = dict(values, k=0.0)
    zero_d = dict(values, d=0.0)
    Kk = (np.array(spec.matrices(values, 4.0, model)[2])
          - np.array(spec.matrices(zero_k, 4.0, model)[2])) / values["k"]
    Cd = (np.array(spec.matrices(values, 4.0, model)[1])
          - np.array(spec.matrices(zero_d, 4.0, model)[1])) / values["d"]
    # measured 9.5e-15 (the difference of two stiffnesses of 1e7 leaves about 1e5); zeros exact
    np.testing.assert_allclose(Kk, np.outer(b, [1, 0]), rtol=3e-14, atol=0)
    np.testing.assert_allclose(Cd, np.outer(b, [1, 0]), rtol=3e-14, atol=0)


# -- StateSpace ------------------------------------------------------------------------------


def test_state_space_names(paper):
    sys = brakectl.brake_system(paper, 5.0)
    assert isinstance(sys, ct.StateSpace)
    assert sys.state_labels == ["q1", "q2", "q1_dot", "q2_dot"]
    assert sys.output_labels == ["q1", "q2"]
    assert sys.ninputs == 2 and len(set(sys.input_labels)) == 2
    assert sys.isctime()


@pytest.mark.parametrize("model", ["four_contact", "two_contact"])
@pytest.mark.parametrize("speed", [0.5, 6.658, 30.0], ids=lambda s: f"speed={s:g}")
def test_state_space_matrices(spec, model, speed):
    values = spec.ODD
    sys = brakectl.brake_system(spec.params(values, model), speed)
    M, C, K = (np.array(a, dtype=float) for a in spec.matrices(values, speed, model))
    Minv = np.diag(1 / np.diag(M))
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-Minv @ K, -Minv @ C]])
    B = np.vstack([np.zeros((2, 2)), Minv])
    np.testing.assert_allclose(sys.A, A, rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(sys.B, B, rtol=1e-14, atol=0)
    np.testing.assert_array_equal(sys.C, np.hstack([np.eye(2), np.zeros((2, 2))]))
    np.testing.assert_array_equal(sys.D, np.zeros((2, 2)))


@pytest.mark.parametrize("s", [0.0, 300j, 10900j, 2.0 + 10840j], ids=["dc", "300j", "10900j",
                                                                      "near-mode"])
def test_frequency_response_is_inverse_dynamic_stiffness(spec, s):
    # q = (s^2 M + s C + K)^-1 u: an input/output check of B, C and the sign conventions
    values = spec.ODD
    sys = brakectl.brake_system(spec.params(values), 3.0)
    M, C, K = (np.array(a, dtype=float) for a in spec.matrices(values, 3.0))
    want = np.linalg.inv(s**2 * M + s * C + K)
    got = sys(s)
    # measured 9.4e-14 of the largest entry next to the mode, 3.6e-15 elsewhere
    np.testing.assert_allclose(got, want, rtol=0, atol=3e-13 * np.abs(want).max())


# -- eigenvalues --------------------------------------------------------------------------


@pytest.mark.parametrize("speed", SPEEDS, ids=lambda s: f"speed={s:g}")
@pytest.mark.parametrize("alpha", list(ALPHAS.values()), ids=list(ALPHAS))
def test_poles_are_roots_of_characteristic_quartic(spec, alpha, speed):
    values = dict(spec.TABLE1, alpha=alpha)
    roots = spec.roots(values, speed)
    sys = brakectl.brake_system(spec.params(values), speed)
    spec.assert_same_poles(ct.poles(sys), roots, rtol=1e-11)
    spec.assert_same_poles(sys.poles(), roots, rtol=1e-11)  # growth rates relative to each


@pytest.mark.parametrize("speed", SPEEDS, ids=lambda s: f"speed={s:g}")
@pytest.mark.parametrize("model", ["four_contact", "two_contact"])
def test_poles_odd_parameters(spec, model, speed):
    values = spec.ODD
    roots = spec.roots(values, speed, model)
    poles = ct.poles(brakectl.brake_system(spec.params(values, model), speed))
    spec.assert_same_poles(poles, roots, rtol=1e-11)


def test_quartic_reference_is_not_trivially_satisfied(spec):
    # the reference must distinguish models: a perturbed matrix gives other roots
    a = spec.roots(spec.TABLE1, 5.0)
    b = spec.roots(dict(spec.TABLE1, mu=0.31), 5.0)
    c = spec.roots(spec.TABLE1, 5.0, "two_contact")
    assert spec.set_distance(a, b) > 1e-3
    assert spec.set_distance(a, c) > 1e-3


# -- stability: Hurwitz, critical speed, trend ------------------------------------------


def _growth(params, speed):
    return float(np.max(ct.poles(brakectl.brake_system(params, speed)).real))


def test_reference_critical_speed_is_6658(spec):
    wc = spec.critical_speed(spec.TABLE1)
    assert f"{wc:.4g}" == "6.658"
    # Hurwitz determinant changes sign there: stable just below, unstable just above
    assert spec.hurwitz_stable(spec.TABLE1, wc * (1 - 1e-6))
    assert not spec.hurwitz_stable(spec.TABLE1, wc * (1 + 1e-6))


@pytest.mark.parametrize(
    ("model", "alpha"),
    [("four_contact", a) for a in ALPHAS.values()] + [("two_contact", 0.0)],
    ids=[*ALPHAS, "two-contact"],
)
def test_brake_system_crosses_at_hurwitz_critical_speed(spec, model, alpha):
    values = dict(spec.TABLE1, alpha=alpha)
    wc = spec.critical_speed(values, model)
    params = spec.params(values, model)
    for rel in (1e-2, 1e-3):
        assert _growth(params, wc * (1 - rel)) < 0
        assert _growth(params, wc * (1 + rel)) > 0


@pytest.mark.parametrize("model", ["four_contact", "two_contact"])
def test_hurwitz_agrees_with_eigenvalue_signs_over_speed(spec, model):
    values = spec.TABLE1
    wc = spec.critical_speed(values, model)
    params = spec.params(values, model)
    for speed in np.geomspace(0.05, 5000.0, 41):
        if abs(speed / wc - 1) < 1e-6:
            continue
        assert (_growth(params, speed) < 0) == spec.hurwitz_stable(values, speed, model), speed


def test_larger_alpha_lowers_the_critical_speed(spec):
    alphas = list(ALPHAS.values())
    crit = [spec.critical_speed(dict(spec.TABLE1, alpha=a)) for a in alphas]
    assert all(a > b for a, b in zip(crit, crit[1:], strict=False)), crit
    # the package's model agrees: at the critical speed of the next larger alpha, alpha is
    # still stable; at its own critical speed, the next larger alpha is already unstable
    for i in range(len(alphas) - 1):
        smaller = spec.params(dict(spec.TABLE1, alpha=alphas[i]))
        larger = spec.params(dict(spec.TABLE1, alpha=alphas[i + 1]))
        assert _growth(smaller, crit[i + 1]) < 0
        assert _growth(larger, crit[i]) > 0


def test_two_contact_critical_speed_is_higher(spec):
    four = spec.critical_speed(spec.TABLE1)
    two = spec.critical_speed(spec.TABLE1, "two_contact")
    assert two > four
    params = brakectl.preset("two_contact")
    assert _growth(params, 0.5 * (two + four)) < 0
    assert _growth(brakectl.preset("paper"), 0.5 * (two + four)) > 0


# -- invalid speeds ----------------------------------------------------------------------


@pytest.mark.parametrize(("speed", "why"), BAD_SPEEDS, ids=BAD_IDS)
@pytest.mark.parametrize("func", [brakectl.brake_matrices, brakectl.brake_system],
                         ids=["brake_matrices", "brake_system"])
def test_invalid_speed_raises(paper, func, speed, why):
    with pytest.raises(ValueError, match="speed") as exc:
        func(paper, speed)
    assert why in str(exc.value)
    if why == "> 0":
        assert "standstill" in str(exc.value)


@pytest.mark.parametrize("func", [brakectl.brake_matrices, brakectl.brake_system],
                         ids=["brake_matrices", "brake_system"])
def test_non_numeric_speed_raises(paper, func):
    with pytest.raises(ValueError, match="speed must be a number"):
        func(paper, "fast")


# From the outside review of issue 8 (formerly tests/test_review_issue8.py): the edges of the
# accepted speed range (1e-6..1e6 rad/s) are answered.
def test_brake_system_at_the_speed_limits_is_finite():
    # the edges of the accepted range are answered: A(speed) is finite, and its trace is
    # -tr(M^-1 C) with C = C0 + C1/speed + speed G (G skew, so it adds nothing): for the
    # paper's diagonal M = diag(I_D1, I_D2) that is -(C_11/I_D1 + C_22/I_D2)
    p = brakectl.preset("paper")
    for s in (1e-6, 1e6):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            a = brakectl.brake_system(p, s).A
            M, C, _ = brakectl.brake_matrices(p, s)
        assert np.all(np.isfinite(a))
        expected = -(C[0, 0] / M[0, 0] + C[1, 1] / M[1, 1])
        assert np.trace(a) == pytest.approx(expected, rel=1e-12)  # achieved: ~1e-16
