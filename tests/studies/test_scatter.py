"""Scatter files: one-line errors before any work, the distributions, seeded samples."""

import math

import numpy as np
import pytest
from scipy import stats

from brakectl import cli
from brakectl.studies.scatter import load_scatter, scatter_from_dict

GOOD = """
[sampling]
method = "sobol"
n = 64
seed = 3
[scatter.brake]
mu    = { dist = "uniform", low = 0.25, high = 0.45 }
k     = { dist = "normal", mean = 6e6, std = 6e5, low = 0.0 }
alpha = { dist = "uniform", low = "25 deg", high = "35 deg" }
d     = { dist = "lognormal", median = 5.0, sigma = 0.3 }
"""


def _scatter(brake: dict, method="random", n=32, seed=7):
    return scatter_from_dict({"sampling": {"method": method, "n": n, "seed": seed},
                              "scatter": {"brake": brake}})


def test_reads_the_issue_example(write_toml):
    s = load_scatter(write_toml(GOOD))
    assert (s.method, s.n, s.seed, s.names) == ("sobol", 64, 3, ("mu", "k", "alpha", "d"))
    alpha = s.factors[2].arg
    # angle strings converted by hand: 25 deg = 25 pi / 180 rad
    assert alpha["low"] == 25 * math.pi / 180 and alpha["high"] == 35 * math.pi / 180
    assert "dist = \"normal\"" in s.text  # the file's text travels with it (study attrs)


@pytest.mark.parametrize("text, match", [
    ('[sampling]\nn = 4\n[scatter.brake]\nfoo = { dist = "uniform", low = 0, high = 1 }',
     r"unknown field 'foo' in \[scatter.brake\]"),
    ('[sampling]\nn = 4\n[scatter.brake]\nmu = { dist = "weibull", low = 0, high = 1 }',
     r"unknown distribution 'weibull'"),
    ('[sampling]\nn = 4\n[scatter.brake]\nk = { dist = "normal", mean = 6e6, std = 6e5 }',
     r"normal distribution reaches k < 0 N/m.*truncation bound low"),
    ('[sampling]\nn = 4\n[scatter.brake]\nmu = { dist = "uniform", low = -0.1, high = 0.4 }',
     r"reaches mu = -0.1.*friction coefficient must be >= 0"),
    ('[sampling]\nn = 4\n[scatter.brake]\nmu = { dist = "lognormal", median = 0.3, sigma = 1 }',
     r"reaches mu > 2.*give the truncation bound high"),
    ('[sampling]\nn = 4\n[scatter.brake]\nr = { dist = "uniform", low = 0, high = 0.2 }',
     r"reaches r = 0 m, but radius of the contact points must be > 0 m"),
    ('[sampling]\nn = 4\n[scatter.brake]\nalpha = { dist = "uniform", low = "25 dog", high = 1 }',
     r"alpha.low = '25 dog' is not an angle"),
    ('[sampling]\nn = 4\n[scatter.brake]\nmu = { dist = "uniform", low = "a", high = 1 }',
     r"mu.low must be a number, got 'a'"),
    ('[sampling]\nn = 4\n[scatter.brake]\nmu = { dist = "uniform", low = 0.4, high = 0.3 }',
     r"low = 0.4 must be below high = 0.3"),
    ('[sampling]\nn = 4\n[scatter.brake]\nk = { dist = "normal", mean = 6e6, std = -1, low = 0 }',
     r"std = -1 must be > 0"),
    ('[sampling]\nn = 4\n[scatter.brake]\nmu = { dist = "uniform", low = 0.2 }',
     r"a uniform distribution needs high"),
    ('[sampling]\nn = 4\n[scatter.brake]\nmu = { dist = "uniform", low = 0.2, hi = 0.3 }',
     r"unknown key 'hi' for a uniform distribution"),
    ('[sampling]\nmethod = "halton"\nn = 4\n[scatter.brake]\nmu = { dist = "uniform", '
     'low = 0.2, high = 0.3 }', r"method = 'halton' is unknown"),
    ('[sampling]\nn = 0\n[scatter.brake]\nmu = { dist = "uniform", low = 0.2, high = 0.3 }',
     r"n must be a whole number >= 1"),
    ('[scatter.brake]\nmu = { dist = "uniform", low = 0.2, high = 0.3 }',
     r"missing table \[sampling\]"),
    ('[sampling]\nn = 4\n[scatter.pad]\nmu = { dist = "uniform", low = 0.2, high = 0.3 }',
     r"unknown table \[scatter.pad\]"),
    ('[sampling]\nn = 4\n[scatter.gear]\nmu = { dist = "uniform", low = 0.2, high = 0.3 }',
     r"unknown field 'mu' in \[scatter.gear\]"),
    ("[sampling\nn = 4", r"is not valid TOML"),
], ids=["field", "dist", "normal-k", "uniform-mu", "lognormal-mu", "open-bound", "angle",
        "bound", "order", "std", "missing", "extra", "method", "n", "sampling", "table",
        "wrong-table", "toml"])
def test_bad_file_one_line_error_before_work(write_toml, tmp_path, capsys, text, match):
    path = write_toml(text)
    with pytest.raises(ValueError, match=match):
        load_scatter(path)
    out = tmp_path / "s.nc"
    assert cli.main(["study", "--scatter", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("brakectl: error:")
    assert not out.exists() and not (tmp_path / "s.nc.parts").exists()  # no work started


def test_missing_file():
    with pytest.raises(ValueError, match="scatter file 'nope.toml' does not exist"):
        load_scatter("nope.toml")


@pytest.mark.parametrize("method", ["random", "lhs", "sobol"])
def test_sample_does_not_depend_on_batching(method):
    """Sample i is the same number whether drawn alone, in any batch, or all at once."""
    s = _scatter({"mu": {"dist": "uniform", "low": 0.2, "high": 0.4},
                  "d": {"dist": "lognormal", "median": 5.0, "sigma": 0.3}}, method, n=100)
    whole = s.unit(0, 100)
    pieces = np.concatenate([s.unit(a, min(a + 7, 100)) for a in range(0, 100, 7)])
    assert np.array_equal(whole, pieces)
    assert whole.shape == (100, 2) and ((whole > 0) & (whole < 1)).all()
    other = _scatter({"mu": {"dist": "uniform", "low": 0.2, "high": 0.4},
                      "d": {"dist": "lognormal", "median": 5.0, "sigma": 0.3}}, method, n=100,
                     seed=8)
    assert not np.array_equal(whole, other.unit(0, 100))  # the seed matters


def test_lhs_and_sobol_are_stratified():
    """Every one of n equal strata of each coordinate holds exactly one LHS point; each of
    the 2^m elementary intervals of a scrambled Sobol' coordinate holds one point (the
    defining properties, Owen 1998 / Sobol' 1967)."""
    for method in ("lhs", "sobol"):
        u = _scatter({"mu": {"dist": "uniform", "low": 0.2, "high": 0.4},
                      "k": {"dist": "uniform", "low": 1e6, "high": 2e6}}, method, n=64).unit(0, 64)
        for j in range(2):
            assert sorted(np.floor(u[:, j] * 64).astype(int)) == list(range(64)), method


class _Truncated:
    """A distribution cut at ``high``: ``F(x) / F(high)``, inverted through scipy's ppf."""

    def __init__(self, dist, high):
        self.dist, self.top = dist, dist.cdf(high)

    def ppf(self, u):
        return self.dist.ppf(u * self.top)


def test_distributions_against_scipy_stats():
    """Each ppf against scipy.stats' own distribution objects (an independent code path)."""
    u = np.linspace(0.01, 0.99, 41)
    cases = [
        ({"dist": "uniform", "low": 0.2, "high": 0.4}, stats.uniform(0.2, 0.2), "mu"),
        ({"dist": "loguniform", "low": 1e5, "high": 1e8}, stats.loguniform(1e5, 1e8), "k"),
        ({"dist": "triangular", "low": 1.0, "mode": 4.0, "high": 10.0},
         stats.triang(3 / 9, loc=1.0, scale=9.0), "d"),
        ({"dist": "normal", "mean": 6e6, "std": 6e5, "low": 0.0},
         stats.truncnorm(-10, np.inf, loc=6e6, scale=6e5), "k"),
        ({"dist": "normal", "mean": 0.3, "std": 0.1, "low": 0.2, "high": 0.35},
         stats.truncnorm(-1, 0.5, loc=0.3, scale=0.1), "mu"),
        ({"dist": "lognormal", "median": 5.0, "sigma": 0.3}, stats.lognorm(0.3, scale=5.0), "d"),
        ({"dist": "lognormal", "median": 0.3, "sigma": 0.5, "high": 0.6},
         _Truncated(stats.lognorm(0.5, scale=0.3), 0.6), "mu"),
    ]
    for spec, ref, name in cases:
        got = _scatter({name: spec}).factors[0].ppf(u)
        # achieved: every case within 1e-14 relative, not all within 1e-15
        np.testing.assert_allclose(got, ref.ppf(u), rtol=1e-14, err_msg=str(spec))


def test_truncated_normal_stays_physical():
    s = _scatter({"k": {"dist": "normal", "mean": 1e5, "std": 2e5, "low": 0.0}}, n=2000)
    k = s.values(0, 2000)["k"]
    assert k.min() >= 0.0 and k.max() > 3e5


def test_n_override():
    s = _scatter({"mu": {"dist": "uniform", "low": 0.2, "high": 0.4}}, n=8).with_n(5)
    assert s.n == 5 and s.values(0, 5)["mu"].shape == (5,)
    with pytest.raises(ValueError, match="outside 0..5"):
        s.values(0, 6)
