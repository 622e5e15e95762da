"""Time response of the coupled nonlinear brake-gear model: exact drivetrain, CasADi tilts.

The right-hand side ``x' = f(x, p, k)`` of docs/model.md (``x = [q, q']``, brake rows with
``W = speed + q3'``) splits exactly: the drivetrain rows (12 states) contain neither the
tilts nor ``W``, so they are linear with constant forcing on each constant-stiffness piece,
and the tilt rows (4 states) see the drivetrain only through ``W``. Time is cut at every
output sample, at every mesh-stiffness switch and so that no piece is longer than
``max_step``. The drivetrain is propagated **exactly** over each piece by the matrix
exponential of its augmented affine system ``[z; 1]' = [[A(k), b], [0, 0]] [z; 1]`` (one
per stiffness for the common piece length, one per piece cut by a switch). The tilts are
integrated by one fixed-order (14) Gragg-Bulirsch-Stoer extrapolation step per piece, a
CasADi function of the tilt state, the model data ``p`` and the disc speed ``W`` at the
step's 36 evaluation times (:data:`NODES`), which the exact drivetrain solution supplies.
The steps are chained by ``Function.mapaccum`` in chunks of :data:`CHUNK`, one call into
CasADi per chunk through its buffer interface. The step function is compiled to C once per
machine when a C compiler is found (cached in ``~/.cache/brakectl``); otherwise CasADi's
virtual machine runs it (slower, same results). :func:`coupled_rhs` and the 16-state step of
:func:`_functions` stay available for integrations of the whole state.

The module holds the step functions and the driver; the code generation is in
:mod:`brakectl.dynamics.codegen`, the exact drivetrain in :mod:`brakectl.dynamics.drivetrain`,
the data vector's layout in :mod:`brakectl.dynamics.coupled_data`, the results in
:mod:`brakectl.dynamics.simulation_result`.

Examples
--------
>>> import brakectl
>>> res = brakectl.simulate(brakectl.preset("paper"), speed=4.0, duration=0.01)
>>> res.states.shape, res.state_labels[5]
((16, 201), 'q1')
"""


from __future__ import annotations

import functools
import math
import sys

import casadi as ca
import numpy as np

from brakectl.dynamics.codegen import NODES, STEP_LIMIT, compiled, extrapolation_step
from brakectl.dynamics.coupled_data import N_DATA, PATTERN, model_data, unpack
from brakectl.dynamics.drivetrain import _drivetrain, _q3_dot_at_nodes
from brakectl.dynamics.positive import positive_value
from brakectl.dynamics.simulation_result import SimulationError, SimulationResult
from brakectl.models.contact import remainder_from_data
from brakectl.models.coupled import (
    BRAKE,
    DRIVE,
    I_Q3,
    TILT,
    CoupledMatrices,
    coupled_matrices,
    static_equilibrium,
)
from brakectl.models.family import check_speed_limits
from brakectl.models.mesh_stiffness import MeshStiffness, mesh_stiffness
from brakectl.models.params import Params

CHUNK = 2000
"""Pieces (output samples plus switches) integrated per call into CasADi."""


@functools.cache
def _functions() -> tuple[ca.Function, ca.Function]:
    """``rhs(x, p, k)`` and one extrapolation step ``step(x0, p, k, h)`` (built once)."""
    x = ca.SX.sym("x", 16)
    p = ca.SX.sym("p", N_DATA)
    k = ca.SX.sym("k")
    h = ca.SX.sym("h")
    d = unpack(p)
    minv, L, F, law = d["minv"], d["L"], d["F"], d["contact"]
    c_m, c1, i_d3, speed = d["c_m"], d["C1"], d["I_D3"], d["speed"]
    rows, cols = zip(*PATTERN, strict=True)
    sp = ca.Sparsity.triplet(8, 8, list(rows), list(cols))
    Ks = ca.SX(sp, d["K_s"])
    Cs = ca.SX(sp, d["C_s"])

    def f(xx):
        q, v = xx[:8], xx[8:]
        W = speed + v[I_Q3]
        mesh = k * ca.dot(L, q) + c_m * ca.dot(L, v)
        lift = remainder_from_data(law, q[5:7], v[5:7])   # pad lift-off (models/contact.py)
        brake = ca.vertcat(0, 0, 0, 0, 0, c1 / W * v[5] + W * i_d3 * v[6] + lift[0],
                           -W * i_d3 * v[5] + lift[1], 0)
        force = F - ca.mtimes(Ks, q) - ca.mtimes(Cs, v) - L * mesh - brake
        return ca.vertcat(v, minv * force)

    rhs = ca.Function("coupled_rhs", [x, p, k], [f(x)], ["x", "p", "k"], ["xdot"])
    step = ca.Function("coupled_step", [x, p, k, h], [extrapolation_step(f, x, h)],
                       ["x0", "p", "k", "h"], ["xf"])
    return rhs, step


@functools.cache
def _tilt_step() -> ca.Function:
    """One extrapolation step of the tilts alone: ``(xt0[4], p, w[36], h) -> xt``.

    ``xt = [q1, q2, q1', q2']``; ``w`` the disc speed ``W = speed + q3'`` at the
    :data:`NODES` of the step (known exactly from the drivetrain's solution: the tilts do
    not act on the drivetrain). The rows are those of :func:`coupled_rhs`.
    """
    xt = ca.SX.sym("xt", 4)
    p = ca.SX.sym("p", N_DATA)
    w = ca.SX.sym("w", len(NODES))
    h = ca.SX.sym("h")
    d = unpack(p)
    minv, F, law = d["minv"][BRAKE], d["F"][BRAKE], d["contact"]
    c1, i_d3 = d["C1"], d["I_D3"]
    rows, cols = zip(*PATTERN, strict=True)
    sp = ca.Sparsity.triplet(8, 8, list(rows), list(cols))
    Ks = ca.densify(ca.SX(sp, d["K_s"]))[BRAKE, BRAKE]
    Cs = ca.densify(ca.SX(sp, d["C_s"]))[BRAKE, BRAKE]
    where = {s: i for i, s in enumerate(NODES)}

    def f(z, s):
        q, v = z[:2], z[2:]
        W = w[where[s]]
        lift = remainder_from_data(law, q, v)   # pad lift-off (models/contact.py)
        brake = ca.vertcat(c1 / W * v[0] + W * i_d3 * v[1] + lift[0],
                           -W * i_d3 * v[0] + lift[1])
        return ca.vertcat(v, minv * (F - ca.mtimes(Ks, q) - ca.mtimes(Cs, v) - brake))

    return ca.Function("tilt_step", [xt, p, w, h], [extrapolation_step(f, xt, h, timed=True)],
                       ["xt0", "p", "w", "h"], ["xt"])


@functools.cache
def _chunk_function() -> ca.Function:
    """:data:`CHUNK` tilt steps chained: ``(xt0, p, w[36 x CHUNK], h[1 x CHUNK]) ->
    xt[4 x CHUNK]`` (:func:`_tilt_step`, compiled when a C compiler is found)."""
    return compiled(_tilt_step()).mapaccum("tilt_chunk", CHUNK)


def coupled_rhs() -> ca.Function:
    """The CasADi right-hand side ``xdot = rhs(x, p, k)`` of the coupled model.

    ``p`` is :func:`model_data` of the matrices at a speed; ``k`` the mesh stiffness (N/m).

    Examples
    --------
    >>> import brakectl, numpy as np
    >>> from brakectl.dynamics.simulation import coupled_rhs
    >>> from brakectl.dynamics.coupled_data import model_data
    >>> p = model_data(brakectl.coupled_matrices(brakectl.preset("paper")), 4.0)
    >>> xdot = coupled_rhs()(np.zeros(16), p, 1.6e8)
    >>> round(float(xdot[8 + 2]), 6)   # T_m / I_M on the motor
    4651.162791
    """
    return _functions()[0]


def initial_state(params: Params) -> np.ndarray:
    """``x(0)``: static equilibrium under ``k_mean`` and the torques, ``theta_M = 0``, the
    disc tilt ``q1(0)`` of ``params.initial``, velocities zero (docs/model.md)."""
    q = static_equilibrium(params)
    q[BRAKE.start] += params.initial.q1
    return np.concatenate([q, np.zeros(8)])


def _check_step(cm: CoupledMatrices, speed: float, mesh: MeshStiffness, h: float,
                max_step: float) -> None:
    """ValueError unless ``h |lambda| <= STEP_LIMIT`` for every eigenvalue ``lambda`` of the
    model linearised at ``W = speed`` and at ``k_min`` and ``k_max``."""
    fastest, k = max((float(np.abs(np.linalg.eigvals(cm.state_matrix(speed, kk))).max()), kk)
                     for kk in (mesh.k_min, mesh.k_max))
    if h * fastest > STEP_LIMIT * (1 + 1e-12):
        raise ValueError(
            f"max_step = {max_step:g} s is too long for this model: its fastest mode "
            f"(linearised at k = {k:g} N/m) has |lambda|/2pi = {fastest / (2 * math.pi):.4g} "
            f"Hz and a step of {h:g} s gives h |lambda| = {h * fastest:.3g}, beyond the "
            f"integrator's accuracy limit {STEP_LIMIT:g}; use max_step <= "
            f"{STEP_LIMIT / fastest:.3g} s"
        )


def mesh_pieces(mesh: MeshStiffness, t_out: np.ndarray, per_sample: int):
    """Piece ends (samples, ``per_sample - 1`` points between samples, switches), the
    stiffness on each piece and the index of each output sample among the piece ends."""
    dt = t_out[1] - t_out[0]
    fine = np.arange((t_out.size - 1) * per_sample + 1) * (dt / per_sample)
    tol = 1e-9 * dt
    switches = mesh.switching_times(t_out[-1])
    # a switch within rounding of a grid point is that grid point
    nearest = np.rint(switches / (dt / per_sample)) * (dt / per_sample)
    switches = switches[np.abs(switches - nearest) > tol]
    cuts = np.union1d(fine, switches)
    k = mesh.k(0.5 * (cuts[:-1] + cuts[1:]))
    idx = np.searchsorted(cuts, t_out - tol)
    return cuts, k, idx


MAX_SAMPLES = 10_000_000
"""Most output samples one simulation keeps (16 states and the outputs per sample: a few GB);
beyond, ``simulate`` refuses instead of running out of memory."""


def simulate(params: Params, speed: float, duration: float, *, sample_rate: float = 20000.0,
             max_step: float = 5e-5, progress: bool | None = None, x0=None) -> SimulationResult:
    """Time response of the coupled nonlinear model (docs/model.md), or of a model file.

    Parameters
    ----------
    params : Params, SpeedFamily or NonlinearModel
        The paper's brake (the coupled brake-gear model), or a model file, linear or with a
        ``[nonlinear]`` table: then :func:`brakectl.dynamics.model_response.simulate_model`
        integrates it from ``x0`` (``max_step`` and ``progress`` do not apply) and returns
        a :class:`~brakectl.dynamics.model_response.ModelResponse`.
    speed : float
        Nominal disc speed Omega (rad/s > 0).
    duration : float
        Simulated time (s > 0).
    sample_rate : float
        Output samples per second (Hz).
    max_step : float
        Longest step (s) of the tilt integration; the drivetrain is exact at any step.
        The default 50 us, with the paper preset's tilt modes near 1.7 kHz, gives tilts
        to about 3e-11 of their excursion at 5 rad/s (see ``analyses/README.md``). Before
        integrating, the step is checked against the fastest eigenvalue ``lambda`` of the
        whole model linearised at ``W = speed`` and at ``k_min`` and ``k_max``: it must
        satisfy ``h |lambda| <= 3`` (:data:`STEP_LIMIT`, an accuracy limit of the
        fixed-order step for the tilts and for the drivetrain's frequencies in ``W(t)``).
    progress : bool, optional
        Show a progress bar; default: only when stderr is a terminal.
    x0 : array_like, optional
        For a model file only (required there): its DOFs (n) or DOFs and velocities (2n)
        at ``t = 0``. The coupled model starts from ``params.initial``.

    Returns
    -------
    SimulationResult

    Raises
    ------
    ValueError
        On bad arguments, or when ``max_step`` is too long for the model's fastest mode
        (the message names the mode's frequency and the longest admissible ``max_step``).
    SimulationError
        If the tilt integration diverges (a tilt step is no longer finite: "integration
        diverged at t = ...", the start of that step, which is where the overflow shows,
        possibly later than where the step stopped resolving the tilts) or the disc speed
        ``speed + q3'`` reaches 0 (found from the exact drivetrain, before the tilts are
        integrated); it carries the time, the reason and the partial result.

    Examples
    --------
    >>> import brakectl
    >>> res = brakectl.simulate(brakectl.preset("paper"), 12.0, 0.02)
    >>> round(float(res.time[-1]), 6)
    0.02
    """
    if not isinstance(params, Params):
        from brakectl.dynamics.model_response import simulate_model

        return simulate_model(params, speed, duration, x0=x0, sample_rate=sample_rate)
    if x0 is not None:
        raise ValueError("x0 is for a model file; the coupled model starts from "
                         "params.initial (its static equilibrium and the disc tilt q1)")
    speed = float(check_speed_limits(speed))
    duration = positive_value(duration, "duration", "s")
    sample_rate = positive_value(sample_rate, "sample_rate", "Hz")
    max_step = positive_value(max_step, "max_step", "s")
    n_out = int(math.floor(duration * sample_rate + 1e-9)) + 1
    if n_out < 2:
        raise ValueError(
            f"duration = {duration:g} s is shorter than one sample (1/{sample_rate:g} s)"
        )
    if n_out > MAX_SAMPLES:
        raise ValueError(
            f"duration {duration:g} s at sample_rate {sample_rate:g} Hz is {n_out:.3g} samples, "
            f"more than {MAX_SAMPLES:.0e} (about {MAX_SAMPLES * 16 * 8 * 3 / 1e9:.0f} GB of "
            "states and outputs); lower the sample rate or split the run")
    t_out = np.arange(n_out) / sample_rate
    mesh = mesh_stiffness(params, speed)
    cm = coupled_matrices(params)
    per_sample = math.ceil(1.0 / (sample_rate * max_step) - 1e-9)
    _check_step(cm, speed, mesh, 1.0 / (sample_rate * per_sample), max_step)
    p = model_data(cm, speed)
    cuts, k, idx = mesh_pieces(mesh, t_out, per_sample)
    h = np.diff(cuts)
    n = h.size
    X = np.empty((n + 1, 16))
    X[0] = initial_state(params)
    X[1:, DRIVE] = _drivetrain(cm, mesh, k, h, X[0, DRIVE])
    w = speed + _q3_dot_at_nodes(cm, mesh, k, h, X[:-1, DRIVE])
    # the drivetrain is exact, so where the disc speed reaches 0 is known before integrating
    stopped = (w <= 0).any(axis=1) | (speed + X[1:, 8 + I_Q3] <= 0)
    n_run = int(np.argmax(stopped)) if stopped.any() else n
    # CasADi's buffer interface: inputs and outputs read and written in place (converting
    # the arrays to DM would cost more than the integration); column-major (rows, CHUNK)
    # is C-order (CHUNK, rows)
    buf, evaluate = _chunk_function().buffer()
    xt0, pp, ww, hh, out = (np.zeros(4), np.tile(p, (CHUNK, 1)),
                            np.full((CHUNK, len(NODES)), speed), np.zeros(CHUNK),
                            np.zeros((CHUNK, 4)))
    for i, arr in enumerate((xt0, pp, ww, hh)):
        buf.set_arg(i, memoryview(arr))
    buf.set_res(0, memoryview(out))
    n_chunks = -(-n_run // CHUNK)
    if progress is None:
        progress = sys.stderr.isatty()
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=n_chunks, desc="simulate", unit="chunk", leave=False)
    try:
        for c in range(n_chunks):
            a, b = c * CHUNK, min((c + 1) * CHUNK, n_run)
            xt0[:] = X[a, TILT]
            ww[: b - a], hh[: b - a] = w[a:b], h[a:b]
            ww[b - a:], hh[b - a:] = speed, 0.0
            evaluate()
            X[a + 1 : b + 1, TILT] = out[: b - a]
            bad = ~np.all(np.isfinite(out[: b - a]), axis=1)
            if np.any(bad):
                j = a + int(np.argmax(bad))  # the step from cuts[j] is not finite
                reason = (f"the brake tilts of the step to t = {cuts[j + 1]:.6g} s are not "
                          f"finite (disc speed there {w[j, 0]:.4g} rad/s): reduce max_step")
                _stop(f"integration diverged at t = {cuts[j]:.6g} s: {reason}", cuts[j],
                      reason, X, cuts, idx, cuts[j], params, speed, mesh)
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    if n_run < n:
        j = n_run  # the disc speed reaches 0 in the piece from cuts[j] to cuts[j + 1]
        times = cuts[j] + h[j] * np.array([*map(float, NODES), 1.0])
        ws = np.append(w[j], speed + X[j + 1, 8 + I_Q3])
        m = int(np.argmax(ws <= 0))
        time = times[m - 1] + (times[m] - times[m - 1]) * ws[m - 1] / (ws[m - 1] - ws[m])
        reason = "the disc speed speed + q3' reached 0 (the model is singular at standstill)"
        _stop(f"simulation stopped at t = {time:.6g} s: {reason}", time, reason, X, cuts, idx,
              cuts[j], params, speed, mesh)
    Xo = X[idx]
    return SimulationResult(time=t_out, states=Xo.T, model=params, speed=speed, mesh=mesh)


def _stop(message, time, reason, X, cuts, idx, last, params, speed, mesh):
    """Raise :class:`SimulationError` with the samples up to time ``last`` as partial result."""
    good = idx[cuts[idx] <= last] if np.any(cuts[idx] <= last) else idx[:1]
    partial = SimulationResult(time=cuts[good], states=X[good].T, model=params, speed=speed,
                               mesh=mesh)
    raise SimulationError(message, time=float(time), reason=reason, partial=partial)

