"""Exact reference for the crossing speeds of the 2-DOF brake, independent of brakectl.

The brake matrices are typed from model spec section 1 with the speed ``W`` as a symbol:
every entry is a Laurent polynomial in ``W`` (class :class:`Laurent`), with 50-digit
mpmath coefficients. The characteristic polynomial ``det(lambda^2 M + lambda C + K)`` has
coefficients ``a4 .. a0`` that are Laurent polynomials in the speed; the Hurwitz determinant
``D3 = a3 a2 a1 - a4 a1^2 - a0 a3^2`` times the power of the speed that clears its negative
powers is an ordinary polynomial. Its real positive roots where ``D3`` changes sign and
``omega^2 = a1 / a3 > 0`` are exactly the speeds at which a pair ``+-i omega`` crosses the
imaginary axis (the brake has a constant ``K``, so ``a0`` never vanishes along the speed).

The direction of each crossing is decided separately, from ``numpy.linalg.eigvals`` of the
state matrix (built here from the same typed matrices) just below and just above the root.

Nothing here imports brakectl.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import mpmath
import numpy as np

DPS = 50
"""Working precision (significant digits)."""

DESTABILISING = "destabilising"
STABILISING = "stabilising"

BRAKE_KEYS = ("r", "h", "I_D1", "I_D2", "I_D3", "k_t", "d_t", "k", "d", "N0", "mu", "alpha")


class Laurent:
    """A Laurent polynomial ``sum c_p W^p`` in the speed ``W`` (``{p: mpf}``)."""

    def __init__(self, coef=None):
        self.coef = {p: c for p, c in (coef or {}).items() if c != 0}

    @staticmethod
    def of(x) -> Laurent:
        return x if isinstance(x, Laurent) else Laurent({0: mpmath.mpf(x)})

    def __add__(self, other):
        other = Laurent.of(other)
        out = dict(self.coef)
        for p, c in other.coef.items():
            out[p] = out.get(p, 0) + c
        return Laurent(out)

    __radd__ = __add__

    def __neg__(self):
        return Laurent({p: -c for p, c in self.coef.items()})

    def __sub__(self, other):
        return self + (-Laurent.of(other))

    def __rsub__(self, other):
        return Laurent.of(other) - self

    def __mul__(self, other):
        other = Laurent.of(other)
        out = {}
        for p, a in self.coef.items():
            for q, b in other.coef.items():
                out[p + q] = out.get(p + q, 0) + a * b
        return Laurent(out)

    __rmul__ = __mul__

    def __truediv__(self, other):
        if isinstance(other, Laurent):  # only a monomial c W^p can divide
            ((p, c),) = other.coef.items()
            return self * Laurent({-p: 1 / c})
        return self * (1 / mpmath.mpf(other))

    def __rtruediv__(self, other):
        return Laurent.of(other) / self

    def __pow__(self, n: int):
        out = Laurent.of(1)
        for _ in range(n):
            out = out * self
        return out

    def __call__(self, s):
        s = mpmath.mpf(s)
        return mpmath.fsum(c * s**p for p, c in self.coef.items())


def spec_matrices(values: dict, model: str, W):
    """``(M, C, K)`` of model spec section 1 as nested lists; ``W`` a number or a Laurent."""
    v = {name: mpmath.mpf(values[name]) for name in BRAKE_KEYS}
    r, h, mu, N0, k, d = v["r"], v["h"], v["mu"], v["N0"], v["k"], v["d"]
    k_t, d_t, I_D1, I_D2, I_D3 = v["k_t"], v["d_t"], v["I_D1"], v["I_D2"], v["I_D3"]
    zero = mpmath.mpf(0)
    M = [[I_D1, zero], [zero, I_D2]]
    if model == "four_contact":
        ca, sa = mpmath.cos(v["alpha"]), mpmath.sin(v["alpha"])
        C = [[mu * h**2 * N0 / (2 * r * W) + d_t + 2 * d * r**2 * (1 + ca), W * I_D3],
             [-W * I_D3 - 2 * d * (mu * r * h + r**2 * sa), d_t]]
        K = [[k_t + 2 * N0 * h + 2 * k * r**2 * (1 + ca), mu * h**2 * N0 / (2 * r)],
             [-2 * mu * r * N0 * (1 + ca) - 2 * k * r * (mu * h + r * sa),
              k_t + 2 * N0 * (h + mu**2 * h + r * mu * sa)]]
    elif model == "two_contact":
        C = [[mu * h**2 * N0 / (2 * r * W) + d_t + 2 * d * r**2, W * I_D3],
             [-W * I_D3 - 2 * d * mu * r * h, d_t]]
        K = [[k_t + 2 * N0 * h + 2 * k * r**2, mu * h**2 * N0 / (2 * r)],
             [-2 * mu * r * N0 - 2 * k * r * mu * h, k_t + 2 * N0 * h * (1 + mu**2)]]
    else:
        raise AssertionError(model)
    return M, C, K


def char_coefficients(M, C, K):
    """``(a4, a3, a2, a1, a0)`` of ``det(l^2 M + l C + K)`` for a general 2x2 ``M, C, K``."""

    def q(i, j):  # entry (i, j) of the matrix polynomial as [c0, c1, c2] in lambda
        return [K[i][j], C[i][j], M[i][j]]

    def pmul(a, b):
        out = [0] * (len(a) + len(b) - 1)
        for i, x in enumerate(a):
            for j, y in enumerate(b):
                out[i + j] = out[i + j] + x * y
        return out

    det = [x - y for x, y in zip(pmul(q(0, 0), q(1, 1)), pmul(q(0, 1), q(1, 0)), strict=True)]
    a0, a1, a2, a3, a4 = det
    return a4, a3, a2, a1, a0


def hurwitz_d3(a):
    a4, a3, a2, a1, a0 = a
    return a3 * a2 * a1 - a4 * a1**2 - a0 * a3**2


def state_matrix(values: dict, model: str, speed: float) -> np.ndarray:
    """``A = [[0, I], [-M^-1 K, -M^-1 C]]`` in floats, from the typed spec matrices."""
    with mpmath.workdps(DPS):
        M, C, K = (np.array([[float(x) for x in row] for row in X])
                   for X in spec_matrices(values, model, mpmath.mpf(speed)))
    Minv = np.linalg.inv(M)
    return np.block([[np.zeros((2, 2)), np.eye(2)], [-Minv @ K, -Minv @ C]])


def unstable_count(values: dict, model: str, speed: float) -> int:
    """Poles with ``Re > 0`` at ``speed`` (numpy eigvals of the typed state matrix)."""
    return int(np.sum(np.linalg.eigvals(state_matrix(values, model, speed)).real > 0))


def _polyroots(asc: list, start=None) -> list:
    """Every root of the polynomial with ascending coefficients ``asc`` (Durand-Kerner)."""
    opts = {"maxsteps": 200, "extraprec": DPS, "error": True}
    try:
        roots, err = mpmath.polyroots(asc, asc=True, roots_init=start, **opts)
    except TypeError:  # mpmath < 1.4 takes the coefficients highest power first
        roots, err = mpmath.polyroots(asc[::-1], **opts)
    assert err < mpmath.mpf(10) ** (-40) * max(1, max(abs(z) for z in roots)), err
    return roots


def rhp_count(values: dict, model: str, speed) -> int:
    """Roots of the characteristic quartic with ``Re > 0`` at ``speed`` (50 digits)."""
    with mpmath.workdps(DPS):
        a = char_coefficients(*spec_matrices(values, model, mpmath.mpf(speed)))
        start = [mpmath.mpc(z) for z in np.roots([float(c) for c in a])]
        return sum(1 for z in _polyroots(list(a[::-1]), start) if mpmath.re(z) > 0)


@dataclass(frozen=True)
class RefCrossing:
    speed: float
    omega: float  # rad/s
    direction: str
    speed_mp: mpmath.mpf
    eigvals_confirmed: bool  # numpy eigvals of A resolved the sign change and agree

    @property
    def frequency_hz(self) -> float:
        return self.omega / (2 * np.pi)


def _direction(values, model, s, omega, gap) -> tuple[str, bool]:
    """Direction of the crossing at ``s`` (mpf) of the pair ``+-i omega``.

    Decided by the number of right-half-plane roots of the quartic just below and just
    above ``s`` (50 digits); cross-checked by ``numpy.linalg.eigvals`` of the state matrix,
    when double precision resolves the real part of the eigenvalue nearest ``i omega``.
    """
    with mpmath.workdps(DPS):
        delta = min(s * mpmath.mpf("1e-7"), gap * mpmath.mpf("0.4"))
        below, above = rhp_count(values, model, s - delta), rhp_count(values, model, s + delta)
        assert abs(above - below) == 2, (float(s), below, above)
        direction = DESTABILISING if above > below else STABILISING

    def re_near(x):  # real part of the eigenvalue of A(x) nearest i omega, numpy
        w = np.linalg.eigvals(state_matrix(values, model, x))
        return w[np.argmin(np.abs(w - 1j * omega))].real

    # confirmed when the real parts at s -+ d have opposite signs and grow ten-fold at
    # s -+ 10 d (linear in the offset, so above the rounding noise of eigvals)
    confirmed = False
    for rel in (1e-6, 1e-5, 1e-4):
        d = min(rel * float(s), 0.04 * float(gap))
        near = np.array([re_near(float(s) - d), re_near(float(s) + d)])
        far = np.array([re_near(float(s) - 10 * d), re_near(float(s) + 10 * d)])
        if near[0] * near[1] < 0 and np.all((far / near > 5) & (far / near < 20)):
            confirmed = True
            assert (near[1] > 0) == (direction == DESTABILISING), (float(s), near, direction)
            break
    return direction, confirmed


@functools.cache
def _crossings(items: tuple, model: str):
    values = dict(items)
    with mpmath.workdps(DPS):
        W = Laurent({1: mpmath.mpf(1)})
        a = char_coefficients(*spec_matrices(values, model, W))
        D3 = hurwitz_d3(a)
        low = min(D3.coef)
        powers = sorted(D3.coef)
        poly = [D3.coef.get(p, mpmath.mpf(0)) for p in range(low, powers[-1] + 1)]  # ascending
        sigma = mpmath.mpf(10)  # roots in 1e-2..1e4 -> t = s / 10 in 1e-3..1e3
        scaled = [c * sigma**i for i, c in enumerate(poly)]
        big = max(abs(c) for c in scaled)
        scaled = [c / big for c in scaled]
        # started from double-precision roots: Durand-Kerner converges to every root
        # from any distinct start; a good start only saves iterations
        start = [mpmath.mpc(z) for z in np.roots([float(c) for c in scaled[::-1]])]
        roots = _polyroots(scaled, start)
        real = sorted(mpmath.re(z) * sigma for z in roots
                      if abs(mpmath.im(z)) <= mpmath.mpf(10) ** (-30) * abs(z)
                      and mpmath.re(z) > 0)

        def P(s):
            return mpmath.fsum(c * s**i for i, c in enumerate(poly))

        out = []
        for i, root in enumerate(real):
            lo = (real[i - 1] + root) / 2 if i else root / 2
            hi = (real[i + 1] + root) / 2 if i + 1 < len(real) else 2 * root
            if mpmath.sign(P(lo)) * mpmath.sign(P(hi)) >= 0:
                continue  # even multiplicity: touches zero, no crossing
            a1, a3 = a[3](root), a[1](root)
            if not a1 / a3 > 0:
                continue  # D3 = 0 from a real pair +-sigma, not a pair on the axis
            out.append((root, mpmath.sqrt(a1 / a3), min(root - lo, hi - root)))
    found = []
    for s, w, gap in out:
        direction, confirmed = _direction(values, model, s, float(w), gap)
        found.append(RefCrossing(float(s), float(w), direction, s, confirmed))
    return found


def reference_crossings(values: dict, model: str = "four_contact",
                        lo: float = 0.0, hi: float = float("inf")) -> list[RefCrossing]:
    """Every crossing speed of the brake in ``[lo, hi]`` (rad/s), increasing."""
    items = tuple(sorted((k, float(values[k])) for k in BRAKE_KEYS))
    return [c for c in _crossings(items, model) if lo <= c.speed_mp <= hi]


def reference_critical_speed(values, model="four_contact", lo=0.01, hi=1e4) -> float | None:
    """Lowest speed of instability in ``[lo, hi]`` (``lo`` if already unstable there)."""
    if unstable_count(values, model, lo) > 0:
        return lo
    first = [c.speed for c in reference_crossings(values, model, lo, hi)
             if c.direction == DESTABILISING]
    return first[0] if first else None


@functools.cache
def _fold(items: tuple, model: str, name: str, a: float, b: float, lo: float, hi: float):
    base = dict(items)

    def count(x):
        return len(reference_crossings(dict(base, **{name: x}), model, lo, hi))

    n_a, n_b = count(a), count(b)
    assert n_a != n_b, (name, a, b, n_a, n_b)
    while b - a > 4e-16 * abs(b):
        m = 0.5 * (a + b)
        if count(m) == n_a:
            a = m
        else:
            b = m
    return a, b


def fold_value(values: dict, model: str, name: str, a: float, b: float,
               lo: float = 0.01, hi: float = 1e4) -> tuple[float, float]:
    """Where the number of crossings in ``[lo, hi]`` changes between ``name = a`` and ``b``.

    Bisection on the reference count, to float resolution: ``(a', b')`` adjacent values
    with the count at ``a`` and at ``b`` respectively.
    """
    items = tuple(sorted((k, float(values[k])) for k in BRAKE_KEYS))
    return _fold(items, model, name, float(a), float(b), float(lo), float(hi))


def brakes_reference(brakes, lo: float, hi: float):
    """The exact crossings of the 2-DOF brakes hidden in a family
    (:func:`brakectl.hidden_brakes`' second value), sorted by speed, and the sum of their
    unstable counts at ``lo`` and ``hi``: the union of each brake's own reference."""
    import dataclasses

    blocks = [(dataclasses.asdict(p.brake), p.model) for p in brakes]
    ref = sorted((c for v, m in blocks for c in reference_crossings(v, m, lo, hi)),
                 key=lambda c: c.speed)
    ends = tuple(sum(unstable_count(v, m, s) for v, m in blocks) for s in (lo, hi))
    return ref, ends


def assert_crossings(found, ref, rtol: float = 1e-9) -> None:
    """``found`` (brakectl's crossings) are ``ref`` (reference crossings) in speed and
    frequency to ``rtol``, with the same directions."""
    assert len(found) == len(ref), [c.speed for c in found]
    for c, r in zip(found, ref, strict=True):
        assert abs(c.speed - r.speed) <= rtol * r.speed, (c.speed, r.speed)
        assert abs(2 * np.pi * c.frequency_hz - r.omega) <= rtol * r.omega
        assert c.direction == r.direction
