"""Certified crossings of hidden-brake families whose extra modes lie *in* the band (issue 19).

The families (:func:`brakectl.hidden_brakes` with ``extra_hz`` inside ``frequency_band`` and
``gyroscopic > 0``: extra modes in pairs coupled by a skew speed-proportional term, so their
poles move with the speed among the brakes') are small versions of the issue's F400/F1000
(analyses/benchmark_inband.py). References:

* crossings: the union of the hidden brakes' own, from the 50-digit Hurwitz roots of each
  2-DOF brake typed from the model spec (``reference_crossings``, which imports nothing of
  brakectl); unstable counts at the range ends: the sum of the brakes' counts (numpy
  eigenvalues of each spec-typed 2x2 block, ``reference_crossings.unstable_count``); the
  extra modes are stable at every speed (energy argument, ``hidden_brakes`` docstring) and
  the congruence keeps the eigenvalues;
* weakly coupled families (``coupling=0.02``, crossings no longer the brakes'): the dense
  certified scan (``method="scan"``), against ``method="auto"`` and every other scan engine;
* critical friction (``friction_factor=True``): each brake's own critical friction
  coefficient (``critical_values(p, "mu", ...)``, the 2-DOF Hurwitz pencil) divided by its
  ``mu``; the factor itself checked against the spec-typed blocks at a scaled ``mu``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from reference_crossings import brakes_reference, state_matrix

import brakectl
from brakectl.stability.engines.table import ENGINES

RANGE = (1.0, 100.0)  # rad/s
INBAND = {"frequency_band": (30.0, 5000.0), "extra_hz": (50.0, 5000.0), "speed_range": RANGE}
SCAN_ENGINES = [m for m in ("scan", "block") if m in ENGINES]
"""The certified scans of a large family: the dense scan, and the block scan once merged."""
RTOL = 1e-9  # the accuracy for every crossing

FAMILIES = {
    "dense": {"n_brakes": 3, "n_extra": 24, "seed": 4, "gyroscopic": 0.05},
    "sparse": {"n_brakes": 2, "n_extra": 40, "seed": 5, "gyroscopic": 0.05, "sparse": True},
    "fast-extras": {"n_brakes": 2, "n_extra": 20, "seed": 2, "gyroscopic": 0.2},
}
"""58, 44 and 24 DOF; ``gyroscopic=0.2``: extra poles moving four times as fast."""


def build(kwargs):
    args = dict(kwargs)
    return brakectl.hidden_brakes(args.pop("n_brakes"), args.pop("n_extra"), **INBAND, **args)


def assert_same_crossings(found, ref_speeds, ref_omegas=None):
    assert len(found) == len(ref_speeds), [c.speed for c in found]
    for c, s in zip(found, ref_speeds, strict=True):
        assert abs(c.speed - s) <= RTOL * s, (c.speed, s)
    for c, w in zip(found, ref_omegas if ref_omegas is not None else (), strict=False):
        assert abs(2 * np.pi * c.frequency_hz - w) <= RTOL * w, (c.frequency_hz, w)


@pytest.fixture(scope="module", params=list(FAMILIES), ids=list(FAMILIES))
def inband(request):
    fam, brakes = build(FAMILIES[request.param])
    return fam, brakes, brakes_reference(brakes, *RANGE)


def test_extra_modes_lie_in_the_band_and_move_with_the_speed(inband):
    """The family is in-band: most of its poles lie in 30 Hz..5 kHz (not above it, as with
    the default ``extra_hz``), and they move with the speed (the gyroscopic pairs)."""
    fam, _, _ = inband
    p1, p2 = (np.linalg.eigvals(fam.dense().state_matrix(s)) for s in RANGE)
    f = np.abs(p1.imag) / (2 * np.pi)
    assert np.mean((f >= 30.0) & (f <= 5000.0)) > 0.9
    assert np.abs(np.sort(np.abs(p2)) - np.sort(np.abs(p1))).max() > 1.0  # rad/s


def test_auto_finds_the_hidden_brakes_crossings(inband):
    fam, _, (ref, ends) = inband
    res = brakectl.critical_speeds(fam, RANGE)
    assert len(ref) >= 2
    # achieved: about 1e-13 relative in speed and frequency (rounding of the congruence)
    assert_same_crossings(res.crossings, [c.speed for c in ref], [c.omega for c in ref])
    assert [c.direction for c in res.crossings] == [c.direction for c in ref]
    assert tuple(res.unstable_poles) == ends
    assert ends[0] != ends[1]


@pytest.mark.parametrize("method", SCAN_ENGINES)
def test_every_scan_engine_finds_them(inband, method):
    fam, _, (ref, ends) = inband
    res = brakectl.critical_speeds(fam, RANGE, method=method)
    assert res.method == method
    assert_same_crossings(res.crossings, [c.speed for c in ref], [c.omega for c in ref])
    assert tuple(res.unstable_poles) == ends


def test_a_sub_range_has_the_counts_of_its_ends():
    """A range whose ends lie between crossings: the counts there are the brakes' sums."""
    fam, brakes = build(FAMILIES["dense"])
    lo, hi = 10.0, 40.0
    ref, ends = brakes_reference(brakes, lo, hi)
    res = brakectl.critical_speeds(fam, (lo, hi))
    assert_same_crossings(res.crossings, [c.speed for c in ref])
    assert tuple(res.unstable_poles) == ends and ends[0] > 0  # unstable already at lo


# -- weakly coupled: the dense certified scan is the reference --------------------------------


@pytest.fixture(scope="module")
def coupled():
    kw = {"n_brakes": 2, "n_extra": 30, "seed": 3, "gyroscopic": 0.05}
    fam, brakes = build({**kw, "coupling": 0.02})
    scan = brakectl.critical_speeds(fam, RANGE, method="scan")
    return fam, brakes, scan


def test_weak_coupling_moves_the_crossings(coupled):
    """Not the brakes' crossings any more (so the scan is the reference), but near them."""
    _, brakes, scan = coupled
    ref, ends = brakes_reference(brakes, *RANGE)
    assert len(scan.crossings) == len(ref) == 2
    rel = [abs(c.speed - r.speed) / r.speed for c, r in zip(scan.crossings, ref, strict=True)]
    assert max(rel) > 1e-4 and max(rel) < 0.05
    assert tuple(scan.unstable_poles) == ends


@pytest.mark.parametrize("method", ["auto", *(m for m in SCAN_ENGINES if m != "scan")])
def test_weakly_coupled_family_against_the_dense_scan(coupled, method):
    fam, _, scan = coupled
    res = brakectl.critical_speeds(fam, RANGE, method=method)
    assert_same_crossings(res.crossings, [c.speed for c in scan.crossings],
                          [2 * np.pi * c.frequency_hz for c in scan.crossings])
    assert tuple(res.unstable_poles) == tuple(scan.unstable_poles)


# -- critical friction ------------------------------------------------------------------------

FRICTION_SPEED = 15.6  # rad/s: two of the brakes of FAMILIES["dense"] cross in friction
FRICTION_RANGE = (0.05, 3.3)  # times the drawn mu (0.46..0.58): mu stays in 0..2


@pytest.fixture(scope="module")
def friction_family():
    return build({**FAMILIES["dense"], "friction_factor": True})


def test_friction_factor_scales_every_brakes_mu(friction_family):
    """At ``friction = f`` the family's poles are the spec-typed brakes' at ``f mu`` (plus
    the extra modes, which do not depend on it); at ``f = 1`` the matrices are the plain
    family's."""
    fam, brakes = friction_family
    plain, same = build(FAMILIES["dense"])
    assert same == brakes
    for key in ("M", "C0", "C1", "G", "K0"):
        a, b = getattr(fam, key), getattr(plain, key)
        # achieved: about 2e-16 (the friction terms mixed apart from the rest)
        assert np.abs(a - b).max() <= 1e-14 * np.abs(b).max(), key
    for f in (0.3, 1.7):
        p = np.linalg.eigvals(fam.with_value("friction", f).state_matrix(FRICTION_SPEED))
        for q in brakes:
            values = dataclasses.asdict(q.brake) | {"mu": f * q.brake.mu}
            for z in np.linalg.eigvals(state_matrix(values, q.model, FRICTION_SPEED)):
                # achieved: about 1e-13 relative
                assert np.abs(p - z).min() <= 1e-10 * abs(z), (f, z)


def test_critical_friction_is_the_brakes_own(friction_family):
    fam, brakes = friction_family
    lo, hi = FRICTION_RANGE
    own = [(brakectl.critical_values(p, "mu", (lo * p.brake.mu, hi * p.brake.mu),
                                     speed=FRICTION_SPEED), p.brake.mu) for p in brakes]
    assert all(r.method == "hurwitz" for r, _ in own)
    ref = sorted((c.value / mu, c.signed_poles) for r, mu in own for c in r.crossings)
    ends = tuple(sum(r.unstable_poles[i] for r, _ in own) for i in (0, 1))
    assert len(ref) == 2 and {s for _, s in ref} == {-2, 2}  # both directions
    res = brakectl.critical_values(fam, "friction", FRICTION_RANGE, speed=FRICTION_SPEED)
    assert len(res.crossings) == len(ref)
    for c, (value, signed) in zip(res.crossings, ref, strict=True):
        # achieved: 2.6e-14 relative (the sweep's exact quadratic family of the factor's own
        # terms; 2.4e-9 when it was a Laurent fit with a spurious 1/friction term)
        assert abs(c.value - value) <= RTOL * value, (c.value, value)
        assert c.signed_poles == signed
    assert tuple(res.unstable_poles) == ends
