"""Time-varying mesh stiffness of the helical gear stage (paper Fig. 13; docs/model.md).

A rectangular wave of period ``T_mesh = 2 pi / (Z_p Omega_p)``, ``Omega_p = Omega R_r / R_p``
(the pinion speed from the base radii; the tooth count ``Z_p`` sets the mesh frequency).
Each period starts with its two-pair part (``k_max``, share ``epsilon - 1``) followed by the
one-pair part (``k_min``, share ``2 - epsilon``).

Examples
--------
>>> import brakectl
>>> ms = brakectl.mesh_stiffness(brakectl.preset("paper"), speed=10.0)
>>> round(ms.frequency_hz, 3)
70.028
>>> float(ms.k(0.0)), float(ms.k_mean)
(200000000.0, 160000000.0)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from brakectl.models.family import check_speed_limits
from brakectl.models.params import Params


@dataclass(frozen=True)
class MeshStiffness:
    """The rectangular mesh-stiffness wave at one disc speed.

    Attributes
    ----------
    speed : float
        Disc (and wheel) speed Omega, rad/s.
    period : float
        Mesh period ``T_mesh`` (s).
    k_min, k_max : float
        One-pair and two-pair stiffness (N/m).
    epsilon : float
        Contact ratio; the two-pair part lasts ``(epsilon - 1) T_mesh``.
    model : Params or None
        The parameters the wave was computed from (not compared, not in the repr).
    """

    speed: float
    period: float
    k_min: float
    k_max: float
    epsilon: float
    model: Params | None = field(default=None, compare=False, repr=False)

    @property
    def two_pair_duration(self) -> float:
        """Length of the two-pair (``k_max``) part of each period, s."""
        return (self.epsilon - 1.0) * self.period

    @property
    def k_mean(self) -> float:
        """Time average ``(epsilon - 1) k_max + (2 - epsilon) k_min`` (N/m)."""
        return (self.epsilon - 1.0) * self.k_max + (2.0 - self.epsilon) * self.k_min

    @property
    def frequency(self) -> float:
        """Mesh frequency ``Z_p Omega_p`` in rad/s."""
        return 2 * math.pi / self.period

    @property
    def frequency_hz(self) -> float:
        """Mesh frequency in Hz."""
        return 1.0 / self.period

    def k(self, t):
        """Mesh stiffness at time(s) ``t`` (s); vectorised. At a switch the new value holds.

        The switches are the floating-point instants ``n * T`` and ``n * T + a``
        (``a`` = :attr:`two_pair_duration`) that :meth:`switching_times` returns; ``t`` is
        compared with exactly those numbers (not through ``t mod T``, whose rounding puts
        about half of them on the old side), so ``k`` is ``k_max`` from ``n * T`` on and
        ``k_min`` from ``n * T + a`` on, and one ulp before a switch the old value holds.
        """
        t = np.asarray(t, dtype=float)
        T = self.period
        n = np.floor(t / T)
        # t / T may round across an integer: step n so that n T <= t < (n + 1) T in floats
        n = n + (t >= (n + 1.0) * T) - (t < n * T)
        return np.where(t < n * T + self.two_pair_duration, self.k_max, self.k_min)

    def to_dict(self) -> dict:
        """JSON-ready: the fields with ``k_mean`` and ``frequency_hz``."""
        return {"speed": self.speed, "period": self.period, "k_min": self.k_min,
                "k_max": self.k_max, "epsilon": self.epsilon, "k_mean": self.k_mean,
                "frequency_hz": self.frequency_hz}

    def switching_times(self, t_end: float, t_start: float = 0.0) -> np.ndarray:
        """Instants in ``(t_start, t_end)`` where the stiffness jumps, sorted.

        Jumps of zero height (``k_min == k_max``, or ``epsilon`` at 1 or 2) are included:
        they are where a segment-wise integrator restarts.
        """
        T, a = self.period, self.two_pair_duration
        n0 = math.floor(t_start / T) - 1
        n1 = math.ceil(t_end / T) + 1
        n = np.arange(n0, n1 + 1)
        cand = np.concatenate([n * T, n * T + a])
        cand = np.unique(cand)
        return cand[(cand > t_start) & (cand < t_end)]


def mesh_stiffness(params: Params, speed: float) -> MeshStiffness:
    """The mesh stiffness wave of the gear stage at disc speed ``speed`` (rad/s > 0).

    Parameters
    ----------
    params : Params
    speed : float
        Disc speed Omega (rad/s), which is also the wheel speed.

    Returns
    -------
    MeshStiffness

    Examples
    --------
    >>> import brakectl
    >>> ms = brakectl.mesh_stiffness(brakectl.preset("paper"), 12.0)
    >>> ms.switching_times(0.03).round(5).tolist()
    [0.00714, 0.0119, 0.01904, 0.0238]
    """
    speed = float(check_speed_limits(speed))
    g = params.gear
    pinion_speed = speed * g.R_r / g.R_p
    period = 2 * math.pi / (g.Z_p * pinion_speed)
    return MeshStiffness(speed=speed, period=period, k_min=g.k_min, k_max=g.k_max,
                         epsilon=g.epsilon, model=params)
