"""Stability map: growth rate of the least stable mode over a speed x parameter grid.

For every value of the second parameter the model's :class:`~brakectl.SpeedFamily` is
built once (``model.with_value(name, value)``: a field of the paper's brake or a named
factor of a model file); the state matrices of all (value, speed) pairs are stacked and go
through batched ``np.linalg.eigvals`` calls (a 200 x 400 grid of the 2-DOF brake is 80 000
4 x 4 eigenvalue problems in one call; a large model goes in chunks of ~64 MB).

Examples
--------
>>> import numpy as np, brakectl
>>> sm = brakectl.stability_map(brakectl.preset("paper"), "mu", np.linspace(0.1, 0.5, 20),
...                             np.geomspace(1, 30, 50))
>>> sm.growth_rate.shape            # (values, speeds)
(20, 50)
>>> bool(sm.growth_rate[-1, -1] > 0)  # mu = 0.5 at 30 rad/s squeals
True
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from brakectl.models.brake import check_brake_parameter
from brakectl.models.contract import as_family, parameter_unit
from brakectl.models.family import CHUNK_BYTES, SpeedFamily, batched_eigvals, check_speed_limits
from brakectl.models.params import Params
from brakectl.models.state_family import StateFamily
from brakectl.progress import progress as progress_bar
from brakectl.results import column, describe_model, write_csv


def _grid_axis(values, what: str) -> np.ndarray:
    try:
        v = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be numbers, got {values!r}") from None
    if v.ndim != 1 or v.size < 2:
        raise ValueError(f"{what} must be a 1-D list of at least 2 numbers, got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{what} must be finite")
    if np.any(np.diff(v) <= 0):
        raise ValueError(f"{what} must be strictly increasing")
    return v


@dataclass(frozen=True, eq=False, repr=False)
class StabilityMap:
    """Least stable mode of a model over a grid of disc speeds and parameter values.

    Attributes
    ----------
    speeds : ndarray, shape (n_speeds,)
        Disc speeds (rad/s), increasing.
    name : str
        The varied parameter (a numeric field of :class:`~brakectl.Params` or a named
        factor of a :class:`~brakectl.SpeedFamily`).
    values : ndarray, shape (n_values,)
        Its values (SI unit of the field), increasing.
    growth_rate : ndarray, shape (n_values, n_speeds)
        Largest real part of the poles (1/s); > 0 means squeal.
    frequency_hz : ndarray, shape (n_values, n_speeds)
        Frequency ``|Im lambda| / 2 pi`` (Hz) of the pole with that real part.
    model : Params, SpeedFamily or StateFamily
        The model with every other parameter's value.
    """

    speeds: np.ndarray
    name: str
    values: np.ndarray
    growth_rate: np.ndarray
    frequency_hz: np.ndarray
    model: Params | SpeedFamily | StateFamily

    def __repr__(self) -> str:
        unstable = float(np.mean(self.growth_rate > 0))
        return (f"StabilityMap({self.name} = {self.values[0]:.4g}..{self.values[-1]:.4g} "
                f"({self.values.size} values) x speed {self.speeds[0]:.4g}.."
                f"{self.speeds[-1]:.4g} rad/s ({self.speeds.size}), {unstable:.0%} of the "
                f"grid unstable, model={describe_model(self.model)})")

    @property
    def unit(self) -> str:
        """SI unit of the varied parameter (``"-"`` for a named factor)."""
        return parameter_unit(self.model, self.name)

    def to_dict(self) -> dict:
        """JSON-ready: ``{"name", "unit", "values", "speeds", "growth_rate",
        "frequency_hz"}``; the two grids as lists of rows, one row per value."""
        return {"name": self.name, "unit": self.unit, "values": self.values.tolist(),
                "speeds": self.speeds.tolist(), "growth_rate": self.growth_rate.tolist(),
                "frequency_hz": self.frequency_hz.tolist()}

    def zero_crossings(self) -> list[np.ndarray]:
        """Speeds where the growth rate changes sign, per value (linear interpolation).

        Returns
        -------
        list of ndarray
            One array per entry of ``values``: the speeds (rad/s) at which the map's
            growth rate crosses zero between two grid speeds. This is the zero contour
            read along each row of the grid.
        """
        out = []
        s = self.speeds
        for g in self.growth_rate:
            i = np.nonzero(np.sign(g[:-1]) != np.sign(g[1:]))[0]
            t = g[i] / (g[i] - g[i + 1])
            out.append(s[i] + t * (s[i + 1] - s[i]))
        return out

    def plot(self, ax=None, boundary=None, **kwargs):
        """Filled map of the growth rate; see
        :func:`brakectl.plot.boundaries.plot_stability_map`."""
        from brakectl.plot.boundaries import plot_stability_map

        return plot_stability_map(self, ax=ax, boundary=boundary, **kwargs)

    def to_csv(self, path: str | Path) -> None:
        """One row per grid point, values outer: ``<name>_<unit>`` (``mu``, ``k_n_m``),
        ``speed_rad_s, growth_rate_1_s, frequency_hz``."""
        write_csv(path, [column(self.name, self.unit), "speed_rad_s", "growth_rate_1_s",
                         "frequency_hz"],
                  ([v, s, g, f] for v, g_row, f_row in zip(self.values, self.growth_rate,
                                                           self.frequency_hz, strict=True)
                   for s, g, f in zip(self.speeds, g_row, f_row, strict=True)))


def stability_map(model: Params | SpeedFamily | StateFamily, name: str, values, speeds, *,
                  progress: bool | None = None) -> StabilityMap:
    """Growth rate and frequency of the least stable mode on a ``name`` x speed grid.

    Parameters
    ----------
    model : Params, SpeedFamily or StateFamily
        Values of every parameter but ``name``: the paper's brake, any speed family, or a
        first-order family such as a closed loop (:func:`brakectl.closed_loop`).
    name : str
        A numeric parameter of the brake (``"mu"``, ``"k"``, ``"d"``, ``"alpha"``, ...) or
        a named factor of the family (``"friction"``; a closed loop's ``"gain"``).
    values : array_like
        Its values (SI units, strictly increasing, at least 2); each is validated like
        a parameter-file entry.
    speeds : array_like
        Disc speeds (rad/s, all > 0, strictly increasing, at least 2).
    progress : bool, optional
        Show a progress bar; default: only when stderr is a terminal.

    Returns
    -------
    StabilityMap

    Raises
    ------
    ValueError
        For a speed <= 0, an unknown parameter name or a value out of its range.

    Examples
    --------
    >>> import numpy as np, brakectl
    >>> sm = brakectl.stability_map(brakectl.preset("paper"), "mu", [0.2, 0.3], [5.0, 8.0])
    >>> (sm.growth_rate[1] > 0).tolist()   # mu = 0.3: stable at 5, squeal at 8 rad/s
    [False, True]
    """
    if not isinstance(name, str):
        raise ValueError(f"stability_map(model, name, values, speeds): name must be a "
                         f"parameter name, got {type(name).__name__}")
    s = _grid_axis(check_speed_limits(speeds), "speeds")
    if isinstance(model, Params):
        check_brake_parameter(model, name)  # unknown, or cannot change the brake: ValueError
    else:
        model.value(name)  # unknown name -> ValueError naming the known ones
    v = _grid_axis(values, f"values of {name}")
    variants = [as_family(model.with_value(name, float(x))).dense() for x in v]  # validated
    first = variants[0]  # a first-order family's states; else positions and velocities
    n2 = first.n if isinstance(first, StateFamily) else 2 * first.n
    rows = max(1, CHUNK_BYTES // (8 * n2 * n2 * s.size))  # values per batched call
    least = np.empty((v.size, s.size), dtype=complex)
    bar = progress_bar(range(0, v.size, rows), desc=f"stability map ({name})", unit="chunk",
                       show=progress)
    for start in bar:
        chunk = variants[start : start + rows]
        A = np.stack([fam.state_matrix(s) for fam in chunk])
        poles = batched_eigvals(A)  # (rows, n_speeds, 2n)
        j = np.argmax(poles.real, axis=-1)[..., None]
        least[start : start + len(chunk)] = np.take_along_axis(poles, j, axis=-1)[..., 0]
    return StabilityMap(
        speeds=s,
        name=name,
        values=v,
        growth_rate=least.real,
        frequency_hz=np.abs(least.imag) / (2 * np.pi),
        model=model,
    )
