"""Rough edges found by an outside review of issue 8, tried as a new user would.

- every public function of one disc speed refuses a speed outside 1e-6..1e6 rad/s in one
  line (README "Results": the documented limits), as pole_map and the CLI already did,
  instead of numpy overflow warnings and a matrix of NaN or inf;
- the report's parameter table says "set by the user" for every value the user changed,
  not the published source of the value it replaced;
- ``import brakectl; brakectl.plot.save(fig, ...)`` worked only after some result had been
  drawn (AttributeError before): the rooms of the package load on first use;
- the modes results are sequences with one-line reprs that name the model and print no
  arrays (the result convention of README "Results").
"""

from __future__ import annotations

import collections.abc
import json
import math
import os
import subprocess
import sys
import warnings

import numpy as np
import pytest

import brakectl
from brakectl.report.build import ReportSettings
from brakectl.report.inputs import ReportInputs
from brakectl.report.sections.brake import section_parameters

SINGLE_SPEED = {
    "brake_matrices": lambda p, s: brakectl.brake_matrices(p, s),
    "brake_system": lambda p, s: brakectl.brake_system(p, s),
    "modes": lambda p, s: brakectl.modes(p, s),
    "contact_loop": lambda p, s: brakectl.contact_loop(p, s, "k"),
    "contact_locus": lambda p, s: brakectl.contact_locus(p, s, "k", [1e6, 2e6]),
    "mesh_stiffness": lambda p, s: brakectl.mesh_stiffness(p, s),
    "linear_matrices": lambda p, s: brakectl.linear_matrices(p, s),
    "coupled_system": lambda p, s: brakectl.coupled_system(p, s),
    "coupled_state_space": lambda p, s: brakectl.coupled_state_space(p, s),
    "simulate": lambda p, s: brakectl.simulate(p, s, 1e-3),
}


@pytest.mark.parametrize("speed", [1e300, 1e7, 1e-7, 1e-300])
@pytest.mark.parametrize("name", sorted(SINGLE_SPEED))
def test_single_speed_functions_refuse_speeds_outside_the_limits(name, speed):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy overflow warning on the way
        with pytest.raises(ValueError, match=r"outside 1e-06\.\.1e\+06 rad/s") as info:
            SINGLE_SPEED[name](brakectl.preset("paper"), speed)
    assert "\n" not in str(info.value)


def test_brake_system_at_the_speed_limits_is_finite():
    # the edges of the accepted range are answered: A(speed) is finite, and its trace is
    # -tr(M^-1 C) with C = C0 + C1/speed + speed G (G skew, so it adds nothing): for the
    # paper's diagonal M = diag(I_D1, I_D2) that is -(C_11/I_D1 + C_22/I_D2)
    p = brakectl.preset("paper")
    for s in (1e-6, 1e6):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            a = brakectl.brake_system(p, s).A
            M, C, _ = brakectl.brake_matrices(p, s)
        assert np.all(np.isfinite(a))
        expected = -(C[0, 0] / M[0, 0] + C[1, 1] / M[1, 1])
        assert np.trace(a) == pytest.approx(expected, rel=1e-12)  # achieved: ~1e-16


def _table_rows(params):
    section = section_parameters(ReportInputs(params, ReportSettings.quick()))
    table = next(b for b in section.blocks if hasattr(b, "rows"))
    text = next(b for b in section.blocks if not hasattr(b, "rows")).text
    return {r[0]: r for r in table.rows}, text


def test_report_says_set_by_the_user_for_every_changed_value():
    # the user's own input is the reference: k_y1 and mu changed, C_y2 set explicitly
    p = (brakectl.preset("paper").with_value("k_y1", 4e8).with_value("mu", 0.35)
         .with_value("C_y2", 1200.0))
    rows, text = _table_rows(p)
    for name in ("gear.k_y1", "brake.mu", "gear.C_y2"):
        assert rows[name][4] == "set by the user", rows[name]
    # unchanged values keep their origin; C_y1 follows k_y1 and says it is derived
    assert rows["brake.k"][4] == "paper"
    assert rows["gear.k_y2"][4].startswith("cited source")
    assert "derived from the damping ratio zeta_y1" in rows["gear.C_y1"][4]
    assert float(rows["gear.C_y1"][1]) == pytest.approx(2 * 0.05 * math.sqrt(4e8 * 1.8),
                                                        rel=1e-5)  # 6 digits printed
    assert "3 set by the user" in text


def test_report_of_the_paper_values_has_nothing_set_by_the_user():
    rows, text = _table_rows(brakectl.preset("paper"))
    assert not [r for r in rows.values() if r[4] == "set by the user"]
    assert "set by the user" not in text


def test_modes_is_a_sequence_with_a_one_line_repr():
    p = brakectl.preset("paper")
    m = brakectl.modes(p, 8.0)
    assert isinstance(m, collections.abc.Sequence)
    assert len(m) == 2 and list(m) == list(m.modes) and m[-1] is m.modes[-1]
    assert m[:1] == m.modes[:1]
    # at 8 rad/s, above the critical speed 6.658 rad/s (test_critical_speed), one mode grows
    assert repr(m) == "Modes(2 modes at speed 8 rad/s, 1 unstable, model=Params(four_contact))"


def test_modal_table_rows_print_no_arrays():
    row = brakectl.modal_table(brakectl.preset("paper"), 12.0)[1]
    text = repr(row)
    assert "array" not in text and "\n" not in text and len(text) < 120
    assert text.startswith("ModalTableRow(frequency_hz=") and repr(row.dominant_dof) in text


def test_plot_save_after_a_bare_import(tmp_path):
    # README: "brakectl.plot.save(fig, stem, formats=...)"; a user's own figure, no result
    # drawn first, in a fresh interpreter (nothing of brakectl.plot imported before)
    code = ("import sys, brakectl\nassert 'matplotlib' not in sys.modules\n"
            "from matplotlib.figure import Figure\nfig = Figure()\nfig.add_subplot().plot([0, 1])\n"
            f"brakectl.plot.save(fig, {str(tmp_path / 'own')!r}, formats=('png',))\n")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120,
                   env={**os.environ, "MPLBACKEND": "Agg"})
    assert (tmp_path / "own.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_unknown_attribute_is_an_attribute_error():
    with pytest.raises(AttributeError, match="has no attribute 'no_such_name'"):
        brakectl.no_such_name  # noqa: B018
    assert not hasattr(brakectl, "_private")


def test_boundary_repr_reads_like_the_others():
    # one branch over mu = 0.1..0.5 (one destabilising crossing at each, 5.637 and 7.359
    # rad/s, the lines of the critical-speed plot); ranges "lo..hi" as in StabilityMap
    b = brakectl.stability_boundary(brakectl.preset("paper"), "mu", [0.1, 0.5],
                                    progress=False)
    assert repr(b).startswith("StabilityBoundary(mu = 0.1..0.5, 2 points, 1 branch, ")


def test_pole_map_repr_says_where_it_is_unstable():
    # the paper brake: destabilising at 6.658 rad/s, stabilising at 1.076e5 rad/s (the
    # crossings of test_critical_speed); "unstable from" only if it stays unstable
    p = brakectl.preset("paper")
    assert "unstable from 10 rad/s" in repr(brakectl.pole_map(p, [1.0, 10.0, 100.0]))
    text = repr(brakectl.pole_map(p, [1.0, 10.0, 1e6]))
    assert "unstable at 1 of 3 speeds, first 10 rad/s" in text
    assert repr(brakectl.pole_map(p, 5.0)).startswith("PoleMap(5 rad/s x 4 poles, stable")


def test_simulate_out_dash_writes_the_csv_to_stdout(capsys, tmp_path, monkeypatch):
    # '-' is stdout, as for most command-line tools; it created a file named '-' before.
    # Reference: the CSV that --out FILE writes for the same run (a deterministic
    # fixed-step integration)
    from brakectl.cli import main

    monkeypatch.chdir(tmp_path)
    argv = ["simulate", "--speed", "12", "--duration", "0.002"]
    assert main([*argv, "--out", "-"]) == 0
    out, err = capsys.readouterr()
    assert main([*argv, "--out", "file.csv"]) == 0
    capsys.readouterr()
    assert out == (tmp_path / "file.csv").read_text()
    assert out.startswith("time_s,y1_m,y2_m,")
    assert len(out.splitlines()) == 41 + 1  # 0..2 ms at 20 kHz
    assert err == "wrote stdout (41 samples, 0.002 s)\n"
    assert not (tmp_path / "-").exists()


def test_modal_table_to_dict_says_where_it_was_taken(capsys):
    # like Modes.to_dict, the dict stands alone: the speed and the mesh stiffness of the
    # table; spec section 3: k_mean = (epsilon - 1) k_max + (2 - epsilon) k_min = 1.6e8 N/m
    from brakectl.cli import main

    d = brakectl.modal_table(brakectl.preset("paper"), 4.0).to_dict()
    assert d["speed"] == 4.0 and d["k"] == pytest.approx(1.6e8, rel=1e-15)
    assert main(["modes", "--speed", "4", "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == json.loads(json.dumps(d))
