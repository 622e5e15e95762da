"""The crossing equations with the model parameters as further unknowns (CasADi).

``F(x, theta) = 0`` with ``x = (s, omega, Re v, Im v)`` are the equations of
:func:`brakectl.stability.engines.crossing.crossing_equations` with the matrices as expressions of
the parameters ``theta`` (:mod:`brakectl.design.space`). Two CasADi objects are built
from them, each once per model kind and size:

* :func:`jacobians` — ``F``, ``dF/dx`` and ``dF/dtheta`` (exact, by algorithmic
  differentiation), for the implicit-function sensitivities;
* :func:`crossing_nlp` — an IPOPT ``nlpsol`` over the scaled unknowns
  ``y = (s / s_ref, omega / omega_ref, Re v, Im v, z)``, the parameters
  ``theta = lo + z (hi - lo)`` with ``z`` in [0, 1], the crossing equations as equality
  constraints and engineering constraints as inequalities; its objective
  ``a s / s_ref + b sum(((theta - theta0) / theta_ref)^2)`` covers the lowest crossing
  (``a = 1``), the highest (``a = -1``) and the smallest change of the parameters
  (``a = 0``, ``b = 1`` with a lower bound on ``s``);
* :func:`fold_nlp` — the smallest change of the parameters that puts a crossing on a
  **fold**, where two crossings merge and an unstable speed window closes: the crossing
  equations, and ``J w = 0``, ``|w| = 1`` with ``J = dF/dy`` (scaled unknowns): the crossing
  is not locally unique in the speed, which a crossing pushed out of the range cannot
  represent.
"""

from __future__ import annotations

from brakectl.design.space import BRAKE_FIELDS, DesignSpace
from brakectl.stability.engines.crossing import crossing_equations

CONSTRAINTS = {"braking_torque": "mu N0 r (N m), per contact pair"}
"""Engineering constraints of the brake (inequalities on functions of the fields)."""


def _sym(space: DesignSpace):
    """``SX.sym`` for the brake (scalar expressions), ``MX.sym`` for a family: its ``n x n``
    matrices stay matrix operations (an SX graph of a 100-DOF family takes minutes to
    differentiate)."""
    import casadi as ca

    return ca.SX.sym if space.key[0] == "brake" else ca.MX.sym


def _symbols(space: DesignSpace):
    sym = _sym(space)
    n, m = space.n, len(space.names)
    x = sym("x", 2 * n + 2)
    theta = sym("theta", m)
    data = sym("data", len(space.data))
    c = sym("c", 2 * n)
    scale = sym("scale")
    return x, theta, data, c, scale


def _residual(space, x, theta, data, c, scale):
    n = space.n
    return crossing_equations(x, space.matrices(theta, data), (c[:n], c[n:]), scale)


def constraint_names(space: DesignSpace) -> list[str]:
    """Names of the engineering constraint rows of the NLP, in order."""
    return list(CONSTRAINTS) if space.key[0] == "brake" else []


def constraint_expressions(space: DesignSpace, theta) -> dict:
    """The engineering constraints of the model kind as CasADi expressions of ``theta``."""
    if space.key[0] != "brake":
        return {}
    b = {name: theta[i] for i, name in enumerate(BRAKE_FIELDS)}
    return {"braking_torque": b["mu"] * b["N0"] * b["r"]}


def jacobians(space: DesignSpace):
    """CasADi ``(x, theta, data, c, scale) -> (F, dF/dx, dF/dtheta)`` (built once per kind)."""
    return _cached(space, "jacobians", _build_jacobians)


def crossing_nlp(space: DesignSpace):
    """IPOPT solver of the crossing NLP for this kind and size (built once); see module doc.

    NLP parameters, in order: ``lo, hi, theta0, theta_ref`` (m each), ``data``, ``c``
    (2n), ``scale``, ``s_ref``, ``omega_ref``, ``a``, ``b``. Constraints: the ``2n + 2``
    crossing equations, then one row per entry of :func:`constraint_expressions`.
    """
    return _cached(space, "nlp", _build_nlp)


def fold_nlp(space: DesignSpace):
    """IPOPT solver of the fold NLP (built once per kind and size): unknowns
    ``(y, w, z)`` with ``y`` the crossing NLP's scaled crossing unknowns and ``w`` (``2n + 2``)
    a unit null vector of ``dF/dy``; parameters ``lo, hi, theta0, theta_ref, data, c, scale,
    s_ref, omega_ref``; constraints: the ``2n + 2`` crossing equations, the ``2n + 2`` rows of
    ``dF/dy w``, ``|w|^2 - 1``, then the engineering constraints; objective
    ``sum(((theta - theta0) / theta_ref)^2)``."""
    return _cached(space, "fold", _build_fold_nlp)


_CACHE: dict = {}


def _cached(space: DesignSpace, what: str, build):
    key = (what, space.key)
    if key not in _CACHE:
        _CACHE[key] = build(space)
    return _CACHE[key]


def _build_jacobians(space: DesignSpace):
    import casadi as ca

    x, theta, data, c, scale = _symbols(space)
    F = _residual(space, x, theta, data, c, scale)
    return ca.Function("crossing_jacobians", [x, theta, data, c, scale],
                       [F, ca.jacobian(F, x), ca.jacobian(F, theta)])


def _build_nlp(space: DesignSpace):
    import casadi as ca

    n, m = space.n, len(space.names)
    sym = _sym(space)
    _, _, data, c, scale = _symbols(space)
    y = sym("y", 2 * n + 2 + m)
    lo, hi = sym("lo", m), sym("hi", m)
    theta0, theta_ref = sym("theta0", m), sym("theta_ref", m)
    s_ref, w_ref, a, b = (sym(name) for name in ("s_ref", "w_ref", "a", "b"))
    z = y[2 * n + 2 :]
    theta = lo + z * (hi - lo)
    x = ca.vertcat(s_ref * y[0], w_ref * y[1], y[2 : 2 * n + 2])
    g = ca.vertcat(_residual(space, x, theta, data, c, scale),
                   *constraint_expressions(space, theta).values())
    f = a * y[0] + b * ca.sumsqr((theta - theta0) / theta_ref)
    p = ca.vertcat(lo, hi, theta0, theta_ref, data, c, scale, s_ref, w_ref, a, b)
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
            "show_eval_warnings": False,  # a NaN trial point is IPOPT's to reject, quietly
            "ipopt.tol": 1e-12, "ipopt.constr_viol_tol": 1e-12, "ipopt.max_iter": 200}
    return ca.nlpsol("crossing_nlp", "ipopt", {"x": y, "p": p, "f": f, "g": g}, opts)


def _build_fold_nlp(space: DesignSpace):
    import casadi as ca

    n, m = space.n, len(space.names)
    k = 2 * n + 2
    sym = _sym(space)
    _, _, data, c, scale = _symbols(space)
    # separate symbols: an MX Jacobian is taken with respect to a symbol, not a slice
    yx, w, z = sym("yx", k), sym("w", k), sym("z", m)
    y = ca.vertcat(yx, w, z)
    lo, hi = sym("lo", m), sym("hi", m)
    theta0, theta_ref = sym("theta0", m), sym("theta_ref", m)
    s_ref, w_ref = sym("s_ref"), sym("w_ref")
    theta = lo + z * (hi - lo)
    x = ca.vertcat(s_ref * yx[0], w_ref * yx[1], yx[2:])
    F = _residual(space, x, theta, data, c, scale)
    g = ca.vertcat(F, ca.mtimes(ca.jacobian(F, yx), w), ca.sumsqr(w) - 1,
                   *constraint_expressions(space, theta).values())
    f = ca.sumsqr((theta - theta0) / theta_ref)
    p = ca.vertcat(lo, hi, theta0, theta_ref, data, c, scale, s_ref, w_ref)
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
            "ipopt.tol": 1e-12, "ipopt.constr_viol_tol": 1e-12, "ipopt.max_iter": 300}
    return ca.nlpsol("fold_nlp", "ipopt", {"x": y, "p": p, "f": f, "g": g}, opts)
