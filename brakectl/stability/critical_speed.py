"""Critical speeds: every crossing of an eigenvalue through the imaginary axis in a range.

The front door of the speed sweep: it checks the model (damping, rigid-body modes:
:mod:`brakectl.stability.engines.preconditions`), lets
:func:`brakectl.stability.engines.table.choose` pick the engine from its table (the exact
Hurwitz count of a 2-DOF model,
:mod:`brakectl.stability.engines.hurwitz_crossings`; the certified interval scan of any model,
:mod:`brakectl.stability.engines.interval_certificate`; the reduced path of a large one,
:mod:`brakectl.stability.engines.reduced_scan`), and returns the engine's crossings (each a
:class:`~brakectl.stability.crossing_record.Crossing`) once they account for the unstable
poles at the range ends.

Examples
--------
>>> import brakectl
>>> cs = brakectl.critical_speeds(brakectl.preset("paper"), speed_range=(0.01, 1e4))
>>> [(round(c.speed, 3), c.direction) for c in cs.crossings]
[(6.658, 'destabilising')]
>>> band = brakectl.critical_speeds(brakectl.preset("paper"), (0.01, 1e4),
...                               frequency_band=(2000, 16000))
>>> band.crossings, band.unstable_poles, band.unstable_outside_band  # enters the band unstable
((), (0, 2), (0, 0))
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

import numpy as np

from brakectl.models.contract import as_family
from brakectl.models.family import SpeedFamily
from brakectl.models.params import Params
from brakectl.models.state_family import StateFamily
from brakectl.results import ResultSequence, count, describe_model, write_csv
from brakectl.stability.certification import CertificationError
from brakectl.stability.crossing_record import (
    Crossing,
    first_instability,
    speed_independent_summary,
)
from brakectl.stability.engines.cluster import check_scheduler
from brakectl.stability.engines.distributed import Distribution, distributed_run, scan_session
from brakectl.stability.engines.preconditions import (
    RIGID_DENSE_MAX_DOF,
    check_damped,
    check_no_rigid_body,
)
from brakectl.stability.engines.table import Problem, account, choose
from brakectl.stability.range import DEFAULT_RANGE, check_range


@dataclass(frozen=True, eq=False)
class CriticalSpeeds(ResultSequence):
    """Every crossing in ``speed_range``, in increasing speed; a sequence of them.

    ``len(cs)``, ``cs[0]``, ``for c in cs`` go over the crossings (like python-control's
    response lists); an empty result (no crossing) is falsy.

    Attributes
    ----------
    crossings : tuple of Crossing
    speed_range : (float, float)
    unstable_poles : (int, int)
        Number of poles with positive real part at the two ends of the range.
    method : {"hurwitz", "scan", "reduced", "block"}
        How the crossings were found, the engine ``method="auto"`` chose or the one named
        (``reduced``: on a modal basis checked on the full model,
        :mod:`brakectl.stability.engines.reduced_scan`; ``block``: the block scan,
        :mod:`brakectl.stability.engines.block_scan`).
    model : Params, SpeedFamily or StateFamily
        The model that was analysed.
    frequency_band : (float, float) or None
        ``(lo, hi)`` in Hz when only modes in that band are reported: ``crossings`` and
        ``unstable_poles`` then count modes with ``lo <= |Im lambda| / 2 pi <= hi`` only.
    unstable_outside_band : (int, int) or None
        With a band: unstable poles outside it at the two ends of the range.
    reduction : mapping or None
        For ``method="reduced"``: ``cutoff_hz``, ``modes`` (undamped modes below it),
        ``basis`` (size of the final basis, with the full-model mode shapes added),
        ``rounds`` (scans of the reduced model) and ``backward_error`` (largest of the
        crossings on the full model; ``None`` without a crossing).
    cluster : mapping or None
        For a scan run on a dask cluster (``scheduler=``): ``pieces``, ``workers``,
        ``tasks_run``, ``moved_split_points``, ``split_points``, ``piece_seconds`` (each
        piece on its worker), ``piece_cpu_seconds``, ``pilot_speeds``, ``pilot_seconds``
        (:class:`~brakectl.stability.engines.distributed.Distribution`); ``None`` when the
        scan ran here.

    Examples
    --------
    >>> import brakectl
    >>> cs = brakectl.critical_speeds(brakectl.preset("paper"))
    >>> len(cs), round(cs[0].speed, 3)
    (1, 6.658)
    >>> cs
    CriticalSpeeds(destabilising at 6.658 rad/s (1 crossing in 0.01..10000 rad/s), \
model=Params(four_contact))
    """

    crossings: tuple[Crossing, ...]
    speed_range: tuple[float, float]
    unstable_poles: tuple[int, int]
    method: str
    model: Params | SpeedFamily | StateFamily
    frequency_band: tuple[float, float] | None = None
    unstable_outside_band: tuple[int, int] | None = None
    reduction: Mapping | None = None
    cluster: Mapping | None = None

    def _items(self) -> tuple:
        return self.crossings

    def __repr__(self) -> str:
        lo, hi = self.speed_range
        n = len(self.crossings)
        what = [f"{c.direction} at {c.speed:.4g} rad/s" for c in self.crossings[:3]]
        what += ["..."] if n > 3 else []
        found = f"{count(n, 'crossing')} in {lo:g}..{hi:g} rad/s"
        body = (f"{', '.join(what)} ({found})" if n
                else f"{found}: {self.summary.split(': ')[-1]}")
        if self.lower_end:  # said first: it is the critical speed, whatever crosses above
            body = f"{self.lower_end}; {body}"
        return f"CriticalSpeeds({body}, model={describe_model(self.model)})"

    @property
    def speed_independent(self) -> bool:
        """True when the model does not depend on the speed (no matrix multiplying a power
        of it is nonzero): its poles, and so its stability, are the same at every speed."""
        return bool(getattr(as_family(self.model), "speed_independent", False))

    @property
    def lower_end(self) -> str | None:
        """``"unstable at the range's lower end, 0.01 rad/s (2 unstable poles)"`` when the
        model is unstable where the range starts (then that is its critical speed, whatever
        the crossings above), else ``None``. With a band, poles of the band's modes."""
        n = self.unstable_poles[0]
        if not n:
            return None
        where = " in the band" if self.frequency_band is not None else ""
        return (f"unstable at the range's lower end, {self.speed_range[0]:g} rad/s "
                f"({count(n, 'unstable pole')}{where})")

    def growth_rate(self, speeds) -> np.ndarray:
        """Largest real part of the poles (1/s) at each of ``speeds`` (rad/s)."""
        return as_family(self.model).poles(np.asarray(speeds, dtype=float)).real.max(axis=-1)

    CSV_HEADER = ("speed_rad_s", "direction", "frequency_hz", "growth_slope_1_s_per_rad_s")
    """Columns of :meth:`to_csv` (``growth_slope``: ``d Re(lambda) / d speed``)."""

    def to_csv(self, path: str | Path) -> None:
        """Write one row per crossing under :attr:`CSV_HEADER`."""
        write_csv(path, self.CSV_HEADER,
                  ([c.speed, c.direction, c.frequency_hz, c.growth_slope]
                   for c in self.crossings))

    @property
    def critical_speed(self) -> float | None:
        """Lowest speed at which the model loses stability in the range (``None``: never)."""
        return first_instability(self.speed_range[0], self.unstable_poles[0], self.crossings)

    @property
    def summary(self) -> str:
        """One sentence: instability at the range's lower end first (:attr:`lower_end`),
        then the crossings, or plainly that there is none in range."""
        lo, hi = self.speed_range
        parts = [c.summary for c in self.crossings]
        first = [self.lower_end] if self.lower_end else []
        if self.frequency_band is not None:
            (a, b), (o0, o1) = self.frequency_band, self.unstable_outside_band
            u0, u1 = self.unstable_poles
            found = "; ".join(first + parts) or f"no crossing in {lo:g}..{hi:g} rad/s"
            if first and not parts:
                found += f"; no crossing in {lo:g}..{hi:g} rad/s"
            return (f"band {a:g}..{b:g} Hz: {found}; unstable poles in the band {u0} at "
                    f"{lo:g}, {u1} at {hi:g} rad/s, outside it {o0} and {o1}")
        if not parts and self.speed_independent:
            return speed_independent_summary(self.unstable_poles[0])
        if not parts:
            state = "unstable" if self.unstable_poles[0] else "stable"
            return "; ".join(first + [f"no crossing in {lo:g}..{hi:g} rad/s: {state} "
                                      "throughout the range"])
        return "; ".join(first + parts)

    def to_dict(self) -> dict:
        """``{"critical_speed": ..., "unstable_poles": [at lo, at hi], "crossings": [...],
        "speed_range": [lo, hi], "summary": ..., "speed_independent": ...}`` (JSON-ready;
        ``critical_speed`` is ``None`` when stable throughout, the range's lower end when
        unstable there; ``speed_independent`` true for a model whose poles do not depend on
        the speed), ``"method"`` (the engine that found the crossings); with a
        band also ``"frequency_band": [lo, hi]`` (Hz) and ``"unstable_outside_band"``
        (``unstable_poles`` then counts the band's modes)."""
        out = {"critical_speed": self.critical_speed,
               "unstable_poles": [int(x) for x in self.unstable_poles],
               "crossings": [c.to_dict() for c in self.crossings],
               "speed_range": [float(x) for x in self.speed_range],
               "summary": self.summary,
               "speed_independent": self.speed_independent,
               "method": self.method}
        if self.frequency_band is not None:
            out["frequency_band"] = [float(x) for x in self.frequency_band]
            out["unstable_outside_band"] = [int(x) for x in self.unstable_outside_band]
        if self.reduction is not None:
            out["reduction"] = dict(self.reduction)
        if self.cluster is not None:
            out["cluster"] = dict(self.cluster)
        return out

    def plot(self, ax=None, **kwargs):
        """Largest growth rate over the range with the crossings marked."""
        from brakectl.plot.boundaries import plot_critical_speeds

        return plot_critical_speeds(self, ax=ax, **kwargs)


def check_band(band) -> tuple[float, float]:
    """A valid frequency band ``(lo, hi)`` in Hz (``0 <= lo < hi``), or a ``ValueError``."""
    try:
        lo, hi = (float(x) for x in band)
    except (TypeError, ValueError):
        raise ValueError(f"frequency band must be two numbers (lo, hi) in Hz, got {band!r}"
                         ) from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo < hi):
        raise ValueError(f"frequency band must have 0 <= lo < hi (Hz), got {lo:g}..{hi:g}")
    return lo, hi


def restrict_to_band(result: CriticalSpeeds, band, family=None) -> CriticalSpeeds:
    """``result`` with only the crossings and unstable poles of modes in ``band`` (Hz).

    The crossings are those of the whole certified result (nothing is searched again);
    the unstable poles at the range ends (poles of ``family``, default the result's model)
    are split into those in and outside the band.
    """
    lo_hz, hi_hz = check_band(band)
    family = as_family(result.model) if family is None else family
    counts = []
    for s in result.speed_range:
        p = family.poles(s)
        f = np.abs(p.imag) / (2 * math.pi)
        inside = (f >= lo_hz) & (f <= hi_hz)
        counts.append((int(np.sum((p.real > 0) & inside)), int(np.sum((p.real > 0) & ~inside))))
    kept = tuple(c for c in result.crossings if lo_hz <= c.frequency_hz <= hi_hz)
    return CriticalSpeeds(crossings=kept, speed_range=result.speed_range,
                          unstable_poles=(counts[0][0], counts[1][0]), method=result.method,
                          model=result.model, frequency_band=(lo_hz, hi_hz),
                          unstable_outside_band=(counts[0][1], counts[1][1]),
                          reduction=result.reduction, cluster=result.cluster)




def critical_speeds(model: Params | SpeedFamily | StateFamily, speed_range=DEFAULT_RANGE, *,
                    method: str = "auto", frequency_band=None,
                    cutoff_hz: float | None = None, scheduler=None,
                    workers: int | None = None) -> CriticalSpeeds:
    """Every crossing of an eigenvalue through the imaginary axis in ``speed_range``.

    Parameters
    ----------
    model : Params, SpeedFamily or StateFamily
        The brake parameters, or any speed family (e.g. a finite-element-reduced brake),
        or a first-order family such as a closed loop (:func:`brakectl.closed_loop`).
    speed_range : (float, float)
        ``(lo, hi)`` in rad/s, ``0 < lo < hi``.
    method : {"auto", "hurwitz", "scan", "reduced", "block"}
        The engine of :data:`brakectl.stability.engines.table.ENGINES` by name; ``auto`` uses
        the exact Hurwitz count for 2-DOF quadratic models; for a quadratic model of more
        than :data:`~brakectl.stability.engines.table.REDUCE_ABOVE_DOF` DOFs with a band or a
        cutoff, the reduced path when fewer than
        :data:`~brakectl.stability.engines.table.REDUCE_BELOW_SHARE` (half) of its undamped
        modes lie below the cutoff (a quarter when the basis would be scanned densely and the
        whole model by the block scan); the block scan above
        :data:`~brakectl.stability.engines.block_scan.BLOCK_ABOVE_STATES` states; the
        certified interval scan (:mod:`brakectl.stability.engines.interval_certificate`)
        else (``result.method`` says which ran). A first-order family is
        scanned unless it is a closed loop with a static controller
        (``ClosedLoop.second_order()``), which is quadratic again (also for ``reduced``,
        which needs a quadratic model). ``reduced`` analyses the
        model on its undamped modes below ``cutoff_hz``, with every crossing repaired and
        checked on the full model (:mod:`brakectl.stability.engines.reduced_scan`; what it proves
        and assumes is in ``docs/stability.md``).
    frequency_band : (float, float), optional
        ``(lo, hi)`` in Hz: report crossings and unstable poles of modes in this band only
        (squeal practice: the audible band); the result also says how many unstable poles
        lie outside it at the range ends. Every crossing is still certified.
    cutoff_hz : float, optional
        Highest undamped mode (Hz) of the reduced path's modal basis; default twice the
        band's upper end. Not used by ``method="auto"`` for a model of at most
        :data:`~brakectl.stability.engines.table.REDUCE_ABOVE_DOF` DOF, a first-order family,
        or a model with too many of its undamped modes below the cutoff for the basis to
        pay (at least half, or a quarter: ``method`` above; scanned whole, exactly; the CLI
        says so on stderr); ``method="reduced"`` uses it whatever the
        size.
    scheduler : distributed.Client, str or None
        Scan on a dask cluster: a client, a scheduler address (``"tcp://host:8786"``) or
        ``"local"`` (a local cluster of ``workers`` processes, default one per core, started
        and stopped here). Sub-intervals of the range are tasks
        (:mod:`brakectl.stability.engines.distributed`): the same crossings as the serial
        scan, a worker lost mid-scan costing only its sub-interval. Only the certified scan
        of a model of more than
        :data:`~brakectl.stability.engines.distributed.DISTRIBUTE_ABOVE_STATES` states is
        distributed; a smaller model, the Hurwitz count and the reduced path run here (no
        local cluster is started for them; an address is still connected to, so a wrong
        one is an error at once). ``result.cluster`` says how it ran (``None``: here).
        Default ``None``: no cluster.
    workers : int, optional
        Worker processes of ``scheduler="local"``.

    Returns
    -------
    CriticalSpeeds
        Each crossing with speed, direction and frequency; ``summary`` says plainly
        when there is none in range.

    Raises
    ------
    ValueError
        For an invalid range, model or scheduler, or a scheduler address that does not
        answer.
    CertificationError
        If a crossing cannot be solved and verified.
    """
    family = as_family(model)
    lo, hi = check_range(speed_range)
    check_scheduler(scheduler, workers)
    if method in ("auto", "reduced") and isinstance(family, StateFamily):
        family = family.second_order() or family  # static feedback: quadratic again
    if frequency_band is not None:
        check_band(frequency_band)
    if cutoff_hz is not None:  # checked whatever the method: a bad value is never ignored
        from brakectl.models.reduction import check_cutoff

        cutoff_hz = check_cutoff(cutoff_hz)
    elif frequency_band is not None:
        cutoff_hz = 2 * float(frequency_band[1])
    engine = choose(method, Problem(family, lo, hi, cutoff_hz))
    if family.n <= RIGID_DENSE_MAX_DOF:  # larger: the reduced path checks its modal basis
        check_no_rigid_body(family, lo, hi)  # every path: a pole pinned at 0 decides no count
    if engine.name == "reduced":  # runs here (an address is still checked)
        with scan_session(scheduler, workers, family, None):
            try:
                return _reduced_result(model, family, lo, hi, cutoff_hz, frequency_band,
                                       engine)
            except CertificationError as exc:
                if method != "auto":
                    raise
                refused = exc
        # auto chose the reduction, which could not certify (e.g. modes above the cutoff
        # that matter): the whole model still has an answer
        import warnings

        engine = choose("auto", Problem(family, lo, hi, cutoff_hz), exclude=("reduced",))
        warnings.warn(f"the reduced path (cutoff {cutoff_hz:g} Hz) could not certify this "
                      f"model ({refused}); the whole model is scanned by "
                      f"method={engine.name!r} instead", ReductionFallbackWarning,
                      stacklevel=2)
    family = family.dense()  # the scan and the solver are dense algorithms
    if isinstance(family, SpeedFamily) and not family.is_complex:  # complex: not mirrored
        check_damped(family, model=model)  # a first-order family has no C0, C1: its scan decides
    problem = Problem(family, lo, hi, cutoff_hz)
    try:
        with scan_session(scheduler, workers, family, engine.name) as client:
            run = (engine.run(problem) if client is None else
                   distributed_run(client, problem, engine.name))
    except np.linalg.LinAlgError as exc:  # e.g. an SVD of a non-finite Newton iterate
        raise CertificationError(f"a linear-algebra step failed ({exc}) in {lo:g}..{hi:g} "
                                 "rad/s: no crossing could be verified") from None
    result = certified_result(family, run.crossings, (lo, hi), engine.name, ends=run.ends,
                              checkpoints=run.checkpoints, model=model)
    if isinstance(run.details, Distribution):
        result = dataclasses.replace(result, cluster=MappingProxyType(run.details.to_dict()))
    return result if frequency_band is None else restrict_to_band(result, frequency_band)


class ReductionFallbackWarning(UserWarning):
    """``method="auto"`` took the reduced path, which could not certify the model; the whole
    model was scanned instead (the message says why and by which engine)."""


def _reduced_result(model, family, lo, hi, cutoff_hz, band, engine) -> CriticalSpeeds:
    """:func:`critical_speeds` by the reduced engine
    (:func:`brakectl.stability.engines.reduced_scan.reduced_scan`)."""
    if (isinstance(family, SpeedFamily) and band is not None and cutoff_hz is not None
            and cutoff_hz < float(band[1])):
        raise ValueError(f"cutoff_hz = {cutoff_hz:g} Hz lies below the band's upper end "
                         f"({float(band[1]):g} Hz): the modes of the band above it would be "
                         "missing from the modal basis; give a cutoff of at least the band's "
                         "upper end (default twice it)")
    scan = engine.run(Problem(family, lo, hi, cutoff_hz)).details
    result = certified_result(scan.reduced, scan.crossings, (lo, hi), "reduced",
                              ends=scan.ends, model=model)
    result = dataclasses.replace(result, reduction=MappingProxyType({
        "cutoff_hz": scan.modes.cutoff_hz, "modes": scan.modes.count,
        "basis": int(scan.basis.shape[1]), "rounds": scan.rounds,
        "backward_error": max((c.backward_error for c in scan.crossings), default=None)}))
    return result if band is None else restrict_to_band(result, band, scan.reduced)


def certified_result(family: SpeedFamily, crossings, speed_range, method: str,
                     ends: tuple[int, int] | None = None, checkpoints=(),
                     model=None) -> CriticalSpeeds:
    """The :class:`CriticalSpeeds` of ``crossings``, sorted and checked to account for the
    unstable poles (:func:`brakectl.stability.engines.table.account`; ``model`` is what the
    result names as analysed, default ``family``)."""
    lo, hi = speed_range
    crossings, ends = account(family, crossings, lo, hi, ends, checkpoints)
    return CriticalSpeeds(crossings=tuple(crossings), speed_range=(lo, hi),
                          unstable_poles=ends, method=method,
                          model=family if model is None else model)
