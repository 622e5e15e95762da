"""What each result's ``.plot()`` draws: line data, markers at crossings, labels.

A smoke run only shows that drawing does not fail; these read the drawn artists back and
compare them with independent numbers: the roots of the spec's characteristic quartic
(``conftest``, mpmath), the 50-digit crossing reference (``reference_crossings``), QZ mode
shapes (``coupled_modes.qz_modes``), and a sinusoid of known amplitude.
"""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.collections import LineCollection
from reference_crossings import reference_crossings

import brakectl
from brakectl.dynamics.simulation_result import SimulationResult

pytest.importorskip("matplotlib")


@pytest.fixture(autouse=True)
def _close_figures():
    import matplotlib.pyplot as plt

    yield
    plt.close("all")


def test_pole_map_plot_draws_the_quartic_roots_and_marks_the_crossing(spec, paper):
    speeds = np.geomspace(1.0, 100.0, 60)
    ax = brakectl.pole_map(paper, speeds).plot()
    branches = [c for c in ax.collections if isinstance(c, LineCollection)]
    assert len(branches) == 2  # the upper half-plane: two branches
    drawn = np.array([np.concatenate([seg[:, 0] for seg in c.get_segments()])
                      + 1j * np.concatenate([seg[:, 1] for seg in c.get_segments()])
                      for c in branches])  # 2 x (2 (n - 1)) points, Re + i Hz
    for i, s in enumerate(speeds[:-1]):
        roots = spec.roots(spec.TABLE1, s)
        upper = roots[roots.imag > 0]
        expected = np.sort_complex(upper.real + 1j * upper.imag / (2 * np.pi))
        got = np.sort_complex(drawn[:, 2 * i])  # the start point of segment i
        np.testing.assert_allclose(got.real, expected.real, rtol=3e-11)  # as test_pole_map
        np.testing.assert_allclose(got.imag, expected.imag, rtol=1e-12)
    # the crossing: a filled marker on the axis at the crossing frequency, labelled with
    # its speed (interpolated on the 60-point grid: 3 significant digits)
    (ref,) = reference_crossings(spec.TABLE1, "four_contact", 1.0, 100.0)
    markers = [ln for ln in ax.get_lines() if ln.get_marker() == "o"]
    assert len(markers) == 1
    x, y = markers[0].get_xdata()[0], markers[0].get_ydata()[0]
    assert x == 0.0 and y == pytest.approx(ref.frequency_hz, rel=1e-4)
    assert markers[0].get_label() == "enters Re λ > 0 (squeal)"
    texts = [t.get_text() for t in ax.texts]
    assert f"Ω = {ref.speed:#.3g} rad/s" in texts
    assert ax.get_xlabel() == "growth rate Re(λ) (1/s)"
    assert ax.get_ylabel() == "frequency Im(λ)/2π (Hz)"


STABLE_SPEED, GROWING_SPEED = 5.0, 50.0
"""Disc speeds (rad/s) of the paper brake below and above its critical speed, 6.66 rad/s
(conftest's bisection of the Hurwitz conditions): at 50 rad/s one pair of the spec's quartic
roots has Re > 0, at 5 rad/s none."""


def _upper_roots(spec, speed):
    """The spec quartic's roots with Im > 0 (one per mode), the reference of both plots."""
    roots = spec.roots(spec.TABLE1, speed)
    return roots[roots.imag > 0]


def _sorted_points(points):
    return np.array(sorted(map(tuple, np.asarray(points, dtype=float).reshape(-1, 2))))


@pytest.mark.parametrize("speed", [STABLE_SPEED, GROWING_SPEED])
def test_one_speed_pole_map_marks_the_unstable_poles_only_when_there_are_any(spec, paper,
                                                                             speed):
    # REVIEW20 7: poles --plot drew every pole in one colour. The marks are the poles the
    # reference says grow, at (Re, Im / 2 pi); none (and no legend entry) when none grows
    from brakectl.plot.poles import UNSTABLE_LABEL

    upper = _upper_roots(spec, speed)
    growing = upper[upper.real > 0]
    assert (growing.size > 0) == (speed == GROWING_SPEED)  # the reference's own check
    ax = brakectl.pole_map(paper, [speed]).plot()
    marks = [c for c in ax.collections if c.get_label() == UNSTABLE_LABEL]
    legend = ax.get_legend()
    entries = [t.get_text() for t in legend.get_texts()] if legend is not None else []
    if growing.size == 0:
        assert marks == [] and UNSTABLE_LABEL not in entries
        return
    assert entries.count(UNSTABLE_LABEL) == 1
    got = _sorted_points(np.concatenate([c.get_offsets() for c in marks]))
    expected = _sorted_points(np.column_stack([growing.real, growing.imag / (2 * np.pi)]))
    assert got.shape == expected.shape
    # achieved (tidy19): Re 1.1e-13, Im 5e-16 relative
    np.testing.assert_allclose(got[:, 0], expected[:, 0], rtol=1e-12)
    np.testing.assert_allclose(got[:, 1], expected[:, 1], rtol=2e-15)


@pytest.mark.parametrize("speed", [STABLE_SPEED, GROWING_SPEED])
def test_modes_plot_legend_names_only_what_is_drawn(spec, paper, speed):
    # REVIEW20 7: the legend said "growing (squeal)" when no mode grows. Each entry's points
    # are the reference's modes of that kind at (frequency Hz, growth rate 1/s)
    upper = _upper_roots(spec, speed)
    ax = brakectl.modes(paper, speed).plot()
    entries = [t.get_text() for t in ax.get_legend().get_texts()]
    kinds = {"stable": upper[upper.real <= 0], "growing (squeal)": upper[upper.real > 0]}
    assert entries == [k for k, roots in kinds.items() if roots.size]
    for label, roots in kinds.items():
        drawn = [c for c in ax.collections if c.get_label() == label]
        if not roots.size:
            assert drawn == []
            continue
        (points,) = drawn
        got = _sorted_points(points.get_offsets())
        expected = _sorted_points(np.column_stack([roots.imag / (2 * np.pi), roots.real]))
        # achieved (tidy19): frequency 5e-16, growth rate 4.8e-13 relative
        np.testing.assert_allclose(got[:, 0], expected[:, 0], rtol=2e-15)
        np.testing.assert_allclose(got[:, 1], expected[:, 1], rtol=1e-12)


def test_critical_speeds_plot_marks_each_reference_crossing(spec):
    values = dict(spec.TABLE1, k=3.5e5)  # two crossings: destabilising, re-stabilising
    ref = reference_crossings(values, "four_contact", 0.01, 1e4)
    assert [c.direction for c in ref] == ["destabilising", "stabilising"]
    ax = brakectl.critical_speeds(spec.params(values), (0.01, 1e4)).plot()
    markers = [ln for ln in ax.get_lines() if ln.get_marker() == "o"]
    assert len(markers) == 2
    for ln, c in zip(markers, ref, strict=True):
        assert ln.get_xdata()[0] == pytest.approx(c.speed, rel=1e-10)
        assert ln.get_ydata()[0] == 0.0
        assert ln.get_label() == (f"{c.direction} {c.speed:.4g} rad/s, "
                                  f"{c.frequency_hz:.0f} Hz")
    curve = ax.get_lines()[0]
    assert curve.get_label() == "largest growth rate"
    s, g = curve.get_xdata(), curve.get_ydata()
    for i in range(0, len(s), 75):
        assert g[i] == pytest.approx(spec.roots(values, s[i]).real.max(), rel=3e-11, abs=1e-12)
    # unstable exactly between the two crossings on the drawn curve
    inside = (s > ref[0].speed) & (s < ref[1].speed)
    assert np.all(g[inside] > 0) and np.all(g[~inside & (s < ref[0].speed * 0.99)] < 0)
    assert ax.get_xscale() == "log"


def test_modal_table_plot_bars_are_the_qz_energy_shares(paper):
    from coupled_modes import DOFS, qz_modes

    table = brakectl.modal_table(paper, 4.0)
    _, _, share, _ = qz_modes(paper, 4.0)
    ax = table.plot()
    bars = [p for p in ax.patches]
    assert len(bars) == 8 * 8
    heights = np.array([b.get_height() for b in bars]).reshape(8, 8).T  # modes x DOFs
    np.testing.assert_allclose(heights[1:], share, atol=3e-9)  # as test_modal: 1.2e-9
    assert [t.get_text() for t in ax.get_xticklabels()] == [
        f"{f:.0f}" for f in table.frequency_hz]
    assert [t.get_text() for t in ax.get_legend().get_texts()] == list(DOFS)


def test_spectrum_plot_draws_the_sinusoid_peak(paper):
    fs, n, f0, a = 20000.0, 4000, 250.0, 3e-3
    t = np.arange(n) / fs
    q_dot = np.zeros((n, 8))
    q_dot[:, 3] = 1.0 + a * np.sin(2 * np.pi * f0 * t)
    res = SimulationResult(time=t, states=np.hstack([np.zeros((n, 8)), q_dot]).T, model=paper,
                           speed=4.0, mesh=brakectl.mesh_stiffness(paper, 4.0))
    ax = res.spectrum("theta_P_dot").plot()
    (line,) = ax.get_lines()
    f, amp = line.get_xdata(), line.get_ydata()
    assert f[0] == 5.0  # the zero-frequency bin is left out (log axis)
    assert f[np.argmax(amp)] == f0 and amp.max() == pytest.approx(a, rel=2e-3)
    assert ax.get_yscale() == "log" and ax.get_ylabel() == "amplitude (rad/s)"


def test_simulation_plot_draws_the_named_signals(paper):
    res = brakectl.simulate(paper, 12.0, 0.002)
    axes = res.plot(names=("q1", "disc_speed"))  # rad and rad/s: one axes per unit
    lines = [ln for ax in np.ravel(axes) for ln in ax.get_lines()]
    assert sorted(ln.get_label() for ln in lines) == ["disc_speed", "q1"]
    lines = sorted(lines, key=lambda ln: ln.get_label() != "q1")
    np.testing.assert_array_equal(lines[0].get_xdata(), res.time)
    np.testing.assert_array_equal(lines[0].get_ydata(), res.states[5])
    np.testing.assert_array_equal(lines[1].get_ydata(), 12.0 + res.states[15])
