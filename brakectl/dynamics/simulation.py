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

Examples
--------
>>> import brakectl
>>> res = brakectl.simulate(brakectl.preset("paper"), speed=4.0, duration=0.01)
>>> res.states.shape, res.state_labels[5]
((16, 201), 'q1')
"""

from __future__ import annotations

import functools
import hashlib
import math
import os
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import casadi as ca
import numpy as np

from brakectl.models.coupled import (
    BRAKE,
    DOFS,
    DRIVETRAIN,
    I_Q3,
    CoupledMatrices,
    coupled_matrices,
    static_equilibrium,
)
from brakectl.models.family import check_speed_limits
from brakectl.models.mesh_stiffness import MeshStiffness, mesh_stiffness
from brakectl.models.params import Params
from brakectl.results import column, describe_model, write_csv

PATTERN = tuple(sorted(
    ((0, 0), (1, 1), (2, 2), (2, 3), (3, 2), (3, 3), (4, 4), (4, 7), (7, 4), (7, 7),
     (5, 5), (5, 6), (6, 5), (6, 6)),
    key=lambda rc: (rc[1], rc[0]),
))
"""Structural nonzeros of ``K_s`` and ``C_s`` (column-major, CasADi's storage order)."""

N_DATA = 8 + 2 * len(PATTERN) + 8 + 4 + 8
"""Length of the model-data vector ``p``: 1/M, K_s, C_s, L, (c_m, C1, I_D3, speed), F."""

CHUNK = 2000
"""Pieces (output samples plus switches) integrated per call into CasADi."""


class SimulationError(ValueError):
    """The time response stopped early: the integration diverged or the disc speed reached 0.

    Attributes
    ----------
    time : float
        Simulated time (s) at which it stopped.
    reason : str
    partial : SimulationResult
        What was computed up to the last valid sample.
    """

    def __init__(self, message: str, time: float, reason: str, partial: SimulationResult):
        super().__init__(message)
        self.time = time
        self.reason = reason
        self.partial = partial


def model_data(cm: CoupledMatrices, speed: float) -> np.ndarray:
    """The numeric model-data vector ``p`` the CasADi right-hand side takes."""
    rows, cols = zip(*PATTERN, strict=True)
    for name, mat in (("K_s", cm.K_s), ("C_s", cm.C_s)):
        outside = mat.copy()
        outside[rows, cols] = 0.0
        if np.any(outside):
            raise ValueError(f"{name} has entries outside the coupled model's pattern")
    return np.concatenate([
        1.0 / np.diag(cm.M), cm.K_s[rows, cols], cm.C_s[rows, cols], cm.L,
        [cm.c_m, cm.C1[5, 5], cm.G[5, 6], speed], cm.F,
    ])


@functools.cache
def _functions() -> tuple[ca.Function, ca.Function]:
    """``rhs(x, p, k)`` and one extrapolation step ``step(x0, p, k, h)`` (built once)."""
    x = ca.SX.sym("x", 16)
    p = ca.SX.sym("p", N_DATA)
    k = ca.SX.sym("k")
    h = ca.SX.sym("h")
    n = len(PATTERN)
    minv = p[0:8]
    rows, cols = zip(*PATTERN, strict=True)
    sp = ca.Sparsity.triplet(8, 8, list(rows), list(cols))
    Ks = ca.SX(sp, p[8:8 + n])
    Cs = ca.SX(sp, p[8 + n:8 + 2 * n])
    L = p[8 + 2 * n:16 + 2 * n]
    c_m, c1, i_d3, speed = (p[16 + 2 * n + i] for i in range(4))
    F = p[20 + 2 * n:28 + 2 * n]

    def f(xx):
        q, v = xx[:8], xx[8:]
        W = speed + v[I_Q3]
        mesh = k * ca.dot(L, q) + c_m * ca.dot(L, v)
        brake = ca.vertcat(0, 0, 0, 0, 0, c1 / W * v[5] + W * i_d3 * v[6],
                           -W * i_d3 * v[5], 0)
        force = F - ca.mtimes(Ks, q) - ca.mtimes(Cs, v) - L * mesh - brake
        return ca.vertcat(v, minv * force)

    rhs = ca.Function("coupled_rhs", [x, p, k], [f(x)], ["x", "p", "k"], ["xdot"])
    step = ca.Function("coupled_step", [x, p, k, h], [extrapolation_step(f, x, h)],
                       ["x0", "p", "k", "h"], ["xf"])
    return rhs, step


SEQUENCE = (2, 4, 6, 8, 10, 12, 14)
"""Midpoint substeps of the Gragg-Bulirsch-Stoer extrapolation (order 2 len = 14)."""

STEP_LIMIT = 3.0
"""Largest ``h |lambda|`` admitted for the fixed-order step (an accuracy limit).

On ``y' = lambda y`` one step multiplies ``y`` by a polynomial ``R(z)`` of degree 14 in
``z = h lambda``. In the left half-disc ``|z| <= 3`` it differs from ``exp(z)`` by at most
1.1e-5 (worst on the imaginary axis; 2.5e-8 at ``|z| = 2``, 8e-4 at 4) and ``|R(z)|`` stays
below ``1 + 3.5e-6``; it blows up beyond ``|z|`` = 6.3 on the imaginary axis. Only the
tilts are integrated by this step (the drivetrain is exact), but they see ``W(t)``, which
varies at the drivetrain's frequencies inside a step, and the extrapolation treats that
time dependence like a mode of the same frequency; so ``lambda`` is still checked over the
whole model's linearisation (``W = speed``, ``k_min`` and ``k_max``). For the drivetrain the
limit is no longer an accuracy limit (it is exact at any step); the paper preset's default
step has ``h |lambda| = 2.2`` (7.1 kHz at ``k_max``).
"""

def extrapolation_step(f, x, h, timed=False):
    """One step of Gragg-Bulirsch-Stoer extrapolation (fixed order 14, no step control).

    Gragg's modified midpoint rule with ``n`` substeps has an error expansion in even
    powers of ``h / n``; Aitken-Neville extrapolation of the results for the ``n`` of
    :data:`SEQUENCE` to ``h / n -> 0`` removes its first six terms. 50 evaluations of
    ``f`` per step (``f(x)`` is shared). With ``timed``, ``f`` is called as ``f(z, s)``,
    ``s`` the evaluation time as a :class:`~fractions.Fraction` of the step (one of
    :data:`NODES`).
    """
    def g(z, s):
        return f(z, s) if timed else f(z)

    f0 = g(x, Fraction(0))
    rows = []
    for i, n in enumerate(SEQUENCE):
        hs = h / n
        z_prev, z = x, x + hs * f0
        for j in range(1, n):
            z_prev, z = z, z_prev + 2 * hs * g(z, Fraction(j, n))
        row = [z]
        for j in range(1, i + 1):
            ratio = (n / SEQUENCE[i - j]) ** 2
            row.append(row[j - 1] + (row[j - 1] - rows[i - 1][j - 1]) / (ratio - 1))
        rows.append(row)
    return rows[-1][-1]


NODES = tuple(sorted({Fraction(j, n) for n in SEQUENCE for j in range(n)}))
"""The 36 times (fractions of the step) at which one extrapolation step evaluates ``f``."""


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
    n = len(PATTERN)
    minv = p[5:7]
    rows, cols = zip(*PATTERN, strict=True)
    sp = ca.Sparsity.triplet(8, 8, list(rows), list(cols))
    Ks = ca.densify(ca.SX(sp, p[8:8 + n]))[5:7, 5:7]
    Cs = ca.densify(ca.SX(sp, p[8 + n:8 + 2 * n]))[5:7, 5:7]
    c1, i_d3 = p[16 + 2 * n + 1], p[16 + 2 * n + 2]
    F = p[20 + 2 * n + 5:20 + 2 * n + 7]
    where = {s: i for i, s in enumerate(NODES)}

    def f(z, s):
        q, v = z[:2], z[2:]
        W = w[where[s]]
        brake = ca.vertcat(c1 / W * v[0] + W * i_d3 * v[1], -W * i_d3 * v[0])
        return ca.vertcat(v, minv * (F - ca.mtimes(Ks, q) - ca.mtimes(Cs, v) - brake))

    return ca.Function("tilt_step", [xt, p, w, h], [extrapolation_step(f, xt, h, timed=True)],
                       ["xt0", "p", "w", "h"], ["xt"])


def compiled(fn: ca.Function) -> ca.Function:
    """``fn`` compiled to C and loaded, cached on disk by a hash of its source; ``fn``
    itself when no C compiler works (the results are the same, only slower)."""
    cc = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")
    if cc is None:
        return fn
    gen = ca.CodeGenerator(f"{fn.name()}.c", {"with_header": False})
    gen.add(fn)
    source = gen.dump()
    key = hashlib.sha256((source + cc).encode()).hexdigest()[:16]
    root = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "brakectl"
    lib = root / f"{fn.name()}-{key}.so"
    try:
        if not lib.exists():
            root.mkdir(parents=True, exist_ok=True)
            with tempfile.TemporaryDirectory(dir=root) as tmp:
                c_file, so_file = Path(tmp) / "f.c", Path(tmp) / "f.so"
                c_file.write_text(source, encoding="utf-8")
                done = subprocess.run([cc, "-O2", "-shared", "-fPIC", "-o", str(so_file),
                                       str(c_file)], capture_output=True, check=False)
                if done.returncode != 0:
                    return fn
                os.replace(so_file, lib)
        return ca.external(fn.name(), str(lib))
    except (OSError, RuntimeError):
        return fn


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
    >>> from brakectl.dynamics.simulation import coupled_rhs, model_data
    >>> p = model_data(brakectl.coupled_matrices(brakectl.preset("paper")), 4.0)
    >>> xdot = coupled_rhs()(np.zeros(16), p, 1.6e8)
    >>> round(float(xdot[8 + 2]), 6)   # T_m / I_M on the motor
    4651.162791
    """
    return _functions()[0]


@dataclass(frozen=True, eq=False, repr=False)
class Spectrum:
    """One-sided amplitude spectrum of a signal (Hann window, amplitude-corrected).

    A sinusoid of amplitude ``a`` at a bin frequency shows as a peak of height ``a``.
    """

    frequency_hz: np.ndarray
    amplitude: np.ndarray
    signal: str
    unit: str
    model: Params | None = None
    """The model whose response was analysed (``None`` for a spectrum of a given array)."""

    def __repr__(self) -> str:
        f, a = self.peaks(1)
        top = f", largest peak {a[0]:.3g} {self.unit} at {f[0]:.6g} Hz" if f.size else ""
        return (f"Spectrum({self.signal}: {self.frequency_hz.size} bins to "
                f"{self.frequency_hz[-1]:.6g} Hz{top})")

    def to_dict(self) -> dict:
        """JSON-ready: ``{"signal", "unit", "frequency_hz": [...], "amplitude": [...]}``."""
        return {"signal": self.signal, "unit": self.unit,
                "frequency_hz": self.frequency_hz.tolist(), "amplitude": self.amplitude.tolist()}

    def to_csv(self, path: str | Path) -> None:
        """Write columns ``frequency_hz`` and ``amplitude_<unit>`` (``amplitude_rad``)."""
        write_csv(path, ["frequency_hz", column("amplitude", self.unit)],
                  zip(self.frequency_hz, self.amplitude, strict=True))

    def plot(self, ax=None, **kwargs):
        """Amplitude against frequency (see :func:`brakectl.plot.responses.plot_spectrum`)."""
        from brakectl.plot.responses import plot_spectrum

        return plot_spectrum(self, ax=ax, **kwargs)

    def peaks(self, count: int = 3, fmin: float = 0.0, fmax: float | None = None):
        """The ``count`` largest local maxima with ``fmin <= f <= fmax`` (Hz), largest first.

        Returns
        -------
        frequency_hz, amplitude : ndarray
            Bin frequencies and heights of the peaks.

        Examples
        --------
        >>> import numpy as np
        >>> from brakectl.dynamics.simulation import Spectrum
        >>> sp = Spectrum(np.arange(6.0), np.array([9, 1, 3, 2, 5, 4.0]), "x", "m")
        >>> sp.peaks(2)[0].tolist()
        [4.0, 2.0]
        """
        f, a = self.frequency_hz, self.amplitude
        inner = np.arange(1, a.size - 1)
        is_peak = (a[inner] > a[inner - 1]) & (a[inner] >= a[inner + 1])
        i = inner[is_peak & (f[inner] >= fmin) & (f[inner] <= (np.inf if fmax is None
                                                                 else fmax))]
        i = i[np.argsort(a[i], kind="stable")[::-1][:count]]
        return f[i], a[i]


def signal_unit(name: str) -> str:
    """SI unit of a state or output of :class:`SimulationResult`: m and m/s for the bearing
    coordinates ``y1, y2``, rad and rad/s for the rotations, N for ``mesh_force``."""
    if name == "mesh_force":
        return "N"
    base = name.removesuffix("_dot")
    length = base in ("y1", "y2")
    if name.endswith(("_dot", "_speed")):
        return "m/s" if length else "rad/s"
    return "m" if length else "rad"


_OUTPUTS = ("motor_speed", "pinion_speed", "wheel_speed", "disc_speed", "mesh_force")


@dataclass(frozen=True, eq=False, repr=False)
class SimulationResult:
    """A time response of the coupled model, named as python-control's ``TimeResponseData``.

    Attributes
    ----------
    time : ndarray (n,)
        Time (s), uniform.
    states : ndarray (16, n)
        One row per state of :attr:`state_labels`: the eight coordinates in the order of
        :data:`brakectl.models.coupled.DOFS` (rotations: deviations from the nominal
        rotation), then their velocities (``q1_dot``, ...).
    model : Params
    speed : float
        Nominal disc speed (rad/s).
    mesh : MeshStiffness

    Examples
    --------
    >>> import brakectl
    >>> res = brakectl.simulate(brakectl.preset("paper"), 12.0, 0.01)
    >>> res.states.shape, res.outputs.shape, res.output_labels[3]
    ((16, 201), (5, 201), 'disc_speed')
    >>> list(res.to_pandas().columns[:3])
    ['time', 'y1', 'y2']
    """

    time: np.ndarray
    states: np.ndarray
    model: Params
    speed: float
    mesh: MeshStiffness

    state_labels = (*DOFS, *(f"{d}_dot" for d in DOFS))
    output_labels = _OUTPUTS

    def __repr__(self) -> str:
        return (f"SimulationResult({self.time.size} samples, 0..{self.time[-1]:.6g} s, "
                f"speed {self.speed:g} rad/s, model={describe_model(self.model)})")

    def state(self, name: str) -> np.ndarray:
        """One coordinate (``"q1"``) or velocity (``"q1_dot"``) as an array."""
        if name not in self.state_labels:
            raise ValueError(f"unknown state {name!r}; states are: {', '.join(self.state_labels)}")
        return self.states[self.state_labels.index(name)]

    @property
    def outputs(self) -> np.ndarray:
        """Outputs (5, n), one row per :attr:`output_labels`: absolute angular velocities
        (rad/s) and the mesh force (N).

        ``motor_speed``, ``pinion_speed`` (nominal ``speed R_r / R_p`` plus deviation),
        ``wheel_speed``, ``disc_speed`` (``W = speed + q3'``) and ``mesh_force``
        ``k(t) L q + c_m L q'``.
        """
        g = self.model.gear
        pin = self.speed * g.R_r / g.R_p
        cm = coupled_matrices(self.model)
        q, v = self.states[:8], self.states[8:]
        return np.vstack([pin + v[2], pin + v[3], self.speed + v[4], self.speed + v[I_Q3],
                          self.mesh.k(self.time) * (cm.L @ q) + cm.c_m * (cm.L @ v)])

    def to_pandas(self):
        """A ``pandas.DataFrame``: column ``time``, then every state and output by label."""
        import pandas as pd

        data = {"time": self.time, **dict(zip(self.state_labels, self.states, strict=True)),
                **dict(zip(self.output_labels, self.outputs, strict=True))}
        return pd.DataFrame(data)

    def to_dict(self) -> dict:
        """JSON-ready: ``{"speed", "time": [...], "states": {label: [...]}, "outputs":
        {label: [...]}}``."""
        return {"speed": self.speed, "time": self.time.tolist(),
                "states": {k: v.tolist() for k, v in zip(self.state_labels, self.states,
                                                         strict=True)},
                "outputs": {k: v.tolist() for k, v in zip(self.output_labels, self.outputs,
                                                          strict=True)}}

    def signal(self, name: str) -> np.ndarray:
        """A state (see :meth:`state`) or an output (see :attr:`outputs`) by name."""
        if name in self.output_labels:
            return self.outputs[self.output_labels.index(name)]
        return self.state(name)

    def spectrum(self, name: str, start: float = 0.0) -> Spectrum:
        """Amplitude spectrum of signal ``name`` from time ``start`` (s) on (mean removed).

        Examples
        --------
        >>> import brakectl
        >>> res = brakectl.simulate(brakectl.preset("paper"), 12.0, 0.05)
        >>> sp = res.spectrum("theta_P_dot")
        >>> float(sp.frequency_hz[1]) > 0
        True
        """
        x = self.signal(name)[self.time >= start]
        if x.size < 4:
            raise ValueError(f"spectrum: fewer than 4 samples after start = {start:g} s")
        dt = self.time[1] - self.time[0]
        w = np.hanning(x.size)
        amp = 2 * np.abs(np.fft.rfft((x - x.mean()) * w)) / w.sum()
        freq = np.fft.rfftfreq(x.size, dt)
        return Spectrum(frequency_hz=freq, amplitude=amp, signal=name, unit=signal_unit(name),
                        model=self.model)

    @property
    def csv_header(self) -> tuple[str, ...]:
        """``time_s``, then each state with its unit: ``y1_m``, ..., ``q3_rad``, ``y1_dot_m_s``,
        ..., ``q3_dot_rad_s`` (docs/results.md)."""
        return ("time_s", *(column(k, signal_unit(k)) for k in self.state_labels))

    def to_csv(self, path: str | Path) -> None:
        """Write :attr:`csv_header`: the time, the eight coordinates and their velocities."""
        write_csv(path, self.csv_header, np.column_stack([self.time, self.states.T]))

    def plot(self, names=("theta_M_dot", "q3_dot", "q1"), ax=None):
        """Time signals of the named states/outputs (see
        :func:`brakectl.plot.responses.plot_response`)."""
        from brakectl.plot.responses import plot_response

        return plot_response(self, names=names, ax=ax)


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


DRIVE = np.array([*DRIVETRAIN, *(8 + i for i in DRIVETRAIN)])
"""Drivetrain coordinates and velocities in the state vector (they are linear in ``x``)."""

TILT = np.array([5, 6, 13, 14])
"""Tilts ``q1, q2`` and their velocities in the state vector."""

_Q3 = int(np.flatnonzero(DRIVE == 8 + I_Q3)[0])

def _augmented(cm: CoupledMatrices, k: float) -> np.ndarray:
    """The drivetrain's affine system ``[z; 1]' = [[A, b], [0, 0]] [z; 1]`` at ``k`` (13 x 13).

    ``A`` is the drivetrain block of the linearisation: the drivetrain rows do not contain
    the tilts, and ``W`` enters only the tilt rows, so it is exact for the nonlinear model.
    """
    if np.any(cm.L[BRAKE]) or np.any(cm.K_s[np.ix_(DRIVETRAIN, range(5, 7))]) or np.any(
            cm.C_s[np.ix_(DRIVETRAIN, range(5, 7))]):
        raise ValueError("the tilts act on the drivetrain: the coupled model's split fails")
    A = cm.state_matrix(1.0, k)[np.ix_(DRIVE, DRIVE)]
    aug = np.zeros((13, 13))
    aug[:12, :12] = A
    aug[:12, 12] = cm.input_vector()[DRIVE]
    return aug


def _eigen(cm, k: float):
    """``(lam, V, Vinv, x_eq)`` of the drivetrain at ``k``: ``z(tau) = x_eq + V exp(lam tau)
    Vinv (z(0) - x_eq)``."""
    aug = _augmented(cm, k)
    A, b = aug[:12, :12], aug[:12, 12]
    lam, V = np.linalg.eig(A)
    return lam, V, np.linalg.inv(V), np.linalg.lstsq(A, -b, rcond=None)[0]


BLOCK = 64
"""Equal pieces propagated per matrix product in :func:`_drivetrain` (powers 1..BLOCK)."""


def _common_length(h: np.ndarray) -> tuple[float, np.ndarray]:
    """The common piece length ``h0`` and which pieces have it (to rounding of the cuts)."""
    h0 = float(np.median(h))
    return h0, np.abs(h - h0) <= 1e-9 * h0


def _expm(aug: np.ndarray, taus: np.ndarray, dtype=np.longdouble) -> np.ndarray:
    """``expm(aug * tau)`` for every ``tau`` (m, 13, 13): balanced (a diagonal similarity,
    LAPACK ``gebal``), scaled to norm <= 1/2, Taylor series to degree 18 (truncation below
    1e-22), squared back, in ``dtype``: extended precision (``np.longdouble``) for the
    propagator applied 20,000 times in a row, so that it is right to the last bit of a
    double; ``float`` for the pieces cut by a switch (each applied once). Batched
    in numpy: ``scipy.linalg.expm`` one matrix at a time costs more than the integration on
    a loaded machine (OpenBLAS threads), and its last bits add up along the free rotation."""
    from scipy.linalg import matrix_balance

    B, T = matrix_balance(aug, permute=False)
    d = np.diag(T).astype(dtype)
    norm = np.abs(B).sum(axis=0).max() * np.max(taus)
    squarings = max(0, math.ceil(math.log2(max(norm, 1e-300) / 0.5)))
    X = B.astype(dtype)[None] * (np.asarray(taus, dtype=dtype)
                                 / dtype(2) ** squarings)[:, None, None]
    E = np.broadcast_to(np.eye(13, dtype=dtype), X.shape).copy()
    term = E.copy()
    for j in range(1, 19):
        term = term @ X / j
        E += term
    for _ in range(squarings):
        E = E @ E
    return d[None, :, None] * E / d[None, None, :]


def _drivetrain(cm, mesh, k, h, z0) -> np.ndarray:
    """Drivetrain states (n, 12) at the piece ends, exact: the propagator of a piece is the
    matrix exponential of the augmented affine system at its stiffness (:func:`_expm`): one
    per stiffness for the common length ``h0`` (runs of such pieces go by its powers,
    :data:`BLOCK` at a time), one for each piece cut by a switch."""
    n = h.size
    h0, full = _common_length(h)
    key = np.where(full, (k == mesh.k_max).astype(int), 2 + np.arange(n))
    starts = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
    ends = np.r_[starts[1:], n]
    powers, cut = {}, {}
    for kk in (mesh.k_min, mesh.k_max):
        sel = np.flatnonzero(~full & (k == kk))
        aug = _augmented(cm, kk)
        if sel.size:
            cut.update(zip(sel.tolist(), _expm(aug, h[sel], float), strict=True))
        P = np.empty((BLOCK, 13, 13), dtype=np.longdouble)
        P[0] = _expm(aug, np.array([h0]))[0]
        for i in range(1, BLOCK):
            P[i] = P[0] @ P[i - 1]
        powers[kk] = P.astype(float)
    Z = np.empty((n + 1, 13))
    Z[0] = np.append(z0, 1.0)
    for s, e in zip(starts.tolist(), ends.tolist(), strict=True):
        if not full[s]:
            Z[s + 1] = cut[s] @ Z[s]
            continue
        P = powers[k[s]]
        m = e - s
        nb = -(-m // BLOCK)
        S = np.empty((nb, 13))
        S[0] = Z[s]
        for i in range(1, nb):
            S[i] = P[-1] @ S[i - 1]
        Z[s + 1:e + 1] = np.einsum("bij,nj->nbi", P, S).reshape(-1, 13)[:m]
    return Z[1:, :12]


def _q3_dot_at_nodes(cm, mesh, k, h, Z) -> np.ndarray:
    """``q3'`` at the :data:`NODES` of every piece (n, 36) from the drivetrain state ``Z``
    at the piece starts: ``x_eq + Re sum_i c_i exp(lambda_i s h)`` with the
    eigen-decomposition of the piece's drivetrain matrix (exact up to rounding)."""
    s = np.array([float(x) for x in NODES])
    out = np.empty((h.size, s.size))
    for kk in (mesh.k_min, mesh.k_max):
        sel = k == kk
        if not sel.any():
            continue
        lam, V, Vinv, x_eq = _eigen(cm, kk)
        d = Z[sel] - x_eq
        h0, same = _common_length(h)
        same = same[sel]
        res = np.empty((d.shape[0], s.size))
        # pieces of the common length: one real (36, 12) map, built once
        rows = np.real((V[_Q3][None, :] * np.exp(np.outer(s * h0, lam))) @ Vinv)
        res[same] = _blocked_product(d[same], rows.T)
        if (~same).any():
            c = (d[~same] @ Vinv.T) * V[_Q3]
            e = np.exp(lam[None, :, None] * (h[sel][~same, None] * s)[:, None, :])
            res[~same] = np.real(np.einsum("ni,nij->nj", c, e))
        out[sel] = res + x_eq[_Q3]
    return out


def _blocked_product(a: np.ndarray, b: np.ndarray, rows: int = 512) -> np.ndarray:
    """``a @ b`` in blocks of ``rows`` rows: small enough that OpenBLAS stays on one thread
    (on a loaded machine its threads made the single product 30x slower)."""
    out = np.empty((a.shape[0], b.shape[1]))
    for i in range(0, a.shape[0], rows):
        np.matmul(a[i:i + rows], b, out=out[i:i + rows])
    return out


def _stop(message, time, reason, X, cuts, idx, last, params, speed, mesh):
    """Raise :class:`SimulationError` with the samples up to time ``last`` as partial result."""
    good = idx[cuts[idx] <= last] if np.any(cuts[idx] <= last) else idx[:1]
    partial = SimulationResult(time=cuts[good], states=X[good].T, model=params, speed=speed,
                               mesh=mesh)
    raise SimulationError(message, time=float(time), reason=reason, partial=partial)


def positive_value(value, name: str, unit: str) -> float:
    """``value`` as a float, or a one-line ``ValueError`` naming ``name`` and its ``unit``
    when it is not a finite number > 0 (the simulators' durations, rates and steps)."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number ({unit}), got {value!r}") from None
    if not math.isfinite(v) or v <= 0:
        raise ValueError(f"{name} = {value!r} must be a finite number > 0 ({unit})")
    return v
