"""Results of a time response of the coupled model: the response, its spectra, the error.

:class:`SimulationResult` (python-control-style ``time``, ``states``, ``outputs``),
:class:`Spectrum` of one of its signals, :class:`SimulationError` (a run that stopped early,
with its partial result), :func:`signal_unit` of a state or output.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from brakectl.models.coupled import DOFS, I_Q3, coupled_matrices
from brakectl.models.mesh_stiffness import MeshStiffness
from brakectl.models.params import Params
from brakectl.results import column, describe_model, write_csv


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
        >>> from brakectl.dynamics.simulation_result import Spectrum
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
        """Time signals of the named states/outputs, one axes per SI unit
        (:func:`signal_unit`; see :func:`brakectl.plot.responses.plot_response`)."""
        from brakectl.plot.responses import plot_response

        return plot_response(self, names=names, ax=ax,
                             kinds={n: f"signal ({signal_unit(n)})" for n in names})
