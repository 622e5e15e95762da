"""Hopf points: the first Lyapunov coefficient at every destabilising crossing.

At a certified destabilising crossing of the linearisation (:func:`brakectl.critical_speeds`
on ``model.linear_family()``), ``A = F_x(0, s_c)`` has the pair ``+-i w``. With ``A q = i w q``,
``A^H p = -i w p``, ``|q| = 1``, ``<p, q> = p^H q = 1`` (Euclidean norm of the state ``x = [q;
q']``), and ``B``, ``C`` the second and third derivatives of ``F`` at ``x = 0``, the first
Lyapunov coefficient is Kuznetsov's (Elements of Applied Bifurcation Theory, 3rd ed., eq. 3.20)

    l1 = Re(<p, C(q,q,qb)> - 2 <p, B(q, A^-1 B(q,qb))> + <p, B(qb, (2iw - A)^-1 B(q,q))>) / (2w).

``B`` and ``C`` are evaluated by CasADi forward derivatives of ``F`` (directional, so any
``force`` of the contract works; complex arguments by multilinearity). ``l1 < 0``:
supercritical (small stable cycles on the unstable side), ``l1 > 0``: subcritical (small
unstable cycles on the stable side). Near the Hopf point the normal form
``z' = lambda(s) z + w l1 z |z|^2`` gives cycles ``x = 2 Re(z q e^{i w t})`` with

    |z|^2 = -Re(dlambda/ds) (s - s_c) / (w l1),    dlambda/ds = p^H A'(s_c) q.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

SUPERCRITICAL, SUBCRITICAL, DEGENERATE = "supercritical", "subcritical", "degenerate"


@dataclass(frozen=True)
class Hopf:
    """A Hopf point of a nonlinear model at a destabilising crossing.

    Attributes
    ----------
    speed : float
        Critical speed (rad/s), the certified crossing's.
    frequency_hz : float
        ``w / 2 pi`` at the crossing (Hz).
    lyapunov_coefficient : float
        First Lyapunov coefficient ``l1`` (normalisation of the module documentation; NaN
        for a nonsmooth model, whose kind the model decides).
    kind : {"supercritical", "subcritical", "degenerate"}
    growth_slope : float
        ``Re(dlambda/ds)`` at the crossing (1/s per rad/s).
    eigenvector : ndarray (2n,), complex
        ``q``: ``A q = i w q``, unit norm.
    adjoint : ndarray (2n,), complex
        ``p``: ``A^H p = -i w p``, ``p^H q = 1``.
    """

    speed: float
    frequency_hz: float
    lyapunov_coefficient: float
    kind: str
    growth_slope: float
    eigenvector: np.ndarray = field(repr=False, compare=False)
    adjoint: np.ndarray = field(repr=False, compare=False)

    @property
    def omega(self) -> float:
        """Angular frequency ``w`` (rad/s) at the crossing."""
        return 2 * math.pi * self.frequency_hz

    def squared_amplitude(self, speed) -> np.ndarray:
        """``|z|^2`` of the normal form at ``speed`` (negative: no small cycle there)."""
        return (-self.growth_slope * (np.asarray(speed, dtype=float) - self.speed)
                / (self.omega * self.lyapunov_coefficient))

    def to_dict(self) -> dict:
        """``{"speed", "frequency_hz", "lyapunov_coefficient", "kind"}`` (JSON-ready:
        ``lyapunov_coefficient`` is ``None`` for a nonsmooth model, never NaN)."""
        l1 = self.lyapunov_coefficient
        return {"speed": self.speed, "frequency_hz": self.frequency_hz,
                "lyapunov_coefficient": l1 if math.isfinite(l1) else None, "kind": self.kind}


def _multilinear(fun, args) -> np.ndarray:
    """``fun(u1, ..., uk)`` (real multilinear) at complex arguments, by expanding each
    ``u = a + i b`` (2^k real evaluations)."""
    parts = [(np.real(a), np.imag(a)) for a in args]
    out = 0j
    for choice in itertools.product((0, 1), repeat=len(args)):
        vecs = [parts[i][c] for i, c in enumerate(choice)]
        if any(not np.any(v) for v in vecs):
            continue
        out = out + (1j) ** sum(choice) * np.asarray(fun(*vecs)).ravel()
    return np.asarray(out, dtype=complex) * np.ones(len(args[0]))


def derivative_functions(F):
    """CasADi functions ``(A(s), B(u, w, s), C(u, w, z, s))``: the first three derivatives of
    ``F(x, s)`` at ``x = 0`` (``B``, ``C`` as bilinear and trilinear forms)."""
    import casadi as ca

    N = F.size1_in(0)
    x, s = ca.SX.sym("x", N), ca.SX.sym("s")
    u, w, z = (ca.SX.sym(k, N) for k in "uwz")
    f = F(x, s)
    d1u = ca.jtimes(f, x, u)
    d2 = ca.jtimes(d1u, x, w)
    d3 = ca.jtimes(d2, x, z)
    zero = ca.DM.zeros(N)
    A = ca.Function("A", [s], [ca.substitute(ca.jacobian(f, x), x, zero)])
    B = ca.Function("B", [u, w, s], [ca.substitute(d2, x, zero)])
    C = ca.Function("C", [u, w, z, s], [ca.substitute(d3, x, zero)])
    return A, B, C


def lyapunov_coefficient(F, derivatives, speed: float, omega: float):
    """``(l1, q, p, Re dlambda/ds)`` at a crossing ``(speed, omega)`` of ``F``'s
    linearisation (module documentation); ``derivatives`` from :func:`derivative_functions`.
    ``dlambda/ds`` by a central difference of ``A(s)`` (the AD Jacobian is exact in ``x``;
    the speed enters through Laurent terms, smooth)."""
    Af, Bf, Cf = derivatives
    A = np.asarray(Af(speed), dtype=float)
    lam, V = np.linalg.eig(A)
    k = int(np.argmin(np.abs(lam - 1j * omega)))
    q = V[:, k] / np.linalg.norm(V[:, k])
    lamL, W = np.linalg.eig(A.conj().T)
    p = W[:, int(np.argmin(np.abs(lamL + 1j * omega)))]
    p = p / np.conj(np.vdot(p, q))  # <p, q> = p^H q = 1
    w = float(np.imag(lam[k]))

    def B(a, b):
        return _multilinear(lambda u1, u2: Bf(u1, u2, speed), [a, b])

    def C(a, b, c):
        return _multilinear(lambda u1, u2, u3: Cf(u1, u2, u3, speed), [a, b, c])

    qb = q.conj()
    g = np.vdot(p, C(q, q, qb))
    Bqqb, Bqq = B(q, qb), B(q, q)
    if np.any(Bqqb) or np.any(Bqq):
        N = A.shape[0]
        g = (g - 2 * np.vdot(p, B(q, np.linalg.solve(A, Bqqb)))
             + np.vdot(p, B(qb, np.linalg.solve(2j * w * np.eye(N) - A, Bqq))))
    h = 1e-6 * max(abs(speed), 1e-3)
    dA = (np.asarray(Af(speed + h), dtype=float) - np.asarray(Af(speed - h), dtype=float)) / (2 * h)
    slope = float(np.real(np.vdot(p, dA @ q)))
    return float(np.real(g)) / (2 * w), q, p, slope


def kind_of(l1: float) -> str:
    if not math.isfinite(l1):
        return DEGENERATE
    return SUPERCRITICAL if l1 < 0 else SUBCRITICAL if l1 > 0 else DEGENERATE


def checked_model(model, what: str):
    """``model`` if it is a nonlinear model (a :class:`~brakectl.Params`: the paper's brake
    with pad lift-off, :class:`~brakectl.models.contact.LiftOffBrake`), else a one-line
    ``ValueError`` naming ``what``."""
    from brakectl.models.contact import LiftOffBrake
    from brakectl.models.contract import NonlinearModel
    from brakectl.models.family import SpeedFamily
    from brakectl.models.params import Params

    if isinstance(model, Params):
        return LiftOffBrake(model)
    if isinstance(model, SpeedFamily):
        raise ValueError(f"{what}: a linear model has no limit cycles; give a model file "
                         "with a [nonlinear] table (docs/nonlinear.md)")
    if not isinstance(model, NonlinearModel):
        raise ValueError(f"{what}: cannot analyse a {type(model).__name__}; give a nonlinear "
                         "model (a model file with a [nonlinear] table)")
    return model


def hopf_points(model, speed_range, *, rhs=None) -> tuple[Hopf, ...]:
    """Every Hopf point of ``model`` (a :class:`~brakectl.models.contract.NonlinearModel`) in
    ``speed_range``: the certified destabilising crossings of a pair of poles, with ``l1``.

    ``rhs``: the model's :func:`~brakectl.models.nonlinear_rhs.first_order_rhs` if already
    built (:func:`brakectl.limit_cycles` builds it once for both steps).

    Examples
    --------
    >>> import numpy as np, brakectl
    >>> from brakectl.models.cubic import CubicSpring, NonlinearFamily
    >>> from brakectl.nonlinear.lyapunov import hopf_points
    >>> lin = brakectl.SpeedFamily.from_terms({"M": np.eye(2), "C0": 0.02 * np.eye(2),
    ...     "C1": 0.2 * np.eye(2), "K0": np.array([[1.0, 0.1], [-0.1, 1.1]])})
    >>> h = hopf_points(NonlinearFamily(lin, (CubicSpring(1, None, 1.0),)), (1.0, 100.0))
    >>> h[0].kind
    'supercritical'
    """
    from brakectl.models.nonlinear_rhs import first_order_rhs
    from brakectl.stability.critical_speed import critical_speeds
    from brakectl.stability.crossing_record import DESTABILISING

    model = checked_model(model, "hopf_points")
    cs = critical_speeds(model.linear_family(), speed_range)
    F = first_order_rhs(model) if rhs is None else rhs
    derivatives = derivative_functions(F)
    out = []
    for c in cs.crossings:
        if c.direction != DESTABILISING or not c.frequency_hz > 0:
            continue
        omega = 2 * math.pi * c.frequency_hz
        if getattr(model, "smooth", True):
            l1, q, p, slope = lyapunov_coefficient(F, derivatives, c.value, omega)
            kind = kind_of(l1)
        else:
            _, q, p, slope = lyapunov_coefficient(F, derivatives, c.value, omega)
            l1, kind = math.nan, model.hopf_kind(c)
        out.append(Hopf(float(c.value), float(c.frequency_hz), l1, kind, slope, q, p))
    return tuple(out)
