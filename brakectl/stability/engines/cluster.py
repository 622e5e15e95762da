"""The dask.distributed client of a computation: a running cluster, a scheduler address, or a
local cluster started (and stopped) here.

One place for studies (:mod:`brakectl.studies.study`) and the distributed scan
(:mod:`brakectl.stability.engines.distributed`): how a local cluster is started (one
single-threaded worker process per core unless told, Ctrl-C reaching this process only),
how an address is connected to (a one-line ``ValueError`` when nothing answers within the
timeout), and how what was started here is closed. ``distributed`` is imported inside the
functions: ``import brakectl`` does not load dask.
"""

from __future__ import annotations

import contextlib
import os

CONNECT_TIMEOUT = 10.0
"""Seconds to wait for a scheduler given by address."""

LOCAL = "local"
"""The ``scheduler`` that starts a local cluster here (``workers`` processes)."""


PRE_SPAWN = "distributed.nanny.pre-spawn-environ"
"""dask's setting of the environment a worker process is spawned with."""

WORKER_ENVIRON = {"MALLOC_TRIM_THRESHOLD_": None}
"""What :func:`local_cluster` changes in :data:`PRE_SPAWN` (``None``: not set; dask's
default sets ``MALLOC_TRIM_THRESHOLD_=65536``, which turns off glibc's dynamic mmap threshold:
see :func:`local_cluster`). dask's ``OMP_NUM_THREADS=1``, ``OPENBLAS_NUM_THREADS=1`` stay."""


def cores() -> int:
    """CPUs this process may run on."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") \
        else os.cpu_count() or 1


def check_workers(workers) -> int | None:
    """``workers`` as a whole number >= 1 (``None`` kept: one per core), or a ``ValueError``."""
    if workers is None:
        return None
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be a whole number >= 1, got {workers!r}")
    return workers


def local_cluster(workers: int | None = None):
    """A client of a new local cluster: ``workers`` single-threaded worker processes
    (default one per core)."""
    import logging
    import signal
    import threading

    import dask
    from distributed import Client, LocalCluster

    # The worker processes are started with SIGINT ignored: a Ctrl-C on the terminal reaches
    # the whole process group, and this process alone should stop (keeping what is finished)
    # and close the cluster, without every worker printing its own KeyboardInterrupt
    # traceback. The cluster's own log lines (on an interruption: "still alive, killing",
    # heartbeat errors of workers being stopped) are silenced for the same reason; an error
    # inside a task still reaches the caller through its future.
    # The workers' statistical profiler (stack samples every 10 ms, for the dashboard) is
    # off: with it a piece of the scan took 1.6-1.8 s of CPU in a worker instead of 1.4 s
    # (the same piece 0.66 s in a plain process; 2 cores at load 14, with dask's
    # MALLOC_TRIM_THRESHOLD_ still set; without it, 0.1 s of the worker process's CPU per 2 s
    # of a piece of F400 at load 5, docs/distributed.md).
    # The workers are spawned without dask's MALLOC_TRIM_THRESHOLD_ (WORKER_ENVIRON): glibc
    # fixes its mmap threshold at 128 kB once any such variable is set, so every array of the
    # scan (an 800-state sample's are 10 MB) is a fresh mmap whose pages the kernel faults in
    # and zeroes: a piece of F400 took 11 times the page faults and 4 times the system time of
    # the same piece in a plain process (docs/distributed.md, "Where the overhead was").
    main = threading.current_thread() is threading.main_thread()
    old = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
    try:
        environ = {**dask.config.get(PRE_SPAWN), **WORKER_ENVIRON}
        with dask.config.set({"distributed.worker.profile.enabled": False,
                              PRE_SPAWN: environ}):
            cluster = LocalCluster(n_workers=workers or cores(), threads_per_worker=1,
                                   processes=True, dashboard_address=":0",
                                   silence_logs=logging.CRITICAL)
    finally:
        if main:
            signal.signal(signal.SIGINT, old)
    return Client(cluster)


def connect(scheduler, workers: int | None = None, timeout: float | None = None):
    """``(client, owned)``: a local cluster (``scheduler="local"``, ``workers`` processes), a
    client connected to an address (``"tcp://host:8786"``), or the given
    ``distributed.Client`` itself (``owned`` False: the caller's to close).

    Raises
    ------
    ValueError
        One line: no scheduler answers at the address within ``timeout`` seconds (default
        :data:`CONNECT_TIMEOUT`), ``workers`` given for a cluster that is not started here,
        or a ``scheduler`` that is neither.
    """
    check_scheduler(scheduler, workers)
    if scheduler == LOCAL:
        return local_cluster(workers), True
    timeout = CONNECT_TIMEOUT if timeout is None else timeout
    if isinstance(scheduler, str):
        from distributed import Client

        try:
            return Client(scheduler, timeout=timeout), True
        except (OSError, TimeoutError, ValueError) as exc:
            reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise ValueError(f"cannot reach the dask scheduler at {scheduler!r} within "
                             f"{timeout:g} s: {reason}") from None
    return scheduler, False


def close(client) -> None:
    """Close a client and the local cluster it started, if any."""
    cluster = client.cluster
    client.close()
    if cluster is not None:
        cluster.close()


def check_scheduler(scheduler, workers=None) -> None:
    """A one-line ``ValueError`` for a ``scheduler`` that is none of ``None``, ``"local"``, an
    address or a ``distributed.Client`` (checked without connecting, and without importing
    dask for a string), or ``workers`` without ``scheduler="local"``."""
    workers = check_workers(workers)
    if workers is not None and scheduler != LOCAL:
        if scheduler is None:
            raise ValueError(f"workers = {workers} sets the size of a local cluster: give "
                             "scheduler='local' with it")
        raise ValueError(f"workers = {workers} sets the size of a local cluster "
                         "(scheduler='local'); a running cluster has its own workers")
    if scheduler is None or isinstance(scheduler, str):
        return
    from distributed import Client

    if not isinstance(scheduler, Client):
        raise ValueError("scheduler must be a distributed.Client, an address "
                         f"('tcp://host:8786') or 'local', got {type(scheduler).__name__}")


@contextlib.contextmanager
def session(scheduler, workers: int | None = None, timeout: float | None = None):
    """The client of :func:`connect` for the ``with`` block (``None`` for ``scheduler=None``:
    no cluster), closed at its end when it was started here."""
    check_scheduler(scheduler, workers)
    if scheduler is None:
        yield None
        return
    client, owned = connect(scheduler, workers, timeout)
    try:
        yield client
    finally:
        if owned:
            close(client)


def worker_count(client) -> int:
    """Threads of the cluster's workers (at least 1: a cluster still starting)."""
    return max(1, sum(client.nthreads().values()))
