"""Conservation laws, geometry constraints, determinism and kinetic theory for the engine."""

import math

import numpy as np
import pytest

from granulargas._core import layout as L
from granulargas.api.engine import Engine, StallError, enskog_collision_rate
from granulargas.api.params import SimulationParams
from granulargas.errors import ParameterError


def _engine(seed=1, **kw):
    return Engine.create(SimulationParams(**kw), np.random.default_rng(seed))


def test_elastic_energy_conserved_over_a_million_collisions():
    e = _engine(n=1000, phi=0.2, eta=1.0)
    ke0 = e.kinetic_energy(com_frame=False)
    p0 = e.vel.sum(axis=0)
    e.run_until(collision_target=1_000_000)
    assert e.counter(L.C_COLLISIONS) == 1_000_000
    assert abs(e.kinetic_energy(com_frame=False) / ke0 - 1) < 1e-10
    # total momentum is conserved in the periodic box (starts at zero to round-off)
    assert np.max(np.abs(e.vel.sum(axis=0) - p0)) < 1e-9
    assert e.min_gap() > -1e-9


@pytest.mark.parametrize("geometry,phi", [("periodic", 0.4), ("circle", 0.3)])
def test_no_overlap_and_no_escape_over_long_inelastic_runs(geometry, phi):
    heating = "uniform" if geometry == "periodic" else "boundary"
    e = _engine(
        n=400,
        phi=phi,
        eta=0.6,
        geometry=geometry,
        heating=heating,
        dt=0.05 if heating == "uniform" else None,
        kick=0.3,
    )
    radius, box = e.params.radius, e.params.length
    for _ in range(40):
        e.run_until(collision_target=e.counter(L.C_COLLISIONS) + 5000)
        # a tiny tolerance for round-off, relative to the disk size
        assert e.min_gap() > -1e-9 * radius
        if geometry == "circle":
            assert e.max_radius() <= box - radius + 1e-12
    assert e.counter(L.C_COLLISIONS) >= 200_000


def test_energy_lost_equals_sum_of_collision_losses():
    e = _engine(n=500, phi=0.1, eta=0.8)
    ke0 = e.kinetic_energy(com_frame=False)
    e.run_until(collision_target=100_000)
    ke1 = e.kinetic_energy(com_frame=False)
    assert ke1 < 0.2 * ke0  # it cooled a lot
    assert ke0 - ke1 == pytest.approx(e.acc[L.A_DISSIPATED], rel=1e-11)
    assert np.max(np.abs(e.vel.sum(axis=0))) < 1e-9  # momentum still zero


@pytest.mark.parametrize("geometry,heating", [("periodic", "uniform"), ("circle", "boundary")])
def test_energy_bookkeeping_with_heating(geometry, heating):
    e = _engine(
        n=300,
        phi=0.1,
        eta=0.7,
        geometry=geometry,
        heating=heating,
        dt=0.2 if heating == "uniform" else None,
        kick=0.5,
    )
    ke0 = e.kinetic_energy(com_frame=False)
    e.run_until(collision_target=50_000)
    ke1 = e.kinetic_energy(com_frame=False)
    injected, lost = e.acc[L.A_INJECTED], e.acc[L.A_DISSIPATED]
    assert injected > 0 and lost > 0
    assert ke1 - ke0 == pytest.approx(injected - lost, abs=1e-9 * (injected + lost))
    if geometry == "periodic":  # kicks sum to zero: no drift of the box
        assert np.max(np.abs(e.vel.sum(axis=0))) < 1e-8


def test_same_seed_same_result_different_seed_different():
    runs = []
    for seed in (5, 5, 6):
        e = _engine(seed=seed, n=200, phi=0.1, eta=0.9, heating="uniform", dt=0.3)
        e.run_until(collision_target=20_000)
        runs.append((e.positions(), e.vel.copy(), e.time))
    assert np.array_equal(runs[0][0], runs[1][0]) and np.array_equal(runs[0][1], runs[1][1])
    assert runs[0][2] == runs[1][2]
    assert not np.array_equal(runs[0][1], runs[2][1])


def test_chunked_run_equals_one_call():
    a = _engine(n=200, phi=0.2, eta=0.8, heating="uniform", dt=0.1)
    b = _engine(n=200, phi=0.2, eta=0.8, heating="uniform", dt=0.1)
    a.run_until(collision_target=30_000)
    b.run_until(collision_target=30_000, event_budget=777)
    assert np.array_equal(a.vel, b.vel) and np.array_equal(a.pos, b.pos)


def test_state_roundtrip_continues_identically():
    a = _engine(n=150, phi=0.1, eta=0.8, geometry="circle", heating="boundary")
    a.run_until(collision_target=5000)
    b = Engine.from_state(a.params, a.to_state())
    a.run_until(collision_target=20_000)
    b.run_until(collision_target=20_000)
    assert np.array_equal(a.vel, b.vel) and a.time == b.time


def test_elastic_gas_matches_enskog_and_henderson():
    """Collision rate and pressure of elastic disks at phi = 0.1 against kinetic theory.

    Henderson's equation of state Z = 1 + 2 phi chi, chi = (1 - 7 phi/16)/(1 - phi)^2, is
    accurate to ~0.1 % at phi = 0.1, and so is the Enskog collision rate 2 sigma n chi
    sqrt(pi T) built on the same chi. The statistical error is estimated from 8 independent
    blocks of 50 000 collisions (the tolerance is 4 standard errors plus 0.3 % model error).
    """
    e = _engine(n=2000, phi=0.1, eta=1.0)
    e.run_until(collision_target=100_000)  # forget the initial state
    rates, zs = [], []
    p = e.params
    for _ in range(8):
        e.reset_energy_sums()
        c0, t0 = e.counter(L.C_COLLISIONS), e.time
        e.run_until(collision_target=c0 + 50_000)
        span = e.time - t0
        t_mean = e.mean_temperature()
        rates.append(2 * 50_000 / (p.n * span))
        zs.append(1 + e.acc[L.A_VIRIAL] / (2 * span * p.n * t_mean))
    chi = (1 - 7 * p.phi / 16) / (1 - p.phi) ** 2
    rate_theory = enskog_collision_rate(p.n / p.box_area, p.radius, p.phi, 1.0)
    for values, theory in ((rates, rate_theory), (zs, 1 + 2 * p.phi * chi)):
        mean = np.mean(values)
        err = np.std(values, ddof=1) / math.sqrt(len(values))
        assert abs(mean - theory) < 4 * err + 0.003 * theory, (mean, theory, err)


def test_circle_walls_are_elastic_and_counted():
    e = _engine(n=100, phi=0.05, geometry="circle", eta=1.0)
    ke0 = e.kinetic_energy(com_frame=False)
    e.run_until(collision_target=20_000)
    assert e.counter(L.C_WALL) > 1000
    assert e.kinetic_energy(com_frame=False) == pytest.approx(ke0, rel=1e-11)


def test_inelastic_collapse_is_detected_not_hung():
    """Without the TC model a dense, strongly inelastic cooling gas collapses."""
    e = _engine(n=400, phi=0.5, eta=0.05, tc=0.0)
    with pytest.raises(StallError, match="inelastic collapse"):
        e.run_until(collision_target=50_000_000)


def test_tc_model_prevents_the_collapse():
    e = _engine(n=400, phi=0.5, eta=0.05)
    e.run_until(collision_target=300_000)
    assert e.counter(L.C_TC) > 0


@pytest.mark.parametrize("geometry,phi", [("periodic", 0.7), ("circle", 0.6)])
def test_dense_systems_are_placed_on_a_melted_lattice(geometry, phi):
    e = _engine(n=300, phi=phi, geometry=geometry)
    assert e.min_gap() > -1e-9  # disks in contact after melting, to round-off
    if geometry == "circle":
        assert e.max_radius() <= e.params.length - e.params.radius
    # melted: the velocities were re-drawn, the temperature is the requested one
    assert e.temperature() == pytest.approx(1.0, rel=1e-12)
    e.run_until(collision_target=10_000)
    assert e.min_gap() > -1e-9


def test_placement_is_reproducible():
    a, b = _engine(seed=3, n=200, phi=0.3), _engine(seed=3, n=200, phi=0.3)
    assert np.array_equal(a.pos, b.pos)


def test_enable_trace_records_events_until_full_and_checks_capacity():
    p = SimulationParams(n=50, phi=0.2, eta=0.9)
    e = Engine.create(p, np.random.default_rng(4))
    with pytest.raises(ParameterError, match="capacity"):
        e.enable_trace(0)
    e.enable_trace(40)
    assert e.run_until() == L.S_TRACE_FULL
    assert e.counter(L.C_TRACE) == 40
    assert np.all(e.trace[:, 1] == L.KIND_PAIR)  # periodic box: pair events only
    assert np.all(e.trace[:, 2] < e.trace[:, 3])
    assert np.all(np.diff(e.trace[:, 0]) >= 0)
    assert e.counter(L.C_COLLISIONS) == 40
