"""Apparent exponents on samples from known distributions (tolerances: fitted standard errors)."""

import math

import numpy as np
import pytest

from granulargas.analysis import (
    ApparentExponents,
    VelocityDistribution,
    fit_exponent,
    fit_rouyer_menon,
    local_slope,
)
from granulargas.api.histogram import VelocityHistogram

N = 1_000_000


def stretched(alpha, n, rng, beta=1.0):
    """Samples of P(v) ~ exp(-beta |v|^alpha): |v| = (G / beta)^(1/alpha), G ~ Gamma(1/alpha)."""
    g = rng.gamma(1.0 / alpha, 1.0, size=n)
    return rng.choice([-1.0, 1.0], size=n) * (g / beta) ** (1.0 / alpha)


def within(value, truth, err, k=3.0):
    return abs(value - truth) < k * err


@pytest.fixture(scope="module")
def gauss():
    return VelocityDistribution().compute(np.random.default_rng(21).normal(size=N))


def test_gaussian_exponents_and_intercept(gauss):
    ae = ApparentExponents().compute(gauss)
    assert within(ae.alpha1, 2.0, ae.alpha1_err)
    assert within(ae.alpha2, 2.0, ae.alpha2_err)
    assert ae.alpha1_err < 0.05 and ae.alpha2_err < 0.05  # the test has power
    # a unit Gaussian: -ln(-ln P~) = ln 2 - 2 ln c
    assert within(ae.fit1.intercept, math.log(2), ae.fit1.intercept_err)
    assert within(ae.fit2.intercept, math.log(2), ae.fit2.intercept_err)
    # chi2 consistent with the covariance (fails if errors are off by a factor ~2)
    for f in (ae.fit1, ae.fit2):
        assert f.dof >= 5
        assert f.chi2 < f.dof + 4 * math.sqrt(2 * f.dof)
        assert f.chi2 > max(f.dof - 4 * math.sqrt(2 * f.dof), 0.0)
    # parallel lines: no meaningful crossover, and the error says so
    assert not (ae.c_crossover_err < 0.5)


def test_fit_records_range(gauss):
    f = fit_exponent(gauss, 0.8, 2.4)
    assert f.c_min == 0.8 and f.c_max == 2.4
    assert 0.8 <= f.c_lo < f.c_lo + 0.1 and 2.4 - 0.1 < f.c_hi <= 2.4
    assert f.npoints == f.dof + 2 == 16
    assert within(f.alpha, 2.0, f.alpha_err)
    assert f.beta == pytest.approx(math.exp(-f.intercept))
    np.testing.assert_allclose(f.line([1.0, math.e]), [f.intercept, f.intercept - f.alpha])


@pytest.mark.parametrize("alpha", [1.5, 1.0])
def test_stretched_exponential(alpha):
    v = stretched(alpha, N, np.random.default_rng(22 + int(10 * alpha)))
    # The stretched exponential has a cusp at c = 0, so P(0) is fitted with the same shape.
    d = VelocityDistribution(p0_shape=alpha).compute(v)
    ae = ApparentExponents().compute(d)
    assert within(ae.alpha1, alpha, ae.alpha1_err)
    assert within(ae.alpha2, alpha, ae.alpha2_err)
    # beta in c = v / sigma units is beta_v * sigma^alpha (beta_v = 1), sigma as measured
    expect = -alpha * math.log(d.sigma_x)
    assert within(ae.fit1.intercept, expect, ae.fit1.intercept_err)
    assert within(ae.fit2.intercept, expect, ae.fit2.intercept_err)


def test_quadratic_p0_biases_low_exponent_of_cusped_distribution():
    # Documented limitation: the default smooth P(0) model underestimates the cusp of a pure
    # stretched exponential, which steepens the low-c slope.
    v = stretched(1.5, N, np.random.default_rng(23))
    biased = ApparentExponents().compute(v)
    assert biased.alpha1 - 1.5 > 2 * biased.alpha1_err


def test_mixture_has_crossover():
    rng = np.random.default_rng(24)
    core = rng.random(N) < 0.9
    v = np.where(core, rng.normal(size=N), stretched(1.0, N, rng))
    d = VelocityDistribution().compute(v)
    ae = ApparentExponents().compute(d)
    assert ae.alpha1 - ae.alpha2 > 5 * math.hypot(ae.alpha1_err, ae.alpha2_err)
    assert ae.alpha1 < 2.0 and ae.alpha2 > 1.0
    # the exponential component takes over where 0.9 exp(-v^2/2)/sqrt(2 pi) = 0.05 exp(-v)
    v_equal = 1.0 + math.sqrt(1.0 + 2.0 * math.log(0.9 / (0.05 * math.sqrt(2 * math.pi))))
    c_equal = v_equal / d.sigma_x
    assert ae.alpha1_range[1] < ae.c_crossover < c_equal
    assert ae.c_crossover_err < 0.2
    # the tail is curved: one exponent does not describe it within errors
    assert ae.fit2.chi2_dof > 5


def test_local_slope(gauss):
    ls = local_slope(gauss, window=7)
    assert ls.c.shape == ls.alpha.shape == ls.alpha_err.shape
    far = ls.c > 0.5
    z = (ls.alpha[far] - 2.0) / ls.alpha_err[far]
    assert far.sum() > 20 and np.max(np.abs(z)) < 4.0
    rng = np.random.default_rng(25)
    v = np.where(rng.random(N) < 0.9, rng.normal(size=N), stretched(1.0, N, rng))
    mix = local_slope(v)
    lo = np.argmin(np.abs(mix.c - 1.0))
    hi = np.argmax(mix.c)
    assert mix.alpha[lo] - mix.alpha[hi] > 5 * math.hypot(mix.alpha_err[lo], mix.alpha_err[hi])
    with pytest.raises(ValueError, match="window"):
        local_slope(gauss, window=2)


def test_rouyer_menon_fit():
    alpha = 1.52
    v = stretched(alpha, N, np.random.default_rng(26))
    d = VelocityDistribution(p0_shape=alpha).compute(v)
    rm = fit_rouyer_menon(d)
    assert rm.c_max == 2.5 and rm.alpha == 1.52
    sigma = d.sigma_x
    assert within(rm.beta, sigma**alpha, rm.beta_err)
    c0 = sigma * alpha / (2.0 * math.gamma(1.0 / alpha))  # normalised P(0) in c units
    assert within(rm.C, c0, rm.C_err)
    assert rm.chi2 / rm.dof < 1.0 + 4 * math.sqrt(2.0 / rm.dof)
    x, y = rm.loglog_line()
    assert x.shape == y.shape == (100,) and math.exp(x[-1]) == pytest.approx(2.5)
    c = np.exp(x)
    np.testing.assert_allclose(y, -np.log(rm.beta * c**alpha - math.log(rm.C / d.p0)))
    # C = P(0) within errors, so beyond c = 1 the curve is the straight line -ln beta - alpha ln c
    far = c >= 1.0
    np.testing.assert_allclose(y[far], -math.log(rm.beta) - alpha * x[far], atol=0.02)
    # a Gaussian is not of this form with alpha fixed at 1.52
    g = fit_rouyer_menon(np.random.default_rng(27).normal(size=N))
    assert g.chi2 / g.dof > 10


def test_sparse_and_empty_give_nan():
    for data in (VelocityHistogram.empty(5.0, 100), np.random.default_rng(28).normal(size=40)):
        ae = ApparentExponents().compute(data)
        assert np.isnan(ae.alpha1) and np.isnan(ae.alpha2) and np.isnan(ae.c_crossover)
        assert not fit_exponent(data, 0.5, 1.5).ok
        assert local_slope(data).alpha.size == 0
        assert not fit_rouyer_menon(data).ok
    # a tail with too few counts: alpha1 fine, alpha2 NaN
    ae = ApparentExponents().compute(np.random.default_rng(29).normal(size=1000))
    assert np.isfinite(ae.alpha1) and ae.fit2.npoints < 3
    assert np.isnan(ae.alpha2) and np.isnan(ae.c_crossover)


def test_accumulates_over_calls():
    rng = np.random.default_rng(30)
    a, b = rng.normal(size=200_000), rng.normal(size=200_000)
    acc = ApparentExponents(vmax=10.0).compute(a).compute(b)
    one = ApparentExponents(vmax=10.0).compute(np.concatenate([a, b]))
    assert acc.alpha1 == pytest.approx(one.alpha1, rel=1e-9)
    assert acc.alpha2 == pytest.approx(one.alpha2, rel=1e-9)


def test_custom_ranges_and_validation(gauss):
    ae = ApparentExponents(alpha1_range=(0.6, 1.2), alpha2_range=(2.5, 3.5)).compute(gauss)
    assert 0.6 <= ae.fit1.c_lo and ae.fit1.c_hi <= 1.2
    assert 2.5 <= ae.fit2.c_lo and ae.fit2.c_hi <= 3.5
    with pytest.raises(ValueError, match="alpha1_range"):
        ApparentExponents(alpha1_range=(1.5, 0.5))
    with pytest.raises(ValueError, match="c_min"):
        fit_exponent(gauss, 2.0, 1.0)


def test_plot_smoke(gauss):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ax = ApparentExponents().compute(gauss).plot(rouyer_menon=True)
    assert len(ax.lines) >= 4
    plt.close(ax.figure)
