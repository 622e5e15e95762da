"""Periodic orbits by orthogonal collocation: the residual, its Jacobian, monodromy, amplitude.

A cycle of ``x' = F(x, s)`` with period ``T`` is ``x(tau)``, ``tau = t / T`` in ``[0, 1]``, on
``m`` equal intervals, on each a polynomial of degree ``d`` through its start and ``d``
Gauss-Legendre points (AUTO's and MatCont's discretisation; the mesh values converge with
order ``2 d``). The unknowns, scaled to order one, are ``y = [X, T / T0, (s - s0) / W]``
(``X``: the states at the ``m (d + 1)`` nodes divided by the state scale ``S``); the
equations are the collocation equations, continuity at each interval's end (the last wraps to
the first: periodicity) and the integral phase condition ``int <x, x_ref'> dtau = 0`` against
a reference cycle. :class:`Collocation` builds the residual and its sparse Jacobian as CasADi
``Function``s once per model and mesh; scales, reference and speed are their inputs.

Examples
--------
>>> import numpy as np
>>> from brakectl.nonlinear.collocation import gauss_scheme
>>> tau, Dm, E, B = gauss_scheme(2)
>>> round(float(B.sum()), 12)     # quadrature weights on [0, 1]
1.0
"""

from __future__ import annotations

import numpy as np


def gauss_scheme(d: int):
    """``(tau, Dm, E, B)`` of degree ``d``: nodes ``tau`` (0 then the ``d`` Gauss-Legendre
    points in ``(0, 1)``), ``Dm[j, i] = l_j'(tau_i)`` at the collocation points, ``E[j] =
    l_j(1)`` (end value), ``B[i]`` the Gauss weights."""
    g, w = np.polynomial.legendre.leggauss(d)
    tau = np.concatenate([[0.0], (g + 1) / 2])
    B = w / 2
    Dm = np.zeros((d + 1, d))
    E = np.zeros(d + 1)
    for j in range(d + 1):
        others = np.delete(tau, j)
        p = np.poly1d(np.poly(others)) / np.prod(tau[j] - others)
        E[j] = p(1.0)
        Dm[j] = p.deriv()(tau[1:])
    return tau, Dm, E, B


def lagrange_matrix(tau: np.ndarray, points: np.ndarray) -> np.ndarray:
    """``L[j, k] = l_j(points[k])`` of the nodes ``tau``."""
    L = np.ones((tau.size, points.size))
    for j in range(tau.size):
        for i in range(tau.size):
            if i != j:
                L[j] *= (points - tau[i]) / (tau[j] - tau[i])
    return L


class Collocation:
    """The collocation problem of ``F`` on ``intervals`` intervals of degree ``degree``.

    ``residual(y, scales, dref)`` and ``augmented(y, scales, dref, a)`` (the sparse Jacobian
    with one more row ``a``), with ``scales = (S, T0, s0, W)`` (state scale (N,), period, speed
    and speed-range scales) and ``dref`` the reference cycle's scaled derivative at the
    collocation points (phase condition). The CasADi functions (``F`` and its Jacobians at all
    ``m d`` collocation points at once, ``Function.map``) are built once here; the linear
    part of the equations (derivatives, continuity) is a constant sparse matrix.
    """

    def __init__(self, F, intervals: int = 40, degree: int = 4):
        import casadi as ca
        import scipy.sparse as sp

        self.F = F
        self.N = N = F.size1_in(0)
        self.m = m = int(intervals)
        self.d = d = int(degree)
        self.tau, self.Dm, self.E, self.B = gauss_scheme(d)
        nodes = m * (d + 1)
        self.size = N * nodes + 2
        cols = m * d
        # node index of each collocation point; derivative and continuity as node matrices
        self._cnode = np.array([k * (d + 1) + 1 + i for k in range(m) for i in range(d)])
        Dbig = np.zeros((nodes, cols))
        Cont = np.zeros((nodes, m))
        for k in range(m):
            for i in range(d):
                Dbig[k * (d + 1):(k + 1) * (d + 1), k * d + i] = self.Dm[:, i]
            Cont[k * (d + 1):(k + 1) * (d + 1), k] += self.E
            Cont[((k + 1) % m) * (d + 1), k] -= 1.0
        eye = sp.identity(N, format="csr")
        self._lin = sp.vstack([sp.kron(sp.csr_matrix(Dbig.T), eye),
                               sp.kron(sp.csr_matrix(Cont.T), eye)]).tocsr()
        self._rows_coll = N * cols
        self._rows = N * cols + N * m + 1
        self._wq = np.tile(self.B / m, m)
        x, s = ca.SX.sym("x", N), ca.SX.sym("s")
        f = F(x, s)
        both = ca.Function("FJ", [x, s], [f, ca.jacobian(f, x), ca.jacobian(f, s)])
        self._F = F.map(cols, "serial")
        self._FJ = both.map(cols, "serial")
        # pattern of the nonlinear blocks: block i at rows N i.., columns N node(i)..
        bi, ba, bb = np.meshgrid(np.arange(cols), np.arange(N), np.arange(N), indexing="ij")
        self._brow = (bi * N + ba).ravel()
        self._bcol = (self._cnode[bi] * N + bb).ravel()
        lin = self._lin.tocoo()
        self._lrow, self._lcol, self._ldata = lin.row, lin.col, lin.data
        self._pcol = (self._cnode[:, None] * N + np.arange(N)[None, :]).ravel()
        self._Sel = sp.csr_matrix((np.ones(cols), (self._cnode, np.arange(cols))),
                                  shape=(nodes, cols))

    def _split_y(self, y, scales):
        S, T0, s0, W = scales
        X = self.nodes(y)
        return X, T0 * y[-2], s0 + W * y[-1]

    def residual(self, y, scales, dref) -> np.ndarray:
        """The collocation, continuity and phase equations at the scaled unknowns ``y``."""
        S = scales[0]
        X, T, s = self._split_y(y, scales)
        xc = S[:, None] * X[:, self._cnode]
        Fc = np.asarray(self._F(xc, s))
        coll = self._lin @ y[:-2]
        coll[: self._rows_coll] -= (T / self.m * Fc / S[:, None]).T.ravel()
        phase = float(np.sum(X[:, self._cnode] * dref * self._wq))
        return np.concatenate([coll, [phase]])

    def augmented(self, y, scales, dref, a):
        """The sparse (CSC) matrix ``[G_y(y); a^T]`` (one more row, dense)."""
        import scipy.sparse as sp

        S, T0, s0, W = scales
        X, T, s = self._split_y(y, scales)
        N, cols = self.N, self.m * self.d
        xc = S[:, None] * X[:, self._cnode]
        Fc, Jx, Js = (np.asarray(v) for v in self._FJ(xc, s))
        h = 1.0 / self.m
        Jb = _split(Jx, N, cols) * (S[None, None, :] / S[None, :, None])  # diag(1/S) J diag(S)
        data = [self._ldata, (-h * T * Jb).ravel(),
                (-h * T0 * Fc / S[:, None]).T.ravel(), (-h * T * W * Js / S[:, None]).T.ravel(),
                (dref * self._wq).T.ravel(), a]
        nrow = self._rows_coll
        rows = [self._lrow, self._brow, np.arange(nrow), np.arange(nrow),
                np.full(self._pcol.size, self._rows - 1), np.full(self.size, self._rows)]
        cols_ = [self._lcol, self._bcol, np.full(nrow, self.size - 2),
                 np.full(nrow, self.size - 1), self._pcol, np.arange(self.size)]
        return sp.csc_matrix((np.concatenate(data), (np.concatenate(rows),
                                                     np.concatenate(cols_))),
                             shape=(self._rows + 1, self.size))

    # layout helpers
    def nodes(self, y: np.ndarray) -> np.ndarray:
        """Scaled node states ``(N, m (d + 1))`` of ``y``."""
        return np.asarray(y[: self.size - 2]).reshape(-1, self.N).T

    def pack(self, X: np.ndarray, T: float, s: float) -> np.ndarray:
        return np.concatenate([X.T.ravel(), [T, s]])

    def collocation_values(self, X: np.ndarray) -> np.ndarray:
        """Scaled states at the collocation points ``(N, m d)``."""
        return X @ self._Sel

    def reference_derivative(self, X: np.ndarray) -> np.ndarray:
        """The scaled ``dx/dtau`` of the cycle ``X`` at the collocation points ``(N, m d)``."""
        m, d = self.m, self.d
        Xk = X.reshape(self.N, m, d + 1)
        return np.einsum("nkj,ji->nki", Xk, self.Dm).reshape(self.N, m * d) * m

    def monodromy(self, X: np.ndarray, T: float, s: float, S: np.ndarray) -> np.ndarray:
        """Monodromy matrix (physical states) of the cycle: the collocated variational equation
        ``Phi' = T F_x(x(tau)) Phi`` on each interval, eliminated to the interval's transition
        matrix, multiplied over the period."""
        N, m, d = self.N, self.m, self.d
        xc = S[:, None] * X[:, self._cnode]
        J = _split(np.asarray(self._FJ(xc, s)[1]), N, m * d)
        h = 1.0 / m
        eye = np.eye(N)
        # every interval's system at once: L[k] (d N x d N), right-hand sides -Dm[0, i] I
        L = np.kron(self.Dm[1:].T, eye)[None].repeat(m, axis=0)
        Jk = J.reshape(m, d, N, N)
        for i in range(d):
            L[:, i * N:(i + 1) * N, i * N:(i + 1) * N] -= h * T * Jk[:, i]
        rhs = np.kron(-self.Dm[0][:, None], eye)
        Y = np.linalg.solve(L, rhs[None].repeat(m, axis=0)).reshape(m, d, N, N)
        steps = self.E[0] * eye + np.einsum("j,kjab->kab", self.E[1:], Y)
        Phi = eye.copy()
        for k in range(m):
            Phi = steps[k] @ Phi
        return Phi

    def dense_states(self, X: np.ndarray, per_interval: int = 8) -> np.ndarray:
        """Scaled states on a fine grid ``(N, m per_interval)`` (for plots and guesses)."""
        pts = np.arange(per_interval) / per_interval
        L = lagrange_matrix(self.tau, pts)
        Xk = X.reshape(self.N, self.m, self.d + 1)
        return np.einsum("nkj,jp->nkp", Xk, L).reshape(self.N, -1)

    def half_range(self, X: np.ndarray, rows) -> np.ndarray:
        """Half the peak-to-peak excursion of the scaled states ``rows`` over the period:
        the extrema of each interval's polynomial (roots of its derivative) and the nodes."""
        m, d = self.m, self.d
        V = np.vander(self.tau, d + 1, increasing=True)  # values -> monomial coefficients
        out = []
        for r in rows:
            Xk = X[r].reshape(m, d + 1)
            coef = np.linalg.solve(V, Xk.T).T            # (m, d+1), increasing powers
            vals = [Xk.ravel()]
            hi, lo = int(np.argmax(Xk.max(axis=1))), int(np.argmin(Xk.min(axis=1)))
            for k in {hi, (hi - 1) % m, (hi + 1) % m, lo, (lo - 1) % m, (lo + 1) % m}:
                c = coef[k]
                dc = np.polynomial.polynomial.polyder(c)
                roots = np.polynomial.polynomial.polyroots(dc) if np.any(dc) else []
                for t in roots:
                    if abs(t.imag) < 1e-9 and 0.0 <= t.real <= 1.0:
                        vals.append(np.array([np.polynomial.polynomial.polyval(t.real, c)]))
            v = np.concatenate(vals)
            out.append((v.max() - v.min()) / 2)
        return np.asarray(out)


def _split(J: np.ndarray, N: int, count: int) -> np.ndarray:
    """``(count, N, N)`` blocks of the horizontally stacked ``(N, N count)`` Jacobians."""
    return J.reshape(N, count, N).transpose(1, 0, 2)
