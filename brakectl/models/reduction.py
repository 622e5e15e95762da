"""Undamped modes of a speed family below a cutoff: the basis of its reduced models.

Squeal practice analyses a finite-element brake on its normal modes up to about twice the
highest frequency of interest (complex eigenvalue analysis on a modal basis): the family is
projected onto the undamped modes of ``(sym K0, M)`` below the cutoff
(:meth:`brakectl.SpeedFamily.project`), and the small reduced family is analysed instead.
The speed dependence stays exact (every matrix is projected, so the reduced family is again
``lambda^2 M_r + lambda C_r(s) + K_r(s)``); only the truncation of modes above the cutoff is an
approximation, which :mod:`brakectl.stability.engines.reduced_scan` checks and repairs on the full
model.

How many modes lie below the cutoff is not left to the eigensolver: it is the number of
negative eigenvalues of ``sym K0 - omega_c^2 M`` (Sylvester's law of inertia, from a symmetric
``L D L^T`` factorisation), and the modes found must be exactly that many.

Examples
--------
>>> import brakectl
>>> from brakectl.models.reduction import undamped_modes
>>> fam = brakectl.brake_family(brakectl.preset("paper"))
>>> modes = undamped_modes(fam, 2000.0)  # sqrt(k_t / I_D1), sqrt(k_t / I_D2) over 2 pi
>>> modes.count, [round(f) for f in modes.frequencies_hz]
(2, [1725, 1743])
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from brakectl.models.family import SpeedFamily, is_sparse

_DENSE_MAX_DOF = 1000
"""Up to this size (or when more than a tenth of the modes are wanted) the modes come from one
dense ``eigh`` with a value range (LAPACK counts the eigenvalues below the cutoff by Sturm
sequences); above it from sparse shift-invert Lanczos (``eigsh``) with the count from a sparse
``L D L^T`` (2000 DOF: 1000 modes take 3 s dense and 47 s by Lanczos; 50 take 0.2 s by
Lanczos)."""


@dataclass(frozen=True, eq=False, repr=False)
class UndampedModes:
    """The undamped modes of ``(sym K0, M)`` below ``cutoff_hz``.

    Attributes
    ----------
    vectors : ndarray, shape (n, count)
        Mode shapes, mass-normalised (``V^T M V = I``), by increasing frequency.
    frequencies_hz : ndarray, shape (count,)
        Undamped natural frequencies ``sqrt(eigenvalue) / 2 pi`` (Hz; negative for a
        negative-stiffness mode: ``-sqrt(-eigenvalue) / 2 pi``).
    cutoff_hz : float
    """

    vectors: np.ndarray
    frequencies_hz: np.ndarray
    cutoff_hz: float

    @property
    def count(self) -> int:
        return self.vectors.shape[1]

    def __repr__(self) -> str:
        return f"UndampedModes({self.count} modes below {self.cutoff_hz:g} Hz)"


def _symmetric(X):
    return 0.5 * (X + X.T)


def same_storage(mats) -> list:
    """``mats`` all sparse (CSR) if any is, else as they are: a family may store some
    matrices sparse and others dense (a model file's missing matrix is a dense zero), and
    a sum of the two kinds is neither."""
    if not any(is_sparse(X) for X in mats):
        return list(mats)
    import scipy.sparse

    return [scipy.sparse.csr_matrix(X) for X in mats]


def _count_below(K, M, shift: float) -> int:
    """Eigenvalues of ``(K, M)`` below ``shift`` (``M`` positive definite): negative inertia
    of ``K - shift M`` (Sylvester: ``K - shift M = M^1/2 (M^-1/2 K M^-1/2 - shift) M^1/2`` is
    congruent to the shifted pencil, and ``L D L^T`` to ``D``)."""
    A = K - shift * M
    if is_sparse(A):
        import scipy.sparse.linalg

        try:
            lu = scipy.sparse.linalg.splu(A.tocsc(), permc_spec="MMD_AT_PLUS_A",
                                          diag_pivot_thresh=0.0,
                                          options={"SymmetricMode": True})
        except RuntimeError:  # exactly singular: the shift is an eigenvalue
            lu = None
        if lu is not None and np.array_equal(lu.perm_r, lu.perm_c):
            # symmetric pivoting: P A P^T = L U with U = D L^T, so the signs of U's
            # diagonal are the inertia
            return int(np.sum(lu.U.diagonal() < 0))
        A = A.toarray()
    import scipy.linalg

    _, D, _ = scipy.linalg.ldl(np.asarray(A))  # Bunch-Kaufman: 1x1 and 2x2 blocks
    if not D.shape[0]:
        return 0
    # D is block diagonal with 1x1 and 2x2 blocks, so tridiagonal: its eigenvalues without
    # the O(n^3) of a full eigvalsh (0.3 s at 1000 DOF)
    return int(np.sum(scipy.linalg.eigvalsh_tridiagonal(np.diag(D).copy(),
                                                        np.diag(D, 1).copy()) < 0))


def modes_below(family: SpeedFamily, cutoff_hz: float) -> int:
    """How many undamped modes of ``(sym K0, M)`` lie below ``cutoff_hz``: the size of the
    modal basis :func:`undamped_modes` returns, counted without an eigen-decomposition (the
    negative inertia of ``sym K0 - (2 pi cutoff_hz)^2 sym M``, one sparse or dense
    ``L D L^T``).

    Examples
    --------
    >>> import brakectl
    >>> from brakectl.models.reduction import modes_below
    >>> modes_below(brakectl.brake_family(brakectl.preset("paper")), 2000.0)
    2
    """
    K, M = (_symmetric(X) for X in same_storage([family.K0, family.M]))
    return _count_below(K, M, (2 * math.pi * check_cutoff(cutoff_hz)) ** 2)


def check_cutoff(cutoff_hz) -> float:
    """``cutoff_hz`` as a positive finite float (Hz), or a one-line ``ValueError``."""
    try:
        cutoff_hz = float(cutoff_hz)
    except (TypeError, ValueError):
        raise ValueError(f"cutoff_hz must be a number in Hz, got {cutoff_hz!r}") from None
    if not (math.isfinite(cutoff_hz) and cutoff_hz > 0):
        raise ValueError(f"cutoff_hz must be a positive frequency in Hz, got {cutoff_hz:g}")
    return cutoff_hz


def undamped_modes(family: SpeedFamily, cutoff_hz: float) -> UndampedModes:
    """The undamped modes of ``(sym K0, M)`` with frequency below ``cutoff_hz``.

    Parameters
    ----------
    family : SpeedFamily
        Dense or sparse.
    cutoff_hz : float
        Highest undamped frequency kept (Hz, > 0).

    Returns
    -------
    UndampedModes

    Raises
    ------
    ValueError
        For a cutoff that is not a positive number, or one below every mode.
    """
    cutoff_hz = check_cutoff(cutoff_hz)
    n = family.n
    K, M = (_symmetric(X) for X in same_storage([family.K0, family.M]))
    wc2 = (2 * math.pi * cutoff_hz) ** 2
    count = _count_below(K, M, wc2)
    if count == 0:
        raise ValueError(f"no undamped mode lies below cutoff_hz = {cutoff_hz:g} Hz; raise the "
                         "cutoff (or the band) above the model's lowest natural frequency")
    if is_sparse(K) or is_sparse(M):
        if n <= _DENSE_MAX_DOF or 10 * count > n or count >= n - 2:
            K = K.toarray() if is_sparse(K) else K
            M = M.toarray() if is_sparse(M) else M
    # one mode more than counted (if there is one), so that the eigensolver confirms the
    # count from both sides: `count` values below the cutoff and the next one above it
    want = min(count + 1, n)
    if is_sparse(K) or is_sparse(M):
        w, V = _lanczos(K, M, want, wc2)
    else:
        import scipy.linalg

        w, V = scipy.linalg.eigh(np.asarray(K), np.asarray(M), subset_by_index=(0, want - 1))
    found = int(np.sum(w < wc2))
    if len(w) != want or found != count:
        raise ValueError(f"the eigensolver found {found} modes below {cutoff_hz:g} Hz where "
                         f"the inertia of K - omega^2 M counts {count}: modes cluster at the "
                         "cutoff; move it a little")
    w, V = w[:count], V[:, :count]
    f = np.sign(w) * np.sqrt(np.abs(w)) / (2 * math.pi)
    return UndampedModes(vectors=V, frequencies_hz=f, cutoff_hz=cutoff_hz)


def _lanczos(K, M, count: int, wc2: float):
    """The ``count`` lowest eigenpairs by shift-invert Lanczos, shifted below the lowest
    (``count < n - 1``, as ``eigsh`` needs)."""
    import scipy.sparse.linalg

    shift = -1e-3 * wc2
    while _count_below(K, M, shift) > 0:  # negative-stiffness modes lie below the shift
        shift = 10 * shift
    w, V = scipy.sparse.linalg.eigsh(K.tocsc(), k=count, M=M.tocsc(), sigma=shift, which="LM")
    order = np.argsort(w)
    return w[order], V[:, order]
