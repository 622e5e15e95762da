"""Model files: a speed family read from the matrices a finite-element code exported.

:func:`load_model` reads

* a ``.npz`` or MATLAB ``.mat`` file holding matrices named ``M``, ``C1, C0, G, C2``
  (damping times ``speed^-1 .. speed^2``) and ``Km1, K0, K1, K2`` (stiffness times
  ``speed^-1 .. speed^2``; :data:`~brakectl.models.family.MATRICES`; a missing name is zero,
  ``M`` is required), or
* a TOML model file naming where each matrix comes from, for files with other names or
  layouts::

      name = "disk_brake100"                 # optional
      dofs = ["x1", "x2", ...]               # optional, default q1 ... qn
      [parameters]                           # named factors, optional
      friction = 1.0
      [matrices]                             # FILE (.mtx, .npy) or FILE:NAME (.mat, .npz)
      M  = "disk_brake100.mat:M"
      C1 = { file = "disk_brake100.mat:DR", times = "friction" }
      K0 = ["disk_brake100.mat:K1", { file = "disk_brake100.mat:KR", times = "friction" }]
      [nonlinear]                            # optional: cubic springs (docs/nonlinear.md)
      cubic = [{ between = ["x1", "x2"], k3 = 1e12 }, { between = ["x1"], k3 = 5e11 }]

  Paths are relative to the TOML file; a list is summed; ``times`` multiplies a term by a
  named factor, or by the product of a list of them (``times = ["friction", "pressure"]``;
  a name given twice enters squared), so ``family.with_value("friction", 1.2)`` rescales
  exactly those terms. A term of ``C0`` or ``K0`` may carry ``speed = -1, 0, 1 or 2``: it
  then multiplies that power of the speed (``K0 = [..., { file = "Kr.mtx", speed = 1 }]``
  puts ``Kr`` into ``K1``, the circulatory stiffness ``Omega c_i J`` of rotating damping;
  ``C0`` with ``speed = 1`` is a damping proportional to the speed, not necessarily skew). A
  ``G`` key is the gyroscopic matrix and must be skew-symmetric.

  An optional ``[io]`` table names actuators and sensors (for :func:`brakectl.state_space`,
  :func:`brakectl.closed_loop` and ``--controller``)::

      [io]
      inputs  = { F_pad = "B_pad.npy" }         # a force input: a column of B (n x 1)
      outputs = { v_rim = "C_rim.npy",          # a velocity sensor: a row (1 x n) on q'
                  x_pad = "q:x3", v_pad = "v:x3" }  # the displacement / velocity of a DOF

  An input or sensor file is ``FILE.npy``, ``FILE.mtx`` or ``FILE.mat:NAME`` /
  ``FILE.npz:NAME`` as for a matrix.

Sparse matrices (MatrixMarket files, sparse matrices in ``.mat`` files) stay sparse in
the family. Every problem is a one-line ``ValueError`` naming the file and the matrix.

A ``[nonlinear]`` table makes the model a :class:`~brakectl.models.cubic.NonlinearFamily`:
the linear family plus cubic springs ``{ between = [A, B], k3 = ... }`` (force ``-k3 (qA -
qB)^3`` on ``A``, ``+k3 (qA - qB)^3`` on ``B``; one DOF: to ground), DOFs by name from
``dofs`` or by 0-based index, ``k3`` in N/m^3 (negative: softening).

Examples
--------
>>> import brakectl
>>> fam = brakectl.load_model("disk_brake100")     # the bundled NLEVP model
>>> fam
SpeedFamily('disk_brake100', n=100, parameters={'friction': 1.0})
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np

from brakectl.models.cubic import CubicSpring, NonlinearFamily
from brakectl.models.family import (
    DAMPING,
    MATRICES,
    STIFFNESS,
    SpeedFamily,
    check_gyroscopic,
    checked_matrix,
    is_sparse,
)

DATA = Path(__file__).resolve().parent.parent / "data"
"""Folder of the model files that ship with brakectl (one sub-folder per model)."""

BUNDLED = ("disk_brake100",)
"""Models that ship with brakectl; ``load_model(name)`` finds them by name."""

_TOP_KEYS = ("name", "dofs", "parameters", "matrices", "io", "nonlinear")
_NONLINEAR_KEYS = ("cubic",)
_CUBIC_KEYS = ("between", "k3")
_IO_KEYS = ("inputs", "outputs")
_DOF_SENSORS = {"q": 0, "v": 1}
"""``"q:NAME"`` / ``"v:NAME"``: the displacement / velocity of one DOF (block of ``[q, q']``)."""
_TERM_KEYS = ("file", "times", "speed")
_SPEED_POWERS = (-1, 0, 1, 2)
_BY_SPEED = {"C0": DAMPING, "K0": STIFFNESS}
"""The matrices a ``C0`` or ``K0`` term with ``speed = -1, 0, 1, 2`` goes into."""
_ONE_MATRIX = (".mtx", ".npy")
_MANY_MATRICES = (".mat", ".npz")


def bundled_model(name: str) -> Path:
    """Path of the TOML file of a bundled model (see :data:`BUNDLED`)."""
    if name not in BUNDLED:
        raise ValueError(f"unknown bundled model {name!r}; bundled models: {', '.join(BUNDLED)}")
    return DATA / name / f"{name}.toml"


def load_model(path: str | Path) -> SpeedFamily | NonlinearFamily:
    """A :class:`~brakectl.SpeedFamily` from a model file.

    Parameters
    ----------
    path : str or Path
        A ``.npz`` or ``.mat`` file with matrices named as in
        :data:`~brakectl.models.family.MATRICES` (missing: zero),
        a ``.toml`` model file (see the module documentation), or the name of a bundled
        model (``"disk_brake100"``).

    Returns
    -------
    SpeedFamily or NonlinearFamily
        Named after the TOML ``name`` (else the file name), with the file's named factors;
        a :class:`~brakectl.models.cubic.NonlinearFamily` (that family plus its cubic
        springs) for a TOML file with a ``[nonlinear]`` table.

    Raises
    ------
    ValueError
        One line naming the file and the matrix: unreadable file, missing matrix name,
        wrong shape, non-finite entries, ``M`` not symmetric positive definite, unknown
        factor or key.

    Examples
    --------
    >>> import numpy as np, brakectl, tempfile, pathlib
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "m.npz"
    >>> np.savez(path, M=np.eye(2), K0=np.diag([4.0, 9.0]), C0=0.1 * np.eye(2))
    >>> fam = brakectl.load_model(path)
    >>> fam.n, fam.name, float(fam.G.max())
    (2, 'm', 0.0)
    """
    p = Path(path)
    if p.suffix == "" and not p.exists() and str(path) in BUNDLED:
        p = bundled_model(str(path))
    suffix = p.suffix.lower()
    if suffix == ".toml":
        return _load_toml(p)
    if suffix in _MANY_MATRICES:
        mats = _read_matrices(p, str(p))
        unknown = sorted(set(mats) - set(MATRICES))
        if unknown:
            raise ValueError(f"{p}: unknown matrix name {unknown[0]!r}; a {suffix} model file "
                             f"holds {', '.join(MATRICES)} (use a TOML model file for other "
                             "names)")
        if "M" not in mats:
            raise ValueError(f"{p}: no matrix 'M' (the mass matrix is required)")
        n = _checked(mats["M"], str(p), "M", None).shape[0]
        base = {k: _checked(v, str(p), k, n) for k, v in mats.items()}
        if "G" in base:
            _skew(base["G"], str(p), "G")
        return _family(base, [], {}, None, p.stem, str(p))
    raise ValueError(f"{p}: not a model file; give a .toml, .npz or .mat file"
                     + (f" or a bundled model ({', '.join(BUNDLED)})" if not p.suffix else ""))


def _family(base, terms, parameters, dofs, name, source) -> SpeedFamily:
    try:
        return SpeedFamily.from_terms(base, terms=terms, parameters=parameters, dofs=dofs,
                                      name=name)
    except ValueError as exc:
        raise ValueError(f"{source}: {exc}") from None


def _skew(a, source: str, label: str) -> None:
    """A matrix given as ``G`` (the gyroscopic matrix) skew-symmetric, else a one-line error."""
    try:
        check_gyroscopic(a, label)
    except ValueError as exc:
        raise ValueError(f"{source}: {exc}") from None


def _checked(a, source: str, label: str, n: int | None):
    try:
        return checked_matrix(a, label, n, not label.startswith("M"))
    except ValueError as exc:
        raise ValueError(f"{source}: {exc}") from None


def _read_matrices(path: Path, source: str) -> dict:
    """Every matrix of a ``.mat`` or ``.npz`` file, by name."""
    if not path.is_file():
        raise ValueError(f"{source}: cannot read {str(path)!r}: no such file")
    try:
        if path.suffix.lower() == ".npz":
            with open(path, "rb") as fh, np.load(fh, allow_pickle=False) as data:
                return {k: data[k] for k in data.files}
        import scipy.io

        data = scipy.io.loadmat(path)
    except NotImplementedError:  # MATLAB v7.3 (HDF5)
        raise ValueError(f"{source}: cannot read {str(path)!r}: MATLAB v7.3 files are not "
                         "supported; save with -v7") from None
    except Exception as exc:  # noqa: BLE001 - any reader failure is an unreadable file
        raise ValueError(f"{source}: cannot read {str(path)!r}: {_reason(exc)}") from None
    return {k: v for k, v in data.items() if not k.startswith("__")}


def _read_one(path: Path, source: str):
    """The one matrix of a ``.mtx`` (sparse stays sparse) or ``.npy`` file."""
    if not path.is_file():
        raise ValueError(f"{source}: cannot read {str(path)!r}: no such file")
    try:
        if path.suffix.lower() == ".npy":
            with open(path, "rb") as fh:
                return np.load(fh, allow_pickle=False)
        import scipy.io

        a = scipy.io.mmread(path)
    except Exception as exc:  # noqa: BLE001 - any reader failure is an unreadable file
        raise ValueError(f"{source}: cannot read {str(path)!r}: {_reason(exc)}") from None
    return a.tocsr() if is_sparse(a) else a


def _reason(exc: Exception) -> str:
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


def _toml_table(data: dict, key: str, source: str) -> dict:
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise ValueError(f"{source}: [{key}] must be a table, got {value!r}")
    return value


def _load_toml(path: Path) -> SpeedFamily | NonlinearFamily:
    source = str(path)
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except OSError as exc:
        raise ValueError(f"{source}: cannot read model file: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{source}: invalid TOML: {exc}") from None
    for key in data:
        if key not in _TOP_KEYS:
            raise ValueError(f"{source}: unknown key {key!r}; a model file has "
                             f"{', '.join(_TOP_KEYS)}")
    name = data.get("name", path.stem)
    if not isinstance(name, str):
        raise ValueError(f"{source}: name must be a string, got {name!r}")
    parameters = {}
    for f, v in _toml_table(data, "parameters", source).items():
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ValueError(f"{source}: [parameters] {f} must be a finite number, got {v!r}")
        parameters[f] = float(v)
    matrices = _toml_table(data, "matrices", source)
    for key in matrices:
        if key not in MATRICES:
            raise ValueError(f"{source}: unknown matrix {key!r} in [matrices]; matrices are: "
                             f"{', '.join(MATRICES)}")
    if "M" not in matrices:
        raise ValueError(f"{source}: [matrices] has no M (the mass matrix is required)")
    files: dict[Path, dict] = {}
    base: dict = {}
    terms: list = []
    n = None
    for key in ("M", *(k for k in MATRICES if k != "M" and k in matrices)):
        entries = matrices[key]
        for term in entries if isinstance(entries, list) else [entries]:
            ref, times, speed = _term(term, key, source)
            for f in times:
                if f not in parameters:
                    known = ", ".join(parameters) or "none"
                    raise ValueError(f"{source}: {key}: unknown factor {f!r} in times; "
                                     f"[parameters] names: {known}")
            a = _checked(_resolve(ref, path.parent, files, f"{source}: {key}"), source,
                         f"{key} ({ref})", n)
            n = a.shape[0] if n is None else n
            if key == "G":
                _skew(a, source, f"G ({ref})")
            target = key if speed is None else _BY_SPEED[key][speed + 1]
            if times:
                terms.append((target, times, a))
            else:
                base[target] = a if target not in base else base[target] + a
    used = {f for _, times, _ in terms for f in times}
    unused = [f for f in parameters if f not in used]
    if unused:
        raise ValueError(f"{source}: factor {unused[0]!r} in [parameters] multiplies no "
                         "matrix (give it as times = ... on a term)")
    dofs = data.get("dofs")
    if dofs is not None and (not isinstance(dofs, list) or len(dofs) != n
                             or not all(isinstance(d, str) for d in dofs)):
        raise ValueError(f"{source}: dofs must be a list of {n} names, one per degree of "
                         "freedom")
    dof_names = tuple(dofs) if dofs is not None else tuple(f"q{i + 1}" for i in range(n))
    inputs, outputs = _io(_toml_table(data, "io", source), path.parent, files, source,
                          dof_names)
    try:
        family = SpeedFamily.from_terms(base, terms=terms, parameters=parameters, dofs=dofs,
                                        name=name, inputs=inputs, outputs=outputs)
    except ValueError as exc:
        raise ValueError(f"{source}: {exc}") from None
    if "nonlinear" not in data:
        return family
    return NonlinearFamily(family, _cubic_springs(_toml_table(data, "nonlinear", source),
                                                  family.dofs, source))


def _cubic_springs(table: dict, dofs: tuple[str, ...], source: str) -> tuple[CubicSpring, ...]:
    """The cubic springs of a ``[nonlinear]`` table, DOFs by name or 0-based index."""
    for key in table:
        if key not in _NONLINEAR_KEYS:
            raise ValueError(f"{source}: [nonlinear]: unknown key {key!r}; [nonlinear] has "
                             f"{', '.join(_NONLINEAR_KEYS)}")
    entries = table.get("cubic")
    if not isinstance(entries, list) or not entries:
        raise ValueError(f"{source}: [nonlinear]: cubic must be a non-empty list of "
                         "{ between = [DOF, DOF] or [DOF], k3 = N/m^3 }")
    springs = []
    for number, entry in enumerate(entries, 1):
        where = f"{source}: [nonlinear] cubic spring {number}"
        if not isinstance(entry, dict):
            raise ValueError(f"{where}: must be {{ between = [...], k3 = ... }}, got {entry!r}")
        for k in entry:
            if k not in _CUBIC_KEYS:
                raise ValueError(f"{where}: unknown key {k!r}; a cubic spring has "
                                 f"{', '.join(_CUBIC_KEYS)}")
        for k in _CUBIC_KEYS:
            if k not in entry:
                raise ValueError(f"{where}: missing {k}; a cubic spring is "
                                 "{ between = [DOF, DOF] or [DOF], k3 = N/m^3 }")
        between, k3 = entry["between"], entry["k3"]
        if not isinstance(between, list) or len(between) not in (1, 2):
            raise ValueError(f"{where}: between must list one DOF (to ground) or two, got "
                             f"{between!r}")
        idx = [_dof_index(d, dofs, where) for d in between]
        if len(idx) == 2 and idx[0] == idx[1]:
            raise ValueError(f"{where}: between names DOF {between[0]!r} twice; give one DOF "
                             "for a spring to ground")
        if isinstance(k3, bool) or not isinstance(k3, (int, float)) or not math.isfinite(k3):
            raise ValueError(f"{where}: k3 must be a finite number (N/m^3), got {k3!r}")
        if k3 == 0:
            raise ValueError(f"{where}: k3 = 0 is no spring; remove the entry")
        springs.append(CubicSpring(idx[0], idx[1] if len(idx) == 2 else None, float(k3)))
    return tuple(springs)


def _dof_index(d, dofs: tuple[str, ...], where: str) -> int:
    """The 0-based index of a DOF given by name or by index."""
    if isinstance(d, str):
        if d not in dofs:
            raise ValueError(f"{where}: unknown DOF {d!r}; the DOFs are "
                             f"{', '.join(dofs[:8])}{', ...' if len(dofs) > 8 else ''}")
        return dofs.index(d)
    if isinstance(d, bool) or not isinstance(d, int):
        raise ValueError(f"{where}: a DOF is a name or a 0-based index, got {d!r}")
    if not 0 <= d < len(dofs):
        raise ValueError(f"{where}: DOF index {d} is outside 0..{len(dofs) - 1}")
    return d


def _io(table: dict, folder: Path, files: dict, source: str,
        dofs: tuple[str, ...]) -> tuple[dict, dict]:
    """The named input columns ``(n,)`` and sensor rows ``(2n,)`` of the ``[io]`` table."""
    for key in table:
        if key not in _IO_KEYS:
            raise ValueError(f"{source}: unknown key {key!r} in [io]; [io] has "
                             f"{', '.join(_IO_KEYS)}")
    n = len(dofs)
    out: dict[str, dict] = {"inputs": {}, "outputs": {}}
    for key in _IO_KEYS:
        entries = table.get(key, {})
        if not isinstance(entries, dict):
            raise ValueError(f"{source}: [io] {key} must be a table {{ NAME = \"FILE\" }}, "
                             f"got {entries!r}")
        for name, ref in entries.items():
            where = f"{source}: [io] {key} {name}"
            if not isinstance(ref, str) or not ref:
                raise ValueError(f"{where} must be \"FILE\"" + (
                    "" if key == "inputs" else ", \"q:DOF\" or \"v:DOF\"") + f", got {ref!r}")
            kind, sep, dof = ref.partition(":")
            if key == "outputs" and sep and kind in _DOF_SENSORS:
                if dof not in dofs:
                    shown = ", ".join(dofs[:8]) + (", ..." if n > 8 else "")
                    raise ValueError(f"{where}: unknown DOF {dof!r} in {ref!r}; the DOFs are "
                                     f"{shown}")
                row = np.zeros(2 * n)
                row[_DOF_SENSORS[kind] * n + dofs.index(dof)] = 1.0
                out[key][name] = row
                continue
            a = _resolve(ref, folder, files, where)
            a = a.toarray() if is_sparse(a) else np.asarray(a)
            want = (n, 1) if key == "inputs" else (1, n)
            if a.shape not in (want, (n,)):
                got = " x ".join(map(str, a.shape)) or "a single number"
                what = "a column of B" if key == "inputs" else "a velocity sensor row"
                raise ValueError(f"{where} ({ref}): shape {got}, expected "
                                 f"{want[0]} x {want[1]} ({what}, one entry per DOF)")
            if np.iscomplexobj(a) and np.any(np.imag(a) != 0):
                raise ValueError(f"{where} ({ref}): complex entries; inputs and sensors are "
                                 "real")
            try:
                a = np.real(a).astype(float).reshape(n)
            except (TypeError, ValueError):
                raise ValueError(f"{where} ({ref}): not a real numeric vector") from None
            if not np.isfinite(a).all():
                raise ValueError(f"{where} ({ref}): non-finite entries")
            out[key][name] = a if key == "inputs" else np.concatenate([np.zeros(n), a])
    return out["inputs"], out["outputs"]


def _term(term, key: str, source: str) -> tuple[str, tuple[str, ...], int | None]:
    """``(reference, factor names, power of the speed or None)`` of one entry of
    ``[matrices]``."""
    if isinstance(term, str):
        return term, (), None
    if isinstance(term, dict):
        for k in term:
            if k not in _TERM_KEYS:
                raise ValueError(f"{source}: {key}: unknown key {k!r} in a term; a term has "
                                 f"{', '.join(_TERM_KEYS)}")
        ref, times, speed = term.get("file"), term.get("times"), term.get("speed")
        if not isinstance(ref, str):
            raise ValueError(f"{source}: {key}: a term needs file = \"FILE\" or "
                             "\"FILE:NAME\"")
        if times is None:
            times = ()
        elif isinstance(times, str):
            times = (times,)
        elif (isinstance(times, list) and times
              and all(isinstance(f, str) and f for f in times)):
            times = tuple(times)
        else:
            raise ValueError(f"{source}: {key}: times must name a factor or give a non-empty "
                             f"list of factor names (a product), got {times!r}")
        if speed is not None:
            if key not in _BY_SPEED:
                raise ValueError(f"{source}: {key}: speed = {speed!r} is allowed on a C0 or K0 "
                                 f"term only (its power of the speed; {key} has its own)")
            if (isinstance(speed, bool) or not isinstance(speed, int)
                    or speed not in _SPEED_POWERS):
                raise ValueError(f"{source}: {key}: speed must be the integer -1, 0, 1 or 2 "
                                 f"(the power of the speed the term multiplies), got {speed!r}")
        return ref, times, speed
    raise ValueError(f"{source}: {key} must be \"FILE[:NAME]\", {{ file = ..., times = ..., "
                     f"speed = ... }} or a list of those, got {term!r}")


def _resolve(ref: str, folder: Path, files: dict, source: str):
    """The matrix ``ref`` (``FILE`` or ``FILE:NAME``) with ``FILE`` relative to ``folder``."""
    head, sep, tail = ref.rpartition(":")
    if sep and Path(head).suffix.lower() in _MANY_MATRICES:
        file, name = folder / head, tail
    else:
        file, name = folder / ref, None
    suffix = file.suffix.lower()
    if suffix in _MANY_MATRICES:
        if name is None:
            raise ValueError(f"{source}: {ref!r} holds several matrices; name one as "
                             f"\"{ref}:NAME\"")
        if file not in files:
            files[file] = _read_matrices(file, source)
        if name not in files[file]:
            held = ", ".join(sorted(files[file])) or "nothing"
            raise ValueError(f"{source}: {str(file)!r} has no matrix {name!r}; it holds: {held}")
        return files[file][name]
    if suffix in _ONE_MATRIX:
        return _read_one(file, source)
    raise ValueError(f"{source}: {ref!r} is not FILE.mtx, FILE.npy, FILE.mat:NAME or "
                     "FILE.npz:NAME")
