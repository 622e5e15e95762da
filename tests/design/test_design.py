"""Design analyses: sensitivities, worst case within tolerances, best design.

References, none computed through brakectl's design code:

* the brake's matrices: ``brakectl.brake_family`` (numpy assembly, itself tested against
  the spec) and the spec's matrices typed in ``reference_crossings``;
* derivatives: central differences of the exact crossing speeds of ``reference_crossings``
  (roots of the Hurwitz polynomial in 50-digit mpmath, nothing from brakectl), step
  ``1e-6 p`` (truncation ~1e-12 relative, rounding ~1e-44 / 1e-6);
* worst case and optimum: a dense grid of the box with the same exact critical speeds;
  the NLP's answer may not be worse than the best grid point and must equal the exact
  critical speed at the parameters it reports.
"""

from __future__ import annotations

import itertools
import json
import math

import mpmath
import numpy as np
import pytest
from conftest import ODD, TABLE1, make_params
from reference_crossings import (
    BRAKE_KEYS,
    fold_value,
    reference_critical_speed,
    reference_crossings,
    spec_matrices,
)

import brakectl
from brakectl.cli import main
from brakectl.design.space import BRAKE_FIELDS


def _speed_mp(values, model="four_contact", index=0):
    return reference_crossings(values, model, 0.01, 1e4)[index].speed_mp


def _central(values, name, model="four_contact", rel=1e-6, index=0, what="speed"):
    """Central difference of the exact crossing ``index`` with respect to ``name``."""
    p = values[name]
    h = rel * abs(p) if p else rel
    up, down = dict(values, **{name: p + h}), dict(values, **{name: p - h})
    step = (up[name] - down[name])  # the float step actually taken
    with mpmath.workdps(50):
        if what == "speed":
            diff = _speed_mp(up, model, index) - _speed_mp(down, model, index)
        else:
            diff = mpmath.mpf(reference_crossings(up, model, 0.01, 1e4)[index].omega) - \
                mpmath.mpf(reference_crossings(down, model, 0.01, 1e4)[index].omega)
        return float(diff / step)


# --- the brake's matrices as CasADi expressions ------------------------------------------


@pytest.mark.parametrize("model", ["four_contact", "two_contact"])
@pytest.mark.parametrize("values", [TABLE1, ODD], ids=["table1", "odd"])
def test_symbolic_matrices_entry_by_entry(values, model):
    """CasADi assembly vs numpy ``brake_family`` and the spec's typed matrices."""
    import casadi as ca

    from brakectl.design.space import brake_matrices_ca
    from brakectl.models.family import MATRICES

    fam = brakectl.brake_family(make_params(values, model))
    theta = ca.DM([values[k] for k in BRAKE_FIELDS])
    got = [np.asarray(ca.DM(X)) for X in brake_matrices_ca(theta, model)]
    for name, g in zip(MATRICES, got, strict=True):
        np.testing.assert_allclose(g, getattr(fam, name), rtol=1e-15, atol=0, err_msg=name)
    speed = 3.7  # against the spec's C(s) and K(s), a third independent typing
    with mpmath.workdps(30):
        _, C, K = spec_matrices(values, model, mpmath.mpf(speed))
    M, C1, C0, G, C2, Km1, K0, K1, K2 = got
    assert not (C2.any() or Km1.any() or K1.any() or K2.any())  # the brake has none of them
    np.testing.assert_allclose(C0 + C1 / speed + speed * G, np.array(C, dtype=float),
                               rtol=1e-14)
    np.testing.assert_allclose(K0, np.array(K, dtype=float), rtol=1e-15)


def test_brake_fields_are_the_reference_keys():
    assert set(BRAKE_FIELDS) == set(BRAKE_KEYS)


# --- sensitivities ------------------------------------------------------------------------


@pytest.mark.parametrize("model,values", [("four_contact", TABLE1), ("two_contact", ODD)])
def test_speed_gradient_vs_exact_central_differences(model, values):
    sens = brakectl.sensitivity(make_params(values, model))
    ref = reference_crossings(values, model, 0.01, 1e4)
    assert [round(c.speed, 9) for c in sens] == [round(c.speed, 9) for c in ref]
    c = sens[0]
    for name in BRAKE_FIELDS:
        if model == "two_contact" and name == "alpha":
            assert c.gradient[name] == 0.0  # alpha does not enter the two-contact brake
            continue
        expected = _central(values, name, model)
        # achieved: <= 1.1e-9 relative (I_D1 of the two-contact brake is the worst), also for
        # the tiny gradients (k, k_t: ~1e-9 rad/s per N/m), so no absolute tolerance
        assert c.gradient[name] == pytest.approx(expected, rel=1e-8, abs=0), name
        assert c.elasticity[name] == pytest.approx(values[name] * expected / ref[0].speed,
                                                   rel=1e-8, abs=0)


def test_stabilising_crossing_gradient_vs_exact_central_differences():
    """Every crossing is differentiated, not only the critical one: the two-contact brake
    with d = 8 N s/m has an unstable window 38..7165 rad/s (exact Hurwitz roots)."""
    values = dict(TABLE1, d=8.0)
    sens = brakectl.sensitivity(make_params(values, "two_contact"))
    ref = reference_crossings(values, "two_contact", 0.01, 1e4)
    assert [c.direction for c in sens] == ["destabilising", "stabilising"] == [
        c.direction for c in ref]
    for name in ("mu", "d", "I_D1", "k"):
        expected = _central(values, name, "two_contact", index=1)
        # achieved: <= 1.6e-12 relative (I_D1); the central difference's truncation ~1e-12
        assert sens[1].gradient[name] == pytest.approx(expected, rel=1e-11, abs=0), name


def test_frequency_gradient_vs_exact_central_differences():
    sens = brakectl.sensitivity(make_params(TABLE1))
    for name in ("mu", "k", "I_D1", "alpha"):
        # omega of the reference is a float: a wider step (1e-4 p) keeps rounding small;
        # achieved: <= 1.1e-8 relative (truncation of the wider step)
        expected = _central(TABLE1, name, rel=1e-4, what="omega") / (2 * math.pi)
        assert sens[0].frequency_gradient[name] == pytest.approx(expected, rel=1e-7), name


def test_sensitivity_results_and_json(tmp_path):
    sens = brakectl.sensitivity(brakectl.preset("paper"))
    assert len(sens) == 1 and list(sens)[0] is sens[0]
    d = json.loads(json.dumps(sens.to_dict()))
    assert set(d["crossings"][0]) >= {"speed", "gradient", "elasticity"}
    assert "Sensitivity(1 crossing in" in repr(sens)
    sens.to_csv(tmp_path / "s.csv")
    lines = (tmp_path / "s.csv").read_text().splitlines()
    assert len(lines) == 1 + len(BRAKE_FIELDS)
    ax = sens.plot()
    widths = sorted(abs(p.get_width()) for p in ax.patches)
    assert widths == pytest.approx(sorted(abs(e) for e in sens[0].elasticity.values()))


# --- a family with named factors (SpeedFamily.from_terms) ---------------------------------


def _factor_family(params, factors):
    """The brake as a family whose contact stiffness and damping are scaled by factors."""
    b = params.brake
    bare = brakectl.brake_family(params, k=0.0, d=0.0)
    beta = brakectl.contact_direction(params)
    Tk = b.k * np.outer(beta, [1.0, 0.0])
    Td = b.d * np.outer(beta, [1.0, 0.0])
    return brakectl.SpeedFamily.from_terms(
        {"M": bare.M, "C0": bare.C0, "C1": bare.C1, "G": bare.G, "K0": bare.K0, "K2": bare.K2},
        {"kc": {"K0": Tk}, "dc": {"C0": Td}}, dict(factors), dofs=bare.dofs)


def test_factor_family_sensitivity_is_the_chain_rule():
    fam = _factor_family(make_params(TABLE1), {"kc": 1.0, "dc": 1.0})
    sens = brakectl.sensitivity(fam)
    # d speed / d kc = k d speed / d k (the factor scales k), exact central differences
    assert sens[0].gradient["kc"] == pytest.approx(TABLE1["k"] * _central(TABLE1, "k"),
                                                   rel=1e-8)
    assert sens[0].gradient["dc"] == pytest.approx(TABLE1["d"] * _central(TABLE1, "d"),
                                                   rel=1e-8)


def _factor_model_file(folder):
    """:func:`_factor_family` as a TOML model file (npz parts, factors ``kc`` and ``dc``)."""
    params = make_params(TABLE1)
    bare = brakectl.brake_family(params, k=0.0, d=0.0)
    beta = brakectl.contact_direction(params)
    np.savez(folder / "parts.npz", M=bare.M, C0=bare.C0, C1=bare.C1, G=bare.G, K0=bare.K0,
             Tk=TABLE1["k"] * np.outer(beta, [1.0, 0.0]),
             Td=TABLE1["d"] * np.outer(beta, [1.0, 0.0]))
    path = folder / "brake.toml"
    path.write_text('name = "brake_factors"\n[parameters]\nkc = 1.0\ndc = 1.0\n[matrices]\n'
                    'M = "parts.npz:M"\nC1 = "parts.npz:C1"\nG = "parts.npz:G"\n'
                    'C0 = ["parts.npz:C0", { file = "parts.npz:Td", times = "dc" }]\n'
                    'K0 = ["parts.npz:K0", { file = "parts.npz:Tk", times = "kc" }]\n')
    return path


def test_cli_model_file_sensitivity_and_worst_case(capsys, tmp_path):
    """``--model FILE`` on the design commands: the factors of the file are the parameters."""
    path = str(_factor_model_file(tmp_path))
    rc, out, _ = _run(capsys, ["sensitivity", "--model", path, "--json"])
    d = json.loads(out)
    assert rc == 0 and set(d["values"]) == {"kc", "dc"}
    # d speed / d kc = k d speed / d k: exact central differences (achieved ~1e-10)
    assert d["crossings"][0]["gradient"]["kc"] == pytest.approx(
        TABLE1["k"] * _central(TABLE1, "k"), rel=1e-8)
    rc, out, _ = _run(capsys, ["worst-case", "--model", path, "--bound", "kc=0.9:1.1",
                               "--bound", "dc=0.9:1.1", "--json"])
    d = json.loads(out)
    corners = [reference_critical_speed(dict(TABLE1, k=TABLE1["k"] * a, d=TABLE1["d"] * b))
               for a, b in itertools.product((0.9, 1.1), repeat=2)]
    assert rc == 0 and d["speed"] == pytest.approx(min(corners), rel=1e-9)
    rc, out, err = _run(capsys, ["optimize", "--model", path, "--vary", "kc=0.5:1.5",
                                 "--min-torque", "100"])
    assert rc == 2 and "paper's brake (Params) only" in err and len(err.splitlines()) == 1
    rc, out, err = _run(capsys, ["worst-case", "--model", path, "--bound", "mu=0.2:0.3"])
    assert rc == 2 and "unknown parameter 'mu'" in err and "kc, dc" in err


def test_factor_family_worst_case_matches_brake_box():
    fam = _factor_family(make_params(TABLE1), {"kc": 1.0, "dc": 1.0})
    wc = brakectl.worst_case(fam, {"kc": (0.9, 1.1), "dc": (0.9, 1.1)})
    corners = [reference_critical_speed(dict(TABLE1, k=TABLE1["k"] * a, d=TABLE1["d"] * b))
               for a, b in itertools.product((0.9, 1.1), repeat=2)]
    # monotone in k and d over the box (signs of the gradients above): a corner is worst
    assert wc.speed <= min(corners) * (1 + 1e-10)
    assert wc.speed == pytest.approx(min(corners), rel=1e-9)


def test_factor_family_optimum_matches_exact_grid():
    fam = _factor_family(make_params(TABLE1), {"kc": 1.0, "dc": 1.0})
    best = brakectl.optimize(fam, vary={"kc": (0.5, 1.5), "dc": (0.5, 2.0)})
    grid = [reference_critical_speed(dict(TABLE1, k=TABLE1["k"] * a, d=TABLE1["d"] * b))
            for a in np.linspace(0.5, 1.5, 5) for b in np.linspace(0.5, 2.0, 5)]
    assert best.critical_speed >= max(grid) * (1 - 1e-12)
    exact = reference_critical_speed(dict(TABLE1, k=TABLE1["k"] * best.values["kc"],
                                          d=TABLE1["d"] * best.values["dc"]))
    assert best.critical_speed == pytest.approx(exact, rel=1e-12)
    assert best.active == {"kc": "lower", "dc": "upper"}


# --- worst case ---------------------------------------------------------------------------


def _dense(values, box, n, model="four_contact", lo=0.01):
    """Exact critical speed on an n x n grid of a 2-parameter box: [(speed, point)]."""
    (a, (a0, a1)), (b, (b0, b1)) = box.items()
    return [(reference_critical_speed(dict(values, **{a: x, b: y}), model, lo=lo), {a: x, b: y})
            for x in np.linspace(a0, a1, n) for y in np.linspace(b0, b1, n)]


def test_worst_case_not_worse_than_dense_search_and_certified():
    box = {"mu": (0.27, 0.33), "I_D1": (0.144, 0.176)}
    wc = brakectl.worst_case(brakectl.preset("paper"), box)
    grid = min(s for s, _ in _dense(TABLE1, box, 11))
    assert wc.speed <= grid * (1 + 1e-12)  # interior minimum near I_D1 = 0.1636: 0.2924
    exact = reference_critical_speed(dict(TABLE1, **wc.values))
    assert wc.speed == pytest.approx(exact, rel=1e-12)  # achieved 2e-16
    assert wc.active == {"mu": "lower"} and not wc.unstable_at_lowest
    assert not wc.proven_global and "not proven global" in wc.note
    assert json.loads(json.dumps(wc.to_dict()))["values"] == wc.values


def test_worst_case_at_a_corner_for_a_monotone_box():
    box = {"mu": (0.27, 0.33), "k": (5.4e6, 6.6e6)}
    wc = brakectl.worst_case(brakectl.preset("paper"), box)
    corners = {(m, k): reference_critical_speed(dict(TABLE1, mu=m, k=k))
               for m, k in itertools.product(*box.values())}
    assert wc.speed == pytest.approx(min(corners.values()), rel=1e-9)
    assert wc.active == {"mu": "lower", "k": "upper"}


@pytest.mark.parametrize("starts", [None, 1, 5])
def test_worst_case_starts_the_nlp_as_often_as_documented(starts):
    # docs/design.md: the NLP starts from the critical crossing of the best `starts` samples
    # (default 3); the box of two parameters has 4 corners, its centre and 8 Halton points,
    # 13 samples, every one with a crossing in the range (exact: reference_crossings)
    box = {"mu": (0.27, 0.33), "I_D1": (0.158, 0.162)}
    kwargs = {} if starts is None else {"starts": starts}
    wc = brakectl.worst_case(brakectl.preset("paper"), box, **kwargs)
    expected = 3 if starts is None else starts
    assert wc.evaluations.nlp_starts == expected
    assert wc.evaluations.nlp_calls >= expected
    assert wc.note.startswith(f"best of {expected} NLP starts from 13 certified samples")
    assert wc.evaluations.critical_speeds == 1 + 13 + wc.evaluations.nlp_calls
    corners = [reference_critical_speed(dict(TABLE1, mu=m, I_D1=i))
               for m, i in itertools.product(*box.values())]
    assert all(c is not None for c in corners)
    assert wc.speed == pytest.approx(min(corners), rel=1e-9)  # monotone: a corner


def test_worst_case_unstable_at_lowest_speed_is_a_result():
    box = {"mu": (0.27, 0.33), "I_D1": (0.144, 0.176)}
    wc = brakectl.worst_case(brakectl.preset("paper"), box, speed_range=(0.5, 1e4))
    assert wc.unstable_at_lowest and wc.speed == 0.5
    # exact: the crossing of that point lies below 0.5 rad/s, so it is unstable at 0.5
    assert reference_critical_speed(dict(TABLE1, **wc.values), lo=0.5) == 0.5


@pytest.mark.parametrize("box", [{"mu": (0.27, 0.33)}, {"mu": (0.31, 0.33)}],
                         ids=["nominal-in-box", "nominal-outside"])
def test_worst_case_unstable_at_lowest_speed_nominal(box):
    """The paper's brake loses stability at 6.66 rad/s: over 10..1e4 it is unstable at the
    lowest speed; the answer must be a point of the box, unstable there (exact)."""
    wc = brakectl.worst_case(brakectl.preset("paper"), box, speed_range=(10.0, 1e4))
    (lo, hi), = box.values()
    assert wc.unstable_at_lowest and wc.speed == 10.0 and lo <= wc.values["mu"] <= hi
    assert reference_critical_speed(dict(TABLE1, **wc.values), lo=10.0) == 10.0
    if lo <= TABLE1["mu"] <= hi:  # the model as given is in the box: nothing to search
        assert wc.evaluations.critical_speeds == 1 and wc.values == {"mu": TABLE1["mu"]}


@pytest.mark.parametrize("bounds,match", [
    ({"foo": (0, 1)}, "unknown parameter 'foo'"),
    ({"k_y1": (1e7, 1e9)}, "k_y1 .gear table. does not enter the brake"),
    ({"mu": (0.35, 0.25)}, "lower bound 0.35 exceeds upper bound 0.25"),
    ({"mu": (0.1, 3.0)}, "leaves the physical range.*friction coefficient"),
    ({"mu": ("a", 1)}, "must be two numbers"),
    ({"mu": (0.2, math.inf)}, "must be finite"),
    ({}, "at least one parameter"),
])
def test_worst_case_bad_bounds(bounds, match):
    with pytest.raises(ValueError, match=match):
        brakectl.worst_case(brakectl.preset("paper"), bounds)


# --- best design --------------------------------------------------------------------------


def test_optimum_not_worse_than_dense_search_and_certified():
    box = {"alpha": (0.3, 1.2), "d": (0.0, 10.0)}
    best = brakectl.optimize(brakectl.preset("paper"), vary=box)
    grid = max(s for s, _ in _dense(TABLE1, box, 9))
    assert best.critical_speed >= grid * (1 - 1e-12)
    assert best.critical_speed == pytest.approx(
        reference_critical_speed(dict(TABLE1, **best.values)), rel=1e-9)
    assert best.active == {"alpha": "lower", "d": "upper"}
    assert best.nominal_speed == pytest.approx(reference_critical_speed(TABLE1), rel=1e-12)


def test_pad_damping_limit_is_active():
    best = brakectl.optimize(brakectl.preset("paper"), vary={"d": (0.0, 10.0)},
                             constraints={"pad_damping_max": 8.0})
    assert best.values == {"d": pytest.approx(8.0, rel=1e-9)}
    assert best.active == {"pad_damping_max": "max"}  # d on the limit, below its bound 10
    grid = max(reference_critical_speed(dict(TABLE1, d=x)) for x in np.linspace(0, 8, 17))
    assert best.critical_speed >= grid * (1 - 1e-12)


def test_two_contact_optimum_is_a_stable_design():
    """Regression: maximising the crossing speed walks round the fold where the unstable
    window closes onto the stabilising branch and up to the range's end; the NLP keeps
    inside the end, and the answer is the stable design (exact: none of its crossings)."""
    best = brakectl.optimize(brakectl.preset("two_contact"), vary={"d": (1.0, 20.0)})
    assert best.critical_speed is None
    assert reference_critical_speed(dict(TABLE1, **best.values), "two_contact") is None
    # the nominal design's exact critical speed, and a less damped one is unstable
    assert best.nominal_speed == pytest.approx(reference_critical_speed(TABLE1, "two_contact"),
                                               rel=1e-12)
    assert reference_critical_speed(dict(TABLE1, d=15.0), "two_contact") is not None


def test_braking_torque_respected():
    best = brakectl.optimize(brakectl.preset("paper"), vary={"mu": (0.2, 0.4), "N0": (2000,
                             4000)}, constraints={"braking_torque_min": 150.0})
    v = best.values
    assert v["mu"] * v["N0"] * 0.13 >= 150.0 * (1 - 1e-9)
    grid = [(reference_critical_speed(dict(TABLE1, mu=m, N0=n)), m * n * 0.13)
            for m in np.linspace(0.2, 0.4, 7) for n in np.linspace(2000, 4000, 7)]
    assert best.critical_speed >= max(s for s, t in grid if t >= 150.0) * (1 - 1e-12)


def test_stable_with_smallest_change_vs_dense_search():
    box = {"I_D2": (0.15, 0.17), "d": (0.0, 20.0)}
    rng = (0.01, 50.0)
    best = brakectl.optimize(brakectl.preset("paper"), vary=box, objective="stable",
                             speed_range=rng)
    assert best.critical_speed is None
    assert reference_critical_speed(dict(TABLE1, **best.values), hi=50.0) is None

    def change(p):
        return ((p["I_D2"] - 0.16) / 0.16) ** 2 + ((p["d"] - 5.0) / 5.0) ** 2

    stable = [change(p) for s, p in _dense(TABLE1, box, 11) if s is None or s > 50.0]
    # change: the relative change the docs describe, sqrt of the sum of squares
    assert best.change == pytest.approx(math.sqrt(change(best.values)), rel=1e-12)
    assert best.change ** 2 <= min(stable) * (1 + 1e-9)
    assert best.found_by == "nlp"  # the crossing pushed above the range


def test_stable_design_closes_an_unstable_window_at_its_fold():
    # pad damping d = 110 N s/m: unstable only in a speed window (157..3855 rad/s), which
    # closes where its two crossings merge; the smallest d stable over 0.01..1e4 is that fold
    # (exact: bisection on the 50-digit Hurwitz crossing count of reference_crossings,
    # d = 137.4776), +25 %. Before, the NLP that pushes the crossing out of the range could
    # not represent it and a sample (d = 141.42, +29 %) was returned unlabelled.
    values = dict(TABLE1, d=110.0)
    assert [c.direction for c in reference_crossings(values)] == ["destabilising",
                                                                  "stabilising"]
    best = brakectl.optimize(make_params(values), vary={"d": (110.0, 200.0)},
                             objective="stable")
    a, b = fold_value(values, "four_contact", "d", 130.0, 145.0)
    assert best.found_by == "fold" and best.critical_speed is None
    # the fold, stepped 1e-6 of the change past it (achieved: 1.0e-6 of the change)
    assert best.values["d"] > b
    assert best.values["d"] - b <= 2e-6 * (b - 110.0)
    assert best.change == pytest.approx((best.values["d"] - 110.0) / 110.0, rel=1e-12)
    assert reference_critical_speed(dict(values, **best.values)) is None
    assert best.to_dict()["found_by"] == "fold"


def test_factor_family_closes_the_window_at_the_same_fold():
    # the same brake as a family whose contact damping is scaled by the factor dc (MX
    # expressions, not the brake's SX): the fold at dc = d_fold / 110 (exact reference)
    values = dict(TABLE1, d=110.0)
    fam = _factor_family(make_params(values), {"kc": 1.0, "dc": 1.0})
    best = brakectl.optimize(fam, vary={"dc": (1.0, 2.0)}, objective="stable")
    _, b = fold_value(values, "four_contact", "d", 130.0, 145.0)
    assert best.found_by == "fold" and best.critical_speed is None
    assert best.values["dc"] > b / 110.0
    assert best.values["dc"] - b / 110.0 <= 2e-6 * (b / 110.0 - 1.0)


def test_box_without_the_given_model_gets_the_best_design_in_it():
    # d = 5 as given, the box 2..4: the best in the box (d = 4, critical speed monotone in
    # d: exact speeds on a grid), not "cannot be improved"
    best = brakectl.optimize(brakectl.preset("paper"), vary={"d": (2.0, 4.0)})
    grid = max(reference_critical_speed(dict(TABLE1, d=x)) for x in np.linspace(2, 4, 9))
    assert best.critical_speed == pytest.approx(grid, rel=1e-9)
    assert best.values == {"d": pytest.approx(4.0, rel=1e-12)}
    assert best.critical_speed < best.nominal_speed  # worse than the model as given
    # stable objective, the model as given stable over 0.01..50 but outside the box
    # d = 0..2 (d = 0: 4.41 rad/s): the design in the box closest to d = 5 that is stable
    best = brakectl.optimize(brakectl.preset("paper"), vary={"d": (0.0, 2.0)},
                             objective="stable", speed_range=(0.01, 4.0))
    assert best.critical_speed is None and best.values == {"d": pytest.approx(2.0)}
    assert reference_critical_speed(dict(TABLE1, d=2.0), hi=4.0) is None


@pytest.mark.parametrize("kwargs,match", [
    (dict(vary={"mu": (0.2, 0.25)}, constraints={"braking_torque_min": 200.0}),
     "constraints are infeasible"),
    (dict(vary={"alpha": (0.3, 1.0)}, constraints={"pad_damping_max": 3.0}),
     "d = 5 N s/m exceeds pad_damping_max = 3"),
    (dict(vary={"d": (4.0, 10.0)}, constraints={"pad_damping_max": 3.0}),
     "below the lower bound of d"),
    (dict(vary={"mu": (0.3, 0.3)}), "cannot be improved"),
    (dict(vary={"mu": (0.2, 0.4)}, constraints={"torque": 1.0}), "unknown constraint"),
    (dict(vary={"mu": (0.2, 0.4)}, objective="fast"), "objective must be one of"),
    (dict(vary={"mu": (0.2, 0.4)}, speed_range=(0.01, 5.0)), "already stable"),
])
def test_optimize_clear_errors(kwargs, match):
    with pytest.raises(ValueError, match=match):
        brakectl.optimize(brakectl.preset("paper"), **kwargs)


# --- command line and report --------------------------------------------------------------


def _run(capsys, argv):
    rc = main(argv)
    out, err = capsys.readouterr()
    return rc, out, err


def test_cli_sensitivity_json(capsys):
    rc, out, _ = _run(capsys, ["sensitivity", "--json"])
    d = json.loads(out)
    assert rc == 0 and len(d["crossings"]) == 1
    assert d["crossings"][0]["gradient"]["mu"] == pytest.approx(_central(TABLE1, "mu"),
                                                                rel=1e-8)


def test_cli_worst_case_and_optimize_json(capsys):
    rc, out, _ = _run(capsys, ["worst-case", "--bound", "mu=0.27:0.33", "--bound",
                               "k=5.4e6:6.6e6", "--json"])
    assert rc == 0
    d = json.loads(out)
    assert d["speed"] == pytest.approx(reference_critical_speed(dict(TABLE1, mu=0.27,
                                                                     k=6.6e6)), rel=1e-9)
    rc, out, _ = _run(capsys, ["optimize", "--vary", "d=0:10", "--max-pad-damping", "8",
                               "--json"])
    d = json.loads(out)
    assert rc == 0 and d["values"]["d"] == pytest.approx(8.0)
    assert d["critical_speed"] == pytest.approx(reference_critical_speed(dict(TABLE1, d=8.0)),
                                                rel=1e-9)


@pytest.mark.parametrize("argv,match", [
    (["worst-case", "--bound", "mu=0.1:3"], "leaves the physical range"),
    (["worst-case", "--bound", "mu=0.3"], "is not NAME=LO:HI"),
    (["worst-case", "--bound", "mu=a:b"], "are not numbers"),
    (["optimize", "--vary", "mu=0.3:0.3"], "cannot be improved"),
    (["optimize", "--vary", "alpha=0:1", "--max-pad-damping", "3"], "exceeds pad_damping_max"),
    (["worst-case", "--bound", "foo=1:2"],
     r"unknown parameter 'foo'; numeric parameters of this model are: r, h, .*, alpha$"),
    (["worst-case", "--bound", "k_y1=1e7:1e9"], "gear table. does not enter the brake"),
    (["worst-case", "--bound", "mu=0.35:0.25"], "lower bound 0.35 exceeds upper bound 0.25"),
    (["worst-case", "--bound", "k=-1:5"], "leaves the physical range.*must be >= 0"),
    (["worst-case", "--preset", "two_contact", "--bound", "alpha=0.3:0.6"], "no phase angle"),
    (["optimize", "--vary", "mu=0.2:0.25", "--min-torque", "200"],
     "constraints are infeasible"),
    (["optimize", "--vary", "mu=0.2:0.25", "--min-torque", "-5"], "finite number >= 0"),
    (["optimize", "--vary", "mu=0.2:0.4", "--objective", "stable", "--range", "0.01:5"],
     "already stable"),
])
def test_cli_bad_input_one_line(capsys, argv, match):
    rc, out, err = _run(capsys, argv)
    assert rc == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert __import__("re").search(match, err)


def test_report_section_ranks_by_exact_elasticity():
    from brakectl.report.build import ReportSettings
    from brakectl.report.inputs import ReportInputs
    from brakectl.report.sections.brake import section_sensitivity

    sec = section_sensitivity(ReportInputs(brakectl.preset("paper"), ReportSettings.quick()))
    table = [b for b in sec.blocks if hasattr(b, "rows")][0]
    speed = reference_crossings(TABLE1, "four_contact", 0.01, 1e4)[0].speed
    exact = {k: abs(TABLE1[k] * _central(TABLE1, k) / speed) for k in ("I_D1", "mu", "k")}
    order = [row[0] for row in table.rows]
    assert order.index("I_D1") < order.index("mu") < order.index("k")
    assert exact["I_D1"] > exact["mu"] > exact["k"]


def test_fig_design_smoke(tmp_path, monkeypatch):
    """The analysis script runs and its CSV holds the exact nominal critical speed."""
    import csv
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "analyses" / "fig_design.py"
    spec_ = importlib.util.spec_from_file_location("fig_design", path)
    mod = importlib.util.module_from_spec(spec_)
    spec_.loader.exec_module(mod)
    monkeypatch.setattr(mod, "OUT", tmp_path)
    mod.main()
    assert (tmp_path / "fig_design.png").stat().st_size > 0
    rows = list(csv.DictReader((tmp_path / "fig_design_cases.csv").read_text().splitlines()))
    nominal = float(rows[0]["critical_speed_rad_s"])
    assert nominal == pytest.approx(reference_critical_speed(TABLE1), rel=1e-12)
    worst = float(rows[1]["critical_speed_rad_s"])
    # the contact box's worst case sits at a corner (all its fields monotone): exact value
    corner = dict(TABLE1, mu=0.27, k=6.6e6, d=4.5, N0=2700.0, d_t=0.09)
    assert worst == pytest.approx(reference_critical_speed(corner), rel=1e-9)
