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
            a = checked_matrix(getattr(self, name), name, n)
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

        ``speed A(speed) = A1 + speed A0 + speed^2 A2 + speed^3 A3`` is a matrix polynomial;
        its eigenvalues are those of a block companion pencil (size ``d N``, ``d`` its
        degree), so all are found at once however close two lie. Near-real ones (relative
        imaginary part below 1e-6) are returned; the caller confirms a sign change.
        """
        import scipy.linalg

        coef = [self.A1, self.A0, self.A2, self.A3]
        while len(coef) > 2 and not np.any(coef[-1]):
            coef.pop()
        d, n = len(coef) - 1, self.n
        X = np.eye(d * n)
        X[-n:, -n:] = coef[-1]
        Y = np.zeros((d * n, d * n))
        Y[: (d - 1) * n, n:] = -np.eye((d - 1) * n)
        Y[-n:, :] = np.hstack(coef[:-1])
        t = scipy.linalg.eigvals(-Y, X)
        t = t[np.isfinite(t)]
        keep = (np.abs(t.imag) <= 1e-6 * np.abs(t)) & (t.real > 0)
        return np.sort(t.real[keep])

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

    ``A0 = [[0, I], [-M^-1 K0, -M^-1 C0]]``, ``A1 = [[0, 0], [0, -M^-1 C1]]``,
    ``A2 = [[0, 0], [0, -M^-1 G]]``, ``A3 = [[0, 0], [-M^-1 K2, 0]]``: ``A(speed)`` equals
    :meth:`SpeedFamily.state_matrix` at every speed.
    """
    family = family.dense()
    n = family.n
    Minv = np.linalg.inv(family.M)
    blocks = []
    for lower in ((family.K0, family.C0), (None, family.C1), (None, family.G),
                  (family.K2, None)):
        A = np.zeros((2 * n, 2 * n))
        if lower[0] is not None:
            A[n:, :n] = -Minv @ lower[0]
        if lower[1] is not None:
            A[n:, n:] = -Minv @ lower[1]
        blocks.append(A)
    blocks[0][:n, n:] = np.eye(n)
    states = (*family.dofs, *(f"{q}_dot" for q in family.dofs))
    return StateFamily(*blocks, states=states)
