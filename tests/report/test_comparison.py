"""The report's paper-vs-model verdicts, every row, against the exact reference.

Each row of :func:`brakectl.report.comparison.paper_comparison` states critical speeds at a
few values of one parameter and a verdict on the paper's claimed trend. Here every printed
speed is recomputed with the 50-digit reference of ``reference_crossings`` (mpmath roots of
the Hurwitz numerator from the spec's matrices), and the verdict is derived from those
reference numbers by the claim's own words: *reproduced* iff the critical speed moves in the
claimed direction from the first to the last value with no step against it larger than 1 %
(the report's stated tolerance for a flat tail) — or, for mu, iff it changes by more than
5 %. The parameter sets give every verdict: the presets (all reproduced), a random brake that
is stable throughout at every value (nothing can be seen: not reproduced).
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from reference_crossings import reference_critical_speed

from brakectl.report.comparison import paper_comparison

RANGE = (0.01, 1e4)
ALPHAS = (math.pi / 6, math.pi / 4, math.pi / 3, math.pi / 2)  # the paper's four angles
STABLE_EVERYWHERE = {  # soft contact, heavy pad damping: the reference finds no crossing
    "r": 0.2744, "h": 0.0149, "I_D1": 0.05, "I_D2": 1.3, "I_D3": 0.08, "k_t": 3e7,
    "d_t": 5.0, "k": 2e4, "d": 300.0, "N0": 150.0, "mu": 0.1, "alpha": 0.3}
ENTRY = re.compile(r"(\w+) = ([-0-9.e+]+): (stable in range|([-0-9.e+]+) rad/s)")


def _reference(values, model, name, v):
    c = reference_critical_speed(dict(values, **{name: v}), model, *RANGE)
    return math.inf if c is None else c


def _expected_verdict(name, crit):
    if name == "mu":
        finite = [c for c in crit if math.isfinite(c)]
        if len(finite) < len(crit):  # stable at some values, unstable at others
            return "reproduced" if finite else "not reproduced"
        return "reproduced" if (max(crit) - min(crit)) / min(crit) > 0.05 else "not reproduced"
    up = name in ("d", "d_t")  # damping stabilises; alpha and k: the speed falls
    steps = list(zip(crit[:-1], crit[1:], strict=True))
    if up:
        ok = all(b >= a * 0.99 for a, b in steps) and crit[-1] > crit[0]
    else:
        ok = all(b <= a * 1.01 for a, b in steps) and crit[-1] < crit[0]
    return "reproduced" if ok else "not reproduced"


CASES = [("paper", None, "four_contact"), ("two_contact", None, "two_contact"),
         ("stable-everywhere", STABLE_EVERYWHERE, "four_contact")]


@pytest.mark.parametrize(("case", "values", "model"), CASES, ids=[c[0] for c in CASES])
def test_every_row_numbers_and_verdict_follow_the_reference(spec, case, values, model):
    values = values or spec.TABLE1
    params = spec.params(values, model)
    rows = paper_comparison(params, RANGE, modal_frequencies_hz=[0.0, 247.2, 1725.0])
    names = {m.group(1) for r in rows[:-1] for m in ENTRY.finditer(r.model)}
    verdicts = []
    for row in rows[:-1]:
        entries = ENTRY.findall(row.model)
        name = entries[0][0]
        assert {e[0] for e in entries} == {name}
        points = ALPHAS if name == "alpha" else [float(e[1]) for e in entries]
        crit = [_reference(values, model, name, v) for v in points]
        for (_, _, text, speed), c in zip(entries, crit, strict=True):
            if math.isfinite(c):
                assert float(speed) == pytest.approx(c, rel=5e-4), (name, text, c)  # 4 digits
            else:
                assert text == "stable in range"
        assert row.verdict == _expected_verdict(name, crit), (row, crit)
        verdicts.append(row.verdict)
    assert ("alpha" in names) == (model == "four_contact")
    assert names >= {"k", "d", "d_t", "mu"}
    # Table 4: the printed eigenfrequencies are the ones given, and cannot match
    table4 = rows[-1]
    assert table4.source == "Table 4" and table4.verdict == "differs"
    assert "eigenfrequencies 0, 247, 1725 Hz" in table4.model
    f_tilt = math.sqrt(values["k_t"] / values["I_D1"]) / (2 * math.pi)
    assert f"sqrt(k_t/I_D1)/2pi = {f_tilt:.0f} Hz" in table4.model
    expected = {"stable-everywhere": {"not reproduced"}}.get(case, {"reproduced"})
    assert set(verdicts) == expected


def test_a_flat_row_says_it_does_not_change(spec):
    rows = paper_comparison(spec.params(STABLE_EVERYWHERE, "four_contact"), RANGE)
    assert rows[1].model.startswith("critical speed does not change: k = 1e+05: stable")
    assert np.all(["stable in range" in r.model for r in rows])
