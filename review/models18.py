"""Review of issue 18: models written by the reviewer (not by the project), as a new user
would write them, and independent references (numpy eigenvalues on a fine grid + brentq,
closed forms derived here).

Every model is written to a folder given on the command line (default /tmp/review18_models)
as .npy matrices and a TOML model file.

Models
------
fe4 : 4-DOF FE-like brake, speed independent; M diagonal, K0 symmetric (chain of springs),
      C0 = proportional damping, a non-symmetric friction stiffness KF (mode coupling) times
      the factor ``friction``.
rotor : Jeffcott rotor in real coordinates with internal damping (3 DOF: the two rotor
      directions and a decoupled housing DOF, so the scan engine and not the 2-DOF Hurwitz
      path is used), K0 term with ``speed = 1`` holding c_i J. Threshold (closed form):
      Omega_c = omega_n (1 + c_e / c_i).
rotor2 : the same rotor, 2 DOF (the Hurwitz path).
prod : fe4 with the friction term times ["friction", "pressure"].
hyst : fe4 with hysteretic stiffness K0 (1 + i eta) (complex), friction factor.
hyst2 : a 2-DOF hysteretic model with a friction factor (complex, 2 DOF).
hoff : Hoffmann-type 2-DOF mode-coupling model with a friction factor (closed form of the
      undamped critical friction derived here).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

J = np.array([[0.0, 1.0], [-1.0, 0.0]])


def fe4():
    m = np.array([1.0, 1.5, 0.8, 1.2])
    M = np.diag(m)
    k = [4.0e6, 2.0e6, 3.0e6, 1.5e6, 2.5e6]          # springs: ground-1-2-3-4-ground
    K = np.zeros((4, 4))
    for i in range(4):
        K[i, i] += k[i] + k[i + 1]
        if i < 3:
            K[i, i + 1] -= k[i + 1]
            K[i + 1, i] -= k[i + 1]
    C = 2e-6 * K + 5.0 * M                           # Rayleigh damping
    KF = np.zeros((4, 4))                            # friction: normal -> tangential coupling
    KF[0, 2], KF[2, 0] = 1.2e6, -1.2e6 * 0.3
    KF[1, 3], KF[3, 1] = 0.8e6, -0.8e6 * 0.2
    return M, C, K, KF


def rotor(n3=True, m=2.0, k=8.0e4, ce=3.0, ci=12.0):
    """Jeffcott rotor: m x'' + (ce+ci) x' + k x + Omega ci J x = 0."""
    M = m * np.eye(2)
    C = (ce + ci) * np.eye(2)
    K = k * np.eye(2)
    Kr = ci * J
    if n3:
        M = np.diag([m, m, 1.0])
        C = np.diag([ce + ci, ce + ci, 4.0])
        K = np.diag([k, k, 3.0e5])
        Kr = np.pad(Kr, ((0, 1), (0, 1)))
    omega_n = np.sqrt(k / m)
    return M, C, K, Kr, omega_n * (1 + ce / ci), omega_n


def hoffmann(m=1.0, k1=1.0e4, k2=2.0e4, k3=5.0e3, kn=1.0e4, c=0.0, beta=0.0):
    """A 2-DOF mode-coupling model (reviewer's own version of the Hoffmann-type model):
    x1 tangential, x2 normal, belt friction force mu kn x2 on x1 (circulatory).
    M = m I, K = [[k1 + k3, -k3 + mu kn], [-k3, k2 + k3]] (mu times [[0, kn], [0, 0]])."""
    M = m * np.eye(2)
    K = np.array([[k1 + k3, -k3], [-k3, k2 + k3]])
    KF = np.array([[0.0, kn], [0.0, 0.0]])
    C = c * np.eye(2)
    return M, C, K, KF


def hoffmann_mu_undamped(m=1.0, k1=1.0e4, k2=2.0e4, k3=5.0e3, kn=1.0e4):
    """Flutter (merging) threshold of det(lambda^2 m I + K(mu)) = 0 without damping:
    with s = lambda^2 m, s^2 + tr s + det = 0 has complex roots when tr^2 < 4 det:
    tr = k1 + k2 + 2 k3, det = (k1+k3)(k2+k3) - k3 (k3 - mu kn)
    => (k1 - k2)^2 + 4 k3^2 < 4 mu kn k3 ... sign: det - tr^2/4 > 0 <=>
    -(k1 - k2)^2/4 - k3^2 + mu kn k3 > 0 <=> mu > ((k1-k2)^2/4 + k3^2) / (kn k3)."""
    return ((k1 - k2) ** 2 / 4 + k3 ** 2) / (kn * k3)


def write(folder: Path) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    M, C, K, KF = fe4()
    for nm, X in dict(M=M, C=C, K=K, KF=KF).items():
        np.save(folder / f"fe4_{nm}.npy", X)
    (folder / "fe4.toml").write_text(
        'name = "fe4"\n[parameters]\nfriction = 0.3\n[matrices]\nM = "fe4_M.npy"\n'
        'C0 = "fe4_C.npy"\nK0 = ["fe4_K.npy", { file = "fe4_KF.npy", times = "friction" }]\n')
    (folder / "prod.toml").write_text(
        'name = "prod"\n[parameters]\nfriction = 0.3\npressure = 1.0\n[matrices]\n'
        'M = "fe4_M.npy"\nC0 = "fe4_C.npy"\n'
        'K0 = ["fe4_K.npy", { file = "fe4_KF.npy", times = ["friction", "pressure"] }]\n')
    eta = 0.02
    np.save(folder / "fe4_Kh.npy", K * (1 + 1j * eta))
    np.save(folder / "fe4_C_small.npy", 0.0 * C + 0.5 * M)
    (folder / "hyst.toml").write_text(
        'name = "hyst"\n[parameters]\nfriction = 0.3\n[matrices]\nM = "fe4_M.npy"\n'
        'C0 = "fe4_C.npy"\nK0 = ["fe4_Kh.npy", { file = "fe4_KF.npy", times = "friction" }]\n')
    for tag, n3 in (("rotor", True), ("rotor2", False)):
        Mr, Cr, Kr0, Kr, _, _ = rotor(n3)
        np.savez(folder / f"{tag}.npz", M=Mr, C=Cr, K=Kr0, Kr=Kr)
        (folder / f"{tag}.toml").write_text(
            f'name = "{tag}"\n[matrices]\nM = "{tag}.npz:M"\nC0 = "{tag}.npz:C"\n'
            f'K0 = ["{tag}.npz:K", {{ file = "{tag}.npz:Kr", speed = 1 }}]\n')
    Mh, Ch, Kh, KFh = hoffmann(c=20.0)
    np.savez(folder / "hoff.npz", M=Mh, C=Ch, K=Kh, KF=KFh)
    (folder / "hoff.toml").write_text(
        'name = "hoff"\n[parameters]\nfriction = 0.3\n[matrices]\nM = "hoff.npz:M"\n'
        'C0 = "hoff.npz:C"\nK0 = ["hoff.npz:K", { file = "hoff.npz:KF", times = "friction" }]\n')
    np.savez(folder / "hyst2.npz", M=Mh, C=Ch, K=Kh * (1 + 0.01j), KF=KFh)
    (folder / "hyst2.toml").write_text(
        'name = "hyst2"\n[parameters]\nfriction = 0.3\n[matrices]\nM = "hyst2.npz:M"\n'
        'C0 = "hyst2.npz:C"\nK0 = ["hyst2.npz:K", { file = "hyst2.npz:KF", times = "friction" }]\n')
    # bad inputs
    (folder / "bad_speed3.toml").write_text(
        '[matrices]\nM = "fe4_M.npy"\nC0 = "fe4_C.npy"\n'
        'K0 = ["fe4_K.npy", { file = "fe4_KF.npy", speed = 3 }]\n')
    (folder / "bad_times.toml").write_text(
        '[parameters]\nfriction = 0.3\n[matrices]\nM = "fe4_M.npy"\nC0 = "fe4_C.npy"\n'
        'K0 = ["fe4_K.npy", { file = "fe4_KF.npy", times = ["friction", "pressur"] }]\n')
    # 1/value: a factor in Km1 (not possible for a factor); the paper's r has 1/r


# ---- independent references: eigenvalues of matrices assembled HERE ------------------------

def state(M, C, K):
    n = M.shape[0]
    Minv = np.linalg.inv(M)
    return np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]])


def growth(M, C, K):
    return np.linalg.eigvals(state(M, C, K)).real.max()


def crossings_ref(assemble, lo, hi, n=4001, *, complex_ok=False):
    """Crossings of the imaginary axis by each eigenvalue along a fine grid: count of
    unstable poles on the grid, brentq on the max real part of the eigenvalue nearest
    where a count changes (per sign change of the count). Returns [(value, d count)]."""
    from scipy.optimize import brentq

    v = np.linspace(lo, hi, n)
    cnt = [int(np.sum(np.linalg.eigvals(state(*assemble(x))).real > 0)) for x in v]
    out = []
    for i in range(n - 1):
        if cnt[i] != cnt[i + 1]:
            a, b = v[i], v[i + 1]
            # the eigenvalue closest to the axis changes sign between a and b

            def f(x, a=a):
                p = np.linalg.eigvals(state(*assemble(x)))
                pa = np.linalg.eigvals(state(*assemble(a)))
                # follow the pole of pa nearest the axis
                z = pa[np.argmin(np.abs(pa.real))]
                return p[np.argmin(np.abs(p - z))].real
            try:
                r = brentq(f, a, b, xtol=1e-15, rtol=1e-15)
            except ValueError:
                r = 0.5 * (a + b)
            out.append((r, cnt[i + 1] - cnt[i]))
    return out, cnt[0], cnt[-1]


if __name__ == "__main__":
    write(Path(sys.argv[1] if len(sys.argv) > 1 else "/tmp/review18_models"))
    print("written")
