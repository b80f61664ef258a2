"""Reduced-resolution versions of Figs. 1-5 (Settings.tiny, fixed seed) and what they show."""

import math

import numpy as np
import pytest

from granulargas.figures import fig1, fig2, fig3, fig4, fig5


def _png_ok(path):
    from PIL import Image

    with Image.open(path) as im:
        assert im.size[0] > 100 and im.size[1] > 100


def test_files_written(tiny_run):
    outdir, _ = tiny_run
    for k in range(1, 6):
        for ext in ("png", "pdf"):
            assert (outdir / f"fig{k}.{ext}").stat().st_size > 1000
        _png_ok(outdir / f"fig{k}.png")


def test_fig1_detects_the_cluster(settings, runner, tiny_run):
    data = fig1.compute(settings, runner)
    c = data.checks
    assert runner.computed == []  # everything came from the cache
    assert c["clustered"] and c["cluster_fraction_mean"] > 0.02
    assert c["snapshot_cluster_fraction"] > 0.05
    assert not c["uniform_clustered"] and c["uniform_cluster_fraction_mean"] < 0.01
    assert abs(c["uniform_q"] / settings.q_uniform - 1) < 0.15
    assert len(c["snapshot_fractions"]) == settings.snapshots
    # the snapshot shown is from the second half and is its most clustered frame
    t = data.result.snapshots["time"]
    assert t[data.frame] >= 0.5 * t[-1]


def test_neighbour_counts_minimum_image():
    pos = np.array([[0.1, 0.1], [9.9, 0.1], [5.0, 5.0]])
    assert fig1.neighbour_counts(pos, 0.5).tolist() == [0, 0, 0]
    assert fig1.neighbour_counts(pos, 0.5, box=10.0).tolist() == [1, 1, 0]


def test_fig2_uniform_gaussian_boundary_crossover(settings, runner):
    data = fig2.compute(settings, runner)
    c = data.checks
    u = c["uniform eta=0.8"]
    assert abs(u["q"] / 120.0 - 1) < 0.15  # calibrated dt gives q ~ 120
    assert abs(u["a2"]) < 0.05 and abs(u["kurtosis"] - 3) < 0.15
    assert abs(u["alpha1"] - 2) < 0.2
    b = c["boundary eta=0.4"]
    assert b["alpha2"] < 1.3 and b["alpha2"] + 3 * b["alpha2_err"] < 2.0
    assert b["kurtosis"] > 5
    # the calibration is recorded, with the pilots that led to dt
    cal = c["calibration"]["uniform eta=0.8"]
    assert cal["pilots"] and math.isclose(cal["dt"], u["dt"])
    # more dissipation, fatter tails
    k = [c[f"boundary eta={e:g}"]["kurtosis"] for e in (0.9, 0.6, 0.4)]
    assert k[0] < k[1] < k[2]


def test_fig3_rouyer_menon(settings, runner):
    data = fig3.compute(settings, runner)
    st = data.checks["N=350 phi=0.05 eta=0.9"]
    assert 1.2 < st["alpha2"] < 1.8
    assert all(np.isfinite(v["rm_beta"]) and v["rm_beta"] > 0 for v in data.checks.values())
    assert len(data.curves) == 4


def test_fig4_q_decades_and_collapse(settings, runner):
    data = fig4.compute(settings, runner)
    c = data.checks
    a, b, cc = (c[f"panel {k}"] for k in "ABC")
    assert 0.5 < a["q_mean"] < 2.0
    assert 0.04 < b["q_mean"] < 0.2
    assert 0.008 < cc["q_mean"] < 0.06
    for r in a["runs"] + b["runs"]:
        assert r["q_err"] < 0.05 * r["q"]
    assert a["collapse_max_significance"] < a["collapse_threshold"]
    ins = c["inset"]
    assert -0.8 < ins["exponent"] < -0.4
    assert ins["npoints"] == 9 + len(fig4.INSET_N) * settings.inset_phis


def test_fig5_model_like_simulation(settings, runner):
    data = fig5.compute(settings, runner)
    low = data.checks["q=0.012"]
    s, m = low["simulation"], low["model"]
    # phi is chosen from short pilots; the longer production run clusters more and its q
    # comes out lower (by ~30 % at this resolution): the model then uses the measured q
    assert s["heating"] == "boundary" and abs(s["q"] / 0.012 - 1) < 0.4
    assert m["q_input"] == pytest.approx(s["q"], rel=1e-3)
    # strongly non-Gaussian, like the simulation
    assert m["kurtosis"] > 6 and s["kurtosis"] > 6
    assert m["alpha2"] < 1.2 and s["alpha2"] < 1.2
    high = data.checks["q=120"]
    assert high["simulation"]["heating"] == "uniform"
    assert abs(high["model"]["kurtosis"] - 3) < 0.3


def test_interpolate_phi():
    pts = [(0.01, 0.2), (0.1, 0.02)]
    assert fig5._interpolate_phi(pts, 0.0632) == pytest.approx(0.0316, rel=0.01)
    assert fig5._interpolate_phi(pts, 0.01) > 0.1  # extrapolated beyond the densest point
