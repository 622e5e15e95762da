"""Sensitivities of the crossing speeds to every numeric parameter, by implicit differentiation.

At a crossing the equations ``F(x, theta) = 0`` hold with ``x = (s, omega, Re v, Im v)``
(:mod:`brakectl.design.equations`). Where ``dF/dx`` is regular the crossing moves smoothly
with the parameters and

    dx / dtheta = -(dF/dx)^-1 dF/dtheta,

whose first two rows are ``d speed / d theta`` and ``d omega / d theta``. Both Jacobians
are exact (CasADi algorithmic differentiation); nothing is differenced. The elasticity
``(theta / speed) d speed / d theta`` is the percentage change of the crossing speed per
percent change of the parameter.

Examples
--------
>>> import brakectl
>>> sens = brakectl.sensitivity(brakectl.preset("paper"))
>>> round(sens[0].elasticity["mu"], 3)
0.185
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from brakectl.design.space import design_space
from brakectl.models.contract import as_family
from brakectl.models.family import SpeedFamily
from brakectl.models.params import Params
from brakectl.results import count, write_csv
from brakectl.stability.range import DEFAULT_RANGE

_FOLD_COND = 1e13
"""Condition number of ``dF/dx`` beyond which the crossing is taken to sit on a fold."""


@dataclass(frozen=True)
class CrossingSensitivity:
    """Derivatives of one crossing with respect to every numeric parameter.

    Attributes
    ----------
    speed : float
        Crossing speed (rad/s).
    direction : str
        ``destabilising`` or ``stabilising``.
    frequency_hz : float
        Frequency of the crossing mode (Hz).
    gradient : dict
        ``d speed / d p`` (rad/s per unit of ``p``) for every parameter ``p``.
    frequency_gradient : dict
        ``d frequency_hz / d p`` (Hz per unit of ``p``).
    elasticity : dict
        ``(p / speed) d speed / d p`` (dimensionless).
    """

    speed: float
    direction: str
    frequency_hz: float
    gradient: dict
    frequency_gradient: dict
    elasticity: dict

    def __repr__(self) -> str:
        top = max(self.elasticity, key=lambda k: abs(self.elasticity[k]))
        return (f"CrossingSensitivity(speed={self.speed:.6g}, {self.direction}, "
                f"largest elasticity {top}={self.elasticity[top]:.3g})")

    def ranked(self) -> list[str]:
        """Parameter names by decreasing ``|elasticity|``."""
        return sorted(self.elasticity, key=lambda k: -abs(self.elasticity[k]))

    def to_dict(self) -> dict:
        return {"speed": self.speed, "direction": self.direction,
                "frequency_hz": self.frequency_hz, "gradient": dict(self.gradient),
                "frequency_gradient": dict(self.frequency_gradient),
                "elasticity": dict(self.elasticity)}


@dataclass(frozen=True, eq=False)
class Sensitivity:
    """Sensitivities of every crossing in ``speed_range`` (a sequence of them).

    Attributes
    ----------
    crossings : tuple of CrossingSensitivity
        In increasing speed.
    speed_range : (float, float)
    names : tuple of str
        The parameters differentiated against.
    values : dict
        Their values in ``model``.
    model : Params or SpeedFamily
        What was analysed.
    """

    crossings: tuple[CrossingSensitivity, ...]
    speed_range: tuple[float, float]
    names: tuple[str, ...]
    values: dict
    model: Params | SpeedFamily

    CSV_HEADER = ("crossing_speed_rad_s", "direction", "parameter", "value", "d_speed_d_p",
                  "elasticity", "d_frequency_hz_d_p")
    """Columns of :meth:`to_csv`; ``value`` is in the unit of the row's parameter, the two
    derivatives in rad/s and Hz per that unit (docs/results.md)."""

    def __len__(self) -> int:
        return len(self.crossings)

    def __getitem__(self, i):
        return self.crossings[i]

    def __iter__(self):
        return iter(self.crossings)

    def __repr__(self) -> str:
        lo, hi = self.speed_range
        return (f"Sensitivity({count(len(self), 'crossing')} in {lo:g}..{hi:g} rad/s, "
                f"{count(len(self.names), 'parameter')})")

    def to_dict(self) -> dict:
        """``{"crossings": [{"speed", "gradient", "elasticity", ...}], ...}`` (JSON-ready)."""
        return {"crossings": [c.to_dict() for c in self.crossings],
                "speed_range": [float(x) for x in self.speed_range],
                "values": dict(self.values)}

    def rows(self) -> list[list]:
        return [[c.speed, c.direction, k, self.values[k], c.gradient[k], c.elasticity[k],
                 c.frequency_gradient[k]] for c in self.crossings for k in self.names]

    def to_csv(self, path: str | Path) -> None:
        """One row per crossing and parameter (:attr:`CSV_HEADER`)."""
        write_csv(path, self.CSV_HEADER, self.rows())

    def plot(self, ax=None, crossing: int = 0, **kwargs):
        """Tornado chart of the elasticities of one crossing (default: the lowest)."""
        from brakectl.plot.design import plot_sensitivity

        return plot_sensitivity(self, ax=ax, crossing=crossing, **kwargs)


def crossing_derivatives(space, speed: float, omega: float, v: np.ndarray,
                         family: SpeedFamily) -> tuple[np.ndarray, np.ndarray]:
    """``(d speed / d theta, d omega / d theta)`` of one crossing (exact Jacobians).

    Raises
    ------
    ValueError
        If the crossing sits on a fold (``dF/dx`` singular: the derivative is unbounded).
    """
    from brakectl.design.equations import jacobians
    from brakectl.stability.engines.crossing import residual_scale

    v = v / np.linalg.norm(v)
    x = np.concatenate([[speed, omega], v.real, v.imag])
    c = np.concatenate([v.real, v.imag])
    scale = float(residual_scale(family, speed, omega))
    _, Fx, Ft = jacobians(space)(x, space.values, space.data, c, scale)
    Fx, Ft = np.asarray(Fx), np.asarray(Ft)
    if np.linalg.cond(Fx) > _FOLD_COND:
        raise ValueError(f"the crossing at {speed:.10g} rad/s sits on a fold (two crossings "
                         "merge there): its speed is not differentiable")
    dx = -np.linalg.solve(Fx, Ft)
    return dx[0], dx[1]


def sensitivity(model: Params | SpeedFamily, speed_range=DEFAULT_RANGE) -> Sensitivity:
    """Derivatives of every crossing speed and frequency with respect to every parameter.

    Parameters
    ----------
    model : Params or SpeedFamily
        The paper's brake (its 12 brake fields are differentiated against; the gear, load
        and initial tables do not enter the brake's stability) or a speed family with
        named factors (``family.parameters``).
    speed_range : (float, float)
        Crossings in this range (rad/s) are differentiated (:func:`brakectl.critical_speeds`).

    Returns
    -------
    Sensitivity
        One :class:`CrossingSensitivity` per crossing, in increasing speed.

    Raises
    ------
    ValueError
        For a model without parameters, or a crossing on a fold.

    Examples
    --------
    >>> import brakectl
    >>> s = brakectl.sensitivity(brakectl.preset("paper"))
    >>> s[0].ranked()[:2]
    ['I_D1', 'I_D2']
    """
    from brakectl.stability.critical_speed import critical_speeds
    from brakectl.stability.engines.crossing import null_vectors, qep_matrix

    space = design_space(model)
    cs = critical_speeds(model, speed_range)
    out = []
    for c in cs.crossings:
        omega = 2 * math.pi * c.frequency_hz
        v, _ = null_vectors(qep_matrix(as_family(cs.model), 1j * omega, c.speed))
        ds, dw = crossing_derivatives(space, c.speed, omega, v, as_family(cs.model))
        names = space.names
        out.append(CrossingSensitivity(
            speed=c.speed, direction=c.direction, frequency_hz=c.frequency_hz,
            gradient={k: float(g) for k, g in zip(names, ds, strict=True)},
            frequency_gradient={k: float(g) / (2 * math.pi) for k, g in zip(names, dw,
                                                                            strict=True)},
            elasticity={k: float(p * g / c.speed) for k, p, g in zip(names, space.values, ds,
                                                                     strict=True)},
        ))
    values = {k: float(v) for k, v in zip(space.names, space.values, strict=True)}
    return Sensitivity(tuple(out), cs.speed_range, space.names, values, model)
