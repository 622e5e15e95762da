"""The certified scan on a real dask.distributed cluster (two worker processes started here).

References: the serial certified scan of the same family in this process (the distributed
scan must give the same crossings and end counts: it runs the same engine on pieces of the
range, so any difference is the decomposition's); the exact crossings of the hidden 2-DOF
brakes (``brakectl.hidden_brakes``: the congruence keeps the blocks' eigenvalues, so the
crossings are those of each brake alone, by the exact Hurwitz count of its own 2-DOF
model, ``brakectl.critical_speeds(params)``, independent of the scan).
"""

from __future__ import annotations

import os
import signal
import socket
import sys

import cloudpickle
import pytest
from distributed import WorkerPlugin

import brakectl
from brakectl import cli
from brakectl.models.family import SpeedFamily
from brakectl.stability.certification import CertificationError
from brakectl.stability.engines import cluster as cluster_module
from brakectl.stability.engines import distributed as dist
from brakectl.stability.engines.interval_certificate import scan_crossings

cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the plugin travels by value

RANGE = (1.0, 100.0)


@pytest.fixture(scope="module")
def client():
    """brakectl's local cluster of two single-threaded worker processes (real processes: a
    worker can be killed)."""
    cl = cluster_module.local_cluster(2)
    try:
        yield cl
    finally:
        cluster_module.close(cl)


@pytest.fixture(scope="module")
def hidden():
    """28 DOF: four hidden brakes in 20 in-band extra modes, gyroscopically coupled."""
    fam, brakes = brakectl.hidden_brakes(4, 20, seed=19, speed_range=(0.5, 3000),
                                         frequency_band=(30, 5000), extra_hz=(50, 5000),
                                         gyroscopic=0.05)
    exact = sorted(c.speed for p in brakes for c in brakectl.critical_speeds(p, RANGE))
    return fam.dense(), exact


@pytest.fixture(scope="module")
def serial(hidden):
    fam, _ = hidden
    crossings, ends = scan_crossings(fam, *RANGE)
    return sorted(crossings, key=lambda c: c.value), ends


def _same(got, ref, rtol=1e-12):
    """Same crossings (speed, direction, poles, frequency) to ``rtol``."""
    assert len(got) == len(ref)
    for a, b in zip(got, ref, strict=True):
        assert a.direction == b.direction and a.poles == b.poles
        assert a.value == pytest.approx(b.value, rel=rtol)
        assert a.frequency_hz == pytest.approx(b.frequency_hz, rel=rtol)


def test_distributed_equals_serial_and_the_hidden_brakes(client, hidden, serial):
    fam, exact = hidden
    crossings, ends, info = dist.distributed_crossings(client, fam, *RANGE)
    _same(crossings, serial[0])
    assert ends == serial[1] == (0, 8)
    assert [c.value for c in crossings] == pytest.approx(exact, rel=1e-12)
    assert info.workers == 2 and len(info.piece_seconds) == 2 * dist.TASKS_PER_WORKER["scan"]
    assert info.moved == 0 and info.tasks_run == len(info.piece_seconds)
    for p in info.split_points[1:-1]:  # no crossing on or next to a split point
        assert min(abs(c.value - p) for c in crossings) > dist.SPLIT_GUARD * p


@pytest.mark.parametrize("offset", [0.0, 1e-13, 1e-10])
def test_split_point_on_a_crossing_is_moved(client, hidden, serial, offset):
    """A split point on a crossing (or closer than the solver resolves) moves off it: the
    crossing is found once, inside a piece, as in the serial scan. (A piece that fails to
    certify moves both its split points: the piece above the crossing may move 30 too.)"""
    s = serial[0][0].value * (1 + offset)
    fam, exact = hidden
    crossings, ends, info = dist.distributed_crossings(client, fam, *RANGE, splits=[s, 30.0])
    # other pieces than the serial scan's samples: Newton starts from other seeds and
    # stops elsewhere within its resolution (measured: 1.3e-12 from the serial value)
    _same(crossings, serial[0], rtol=3e-12)
    assert [c.value for c in crossings] == pytest.approx(exact, rel=3e-12)
    assert ends == serial[1]
    moved = info.split_points[1]
    assert info.moved >= 1 and abs(moved - s) > 1e-3 * s
    assert min(abs(c.value - moved) for c in crossings) > dist.SPLIT_GUARD * moved


def test_front_doors_on_the_cluster(client, hidden, serial, monkeypatch):
    fam, exact = hidden
    cs = brakectl.critical_speeds(fam, RANGE, scheduler=client)
    assert cs.cluster is None  # 56 states: scanned here (not worth the cluster)
    _same(cs.crossings, serial[0], rtol=0)
    monkeypatch.setattr(dist, "DISTRIBUTE_ABOVE_STATES", 50)  # the caller's check only
    cs = brakectl.critical_speeds(fam, RANGE, scheduler=client)
    assert cs.method == "scan" and cs.cluster["workers"] == 2
    _same(cs.crossings, serial[0])
    assert cs.to_dict()["cluster"]["pieces"] == 2 * dist.TASKS_PER_WORKER["scan"]
    # the block scan's pieces (helper block19's engine) against the hidden brakes
    cb = brakectl.critical_speeds(fam, RANGE, method="block", scheduler=client)
    assert cb.method == "block" and cb.cluster is not None
    assert cb.unstable_poles == serial[1]
    assert [c.value for c in cb.crossings] == pytest.approx(exact, rel=1e-11)
    # a sweep in another parameter: the hidden family's C1 as a named factor at speed 10
    d = fam.dense()
    fac = SpeedFamily.from_terms({"M": d.M, "C0": d.C0, "G": d.G, "K0": d.K0},
                                 {"friction": {"C1": d.C1}})
    here = brakectl.critical_values(fac, "friction", (0.2, 3.0), speed=10.0)
    there = brakectl.critical_values(fac, "friction", (0.2, 3.0), speed=10.0,
                                     scheduler=client)
    assert there.cluster is not None and here.cluster is None
    # Reference: the crossing of this family's friction factor at speed 10, by a 40-digit
    # mpmath Newton on the quadratic eigenpair (lambda, v) at fixed friction and a secant on
    # Re lambda = 0 (independent of the scan and of its CasADi solver): 1.6800071645765156
    # at 343.71976676663747 Hz. Achieved: 2.0e-12 here; 2.7e-10 on the cluster, whose
    # pilot-balanced pieces seed the first-order solver 4e-7 off, where it stops with a
    # scaled residual of 2e-19 (the solver's resolution, not the decomposition's: the same
    # piece scanned serially gives the same value); the issue asks 1e-9.
    for r in (here, there):
        assert [(c.direction, c.poles) for c in r.crossings] == [("stabilising", 2)]
        assert r.crossings[0].value == pytest.approx(1.6800071645765156, rel=3e-10)
        assert r.crossings[0].frequency_hz == pytest.approx(343.71976676663747, rel=1e-11)
    assert there.unstable_poles == here.unstable_poles
    # a boundary: each value's scan on the one cluster, equal to the serial scans (friction
    # 1 is the family itself: the serial fixture)
    b_here = brakectl.stability_boundary(fac, "friction", [0.8], RANGE, progress=False)
    b_there = brakectl.stability_boundary(fac, "friction", [0.8, 1.0], RANGE, progress=False,
                                          scheduler=client)
    assert all(r.cluster is not None for r in b_there.results)
    _same(b_there.results[0].crossings, b_here.results[0].crossings)
    _same(b_there.results[1].crossings, serial[0])


def test_a_piece_in_a_worker_faults_no_more_pages_than_here(client):
    """The same piece of a 100-DOF family (200 states: its arrays, 640 kB, are above glibc's
    128 kB mmap threshold) run here and on a worker of brakectl's local cluster: the same
    answer, one BLAS thread on both, and about the same minor page faults. Reference: this
    process, whose allocator keeps glibc's default (dynamic) mmap threshold. Measured: 5.6k
    faults here, 5.9k in the worker; 51k in a worker of dask's default LocalCluster
    (MALLOC_TRIM_THRESHOLD_=65536 fixes the threshold: each array a fresh mmap, zeroed
    page by page by the kernel). "Here" is a fresh interpreter, as the worker is: a long-lived
    test process (an xdist worker after other tests) may serve the piece from a heap that is
    already mapped, and fault far less."""
    import pickle
    import subprocess
    import sys

    if not hasattr(__import__("resource"), "RUSAGE_THREAD"):
        pytest.skip("no per-thread page fault count on this system")
    make = ("brakectl.hidden_brakes(4, 92, seed=19, speed_range=(0.5, 3000), "
            "frequency_band=(30, 5000), extra_hz=(50, 5000), gyroscopic=0.05)[0].dense()")
    fam = eval(make, {"brakectl": brakectl})
    code = ("import pickle, sys, brakectl\n"
            "from brakectl.stability.engines import distributed as dist\n"
            f"p = dist.run_piece('scan', {make}, 100.0, 130.0)\n"
            "sys.stdout.buffer.write(pickle.dumps(p))\n")
    here = pickle.loads(subprocess.run([sys.executable, "-c", code], capture_output=True,
                                       check=True).stdout)
    there = client.submit(dist.run_piece, "scan", fam, 100.0, 130.0, pure=False).result()
    assert here.failure is None and there.failure is None and there.ends == here.ends
    _same(list(there.crossings), list(here.crossings), rtol=0)
    assert here.blas_threads == there.blas_threads == 1
    assert 0 < there.page_faults < 2 * here.page_faults


def test_work_profile_weighs_crossings_where_the_count_changes():
    """The pilot's cost model against its closed form: a constant density ``d`` (samples per
    unit of ``log s``) times the engine's share, plus CROSSING_SAMPLES per unit of count
    change spread evenly in ``log s`` between the two pilot speeds around it. Over 1..1000
    with d = 5, share 0.5 and counts 0, 4, 4, 6 at 1, 10, 100, 1000: total 2.5 ln 1000 +
    6 C; the cut of two equal pieces where 2.5 u + 4 C = total / 2 (u = log s, in 10..100).
    Achieved: 1.6e-5 (the trapezoidal rule on the steps at 10 and 100) and 5e-4 (65 points)."""
    import math

    speeds, dens, counts = [1.0, 10.0, 100.0, 1000.0], [5.0] * 4, [0, 4, 4, 6]
    c = dist.CROSSING_SAMPLES
    _, cum = dist.work_profile(1.0, 1000.0, speeds, dens, 3001, counts, share=0.5)
    total = 2.5 * math.log(1000.0) + 6 * c
    assert cum[-1] == pytest.approx(total, rel=3e-5)
    cut = math.exp((total / 2 - 4 * c) / 2.5)
    pts = dist.balanced_split_points(1.0, 1000.0, 2, speeds, dens, counts, 0.5)
    assert pts[0] == 1.0 and pts[2] == 1000.0 and pts[1] == pytest.approx(cut, rel=1e-3)


def _dead_address() -> str:
    with socket.socket() as s:  # a port that was free a moment ago: nothing listens there
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    return f"tcp://127.0.0.1:{port}"


def test_unreachable_scheduler_is_a_one_line_error(monkeypatch, capsys):
    monkeypatch.setattr(cluster_module, "CONNECT_TIMEOUT", 0.5)
    address = _dead_address()
    paper = brakectl.preset("paper")  # an address is connected to whatever the model
    with pytest.raises(ValueError, match=f"cannot reach the dask scheduler at '{address}'"):
        brakectl.critical_speeds(paper, scheduler=address)
    with pytest.raises(ValueError, match="cannot reach the dask scheduler"):
        brakectl.critical_values(paper, "mu", (0.0, 1.0), speed=7.0, scheduler=address)
    for argv in (["critical-speed"], ["critical-value", "--vary", "mu=0:1", "--speed", "7"],
                 ["boundary", "--vary", "mu=0.2:0.4:3"],
                 ["chart", "--x", "speed=1:20", "--y", "mu=0.1:0.6"]):
        code = cli.main([*argv, "--scheduler", address])
        err = capsys.readouterr().err
        assert code == 2 and err.count("\n") == 1 and "cannot reach the dask scheduler" in err


def test_bad_cluster_arguments_are_one_line_errors(capsys):
    paper = brakectl.preset("paper")
    with pytest.raises(ValueError, match="give scheduler='local' with it"):
        brakectl.critical_speeds(paper, workers=2)
    with pytest.raises(ValueError, match="workers must be a whole number >= 1"):
        brakectl.critical_speeds(paper, scheduler="local", workers=0)
    with pytest.raises(ValueError, match="scheduler must be a distributed.Client"):
        brakectl.stability_boundary(paper, "mu", [0.3], scheduler=3)
    code = cli.main(["critical-speed", "--scheduler", "tcp://127.0.0.1:1", "--workers", "2"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "has its own workers" in err


def test_small_model_runs_here_with_a_note(capsys):
    """The 2-DOF brake with a local cluster asked for: the exact Hurwitz count here, no
    cluster started, the same answer, and one note on stderr."""
    import json

    code = cli.main(["critical-speed", "--json"])
    plain = json.loads(capsys.readouterr().out)
    code = cli.main(["critical-speed", "--json", "--workers", "2"])
    out = capsys.readouterr()
    assert code == 0 and json.loads(out.out) == plain
    assert out.err.count("\n") == 1 and "no cluster used" in out.err


# The last tests: they kill worker processes (the nannies start new ones, seconds later).


class KillOnce(WorkerPlugin):
    """SIGKILLs its worker process when the first piece of the distributed scan starts
    there (once per marker file: a machine lost mid-scan), after writing its pid and the
    piece's key to the marker; every start of a piece is logged to ``log`` (one line each)."""

    name = "kill-once-scan"

    def __init__(self, marker, log):
        self.marker, self.log = marker, log

    def transition(self, key, start, finish, **kwargs):
        if finish != "executing" or "brakectl-scan" not in str(key):
            return
        with open(self.log, "a") as f:
            f.write(f"{key}\n")
        try:
            fd = os.open(self.marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            return
        os.write(fd, f"{os.getpid()} {key}".encode())
        os.close(fd)
        os.kill(os.getpid(), signal.SIGKILL)  # no cleanup: the nanny starts a new process


def _alive(pid: int, wait: float = 20.0) -> bool:
    """Whether process ``pid`` still runs after up to ``wait`` seconds: a SIGKILLed worker is
    a zombie (``os.kill(pid, 0)`` succeeds) until its nanny reaps it, which on a loaded
    machine can take a while; a zombie counts as dead."""
    import time

    end = time.monotonic() + wait
    while True:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return False
        try:
            with open(f"/proc/{pid}/stat") as f:
                if f.read().rsplit(")", 1)[1].split()[0] in ("Z", "X"):
                    return False
        except OSError:
            return False
        if time.monotonic() > end:
            return True
        time.sleep(0.1)


def test_worker_killed_mid_scan_costs_only_its_piece(client, hidden, serial, tmp_path):
    fam, exact = hidden
    ref, _, ref_info = dist.distributed_crossings(client, fam, *RANGE)
    pids = set(client.run(os.getpid).values())
    marker, log = tmp_path / "killed", tmp_path / "started"
    client.register_plugin(KillOnce(str(marker), str(log)))
    try:
        crossings, ends, info = dist.distributed_crossings(client, fam, *RANGE)
    finally:
        client.unregister_worker_plugin("kill-once-scan")
    pid, key = marker.read_text().split()
    pid = int(pid)
    assert pid in pids and not _alive(pid)  # a worker process of the scan really died
    started = log.read_text().split()
    # the killed piece ran twice (killed at its start, then on a live worker), every other
    # piece once: the loss cost that one sub-interval, and the client submitted nothing more
    assert started.count(key) == 2
    assert all(started.count(k) == 1 for k in set(started) - {key})
    assert len(set(started)) == info.tasks_run == len(info.piece_seconds)
    assert info.split_points == ref_info.split_points  # the same pieces
    assert [c.value for c in crossings] == [c.value for c in ref]  # the lost piece redone
    _same(crossings, serial[0])
    assert [c.value for c in crossings] == pytest.approx(exact, rel=1e-12)
    assert ends == serial[1]


def test_a_piece_that_keeps_killing_its_worker_is_an_error(client, hidden, tmp_path):
    """Past the scheduler's allowed-failures (0 here, 3 by default) the lost piece is a
    one-line CertificationError naming it (dask's KilledWorker), nothing reported."""
    fam, _ = hidden
    scheduler = client.cluster.scheduler  # the LocalCluster's scheduler, in this process
    allowed = scheduler.allowed_failures
    marker = tmp_path / "killed"
    scheduler.allowed_failures = 0
    client.register_plugin(KillOnce(str(marker), str(tmp_path / "started")))
    try:
        with pytest.raises(CertificationError, match=r"^the piece [0-9.]+\.\.[0-9.]+ of the "
                           r"scan lost its worker more times than the scheduler allows"):
            dist.distributed_crossings(client, fam, *RANGE)
    finally:
        client.unregister_worker_plugin("kill-once-scan")
        scheduler.allowed_failures = allowed
    assert not _alive(int(marker.read_text().split()[0]))
