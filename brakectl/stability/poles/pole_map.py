"""Poles of the brake over a grid of disc speeds (root locus in speed, paper Fig. 6).

All speeds go through one batched eigenvalue call; the poles are then re-ordered so
that column ``j`` is one continuous branch in speed (not sorted by value or index): by
distance, and by mode shape (MAC of the eigenvectors) where neighbouring poles are close or
swap their frequency order (:func:`track_branches`, docs/stability.md "Modes followed by
shape").
With ``modes=k`` only the ``k`` least stable modes are computed, by the verified subspace
method of :mod:`brakectl.stability.poles.least_stable`.

Examples
--------
>>> import numpy as np, brakectl
>>> pm = brakectl.pole_map(brakectl.preset("paper"), np.linspace(1, 20, 200))
>>> pm.poles.shape
(200, 4)
>>> bool(pm.growth_rate[-1].max() > 0)   # unstable at 20 rad/s
True
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.optimize import linear_sum_assignment

from brakectl.models.contract import as_family
from brakectl.models.family import SpeedFamily, check_speed_limits, one_blas_thread
from brakectl.models.params import Params
from brakectl.models.state_family import StateFamily
from brakectl.results import describe_model, write_csv
from brakectl.stability.poles.least_stable import least_stable_poles

_MAX_ENUMERATED = 6  # up to this many poles, assignments are enumerated in one batch


CLOSE = 1.5
"""Pole ``b`` of the next sample is *close* to pole ``a`` when ``|a - b|`` exceeds the
distance to ``a``'s distance match by at most this times how far ``a`` moves per step (the
largest distance-matched step of ``a`` over this step and its two neighbours): the poles
are nearer to each other than a few steps' motion, so distance alone cannot tell them
apart (at a crossing the wrong match can even be the shorter one). Two matched poles whose
frequency order swaps from one sample to the next are taken as close to each other's match
too when that is within ``CLOSE**2`` times the matched distance. Poles are compared by
shape when both are oscillatory (``|Im| > 1e-6 |lambda|``, the same sign of ``Im`` at both
samples) or both real; a real pole and an oscillatory one (the two sides of an exceptional
point, where two real poles become a complex pair, the eigenvectors nearly parallel) are
not close to each other, though a contested pole that is close to no ambiguous pole (one
entering the ``k``) is open to each of them at MAC 0."""

TIE = 1e-3
"""Weight of the (relative) eigenvalue distance added to ``1 - MAC`` where shapes decide, so
that only equal MAC values fall back on distance."""

_OSCILLATORY = 1e-6


def track_branches(values: np.ndarray, shapes=None) -> np.ndarray:
    """Re-order each row of ``values`` (steps x m, complex) so columns are continuous.

    Consecutive rows are matched by the assignment that minimises the total distance
    between matched values. For ``m <= 6`` every permutation is scored for every step at
    once (no Python loop over the expensive part); for larger ``m`` each step solves a
    linear assignment problem. The step assignments are then composed into one order
    per row by a vectorised prefix scan.

    With ``shapes`` (``shapes(row, columns)``: the eigenvectors of ``values[row, columns]``
    as columns), steps where distance is ambiguous
    are matched by mode shape instead: where a pole has more than one *close* pole at the
    next row (:data:`CLOSE`), or two matched poles swap their frequency order (``Im``),
    those poles are matched by the largest modal assurance criterion
    (:func:`~brakectl.mac`) among their close poles (and their swap partners); every other
    pole of the step keeps its distance match, unless that match is one of the contested
    poles: then it takes part by shape too (MAC 0 for a real pole), so that a real pole
    leaving the ``k`` least stable cannot keep a continuing mode's pole (docs/stability.md
    "Modes followed by shape"). ``shapes`` is called only for the poles of
    such steps, so well-separated poles cost no eigenvectors.
    """
    values = np.asarray(values)
    steps, m = values.shape
    if steps < 2:
        return values.copy()
    dist = np.abs(values[:-1, :, None] - values[1:, None, :])  # (steps-1, m, m)
    order = np.empty((steps, m), dtype=np.intp)
    order[0] = np.arange(m)
    if m <= _MAX_ENUMERATED:
        perms, table = _permutations(m)
        cost = dist[:, np.arange(m)[None, :], perms].sum(axis=-1)  # (steps-1, m!)
        step = np.argmin(cost, axis=1)  # column a of row i -> column perms[step[i]][a] of i+1
        if shapes is not None:
            codes = perms @ (m ** np.arange(m - 1, -1, -1))
            for i, perm in _by_shape(values, dist, perms[step], shapes).items():
                step[i] = np.searchsorted(codes, perm @ (m ** np.arange(m - 1, -1, -1)))
        order[1:] = perms[_compose_prefix(step, lambda p, q: table[p, q])]
    else:
        step_perm = np.array([linear_sum_assignment(d)[1] for d in dist])
        if shapes is not None:
            for i, perm in _by_shape(values, dist, step_perm, shapes).items():
                step_perm[i] = perm
        order[1:] = _compose_prefix(step_perm, lambda p, q: np.take_along_axis(p, q, axis=1))
    return np.take_along_axis(values, order, axis=1)


def _by_shape(values, dist, step_perm, shapes) -> dict[int, np.ndarray]:
    """The step assignments to replace, ``{step: permutation}``, where shapes decide (see
    :func:`track_branches`); ``step_perm`` holds the distance assignments."""
    from brakectl.stability.poles.mac import mac_matrix

    m = values.shape[1]
    osc = np.abs(values.imag) > _OSCILLATORY * np.abs(values)
    sign = np.sign(values.imag)
    real = ~osc
    eligible = ((osc[:-1, :, None] & osc[1:, None, :]
                 & (sign[:-1, :, None] == sign[1:, None, :]))
                | (real[:-1, :, None] & real[1:, None, :]))  # (steps-1, m, m)
    # how far each pole moves per step (distance match), the largest of this step and its
    # neighbours: at a crossing the wrong match can be short, the neighbouring steps are not
    steps = np.arange(len(dist))[:, None]
    move = dist[steps, np.arange(values.shape[1])[None, :], step_perm]  # (steps-1, m)
    around = move.copy()
    around[:-1] = np.maximum(around[:-1], np.take_along_axis(move[1:], step_perm[:-1], axis=1))
    around[1:] = np.maximum(around[1:], np.take_along_axis(move[:-1],
                                                           np.argsort(step_perm[:-1], axis=1),
                                                           axis=1))
    matched = move[:, :, None]
    close = (dist <= matched + CLOSE * around[:, :, None]) & eligible
    nearest = matched
    # frequency order of the matched poles: where it changes, find the pairs that swap
    im0, im1 = values[:-1].imag, np.take_along_axis(values[1:].imag, step_perm, axis=1)
    by0 = np.argsort(im0, axis=1, kind="stable")
    swapped = np.flatnonzero(np.any(np.diff(np.take_along_axis(im1, by0, axis=1), axis=1) < 0,
                                    axis=1))
    for i in swapped:
        a, b = np.nonzero((im0[i][:, None] - im0[i][None, :])
                          * (im1[i][:, None] - im1[i][None, :]) < 0)
        crossed = step_perm[i][b]
        near = (dist[i, a, crossed] <= CLOSE**2 * nearest[i, a, 0]) & eligible[i, a, crossed]
        close[i, a[near], crossed[near]] = True
    ambiguous = close.sum(axis=2) > 1  # (steps-1, m)
    known: dict[tuple[int, int], np.ndarray] = {}  # (row, column) -> eigenvector

    def vectors(row, columns):
        todo = [c for c in columns if (row, c) not in known]
        if todo:
            known.update(zip(((row, c) for c in todo), shapes(row, np.array(todo)).T,
                             strict=True))
        return np.column_stack([known[row, c] for c in columns])

    out = {}
    for i in np.flatnonzero(ambiguous.any(axis=1)):
        rows = np.flatnonzero(ambiguous[i])
        cols = np.flatnonzero(close[i, rows].any(axis=0))
        fixed = np.flatnonzero(~ambiguous[i])
        # a pole that is not ambiguous but whose distance match is a close pole of an
        # ambiguous one: where a real pole leaves the k and a mode enters, the least total
        # distance can give the leaving pole the continuing mode's pole. Such a pole takes
        # part by shape too (MAC 0 where it is not oscillatory), among the contested poles
        displaced = fixed[np.isin(step_perm[i][fixed], cols)]
        fixed = np.setdiff1d(fixed, displaced)
        both = np.r_[rows, displaced]
        mac = np.zeros((m, m))
        mac[np.ix_(both, cols)] = mac_matrix(vectors(i, both), vectors(i + 1, cols))
        mac[displaced] = np.where(eligible[i, displaced], mac[displaced], 0.0)
        big = 2.0 + TIE
        cost = np.full((m, m), big + 1.0)
        cost[fixed, step_perm[i][fixed]] = 0.0
        near = np.where(close[i, rows], dist[i, rows], 0.0).max(axis=1, keepdims=True)
        shaped = 1.0 - mac[rows] + TIE * dist[i, rows] / np.where(near > 0, near, 1.0)
        cost[rows] = np.where(close[i, rows], shaped, big + 1.0)
        # a contested pole that is not close (a mode entering the k) is open to every
        # ambiguous pole as a shape of MAC 0: the one leaving the k takes it
        spare = (1.0 + TIE * dist[i, rows] / np.where(near > 0, near, 1.0))[:, cols]
        cost[np.ix_(rows, cols)] = np.where(close[i][np.ix_(rows, cols)],
                                            cost[np.ix_(rows, cols)], spare)
        far = dist[i, displaced][:, cols].max(axis=1, keepdims=True)
        cost[np.ix_(displaced, cols)] = (1.0 - mac[np.ix_(displaced, cols)] + TIE
                                         * dist[i][np.ix_(displaced, cols)]
                                         / np.where(far > 0, far, 1.0))
        r, c = linear_sum_assignment(cost)
        if cost[r, c].max() < big and not np.array_equal(c, step_perm[i]):
            out[int(i)] = c
    return out


@functools.lru_cache(maxsize=_MAX_ENUMERATED)
def _permutations(m: int) -> tuple[np.ndarray, np.ndarray]:
    """The ``m!`` permutations of ``range(m)`` and their composition table.

    ``perms[table[p, q]]`` is ``perms[p][perms[q]]`` (apply ``perms[q]``, then
    ``perms[p]``).
    """
    perms = np.array(list(itertools.permutations(range(m))), dtype=np.intp)  # (m!, m)
    weights = m ** np.arange(m - 1, -1, -1)
    codes = perms @ weights  # increasing: permutations() is lexicographic
    table = np.searchsorted(codes, perms[:, perms] @ weights)
    perms.setflags(write=False)
    table.setflags(write=False)
    return perms, table


def _compose_prefix(items: np.ndarray, compose) -> np.ndarray:
    """Prefix compositions ``S_i = P_i o P_(i-1) o ... o P_0`` of ``items`` (``P_i``).

    ``compose(p, q)`` composes arrays of permutations elementwise (``q`` first).
    Composition is associative, so ``ceil(log2(len(items)))`` vectorised doubling passes
    (a Hillis-Steele scan) replace a Python loop over the steps; the integers are the
    same as the loop's.
    """
    out = items.copy()
    d = 1
    while d < len(out):
        out[d:] = compose(out[d:], out[:-d])
        d *= 2
    return out


@dataclass(frozen=True, eq=False, repr=False)
class PoleMap:
    """Poles over disc speed.

    Attributes
    ----------
    speeds : ndarray, shape (n,)
        Disc speeds (rad/s), increasing.
    poles : ndarray, shape (n, 2 * dofs) or (n, modes), complex
        Poles (1/s); column ``j`` is one branch followed continuously in speed (4 columns
        for the paper's brake). With ``modes=k``: the ``k`` least stable modes (poles with
        ``Im >= 0``, largest growth rate) at each speed; where a mode leaves the ``k`` and
        another enters, the entering one continues the column of the leaving one.
    model : Params, SpeedFamily or StateFamily
        The model they were computed for.
    modes : int or None
        ``k`` of ``pole_map(..., modes=k)``; ``None``: every pole.
    residual : float or None
        With ``modes``: the largest residual ``|A(s) x - lambda x| / |A(s)|_F`` (unit ``x``,
        state matrix balanced by a fixed diagonal similarity) of a pole taken from the
        subspace, i.e. each such pole is an exact pole of a state matrix within that
        relative distance of ``A(s)``; ``None`` when every speed was computed densely (or
        without ``modes``).
    dense_speeds : ndarray of int
        With ``modes``: indices of the speeds where the full dense spectrum was computed
        (subspace samples and every speed where the subspace did not verify); there the
        reported modes are the ``k`` least stable of the whole spectrum. Empty without
        ``modes`` (every speed is dense then).

    ``growth_rate`` and ``frequency_hz`` have the shape of ``poles``: one column per
    branch (the least stable mode at each speed: ``growth_rate.max(axis=1)``).
    """

    speeds: np.ndarray
    poles: np.ndarray
    model: Params | SpeedFamily | StateFamily
    modes: int | None = None
    residual: float | None = None
    dense_speeds: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))

    def __repr__(self) -> str:
        n = self.speeds.size
        unstable = self.speeds[self.growth_rate.max(axis=1) > 0]
        # "from" only where every speed above the first unstable one is unstable too
        onward = unstable.size and unstable[0] == self.speeds[n - unstable.size]
        where = ("stable throughout" if not unstable.size else
                 f"unstable from {unstable[0]:.4g} rad/s" if onward else
                 f"unstable at {unstable.size} of {n} speeds, first {unstable[0]:.4g} rad/s")
        span = (f"{self.speeds[0]:.4g} rad/s" if n == 1 else
                f"{n} speeds {self.speeds[0]:.4g}..{self.speeds[-1]:.4g} rad/s")
        if self.modes is None:
            what = f"{self.poles.shape[1]} poles"
        else:
            check = ("dense at every speed" if self.residual is None else
                     f"residual {self.residual:.1e}, dense at {self.dense_speeds.size} speeds")
            what = f"{self.modes} least stable modes ({check})"
        return f"PoleMap({span} x {what}, {where}, model={describe_model(self.model)})"

    @property
    def growth_rate(self) -> np.ndarray:
        """Real parts of the poles (1/s), same shape as ``poles``; > 0 means squeal."""
        return self.poles.real

    @property
    def frequency_hz(self) -> np.ndarray:
        """Imaginary parts of the poles in Hz, same shape as ``poles``."""
        return self.poles.imag / (2 * np.pi)

    def plot(self, ax=None, **kwargs):
        """Root locus over speed (upper half-plane); see
        :func:`brakectl.plot.poles.plot_pole_map`."""
        from brakectl.plot.poles import plot_pole_map

        return plot_pole_map(self, ax=ax, **kwargs)

    def to_dict(self) -> dict:
        """JSON-ready: ``{"speeds": [...], "poles": [[{"re", "im"}, ...], ...]}`` (one row
        per speed, one entry per branch); with ``modes`` also ``"modes"``, ``"residual"``
        (``null`` when every speed is dense) and ``"dense_speeds"`` (indices)."""
        out = {"speeds": self.speeds.tolist(),
               "poles": [[{"re": float(p.real), "im": float(p.imag)} for p in row]
                         for row in self.poles]}
        if self.modes is not None:
            out.update(modes=self.modes, residual=self.residual,
                       dense_speeds=self.dense_speeds.tolist())
        return out

    def plot_campbell(self, fig=None, **kwargs):
        """Campbell diagram of the least stable branches over speed; see
        :func:`brakectl.plot.poles.plot_campbell`."""
        from brakectl.plot.poles import plot_campbell

        return plot_campbell(self, fig=fig, **kwargs)

    def to_csv(self, path: str | Path) -> None:
        """Write one row per (speed, branch): ``speed, branch, re, im, frequency_hz``."""
        write_csv(path, ["speed_rad_s", "branch", "re_1_s", "im_rad_s", "frequency_hz"],
                  ([s, j, p.real, p.imag, float(p.imag) / (2 * np.pi)]
                   for s, row in zip(self.speeds, self.poles, strict=True)
                   for j, p in enumerate(row)))


def pole_map(model: Params | SpeedFamily | StateFamily, speeds, modes: int | None = None
             ) -> PoleMap:
    """Poles of ``model`` at every speed of ``speeds`` (rad/s, all > 0).

    Parameters
    ----------
    model : Params, SpeedFamily or StateFamily
        The paper's brake, or any speed family (e.g. :func:`brakectl.load_model`), or a
        first-order family such as a closed loop (:func:`brakectl.closed_loop`).
    speeds : array_like
        Disc speeds; sorted increasing before the branches are tracked.
    modes : int, optional
        Only the ``modes`` least stable modes (poles with ``Im >= 0``, largest growth rate)
        at each speed, 1 to ``N // 2`` for a state matrix of size ``N``; computed by a
        verified subspace method (:mod:`brakectl.stability.poles.least_stable`, docs/stability.md
        "Least stable modes over speed": each pole is verified by its residual; that no
        other pole overtakes the ``modes``-th between the densely computed speeds is
        assumed). ``None``: every pole.

    Returns
    -------
    PoleMap
        Every pole (``2 n`` for an ``n``-DOF model) at every speed, or ``modes`` of them.

    Raises
    ------
    ValueError
        For a speed outside 1e-6..1e6 rad/s, or ``modes`` not a whole number in
        ``1..N // 2``.

    Examples
    --------
    >>> import numpy as np, brakectl
    >>> pm = brakectl.pole_map(brakectl.load_model("disk_brake100"), [6.0, 7.0])
    >>> pm.poles.shape
    (2, 200)
    """
    s = np.sort(np.atleast_1d(check_speed_limits(speeds)).ravel())
    family = as_family(model)
    if modes is None:
        poles = family.poles(s)
        return PoleMap(speeds=s, poles=track_branches(poles, _eigenvectors(family, s, poles)),
                       model=model)
    found = least_stable_poles(model, s, modes)
    return PoleMap(speeds=s, poles=track_branches(found.poles,
                                                  _eigenvectors(family, s, found.poles)),
                   model=model, modes=found.k, residual=found.residual,
                   dense_speeds=found.dense_speeds)


def _eigenvectors(family, speeds, poles):
    """For :func:`track_branches`: ``shapes(i, columns)``, the (state-space) eigenvectors of
    ``poles[i, columns]`` at ``speeds[i]``, by one step of inverse iteration with the shift
    ``theta = pole + 1e-10 max |pole|`` (no eigen-decomposition; the vector's error is about
    that shift over the distance to the next pole): ``x = (A(s) - theta I)^-1 x0``.

    For a second-order family the same vector comes from the ``n x n`` quadratic instead of
    the ``2n x 2n`` state matrix (a quarter of the memory, an eighth of the LU's flops):
    ``x0 = [b1; b2]``, ``x = [u; b1 + theta u]`` with
    ``(theta^2 M + theta C(s) + K(s)) u = -(M b2 + (C(s) + theta M) b1)``. The requested
    poles of a row go through one batched solve.
    """
    offset = 1e-10 * max(float(np.abs(poles).max()), 1.0)
    quadratic = isinstance(family, SpeedFamily)
    if quadratic:
        d = family.dense()
        mass = np.asarray(d.M)

    def shapes(i, columns):
        theta = (poles[i][columns] + offset)[:, None, None]
        with one_blas_thread():
            if not quadratic:
                a = family.state_matrix(speeds[i])
                size = a.shape[0]
                start = np.exp(1j * np.arange(size))
                x = np.linalg.solve(a[None] - theta * np.eye(size),
                                    np.broadcast_to(start[:, None], (len(columns), size, 1)))
                return x[:, :, 0].T
            n = mass.shape[0]
            start = np.exp(1j * np.arange(2 * n))
            b1, b2 = start[:n], start[n:]
            damping, stiffness = d.damping(speeds[i]), d.stiffness(speeds[i])
            rhs = -(mass @ b2 + damping @ b1)[None, :] - theta[:, :, 0] * (mass @ b1)[None, :]
            u = np.linalg.solve(theta * theta * mass + theta * damping + stiffness,
                                rhs[:, :, None])[:, :, 0]
        return np.concatenate([u, b1[None, :] + theta[:, :, 0] * u], axis=1).T
    return shapes
