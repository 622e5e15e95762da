"""One imaginary-axis crossing of a speed family, solved as a CasADi root-finding problem.

At a crossing an eigenvalue is ``lambda = i omega``, so

    (-omega^2 M + i omega C(s) + K(s)) v = 0,     c^H v = 1,

split into real and imaginary parts: ``2n + 2`` real equations in the ``2n + 2``
unknowns ``(s, omega, Re v, Im v)``; ``c`` fixes the scale and phase of ``v``. The
CasADi function is built once per model size ``n`` with every matrix as a symbolic
parameter, so a sweep over parameter sets never rebuilds it.

A first-order family (:class:`~brakectl.models.state_family.StateFamily`, e.g. a closed
loop) has the same equations with ``Q(lambda, s) = lambda I - A(s)``,
``A(s) = A0 + A1/s + s A2 + s^2 A3``: ``(A(s) - i omega I) v = 0``, ``c^H v = 1`` in
``(s, omega, v)``, ``v`` of the state dimension; every function here takes either kind.

Examples
--------
>>> import brakectl
>>> from brakectl.stability.engines.crossing import solve_crossing
>>> fam = brakectl.brake_family(brakectl.preset("paper"))
>>> sol = solve_crossing(fam, 6.6, 10948.0)
>>> round(sol.speed, 3)
6.658
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING

import numpy as np

from brakectl.models.family import MATRICES, SpeedFamily, laurent, laurent_derivative, split
from brakectl.models.state_family import StateFamily
from brakectl.stability.crossing_record import Crossing

if TYPE_CHECKING:
    import casadi as ca

_ABSTOL = 1e-20
"""Newton stops on the step size (``_ABSTOL_STEP``), practically never on the residual: next
to a fold (two crossings about to merge) a scaled residual of 1e-14 still leaves the speed
1e-8 off, so a seed from the polynomial root must not be accepted as it is."""
_ABSTOL_STEP = 1e-12
NEWTON_OPTIONS = {"abstol": _ABSTOL, "abstolStep": _ABSTOL_STEP, "max_iter": 50,
                  "error_on_fail": False, "show_eval_warnings": False}
"""Options of every crossing rootfinder. A Newton iterate may go non-finite from a poor seed
(e.g. a pole pair near the origin): the solve then returns NaN, which the caller refuses or
refines, so CasADi's "NaN detected for output" warnings would only add lines to stderr
around a refusal that says it all in one."""
RESIDUAL_TOL = 1e-13
"""A solution is accepted only with a scaled residual below this."""
_MX_MAX_ITER = 20
"""Newton iterations of the matrix (MX) rootfinder: from a scan's seed it converges in about 6
(relative steps); a seed that does not converge costs 30 ms per iteration at n = 100."""
SX_MAX_N = 16
"""Up to this size the rootfinder is built on scalar (SX) symbols, which solve fastest;
above it on matrix (MX) symbols: SX needs ``6 n^2`` scalar symbols and its graph takes
seconds to build at n = 100, the MX graph is a handful of matrix nodes (built in a fraction
of that, most of it the Jacobian's sparsity). Same equations either way.
The MX rootfinder factors its dense Jacobian with LAPACK LU, several times faster than
``csparse`` at n = 400 (analyses/README.md, "Timings behind choices in the code")."""


def crossing_equations(x, mats, c, scale, imag=None):
    """Residual of the crossing equations as a CasADi expression (SX or MX).

    ``x = (s, omega, Re v, Im v)``; ``mats``, the nine matrices in
    :data:`~brakectl.models.family.MATRICES` order, are ``n x n`` CasADi expressions
    (numbers, symbols, or expressions of design parameters), ``c = (Re c, Im c)`` the
    normalisation vector and ``scale`` the residual scale. The one statement of the
    equations: the rootfinder, the sensitivities and the design NLPs
    (:mod:`brakectl.design`) all use it. ``imag``: the imaginary parts of the nine matrices of
    a complex family (``mats`` then their real parts; ``M`` is real).
    """
    import casadi as ca  # imported where a crossing is first solved, not with the module

    M, C, K = split(mats)
    n = M.shape[0]
    s, w = x[0], x[1]
    vr, vi = x[2 : 2 + n], x[2 + n : 2 + 2 * n]
    cr, ci = c
    Qr = laurent(K, s) - w**2 * M
    Qi = w * laurent(C, s)
    if imag is not None:  # Q = Qr + i Qi with K = Kr + i Ki, C = Cr + i Ci
        _, Ci, Ki = split(imag)
        Qr = Qr - w * laurent(Ci, s)
        Qi = Qi + laurent(Ki, s)
    return ca.vertcat(
        (ca.mtimes(Qr, vr) - ca.mtimes(Qi, vi)) / scale,
        (ca.mtimes(Qr, vi) + ca.mtimes(Qi, vr)) / scale,
        ca.dot(cr, vr) + ca.dot(ci, vi) - 1,
        ca.dot(cr, vi) - ca.dot(ci, vr),
    )


def state_crossing_equations(x, terms, c, scale, imag=None):
    """Residual of the crossing equations of a first-order family as a CasADi expression.

    ``(A(s) - i omega I) v = 0``, ``c^H v = 1`` with ``A(s) = A0 + A1/s + s A2 + s^2 A3``:
    the same ``2N + 2`` rows as :func:`crossing_equations`, for ``terms = (A0, A1, A2, A3)``
    (``N x N`` CasADi expressions: numbers, symbols, or expressions of design unknowns, e.g.
    ``A0 + t dA`` with a feedback gain ``t`` in :mod:`brakectl.feedback.smallest_gain`);
    ``x``, ``c`` and ``scale`` as there.
    """
    import casadi as ca

    A0, A1, A2, A3 = terms
    n = A0.shape[0]
    s, w = x[0], x[1]
    vr, vi = x[2 : 2 + n], x[2 + n : 2 + 2 * n]
    cr, ci = c
    A = laurent((A1, A0, A2, A3), s)
    re, im = ca.mtimes(A, vr), ca.mtimes(A, vi)
    if imag is not None:  # A = Ar + i Ai: the imaginary parts of the four terms
        B0, B1, B2, B3 = imag
        Ai = laurent((B1, B0, B2, B3), s)
        re, im = re - ca.mtimes(Ai, vi), im + ca.mtimes(Ai, vr)
    return ca.vertcat(
        (re + w * vi) / scale,
        (im - w * vr) / scale,
        ca.dot(cr, vr) + ca.dot(ci, vi) - 1,
        ca.dot(cr, vi) - ca.dot(ci, vr),
    )


_K = len(MATRICES)
"""Matrices of a speed family in the parameter vector of its rootfinder."""


def _complex_equations(equations, x, p, n: int, k: int):
    """``equations`` of a complex family from ``p``: ``2 k`` matrices (real parts, then
    imaginary parts), ``c`` and the scale."""
    mats, c, scale = unpack_symbols(p, n, 2 * k)
    return equations(x, mats[:k], c, scale, imag=mats[k:])


@functools.cache
def crossing_rootfinder(n: int, is_complex: bool = False) -> ca.Function:
    """CasADi Newton rootfinder ``(x0, p) -> x`` for an ``n``-DOF crossing (built once).

    ``p`` is the vector of :func:`pack_parameters`. Scalar (SX) symbols up to
    :data:`SX_MAX_N` DOFs, matrix (MX) symbols above (see there). ``is_complex``: a family
    with complex matrices, ``p`` holding their real and imaginary parts (SX only).
    """
    import casadi as ca

    opts = NEWTON_OPTIONS
    if is_complex:
        x = ca.SX.sym("x", 2 * n + 2)
        p = ca.SX.sym("p", 2 * _K * n * n + 2 * n + 1)
        g = ca.Function("complex_crossing_residual", [x, p],
                        [_complex_equations(crossing_equations, x, p, n, _K)])
        return ca.rootfinder("complex_crossing", "newton", g, opts)
    if n <= SX_MAX_N:
        x = ca.SX.sym("x", 2 * n + 2)
        p = ca.SX.sym("p", _K * n * n + 2 * n + 1)
        g = ca.Function("crossing_residual", [x, p],
                        [crossing_equations(x, *unpack_symbols(p, n, _K))])
        return ca.rootfinder("crossing", "newton", g, opts)
    # Newton runs in x / d, d = (speed0, omega0, 1, ..., 1) from the start: the step
    # tolerance is then relative for speed and frequency (an absolute 1e-12 on omega ~ 3e4
    # rad/s is below its rounding, and Newton ran all 50 iterations).
    xs = ca.MX.sym("x_scaled", 2 * n + 2)
    d = ca.MX.sym("d", 2 * n + 2)
    mats = [ca.MX.sym(name, n, n) for name in MATRICES]
    c = (ca.MX.sym("c_re", n), ca.MX.sym("c_im", n))
    scale = ca.MX.sym("scale")
    g = ca.Function("crossing_residual", [xs, d, *mats, *c, scale],
                    [crossing_equations(xs * d, mats, c, scale)])
    rf = ca.rootfinder("crossing_matrices", "newton", g,
                       {**opts, "linear_solver": "lapacklu", "max_iter": _MX_MAX_ITER})
    x0 = ca.MX.sym("x0", 2 * n + 2)
    p = ca.MX.sym("p", _K * n * n + 2 * n + 1)
    mats_p, c_p, scale_p = unpack_symbols(p, n, _K)
    d0 = ca.vertcat(ca.fmax(ca.fabs(x0[:2]), 1e-300), ca.DM.ones(2 * n))
    return ca.Function("crossing", [x0, p], [d0 * rf(x0 / d0, d0, *mats_p, *c_p, scale_p)])


def unpack_symbols(p, n: int, k: int):
    """``(matrices, (Re c, Im c), scale)`` from a symbolic parameter vector packed by
    :func:`pack_parameters`: ``k`` matrices of ``n x n`` (the nine of a speed family, 4 of a
    first-order one), then ``Re c``, ``Im c`` and the scale (entries after it are ignored)."""
    import casadi as ca

    mats = [ca.reshape(p[j * n * n : (j + 1) * n * n], n, n) for j in range(k)]
    c = (p[k * n * n : k * n * n + n], p[k * n * n + n : k * n * n + 2 * n])
    return mats, c, p[k * n * n + 2 * n]


@functools.cache
def state_rootfinder(n: int, is_complex: bool = False) -> ca.Function:
    """CasADi Newton rootfinder ``(x0, p) -> x`` for a crossing of an ``n``-state first-order
    family: ``(A(s) - i omega I) v = 0``, ``c^H v = 1`` (built once per size; complex
    terms: their real and imaginary parts in ``p``)."""
    import casadi as ca

    x = ca.SX.sym("x", 2 * n + 2)
    k = 8 if is_complex else 4
    p = ca.SX.sym("p", k * n * n + 2 * n + 1)
    g = ca.Function("state_crossing_residual", [x, p], [
        _complex_equations(state_crossing_equations, x, p, n, 4) if is_complex
        else state_crossing_equations(x, *unpack_symbols(p, n, 4))])
    return ca.rootfinder("state_crossing", "newton", g, NEWTON_OPTIONS)


@functools.cache
def continuation_solver(n: int, length: int) -> ca.Function:
    """``length`` chained Newton solves ``(x0, P, S) -> X`` (built once per length).

    Step ``i`` starts from the previous solution's mode shape ``v`` with the predicted
    speed and frequency ``S[:, i]`` (predictor), and corrects with Newton on the crossing
    equations with parameters ``P[:, i]`` — continuation along a boundary in one call.
    """
    import casadi as ca

    rf = crossing_rootfinder(n)
    x = ca.MX.sym("x", 2 * n + 2)
    p = ca.MX.sym("p", rf.size1_in(1))
    guess = ca.MX.sym("guess", 2)
    step = ca.Function("continuation_step", [x, p, guess], [rf(ca.vertcat(guess, x[2:]), p)])
    return step.mapaccum("crossing_continuation", length)


def qep_matrix(mats, lam, speed) -> np.ndarray:
    """``Q(lambda, s) = lambda^2 M + lambda C(s) + K(s)``; batched over leading axes.

    ``mats`` is the nine matrices in :data:`~brakectl.models.family.MATRICES` order (see
    :func:`brakectl.stability.engines.hurwitz.family_arrays`) or a :class:`SpeedFamily`; for a
    :class:`StateFamily` it is ``lambda I - A(s)``.
    """
    if isinstance(mats, StateFamily):
        lam = np.asarray(lam)[..., None, None]
        return lam * np.eye(mats.n) - mats.state_matrix(speed)
    M, C, K = split(_arrays(mats))
    lam = np.asarray(lam)[..., None, None]
    s = np.asarray(speed, dtype=float)[..., None, None]
    return lam**2 * M + lam * laurent(C, s) + laurent(K, s)


def _arrays(mats):
    if isinstance(mats, SpeedFamily):
        return mats.arrays()  # the solver's algebra is dense (``lam * M`` on sparse is a matmul)
    return mats


def null_vectors(Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Right and left singular vectors of the smallest singular value (batched)."""
    U, _, Vh = np.linalg.svd(Q)
    return Vh[..., -1, :].conj(), U[..., :, -1]


def residual_scale(mats, speed, omega) -> np.ndarray:
    """Size of the terms of ``Q(i omega, s)``: divides the residual rows (batched)."""
    if isinstance(mats, StateFamily):
        a = np.abs(mats.state_matrix(speed)).max(axis=(-2, -1))
        return np.maximum(a, np.abs(np.asarray(omega, dtype=float)))
    M, C, K = split(_arrays(mats))
    s = np.asarray(speed, dtype=float)[..., None, None]
    big = np.abs(np.asarray(omega, dtype=float))
    k = np.abs(laurent(K, s)).max(axis=(-2, -1))
    c = np.abs(laurent(C, s)).max(axis=(-2, -1))
    return np.maximum.reduce([k, big**2 * np.abs(M).max(axis=(-2, -1)), big * c])


def pack_parameters(mats, c, scale) -> np.ndarray:
    """CasADi parameter vector(s): the nine matrices column-major, ``Re c``, ``Im c``, scale.

    With batched ``mats`` (each (m, n, n)), ``c`` (m, n) and ``scale`` (m,) the result has
    one column per member, shape (9 n^2 + 2 n + 1, m). For a first-order family the four
    matrices ``A0..A3`` take the place of the nine (4 N^2 + 2 N + 1 entries).
    """
    mats = mats.terms if isinstance(mats, StateFamily) else _arrays(mats)
    if any(np.iscomplexobj(m) for m in mats):  # real parts, then imaginary parts
        mats = [np.real(m) for m in mats] + [np.imag(m) for m in mats]
    batch = mats[0].shape[:-2]
    cols = [np.swapaxes(m, -1, -2).reshape(batch + (-1,)) for m in mats]
    c = np.asarray(c, dtype=complex)
    p = np.concatenate(cols + [c.real, c.imag, np.asarray(scale, dtype=float)[..., None]],
                       axis=-1)
    return p.T


def crossing_residual(mats, speed, omega, v, scale) -> np.ndarray:
    """``|Q(i omega, s) v| / (scale |v|)`` (batched)."""
    Q = qep_matrix(mats, 1j * np.asarray(omega), speed)
    r = np.linalg.norm(np.einsum("...ij,...j->...i", Q, v), axis=-1)
    return r / (np.asarray(scale) * np.linalg.norm(v, axis=-1))


def unpack_solution(x: np.ndarray, n: int):
    """``(speed, omega, v)`` from solver output (2n + 2,) or (2n + 2, m)."""
    x = np.asarray(x)
    v = np.empty(x[2 : 2 + n].shape, dtype=complex)  # no arithmetic: a NaN iterate stays quiet
    v.real, v.imag = x[2 : 2 + n], x[2 + n : 2 + 2 * n]
    return x[0], x[1], v.T


def solve_crossing(family: SpeedFamily | StateFamily, speed0: float, omega0: float,
                   v0: np.ndarray | None = None) -> Crossing | None:
    """Newton solve of the crossing equations from ``(speed0, omega0, v0)``.

    ``family`` is quadratic (``v`` of the DOFs) or first order (``v`` of the states).
    ``v0`` defaults to the null vector of ``Q(i omega0, speed0)``. Returns ``None`` when
    Newton does not converge to a positive speed with a small residual; the caller then
    refines its bracket (nothing unverified is ever returned to a user).

    The :class:`~brakectl.stability.crossing_record.Crossing` it returns holds the speed
    (``value``), ``omega`` (``>= 0`` for a real family; signed, ``lambda = i omega``, for a
    complex one), the unit mode shape and the residual; the engine that called it adds the
    direction, the slope and its bracket.
    """
    n = family.n
    if v0 is None:
        v0, _ = null_vectors(qep_matrix(family, 1j * omega0, speed0))
    v0 = np.asarray(v0, dtype=complex)
    v0 = v0 / np.linalg.norm(v0)  # c = v0: c^H v0 = 1 and |v| = O(1)
    scale = residual_scale(family, speed0, omega0)
    x0 = np.concatenate([[speed0, omega0], v0.real, v0.imag])
    cplx = is_complex(family)
    rootfinder = state_rootfinder if isinstance(family, StateFamily) else crossing_rootfinder
    solver = rootfinder(n, True) if cplx else rootfinder(n)
    x = np.asarray(solver(x0, pack_parameters(family, v0, scale))).ravel()
    s, w, v = unpack_solution(x, n)
    s, w = float(s), float(w)
    if not (np.all(np.isfinite(x)) and s > 0):
        return None
    residual = float(crossing_residual(family, s, w, v, scale))
    if residual > RESIDUAL_TOL:
        return None
    v = v / np.linalg.norm(v)
    if cplx:  # no mirror image: the sign of omega says which half of the axis
        return Crossing(value=s, omega=w, mode_shape=v, residual=residual)
    return Crossing(value=s, omega=abs(w), mode_shape=v if w >= 0 else v.conj(),
                    residual=residual)


def is_complex(family) -> bool:
    """True for a family with complex matrices (its spectrum has no mirror symmetry)."""
    if isinstance(family, StateFamily):
        return any(np.iscomplexobj(A) for A in family.terms)
    return bool(getattr(family, "is_complex", False))


def eigenvalue_slope(mats, lam, speed) -> np.ndarray:
    """``d lambda / d s`` of the simple eigenvalue ``lam`` at speed ``s`` (batched).

    From first-order perturbation of ``Q(lambda(s), s) v = 0`` with right and left null
    vectors ``v``, ``u``: ``d lambda / d s = -(u^H dQ/ds v) / (u^H dQ/dlambda v)``.
    For a first-order family ``dQ/ds = -A'(s)`` and ``dQ/dlambda = I``.
    """
    v, u = null_vectors(qep_matrix(mats, lam, speed))
    if isinstance(mats, StateFamily):
        dA = np.vectorize(mats.state_matrix_derivative, signature="()->(n,n)")(
            np.asarray(speed, dtype=float))
        num = np.einsum("...i,...ij,...j->...", u.conj(), dA, v)
        return num / np.einsum("...i,...i->...", u.conj(), v)
    M, C, K = split(_arrays(mats))
    lam = np.asarray(lam)[..., None, None]
    s = np.asarray(speed, dtype=float)[..., None, None]
    dQ_ds = lam * laurent_derivative(C, s) + laurent_derivative(K, s)
    dQ_dl = 2 * lam * M + laurent(C, s)
    num = np.einsum("...i,...ij,...j->...", u.conj(), dQ_ds, v)
    den = np.einsum("...i,...ij,...j->...", u.conj(), dQ_dl, v)
    return -num / den


NEWTON_MAX_ITER = 20
"""Iterations of :func:`newton_crossing` (from a block scan's seed it takes about 5)."""
_NEWTON_NOISE = 1e-9
"""Below this relative step, a step not half the previous one is rounding noise (e.g.
1e-11 rad/s steps at 16 rad/s, just above ``_ABSTOL_STEP``): :func:`newton_crossing`
stops there instead of running all its iterations."""


def _pencil(family, arrays, lam: complex, s: float):
    """``(Q, dQ/ds, dQ/dlambda)`` at ``(lam, s)`` for a quadratic or first-order family."""
    if isinstance(family, StateFamily):
        eye = np.eye(family.n)
        return lam * eye - family.state_matrix(s), -family.state_matrix_derivative(s), eye
    M, C, K = split(arrays)
    Cs = laurent(C, s)
    Q = lam * lam * M + lam * Cs + laurent(K, s)
    return Q, lam * laurent_derivative(C, s) + laurent_derivative(K, s), 2 * lam * M + Cs


def newton_crossing(family: SpeedFamily | StateFamily, speed0: float, omega0: float,
                    v0: np.ndarray) -> Crossing | None:
    """:func:`solve_crossing`'s equations solved by a plain Newton iteration in numpy.

    The same ``2n + 2`` real equations and unknowns, the same normalisation ``c = v0`` and
    residual scale, the same step tolerance (relative in speed and frequency; or a step
    that stopped shrinking below :data:`_NEWTON_NOISE`) and the same acceptance (a scaled
    residual below :data:`RESIDUAL_TOL`); the Jacobian
    ``[[Q, Q_s v, i Q_lambda v], [c^H, 0, 0]]`` is formed and factored directly (one real
    LU of size ``2n + 2`` per iteration), with no rootfinder to build. For the block scan,
    whose crossings are then certified on a full sample: ``None`` where Newton does not
    converge, and the caller may try :func:`solve_crossing`.
    """
    import scipy.linalg

    n = family.n
    arrays = None if isinstance(family, StateFamily) else _arrays(family)
    v = np.asarray(v0, dtype=complex)
    c = v / np.linalg.norm(v)
    v = c.copy()
    scale = float(residual_scale(family if arrays is None else arrays, speed0, omega0))
    s, w = float(speed0), float(omega0)
    d = np.concatenate([[abs(s), max(abs(w), 1e-300)], np.ones(2 * n)])
    J = np.zeros((2 * n + 2, 2 * n + 2))
    last = np.inf
    for _ in range(NEWTON_MAX_ITER):
        if not (s > 0 and np.isfinite(s) and np.isfinite(w)):
            return None
        Q, Qs, Ql = _pencil(family, arrays, 1j * w, s)
        F = np.concatenate([(Q @ v) / scale, [np.vdot(c, v) - 1]])
        cols = (Qs @ v / scale, 1j * (Ql @ v) / scale)
        Qr, Qi = Q.real / scale, Q.imag / scale
        J[:n, :n], J[:n, n:2 * n], J[n:2 * n, :n], J[n:2 * n, n:2 * n] = Qr, -Qi, Qi, Qr
        for k, col in enumerate(cols):
            J[:n, 2 * n + k], J[n:2 * n, 2 * n + k] = col.real, col.imag
        J[2 * n, :n], J[2 * n, n:2 * n] = c.real, c.imag  # Re c^H dv
        J[2 * n + 1, :n], J[2 * n + 1, n:2 * n] = -c.imag, c.real  # Im c^H dv
        rhs = -np.concatenate([F[:n].real, F[:n].imag, [F[n].real, F[n].imag]])
        try:
            step = scipy.linalg.lu_solve(scipy.linalg.lu_factor(J, check_finite=False), rhs,
                                         check_finite=False)
        except (ValueError, np.linalg.LinAlgError):
            return None
        if not np.all(np.isfinite(step)):
            return None
        v = v + step[:n] + 1j * step[n:2 * n]
        s, w = s + step[2 * n], w + step[2 * n + 1]
        size = float(np.max(np.abs(step) / d))
        if size <= _ABSTOL_STEP or (size < _NEWTON_NOISE and size > 0.5 * last):
            break  # converged, or no longer converging at the rounding level
        last = size
    else:
        return None
    if not s > 0:
        return None
    s, w = float(s), float(w)
    residual = float(crossing_residual(family if arrays is None else arrays, s, w, v, scale))
    if not residual <= RESIDUAL_TOL:
        return None
    v = v / np.linalg.norm(v)
    if is_complex(family):
        return Crossing(value=s, omega=w, mode_shape=v, residual=residual)
    return Crossing(value=s, omega=abs(w), mode_shape=v if w >= 0 else v.conj(),
                    residual=residual)
