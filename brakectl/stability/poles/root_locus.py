"""Root loci in contact stiffness ``k`` and contact damping ``d`` (python-control).

Both enter the brake as a rank-one feedback: the pads push back on the disc with the
moments ``b * (k q1 + d q1')`` (``b`` from :func:`brakectl.models.brake.contact_direction`).
With the contact parameter set to zero the brake is a single-input plant with the
input ``f`` along ``b`` and the output ``q1`` (for ``k``) or ``q1_dot`` (for ``d``);
negative feedback ``f = -g y`` with gain ``g`` closes it. The poles over ``g`` are the
eigenvalues of the closed-loop state matrix ``A - g B C`` (what ``control.feedback`` gives),
returned as python-control's root-locus data. ``control.root_locus_map`` would root the
transfer-function polynomial ``den + g num`` instead, which loses growth rates to about 5e-4
of their size (pole sizes 1e3..1e5 rad/s, growth rates about 1 1/s).

Examples
--------
>>> import brakectl
>>> locus = brakectl.contact_locus(brakectl.preset("paper"), 5.0, "k", [1e6, 6e6])
>>> locus.loci.shape
(2, 4)
"""

from __future__ import annotations

import control as ct
import numpy as np

from brakectl.models.brake import brake_family, contact_direction, named_ss
from brakectl.models.family import check_speed_limits
from brakectl.models.params import Params
from brakectl.stability.poles.pole_map import track_branches

CONTACT_GAINS = {"k": "q1", "d": "q1_dot"}
"""Contact parameter -> the state it feeds back."""


def contact_loop(params: Params, speed: float, name: str) -> ct.StateSpace:
    """Open loop of the brake with contact parameter ``name`` (``"k"`` or ``"d"``) cut.

    The plant has input ``f`` (N m per unit gain, along the contact direction) and
    output ``q1`` (``name="k"``) or ``q1_dot`` (``name="d"``); ``control.feedback(plant,
    g)`` is the brake with ``name = g``.
    """
    if name not in CONTACT_GAINS:
        raise ValueError(f"contact gain must be 'k' or 'd', got {name!r}")
    speed = float(check_speed_limits(speed))
    fam = brake_family(params, **{name: 0.0})
    A = fam.state_matrix(speed)
    B = np.concatenate([np.zeros(2), np.linalg.solve(fam.M, contact_direction(params))])[:, None]
    C = np.zeros((1, 4))
    C[0, 0 if name == "k" else 2] = 1.0
    return named_ss(A, B, C, np.zeros((1, 1)), fam.dofs, ["f"], [CONTACT_GAINS[name]],
                    f"brake_{name}_loop")


def contact_locus(params: Params, speed: float, name: str, gains) -> ct.PoleZeroData:
    """Closed-loop poles over contact stiffness or damping values ``gains``.

    Parameters
    ----------
    params : Params
    speed : float
        Disc speed (rad/s > 0).
    name : {"k", "d"}
        Contact stiffness (N/m) or contact damping (N s/m).
    gains : array_like
        Values of the parameter (>= 0).

    Returns
    -------
    control.PoleZeroData
        ``.loci`` has shape (len(gains), 4); ``.plot()`` draws the locus.
    """
    g = np.atleast_1d(np.asarray(gains, dtype=float))
    if not np.all(np.isfinite(g)) or np.any(g < 0):
        raise ValueError(f"{name} values must be finite and >= 0, got {gains!r}")
    loop = contact_loop(params, speed, name)
    A, BC = loop.A, loop.B @ loop.C
    loci = track_branches(np.array([np.linalg.eigvals(A - x * BC) for x in g]))
    return ct.PoleZeroData(loop.poles(), loop.zeros(), g, loci, sort_loci=False, dt=loop.dt,
                           sysname=loop.name, sys=loop)
