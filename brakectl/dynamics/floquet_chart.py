"""Stability charts of the coupled model: Floquet exponents over speed and a second parameter.

The drivetrain's monodromy at a speed is ``expm(A_min t2) expm(A_max t1)`` with the two
constant segment matrices (independent of the speed) and the durations
``t1 = (epsilon - 1) T``, ``t2 = (2 - epsilon) T`` of the mesh period ``T``; a chart builds
the segment exponentials of every speed at once from one eigen-decomposition per segment
matrix (``expm(A t) = V exp(Lambda t) V^-1``, ``A`` balanced; a broadcast product over the
stack of speeds), multiplies the stacks and takes the eigenvalues of all monodromies in one
batched LAPACK call. The free rotation is
removed exactly by deflation with its known right and left null vectors ``v``, ``w``
(``Phi - v w^T / (w^T v)`` has the other multipliers and 0 in place of the neutral 1).

Instability tongues (speeds where the largest exponent is positive) are labelled by their
parametric-resonance type: the dominant Floquet mode at the tongue's peak is split into
the mean-stiffness drivetrain modes (energy of each component); among the resonances
``2 f_i / j`` (principal) and ``(f_i + f_k) / j`` (combination), ``j <= 3``, of the modes that
take part (:data:`PARTICIPATION`), the one whose mesh frequency is nearest (in ratio) to the
peak's is the label. The mean-stiffness frequencies are only an estimate of the modulated
system's (the fastest mode moves from 5.4 to 7.1 kHz between ``k_min`` and ``k_max``), so
the ratio at the peak is reported too.

Examples
--------
>>> import numpy as np, brakectl
>>> chart = brakectl.floquet_chart(brakectl.preset("paper"), np.linspace(60, 80, 200))
>>> [t.label for t in chart.tongues]
['2 f_1 / 1']
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from brakectl.dynamics.coupled_floquet import drivetrain_matrix, rigid_body_vectors
from brakectl.models.coupled import DRIVETRAIN, coupled_matrices
from brakectl.models.family import check_speed
from brakectl.models.params import Params
from brakectl.results import column, write_csv

SECOND = ("k_ratio", "epsilon", "c_m")
"""Second parameters with a meaning here; ``k_ratio`` is ``k_max / k_min`` at constant mean
stiffness ``k_mean``. Any other numeric field of ``Params`` is varied as it is."""

PARTICIPATION = 0.01
"""A mean-stiffness mode takes part in a tongue when its share of the dominant Floquet
mode's energy is at least this fraction of the largest share."""

MAX_ORDER = 3
"""Highest order ``j`` of the resonances a tongue is matched to."""


def vary(params: Params, name: str, value: float) -> Params:
    """``params`` with ``name`` set to ``value``; ``k_ratio`` keeps ``k_mean`` constant."""
    if name != "k_ratio":
        return params.with_value(name, value)
    if not (math.isfinite(value) and value >= 1):
        raise ValueError(f"k_ratio = k_max / k_min must be >= 1, got {value!r}")
    g = params.gear
    k_mean = (g.epsilon - 1) * g.k_max + (2 - g.epsilon) * g.k_min
    k_min = k_mean / ((g.epsilon - 1) * value + (2 - g.epsilon))
    return params.with_value("k_min", k_min).with_value("k_max", value * k_min)


def _periods(params: Params, speeds: np.ndarray) -> np.ndarray:
    g = params.gear
    return 2 * math.pi / (g.Z_p * speeds * g.R_r / g.R_p)


def drivetrain_monodromies(params: Params, speeds) -> tuple[np.ndarray, np.ndarray]:
    """Deflated drivetrain monodromies ``(len(speeds), 12, 12)`` and the mesh periods."""
    speeds = np.asarray(check_speed(np.asarray(speeds, dtype=float)), dtype=float)
    cm = coupled_matrices(params)
    g = params.gear
    T = _periods(params, speeds)
    A1, A2 = drivetrain_matrix(cm, g.k_max), drivetrain_matrix(cm, g.k_min)
    E1 = exponentials(A1, (g.epsilon - 1) * T)
    E2 = exponentials(A2, (2 - g.epsilon) * T)
    v, w = rigid_body_vectors(cm)
    return np.real(E2 @ E1) - np.outer(v, w) / (w @ v), T


def exponentials(A: np.ndarray, times: np.ndarray) -> np.ndarray:
    """``expm(A t)`` for every ``t`` in ``times``: ``V diag(exp(lambda t)) V^-1`` from one
    eigen-decomposition of ``A`` (balanced first, so that ``V`` is well conditioned), one
    broadcast product for the whole stack (complex; the caller takes the real part)."""
    from scipy.linalg import matrix_balance

    B, (d, _perm) = matrix_balance(A, permute=False, separate=True)
    lam, V = np.linalg.eig(B)
    left = d[:, None] * V
    right = np.linalg.solve(V, np.diag(1.0 / d))
    return (left[None] * np.exp(np.outer(times, lam))[:, None, :]) @ right


def drivetrain_exponents(params: Params, speeds) -> np.ndarray:
    """Growth rates ``log|m| / T`` (1/s) of the 11 non-neutral drivetrain multipliers at
    each speed, largest first: shape ``(len(speeds), 11)``."""
    Phi, T = drivetrain_monodromies(params, speeds)
    m = np.linalg.eigvals(Phi)
    with np.errstate(divide="ignore"):
        g = np.log(np.abs(m)) / T[:, None]
    return -np.sort(-g, axis=1)[:, :-1]  # the deflated rigid body is the (-inf) last


def mode_frequencies(params: Params) -> np.ndarray:
    """Damped frequencies (Hz) of the drivetrain's oscillatory modes at ``k_mean``, ascending."""
    g = params.gear
    k_mean = (g.epsilon - 1) * g.k_max + (2 - g.epsilon) * g.k_min
    lam = np.linalg.eigvals(drivetrain_matrix(coupled_matrices(params), k_mean))
    return np.sort(lam.imag[lam.imag > 0]) / (2 * math.pi)


@dataclass(frozen=True)
class Tongue:
    """One instability tongue of the drivetrain (a parametric resonance).

    Attributes
    ----------
    speed_lo, speed_hi : float
        Unstable speed interval on the chart's grid (rad/s).
    peak_speed, peak_exponent : float
        Speed of the largest exponent in the tongue and that exponent (1/s).
    label : str
        Resonance type: ``"2 f_i / j"`` or ``"(f_i + f_k) / j"`` (drivetrain modes numbered
        from the slowest).
    modes : tuple of int
        The mode number(s) ``i`` (and ``k``).
    order : int
        ``j``.
    ratio : float
        ``(2 f_i or f_i + f_k) / (j f_mesh)`` at the peak: 1 at the exact resonance.
    value : float or None
        The second parameter's value for a two-parameter chart.
    """

    speed_lo: float
    speed_hi: float
    peak_speed: float
    peak_exponent: float
    label: str
    modes: tuple
    order: int
    ratio: float
    value: float | None = None


def _label(params: Params, speed: float) -> tuple[str, tuple, int, float]:
    """Resonance type at ``speed`` from the dominant Floquet mode's modal components."""
    Phi, T = drivetrain_monodromies(params, [speed])
    m, V = np.linalg.eig(Phi[0])
    x = V[:, int(np.argmax(np.abs(m)))]
    g = params.gear
    k_mean = (g.epsilon - 1) * g.k_max + (2 - g.epsilon) * g.k_min
    cm = coupled_matrices(params)
    lam, U = np.linalg.eig(drivetrain_matrix(cm, k_mean))
    # energy of each modal component: |c_i|^2 u_i^H diag(K, M) u_i (independent of how u_i
    # is scaled), so metres, radians and velocities weigh alike
    idx = list(DRIVETRAIN)
    energy = np.concatenate([np.diag(cm.stiffness(k_mean))[idx], np.diag(cm.M)[idx]])
    c = np.abs(np.linalg.solve(U, x)) ** 2 * np.real(np.einsum("ij,i,ij->j", U.conj(), energy, U))
    osc = np.flatnonzero(lam.imag > 0)
    osc = osc[np.argsort(lam.imag[osc])]
    weight = np.array([c[i] + c[np.argmin(np.abs(lam - lam[i].conj()))] for i in osc])
    taking_part = weight >= PARTICIPATION * weight.max()
    f = lam.imag[osc] / (2 * math.pi)
    f_mesh = 1.0 / T[0]
    best = None
    for a in range(f.size):
        for b in range(a, f.size):
            if not (taking_part[a] and taking_part[b]):
                continue
            for j in range(1, MAX_ORDER + 1):
                ratio = (f[a] + f[b]) / (j * f_mesh)
                if best is None or abs(math.log(ratio)) < abs(math.log(best[3])):
                    best = ((a + 1,) if a == b else (a + 1, b + 1), j, f[a] + f[b], ratio)
    modes, j, _total, ratio = best
    name = f"2 f_{modes[0]}" if len(modes) == 1 else f"(f_{modes[0]} + f_{modes[1]})"
    return f"{name} / {j}", modes, j, float(ratio)


def _tongues(params: Params, speeds: np.ndarray, exponent: np.ndarray, value=None) -> list:
    out = []
    unstable = exponent > 0
    edges = np.flatnonzero(np.diff(np.concatenate([[0], unstable.astype(int), [0]])))
    for lo, hi in zip(edges[::2], edges[1::2], strict=True):
        peak = lo + int(np.argmax(exponent[lo:hi]))
        label, modes, j, ratio = _label(params, float(speeds[peak]))
        out.append(Tongue(float(speeds[lo]), float(speeds[hi - 1]), float(speeds[peak]),
                          float(exponent[peak]), label, modes, j, ratio, value))
    return out


@dataclass(frozen=True, eq=False)
class FloquetChart:
    """Largest drivetrain Floquet exponent over speed (and a second parameter).

    Attributes
    ----------
    model : Params
    speeds : ndarray (n,)
        Disc speeds (rad/s).
    max_exponent : ndarray (n,) or (m, n)
        Largest non-neutral drivetrain growth rate (1/s); one row per ``values`` entry.
    name : str or None
        Second parameter (``k_ratio``, ``epsilon``, ``c_m`` or a ``Params`` field).
    values : ndarray (m,) or None
    tongues : tuple of Tongue
        Unstable intervals with their resonance type (every row).
    mode_frequencies_hz : ndarray
        Drivetrain mode frequencies ``f_1 < f_2 < ...`` at ``k_mean`` (nominal parameters).
    """

    model: Params
    speeds: np.ndarray
    max_exponent: np.ndarray
    name: str | None
    values: np.ndarray | None
    tongues: tuple
    mode_frequencies_hz: np.ndarray

    def __repr__(self) -> str:
        shape = "x".join(str(s) for s in self.max_exponent.shape)
        second = f", over {self.name}" if self.name else ""
        return (f"FloquetChart({shape} grid{second}, speeds {self.speeds[0]:g}.."
                f"{self.speeds[-1]:g} rad/s, {len(self.tongues)} tongues)")

    def __len__(self) -> int:
        return len(self.tongues)

    def __getitem__(self, i):
        return self.tongues[i]

    def __iter__(self):
        return iter(self.tongues)

    @property
    def unit(self) -> str | None:
        """SI unit of the second parameter (``"-"`` for ``k_ratio``; ``None`` without one)."""
        if self.name is None:
            return None
        if self.name == "k_ratio":
            return "-"
        from brakectl.models.contract import parameter_unit

        return parameter_unit(self.model, self.name)

    def to_dict(self) -> dict:
        return {"name": self.name, "speeds": self.speeds.tolist(),
                "values": None if self.values is None else self.values.tolist(),
                "max_exponent": self.max_exponent.tolist(),
                "mode_frequencies_hz": self.mode_frequencies_hz.tolist(),
                "tongues": [t.__dict__ for t in self.tongues]}

    def to_csv(self, path) -> None:
        """One row per grid point: ``speed_rad_s`` (and the parameter with its unit, values
        outer), ``max_exponent_1_s``."""
        if self.values is None:
            write_csv(path, ["speed_rad_s", "max_exponent_1_s"],
                      zip(self.speeds, self.max_exponent, strict=True))
            return
        write_csv(path, ["speed_rad_s", column(self.name, self.unit), "max_exponent_1_s"],
                  ([s, v, e] for v, row in zip(self.values, self.max_exponent, strict=True)
                   for s, e in zip(self.speeds, row, strict=True)))

    def plot(self, ax=None):
        """The chart, tongues labelled (:func:`brakectl.plot.floquet.plot_floquet_chart`)."""
        from brakectl.plot.floquet import plot_floquet_chart

        return plot_floquet_chart(self, ax=ax)


def floquet_chart(model: Params, speeds, name: str | None = None, values=None) -> FloquetChart:
    """Largest drivetrain Floquet exponent over ``speeds`` (and ``name`` over ``values``).

    Parameters
    ----------
    model : Params
        The coupled model's parameters.
    speeds : array_like
        Disc speeds (rad/s > 0).
    name : str, optional
        Second parameter: ``"k_ratio"`` (``k_max / k_min`` at constant ``k_mean``),
        ``"epsilon"``, ``"c_m"`` or any numeric ``Params`` field.
    values : array_like, optional
        Its values (required with ``name``).

    Returns
    -------
    FloquetChart

    Examples
    --------
    >>> import numpy as np, brakectl
    >>> ch = brakectl.floquet_chart(brakectl.preset("paper"), np.geomspace(1, 100, 50),
    ...                            "k_ratio", [1.0, 2.0])
    >>> ch.max_exponent.shape
    (2, 50)
    """
    if not isinstance(model, Params):
        raise ValueError("floquet_chart needs the Params of the coupled brake-gear model")
    speeds = np.asarray(check_speed(np.atleast_1d(np.asarray(speeds, dtype=float))),
                        dtype=float)
    freqs = mode_frequencies(model)
    if name is None:
        if values is not None:
            raise ValueError("values given without a parameter name")
        ex = drivetrain_exponents(model, speeds)[:, 0]
        return FloquetChart(model, speeds, ex, None, None, tuple(_tongues(model, speeds, ex)),
                            freqs)
    if values is None:
        raise ValueError(f"give the values of {name!r}")
    values = np.atleast_1d(np.asarray(values, dtype=float))
    rows, tongues = [], []
    for v in values:
        p = vary(model, name, float(v))
        ex = drivetrain_exponents(p, speeds)[:, 0]
        rows.append(ex)
        tongues.extend(_tongues(p, speeds, ex, float(v)))
    return FloquetChart(model, speeds, np.array(rows), name, values, tuple(tongues), freqs)


def tilt_exponent(params: Params, speed: float) -> float:
    """Largest growth rate (1/s) of the tilt block along the periodic orbit at ``speed``."""
    from brakectl.dynamics.coupled_floquet import periodic_orbit, tilt_system

    sys = tilt_system(periodic_orbit(params, speed))
    m = np.linalg.eigvals(sys.monodromy())
    return float(np.log(np.abs(m)).max() / sys.period)


@dataclass(frozen=True, eq=False)
class BrakeShift:
    """The brake's critical speed inside the coupled model against the brake alone.

    Attributes
    ----------
    model : Params
    brake_alone : float
        First destabilising crossing of the 2-DOF brake (rad/s).
    coupled : float
        Speed where the tilt block's largest Floquet exponent crosses 0 (rad/s).
    speeds : ndarray
        Speeds of the comparison curves (rad/s).
    coupled_growth, alone_growth : ndarray
        Tilt block's largest Floquet exponent and the brake's largest ``Re lambda`` (1/s).
    """

    model: Params
    brake_alone: float
    coupled: float
    speeds: np.ndarray
    coupled_growth: np.ndarray
    alone_growth: np.ndarray

    @property
    def shift(self) -> float:
        """``coupled - brake_alone`` (rad/s)."""
        return self.coupled - self.brake_alone

    def __repr__(self) -> str:
        return (f"BrakeShift(brake alone {self.brake_alone:.9g} rad/s, in the coupled model "
                f"{self.coupled:.9g} rad/s, shift {self.shift:.3g} rad/s)")

    def to_dict(self) -> dict:
        return {"brake_alone": self.brake_alone, "coupled": self.coupled, "shift": self.shift,
                "speeds": self.speeds.tolist(), "coupled_growth": self.coupled_growth.tolist(),
                "alone_growth": self.alone_growth.tolist()}

    def plot(self, ax=None):
        """Both growth rates over speed (:func:`brakectl.plot.floquet.plot_brake_shift`)."""
        from brakectl.plot.floquet import plot_brake_shift

        return plot_brake_shift(self, ax=ax)


def brake_shift(model: Params, speed_range=(1.0, 50.0), speeds=None, *,
                xtol: float = 1e-9) -> BrakeShift:
    """Does the mesh modulation move the brake's critical speed, and by how much?

    The brake alone: its first destabilising crossing in ``speed_range``
    (:func:`brakectl.critical_speeds`). In the coupled model: the root of the tilt block's
    largest Floquet exponent (Brent to ``xtol`` rad/s) bracketed within 10 % of it;
    ``speeds`` (default 12 from half to three times the critical speed) for the curves.

    Examples
    --------
    >>> import brakectl
    >>> from brakectl.dynamics.floquet_chart import brake_shift
    >>> res = brake_shift(brakectl.preset("paper"))  # about a minute  # doctest: +SKIP
    >>> round(res.coupled, 6), round(res.brake_alone, 6)  # doctest: +SKIP
    (6.657673, 6.657672)
    """
    from scipy.optimize import brentq

    from brakectl.models.brake import brake_family
    from brakectl.stability.critical_speed import critical_speeds

    crossings = [c for c in critical_speeds(model, speed_range=speed_range).crossings
                 if c.direction == "destabilising"]
    if not crossings:
        raise ValueError(f"the brake alone has no destabilising crossing in {speed_range} rad/s")
    alone = crossings[0].speed
    coupled = brentq(lambda s: tilt_exponent(model, s), 0.9 * alone, 1.1 * alone, xtol=xtol,
                     rtol=4 * np.finfo(float).eps)
    speeds = np.geomspace(0.5 * alone, 3 * alone, 12) if speeds is None else np.asarray(
        speeds, dtype=float)
    growth = np.array([tilt_exponent(model, float(s)) for s in speeds])
    poles = brake_family(model).poles(speeds)
    return BrakeShift(model, float(alone), float(coupled), speeds, growth,
                      poles.real.max(axis=1))
