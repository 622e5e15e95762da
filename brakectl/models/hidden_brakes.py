"""Large speed families whose crossings are known exactly: 2-DOF brakes hidden in extra modes.

``hidden_brakes(n_brakes, n_extra, seed=...)`` builds a finite-element-sized
:class:`~brakectl.SpeedFamily` out of pieces whose stability is known independently:

* ``n_brakes`` copies of the paper's 2-DOF brake (:func:`brakectl.brake_family`), each with
  its own seeded random parameters, drawn until its tilt modes lie in the audible band and
  it has at least one crossing inside the speed range (its crossings are then given exactly
  by the 2-DOF Hurwitz count, ``brakectl.critical_speeds(params, speed_range)``);
* ``n_extra`` extra DOFs: single oscillators (modal mass ``m``, stiffness ``m w^2``, damping
  ``2 zeta m w``) with ``w`` above the band and damping ratio ``zeta > 0``, as the many
  stable higher modes of a reduced finite-element model; their modal stiffnesses lie in the
  range of the brakes' (the high modes have small modal masses), so that every entry of the
  mixed matrices is of one size and rounding in the mixing disturbs the brakes only at
  rounding level;

placed on the diagonal in a random order and mixed by one random congruence
``T^T (.) T`` applied to all nine matrices. Since ``det(T^T Q(lambda, s) T) =
det(T)^2 det Q(lambda, s)`` with ``det T != 0``, the eigenvalues at every speed, and so the
crossings, are exactly those of the blocks, while no matrix shows the blocks any more. The
undamped modes of ``(sym(K0), M)`` are those of the blocks too (the congruence maps them by
``T^-1``), so a modal reduction sees the same frequencies.

A user validating a large-model pipeline can run it on such a family and compare with the
union of the blocks' crossings.

Examples
--------
>>> import brakectl
>>> fam, brakes = brakectl.hidden_brakes(3, 20, seed=1)
>>> fam.n, len(brakes)
(26, 3)
>>> ref = sorted(c.speed for p in brakes for c in brakectl.critical_speeds(p, (1.0, 1e3)))
>>> len(ref) >= 3
True
"""

from __future__ import annotations

import math

import numpy as np

from brakectl.models.brake import brake_family
from brakectl.models.family import MATRICES, SpeedFamily
from brakectl.models.params import BrakeParams, Params

MAX_DRAWS = 2000
"""Parameter draws per brake before giving up (about one in two draws is accepted with the
default band and speed range)."""

BAND_MARGIN = 1.05
"""Every pole of an accepted brake stays inside the band shrunk by this factor at each end."""

COUPLINGS_PER_DOF = 2
"""Extra DOFs each brake DOF is coupled to when ``coupling > 0``."""

BANDWIDTH = 3
"""Bandwidth of the sparse mixing ``T`` (unit upper triangular, so ``det T = 1``)."""

_GRID = 61  # log-spaced speeds at which a drawn brake is checked


def _log_uniform(rng, lo, hi, size=None):
    return np.exp(rng.uniform(math.log(lo), math.log(hi), size))


def _draw_brake(rng, f_lo: float, f_hi: float) -> Params:
    """Random brake parameters with the tilt stiffness set for a tilt frequency in the band."""
    def lu(a, b):
        return float(_log_uniform(rng, a, b))

    I1 = lu(0.02, 0.5)
    values = {"r": float(rng.uniform(0.08, 0.2)), "h": float(rng.uniform(0.01, 0.04)),
              "I_D1": I1, "I_D2": I1 * float(rng.uniform(0.97, 1.03)),
              "I_D3": 2 * I1 * float(rng.uniform(0.9, 1.1)), "d_t": lu(1e-2, 1.0),
              "k": lu(1e5, 1e6), "d": lu(0.5, 20.0), "N0": lu(500.0, 1e4),
              "mu": float(rng.uniform(0.2, 0.6)), "alpha": float(rng.uniform(0.2, 1.2))}
    values["k_t"] = (2 * math.pi * lu(f_lo, f_hi)) ** 2 * I1
    return Params(brake=BrakeParams(**values))


def _accepted(fam: SpeedFamily, speeds: np.ndarray, f_lo: float, f_hi: float) -> bool:
    """``sym(K0)`` positive definite, every pole in ``[f_lo, f_hi]`` Hz at every speed of the
    grid, stable at its first speed and unstable somewhere on it (so at least one crossing
    lies between two of its speeds, inside the range)."""
    if np.linalg.eigvalsh(0.5 * (fam.K0 + fam.K0.T))[0] <= 0:
        return False
    p = fam.poles(speeds)
    f = np.abs(p.imag) / (2 * math.pi)
    if not (np.all(f >= f_lo) and np.all(f <= f_hi)):
        return False
    unstable = np.sum(p.real > 0, axis=1)
    return unstable[0] == 0 and np.any(unstable > 0)


def _brakes(rng, n_brakes: int, speed_range, band) -> list[Params]:
    lo, hi = speed_range
    f_lo, f_hi = band[0] * BAND_MARGIN, band[1] / BAND_MARGIN
    # the range ends themselves are left out, so each crossing lies strictly inside
    speeds = np.geomspace(lo * 1.1, hi / 1.1, _GRID)
    out = []
    for _ in range(n_brakes):
        for _ in range(MAX_DRAWS):
            p = _draw_brake(rng, f_lo, f_hi)
            if _accepted(brake_family(p), speeds, f_lo, f_hi):
                out.append(p)
                break
        else:
            raise ValueError(f"no random brake with its poles in {band[0]:g}..{band[1]:g} Hz and "
                             f"a crossing in {lo:g}..{hi:g} rad/s found in {MAX_DRAWS} draws; "
                             "widen the band or the speed range")
    return out


def _check_inputs(n_brakes, n_extra, coupling, speed_range, band, extra_hz, damping_ratio,
                  gyroscopic):
    if not (isinstance(n_brakes, int | np.integer) and n_brakes >= 1):
        raise ValueError(f"n_brakes must be a positive integer, got {n_brakes!r}")
    if not (isinstance(n_extra, int | np.integer) and n_extra >= 0):
        raise ValueError(f"n_extra must be a non-negative integer, got {n_extra!r}")
    for name, (a, b), low in (("speed_range", speed_range, 0.0), ("frequency_band", band, 0.0),
                              ("extra_hz", extra_hz, 0.0), ("damping_ratio", damping_ratio,
                                                            0.0)):
        if not (math.isfinite(a) and math.isfinite(b) and low < a <= b):
            raise ValueError(f"{name} must be two finite numbers 0 < lo <= hi, got {a!r}, {b!r}")
    if not (math.isfinite(gyroscopic) and gyroscopic >= 0.0):
        raise ValueError(f"gyroscopic must be a finite number >= 0, got {gyroscopic!r}")
    if not (math.isfinite(coupling) and 0.0 <= coupling <= 0.2):
        raise ValueError(f"coupling must be in 0..0.2 (a weak coupling), got {coupling!r}")
    if coupling > 0 and n_extra == 0:
        raise ValueError("coupling > 0 needs extra DOFs to couple the brakes to (n_extra >= 1)")
    if damping_ratio[1] >= 1.0:
        raise ValueError(f"damping_ratio must stay below 1 (oscillating extra modes), "
                         f"got {damping_ratio[1]!r}")


def hidden_brakes(n_brakes: int, n_extra: int, *, seed: int, sparse: bool = False,
                  coupling: float = 0.0, speed_range=(1.0, 1e3),
                  frequency_band=(500.0, 8000.0), extra_hz=None,
                  damping_ratio=(0.01, 0.2), gyroscopic: float = 0.0,
                  friction_factor: bool = False) -> tuple[SpeedFamily, tuple[Params, ...]]:
    """A large family made of 2-DOF brakes and stable extra modes, hidden by a congruence.

    Parameters
    ----------
    n_brakes : int
        Number of 2-DOF brakes (each with at least one crossing in ``speed_range``).
    n_extra : int
        Number of extra single-DOF modes; the family has ``2 n_brakes + n_extra`` DOFs.
    seed : int
        Seed of every random choice (parameters, extra modes, order, mixing): the same
        seed gives the same family.
    sparse : bool
        ``False``: ``T = I + 0.3 G / sqrt(n)`` with ``G`` standard normal (``|T - I|_2`` is about
        0.6, the largest singular value of ``G / sqrt(n)`` being about 2, so ``cond T`` is
        about 4 at most), every matrix
        dense. ``True``: the DOFs in a random order, then ``T`` unit upper triangular with
        :data:`BANDWIDTH` random bands (``det T = 1``), every matrix ``scipy.sparse`` CSR with
        about ``(2 BANDWIDTH + 1) / n`` of its entries non-zero (0.37 % at 2000 DOFs), as the
        matrices of a reduced finite-element model are.
    coupling : float
        ``0`` (default): blocks uncoupled, the crossings exactly the brakes'. ``0 < coupling
        <= 0.2``: each brake DOF ``i`` is coupled to :data:`COUPLINGS_PER_DOF` random extra
        DOFs ``j`` by a symmetric stiffness ``coupling * u * sqrt(K0_ii K0_jj)`` (``u``
        uniform in -1..1) before mixing; the crossings move (by about ``coupling^2``
        relative in stiffness) and are no longer the brakes'. The reference is then a
        certified scan of the whole family (``method="scan"``).
    speed_range : (float, float)
        Speed range (rad/s) in which every brake has a crossing.
    frequency_band : (float, float)
        Band (Hz) in which every pole of every brake lies at every speed of the range (checked
        on 61 log-spaced speeds, with a 5 % margin at each end).
    extra_hz : (float, float), optional
        Undamped frequencies of the extra modes (Hz), log-uniform; default 2x..20x the band's
        upper end.
    damping_ratio : (float, float)
        Damping ratios of the extra modes, uniform (``0 < lo <= hi < 1``).
    gyroscopic : float
        ``0`` (default): the extra modes do not depend on the speed. ``> 0``: the extra DOFs
        in pairs ``(a, b)`` (in the order drawn) are coupled by a speed-proportional
        gyroscopic term ``G_ab = -G_ba = 2 gyroscopic sqrt(m_a m_b)`` (the Coriolis coupling
        of a disc's doublet modes, ``gyroscopic`` playing the number of nodal diameters), so
        the extra poles move and split with the speed, as a rotating disc's do.
    friction_factor : bool
        ``False`` (default): a family without named factors. ``True``: every brake's
        friction-dependent part (:func:`friction_terms`: its matrices minus those at
        ``mu = 0``, linear and quadratic in ``mu``) is a term of the named factor
        ``"friction"``, value 1 the drawn friction coefficients, so that ``friction = f``
        is the family with each brake's ``mu`` times ``f`` (the extra modes do not depend on
        it). Then ``brakectl.critical_values(family, "friction", (lo, hi), speed=S)`` is
        known exactly: the union over the brakes of ``critical_values(p, "mu", (lo mu, hi
        mu), speed=S)`` divided by each brake's ``mu``. The matrices at ``friction = 1``
        equal those without the option to rounding (the parts are mixed separately).

    Returns
    -------
    family : SpeedFamily
        The mixed family, DOFs ``q1 .. qn``.
    brakes : tuple of Params
        The hidden brakes; the family's crossings (``coupling = 0``) are the union of
        theirs, its unstable poles at any speed the sum of theirs.

    Notes
    -----
    Why the extra modes never cross: an extra DOF is a speed-independent oscillator
    ``m q'' + 2 zeta m w q' + m w^2 q = 0`` whose poles ``-zeta w +- i w sqrt(1 - zeta^2)``
    have ``Re = -zeta w < 0`` at every speed. With ``gyroscopic > 0`` the extra block is
    ``M q'' + (C + speed G) q' + K q = 0`` with ``M, C, K`` diagonal positive and ``G`` skew:
    its energy ``E = (q'^T M q' + q^T K q) / 2`` has ``dE/dt = -q'^T C q' <= 0`` (``G``
    does no work) and ``C`` is definite, so every extra pole has ``Re < 0`` at every speed
    (Thomson-Tait-Chetaev; e.g. Kirillov, *Nonconservative Stability Problems of Modern
    Physics*, 2013, ch. 1). With ``coupling = 0`` the unmixed family is
    block diagonal, so its poles are the brakes' and these. With ``coupling > 0`` that
    argument no longer holds; the coupling is symmetric and weak, and ``sym(K0)`` of the
    unmixed family is checked to be positive definite (else a ``ValueError``).

    A brake is accepted when ``sym(K0)`` is positive definite, all its poles lie in the band
    on the speed grid, it is stable at the grid's first speed (1.1 times the range's lower
    end) and unstable at some grid speed (at most the upper end / 1.1): the unstable count
    changes between two grid speeds, so a crossing lies strictly inside the range.

    Examples
    --------
    >>> import brakectl
    >>> fam, brakes = brakectl.hidden_brakes(2, 200, seed=3, sparse=True)
    >>> fam.is_sparse, fam.n, fam.K0.nnz / fam.n**2 < 0.05
    (True, 204, True)
    >>> fam, _ = brakectl.hidden_brakes(2, 20, seed=3, friction_factor=True)
    >>> fam.parameters["friction"], sorted({t.factors for t in fam.terms})
    (1.0, [('friction',), ('friction', 'friction')])
    """
    import scipy.sparse

    speed_range = tuple(float(x) for x in speed_range)
    band = tuple(float(x) for x in frequency_band)
    extra_hz = (2 * band[1], 20 * band[1]) if extra_hz is None else tuple(map(float, extra_hz))
    damping_ratio = tuple(float(x) for x in damping_ratio)
    coupling, gyroscopic = float(coupling), float(gyroscopic)
    _check_inputs(n_brakes, n_extra, coupling, speed_range, band, extra_hz, damping_ratio,
                  gyroscopic)
    rng = np.random.default_rng(seed)
    brakes = _brakes(rng, int(n_brakes), speed_range, band)
    if friction_factor:  # the mu-free part here, the friction terms mixed alongside
        fams = [brake_family(p.with_value("mu", 0.0)) for p in brakes]
        parts = [friction_terms(p) for p in brakes]
    else:
        fams = [brake_family(p) for p in brakes]
    w = 2 * math.pi * _log_uniform(rng, *extra_hz, n_extra)
    zeta = rng.uniform(*damping_ratio, n_extra)
    # modal stiffnesses in the brakes' range (a small modal mass makes a mode high): mixed
    # entries of one size, so the congruence's rounding stays at rounding level for the brakes
    kb = np.concatenate([np.diag(brake_family(p).K0) for p in brakes])
    m = _log_uniform(rng, kb.min(), kb.max(), n_extra) / w**2
    nb = 2 * len(brakes)
    n = nb + n_extra
    extra = {"M": m, "C0": 2 * zeta * m * w, "K0": m * w**2}
    def diagonal(brake_blocks, extra_diagonals):
        return {key: scipy.sparse.block_diag(
            list(brake_blocks(key))
            + ([scipy.sparse.diags(extra_diagonals.get(key, np.zeros(n_extra)))]
               if n_extra else []), format="csr") for key in MATRICES}

    blocks = diagonal(lambda key: (getattr(f, key) for f in fams), extra)
    terms = [(power, diagonal(lambda key, i=i: (part[i][key] for part in parts), {}))
             for i, power in enumerate((("friction",), ("friction", "friction")))
             ] if friction_factor else []
    if gyroscopic > 0 and n_extra >= 2:
        a = nb + np.arange(0, n_extra - 1, 2)  # extra DOFs in pairs (a, a + 1)
        g = 2 * gyroscopic * np.sqrt(m[a - nb] * m[a - nb + 1])
        X = scipy.sparse.coo_matrix((g, (a, a + 1)), shape=(n, n)).tocsr()
        blocks["G"] = (blocks["G"] + X - X.T).tocsr()
    if coupling > 0:
        # brake DOFs 0..nb-1, extra DOFs nb..n-1; extras taken without repeats while they last
        picks = rng.permutation(np.resize(rng.permutation(n_extra),
                                          COUPLINGS_PER_DOF * nb)).reshape(nb, -1)
        rows = np.repeat(np.arange(nb), COUPLINGS_PER_DOF)
        cols = nb + picks.ravel()
        kdiag = blocks["K0"].diagonal()
        vals = coupling * rng.uniform(-1, 1, rows.size) * np.sqrt(kdiag[rows] * kdiag[cols])
        X = scipy.sparse.coo_matrix((vals, (rows, cols)), shape=(n, n)).tocsr()
        blocks["K0"] = (blocks["K0"] + X + X.T).tocsr()
        symK = blocks["K0"].toarray()
        try:
            np.linalg.cholesky(0.5 * (symK + symK.T))
        except np.linalg.LinAlgError:
            raise ValueError(f"coupling = {coupling:g} makes sym(K0) indefinite for seed "
                             f"{seed}; use a weaker coupling") from None
    order = rng.permutation(n)  # the brakes' DOFs land anywhere among the extras
    P = scipy.sparse.identity(n, format="csr")[order]
    if sparse:
        E = scipy.sparse.diags([0.3 * rng.standard_normal(n - k) / math.sqrt(BANDWIDTH)
                                for k in range(1, BANDWIDTH + 1)],
                               list(range(1, BANDWIDTH + 1)), shape=(n, n))
        T = (P.T @ (scipy.sparse.identity(n) + E)).tocsr()

        def mix(X):
            return (T.T @ X @ T).tocsr()
    else:
        T = P.T @ (np.eye(n) + 0.3 * rng.standard_normal((n, n)) / math.sqrt(n))

        def mix(X):
            return T.T @ (X @ T)
    mats = {key: mix(blocks[key]) for key in MATRICES}
    mats["M"] = 0.5 * (mats["M"] + mats["M"].T)  # symmetric to rounding: make it exact
    name = f"hidden_brakes({n_brakes}, {n_extra}, seed={seed}{', sparse' if sparse else ''}" + (
        f", coupling={coupling:g}" if coupling else "") + (
        f", gyroscopic={gyroscopic:g}" if gyroscopic else "") + (
        ", friction_factor)" if friction_factor else ")")
    if not friction_factor:
        return SpeedFamily(**mats, name=name), tuple(brakes)
    mixed = [(key, power, mix(X[key])) for power, X in terms for key in MATRICES
             if X[key].count_nonzero()]
    return SpeedFamily.from_terms(mats, terms=mixed, parameters={"friction": 1.0},
                                  name=name), tuple(brakes)


def friction_terms(params: Params) -> tuple[dict, dict]:
    """``(L, Q)``: the brake's matrices are ``B + mu' / mu L + (mu' / mu)^2 Q`` at friction
    coefficient ``mu'`` (``mu`` its own, ``B`` the brake at ``mu = 0``), each a dict by
    :data:`~brakectl.models.family.MATRICES` name.

    From :func:`brakectl.brake_family` at ``mu = 0``, ``mu`` and ``2 mu``: with ``D(x)`` the
    difference to ``mu = 0`` at ``x mu``, ``D(x) = x L + x^2 Q`` (the brake is a polynomial
    of degree 2 in ``mu``: ``mu`` in the friction terms and the contact direction, ``mu^2``
    in ``K_22``), so ``Q = (D(2) - 2 D(1)) / 2`` (entries at rounding level of the matrices
    set to 0) and ``L = D(1) - Q``.
    """
    at = [brake_family(params.with_value("mu", x * params.brake.mu)) for x in (0.0, 1.0, 2.0)]
    L, Q = {}, {}
    for key in MATRICES:
        base, one, two = (np.asarray(getattr(f, key), dtype=float) for f in at)
        d1, d2 = one - base, two - base
        q = 0.5 * (d2 - 2 * d1)
        # an entry linear in mu leaves rounding of the differences in q: exactly 0 there
        q[np.abs(q) <= 1e-10 * (np.abs(base) + np.abs(one) + np.abs(two))] = 0.0
        Q[key], L[key] = q, d1 - q
    return L, Q
