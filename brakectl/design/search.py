"""Multi-start search over a box of parameters: cheap certified samples, then the crossing NLP.

Shared by :func:`brakectl.worst_case` and :func:`brakectl.optimize`. A box is given as
``{name: (lo, hi)}``; every other parameter keeps its value. The box is sampled at its
corners (up to six bounded parameters), its centre and a scrambled Halton sequence; each
sample's crossings come from :func:`brakectl.critical_speeds` (certified). The best
samples seed the NLP of :mod:`brakectl.design.equations` at their critical crossing, and
every NLP answer is certified again by ``critical_speeds`` at the parameters it returns.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from brakectl.design.space import DesignSpace, relative_size
from brakectl.models.contract import as_family

_ACTIVE_TOL = 1e-6
"""A parameter within this fraction of its bound's width of a bound has that bound active."""

SAME_SPEED = 1e-7
"""Relative agreement of the NLP's crossing speed and the certified critical speed."""

END_MARGIN = 1e-6
"""The NLP's crossing stays this fraction inside an end of the speed range it may not pass:
a crossing exactly at an end leaves the unstable-pole count there undecided, so it could
not be certified."""


@dataclass
class Evaluations:
    """How much model work a search did: certified analyses and NLP iterations.

    ``uncertified`` counts the points (samples or NLP answers) whose crossings
    :func:`brakectl.critical_speeds` could not certify; they are left out of the search.
    ``nlp_starts`` counts the seeds the crossing NLP started from (each may take up to
    three solves, ``nlp_calls``).
    """

    critical_speeds: int = 0
    nlp_iterations: int = 0
    nlp_calls: int = 0
    nlp_starts: int = 0
    uncertified: int = 0

    def to_dict(self) -> dict:
        return {"critical_speeds": self.critical_speeds, "nlp_iterations": self.nlp_iterations,
                "nlp_calls": self.nlp_calls, "nlp_starts": self.nlp_starts,
                "uncertified": self.uncertified}


def check_box(space: DesignSpace, box: dict, what: str) -> dict[str, tuple[float, float]]:
    """Validated ``{name: (lo, hi)}``: known names, numbers, ``lo <= hi``, physical ends."""
    if not box:
        raise ValueError(f"{what}: give at least one parameter with its bounds")
    out = {}
    for name, pair in box.items():
        space.index(name)
        if name == "alpha" and space.key == ("brake", "two_contact"):
            raise ValueError(f"{what} alpha: the two_contact brake has no phase angle (one "
                             "contact per disc face), so alpha changes nothing")
        try:
            lo, hi = (float(x) for x in pair)
        except (TypeError, ValueError):
            raise ValueError(f"{what} {name}: bounds must be two numbers (lo, hi), "
                             f"got {pair!r}") from None
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise ValueError(f"{what} {name}: bounds must be finite, got {lo!r}..{hi!r}")
        if lo > hi:
            raise ValueError(f"{what} {name}: lower bound {lo:g} exceeds upper bound {hi:g}")
        for v in (lo, hi):
            try:
                space.with_values({name: v})
            except ValueError as exc:
                raise ValueError(f"{what} {name}={lo:g}:{hi:g} leaves the physical range: "
                                 f"{exc}") from None
        out[name] = (lo, hi)
    return out


def sample_box(box: dict, count: int, seed: int = 0) -> list[dict[str, float]]:
    """Corners (up to 6 parameters), the centre and ``count`` Halton points of the box."""
    from scipy.stats import qmc

    names = list(box)
    lo = np.array([box[k][0] for k in names])
    hi = np.array([box[k][1] for k in names])
    pts = [0.5 * (lo + hi)]
    if len(names) <= 6:
        pts += [np.where(np.array(c), hi, lo) for c in itertools.product((0, 1),
                                                                         repeat=len(names))]
    if count > 0:
        pts += list(lo + qmc.Halton(len(names), seed=seed).random(count) * (hi - lo))
    return [dict(zip(names, (float(x) for x in p), strict=True)) for p in pts]


@dataclass(frozen=True)
class Candidate:
    """A point of the box with its certified crossings."""

    values: dict
    result: object  # CriticalSpeeds

    @property
    def critical_speed(self) -> float | None:
        return self.result.critical_speed

    def critical_crossing(self):
        """The crossing that sets the critical speed (``None``: unstable at ``lo`` or never)."""
        if self.result.unstable_poles[0] > 0:
            return None
        return next((c for c in self.result.crossings if c.direction == "destabilising"), None)


def evaluate(space: DesignSpace, values: dict, speed_range, evals: Evaluations) -> Candidate:
    """The certified crossings at ``values`` (``CertificationError`` if they cannot be)."""
    from brakectl.stability.critical_speed import critical_speeds

    evals.critical_speeds += 1
    return Candidate(dict(values), critical_speeds(space.with_values(values), speed_range))


def evaluate_or_skip(space: DesignSpace, values: dict, speed_range,
                     evals: Evaluations) -> Candidate | None:
    """:func:`evaluate`, or ``None`` (counted in ``evals.uncertified``) where the crossings
    cannot be certified: such a point is left out of the search, never reported."""
    from brakectl.stability.certification import CertificationError

    try:
        return evaluate(space, values, speed_range, evals)
    except CertificationError:
        evals.uncertified += 1
        return None


def evaluate_samples(space: DesignSpace, box: dict, count: int, speed_range,
                     evals: Evaluations) -> list[Candidate]:
    """The certified points of :func:`sample_box` (uncertifiable ones left out)."""
    pts = (evaluate_or_skip(space, v, speed_range, evals) for v in sample_box(box, count))
    return [c for c in pts if c is not None]


@dataclass(frozen=True)
class _Start:
    """What both NLPs start from: ``start``'s critical crossing and the box in ``z``."""

    lo: np.ndarray
    hi: np.ndarray
    base: np.ndarray
    ref: np.ndarray
    z0: np.ndarray
    varied: np.ndarray
    v: np.ndarray
    s0: float
    w0: float
    s_ref: float
    w_ref: float
    scale: float


def _start(space: DesignSpace, start: Candidate, box: dict) -> _Start:
    from brakectl.stability.engines.crossing import null_vectors, qep_matrix, residual_scale

    crossing = start.critical_crossing()
    family = as_family(start.result.model)
    s0, w0 = crossing.speed, 2 * math.pi * crossing.frequency_hz
    v, _ = null_vectors(qep_matrix(family, 1j * w0, s0))
    v = v / np.linalg.norm(v)
    base = space.values.copy()
    theta_start = base.copy()
    for k, val in start.values.items():
        theta_start[space.index(k)] = val
    lo, hi = theta_start.copy(), theta_start.copy()
    for k, (a_k, b_k) in box.items():
        lo[space.index(k)], hi[space.index(k)] = a_k, b_k
    width = np.where(hi > lo, hi - lo, 1.0)
    return _Start(lo=lo, hi=hi, base=base, ref=relative_size(base),
                  z0=np.clip((theta_start - lo) / width, 0, 1), varied=hi > lo, v=v, s0=s0,
                  w0=w0, s_ref=s0, w_ref=max(w0, 1.0),
                  scale=float(residual_scale(family, s0, w0)))


def _g_bounds(space: DesignSpace, rows: int, g_bounds: dict):
    from brakectl.design.equations import constraint_names

    names = constraint_names(space)
    lbg = np.concatenate([np.zeros(rows), [g_bounds.get(k, (-np.inf, np.inf))[0]
                                           for k in names]])
    ubg = np.concatenate([np.zeros(rows), [g_bounds.get(k, (-np.inf, np.inf))[1]
                                           for k in names]])
    return lbg, ubg


def _solve(solver, evals: Evaluations, **kwargs) -> np.ndarray | None:
    sol = solver(**kwargs)
    stats = solver.stats()
    evals.nlp_calls += 1
    evals.nlp_iterations += int(stats.get("iter_count", 0))
    y = np.asarray(sol["x"]).ravel()
    return y if np.all(np.isfinite(y)) else None


def run_nlp(space: DesignSpace, start: Candidate, box: dict, speed_bounds, *, a: float,
            b: float, g_bounds: dict, evals: Evaluations
            ) -> tuple[dict[str, float], float] | None:
    """One IPOPT solve of the crossing NLP from ``start``'s critical crossing.

    Returns the parameter values of the box at the NLP's answer and its crossing speed, or
    ``None`` when the answer is not finite (it is certified by the caller in any case).
    """
    from brakectl.design.equations import crossing_nlp

    st = _start(space, start, box)
    n, m = space.n, len(space.names)
    y0 = np.concatenate([[1.0, st.w0 / st.w_ref], st.v.real, st.v.imag, st.z0])
    lbx = np.concatenate([[speed_bounds[0] / st.s_ref], np.full(2 * n + 1, -np.inf),
                          np.zeros(m)])
    ubx = np.concatenate([[speed_bounds[1] / st.s_ref], np.full(2 * n + 1, np.inf),
                          np.where(st.varied, 1.0, 0.0)])
    lbg, ubg = _g_bounds(space, 2 * n + 2, g_bounds)
    p = np.concatenate([st.lo, st.hi, st.base, st.ref, space.data, st.v.real, st.v.imag,
                        [st.scale, st.s_ref, st.w_ref, a, b]])
    y = _solve(crossing_nlp(space), evals, x0=y0, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    if y is None:
        return None
    theta = st.lo + np.clip(y[2 * n + 2 :], 0, 1) * (st.hi - st.lo)
    return {k: float(theta[space.index(k)]) for k in box}, float(st.s_ref * y[0])


def run_fold(space: DesignSpace, start: Candidate, box: dict, speed_bounds, *,
             g_bounds: dict, evals: Evaluations) -> tuple[dict[str, float], float] | None:
    """One IPOPT solve of the fold NLP (:func:`brakectl.design.equations.fold_nlp`) from
    ``start``'s critical crossing, the null vector started at the right singular vector of
    the smallest singular value of ``dF/dy`` there: the parameter values of the box at the
    fold found nearest to the model as given and the fold's speed, or ``None``."""
    from brakectl.design.equations import fold_nlp, jacobians

    st = _start(space, start, box)
    n, m = space.n, len(space.names)
    k = 2 * n + 2
    theta = st.lo + st.z0 * (st.hi - st.lo)
    x0 = np.concatenate([[st.s0, st.w0], st.v.real, st.v.imag])
    c = np.concatenate([st.v.real, st.v.imag])
    J = np.asarray(jacobians(space)(x0, theta, space.data, c, st.scale)[1])
    J[:, 0] *= st.s_ref
    J[:, 1] *= st.w_ref
    w0 = np.linalg.svd(J)[2][-1]
    y0 = np.concatenate([[1.0, st.w0 / st.w_ref], st.v.real, st.v.imag, w0, st.z0])
    lbx = np.concatenate([[speed_bounds[0] / st.s_ref], np.full(2 * k - 1, -np.inf),
                          np.zeros(m)])
    ubx = np.concatenate([[speed_bounds[1] / st.s_ref], np.full(2 * k - 1, np.inf),
                          np.where(st.varied, 1.0, 0.0)])
    lbg, ubg = _g_bounds(space, 2 * k + 1, g_bounds)
    p = np.concatenate([st.lo, st.hi, st.base, st.ref, space.data, c,
                        [st.scale, st.s_ref, st.w_ref]])
    y = _solve(fold_nlp(space), evals, x0=y0, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    if y is None:
        return None
    theta = st.lo + np.clip(y[2 * k :], 0, 1) * (st.hi - st.lo)
    return {k_: float(theta[space.index(k_)]) for k_ in box}, float(st.s_ref * y[0])


def multistart(space: DesignSpace, seeds, box: dict, speed_bounds, speed_range, *,
               a: float, b: float, g_bounds: dict, evals: Evaluations,
               rounds: int = 3) -> list[Candidate]:
    """Certified candidates of the NLP from every seed.

    Each NLP answer is certified by ``critical_speeds``; when its critical speed is lower
    than the NLP's crossing (another, lower crossing there), the NLP starts again from that
    crossing, up to ``rounds`` solves per seed.
    """
    found = []
    for seed in seeds:
        evals.nlp_starts += 1
        for _ in range(rounds):
            answer = run_nlp(space, seed, box, speed_bounds, a=a, b=b, g_bounds=g_bounds,
                             evals=evals)
            if answer is None:
                break
            cand = evaluate_or_skip(space, answer[0], speed_range, evals)
            if cand is None:
                break
            found.append(cand)
            if cand.critical_crossing() is None or not (
                    cand.critical_speed < answer[1] * (1 - SAME_SPEED)):
                break
            seed = cand
    return found


def active_bounds(values: dict, box: dict) -> dict[str, str]:
    """``{name: "lower" | "upper"}`` for every parameter at one of its bounds."""
    out = {}
    for k, (lo, hi) in box.items():
        if hi == lo:
            continue
        tol = _ACTIVE_TOL * (hi - lo)
        if values[k] - lo <= tol:
            out[k] = "lower"
        elif hi - values[k] <= tol:
            out[k] = "upper"
    return out
