"""Limit cycles of a nonlinear model: Hopf points, branches of cycles over the speed, folds.

The front door :func:`limit_cycles` takes any
:class:`~brakectl.models.contract.NonlinearModel` (today: a model file with cubic springs),
finds the Hopf points (:mod:`brakectl.nonlinear.lyapunov`) and continues a branch of cycles
from each (:mod:`brakectl.nonlinear.continuation` on :mod:`brakectl.nonlinear.collocation`).
What is computed and what is verified: ``docs/nonlinear.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from brakectl.nonlinear.lyapunov import SUBCRITICAL, SUPERCRITICAL, Hopf, checked_model
from brakectl.results import count, describe_model, finite_or_none


@dataclass(frozen=True, eq=False)
class CycleBranch:
    """One branch of cycles, from its Hopf point, in the order of the continuation.

    Attributes
    ----------
    hopf : Hopf
        The Hopf point the branch starts from.
    speed, period : ndarray (k,)
        Speed (rad/s) and period (s) of each cycle.
    amplitude : ndarray (k, n)
        Half the peak-to-peak excursion of each DOF over one period, in the DOF's unit
        (the model's ``dof_units`` where it has them, e.g. rad for the brake's tilts; a
        model file's DOFs are in the units of its matrices).
    stable : ndarray of bool (k,)
        Every Floquet multiplier but the trivial one inside the unit circle.
    max_floquet_exponent : ndarray (k,)
        Largest ``log|mu| / period`` (1/s) over the non-trivial multipliers.
    multipliers : tuple of ndarray
        The non-trivial Floquet multipliers of each cycle.
    orbits : ndarray (k, 2n, samples)
        Each cycle's states ``[q; q']`` at ``samples`` equal time steps over one period,
        from the phase the continuation fixed.
    dofs : tuple of str
    end : str
        Why the continuation stopped (``"speed range"``, ``"points"``, ...).
    lift_off : ndarray of bool (k, points) or None
        For a model with unilateral contact (:class:`~brakectl.models.contact.LiftOffBrake`):
        whether each contact point lifts off somewhere on each cycle (its normal force
        reaches zero); ``None`` for a smooth model.
    """

    hopf: Hopf
    speed: np.ndarray
    period: np.ndarray
    amplitude: np.ndarray
    stable: np.ndarray
    max_floquet_exponent: np.ndarray
    multipliers: tuple = field(repr=False)
    orbits: np.ndarray = field(repr=False)
    dofs: tuple[str, ...] = ()
    end: str = ""
    lift_off: np.ndarray | None = None

    def __len__(self) -> int:
        return int(self.speed.size)

    def orbit(self, index: int) -> tuple[np.ndarray, np.ndarray]:
        """``(time, states)`` of cycle ``index`` over one period (``states``: (2n, samples))."""
        x = self.orbits[index]
        return np.arange(x.shape[1]) * self.period[index] / x.shape[1], x

    def to_dict(self) -> dict:
        return {"points": [
            {"speed": float(self.speed[i]), "period": float(self.period[i]),
             "amplitude": {d: float(a) for d, a in zip(self.dofs, self.amplitude[i],
                                                       strict=True)},
             "stable": bool(self.stable[i]),
             "max_floquet_exponent": finite_or_none(self.max_floquet_exponent[i]),
             **({} if self.lift_off is None else
                {"lift_off": [bool(x) for x in self.lift_off[i]]})}
            for i in range(len(self))]}


@dataclass(frozen=True)
class Fold:
    """A fold (saddle-node of cycles) on a branch: where the branch turns back in speed.

    Attributes
    ----------
    speed : float
        Speed of the fold (rad/s).
    amplitude : dict of str to float
        Amplitude of each DOF there.
    branch : int
        Index of its branch in :attr:`LimitCycles.branches`.
    after : int
        Index of the branch's cycle before the fold (the fold lies between it and the next).
    """

    speed: float
    amplitude: dict
    branch: int
    after: int = -1

    def to_dict(self) -> dict:
        return {"speed": self.speed, "amplitude": dict(self.amplitude)}


@dataclass(frozen=True, eq=False)
class LimitCycles:
    """Hopf points, branches of cycles and their folds over a speed range.

    Attributes
    ----------
    model : NonlinearModel
    speed_range : (float, float)
    hopf : tuple of Hopf
        Each destabilising crossing with its first Lyapunov coefficient and kind.
    branches : tuple of CycleBranch
        One per Hopf point (empty for a degenerate one).
    folds : tuple of Fold

    Examples
    --------
    >>> import numpy as np, brakectl
    >>> from brakectl.models.cubic import CubicSpring, NonlinearFamily
    >>> lin = brakectl.SpeedFamily.from_terms({"M": np.eye(2), "C0": 0.02 * np.eye(2),
    ...     "C1": 0.2 * np.eye(2), "K0": np.array([[1.0, 0.1], [-0.1, 1.1]])})
    >>> lc = brakectl.limit_cycles(NonlinearFamily(lin, (CubicSpring(1, None, 1.0),)),
    ...                            (1.0, 30.0), points=20)
    >>> lc.hopf[0].kind, bool(lc.branches[0].stable[0])
    ('supercritical', True)
    """

    model: object
    speed_range: tuple[float, float]
    hopf: tuple[Hopf, ...]
    branches: tuple[CycleBranch, ...]
    folds: tuple[Fold, ...]

    @property
    def dofs(self) -> tuple[str, ...]:
        return tuple(self.model.dofs)

    def __repr__(self) -> str:
        return (f"LimitCycles({count(len(self.hopf), 'Hopf point')}, "
                f"{count(sum(len(b) for b in self.branches), 'cycle')}, "
                f"{count(len(self.folds), 'fold')}, model={describe_model(self.model)})")

    @property
    def summary(self) -> str:
        """One sentence per Hopf point an engineer can act on."""
        if not self.hopf:
            lo, hi = self.speed_range
            return f"no Hopf point in {lo:g}..{hi:g} rad/s: no squeal onset, no limit cycle"
        out = []
        for i, h in enumerate(self.hopf):
            folds = [f for f in self.folds if f.branch == i]
            b = self.branches[i] if i < len(self.branches) else None
            if b is not None and b.lift_off is not None:
                out.append(_lift_off_sentence(self.model, h, b))
            elif h.kind == SUBCRITICAL and folds:
                low = min(f.speed for f in folds)
                t_low, t_crit = speed_pair(low, h.speed)
                out.append(f"squeal, once started, persists down to {t_low} rad/s, "
                           f"{100 * (h.speed - low) / h.speed:.3g} % below the certified "
                           f"critical speed {t_crit} rad/s (subcritical onset, "
                           f"{h.frequency_hz:.4g} Hz)")
            elif h.kind == SUBCRITICAL and len(self.branches[i]):
                low = float(self.branches[i].speed.min())
                t_low, t_crit = speed_pair(low, h.speed)
                out.append(f"the onset at {t_crit} rad/s ({h.frequency_hz:.4g} Hz) is "
                           f"subcritical: its unstable cycles reach down to {t_low} rad/s "
                           f"({100 * (h.speed - low) / h.speed:.3g} % below) without a fold "
                           "in the range, so below the critical speed a disturbance of their "
                           "size can start squeal")
            elif h.kind == SUBCRITICAL:
                out.append(f"the onset at {h.speed:.4g} rad/s ({h.frequency_hz:.4g} Hz) is "
                           "subcritical: squeal started by a disturbance may persist below "
                           "the critical speed (no branch of cycles was computed)")
            elif h.kind == SUPERCRITICAL:
                out.append(f"the onset at {h.speed:.4g} rad/s ({h.frequency_hz:.4g} Hz) is "
                           "supercritical: amplitude grows as sqrt(speed - critical speed)")
            else:
                out.append(f"the onset at {h.speed:.4g} rad/s is degenerate (l1 = 0): the "
                           "cubic terms do not decide its kind")
        return "; ".join(out)

    def to_dict(self) -> dict:
        """The JSON of the issue: ``{"hopf": [...], "branches": [{"points": [...]}],
        "folds": [...]}`` plus ``speed_range`` and ``summary``."""
        return {"hopf": [h.to_dict() for h in self.hopf],
                "branches": [b.to_dict() for b in self.branches],
                "folds": [f.to_dict() for f in self.folds],
                "speed_range": [float(x) for x in self.speed_range],
                "summary": self.summary}

    def to_csv(self, path: str | Path) -> None:
        """One row per cycle (docs/results.md): ``branch, speed_rad_s, period_s, stable,
        max_floquet_exponent_1_s``, then ``amplitude_<dof>`` per DOF (in the DOF's unit:
        a model file does not name it), and for the brake with pad lift-off
        ``lift_off_<point>`` per contact point."""
        from brakectl.results import column, write_csv

        points = [p.name for p in getattr(self.model, "points", ())]
        header = ["branch", column("speed", "rad/s"), column("period", "s"), "stable",
                  column("max_floquet_exponent", "1/s"), *(f"amplitude_{d}" for d in self.dofs),
                  *(f"lift_off_{p}" for p in points)]
        write_csv(path, header, [
            [k, float(b.speed[i]), float(b.period[i]), bool(b.stable[i]),
             float(b.max_floquet_exponent[i]), *(float(a) for a in b.amplitude[i]),
             *(bool(x) for x in (b.lift_off[i] if points else ()))]
            for k, b in enumerate(self.branches) for i in range(len(b))])

    def plot(self, ax=None, *, dof: str | None = None):
        """Bifurcation diagram: amplitude of ``dof`` (default: the largest) over the speed,
        stable cycles solid, unstable dashed, Hopf points and folds marked."""
        from brakectl.plot.cycles import plot_limit_cycles

        return plot_limit_cycles(self, ax=ax, dof=dof)


def speed_pair(a: float, b: float) -> tuple[str, str]:
    """``a`` and ``b`` printed with the same decimals: at least 4 significant digits of the
    larger, and one decimal beyond the first where they differ (at most 17 significant), so
    that two close speeds do not print alike.

    >>> speed_pair(11.830957708692, 11.832159566199)
    ('11.8310', '11.8322')
    >>> speed_pair(6.1, 6.658)
    ('6.100', '6.658')
    """
    if not (math.isfinite(a) and math.isfinite(b)) or max(abs(a), abs(b)) == 0:
        return f"{a:.4g}", f"{b:.4g}"
    lead = math.floor(math.log10(max(abs(a), abs(b))))
    decimals = 3 - lead
    if a != b:
        decimals = max(decimals, 1 - math.floor(math.log10(abs(a - b))))
    decimals = max(0, min(decimals, 16 - lead))
    return f"{a:.{decimals}f}", f"{b:.{decimals}f}"


def _lift_off_sentence(model, h, b) -> str:
    """The engineer's sentence for a branch of a model with unilateral contact."""
    a = float(model.lift_off_amplitude(h)[0])
    lifted = np.any(b.lift_off, axis=1) if len(b) else np.zeros(0, bool)
    head = (f"pads lift off from a {b.dofs[0]} amplitude of {a:.3g} at the critical speed "
            f"{h.speed:.4g} rad/s ({h.frequency_hz:.4g} Hz); ")
    if not np.any(lifted):
        return head + "no cycle with lift-off was computed (the branch ended: " + b.end + ")"
    s = b.speed[lifted]
    if h.kind == SUBCRITICAL:
        low = float(s.min())
        return head + (f"squeal, once started, persists down to {speed_pair(low, h.speed)[0]}"
                       " rad/s, "
                       f"{100 * (h.speed - low) / h.speed:.3g} % below the certified critical "
                       "speed (subcritical through the lift-off: unstable cycles; the lowest "
                       f"speed of the {int(lifted.sum())} computed cycles with lift-off, up "
                       f"to a {b.dofs[0]} amplitude of {float(b.amplitude[lifted, 0].max()):.3g})")
    return head + ("the onset is supercritical through the lift-off: above the critical "
                   f"speed the cycles with lift-off reach {float(s.max()):.4g} rad/s")


def _neutral_linear_stretch(model, raw) -> None:
    """A cycle of a nonsmooth model on which no contact point switches lies on the linear
    stretch of the branch (a member of the critical mode's family of cycles at the
    crossing): neutrally stable, not marked stable."""
    n = len(model.dofs)
    for i, (X, _, _) in enumerate(raw.cycles):
        if np.min(model.normal_force_values(X[:n], X[n:])) > 0.0:
            raw.stable[i] = False


def _piecewise_floquet(model, F, coll, raw) -> None:
    """Floquet multipliers of the cycles of a piecewise-linear model (pad lift-off) from the
    exact product of its pieces' transition matrices, replacing the collocated monodromy
    (first-order accurate at the switches: 1e-3 on multipliers within 2e-4 of 1).

    Between switches (sign changes of ``model.events``, located on the cycle by linear
    interpolation of the normal forces between 32 samples per mesh interval) the Jacobian
    ``F_x`` is constant; the field is continuous across a switch, so the monodromy is
    ``prod_j expm(F_x(piece j) dt_j)`` with no saltation matrix."""
    import casadi as ca
    from scipy.linalg import expm

    N = F.size1_in(0)
    n = N // 2
    x, s = ca.SX.sym("x", N), ca.SX.sym("s")
    J = ca.Function("J", [x, s], [ca.jacobian(F(x, s), x)])
    for i, (X, T, spd) in enumerate(raw.cycles):
        D = coll.dense_states(X, 32)                       # (N, S) at tau = j / S
        S = D.shape[1]
        Nf = model.normal_force_values(D[:n], D[n:])      # (points, S)
        taus = [0.0]
        for row in Nf:
            nxt = np.roll(row, -1)
            for j in np.flatnonzero(np.sign(row) != np.sign(nxt)):
                taus.append((j + row[j] / (row[j] - nxt[j])) / S)
        taus = np.unique(np.clip(taus + [1.0], 0.0, 1.0))
        Phi = np.eye(N)
        for a, b in zip(taus[:-1], taus[1:], strict=True):
            if b - a <= 0:
                continue
            u = 0.5 * (a + b) * S
            j0 = int(np.floor(u)) % S
            w = u - np.floor(u)
            xm = (1 - w) * D[:, j0] + w * D[:, (j0 + 1) % S]
            Phi = expm(np.asarray(J(xm, spd)) * (T * (b - a))) @ Phi
        mu = np.linalg.eigvals(Phi)
        mu = np.delete(mu, int(np.argmin(np.abs(mu - 1.0))))
        exps = np.log(np.abs(mu)) / T
        raw.multipliers[i] = mu
        raw.max_floquet_exponent[i] = float(np.max(exps))
        raw.stable[i] = bool(np.max(exps) < 0)


def _count(value, name: str, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < low:
        raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    return int(value)


def limit_cycles(model, speed_range, *, points: int = 100, intervals: int = 40,
                 degree: int = 4, step: float = 0.02, max_step: float = 0.2) -> LimitCycles:
    """Hopf points and the branches of limit cycles from them over ``speed_range``.

    Parameters
    ----------
    model : NonlinearModel or Params
        E.g. a model file with a ``[nonlinear]`` table (:func:`brakectl.load_model`); a
        :class:`~brakectl.Params` is the paper's brake with pad lift-off
        (:class:`~brakectl.models.contact.LiftOffBrake`).
    speed_range : (float, float)
        ``(lo, hi)`` in rad/s; Hopf points are the certified destabilising crossings of the
        linearisation in it (:func:`brakectl.critical_speeds`), branches stop at its ends.
    points : int
        Most cycles per branch.
    intervals, degree : int
        The collocation mesh: equal intervals per period, Gauss-Legendre points per interval.
    step, max_step : float
        First and longest pseudo-arclength step, in the scaled unknowns (the speed scaled by
        the range's width, the period by the Hopf period, the states by the normal form's
        amplitude a tenth of the range beyond the Hopf point).

    Returns
    -------
    LimitCycles

    Raises
    ------
    ValueError
        A linear model or another kind of model, a bad range or mesh.
    """
    from brakectl.models.nonlinear_rhs import first_order_rhs
    from brakectl.nonlinear.collocation import Collocation
    from brakectl.nonlinear.continuation import continue_branch
    from brakectl.nonlinear.lyapunov import hopf_points
    from brakectl.stability.range import check_range

    model = checked_model(model, "limit_cycles")
    lo, hi = check_range(speed_range)
    points = _count(points, "points", 2)
    intervals = _count(intervals, "intervals", 4)
    degree = _count(degree, "degree", 1)
    for name, v in (("step", step), ("max_step", max_step)):
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) or v <= 0:
            raise ValueError(f"{name} must be a positive number, got {v!r}")
    F = first_order_rhs(model)
    hopf = hopf_points(model, (lo, hi), rhs=F)
    coll = Collocation(F, intervals, degree) if hopf else None
    n = len(model.dofs)
    branches, folds = [], []
    for k, h in enumerate(hopf):
        start = (None if getattr(model, "smooth", True) or not hasattr(model, "start_amplitude")
                 else float(model.start_amplitude(h)))
        raw = continue_branch(coll, h, k, (lo, hi), n, points=points, step=step,
                              max_step=max_step, start_amplitude=start)
        if not getattr(model, "smooth", True) and hasattr(model, "normal_force_values"):
            _piecewise_floquet(model, F, coll, raw)
            _neutral_linear_stretch(model, raw)
        orbits = (np.stack([_dense(coll, X, T) for X, T, _ in raw.cycles])
                  if raw.cycles else np.zeros((0, 2 * n, 0)))
        lift = None
        if hasattr(model, "normal_force_values"):
            lift = np.array([np.min(model.normal_force_values(o[:n], o[n:]), axis=1) <= 0.0
                             for o in orbits], dtype=bool).reshape(len(orbits), -1)
        branches.append(CycleBranch(
            hopf=h, speed=np.asarray(raw.speed, float), period=np.asarray(raw.period, float),
            amplitude=np.asarray(raw.amplitude, float).reshape(-1, n),
            stable=np.asarray(raw.stable, bool),
            max_floquet_exponent=np.asarray(raw.max_floquet_exponent, float),
            multipliers=tuple(raw.multipliers), orbits=orbits, dofs=tuple(model.dofs),
            end=raw.end, lift_off=lift))
        folds += [Fold(float(s), {d: float(a) for d, a in zip(model.dofs, amp, strict=True)},
                       k, int(after)) for s, amp, after in raw.folds]
    return LimitCycles(model=model, speed_range=(lo, hi), hopf=hopf, branches=tuple(branches),
                       folds=tuple(folds))


def _dense(coll, X, T) -> np.ndarray:
    """Physical states at equal time steps over the period (8 per collocation interval)."""
    return coll.dense_states(X, 8)
