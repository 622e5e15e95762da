"""One model stored dense, sparse and mixed: every analysis and command gives the same answer.

The model is a small FE-like brake written here: 4 DOF, a friction term that makes the
stiffness non-symmetric (named factor ``friction``), Rayleigh damping and a ``1/speed``
friction-direction damping term (both scaled by the named factor ``damping``), a small
gyroscopic matrix. It is stored three ways: every matrix a dense ``.npy``; every matrix a
MatrixMarket ``.mtx`` (scipy.io.mmwrite; sparse in the family); mixed (the mass matrix in a
``.mtx``, the friction term a sparse matrix inside a ``.mat`` file, the rest ``.npy``).

References: the dense-stored run (the answers must agree to rounding, since only the storage
differs); independently of brakectl, ``numpy.linalg.eigvals`` of the first-order state matrix
assembled here from the arrays written to the files (at a crossing it has an eigenvalue on
the imaginary axis at the crossing's frequency, and every pole of ``poles`` is one of its
eigenvalues).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import scipy.io
import scipy.sparse as sp

import brakectl
from brakectl.cli import main

STORAGES = ("dense", "sparse", "mixed")
RANGE = (0.1, 100.0)

M = np.array([[2.0, 0.2, 0, 0], [0.2, 1.5, 0, 0], [0, 0, 1.0, 0.1], [0, 0, 0.1, 1.2]])
K = np.array([[4000.0, -1000, 0, 0], [-1000, 3000, -500, 0], [0, -500, 5000, -800],
              [0, 0, -800, 4500]])
KF = 5 * (np.array([[0, 300.0, 0, 0], [-300, 0, 200, 0], [0, -200, 0, 150], [0, 0, -150, 0]])
          + np.diag([50.0, 0, 0, 0]))
CD = 0.001 * K + 0.5 * M
C1 = 10 * np.diag([8.0, 4.0, 2.0, 6.0])
G = 0.01 * np.array([[0, 0.5, 0, 0], [-0.5, 0, 0, 0], [0, 0, 0, 0.3], [0, 0, -0.3, 0]])
ARRAYS = {"m": M, "k": K, "kf": KF, "cd": CD, "c1": C1, "g": G}


def reference_state_matrix(speed, friction=1.0, damping=1.0):
    """``[[0, I], [-M^-1 K, -M^-1 C]]`` from the arrays written to the files (no brakectl)."""
    n = len(M)
    Kt = K + friction * KF
    Ct = damping * (CD + C1 / speed) + speed * G
    Minv = np.linalg.inv(M)
    return np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ Kt, -Minv @ Ct]])


def write_model(folder, storage):
    """The model's TOML file in ``folder``, its matrices stored as ``storage`` says."""
    folder.mkdir()
    refs = {}
    for name, a in ARRAYS.items():
        if storage == "sparse" or (storage == "mixed" and name == "m"):
            scipy.io.mmwrite(folder / f"{name}.mtx", sp.coo_matrix(a))
            refs[name] = f"{name}.mtx"
        elif storage == "mixed" and name == "kf":
            scipy.io.savemat(folder / "parts.mat", {"KF": sp.csc_matrix(a)})
            refs[name] = "parts.mat:KF"
        else:
            np.save(folder / f"{name}.npy", a)
            refs[name] = f"{name}.npy"
    path = folder / "model.toml"
    path.write_text(f"""name = "toy4"
[parameters]
friction = 1.0
damping = 1.0
[matrices]
M = "{refs['m']}"
C0 = {{ file = "{refs['cd']}", times = "damping" }}
C1 = {{ file = "{refs['c1']}", times = "damping" }}
G = "{refs['g']}"
K0 = ["{refs['k']}", {{ file = "{refs['kf']}", times = "friction" }}]
""")
    return path


@pytest.fixture(scope="module")
def paths(tmp_path_factory):
    root = tmp_path_factory.mktemp("stored")
    return {s: write_model(root / s, s) for s in STORAGES}


@pytest.fixture(scope="module")
def models(paths):
    return {s: brakectl.load_model(p) for s, p in paths.items()}


def test_the_three_files_store_what_they_say(models):
    assert not models["dense"].is_sparse
    assert all(sp.issparse(getattr(models["sparse"], k)) for k in ("M", "K0", "C1"))
    mixed = models["mixed"]
    assert sp.issparse(mixed.M) and sp.issparse(mixed.factors["friction"]["K0"])
    assert not sp.issparse(mixed.C1)


def close(a, b, rtol=1e-12):
    a, b = np.asarray(a, dtype=complex), np.asarray(b, dtype=complex)
    assert a.shape == b.shape
    scale = max(np.abs(b).max(), 1e-300)
    assert np.abs(a - b).max() <= rtol * scale, np.abs(a - b).max() / scale


def sorted_poles(p):
    return np.array(sorted(np.round(p, 6), key=lambda z: (z.real, z.imag)))


def crossing_values(cs):
    """Every number of a :class:`CriticalSpeeds`: per crossing speed, frequency, slope."""
    return np.array([[c.speed, c.frequency_hz, c.growth_slope] for c in cs.crossings]).ravel()


def reference_crossing(lo, hi, **factors):
    """The speed in ``lo..hi`` where the largest growth rate of the reference state matrix
    changes sign (brentq on numpy eigenvalues), and its frequency (Hz)."""
    from scipy.optimize import brentq

    def growth(s):
        return np.linalg.eigvals(reference_state_matrix(s, **factors)).real.max()

    s = brentq(growth, lo, hi, xtol=1e-14, rtol=1e-15)
    lam = np.linalg.eigvals(reference_state_matrix(s, **factors))
    return s, abs(lam[np.argmax(lam.real)].imag) / (2 * math.pi)


ANALYSES = {
    "poles": lambda m: m.poles([0.5, 10.0, 80.0]),
    "pole_map": lambda m: brakectl.pole_map(m, [0.5, 10.0, 80.0]).poles,
    "pole_map modes": lambda m: brakectl.pole_map(m, [0.5, 10.0], modes=2).poles,
    "critical_speeds": lambda m: crossing_values(brakectl.critical_speeds(m, RANGE)),
    "critical_speeds scan": lambda m: crossing_values(
        brakectl.critical_speeds(m, RANGE, method="scan")),
    "critical_speeds band": lambda m: crossing_values(
        brakectl.critical_speeds(m, RANGE, frequency_band=(5.0, 10.0))),
    "stability_boundary": lambda m: np.concatenate([crossing_values(r) for r in
        brakectl.stability_boundary(m, "friction", [0.8, 1.0, 1.2], RANGE).results]),
    "stability_map": lambda m: brakectl.stability_map(
        m, "damping", [0.5, 1.0, 2.0], [1.0, 10.0, 50.0]).growth_rate,
    "modes": lambda m: [(x.frequency_hz, x.growth_rate, x.damping_ratio)
                        for x in brakectl.modes(m, 10.0)],
    "sensitivity": lambda m: [(c.speed, *c.gradient.values(), *c.frequency_gradient.values())
                              for c in brakectl.sensitivity(m, RANGE).crossings],
    "closed_loop": lambda m: crossing_values(brakectl.critical_speeds(
        brakectl.closed_loop(m, 20.0 * np.eye(1), sensors=["q1_dot"], actuators=["u1"],
                             B=np.eye(4)[:, :1], actuator_lag=1e-3), RANGE)),
    "closed_loop static": lambda m: crossing_values(brakectl.critical_speeds(
        brakectl.closed_loop(m, 20.0 * np.eye(1), sensors=["q1_dot"], actuators=["u1"],
                             B=np.eye(4)[:, :1]), RANGE)),
}


@pytest.mark.parametrize("analysis", ANALYSES)
def test_every_analysis_gives_the_dense_answer_on_sparse_and_mixed_storage(models, analysis):
    """Only the storage differs, so the answers agree to rounding (today: bit for bit).
    ``worst_case`` and ``optimize`` are compared through their commands' JSON below (every
    number of the result), to run each once per storage."""
    run = ANALYSES[analysis]
    ref = np.asarray(run(models["dense"]), dtype=complex)
    assert ref.size
    for storage in ("sparse", "mixed"):
        close(run(models[storage]), ref, rtol=1e-12)


def test_the_crossing_is_where_numpy_puts_an_eigenvalue_on_the_axis(models):
    """Independent of brakectl: the crossing against brentq on numpy eigenvalues of the
    state matrix assembled here; and every pole against numpy's eigenvalues."""
    s_ref, f_ref = reference_crossing(5.0, 10.0)
    for m in models.values():
        (c,) = brakectl.critical_speeds(m, RANGE).crossings
        assert c.direction == "destabilising"
        assert abs(c.speed - s_ref) <= 1e-9 * s_ref
        assert abs(c.frequency_hz - f_ref) <= 1e-9 * f_ref
        for s in (0.5, 10.0, 80.0):
            ref = np.linalg.eigvals(reference_state_matrix(s))
            close(sorted_poles(m.poles(s)), sorted_poles(ref), rtol=1e-9)


def test_sensitivity_and_worst_case_against_numpy_crossings(models):
    """The friction derivative of the crossing speed against a Richardson-extrapolated
    central difference of the numpy crossing (steps 2e-4 and 1e-4: error ~ h^4, 3e-11
    relative here; a plain central difference at 1e-4 is 2e-6 off); the worst case in
    friction 0.9..1.1 against the numpy crossing at its upper end (where it is lowest, the
    crossing speed falling with friction)."""
    def central(h):
        return (reference_crossing(4.0, 12.0, friction=1 + h)[0]
                - reference_crossing(4.0, 12.0, friction=1 - h)[0]) / (2 * h)

    fd = (4 * central(1e-4) - central(2e-4)) / 3
    worst, _ = reference_crossing(2.0, 6.0, friction=1.1)
    for m in (models["sparse"], models["mixed"]):
        (c,) = brakectl.sensitivity(m, RANGE).crossings
        assert abs(c.gradient["friction"] - fd) <= 1e-9 * abs(fd)
    got = brakectl.worst_case(models["sparse"], {"friction": (0.9, 1.1)}, RANGE)
    assert got.values == {"friction": 1.1}
    assert abs(got.speed - worst) <= 1e-9 * worst


COMMANDS = {
    "poles": ["poles", "--speed", "10"],
    "critical-speed": ["critical-speed", "--range", "0.1:100"],
    "critical-speed band": ["critical-speed", "--range", "0.1:100", "--band", "5:10"],
    "boundary": ["boundary", "--vary", "friction=0.8:1.2:3", "--range", "0.1:100"],
    "sensitivity": ["sensitivity", "--range", "0.1:100"],
    "worst-case": ["worst-case", "--bound", "friction=0.9:1.1", "--range", "0.1:100"],
    "optimize": ["optimize", "--vary", "damping=1:3", "--range", "0.1:100"],
}


def run_cli(argv, capsys):
    status = main(argv)
    out, err = capsys.readouterr()
    assert (status, err) == (0, ""), err
    return out


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_prints_the_dense_json_on_sparse_and_mixed_storage(paths, capsys,
                                                                        command):
    argv = COMMANDS[command]
    out = {s: json.loads(run_cli([*argv, "--model", str(paths[s]), "--json"], capsys))
           for s in STORAGES}
    assert out["sparse"] == out["dense"]
    assert out["mixed"] == out["dense"]


def test_report_of_a_sparse_and_a_mixed_model_says_what_the_dense_one_says(models,
                                                                          monkeypatch):
    """Every table and paragraph of the report (the figures are not drawn: they only draw
    these results), but for the storage column of the model's table."""
    from brakectl.report import build
    from brakectl.report.document import Table
    from brakectl.report.sections import brake, common, family

    for module in (brake, common, family):  # every section module that draws
        monkeypatch.setattr(module, "figure", lambda draw, width, height, caption: None)
    settings = build.ReportSettings(speed_range=RANGE, locus_speeds=(0.5, 50.0, 12),
                                    map_speeds=(1.0, 30.0, 8), map_mu=(0.05, 0.8, 5),
                                    boundary_points=3)

    def text(model):
        """The blocks' text, the storage column aside (returned on its own)."""
        doc = build.report_document(model, settings, source="toy4", progress=False)
        out, storage = [], None
        for block in (b for sec in doc.sections for b in sec.blocks if b is not None):
            if isinstance(block, Table) and "storage" in block.header:
                i = block.header.index("storage")
                storage = [r[i] for r in block.rows]
                out.append([r[:i] + r[i + 1:] for r in block.rows])
            else:
                out.append(getattr(block, "rows", getattr(block, "text", None)))
        return out, storage

    ref, storage = text(models["dense"])
    assert any("7.88" in str(b) for b in ref)  # the crossing is in it
    assert storage == ["dense"] * 9  # the nine matrices, in MATRICES order
    given = {"M", "C0", "C1", "G", "K0"}  # the sparse model's; the others missing, zeros
    from brakectl.models.family import MATRICES

    for kind, expect in (("sparse", ["sparse" if k in given else "dense" for k in MATRICES]),
                         ("mixed", ["sparse"] + ["dense"] * 8)):
        assert text(models[kind]) == (ref, expect)


@pytest.mark.slow
def test_report_command_on_a_mixed_model_writes_both_files(paths, tmp_path, capsys):
    run_cli(["report", "--model", str(paths["mixed"]), "--quick", "--range", "0.1:100",
             "--out", str(tmp_path / "r")], capsys)
    assert (tmp_path / "r" / "report.html").stat().st_size > 0
    assert (tmp_path / "r" / "report.pdf").stat().st_size > 0


def test_study_samples_agree_on_every_storage(models):
    """A study of the named factors on one in-process worker: every variable of the
    dataset equals the dense storage's."""
    from distributed import Client, LocalCluster

    from brakectl.studies.scatter import scatter_from_dict

    scatter = scatter_from_dict({
        "sampling": {"method": "sobol", "n": 8, "seed": 3},
        "scatter": {"factors": {"friction": {"dist": "uniform", "low": 0.8, "high": 1.2},
                                "damping": {"dist": "uniform", "low": 0.8, "high": 1.5}}}})
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      dashboard_address=":0") as cluster, Client(cluster) as client:
        ds = {s: brakectl.study(m, scatter, [5.0, 10.0, 50.0], speed_range=RANGE,
                                batch_size=4, client=client, progress=False)
              for s, m in models.items()}
    ref = ds["dense"]
    assert (ref["n_crossings"].values > 0).any() and (ref["status"].values == "ok").all()
    for storage in ("sparse", "mixed"):
        assert sorted(ds[storage].data_vars) == sorted(ref.data_vars)
        for name, var in ref.data_vars.items():
            np.testing.assert_array_equal(ds[storage][name].values, var.values, err_msg=name)
