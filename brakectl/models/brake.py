"""The 2-DOF wobbling-disc brake (paper section 3, eq. 28; docs/model.md).

Degrees of freedom are the disc tilts ``q1, q2`` (rad); the disc spins at ``speed``
(rad/s). ``M q'' + C(speed) q' + K q = u`` with ``u`` external moments on q1, q2.

Examples
--------
>>> import brakectl
>>> sys = brakectl.brake_system(brakectl.preset("paper"), speed=5.0)
>>> sys.state_labels
['q1', 'q2', 'q1_dot', 'q2_dot']
"""

from __future__ import annotations

import math

import numpy as np

from brakectl.models.family import SpeedFamily, check_speed_limits
from brakectl.models.params import Params

DOFS = ("q1", "q2")
STATES = ("q1", "q2", "q1_dot", "q2_dot")
INPUTS = ("M1", "M2")
OUTPUTS = ("q1", "q2")


def _geometry(params: Params) -> tuple[float, float]:
    """``(1 + cos alpha, sin alpha)``; ``(1, 0)`` for the two-contact variant."""
    if params.model == "two_contact":
        return 1.0, 0.0
    a = params.brake.alpha
    return 1.0 + math.cos(a), math.sin(a)


def contact_direction(params: Params) -> np.ndarray:
    """Moment direction ``b`` through which contact stiffness and damping act.

    ``k`` and ``d`` enter the brake only as ``k b e1^T`` in ``K`` and ``d b e1^T`` in
    ``C``: a rank-one feedback of ``q1`` (stiffness) or ``q1'`` (damping) onto the moments
    ``b = [2 r^2 (1 + cos alpha), -2 r (mu h + r sin alpha)]``.
    """
    b = params.brake
    c, s = _geometry(params)
    return np.array([2 * b.r**2 * c, -2 * b.r * (b.mu * b.h + b.r * s)])


def check_brake_parameter(params: Params, name: str) -> None:
    """``ValueError`` (naming the reason) unless varying ``name`` can change the brake.

    The brake (and so its poles, crossings, boundaries and maps) depends only on the
    ``[brake]`` table; ``alpha`` is unused by the two-contact model. A gear, load or
    initial-state parameter (``T_m``, ``Z_p``, ``q1``, ...) belongs to the coupled model.
    A speed family (not a ``Params``) passes: its named factors all enter its matrices.
    """
    if not isinstance(params, Params):
        return  # a speed family: each of its named factors is part of the model
    table = params.table_of(name)  # unknown name -> ValueError naming the known ones
    if table != "brake":
        raise ValueError(
            f"{name} is a [{table}] parameter of the coupled brake-gear model: the brake's "
            "stability does not depend on it; vary a [brake] parameter"
        )
    if name == "alpha" and params.model == "two_contact":
        raise ValueError("alpha is unused by the two_contact model (one contact per disc "
                         "face): varying it changes nothing")


def brake_family(params: Params, *, k: float | None = None, d: float | None = None) -> SpeedFamily:
    """The brake as a :class:`SpeedFamily` (``K2 = 0``).

    ``k`` and ``d`` override the contact stiffness and damping (used to split the model
    into a plant and the contact feedback).
    """
    b = params.brake
    k = b.k if k is None else k
    d = b.d if d is None else d
    c, s = _geometry(params)
    beta = contact_direction(params)
    M = np.diag([b.I_D1, b.I_D2])
    C0 = np.array([[b.d_t, 0.0], [0.0, b.d_t]]) + d * np.outer(beta, [1.0, 0.0])
    C1 = np.array([[b.mu * b.h**2 * b.N0 / (2 * b.r), 0.0], [0.0, 0.0]])
    G = np.array([[0.0, b.I_D3], [-b.I_D3, 0.0]])
    K0 = np.array(
        [
            [b.k_t + 2 * b.N0 * b.h, b.mu * b.h**2 * b.N0 / (2 * b.r)],
            [
                -2 * b.mu * b.r * b.N0 * c,
                b.k_t + 2 * b.N0 * (b.h + b.mu**2 * b.h + b.r * b.mu * s),
            ],
        ]
    ) + k * np.outer(beta, [1.0, 0.0])
    return SpeedFamily(M=M, C0=C0, C1=C1, G=G, K0=K0, K2=np.zeros((2, 2)), dofs=DOFS)


def brake_matrices(params: Params, speed: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(M, C, K)`` of the brake at disc speed ``speed`` (rad/s > 0).

    Examples
    --------
    >>> import brakectl
    >>> M, C, K = brakectl.brake_matrices(brakectl.preset("paper"), 10.0)
    >>> float(C[0, 1])   # gyroscopic term speed * I_D3
    3.2
    """
    speed = float(check_speed_limits(speed))
    return brake_family(params).matrices(speed)


def named_ss(A, B, C, D, dofs, inputs, outputs, name: str):
    """A ``control.StateSpace`` with states named ``q..., q..._dot`` after ``dofs``."""
    import control as ct  # python-control only where a control object is returned

    states = [*dofs, *(f"{q}_dot" for q in dofs)]
    return ct.ss(A, B, C, D, states=states, inputs=list(inputs), outputs=list(outputs), name=name)


def brake_system(params: Params, speed: float):
    """The brake at disc speed ``speed`` as a ``control.StateSpace``.

    States ``q1, q2, q1_dot, q2_dot``; inputs the external moments ``M1, M2`` (N m) on
    q1, q2; outputs the tilts ``q1, q2`` (rad).

    Raises
    ------
    ValueError
        If ``speed`` is not a finite number > 0 (the model is singular at standstill).
    """
    if not isinstance(params, Params):
        raise ValueError(f"brake_system takes the paper brake's Params, got "
                         f"{type(params).__name__}; brakectl.state_space(model, speed) gives "
                         "the StateSpace of any model")
    speed = float(check_speed_limits(speed))
    fam = brake_family(params)
    A = fam.state_matrix(speed)
    B = np.vstack([np.zeros((2, 2)), np.linalg.inv(fam.M)])
    C = np.hstack([np.eye(2), np.zeros((2, 2))])
    return named_ss(A, B, C, np.zeros((2, 2)), fam.dofs, INPUTS, OUTPUTS, "brake")
