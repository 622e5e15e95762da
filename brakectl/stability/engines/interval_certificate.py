"""Certified scan of a speed family of any size: whole speed intervals proven free of crossings.

The family is quadratic (:class:`SpeedFamily`, through its exact first-order form) or first
order (:class:`StateFamily`, e.g. a closed loop with controller states): both are
``A(s) = A0 + A1/s + s A2 + s^2 A3``, and only the blocks of ``A1, A2, A3`` differ.

At a sample speed ``s0`` the state matrix is diagonalised once, ``A(s0) = X diag(d) X^-1``.
For any speed ``s`` (real or complex) ``X^-1 A(s) X = diag(d) + F(s)`` with, exactly,

    F(s) = R0 + (s - s0) F' + (s - s0)^2 (F_-1 / (s0^2 s) + F_2),

``F'`` the projected derivative ``X^-1 A'(s0) X``, ``F_-1 = X^-1 A1 X`` and
``F_2 = X^-1 A3 X`` the projected ``1/s`` and ``s^2`` parts of ``A`` and ``R0`` the rounding
residual of the decomposition; so for ``|s - s0| <= h`` entrywise ``|F(s)| <= B(h) = |R0|
+ h |F'| + h^2 (|F_-1| / (s0^2 (s0 - h)) + |F_2|)``. By Gershgorin's theorem with a diagonal
scaling ``t > 0``
every eigenvalue of ``A(s)`` lies in a disc around some ``d_j`` of radius ``(B t)_j / t_j``.
With margins ``m_j`` (how far disc ``j`` may reach) a scaling exists iff the Perron root of
``diag(1/m) B`` is below 1; we prove it by solving ``(I - diag(1/m) B) t = e`` and checking
``t > 0`` and ``(I - diag(1/m) B) t > 0`` (Collatz-Wielandt). Margins:

* ``m_j = |Re d_j|`` for a disc that must avoid the imaginary axis;
* ``m_j = (1/3) min_k |d_k - d_j|`` for an *isolated* eigenvalue (its disc then holds exactly
  one eigenvalue, and the others keep clear of it): a real isolated eigenvalue stays real
  (the disc of a real matrix's simple eigenvalue is symmetric), so it can reach the axis
  only through 0, where ``det A(s) = 0`` (``det K(s) = 0`` for a quadratic family) — those
  divergences are found exactly elsewhere;
  a crossing eigenvalue near ``i omega`` (see :func:`crossing_radius`).

A *clear* interval ``[s0 - h, s0 + h]`` has no eigenvalue on the imaginary axis anywhere.
Around a solved crossing ``s*`` the crossing eigenvalue ``lambda(s)`` is isolated on the complex
disc ``|s - s*| <= rho``, so it is analytic there and ``|lambda(s) - c(s)| <= R`` with the
explicit centre ``c(s) = d_i + F_ii(s)``; by Cauchy's estimate ``|(lambda - c)'| <= 2 R / rho``
on ``[s* - rho/2, s* + rho/2]``, so ``Re lambda`` is strictly monotone there when
``|Re c'| > 2 R / rho``: exactly one crossing, and every other eigenvalue stays off the axis.
The scan covers the speed range with such intervals; see ``docs/stability.md``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace

import numpy as np

from brakectl.models.family import SpeedFamily
from brakectl.models.state_family import StateFamily
from brakectl.stability.certification import CertificationError
from brakectl.stability.crossing_record import Crossing

_ISOLATED = 1e6
"""Right-hand side weight of a crossing eigenvalue's row: its disc radius becomes second order."""
_MAX_SAMPLES = 4000
_BYERS_MAX_STATES = 400
"""Byers' Hamiltonian test (dense, twice the state size) is the fallback up to this size."""


@dataclass(frozen=True)
class Parts:
    """``A(s) = A0 + A1/s + s A2 + s^2 A3`` of either model kind, built once per family, so
    ``A(s)`` is a few multiply-adds.

    ``terms`` holds, for ``A1, A2, A3`` (``None`` where zero), ``(rows, P, cols)``: the only
    nonzero block of ``A_k`` is ``A_k[rows, cols] = P``. A first-order family
    (:class:`StateFamily`) has full blocks; a quadratic family's exact first-order form
    (:func:`brakectl.models.state_family.first_order`) has only the lower block row
    ``[-M^-1 K_k | -M^-1 C_k]`` of each power ``k`` (``Km1, C1``; ``K1, G``; ``K2, C2``), and
    only its nonzero half where the other is zero (e.g. ``-M^-1 K2`` in the lower left block),
    so its projections ``Y A_k X`` cost a block-row product of size ``n`` instead of ``2n``.
    """

    a0: np.ndarray
    terms: tuple

    @property
    def mirror(self) -> bool:
        """True for real matrices: the spectrum is symmetric about the real axis, so a
        crossing at ``i omega`` has its mirror at ``-i omega`` and only ``Im > 0`` is
        tracked; False for complex ones (hysteretic damping), every eigenvalue tracked."""
        return not (np.iscomplexobj(self.a0)
                    or any(t is not None and np.iscomplexobj(t[1]) for t in self.terms))

    @property
    def size(self) -> int:
        """State dimension ``N`` (``2 n`` for a quadratic family)."""
        return self.a0.shape[0]

    @classmethod
    def of(cls, family: SpeedFamily | StateFamily) -> Parts:
        if isinstance(family, StateFamily):
            full = slice(None)
            return cls(np.array(family.A0), tuple(
                (full, np.array(A), full) if np.any(A) else None
                for A in (family.A1, family.A2, family.A3)))
        n = family.n
        top, low = slice(0, n), slice(n, None)

        def part(X):
            return -np.linalg.solve(family.M, X)

        a0 = np.zeros((2 * n, 2 * n), dtype=complex if family.is_complex else float)
        a0[top, low] = np.eye(n)
        a0[low, top], a0[low, low] = part(family.K0), part(family.C0)

        def term(K, C):  # the lower block row [-M^-1 K | -M^-1 C], or its nonzero half
            k, c = np.any(K), np.any(C)
            if k and c:
                return (low, np.hstack([part(K), part(C)]), slice(None))
            return (low, part(K), top) if k else (low, part(C), low) if c else None

        return cls(a0, tuple(term(K, C) for K, C in ((family.Km1, family.C1),
                                                     (family.K1, family.G),
                                                     (family.K2, family.C2))))

    def state_matrix(self, s: float) -> np.ndarray:
        A = self.a0.copy()
        for c, term in zip((1 / s, s, s * s), self.terms, strict=True):
            if term is not None:
                rows, P, cols = term
                A[rows, cols] += c * P
        return A

    def norm_bound(self, a: float, b: float) -> float:
        """Bound on ``|A(s) - A(a)|_2`` over ``[a, b]`` (for Byers' test)."""
        def nrm(term):
            return 0.0 if term is None else float(np.linalg.norm(term[1], 2))

        c1, g, k2 = map(nrm, self.terms)
        return c1 * (1 / a - 1 / b) + g * (b - a) + k2 * (b * b - a * a)


@dataclass
class Sample:
    """One diagonalisation of ``A(s)`` with the pieces of the interval certificate.

    Close pairs of eigenvalues (closer than three times their distance to the axis, e.g.
    near an exceptional point, where eigenvectors are nearly parallel) are kept as one
    2x2 block in an orthonormal basis of their invariant subspace (``pairs``, with the
    coupling ``x`` of the triangular block ``[[d_a, x], [0, d_b]]``).
    """

    s: float
    w: np.ndarray  # eigenvalues
    X: np.ndarray  # right eigenvectors (columns), unit length
    absF: list  # |R0|, |F_-1|, |F_1|, |F_2| in the block basis (None where the part is zero)
    diagF: list  # eigenvalue derivatives' pieces: diagonals of F_-1, F_1, F_2 (eigenvectors)
    dist: np.ndarray  # |w_j - w_k|, inf on the diagonal
    pairs: tuple  # ((a, b, x), ...)
    mirror: bool = True  # real matrices: eigenvalues in conjugate pairs (see Parts.mirror)

    def tracked(self) -> np.ndarray:
        """The eigenvalues that can cross the axis on their own: those with ``Im > 0`` of a
        real family (each stands for its mirror image), every one of a complex family."""
        return self.w.imag > 0 if self.mirror else np.ones(len(self.w), dtype=bool)

    @functools.cached_property
    def margins(self) -> tuple[np.ndarray, np.ndarray]:
        """:func:`_margins` of this sample."""
        return _margins(self)

    @property
    def count(self) -> int:
        """Eigenvalues with positive real part."""
        return int(np.sum(self.w.real > 0))

    def slope(self, j: int, s: float | None = None) -> complex:
        """``d c_j / ds`` at ``s`` (default ``s0``): the first-order eigenvalue derivative."""
        s = self.s if s is None else s
        coef = (-1 / s**2, 1.0, 2 * s)
        return complex(sum(c * f[j] for c, f in zip(coef, self.diagF, strict=True)
                           if f is not None))

    def centre(self, j: int, s: float) -> complex:
        """``c_j(s) = d_j + F_jj(s)``."""
        dl = (1 / s - 1 / self.s, s - self.s, s * s - self.s**2)
        return complex(self.w[j] + sum(c * f[j] for c, f in zip(dl, self.diagF, strict=True)
                                       if f is not None))


def _count_change_message(a: float, net: int, *samples) -> str:
    """Why the unstable count changes by ``net`` across a point ``a`` with no crossing: an
    eigenvalue so near the origin that the sign of its real part is rounding (its size
    below ``sqrt(eps)`` of the largest eigenvalue's) makes the count undecidable in double
    precision; otherwise a crossing was not resolved."""
    tiny = [(abs(x), float(np.abs(S.w).max())) for S in samples if S is not None
            for x in S.w if abs(x) < 1.5e-8 * float(np.abs(S.w).max())]
    if tiny:
        size, scale = min(tiny)
        return (f"near {a:.10g} rad/s the unstable-pole count changes by {net} with no "
                f"crossing: an eigenvalue of size {size:.3g} lies at the origin (relative "
                f"{size / scale:.1g} to the largest, {scale:.3g}), where the sign of its real "
                "part is rounding: the count is not decidable in double precision there "
                "(a free or nearly free mode: check the model's constraints)")
    return (f"near {a:.10g} rad/s the unstable-pole count changes by {net} with no "
            "crossing found")


def _close_pairs(w: np.ndarray, dist: np.ndarray) -> list[tuple[int, int]]:
    """Mutually nearest eigenvalues on one side of the axis, closer than three times their
    distance to it."""
    near = np.argmin(dist, axis=1)
    a = np.arange(len(w))
    b = near
    ok = ((a < b) & (near[b] == a) & (w.real * w[b].real > 0)
          & (dist[a, b] < 3 * np.minimum(abs(w.real), abs(w[b].real))))
    return list(zip(a[ok], b[ok], strict=True))


def sample(parts: Parts, s: float, origin: int = 0, extra: np.ndarray | None = None) -> Sample:
    """Diagonalise ``A(s)`` and project the speed-dependent parts onto its eigenvectors.

    ``origin = r > 0``: the ``r`` eigenvalues nearest 0 are a cluster at the origin (a pair
    through it, :func:`origin_clear`); their columns of the basis are the null space of
    ``A(s)`` (an orthonormal basis of their invariant subspace where 0 is semisimple, with no
    nearly parallel eigenvectors), the coupling left by that basis is in ``R0``.

    ``extra``: an entrywise bound ``|Phi| <= extra`` on an unknown perturbation of ``A(s)``
    (the far modes' effect on a near block, :mod:`~brakectl.stability.engines.block_scan`),
    carried into the basis as ``|Y| extra |X|`` on top of ``|R0|``, so every certificate of
    the sample holds for ``A(s) + Phi``.
    """
    A = parts.state_matrix(s)
    w, X = np.linalg.eig(A)
    Y = np.linalg.inv(X)
    dist = np.abs(w[:, None] - w[None, :])
    np.fill_diagonal(dist, np.inf)
    TX = [None if T is None else T[1] @ X[T[2]] for T in parts.terms]  # A_k X, once
    diagF = [None if T is None else np.einsum("ij,ji->i", Y[:, T[0]], tx)
             for T, tx in zip(parts.terms, TX, strict=True)]
    Xb, Yb = X.copy(), Y.copy()
    T = np.diag(w)
    cluster = np.argsort(np.abs(w))[:origin]
    ab = np.array([p for p in _close_pairs(w, dist)
                   if not (origin and np.isin(p, cluster).any())], dtype=np.intp).reshape(-1, 2)
    pairs = ()
    if len(ab):
        Q, R = np.linalg.qr(np.moveaxis(X[:, ab], 1, 0))  # (k, N, 2), (k, 2, 2)
        Xb[:, ab] = np.moveaxis(Q, 0, 1)
        Yb[ab] = R @ Y[ab]
        x = R[:, 0, 1] * (w[ab[:, 1]] - w[ab[:, 0]]) / R[:, 1, 1]  # R diag(w) R^-1, upper
        T[ab[:, 0], ab[:, 1]] = x
        pairs = tuple((int(a), int(b), complex(c)) for (a, b), c in zip(ab, x, strict=True))
    if origin:
        Xb[:, cluster] = np.linalg.svd(A)[2][-origin:].conj().T
        Yb = np.linalg.inv(Xb)
    changed = np.concatenate([ab.ravel(), cluster if origin else []]).astype(np.intp)
    for tx, t in zip(TX, parts.terms, strict=True):  # A_k Xb: only the changed columns anew
        if tx is not None and len(changed):
            tx[:, changed] = t[1] @ Xb[t[2]][:, changed]
    if origin:  # and the centres of the others in this very basis:
        diagF = [None if t is None else np.einsum("ij,ji->i", Yb[:, t[0]], tx)
                 for t, tx in zip(parts.terms, TX, strict=True)]
    R0 = Yb @ (A @ Xb) - T
    F = [None if T is None else Yb[:, T[0]] @ tx for T, tx in zip(parts.terms, TX, strict=True)]
    coef = (-1 / s**2, 1.0, 2 * s)
    dF = sum(c * Fk for c, Fk in zip(coef, F, strict=True) if Fk is not None)
    absR0 = np.abs(R0) if extra is None else np.abs(R0) + np.abs(Yb) @ extra @ np.abs(Xb)
    absF = [absR0, np.abs(dF) if any(Fk is not None for Fk in F) else None,
            None if F[0] is None else np.abs(F[0]), None if F[2] is None else np.abs(F[2])]
    return Sample(s, w, X, absF, diagF, dist, tuple(pairs), parts.mirror)


def _bound(S: Sample, h: float) -> np.ndarray:
    """Entrywise bound ``B(h)`` of ``|F(s)|`` for ``|s - s0| <= h`` (real or complex ``s``).

    ``F(s) = R0 + (s - s0) F' + (s - s0)^2 (F_-1 / (s0^2 s) + F_2)`` exactly (``F'`` the
    derivative at ``s0``), so first-order cancellations between the parts are kept.
    """
    s0 = S.s
    B = S.absF[0].copy()
    if S.absF[1] is not None:
        B += h * S.absF[1]
    if S.absF[2] is not None:
        B += h * h / (s0 * s0 * (s0 - h)) * S.absF[2]
    if S.absF[3] is not None:
        B += h * h * S.absF[3]
    return B


def _margins(S: Sample) -> tuple[np.ndarray, np.ndarray]:
    """How far each disc may reach, and which eigenvalues are isolated (closer to the axis
    than a third of the distance to their nearest neighbour); see the module docstring."""
    w = S.w
    beta = S.dist.min(axis=1) / 3
    iso = beta > np.abs(w.real)
    m = np.abs(w.real)
    if iso.any():
        with np.errstate(invalid="ignore"):  # a lone eigenvalue (a 1x1 near block): inf - inf
            gap = S.dist[:, iso] - beta[iso]
        m = np.minimum(m, np.where(np.isnan(gap), np.inf, gap).min(axis=1))
    m[iso] = beta[iso]
    return m, iso


def _blocks(S: Sample, iso: np.ndarray, m: np.ndarray, B: np.ndarray):
    """Block margins and the block bound matrix (Frobenius norms of the blocks of ``B``).

    A pair block ``[[d_a, x], [0, d_b]]`` keeps clear of every point ``z`` with
    ``|d_a - z| >= m_a`` and ``|d_b - z| >= m_b`` by ``1 / |(T - z)^-1|_F >=
    1 / sqrt(1/m_a^2 + 1/m_b^2 + |x|^2 / (m_a m_b)^2)`` (block Gershgorin, Feingold-Varga).
    """
    pairs = [(a, b, x) for a, b, x in S.pairs if not (iso[a] or iso[b])]
    if not pairs:
        return m, B, np.arange(len(m))
    drop = [b for _, b, _ in pairs]
    keep = np.setdiff1d(np.arange(len(m)), drop)
    where = np.empty(len(m), dtype=np.intp)
    where[keep] = np.arange(len(keep))
    for a, b, _ in pairs:
        where[b] = where[a]
    drop = np.asarray(drop, dtype=np.intp)
    B2 = B * B  # sum the squares of each block's entries: rows, then columns
    R = B2[keep]
    R[where[drop]] += B2[drop]  # each block has one dropped member: no repeated index
    Bb = R[:, keep]
    Bb[:, where[drop]] += R[:, drop]
    Bb = np.sqrt(Bb)
    mb = m[keep].copy()
    for a, b, x in pairs:
        mb[where[a]] = 1 / math.sqrt(1 / m[a] ** 2 + 1 / m[b] ** 2 + abs(x) ** 2
                                     / (m[a] * m[b]) ** 2)
    return mb, Bb, where


def _scaling(S: Sample, h: float, weighted=(), margins=None):
    """Gershgorin scalings for ``|s - s0| <= h`` and the bound ``B``, or ``None``.

    Column 0 of ``t`` (per eigenvalue; both members of a pair block share theirs) proves
    that every non-isolated disc avoids the axis and every isolated one is isolated;
    ``(B t)_i`` bounds the coupling of eigenvalue ``i`` to all blocks (the entrywise sum over
    a block bounds its 2-norm). Column ``k`` gives eigenvalue ``weighted[k - 1]`` a large
    right-hand side, so that its disc radius :func:`_radius` is of second order in ``h``.
    All columns come from one factorisation. ``margins`` default to :attr:`Sample.margins`.
    """
    if not 0 < h < S.s:
        return None
    m, iso = S.margins if margins is None else margins
    if np.any(m <= 0):
        return None
    B = _bound(S, h)
    mb, Bb, where = _blocks(S, iso, m, B)
    N = Bb / mb[:, None]
    e = np.ones((len(mb), 1 + len(weighted)))
    for k, i in enumerate(weighted):
        e[where[i], k + 1] = _ISOLATED
    try:
        t = np.linalg.solve(np.eye(len(mb)) - N, e)
    except np.linalg.LinAlgError:
        return None
    if not (np.all(t > 0) and np.all(t - N @ t > 0)):
        return None
    return t[where], B


def _radius(t: np.ndarray, B: np.ndarray, i: int) -> float:
    """Radius of the disc of isolated eigenvalue ``i`` about its centre ``c_i(s)``."""
    return float((B[i] @ t - B[i, i] * t[i]) / t[i])


def _clear(S: Sample, h: float, skip=(), margins=None) -> bool:
    """No eigenvalue on the axis for real ``|s - s0| <= h`` (except those of ``skip`` and their
    conjugates): the Gershgorin system holds and every isolated complex eigenvalue keeps
    the sign of its real part, ``|Re c(s)| > radius`` there (all of them at once: the
    radii of :func:`_radius`, the slopes of :meth:`Sample.slope` and the remainders of
    second-order remainder ``(s - s0)^2 (F_-1,ii / (s0^2 s) + F_2,ii)`` of the centre, as
    arrays). ``margins`` default to :attr:`Sample.margins`."""
    margins = S.margins if margins is None else margins
    mask = margins[1] & S.tracked()
    mask[np.asarray(skip, dtype=np.intp)] = False
    crit = np.flatnonzero(mask)
    r = _scaling(S, h, crit, margins)
    if r is None:
        return False
    if not crit.size:
        return True
    t, B = r
    T = t[:, 1:]  # column k: the scaling that weights crit[k]
    k = np.arange(crit.size)
    tc = T[crit, k]
    radius = (np.einsum("kj,jk->k", B[crit], T) - B[crit, crit] * tc) / tc
    s0, (f_m1, _, f_2) = S.s, S.diagF
    slope = sum(c * f[crit] for c, f in zip((-1 / s0**2, 1.0, 2 * s0), S.diagF, strict=True)
                if f is not None)
    q = np.zeros(crit.size)
    if f_m1 is not None:
        q += np.abs(f_m1[crit].real) / (s0 * s0 * (s0 - h))
    if f_2 is not None:
        q += np.abs(f_2[crit].real)
    re = S.w[crit].real
    dre = h * np.real(slope) if not np.isscalar(slope) else np.zeros(crit.size)
    a, b = re - dre, re + dre
    low = np.where(a * b > 0, np.minimum(np.abs(a), np.abs(b)), 0.0)
    return bool(np.all(low - q * h * h > radius + S.absF[0][crit, crit]))


def _largest(ok, s0: float, guess: float) -> float:
    """Largest ``h`` in ``(0, s0/2]`` with ``ok(h)`` (a few doublings/halvings and bisections)."""
    hi_cap = 0.5 * s0
    h = min(guess, hi_cap)
    if ok(h):
        good, bad = h, None
        while good < hi_cap:
            nxt = min(2 * good, hi_cap)
            if not ok(nxt):
                bad = nxt
                break
            good = nxt
        if bad is None:
            return good
    else:
        bad, good = h, 0.0
        while bad > 1e-13 * s0:
            nxt = bad / 4
            if ok(nxt):
                good = nxt
                break
            bad = nxt
        if good == 0:
            return 0.0
    for _ in range(3):
        mid = math.sqrt(good * bad)
        good, bad = (mid, bad) if ok(mid) else (good, mid)
    return good


def clear_radius(S: Sample, guess: float) -> float:
    """Largest ``h`` found with no eigenvalue on the imaginary axis for ``|s - s0| <= h``."""
    return _largest(lambda h: _clear(S, h), S.s, guess)


def crossing_radius(S: Sample, i: int, first: bool = False) -> tuple[float, float]:
    """``(rho, slope)``: on ``[s0 - rho/2, s0 + rho/2]`` eigenvalue ``i`` (with its conjugate)
    is the only one that can be on the axis, and its real part is strictly monotone with
    ``d Re / ds`` of the sign of ``slope`` (``rho = 0``: not proven).

    ``first``: the first ``rho`` proven of ``1e-3 s0, 4^-1 1e-3 s0, ...`` instead of about the
    largest (each trial is a Gershgorin system of the sample's size: the block scan certifies
    a crossing on a full sample, 2000 states for F1000, and covers the rest of the gap with
    its near block)."""
    g = S.slope(i).real
    s0 = S.s
    f_m1, f_2 = S.diagF[0], S.diagF[2]

    def ok(rho):
        if not S.margins[1][i]:
            return False
        r = _scaling(S, rho, (i,))
        if r is None:
            return False
        radius = _radius(r[0][:, 1], r[1], i)
        half = rho / 2
        var = 0.0
        if f_m1 is not None:
            var += abs(f_m1[i].real) * (1 / (s0 - half) ** 2 - 1 / s0**2)
        if f_2 is not None:
            var += 2 * abs(f_2[i].real) * half
        if not abs(g) - var > 2 * radius / rho:
            return False
        ends = [S.centre(i, s0 - half).real, S.centre(i, s0 + half).real]
        slack = radius + S.absF[0][i, i]
        if not (ends[0] * g < 0 < ends[1] * g and min(map(abs, ends)) > slack):
            return False
        return _clear(S, rho, skip=(i,))

    if first:
        rho = 1e-3 * s0
        while rho > 1e-13 * s0:
            if ok(rho):
                return rho, g
            rho /= 4
        return 0.0, g
    return _largest(ok, s0, 1e-3 * s0), g


def origin_clear(S: Sample, r: int, h: float) -> bool:
    """For real ``|s - s0| <= h`` only the cluster of the ``r`` eigenvalues nearest 0 can be
    on the imaginary axis, and it stays in discs about its centres of radius at most a third
    of its distance to every other eigenvalue (``S`` from :func:`sample` with ``origin=r``).

    The cluster is isolated as one group (its members' discs may overlap each other, not the
    others'), every other eigenvalue as in :func:`_clear`. What the cluster does inside its
    discs is not resolved: a caller takes ``h`` as small as the speed is to be known, and
    the change of the unstable count across from certified counts on both sides.
    """
    w = S.w
    c = np.zeros(len(w), dtype=bool)
    c[np.argsort(np.abs(w))[:r]] = True
    if c.all():
        return False
    beta = S.dist.min(axis=1) / 3
    beta[c] = S.dist[c][:, ~c].min(axis=1) / 3
    iso = (beta > np.abs(w.real)) | c
    m = np.minimum(np.abs(w.real), (S.dist[:, iso] - beta[iso]).min(axis=1))
    m[iso] = beta[iso]
    return _clear(S, h, skip=np.flatnonzero(c), margins=(m, iso))


def axis_free(A: np.ndarray, eps: float) -> bool:
    """True when no matrix within 2-norm distance ``eps`` of ``A`` has an eigenvalue on the
    imaginary axis (``min_omega sigma_min(i omega I - A) > eps``).

    Byers' test: the distance is ``<= eps`` iff the Hamiltonian ``[[A, -eps I],
    [eps I, -A^H]]`` has an eigenvalue on the imaginary axis (Byers 1988, SIAM J. Sci.
    Stat. Comput. 9(5)). An eigenvalue counts as imaginary within a rounding margin, so
    the test errs on the side of "not free".
    """
    n = A.shape[0]
    eye = np.eye(n)
    H = np.block([[A, -eps * eye], [eps * eye, -A.conj().T]])
    mu = np.linalg.eigvals(H)
    margin = 1e3 * np.finfo(float).eps * np.linalg.norm(H, 1)
    return not np.any(np.abs(mu.real) <= margin)


@dataclass(frozen=True)
class Scan:
    """Result of :func:`certified_scan`."""

    crossings: tuple[Crossing, ...]  # each with its bracket, slope and direction
    ends: tuple[int, int]  # unstable eigenvalues at lo and hi
    samples: int


def certified_scan(family: SpeedFamily | StateFamily, lo: float, hi: float, divergence_speeds=(),
                   divergence_signs=(), solve=None) -> Scan:
    """Cover ``[lo, hi]`` with clear and single-crossing intervals (module docstring).

    Parameters
    ----------
    family : SpeedFamily or StateFamily
        A quadratic family or a first-order one (e.g. a closed loop with controller states).
    lo, hi : float
        Speed range (rad/s).
    divergence_speeds, divergence_signs : sequences
        The exact speeds where a real eigenvalue passes through 0 (``det A(s) = 0``) and the
        change of the unstable count there (+1 / -1); they are not searched here. A change of
        2 or more is that many poles through the origin at once (a pair, e.g. an isotropic
        rotor's): :func:`origin_clear` certifies the speeds within :data:`ORIGIN_WINDOW` of
        it, the scan the rest.
    solve : callable
        ``solve(speed0, omega0, v0) -> Crossing | None`` (the crossing solver).

    Raises
    ------
    CertificationError
        Where no interval certificate holds (an eigenvalue on or touching the axis, two
        crossings closer than resolved, too many samples).
    """
    return _Cover(family, lo, hi, divergence_speeds, divergence_signs, solve).run()


ORIGIN_WINDOW = 1e-11
"""Relative half-width of the speed interval in which poles through the origin together (a
pair) are located: one sample at their speed covers it (:func:`origin_clear`), the scan the
rest of the range up to its ends."""


class _Cover:
    def __init__(self, family, lo, hi, div_s, div_sign, solve):
        self.family, self.lo, self.hi = family, lo, hi
        self.parts = Parts.of(family)
        self.div = list(zip(div_s, div_sign, strict=True))
        self.origins = sorted((s, sign) for s, sign in self.div if abs(sign) >= 2)
        self.solve = solve
        self.count = 0
        self.found: list[Crossing] = []
        self.guess = 0.05

    def sample(self, s, origin: int = 0):
        self.count += 1
        if self.count > _MAX_SAMPLES:
            raise CertificationError(f"scan needed more than {_MAX_SAMPLES} samples")
        return sample(self.parts, s, origin)

    def sliver(self, a, b, count) -> bool:
        """A gap too narrow to split (next to poles through the origin, whose neighbouring
        discs are small) closed by one clear disc about its middle with ``count`` inside."""
        S = self.sample(0.5 * (a + b))
        return S.count == count and _clear(S, 0.5 * (b - a))

    def origin_window(self, s, sign):
        """``(a, b, S(a), S(b))``: ``[a, b] = s (1 -+ ORIGIN_WINDOW)`` around ``|sign|`` poles
        through the origin at ``s``, certified by :func:`origin_clear`, and the unstable count
        changing by ``sign`` from ``a`` to ``b`` (with the real divergences inside)."""
        r, w = abs(sign), ORIGIN_WINDOW * s
        a, b = s - w, s + w
        if not (self.lo < a and b < self.hi):
            raise CertificationError(
                f"{r} poles pass through the origin at {s:.10g} rad/s, at an end of the speed "
                "range: widen the range")
        S1, S2 = self.sample(a), self.sample(b)
        if S2.count - S1.count != self.div_net(a, b):
            raise CertificationError(
                f"near {s:.10g} rad/s, where {r} poles pass through the origin, the "
                f"unstable-pole count changes by {S2.count - S1.count} instead of "
                f"{self.div_net(a, b)}")
        if not origin_clear(self.sample(s, r), r, w):
            raise CertificationError(
                f"near {s:.10g} rad/s, where {r} poles pass through the origin, the other "
                "poles could not be proven to stay off the imaginary axis")
        return a, b, S1, S2

    def div_net(self, x, y) -> int:
        """Change of the unstable count by divergences between positions ``x`` and ``y``."""
        a, b = min(x, y), max(x, y)
        net = sum(sign for s, sign in self.div if a < s <= b)
        return net if y >= x else -net

    def radius(self, S) -> float:
        h = clear_radius(S, self.guess * S.s)
        if h > 0:
            self.guess = h / S.s
        return h

    def run(self) -> Scan:
        lo, hi = self.lo, self.hi
        Sa, Sb = self.sample(lo), self.sample(hi)
        ha, hb = self.radius(Sa), self.radius(Sb)
        left, start = (lo, Sa.count, Sa), lo + ha
        for s, sign in self.origins:  # certified first; the gaps then stop at their windows
            a, b, S1, S2 = self.origin_window(s, sign)
            self.gap(start, a - self.radius(S1), left, (a, S1.count, S1), 0)
            left, start = (b, S2.count, S2), b + self.radius(S2)
        self.gap(start, hi - hb, left, (hi, Sb.count, Sb), 0)
        found = sorted(self.found, key=lambda c: c.value)
        return Scan(tuple(found), (Sa.count, Sb.count), self.count)

    def gap(self, a, b, left, right, depth):
        """Certify ``(a, b)``; ``left``/``right`` are ``(position, unstable count, sample)``
        known just outside it (only divergences between position and gap)."""
        (xa, ca, _), (xb, cb, _) = left, right
        net = cb - ca - self.div_net(xa, xb)
        if a >= b:
            if net != 0:
                raise CertificationError(_count_change_message(a, net, left[2], right[2]))
            return
        if depth > 200 or b - a < 1e-12 * b:
            if net == 0 and depth <= 200 and self.sliver(a, b, ca):
                return
            digits = next(d for d in range(10, 18) if f"{a:.{d}g}" != f"{b:.{d}g}" or d == 17)
            raise CertificationError(
                f"cannot certify {a:.{digits}g}..{b:.{digits}g} rad/s (width {b - a:.2g} "
                "rad/s): an eigenvalue stays on or touches the imaginary axis, or two "
                "crossings lie closer together than resolved")
        if net != 0 and self.try_crossing(a, b, left, right, depth):
            return
        m = math.sqrt(a * b) if b > 2 * a else 0.5 * (a + b)
        Sm = self.sample(m)
        h = self.radius(Sm)
        if net == 0 and h < 0.01 * (b - a) and self.parts.size <= _BYERS_MAX_STATES:
            H = 0.5 * (b - a)
            while H > max(h, 1e-12 * m):  # Byers: the distance of A(m) to the axis
                lo_, hi_ = max(m - H, 0.5 * m), m + H
                eps = 1.01 * max(self.parts.norm_bound(lo_, m), self.parts.norm_bound(m, hi_))
                if axis_free(self.parts.state_matrix(m), eps):
                    h = min(m - lo_, H)  # no eigenvalue on the axis in [m - h, m + h]
                    break
                H /= 10
        mid = (m, Sm.count, Sm)
        self.gap(a, m - h, left, mid, depth + 1)
        self.gap(m + h, b, mid, right, depth + 1)

    def seeds(self, a, b, samples):
        """Newton starts ``(speed, omega, v)`` from eigenvalues predicted to cross in (a, b)."""
        out = []
        n = self.family.n  # the solver's mode shape: the DOFs, or every state of a StateFamily
        for S in samples:
            for j in np.flatnonzero(S.tracked()):
                d = S.slope(j)
                if d.real == 0:
                    continue
                sp = S.s - S.w[j].real / d.real
                if a < sp < b:
                    out.append((abs(sp - S.s), sp, S.w[j].imag + (sp - S.s) * d.imag,
                                S.X[:n, j]))
        out.sort(key=lambda x: x[0])
        return [x[1:] for x in out[:4]]

    def try_crossing(self, a, b, left, right, depth) -> bool:
        for s0, w0, v0 in self.seeds(a, b, (left[2], right[2])):
            sol = self.solve(s0, w0, v0)
            if sol is None or not a < sol.value < b:
                continue
            S = self.sample(sol.value)
            i = int(np.argmin(np.abs(S.w - 1j * sol.omega)))
            mine = [i]
            if S.mirror:  # and its mirror image, crossing with it
                j = int(np.argmin(np.abs(S.w + 1j * sol.omega)))
                if i == j:
                    continue
                mine.append(j)
            rho, g = crossing_radius(S, i)
            if rho == 0:
                continue
            half = rho / 2
            others = S.count - sum(int(S.w[k].real > 0) for k in mine)
            below = others + (len(mine) if g < 0 else 0)
            above = others + (len(mine) if g > 0 else 0)
            self.found.append(replace(sol, bracket=(sol.value - half, sol.value + half))
                              .directed(g))
            xs = sol.value
            self.gap(a, xs - half, left, (xs - half, below + self.div_net(xs, xs - half), S),
                     depth + 1)
            self.gap(xs + half, b, (xs + half, above + self.div_net(xs, xs + half), S), right,
                     depth + 1)
            return True
        return False


def scan_crossings(family: SpeedFamily | StateFamily, lo: float, hi: float
                    ) -> tuple[list[Crossing], tuple[int, int]]:
    """Every crossing in ``[lo, hi]`` by :func:`certified_scan` with the divergences of
    :mod:`brakectl.stability.engines.divergence`, and the unstable counts at the ends.

    The scan runs with one BLAS thread: its matrices (2n = 200 for a 100-DOF model) are too
    small for threads to pay, and on a loaded machine OpenBLAS's waiting threads make the
    ``disk_brake100`` scan tens of times slower (analyses/README.md, "Timings behind
    choices in the code").
    """
    from brakectl.models.family import one_blas_thread
    from brakectl.stability.engines.crossing import is_complex, solve_crossing
    from brakectl.stability.engines.divergence import divergences

    with one_blas_thread():
        divs = divergences(family, lo, hi)
        scan = certified_scan(family, lo, hi, [c.value for c in divs],
                              [c.signed_poles for c in divs],
                              solve=lambda s0, w0, v0: solve_crossing(family, s0, w0, v0))
    found = list(scan.crossings)
    if is_complex(family):  # no mirror image: one pole crosses
        found = [replace(c, poles=1) for c in found]
    return found + divs, scan.ends
