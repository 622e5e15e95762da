"""Code generation for the coupled model's tilt integration: the fixed-order extrapolation
step as a CasADi expression and its compilation to C.

One Gragg-Bulirsch-Stoer extrapolation step of fixed order 14 (:func:`extrapolation_step`,
its substeps :data:`SEQUENCE`, evaluation times :data:`NODES`, accuracy limit
:data:`STEP_LIMIT`) is written as a CasADi graph of any right-hand side; :func:`compiled`
compiles a CasADi function to C once per machine when a compiler is found (cached in
``~/.cache/brakectl``), else returns it for CasADi's virtual machine (same results).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from fractions import Fraction
from pathlib import Path

import casadi as ca

SEQUENCE = (2, 4, 6, 8, 10, 12, 14)
"""Midpoint substeps of the Gragg-Bulirsch-Stoer extrapolation (order 2 len = 14)."""

STEP_LIMIT = 3.0
"""Largest ``h |lambda|`` admitted for the fixed-order step (an accuracy limit).

On ``y' = lambda y`` one step multiplies ``y`` by a polynomial ``R(z)`` of degree 14 in
``z = h lambda``. In the left half-disc ``|z| <= 3`` it differs from ``exp(z)`` by at most
1.1e-5 (worst on the imaginary axis; 2.5e-8 at ``|z| = 2``, 8e-4 at 4) and ``|R(z)|`` stays
below ``1 + 3.5e-6``; it blows up beyond ``|z|`` = 6.3 on the imaginary axis. Only the
tilts are integrated by this step (the drivetrain is exact), but they see ``W(t)``, which
varies at the drivetrain's frequencies inside a step, and the extrapolation treats that
time dependence like a mode of the same frequency; so ``lambda`` is still checked over the
whole model's linearisation (``W = speed``, ``k_min`` and ``k_max``). For the drivetrain the
limit is no longer an accuracy limit (it is exact at any step); the paper preset's default
step has ``h |lambda| = 2.2`` (7.1 kHz at ``k_max``).
"""

def extrapolation_step(f, x, h, timed=False):
    """One step of Gragg-Bulirsch-Stoer extrapolation (fixed order 14, no step control).

    Gragg's modified midpoint rule with ``n`` substeps has an error expansion in even
    powers of ``h / n``; Aitken-Neville extrapolation of the results for the ``n`` of
    :data:`SEQUENCE` to ``h / n -> 0`` removes its first six terms. 50 evaluations of
    ``f`` per step (``f(x)`` is shared). With ``timed``, ``f`` is called as ``f(z, s)``,
    ``s`` the evaluation time as a :class:`~fractions.Fraction` of the step (one of
    :data:`NODES`).
    """
    def g(z, s):
        return f(z, s) if timed else f(z)

    f0 = g(x, Fraction(0))
    rows = []
    for i, n in enumerate(SEQUENCE):
        hs = h / n
        z_prev, z = x, x + hs * f0
        for j in range(1, n):
            z_prev, z = z, z_prev + 2 * hs * g(z, Fraction(j, n))
        row = [z]
        for j in range(1, i + 1):
            ratio = (n / SEQUENCE[i - j]) ** 2
            row.append(row[j - 1] + (row[j - 1] - rows[i - 1][j - 1]) / (ratio - 1))
        rows.append(row)
    return rows[-1][-1]


NODES = tuple(sorted({Fraction(j, n) for n in SEQUENCE for j in range(n)}))
"""The 36 times (fractions of the step) at which one extrapolation step evaluates ``f``."""



def compiled(fn: ca.Function) -> ca.Function:
    """``fn`` compiled to C and loaded, cached on disk by a hash of its source; ``fn``
    itself when no C compiler works (the results are the same, only slower)."""
    cc = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")
    if cc is None:
        return fn
    gen = ca.CodeGenerator(f"{fn.name()}.c", {"with_header": False})
    gen.add(fn)
    source = gen.dump()
    key = hashlib.sha256((source + cc).encode()).hexdigest()[:16]
    root = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "brakectl"
    lib = root / f"{fn.name()}-{key}.so"
    try:
        if not lib.exists():
            root.mkdir(parents=True, exist_ok=True)
            with tempfile.TemporaryDirectory(dir=root) as tmp:
                c_file, so_file = Path(tmp) / "f.c", Path(tmp) / "f.so"
                c_file.write_text(source, encoding="utf-8")
                done = subprocess.run([cc, "-O2", "-shared", "-fPIC", "-o", str(so_file),
                                       str(c_file)], capture_output=True, check=False)
                if done.returncode != 0:
                    return fn
                os.replace(so_file, lib)
        return ca.external(fn.name(), str(lib))
    except (OSError, RuntimeError):
        return fn
