"""Threshold speed of a Jeffcott rotor with internal (rotating) damping: a stiffness term
proportional to speed, against the classical closed form.

Reference: the threshold of internal-damping instability of a Jeffcott rotor,
``Omega_th = omega_n (1 + c_e / c_i)``, ``omega_n = sqrt(k / m)`` (G. Genta, *Dynamics of
Rotating Systems*, Springer 2005, ch. 4 "Jeffcott rotor with damping"; J. M. Vance,
*Rotordynamics of Turbomachinery*, Wiley 1988, sec. on internal friction whirl). The
equations and the threshold are derived here again.

Derivation. A disc of mass ``m`` on a massless isotropic shaft of stiffness ``k`` spins at
``Omega``; ``z = x + i y`` is the centre's displacement in the fixed frame. The stationary
(external) damper ``c_e`` acts on the absolute velocity, ``-c_e z'``. The internal damping
``c_i`` of the shaft acts on the velocity seen in the frame rotating with the shaft: there the
displacement is ``w = z e^{-i Omega t}``, its rate ``w' = (z' - i Omega z) e^{-i Omega t}``,
and the force ``-c_i w'`` turned back into the fixed frame is ``-c_i (z' - i Omega z)``. So

    m z'' + (c_e + c_i) z' + k z - i Omega c_i z = 0.

With ``-i Omega c_i (x + i y) = Omega c_i y - i Omega c_i x`` the real equations are
``M q'' + C q' + K(Omega) q = 0``, ``q = (x, y)``,

    M = m I,   C = (c_e + c_i) I,   K(Omega) = k I + Omega c_i J,   J = [[0, 1], [-1, 0]],

a circulatory (skew) stiffness proportional to the speed: the family's ``K1 = c_i J``.

Threshold. A pole ``lambda = i omega`` of the complex equation needs
``-m omega^2 + k = 0`` and ``(c_e + c_i) omega = Omega c_i``: ``omega = omega_n`` and
``Omega_th = omega_n (1 + c_e / c_i)``; the conjugate equation gives ``-i omega_n``, so a pair
crosses at ``omega_n / 2 pi`` Hz (forward whirl). Differentiating the complex equation,
``d lambda / d Omega = i c_i / (2 m lambda + c_e + c_i)``, whose real part at
``lambda = i omega_n`` is ``2 m omega_n c_i / ((c_e + c_i)^2 + 4 m^2 omega_n^2) > 0``: the
crossing is destabilising, and the only one (below ``Omega_th`` every pole has
``Re < 0``, above it the forward-whirl pair has ``Re > 0``).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import brakectl
from brakectl.cli import main

M_KG = 2.0          # kg
K_N_M = 8.0e5       # N/m
C_E = 40.0          # N s/m, stationary damping
C_I = 80.0          # N s/m, rotating (internal) damping
OMEGA_N = math.sqrt(K_N_M / M_KG)
OMEGA_TH = OMEGA_N * (1 + C_E / C_I)
SLOPE = 2 * M_KG * OMEGA_N * C_I / ((C_E + C_I) ** 2 + 4 * M_KG ** 2 * OMEGA_N ** 2)
J = np.array([[0.0, 1.0], [-1.0, 0.0]])
RANGE = (1.0, 10 * OMEGA_TH)
RTOL = 1e-12
"""Relative tolerance on the threshold and frequency (both engines achieve about 2e-16)."""


def state_matrix(speed: float) -> np.ndarray:
    """First-order form of the hand-written rotor (for numpy's eigenvalues)."""
    K = K_N_M * np.eye(2) + speed * C_I * J
    C = (C_E + C_I) * np.eye(2)
    return np.block([[np.zeros((2, 2)), np.eye(2)], [-K / M_KG, -C / M_KG]])


def toml_model(folder):
    np.save(folder / "M.npy", M_KG * np.eye(2))
    np.save(folder / "C.npy", (C_E + C_I) * np.eye(2))
    np.save(folder / "K.npy", K_N_M * np.eye(2))
    np.save(folder / "Ci.npy", C_I * J)
    path = folder / "rotor.toml"
    path.write_text('name = "jeffcott"\ndofs = ["x", "y"]\n[matrices]\nM = "M.npy"\n'
                    'C0 = "C.npy"\nK0 = ["K.npy", { file = "Ci.npy", speed = 1 }]\n')
    return brakectl.load_model(path)


def npz_model(folder):
    path = folder / "rotor.npz"
    np.savez(path, M=M_KG * np.eye(2), C0=(C_E + C_I) * np.eye(2), K0=K_N_M * np.eye(2),
             K1=C_I * J)
    return brakectl.load_model(path)


MODELS = {"toml": toml_model, "npz": npz_model}


def test_closed_form_against_numpy_eigenvalues():
    """The threshold, frequency and slope themselves, against LAPACK's eigenvalues of the
    hand-built state matrix on both sides of ``Omega_th``."""
    d = 1e-6 * OMEGA_TH
    lo, at, hi = (np.linalg.eigvals(state_matrix(s)) for s in (OMEGA_TH - d, OMEGA_TH,
                                                               OMEGA_TH + d))
    assert np.max(lo.real) < 0 < np.max(hi.real)
    top = at[np.argmax(at.real)]
    assert abs(top.real) < 1e-12 * OMEGA_N
    assert abs(top.imag) == pytest.approx(OMEGA_N, rel=1e-12)
    slope = (np.max(hi.real) - np.max(lo.real)) / (2 * d)
    assert slope == pytest.approx(SLOPE, rel=1e-6)
    assert np.sum(np.linalg.eigvals(state_matrix(RANGE[0])).real > 0) == 0
    assert np.sum(np.linalg.eigvals(state_matrix(RANGE[1])).real > 0) == 2


def test_model_file_holds_the_speed_proportional_stiffness(tmp_path):
    """Both model files give ``K(Omega) = k I + Omega c_i J``: the TOML term with
    ``speed = 1`` and the ``.npz`` name ``K1`` land in the family's ``K1``, nothing in the
    gyroscopic ``G`` or in ``K0``'s skew part."""
    for kind, build in MODELS.items():
        folder = tmp_path / kind
        folder.mkdir()
        fam = build(folder)
        np.testing.assert_array_equal(np.asarray(fam.K1), C_I * J)
        np.testing.assert_array_equal(np.asarray(fam.K0), K_N_M * np.eye(2))
        np.testing.assert_array_equal(np.asarray(fam.G), np.zeros((2, 2)))
        np.testing.assert_allclose(fam.state_matrix(OMEGA_TH), state_matrix(OMEGA_TH),
                                   rtol=1e-15, atol=0)


@pytest.mark.parametrize("kind", sorted(MODELS))
def test_critical_speed_is_the_threshold(tmp_path, kind):
    """``critical_speeds`` finds one destabilising crossing at ``Omega_th`` (1e-12 relative)
    at ``omega_n / 2 pi`` Hz, with the slope ``d Re(lambda) / d Omega`` of the closed form."""
    model = MODELS[kind](tmp_path)
    cs = brakectl.critical_speeds(model, RANGE)
    assert len(cs) == 1
    (c,) = cs
    assert c.direction == "destabilising"
    assert c.speed == pytest.approx(OMEGA_TH, rel=RTOL)
    assert c.frequency_hz == pytest.approx(OMEGA_N / (2 * math.pi), rel=RTOL)
    assert c.growth_slope == pytest.approx(SLOPE, rel=1e-12)
    assert c.poles == 2
    assert tuple(cs.unstable_poles) == (0, 2)
    assert cs.critical_speed == pytest.approx(OMEGA_TH, rel=RTOL)


@pytest.mark.parametrize("kind", sorted(MODELS))
def test_critical_value_of_speed_is_the_threshold(tmp_path, kind):
    """``critical_values(model, "speed", range)`` (no ``speed=``: speed is the swept
    parameter) gives the same threshold and frequency."""
    model = MODELS[kind](tmp_path)
    cv = brakectl.critical_values(model, "speed", RANGE)
    assert len(cv) == 1
    (c,) = cv
    assert c.direction == "destabilising"
    assert c.value == pytest.approx(OMEGA_TH, rel=RTOL)
    assert c.frequency_hz == pytest.approx(OMEGA_N / (2 * math.pi), rel=RTOL)
    assert cv.critical_value == pytest.approx(OMEGA_TH, rel=RTOL)
    assert tuple(cv.unstable_poles) == (0, 2)


def test_scan_engine_agrees(tmp_path):
    """The certified interval scan (not the 2-DOF Hurwitz path) finds the same threshold."""
    model = npz_model(tmp_path)
    cs = brakectl.critical_speeds(model, RANGE, method="scan")
    assert [c.direction for c in cs] == ["destabilising"]
    assert cs[0].speed == pytest.approx(OMEGA_TH, rel=RTOL)
    assert cs[0].frequency_hz == pytest.approx(OMEGA_N / (2 * math.pi), rel=RTOL)


def test_threshold_moves_with_the_internal_damping(tmp_path):
    """Twice the internal damping lowers the threshold to ``omega_n (1 + c_e / (2 c_i))``
    (the closed form at another point; a term ``times`` a factor would rescale it the same
    way, here the matrix is written anew)."""
    path = tmp_path / "rotor2.npz"
    np.savez(path, M=M_KG * np.eye(2), C0=(C_E + 2 * C_I) * np.eye(2), K0=K_N_M * np.eye(2),
             K1=2 * C_I * J)
    cs = brakectl.critical_speeds(brakectl.load_model(path), RANGE)
    assert len(cs) == 1
    assert cs.critical_speed == pytest.approx(OMEGA_N * (1 + C_E / (2 * C_I)), rel=RTOL)


def write_ci_model(folder):
    """The rotor with a factor ``ci`` on its internal damping: on both its damping term and
    its speed-proportional stiffness (``times = "ci"``), so ``c_i -> ci c_i``."""
    np.save(folder / "M.npy", M_KG * np.eye(2))
    np.save(folder / "Ce.npy", C_E * np.eye(2))
    np.save(folder / "Ci.npy", C_I * np.eye(2))
    np.save(folder / "K.npy", K_N_M * np.eye(2))
    np.save(folder / "CiJ.npy", C_I * J)
    path = folder / "rotor_ci.toml"
    path.write_text('[parameters]\nci = 1.0\n[matrices]\nM = "M.npy"\n'
                    'C0 = ["Ce.npy", { file = "Ci.npy", times = "ci" }]\n'
                    'K0 = ["K.npy", { file = "CiJ.npy", speed = 1, times = "ci" }]\n')
    return path


def test_chart_of_speed_and_internal_damping_is_the_closed_form(tmp_path):
    """``stability_chart`` over speed x the factor ``ci``: every curve point lies on
    ``Omega = omega_n (1 + c_e / (ci c_i))`` at ``omega_n / 2 pi`` Hz, one curve from the
    edge ci = 0.2 to the edge ci = 3; below it stable, above it one unstable pair."""
    model = brakectl.load_model(write_ci_model(tmp_path))
    ch = brakectl.stability_chart(model, ("speed", 100.0, 5000.0), ("ci", 0.2, 3.0))
    assert len(ch.curves) == 1
    (c,) = ch.curves
    threshold = OMEGA_N * (1 + C_E / (c.y * C_I))
    np.testing.assert_allclose(c.x, threshold, rtol=1e-12)
    np.testing.assert_allclose(c.frequency_hz, OMEGA_N / (2 * math.pi), rtol=1e-12)
    assert (float(c.y.min()), float(c.y.max())) == pytest.approx((0.2, 3.0), rel=1e-12)
    for r in ch.regions:
        above = r.x > OMEGA_N * (1 + C_E / (r.y * C_I))
        assert r.unstable_poles == (2 if above else 0)
    assert sorted(r.unstable_poles for r in ch.regions) == [0, 2]


def test_chart_cli_json_is_the_closed_form(tmp_path, capsys):
    """``brakectl chart --model FILE --x speed=100:5000 --y ci=0.2:3 --json``: the JSON curve
    points lie on the closed-form threshold."""
    path = write_ci_model(tmp_path)
    rc = main(["chart", "--model", str(path), "--x", "speed=100:5000", "--y", "ci=0.2:3",
               "--json"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    obj = json.loads(out)
    assert obj["x"]["name"] == "speed" and obj["y"]["name"] == "ci"
    assert len(obj["curves"]) == 1
    (c,) = obj["curves"]
    y = np.array(c["y"])
    np.testing.assert_allclose(c["x"], OMEGA_N * (1 + C_E / (y * C_I)), rtol=1e-12)
    np.testing.assert_allclose(c["frequency_hz"], OMEGA_N / (2 * math.pi), rtol=1e-12)
    assert sorted(r["unstable_poles"] for r in obj["regions"]) == [0, 2]


@pytest.mark.parametrize("whirl", [-1, 1], ids=["z", "conjugate"])
def test_complex_coordinates_one_pole_crosses(tmp_path, whirl):
    """The same rotor in complex coordinates, the 1-DOF equation of the derivation
    ``m z'' + (c_e + c_i) z' + (k - i Omega c_i) z = 0`` (``K1 = -i c_i``; its conjugate,
    ``K1 = +i c_i``, is the equation of ``conj(z)``): a complex model, whose spectrum has no
    mirror image, so one pole crosses alone -- at ``+i omega_n`` (``-i omega_n`` for the
    conjugate) at the same ``Omega_th``. The real 2-DOF model's pair is these two poles."""
    path = tmp_path / "rotor_z.npz"
    np.savez(path, M=np.array([[M_KG]]), C0=np.array([[C_E + C_I]]),
             K0=np.array([[K_N_M]]), K1=np.array([[whirl * 1j * C_I]]))
    model = brakectl.load_model(path)
    cs = brakectl.critical_speeds(model, RANGE)
    assert len(cs) == 1
    (c,) = cs
    assert (c.direction, c.poles) == ("destabilising", 1)
    assert c.speed == pytest.approx(OMEGA_TH, rel=RTOL)
    assert c.frequency_hz == pytest.approx(OMEGA_N / (2 * math.pi), rel=RTOL)
    assert tuple(cs.unstable_poles) == (0, 1)
    # the unstable pole above the threshold is in the half-plane the derivation says
    (top,) = [p for p in np.asarray(model.poles(1.01 * OMEGA_TH)) if p.real > 0]
    assert np.sign(top.imag) == -whirl
    cv = brakectl.critical_values(model, "speed", RANGE)
    assert cv.critical_value == pytest.approx(OMEGA_TH, rel=RTOL)
