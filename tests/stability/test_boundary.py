"""Stability boundaries against the exact reference, point by point.

Every point of a boundary must equal the crossings of the exact reference at that parameter
value (real roots of the Hurwitz numerator polynomial, mpmath at 50 digits, from the spec's
matrices: ``reference_crossings``); the events, CSV rows and dict say at each value what
the reference says there.
"""

from __future__ import annotations

import csv
import json
import math
import re

import numpy as np
import pytest
from reference_crossings import (
    DESTABILISING,
    STABILISING,
    fold_value,
    reference_critical_speed,
    reference_crossings,
    unstable_count,
)

import brakectl
from brakectl.stability.boundary import StabilityBoundary, stability_boundary

RANGE = (0.01, 1e4)
RTOL = 3e-13  # largest error measured: 1.2e-13 (alpha sweep); the issue asked for 1e-10

SWEEPS = {
    # id: (model, name, values) — ranges chosen to cross the interesting parts
    "k": ("four_contact", "k", np.geomspace(1e5, 1e8, 10)),
    "d": ("four_contact", "d", np.geomspace(0.1, 1e3, 8)),
    "d_t": ("four_contact", "d_t", np.geomspace(1e-3, 10, 8)),
    "mu": ("four_contact", "mu", np.linspace(0.05, 0.8, 8)),
    "alpha": ("four_contact", "alpha", np.linspace(0.1, 3.0, 8)),
    "N0": ("four_contact", "N0", np.geomspace(1e2, 3e4, 8)),
    "k-near-fold": ("four_contact", "k", np.geomspace(2.5e5, 4e5, 9)),
    "two-contact-mu": ("two_contact", "mu", np.linspace(0.05, 0.8, 6)),
    "two-contact-k": ("two_contact", "k", np.geomspace(1e4, 1e8, 7)),
}


def base_params(model: str) -> brakectl.Params:
    return brakectl.preset("paper" if model == "four_contact" else "two_contact")


def summary_text(values, model, lo, hi) -> str:
    state = "unstable" if unstable_count(values, model, lo) else "stable"
    return f"no crossing in {lo:g}..{hi:g} rad/s: {state} throughout the range"


@pytest.fixture(scope="module")
def boundaries():
    """Each sweep computed once (the tests below read different parts of it)."""
    return {key: stability_boundary(base_params(m), name, vals, RANGE, progress=False)
            for key, (m, name, vals) in SWEEPS.items()}


@pytest.mark.parametrize("key", list(SWEEPS))
def test_each_point_equals_the_exact_reference(boundaries, spec, key):
    model, name, values = SWEEPS[key]
    b = boundaries[key]
    assert b.name == name
    np.testing.assert_array_equal(b.values, values)
    assert len(b.results) == len(values)
    for v, r in zip(values, b.results, strict=True):
        point = dict(spec.TABLE1, **{name: float(v)})
        ref = reference_crossings(point, model, *RANGE)
        assert len(r.crossings) == len(ref), (name, v, r.summary, [c.speed for c in ref])
        for c, e in zip(r.crossings, ref, strict=True):
            assert abs(c.speed - e.speed) <= RTOL * e.speed, (name, v, c.speed, e.speed)
            assert c.direction == e.direction, (name, v, c.speed)
            assert c.frequency_hz == pytest.approx(e.frequency_hz, rel=RTOL)
        assert r.unstable_poles == (unstable_count(point, model, RANGE[0]),
                                    unstable_count(point, model, RANGE[1]))
    expected = [reference_critical_speed(dict(spec.TABLE1, **{name: float(v)}), model, *RANGE)
                for v in values]
    for got, want in zip(b.critical_speed, expected, strict=True):
        assert (got is None) if want is None else got == pytest.approx(want, rel=RTOL)


def test_sweeps_cover_appearing_branches_and_gaps(spec):
    """The ranges were chosen to show the trend: the reference confirms what they hold."""
    def counts(key):
        model, name, values = SWEEPS[key]
        return [len(reference_crossings(dict(spec.TABLE1, **{name: float(v)}), model, *RANGE))
                for v in values]

    assert 0 in counts("k") and 2 in counts("k") and 1 in counts("k")
    assert max(counts("k-near-fold")) == 2
    assert 0 in counts("two-contact-k")


def test_points_next_to_a_fold(spec):
    """Values 1e-8 .. 1e-3 (relative) past the k where two crossings appear: still 1e-10.

    (There the float model's own roots lie up to about 1e-11 from the exact ones; 4.9e-12
    measured at 1e-8.)
    """
    k_fold = fold_value(spec.TABLE1, "four_contact", "k", 2.0e5, 3.0e5)[1]
    values = k_fold * (1 + np.array([1e-8, 1e-6, 1e-5, 1e-4, 1e-3]))
    b = stability_boundary(base_params("four_contact"), "k", values, RANGE, progress=False)
    for v, r in zip(values, b.results, strict=True):
        ref = reference_crossings(dict(spec.TABLE1, k=float(v)), "four_contact", *RANGE)
        assert [c.direction for c in ref] == [DESTABILISING, STABILISING]
        assert [c.direction for c in r.crossings] == [DESTABILISING, STABILISING]
        for c, e in zip(r.crossings, ref, strict=True):
            assert abs(c.speed - e.speed) <= 1e-10 * e.speed, (v, c.speed, e.speed)


# -- what the result says where branches appear, disappear or none is in range -------------

EVENT = re.compile(r"^(\w+) = (\S+): branch (\d+) \((destabilising|stabilising)\) "
                   r"(appears|disappears)$")


@pytest.mark.parametrize("key", ["k", "k-near-fold", "two-contact-k", "alpha"])
def test_events_say_what_the_reference_says(boundaries, spec, key):
    model, name, values = SWEEPS[key]
    b = boundaries[key]
    refs = [reference_crossings(dict(spec.TABLE1, **{name: float(v)}), model, *RANGE)
            for v in values]
    expected_changes, expected_none = [], []
    for i, (v, ref) in enumerate(zip(values, refs, strict=True)):
        label = f"{v:.6g}"
        if i > 0:
            for direction in (DESTABILISING, STABILISING):
                before = sum(c.direction == direction for c in refs[i - 1])
                now = sum(c.direction == direction for c in ref)
                verb = "appears" if now > before else "disappears"
                expected_changes += [(label, direction, verb)] * abs(now - before)
        if not ref:
            point = dict(spec.TABLE1, **{name: float(v)})
            expected_none.append(f"{name} = {label}: {summary_text(point, model, *RANGE)}")
    changes, nones, seen = [], [], set()
    for e in b.events:
        m = EVENT.match(e)
        if m:
            assert m.group(1) == name
            branch, verb = int(m.group(3)), m.group(5)
            # a branch appears once, and disappears only after it appeared
            assert (branch in seen) == (verb == "disappears"), e
            seen.add(branch)
            changes.append((m.group(2), m.group(4), verb))
        else:
            nones.append(e)
    assert sorted(changes) == sorted(expected_changes)
    assert nones == expected_none
    if key == "k":  # the sweep from 1e5 does start with no crossing in range
        assert expected_none and expected_changes


def test_branches_never_bridge_a_gap(boundaries):
    """A branch holds consecutive values only; where a crossing vanishes the branch ends."""
    for b in boundaries.values():
        index = {float(v): i for i, v in enumerate(b.values)}
        for j in range(b.n_branches):
            vs, ss = b.branch(j)
            pos = [index[float(v)] for v in vs]
            assert pos == list(range(pos[0], pos[0] + len(pos))), (b.name, j, pos)
            assert np.all(np.isfinite(ss))
            direction = b.branch_direction(j)
            for v, s in zip(vs, ss, strict=True):
                r = b.results[index[float(v)]]
                assert any(c.speed == s and c.direction == direction for c in r.crossings)


# -- CSV and dict ---------------------------------------------------------------------------


@pytest.mark.parametrize("key", ["k", "two-contact-k"])
def test_csv_parses_back_with_the_reference_at_every_value(boundaries, spec, tmp_path, key):
    model, name, values = SWEEPS[key]
    path = tmp_path / "boundary.csv"
    boundaries[key].to_csv(path)
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    # docs/results.md: the varied parameter with its unit (k in N/m: k_n_m)
    assert rows[0] == [f"{name}_n_m", "branch", "speed_rad_s", "direction", "frequency_hz",
                       "status"]
    by_value: dict[float, list[list[str]]] = {}
    for row in rows[1:]:
        assert len(row) == 6, row
        by_value.setdefault(float(row[0]), []).append(row)
    assert sorted(by_value) == sorted(float(v) for v in values)  # value column exact
    for v in values:
        point = dict(spec.TABLE1, **{name: float(v)})
        ref = reference_crossings(point, model, *RANGE)
        got = by_value[float(v)]
        if not ref:
            assert got == [[repr(float(v)), "", "", "", "", summary_text(point, model, *RANGE)]]
            continue
        assert len(got) == len(ref)
        for row, e in zip(got, ref, strict=True):
            _, branch, speed, direction, freq, status = row
            assert int(branch) >= 0 and status == "crossing"
            assert abs(float(speed) - e.speed) <= RTOL * e.speed
            assert direction == e.direction
            assert float(freq) == pytest.approx(e.frequency_hz, rel=RTOL)


def test_to_dict_is_json_and_matches_the_points(boundaries, spec):
    model, name, values = SWEEPS["k"]
    d = json.loads(json.dumps(boundaries["k"].to_dict(), allow_nan=False))
    assert d["name"] == name and d["speed_range"] == list(RANGE)
    assert [p["value"] for p in d["points"]] == [float(v) for v in values]
    for p in d["points"]:
        ref = reference_crossings(dict(spec.TABLE1, k=p["value"]), model, *RANGE)
        assert [c["direction"] for c in p["crossings"]] == [c.direction for c in ref]
        for c, e in zip(p["crossings"], ref, strict=True):
            assert abs(c["speed"] - e.speed) <= RTOL * e.speed
    assert d["events"] == boundaries["k"].events


def test_plot_draws_exactly_the_crossings(boundaries):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    b = boundaries["k"]
    ax = b.plot()
    try:
        drawn = sorted((float(x), float(y)) for line in ax.get_lines()
                       for x, y in zip(line.get_xdata(), line.get_ydata(), strict=True))
        expected = sorted((float(v), c.speed) for v, r in zip(b.values, b.results, strict=True)
                          for c in r.crossings)
        assert drawn == expected  # no point invented, none left out, no NaN
    finally:
        plt.close(ax.figure)


# -- bad arguments ------------------------------------------------------------------------


@pytest.mark.parametrize(("name", "values", "needles"), [
    ("mu", [0.3, -0.1], ["brake.mu", "-0.1"]),
    ("mu", [2.5], ["brake.mu", "2.5"]),
    ("alpha", [0.5, 4.0], ["brake.alpha", "4.0"]),
    ("k", [-1.0], ["brake.k", "-1.0"]),
    ("N0", [1e3, -5.0], ["brake.N0", "-5.0"]),
    ("d_t", [-0.1], ["brake.d_t", "-0.1"]),
    ("r", [0.0], ["brake.r", "0.0"]),
    ("foo", [1.0], ["'foo'"]),
    ("model", [1.0], ["'model'"]),
    ("k", [], ["k"]),
    ("k", [1e6, float("nan")], ["k", "finite"]),
    ("k", [[1e6, 2e6]], ["k"]),
], ids=["mu-negative", "mu-too-big", "alpha-beyond-pi", "k-negative", "N0-negative",
        "d_t-negative", "r-zero", "unknown-name", "not-numeric", "empty", "nan", "2-d"])
def test_bad_values_raise_value_error_naming_them(name, values, needles):
    with pytest.raises(ValueError) as info:
        stability_boundary(brakectl.preset("paper"), name, values, RANGE, progress=False)
    for needle in needles:
        assert needle in str(info.value), str(info.value)


@pytest.mark.parametrize("speed_range", [(5.0, 1.0), (0.0, 1.0), ("a", "b")])
def test_bad_speed_range_raises_value_error(speed_range):
    with pytest.raises(ValueError, match="speed"):
        stability_boundary(brakectl.preset("paper"), "k", [1e6], speed_range,
                           progress=False)


def test_result_type_and_range(boundaries):
    b = boundaries["mu"]
    assert isinstance(b, StabilityBoundary)
    assert b.speed_range == RANGE
    assert all(r.speed_range == RANGE for r in b.results)
    assert all(math.isfinite(s) for s in b.critical_speed if s is not None)


def test_a_value_within_rounding_of_the_fold_is_refused_not_guessed(spec):
    """A boundary through k* (1 + 1e-14), where the rounding of the matrix entries decides
    whether the window exists, raises CertificationError (the batched path hands that
    member to ``critical_speeds``, which decides it exactly or refuses); from 1e-13 on the
    same sweep is answered with the reference's two crossings."""
    from brakectl.stability.critical_speed import CertificationError

    k_fold = fold_value(spec.TABLE1, "four_contact", "k", 2.0e5, 3.0e5)[1]
    params = base_params("four_contact")
    with pytest.raises(CertificationError, match="rounding of its matrix entries"):
        stability_boundary(params, "k", [2e5, k_fold * (1 + 1e-14), 4e5], RANGE,
                           progress=False)
    values = [2e5, k_fold * (1 + 1e-13), 4e5]
    b = stability_boundary(params, "k", values, RANGE, progress=False)
    for v, r in zip(values, b.results, strict=True):
        ref = reference_crossings(dict(spec.TABLE1, k=float(v)), "four_contact", *RANGE)
        assert [c.direction for c in r.crossings] == [c.direction for c in ref]
    assert len(b.results[1].crossings) == 2


# From the outside review of issue 8 (formerly tests/test_review_issue8.py):
def test_boundary_repr_reads_like_the_others():
    # one branch over mu = 0.1..0.5 (one destabilising crossing at each, 5.637 and 7.359
    # rad/s, the lines of the critical-speed plot); ranges "lo..hi" as in StabilityMap
    b = brakectl.stability_boundary(brakectl.preset("paper"), "mu", [0.1, 0.5],
                                    progress=False)
    assert repr(b).startswith("StabilityBoundary(mu = 0.1..0.5, 2 points, 1 branch, ")
