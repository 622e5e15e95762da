"""The brake with a controller in the loop, as a first-order speed family.

The plant is the brake (the paper's :class:`~brakectl.Params`, or any
:class:`~brakectl.SpeedFamily` with its model file's ``[io]`` inputs and sensors or given
input and output matrices) in first-order form
``x' = A(s) x + B u``, ``y = C x``; the controller is an LTI system in python-control's
negative-feedback convention (as ``control.feedback(plant, controller)``)

    xc' = Ac xc + Bc y,        u = -gain (Cc xc + Dc y),

optionally behind a first-order actuator lag ``tau ua' = u - ua``. Plant and controller
are joined by signal name: the controller's inputs are plant outputs (sensors), its outputs
plant inputs (actuators). Because ``A(s) = A0 + A1/s + s A2 + s^2 A3`` and the controller
enters linearly, the closed loop is a :class:`~brakectl.models.state_family.StateFamily`
of states ``[x, xc, ua]``, and every analysis (poles, certified critical speeds,
boundaries, maps) works on it. See docs/model.md, "Feedback".

Examples
--------
>>> import numpy as np, brakectl
>>> cl = brakectl.closed_loop(brakectl.preset("paper"), 1.0 * np.eye(2),
...                           sensors=("q1_dot", "q2_dot"))
>>> cl.states
('q1', 'q2', 'q1_dot', 'q2_dot')
>>> round(brakectl.critical_speeds(cl, (0.01, 1e4)).critical_speed, 2)   # open loop: 6.66
16.62
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass

import numpy as np

from brakectl.models.brake import INPUTS, brake_family
from brakectl.models.contract import as_family
from brakectl.models.family import SpeedFamily, check_speed, real_matrix
from brakectl.models.params import Params
from brakectl.models.state_family import StateFamily, first_order
from brakectl.results import describe_model
from brakectl.stability.range import check_range

SCHEDULE_SAMPLES = 33
"""Speeds (log-spaced over ``schedule_range``) at which a scheduled controller is fitted."""


@dataclass(frozen=True, eq=False)
class Plant:
    """An open-loop speed family with named inputs and outputs.

    ``x' = A(s) x + B u``, ``y = C x`` (no feedthrough); ``family`` holds ``A(s)``.
    """

    family: StateFamily
    B: np.ndarray
    C: np.ndarray
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]

    def system(self, speed: float):
        """The plant at one speed as a named ``control.StateSpace``."""
        import control as ct

        return ct.ss(self.family.state_matrix(speed), self.B, self.C, 0,
                     states=list(self.family.states), inputs=list(self.inputs),
                     outputs=list(self.outputs), name="brake")


def brake_plant(params: Params, *, rim_angle: float = 0.0) -> Plant:
    """The paper's brake with inputs ``M1, M2`` and every sensor of docs/model.md.

    Outputs: the tilts ``q1, q2`` (rad), the tilt rates ``q1_dot, q2_dot`` (rad/s), and the
    axial displacement ``w_rim = r (q1 sin phi - q2 cos phi)`` (m) of the disc at the
    contact radius ``r`` and angle ``phi = rim_angle`` from the d1 axis, with its rate
    ``w_rim_dot`` (m/s).
    """
    fam = brake_family(params)
    try:
        phi = float(rim_angle)
    except (TypeError, ValueError):
        phi = math.nan
    if not math.isfinite(phi):
        raise ValueError(f"rim_angle = {rim_angle!r} must be a finite angle (rad)")
    r = params.brake.r
    rim = r * np.array([np.sin(phi), -np.cos(phi)])
    C = np.zeros((6, 4))
    C[:4] = np.eye(4)
    C[4, :2] = rim
    C[5, 2:] = rim
    return _quadratic_plant(fam, np.eye(2), C, INPUTS,
                            ("q1", "q2", "q1_dot", "q2_dot", "w_rim", "w_rim_dot"))


def family_plant(family: SpeedFamily, B, C=None, *, inputs=None, outputs=None) -> Plant:
    """A quadratic family ``M q'' + C(s) q' + K(s) q = B u`` with outputs ``y = C [q, q']``.

    ``B`` (n x m) maps the inputs to generalised forces. The states ``q, q_dot`` are always
    available as sensors by name; ``C`` (p x 2n) adds outputs named ``outputs``
    (default ``y1..yp``). Inputs are named ``inputs`` (default ``u1..um``).
    """
    n = family.n
    B = _matrix(B, "B")
    if B.ndim == 1:
        B = B[:, None]
    if B.shape[0] != n:
        raise ValueError(f"B must have {n} rows (one per DOF), got shape {B.shape}")
    m = B.shape[1]
    inputs = tuple(inputs) if inputs is not None else tuple(f"u{i + 1}" for i in range(m))
    if len(inputs) != m:
        raise ValueError(f"{len(inputs)} input names for the {m} columns of B")
    states = (*family.dofs, *(f"{q}_dot" for q in family.dofs))
    Cy, names = np.eye(2 * n), list(states)
    if C is not None:
        C = np.atleast_2d(_matrix(C, "C"))
        if C.shape[1] != 2 * n:
            raise ValueError(f"C must have {2 * n} columns (q and q_dot), got shape {C.shape}")
        extra = (tuple(outputs) if outputs is not None
                 else tuple(f"y{i + 1}" for i in range(C.shape[0])))
        if len(extra) != C.shape[0]:
            raise ValueError(f"{len(extra)} output names for the {C.shape[0]} rows of C")
        Cy, names = np.vstack([Cy, C]), names + list(extra)
    return _quadratic_plant(family, B, Cy, inputs, tuple(names))


def _quadratic_plant(family: SpeedFamily, B, C, inputs, outputs) -> Plant:
    dup = {x for x in (*inputs, *outputs) if (*inputs, *outputs).count(x) > 1}
    if dup:
        raise ValueError(f"signal names used twice: {', '.join(sorted(dup))}")
    n = family.n
    Bx = np.vstack([np.zeros((n, B.shape[1])), np.linalg.solve(family.M, B)])
    return Plant(first_order(family), Bx, np.asarray(C, dtype=float), tuple(inputs),
                 tuple(outputs))


def _matrix(x, what: str) -> np.ndarray:
    x = real_matrix(x, what)
    try:
        a = np.array(x, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be a matrix of numbers") from None
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{what} has non-finite entries")
    return a


@dataclass(frozen=True)
class Controller:
    """``xc' = A xc + B y``, ``u = -(C xc + D y)`` with named inputs ``y`` and outputs ``u``."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]

    @property
    def n_states(self) -> int:
        return self.A.shape[0]

    def system(self, gain: float = 1.0):
        """As a ``control.StateSpace`` (for ``control.feedback(plant, controller)``)."""
        import control as ct

        if self.n_states == 0:
            return ct.ss([], [], [], gain * self.D, inputs=list(self.inputs),
                         outputs=list(self.outputs), name="controller")
        return ct.ss(self.A, self.B, gain * self.C, gain * self.D, inputs=list(self.inputs),
                     outputs=list(self.outputs), name="controller")


def declared_plant(family: SpeedFamily) -> Plant:
    """The plant of a family's own named inputs and sensors (a model file's ``[io]``)."""
    n = family.n
    B = (np.column_stack(list(family.inputs.values())) if family.inputs
         else np.zeros((n, 0)))
    C = np.vstack(list(family.outputs.values())) if family.outputs else None
    return family_plant(family.dense(), B, C, inputs=tuple(family.inputs),
                        outputs=tuple(family.outputs) if family.outputs else None)


def as_controller(controller, sensors=None, actuators=None, *,
                  default_actuators=INPUTS) -> Controller:
    """A :class:`Controller` from a ``control`` LTI system or a static gain matrix.

    Signal names come from the system's labels unless ``sensors`` (its inputs) and
    ``actuators`` (its outputs) are given; a gain matrix (actuators x sensors) needs
    ``sensors`` and drives the first of ``default_actuators`` unless ``actuators`` are
    given.
    """
    if isinstance(controller, Controller):
        A, B, C, D = controller.A, controller.B, controller.C, controller.D
        ins, outs = controller.inputs, controller.outputs
    elif hasattr(controller, "ninputs") and hasattr(controller, "noutputs"):
        import control as ct

        if not controller.isctime():
            raise ValueError("the controller must be continuous-time")
        sys = ct.ss(controller)
        A, B, C, D = (np.asarray(x, dtype=float) for x in (sys.A, sys.B, sys.C, sys.D))
        ins, outs = tuple(sys.input_labels), tuple(sys.output_labels)
    else:
        D = _matrix(controller, "the controller gain")
        D = np.atleast_2d(D)
        A, B, C = np.zeros((0, 0)), np.zeros((0, D.shape[1])), np.zeros((D.shape[0], 0))
        ins = outs = None
    ins = tuple(sensors) if sensors is not None else ins
    outs = tuple(actuators) if actuators is not None else outs
    if ins is None:
        raise ValueError("a gain matrix needs sensors=(...): the plant outputs it measures")
    if outs is None:
        outs = tuple(default_actuators)[: D.shape[0]]
    if len(ins) != D.shape[1] or len(outs) != D.shape[0]:
        raise ValueError(f"the controller has {D.shape[1]} inputs and {D.shape[0]} outputs, "
                         f"but {len(ins)} sensors and {len(outs)} actuators are named")
    for what, X in (("A", A), ("B", B), ("C", C), ("D", D)):
        if not np.all(np.isfinite(X)):
            raise ValueError(f"the controller's {what} has non-finite entries")
    return Controller(A, B, C, D, ins, outs)


@dataclass(frozen=True, eq=False, repr=False)
class ClosedLoop(StateFamily):
    """A closed loop: a :class:`StateFamily` that remembers its plant and controller.

    Extra attributes: ``model`` (the :class:`Params` or :class:`SpeedFamily` whose loop
    was closed), ``plant`` (:class:`Plant`), ``controller`` (:class:`Controller`, or
    the callable of speed for a scheduled one), ``gain``, ``actuator_lag`` (s or
    ``None``), ``fit_error`` (largest relative misfit of a scheduled controller's
    Laurent fit over its ``schedule_range``; 0 otherwise) and ``schedule`` (the fitted
    terms: four ``(A, B, C, D)`` multiplying ``1, 1/s, s, s^2``).
    """

    model: object = None
    plant: Plant = None
    controller: object = None
    gain: float = 1.0
    actuator_lag: float | None = None
    fit_error: float = 0.0
    schedule_range: tuple[float, float] | None = None
    schedule: tuple | None = None
    controller_names: tuple | None = None

    def __repr__(self) -> str:
        sched = ("" if self.schedule is None else
                 f", scheduled over {self.schedule_range[0]:g}..{self.schedule_range[1]:g} "
                 f"rad/s, fit_error={self.fit_error:.2g}")
        return (f"ClosedLoop(n={self.n}, sensors={self.sensors}, actuators={self.actuators}, "
                f"gain={self.gain:g}, actuator_lag={self.actuator_lag}{sched})")

    @property
    def sensors(self) -> tuple[str, ...]:
        return self.controller_at(None).inputs

    @property
    def actuators(self) -> tuple[str, ...]:
        return self.controller_at(None).outputs

    def controller_at(self, speed: float | None) -> Controller:
        """The controller; for a scheduled one its fitted schedule at ``speed`` (the one the
        family holds; ``None``: the middle of ``schedule_range``)."""
        if self.schedule is None:
            return self.controller
        if speed is None:
            speed = float(np.sqrt(np.prod(self.schedule_range)))
        s = float(check_speed(speed))
        w = (1.0, 1.0 / s, s, s * s)
        A, B, C, D = (sum(wk * t[i] for wk, t in zip(w, self.schedule, strict=True))
                      for i in range(4))
        names = self.controller_names
        return Controller(A, B, C, D, *names)

    def second_order(self) -> SpeedFamily | None:
        """The loop as a quadratic :class:`SpeedFamily`, when it is one; else ``None``.

        A static controller (no states, no actuator lag, not scheduled) feeds back
        positions and velocities: ``u = -gain D (Cq q + Cv q')`` adds
        ``gain B_q S D Cv`` to ``C0`` and ``gain B_q S D Cq`` to ``K0`` (``B_q`` the
        generalised forces of the inputs). Then the exact 2-DOF Hurwitz count applies.
        """
        ctrl = self.controller
        if self.schedule is not None or self.actuator_lag is not None or ctrl.n_states:
            return None
        fam = as_family(self.model).dense()
        n = fam.n
        plant = self.plant
        Bq = fam.M @ plant.B[n:]
        S = np.zeros((len(plant.inputs), len(ctrl.outputs)))
        for j, u in enumerate(ctrl.outputs):
            S[plant.inputs.index(u), j] = 1.0
        Cs = plant.C[[plant.outputs.index(y) for y in ctrl.inputs]]
        F = self.gain * Bq @ S @ ctrl.D
        return SpeedFamily(M=fam.M, C0=fam.C0 + F @ Cs[:, n:], C1=fam.C1, G=fam.G, C2=fam.C2,
                           Km1=fam.Km1, K0=fam.K0 + F @ Cs[:, :n], K1=fam.K1, K2=fam.K2,
                           dofs=fam.dofs)

    def open_loop(self, speed: float):
        """The plant at ``speed`` as a named ``control.StateSpace``."""
        return self.plant.system(speed)

    def loop_transfer(self, speed: float):
        """``L(s)`` broken at the actuator commands: ``u = -L u'`` closes the loop.

        ``L = gain K lag P`` from the actuator commands to the controller's outputs, with
        the sign of the negative-feedback convention: the closed loop is
        ``control.feedback(L, I)`` (square, one channel per actuator); use
        ``control.stability_margins`` on a SISO ``L`` or ``control.disk_margins``.
        """
        import control as ct

        ctrl = self.controller_at(speed)
        P = self.open_loop(speed)[list(ctrl.inputs), list(ctrl.outputs)]
        L = ctrl.system(self.gain) * P
        if self.actuator_lag is not None:
            m = len(ctrl.outputs)
            tau = self.actuator_lag
            L = L * ct.ss(-np.eye(m) / tau, np.eye(m) / tau, np.eye(m), 0)
        return L

    def system(self, speed: float):
        """The closed loop at ``speed`` as a ``control.StateSpace`` built by
        ``control.interconnect`` from named blocks.

        Inputs ``<actuator>_dist``: a disturbance moment added at each actuated plant input
        (inputs no controller output drives are left open);
        outputs: every plant output and the actuator moments ``<actuator>`` (what the brake
        receives from the controller).
        """
        import control as ct

        ctrl = self.controller_at(speed)
        P = self.open_loop(speed)
        K = ctrl.system(self.gain)
        cmd = [f"{u}_cmd" for u in ctrl.outputs]
        K = ct.ss(K.A, K.B, -K.C, -K.D, inputs=list(ctrl.inputs), outputs=cmd,
                  name="controller") if K.nstates else ct.ss(
            [], [], [], -K.D, inputs=list(ctrl.inputs), outputs=cmd, name="controller")
        blocks = [P, K]
        act = [f"{u}_act" for u in ctrl.outputs]
        m = len(cmd)
        if self.actuator_lag is not None:
            tau = self.actuator_lag
            blocks.append(ct.ss(-np.eye(m) / tau, np.eye(m) / tau, np.eye(m), 0,
                                inputs=cmd, outputs=act, name="actuator"))
        else:
            blocks.append(ct.ss([], [], [], np.eye(m), inputs=cmd, outputs=act,
                                name="actuator"))
        conns = [[f"brake.{u}", f"actuator.{a}"] for u, a in zip(ctrl.outputs, act, strict=True)]
        conns += [[f"actuator.{c}", f"controller.{c}"] for c in cmd]
        conns += [[f"controller.{y}", f"brake.{y}"] for y in ctrl.inputs]
        inplist = [[f"brake.{u}"] for u in ctrl.outputs]
        outlist = [f"brake.{y}" for y in P.output_labels] + [f"actuator.{a}" for a in act]
        return ct.interconnect(blocks, connections=conns, inplist=inplist, outlist=outlist,
                               inputs=[f"{u}_dist" for u in ctrl.outputs],
                               outputs=list(P.output_labels) + list(ctrl.outputs),
                               name="closed_loop", check_unused=False)


def closed_loop(model: Params | SpeedFamily, controller, *, sensors=None, actuators=None,
                actuator_lag: float | None = None, gain: float = 1.0, B=None, C=None,
                inputs=None, outputs=None, rim_angle: float = 0.0,
                schedule_range=(1.0, 1000.0)) -> ClosedLoop:
    """The brake with ``controller`` in the loop, as a first-order speed family.

    Parameters
    ----------
    model : Params or SpeedFamily
        The paper's brake (inputs ``M1, M2``; sensors ``q1, q2, q1_dot, q2_dot, w_rim,
        w_rim_dot``, docs/model.md), or a quadratic family with its named inputs and
        sensors (a model file's ``[io]`` table) or an input matrix ``B`` and optional
        output matrix ``C`` given here (its states are sensors by name).
    controller : control.StateSpace, array_like, or callable
        An LTI controller in the negative-feedback convention ``u = -(Cc xc + Dc y)``; a
        static gain matrix (actuators x sensors); or a callable ``speed -> controller``
        (speed-scheduled). A scheduled controller is fitted entrywise by
        ``K0 + K1/s + s K2 + s^2 K3`` on log-spaced speeds over ``schedule_range``; the
        closed loop is that of the fitted schedule, and ``fit_error`` says how close it is.
    sensors, actuators : sequence of str, optional
        Names of the controller's inputs (plant outputs) and outputs (plant inputs);
        default: the controller's own labels (``actuators`` defaults to ``M1, M2``).
    actuator_lag : float, optional
        Time constant ``tau`` (s) of a first-order lag ``tau ua' = u - ua`` per actuator.
    gain : float
        Scalar loop gain multiplying the controller's output (a parameter of the family).
    B, C, inputs, outputs
        Input and output matrices and their signal names of a :class:`SpeedFamily` model
        (see :func:`family_plant`), instead of the family's own ``inputs`` and
        ``outputs``.
    rim_angle : float
        Angle (rad) from the d1 axis of the rim point whose displacement ``w_rim`` is
        sensed (paper brake).
    schedule_range : (float, float)
        Speed range (rad/s) of the fit of a scheduled controller.

    Returns
    -------
    ClosedLoop
        A :class:`~brakectl.models.state_family.StateFamily` with ``parameters``: ``gain``,
        ``actuator_lag`` (if set), and, for a paper brake, every numeric parameter
        of the brake table (``mu``, ``d_t``, ...), for a speed family its named factors;
        ``with_value(name, v)`` rebuilds the loop.

    Raises
    ------
    ValueError
        For unknown signal names, a controller that measures a plant input, wrong sizes,
        non-finite entries, or a non-positive actuator lag.

    Examples
    --------
    >>> import numpy as np, brakectl
    >>> cl = brakectl.closed_loop(brakectl.preset("paper"), np.eye(2),
    ...                           sensors=("q1_dot", "q2_dot"), actuator_lag=1e-4)
    >>> cl.n, cl.value("gain")
    (6, 1.0)
    """
    gain = float(_matrix(gain, "gain"))
    if actuator_lag is not None:
        actuator_lag = float(_matrix(actuator_lag, "actuator_lag"))
        if actuator_lag <= 0:
            raise ValueError(f"actuator_lag = {actuator_lag:g} s must be > 0")
    if isinstance(model, Params):
        if B is not None or C is not None:
            raise ValueError("B and C are for a SpeedFamily model; the paper brake has its own")
        plant = brake_plant(model, rim_angle=rim_angle)
    elif isinstance(model, SpeedFamily):
        if B is not None:
            plant = family_plant(model.dense(), B, C, inputs=inputs, outputs=outputs)
        elif C is not None or inputs is not None or outputs is not None:
            raise ValueError("C, inputs and outputs go with B; without B the model's own "
                             "[io] inputs and outputs are used")
        elif not model.inputs:
            raise ValueError(f"{describe_model(model)} has no inputs to close the loop on: "
                             "declare actuators in its model file ([io] inputs = { NAME = "
                             "\"B.npy\" }) or give B")
        else:
            plant = declared_plant(model)
    else:
        raise ValueError(f"closed_loop needs Params or a SpeedFamily, got {type(model).__name__}")
    lo, hi = check_range(schedule_range)
    scheduled = callable(controller) and not hasattr(controller, "ninputs")
    acts = plant.inputs
    if scheduled:
        speeds = np.geomspace(lo, hi, SCHEDULE_SAMPLES)
        samples = [as_controller(controller(float(s)), sensors, actuators,
                                 default_actuators=acts) for s in speeds]
        ctrl_terms, fit_error = _fit_schedule(samples, speeds)
        ref = samples[0]
    else:
        ref = as_controller(controller, sensors, actuators, default_actuators=acts)
        ctrl_terms = [(ref.A, ref.B, ref.C, ref.D)] + [
            tuple(np.zeros_like(x) for x in (ref.A, ref.B, ref.C, ref.D))] * 3
        fit_error = 0.0
    _check_signals(plant, ref)
    terms = _assemble(plant, ref, ctrl_terms, gain, actuator_lag)
    states = list(plant.family.states)
    states += [f"xc{i + 1}" for i in range(ref.n_states)]
    if actuator_lag is not None:
        states += [f"{u}_act" for u in ref.outputs]
    params, units = {"gain": gain}, {"gain": "-"}
    if actuator_lag is not None:
        params["actuator_lag"], units["actuator_lag"] = actuator_lag, "s"
    if isinstance(model, Params):
        for f in dataclasses.fields(model.brake):
            params[f.name], units[f.name] = model.value(f.name), f.metadata["unit"]
    else:  # a speed family's named factors (dimensionless multipliers)
        clash = sorted(set(model.parameters) & set(params))
        if clash:
            raise ValueError(f"the model's named factor {clash[0]!r} has the name of a "
                             "parameter of the closed loop; rename it in the model")
        for name, v in model.parameters.items():
            params[name], units[name] = v, "-"

    def rebuild(name, value):
        kw = dict(sensors=sensors, actuators=actuators, actuator_lag=actuator_lag, gain=gain,
                  B=B, C=C, inputs=inputs, outputs=outputs, rim_angle=rim_angle,
                  schedule_range=schedule_range)
        if name in ("gain", "actuator_lag"):
            kw[name] = value
            return closed_loop(model, controller, **kw)
        return closed_loop(model.with_value(name, value), controller, **kw)

    return ClosedLoop(*terms, states=tuple(states), parameters=params, rebuild=rebuild,
                      units=units, model=model,
                      plant=plant, controller=controller if scheduled else ref, gain=gain,
                      actuator_lag=actuator_lag, fit_error=fit_error,
                      schedule_range=(lo, hi) if scheduled else None,
                      schedule=tuple(ctrl_terms) if scheduled else None,
                      controller_names=(ref.inputs, ref.outputs))


def _naming_hint(name: str) -> str:
    """For python-control's default labels ``u[0]``, ``y[0]``: how to name the signals."""
    if re.fullmatch(r"[uy]\[\d+\]", name) is None:
        return ""
    return (" (label the controller's signals, control.ss(..., inputs=[...], outputs=[...]), "
            "or pass sensors=(...) and actuators=(...))")


def _check_signals(plant: Plant, ctrl: Controller) -> None:
    for y in ctrl.inputs:
        if y in plant.inputs:
            raise ValueError(f"the controller measures {y!r}, an input of the brake; it can "
                             f"measure only outputs: {', '.join(plant.outputs)}")
        if y not in plant.outputs:
            raise ValueError(f"unknown sensor {y!r}; the brake's outputs are: "
                             f"{', '.join(plant.outputs)}{_naming_hint(y)}")
    for u in ctrl.outputs:
        if u not in plant.inputs:
            raise ValueError(f"unknown actuator {u!r}; the brake's inputs are: "
                             f"{', '.join(plant.inputs)}{_naming_hint(u)}")
    for what, names in (("sensor", ctrl.inputs), ("actuator", ctrl.outputs)):
        dup = sorted({x for x in names if names.count(x) > 1})
        if dup:
            raise ValueError(f"{what} named twice: {', '.join(dup)}")


def _fit_schedule(samples: list[Controller], speeds: np.ndarray):
    """Entrywise least-squares fit of ``(A, B, C, D)(s)`` by ``X0 + X1/s + s X2 + s^2 X3``.

    Returns the four term tuples and the largest misfit relative to the largest entry of
    each matrix over the fit speeds.
    """
    first = samples[0]
    for c in samples[1:]:
        if (c.A.shape, c.D.shape, c.inputs, c.outputs) != (
                first.A.shape, first.D.shape, first.inputs, first.outputs):
            raise ValueError("a scheduled controller must keep its size and signals over speed")
    ref = float(np.sqrt(speeds[0] * speeds[-1]))
    basis = np.column_stack([np.ones_like(speeds), ref / speeds, speeds / ref,
                             (speeds / ref) ** 2])
    scale = np.array([1.0, ref, 1 / ref, 1 / ref**2])
    terms, err = [[], [], [], []], 0.0
    for name in ("A", "B", "C", "D"):
        Y = np.stack([getattr(c, name) for c in samples])  # (k, r, c)
        if Y.size == 0:
            for t in terms:
                t.append(np.zeros(Y.shape[1:]))
            continue
        flat = Y.reshape(len(speeds), -1)
        coef, *_ = np.linalg.lstsq(basis, flat, rcond=None)
        big = np.abs(flat).max()
        if big > 0:
            err = max(err, float(np.abs(basis @ coef - flat).max() / big))
        for k in range(4):
            terms[k].append((coef[k] * scale[k]).reshape(Y.shape[1:]))
    return [tuple(t) for t in terms], err


def _assemble(plant: Plant, ctrl: Controller, ctrl_terms, gain: float,
              lag: float | None) -> list[np.ndarray]:
    """``A0..A3`` of the closed loop, states ``[x, xc, ua]``.

    Without a lag: ``[[A - g B S D Cs, -g B S C], [Bc Cs, Ac]]``; with one the actuator
    states ``ua`` take the plant input: ``[[A, 0, B S], [Bc Cs, Ac, 0],
    [-g D Cs / tau, -g C / tau, -I / tau]]`` (``S`` selects the actuated inputs, ``Cs``
    the sensed outputs).
    """
    N, nc, m = plant.family.n, ctrl.n_states, len(ctrl.outputs)
    S = np.zeros((len(plant.inputs), m))
    for j, u in enumerate(ctrl.outputs):
        S[plant.inputs.index(u), j] = 1.0
    Cs = plant.C[[plant.outputs.index(y) for y in ctrl.inputs]]
    BS = plant.B @ S
    na = m if lag is not None else 0
    size = N + nc + na
    out = []
    for k, (Ap, (Ac, Bc, Cc, Dc)) in enumerate(zip(plant.family.terms, ctrl_terms,
                                                   strict=True)):
        A = np.zeros((size, size))
        A[:N, :N] = Ap
        A[N:N + nc, :N] = Bc @ Cs
        A[N:N + nc, N:N + nc] = Ac
        if lag is None:
            A[:N, :N] -= gain * BS @ Dc @ Cs
            A[:N, N:N + nc] = -gain * BS @ Cc
        else:
            if k == 0:
                A[:N, N + nc:] = BS
                A[N + nc:, N + nc:] = -np.eye(m) / lag
            A[N + nc:, :N] = -gain * Dc @ Cs / lag
            A[N + nc:, N:N + nc] = -gain * Cc / lag
        out.append(A)
    return out
