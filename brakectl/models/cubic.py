"""Cubic springs: the smooth nonlinear model kind of a model file with a ``[nonlinear]`` table.

A :class:`NonlinearFamily` is a linear :class:`~brakectl.SpeedFamily` (the linearisation at
the equilibrium ``q = 0``) plus cubic springs, so that its equations are

    M q'' + C(speed) q' + K(speed) q + f(q) = 0,
    f(q) = sum over springs of  k3 d^3 (e_i - e_j),   d = q_i - q_j   (q_j = 0: to ground),

a spring between DOFs ``i`` and ``j`` pulling ``-k3 d^3`` on ``i`` and ``+k3 d^3`` on ``j``
(``k3 > 0`` hardening, ``k3 < 0`` softening; N/m^3). It satisfies the nonlinear model contract
(:class:`brakectl.models.contract.NonlinearModel`, written down in ``docs/nonlinear.md``):
``linear_family()``, ``dofs``, ``force(q, v, speed)`` as a CasADi expression, ``smooth``.

Examples
--------
>>> import numpy as np, brakectl
>>> from brakectl.models.cubic import CubicSpring, NonlinearFamily
>>> lin = brakectl.SpeedFamily.from_terms({"M": np.eye(2), "K0": np.eye(2)})
>>> nl = NonlinearFamily(lin, (CubicSpring(0, 1, 2.0), CubicSpring(0, None, 1.0)))
>>> nl.force_values(np.array([1.0, 0.0])).tolist()   # 2 (1-0)^3 + 1 * 1^3 on q1, -2 on q2
[3.0, -2.0]
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from brakectl.models.family import SpeedFamily


@dataclass(frozen=True)
class CubicSpring:
    """A cubic spring: force ``-k3 (q_i - q_j)^3`` on DOF ``i``, ``+k3 (q_i - q_j)^3`` on
    ``j`` (``j = None``: to ground, ``-k3 q_i^3`` on ``i``).

    Attributes
    ----------
    i : int
        0-based index of the first DOF.
    j : int or None
        0-based index of the second DOF, or ``None`` for a spring to ground.
    k3 : float
        Cubic stiffness (N/m^3; negative: softening).
    """

    i: int
    j: int | None
    k3: float

    def __post_init__(self):
        if not math.isfinite(self.k3):
            raise ValueError(f"k3 must be a finite number (N/m^3), got {self.k3!r}")
        if self.j is not None and self.j == self.i:
            raise ValueError(f"a cubic spring between DOF {self.i} and itself; give one DOF "
                             "for a spring to ground")


@dataclass(frozen=True, eq=False)
class NonlinearFamily:
    """A speed family with cubic springs (see the module documentation).

    Attributes
    ----------
    family : SpeedFamily
        The linear part: the exact linearisation at ``q = 0``.
    springs : tuple of CubicSpring
        The cubic springs (DOF indices into ``family.dofs``).
    """

    family: SpeedFamily
    springs: tuple[CubicSpring, ...]

    smooth = True
    """The cubic force is a polynomial: its derivatives at 0 give the Lyapunov coefficient."""

    def __post_init__(self):
        if not isinstance(self.family, SpeedFamily):
            raise ValueError("NonlinearFamily: family must be a SpeedFamily, got "
                             f"{type(self.family).__name__}")
        springs = tuple(self.springs)
        n = self.family.n
        for s in springs:
            for idx in (s.i, s.j):
                if idx is not None and not 0 <= idx < n:
                    raise ValueError(f"cubic spring DOF index {idx} is outside 0..{n - 1}")
        object.__setattr__(self, "springs", springs)

    # the nonlinear model contract
    def linear_family(self) -> SpeedFamily:
        """The linearisation at the equilibrium ``q = 0`` (the linear part itself)."""
        return self.family

    @property
    def dofs(self) -> tuple[str, ...]:
        return self.family.dofs

    @property
    def name(self) -> str | None:
        return self.family.name

    @property
    def n(self) -> int:
        return self.family.n

    def force(self, q, v, speed):
        """The nonlinear force ``f(q)`` (n x 1) of CasADi column vectors ``q``, ``v`` (unused:
        cubic springs do not depend on the velocity) and the speed (unused)."""
        import casadi as ca

        f = [0] * self.n
        for s in self.springs:
            d = q[s.i] if s.j is None else q[s.i] - q[s.j]
            g = s.k3 * d**3
            f[s.i] = f[s.i] + g
            if s.j is not None:
                f[s.j] = f[s.j] - g
        return ca.vertcat(*[fi if not isinstance(fi, int) else 0 * q[0] for fi in f])

    def force_values(self, q) -> np.ndarray:
        """``f(q)`` in numpy, for one displacement vector ``q`` (n,) or a stack (..., n)."""
        q = np.asarray(q, dtype=float)
        f = np.zeros_like(q)
        for s in self.springs:
            d = q[..., s.i] if s.j is None else q[..., s.i] - q[..., s.j]
            g = s.k3 * d**3
            f[..., s.i] += g
            if s.j is not None:
                f[..., s.j] -= g
        return f

    # the model contract (named factors of the linear part; the springs do not scale)
    def parameter_names(self) -> tuple[str, ...]:
        return self.family.parameter_names()

    def value(self, name: str) -> float:
        return self.family.value(name)

    def with_value(self, name: str, value: float) -> NonlinearFamily:
        return replace(self, family=self.family.with_value(name, value))

    def unit(self, name: str) -> str:
        return self.family.unit(name)

    def __repr__(self) -> str:
        label = f"{self.name!r}, " if self.name else ""
        return f"NonlinearFamily({label}n={self.n}, cubic springs={len(self.springs)})"
