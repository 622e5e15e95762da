"""Studies: the certified crossings of every sample of a scatter, on dask.distributed.

A study splits the samples into batches. A batch is a pure task, a function of
``(model, scatter, speeds, speed range, first sample, last sample)`` with no hidden state:
it draws its own samples (:meth:`Scatter.values`, the same numbers in whatever batch a
sample falls), evaluates them vectorised (the 2-DOF brake: all Hurwitz brackets and CasADi
continuation solves of the batch at once, as :func:`brakectl.stability_boundary` does; a
larger family: one certified scan per sample) and returns a small ``xarray.Dataset``. The
client writes each finished batch to ``<out>.parts/batch-NNNNNN.nc`` as it arrives (atomic
rename), so an interrupted study resumes with ``resume=True`` and computes only the missing
batches; a worker that dies mid-batch costs that batch's retry (the scheduler reschedules
it), nothing else. When every batch is in, the parts are streamed into ``out`` one at a time
(netCDF, atomic; batches of different crossing counts padded to the widest, memory bounded
whatever the number of samples) and the parts folder is removed; a combine that fails leaves
the parts for ``resume``.

Examples
--------
>>> import brakectl
>>> from brakectl.studies.scatter import scatter_from_dict
>>> s = scatter_from_dict({"sampling": {"method": "sobol", "n": 4, "seed": 1},
...                        "scatter": {"brake": {"mu": {"dist": "uniform", "low": 0.25,
...                                                     "high": 0.45}}}})
>>> ds = evaluate_batch(brakectl.preset("paper"), s, [5.0, 10.0], (0.01, 1e4), 0, 4)
>>> [str(x) for x in ds.status.values]
['ok', 'ok', 'ok', 'ok']
"""

from __future__ import annotations

import datetime
import hashlib
import json
import math
import os
import shutil
import uuid
from pathlib import Path

import numpy as np

from brakectl.models.contract import as_family
from brakectl.models.family import SpeedFamily, batched_eigvals
from brakectl.models.params import Params, field_info
from brakectl.progress import progress as progress_bar
from brakectl.stability.certification import CertificationError
from brakectl.stability.critical_speed import critical_speeds
from brakectl.stability.crossing_record import DESTABILISING
from brakectl.stability.engines.cluster import LOCAL, close, connect
from brakectl.stability.range import DEFAULT_RANGE, check_range
from brakectl.studies.scatter import Scatter, load_scatter

DEFAULT_SPEEDS = (1.0, 100.0, 50)
"""Operating speeds of a study when none are given: 50 evenly spaced in 1..100 rad/s."""

BATCH_SIZE = 1024
"""Samples per task: about 0.1 s of work for the 2-DOF brake (dask wants >= 100 ms tasks)."""

_RESERVED = {"status", "n_crossings", "crossing_speed", "crossing_frequency",
             "crossing_direction", "critical_speed", "unstable_poles", "growth_rate",
             "frequency", "sample", "speed", "crossing"}


def _variant(model, names, row):
    for name, value in zip(names, row, strict=True):
        model = model.with_value(name, float(value))
    return model


def _certified(families, lo, hi):
    """``CriticalSpeeds`` or the reason it could not be certified, per family (batched)."""
    from brakectl.stability.boundary import continuation_2dof

    if families and all(f.n == 2 for f in families):
        try:
            return continuation_2dof(families, lo, hi)
        except CertificationError:
            pass  # one member failed even on its own: redo each, keeping every reason
    out = []
    for f in families:
        try:
            out.append(critical_speeds(f, (lo, hi)))
        except CertificationError as exc:
            out.append(f"uncertified: {exc}")
    return out


def _least_stable(families, speeds) -> tuple[np.ndarray, np.ndarray]:
    """Growth rate (1/s) and frequency (Hz) of the least stable pole, (m, len(speeds))."""
    if not families:
        return np.zeros((0, len(speeds))), np.zeros((0, len(speeds)))
    if len({f.n for f in families}) > 1:
        raise ValueError("every sample of a study must have the same number of DOFs")
    poles = batched_eigvals(np.stack([f.state_matrix(speeds) for f in families]))
    j = np.argmax(poles.real, axis=-1)[..., None]
    top = np.take_along_axis(poles, j, axis=-1)[..., 0]
    return top.real, np.abs(top.imag) / (2 * math.pi)


def evaluate_batch(model: Params | SpeedFamily, scatter: Scatter, speeds, speed_range,
                   start: int, stop: int):
    """The study result of samples ``start .. stop - 1`` (a pure function: dask task).

    Parameters
    ----------
    model : Params or SpeedFamily
        The nominal model; each sample sets the scattered parameters with ``with_value``.
    scatter : Scatter
    speeds : array_like
        Operating speeds (rad/s), inside ``speed_range``.
    speed_range : (float, float)
        Speeds searched for crossings (rad/s).
    start, stop : int
        Sample indices (``stop`` excluded).

    Returns
    -------
    xarray.Dataset
        The variables of :func:`study` for these samples.
    """
    import xarray as xr

    lo, hi = speed_range
    speeds = np.asarray(speeds, dtype=float)
    values = scatter.values(start, stop)
    names = scatter.names
    table = np.column_stack([values[k] for k in names])
    m, n_speed = stop - start, len(speeds)
    status = np.full(m, "ok", dtype=object)
    families, index = [], []
    for i, row in enumerate(table):
        try:
            families.append(as_family(_variant(model, names, row)))
            index.append(i)
        except ValueError as exc:
            status[i] = f"invalid parameters: {exc}"
    results = _certified(families, lo, hi)
    good = [(i, f, r) for i, f, r in zip(index, families, results, strict=True)
            if not isinstance(r, str)]
    for i, r in zip(index, results, strict=True):
        if isinstance(r, str):
            status[i] = r
    k = max((len(r.crossings) for _, _, r in good), default=0)
    c_speed = np.full((m, k), np.nan)
    c_freq = np.full((m, k), np.nan)
    c_dir = np.zeros((m, k), dtype=np.int8)
    n_cross = np.zeros(m, dtype=np.int32)
    critical = np.full(m, np.nan)
    unstable = np.full((m, n_speed), -1, dtype=np.int16)
    growth = np.full((m, n_speed), np.nan)
    freq = np.full((m, n_speed), np.nan)
    for i, _, r in good:
        n_cross[i] = len(r.crossings)
        count = np.full(n_speed, r.unstable_poles[0], dtype=np.int16)
        for j, c in enumerate(r.crossings):
            sign = 1 if c.direction == DESTABILISING else -1
            c_speed[i, j], c_freq[i, j], c_dir[i, j] = c.speed, c.frequency_hz, sign
            count += np.where(speeds > c.speed, sign * c.poles, 0)
        unstable[i] = count
        cs = r.critical_speed
        critical[i] = math.inf if cs is None else cs
    rows = [i for i, _, _ in good]
    g, f = _least_stable([fam for _, fam, _ in good], speeds)
    growth[rows], freq[rows] = g, f
    sample = np.arange(start, stop, dtype=np.int64)
    data = {name: ("sample", values[name], _factor_attrs(model, name)) for name in names}
    data.update({
        "status": ("sample", status.astype(str),
                   {"long_name": "'ok', or why the sample could not be certified"}),
        "n_crossings": ("sample", n_cross, {"long_name": "number of crossings in the range"}),
        "crossing_speed": (("sample", "crossing"), c_speed, {
            "units": "rad/s", "long_name": "speed of each crossing through the imaginary axis "
            "(increasing; NaN beyond n_crossings)"}),
        "crossing_frequency": (("sample", "crossing"), c_freq, {
            "units": "Hz", "long_name": "frequency of the crossing mode"}),
        "crossing_direction": (("sample", "crossing"), c_dir, {
            "long_name": "+1 destabilising, -1 stabilising, 0 beyond n_crossings"}),
        "critical_speed": ("sample", critical, {
            "units": "rad/s", "long_name": "lowest destabilising crossing (the range's lower "
            "end if unstable there; inf: stable throughout the range; NaN: status not ok)"}),
        "unstable_poles": (("sample", "speed"), unstable, {
            "long_name": "unstable poles at the operating speed, from the certified crossings "
            "(-1: status not ok)"}),
        "growth_rate": (("sample", "speed"), growth, {
            "units": "1/s", "long_name": "largest real part of the poles (least stable mode)"}),
        "frequency": (("sample", "speed"), freq, {
            "units": "Hz", "long_name": "frequency of the least stable mode"}),
    })
    return xr.Dataset(data, coords={
        "sample": ("sample", sample, {"long_name": "sample index of the design"}),
        "speed": ("speed", speeds, {"units": "rad/s", "long_name": "operating disc speed"}),
    })


def _factor_attrs(model, name: str) -> dict:
    if isinstance(model, Params):
        info = field_info(model, name)
        return {"units": info["unit"], "long_name": info["doc"], "role": "parameter"}
    return {"long_name": f"named factor {name} of the model", "role": "parameter"}


def _model_text(model) -> str:
    from brakectl.models.paramfile import params_to_dict

    if isinstance(model, Params):
        return json.dumps(params_to_dict(model), sort_keys=True)
    h = hashlib.sha256()  # M, C and K at three speeds fix the six classic matrices, at four
    # the nine (C and K are cubics in the speed times 1/speed); four only where C2, Km1 or K1
    # is nonzero, so that a fingerprint written before they existed still matches
    extra = any(np.any(getattr(model.dense(), k)) for k in ("C2", "Km1", "K1"))
    for speed in (1.0, 2.0, 3.0) + ((4.0,) if extra else ()):
        for a in model.matrices(speed):  # complex matrices hashed with their imaginary parts
            h.update(np.ascontiguousarray(a, dtype=complex if np.iscomplexobj(a) else float)
                     .tobytes())
    h.update(repr(model.dofs).encode())
    h.update(repr(sorted(getattr(model, "parameters", {}).items())).encode())
    return f"SpeedFamily with {model.n} DOFs, matrices sha256 {h.hexdigest()}"


def model_fingerprint(model: Params | SpeedFamily) -> str:
    """sha256 of what defines a model's dynamics, kept in a study's ``model_fingerprint``.

    A parameter set: every field's value. A speed family: its matrices, each named
    factor's nominal value and the matrices it multiplies, every matrix hashed by its nonzero
    entries (CSR with sorted indices), so that the same model stored dense, sparse or mixed
    has one fingerprint; its name and DOF names are not part of it.

    Examples
    --------
    >>> import brakectl
    >>> p = brakectl.preset("paper")
    >>> model_fingerprint(p) == model_fingerprint(brakectl.preset("paper"))
    True
    >>> model_fingerprint(p) == model_fingerprint(p.with_value("mu", 0.31))
    False
    """
    if isinstance(model, Params):
        return hashlib.sha256(_model_text(model).encode()).hexdigest()
    import scipy.sparse as sp

    h = hashlib.sha256(f"SpeedFamily n={model.n}".encode())

    def add(label: str, a) -> None:
        a = sp.csr_array(a, dtype=complex if np.iscomplexobj(a.data if sp.issparse(a) else a)
                         else float).copy()  # canonicalised below; the model untouched
        a.sum_duplicates()
        a.eliminate_zeros()
        a.sort_indices()
        h.update(label.encode())
        for part in (a.indptr.astype(np.int64), a.indices.astype(np.int64), a.data):
            h.update(np.ascontiguousarray(part).tobytes())

    for name in ("M", "C0", "C1", "G", "K0", "K2"):  # the order before C2, Km1, K1 existed,
        add(name, getattr(model, name))  # so a study's fingerprint written then still matches
    for name in ("C2", "Km1", "K1"):
        if getattr(model, name).count_nonzero() if sp.issparse(getattr(model, name)) \
                else np.any(getattr(model, name)):
            add(name, getattr(model, name))
    grouped: dict = {}  # the terms summed by (factors, matrix): how they multiply the factors
    for t in model.terms:
        key = (t.factors, t.matrix)
        grouped[key] = t.value if key not in grouped else grouped[key] + t.value
    for factor in sorted(model.parameters):
        h.update(f"{factor}={float(model.parameters[factor])!r}".encode())
        for (factors, name), term in sorted(grouped.items(), key=lambda kv: kv[0]):
            if factors == (factor,):
                add(f"{factor}:{name}", term)
    for (factors, name), term in sorted(grouped.items(), key=lambda kv: kv[0]):
        if len(factors) > 1:  # products
            add(f"{'*'.join(factors)}:{name}", term)
    return h.hexdigest()


def _fingerprint(model, scatter, speeds, speed_range, batch_size) -> str:
    text = json.dumps({
        "model": _model_text(model), "method": scatter.method, "n": scatter.n,
        "seed": scatter.seed, "factors": [[f.table, f.name, f.dist, list(f.args)]
                                          for f in scatter.factors],
        "speeds": [float(s) for s in speeds], "speed_range": list(speed_range),
        "batch_size": batch_size}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def _speeds(speeds, lo, hi) -> np.ndarray:
    if speeds is None:
        a, b, n = DEFAULT_SPEEDS
        speeds = np.linspace(a, b, n)
    s = np.atleast_1d(np.asarray(speeds, dtype=float))
    if s.ndim != 1 or s.size == 0 or not np.all(np.isfinite(s)):
        raise ValueError(f"speeds must be a non-empty 1-D list of finite numbers, got {speeds!r}")
    if np.any(s < lo) or np.any(s > hi):
        raise ValueError(f"operating speeds must lie in the speed range {lo:g}..{hi:g} rad/s, "
                         f"got {s.min():g}..{s.max():g}")
    if np.any(np.diff(s) <= 0):
        raise ValueError("operating speeds must be increasing")
    return s


def write_batch(ds, path: Path) -> None:
    """netCDF written to a temporary name and renamed: a file present is complete."""
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}-{uuid.uuid4().hex[:8]}")
    try:
        ds.to_netcdf(tmp, engine="netcdf4")
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


_PAD = {"crossing_speed": np.nan, "crossing_frequency": np.nan, "crossing_direction": 0}
"""The variables along ``crossing`` and their value beyond a sample's ``n_crossings``."""


def _widen(part, k: int):
    """A batch dataset with its ``crossing`` dimension padded to ``k``."""
    extra = k - part.sizes.get("crossing", 0)
    if not extra:
        return part
    pad = {v: part[v].pad(crossing=(0, extra), constant_values=fill) for v, fill in _PAD.items()}
    # the old crossing variables go first: assigning wider ones next to them is a size conflict
    return part.drop_vars(list(_PAD)).assign(pad)[list(part.data_vars)]


def _combine(parts: list):
    """Concatenate batch datasets held in memory along ``sample``, ``crossing`` padded to the
    widest (a study without ``out``)."""
    import xarray as xr

    k = max(p.sizes.get("crossing", 0) for p in parts)
    return xr.concat([_widen(p, k) for p in parts], dim="sample", data_vars="all",
                     coords="minimal", compat="equals", join="exact")


def _combine_files(paths: list[Path], starts: list[int], n: int, out: Path,
                   attrs: dict) -> None:
    """Stream the batch files ``paths`` (samples from ``starts``) into the netCDF file ``out``.

    One batch is in memory at a time: the output is created with its final sizes (``n``
    samples, ``crossing`` as wide as the widest batch, read from the files' headers) and each
    batch's raw values are copied into their rows, padded along ``crossing``. Raw copies (no
    decoding, the variables' own fill values and attributes) give the file ``xarray`` would
    have written for the concatenated dataset. Written under a temporary name and renamed.
    """
    import netCDF4

    widths = []
    for path in paths:
        try:
            with netCDF4.Dataset(path) as nc:
                widths.append(len(nc.dimensions["crossing"]))
        except (OSError, KeyError) as exc:
            raise ValueError(f"batch file {str(path)!r} cannot be read ({exc}); delete it and "
                             "resume to compute that batch again") from None
    k = max(widths)
    tmp = out.with_name(f".{out.name}.tmp-{os.getpid()}")
    try:
        with netCDF4.Dataset(tmp, "w", format="NETCDF4") as dst:
            with netCDF4.Dataset(paths[0]) as first:
                dst.createDimension("sample", n)
                dst.createDimension("speed", len(first.dimensions["speed"]))
                dst.createDimension("crossing", k)  # 0: unlimited, as xarray writes it
                for name, var in first.variables.items():
                    keys = var.ncattrs()
                    v = dst.createVariable(name, var.datatype, var.dimensions,
                                           fill_value=var.getncattr("_FillValue")
                                           if "_FillValue" in keys else None)
                    v.setncatts({a: var.getncattr(a) for a in keys if a != "_FillValue"})
                dst.set_auto_maskandscale(False)
                first.set_auto_maskandscale(False)
                dst["speed"][:] = first["speed"][:]
            dst.setncatts(attrs)
            for path, start, width in zip(paths, starts, widths, strict=True):
                with netCDF4.Dataset(path) as src:
                    src.set_auto_maskandscale(False)
                    m = len(src.dimensions["sample"])
                    rows = src["sample"][:]
                    if not np.array_equal(rows, np.arange(start, start + m)):
                        raise ValueError(f"batch file {str(path)!r} does not hold samples "
                                         f"{start}..{start + m - 1}; delete it and resume to "
                                         "compute that batch again")
                    for name, var in src.variables.items():
                        if "sample" not in var.dimensions:
                            continue
                        data = var[:]
                        if "crossing" in var.dimensions and width < k:
                            wide = np.full((m, k), _PAD[name], dtype=data.dtype)
                            wide[:, :width] = data
                            data = wide
                        dst[name][start:start + m] = data
        os.replace(tmp, out)
    finally:
        tmp.unlink(missing_ok=True)


def _lock(parts_dir: Path) -> int:
    """An exclusive lock on ``parts_dir`` for this study's lifetime (its file descriptor).

    Two studies on one parts folder (a resume started while the first run still writes, or
    two resumes) would compute the same batches and the first to finish would remove the
    folder under the other ("No such file or directory: .batch-NNNNNN.nc.tmp-PID"). The lock
    (``flock``) is released when its descriptor is closed or its process dies, even killed,
    so it never blocks the resume of a crashed study."""
    import fcntl

    path = parts_dir / "study.lock"
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    except FileNotFoundError:
        raise ValueError(f"{str(parts_dir)!r} was removed meanwhile: another study finished "
                         "it; its output is complete") from None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "unknown"
        os.close(fd)
        raise ValueError(f"{str(parts_dir)!r} is in use by another study running now "
                         f"(process {holder}); wait for it to finish or stop it, then "
                         "resume") from None
    os.ftruncate(fd, 0)
    os.pwrite(fd, str(os.getpid()).encode(), 0)
    return fd


def study(model: Params | SpeedFamily | str | Path, scatter: Scatter | str | Path,
          speeds=None, *, speed_range=DEFAULT_RANGE, n: int | None = None,
          batch_size: int = BATCH_SIZE, client=None, out: str | Path | None = None,
          resume: bool = False, connect_timeout: float = 10.0,
          progress: bool | None = None, model_file: str | Path | None = None):
    """Certified crossings, critical speed and least stable mode of every scatter sample.

    Parameters
    ----------
    model : Params, SpeedFamily, str or Path
        The nominal model, or a parameter file to read it from.
    scatter : Scatter, str or Path
        The scatter, or a scatter file (:func:`brakectl.load_scatter`).
    speeds : array_like, optional
        Operating speeds (rad/s, increasing, inside ``speed_range``); default 50 speeds
        evenly spaced in 1..100 rad/s.
    speed_range : (float, float)
        Speeds searched for crossings (rad/s).
    n : int, optional
        Number of samples instead of the scatter file's ``n``.
    batch_size : int
        Samples per task (each task is persisted when it finishes).
    client : distributed.Client or str, optional
        A client of a running cluster, or a scheduler address (``"tcp://host:8786"``). Default:
        a local cluster with one single-threaded worker process per core, started and stopped
        here.
    out : str or Path, optional
        netCDF file to write; finished batches go to ``<out>.parts/`` until it is complete.
    resume : bool
        Continue an interrupted study from ``<out>.parts/`` (same model, scatter, speeds and
        batch size), computing only the missing batches.
    connect_timeout : float
        Seconds to wait for a scheduler given by address.
    progress : bool, optional
        Progress bar over the batches, on a terminal (stderr) only; ``False``: none.
    model_file : str or Path, optional
        The file a ``model`` given as an object was read from (``brakectl study --model
        FILE``), recorded in ``attrs["model_file"]`` (and its text in ``model_toml`` for a
        TOML file); a model given as a path records that path.

    Returns
    -------
    xarray.Dataset
        Dimensions ``sample``, ``speed``, ``crossing``. Per sample: one variable per scattered
        parameter (``role = "parameter"``), ``status`` (``ok`` or the reason), ``n_crossings``,
        ``crossing_speed`` / ``crossing_frequency`` / ``crossing_direction`` (padded with NaN /
        0 beyond ``n_crossings``), ``critical_speed`` (inf: stable throughout the range); per
        sample and speed: ``unstable_poles`` (from the certified crossings), ``growth_rate``
        and ``frequency`` of the least stable mode. Provenance in ``attrs`` (with
        ``model_fingerprint``, :func:`model_fingerprint`). With ``out``: the written file,
        opened lazily (``xarray.open_dataset``; values are read when used).

    Raises
    ------
    ValueError
        For a bad scatter, model, speeds or output, a parts folder left by an interrupted
        study without ``resume`` (or from a different study), or an unreachable scheduler.

    Examples
    --------
    >>> import brakectl  # doctest: +SKIP
    >>> ds = brakectl.study("brake.toml", "scatter.toml", out="study.nc")  # doctest: +SKIP
    >>> brakectl.propensity(ds).plot()  # doctest: +SKIP
    """
    from brakectl import __version__

    if isinstance(model, (str, Path)):
        from brakectl.models.paramfile import load_params

        if model_file is not None:
            raise ValueError("model_file names the file of a model given as an object; the "
                             f"model is already the path {str(model)!r}")
        model_file, model = model, load_params(model)
        is_text = True  # a parameter file
    else:
        is_text = model_file is not None and Path(model_file).suffix == ".toml"
    model_file = "" if model_file is None else str(model_file)
    model_toml = Path(model_file).read_text(encoding="utf-8") \
        if is_text and Path(model_file).is_file() else ""
    if not isinstance(model, (Params, SpeedFamily)):
        raise ValueError(f"model must be Params or a SpeedFamily, got {type(model).__name__}")
    if not isinstance(scatter, Scatter):
        scatter = load_scatter(scatter)
    if n is not None:
        scatter = scatter.with_n(n)
    scatter.check(model)
    clash = _RESERVED & set(scatter.names)
    if clash:
        raise ValueError(f"scattered name {sorted(clash)[0]!r} clashes with a study variable")
    lo, hi = check_range(speed_range)
    speeds = _speeds(speeds, lo, hi)
    if isinstance(batch_size, bool) or not isinstance(batch_size, int) or batch_size < 1:
        raise ValueError(f"batch_size must be a whole number >= 1, got {batch_size!r}")
    print_ = _model_text(model)
    key = _fingerprint(model, scatter, speeds, (lo, hi), batch_size)
    batches = [(b, s, min(s + batch_size, scatter.n))
               for b, s in enumerate(range(0, scatter.n, batch_size))]

    parts_dir = done = None
    created = False  # the parts folder is this call's
    found: dict[int, object] = {}
    lock = None  # the parts folder's lock, held until the study ends
    try:
        if out is not None:
            out = Path(out)
            if out.is_dir():
                raise ValueError(f"output {str(out)!r} is a folder; give a file name like study.nc")
            if not out.parent.is_dir():
                raise ValueError(f"output folder {str(out.parent)!r} does not exist")
            parts_dir = out.with_name(out.name + ".parts")
            manifest = parts_dir / "study.json"
            if parts_dir.exists() and not resume:
                raise ValueError(f"{str(parts_dir)!r} holds the finished batches of an interrupted "
                                 "study; resume it (--resume) or delete the folder")
            if parts_dir.exists():
                lock = _lock(parts_dir)  # before reading it: refused while another study runs
                try:
                    old = json.loads(manifest.read_text())["fingerprint"]
                except (OSError, ValueError, KeyError):
                    old = None
                if old != key:
                    raise ValueError(f"{str(parts_dir)!r} belongs to a different study (model, "
                                     "scatter, speeds or batch size differ); cannot resume it")
            else:
                parts_dir.mkdir()
                created = True
                lock = _lock(parts_dir)
                manifest.write_text(json.dumps({"fingerprint": key, "batches": len(batches)}))
            done = {int(p.stem.split("-")[1]) for p in parts_dir.glob("batch-*.nc")}
        resumed = len(done or ())
        todo = [b for b in batches if b[0] not in (done or set())]

        if todo:
            try:
                c, owned = connect(LOCAL if client is None else client,
                                   timeout=connect_timeout)
            except BaseException:
                if created:
                    shutil.rmtree(parts_dir)  # nothing ran: leave no folder that asks to resume
                raise
            try:
                _run(c, model, scatter, speeds, (lo, hi), todo, key, parts_dir, found, progress)
            finally:
                if owned:
                    close(c)
        import xarray as xr

        attrs = {
            "title": "brakectl study: certified crossings under parameter scatter",
            "brakectl_version": __version__,
            "created": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
            "sampling_method": scatter.method, "seed": scatter.seed, "n_samples": scatter.n,
            "parameters": " ".join(scatter.names),
            "scatter": repr(scatter), "scatter_file": scatter.source, "scatter_toml": scatter.text,
            "model_file": model_file, "model_toml": model_toml, "model": print_,
            "model_fingerprint": model_fingerprint(model),
            "speed_range": [lo, hi], "batch_size": batch_size, "fingerprint": key,
            "batches_resumed": resumed,
        }
        if out is None:
            ds = _combine([found[b] for b, _, _ in batches])
            ds.attrs.update(attrs)
            return ds
        _combine_files([parts_dir / f"batch-{b:06d}.nc" for b, _, _ in batches],
                       [s for _, s, _ in batches], scatter.n, out, attrs)
        shutil.rmtree(parts_dir)
        return xr.open_dataset(out, engine="netcdf4")
    finally:
        if lock is not None:
            os.close(lock)


def _run(client, model, scatter, speeds, speed_range, todo, key, parts_dir, found,
         progress) -> None:
    """Submit the batches ``todo`` and persist each as it finishes."""
    from distributed import as_completed

    # a fresh key per run: a hashed key is shared with an earlier run of the same model,
    # whose release would delete the data under this run's tasks ("lost dependencies")
    model_f = client.scatter(model, broadcast=True, hash=False)
    # and a fresh task key per run: two runs of one study on one client would share keys,
    # and the first to end would cancel the other's tasks (FutureCancelledError)
    run = uuid.uuid4().hex[:8]
    futures = {client.submit(evaluate_batch, model_f, scatter, speeds, speed_range, s, e,
                             key=f"brakectl-study-{key[:16]}-{run}-{b:06d}"): b
               for b, s, e in todo}
    with progress_bar(total=len(todo), desc="study", unit="batch",
                      show=progress) as bar:
        try:
            for fut in as_completed(futures):
                b = futures[fut]
                part = fut.result()
                if parts_dir is not None:
                    write_batch(part, parts_dir / f"batch-{b:06d}.nc")
                else:
                    found[b] = part
                fut.release()
                bar.update()
        finally:
            client.cancel(list(futures))
