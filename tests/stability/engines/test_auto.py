"""``method="auto"`` between the reduced path and the block scan (review of issue 19, point 4):
the reduced path only when its basis keeps clearly fewer modes than the model (a quarter, or
half when the basis itself is block-scanned).

References:

* the mode count below a cutoff (Sylvester's inertia,
  :func:`brakectl.models.reduction.modes_below`): scipy's generalized symmetric eigenvalues
  ``scipy.linalg.eigh(K, M)`` (LAPACK ``sygvd``, a different algorithm), or the frequencies
  a family is built from (a congruence keeps them);
* the crossings: the hidden 2-DOF brakes' own, from the 50-digit mpmath roots of each brake's
  Hurwitz numerator (``reference_crossings``, which imports nothing of brakectl); the extra
  modes are stable oscillators and the congruence keeps the eigenvalues, so these are the
  family's crossings exactly.
"""

from __future__ import annotations

import json
import math
from types import SimpleNamespace

import numpy as np
import pytest
import scipy.linalg
import scipy.sparse
from reference_crossings import assert_crossings, brakes_reference

import brakectl
from brakectl.cli import main
from brakectl.models.reduction import modes_below, undamped_modes
from brakectl.stability.engines.table import (
    REDUCE_BELOW_SHARE,
    REDUCE_BELOW_SHARE_DENSE_BASIS,
    Problem,
    choose,
)

RTOL = 1e-9  # the accuracy for every crossing


def family(M, K0, K2=None) -> brakectl.SpeedFamily:
    zero = M * 0
    return brakectl.SpeedFamily(M=M, C0=zero, C1=zero, G=zero, K0=K0,
                                K2=zero if K2 is None else K2)


def shifts_between(w) -> list[float]:
    """Shifts halfway between consecutive eigenvalues (and below the lowest, above the
    highest): each is well away from every eigenvalue, so the count is unambiguous."""
    w = np.sort(w)
    mids = 0.5 * (w[:-1] + w[1:])
    return [w[0] - abs(w[0]) - 1.0, *mids[:: max(1, len(mids) // 7)], 2 * abs(w[-1]) + 1.0]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_inertia_count_is_scipys_eigenvalue_count_dense(seed):
    """Random dense pairs, ``M`` SPD, ``K`` SPD or indefinite (negative-stiffness modes) and
    not symmetric (the count is of the symmetric parts, as the modal basis): every shift
    between two of scipy's eigenvalues of ``(sym K, M)`` gives the number below it."""
    rng = np.random.default_rng(seed)
    n = 80
    A, B = rng.standard_normal((2, n, n))
    M = B @ B.T + n * np.eye(n)
    K = A @ A.T - (0.0 if seed == 0 else 20.0) * np.eye(n) + 0.3 * (A - A.T)
    w = scipy.linalg.eigh(0.5 * (K + K.T), M, eigvals_only=True)
    assert seed == 0 or w[0] < 0  # indefinite: some modes below 0 Hz
    fam = family(M, K)
    for shift in shifts_between(w):
        if shift <= 0:
            continue  # a cutoff is a positive frequency
        cutoff = math.sqrt(shift) / (2 * math.pi)
        assert modes_below(fam, cutoff) == int(np.sum(w < shift))


@pytest.mark.parametrize("seed", [0, 1])
def test_the_inertia_count_is_scipys_eigenvalue_count_sparse(seed, monkeypatch):
    """Random sparse banded SPD pairs (CSR): SuperLU's symmetric-mode LU (``perm_r ==
    perm_c``, so ``P A P^T = L U`` with ``U = D L^T`` and the signs of ``diag U`` are the
    inertia) against scipy's dense eigenvalues. The dense ``L D L^T`` fallback is disabled
    here, so the sparse branch is what is checked."""
    rng = np.random.default_rng(seed)
    n = 300

    def spd(scale):
        E = scipy.sparse.diags([rng.standard_normal(n - k) for k in range(1, 4)], [1, 2, 3])
        X = scipy.sparse.diags(rng.uniform(1.0, 2.0, n)) + 0.3 * E
        return (X.T @ X * scale).tocsr()

    M, K = spd(1.0), spd(1e6)
    monkeypatch.setattr(scipy.linalg, "ldl", lambda *a, **k: pytest.fail("dense fallback"))
    w = scipy.linalg.eigh(K.toarray(), M.toarray(), eigvals_only=True)
    fam = family(M, K)
    assert fam.is_sparse
    for shift in shifts_between(w)[1:]:
        assert modes_below(fam, math.sqrt(shift) / (2 * math.pi)) == int(np.sum(w < shift))


def built(n, below, cutoff, seed=0, K2=0.0) -> brakectl.SpeedFamily:
    """``n`` modes, ``below`` of them under ``cutoff`` Hz (log-uniform 10..0.9 cutoff, the rest
    1.1..100 cutoff), mixed by a random congruence ``T^T (.) T`` (which keeps the modes), and
    a speed-stiffening ``K2``."""
    rng = np.random.default_rng(seed)
    f = np.concatenate([np.exp(rng.uniform(math.log(10.0), math.log(0.9 * cutoff), below)),
                        np.exp(rng.uniform(math.log(1.1 * cutoff), math.log(100 * cutoff),
                                           n - below))])
    m = rng.uniform(0.5, 2.0, n)
    T = np.eye(n) + 0.3 * rng.standard_normal((n, n)) / math.sqrt(n)
    k = m * (2 * math.pi * f) ** 2
    return family(T.T @ np.diag(m) @ T, T.T @ np.diag(k) @ T, K2 * (T.T @ np.diag(k) @ T))


@pytest.mark.parametrize(("n", "below", "engine"), [
    (200, 99, "reduced"), (200, 100, "scan"),  # 400 states: the dense scan, whole or reduced
    (250, 62, "reduced"), (250, 63, "block"),  # a 124..126-state basis: the dense scan's
    (450, 112, "reduced"), (450, 150, "block"),  # a third of the modes: still the dense scan's
    (450, 224, "reduced"), (450, 225, "block"),  # above 400 reduced states: the block scan's
])
def test_auto_reduces_below_a_quarter_or_half_of_the_modes(n, below, engine):
    """``n`` DOF with ``below`` modes under the cutoff by construction: the reduced path
    below a quarter of the modes when its basis would be scanned densely (at most 200 modes)
    and the whole model by the block scan (above 400 states); below half when the same
    engine would scan both; else the whole model. A stiffening ``K2`` that puts every mode
    far above the cutoff at 100 rad/s changes nothing: the basis is of ``(sym K0, M)``
    (``undamped_modes``), so is the count."""
    assert (REDUCE_BELOW_SHARE, REDUCE_BELOW_SHARE_DENSE_BASIS) == (0.5, 0.25)
    cutoff = 1000.0
    fam = built(n, below, cutoff, K2=1.0)
    assert undamped_modes(fam, cutoff).count == below  # the construction, by the eigensolver
    assert choose("auto", Problem(fam, 1.0, 100.0, cutoff)).name == engine
    whole = "block" if n > 200 else "scan"
    assert choose("auto", Problem(fam, 1.0, 100.0, None)).name == whole  # no cutoff


def test_a_model_of_at_most_150_dof_is_never_reduced():
    fam = built(150, 10, 1000.0)
    assert choose("auto", Problem(fam, 1.0, 100.0, 1000.0)).name == "scan"  # 300 states


def count_below(fam, cutoff_hz) -> int:
    """scipy's eigenvalues of ``(sym K0, M)`` below the cutoff (the reference count)."""
    d = fam.dense()
    w = scipy.linalg.eigh(0.5 * (d.K0 + d.K0.T), 0.5 * (d.M + d.M.T), eigvals_only=True)
    return int(np.sum(w < (2 * math.pi * cutoff_hz) ** 2))


BAND = (30.0, 5000.0)  # Hz: the in-band family's band, as the F400


@pytest.fixture(scope="module")
def inband():
    """2 brakes + 200 extra modes all in 50..5000 Hz, in gyroscopic pairs (204 DOF, 408
    states: above the block scan's threshold)."""
    return brakectl.hidden_brakes(2, 200, gyroscopic=0.05, seed=19, speed_range=(0.5, 3000.0),
                                  frequency_band=BAND, extra_hz=(50.0, 5000.0))


def test_a_band_over_an_in_band_family_takes_the_block_scan(inband):
    """The review's trap: ``frequency_band=(30, 5000)`` over the in-band family: the cutoff
    (10 kHz) is above every mode, so ``auto`` runs the block scan (it ran the reduced path
    with all 204 modes before), and the result says so. One crossing, on a sub-range (kept
    quick)."""
    band = BAND
    fam, brakes = inband
    assert count_below(fam, 2 * band[1]) == fam.n  # every mode below the cutoff
    lo, hi = 3.0, 10.0
    ref, ends = brakes_reference(brakes, lo, hi)
    res = brakectl.critical_speeds(fam, (lo, hi), frequency_band=band)
    assert res.method == "block" and res.reduction is None
    assert res.to_dict()["method"] == "block"
    # achieved: as the block scan without a band (test_block_scan), within 1e-9
    assert_crossings(res.crossings, ref)
    assert tuple(res.unstable_poles) == ends and len(ref) == 1
    assert tuple(res.unstable_outside_band) == (0, 0)  # the brakes' poles lie in the band


def test_a_band_far_below_the_extra_modes_takes_the_reduced_path():
    """2 brakes + 200 extra modes log-uniform in 10..200 kHz (204 DOF), the default band
    500..8000 Hz: about a sixth of the extras lie below the 16 kHz cutoff, so ``auto`` takes
    the reduced path, on the basis of exactly scipy's count of modes below the cutoff."""
    fam, brakes = brakectl.hidden_brakes(2, 200, seed=5, extra_hz=(1e4, 2e5))
    lo, hi = 1.0, 1e3
    expected = count_below(fam, 16000.0)
    assert expected < fam.n / 2
    ref, ends = brakes_reference(brakes, lo, hi)
    res = brakectl.critical_speeds(fam, (lo, hi), frequency_band=(500.0, 8000.0))
    assert res.method == "reduced" and res.reduction["modes"] == expected
    assert_crossings(res.crossings, ref)
    assert tuple(res.unstable_poles) == ends and len(ref) >= 2


def test_the_cli_says_why_the_cutoff_is_not_used(inband, tmp_path, capsys):
    """``critical-speed --model F --cutoff 10000`` on the in-band family: the block scan runs
    (``"method"`` in the JSON), and one stderr line gives scipy's count of modes below the
    cutoff (all 204) as the reason the modal basis is not used."""
    fam, brakes = inband
    path = tmp_path / "inband.npz"
    np.savez(path, **{k: getattr(fam, k) for k in ("M", "C0", "C1", "G", "K0", "K2")})
    rc = main(["critical-speed", "--model", str(path), "--range", "3:10", "--cutoff", "10000",
               "--json"])
    out, err = capsys.readouterr()
    assert rc == 0 and json.loads(out)["method"] == "block"
    assert_crossings([SimpleNamespace(**c) for c in json.loads(out)["crossings"]],
                     brakes_reference(brakes, 3.0, 10.0)[0])
    assert err.count("\n") == 1
    assert err.startswith("brakectl: note: --cutoff 10000 Hz not used: "
                          f"{count_below(fam, 10000.0)} of the model's 204 undamped modes")


def test_auto_scans_the_whole_model_when_the_reduction_cannot_certify(monkeypatch):
    """REVIEW19b #1: ``auto`` chose the reduced path, which refused ("raise the cutoff")
    where the whole-model engine answers. Now ``auto`` warns and scans the whole model; an
    explicit ``method="reduced"`` still raises. The refusal is forced (a model on which the
    reduced path refuses takes minutes: the review's 400-DOF family, 139 CPU s); the answer is
    checked against the hidden brakes' own Hurwitz crossings."""
    from brakectl.stability.certification import CertificationError
    from brakectl.stability.engines import reduced_scan as module

    def refuse(*args, **kwargs):
        raise CertificationError("the reduced model misses an unstable mode; raise the cutoff")

    monkeypatch.setattr(module, "reduced_scan", refuse)
    fam, brakes = brakectl.hidden_brakes(2, 200, seed=5, extra_hz=(1e4, 2e5))
    lo, hi = 1.0, 1e3
    ref, ends = brakes_reference(brakes, lo, hi)
    with pytest.warns(UserWarning, match=r"the reduced path \(cutoff 16000 Hz\) could not "
                      r"certify this model \(.*raise the cutoff\); the whole model is scanned "
                      r"by method='block' instead"):
        res = brakectl.critical_speeds(fam, (lo, hi), frequency_band=(500.0, 8000.0))
    assert res.method == "block" and res.reduction is None  # 408 states
    assert_crossings(res.crossings, ref)
    assert tuple(res.unstable_poles) == ends
    with pytest.raises(CertificationError, match="raise the cutoff"):
        brakectl.critical_speeds(fam, (lo, hi), frequency_band=(500.0, 8000.0),
                                 method="reduced")
