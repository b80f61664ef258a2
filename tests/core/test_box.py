"""The box with walls per side and gravity: exact limits, robustness, bookkeeping, parameters."""

import math

import numpy as np
import pytest

from granulargas._core import layout as L
from granulargas._core.collision import reach_time
from granulargas.api.engine import Engine
from granulargas.api.params import SimulationParams
from granulargas.errors import ParameterError, StallError


def _engine(pos, vel, seed=0, **kw):
    p = SimulationParams(n=len(pos), geometry="box", **kw)
    return Engine.create(p, np.random.default_rng(seed), positions=pos, velocities=vel)


def _wall_times(e, disk):
    tr = e.trace[: e.counter(L.C_TRACE)]
    return tr[(tr[:, 1] == L.KIND_WALL) & (tr[:, 2] == disk), 0]


def test_ball_bouncing_on_an_elastic_floor_has_the_exact_period():
    """Dropped from rest at height h above contact: hits at sqrt(2h/g) (1 + 2k), to round-off."""
    g = 1.3
    pos = np.array([[10.0, 5.0], [30.0, 1.0 + 2.5]])
    vel = np.array([[0.0, 0.0], [0.0, 0.7]])
    e = _engine(pos, vel, box=(40.0, 30.0), gravity=(0.0, -g))
    e.enable_trace(400)
    e.run_until()
    t0 = _wall_times(e, 0)
    k = np.arange(len(t0))
    h = 5.0 - 1.0
    np.testing.assert_allclose(t0, math.sqrt(2 * h / g) * (1 + 2 * k), rtol=1e-12)
    assert len(t0) > 150
    # the other one starts upward from 2.5 above contact at 0.7: its first fall ends at the
    # positive root of 2.5 + 0.7 t - g t^2 / 2 = 0, then bounces with period 2 u / g
    t1 = _wall_times(e, 1)
    first = (0.7 + math.sqrt(0.7**2 + 2 * g * 2.5)) / g
    u = math.sqrt(0.7**2 + 2 * g * 2.5)
    np.testing.assert_allclose(t1, first + 2 * u / g * np.arange(len(t1)), rtol=1e-11)
    # never below the floor, never above the drop height
    assert e.positions()[:, 1].min() >= 1.0


def test_reach_time_exact_roots_and_edge_cases():
    # toward the plane with acceleration: root of d = u t + a t^2 / 2
    d, u, a = 2.0, 1.0, 0.5
    t = reach_time(d, u, a)
    assert d - u * t - 0.5 * a * t * t == pytest.approx(0.0, abs=1e-15)
    # moving away but pulled back: comes back through the plane after turning round
    assert reach_time(0.0, -1.0, 2.0) == pytest.approx(1.0, rel=1e-15)
    # a hair past the plane, moving away, pulled back: the return, not the round-off crossing
    assert reach_time(-1e-17, -1.0, 2.0) == pytest.approx(1.0, rel=1e-12)
    # never reaches it
    assert reach_time(1.0, 0.5, -1.0) == math.inf
    assert reach_time(1.0, -0.5, 0.0) == math.inf
    # on or past the plane and moving into it: now
    assert reach_time(0.0, 1.0, 0.0) == 0.0
    assert reach_time(-1e-16, 1.0, -1.0) == 0.0
    # at rest on the plane, pushed into it: now (a floor under gravity)
    assert reach_time(0.0, 0.0, 1.0) == 0.0
    # tiny speeds: no cancellation, the root stays positive and accurate
    t = reach_time(1e-20, 1e-9, -1.0)
    assert t > 0 and 1e-20 - 1e-9 * t + 0.5 * t * t == pytest.approx(0.0, abs=1e-33)
    assert reach_time(1e-12, 1e-9, -1.0) == math.inf  # turns back before the plane


@pytest.mark.parametrize("d", [-1.0, -1e-16, 0.0, 1e-16, 1.0, 1e300])
@pytest.mark.parametrize("u", [-2.0, -1e-300, -0.0, 0.0])
def test_reach_time_moving_away_and_pulled_away_is_never(d, u):
    # answered before the square root (issue 12, eleventh pass): the distance still to go,
    # d - u t - a t^2 / 2, only grows, so the plane is never reached moving toward it (past
    # it, d < 0, the coordinate comes back through it moving away)
    for a in (-1e-300, -0.2, -5.0):
        assert reach_time(d, u, a) == math.inf


def test_disk_at_rest_on_an_elastic_floor_is_reported_as_a_stall_not_a_hang():
    pos = np.array([[10.0, 1.0], [30.0, 10.0]])
    vel = np.zeros((2, 2))
    e = _engine(pos, vel, box=(40.0, 30.0), gravity=(0.0, -1.0))
    with pytest.raises(StallError, match="inelastic collapse"):
        e.run_until(t_stop=100.0)


def test_ball_on_an_inelastic_floor_collapses_and_the_stall_is_reported():
    """Bounces lose speed geometrically: infinitely many in finite time (collapse at a wall)."""
    pos = np.array([[10.0, 5.0], [30.0, 10.0]])
    vel = np.zeros((2, 2))
    e = _engine(
        pos,
        vel,
        box=(40.0, 30.0),
        gravity=(0.0, -1.0),
        walls="bottom=inelastic",
        wall_eta=0.5,
        eta=0.9,
    )
    with pytest.raises(StallError):
        e.run_until(t_stop=1e6)
    # the collapse time: drop sqrt(2 h / g), then bounces summing to 2 u e / (g (1 - e))
    u0 = math.sqrt(2 * 4.0)
    t_collapse = u0 + 2 * u0 * 0.5 / (1 - 0.5)
    assert e.time == pytest.approx(t_collapse, rel=1e-6)


@pytest.mark.parametrize("kind", ["thermal", "kick"])
def test_a_driving_floor_keeps_a_resting_disk_alive(kind):
    pos = np.array([[10.0, 1.0], [30.0, 1.0]])
    vel = np.zeros((2, 2))
    e = _engine(
        pos,
        vel,
        box=(40.0, 30.0),
        gravity=(0.0, -1.0),
        walls=f"bottom={kind},top=inelastic",
        eta=0.9,
    )
    e.run_until(t_stop=200.0)
    assert e.time == 200.0
    assert e.counter(L.C_SIDE_HITS + L.SIDE_BOTTOM) > 20
    assert e.positions()[:, 1].min() >= 1.0


CASES = {
    "thermal-floor-periodic-x": dict(
        walls="x=periodic,bottom=thermal,top=inelastic", gravity=(0.0, -0.3), eta=0.8
    ),
    "kick-floor-oblique": dict(
        # gravity toward the left side, a thermal one: a disk pressed against a side that gives
        # no energy (elastic, inelastic) by gravity and inelastic collisions collapses there
        walls="left=thermal,right=inelastic,bottom=kick,top=elastic",
        gravity=(-0.2, -0.5),
        eta=0.7,
        kick=1.0,
        wall_kick="fixed",
    ),
    "kick-floor-thermal-ceiling": dict(
        walls="x=periodic,bottom=kick,top=thermal", gravity=(0.0, -0.2), eta=0.9
    ),
}


@pytest.mark.parametrize("name", list(CASES))
def test_long_run_no_overlap_no_escape_and_energy_balance(name):
    p = SimulationParams(n=300, geometry="box", box=(80.0, 60.0), **CASES[name])
    e = Engine.create(p, np.random.default_rng(3))
    e0 = e.kinetic_energy(False) + e.potential_energy()
    for _ in range(10):
        e.advance(event_budget=20_000)
        pos = e.positions()
        assert e.min_gap() > -1e-9
        for axis, extent, side in ((0, p.length, "left"), (1, p.height, "bottom")):
            if p.sides[side] != "periodic":
                assert pos[:, axis].min() >= 1.0 - 1e-9
                assert pos[:, axis].max() <= extent - 1.0 + 1e-9
    assert e.counter(L.C_EVENTS) >= 200_000
    assert e.counter(L.C_WALL) > 1000 and e.counter(L.C_COLLISIONS) > 10_000
    # injected = dissipated + change of kinetic + potential energy, to round-off
    e1 = e.kinetic_energy(False) + e.potential_energy()
    inj, diss = e.acc[L.A_INJECTED], e.acc[L.A_DISSIPATED]
    scale = abs(inj) + abs(diss) + abs(e0)
    assert abs((e1 - e0) - (inj - diss)) < 1e-10 * scale
    # the per-side sums add up to the totals
    sides = e.acc[L.A_SIDE_INJ : L.A_SIDE_INJ + 4]
    kinds = [p.sides[s] for s in ("left", "right", "bottom", "top")]
    inelastic_loss = -sum(sides[k] for k in range(4) if kinds[k] == "inelastic")
    assert sum(sides[k] for k in range(4) if kinds[k] != "inelastic") == pytest.approx(
        inj, rel=1e-12, abs=1e-12
    )
    assert inelastic_loss <= diss + 1e-12


def test_c_o_m_temperature_is_exact_under_gravity():
    """The time-averaged c.o.m. temperature equals the average of the exact value at every
    event (it does not change in free flight under a uniform field)."""
    p = SimulationParams(
        n=50,
        geometry="box",
        box=(30.0, 40.0),
        walls="x=periodic,bottom=thermal",
        gravity=(0.0, -1.0),
        eta=0.9,
    )
    e = Engine.create(p, np.random.default_rng(1))
    e.run_until(t_stop=5.0)
    e.reset_energy_sums()
    t_start = e.time
    # sample the exact c.o.m. temperature densely in time (it is piecewise constant)
    ts = np.linspace(t_start, t_start + 20.0, 4001)[1:]
    values = []
    for t in ts:
        e.run_until(t_stop=t)
        values.append(e.temperature())
    assert e.mean_temperature() == pytest.approx(np.mean(values), rel=5e-3)


def test_box_parameters_are_checked():
    with pytest.raises(ParameterError, match="phi follows from n and box"):
        SimulationParams(geometry="box", box=(100.0, 100.0), phi=0.3)
    with pytest.raises(ParameterError, match="walls: side kind"):
        SimulationParams(geometry="box", walls="bottom=sticky")
    with pytest.raises(ParameterError, match="periodic is a pair"):
        SimulationParams(geometry="box", walls="left=periodic")
    with pytest.raises(ParameterError, match="given twice"):
        SimulationParams(geometry="box", walls="x=periodic,left=elastic")
    with pytest.raises(ParameterError, match="gravity applies only"):
        SimulationParams(gravity=(0.0, -1.0))
    with pytest.raises(ParameterError, match="heating='uniform' needs geometry='periodic'"):
        SimulationParams(geometry="box", heating="uniform", dt=0.1, eta=0.8)
    with pytest.raises(ParameterError, match="no steady state"):
        SimulationParams(geometry="box", walls="bottom=kick")
    with pytest.raises(ParameterError, match="band must"):
        SimulationParams(geometry="box", box=(50.0, 40.0), n=20, band=(10.0, 50.0))
    with pytest.raises(ParameterError, match="too small along y"):
        SimulationParams(geometry="box", box=(50.0, 1.5), n=2)
    with pytest.raises(ParameterError, match="wall_eta applies only"):
        SimulationParams(geometry="box", wall_eta=0.5)
    p = SimulationParams(geometry="box", walls={"x": "periodic", "bottom": "thermal"}, n=10)
    assert p.walls == "x=periodic,bottom=thermal,top=elastic"
    assert p.sides == {
        "left": "periodic",
        "right": "periodic",
        "bottom": "thermal",
        "top": "elastic",
    }
    assert SimulationParams.from_dict(p.to_dict()) == p
    q = SimulationParams(geometry="box", box=(40.0, 30.0), n=50, gravity=(0.0, -2.0))
    assert q.phi == pytest.approx(50 * math.pi / 1200.0)
    assert SimulationParams.from_dict(q.to_dict()) == q
    assert q.axis == "y" and q.replace(gravity=(3.0, -1.0)).axis == "x"


def test_dense_box_is_placed_without_overlap():
    p = SimulationParams(n=400, geometry="box", box=(40.0, 50.0), walls="x=periodic")
    assert p.phi > 0.6  # beyond random sequential addition: the lattice and melting
    e = Engine.create(p, np.random.default_rng(2))
    assert e.min_gap() > -1e-9
    y = e.positions()[:, 1]
    assert y.min() >= 1.0 - 1e-12 and y.max() <= 49.0 + 1e-12
