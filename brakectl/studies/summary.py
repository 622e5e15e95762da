"""Summaries of a study: squeal propensity over speed, and what drives the critical speed.

* :func:`propensity` — at each operating speed the fraction of the certified samples that
  squeal (at least one unstable pole, counted from the certified crossings), with a Wilson
  score interval. Wilson rather than Clopper-Pearson: its coverage is close to the nominal
  95 % for every fraction (Clopper-Pearson is conservative, wider than needed) and, unlike the
  normal approximation, it stays inside [0, 1] and is not degenerate at a fraction of 0 or 1
  (Brown, Cai and DasGupta 2001, Statistical Science 16(2), 101-133). It is the interval of a
  random sample; for a Sobol' or Latin-hypercube design the true error is usually smaller.
* :func:`rank_correlation` — Spearman's rank correlation of the critical speed with each scattered
  parameter (ranks: a sample that is stable throughout the range, critical speed = inf, ranks
  highest, so no sample is dropped), with its p-value.

Samples whose ``status`` is not ``ok`` are left out of both and counted (``n_failed``). Both
read the study :data:`SLICE` samples at a time, so that a study opened from its file (lazily,
as :func:`brakectl.study` returns it) is never loaded whole: the propensity holds one slice,
the rank correlations the certified samples' critical speeds and parameter values (8 bytes
each per sample).

Examples
--------
>>> import brakectl  # doctest: +SKIP
>>> p = brakectl.propensity(brakectl.study("brake.toml", "scatter.toml"))  # doctest: +SKIP
>>> p.fraction[-1], p.lower[-1], p.upper[-1]  # doctest: +SKIP
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from brakectl.results import ResultSequence, write_csv


def wilson_interval(k, n, confidence: float = 0.95) -> tuple[np.ndarray, np.ndarray]:
    """Wilson score interval of ``k`` successes in ``n`` trials (arrays broadcast).

    Examples
    --------
    >>> lo, hi = wilson_interval(0, 10)
    >>> float(lo), round(float(hi), 4)
    (0.0, 0.2775)
    >>> float(wilson_interval(10, 10)[1])
    1.0
    """
    from scipy.special import ndtri

    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")
    k, n = np.asarray(k, dtype=float), np.asarray(n, dtype=float)
    z = float(ndtri(0.5 + confidence / 2))
    with np.errstate(invalid="ignore", divide="ignore"):
        p = k / n
        centre = (p + z * z / (2 * n)) / (1 + z * z / n)
        half = z / (1 + z * z / n) * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    # at k = 0 (k = n) the lower (upper) end is exactly 0 (1); rounding gave 0.9999999999999999
    lo = np.where(k == 0, 0.0, np.clip(centre - half, 0, 1))
    hi = np.where(k == n, 1.0, np.clip(centre + half, 0, 1))
    return lo, hi


SLICE = 1 << 14
"""Samples read at a time by the summaries."""


def _ok(ds) -> np.ndarray:
    return np.asarray(ds["status"].values == "ok")


def _slices(ds):
    """The study in slices of :data:`SLICE` samples (views or lazy reads of its file)."""
    n = ds.sizes["sample"]
    for start in range(0, n, SLICE):
        yield ds.isel(sample=slice(start, min(start + SLICE, n)))


@dataclass(frozen=True, eq=False)
class Propensity:
    """Fraction of the samples that squeal at each operating speed, with its interval.

    Attributes
    ----------
    speeds : ndarray
        Operating speeds (rad/s).
    fraction, lower, upper : ndarray
        Squeal propensity and its Wilson interval at ``confidence``.
    squealing : ndarray of int
        Number of certified samples with an unstable pole at each speed.
    n_ok, n_failed : int
        Certified samples, and samples left out (status not ok).
    confidence : float
    model : xarray.Dataset or None
        The study that was summarised (its base model and scatter in its ``attrs``);
        ``None`` for a propensity built by hand.
    """

    speeds: np.ndarray
    fraction: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    squealing: np.ndarray
    n_ok: int
    n_failed: int
    confidence: float
    model: object = None

    def __repr__(self) -> str:
        return (f"Propensity({len(self.speeds)} speeds {self.speeds[0]:g}..{self.speeds[-1]:g} "
                f"rad/s, {self.n_ok} samples, max {self.fraction.max():.3g} at "
                f"{self.speeds[self.peak]:g} rad/s)")

    @property
    def peak(self) -> int:
        """Index of the speed of the largest propensity (the lowest such speed)."""
        return int(np.argmax(self.fraction))

    @property
    def peak_speeds(self) -> np.ndarray:
        """Every operating speed at which the propensity is largest (rad/s)."""
        return self.speeds[self.fraction == self.fraction[self.peak]]

    def __len__(self) -> int:
        return len(self.speeds)

    def describe_peak(self) -> str:
        """One line: the largest propensity, where, and its interval.

        Examples
        --------
        >>> import numpy as np
        >>> f = np.array([0.1, 0.63, 0.4])
        >>> Propensity(np.array([1.0, 7.0, 9.0]), f, f - 0.05, f + 0.05, (100 * f).astype(int),
        ...            100, 0, 0.95).describe_peak()
        'peak squeal propensity: 63.0 % at 7 rad/s (58.0..68.0 %, 95 % Wilson)'
        """
        i, at = self.peak, self.peak_speeds
        where = (f"at {at[0]:g} rad/s" if len(at) == 1
                 else f"at {len(at)} speeds, {at[0]:g}..{at[-1]:g} rad/s")
        return (f"peak squeal propensity: {100 * self.fraction[i]:.1f} % {where} "
                f"({100 * self.lower[i]:.1f}..{100 * self.upper[i]:.1f} %, "
                f"{100 * self.confidence:g} % Wilson)")

    def to_dict(self) -> dict:
        return {"confidence": self.confidence, "n_ok": self.n_ok, "n_failed": self.n_failed,
                "speeds": self.speeds.tolist(), "fraction": self.fraction.tolist(),
                "lower": self.lower.tolist(), "upper": self.upper.tolist(),
                "peak": {"fraction": float(self.fraction[self.peak]),
                         "lower": float(self.lower[self.peak]),
                         "upper": float(self.upper[self.peak]),
                         "speed": float(self.speeds[self.peak]),
                         "speeds": self.peak_speeds.tolist()}}

    def to_csv(self, path: str | Path) -> None:
        """One row per speed: ``speed_rad_s, propensity, lower, upper, squealing, n_ok``."""
        write_csv(path, ["speed_rad_s", "propensity", "lower", "upper", "squealing", "n_ok"],
                  ([*row, self.n_ok] for row in zip(self.speeds, self.fraction, self.lower,
                                                    self.upper, self.squealing, strict=True)))

    def plot(self, ax=None, **kwargs):
        """Propensity over speed with its confidence band."""
        from brakectl.plot.studies import plot_propensity

        return plot_propensity(self, ax=ax, **kwargs)


def propensity(ds, confidence: float = 0.95) -> Propensity:
    """Squeal propensity of a study at each of its operating speeds.

    Parameters
    ----------
    ds : xarray.Dataset
        A study (:func:`brakectl.study`).
    confidence : float
        Level of the Wilson interval.

    Returns
    -------
    Propensity
    """
    k = np.zeros(ds.sizes["speed"], dtype=np.int64)
    n = failed = 0
    for part in _slices(ds):
        ok = _ok(part)
        k += (np.asarray(part["unstable_poles"].values)[ok] > 0).sum(axis=0)
        n += int(ok.sum())
        failed += int((~ok).sum())
    if not n:
        raise ValueError("no sample of the study is certified (every status is not ok)")
    lo, hi = wilson_interval(k, n, confidence)
    return Propensity(np.asarray(ds["speed"].values, dtype=float), k / n, lo, hi, k, n,
                      failed, confidence, model=ds)


@dataclass(frozen=True, eq=False)
class RankCorrelation(ResultSequence):
    """Spearman rank correlation of the critical speed with each scattered parameter.

    A sequence of ``(name, rho, p_value)``, strongest first.

    Attributes
    ----------
    names : tuple of str
        Parameters, strongest (largest ``|rho|``) first.
    rho, p_value : ndarray
        Rank correlation and its two-sided p-value, in the order of ``names``.
    values : dict of ndarray
        The certified samples' parameter values, by name.
    critical_speed : ndarray
        Their critical speeds (rad/s; inf: stable throughout the range).
    units : dict of str
    model : xarray.Dataset or None
        The study that was summarised (``None`` when built by hand).
    """

    names: tuple[str, ...]
    rho: np.ndarray
    p_value: np.ndarray
    values: dict
    critical_speed: np.ndarray
    units: dict
    model: object = None

    def __repr__(self) -> str:
        top = ", ".join(f"{n} {r:+.2f}" for n, r in zip(self.names, self.rho, strict=True))
        return f"RankCorrelation(Spearman rho of the critical speed: {top})"

    def _items(self) -> tuple:
        return tuple(zip(self.names, self.rho.tolist(), self.p_value.tolist(), strict=True))

    @property
    def strongest(self) -> str:
        return self.names[0]

    def to_dict(self) -> dict:
        return {"spearman": [{"name": n, "rho": float(r), "p_value": float(p)}
                             for n, r, p in zip(self.names, self.rho, self.p_value,
                                                strict=True)]}

    def to_csv(self, path: str | Path) -> None:
        """One row per parameter, strongest first: ``parameter, spearman_rho, p_value``."""
        write_csv(path, ["parameter", "spearman_rho", "p_value"],
                  zip(self.names, self.rho, self.p_value, strict=True))

    def plot(self, ax=None, **kwargs):
        """Tornado chart of the rank correlations."""
        from brakectl.plot.studies import plot_tornado

        return plot_tornado(self, ax=ax, **kwargs)

    def plot_scatter(self, name: str | None = None, ax=None, **kwargs):
        """Critical speed against parameter ``name`` (default: the strongest)."""
        from brakectl.plot.studies import plot_critical_speed_scatter

        return plot_critical_speed_scatter(self, name or self.strongest, ax=ax, **kwargs)


def rank_correlation(ds) -> RankCorrelation:
    """Rank correlation (Spearman) of the critical speed with each scattered parameter.

    Parameters
    ----------
    ds : xarray.Dataset
        A study (:func:`brakectl.study`).

    Returns
    -------
    RankCorrelation
    """
    from scipy.stats import spearmanr

    names = [n for n in str(ds.attrs.get("parameters", "")).split() if n in ds]
    if not names:
        raise ValueError("the dataset names no scattered parameter (attrs 'parameters')")
    columns: dict[str, list] = {n: [] for n in ("critical_speed", *names)}
    for part in _slices(ds):
        ok = _ok(part)
        for n, column in columns.items():
            column.append(np.asarray(part[n].values)[ok])
    cs = np.concatenate(columns.pop("critical_speed"))
    if len(cs) < 3:
        raise ValueError(f"rank correlations need at least 3 certified samples, got {len(cs)}")
    values = {n: np.concatenate(columns[n]) for n in names}
    rho, p = [], []
    for n in names:
        if np.ptp(values[n]) == 0 or len(np.unique(cs)) == 1:  # no ranking: no correlation
            rho.append(0.0)
            p.append(1.0)
            continue
        r = spearmanr(values[n], cs)
        rho.append(float(r.statistic) if math.isfinite(r.statistic) else 0.0)
        p.append(float(r.pvalue) if math.isfinite(r.pvalue) else 1.0)
    order = np.argsort(-np.abs(rho), kind="stable")
    return RankCorrelation(tuple(names[i] for i in order), np.asarray(rho)[order],
                       np.asarray(p)[order], values, cs,
                       {n: str(ds[n].attrs.get("units", "")) for n in names}, model=ds)
