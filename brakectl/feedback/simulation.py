"""Time response of the coupled brake-gear model with a controller in the loop.

The coupled model's CasADi right-hand side (:func:`brakectl.dynamics.simulation.coupled_rhs`)
is extended by the controller: its states ``xc`` are integrated with the model,

    xc' = Ac xc + Bc y,     u = -gain (Cc xc + Dc y),     y = sensors of the brake tilts,

and the moments ``M1, M2`` act on the tilt equations ``q1, q2``: the commanded ``u``,
clipped to ``+-saturation`` (N m) when given, passed through the first-order actuator lag
``tau ua' = u - ua`` of the loop when it has one. Before ``switch_on`` the controller runs
(its states follow the measurements) but its moments are not applied. Time is cut as in
:func:`brakectl.simulate` (output samples, mesh-stiffness switches, ``max_step``) and at
``switch_on``; each piece is one step of the same fixed-order extrapolation, the whole
augmented state at once. The CasADi step takes the model and the controller data as
symbolic inputs and is built once per controller size.

Examples
--------
>>> import numpy as np, brakectl
>>> loop = brakectl.closed_loop(brakectl.preset("paper"), 5.0 * np.eye(2),
...                             sensors=("q1_dot", "q2_dot"))
>>> res = brakectl.simulate_closed_loop(loop, speed=12.0, duration=0.01, switch_on=0.005)
>>> res.moments.shape
(201, 2)
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from brakectl.dynamics.codegen import STEP_LIMIT, compiled, extrapolation_step
from brakectl.dynamics.coupled_data import model_data, unpack
from brakectl.dynamics.positive import positive_value
from brakectl.dynamics.simulation import (
    CHUNK,
    coupled_rhs,
    initial_state,
    mesh_pieces,
)
from brakectl.dynamics.simulation_result import SimulationError, SimulationResult
from brakectl.feedback.closed_loop import ClosedLoop
from brakectl.models.coupled import BRAKE, I_Q3, TILT, coupled_matrices
from brakectl.models.family import check_speed
from brakectl.models.mesh_stiffness import mesh_stiffness
from brakectl.models.params import Params
from brakectl.progress import progress as progress_bar
from brakectl.results import column, write_csv


@dataclass(frozen=True, eq=False)
class ClosedLoopResponse:
    """A time response of the coupled model with the controller in the loop.

    Attributes
    ----------
    response : SimulationResult
        Coordinates and velocities of the coupled model.
    moments : ndarray (n, m)
        Moments applied to the brake (N m), one column per actuator.
    controller_states : ndarray (n, nc)
    actuators : tuple of str
    switch_on : float
        Time (s) from which the moments are applied.
    saturation : float or None
        Moment limit (N m).
    model : ClosedLoop
        The closed loop that was simulated.
    """

    response: SimulationResult
    moments: np.ndarray
    controller_states: np.ndarray
    actuators: tuple[str, ...]
    switch_on: float
    saturation: float | None
    model: ClosedLoop

    def __repr__(self) -> str:
        r = self.response
        return (f"ClosedLoopResponse({r.time.size} samples to {r.time[-1]:g} s, "
                f"speed={r.speed:g} rad/s, switch_on={self.switch_on:g} s, "
                f"saturation={self.saturation})")

    @property
    def time(self) -> np.ndarray:
        """Time (s) of the samples (the response's)."""
        return self.response.time

    def to_dict(self) -> dict:
        """JSON-ready: the response's :meth:`SimulationResult.to_dict`, plus ``"switch_on"``,
        ``"saturation"`` and ``"moments": {actuator: [...]}`` (N m)."""
        return {**self.response.to_dict(), "switch_on": self.switch_on,
                "saturation": self.saturation,
                "moments": {a: self.moments[:, i].tolist()
                            for i, a in enumerate(self.actuators)}}

    def rms_moment(self, start: float = 0.0) -> np.ndarray:
        """RMS of each applied moment from time ``start`` (s) on (N m)."""
        m = self.moments[self.time >= start]
        return np.sqrt(np.mean(m**2, axis=0))

    def to_csv(self, path) -> None:
        """The response's columns (:attr:`SimulationResult.csv_header`) and the moment of
        each actuator (``M1_n_m``, ...)."""
        r = self.response
        write_csv(path, [*r.csv_header, *(column(a, "N m") for a in self.actuators)],
                  np.column_stack([r.time, r.states.T, self.moments]))

    def plot(self, ax=None):
        """Disc tilt ``q1`` and the applied moments over time, switch-on marked."""
        from brakectl.plot.feedback import plot_quieting

        return plot_quieting(self, ax=ax)


@functools.cache
def _functions(nc: int, ny: int, m: int, lag: bool) -> tuple[ca.Function, ca.Function]:
    """Augmented ``rhs(x, p, c, k, on)`` and one step ``step(x0, p, c, k, on, h)``.

    ``c`` packs ``Ac, Bc, Cc, Dc`` (column-major), the sensor rows ``Cy`` (ny x 16), the
    actuator rows ``Su`` (8 x m), the gain, the moment limit per actuator and ``1/tau``.
    """
    na = m if lag else 0
    x = ca.SX.sym("x", 16 + nc + na)
    p = ca.SX.sym("p", model_data_size())
    sizes = [(nc, nc), (nc, ny), (m, nc), (m, ny), (ny, 16), (8, m), (1, 1), (m, 1), (1, 1)]
    c = ca.SX.sym("c", sum(r * k for r, k in sizes))
    mats, start = [], 0
    for r, k in sizes:
        mats.append(ca.reshape(c[start:start + r * k], r, k))
        start += r * k
    Ac, Bc, Cc, Dc, Cy, Su, gain, umax, inv_tau = mats
    k = ca.SX.sym("k")
    on = ca.SX.sym("on")
    h = ca.SX.sym("h")
    rhs = coupled_rhs()
    minv = unpack(p)["minv"]

    def f(z):
        xm, xc = z[:16], z[16:16 + nc]
        y = ca.mtimes(Cy, xm)
        u = -gain * (ca.mtimes(Cc, xc) + ca.mtimes(Dc, y)) if nc else -gain * ca.mtimes(Dc, y)
        u = on * ca.fmin(ca.fmax(u, -umax), umax)
        parts = [None, ca.mtimes(Ac, xc) + ca.mtimes(Bc, y)] if nc else [None]
        if lag:
            ua = z[16 + nc:]
            parts.append(inv_tau * (u - ua))
            u = ua
        xdot = rhs(xm, p, k) + ca.vertcat(ca.SX.zeros(8), minv * ca.mtimes(Su, u))
        parts[0] = xdot
        return ca.vertcat(*parts)

    rhs_c = ca.Function("controlled_rhs", [x, p, c, k, on], [f(x)])
    step = ca.Function("controlled_step", [x, p, c, k, on, h],
                       [extrapolation_step(f, x, h)])
    return rhs_c, step


def model_data_size() -> int:
    """Length of the coupled model's data vector (``model_data``)."""
    return coupled_rhs().size1_in(1)


@functools.cache
def _chunk_function(nc: int, ny: int, m: int, lag: bool) -> ca.Function:
    return compiled(_functions(nc, ny, m, lag)[1]).mapaccum("controlled_chunk", CHUNK)


def _controller_data(loop: ClosedLoop, speed: float, saturation) -> tuple[np.ndarray, tuple]:
    ctrl = loop.controller_at(speed)
    plant = loop.plant
    E = np.zeros((4, 16))
    E[np.arange(4), TILT] = 1.0
    Cy = plant.C[[plant.outputs.index(y) for y in ctrl.inputs]] @ E
    Su = np.zeros((8, len(ctrl.outputs)))
    for j, u in enumerate(ctrl.outputs):
        Su[BRAKE.start + plant.inputs.index(u), j] = 1.0
    m = len(ctrl.outputs)
    umax = np.full(m, np.inf if saturation is None else saturation)
    inv_tau = 0.0 if loop.actuator_lag is None else 1.0 / loop.actuator_lag
    parts = [ctrl.A, ctrl.B, ctrl.C, ctrl.D, Cy, Su, np.array([[loop.gain]]), umax[:, None],
             np.array([[inv_tau]])]
    c = np.concatenate([np.asarray(X, dtype=float).ravel(order="F") for X in parts])
    return c, (ctrl.n_states, len(ctrl.inputs), m, loop.actuator_lag is not None)


def simulate_closed_loop(loop: ClosedLoop, speed: float, duration: float, *,
                         switch_on: float = 0.0, saturation: float | None = None,
                         sample_rate: float = 20000.0, max_step: float = 5e-5,
                         progress: bool | None = None) -> ClosedLoopResponse:
    """Time response of the coupled model (docs/model.md) with ``loop``'s controller.

    Parameters
    ----------
    loop : ClosedLoop
        A closed loop of the paper brake (:func:`brakectl.closed_loop` of a
        :class:`~brakectl.Params`): its parameters give the coupled model, its controller,
        gain and actuator lag are put in the loop (a scheduled controller at ``speed``).
    speed : float
        Nominal disc speed (rad/s > 0).
    duration : float
        Simulated time (s > 0).
    switch_on : float
        Time (s, >= 0, before the end of the run) from which the controller's moments
        are applied.
    saturation : float, optional
        Largest moment magnitude (N m, > 0) each actuator can apply.
    sample_rate, max_step
        As for :func:`brakectl.simulate`. The step is checked against the fastest
        eigenvalue of the closed loop linearised at ``x(0)`` (``k_min`` and ``k_max``).
    progress : bool, optional
        Show a progress bar; default: only when stderr is a terminal.

    Returns
    -------
    ClosedLoopResponse

    Raises
    ------
    ValueError
        On bad arguments or a ``max_step`` too long for the closed loop.
    SimulationError
        If the state stops being finite or the disc speed reaches 0 (with the partial
        response of the coupled model).
    """
    if not isinstance(loop, ClosedLoop) or not isinstance(loop.model, Params):
        raise ValueError("simulate_closed_loop needs a closed loop of the paper brake "
                         "(brakectl.closed_loop(Params, ...))")
    params = loop.model
    speed = float(check_speed(speed))
    duration = positive_value(duration, "duration", "s")
    sample_rate = positive_value(sample_rate, "sample_rate", "Hz")
    max_step = positive_value(max_step, "max_step", "s")
    switch_on = float(switch_on)
    if not math.isfinite(switch_on) or switch_on < 0:
        raise ValueError(f"switch_on = {switch_on!r} s must be a finite time >= 0")
    if saturation is not None:
        saturation = positive_value(saturation, "saturation", "N m")
    n_out = int(math.floor(duration * sample_rate + 1e-9)) + 1
    if n_out < 2:
        raise ValueError(f"duration = {duration:g} s is shorter than one sample "
                         f"(1/{sample_rate:g} s)")
    t_out = np.arange(n_out) / sample_rate
    if switch_on >= t_out[-1]:
        raise ValueError(f"switch_on = {switch_on:g} s is not before the end of the run "
                         f"({t_out[-1]:g} s): the controller would never act")
    mesh = mesh_stiffness(params, speed)
    cm = coupled_matrices(params)
    p = model_data(cm, speed)
    c, sizes = _controller_data(loop, speed, saturation)
    nc, _, m, lag = sizes
    x0 = np.concatenate([initial_state(params), np.zeros(nc + (m if lag else 0))])
    per_sample = math.ceil(1.0 / (sample_rate * max_step) - 1e-9)
    h_max = 1.0 / (sample_rate * per_sample)
    _check_step(_functions(*sizes)[0], x0, p, c, (mesh.k_min, mesh.k_max), h_max, max_step)
    cuts, k, _ = mesh_pieces(mesh, t_out, per_sample)
    if 0 < switch_on < t_out[-1] and np.min(np.abs(cuts - switch_on)) > 1e-9 * h_max:
        cuts = np.union1d(cuts, [switch_on])
        k = mesh.k(0.5 * (cuts[:-1] + cuts[1:]))
    idx = np.searchsorted(cuts, t_out - 1e-9 * (t_out[1] - t_out[0]))
    mid = 0.5 * (cuts[:-1] + cuts[1:])
    on = (mid >= switch_on).astype(float)
    h = np.diff(cuts)
    chunk = _chunk_function(*sizes)
    n = h.size
    X = np.empty((n + 1, x0.size))
    X[0] = x0
    with progress_bar(total=-(-n // CHUNK), desc="simulate", unit="chunk",
                      show=progress) as bar:
        for a in range(0, n, CHUNK):
            b = min(a + CHUNK, n)
            kk, oo, hh = np.full(CHUNK, mesh.k_min), np.zeros(CHUNK), np.zeros(CHUNK)
            kk[: b - a], oo[: b - a], hh[: b - a] = k[a:b], on[a:b], h[a:b]
            out = np.asarray(chunk(X[a], p, c, kk[None], oo[None], hh[None])).T[: b - a]
            X[a + 1 : b + 1] = out
            bad = ~np.all(np.isfinite(out), axis=1) | (speed + out[:, 8 + I_Q3] <= 0)
            if np.any(bad):
                j = a + int(np.argmax(bad)) + 1
                good = idx[idx < j]
                partial = SimulationResult(time=cuts[good], states=X[good, :16].T,
                                           model=params, speed=speed, mesh=mesh)
                what = ("the state is no longer finite" if not np.all(np.isfinite(X[j]))
                        else "the disc speed speed + q3' reached 0")
                raise SimulationError(f"closed-loop simulation stopped at t = {cuts[j]:.6g} s: "
                                      f"{what}", time=float(cuts[j]), reason=what,
                                      partial=partial)
            bar.update(1)
    Xo = X[idx]
    moments = _applied_moments(loop, speed, Xo, c, sizes, t_out >= switch_on, saturation)
    response = SimulationResult(time=t_out, states=Xo[:, :16].T, model=params, speed=speed,
                                mesh=mesh)
    return ClosedLoopResponse(response=response, moments=moments,
                              controller_states=Xo[:, 16:16 + nc],
                              actuators=loop.controller_at(speed).outputs,
                              switch_on=switch_on, saturation=saturation, model=loop)


def _applied_moments(loop, speed, X, c, sizes, on, saturation) -> np.ndarray:
    """The moments on the brake at each output sample (after saturation and lag)."""
    nc, _, m, lag = sizes
    if lag:
        return X[:, 16 + nc:]
    ctrl = loop.controller_at(speed)
    E = np.zeros((4, 16))
    E[np.arange(4), TILT] = 1.0
    plant = loop.plant
    Cy = plant.C[[plant.outputs.index(y) for y in ctrl.inputs]] @ E
    u = -loop.gain * (X[:, 16:16 + nc] @ ctrl.C.T + X[:, :16] @ Cy.T @ ctrl.D.T)
    if saturation is not None:
        u = np.clip(u, -saturation, saturation)
    return u * on[:, None]


def _check_step(rhs, x0, p, c, ks, h: float, max_step: float) -> None:
    """ValueError unless ``h |lambda| <= STEP_LIMIT`` for the closed loop linearised at x0."""
    x = ca.SX.sym("x", x0.size)
    kk = ca.SX.sym("k")
    jac = ca.Function("closed_loop_jacobian", [x, kk], [ca.jacobian(rhs(x, p, c, kk, 1.0), x)])
    fastest = max(float(np.abs(np.linalg.eigvals(np.asarray(jac(x0, k)))).max()) for k in ks)
    if h * fastest > STEP_LIMIT * (1 + 1e-12):
        raise ValueError(
            f"max_step = {max_step:g} s is too long for this closed loop: its fastest mode "
            f"has |lambda|/2pi = {fastest / (2 * math.pi):.4g} Hz (h |lambda| = "
            f"{h * fastest:.3g} > {STEP_LIMIT:g}); use max_step <= {STEP_LIMIT / fastest:.3g} s"
        )

