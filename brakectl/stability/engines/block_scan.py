"""Certified block scan of a large speed family: one eigen-decomposition per anchor, the
near-axis modes re-diagonalised as a small block, the far ones excluded with a bound.

Same question and answer as :func:`~brakectl.stability.engines.interval_certificate.scan_crossings`
(every crossing in ``[lo, hi]``, the unstable counts at the ends), at a cost that grows with
the number of modes that can come near the imaginary axis rather than with all of them.

**Anchors.** At a speed ``s0`` the state matrix is diagonalised once, ``A(s0) = X diag(d)
X^-1``, and the parts of ``A(s) = A0 + A1/s + s A2 + s^2 A3`` are projected, ``P_k = X^-1
A_k X``. For every ``s``, exactly,

    X^-1 A(s) X = diag(d) + E(s),   E(s) = R0 + (1/s - 1/s0) P_1 + (s - s0) P_2
                                           + (s^2 - s0^2) P_3,

``R0`` the rounding residual of the decomposition. Over a speed interval ``I`` the
coefficients lie in known ranges, so ``|E(s)| <= B_I`` entrywise (off the diagonal) and the
centres ``c_j(s) = d_j + E_jj(s)`` lie in known boxes: a few scaled adds of fixed matrices.

**Far exclusion.** The eigenvalues split into a near set ``N`` (``k`` of them) and a far set
``F``. A far centre keeps a distance ``m_j > 0`` from the part of the axis to be searched (the
whole axis; for real matrices, whose spectrum is symmetric, the half ``{i omega, omega >= 0}``,
so the mirror image of a near eigenvalue is far) on all of ``I``. The far rows satisfy
``sum_{l in F} (B_I)_jl < m_j / 2``, so ``t = 1`` is a Collatz-Wielandt vector of
``diag(1/m) B_FF``: for every ``s`` in ``I`` and every point ``z`` of the axis part, ``z -
X^-1 A(s) X`` restricted to ``F`` is invertible with ``|(z - Ã_FF)^-1| <= (M - B_FF)^-1``
(Neumann series of nonnegative majorants, ``M = diag(m)``), and ``z`` is an eigenvalue of
``A(s)`` iff it is one of the ``k x k`` matrix ``Ã_NN(s) + Phi(s, z)``, the Schur complement,
with

    |Phi(s, z)| = |E_NF (z - Ã_FF)^-1 E_FN| <= P = B_NF (M - B_FF)^-1 B_FN

(one LU of size ``N - k`` with ``k`` right-hand sides per interval; its rounding bounded by
the residual through ``(M - B_FF)^-1 x <= max(x / u) 1``, ``u = (M - B_FF) 1 > 0``). Rows
that fail the test move to ``N``, and so do far rows coupled to the near ones by more than
:data:`_NEAR_SHARE` of their margin or whose term in ``P`` is large against a near row's
``|Re|`` (to keep ``P`` small where it matters; not needed by the proof); more than
:data:`NEAR_MAX_FRACTION` of them and the interval is shortened about a new anchor.

**Near block.** ``Ã_NN(s) = D_N + E_NN(s)`` is itself a family in ``s`` of size ``k``: it is
sampled, diagonalised and cleared by the interval certificate
(:func:`~brakectl.stability.engines.interval_certificate.sample` with ``|Phi| <= P`` carried in
its ``R0`` slot, :func:`~brakectl.stability.engines.interval_certificate._clear`; complex
matrices, so every eigenvalue is tracked and no disc may touch the axis). Its certificate
holds pointwise in ``(s, z)``: at a point ``z = i omega`` outside every Gershgorin disc of
``Ã_NN(s) + Phi`` for every ``Phi`` within the bound, ``z`` is no eigenvalue of ``A(s)``. A
*clear* near interval is therefore clear for the whole family.

**Crossings.** Seeds come from the near block, the crossing is solved on the full model
(:func:`~brakectl.stability.engines.crossing.newton_crossing`, else
:func:`~brakectl.stability.engines.crossing.solve_crossing`) and certified there by a full
sample at the crossing (:func:`~brakectl.stability.engines.interval_certificate.crossing_radius`,
the dense scan's own argument), which becomes the next anchor. A piece the block cannot
certify (a near block too large, a refined gap too deep) is handed to the dense scan.

**Attempts.** An interval is certified by its near block left to right; where that fails
(deeper than :data:`_ATTEMPT_DEPTH` bisections, more near samples than about two anchors
cost, :data:`_ATTEMPT_BLIND` samples without a clear radius) the part left of the failing gap
is kept and the rest retried with a new anchor on an interval :data:`_SHRINK` times shorter
(in log-length); below :data:`_SMALLEST` relative length the piece goes to the dense scan
(which raises :class:`CertificationError` where it cannot certify either).

**Counts.** The unstable count is exact (full eigenvalues) at every anchor; the crossings
between anchors must turn one count into the next, else :class:`CertificationError`. Only
the current anchor, the last crossing's and the near samples of the current bisection path
are held at once.
See ``docs/stability.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from brakectl.models.family import SpeedFamily
from brakectl.models.state_family import StateFamily
from brakectl.stability.certification import CertificationError
from brakectl.stability.crossing_record import Crossing
from brakectl.stability.engines.interval_certificate import (
    Parts,
    Sample,
    _clear,
    _Cover,
    _largest,
    crossing_radius,
    sample,
)

NEAR_MAX_FRACTION = 1 / 6
"""Largest share of the eigenvalues the near block may hold; above it the interval is
shortened about a new anchor (F400 over 200..3000 rad/s: 19 CPU s at 1/6, 27 at 1/3, 21 at
1/10: a near sample costs ``(k/N)^3`` of an anchor and the number of samples hardly depends
on ``k``)."""
REUSE_MAX_FRACTION = 1 / 12
"""An anchor is kept for the next interval while its near block stays below this share."""
BLOCK_ABOVE_STATES = 400
"""``method="auto"`` takes the block scan for families with more states than this (the dense
scan of 200 states, ``disk_brake100``, takes about a second)."""
_FAR_SHARE = 0.5
"""A far row's coupling to the other far rows stays below this share of its margin (the
proof needs less than 1)."""
_NEAR_SHARE = 0.05
"""A far row's coupling to the near rows stays below this share of its margin, else it joins
them; so does a far row whose term ``B_ji (sum_l B_il) / m_i`` in a near row ``j`` of the
Schur bound exceeds this share of ``|Re d_j|`` (not needed by the proof: it keeps the bound
``P`` small against the near eigenvalues' distances to the axis)."""
_EPS = np.finfo(float).eps
_MAX_DEPTH = 60


def _real_times(A: np.ndarray, X: np.ndarray) -> np.ndarray:
    """``A @ X`` for a real ``A`` and a complex ``X`` in real arithmetic (half the flops)."""
    if np.iscomplexobj(A) or not np.iscomplexobj(X):
        return A @ X
    return (A @ X.real) + 1j * (A @ X.imag)


@dataclass
class Anchor:
    """One full diagonalisation ``A(s) = X diag(w) X^-1`` with the projected parts."""

    s: float
    w: np.ndarray
    X: np.ndarray
    R0: np.ndarray  # X^-1 A(s) X - diag(w)
    P: tuple  # X^-1 A_k X for A1, A2, A3 (None where zero)
    mirror: bool

    @property
    def count(self) -> int:
        return int(np.sum(self.w.real > 0))

    def as_sample(self) -> Sample:
        """The dense interval certificate's sample of this decomposition (no pair blocks)."""
        s, w = self.s, self.w
        dist = np.abs(w[:, None] - w[None, :])
        np.fill_diagonal(dist, np.inf)
        coef = (-1 / s**2, 1.0, 2 * s)
        parts = [c * P for c, P in zip(coef, self.P, strict=True) if P is not None]
        absF = [np.abs(self.R0), np.abs(sum(parts)) if parts else None,
                None if self.P[0] is None else np.abs(self.P[0]),
                None if self.P[2] is None else np.abs(self.P[2])]
        diagF = [None if P is None else np.diagonal(P).copy() for P in self.P]
        return Sample(s, w, self.X, absF, diagF, dist, (), self.mirror)


def anchor(parts: Parts, s: float) -> Anchor:
    """Diagonalise ``A(s)`` and project ``A1, A2, A3`` onto its eigenvectors (in real
    arithmetic for a real family, :func:`_real_anchor`)."""
    A = parts.state_matrix(s)
    if parts.mirror:
        return _real_anchor(parts, A, s)
    w, X = np.linalg.eig(A)
    Y = np.linalg.inv(X)
    R0 = Y @ _real_times(A, X)
    R0[np.diag_indices_from(R0)] -= w
    P = tuple(None if T is None else Y[:, T[0]] @ _real_times(T[1], X[T[2]])
              for T in parts.terms)
    return Anchor(float(s), w, X, R0, P, parts.mirror)


def _pair_indices(w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Columns ``(u, v)`` of the conjugate pairs of a real matrix's ``np.linalg.eig``:
    ``Im w[u] > 0``, ``v = u + 1`` its conjugate (LAPACK ``dgeev``'s order)."""
    u = np.flatnonzero(w.imag > 0)
    v = u + 1
    if len(u) and (v[-1] >= len(w) or np.any(w[v] != w[u].conj())):
        raise np.linalg.LinAlgError("eig returned unpaired complex eigenvalues")
    return u, v


def _to_eigenbasis(Q: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``T^-1 Q T`` for the real basis ``X_r`` with ``X = X_r T``: per pair
    ``X[:, u] = X_r[:, u] + i X_r[:, v]``, ``X[:, v]`` its conjugate, so ``T`` is
    ``[[1, 1], [i, -i]]`` on the pair's columns and ``T^-1 = [[1, -i], [1, i]] / 2``
    (``O(N^2)``: one add per entry of the pair rows and columns)."""
    qt = Q.T  # Q T in real and imaginary parts, built as the rows of its transpose (faster
    re, im = qt.copy(), np.zeros(Q.shape[::-1])  # than gathering columns), then transposed
    re[v] = qt[u]
    im[u] = qt[v]
    im[v] = -qt[v]
    re, im = re.T.copy(), im.T.copy()
    tr, ti, br, bi = re[u], im[u], re[v], im[v]  # then T^-1 (Q T): the pair rows
    re[u], im[u] = 0.5 * (tr + bi), 0.5 * (ti - br)
    re[v], im[v] = 0.5 * (tr - bi), 0.5 * (ti + br)
    C = np.empty(Q.shape, dtype=complex)
    C.real, C.imag = re, im
    return C


def _state_times(A: np.ndarray, X: np.ndarray) -> np.ndarray:
    """``A @ X``; for a quadratic family's first-order form ``[[0, I], [*, *]]`` the top
    block row is ``X``'s lower half (the same numbers: sums of exact zeros), so only the
    lower block row is multiplied (half the flops)."""
    n = len(A) // 2
    if not (2 * n == len(A) and n and not A[:n, :n].any()
            and np.array_equal(A[:n, n:], np.eye(n))):
        return A @ X
    out = np.empty_like(X)
    out[:n] = X[n:]
    out[n:] = A[n:] @ X
    return out


def _real_anchor(parts: Parts, A: np.ndarray, s: float) -> Anchor:
    """:func:`anchor` of a real ``A(s)`` in real arithmetic.

    The real eigenvectors ``X_r`` (``Re x, Im x`` for each pair's upper member, ``x`` for a
    real eigenvalue: LAPACK ``dgeev``'s own output, which ``np.linalg.eig`` combines into
    ``X``) are inverted and the parts projected in real arithmetic,
    ``Q_k = X_r^-1 A_k X_r`` (a real inverse and real products: about a quarter of the
    complex ones' flops), and mapped to the complex eigenbasis ``X = X_r T`` (exactly,
    the real and imaginary parts of ``X``) by the fixed pair transforms,
    ``P_k = T^-1 Q_k T``, ``O(N^2)``: ``R0`` and ``P_k`` are the complex computation's
    matrices up to rounding.
    """
    w, X = np.linalg.eig(A)
    w, X = w.astype(complex), X.astype(complex)
    u, v = _pair_indices(w)
    Xr = X.real.copy()
    Xr[:, v] = X[:, u].imag
    Yr = np.linalg.inv(Xr)
    R0 = _to_eigenbasis(Yr @ _state_times(A, Xr), u, v)
    R0[np.diag_indices_from(R0)] -= w
    P = tuple(None if T is None else _to_eigenbasis(Yr[:, T[0]] @ (T[1] @ Xr[T[2]]), u, v)
              for T in parts.terms)
    return Anchor(float(s), w, X, R0, P, True)


@dataclass
class Block:
    """The near block of an anchor on ``[lo, hi]``: indices, its own family (``parts``, size
    ``k``) and the bound ``extra >= |Phi|`` of the far modes' effect (with the rounding of
    forming ``parts``)."""

    anchor: Anchor
    lo: float
    hi: float
    near: np.ndarray
    parts: Parts | None
    extra: np.ndarray | None

    @property
    def k(self) -> int:
        return len(self.near)


def _coefficient_ranges(s0: float, lo: float, hi: float):
    """Ranges of ``1/s - 1/s0``, ``s - s0``, ``s^2 - s0^2`` over ``[lo, hi]`` (monotone)."""
    return ((1 / hi - 1 / s0, 1 / lo - 1 / s0), (lo - s0, hi - s0),
            (lo * lo - s0 * s0, hi * hi - s0 * s0))


def far_margins(an: Anchor, lo: float, hi: float) -> tuple[np.ndarray, np.ndarray]:
    """``(m, B)``: for each eigenvalue a lower bound of the distance of its centre
    ``c_j(s)`` to the axis part searched (the half ``omega >= 0`` for real matrices), and
    the off-diagonal bound ``B >= |E(s)|``, both over ``[lo, hi]``."""
    d = an.w + np.diagonal(an.R0)
    re = [d.real.copy(), d.real.copy()]
    im = [d.imag.copy(), d.imag.copy()]
    size = np.abs(d)
    B = np.abs(an.R0)
    for (a, b), P in zip(_coefficient_ranges(an.s, lo, hi), an.P, strict=True):
        if P is None:
            continue
        p = np.diagonal(P)
        for box, part in ((re, p.real), (im, p.imag)):
            box[0] += np.minimum(a * part, b * part)
            box[1] += np.maximum(a * part, b * part)
        c = max(abs(a), abs(b))
        size += c * np.abs(p)
        B += c * np.abs(P)
    np.fill_diagonal(B, 0.0)
    slack = 8 * _EPS * size  # rounding of the boxes
    low = np.where(re[0] > 0, re[0], np.where(re[1] < 0, -re[1], 0.0))
    if an.mirror:  # below the real axis all along: the distance to the upper half-axis
        low = np.where(im[1] < 0, np.hypot(low, im[1]), low)
    return np.maximum(low - slack, 0.0), B


def block(an: Anchor, lo: float, hi: float, kmax: int) -> Block | None:
    """The near block of ``an`` on ``[lo, hi]`` with the far exclusion proven (module
    docstring), or ``None`` when more than ``kmax`` eigenvalues would be near."""
    import scipy.linalg

    m, B = far_margins(an, lo, hi)
    far = m > 0
    # how close each eigenvalue may come to the axis: the far modes' effect on a near row
    # must stay well below it (a small share of |Re| at the anchor, or a relative floor)
    reach = np.maximum(np.abs(an.w.real), 1e-6 * np.abs(an.w))
    while True:  # rows too strongly coupled to the others leave the far set (monotone)
        r = B[:, far].sum(axis=1)
        rn = B[:, ~far].sum(axis=1)
        keep = far & (r < _FAR_SHARE * m) & (rn < _NEAR_SHARE * m)
        if (~far).any():  # and those whose share of the Schur bound on a near row is large
            F = np.flatnonzero(keep)
            share = B[np.ix_(~far, F)] * (rn[F] / m[F]) / reach[~far][:, None]
            keep[F[share.max(axis=0) > _NEAR_SHARE]] = False
        if np.array_equal(keep, far):
            break
        far = keep
        if np.count_nonzero(~far) > kmax:
            return None
    near = np.flatnonzero(~far)
    if len(near) > kmax:
        return None
    if not len(near):
        return Block(an, lo, hi, near, None, None)
    F = np.flatnonzero(far)
    rhs = B[np.ix_(F, near)]
    if len(F):
        L = -B[np.ix_(F, F)]
        L[np.diag_indices_from(L)] += m[F]
        Z = scipy.linalg.lu_solve(scipy.linalg.lu_factor(L, check_finite=False), rhs,
                                  check_finite=False)
        # (M - B_FF)^-1 >= 0 and (M - B_FF)^-1 u = 1: the exact solution is at most Z plus
        # the residual's (and its rounding's) max ratio to u in every column
        u = m[F] - r[F]
        res = np.abs(L @ Z - rhs) + 4 * len(F) * _EPS * (np.abs(L) @ np.abs(Z) + rhs)
        Z = np.maximum(Z, 0.0) + (res / u[:, None]).max(axis=0)
        Phi = B[np.ix_(near, F)] @ Z
    else:
        Phi = np.zeros((len(near), len(near)))
    sub = np.ix_(near, near)
    a0 = np.diag(an.w[near]).astype(complex) + an.R0[sub]
    err = np.abs(a0)
    terms = []
    for c0, P in zip((1 / an.s, an.s, an.s * an.s), an.P, strict=True):
        if P is None:
            terms.append(None)
            continue
        Pn = np.array(P[sub], dtype=complex)
        a0 -= c0 * Pn
        err += c0 * np.abs(Pn)
        terms.append((slice(None), Pn, slice(None)))
    return Block(an, lo, hi, near, Parts(a0, tuple(terms)), Phi + 8 * _EPS * err)


@dataclass
class _Side:
    """A position with a near sample and its (indicative) near count."""

    x: float
    count: int
    S: Sample | None


class _Abort(Exception):
    """The near block failed to certify a gap (too deep, too many samples) whose left end is
    ``at``: everything left of it is certified (the gaps are taken left to right)."""

    def __init__(self, at: float):
        super().__init__(at)
        self.at = at


_ATTEMPT_DEPTH = 12
"""Deepest bisection of an interval by its near block before the attempt is dropped."""
_ATTEMPT_BLIND = 6
"""Near samples with no clear radius an attempt may take before it is dropped."""
_SHRINK = 4.0
"""A failed interval is shortened to this fraction of its log-length, about a new anchor."""
_FIRST_RATIO = 1.5
_MAX_RATIO = 4.0
_KEEP_SHARES = (0.75, 0.5)
"""A new anchor whose near block is too large on its interval ``[x, y]`` (the anchor at the
geometric middle) is tried on ``[x, x (y/x)^share]`` before it is dropped: a near block
costs a fraction of an anchor (F400: 4 of 20 anchors were dropped so)."""
_GROW_BELOW = 0.5
"""The next interval is longer only after a near block smaller than this share of the
largest (a block near the limit on this interval is too large on a longer one)."""
_SMALLEST = 1e-4
"""Relative length below which a failed interval goes to the dense scan."""


class _BlockCover:
    def __init__(self, family, lo, hi, solve):
        self.family, self.lo, self.hi, self.solve = family, lo, hi, solve
        self.parts = Parts.of(family)
        self.N = self.parts.size
        self.dense = _Cover(family, lo, hi, (), (), solve)
        self.kmax = max(8, int(NEAR_MAX_FRACTION * self.N))
        self.kreuse = max(8, int(REUSE_MAX_FRACTION * self.N))
        self.found: list[Crossing] = []
        self.checks: list[tuple[float, int]] = []
        self.anchors = 0
        self.near_samples = 0
        self.dense_pieces = 0
        self.attempts_failed = 0
        self.shortened = 0
        self.guess = 0.05
        self.covered = lo  # [lo, covered] is certified
        self.open: float | None = lo  # a joint of two intervals not yet covered
        self.latest: Anchor | None = None
        self.known: list = []  # (crossing, half width) of every certified crossing
        self.budget = self.spend = 0

    # -- samples ------------------------------------------------------------------------------
    def anchor(self, s: float, check: bool = True) -> Anchor:
        self.anchors += 1
        an = anchor(self.parts, s)
        if check:
            self.checks.append((s, an.count))
        return an

    def near(self, blk: Block, s: float) -> _Side:
        self.near_samples += 1
        self.budget -= 1
        S = sample(blk.parts, s, extra=blk.extra)
        return _Side(s, int(np.sum(S.w.real > 0)), S)

    def radius(self, blk: Block, side: _Side) -> float:
        S = side.S
        cap = min(S.s - blk.lo, blk.hi - S.s)
        if cap <= 0:
            return 0.0
        h = _largest(lambda h: h <= cap and _clear(S, h), S.s, min(self.guess * S.s, cap))
        if h > 0:
            self.guess = max(h / S.s, 1e-6)
        else:
            self.blind -= 1
        return h

    # -- the walk over the range --------------------------------------------------------------
    def run(self) -> tuple[list[Crossing], tuple[int, int]]:
        lo, hi = self.lo, self.hi
        cur: Anchor | None = self.anchor(lo)
        start = cur.count
        ratio = _FIRST_RATIO
        x = lo
        while x < hi:
            y = min(hi, x * ratio)
            if hi - y < 0.05 * (y - x):
                y = hi
            if y - x < _SMALLEST * x:  # the block failed on ever shorter pieces: dense
                self.fallback(x, y)
                self.open = None
                self.covered = x = y
                ratio = 1 + 8 * _SMALLEST
                continue
            blk = None if cur is None else self.block(cur, x, y, self.kreuse)
            fresh = blk is None
            if fresh:
                blk = cur = None  # the old anchor's arrays freed before the new one's (memory)
                cur = self.anchor(math.sqrt(x * y))
                blk = self.block(cur, x, y, self.kmax)
                for share in _KEEP_SHARES:  # too long for it: shorter, about the same anchor
                    if blk is not None:
                        break
                    z = x * (y / x) ** share
                    blk = self.block(cur, x, z, self.kmax)
                    if blk is not None:
                        self.shortened += 1
                        y, ratio = z, z / x
            if blk is not None and self.attempt(blk, x, y):
                if self.budget > 0.5 * self.spend and blk.k < _GROW_BELOW * self.kmax:
                    ratio = min(ratio ** 1.5, _MAX_RATIO)
                cur = self.latest or cur
            else:
                if fresh:
                    self.attempts_failed += 1
                    ratio = math.exp(math.log(y / x) / _SHRINK)
                cur = self.latest  # the last crossing's anchor, else a new one
            x = self.covered
        if self.checks[-1][0] == hi:
            end = self.checks[-1][1]
        else:
            end = int(np.sum(np.linalg.eigvals(self.parts.state_matrix(hi)).real > 0))
            self.checks.append((hi, end))
        return self.found, (start, end)

    def block(self, an, x, y, kmax):
        pad = 0.02 * (y - x)
        return block(an, max(x - pad, 0.5 * x), y + pad, kmax)

    def attempt(self, blk: Block, x: float, y: float) -> bool:
        """Certify ``[x, y]`` with the near block (True), or the part ``[x, p]`` left of the
        gap where it failed (False; ``covered = p``, the crossings beyond ``p`` dropped)."""
        self.latest = None
        before = self.covered
        # near samples allowed: about the cost of two anchors (a near sample costs (k/N)^3 of one)
        self.spend = self.budget = int(min(400, max(40, 2 * (self.N / max(blk.k, 1)) ** 3)))
        self.blind = _ATTEMPT_BLIND
        self.span = y - x
        try:
            self.cover(blk, x, y)
            self.covered = max(self.covered, y)
            return True
        except _Abort as stop:
            p = stop.at
            self.found = [c for c in self.found if c.value < p]
            self.checks = [(s, c) for s, c in self.checks if s <= p or s == self.lo]
            self.covered = max(before, p)  # not a dropped crossing's interval end
            self.open = None if p > x else self.open
            if self.latest is not None and self.latest.s > p:
                self.latest = None
            return False

    def cover(self, blk: Block, x: float, y: float) -> None:
        """Certify ``[x, y]`` with the near block (raises :class:`_Abort` where it cannot)."""
        if blk.k == 0:  # every eigenvalue excluded on the whole interval
            self.open = None
            return
        left = self.near(blk, x)
        hx = self.radius(blk, left)
        if hx == 0 and self.open == x:  # neither neighbour covers the joint
            raise _Abort(x)
        right = self.near(blk, y)
        hy = self.radius(blk, right)
        self.gap(blk, x + hx, y - hy, left, right, 0)
        self.open = y if hy == 0 else None
        if self.open == self.hi:
            self.point(self.hi)
            self.open = None

    def point(self, x):
        """A single speed the near block left open (an interval end with radius 0)."""
        S = self.dense.sample(x)
        if self.dense.radius(S) <= 0:
            raise CertificationError(f"cannot certify the speed {x:.10g} rad/s: an eigenvalue "
                                     "lies on or touches the imaginary axis there")

    def gap(self, blk: Block, a: float, b: float, left: _Side, right: _Side, depth: int):
        if a >= b:
            return
        if (depth > _ATTEMPT_DEPTH or b - a < 1e-10 * b or b - a < 1e-6 * self.span
                or self.budget <= 0 or self.blind <= 0):
            raise _Abort(a)
        if right.count != left.count and self.try_crossing(blk, a, b, left, right, depth):
            return
        m = math.sqrt(a * b) if b > 2 * a else 0.5 * (a + b)
        mid = self.near(blk, m)
        h = self.radius(blk, mid)
        self.gap(blk, a, m - h, left, mid, depth + 1)
        self.gap(blk, m + h, b, mid, right, depth + 1)

    def seeds(self, blk: Block, a, b, sides):
        out = []
        XN = blk.anchor.X[: self.family.n, blk.near]
        for side in sides:
            S = side.S
            # a real family's near block holds both members of a pair: the upper one seeds
            for j in np.flatnonzero(S.w.imag > 0) if self.parts.mirror else range(len(S.w)):
                d = S.slope(j)
                if d.real == 0:
                    continue
                sp = S.s - S.w[j].real / d.real
                if a < sp < b:
                    out.append((abs(sp - S.s), sp, S.w[j].imag + (sp - S.s) * d.imag, j, XN, S))
        out.sort(key=lambda x: x[0])
        return [(sp, w0, XN @ S.X[:, j]) for _, sp, w0, j, XN, S in out[:4]]

    def try_crossing(self, blk, a, b, left, right, depth) -> bool:
        for c, half in self.known:  # certified in an attempt that was dropped later
            if a < c.value < b and not any(f is c for f in self.found):
                self.use(blk, a, b, left, right, depth, c, half, None)
                return True
        for s0, w0, v0 in self.seeds(blk, a, b, (left, right)):
            sol = self.solve(s0, w0, v0)
            if sol is None or not a < sol.value < b:
                continue
            an = self.anchor(sol.value, check=False)
            certified = self.certify(an.as_sample(), sol)
            if certified is None:  # the dense sample with pair blocks, as the scan takes it
                certified = self.certify(self.dense.sample(sol.value), sol)
            if certified is None:
                continue
            half, g = certified
            c = replace(sol, bracket=(sol.value - half, sol.value + half)).directed(g)
            self.known.append((c, half))
            self.use(blk, a, b, left, right, depth, c, half, an)
            return True
        return False

    def use(self, blk, a, b, left, right, depth, c, half, an):
        """Record the certified crossing ``c`` (its interval ``value -+ half``) in ``(a, b)``
        and certify the rest of the gap on both sides."""
        self.found.append(c)
        if an is not None:  # None for a cached crossing: its anchor is not kept (memory)
            self.latest = an
        xs = c.value
        if xs - half > a:
            side = self.near(blk, xs - half)
            self.gap(blk, a, xs - half, left, side, depth + 1)
        if xs + half < b:
            side = self.near(blk, xs + half)
            self.gap(blk, xs + half, b, side, right, depth + 1)
        self.covered = max(self.covered, xs + half)

    def certify(self, S: Sample, sol: Crossing):
        """``(half, slope)`` of the crossing interval proven on the full sample ``S``."""
        i = int(np.argmin(np.abs(S.w - 1j * sol.omega)))
        if S.mirror and i == int(np.argmin(np.abs(S.w + 1j * sol.omega))):
            return None
        rho, g = crossing_radius(S, i, first=True)
        return None if rho == 0 else (rho / 2, g)

    def fallback(self, a, b):
        """``[a, b]`` by the dense scan (full samples at both ends, its gap between)."""
        self.dense_pieces += 1
        d = self.dense
        Sa, Sb = d.sample(a), d.sample(b)
        self.checks += [(a, Sa.count), (b, Sb.count)]
        ha, hb = d.radius(Sa), d.radius(Sb)
        d.gap(a + ha, b - hb, (a, Sa.count, Sa), (b, Sb.count, Sb), 0)
        self.found.extend(d.found)
        d.found = []


def _check_counts(checks, start, crossings):
    """Every exact count agrees with the start count and the crossings below its speed."""
    for s, c in checks:
        expected = start + sum(x.signed_poles for x in crossings if x.value < s)
        if c != expected:
            raise CertificationError(
                f"at {s:.10g} rad/s the unstable-pole count is {c}, but the crossings found "
                f"below it give {expected}: a crossing was not resolved")


@dataclass(frozen=True)
class BlockScan:
    """Result of :func:`block_scan`: the crossings, the counts at the ends and the work done."""

    crossings: tuple[Crossing, ...]
    ends: tuple[int, int]
    anchors: int
    near_samples: int
    dense_samples: int
    dense_pieces: int


def block_scan(family: SpeedFamily | StateFamily, lo: float, hi: float) -> BlockScan:
    """Every crossing in ``[lo, hi]`` of a family without divergences (module docstring)."""
    from brakectl.stability.engines.crossing import is_complex, newton_crossing, solve_crossing

    def solve(s0, w0, v0):  # numpy's Newton first: no rootfinder to build for the family
        return newton_crossing(family, s0, w0, v0) or solve_crossing(family, s0, w0, v0)

    cover = _BlockCover(family, lo, hi, solve)
    found, ends = cover.run()
    if is_complex(family):  # no mirror image: one pole crosses
        found = [replace(c, poles=1) for c in found]
    found = sorted(found, key=lambda c: c.value)
    _check_counts(cover.checks, ends[0], found)
    return BlockScan(tuple(found), ends, cover.anchors, cover.near_samples,
                     cover.dense.count, cover.dense_pieces)


def block_scan_crossings(family: SpeedFamily | StateFamily, lo: float, hi: float
                         ) -> tuple[list[Crossing], tuple[int, int]]:
    """As :func:`~brakectl.stability.engines.interval_certificate.scan_crossings`: every
    crossing in ``[lo, hi]`` (with the divergences of
    :mod:`~brakectl.stability.engines.divergence`) and the unstable counts at the ends.

    A family with a divergence in range (a real pole through the origin) is scanned by the
    dense scan, which handles poles through the origin.
    """
    from brakectl.models.family import one_blas_thread
    from brakectl.stability.engines.divergence import divergences
    from brakectl.stability.engines.interval_certificate import scan_crossings

    with one_blas_thread():
        if divergences(family, lo, hi):
            return scan_crossings(family, lo, hi)
        scan = block_scan(family, lo, hi)
    return list(scan.crossings), scan.ends
