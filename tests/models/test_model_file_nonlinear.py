"""Model files with a ``[nonlinear]`` table: cubic springs read by name or index, the
linearisation every linear analysis sees, the CasADi force against the formula of the issue,
and one-line errors for bad entries."""

from __future__ import annotations

import cubic_model as cm
import numpy as np
import pytest

import brakectl
from brakectl.models.contract import NonlinearModel, as_family
from brakectl.models.nonlinear_rhs import first_order_rhs

SPRINGS = [(0, 1, 1e12), (0, None, 5e11)]


def test_springs_by_name_and_by_index_are_the_same_model(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    by_name = brakectl.load_model(cm.write_model(tmp_path / "a", SPRINGS))
    by_index = brakectl.load_model(cm.write_model(tmp_path / "b", SPRINGS, by_index=True))
    assert isinstance(by_name, NonlinearModel)
    assert by_name.springs == by_index.springs
    assert [(s.i, s.j, s.k3) for s in by_name.springs] == SPRINGS


def test_force_is_the_sum_of_the_cubic_springs_of_the_issue(tmp_path):
    m = brakectl.load_model(cm.write_model(tmp_path, SPRINGS))
    rng = np.random.default_rng(1)
    for _ in range(5):
        q, v = rng.normal(size=2) * 1e-4, rng.normal(size=2) * 1e-2
        # the issue: -k3 (x1 - x2)^3 on x1, +k3 (x1 - x2)^3 on x2, -k3 x1^3 on x1, as forces;
        # f enters M q'' + ... + f = 0, so f is minus those forces
        d = q[0] - q[1]
        forces = np.array([-1e12 * d**3 - 5e11 * q[0] ** 3, 1e12 * d**3])
        F = first_order_rhs(m)
        acc = np.asarray(F(np.concatenate([q, v]), 7.0)).ravel()[2:]
        expected = -cm.damping(7.0) * v - cm.K @ q + forces
        assert acc == pytest.approx(expected, rel=1e-12, abs=1e-12 * np.abs(expected).max())


def test_linear_analyses_see_the_linearisation(tmp_path):
    m = brakectl.load_model(cm.write_model(tmp_path, SPRINGS))
    fam = as_family(m)
    assert fam is m.linear_family()
    assert np.array_equal(fam.K0, cm.K)
    cs = brakectl.critical_speeds(m, (1.0, 50.0))
    # closed form of tests/cubic_model.py
    assert cs[0].speed == pytest.approx(cm.S_C, rel=1e-10)
    # the Jacobian of the CasADi rhs at 0 is the linear family's state matrix
    import casadi as ca

    x = ca.SX.sym("x", 4)
    J = ca.Function("J", [x], [ca.jacobian(first_order_rhs(m)(x, 12.0), x)])
    assert np.allclose(np.asarray(J(np.zeros(4))), fam.state_matrix(12.0), rtol=0, atol=1e-9)


def test_with_value_keeps_the_springs(tmp_path):
    path = cm.write_model(tmp_path, SPRINGS)
    text = path.read_text().replace('C1 = "C1.npy"', 'C1 = { file = "C1.npy", times = "f" }')
    path.write_text(text.replace('[matrices]', '[parameters]\nf = 1.0\n[matrices]'))
    m = brakectl.load_model(path)
    m2 = m.with_value("f", 2.0)
    assert m2.springs == m.springs and m2.value("f") == 2.0
    assert np.allclose(m2.linear_family().C1, 2 * cm.E * np.eye(2))


@pytest.mark.parametrize("table, message", [
    ('cubic = [{ between = ["x3"], k3 = 1.0 }]', "unknown DOF 'x3'"),
    ("cubic = [{ between = [2], k3 = 1.0 }]", "DOF index 2 is outside 0..1"),
    ('cubic = [{ between = ["x1", "x1"], k3 = 1.0 }]', "names DOF 'x1' twice"),
    ('cubic = [{ between = ["x1"], k3 = "big" }]', "k3 must be a finite number"),
    ('cubic = [{ between = ["x1"], k3 = 0.0 }]', "k3 = 0 is no spring"),
    ('cubic = [{ between = ["x1"], k3 = nan }]', "k3 must be a finite number"),
    ('cubic = [{ between = [], k3 = 1.0 }]', "between must list one DOF"),
    ('cubic = [{ between = ["x1", "x2", "x1"], k3 = 1.0 }]', "between must list one DOF"),
    ('cubic = [{ between = ["x1"], k3 = 1.0, k5 = 2.0 }]', "unknown key 'k5'"),
    ('cubic = [{ k3 = 1.0 }]', "cubic spring 1: missing between;"),
    # review of issue 21, #6: a missing k3 said "k3 must be a finite number, got None"
    ('cubic = [{ between = ["x1"] }]', "cubic spring 1: missing k3;"),
    ("cubic = []", "cubic must be a non-empty list"),
    ("quadratic = 1", "unknown key 'quadratic'"),
    ('cubic = [{ between = [1.5], k3 = 1.0 }]', "a DOF is a name or a 0-based index"),
    ("cubic = [3]", "must be { between"),
], ids=lambda x: x if len(x) < 30 else None)
def test_bad_entries_are_one_line_errors(tmp_path, table, message):
    path = cm.write_model(tmp_path, SPRINGS)
    text = path.read_text()
    path.write_text(text[: text.index("[nonlinear]")] + "[nonlinear]\n" + table + "\n")
    with pytest.raises(ValueError) as err:
        brakectl.load_model(path)
    assert message in str(err.value)
    assert str(path) in str(err.value) and "\n" not in str(err.value)


def test_cli_bad_nonlinear_entry_exits_2(tmp_path, capsys):
    from brakectl.cli import main

    path = cm.write_model(tmp_path, [(0, None, 1.0)])
    path.write_text(path.read_text().replace('["x1"]', '["x9"]'))
    assert main(["limit-cycles", "--model", str(path), "--range", "1:50"]) == 2
    err = capsys.readouterr().err
    assert "unknown DOF 'x9'" in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("argv", [
    ["critical-speed", "--range", "1:50", "--json"],
    ["boundary", "--vary", "friction=0.5:1.5:3", "--range", "1:50", "--json"],
    ["poles", "--speed", "12", "--json"],
], ids=["critical-speed", "boundary", "poles"])
def test_linear_commands_see_the_matrices_of_a_nonlinear_file(tmp_path, capsys, argv):
    from brakectl.cli import main

    # the same file with and without [nonlinear]: the linear commands answer alike
    path = cm.write_model(tmp_path, SPRINGS)
    text = path.read_text().replace('C1 = "C1.npy"', 'C1 = { file = "C1.npy", times = "friction" }')
    path.write_text(text.replace("[matrices]", "[parameters]\nfriction = 1.0\n[matrices]"))
    linear = tmp_path / "linear.toml"
    linear.write_text(path.read_text().split("[nonlinear]")[0])
    outs = []
    for p in (path, linear):
        assert main([*argv, "--model", str(p)]) == 0
        outs.append(capsys.readouterr().out)
    assert outs[0] == outs[1]


def test_cli_simulate_integrates_the_nonlinear_model(tmp_path, capsys):
    # simulate --model of a [nonlinear] file is the nonlinear response (brakectl.simulate),
    # not the linearisation's; the linear file's response differs once the cubic acts
    from brakectl.cli import main

    path = cm.write_model(tmp_path, [(0, None, 1e12)])
    out = tmp_path / "r.csv"
    assert main(["simulate", "--model", str(path), "--speed", "12", "--duration", "0.05",
                 "--x0", "x1=1e-4", "--sample-rate", "2000", "--out", str(out)]) == 0
    rows = np.loadtxt(out, delimiter=",", skiprows=1)
    assert out.read_text().splitlines()[0] == "time_s,x1,x2,x1_dot,x2_dot"
    res = brakectl.simulate(brakectl.load_model(path), 12.0, 0.05, x0=[1e-4, 0.0],
                            sample_rate=2000)
    assert np.array_equal(rows[:, 1:].T, res.states)
    # the same start, integrated here with the cubic spring written out: scipy agrees
    from scipy.integrate import solve_ivp

    sol = solve_ivp(cm.rhs(12.0, [(0, None, 1e12)]), (0, 0.05), [1e-4, 0, 0, 0],
                    method="DOP853", rtol=1e-12, atol=1e-16, t_eval=res.time)
    assert np.abs(sol.y[0] - res.states[0]).max() < 5e-8 * 1e-4  # measured 1.6e-8
    assert main(["simulate", "--model", str(path), "--speed", "12", "--duration", "0.05",
                 "--x0", "x3=1e-4", "--out", str(out)]) == 2
    assert "unknown state" in capsys.readouterr().err
