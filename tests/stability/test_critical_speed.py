"""Critical speeds against exact and independent references.

* 2-DOF brake: the real roots of the Hurwitz determinant's numerator polynomial in speed,
  built with mpmath at 50 digits from the spec's matrices (``reference_crossings``), with
  the direction of each crossing from the eigenvalues just below and above it.
* Larger speed families: a dense eigenvalue sweep with branch tracking and ``brentq`` on
  the crossing eigenvalue (no derivatives, no adaptive refinement), and closed forms
  (divergence speeds of ``det(K0 + s^2 K2) = 0``, stability by Kelvin-Tait-Chetaev).
* One stated number: 6.658 rad/s for the paper preset at alpha = pi/6. It is the project's
  model description's (``/work/shared/model-spec.md`` section 1), not the paper's: the paper's
  figures carry no axis values and its text gives no critical speed. So it checks that the
  package agrees with the spec's own computation, not with a published measurement.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from reference_crossings import (
    BRAKE_KEYS,
    DESTABILISING,
    STABILISING,
    fold_value,
    reference_critical_speed,
    reference_crossings,
    state_matrix,
    unstable_count,
)
from scipy.optimize import brentq, linear_sum_assignment

import brakectl
from brakectl.stability.critical_speed import CertificationError, critical_speeds

RANGE = (0.01, 1e4)
RTOL = 1e-13
"""Relative, on the speed and the frequency: the largest error measured on the seeded sets is
2.2e-14 (speed, Hurwitz path; 6.7e-15 by the scan) and 3.3e-16 (frequency). The issue asked
for 1e-10; next to a fold the float model itself is further off (see the fold tests)."""

SEED = 2029
N_SETS = 96


def draw_brake(rng) -> dict:
    """Brake parameters far from the presets (log-uniform over decades where they span)."""

    def lu(a, b):
        return float(np.exp(rng.uniform(np.log(a), np.log(b))))

    return {"r": float(rng.uniform(0.05, 0.3)), "h": float(rng.uniform(0.005, 0.05)),
            "I_D1": lu(0.02, 2), "I_D2": lu(0.02, 2), "I_D3": lu(0.02, 2),
            "k_t": lu(1e5, 1e8), "d_t": lu(1e-3, 10), "k": lu(1e4, 1e8), "d": lu(0.1, 1e3),
            "N0": lu(1e2, 3e4), "mu": float(rng.uniform(0.05, 0.8)),
            "alpha": float(rng.uniform(0.1, 3.0))}


def params_of(values: dict, model: str) -> brakectl.Params:
    return brakectl.Params(model=model, brake=brakectl.BrakeParams(**values))


def _random_sets():
    rng = np.random.default_rng(SEED)
    sets = []
    for i in range(N_SETS):
        model = ("four_contact", "two_contact")[i % 2]
        values = draw_brake(rng)
        ref = reference_crossings(values, model, *RANGE)
        unstable_lo = unstable_count(values, model, RANGE[0]) > 0
        kind = {0: "none", 1: "one", 2: "two"}.get(len(ref), f"{len(ref)}x")
        tag = f"{kind}-unstable-at-lo" if unstable_lo else kind
        sets.append(pytest.param(values, model, id=f"{model}-{i:02d}-{tag}"))
    return sets


ALL_SETS = _random_sets()
"""Every seeded set; selections below are made by the exact reference only."""


def _select(kind: str, limit: int | None = None):
    chosen = [p for p in ALL_SETS if p.id.split("-", 2)[2] == kind]
    return chosen[:limit]


TWO = _select("two")
ONE = _select("one", 8)
STABLE = _select("none", 4)
UNSTABLE_LO = _select("none-unstable-at-lo") + _select("two-unstable-at-lo")
CHECKED = TWO + ONE + STABLE + UNSTABLE_LO


def assert_matches_reference(result, values, model, lo, hi, rtol=RTOL):
    ref = reference_crossings(values, model, lo, hi)
    got = result.crossings
    assert len(got) == len(ref), (
        f"{len(got)} crossings, reference has {len(ref)}:\n{result.summary}\n"
        f"reference: {[(c.speed, c.direction) for c in ref]}")
    for c, r in zip(got, ref, strict=True):
        assert abs(c.speed - r.speed) <= rtol * r.speed, (c.speed, r.speed)
        assert c.direction == r.direction, (c.speed, c.direction, r.direction)
        assert c.frequency_hz == pytest.approx(r.frequency_hz, rel=max(rtol, 1e-13))
    assert result.unstable_poles == (unstable_count(values, model, lo),
                                     unstable_count(values, model, hi))
    return ref


# -- the random sample itself --------------------------------------------------------------


def test_sample_has_every_kind_of_case():
    """The seeded sample holds what the tests below rely on (selected by the reference)."""
    assert len(TWO) >= 5
    assert len(ONE) == 8 and len(STABLE) == 4
    assert {p.values[1] for p in TWO} == {"four_contact", "two_contact"}
    assert len(_select("none-unstable-at-lo")) >= 1
    for values, model in (p.values for p in TWO):
        ref = reference_crossings(values, model, *RANGE)
        # destabilised, then re-stabilised: unstable in between, stable at both ends
        assert [c.direction for c in ref] == [DESTABILISING, STABILISING]
        assert all(c.eigvals_confirmed for c in ref)
        middle = math.sqrt(ref[0].speed * ref[1].speed)
        assert unstable_count(values, model, middle) == 2
        assert unstable_count(values, model, RANGE[0]) == 0
        assert unstable_count(values, model, RANGE[1]) == 0


# -- exact reference on random parameter sets -------------------------------------------


@pytest.mark.parametrize(("values", "model"), CHECKED)
def test_random_set_matches_exact_roots(values, model):
    result = critical_speeds(params_of(values, model), RANGE)
    assert result.method == "hurwitz"
    ref = assert_matches_reference(result, values, model, *RANGE)
    expected = reference_critical_speed(values, model, *RANGE)
    if expected is None:
        assert result.critical_speed is None
    else:
        assert result.critical_speed == pytest.approx(expected, rel=RTOL)
    if not ref:
        n_lo = unstable_count(values, model, RANGE[0])
        assert result.summary == _summary(*RANGE, "unstable" if n_lo else "stable", n_lo)


@pytest.mark.parametrize(("values", "model"), TWO + ONE[:4] + UNSTABLE_LO)
def test_general_scan_on_the_brake_equals_hurwitz_reference(values, model):
    """``method="scan"`` (the engine for models larger than 2 DOF) on the 2-DOF brake."""
    result = critical_speeds(params_of(values, model), RANGE, method="scan")
    assert result.method == "scan"
    assert_matches_reference(result, values, model, *RANGE)


# -- the model spec's number -----------------------------------------------------------------


def test_paper_preset_critical_speed_of_the_model_spec(spec):
    """Model spec section 1 (not the paper): 6.658 rad/s (4 significant digits), alpha = pi/6."""
    result = critical_speeds(brakectl.preset("paper"), RANGE)
    ref = reference_crossings(spec.TABLE1, "four_contact", *RANGE)
    assert round(ref[0].speed, 3) == 6.658  # the 50-digit reference gives the spec's value
    assert round(result.critical_speed, 3) == 6.658
    assert_matches_reference(result, spec.TABLE1, "four_contact", *RANGE)
    assert [c.direction for c in result.crossings] == [DESTABILISING]


# -- none in range -------------------------------------------------------------------------


def _summary(lo, hi, state, unstable_at_lo=0):
    poles = "pole" if unstable_at_lo == 1 else "poles"
    first = (f"unstable at the range's lower end, {lo:g} rad/s ({unstable_at_lo} unstable "
             f"{poles}); " if unstable_at_lo else "")
    return f"{first}no crossing in {lo:g}..{hi:g} rad/s: {state} throughout the range"


def test_stable_throughout(spec):
    lo, hi = 0.01, 6.0
    result = critical_speeds(brakectl.preset("paper"), (lo, hi))
    assert reference_crossings(spec.TABLE1, "four_contact", lo, hi) == []
    assert result.crossings == ()
    assert result.critical_speed is None
    assert result.unstable_poles == (0, 0)
    assert result.summary == _summary(lo, hi, "stable")
    assert result.to_dict()["crossings"] == []


def test_unstable_throughout(spec):
    lo, hi = 7.0, 1e4
    result = critical_speeds(brakectl.preset("paper"), (lo, hi))
    assert reference_crossings(spec.TABLE1, "four_contact", lo, hi) == []
    assert unstable_count(spec.TABLE1, "four_contact", lo) == 2
    assert result.crossings == ()
    assert result.critical_speed == lo
    assert result.unstable_poles == (2, 2)
    assert result.summary == _summary(lo, hi, "unstable", 2)


@pytest.mark.parametrize(("values", "model"), TWO[:3])
@pytest.mark.parametrize("where", ["between", "after"])
def test_no_crossing_between_and_after_two(values, model, where):
    """Inside the unstable window: unstable throughout; beyond the second: stable."""
    s1, s2 = (c.speed for c in reference_crossings(values, model, *RANGE))
    lo, hi = (s1 * 1.01, s2 * 0.99) if where == "between" else (s2 * 1.01, s2 * 100)
    result = critical_speeds(params_of(values, model), (lo, hi))
    assert result.crossings == ()
    state = "unstable" if where == "between" else "stable"
    assert result.summary == _summary(lo, hi, state, unstable_count(values, model, lo))
    assert result.critical_speed == (lo if where == "between" else None)
    assert result.unstable_poles == ((2, 2) if where == "between" else (0, 0))


# -- a crossing next to a range end ----------------------------------------------------------

END_CASES = [pytest.param("paper", 0, id="paper-destabilising")] + [
    pytest.param(p.id, j, id=f"{p.id}-{('destabilising', 'stabilising')[j]}")
    for p in TWO[:2] for j in (0, 1)]
_BY_ID = {p.id: p.values for p in ALL_SETS}


@pytest.mark.parametrize(("case", "index"), END_CASES)
@pytest.mark.parametrize("rel", [1e-6, 1e-9])
@pytest.mark.parametrize("end", ["hi", "lo"])
@pytest.mark.parametrize("inside", [True, False], ids=["inside", "outside"])
@pytest.mark.parametrize("method", ["hurwitz", "scan"])
def test_crossing_next_to_range_end(spec, case, index, rel, end, inside, method):
    values, model = (spec.TABLE1, "four_contact") if case == "paper" else _BY_ID[case]
    root = reference_crossings(values, model, *RANGE)[index]
    # the range end lies rel beyond the root (root inside) or rel short of it (outside)
    if end == "hi":
        lo, hi = RANGE[0], root.speed * (1 + rel if inside else 1 - rel)
    else:
        lo, hi = root.speed * (1 - rel if inside else 1 + rel), RANGE[1]
    result = critical_speeds(params_of(values, model), (lo, hi), method=method)
    assert_matches_reference(result, values, model, lo, hi)
    speeds = [c.speed for c in result.crossings]
    near = [s for s in speeds if abs(s - root.speed) <= RTOL * root.speed]
    assert len(near) == (1 if inside else 0)
    if end == "lo" and not inside and root.direction == DESTABILISING:
        assert result.critical_speed == lo  # already unstable at the low end


# -- close to a fold: two crossings about to merge (a branch appears) --------------------


@pytest.fixture
def fold(spec):
    """The contact stiffness at which two crossings appear for the paper preset (alpha = pi/6).

    Found by bisection on the reference count (0 below, 2 above), to float resolution.
    """
    return spec.TABLE1, fold_value(spec.TABLE1, "four_contact", "k", 2.0e5, 3.0e5)[1]


@pytest.mark.parametrize("offset", [1e-8, 1e-6, 1e-5, 1e-3])
def test_accuracy_next_to_a_fold(fold, offset):
    """Two crossings 0.1 % .. 50 % apart: each still to 1e-10.

    (Double-precision matrices bound what is attainable: the roots of the float model lie
    about 1e-11, 1e-12, 4e-13, 1e-13 from the exact ones at these offsets.)
    """
    base, k_fold = fold
    values = dict(base, k=k_fold * (1 + offset))
    ref = reference_crossings(values, "four_contact", *RANGE)
    assert [c.direction for c in ref] == [DESTABILISING, STABILISING]
    result = critical_speeds(params_of(values, "four_contact"), RANGE)
    assert_matches_reference(result, values, "four_contact", *RANGE, rtol=1e-10)


# Within a few 1e-14 (relative, in k) of the fold the float matrices themselves decide: the
# rounding of their entries (a few units in the last place) moves the fold by about that much,
# so no double-precision model can say whether the window exists; brakectl must refuse. From
# about 1e-13 on the exact arithmetic on the stored matrices decides, and the answer holds for
# every rounding of the entries (first order); the speeds then lie within the root shift that
# rounding causes near a double root (largest measured error against the 50-digit reference:
# 3.7e-9 at 1e-13, 3.4e-9 at 3e-13, 1.7e-9 at 1e-12, relative), so they are checked to 1e-8.
FOLD_CASES = [(-1e-12, 0), (-3e-13, 0), (-1e-13, 0), (-3e-14, None), (-1e-14, None),
              (1e-14, None), (3e-14, None), (1e-13, 2), (3e-13, 2), (1e-12, 2)]


@pytest.mark.parametrize(("offset", "count"), FOLD_CASES,
                         ids=[f"{o:+.0e}-{'refused' if c is None else c}" for o, c in FOLD_CASES])
def test_fold_answer_is_the_reference_or_a_refusal(fold, offset, count):
    """At each offset the reference count with its speeds, or (only where the rounding of the
    matrix entries could decide) a CertificationError; never a wrong count."""
    base, k_fold = fold
    values = dict(base, k=k_fold * (1 + offset))
    ref = reference_crossings(values, "four_contact", *RANGE)
    assert len(ref) == (2 if offset > 0 else 0)  # the exact model: a window above the fold
    params = params_of(values, "four_contact")
    if count is None:
        with pytest.raises(CertificationError, match="rounding of its matrix entries"):
            critical_speeds(params, RANGE)
        return
    result = critical_speeds(params, RANGE)
    assert_matches_reference(result, values, "four_contact", *RANGE, rtol=1e-8)
    assert len(result.crossings) == count


# -- larger speed families: the adaptive scan against a dense sweep ------------------------


def random_family(rng, n: int, centrifugal: bool) -> brakectl.SpeedFamily:
    """A brake-like family: friction damping C1/speed, circulatory K0, gyroscopic G."""
    M = np.diag(rng.uniform(0.5, 2.0, n))
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    K_sym = Q @ np.diag(np.sort(rng.uniform(1.0, 4.0, n)) ** 2 * 100) @ Q.T
    S = rng.standard_normal((n, n))
    K0 = K_sym + rng.uniform(20, 200) * (S - S.T)  # friction makes K non-symmetric
    B0, B1, R = (rng.standard_normal((n, n)) for _ in range(3))
    C0 = 0.02 * (B0 @ B0.T) / n
    C1 = rng.uniform(1, 50) * (B1 @ B1.T) / n
    G = rng.uniform(0.01, 0.3) * (R - R.T)  # skew-symmetric
    K2 = 1e-3 * np.diag(rng.uniform(0, 1, n)) if centrifugal else np.zeros((n, n))
    return brakectl.SpeedFamily(M=M, C0=C0, C1=C1, G=G, K0=K0, K2=K2,
                                dofs=tuple(f"x{i}" for i in range(n)))


def state_matrices(f: brakectl.SpeedFamily, speeds) -> np.ndarray:
    """``A(s)`` for each speed, typed here from the family's definition."""
    s = np.atleast_1d(np.asarray(speeds, dtype=float))[:, None, None]
    n = f.n
    Minv = np.linalg.inv(f.M)
    A = np.zeros((s.shape[0], 2 * n, 2 * n))
    A[:, :n, n:] = np.eye(n)
    A[:, n:, :n] = -Minv @ (f.K0 + s**2 * f.K2)
    A[:, n:, n:] = -Minv @ (f.C0 + f.C1 / s + s * f.G)
    return A


def dense_crossings(f, lo, hi, points=4000):
    """Crossings from a dense log sweep: track each eigenvalue, bisect its real part."""
    s = np.geomspace(lo, hi, points)
    W = np.linalg.eigvals(state_matrices(f, s))
    tracked = np.empty_like(W)
    tracked[0] = W[0]
    for i in range(1, points):
        _, cols = linear_sum_assignment(np.abs(tracked[i - 1][:, None] - W[i][None, :]))
        tracked[i] = W[i][cols]
    out = []
    for j in range(W.shape[1]):
        re = tracked[:, j].real
        for i in np.flatnonzero(np.sign(re[:-1]) * np.sign(re[1:]) < 0):
            if tracked[i, j].imag < 0:
                continue  # one of each conjugate pair
            omega = 0.5 * (tracked[i, j].imag + tracked[i + 1, j].imag)

            def re_near(x, omega=omega):
                w = np.linalg.eigvals(state_matrices(f, x)[0])
                return w[np.argmin(np.abs(w - 1j * omega))].real

            speed = brentq(re_near, s[i], s[i + 1], xtol=1e-12 * s[i], rtol=1e-14)
            out.append((speed, DESTABILISING if re[i + 1] > 0 else STABILISING, omega))
    ends = tuple(int(np.sum(W[k].real > 0)) for k in (0, -1))
    return sorted(out), ends


FAMILY_CASES = [pytest.param(seed, n, seed % 3 == 2, id=f"n{n}-seed{seed}"
                             + ("-K2" if seed % 3 == 2 else ""))
                for seed, n in zip(range(101, 109), (3, 4, 5, 6, 3, 4, 5, 6), strict=True)]


@pytest.mark.parametrize(("seed", "n", "centrifugal"), FAMILY_CASES)
def test_scan_on_larger_families_equals_dense_sweep(seed, n, centrifugal):
    f = random_family(np.random.default_rng(seed), n, centrifugal)
    lo, hi = 0.01, 1e3
    ref, ends = dense_crossings(f, lo, hi)
    assert ref, "the random family should have crossings in range"
    result = critical_speeds(f, (lo, hi))
    assert result.method == "scan"
    got = [(c.speed, c.direction, 2 * math.pi * c.frequency_hz) for c in result.crossings]
    assert len(got) == len(ref), (got, ref)
    for (s, d, w), (s_ref, d_ref, w_ref) in zip(got, ref, strict=True):
        assert s == pytest.approx(s_ref, rel=1e-9)
        assert d == d_ref
        assert w == pytest.approx(w_ref, rel=1e-3)  # the dense omega is a sample mean
    assert result.unstable_poles == ends
    net = sum(2 if d == DESTABILISING else -2 for _, d, _ in ref)
    assert ends[0] + net == ends[1]


EXCEPTIONAL_POINT = {  # seed 12, set 30 of draw_brake: a stable pair turns real
    "r": 0.1971308747165066, "h": 0.0167616372486697, "I_D1": 1.55239826607377,
    "I_D2": 0.6375229775908126, "I_D3": 0.795139399628163, "k_t": 202314.46537519718,
    "d_t": 0.027985265289827685, "k": 26479399.481037483, "d": 1.5016536018108722,
    "N0": 184.78598836445073, "mu": 0.6918742954659118, "alpha": 0.8814272188075457}


# At about 19176 rad/s two stable eigenvalues (Re = -55) meet and turn real (an exceptional
# point): their condition numbers grow without bound, so only the scan's Byers test (distance
# to the imaginary axis larger than the change of A over the interval) can certify the range.
def test_scan_certifies_a_stable_exceptional_point():
    values, model, lo, hi = EXCEPTIONAL_POINT, "four_contact", 1e4, 1e5
    for s, kind in ((1.91e4, "complex"), (1.92e4, "real")):  # the pair, by numpy
        w = np.sort_complex(np.linalg.eigvals(state_matrix(values, model, s)))[:2]
        assert np.all(w.real < -50) and (np.all(w.imag == 0) == (kind == "real"))
    result = critical_speeds(params_of(values, model), (lo, hi), method="scan")
    assert_matches_reference(result, values, model, lo, hi)


# -- divergence (a real eigenvalue through 0) with centrifugal stiffness K2 ----------------


def divergence_family(s1, s2, n, rng_seed=0):
    """``K(s)`` with eigenvalues ``s^2 - s1^2`` and ``s2^2 - s^2`` (plus stiff others).

    With damping ``C0`` positive definite and skew ``G``, Kelvin-Tait-Chetaev gives the
    exact count: the unstable poles are the negative eigenvalues of ``K(s)`` — one below
    ``s1``, none between ``s1`` and ``s2``, one above ``s2``. Rotated by a random
    orthogonal ``Q`` so no matrix is diagonal.
    """
    Q, _ = np.linalg.qr(np.random.default_rng(rng_seed).standard_normal((n, n)))

    def rot(d):
        return Q @ d @ Q.T

    G = np.zeros((n, n))
    G[0, 1], G[1, 0] = 0.05, -0.05
    return brakectl.SpeedFamily(
        M=np.eye(n), C0=0.3 * np.eye(n), C1=np.zeros((n, n)), G=rot(G),
        K0=rot(np.diag([-s1**2, s2**2] + [50.0] * (n - 2))),
        K2=rot(np.diag([1.0, -1.0] + [0.0] * (n - 2))), dofs=tuple(f"x{i}" for i in range(n)))


@pytest.mark.parametrize(("s1", "s2"), [(3.1, 310.0), (10.37, 10.47), (10.37, 10.38)],
                         ids=["wide-window", "window-1%", "window-0.1%"])
@pytest.mark.parametrize("n", [2, 3])
@pytest.mark.parametrize("method", ["auto", "scan"])
def test_divergences_through_zero(s1, s2, n, method):
    f = divergence_family(s1, s2, n)
    # the closed form, checked once by numpy: one unstable pole outside the window only
    for s, count in ((0.5 * s1, 1), (math.sqrt(s1 * s2), 0), (2 * s2, 1)):
        assert int(np.sum(np.linalg.eigvals(state_matrices(f, s)[0]).real > 0)) == count
    result = critical_speeds(f, RANGE, method=method)
    assert [(c.direction, c.frequency_hz) for c in result.crossings] == [
        (STABILISING, 0.0), (DESTABILISING, 0.0)], result.summary
    assert result.crossings[0].speed == pytest.approx(s1, rel=1e-12)
    assert result.crossings[1].speed == pytest.approx(s2, rel=1e-12)
    assert result.unstable_poles == (1, 1)
    assert result.critical_speed == RANGE[0]


def test_divergence_speeds_in_closed_form():
    """``K(s) = Q diag(k_i - s^2 c_i) Q^T``: ``det K = 0`` exactly at ``s_i = sqrt(k_i / c_i)``.

    With ``C0`` positive definite the poles in the right half-plane are the negative
    eigenvalues of ``K(s)`` (Kelvin-Tait-Chetaev): one more after each ``s_i``.
    """
    rng = np.random.default_rng(5)
    n = 4
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    k = np.array([100.0, 400.0, 900.0, 1600.0])
    soft = rng.uniform(0.5, 2.0, n)  # centrifugal softening
    f = brakectl.SpeedFamily(M=np.eye(n), C0=0.5 * np.eye(n), C1=np.zeros((n, n)),
                             G=np.zeros((n, n)), K0=Q @ np.diag(k) @ Q.T,
                             K2=-Q @ np.diag(soft) @ Q.T, dofs=tuple(f"x{i}" for i in range(n)))
    expected = np.sort(np.sqrt(k / soft))
    result = critical_speeds(f, RANGE)
    assert [c.direction for c in result.crossings] == [DESTABILISING] * n
    np.testing.assert_allclose([c.speed for c in result.crossings], expected, rtol=1e-12)
    assert result.unstable_poles == (0, n)


# -- arguments ---------------------------------------------------------------------------


@pytest.mark.parametrize("speed_range", [(5.0, 1.0), (0.0, 1.0), (-1.0, 1.0), (1.0, 1.0),
                                         ("abc", 1.0), (1.0, float("inf")), (1.0,)],
                         ids=["reversed", "zero", "negative", "empty", "text", "inf", "one"])
def test_bad_range_raises_value_error(speed_range):
    with pytest.raises(ValueError, match="speed"):
        critical_speeds(brakectl.preset("paper"), speed_range)


def test_unknown_method_raises_value_error():
    with pytest.raises(ValueError, match="'newton'"):
        critical_speeds(brakectl.preset("paper"), RANGE, method="newton")


def test_brake_keys_are_the_parameter_fields():
    """The reference reads every brake parameter the package has, no more, no fewer."""
    import dataclasses

    assert set(BRAKE_KEYS) == {f.name for f in dataclasses.fields(brakectl.BrakeParams)}
