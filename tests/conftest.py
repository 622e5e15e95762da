"""Shared fixtures and independent reference computations for the brakectl tests.

Nothing here calls brakectl to obtain an expected value. The reference model is typed
straight from the model spec (section 1: the 2x2 ``C`` and ``K`` of the four-contact brake
and of the two-contact variant), its eigenvalues are the roots of the quartic
``det(lambda^2 M + lambda C + K)`` built from the matrix entries, and stability is decided
by the Routh-Hurwitz (Lienard-Chipart) conditions on that quartic, all in mpmath with 40
significant digits.
"""

from __future__ import annotations

import functools
import math
import os
import types

os.environ.setdefault("MPLBACKEND", "Agg")  # before anything imports matplotlib.pyplot
if os.environ.get("PYTEST_XDIST_WORKER"):
    # one BLAS thread per pytest-xdist worker (and the processes its tests start): a worker
    # per core already keeps every core busy, and two busy-waiting OpenBLAS threads per
    # worker would make the workers take the cores from each other
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import mpmath
import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

import brakectl

DPS = 40
"""Working precision (significant digits) of the mpmath reference."""

TABLE1 = {
    "r": 0.13,
    "h": 0.02,
    "I_D1": 0.16,
    "I_D2": 0.16,
    "I_D3": 0.32,
    "k_t": 1.88e7,
    "d_t": 0.1,
    "k": 6e6,
    "d": 5.0,
    "N0": 3000.0,
    "mu": 0.3,
    "alpha": math.pi / 6,
}
"""Paper Table 1 as fixed by the model spec (preset ``paper``), typed from the spec."""

ODD = {
    "r": 0.11,
    "h": 0.031,
    "I_D1": 0.147,
    "I_D2": 0.173,
    "I_D3": 0.291,
    "k_t": 1.71e7,
    "d_t": 0.37,
    "k": 4.3e6,
    "d": 7.9,
    "N0": 2450.0,
    "mu": 0.43,
    "alpha": 0.71,
}
"""Every value distinct and away from Table 1, so a swapped or dropped symbol shows."""

MODELS = ("four_contact", "two_contact")


def spec_matrices(values, speed, model="four_contact", lib=math):
    """``(M, C, K)`` as nested lists, transcribed from model spec section 1.

    ``lib`` is :mod:`math` (floats) or :mod:`mpmath` (the entries become ``mpf``).
    """
    num = float if lib is math else mpmath.mpf
    v = {name: num(x) for name, x in values.items()}
    r, h, mu, N0, k, d = v["r"], v["h"], v["mu"], v["N0"], v["k"], v["d"]
    k_t, d_t, I_D1, I_D2, I_D3 = v["k_t"], v["d_t"], v["I_D1"], v["I_D2"], v["I_D3"]
    W = num(speed)
    M = [[I_D1, num(0)], [num(0), I_D2]]
    if model == "four_contact":
        ca, sa = lib.cos(v["alpha"]), lib.sin(v["alpha"])
        C = [
            [mu * h**2 * N0 / (2 * r * W) + d_t + 2 * d * r**2 * (1 + ca), W * I_D3],
            [-W * I_D3 - 2 * d * (mu * r * h + r**2 * sa), d_t],
        ]
        K = [
            [k_t + 2 * N0 * h + 2 * k * r**2 * (1 + ca), mu * h**2 * N0 / (2 * r)],
            [
                -2 * mu * r * N0 * (1 + ca) - 2 * k * r * (mu * h + r * sa),
                k_t + 2 * N0 * (h + mu**2 * h + r * mu * sa),
            ],
        ]
    elif model == "two_contact":
        C = [
            [mu * h**2 * N0 / (2 * r * W) + d_t + 2 * d * r**2, W * I_D3],
            [-W * I_D3 - 2 * d * mu * r * h, d_t],
        ]
        K = [
            [k_t + 2 * N0 * h + 2 * k * r**2, mu * h**2 * N0 / (2 * r)],
            [-2 * mu * r * N0 - 2 * k * r * mu * h, k_t + 2 * N0 * h * (1 + mu**2)],
        ]
    else:
        raise AssertionError(model)
    return M, C, K


def quartic(M, C, K):
    """Coefficients ``(a4, a3, a2, a1, a0)`` of ``det(l^2 M + l C + K)`` (M diagonal)."""
    m1, m2 = M[0][0], M[1][1]
    a4 = m1 * m2
    a3 = m1 * C[1][1] + m2 * C[0][0]
    a2 = m1 * K[1][1] + m2 * K[0][0] + C[0][0] * C[1][1] - C[0][1] * C[1][0]
    a1 = C[0][0] * K[1][1] + C[1][1] * K[0][0] - C[0][1] * K[1][0] - K[0][1] * C[1][0]
    a0 = K[0][0] * K[1][1] - K[0][1] * K[1][0]
    return a4, a3, a2, a1, a0


def hurwitz(coeffs):
    """The Hurwitz determinant ``a3 a2 a1 - a4 a1^2 - a0 a3^2`` of the quartic."""
    a4, a3, a2, a1, a0 = coeffs
    return a3 * a2 * a1 - a4 * a1**2 - a0 * a3**2


def _mp_coeffs(values, speed, model):
    return quartic(*spec_matrices(values, speed, model, lib=mpmath))


def hurwitz_at(values, speed, model="four_contact"):
    """Hurwitz determinant at ``speed``, as an ``mpf`` (40 digits)."""
    with mpmath.workdps(DPS):
        return hurwitz(_mp_coeffs(values, speed, model))


def hurwitz_stable(values, speed, model="four_contact") -> bool:
    """Lienard-Chipart: every coefficient > 0 and the Hurwitz determinant > 0."""
    with mpmath.workdps(DPS):
        c = _mp_coeffs(values, speed, model)
        return all(a > 0 for a in c) and hurwitz(c) > 0


def quartic_roots(values, speed, model="four_contact") -> np.ndarray:
    """The four eigenvalues as roots of the characteristic quartic (mpmath polyroots)."""
    with mpmath.workdps(DPS):
        c = _mp_coeffs(values, speed, model)
        opts = {"maxsteps": 200, "extraprec": 2 * DPS}
        try:
            roots = mpmath.polyroots(c[::-1], asc=True, **opts)
        except TypeError:  # mpmath < 1.4 takes the coefficients highest power first
            roots = mpmath.polyroots(c, **opts)
        return np.array([complex(z) for z in roots])


@functools.cache
def _critical_speed(items, model, lo, hi):
    values = dict(items)
    with mpmath.workdps(DPS):
        lo, hi = mpmath.mpf(lo), mpmath.mpf(hi)
        if not (hurwitz_at(values, lo, model) > 0 > hurwitz_at(values, hi, model)):
            raise AssertionError(f"no stable-to-unstable bracket in [{lo}, {hi}]")
        for _ in range(70):  # bracket shrinks by 2^-70
            mid = (lo + hi) / 2
            if hurwitz_at(values, mid, model) > 0:
                lo = mid
            else:
                hi = mid
        return float((lo + hi) / 2)


def critical_speed(values, model="four_contact", lo=0.1, hi=100.0) -> float:
    """Speed at which the Hurwitz determinant turns negative, by bisection in ``[lo, hi]``."""
    return _critical_speed(tuple(sorted(values.items())), model, lo, hi)


def set_distance(a, b) -> float:
    """Largest mismatch between two equal-size sets of complex numbers, best pairing."""
    a, b = np.asarray(a).ravel(), np.asarray(b).ravel()
    assert a.shape == b.shape, (a.shape, b.shape)
    dist = np.abs(a[:, None] - b[None, :])
    rows, cols = linear_sum_assignment(dist)
    return float(dist[rows, cols].max())


def assert_same_poles(actual, expected, rtol):
    """The same pole set, each growth rate ``Re`` to ``rtol`` of its own size.

    Poles are paired by the assignment of least total distance; the frequency ``Im`` of
    each is held to ``rtol`` of ``|lambda|``. A tolerance relative to ``max |lambda|``
    would let growth rates 1e4 times smaller than the poles be wrong by their whole size.
    """
    a, b = np.asarray(actual).ravel(), np.asarray(expected).ravel()
    assert a.shape == b.shape, (a.shape, b.shape)
    rows, cols = linear_sum_assignment(np.abs(a[:, None] - b[None, :]))
    a, b = a[rows], b[cols]
    growth = np.abs(a.real - b.real) / np.abs(b.real)
    freq = np.abs(a.imag - b.imag) / np.abs(b)
    assert growth.max() <= rtol and freq.max() <= rtol, (
        f"growth rates differ by {growth.max():.3g}, frequencies by {freq.max():.3g} "
        f"(relative) > {rtol:.3g}:\n{a}\n{b}")


def make_params(values, model="four_contact") -> brakectl.Params:
    """The package's parameter object holding exactly ``values`` (brake table)."""
    return brakectl.Params(model=model, brake=brakectl.BrakeParams(**values))


@pytest.fixture
def paper() -> brakectl.Params:
    """The ``paper`` preset."""
    return brakectl.preset("paper")


@pytest.fixture
def two_contact() -> brakectl.Params:
    """The ``two_contact`` preset."""
    return brakectl.preset("two_contact")


@pytest.fixture
def spec():
    """The independent reference: spec matrices, quartic, Hurwitz, bisection, set compare."""
    return types.SimpleNamespace(
        TABLE1=dict(TABLE1),
        ODD=dict(ODD),
        MODELS=MODELS,
        matrices=spec_matrices,
        quartic=quartic,
        hurwitz=hurwitz,
        hurwitz_at=hurwitz_at,
        hurwitz_stable=hurwitz_stable,
        roots=quartic_roots,
        critical_speed=critical_speed,
        set_distance=set_distance,
        assert_same_poles=assert_same_poles,
        params=make_params,
    )


@pytest.fixture
def write_toml(tmp_path):
    """Write text to a fresh ``.toml`` file under ``tmp_path`` and return its path."""
    counter = iter(range(10**6))

    def write(text: str, name: str | None = None):
        path = tmp_path / (name or f"params{next(counter)}.toml")
        path.write_text(text, encoding="utf-8")
        return path

    return write


# -- pytest-xdist -------------------------------------------------------------------------
# `make test` runs the suite on every core (`-n auto --dist loadgroup`, pyproject.toml): a
# test goes to whichever worker is free, except the tests of one xdist group, which run on one
# worker, in their order. Grouped here:
# - every test of a module that uses a module- or session-scoped fixture of that module (a
#   dask cluster, a built report, a large model's scan): the fixture is built once, not once
#   per worker, and the module's tests see it as they do in a serial run;
# - tests/package/test_readme.py as a whole: its python blocks share one namespace and its command
#   lines one working folder, each reading what the blocks before it wrote.
# Nothing else is shared between tests: files go to tmp_path (one base folder per worker),
# dask clusters bind free ports (port 0), the compiled-simulation cache is written atomically.
ORDERED = {"tests/package/test_readme.py"}
"""Modules whose tests depend on each other's order (one group, whatever their fixtures)."""


def _module_fixture_group(item) -> str | None:
    module = item.nodeid.split("::")[0]
    if module in ORDERED:
        return module
    for defs in item._fixtureinfo.name2fixturedefs.values():
        fd = defs[-1]
        if fd.scope in ("module", "session") and fd.baseid == module:
            return module
    return None


def pytest_configure(config):
    if os.environ.get("PYTEST_XDIST_WORKER"):
        from threadpoolctl import threadpool_limits

        threadpool_limits(1, user_api="blas")  # in case numpy was loaded before this file


def pytest_collection_modifyitems(config, items):
    for item in items:
        group = _module_fixture_group(item)
        if group is not None:
            item.add_marker(pytest.mark.xdist_group(group))
