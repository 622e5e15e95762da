"""The critical friction over a range that starts at 0 or below (the sweep's ``shift != 0``
terms), on a family not built by ``hidden_brakes`` (written by the outside review of issue 19).

Five 2-DOF friction mode-coupling pairs (friction in ``C0``, in ``K0`` affine and squared, and
times the speed in ``K1``) among stable gyroscopic modes, mixed by a random congruence (which
keeps the spectrum). Reference: each pair's own critical friction at 1000 rad/s, the real
roots of the Hurwitz determinant ``D3 = a3 a2 a1 - a4 a1^2 - a0 a3^2`` of
``det(lam^2 M + lam C + K)`` in the friction, computed by sympy on the exact rationals of the
pair's float entries (the reviewer's sympy script, outside brakectl; not in this repository).
Planted in the review: dropping ``shift^2 K_2`` or flipping ``2 shift K_2`` in
``sweep._factor_family`` passed every friction test, whose ranges all start at 0.05.
"""

from __future__ import annotations

import numpy as np
import pytest

import brakectl

J = np.array([[0.0, 1.0], [-1.0, 0.0]])
PAIRS = [  # (w1_hz, w2_hz, zeta, kc, kap, dm, kq, c2s)
    (800, 830, 0.004, 2.0e5, 4687.626210089635, 1.0, -2.0e4, 0.0),
    (2500, 2560, 0.003, 0.0, 11274.370781478143, 0.5, 0.0, 0.00028706077948699953),
    (1100, 1140, 0.004, 1.0e5, 1633.4605569008886, -0.5, 1.0e4, 0.0),
    (3900, 3960, 0.003, 3.0e5, 9277.504277268577, 2.0, -5.0e4, 0.0),
    (2000, 2050, 0.004, 1.0e5, 1563.4529254228398, 0.0, 0.0, 0.0),
]
# sympy, 30 digits (see the module docstring)
REFERENCE = [0.230533623675232746862918834180, 0.823174374135141919302756623755,
             1.18709211103368995595434125358, 1.19495549145890883582282639698,
             2.87975876475227400495522747556]


def family(n_extra: int = 30, seed: int = 1) -> brakectl.SpeedFamily:
    rng = np.random.default_rng(seed)
    n = 2 * len(PAIRS) + n_extra
    Z = {k: np.zeros((n, n)) for k in ("M", "C0", "C2", "G", "K0", "K2", "fC", "fK", "ffK", "fK1")}
    for i, (f1, f2, z, kc, kap, dm, kq, c2s) in enumerate(PAIRS):
        sl, m = slice(2 * i, 2 * i + 2), np.array([1.0, 1.3])
        w = 2 * np.pi * np.array([f1, f2])
        Z["M"][sl, sl] = np.diag(m)
        Z["C0"][sl, sl] = np.diag(2 * z * w * m)
        Z["C2"][sl, sl] = c2s * np.eye(2)
        Z["K0"][sl, sl] = np.diag(w ** 2 * m)
        Z["fC"][sl, sl] = dm * np.diag([1.0, -1.0])
        Z["fK"][sl, sl] = kc * J
        Z["ffK"][sl, sl] = kq * np.diag([1.0, 0.0])
        Z["fK1"][sl, sl] = kap * J
    w = 2 * np.pi * np.exp(rng.uniform(np.log(30.0), np.log(5000.0), n_extra))
    for j in range(0, n_extra, 2):  # stable gyroscopic pairs (Kelvin-Tait-Chetaev)
        sl = slice(2 * len(PAIRS) + j, 2 * len(PAIRS) + j + 2)
        Z["M"][sl, sl] = np.eye(2)
        Z["K0"][sl, sl] = np.diag(w[j:j + 2] ** 2)
        Z["C0"][sl, sl] = np.diag(0.02 * w[j:j + 2])
        Z["G"][sl, sl] = 0.05 * w[j:j + 2].min() / 3000.0 * J
    T = np.linalg.qr(rng.standard_normal((n, n)))[0] @ np.diag(
        np.exp(rng.uniform(-1, 1, n))) @ np.linalg.qr(rng.standard_normal((n, n)))[0]
    X = {k: T.T @ v @ T for k, v in Z.items()}
    base = {"M": 0.5 * (X["M"] + X["M"].T), "C0": X["C0"], "C2": X["C2"],
            "G": 0.5 * (X["G"] - X["G"].T), "K0": X["K0"], "K2": X["K2"]}
    return brakectl.SpeedFamily.from_terms(
        base, {"friction": {"C0": X["fC"], "K0": X["fK"], "K1": X["fK1"]}}, {"friction": 1.0},
        terms=[("K0", ("friction", "friction"), X["ffK"])])


NEGATIVE = -0.230475818103046257621832201844  # the first pair's root of D3 below 0 (sympy)


@pytest.mark.parametrize(("value_range", "below_zero"), [((0.0, 3.0), []),
                                                         ((-0.5, 3.0), [NEGATIVE])])
def test_critical_friction_from_zero_is_the_pairs_own(value_range, below_zero):
    res = brakectl.critical_values(family(), "friction", value_range, speed=1000.0)
    assert [c.direction for c in res.crossings] == (
        ["stabilising"] * len(below_zero) + ["destabilising"] * 5)
    assert tuple(res.unstable_poles) == (2 * len(below_zero), 10)
    # achieved: 4e-12 relative (dense scan, 40 DOF)
    assert [c.value for c in res.crossings] == pytest.approx(below_zero + REFERENCE, rel=1e-11)
