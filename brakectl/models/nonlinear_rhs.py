"""The first-order right-hand side of a nonlinear model, as one CasADi ``Function``.

For a :class:`~brakectl.models.contract.NonlinearModel` (``M q'' + C(s) q' + K(s) q + f(q, q',
s) = 0``) and the state ``x = [q; q']``::

    F(x, s) = [q'; -M^-1 (C(s) q' + K(s) q + f(q, q', s))]

with ``C(s)``, ``K(s)`` the Laurent terms of the model's linear family (constants times powers
of the symbolic speed), so that one ``Function`` serves every speed: simulations, the
Lyapunov coefficient and the limit-cycle continuation build it once. A linear
:class:`~brakectl.SpeedFamily` has ``f = 0``.

Examples
--------
>>> import numpy as np, brakectl
>>> from brakectl.models.nonlinear_rhs import first_order_rhs
>>> fam = brakectl.SpeedFamily.from_terms({"M": np.eye(1), "K0": 4 * np.eye(1)})
>>> F = first_order_rhs(fam)
>>> np.asarray(F([1.0, 0.0], 3.0)).ravel().tolist()
[0.0, -4.0]
"""

from __future__ import annotations

import numpy as np

from brakectl.models.family import DAMPING, POWER, STIFFNESS, SpeedFamily


def _linear_part(model) -> SpeedFamily:
    fam = model if isinstance(model, SpeedFamily) else model.linear_family()
    if fam.is_complex:
        raise ValueError("a time-domain model needs real matrices; this family has complex "
                         "damping or stiffness (hysteretic damping is a frequency-domain model)")
    return fam.dense()


def first_order_rhs(model, symbolic: str = "SX"):
    """``casadi.Function("F", [x, s], [x'])`` of a nonlinear model or a linear family.

    Parameters
    ----------
    model : NonlinearModel or SpeedFamily
    symbolic : {"SX", "MX"}
        The CasADi symbol type of the graph (``SX``: fast evaluation for small models).

    Raises
    ------
    ValueError
        For a family with complex matrices.
    """
    import casadi as ca

    fam = _linear_part(model)
    sym = ca.SX if symbolic == "SX" else ca.MX
    n = fam.n
    x, s = sym.sym("x", 2 * n), sym.sym("s")
    q, v = x[:n], x[n:]
    Minv = np.linalg.inv(np.asarray(fam.M, dtype=float))
    total = 0
    for names, vec in ((DAMPING, v), (STIFFNESS, q)):
        for key in names:
            X = np.asarray(getattr(fam, key), dtype=float)
            if not np.any(X):
                continue
            total = total + s**POWER[key] * ca.mtimes(ca.DM(-Minv @ X), vec)
    if not isinstance(model, SpeedFamily):
        total = total - ca.mtimes(ca.DM(Minv), model.force(q, v, s))
    acc = total if not isinstance(total, int) else sym.zeros(n, 1)
    return ca.Function("F", [x, s], [ca.vertcat(v, acc)], ["x", "s"], ["dx"])
