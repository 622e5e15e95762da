"""Floquet multipliers and exponents of a linear time-periodic system (docs/floquet.md).

For ``x' = A(t) x`` with period ``T`` every solution is a combination of Floquet solutions
``x(t) = exp(rho t) p(t)``, ``p`` T-periodic. The multipliers ``m = exp(rho T)`` are the
eigenvalues of the monodromy matrix; the exponent's real part ``log|m| / T`` is the growth
rate (1/s), its imaginary part ``arg(m) / T`` the frequency, defined only up to multiples of
the mesh frequency ``2 pi / T`` (``p(t)`` absorbs the rest); the principal value in
``(-pi/T, pi/T]`` is reported. The system is asymptotically stable when every growth rate is
negative, apart from neutral rigid-body modes.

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
>>> round(res.max_exponent, 12), res.stable
(-0.1, True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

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
    def max_exponent(self) -> float:
        """Largest growth rate of the non-neutral modes (1/s); ``-inf`` if there is none."""
        g = self.growth_rates[~self.neutral]
        return float(g.max()) if g.size else -math.inf

    @property
    def stable(self) -> bool:
        """Every non-neutral growth rate is negative (asymptotic stability up to rigid motion)."""
        return self.max_exponent < 0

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
                f"{'stable' if self.stable else 'unstable'})")

    def to_dict(self) -> dict:
        """JSON-ready: speed, period, max_exponent, stable, multipliers ``[{re, im}]`` (and
        per multiplier its growth rate, whether neutral and its block)."""
        out = {
            "speed": self.speed,
            "period": self.period,
            "max_exponent": self.max_exponent,
            "stable": self.stable,
            "multipliers": [{"re": float(m.real), "im": float(m.imag)}
                            for m in self.multipliers],
            "growth_rates": [float(g) for g in self.growth_rates],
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


def spectrum(Phi: np.ndarray, period: float, matrices):
    """Multipliers, unit eigenvectors and the neutral mask of monodromy ``Phi``, sorted by
    growth rate (largest first); the rigid-body subspace is deflated exactly."""
    Q = rigid_body_basis(matrices)
    r = Q.shape[1]
    n = Phi.shape[0]
    if r:
        full, _ = np.linalg.qr(np.hstack([Q, np.eye(n)]))
        P = full[:, r:n]
        J, X, Y = Q.T @ Phi @ Q, Q.T @ Phi @ P, P.T @ Phi @ P
        lam, Yv = np.linalg.eig(Y)
        V = np.zeros((n, n), dtype=complex)
        V[:, :r] = Q
        for i in range(lam.size):
            # x = Q a + P y with (J - lam) a + X y = 0 (J - lam is invertible unless lam ~ 1).
            a = np.linalg.lstsq(J - lam[i] * np.eye(r), -X @ Yv[:, i], rcond=None)[0]
            V[:, r + i] = Q @ a + P @ Yv[:, i]
        m = np.concatenate([np.ones(r, dtype=complex), lam])
        neutral = np.arange(n) < r
    else:
        m, V = np.linalg.eig(Phi)
        neutral = np.zeros(n, dtype=bool)
    V = V / np.linalg.norm(V, axis=0)
    with np.errstate(divide="ignore"):
        order = np.argsort(-np.log(np.abs(m)), kind="stable")
    return m[order], V[:, order], neutral[order]


def floquet(model, speed: float | None = None) -> FloquetResult:
    """Floquet multipliers, exponents and the stability verdict of a periodic system.

    Parameters
    ----------
    model : PeriodicSystem or Params
        A :class:`~brakectl.dynamics.periodic.PeriodicSystem`, or the parameters of the
        coupled brake-gear model (then ``speed`` is required): its periodic steady state at
        ``speed`` is found by shooting and linearised along the orbit
        (:func:`brakectl.dynamics.coupled_floquet.coupled_floquet`).
    speed : float, optional
        Disc speed (rad/s > 0), for the coupled model only.

    Returns
    -------
    FloquetResult

    Examples
    --------
    >>> import numpy as np, brakectl
    >>> from brakectl.dynamics.periodic import PeriodicSystem
    >>> sys = PeriodicSystem.piecewise([(0.5, np.zeros((1, 1))), (0.5, -np.eye(1))])
    >>> brakectl.floquet(sys).growth_rates.round(12).tolist()
    [-0.5]
    """
    from brakectl.dynamics.periodic import PeriodicSystem
    from brakectl.models.params import Params

    if isinstance(model, PeriodicSystem):
        if speed is not None:
            raise ValueError("speed is for the coupled model; a PeriodicSystem has its own A(t)")
        matrices = model.sample_matrices()
        m, V, neutral = spectrum(model.monodromy(), model.period, matrices)
        return FloquetResult(model=model, period=model.period, multipliers=m, modes=V,
                             neutral=neutral)
    if isinstance(model, Params):
        if speed is None:
            raise ValueError("floquet(params, speed): the coupled model needs a speed (rad/s)")
        from brakectl.dynamics.coupled_floquet import coupled_floquet

        return coupled_floquet(model, speed)
    raise ValueError(f"floquet: cannot analyse a {type(model).__name__}; give a "
                     "PeriodicSystem or the Params of the coupled brake-gear model")
