"""Critical values of any parameter (``brakectl.critical_values``) against independent references.

* The paper brake's critical ``mu``, ``k``, ``d_t``, ``r``, ``I_D1`` at a fixed speed: ``brentq``
  on the largest real part of ``numpy.linalg.eigvals`` of the state matrix typed from the model
  spec in ``tests/reference_crossings.py`` (mpmath entries, no brakectl), bracketed on a dense
  grid of the parameter.
* ``alpha``: the same on a dense grid of 3000 angles (the Hurwitz determinant in
  ``tan(alpha/2)`` is what brakectl uses; the reference knows nothing of it).
* A model file's friction factor: at each crossing the model is rebuilt by hand from the
  ``.npz`` matrices written by the test (numpy only) and must have an eigenvalue on the axis,
  with the unstable count changing across it as the crossing says.
* A closed loop's critical velocity gain: ``brakectl.smallest_velocity_gain`` (IPOPT on the
  crossing curves, a different algorithm) with the speed range ending at the fixed speed, and
  the brake's own ``d_t`` (the velocity feedback ``g I`` adds ``g`` to ``d_t``).
* ``name="speed"``: ``brakectl.critical_speeds``.
* The sweep family (``brakectl.models.sweep``) against ``with_value`` state matrices at values
  the fit never saw.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import TABLE1
from reference_crossings import state_matrix
from scipy.optimize import brentq

import brakectl
from brakectl.cli import main
from brakectl.models.contract import Model
from brakectl.models.sweep import FIT_RTOL, sweep

RTOL = 1e-11
"""On the crossing values (the issue asks for 1e-9): the largest error measured against the
references below is 1.6e-12 (the paper brake's k at 10 rad/s; mu: 1.4e-13; closed loops
and model files: at most 9e-13). disk_brake100 has its own (1e-9: ``K`` is conditioned
1.5e8 at its divergences, measured 1.7e-10)."""


def growth(values: dict, speed: float) -> float:
    """Largest real part of the spec brake's poles (numpy eigvals of the typed matrices)."""
    return float(np.linalg.eigvals(state_matrix(values, "four_contact", speed)).real.max())


def brentq_crossings(eigs, grid) -> list[tuple[float, str]]:
    """Every change of the unstable count of ``eigs(x)`` (an array of eigenvalues) between
    neighbours of ``grid``, located by ``brentq`` on the real part of the eigenvalue that
    crosses there: the ``c``-th largest real part (0-based) for a count rising from ``c``,
    the ``c``-th for one falling to ``c``."""
    counts = [int(np.sum(eigs(x).real > 0)) for x in grid]
    out = []
    for a, b, ca, cb in zip(grid[:-1], grid[1:], counts[:-1], counts[1:], strict=True):
        if ca == cb:
            continue
        k = min(ca, cb)

        def f(x, k=k):
            return float(np.sort(eigs(x).real)[::-1][k])

        out.append((brentq(f, a, b, xtol=1e-15, rtol=1e-15, maxiter=200),
                    "destabilising" if cb > ca else "stabilising"))
    return out


def reference_values(name: str, lo: float, hi: float, speed: float, n: int = 400,
                     base: dict | None = None) -> list[tuple[float, str]]:
    """The spec brake's crossings in ``name`` over a grid of ``n`` values, by ``brentq``."""
    base = dict(TABLE1 if base is None else base)
    return brentq_crossings(
        lambda v: np.linalg.eigvals(state_matrix({**base, name: v}, "four_contact", speed)),
        np.linspace(lo, hi, n))


@pytest.mark.parametrize(("name", "lo", "hi", "speed"), [
    ("mu", 0.0, 1.0, 7.0), ("mu", 0.0, 2.0, 6.0), ("k", 0.0, 1e7, 10.0),
    ("d_t", 0.0, 10.0, 10.0), ("r", 0.05, 0.3, 10.0), ("I_D1", 0.1, 0.3, 5.0),
])
def test_paper_brake_parameters_match_brentq_on_the_spec_eigenvalues(name, lo, hi, speed):
    cv = brakectl.critical_values(brakectl.preset("paper"), name, (lo, hi), speed=speed)
    ref = reference_values(name, lo, hi, speed)
    assert len(ref) >= 1
    assert [c.direction for c in cv] == [d for _, d in ref]
    for c, (v, _) in zip(cv, ref, strict=True):
        assert c.value == pytest.approx(v, rel=RTOL, abs=RTOL * (hi - lo))
        # the frequency: the crossing eigenvalue of the typed matrices at the reference value
        p = np.linalg.eigvals(state_matrix({**TABLE1, name: v}, "four_contact", speed))
        assert c.frequency_hz == pytest.approx(p.imag.max() / (2 * math.pi), rel=1e-9)
    assert cv.method == "hurwitz"
    lower = growth({**TABLE1, name: lo}, speed) > 0
    assert (cv.critical_value == lo) == lower


SWEPT = {"mu": (0.0, 2.0), "k": (0.0, 1e8), "d": (0.0, 1e3), "alpha": (0.01, 3.13),
         "I_D1": (0.02, 2.0), "r": (0.05, 0.3), "h": (0.005, 0.05), "N0": (0.0, 3e4),
         "d_t": (0.0, 10.0), "k_t": (1e5, 1e8), "I_D3": (0.02, 2.0)}


def test_random_brakes_every_field_against_grid_counts_of_the_spec_matrices():
    """Seeded brake parameter sets far from the presets (the distribution of
    test_critical_speed.py) at random speeds, every field swept: the unstable counts at both
    ends equal those of the spec's typed matrices, every count change on a 150-point grid is
    accounted for by the crossings, and across each crossing the count changes as it says."""
    from test_critical_speed import draw_brake, params_of

    rng = np.random.default_rng(1818)
    for i in range(6):
        model = ("four_contact", "two_contact")[i % 2]
        values = draw_brake(rng)
        params = params_of(values, model)
        speed = float(np.exp(rng.uniform(0.0, math.log(1000.0))))
        for name, (lo, hi) in SWEPT.items():
            if name == "alpha" and model == "two_contact":
                continue

            def count(v, name=name, values=values, model=model, speed=speed):
                A = state_matrix({**values, name: float(v)}, model, speed)
                return int(np.sum(np.linalg.eigvals(A).real > 0))

            cv = brakectl.critical_values(params, name, (lo, hi), speed=speed)
            grid = [count(v) for v in np.linspace(lo, hi, 150)]
            assert cv.unstable_poles == (grid[0], grid[-1]), (i, name)
            assert sum(abs(b - a) for a, b in zip(grid[:-1], grid[1:], strict=True)) <= \
                sum(c.poles for c in cv), (i, name)
            for c in cv:
                d = 1e-7 * (hi - lo)
                step = count(c.value + d) - count(c.value - d)
                assert step == (c.poles if c.direction == "destabilising" else -c.poles)


def test_critical_mu_unstable_at_zero_friction_and_the_json_shape():
    """At 7 rad/s the paper brake is unstable without friction and the friction damping
    ``mu h^2 N0 / (2 r speed)`` restabilises it: the critical value is the lower end."""
    cv = brakectl.critical_values(brakectl.preset("paper"), "mu", (0.0, 1.0), speed=7.0)
    d = json.loads(json.dumps(cv.to_dict()))
    assert set(d) == {"name", "unit", "speed", "method", "value_range", "critical_value",
                      "unstable_poles", "crossings", "summary"}
    assert d["name"] == "mu" and d["speed"] == 7.0 and d["value_range"] == [0.0, 1.0]
    assert d["critical_value"] == 0.0 and d["unstable_poles"] == [2, 0]
    assert [set(c) for c in d["crossings"]] == [{"value", "direction", "frequency_hz", "poles"}]
    assert "unstable at the range's lower end" in d["summary"]
    assert cv.unstable_poles == (
        int(np.sum(np.linalg.eigvals(state_matrix({**TABLE1, "mu": 0.0}, "four_contact",
                                                  7.0)).real > 0)),
        int(np.sum(np.linalg.eigvals(state_matrix({**TABLE1, "mu": 1.0}, "four_contact",
                                                  7.0)).real > 0)))


def test_alpha_matches_a_dense_angle_grid_and_brentq():
    lo, hi = 0.02, 3.12
    for speed in (5.0, 8.0):
        cv = brakectl.critical_values(brakectl.preset("paper"), "alpha", (lo, hi), speed=speed)
        ref = reference_values("alpha", lo, hi, speed, n=3000)
        assert [c.direction for c in cv] == [d for _, d in ref]
        for c, (v, _) in zip(cv, ref, strict=True):
            assert c.value == pytest.approx(v, rel=RTOL)
        assert cv.sweep.dependence == "tan half-angle"


def test_alpha_across_a_right_angle_uses_two_pieces_and_finds_a_crossing_above_it():
    """With mu = 0.6 at 7 rad/s a crossing lies above alpha = pi/2 (checked by the grid)."""
    base = {**TABLE1, "mu": 0.6}
    p = brakectl.preset("paper").with_value("mu", 0.6)
    ref = reference_values("alpha", 0.1, 3.0, 7.0, n=3000, base=base)
    cv = brakectl.critical_values(p, "alpha", (0.1, 3.0), speed=7.0)
    assert len(cv.sweep.pieces) == 2
    assert [c.direction for c in cv] == [d for _, d in ref]
    assert [c.value for c in cv] == pytest.approx([v for v, _ in ref], rel=RTOL)


def test_alpha_of_a_static_loop_is_counted_in_tan_half_alpha_and_of_a_dynamic_one_refused():
    """A velocity feedback g I adds g to d_t: the loop's alpha crossings are the brake's
    with d_t + g (brentq on the spec's matrices)."""
    p = brakectl.preset("paper")
    loop = brakectl.closed_loop(p, 0.2 * np.eye(2), sensors=("q1_dot", "q2_dot"))
    cv = brakectl.critical_values(loop, "alpha", (0.02, 3.12), speed=6.0)
    ref = reference_values("alpha", 0.02, 3.12, 6.0, n=3000, base={**TABLE1, "d_t": 0.3})
    assert cv.sweep.dependence == "tan half-angle" and len(ref) >= 1
    assert [c.direction for c in cv] == [d for _, d in ref]
    assert [c.value for c in cv] == pytest.approx([v for v, _ in ref], rel=RTOL)
    lagged = brakectl.closed_loop(p, np.eye(2), sensors=("q1_dot", "q2_dot"),
                                  actuator_lag=1e-4)
    with pytest.raises(ValueError, match="not enter as a Laurent polynomial"):
        brakectl.critical_values(lagged, "alpha", (0.1, 1.0), speed=6.0)


def test_a_narrow_unstable_window_a_coarse_grid_misses():
    """I_D1 at 5 rad/s: unstable only for 0.161 < I_D1 < 0.178, between two points of a
    grid with step 0.02 (the baseline of analyses/benchmark_critical_values.py misses it)."""
    cv = brakectl.critical_values(brakectl.preset("paper"), "I_D1", (0.1, 0.3), speed=5.0)
    assert [c.direction for c in cv] == ["destabilising", "stabilising"]
    coarse = np.linspace(0.1, 0.3, 11)
    assert all(growth({**TABLE1, "I_D1": v}, 5.0) < 0 for v in coarse)
    mid = 0.5 * (cv[0].value + cv[1].value)
    assert growth({**TABLE1, "I_D1": mid}, 5.0) > 0


# --- a model file with a named friction factor --------------------------------------------

def _toy_matrices():
    """Four modes, two pairs coupled by a circulatory friction stiffness (mode coupling),
    light proportional damping and a friction-direction damping ``C1``."""
    rng = np.random.default_rng(18)
    Q, _ = np.linalg.qr(rng.standard_normal((4, 4)))
    K0 = Q @ np.diag([1.0e6, 1.3e6, 4.0e6, 4.6e6]) @ Q.T
    S = np.zeros((4, 4))
    S[0, 1], S[1, 0], S[2, 3], S[3, 2] = 2.0e5, -2.0e5, 5.0e5, -5.0e5
    KR = Q @ S @ Q.T
    M = np.eye(4)
    C0 = 2e-5 * K0 + 0.5 * np.eye(4)
    C1 = Q @ np.diag([30.0, 0.0, 60.0, 0.0]) @ Q.T
    return {"M": M, "C0": C0, "C1": C1, "K0": K0, "KR": KR}


@pytest.fixture
def toy_file(tmp_path):
    m = _toy_matrices()
    np.savez(tmp_path / "toy.npz", **m)
    (tmp_path / "toy.toml").write_text(
        'name = "toy"\n[parameters]\nfriction = 0.3\n[matrices]\n'
        'M = "toy.npz:M"\nC0 = "toy.npz:C0"\nC1 = { file = "toy.npz:C1", times = "friction" }\n'
        'K0 = ["toy.npz:K0", { file = "toy.npz:KR", times = "friction" }]\n')
    return tmp_path / "toy.toml"


def _toy_state(f: float, speed: float) -> np.ndarray:
    m = _toy_matrices()
    C = m["C0"] + f * m["C1"] / speed
    K = m["K0"] + f * m["KR"]
    Minv = np.linalg.inv(m["M"])
    return np.block([[np.zeros((4, 4)), np.eye(4)], [-Minv @ K, -Minv @ C]])


def test_model_file_friction_factor_against_the_model_rebuilt_by_hand(toy_file):
    model = brakectl.load_model(toy_file)
    speed = 20.0
    cv = brakectl.critical_values(model, "friction", (0.0, 3.0), speed=speed)
    assert cv.method == "scan" and cv.sweep.dependence == "affine" and len(cv) >= 2
    counts = [int(np.sum(np.linalg.eigvals(_toy_state(f, speed)).real > 0)) for f in (0.0, 3.0)]
    assert cv.unstable_poles == tuple(counts)
    for c in cv:
        p = np.linalg.eigvals(_toy_state(c.value, speed))
        near = p[np.argmin(np.abs(p - 2j * math.pi * c.frequency_hz))]
        assert abs(near.real) < 1e-8 * abs(near)  # on the axis, at the stated frequency
        assert near.imag == pytest.approx(2 * math.pi * c.frequency_hz, rel=1e-9)
        d = 1e-5 * c.value
        below, above = (int(np.sum(np.linalg.eigvals(_toy_state(x, speed)).real > 0))
                        for x in (c.value - d, c.value + d))
        assert above - below == (2 if c.direction == "destabilising" else -2)


def test_disk_brake100_critical_friction_against_the_generalised_eigenvalues_of_K():
    """disk_brake100 (NLEVP; K = K1 + friction KR does not depend on the speed): at 4 pi rad/s
    its crossings in friction 0..1.5 are real poles through 0 where det K vanishes, i.e. the
    real generalised eigenvalues of (K1, -KR) (scipy, from the .mat file read here); the
    unstable counts at the ends from numpy eigvals of the state matrix built by hand."""
    import scipy.io
    import scipy.linalg

    from brakectl.models.model_file import DATA

    mat = scipy.io.loadmat(DATA / "disk_brake100" / "disk_brake100.mat")
    speed = 4 * math.pi
    t = scipy.linalg.eigvals(mat["K1"], -mat["KR"])
    t = np.sort(t[np.abs(t.imag) <= 1e-9 * np.abs(t)].real)
    ref = t[(t > 0) & (t < 1.5)]
    cv = brakectl.critical_values(brakectl.load_model("disk_brake100"), "friction", (0.0, 1.5),
                                  speed=speed)
    assert [c.frequency_hz for c in cv] == [0.0] * len(ref) and len(ref) == 2
    assert [c.value for c in cv] == pytest.approx(list(ref), rel=1e-9)  # cond K ~ 1.5e8

    def count(f):
        M, D1, DR, DG = (mat[k] for k in ("M", "D1", "DR", "DG"))
        K = mat["K1"] + f * mat["KR"]
        C = D1 + f * DR / speed + speed * DG
        A = np.block([[np.zeros_like(M), np.eye(len(M))],
                      [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
        return int(np.sum(np.linalg.eigvals(A).real > 0))

    assert cv.unstable_poles == (count(0.0), count(1.5))
    assert [c.direction for c in cv] == ["destabilising", "destabilising"]


def test_speed_independent_model_needs_no_speed_and_a_given_one_is_noted(tmp_path):
    m = _toy_matrices()
    np.savez(tmp_path / "still.npz", **m)
    (tmp_path / "still.toml").write_text(
        '[parameters]\nfriction = 0.3\n[matrices]\nM = "still.npz:M"\nC0 = "still.npz:C0"\n'
        'K0 = ["still.npz:K0", { file = "still.npz:KR", times = "friction" }]\n')
    model = brakectl.load_model(tmp_path / "still.toml")
    cv = brakectl.critical_values(model, "friction", (0.0, 3.0))
    assert cv.speed is None and cv.to_dict()["speed"] is None and cv.note is None
    noted = brakectl.critical_values(model, "friction", (0.0, 3.0), speed=10.0)
    assert noted.speed is None and "does not depend on the speed" in noted.note
    assert [c.value for c in noted] == [c.value for c in cv]
    # the reference: the hand-built matrices (no C1), brentq on the crossing eigenvalue

    def eigs(f):
        A = _toy_state(f, 1.0)
        A[4:, 4:] = -m["C0"]
        return np.linalg.eigvals(A)

    ref = brentq_crossings(eigs, np.linspace(0.0, 3.0, 600))
    assert [c.direction for c in cv] == [d for _, d in ref]
    assert [c.value for c in cv] == pytest.approx([v for v, _ in ref], rel=RTOL)


def test_a_range_through_zero_is_shifted_and_gives_the_crossings_of_a_positive_range(toy_file):
    model = brakectl.load_model(toy_file)
    through = brakectl.critical_values(model, "friction", (-0.5, 3.0), speed=20.0)
    above = brakectl.critical_values(model, "friction", (0.05, 3.0), speed=20.0)
    assert through.sweep.shift > 0 and above.sweep.shift == 0
    assert through.sweep.variable_range[0] > 0
    kept = [c for c in through if c.value >= 0.05]
    assert [c.value for c in kept] == pytest.approx([c.value for c in above], rel=1e-9)
    p = brakectl.preset("paper")  # the Hurwitz path with a shift: mu from 0
    assert brakectl.critical_values(p, "mu", (0.0, 1.0), speed=7.0).sweep.shift == 1.0


# --- closed loops -------------------------------------------------------------------------

def test_closed_loop_gain_matches_smallest_velocity_gain_and_the_brakes_own_d_t():
    p = brakectl.preset("paper")
    loop = brakectl.closed_loop(p, np.eye(2), sensors=("q1_dot", "q2_dot"))
    for speed in (10.0, 30.0):
        cv = brakectl.critical_values(loop, "gain", (0.0, 20.0), speed=speed)
        (c,) = cv.crossings
        assert c.direction == "stabilising"
        # IPOPT on the crossing curves over speeds 1..speed: the range end is active
        best = brakectl.smallest_velocity_gain(p, (1.0, speed))
        assert best.active == "range end"
        assert c.value == pytest.approx(best.scale, rel=RTOL)  # measured 3.3e-13
        # velocity feedback g I adds g to the tilt damping d_t (docs/model.md)
        (dt,) = reference_values("d_t", 0.0, 10.0, speed)
        assert c.value + TABLE1["d_t"] == pytest.approx(dt[0], rel=RTOL)


def test_closed_loop_with_actuator_lag_is_scanned_and_matches_its_own_eigenvalues():
    p = brakectl.preset("paper")
    loop = brakectl.closed_loop(p, np.eye(2), sensors=("q1_dot", "q2_dot"), actuator_lag=1e-4)
    for name, lo, hi in (("gain", 0.0, 20.0), ("actuator_lag", 1e-6, 1e-2)):
        cv = brakectl.critical_values(loop, name, (lo, hi), speed=10.0)
        assert cv.method == "scan" and len(cv) == 1

        ref = brentq_crossings(lambda v, name=name: loop.with_value(name, v).poles(10.0),
                               np.geomspace(lo if lo > 0 else 1e-3, hi, 400))
        assert [c.direction for c in cv] == [d for _, d in ref]
        assert [c.value for c in cv] == pytest.approx([v for v, _ in ref], rel=RTOL)  # 9e-13


def test_speed_gives_the_crossings_of_critical_speeds():
    p = brakectl.preset("paper")
    loop = brakectl.closed_loop(p, np.eye(2), sensors=("q1_dot", "q2_dot"))
    for model in (p, loop):
        cv = brakectl.critical_values(model, "speed", (0.01, 1e4))
        cs = brakectl.critical_speeds(model, (0.01, 1e4))
        assert [(c.value, c.direction, c.frequency_hz) for c in cv] == \
            [(c.speed, c.direction, c.frequency_hz) for c in cs]
        assert cv.unstable_poles == cs.unstable_poles and cv.speed is None
        assert cv.critical_value == cs.critical_speed


# --- the sweep family and the model contract -------------------------------------------

@pytest.mark.parametrize(("name", "lo", "hi"), [
    ("mu", 0.0, 1.0), ("r", 0.05, 0.3), ("I_D1", 0.05, 0.5), ("h", 0.005, 0.05),
    ("N0", 0.0, 1e4)])
def test_sweep_family_equals_with_value_state_matrices_at_unseen_values(name, lo, hi):
    p = brakectl.preset("paper")
    sw = sweep(p, name, (lo, hi), speed=9.0)
    fam = sw.family
    for v in np.linspace(lo, hi, 13)[1:-1] * (1 + 1e-3):
        if v > hi:
            continue
        A = state_matrix({**TABLE1, name: float(v)}, "four_contact", 9.0)
        Af = fam.state_matrix(float(sw.variable_of(v)))
        size = np.maximum(np.abs(A), 1e-12 * np.abs(A).max())
        assert np.all(np.abs(Af - A) <= 10 * FIT_RTOL * size + 1e-13 * np.abs(A).max())
    assert (sw.shift > 0) == (lo <= 0)


def test_closed_loop_sweep_family_in_actuator_lag_has_its_1_over_tau_term():
    loop = brakectl.closed_loop(brakectl.preset("paper"), np.eye(2),
                                sensors=("q1_dot", "q2_dot"), actuator_lag=1e-4)
    sw = sweep(loop, "actuator_lag", (1e-5, 1e-3), speed=10.0)
    assert np.any(sw.family.A1) and sw.shift == 0
    for tau in (2.3e-5, 3.1e-4, 8.7e-4):
        ref = loop.with_value("actuator_lag", tau).state_matrix(10.0)
        got = sw.family.state_matrix(float(sw.variable_of(tau)))
        assert np.abs(got - ref).max() <= 1e-9 * np.abs(ref).max()


def test_every_model_kind_satisfies_the_contract(toy_file):
    p = brakectl.preset("paper")
    fam = brakectl.load_model(toy_file)
    loop = brakectl.closed_loop(p, np.eye(2), sensors=("q1_dot", "q2_dot"), actuator_lag=1e-4)
    state = brakectl.models.state_family.first_order(fam)
    from brakectl.models.contract import parameter_unit

    for model, name, unit in ((p, "k", "N/m"), (fam, "friction", "-"),
                              (loop, "actuator_lag", "s"), (loop, "mu", "-")):
        assert isinstance(model, Model)
        assert name in model.parameter_names()
        assert model.unit(name) == unit == parameter_unit(model, name)
        changed = model.with_value(name, 2 * model.value(name))
        assert changed.value(name) == 2 * model.value(name)
    assert isinstance(state, Model) and state.parameter_names() == ()
    assert not isinstance(np.eye(2), Model)


# --- one-line errors --------------------------------------------------------------------

@pytest.mark.parametrize(("args", "kwargs", "match"), [
    (("xx", (0, 1)), {"speed": 5.0}, "unknown parameter 'xx'"),
    (("mu", (0, 1)), {}, "depends on the disc speed"),
    (("mu", (1, 0)), {"speed": 5.0}, "lo < hi"),
    (("mu", (0, math.inf)), {"speed": 5.0}, "finite"),
    (("mu", (0, 3)), {"speed": 5.0}, r"brake.mu = 3.0 is out of range"),
    (("mu", "ab"), {"speed": 5.0}, "two numbers"),
    (("T_m", (1, 2)), {"speed": 5.0}, "does not depend on it"),
    (("mu", (0, 1)), {"speed": 0.0}, "not > 0"),
    (("speed", (1, 10)), {"speed": 5.0}, "leave speed out"),
])
def test_bad_input_is_a_one_line_value_error(args, kwargs, match):
    with pytest.raises(ValueError, match=match) as err:
        brakectl.critical_values(brakectl.preset("paper"), *args, **kwargs)
    assert "\n" not in str(err.value)


def test_a_parameter_that_is_not_laurent_is_refused_with_the_reason():
    """A first-order family whose A depends on p as 1/(p + 2): not Laurent in p."""
    A0 = np.array([[0.0, 1.0], [-4.0, -0.1]])
    A1 = np.array([[0.0, 0.0], [0.0, 1.0]])

    def make(p):
        return brakectl.StateFamily(A0 + A1 / (p + 2.0), np.zeros((2, 2)), np.zeros((2, 2)),
                                    np.zeros((2, 2)), states=("x", "v"), parameters={"p": p},
                                    rebuild=lambda name, v: make(v))

    model = make(1.0)
    for rng, why in (((-1.0, 1.0), "a term in 1/p needs a range above 0"),
                     ((0.5, 1.0), "powers -1..2")):
        with pytest.raises(ValueError, match=why) as err:
            brakectl.critical_values(model, "p", rng)
        assert "\n" not in str(err.value)
    with pytest.raises(ValueError, match="alpha is unused by the two_contact model"):
        brakectl.critical_values(brakectl.preset("two_contact"), "alpha", (0.1, 1), speed=5.0)


def test_an_undamped_mode_at_a_range_end_is_refused_not_counted_by_rounding():
    """examples/my_brake.toml at damping = 0: its pad modes are undamped, a pole sits on the
    axis (Re ~ 1e-9 of rounding); from damping = 0.01 on the crossing matches brentq on the
    model's poles."""
    from pathlib import Path

    model = brakectl.load_model(Path(__file__).resolve().parents[2] / "examples"
                                / "my_brake.toml")
    with pytest.raises(brakectl.CertificationError, match="on the imaginary axis within"):
        brakectl.critical_values(model, "damping", (0.0, 2.0), speed=10.0)
    cv = brakectl.critical_values(model, "damping", (0.01, 2.0), speed=10.0)
    ref = brentq_crossings(lambda v: model.with_value("damping", v).poles(10.0),
                           np.linspace(0.01, 2.0, 200))
    assert [c.direction for c in cv] == [d for _, d in ref] and len(ref) == 1
    assert [c.value for c in cv] == pytest.approx([v for v, _ in ref], rel=RTOL)  # 2e-13


def test_a_factor_scaling_part_of_the_mass_of_a_larger_model_is_refused():
    m = _toy_matrices()
    part = np.diag([0.5, 0.0, 0.0, 0.0])
    fam = brakectl.SpeedFamily.from_terms({"M": m["M"], "C0": m["C0"], "K0": m["K0"]},
                                          {"added_mass": {"M": part}}, {"added_mass": 1.0})
    with pytest.raises(ValueError, match="cannot sweep added_mass") as err:
        brakectl.critical_values(fam, "added_mass", (0.0, 2.0))
    assert "\n" not in str(err.value)


# --- command line -------------------------------------------------------------------------

def _run(capsys, argv):
    rc = main(argv)
    out, err = capsys.readouterr()
    return rc, out, err


def test_cli_json_matches_the_api_and_params_file(capsys, tmp_path):
    path = tmp_path / "brake.toml"
    brakectl.save_params(brakectl.preset("paper"), path)
    rc, out, _ = _run(capsys, ["critical-value", "--params", str(path), "--vary", "mu=0:1",
                               "--speed", "7", "--json"])
    assert rc == 0
    api = brakectl.critical_values(brakectl.preset("paper"), "mu", (0.0, 1.0), speed=7.0)
    assert json.loads(out) == json.loads(json.dumps(api.to_dict()))
    rc, out, _ = _run(capsys, ["critical-value", "--preset", "paper", "--vary", "mu=0:1",
                               "--speed", "7", "--set", "k=8e6"])
    assert rc == 0 and "(set k=8e6)" in out and "stabilising" in out


def test_cli_model_file_csv_plot_and_exit_statuses(capsys, tmp_path, toy_file):
    csv_path, png = tmp_path / "cv.csv", tmp_path / "cv.png"
    rc, out, err = _run(capsys, ["critical-value", "--model", str(toy_file), "--vary",
                                 "friction=0:3", "--speed", "20", "--csv", str(csv_path),
                                 "--plot", str(png)])
    assert rc == 0 and png.stat().st_size > 0
    rows = csv_path.read_text().splitlines()
    api = brakectl.critical_values(brakectl.load_model(toy_file), "friction", (0.0, 3.0),
                                   speed=20.0)
    assert rows[0] == "friction,direction,frequency_hz,growth_slope_1_s"
    assert len(rows) == 1 + len(api)
    assert [float(r.split(",")[0]) for r in rows[1:]] == [c.value for c in api]
    for argv, status, text in (
            (["--vary", "mu=0:1"], 2, "depends on the disc speed"),
            (["--vary", "mu=0:1:3", "--speed", "5"], 2, "not NAME=LO:HI"),
            (["--vary", "mu=a:1", "--speed", "5"], 2, "must be numbers"),
            (["--vary", "nope=0:1", "--speed", "5"], 2, "unknown parameter 'nope'"),
            (["--vary", "alpha=0.1:1", "--alpha", "30deg", "--speed", "5"], 2, "--alpha"),
            (["--vary", "speed=1:100", "--speed", "5"], 2, "leave speed out"),
            (["--vary", "speed=1:100", "--json"], 0, '"speed": null'),
            (["--vary", "alpha=10deg:170deg", "--speed", "5", "--json"], 0, '"alpha"')):
        rc, out, err = _run(capsys, ["critical-value", *argv])
        assert rc == status, err
        assert text in (err if status else out)
        if status:
            assert err.count("\n") == 1


def test_benchmark_critical_values_quick(monkeypatch):
    """The smoke run of analyses/benchmark_critical_values.py: where the grid finds a crossing
    it agrees with brakectl's (a different algorithm: eigenvalue grid + brentq)."""
    from pathlib import Path

    monkeypatch.syspath_prepend(str(Path(__file__).resolve().parents[2] / "analyses"))
    import benchmark_critical_values as bench

    monkeypatch.setattr(bench, "PAPER_GRIDS", (20,))
    out = bench.main(quick=True)
    cases = [k for k in out if isinstance(k, tuple)]
    assert len(cases) == 3
    for key in cases:
        r = out[key]
        assert r["crossings"] and r["brakectl_s"] > 0
        assert all(e <= 1e-7 for e in r["error"].values()), (key, r["error"])  # FE: ~1e-8
    assert out["random mu"]["sets"] == out["random k"]["sets"] == 4


# --- the models of an outside review of issue 18 ---------------------------------------------
# Formerly tests/test_review_issue18.py: critical values in any parameter, the new speed
# terms, product factors and complex matrices, on models written by the reviewer, each answer
# checked against a reference that does not go through brakectl:
# * numpy eigenvalues of state matrices assembled HERE from the matrices the test writes
#   (``_state``), on a grid of the parameter, each count change located by ``brentq`` on the
#   real part of the eigenvalue that crosses (a different algorithm from the certified scan
#   and from the Hurwitz polynomial);
# * closed forms derived here: the damped 2-DOF mode-coupling model (``_hoffmann_mu``) and the
#   Jeffcott rotor with internal damping, ``Omega = omega_n (1 + c_e / c_i)`` (Genta,
#   "Dynamics of Rotating Systems", Springer 2005, rotating damping; that test is in
#   models/test_speed_terms.py);
# * the slope ``d Re(lambda) / d value`` at a crossing from a central difference of numpy
#   eigenvalues.
# Tolerances are set just above what was measured on main at ff821cf (given at each).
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


def test_json_crossings_have_the_same_keys_whatever_is_varied():
    """REVIEW20 #7: ``--vary speed`` wrote ``{"speed": ...}`` per crossing where every other
    parameter writes ``{"value": ...}``. The reference for the speed is the paper brake's
    critical speed from :func:`brakectl.critical_speeds` (the speed scan, another engine
    than the sweep of ``critical_values``)."""
    p = brakectl.preset("paper")
    by_speed = json.loads(json.dumps(brakectl.critical_values(p, "speed", (1.0, 20.0)).to_dict()))
    by_mu = json.loads(json.dumps(brakectl.critical_values(p, "mu", (0.0, 1.0),
                                                          speed=7.0).to_dict()))
    assert set(by_speed) - {"speed_independent"} == set(by_mu)
    assert {k for c in by_speed["crossings"] for k in c} == \
        {k for c in by_mu["crossings"] for k in c} == {"value", "direction", "frequency_hz",
                                                      "poles"}
    assert by_speed["unit"] == "rad/s" and by_mu["unit"] == "-"
    ref = brakectl.critical_speeds(p, (1.0, 20.0)).critical_speed
    assert abs(by_speed["crossings"][0]["value"] - ref) <= 1e-9 * ref
