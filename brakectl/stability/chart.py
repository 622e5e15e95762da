"""Stability charts: the crossing set of a model in the plane of two parameters.

``stability_chart(model, ("speed", 1, 100), ("mu", 0, 1.5))`` draws every curve on which an
eigenvalue sits on the imaginary axis, in a box of two parameters (the disc speed, a field of
the paper's brake, a named factor of a model file, a closed loop's factor), and labels each
region between the curves with its number of unstable poles.

How it works, and what is proven
--------------------------------
1. **Certified line scans.** A few lines of fixed ``x`` and of fixed ``y`` (``lines`` per
   axis, the four box edges among them) are scanned by the certified one-parameter engines:
   :func:`brakectl.critical_speeds` along the speed, :func:`brakectl.critical_values`
   along any other parameter. Every crossing on a scan line is certified (found with its
   count of unstable poles checked at both ends of the line).
2. **Continuation.** Each line crossing seeds the pseudo-arclength continuation of
   :mod:`brakectl.stability.engines.crossing_curve` in ``(x, y, omega, v)``, which follows the curve
   through folds until it leaves the box or closes on itself; where it passes a scan line
   the point on the line is solved exactly.
3. **Every line crossing lies on a traced curve, and every traced curve meets the lines
   only in certified crossings** (matched by position and frequency): a line crossing left
   over seeds another curve, and a curve point on a line where the scan found nothing is a
   ``CertificationError``. So every component of the crossing set that meets a scan line is
   traced. A component that meets no scan line lies inside one cell of the grid of lines
   (a closed curve, an island of instability or of stability, smaller than a cell).
4. **Regions.** The box is cut by the traced curves on a raster; each connected piece is a
   region, labelled with the number of eigenvalues of positive real part at its point
   farthest from the curves. For a model of at most :data:`RASTER_CHECK_STATES` states the
   count is also computed at every raster point: a point whose count differs from its
   region's lies in or next to a component no scan line met; a line of fixed ``x`` and one
   of fixed ``y`` are then added through it (any line through an interior point of a
   bounded region crosses the region's boundary) and the chart is redone, up to
   :data:`REFINE_ROUNDS` times, else a ``CertificationError``. An island that avoids every
   scan line and every raster point is not excluded; more ``lines`` shrink the cells.

Every curve point returned is verified: ``i omega`` is within :data:`VERIFY_RTOL` of an
eigenvalue of the state matrix at that ``(x, y)`` (dense eigenvalues).

Examples
--------
>>> import brakectl
>>> ch = brakectl.stability_chart(brakectl.preset("paper"), ("speed", 1, 100), ("mu", 0, 1.5))
>>> len(ch.curves), sorted(r.unstable_poles for r in ch.regions)
(1, [0, 2])
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from brakectl.models.contract import as_family, parameter_unit
from brakectl.models.family import batched_eigvals
from brakectl.models.sweep import depends_on_speed
from brakectl.results import column, count, describe_model, write_csv
from brakectl.stability.certification import CertificationError
from brakectl.stability.engines.crossing_curve import SPEED, Hit, Plane, Tracer
from brakectl.stability.engines.distributed import scan_session
from brakectl.stability.range import check_range

LINES = 5
"""Scan lines per axis by default (the two edges and three inside: a 4 x 4 grid of cells)."""
RASTER = 201
"""Raster points per axis on which the regions are found (from the curves alone)."""
CHECK_EVERY = 4
"""The unstable count is checked at every this-many-th raster point per axis (51 x 51)."""
RASTER_CHECK_STATES = 40
"""Up to this many states the unstable count is computed at every raster point and checked
against its region's (more: only at each region's sample point)."""
REFINE_ROUNDS = 3
"""Times the chart is redone with lines through a raster point whose count disagrees."""
VERIFY_RTOL = 1e-8
"""A curve point is kept when an eigenvalue lies within this times the size of the state
matrix's spectrum (at least 1) of ``i omega``."""
MATCH_RTOL = 1e-6
"""A curve meets a line in a certified crossing when it lies within this of it (box units
along the line, and relative to the frequency)."""


@dataclass(frozen=True, eq=False)
class ChartCurve:
    """One curve of the crossing set: ``x``, ``y`` and ``frequency_hz`` at each point (in
    order along the curve), ``closed`` when it closes on itself, ``ends`` how its two ends
    stop (``"edge"``: it leaves the box; ``"closed"``)."""

    x: np.ndarray
    y: np.ndarray
    frequency_hz: np.ndarray
    closed: bool
    ends: tuple[str, str]

    def __repr__(self) -> str:
        f = self.frequency_hz
        return (f"ChartCurve({len(self.x)} points, {f.min():.5g}..{f.max():.5g} Hz, "
                f"{'closed' if self.closed else 'ends: ' + ', '.join(self.ends)})")

    def to_dict(self) -> dict:
        return {"x": self.x.tolist(), "y": self.y.tolist(),
                "frequency_hz": self.frequency_hz.tolist(), "closed": self.closed,
                "ends": list(self.ends)}


@dataclass(frozen=True)
class ChartRegion:
    """A region of the box between the curves: a sample point ``(x, y)`` inside it, its
    number of unstable poles there, and the fraction of the box it covers (raster)."""

    x: float
    y: float
    unstable_poles: int
    area: float

    def to_dict(self) -> dict:
        return {"x": self.x, "y": self.y, "unstable_poles": self.unstable_poles,
                "area": self.area}


@dataclass(frozen=True, eq=False)
class StabilityChart:
    """The crossing set of a model in a box of two parameters, and its regions.

    Attributes
    ----------
    x_name, y_name : str
        The two parameters (``"speed"``: the disc speed in rad/s).
    x_range, y_range : (float, float)
    speed : float or None
        The disc speed of a chart of two other parameters (``None`` otherwise, or for a
        model that does not depend on the speed).
    curves : tuple of ChartCurve
    regions : tuple of ChartRegion
    lines : (tuple of float, tuple of float)
        The scan lines: the fixed ``x`` of the lines along ``y``, the fixed ``y`` of the
        lines along ``x``.
    line_crossings : int
        Certified crossings found on the scan lines (each on a traced curve).
    model : Params, SpeedFamily or StateFamily
    raster : (ndarray, ndarray, ndarray)
        ``(xs, ys, poles)``: the raster the regions were found on and the unstable count of
        each point's region, ``poles[i, j]`` at ``(xs[i], ys[j])`` (a point on a curve takes
        its nearest region's); for drawing the regions.
    log : (bool, bool)
        Whether each axis is logarithmic (lines, steps and raster uniform in the log).
    """

    x_name: str
    x_range: tuple[float, float]
    y_name: str
    y_range: tuple[float, float]
    speed: float | None
    curves: tuple[ChartCurve, ...]
    regions: tuple[ChartRegion, ...]
    lines: tuple[tuple[float, ...], tuple[float, ...]]
    line_crossings: int
    model: object
    raster: tuple = ()
    log: tuple[bool, bool] = (False, False)

    def __repr__(self) -> str:
        return (f"StabilityChart({self.x_name} x {self.y_name}, "
                f"{count(len(self.curves), 'curve')}, {count(len(self.regions), 'region')}, "
                f"model={describe_model(self.model)})")

    def unit(self, name: str) -> str:
        """SI unit of an axis (``rad/s`` for the speed)."""
        if name == SPEED:
            return "rad/s"
        try:
            return parameter_unit(self.model, name)
        except ValueError:
            return "-"

    @property
    def summary(self) -> str:
        """One sentence: the box, the curves (extent and frequencies) and the regions."""
        def box(name, rng):
            u = self.unit(name)
            return f"{name} {rng[0]:g}..{rng[1]:g}{'' if u == '-' else ' ' + u}"

        where = f"{box(self.x_name, self.x_range)} x {box(self.y_name, self.y_range)}"
        if self.speed is not None:
            where += f" at {self.speed:g} rad/s"
        if not self.curves:
            state = sorted({r.unstable_poles for r in self.regions})
            what = "stable" if state == [0] else f"{state[0]} unstable poles"
            return (f"no crossing in {where}: {what} throughout (checked on "
                    f"{count(sum(map(len, self.lines)), 'scan line')})")
        parts = []
        for c in self.curves:
            parts.append(f"{self.x_name} {c.x.min():.4g}..{c.x.max():.4g}, {self.y_name} "
                         f"{c.y.min():.4g}..{c.y.max():.4g}, {c.frequency_hz.min():.5g}.."
                         f"{c.frequency_hz.max():.5g} Hz" + (", closed" if c.closed else ""))
        counts = ", ".join(f"{r.unstable_poles}" for r in
                           sorted(self.regions, key=lambda r: -r.area))
        return (f"{count(len(self.curves), 'curve')} of the crossing set in {where} ("
                + "; ".join(parts) + f"); {count(len(self.regions), 'region')} with "
                f"{counts} unstable poles; {self.line_crossings} certified crossings on "
                f"{count(sum(map(len, self.lines)), 'scan line')}, each on a traced curve")

    def to_csv(self, path: str | Path) -> None:
        """One row per curve point: curve number, x, y, frequency (Hz); the header names
        the axes with their units (``curve,speed_rad_s,mu,frequency_hz``)."""
        write_csv(path, ["curve", column(self.x_name, self.unit(self.x_name)),
                         column(self.y_name, self.unit(self.y_name)), "frequency_hz"],
                  ([i, a, b, f] for i, c in enumerate(self.curves)
                   for a, b, f in zip(c.x, c.y, c.frequency_hz, strict=True)))

    def to_dict(self) -> dict:
        """JSON-ready: ``{"x": {"name", "range", "unit", "log"}, "y": {...}, "speed", "curves":
        [{"x", "y", "frequency_hz", "closed", "ends"}], "regions": [{"x", "y",
        "unstable_poles", "area"}], "lines", "line_crossings", "summary"}``."""
        return {"x": {"name": self.x_name, "range": list(self.x_range),
                      "unit": self.unit(self.x_name), "log": self.log[0]},
                "y": {"name": self.y_name, "range": list(self.y_range),
                      "unit": self.unit(self.y_name), "log": self.log[1]},
                "speed": self.speed,
                "curves": [c.to_dict() for c in self.curves],
                "regions": [r.to_dict() for r in self.regions],
                "lines": [list(self.lines[0]), list(self.lines[1])],
                "line_crossings": self.line_crossings,
                "summary": self.summary}

    def unstable_poles(self, x: float, y: float) -> int:
        """Number of unstable poles at ``(x, y)`` (dense eigenvalues)."""
        plane = _plane(self.model, (self.x_name, *self.x_range),
                       (self.y_name, *self.y_range), self.speed)
        return int(np.sum(np.linalg.eigvals(plane.state_matrix(x, y)).real > 0))

    def plot(self, ax=None, **kwargs):
        """Unstable regions shaded, curves coloured by frequency; see
        :func:`brakectl.plot.charts.plot_chart`."""
        from brakectl.plot.charts import plot_chart

        return plot_chart(self, ax=ax, **kwargs)


# --- input -------------------------------------------------------------------------------


def _axis(model, spec, what: str) -> tuple[str, float, float]:
    try:
        name, lo, hi = spec
        lo, hi = float(lo), float(hi)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be (name, lo, hi), got {spec!r}") from None
    if not isinstance(name, str) or not name:
        raise ValueError(f"{what}: the parameter name must be a non-empty string, got {name!r}")
    if not (math.isfinite(lo) and math.isfinite(hi)) or not lo < hi:
        raise ValueError(f"{what}: the range of {name} must be finite with lo < hi, got "
                         f"{lo:g}..{hi:g}")
    if name == SPEED:
        check_range((lo, hi))
    else:
        for v in (lo, hi):
            model.with_value(name, v)  # the model's own one-line error for a bad name/value
    return name, lo, hi


def _plane(model, x, y, speed, log=(False, False)):
    return Plane(model, x, y, speed, log=log)


# --- line scans ----------------------------------------------------------------------------


def _line_scan(model, plane: Plane, axis: int, value: float, client=None):
    """Certified crossings on the line where coordinate ``axis`` is fixed at ``value``:
    ``[(u, frequency_hz), ...]`` with ``u`` the other coordinate."""
    fixed, along = plane.names[axis], plane.names[1 - axis]
    lo, hi = plane.lo[1 - axis], plane.hi[1 - axis]
    speed = plane.speed
    m = model
    if fixed == SPEED:
        speed = value
    else:
        m = model.with_value(fixed, value)
    if along == SPEED:
        from brakectl.stability.critical_speed import critical_speeds

        res = critical_speeds(m, (lo, hi), scheduler=client)
        return [(c.speed, c.frequency_hz) for c in res.crossings]
    from brakectl.stability.critical_values import critical_values

    res = critical_values(m, along, (lo, hi), speed=speed, scheduler=client)
    return [(c.value, c.frequency_hz) for c in res.crossings]


# --- the chart -----------------------------------------------------------------------------


def stability_chart(model, x, y, *, speed: float | None = None,
                    lines: int | tuple[int, int] = LINES, log=(), scheduler=None,
                    workers: int | None = None) -> StabilityChart:
    """Every curve of the crossing set of ``model`` in a box of two parameters, and the
    unstable-pole count of each region between them.

    Parameters
    ----------
    model : Params, SpeedFamily or StateFamily
    x, y : (str, float, float)
        ``(name, lo, hi)`` of each axis: ``"speed"`` (rad/s) or a parameter of the model
        (a ``Params`` field such as ``"mu"``, a named factor such as ``"friction"``).
    speed : float, optional
        The disc speed (rad/s) of a chart of two parameters other than the speed; required
        when the model depends on the speed, refused when an axis is the speed.
    lines : int or (int, int)
        Scan lines per axis, the two edges included (at least 2).
    log : sequence of str
        Names of the axes spaced logarithmically (e.g. ``("speed",)`` for a speed range of
        several decades): the scan lines, the continuation's step and the raster are then
        uniform in the logarithm. Such an axis needs ``lo > 0``.
    scheduler : distributed.Client, str or None
        Run each line scan on a dask cluster (a client, an address or ``"local"``; one
        cluster for the whole chart), sub-intervals of the line as tasks
        (:func:`brakectl.critical_speeds`, :func:`brakectl.critical_values`), for a model of
        more than :data:`~brakectl.stability.engines.distributed.DISTRIBUTE_ABOVE_STATES`
        states; the tracing of the curves runs here. Default ``None``: no cluster.
    workers : int, optional
        Worker processes of ``scheduler="local"``.

    Returns
    -------
    StabilityChart

    Raises
    ------
    ValueError
        For a bad axis, name, range or speed.
    CertificationError
        When a line scan cannot be certified, or the traced curves and the line scans
        disagree (a curve meets a line where no certified crossing is, or a region's count
        disagrees with the raster after :data:`REFINE_ROUNDS` refinements).

    What is proven, and what is assumed, is in this module's docstring and
    ``docs/stability.md`` ("Stability charts").
    """
    x = _axis(model, x, "x")
    y = _axis(model, y, "y")
    if x[0] == y[0]:
        raise ValueError(f"x and y are both {x[0]!r}; give two different parameters")
    has_speed_axis = SPEED in (x[0], y[0])
    dep = depends_on_speed(model)
    if has_speed_axis:
        if speed is not None:
            raise ValueError("speed is an axis of this chart; do not give speed=")
        if not dep:
            raise ValueError("the model does not depend on the speed: a speed axis shows "
                             "nothing; chart two of its parameters instead")
    elif speed is not None:
        from brakectl.models.family import check_speed_limits

        speed = float(check_speed_limits(speed))
        if not dep:
            speed = None  # nothing depends on it
    elif dep:
        raise ValueError("the model depends on the speed: give speed= (rad/s) for a chart "
                         f"of {x[0]} x {y[0]}")
    nx, ny = (lines, lines) if isinstance(lines, int) else lines
    if int(nx) < 2 or int(ny) < 2:
        raise ValueError(f"lines must be at least 2 per axis (the edges), got {lines!r}")
    log = (log,) if isinstance(log, str) else tuple(log)
    unknown = set(log) - {x[0], y[0]}
    if unknown:
        raise ValueError(f"log names {sorted(unknown)[0]!r}, not an axis of this chart "
                         f"({x[0]}, {y[0]})")
    logs = (x[0] in log, y[0] in log)
    for axis, lg in zip((x, y), logs, strict=True):
        if lg and axis[1] <= 0:
            raise ValueError(f"a logarithmic {axis[0]} axis needs lo > 0, got {axis[1]:g}")
    plane = _plane(model, x, y, speed, logs)
    grid = [list(np.linspace(0.0, 1.0, int(nx))), list(np.linspace(0.0, 1.0, int(ny)))]
    scans: dict = {}  # (axis, box coordinate) -> certified crossings, kept over refinements
    with scan_session(scheduler, workers, as_family(model), "scan") as client:
        for _ in range(REFINE_ROUNDS + 1):
            curves, n_cross = _trace_all(model, plane, grid, scans, client)
            regions, extra, raster = _regions(plane, curves)
            if not extra:
                break
            X, Y = extra
            grid[0] = sorted(set(grid[0]) | {X})
            grid[1] = sorted(set(grid[1]) | {Y})
    if extra:
        xv, yv = plane.from_box(*extra)
        raise CertificationError(
            f"near {x[0]} = {float(xv):.6g}, {y[0]} = {float(yv):.6g} the unstable count "
            "differs from its region's after refining the scan lines: a component of the "
            "crossing set could not be traced")
    xs = tuple(plane.value(0, u) for u in grid[0])
    ys = tuple(plane.value(1, u) for u in grid[1])
    return StabilityChart(x_name=x[0], x_range=(x[1], x[2]), y_name=y[0], y_range=(y[1], y[2]),
                          speed=speed, curves=tuple(curves), regions=tuple(regions),
                          lines=(xs, ys), line_crossings=n_cross, model=model,
                          raster=raster, log=logs)


def _trace_all(model, plane: Plane, grid, scans: dict, client=None
               ) -> tuple[list[ChartCurve], int]:
    """Scan every line, trace a curve from each crossing not yet on a traced curve, check
    that the curves meet the lines only in certified crossings; the curves (verified) and
    the number of line crossings."""
    tracer = Tracer(plane, grid)
    certified = {}
    for axis in (0, 1):
        for k, u in enumerate(grid[axis]):
            if (axis, u) not in scans:
                scans[axis, u] = _line_scan(model, plane, axis, plane.value(axis, u), client)
            certified[axis, k] = scans[axis, u]
    todo = [(axis, k, j) for (axis, k), cr in certified.items() for j in range(len(cr))]
    matched: set = set()
    traced = []
    for key in todo:
        if key in matched:
            continue
        axis, k, j = key
        u, f_hz = certified[axis, k][j]
        fixed = plane.value(axis, grid[axis][k])
        xy = (fixed, u) if axis == 0 else (u, fixed)
        start = tracer.seed(xy[0], xy[1], 2 * math.pi * f_hz, axis)
        if start is None:
            raise CertificationError(
                f"the certified crossing at {plane.names[0]} = {xy[0]:.6g}, "
                f"{plane.names[1]} = {xy[1]:.6g} ({f_hz:.6g} Hz) could not be solved as a "
                "point of the crossing set")
        curve = tracer.trace(start)
        hits = curve.hits + [Hit(axis, k, start, 0.0)]
        before = set(matched)
        keys = set()
        for hit in hits:
            m = _match(plane, certified, hit)
            if m is None:
                hx, hy = plane.from_box(hit.point.X, hit.point.Y)
                raise CertificationError(
                    f"the curve traced from {plane.names[0]} = {xy[0]:.6g}, "
                    f"{plane.names[1]} = {xy[1]:.6g} meets a scan line at "
                    f"{plane.names[0]} = {float(hx):.6g}, {plane.names[1]} = {float(hy):.6g} "
                    f"({hit.point.omega / (2 * math.pi):.6g} Hz), where the certified scan "
                    "found no crossing")
            keys.add(m)
        matched |= keys
        if key not in matched:
            raise CertificationError(
                f"the curve traced from the crossing at {plane.names[0]} = {xy[0]:.6g}, "
                f"{plane.names[1]} = {xy[1]:.6g} does not return to it")
        if "lost" in curve.ends:
            raise CertificationError(
                f"the curve through {plane.names[0]} = {xy[0]:.6g}, {plane.names[1]} = "
                f"{xy[1]:.6g} ({f_hz:.6g} Hz) could not be followed to the box edge (the "
                "continuation step fell below its minimum)")
        if keys & before:
            continue  # the component of a curve already traced (a pass it did not see)
        traced.append(_verified(plane, curve))
    return traced, len(todo)


def _match(plane: Plane, certified, hit):
    """The key ``(axis, line, j)`` of the certified crossing the curve point ``hit`` is."""
    axis = hit.axis
    u = (hit.point.X, hit.point.Y)[1 - axis]  # box units along the line
    f = hit.point.omega / (2 * math.pi)
    best = None
    for j, (uc, fc) in enumerate(certified[axis, hit.line]):
        du = abs(u - plane.box(1 - axis, uc))
        if du <= MATCH_RTOL and abs(f - fc) <= MATCH_RTOL * max(fc, 1.0):
            if best is None or du < best[0]:
                best = (du, j)
    return None if best is None else (axis, hit.line, best[1])


def _verified(plane: Plane, curve) -> ChartCurve:
    """The curve as a :class:`ChartCurve`, each point checked on dense eigenvalues."""
    pts = curve.points
    A = np.stack([p.A for p in pts])
    w = np.array([p.omega for p in pts])
    ev = batched_eigvals(A)
    gap = np.min(np.abs(ev - 1j * w[:, None]), axis=1)
    size = np.maximum(np.abs(ev).max(axis=1), 1.0)
    bad = np.flatnonzero(gap > VERIFY_RTOL * size)
    X = np.array([p.X for p in pts])
    Y = np.array([p.Y for p in pts])
    x, y = plane.from_box(X, Y)
    if bad.size:
        i = bad[0]
        raise CertificationError(
            f"at {plane.names[0]} = {x[i]:.6g}, {plane.names[1]} = {y[i]:.6g} no eigenvalue "
            f"lies within {VERIFY_RTOL:g} of i omega = {w[i]:.6g}i (nearest {gap[i]:.3g} "
            "away): the point is not on the crossing set")
    f = np.abs(w) / (2 * math.pi)
    for a in (x, y, f):
        a.setflags(write=False)
    return ChartCurve(x=x, y=y, frequency_hz=f, closed=curve.closed, ends=tuple(curve.ends))


# --- regions -------------------------------------------------------------------------------


def _regions(plane: Plane, curves):
    """The regions between the curves (raster of :data:`RASTER` points per axis) with their
    unstable counts, ``(X, Y)`` (box units) of a raster point whose count disagrees with its
    region's (``None``: none does), and the raster ``(xs, ys, poles)``."""
    from scipy import ndimage

    R = RASTER
    G = 2 * R - 1  # doubled grid: nodes at even indices, the edges between them at odd
    blocked = np.zeros((G, G), dtype=bool)
    for c in curves:
        X, Y = plane.to_box(c.x, c.y)
        for i in range(len(X) - 1):
            L = math.hypot(X[i + 1] - X[i], Y[i + 1] - Y[i]) * (G - 1)
            s = np.linspace(0.0, 1.0, max(2, int(math.ceil(2 * L)) + 1))
            xi = np.rint((X[i] + s * (X[i + 1] - X[i])) * (G - 1)).astype(int)
            yi = np.rint((Y[i] + s * (Y[i + 1] - Y[i])) * (G - 1)).astype(int)
            ok = (xi >= 0) & (xi < G) & (yi >= 0) & (yi < G)
            blocked[xi[ok], yi[ok]] = True
    labels, n = ndimage.label(~blocked)
    dist = ndimage.distance_transform_edt(~blocked)
    node = labels[::2, ::2]  # (R, R): region of each raster point, 0 where on a curve
    node_dist = dist[::2, ::2]
    t = np.linspace(0.0, 1.0, R)
    regions, samples = [], {}
    for lab in range(1, n + 1):
        where = np.argwhere(node == lab)
        if not where.size:
            continue  # a sliver between curves with no raster point
        d = node_dist[where[:, 0], where[:, 1]]
        deep = where[d >= 0.5 * d.max()]  # well inside: of these, the nearest the centroid
        i, j = deep[np.argmin(np.sum((deep - where.mean(axis=0)) ** 2, axis=1))]
        xv, yv = plane.from_box(t[i], t[j])
        poles = int(np.sum(np.linalg.eigvals(plane.state_matrix(float(xv), float(yv))).real
                           > 0))
        samples[lab] = poles
        regions.append(ChartRegion(x=float(xv), y=float(yv), unstable_poles=poles,
                                   area=float(len(where)) / R**2))
    expected = np.full(node.shape, -1)
    for lab, poles in samples.items():
        expected[node == lab] = poles
    idx = ndimage.distance_transform_edt(expected < 0, return_distances=False,
                                         return_indices=True)
    filled = expected[idx[0], idx[1]] if np.any(expected >= 0) else np.zeros_like(expected)
    xs, ys = plane.from_box(t, t)
    for a in (xs, ys, filled):
        a.setflags(write=False)
    raster = (xs, ys, filled)
    if plane.N > RASTER_CHECK_STATES:
        return regions, None, raster
    sub = slice(None, None, CHECK_EVERY)
    counts = _raster_counts(plane, t[sub])
    away = (node[sub, sub] > 0) & (node_dist[sub, sub] > 1.5)  # not next to a curve
    bad = np.argwhere(away & (counts != expected[sub, sub]))
    if bad.size:
        i, j = bad[0] * CHECK_EVERY
        return regions, (float(t[i]), float(t[j])), raster
    return regions, None, raster


def _raster_counts(plane: Plane, t) -> np.ndarray:
    """Unstable-pole count at every raster point ``(t[i], t[j])`` (box units), batched
    along the speed axis where there is one."""
    xs, ys = plane.from_box(t, t)
    R = len(t)
    out = np.zeros((R, R), dtype=int)
    if SPEED in plane.names:
        k = plane.names.index(SPEED)
        other = plane.names[1 - k]
        speeds, values = (xs, ys) if k == 0 else (ys, xs)
        for m, v in enumerate(values):
            fam = plane.family(((other, float(v)),))
            n = np.sum(as_family(fam).poles(speeds).real > 0, axis=-1)
            if k == 0:
                out[:, m] = n
            else:
                out[m, :] = n
        return out
    A = np.stack([plane.state_matrix(float(a), float(b)) for a in xs for b in ys])
    return np.sum(batched_eigvals(A).real > 0, axis=-1).reshape(R, R)
