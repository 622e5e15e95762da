"""The coupled brake-gear matrices typed entry by entry from model spec section 3: the
reference of ``models/test_coupled.py`` and ``dynamics/test_simulate.py`` (no brakectl matrices)."""

from __future__ import annotations

import math

import numpy as np


def spec_coupled(params, spec, W, k):
    """``M, C(W), K(k), F`` typed entry by entry from spec section 3 (no brakectl matrices).

    The brake block is the conftest transcription of spec section 1 at disc speed ``W``.
    """
    g, b, T_m = params.gear, params.brake, params.load.T_m
    s1 = math.cos(g.beta) * math.cos(g.alpha_g)
    s2, s3 = g.R_p * math.cos(g.beta), g.R_r * math.cos(g.beta)
    L = np.array([s1, -s1, 0, s2, s3, 0, 0, 0])
    M = np.diag([g.m_b1, g.m_b2, g.I_M, g.I_P, g.I_R, b.I_D1, b.I_D2, b.I_D3])
    C, K = np.zeros((8, 8)), np.zeros((8, 8))
    # damping coefficients left unset are the spec's assumptions (spec table, section 3):
    # C_y = 2 zeta sqrt(k_y m_b), c_m = 2 zeta_m sqrt(k_mean m_eq)
    C_y1 = g.C_y1 if g.C_y1 is not None else 2 * g.zeta_y1 * math.sqrt(g.k_y1 * g.m_b1)
    C_y2 = g.C_y2 if g.C_y2 is not None else 2 * g.zeta_y2 * math.sqrt(g.k_y2 * g.m_b2)
    k_mean = (g.epsilon - 1) * g.k_max + (2 - g.epsilon) * g.k_min
    m_eq = 1 / (g.R_p**2 / g.I_P + g.R_r**2 / g.I_R)
    c_m = g.c_m if g.c_m is not None else 2 * g.zeta_m * math.sqrt(k_mean * m_eq)
    K[0, 0], C[0, 0] = g.k_y1, C_y1
    K[1, 1], C[1, 1] = g.k_y2 + 4 * b.k * g.cst, C_y2 + 4 * b.d * g.cst
    K[2, 2], K[2, 3], K[3, 2], K[3, 3] = g.k_s1, -g.k_s1, -g.k_s1, g.k_s1
    K[4, 4], K[4, 7], K[7, 4], K[7, 7] = g.k_s2, -g.k_s2, -g.k_s2, g.k_s2
    C[2, 2], C[2, 3], C[3, 2], C[3, 3] = g.C_s1 + g.C_p1, -g.C_s1, -g.C_s1, g.C_s1 + g.C_p1
    C[4, 4], C[4, 7], C[7, 4], C[7, 7] = g.C_s2 + g.C_p2, -g.C_s2, -g.C_s2, g.C_s2 + g.C_p2
    values = {f: getattr(b, f) for f in spec.TABLE1}
    _, Cb, Kb = spec.matrices(values, W, params.model)
    C[5:7, 5:7], K[5:7, 5:7] = np.array(Cb), np.array(Kb)
    C += c_m * np.outer(L, L)
    K += k * np.outer(L, L)
    F = np.zeros(8)
    F[2], F[7] = T_m, T_m * g.R_r / g.R_p
    return M, C, K, F
