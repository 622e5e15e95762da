"""Throughput of studies: samples per second, against a plain serial loop, and the
scheduler overhead per batch.

Two models:

* the paper's brake (2 DOF), scatter of ``mu``, ``alpha``, ``k``, ``d`` (Sobol');
* a 20-DOF speed family standing in for a finite-element-reduced brake: ten brake copies with
  separated inertias (``I_D1 = I_D2 = 0.16 (1 + 0.35 i)``), block-diagonal, built with
  ``SpeedFamily.from_terms`` with one named factor ``preload`` that sets the pad preload ``N0``
  of every copy (the friction terms of ``C1`` and ``K0``; scattered by ``[scatter.factors]``).

Contender: ``brakectl.studies.study.evaluate_batch`` on one core (vectorised over a batch), and
the whole ``brakectl.study`` on a local cluster of one worker per core (persisting every batch
to ``<out>.parts``). Reference: the plain loop a competent user writes, one
``critical_speeds(model.with_value(...))`` plus ``family.poles(speeds)`` per sample. Both do the
same work (every certified crossing in 0.01..1e4 rad/s and the least stable pole at 50 speeds),
timed the same way (best of 3, warm: CasADi functions built, cluster started).

Scheduler overhead per batch: the round trip of a no-op task on the warm cluster (best of 3,
200 tasks) plus the client's writing of one persisted batch of 1024 samples.
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

import numpy as np
import scipy.linalg

import brakectl
from brakectl.models.brake import brake_family
from brakectl.models.family import MATRICES, SpeedFamily
from brakectl.studies.scatter import scatter_from_dict
from brakectl.studies.study import evaluate_batch, study, write_batch

SPEEDS = np.linspace(1.0, 100.0, 50)
RANGE = (0.01, 1e4)
BRAKE_SCATTER = {"sampling": {"method": "sobol", "n": 4096, "seed": 1},
                 "scatter": {"brake": {
                     "mu": {"dist": "uniform", "low": 0.25, "high": 0.45},
                     "alpha": {"dist": "uniform", "low": "25 deg", "high": "35 deg"},
                     "k": {"dist": "normal", "mean": 6e6, "std": 6e5, "low": 0.0},
                     "d": {"dist": "lognormal", "median": 5.0, "sigma": 0.3}}}}
COPIES = 10


def copies(preload: float = 3000.0) -> SpeedFamily:
    """Block-diagonal brake copies with the named factor ``preload`` (stand-in FE model).

    The pad preload ``N0`` of the paper's brake enters its matrices affinely (the friction
    terms of ``C1`` and ``K0``), so ``base + preload * slope`` is every copy at
    ``N0 = preload``: the slope and base come from each copy's family at 1000 N and 2000 N.
    """
    base = brakectl.preset("paper")
    base_mats, slope_mats = [], []
    for i in range(COPIES):
        copy = base.with_value("I_D1", 0.16 * (1 + 0.35 * i)).with_value("I_D2",
                                                                          0.16 * (1 + 0.35 * i))
        f1, f2 = (brake_family(copy.with_value("N0", v)) for v in (1000.0, 2000.0))
        slope = {k: (getattr(f2, k) - getattr(f1, k)) / 1000.0 for k in MATRICES}
        slope_mats.append(slope)
        base_mats.append({k: getattr(f1, k) - 1000.0 * slope[k] for k in MATRICES})
    block = {k: scipy.linalg.block_diag(*[m[k] for m in base_mats]) for k in MATRICES}
    terms = {k: scipy.linalg.block_diag(*[m[k] for m in slope_mats]) for k in ("C1", "K0")}
    return SpeedFamily.from_terms(block, {"preload": terms}, {"preload": preload},
                                  dofs=tuple(f"q{j}" for j in range(2 * COPIES)))


FE_SCATTER = {"sampling": {"method": "sobol", "n": 64, "seed": 1},
              "scatter": {"factors": {"preload": {"dist": "uniform", "low": 2000.0,
                                                     "high": 4000.0}}}}


def best(fn, repeat=3) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def serial_loop(model, scatter, n):
    values = scatter.values(0, n)
    out = []
    for i in range(n):
        m = model
        for name in scatter.names:
            m = m.with_value(name, float(values[name][i]))
        fam = m if isinstance(m, SpeedFamily) else brake_family(m)
        cs = brakectl.critical_speeds(fam, RANGE)
        poles = fam.poles(SPEEDS)
        out.append((cs.critical_speed, poles.real.max(axis=1)))
    return out


def measure(label, model, scatter, n_serial, n_batch, batch, client, tmp):
    scatter = scatter.with_n(max(n_serial, n_batch))
    serial_loop(model, scatter, 2)
    evaluate_batch(model, scatter, SPEEDS, RANGE, 0, min(batch, n_batch))  # warm-up
    t_serial = best(lambda: serial_loop(model, scatter, n_serial)) / n_serial
    t_batch = best(lambda: evaluate_batch(model, scatter, SPEEDS, RANGE, 0, n_batch)) / n_batch
    s = scatter.with_n(n_batch)
    study(model, s, SPEEDS, batch_size=batch, client=client)  # warm the workers
    out = Path(tmp) / f"{label}.nc"

    def run():
        study(model, s, SPEEDS, batch_size=batch, client=client, out=out)
        out.unlink()

    t_study = best(run) / n_batch
    print(f"{label}: serial loop {1 / t_serial:9.1f} samples/s | one core, batched "
          f"{1 / t_batch:9.1f} samples/s ({t_serial / t_batch:.1f}x) | study on "
          f"{len(client.scheduler_info()['workers'])} workers {1 / t_study:9.1f} samples/s "
          f"({t_serial / t_study:.1f}x)")
    return t_serial, t_batch, t_study


def noop(i):
    return i


def main() -> None:
    from distributed import Client, LocalCluster

    workers = len(os.sched_getaffinity(0))
    print(f"machine: {workers} cores (load average {os.getloadavg()[0]:.1f})")
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                      dashboard_address=":0") as cluster, Client(cluster) as client, \
            tempfile.TemporaryDirectory() as tmp:
        measure("paper brake (2 DOF)", brakectl.preset("paper"),
                scatter_from_dict(BRAKE_SCATTER), 512, 4096, 1024, client, tmp)
        measure(f"{2 * COPIES}-DOF family", copies(), scatter_from_dict(FE_SCATTER),
                16, 16, 8, client, tmp)

        def round_trip():
            client.gather(client.map(noop, range(200), pure=False))

        round_trip()
        t_task = best(round_trip) / 200
        part = evaluate_batch(brakectl.preset("paper"), scatter_from_dict(BRAKE_SCATTER),
                              SPEEDS, RANGE, 0, 1024)
        path = Path(tmp) / "part.nc"
        t_write = best(lambda: write_batch(part, path))
        print(f"scheduler overhead per batch: task round trip {1e3 * t_task:.2f} ms + writing "
              f"one 1024-sample batch {1e3 * t_write:.1f} ms = {1e3 * (t_task + t_write):.1f} ms")


if __name__ == "__main__":
    main()
