"""Stability map: growth rate of the least stable mode over a speed x parameter grid.

For every value of the second parameter the brake's :class:`~brakectl.SpeedFamily` is
built once; the state matrices of all (value, speed) pairs are stacked and go through
one batched ``np.linalg.eigvals`` call (a 200 x 400 grid is 80 000 4 x 4 eigenvalue
problems in one call).

Examples
--------
>>> import numpy as np, brakectl
>>> sm = brakectl.stability_map(brakectl.preset("paper"), np.geomspace(1, 30, 50),
...                             "mu", np.linspace(0.1, 0.5, 20))
>>> sm.growth_rate.shape            # (values, speeds)
(20, 50)
>>> bool(sm.growth_rate[-1, -1] > 0)  # mu = 0.5 at 30 rad/s squeals
True
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from brakectl.models.brake import brake_family
from brakectl.models.family import check_speed
from brakectl.models.params import Params, field_info
from brakectl.models.state_family import StateFamily
from brakectl.progress import progress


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


@dataclass(frozen=True, eq=False)
class StabilityMap:
    """Least stable mode of the brake over a grid of disc speeds and parameter values.

    Attributes
    ----------
    speeds : ndarray, shape (n_speeds,)
        Disc speeds (rad/s), increasing.
    name : str
        The varied parameter (a numeric field of :class:`~brakectl.Params`).
    values : ndarray, shape (n_values,)
        Its values (SI unit of the field), increasing.
    growth_rate : ndarray, shape (n_values, n_speeds)
        Largest real part of the poles (1/s); > 0 means squeal.
    frequency_hz : ndarray, shape (n_values, n_speeds)
        Frequency ``|Im lambda| / 2 pi`` (Hz) of the pole with that real part.
    params : Params
        The parameters of every other field.
    """

    speeds: np.ndarray
    name: str
    values: np.ndarray
    growth_rate: np.ndarray
    frequency_hz: np.ndarray
    params: Params

    @property
    def unit(self) -> str:
        """SI unit of the varied parameter."""
        if isinstance(self.params, StateFamily):
            return self.params.unit(self.name)
        return field_info(self.params, self.name)["unit"]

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
        """Filled map of the growth rate; see :func:`brakectl.plot.plot_stability_map`."""
        from brakectl.plot.boundaries import plot_stability_map

        return plot_stability_map(self, ax=ax, boundary=boundary, **kwargs)

    def to_csv(self, path: str | Path) -> None:
        """One row per grid point: ``<name>, speed_rad_s, growth_rate_1_s, frequency_hz``."""
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow([self.name, "speed_rad_s", "growth_rate_1_s", "frequency_hz"])
            for v, g_row, f_row in zip(self.values, self.growth_rate, self.frequency_hz,
                                       strict=True):
                for s, g, f in zip(self.speeds, g_row, f_row, strict=True):
                    w.writerow([repr(float(v)), repr(float(s)), repr(float(g)), repr(float(f))])


def stability_map(params: Params, speeds, name: str, values) -> StabilityMap:
    """Growth rate and frequency of the least stable mode on a speed x ``name`` grid.

    Parameters
    ----------
    params : Params
        Values of every parameter but ``name``.
    speeds : array_like
        Disc speeds (rad/s, all > 0, strictly increasing, at least 2).
    name : str
        A numeric parameter (``"mu"``, ``"k"``, ``"d"``, ``"alpha"``, ...).
    values : array_like
        Its values (SI units, strictly increasing, at least 2); each is validated like
        a parameter-file entry.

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
    >>> sm = brakectl.stability_map(brakectl.preset("paper"), [5.0, 8.0], "mu", [0.2, 0.3])
    >>> (sm.growth_rate[1] > 0).tolist()   # mu = 0.3: stable at 5, squeal at 8 rad/s
    [False, True]
    """
    s = _grid_axis(check_speed(speeds), "speeds")
    first_order = isinstance(params, StateFamily)  # e.g. a closed loop
    if first_order:
        params.value(name)
    else:
        params.table_of(name)  # unknown name -> ValueError naming the known ones
    v = _grid_axis(values, f"values of {name}")
    size = params.n if first_order else 4
    A = np.empty((v.size, s.size, size, size))
    for i, value in enumerate(progress(v, desc=f"stability map ({name})", unit="value")):
        member = params.with_value(name, float(value))
        A[i] = (member if first_order else brake_family(member)).state_matrix(s)
    poles = np.linalg.eigvals(A)  # (n_values, n_speeds, size), one batched call
    j = np.argmax(poles.real, axis=-1)[..., None]
    least = np.take_along_axis(poles, j, axis=-1)[..., 0]
    return StabilityMap(
        speeds=s,
        name=name,
        values=v,
        growth_rate=least.real,
        frequency_hz=np.abs(least.imag) / (2 * np.pi),
        params=params,
    )
