"""Boundary branches follow modes, against a model whose crossings are known in closed form.

The model (``two_mode_model``): two 2-DOF mode-coupling blocks at 592 and 961 Hz whose
critical speeds swap order between friction 0.40 and 0.45; each crossing's speed and
frequency are closed-form expressions of the block's constants (nothing numerical), so each
branch of the boundary must stay on one block: one frequency, that block's speeds, and the
critical speed must be recorded as moving from one branch to the other exactly where the
closed form says the order swaps. On the code before issue 17 the branches were joined by
the nearest speed: branch 0 went from the 592 Hz mode to the 961 Hz one.
"""

from __future__ import annotations

import csv
import json
import re

import numpy as np
import pytest
from two_mode_model import FRICTION, HZ, closed_form, family, write_model

from brakectl.cli import main
from brakectl.stability.boundary import stability_boundary

SPEED_RTOL = 1e-13  # largest error measured against the closed form: 3.8e-14
HZ_RTOL = 1e-15  # measured: 1.1e-16


def _check_branches_follow_blocks(b, hz, lo=0.01, hi=1e4):
    """Every crossing is a block's closed-form crossing, and each branch holds one block."""
    block_of = {}
    for v, r, ids in zip(b.values, b.results, b.branch_ids, strict=True):
        ref = closed_form(float(v), lo=lo, hi=hi, hz=hz)
        assert len(r.crossings) == len(ref), (v, r.summary, ref)
        for c, j in zip(r.crossings, ids, strict=True):
            blk = next(k for k, (_, f) in ref.items() if abs(c.frequency_hz - f) <= HZ_RTOL * f)
            assert c.speed == pytest.approx(ref[blk][0], rel=SPEED_RTOL), (v, blk)
            assert c.direction == "destabilising"
            assert block_of.setdefault(j, blk) == blk, f"branch {j} jumps to block {blk} at {v}"
    return block_of


def _expected_switches(values, hz, lo=0.01, hi=1e4):
    """``(value, from block, to block)`` wherever the closed form's lowest crossing changes
    block from one value to the next."""
    def lowest(v):
        ref = closed_form(float(v), lo=lo, hi=hi, hz=hz)
        return min(ref, key=lambda k: ref[k][0]) if ref else None

    out = []
    for a, v in zip(values[:-1], values[1:], strict=True):
        x, y = lowest(a), lowest(v)
        if x is not None and y is not None and x != y:
            out.append((float(v), x, y))
    return out


# (hz, mixed): 592/961 Hz as in the issue; 592/600 Hz, where only the mode shape (MAC)
# tells the modes apart (their frequencies are within FREQUENCY_RATIO_MAX); blocks on the
# diagonal (MAC of the two modes exactly 0) and hidden by a congruence (about 1e-3)
CASES = {"592-961-mixed": (HZ, True), "592-961-blocks": (HZ, False),
         "592-600-mixed": ((592.0, 600.0), True)}


@pytest.mark.parametrize("case, order", [(c, "up") for c in CASES] + [
    ("592-961-mixed", "down")])
def test_each_branch_stays_on_its_mode_and_the_switch_is_recorded(case, order):
    hz, mixed = CASES[case]
    values = FRICTION if order == "up" else FRICTION[::-1]
    b = stability_boundary(family(mixed, hz=hz), "friction", values, progress=False)
    block_of = _check_branches_follow_blocks(b, hz)
    assert sorted(block_of.values()) == ["A", "B"]  # one branch per mode, no more
    freq = {"A": hz[0], "B": hz[1]}
    expected = _expected_switches(values, hz)
    assert len(expected) == 1  # the closed form: the order swaps once, between 0.40 and 0.45
    got = [(s.value, block_of[s.from_branch], block_of[s.to_branch]) for s in b.switches]
    assert got == expected
    (s,) = b.switches
    assert s.from_hz == pytest.approx(freq[expected[0][1]], rel=HZ_RTOL)
    assert s.to_hz == pytest.approx(freq[expected[0][2]], rel=HZ_RTOL)
    ref = closed_form(s.value, hz=hz)
    assert s.speed == pytest.approx(min(x[0] for x in ref.values()), rel=SPEED_RTOL)
    assert s.speed == b.critical_speed[list(b.values).index(s.value)]


def test_a_mode_leaving_the_range_is_not_joined_to_one_entering_it():
    """Range 0.01..5 rad/s: the 592 Hz crossing leaves it as the 961 Hz one enters (0.40 ->
    0.45); the old code continued one branch across the two modes."""
    lo, hi = 0.01, 5.0
    b = stability_boundary(family(), "friction", FRICTION, (lo, hi), progress=False)
    block_of = _check_branches_follow_blocks(b, HZ, lo, hi)
    assert sorted(block_of.values()) == ["A", "B"]
    assert [(s.value, block_of[s.from_branch], block_of[s.to_branch]) for s in b.switches] \
        == _expected_switches(FRICTION, HZ, lo, hi) == [(FRICTION[4], "A", "B")]
    label = f"friction = {FRICTION[4]:.6g}"
    assert f"{label}: branch 0 (destabilising) disappears" in b.events
    assert f"{label}: branch 1 (destabilising) appears" in b.events


@pytest.fixture(scope="module")
def boundary():
    return stability_boundary(family(), "friction", FRICTION, progress=False)


def test_events_json_and_csv_name_the_switch(boundary, tmp_path):
    b = boundary
    (s,) = b.switches
    text = (f"friction = {s.value:.6g}: branch switch: the critical speed moves from branch "
            f"{s.from_branch} (592 Hz) to branch {s.to_branch} (961 Hz), {s.speed:.10g} rad/s")
    assert text in b.events
    d = json.loads(json.dumps(b.to_dict(), allow_nan=False))
    assert d["switches"] == [{"value": s.value, "speed": s.speed, "from_branch": s.from_branch,
                              "to_branch": s.to_branch, "from_hz": s.from_hz,
                              "to_hz": s.to_hz}]
    assert text in d["events"]
    path = tmp_path / "b.csv"
    b.to_csv(path)
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))[1:]
    marked = [r for r in rows if r[5] != "crossing"]
    assert marked == [[repr(s.value), str(s.to_branch), repr(s.speed), "destabilising",
                       repr(s.to_hz), f"crossing; branch switch from branch {s.from_branch}"]]


def test_plot_draws_one_curve_per_mode_and_marks_the_switch(boundary):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    b = boundary
    ax = b.plot()
    try:
        curves = [(np.asarray(ln.get_xdata()), np.asarray(ln.get_ydata()))
                  for ln in ax.get_lines() if len(ln.get_xdata())]
        assert len(curves) == 2
        for xs, ys in curves:  # every point of a curve is the same block's crossing
            blocks = {next(k for k, (sp, _) in closed_form(float(x)).items()
                           if abs(sp - y) <= SPEED_RTOL * sp) for x, y in zip(xs, ys,
                                                                             strict=True)}
            assert len(blocks) == 1
        (marks,) = [c for c in ax.collections if c.get_label().startswith("branch switch")]
        (s,) = b.switches
        np.testing.assert_array_equal(marks.get_offsets(), [[s.value, s.speed]])
        assert "branch switch" in [t.get_text() for t in ax.get_legend().get_texts()]
    finally:
        plt.close(ax.figure)


def test_cli_boundary_on_the_model_file(tmp_path, capsys):
    path = write_model(tmp_path)
    argv = ["boundary", "--model", str(path), "--vary", "friction=0.25:0.6:8"]
    assert main([*argv, "--json"]) == 0
    (got,) = json.loads(capsys.readouterr().out)["boundaries"]
    for p in got["points"]:
        ref = closed_form(p["value"])
        for c in p["crossings"]:  # branch 0 is the 592 Hz mode throughout, branch 1 961 Hz
            assert c["frequency_hz"] == pytest.approx(HZ[c["branch"]], rel=HZ_RTOL)
            assert c["speed"] == pytest.approx(ref["AB"[c["branch"]]][0], rel=SPEED_RTOL)
    assert [(s["from_branch"], s["to_branch"]) for s in got["switches"]] == [(0, 1)]
    assert main(argv) == 0
    out = capsys.readouterr().out.splitlines()
    rows = [ln.split() for ln in out if ln.split()[:1] and ln.split()[0][0].isdigit()]
    assert len(rows) == sum(len(closed_form(v)) for v in FRICTION)
    for value, branch, speed, direction, hz in rows:  # the table's branch column
        assert direction == "destabilising"
        assert float(hz) == pytest.approx(HZ[int(branch)], rel=1e-8)  # printed to 8 digits
        assert float(speed) == pytest.approx(closed_form(float(value))["AB"[int(branch)]][0],
                                             rel=1e-9)  # printed to 10 digits
    notes = [ln for ln in out if "branch switch" in ln]
    assert len(notes) == 1 and re.search(r"friction = 0\.45: .* from branch 0 \(592 Hz\) to "
                                         r"branch 1 \(961 Hz\)", notes[0])


def test_report_compares_the_boundary_with_the_map_like_with_like():
    """The report's line: the crossings that change the model's stability lie on the map's
    zero contour within the map's speed step (the old line compared every crossing, also the
    961 Hz mode's inside the unstable region, and claimed 66.8 %)."""
    from brakectl.report.build import ReportSettings
    from brakectl.report.inputs import ReportInputs
    from brakectl.report.sections.family import section_stability_map

    settings = ReportSettings(speed_range=(1.0, 30.0))
    sec = section_stability_map(ReportInputs(family(), settings))
    (text,) = [b.text for b in sec.blocks if "certified stability boundary" in getattr(
        b, "text", "")]
    m = re.search(r"within ([\d.]+) % of the speed \(the map's speed step is ([\d.]+) %\)",
                  text)
    assert m, text
    assert float(m.group(1)) < float(m.group(2))  # 0.079 % against a step of 5.76 %
    # the boundary's values: every 4th of 21 from 0.2 to 0.6; the closed form counts the
    # crossings that are not the lowest (a mode crossing inside the unstable region)
    values = np.linspace(0.2, 0.6, 21)[::4]
    inside = sum(len(r) - 1 for r in (closed_form(v, lo=1.0, hi=30.0) for v in values) if r)
    assert f" {inside} crossings of modes that cross while another is already unstable" in text
    (v,) = [x for x, _, _ in _expected_switches(values, HZ, 1.0, 30.0)]
    assert f"at friction = {v:.4g} from the 592 Hz mode to the 961 Hz mode" in text
