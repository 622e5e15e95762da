"""The paper brake's critical friction (and contact stiffness) at a fixed speed against the
exact Hurwitz polynomial in the swept parameter.

Reference: :mod:`exact_sweep` (in this folder), exact rational arithmetic independent of
brakectl: the brake matrices typed from ``docs/model.md`` section 2 with the rational values of
Table 1's doubles, the characteristic quartic expanded exactly, its Hurwitz determinant
``D3 = a1 a2 a3 - a0 a3^2 - a1^2 a4`` recovered as an exact polynomial in the parameter by
Lagrange interpolation (degree 6 in mu, 2 in k, 3 in d), its real roots isolated by a Sturm sequence
and bisected in Fractions, kept where ``a1 / a3 > 0`` (a pair on the axis), each crossing's
direction and the end counts from exact Routh counts.
"""

from __future__ import annotations

import json
import math

import pytest
from exact_sweep import TABLE1, reference_crossings

import brakectl
from brakectl.cli import main

SPEEDS = (2.0, 5.0, 6.0, 7.0, 8.0, 10.0, 50.0)
"""Speeds (rad/s) of the mu sweeps over (0, 1). In this reading of the paper a larger mu
stabilises (the friction-direction damping ``mu h^2 N0 / (2 r Omega)`` grows with mu): at 5..8
rad/s the brake is unstable at mu = 0 and one pair stabilises at mu in (0, 1); at 2 rad/s it is
stable, at 10 and 50 unstable throughout the range (no crossing: the end counts are checked)."""
WITH_MU_CROSSING = (5.0, 6.0, 7.0, 8.0)
K_SPEEDS = (5.0, 7.0, 10.0, 50.0)
"""Speeds of the contact-stiffness sweeps over (0, 1e8) N/m: no crossing at 5 rad/s, one
destabilising crossing at the others."""
D_SPEEDS = (3.0, 6.0, 10.0, 50.0)
"""Speeds of the contact-damping sweeps over (0, 200) N s/m: stable throughout at 3 rad/s,
one stabilising crossing at the others (more contact damping stabilises)."""
ALPHA_SPEEDS = (2.0, 5.0, 10.0, 50.0)
"""Speeds of the phase-angle sweeps over (0.05, 3) rad: one destabilising crossing, none at
50 rad/s (unstable throughout)."""
RTOL = 1e-11
"""Relative tolerance on crossing values and frequencies (the Hurwitz path in the swept
parameter achieves about 7e-13 against the exact roots)."""


def test_table1_is_the_preset():
    """The values written here are brakectl's ``paper`` preset (so both analyse one model)."""
    p = brakectl.preset("paper")
    assert p.model == "four_contact"
    for name, value in TABLE1.items():
        assert p.value(name) == value, name


def test_reference_at_nominal_speed_is_consistent():
    """Self-check of the reference: at the nominal critical speed 6.658 rad/s (docs/model.md
    section 4, the published check of this reading) the mu sweep crosses at the nominal 0.3,
    stabilising as mu rises (the speed sweep at mu = 0.3 destabilises as the speed rises)."""
    crossings, ends = reference_crossings("mu", 6.6577, 0.0, 1.0)
    assert [d for _, d, _ in crossings] == ["stabilising"] and ends == (2, 0)
    assert crossings[0][0] == pytest.approx(0.3, rel=1e-4)


def test_reference_in_alpha_at_nominal_speed():
    """Self-check of the alpha reference: at the nominal critical speed (6.6577 rad/s, 5
    digits) the alpha sweep crosses at the nominal alpha = pi / 6, destabilising as alpha
    rises (the brake is stable at the nominal point below that speed)."""
    crossings, ends = reference_crossings("alpha", 6.6577, 0.05, 3.0)
    assert [d for _, d, _ in crossings] == ["destabilising"] and ends == (0, 2)
    assert crossings[0][0] == pytest.approx(math.pi / 6, rel=1e-4)


@pytest.mark.parametrize("speed", SPEEDS)
def test_critical_mu_at_fixed_speed(speed):
    """``critical_values(paper, "mu", (0, 1), speed=S)``: the same crossings as the exact
    Hurwitz polynomial in mu (values and frequencies to 1e-11, directions, end counts)."""
    expected, ends = reference_crossings("mu", speed, 0.0, 1.0)
    assert bool(expected) == (speed in WITH_MU_CROSSING)
    cv = brakectl.critical_values(brakectl.preset("paper"), "mu", (0, 1), speed=speed)
    assert [c.direction for c in cv] == [e[1] for e in expected]
    for c, (value, _, freq) in zip(cv, expected, strict=True):
        assert c.value == pytest.approx(value, rel=RTOL)
        assert c.frequency_hz == pytest.approx(freq, rel=RTOL)
    assert tuple(cv.unstable_poles) == ends
    first = next((e[0] for e in expected if e[1] == "destabilising"), None)
    if ends[0]:
        assert cv.critical_value == 0.0  # unstable at the range's lower end
    elif first is None:
        assert cv.critical_value is None  # stable throughout
    else:
        assert cv.critical_value == pytest.approx(first, rel=RTOL)


PARAMETER_CASES = ([("k", (0.0, 1e8), s, s != 5.0) for s in K_SPEEDS]
                   + [("d", (0.0, 200.0), s, s != 3.0) for s in D_SPEEDS]
                   + [("alpha", (0.05, 3.0), s, s != 50.0) for s in ALPHA_SPEEDS])


@pytest.mark.parametrize(("name", "value_range", "speed", "crosses"), PARAMETER_CASES)
def test_critical_value_of_another_parameter(name, value_range, speed, crosses):
    """The same for the contact stiffness ``k`` over ``(0, 1e8)`` N/m (D3 of degree 2), the
    contact damping ``d`` over ``(0, 200)`` N s/m (degree 3) and the phase angle ``alpha``
    over ``(0.05, 3)`` rad (``(1 + t^2)^4 D3`` of degree 8 in ``t = tan(alpha/2)``)."""
    expected, ends = reference_crossings(name, speed, *value_range)
    assert bool(expected) == crosses
    cv = brakectl.critical_values(brakectl.preset("paper"), name, value_range, speed=speed)
    assert [c.direction for c in cv] == [e[1] for e in expected]
    for c, (value, _, freq) in zip(cv, expected, strict=True):
        assert c.value == pytest.approx(value, rel=RTOL)
        assert c.frequency_hz == pytest.approx(freq, rel=RTOL)
    assert tuple(cv.unstable_poles) == ends


@pytest.mark.parametrize("speed", WITH_MU_CROSSING)
def test_critical_mu_and_critical_speed_agree(speed):
    """Two different sweeps of one crossing set: at each crossing ``mu_c`` of the mu sweep at
    ``S`` (``critical_values``) the brake has a crossing in speed at ``S``
    (``critical_speeds``), at the same frequency."""
    paper = brakectl.preset("paper")
    cv = brakectl.critical_values(paper, "mu", (0, 1), speed=speed)
    assert len(cv) == 1
    cs = brakectl.critical_speeds(paper.with_value("mu", cv[0].value), (0.5 * speed, 2 * speed))
    near = min(cs, key=lambda c: abs(c.speed - speed))
    assert near.speed == pytest.approx(speed, rel=RTOL)
    assert near.frequency_hz == pytest.approx(cv[0].frequency_hz, rel=RTOL)


@pytest.mark.parametrize(("vary", "name", "value_range"),
                         [("mu=0:1", "mu", (0.0, 1.0)),
                          ("alpha=10deg:170deg", "alpha",
                           (math.radians(10.0), math.radians(170.0)))])
def test_cli_critical_value_json(tmp_path, capsys, vary, name, value_range):
    """``brakectl critical-value --params FILE --vary ... --speed 6 --json``: the issue's JSON
    keys and the exact reference's crossings (an angle range may carry a unit)."""
    path = tmp_path / "brake.toml"
    path.write_text('model = "four_contact"\n[brake]\n' + "".join(
        f"{k} = {v!r}\n" for k, v in TABLE1.items()))
    rc = main(["critical-value", "--params", str(path), "--vary", vary, "--speed", "6",
               "--json"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    obj = json.loads(out)
    assert set(obj) == {"name", "unit", "speed", "method", "value_range", "critical_value",
                        "unstable_poles", "crossings", "summary"}
    assert obj["name"] == name and obj["speed"] == 6.0
    assert obj["unit"] == {"mu": "-", "alpha": "rad"}[name]  # SI: an angle in rad
    assert obj["value_range"] == pytest.approx(list(value_range), rel=1e-15)
    expected, ends = reference_crossings(name, 6.0, *value_range)
    assert obj["unstable_poles"] == list(ends)
    assert [c["direction"] for c in obj["crossings"]] == [e[1] for e in expected]
    for c, (value, _, freq) in zip(obj["crossings"], expected, strict=True):
        assert c["value"] == pytest.approx(value, rel=RTOL)
        assert c["frequency_hz"] == pytest.approx(freq, rel=RTOL)
    first = next((e[0] for e in expected if e[1] == "destabilising"), None)
    assert obj["critical_value"] == (value_range[0] if ends[0] else pytest.approx(first,
                                                                                 rel=RTOL))
