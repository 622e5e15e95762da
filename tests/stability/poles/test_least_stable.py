"""The k least stable modes over speed (``pole_map(model, speeds, modes=k)``).

References, all independent of ``brakectl.stability.poles.least_stable``:

- closed-form roots of decoupled 1-DOF oscillators ``lambda^2 + c(s) lambda + k = 0``
  (hidden by a random congruence, which leaves the poles unchanged), two of them with
  damping that depends differently on speed, so that the least stable one changes at a
  known speed;
- the poles of the 2-DOF brakes hidden in a larger family (``hidden_blocks``), computed
  from the blocks alone;
- for ``disk_brake100``: ``scipy.linalg.eig`` of the generalized linearisation pencil
  ``[[0, I], [-K, -C]]`` vs ``[[I, 0], [0, M]]`` (QZ, a different algorithm from the
  state-matrix eigenvalues), at every speed.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
import scipy.linalg
from hidden_blocks import hidden_family
from reference_crossings import state_matrix

import brakectl
from brakectl.cli import main
from brakectl.models.state_family import first_order


def top_modes(poles: np.ndarray, k: int) -> np.ndarray:
    """The ``k`` poles with ``Im >= 0`` of largest real part per row, sorted (sort_complex)."""
    key = np.where(poles.imag >= 0, poles.real, -np.inf)
    top = np.take_along_axis(poles, np.argsort(-key, axis=-1)[..., :k], axis=-1)
    return np.sort_complex(top)


# -- a family with closed-form poles whose least stable mode changes with speed ----------

CROSS = 1 + np.sqrt(21.0)
"""Speed (rad/s) where the two oscillators' growth rates are equal:
``0.1 + 0.5/s = 0.05 + 0.025 s``."""


def _oscillators(n_damped=40):
    """Unit masses. Oscillator A: ``k = 100``, ``c = 0.2 + 1/s`` (Re = -(0.1 + 0.5/s)),
    oscillator B: ``k = 400``, ``c = 0.1 + 0.05 s`` (Re = -(0.05 + 0.025 s)); then
    ``n_damped`` modes with ``Re <= -20``. Returns the diagonal ``C0, C1, G, K0``."""
    rng = np.random.default_rng(7)
    w = np.exp(rng.uniform(np.log(40.0), np.log(400.0), n_damped))
    z = rng.uniform(0.5, 2.0, n_damped)
    C0 = np.r_[0.2, 0.1, 2 * z * w]
    C1 = np.r_[1.0, 0.0, np.zeros(n_damped)]
    G = np.r_[0.0, 0.05, np.zeros(n_damped)]
    K0 = np.r_[100.0, 400.0, w**2]
    return C0, C1, G, K0


def closed_form(speeds) -> np.ndarray:
    """Every pole at every speed: roots of ``lambda^2 + c lambda + k`` per oscillator."""
    C0, C1, G, K0 = _oscillators()
    s = np.asarray(speeds)[:, None]
    c = C0 + C1 / s + s * G
    root = np.sqrt((c**2 - 4 * K0).astype(complex))
    return np.concatenate([(-c + root) / 2, (-c - root) / 2], axis=1)


def hidden_oscillators() -> brakectl.SpeedFamily:
    """The oscillators mixed by one random congruence ``T^T (.) T`` (poles unchanged)."""
    C0, C1, G, K0 = _oscillators()
    n = C0.size
    T = np.eye(n) + 0.3 * np.random.default_rng(3).standard_normal((n, n)) / np.sqrt(n)
    hide = lambda d: T.T @ np.diag(d) @ T  # noqa: E731
    return brakectl.SpeedFamily(M=hide(np.ones(n)), C0=hide(C0), C1=hide(C1), G=hide(G),
                                K0=hide(K0), K2=np.zeros((n, n)))


SPEEDS = np.linspace(1.0, 10.0, 200)
CLOSED_FORM_TOL = 1e-12
"""Largest |difference| to the closed-form roots (1/s); measured 3.5e-13 (SpeedFamily) and
6.4e-13 (its StateFamily); the poles have |lambda| 10 to 800."""


@pytest.fixture(scope="module")
def hidden():
    return hidden_oscillators()


@pytest.mark.parametrize("k", [1, 2, 3, 5])
def test_k_least_stable_match_closed_form(hidden, k):
    pm = brakectl.pole_map(hidden, SPEEDS, modes=k)
    assert pm.poles.shape == (SPEEDS.size, k) and pm.modes == k
    expected = top_modes(closed_form(SPEEDS), k)
    assert np.abs(np.sort_complex(pm.poles) - expected).max() < CLOSED_FORM_TOL
    # the subspace carried most speeds (else this would test only the dense fallback)
    assert pm.residual is not None and pm.residual < 1e-12
    assert pm.dense_speeds.size < SPEEDS.size // 4


def test_least_stable_mode_changes_at_the_known_speed(hidden):
    """k = 1: oscillator B (Im about 20 rad/s) below ``CROSS``, A (about 10) above."""
    pm = brakectl.pole_map(hidden, SPEEDS, modes=1)
    im = pm.poles[:, 0].imag
    assert np.all(np.abs(im[SPEEDS < CROSS - 0.05] - 20) < 0.1)
    assert np.all(np.abs(im[SPEEDS > CROSS + 0.05] - 10) < 0.1)


def test_two_modes_stay_on_their_branches(hidden):
    """k = 2 holds both oscillators at every speed; column j is one of them throughout
    (frequencies about 10 and 20 rad/s), although their growth rates cross."""
    pm = brakectl.pole_map(hidden, SPEEDS, modes=2)
    im = pm.poles.imag
    assert {round(float(np.median(col))) for col in im.T} == {10, 20}
    assert np.all(np.ptp(im, axis=0) < 0.1)
    d = pm.to_dict()
    assert d["modes"] == 2 and all(len(row) == 2 for row in d["poles"])
    assert d["dense_speeds"] == pm.dense_speeds.tolist() and d["residual"] == pm.residual


def test_state_family_gives_the_same_modes(hidden):
    """A first-order family (StateFamily) is handled the same way."""
    pm = brakectl.pole_map(first_order(hidden), SPEEDS[::4], modes=3)
    assert np.abs(np.sort_complex(pm.poles) - top_modes(closed_form(SPEEDS[::4]), 3)).max() \
        < CLOSED_FORM_TOL


# -- disk_brake100 against the QZ eigenvalues of the linearisation pencil ----------------

DISK_SPEEDS = np.linspace(2 * np.pi, 8 * np.pi, 40)
DISK_TOL = 2e-8
"""Largest |difference| to the pencil's poles (1/s). Measured 2.8e-11 (k = 1, 2), 8.1e-9
(k = 5) and 3.5e-10 (k = 20, every speed dense: the difference between QZ and the
state-matrix eigenvalues itself). The largest are real poles next to an exceptional point (a
complex pair splitting into two real poles near 14 and 22 rad/s), whose eigenvalue condition
is huge: there a residual of 8e-13 |A|_F moves a pole by 8e-9."""


@pytest.fixture(scope="module")
def disk():
    fam = brakectl.load_model("disk_brake100").dense()
    n = fam.n
    B = scipy.linalg.block_diag(np.eye(n), fam.M)
    ref = []
    for s in DISK_SPEEDS:
        C = fam.C0 + fam.C1 / s + s * fam.G
        K = fam.K0 + s**2 * fam.K2
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-K, -C]])
        ref.append(scipy.linalg.eig(A, B, right=False))
    return fam, np.array(ref)


@pytest.mark.parametrize("k", [1, 5, 20])
def test_disk_brake100_against_pencil(disk, k):
    fam, ref = disk
    pm = brakectl.pole_map(fam, DISK_SPEEDS, modes=k)
    assert np.abs(np.sort_complex(pm.poles) - top_modes(ref, k)).max() < DISK_TOL


def test_disk_brake100_repr_states_how_it_was_computed(disk):
    fam, _ = disk
    pm = brakectl.pole_map(fam, DISK_SPEEDS, modes=2)
    assert "2 least stable modes" in repr(pm)
    # k = 2: the subspace carries most speeds (k = 20 needs more than half the state space
    # on this model, and every speed is then dense)
    assert pm.residual is not None and f"residual {pm.residual:.1e}" in repr(pm)
    assert pm.dense_speeds.size < DISK_SPEEDS.size // 2


# -- bad input ------------------------------------------------------------------------------


@pytest.mark.parametrize("modes", [0, -3, 2.5, "3", True, 3])
def test_bad_modes_one_line_value_error(paper, modes):
    """The paper's brake has a 4x4 state matrix: at most 2 modes at every speed."""
    with pytest.raises(ValueError) as err:
        brakectl.pole_map(paper, [1.0, 2.0], modes=modes)
    assert "\n" not in str(err.value) and "modes" in str(err.value)


def test_modes_none_is_every_pole(paper):
    pm = brakectl.pole_map(paper, [5.0, 6.0], modes=None)
    assert pm.poles.shape == (2, 4) and pm.modes is None


# -- CLI ------------------------------------------------------------------------------------


def test_cli_modes_json(capsys, disk):
    fam, _ = disk
    rc = main(["poles", "--model", "disk_brake100", "--speed", "10", "--modes", "3", "--json"])
    out, err = capsys.readouterr()
    assert rc == 0 and out.count("\n") == 1
    obj = json.loads(out)
    assert set(obj) == {"speed", "poles"} and len(obj["poles"]) == 3
    got = np.array([p["re"] + 1j * p["im"] for p in obj["poles"]])
    n = fam.n
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-fam.K0, -(fam.C0 + fam.C1 / 10 + 10 * fam.G)]])
    ref = scipy.linalg.eig(A, scipy.linalg.block_diag(np.eye(n), fam.M), right=False)
    assert np.abs(np.sort_complex(got) - top_modes(ref, 3)).max() < DISK_TOL


def test_cli_bad_modes(capsys):
    rc = main(["poles", "--preset", "paper", "--speed", "10", "--modes", "0"])
    out, err = capsys.readouterr()
    assert rc == 2 and out == "" and err.count("\n") == 1 and "modes" in err


@pytest.mark.parametrize("sparse", [False, True])
def test_hidden_brakes_against_their_blocks(sparse):
    """Three paper brakes and 60 damped modes hidden by a congruence (tests/hidden_blocks;
    dense, or a sparse congruence of a sparse family): the least stable modes are poles of
    the 2-DOF blocks, numpy eigenvalues of the blocks' state matrices typed from the spec
    (tests/reference_crossings, no brakectl). Measured 3.5e-11..5.4e-11 1/s (k = 1 and 6)
    on |lambda| up to 1.1e4."""
    p = brakectl.preset("paper")
    blocks = [p, p.with_value("k", p.brake.k * 1.3), p.with_value("mu", 0.5)]
    fam = hidden_family(blocks, 60, seed=1, sparse=sparse)
    speeds = np.linspace(1.0, 30.0, 100)
    exact = np.array([np.concatenate([np.linalg.eigvals(
        state_matrix(dataclasses.asdict(b.brake), b.model, s)) for b in blocks])
        for s in speeds])
    for k in (1, 6):
        pm = brakectl.pole_map(fam, speeds, modes=k)
        assert np.abs(np.sort_complex(pm.poles) - top_modes(exact, k)).max() < 1e-10
        assert pm.residual is not None and pm.dense_speeds.size < 10
