"""The critical friction of large in-band modal families (issue 19): ``critical_values(family,
"friction", range, speed=S)`` on :func:`brakectl.hidden_brakes` with ``friction_factor=True``.

References:

* the crossings: each hidden brake's own critical friction coefficients, the real roots of
  its Hurwitz determinant ``D3(mu)`` in exact rational arithmetic (``exact_sweep``: the
  four-contact brake of docs/model.md typed with Fractions, which imports nothing of
  brakectl; ``D3`` a polynomial of degree 6 in ``mu``, interpolated exactly and checked at
  one more point, roots by a Sturm sequence), divided by the brake's drawn ``mu``
  (``friction = f`` is the family with every brake's ``mu`` times ``f``; the extra modes do
  not depend on it and are stable, ``hidden_brakes`` docstring); the unstable counts at the
  range ends: the sum of the brakes' (numpy eigenvalues of each spec-typed 4x4 state matrix,
  ``reference_crossings.unstable_count``);
* the sweep's family (second order in the engine variable): numpy's state matrix of the
  model at the value (``with_value``), assembled here from the quadratic matrices.
"""

from __future__ import annotations

import dataclasses
from fractions import Fraction

import numpy as np
import pytest
from exact_sweep import (
    exact_quartic,
    hurwitz_d3,
    lagrange,
    peval,
    real_roots,
    routh_unstable,
    trim,
)
from reference_crossings import unstable_count

import brakectl
from brakectl.models.sweep import sweep
from brakectl.stability.certification import CertificationError

RTOL = 1e-9  # the accuracy for every crossing
FRICTION_RANGE = (0.05, 3.3)  # times the drawn mu (0.2..0.6): mu stays in 0..2


def family(n_brakes, n_extra, seed, **kw):
    return brakectl.hidden_brakes(n_brakes, n_extra, seed=seed, friction_factor=True, **kw)


def mu_crossings(values: dict, lo: float, hi: float, speed: float):
    """``[(mu, signed poles)]``: the roots of the brake's ``D3(mu)`` in ``(lo, hi)`` with a
    pair on the axis (``a1 / a3 > 0``), each with the exact Routh count's change across it."""
    S = Fraction(speed)

    def quartic(m):
        return exact_quartic(values | {"mu": m}, S)

    xs = [Fraction(i, 8) for i in range(8)]  # degree 6: the eighth node checks the degree
    p = lagrange(xs, [hurwitz_d3(quartic(x)) for x in xs])
    assert p[-1] == 0 and peval(p, Fraction(7, 3)) == hurwitz_d3(quartic(Fraction(7, 3)))
    out = []
    for root in real_roots(trim(p), Fraction(lo), Fraction(hi)):
        a = quartic(root)
        if a[1] / a[3] <= 0:
            continue
        step = Fraction(1, 10**9) * root
        out.append((float(root), routh_unstable(quartic(root + step))
                    - routh_unstable(quartic(root - step))))
    return out


def brakes_reference(brakes, lo, hi, speed):
    """The brakes' critical friction factors (sorted) with their signed pole counts, and the
    unstable counts at ``lo``, ``hi``."""
    found = []
    for p in brakes:
        mu = p.brake.mu
        for value, signed in mu_crossings(dataclasses.asdict(p.brake), lo * mu, hi * mu, speed):
            found.append((value / mu, signed))
    ends = tuple(sum(unstable_count(dataclasses.asdict(p.brake) | {"mu": f * p.brake.mu},
                                    p.model, speed) for p in brakes) for f in (lo, hi))
    return sorted(found), ends


def state_matrix(fam, speed) -> np.ndarray:
    """``[[0, I], [-M^-1 K, -M^-1 C]]`` from the family's quadratic matrices (numpy)."""
    d = fam.dense()
    C = d.C0 + d.C1 / speed + speed * d.G + speed**2 * d.C2
    K = d.Km1 / speed + d.K0 + speed * d.K1 + speed**2 * d.K2
    n = d.n
    return np.block([[np.zeros((n, n)), np.eye(n)],
                     [-np.linalg.solve(d.M, K), -np.linalg.solve(d.M, C)]])


def test_a_squared_factor_is_swept_by_its_exact_terms():
    """The friction enters each brake linearly and squared: the sweep's family is quadratic in
    the value, exact (no fit), at every value, not only at the fitted ones; and it stays a
    second-order family (``M`` the model's), not a first-order one of twice the size."""
    fam, _ = family(2, 10, seed=3)
    sw = sweep(fam, "friction", FRICTION_RANGE, speed=12.0)
    assert sw.dependence == "polynomial"
    assert isinstance(sw.family, brakectl.SpeedFamily) and sw.family.n == fam.n
    assert np.array_equal(sw.family.M, fam.dense().M)
    for f in (0.05, 0.41, 1.234, 2.9, 3.3):
        want = state_matrix(fam.with_value("friction", f), 12.0)
        got = sw.family.state_matrix(float(sw.variable_of(f)))
        # achieved: 3e-15 of the largest entry
        assert np.abs(got - want).max() <= 1e-14 * np.abs(want).max(), f


def test_a_high_frequency_model_is_not_mistaken_for_a_free_one():
    """Extra modes at 10..20 kHz: ``M^-1 K`` of the first-order family reaches ``(2 pi 20
    kHz)^2 = 1.6e10`` beside its identity block; the rigid-body test (relative to the largest
    singular value) refused it as "rigid-body modes" before it ran on the balanced family."""
    fam, brakes = family(2, 10, seed=3, extra_hz=(1e4, 2e4))
    speed = 30.0
    ref, ends = brakes_reference(brakes, *FRICTION_RANGE, speed)
    assert len(ref) == 1 and ends == (0, 2)
    res = brakectl.critical_values(fam, "friction", FRICTION_RANGE, speed=speed)
    assert [c.signed_poles for c in res.crossings] == [s for _, s in ref]
    for c, (value, _) in zip(res.crossings, ref, strict=True):
        # achieved: 9.3e-14 relative (1.1e-10 when the sweep was first order: the 20 kHz
        # modes' M^-1 K beside its identity block)
        assert abs(c.value - value) <= RTOL * value
    assert tuple(res.unstable_poles) == ends


def test_a_free_mode_is_still_refused_in_a_friction_sweep():
    """A DOF without stiffness (a true null vector of every term) stays refused after the
    balancing (a similarity keeps null vectors)."""
    M = np.eye(3)
    K0 = np.diag([0.0, 4e8, 9e8])  # q1 free
    C0 = np.diag([1.0, 2.0, 3.0])
    C1 = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 50.0], [0.0, -50.0, 0.0]])
    K1 = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1e6], [0.0, -1e6, 0.0]])
    fam = brakectl.SpeedFamily.from_terms({"M": M, "C0": C0, "K0": K0},
                                          {"friction": {"C1": C1, "K1": K1}})
    with pytest.raises(CertificationError, match="1 rigid-body mode"):
        brakectl.critical_values(fam, "friction", (0.5, 1.0), speed=10.0)


@pytest.mark.parametrize("engine", ["scan", "block"])
def test_critical_friction_of_an_in_band_family_is_the_brakes_own(engine, monkeypatch):
    """46 DOF, every extra mode in the band (50 Hz..5 kHz, gyroscopic pairs): the sweep's
    92-state family by the dense interval scan, and by the block scan (its threshold
    lowered below 92 states, as for the 800 states of the issue's 400-DOF family)."""
    from brakectl.stability.engines import block_scan

    if engine == "block":
        monkeypatch.setattr(block_scan, "BLOCK_ABOVE_STATES", 50)
    fam, brakes = family(3, 40, seed=4, speed_range=(1.0, 100.0), frequency_band=(30.0, 5000.0),
                         extra_hz=(50.0, 5000.0), gyroscopic=0.05)
    speed = 15.6  # two of the three brakes cross in friction here
    ref, ends = brakes_reference(brakes, *FRICTION_RANGE, speed)
    assert len(ref) == 2 and {s for _, s in ref} == {-2, 2}  # both directions
    res = brakectl.critical_values(fam, "friction", FRICTION_RANGE, speed=speed)
    assert res.method == engine
    assert [c.signed_poles for c in res.crossings] == [s for _, s in ref]
    for c, (value, _) in zip(res.crossings, ref, strict=True):
        # achieved: 1.5e-14 (scan), 2.1e-14 (block) relative
        assert abs(c.value - value) <= RTOL * value
    assert tuple(res.unstable_poles) == ends


def test_critical_friction_of_a_408_state_family_by_its_second_order_sweep():
    """204 DOF (3 brakes, 198 in-band extra modes), 408 states: above the block engine's
    threshold without lowering it. The friction sweep's family is second order (the brakes'
    friction terms in ``K1, K2, G, C2`` of the engine variable), so the block scan projects
    only the state matrix's lower block row and solves each crossing with the matrix
    rootfinder. Before, the sweep was a first-order family of 408 states, whose crossing
    rootfinder was built from 4 x 408^2 scalar symbols: the same call did not finish in
    120 s (measured, 22 Dec 2026; the 800-state family of issue 19 in 10 min). Reference:
    the brakes' exact rational critical friction (module docstring)."""
    fam, brakes = family(3, 198, seed=19, speed_range=(1.0, 100.0),
                         frequency_band=(30.0, 5000.0), extra_hz=(50.0, 5000.0), gyroscopic=0.05)
    speed = 15.6  # two of the three brakes cross in friction here, one each way
    ref, ends = brakes_reference(brakes, *FRICTION_RANGE, speed)
    assert len(ref) == 2 and {s for _, s in ref} == {-2, 2}
    res = brakectl.critical_values(fam, "friction", FRICTION_RANGE, speed=speed)
    assert res.method == "block" and res.dependence == "polynomial"
    assert isinstance(res.sweep.family, brakectl.SpeedFamily) and res.sweep.family.n == 204
    assert [c.signed_poles for c in res.crossings] == [s for _, s in ref]
    for c, (value, _) in zip(res.crossings, ref, strict=True):
        # achieved: 3.7e-12 and 2.6e-13 relative
        assert abs(c.value - value) <= RTOL * value
    assert tuple(res.unstable_poles) == ends


def test_divergences_of_a_low_rank_factor_are_the_closed_form_roots():
    """A factor in one DOF's stiffness among 60 (``K1, K2`` of rank 1 after a random
    congruence): its divergences come from the pencil of the rank
    (``divergence._low_rank_speeds``), not of the 60 DOFs. Reference: in the hidden
    coordinates that DOF's stiffness is ``1 - 3 f + f^2``, zero at ``f = (3 -+ sqrt 5) / 2``,
    negative between (one real pole in the right half-plane); the congruence ``T^T (.) T``
    keeps every root (``det T^2 > 0``) and the other DOFs are stiff and damped."""
    rng = np.random.default_rng(7)
    n = 60
    T = np.eye(n) + 0.3 * rng.standard_normal((n, n)) / np.sqrt(n)
    e = np.zeros((n, n))
    e[0, 0] = 1.0
    k = np.concatenate([[1.0], rng.uniform(1e3, 1e5, n - 1)])
    c = 0.02 * np.sqrt(k)
    fam = brakectl.SpeedFamily.from_terms(
        {"M": T.T @ T, "C0": T.T @ np.diag(c) @ T, "K0": T.T @ np.diag(k) @ T},
        parameters={"friction": 1.0},
        terms=(("K0", ("friction",), T.T @ (-3 * e) @ T),
               ("K0", ("friction", "friction"), T.T @ e @ T)))
    res = brakectl.critical_values(fam, "friction", FRICTION_RANGE)
    ref = [(3 - np.sqrt(5)) / 2, (3 + np.sqrt(5)) / 2]
    assert [c.frequency_hz for c in res.crossings] == [0.0, 0.0]
    assert [c.direction for c in res.crossings] == ["destabilising", "stabilising"]
    for got, want in zip((c.value for c in res.crossings), ref, strict=True):
        # achieved: 1.2e-12 and 2.2e-13 relative
        assert abs(got - want) <= RTOL * want
    assert tuple(res.unstable_poles) == (0, 0)
