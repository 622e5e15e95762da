"""One convention for every result object, and the rough edges a new user meets (issue 8).

References: sequence contents against the result's own tuple fields only where the claim is
"behaves as that tuple" (the crossing speeds themselves are checked against the spec's
quartic in ``test_critical_speed.py``); the JSON and CSV forms against the attributes they
serialise; the linearised coupled ``StateSpace`` against python-control's own numerical
``linearize`` of the nonlinear interconnection; the boundary's refusals and the undamped
model against closed-form facts (the brake's matrices do not contain ``T_m``; with
``C = speed G`` the characteristic polynomial is even in lambda).
"""

from __future__ import annotations

import collections.abc
import csv
import json
import math
import subprocess
import sys
import warnings

import numpy as np
import pytest

import brakectl
from brakectl.cli import main

RANGE = (0.01, 1e4)


def _run(capsys, argv):
    rc = main(argv)
    out, err = capsys.readouterr()
    return rc, out, err


def _one_line(err: str) -> None:
    assert err.count("\n") == 1 and "Traceback" not in err, err


@pytest.fixture(scope="module")
def results():
    """One of each result object of the paper preset (small grids)."""
    p = brakectl.preset("paper")
    return {
        "critical": brakectl.critical_speeds(p, (0.01, 1e6)),
        "boundary": brakectl.stability_boundary(p, "k", np.geomspace(1e5, 1e8, 60), RANGE,
                                                progress=False),
        "map": brakectl.stability_map(p, "mu", [0.2, 0.3, 0.4], [4.0, 6.0, 8.0, 10.0],
                                      progress=False),
        "poles": brakectl.pole_map(p, np.linspace(1.0, 20.0, 30)),
        "modes": brakectl.modal_table(p, 4.0),
        "simulation": brakectl.simulate(p, 12.0, 0.002, progress=False),
    }


# -- sequences ---------------------------------------------------------------------------


def test_critical_speeds_is_a_sequence_of_its_crossings(results):
    cs = results["critical"]
    assert len(cs) == len(cs.crossings) == 2  # up to 1e6 rad/s: 6.658 and a re-stabilising one
    assert cs[0] is cs.crossings[0] and cs[-1] is cs.crossings[-1]
    assert list(cs) == list(cs.crossings) and cs[:1] == cs.crossings[:1]
    assert [c.direction for c in cs][:2] == ["destabilising", "stabilising"]
    with pytest.raises(IndexError):
        cs[len(cs)]
    none = brakectl.critical_speeds(brakectl.preset("paper"), (0.01, 1.0))
    assert len(none) == 0 and not none and list(none) == []


def test_boundary_is_a_sequence_of_its_points(results):
    b = results["boundary"]
    assert len(b) == len(b.values) == 60
    assert b[3] is b.results[3] and isinstance(b[3], brakectl.CriticalSpeeds)
    assert [cs.critical_speed for cs in b] == b.critical_speed
    assert b[3].model == brakectl.preset("paper").with_value("k", b.values[3])


def test_modal_table_is_a_sequence_of_modes(results):
    t = results["modes"]
    assert len(t) == len(t.frequency_hz) == 8
    first = t[0]
    assert (first.frequency_hz, first.dominant_dof) == (t.frequency_hz[0], t.dominant_dof[0])
    assert [m.frequency_hz for m in t] == t.frequency_hz.tolist()
    assert np.array_equal(t[-1].energy_share, t.energy_share[-1])


@pytest.mark.parametrize("name", ["map", "poles", "simulation"])
def test_grid_results_are_not_sequences(results, name):
    # arrays over speeds/values/time: indexing them would be ambiguous, so they do not pretend
    with pytest.raises(TypeError):
        len(results[name])


# -- .model, reprs, to_dict, to_csv ------------------------------------------------------------


@pytest.mark.parametrize("name", ["critical", "boundary", "map", "poles", "modes", "simulation"])
def test_every_result_names_its_model(results, name):
    model = results[name].model
    assert isinstance(model, brakectl.Params)
    assert not hasattr(results[name], "params") and not hasattr(results[name], "family")


@pytest.mark.parametrize("name", ["critical", "boundary", "map", "poles", "modes", "simulation"])
def test_reprs_are_short_and_name_the_model(results, name):
    text = repr(results[name])
    # the 60-point boundary's repr used to be 40,000 characters (it embedded the family)
    assert len(text) < 250 and "\n" not in text, text
    assert "array(" not in text and "Params(four_contact)" in text


@pytest.mark.parametrize("name", ["critical", "boundary", "map", "poles", "modes", "simulation"])
def test_to_dict_is_json_ready(results, name):
    obj = json.loads(json.dumps(results[name].to_dict(), allow_nan=False))
    assert isinstance(obj, dict) and obj


def test_to_dict_holds_the_attributes(results):
    pm, sm, res = results["poles"], results["map"], results["simulation"]
    d = pm.to_dict()
    assert np.array([[complex(z["re"], z["im"]) for z in row] for row in d["poles"]]).tolist() \
        == pm.poles.tolist() and d["speeds"] == pm.speeds.tolist()
    d = sm.to_dict()
    assert d["growth_rate"] == sm.growth_rate.tolist() and d["values"] == [0.2, 0.3, 0.4]
    d = res.to_dict()
    assert d["states"]["q1"] == res.state("q1").tolist() and d["time"] == res.time.tolist()


@pytest.mark.parametrize("name", ["critical", "boundary", "map", "poles", "modes", "simulation"])
def test_to_csv_writes_and_returns_none(results, name, tmp_path):
    path = tmp_path / f"{name}.csv"
    r = results[name]
    assert r.to_csv(path) is None
    rows = list(csv.reader(path.read_text().splitlines()))
    assert len(rows) >= 2 and all(len(row) == len(rows[0]) for row in rows)
    col = {h: [row[i] for row in rows[1:]] for i, h in enumerate(rows[0])}

    def num(h):
        return np.array([float(x) if x else np.nan for x in col[h]])

    # the rows hold the result's own numbers (every digit: repr), in its order
    if name == "critical":
        assert num("speed_rad_s").tolist() == [c.speed for c in r]
        assert col["direction"] == [c.direction for c in r]
    elif name == "boundary":
        speeds = [c.speed for point in r for c in point.crossings]
        assert num("speed_rad_s")[~np.isnan(num("speed_rad_s"))].tolist() == speeds
    elif name == "map":  # one row per (value, speed), values outer
        assert num("growth_rate_1_s").tolist() == r.growth_rate.ravel().tolist()
        assert num("mu").tolist() == np.repeat(r.values, r.speeds.size).tolist()
    elif name == "poles":  # one row per (speed, branch)
        got = num("re_1_s") + 1j * num("im_rad_s")
        assert got.tolist() == r.poles.ravel().tolist()
    elif name == "modes":
        freq = [m.frequency_hz for m in r]  # every digit (repr), as every other result
        assert num("frequency_hz").tolist() == freq
    else:  # simulation: time_s, then the 16 states in state_labels order, with their units
        assert [h.rsplit("_", 1)[0] for h in rows[0][1:9]] == list(r.state_labels[:8])
        assert rows[0][6] == "q1_rad" and rows[0][9] == "y1_dot_m_s"
        assert num("time_s").tolist() == r.time.tolist()
        assert num("q1_rad").tolist() == r.state("q1").tolist()


def test_spectrum_and_mesh_stiffness_follow_the_convention(results, tmp_path):
    sp = results["simulation"].spectrum("q1")
    assert len(repr(sp)) < 120 and "array(" not in repr(sp)
    assert sp.to_dict()["amplitude"] == sp.amplitude.tolist()
    assert sp.to_csv(tmp_path / "s.csv") is None
    rows = list(csv.reader((tmp_path / "s.csv").read_text().splitlines()))
    assert rows[0] == ["frequency_hz", "amplitude_rad"] and len(rows) == sp.amplitude.size + 1
    ms = brakectl.mesh_stiffness(brakectl.preset("paper"), 12.0)
    # spec section 3: k_mean = (epsilon - 1) k_max + (2 - epsilon) k_min = 1.6e8 N/m
    assert json.loads(json.dumps(ms.to_dict()))["k_mean"] == pytest.approx(1.6e8, rel=1e-15)


def test_no_public_name_is_shadowed_by_a_module():
    import types

    # brakectl.simulate was once both a function and a module; every public name is an object
    for name in brakectl.__all__:
        assert not isinstance(getattr(brakectl, name), types.ModuleType), name


def test_critical_speeds_csv_values(results, tmp_path):
    cs = results["critical"]
    cs.to_csv(tmp_path / "c.csv")
    rows = list(csv.reader((tmp_path / "c.csv").read_text().splitlines()))
    assert rows[0] == ["speed_rad_s", "direction", "frequency_hz", "growth_slope_1_s_per_rad_s"]
    assert [float(r[0]) for r in rows[1:]] == [c.speed for c in cs]  # repr: exact


def test_pole_map_growth_rate_has_the_shape_of_frequency(results):
    pm = results["poles"]
    assert pm.growth_rate.shape == pm.frequency_hz.shape == pm.poles.shape == (30, 4)
    # the least stable mode per speed against an independent eigenvalue call per speed
    # (numpy on the state matrix typed from brakectl_matrices' M, C, K)
    for s, g in zip(pm.speeds, pm.growth_rate.max(axis=1), strict=True):
        M, C, K = brakectl.brake_matrices(pm.model, s)
        Minv = np.linalg.inv(M)
        A = np.block([[np.zeros((2, 2)), np.eye(2)], [-Minv @ K, -Minv @ C]])
        ref = np.linalg.eigvals(A).real.max()
        assert g == pytest.approx(ref, abs=1e-9 * np.abs(np.linalg.eigvals(A)).max())


# -- SimulationResult with python-control's names ------------------------------------------


def test_simulation_result_has_time_response_names(results):
    import control as ct

    res = results["simulation"]
    # python-control's TimeResponseData: time (ntimes,), states (nstates, ntimes),
    # outputs (noutputs, ntimes), state/output labels
    ref = ct.input_output_response(ct.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]), res.time)
    assert ref.states.shape == (1, res.time.size) and ref.outputs.shape == (res.time.size,)
    assert res.states.shape == (16, res.time.size)
    assert res.outputs.shape == (5, res.time.size)
    assert len(res.state_labels) == 16 and res.state_labels[5] == "q1"
    assert res.output_labels == ("motor_speed", "pinion_speed", "wheel_speed", "disc_speed",
                                 "mesh_force")


def test_to_pandas(results):
    res = results["simulation"]
    df = res.to_pandas()
    assert list(df.columns) == ["time", *res.state_labels, *res.output_labels]
    assert np.array_equal(df["time"].to_numpy(), res.time)
    assert np.array_equal(df["q1_dot"].to_numpy(), res.states[13])
    assert np.array_equal(df["disc_speed"].to_numpy(), 12.0 + res.states[15])


# -- argument order and progress switches --------------------------------------------------


def test_stability_map_argument_order():
    p = brakectl.preset("paper")
    sm = brakectl.stability_map(p, "mu", [0.2, 0.3], [5.0, 8.0], progress=False)
    assert sm.growth_rate.shape == (2, 2)  # (values, speeds)
    with pytest.raises(ValueError, match=r"stability_map\(model, name, values, speeds\)"):
        brakectl.stability_map(p, [5.0, 8.0], "mu", [0.2, 0.3])


@pytest.mark.parametrize("show", [None, True, False])
def test_progress_switch(show, capsys):
    from brakectl.progress import progress

    bar = progress(range(3), show=show)
    # None: a bar only on a terminal (pytest's stderr is not one); True: always
    assert bar.disable is (show is not True)
    assert list(bar) == [0, 1, 2]


# -- the linearised coupled model as python-control sees it -----------------------------------


def test_coupled_state_space_is_the_linearisation():
    import control as ct

    from brakectl.models.coupled_system import state_order

    p, speed = brakectl.preset("paper"), 12.0
    k = brakectl.mesh_stiffness(p, speed).k_mean
    lin = brakectl.coupled_state_space(p, speed)
    assert isinstance(lin, ct.StateSpace) and lin.state_labels[13] == "q1_dot"
    # reference: python-control's numerical linearisation of the nonlinear interconnection
    # about the static equilibrium (finite differences; achieved 4e-15 of max |A|, and 1e-9
    # of max |B| for the input columns)
    nl = brakectl.coupled_system(p, speed, k=k)
    order = state_order(nl)
    x0 = np.zeros(16)
    x0[order] = np.concatenate([brakectl.static_equilibrium(p), np.zeros(8)])
    g = p.gear
    ref = nl.linearize(x0, [p.load.T_m, p.load.T_m * g.R_r / g.R_p])
    A = ref.A[np.ix_(order, order)]
    assert np.abs(lin.A - A).max() <= 1e-12 * np.abs(A).max()
    assert np.abs(lin.B - ref.B[order]).max() <= 5e-9 * np.abs(ref.B).max()  # achieved 1e-9
    # and control.poles works on it: squeal at 12 rad/s, above the critical speed 6.658
    assert max(ct.poles(lin).real) > 0


# -- rough edges on the command line -----------------------------------------------------------


def test_closed_pipe_exits_quietly():
    code = "import sys; from brakectl.cli import main; sys.exit(main(sys.argv[1:]))"
    proc = subprocess.Popen([sys.executable, "-c", code, "boundary", "--vary", "k=1e5:1e8:20",
                             "--json"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()  # the reader is gone before anything is written (as `| head -c0`)
    with proc.stderr:
        err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 141
    assert err == ""


@pytest.mark.parametrize("argv", [
    ["poles", "--speed", "1e300"], ["poles", "--speed", "1e-300"], ["modes", "--speed", "1e300"],
    ["critical-speed", "--range", "1e-300:1e300"], ["critical-speed", "--range", "1:1e7"],
    ["boundary", "--vary", "k=1e5:1e8:3", "--range", "1e-300:10"],
], ids=["poles-1e300", "poles-1e-300", "modes-1e300", "range-1e-300:1e300", "range-1:1e7",
        "boundary-range"])
def test_extreme_speeds_are_one_line(capsys, argv):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy overflow warnings on the way either
        rc, out, err = _run(capsys, argv)
    assert rc == 2 and out == ""
    _one_line(err)
    assert "outside 1e-06..1e+06 rad/s" in err


@pytest.mark.parametrize("call", [
    lambda p: brakectl.pole_map(p, [1.0, 1e300]),
    lambda p: brakectl.pole_map(p, [1e-300]),
    lambda p: brakectl.stability_map(p, "mu", [0.2, 0.3], [1.0, 1e7], progress=False),
    lambda p: brakectl.modal_table(p, 1e300),
    lambda p: brakectl.stability_boundary(p, "k", [1e6], (1e-9, 10.0), progress=False),
], ids=["pole_map-1e300", "pole_map-1e-300", "stability_map-1e7", "modal_table-1e300",
        "boundary-1e-9"])
def test_extreme_speeds_in_the_api(call):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ValueError, match=r"outside 1e-06\.\.1e\+06 rad/s") as info:
            call(brakectl.preset("paper"))
    assert "\n" not in str(info.value)


def test_widest_accepted_range_is_answered():
    # the edges of the accepted range still give the certified answer: 6.658 rad/s, the
    # value the project's model spec states for the paper preset (not a number of the paper)
    cs = brakectl.critical_speeds(brakectl.preset("paper"), (1e-6, 1e6))
    assert f"{cs.critical_speed:.4g}" == "6.658"
    with pytest.raises(ValueError, match="outside"):
        brakectl.critical_speeds(brakectl.preset("paper"), (1e-300, 1e300))


UNDAMPED = {"d": 0.0, "d_t": 0.0, "mu": 0.0}
"""No dissipation at all: C(s) = s G, skew, so det(lambda^2 M + lambda s G + K) is even in
lambda and the poles are symmetric about the imaginary axis (at best marginally stable)."""


@pytest.mark.parametrize("model", ["four_contact", "two_contact"])
def test_undamped_model_is_refused(model):
    p = brakectl.Params(model=model, brake=brakectl.BrakeParams(**UNDAMPED))
    fam = brakectl.brake_family(p)
    for method in ("hurwitz", "scan"):  # was a ValueError in jargon / LinAlgError
        with pytest.raises(brakectl.CertificationError, match="no damping"):
            brakectl.critical_speeds(p, RANGE, method=method)
    with pytest.raises(brakectl.CertificationError, match="at k = 1e"):
        brakectl.stability_boundary(p, "k", [1e6, 2e6], RANGE, progress=False)
    with pytest.raises(brakectl.CertificationError, match="no damping"):
        brakectl.critical_speeds(fam, RANGE)
    # a boundary through the undamped point names it
    q = brakectl.Params(model=model, brake=brakectl.BrakeParams(d=0.0, d_t=0.0))
    brakectl.critical_speeds(q, RANGE)  # friction damps: fine
    with pytest.raises(brakectl.CertificationError, match="at mu = 0"):
        brakectl.stability_boundary(q, "mu", [0.0, 0.3], RANGE, progress=False)


def test_undamped_model_on_the_command_line(capsys, write_toml):
    path = write_toml('model = "two_contact"\n[brake]\nd = 0.0\nd_t = 0.0\nmu = 0.0\n')
    rc, out, err = _run(capsys, ["critical-speed", "--params", str(path)])
    assert rc == 1 and out == "" and "no damping" in err
    _one_line(err)


@pytest.mark.parametrize(("argv", "words"), [
    (["boundary", "--vary", "T_m=1:10:3"], "T_m is a [load] parameter"),
    (["boundary", "--vary", "Z_p=10:30:3"], "Z_p is a [gear] parameter"),
    (["boundary", "--vary", "q1=1e-6:1e-4:3"], "q1 is a [initial] parameter"),
    (["boundary", "--vary", "C_y1=0:10:3"], "C_y1 is a [gear] parameter"),
    (["boundary", "--vary", "alpha=0:1:3", "--preset", "two_contact"], "alpha is unused"),
    (["boundary", "--vary", "k=1e5:1e8:3", "--preset", "two_contact", "--alpha", "30deg"],
     "--alpha: the two_contact model has no phase angle"),
    (["poles", "--speed", "5", "--preset", "two_contact", "--alpha", "30deg"],
     "--alpha: the two_contact model"),
    (["critical-speed", "--preset", "two_contact", "--alpha", "45deg"],
     "--alpha: the two_contact model"),
], ids=["T_m", "Z_p", "q1", "C_y1", "alpha-two-contact", "boundary-alpha-two-contact",
        "poles-alpha-two-contact", "critical-alpha-two-contact"])
def test_parameters_that_change_nothing_are_refused(capsys, argv, words):
    rc, out, err = _run(capsys, argv)
    assert rc == 2 and out == ""
    _one_line(err)
    assert words in err


def test_refused_parameters_cannot_change_the_brake():
    # the reason given is true: the brake's matrices do not depend on them
    p = brakectl.preset("paper")
    ref = brakectl.brake_family(p)
    for name, value in (("T_m", 5.0), ("Z_p", 31.0), ("q1", 3e-4), ("C_y1", 10.0)):
        fam = brakectl.brake_family(p.with_value(name, value))
        assert all(np.array_equal(getattr(fam, m), getattr(ref, m))
                   for m in ("M", "C0", "C1", "G", "K0", "K2")), name
        with pytest.raises(ValueError, match=f"{name} is a"):
            brakectl.stability_map(p, name, [1.0, 2.0], [1.0, 2.0], progress=False)
    two = brakectl.preset("two_contact")
    assert np.array_equal(brakectl.brake_family(two.with_value("alpha", 1.0)).K0,
                          brakectl.brake_family(two).K0)


# -- the report folder ---------------------------------------------------------------------------


def test_build_report_refuses_a_missing_parent(tmp_path):
    target = tmp_path / "missing" / "report"
    with pytest.raises(ValueError, match="does not exist") as info:
        brakectl.build_report(brakectl.preset("paper"), target)
    assert "\n" not in str(info.value)
    assert not (tmp_path / "missing").exists()


def test_cli_report_refuses_a_missing_parent(capsys, tmp_path):
    rc, out, err = _run(capsys, ["report", "--out", str(tmp_path / "a" / "b"), "--quick"])
    assert rc == 2 and "does not exist" in err
    _one_line(err)
    assert not (tmp_path / "a").exists()


def test_report_parameter_table_says_derived_or_set():
    from brakectl.report.build import ReportSettings
    from brakectl.report.inputs import ReportInputs
    from brakectl.report.sections.brake import section_parameters

    p = brakectl.preset("paper").with_value("C_y2", 1200.0).with_value("k_y1", 4e8)
    table = next(b for b in section_parameters(ReportInputs(p, ReportSettings.quick())).blocks
                 if hasattr(b, "rows"))
    rows = {r[0]: r for r in table.rows}
    assert rows["gear.C_y2"][1] == "1200" and rows["gear.C_y2"][4] == "set by the user"
    # k_y1 = 4e8: C_y1 = 2 * 0.05 * sqrt(4e8 * 1.8) (spec section 3's formula)
    assert float(rows["gear.C_y1"][1]) == pytest.approx(2 * 0.05 * math.sqrt(4e8 * 1.8),
                                                        rel=1e-5)
    assert "derived from the damping ratio zeta_y1 = 0.05" in rows["gear.C_y1"][4]
    assert "zeta_m" in rows["gear.c_m"][4]


def test_repr_names_a_named_family():
    """A result's repr names the family as its model file does (``name = "disk_brake100"`` in
    brakectl/data/disk_brake100/disk_brake100.toml), and stays short."""
    fam = brakectl.load_model("disk_brake100")
    text = repr(brakectl.pole_map(fam, [7.0, 8.0]))
    assert "model=SpeedFamily('disk_brake100', n=100)" in text and len(text) < 200
    anonymous = brakectl.SpeedFamily.from_terms({"M": np.eye(2), "C0": np.eye(2),
                                                  "K0": np.eye(2)})
    assert "model=SpeedFamily(n=2)" in repr(brakectl.pole_map(anonymous, [1.0]))


# From the outside review of issue 8 (formerly tests/test_review_issue8.py): every public function
# of one disc speed refuses a speed outside 1e-6..1e6 rad/s in one line (README "Results": the
# documented limits), as pole_map and the CLI already did, instead of numpy overflow warnings and
# a matrix of NaN or inf.
SINGLE_SPEED = {
    "brake_matrices": lambda p, s: brakectl.brake_matrices(p, s),
    "brake_system": lambda p, s: brakectl.brake_system(p, s),
    "modes": lambda p, s: brakectl.modes(p, s),
    "contact_loop": lambda p, s: brakectl.contact_loop(p, s, "k"),
    "contact_locus": lambda p, s: brakectl.contact_locus(p, s, "k", [1e6, 2e6]),
    "mesh_stiffness": lambda p, s: brakectl.mesh_stiffness(p, s),
    "linear_matrices": lambda p, s: brakectl.linear_matrices(p, s),
    "coupled_system": lambda p, s: brakectl.coupled_system(p, s),
    "coupled_state_space": lambda p, s: brakectl.coupled_state_space(p, s),
    "simulate": lambda p, s: brakectl.simulate(p, s, 1e-3),
}


@pytest.mark.parametrize("speed", [1e300, 1e7, 1e-7, 1e-300])
@pytest.mark.parametrize("name", sorted(SINGLE_SPEED))
def test_single_speed_functions_refuse_speeds_outside_the_limits(name, speed):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy overflow warning on the way
        with pytest.raises(ValueError, match=r"outside 1e-06\.\.1e\+06 rad/s") as info:
            SINGLE_SPEED[name](brakectl.preset("paper"), speed)
    assert "\n" not in str(info.value)


# From the outside review of issue 8 (formerly tests/test_review_issue8.py): the modes results are
# sequences with one-line reprs that name the model and print no arrays (the result convention of
# README "Results").
def test_modes_is_a_sequence_with_a_one_line_repr():
    p = brakectl.preset("paper")
    m = brakectl.modes(p, 8.0)
    assert isinstance(m, collections.abc.Sequence)
    assert len(m) == 2 and list(m) == list(m.modes) and m[-1] is m.modes[-1]
    assert m[:1] == m.modes[:1]
    # at 8 rad/s, above the critical speed 6.658 rad/s (test_critical_speed), one mode grows
    assert repr(m) == "Modes(2 modes at speed 8 rad/s, 1 unstable, model=Params(four_contact))"


def test_modal_table_rows_print_no_arrays():
    row = brakectl.modal_table(brakectl.preset("paper"), 12.0)[1]
    text = repr(row)
    assert "array" not in text and "\n" not in text and len(text) < 120
    assert text.startswith("ModalTableRow(frequency_hz=") and repr(row.dominant_dof) in text
