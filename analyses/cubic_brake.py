"""The 2-DOF mode-coupling brake with cubic springs of the limit-cycle analyses (issue 21).

``M = I``, ``C = (c0 + e / s) I``, ``K = [[W^2 + D, a], [-a, W^2 - D]]`` with ``W = 2 pi 100 Hz``,
``D = 0.005 W^2``, ``a = 0.02 W^2``, ``c0`` half the flutter damping ``sqrt(a^2 - D^2) / W`` and
``e`` for a crossing at 10 rad/s (the model of tests/cubic_model.py), written as a TOML model
file with a ``[nonlinear]`` table of cubic springs.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

W = 2 * math.pi * 100.0
D, A = 0.005 * W**2, 0.02 * W**2
G = math.sqrt(A**2 - D**2) / W
C0, E = 0.5 * G, 10.0 * 0.5 * G
K = np.array([[W**2 + D, A], [-A, W**2 - D]])
CRITICAL_SPEED = 10.0


def write_model(folder: Path, springs: str, name: str = "cubic") -> Path:
    """The model file in ``folder`` with ``springs`` (the TOML list of ``cubic = [...]``)."""
    folder.mkdir(parents=True, exist_ok=True)
    for key, X in (("M", np.eye(2)), ("C0", C0 * np.eye(2)), ("C1", E * np.eye(2)),
                   ("K0", K)):
        np.save(folder / f"{key}.npy", X)
    path = folder / f"{name}.toml"
    path.write_text(f'name = "{name}"\ndofs = ["x1", "x2"]\n[matrices]\nM = "M.npy"\n'
                    'C0 = "C0.npy"\nC1 = "C1.npy"\nK0 = "K0.npy"\n'
                    f"[nonlinear]\ncubic = {springs}\n")
    return path
