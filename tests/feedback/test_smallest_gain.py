"""Smallest velocity feedback over a speed range (issue 13 item 3).

Reference: with the uniform pattern ``G = I`` the closed loop is the brake with tilt damping
``d_t + t`` exactly, so the smallest ``t`` is where the number of exact crossings in the
range (50-digit Hurwitz roots, ``tests/reference_crossings.py``) changes, found there by
bisection in ``d_t`` to float resolution (``fold_value``) — independent of CasADi, IPOPT
and the closed-loop code.
"""

from __future__ import annotations

import pytest
from reference_crossings import fold_value

import brakectl


@pytest.mark.parametrize("hi, active, bracket", [
    (1000.0, "fold", (4.5, 4.7)),  # 2 crossings in range at 4.5 (a window), none at 4.7
    (50.0, "range end", (2.5, 3.5)),  # 1 crossing below 50 rad/s at 2.5, none at 3.5
], ids=["to-1000", "to-50"])
def test_uniform_gain_is_the_reference_damping_threshold(spec, hi, active, bracket):
    vals = spec.TABLE1
    res = brakectl.smallest_velocity_gain(spec.params(vals), (0.01, hi))
    assert res.certified and res.active == active
    a, b = fold_value(vals, "four_contact", "d_t", vals["d_t"] + bracket[0],
                      vals["d_t"] + bracket[1], lo=0.01, hi=hi)
    # achieved: 2.5e-14 relative (IPOPT tol 1e-12 on the scaled crossing equations)
    assert res.scale == pytest.approx(b - vals["d_t"], rel=1e-11)
    assert res.gains.tolist() == pytest.approx([res.scale, res.scale], rel=1e-15)


def test_pattern_and_errors(paper):
    res = brakectl.smallest_velocity_gain(paper, (0.01, 1000.0), direction=(1.0, 0.0))
    assert res.certified and res.gains[1] == 0.0
    # the certification itself: stable just above, unstable just below
    assert res.above.critical_speed is None and res.below.critical_speed is not None
    with pytest.raises(ValueError, match="non-negative"):
        brakectl.smallest_velocity_gain(paper, (0.01, 1000.0), direction=(-1.0, 1.0))
    with pytest.raises(ValueError, match="stable throughout"):
        brakectl.smallest_velocity_gain(paper, (0.01, 5.0))
