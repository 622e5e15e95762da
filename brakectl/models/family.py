"""Speed-dependent quadratic eigenvalue models.

Every linear model brakectl analyses is a member of the family

    lambda^2 M + lambda C(speed) + K(speed),
    C(speed) = C0 + C1 / speed + speed G,    K(speed) = K0 + speed^2 K2,

of any size ``n``: ``C1 / speed`` is friction-direction damping, ``speed G`` the
gyroscopic coupling, ``speed^2 K2`` centrifugal stiffening. The paper's 2-DOF brake is
one instance (:func:`brakectl.brake_family`); a finite-element-reduced brake is another.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np


def check_speed(speed) -> np.ndarray:
    """``speed`` as a float array, or a ``ValueError`` saying why it is not a valid speed."""
    try:
        s = np.asarray(speed, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"speed must be a number in rad/s, got {speed!r}") from None
    if s.size == 0:
        raise ValueError("speed: no speeds given")
    if not np.all(np.isfinite(s)):
        raise ValueError(f"speed must be finite, got {speed!r}")
    if np.any(s <= 0):
        bad = s[s <= 0].flat[0]
        raise ValueError(
            f"speed = {bad:g} rad/s is not > 0; the brake model is singular at standstill "
            "(its friction damping term divides by the speed)"
        )
    return s


_MIN_EIG_WORK = 32_000
"""Eigenvalue work (matrices x size^3) per thread below which a thread does not pay."""


def batched_eigvals(A: np.ndarray) -> np.ndarray:
    """``np.linalg.eigvals`` of a stack of matrices, split over the CPUs for large stacks.

    LAPACK releases the GIL, so chunks of the stack run in parallel threads; each chunk
    is the same LAPACK call as in one batched ``np.linalg.eigvals``, so the eigenvalues
    are identical. Small stacks (< about 500 4x4 matrices per CPU) stay in one call.
    """
    A = np.asarray(A)
    if A.ndim < 3:
        return np.linalg.eigvals(A)
    size = A.shape[-1]
    stack = A.reshape(-1, size, size)
    workers = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    parts = min(workers or 1, len(stack) * size**3 // _MIN_EIG_WORK)
    if parts < 2:
        return np.linalg.eigvals(A)
    with ThreadPoolExecutor(parts) as pool:
        chunks = list(pool.map(np.linalg.eigvals, np.array_split(stack, parts)))
    return np.concatenate(chunks).reshape(A.shape[:-1])


def state_matrices(mats, speeds) -> np.ndarray:
    """``A(s) = [[0, I], [-M^-1 K(s), -M^-1 C(s)]]`` for matrices ``mats = (M, C0, C1, G, K0,
    K2)`` (each (..., n, n)) and speeds broadcast against their leading axes.

    Built from the ``M^-1`` products, so a grid of speeds costs a few broadcast
    multiply-adds instead of one solve per speed.
    """
    M, C0, C1, G, K0, K2 = mats
    s = np.asarray(speeds, dtype=float)[..., None, None]
    n = M.shape[-1]
    Minv = np.linalg.inv(M)
    MK = -(Minv @ K0) - s**2 * (Minv @ K2)
    MC = -(Minv @ C0) - (Minv @ C1) / s - s * (Minv @ G)
    A = np.zeros(np.broadcast_shapes(MK.shape, MC.shape)[:-2] + (2 * n, 2 * n))
    A[..., :n, n:] = np.eye(n)
    A[..., n:, :n] = MK
    A[..., n:, n:] = MC
    return A


@dataclass(frozen=True, eq=False)
class SpeedFamily:
    """Matrices of ``lambda^2 M + lambda (C0 + C1/speed + speed G) + K0 + speed^2 K2``.

    Attributes
    ----------
    M, C0, C1, G, K0, K2 : ndarray, shape (n, n)
        Mass, speed-independent damping, friction-direction damping (times speed),
        gyroscopic matrix (per rad/s), stiffness and centrifugal stiffness (per (rad/s)^2).
    dofs : tuple of str
        Names of the ``n`` degrees of freedom.
    """

    M: np.ndarray
    C0: np.ndarray
    C1: np.ndarray
    G: np.ndarray
    K0: np.ndarray
    K2: np.ndarray
    dofs: tuple[str, ...]

    def __post_init__(self):
        n = len(self.dofs)
        for name in ("M", "C0", "C1", "G", "K0", "K2"):
            a = np.array(getattr(self, name), dtype=float)  # a private, read-only copy
            if a.shape != (n, n):
                raise ValueError(f"{name} must have shape ({n}, {n}), got {a.shape}")
            if not np.isfinite(a).all():
                raise ValueError(f"{name} has non-finite entries")
            a.setflags(write=False)
            object.__setattr__(self, name, a)

    @property
    def n(self) -> int:
        """Number of degrees of freedom."""
        return len(self.dofs)

    def damping(self, speed) -> np.ndarray:
        """``C(speed)``, shape (n, n), or (len(speed), n, n) for an array of speeds."""
        s = check_speed(speed)[..., None, None]
        return self.C0 + self.C1 / s + s * self.G

    def stiffness(self, speed) -> np.ndarray:
        """``K(speed)``, shape (n, n), or (len(speed), n, n) for an array of speeds."""
        s = check_speed(speed)[..., None, None]
        return self.K0 + s**2 * self.K2

    def matrices(self, speed: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(M, C, K)`` at one speed."""
        return self.M.copy(), self.damping(speed), self.stiffness(speed)

    def state_matrix(self, speed) -> np.ndarray:
        """First-order ``A = [[0, I], [-M^-1 K, -M^-1 C]]``; batched over an array of speeds."""
        return state_matrices((self.M, self.C0, self.C1, self.G, self.K0, self.K2),
                              check_speed(speed))

    def state_matrix_derivative(self, speed: float) -> np.ndarray:
        """``dA/dspeed`` at one speed: ``[[0, 0], [-M^-1 K'(s), -M^-1 C'(s)]]``."""
        s = float(check_speed(speed))
        n = self.n
        dK = 2 * s * self.K2
        dC = -self.C1 / s**2 + self.G
        dA = np.zeros((2 * n, 2 * n))
        dA[n:, :n] = -np.linalg.solve(self.M, dK)
        dA[n:, n:] = -np.linalg.solve(self.M, dC)
        return dA

    def poles(self, speed) -> np.ndarray:
        """Eigenvalues of ``A(speed)``: shape (2n,), or (len(speed), 2n) for an array."""
        return batched_eigvals(self.state_matrix(speed))
