"""The crossing set of a model in the plane of two parameters, traced by continuation.

A point ``(x, y)`` of the plane is on the crossing set when the state matrix ``A(x, y)`` has
an eigenvalue ``i omega`` on the imaginary axis:

    (A(x, y) - i omega I) v = 0,     c^H v = 1,

``2N + 2`` real equations in the ``2N + 3`` unknowns ``(x, y, omega, Re v, Im v)``: one
curve. It is followed by pseudo-arclength continuation in the plane (predictor along the
tangent, Newton corrector on the equations plus ``t . (p - p_pred) = 0`` with ``p = (x, y)``
in box units), so a curve turns through folds: "critical friction over speed" and "critical
speed over friction" are one curve. Where a step passes a scan line (a line of fixed ``x``
or fixed ``y``, the box edges among them) the point on the line is solved exactly (Newton
with that coordinate held), so each curve meets each line in points that can be matched to
the certified line scans (:mod:`brakectl.stability.chart`).

The matrices at ``(x, y)`` come through the model contract: ``model.with_value(name,
value)`` for a named parameter, the family's ``state_matrix(speed)`` and
``state_matrix_derivative(speed)`` for the speed; the derivative in a named parameter is a
central difference (exact for a parameter entering quadratically, up to rounding). Only the
Newton steps use derivatives; every point is accepted on the residual of the exact matrices.

Examples
--------
>>> import brakectl
>>> from brakectl.stability.engines.crossing_curve import Plane
>>> plane = Plane(brakectl.preset("paper"), ("speed", 1.0, 100.0), ("mu", 0.0, 1.5))
>>> plane.state_matrix(10.0, 0.3).shape
(4, 4)
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from brakectl.models.contract import as_family

SPEED = "speed"
"""The name of the disc speed as an axis of the plane."""

NEWTON_MAX_ITER = 12
NEWTON_STEP_TOL = 1e-11
"""Newton stops when its step (box units, ``omega`` relative, ``v`` of unit size) is below
this; the point is then accepted only on its residual (:data:`CURVE_RESIDUAL_TOL`)."""
CURVE_RESIDUAL_TOL = 1e-11
"""Largest accepted ``|(A - i omega I) v| / (scale |v|)``, ``scale`` the size of ``A``."""
STEP_MAX = 0.02
"""Largest continuation step, in box units (the box is the unit square): 50 steps across."""
STEP_MIN = 1e-7
"""A curve whose step falls below this without converging stops (reported as ``lost``)."""
TURN_MAX_DEG = 25.0
"""A step whose tangent turns more than this is redone with half the step (no branch jumps)."""
MAX_POINTS = 20000
"""Points per curve at most (a guard; a curve of the unit square needs a few hundred)."""
SUBSAMPLES = 8
"""Each accepted step is checked for passing a scan line at this many points of its cubic
(Hermite) interpolant, so a curve crossing a line twice within one step is still seen."""
FD_REL = 1e-6
"""Relative step of the central difference in a named parameter."""


class Plane:
    """A model in the plane of two parameters ``x`` and ``y`` (each ``(name, lo, hi)``).

    ``name`` is ``"speed"`` (the disc speed, rad/s) or a parameter the model's
    ``with_value`` accepts; ``speed`` is the speed of a plane of two other parameters.
    """

    def __init__(self, model, x, y, speed: float | None = None, cache: int = 4096,
                 log: tuple[bool, bool] = (False, False)):
        self.model = model
        self.names = (x[0], y[0])
        self.lo = np.array([float(x[1]), float(y[1])])
        self.hi = np.array([float(x[2]), float(y[2])])
        self.span = self.hi - self.lo
        self.log = tuple(bool(v) for v in log)
        if any(lg and lo <= 0 for lg, lo in zip(self.log, self.lo, strict=True)):
            raise ValueError("a logarithmic axis needs lo > 0")
        self._ratio = np.log(self.hi / np.where(self.lo > 0, self.lo, 1.0))
        self.speed = speed
        self._cache: dict = {}
        self._cache_size = cache
        self.N = as_family(model).state_matrix(speed if speed is not None else
                                               self._some_speed()).shape[0]

    def _some_speed(self) -> float:
        for k in range(2):
            if self.names[k] == SPEED:
                return float(np.sqrt(self.lo[k] * self.hi[k]))
        return 1.0

    # --- the matrices ---------------------------------------------------------------
    def family(self, values: tuple):
        """The family at the named (non-speed) values ``((name, value), ...)`` (cached)."""
        fam = self._cache.get(values)
        if fam is None:
            model = self.model
            for name, v in values:
                model = model.with_value(name, v)
            fam = as_family(model).dense()
            if len(self._cache) >= self._cache_size:
                self._cache.clear()
            self._cache[values] = fam
        return fam

    def _split(self, x: float, y: float):
        speed = self.speed if self.speed is not None else 1.0
        named = []
        for name, v in zip(self.names, (x, y), strict=True):
            if name == SPEED:
                speed = v
            else:
                named.append((name, float(v)))
        return speed, tuple(named)

    def state_matrix(self, x: float, y: float) -> np.ndarray:
        speed, named = self._split(x, y)
        return self.family(named).state_matrix(speed)

    def matrices(self, x: float, y: float):
        """``(A, dA/dx, dA/dy)`` at ``(x, y)``."""
        speed, named = self._split(x, y)
        fam = self.family(named)
        A = fam.state_matrix(speed)
        out = [A]
        for k, v in enumerate((x, y)):
            name = self.names[k]
            if name == SPEED:
                out.append(fam.state_matrix_derivative(speed))
            else:
                out.append(self._difference(speed, named, name, v))
        return tuple(out)

    def _difference(self, speed, named, name, v):
        h = FD_REL * max(abs(v), float(self.span[self.names.index(name)]))

        def at(dv):
            vals = tuple((n, val + dv if n == name else val) for n, val in named)
            return self.family(vals).state_matrix(speed)

        try:
            return (at(h) - at(-h)) / (2 * h)
        except ValueError:  # outside the parameter's physical range: one-sided
            try:
                return (-3 * at(0.0) + 4 * at(h) - at(2 * h)) / (2 * h)
            except ValueError:
                return (3 * at(0.0) - 4 * at(-h) + at(-2 * h)) / (2 * h)

    # --- box units: each axis 0..1, linear or logarithmic ------------------------------
    def _to(self, k, v):
        v = np.asarray(v, dtype=float)
        if self.log[k]:
            return np.log(v / self.lo[k]) / self._ratio[k]
        return (v - self.lo[k]) / self.span[k]

    def _from(self, k, u):
        u = np.asarray(u, dtype=float)
        if self.log[k]:
            return self.lo[k] * np.exp(u * self._ratio[k])
        return self.lo[k] + u * self.span[k]

    def to_box(self, x, y):
        return self._to(0, x), self._to(1, y)

    def from_box(self, X, Y):
        return self._from(0, X), self._from(1, Y)

    def box(self, k: int, v: float) -> float:
        """Box coordinate of the value ``v`` of axis ``k`` (0: x, 1: y)."""
        return float(self._to(k, v))

    def value(self, k: int, u: float) -> float:
        """Coordinate ``k`` (0: x, 1: y) at box coordinate ``u``."""
        return float(self._from(k, u))

    def stretch(self, k: int, v: float) -> float:
        """``d(value) / d(box coordinate)`` of axis ``k`` at the value ``v``."""
        return float(v * self._ratio[k]) if self.log[k] else float(self.span[k])


@dataclass
class Point:
    """A solved point of the crossing set: box coordinates ``X``, ``Y``, ``omega`` (rad/s),
    mode shape ``v`` (state vector, ``c^H v = 1``), the state matrix there and the tangent
    ``t`` (box units, ``(dX, dY, domega, dv...)``, unit length in the plane)."""

    X: float
    Y: float
    omega: float
    v: np.ndarray
    A: np.ndarray
    t: np.ndarray | None = None


@dataclass
class Hit:
    """A curve meeting a scan line: ``axis`` 0 (a line of fixed x) or 1 (fixed y), the
    line's index, the point."""

    axis: int
    line: int
    point: Point
    s: float = 0.0


@dataclass
class Curve:
    """One traced component: its points in order, its hits on the scan lines, whether it
    closed on itself, and how each end stopped (``"edge"``, ``"closed"``, ``"lost"``)."""

    points: list = field(default_factory=list)
    hits: list = field(default_factory=list)
    closed: bool = False
    ends: tuple = ()


class Tracer:
    """Newton corrector and continuation on a :class:`Plane` with scan lines ``lines`` (two
    arrays of box coordinates: the fixed X of lines of fixed x, the fixed Y of lines of
    fixed y; the edges 0 and 1 among them)."""

    def __init__(self, plane: Plane, lines):
        self.plane = plane
        self.lines = [np.asarray(lines[0], dtype=float), np.asarray(lines[1], dtype=float)]
        self.N = plane.N

    # --- the corrector --------------------------------------------------------------
    def _residual_jacobian(self, X, Y, w, v, scale):
        p = self.plane
        x, y = p.from_box(X, Y)
        A, Ax, Ay = p.matrices(float(x), float(y))
        N = self.N
        B = A - 1j * w * np.eye(N)
        R = B @ v / scale
        cols = np.column_stack([Ax @ v * p.stretch(0, float(x)), Ay @ v * p.stretch(1, float(y)),
                                -1j * v]) / scale
        return A, R, B / scale, cols

    def correct(self, z: Point, c: np.ndarray, fix, scale: float, wref: float):
        """Newton from ``z`` on the crossing equations with ``c^H v = 1`` and the extra
        equation ``fix``: ``("arc", p0, t)`` (``t . (p - p0) = 0``), ``(0, X0)`` or ``(1,
        Y0)`` (that coordinate held). Returns the solved :class:`Point` (with its tangent
        ``t`` oriented along ``orient``) or ``None``."""
        N = self.N
        X, Y, w, v = z.X, z.Y, z.omega, np.array(z.v, dtype=complex)
        for _ in range(NEWTON_MAX_ITER):
            try:
                A, R, Bs, cols = self._residual_jacobian(X, Y, w, v, scale)
            except ValueError:  # an iterate outside the model's physical range
                return None
            J, F = self._system(R, Bs, cols, c, v, wref)
            row = np.zeros(2 * N + 3)
            if fix[0] == "arc":
                _, p0, t = fix
                row[0], row[1] = t[0], t[1]
                f = t[0] * (X - p0[0]) + t[1] * (Y - p0[1])
            else:
                row[fix[0]] = 1.0
                f = (X, Y)[fix[0]] - fix[1]
            J = np.vstack([J, row])
            F = np.append(F, f)
            try:
                d = np.linalg.solve(J, -F)
            except np.linalg.LinAlgError:
                return None
            if not np.all(np.isfinite(d)):
                return None
            X, Y, w = X + d[0], Y + d[1], w + d[2] * wref
            v = v + d[3 : 3 + N] + 1j * d[3 + N :]
            if np.max(np.abs(d)) < NEWTON_STEP_TOL:
                break
        else:
            return None
        x, y = self.plane.from_box(X, Y)
        try:
            A = self.plane.state_matrix(float(x), float(y))
        except ValueError:  # outside the model's physical range
            return None
        res = np.linalg.norm((A - 1j * w * np.eye(N)) @ v) / (scale * np.linalg.norm(v))
        if not res <= CURVE_RESIDUAL_TOL:
            return None
        return Point(float(X), float(Y), float(w), v, A)

    def _system(self, R, Bs, cols, c, v, wref):
        """Real Jacobian and residual of the crossing equations (``2N + 2`` rows) in the
        unknowns ``(X, Y, omega / wref, Re v, Im v)``."""
        N = self.N
        J = np.zeros((2 * N + 2, 2 * N + 3))
        J[:N, 0], J[N : 2 * N, 0] = cols[:, 0].real, cols[:, 0].imag
        J[:N, 1], J[N : 2 * N, 1] = cols[:, 1].real, cols[:, 1].imag
        J[:N, 2], J[N : 2 * N, 2] = (cols[:, 2] * wref).real, (cols[:, 2] * wref).imag
        J[:N, 3 : 3 + N], J[:N, 3 + N :] = Bs.real, -Bs.imag
        J[N : 2 * N, 3 : 3 + N], J[N : 2 * N, 3 + N :] = Bs.imag, Bs.real
        cc = c.conj()  # c^H v = cc . v
        J[2 * N, 3 : 3 + N], J[2 * N, 3 + N :] = cc.real, -cc.imag
        J[2 * N + 1, 3 : 3 + N], J[2 * N + 1, 3 + N :] = cc.imag, cc.real
        g = cc @ v - 1
        F = np.concatenate([R.real, R.imag, [g.real, g.imag]])
        return J, F

    def tangent(self, z: Point, c, scale, wref, orient=None) -> np.ndarray | None:
        """Unit tangent (in the plane) of the curve at the solved point ``z``, oriented along
        ``orient`` (a previous tangent) when given."""
        _, R, Bs, cols = self._residual_jacobian(z.X, z.Y, z.omega, z.v, scale)
        J, _ = self._system(R, Bs, cols, c, z.v, wref)
        try:
            _, sv, Vh = np.linalg.svd(J)
        except np.linalg.LinAlgError:
            return None
        t = Vh[-1]
        norm = math.hypot(t[0], t[1])
        if not norm > 1e-12:
            return None  # the curve does not move in the plane here
        t = t / norm
        if orient is not None and t[:2] @ orient[:2] < 0:
            t = -t
        return t

    # --- continuation ---------------------------------------------------------------
    def seed(self, x: float, y: float, omega: float, axis: int) -> Point | None:
        """The point of the crossing set at a certified crossing ``(x, y, omega)`` of a
        line of fixed ``x`` (``axis=0``) or fixed ``y`` (``axis=1``), solved on that line."""
        p = self.plane
        A = p.state_matrix(x, y)
        U, _, Vh = np.linalg.svd(A - 1j * omega * np.eye(self.N))
        v = Vh[-1].conj()
        v = v / np.linalg.norm(v)
        X, Y = p.to_box(x, y)
        z = Point(float(X), float(Y), float(omega), v, A)
        scale, wref = self._scales(A, omega)
        return self.correct(z, v, (axis, float((X, Y)[axis])), scale, wref)

    @staticmethod
    def _scales(A, omega):
        scale = max(float(np.abs(A).max()), abs(omega), 1e-300)
        wref = max(abs(omega), math.sqrt(float(np.abs(A).max())), 1.0)
        return scale, wref

    def trace(self, start: Point) -> Curve:
        """The whole component through ``start``: both directions until the curve leaves the
        box or closes on itself."""
        scale, wref = self._scales(start.A, start.omega)
        c0 = start.v / np.vdot(start.v, start.v)  # c^H v = 1
        t0 = self.tangent(start, c0, scale, wref)
        curve = Curve()
        if t0 is None:
            curve.points = [start]
            curve.ends = ("lost", "lost")
            return curve
        start.t = t0
        halves, ends = [], []
        for sign in (1.0, -1.0):
            pts, hits, end = self._march(start, sign * t0, scale, wref)
            halves.append((pts, hits))
            ends.append(end)
            if end == "closed":
                break
        fwd_pts, fwd_hits = halves[0]
        if ends[0] == "closed":
            curve.points = [start] + fwd_pts + [start]
            curve.closed = True
            curve.hits = fwd_hits
            curve.ends = ("closed", "closed")
            return curve
        back_pts, back_hits = halves[1]
        curve.points = _distinct(back_pts[::-1] + [start] + fwd_pts)
        curve.hits = back_hits + fwd_hits
        curve.ends = (ends[1], ends[0])
        return curve

    def _inside(self, X, Y, tol=1e-12):
        return -tol <= X <= 1 + tol and -tol <= Y <= 1 + tol

    def _march(self, start: Point, t: np.ndarray, scale, wref):
        """Points from ``start`` along ``t`` (``start`` excluded), the hits, how it ended."""
        pts, hits = [], []
        z, h = dataclasses.replace(start, t=t), STEP_MAX / 4  # its tangent along this way
        zt = t
        travelled = 0.0
        while len(pts) < MAX_POINTS:
            c = z.v / np.vdot(z.v, z.v)
            p0 = np.array([z.X + h * zt[0], z.Y + h * zt[1]])
            if not self._inside(*p0, tol=0.0):  # the step would leave the box
                exit_hit = self._exit(z, zt, c, scale, wref)
                if exit_hit is not None:
                    for hh in self._hits(z, exit_hit.point, c, scale, wref):
                        if not self._is_edge(hh):  # lines passed on the way to the edge
                            pts.append(hh.point)
                            hits.append(hh)
                    pts.append(exit_hit.point)
                    hits.append(exit_hit)
                    return pts, hits, "edge"
            guess = Point(p0[0], p0[1], z.omega + h * zt[2] * wref,
                          z.v + h * (zt[3 : 3 + self.N] + 1j * zt[3 + self.N :]), z.A)
            new = self.correct(guess, c, ("arc", p0, zt), scale, wref)
            tn = None if new is None else self.tangent(new, c, scale, wref, orient=zt)
            if tn is not None and tn[:2] @ zt[:2] < math.cos(math.radians(TURN_MAX_DEG)):
                tn = None  # turned too far: smaller step
            if tn is None:
                h /= 2
                if h < STEP_MIN:
                    return pts, hits, "lost"
                continue
            new.t = tn
            step_hits = self._hits(z, new, c, scale, wref)
            # leaving the box: end at the first edge passed
            edge = [hh for hh in step_hits if self._is_edge(hh)]
            if edge or not self._inside(new.X, new.Y):
                if edge:
                    first = edge[0]
                    keep = [hh for hh in step_hits if hh.s <= first.s]
                    for hh in keep:
                        pts.append(hh.point)
                        hits.append(hh)
                    return pts, hits, "edge"
                return pts, hits, "lost"  # outside without an edge point solved
            for hh in step_hits:
                pts.append(hh.point)
                hits.append(hh)
            length = math.hypot(new.X - z.X, new.Y - z.Y)
            travelled += length
            # closing on itself: the step passes the start again (same frequency, same way)
            if (travelled > 3 * length and tn[:2] @ t[:2] > 0.5
                    and self._passes(z, new, start, wref)):
                return pts, hits, "closed"
            pts.append(new)
            z, zt = new, tn
            h = min(STEP_MAX, h * 1.5)
        return pts, hits, "lost"

    def _exit(self, z: Point, zt, c, scale, wref) -> Hit | None:
        """The point where the curve from ``z`` along ``zt`` meets the first box edge it
        heads for, solved on that edge (``None`` when it does not converge there)."""
        best = None
        for axis in (0, 1):
            d = zt[axis]
            if d == 0:
                continue
            edge = 1.0 if d > 0 else 0.0
            h = (edge - (z.X, z.Y)[axis]) / d
            if h >= 0 and (best is None or h < best[0]):
                best = (h, axis, edge)
        if best is None:
            return None
        h, axis, edge = best
        guess = Point(z.X + h * zt[0], z.Y + h * zt[1], z.omega + h * zt[2] * wref,
                      z.v + h * (zt[3 : 3 + self.N] + 1j * zt[3 + self.N :]), z.A)
        pt = self.correct(guess, c, (axis, edge), scale, wref)
        if pt is None or math.hypot(pt.X - z.X, pt.Y - z.Y) > 2 * STEP_MAX:
            return None
        pt.t = self.tangent(pt, c, scale, wref, orient=zt)
        if pt.t is None:
            pt.t = zt
        line = int(np.argmin(np.abs(self.lines[axis] - edge)))
        return Hit(axis, line, pt, 1.0)

    def _is_edge(self, hit) -> bool:
        v = self.lines[hit.axis][hit.line]
        return v <= 0.0 or v >= 1.0

    def _passes(self, a: Point, b: Point, start: Point, wref) -> bool:
        """True when the segment ``a -> b`` passes within a step of ``start`` at a frequency
        near its own (the curve has come round)."""
        pa, pb, ps = (np.array([q.X, q.Y]) for q in (a, b, start))
        d = pb - pa
        u = np.clip((ps - pa) @ d / max(d @ d, 1e-300), 0.0, 1.0)
        near = np.linalg.norm(pa + u * d - ps) <= 0.5 * max(np.linalg.norm(d), 1e-9)
        return bool(near and abs(a.omega + u * (b.omega - a.omega) - start.omega)
                    <= 1e-3 * wref)

    def _hits(self, a: Point, b: Point, c, scale, wref) -> list:
        """The points where the step ``a -> b`` passes a scan line, in order along it."""
        L = math.hypot(b.X - a.X, b.Y - a.Y)
        s = np.linspace(0.0, 1.0, SUBSAMPLES + 1)
        h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
        h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
        out = []
        for axis in (0, 1):
            qa, qb = (a.X, b.X) if axis == 0 else (a.Y, b.Y)
            ta, tb = a.t[axis] * L, b.t[axis] * L
            q = h00 * qa + h10 * ta + h01 * qb + h11 * tb
            q[0], q[-1] = qa, qb
            for k, line in enumerate(self.lines[axis]):
                f = q - line
                if abs(qa - line) <= 1e-12:  # the step starts on the line: a hit of the
                    f[0] = 0.0                  # step before (or the seed)
                idx = np.flatnonzero((f[:-1] < 0) & (f[1:] >= 0) | (f[:-1] > 0) & (f[1:] <= 0))
                for i in idx:
                    if i == 0 and f[0] == 0.0:
                        continue
                    frac = s[i] + (s[i + 1] - s[i]) * f[i] / (f[i] - f[i + 1])
                    guess = _interpolate(a, b, frac)
                    if axis == 0:
                        guess.X = float(line)
                    else:
                        guess.Y = float(line)
                    pt = self.correct(guess, c, (axis, float(line)), scale, wref)
                    if pt is None:
                        continue
                    pt.t = self.tangent(pt, c, scale, wref, orient=a.t)
                    if pt.t is None:
                        pt.t = a.t
                    out.append(Hit(axis, k, pt, float(frac)))
        out.sort(key=lambda hh: hh.s)
        return out


def _distinct(points: list) -> list:
    """``points`` without a point equal to the one before (a seed on a box edge is also the
    exit point of the way out of the box)."""
    out = points[:1]
    for p in points[1:]:
        q = out[-1]
        if max(abs(p.X - q.X), abs(p.Y - q.Y)) > 1e-13 or abs(p.omega - q.omega) > 1e-13 * (
                1 + abs(q.omega)):
            out.append(p)
    return out


def _interpolate(a: Point, b: Point, frac: float) -> Point:
    return Point(a.X + frac * (b.X - a.X), a.Y + frac * (b.Y - a.Y),
                 a.omega + frac * (b.omega - a.omega), a.v + frac * (b.v - a.v), a.A)
