"""SpeedFamily: named factors, validation of M, as_family, sparse storage.

References are numpy sums typed here from the definition ``X = base + sum_f p_f T_f``.
"""

import numpy as np
import pytest
import scipy.sparse as sp

import brakectl
from brakectl.models.contract import as_family
from brakectl.models.family import SpeedFamily

rng = np.random.default_rng(9)
N = 5


def _random(n=N):
    return rng.standard_normal((n, n))


@pytest.fixture
def parts():
    Q = _random()
    base = {"M": Q @ Q.T + N * np.eye(N), "C0": _random(), "K0": _random(), "G": _random()}
    factors = {"friction": {"C1": _random(), "K0": _random()}, "pad": {"K0": _random()}}
    return base, factors


def test_from_terms_equals_numpy_sums(parts):
    base, factors = parts
    fam = SpeedFamily.from_terms(base, factors, {"friction": 0.7, "pad": -2.0}, name="toy")
    np.testing.assert_array_equal(fam.C1, 0.7 * factors["friction"]["C1"])
    np.testing.assert_allclose(
        fam.K0, base["K0"] + 0.7 * factors["friction"]["K0"] - 2.0 * factors["pad"]["K0"],
        rtol=0, atol=1e-15)  # the same three additions in another order: ~1 ulp
    np.testing.assert_array_equal(fam.K2, np.zeros((N, N)))
    assert fam.value("friction") == 0.7
    assert fam.dofs == tuple(f"q{i}" for i in range(1, N + 1))


def test_with_value_recomputes_from_the_parts(parts):
    base, factors = parts
    fam = SpeedFamily.from_terms(base, factors, {"friction": 1.0, "pad": 1.0})
    # many steps must not drift: the result equals a family built at the final value
    walked = fam
    for v in np.linspace(0.1, 3.0, 50):
        walked = walked.with_value("friction", v)
    direct = SpeedFamily.from_terms(base, factors, {"friction": 3.0, "pad": 1.0})
    for key in ("C0", "C1", "K0"):
        np.testing.assert_array_equal(getattr(walked, key), getattr(direct, key))
    assert walked.value("friction") == 3.0 and fam.value("friction") == 1.0  # fam unchanged
    np.testing.assert_allclose(walked.K0, base["K0"] + 3.0 * factors["friction"]["K0"]
                               + factors["pad"]["K0"], rtol=0, atol=1e-14)


def test_with_value_on_a_family_built_directly(parts):
    base, factors = parts
    T = factors["friction"]["K0"]
    fam = SpeedFamily(M=base["M"], C0=base["C0"], C1=np.zeros((N, N)), G=base["G"],
                      K0=base["K0"] + 2.0 * T, K2=np.zeros((N, N)),
                      parameters={"friction": 2.0}, factors={"friction": {"K0": T}})
    np.testing.assert_allclose(fam.with_value("friction", 0.5).K0, base["K0"] + 0.5 * T,
                               rtol=0, atol=1e-14)  # subtracting 2T first: a few ulp


@pytest.mark.parametrize(("name", "value", "match"), [
    ("mu", 0.3, r"unknown factor 'mu' of model 'toy'; its named factors are: friction, pad"),
    ("friction", float("nan"), "factor 'friction' must be finite"),
    ("friction", float("inf"), "factor 'friction' must be finite"),
    ("friction", "a lot", "factor 'friction' must be a number"),
])
def test_with_value_refuses(parts, name, value, match):
    fam = SpeedFamily.from_terms(*parts, name="toy")
    with pytest.raises(ValueError, match=match):
        fam.with_value(name, value)


def test_value_of_a_family_without_factors():
    fam = brakectl.brake_family(brakectl.preset("paper"))
    assert dict(fam.parameters) == {}
    with pytest.raises(ValueError, match="unknown factor 'mu' of this model; its named "
                                         "factors are: none"):
        fam.value("mu")


@pytest.mark.parametrize(("M", "match"), [
    (np.array([[1.0, 0.5], [0.0, 1.0]]), "M is not symmetric"),
    (np.diag([1.0, -1.0]), r"M is not positive definite \(smallest eigenvalue -1\)"),
    (np.diag([1.0, 0.0]), "M is not positive definite"),
    (np.zeros((2, 2)), "M is zero"),
])
def test_mass_must_be_symmetric_positive_definite(M, match):
    Z = np.zeros((2, 2))
    with pytest.raises(ValueError, match=match) as err:
        SpeedFamily(M=M, C0=Z, C1=Z, G=Z, K0=np.eye(2), K2=Z)
    assert "\n" not in str(err.value)


def test_shapes_and_finiteness_refused():
    Z = np.zeros((2, 2))
    with pytest.raises(ValueError, match=r"K0 must be a square matrix \(2 x 2, the size of "
                       r"M\), got shape 3 x 3"):
        SpeedFamily(M=np.eye(2), C0=Z, C1=Z, G=Z, K0=np.eye(3), K2=Z)
    with pytest.raises(ValueError, match="G has non-finite entries"):
        SpeedFamily(M=np.eye(2), C0=Z, C1=Z, G=np.full((2, 2), np.nan), K0=Z, K2=Z)


def test_sparse_matrices_stay_sparse_and_dense_agrees(parts):
    base, factors = parts
    sparse_base = {k: sp.csr_array(v) for k, v in base.items()}
    fam = SpeedFamily.from_terms(sparse_base, {"friction": {"K0": sp.csr_array(
        factors["friction"]["K0"])}}, {"friction": 0.3})
    assert fam.is_sparse and sp.issparse(fam.K0) and "sparse" in repr(fam)
    dense = fam.dense()
    assert not dense.is_sparse and fam.dense() is dense
    np.testing.assert_allclose(dense.K0, base["K0"] + 0.3 * factors["friction"]["K0"],
                               rtol=0, atol=1e-15)
    # poles of the sparse family are those of the dense one typed from the definition
    s = 3.0
    Minv = np.linalg.inv(base["M"])
    K = base["K0"] + 0.3 * factors["friction"]["K0"]
    C = base["C0"] + s * base["G"]
    A = np.block([[np.zeros((N, N)), np.eye(N)], [-Minv @ K, -Minv @ C]])
    np.testing.assert_allclose(np.sort_complex(fam.poles(s)),
                               np.sort_complex(np.linalg.eigvals(A)), rtol=1e-12)


def test_repr_is_short(parts):
    fam = SpeedFamily.from_terms(parts[0], parts[1], {"friction": 0.5}, name="toy")
    assert repr(fam) == "SpeedFamily('toy', n=5, parameters={'friction': 0.5, 'pad': 1.0})"


def test_as_family():
    params = brakectl.preset("paper")
    fam = as_family(params)
    np.testing.assert_array_equal(fam.K0, brakectl.brake_family(params).K0)
    assert as_family(fam) is fam
    with pytest.raises(ValueError, match="expected a model .*got str"):
        as_family("brake.toml")
