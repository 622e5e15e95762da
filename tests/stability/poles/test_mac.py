"""Modal assurance criterion (``brakectl.mac``), the ``mac`` command, and pole maps that
follow modes by shape through a frequency crossing.

References: the MAC's closed form on hand-made shapes (orthogonal, scaled and phase-rotated
copies, a 2x2 table worked out by hand); for the command, the MAC written out with
``np.vdot`` on eigenvectors from ``numpy.linalg.eig`` of the state matrix; for the
crossing, a 2-DOF model with ``M = I``, ``C = c I`` and a symmetric ``K(s)``, whose poles
``lambda = -c/2 +- i sqrt(kappa - c^2/4)`` over the eigenvalues ``kappa`` of ``K(s)`` (closed
form) and whose mode shapes are ``K(s)``'s eigenvectors (known: a fixed rotation of the unit
vectors when uncoupled).
"""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

import brakectl
from brakectl.cli import main


def _unitary(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    q, _ = np.linalg.qr(rng.standard_normal((n, n)) + 1j * rng.standard_normal((n, n)))
    return q


# -- the criterion ---------------------------------------------------------------------------

def test_orthogonal_shapes_give_zero_and_copies_give_one():
    q = _unitary(6, 1)  # orthonormal complex columns: MAC = identity
    np.testing.assert_allclose(brakectl.mac(q, q).matrix, np.eye(6), atol=1e-15)
    factors = np.array([2.0, -0.5, 3j, 1 - 1j, 1e-6, np.exp(0.7j) * 40])  # scale and phase
    t = brakectl.mac(q, q * factors)
    np.testing.assert_allclose(np.diag(t.matrix), 1.0, rtol=1e-14)
    np.testing.assert_allclose(t.matrix - np.diag(np.diag(t.matrix)), 0.0, atol=1e-15)


def test_two_by_two_by_hand():
    # a1 = (1, 0), a2 = (1, 1); b1 = (1, i), b2 = (0, 1):
    # a1^H b1 = 1 -> 1 / (1 * 2); a1^H b2 = 0; a2^H b1 = 1 + i -> 2 / (2 * 2); a2^H b2 = 1 -> 1/2
    a = np.array([[1, 1], [0, 1]], dtype=complex)
    b = np.array([[1, 0], [1j, 1]])
    np.testing.assert_allclose(brakectl.mac(a, b).matrix, [[0.5, 0.0], [0.5, 0.5]], atol=1e-16)
    # one vector each (moved from the boundary tests): cos^2 45 deg
    x, y = np.array([1.0, 0.0]), np.array([1.0, 1.0])
    assert brakectl.mac(x, y).matrix[0, 0] == pytest.approx(0.5, rel=1e-15)


def test_symmetric_and_invariant_under_a_common_unitary():
    rng = np.random.default_rng(2)
    a = rng.standard_normal((5, 3)) + 1j * rng.standard_normal((5, 3))
    b = rng.standard_normal((5, 4)) + 1j * rng.standard_normal((5, 4))
    ab, ba = brakectl.mac(a, b).matrix, brakectl.mac(b, a).matrix
    np.testing.assert_allclose(ab, ba.T, rtol=1e-14)
    assert ab.shape == (3, 4) and np.all((ab >= 0) & (ab <= 1))
    u = _unitary(5, 3)  # inner products unchanged
    np.testing.assert_allclose(brakectl.mac(u @ a, u @ b).matrix, ab, rtol=1e-12)
    # the definition, entry by entry
    ref = [[abs(np.vdot(a[:, i], b[:, j])) ** 2 / (np.vdot(a[:, i], a[:, i]).real
                                                  * np.vdot(b[:, j], b[:, j]).real)
            for j in range(4)] for i in range(3)]
    np.testing.assert_allclose(ab, ref, rtol=1e-13)


def test_pairs_undo_a_permutation_of_the_modes():
    model = brakectl.load_model("disk_brake100")
    modes = brakectl.modes(model, 6.0)
    shapes = np.column_stack([m.shape for m in modes])
    rng = np.random.default_rng(4)
    perm = rng.permutation(shapes.shape[1])
    phase = np.exp(2j * np.pi * rng.random(perm.size)) * (1 + rng.random(perm.size))
    t = brakectl.mac(modes, shapes[:, perm] * phase)  # a Modes and an array
    assert [j for _, j, _ in t.pairs] == np.argsort(perm).tolist()  # column of each mode
    assert min(m for _, _, m in t.pairs) == pytest.approx(1.0, rel=1e-12)
    np.testing.assert_array_equal(t.frequency_hz_a, modes.frequency_hz)
    assert np.isnan(t.frequency_hz_b).all() and t.speed_a == 6.0 and t.speed_b is None


def test_dict_csv_and_plot(tmp_path):
    a = np.array([[1, 1], [0, 1]], dtype=complex)
    b = np.array([[1, 0], [1j, 1]])
    t = brakectl.mac(a, b)
    d = json.loads(json.dumps(t.to_dict()))
    np.testing.assert_allclose(d["mac"], [[0.5, 0.0], [0.5, 0.5]], atol=1e-15)
    assert d["modes_a"][0] == {"frequency_hz": None, "damping_ratio": None}
    # best total MAC: (a1, b1) + (a2, b2) = 1.0 (the other assignment: 0 + 0.5)
    assert [(p["a"], p["b"]) for p in d["pairs"]] == [(0, 0), (1, 1)]
    path = tmp_path / "mac.csv"
    t.to_csv(path)
    raw = path.read_bytes()
    assert b"\r" not in raw
    rows = list(csv.DictReader(raw.decode("utf-8").splitlines()))
    assert list(rows[0]) == ["mode_a", "frequency_a_hz", "damping_ratio_a", "mode_b",
                             "frequency_b_hz", "damping_ratio_b", "mac", "paired"]
    assert len(rows) == 4 and sum(int(r["paired"]) for r in rows) == 2
    assert float(rows[2]["mac"]) == pytest.approx(0.5, rel=1e-15) and rows[2]["mode_a"] == "1"
    import matplotlib
    matplotlib.use("Agg")
    ax = t.plot()
    assert sorted(x.get_text() for x in ax.texts) == ["0.00", "0.50", "0.50", "0.50"]
    assert len(ax.patches) == 2  # the two pairs outlined
    import matplotlib.pyplot as plt
    plt.close(ax.figure)


@pytest.mark.parametrize(("a", "b", "match"), [
    (np.ones((3, 2)), np.ones((4, 2)), "different lengths: 3 and 4"),
    (np.ones((3, 0)), np.ones((3, 2)), "non-empty"),
    (np.array([[1.0, 0.0], [1.0, 0.0]]), np.ones((2, 1)), "shape 1 of the first set is zero"),
    (np.ones(3), np.array([1.0, np.nan, 0.0]), "second set .* non-finite"),
])
def test_bad_shapes_are_one_line_errors(a, b, match):
    with pytest.raises(ValueError, match=match) as err:
        brakectl.mac(a, b)
    assert "\n" not in str(err.value)


def test_mismatched_models_are_one_line_errors():
    with pytest.raises(ValueError, match="different lengths: 2 and 100"):
        brakectl.mac(brakectl.modes(brakectl.preset("paper"), 5.0),
                     brakectl.modes(brakectl.load_model("disk_brake100"), 5.0))


# -- the command -------------------------------------------------------------------------------

def _run(capsys, argv):
    rc = main([str(x) for x in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def _reference_shapes(model, speed):
    """Displacement parts of the eigenvectors with Im > 0, by frequency (numpy.linalg.eig)."""
    fam = brakectl.as_family(model)
    w, x = np.linalg.eig(fam.state_matrix(speed))
    keep = np.flatnonzero(w.imag > 0)
    keep = keep[np.argsort(w.imag[keep])]
    return w[keep], x[: fam.n, keep]


def test_cli_json_against_numpy_eigenvectors(capsys, tmp_path):
    rc, out, err = _run(capsys, ["mac", "--speeds", "5,8", "--json",
                                 "--csv", tmp_path / "m.csv"])
    assert rc == 0 and f"wrote {tmp_path / 'm.csv'}" in err
    d = json.loads(out)
    wa, xa = _reference_shapes(brakectl.preset("paper"), 5.0)
    wb, xb = _reference_shapes(brakectl.preset("paper"), 8.0)
    ref = [[abs(np.vdot(xa[:, i], xb[:, j])) ** 2
            / (np.vdot(xa[:, i], xa[:, i]).real * np.vdot(xb[:, j], xb[:, j]).real)
            for j in range(xb.shape[1])] for i in range(xa.shape[1])]
    np.testing.assert_allclose(d["mac"], ref, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose([m["frequency_hz"] for m in d["modes_a"]],
                               wa.imag / (2 * math.pi), rtol=1e-12)
    assert d["speed_a"] == 5.0 and d["speed_b"] == 8.0
    assert len((tmp_path / "m.csv").read_text().splitlines()) == 1 + len(ref) * len(ref[0])


def test_cli_text_and_errors(capsys):
    rc, out, _ = _run(capsys, ["mac", "--speeds", "5,8"])
    assert rc == 0 and "MAC of the modes of the four-contact brake at 5 and 8 rad/s" in out
    for argv, text in ((["mac", "--speeds", "5"], "is not two speeds A,B"),
                       (["mac", "--speeds", "5,0"], "speed = 0 rad/s is not > 0"),
                       (["mac", "--speeds", "5,8", "--set", "nope=1"], "nope")):
        rc, out, err = _run(capsys, argv)
        assert rc == 2 and out == "" and text in err and err.count("\n") == 1


# -- pole maps through a frequency crossing ----------------------------------------------------

F1, F2 = 100.0, 110.0  # Hz at speed 0
C = 2.0  # damping (1/s), the same for both modes: their poles meet at the crossing
CROSS = 10.05  # rad/s, between grid points
ROTATION = 0.5  # rad: the modes are not the coordinate directions


def _crossing_model(coupling: float, extra: int = 0):
    """Two modes whose stiffnesses ``W1^2 + k s`` and ``W2^2 - k s`` cross at ``CROSS``,
    coupled by ``coupling`` (off-diagonal stiffness), in coordinates rotated by
    ``ROTATION``, plus ``extra`` uncoupled modes far above (300, 400, ... Hz); returns the
    family, the rotation ``Q`` (mode shape ``i``: ``Q[:, i]`` when uncoupled) and the
    unrotated ``K0``, ``K1`` of the crossing pair."""
    w1, w2 = 2 * math.pi * F1, 2 * math.pi * F2
    k = (w2**2 - w1**2) / (2 * CROSS)
    c, s = math.cos(ROTATION), math.sin(ROTATION)
    n = 2 + extra
    q = np.eye(n)
    q[:2, :2] = [[c, -s], [s, c]]
    k0 = np.diag([w1**2, w2**2] + [(2 * math.pi * (300 + 100 * i)) ** 2 for i in range(extra)])
    k0[0, 1] = k0[1, 0] = coupling
    k1 = np.diag([k, -k] + [0.0] * extra)
    z = np.zeros((n, n))
    fam = brakectl.SpeedFamily(M=np.eye(n), C0=C * np.eye(n), C1=z, G=z, K0=q @ k0 @ q.T,
                               K1=q @ k1 @ q.T, K2=z)
    return fam, q[:, :2], (k0[:2, :2], k1[:2, :2])


def _closed_form_poles(k0, k1, speeds):
    """Upper poles of each branch: the eigenvalues ``kappa`` of ``K(s)`` (rotation-free
    form), ``lambda = -C/2 + i sqrt(kappa - C^2/4)``; uncoupled: ``kappa_i = K_ii(s)``."""
    out = []
    for s in speeds:
        kk = k0 + s * k1
        kappa = np.diag(kk) if kk[0, 1] == 0 else np.linalg.eigvalsh(kk)  # ascending
        out.append(-C / 2 + 1j * np.sqrt(kappa - C**2 / 4))
    return np.array(out)


SPEEDS = np.linspace(1.0, 20.0, 40)


@pytest.mark.parametrize("extra", [0, 3])  # 4 poles (enumerated), 10 (assignment problems)
def test_uncoupled_crossing_followed_by_shape(extra):
    fam, q, (k0, k1) = _crossing_model(0.0, extra)
    ref = _closed_form_poles(k0, k1, SPEEDS)  # column i: the mode of shape q[:, i]
    assert ref[0, 0].imag < ref[0, 1].imag and ref[-1, 0].imag > ref[-1, 1].imag  # crossing
    pm = brakectl.pole_map(fam, SPEEDS)
    upper = pm.poles[:, pm.poles[0].imag > 0]
    upper = upper[:, np.argsort(upper[0].imag)][:, :2]
    np.testing.assert_allclose(upper, ref, rtol=1e-12)  # each column follows its mode
    # distance alone joins the lower pole to the lower pole: the branches swap
    by_distance = brakectl.track_branches(fam.poles(SPEEDS))
    up = by_distance[:, by_distance[0].imag > 0]
    up = up[:, np.argsort(up[0].imag)][:, :2]
    assert np.abs(up - ref).max() > 1.0
    np.testing.assert_allclose(np.sort(up.imag, axis=1), np.sort(ref.imag, axis=1), rtol=1e-12)
    # the followed branch keeps its shape: MAC with the known shape q[:, 0] stays 1
    for s, lam in zip(SPEEDS[::7], upper[::7, 0], strict=True):
        w, x = np.linalg.eig(fam.state_matrix(s))
        shape = x[: fam.n, np.argmin(abs(w - lam))]
        assert brakectl.mac(shape, q[:, 0]).matrix[0, 0] == pytest.approx(1.0, abs=1e-9)


def test_weakly_coupled_veering_keeps_its_branches():
    # the coupling opens a gap: the branches veer (never cross) and exchange shapes over
    # about 2 rad/s, several grid steps, so neighbouring shapes stay alike along a branch
    w1, w2 = 2 * math.pi * F1, 2 * math.pi * F2
    k = (w2**2 - w1**2) / (2 * CROSS)
    fam, q, (k0, k1) = _crossing_model(1.0 * k)
    ref = _closed_form_poles(k0, k1, SPEEDS)  # lower and upper branch (eigvalsh order)
    pm = brakectl.pole_map(fam, SPEEDS)
    upper = pm.poles[:, pm.poles[0].imag > 0]
    upper = upper[:, np.argsort(upper[0].imag)]
    np.testing.assert_allclose(upper, ref, rtol=1e-12)
    # the lower branch's shape turns from mode 1's to mode 2's across the veering
    w, x = np.linalg.eig(fam.state_matrix(SPEEDS[-1]))
    shape = x[:2, np.argmin(abs(w - upper[-1, 0]))]
    assert brakectl.mac(shape, q[:, 1]).matrix[0, 0] > 0.99


def test_shapes_of_a_second_order_family_are_its_state_eigenvectors():
    """The shapes ``pole_map`` compares come, for a second-order family, from the ``n x n``
    quadratic (``pole_map._eigenvectors``). References: ``numpy.linalg.eig`` of the state
    matrix (LAPACK's QR algorithm, no inverse iteration), and the same inverse iteration
    written on the ``2n x 2n`` state matrix (the path of a first-order family). Measured on
    ``disk_brake100`` at 13 rad/s, its 20 least stable modes and its largest pole: 1 - MAC
    up to 5.9e-6 against numpy (poles 1.4e-4 apart, next to an exceptional point: the shift
    offset over that gap) and 7e-16 against the state-matrix iteration."""
    from brakectl.models.state_family import first_order
    from brakectl.stability.poles.pole_map import _eigenvectors

    fam = brakectl.load_model("disk_brake100").dense()
    speeds = np.array([7.0, 13.0])
    poles = fam.poles(speeds)
    key = np.where(poles[1].imag >= 0, poles[1].real, -np.inf)
    cols = np.r_[np.argsort(-key)[:20], np.argmax(np.abs(poles[1]))]
    x = _eigenvectors(fam, speeds, poles)(1, cols)
    w, vectors = np.linalg.eig(fam.state_matrix(speeds[1]))
    ref = vectors[:, [np.argmin(abs(w - p)) for p in poles[1][cols]]]
    by_state = _eigenvectors(first_order(fam), speeds, poles)(1, cols)
    assert x.shape == (2 * fam.n, cols.size)
    assert np.max(1 - np.diag(brakectl.mac(x, ref).matrix)) < 1e-5
    assert np.max(1 - np.diag(brakectl.mac(x, by_state).matrix)) < 1e-12


def test_least_stable_map_and_campbell_diagram_follow_the_crossing_modes():
    """The ``modes=k`` path (subspace method, then :func:`track_branches` with shapes) and
    the Campbell diagram drawn from it keep each crossing mode on its own curve. Model: the
    uncoupled crossing pair plus three extra modes damped 5x harder (``C0 = diag(C, C, 10,
    10, 10)``: the rotation only mixes the pair, whose block is ``C I``), so the pair is
    the 2 least stable modes; reference: the closed-form poles of each mode (above), the
    Campbell curves compared with ``Im / 2 pi`` of those."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    base, q, (k0, k1) = _crossing_model(0.0, extra=3)
    fam = brakectl.SpeedFamily(M=base.M, C0=np.diag([C, C, 10.0, 10.0, 10.0]), C1=base.C1,
                               G=base.G, K0=base.K0, K1=base.K1, K2=base.K2)
    ref = _closed_form_poles(k0, k1, SPEEDS)  # column i: the mode of shape q[:, i]
    pm = brakectl.pole_map(fam, SPEEDS, modes=2)
    got = pm.poles[:, np.argsort(pm.poles[0].imag)]
    np.testing.assert_allclose(got, ref, rtol=1e-12)
    # distance alone swaps the two at the crossing (the check that the case is a real one)
    by_distance = brakectl.track_branches(pm.poles)
    by_distance = by_distance[:, np.argsort(by_distance[0].imag)]
    assert np.abs(by_distance - ref).max() > 1.0
    axes = pm.plot_campbell(count=2)
    curves = [np.asarray(ln.get_ydata(), float) for ln in axes[0].get_lines()
              if np.isfinite(np.asarray(ln.get_ydata(), float)).all()]  # the thin lines
    assert len(curves) == 2
    for f in curves:  # each curve is one mode's closed-form frequency over every speed
        err = min(np.abs(f - ref[:, i].imag / (2 * math.pi)).max() for i in range(2))
        assert err < 1e-9 * F2
    plt.close(axes[0].figure)


def test_a_real_pole_leaving_does_not_take_the_continuing_modes_pole():
    """Where a real pole leaves the ``k`` least stable and a mode enters, the least total
    distance can join the leaving pole to the continuing mode's pole (seen on
    ``disk_brake100`` at 10.6 rad/s of the geometric grid 1..100, MAC 0.03 along that join
    against 0.9999 along the other). Closed form: three decoupled coordinates (``M = I``,
    diagonal ``C``, ``K0 + s K1``, rotated by a fixed orthogonal ``Q``), so each pole is the
    root of ``lambda^2 + c lambda + k(s) = 0`` and each shape a column of ``Q``: a real pole
    R (``c = 10``) at -0.1 then -0.2 1/s, a mode P at -0.13 + 0.32i then -0.13 + 0.33i, a mode
    E fixed at -0.145 + 0.495i. R, P(2) and E lie on one line, so joining R to P(2) and P(1)
    to E is 4e-5 shorter than the right joins; ``modes=2`` is {R, P} at 1 rad/s and {P, E} at 2."""
    q, _ = np.linalg.qr(np.random.default_rng(7).standard_normal((3, 3)))
    c = np.array([10.0, 0.26, 0.29])
    # R: lambda(1) = -0.1, lambda(2) = -0.2 -> k = -lambda^2 - c lambda = 0.99, 1.96
    # P: omega(1) = 0.32, omega(2) = 0.33 -> k = omega^2 + c^2/4; E: omega = 0.495
    k_at1 = np.array([0.99, 0.32**2 + 0.13**2, 0.495**2 + 0.145**2])
    k_at2 = np.array([1.96, 0.33**2 + 0.13**2, k_at1[2]])
    k1 = k_at2 - k_at1
    z = np.zeros((3, 3))
    fam = brakectl.SpeedFamily(M=np.eye(3), C0=q @ np.diag(c) @ q.T, C1=z, G=z,
                               K0=q @ np.diag(k_at1 - k1) @ q.T, K1=q @ np.diag(k1) @ q.T,
                               K2=z)
    r1, p1, p2, e = -0.1, -0.13 + 0.32j, -0.13 + 0.33j, -0.145 + 0.495j
    wrong = abs(r1 - p2) + abs(p1 - e)
    assert wrong < abs(p1 - p2) + abs(r1 - e) - 3e-5  # the case is a real one
    pm = brakectl.pole_map(fam, [1.0, 2.0], modes=2)
    p_col = int(np.argmin(abs(pm.poles[0] - p1)))
    np.testing.assert_allclose(pm.poles[:, p_col], [p1, p2], rtol=1e-12)
    np.testing.assert_allclose(pm.poles[:, 1 - p_col], [r1, e], rtol=1e-12)


def test_real_poles_keep_their_branches_when_one_leaves_and_one_enters():
    """On the real line the least total distance ties or beats shifting a chain of real poles
    by one column when one leaves the ``k`` and another enters (seen on ``disk_brake100`` at
    34.5 rad/s of the geometric grid 1..100: MAC 0 along a join, 1.0 for the pole 1e-5
    away). Closed form: four decoupled overdamped coordinates (``M = I``, ``c = 10``,
    ``K0 + s K1``, rotated by a fixed orthogonal ``Q``): the slow root of
    ``lambda^2 + 10 lambda + k(s) = 0`` goes R1 -0.1 -> -0.5, R2 -0.2 -> -0.199,
    R3 -0.3 -> -0.299, E -0.6 -> -0.34 from 1 to 2 rad/s; ``modes=3`` is {R1, R2, R3}, then
    {R2, R3, E}. The chain R1 -> R2, R2 -> R3, R3 -> E is 4e-3 shorter than the right joins."""
    q, _ = np.linalg.qr(np.random.default_rng(8).standard_normal((4, 4)))
    at1 = np.array([-0.1, -0.2, -0.3, -0.6])
    at2 = np.array([-0.5, -0.199, -0.299, -0.34])
    k_at1, k_at2 = -at1**2 - 10 * at1, -at2**2 - 10 * at2  # k = -lambda^2 - c lambda
    k1 = k_at2 - k_at1
    z = np.zeros((4, 4))
    fam = brakectl.SpeedFamily(M=np.eye(4), C0=10 * np.eye(4), C1=z, G=z,
                               K0=q @ np.diag(k_at1 - k1) @ q.T, K1=q @ np.diag(k1) @ q.T,
                               K2=z)
    chain = abs(at1[0] - at2[1]) + abs(at1[1] - at2[2]) + abs(at1[2] - at2[3])
    right = abs(at1[0] - at2[3]) + abs(at1[1] - at2[1]) + abs(at1[2] - at2[2])
    assert chain < right - 3e-3  # the case is a real one
    pm = brakectl.pole_map(fam, [1.0, 2.0], modes=3)
    order = np.argsort(-pm.poles[0].real)  # columns of R1, R2, R3
    np.testing.assert_allclose(pm.poles[:, order].real, [at1[:3], at2[[3, 1, 2]]],
                               rtol=1e-10)
    np.testing.assert_allclose(pm.poles.imag, 0.0, atol=1e-12)
