"""Floquet multipliers and exponents of a linear time-periodic system (docs/floquet.md): the
engine of :func:`brakectl.floquet` for a periodic system and the coupled model.

For ``x' = A(t) x`` with period ``T`` every solution is a combination of Floquet solutions
``x(t) = exp(rho t) p(t)``, ``p`` T-periodic. The multipliers ``m = exp(rho T)`` are the
eigenvalues of the monodromy matrix; the exponent's real part ``log|m| / T`` is the growth
rate (1/s), its imaginary part ``arg(m) / T`` the frequency, defined only up to multiples of
the mesh frequency ``2 pi / T`` (``p(t)`` absorbs the rest); the principal value in
``(-pi/T, pi/T]`` is reported. The system is asymptotically stable when every growth rate is
negative, apart from neutral rigid-body modes; the verdict is decided outside each
multiplier's error estimate (first order, from the monodromy's factors, the rounding of
their product and the eigensolver; docs/floquet.md): "marginally stable" when a multiplier
lies on the unit circle within it (an undamped system), and a multiplier below what the
monodromy resolves gives only an upper bound on its growth rate.

A **rigid-body mode** is a constant solution ``x(t) = v`` with ``A(t) v = 0`` at every
``t`` (the free rotation of a drivetrain), or, without damping to ground, its drift
``x(t) = u + t v`` (``A(t) u = v`` at every ``t``): its multiplier is exactly 1 and it neither
grows nor decays exponentially. It is found from the matrices, not from the multipliers: the
common null space of the ``A(t)`` (and the drift vectors ``u``), after one diagonal balancing
of all of them and each scaled by its Frobenius norm, singular values below
:data:`RIGID_TOL`. That subspace is invariant under the monodromy, so it is deflated
exactly (``Phi`` in an orthonormal basis of the subspace and its complement is block
triangular): its multipliers are reported as exactly 1 and neutral,
the others are the eigenvalues of the complement block. A slowly decaying real mode (the
coupled model's bearing-damped rotation, ``rho = -0.17`` 1/s, multiplier ``1 - 2e-8`` at
``1e6`` rad/s) is not in that subspace and stays a real mode at every speed; so is a periodic
solution at a tongue boundary (multiplier 1, ``v`` not an equilibrium).

Examples
--------
>>> import numpy as np, brakectl
>>> from brakectl.dynamics.periodic import PeriodicSystem
>>> A = np.array([[0.0, 1.0], [-4.0, -0.2]])
>>> res = brakectl.floquet(PeriodicSystem.piecewise([(1.0, A)]))
>>> round(res.max_exponent, 12), res.verdict
(-0.1, 'stable')
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

ROUNDING = np.finfo(float).eps / 2
"""Unit roundoff of double precision."""

RESOLVED = 1e-3
"""A growth rate is resolved when its multiplier's error estimate is below this share of
the multiplier's modulus (the rate then known to within about ``1e-3 / T``); otherwise only
its upper bound ``log(|m| + error) / T`` is reported."""

RIGID_TOL = 1e-12
"""Largest ``|A(t) v| / (|A(t)| |v|)`` of a rigid-body direction ``v`` (exact null vectors
reach 1e-16; the coupled model's bearing-damped rotation 1e-10 at 1e6 rad/s)."""


@dataclass(frozen=True, eq=False)
class FloquetResult:
    """Floquet multipliers of a periodic system (or of the coupled model at a speed).

    Attributes
    ----------
    model : PeriodicSystem or Params
        What was analysed.
    period : float
        ``T`` (s): the mesh period for the coupled model.
    multipliers : ndarray of complex (n,)
        Eigenvalues of the monodromy, largest growth rate first.
    modes : ndarray of complex (n, n)
        Column ``i``: the Floquet mode (monodromy eigenvector, unit norm) of multiplier ``i``.
    neutral : ndarray of bool (n,)
        Rigid-body modes (multiplier 1, constant solution): excluded from the verdict.
    errors : ndarray of float (n,)
        Estimate of each multiplier's error ``|m_computed - m|`` (0 for a neutral one): the
        monodromy's factors' errors and the rounding of their product and of the eigensolver,
        propagated to first order through the eigenvalue's condition (docs/floquet.md).
    blocks : tuple of str or None
        For the coupled model: ``"drivetrain"`` or ``"tilt"`` per multiplier.
    speed : float or None
        Disc speed (rad/s) for the coupled model.
    """

    model: object
    period: float
    multipliers: np.ndarray
    modes: np.ndarray
    neutral: np.ndarray
    errors: np.ndarray
    blocks: tuple | None = None
    speed: float | None = None

    @property
    def exponents(self) -> np.ndarray:
        """``log(m) / T`` (complex, 1/s); imaginary part the principal value, ``(-pi/T, pi/T]``."""
        with np.errstate(divide="ignore"):
            return np.log(self.multipliers.astype(complex)) / self.period

    @property
    def growth_rates(self) -> np.ndarray:
        """``log|m| / T`` (1/s): how fast each Floquet solution grows (> 0) or decays."""
        with np.errstate(divide="ignore"):
            return np.log(np.abs(self.multipliers)) / self.period

    @property
    def frequencies_hz(self) -> np.ndarray:
        """``arg(m) / (2 pi T)`` (Hz), ambiguous by multiples of ``1 / T``."""
        return np.angle(self.multipliers) / (2 * math.pi * self.period)

    @property
    def growth_rate_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lower, upper)`` (1/s): ``log(|m| -+ error) / T``; ``lower`` is ``-inf`` where the
        error reaches the multiplier's modulus (only an upper bound is known)."""
        a, e = np.abs(self.multipliers), self.errors
        with np.errstate(divide="ignore", invalid="ignore"):
            lower = np.where(a > e, np.log(np.maximum(a - e, 0.0)) / self.period, -np.inf)
            upper = np.log(a + e) / self.period
        return lower, upper

    @property
    def resolved(self) -> np.ndarray:
        """Multipliers whose growth rate is known (error below :data:`RESOLVED` of
        ``|m|``); for the others only the upper bound of :attr:`growth_rate_bounds`."""
        return self.errors <= RESOLVED * np.abs(self.multipliers)

    @property
    def max_exponent(self) -> float:
        """Largest growth rate of the non-neutral modes (1/s); ``-inf`` if there is none."""
        g = self.growth_rates[~self.neutral]
        return float(g.max()) if g.size else -math.inf

    @property
    def verdict(self) -> str:
        """``"unstable"`` if a multiplier lies outside the unit circle by more than its error,
        ``"stable"`` if every non-neutral one lies inside by more than its error, otherwise
        ``"marginally stable"``: on the circle within the computation's error (an undamped
        system), neither growth nor decay resolved."""
        lower, upper = (b[~self.neutral] for b in self.growth_rate_bounds)
        if np.any(lower > 0):
            return "unstable"
        return "stable" if np.all(upper < 0) else "marginally stable"

    @property
    def stable(self) -> bool:
        """Every non-neutral multiplier lies inside the unit circle by more than its error
        (asymptotic stability up to rigid motion)."""
        return self.verdict == "stable"

    @property
    def dominant(self) -> int:
        """Index of the non-neutral multiplier with the largest growth rate."""
        g = np.where(self.neutral, -np.inf, self.growth_rates)
        return int(np.argmax(g))

    @property
    def dominant_mode(self) -> np.ndarray:
        """Floquet mode (complex, unit norm) of the largest growth rate."""
        return self.modes[:, self.dominant]

    def block_max_exponent(self, block: str) -> float:
        """Largest non-neutral growth rate among the multipliers of ``block`` (1/s)."""
        if self.blocks is None or block not in self.blocks:
            raise ValueError(f"no block {block!r} in this result")
        sel = (np.asarray(self.blocks) == block) & ~self.neutral
        return float(self.growth_rates[sel].max())

    def __len__(self) -> int:
        return self.multipliers.size

    def __repr__(self) -> str:
        where = f"speed={self.speed:g} rad/s, " if self.speed is not None else ""
        return (f"FloquetResult({where}period={self.period:.6g} s, {len(self)} multipliers, "
                f"{int(self.neutral.sum())} neutral, max_exponent={self.max_exponent:.6g} 1/s, "
                f"{self.verdict})")

    def to_dict(self) -> dict:
        """JSON-ready: speed, period, max_exponent, verdict, stable, neutral (and blocks) per
        multiplier, and per multiplier ``{re, im, error, growth_rate, growth_rate_lower_bound,
        growth_rate_upper_bound}``: ``growth_rate`` is ``null`` where it is not resolved
        (then only the upper bound holds), the lower bound ``null`` where it is ``-inf``."""
        lower, upper = self.growth_rate_bounds
        multipliers = [
            {"re": float(m.real), "im": float(m.imag), "error": float(e),
             "growth_rate": float(g) if ok else None,
             "growth_rate_lower_bound": float(lo) if math.isfinite(lo) else None,
             "growth_rate_upper_bound": float(hi)}
            for m, e, g, ok, lo, hi in zip(self.multipliers, self.errors, self.growth_rates,
                                           self.resolved, lower, upper, strict=True)]
        out = {
            "speed": self.speed,
            "period": self.period,
            "max_exponent": self.max_exponent,
            "verdict": self.verdict,
            "stable": self.stable,
            "multipliers": multipliers,
            "neutral": [bool(n) for n in self.neutral],
        }
        if self.blocks is not None:
            out["blocks"] = list(self.blocks)
        return out

    def plot(self, ax=None):
        """Multipliers and the unit circle (:func:`brakectl.plot.floquet.plot_multipliers`)."""
        from brakectl.plot.floquet import plot_multipliers

        return plot_multipliers(self, ax=ax)


def _null_space(S: np.ndarray) -> np.ndarray:
    """Orthonormal basis of the right singular vectors of ``S`` below ``RIGID_TOL``."""
    _, sv, Vh = np.linalg.svd(S)
    rank = int(np.sum(sv > RIGID_TOL * sv[0])) if sv.size and sv[0] > 0 else 0
    return Vh[rank:].conj().T


def rigid_body_basis(matrices) -> np.ndarray:
    """Orthonormal basis ``(n, r)`` of the rigid-body subspace of ``x' = A(t) x``: the common
    null space ``N`` of the matrices and the drift vectors ``u`` with ``A(t) u`` one vector of
    ``N`` at every instant (see the module docstring)."""
    from scipy.linalg import matrix_balance

    mats = [np.asarray(A, dtype=float) for A in matrices]
    n = mats[0].shape[0]
    # one diagonal scaling D for all matrices (balancing of sum |A_k|): units (metres, radians,
    # velocities) must not decide what counts as small; null vectors of D^-1 A D are D^-1 v
    _, (d, _perm) = matrix_balance(sum(np.abs(A) for A in mats), permute=False, separate=True)
    mats = [A * d[None, :] / d[:, None] for A in mats]
    scale = [max(np.linalg.norm(A), 1e-300) for A in mats]
    N = _null_space(np.vstack([A / s for A, s in zip(mats, scale, strict=True)]))
    if N.shape[1] == 0:
        return N
    # [A_k, -N] [u; c] = 0 for every k: u drifts along N c (u in N itself gives c = 0).
    S = np.vstack([np.hstack([A, -N]) / s for A, s in zip(mats, scale, strict=True)])
    Z = _null_space(S)
    R = d[:, None] * np.hstack([N, Z[:n]])
    U, sv, _ = np.linalg.svd(R, full_matrices=False)
    return U[:, sv > 1e-8 * sv[0]]


def spectrum(factors, period: float, matrices):
    """Multipliers, unit eigenvectors, the neutral mask and each multiplier's error estimate
    of the monodromy, the product of ``factors`` (:class:`~brakectl.dynamics.periodic.Transition`,
    in time order), sorted by growth rate (largest first); the rigid-body subspace is
    deflated exactly."""
    Phi = np.eye(factors[0].matrix.shape[0])
    for f in factors:
        Phi = f.matrix @ Phi
    Q = rigid_body_basis(matrices)
    r = Q.shape[1]
    n = Phi.shape[0]
    if r:
        full, _ = np.linalg.qr(np.hstack([Q, np.eye(n)]))
        P = full[:, r:n]
        J, X, Y = Q.T @ Phi @ Q, Q.T @ Phi @ P, P.T @ Phi @ P
    else:
        P, Y = np.eye(n), Phi
    lam, left, right, eig_error = _eig_with_error(Y)
    V = np.zeros((n, n), dtype=complex)
    V[:, :r] = Q
    for i in range(lam.size):
        # x = Q a + P y with (J - lam) a + X y = 0 (J - lam is invertible unless lam ~ 1).
        a = (np.linalg.lstsq(J - lam[i] * np.eye(r), -X @ right[:, i], rcond=None)[0]
             if r else np.zeros(0))
        V[:, r + i] = Q @ a + P @ right[:, i]
    # the complement's eigenvalues move, to first order, by l^H E r / l^H r with E the
    # monodromy's error and l = P l_Y, r = P r_Y (block triangular form)
    errors = np.concatenate([np.zeros(r), eig_error
                             + multiplier_errors(factors, P @ left, P @ right)])
    m = np.concatenate([np.ones(r, dtype=complex), lam])
    neutral = np.arange(n) < r
    V = V / np.linalg.norm(V, axis=0)
    with np.errstate(divide="ignore"):
        order = np.argsort(-np.log(np.abs(m)), kind="stable")
    return m[order], V[:, order], neutral[order], errors[order]


def _eig_with_error(Y: np.ndarray):
    """Eigenvalues, left and right eigenvectors of ``Y`` and the eigensolver's part of each
    eigenvalue's error: LAPACK's balanced QR algorithm is backward stable, exact for
    ``Y + E`` with ``|D^-1 E D| <= n u |D^-1 Y D|`` in its balancing ``D``, so the
    eigenvalue moves by at most ``|D l| n u |D^-1 Y D| |D^-1 r| / |l^H r|`` (first order)."""
    from scipy.linalg import eig, matrix_balance

    lam, left, right = eig(Y, left=True, right=True)
    Yb, (d, _perm) = matrix_balance(Y, permute=False, separate=True)
    n = Y.shape[0]
    size = n * ROUNDING * np.linalg.norm(Yb, 2)
    err = (size * np.linalg.norm(d[:, None] * left, axis=0)
           * np.linalg.norm(right / d[:, None], axis=0) / np.abs(np.sum(left.conj() * right, 0)))
    return lam, left, right, err


def multiplier_errors(factors, left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """First-order error estimate of each eigenvalue of the product ``F_m ... F_1`` of
    ``factors`` from the factors' own errors and the rounding of the products.

    With ``l, r`` an eigenvalue's left and right eigenvectors (columns of ``left`` and
    ``right``), ``S_k = F_m ... F_{k+1}`` and ``P_k = F_k ... F_1``, an error ``E_k`` of
    factor ``k`` (``|D_k^-1 E_k D_k| <= e_k`` in the factor's scaling) and the rounding
    ``R_k`` of the product ``F_k P_{k-1}`` (``|R_k| <= n u |F_k| |P_{k-1}|`` entrywise) move
    the eigenvalue by at most ``sum_k (e_k |D_k S_k^H l| |D_k^-1 P_{k-1} r|
    + n u |S_k^H l|^T |F_k| |P_{k-1}| |r|) / |l^H r|``.
    """
    n = left.shape[0]
    prefix = [np.eye(n)]
    for f in factors[:-1]:
        prefix.append(f.matrix @ prefix[-1])
    lk = left.astype(complex)
    total = np.zeros(left.shape[1])
    for f, P in zip(reversed(factors), reversed(prefix), strict=True):
        d = f.scale[:, None]
        rk = P @ right
        total += f.error * np.linalg.norm(d * lk, axis=0) * np.linalg.norm(rk / d, axis=0)
        total += n * ROUNDING * np.sum(np.abs(lk) * (np.abs(f.matrix) @ (np.abs(P)
                                                                        @ np.abs(right))), 0)
        lk = f.matrix.conj().T @ lk
    return total / np.abs(np.sum(left.conj() * right, axis=0))
