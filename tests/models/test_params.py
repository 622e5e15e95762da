"""Parameters: presets, validation, ``with_value``, TOML files and angles with units.

Expected values are typed from the model spec (Table 1) in ``conftest.TABLE1``; the
expected allowed ranges below are this test's reading of what physics allows.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib

import numpy as np
import pytest

import brakectl

# field -> (a value just outside the range, text of the allowed range in the message)
RANGES = {
    "r": (0.0, "> 0"),
    "h": (-0.02, "> 0"),
    "I_D1": (0.0, "> 0"),
    "I_D2": (-1.0, "> 0"),
    "I_D3": (0.0, "> 0"),
    "k_t": (-1.88e7, "> 0"),
    "d_t": (-1e-9, ">= 0"),
    "k": (-1.0, ">= 0"),
    "d": (-5.0, ">= 0"),
    "N0": (-3000.0, ">= 0"),
    "mu": (2.5, "[0, 2]"),
    "alpha": (3.2, "[0, 3.14159]"),
}
# boundary values that are allowed
EDGES = [("d_t", 0.0), ("k", 0.0), ("d", 0.0), ("N0", 0.0), ("mu", 0.0), ("mu", 2.0),
         ("alpha", 0.0), ("alpha", math.pi), ("r", 1e-300)]

BRAKE_FIELDS = list(RANGES)


def _check_message(exc: pytest.ExceptionInfo, name: str, value_text: str, allowed: str):
    msg = str(exc.value)
    assert f"brake.{name}" in msg, msg
    assert value_text in msg, msg
    assert allowed in msg, msg
    assert "\n" not in msg


# -- presets ------------------------------------------------------------------------------


def test_paper_preset_is_table_1(paper, spec):
    assert paper.model == "four_contact"
    for name, value in spec.TABLE1.items():
        assert getattr(paper.brake, name) == pytest.approx(value, rel=1e-15, abs=0), name
    assert {f.name for f in dataclasses.fields(paper.brake)} == set(spec.TABLE1)


def test_two_contact_preset(two_contact, spec):
    assert two_contact.model == "two_contact"
    for name, value in spec.TABLE1.items():
        assert getattr(two_contact.brake, name) == pytest.approx(value, rel=1e-15, abs=0)


def test_unknown_preset_names_it():
    with pytest.raises(ValueError, match="'wet_road'.*paper.*two_contact"):
        brakectl.preset("wet_road")


def test_params_are_frozen(paper):
    with pytest.raises(dataclasses.FrozenInstanceError):
        paper.brake.mu = 0.5
    with pytest.raises(dataclasses.FrozenInstanceError):
        paper.model = "two_contact"


def test_default_constructor_is_paper(paper):
    assert brakectl.Params() == paper
    assert brakectl.BrakeParams() == paper.brake


# -- validation at construction -------------------------------------------------------------


@pytest.mark.parametrize("name", BRAKE_FIELDS)
def test_out_of_range_raises_naming_field_value_range(name):
    bad, allowed = RANGES[name]
    with pytest.raises(ValueError, match="out of range") as exc:
        brakectl.BrakeParams(**{name: bad})
    _check_message(exc, name, repr(bad), allowed)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf], ids=["nan", "inf", "-inf"])
@pytest.mark.parametrize("name", BRAKE_FIELDS)
def test_non_finite_raises(name, bad):
    with pytest.raises(ValueError, match="not finite") as exc:
        brakectl.BrakeParams(**{name: bad})
    _check_message(exc, name, repr(bad), RANGES[name][1])


@pytest.mark.parametrize(
    "bad",
    ["0.3", None, True, 0.3 + 0j, [0.3]],
    ids=["str", "None", "bool", "complex", "list"],
)
@pytest.mark.parametrize("name", ["r", "mu", "alpha", "k"])
def test_wrong_type_raises(name, bad):
    with pytest.raises(ValueError, match="must be a number") as exc:
        brakectl.BrakeParams(**{name: bad})
    _check_message(exc, name, repr(bad), RANGES[name][1])


@pytest.mark.parametrize(("name", "value"), EDGES, ids=[f"{n}={v:g}" for n, v in EDGES])
def test_range_edges_are_allowed(name, value):
    assert getattr(brakectl.BrakeParams(**{name: value}), name) == value


@pytest.mark.parametrize(
    "value", [6000000, np.float64(6e6), np.int64(6000000)], ids=["int", "np.float64", "np.int64"]
)
def test_numbers_become_python_floats(value):
    p = brakectl.BrakeParams(k=value)
    assert type(p.k) is float
    assert p.k == 6e6


def test_unknown_model_names_it():
    with pytest.raises(ValueError, match="'six_contact'.*four_contact.*two_contact"):
        brakectl.Params(model="six_contact")


def test_brake_must_be_brake_params():
    with pytest.raises(ValueError, match="brake"):
        brakectl.Params(brake={"mu": 0.3})


def test_replace_validates(paper):
    with pytest.raises(ValueError, match="brake.mu"):
        dataclasses.replace(paper.brake, mu=-0.1)


# -- with_value / value -------------------------------------------------------------------


def test_with_value_changes_one_field(paper, spec):
    q = paper.with_value("mu", 0.45)
    assert q.brake.mu == 0.45
    assert paper.brake.mu == 0.3  # the original is untouched
    assert q.model == paper.model
    for name, value in spec.TABLE1.items():
        if name != "mu":
            assert getattr(q.brake, name) == getattr(paper.brake, name) == pytest.approx(value)
    assert q.value("mu") == 0.45


def test_with_value_keeps_model(two_contact):
    q = two_contact.with_value("alpha", math.pi / 2)
    assert q.model == "two_contact"
    assert q.brake.alpha == math.pi / 2


@pytest.mark.parametrize(
    ("name", "bad", "what"),
    [("mu", -0.1, "out of range"), ("k", math.nan, "not finite"), ("r", "0.1", "number")],
    ids=["out-of-range", "nan", "str"],
)
def test_with_value_validates(paper, name, bad, what):
    with pytest.raises(ValueError, match=what) as exc:
        paper.with_value(name, bad)
    assert f"brake.{name}" in str(exc.value)


def test_with_value_unknown_name(paper):
    with pytest.raises(ValueError, match="'mu_static'"):
        paper.with_value("mu_static", 0.3)
    with pytest.raises(ValueError, match="'mu_static'"):
        paper.value("mu_static")


# -- angles ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "radians"),
    [
        ("30 deg", math.pi / 6),
        ("30deg", math.pi / 6),
        ("45 degrees", math.pi / 4),
        ("90 degree", math.pi / 2),
        ("60°", math.pi / 3),
        (" 1.5e1 deg ", math.pi / 12),
        ("0.5 rad", 0.5),
        ("0.5", 0.5),
        (0.7, 0.7),
        (1, 1.0),
    ],
    ids=lambda v: repr(v),
)
def test_parse_angle(text, radians):
    assert brakectl.parse_angle(text) == pytest.approx(radians, rel=1e-15)


@pytest.mark.parametrize(
    "bad", ["30 furlongs", "deg", "", "thirty deg", "30 deg deg", True, None],
    ids=lambda v: repr(v),
)
def test_parse_angle_rejects(bad):
    with pytest.raises(ValueError, match="alpha"):
        brakectl.parse_angle(bad, "alpha")


# -- TOML files -------------------------------------------------------------------------


ODD_FLOATS = {
    "mu": 0.1 + 0.2,  # 0.30000000000000004
    "d_t": 1e-300,
    "d": 5e-324,  # smallest subnormal
    "k_t": 1.7976931348623157e308,  # largest float
    "alpha": math.pi,
    "N0": -0.0,
    "r": 0.1 * 3,
    "h": 1 / 3,
    "I_D1": 2.0**-20,
}


@pytest.mark.parametrize("name", ["paper", "two_contact"])
def test_save_load_round_trips_presets(tmp_path, name):
    p = brakectl.preset(name)
    path = tmp_path / "p.toml"
    brakectl.save_params(p, path)
    assert brakectl.load_params(path) == p


def test_save_load_round_trips_odd_floats_bit_for_bit(tmp_path, paper):
    p = paper
    for name, value in ODD_FLOATS.items():
        p = p.with_value(name, value)
    path = tmp_path / "odd.toml"
    brakectl.save_params(p, path)
    q = brakectl.load_params(str(path))  # str paths work too
    assert q == p
    for name, value in ODD_FLOATS.items():
        assert q.brake.__getattribute__(name).hex() == float(value).hex(), name


def test_saved_file_is_plain_toml(tmp_path, paper):
    p = paper.with_value("mu", 0.45)
    path = tmp_path / "p.toml"
    brakectl.save_params(p, path)
    data = tomllib.loads(path.read_text(encoding="utf-8"))
    assert data["model"] == "four_contact"
    assert data["brake"]["mu"] == 0.45
    assert data["brake"]["alpha"] == pytest.approx(math.pi / 6, rel=1e-15)


def test_alpha_with_unit_in_file(write_toml):
    p = brakectl.load_params(write_toml('[brake]\nalpha = "30 deg"\n'))
    assert p.brake.alpha == pytest.approx(math.pi / 6, rel=1e-15)
    p = brakectl.load_params(write_toml('[brake]\nalpha = "90deg"\n'))
    assert p.brake.alpha == pytest.approx(math.pi / 2, rel=1e-15)
    p = brakectl.load_params(write_toml("[brake]\nalpha = 0.25\n"))
    assert p.brake.alpha == 0.25


def test_empty_file_is_paper(write_toml, paper):
    assert brakectl.load_params(write_toml("")) == paper


def test_missing_keys_take_paper_values(write_toml, spec):
    p = brakectl.load_params(write_toml("[brake]\nmu = 0.4\nk = 5000000\n"))
    assert p.model == "four_contact"
    assert p.brake.mu == 0.4
    assert p.brake.k == 5e6 and type(p.brake.k) is float
    for name, value in spec.TABLE1.items():
        if name not in ("mu", "k"):
            assert getattr(p.brake, name) == pytest.approx(value, rel=1e-15), name


def test_model_only_file(write_toml, two_contact):
    assert brakectl.load_params(write_toml('model = "two_contact"\n')) == two_contact


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ("colour = 3\n", "'colour'"),
        ("[brakes]\nmu = 0.3\n", "'brakes'"),
        ("[brake]\nkt = 1e7\n", "'kt'"),
        ("[brake]\nmu = 0.3\nMu = 0.4\n", "'Mu'"),
    ],
    ids=["top-level", "misspelt-table", "brake-kt", "brake-Mu"],
)
def test_unknown_key_is_an_error_naming_it(write_toml, text, key):
    path = write_toml(text)
    with pytest.raises(ValueError, match="unknown key") as exc:
        brakectl.load_params(path)
    assert key in str(exc.value)
    assert str(path) in str(exc.value)


@pytest.mark.parametrize(
    ("text", "needles"),
    [
        ("[brake]\nmu = 5\n", ["brake.mu", "5.0", "[0, 2]"]),
        ("[brake]\nmu = nan\n", ["brake.mu", "nan", "not finite"]),
        ("[brake]\nk = -inf\n", ["brake.k", "-inf", "not finite"]),
        ("[brake]\nr = 0\n", ["brake.r", "0.0", "> 0"]),
        ('[brake]\nmu = "high"\n', ["brake.mu", "'high'", "number"]),
        ("[brake]\nd = [1, 2]\n", ["brake.d", "[1, 2]", "number"]),
        ('[brake]\nalpha = "30 furlongs"\n', ["alpha", "30 furlongs"]),
        ('[brake]\nalpha = "-30 deg"\n', ["brake.alpha", "out of range"]),
        ("[brake]\nalpha = true\n", ["alpha", "True"]),
        ('model = "six_contact"\n', ["model", "'six_contact'"]),
        ("model = 4\n", ["model", "4"]),
        ("brake = 3\n", ["[brake]", "3"]),
    ],
    ids=["mu-5", "mu-nan", "k-inf", "r-0", "mu-str", "d-list", "alpha-unit", "alpha-negative",
         "alpha-bool", "model-unknown", "model-int", "brake-not-table"],
)
def test_invalid_value_in_file(write_toml, text, needles):
    path = write_toml(text)
    with pytest.raises(ValueError) as exc:
        brakectl.load_params(path)
    msg = str(exc.value)
    assert str(path) in msg
    for needle in needles:
        assert needle in msg, msg


@pytest.mark.parametrize(
    "text", ["mu = = 3\n", "[brake\nmu = 0.3\n", '[brake]\nalpha = "30 deg\n', "[brake]\nmu 0.3\n"],
    ids=["double-equals", "unclosed-table", "unclosed-string", "no-equals"],
)
def test_malformed_toml(write_toml, text):
    path = write_toml(text)
    with pytest.raises(ValueError, match="not valid TOML") as exc:
        brakectl.load_params(path)
    assert str(path) in str(exc.value)


def test_missing_file(tmp_path):
    path = tmp_path / "nowhere" / "params.toml"
    with pytest.raises(ValueError, match="does not exist") as exc:
        brakectl.load_params(path)
    assert str(path) in str(exc.value)


def test_directory_instead_of_file(tmp_path):
    with pytest.raises(ValueError, match="directory"):
        brakectl.load_params(tmp_path)


def test_file_not_utf8(tmp_path):
    path = tmp_path / "latin1.toml"
    path.write_bytes(b"# \xe9\xff\n[brake]\nmu = 0.3\n")
    with pytest.raises(ValueError, match="cannot be read|not valid TOML") as exc:
        brakectl.load_params(path)
    assert str(path) in str(exc.value)
