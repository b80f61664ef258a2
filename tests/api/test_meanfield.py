"""Tests of the van Zon & MacKintosh mean-field model (kernel, API, theory, CLI).

Statistical checks compare with exact or first-Sonine predictions using error bars from batch
means (``temperature_stderr``, ``a2_stderr``: 20 consecutive blocks of frames) and fixed seeds,
so that they are deterministic; the tolerances are 4-5 standard errors plus, where a prediction
is only approximate, its known accuracy.
"""

from __future__ import annotations

import json
import math

import numba as nb
import numpy as np
import pytest
from click.testing import CliRunner

from granulargas._core import meanfield as k
from granulargas._core import rng as R
from granulargas._core import sampling as s
from granulargas.api import meanfield as mf
from granulargas.api.histogram import VelocityHistogram
from granulargas.api.meanfield import (
    MeanFieldParams,
    hard_disk_sonine_a2,
    maxwell_a2,
    meanfield,
    steady_temperature,
)
from granulargas.cli.meanfield import meanfield_command

try:  # rootdir on sys.path (tests/ is a package) ...
    from tests.reference import meanfield_reference as ref
except ImportError:  # ... or tests/ itself on sys.path (pytest "prepend" import mode)
    from reference import meanfield_reference as ref


def _fresh(n, seed, scale=1.0):
    rng = np.random.Generator(np.random.PCG64(seed))
    vel = rng.standard_normal((n, 2)) * scale
    vel -= vel.mean(axis=0)
    return R.seed_state(rng), np.ascontiguousarray(vel)


def _buffers(frames, nbins=40, vmax=8.0):
    hist = np.zeros(nbins, dtype=np.int64)
    return hist, -vmax, nbins / (2 * vmax), s.new_moments(), np.zeros((frames, k.N_SERIES))


# -- the compiled kernel against the plain-Python reference ------------------------------------
@pytest.mark.parametrize(
    ("kernel", "q_pair", "collisions"),
    [
        (k.KERNEL_MAXWELL, 0.3, 1500),
        (k.KERNEL_MAXWELL, 4.0, 1500),
        (k.KERNEL_HARD_DISK, 1.0, 1500),
        (k.KERNEL_HARD_DISK, 2e-4, 1500),  # heatings rare: their index from a fresh uniform
        (k.KERNEL_MAXWELL, 3000.0, 30),  # collisions rare: i from a fresh uniform
        (k.KERNEL_HARD_DISK, 3000.0, 30),  # collisions rare (the pairs have their own draws)
    ],
)
def test_kernel_matches_reference_bit_for_bit(kernel, q_pair, collisions):
    n, every, eta, kick, bound_every = 7, 3, 0.7, 0.9, 5
    p = q_pair / (1 + q_pair)
    out = []
    for impl, init in ((k.run_events, k.init_state), (ref.run_reference, ref.init_state)):
        rs, vel = _fresh(n, 2024)
        istate, fstate = k.new_state()
        hist, lo, inv_w, moments, series = _buffers(collisions // every + 1)
        init(vel, istate, fstate, 0, bound_every)
        # two calls: the state carried between chunks must be complete
        for chunk in (collisions // 3, collisions - collisions // 3):
            impl(
                vel,
                rs,
                chunk,
                p,
                kick,
                eta,
                kernel,
                bound_every,
                every,
                istate,
                fstate,
                hist,
                lo,
                inv_w,
                moments,
                series,
            )
        out.append((vel, istate, fstate, hist, moments, series, rs))
    for fast, slow in zip(*out, strict=True):
        assert np.array_equal(fast, slow), (fast, slow)
    assert out[0][1][k.IST_FRAMES] == collisions // every


def test_shared_accumulator_against_numpy():
    """The sampling accumulator against np.histogram and NumPy power sums."""
    _, vel = _fresh(500, 3, scale=3.0)
    vel += 0.3  # non-zero centre of mass, some samples outside the range
    h1, lo, inv_w, m1, _ = _buffers(0, nbins=33, vmax=7.0)
    f_v2, _ = s.accumulate_all(vel, h1, lo, inv_w, m1)
    c = vel - vel.mean(axis=0)
    edges = lo + np.arange(34) / inv_w
    expected, _ = np.histogram(c.ravel(), bins=edges)
    assert np.array_equal(h1, expected)
    assert m1[s.M_OUTSIDE] == c.size - expected.sum() > 0
    assert m1[s.M_COUNT] == 500
    np.testing.assert_allclose(m1[s.M_VX4], np.sum(c[:, 0] ** 4), rtol=1e-12)
    np.testing.assert_allclose(m1[s.M_V4], np.sum(np.sum(c**2, axis=1) ** 2), rtol=1e-12)
    assert f_v2 / 2 == pytest.approx(s.kinetic_energy_com(vel), rel=1e-13)


def test_each_collision_is_eq1_with_random_impact_parameter():
    """Every collision against eq. (1) with r_hat built from b, for disks of any radius r."""
    n, eta, r = 6, 0.6, 0.37
    rs, vel = _fresh(n, 11)
    istate, fstate = k.new_state()
    hist, lo, inv_w, moments, series = _buffers(0)
    ref.init_state(vel, istate, fstate, -1, n)
    for kernel in (k.KERNEL_MAXWELL, k.KERNEL_HARD_DISK):
        for _ in range(200):
            before = vel.copy()
            diss0 = fstate[k.FST_DISSIPATED]
            log = []
            ref.run_reference(
                vel,
                rs,
                1,
                0.0,
                1.0,
                eta,
                kernel,
                n,
                1,
                istate,
                fstate,
                hist,
                lo,
                inv_w,
                moments,
                series,
                log,
            )
            _, i, j, sin_t, _ = log[-1]
            g = before[i] - before[j]
            b = 2 * r * sin_t  # impact parameter in (-2r, 2r)
            # j at rest, i approaching along g_hat offset by b: contact at 2r, r_hat = r_ij / 2r
            g_hat = g / np.linalg.norm(g)
            perp = np.array([-g_hat[1], g_hat[0]])
            r_ij = -math.sqrt(4 * r * r - b * b) * g_hat + b * perp
            r_hat = r_ij / (2 * r)
            dv = (1 + eta) / 2 * np.dot(g, r_hat) * r_hat
            np.testing.assert_allclose(vel[i], before[i] - dv, rtol=0, atol=1e-13)
            np.testing.assert_allclose(vel[j], before[j] + dv, rtol=0, atol=1e-13)
            others = [m for m in range(n) if m not in (i, j)]
            assert np.array_equal(vel[others], before[others])
            np.testing.assert_allclose(vel.sum(0), before.sum(0), rtol=0, atol=1e-14)
            de = 0.5 * (np.sum(vel**2) - np.sum(before**2))
            loss = (1 - eta**2) / 4 * np.dot(g, r_hat) ** 2
            assert de == pytest.approx(-loss, rel=1e-11, abs=1e-15)
            assert fstate[k.FST_DISSIPATED] - diss0 == pytest.approx(loss, rel=1e-12, abs=1e-15)


def test_impact_parameter_is_uniform_and_pairs_are_distinct():
    n = 4
    rs, vel = _fresh(n, 5)
    istate, fstate = k.new_state()
    hist, lo, inv_w, moments, series = _buffers(0)
    ref.init_state(vel, istate, fstate, -1, n)
    log = []
    ref.run_reference(
        vel,
        rs,
        6000,
        0.0,
        1.0,
        1.0,
        k.KERNEL_MAXWELL,
        n,
        1,
        istate,
        fstate,
        hist,
        lo,
        inv_w,
        moments,
        series,
        log,
    )
    sin_t = np.array([e[3] for e in log])
    pairs = np.array([(e[1], e[2]) for e in log])
    assert np.all(pairs[:, 0] != pairs[:, 1])
    # uniform on (-1, 1): mean 0 (sd 1/sqrt(3 N)), mean square 1/3 (sd sqrt(4/45 N))
    assert abs(sin_t.mean()) < 5 / math.sqrt(3 * len(sin_t))
    assert abs(np.mean(sin_t**2) - 1 / 3) < 5 * math.sqrt(4 / 45 / len(sin_t))
    counts = np.zeros((n, n))
    np.add.at(counts, (pairs[:, 0], pairs[:, 1]), 1)
    expected = len(log) / (n * (n - 1))
    chi2 = np.sum((counts[~np.eye(n, dtype=bool)] - expected) ** 2 / expected)
    assert chi2 < 40  # 11 degrees of freedom: p ~ 1e-5


def test_hard_disk_pairs_are_chosen_in_proportion_to_relative_speed():
    """With eta = -1 a collision changes nothing, so the selection sees one fixed state."""
    n = 5
    rs, vel = _fresh(n, 8, scale=2.0)
    vel[0] *= 4.0  # one fast particle makes the speeds of the pairs very different
    istate, fstate = k.new_state()
    hist, lo, inv_w, moments, series = _buffers(0)
    ref.init_state(vel, istate, fstate, -1, 10**9)
    log = []
    ref.run_reference(
        vel,
        rs,
        6000,
        0.0,
        1.0,
        -1.0,
        k.KERNEL_HARD_DISK,
        10**9,
        1,
        istate,
        fstate,
        hist,
        lo,
        inv_w,
        moments,
        series,
        log,
    )
    counts = np.zeros((n, n))
    for e in log:
        counts[min(e[1], e[2]), max(e[1], e[2])] += 1
    iu = np.triu_indices(n, 1)
    g = np.linalg.norm(vel[iu[0]] - vel[iu[1]], axis=1)
    expected = len(log) * g / g.sum()
    chi2 = np.sum((counts[iu] - expected) ** 2 / expected)
    assert chi2 < 35  # 9 degrees of freedom: p ~ 5e-5
    # candidates per collision: geometric with mean B / <|g|> over pairs
    bound = 2 * math.sqrt(fstate[k.FST_S2])
    mean_cand = istate[k.IST_CANDIDATES] / istate[k.IST_COLLISIONS]
    p_acc = g.mean() / bound
    sd = math.sqrt((1 - p_acc) / p_acc**2 / len(log))
    assert abs(mean_cand - 1 / p_acc) < 5 * sd


def test_hard_disk_pairs_of_a_heavy_tailed_set_follow_the_g_weighted_distribution():
    """Accepted pairs of a fixed velocity set with speeds over decades (most pairs far below
    the bound) against the |g|-weighted distribution over all pairs: per pair and in |g| bins
    (chi^2), with the generator of the kernel.

    The reference is the compiled kernel bit for bit (test_kernel_matches_reference_bit_for_bit);
    with eta = -1 a collision changes nothing, so every selection sees the same state.
    """
    n, draws = 40, 20000
    rs, vel = _fresh(n, 21)
    vel *= np.exp(1.5 * np.random.default_rng(22).standard_normal(n))[:, None]  # ~4 decades
    istate, fstate = k.new_state()
    hist, lo, inv_w, moments, series = _buffers(0)
    ref.init_state(vel, istate, fstate, -1, 10**9)
    log = []
    ref.run_reference(
        vel, rs, draws, 0.0, 1.0, -1.0, k.KERNEL_HARD_DISK, 10**9, 1,
        istate, fstate, hist, lo, inv_w, moments, series, log,
    )  # fmt: skip
    iu = np.triu_indices(n, 1)
    g = np.linalg.norm(vel[iu[0]] - vel[iu[1]], axis=1)
    index = -np.ones((n, n), dtype=np.int64)
    index[iu] = np.arange(g.size)
    picked = np.array([index[min(e[1], e[2]), max(e[1], e[2])] for e in log])
    counts = np.bincount(picked, minlength=g.size)
    expected = draws * g / g.sum()
    # per pair: 779 degrees of freedom, chi^2 mean 779 and sd sqrt(2 * 779) = 39.5
    chi2 = np.sum((counts - expected) ** 2 / expected)
    assert chi2 < g.size - 1 + 5 * math.sqrt(2 * (g.size - 1))
    # ten |g| bins of equal expected weight: 9 degrees of freedom, p ~ 1e-5 at 37
    order = np.argsort(g)
    cum = np.cumsum(g[order]) / g.sum()
    bins = np.minimum((cum * 10).astype(np.int64), 9)
    obs = np.bincount(bins, weights=counts[order], minlength=10)
    exp_b = np.bincount(bins, weights=expected[order], minlength=10)
    assert np.sum((obs - exp_b) ** 2 / exp_b) < 37
    # candidates per collision: geometric, success probability <|g|> / B over pairs
    p_acc = g.mean() / (2 * math.sqrt(fstate[k.FST_S2] * ref.BOUND_PAD))
    mean_cand = istate[k.IST_CANDIDATES] / draws
    assert abs(mean_cand - 1 / p_acc) < 5 * math.sqrt((1 - p_acc) / p_acc**2 / draws)


@nb.njit(cache=True)
def _candidates(n, rs, count, out_i, out_j, out_a):
    st = R.load(rs)
    for c in range(count):
        out_i[c], out_j[c], out_a[c], st = k._candidate_t(np.uint64(n), np.uint64(n - 1), st)
    R.store(rs, st)


@pytest.mark.parametrize(
    ("n", "draws", "chi2_max"),
    [(2, 20_000, 19.5), (7, 84_000, 87.0)],  # chi^2 at p ~ 1e-5 for 1 and 41 degrees of freedom
)
def test_hard_disk_candidate_draw_is_uniform_over_ordered_pairs_and_acceptance_numbers(
    n, draws, chi2_max
):
    """One 64-bit draw per candidate (kernel docstring): (i, j) uniform over the n (n - 1)
    ordered pairs, the acceptance number uniform on [0, 1) and independent of the pair."""
    rs = R.seed_state(np.random.default_rng(41))
    i = np.zeros(draws, dtype=np.int64)
    j = np.zeros(draws, dtype=np.int64)
    a = np.zeros(draws)
    _candidates(n, rs, draws, i, j, a)
    assert np.all((i >= 0) & (i < n) & (j >= 0) & (j < n) & (i != j))
    counts = np.bincount(i * n + j, minlength=n * n).reshape(n, n)[~np.eye(n, dtype=bool)]
    expected = draws / (n * (n - 1))
    chi2 = np.sum((counts - expected) ** 2 / expected)
    assert chi2 < chi2_max
    assert np.all((a >= 0.0) & (a < 1.0))
    sa = np.sort(a)
    ks = np.max(np.abs(np.arange(1, draws + 1) / draws - sa))
    assert ks < 2.0 / math.sqrt(draws)
    # the mean of a given the pair: each within 5 standard errors (Var a = 1/12)
    pair = i * n + j
    sums = np.bincount(pair, weights=a, minlength=n * n)
    hits = np.bincount(pair, minlength=n * n)
    ok = hits > 0
    z = (sums[ok] / hits[ok] - 0.5) / np.sqrt(1 / 12 / hits[ok])
    assert np.max(np.abs(z)) < 5


@pytest.mark.parametrize("kernel", [k.KERNEL_MAXWELL, k.KERNEL_HARD_DISK])
def test_kernel_refuses_fewer_than_two_particles(kernel):
    rs, vel = _fresh(1, 3)
    istate, fstate = k.new_state()
    hist, lo, inv_w, moments, series = _buffers(0)
    k.init_state(vel, istate, fstate, -1, 10)
    with pytest.raises(ValueError, match="at least 2 particles"):
        k.run_events(
            vel, rs, 5, 0.5, 1.0, 0.8, kernel, 10, 1, istate, fstate, hist, lo, inv_w, moments,
            series,
        )  # fmt: skip


def test_fast_kernel_selection_and_bound_bookkeeping():
    """The compiled hard-disk kernel: bound valid for every particle, candidates >= collisions."""
    rs, vel = _fresh(300, 9)
    istate, fstate = k.new_state()
    hist, lo, inv_w, moments, series = _buffers(0)
    k.init_state(vel, istate, fstate, -1, 1000)
    for _ in range(5):
        k.run_events(
            vel,
            rs,
            777,
            0.6,
            1.3,
            0.5,
            k.KERNEL_HARD_DISK,
            1000,
            1,
            istate,
            fstate,
            hist,
            lo,
            inv_w,
            moments,
            series,
        )
        c = np.array([fstate[k.FST_CX], fstate[k.FST_CY]])
        assert np.max(np.sum((vel - c) ** 2, axis=1)) <= fstate[k.FST_S2]
    assert istate[k.IST_CANDIDATES] > istate[k.IST_COLLISIONS] == 5 * 777
    np.testing.assert_allclose([fstate[k.FST_PX], fstate[k.FST_PY]], vel.sum(0), atol=1e-10)


# -- API: parameters ------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"n": 1}, "n"),
        ({"n": 2.5}, "n"),
        ({"n": True}, "n"),
        ({"eta": -0.1}, "eta"),
        ({"eta": 1.2}, "eta"),
        ({"eta": float("nan")}, "eta"),
        ({"q": -1.0}, "q"),
        ({"q": float("inf")}, "q"),
        ({"q": 2e9}, "q"),
        ({"q": "a lot"}, "q"),
        ({"eta": 1.0, "q": 1.0}, "eta = 1"),
        ({"restitution": "viscoelastic"}, "delta"),
        ({"restitution": "viscoelastic", "delta": 0.1, "eta": 0.5}, "eta"),
        ({"restitution": "threshold"}, "threshold_speed"),
        ({"delta": 0.1}, "delta"),
        ({"beta": 1.5}, "beta"),
        ({"inertia": 0.3}, "inertia"),
        ({"species": ((0.999, 1, 1), (0.001, 1, 2)), "n": 10}, "species"),
        ({"kick": 0.0}, "kick"),
        ({"kick": -2.0}, "kick"),
        ({"kernel": "hard-sphere"}, "kernel"),
        ({"collisions": -1}, "collisions"),
        ({"sample_every": 0}, "sample_every"),
        ({"warmup_collisions": -5}, "warmup_collisions"),
        ({"nbins": 1}, "nbins"),
        ({"vmax_sigma": 0.0}, "vmax_sigma"),
        ({"initial": "uniform"}, "initial"),
        ({"initial_temperature": 0.0}, "initial_temperature"),
    ],
)
def test_bad_parameters_raise_value_error_naming_them(kwargs, name):
    with pytest.raises(ValueError, match=name):
        MeanFieldParams(**kwargs)
    with pytest.raises(ValueError, match=name):
        meanfield(**kwargs)


def test_bad_seed_and_defaults():
    with pytest.raises(ValueError, match="seed"):
        meanfield(n=10, collisions=10, warmup_collisions=0, seed=-1)
    p = MeanFieldParams(n=101, eta=0.8, q=0.25)
    assert p.q_pair == 0.5 and p.p_heat == pytest.approx(1 / 3)
    assert p.sample_every_resolved == 50
    assert p.collisions_resolved == 1000 * 101 // 2
    assert p.warmup_resolved == math.ceil(max(40, 30 / (1 - 0.64)) * 101 / 2)
    assert MeanFieldParams(eta=1.0, q=0.0).warmup_resolved == 40 * 1000 // 2
    assert MeanFieldParams(n=np.int64(5), eta=1, q=0).n == 5  # NumPy integers, int eta accepted


# -- API: reproducibility -------------------------------------------------------------------
SMALL = {
    "n": 50,
    "eta": 0.7,
    "q": 0.4,
    "collisions": 3000,
    "warmup_collisions": 500,
    "sample_every": 20,
}


@pytest.mark.parametrize("kernel", ["maxwell", "hard-disk"])
def test_same_seed_bit_identical_other_seed_differs_chunking_irrelevant(kernel, monkeypatch):
    a = meanfield(seed=7, kernel=kernel, **SMALL)
    b = meanfield(seed=7, kernel=kernel, progress=True, **SMALL)
    c = meanfield(seed=8, kernel=kernel, **SMALL)
    monkeypatch.setattr(mf, "CHUNK_COLLISIONS", 37)
    d = meanfield(seed=7, kernel=kernel, **SMALL)
    timing = {"collisions_per_s", "kernel_time_s", "wall_time_s"}
    for other in (b, d):
        assert np.array_equal(a.state["velocities"], other.state["velocities"])
        assert np.array_equal(a.histogram.counts, other.histogram.counts)
        assert np.array_equal(a.histogram.moments, other.histogram.moments)
        for key, value in a.scalars.items():
            if key not in timing:
                same = other.scalars[key] == value
                assert same or (math.isnan(value) and math.isnan(other.scalars[key])), key
        for key in a.series:
            assert np.array_equal(a.series[key], other.series[key])
    assert not np.array_equal(a.state["velocities"], c.state["velocities"])
    assert a.params["seed"] == 7 and a.params["kernel"] == kernel


def test_api_run_is_the_reference_run():
    """meanfield() end to end = initial_velocities + reference warm-up + reference sampling."""
    p = MeanFieldParams(
        n=9,
        eta=0.5,
        q=0.7,
        kernel="hard-disk",
        collisions=900,
        warmup_collisions=400,
        sample_every=4,
        nbins=30,
    )
    res = meanfield(p, seed=99)
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(99)))
    vel = mf.initial_velocities(p, rng)
    rs = R.seed_state(rng)
    istate, fstate = k.new_state()
    hist = VelocityHistogram.empty(p.vmax_sigma * math.sqrt(p.temperature_theory), p.nbins)
    series = np.zeros((900 // 4, k.N_SERIES))
    ref.init_state(vel, istate, fstate, -1, p.bound_every)
    args = (
        p.p_heat,
        p.kick,
        p.eta,
        k.KERNEL_HARD_DISK,
        p.bound_every,
        4,
        istate,
        fstate,
        hist.counts,
        hist.lo,
        hist.inv_width,
        hist.moments,
        series,
    )
    ref.run_reference(vel, rs, 400, *args)
    istate[k.IST_NEXT_SAMPLE] = istate[k.IST_COLLISIONS]
    ref.run_reference(vel, rs, 900, *args)
    assert np.array_equal(res.state["velocities"], vel)
    assert np.array_equal(res.histogram.counts, hist.counts)
    assert np.array_equal(res.histogram.moments, hist.moments)
    assert np.array_equal(res.series["kinetic_energy"], series[:, k.SER_KINETIC_ENERGY])


def test_result_layout_and_file_round_trip(tmp_path):
    from granulargas.io import load, save

    res = meanfield(seed=3, **SMALL)
    assert res.kind == "meanfield"
    for key in (
        "q",
        "q_pair",
        "heatings",
        "collisions",
        "temperature",
        "collisions_per_s",
        "wall_time_s",
        "kinetic_energy_initial",
        "kinetic_energy_final",
        "energy_injected",
        "energy_dissipated",
        "warmup_collisions",
    ):
        assert key in res.scalars, key
    for key in ("n", "eta", "q", "kick", "kernel", "seed", "sample_every", "collisions"):
        assert key in res.params, key
    assert res.scalars["collisions"] == 3000 and res.scalars["warmup_collisions"] == 500
    assert res.histogram.frames == 150 == len(res.series["kinetic_energy"])
    assert np.all(np.diff(res.series["collisions"]) == 20)
    assert res.series["collisions"][0] == 500
    assert res.state["velocities"].shape == (50, 2)
    assert res.histogram.nbins == 400
    assert res.histogram.edges[-1] == pytest.approx(
        10 * math.sqrt(res.scalars["temperature_theory"])
    )
    assert res.scalars["temperature"] == pytest.approx(res.series["kinetic_energy"].mean() / 50)
    json.dumps(res.summary())
    back = load(save(res, tmp_path / "mf.h5"))
    assert back.kind == "meanfield" and back.params == json.loads(json.dumps(res.params))
    assert np.array_equal(back.histogram.counts, res.histogram.counts)
    assert np.array_equal(back.state["velocities"], res.state["velocities"])
    assert back.summary()["a2"] == res.summary()["a2"]


# -- physics ---------------------------------------------------------------------------------
@pytest.mark.parametrize("kernel", ["maxwell", "hard-disk"])
def test_elastic_undriven_gas_conserves_energy_and_becomes_maxwellian(kernel):
    res = meanfield(
        n=2000, eta=1.0, q=0.0, kernel=kernel, initial="monokinetic", collisions=400_000, seed=21
    )
    sc = res.scalars
    assert sc["heatings"] == 0 and sc["energy_injected"] == 0.0
    assert sc["energy_dissipated"] == 0.0
    assert sc["kinetic_energy_final"] == pytest.approx(sc["kinetic_energy_initial"], rel=1e-12)
    h = res.histogram
    assert abs(h.a2) < 4 * sc["a2_stderr"] + 1e-3  # started at a2 = -1/2
    assert abs(h.kurtosis - 3) < 3 * (4 * sc["a2_stderr"] + 1e-3)  # kurtosis = 3 (1 + a2)
    # pooled component density against the unit Gaussian, where it is well sampled
    c, p, _ = h.density()
    sel = np.abs(c) < 3
    gauss = np.exp(-0.5 * c[sel] ** 2) / math.sqrt(2 * math.pi)
    assert np.max(np.abs(p[sel] - gauss)) < 0.01


@pytest.mark.parametrize("eta", [1.0, 0.5])
def test_maxwell_kernel_moments_follow_their_closed_equations(eta):
    """Undriven relaxation from a monokinetic state, N -> infinity moment equations.

    Per collision per particle (c), with x = 1 + eta: dm2/dc = -(1 - eta^2) m2 / 3 and
    dm4/dc = (A m4 + B m2^2) / 2, A = (2/15) x (eta^3 - eta^2 + 8 eta - 10),
    B = (4/15) x^2 (eta^2 - 2 eta + 2) (docs/meanfield.md). Tests the distribution of the impact
    parameter and of the pairs, not just the mean energy loss.
    """
    n = 20000
    rng = np.random.Generator(np.random.PCG64(17))
    phi = 2 * np.pi * rng.random(n)
    vel = np.ascontiguousarray(np.column_stack((np.cos(phi), np.sin(phi))))
    vel -= vel.mean(axis=0)
    rs = R.seed_state(rng)
    istate, fstate = k.new_state()
    hist, lo, inv_w, moments, series = _buffers(13, vmax=4.0)
    k.init_state(vel, istate, fstate, 0, n)
    k.run_events(
        vel,
        rs,
        12 * n // 2 + 1,
        0.0,
        1.0,
        eta,
        k.KERNEL_MAXWELL,
        n,
        n // 2,
        istate,
        fstate,
        hist,
        lo,
        inv_w,
        moments,
        series,
    )
    m2 = 2 * series[:, k.SER_KINETIC_ENERGY] / n
    m4 = series[:, k.SER_SUM_V4] / n
    c = np.arange(13.0)
    x = 1 + eta
    a = 2 / 15 * x * (eta**3 - eta**2 + 8 * eta - 10)
    b = 4 / 15 * x**2 * (eta**2 - 2 * eta + 2)
    beta = 2 * (1 - eta**2) / 3  # decay rate of m2^2
    w0 = m2[0] ** 2
    m4_theory = np.exp(a * c / 2) * m4[0]
    m4_theory += b / 2 * w0 * (np.exp(a * c / 2) - np.exp(-beta * c)) / (a / 2 + beta)
    # log m2 is a random walk: the loss of one collision, (1 - eta^2) / 4 |g|^2 cos^2, has a
    # relative spread <= 1.2, so after c N / 2 collisions the relative error is ~ sd_c below
    sd_c = 1.2 * (2 / 3) * (1 - eta**2) * np.sqrt(c / (2 * n))
    assert np.all(np.abs(m2 / (m2[0] * np.exp(-beta * c / 2)) - 1) <= 5 * sd_c + 1e-12)
    a2 = m4 / (2 * m2**2) - 1
    a2_theory = m4_theory / (2 * w0 * np.exp(-beta * c)) - 1
    assert a2[0] == pytest.approx(-0.5, abs=1e-3)
    # the first six collisions per particle, where a2 changes most; later the cooling state's
    # heavy tails make a2 noisy (its frame-to-frame noise here is about 0.004)
    np.testing.assert_allclose(a2[:7], a2_theory[:7], rtol=0, atol=0.015)
    assert abs(a2[6] - a2[0]) > 0.3  # it did relax


@pytest.mark.parametrize("kernel", ["maxwell", "hard-disk"])
def test_energy_balance(kernel):
    n, kick = 400, 0.8
    res = meanfield(n=n, eta=0.6, q=0.3, kick=kick, kernel=kernel, collisions=200_000, seed=4)
    sc = res.scalars
    # exact bookkeeping: the c.o.m. energy changes only by kicks and collisions
    change = sc["kinetic_energy_final"] - sc["kinetic_energy_initial"]
    assert change == pytest.approx(
        sc["energy_injected"] - sc["energy_dissipated"], abs=1e-9 * sc["energy_injected"]
    )
    # each kick adds kick^2 (N - 1) / N to the c.o.m. energy on average; its energy is
    # u.d + |d|^2 (1 - 1/N) / 2 with variance ~ kick^2 <u^2> + kick^4
    heat = sc["heatings"] + sc["warmup_heatings"]
    per_kick = sc["energy_injected"] / heat
    sd = math.sqrt(kick**2 * 2 * sc["temperature"] + 2 * kick**4) / math.sqrt(heat)
    assert abs(per_kick - kick**2 * (n - 1) / n) < 5 * sd
    # steady state: injected and dissipated agree up to the bounded change of the energy
    assert abs(change) < 0.01 * sc["energy_injected"]


@pytest.mark.parametrize(("n", "sample_every"), [(2, 1), (50, 25), (50, 7), (400, 200)])
def test_maxwell_exact_steady_temperature(n, sample_every):
    eta, q, kick = 0.8, 1.0, 1.0
    coll = {2: 400_000, 50: 2_000_000, 400: 4_000_000}[n]
    res = meanfield(
        n=n,
        eta=eta,
        q=q,
        kick=kick,
        collisions=coll,
        sample_every=sample_every,
        seed=100 + n + sample_every,
    )
    t, err = res.scalars["temperature"], res.scalars["temperature_stderr"]
    exact = steady_temperature(n, eta, q, kick)
    assert exact == pytest.approx(3 * 2 * q * kick**2 * (n - 1) ** 2 / (2 * 0.36 * n**2))
    assert res.scalars["temperature_theory"] == exact
    assert abs(t - exact) < 4.5 * err, (t, exact, err)
    if n <= 50:  # the finite-N factor (N-1)^2/N^2 is resolved: the N -> infinity value fails
        assert abs(t - exact * n**2 / (n - 1) ** 2) > 8 * err
    assert err < 0.01 * exact


def test_realised_q_converges_for_small_and_large_q():
    for q in (0.006, 60.0):
        res = meanfield(n=200, eta=0.8, q=q, collisions=100_000, warmup_collisions=0, seed=5)
        qp = 2 * q
        sd = math.sqrt(qp * (1 + qp) / 100_000)  # heatings between collisions: geometric
        assert abs(res.scalars["q_pair"] - qp) < 5 * sd
        assert res.scalars["q"] == res.scalars["q_pair"] / 2
        assert res.scalars["heatings"] == round(res.scalars["q_pair"] * 100_000)


def test_maxwell_a2_exact_and_growing_at_small_q():
    """N -> infinity moment closure of the Maxwell kernel; a2 ~ 1/q for q -> 0."""
    n, eta = 5000, 0.5
    a2s = []
    for q, coll in ((5.0, 1_000_000), (0.5, 2_000_000), (0.05, 4_000_000)):
        res = meanfield(n=n, eta=eta, q=q, collisions=coll, seed=77)
        a2, err = res.histogram.a2, res.scalars["a2_stderr"]
        theory = maxwell_a2(eta, q)
        assert res.scalars["a2_theory"] == theory
        # 1/N corrections (N = 5000) are far below the statistical error
        assert abs(a2 - theory) < 4 * err + 0.01 * theory, (q, a2, theory, err)
        a2s.append(a2)
    assert a2s[0] < a2s[1] < a2s[2]
    assert maxwell_a2(eta, 1e-4) / maxwell_a2(eta, 1e-3) == pytest.approx(10, rel=2e-3)  # ~1/q


def test_maxwell_a2_formula_limits():
    assert maxwell_a2(1.0, 3.0) == 0.0
    assert maxwell_a2(0.0, 1e12) == pytest.approx(0.2)
    # a2 = 0.2 at eta = 0 for white noise; the 10 / (3 q_pair) term is the kick fourth moment
    assert maxwell_a2(0.0, 0.5) == pytest.approx(0.2 * (1 + 5 / 3))


def test_hard_disk_sonine_formula():
    for a in (0.0, 0.3, 0.5, 0.8, 0.95):
        d = 2
        vne = (
            16
            * (1 - a)
            * (1 - 2 * a * a)
            / (73 + 56 * d - 24 * d * a - 105 * a + 30 * (1 - a) * a * a)
        )
        assert hard_disk_sonine_a2(a) == pytest.approx(vne, rel=1e-14)
    assert hard_disk_sonine_a2(1 / math.sqrt(2)) == pytest.approx(0.0, abs=1e-15)


@pytest.mark.parametrize(("eta", "coll"), [(0.3, 400_000), (0.9, 600_000)])
def test_hard_disk_large_q_matches_van_noije_ernst_sonine_a2(eta, coll):
    """DSMC of the driven hard-disk Boltzmann equation vs the first Sonine approximation.

    q_pair = 50: kicks are small (kick^2 / 2T < 1 %); the Sonine formula includes that
    correction (eps), which is 9 % of a2 at eta = 0.3. The linear first-Sonine a2 of the
    white-noise-driven gas is known to agree with DSMC/MD within about 10-20 % for these eta
    (Montanero & Santos 2000, van Noije & Ernst 1998); the kernels must differ clearly.
    """
    res = meanfield(n=2000, eta=eta, q=25.0, kernel="hard-disk", collisions=coll, seed=31)
    a2, err = res.histogram.a2, res.scalars["a2_stderr"]
    eps = res.params["kick"] ** 2 / (2 * res.scalars["temperature"])
    assert eps < 0.01
    theory = hard_disk_sonine_a2(eta, eps)
    assert res.scalars["a2_theory"] == theory
    assert abs(a2 - theory) < 4 * err + 0.2 * abs(theory) + 0.002, (a2, theory, err)
    assert err < 0.004
    if eta == 0.3:
        assert a2 < 0.5 * maxwell_a2(eta, 25.0)  # not the Maxwell kernel's value (0.17)
    else:
        assert a2 < 0  # under-populated tails for eta > 1/sqrt(2)
    # the Sonine estimate of T is accurate to about a percent at large q
    assert res.scalars["temperature"] == pytest.approx(res.scalars["temperature_theory"], rel=0.02)


def test_hard_disk_small_q_overpopulates_tails():
    a2 = {}
    for q in (0.02, 5.0):
        res = meanfield(n=2000, eta=0.5, q=q, kernel="hard-disk", collisions=300_000, seed=9)
        a2[q] = (res.histogram.a2, res.scalars["a2_stderr"])
    assert a2[0.02][0] > 1.0  # strongly non-Gaussian
    assert a2[0.02][0] - a2[5.0][0] > 5 * math.hypot(a2[0.02][1], a2[5.0][1])


@pytest.mark.parametrize("kernel", ["maxwell", "hard-disk"])
def test_kick_only_sets_the_velocity_scale(kernel):
    base = {"n": 300, "eta": 0.6, "q": 0.1, "kernel": kernel, "collisions": 150_000}
    # exactly: a power-of-two kick scales every velocity by the same power of two
    a = meanfield(kick=1.0, seed=12, **base)
    b = meanfield(kick=4.0, seed=12, **base)
    assert np.array_equal(b.state["velocities"], 4.0 * a.state["velocities"])
    assert np.array_equal(a.histogram.counts, b.histogram.counts)
    # statistically: independent runs, P(v / sigma) on the same bins in units of sigma_theory
    c = meanfield(kick=0.37, seed=13, sample_every=600, **base)
    d = meanfield(kick=2.9, seed=14, sample_every=600, **base)
    ca, cb = c.histogram.counts, d.histogram.counts
    # merge into bins holding >= 50 counts in both
    edges = [0]
    acc_a = acc_b = 0
    for i in range(len(ca)):
        acc_a += ca[i]
        acc_b += cb[i]
        if acc_a >= 50 and acc_b >= 50:
            edges.append(i + 1)
            acc_a = acc_b = 0
    edges[-1] = len(ca)
    ra = np.add.reduceat(ca, edges[:-1]).astype(float)
    rb = np.add.reduceat(cb, edges[:-1]).astype(float)
    na, nb_ = ra.sum(), rb.sum()
    chi2 = np.sum((ra / na - rb / nb_) ** 2 / ((ra + rb) / (na * nb_)))
    dof = len(ra) - 1
    # frames 4 collisions per particle apart are nearly independent; allow 50 % inflation
    assert chi2 / 1.5 < dof + 5 * math.sqrt(2 * dof), (chi2, dof)
    assert abs(c.histogram.a2 - d.histogram.a2) < 5 * math.hypot(
        c.scalars["a2_stderr"], d.scalars["a2_stderr"]
    )


# -- CLI -------------------------------------------------------------------------------------
def test_cli_json_output_file_and_errors(tmp_path):
    runner = CliRunner()
    out = tmp_path / "r.h5"
    args = [
        "--n",
        "40",
        "--eta",
        "0.7",
        "--q",
        "0.5",
        "--collisions",
        "2000",
        "--warmup-collisions",
        "100",
        "--seed",
        "5",
        "--json",
        "-o",
        str(out),
        "--no-progress",
    ]
    res = runner.invoke(meanfield_command, args)
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout)
    for key in (
        "kind",
        "n",
        "eta",
        "seed",
        "kernel",
        "q",
        "q_pair",
        "collisions",
        "heatings",
        "temperature",
        "temperature_theory",
        "sigma_x",
        "kurtosis",
        "a2",
        "collisions_per_s",
        "wall_time_s",
    ):
        assert key in summary, key
    assert summary["kind"] == "meanfield" and summary["seed"] == 5
    assert summary["collisions"] == 2000 and summary["kernel"] == "maxwell"
    from granulargas.io import load

    assert load(out).scalars["heatings"] == summary["heatings"]
    table = runner.invoke(meanfield_command, [*args[:-4], "--kernel", "hard-disk"])
    assert table.exit_code == 0 and "temperature" in table.stdout
    for bad in (
        ["--eta", "1.5"],
        ["--n", "1"],
        ["--q", "-1"],
        ["--kernel", "sphere"],
        ["--collisions", "-3"],
        ["--kick", "0"],
    ):
        r = runner.invoke(meanfield_command, bad)
        assert r.exit_code == 2, (bad, r.output)
        assert "Traceback" not in r.output
    r = runner.invoke(meanfield_command, ["--eta", "1.5"])
    assert r.stderr.strip().startswith("error:") and "eta" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
