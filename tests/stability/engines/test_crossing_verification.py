"""A crossing is returned only after verification: what is refused, against dense eigenvalues.

The reference crossing of the paper preset is the root of the spec's Hurwitz determinant
(``reference_crossings``, mpmath at 40 digits), its frequency the imaginary part of the numpy
eigenvalue there. A Newton answer slightly off it (as a rootfinder stopped early would give)
must be refused by the residual test of :func:`solve_crossing`, and a solution that is not an
eigenvalue of ``A(speed)`` by the eigenvalue test of the critical-speed verification.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import TABLE1
from reference_crossings import reference_crossings, state_matrix

import brakectl
from brakectl.stability.engines import crossing
from brakectl.stability.engines.crossing import solve_crossing
from brakectl.stability.engines.hurwitz_crossings import _verified


@pytest.fixture(scope="module")
def reference():
    (ref,) = reference_crossings(TABLE1, "four_contact", 1.0, 100.0)
    ev = np.linalg.eigvals(state_matrix(TABLE1, "four_contact", ref.speed))
    omega = float(ev[np.argmin(np.abs(ev.real))].imag)
    return float(ref.speed), abs(omega)


@pytest.fixture
def family():
    return brakectl.brake_family(brakectl.preset("paper"))


@pytest.mark.parametrize("rel", [0.0, 1e-9, 1e-7])
def test_a_newton_answer_off_the_crossing_is_refused(monkeypatch, family, reference, rel):
    speed, omega = reference
    good = solve_crossing(family, speed, omega)
    assert good.speed == pytest.approx(speed, rel=1e-13)
    v = good.mode_shape
    x = np.concatenate([[good.speed * (1 + rel), good.omega], v.real, v.imag])
    monkeypatch.setattr(crossing, "crossing_rootfinder", lambda n: lambda x0, p: x)
    got = solve_crossing(family, speed, omega, good.mode_shape)
    if rel == 0:
        assert got is not None and got.residual <= crossing.RESIDUAL_TOL
    else:  # residuals 1.3e-12 and 1.3e-10 (scaled), Newton reaches 2e-17
        assert got is None


@pytest.mark.parametrize("rel", [1e-6, 1e-3])
def test_a_solution_that_is_no_eigenvalue_is_not_verified(family, reference, rel):
    speed, omega = reference
    sol = solve_crossing(family, speed, omega)

    def sign(s):  # the sign of the crossing eigenvalue's real part, from dense eigenvalues
        ev = np.linalg.eigvals(state_matrix(TABLE1, "four_contact", s))
        return np.sign(ev[np.argmin(np.abs(ev - 1j * omega))].real)

    bracket = (0.9 * speed, 1.1 * speed)
    assert _verified(family, sol, bracket, sign)
    off = dataclasses.replace(sol, omega=sol.omega * (1 + rel))
    assert not _verified(family, off, bracket, sign)
    outside = sol
    assert not _verified(family, outside, (1.1 * speed, 1.2 * speed), sign)


def test_a_hurwitz_sign_change_from_real_poles_is_no_crossing():
    # M = I, C = diag(0.1, 5), K = diag(-s^2, 4): one mode diverges (real poles
    # -0.05 +- sqrt(s^2 + 0.0025)), the other is overdamped (poles -1, -4). D3 vanishes where
    # the positive pole is 1 or 4, the negated overdamped ones (s = 1.0488, 4.0497): two sign
    # changes of the Hurwitz determinant with omega^2 = a1/a3 < 0, no pole on the axis
    Z = np.zeros((2, 2))
    fam = brakectl.SpeedFamily(M=np.eye(2), C0=np.diag([0.1, 5.0]), C1=Z, G=Z,
                               K0=np.diag([0.0, 4.0]), K2=np.diag([-1.0, 0.0]))
    ss = np.linspace(0.5, 6.0, 1101)
    assert set(np.sum(fam.poles(ss).real > 0, axis=1)) == {1}
    for pole in (1.0, 4.0):  # there the poles pole and -pole are both eigenvalues: D3 = 0
        s = np.sqrt((pole + 0.05) ** 2 - 0.0025)
        p = np.sort_complex(fam.poles(s))
        assert np.min(np.abs(p - pole)) < 1e-12 and np.min(np.abs(p + pole)) < 1e-12
    cs = brakectl.critical_speeds(fam, (0.5, 6.0))
    assert cs.method == "hurwitz"
    assert cs.crossings == () and cs.unstable_poles == (1, 1)
