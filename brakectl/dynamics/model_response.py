"""Time responses of a model file: a linear :class:`~brakectl.SpeedFamily` or a nonlinear model.

``M q'' + C(speed) q' + K(speed) q + f(q, q', speed) = 0`` (``f = 0`` for a linear family)
integrated at a fixed speed by CasADi's ``cvodes`` (BDF, variable order and step) on the
first-order right-hand side of :func:`brakectl.models.nonlinear_rhs.first_order_rhs`, the
same ``F`` the limit-cycle continuation collocates. :func:`brakectl.simulate` calls this for
every model that is not the paper's brake.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from brakectl.dynamics.positive import positive_value
from brakectl.models.family import check_speed_limits
from brakectl.results import describe_model

MAX_SAMPLES = 10_000_000
"""Most output samples one response keeps."""

MAX_STEPS_PER_SAMPLE = 50_000
"""Most cvodes steps between two output samples; beyond, the response is refused as
diverging (a finite-time blow-up shrinks the steps without end)."""


@dataclass(frozen=True, eq=False)
class ModelResponse:
    """A time response of a model file, named as python-control's ``TimeResponseData``.

    Attributes
    ----------
    time : ndarray (k,)
        Time (s), uniform.
    states : ndarray (2n, k)
        The DOFs, then their velocities (:attr:`state_labels`: ``x1``, ..., ``x1_dot``, ...).
    model : SpeedFamily or NonlinearModel
    speed : float
        Disc speed (rad/s).

    Examples
    --------
    >>> import numpy as np, brakectl
    >>> fam = brakectl.SpeedFamily.from_terms({"M": np.eye(1), "K0": np.pi**2 * np.eye(1)})
    >>> res = brakectl.simulate(fam, 1.0, 1.0, x0=[1.0, 0.0], sample_rate=100)
    >>> round(float(res.state("q1")[-1]), 6)      # cos(pi t) at t = 1
    -1.0
    """

    time: np.ndarray
    states: np.ndarray
    model: object
    speed: float

    @property
    def state_labels(self) -> tuple[str, ...]:
        dofs = tuple(self.model.dofs)
        return (*dofs, *(f"{d}_dot" for d in dofs))

    @property
    def output_labels(self) -> tuple[str, ...]:
        """The outputs are the DOFs' displacements."""
        return tuple(self.model.dofs)

    @property
    def outputs(self) -> np.ndarray:
        return self.states[: len(self.output_labels)]

    # python-control's names
    @property
    def t(self) -> np.ndarray:
        return self.time

    @property
    def x(self) -> np.ndarray:
        return self.states

    @property
    def y(self) -> np.ndarray:
        return self.outputs

    def __repr__(self) -> str:
        return (f"ModelResponse({self.time.size} samples, 0..{self.time[-1]:.6g} s, "
                f"speed {self.speed:g} rad/s, model={describe_model(self.model)})")

    def state(self, name: str) -> np.ndarray:
        """One DOF (``"x1"``) or velocity (``"x1_dot"``) as an array."""
        if name not in self.state_labels:
            raise ValueError(f"unknown state {name!r}; states are: {', '.join(self.state_labels)}")
        return self.states[self.state_labels.index(name)]

    signal = state

    def to_dict(self) -> dict:
        """JSON-ready: ``{"speed", "time": [...], "states": {label: [...]}}``."""
        return {"speed": self.speed, "time": self.time.tolist(),
                "states": {k: v.tolist() for k, v in zip(self.state_labels, self.states,
                                                         strict=True)}}

    def to_csv(self, path: str | Path) -> None:
        """Write columns ``time_s`` and every state by label (docs/results.md; in the DOFs'
        units: a model file does not name them)."""
        from brakectl.results import column, write_csv

        write_csv(path, [column("time", "s"), *self.state_labels],
                  [[float(v) for v in row] for row in np.column_stack([self.time, self.states.T])])

    def plot(self, names=None, ax=None):
        """Time signals of the named states (default: every DOF's displacement), one axes
        for the displacements and one for the velocities (``<dof>_dot``) if both are named;
        in the DOFs' unit (the model's ``dof_units``, else "model units")."""
        from brakectl.plot.responses import plot_response

        names = self.output_labels if names is None else tuple(names)
        units = dict(zip(self.model.dofs, getattr(self.model, "dof_units", None)
                         or ["model units"] * len(self.model.dofs), strict=True))
        kinds = {n: (f"velocity ({units[n[:-4]]}/s)" if n.endswith("_dot")
                     and n[:-4] in units else f"displacement ({units.get(n, 'model units')})")
                 for n in names}
        return plot_response(self, names=names, ax=ax, kinds=kinds)


def initial_state(model, x0) -> np.ndarray:
    """``x0`` as the 2n-state: 2n values (DOFs then velocities) or n (DOFs, at rest)."""
    n = len(model.dofs)
    if x0 is None:
        raise ValueError(f"simulate: a model file needs x0 (its {n} DOFs, or its {2 * n} "
                         "DOFs and velocities): its equilibrium q = 0 does not move")
    try:
        x = np.asarray(x0, dtype=float).ravel()
    except (TypeError, ValueError):
        raise ValueError(f"x0 must be numbers, got {x0!r}") from None
    if x.size == n:
        x = np.concatenate([x, np.zeros(n)])
    if x.size != 2 * n or not np.all(np.isfinite(x)):
        raise ValueError(f"x0 must hold {n} DOFs or {2 * n} DOFs and velocities (finite), "
                         f"got {x.size} values")
    return x


def simulate_model(model, speed: float, duration: float, *, x0=None,
                   sample_rate: float = 20000.0, rtol: float = 1e-12) -> ModelResponse:
    """Time response of a model file (see the module documentation).

    Parameters
    ----------
    model : SpeedFamily or NonlinearModel
    speed, duration : float
        Disc speed (rad/s) and simulated time (s).
    x0 : array_like
        Initial DOFs (n) or DOFs and velocities (2n).
    sample_rate : float
        Output samples per second (Hz).
    rtol : float
        Relative tolerance of ``cvodes`` (of each step: the error of the response grows
        with the periods integrated, measured 1e-10 of the largest displacement after a
        few periods and 2e-9 after 30, ``docs/nonlinear.md``); the absolute tolerance is
        ``rtol`` times ``1e-3`` of the largest initial displacement and velocity (per kind
        of state; at rest, the displacement times the fastest undamped frequency).

    Raises
    ------
    ValueError
        Bad arguments, a complex family.
    """
    import casadi as ca

    from brakectl.models.nonlinear_rhs import first_order_rhs

    speed = float(check_speed_limits(speed))
    duration = positive_value(duration, "duration", "s")
    sample_rate = positive_value(sample_rate, "sample_rate", "Hz")
    rtol = positive_value(rtol, "rtol", "-")
    x = initial_state(model, x0)
    n_out = int(math.floor(duration * sample_rate + 1e-9)) + 1
    if n_out < 2:
        raise ValueError(f"duration = {duration:g} s is shorter than one sample "
                         f"(1/{sample_rate:g} s)")
    if n_out > MAX_SAMPLES:
        raise ValueError(f"duration {duration:g} s at sample_rate {sample_rate:g} Hz is "
                         f"{n_out:.3g} samples, more than {MAX_SAMPLES:.0e}")
    t_out = np.arange(n_out) / sample_rate
    F = first_order_rhs(model)
    n = len(model.dofs)
    xs, ps = ca.SX.sym("x", 2 * n), ca.SX.sym("p")
    scale = np.concatenate([np.full(n, np.abs(x[:n]).max()), np.full(n, np.abs(x[n:]).max())])
    if not scale[n:].any():  # at rest: velocities of the size the stiffness gives
        lin = model if not hasattr(model, "linear_family") else model.linear_family()
        w = float(np.sqrt(np.abs(np.linalg.eigvals(
            np.linalg.solve(np.asarray(lin.dense().M), np.asarray(lin.dense().stiffness(speed)))
        )).max()))
        scale[n:] = w * scale[:n].max()
    if not scale.any():
        return ModelResponse(time=t_out, states=np.zeros((2 * n, n_out)), model=model,
                             speed=speed)
    # scaled states: cvodes' scalar absolute tolerance then fits displacements and velocities
    sc = np.where(scale > 0, scale, 1.0)
    ode = F(sc * xs, ps) / sc
    opts = {"abstol": 1e-3 * rtol, "reltol": rtol, "max_num_steps": MAX_STEPS_PER_SAMPLE,
            "disable_internal_warnings": True}
    integ = ca.integrator("I", "cvodes", {"x": xs, "p": ps, "ode": ode}, 0.0, t_out[1:], opts)
    try:
        out = integ(x0=x / sc, p=speed)
    except RuntimeError:
        raise ValueError(
            f"simulate: the integration of {describe_model(model)} from this x0 failed "
            f"(cvodes took more than {MAX_STEPS_PER_SAMPLE} steps for one sample): the state "
            "grows without bound (a softening spring can) or the model is too stiff for "
            "the tolerance") from None
    X = np.column_stack([x, sc[:, None] * np.asarray(out["xf"])])
    if not np.all(np.isfinite(X)):
        raise ValueError(f"simulate: the response of {describe_model(model)} from this x0 is "
                         "no longer finite: the state grows without bound")
    return ModelResponse(time=t_out, states=X, model=model, speed=speed)
