"""A first-order family whose crossing set is two ellipses in the plane (speed, g): a closed
form for stability charts.

Two uncoupled pole pairs ``sigma_k(s, g) +- i omega_k``:

    sigma1 = (s - 5)^2 / 4 + (g - 1)^2 - 1            (10 Hz; stable inside the ellipse)
    sigma2 = 1 - ((s - 8.5) / 0.2)^2 - ((g - 2.6) / 0.1)^2   (20 Hz; unstable inside)

so the crossing set is exactly the two ellipses ``sigma1 = 0`` and ``sigma2 = 0``, and the
number of unstable poles is 2 outside the large ellipse, 0 inside it, 4 inside the small one.
Each ``sigma`` is a polynomial of degree 2 in the speed (``A0 + s A2 + s^2 A3``) and in ``g``
(set by ``rebuild``). Nothing here calls brakectl's analyses.
"""

from __future__ import annotations

import numpy as np

from brakectl.models.state_family import StateFamily

OMEGA = (2 * np.pi * 10.0, 2 * np.pi * 20.0)


def sigma(s, g):
    """The two growth rates at ``(s, g)`` (1/s)."""
    s, g = np.asarray(s, dtype=float), np.asarray(g, dtype=float)
    return ((s - 5) ** 2 / 4 + (g - 1) ** 2 - 1,
            1 - ((s - 8.5) / 0.2) ** 2 - ((g - 2.6) / 0.1) ** 2)


def unstable_count(s, g) -> int:
    return int(2 * sum(x > 0 for x in sigma(s, g)))


def _pair(growth, omega):
    return growth * np.eye(2) + np.array([[0.0, omega], [-omega, 0.0]])


def family(g: float = 0.0) -> StateFamily:
    """The family at ``g`` (a named factor ``g``, changed by ``with_value``)."""
    Z = np.zeros((2, 2))

    def blocks(a, b):
        return np.block([[a, Z], [Z, b]])

    w1, w2 = OMEGA
    A0 = blocks(_pair(6.25 - 1 + (g - 1) ** 2, w1),
                _pair(1 - 8.5**2 / 0.04 - ((g - 2.6) / 0.1) ** 2, w2))
    A2 = blocks(-2.5 * np.eye(2), (2 * 8.5 / 0.04) * np.eye(2))
    A3 = blocks(0.25 * np.eye(2), (-1 / 0.04) * np.eye(2))
    return StateFamily(A0, np.zeros((4, 4)), A2, A3, states=("a1", "a2", "b1", "b2"),
                       parameters={"g": float(g)}, rebuild=lambda name, v: family(v))
