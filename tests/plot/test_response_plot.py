"""The response figure (paper Figs. 14-16) and its pieces, on signals of known content.

The result is synthetic: sinusoids of chosen frequencies and amplitudes on top of the static
equilibrium, so what the figure must show (peaks, their mesh orders, the zoom window, the
squeal marker) is known without running the model.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt  # Agg: tests/conftest.py sets MPLBACKEND
import numpy as np
import pytest

import brakectl
from brakectl import plot
from brakectl.dynamics.simulation_result import SimulationResult, Spectrum
from brakectl.models.coupled import static_equilibrium
from brakectl.plot.responses import RESPONSE_PANELS, plot_envelope, plot_response_report

FS, N = 20000.0, 20000  # 1 s: 1 Hz bins
SPEED = 12.0


def _synthetic(paper):
    t = np.arange(N) / FS
    mesh = brakectl.mesh_stiffness(paper, SPEED)
    fm = mesh.frequency_hz
    q = np.tile(static_equilibrium(paper), (N, 1))
    q_dot = np.zeros((N, 8))
    for j in range(8):  # every velocity carries something (log axes need positive values)
        q_dot[:, j] = 1e-3 * np.sin(2 * np.pi * 37.0 * (j + 1) * t)
    q_dot[:, 2] += 0.5 * np.sin(2 * np.pi * 3 * fm * t) + 0.05 * np.sin(2 * np.pi * 1000.0 * t)
    q[:, 0] += 1e-6 * np.sin(2 * np.pi * fm * t) + 1e-9 * np.sin(2 * np.pi * 500 * t)
    q[:, 1] += 2e-6 * np.sin(2 * np.pi * 2 * fm * t) + 1e-9 * np.sin(2 * np.pi * 700 * t)
    q[:, 5] += 1e-5 * np.sin(2 * np.pi * 1700.0 * t)
    return SimulationResult(time=t, states=np.hstack([q, q_dot]).T, model=paper, speed=SPEED,
                            mesh=mesh)


def test_spectrum_peaks_of_known_sinusoids():
    t = np.arange(N) / FS
    x = 3 * np.sin(2 * np.pi * 120 * t) + 2 * np.sin(2 * np.pi * 800 * t) + np.cos(
        2 * np.pi * 2500 * t)
    w = np.hanning(N)
    sp = Spectrum(np.fft.rfftfreq(N, 1 / FS), 2 * np.abs(np.fft.rfft(x * w)) / w.sum(), "x", "m")
    f, a = sp.peaks(3)
    assert f.tolist() == [120.0, 800.0, 2500.0]
    assert a == pytest.approx([3, 2, 1], rel=1e-6)
    f, _ = sp.peaks(3, fmin=200.0, fmax=1000.0)
    assert f.tolist() == [800.0]


def test_envelope_edges_are_the_extremes_of_each_stretch():
    t = np.arange(4000) / FS
    x = (1 + 20 * t) * np.sin(2 * np.pi * 310 * t)
    _, ax = plt.subplots()
    hi, lo = plot_envelope(t, x, ax=ax, bins=10, fill=False)
    chunks = x.reshape(10, 400)
    assert np.array_equal(hi.get_ydata()[:-1], chunks.max(axis=1))
    assert np.array_equal(lo.get_ydata()[:-1], chunks.min(axis=1))
    band = plot_envelope(t, x, ax=ax, bins=10)
    ys = band.get_paths()[0].vertices[:, 1]
    assert ys.max() == x.max() and ys.min() == x.min()
    plt.close(ax.figure)


def _texts(ax):
    return [c.get_text() for c in ax.texts]


def test_response_report_marks_what_the_signals_contain(paper):
    res = _synthetic(paper)
    fm = res.mesh.frequency_hz
    squeal = 1700.0
    fig = plt.figure(figsize=(plot.A4_WIDTH, 8.6), layout="constrained")
    axes = plot_response_report(res, fig=fig, squeal_hz=squeal, frange=(10.0, 3500.0))
    assert axes.shape == (len(RESPONSE_PANELS), 3)
    rows = [names for names in RESPONSE_PANELS]
    motor, bearings, tilt = (rows.index(("theta_M_dot",)), rows.index(("y1", "y2")),
                             rows.index(("q1",)))
    # the motor spectrum: the 3 f_m line as a mesh order, 1000 Hz (no harmonic) by frequency
    labels = [s.replace("\n", " ") for s in _texts(axes[motor, 2])]
    assert f"$3f_m$ {3 * fm:.0f} Hz" in labels and "1000 Hz" in labels
    # mesh harmonic ticks at f_m, 2 f_m, 3 f_m on every drivetrain spectrum, none on the tilt
    for r, names in enumerate(rows):
        tops = axes[r, 2].child_axes
        if names == ("q1",):
            assert not tops
        else:
            assert tops[0].get_xticks() == pytest.approx([fm, 2 * fm, 3 * fm])
    # the squeal marker on the tilt spectrum only, on its peak
    for r in range(len(rows)):
        at_squeal = [ln for ln in axes[r, 2].get_lines()
                     if list(ln.get_xdata()) == [squeal, squeal]]
        assert bool(at_squeal) == (r == tilt)
    assert "squeal 1700 Hz" in _texts(axes[tilt, 2])
    # zoom: two mesh periods for the drivetrain, eight 1700 Hz cycles for the tilt
    assert axes[motor, 1].get_xlim()[1] == pytest.approx(2e3 / fm, rel=1e-3)
    assert axes[tilt, 1].get_xlim()[1] == pytest.approx(8e3 / 1700.0, rel=1e-3)
    # bearings in µm about the static equilibrium
    y1 = axes[bearings, 1].get_lines()[0].get_ydata()
    assert axes[bearings, 0].get_ylabel() == "µm"
    assert np.abs(y1).max() == pytest.approx(1.0, rel=1e-2)
    plt.close(fig)


# ---- one axes per kind of signal (review of issue 20, #2 and #3) -----------------------------
# A velocity (~0.4 m/s) drawn on the axis of a displacement (~1e-4 m) flattened it, and the
# closed loop drew all six states, not its actuator forces. examples/my_brake.toml's sensors:
# w_rim_dot (a row on velocities: the rim velocity) and x_pad1 = "q:pad1" (a displacement);
# examples/k.toml drives the moments M1, M2.

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
MY_BRAKE = str(EXAMPLES / "my_brake.toml")


def _drawn(axes):
    return [(a.get_ylabel(), [ln.get_label() for ln in a.get_lines()]) for a in axes]


def test_time_response_plot_one_axes_per_kind():
    model = brakectl.load_model(MY_BRAKE)
    res = brakectl.time_response(model, 40.0, 0.02, x0={"q1": 1e-6})
    axes = res.plot()
    assert _drawn(axes) == [("velocity (model units/s)", ["w_rim_dot"]),
                            ("displacement (model units)", ["x_pad1"])]
    # the kinds from the [io] rows, read here from the state space (python-control's C):
    # w_rim_dot only on velocity states, x_pad1 the unit row on pad1
    sys = brakectl.state_space(model, 40.0, outputs=["w_rim_dot", "x_pad1"])
    C = np.asarray(sys.C)
    assert not C[0, :4].any() and C[0, 4:].any()
    assert list(C[1]) == [0, 0, 1, 0, 0, 0, 0, 0]
    # each line is its signal (x_pad1 is the state pad1)
    np.testing.assert_array_equal(axes[1].get_lines()[0].get_ydata(), res.states[2])
    assert axes[0].get_shared_x_axes().joined(axes[0], axes[1])
    plt.close("all")


def test_closed_loop_plot_draws_sensors_and_actuator_moments():
    loop = brakectl.closed_loop(brakectl.load_model(MY_BRAKE),
                                                brakectl.load_controller(str(EXAMPLES / "k.toml")))
    res = brakectl.time_response(loop, 40.0, 0.02, x0={"q1": 1e-6})
    axes = res.plot()
    assert _drawn(axes) == [("velocity (model units/s)", ["w_rim_dot"]),
                            ("displacement (model units)", ["x_pad1"]),
                            ("force (model units)", ["M1", "M2"])]
    # the moments the controller applies: M = -D y with y = (q1_dot, q2_dot), D = 2 I
    # (examples/k.toml), from the states
    m1 = axes[2].get_lines()[0].get_ydata()
    np.testing.assert_allclose(m1, -2.0 * res.signal("q1_dot"), rtol=1e-12, atol=0)
    plt.close("all")


def test_paper_brake_response_plot_splits_by_si_unit(paper):
    # the paper's brake (docs/model.md): tilts q in rad, the rim deflection w_rim in m, the
    # actuators' moments M in N m; rad and m never share an axes
    res = brakectl.time_response(paper, 5.0, 0.01, x0={"q1": 1e-4})
    axes = res.plot(names=["q1", "w_rim", "q1_dot", "w_rim_dot", "M1"])
    assert _drawn(axes) == [("displacement (rad)", ["q1"]), ("displacement (m)", ["w_rim"]),
                            ("velocity (rad/s)", ["q1_dot"]), ("velocity (m/s)", ["w_rim_dot"]),
                            ("moment (N m)", ["M1"])]
    plt.close("all")


def test_coupled_response_plot_splits_speeds_and_tilt(paper):
    res = brakectl.simulate(paper, 10.0, 0.002, sample_rate=20000.0, max_step=5e-5)
    axes = res.plot()
    assert _drawn(axes) == [("signal (rad/s)", ["theta_M_dot", "q3_dot"]),
                            ("signal (rad)", ["q1"])]
    with pytest.raises(ValueError, match="of 2 kinds"):
        res.plot(ax=plt.subplots()[1])
    plt.close("all")


def test_model_response_plot_in_the_dofs_units(tmp_path):
    import cubic_model as cm

    m = brakectl.load_model(cm.write_model(tmp_path, [(0, None, 1e12)]))
    res = brakectl.simulate(m, 12.0, 0.01, x0=[1e-5, 0.0], sample_rate=5000)
    ax = res.plot()
    assert _drawn([ax]) == [("displacement (model units)", ["x1", "x2"])]
    axes = res.plot(names=["x1", "x1_dot"])
    assert _drawn(axes) == [("displacement (model units)", ["x1"]),
                            ("velocity (model units/s)", ["x1_dot"])]
    plt.close("all")
