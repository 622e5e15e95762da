"""The report's shared inputs: each analysis that several sections use is computed once.

Reference: the number of calls the sections need at the least, one certified critical-speed
analysis per phase angle studied (the paper's four for the four-contact brake) and one at
the model's own alpha; the old report made one more in every section that used the critical
speed (operating points, time responses, sensitivity) and read the rest from a mutable
dictionary filled by whichever section ran first.
"""

from __future__ import annotations

import math

import pytest

import brakectl
from brakectl.report.build import ReportSettings, sections_of
from brakectl.report.inputs import ReportInputs
from brakectl.report.sections import brake, family


@pytest.fixture
def counted(monkeypatch):
    import brakectl.report.inputs as inputs_module

    calls = []
    real = inputs_module.critical_speeds

    def spy(model, speed_range):
        calls.append(model)
        return real(model, speed_range)

    monkeypatch.setattr(inputs_module, "critical_speeds", spy)
    return calls


def test_critical_speeds_are_computed_once_for_every_section(counted):
    inputs = ReportInputs(brakectl.preset("paper"), ReportSettings.quick())
    for _ in range(2):  # sections in any order, any number of times
        brake.section_modal_table(inputs)
        brake.section_critical_speeds(inputs)
        brake.section_comparison(inputs)
    assert len(counted) == 4 + 1  # the paper's four alphas, then the preset's own
    assert sorted(m.brake.alpha for m in counted[1:]) == pytest.approx(
        sorted([math.pi / 6, math.pi / 4, math.pi / 3, math.pi / 2]), rel=1e-15)
    # the operating points: half and twice the critical speed of the preset (model spec:
    # 6.658 rad/s), the modal table at the lower one
    lo, hi = inputs.operating_speeds
    assert lo == pytest.approx(0.5 * 6.658, rel=1e-3) and hi == 4 * lo
    assert inputs.modal.speed == lo


def test_a_family_shares_one_analysis(counted):
    fam = brakectl.load_model("disk_brake100")
    inputs = ReportInputs(fam, ReportSettings(speed_range=(5.0, 8.0)))
    family.section_critical_speeds(inputs)
    family.section_modal_table(inputs)
    assert len(counted) == 1 and counted[0] is fam
    assert inputs.critical is inputs.critical_by_alpha[None]


def test_sections_follow_the_model_kind():
    assert sections_of(brakectl.preset("paper")) is brake.SECTIONS
    assert sections_of(brakectl.load_model("disk_brake100")) is family.SECTIONS
    # the same eleven sections in the same order for both kinds (the report's layout)
    assert [f.__name__ for f in brake.SECTIONS] == [f.__name__ for f in family.SECTIONS]
