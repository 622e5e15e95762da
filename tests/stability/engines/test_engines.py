"""The engine table (:mod:`brakectl.stability.engines.table`): every engine hands back the one
crossing record, and two engines that both apply to a model give the same crossings.

References: the exact Hurwitz count of the 2-DOF paper brake (its determinant, a polynomial
in the speed or in ``mu``, :mod:`brakectl.stability.engines.hurwitz`) against the certified interval
scan (eigenvalue enclosures of the state matrix, a different algorithm) on the same model;
the reduced path (a modal basis checked on the full model) against both on the same brake.
"""

from __future__ import annotations

import pytest

import brakectl
from brakectl.stability.crossing_record import Crossing
from brakectl.stability.engines.table import ENGINES, Problem, choose


def _same(a, b, tol=1e-9):
    assert [c.direction for c in a] == [c.direction for c in b]
    for x, y in zip(a, b, strict=True):
        assert x.value == pytest.approx(y.value, rel=tol)
        assert x.frequency_hz == pytest.approx(y.frequency_hz, rel=tol)
        assert x.poles == y.poles


def test_hurwitz_and_scan_agree_in_speed():
    p = brakectl.preset("paper")
    h = brakectl.critical_speeds(p, (0.01, 1e4), method="hurwitz")
    s = brakectl.critical_speeds(p, (0.01, 1e4), method="scan")
    assert len(h) == 1 and h.method == "hurwitz" and s.method == "scan"
    _same(h.crossings, s.crossings)
    assert h.unstable_poles == s.unstable_poles
    assert all(type(c) is Crossing and c.speed == c.value for c in (*h, *s))


def test_hurwitz_and_scan_agree_in_mu():
    """The pencil's Hurwitz count in mu (what critical_values picks for the 2-DOF brake) and
    the scan of the brake's first-order family in mu, through the same table."""
    from brakectl.models.sweep import sweep

    sw = sweep(brakectl.preset("paper"), "mu", (0.0, 1.0), speed=7.0)
    problem = Problem.of_sweep(sw)
    assert choose("auto", problem).name == "hurwitz"
    by_hurwitz = ENGINES["hurwitz"].run(problem)
    scan_problem = Problem(sw.family, *sw.variable_range, sweep=sw)
    by_scan = ENGINES["scan"].run(scan_problem)
    assert len(by_hurwitz.crossings) == 1
    _same(by_hurwitz.crossings, by_scan.crossings)
    assert by_hurwitz.ends == by_scan.ends == (2, 0)
    for c in (*by_hurwitz.crossings, *by_scan.crossings):
        assert type(c) is Crossing and c.name == "mu" and c.speed == 7.0


def test_every_engine_returns_the_one_record():
    """The reduced path on the paper brake with a cutoff above both its modes (its modal
    basis is then the whole model) against the dense scan and the Hurwitz count."""
    p = brakectl.preset("paper")
    red = brakectl.critical_speeds(p, (0.01, 1e4), method="reduced", cutoff_hz=1e5)
    dense = brakectl.critical_speeds(p, (0.01, 1e4), method="scan")
    exact = brakectl.critical_speeds(p, (0.01, 1e4), method="hurwitz")
    assert red.method == "reduced" and len(red) == 1
    _same(red.crossings, dense.crossings)
    _same(exact.crossings, dense.crossings)
    for c in red:
        assert type(c) is Crossing and c.backward_error is not None
    for c in dense:
        assert type(c) is Crossing and c.bracket is not None and c.residual is not None
        assert c.bracket[0] < c.value < c.bracket[1]
    for c in exact:
        assert type(c) is Crossing and c.residual is not None


def test_method_errors_are_kept():
    p = brakectl.preset("paper")
    with pytest.raises(ValueError, match="method must be 'auto', 'hurwitz', 'scan' or"):
        brakectl.critical_speeds(p, method="newton")
