"""The report's sections at the default (full) settings, read as a reviewer would.

``test_report`` renders the whole document at the quick settings; here the sections whose
numbers a reader relies on are computed with the default ``ReportSettings()`` and every
number is checked against an independent reference: the 50-digit crossing reference
(``reference_crossings``), QZ of the coupled pencil (``coupled_modes.qz_modes``). The figure
sections (root locus, boundaries, time responses) take about 40 s at full settings and are
covered by ``test_report`` (quick settings) and ``test_plots``.
"""

from __future__ import annotations

import dataclasses
import math
import re

import pytest
from coupled_modes import qz_modes
from reference_crossings import reference_crossings, unstable_count

import brakectl
from brakectl.report.build import ReportSettings
from brakectl.report.comparison import paper_comparison
from brakectl.report.document import Paragraph, Table
from brakectl.report.inputs import ReportInputs
from brakectl.report.sections.brake import (
    section_comparison,
    section_critical_speeds,
    section_modal_table,
    section_parameters,
    section_stability_map,
)

ALPHAS = (math.pi / 6, math.pi / 4, math.pi / 3, math.pi / 2)


@pytest.fixture(scope="module")
def full():
    """The five sections at the default settings, computed once (shared inputs)."""
    params, settings = brakectl.preset("paper"), ReportSettings()
    inputs = ReportInputs(params, settings)
    out = {fn.__name__: fn(inputs) for fn in (
        section_parameters, section_critical_speeds, section_stability_map,
        section_modal_table, section_comparison)}
    return params, settings, inputs, out


def _table(section) -> Table:
    (table,) = [b for b in section.blocks if isinstance(b, Table)]
    return table


def _text(section) -> str:
    return " ".join(b.text for b in section.blocks if isinstance(b, Paragraph))


def test_parameters_section_lists_every_field_with_its_value_and_origin(full):
    params, _, _, out = full
    table = _table(out["section_parameters"])
    listed = {row[0]: row for row in table.rows}
    fields = [(t, f) for t, obj in params.tables.items() for f in dataclasses.fields(obj)]
    assert sorted(listed) == sorted(f"{t}.{f.name}" for t, f in fields)
    for t, f in fields:
        row = listed[f"{t}.{f.name}"]
        # derived damping coefficients (C_y1, C_y2, c_m: None in the table) are listed with
        # their derived value; the derivation itself is tested against the spec's formulas
        assert float(row[1].split()[0]) == pytest.approx(params.value(f.name), rel=1e-6)
        assert row[2] == f.metadata["unit"]
    counts = [int(x) for x in re.findall(r"(\d+) (?:come from|from a|are)",
                                         _text(out["section_parameters"]))]
    assert sum(counts) == len(fields)
    # origins as the model spec states them: Table 1 and Table 3 from the paper, the
    # bearing masses and stiffnesses and the motor inertia from Chaari et al. 2012
    paper = [f"brake.{f.name}" for f in dataclasses.fields(params.brake)] + [
        f"gear.{n}" for n in ("I_P", "I_R", "R_p", "R_r", "Z_p", "Z_r", "C_p1", "C_p2", "k_s1",
                              "k_s2", "C_s1", "C_s2", "beta", "alpha_g", "epsilon")]
    assert all(listed[n][4] == "paper" for n in paper)
    for n in ("m_b1", "m_b2", "I_M", "k_y1", "k_y2"):
        assert listed[f"gear.{n}"][4].startswith("cited source: Chaari et al. 2012")
    assert listed["load.T_m"][4].startswith("assumption")


def test_critical_speed_rows_equal_the_reference_for_each_alpha(full, spec):
    _, settings, _, out = full
    rows = _table(out["section_critical_speeds"]).rows
    lo, hi = settings.speed_range
    expected = []
    for a in ALPHAS:
        values = dict(spec.TABLE1, alpha=a)
        for c in reference_crossings(values, "four_contact", lo, hi):
            expected.append((c, unstable_count(values, "four_contact", hi)))
    assert len(rows) == len(expected) == 4  # one destabilising crossing per alpha
    for row, (c, n_hi) in zip(rows, expected, strict=True):
        assert float(row[1]) == pytest.approx(c.speed, rel=1e-10)  # printed to 10 digits
        assert row[2] == c.direction
        assert float(row[3]) == pytest.approx(c.frequency_hz, rel=5e-6)  # 6 digits
        assert row[4] == f"{n_hi} unstable poles at {hi:g} rad/s"


def test_modal_section_at_half_the_critical_speed_equals_qz(full, spec):
    params, _, _, out = full
    (first,) = reference_crossings(spec.TABLE1, "four_contact", 0.01, 1e4)
    speed = 0.5 * first.speed  # the lower operating point of the default settings
    assert f"disc speed {speed:.4g} rad/s" in _text(out["section_modal_table"])
    freq, zeta, share, dominant = qz_modes(params, speed)
    rows = _table(out["section_modal_table"]).rows
    assert rows[0][1:4] == ("0", "—", "q3")
    for row, f, z, s, d in zip(rows[1:], freq, zeta, share, dominant, strict=True):
        assert float(row[1]) == pytest.approx(f, rel=5e-5)  # 5 digits
        assert float(row[2]) == pytest.approx(z, rel=5e-4)  # 4 digits
        assert row[3] == d and row[4] == f"{100 * s.max():.0f} %"


def test_stability_map_section_states_a_boundary_within_the_map_resolution(full):
    text = _text(full[3]["section_stability_map"])
    dev, step = (float(x) for x in re.search(
        r"within ([0-9.]+) % of the speed \(the map's speed step is ([0-9.]+) %\)", text).groups())
    assert dev < step  # the certified boundary lies on the drawn zero contour


def test_comparison_section_shows_every_claim_with_the_modal_frequencies(full):
    params, settings, inputs, out = full
    rows = _table(out["section_comparison"]).rows
    expected = paper_comparison(params, settings.speed_range, inputs.modal.frequency_hz)
    assert rows == tuple((r.source, r.claim, r.model, r.verdict) for r in expected)
    assert [r[0] for r in rows] == ["Fig. 7, 11", "Fig. 7", "Fig. 8", "Fig. 9", "Fig. 10",
                                    "Table 4"]
    assert [r[3] for r in rows] == ["reproduced"] * 5 + ["differs"]


# From the outside review of issue 8 (formerly tests/test_review_issue8.py): the report's
# parameter table says "set by the user" for every value the user changed, not the published
# source of the value it replaced.
def _parameter_rows(params):
    section = section_parameters(ReportInputs(params, ReportSettings.quick()))
    table = next(b for b in section.blocks if hasattr(b, "rows"))
    text = next(b for b in section.blocks if not hasattr(b, "rows")).text
    return {r[0]: r for r in table.rows}, text


def test_report_says_set_by_the_user_for_every_changed_value():
    # the user's own input is the reference: k_y1 and mu changed, C_y2 set explicitly
    p = (brakectl.preset("paper").with_value("k_y1", 4e8).with_value("mu", 0.35)
         .with_value("C_y2", 1200.0))
    rows, text = _parameter_rows(p)
    for name in ("gear.k_y1", "brake.mu", "gear.C_y2"):
        assert rows[name][4] == "set by the user", rows[name]
    # unchanged values keep their origin; C_y1 follows k_y1 and says it is derived
    assert rows["brake.k"][4] == "paper"
    assert rows["gear.k_y2"][4].startswith("cited source")
    assert "derived from the damping ratio zeta_y1" in rows["gear.C_y1"][4]
    assert float(rows["gear.C_y1"][1]) == pytest.approx(2 * 0.05 * math.sqrt(4e8 * 1.8),
                                                        rel=1e-5)  # 6 digits printed
    assert "3 set by the user" in text


def test_report_of_the_paper_values_has_nothing_set_by_the_user():
    rows, text = _parameter_rows(brakectl.preset("paper"))
    assert not [r for r in rows.values() if r[4] == "set by the user"]
    assert "set by the user" not in text
