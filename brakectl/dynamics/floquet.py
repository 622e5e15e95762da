"""Floquet multipliers and exponents of a linear time-periodic system (docs/floquet.md).

For ``x' = A(t) x`` with period ``T`` every solution is a combination of Floquet solutions
``x(t) = exp(rho t) p(t)``, ``p`` T-periodic. The multipliers ``m = exp(rho T)`` are the
eigenvalues of the monodromy matrix; the exponent's real part ``log|m| / T`` is the growth
rate (1/s), its imaginary part ``arg(m) / T`` the frequency, defined only up to multiples of
the mesh frequency ``2 pi / T`` (``p(t)`` absorbs the rest); the principal value in
``(-pi/T, pi/T]`` is reported. The system is asymptotically stable when every growth rate is
negative, apart from neutral rigid-body modes.

A **rigid-body mode** is a constant solution ``x(t) = v`` with ``A(t) v = 0`` at every
``t`` (the free rotation of a drivetrain): its multiplier is exactly 1 and it neither grows
nor decays. It is recognised by two tests together: the multiplier is within
:data:`NEUTRAL_TOL` of 1, and its eigenvector ``v`` of the monodromy satisfies
``|A(t) v| <= RIGID_TOL |A(t)| |v|`` (Frobenius norm) on every segment (or at the sample
instants of a smooth system). A slowly decaying real mode (multiplier just below 1, e.g. a
rotation damped by bearings) fails the first test as soon as ``|rho| T > 1e-7`` (for the coupled
model's bearing-damped rotation, ``rho = -0.17`` 1/s, up to 2e4 rad/s); a periodic
solution at a tongue boundary (multiplier 1, ``v`` not an equilibrium) fails the second.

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

NEUTRAL_TOL = 1e-7
"""Largest ``|m - 1|`` of a multiplier recognised as a rigid-body mode."""

RIGID_TOL = 1e-8
"""Largest ``|A(t) v| / (|A(t)| |v|)`` of a rigid-body mode's vector ``v``."""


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


def rigid_body(multipliers: np.ndarray, vectors: np.ndarray, matrices) -> np.ndarray:
    """Which multipliers are rigid-body modes (see the module docstring for the two tests)."""
    out = np.zeros(multipliers.size, dtype=bool)
    for i in np.flatnonzero(np.abs(multipliers - 1.0) <= NEUTRAL_TOL):
        v = vectors[:, i]
        v = v * np.exp(-1j * np.angle(v[np.argmax(np.abs(v))]))  # real up to rounding
        out[i] = all(np.linalg.norm(A @ v) <= RIGID_TOL * np.linalg.norm(A) * np.linalg.norm(v)
                     for A in matrices)
    return out


def spectrum(Phi: np.ndarray, period: float, matrices):
    """Multipliers, unit eigenvectors and the neutral mask of monodromy ``Phi``, sorted by
    growth rate (largest first)."""
    m, V = np.linalg.eig(Phi)
    V = V / np.linalg.norm(V, axis=0)
    neutral = rigid_body(m, V, matrices)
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
