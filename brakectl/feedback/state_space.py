"""Any model at one disc speed as a named ``control.StateSpace``.

``x' = A(speed) x + B u``, ``y = C x + D u`` with the states labelled ``<dof>`` and
``<dof>_dot`` (the first-order form ``x = [q, q']`` of docs/model.md): for the paper's brake
(inputs ``M1, M2``; sensors ``q1, q2, q1_dot, q2_dot, w_rim, w_rim_dot``), for a model file
(its ``[io]`` inputs and sensors; docs/model_files.md) and for a closed loop (the
interconnection of :meth:`brakectl.ClosedLoop.system`: its states ``[x, xc, ua]``). Every
python-control analysis then applies (``control.poles``, ``control.bode``,
``control.forced_response``, ...).

Examples
--------
>>> import brakectl
>>> sys = brakectl.state_space(brakectl.preset("paper"), 10.0, outputs=["w_rim_dot"])
>>> sys.state_labels, sys.input_labels, sys.output_labels
(['q1', 'q2', 'q1_dot', 'q2_dot'], ['M1', 'M2'], ['w_rim_dot'])
"""

from __future__ import annotations

import numpy as np

from brakectl.feedback.closed_loop import ClosedLoop, Plant, brake_plant, declared_plant
from brakectl.models.family import SpeedFamily, check_speed_limits
from brakectl.models.params import Params
from brakectl.models.state_family import StateFamily

BRAKE_OUTPUTS = ("q1", "q2", "q1_dot", "q2_dot", "w_rim", "w_rim_dot")
"""The paper brake's sensors (docs/model.md), the default outputs of its state space."""


def state_space(model, speed: float, *, inputs=None, outputs=None):
    """``model`` at disc speed ``speed`` as a ``control.StateSpace`` with named signals.

    Parameters
    ----------
    model : Params, SpeedFamily, ClosedLoop or StateFamily
        The paper's brake, a model file's family (:func:`brakectl.load_model`; its ``[io]``
        table names its inputs and sensors), a closed loop (:func:`brakectl.closed_loop`) or
        any first-order family (no inputs; its states as outputs).
    speed : float
        Disc speed (rad/s, > 0).
    inputs, outputs : sequence of str, optional
        The signals to keep, in this order. Default: every input; as outputs the model's
        sensors (the paper brake's six; a model file's ``[io]`` outputs, or its states when
        it declares none; a closed loop's plant outputs and actuator moments). The states
        ``<dof>``, ``<dof>_dot`` are outputs by name of every model.

    Returns
    -------
    control.StateSpace
        States ``<dof>, ..., <dof>_dot, ...`` (a closed loop adds its controller states
        ``xc1..`` and actuator states ``<actuator>_act``); ``D = 0`` but for a closed loop's
        feedthrough.

    Raises
    ------
    ValueError
        For a speed that is not a finite number > 0, an unknown model kind, or an unknown
        or repeated signal name (the message lists the known ones).

    Examples
    --------
    >>> import numpy as np, brakectl
    >>> fam = brakectl.SpeedFamily(M=np.eye(1), C0=0.2 * np.eye(1), C1=np.zeros((1, 1)),
    ...                            G=np.zeros((1, 1)), K0=4.0 * np.eye(1), K2=np.zeros((1, 1)))
    >>> sys = brakectl.state_space(fam, 1.0)
    >>> sys.state_labels, sys.output_labels, sys.ninputs
    (['q1', 'q1_dot'], ['q1', 'q1_dot'], 0)
    """
    import control as ct

    s = float(check_speed_limits(speed))
    if isinstance(model, ClosedLoop):
        sys = model.system(s)
        A, B, C, D = (np.asarray(x, dtype=float) for x in (sys.A, sys.B, sys.C, sys.D))
        states, ins, outs = model.states, tuple(sys.input_labels), tuple(sys.output_labels)
        default_outs, name = outs, "closed_loop"
    elif isinstance(model, (Params, SpeedFamily)):
        plant: Plant = (brake_plant(model) if isinstance(model, Params)
                        else declared_plant(model))
        A, B, C = plant.family.state_matrix(s), plant.B, plant.C
        D = np.zeros((C.shape[0], B.shape[1]))
        states, ins, outs = plant.family.states, plant.inputs, plant.outputs
        if isinstance(model, Params):
            default_outs, name = BRAKE_OUTPUTS, "brake"
        else:
            default_outs = tuple(model.outputs) or states
            name = model.name or "model"
    elif isinstance(model, StateFamily):
        A = model.state_matrix(s)
        B, C = np.zeros((model.n, 0)), np.eye(model.n)
        D = np.zeros((model.n, 0))
        states, ins, outs = model.states, (), model.states
        default_outs, name = outs, "model"
    else:
        raise ValueError(f"state_space needs Params, a SpeedFamily, a closed loop or a "
                         f"StateFamily, got {type(model).__name__}")
    i = _pick(inputs, ins, ins, "input")
    o = _pick(outputs, default_outs, outs, "output")
    return ct.ss(A, B[:, i], C[o], D[np.ix_(o, i)], states=list(states),
                 inputs=[ins[k] for k in i], outputs=[outs[k] for k in o], name=name)


def _pick(names, default, known: tuple[str, ...], what: str) -> list[int]:
    """Indices into ``known`` of ``names`` (``None``: ``default``)."""
    if names is None:
        names = default
    elif isinstance(names, str):
        names = (names,)
    names = tuple(names)
    for x in names:
        if x not in known:
            shown = ", ".join(known[:12]) + (", ..." if len(known) > 12 else "")
            raise ValueError(f"unknown {what} {x!r}; the model's {what}s are: "
                             f"{shown or 'none'}")
    dup = sorted({x for x in names if names.count(x) > 1})
    if dup:
        raise ValueError(f"{what} {dup[0]!r} named twice")
    return [known.index(x) for x in names]
