"""Start-up: ``import brakectl`` and the light commands load no heavy package.

Each check runs a fresh interpreter and reads its ``sys.modules`` (what was imported is a
fact of the run, not a timing; timings are in ``analyses/benchmark_startup.py``). The
``poles`` command computes eigenvalues of the state matrix with numpy instead of calling
``control.poles``; its numbers are checked against ``control.poles(brake_system(...))``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

HEAVY = ("matplotlib", "control", "casadi", "scipy.signal", "xarray", "dask")


def _modules_after(code: str) -> set[str]:
    """Top-level names of the modules imported by ``code`` in a fresh interpreter."""
    probe = code + "\nimport sys, json\nprint(json.dumps(sorted(sys.modules)))"
    proc = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                          timeout=120, check=True)
    return set(json.loads(proc.stdout.splitlines()[-1]))


def _heavy(modules: set[str], allowed=()) -> list[str]:
    return [h for h in HEAVY if h in modules and h not in allowed]


def test_import_brakectl_is_light():
    mods = _modules_after("import brakectl")
    assert _heavy(mods) == []
    assert "scipy.optimize" not in mods


def test_poles_command_is_light():
    mods = _modules_after("import sys\nfrom brakectl.cli import main\n"
                          "main(['poles', '--speed', '5', '--json'])")
    assert _heavy(mods) == []


def test_critical_speed_command_needs_only_casadi():
    # the crossings are solved by the CasADi rootfinder: casadi is the one heavy import
    mods = _modules_after("from brakectl.cli import main\nmain(['critical-speed', '--json'])")
    assert _heavy(mods, allowed=("casadi",)) == []
    assert "casadi" in mods and "scipy.optimize" not in mods


def test_crossing_module_defers_casadi():
    # no crossing solved, no casadi: importing the solver's module is light
    mods = _modules_after("import brakectl.stability.engines.crossing, brakectl.stability.boundary")
    assert _heavy(mods) == []


@pytest.mark.parametrize("speed", [0.5, 5.0, 6.658, 12.0, 1e3])
@pytest.mark.parametrize("preset", ["paper", "two_contact"])
def test_cli_poles_equal_control_poles(capsys, speed, preset):
    # reference: python-control's poles of the StateSpace (its own eigenvalue call)
    import control as ct

    import brakectl
    from brakectl.cli import main

    assert main(["poles", "--speed", repr(speed), "--preset", preset, "--json"]) == 0
    got = np.array([complex(p["re"], p["im"]) for p in json.loads(capsys.readouterr().out)
                    ["poles"]])
    ref = ct.poles(brakectl.brake_system(brakectl.preset(preset), speed))
    # same LAPACK eigenvalue problem on the same matrix: equal to a few ulp of |lambda|
    # (achieved: 0 to 2e-16 relative)
    assert np.sort_complex(got) == pytest.approx(np.sort_complex(ref),
                                                 rel=1e-14, abs=1e-14 * abs(ref).max())


def test_python_dash_m_runs_the_command_line():
    # reference: the same command through main() in a fresh interpreter
    argv = ["poles", "--speed", "5", "--json"]
    proc = subprocess.run([sys.executable, "-m", "brakectl.cli", *argv], capture_output=True,
                          text=True, timeout=120, check=False)
    assert proc.returncode == 0 and proc.stderr == ""
    code = "import sys; from brakectl.cli import main; sys.exit(main(sys.argv[1:]))"
    ref = subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True,
                         timeout=120, check=True)
    assert proc.stdout == ref.stdout and json.loads(proc.stdout)["speed"] == 5.0


# From the outside review of issue 8 (formerly tests/test_review_issue8.py): ``import brakectl;
# brakectl.plot.save(fig, ...)`` worked only after some result had been drawn (AttributeError
# before): the rooms of the package load on first use.
def test_plot_save_after_a_bare_import(tmp_path):
    # README: "brakectl.plot.save(fig, stem, formats=...)"; a user's own figure, no result
    # drawn first, in a fresh interpreter (nothing of brakectl.plot imported before)
    code = ("import sys, brakectl\nassert 'matplotlib' not in sys.modules\n"
            "from matplotlib.figure import Figure\nfig = Figure()\nfig.add_subplot().plot([0, 1])\n"
            f"brakectl.plot.save(fig, {str(tmp_path / 'own')!r}, formats=('png',))\n")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120,
                   env={**os.environ, "MPLBACKEND": "Agg"})
    assert (tmp_path / "own.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
