"""Poles through the origin: a gyroscopic pair at once, and a real pole alone (issue 17, 6).

References, all in closed form and independent of brakectl:

* The isotropic rotor in rotating coordinates, ``M = 2 I, C0 = 3 I, G = 4 J, K0 = 800 I,
  K2 = -2 I`` (``J`` the rotation by 90 degrees): in the complex coordinate ``z = x + i y``
  (``J`` acts as ``i``) its characteristic polynomial is ``p(lambda) conj(p)(lambda)`` with
  ``p = 2 lambda^2 + (3 + 4 i s) lambda + k(s)``, ``k(s) = 800 - 2 s^2``. ``det K(s) = k(s)^2``
  vanishes (touching zero, so its sign cannot tell) at exactly ``s = 20``, where each factor
  has the root 0: a conjugate pair through the origin (Kelvin-Tait-Chetaev: the gyroscopic
  pair that a stiffness going negative destabilises despite the damping). The small root is
  ``lambda ~ -k(s) / (3 + 4 i s)``, so ``Re lambda`` has the sign of ``-k(s)``, the constant
  coefficient of ``p``: stable below 20, both poles unstable above; ``d lambda / d s = -k'(20)
  / (3 + 80 i) = 80 / (3 + 80 i)``, growth slope ``240 / 6409``. The counts at the range ends
  are those of ``numpy.roots`` of ``p``, twice (``p`` and its conjugate).
* The same rotor with ``K0 = -800 I, K2 = 2 I`` (stiffening): the pair comes back, stabilising,
  slope ``-240 / 6409``.
* A non-gyroscopic divergence: ``M = I, C0 = diag(1, 2), K0 = diag(100, 400), K2 = diag(0, -1)``
  mixed by a rotation (a congruence: same eigenvalues): ``det K = 100 (400 - s^2)`` has a
  simple zero at 20, where the constant coefficient ``det K / det M`` of the characteristic
  polynomial changes sign: one real pole through 0; from ``lambda^2 + 2 lambda + 400 - s^2 =
  0``, ``d lambda / d s = 2 s / 2 = 20`` there.
* The rotor hidden in a 6-DOF family with 4 damped oscillators by a random congruence, as
  :func:`brakectl.hidden_brakes` hides brakes: ``det(T^T Q T) = det(T)^2 det Q``, the same
  eigenvalues, found by the interval scan (``method="auto"``, more than 2 DOFs).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import brakectl
from brakectl.models.family import MATRICES

J = np.array([[0.0, -1.0], [1.0, 0.0]])
I2 = np.eye(2)
Z2 = np.zeros((2, 2))
RANGE = (1.0, 100.0)
SLOPE = 240 / 6409  # Re 80 / (3 + 80 i)


def rotor(stiffening: bool = False) -> dict:
    sign = -1.0 if stiffening else 1.0
    return {"M": 2 * I2, "C0": 3 * I2, "C1": Z2, "G": 4 * J, "K0": sign * 800 * I2,
            "K2": -sign * 2 * I2}


def rotor_unstable(s: float, stiffening: bool = False) -> int:
    """Unstable poles of the rotor at speed ``s``: roots of ``p`` and of its conjugate."""
    k = (-1 if stiffening else 1) * (800 - 2 * s * s)
    return 2 * int(np.sum(np.roots([2, 3 + 4j * s, k]).real > 0))


def hidden(blocks: dict, n_extra: int, seed: int) -> brakectl.SpeedFamily:
    """``blocks`` and ``n_extra`` damped oscillators (5-50 Hz), mixed by a congruence."""
    rng = np.random.default_rng(seed)
    w = 2 * math.pi * rng.uniform(5, 50, n_extra)
    zeta = rng.uniform(0.02, 0.2, n_extra)
    m = rng.uniform(0.5, 5, n_extra)
    extra = {"M": np.diag(m), "C0": np.diag(2 * zeta * m * w), "K0": np.diag(m * w**2)}
    nb = blocks["M"].shape[0]
    n = nb + n_extra
    P = np.eye(n)[rng.permutation(n)]
    T = P.T @ (np.eye(n) + 0.3 * rng.standard_normal((n, n)) / math.sqrt(n))
    mats = {}
    for key in MATRICES:
        X = np.zeros((n, n))
        X[:nb, :nb] = blocks.get(key, 0.0)
        X[nb:, nb:] = extra.get(key, 0.0)
        mats[key] = T.T @ X @ T
    mats["M"] = 0.5 * (mats["M"] + mats["M"].T)
    return brakectl.SpeedFamily(**mats)


@pytest.mark.parametrize("method", ["hurwitz", "scan"])
@pytest.mark.parametrize("stiffening", [False, True], ids=["softening", "stiffening"])
def test_rotor_pair_through_the_origin_is_certified(method, stiffening):
    cs = brakectl.critical_speeds(brakectl.SpeedFamily(**rotor(stiffening)), RANGE,
                                  method=method)
    assert cs.method == method
    (c,) = cs.crossings
    assert abs(c.speed - 20.0) <= 1e-15 * 20  # measured: exact on both paths
    assert c.frequency_hz == 0.0 and c.poles == 2
    assert c.direction == ("stabilising" if stiffening else "destabilising")
    assert c.growth_slope == pytest.approx(-SLOPE if stiffening else SLOPE, rel=2e-13)  # 7.6e-14
    assert cs.unstable_poles == (rotor_unstable(RANGE[0], stiffening),
                                 rotor_unstable(RANGE[1], stiffening))
    assert cs.unstable_poles == ((2, 0) if stiffening else (0, 2))
    assert cs.critical_speed == (RANGE[0] if stiffening else c.speed)
    # the sign of Re lambda on both sides, from the constant coefficient k(s) of p
    below, above = rotor_unstable(20 - 1e-3, stiffening), rotor_unstable(20 + 1e-3, stiffening)
    assert above - below == (-2 if stiffening else 2)
    assert c.to_dict()["poles"] == 2
    # the summary says that two poles pass through the origin, not a bare "0 Hz"
    assert "0 Hz: 2 poles through the origin together" in cs.summary


@pytest.mark.parametrize("method", ["hurwitz", "scan"])
def test_real_pole_through_zero_alone(method):
    th = 0.3
    R = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    base = {"M": I2, "C0": np.diag([1.0, 2.0]), "C1": Z2, "G": Z2,
            "K0": np.diag([100.0, 400.0]), "K2": np.diag([0.0, -1.0])}
    fam = brakectl.SpeedFamily(**{k: R.T @ X @ R for k, X in base.items()})
    cs = brakectl.critical_speeds(fam, RANGE, method=method)
    (c,) = cs.crossings
    assert abs(c.speed - 20.0) <= 1e-15 * 20  # measured: exact on both paths
    assert c.frequency_hz == 0.0 and c.poles == 1 and c.direction == "destabilising"
    assert c.growth_slope == pytest.approx(20.0, rel=1e-14)  # measured: exact
    assert cs.unstable_poles == (0, 1)
    assert cs.summary == "destabilising at 20 rad/s (0 Hz: a real pole through the origin)"


def test_pair_through_the_origin_inside_a_larger_model_scan():
    fam = hidden(rotor(), 4, seed=1)
    cs = brakectl.critical_speeds(fam, RANGE)
    assert cs.method == "scan" and fam.n == 6
    (c,) = cs.crossings
    assert abs(c.speed - 20.0) <= 1e-14 * 20  # measured 1.4e-15 relative
    assert c.frequency_hz == 0.0 and c.poles == 2 and c.direction == "destabilising"
    assert c.growth_slope == pytest.approx(SLOPE, rel=2e-13)  # measured 7.4e-14
    assert cs.unstable_poles == (0, 2)


@pytest.mark.parametrize("method", ["hurwitz", "scan"])
@pytest.mark.parametrize("anisotropy", [1e-6, 1e-8, 1e-12])
def test_nearly_isotropic_rotor(method, anisotropy):
    """``K0 = 800 diag(1, 1 + e)``: ``det K = (800 - 2 s^2)(800 (1 + e) - 2 s^2)`` has simple
    zeros at ``s1 = 20`` and ``s2 = 20 sqrt(1 + e)``, a real pole through 0 at each (the
    classic unstable window of an anisotropic rotor). Apart they are two divergences; closer
    than resolved (``e = 1e-12``: 5e-13 relative) one event of two poles between them."""
    fam = brakectl.SpeedFamily(**{**rotor(), "K0": 800 * np.diag([1.0, 1.0 + anisotropy])})
    s1, s2 = 20.0, 20.0 * math.sqrt(1.0 + anisotropy)
    cs = brakectl.critical_speeds(fam, RANGE, method=method)
    assert cs.unstable_poles == (0, 2)
    if anisotropy > 1e-11:
        assert [c.poles for c in cs.crossings] == [1, 1]
        for c, ref in zip(cs.crossings, (s1, s2), strict=True):
            assert abs(c.speed - ref) <= 1e-15 * ref and c.direction == "destabilising"
    else:
        (c,) = cs.crossings
        assert c.poles == 2 and c.frequency_hz == 0.0 and c.direction == "destabilising"
        assert s1 <= c.speed <= s2


def test_rotor_pair_in_its_first_order_form():
    """The same rotor as a first-order family (``StateFamily``, as a closed loop is): the zeros
    of ``det A(s)`` are 20 twice, the same event on the first-order scan."""
    from brakectl.models.state_family import first_order

    cs = brakectl.critical_speeds(first_order(brakectl.SpeedFamily(**rotor())), RANGE)
    (c,) = cs.crossings
    assert abs(c.speed - 20.0) <= 1e-15 * 20  # measured 2e-16 relative
    assert c.frequency_hz == 0.0 and c.poles == 2 and c.direction == "destabilising"
    assert c.growth_slope == pytest.approx(SLOPE, rel=2e-13)
    assert cs.unstable_poles == (0, 2)
