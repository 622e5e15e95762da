"""Modes of the coupled model at the mean mesh stiffness (the paper's Table 4).

Examples
--------
>>> import brakectl
>>> table = brakectl.modal_table(brakectl.preset("paper"), speed=4.0)
>>> float(table.frequency_hz[0]), table.dominant_dof[0]
(0.0, 'q3')
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np

from brakectl.models.coupled import DOFS, coupled_matrices
from brakectl.models.family import check_speed_limits
from brakectl.models.mesh_stiffness import mesh_stiffness
from brakectl.models.params import Params
from brakectl.results import ResultSequence, describe_model, write_csv


class ModalTableRow(NamedTuple):
    """One row of a :class:`ModalTable`."""

    frequency_hz: float
    damping_ratio: float
    dominant_dof: str
    eigenvalue: complex
    energy_share: np.ndarray

    def __repr__(self) -> str:  # the energy shares are an array: left out, as in every repr
        return (f"ModalTableRow(frequency_hz={self.frequency_hz:.6g}, "
                f"damping_ratio={self.damping_ratio:.4g}, dominant_dof={self.dominant_dof!r})")


@dataclass(frozen=True, eq=False, repr=False)
class ModalTable(ResultSequence):
    """Frequencies, damping ratios and dominant DOFs of the coupled model's modes.

    A sequence of :class:`ModalTableRow`: ``len(t)``, ``t[0].frequency_hz``, ``for m in t``.

    Attributes
    ----------
    speed : float
        Disc speed (rad/s) of the linearisation.
    k : float
        Mesh stiffness used (N/m), the mean ``k_mean``.
    eigenvalues : ndarray (n_modes,)
        One eigenvalue per mode (``Im >= 0``); the rigid-body mode is listed as 0.
    frequency_hz : ndarray (n_modes,)
        Damped frequency ``Im(lambda) / 2 pi``, ascending.
    damping_ratio : ndarray (n_modes,)
        ``-Re(lambda) / |lambda|``; NaN for the rigid-body mode (undefined); negative for
        a mode that grows (squeal).
    dominant_dof : tuple of str
        The DOF holding most kinetic energy ``M_ii |phi_i|^2`` of the mode shape.
    energy_share : ndarray (n_modes, 8)
        Kinetic-energy share of each DOF in each mode (rows sum to 1).
    model : Params
        The parameters of the coupled model.
    """

    speed: float
    k: float
    eigenvalues: np.ndarray
    frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    dominant_dof: tuple[str, ...]
    energy_share: np.ndarray
    model: Params

    def _items(self) -> tuple:
        return tuple(ModalTableRow(float(f), float(z), d, complex(e), sh) for f, z, d, e, sh in zip(
            self.frequency_hz, self.damping_ratio, self.dominant_dof, self.eigenvalues,
            self.energy_share, strict=True))

    def __repr__(self) -> str:
        growing = int(np.sum(self.damping_ratio < 0))
        return (f"ModalTable({len(self.frequency_hz)} modes at speed {self.speed:g} rad/s, "
                f"{self.frequency_hz.max():.4g} Hz highest, {growing} growing, "
                f"model={describe_model(self.model)})")

    def to_dict(self) -> dict:
        """``{"speed", "k", "modes": [{"frequency_hz", "damping_ratio", "dominant_dof"},
        ...]}`` (NaN: None), as :meth:`Modes.to_dict` gives its speed."""
        modes = []
        for f, z, d in zip(self.frequency_hz, self.damping_ratio, self.dominant_dof,
                           strict=True):
            modes.append({"frequency_hz": float(f),
                          "damping_ratio": None if math.isnan(z) else float(z),
                          "dominant_dof": d})
        return {"speed": float(self.speed), "k": float(self.k), "modes": modes}

    def to_csv(self, path: str | Path) -> None:
        """Write the table as CSV: columns mode, frequency_hz, damping_ratio, dominant_dof
        and the energy share of each DOF (``share_y1``, ...), every digit."""
        write_csv(path, ["mode", "frequency_hz", "damping_ratio", "dominant_dof",
                         *(f"share_{q}" for q in DOFS)],
                  ([i + 1, f, z, d, *self.energy_share[i]]
                   for i, (f, z, d) in enumerate(zip(self.frequency_hz, self.damping_ratio,
                                                     self.dominant_dof, strict=True))))

    def plot(self, ax=None):
        """Bar chart of each mode's kinetic-energy share by DOF (see :mod:`brakectl.plot`)."""
        from brakectl.plot.poles import plot_modal_table

        return plot_modal_table(self, ax=ax)


def _rigid_tolerance(ev: np.ndarray) -> float:
    return 1e-7 * np.max(np.abs(ev))


def modal_table(params: Params, speed: float) -> ModalTable:
    """Modes of the coupled model linearised about ``q3' = 0`` at the mean mesh stiffness.

    The 16 eigenvalues of the first-order form give one mode per complex pair and one
    rigid-body mode at 0 Hz (the drivetrain turns freely: eigenvalue 0, with a real
    companion from the torsional bearing damping). Any further real pair is an
    overdamped mode at 0 Hz with damping ratio ``-(l1 + l2) / (2 sqrt(l1 l2))``.

    Parameters
    ----------
    params : Params
    speed : float
        Disc speed Omega (rad/s > 0).

    Returns
    -------
    ModalTable
        Modes sorted by frequency.

    Examples
    --------
    >>> import brakectl
    >>> t = brakectl.modal_table(brakectl.preset("paper"), 4.0)
    >>> len(t.frequency_hz)
    8
    """
    speed = check_speed_limits(speed)
    k = mesh_stiffness(params, speed).k_mean
    cm = coupled_matrices(params)
    A = cm.state_matrix(speed, k)
    ev, vec = np.linalg.eig(A)
    tol = _rigid_tolerance(ev)
    mass = np.diag(cm.M)

    rows = []  # (eigenvalue, frequency, damping, shape)
    real = [i for i in range(ev.size) if abs(ev[i].imag) <= tol]
    upper = [i for i in range(ev.size) if ev[i].imag > tol]
    for i in upper:
        lam = ev[i]
        rows.append((lam, lam.imag / (2 * np.pi), -lam.real / abs(lam), vec[:8, i]))
    real.sort(key=lambda i: abs(ev[i]))
    for a, b in zip(real[0::2], real[1::2], strict=False):
        la, lb = ev[a].real, ev[b].real
        if abs(la) <= tol:  # rigid-body mode
            zeta = math.nan
            lam = 0.0
        else:
            zeta = -(la + lb) / (2 * math.sqrt(la * lb)) if la * lb > 0 else math.nan
            lam = la
        rows.append((complex(lam), 0.0, zeta, vec[:8, a]))
    rows.sort(key=lambda r: r[1])

    share = np.array([mass * np.abs(r[3]) ** 2 for r in rows])
    share /= share.sum(axis=1, keepdims=True)
    return ModalTable(
        speed=speed,
        k=k,
        eigenvalues=np.array([r[0] for r in rows]),
        frequency_hz=np.array([r[1] for r in rows]),
        damping_ratio=np.array([r[2] for r in rows]),
        dominant_dof=tuple(DOFS[int(np.argmax(s))] for s in share),
        energy_share=share,
        model=params,
    )
