"""A model unstable at the lower end of the speed range says so first, everywhere.

Issue 17, point 1: a model with unstable poles already at the range's lower end has that
end as its critical speed, whatever crosses above; the summary, repr, CLI table, JSON,
boundary table/CSV/JSON/plot, the report and the design JSON say it before any crossing,
and every JSON carries ``critical_speed`` and ``unstable_poles``.

The models are a user's own (as in the issue): 4 DOF, friction making ``K`` non-symmetric,
a ``1/speed`` damping term, named factors ``friction`` and ``damping``; one has a mode with
negative damping (2 poles unstable at 0.01 rad/s). The second is the paper's brake in a
loop with a python-control controller whose own state is unstable (``A = 0.5``).

References (independent of brakectl's analyses): the unstable count at the lower end is
``numpy.linalg.eigvals`` of the state matrix ``[[0, I], [-M^-1 K, -M^-1 C]]`` typed here
from the matrices written to the model file; for the closed loop the state matrix is
python-control's ``feedback(plant, controller)`` of the brake at that speed.
"""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

import brakectl
from brakectl.cli import main

LO, HI = 0.01, 1e4

M = np.diag([1.0, 1.2, 0.9, 1.1])
K0 = np.array([[400.0, -100, 0, 0], [-100, 500, -120, 0], [0, -120, 650, 0], [0, 0, 0, 800]])
KF = np.zeros((4, 4))  # friction: skew coupling of DOFs 1-2 and 2-3, K non-symmetric
KF[0, 1], KF[1, 0], KF[1, 2], KF[2, 1] = 60.0, -60.0, 80.0, -80.0
C0 = np.diag([0.4, 0.4, 0.4, -0.5])  # DOF 4: negative damping, a pair unstable everywhere
CD = 0.02 * np.diag([1.0, 1.0, 1.0, 0.0])  # times damping / speed
G = np.zeros((4, 4))
G[0, 1], G[1, 0] = 0.02, -0.02

TOML = """name = "unstable4"
[parameters]
friction = 1.0
damping = 1.0
[matrices]
M = "m.npz:M"
C0 = "m.npz:C0"
C1 = { file = "m.npz:CD", times = "damping" }
G = "m.npz:G"
K0 = ["m.npz:K0", { file = "m.npz:KF", times = "friction" }]
"""


def reference_unstable(speed: float, friction: float = 1.0, damping: float = 1.0) -> int:
    """Poles with Re > 0 at ``speed``: numpy eigenvalues of the typed state matrix."""
    C = C0 + damping * CD / speed + speed * G
    K = K0 + friction * KF
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((4, 4)), np.eye(4)], [-Minv @ K, -Minv @ C]])
    return int(np.sum(np.linalg.eigvals(A).real > 0))


@pytest.fixture(scope="module")
def model_file(tmp_path_factory):
    folder = tmp_path_factory.mktemp("user")
    np.savez(folder / "m.npz", M=M, C0=C0, CD=CD, G=G, K0=K0, KF=KF)
    path = folder / "unstable4.toml"
    path.write_text(TOML)
    return path


@pytest.fixture(scope="module")
def result(model_file):
    return brakectl.critical_speeds(brakectl.load_model(model_file), (LO, HI))


def _lower_end(n: int, lo: float = LO) -> str:
    return f"unstable at the range's lower end, {lo:g} rad/s ({n} unstable poles)"


def _run(capsys, argv):
    rc = main(argv)
    out, err = capsys.readouterr()
    return rc, out, err


def test_reference_model_is_unstable_at_the_lower_end_with_crossings_above(result):
    assert reference_unstable(LO) == 2
    assert result.unstable_poles[0] == reference_unstable(LO)
    assert result.unstable_poles[1] == reference_unstable(HI)
    assert any(c.direction == "destabilising" for c in result.crossings)  # the trap
    assert result.critical_speed == LO


def test_summary_and_repr_say_the_lower_end_first(result):
    first = _lower_end(reference_unstable(LO))
    assert result.lower_end == first
    assert result.summary.startswith(first + "; destabilising at ")
    text = repr(result)
    assert text.startswith(f"CriticalSpeeds({first}; destabilising at ")
    assert text.index(first) < text.index("destabilising")


def test_json_has_critical_speed_and_unstable_poles_with_and_without_band(result, capsys,
                                                                         model_file):
    d = result.to_dict()
    assert d["critical_speed"] == LO
    assert d["unstable_poles"] == [reference_unstable(LO), reference_unstable(HI)]
    rc, out, err = _run(capsys, ["critical-speed", "--model", str(model_file), "--json"])
    assert (rc, err) == (0, "")
    obj = json.loads(out)
    assert obj["critical_speed"] == LO
    assert obj["unstable_poles"] == [2, reference_unstable(HI)]
    assert obj["summary"].startswith(_lower_end(2))
    # a stable model too: critical_speed and unstable_poles are in every JSON
    rc, out, _ = _run(capsys, ["critical-speed", "--range", "0.01:5", "--json"])
    obj = json.loads(out)
    assert rc == 0 and obj["critical_speed"] is None and obj["unstable_poles"] == [0, 0]


def test_cli_table_says_the_lower_end_before_the_crossings(capsys, model_file):
    rc, out, err = _run(capsys, ["critical-speed", "--model", str(model_file)])
    assert (rc, err) == (0, "")
    lines = out.splitlines()
    assert lines[0].startswith("crossings of the model unstable4")
    assert lines[1] == _lower_end(2)
    assert "destabilising" in lines[3]


def test_closed_loop_with_an_unstable_controller_state(capsys):
    import control as ct

    params = brakectl.preset("paper")
    controller = ct.ss([[0.5]], [[1.0, 0.0]], [[1e-3], [0.0]], [[1.0, 0.0], [0.0, 1.0]],
                       inputs=["q1", "q2"], outputs=["M1", "M2"])
    ref = ct.feedback(brakectl.brake_system(params, LO), controller)
    n_ref = int(np.sum(np.linalg.eigvals(ref.A).real > 0))
    assert n_ref == 1  # the controller's state; the brake alone is stable at 0.01 rad/s
    cs = brakectl.critical_speeds(brakectl.closed_loop(params, controller), (LO, 100.0))
    assert cs.unstable_poles[0] == n_ref and cs.critical_speed == LO
    first = f"unstable at the range's lower end, {LO:g} rad/s (1 unstable pole)"
    assert cs.summary.startswith(first + "; destabilising at ")
    assert repr(cs).startswith(f"CriticalSpeeds({first}; ")
    assert cs.to_dict()["unstable_poles"][0] == n_ref


def test_boundary_table_csv_json_and_repr(capsys, model_file, tmp_path):
    argv = ["boundary", "--model", str(model_file), "--vary", "friction=0.5:1.5:3"]
    rc, out, err = _run(capsys, argv)
    assert (rc, err) == (0, "")
    rows = [line for line in out.splitlines()[2:] if not line.startswith("  note")]
    # each value: the lower end first, then its crossings
    for v in (0.5, 1.0, 1.5):
        mine = [r for r in rows if float(r.split()[0]) == v]
        assert reference_unstable(LO, friction=v) == 2
        assert mine[0].split(None, 1)[1] == _lower_end(2)
        assert "destabilising" in mine[1]
    path = tmp_path / "b.csv"
    rc, _, _ = _run(capsys, [*argv, "--csv", str(path)])
    with open(path) as fh:
        table = list(csv.reader(fh))
    assert table[0] == ["friction", "branch", "speed_rad_s", "direction", "frequency_hz",
                        "status"]
    for v in ("0.5", "1.0", "1.5"):
        first = next(r for r in table[1:] if r[0] == v)
        assert first[2] == repr(LO) and first[5] == _lower_end(2)
    rc, out, _ = _run(capsys, [*argv, "--json"])
    (b,) = json.loads(out)["boundaries"]
    for point in b["points"]:
        assert point["critical_speed"] == LO
        assert point["unstable_poles"][0] == reference_unstable(LO, friction=point["value"])
        assert point["summary"].startswith(_lower_end(2))
    fam = brakectl.load_model(model_file)
    bd = brakectl.stability_boundary(fam, "friction", [0.5, 1.0], (LO, HI))
    assert "unstable at the range's lower end at 2 values of 2, critical speed 0.01..0.01" \
        in repr(bd)


def test_plots_mark_the_lower_end_first(result, model_file):
    import matplotlib.pyplot as plt

    ax = result.plot()
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels[0] == _lower_end(2)
    plt.close(ax.figure)
    fam = brakectl.load_model(model_file)
    bd = brakectl.stability_boundary(fam, "friction", [0.5, 1.0], (LO, HI))
    ax = bd.plot()
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels[0] == "unstable at the range's lower end"
    marker = next(line for line in ax.get_lines() if line.get_label() == labels[0])
    assert list(marker.get_ydata()) == [LO, LO]
    plt.close(ax.figure)


def test_report_table_says_the_lower_end_first(model_file):
    from brakectl.report.build import ReportSettings
    from brakectl.report.document import Table
    from brakectl.report.inputs import ReportInputs
    from brakectl.report.sections.family import section_critical_speeds

    fam = brakectl.load_model(model_file)
    section = section_critical_speeds(ReportInputs(fam, ReportSettings.quick()))
    (table,) = [b for b in section.blocks if isinstance(b, Table)]
    first = table.rows[0]
    assert first[0] == f"{ReportSettings.quick().speed_range[0]:.10g}"
    assert first[1] == "unstable at the range's lower end"
    assert "destabilising" in table.rows[1][1]


def test_worst_case_json_gives_the_unstable_poles(model_file, capsys):
    rc, out, err = _run(capsys, ["worst-case", "--model", str(model_file),
                                 "--bound", "friction=0.9:1.1", "--json"])
    assert (rc, err) == (0, "")
    obj = json.loads(out)
    assert obj["speed"] == LO and obj["unstable_at_lowest"] is True
    assert obj["unstable_poles"][0] == reference_unstable(LO)


def test_report_sensitivity_does_not_call_a_crossing_above_the_critical_speed(model_file):
    from brakectl.report.build import ReportSettings
    from brakectl.report.document import Paragraph
    from brakectl.report.inputs import ReportInputs
    from brakectl.report.sections.family import section_sensitivity

    inputs = ReportInputs(brakectl.load_model(model_file), ReportSettings.quick())
    text = " ".join(b.text for b in section_sensitivity(inputs).blocks
                    if isinstance(b, Paragraph))
    assert "unstable at the range's lower end" in text and "no derivative" in text


def test_boundary_csv_gives_the_lower_end_where_nothing_crosses(model_file):
    """Outside review: a value unstable at the lower end with no crossing above it in range
    (unstable throughout) had an empty speed in its CSV row, while a value with crossings had
    the lower end there: its critical speed must be in the speed column too. Reference: the
    numpy count at both ends of 0.01..0.02 rad/s (2 unstable poles at each, none crossing)."""
    hi = 0.02
    for v in (0.5, 1.0):
        assert reference_unstable(LO, friction=v) == reference_unstable(hi, friction=v) == 2
    bd = brakectl.stability_boundary(brakectl.load_model(model_file), "friction", [0.5, 1.0],
                                     (LO, hi))
    rows = list(bd.rows())  # the values the CSV writer gets (it writes floats by repr)
    assert [r[0] for r in rows] == [0.5, 1.0]
    for r in rows:
        assert r[2] == LO and r[5].startswith(_lower_end(2, LO) + "; no crossing in ")
