"""The certified scan on large families against independent references.

* Hidden brake copies (``hidden_blocks``): several 2-DOF brakes with different parameters
  and strongly damped modes, mixed by one random congruence; the crossings must be the
  union of the blocks' exact crossings (mpmath Hurwitz reference, ``reference_crossings``),
  the unstable counts at the range ends the sum of the blocks' counts.
* ``disk_brake100`` (NLEVP): the unstable-pole count at the range ends from the QZ
  eigenvalues of the companion pencil (scipy, not the package's state matrix).
* A model with an undamped mode (an eigenvalue on the axis at every speed): no
  certificate can hold, so ``CertificationError``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import scipy.io
import scipy.linalg
from conftest import TABLE1 as SPEC_TABLE1
from hidden_blocks import hidden_family
from reference_crossings import reference_crossings, state_matrix, unstable_count
from test_critical_speed import ONE, TWO, params_of

import brakectl
from brakectl.stability.critical_speed import CertificationError, critical_speeds

DISK_BRAKE = Path("/work/shared/data/nlevp/disk_brake100.mat")
BLOCKS = [p.values for p in TWO[:2] + ONE[:1]]


def pencil_unstable(family, s) -> int:
    """Unstable eigenvalues of ``lambda [[I, 0], [0, M]] - [[0, I], [-K, -C]]`` (QZ)."""
    n = family.n
    M, C, K = (np.asarray(x) for x in family.matrices(s))
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-K, -C]])
    B = scipy.linalg.block_diag(np.eye(n), M)
    w = scipy.linalg.eigvals(A, B)
    return int(np.sum(w[np.isfinite(w)].real > 0))


def test_hidden_brake_copies_have_the_blocks_exact_crossings():
    lo, hi = 5.0, 1e4
    family = hidden_family([params_of(v, m) for v, m in BLOCKS], n_damped=8, seed=3)
    # achieved: about 1e-12 relative (the blocks' roots, mixed by T)
    assert_blocks_crossings(family, BLOCKS, lo, hi, at_least=4)  # both directions


def assert_blocks_crossings(family, blocks, lo, hi, at_least):
    """The scan's crossings of ``family`` are the union of the blocks' exact crossings
    (speed to 1e-10, frequency to 1e-9 relative), its end counts the sum of theirs."""
    ref = sorted((c for v, m in blocks for c in reference_crossings(v, m, lo, hi)),
                 key=lambda c: c.speed)
    assert len(ref) >= at_least
    result = critical_speeds(family, (lo, hi))
    assert result.method == "scan"
    assert len(result.crossings) == len(ref), result.summary
    for c, r in zip(result.crossings, ref, strict=True):
        assert c.speed == pytest.approx(r.speed, rel=1e-10)
        assert c.direction == r.direction
        assert c.frequency_hz == pytest.approx(r.frequency_hz, rel=1e-9)
    assert result.unstable_poles == (sum(unstable_count(v, m, lo) for v, m in blocks),
                                     sum(unstable_count(v, m, hi) for v, m in blocks))


def test_an_undamped_mode_cannot_be_certified():
    """An eigenvalue on the axis at every speed: no interval certificate can hold."""
    family = hidden_family([params_of(*BLOCKS[0])], n_damped=2, seed=4, undamped=300.0)
    with pytest.raises(CertificationError):
        critical_speeds(family, (5.0, 50.0))


@pytest.mark.skipif(not DISK_BRAKE.exists(), reason="NLEVP disk_brake100 not available")
def test_disk_brake100_is_unstable_throughout_2pi_8pi():
    d = scipy.io.loadmat(DISK_BRAKE)
    n = d["M"].shape[0]
    family = brakectl.SpeedFamily(M=d["M"], C0=d["D1"], C1=d["DR"], G=d["DG"],
                                  K0=d["K1"] + d["KR"], K2=np.zeros((n, n)),
                                  dofs=tuple(f"q{i}" for i in range(n)))
    lo, hi = 2 * math.pi, 8 * math.pi
    result = critical_speeds(family, (lo, hi))
    assert result.crossings == ()
    assert result.unstable_poles == (pencil_unstable(family, lo), pencil_unstable(family, hi))
    assert result.unstable_poles == (2, 2)


def block_poles(values, model, s) -> np.ndarray:
    """Poles of one typed 2-DOF block (numpy eigvals of the reference state matrix)."""
    return np.linalg.eigvals(state_matrix(values, model, s))


def test_frequency_band_keeps_the_blocks_crossings_in_the_band():
    lo, hi = 5.0, 1e4
    family = hidden_family([params_of(v, m) for v, m in BLOCKS], n_damped=8, seed=3)
    ref = sorted((c for v, m in BLOCKS for c in reference_crossings(v, m, lo, hi)),
                 key=lambda c: c.speed)
    band = (min(c.frequency_hz for c in ref) - 1.0, max(c.frequency_hz for c in ref) - 1.0)
    result = critical_speeds(family, (lo, hi), frequency_band=band)
    expected = [c for c in ref if band[0] <= c.frequency_hz <= band[1]]
    assert 0 < len(expected) < len(ref)  # the band leaves out at least one crossing
    assert [c.speed for c in result.crossings] == pytest.approx([c.speed for c in expected],
                                                                 rel=1e-10)
    for k, s in enumerate((lo, hi)):
        # reference: the blocks' own poles (the damped modes are stable)
        p = np.concatenate([block_poles(v, m, s) for v, m in BLOCKS])
        inside = (np.abs(p.imag) / (2 * math.pi) >= band[0]) & (
            np.abs(p.imag) / (2 * math.pi) <= band[1])
        assert result.unstable_poles[k] == int(np.sum((p.real > 0) & inside))
        assert result.unstable_outside_band[k] == int(np.sum((p.real > 0) & ~inside))
    d = result.to_dict()
    assert d["frequency_band"] == list(band) and "unstable_outside_band" in d


@pytest.mark.parametrize(("band", "n"), [("1000:1800", 1), ("2000:16000", 0)])
def test_cli_band_on_the_paper_brake(band, n, capsys):
    """The paper's crossing (6.658 rad/s, model spec) is at 1742.5 Hz (exact reference)."""
    from brakectl.cli import main

    ref = reference_crossings(SPEC_TABLE1, "four_contact", 0.01, 1e4)
    assert 1000 < ref[0].frequency_hz < 1800
    assert main(["critical-speed", "--band", band, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["crossings"]) == n
    assert out["frequency_band"] == [float(x) for x in band.split(":")]


@pytest.mark.parametrize("band", ["5:1", "a:b", "-1:10", "1000"])
def test_cli_bad_band_is_one_line_and_exit_2(band, capsys):
    from brakectl.cli import main

    assert main(["critical-speed", "--band", band]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--band" in err[0]


@pytest.mark.parametrize("n_damped", [4, 30])  # 10 DOFs: SX rootfinder; 36 DOFs: MX
def test_crossing_solver_of_either_symbol_kind_finds_the_blocks_exact_crossing(n_damped):
    """``solve_crossing`` from a seed 1 % off lands on the mpmath Hurwitz crossing of a block
    hidden in a congruence-mixed family, with the SX graph (small n) and the MX graph (large n).
    """
    from brakectl.stability.engines.crossing import SX_MAX_N, solve_crossing

    family = hidden_family([params_of(v, m) for v, m in BLOCKS], n_damped=n_damped, seed=3)
    assert (family.n <= SX_MAX_N) == (n_damped == 4)
    ref = [c for v, m in BLOCKS for c in reference_crossings(v, m, 5.0, 1e4)]
    for r in ref[:2]:
        sol = solve_crossing(family, 1.01 * r.speed, 0.99 * r.omega)
        assert sol is not None
        # achieved: up to 6e-13 relative in speed and frequency at both sizes
        assert sol.speed == pytest.approx(r.speed, rel=2e-12)
        assert sol.omega == pytest.approx(r.omega, rel=2e-12)
def test_first_order_family_under_a_state_similarity_has_the_blocks_crossings():
    """The certified scan's first-order path (full blocks ``A1, A2, A3``): the exact
    first-order form of hidden brake copies, mixed by a state-space similarity
    ``T^-1 A_k T`` (velocities scaled, then a random orthogonal ``Q``: no block structure is
    left), keeps the blocks' exact crossings (mpmath Hurwitz reference,
    ``reference_crossings``)."""
    from brakectl.models.state_family import StateFamily, first_order

    lo, hi = 5.0, 1e4
    blocks = BLOCKS[:2]
    base = first_order(hidden_family([params_of(v, m) for v, m in blocks], n_damped=2,
                                     seed=5))
    # velocities scaled by a typical frequency first, then an orthogonal mix: mixing
    # positions and velocities (scales 1 and omega ~ 1e4) as they are makes A(s) so badly
    # scaled that the rounding of T^-1 A T alone moves the crossings by ~1e-6
    n = base.n // 2
    w0 = math.sqrt(np.linalg.norm(base.A0[n:, :n], 2))
    D = np.diag(np.r_[np.ones(n), np.full(n, w0)])
    Q, _ = np.linalg.qr(np.random.default_rng(7).standard_normal((base.n, base.n)))
    T, Tinv = D @ Q, Q.T @ np.diag(1 / np.diag(D))
    family = StateFamily(*(Tinv @ A @ T for A in base.terms), states=base.states)
    assert all(np.count_nonzero(A[: base.n // 2]) for A in family.terms[1:3])
    # achieved: 1.1e-12 relative in speed, 8.3e-13 in frequency
    assert_blocks_crossings(family, blocks, lo, hi, at_least=2)
