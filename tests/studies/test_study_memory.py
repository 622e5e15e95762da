"""The study's combine streams: its memory does not grow with the number of samples.

A study of 100 batches of 1000 samples at 50 speeds (about 100 MB as netCDF, more as an
xarray dataset) whose batches are all on disk (the parts folder of an interrupted study) is
resumed in a fresh process: ``brakectl.study(..., resume=True)`` combines the batches into
the output file and ``brakectl.propensity`` summarises it. The process's peak resident set
(``VmHWM``, reset just before by ``/proc/self/clear_refs``; not ``ru_maxrss``, which keeps the
peak of the process that started it) above its resident set just before is what the combine
and the summary cost; holding the dataset, as the combine did before, costs at least its size
(twice: the batches and their concatenation). The batches have crossing widths 1, 2 and 3 in
turn; the output is checked row by row against each batch file, read by xarray (the combine
copies raw netCDF values with the netCDF4 library).
"""

import json
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

import brakectl
from brakectl.studies.scatter import scatter_from_dict
from brakectl.studies.study import _fingerprint, evaluate_batch

N_BATCHES, BATCH = 100, 1000
SPEEDS = np.linspace(1.0, 100.0, 50)
SCATTER = {"sampling": {"method": "random", "n": N_BATCHES * BATCH, "seed": 3},
           "scatter": {"brake": {"mu": {"dist": "uniform", "low": 0.25, "high": 0.45}}}}

CHILD = """
import json, sys
import netCDF4, numpy, xarray
import brakectl
from brakectl.studies.scatter import scatter_from_dict
import scipy.sparse, scipy.special, scipy.stats  # what the study imports, before measuring
import brakectl.models.paramfile, brakectl.studies.study, brakectl.studies.summary


def status(key):  # kB -> bytes, from the kernel's accounts of this process
    with open("/proc/self/status") as fh:
        return next(int(line.split()[1]) * 1024 for line in fh if line.startswith(key))


scatter, out, batch = json.loads(sys.argv[1]), sys.argv[2], int(sys.argv[3])
speeds = numpy.linspace(1.0, 100.0, 50)
with xarray.open_dataset(out + ".parts/batch-000000.nc", engine="netcdf4") as warm:
    warm.load()  # the netCDF and HDF5 libraries' own start-up, before measuring
with open("/proc/self/clear_refs", "w") as fh:
    fh.write("5")  # the peak (VmHWM) restarts from the resident set now
before = status("VmRSS:")
ds = brakectl.study(brakectl.preset("paper"), scatter_from_dict(scatter), speeds,
                    batch_size=batch, out=out, resume=True, progress=False)
p = brakectl.propensity(ds)
peak = status("VmHWM:")
print(json.dumps({"extra": peak - before, "n_ok": p.n_ok, "fraction": p.fraction.tolist(),
                  "resumed": int(ds.attrs["batches_resumed"])}))
"""


def _batch(template: xr.Dataset, b: int) -> xr.Dataset:
    """Batch ``b``: the template's rows (a real evaluated batch) under the sample indices
    of batch ``b``, with ``1 + b % 3`` crossings (the extra columns carry distinct values)."""
    rows = np.arange(BATCH) % template.sizes["sample"]
    part = template.isel(sample=rows).assign_coords(
        sample=np.arange(b * BATCH, (b + 1) * BATCH, dtype=np.int64))
    width = 1 + b % 3
    extra = {}
    for v in ("crossing_speed", "crossing_frequency", "crossing_direction"):
        x = np.repeat(part[v].values[:, :1], width, axis=1)
        x[:, 1:] = (np.arange(1, width) + b) if v != "crossing_direction" else -1
        extra[v] = (("sample", "crossing"), x, part[v].attrs)
    return part.drop_vars(list(extra)).assign(extra)[list(template.data_vars)]


@pytest.mark.slow
def test_combine_memory_is_bounded(tmp_path):
    scatter = scatter_from_dict(SCATTER)
    template = evaluate_batch(brakectl.preset("paper"), scatter, SPEEDS, (0.01, 1e4), 0, 50)
    assert set(template.status.values) == {"ok"} and template.sizes["crossing"] == 1
    out = tmp_path / "big.nc"
    parts = tmp_path / "big.nc.parts"
    parts.mkdir()
    key = _fingerprint(brakectl.preset("paper"), scatter, SPEEDS, (0.01, 1e4), BATCH)
    (parts / "study.json").write_text(json.dumps({"fingerprint": key, "batches": N_BATCHES}))
    size = 0
    squeal = np.zeros(len(SPEEDS))
    for b in range(N_BATCHES):
        part = _batch(template, b)
        part.to_netcdf(parts / f"batch-{b:06d}.nc", engine="netcdf4")
        size += part.nbytes
        squeal += (part.unstable_poles.values > 0).sum(axis=0)
    assert size > 90e6  # the dataset, in memory

    run = subprocess.run([sys.executable, "-c", CHILD, json.dumps(SCATTER), str(out),
                          str(BATCH)], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    got = json.loads(run.stdout)
    # achieved: ~20 MB (one batch of ~1 MB, a 16384-sample slice of the summary, the netCDF
    # library's buffers); the combine that held the dataset took > 2 x 90 MB
    assert got["extra"] < 0.3 * size, (got["extra"], size)
    assert got["resumed"] == N_BATCHES and got["n_ok"] == N_BATCHES * BATCH
    assert got["fraction"] == pytest.approx((squeal / (N_BATCHES * BATCH)).tolist(), abs=0)

    assert not parts.exists()
    with xr.open_dataset(out, engine="netcdf4") as ds:
        assert ds.sizes == {"sample": N_BATCHES * BATCH, "speed": 50, "crossing": 3}
        for b in (0, 1, 2, 50, 99):  # widths 1, 2, 3, 3, 1
            part = _batch(template, b)
            rows = ds.isel(sample=slice(b * BATCH, (b + 1) * BATCH))
            w = part.sizes["crossing"]
            for v in part.variables:
                x, y = rows[v].values, part[v].values
                if "crossing" in part[v].dims:
                    fill = 0 if v == "crossing_direction" else np.nan
                    assert np.array_equal(x[:, w:], np.full((BATCH, 3 - w), fill),
                                          equal_nan=True), v
                    x = x[:, :w]
                assert np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), (b, v)
