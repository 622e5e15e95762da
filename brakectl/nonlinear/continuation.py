"""Pseudo-arclength continuation of a branch of cycles from a Hopf point, in the speed.

The first cycle is the normal form's (:mod:`brakectl.nonlinear.lyapunov`): ``x = 2 Re(z q
e^{2 pi i tau})`` at a speed ``1e-3`` of the range beyond the Hopf point on the side where
small cycles exist (closer, down to ``1e-8``, where the corrected cycle is not the normal
form's: its validity can be small when the fold is near), corrected by Newton on the
hyperplane through it normal to its offset from the Hopf point (so that it cannot fall back
onto the equilibrium; the speed moves freely). From there each step predicts along the
unit tangent ``t`` of the branch in the scaled unknowns (inner product: the mean square of
the scaled node states plus the squares of the scaled period and speed) and corrects by
Newton on the collocation equations plus ``<t, y - y_pred> = 0``; the step grows by 1.5 after
a quick correction and halves after a failed one. The tangent solves ``[G_y; t_prev] t = [0;
1]``. A fold is where the speed component of the tangent changes sign; it is located by
bisecting the step along the earlier point's tangent (each trial a corrected point). Each
cycle's Floquet multipliers are the eigenvalues of its monodromy matrix (the collocated
variational equation, :meth:`~brakectl.nonlinear.collocation.Collocation.monodromy`); the
trivial multiplier (the one nearest 1) is dropped, and a cycle is stable when every other
one lies inside the unit circle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

NEWTON_TOL = 1e-10
"""Newton stops when the largest scaled update is below this (scaled unknowns are O(1))."""
NEWTON_ITERATIONS = 8
ORDERING = "NATURAL"
"""SuperLU's column ordering: the collocation matrix is block-banded with a border (the
periodic wrap, the period and speed columns, the phase and arclength rows), so its own order
fills in little; it factors faster than COLAMD's (analyses/README.md)."""
FIRST_OFFSETS = (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8)
"""Distances from the Hopf point (fractions of the speed range) tried for the first cycle,
until the corrected cycle is the normal form's (speed within 10 % of the offset, amplitude
within 25 %)."""


@dataclass
class RawBranch:
    """What the continuation found along one branch (plain lists; the result freezes them)."""

    hopf_index: int
    speed: list = field(default_factory=list)
    period: list = field(default_factory=list)
    amplitude: list = field(default_factory=list)
    stable: list = field(default_factory=list)
    max_floquet_exponent: list = field(default_factory=list)
    multipliers: list = field(default_factory=list)
    folds: list = field(default_factory=list)   # (speed, amplitude per DOF, after cycle)
    end: str = ""
    cycles: list = field(default_factory=list)  # (physical node states (N, nodes), T, s)


class Branch:
    """The state of one continuation (scales, reference, the CasADi problem)."""

    def __init__(self, coll, hopf, speed_range, n: int, z_start: float | None = None):
        self.coll, self.hopf, self.n = coll, hopf, n
        lo, hi = speed_range
        self.lo, self.hi = lo, hi
        self.W = hi - lo
        om = hopf.omega
        if z_start is None:
            l1 = hopf.lyapunov_coefficient
            self.side = -math.copysign(1.0, l1)
            z_ref = math.sqrt(abs(hopf.growth_slope) * 0.1 * self.W / (om * abs(l1)))
        else:  # a model-given start (a nonsmooth model: no normal form)
            self.side, z_ref = 1.0, 10.0 * z_start
        q = hopf.eigenvector
        a_ref = 2 * z_ref * float(np.max(np.abs(q[:n])))
        self.S = np.concatenate([np.full(n, a_ref), np.full(n, om * a_ref)])
        self.T0 = 2 * math.pi / om
        self.s0 = hopf.speed
        nodes = coll.m * (coll.d + 1)
        self.w = np.concatenate([np.full(coll.N * nodes, 1.0 / nodes), [1.0, 1.0]])
        self.nodes = nodes

    def params(self, y) -> np.ndarray:
        """The phase reference of the cycle ``y``: its scaled derivative at the collocation
        points."""
        return self.coll.reference_derivative(self.coll.nodes(y))

    @property
    def scales(self):
        return (self.S, self.T0, self.s0, self.W)

    def guess(self, s: float, z: float | None = None) -> np.ndarray:
        """The normal form's cycle at speed ``s`` (or the linear mode with ``|z| = z``) as
        scaled unknowns."""
        c = self.coll
        if z is None:
            z = math.sqrt(max(float(self.hopf.squared_amplitude(s)), 0.0))
        t = (np.arange(c.m)[:, None] + c.tau[None, :]).ravel() / c.m
        x = 2 * np.real(z * self.hopf.eigenvector[:, None] * np.exp(2j * np.pi * t)[None, :])
        return c.pack(x / self.S[:, None], 1.0, (s - self.s0) / self.W)

    def newton(self, y_pred, a, p):
        """Corrected unknowns of ``G(y) = 0, <a, y - y_pred> = 0``, or ``None``; the
        iterations used; the LU factors of the last ``[G_y; a^T]`` (at the solution to
        within the last update: the tangent's matrix when ``a = w t``)."""
        import scipy.sparse.linalg as sla

        y = y_pred.copy()
        lu = None
        for it in range(1, NEWTON_ITERATIONS + 1):
            r = self.coll.residual(y, self.scales, p)
            try:
                lu = sla.splu(self.coll.augmented(y, self.scales, p, a), permc_spec=ORDERING)
            except RuntimeError:
                return None, it, None
            dy = lu.solve(-np.concatenate([r, [a @ (y - y_pred)]]))
            if not np.all(np.isfinite(dy)):
                return None, it, None
            y = y + dy
            if np.max(np.abs(dy)) < NEWTON_TOL:
                return y, it, lu
        return None, NEWTON_ITERATIONS, None

    def tangent(self, y, p, t_prev, lu=None) -> np.ndarray:
        """Unit tangent at ``y``, oriented along ``t_prev`` (``lu``: factors of ``[G_y(y);
        (w t_prev)^T]`` if known)."""
        import scipy.sparse.linalg as sla

        if lu is None:
            lu = sla.splu(self.coll.augmented(y, self.scales, p, self.w * t_prev),
                           permc_spec=ORDERING)
        rhs = np.zeros(self.coll.size)
        rhs[-1] = 1.0
        t = lu.solve(rhs)
        return t / math.sqrt(t @ (self.w * t))

    def record(self, out: RawBranch, y, speed: float | None = None) -> None:
        """Append the cycle ``y`` (``speed``: its exact speed when it was fixed, else read
        from ``y``)."""
        c = self.coll
        X = c.nodes(y)
        T = self.T0 * y[-2]
        s = self.s0 + self.W * y[-1] if speed is None else speed
        amp = c.half_range(X, range(self.n)) * self.S[: self.n]
        Phi = c.monodromy(X, T, s, self.S)
        mu = np.linalg.eigvals(Phi)
        mu = np.delete(mu, int(np.argmin(np.abs(mu - 1.0))))
        exps = np.log(np.abs(mu)) / T if mu.size else np.array([-np.inf])
        out.speed.append(s)
        out.period.append(T)
        out.amplitude.append(amp)
        out.max_floquet_exponent.append(float(np.max(exps)))
        out.stable.append(bool(np.max(exps) < 0))
        out.multipliers.append(mu)
        out.cycles.append((self.S[:, None] * X, T, s))

    def land_on_end(self, out: RawBranch, y, y_out) -> bool:
        """Record the cycle at the end of the speed range that the step from ``y`` (inside)
        to ``y_out`` (beyond it) crossed: Newton with the speed fixed at the end (the extra
        row picks the speed unknown), from the point of the chord at that speed. False (and
        nothing recorded) when it does not converge, e.g. at a fold right on the end."""
        s_in, s_out = (self.s0 + self.W * v[-1] for v in (y, y_out))
        end = self.hi if s_out > self.hi else self.lo
        if s_in == end:
            return False
        u = (end - s_in) / (s_out - s_in)
        y_pred = y + u * (y_out - y)
        y_pred[-1] = (end - self.s0) / self.W
        a = np.zeros(self.coll.size)
        a[-1] = 1.0
        y_end, _, _ = self.newton(y_pred, a, self.params(y))
        if y_end is None:
            return False
        self.record(out, y_end, speed=end)
        return True

    def amplitude_of(self, y) -> np.ndarray:
        return self.coll.half_range(self.coll.nodes(y), range(self.n)) * self.S[: self.n]

    def locate_fold(self, y, t, h, ts_a, ts_b) -> np.ndarray | None:
        """The fold between ``y`` and ``y + h t`` (along ``t``): the root of the speed
        component of the tangent in the step (regula falsi, Illinois variant; ``ts_a``,
        ``ts_b`` its values at the two ends)."""
        a, b, fa, fb = 0.0, h, ts_a, ts_b
        best, side = None, 0
        p = self.params(y)
        for _ in range(30):
            mid = (a * fb - b * fa) / (fb - fa)
            ym, _, lu = self.newton(y + mid * t, self.w * t, p)
            if ym is None:
                return best
            fm = self.tangent(ym, p, t, lu)[-1]
            best = ym
            if abs(fm) < 1e-10 or b - a < 1e-12 * h:
                break
            if math.copysign(1.0, fm) == math.copysign(1.0, fa):
                a, fa = mid, fm
                if side == -1:
                    fb /= 2
                side = -1
            else:
                b, fb = mid, fm
                if side == 1:
                    fa /= 2
                side = 1
        return best


def continue_branch(coll, hopf, index: int, speed_range, n: int, *, points: int = 100,
                    step: float = 0.02, max_step: float = 0.2,
                    start_amplitude: float | None = None) -> RawBranch:
    """The branch of cycles from ``hopf`` (see the module documentation).

    ``start_amplitude``: for a Hopf point without a usable normal form (``l1`` NaN or 0, a
    nonsmooth model), ``|z|`` of the first guess ``2 Re(z q e^{i w t})`` at the critical speed
    (the model's ``start_amplitude(hopf)``, e.g. just beyond lift-off); the first cycle is
    then accepted when it converges with its amplitude within a factor 2 of the guess's.

    It ends when ``points`` cycles are found, the speed leaves ``speed_range`` (the last
    cycle is then the one exactly on the range's end, by Newton with the speed fixed), the
    amplitude returns to zero (another Hopf point), the period exceeds 20 times the Hopf
    period, or the step falls below ``1e-6`` (``RawBranch.end`` says which).
    """
    out = RawBranch(index)
    smooth_start = math.isfinite(hopf.lyapunov_coefficient) and hopf.lyapunov_coefficient != 0
    if not smooth_start and start_amplitude is None:
        out.end = "degenerate Hopf point: no normal-form start"
        return out
    br = Branch(coll, hopf, speed_range, n, None if smooth_start else start_amplitude)
    hopf_point = coll.pack(np.zeros((coll.N, br.nodes)), 1.0, 0.0)
    for frac in FIRST_OFFSETS if smooth_start else (0.0,):
        s1 = hopf.speed + br.side * frac * br.W
        if not br.lo <= s1 <= br.hi:  # a Hopf point at the range's end: start closer
            continue
        y0 = br.guess(s1) if smooth_start else br.guess(s1, start_amplitude)
        # corrected on the hyperplane through the guess normal to its offset from the Hopf
        # point (the equilibrium, X = 0, is not on it); the speed moves freely
        d0 = y0 - hopf_point
        y, _, _ = br.newton(y0, br.w * d0, br.params(y0))
        if y is None:
            continue
        a0, a1 = float(np.max(br.amplitude_of(y0))), float(np.max(br.amplitude_of(y)))
        s_new = br.s0 + br.W * y[-1]
        if not smooth_start and 0.5 < a1 / a0 < 2.0:
            break
        # the normal form holds: speed and amplitude close to the guess's
        if abs(s_new - s1) < 0.1 * abs(s1 - hopf.speed) and 0.8 < a1 / a0 < 1.25:
            break
    else:
        out.end = "the first cycle near the Hopf point did not converge"
        return out
    step = min(step, 0.2 * math.sqrt(d0 @ (br.w * d0)))
    p = br.params(y)
    try:
        t = br.tangent(y, p, d0)
    except RuntimeError:  # SuperLU: a singular Jacobian at the first cycle
        out.end = "singular collocation Jacobian at the first cycle"
        return out
    br.record(out, y)
    h = step
    a_first = float(np.max(out.amplitude[0]))
    while len(out.speed) < points:
        y_new, it, lu = br.newton(y + h * t, br.w * t, p)
        if y_new is None:
            h /= 2
            if h < 1e-6:
                out.end = "step too small"
                break
            continue
        s_new = br.s0 + br.W * y_new[-1]
        if not br.lo <= s_new <= br.hi:
            # the step left the range: a last cycle exactly on its end
            out.end = ("speed range" if br.land_on_end(out, y, y_new)
                       else "speed range (no cycle converged on its end)")
            break
        p_new = br.params(y_new)
        t_new = br.tangent(y_new, p_new, t, lu)
        # (a vertical stretch, a model linear up to an amplitude, has t_s = 0 to rounding)
        if (math.copysign(1.0, t_new[-1]) != math.copysign(1.0, t[-1])
                and max(abs(t_new[-1]), abs(t[-1])) > 1e-8):
            yf = br.locate_fold(y, t, h, t[-1], t_new[-1])
            if yf is not None:
                out.folds.append((br.s0 + br.W * yf[-1], br.amplitude_of(yf),
                                  len(out.speed) - 1))
        y, t, p = y_new, t_new, p_new
        br.record(out, y)
        if float(np.max(out.amplitude[-1])) < 0.5 * a_first and len(out.speed) > 2:
            out.end = "amplitude back to zero (another Hopf point)"
            break
        if out.period[-1] > 20 * br.T0:
            out.end = "period beyond 20 Hopf periods"
            break
        if it <= 3:
            h = min(1.5 * h, max_step)
    else:
        out.end = "points"
    return out
