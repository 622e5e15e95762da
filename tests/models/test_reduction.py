"""Undamped modes below a cutoff and the Galerkin projection of a family.

References: closed forms (a fixed-free spring chain; the 2x2 pencil of the paper brake);
scipy's dense generalized eigh of the whole pencil, counted (no inertia); explicit V^T X V;
numpy eigenvalues of the state matrix.
"""

import math

import numpy as np
import pytest
import scipy.linalg
import scipy.sparse

import brakectl
from brakectl.models.reduction import undamped_modes


def _chain(n, sparse):
    """A fixed-free spring chain: K tridiagonal, M diagonal; eigenvalues in closed form."""
    k, m = 1e6, 0.5
    main = np.full(n, 2 * k)
    main[-1] = k
    K = scipy.sparse.diags([main, -k * np.ones(n - 1), -k * np.ones(n - 1)], [0, 1, -1])
    M = scipy.sparse.identity(n) * m
    mats = {"M": M, "C0": 0.01 * K, "K0": K}
    if not sparse:
        mats = {key: X.toarray() for key, X in mats.items()}
    fam = brakectl.SpeedFamily.from_terms(mats)
    j = np.arange(1, n + 1)
    # fixed-free chain: omega_j = 2 sqrt(k/m) sin((2j - 1) pi / (2 (2n + 1)))
    omega = 2 * math.sqrt(k / m) * np.sin((2 * j - 1) * math.pi / (2 * (2 * n + 1)))
    return fam, omega / (2 * math.pi)


@pytest.mark.parametrize("n, sparse", [(40, False), (1500, True)])
def test_chain_frequencies_and_count_against_closed_form(n, sparse):
    fam, f = _chain(n, sparse)
    cutoff = 0.5 * (f[24] + f[25])  # 25 modes below, the cutoff in the gap between two
    modes = undamped_modes(fam, cutoff)
    assert modes.count == 25
    # achieved 1.6e-11 relative on the lowest mode at 1500 DOF (K's condition ~ n^2), ~1e-13
    # on the others
    np.testing.assert_allclose(modes.frequencies_hz, f[:25], rtol=5e-11)
    V = modes.vectors
    M = fam.M.toarray() if sparse else fam.M
    np.testing.assert_allclose(V.T @ M @ V, np.eye(25), atol=1e-12)


def test_paper_brake_tilts_against_the_2x2_closed_form():
    """The paper brake's two tilt modes: the eigenvalues of the 2x2 symmetric pencil
    ``(sym K0, M)`` with diagonal ``M``, in closed form (trace / 2 +- sqrt(...))."""
    fam = brakectl.brake_family(brakectl.preset("paper"))
    assert np.count_nonzero(fam.M - np.diag(np.diag(fam.M))) == 0
    r = 1 / np.sqrt(np.diag(fam.M))
    S = 0.5 * (fam.K0 + fam.K0.T) * np.outer(r, r)
    mid, half = 0.5 * (S[0, 0] + S[1, 1]), math.hypot(0.5 * (S[0, 0] - S[1, 1]), S[0, 1])
    ref = np.sqrt([mid - half, mid + half]) / (2 * math.pi)  # 1724.84, 1742.84 Hz
    modes = undamped_modes(fam, 1.01 * ref[1])
    np.testing.assert_allclose(modes.frequencies_hz, ref, rtol=1e-14)  # achieved 1e-16
    assert undamped_modes(fam, 0.5 * (ref[0] + ref[1])).count == 1


def test_count_matches_full_dense_spectrum_of_a_nonsymmetric_model():
    """disk_brake100: K0 = K1 + KR is not symmetric; its symmetric part's modes below a cutoff
    against scipy's full eigh (all 100 eigenvalues, then counted)."""
    fam = brakectl.load_model("disk_brake100")
    K = 0.5 * (fam.K0 + fam.K0.T)
    w = scipy.linalg.eigh(K, fam.M, eigvals_only=True)
    f = np.sign(w) * np.sqrt(np.abs(w)) / (2 * math.pi)
    cutoff = 0.5 * (f[29] + f[30])
    modes = undamped_modes(fam, cutoff)
    assert modes.count == 30
    # achieved 5e-12 absolute on frequencies near 0 (negative stiffness: K0 is indefinite)
    np.testing.assert_allclose(modes.frequencies_hz, f[:30], rtol=1e-9, atol=2e-11)


@pytest.mark.parametrize("cutoff, words", [
    (-1.0, "positive"), (0.0, "positive"), (float("nan"), "positive"), ("x", "number"),
    (1e-9, "no undamped mode"),
])
def test_bad_cutoff(cutoff, words):
    fam, _ = _chain(10, False)
    with pytest.raises(ValueError, match=words):
        undamped_modes(fam, cutoff)


def test_project_is_explicit_galerkin_and_keeps_factors():
    fam = brakectl.load_model("disk_brake100")
    rng = np.random.default_rng(3)
    V = np.linalg.qr(rng.standard_normal((fam.n, 12)))[0]
    red = fam.project(V)
    for key in ("M", "C0", "C1", "G", "K0", "K2"):
        np.testing.assert_allclose(getattr(red, key), V.T @ np.asarray(getattr(fam, key)) @ V,
                                   rtol=1e-12, atol=1e-12 * np.abs(getattr(fam, key)).max())
    # a named factor varies the reduced model as it varies the full one
    a = red.with_value("friction", 0.4)
    b = fam.with_value("friction", 0.4).project(V)
    np.testing.assert_allclose(a.K0, b.K0, rtol=1e-12, atol=1e-12 * np.abs(b.K0).max())
    assert red.dofs[0] == "r1" and red.n == 12


def test_project_with_the_whole_space_keeps_the_poles():
    """A square invertible basis is a congruence: the poles do not change (numpy eigvals of
    the full family's state matrix as reference)."""
    fam = brakectl.brake_family(brakectl.preset("paper"))
    V = np.array([[1.0, 0.3], [-0.2, 2.0]])
    p_full = np.sort_complex(fam.poles(10.0))
    p_red = np.sort_complex(fam.project(V).poles(10.0))
    np.testing.assert_allclose(p_red, p_full, rtol=1e-12)


@pytest.mark.parametrize("shape", [(3, 1), (2, 0), (2, 3)])
def test_project_bad_basis(shape):
    fam = brakectl.brake_family(brakectl.preset("paper"))
    with pytest.raises(ValueError, match="basis must have shape"):
        fam.project(np.ones(shape))
