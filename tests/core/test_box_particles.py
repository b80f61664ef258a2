"""Mixtures and rough disks in the box (walls per side, gravity, vibrating sides).

Event by event against the brute-force reference of tests/reference/box_reference.py (per-disk
radii, masses, spins; the collision from the generic impulse solve of
tests/reference/edmd_reference.collide_general, not the engine's closed form), then long runs:
no overlap, no escape, and the energy balance KE_tr + KE_rot + PE + dissipated - injected
constant to round-off. The tolerances of the event-by-event comparison are those of
tests/core/test_box_vs_reference.py: chaos multiplies round-off (1e-15) by about ten every 25
collisions, so after 100 events differences stay below 1e-9.
"""

import numpy as np
import pytest

from granulargas._core import layout as L
from granulargas._core import vibration as V
from granulargas.api.engine import Engine, species_of_disks
from granulargas.api.params import SimulationParams
from tests.reference.box_reference import random_box_state, run_box_reference

N_EVENTS = 100
MIX = [(0.5, 1.0, 1.0), (0.5, 1.5, 3.0)]

CASES = {
    "mixture-gravity-thermal-kick": dict(
        species=MIX,
        walls="left=elastic,right=kick,bottom=thermal,top=inelastic",
        gravity=(0.0, -1.0),
        eta=0.8,
        wall_eta=0.6,
        wall_temperature=2.0,
        kick=0.7,
    ),
    "mixture-periodic-x-oblique-gravity": dict(
        species=MIX, walls="x=periodic,bottom=kick,top=thermal", gravity=(0.3, -0.8), eta=0.9
    ),
    "rough-gravity-thermal-floor": dict(
        beta=0.4, walls="x=periodic,bottom=thermal,top=elastic", gravity=(0.0, -0.7), eta=0.85
    ),
    "rough-walls-mixture-gravity": dict(
        species=MIX,
        beta=0.5,
        wall_beta=0.2,
        walls="left=elastic,right=kick,bottom=inelastic,top=thermal",
        gravity=(0.0, -0.5),
        eta=0.9,
        wall_eta=0.8,
        kick=0.5,
    ),
    "rough-mixture-no-gravity": dict(
        species=MIX,
        beta=0.0,
        inertia=0.4,
        walls="left=inelastic,right=thermal,y=periodic",
        eta=0.9,
    ),
}


def _run(name, seed=7):
    kw = dict(CASES[name])
    p = SimulationParams(n=24, geometry="box", box=(24.0, 18.0), **kw)
    sides = p.sides
    sp = species_of_disks(p)
    radii = np.asarray(p.species_radii)[sp]
    masses = np.asarray(p.species_masses)[sp]
    inertia = p.inertia * masses * radii**2
    pos, vel = random_box_state(
        p.n,
        p.radius,
        p.length,
        p.height,
        sides["left"] == "periodic",
        sides["bottom"] == "periodic",
        seed=seed,
        radii=radii,
        masses=masses,
    )
    omega = None
    if p.rough:
        omega = np.random.default_rng(seed + 1).standard_normal(p.n) / np.sqrt(inertia)
    e = Engine.create(p, np.random.default_rng(seed), positions=pos, velocities=vel, omegas=omega)
    e.fpar[L.F_TC] = 0.0
    e.enable_trace(N_EVENTS)
    e.run_until()
    ref = run_box_reference(
        pos,
        vel,
        p.radius,
        p.length,
        p.height,
        sides,
        gravity=p.gravity,
        eta=p.eta,
        wall_eta=p.wall_eta,
        wall_temperature=p.wall_temperature,
        kick=p.kick,
        wall_kick=p.wall_kick,
        rng=np.random.default_rng(seed),
        n_events=N_EVENTS,
        radii=radii,
        masses=masses,
        omega=omega,
        inertia=inertia,
        beta=p.beta,
        wall_beta=p.wall_beta,
    )
    return p, e, ref


@pytest.mark.parametrize("name", list(CASES))
def test_box_particles_same_events_and_state_as_reference(name):
    p, e, ref = _run(name)
    ev = ref["events"]
    assert e.counter(L.C_TRACE) == N_EVENTS
    np.testing.assert_array_equal(e.trace[:, 1:], ev[:, 1:])  # same kinds and partners
    kinds = set(ev[:, 1].astype(int).tolist())
    assert kinds == {L.KIND_PAIR, L.KIND_WALL}  # both kinds tested
    np.testing.assert_allclose(e.trace[:, 0], ev[:, 0], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(e.velocities(), ref["velocities"], rtol=0, atol=1e-7)
    np.testing.assert_allclose(e.omega, ref["omega"], rtol=0, atol=1e-7)
    d = e.positions() - ref["positions"]
    for axis, extent, side in ((0, p.length, "left"), (1, p.height, "bottom")):
        if p.sides[side] == "periodic":
            d[:, axis] -= extent * np.round(d[:, axis] / extent)
    assert np.max(np.abs(d)) < 1e-7
    assert e.acc[L.A_DISSIPATED] == pytest.approx(ref["dissipated"], rel=1e-8, abs=1e-12)
    assert e.acc[L.A_INJECTED] == pytest.approx(ref["injected"], rel=1e-8, abs=1e-12)
    # the big disks do hit the sides (their own radius sets the gap)
    if p.species is not None:
        walls = e.trace[e.trace[:, 1] == L.KIND_WALL, 2].astype(int)
        assert np.any(species_of_disks(p)[walls] == 1)


def _energy(e):
    return e.kinetic_energy(False) + e.rotational_energy() + e.potential_energy()


def _check_inside(e, p, floor_extra=0.0):
    pos = e.positions()
    r = e.radii()
    assert e.min_gap() > -1e-9
    for axis, extent, side in ((0, p.length, "left"), (1, p.height, "bottom")):
        if p.sides[side] != "periodic":
            lo = floor_extra if axis == 1 else 0.0
            assert np.all(pos[:, axis] - r >= lo - 1e-9)
            assert np.all(pos[:, axis] + r <= extent + 1e-9)


LONG = {
    "mixture-thermal-floor": dict(
        species=[(0.7, 1.0, 1.0), (0.3, 2.0, 4.0)],
        walls="x=periodic,bottom=thermal,top=inelastic",
        gravity=(0.0, -0.3),
        eta=0.8,
    ),
    "rough-mixture-kick-floor-rough-sides": dict(
        species=[(0.5, 1.0, 1.0), (0.5, 1.4, 2.0)],
        beta=0.3,
        wall_beta=0.5,
        walls="left=elastic,right=elastic,bottom=kick,top=thermal",
        gravity=(0.0, -0.2),
        eta=0.9,
    ),
}


@pytest.mark.parametrize("name", list(LONG))
def test_box_particles_long_run_no_overlap_no_escape_energy_balance(name):
    p = SimulationParams(n=300, geometry="box", box=(90.0, 70.0), **LONG[name])
    e = Engine.create(p, np.random.default_rng(3))
    e0 = _energy(e)
    for _ in range(10):
        e.advance(event_budget=10_000)
        _check_inside(e, p)
    assert e.counter(L.C_EVENTS) >= 100_000
    assert e.counter(L.C_WALL) > 1000 and e.counter(L.C_COLLISIONS) > 10_000
    inj, diss = e.acc[L.A_INJECTED], e.acc[L.A_DISSIPATED]
    assert inj > 0 and diss > 0
    scale = abs(inj) + abs(diss) + abs(e0)
    assert abs((_energy(e) - e0) - (inj - diss)) < 1e-10 * scale
    # the kernel's running sums agree with the energies recomputed from the state
    assert e.acc[L.A_ROT] == pytest.approx(e.rotational_energy(), rel=1e-10, abs=1e-12)
    assert e.pcount[:, -1].sum() == e.counter(L.C_KICKS)  # kicks per species add up


def test_rough_mixture_on_a_vibrating_floor_energy_balance():
    p = SimulationParams(
        n=200,
        geometry="box",
        box=(70.0, 60.0),
        species=[(0.6, 1.0, 1.0), (0.4, 1.5, 2.5)],
        beta=0.5,
        walls="x=periodic,bottom=vibrating,top=elastic",
        gravity=(0.0, -0.5),
        amplitude=0.2,
        frequency=10.0,
        eta=0.7,
    )
    e = Engine.create(p, np.random.default_rng(5))
    e0 = _energy(e)
    for _ in range(10):
        e.advance(event_budget=10_000)
        zw, _ = V.wall_motion(e.time, p.amplitude, p.frequency, p.wall_phase, 0, p.rise)
        # the plate's mean plane is at y = A: every disk's bottom stays above the plate
        pos = e.positions()
        assert np.all(pos[:, 1] - e.radii() >= p.amplitude + zw - 1e-9)
        _check_inside(e, p)
    assert e.counter(L.C_EVENTS) >= 100_000
    assert e.counter(L.C_SIDE_HITS + L.SIDE_BOTTOM) > 300
    inj, diss = e.acc[L.A_INJECTED], e.acc[L.A_DISSIPATED]
    assert inj > 0 and diss > 0
    scale = abs(inj) + abs(diss) + abs(e0)
    assert abs((_energy(e) - e0) - (inj - diss)) < 1e-10 * scale
    # both species are kicked by the plate (per-species kick counts)
    assert e.pcount[1, -1] > 0 and e.pcount[0, -1] > 0


def test_box_mixture_placement_and_units():
    """Radii in units of the first species' radius; phi counts every disk; the cells are at
    least one largest diameter; positions are inside for each disk's own radius."""
    p = SimulationParams(
        n=200,
        geometry="box",
        box=(60.0, 50.0),
        species=[(0.5, 1.0, 1.0), (0.5, 2.0, 4.0)],
        walls="x=periodic",
    )
    assert p.species_radii == (1.0, 2.0)
    assert p.phi == pytest.approx(np.pi * (100 * 1.0 + 100 * 4.0) / (60.0 * 50.0), rel=1e-12)
    e = Engine.create(p, np.random.default_rng(1))
    assert e.fpar[L.F_CELL_W] >= 4.0 and e.fpar[L.F_CELL_WY] >= 4.0
    _check_inside(e, p)
    # the serpentine reordering keeps the species with their radius
    assert np.bincount(e.species_index()).tolist() == [100, 100]
    # potential energy is sum m_i g.r_i
    q = p.replace(gravity=(0.0, -0.5), walls="x=periodic,bottom=thermal")
    e = Engine.create(q, np.random.default_rng(1))
    y = e.positions()[:, 1]
    assert e.potential_energy() == pytest.approx(0.5 * float(np.sum(e.masses() * y)), rel=1e-12)


def test_box_mixture_summary_profiles_are_mass_and_area_weighted():
    """The profile of a mixture counts each disk's own area and mass: its area fraction
    averages to phi over equal bins (every disk is in a bin at every sampling instant), and
    its count-weighted temperature equals the species temperatures weighted by their numbers
    (both are means over the same sampling instants of m <v^2> / 2 in the mass-weighted c.o.m.
    frame): exact identities, to round-off."""
    import granulargas as gg

    p = gg.SimulationParams(
        n=120,
        geometry="box",
        box=(50.0, 50.0),
        species=[(0.5, 1.0, 1.0), (0.5, 1.5, 3.0)],
        beta=0.3,
        walls="x=periodic,bottom=thermal,top=elastic",
        gravity=(0.0, -0.3),
        eta=0.9,
        collisions_per_disk=10,
    )
    res = gg.simulate(p, seed=2)
    s = res.summary()
    af = np.asarray(s["profile_area_fraction"])
    assert np.mean(af) == pytest.approx(p.phi, rel=1e-12)
    prof = res.profiles
    counts = np.asarray(prof["counts"])
    t = np.asarray(prof["temperature"])
    ok = counts > 0
    t_prof = float(np.sum(counts[ok] * t[ok]) / np.sum(counts))
    sp = s["species"]
    t_sp = sum(x["n"] * x["temperature"] for x in sp) / p.n
    assert t_prof == pytest.approx(t_sp, rel=1e-10)


def test_box_wall_beta_is_refused_without_a_reflecting_side():
    from granulargas.errors import ParameterError

    with pytest.raises(ParameterError, match="wall_beta"):
        SimulationParams(
            geometry="box", box=(30.0, 30.0), walls="x=periodic,y=periodic", wall_beta=0.5
        )
    with pytest.raises(ParameterError, match="wall_beta"):
        SimulationParams(geometry="periodic", wall_beta=0.5)
    p = SimulationParams(geometry="box", box=(30.0, 30.0), wall_beta=0.5, n=20)
    assert p.rough
