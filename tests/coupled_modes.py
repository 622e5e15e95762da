"""Modes of the coupled model's (M, C, K) pencil by QZ (scipy): the reference of the modal
table (``stability/poles/test_modal.py``), of its bar plot and of the report's modal section."""

from __future__ import annotations

import numpy as np
import scipy.linalg

import brakectl

DOFS = ("y1", "y2", "theta_M", "theta_P", "theta_R", "q1", "q2", "q3")


def qz_modes(params, speed):
    """Oscillating modes of the (M, C, K) pencil by QZ (scipy), sorted by frequency.

    The pencil's matrices are ``brakectl.linear_matrices`` (checked entry by entry against
    the spec in ``test_coupled``); ``modal_table`` takes the eigenvalues of the first-order
    state matrix instead. Energy shares ``M_ii |phi_i|^2`` from QZ's own right vectors.
    Returns (frequency Hz, damping ratio, energy share rows, dominant DOF names).
    """
    M, C, K = brakectl.linear_matrices(params, speed)
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-K, -C]])
    B = np.block([[np.eye(n), np.zeros((n, n))], [np.zeros((n, n)), M]])
    ev, vec = scipy.linalg.eig(A, B)
    up = np.flatnonzero(ev.imag > 1e-6 * np.abs(ev).max())
    up = up[np.argsort(ev[up].imag)]
    share = np.diag(M) * np.abs(vec[:n, up].T) ** 2
    share /= share.sum(axis=1, keepdims=True)
    return (ev[up].imag / (2 * np.pi), -ev[up].real / np.abs(ev[up]), share,
            [DOFS[i] for i in np.argmax(share, axis=1)])
