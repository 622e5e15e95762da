"""Linear time-periodic systems ``x' = A(t) x``, ``A(t + T) = A(t)``, and their monodromy.

The monodromy matrix ``Phi(T)`` is the state transition over one period: ``x(T) = Phi x(0)``.
Its eigenvalues are the Floquet multipliers (:func:`brakectl.floquet`). Two kinds of system:

- :meth:`PeriodicSystem.piecewise`: ``A`` constant on each of a sequence of segments; the
  monodromy is the exact product of matrix exponentials
  ``expm(A_m d_m) ... expm(A_1 d_1)`` (``scipy.linalg.expm``, Pade with scaling and squaring).
- :meth:`PeriodicSystem.smooth`: ``A(t)`` a CasADi ``Function`` (``t -> n x n``) or a Python
  callable; the monodromy comes from the variational equation ``Phi' = A(t) Phi``,
  ``Phi(0) = I``, integrated by CasADi's CVODES (Adams, for a CasADi function) or by a
  fourth-order Magnus integrator with step doubling to ``rtol`` (for a Python callable),
  restarted at every ``breaks`` instant (where ``A`` may jump) and over pieces short enough
  that no entry of a piece's transition underflows.

Examples
--------
>>> import numpy as np
>>> from brakectl.dynamics.periodic import PeriodicSystem
>>> sys = PeriodicSystem.piecewise([(1.0, np.array([[-1.0]])), (2.0, np.array([[0.5]]))])
>>> sys.period, round(float(sys.monodromy()[0, 0]), 12)
(3.0, 1.0)
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

CYCLES_PER_PIECE = 20.0
"""Longest piece of a smooth system's integration, in periods of its fastest eigenvalue
(``|lambda| t / 2 pi``) sampled along the period: each piece's transition is integrated from
the identity, so decay over the period cannot drive it below the absolute tolerance."""

CVODES_ERROR = 100.0
"""Error of a CVODES transition estimated as this many times ``rtol`` of its norm (the
global error of a tolerance-controlled integration exceeds its local tolerance: measured
30 times ``rtol`` on Mathieu's equation at its characteristic values)."""

ROUNDING = np.finfo(float).eps / 2
"""Unit roundoff of double precision."""

MAX_PIECES = 2000
"""Most pieces a smooth system's period may need (about 20 minutes of Magnus integration for
the coupled model's tilt block); a longer period is refused with a ValueError instead of
running for hours or exhausting memory (the coupled model below about 0.01 rad/s)."""


def _square(A, what: str) -> np.ndarray:
    A = np.asarray(A, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1] or A.shape[0] == 0:
        raise ValueError(f"{what} must be a square matrix, got shape {A.shape}")
    if not np.all(np.isfinite(A)):
        raise ValueError(f"{what} has non-finite entries")
    return A


def _duration(d, what: str) -> float:
    d = float(d)
    if not (math.isfinite(d) and d >= 0):
        raise ValueError(f"{what} must be a finite duration >= 0 s, got {d!r}")
    return d


@dataclass(frozen=True, eq=False)
class PeriodicSystem:
    """``x' = A(t) x`` with period :attr:`period`; build with :meth:`piecewise` or :meth:`smooth`.

    Attributes
    ----------
    period : float
        ``T`` (s).
    size : int
        State dimension ``n``.
    segments : tuple of (float, ndarray) or None
        ``(duration, A)`` of a piecewise-constant system, in time order.
    matrix : callable or casadi.Function or None
        ``A(t)`` of a smooth system.
    breaks : tuple of float
        Instants in ``(0, T)`` where a smooth ``A(t)`` may jump (the integration restarts).
    rtol : float
        Relative tolerance of a smooth system's integration.
    """

    period: float
    size: int
    segments: tuple | None = None
    matrix: Callable | None = None
    breaks: tuple = ()
    rtol: float = 1e-12
    vectorized: bool = False

    def __repr__(self) -> str:
        kind = (f"{len(self.segments)} constant segments" if self.segments is not None
                else "smooth")
        return f"PeriodicSystem(period={self.period:.6g} s, size={self.size}, {kind})"

    @classmethod
    def piecewise(cls, segments: Sequence) -> PeriodicSystem:
        """A system with ``A`` constant on consecutive segments ``[(duration, A), ...]``.

        Parameters
        ----------
        segments : sequence of (float, array_like)
            Durations (s, >= 0, positive sum) and the constant ``n x n`` matrix on each.

        Examples
        --------
        >>> import numpy as np
        >>> from brakectl.dynamics.periodic import PeriodicSystem
        >>> PeriodicSystem.piecewise([(0.5, -np.eye(2)), (0.5, np.zeros((2, 2)))]).period
        1.0
        """
        segs = []
        for i, seg in enumerate(segments):
            try:
                d, A = seg
            except (TypeError, ValueError):
                raise ValueError(f"segment {i} is not a pair (duration, A)") from None
            segs.append((_duration(d, f"duration of segment {i}"), _square(A, f"A of segment {i}")))
        if not segs:
            raise ValueError("a piecewise periodic system needs at least one segment")
        n = segs[0][1].shape[0]
        if any(A.shape != (n, n) for _, A in segs):
            raise ValueError(f"all segment matrices must be {n} x {n}")
        period = sum(d for d, _ in segs)
        if not period > 0:
            raise ValueError("the segment durations add up to a period of 0 s")
        return cls(period=period, size=n, segments=tuple(segs))

    @classmethod
    def smooth(cls, A, period: float, *, breaks: Sequence[float] = (),
               rtol: float = 1e-12, vectorized: bool = False) -> PeriodicSystem:
        """A system with ``A(t)`` given as a CasADi function or a Python callable.

        Parameters
        ----------
        A : casadi.Function or callable
            ``t -> n x n`` matrix for ``0 <= t <= T`` (one scalar input and one output for a
            CasADi function).
        period : float
            ``T`` (s > 0).
        breaks : sequence of float, optional
            Instants in ``(0, T)`` where ``A`` jumps; the integration restarts there.
        rtol : float
            Relative tolerance of the integration (absolute: ``rtol`` times 1e-3 on a
            transition started from the identity).
        vectorized : bool
            A Python ``A`` takes an array of instants and returns a stack ``(len, n, n)``.

        Examples
        --------
        >>> import numpy as np
        >>> from brakectl.dynamics.periodic import PeriodicSystem
        >>> s = PeriodicSystem.smooth(lambda t: np.array([[-1.0 - np.cos(t)]]), 2 * np.pi)
        >>> round(float(s.monodromy()[0, 0] * np.exp(2 * np.pi)), 9)
        1.0
        """
        period = _duration(period, "period")
        if period <= 0:
            raise ValueError("period must be > 0 s")
        br = sorted(float(b) for b in breaks)
        if any(not (0 < b < period) for b in br):
            raise ValueError(f"breaks must lie strictly inside (0, {period:g}) s")
        if not (0 < rtol < 1e-2):
            raise ValueError(f"rtol must be in (0, 1e-2), got {rtol!r}")
        if vectorized and not _is_casadi(A):
            A0 = _square(np.asarray(A(np.zeros(1)), dtype=float)[0], "A(0)")
        else:
            A0 = _square(_evaluate(A, 0.0), "A(0)")
        return cls(period=period, size=A0.shape[0], matrix=A, breaks=tuple(br), rtol=rtol,
                   vectorized=vectorized)

    def matrix_at(self, t: float) -> np.ndarray:
        """``A(t)`` for ``0 <= t < T`` (taken modulo ``T``)."""
        t = float(t) % self.period
        if self.segments is None:
            if self.vectorized and not _is_casadi(self.matrix):
                return np.asarray(self.matrix(np.array([t])), dtype=float)[0]
            return np.asarray(_evaluate(self.matrix, t), dtype=float)
        start = 0.0
        for d, A in self.segments:
            if t < start + d:
                return A
            start += d
        return self.segments[-1][1]

    def sample_matrices(self) -> list[np.ndarray]:
        """``A`` on each segment, or at 16 instants and next to every break (smooth)."""
        if self.segments is not None:
            return [A for _, A in self.segments]
        edges = [0.0, *self.breaks, self.period]
        times = np.concatenate([np.linspace(a, b, 9)[:-1] + 1e-9 * (b - a)
                                for a, b in zip(edges[:-1], edges[1:], strict=True)])
        return [self.matrix_at(t) for t in times]

    def monodromy(self) -> np.ndarray:
        """The state transition ``Phi(T)`` over one period (``n x n``)."""
        Phi = np.eye(self.size)
        for factor in self.factors():
            Phi = factor.matrix @ Phi
        return Phi

    def factors(self) -> list[Transition]:
        """The transitions whose product (last first) is the monodromy, in time order, each
        with an estimate of its error (see :class:`Transition`)."""
        if self.segments is not None:
            return [expm_factor(A * d) for d, A in self.segments]
        edges = [0.0, *self.breaks, self.period]
        fastest = max(float(np.abs(np.linalg.eigvals(A)).max()) for A in self.sample_matrices())
        counts = [max(1, math.ceil((b - a) * fastest / (2 * math.pi * CYCLES_PER_PIECE)))
                  for a, b in zip(edges[:-1], edges[1:], strict=True)]
        if sum(counts) > MAX_PIECES:
            cycles = self.period * fastest / (2 * math.pi)
            raise ValueError(f"the period {self.period:.6g} s spans {cycles:.3g} periods of "
                             f"the fastest eigenvalue ({fastest:.4g} 1/s): more than "
                             f"{MAX_PIECES} integration pieces of {CYCLES_PER_PIECE:g} periods "
                             "each; too long to integrate")
        out = []
        for a, b, pieces in zip(edges[:-1], edges[1:], counts, strict=True):
            grid = np.linspace(a, b, pieces + 1)
            out.extend(self._transition(lo, hi) for lo, hi in zip(grid[:-1], grid[1:],
                                                                  strict=True))
        return out

    def _transition(self, a: float, b: float) -> Transition:
        """``Phi(b, a)`` from the variational equation, started from the identity at ``a``."""
        n = self.size
        if _is_casadi(self.matrix):
            F = _casadi_transition(self.matrix, n, self.rtol)
            out = F(x0=np.eye(n).reshape(-1, order="F"), p=[a, b - a])["xf"]
            out = np.asarray(out, dtype=float).reshape(n, n, order="F")
            d = _balancing(out)
            size = np.linalg.norm(out / d[:, None] * d[None, :], 2)
            return Transition(out, d, CVODES_ERROR * self.rtol * size)
        if self.vectorized:
            fn = self.matrix
        else:
            def fn(times):
                return np.array([np.asarray(self.matrix(t), dtype=float) for t in times])
        Phi, err = _magnus(fn, a, b, self.rtol)
        d = _balancing(Phi)  # states of different units: the error in the balanced scaling
        return Transition(Phi, d, float(np.linalg.norm(err / d[:, None] * d[None, :], 2)))


def _magnus_product(A, a: float, b: float, steps: int) -> np.ndarray:
    """Fourth-order Magnus integrator (two Gauss points) with ``steps`` equal steps;
    ``A`` maps an array of instants to a stack of matrices."""
    h = (b - a) / steps
    starts = a + h * np.arange(steps)
    c = math.sqrt(3.0) / 6.0
    A1 = np.asarray(A(starts + (0.5 - c) * h), dtype=float)
    A2 = np.asarray(A(starts + (0.5 + c) * h), dtype=float)
    omega = 0.5 * h * (A1 + A2) + (math.sqrt(3.0) / 12.0) * h * h * (A2 @ A1 - A1 @ A2)
    E = expm_stack(omega)
    Phi = np.eye(A1.shape[1])
    for Ei in E:
        Phi = Ei @ Phi
    return Phi


def expm_stack(M: np.ndarray) -> np.ndarray:
    """``expm`` of a stack ``(..., n, n)`` of similar matrices, balanced first.

    One diagonal similarity ``D`` (LAPACK balancing of the stack's mean, powers of 2, so
    exact) scales every matrix: ``expm(M) = D expm(D^-1 M D) D^-1``. States of very
    different scales (metres and radians, positions and velocities) otherwise inflate the
    norm that scaling and squaring works from, and with it the cost and the rounding.
    """
    from scipy.linalg import expm, matrix_balance

    M = np.asarray(M, dtype=float)
    flat = M.reshape(-1, *M.shape[-2:])
    _, (d, _perm) = matrix_balance(np.abs(flat).mean(axis=0), permute=False, separate=True)
    scaled = M / d[:, None] * d[None, :]
    return expm(scaled) * d[:, None] / d[None, :]


@dataclass(frozen=True, eq=False)
class Transition:
    """One transition of the monodromy's product and an estimate of its error.

    Attributes
    ----------
    matrix : ndarray (n, n)
        The computed transition ``F``.
    scale : ndarray (n,)
        The diagonal ``d`` it was computed in: ``F = diag(d) F_s diag(d)^-1`` exactly, and
        ``error`` is the error of ``F_s`` (ones for an integrated piece).
    error : float
        Estimate of ``|F_s - exact|`` (2-norm).
    """

    matrix: np.ndarray
    scale: np.ndarray
    error: float


def _balancing(M: np.ndarray) -> np.ndarray:
    """Diagonal ``d`` (powers of 2) that balances ``|M|``: ``M / d[:, None] * d[None, :]``."""
    from scipy.linalg import matrix_balance

    return matrix_balance(np.abs(M), permute=False, separate=True)[1][0]


def expm_factor(M: np.ndarray) -> Transition:
    """``expm(M)`` (balanced, :func:`expm_stack`) and an estimate of its rounding error.

    The estimate is the difference to the same exponential computed another way, as
    ``expm(M / 3)`` cubed (a different Pade argument, so the two roundings are independent;
    halving would repeat the same scaling and squaring exactly), doubled, and at least
    ``n`` units of rounding of ``|F_s|``: scaling and squaring has no useful a-priori bound
    for a non-normal ``M`` (Higham 2005), and for an oscillator over a few periods its
    rounding reaches 500 units (measured against mpmath on Meissner's equation).
    """
    from scipy.linalg import expm

    M = np.asarray(M, dtype=float)
    d = _balancing(M)
    Ms = M / d[:, None] * d[None, :]
    F = expm(Ms)
    third = expm(Ms / 3.0)
    n = M.shape[0]
    error = max(2.0 * np.linalg.norm(F - third @ third @ third, 2),
                n * ROUNDING * np.linalg.norm(F, 2))
    return Transition(F * d[:, None] / d[None, :], d, float(error))


def _magnus(A, a: float, b: float, rtol: float) -> tuple[np.ndarray, np.ndarray]:
    """``Phi(b, a)`` by the Magnus integrator, steps doubled until two results agree to
    ``rtol`` (Richardson estimate of the fourth-order error), and that estimate per entry."""
    steps = 8
    prev = _magnus_product(A, a, b, steps)
    while True:
        steps *= 2
        cur = _magnus_product(A, a, b, steps)
        err = np.abs(cur - prev).max() / 15.0
        if err <= rtol * np.abs(cur).max():
            # the estimate of the uncorrected result's error, entry by entry (the corrected
            # result returned is more accurate)
            return cur + (cur - prev) / 15.0, np.abs(cur - prev) / 15.0
        if steps >= 2 ** 20:
            raise ValueError(f"the Magnus integration of the variational equation did not "
                             f"converge on [{a:g}, {b:g}] s (estimate {err:.1e})")
        prev = cur


def _is_casadi(A) -> bool:
    import casadi as ca

    return isinstance(A, ca.Function)


def _evaluate(A, t: float) -> np.ndarray:
    if _is_casadi(A):
        if A.n_in() != 1 or A.n_out() != 1:
            raise ValueError("a CasADi A(t) must have one input (t) and one output (A)")
        return np.asarray(A(t), dtype=float)
    try:
        return np.asarray(A(t), dtype=float)
    except TypeError as exc:
        raise ValueError(f"A(t) must be a CasADi Function or a callable of t: {exc}") from None


_CASADI_CACHE: dict = {}


def _casadi_transition(A, n: int, rtol: float):
    """CVODES integrator of ``Phi' = A(t) Phi`` over ``[a, a + d]``, ``p = (a, d)``, with
    time scaled to ``[0, 1]``; built once per (function, size, tolerance)."""
    key = (id(A), n, rtol)
    hit = _CASADI_CACHE.get(key)
    if hit is not None and hit[0] is A:
        return hit[1]
    import casadi as ca

    X = ca.SX.sym("Phi", n * n)
    tau = ca.SX.sym("tau")
    p = ca.SX.sym("p", 2)
    At = A(p[0] + tau * p[1])
    ode = p[1] * ca.reshape(ca.mtimes(At, ca.reshape(X, n, n)), n * n, 1)
    F = ca.integrator("monodromy", "cvodes", {"x": X, "t": tau, "p": p, "ode": ode}, 0.0, 1.0,
                      {"reltol": rtol, "abstol": rtol * 1e-3, "max_num_steps": 10 ** 7,
                       "linear_multistep_method": "adams",
                       "nonlinear_solver_iteration": "functional"})
    _CASADI_CACHE[key] = (A, F)
    return F
