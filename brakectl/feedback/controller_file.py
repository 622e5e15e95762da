"""Controller files: an LTI controller as TOML, in python-control's negative-feedback convention.

    xc' = A xc + B y,      u = -(C xc + D y)        (as ``control.feedback(plant, controller)``)

```toml
inputs  = ["q1_dot", "q2_dot"]   # what the controller measures: outputs of the brake
outputs = ["M1", "M2"]           # what it drives: inputs of the brake
D = [[2.0, 0.0], [0.0, 2.0]]     # a static gain: D alone
# a dynamic controller adds A, B, C (and D defaults to zero); any matrix may instead be
# "gains.npz:NAME", an array in a NumPy .npz file (path relative to this file)
```

Examples
--------
>>> import pathlib, tempfile, brakectl
>>> path = pathlib.Path(tempfile.mkdtemp()) / "k.toml"
>>> _ = path.write_text('inputs = ["q1_dot", "q2_dot"]\\noutputs = ["M1", "M2"]\\n'
...                     'D = [[2.0, 0.0], [0.0, 2.0]]\\n')
>>> ctrl = brakectl.load_controller(path)
>>> ctrl.inputs, ctrl.D.tolist()
(('q1_dot', 'q2_dot'), [[2.0, 0.0], [0.0, 2.0]])
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np

from brakectl.feedback.closed_loop import Controller
from brakectl.models.family import real_matrix

KEYS = ("inputs", "outputs", "A", "B", "C", "D")


def load_controller(path: str | Path) -> Controller:
    """Read a controller file (see the module docstring).

    Raises
    ------
    ValueError
        One line naming the file and the problem: missing or unreadable file, bad TOML,
        unknown key, missing signal names, a matrix of the wrong size, non-finite entries,
        a missing ``.npz`` array. Whether the names are signals of the brake is checked by
        :func:`brakectl.closed_loop`.
    """
    path = Path(path)
    where = f"controller file {str(path)!r}"
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ValueError(f"{where} not found") from None
    except OSError as exc:
        raise ValueError(f"{where}: cannot read it: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise ValueError(f"{where} is not UTF-8 text") from None
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{where} is not valid TOML: {exc}") from None
    unknown = sorted(set(data) - set(KEYS))
    if unknown:
        raise ValueError(f"{where}: unknown key {unknown[0]!r}; keys are: {', '.join(KEYS)}")
    names = {}
    for key in ("inputs", "outputs"):
        value = data.get(key)
        if not (isinstance(value, list) and value and all(isinstance(x, str) and x.strip()
                                                          for x in value)):
            raise ValueError(f"{where}: {key!r} must be a non-empty list of signal names")
        dup = sorted({x for x in value if value.count(x) > 1})
        if dup:
            raise ValueError(f"{where}: {key} names {dup[0]!r} twice")
        names[key] = tuple(value)
    n_in, n_out = len(names["inputs"]), len(names["outputs"])
    mats = {k: _matrix(data[k], k, path, where) for k in ("A", "B", "C", "D") if k in data}
    dynamic = [k for k in ("A", "B", "C") if k in mats]
    if dynamic and len(dynamic) < 3:
        missing = [k for k in ("A", "B", "C") if k not in mats]
        raise ValueError(f"{where}: a dynamic controller needs A, B and C; {missing[0]} "
                         "is missing")
    if not dynamic and "D" not in mats:
        raise ValueError(f"{where}: give D (a static gain) or A, B, C (and D)")
    n = mats["A"].shape[0] if dynamic else 0
    D = mats.get("D", np.zeros((n_out, n_in)))
    A = mats.get("A", np.zeros((0, 0)))
    B = mats.get("B", np.zeros((0, n_in)))
    C = mats.get("C", np.zeros((n_out, 0)))
    for key, X, shape, why in (
            ("A", A, (n, n), "square"),
            ("B", B, (n, n_in), f"{n} states x {n_in} inputs"),
            ("C", C, (n_out, n), f"{n_out} outputs x {n} states"),
            ("D", D, (n_out, n_in), f"{n_out} outputs x {n_in} inputs")):
        if X.shape != shape:
            raise ValueError(f"{where}: {key} has shape {X.shape}, expected {shape} ({why})")
    return Controller(A, B, C, D, names["inputs"], names["outputs"])


def _matrix(value, key: str, path: Path, where: str) -> np.ndarray:
    if isinstance(value, str):
        file, sep, name = value.rpartition(":")
        if not sep or not file or not name:
            raise ValueError(f"{where}: {key} = {value!r} is neither a matrix nor "
                             "'file.npz:NAME'")
        npz = (path.parent / file) if not Path(file).is_absolute() else Path(file)
        try:
            arrays = np.load(npz, allow_pickle=False)
        except (OSError, EOFError) as exc:
            raise ValueError(f"{where}: {key}: cannot read {str(npz)!r}: "
                             f"{getattr(exc, 'strerror', None) or exc}") from None
        except ValueError:  # numpy's refusal to unpickle: not an array file
            arrays = None
        if not isinstance(arrays, np.lib.npyio.NpzFile):
            raise ValueError(f"{where}: {key}: {str(npz)!r} is not an .npz archive "
                             "(numpy.savez)")
        with arrays:
            if name not in arrays.files:
                raise ValueError(f"{where}: {key}: no array {name!r} in {str(npz)!r} "
                                 f"(it has: {', '.join(arrays.files) or 'none'})")
            value = arrays[name]
    value = real_matrix(value, f"{where}: {key}")
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{where}: {key} must be a matrix of numbers (a list of rows of equal "
                         "length)") from None
    if a.ndim == 1 and a.size:
        a = a[None, :]
    if a.ndim != 2:
        raise ValueError(f"{where}: {key} must be a matrix (a list of rows), got {a.ndim} "
                         "dimensions")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{where}: {key} has non-finite entries")
    return a
