"""Studies on a real dask.distributed cluster (two worker processes started here), no mocks.

References: the exact Hurwitz crossings of ``tests/reference_crossings.py`` (mpmath, no
brakectl), python-control's poles, and a serial run in one process for the same seed.
"""

import json
import math
import os
import re
import signal
import socket
import sys
import time

import cloudpickle
import numpy as np
import pytest
import tomli_w
import xarray as xr
from distributed import Client, LocalCluster, WorkerPlugin
from reference_crossings import BRAKE_KEYS, reference_critical_speed, reference_crossings
from scipy.optimize import brentq

import brakectl
from brakectl import cli
from brakectl.studies.scatter import scatter_from_dict

cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the plugins travel by value

SPEEDS = np.linspace(2.0, 12.0, 11)
SCATTER = {"sampling": {"method": "sobol", "n": 96, "seed": 5},
           "scatter": {"brake": {"mu": {"dist": "uniform", "low": 0.25, "high": 0.45},
                                 "alpha": {"dist": "uniform", "low": 0.45, "high": 0.9},
                                 "k": {"dist": "normal", "mean": 6e6, "std": 6e5, "low": 0.0},
                                 "d": {"dist": "lognormal", "median": 5.0, "sigma": 0.3}}}}
SCATTER_TOML = """
[sampling]
method = "sobol"
n = 96
seed = 5
[scatter.brake]
mu = { dist = "uniform", low = 0.25, high = 0.45 }
alpha = { dist = "uniform", low = 0.45, high = 0.9 }
k = { dist = "normal", mean = 6e6, std = 6e5, low = 0.0 }
d = { dist = "lognormal", median = 5.0, sigma = 0.3 }
"""
BATCH = 16


@pytest.fixture(scope="module")
def cluster():
    """Two single-threaded worker processes (real processes: a worker can be killed)."""
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=":0") as c, Client(c) as client:
        yield client


@pytest.fixture(scope="module")
def serial():
    """The serial run: one worker thread inside this process."""
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      dashboard_address=":0") as c, Client(c) as client:
        yield client


@pytest.fixture(scope="module")
def reference_ds(serial):
    return brakectl.study(brakectl.preset("paper"), scatter_from_dict(SCATTER), SPEEDS,
                          batch_size=BATCH, client=serial)


def _same(a: xr.Dataset, b: xr.Dataset) -> None:
    """Every variable and coordinate identical, bit for bit (NaN where NaN)."""
    assert set(a.variables) == set(b.variables)
    for v in a.variables:
        x, y = a[v].values, b[v].values
        assert x.shape == y.shape, v
        if x.dtype.kind in "fc":
            assert np.array_equal(x, y, equal_nan=True), v
        else:
            assert np.array_equal(x, y), v


def _values(row) -> dict:
    base = brakectl.preset("paper").brake
    return {k: float(row[k]) if k in row else getattr(base, k) for k in BRAKE_KEYS}


def test_against_exact_reference(reference_ds):
    """Critical speeds against the 50-digit Hurwitz reference; poles against python-control."""
    import control

    ds = reference_ds
    assert list(ds.sample.values) == list(range(96)) and set(ds.status.values) == {"ok"}
    for i in (0, 17, 50, 95):
        row = {k: ds[k].values[i] for k in ("mu", "alpha", "k", "d")}
        ref = reference_critical_speed(_values(row))
        # achieved: ~1e-12 relative (Newton on the crossing equations vs mpmath roots)
        assert ds.critical_speed.values[i] == pytest.approx(ref, rel=1e-9)
        params = brakectl.preset("paper")
        for k, v in row.items():
            params = params.with_value(k, float(v))
        for j in (0, 5, 10):
            poles = control.poles(brakectl.brake_system(params, float(SPEEDS[j])))
            top = poles[np.argmax(poles.real)]
            # achieved: ~1e-12 of |lambda| (two eigenvalue solvers on the same matrices)
            assert ds.growth_rate.values[i, j] == pytest.approx(top.real, abs=1e-8 * abs(top))
            assert ds.frequency.values[i, j] == pytest.approx(abs(top.imag) / 2 / math.pi,
                                                              rel=1e-10)
    # squeal counted from certified crossings agrees with the eigenvalues' sign everywhere
    assert np.array_equal(ds.unstable_poles.values > 0, ds.growth_rate.values > 0)


def test_cluster_gives_the_serial_dataset(cluster, reference_ds, tmp_path):
    out = tmp_path / "study.nc"
    ds = brakectl.study(brakectl.preset("paper"), scatter_from_dict(SCATTER), SPEEDS,
                        batch_size=BATCH, client=cluster, out=out)
    _same(ds, reference_ds)
    on_disk = xr.load_dataset(out, engine="netcdf4")
    _same(on_disk, reference_ds)
    assert not (tmp_path / "study.nc.parts").exists()
    assert on_disk.attrs["brakectl_version"] == brakectl.__version__
    assert on_disk.attrs["seed"] == 5 and on_disk.attrs["sampling_method"] == "sobol"
    assert on_disk.critical_speed.attrs["units"] == "rad/s"
    assert on_disk.k.attrs["units"] == "N/m"


class KillOnce(WorkerPlugin):
    """Kills its worker process when a study batch starts, once per marker file."""

    name = "kill-once"

    def __init__(self, marker):
        self.marker = marker

    def transition(self, key, start, finish, **kwargs):
        if finish == "executing" and "brakectl-study" in str(key):
            try:
                fd = os.open(self.marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
            except FileExistsError:
                return
            os.write(fd, str(key).encode())
            os.close(fd)
            os._exit(1)  # the worker process dies mid-batch; its nanny starts a new one


def test_worker_killed_mid_study(cluster, reference_ds, tmp_path):
    marker = tmp_path / "killed"
    cluster.register_plugin(KillOnce(str(marker)))
    try:
        ds = brakectl.study(brakectl.preset("paper"), scatter_from_dict(SCATTER), SPEEDS,
                            batch_size=BATCH, client=cluster, out=tmp_path / "s.nc")
    finally:
        cluster.unregister_worker_plugin("kill-once")
    assert marker.exists()  # a worker really died, in a study batch
    assert sorted(ds.sample.values) == list(range(96))  # every sample exactly once
    _same(ds, reference_ds)


class Slow(WorkerPlugin):
    """Delays the start of every study batch after a worker's first by 3 s, so that the
    interruption (sent once the first batch is on disk) comes mid-study even on a loaded
    machine (a uniform 0.5 s let the whole study finish first under load)."""

    name = "slow"

    def __init__(self):
        self.started = 0

    def transition(self, key, start, finish, **kwargs):
        if finish == "executing" and "brakectl-study" in str(key):
            self.started += 1
            if self.started > 1:
                time.sleep(3.0)


def test_resume_after_interruption(cluster, reference_ds, tmp_path, write_toml):
    """Ctrl-C (a real SIGINT to a real ``brakectl study`` process, as a terminal sends it)
    once the first batch is on disk; the command says how to resume and exits 130; the
    resumed study computes only the missing batches."""
    import subprocess

    scatter = write_toml(SCATTER_TOML, "scatter.toml")
    out = tmp_path / "s.nc"
    parts = tmp_path / "s.nc.parts"
    cluster.register_plugin(Slow())
    try:
        argv = ["study", "--scatter", str(scatter), "--out", str(out), "--speeds", "2:12:11",
                "--batch-size", str(BATCH), "--scheduler", cluster.scheduler.address]
        # Ctrl-C handled as on a terminal: a process started in the background by a
        # non-interactive shell (a CI job, `cmd &`) inherits SIGINT ignored, and Python then
        # never raises KeyboardInterrupt -- the child restores Python's own handler first
        child = ("import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler);"
                 " from brakectl.cli import main; sys.exit(main(sys.argv[1:]))")
        proc = subprocess.Popen([sys.executable, "-c", child, *argv],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + 120
        while not list(parts.glob("batch-*.nc")) and proc.poll() is None:
            assert time.monotonic() < deadline, "no batch finished within 120 s"
            time.sleep(0.02)
        assert not out.exists()
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=120)
        code = proc.returncode
    finally:
        cluster.unregister_worker_plugin("slow")
    assert code == 130, err
    assert "Traceback" not in err
    assert "--resume" in err.strip().splitlines()[-1]
    kept = sorted(p.name for p in parts.glob("batch-*.nc"))
    assert 1 <= len(kept) < 6 and not out.exists()
    with pytest.raises(ValueError, match="interrupted study; resume it"):
        brakectl.study(brakectl.preset("paper"), scatter, SPEEDS, batch_size=BATCH,
                       client=cluster, out=out)
    with pytest.raises(ValueError, match="belongs to a different study"):
        brakectl.study(brakectl.preset("paper"), scatter, SPEEDS, batch_size=BATCH * 2,
                       client=cluster, out=out, resume=True)
    ds = brakectl.study(brakectl.preset("paper"), scatter, SPEEDS, batch_size=BATCH,
                        client=cluster, out=out, resume=True)
    assert ds.attrs["batches_resumed"] == len(kept)  # only the missing batches were computed
    _same(ds, reference_ds)
    assert out.exists() and not parts.exists()


def _paper_study(client, out, **kwargs):
    """The SCATTER study of the paper's brake into ``out``."""
    return brakectl.study(brakectl.preset("paper"), scatter_from_dict(SCATTER), SPEEDS,
                          batch_size=BATCH, client=client, out=out, **kwargs)


def test_second_study_on_a_running_parts_folder(cluster, reference_ds, tmp_path, monkeypatch):
    """A resume started while the first run still writes its parts folder is refused in one
    line, and the first run finishes with the serial run's dataset. Without the refusal both
    computed the missing batches and the first to finish removed the folder under the other,
    which then stopped on ``FileNotFoundError: .batch-NNNNNN.nc.tmp-PID -> batch-NNNNNN.nc``
    (seen once under load, exit 3). Deterministic: the first run (a thread here) pauses after
    writing its first batch file (the real write) until the second study has been refused."""
    import threading

    from brakectl.studies import study as study_module

    out = tmp_path / "s.nc"
    parts = tmp_path / "s.nc.parts"
    written, go = threading.Event(), threading.Event()
    real_write = study_module.write_batch

    def paused_write(ds, path):
        real_write(ds, path)
        if threading.current_thread() is thread:
            written.set()
            go.wait(120)

    monkeypatch.setattr(study_module, "write_batch", paused_write)
    result = {}

    def first():
        try:
            result["ds"] = _paper_study(cluster, out)
        except BaseException as exc:  # noqa: BLE001 - reported by the main thread
            result["error"] = exc

    thread = threading.Thread(target=first)
    thread.start()
    try:
        assert written.wait(120), ("no batch written within 120 s", result)
        assert len(list(parts.glob("batch-*.nc"))) == 1 and not out.exists()
        with pytest.raises(ValueError, match=r"^'[^\n]*s.nc.parts' is in use by another "
                           rf"study running now \(process {os.getpid()}\); wait"):
            _paper_study(cluster, out, resume=True)
    finally:
        go.set()
        thread.join(timeout=300)
    assert "error" not in result, result
    _same(result["ds"], reference_ds)
    assert not parts.exists()


def test_lock_released_by_a_killed_study(cluster, reference_ds, tmp_path):
    """The parts folder's lock dies with its process: a study killed outright (SIGKILL: no
    clean-up runs) leaves a folder that resumes; the resumed study is the serial run's."""
    import subprocess

    out = tmp_path / "s.nc"
    parts = tmp_path / "s.nc.parts"
    code = ("import sys, os, brakectl\n"
            "from brakectl.studies.study import _lock\n"
            "from pathlib import Path\n"
            "p = Path(sys.argv[1]); p.mkdir(); _lock(p)\n"
            "print('locked', flush=True); sys.stdin.read()\n")
    with subprocess.Popen([sys.executable, "-c", code, str(parts)], stdin=subprocess.PIPE,
                          stdout=subprocess.PIPE, text=True) as proc:
        try:
            assert proc.stdout.readline().strip() == "locked"
            from brakectl.studies.study import _fingerprint

            key = _fingerprint(brakectl.preset("paper"), scatter_from_dict(SCATTER), SPEEDS,
                               (0.01, 1e4), BATCH)
            (parts / "study.json").write_text(json.dumps({"fingerprint": key, "batches": 6}))
            with pytest.raises(ValueError, match=rf"in use by another study running now "
                               rf"\(process {proc.pid}\)"):
                _paper_study(cluster, out, resume=True)
        finally:
            proc.kill()
            proc.wait(timeout=60)
    ds = _paper_study(cluster, out, resume=True)
    _same(ds, reference_ds)
    assert not parts.exists()


def _dead_address() -> str:
    with socket.socket() as s:  # a port that was free a moment ago: nothing listens there
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    return f"tcp://127.0.0.1:{port}"


def test_unreachable_scheduler(tmp_path, write_toml, capsys):
    address = _dead_address()
    with pytest.raises(ValueError, match=f"cannot reach the dask scheduler at '{address}'"):
        brakectl.study(brakectl.preset("paper"), scatter_from_dict(SCATTER), SPEEDS,
                       client=address, connect_timeout=0.5)
    scatter = write_toml(SCATTER_TOML, "scatter.toml")
    code = cli.main(["study", "--scatter", str(scatter), "--out", str(tmp_path / "s.nc"),
                     "--scheduler", address, "--connect-timeout", "0.5"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "cannot reach the dask scheduler" in err
    assert not list(tmp_path.glob("s.nc*"))  # no parts folder that would ask for --resume


def test_propensity_of_a_known_scatter(cluster):
    """Only alpha scattered, uniform on [a, b]: the critical speed falls monotonically with
    alpha (checked on the reference below), so at speed s the propensity is exactly the
    fraction (b - alpha*(s)) / (b - a) with cs(alpha*) = s, found by brentq on the exact
    Hurwitz reference. A scrambled Sobol' design with n = 2^m puts one point in each of n
    equal strata, so the sample fraction is within 1/n of the exact one."""
    a, b, n = 0.45, 0.9, 256
    scatter = scatter_from_dict({"sampling": {"method": "sobol", "n": n, "seed": 2},
                                 "scatter": {"brake": {"alpha": {"dist": "uniform", "low": a,
                                                                 "high": b}}}})
    speeds = np.array([5.0, 6.0, 7.0])
    ds = brakectl.study(brakectl.preset("paper"), scatter, speeds, batch_size=64,
                        client=cluster)
    p = brakectl.propensity(ds)

    def cs(alpha):
        return reference_critical_speed(_values({"alpha": alpha}))

    grid = [cs(x) for x in np.linspace(a, b, 7)]
    assert all(x > y for x, y in zip(grid, grid[1:], strict=False))  # monotone on [a, b]
    for j, s in enumerate(speeds):
        star = brentq(lambda x, s=s: cs(x) - s, a, b, xtol=1e-10)
        exact = (b - star) / (b - a)
        assert abs(p.fraction[j] - exact) <= 1 / n
        assert p.lower[j] <= exact <= p.upper[j]
    rank = brakectl.rank_correlation(ds)
    assert rank.names == ("alpha",) and rank.rho[0] == pytest.approx(-1.0, abs=1e-12)
    (name, rho, _), = rank  # a sequence of (name, rho, p_value)
    assert name == "alpha" and rho == rank.rho[0] and rank[0] == rank[-1]


def test_failed_samples_are_kept_with_their_reason(serial):
    """k_min and k_max scattered over overlapping ranges: a sample with k_min > k_max is no
    valid gear; it stays in the dataset with the reason, and the summaries count it."""
    scatter = scatter_from_dict({"sampling": {"method": "random", "n": 40, "seed": 1},
                                 "scatter": {"gear": {
                                     "k_min": {"dist": "uniform", "low": 1e8, "high": 2e8},
                                     "k_max": {"dist": "uniform", "low": 1e8, "high": 2e8}}}})
    ds = brakectl.study(brakectl.preset("paper"), scatter, [5.0, 10.0], client=serial)
    bad = ds.k_min.values > ds.k_max.values
    assert 5 < bad.sum() < 35 and ds.sizes["sample"] == 40
    assert all(s.startswith("invalid parameters:") and "k_min" in s
               for s in ds.status.values[bad])
    assert set(ds.status.values[~bad]) == {"ok"}
    assert np.isnan(ds.critical_speed.values[bad]).all()
    assert (ds.unstable_poles.values[bad] == -1).all()
    p = brakectl.propensity(ds)
    assert (p.n_ok, p.n_failed) == ((~bad).sum(), bad.sum())
    # the gear does not touch the brake: every valid sample has the paper's critical speed
    ref = reference_critical_speed(_values({}))
    assert np.allclose(ds.critical_speed.values[~bad], ref, rtol=1e-9)


def test_cli_json_and_report_section(cluster, tmp_path, write_toml, capsys):
    scatter = write_toml(SCATTER_TOML, "scatter.toml")
    out = tmp_path / "s.nc"
    code = cli.main(["study", "--scatter", str(scatter), "--out", str(out), "--n", "32",
                     "--speeds", "2:12:6", "--batch-size", "8", "--scheduler",
                     cluster.scheduler.address, "--json"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    doc = json.loads(captured.out)
    ds = xr.load_dataset(out, engine="netcdf4")
    assert doc["n_samples"] == 32 == ds.sizes["sample"] and doc["batches"] == 4
    squeal = (ds.unstable_poles.values > 0).mean(axis=0)
    assert doc["propensity"]["fraction"] == pytest.approx(squeal.tolist(), abs=0)
    assert ds.attrs["scatter_file"] == str(scatter) and "seed = 5" in ds.attrs["scatter_toml"]

    from brakectl.report.study import section_study

    section = section_study(ds, str(out))
    table = next(b for b in section.blocks if hasattr(b, "rows"))
    speeds = list(np.linspace(2, 12, 6))
    for speed, percent, _ in table.rows:
        j = int(np.argmin(np.abs(np.array(speeds) - float(speed))))
        assert float(percent) == pytest.approx(100 * squeal[j], abs=0.05)


def test_bad_study_arguments(serial, tmp_path):
    scatter = scatter_from_dict(SCATTER)
    with pytest.raises(ValueError, match="operating speeds must lie in the speed range"):
        brakectl.study(brakectl.preset("paper"), scatter, [1e5], client=serial)
    with pytest.raises(ValueError, match=r"\[scatter.factors\] scatters the named factors"):
        brakectl.study(brakectl.preset("paper"), scatter_from_dict(
            {"sampling": {"n": 4}, "scatter": {"factors": {
                "f": {"dist": "uniform", "low": 0, "high": 1}}}}), client=serial)
    with pytest.raises(ValueError, match="is a folder"):
        brakectl.study(brakectl.preset("paper"), scatter, client=serial, out=tmp_path)


def test_fig_study_propensity_smoke(cluster, tmp_path):
    """A fast run of the analysis script (64 samples instead of 4096)."""
    import csv
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "analyses" / "fig_study_propensity.py"
    spec = importlib.util.spec_from_file_location("fig_study_propensity", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    module.main(n=64, client=cluster, out=tmp_path)
    assert (tmp_path / "fig_study_propensity.png").stat().st_size > 10_000
    with open(tmp_path / "fig_study_propensity.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 141 and {r["n_ok"] for r in rows} == {"64"}
    ds = xr.load_dataset(tmp_path / "fig_study_propensity.nc", engine="netcdf4")
    squeal = (ds.unstable_poles.values > 0).mean(axis=0)
    assert [float(r["propensity"]) for r in rows] == pytest.approx(squeal.tolist(), abs=0)


def test_report_with_a_bad_study_file(tmp_path, capsys):
    bad = tmp_path / "bad.nc"
    bad.write_text("not netcdf")
    for path, match in ((tmp_path / "nope.nc", "does not exist"), (bad, "cannot be read")):
        code = cli.main(["report", "--quick", "--study", str(path), "--out",
                         str(tmp_path / "r")])
        err = capsys.readouterr().err
        assert code == 2 and err.count("\n") == 1 and match in err
        assert not (tmp_path / "r").exists()


def _preload_family():
    """The paper's brake as a ``from_terms`` family with the pad preload as a named factor.

    ``N0`` enters the brake's matrices affinely (friction terms in ``C1`` and ``K0``), so
    ``base + preload * slope`` with the slope from two brake families is the brake with
    ``N0 = preload`` (to rounding, ~1e-16 of the entries)."""
    from brakectl.models.family import MATRICES

    params = brakectl.preset("paper")
    f1, f2 = (brakectl.brake_family(params.with_value("N0", v)) for v in (1000.0, 2000.0))
    slope = {m: (getattr(f2, m) - getattr(f1, m)) / 1000.0 for m in MATRICES}
    base = {m: getattr(f1, m) - 1000.0 * slope[m] for m in MATRICES}
    assert not any(slope[m].any() for m in ("M", "C0", "G", "K2"))  # only C1 and K0 move
    return brakectl.SpeedFamily.from_terms(
        base, {"preload": {"C1": slope["C1"], "K0": slope["K0"]}}, {"preload": 3000.0})


def test_named_factor_of_a_family(cluster, write_toml):
    """A ``[scatter.factors]`` table on a ``from_terms`` family, on two worker processes.
    Reference: the exact Hurwitz critical speed of the paper's brake with ``N0`` set to the
    sampled factor (``tests/reference_crossings.py``, mpmath, no brakectl)."""
    scatter = write_toml("""
[sampling]
method = "sobol"
n = 16
seed = 3
[scatter.factors]
preload = { dist = "uniform", low = 1500.0, high = 4500.0 }
""", "factors.toml")
    fam = _preload_family()
    ds = brakectl.study(fam, scatter, [2.0, 6.0, 10.0], batch_size=8, client=cluster)
    assert set(ds.status.values) == {"ok"} and ds.sizes["sample"] == 16
    values = ds.preload.values
    assert values.min() >= 1500.0 and values.max() <= 4500.0 and np.ptp(values) > 2000.0
    for i in range(16):
        ref = reference_critical_speed(_values({"N0": values[i]}))
        # achieved: ~1e-14 relative (Newton on the crossing equations vs mpmath roots)
        assert ds.critical_speed.values[i] == pytest.approx(ref, rel=1e-12)
        squeal = [unstable for unstable in ds.unstable_poles.values[i] > 0]
        assert squeal == [s > ref for s in (2.0, 6.0, 10.0)]
    assert ds.preload.attrs["role"] == "parameter"
    with pytest.raises(ValueError, match="friction"):
        brakectl.study(fam, scatter_from_dict(
            {"sampling": {"n": 4}, "scatter": {"factors": {
                "friction": {"dist": "uniform", "low": 0.1, "high": 1}}}}), client=cluster)


def test_default_local_cluster(reference_ds):
    """``client=None``: the study starts its own local cluster of worker processes, gives the
    serial run's dataset bit for bit, and stops the cluster (no worker process is left)."""
    import multiprocessing

    before = set(multiprocessing.active_children())
    ds = brakectl.study(brakectl.preset("paper"), scatter_from_dict(SCATTER), SPEEDS,
                        batch_size=BATCH, progress=False)
    _same(ds, reference_ds)
    deadline = time.monotonic() + 30
    while set(multiprocessing.active_children()) - before and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not set(multiprocessing.active_children()) - before


def test_cli_model_file_factor(cluster, tmp_path, write_toml, capsys):
    """``brakectl study --model FILE``: the named factor of a TOML model file (the preload
    family's matrices in an .npz), scattered by ``[scatter.factors]``; reference: the exact
    Hurwitz critical speed with ``N0`` = the sampled factor."""
    from brakectl.models.family import MATRICES

    fam = _preload_family()
    slope = fam.factors["preload"]
    base = {m: getattr(fam, m) - 3000.0 * slope.get(m, 0.0) for m in MATRICES}
    np.savez(tmp_path / "parts.npz", **base, dC1=slope["C1"], dK0=slope["K0"])
    model = write_toml("""
name = "preload brake"
[parameters]
preload = 3000.0
[matrices]
M = "parts.npz:M"
C0 = "parts.npz:C0"
C1 = ["parts.npz:C1", { file = "parts.npz:dC1", times = "preload" }]
G = "parts.npz:G"
K0 = ["parts.npz:K0", { file = "parts.npz:dK0", times = "preload" }]
K2 = "parts.npz:K2"
""", "model.toml")
    scatter = write_toml("""
[sampling]
n = 8
[scatter.factors]
preload = { dist = "uniform", low = 1500.0, high = 4500.0 }
""", "factors.toml")
    out = tmp_path / "s.nc"
    code = cli.main(["study", "--model", str(model), "--scatter", str(scatter), "--out",
                     str(out), "--speeds", "2:10:3", "--batch-size", "4", "--scheduler",
                     cluster.scheduler.address, "--json"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    ds = xr.load_dataset(out, engine="netcdf4")
    for i in range(8):
        ref = reference_critical_speed(_values({"N0": ds.preload.values[i]}))
        # achieved: ~1e-14 relative
        assert ds.critical_speed.values[i] == pytest.approx(ref, rel=1e-12)
    # the model file is recorded as given (it was recorded as '' and the report's refusal
    # then named "a parameter set or model given in code")
    assert ds.attrs["model_file"] == str(model)
    assert ds.attrs["model_toml"] == model.read_text(encoding="utf-8")
    from brakectl.report.study import check_study_model

    with pytest.raises(ValueError, match=r"its model: " + re.escape(str(model))):
        check_study_model(ds, fam.with_value("preload", 2000.0), str(out))
    # the console line counts in the singular where there is one (issue 17, 12: "1 batches")
    code = cli.main(["study", "--model", str(model), "--scatter", str(scatter), "--out",
                     str(tmp_path / "one.nc"), "--speeds", "2:10:3", "--batch-size", "8",
                     "--scheduler", cluster.scheduler.address])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert "8 samples (8 certified, 0 not), 1 batch (0 resumed)" in captured.out
    bad = write_toml('[sampling]\nn = 4\n[scatter.factors]\n'
                     'friction = { dist = "uniform", low = 0.1, high = 1 }\n')
    code = cli.main(["study", "--model", str(model), "--scatter", str(bad), "--out",
                     str(tmp_path / "t.nc")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "unknown factor 'friction'" in err


WIDE = {"sampling": {"method": "sobol", "n": 16, "seed": 1},
        "scatter": {"brake": {"mu": {"dist": "uniform", "low": 0.4, "high": 0.9},
                              "d": {"dist": "loguniform", "low": 20.0, "high": 200.0}}}}
"""A scatter whose samples have 0, 1 or 2 crossings (a squeal window closing near 5000 rad/s
for some): in batches of 4 the widest batches have 2 crossings and the others 1."""
WIDE_TOML = tomli_w.dumps(WIDE)
WIDE_SPEEDS = np.linspace(20.0, 1e4, 11)
WIDE_BATCH = 4


@pytest.fixture(scope="module")
def wide_batches():
    """Each batch of the WIDE study evaluated on its own, in this process (no combine)."""
    from brakectl.studies.study import evaluate_batch

    s = scatter_from_dict(WIDE)
    return [evaluate_batch(brakectl.preset("paper"), s, WIDE_SPEEDS, (0.01, 1e4), a,
                           a + WIDE_BATCH) for a in range(0, s.n, WIDE_BATCH)]


def _same_rows(ds: xr.Dataset, batches: list) -> None:
    """``ds`` holds every batch's rows unchanged; ``crossing`` padded with NaN / 0."""
    k = ds.sizes["crossing"]
    assert k == max(b.sizes["crossing"] for b in batches)
    for b in batches:
        rows = ds.sel(sample=b.sample.values)
        for v in b.data_vars:
            x, y = rows[v].values, b[v].values
            if "crossing" in b[v].dims:
                w = y.shape[1]
                fill = 0 if v == "crossing_direction" else np.nan
                assert np.array_equal(x[:, w:], np.full((len(x), k - w), fill),
                                      equal_nan=True), v
                x = x[:, :w]
            assert x.dtype.kind == y.dtype.kind or v == "status", v
            assert np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), v


def test_batches_of_unequal_widths(cluster, wide_batches, tmp_path):
    """Batches whose largest crossing counts differ (1 and 2) combine, in memory and streamed
    into the file; the rows are the batches' own, and the crossings of a sample of each
    width are the exact ones (``tests/reference_crossings.py``, mpmath, no brakectl)."""
    widths = {b.sizes["crossing"] for b in wide_batches}
    assert widths == {1, 2}  # the case that failed: "conflicting dimension sizes {1, 2}"
    in_memory = brakectl.study(brakectl.preset("paper"), scatter_from_dict(WIDE), WIDE_SPEEDS,
                               batch_size=WIDE_BATCH, client=cluster)
    _same_rows(in_memory, wide_batches)
    out = tmp_path / "wide.nc"
    ds = brakectl.study(brakectl.preset("paper"), scatter_from_dict(WIDE), WIDE_SPEEDS,
                        batch_size=WIDE_BATCH, client=cluster, out=out)
    _same_rows(ds, wide_batches)
    _same(ds, in_memory)
    _same(xr.load_dataset(out, engine="netcdf4"), in_memory)
    assert not (tmp_path / "wide.nc.parts").exists()
    n = ds.n_crossings.values
    for i in (int(np.argmax(n == 2)), int(np.argmax(n == 1))):
        ref = reference_crossings(_values({"mu": ds.mu.values[i], "d": ds.d.values[i]}),
                                  lo=0.01, hi=1e4)
        assert len(ref) == n[i]
        # achieved: ~1e-14 relative (Newton on the crossing equations vs mpmath roots)
        assert ds.crossing_speed.values[i, :n[i]] == pytest.approx([c.speed for c in ref],
                                                                     rel=1e-12)
        assert np.isnan(ds.crossing_speed.values[i, n[i]:]).all()


def _parts_folder(out, batches: list, keep) -> None:
    """The parts folder a study leaves when it stops before its combine (the layout of every
    brakectl version so far, that of an interrupted study and of one whose combine failed
    on batches of unequal widths): ``study.json`` with the study's fingerprint and one
    ``batch-NNNNNN.nc`` per finished batch."""
    from brakectl.studies.study import _fingerprint

    parts = out.with_name(out.name + ".parts")
    parts.mkdir()
    key = _fingerprint(brakectl.preset("paper"), scatter_from_dict(WIDE), WIDE_SPEEDS,
                       (0.01, 1e4), WIDE_BATCH)
    (parts / "study.json").write_text(json.dumps({"fingerprint": key,
                                                  "batches": len(batches)}))
    for b in keep:
        batches[b].to_netcdf(parts / f"batch-{b:06d}.nc", engine="netcdf4")


def test_resume_unequal_widths(cluster, wide_batches, tmp_path, write_toml, capsys):
    """``--resume`` on every batch of a study whose combine failed (today's layout, nothing
    left to compute), and ``resume=True`` after an interruption that kept batches of both
    widths; the console summary shows the peak propensity, which lies between the three
    speeds it lists (reference: the fraction of squealing samples counted here)."""
    scatter = write_toml(WIDE_TOML, "wide.toml")
    out = tmp_path / "all.nc"
    _parts_folder(out, wide_batches, range(4))
    code = cli.main(["study", "--scatter", str(scatter), "--out", str(out), "--speeds",
                     "20:10000:11", "--batch-size", str(WIDE_BATCH), "--resume"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    ds = xr.load_dataset(out, engine="netcdf4")
    _same_rows(ds, wide_batches)
    assert ds.attrs["batches_resumed"] == 4 and not out.with_name("all.nc.parts").exists()
    assert set(ds.status.values) == {"ok"}
    squeal = (ds.unstable_poles.values > 0).mean(axis=0)
    j = int(np.argmax(squeal))
    assert j not in (0, 5, 10) and squeal[j] > squeal[[0, 5, 10]].max()
    lines = captured.out.splitlines()
    assert f"peak squeal propensity: {100 * squeal[j]:.1f} % at {WIDE_SPEEDS[j]:g} rad/s" \
        in lines[1]
    for i in (0, 5, 10):  # what it showed before stays
        assert any(f"squeal propensity at {WIDE_SPEEDS[i]:g} rad/s: {100 * squeal[i]:.1f} %"
                   in line for line in lines[2:])

    out = tmp_path / "some.nc"
    kept = (1, 2)  # widths 2 and 1; batches 0 and 3 are computed
    assert {wide_batches[b].sizes["crossing"] for b in kept} == {1, 2}
    _parts_folder(out, wide_batches, kept)
    ds = brakectl.study(brakectl.preset("paper"), scatter, WIDE_SPEEDS, batch_size=WIDE_BATCH,
                        client=cluster, out=out, resume=True)
    assert ds.attrs["batches_resumed"] == 2
    _same_rows(ds, wide_batches)


def test_report_refuses_a_study_of_another_model(serial, tmp_path, write_toml, capsys,
                                                  monkeypatch):
    """``report --study`` checks the study's model fingerprint: a study of the paper's brake
    is refused for a brake with another friction coefficient (exit 2, one line, before any
    work), accepted for the paper's brake; a study file without a fingerprint (written
    before it was kept) is accepted with a one-line warning."""
    from brakectl.models.paramfile import save_params
    from brakectl.report import build
    from brakectl.report.sections import brake
    from brakectl.report.study import UncheckedStudyWarning, check_study_model

    scatter = scatter_from_dict({"sampling": {"n": 4, "seed": 2}, "scatter": {
        "brake": {"alpha": {"dist": "uniform", "low": 0.45, "high": 0.9}}}})
    out = tmp_path / "s.nc"
    brakectl.study(brakectl.preset("paper"), scatter, [5.0, 10.0], client=serial, out=out)
    other = tmp_path / "other.toml"
    save_params(brakectl.preset("paper").with_value("mu", 0.31), other)
    same = tmp_path / "same.toml"
    save_params(brakectl.preset("paper"), same)
    monkeypatch.setattr(brake, "SECTIONS", ())  # the study section alone: a fast report
    code = cli.main(["report", "--quick", "--params", str(other), "--study", str(out),
                     "--out", str(tmp_path / "r")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1, err
    assert "was run on another model" in err and not (tmp_path / "r").exists()
    code = cli.main(["report", "--quick", "--params", str(same), "--study", str(out), "--out",
                     str(tmp_path / "r")])
    captured = capsys.readouterr()
    assert code == 0 and captured.err == "", captured.err
    assert "model fingerprint" in (tmp_path / "r" / "report.html").read_text()
    with xr.open_dataset(out, engine="netcdf4") as ds:  # the preset: the same brake
        assert check_study_model(ds, brakectl.preset("paper"), str(out)) is None

    old = tmp_path / "old.nc"
    with xr.open_dataset(out, engine="netcdf4") as ds:
        ds.load()
    del ds.attrs["model_fingerprint"]
    ds.to_netcdf(old, engine="netcdf4")
    code = cli.main(["report", "--quick", "--params", str(other), "--study", str(old),
                     "--out", str(tmp_path / "r")])
    captured = capsys.readouterr()
    assert code == 0 and captured.err.count("\n") == 1, captured.err
    assert captured.err.startswith("brakectl: warning: study") and "no model fingerprint" \
        in captured.err
    with pytest.warns(UncheckedStudyWarning, match="no model fingerprint"):
        build._study(str(old), brakectl.preset("paper"))


def test_model_fingerprint_of_a_family():
    """One fingerprint for the same family stored dense, sparse or mixed (named factors
    too); another for a family whose factor term, nominal value or one matrix entry differ.
    The check refuses the differing ones in one line."""
    import scipy.sparse as sp

    from brakectl.models.family import MATRICES
    from brakectl.report.study import check_study_model
    from brakectl.studies.study import model_fingerprint

    fam = _preload_family()
    base = fam.factor_free()
    slope = fam.factors["preload"]

    def build(store, factors=None, value=3000.0, nudge=0.0):
        mats = {m: store(np.asarray(base[m]) + (nudge if m == "K0" else 0.0) * np.eye(2))
                for m in MATRICES}
        terms = {k: store(v) for k, v in (factors or slope).items()}
        return brakectl.SpeedFamily.from_terms(mats, {"preload": terms}, {"preload": value})

    ds = xr.Dataset(attrs={"model_fingerprint": model_fingerprint(build(np.array)),
                           "model_file": "brake.toml"})
    for store in (sp.csr_array, sp.coo_matrix, lambda a: sp.csr_array(a) if a.any() else a):
        assert check_study_model(ds, build(store), "s.nc") is None
    k0 = np.asarray(base["K0"])
    for changed in (build(np.array, value=3001.0),
                    build(np.array, factors={"C1": slope["C1"], "K0": 2 * slope["K0"]}),
                    build(np.array, nudge=np.spacing(abs(k0).max()))):
        with pytest.raises(ValueError, match=r"^study 's.nc' was run on another model "
                           r"\(its model: brake.toml;[^\n]*$"):
            check_study_model(ds, changed, "s.nc")


def test_unreadable_batch_file_keeps_the_others(cluster, wide_batches, tmp_path, write_toml,
                                                capsys):
    """A batch file that cannot be read stops the combine with one line naming it; the other
    batches stay, and after deleting it a resume computes that batch alone."""
    scatter = write_toml(WIDE_TOML, "wide.toml")
    out = tmp_path / "s.nc"
    _parts_folder(out, wide_batches, range(4))
    bad = tmp_path / "s.nc.parts" / "batch-000002.nc"
    bad.write_bytes(b"not netCDF")
    argv = ["study", "--scatter", str(scatter), "--out", str(out), "--speeds", "20:10000:11",
            "--batch-size", str(WIDE_BATCH), "--resume", "--scheduler",
            cluster.scheduler.address]
    code = cli.main(argv)
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "batch-000002.nc" in err, err
    assert len(list((tmp_path / "s.nc.parts").glob("batch-*.nc"))) == 4 and not out.exists()
    bad.unlink()
    assert cli.main(argv) == 0
    ds = xr.load_dataset(out, engine="netcdf4")
    assert ds.attrs["batches_resumed"] == 3
    _same_rows(ds, wide_batches)
