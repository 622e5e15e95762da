"""Time response of a linear model at one disc speed: from an initial state or an input.

The model (the paper's brake, a model file's family, a closed loop) at a fixed speed is the
LTI system of :func:`brakectl.state_space`; :func:`time_response` propagates it exactly on a
uniform time grid by python-control's ``forced_response`` (the matrix exponential of one
time step, inputs linear between samples), from an initial displacement or velocity of named
states and/or under named input signals (a model file's ``[io]`` inputs: forces, N). It is
the linear counterpart of :func:`brakectl.simulate` (the coupled nonlinear model).

Examples
--------
>>> import brakectl
>>> res = brakectl.time_response(brakectl.preset("paper"), 5.0, 0.01, x0={"q1": 1e-4})
>>> res.states.shape, res.state_labels
((4, 201), ('q1', 'q2', 'q1_dot', 'q2_dot'))
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from brakectl.dynamics.positive import positive_value
from brakectl.feedback.state_space import state_space
from brakectl.models.family import check_speed_limits
from brakectl.models.params import Params
from brakectl.results import describe_model, write_csv

MAX_SAMPLES = 2_000_000
"""Largest number of output samples (duration times sample rate) accepted."""


@dataclass(frozen=True, eq=False, repr=False)
class TimeResponse:
    """A time response of a linear model at one speed.

    Attributes
    ----------
    time : ndarray (k,)
        Sample times (s), from 0.
    states : ndarray (N, k)
        The states (``<dof>`` in the model's units, ``<dof>_dot`` per s) at each sample.
    outputs : ndarray (p, k)
        The model's sensors (:func:`brakectl.state_space` default outputs).
    inputs : ndarray (m, k)
        The input signals applied (zero where none was given).
    state_labels, output_labels, input_labels : tuple of str
    speed : float
        Disc speed (rad/s).
    model
        The model that was simulated.
    """

    time: np.ndarray
    states: np.ndarray
    outputs: np.ndarray
    inputs: np.ndarray
    state_labels: tuple[str, ...]
    output_labels: tuple[str, ...]
    input_labels: tuple[str, ...]
    speed: float
    model: object = field(repr=False)

    def __repr__(self) -> str:
        return (f"TimeResponse({self.time.size} samples to {self.time[-1]:g} s, speed="
                f"{self.speed:g} rad/s, model={describe_model(self.model)})")

    def signal(self, name: str) -> np.ndarray:
        """The samples of one state, output or input by name."""
        for labels, values in ((self.state_labels, self.states),
                               (self.output_labels, self.outputs),
                               (self.input_labels, self.inputs)):
            if name in labels:
                return values[labels.index(name)]
        known = ", ".join((*self.state_labels, *self.output_labels, *self.input_labels))
        raise ValueError(f"unknown signal {name!r}; the response has: {known}")

    def columns(self) -> dict[str, np.ndarray]:
        """Every column of :meth:`to_csv` by name: ``time_s``, the states, then the outputs
        and inputs that are not states."""
        cols = {"time_s": self.time}
        cols.update(zip(self.state_labels, self.states, strict=True))
        for labels, values in ((self.output_labels, self.outputs),
                               (self.input_labels, self.inputs)):
            for name, row in zip(labels, values, strict=True):
                cols.setdefault(name, row)
        return cols

    def to_dict(self) -> dict:
        """``{"speed", "columns": {name: [values]}}`` (JSON-ready)."""
        return {"speed": self.speed,
                "columns": {k: v.tolist() for k, v in self.columns().items()}}

    def to_csv(self, path: str | Path) -> None:
        """One row per sample: ``time_s``, the states, the sensors and the inputs."""
        cols = self.columns()
        write_csv(path, list(cols), ([float(v) for v in row]
                                     for row in np.column_stack(list(cols.values()))))

    def plot(self, names=None, ax=None):
        """The named signals over time, one axes per kind (displacements, velocities,
        forces / moments, other): default the sensors that are not states, at most six (a
        closed loop's: its plant's sensors and the actuator commands), else the
        displacements of the DOFs (at most six). Returns the axes (an array for several
        kinds)."""
        from brakectl.plot.responses import plot_response

        if names is None:
            states = set(self.state_labels)
            names = tuple(n for n in self.output_labels if n not in states)[:6]
            names = names or tuple(n for n in self.state_labels
                                   if f"{n}_dot" in states)[:6] or self.state_labels[:1]
        return plot_response(self, names=names, ax=ax, kinds=self.signal_kinds(names))

    def signal_kinds(self, names) -> dict[str, str]:
        """The axis label of each named signal: its kind, ``displacement``, ``velocity``
        (``<dof>_dot``, or a sensor row on velocities only), ``force`` / ``moment`` (an
        input, or a closed loop's actuator command) or ``other``, with its unit: SI for the
        paper's brake (tilts rad, the rim ``w_rim`` m, moments N m), ``model units`` for a
        model file (its matrices' units)."""
        kinds = self._kinds(names)
        from brakectl.feedback.closed_loop import ClosedLoop

        base = self.model.model if isinstance(self.model, ClosedLoop) else self.model
        if not isinstance(base, Params):
            units = {"displacement": "model units", "velocity": "model units/s",
                     "force": "model units"}
            return {n: f"{k} ({units[k]})" if k in units else k for n, k in kinds.items()}
        out = {}
        for n, k in kinds.items():
            length = n.startswith("w_rim")
            if k == "displacement":
                out[n] = f"displacement ({'m' if length else 'rad'})"
            elif k == "velocity":
                out[n] = f"velocity ({'m/s' if length else 'rad/s'})"
            elif k == "force":
                out[n] = "moment (N m)"
            else:
                out[n] = k
        return out

    def _kinds(self, names) -> dict[str, str]:
        states = self.state_labels
        disp = {i for i, n in enumerate(states) if f"{n}_dot" in states}
        vel = {i for i, n in enumerate(states) if n.endswith("_dot") and n[:-4] in states}
        forces = set(self.input_labels) | set(getattr(self.model, "actuators", ()))
        sensors = [n for n in names if n not in states and n not in forces]
        rows = {}
        if sensors:
            sys = state_space(self.model, self.speed, outputs=sensors)
            D = np.asarray(sys.D).reshape(len(sensors), -1)
            for k, n in enumerate(sensors):
                used = set(np.flatnonzero(np.asarray(sys.C)[k]))
                rows[n] = ("other" if D.size and np.any(D[k]) else
                           "displacement" if used <= disp else
                           "velocity" if used <= vel else "other")
        out = {}
        for n in names:
            if n in forces:
                out[n] = "force"
            elif n in states:
                i = states.index(n)
                out[n] = "displacement" if i in disp else "velocity" if i in vel else "other"
            else:
                out[n] = rows[n]
        return out


def time_response(model, speed: float, duration: float, *, x0=None, inputs=None,
                  sample_rate: float = 20000.0) -> TimeResponse:
    """The response of ``model`` at disc speed ``speed`` over ``duration`` seconds.

    Parameters
    ----------
    model : Params, SpeedFamily or ClosedLoop
        Any model :func:`brakectl.state_space` takes.
    speed : float
        Disc speed (rad/s, > 0).
    duration : float
        Simulated time (s, > 0).
    x0 : mapping of str to float, optional
        Initial values of named states (``{"x3": 1e-6, "x3_dot": 0.0}``); the others start
        at 0.
    inputs : mapping of str to callable or float, optional
        Input signals by name (the model's inputs): a number (a constant force switched on
        at ``t = 0``) or a function of the time array returning one value per sample.
    sample_rate : float
        Output samples per second (Hz).

    Returns
    -------
    TimeResponse

    Raises
    ------
    ValueError
        For an unknown state or input name, neither ``x0`` nor ``inputs`` given, a signal
        that is not one finite value per sample, or too many samples.
    """
    import control as ct

    s = float(check_speed_limits(speed))
    duration = positive_value(duration, "duration", "s")
    rate = positive_value(sample_rate, "sample_rate", "Hz")
    k = round(duration * rate)
    if k + 1 > MAX_SAMPLES:
        raise ValueError(f"{k + 1} samples ({duration:g} s at {rate:g} Hz) are more than "
                         f"{MAX_SAMPLES}; shorten the duration or lower the sample rate")
    if k < 1:
        raise ValueError(f"duration {duration:g} s is shorter than one sample at {rate:g} Hz")
    t = np.arange(k + 1) / rate
    x0, inputs = dict(x0 or {}), dict(inputs or {})
    if not x0 and not inputs:
        raise ValueError("give an initial state (x0) or an input signal: at rest and "
                         "unforced the response is zero")
    sys = state_space(model, s)
    states, ins = tuple(sys.state_labels), tuple(sys.input_labels)
    x = np.zeros(sys.nstates)
    for name, value in x0.items():
        if name not in states:
            shown = ", ".join(states[:12]) + (", ..." if len(states) > 12 else "")
            raise ValueError(f"unknown state {name!r} in the initial state; the states are: "
                             f"{shown}")
        x[states.index(name)] = _finite(value, f"initial {name}")
    u = np.zeros((sys.ninputs, t.size))
    for name, sig in inputs.items():
        if name not in ins:
            raise ValueError(f"unknown input {name!r}; the model's inputs are: "
                             f"{', '.join(ins) or 'none (declare [io] inputs in its model file)'}")
        u[ins.index(name)] = _samples(sig, t, name)
    res = ct.forced_response(sys, T=t, U=u if sys.ninputs else 0.0, X0=x, return_x=True)
    return TimeResponse(time=t, states=np.atleast_2d(np.asarray(res.states, dtype=float)),
                        outputs=np.asarray(res.outputs, dtype=float).reshape(sys.noutputs, -1),
                        inputs=u, state_labels=states, output_labels=tuple(sys.output_labels),
                        input_labels=ins, speed=s, model=model)


def _finite(value, name: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        v = math.nan
    if not math.isfinite(v):
        raise ValueError(f"{name} = {value!r} must be a finite number")
    return v


def _samples(sig: Callable | float | Mapping, t: np.ndarray, name: str) -> np.ndarray:
    if callable(sig):
        try:
            values = np.asarray(sig(t), dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"input {name}: the signal must return numbers") from None
        values = np.broadcast_to(values, t.shape) if values.ndim == 0 else values
    else:
        values = np.full(t.shape, _finite(sig, f"input {name}"))
    if values.shape != t.shape:
        raise ValueError(f"input {name}: the signal gave shape {values.shape}, expected one "
                         f"value per sample ({t.size})")
    if not np.all(np.isfinite(values)):
        raise ValueError(f"input {name}: the signal has non-finite values")
    return values
