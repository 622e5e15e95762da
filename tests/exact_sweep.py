"""Exact crossings of the paper brake in any polynomial parameter at a fixed speed.

Independent of brakectl (nothing here imports it). Exact rational arithmetic
(``fractions.Fraction``):

1. The 2-DOF brake matrices ``M, C(Omega), K`` are written below from ``docs/model.md``
   section 2 (eq. 28 as implemented), not from ``brakectl.models.brake``, with every input the
   exact rational value of its double (Table 1 of the paper; ``1 + cos alpha`` and
   ``sin alpha`` as the doubles ``1.0 + math.cos(alpha)``, ``math.sin(alpha)``), so the
   polynomials below are exact for the model brakectl is given.
2. The characteristic polynomial ``det(l^2 M + l C + K) = a4 l^4 + ... + a0`` is expanded
   exactly at a rational parameter value; the Hurwitz determinant of the quartic is
   ``D3 = a1 a2 a3 - a0 a3^2 - a1^2 a4`` (a pair ``+-i omega`` is a root iff ``D3 = 0``, with
   ``omega^2 = a1 / a3 > 0``; a real root through 0 iff ``a0 = 0``).
3. ``D3`` is a polynomial in the swept parameter: in ``mu``, ``C`` is affine and ``K``
   quadratic, so ``a3, a2, a1, a0`` have degrees 1, 2, 3, 2 and ``D3`` degree <= 6; in the
   contact stiffness ``k`` ``K`` is affine and ``D3`` has degree <= 2; in the contact damping
   ``d`` ``C`` is affine, ``a3, a2, a1`` have degree 1, ``a0`` none, ``D3`` degree <= 3. It is
   recovered exactly by Lagrange interpolation through ``degree + 2`` rational points (the
   extra point checks the degree: the top coefficient must vanish) and checked at one more
   point. The phase angle ``alpha`` enters through ``cos`` and ``sin``: it is swept as
   ``t = tan(alpha / 2)``, with ``1 + cos alpha = 2 / (1 + t^2)``, ``sin alpha = 2 t / (1 +
   t^2)``, and ``(1 + t^2)^4 D3`` is a polynomial of degree <= 8 in ``t``.
4. Its real roots in the range are isolated by a Sturm sequence and bisected in Fractions
   to a width of 1e-15 relative; a root is a crossing when ``a1 / a3 > 0`` there. The number
   of unstable poles at a rational value is the exact Routh count (sign changes of the first
   column of the Routh array), which gives the unstable poles at the range's ends and each
   crossing's direction (the count just below and just above it).
"""

from __future__ import annotations

import math
from fractions import Fraction as F
from itertools import pairwise

# Table 1 of the paper, corrected units (docs/model.md section 5), written here.
TABLE1 = {"r": 0.13, "h": 0.02, "I_D1": 0.16, "I_D2": 0.16, "I_D3": 0.32, "k_t": 1.88e7,
          "d_t": 0.1, "k": 6e6, "d": 5.0, "N0": 3000.0, "mu": 0.3, "alpha": math.pi / 6}


def exact_quartic(values: dict, speed: F) -> tuple[F, F, F, F, F]:
    """``(a0, a1, a2, a3, a4)`` of the four-contact brake of docs/model.md section 2, exact."""
    v = {name: F(x) for name, x in values.items() if name not in ("alpha", "t")}
    if "t" in values:  # alpha given as t = tan(alpha / 2): cos, sin rational in t
        t = F(values["t"])
        c, s = 2 / (1 + t * t), 2 * t / (1 + t * t)
    else:
        c = F(1.0 + math.cos(values["alpha"]))
        s = F(math.sin(values["alpha"]))
    r, h, mu, N0, k, d = v["r"], v["h"], v["mu"], v["N0"], v["k"], v["d"]
    W = speed
    M = ((v["I_D1"], F(0)), (F(0), v["I_D2"]))
    C = ((mu * h * h * N0 / (2 * r * W) + v["d_t"] + 2 * d * r * r * c, W * v["I_D3"]),
         (-W * v["I_D3"] - 2 * d * (mu * r * h + r * r * s), v["d_t"]))
    K = ((v["k_t"] + 2 * N0 * h + 2 * k * r * r * c, mu * h * h * N0 / (2 * r)),
         (-2 * mu * r * N0 * c - 2 * k * r * (mu * h + r * s),
          v["k_t"] + 2 * N0 * (h + mu * mu * h + r * mu * s)))

    def entry(i, j):  # coefficients of l^0, l^1, l^2
        return (K[i][j], C[i][j], M[i][j])

    def mul(p, q):
        out = [F(0)] * (len(p) + len(q) - 1)
        for i, x in enumerate(p):
            for j, y in enumerate(q):
                out[i + j] += x * y
        return out

    d1, d2 = mul(entry(0, 0), entry(1, 1)), mul(entry(0, 1), entry(1, 0))
    return tuple(x - y for x, y in zip(d1, d2, strict=True))


def hurwitz_d3(a) -> F:
    a0, a1, a2, a3, a4 = a
    return a1 * a2 * a3 - a0 * a3 * a3 - a1 * a1 * a4


def routh_unstable(a) -> int:
    """Roots with positive real part of ``a4 l^4 + ... + a0`` (exact Routh count)."""
    a0, a1, a2, a3, a4 = a
    b1 = (a3 * a2 - a4 * a1) / a3
    c1 = (b1 * a1 - a3 * a0) / b1
    column = [a4, a3, b1, c1, a0]
    assert all(x != 0 for x in column)  # a regular Routh array at the points used
    return sum((x > 0) != (y > 0) for x, y in pairwise(column))


# -- exact polynomials in Fractions (coefficients lowest power first) -----------------------


def lagrange(xs, ys) -> list[F]:
    out = [F(0)] * len(xs)
    for i, (xi, yi) in enumerate(zip(xs, ys, strict=True)):
        basis, denom = [F(1)], F(1)
        for j, xj in enumerate(xs):
            if j != i:
                basis = [F(0)] + basis  # times x
                for m in range(len(basis) - 1):
                    basis[m] -= xj * basis[m + 1]
                denom *= xi - xj
        for m, b in enumerate(basis):
            out[m] += yi * b / denom
    return out


def trim(p) -> list[F]:
    p = list(p)
    while len(p) > 1 and p[-1] == 0:
        p.pop()
    return p


def peval(p, x: F) -> F:
    out = F(0)
    for coeff in reversed(p):
        out = out * x + coeff
    return out


def prem(p, q) -> list[F]:
    p = list(p)
    while len(p) >= len(q) and any(p):
        f = p[-1] / q[-1]
        shift = len(p) - len(q)
        for i, qc in enumerate(q):
            p[shift + i] -= f * qc
        p = trim(p[:-1]) if len(p) > 1 else p
    return trim(p)


def sturm(p) -> list[list[F]]:
    """The Sturm sequence ``p, p', -rem(p, p'), ...`` (a constant ``p``: just ``p``)."""
    seq = [trim(p)]
    deriv = trim([i * c for i, c in enumerate(seq[0])][1:] or [F(0)])
    if deriv == [0]:
        return seq
    seq.append(deriv)
    while len(seq[-1]) > 1:
        r = prem(seq[-2], seq[-1])
        if r == [0]:
            break
        seq.append([-c for c in r])
    return seq


def sign_changes(seq, x: F) -> int:
    signs = [v > 0 for v in (peval(p, x) for p in seq) if v != 0]
    return sum(a != b for a, b in pairwise(signs))


def real_roots(p, lo: F, hi: F) -> list[F]:
    """Every distinct real root of ``p`` in ``(lo, hi]``: isolated by Sturm counts, then
    bisected on the sign of ``p`` (a simple root changes sign; a multiple one by Sturm
    counts) to 1e-15 relative."""
    seq = sturm(p)
    roots = []

    def count(a, b):
        return sign_changes(seq, a) - sign_changes(seq, b)

    def narrow(a, b):
        return b - a <= F(1, 10**15) * max(abs(b), F(1, 10**6))

    stack = [(lo, hi)]
    while stack:
        a, b = stack.pop()
        n = count(a, b)
        if n == 0:
            continue
        if n == 1:
            pa, pb = peval(p, a), peval(p, b)
            if pb == 0:
                roots.append(b)
                continue
            if pa * pb < 0:  # simple root: bisect on the sign of p
                while not narrow(a, b):
                    m = (a + b) / 2
                    pm = peval(p, m)
                    if pm == 0:
                        a = b = m
                    elif (pm > 0) == (pa > 0):
                        a = m
                    else:
                        b = m
                roots.append((a + b) / 2)
                continue
            if narrow(a, b):
                roots.append((a + b) / 2)
                continue
        m = (a + b) / 2
        stack += [(m, b), (a, m)]
    return sorted(roots)


# -- the reference crossings --------------------------------------------------------------


DEGREE = {"mu": 6, "k": 2, "d": 3, "alpha": 8}
"""Degree of ``D3`` in each swept variable (for alpha: of ``(1 + t^2)^4 D3`` in ``t``)."""


def quartic_at(name: str, x: F, speed: F) -> tuple:
    """The exact quartic at ``name = x`` (for ``alpha``: ``x`` is ``t = tan(alpha/2)``)."""
    if name == "alpha":
        return exact_quartic({**TABLE1, "t": x}, speed)
    return exact_quartic({**TABLE1, name: x}, speed)


def weighted_d3(name: str, x: F, speed: F) -> F:
    """``D3`` times a positive factor that makes it a polynomial in the variable: for
    alpha, ``(1 + t^2)^4`` (each of ``1 + cos alpha = 2 / (1 + t^2)``,
    ``sin alpha = 2 t / (1 + t^2)`` enters ``a3, a2`` once and ``a1, a0`` at most twice, so
    every term of ``D3`` has at most ``(1 + t^2)^4`` below it)."""
    w = (1 + x * x) ** 4 if name == "alpha" else 1
    return w * hurwitz_d3(quartic_at(name, x, speed))


def d3_polynomial(name: str, speed: float) -> list[F]:
    """``D3`` (weighted) as an exact polynomial in the variable of ``name`` at ``speed``."""
    scale = F(1, 2) if name == "alpha" else F(TABLE1[name])
    S = F(speed)
    xs = [scale * F(i, 4) for i in range(DEGREE[name] + 2)]
    p = lagrange(xs, [weighted_d3(name, x, S) for x in xs])
    assert p[-1] == 0  # the degree claimed in the module docstring
    # and it is the polynomial: one more point off the interpolation nodes
    x = scale * F(7, 3)
    assert peval(p, x) == weighted_d3(name, x, S)
    return trim(p)


def a0_polynomial(name: str, speed: float) -> list[F]:
    """``a0`` (times ``(1 + t^2)^2`` for alpha) as an exact polynomial in the variable."""
    scale = F(1, 2) if name == "alpha" else F(TABLE1[name])
    S = F(speed)
    xs = [scale * F(i, 4) for i in range(6)]

    def a0(x):
        return ((1 + x * x) ** 2 if name == "alpha" else 1) * quartic_at(name, x, S)[0]

    p = lagrange(xs, [a0(x) for x in xs])
    assert peval(p, scale * F(7, 3)) == a0(scale * F(7, 3))
    return trim(p)


def reference_crossings(name: str, speed: float, lo: float, hi: float) -> tuple[list, tuple]:
    """``[(value, direction, frequency_hz)]`` of every crossing in ``(lo, hi)`` and the
    exact unstable counts at ``lo`` and ``hi`` (for alpha, in radians, ``0 < lo < hi < pi``,
    swept as ``t = tan(alpha / 2)``, which rises with alpha)."""
    if name == "alpha":
        L, H = F(math.tan(lo / 2)), F(math.tan(hi / 2))
    else:
        L, H = F(lo), F(hi)
    S = F(speed)
    out = []
    for root in real_roots(d3_polynomial(name, speed), L, H):
        a = quartic_at(name, root, S)
        if a[1] / a[3] <= 0:
            continue  # D3 vanishes without a pair on the axis
        omega = math.sqrt(a[1] / a[3])
        step = F(1, 10**9) * root
        below = routh_unstable(quartic_at(name, root - step, S))
        above = routh_unstable(quartic_at(name, root + step, S))
        assert abs(above - below) == 2
        value = 2 * math.atan(root) if name == "alpha" else float(root)
        out.append((value, "destabilising" if above > below else "stabilising",
                    omega / (2 * math.pi)))
    # a real pole through 0 would be a root of a0: none in the ranges used
    assert real_roots(a0_polynomial(name, speed), L, H) == []
    ends = tuple(routh_unstable(quartic_at(name, x, S)) for x in (L, H))
    return out, ends
