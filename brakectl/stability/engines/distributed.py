"""The certified scan on a dask cluster: independent sub-intervals of the range as tasks.

``[lo, hi]`` is cut at split points ``lo = p_0 < p_1 < ... < p_k = hi`` of equal expected
work (a pilot: the dense scan's certified step length at a few speeds, as tasks,
:func:`balanced_split_points`), and each piece ``[p_i, p_i+1]`` is one task: the engine of
:data:`ENGINES` (the certified interval scan,
:func:`~brakectl.stability.engines.interval_certificate.scan_crossings`, or the block scan,
:func:`~brakectl.stability.engines.block_scan.block_scan_crossings`) run on it,
returning its crossings and the unstable counts at its two ends. A task is a pure function
of the family and its piece, so a worker lost mid-scan costs only the piece it held: the
scheduler runs it again elsewhere, with the same answer.

The pieces are joined only when they agree (else the split point is moved and its two
neighbours scanned again, at most :data:`MOVES` times):

* each piece's crossings account for the unstable counts at its own ends;
* the count at every shared split point is the same from both neighbours (both count the
  eigenvalues of the same matrix);
* no crossing (a pair through the axis or a real pole through 0) lies within
  :data:`SPLIT_GUARD` (relative) of a split point, and no piece failed to certify: a split
  point on a crossing, or closer to it than the solver resolves, is moved away, so a
  crossing is never reported at a piece's end, nor counted by two pieces.

The whole then passes :func:`brakectl.stability.engines.table.account` as a serial scan
does: the net crossings turn the count at ``lo`` into the count at ``hi``. Divergences (real
poles through 0, :mod:`brakectl.stability.engines.divergence`) are found by each task on its
own piece (inclusive ends: one on a split point would be found twice, and is moved off).

Below :data:`DISTRIBUTE_ABOVE_STATES` states the front doors scan serially whatever
``scheduler`` says (a piece's fixed costs, the cluster's start and the model's transfer
outweigh the gain; ``docs/distributed.md`` has the measured costs).
"""

from __future__ import annotations

import contextlib
import math
import time
import uuid
from dataclasses import dataclass

from brakectl.models.family import SpeedFamily
from brakectl.stability.certification import CertificationError
from brakectl.stability.engines.cluster import LOCAL, check_scheduler, session, worker_count
from brakectl.stability.engines.table import Problem, Run, _scan_sweep, account


def _scan(family, lo, hi):
    from brakectl.stability.engines.interval_certificate import scan_crossings

    return scan_crossings(family, lo, hi)


def _block(family, lo, hi):
    from brakectl.stability.engines.block_scan import block_scan_crossings

    return block_scan_crossings(family, lo, hi)


ENGINES = {"scan": _scan, "block": _block}
"""The engines that run on a piece of the range, by the name of
:data:`brakectl.stability.engines.table.ENGINES`: ``f(family, lo, hi) -> (crossings,
(count at lo, count at hi))``."""

DISTRIBUTE_ABOVE_STATES = 200
"""Models of more states than this (100 DOF of a quadratic model) are scanned on the cluster
when a ``scheduler`` is given; smaller ones serially (the dense scan of the 200-state
``disk_brake100`` takes about 1 s, less than a local cluster takes to start)."""

TASKS_PER_WORKER = {"scan": 2, "block": 1}
"""Pieces per worker thread, by engine. For the dense scan more than one, so that a worker
done with a cheap piece takes another while a piece the pilot underestimated is still
running; not many more, since every piece samples its own ends and starts its steps afresh
(4 pieces of the 208-state F100 over 0.5..3000 rad/s took 597 samples, the whole range 594;
of F400 over 5..20 rad/s, 31 and 27; 6 pieces of the 28-DOF hidden family over 0.5..3000
rad/s, 697 and 570). For the block scan one: each piece pays its own anchors (full
decompositions), and F400 over 0.5..3000 rad/s took 31 s of CPU in 4 pieces, 24.8 s in 2
(27.3 s serially), so the balance is left to the pilot's cost model."""

SPLIT_GUARD = 1e-9
"""A crossing closer than this (relative) to a split point moves the split point: the
crossing solver resolves a crossing to about 1e-12, so a piece's end this close could be
on either side of it."""

MOVES = 2
"""Times a split point is moved before the pieces' disagreement is an error."""

MOVE_FRACTION = 0.1
"""A moved split point goes up by this fraction of its (logarithmic) distance to the next."""

PILOT_MIN = 4
"""Pilot speeds at least; else two per worker (two rounds of the cluster)."""

ENGINE_SHARE = {"scan": 1.0, "block": 0.04}
"""Cost of the engine per sample of the dense scan, in full samples (one decomposition with
its clear radius, a pilot sample): 1 for the dense scan itself; for the block scan, whose
near-block samples are small, 0.04. With :data:`CROSSING_SAMPLES` a fit to F400 (800 states)
and F1000 (2008) over 0.5..3000 rad/s with the 4-speed pilot of 2 workers, one piece each
side of a cut (CPU seconds; the 4 crossings below the cut): F400 cut at 277 rad/s 10.05 +
14.76, at 631 11.54 + 15.21, at 915 14.24 + 13.09, at 799 (the constants now) 12.56 +
12.87; F1000 at 915 175.8 + 146.5, at 799 163.2 + 137.2 (analyses/README.md, dask
section). A heuristic for the balance, not a bound."""

CROSSING_SAMPLES = 0.5
"""Cost of a crossing in full samples per unit of change of the unstable count between two
pilot speeds (a pair through the axis changes it by 2): its solve and certification on the
full model. Fitted with :data:`ENGINE_SHARE` (0.3 put both families' cut at 915 rad/s,
where the lower piece, holding the crossings, was 8 % and 20 % the heavier)."""


def states(family) -> int:
    """The state dimension: ``2 n`` of a quadratic family, ``n`` of a first-order one."""
    return 2 * family.n if isinstance(family, SpeedFamily) else family.n


def pays(family) -> bool:
    """True when the scan of ``family`` is worth distributing (:data:`DISTRIBUTE_ABOVE_STATES`)."""
    return family is not None and states(family) > DISTRIBUTE_ABOVE_STATES


@contextlib.contextmanager
def scan_session(scheduler, workers, family, engine: str | None = "scan"):
    """The client a front door scans ``family`` with by ``engine`` (``None`` where the
    scan stays serial): a cluster only for an engine of :data:`ENGINES` and a model that
    :func:`pays`; a local cluster is not started otherwise, but an address is connected to
    whatever the model, so that a wrong one is reported at once (a one-line ``ValueError``),
    not at the first large model."""
    check_scheduler(scheduler, workers)
    distribute = scheduler is not None and engine in ENGINES and pays(family)
    if not distribute and (scheduler is None or scheduler == LOCAL):
        yield None
        return
    with session(scheduler, workers) as client:
        yield client if distribute else None


@dataclass(frozen=True)
class PieceResult:
    """What a task returns: the crossings of ``[lo, hi]`` and the counts at its ends, or why
    it could not be certified (``failure``); ``seconds`` of the engine on its worker (wall
    clock) and ``cpu_seconds`` of its process (on a loaded machine the wall clock counts the
    waits for a core, the CPU time only the piece's own work), of which ``system_seconds``
    in the kernel; ``page_faults``: the minor page faults of the thread that ran it (pages
    the kernel mapped and zeroed for it: the cost of a worker that returns freed arrays to
    the system, :data:`~brakectl.stability.engines.cluster.WORKER_ENVIRON`; -1 where the
    system does not count them per thread); ``blas_threads``: the most threads a BLAS
    library of the worker was set to inside the engine's BLAS limit
    (:func:`~brakectl.models.family.one_blas_thread`)."""

    lo: float
    hi: float
    crossings: tuple = ()
    ends: tuple[int, int] | None = None
    failure: str | None = None
    seconds: float = 0.0
    cpu_seconds: float = 0.0
    system_seconds: float = 0.0
    page_faults: int = -1
    blas_threads: int = 0


def _thread_faults() -> int:
    """Minor page faults of the calling thread so far (-1 without ``RUSAGE_THREAD``)."""
    import resource

    who = getattr(resource, "RUSAGE_THREAD", None)
    return -1 if who is None else resource.getrusage(who).ru_minflt


def _blas_threads() -> int:
    """The most threads any loaded BLAS library is set to (0: none found)."""
    from threadpoolctl import threadpool_info

    return max((d["num_threads"] for d in threadpool_info() if d["user_api"] == "blas"),
               default=0)


def run_piece(engine: str, family, lo: float, hi: float) -> PieceResult:
    """The engine ``engine`` on ``[lo, hi]`` (a pure function: a dask task)."""
    import os

    import numpy as np

    from brakectl.models.family import one_blas_thread

    with one_blas_thread():  # the engines' own limit (re-entered inside them), to report it
        blas = _blas_threads()
    f0 = _thread_faults()
    t0, c0, s0 = time.perf_counter(), time.process_time(), os.times().system
    try:
        crossings, ends = ENGINES[engine](family, lo, hi)
        crossings, ends = account(family, crossings, lo, hi, ends=ends)
        failure = None
    except (CertificationError, np.linalg.LinAlgError) as exc:
        crossings, ends, failure = (), None, str(exc)
    f1 = _thread_faults()
    return PieceResult(lo, hi, tuple(crossings), ends, failure,
                       seconds=time.perf_counter() - t0, cpu_seconds=time.process_time() - c0,
                       system_seconds=os.times().system - s0,
                       page_faults=-1 if f0 < 0 else f1 - f0, blas_threads=blas)


def split_points(lo: float, hi: float, pieces: int) -> list[float]:
    """``pieces + 1`` points from ``lo`` to ``hi``, uniform in the logarithm."""
    r = math.log(hi / lo)
    return [lo] + [lo * math.exp(r * i / pieces) for i in range(1, pieces)] + [hi]


PILOT_CLIP = 10.0
"""A pilot density above this many times the second largest is clipped to it (a pilot
speed on or next to a crossing has a clear radius near 0: a spike, not a cost)."""


def pilot_sample(family, s: float) -> tuple[float, int, float]:
    """``(density, count, cpu)`` at ``s`` (a dask task): the dense scan's samples per unit of
    ``log s`` near ``s``, ``s / h`` with ``h`` the certified clear radius of one sample there
    (:func:`~brakectl.stability.engines.interval_certificate.clear_radius`), the unstable
    count of that sample (where it changes between pilot speeds, crossings lie between), and
    the CPU seconds of its process it took."""
    from brakectl.models.family import one_blas_thread
    from brakectl.stability.engines.interval_certificate import Parts, clear_radius, sample

    c0 = time.process_time()
    with one_blas_thread():
        S = sample(Parts.of(family), s)
        h = clear_radius(S, 0.05 * s)
    return (s / h if h > 0 else math.inf), S.count, time.process_time() - c0


def work_profile(lo: float, hi: float, speeds, densities, points: int = 257, counts=None,
                 share: float = 1.0):
    """``(u, cum)``: ``points`` values of ``u = log s`` from ``lo`` to ``hi`` and the expected
    work from ``lo`` up to each, in full samples: ``share`` (:data:`ENGINE_SHARE`) times the
    dense scan's samples, the pilot ``densities`` at ``speeds`` (samples per unit of ``log
    s``, :func:`pilot_sample`; spikes clipped, :data:`PILOT_CLIP`) interpolated linearly in
    ``log`` of both and integrated by the trapezoidal rule; plus, with the pilot's unstable
    ``counts``, :data:`CROSSING_SAMPLES` per unit of count change between two pilot speeds,
    spread evenly (in ``log s``) between them. With ``share = 1`` and no counts, ``cum[-1]``
    estimates the dense scan's samples of the whole range
    (``analyses/benchmark_distributed.py`` checks it against a count)."""
    import numpy as np

    d = np.asarray(densities, dtype=float)
    finite = np.sort(d[np.isfinite(d)])
    cap = PILOT_CLIP * (finite[-2] if finite.size > 1 else finite[-1] if finite.size else 1.0)
    d = np.clip(np.where(np.isfinite(d), d, cap), 1e-300, cap)
    u = np.linspace(math.log(lo), math.log(hi), points)
    logs = np.log(np.asarray(speeds, dtype=float))
    rho = share * np.exp(np.interp(u, logs, np.log(d)))
    if counts is not None:
        for a, b, jump in zip(logs[:-1], logs[1:], np.abs(np.diff(counts)), strict=True):
            rho = rho + np.where((u >= a) & (u <= b), CROSSING_SAMPLES * jump / (b - a), 0.0)
    return u, np.concatenate([[0.0], np.cumsum(0.5 * (rho[1:] + rho[:-1]) * np.diff(u))])


def balanced_split_points(lo: float, hi: float, pieces: int, speeds, densities,
                          counts=None, share: float = 1.0) -> list[float]:
    """Split points cutting ``[lo, hi]`` into ``pieces`` of equal expected cost: the
    :func:`work_profile` of the pilot cut at equal quantiles.

    The certified scan's clear radius grows with the speed where the poles move slowly, and
    is bounded where a speed-proportional term (e.g. gyroscopic coupling) moves them fast:
    in 0.5..3000 rad/s of a hidden in-band family 3 samples per unit of ``log s`` at the low
    end, 900 at the top, so pieces uniform in ``log s`` leave one piece with most of the work.
    For the block scan, whose samples are cheap, the crossings (``counts``) weigh as much:
    without them F400's piece holding its four crossings took 11.5 s of CPU, the other three
    6-7 s each.
    """
    import numpy as np

    u, cum = work_profile(lo, hi, speeds, densities, 64 * pieces + 1, counts, share)
    cuts = np.interp(cum[-1] * np.arange(1, pieces) / pieces, cum, u)
    inner = [float(math.exp(c)) for c in cuts]
    return [lo] + [min(max(x, lo), hi) for x in inner] + [hi]


def _bad_split(left: PieceResult, right: PieceResult, p: float) -> str | None:
    """Why the split point ``p`` between two pieces must move, or ``None``."""
    for piece in (left, right):
        if piece.failure is not None:
            return piece.failure
    if left.ends[1] != right.ends[0]:
        return (f"the unstable count at {p:.10g} is {left.ends[1]} from below and "
                f"{right.ends[0]} from above")
    near = [c for c in left.crossings + right.crossings
            if abs(c.value - p) <= SPLIT_GUARD * abs(p)]
    if near:
        return f"a crossing at {near[0].value:.12g} lies on the split point {p:.12g}"
    return None


@dataclass(frozen=True)
class Distribution:
    """How a distributed scan ran: its final split points, the seconds of each piece on its
    worker (wall clock, and CPU time of the worker process, of which system time), its page
    faults and BLAS threads (:class:`PieceResult`), how many pieces were run (moved split
    points scan two again), the workers, and the pilot's speeds, wall seconds and the CPU
    seconds of each of its samples."""

    split_points: tuple[float, ...]
    piece_seconds: tuple[float, ...]
    tasks_run: int
    moved: int
    workers: int
    pilot_speeds: tuple[float, ...] = ()
    pilot_seconds: float = 0.0
    piece_cpu_seconds: tuple[float, ...] = ()
    piece_system_seconds: tuple[float, ...] = ()
    piece_page_faults: tuple[int, ...] = ()
    piece_blas_threads: tuple[int, ...] = ()
    pilot_cpu_seconds: tuple[float, ...] = ()

    def to_dict(self) -> dict:
        return {"pieces": len(self.piece_seconds), "workers": self.workers,
                "tasks_run": self.tasks_run, "moved_split_points": self.moved,
                "split_points": list(self.split_points),
                "piece_seconds": list(self.piece_seconds),
                "piece_cpu_seconds": list(self.piece_cpu_seconds),
                "piece_system_seconds": list(self.piece_system_seconds),
                "piece_page_faults": list(self.piece_page_faults),
                "piece_blas_threads": list(self.piece_blas_threads),
                "pilot_speeds": list(self.pilot_speeds), "pilot_seconds": self.pilot_seconds,
                "pilot_cpu_seconds": list(self.pilot_cpu_seconds)}


def distributed_crossings(client, family, lo: float, hi: float, engine: str = "scan",
                          pieces: int | None = None, splits=None):
    """Every crossing in ``[lo, hi]`` with the counts at its ends, scanned piecewise on the
    cluster of ``client`` (module docstring): ``(crossings, ends, Distribution)``.

    ``pieces`` defaults to :data:`TASKS_PER_WORKER` (of ``engine``) per worker thread, cut
    where the pilot says the work is even; ``splits`` gives the interior split points
    instead (increasing, inside the range; still moved off a crossing).

    Raises
    ------
    CertificationError
        A piece that cannot be certified wherever its split points are (the message is the
        engine's), neighbours that still disagree after :data:`MOVES` moves, or a piece
        whose worker died more often than the scheduler's ``allowed-failures`` (dask's
        ``KilledWorker``: a piece that kills every worker it runs on, e.g. out of memory).
    """
    from distributed import KilledWorker, as_completed

    if engine not in ENGINES:
        raise ValueError(f"engine {engine!r} does not run on pieces of the range; these do: "
                         f"{', '.join(sorted(ENGINES))}")
    workers = worker_count(client)
    k = max(1, pieces if pieces is not None else TASKS_PER_WORKER[engine] * workers)
    run = uuid.uuid4().hex[:8]  # fresh keys per run (as studies: no run shares another's)
    fam_f = client.scatter(family, broadcast=True, hash=False)
    pilot, pilot_cpu = (), ()
    t0 = time.perf_counter()
    if splits is not None:
        pts = [lo, *sorted(float(x) for x in splits), hi]
        if any(not a < b for a, b in zip(pts[:-1], pts[1:], strict=True)):
            raise ValueError(f"split points must lie strictly inside {lo:g}..{hi:g}, "
                             f"each once, got {list(splits)!r}")
    elif k > 1:  # a pilot: the scan's step length at a few speeds, cut where the work is even
        pilot = split_points(lo, hi, max(PILOT_MIN, 2 * workers) - 1)
        got = client.gather([client.submit(pilot_sample, fam_f, s,
                                           key=f"brakectl-pilot-{run}-{i}")
                             for i, s in enumerate(pilot)])
        pts = balanced_split_points(lo, hi, k, pilot, [g[0] for g in got],
                                    [g[1] for g in got], ENGINE_SHARE[engine])
        pilot_cpu = tuple(g[2] for g in got)
    else:
        pts = [lo, hi]
    pilot_seconds = time.perf_counter() - t0
    moves = [0] * len(pts)
    done: dict[tuple[float, float], PieceResult] = {}
    tasks = 0
    try:
        while True:
            todo = [(a, b) for a, b in zip(pts[:-1], pts[1:], strict=True)
                    if (a, b) not in done]
            futures = [client.submit(run_piece, engine, fam_f, a, b,
                                     key=f"brakectl-scan-{run}-{tasks + i}")
                       for i, (a, b) in enumerate(todo)]
            tasks += len(futures)
            try:
                for fut in as_completed(futures):
                    try:
                        piece = fut.result()
                    except KilledWorker:
                        a, b = todo[futures.index(fut)]
                        raise CertificationError(
                            f"the piece {a:.6g}..{b:.6g} of the scan lost its worker more "
                            "times than the scheduler allows (allowed-failures): nothing "
                            "reported") from None
                    done[(piece.lo, piece.hi)] = piece
                    fut.release()
            finally:
                client.cancel(futures)
            got = [done[(a, b)] for a, b in zip(pts[:-1], pts[1:], strict=True)]
            if len(got) == 1 and got[0].failure is not None:
                raise CertificationError(got[0].failure)
            bad = {}
            for i in range(1, len(pts) - 1):
                why = _bad_split(got[i - 1], got[i], pts[i])
                if why is not None:
                    bad[i] = why
            if not bad:
                break
            for i, why in bad.items():
                if moves[i] >= MOVES:
                    failed = [g.failure for g in (got[i - 1], got[i]) if g.failure]
                    raise CertificationError(failed[0] if failed else
                                             f"pieces of the scan disagree: {why}")
                moves[i] += 1
                pts[i] = pts[i] * (pts[i + 1] / pts[i]) ** MOVE_FRACTION
    finally:
        client.cancel([fam_f])
    crossings = [c for g in got for c in g.crossings]
    ends = (got[0].ends[0], got[-1].ends[1])
    crossings, ends = account(family, crossings, lo, hi, ends=ends)
    return crossings, ends, Distribution(tuple(pts), tuple(g.seconds for g in got), tasks,
                                         sum(moves), workers, tuple(pilot), pilot_seconds,
                                         tuple(g.cpu_seconds for g in got),
                                         tuple(g.system_seconds for g in got),
                                         tuple(g.page_faults for g in got),
                                         tuple(g.blas_threads for g in got), pilot_cpu)


def distributed_run(client, problem: Problem, engine: str = "scan", pieces: int | None = None
                    ) -> Run:
    """:meth:`Engine.run` of ``problem`` with the scan distributed: a speed sweep, or the
    first-order family of a sweep in another parameter (its values mapped back as a serial
    run does, :func:`~brakectl.stability.engines.table._scan_sweep`). ``details`` holds the
    :class:`Distribution`."""
    info = []

    def scan(family, lo, hi):
        crossings, ends, dist = distributed_crossings(client, family, lo, hi, engine, pieces)
        info.append(dist)
        return crossings, ends

    if problem.sweep is not None:
        r = _scan_sweep(problem.sweep, scan=scan)
        return Run(r.crossings, r.ends, details=info[0])
    crossings, ends = scan(problem.family, problem.lo, problem.hi)
    return Run(tuple(crossings), ends, details=info[0])
