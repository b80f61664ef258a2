"""VelocityDistribution: normalisation, P(0), folding, accumulation, input types, NaN handling."""

import math

import numpy as np
import pytest

from granulargas._core import sampling as s
from granulargas.analysis import VelocityDistribution
from granulargas.api.histogram import VelocityHistogram
from granulargas.api.result import Result


def histogram_of(vel, vmax=8.0, nbins=160):
    """VelocityHistogram of an (N, 2) array built with NumPy, with the engine's binning rule."""
    h = VelocityHistogram.empty(vmax, nbins)
    k = np.floor((vel.ravel() - h.lo) / h.width).astype(np.int64)
    inside = (k >= 0) & (k < nbins)
    h.counts += np.bincount(k[inside], minlength=nbins)
    vx, vy = vel[:, 0], vel[:, 1]
    m = h.moments
    m[s.M_COUNT] = vel.shape[0]
    m[s.M_VX], m[s.M_VY] = vx.sum(), vy.sum()
    m[s.M_VX2], m[s.M_VY2] = (vx**2).sum(), (vy**2).sum()
    m[s.M_VX4], m[s.M_VY4] = (vx**4).sum(), (vy**4).sum()
    m[s.M_V2] = (vx**2 + vy**2).sum()
    m[s.M_V4] = ((vx**2 + vy**2) ** 2).sum()
    m[s.M_OUTSIDE] = np.count_nonzero(~inside)
    h.frames = 1
    return h


@pytest.fixture(scope="module")
def gauss():
    return np.random.default_rng(11).normal(size=1_000_000)


def test_density_normalised_and_gaussian(gauss):
    d = VelocityDistribution().compute(gauss)
    assert d.samples == gauss.size and d.outside == 0
    assert d.sigma_x == pytest.approx(np.sqrt(np.mean(gauss**2)), rel=1e-12)
    assert np.sum(d.density) * d.dc == pytest.approx(1.0, rel=1e-12)
    # Bins (dc = 0.1) against the unit Gaussian, Poisson errors; bin-averaging is < 1e-3
    # relative here, far below the errors of bins with enough counts.
    g = np.exp(-0.5 * d.c**2) / np.sqrt(2 * np.pi)
    ok = d.counts >= 100
    z = (d.density[ok] - g[ok]) / d.density_err[ok]
    assert np.max(np.abs(z)) < 4.5
    assert np.mean(z**2) == pytest.approx(1.0, abs=0.4)
    assert d.kurtosis == pytest.approx(3.0, abs=5 * math.sqrt(96 / gauss.size))


def test_p_tilde_is_one_at_origin(gauss):
    d = VelocityDistribution().compute(gauss)
    # In c = v / sigma_measured units, P(0) = sigma_measured / sqrt(2 pi).
    assert abs(d.p0 - d.sigma_x / np.sqrt(2 * np.pi)) < 3 * d.p0_err
    assert d.p0_err / d.p0 < 3e-3  # several central bins, not one (one bin: 0.25 %)
    central = np.argsort(np.abs(d.c))[:2]
    expect = np.exp(-0.5 * d.c[central] ** 2)
    err = np.hypot(d.p_tilde_err[central], d.p0_err / d.p0)
    assert np.all(np.abs(d.p_tilde[central] - expect) < 3 * err)
    assert d.p_tilde_abs[0] == pytest.approx(1.0, abs=0.01)


def test_gaussian_loglog_line(gauss):
    d = VelocityDistribution().compute(gauss)
    ok = np.isfinite(d.loglog) & (d.c_abs > 0.5)
    z = (d.loglog[ok] - (np.log(2) - 2 * d.log_c[ok])) / d.loglog_err[ok]
    assert np.max(np.abs(z)) < 4.5
    assert d.loglog.shape == d.log_c.shape == d.c_abs.shape == d.loglog_err.shape
    assert d.loglog_cov.shape == (d.c_abs.size, d.c_abs.size)


def test_folding_pools_mirror_bins(gauss):
    d = VelocityDistribution().compute(gauss)
    # 200 bins symmetric about 0: 100 folded points, each the sum of bin k and bin 199 - k.
    assert d.c_abs.size == 100
    assert np.all(np.diff(d.c_abs) > 0)
    n = d.counts
    assert np.array_equal(d.counts_abs, (n[100:] + n[99::-1]))


def test_bins_below_min_count_and_p_above_one_are_nan():
    rng = np.random.default_rng(3)
    d = VelocityDistribution(min_count=25).compute(rng.normal(size=50_000))
    n = d.counts_abs
    assert np.all(np.isnan(d.loglog[n < 25]))
    assert np.all(np.isnan(d.log_p_tilde[n < 25]))
    assert np.all(np.isnan(d.loglog[d.p_tilde_abs >= 1]))
    good = (n >= 25) & (d.p_tilde_abs < 1)
    assert np.all(np.isfinite(d.loglog[good])) and np.all(np.isfinite(d.loglog_err[good]))


def test_accumulation_of_samples_matches_one_call():
    rng = np.random.default_rng(5)
    a, b = rng.normal(size=300_000), rng.laplace(size=200_000)
    two = VelocityDistribution(vmax=8.0).compute(a).compute(b)
    one = VelocityDistribution(vmax=8.0).compute(np.concatenate([a, b]))
    assert np.array_equal(two.counts, one.counts)
    assert two.outside == one.outside and two.samples == one.samples
    np.testing.assert_allclose(two.power_sums, one.power_sums, rtol=1e-12)
    np.testing.assert_allclose(two.loglog, one.loglog, rtol=1e-10, equal_nan=True)


def test_accumulation_of_histograms_matches_merge():
    rng = np.random.default_rng(6)
    h1, h2 = histogram_of(rng.normal(size=(40_000, 2))), histogram_of(rng.normal(size=(9_000, 2)))
    two = VelocityDistribution().compute(h1).compute(Result("edmd", {}, histogram=h2))
    one = VelocityDistribution().compute(h1.merge(h2))
    assert np.array_equal(two.counts, one.counts)
    np.testing.assert_allclose(two.power_sums, one.power_sums, rtol=1e-14)
    np.testing.assert_allclose(two.log_p_tilde, one.log_p_tilde, rtol=1e-12, equal_nan=True)
    assert two.frames == 2


def test_histogram_and_raw_frame_agree():
    vel = np.random.default_rng(7).normal(size=(20_000, 2))
    h = histogram_of(vel)
    from_h = VelocityDistribution().compute(h)
    from_v = VelocityDistribution(vmax=8.0, nbins=160).compute(vel)
    assert np.array_equal(from_h.counts, from_v.counts)
    assert from_h.sigma_x == pytest.approx(h.sigma_x, rel=1e-12)
    assert from_v.sigma_x == pytest.approx(h.sigma_x, rel=1e-12)
    c, p, err = h.density()
    np.testing.assert_allclose(from_h.c, c, rtol=1e-12)
    np.testing.assert_allclose(from_h.density, p, rtol=1e-12)
    np.testing.assert_allclose(from_h.density_err, err, rtol=1e-12)


def test_mismatched_edges_raise():
    vel = np.random.default_rng(8).normal(size=(1000, 2))
    d = VelocityDistribution().compute(histogram_of(vel, vmax=8.0))
    with pytest.raises(ValueError, match="edges"):
        d.compute(histogram_of(vel, vmax=6.0))
    with pytest.raises(ValueError, match="histogram"):
        d.compute(Result("edmd", {}))
    with pytest.raises(ValueError, match="finite"):
        d.compute(np.array([0.0, np.nan]))
    with pytest.raises(ValueError, match="min_count"):
        VelocityDistribution(min_count=0)


def test_empty_and_sparse_give_nan():
    empty = VelocityDistribution()
    assert empty.c.size == 0 and np.isnan(empty.sigma_x) and np.isnan(empty.p0)
    d = VelocityDistribution().compute(VelocityHistogram.empty(5.0, 100))
    assert np.isnan(d.p0) and np.all(np.isnan(d.loglog)) and np.all(np.isnan(d.density))
    sparse = VelocityDistribution().compute(np.random.default_rng(9).normal(size=30))
    assert np.all(np.isnan(sparse.loglog))
    assert np.isfinite(sparse.sigma_x)
    # an empty first batch leaves the distribution empty rather than failing
    assert VelocityDistribution().compute(np.zeros(0)).samples == 0


def test_asymmetric_edges_fall_back_to_abs_c():
    rng = np.random.default_rng(10)
    h = VelocityHistogram(np.zeros(101, dtype=np.int64), -5.03, 0.1)
    k = np.floor((rng.normal(size=200_000) - h.lo) / h.width).astype(np.int64)
    h.counts += np.bincount(k[(k >= 0) & (k < 101)], minlength=101)
    h.moments[s.M_COUNT] = 100_000
    h.moments[s.M_VX2] = 100_000.0
    h.moments[s.M_VY2] = 100_000.0
    d = VelocityDistribution().compute(h)
    assert d.c_abs.size == 101  # nothing mirrored: every bin on its own
    assert np.all(np.diff(d.c_abs) >= 0)
    assert np.isfinite(d.p0)


def test_plot_smoke(gauss):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d = VelocityDistribution().compute(gauss[:100_000])
    for kind in ("density", "loglog"):
        ax = d.plot(kind=kind)
        assert len(ax.lines) >= 1
        plt.close(ax.figure)
    with pytest.raises(ValueError, match="kind"):
        d.plot(kind="bogus")
