"""Stability boundaries: critical speeds as a function of a second parameter.

The parameter (a field of the paper's brake or a named factor of any speed family, set
with ``model.with_value``) steps through ``values``. For 2-DOF models all values are
bracketed at once from their Hurwitz polynomials (:mod:`brakectl.stability.engines.hurwitz`);
brackets of neighbouring values are chained into branches, and each branch is one CasADi
``mapaccum`` call in which every Newton solve starts from the previous value's mode shape
(continuation). Every solution is verified as
in :func:`brakectl.critical_speeds` (a value with any failure is redone by it alone).
A larger model gets :func:`brakectl.critical_speeds` (the certified scan) at each value.
Where a branch appears or disappears, or no crossing lies in the range, the result says so
at that value — there is no silent NaN and no interpolation across a gap.

Examples
--------
>>> import numpy as np, brakectl
>>> b = brakectl.stability_boundary(brakectl.preset("paper"), "mu", np.linspace(0.2, 0.4, 5),
...                                 speed_range=(0.01, 1e4))
>>> [round(s, 2) for s in b.critical_speed]
[6.2, 6.44, 6.66, 6.85, 7.04]
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from brakectl.models.brake import check_brake_parameter
from brakectl.models.contract import as_family, parameter_unit
from brakectl.models.family import SpeedFamily, state_matrices
from brakectl.models.params import Params
from brakectl.models.state_family import StateFamily
from brakectl.progress import progress as progress_bar
from brakectl.results import ResultSequence, column, count, describe_model, write_csv
from brakectl.stability.certification import CertificationError
from brakectl.stability.critical_speed import (
    CriticalSpeeds,
    certified_result,
    check_band,
    critical_speeds,
    restrict_to_band,
)
from brakectl.stability.crossing_record import DESTABILISING, STABILISING, Crossing
from brakectl.stability.engines.crossing import (
    RESIDUAL_TOL,
    continuation_solver,
    crossing_residual,
    eigenvalue_slope,
    null_vectors,
    pack_parameters,
    qep_matrix,
    residual_scale,
    unpack_solution,
)
from brakectl.stability.engines.distributed import scan_session
from brakectl.stability.engines.divergence import divergences
from brakectl.stability.engines.hurwitz import (
    characteristic_coefficients,
    family_arrays,
    hurwitz_numerator,
    polyval,
)
from brakectl.stability.engines.hurwitz_crossings import hurwitz_brackets
from brakectl.stability.engines.preconditions import (
    RIGID_DENSE_MAX_DOF,
    check_damped,
    check_no_rigid_body,
)
from brakectl.stability.engines.table import Problem, choose
from brakectl.stability.poles.mac import mac_matrix
from brakectl.stability.range import DEFAULT_RANGE, check_range


@dataclass(frozen=True)
class BranchSwitch:
    """The critical speed moving to another branch (mode) from one value to the next.

    Attributes
    ----------
    value : float
        The value of the varied parameter where the new branch is first the critical one.
    speed : float
        The critical speed there (rad/s): the new branch's lowest destabilising crossing.
    from_branch, to_branch : int
        The branch of the critical speed at the previous value, and here.
    from_hz, to_hz : float
        Their crossing frequencies (Hz) at the previous value and here.
    """

    value: float
    speed: float
    from_branch: int
    to_branch: int
    from_hz: float
    to_hz: float

    def to_dict(self) -> dict:
        return {"value": self.value, "speed": self.speed, "from_branch": self.from_branch,
                "to_branch": self.to_branch, "from_hz": self.from_hz, "to_hz": self.to_hz}


@dataclass(frozen=True, eq=False)
class StabilityBoundary(ResultSequence):
    """Crossing speeds over a second parameter; a sequence of its points.

    ``len(b)`` is the number of values, ``b[i]`` the :class:`CriticalSpeeds` at
    ``b.values[i]``, ``for cs in b`` goes over them in order.

    Attributes
    ----------
    name : str
        The parameter that was varied.
    values : ndarray, shape (m,)
        Its values, in the order given.
    results : tuple of CriticalSpeeds
        The certified crossings at each value.
    branch_ids : tuple of tuple of int
        For each value, the branch number of each of its crossings (same order). A branch
        follows one mode: from one value to the next it continues by the crossing of the
        same direction with the nearest frequency and mode shape (modal assurance
        criterion, :func:`~brakectl.mac`, at least :data:`MAC_MIN`; frequencies within a
        factor :data:`FREQUENCY_RATIO_MAX`), never by speed alone; where the critical speed moves
        to another branch, :attr:`switches` says so.
    model : Params, SpeedFamily or StateFamily
        The base model (``name`` replaced by each value in turn).
    """

    name: str
    values: np.ndarray
    results: tuple[CriticalSpeeds, ...]
    branch_ids: tuple[tuple[int, ...], ...]
    model: Params | SpeedFamily | StateFamily

    def _items(self) -> tuple:
        return self.results

    def __repr__(self) -> str:
        lo, hi = self.speed_range
        crit = [c for c in self.critical_speed if c is not None]
        span = (f"critical speed {min(crit):.4g}..{max(crit):.4g} rad/s" if crit
                else "no destabilising crossing")
        low = sum(bool(r.unstable_poles[0]) for r in self.results)
        if low:  # said first: there the critical speed is the range's lower end
            span = (f"unstable at the range's lower end at {count(low, 'value')} of "
                    f"{len(self.values)}, {span}")
        return (f"StabilityBoundary({self.name} = {self.values.min():.4g}.."
                f"{self.values.max():.4g}, {count(len(self.values), 'point')}, "
                f"{count(self.n_branches, 'branch', 'branches')}, {span} in {lo:g}..{hi:g} "
                f"rad/s, model={describe_model(self.model)})")

    @property
    def unit(self) -> str:
        """SI unit of the varied parameter (``"-"`` for a named factor)."""
        return parameter_unit(self.model, self.name)

    @property
    def speed_range(self) -> tuple[float, float]:
        return self.results[0].speed_range

    @property
    def critical_speed(self) -> list[float | None]:
        """Lowest destabilising speed at each value (``None`` where stable throughout)."""
        return [r.critical_speed for r in self.results]

    @property
    def n_branches(self) -> int:
        return 1 + max((b for ids in self.branch_ids for b in ids), default=-1)

    def branch(self, j: int) -> tuple[np.ndarray, np.ndarray]:
        """``(values, speeds)`` of branch ``j`` where it exists (no filling of gaps)."""
        vs, ss = [], []
        for v, r, ids in zip(self.values, self.results, self.branch_ids, strict=True):
            for c, b in zip(r.crossings, ids, strict=True):
                if b == j:
                    vs.append(v)
                    ss.append(c.speed)
        return np.array(vs), np.array(ss)

    def branch_direction(self, j: int) -> str:
        for r, ids in zip(self.results, self.branch_ids, strict=True):
            for c, b in zip(r.crossings, ids, strict=True):
                if b == j:
                    return c.direction
        raise ValueError(f"no branch {j}")

    @property
    def critical_branch(self) -> list[int | None]:
        """Branch of the critical speed (the lowest destabilising crossing) at each value;
        ``None`` where there is none or the model is unstable at the range's lower end."""
        out = []
        for r, ids in zip(self.results, self.branch_ids, strict=True):
            first = [b for c, b in zip(r.crossings, ids, strict=True)
                     if c.direction == DESTABILISING]
            out.append(first[0] if first and not r.unstable_poles[0] else None)
        return out

    @property
    def switches(self) -> list[BranchSwitch]:
        """Each value where the critical speed belongs to another branch than at the value
        before (another mode becomes the first to destabilise)."""
        out = []
        crit = self.critical_branch
        for i in range(1, len(self.values)):
            a, b = crit[i - 1], crit[i]
            if a is None or b is None or a == b:
                continue
            hz = [next(c.frequency_hz for c, j in zip(self.results[k].crossings,
                                                       self.branch_ids[k], strict=True)
                       if j == branch) for k, branch in ((i - 1, a), (i, b))]
            out.append(BranchSwitch(value=float(self.values[i]),
                                    speed=float(self.results[i].critical_speed),
                                    from_branch=a, to_branch=b, from_hz=hz[0], to_hz=hz[1]))
        return out

    @property
    def events(self) -> list[str]:
        """Each value where a branch appears or disappears, where the critical speed moves
        to another branch (:attr:`switches`), or where no crossing is in range."""
        out = []
        prev = None
        switches = {s.value: s for s in self.switches}
        for v, r, ids in zip(self.values, self.results, self.branch_ids, strict=True):
            cur = set(ids)
            label = f"{self.name} = {v:.6g}"
            if prev is not None:
                for b in sorted(cur - prev):
                    out.append(f"{label}: branch {b} ({self.branch_direction(b)}) appears")
                for b in sorted(prev - cur):
                    out.append(f"{label}: branch {b} ({self.branch_direction(b)}) disappears")
            if (s := switches.get(float(v))) is not None:
                out.append(f"{label}: branch switch: the critical speed moves from branch "
                           f"{s.from_branch} ({s.from_hz:.6g} Hz) to branch {s.to_branch} "
                           f"({s.to_hz:.6g} Hz), {s.speed:.10g} rad/s")
            if not cur:
                out.append(f"{label}: {r.summary}")
            prev = cur
        return out

    def status(self, i: int) -> str:
        """What was found at ``values[i]``, in words."""
        return self.results[i].summary

    CSV_HEADER = ("branch", "speed_rad_s", "direction", "frequency_hz", "status")
    """Columns of :meth:`rows` after the varied value (:attr:`value_column`)."""

    @property
    def value_column(self) -> str:
        """The first column: the varied parameter with its unit (``k_n_m``, ``mu``)."""
        return column(self.name, self.unit)

    def rows(self):
        """CSV rows ``[value, branch, speed, direction, frequency_hz, status]``: one per
        crossing, and one with an empty speed and the reason where a value has none; where
        the model is unstable at the range's lower end, first a row with that speed (its
        critical speed), no branch or direction, and that status (the summary, when nothing
        crosses above it: a value unstable throughout also has its critical speed)."""
        for v, r, ids in zip(self.values, self.results, self.branch_ids, strict=True):
            if r.lower_end:  # the critical speed, also where nothing crosses above it
                yield [float(v), None, float(r.speed_range[0]), "", None,
                       r.lower_end if r.crossings else r.summary]
            elif not r.crossings:
                yield [float(v), None, None, "", None, r.summary]
            for c, b in zip(r.crossings, ids, strict=True):
                yield [float(v), b, c.speed, c.direction, c.frequency_hz,
                       self._crossing_status(v, b)]

    def _crossing_status(self, value, branch: int) -> str:
        """``"crossing"``, or where the critical speed has just moved to this crossing's
        branch ``"crossing; branch switch from branch J"``."""
        for s in self.switches:
            if s.value == float(value) and s.to_branch == branch:
                return f"crossing; branch switch from branch {s.from_branch}"
        return "crossing"

    def to_csv(self, path: str | Path) -> None:
        """Write :meth:`rows` under :attr:`value_column` and :attr:`CSV_HEADER`."""
        write_csv(path, [self.value_column, *self.CSV_HEADER], self.rows())

    def to_dict(self) -> dict:
        """JSON-ready: ``{"name", "speed_range", "points": [{"value", "critical_speed",
        "unstable_poles", "crossings", "summary"}], "events", "switches"}`` (``switches``:
        :meth:`BranchSwitch.to_dict` of each)."""
        points = []
        for v, r, ids in zip(self.values, self.results, self.branch_ids, strict=True):
            cr = [dict(c.to_dict(), branch=b) for c, b in zip(r.crossings, ids, strict=True)]
            points.append({"value": float(v), "critical_speed": r.critical_speed,
                           "unstable_poles": [int(x) for x in r.unstable_poles],
                           "crossings": cr, "summary": r.summary})
        return {"name": self.name, "speed_range": list(self.speed_range), "points": points,
                "events": self.events, "switches": [s.to_dict() for s in self.switches]}

    def plot(self, ax=None, **kwargs):
        """Critical speed(s) against the parameter; see
        :func:`brakectl.plot.boundaries.plot_boundary`."""
        from brakectl.plot.boundaries import plot_boundary

        return plot_boundary(self, ax=ax, **kwargs)


_CHUNK = 256
"""Values per batch of :func:`continuation_2dof` (the progress bar moves per batch)."""


def _join(prev, cur) -> list[int]:
    """For each item of ``cur`` the index of the ``prev`` item it continues, or -1.

    Items are ``(speed, kind)``; an item continues the nearest unused one of the same
    kind (nearest in log-speed).
    """
    out = [-1] * len(cur)
    taken = set()
    pairs = sorted((abs(math.log(c[0] / p[0])), i, k) for i, c in enumerate(cur)
                   for k, p in enumerate(prev) if c[1] == p[1])
    for _, i, k in pairs:
        if out[i] == -1 and k not in taken:
            out[i] = k
            taken.add(k)
    return out


MAC_MIN = 0.5
"""Least modal assurance criterion of two crossings' mode shapes taken as the same mode."""
FREQUENCY_RATIO_MAX = 1.25
"""Largest ratio of two crossings' frequencies taken as the same mode (from one value of the
grid to the next)."""


def _continuation_cost(p: Crossing, c: Crossing) -> float | None:
    """How far crossing ``c`` is from continuing ``p`` (smaller: likelier), ``None`` where it
    cannot be the same mode.

    The same mode has the same direction, a frequency within :data:`FREQUENCY_RATIO_MAX`
    and (where both have a mode shape) a MAC of at least :data:`MAC_MIN`; the cost adds
    ``1 - MAC``, the log frequency ratio and a tenth of the log speed ratio (which only
    separates crossings of one mode at different speeds). Divergences (0 Hz, no mode
    shape) continue divergences, by speed.
    """
    if p.direction != c.direction or (p.frequency_hz == 0) != (c.frequency_hz == 0):
        return None
    speed = abs(math.log(c.speed / p.speed))
    if p.frequency_hz == 0:
        return speed
    freq = abs(math.log(c.frequency_hz / p.frequency_hz))
    if freq > math.log(FREQUENCY_RATIO_MAX):
        return None
    cost = freq + 0.1 * speed
    a, b = p.mode_shape, c.mode_shape
    if a is not None and b is not None and np.shape(a) == np.shape(b):
        m = float(mac_matrix(a, b)[0, 0])
        if m < MAC_MIN:
            return None
        cost += 1.0 - m
    return cost


def _assign_branches(prev_c, prev_ids, cur_c, next_id: int) -> tuple[tuple[int, ...], int]:
    """Continue a branch by the crossing of the same mode (:func:`_continuation_cost`,
    cheapest pairs first); a crossing that continues none starts a new branch."""
    pairs = sorted((cost, i, k) for i, c in enumerate(cur_c) for k, p in enumerate(prev_c)
                   if (cost := _continuation_cost(p, c)) is not None)
    link, taken = [-1] * len(cur_c), set()
    for _, i, k in pairs:
        if link[i] == -1 and k not in taken:
            link[i] = k
            taken.add(k)
    ids = []
    for k in link:
        if k == -1:
            ids.append(next_id)
            next_id += 1
        else:
            ids.append(prev_ids[k])
    return tuple(ids), next_id


def _runs(brackets) -> list[list[tuple[int, int]]]:
    """Chains ``[(value index, bracket index), ...]`` of brackets at consecutive values."""
    runs, open_runs = [], {}
    prev = []
    for i, br in enumerate(brackets):
        cur = [(b.speed, b.kind) for b in br]
        link = _join(prev, cur)
        new_open = {}
        for j, k in enumerate(link):
            run = open_runs.get(k) if k != -1 else None
            if run is None:
                run = []
                runs.append(run)
            run.append((i, j))
            new_open[j] = run
        open_runs, prev = new_open, cur
    return runs


def continuation_2dof(families, lo, hi, models=None) -> list[CriticalSpeeds]:
    """Certified crossings at every member of ``families`` (2-DOF), batched.

    Brackets come from each member's Hurwitz polynomial; brackets at consecutive values
    are chained into runs, and each run is one CasADi ``mapaccum`` call in which every
    Newton solve starts from the previous value's solution (continuation). Solutions are
    verified in one batch (in bracket, residual, ``i omega`` an eigenvalue, sign change of
    the Hurwitz determinant across the speed); a member with any failure is redone by
    :func:`brakectl.critical_speeds` on its own. ``models`` (default ``families``) are what
    each result names as analysed.
    """
    m = len(families)
    models = families if models is None else models
    mats = family_arrays(families)
    A = characteristic_coefficients(families)
    P = hurwitz_numerator(families)
    brackets, touches, windows = hurwitz_brackets(P, A, lo, hi)
    found: list[list[Crossing]] = [[] for _ in range(m)]
    failed = {i for i, w in enumerate(windows) if w}  # near a fold: decided exactly, alone
    for run in _runs(brackets):
        rows = np.array([i for i, _ in run])
        sub = tuple(x[rows] for x in mats)
        a, b, s0, w0 = np.array([brackets[i][j][:4] for i, j in run]).T
        v0, _ = null_vectors(qep_matrix(tuple(x[0] for x in sub), 1j * w0[0], s0[0]))
        big = np.argmax(np.abs(v0))
        v0 = v0 / v0[big]  # normalise on the largest entry, v_big = 1, for the whole run
        c = np.zeros((len(run), 2), dtype=complex)
        c[:, big] = 1.0
        scale = residual_scale(sub, s0, w0)
        x0 = np.concatenate([[s0[0], w0[0]], v0.real, v0.imag])
        length = 1 << (len(run) - 1).bit_length()  # few distinct solver lengths: pad
        pad = np.r_[np.arange(len(run)), np.full(length - len(run), len(run) - 1)]
        X = np.asarray(continuation_solver(2, length)(
            x0, pack_parameters(sub, c, scale)[:, pad], np.vstack([s0, w0])[:, pad]))
        X = X[:, : len(run)]
        s, w, v = unpack_solution(X, 2)
        w = np.abs(w)
        with np.errstate(all="ignore"):
            ok = np.all(np.isfinite(X), axis=0) & (s > a) & (s < b)
            ok &= crossing_residual(sub, s, w, v, scale) <= RESIDUAL_TOL
            poles = np.linalg.eigvals(state_matrices(sub, np.where(ok, s, s0)))
            ok &= np.min(np.abs(poles - 1j * w[:, None]), axis=1) <= 1e-7 * np.maximum(w, 1.0)
            d = np.minimum.reduce([1e-6 * s, 0.5 * (s - a), 0.5 * (b - s)])
            sides = np.sign(polyval(P[rows], np.column_stack([s - d, s + d])))
            ok &= (d > 0) & (sides[:, 0] * sides[:, 1] < 0)
            slope = eigenvalue_slope(sub, 1j * w, s).real
        for k, (i, _) in enumerate(run):
            if not ok[k]:
                failed.add(i)
                continue
            found[i].append(Crossing(
                value=float(s[k]), direction=DESTABILISING if slope[k] > 0 else STABILISING,
                frequency_hz=float(w[k] / (2 * math.pi)), growth_slope=float(slope[k]),
                mode_shape=v[k] / np.linalg.norm(v[k])))
    ends = np.sum(np.linalg.eigvals(np.concatenate([
        state_matrices(mats, np.full(m, lo)), state_matrices(mats, np.full(m, hi))])).real > 0,
        axis=1).reshape(2, m)
    out = []
    for i, fam in enumerate(families):
        result = None
        if i not in failed:
            try:
                result = certified_result(fam, found[i] + divergences(fam, lo, hi), (lo, hi),
                                          "hurwitz", ends=(ends[0, i], ends[1, i]),
                                          checkpoints=touches[i], model=models[i])
            except CertificationError:
                result = None
        out.append(result if result is not None else critical_speeds(models[i], (lo, hi)))
    return out


def _quadratic(family):
    """A first-order family's quadratic form where it has one (a closed loop with a static
    controller, ``second_order()``), else ``family`` itself."""
    if isinstance(family, StateFamily):
        return family.second_order() or family
    return family


def stability_boundary(model: Params | SpeedFamily | StateFamily, name: str, values,
                       speed_range=DEFAULT_RANGE, *, progress: bool | None = None,
                       frequency_band=None, cutoff_hz: float | None = None,
                       scheduler=None, workers: int | None = None) -> StabilityBoundary:
    """Crossing speeds in ``speed_range`` for each value of parameter ``name``.

    Parameters
    ----------
    model : Params, SpeedFamily or StateFamily
        The base model: the paper's brake, any speed family, or a first-order family with
        named factors (a closed loop: ``gain``, ``actuator_lag``, the brake's parameters),
        certified by :func:`brakectl.critical_speeds` at each value (a static closed loop
        by its quadratic form, ``ClosedLoop.second_order()``).
    name : str
        Any numeric parameter of the brake (``k``, ``d``, ``d_t``, ``mu``, ``alpha``,
        ``N0``, ...) or a named factor of the family (``friction``).
    values : array_like
        Values of ``name`` (in the units of the field; ``alpha`` in rad), visited in order.
    speed_range : (float, float)
        Disc speed range (rad/s).
    progress : bool, optional
        Show a progress bar; default: only when stderr is a terminal.
    frequency_band : (float, float), optional
        ``(lo, hi)`` in Hz: only crossings of modes in this band (see
        :func:`brakectl.critical_speeds`).
    cutoff_hz : float, optional
        A model above 150 DOF is analysed at each value on its undamped modes below this
        (Hz; default with a band: twice its upper end), checked on the full model (see
        :func:`brakectl.critical_speeds`, ``method="reduced"``).
    scheduler : distributed.Client, str or None
        Scan each value on a dask cluster (a client, an address or ``"local"``; one cluster
        for the whole boundary), sub-intervals of the speed range as tasks
        (:func:`brakectl.critical_speeds`): only a model of more than
        :data:`~brakectl.stability.engines.distributed.DISTRIBUTE_ABOVE_STATES` states
        scanned whole; a 2-DOF model (batched continuation), a smaller model and the reduced
        path run here. Default ``None``: no cluster.
    workers : int, optional
        Worker processes of ``scheduler="local"``.

    Returns
    -------
    StabilityBoundary

    Examples
    --------
    >>> import numpy as np, brakectl
    >>> fam = brakectl.brake_family(brakectl.preset("paper"))
    >>> fam = brakectl.SpeedFamily.from_terms(
    ...     {"M": fam.M, "C0": fam.C0, "G": fam.G, "K0": fam.K0}, {"friction": {"C1": fam.C1}})
    >>> b = brakectl.stability_boundary(fam, "friction", [0.5, 1.0], (0.01, 1e4),
    ...                                 progress=False)
    >>> len(b.results)
    2
    """
    if isinstance(model, Params):
        check_brake_parameter(model, name)  # unknown, or cannot change the brake: ValueError
    else:
        model.value(name)  # unknown name -> ValueError naming the known ones
    vals = np.atleast_1d(np.asarray(values, dtype=float))
    if vals.ndim != 1 or vals.size == 0:
        raise ValueError(f"values of {name} must be a non-empty 1-D list of numbers")
    if not np.all(np.isfinite(vals)):
        raise ValueError(f"values of {name} must be finite, got {values!r}")
    lo, hi = check_range(speed_range)
    if frequency_band is not None:
        check_band(frequency_band)
    variants = [model.with_value(name, v) for v in vals]  # validates every value first
    base = _quadratic(as_family(model))
    # the engine table decides: where the Hurwitz count applies, the batched continuation
    engine = choose("auto", Problem(base, lo, hi, _cutoff(cutoff_hz, frequency_band)))
    with scan_session(scheduler, workers, base, engine.name) as client:
        results = _results(variants, vals, name, lo, hi, engine.name == "hurwitz", progress,
                           frequency_band, cutoff_hz, client)
    branch_ids = []
    prev, prev_ids, next_id = (), (), 0
    for r in results:
        ids, next_id = _assign_branches(prev, prev_ids, r.crossings, next_id)
        branch_ids.append(ids)
        prev, prev_ids = r.crossings, ids
    return StabilityBoundary(name=name, values=vals, results=tuple(results),
                             branch_ids=tuple(branch_ids), model=model)


def _cutoff(cutoff_hz, band):
    """The reduced path's cutoff as :func:`brakectl.critical_speeds` takes it."""
    return cutoff_hz if cutoff_hz is not None or band is None else 2 * float(band[1])


def _results(variants, vals, name, lo, hi, two_dof, progress, frequency_band, cutoff_hz,
             client) -> list[CriticalSpeeds]:
    """The certified crossings at every value (``client``: each scan on that cluster)."""
    results: list[CriticalSpeeds] = []
    chunk_size = _CHUNK if two_dof else 1
    with progress_bar(total=len(variants), desc=f"boundary over {name}", unit="pt",
                      show=progress) as bar:
        for start in range(0, len(variants), chunk_size):
            models = variants[start : start + chunk_size]
            chunk = [_quadratic(as_family(p)) for p in models]
            if two_dof:  # the batched continuation works on dense arrays
                chunk = [f.dense() for f in chunk]
            for v, fam, m in zip(vals[start : start + chunk_size], chunk, models, strict=True):
                if isinstance(fam, SpeedFamily):  # a first-order family has no C0, C1
                    check_damped(fam, where=f"at {name} = {v:g}: ", model=m)
                if fam.n <= RIGID_DENSE_MAX_DOF:  # the range ends' counts would be rounding
                    check_no_rigid_body(fam, lo, hi, where=f"at {name} = {v:g}: ")
            if two_dof:
                found = continuation_2dof(chunk, lo, hi, models)
                if frequency_band is not None:
                    found = [restrict_to_band(r, frequency_band) for r in found]
                results.extend(found)
            else:  # m: a result's model; with a band, a large model takes the reduced path
                results.extend(critical_speeds(m, (lo, hi), frequency_band=frequency_band,
                                               cutoff_hz=cutoff_hz, scheduler=client)
                               for m in models)
            bar.update(len(chunk))
    return results
