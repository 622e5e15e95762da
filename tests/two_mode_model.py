"""A 4-DOF model whose two squeal modes swap order as the friction factor varies.

Two 2-DOF mode-coupling blocks, ``M = I``, ``C(s) = c(s) I``, ``K = [[W^2 + D, a], [-a,
W^2 - D]]`` (the skew part ``a`` is the friction coupling that makes ``K`` non-symmetric):
``det(lambda^2 + c lambda + kappa) = 0`` over the eigenvalues ``kappa = W^2 +- i sqrt(a^2 -
D^2)`` of ``K``, so a pole lies on the imaginary axis, ``lambda = i omega``, exactly when
``omega = W`` and ``c = sqrt(a^2 - D^2) / W`` (closed form, nothing numerical). With
``c(s) = damping * d + e / s`` (a 1/speed damping term) the crossing speed is
``s = e / (sqrt(a^2 - D^2) / W - damping * d)``, destabilising (the damping falls with speed).

- block A (592 Hz): fixed coupling ``a``, friction in the 1/speed term, ``e = friction e_A``:
  its critical speed rises with friction;
- block B (961 Hz): coupling ``a = friction a_B``, fixed ``e``: no crossing below a friction
  of about 0.27, then a critical speed that falls steeply.

Over ``friction = 0.25 .. 0.6`` (8 values) the two curves cross between 0.40 and 0.45: the
lowest destabilising crossing moves from the 592 Hz mode to the 961 Hz one. ``mixed=True``
applies one random congruence ``T^T (.) T`` to every matrix (``det(T^T Q T) = det(T)^2 det
Q``: the same poles and crossings, but no matrix shows the blocks, ``M`` is full and the mode
shapes of the two blocks are no longer orthogonal), as a finite-element export would look.
"""

from __future__ import annotations

import math

import numpy as np

import brakectl

HZ = (592.0, 961.0)
"""Crossing frequency of each block (Hz): ``omega = W`` at every crossing. (The coupling and
damping below scale with ``W`` so that the crossing speeds do not depend on it.)"""
DAMPING = {"A": 36.0 / (2 * math.pi * 592.0), "B": 32.6 / (2 * math.pi * 961.0)}  # * W
E_A = 432.4 / (2 * math.pi * 592.0)  # block A's 1/speed term (times W), times friction
E_B = 94.6 / (2 * math.pi * 961.0)  # block B's 1/speed term (times W)
FRICTION = np.linspace(0.25, 0.6, 8)
"""The grid of the issue: ``--vary friction=0.25:0.6:8``."""


def _constants(blk: str, hz: tuple[float, float]) -> tuple[float, float, float]:
    """``(W, D, coupling)`` of block ``"A"`` or ``"B"`` (B's coupling: times friction)."""
    w = 2 * math.pi * hz[0 if blk == "A" else 1]
    return w, (0.005 if blk == "A" else 0.001) * w**2, 0.02 * w**2


def closed_form(friction: float, damping: float = 1.0, lo: float = 0.01, hi: float = 1e4,
                hz: tuple[float, float] = HZ):
    """``{block: (speed, frequency_hz)}`` of the crossing of each block in ``[lo, hi]``."""
    out = {}
    for blk in ("A", "B"):
        w, d, a = _constants(blk, hz)
        a, e = (a, friction * E_A * w) if blk == "A" else (friction * a, E_B * w)
        if a <= d:
            continue  # no flutter at all
        gap = math.sqrt(a**2 - d**2) / w - damping * DAMPING[blk] * w
        if gap > 0 and lo <= e / gap <= hi:
            out[blk] = (e / gap, w / (2 * math.pi))
    return out


def _block(blk: str, hz) -> dict:
    w, d, a = _constants(blk, hz)
    skew = np.array([[0.0, 1.0], [-1.0, 0.0]])
    K0 = np.diag([w**2 + d, w**2 - d])
    return {"K0": K0 + (a * skew if blk == "A" else 0 * skew),
            "KR": a * skew if blk == "B" else 0 * skew,
            "C0": DAMPING[blk] * w * np.eye(2),
            "C1": E_B * w * np.eye(2) if blk == "B" else 0 * np.eye(2),
            "C1R": E_A * w * np.eye(2) if blk == "A" else 0 * np.eye(2)}


def matrices(mixed: bool = True, seed: int = 7, hz: tuple[float, float] = HZ
             ) -> dict[str, np.ndarray]:
    """``M, C0, C1, C1R, K0, KR`` (4 x 4): ``C0`` times damping, ``C1R`` and ``KR`` times
    friction, added to ``C1`` and ``K0``."""
    a, b = _block("A", hz), _block("B", hz)
    out = {"M": np.eye(4)}
    for k in a:
        out[k] = np.block([[a[k], np.zeros((2, 2))], [np.zeros((2, 2)), b[k]]])
    if mixed:
        rng = np.random.default_rng(seed)
        T = np.eye(4) + 0.3 * rng.standard_normal((4, 4)) / 2
        out = {k: T.T @ X @ T for k, X in out.items()}
        out["M"] = 0.5 * (out["M"] + out["M"].T)  # exactly symmetric
    return out


def family(mixed: bool = True, friction: float = 0.4, damping: float = 1.0,
           hz: tuple[float, float] = HZ) -> brakectl.SpeedFamily:
    m = matrices(mixed, hz=hz)
    return brakectl.SpeedFamily.from_terms(
        {"M": m["M"], "C0": 0 * m["M"], "C1": m["C1"], "K0": m["K0"]},
        {"friction": {"C1": m["C1R"], "K0": m["KR"]}, "damping": {"C0": m["C0"]}},
        {"friction": friction, "damping": damping}, name="two_mode")


TOML = """name = "two_mode"
dofs = ["x1", "y1", "x2", "y2"]
[parameters]
friction = 0.4
damping = 1.0
[matrices]
M = "two_mode.npz:M"
C0 = { file = "two_mode.npz:C0", times = "damping" }
C1 = ["two_mode.npz:C1", { file = "two_mode.npz:C1R", times = "friction" }]
K0 = ["two_mode.npz:K0", { file = "two_mode.npz:KR", times = "friction" }]
"""


def write_model(folder, mixed: bool = True):
    """The model as a TOML model file (matrices in ``two_mode.npz``); returns its path."""
    np.savez(folder / "two_mode.npz", **matrices(mixed))
    path = folder / "two_mode.toml"
    path.write_text(TOML)
    return path
