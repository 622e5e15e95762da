"""Effort and margins of a closed loop (issue 13 item 2).

References: the RMS moment from a Lyapunov equation (scipy) on the closed-loop state matrix
of ``brakectl.brake_system`` with the feedback typed here; the gain margin of a single-loop
velocity feedback against the gain at which the eigenvalues of ``A - g b c`` cross the axis
(bisection on numpy eigenvalues), and the disk margin never exceeding it (the disk is the
conservative bound).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from scipy.optimize import brentq

import brakectl


def test_rms_moment_is_the_lyapunov_variance(paper):
    g, speed, W = 5.0, 100.0, 0.3
    loop = brakectl.closed_loop(paper, g * np.eye(2), sensors=("q1_dot", "q2_dot"))
    perf = brakectl.loop_performance(loop, [speed], intensity=W)
    P = brakectl.brake_system(paper, speed)
    Cr = np.hstack([np.zeros((2, 2)), np.eye(2)])
    A = P.A - g * P.B @ Cr
    X = scipy.linalg.solve_continuous_lyapunov(A, -W * P.B @ P.B.T)
    ref = np.sqrt(np.diag(g * Cr @ X @ Cr.T * g))  # u = -g q_dot
    assert perf.rms_moment[0] == pytest.approx(ref, rel=1e-12)  # achieved 1.0e-14
    assert perf.stable[0]


def test_single_loop_gain_margin_is_the_crossing_gain(paper):
    g, speed = 12.0, 300.0
    loop = brakectl.closed_loop(paper, [[g]], sensors=("q1_dot",), actuators=("M1",))
    perf = brakectl.loop_performance(loop, [speed])
    P = brakectl.brake_system(paper, speed)
    b, c = P.B[:, :1], np.array([[0, 0, 1.0, 0]])

    def growth(x):
        return np.linalg.eigvals(P.A - x * b @ c).real.max()

    assert growth(g) < 0 < growth(0.0)
    gc = brentq(growth, 0.0, g, xtol=1e-12)
    gm_ref = 20 * np.log10(gc / g)  # a gain reduction destabilises: negative dB
    assert perf.gain_margin_db[0, 0] == pytest.approx(gm_ref, abs=1e-10)  # achieved 1.0e-11 dB
    assert abs(perf.disk_gain_margin_db[0, 0]) <= abs(gm_ref) + 1e-9
    assert 0 < perf.disk_margin[0, 0] < 2


def test_unstable_closed_loop_has_no_margins(paper):
    loop = brakectl.closed_loop(paper, 0.1 * np.eye(2), sensors=("q1_dot", "q2_dot"))
    perf = brakectl.loop_performance(loop, [100.0])
    assert not perf.stable[0] and np.all(np.isinf(perf.rms_moment))
    assert np.all(np.isnan(perf.disk_margin))
    with pytest.raises(ValueError, match="intensity"):
        brakectl.loop_performance(loop, [100.0], intensity=0)
