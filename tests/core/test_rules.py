"""Wall and pair rules beyond the defaults: exponential and thermal walls, threshold restitution.

Each rule against an exact result: the distribution it draws from (Kolmogorov-Smirnov at the
1e-3 level: critical distance 1.95 / sqrt(n)), the equilibrium an elastic gas reaches with a
thermal wall (T = T_w), energy conservation of sub-threshold collisions collision by
collision, and event by event against the NumPy reference where it can draw the same kicks.
"""

import math

import numpy as np
import pytest

import granulargas as gg
from granulargas._core import layout as L
from granulargas._core.walls import wall_rule
from granulargas.api.engine import Engine
from granulargas.api.params import SimulationParams
from granulargas.errors import ParameterError
from tests.reference.edmd_reference import random_state, run_reference

KS_CRIT = 1.95  # sqrt(-ln(1e-3 / 2) / 2): a correct rule fails once in a thousand


def _ks(samples, cdf) -> float:
    """Kolmogorov-Smirnov distance of the samples to the distribution function ``cdf``."""
    x = np.sort(np.asarray(samples))
    n = x.size
    f = cdf(x)
    i = np.arange(1, n + 1)
    return float(max(np.max(i / n - f), np.max(f - (i - 1) / n)))


def _draw(kind, scale, n, seed=1):
    """n wall hits of a disk at (1, 0) moving outwards with (0.7, 0.3); the new velocities."""
    rng = np.random.default_rng(seed)
    out = np.empty((n, 3))
    for k in range(n):
        out[k] = wall_rule(0.7, 0.3, 1.0, 0.0, 0.7, kind, scale, rng)
    return out


def test_exponential_kick_has_the_exponential_distribution():
    scale, n = 0.8, 20_000
    v = _draw(3, scale, n)
    kick = -v[:, 0] - 0.7  # inward speed beyond the specular reflection
    np.testing.assert_allclose(v[:, 1], 0.3)  # tangential component untouched
    assert abs(kick.mean() - scale) < 4 * scale / math.sqrt(n)
    assert _ks(kick, lambda k: 1 - np.exp(-k / scale)) * math.sqrt(n) < KS_CRIT


def test_thermal_wall_draws_from_the_flux_weighted_maxwellian():
    t_w, n = 2.0, 20_000
    v = _draw(4, math.sqrt(t_w), n)
    un, ut = -v[:, 0], v[:, 1]  # outgoing normal speed (inwards), tangential component
    assert np.all(un > 0)
    # p(u) ~ u exp(-u^2 / 2 T_w): CDF 1 - exp(-u^2 / 2 T_w); the tangential part is N(0, T_w)
    assert _ks(un, lambda u: 1 - np.exp(-u * u / (2 * t_w))) * math.sqrt(n) < KS_CRIT
    cdf_t = np.vectorize(lambda x: 0.5 * (1 + math.erf(x / math.sqrt(2 * t_w))))
    assert _ks(ut, cdf_t) * math.sqrt(n) < KS_CRIT
    # the returned normal change is new minus old normal velocity
    np.testing.assert_allclose(v[:, 2], -un - 0.7)


def test_elastic_gas_relaxes_to_the_thermal_wall_temperature():
    """With eta = 1 a thermal wall is a heat bath: the gas ends Maxwellian at T = T_w.

    The histogram holds c.o.m.-frame velocities and the wall does not conserve momentum, so
    the expected <v_x^2> is T_w (1 - 1/N). The error is the scatter of 8 independent runs
    (5 standard errors: t with 7 degrees of freedom, two-sided 1e-3).
    """
    t_w, n = 2.0, 40
    temps, kurt = [], []
    for seed in range(8):
        res = gg.simulate(
            n=n,
            phi=0.05,
            eta=1.0,
            geometry="circle",
            heating="boundary",
            wall_kick="thermal",
            wall_temperature=t_w,
            temperature=0.5,
            ring=(0.0, 0.9),
            samples=100_000,
            seed=seed,
        )
        temps.append(res.histogram.temperature)
        kurt.append(res.histogram.kurtosis)
        assert res.scalars["heatings"] == res.scalars["wall_collisions"] > 0
        assert res.scalars["energy_injected"] > 0  # it started colder than the wall
    temps = np.array(temps)
    se = temps.std(ddof=1) / math.sqrt(temps.size)
    assert abs(temps.mean() - t_w * (1 - 1 / n)) < 5 * se
    assert se < 0.01 * t_w  # the test can tell T_w from T_w (1 - 1/N)
    assert np.mean(kurt) == pytest.approx(3.0, abs=0.05)


def test_exponential_wall_matches_reference_event_by_event():
    n, kick, eta = 30, 0.7, 0.6
    params = SimulationParams(
        n=n,
        phi=0.2,
        eta=eta,
        geometry="circle",
        heating="boundary",
        kick=kick,
        wall_kick="exponential",
    )
    pos, vel = random_state(n, params.radius, "circle", params.length, seed=1)
    stream = np.random.default_rng(1)
    ref = run_reference(
        pos,
        vel,
        params.radius,
        "circle",
        params.length,
        eta=eta,
        n_events=150,
        wall_kick=lambda i, n_hat: kick * stream.standard_exponential(),
    )
    e = Engine.create(params, np.random.default_rng(1), positions=pos, velocities=vel)
    e.fpar[L.F_TC] = 0.0
    e.enable_trace(150)
    e.run_until()
    ev = ref["events"]
    assert np.count_nonzero(ev[:, 1] == 1) > 10
    np.testing.assert_array_equal(e.trace[:, 1:], ev[:, 1:])
    np.testing.assert_allclose(e.trace[:, 0], ev[:, 0], rtol=1e-8, atol=1e-12)
    assert e.acc[L.A_INJECTED] == pytest.approx(ref["energy_injected"], rel=1e-8)


def _collisions_one_by_one(params, n_collisions, seed=2):
    """(normal speed before, normal speed after, energy change, dissipation) per collision."""
    e = Engine.create(params, np.random.default_rng(seed))
    e.fpar[L.F_TC] = 0.0
    out = []
    for _ in range(n_collisions):
        v0 = e.vel.copy()
        ke0, lost0 = e.kinetic_energy(com_frame=False), e.acc[L.A_DISSIPATED]
        e.enable_trace(1)  # stops after the next event
        e.run_until()
        _, kind, i, j = e.trace[0]
        assert kind == L.KIND_PAIR
        i, j = int(i), int(j)
        d = e.positions()[i] - e.positions()[j]
        d -= params.length * np.round(d / params.length)
        nrm = d / np.linalg.norm(d)
        before = -float(np.dot(v0[i] - v0[j], nrm))
        after = float(np.dot(e.vel[i] - e.vel[j], nrm))
        out.append(
            (before, after, e.kinetic_energy(com_frame=False) - ke0, e.acc[L.A_DISSIPATED] - lost0)
        )
    return np.array(out)


def test_threshold_collisions_below_the_speed_are_elastic():
    eta, vstar = 0.5, 1.0  # about the thermal normal speed: both kinds occur
    p = SimulationParams(n=40, phi=0.3, eta=eta, restitution="threshold", threshold_speed=vstar)
    c = _collisions_one_by_one(p, 400)
    slow = c[:, 0] < vstar
    assert 50 < slow.sum() < 350
    # below: elastic (the normal velocity reverses, nothing dissipated, energy exact)
    np.testing.assert_allclose(c[slow, 1], c[slow, 0], rtol=1e-9)
    assert np.all(c[slow, 3] == 0.0)
    np.testing.assert_allclose(c[slow, 2], 0.0, atol=1e-12)
    # above: eta, and the loss (1 - eta^2) g^2 / 4 of each collision
    np.testing.assert_allclose(c[~slow, 1], eta * c[~slow, 0], rtol=1e-9)
    np.testing.assert_allclose(c[~slow, 3], 0.25 * (1 - eta**2) * c[~slow, 0] ** 2, rtol=1e-9)


def test_threshold_above_every_speed_is_the_elastic_gas_bit_for_bit():
    kw = dict(n=100, phi=0.2, collisions_per_disk=50, seed=4)
    a = gg.simulate(eta=0.5, restitution="threshold", threshold_speed=1e6, **kw)
    b = gg.simulate(eta=1.0, **kw)
    np.testing.assert_array_equal(a.state["velocities"], b.state["velocities"])
    assert a.scalars["energy_dissipated"] == 0.0


def test_new_parameters_are_validated():
    with pytest.raises(ParameterError, match="threshold_speed"):
        SimulationParams(restitution="threshold")
    with pytest.raises(ParameterError, match="wall_temperature"):
        SimulationParams(geometry="circle", heating="boundary", eta=0.8, wall_temperature=2.0)
    with pytest.raises(ParameterError, match="eta = 1"):
        SimulationParams(geometry="circle", heating="boundary", eta=1.0)
    SimulationParams(geometry="circle", heating="boundary", eta=1.0, wall_kick="thermal")
