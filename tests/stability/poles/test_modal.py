"""Modal table of the coupled model against an independent eigen solver, and the CLI."""

from __future__ import annotations

import importlib
import json
import math
import os
import re

import numpy as np
import pytest
import scipy.linalg
from coupled_modes import qz_modes

import brakectl
from brakectl.cli import main


@pytest.mark.parametrize("speed", [4.0, 12.0])
def test_modal_table_matches_pencil_eigenvalues(paper, speed):
    M, C, K = brakectl.linear_matrices(paper, speed)
    n = 8
    # generalized eigenproblem of the (M, C, K) pencil, first companion form (QZ)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-K, -C]])
    B = np.block([[np.eye(n), np.zeros((n, n))], [np.zeros((n, n)), M]])
    ev = scipy.linalg.eig(A, B, right=False)
    upper = ev[ev.imag > 1e-6 * np.abs(ev).max()]
    upper = upper[np.argsort(upper.imag)]
    table = brakectl.modal_table(paper, speed)
    # measured 8.4e-11 and 3.2e-8 (the tilt modes' damping ratios, about 1e-4)
    assert table.frequency_hz[1:] == pytest.approx(upper.imag / (2 * np.pi), rel=2e-10)
    zeta = -upper.real / np.abs(upper)
    assert table.damping_ratio[1:] == pytest.approx(zeta, rel=1e-7, abs=0)
    assert table.frequency_hz[0] == 0.0 and math.isnan(table.damping_ratio[0])
    # the real pair of the pencil: 0 (rigid body) and a damped companion
    real = np.sort(np.abs(ev[np.abs(ev.imag) <= 1e-6 * np.abs(ev).max()]))
    assert real.size == 2 and real[0] <= 1e-6


def test_disc_tilt_modes_near_kt_over_id(paper):
    table = brakectl.modal_table(paper, 4.0)
    f_tilt = math.sqrt(1.88e7 / 0.16) / (2 * math.pi)  # 1725 Hz, spec section 3
    tilts = [f for f, d in zip(table.frequency_hz, table.dominant_dof, strict=True)
             if d in ("q1", "q2")]
    assert len(tilts) == 2
    assert tilts == pytest.approx([f_tilt, f_tilt], rel=0.02)


@pytest.mark.parametrize("speed", [4.0, 12.0])
def test_energy_shares_and_dominant_dofs_equal_qz_mode_shapes(paper, speed):
    """The shares against QZ's eigenvectors (a different solver and a different form)."""
    _, _, share, dominant = qz_modes(paper, speed)
    table = brakectl.modal_table(paper, speed)
    # measured 1.2e-9, on the two disc-tilt modes 1 % apart in frequency (their shapes are
    # sensitive); 1e-13 on the others
    np.testing.assert_allclose(table.energy_share[1:], share, rtol=0, atol=3e-9)
    assert list(table.dominant_dof[1:]) == dominant
    assert table.dominant_dof[0] == "q3"  # rigid body: the drivetrain turns, the disc most


def _table_rows(out: str):
    lines = out.strip().splitlines()
    return [line.split() for line in lines[2:]]


@pytest.mark.parametrize("speed", [4.0, 12.0])
def test_cli_modes_table_and_json_values_equal_qz(capsys, paper, speed):
    freq, zeta, _, dominant = qz_modes(paper, speed)
    assert main(["modes", "--speed", f"{speed:g}"]) == 0
    out = capsys.readouterr().out
    assert "mean mesh stiffness 1.6e+08 N/m" in out.splitlines()[0]
    rows = _table_rows(out)
    assert len(rows) == 8
    assert rows[0] == ["1", "0", "rigid", "body", "q3"]
    for row, f, z, d in zip(rows[1:], freq, zeta, dominant, strict=True):
        assert float(row[1]) == pytest.approx(f, rel=5e-6)  # printed to 6 digits
        assert float(row[2]) == pytest.approx(z, rel=5e-4)  # printed to 4 digits
        assert row[3] == d
    assert main(["modes", "--speed", f"{speed:g}", "--json"]) == 0
    modes = json.loads(capsys.readouterr().out)["modes"]
    # measured 8.4e-11 (frequency) and 3.2e-8 (damping ratio of the tilt modes: about 1e-4,
    # a growth rate 1e4 times smaller than |lambda|)
    np.testing.assert_allclose([m["frequency_hz"] for m in modes[1:]], freq, rtol=2e-10)
    np.testing.assert_allclose([m["damping_ratio"] for m in modes[1:]], zeta, rtol=1e-7)
    assert [m["dominant_dof"] for m in modes[1:]] == dominant


def test_unstable_brake_shows_negative_damping(paper):
    above = brakectl.modal_table(paper, 12.0)  # above the critical speed 6.658 rad/s
    below = brakectl.modal_table(paper, 4.0)
    assert np.nanmin(above.damping_ratio) < 0 < np.nanmin(below.damping_ratio)


def test_modal_csv(paper, tmp_path):
    assert brakectl.modal_table(paper, 4.0).to_csv(tmp_path / "m.csv") is None
    lines = (tmp_path / "m.csv").read_text().splitlines()
    assert lines[0].startswith("mode,frequency_hz,damping_ratio,dominant_dof,share_y1")
    assert len(lines) == 9


def test_cli_modes_json(capsys, write_toml):
    path = write_toml("[gear]\nk_min = 1.6e8\nk_max = 1.6e8\n")
    assert main(["modes", "--params", str(path), "--speed", "4", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    modes = out["modes"]
    assert len(modes) == 8 and set(modes[0]) == {"frequency_hz", "damping_ratio",
                                                 "dominant_dof"}
    assert modes[0]["frequency_hz"] == 0.0 and modes[0]["damping_ratio"] is None
    assert any(m["dominant_dof"] == "q1" for m in modes)


def test_cli_simulate_writes_csv(tmp_path):
    out = tmp_path / "r.csv"
    assert main(["simulate", "--speed", "12", "--duration", "0.005", "--out", str(out)]) == 0
    header = out.read_text().splitlines()[0].split(",")
    assert header[0] == "time_s" and header[-1] == "q3_dot_rad_s" and len(header) == 17


@pytest.mark.parametrize("argv, words", [
    (["simulate", "--speed", "12", "--duration", "0", "--out", "x.csv"], "duration"),
    (["simulate", "--speed", "12", "--duration", "1", "--out", "/no/such/dir/x.csv"],
     "cannot write"),
    (["simulate", "--speed", "-1", "--duration", "1", "--out", "x.csv"], "speed"),
    (["modes", "--speed", "0"], "speed"),
], ids=["duration", "unwritable", "speed", "modes-speed"])
def test_cli_bad_input_exit_2(argv, words, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert words in err and err.count("\n") == 1


def test_cli_simulate_keeps_partial_result_when_disc_stops(tmp_path, write_toml, capsys):
    path = write_toml("[load]\nT_m = 1e3\n")
    with pytest.raises(brakectl.SimulationError) as info:
        brakectl.simulate(brakectl.load_params(path), 0.01, 0.05)
    part = info.value.partial
    out = tmp_path / "r.csv"
    argv = ["simulate", "--params", str(path), "--speed", "0.01", "--duration", "0.05",
            "--out", str(out)]
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert "disc speed" in err and f"{info.value.time:.6g}" in err and err.count("\n") == 1
    rows = np.loadtxt(out, delimiter=",", skiprows=1, ndmin=2)
    assert rows.shape == (part.time.size, 17) and rows[-1, 0] == part.time[-1] < 0.05
    assert np.array_equal(rows[:, 1:9], part.states[:8].T) and np.all(0.01 + rows[:, -1] > 0)


def _no_simulation(monkeypatch):
    """Make any call of ``brakectl.simulate.simulate`` fail the test."""
    def never(*_, **__):
        raise AssertionError("simulated although --out cannot be written")

    monkeypatch.setattr(importlib.import_module("brakectl.dynamics.simulation"), "simulate", never)


def test_cli_simulate_checks_out_is_writable_before_integrating(tmp_path, monkeypatch, capsys):
    _no_simulation(monkeypatch)
    out = tmp_path / ("x" * 300 + ".csv")  # the folder exists, the name is too long
    argv = ["simulate", "--speed", "12", "--duration", "0.005", "--out", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "cannot write" in err and "too long" in err and err.count("\n") == 1


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write read-only files")
def test_cli_simulate_read_only_out_fails_before_integrating(tmp_path, monkeypatch, capsys):
    _no_simulation(monkeypatch)
    out = tmp_path / "r.csv"
    out.write_text("keep\n")
    out.chmod(0o444)
    argv = ["simulate", "--speed", "12", "--duration", "0.005", "--out", str(out)]
    assert main(argv) == 2
    assert "cannot write" in capsys.readouterr().err and out.read_text() == "keep\n"


def test_cli_simulate_check_keeps_existing_file_and_leaves_no_new_one(tmp_path, write_toml,
                                                                      capsys):
    stiff = write_toml("[gear]\nk_max = 5e10\n")  # too stiff for the default step
    old, new = tmp_path / "old.csv", tmp_path / "new.csv"
    old.write_text("keep\n")
    for out in (old, new):
        argv = ["simulate", "--params", str(stiff), "--speed", "12", "--duration", "0.002",
                "--out", str(out)]
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert "too long" in err and err.count("\n") == 1
    assert old.read_text() == "keep\n" and not new.exists()
    # the message names the longest admissible step; with it the run goes through
    step = re.search(r"max_step <= ([0-9.e+-]+) s", err).group(1)
    argv = ["simulate", "--params", str(stiff), "--speed", "12", "--duration", "0.002",
            "--max-step", step, "--out", str(new)]
    assert main(argv) == 0
    assert np.loadtxt(new, delimiter=",", skiprows=1).shape == (41, 17)


# From the outside review of issue 8 (formerly tests/test_review_issue8.py):
def test_modal_table_to_dict_says_where_it_was_taken(capsys):
    # like Modes.to_dict, the dict stands alone: the speed and the mesh stiffness of the
    # table; spec section 3: k_mean = (epsilon - 1) k_max + (2 - epsilon) k_min = 1.6e8 N/m
    from brakectl.cli import main

    d = brakectl.modal_table(brakectl.preset("paper"), 4.0).to_dict()
    assert d["speed"] == 4.0 and d["k"] == pytest.approx(1.6e8, rel=1e-15)
    assert main(["modes", "--speed", "4", "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == json.loads(json.dumps(d))


def test_modes_csv_keeps_the_shares_at_full_precision(paper, tmp_path):
    """REVIEW20 #7: the ``dofs`` column was rounded to 3 digits; every share must read back
    as the float the API holds (repr round trip), as every other CSV column does."""
    import csv

    ms = brakectl.modes(paper, 12.0)
    ms.to_csv(tmp_path / "modes.csv")
    with open(tmp_path / "modes.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == len(ms.modes)
    for row, m in zip(rows, ms.modes, strict=True):
        got = [(d, float(s)) for d, s in (item.split(":") for item in row["dofs"].split())]
        assert got == [(d, float(s)) for d, s in m.participating]
    assert any(len(item.split(":")[1]) > 6 for row in rows for item in row["dofs"].split())
