"""The model-data vector ``p`` of the coupled model's CasADi functions, with a named layout.

The step and right-hand side functions are built once with ``p`` symbolic, so one compiled
function serves every parameter set and speed; :func:`model_data` fills ``p`` from the
matrices, :data:`LAYOUT` names its parts and :func:`unpack` cuts a (symbolic or numeric)
``p`` into them: ``minv`` (1/M, 8), ``K_s`` and ``C_s`` (their :data:`PATTERN` entries),
``L`` (8), ``c_m``, ``C1`` (the brake's ``C1[5, 5]``), ``I_D3``, ``speed``, ``F`` (8) and
``contact`` (:func:`brakectl.models.contact.contact_data`).
"""

from __future__ import annotations

import numpy as np

from brakectl.models.contact import CONTACT_DATA
from brakectl.models.coupled import CoupledMatrices

PATTERN = tuple(sorted(
    ((0, 0), (1, 1), (2, 2), (2, 3), (3, 2), (3, 3), (4, 4), (4, 7), (7, 4), (7, 7),
     (5, 5), (5, 6), (6, 5), (6, 6)),
    key=lambda rc: (rc[1], rc[0]),
))
"""Structural nonzeros of ``K_s`` and ``C_s`` (column-major, CasADi's storage order)."""


def _layout(sizes) -> dict[str, slice]:
    out, at = {}, 0
    for name, size in sizes:
        out[name] = slice(at, at + size)
        at += size
    return out


LAYOUT = _layout((("minv", 8), ("K_s", len(PATTERN)), ("C_s", len(PATTERN)), ("L", 8),
                  ("c_m", 1), ("C1", 1), ("I_D3", 1), ("speed", 1), ("F", 8),
                  ("contact", CONTACT_DATA)))
"""Name -> slice of ``p``."""

N_DATA = max(s.stop for s in LAYOUT.values())
"""Length of ``p``."""

SCALARS = ("c_m", "C1", "I_D3", "speed")


def unpack(p) -> dict:
    """The named parts of ``p`` (a CasADi vector or a numpy array); the scalars as scalars."""
    return {name: (p[s.start] if name in SCALARS else p[s]) for name, s in LAYOUT.items()}


def model_data(cm: CoupledMatrices, speed: float) -> np.ndarray:
    """The numeric model-data vector ``p`` (:data:`LAYOUT`) at ``speed``."""
    rows, cols = zip(*PATTERN, strict=True)
    for name, mat in (("K_s", cm.K_s), ("C_s", cm.C_s)):
        outside = mat.copy()
        outside[rows, cols] = 0.0
        if np.any(outside):
            raise ValueError(f"{name} has entries outside the coupled model's pattern")
    parts = {"minv": 1.0 / np.diag(cm.M), "K_s": cm.K_s[rows, cols],
             "C_s": cm.C_s[rows, cols], "L": cm.L, "c_m": cm.c_m, "C1": cm.C1[5, 5],
             "I_D3": cm.G[5, 6], "speed": speed, "F": cm.F,
             "contact": np.zeros(CONTACT_DATA) if cm.contact is None else cm.contact}
    p = np.empty(N_DATA)
    for name, s in LAYOUT.items():
        p[s] = parts[name]
    return p
