"""The ``k`` least stable modes of a speed family at many speeds (``pole_map(..., modes=k)``).

A *mode* is a pole with ``Im >= 0`` (one of each conjugate pair; a real pole is a mode of
its own); the least stable are those with the largest growth rate ``Re``. They are found
by a subspace (Rayleigh-Ritz) method on the first-order state matrix
``A(s) = A0 + A1/s + s A2 + s^2 A3`` (size ``N = 2n`` for an ``n``-DOF family; balanced
once by LAPACK's diagonal scaling at the middle speed, a similarity), verified pole by pole,
with the dense spectrum wherever the verification fails:

1. **Samples.** At the first, middle and last speed ``A(s)`` is fully decomposed
   (``numpy.linalg.eig``); the right eigenvectors of its ``ceil(1.5 k) + 2`` least stable
   modes (real and imaginary parts, so the basis is real and the Ritz values come in exact
   conjugate pairs) span the basis ``V`` (orthonormalised; directions below ``1e-12`` of
   the largest dropped).
2. **Ritz pairs.** At a speed the projected matrix ``V^T A(s) V = sum_i c_i(s) V^T A_i V``
   (all speeds in one batched ``numpy.linalg.eig``) gives Ritz pairs ``(theta, x = V y)``,
   ``|x| = 1``. For every one with ``Im >= 0`` the residual ``r = A(s) x - theta x``
   is formed (``A_i V`` precomputed); ``theta`` is an exact eigenvalue of ``A(s) - r x^H``
   (Bauer-Fike for the residual), a state matrix within ``|r|`` (2-norm) of the true one.
   A pair *verifies* when ``|r| <= RESIDUAL_TOL |A(s)|_F`` (1e-12); the ``k`` reported are
   the least stable verified ones. (A non-normal ``A`` has spurious Ritz values, also to the
   right of the true ones; their residual is large, so they are not reported.) A speed
   where a pair that nearly verifies (residual up to ``SUSPECT``, 1e-9) is less stable
   than the ``k``-th verified one is sent to the dense spectrum (step 4).
3. **Checks between samples.** At the middle speed of every interval between neighbouring
   dense speeds the dense spectrum is computed too, and the ``k`` verified Ritz values must be
   its ``k`` least stable (to ``MATCH_TOL |A(s)|_F``). Where they are not (a true pole whose
   Ritz pair does not verify, e.g. next to an exceptional point), that speed's eigenvectors
   join ``V`` and both halves of the interval are checked (and every earlier check is
   repeated with the grown ``V``), until every check agrees, or ``V`` would have more than
   ``N/2`` columns (then a projected eigenproblem costs about as
   much as the dense one, and every speed is computed densely).
4. **Every other speed** gets the verified Ritz values; where fewer than ``k`` verify (or
   one nearly verifies, step 2), the ``k`` least stable of the dense spectrum
   (``SpeedFamily.poles``, as for the full pole map).

What is verified: each reported pole is an exact pole of a state matrix within the result's
``residual`` (relative to ``|A(s)|_F``) of ``A(s)``; at dense speeds the poles are LAPACK's
(backward stable). The error of the pole itself is at most its eigenvalue condition number
times that distance (first order). What is assumed: that the reported ``k`` *are* the ``k``
least stable, i.e. that between two dense speeds no pole missing from the subspace becomes
less stable than the ``k``-th reported one. It holds at every dense speed (the result's
``dense_speeds``: samples, checks and fallbacks), where the dense spectrum is reported; at
the check speeds the subspace's ``k`` were found equal to it.

Examples
--------
>>> import numpy as np, brakectl
>>> pm = brakectl.pole_map(brakectl.preset("paper"), np.linspace(1, 20, 50), modes=1)
>>> pm.poles.shape
(50, 1)
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np

from brakectl.models.contract import as_family
from brakectl.models.family import one_blas_thread
from brakectl.models.state_family import StateFamily, first_order

RESIDUAL_TOL = 1e-12
"""Largest accepted residual ``|A(s) x - theta x|`` of a reported Ritz pair, relative to
``|A(s)|_F`` (dense LAPACK eigenpairs reach about 1e-15)."""

MARGIN = 1.5
"""Modes per sample speed in the basis, as a multiple of ``k`` (plus 2), so that a mode
entering the ``k`` least stable between samples is in it."""

MATCH_TOL = 1e-10
"""At a check speed the subspace's ``k`` must equal the dense ``k`` to this, relative to
``|A(s)|_F``: well above the rounding of nearly defective poles (next to an exceptional point
the two differ by about 3e-12 of ``|A|_F`` for ``disk_brake100``), far below the distance
to a different pole."""

SUSPECT = 1e-9
"""A Ritz pair with a relative residual between ``RESIDUAL_TOL`` and this, less stable than
the ``k``-th verified one, sends its speed to the dense spectrum: next to an exceptional point
of ``disk_brake100`` a true pole's Ritz pair had 1.04e-12 (its condition is large) and was
silently replaced by the next verified pole; the spurious Ritz values seen elsewhere had
2e-8 and more."""

_DROP = 1e-12
"""Basis directions with a singular value below this fraction of the largest are dropped."""


@dataclass(frozen=True)
class LeastStable:
    """The ``k`` least stable modes at each speed, least stable first (not yet tracked).

    ``residual`` is the largest relative residual of a pole reported from the subspace
    (``None`` when every speed was computed densely); ``dense_speeds`` the indices of the
    speeds whose poles come from the full dense spectrum (samples and fallbacks).
    """

    poles: np.ndarray
    residual: float | None
    dense_speeds: np.ndarray

    @property
    def k(self) -> int:
        """How many modes per speed."""
        return self.poles.shape[1]


def check_modes(modes, size: int) -> int:
    """``modes`` as an int in ``1..size // 2``, else a one-line ``ValueError``.

    A state matrix of size ``N`` has at least ``N // 2`` modes (poles with ``Im >= 0``) at
    every speed, so more are refused; ``modes=None`` gives every pole.
    """
    if isinstance(modes, bool) or not isinstance(modes, numbers.Integral):
        raise ValueError(f"modes must be a whole number >= 1, got {modes!r}")
    modes = int(modes)
    if modes < 1:
        raise ValueError(f"modes must be >= 1, got {modes}")
    if modes > size // 2:
        raise ValueError(f"modes = {modes} exceeds {size // 2}, the number of modes (poles "
                         f"with Im >= 0) a state matrix of size {size} has at every speed "
                         "(without modes: every pole)")
    return modes


def state_terms(model) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(A0, A1, A2, A3)`` of ``model``'s first-order state matrix."""
    fam = as_family(model)
    if not isinstance(fam, StateFamily):
        fam = first_order(fam.dense())
    if any(np.iscomplexobj(A) for A in fam.terms):
        raise ValueError("least stable poles need real matrices (they track one pole of each "
                         "conjugate pair); for a model with complex ones use pole_map or modes")
    return fam.terms


def _balanced(terms, speed: float):
    """``D^-1 A_i D`` with the diagonal balancing ``D`` of ``A(speed)`` (LAPACK's, powers of
    2, no permutation): a similarity, so the poles are unchanged, but a state matrix of a
    stiff mechanical model (velocities ``|lambda|`` times the displacements) gets
    comparable entries, and its eigenvectors comparable components, so that the projection
    keeps the digits the dense (balancing) eigen solver keeps."""
    from scipy.linalg import matrix_balance

    A = sum(c * t for c, t in zip(_coefficients(np.array(speed)), terms, strict=True))
    _, (d, _) = matrix_balance(A, permute=False, separate=True)
    return tuple(t * (d[None, :] / d[:, None]) for t in terms)


def _coefficients(s: np.ndarray) -> np.ndarray:
    """``(1, 1/s, s, s^2)`` per speed, shape (len(s), 4)."""
    return np.stack([np.ones_like(s), 1 / s, s, s * s], axis=-1)


def _top_modes(values: np.ndarray, k: int) -> np.ndarray:
    """Indices (last axis) of the ``k`` poles with ``Im >= 0`` of largest real part, least
    stable first."""
    key = np.where(values.imag >= 0, values.real, -np.inf)
    return np.argsort(-key, axis=-1, kind="stable")[..., :k]


class _Subspace:
    """The growing basis ``V`` and its projections ``V^T A_i V``, ``A_i V``."""

    def __init__(self, terms, keep: int, cap: int):
        self.terms, self.keep, self.cap = terms, keep, cap
        self.vectors: list[np.ndarray] = []
        self.exact: dict[int, np.ndarray] = {}  # sample index -> its least stable poles

    def matrix(self, speed: float) -> np.ndarray:
        """``A(speed)`` (balanced)."""
        return sum(c * t for c, t in zip(_coefficients(np.array(speed)), self.terms,
                                         strict=True))

    def decompose(self, index: int, speed: float, k: int) -> np.ndarray:
        """Dense eigen-decomposition at one speed: stores the ``k`` least stable poles in
        ``exact`` and returns the real basis vectors of the ``keep`` least stable modes."""
        w, X = np.linalg.eig(self.matrix(speed))
        self.exact[index] = w[_top_modes(w, k)]
        pick = _top_modes(w, self.keep)
        X = X[:, pick]
        complex_ = w[pick].imag != 0
        return np.hstack([X.real, X.imag[:, complex_]])

    def check(self, index: int, speed: float, k: int) -> None:
        """Dense eigenvalues (no vectors) at a check speed, stored in ``exact``."""
        w = np.linalg.eigvals(self.matrix(speed))
        self.exact[index] = w[_top_modes(w, k)]

    def basis(self) -> bool:
        """Orthonormalise the sample vectors; False when that needs more than ``cap``."""
        B = np.hstack(self.vectors)
        B = B / np.linalg.norm(B, axis=0)
        if B.shape[1] > 2 * self.cap:  # cannot shrink below cap after dropping
            return False
        U, sv, _ = np.linalg.svd(B, full_matrices=False)
        V = U[:, sv > _DROP * sv[0]]
        if V.shape[1] > self.cap:
            return False
        self.V = V
        self.AV = np.stack([t @ V for t in self.terms])  # (4, N, m)
        self.H = V.T @ self.AV  # (4, m, m)
        return True

    def norm(self, s) -> np.ndarray:
        """``|A(s)|_F`` (of the balanced matrix) at speeds ``s``, from the Gram matrix of the
        four terms."""
        c = _coefficients(np.asarray(s, dtype=float))
        gram = np.einsum("inm,jnm->ij", self.terms, self.terms)
        return np.sqrt(np.maximum(np.einsum("...i,ij,...j->...", c, gram, c), 0.0))

    def ritz(self, s: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
        """The ``k`` least stable *verified* Ritz values at speeds ``s``, least stable
        first, and their relative residuals (``inf`` where fewer than ``k`` Ritz values
        verify, or where one that nearly verifies is less stable than the ``k``-th).

        A non-normal ``A(s)`` can have spurious Ritz values (in its field of values, not
        near any eigenvalue), also to the right of the true ones; their residual is large.
        """
        c = _coefficients(s)
        theta, Y = np.linalg.eig(np.einsum("si,imn->smn", c, self.H))
        idx = _top_modes(theta, theta.shape[1])  # every Ritz value, by growth rate
        theta = np.take_along_axis(theta, idx, axis=1)
        Y = np.take_along_axis(Y, idx[:, None, :], axis=2)  # (S, m, C), unit columns
        X = self.V @ Y  # (S, N, C), unit columns
        AX = np.einsum("si,inm->snm", c, self.AV) @ Y
        r = np.linalg.norm(AX - X * theta[:, None, :], axis=1)
        rel = r / self.norm(s)[:, None]
        ok = (rel <= RESIDUAL_TOL) & (theta.imag >= 0)
        # verified ones first (stable sort keeps the order by growth rate), then the others
        order = np.argsort(~ok, axis=1, kind="stable")[:, :k]
        kth = np.take_along_axis(theta.real, order[:, -1:], axis=1)
        # a pair that does not verify but comes close, less stable than the k-th verified
        # one: likely a true pole resolved too coarsely (next to an exceptional point), so
        # the k verified ones may not be the k least stable
        doubt = np.any((rel > RESIDUAL_TOL) & (rel <= SUSPECT) & (theta.imag >= 0)
                       & (theta.real > kth), axis=1)
        theta = np.take_along_axis(theta, order, axis=1)
        rel = np.where(np.take_along_axis(ok, order, axis=1) & ~doubt[:, None],
                       np.take_along_axis(rel, order, axis=1), np.inf)
        return theta, rel


def _same_poles(theta, exact, rel, norm_a) -> bool:
    """Whether the verified Ritz values ``theta`` (relative residuals ``rel``) are the dense
    ``exact`` ones, matched in order of growth rate, within ``MATCH_TOL * |A|_F``."""
    if not np.all(np.isfinite(rel)):
        return False
    return bool(np.all(np.abs(np.sort_complex(theta) - np.sort_complex(exact))
                       <= MATCH_TOL * norm_a))


def least_stable_poles(model, speeds: np.ndarray, modes: int) -> LeastStable:
    """The ``modes`` least stable modes of ``model`` at each of ``speeds`` (sorted and
    validated speeds; ``modes`` is checked by :func:`check_modes`).

    See the module docstring for the algorithm, what it verifies and what it assumes.
    """
    s = np.asarray(speeds, dtype=float)
    with one_blas_thread():
        terms = state_terms(model)
        size = terms[0].shape[0]
        k = check_modes(modes, size)
        terms = _balanced(terms, s[(len(s) - 1) // 2])
        sub = _Subspace(terms, keep=min(size, math.ceil(MARGIN * k) + 2), cap=size // 2)
        samples = sorted({0, (len(s) - 1) // 2, len(s) - 1})
        for i in samples:
            sub.vectors.append(sub.decompose(i, s[i], k))
            if sum(v.shape[1] for v in sub.vectors) > 2 * sub.cap:
                break  # too many directions even if the samples shared half of them
        ok = sub.basis()
        open_ = list(zip(samples, samples[1:], strict=False))  # intervals to check
        accepted: dict[int, tuple[int, int]] = {}  # check speed -> its interval
        while ok:
            new = {(a + b) // 2: (a, b) for a, b in open_ if b - a > 1}
            for g in new:
                sub.check(g, s[g], k)
            todo = {**accepted, **new}  # earlier checks again: the basis has changed
            if not todo:
                break
            theta, rel = sub.ritz(s[list(todo)], k)
            split = [g for j, g in enumerate(todo)
                     if not _same_poles(theta[j], sub.exact[g], rel[j], sub.norm(s[g]))]
            accepted = {g: iv for g, iv in todo.items() if g not in split}
            if not split:
                break
            sub.vectors.extend(sub.decompose(g, s[g], k) for g in split)
            open_ = [half for g in split for a, b in [todo[g]] for half in ((a, g), (g, b))]
            ok = sub.basis()
        poles = np.empty((len(s), k), dtype=complex)
        residual = None
        dense = np.zeros(len(s), dtype=bool)
        for i, p in sub.exact.items():
            poles[i], dense[i] = p, True
        rest = np.flatnonzero(~dense)
        if ok and rest.size:
            theta, rel = sub.ritz(s[rest], k)
            good = rel.max(axis=1) <= RESIDUAL_TOL
            poles[rest[good]] = theta[good]
            if good.any():
                residual = float(rel[good].max())
            rest = rest[~good]
    dense[rest] = True
    if rest.size:  # the dense spectrum, in chunks as for the full pole map
        w = as_family(model).poles(s[rest])
        poles[rest] = np.take_along_axis(w, _top_modes(w, k), axis=1)
    return LeastStable(poles=poles, residual=residual, dense_speeds=np.flatnonzero(dense))
