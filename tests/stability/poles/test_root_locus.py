"""Root loci in contact stiffness ``k`` and contact damping ``d`` (python-control).

Each growth rate ``Re(lambda)`` is checked relative to its own size (about 0.2..2 1/s here,
against ``|lambda|`` of 1e3..1e5 rad/s), each frequency relative to ``|lambda|``. References:
the roots of the characteristic quartic of the spec's matrices with the same ``k`` or ``d``
(``conftest``, mpmath, 40 digits), and the poles of ``control.feedback(contact_loop(...), g)``
(python-control's own assembly of the closed loop).
"""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest

import brakectl

RTOL = 2e-11
"""Largest error measured: 6.9e-12 on a growth rate (two-contact, k = 1e6, 1 rad/s); the
frequencies agree to 1.4e-15. (Through ``control.root_locus_map``'s transfer-function
polynomials growth rates were off by up to 5e-4 of their size.)"""
GAINS = {
    "k": [0.0, 1e5, 1e6, 6e6, 2e7, 5e7],
    "d": [0.0, 0.5, 5.0, 50.0, 500.0],
}
SPEEDS = [1.0, 5.0, 10.0]  # 10 rad/s is above the critical speed of the paper preset


@pytest.mark.parametrize("speed", SPEEDS, ids=lambda s: f"speed={s:g}")
@pytest.mark.parametrize("name", ["k", "d"])
@pytest.mark.parametrize(("model", "which"), [("four_contact", "TABLE1"), ("four_contact", "ODD"),
                                              ("two_contact", "TABLE1")],
                         ids=["paper", "odd", "two-contact"])
def test_locus_equals_poles_of_directly_assembled_brake(spec, model, which, name, speed):
    values = getattr(spec, which)
    params = spec.params(values, model)
    gains = GAINS[name]
    locus = brakectl.contact_locus(params, speed, name, gains)
    assert isinstance(locus, ct.PoleZeroData)
    assert locus.loci.shape == (len(gains), 4)
    np.testing.assert_array_equal(locus.gains, gains)
    for g, row in zip(gains, locus.loci, strict=True):
        spec.assert_same_poles(row, spec.roots(dict(values, **{name: g}), speed, model), RTOL)


@pytest.mark.parametrize("name", ["k", "d"])
def test_locus_equals_feedback_poles(spec, paper, name):
    speed = 5.0
    loop = brakectl.contact_loop(paper, speed, name)
    locus = brakectl.contact_locus(paper, speed, name, GAINS[name])
    for g, row in zip(GAINS[name], locus.loci, strict=True):
        closed = ct.feedback(loop, g)
        spec.assert_same_poles(row, ct.poles(closed), RTOL)
        # python-control's closed loop is the assembled brake too
        spec.assert_same_poles(ct.poles(closed), spec.roots(dict(spec.TABLE1, **{name: g}), speed),
                                RTOL)


def test_nominal_gain_gives_the_nominal_brake(spec, paper):
    for name, value in (("k", spec.TABLE1["k"]), ("d", spec.TABLE1["d"])):
        row = brakectl.contact_locus(paper, 10.0, name, [value]).loci[0]
        spec.assert_same_poles(row, spec.roots(spec.TABLE1, 10.0), RTOL)
        assert np.sum(row.real > 0) == 2  # unstable above the critical speed


@pytest.mark.parametrize(("name", "output"), [("k", "q1"), ("d", "q1_dot")])
def test_contact_loop_signals(spec, paper, name, output):
    loop = brakectl.contact_loop(paper, 5.0, name)
    assert loop.state_labels == ["q1", "q2", "q1_dot", "q2_dot"]
    assert loop.output_labels == [output]
    assert (loop.ninputs, loop.noutputs) == (1, 1)
    # open loop = the brake with that contact parameter removed
    spec.assert_same_poles(ct.poles(loop), spec.roots(dict(spec.TABLE1, **{name: 0.0}), 5.0),
                            RTOL)


@pytest.mark.parametrize(
    ("name", "gains", "match"),
    [
        ("mu", [1.0], "'k' or 'd'"),
        ("k", [-1.0], ">= 0"),
        ("d", [1.0, math.nan], "finite"),
        ("k", [math.inf], "finite"),
    ],
    ids=["unknown-name", "negative", "nan", "inf"],
)
def test_invalid_locus_input(paper, name, gains, match):
    with pytest.raises(ValueError, match=match):
        brakectl.contact_locus(paper, 5.0, name, gains)


@pytest.mark.parametrize("speed", [0.0, -1.0, math.nan], ids=["zero", "negative", "nan"])
@pytest.mark.parametrize("func", ["contact_loop", "contact_locus"])
def test_invalid_speed(paper, func, speed):
    with pytest.raises(ValueError, match="speed"):
        if func == "contact_loop":
            brakectl.contact_loop(paper, speed, "k")
        else:
            brakectl.contact_locus(paper, speed, "k", [1e6])
