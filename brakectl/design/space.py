"""The design space of a model: its numeric parameters and its matrices as CasADi expressions.

For the paper's brake (:class:`~brakectl.models.params.Params`) the parameters are the 12
fields of :class:`~brakectl.models.params.BrakeParams` (the gear, load and initial tables
do not enter the brake's matrices) and the matrices of :func:`brakectl.brake_family` are
typed here once more as CasADi expressions of them (tested entry by entry against it).
For a :class:`~brakectl.models.family.SpeedFamily` with named factors
(``family.parameters``, ``family.terms``) the matrices are polynomial in the factors by
construction: ``X(theta) = X0 + sum_t prod_j theta_j^e_tj T_t`` over the family's terms
``t`` (a matrix ``T_t`` times a product of factors; affine for ``times = NAME``), as the
model file composes them. All nine matrices of the family
(:data:`~brakectl.models.family.MATRICES`) are carried.

Every CasADi function of this room is built once per model kind and size (this module's
:meth:`DesignSpace.key`) and called with the numbers of a particular model as parameters.

Examples
--------
>>> import brakectl
>>> from brakectl.design.space import design_space
>>> space = design_space(brakectl.preset("paper"))
>>> space.names[:3], space.key
(('r', 'h', 'I_D1'), ('brake', 'four_contact'))
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from brakectl.models.family import MATRICES, SpeedFamily, is_sparse
from brakectl.models.params import BrakeParams, Params, numeric_fields

BRAKE_FIELDS = tuple(f.name for f in dataclasses.fields(BrakeParams))
"""The numeric parameters of the paper's brake, in table order."""


def brake_matrices_ca(theta, model: str):
    """The nine matrices (:data:`~brakectl.models.family.MATRICES` order:
    ``M, C1, C0, G, C2, Km1, K0, K1, K2``) of the 2-DOF brake as CasADi expressions.

    ``theta`` is a CasADi vector of the :data:`BRAKE_FIELDS` in that order; ``model`` the
    variant (``four_contact`` or ``two_contact``). Same matrices as
    :func:`brakectl.brake_family` (docs/model.md), written for symbols.
    """
    import casadi as ca

    b = dict(zip(BRAKE_FIELDS, ca.vertsplit(theta), strict=True))
    r, h, mu, N0, k, d = b["r"], b["h"], b["mu"], b["N0"], b["k"], b["d"]
    if model == "two_contact":
        cg, sg = 1.0, 0.0
    else:
        cg, sg = 1 + ca.cos(b["alpha"]), ca.sin(b["alpha"])
    beta = ca.vertcat(2 * r**2 * cg, -2 * r * (mu * h + r * sg))
    e1 = ca.DM([[1.0, 0.0]])
    f = mu * h**2 * N0 / (2 * r)

    def mat(rows):
        return ca.vertcat(*[ca.horzcat(*row) for row in rows])

    M = mat([[b["I_D1"], 0], [0, b["I_D2"]]])
    C0 = b["d_t"] * ca.DM.eye(2) + d * ca.mtimes(beta, e1)
    C1 = mat([[f, 0], [0, 0]])
    G = mat([[0, b["I_D3"]], [-b["I_D3"], 0]])
    K0 = mat([[b["k_t"] + 2 * N0 * h, f],
              [-2 * mu * r * N0 * cg, b["k_t"] + 2 * N0 * (h + mu**2 * h + r * mu * sg)]])
    K0 = K0 + k * ca.mtimes(beta, e1)
    zero = ca.DM.zeros(2, 2)
    return M, C1, C0, G, zero, zero, K0, zero, zero


@dataclass(frozen=True, eq=False)
class DesignSpace:
    """The numeric parameters of a model and how its matrices depend on them.

    Attributes
    ----------
    model : Params or SpeedFamily
        The model at its own parameter values.
    names : tuple of str
        Every numeric parameter, in a fixed order.
    values : ndarray
        Their values in ``model``.
    n : int
        Number of degrees of freedom.
    data : ndarray
        Numbers the symbolic matrices need besides the parameters (a family's factor-free
        matrices and term matrices ``T_t``, column-major; empty for the brake).
    key : tuple
        Model kind, size and (a family) the structure of its terms: CasADi functions are
        built once per key.
    """

    model: Params | SpeedFamily
    names: tuple[str, ...]
    values: np.ndarray
    n: int
    data: np.ndarray
    key: tuple

    def __repr__(self) -> str:
        return f"DesignSpace({self.key}, {len(self.names)} parameters)"

    def index(self, name: str) -> int:
        """Position of the parameter ``name`` (``ValueError`` naming the known ones)."""
        if name in self.names:
            return self.names.index(name)
        known = ", ".join(self.names)
        if isinstance(self.model, Params) and name in numeric_fields(self.model):
            raise ValueError(f"{name} ({self.model.table_of(name)} table) does not enter the "
                             f"brake's matrices, so its stability does not depend on it; "
                             f"brake parameters are: {known}")
        raise ValueError(f"unknown parameter {name!r}; numeric parameters of this model "
                         f"are: {known}")

    def with_values(self, values: dict[str, float]) -> Params | SpeedFamily:
        """The model with the parameters in ``values`` changed (validated by the model)."""
        model = self.model
        for name, v in values.items():
            self.index(name)
            model = model.with_value(name, float(v))
        return model

    def matrices(self, theta, data):
        """The nine matrices (:data:`~brakectl.models.family.MATRICES` order) as CasADi
        expressions of ``theta`` (and ``data``)."""
        import casadi as ca

        if self.key[0] == "brake":
            return brake_matrices_ca(theta, self.key[1])
        n, nn = self.n, self.n * self.n

        def block(i):
            return ca.reshape(data[i * nn : (i + 1) * nn], n, n)

        out = [block(k) for k in range(len(MATRICES))]
        for i, (k, powers) in enumerate(self.key[3]):
            coef = 1
            for j, e in enumerate(powers):
                if e:
                    coef = coef * theta[j] ** e
            out[k] = out[k] + coef * block(len(MATRICES) + i)
        return tuple(out)


def _pack(arrays) -> np.ndarray:
    """(n, n) arrays column-major in one vector (CasADi's reshape order)."""
    return np.concatenate([np.asarray(a).T.ravel() for a in arrays])


def _dense(a) -> np.ndarray:
    return a.toarray() if is_sparse(a) else np.asarray(a, dtype=float)


def _factor_terms(family: SpeedFamily, names) -> tuple[np.ndarray, tuple]:
    """The data (factor-free matrices, then each term's matrix) and the structure
    ``((matrix index, power of each factor), ...)`` of the family's terms."""
    base = family.factor_free()
    n = family.n
    F0 = [_dense(base.get(key, np.zeros((n, n)))) for key in MATRICES]
    structure = tuple((MATRICES.index(t.matrix), tuple(t.factors.count(f) for f in names))
                      for t in family.terms)
    return _pack(F0 + [_dense(t.value) for t in family.terms]), structure


def design_space(model: Params | SpeedFamily) -> DesignSpace:
    """The :class:`DesignSpace` of a ``Params`` or of a ``SpeedFamily`` with named factors.

    Raises
    ------
    ValueError
        For any other object, or a family without named factors.
    """
    if isinstance(model, Params):
        values = np.array([model.value(name) for name in BRAKE_FIELDS])
        return DesignSpace(model, BRAKE_FIELDS, values, 2, np.zeros(0),
                           ("brake", model.model))
    if isinstance(model, SpeedFamily):
        if model.is_complex:
            raise ValueError("design, sensitivities and worst cases need real matrices; this "
                             "model has complex ones (hysteretic damping)")
        params = dict(getattr(model, "parameters", None) or {})
        if not params:
            raise ValueError("this model has no named factors to differentiate or design "
                             "with; give a TOML model file whose [parameters] table names "
                             "them (a term with times = NAME), or the paper's brake")
        names = tuple(params)
        values = np.array([float(params[k]) for k in names])
        if not np.all(np.isfinite(values)):
            raise ValueError("named factors must be finite numbers")
        data, structure = _factor_terms(model, names)
        return DesignSpace(model, names, values, model.n, data,
                           ("family", model.n, len(names), structure))
    raise ValueError(f"expected Params or SpeedFamily, got {type(model).__name__}")


def relative_size(values: np.ndarray) -> np.ndarray:
    """A positive reference size per parameter (``|value|``, 1 where it is 0)."""
    v = np.abs(np.asarray(values, dtype=float))
    return np.where(v > 0, v, 1.0)

