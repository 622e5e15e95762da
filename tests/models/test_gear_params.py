"""Gear-stage, load and initial parameters: values of spec section 3, validation, TOML."""

from __future__ import annotations

import dataclasses
import math

import pytest

import brakectl
from brakectl.models.paramfile import load_params, save_params
from brakectl.models.params import field_info

SPEC_GEAR = {
    "m_b1": 1.8, "m_b2": 2.5, "I_M": 4.3e-3, "I_P": 2.6e-4, "I_R": 4.5e-4, "R_p": 0.025,
    "R_r": 0.055, "Z_p": 20, "Z_r": 40, "k_y1": 1e8, "k_y2": 1e8, "C_p1": 0.005,
    "C_p2": 0.005, "k_s1": 1e5, "k_s2": 1e5, "C_s1": 0.005, "C_s2": 0.005,
    "beta": math.radians(20), "alpha_g": math.radians(20), "epsilon": 1.6, "k_min": 1e8,
    "k_max": 2e8, "cst": 0.5,
}
"""Spec section 3 / paper Table 3 values, typed from the spec."""


def test_gear_values_are_the_spec_table(paper):
    for name, value in SPEC_GEAR.items():
        assert getattr(paper.gear, name) == pytest.approx(value, rel=1e-15), name
    assert paper.load.T_m == 20.0
    assert paper.initial.q1 == 1e-5


def test_damping_defaults_are_the_spec_formulas(paper):
    # spec section 3 prints 1341.6, 1581.1 and "about 419" N s/m
    g = paper.gear
    assert g.C_y1 is None and g.C_y2 is None and g.c_m is None  # derived, not set
    assert g.damping("C_y1") == pytest.approx(1341.6, abs=0.05)
    assert g.damping("C_y2") == pytest.approx(1581.1, abs=0.05)
    m_eq = 1 / (0.025**2 / 2.6e-4 + 0.055**2 / 4.5e-4)
    k_mean = 0.6 * 2e8 + 0.4 * 1e8
    assert g.damping("c_m") == pytest.approx(2 * 0.05 * math.sqrt(k_mean * m_eq), rel=1e-12)
    assert round(g.damping("c_m")) == 419
    assert paper.value("c_m") == g.damping("c_m")


SPEC_DAMPING = {
    # name: (its ratio, the spec's formula typed from spec section 3, for a GearParams g)
    "C_y1": ("zeta_y1", lambda g, z: 2 * z * math.sqrt(g.k_y1 * g.m_b1)),
    "C_y2": ("zeta_y2", lambda g, z: 2 * z * math.sqrt(g.k_y2 * g.m_b2)),
    "c_m": ("zeta_m", lambda g, z: 2 * z * math.sqrt(
        ((g.epsilon - 1) * g.k_max + (2 - g.epsilon) * g.k_min)
        / (g.R_p**2 / g.I_P + g.R_r**2 / g.I_R))),
}
CHANGED = {"k_y1": 3.7e8, "k_y2": 0.41e8, "m_b1": 0.9, "m_b2": 4.4, "k_min": 0.7e8,
           "k_max": 3.1e8, "epsilon": 1.27, "I_P": 3.3e-4, "I_R": 7.9e-4, "R_p": 0.031,
           "R_r": 0.047, "zeta_y1": 0.013, "zeta_y2": 0.21, "zeta_m": 0.08}
"""Inputs of the three formulas, each changed to a value away from the preset."""


@pytest.mark.parametrize("name", SPEC_DAMPING)
def test_derived_damping_follows_its_inputs(name):
    ratio, formula = SPEC_DAMPING[name]
    g = brakectl.GearParams(**CHANGED)
    assert g.damping(name) == pytest.approx(formula(g, CHANGED[ratio]), rel=1e-14)
    # through Params.with_value too: the coefficient follows, not the paper-value number
    p = brakectl.preset("paper").with_value("k_y1", 4e8).with_value("k_min", 1.6e8)
    gp = p.gear
    assert p.value(name) == pytest.approx(formula(gp, 0.05), rel=1e-14)
    assert "derived from the damping ratio" in gp.damping_origin(name)


@pytest.mark.parametrize("name", SPEC_DAMPING)
def test_damping_set_by_the_user_is_used_as_it_is(name, tmp_path):
    g = brakectl.GearParams(**{name: 777.0, "k_y1": 3e8, "k_min": 0.5e8})
    assert g.damping(name) == 777.0
    assert g.damping_origin(name) == "set by the user"
    p = brakectl.preset("paper").with_value(name, 777.0)
    assert p.value(name) == 777.0
    # a parameter file keeps the set coefficient and leaves the derived ones derived
    save_params(p, tmp_path / "p.toml")
    text = (tmp_path / "p.toml").read_text()
    assert f"{name} = 777.0" in text
    assert sum(f"{other} =" in text for other in SPEC_DAMPING) == 1
    back = load_params(tmp_path / "p.toml")
    assert back == p
    assert back.with_value("k_y2", 2e8).value("C_y2") == pytest.approx(
        777.0 if name == "C_y2" else 2 * 0.05 * math.sqrt(2e8 * 2.5), rel=1e-14)


def test_derived_damping_round_trips_as_derived(tmp_path):
    p = brakectl.preset("paper").with_value("zeta_m", 0.02)
    save_params(p, tmp_path / "p.toml")
    back = load_params(tmp_path / "p.toml")
    assert back == p and back.gear.c_m is None
    assert back.value("c_m") == pytest.approx(0.4 * p.with_value("zeta_m", 0.05).value("c_m"),
                                             rel=1e-14)  # linear in the ratio


@pytest.mark.parametrize("name, word", [("m_b1", "Chaari"), ("I_P", "paper"),
                                        ("k_min", "assumption"), ("c_m", "assumption"),
                                        ("zeta_m", "assumption"), ("zeta_y1", "assumption"),
                                        ("T_m", "assumption"), ("q1", "assumption"),
                                        ("cst", "assumption"), ("beta", "paper")])
def test_origin_of_each_value(paper, name, word):
    assert word in field_info(paper, name)["origin"]


def test_field_names_are_unique_across_tables(paper):
    names = [f.name for t in paper.tables.values() for f in dataclasses.fields(t)]
    assert len(names) == len(set(names))
    assert paper.table_of("k_max") == "gear"
    assert paper.with_value("T_m", 5.0).load.T_m == 5.0
    assert paper.with_value("q1", 2e-5).initial.q1 == 2e-5


@pytest.mark.parametrize(
    "changes, words",
    [
        ({"k_min": 3e8}, "k_min"),
        ({"epsilon": 2.5}, "epsilon"),
        ({"epsilon": 0.9}, "epsilon"),
        ({"Z_p": 20.5}, "Z_p"),
        ({"m_b1": -1.0}, "m_b1"),
        ({"beta": math.pi / 2}, "beta"),
        ({"k_s1": 0.0}, "k_s1"),
        ({"c_m": float("nan")}, "c_m"),
        ({"C_y1": -5.0}, "C_y1"),
        ({"zeta_y2": -0.1}, "zeta_y2"),
    ],
    ids=["k_min>k_max", "epsilon>2", "epsilon<1", "fractional-teeth", "negative-mass",
         "beta-90deg", "zero-shaft", "nan", "negative-damping",
         "negative-ratio"],
)
def test_bad_gear_values_raise_one_line(changes, words):
    with pytest.raises(ValueError, match=words) as info:
        brakectl.GearParams(**changes)
    assert "\n" not in str(info.value)


def test_params_rejects_wrong_table_type():
    with pytest.raises(ValueError, match="gear must be a GearParams"):
        brakectl.Params(gear={"k_min": 1.0})


def test_toml_gear_tables_with_angle_units(write_toml):
    path = write_toml('[gear]\nbeta = "15 deg"\nalpha_g = "25deg"\nk_max = 3e8\n'
                      '[load]\nT_m = 35.0\n[initial]\nq1 = 2e-5\n')
    p = load_params(path)
    assert p.gear.beta == pytest.approx(math.radians(15))
    assert p.gear.alpha_g == pytest.approx(math.radians(25))
    assert (p.gear.k_max, p.load.T_m, p.initial.q1) == (3e8, 35.0, 2e-5)


@pytest.mark.parametrize("text, words", [
    ("[gear]\nk_mesh = 1e8\n", "unknown key 'k_mesh' in \\[gear\\]"),
    ("[load]\nT_L = 1.0\n", "unknown key 'T_L' in \\[load\\]"),
    ("[gear]\nk_min = 5e8\n", "k_min"),
    ("[gear]\nepsilon = 3\n", "epsilon"),
], ids=["unknown-gear", "unknown-load", "k_min>k_max", "epsilon"])
def test_toml_bad_gear_input(write_toml, text, words):
    with pytest.raises(ValueError, match=words):
        load_params(write_toml(text))


def test_toml_round_trip(tmp_path, paper):
    p = paper.with_value("k_min", 1.2e8).with_value("T_m", 7.5).with_value("beta", 0.3)
    save_params(p, tmp_path / "p.toml")
    assert load_params(tmp_path / "p.toml") == p
