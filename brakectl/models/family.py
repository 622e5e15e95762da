"""Speed-dependent quadratic eigenvalue models.

Every linear model brakectl analyses is a member of the family

    lambda^2 M + lambda C(speed) + K(speed),
    C(speed) = C1 / speed + C0 + speed G + speed^2 C2,
    K(speed) = Km1 / speed + K0 + speed K1 + speed^2 K2,

of any size ``n``, with nine constant matrices (:data:`MATRICES`), by power of the speed:

================  =========  ======  =====================================  ======
power of speed    -1         0       1                                      2
================  =========  ======  =====================================  ======
damping           ``C1``     ``C0``  ``G``                                  ``C2``
stiffness         ``Km1``    ``K0``  ``K1``                                 ``K2``
================  =========  ======  =====================================  ======

``C1 / speed`` is friction-direction damping, ``speed G`` the gyroscopic coupling (skew; in
a family built in code any damping proportional to the speed), ``speed K1`` the circulatory
stiffness of rotating (internal) damping (``Omega c_i J`` for a rotor), ``speed^2 K2``
centrifugal stiffening. The paper's 2-DOF brake is
one instance (:func:`brakectl.brake_family`); a finite-element-reduced brake is another
(:func:`brakectl.load_model`). Every analysis takes either kind of model and turns it into a
family with :func:`as_family`.

Examples
--------
>>> import numpy as np, brakectl
>>> fam = brakectl.SpeedFamily.from_terms(
...     {"M": np.eye(2), "C0": 0.1 * np.eye(2), "K0": np.diag([4.0, 9.0])},
...     factors={"friction": {"K0": np.array([[0.0, 1.0], [-1.0, 0.0]])}},
...     parameters={"friction": 0.5}, name="toy")
>>> fam
SpeedFamily('toy', n=2, parameters={'friction': 0.5})
>>> float(fam.with_value("friction", 2.0).K0[0, 1])
2.0
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import NamedTuple

import numpy as np


def check_speed(speed) -> np.ndarray:
    """``speed`` as a float array, or a ``ValueError`` saying why it is not a valid speed."""
    try:
        s = np.asarray(speed, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"speed must be a number in rad/s, got {speed!r}") from None
    if s.size == 0:
        raise ValueError("speed: no speeds given")
    if not np.all(np.isfinite(s)):
        raise ValueError(f"speed must be finite, got {speed!r}")
    if np.any(s <= 0):
        bad = s[s <= 0].flat[0]
        raise ValueError(
            f"speed = {bad:g} rad/s is not > 0; the brake model is singular at standstill "
            "(its friction damping term divides by the speed)"
        )
    return s


SPEED_LIMITS = (1e-6, 1e6)
"""Disc speeds (rad/s) an analysis accepts: about one turn in 70 days to 1e7 rpm. Beyond,
the terms in ``1/speed`` (friction damping) or ``speed`` (gyroscopic) outweigh the
stiffness by so much that double precision loses the growth rates (at 1e-300 rad/s the
paper's brake shows a pole at +3e281 1/s), or ``speed^2`` overflows."""


def check_speed_limits(speed):
    """``speed`` (rad/s; a number or an array) as float(s) inside :data:`SPEED_LIMITS`, else
    a ``ValueError`` naming the first speed outside."""
    s = check_speed(speed)
    lo, hi = SPEED_LIMITS
    bad = s[(s < lo) | (s > hi)]
    if bad.size:
        raise ValueError(f"speed = {bad.flat[0]:g} rad/s is outside {lo:g}..{hi:g} rad/s, "
                         "where the model is resolved in double precision")
    return float(s) if s.ndim == 0 else s


_MIN_EIG_WORK = 32_000
"""Eigenvalue work (matrices x size^3) per thread below which a thread does not pay."""


_BLAS_CONTROLLER = None
"""The :class:`threadpoolctl.ThreadpoolController` of :func:`one_blas_thread`, made on first use."""


def one_blas_thread():
    """A context manager running BLAS with one thread inside it.

    The libraries are found once per process (a cached ``ThreadpoolController``; numpy's and
    scipy's BLAS are loaded before it looks): ``threadpool_limits`` rescans every loaded
    library on each call, a cost of the order of a whole 2-DOF ``critical_speeds`` (three
    calls per result; analyses/README.md, "Fixed cost of a small model").
    """
    global _BLAS_CONTROLLER
    if _BLAS_CONTROLLER is None:
        import scipy.linalg  # noqa: F401  (its BLAS must be loaded for the controller to see it)
        from threadpoolctl import ThreadpoolController

        _BLAS_CONTROLLER = ThreadpoolController()
    return _BLAS_CONTROLLER.limit(limits=1, user_api="blas")


def batched_eigvals(A: np.ndarray) -> np.ndarray:
    """``np.linalg.eigvals`` of a stack of matrices, split over the CPUs for large stacks.

    LAPACK releases the GIL, so chunks of the stack run in parallel threads; each chunk
    is the same LAPACK call as in one batched ``np.linalg.eigvals``, so the eigenvalues
    are identical. Small stacks (< about 500 4x4 matrices per CPU) stay in one call, and
    below :data:`_MIN_EIG_WORK` BLAS is left alone (it does not thread such small work).
    Otherwise BLAS runs with one thread: the parallelism is over the stack, and OpenBLAS's
    own threads on top of it slow a loaded machine down many times
    (analyses/README.md, "Timings behind choices in the code").
    """
    A = np.asarray(A)
    size = A.shape[-1] if A.ndim else 0
    if A.size * size < _MIN_EIG_WORK:  # matrices x size^3
        return np.linalg.eigvals(A)
    with one_blas_thread():
        if A.ndim < 3:
            return np.linalg.eigvals(A)
        stack = A.reshape(-1, size, size)
        workers = (len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity")
                   else os.cpu_count())
        parts = min(workers or 1, len(stack) * size**3 // _MIN_EIG_WORK)
        if parts < 2:
            return np.linalg.eigvals(A)
        with ThreadPoolExecutor(parts) as pool:
            chunks = list(pool.map(np.linalg.eigvals, np.array_split(stack, parts)))
    return np.concatenate(chunks).reshape(A.shape[:-1])


MATRICES = ("M", "C1", "C0", "G", "C2", "Km1", "K0", "K1", "K2")
"""Names of the nine matrices of a speed family, in the order of :func:`state_matrices`:
``M``, the damping terms (:data:`DAMPING`) and the stiffness terms (:data:`STIFFNESS`)."""

DAMPING = ("C1", "C0", "G", "C2")
"""The damping matrices, multiplying ``speed^-1, 1, speed, speed^2``."""

STIFFNESS = ("Km1", "K0", "K1", "K2")
"""The stiffness matrices, multiplying ``speed^-1, 1, speed, speed^2``."""

POWER = {**dict(zip(DAMPING, (-1, 0, 1, 2), strict=True)),
         **dict(zip(STIFFNESS, (-1, 0, 1, 2), strict=True))}
"""Power of the speed each damping or stiffness matrix multiplies."""

SPEED_TERMS = ("C1", "G", "C2", "Km1", "K1", "K2")
"""The matrices that make a family depend on the speed."""


def laurent(terms, s):
    """``t[0] / s + t[1] + s t[2] + s^2 t[3]`` of four coefficients (numbers, arrays
    broadcast against ``s``, or CasADi expressions): ``C(s)`` of :data:`DAMPING`, ``K(s)`` of
    :data:`STIFFNESS`, ``A(s)`` of a first-order family."""
    a, b, c, d = terms
    return a / s + b + s * c + (s * s) * d


def laurent_derivative(terms, s):
    """``d/ds`` of :func:`laurent`: ``-t[0] / s^2 + t[2] + 2 s t[3]``."""
    a, _, c, d = terms
    return -a / (s * s) + c + (2 * s) * d


def split(mats):
    """``(M, damping terms, stiffness terms)`` of the nine matrices in :data:`MATRICES` order."""
    return mats[0], tuple(mats[1:5]), tuple(mats[5:9])


def state_matrices(mats, speeds) -> np.ndarray:
    """``A(s) = [[0, I], [-M^-1 K(s), -M^-1 C(s)]]`` for the nine matrices ``mats`` (in
    :data:`MATRICES` order, each (..., n, n)) and speeds broadcast against their leading axes.

    Built from the ``M^-1`` products, so a grid of speeds costs a few broadcast
    multiply-adds instead of one solve per speed.
    """
    M, C, K = split(mats)
    Minv = np.linalg.inv(M)
    return _assemble(*([-(Minv @ X) if np.any(X) else 0.0 for X in part] for part in (K, C)),
                     np.asarray(speeds, dtype=float)[..., None, None], M.shape)


def _assemble(K, C, s, shape) -> np.ndarray:
    """``[[0, I], [laurent(K, s), laurent(C, s)]]`` of the terms ``-M^-1 X`` (0 where
    ``X = 0``); ``shape`` of ``M`` (with any batch axes)."""
    n = shape[-1]
    MK, MC = laurent(K, s), laurent(C, s)
    lead = np.broadcast_shapes(np.shape(MK), np.shape(MC), shape, s.shape)[:-2]
    A = np.zeros(lead + (2 * n, 2 * n), dtype=np.result_type(MK, MC, float))
    A[..., :n, n:] = np.eye(n)
    A[..., n:, :n] = MK
    A[..., n:, n:] = MC
    return A


def polynomial_speeds(coef) -> np.ndarray:
    """Every real ``s > 0`` where the matrix polynomial ``sum_k s^k coef[k]`` is singular,
    sorted.

    Its eigenvalues are those of a block companion pencil (size ``d N``, ``d`` its degree
    after dropping zero leading coefficients), so all are found at once however close two
    lie. Near-real ones (relative imaginary part below 1e-6) are returned; the caller
    confirms a sign change.
    """
    import scipy.linalg

    coef = [np.asarray(c, dtype=float) for c in coef]
    while len(coef) > 2 and not np.any(coef[-1]):
        coef.pop()
    d, n = len(coef) - 1, coef[0].shape[0]
    X = np.eye(d * n)
    X[-n:, -n:] = coef[-1]
    Y = np.zeros((d * n, d * n))
    Y[: (d - 1) * n, n:] = -np.eye((d - 1) * n)
    Y[-n:, :] = np.hstack(coef[:-1])
    t = scipy.linalg.eigvals(-Y, X)
    t = t[np.isfinite(t)]
    keep = (np.abs(t.imag) <= 1e-6 * np.abs(t)) & (t.real > 0)
    return np.sort(t.real[keep])


CHUNK_BYTES = 64 * 2**20
"""Largest stack of state matrices built at once by :meth:`SpeedFamily.poles`."""


def is_sparse(a) -> bool:
    """True for a ``scipy.sparse`` matrix or array (without importing scipy otherwise)."""
    return hasattr(a, "tocsr") and hasattr(a, "toarray")


def real_matrix(a, name: str):
    """``a``, or its real part when it is of a complex type with every imaginary part zero
    (nothing is lost); a ``ValueError`` for a complex matrix, never a silent real part."""
    try:
        values = a.data if is_sparse(a) else np.asarray(a)
    except (TypeError, ValueError):  # not numbers: the caller says so
        return a
    if not np.iscomplexobj(values):
        return a
    if np.any(values.imag != 0):
        big = np.abs(values.imag).max()
        size = f" (largest |imaginary part| {big:.3g})" if np.isfinite(big) else ""
        raise ValueError(f"{name} is complex{size}: complex matrices are supported in the "
                         "damping and stiffness of a speed family only (e.g. hysteretic "
                         "damping K (1 + i eta)); give a real matrix here")
    return a.real if is_sparse(a) else values.real


def checked_matrix(a, name: str, n: int | None, allow_complex: bool = False):
    """``a`` as a private read-only float array (sparse: CSR), shape and finiteness checked;
    a complex matrix is refused (:func:`real_matrix`), not cut to its real part, unless
    ``allow_complex`` (then it stays complex; a complex type with zero imaginary parts is
    read as real either way)."""
    try:
        a = real_matrix(a, name)
        dtype = float
    except ValueError:
        if not allow_complex:
            raise
        dtype = complex
    if is_sparse(a):
        a = a.tocsr().astype(dtype, copy=True)
        a.sum_duplicates()
        a.data.setflags(write=False)
        values = a.data
    else:
        try:
            a = np.array(a, dtype=dtype)  # a private copy
        except (TypeError, ValueError):
            raise ValueError(f"{name} is not a numeric matrix") from None
        a.setflags(write=False)
        values = a
    if a.ndim != 2 or a.shape[0] != a.shape[1] or (n is not None and a.shape != (n, n)):
        want = f"{n} x {n}, the size of M" if n is not None else "n x n"
        got = ("a single number" if a.ndim == 0 else
               f"a vector of {a.shape[0]} entries" if a.ndim == 1 else
               f"shape {' x '.join(map(str, a.shape))}")
        raise ValueError(f"{name} must be a square matrix ({want}), got {got}")
    if not np.isfinite(values).all():
        raise ValueError(f"{name} has non-finite entries")
    return a


def _signals(signals, what: str, size: int, dofs: tuple[str, ...]) -> Mapping:
    """Named input columns (``size = n``) or sensor rows (``size = 2n``) as read-only real
    vectors, checked; a state's name (``<dof>``, ``<dof>_dot``) is refused as a signal name."""
    if not isinstance(signals, Mapping):
        raise ValueError(f"{what} must map signal names to vectors, got {signals!r}")
    states = {*dofs, *(f"{q}_dot" for q in dofs)}
    out = {}
    for name, vec in signals.items():
        if not isinstance(name, str) or not name.strip():
            raise ValueError(f"{what}: signal names must be non-empty strings, got {name!r}")
        if name in states:
            raise ValueError(f"{what}: {name!r} is the name of a state (states are sensors "
                             "by name already); name the signal otherwise")
        if is_sparse(vec):
            vec = vec.toarray()
        try:
            a = np.array(real_matrix(vec, f"{what} {name}"), dtype=float)
        except (TypeError, ValueError) as exc:
            if "complex" in str(exc):
                raise
            raise ValueError(f"{what} {name} is not a numeric vector") from None
        if a.size != size or (a.ndim == 2 and 1 not in a.shape) or a.ndim > 2:
            shape = " x ".join(map(str, a.shape)) or "a single number"
            raise ValueError(f"{what} {name} must have {size} entries "
                             f"({'one per DOF' if what == 'inputs' else 'q and q_dot'}), "
                             f"got shape {shape}")
        if not np.isfinite(a).all():
            raise ValueError(f"{what} {name} has non-finite entries")
        a = a.reshape(size)
        a.setflags(write=False)
        out[name] = a
    return MappingProxyType(out)


def _check_mass(M) -> None:
    """``M`` symmetric positive definite, else a one-line ``ValueError``."""
    size = abs(M).max() if M.shape[0] else 0.0
    asym = abs(M - M.T).max() if M.shape[0] else 0.0
    if not size > 0:
        raise ValueError("M is zero; the mass matrix must be symmetric positive definite")
    if asym > 1e-10 * size:
        raise ValueError(f"M is not symmetric (largest |M - M^T| = {asym:.3g}, "
                         f"largest |M| = {size:.3g}); the mass matrix must be symmetric "
                         "positive definite")
    dense = M.toarray() if is_sparse(M) else M
    try:
        np.linalg.cholesky(0.5 * (dense + dense.T))
    except np.linalg.LinAlgError:
        low = float(np.linalg.eigvalsh(0.5 * (dense + dense.T))[0])
        raise ValueError(f"M is not positive definite (smallest eigenvalue {low:.3g}); "
                         "the mass matrix must be symmetric positive definite") from None


def check_gyroscopic(G, name: str = "G") -> None:
    """``G`` skew-symmetric (``G^T = -G`` to ``1e-10 max |G|``), else a one-line
    ``ValueError``: a gyroscopic matrix is skew. Model files are held to it for their ``G``
    key (a non-skew damping proportional to the speed is a ``C0`` term with ``speed = 1``);
    a family built in code may use ``G`` as any coefficient of the speed in the damping."""
    size = abs(G).max() if G.shape[0] else 0.0
    sym = abs(G + G.T).max() if G.shape[0] else 0.0
    if sym > 1e-10 * size:
        raise ValueError(f"{name} is not skew-symmetric (largest |G + G^T| = {sym:.3g}, largest "
                         f"|G| = {size:.3g}): the gyroscopic matrix must satisfy G^T = -G; "
                         "give a damping proportional to the speed as a C0 term with "
                         "speed = 1")


def _nonzero(X) -> bool:
    return bool(X.count_nonzero()) if is_sparse(X) else bool(np.any(X))


def _check_value(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"factor {name!r} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"factor {name!r} must be finite, got {value!r}")
    return v


class Term(NamedTuple):
    """One named-factor term of a :class:`SpeedFamily`: ``matrix`` (a name of
    :data:`MATRICES`) gains ``prod(parameters[f] for f in factors) * value``; a factor named
    twice enters squared."""

    matrix: str
    factors: tuple[str, ...]
    value: np.ndarray


def _coefficient(factors, values) -> float:
    return math.prod(values[f] for f in factors)


@dataclass(frozen=True, eq=False, repr=False)
class SpeedFamily:
    """Matrices of ``lambda^2 M + lambda C(speed) + K(speed)``,
    ``C = C1/speed + C0 + speed G + speed^2 C2``, ``K = Km1/speed + K0 + speed K1 +
    speed^2 K2`` (the table of the module documentation).

    The matrices are polynomial in the named factors ``parameters``: a matrix ``X`` is its
    factor-free part plus the sum of its :attr:`terms`, each a constant matrix times a
    product of factors (``times = "friction"``: affine; ``times = ["friction",
    "pressure"]``: a product, a name given twice a square), so that ``with_value`` varies a
    factor exactly as :meth:`brakectl.Params.with_value` varies a field. Build a family with
    factors by :meth:`from_terms`.

    Attributes
    ----------
    M, C0, C1, G, K0, K2, C2, Km1, K1 : ndarray or scipy.sparse matrix, shape (n, n)
        Mass (real, symmetric positive definite), the damping terms ``C1`` (times 1/speed), ``C0``,
        ``G`` (per rad/s; gyroscopic when skew), ``C2`` (per (rad/s)^2) and the stiffness
        terms ``Km1`` (times 1/speed), ``K0``, ``K1`` (per rad/s), ``K2`` (per (rad/s)^2), at
        the current factor values; ``C2``, ``Km1``, ``K1`` default to zero. Damping and
        stiffness may be complex (hysteretic damping; :attr:`is_complex`). A matrix given
        sparse stays sparse (CSR); dense algorithms use :meth:`dense`.
    dofs : tuple of str
        Names of the ``n`` degrees of freedom (default ``q1 ... qn``).
    name : str or None
        What the model is (e.g. the model file's ``name``).
    parameters : mapping of str to float
        The named factors and their current values (empty for a family without factors).
    factors : mapping of str to mapping of str to matrix
        Given: the terms affine in one factor each (factor -> matrix name -> matrix). Stored:
        for each factor, the derivative of each matrix it enters with respect to it at the
        current values (for affine terms, the matrices it multiplies). Ignored as input when
        ``terms`` is given.
    terms : tuple of Term
        Every named-factor term ``(matrix name, factor names, matrix)`` (affine ones from
        ``factors`` included).
    inputs : mapping of str to ndarray (n,)
        Named force inputs (actuators): each a column of ``B`` in ``M q'' + C q' + K q =
        B u`` (a model file's ``[io] inputs``; empty: none).
    outputs : mapping of str to ndarray (2n,)
        Named sensors: each a row ``c`` of ``y = c [q, q']`` (a model file's ``[io]
        outputs``; the states ``<dof>``, ``<dof>_dot`` are sensors by name besides these).

    Examples
    --------
    >>> import numpy as np, brakectl
    >>> fam = brakectl.SpeedFamily(M=np.eye(2), C0=np.eye(2), C1=np.zeros((2, 2)),
    ...                            G=np.zeros((2, 2)), K0=np.eye(2), K2=np.zeros((2, 2)))
    >>> fam.dofs, fam.n
    (('q1', 'q2'), 2)
    """

    M: np.ndarray
    C0: np.ndarray
    C1: np.ndarray
    G: np.ndarray
    K0: np.ndarray
    K2: np.ndarray
    C2: np.ndarray | None = None
    Km1: np.ndarray | None = None
    K1: np.ndarray | None = None
    dofs: tuple[str, ...] | None = None
    name: str | None = None
    parameters: Mapping[str, float] = field(default_factory=dict)
    factors: Mapping[str, Mapping[str, np.ndarray]] = field(default_factory=dict)
    terms: tuple = ()
    inputs: Mapping[str, np.ndarray] = field(default_factory=dict)
    outputs: Mapping[str, np.ndarray] = field(default_factory=dict)

    def __post_init__(self):
        n = len(self.dofs) if self.dofs is not None else None
        if n is None:
            n = checked_matrix(self.M, "M", None).shape[0]
        for key in MATRICES:
            value = getattr(self, key)
            if value is None:
                value = np.zeros((n, n))
            object.__setattr__(self, key, checked_matrix(value, key, n, key != "M"))
        n = self.M.shape[0]
        dofs = tuple(f"q{i + 1}" for i in range(n)) if self.dofs is None else tuple(self.dofs)
        if len(set(dofs)) != len(dofs) or not all(isinstance(d, str) and d for d in dofs):
            raise ValueError("dofs must be distinct non-empty names")
        object.__setattr__(self, "dofs", dofs)
        _check_mass(self.M)
        for what, size in (("inputs", n), ("outputs", 2 * n)):
            object.__setattr__(self, what, _signals(getattr(self, what), what, size, dofs))
        clash = sorted(set(self.inputs) & set(self.outputs))
        if clash:
            raise ValueError(f"signal {clash[0]!r} is named both as an input and an output")
        params = {str(k): _check_value(k, v) for k, v in dict(self.parameters).items()}
        raw = (list(self.terms) if self.terms else
               [(key, (f,), t) for f, ts in self.factors.items() for key, t in ts.items()])
        terms = []
        for entry in raw:
            try:
                key, names, value = entry
            except (TypeError, ValueError):
                raise ValueError("a term must be (matrix name, factor names, matrix), got "
                                 f"{entry!r}") from None
            names = (names,) if isinstance(names, str) else tuple(names)
            label = " * ".join(map(repr, names)) or "nothing"
            if key not in MATRICES:
                raise ValueError(f"factor {label} multiplies unknown matrix {key!r}; matrices "
                                 f"are: {', '.join(MATRICES)}")
            if not names or not all(isinstance(f, str) for f in names):
                raise ValueError(f"a term of {key} must name one or more factors")
            terms.append(Term(key, names, checked_matrix(
                value, f"{key} term of factor {label}", n, key != "M")))
        used = {f for t in terms for f in t.factors}
        if used != set(params):
            raise ValueError(f"factors {sorted(used)} and parameters {sorted(params)} "
                             "must name the same factors")
        derived: dict = {f: {} for f in params}
        for t in terms:
            for f in set(t.factors):
                rest = list(t.factors)
                rest.remove(f)
                d = t.factors.count(f) * _coefficient(rest, params) * t.value
                derived[f][t.matrix] = d if t.matrix not in derived[f] else derived[f][t.matrix] + d
        object.__setattr__(self, "parameters", MappingProxyType(params))
        object.__setattr__(self, "terms", tuple(terms))
        object.__setattr__(self, "factors", MappingProxyType(
            {f: MappingProxyType(d) for f, d in derived.items()}))
        object.__setattr__(self, "_dense", None)
        object.__setattr__(self, "_sparse", any(is_sparse(getattr(self, key)) for key in MATRICES)
                           or any(is_sparse(t.value) for t in terms))
        object.__setattr__(self, "_state_parts", None)
        object.__setattr__(self, "_complex", any(np.iscomplexobj(getattr(self, k))
                                                 for k in MATRICES))

    @classmethod
    def from_terms(cls, base: Mapping, factors: Mapping | None = None,
                   parameters: Mapping | None = None, *, terms=(), dofs=None,
                   name: str | None = None, inputs: Mapping | None = None,
                   outputs: Mapping | None = None) -> SpeedFamily:
        """A family whose matrices are ``base[X]`` plus its factor terms at ``parameters``.

        Parameters
        ----------
        base : mapping of str to matrix
            The factor-free part of each matrix (``"M"``, ``"C0"``, ...); a missing
            matrix is zero (``M`` is required).
        factors : mapping of str to mapping of str to matrix, optional
            For each named factor, the matrices it multiplies (affine terms).
        parameters : mapping of str to float, optional
            The value of each factor (default 1.0 for a factor not given).
        terms : sequence of (str, tuple of str, matrix), optional
            Product terms ``(matrix name, factor names, matrix)``: the matrix times the
            product of the factors' values (a name given twice: its square).
        dofs, name, inputs, outputs : optional
            As for :class:`SpeedFamily`.

        Examples
        --------
        >>> import numpy as np, brakectl
        >>> fam = brakectl.SpeedFamily.from_terms(
        ...     {"M": np.eye(1), "K0": np.ones((1, 1))}, {"k": {"K0": np.ones((1, 1))}},
        ...     {"k": 3.0})
        >>> float(fam.K0[0, 0])
        4.0
        >>> pq = brakectl.SpeedFamily.from_terms(
        ...     {"M": np.eye(1)}, terms=[("K0", ("p", "q"), np.ones((1, 1)))],
        ...     parameters={"p": 2.0, "q": 3.0})
        >>> float(pq.K0[0, 0]), float(pq.with_value("q", 0.5).K0[0, 0])
        (6.0, 1.0)
        """
        terms = [(key, (f,), t) for f, ts in dict(factors or {}).items()
                 for key, t in ts.items()] + [
            (key, (fs,) if isinstance(fs, str) else tuple(fs), t) for key, fs, t in terms]
        named = set(f for _, fs, _ in terms for f in fs)
        values = {}
        for f, v in dict(parameters or {}).items():  # in the order given
            if f not in named:
                raise ValueError(f"parameter {f!r} multiplies no matrix")
            values[f] = _check_value(f, v)
        for _, fs, _ in terms:
            for f in fs:
                values.setdefault(f, 1.0)
        unknown = set(base) - set(MATRICES)
        unknown |= {key for key, _, _ in terms} - set(MATRICES)
        if unknown:
            raise ValueError(f"unknown matrix {sorted(unknown)[0]!r}; matrices are: "
                             f"{', '.join(MATRICES)}")
        if "M" not in base:
            raise ValueError("the mass matrix M is required")
        n = checked_matrix(base["M"], "M", None).shape[0]
        mats = {}
        checked = [Term(key, fs, checked_matrix(
            t, f"{key} term of factor {' * '.join(map(repr, fs))}", n, key != "M"))
                   for key, fs, t in terms]
        for key in MATRICES:
            total = base.get(key)
            for t in checked:
                if t.matrix == key:
                    term = _coefficient(t.factors, values) * t.value
                    total = term if total is None else total + term
            mats[key] = np.zeros((n, n)) if total is None else total
        fam = cls(**mats, dofs=dofs, name=name, parameters=values, terms=tuple(checked),
                  inputs=inputs or {}, outputs=outputs or {})
        object.__setattr__(fam, "_base", MappingProxyType(dict(base)))
        return fam

    @property
    def n(self) -> int:
        """Number of degrees of freedom."""
        return len(self.dofs)

    @property
    def is_sparse(self) -> bool:
        """True when any matrix is stored sparse."""
        return any(is_sparse(getattr(self, key)) for key in MATRICES)

    @property
    def is_complex(self) -> bool:
        """True when a matrix has nonzero imaginary parts (e.g. hysteretic damping
        ``K (1 + i eta)``): the spectrum is then not symmetric about the real axis."""
        return self._complex

    @property
    def speed_independent(self) -> bool:
        """True when no matrix of :data:`SPEED_TERMS` (nor a factor term of one) is nonzero:
        the poles are the same at every speed."""
        return not any(_nonzero(getattr(self, k)) for k in SPEED_TERMS) and not any(
            t.matrix in SPEED_TERMS and _nonzero(t.value) for t in self.terms)

    def dense(self) -> SpeedFamily:
        """This family with every matrix a dense ndarray (itself when already dense).

        Dense algorithms (eigenvalues of the state matrix, the crossing solver) call this
        once; the conversion is cached.
        """
        if not self._sparse:
            return self
        if self._dense is None:
            mats = {k: (m.toarray() if is_sparse(m) else m)
                    for k in MATRICES for m in [getattr(self, k)]}
            terms = tuple(Term(t.matrix, t.factors, t.value.toarray() if is_sparse(t.value)
                               else t.value) for t in self.terms)
            object.__setattr__(self, "_dense", SpeedFamily(
                **mats, dofs=self.dofs, name=self.name, parameters=self.parameters,
                terms=terms, inputs=self.inputs, outputs=self.outputs))
        return self._dense

    def value(self, name: str) -> float:
        """The value of the named factor ``name``."""
        self._check_factor(name)
        return self.parameters[name]

    def parameter_names(self) -> tuple[str, ...]:
        """The named factors (the model contract, :class:`brakectl.models.contract.Model`)."""
        return tuple(self.parameters)

    def unit(self, name: str) -> str:
        """``"-"``: a named factor is a dimensionless multiplier."""
        self._check_factor(name)
        return "-"

    def with_value(self, name: str, value: float) -> SpeedFamily:
        """A copy with the named factor ``name`` set to ``value``.

        The matrices are recomputed from their factor-free parts and terms (not updated by
        differences), so any sequence of ``with_value`` calls gives the same matrices as
        building the family at those values.
        """
        self._check_factor(name)
        value = _check_value(name, value)
        return SpeedFamily.from_terms(self.factor_free(), terms=self.terms,
                                      parameters={**self.parameters, name: value},
                                      dofs=self.dofs, name=self.name, inputs=self.inputs,
                                      outputs=self.outputs)

    def factor_free(self) -> Mapping:
        """The factor-free part of each matrix (the totals minus the factor terms)."""
        base = getattr(self, "_base", None)
        if base is None:  # built directly
            base = {}
            for key in MATRICES:
                total = getattr(self, key)
                for t in self.terms:
                    if t.matrix == key:
                        total = total - _coefficient(t.factors, self.parameters) * t.value
                base[key] = total
            object.__setattr__(self, "_base", MappingProxyType(base))
        return base

    def project(self, V, *, name: str | None = None) -> SpeedFamily:
        """The Galerkin projection onto the columns of ``V``: every matrix and named factor
        term ``X`` becomes ``V^T X V``.

        ``V`` is real, ``n x k`` with independent columns (e.g. undamped modes,
        :func:`brakectl.models.reduction.undamped_modes`), so the reduced mass stays
        symmetric positive definite; the reduced DOFs are ``r1 ... rk``; a named input
        ``b`` becomes ``V^T b`` and a sensor row ``[cq, cv]`` becomes ``[cq V, cv V]``.
        Eigenvalues of the reduced family approximate those of this one whose mode shapes
        lie near the span of ``V`` (exactly, for a mode shape in the span).

        Examples
        --------
        >>> import numpy as np, brakectl
        >>> fam = brakectl.brake_family(brakectl.preset("paper"))
        >>> red = fam.project(np.eye(2)[:, :1])
        >>> red.n, float(red.M[0, 0]) == float(fam.M[0, 0])
        (1, True)
        """
        V = np.asarray(V, dtype=float)
        if V.ndim != 2 or V.shape[0] != self.n or not 0 < V.shape[1] <= self.n:
            raise ValueError(f"basis must have shape ({self.n}, k) with 1 <= k <= {self.n}, "
                             f"got {V.shape}")

        def proj(X):
            return V.T @ np.asarray(X @ V)

        base = {k: proj(X) for k, X in self.factor_free().items()}
        terms = [(t.matrix, t.factors, proj(t.value)) for t in self.terms]
        n = self.n
        return SpeedFamily.from_terms(base, terms=terms, parameters=self.parameters,
                                      dofs=tuple(f"r{i + 1}" for i in range(V.shape[1])),
                                      name=name if name is not None else self.name,
                                      inputs={u: V.T @ b for u, b in self.inputs.items()},
                                      outputs={y: np.concatenate([c[:n] @ V, c[n:] @ V])
                                               for y, c in self.outputs.items()})

    def _check_factor(self, name: str) -> None:
        if name not in self.parameters:
            known = ", ".join(self.parameters) or "none"
            what = f"model {self.name!r}" if self.name else "this model"
            raise ValueError(f"unknown factor {name!r} of {what}; its named factors are: "
                             f"{known}")

    def __repr__(self) -> str:
        label = f"{self.name!r}, " if self.name else ""
        extra = f", parameters={dict(self.parameters)}" if self.parameters else ""
        sparse = ", sparse" if self.is_sparse else ""
        return f"SpeedFamily({label}n={self.n}{extra}{sparse})"

    def arrays(self) -> tuple[np.ndarray, ...]:
        """The nine matrices, dense, in :data:`MATRICES` order."""
        d = self.dense()
        return tuple(getattr(d, k) for k in MATRICES)

    def damping(self, speed) -> np.ndarray:
        """``C(speed)``, shape (n, n), or (len(speed), n, n) for an array of speeds."""
        d = self.dense()
        s = check_speed(speed)[..., None, None]
        return laurent([getattr(d, k) for k in DAMPING], s)

    def stiffness(self, speed) -> np.ndarray:
        """``K(speed)``, shape (n, n), or (len(speed), n, n) for an array of speeds."""
        d = self.dense()
        s = check_speed(speed)[..., None, None]
        return laurent([getattr(d, k) for k in STIFFNESS], s)

    def matrices(self, speed: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(M, C, K)`` at one speed (dense)."""
        return np.array(self.dense().M), self.damping(speed), self.stiffness(speed)

    def state_matrix(self, speed) -> np.ndarray:
        """First-order ``A = [[0, I], [-M^-1 K, -M^-1 C]]``; batched over an array of speeds."""
        s = check_speed(speed)[..., None, None]
        if self._state_parts is None:  # -M^-1 X of each term (0 where X is zero), once
            d = self.dense()
            Minv = np.linalg.inv(d.M)
            object.__setattr__(self, "_state_parts", tuple(
                tuple(-(Minv @ X) if np.any(X) else 0.0 for X in (getattr(d, k) for k in keys))
                for keys in (STIFFNESS, DAMPING)))
        return _assemble(*self._state_parts, s, self.M.shape)

    def state_matrix_derivative(self, speed: float) -> np.ndarray:
        """``dA/dspeed`` at one speed: ``[[0, 0], [-M^-1 K'(s), -M^-1 C'(s)]]``."""
        d = self.dense()
        s = float(check_speed(speed))
        n = self.n
        dK = laurent_derivative([getattr(d, k) for k in STIFFNESS], s)
        dC = laurent_derivative([getattr(d, k) for k in DAMPING], s)
        dA = np.zeros((2 * n, 2 * n), dtype=np.result_type(dK, dC, float))
        dA[n:, :n] = -np.linalg.solve(d.M, dK)
        dA[n:, n:] = -np.linalg.solve(d.M, dC)
        return dA

    def poles(self, speed) -> np.ndarray:
        """Eigenvalues of ``A(speed)``: shape (2n,), or (len(speed), 2n) for an array.

        Speeds go through in chunks of at most ~64 MB of state matrices, so a large model
        over many speeds does not build every matrix at once.
        """
        s = check_speed(speed)
        per = max(1, CHUNK_BYTES // (8 * (2 * self.n) ** 2))
        if s.ndim == 0 or s.size <= per:
            return batched_eigvals(self.state_matrix(s))
        flat = s.ravel()
        out = np.concatenate([batched_eigvals(self.state_matrix(flat[i : i + per]))
                              for i in range(0, flat.size, per)])
        return out.reshape(s.shape + (2 * self.n,))
