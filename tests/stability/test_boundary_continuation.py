"""The batched 2-DOF boundary continuation refuses a Newton answer that is a neighbour's.

Newton in the continuation (``continuation_solver``) may converge to another genuine
crossing of the same member: its residual, its eigenvalue ``i omega`` and the sign change of
``D3`` across it are all fine, only its bracket is wrong. No model of the suite makes Newton
jump, so the jump is planted: the solver is wrapped (monkeypatch of the name in
``brakectl.stability.boundary``) so that the answer for the member's first bracket is
replaced by the member's *second* crossing, taken from the exact reference (50-digit
Hurwitz roots of the spec's matrices, ``reference_crossings``; its mode shape from numpy's
eigenvectors of the reference state matrix). The paper's brake just past the fold in ``k``
has two crossings close together in speed (a destabilising and a stabilising one).

The continuation must refuse that answer itself (the value is redone alone by
``critical_speeds``, so ``certified_result`` never sees the neighbour's crossing), and the
boundary must still equal the exact reference. This is a white-box test of the guard: it
watches ``certified_result`` in the module's namespace to see that the refusal came from
the continuation's own checks and not from the later count check.
"""

from __future__ import annotations

import numpy as np
import pytest
from reference_crossings import fold_value, reference_crossings, state_matrix

import brakectl
from brakectl.stability import boundary

RANGE = (0.01, 1e4)
RTOL = 2e-12  # 1e-5 past the fold the float model's roots are 6.3e-13 from the exact ones


def _mode_shape(point: dict, speed: float, omega: float) -> np.ndarray:
    """Displacement part of the reference state matrix's eigenvector nearest ``i omega``."""
    lam, vec = np.linalg.eig(state_matrix(point, "four_contact", speed))
    k = int(np.argmin(np.abs(lam - 1j * omega)))
    assert abs(lam[k] - 1j * omega) <= 1e-9 * omega  # the reference is a crossing
    return vec[:2, k]


@pytest.fixture
def near_fold(spec):
    k_fold = fold_value(spec.TABLE1, "four_contact", "k", 2.0e5, 3.0e5)[1]
    k = k_fold * (1 + 1e-5)
    point = dict(spec.TABLE1, k=float(k))
    ref = reference_crossings(point, "four_contact", *RANGE)
    assert len(ref) == 2  # two crossings close together, just past the fold
    assert ref[1].speed / ref[0].speed < 1.05
    return k, point, ref


def test_a_newton_jump_to_the_neighbour_crossing_is_refused(near_fold, monkeypatch):
    k, point, ref = near_fold
    first, second = ref
    real_solver = boundary.continuation_solver
    planted = []

    def jumping_solver(n, length):
        solve = real_solver(n, length)

        def run(x0, params, guesses):
            X = np.array(solve(x0, params, guesses))
            if abs(guesses[0, 0] - first.speed) < 0.5 * (second.speed - first.speed):
                v = _mode_shape(point, second.speed, second.omega)
                big = int(np.argmax(np.abs(X[2 : 2 + n, 0] + 1j * X[2 + n :, 0])))
                v = v / v[big]  # the continuation's normalisation, v_big = 1
                X[:, 0] = np.r_[second.speed, second.omega, v.real, v.imag]
                planted.append(second.speed)
            return X

        return run

    seen = []
    real_certified = boundary.certified_result

    def watched(family, crossings, *args, **kwargs):
        seen.append([c.speed for c in crossings])
        return real_certified(family, crossings, *args, **kwargs)

    monkeypatch.setattr(boundary, "continuation_solver", jumping_solver)
    monkeypatch.setattr(boundary, "certified_result", watched)
    b = boundary.stability_boundary(brakectl.preset("paper"), "k", [k], RANGE, progress=False)
    assert planted == [second.speed]  # the jump was planted in the first bracket's run
    # refused by the continuation itself (the member is then redone alone by
    # critical_speeds): the neighbour's crossing never reaches the count check
    assert seen == [], seen
    (r,) = b.results
    assert len(r.crossings) == 2, r.summary
    for c, e in zip(r.crossings, ref, strict=True):
        assert abs(c.speed - e.speed) <= RTOL * e.speed, (c.speed, e.speed)
        assert c.direction == e.direction
        assert c.frequency_hz == pytest.approx(e.frequency_hz, rel=RTOL)


def test_the_planted_jump_passes_every_check_but_the_bracket(near_fold):
    """The planted answer is a genuine crossing of the member: residual, eigenvalue and the
    sign change of D3 across it hold, so only its bracket can refuse it."""
    from brakectl.stability.engines.crossing import crossing_residual, residual_scale
    from brakectl.stability.engines.hurwitz import family_arrays, hurwitz_numerator, polyval

    k, point, ref = near_fold
    second = ref[1]
    fam = brakectl.brake_family(brakectl.preset("paper").with_value("k", k)).dense()
    mats = family_arrays([fam])
    v = _mode_shape(point, second.speed, second.omega)
    s, w = np.array([second.speed]), np.array([second.omega])
    assert crossing_residual(mats, s, w, v[None], residual_scale(mats, s, w))[0] <= 1e-13
    P = hurwitz_numerator([fam])
    d = 1e-6 * second.speed
    sides = polyval(P, np.array([[second.speed - d, second.speed + d]]))[0]
    assert sides[0] * sides[1] < 0
