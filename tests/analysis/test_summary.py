"""summarize: Result.summary() plus exponents, NaN (never an exception) when data are too few."""

import json
import math

import numpy as np

from granulargas._core import sampling as s
from granulargas.analysis import EXPONENT_KEYS, summarize
from granulargas.api.histogram import VelocityHistogram
from granulargas.api.result import Result


def histogram_of(vel, vmax=8.0, nbins=160):
    h = VelocityHistogram.empty(vmax, nbins)
    k = np.floor((vel.ravel() - h.lo) / h.width).astype(np.int64)
    inside = (k >= 0) & (k < nbins)
    h.counts += np.bincount(k[inside], minlength=nbins)
    vx, vy = vel[:, 0], vel[:, 1]
    m = h.moments
    m[s.M_COUNT] = vel.shape[0]
    m[s.M_VX2], m[s.M_VY2] = (vx**2).sum(), (vy**2).sum()
    m[s.M_VX4], m[s.M_VY4] = (vx**4).sum(), (vy**4).sum()
    m[s.M_V2] = (vx**2 + vy**2).sum()
    m[s.M_V4] = ((vx**2 + vy**2) ** 2).sum()
    m[s.M_OUTSIDE] = np.count_nonzero(~inside)
    h.frames = 1
    return h


def test_summary_of_gaussian_run():
    vel = np.random.default_rng(41).normal(size=(400_000, 2))
    r = Result("edmd", {"n": 100, "phi": 0.05, "eta": 0.9}, {"q": 0.2}, histogram=histogram_of(vel))
    out = summarize(r)
    assert out["n"] == 100 and out["q"] == 0.2 and "kurtosis" in out
    assert set(EXPONENT_KEYS) <= set(out)
    assert abs(out["alpha1"] - 2) < 3 * out["alpha1_err"]
    assert abs(out["alpha2"] - 2) < 3 * out["alpha2_err"]
    assert 0.5 <= out["alpha1_c_min"] < out["alpha1_c_max"] <= 1.5
    assert out["alpha2_c_min"] >= 2.0 and out["alpha2_c_max"] > 3.0
    json.dumps(out)  # serialisable
    custom = summarize(r, alpha1_range=(0.7, 1.3), alpha2_range=(2.2, 3.0))
    assert custom["alpha1_c_min"] >= 0.7 and custom["alpha2_c_max"] <= 3.0


def test_summary_without_data_is_nan():
    cases = [
        Result("meanfield", {"n": 10}),
        Result("edmd", {"n": 10}, histogram=VelocityHistogram.empty(5.0, 50)),
        Result("edmd", {"n": 10}, histogram=histogram_of(np.ones((3, 2)))),
    ]
    for r in cases:
        out = summarize(r)
        assert out["n"] == 10
        for key in ("alpha1", "alpha1_err", "alpha2", "alpha2_err", "c_crossover"):
            assert math.isnan(out[key])
        assert out["alpha1_c_min"] == 0.5 and out["alpha1_c_max"] == 1.5
        assert out["alpha2_c_min"] == 2.0 and out["alpha2_c_max"] is None


def test_summary_of_plain_histogram():
    h = histogram_of(np.random.default_rng(42).normal(size=(100_000, 2)))
    out = summarize(h)
    assert set(out) == set(EXPONENT_KEYS)
    assert math.isfinite(out["alpha1"])
