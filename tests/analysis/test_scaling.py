"""Power-law fits (coverage of their errors) and the collapse measure."""

import numpy as np
import pytest

from granulargas.analysis import VelocityDistribution, collapse_measure, fit_power_law

X = np.logspace(1, 3, 12)  # N phi from 10 to 1000
K, A, NOISE = -0.5, 3.0, 0.05


def test_power_law_exact():
    f = fit_power_law(X, A * X**K)
    assert f.exponent == pytest.approx(K, abs=1e-12)
    assert f.prefactor == pytest.approx(A, rel=1e-12)
    assert f.exponent_err < 1e-10
    np.testing.assert_allclose(f(X), A * X**K, rtol=1e-12)


@pytest.mark.parametrize("with_errors", [True, False])
def test_power_law_error_coverage(with_errors):
    rng = np.random.default_rng(31)
    reps = 400
    z = np.empty(reps)
    za = np.empty(reps)
    chi2 = np.empty(reps)
    for i in range(reps):
        y = A * X**K * np.exp(NOISE * rng.normal(size=X.size))
        f = fit_power_law(X, y, NOISE * y if with_errors else None)
        z[i] = (f.exponent - K) / f.exponent_err
        za[i] = (f.log_prefactor - np.log(A)) / np.sqrt(f.cov[0, 0])
        chi2[i] = f.chi2
    # Normal (with errors) or Student t with 10 dof (scatter estimated): P(|z|<1) = 0.683 or
    # 0.659, P(|z|<3) = 0.997 or 0.987; the bands are 3 binomial sd for 400 trials.
    inside1 = np.mean(np.abs(z) < 1)
    assert 0.59 < inside1 < 0.76
    assert np.mean(np.abs(z) < 3) > 0.96
    assert np.mean(np.abs(za) < 3) > 0.96
    assert abs(np.mean(z)) < 3 / np.sqrt(reps) * 1.2
    if with_errors:
        assert np.mean(chi2) == pytest.approx(10, abs=3 * np.sqrt(20 / reps))


def test_power_law_validation_and_too_few_points():
    with pytest.raises(ValueError, match="positive"):
        fit_power_law([1, 2, 3], [1, -2, 3])
    with pytest.raises(ValueError, match="same length"):
        fit_power_law([1, 2, 3], [1, 2])
    assert not fit_power_law([1.0, 2.0], [1.0, 2.0]).ok  # no scatter estimate from 2 points
    assert fit_power_law([1.0, 2.0], [1.0, 2.0], [0.1, 0.1]).ok
    f = fit_power_law([1.0, 2.0, np.nan, 4.0], [1.0, 0.7, 5.0, 0.5])
    assert f.npoints == 3


def _dist(v):
    return VelocityDistribution().compute(v)


def test_collapse_same_distribution_different_temperature():
    rng = np.random.default_rng(32)
    # same shape, different sigma: bins in c differ, so this also exercises interpolation
    a = _dist(rng.normal(size=200_000))
    b = _dist(3.7 * rng.normal(size=300_000))
    for quantity in ("log_p_tilde", "loglog"):
        m = collapse_measure([a, b], quantity=quantity)
        assert m.npoints > 20
        assert m.max_significance < 4.0
        assert m.chi2 / m.npoints < 2.0
        assert m.max_difference < 0.1


def test_collapse_different_distributions():
    rng = np.random.default_rng(33)
    g = _dist(rng.normal(size=200_000))
    lap = _dist(rng.laplace(size=200_000))
    m = collapse_measure([g, lap, g])
    assert m.max_significance > 10
    assert 0.5 <= m.c_at_max <= 3.0
    assert m.max_difference > 0.3


def test_collapse_sparse_is_nan_and_validation():
    rng = np.random.default_rng(34)
    m = collapse_measure([rng.normal(size=20), rng.normal(size=20)])
    assert np.isnan(m.max_significance) and m.npoints == 0
    with pytest.raises(ValueError, match="two"):
        collapse_measure([rng.normal(size=100)])
    with pytest.raises(ValueError, match="quantity"):
        collapse_measure([rng.normal(size=100)] * 2, quantity="p")
