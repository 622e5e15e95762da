"""Complex matrices (hysteretic damping ``K (1 + i eta)``, rotors in complex coordinates):
the spectrum has no mirror symmetry, so every eigenvalue is tracked and a crossing is one
pole, in either half of the imaginary axis.

References: the threshold speed of a Jeffcott rotor with internal damping written in the
complex coordinate ``z = x + i y`` (one complex DOF), a closed form (Genta, "Dynamics of
Rotating Systems", Springer 2005, the chapter on rotating damping), and the same rotor's
real 2-DOF form; eigenvalues by numpy on a dense grid and at each crossing (a different
algorithm from the certified scan).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import brakectl
from brakectl.models.state_family import first_order

J = np.array([[0.0, 1.0], [-1.0, 0.0]])


def test_jeffcott_rotor_in_complex_coordinates():
    """``m z'' + (c_e + c_i) z' + k z - i Omega c_i z = 0`` (the internal damping acts on the
    velocity relative to the rotating frame, ``z' - i Omega z``; tests/models/test_speed_terms.py
    derives it): one complex DOF, ``K0 = k``, ``K1 = -i c_i``. At ``z ~ exp(i omega t)``:
    ``omega^2 = k / m`` and ``omega (c_e + c_i) = Omega c_i``, so the forward whirl
    ``omega = +omega_n`` crosses at ``Omega = omega_n (1 + c_e / c_i)``, one pole (the
    backward one would need ``Omega < 0``), as the real 2-DOF form's pair does."""
    m, k, c_e, c_i = 2.0, 800.0, 0.4, 1.6
    one = np.eye(1)
    fam = brakectl.SpeedFamily(M=m * one, C0=(c_e + c_i) * one, C1=0 * one, G=0 * one,
                               K0=k * one, K2=0 * one, K1=-1j * c_i * one)
    assert fam.is_complex
    omega_n = math.sqrt(k / m)
    (c,) = cs = brakectl.critical_speeds(fam, (0.1, 1000.0))
    assert c.speed == pytest.approx(omega_n * (1 + c_e / c_i), rel=1e-14)  # measured: 1e-15
    assert c.frequency_hz == pytest.approx(omega_n / (2 * math.pi), rel=1e-14)  # measured: 9.8e-16
    assert c.direction == "destabilising" and c.poles == 1
    assert cs.unstable_poles == (0, 1) and "one pole" in cs.summary
    real = brakectl.SpeedFamily(M=m * np.eye(2), C0=(c_e + c_i) * np.eye(2),
                                C1=np.zeros((2, 2)), G=np.zeros((2, 2)), K0=k * np.eye(2),
                                K2=np.zeros((2, 2)), K1=c_i * J)
    (r,) = brakectl.critical_speeds(real, (0.1, 1000.0))
    assert r.speed == pytest.approx(c.speed, rel=1e-12) and r.poles == 2


def _hysteretic(eta=0.01):
    """2 DOF with hysteretic damping ``K0 (1 + i eta)``, light viscous damping, a
    gyroscopic and a circulatory term."""
    K0 = np.array([[100.0, 5.0], [5.0, 150.0]])
    return brakectl.SpeedFamily(M=np.diag([1.0, 1.3]), C0=np.diag([0.05, 0.08]),
                                C1=np.zeros((2, 2)), G=0.02 * J, K0=K0 * (1 + 1j * eta),
                                K2=np.zeros((2, 2)), K1=0.04 * J)


def _count(fam, s) -> np.ndarray:
    A = fam.state_matrix(np.asarray(s, dtype=float))
    return np.sum(np.linalg.eigvals(A).real > 0, axis=-1)


@pytest.mark.parametrize("first", [False, True], ids=["quadratic", "first-order"])
def test_hysteretic_crossings_in_both_half_planes_against_numpy(first):
    fam = _hysteretic()
    model = first_order(fam) if first else fam
    lo, hi = 0.5, 500.0
    cs = brakectl.critical_speeds(model, (lo, hi))
    assert len(cs) == 2 and all(c.poles == 1 for c in cs)
    speeds = [c.speed for c in cs]
    # the counts between and beyond the crossings are numpy's, on a grid
    edges = [lo, *speeds, hi]
    grid = np.geomspace(lo, hi, 4000)
    counts = _count(fam, grid)
    expected = cs.unstable_poles[0]
    for (a, b), c in zip(zip(edges[:-1], edges[1:], strict=True), [None, *cs], strict=True):
        if c is not None:
            expected += 1 if c.direction == "destabilising" else -1
        inside = (grid > a * (1 + 1e-3)) & (grid < b * (1 - 1e-3))
        assert np.all(counts[inside] == expected)
    assert expected == cs.unstable_poles[1]
    # each crossing: numpy has an eigenvalue on the axis there, and they lie in both halves
    halves = []
    for c in cs:
        w = np.linalg.eigvals(fam.state_matrix(c.speed))
        j = int(np.argmin(np.abs(w.real)))
        assert abs(w[j].real) <= 1e-14 * abs(w[j])  # measured: 3.6e-16
        assert abs(abs(w[j].imag) / (2 * math.pi) - c.frequency_hz) <= 1e-14 * c.frequency_hz
        halves.append(np.sign(w[j].imag))
    assert sorted(halves) == [-1.0, 1.0]  # no mirror image: one crossing in each half


def test_a_complex_model_file_and_its_refusals(tmp_path, capsys):
    from brakectl.cli import main

    fam = _hysteretic()
    np.savez(tmp_path / "h.npz", M=fam.M, C0=fam.C0, G=fam.G, K0=fam.K0, K1=fam.K1)
    loaded = brakectl.load_model(tmp_path / "h.npz")
    assert loaded.is_complex
    a = brakectl.critical_speeds(loaded, (0.5, 500.0))
    b = brakectl.critical_speeds(fam, (0.5, 500.0))
    assert a.to_dict() == b.to_dict()
    with pytest.raises(ValueError, match="needs real matrices; a model with complex ones") as e:
        brakectl.critical_speeds(loaded, (0.5, 500.0), method="hurwitz")
    assert "\n" not in str(e.value)
    assert main(["critical-speed", "--model", str(tmp_path / "h.npz"), "--range", "0.5:500",
                 "--json"]) == 0
    out, _ = capsys.readouterr()
    assert '"poles": 1' in out


def test_a_speed_independent_complex_model():
    K0 = np.array([[100.0, 5.0], [5.0, 150.0]]) * (1 + 0.02j)
    fam = brakectl.SpeedFamily(M=np.eye(2), C0=0.5 * np.eye(2), C1=np.zeros((2, 2)),
                               G=np.zeros((2, 2)), K0=K0, K2=np.zeros((2, 2)))
    cs = brakectl.critical_speeds(fam, (0.01, 1e4))
    n = int(_count(fam, 1.0))  # numpy
    assert cs.speed_independent and len(cs) == 0 and cs.unstable_poles == (n, n)
    state = f"unstable at every speed ({n} unstable poles)" if n else "stable at every speed"
    assert cs.summary == f"the model does not depend on the speed: {state}"


def test_modes_of_a_complex_model_are_every_pole():
    fam = _hysteretic()
    m = brakectl.modes(fam, 10.0)
    w = np.linalg.eigvals(fam.state_matrix(10.0))  # numpy
    assert len(m.modes) == len(w)
    got = np.array([x.eigenvalue for x in m.modes])
    assert np.max(np.min(np.abs(got[:, None] - w[None, :]), axis=1)) <= 1e-12 * np.abs(w).max()
    assert len(m.unstable) == int(np.sum(w.real > 0)) > 0
    assert sorted(np.sign([x.frequency_hz for x in m.modes])) == [-1, -1, 1, 1]
    from brakectl.stability.poles.least_stable import least_stable_poles

    with pytest.raises(ValueError, match="least stable poles need real matrices"):
        least_stable_poles(fam, np.array([1.0, 2.0]), 2)
