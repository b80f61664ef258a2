"""Continuous polydispersity: the discretised size distribution, its units, and the engine."""

import math
from statistics import NormalDist

import numpy as np
import pytest

import granulargas as gg
from granulargas.api.engine import Engine
from granulargas.api.params import SimulationParams, size_distribution_species
from granulargas.errors import ParameterError


@pytest.mark.parametrize("bins", [4, 16])
def test_uniform_bins_have_the_exact_mean_and_variance(bins):
    # bin means of a uniform law on (1 - sqrt(3) s, 1 + sqrt(3) s): an evenly spaced grid
    # whose variance is s^2 (1 - 1/B^2) (discrete uniform), exactly
    s = 0.2
    sp = size_distribution_species("uniform", s, bins, mass_exponent=2.0)
    r = np.array([x.radius for x in sp])
    assert r.mean() == pytest.approx(1.0, abs=1e-14)
    assert r.var() == pytest.approx(s * s * (1.0 - 1.0 / bins**2), rel=1e-12)
    np.testing.assert_allclose([x.mass for x in sp], r**2, rtol=1e-15)
    assert sum(x.fraction for x in sp) == pytest.approx(1.0, abs=1e-14)


@pytest.mark.parametrize("s", [0.1, 0.4])
def test_lognormal_bins_against_a_quadrature(s):
    # independent: the radius at each of 2e5 equally spaced quantiles, averaged within bins
    bins, k = 16, 200_000
    sigma = math.sqrt(math.log1p(s * s))
    u = (np.arange(k) + 0.5) / k
    z = np.array([NormalDist().inv_cdf(x) for x in u])
    radius = np.exp(-0.5 * sigma * sigma + sigma * z)
    expected = radius.reshape(bins, -1).mean(axis=1)
    sp = size_distribution_species("lognormal", s, bins)
    r = np.array([x.radius for x in sp])
    # the midpoint rule's error near the tails is O(1/k) relative
    np.testing.assert_allclose(r, expected, rtol=2e-4)
    assert r.mean() == pytest.approx(1.0, rel=1e-12)
    # the bins drop the spread within bins: std slightly below s (by ~1.5 % for B = 16)
    assert 0.95 * s < r.std() < s


@pytest.mark.parametrize("geometry", ["periodic", "circle"])
def test_area_fraction_exact_and_counts(geometry):
    p = SimulationParams(
        n=500,
        phi=0.35,
        geometry=geometry,
        polydispersity="lognormal",
        size_spread=0.3,
        size_bins=10,
        mass_exponent=3.0,
    )
    counts = np.array(p.species_counts)
    assert counts.sum() == 500 and (counts == 50).all()
    radii = np.asarray(p.species_radii)
    area = float(np.sum(counts * np.pi * radii**2))
    assert area / p.box_area == pytest.approx(0.35, rel=1e-12)
    if geometry == "periodic":  # the mean radius is the length unit
        assert np.mean(radii) == pytest.approx(1.0, rel=1e-12)
    np.testing.assert_allclose(p.species_masses, (radii / radii.mean()) ** 3, rtol=1e-12)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        (dict(polydispersity="uniform", species=((1.0, 1.0, 1.0),)), "exclude each other"),
        (dict(polydispersity="uniform", size_spread=0.6), "1/sqrt"),
        (dict(polydispersity="lognormal", size_bins=50, n=40), "size_bins must be <="),
        (dict(size_spread=0.3), "size_spread"),
        (dict(size_bins=8), "size_bins"),
        (dict(polydispersity="lognormal", size_spread=0.0), "size_spread"),
        (dict(polydispersity="gamma"), "polydispersity"),
        (dict(polydispersity="uniform", geometry="box"), "box"),
    ],
)
def test_bad_distributions_are_refused(kw, match):
    kw = {"n": 200, "phi": 0.2, **kw}
    with pytest.raises(ParameterError, match=match):
        SimulationParams(**kw)


@pytest.mark.parametrize("geometry", ["periodic", "circle"])
def test_engine_runs_without_overlap(geometry):
    p = SimulationParams(
        n=300,
        phi=0.4,
        geometry=geometry,
        polydispersity="lognormal",
        size_spread=0.3,
        eta=0.9,
        collisions_per_disk=20,
    )
    r = gg.simulate(p, seed=3)
    s = r.summary()
    assert len(s["species"]) == 16 and [row["n"] for row in s["species"]] == list(p.species_counts)
    pos = np.asarray(r.state["positions"])
    rad = np.asarray(r.state["radii"])
    d = pos[:, None, :] - pos[None, :, :]
    if geometry == "periodic":
        d -= p.length * np.round(d / p.length)
    dist = np.sqrt((d**2).sum(axis=2))
    contact = rad[:, None] + rad[None, :]
    np.fill_diagonal(dist, np.inf)
    assert (dist >= contact * (1.0 - 1e-9)).all()
    if geometry == "circle":
        assert (np.sqrt((pos**2).sum(axis=1)) + rad <= p.box_radius * (1.0 + 1e-12)).all()


def test_elastic_polydisperse_gas_relaxes_to_equipartition():
    # started far from equipartition (every disk with velocity variance 1 per component, so
    # T_s = m_s: the light half at about 0.45 of the heavy half's temperature), an elastic
    # gas must reach T_light / T_heavy = 1. Tolerance: 4 standard errors of the mean over the
    # replicas (measured SE ~ 0.01 with these sizes), plus nothing else: 1 is exact.
    p = SimulationParams(
        n=400, phi=0.3, polydispersity="lognormal", size_spread=0.25, size_bins=8, eta=1.0
    )
    ratios = []
    for seed in range(4):
        rng = np.random.default_rng(seed)
        v = rng.standard_normal((p.n, 2))
        e = Engine.create(p, rng, velocities=v)
        sp = e.species_index()
        m = e.masses()
        light = sp < 4
        samples = []
        for per in range(60, 101, 5):
            e.run_until(collision_target=per * p.n // 2)
            u = e.vel - (m[:, None] * e.vel).sum(axis=0) / m.sum()
            ke = 0.5 * m * (u * u).sum(axis=1)
            samples.append(ke[light].mean() / ke[~light].mean())
        ratios.append(float(np.mean(samples)))
    v0 = np.random.default_rng(0).standard_normal((p.n, 2))
    m0 = Engine.create(p, np.random.default_rng(0), velocities=v0)
    sp0, mm = m0.species_index(), m0.masses()
    k0 = 0.5 * mm * (v0 * v0).sum(axis=1)
    assert k0[sp0 < 4].mean() / k0[sp0 >= 4].mean() < 0.6  # the start is far from 1
    se = np.std(ratios, ddof=1) / math.sqrt(len(ratios))
    assert abs(np.mean(ratios) - 1.0) < 4.0 * se + 1e-12, (ratios, se)


def test_cli_run_with_a_distribution_and_a_matrix_writes_and_reloads(tmp_path):
    import json

    from click.testing import CliRunner

    from granulargas.cli.main import cli

    out = tmp_path / "poly.h5"
    res = CliRunner().invoke(
        cli,
        [
            "run", "--n", "60", "--phi", "0.2", "--polydispersity", "uniform",
            "--size-spread", "0.2", "--size-bins", "2", "--eta-species", "0.9,0.8;0.8,0.7",
            "--collisions", "2000", "--seed", "2", "--json", "-o", str(out),
        ],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    s = json.loads(res.output.strip().splitlines()[-1])
    assert [row["n"] for row in s["species"]] == [30, 30]
    r = math.sqrt(3.0) * 0.2 / 2.0
    assert [row["radius"] for row in s["species"]] == pytest.approx([1.0 - r, 1.0 + r])
    loaded = gg.load(out)
    assert loaded.summary()["species"] == s["species"]
    assert loaded.params["eta_species"] == [[0.9, 0.8], [0.8, 0.7]]
