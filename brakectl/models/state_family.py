"""Speed families of first-order systems: ``x' = A(speed) x``.

    A(speed) = A0 + A1 / speed + speed A2 + speed^2 A3

with constant ``N x N`` matrices. Every :class:`~brakectl.models.family.SpeedFamily` has an
exact first-order form (:func:`first_order`); a brake with a controller in the loop
(:func:`brakectl.closed_loop`) is one of these and no longer a quadratic family, because
the controller adds states of its own. The stability engine (poles, crossings, the
certified scan) works on either kind.

Examples
--------
>>> import brakectl
>>> from brakectl.models.state_family import first_order
>>> fam = first_order(brakectl.brake_family(brakectl.preset("paper")))
>>> fam.n, fam.states
(4, ('q1', 'q2', 'q1_dot', 'q2_dot'))
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from brakectl.models.family import (
    SpeedFamily,
    batched_eigvals,
    check_speed,
    checked_matrix,
    is_sparse,
    polynomial_speeds,
)

TERMS = ("A0", "A1", "A2", "A3")
"""The four matrices, multiplying ``1``, ``1/speed``, ``speed`` and ``speed^2``."""


@dataclass(frozen=True, eq=False)
class StateFamily:
    """Matrices of ``A(speed) = A0 + A1/speed + speed A2 + speed^2 A3``.

    Attributes
    ----------
    A0, A1, A2, A3 : ndarray, shape (N, N)
        Speed-independent part, the part times ``1/speed`` (1/s * rad/s), per rad/s and
        per (rad/s)^2.
    states : tuple of str
        Names of the ``N`` states.
    parameters : dict
        Named factors the family was built from (name -> value, SI units); see
        :meth:`value` and :meth:`with_value`.
    rebuild : callable, optional
        ``rebuild(name, value) -> StateFamily``: the family with one factor changed (set by
        the constructor that knows how the matrices depend on the factors).
    units : dict
        SI unit of each named factor (``"-"`` where missing).
    """

    A0: np.ndarray
    A1: np.ndarray
    A2: np.ndarray
    A3: np.ndarray
    states: tuple[str, ...]
    parameters: dict = field(default_factory=dict)
    rebuild: Callable | None = field(default=None, repr=False)
    units: dict = field(default_factory=dict)

    def __post_init__(self):
        n = len(self.states)
        for name in TERMS:  # dense: every algorithm on a first-order family is
            a = checked_matrix(getattr(self, name), name, n, allow_complex=True)
            if is_sparse(a):
                a = a.toarray()
                a.setflags(write=False)
            object.__setattr__(self, name, a)
        object.__setattr__(self, "states", tuple(self.states))
        object.__setattr__(self, "parameters", dict(self.parameters))

    def __repr__(self) -> str:
        return f"StateFamily(n={self.n}, states={self.states[:6]}{'...' if self.n > 6 else ''})"

    @property
    def n(self) -> int:
        """Number of states ``N`` (the length of a mode shape)."""
        return len(self.states)

    @property
    def speed_independent(self) -> bool:
        """True when ``A1 = A2 = A3 = 0``: the poles are the same at every speed."""
        return not (np.any(self.A1) or np.any(self.A2) or np.any(self.A3))

    @property
    def terms(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(A0, A1, A2, A3)``."""
        return self.A0, self.A1, self.A2, self.A3

    def dense(self) -> StateFamily:
        """Itself: a first-order family is always stored dense."""
        return self

    def state_matrix(self, speed) -> np.ndarray:
        """``A(speed)``, shape (N, N), or (len(speed), N, N) for an array of speeds."""
        s = check_speed(speed)[..., None, None]
        return self.A0 + self.A1 / s + s * self.A2 + s**2 * self.A3

    def state_matrix_derivative(self, speed: float) -> np.ndarray:
        """``dA/dspeed = -A1/speed^2 + A2 + 2 speed A3`` at one speed."""
        s = float(check_speed(speed))
        return -self.A1 / s**2 + self.A2 + 2 * s * self.A3

    def poles(self, speed) -> np.ndarray:
        """Eigenvalues of ``A(speed)``: shape (N,), or (len(speed), N) for an array."""
        return batched_eigvals(self.state_matrix(speed))

    def second_order(self) -> SpeedFamily | None:
        """The family as a quadratic :class:`SpeedFamily` when it is known to be one
        (a closed loop with a static controller), else ``None`` (here: always)."""
        return None

    def singular_speeds(self) -> np.ndarray:
        """Every real ``speed > 0`` with ``det A(speed) = 0`` (an eigenvalue at 0), sorted.

        ``speed A(speed) = A1 + speed A0 + speed^2 A2 + speed^3 A3`` is a matrix polynomial:
        :func:`~brakectl.models.family.polynomial_speeds`.
        """
        return polynomial_speeds([self.A1, self.A0, self.A2, self.A3])

    def parameter_names(self) -> tuple[str, ...]:
        """The recorded factors (the model contract, :class:`brakectl.models.contract.Model`)."""
        return tuple(self.parameters)

    def unit(self, name: str) -> str:
        """SI unit of the named factor (``"-"``: dimensionless or not recorded)."""
        self.value(name)
        return self.units.get(name, "-")

    def value(self, name: str) -> float:
        """The value of the named factor (see :attr:`parameters`)."""
        if name not in self.parameters:
            known = ", ".join(sorted(self.parameters)) or "none"
            raise ValueError(f"unknown parameter {name!r} of this model; known: {known}")
        return float(self.parameters[name])

    def with_value(self, name: str, value: float) -> StateFamily:
        """The family with factor ``name`` set to ``value`` (rebuilt from its factors)."""
        self.value(name)
        if self.rebuild is None:
            raise ValueError(f"this model cannot be rebuilt with another {name}")
        return self.rebuild(name, float(value))


def first_order(family: SpeedFamily) -> StateFamily:
    """The exact first-order form of a quadratic speed family, states ``[q, q']``.

    Each power ``k`` of the speed (-1, 0, 1, 2) has the damping term ``C_k`` and the
    stiffness term ``K_k`` of the family's table (``C1, C0, G, C2`` and ``Km1, K0, K1, K2``);
    its first-order term has the lower block row ``[-M^-1 K_k | -M^-1 C_k]`` (and
    ``A0`` the identity block on top), so ``A(speed)`` equals
    :meth:`SpeedFamily.state_matrix` at every speed.
    """
    family = family.dense()
    n = family.n
    Minv = np.linalg.inv(family.M)
    blocks = []
    # powers 0, -1, 1, 2: the order of A0, A1, A2, A3
    for c, k in (("C0", "K0"), ("C1", "Km1"), ("G", "K1"), ("C2", "K2")):
        A = np.zeros((2 * n, 2 * n), dtype=complex if family.is_complex else float)
        A[n:, :n] = -Minv @ getattr(family, k)
        A[n:, n:] = -Minv @ getattr(family, c)
        blocks.append(A)
    blocks[0][:n, n:] = np.eye(n)
    states = (*family.dofs, *(f"{q}_dot" for q in family.dofs))
    return StateFamily(*blocks, states=states)
