"""State space of any model, model files' ``[io]`` table, and the linear commands on a model file.

References (each built in this file from the matrices the model file was written from, with
numpy and python-control only, never through brakectl):

* ``state_space`` of a model file against ``control.ss(A, B, C, 0)`` with
  ``A = [[0, I], [-M^-1 K(s), -M^-1 C(s)]]``, ``B = [0; M^-1 b]`` and the sensor rows;
* poles against ``numpy.linalg.eigvals`` of that ``A``;
* closed loops (API and ``--controller`` with ``--model``) against ``control.feedback`` of the
  hand-built plant and controller;
* ``smallest_velocity_gain`` of the paper brake written as a model file against the
  eigenvalues of the hand-built loop ``A(s) - t B C_v`` on a speed grid (stable just above
  ``t``, unstable just below at the reported speed);
* ``time_response`` and ``simulate --model`` against ``scipy.linalg.expm``: ``expm(A t) x0``
  at every sample for an initial state, and the augmented exponential
  ``expm([[A, B u], [0, 0]] t)`` for a constant force;
* ``modes --model`` against ``numpy.linalg.eig`` of ``A`` (frequencies, damping ratios, growth
  rates; mode shapes up to a complex factor).
"""

from __future__ import annotations

import csv
import json

import control as ct
import numpy as np
import pytest
import scipy.linalg

import brakectl
from brakectl.cli import main

SPEED = 7.0
MASS = np.diag([1.0, 2.0, 1.5])
STIFF = np.array([[40.0, -10.0, 0.0], [-10.0, 50.0, -12.0], [0.0, -12.0, 30.0]])
FRICTION = np.array([[0.0, 3.0, 0.0], [-3.0, 0.0, 2.0], [0.0, -2.0, 0.0]])  # circulatory
DAMP = 0.02 * STIFF + 0.01 * MASS
GYRO = np.array([[0.0, 0.5, 0.0], [-0.5, 0.0, 0.0], [0.0, 0.0, 0.0]])
B_PAD = np.array([0.0, 1.0, 0.5])
C_RIM = np.array([0.2, 0.0, 1.0])

MODEL = """name = "three"
dofs = ["x1", "x2", "x3"]
[parameters]
friction = 1.0
[matrices]
M = "M.npy"
C0 = "C.npy"
G = "G.npy"
K0 = ["K.npy", { file = "Kf.npy", times = "friction" }]
"""
IO = """[io]
inputs = { F_pad = "B_pad.npy" }
outputs = { v_rim = "C_rim.npy", x_pad = "q:x3" }
"""


def _run(capsys, argv):
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.fixture
def model_file(tmp_path):
    for name, a in (("M", MASS), ("K", STIFF), ("Kf", FRICTION), ("C", DAMP), ("G", GYRO),
                    ("B_pad", B_PAD[:, None]), ("C_rim", C_RIM[None, :])):
        np.save(tmp_path / f"{name}.npy", a)
    path = tmp_path / "m.toml"
    path.write_text(MODEL + IO)
    return path


def hand_built(speed=SPEED, friction=1.0):
    """``(A, B, C)`` of the 3-DOF model from its matrices; C rows: v_rim, x_pad."""
    Minv = np.linalg.inv(MASS)
    K = STIFF + friction * FRICTION
    C = DAMP + speed * GYRO
    A = np.block([[np.zeros((3, 3)), np.eye(3)], [-Minv @ K, -Minv @ C]])
    B = np.concatenate([np.zeros(3), Minv @ B_PAD])[:, None]
    Cy = np.array([[0, 0, 0, *C_RIM], [0, 0, 1, 0, 0, 0]], dtype=float)
    return A, B, Cy


def _sorted(z):
    return np.array(sorted(np.asarray(z), key=lambda x: (round(x.imag, 6), x.real)))


# -- state_space ------------------------------------------------------------------------------


def test_state_space_of_a_model_file_is_the_hand_built_state_space(model_file):
    fam = brakectl.load_model(model_file)
    sys = brakectl.state_space(fam, SPEED)
    A, B, Cy = hand_built()
    ref = ct.ss(A, B, Cy, 0)
    for got, want in ((sys.A, ref.A), (sys.B, ref.B), (sys.C, ref.C), (sys.D, ref.D)):
        np.testing.assert_allclose(got, want, rtol=1e-14, atol=1e-14)
    assert sys.state_labels == ["x1", "x2", "x3", "x1_dot", "x2_dot", "x3_dot"]
    assert sys.input_labels == ["F_pad"] and sys.output_labels == ["v_rim", "x_pad"]
    # a chosen order of signals, a state as output, and a changed named factor
    sub = brakectl.state_space(fam.with_value("friction", 2.0), SPEED,
                               outputs=["x3_dot", "v_rim"])
    A2, _, Cy2 = hand_built(friction=2.0)
    np.testing.assert_allclose(sub.A, A2, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(sub.C, np.vstack([np.eye(6)[5], Cy2[0]]), atol=0)
    assert sub.output_labels == ["x3_dot", "v_rim"]


def test_poles_of_state_space_are_the_eigenvalues_of_the_hand_built_matrix(model_file):
    fam = brakectl.load_model(model_file)
    for speed in (0.5, SPEED, 300.0):
        A, _, _ = hand_built(speed)
        want = _sorted(np.linalg.eigvals(A))
        got = _sorted(ct.poles(brakectl.state_space(fam, speed)))
        np.testing.assert_allclose(got, want, rtol=1e-12)


def test_state_space_of_the_paper_brake_and_of_a_closed_loop_are_labelled():
    p = brakectl.preset("paper")
    sys = brakectl.state_space(p, 10.0, outputs=["q1", "q2"])
    ref = brakectl.brake_system(p, 10.0)  # the same brake, its own B and C (M^-1, tilts)
    for got, want in ((sys.A, ref.A), (sys.B, ref.B), (sys.C, ref.C)):
        np.testing.assert_allclose(got, want, rtol=1e-14)
    loop = brakectl.closed_loop(p, np.eye(2), sensors=("q1_dot", "q2_dot"), actuator_lag=1e-3)
    cl = brakectl.state_space(loop, 10.0, inputs=["M1_dist"], outputs=["w_rim"])
    assert cl.state_labels == ["q1", "q2", "q1_dot", "q2_dot", "M1_act", "M2_act"]
    np.testing.assert_allclose(cl.A, loop.state_matrix(10.0), rtol=1e-12, atol=1e-9)


def test_state_space_refuses_unknown_signals_and_brake_system_a_family(model_file):
    fam = brakectl.load_model(model_file)
    with pytest.raises(ValueError, match="unknown input 'M1'; the model's inputs are: F_pad"):
        brakectl.state_space(fam, SPEED, inputs=["M1"])
    with pytest.raises(ValueError, match="unknown output 'y'"):
        brakectl.state_space(fam, SPEED, outputs=["y"])
    with pytest.raises(ValueError, match="must be a finite number > 0|speed"):
        brakectl.state_space(fam, 0.0)
    with pytest.raises(ValueError, match="brakectl.state_space"):
        brakectl.brake_system(fam, 10.0)  # was: AttributeError 'SpeedFamily' ... 'brake'


def test_io_is_kept_by_with_value_and_projected_by_project(model_file):
    fam = brakectl.load_model(model_file)
    assert dict(fam.with_value("friction", 0.5).inputs).keys() == {"F_pad"}
    V = np.linalg.qr(np.random.default_rng(0).standard_normal((3, 2)))[0]
    red = fam.project(V)
    np.testing.assert_allclose(red.inputs["F_pad"], V.T @ B_PAD, rtol=1e-14)
    np.testing.assert_allclose(red.outputs["v_rim"], np.concatenate([np.zeros(2), C_RIM @ V]),
                               rtol=1e-14, atol=1e-15)


# -- bad [io] tables ---------------------------------------------------------------------------


@pytest.mark.parametrize(("io", "message"), [
    ('inputs = { F = "missing.npy" }', "no such file"),
    ('inputs = { F = "Kf.npy" }', "shape 3 x 3, expected 3 x 1"),
    ('outputs = { v = "B_pad.npy" }', "shape 3 x 1, expected 1 x 3"),
    ('outputs = { d = "q:x9" }', "unknown DOF 'x9'"),
    ('sensors = { d = "q:x1" }', "unknown key 'sensors' in [io]"),
    ('outputs = { x1 = "q:x1" }', "'x1' is the name of a state"),
    ('inputs = { F = "B_pad.npy" }\noutputs = { F = "v:x1" }', "both as an input and an output"),
    ('inputs = ["B_pad.npy"]', "[io] inputs must be a table"),
    ('outputs = { d = 3 }', "must be \"FILE\", \"q:DOF\" or \"v:DOF\""),
])
def test_a_bad_io_table_is_one_line(model_file, capsys, io, message):
    model_file.write_text(MODEL + "[io]\n" + io + "\n")
    with pytest.raises(ValueError) as info:
        brakectl.load_model(model_file)
    text = str(info.value)
    assert message in text and "\n" not in text and str(model_file) in text, text
    rc, out, err = _run(capsys, ["poles", "--model", model_file, "--speed", 5])
    assert rc == 2 and out == "" and err.count("\n") == 1 and message in err, err


# -- closed loops with a model file -----------------------------------------------------------


def test_closed_loop_of_a_model_file_is_control_feedback_of_the_hand_built_loop(model_file):
    fam = brakectl.load_model(model_file)
    A, B, Cy = hand_built()
    plant = ct.ss(A, B, Cy[:1], 0)  # F_pad -> v_rim
    # static velocity feedback, then a first-order low-pass controller
    static = brakectl.closed_loop(fam, [[5.0]], sensors=["v_rim"])
    assert static.actuators == ("F_pad",)  # the model's own input, by default
    want = _sorted(ct.poles(ct.feedback(plant, ct.ss([], [], [], [[5.0]]))))
    np.testing.assert_allclose(_sorted(static.poles(SPEED)), want, rtol=1e-12)
    w = 30.0
    lowpass = ct.ss([[-w]], [[w]], [[5.0]], [[0.0]], inputs=["v_rim"], outputs=["F_pad"])
    dyn = brakectl.closed_loop(fam, lowpass)
    ref = ct.feedback(plant, ct.ss([[-w]], [[w]], [[5.0]], [[0.0]]))
    np.testing.assert_allclose(_sorted(dyn.poles(SPEED)), _sorted(ct.poles(ref)), rtol=1e-12)
    sys = brakectl.state_space(dyn, SPEED)
    assert sys.state_labels[:6] == ["x1", "x2", "x3", "x1_dot", "x2_dot", "x3_dot"]
    np.testing.assert_allclose(_sorted(ct.poles(sys)), _sorted(ct.poles(ref)), rtol=1e-12)


def test_controller_option_with_a_model_file(model_file, capsys):
    (model_file.parent / "k.toml").write_text(
        'inputs = ["v_rim"]\noutputs = ["F_pad"]\nD = [[5.0]]\n')
    A, B, Cy = hand_built()
    plant = ct.ss(A, B, Cy[:1], 0)
    for gain in (1.0, 2.0):
        rc, out, err = _run(capsys, ["poles", "--model", model_file, "--speed", SPEED,
                                     "--controller", model_file.parent / "k.toml",
                                     "--set", f"gain={gain}", "--json"])
        assert rc == 0, err
        got = _sorted([complex(z["re"], z["im"]) for z in json.loads(out)["poles"]])
        want = _sorted(ct.poles(ct.feedback(plant, ct.ss([], [], [], [[5.0 * gain]]))))
        np.testing.assert_allclose(got, want, rtol=1e-12)
    rc, out, err = _run(capsys, ["critical-speed", "--model", model_file, "--controller",
                                 model_file.parent / "k.toml", "--range", "0.1:100"])
    assert rc == 0 and "stable" in out, err


def _paper_as_model_file(folder):
    """The paper brake's speed family written as a model file with [io] moments and rates."""
    fam = brakectl.brake_family(brakectl.preset("paper"))
    for key in ("M", "C0", "C1", "G", "K0"):
        np.save(folder / f"{key}.npy", np.asarray(getattr(fam, key)))
    np.save(folder / "e1.npy", np.array([[1.0], [0.0]]))
    np.save(folder / "e2.npy", np.array([[0.0], [1.0]]))
    path = folder / "paper.toml"
    path.write_text('dofs = ["q1", "q2"]\n[matrices]\n'
                    + "".join(f'{k} = "{k}.npy"\n' for k in ("M", "C0", "C1", "G", "K0"))
                    + '[io]\ninputs = { M1 = "e1.npy", M2 = "e2.npy" }\n'
                    'outputs = { w1 = "v:q1", w2 = "v:q2" }\n')
    return path, fam


def test_smallest_velocity_gain_of_a_model_file(tmp_path):
    path, fam = _paper_as_model_file(tmp_path)
    model = brakectl.load_model(path)
    res = brakectl.smallest_velocity_gain(model, (0.01, 1000.0))  # w1, w2 onto M1, M2
    assert res.certified and res.active == "fold"
    # the same brake through Params gives the same gain (the two routes agree) ...
    paper = brakectl.smallest_velocity_gain(brakectl.preset("paper"), (0.01, 1000.0))
    assert res.scale == pytest.approx(paper.scale, rel=1e-7)
    # ... and the hand-built loop A(s) - t M^-1 [0; I] [0, I] is stable on a speed grid just
    # above t, unstable just below at the limiting speed
    M = np.asarray(fam.M)

    def loop_poles(t, s):
        C = np.asarray(fam.C0) + np.asarray(fam.C1) / s + s * np.asarray(fam.G) + t * np.eye(2)
        A = np.block([[np.zeros((2, 2)), np.eye(2)],
                      [-np.linalg.solve(M, np.asarray(fam.K0)), -np.linalg.solve(M, C)]])
        return np.linalg.eigvals(A)

    grid = np.geomspace(0.01, 1000.0, 400)
    assert max(loop_poles(res.scale * 1.001, s).real.max() for s in grid) < 0
    assert loop_poles(res.scale * 0.999, res.speed).real.max() > 0


# -- time responses ----------------------------------------------------------------------------


def test_time_response_from_an_initial_state_is_the_matrix_exponential(model_file):
    fam = brakectl.load_model(model_file)
    res = brakectl.time_response(fam, SPEED, 0.5, x0={"x3": 1e-3, "x1_dot": 0.1},
                                 sample_rate=200.0)
    A, _, Cy = hand_built()
    x0 = np.array([0, 0, 1e-3, 0.1, 0, 0])
    want = np.column_stack([scipy.linalg.expm(A * t) @ x0 for t in res.time])
    assert res.time.size == 101 and res.time[-1] == pytest.approx(0.5)
    np.testing.assert_allclose(res.states, want, rtol=0, atol=5e-14 * np.abs(want).max())
    np.testing.assert_allclose(res.outputs, Cy @ want, rtol=0, atol=5e-14 * np.abs(want).max())


def test_time_response_to_a_constant_force_is_the_augmented_exponential(model_file):
    fam = brakectl.load_model(model_file)
    res = brakectl.time_response(fam, SPEED, 0.5, inputs={"F_pad": 2.0}, sample_rate=200.0)
    A, B, _ = hand_built()
    aug = np.zeros((7, 7))
    aug[:6, :6], aug[:6, 6] = A, 2.0 * B[:, 0]
    want = np.column_stack([scipy.linalg.expm(aug * t)[:6, 6] for t in res.time])
    np.testing.assert_allclose(res.states, want, rtol=0, atol=5e-14 * np.abs(want).max())
    assert np.all(res.signal("F_pad") == 2.0)


def test_time_response_refusals(model_file):
    fam = brakectl.load_model(model_file)
    with pytest.raises(ValueError, match="unknown state 'x4'"):
        brakectl.time_response(fam, SPEED, 0.1, x0={"x4": 1.0})
    with pytest.raises(ValueError, match="unknown input 'M1'"):
        brakectl.time_response(fam, SPEED, 0.1, inputs={"M1": 1.0})
    with pytest.raises(ValueError, match="give an initial state"):
        brakectl.time_response(fam, SPEED, 0.1)
    with pytest.raises(ValueError, match="one value per sample"):
        brakectl.time_response(fam, SPEED, 0.1, inputs={"F_pad": lambda t: t[:3]})


def _read_csv(path):
    rows = list(csv.reader(path.read_text(encoding="utf-8").splitlines()))
    text = ("dominant_dof", "dofs")
    return {h: [r[i] for r in rows[1:]] if h in text else
            np.array([float(r[i]) if r[i] else np.nan for r in rows[1:]])
            for i, h in enumerate(rows[0])}, rows[0]


def test_simulate_model_against_the_matrix_exponential(model_file, capsys, tmp_path):
    out = tmp_path / "run.csv"
    rc, _, err = _run(capsys, ["simulate", "--model", model_file, "--speed", SPEED,
                               "--duration", 0.5, "--sample-rate", 200, "--x0", "x3=1e-3",
                               "--input", "F_pad=2", "--out", out])
    assert rc == 0, err
    cols, header = _read_csv(out)
    assert header == ["time_s", "x1", "x2", "x3", "x1_dot", "x2_dot", "x3_dot", "v_rim",
                      "x_pad", "F_pad"]
    A, B, Cy = hand_built()
    aug = np.zeros((7, 7))
    aug[:6, :6], aug[:6, 6] = A, 2.0 * B[:, 0]
    z0 = np.array([0, 0, 1e-3, 0, 0, 0, 1.0])
    want = np.column_stack([(scipy.linalg.expm(aug * t) @ z0)[:6] for t in cols["time_s"]])
    got = np.vstack([cols[h] for h in header[1:7]])
    np.testing.assert_allclose(got, want, rtol=0, atol=5e-14 * np.abs(want).max())
    np.testing.assert_allclose(cols["v_rim"], Cy[0] @ want, rtol=0,
                               atol=5e-14 * np.abs(want).max())


@pytest.mark.parametrize(("extra", "message"), [
    ([], "needs --x0 NAME=VALUE"),
    (["--x0", "x9=1"], "unknown state 'x9'"),
    (["--x0", "x1=1", "--max-step", "1e-4"], "--max-step is for the coupled"),
    (["--input", "F_pad=sine:1"], "a signal is VALUE"),
])
def test_simulate_model_refusals(model_file, capsys, tmp_path, extra, message):
    rc, out, err = _run(capsys, ["simulate", "--model", model_file, "--speed", SPEED,
                                 "--duration", 0.1, "--out", tmp_path / "r.csv", *extra])
    assert rc == 2 and err.count("\n") == 1 and message in err, err
    assert not (tmp_path / "r.csv").exists()


def test_simulate_model_sine_input_is_the_signal_asked_for(model_file, capsys, tmp_path):
    out = tmp_path / "sine.csv"
    rc, _, err = _run(capsys, ["simulate", "--model", model_file, "--speed", SPEED,
                               "--duration", 0.05, "--sample-rate", 2000,
                               "--input", "F_pad=sine:3:40", "--out", out])
    assert rc == 0, err
    cols, _ = _read_csv(out)
    np.testing.assert_allclose(cols["F_pad"], 3 * np.sin(2 * np.pi * 40 * cols["time_s"]),
                               atol=1e-14)


# -- modes of a model file ---------------------------------------------------------------------


def test_modes_model_against_numpy_eig(model_file, capsys, tmp_path):
    table = tmp_path / "modes.csv"
    rc, out, err = _run(capsys, ["modes", "--model", model_file, "--speed", SPEED, "--json",
                                 "--csv", table])
    assert rc == 0, err
    got = json.loads(out)["modes"]
    A, _, _ = hand_built()
    lam, vec = np.linalg.eig(A)
    keep = np.argsort(lam.imag)[-3:]  # the three with Im > 0 (no real poles here)
    lam, vec = lam[keep], vec[:, keep]
    assert np.all(lam.imag > 0) and len(got) == 3
    np.testing.assert_allclose([m["frequency_hz"] for m in got], lam.imag / (2 * np.pi),
                               rtol=1e-12)
    np.testing.assert_allclose([m["growth_rate"] for m in got], lam.real, rtol=1e-10)
    np.testing.assert_allclose([m["damping_ratio"] for m in got], -lam.real / np.abs(lam),
                               rtol=1e-10)
    cols, header = _read_csv(table)
    assert header[:6] == ["mode", "frequency_hz", "damping_ratio", "growth_rate_1_s",
                          "dominant_dof", "dofs"]
    assert header[6:] == [f"shape_x{i}_{p}" for i in (1, 2, 3) for p in ("re", "im")]
    np.testing.assert_allclose(cols["frequency_hz"], lam.imag / (2 * np.pi), rtol=1e-15)
    for k in range(3):
        phi = np.array([complex(cols[f"shape_x{i}_re"][k], cols[f"shape_x{i}_im"][k])
                        for i in (1, 2, 3)])
        v = vec[:3, k]
        # the same complex direction: |<phi, v>| = |phi| |v| (Cauchy-Schwarz equality)
        assert abs(np.vdot(phi, v)) / (np.linalg.norm(phi) * np.linalg.norm(v)) \
            == pytest.approx(1.0, abs=1e-12)
        assert np.linalg.norm(phi) == pytest.approx(1.0, abs=1e-14)
    rc, out, err = _run(capsys, ["modes", "--model", model_file, "--speed", SPEED])
    assert rc == 0 and "modes of the model three (3 DOF) at speed 7 rad/s" in out, err


def test_time_response_plot_dict_and_csv_hold_the_samples(model_file, tmp_path):
    import matplotlib.pyplot as plt  # Agg: tests/conftest.py sets MPLBACKEND

    fam = brakectl.load_model(model_file)
    res = brakectl.time_response(fam, SPEED, 0.1, x0={"x3": 1e-3}, sample_rate=100.0)
    axes = res.plot()      # a velocity and a displacement: one axes each (review of issue 20)
    assert [[ln.get_label() for ln in a.get_lines()] for a in axes] == [["v_rim"], ["x_pad"]]
    np.testing.assert_array_equal(axes[1].get_lines()[0].get_ydata(), res.signal("x_pad"))
    plt.close(axes[0].figure)
    d = json.loads(json.dumps(res.to_dict(), allow_nan=False))
    assert d["columns"]["x3"] == res.states[2].tolist() and d["speed"] == SPEED
    res.to_csv(tmp_path / "r.csv")
    cols, _ = _read_csv(tmp_path / "r.csv")
    np.testing.assert_array_equal(cols["x_pad"], res.outputs[1])  # repr round-trips floats
    assert "TimeResponse(11 samples to 0.1 s" in repr(res) and "three" in repr(res)


def test_boundary_over_the_gain_with_controller_and_model_file(tmp_path, capsys):
    """``boundary --model --controller`` sweeps the closed loop (it used to sweep the open
    loop of a model file): the paper brake written as a model file gives the paper brake's
    boundary, and each critical speed separates stable from unstable eigenvalues of the
    hand-built loop ``A(s) - g M^-1 D`` on the rates."""
    path, fam = _paper_as_model_file(tmp_path)
    k = tmp_path / "k.toml"
    k.write_text('inputs = ["q1_dot", "q2_dot"]\noutputs = ["M1", "M2"]\n'
                 'D = [[2.0, 0.0], [0.0, 2.0]]\n')
    runs = []
    for source in (["--model", path], ["--preset", "paper"]):
        rc, out, err = _run(capsys, ["boundary", *source, "--controller", k, "--vary",
                                     "gain=0.5:2:4", "--range", "0.01:1000", "--json"])
        assert rc == 0, err
        runs.append([pt["critical_speed"] for pt in json.loads(out)["boundaries"][0]["points"]])
    assert all(s is not None for s in runs[0])
    np.testing.assert_allclose(runs[0], runs[1], rtol=1e-9)
    M = np.asarray(fam.M)

    def growth(gain, s):
        C = (np.asarray(fam.C0) + np.asarray(fam.C1) / s + s * np.asarray(fam.G)
             + 2.0 * gain * np.eye(2))
        A = np.block([[np.zeros((2, 2)), np.eye(2)],
                      [-np.linalg.solve(M, np.asarray(fam.K0)), -np.linalg.solve(M, C)]])
        return np.linalg.eigvals(A).real.max()

    for gain, s in zip(np.linspace(0.5, 2, 4), runs[0], strict=True):
        assert growth(gain, s * (1 - 1e-6)) < 0 < growth(gain, s * (1 + 1e-6))


def test_closed_loop_and_smallest_gain_refusals_name_the_missing_signals(model_file):
    fam = brakectl.load_model(model_file)
    bare = brakectl.SpeedFamily(M=MASS, C0=DAMP, C1=np.zeros((3, 3)), G=GYRO, K0=STIFF,
                                K2=np.zeros((3, 3)))
    with pytest.raises(ValueError, match=r"has no inputs to close the loop on: declare"):
        brakectl.closed_loop(bare, [[1.0]], sensors=["q1_dot"])
    with pytest.raises(ValueError, match="C, inputs and outputs go with B"):
        brakectl.closed_loop(fam, [[1.0]], sensors=["v_rim"], C=np.ones((1, 6)))
    with pytest.raises(ValueError, match="unknown actuator 'M1'; the brake's inputs are: F_pad"):
        brakectl.closed_loop(fam, [[1.0]], sensors=["v_rim"], actuators=["M1"])
    with pytest.raises(ValueError, match=r"one sensor per actuator, got 2 sensors \(v_rim, "
                                         r"x_pad\) and 1 actuators \(F_pad\)"):
        brakectl.smallest_velocity_gain(fam, (0.1, 100.0))
