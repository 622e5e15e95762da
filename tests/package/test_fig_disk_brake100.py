"""Smoke run of ``analyses/fig_disk_brake100.py`` on a small grid, checked against the
closed-form divergence friction ``det(K1 + f KR) = 0`` (generalised eigenvalues of the raw
``.mat`` matrices, read here with scipy.io.loadmat, not through brakectl)."""

import csv
import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest
import scipy.io
import scipy.linalg

ROOT = Path(__file__).resolve().parents[2]


def _script():
    spec = importlib.util.spec_from_file_location(
        "fig_disk_brake100", ROOT / "analyses" / "fig_disk_brake100.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
def test_fig_disk_brake100_smoke(tmp_path):
    numbers = _script().main(out=tmp_path, speed_range=(2 * math.pi, 2.02 * math.pi),
                             n_speeds=3, map_grid=(4, 2))
    for name in ("fig_disk_brake100_campbell.png", "fig_disk_brake100_map.png",
                 "fig_disk_brake100_campbell.csv", "fig_disk_brake100_crossings.csv",
                 "fig_disk_brake100_map.csv"):
        assert (tmp_path / name).stat().st_size > 0, name
    with open(tmp_path / "fig_disk_brake100_map.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    assert rows[0][0] == "friction" and len(rows) == 1 + 4 * 2
    raw = scipy.io.loadmat(ROOT / "brakectl" / "data" / "disk_brake100" / "disk_brake100.mat")
    t = scipy.linalg.eigvals(raw["K1"], -raw["KR"])
    t = t[np.isfinite(t)]
    first = np.sort(t.real[(np.abs(t.imag) <= 1e-9 * np.abs(t)) & (t.real > 0)])[0]
    np.testing.assert_allclose(numbers["divergence_friction"][0], first, rtol=1e-12)
    # frictions 0, 0.5, 1, 1.5: stable without friction, unstable from 0.5 (above `first`)
    assert 0.0 < first < 0.5
    assert numbers["map_unstable_by_friction"] == [0, 2, 2, 2]
