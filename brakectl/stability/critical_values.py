"""Critical values of any parameter: every crossing of the imaginary axis as one parameter
varies at a fixed disc speed (the critical friction of a brake, a loop gain, a stiffness).

The model is turned into its family in the swept parameter (:func:`brakectl.models.sweep.sweep`:
engine variable ``s = (value + shift) / scale``) and the certified engines of
:func:`brakectl.critical_speeds` run on it:

* a 2-DOF quadratic model (the paper's brake): the Hurwitz determinant of the pencil
  ``w(t) (lambda^2 M(t) + lambda C(t) + K(t))``, a polynomial in ``t``, counts every crossing
  of a pair ``+-i omega`` exactly (its real roots with a sign change and
  ``omega^2 = a1/a3 > 0``), ``det K(t)`` every divergence; each root is polished on the
  eigenvalues and verified on the model's own matrices (``with_value``): an eigenvalue at
  ``i omega`` there, and its real part changing sign across. For ``alpha`` the variable is
  ``t = tan(alpha/2)``;
* any other model: the certified interval scan of the family in ``s`` (second order for a
  named factor of a model file, :attr:`brakectl.models.sweep.Sweep.exact`; first order for a
  fitted parameter) (:mod:`brakectl.stability.engines.interval_certificate`), as for the
  speed; above
  ``BLOCK_ABOVE_STATES`` states (a modal model of hundreds of DOFs) the certified block scan
  (:mod:`brakectl.stability.engines.block_scan`), whose cost grows with the modes near the
  axis rather than with all of them (either on a dask cluster with ``scheduler=``,
  :mod:`brakectl.stability.engines.distributed`);
* ``name="speed"``: :func:`brakectl.critical_speeds` itself.

In every case the net count of the crossings must turn the unstable poles at the range's
lower end into those at its upper end (eigenvalues of the model's own matrices), and in
the Hurwitz case also give the count between consecutive crossings; else nothing is
returned (:class:`~brakectl.stability.certification.CertificationError`).

Examples
--------
>>> import brakectl
>>> cv = brakectl.critical_values(brakectl.preset("paper"), "mu", (0.0, 1.0), speed=7.0)
>>> [(round(c.value, 4), c.direction) for c in cv]   # friction damping stabilises
[(0.39, 'stabilising')]
>>> cv.critical_value, cv.unstable_poles   # unstable at mu = 0 already
(0.0, (2, 0))
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

import numpy as np

from brakectl.models.params import Params
from brakectl.models.sweep import Sweep, check_name, depends_on_speed, sweep
from brakectl.results import ResultSequence, column, count, describe_model, write_csv
from brakectl.stability.crossing_record import (
    Crossing,
    first_instability,
    speed_independent_summary,
)
from brakectl.stability.engines.cluster import check_scheduler
from brakectl.stability.engines.distributed import Distribution, distributed_run, scan_session
from brakectl.stability.engines.table import Problem, choose


def _fmt(value: float, unit: str) -> str:
    return f"{value:.10g}" + ("" if unit == "-" else f" {unit}")


def _summary(c: Crossing) -> str:
    """``"destabilising at mu = 0.3302 (1741 Hz)"`` (``speed = ...`` for the speed too); a
    complex model's pole says ``one pole at +i omega`` (or ``-i omega``), as
    :attr:`Crossing.what_crosses`."""
    return f"{c.direction} at {c.name} = {_fmt(c.value, c.unit)} ({c.what_crosses})"


@dataclass(frozen=True, eq=False)
class CriticalValues(ResultSequence):
    """Every crossing as ``name`` rises through ``value_range`` (at ``speed``); a sequence.

    Attributes
    ----------
    crossings : tuple of Crossing
        In increasing value (each with ``value``, and ``speed`` the fixed speed).
    name, unit : str
        The swept parameter and its unit.
    value_range : (float, float)
    speed : float or None
        The fixed disc speed (rad/s); ``None`` for a model that does not depend on it (and
        for ``name="speed"``).
    unstable_poles : (int, int)
        Poles with positive real part at the two ends of the range.
    method : {"hurwitz", "scan", "block"}
        The engine (``hurwitz``: the 2-DOF Hurwitz determinant in the swept parameter;
        ``block``: the block scan of a family with more states than
        :data:`~brakectl.stability.engines.block_scan.BLOCK_ABOVE_STATES`; for
        ``name="speed"`` that of :func:`brakectl.critical_speeds`).
    dependence : str
        How the model depends on ``name`` (:class:`brakectl.models.sweep.Sweep`;
        ``"speed"`` for the speed).
    model : Params, SpeedFamily or StateFamily
    note : str or None
        E.g. that a speed was given for a model that does not depend on it.
    cluster : mapping or None
        How the scan ran on a dask cluster (``scheduler=``; as
        :attr:`brakectl.CriticalSpeeds.cluster`), ``None`` when it ran here.
    """

    crossings: tuple[Crossing, ...]
    name: str
    unit: str
    value_range: tuple[float, float]
    speed: float | None
    unstable_poles: tuple[int, int]
    method: str
    dependence: str
    model: object
    note: str | None = None
    sweep: Sweep | None = field(default=None, repr=False)
    cluster: Mapping | None = field(default=None, repr=False)

    def _items(self) -> tuple:
        return self.crossings

    def __repr__(self) -> str:
        return f"CriticalValues({self.summary}, model={describe_model(self.model)})"

    @property
    def critical_value(self) -> float | None:
        """Lowest value at which the model is unstable in the range: the lower end if it is
        unstable there, else the first destabilising crossing (``None``: stable throughout)."""
        return first_instability(self.value_range[0], self.unstable_poles[0], self.crossings)

    @property
    def speed_independent(self) -> bool:
        """True for ``name="speed"`` on a model that does not depend on the speed (its
        poles, and so its stability, are the same at every speed)."""
        return self.name == "speed" and not depends_on_speed(self.model)

    @property
    def lower_end(self) -> str | None:
        """``"unstable at the range's lower end, mu = 0 (2 unstable poles)"``, or ``None``."""
        n = self.unstable_poles[0]
        if not n:
            return None
        return (f"unstable at the range's lower end, {self.name} = "
                f"{_fmt(self.value_range[0], self.unit)} ({count(n, 'unstable pole')})")

    @property
    def summary(self) -> str:
        """One sentence: where the range is swept, then the instability at its lower end,
        then the crossings, or plainly that there is none."""
        lo, hi = self.value_range
        unit = "" if self.unit == "-" else f" {self.unit}"
        at = f" at {self.speed:g} rad/s" if self.speed is not None else ""
        parts = ([self.lower_end] if self.lower_end else []) + [_summary(c) for c in self.crossings]
        if not self.crossings and self.speed_independent:  # as critical_speeds says it
            return speed_independent_summary(self.unstable_poles[0])
        if not self.crossings:
            state = "unstable" if self.unstable_poles[0] else "stable"
            parts.append(f"no crossing in {lo:g}..{hi:g}{unit}: {state} throughout the range")
        text = f"{self.name}{at}: " + "; ".join(parts)
        return text if self.note is None else f"{text} ({self.note})"

    def to_dict(self) -> dict:
        """``{"name", "unit", "speed", "method", "value_range", "critical_value", "unstable_poles",
        "crossings": [{"value", "direction", "frequency_hz", "poles"}], "summary"}`` (JSON-ready;
        a complex model's pole also its signed ``"omega"``; ``"value"`` in the unit ``"unit"``
        whatever is varied, the speed too),
        for ``name="speed"`` also ``"speed_independent"`` (see there)."""
        out = {"name": self.name, "unit": self.unit, "speed": self.speed, "method": self.method,
               "value_range": [float(x) for x in self.value_range],
               "critical_value": self.critical_value,
               "unstable_poles": [int(x) for x in self.unstable_poles],
               "crossings": [_crossing_dict(c) for c in self.crossings],
               "summary": self.summary}
        if self.name == "speed":
            out["speed_independent"] = self.speed_independent
        if self.cluster is not None:
            out["cluster"] = dict(self.cluster)
        return out

    @property
    def csv_header(self) -> tuple[str, ...]:
        """Columns of :meth:`to_csv`: the value with its unit (``k_n_m``, ``friction``),
        ``direction``, ``frequency_hz``, ``growth_slope_1_s_per_<unit>`` (``d Re(lambda) /
        d value``; ``growth_slope_1_s`` for a dimensionless parameter)."""
        per = "1/s" if self.unit == "-" else f"1/s per {self.unit}"
        return (column(self.name, self.unit), "direction", "frequency_hz",
                column("growth_slope", per))

    def to_csv(self, path: str | Path) -> None:
        """One row per crossing under :attr:`csv_header`."""
        write_csv(path, self.csv_header,
                  ([c.value, c.direction, c.frequency_hz, c.growth_slope]
                   for c in self.crossings))

    def growth_rate(self, values) -> np.ndarray:
        """Largest real part of the poles (1/s) at each of ``values`` (the model's own
        matrices, by ``with_value``)."""
        from brakectl.models.contract import as_family

        if self.name == "speed":
            return as_family(self.model).poles(np.asarray(values, float)).real.max(axis=-1)
        S = 1.0 if self.speed is None else self.speed
        return np.array([as_family(self.model.with_value(self.name, float(v))).poles(S)
                         .real.max() for v in np.atleast_1d(values)])

    def plot(self, ax=None, **kwargs):
        """Largest growth rate over the range with the crossings marked."""
        from brakectl.plot.boundaries import plot_critical_values

        return plot_critical_values(self, ax=ax, **kwargs)


def critical_values(model, name: str, value_range, *, speed: float | None = None,
                    scheduler=None, workers: int | None = None) -> CriticalValues:
    """Every crossing of an eigenvalue through the imaginary axis as ``name`` varies.

    Parameters
    ----------
    model : Params, SpeedFamily or StateFamily
        The paper's brake, a model file's family, or a closed loop.
    name : str
        A field of ``Params`` (``"mu"``, ``"k"``, ``"alpha"``, ...), a named factor of a
        model file (``"friction"``), a closed loop's ``gain``, ``actuator_lag`` or model
        parameter, or ``"speed"``.
    value_range : (float, float)
        ``lo < hi`` in the unit of ``name``, both valid values of the model.
    speed : float, optional
        The disc speed (rad/s) at which ``name`` is swept: required when the model depends
        on the speed; ignored, with a note, when it does not; not given for ``"speed"``.
    scheduler : distributed.Client, str or None
        Scan on a dask cluster (a client, an address or ``"local"``), sub-intervals of the
        range as tasks, as :func:`brakectl.critical_speeds` does: only the certified scan of
        a model of more than
        :data:`~brakectl.stability.engines.distributed.DISTRIBUTE_ABOVE_STATES` states; the
        2-DOF Hurwitz count and smaller models run here. Default ``None``: no cluster.
    workers : int, optional
        Worker processes of ``scheduler="local"``.

    Returns
    -------
    CriticalValues

    Raises
    ------
    ValueError
        Unknown name, bad range or speed, or a parameter that cannot be swept (the
        message says why).
    CertificationError
        If the crossings cannot be solved and verified.
    """
    check_scheduler(scheduler, workers)
    if name == "speed":
        return _speed(model, value_range, speed, scheduler, workers)
    note = None
    if speed is not None and not depends_on_speed(model):
        check_name(model, name)
        note = f"the model does not depend on the speed: speed = {speed:g} rad/s not used"
    with _blas_for(model):
        sw = sweep(model, name, value_range, speed)
        problem = Problem.of_sweep(sw)
        engine = choose("auto", problem)  # the 2-DOF pencil's Hurwitz count, else the scan
        with scan_session(scheduler, workers, problem.family, engine.name) as client:
            run = (engine.run(problem) if client is None else
                   distributed_run(client, problem, engine.name))
    cluster = (MappingProxyType(run.details.to_dict())
               if isinstance(run.details, Distribution) else None)
    return CriticalValues(crossings=run.crossings, name=name, unit=sw.unit,
                          value_range=sw.value_range, speed=sw.speed, unstable_poles=run.ends,
                          method=engine.name, dependence=sw.dependence, model=model, note=note,
                          sweep=sw, cluster=cluster)


def _blas_for(model):
    """One BLAS thread for a model larger than a few states (its eigen-decompositions and
    solves of size 2n are too small for threads to pay; on a loaded machine OpenBLAS's
    waiting threads make the two end eigenvalue problems of disk_brake100 many times slower:
    analyses/README.md, "Timings behind choices in the code"), nothing for a small one (the
    limit itself costs a fraction of a millisecond)."""
    import contextlib

    from brakectl.models.contract import as_family
    from brakectl.models.family import one_blas_thread

    if isinstance(model, Params) or as_family(model).n <= 8:
        return contextlib.nullcontext()
    return one_blas_thread()


def _speed(model, value_range, speed, scheduler, workers) -> CriticalValues:
    from brakectl.stability.critical_speed import critical_speeds

    if speed is not None:
        raise ValueError("name='speed' sweeps the speed itself: leave speed out")
    cs = critical_speeds(model, value_range, scheduler=scheduler, workers=workers)
    return CriticalValues(crossings=cs.crossings, name="speed", unit="rad/s",
                          value_range=cs.speed_range, speed=None,
                          unstable_poles=cs.unstable_poles, method=cs.method,
                          dependence="speed", model=model, cluster=cs.cluster)


def _crossing_dict(c) -> dict:
    """A crossing's JSON form with its value under ``"value"`` whatever was varied (a speed
    crossing's own form names it ``"speed"``, as :meth:`CriticalSpeeds.to_dict` does)."""
    d = c.to_dict()
    return {"value": d.pop("speed", d.pop("value", None)), **d}
