"""Modes of any model at one disc speed: frequency, damping ratio, growth rate, DOFs.

The eigenvalues ``lambda`` of the state matrix ``A(speed)`` of the model's speed family
give one mode per complex pair (listed with ``Im lambda > 0``) and one per real
eigenvalue (an overdamped or divergent motion, 0 Hz); a model with complex matrices
(hysteretic damping), whose poles come in no pairs, has one mode per pole (a negative
frequency for ``Im lambda < 0``, e.g. a backward whirl). The mode shape is the displacement
part ``phi`` of the eigenvector; the DOFs that take part are those holding the largest
share ``M_ii |phi_i|^2 / sum_j M_jj |phi_j|^2`` (kinetic energy with the diagonal of the
mass matrix; for a finite-element-reduced model, whose coordinates need not be
physical, read it as the share of each coordinate in the mode).

(The coupled brake-gear model of the paper's section 5 has its own
:func:`brakectl.modal_table`.)

Examples
--------
>>> import brakectl
>>> m = brakectl.modes(brakectl.preset("paper"), speed=8.0)
>>> len(m), [round(x.frequency_hz) for x in m.unstable]    # squeal at 8 rad/s
(2, [1743])
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from brakectl.models.contract import as_family
from brakectl.models.family import SpeedFamily, check_speed_limits
from brakectl.models.params import Params
from brakectl.results import ResultSequence, describe_model, write_csv

_SHARE = 0.05
"""A DOF takes part in a mode when it holds at least this share of it."""


@dataclass(frozen=True)
class ModeAtSpeed:
    """One mode at one speed.

    Attributes
    ----------
    eigenvalue : complex
        ``lambda`` (1/s), with ``Im >= 0`` (any sign for a model with complex matrices).
    frequency_hz : float
        ``Im lambda / 2 pi`` (Hz); 0 for a real eigenvalue.
    damping_ratio : float
        ``-Re lambda / |lambda|``; negative for a growing (squeal) mode; NaN at
        ``lambda = 0``.
    growth_rate : float
        ``Re lambda`` (1/s); > 0 means the mode grows.
    shape : ndarray, complex (n,)
        Displacement part of the eigenvector, unit length, largest entry real.
    share : ndarray (n,)
        Share of each DOF in the mode (sums to 1).
    dofs : tuple of str
        Names of the DOFs of the model.
    """

    eigenvalue: complex
    frequency_hz: float
    damping_ratio: float
    growth_rate: float
    shape: np.ndarray = field(repr=False, compare=False)
    share: np.ndarray = field(repr=False, compare=False)
    dofs: tuple[str, ...] = field(repr=False, compare=False)

    @property
    def dominant_dof(self) -> str:
        """The DOF with the largest share."""
        return self.dofs[int(np.argmax(self.share))]

    @property
    def participating(self) -> tuple[tuple[str, float], ...]:
        """``(dof, share)`` of every DOF with at least 5 % of the mode, largest first."""
        order = np.argsort(-self.share, kind="stable")
        return tuple((self.dofs[i], float(self.share[i])) for i in order
                     if self.share[i] >= _SHARE)

    def to_dict(self) -> dict:
        z = self.damping_ratio
        return {"frequency_hz": self.frequency_hz,
                "damping_ratio": None if math.isnan(z) else z,
                "growth_rate": self.growth_rate, "dominant_dof": self.dominant_dof,
                "dofs": [{"dof": d, "share": s} for d, s in self.participating]}


@dataclass(frozen=True, eq=False, repr=False)
class Modes(ResultSequence):
    """The modes of a model at one speed, by increasing frequency; a sequence of
    :class:`ModeAtSpeed`.

    Attributes
    ----------
    speed : float
        Disc speed (rad/s).
    modes : tuple of ModeAtSpeed
    model : Params or SpeedFamily
        The model analysed.
    """

    speed: float
    modes: tuple[ModeAtSpeed, ...]
    model: Params | SpeedFamily = field(repr=False)

    def _items(self) -> tuple:
        return self.modes

    def __repr__(self) -> str:
        return (f"Modes({len(self)} modes at speed {self.speed:g} rad/s, "
                f"{len(self.unstable)} unstable, model={describe_model(self.model)})")

    @property
    def frequency_hz(self) -> np.ndarray:
        return np.array([m.frequency_hz for m in self.modes])

    @property
    def damping_ratio(self) -> np.ndarray:
        return np.array([m.damping_ratio for m in self.modes])

    @property
    def growth_rate(self) -> np.ndarray:
        return np.array([m.growth_rate for m in self.modes])

    @property
    def unstable(self) -> tuple[ModeAtSpeed, ...]:
        """The growing modes (growth rate > 0), least stable first."""
        return tuple(sorted((m for m in self.modes if m.growth_rate > 0),
                            key=lambda m: -m.growth_rate))

    def least_stable(self, count: int = 10) -> tuple[ModeAtSpeed, ...]:
        """The ``count`` modes with the largest growth rate, largest first."""
        return tuple(sorted(self.modes, key=lambda m: -m.growth_rate)[:count])

    def to_dict(self) -> dict:
        """``{"speed", "modes": [{"frequency_hz", "damping_ratio", "growth_rate",
        "dominant_dof", "dofs": [{"dof", "share"}]}]}`` (JSON-ready)."""
        return {"speed": self.speed, "modes": [m.to_dict() for m in self.modes]}

    def to_csv(self, path: str | Path) -> None:
        """One row per mode: frequency, damping ratio, growth rate, DOFs taking part
        (``dof:share``), then the mode shape: ``shape_<dof>_re``, ``shape_<dof>_im`` for each
        DOF (the displacement part of the eigenvector, unit length, largest entry real)."""
        dofs = self.modes[0].dofs if self.modes else ()
        write_csv(path, ["mode", "frequency_hz", "damping_ratio", "growth_rate_1_s",
                         "dominant_dof", "dofs",
                         *(f"shape_{d}_{part}" for d in dofs for part in ("re", "im"))],
                  ([i + 1, m.frequency_hz, m.damping_ratio, m.growth_rate, m.dominant_dof,
                    " ".join(f"{d}:{float(s)!r}" for d, s in m.participating),
                    *(float(x) for z in m.shape for x in (z.real, z.imag))]
                   for i, m in enumerate(self.modes)))

    def plot(self, ax=None, **kwargs):
        """Growth rate against frequency of every mode; see :mod:`brakectl.plot.poles`."""
        from brakectl.plot.poles import plot_modes

        return plot_modes(self, ax=ax, **kwargs)


def modes(model: Params | SpeedFamily, speed: float) -> Modes:
    """The modes of ``model`` at disc speed ``speed``.

    Parameters
    ----------
    model : Params or SpeedFamily
        The paper's brake or any speed family (e.g. :func:`brakectl.load_model`).
    speed : float
        Disc speed (rad/s, > 0).

    Returns
    -------
    Modes
        One :class:`ModeAtSpeed` per complex pair and per real eigenvalue, by frequency.

    Examples
    --------
    >>> import brakectl
    >>> m = brakectl.modes(brakectl.load_model("disk_brake100"), 6.0)
    >>> m.unstable[0].participating[0][0]      # the coordinate taking the largest part
    'q3'

    """
    import scipy.linalg

    s = float(check_speed_limits(speed))
    family = as_family(model).dense()
    n = family.n
    ev, vec = scipy.linalg.eig(family.state_matrix(s))
    scale = max(float(np.abs(ev).max()), 1.0)
    tol = 1e-9 * scale
    mass = np.abs(np.diag(family.M))
    mirror = not getattr(family, "is_complex", False)  # complex matrices: every pole a mode
    out = []
    for i in np.flatnonzero(ev.imag >= -tol) if mirror else range(len(ev)):
        lam = complex(ev[i])
        if mirror and abs(lam.imag) <= tol:
            lam = complex(lam.real, 0.0)
        elif mirror and lam.imag < 0:
            continue
        phi = vec[:n, i]
        share = mass * np.abs(phi) ** 2
        total = share.sum()
        share = share / total if total > 0 else np.full(n, 1.0 / n)
        k = int(np.argmax(np.abs(phi)))
        phi = phi / np.linalg.norm(phi) * (abs(phi[k]) / phi[k] if phi[k] != 0 else 1)
        zeta = -lam.real / abs(lam) if abs(lam) > 0 else math.nan
        out.append(ModeAtSpeed(eigenvalue=lam, frequency_hz=lam.imag / (2 * math.pi),
                        damping_ratio=zeta, growth_rate=lam.real, shape=phi, share=share,
                        dofs=family.dofs))
    out.sort(key=lambda m: (m.frequency_hz, m.growth_rate))
    return Modes(speed=s, modes=tuple(out), model=model)
