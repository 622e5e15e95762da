"""``--set NAME=VALUE`` on the command line (issue 18 item 5).

References, per kind of model:
- the paper's brake (``--preset``/``--params``): the poles from the quartic typed from the
  model spec (``conftest.quartic_roots``) with the set values, and the crossings from the
  50-digit Hurwitz reference (``tests/reference_crossings.py``); the same command with the
  value written in a parameter file gives the same numbers;
- a model file (``--model``): the closed-form crossing speed of the two-block model
  (``tests/two_mode_model.py``: ``s = e / (sqrt(a^2 - D^2)/W - damping d)``), the model file
  with the value written in it, and ``family.with_value`` of the API;
- a closed loop (``--controller``): a static gain ``D = g I`` on the tilt rates times the loop
  gain ``G`` is the brake with ``d_t + g G`` (spec quartic); ``actuator_lag`` against
  ``brakectl.closed_loop(..., actuator_lag=...)`` of the API;
- the coupled model (``modes``): the mean mesh stiffness ``(eps - 1) k_max + (2 - eps) k_min``
  (docs/model.md) and ``modal_table`` of the API with the changed gear table.
Bad input: one line on stderr, nothing on stdout, exit status 2.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from reference_crossings import reference_critical_speed, reference_crossings
from two_mode_model import closed_form, write_model

import brakectl
from brakectl.cli import main

STATIC = 'inputs = ["q1_dot", "q2_dot"]\noutputs = ["M1", "M2"]\nD = [[2.0, 0.0], [0.0, 2.0]]\n'
"""A static gain ``u = -2 q'`` on the tilt rates (controller file, README 'Feedback')."""


def _run(capsys, argv):
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def _poles(out: str) -> np.ndarray:
    return np.array([p["re"] + 1j * p["im"] for p in json.loads(out)["poles"]])


# --- the paper's brake ---------------------------------------------------------------------

def test_poles_with_set_values_match_the_spec_quartic_and_a_file(capsys, spec, write_toml):
    argv = ["poles", "--speed", 10, "--json", "--set", "mu=0.45", "--set", "k=8e6",
            "--set", "alpha=45deg"]
    rc, out, err = _run(capsys, argv)
    assert rc == 0, err
    got = _poles(out)
    ref = spec.roots(dict(spec.TABLE1, mu=0.45, k=8e6, alpha=math.pi / 4), 10)
    spec.assert_same_poles(got, ref, rtol=1e-12)  # achieved 4.8e-13
    # the same values written in a parameter file: the same numbers, bit for bit
    path = write_toml("[brake]\nmu = 0.45\nk = 8e6\nalpha = \"45 deg\"\n")
    rc, out, _ = _run(capsys, ["poles", "--speed", 10, "--json", "--params", path])
    assert rc == 0
    np.testing.assert_array_equal(_poles(out), got)


def test_set_overrides_a_parameter_file(capsys, spec, write_toml):
    """``--set`` changes the file's value (radians for an angle given as a bare number)."""
    path = write_toml("[brake]\nmu = 0.45\nd = 9.0\n")
    rc, out, err = _run(capsys, ["poles", "--params", path, "--speed", 3.5, "--json",
                                 "--set", "mu=0.35", "--set", "alpha=0.7"])
    assert rc == 0, err
    ref = spec.roots(dict(spec.TABLE1, mu=0.35, d=9.0, alpha=0.7), 3.5)
    spec.assert_same_poles(_poles(out), ref, rtol=1e-12)  # achieved 4.9e-13


def test_critical_speed_with_set_mu_matches_the_hurwitz_reference(capsys, spec):
    rc, out, err = _run(capsys, ["critical-speed", "--set", "mu=0.4", "--json"])
    assert rc == 0, err
    got = [c["speed"] for c in json.loads(out)["crossings"]]
    ref = reference_crossings(dict(spec.TABLE1, mu=0.4), lo=0.01, hi=1e4)
    assert len(ref) > 0
    assert got == pytest.approx([c.speed for c in ref], rel=1e-13)  # achieved 2.4e-15


def test_critical_speed_table_names_the_set_values(capsys):
    rc, out, _ = _run(capsys, ["critical-speed", "--set", "mu=0.4", "--range", "1:100"])
    assert rc == 0
    assert out.splitlines()[0].startswith("crossings of the four-contact brake (set mu=0.4)")


def test_boundary_with_a_set_value_matches_the_api(capsys, paper):
    argv = ["boundary", "--vary", "k=4e6:8e6:2", "--set", "mu=0.4", "--range", "0.01:1e4",
            "--json"]
    rc, out, err = _run(capsys, argv)
    assert rc == 0, err
    got = json.loads(out)["boundaries"][0]
    ref = brakectl.stability_boundary(paper.with_value("mu", 0.4), "k", [4e6, 8e6],
                                      (0.01, 1e4)).to_dict()
    assert got == json.loads(json.dumps(ref)) | {"alpha": got["alpha"]}


def test_sensitivity_with_a_set_value_matches_the_api(capsys, paper):
    rc, out, err = _run(capsys, ["sensitivity", "--set", "d=8", "--range", "1:100", "--json"])
    assert rc == 0, err
    ref = brakectl.sensitivity(paper.with_value("d", 8.0), (1.0, 100.0)).to_dict()
    assert json.loads(out) == json.loads(json.dumps(ref))


def test_optimize_starts_from_the_set_design(capsys, spec):
    """The nominal design is the one set: its critical speed (50-digit Hurwitz reference) and
    the relative change measured from it, |d - 8| / 8."""
    rc, out, err = _run(capsys, ["optimize", "--vary", "d=1:20", "--set", "d=8",
                                 "--range", "1:100", "--json"])
    assert rc == 0, err
    got = json.loads(out)
    ref = reference_critical_speed(dict(spec.TABLE1, d=8.0), lo=1.0, hi=100.0)
    assert got["nominal_speed"] == pytest.approx(ref, rel=1e-14)  # achieved 4e-16
    assert got["change"] == pytest.approx(abs(got["values"]["d"] - 8.0) / 8.0, rel=1e-15)


# --- a model file --------------------------------------------------------------------------

def test_model_file_factor_set_matches_closed_form_file_and_api(capsys, tmp_path):
    path = write_model(tmp_path)  # friction = 0.4 in the file
    rc, out, err = _run(capsys, ["critical-speed", "--model", path, "--set", "friction=0.5",
                                 "--json"])
    assert rc == 0, err
    got = json.loads(out)["crossings"]
    ref = closed_form(0.5)
    assert [c["direction"] for c in got] == ["destabilising"] * len(ref)
    # achieved 1.8e-15 (speeds), 1e-16 (frequencies)
    assert np.array([(c["speed"], c["frequency_hz"]) for c in got]) == pytest.approx(
        np.array(sorted(ref.values())), rel=1e-13)
    # the same family edited in its file, and through the API
    edited = tmp_path / "edited.toml"
    edited.write_text(path.read_text().replace("friction = 0.4", "friction = 0.5"))
    rc, out_file, _ = _run(capsys, ["critical-speed", "--model", edited, "--json"])
    assert rc == 0
    assert json.loads(out_file)["crossings"] == got
    api = brakectl.critical_speeds(brakectl.load_model(path).with_value("friction", 0.5))
    assert [c.speed for c in api.crossings] == [c["speed"] for c in got]


def test_model_file_poles_with_two_factors_match_the_api(capsys, tmp_path):
    path = write_model(tmp_path)
    rc, out, err = _run(capsys, ["poles", "--model", path, "--speed", 20, "--json",
                                 "--set", "friction=0.3", "--set", "damping=2"])
    assert rc == 0, err
    fam = brakectl.load_model(path).with_value("friction", 0.3).with_value("damping", 2.0)
    M, C, K = fam.matrices(20.0)  # the quadratic pencil, solved as a linearisation
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    ref = np.linalg.eigvals(A)
    assert np.sort_complex(_poles(out)) == pytest.approx(np.sort_complex(ref), rel=1e-12)


# --- a closed loop -------------------------------------------------------------------------

def test_loop_gain_set_is_the_brake_with_more_tilt_damping(capsys, spec, write_toml):
    path = write_toml(STATIC, "k.toml")
    rc, out, err = _run(capsys, ["poles", "--speed", 50, "--controller", path, "--json",
                                 "--set", "gain=1.5", "--set", "mu=0.4"])
    assert rc == 0, err
    # u = -gain D q' with D = 2 I: tilt damping d_t + 3
    ref = spec.roots(dict(spec.TABLE1, mu=0.4, d_t=spec.TABLE1["d_t"] + 3.0), 50)
    spec.assert_same_poles(_poles(out), ref, rtol=1e-11)  # achieved 6.5e-12


def test_actuator_lag_set_matches_the_api(capsys, paper, write_toml):
    path = write_toml(STATIC, "k.toml")
    rc, out, err = _run(capsys, ["poles", "--speed", 50, "--controller", path, "--json",
                                 "--set", "actuator_lag=1e-3"])
    assert rc == 0, err
    loop = brakectl.closed_loop(paper, brakectl.load_controller(path), actuator_lag=1e-3)
    got = _poles(out)
    assert got.size == 6  # the two actuator states are there
    ref = np.linalg.eigvals(loop.state_matrix(50.0))
    assert np.sort_complex(got) == pytest.approx(np.sort_complex(ref), rel=1e-12)


# --- the coupled model ---------------------------------------------------------------------

def test_modes_with_gear_values_set_together(capsys, paper):
    """``k_min`` and ``k_max`` raised together (one alone would break k_min <= k_max)."""
    rc, out, err = _run(capsys, ["modes", "--speed", 10, "--json", "--set", "k_min=3e8",
                                 "--set", "k_max=4e8"])
    assert rc == 0, err
    got = json.loads(out)
    eps = paper.gear.epsilon
    assert got["k"] == pytest.approx((eps - 1) * 4e8 + (2 - eps) * 3e8, rel=1e-15)
    params = dataclasses.replace(paper, gear=dataclasses.replace(paper.gear, k_min=3e8,
                                                                 k_max=4e8))
    assert got == json.loads(json.dumps(brakectl.modal_table(params, 10.0).to_dict()))


# --- the report and the study --------------------------------------------------------------

def test_report_marks_set_values_set_by_the_user(capsys, monkeypatch, tmp_path):
    import brakectl.report.build as build
    from brakectl.report.build import ReportSettings
    from brakectl.report.inputs import ReportInputs
    from brakectl.report.sections import brake, family

    seen = {}

    def fake(params, out, **kw):  # the CLI's call, without computing the whole report
        seen.update(kw, params=params)
        return out

    monkeypatch.setattr(build, "build_report", fake)
    rc, _, err = _run(capsys, ["report", "--out", tmp_path / "r", "--set", "mu=0.3",
                               "--set", "k=7e6"])
    assert rc == 0, err
    assert seen["params"] == brakectl.preset("paper").with_value("k", 7e6)
    assert seen["source"] == "preset paper, with --set mu=0.3 k=7e6"
    inputs = ReportInputs(seen["params"], ReportSettings.quick(), seen["set_by_user"])
    rows = brake.section_parameters(inputs).blocks[1].rows
    origin = {r[0]: r[4] for r in rows}
    # mu = 0.3 is the paper's value, but the user set it: so the report says
    assert origin["brake.mu"] == origin["brake.k"] == "set by the user"
    assert origin["brake.d"] == "paper"

    path = write_model(tmp_path)
    rc, _, err = _run(capsys, ["report", "--out", tmp_path / "r", "--model", path,
                               "--set", "friction=0.5"])
    assert rc == 0, err
    assert seen["params"].value("friction") == 0.5
    inputs = ReportInputs(seen["params"], ReportSettings.quick(), seen["set_by_user"])
    table = family.section_parameters(inputs).blocks[2]
    assert {r[0]: (r[1], r[3]) for r in table.rows} == {
        "friction": ("0.5", "set by the user"), "damping": ("1", "model file")}


def test_study_gets_the_set_parameters(capsys, monkeypatch, tmp_path, write_toml):
    import brakectl.studies.study as study_module

    seen = {}

    def fake(model, *args, **kw):
        seen["model"] = model
        raise KeyboardInterrupt  # stop before any work

    monkeypatch.setattr(study_module, "study", fake)
    path = write_toml("[brake]\nd = 9.0\n")
    rc, _, _ = _run(capsys, ["study", "--params", path, "--scatter", path, "--out",
                             tmp_path / "s.nc", "--set", "mu=0.35"])
    assert rc == 130
    assert seen["model"] == brakectl.load_params(path).with_value("mu", 0.35)


# --- bad input -----------------------------------------------------------------------------

BAD = [
    (["poles", "--speed", 10, "--set", "fricton=0.4"],
     "--set fricton=0.4: unknown parameter 'fricton'; the parameters are: r, h, I_D1"),
    (["poles", "--speed", 10, "--set", "mu"], "not NAME=VALUE"),
    (["poles", "--speed", 10, "--set", "=0.4"], "not NAME=VALUE"),
    (["poles", "--speed", 10, "--set", "mu="], "not NAME=VALUE"),
    (["poles", "--speed", 10, "--set", "mu=abc"], "--set mu=abc: 'abc' is not a number"),
    (["poles", "--speed", 10, "--set", "alpha=30 dog"], "is not an angle"),
    (["poles", "--speed", 10, "--set", "mu=2.5"],
     "--set mu=2.5: brake.mu = 2.5 is out of range; friction coefficient must be in [0, 2]"),
    (["poles", "--speed", 10, "--set", "k=-1"], "--set k=-1: brake.k = -1.0 is out of range"),
    (["poles", "--speed", 10, "--set", "mu=nan"], "is not finite"),
    (["modes", "--speed", 10, "--set", "k_min=3e8"], "exceeds gear.k_max"),
    (["poles", "--speed", 10, "--set", "mu=0.3", "--set", "mu=0.4"],
     "--set mu given twice (mu=0.3 and mu=0.4)"),
    (["boundary", "--vary", "mu=0.1:0.5:3", "--set", "mu=0.3"],
     "--set mu=0.3: mu is also varied by this command"),
    (["poles", "--speed", 10, "--alpha", "30deg", "--set", "alpha=45deg"],
     "--set alpha=45deg and --alpha both set alpha"),
    (["boundary", "--vary", "k=1e6:1e7:2", "--alpha", "30deg", "--set", "alpha=45deg"],
     "--set alpha=45deg and --alpha both set alpha"),
    (["poles", "--speed", 10, "--preset", "two_contact", "--set", "alpha=1"],
     "the two_contact model has no phase angle"),
    (["critical-speed", "--set", "T_m=5"],
     "T_m is a [load] parameter of the coupled brake-gear model"),
    (["poles", "--speed", 10, "--set", "gain=2"], "gain is a value of a closed loop"),
    (["poles", "--speed", 10, "--model", "disk_brake100", "--set", "mu=0.4"],
     "unknown factor 'mu' of model 'disk_brake100'; its named factors are: friction"),
    (["poles", "--speed", 10, "--model", "disk_brake100", "--set", "friction=inf"],
     "--set friction=inf: factor 'friction' must be finite"),
    (["poles", "--speed", 10, "--model", "disk_brake100", "--set", "friction=x"],
     "--set friction=x: 'x' is not a number (dimensionless)"),
]


@pytest.mark.parametrize(("argv", "message"), BAD)
def test_bad_set_is_one_line_and_status_2(capsys, argv, message):
    rc, out, err = _run(capsys, argv)
    assert rc == 2
    assert out == ""
    assert err.count("\n") == 1 and err.startswith("brakectl: error: ")
    assert message in err


@pytest.mark.parametrize("value", ["0", "-1e-3"])
def test_bad_actuator_lag(capsys, write_toml, value):
    path = write_toml(STATIC, "k.toml")
    rc, out, err = _run(capsys, ["poles", "--speed", 10, "--controller", path,
                                 "--set", f"actuator_lag={value}"])
    assert (rc, out) == (2, "")
    assert err.count("\n") == 1 and "actuator_lag" in err and "must be > 0" in err


def test_help_says_how(capsys):
    for command in ("poles", "critical-speed", "boundary", "sensitivity", "worst-case",
                    "optimize", "modes", "simulate", "floquet", "report", "study"):
        with pytest.raises(SystemExit):
            main([command, "--help"])
        out = capsys.readouterr().out
        assert "--set NAME=VALUE" in out and "mu=0.4" in " ".join(out.split()), command
