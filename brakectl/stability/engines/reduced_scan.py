"""Crossings of a large model through a reduced model that the full model checks and repairs.

The dense certified scan (:mod:`brakectl.stability.engines.interval_certificate`) diagonalises the
whole state matrix at every sample: one 800 x 800 eigen-decomposition takes 0.7 s, and a
400-DOF model needs about sixty. A large finite-element brake is therefore analysed as
squeal practice does (complex eigenvalue analysis on a modal basis), with the full model kept
in the loop:

1. The basis ``V`` holds the undamped modes of ``(sym K0, M)`` below a cutoff (by default
   twice the upper end of the frequency band), their number fixed by Sylvester's inertia
   (:func:`brakectl.models.reduction.undamped_modes`). The reduced family
   ``V^T (.) V`` keeps the exact speed dependence.
2. The reduced family is scanned by the certified interval scan (the block scan,
   :mod:`brakectl.stability.engines.block_scan`, when it has more states than its
   ``BLOCK_ABOVE_STATES``; :func:`inner_scan`): every crossing of the *reduced* model in the
   range is found and proven unique in its interval.
3. Every crossing is repaired on the *full* model: its full residual
   ``|Q(i omega, s) V y|`` is measured (``Q`` the full quadratic matrix, sparse or dense); if
   the backward error exceeds :data:`TOL`, one step of inverse iteration on the full model
   gives the full mode shape, which is added to ``V`` (M-orthonormalised), and the crossing is
   solved again on the enriched reduced model (a Galerkin model that contains an exact mode
   shape has that eigenvalue exactly). This repeats until every crossing is a crossing of the
   full model to rounding level (backward error below :data:`TOL`), then the enriched model
   is scanned once more, so the reported set is the certified set of the final reduced
   model. Divergences (a real pole through 0, ``det K(s) = 0``) are repaired the same way.
4. At both ends of the range every reduced pole within :data:`NEAR_AXIS` (damping ratio) of
   the imaginary axis is checked on the full model the same way, so the unstable counts at
   the ends are counts of full-model poles.
5. At :func:`checkpoints` along the range (the ends among them) the full model's unstable
   poles are counted (:func:`full_count_check`: every eigenvalue up to
   :data:`DENSE_COUNT_MAX_DOF` DOFs, and at the ends up to :data:`FULL_COUNT_MAX_DOF`; else
   the :data:`NEAR_CUTOFF_POLES` nearest the cutoff on the axis) and compared with the
   reduced model's. Where they differ, the full mode shapes
   of the unstable poles the reduced model lacks are added to the basis and the scan is
   repeated; a difference that this does not remove is a ``CertificationError`` ("raise the
   cutoff"): the basis cannot carry an instability of the full model.

What is proven and what is assumed is stated in ``docs/stability.md`` ("Large models"): every
reported crossing is a crossing of the full model (backward error below :data:`TOL`) and no
crossing of the reduced model is missed; the full model's unstable counts agree at the
checkpoints; that the full model has no crossing between them that the modal basis does not
see is the assumption of modal truncation that remains.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from brakectl.models.family import (
    MATRICES,
    SpeedFamily,
    is_sparse,
    laurent,
    laurent_derivative,
    split,
)
from brakectl.models.reduction import UndampedModes, same_storage, undamped_modes
from brakectl.stability.certification import CertificationError
from brakectl.stability.crossing_record import Crossing

TOL = 1e-12
"""Largest backward error ``|Q(lambda) x| / ((|lambda|^2 |M| + |lambda| |C| + |K|) |x|)``
(Tisseur, Linear Algebra Appl. 309, 2000) of an accepted crossing or end pole on the full
model: ``lambda`` is then an exact eigenvalue of a model within that relative distance."""
NEAR_AXIS = 0.01
"""Reduced poles at the range ends with damping ratio below this (or unstable) are checked
on the full model."""
DENSE_COUNT_MAX_DOF = 250
"""Up to this size the full model's unstable count at every checkpoint is its dense count (every
eigenvalue of the full state matrix: 0.09 s at 200 DOF, one BLAS thread); above it the poles
near the axis at the cutoff (:data:`NEAR_CUTOFF_POLES`) are counted."""
FULL_COUNT_MAX_DOF = 500
"""Up to this size the full model's unstable count at the range ends is its dense count (0.43 s
each at 400 DOF; at every checkpoint it would double the 4.5 s of a 400-DOF model)."""
CHECKS_PER_DECADE = 2
"""Checkpoints per decade of the speed range (log-spaced, both ends included), besides one
inside every stretch between two crossings that holds none of them."""
NEAR_CUTOFF_POLES = 16
"""Above :data:`DENSE_COUNT_MAX_DOF` DOFs: the full model's poles nearest ``i 2 pi cutoff_hz``
found at each checkpoint (shift-invert Arnoldi on the full model, one sparse or dense LU of
``Q(i 2 pi cutoff_hz, s)``): the modes about the cutoff, where a truncated mode is likeliest to
carry an instability."""
REDUCED_DENSE_MAX_DOF = 60
"""Above this size the reduced model's poles in the disc of :data:`NEAR_CUTOFF_POLES` are found
by shift-invert Arnoldi (one dense LU of its quadratic matrix, 0.02 s at 374 DOF) instead of
all its eigenvalues at every checkpoint (0.6 s at 374 DOF, load 6: 9 of the 26 s outside the
inner scan of a 2010-DOF model with 374 modes below the cutoff)."""
MATCH = 1e-6
"""A full-model pole has a reduced counterpart when one lies within this relative distance."""
_MAX_ROUNDS = 8
_DROP = 1e-13
"""A new direction of relative M-norm below this (after two Gram-Schmidt passes) is already in
the span, to rounding."""


@dataclass(frozen=True)
class ReducedScan:
    """Result of :func:`reduced_scan`: the crossings, the unstable counts at the range ends,
    the final reduced family, its basis and the modes it started from."""

    crossings: tuple[Crossing, ...]  # of the full model, each with its backward error
    ends: tuple[int, int]
    reduced: SpeedFamily
    basis: np.ndarray
    modes: UndampedModes
    rounds: int


class _Full:
    """The full model's quadratic matrix, its factorisations and norms (sparse or dense)."""

    def __init__(self, family: SpeedFamily):
        self.sparse = family.is_sparse
        self.mats = same_storage([getattr(family, k) for k in MATRICES])

    @staticmethod
    def _norm(X) -> float:
        if is_sparse(X):
            return float(abs(X).sum(axis=0).max()) if X.nnz else 0.0
        return float(np.linalg.norm(X, 1))

    def parts(self, s: float):
        """``(M, C(s), K(s))``."""
        M, C, K = split(self.mats)
        return M, laurent(C, s), laurent(K, s)

    def Q(self, lam: complex, s: float):
        M, C, K = self.parts(s)
        return (lam * lam) * M + lam * C + K

    def backward_error(self, lam: complex, s: float, x: np.ndarray) -> float:
        M, C, K = self.parts(s)
        r = (lam * lam) * (M @ x) + lam * (C @ x) + K @ x
        scale = (abs(lam) ** 2 * self._norm(M) + abs(lam) * self._norm(C) + self._norm(K))
        res = float(np.linalg.norm(r, 1))
        if scale == 0.0:  # lambda = 0 where K(s) = 0 (poles through the origin): Q(0) x = 0
            return 0.0 if res == 0.0 else math.inf
        return res / (scale * float(np.linalg.norm(x, 1)))

    def factor(self, lam: complex, s: float):
        """A function ``(b, adjoint) -> Q(lam, s)^-1 b`` (``Q^-H b`` if ``adjoint``) from one
        sparse or dense LU, or ``None`` if ``Q`` is exactly singular. Solving next to an
        eigenvalue is the point (inverse iteration), so the warning about an ill-conditioned
        ``Q`` is not shown."""
        import warnings

        import scipy.linalg

        Q = self.Q(lam, s)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", scipy.linalg.LinAlgWarning)
            try:
                if self.sparse:
                    import scipy.sparse.linalg

                    lu = scipy.sparse.linalg.splu(Q.tocsc().astype(complex))
                    return lambda b, adjoint=False: lu.solve(b, trans="H" if adjoint else "N")
                lu = scipy.linalg.lu_factor(np.asarray(Q, dtype=complex), check_finite=False)
            except (RuntimeError, np.linalg.LinAlgError, scipy.linalg.LinAlgError):
                return None
            if not np.all(np.diag(lu[0])):
                return None
        return lambda b, adjoint=False: scipy.linalg.lu_solve(lu, b, trans=2 if adjoint else 0,
                                                              check_finite=False)

    def solve(self, lam: complex, s: float, b: np.ndarray, adjoint: bool = False):
        """``Q(lam, s)^-1 b`` (``Q^-H b`` if ``adjoint``), or ``None`` if ``Q`` is exactly
        singular."""
        solve = self.factor(lam, s)
        return None if solve is None else solve(b, adjoint)

    def poles_near(self, sigma: complex, s: float, k: int) -> np.ndarray:
        """The ``k`` poles nearest ``sigma`` at speed ``s``: shift-invert Arnoldi on the state
        matrix ``A = [[0, I], [-M^-1 K, -M^-1 C]]``, whose ``(A - sigma I)^-1 [a; b]`` is
        ``[x; a + sigma x]`` with ``Q(sigma) x = -M b - (C + sigma M) a`` (one LU of ``Q``)."""
        import scipy.sparse.linalg

        M, C, _ = self.parts(s)
        n = M.shape[0]
        solve = self.factor(sigma, s)
        if solve is None:  # sigma is a pole: move it off by a relative 1e-8
            sigma = sigma * (1 + 1e-8) + 1e-8 * abs(sigma)
            solve = self.factor(sigma, s)

        # complex once: a real dense matrix times a complex vector is cast at every product
        if is_sparse(M):
            Mc, Cs = M.astype(complex), (C + sigma * M).astype(complex)
        else:
            Mc = np.asarray(M, dtype=complex)
            Cs = np.asarray(C, dtype=complex) + sigma * Mc

        def op(z):
            z = np.asarray(z).ravel()
            a, b = z[:n], z[n:]
            x = solve(-(Mc @ b) - Cs @ a)
            return np.concatenate([x, a + sigma * x])

        T = scipy.sparse.linalg.LinearOperator((2 * n, 2 * n), matvec=op, dtype=complex)
        k = min(k, 2 * n - 2)
        # three Lanczos vectors per pole: fewer restarts where the poles beyond the k-th
        # cluster (faster on a 602-DOF model: analyses/README.md, "Timings behind choices
        # in the code")
        try:
            mu = scipy.sparse.linalg.eigs(T, k=k, ncv=min(3 * k, 2 * n), which="LM",
                                          v0=np.ones(2 * n, complex), return_eigenvectors=False)
        except scipy.sparse.linalg.ArpackNoConvergence:
            raise CertificationError(
                f"the full model's poles near {abs(sigma) / (2 * math.pi):g} Hz at {s:g} rad/s "
                "did not converge (shift-invert Arnoldi): its unstable count there is "
                "unknown; use method='scan'") from None
        return sigma + 1 / mu

    def inverse_step(self, lam: complex, s: float, x: np.ndarray) -> np.ndarray:
        """One step of inverse iteration ``Q(lam)^-1 Q'(lam) x`` at the fixed shift ``lam``
        (``x`` itself where ``Q`` is exactly singular: it is then an exact mode shape)."""
        M, C, _ = self.parts(s)
        y = self.solve(lam, s, 2 * lam * (M @ x) + C @ x)
        return x if y is None else y / np.linalg.norm(y)

    def slope(self, lam: complex, s: float, x: np.ndarray) -> float:
        """``Re d lambda / d s`` from the full right mode shape ``x`` and a left one by one
        step of inverse iteration on ``Q^H``."""
        M, C, _ = self.parts(s)
        _, Cs, Ks = split(self.mats)
        dQl = 2 * lam * (M @ x) + C @ x
        u = self.solve(lam, s, dQl, adjoint=True)
        u = dQl if u is None else u
        dQs = (lam * laurent_derivative([X @ x for X in Cs], s)
               + laurent_derivative([X @ x for X in Ks], s))
        return float((-(u.conj() @ dQs) / (u.conj() @ dQl)).real)


def _enrich(V: np.ndarray, M, vectors) -> np.ndarray:
    """``V`` (M-orthonormal columns) with the real and imaginary parts of ``vectors`` added,
    M-orthonormalised (twice-iterated Gram-Schmidt; parts already in the span are dropped)."""
    cols = [V]
    for x in vectors:
        for part in (x.real, x.imag):
            w = np.array(part, dtype=float)
            base = np.hstack(cols)
            for _ in range(2):
                w = w - base @ (base.T @ (M @ w))
            nrm = math.sqrt(max(float(w @ (M @ w)), 0.0))
            # keep a direction down to rounding level: a mode shape that is within 1e-10 of
            # the span still needs that 1e-10 (dropping below 1e-8 stalled the repair there)
            if nrm > _DROP * math.sqrt(max(float(part @ (M @ part)), 1e-300)):
                cols.append((w / nrm)[:, None])
    return np.hstack(cols)


def _reduced_solution(red: SpeedFamily, s: float, omega: float, y0: np.ndarray):
    """The crossing of ``red`` near ``(s, omega)`` (CasADi crossing solver) or its divergence
    near ``s``: ``(speed, omega, y)`` or ``None``."""
    from brakectl.stability.engines.crossing import solve_crossing

    if omega > 0:
        sol = solve_crossing(red, s, omega, y0)
        return None if sol is None else (sol.speed, sol.omega, sol.mode_shape)
    from brakectl.stability.engines.divergence import divergences

    near = [c for c in divergences(red, 0.5 * s, 2 * s)]
    if not near:
        return None
    c = min(near, key=lambda c: abs(c.speed - s))
    return c.speed, 0.0, _null_vector(red.stiffness(c.speed))


def _null_vector(K: np.ndarray) -> np.ndarray:
    """The right singular vector of ``K`` of its smallest singular value (complex)."""
    return np.linalg.svd(K)[2][-1].conj().astype(complex)


def inner_scan(red: SpeedFamily, lo: float, hi: float):
    """The certified scan of the reduced model: ``(crossings, unstable counts at lo and hi)``
    with the meaning of :func:`~brakectl.stability.engines.interval_certificate.scan_crossings`
    (every crossing of ``red`` in ``[lo, hi]``, each proven unique in its bracket). The one
    place the reduced path names its inner engine: the block scan
    (:mod:`~brakectl.stability.engines.block_scan`) above its
    :data:`~brakectl.stability.engines.block_scan.BLOCK_ABOVE_STATES` states (a reduced model
    with hundreds of modes below the cutoff), the dense interval scan below."""
    from brakectl.stability.engines import block_scan
    from brakectl.stability.engines.interval_certificate import scan_crossings

    if 2 * red.n > block_scan.BLOCK_ABOVE_STATES:
        return block_scan.block_scan_crossings(red, lo, hi)
    return scan_crossings(red, lo, hi)


def reduced_scan(family: SpeedFamily, lo: float, hi: float, cutoff_hz: float) -> ReducedScan:
    """Every crossing in ``[lo, hi]`` of a large family by the steps of the module docstring.

    Raises
    ------
    ValueError
        For a cutoff below every mode.
    CertificationError
        When the reduced scan cannot be certified, or a crossing or end pole cannot be
        brought to a backward error below :data:`TOL` on the full model within a few
        enrichments, or the full model's unstable count at a checkpoint differs from the
        reduced model's and enlarging the basis does not remove the difference.
    """
    from brakectl.models.family import one_blas_thread
    from brakectl.stability.engines.preconditions import check_damped, check_no_rigid_body

    with one_blas_thread():
        modes = undamped_modes(family, cutoff_hz)
        full = _Full(family)
        M = full.mats[0]
        V = modes.vectors
        for rounds in range(1, _MAX_ROUNDS + 1):
            red = family.project(V)
            check_damped(red)
            check_no_rigid_body(red, lo, hi)  # a free mode of the full model is in the basis
            crossings, ends = inner_scan(red, lo, hi)
            todo = []  # (speed, omega, reduced mode shape) to repair on the full model
            accepted = []
            for c in crossings:
                omega = 2 * math.pi * c.frequency_hz
                # a divergence (omega = 0) comes without a mode shape: K_r(s)'s null vector
                y = _null_vector(red.stiffness(c.speed)) if c.mode_shape is None else c.mode_shape
                x = V @ y
                eta = full.backward_error(1j * omega, c.speed, x)
                if eta <= TOL:
                    accepted.append(Crossing(
                        value=c.speed, omega=omega, mode_shape=x / np.linalg.norm(x),
                        backward_error=eta).directed(full.slope(1j * omega, c.speed, x)))
                else:
                    todo.append((c.speed, omega, x))
            poor = _poor_end_poles(red, V, full, (lo, hi))
            if not todo and not poor:
                # the reduced model's crossings and end poles are the full model's: now its
                # unstable counts along the range (the expensive check, once per basis)
                speeds = checkpoints(lo, hi, [c.speed for c in accepted])
                missing = full_count_check(family, full, red, V, speeds, cutoff_hz)
                if not missing:
                    break
                vectors = [x for m in missing for x in m[3]]
                if rounds == _MAX_ROUNDS or not vectors:
                    s, f_count, r_count = missing[0][:3]
                    raise CertificationError(
                        f"at {s:g} rad/s the full model has {f_count} unstable poles where the "
                        f"modal basis below {cutoff_hz:g} Hz (enriched {rounds - 1} times) has "
                        f"{r_count}: it misses an unstable mode; raise the cutoff")
                V = _enrich(V, M, vectors)
                continue
            if rounds == _MAX_ROUNDS:
                raise CertificationError(
                    f"the modal basis below {cutoff_hz:g} Hz, enriched {rounds - 1} times, "
                    f"does not represent {len(todo)} crossing(s) and {len(poor)} end pole(s) of "
                    f"the full model to backward error {TOL:g}; raise the cutoff")
            vectors = [_converge_pole(family, full, lam, s, x) for lam, s, x in poor]
            for s, omega, x in todo:
                vectors.append(_repair(family, full, s, omega, x))
            V = _enrich(V, M, vectors)
    return ReducedScan(tuple(accepted), ends, red, V, modes, rounds)


def _repair(family, full: _Full, s, omega, x, steps: int = 6) -> np.ndarray:
    """The full mode shape of a crossing near ``(s, omega)``.

    Each step is one inverse iteration on the full model at the current ``(s, omega)``;
    the crossing is then solved again on the projection onto the span of the iterates so
    far (at most ``2 steps`` DOFs, so the solver stays small), which moves ``(s, omega)``
    to the crossing as the iterates approach its mode shape.
    """
    M = full.mats[0]
    W = np.zeros((family.n, 0))
    for _ in range(steps):
        x = full.inverse_step(1j * omega, s, x)
        W = _enrich(W, M, [x])
        sol = _reduced_solution(family.project(W), s, omega, W.T @ (M @ x))
        if sol is None:
            break
        s, omega, y = sol
        x = W @ y
        if full.backward_error(1j * omega, s, x) <= TOL:
            break
    return x


def _converge_pole(family, full: _Full, lam: complex, s: float, x, steps: int = 6):
    """The full mode shape of the pole near ``lam`` at speed ``s``: inverse iteration on the
    full model, the pole updated from the projection onto the span of the iterates."""
    import scipy.linalg

    M = full.mats[0]
    W = np.zeros((family.n, 0))
    for _ in range(steps):
        x = full.inverse_step(lam, s, x)
        W = _enrich(W, M, [x])
        w, Y = scipy.linalg.eig(family.project(W).state_matrix(s))
        j = int(np.argmin(np.abs(w - lam)))
        lam, x = w[j], W @ Y[: W.shape[1], j]
        if full.backward_error(lam, s, x) <= TOL:
            break
    return x


def _poor_end_poles(red: SpeedFamily, V, full: _Full, speeds):
    """Reduced poles at ``speeds`` within :data:`NEAR_AXIS` of the axis (or unstable) whose
    full-model backward error exceeds :data:`TOL`: ``(lambda, speed, full mode shape)``."""
    import scipy.linalg

    out = []
    k = red.n
    for s in speeds:
        w, Y = scipy.linalg.eig(red.state_matrix(s))
        near = (w.imag >= 0) & (w.real > -NEAR_AXIS * np.abs(w))
        for j in np.flatnonzero(near):
            x = V @ Y[:k, j]
            if full.backward_error(w[j], s, x) > TOL:
                out.append((w[j], s, x))
    return out


def checkpoints(lo: float, hi: float, crossing_speeds) -> list[float]:
    """Speeds at which the full model's unstable count is checked: :data:`CHECKS_PER_DECADE`
    log-spaced per decade (``lo`` and ``hi`` included) and the geometric middle of every
    stretch between neighbouring crossings that holds none of them; none within
    :data:`MATCH` (relative) of a crossing, where the count changes."""
    k = max(1, math.ceil(CHECKS_PER_DECADE * math.log10(hi / lo)))
    grid = list(np.geomspace(lo, hi, k + 1))
    grid[0], grid[-1] = lo, hi
    cuts = sorted(crossing_speeds)
    out = [s for s in grid if all(abs(s - c) > MATCH * c for c in cuts)]
    for a, b in zip([lo, *cuts], [*cuts, hi], strict=True):
        if b > a and not any(a < s < b for s in out):
            out.append(math.sqrt(a * b))
    return sorted(out)


def _poles_within(red: SpeedFamily, model: _Full, sigma: complex, s: float, radius: float
                  ) -> np.ndarray:
    """Every pole of the reduced model ``red`` (``model`` its quadratic matrix) within
    ``radius`` of ``sigma`` at speed ``s``: from all its eigenvalues up to
    :data:`REDUCED_DENSE_MAX_DOF` DOFs, else the nearest by shift-invert Arnoldi, their number
    doubled from :data:`NEAR_CUTOFF_POLES` until the farthest found lies outside the disc (so
    none inside is left out; all eigenvalues where Arnoldi does not converge)."""
    import scipy.linalg

    n = red.n
    k = NEAR_CUTOFF_POLES
    while n > REDUCED_DENSE_MAX_DOF and 2 * k < 2 * n - 2:
        try:
            w = model.poles_near(sigma, s, k)
        except CertificationError:  # no convergence: count them all
            break
        if np.abs(w - sigma).max() >= radius:
            return w[np.abs(w - sigma) < radius]
        k *= 2
    w = scipy.linalg.eigvals(red.state_matrix(s), check_finite=False)
    return w[np.abs(w - sigma) < radius]


def full_count_check(family: SpeedFamily, full: _Full, red: SpeedFamily, V, speeds,
                     cutoff_hz: float) -> list:
    """The checkpoints where the full model's unstable count differs from the reduced model's:
    ``(speed, full count, reduced count, vectors)`` each, ``vectors`` the full mode shapes that
    make the reduced model carry the difference (empty if none can be found).

    Up to :data:`DENSE_COUNT_MAX_DOF` DOFs (and at the range ends, ``speeds[0]`` and
    ``speeds[-1]``, up to :data:`FULL_COUNT_MAX_DOF`) the full count is that of every
    eigenvalue of the full state matrix; else of the :data:`NEAR_CUTOFF_POLES` poles nearest
    ``i 2 pi cutoff_hz`` (shift-invert), against the reduced poles in the same disc.
    """
    import scipy.linalg

    sigma = 2j * math.pi * cutoff_hz
    reduced = _Full(red)
    out = []
    for s in speeds:
        if family.n <= DENSE_COUNT_MAX_DOF or (family.n <= FULL_COUNT_MAX_DOF
                                               and s in (speeds[0], speeds[-1])):
            w_red = scipy.linalg.eigvals(red.state_matrix(s), check_finite=False)
            w_full = scipy.linalg.eigvals(family.dense().state_matrix(s), check_finite=False)
        else:
            w_full = full.poles_near(sigma, s, NEAR_CUTOFF_POLES)
            # the disc's edge halfway between the two farthest found: a reduced pole of the
            # farthest full one is then outside with it, to half their distance
            d = np.sort(np.abs(w_full - sigma))
            radius = 0.5 * (d[-2] + d[-1])
            w_full = w_full[np.abs(w_full - sigma) < radius]
            w_red = _poles_within(red, reduced, sigma, s, radius)
        f_unst = w_full[w_full.real > 0]
        r_unst = w_red[w_red.real > 0]
        if len(f_unst) == len(r_unst):
            continue
        # the full unstable poles without a reduced counterpart: their full mode shapes
        lost = [lam for lam in f_unst if lam.imag >= 0 and not np.any(
            np.abs(w_red - lam) <= MATCH * abs(lam))]
        rng = np.random.default_rng(0)
        vectors = [_converge_pole(family, full, lam, s, rng.standard_normal(family.n) + 0j)
                   for lam in lost]
        if not lost:  # the reduced model has unstable poles the full one has not
            k = red.n
            w, Y = scipy.linalg.eig(red.state_matrix(s))
            vectors = [_converge_pole(family, full, w[j], s, V @ Y[:k, j])
                       for j in np.flatnonzero((w.real > 0) & (w.imag >= 0))]
        out.append((s, len(f_unst), len(r_unst), vectors))
    return out
