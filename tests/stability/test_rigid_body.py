"""A rigid-body (free) mode: ``K0`` and ``K2`` share a null vector, so a pole sits at exactly
0 at every speed and any unstable count would be decided by the rounding of that pole.

Every path refuses it in one line (hurwitz, scan, reduced, a first-order family, a
boundary, the CLI with status 1). A near-free model (the free DOF given a stiffness 1e-6
of the others) is not refused and gets the unstable counts of an independent reference:
the eigenvalues of the companion matrix built here from the same float matrices, in
mpmath at 40 digits (so the sign of the small pole is not itself a rounding).
"""

from __future__ import annotations

import mpmath
import numpy as np
import pytest

import brakectl
from brakectl.cli import main
from brakectl.models.state_family import first_order
from brakectl.stability.certification import CertificationError

RANGE = (0.5, 50.0)
REFUSAL = ("the model has 1 rigid-body mode (K0 and K2 share a null vector): a pole stays at "
           "0 at every speed, so stability is marginal at best; constrain the free DOF or "
           "remove the mode")


def _two_dof(free_stiffness: float = 0.0) -> dict:
    """q2 is free (no K0, K2 column): friction couples it (C1, a circulatory K0 row) and a
    softening K2 acts on q1; ``free_stiffness`` (relative to k = 100) constrains it."""
    k = 100.0
    return {"M": np.diag([1.0, 2.0]), "C0": np.diag([0.4, 0.3]),
            "C1": np.array([[0.0, 0.6], [-0.5, 0.0]]), "G": np.array([[0.0, 0.2], [-0.2, 0.0]]),
            "K0": np.array([[k, 0.0], [30.0, free_stiffness * k]]),
            "K2": np.array([[-0.01, 0.0], [0.0, 0.0]])}


def _six_dof(free_stiffness: float = 0.0) -> dict:
    """The 2-DOF block and four damped, coupled DOFs, hidden by a random congruence
    ``T^T X T`` (T well conditioned), so no coordinate is the free one."""
    rng = np.random.default_rng(17)
    b = _two_dof(free_stiffness)
    big = {name: np.zeros((6, 6)) for name in b}
    for name, x in b.items():
        big[name][:2, :2] = x
    S = rng.normal(size=(4, 4))
    big["M"][2:, 2:] = np.eye(4) + 0.1 * S @ S.T
    big["C0"][2:, 2:] = 0.5 * np.eye(4)
    big["K0"][2:, 2:] = 400 * np.eye(4) + 20 * (S + S.T)
    big["K0"][2, 0] = big["K0"][0, 2] = 5.0  # coupled to q1, not to the free q2
    T = np.eye(6) + 0.2 * rng.normal(size=(6, 6))
    return {name: T.T @ x @ T for name, x in big.items()}


def _family(mats: dict) -> brakectl.SpeedFamily:
    return brakectl.SpeedFamily.from_terms(mats)


def _reference_unstable(mats: dict, s: float) -> int:
    """Poles with Re > 0 of ``lambda^2 M + lambda (C0 + C1/s + s G) + K0 + s^2 K2`` at speed
    ``s``: eigenvalues of its companion matrix in mpmath (40 digits), from the float entries."""
    mpmath.mp.dps = 40
    n = mats["M"].shape[0]

    def mp(x):
        return mpmath.matrix(x.tolist())

    s = mpmath.mpf(s)
    C = mp(mats["C0"]) + mp(mats["C1"]) / s + s * mp(mats["G"])
    K = mp(mats["K0"]) + s**2 * mp(mats["K2"])
    Minv = mpmath.inverse(mp(mats["M"]))
    A = mpmath.zeros(2 * n, 2 * n)
    for i in range(n):
        A[i, n + i] = 1
    lower_k, lower_c = -Minv * K, -Minv * C
    for i in range(n):
        for j in range(n):
            A[n + i, j], A[n + i, n + j] = lower_k[i, j], lower_c[i, j]
    return sum(1 for w in mpmath.eig(A, left=False, right=False) if w.real > 0)


@pytest.mark.parametrize("method", ["hurwitz", "scan"])
def test_two_dof_free_mode_is_refused_in_one_line(method):
    with pytest.raises(CertificationError) as err:
        brakectl.critical_speeds(_family(_two_dof()), RANGE, method=method)
    assert str(err.value) == REFUSAL


@pytest.mark.parametrize("method", ["scan", "reduced"])
def test_six_dof_hidden_free_mode_is_refused(method):
    kw = {"cutoff_hz": 50.0} if method == "reduced" else {}
    with pytest.raises(CertificationError) as err:
        brakectl.critical_speeds(_family(_six_dof()), RANGE, method=method, **kw)
    assert str(err.value) == REFUSAL


def test_reduced_scan_itself_refuses_a_free_mode_of_its_basis():
    """Above RIGID_DENSE_MAX_DOF only the reduced path checks: its basis holds the 0 Hz mode."""
    from brakectl.stability.engines.reduced_scan import reduced_scan

    with pytest.raises(CertificationError, match="1 rigid-body mode"):
        reduced_scan(_family(_six_dof()), *RANGE, cutoff_hz=50.0)


def test_first_order_family_free_mode_is_refused():
    with pytest.raises(CertificationError) as err:
        brakectl.critical_speeds(first_order(_family(_six_dof())), RANGE)
    assert str(err.value) == REFUSAL.replace("K0 and K2", "A0..A3")


@pytest.mark.parametrize("mats", [_two_dof, _six_dof], ids=["2dof", "6dof"])
def test_boundary_refuses_a_member_with_a_free_mode(mats):
    fam = brakectl.SpeedFamily.from_terms({k: v for k, v in mats().items() if k != "C1"},
                                          {"friction": {"C1": mats()["C1"]}})
    with pytest.raises(CertificationError) as err:
        brakectl.stability_boundary(fam, "friction", [0.5, 1.0], RANGE, progress=False)
    assert str(err.value) == "at friction = 0.5: " + REFUSAL


@pytest.mark.parametrize("mats,method", [(_two_dof, "hurwitz"), (_two_dof, "scan"),
                                         (_six_dof, "scan")])
def test_near_free_model_is_not_refused_and_counts_match_mpmath(mats, method):
    m = mats(1e-6)
    cs = brakectl.critical_speeds(_family(m), RANGE, method=method)
    ref = (_reference_unstable(m, RANGE[0]), _reference_unstable(m, RANGE[1]))
    assert cs.unstable_poles == ref
    # the near-free pole is real, tiny and stable (about -k_free/c), resolved by the reference
    assert ref[0] + sum((c.poles if c.direction == "destabilising" else -c.poles)
                        for c in cs.crossings) == ref[1]


def test_near_free_references_are_not_trivial():
    """The references count something: the 2-DOF near-free model is unstable at the upper
    end (friction flutter), so a wrong "stable" would fail the test above."""
    assert _reference_unstable(_two_dof(1e-6), RANGE[1]) > 0 or \
        _reference_unstable(_two_dof(1e-6), RANGE[0]) > 0


@pytest.mark.parametrize("mats", [_two_dof, _six_dof], ids=["2dof", "6dof"])
def test_cli_critical_speed_on_a_free_model_file_exits_1_with_one_line(mats, tmp_path, capsys):
    path = tmp_path / "free.npz"
    np.savez(path, **mats())
    assert main(["critical-speed", "--model", str(path), "--range", "0.5:50"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "1 rigid-body mode" in err[0] and "constrain the free DOF" in err[0]
