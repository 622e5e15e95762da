"""Divergences: real poles through the origin, where ``det K(s) = 0`` (``det A(s) = 0`` for a
first-order family), found exactly as eigenvalues of a companion pencil, and poles through
the origin together (a pair of an isotropic rotor). Every engine takes them from here: the
Hurwitz determinant and the interval scan count only pairs ``+-i omega``.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from brakectl.models.family import SpeedFamily, polynomial_speeds
from brakectl.models.state_family import StateFamily
from brakectl.stability.crossing_record import DESTABILISING, STABILISING, Crossing
from brakectl.stability.engines.crossing import eigenvalue_slope, is_complex


def unstable_count(family: SpeedFamily, s: float) -> int:
    return int(np.sum(family.poles(s).real > 0))


ORIGIN_RTOL = 1e-11
"""Speeds of ``det K(s) = 0`` closer together than this (relative) are one event: as many
poles at the origin at once (a pair through it, e.g. an isotropic rotor at its critical
speed, where ``K(s)`` vanishes on a plane; ``det K`` touches zero, so its sign cannot tell)."""


def divergences(family, lo, hi) -> list[Crossing]:
    """Real eigenvalues through 0: speeds where ``det K(s) = 0``,
    ``K(s) = Km1/s + K0 + s K1 + s^2 K2``.

    ``s K(s) = Km1 + s K0 + s^2 K1 + s^3 K2`` is a matrix polynomial: every such ``s`` is an
    eigenvalue of its companion pencil (:func:`~brakectl.models.family.polynomial_speeds`;
    with ``K2`` alone, ``s^2`` of the pencil ``K0 v = -s^2 K2 v``), so all are found
    at once however close two lie (a grid of ``det K`` signs misses a pair between two
    samples, e.g. a narrow stable window). Each real one in range is kept where ``det K``
    changes sign across it and polished by ``brentq``. ``K`` is constant for every brake.
    Several at one speed (within :data:`ORIGIN_RTOL`, below the scan's
    :data:`~brakectl.stability.engines.interval_certificate.ORIGIN_WINDOW`) are poles through the
    origin together (:func:`_origin_crossing`).

    A first-order family (:class:`StateFamily`) has an eigenvalue at 0 where
    ``det A(s) = 0``: the candidates are :meth:`StateFamily.singular_speeds`.
    """
    if is_complex(family):
        return []  # no mirror image: a pole through 0 is a crossing like any other (scan)
    if isinstance(family, StateFamily):
        cands = family.singular_speeds()

        def matrix(x):
            return family.state_matrix(x)
    else:
        laurent_terms = np.any(family.Km1) or np.any(family.K1)
        if not (laurent_terms or np.any(family.K2)):
            return []
        d = family.dense()
        low = None if np.any(d.Km1) else _low_rank_speeds(d.K0, d.K1, d.K2, lo, hi)
        if low is not None:
            cands = low
        elif laurent_terms:  # s K(s), or K(s) itself without Km1 (a pencil of 2n, not 3n)
            coef = [d.K0, d.K1, d.K2]
            cands = polynomial_speeds([d.Km1, *coef] if np.any(d.Km1) else coef)
        else:
            t = scipy.linalg.eigvals(family.K0, -family.K2)
            t = t[np.isfinite(t)]
            cands = np.sqrt(np.sort(t.real[(np.abs(t.imag) <= 1e-6 * np.abs(t))
                                           & (t.real > 0)]))

        def matrix(x):
            return family.stiffness(x)
    cands = cands[(cands >= lo) & (cands <= hi)]
    if not cands.size:
        return []
    from scipy.optimize import brentq  # scipy.optimize costs ~0.2 s to import: only here

    groups = np.split(cands, np.flatnonzero(np.diff(cands) > ORIGIN_RTOL * cands[1:]) + 1)
    cands = np.array([g.mean() for g in groups])
    out = []
    for i, s0 in enumerate(cands):
        others = np.abs(np.delete(cands, i) - s0)
        d = min(1e-6 * s0, others.min() / 3 if len(others) else math.inf)
        a, b = max(lo, s0 - d), min(hi, s0 + d)
        if len(groups[i]) > 1:
            out.extend(_origin_crossing(family, float(s0), len(groups[i]), a, b))
            continue
        # det K of a large model overflows (100 DOF at 1e8 N/m): its sign, scaled by |det|
        # at a bracket end, is continuous and keeps brentq's root
        ref = max(np.linalg.slogdet(matrix(x))[1] for x in (a, b))

        def det(x, ref=ref):
            sign, logabs = np.linalg.slogdet(matrix(x))
            return float(sign) * math.exp(logabs - ref)

        if not det(a) * det(b) < 0:
            continue  # a touching (double) root or a near-real complex pair: no crossing
        s = brentq(det, a, b, xtol=1e-14, rtol=1e-14)
        slope = float(eigenvalue_slope(family, 0.0, s).real)
        out.append(Crossing(value=s, direction=DESTABILISING if slope > 0 else STABILISING,
                            frequency_hz=0.0, growth_slope=slope))
    return out


LOW_RANK_FRACTION = 0.25
""":func:`_low_rank_speeds` applies when the terms ``K1, K2`` together have rank at most this
share of the DOFs (a factor that enters a few DOFs among hundreds: a brake's friction)."""


def _low_rank_speeds(K0, K1, K2, lo: float, hi: float) -> np.ndarray | None:
    """Every real ``s`` in about ``[lo, hi]`` where ``K(s) = K0 + s K1 + s^2 K2`` is singular,
    from a pencil of twice the rank of ``K1, K2`` instead of twice the DOFs; ``None`` when
    those terms are not of low rank (:data:`LOW_RANK_FRACTION`) or ``K`` is near singular
    at the middle of the range (the caller then takes the full pencil).

    With ``c`` the middle, ``K(c + t) = K(c) + t (K1 + 2 c K2) + t^2 K2 = K(c) + Q B(t) P^T``,
    ``Q`` and ``P`` orthonormal bases of the columns of ``[K1 K2]`` and of the rows of
    ``[K1; K2]`` (their singular vectors above ``n eps`` times the largest singular value:
    what is dropped is below the rounding of the terms themselves). By Sylvester's
    determinant identity ``det K(c + t) = det K(c) det(I + P^T K(c)^-1 Q B(t))``, so with
    ``K(c)`` invertible the ``s = c + t`` are exactly the eigenvalues ``t`` of the
    ``r x r`` quadratic ``I + t G B1 + t^2 G B2``, ``G = P^T K(c)^-1 Q``, all found at once by
    its companion pencil. The caller keeps those where ``det K`` changes sign, as for the
    full pencil.
    """
    n = K0.shape[0]
    U, su, _ = np.linalg.svd(np.hstack([K1, K2]), full_matrices=False)
    _, sv, Vh = np.linalg.svd(np.vstack([K1, K2]), full_matrices=False)
    if not su[0] > 0:
        return None
    eps = np.finfo(float).eps
    r, rr = (int(np.sum(x > n * eps * x[0])) for x in (su, sv))
    if max(r, rr) > LOW_RANK_FRACTION * n:
        return None
    c = 0.5 * (lo + hi)
    Kc = K0 + c * K1 + c * c * K2
    if np.linalg.cond(Kc) > 1e10:  # near a divergence at the middle: the full pencil
        return None
    Q, P = U[:, :r], Vh[:rr].T
    B1, B2 = (Q.T @ X @ P for X in (K1 + 2 * c * K2, K2))
    G = P.T @ np.linalg.solve(Kc, Q)
    A1, A2 = G @ B1, G @ B2  # rr x rr
    X = np.eye(2 * rr)
    X[rr:, rr:] = A2
    Y = np.zeros((2 * rr, 2 * rr))
    Y[:rr, rr:] = -np.eye(rr)
    Y[rr:, :rr], Y[rr:, rr:] = np.eye(rr), A1
    t = scipy.linalg.eigvals(-Y, X)
    s = c + t[np.isfinite(t)]
    keep = (np.abs(s.imag) <= 1e-6 * np.abs(s)) & (s.real > 0)
    return np.sort(s.real[keep])


def _origin_crossing(family, s0: float, r: int, a: float, b: float) -> list[Crossing]:
    """The crossing of ``r`` poles at the origin at speed ``s0`` (``[a, b]`` around it holds
    no other zero of ``det K``), or none where as many leave as enter.

    Its direction is the change of the unstable count from ``a`` to ``b`` (a pair of an
    isotropic rotor: +2, both poles at once; the scan or the Hurwitz count then checks it).
    Its slope is first-order perturbation theory of the semisimple eigenvalue 0 of ``A(s0)``:
    the poles leave the origin as ``lambda = (s - s0) mu`` with ``mu`` the eigenvalues of
    ``(W^H Z)^-1 W^H A'(s0) Z``, ``Z`` and ``W`` its right and left null spaces.
    """
    net = unstable_count(family, b) - unstable_count(family, a)
    if net == 0:
        return []  # as many poles leave the right half-plane as enter it: a touch
    U, _, Vh = np.linalg.svd(family.state_matrix(s0))
    Z, W = Vh[-r:].conj().T, U[:, -r:]
    mu = np.linalg.eigvals(np.linalg.solve(W.conj().T @ Z,
                                           W.conj().T @ family.state_matrix_derivative(s0) @ Z))
    along = mu.real[np.sign(mu.real) == np.sign(net)]
    slope = float(along.mean()) if along.size else 0.0
    return [Crossing(value=s0, direction=DESTABILISING if net > 0 else STABILISING,
                     frequency_hz=0.0, growth_slope=slope, poles=abs(net))]
