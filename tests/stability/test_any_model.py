"""Every analysis on a speed family (a model file), against independent references.

References: the brake typed from the model spec (``conftest.spec_matrices``) and its exact
crossings (``reference_crossings``: mpmath Hurwitz polynomial, nothing from brakectl);
eigenvalues of the quadratic pencil from ``scipy.linalg.eigvals(A, B)`` of the companion
linearisation (QZ; brakectl runs QR on ``M^-1``-scaled state matrices); closed forms of a
damped oscillator.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import scipy.linalg
from conftest import TABLE1, spec_matrices
from reference_crossings import reference_crossings
from scipy.optimize import linear_sum_assignment

import brakectl
from brakectl.cli import main


def _split(values):
    """``(M, C0, C1, G, K0)`` of the spec brake: ``C(W) = C0 + C1 / W + W G`` from three
    speeds (the spec's ``C`` is affine in ``1/W`` and ``W``)."""
    M, C1s, K = (np.array(x, dtype=float) for x in spec_matrices(values, 1.0)[::1])
    Cs = [np.array(spec_matrices(values, w)[1], dtype=float) for w in (1.0, 2.0, 4.0)]
    # solve per entry: [1, 1/w, w] @ [C0, C1, G] = C(w)
    V = np.array([[1.0, 1 / w, w] for w in (1.0, 2.0, 4.0)])
    coef = np.linalg.solve(V, np.stack([c.ravel() for c in Cs]))
    C0, C1, G = (c.reshape(2, 2) for c in coef)
    return M, C0, C1, G, K


def n0_family(n0=3000.0):
    """The spec brake with the preload ``N0`` as a named factor (every ``N0`` term of the
    spec is linear in it): base at ``N0 = 0`` plus ``N0`` times the unit-preload terms."""
    M, C0z, C1z, Gz, Kz = _split(dict(TABLE1, N0=0.0))
    _, C0u, C1u, Gu, Ku = _split(dict(TABLE1, N0=1.0))
    return brakectl.SpeedFamily.from_terms(
        {"M": M, "C0": C0z, "C1": C1z, "G": Gz, "K0": Kz},
        {"N0": {"C0": C0u - C0z, "C1": C1u - C1z, "K0": Ku - Kz}}, {"N0": n0},
        dofs=("q1", "q2"), name="spec brake")


def padded(family, extra=2):
    """``family`` plus ``extra`` strongly damped DOFs, uncoupled (the crossings do not
    change), hidden by a random orthogonal congruence ``T^T (.) T``."""
    n = family.n + extra
    Q, _ = np.linalg.qr(np.random.default_rng(4).standard_normal((n, n)))

    def big(a, fill):
        return Q.T @ scipy.linalg.block_diag(a, fill) @ Q

    Z = np.zeros((extra, extra))
    base = {"M": big(family.M, np.eye(extra)), "C0": big(family._base["C0"], 400 * np.eye(extra)),
            "C1": big(family._base["C1"], Z), "G": big(family._base["G"], Z),
            "K0": big(family._base["K0"], 1e6 * np.eye(extra))}
    terms = {f: {k: big(t, Z) for k, t in ts.items()} for f, ts in family.factors.items()}
    return brakectl.SpeedFamily.from_terms(base, terms, dict(family.parameters))


def pencil_poles(family, speed):
    """Eigenvalues of ``lambda^2 M + lambda C + K`` by QZ on the companion pencil."""
    n = family.n
    M, C, K = (np.asarray(x) for x in (family.M, family.C0 + family.C1 / speed
                                       + speed * family.G, family.K0 + speed**2 * family.K2))
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-K, -C]])
    B = scipy.linalg.block_diag(np.eye(n), M)
    return scipy.linalg.eigvals(A, B)


def assert_same_set(got, ref, rtol):
    cost = np.abs(got[:, None] - ref[None, :])
    r, c = linear_sum_assignment(cost)
    assert np.max(cost[r, c]) <= rtol * np.abs(ref).max(), np.max(cost[r, c])


def test_n0_family_is_the_spec_brake():
    """Sanity of the fixture itself: at N0 = 2450 the family's matrices equal the spec's."""
    fam = n0_family().with_value("N0", 2450.0)
    M, C, K = (np.array(x, dtype=float) for x in spec_matrices(dict(TABLE1, N0=2450.0), 7.0))
    np.testing.assert_allclose(fam.K0, K, rtol=1e-12)
    np.testing.assert_allclose(fam.C0 + fam.C1 / 7.0 + 7.0 * fam.G, C, rtol=1e-12, atol=1e-12)


def test_pole_map_of_a_family_against_the_pencil():
    fam = padded(n0_family())
    speeds = np.array([1.0, 6.0, 40.0])
    pm = brakectl.pole_map(fam, speeds)
    assert pm.poles.shape == (3, 8) and pm.model is fam
    for i, s in enumerate(speeds):
        assert_same_set(pm.poles[i], pencil_poles(fam, s), 1e-10)  # achieved ~4e-11


def test_stability_map_over_a_named_factor_against_the_pencil():
    fam = padded(n0_family())
    values, speeds = np.array([2000.0, 3000.0, 4500.0]), np.array([3.0, 6.0, 12.0])
    sm = brakectl.stability_map(fam, "N0", values, speeds)
    assert sm.growth_rate.shape == (3, 3) and sm.unit == "-"
    for i, v in enumerate(values):
        for j, s in enumerate(speeds):
            ref = pencil_poles(fam.with_value("N0", v), s)
            k = np.argmax(ref.real)
            # growth rates near 0 next to |lambda| ~ 1e4: absolute in the largest pole
            assert sm.growth_rate[i, j] == pytest.approx(ref[k].real, abs=1e-9 * abs(ref).max())
            assert sm.frequency_hz[i, j] == pytest.approx(abs(ref[k].imag) / (2 * np.pi),
                                                          rel=1e-9)


def test_stability_map_refuses_an_unknown_factor():
    with pytest.raises(ValueError, match="unknown factor 'mu' of model 'spec brake'; its "
                                         "named factors are: N0"):
        brakectl.stability_map(n0_family(), "mu", [0.1, 0.2], [1.0, 2.0])


def _reference(n0, lo, hi):
    return reference_crossings(dict(TABLE1, N0=n0), "four_contact", lo, hi)


def test_critical_speeds_and_boundary_of_a_2dof_family_match_the_exact_crossings():
    fam = n0_family()
    values = [1500.0, 3000.0, 6000.0]
    b = brakectl.stability_boundary(fam, "N0", values, (0.01, 1e4), progress=False)
    assert b.model is fam and b.unit == "-"
    for v, r in zip(values, b.results, strict=True):
        ref = _reference(v, 0.01, 1e4)
        assert [c.direction for c in r.crossings] == [c.direction for c in ref]
        np.testing.assert_allclose([c.speed for c in r.crossings], [c.speed for c in ref],
                                   rtol=1e-10)  # achieved ~1e-13
    cs = brakectl.critical_speeds(fam.with_value("N0", 6000.0), (0.01, 1e4))
    assert cs.critical_speed == pytest.approx(_reference(6000.0, 0.01, 1e4)[0].speed, rel=1e-10)


def test_boundary_of_a_larger_family_uses_the_scan_and_matches():
    """Four DOF: no Hurwitz count, the certified scan at each value of the factor."""
    fam = padded(n0_family())
    values = [2500.0, 3500.0]
    b = brakectl.stability_boundary(fam, "N0", values, (4.0, 12.0), progress=False)
    for v, r in zip(values, b.results, strict=True):
        assert r.method == "scan"
        ref = _reference(v, 4.0, 12.0)
        assert len(ref) == 1 and [c.direction for c in r.crossings] == [ref[0].direction]
        assert r.crossings[0].speed == pytest.approx(ref[0].speed, rel=1e-9)


def test_modes_of_a_damped_oscillator_in_closed_form():
    """Two uncoupled oscillators ``m x'' + c x' + k x``: ``zeta = c / (2 sqrt(k m))``,
    damped frequency ``sqrt(k/m) sqrt(1 - zeta^2) / 2 pi``; each mode lives on its own DOF."""
    m, c, k = np.array([2.0, 0.5]), np.array([3.0, 0.1]), np.array([800.0, 5000.0])
    fam = brakectl.SpeedFamily.from_terms({"M": np.diag(m), "C0": np.diag(c), "K0": np.diag(k)},
                                          dofs=("pad", "disc"))
    table = brakectl.modes(fam, 3.0)
    zeta = c / (2 * np.sqrt(k * m))
    f = np.sqrt(k / m) * np.sqrt(1 - zeta**2) / (2 * np.pi)
    order = np.argsort(f)
    assert len(table) == 2
    np.testing.assert_allclose(table.frequency_hz, f[order], rtol=1e-12)
    np.testing.assert_allclose(table.damping_ratio, zeta[order], rtol=1e-12)
    np.testing.assert_allclose(table.growth_rate, -(c / (2 * m))[order], rtol=1e-12)
    assert [x.dominant_dof for x in table] == [("pad", "disc")[i] for i in order]
    assert [x.participating for x in table][0][0][1] == pytest.approx(1.0)
    d = table.to_dict()
    assert set(d) == {"speed", "modes"} and d["modes"][0]["dofs"][0]["share"] == 1.0


def test_modes_of_the_padded_brake_find_the_squeal_mode_on_the_brake_dofs():
    fam = padded(n0_family()).with_value("N0", 3000.0)
    table = brakectl.modes(fam, 10.0)  # above the 6.658 rad/s critical speed
    ref = pencil_poles(fam, 10.0)
    grow = ref[(ref.real > 0) & (ref.imag > 0)]
    assert len(table.unstable) == len(grow) == 1
    assert table.unstable[0].eigenvalue == pytest.approx(grow[0], rel=1e-10)
    assert len(table) == 4  # two brake pairs and two damped pairs (or real eigenvalues)


# --- the command line on a model file ----------------------------------------------------


@pytest.fixture
def model_toml(tmp_path):
    fam = n0_family()
    np.savez(tmp_path / "parts.npz", M=fam.M, **{k: fam._base[k] for k in ("C0", "C1", "G",
                                                                           "K0")},
             **{f"d{k}": t for k, t in fam.factors["N0"].items()})
    text = """name = "spec brake"
[parameters]
N0 = 3000.0
[matrices]
M = "parts.npz:M"
C0 = ["parts.npz:C0", { file = "parts.npz:dC0", times = "N0" }]
C1 = ["parts.npz:C1", { file = "parts.npz:dC1", times = "N0" }]
G = "parts.npz:G"
K0 = ["parts.npz:K0", { file = "parts.npz:dK0", times = "N0" }]
"""
    path = tmp_path / "brake.toml"
    path.write_text(text)
    return path


def _json(capsys, argv):
    assert main(argv) == 0
    out, err = capsys.readouterr()
    assert out.count("\n") == 1
    return json.loads(out)


def test_cli_poles_on_a_model_file(model_toml, capsys):
    got = _json(capsys, ["poles", "--model", str(model_toml), "--speed", "5", "--json"])
    assert set(got) == {"speed", "poles"}
    poles = np.array([p["re"] + 1j * p["im"] for p in got["poles"]])
    assert_same_set(poles, pencil_poles(n0_family(), 5.0), 1e-9)  # achieved 4e-10: a close,
    # non-normal pair of modes (|K|/|M| ~ 1e8 against |lambda| ~ 1e4)


def test_cli_critical_speed_on_a_model_file(model_toml, capsys):
    got = _json(capsys, ["critical-speed", "--model", str(model_toml), "--json"])
    assert set(got) == {"critical_speed", "unstable_poles", "crossings", "speed_range",
                        "summary", "speed_independent", "method"}
    assert got["speed_independent"] is False
    ref = _reference(3000.0, 0.01, 1e4)
    assert [c["direction"] for c in got["crossings"]] == [c.direction for c in ref]
    first = next(c.speed for c in ref if c.direction == "destabilising")
    assert got["critical_speed"] == pytest.approx(first, rel=1e-10)
    np.testing.assert_allclose([c["speed"] for c in got["crossings"]], [c.speed for c in ref],
                               rtol=1e-10)


def test_cli_boundary_over_a_named_factor(model_toml, capsys, tmp_path):
    got = _json(capsys, ["boundary", "--model", str(model_toml), "--vary", "N0=2000:4000:3",
                         "--json"])
    assert got["name"] == "N0" and len(got["boundaries"]) == 1
    (b,) = got["boundaries"]
    assert b["alpha"] is None and [p["value"] for p in b["points"]] == [2000.0, 3000.0, 4000.0]
    for p in b["points"]:
        ref = _reference(p["value"], 0.01, 1e4)
        np.testing.assert_allclose([c["speed"] for c in p["crossings"]],
                                   [c.speed for c in ref], rtol=1e-10)
    csv_path = tmp_path / "b.csv"
    assert main(["boundary", "--model", str(model_toml), "--vary", "N0=2000:4000:3", "--csv",
                 str(csv_path)]) == 0
    assert csv_path.read_text().splitlines()[0].startswith("N0,branch,speed_rad_s")


@pytest.mark.parametrize("argv, match", [
    (["boundary", "--vary", "mu=0.1:0.2:3"], "unknown factor 'mu'"),
    (["boundary", "--vary", "N0=1:2:3", "--alpha", "30deg"], "--alpha is a parameter of the"),
    (["poles", "--speed", "5", "--alpha", "30deg"], "--alpha is a parameter of the"),
    (["critical-speed", "--preset", "paper"], "not allowed with argument --model"),
], ids=["unknown-factor", "boundary-alpha", "poles-alpha", "with-preset"])
def test_cli_model_refusals(model_toml, capsys, argv, match):
    assert main([argv[0], "--model", str(model_toml), *argv[1:]]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and match in err


def test_report_of_a_model_file(model_toml, tmp_path, capsys):
    out = tmp_path / "rep"
    assert main(["report", "--model", str(model_toml), "--quick", "--range", "1:30",
                 "--out", str(out)]) == 0
    html = (out / "report.html").read_text(encoding="utf-8")
    ref = _reference(3000.0, 1.0, 30.0)[0]
    assert f"{ref.speed:.10g}" in html  # the certified critical speed is in the report
    # time responses, Floquet stability, paper claims
    assert html.count("Does not apply to this model") == 3
    assert "Least stable modes" in html and "Stability map (speed x N0)" in html
    assert math.isfinite(ref.speed)
