"""The fast engine against the brute-force NumPy reference, event by event.

Hard-disk dynamics is chaotic: round-off differences grow by a factor of order (mean free
path / diameter) per collision, so the exact comparison is limited to a few hundred events on
small systems; longer runs are compared statistically elsewhere. Measured here (N = 30,
phi = 0.25): event-time differences start at 1e-15 and grow about tenfold every 25 events, so
after 150 events they are near 1e-10, which sets the tolerances below.
"""

import numpy as np
import pytest

from granulargas._core import engine as _eng
from granulargas._core import layout as L
from granulargas._core.rng import normal_pair, seed_state
from granulargas.api.engine import Engine, species_of_disks
from granulargas.api.params import SimulationParams
from tests.reference.edmd_reference import random_state, random_state_radii, run_reference

N_EVENTS = 150


def _engine_trace(params, pos, vel, tc, n_events):
    e = Engine.create(params, np.random.default_rng(0), positions=pos, velocities=vel)
    e.fpar[L.F_TC] = tc
    e.enable_trace(n_events)
    e.run_until()  # returns when the trace buffer is full
    return e


@pytest.mark.parametrize("geometry", ["periodic", "circle"])
@pytest.mark.parametrize("eta,tc", [(1.0, 0.0), (0.7, 0.0), (0.5, 0.05)])
def test_same_events_and_state_as_reference(geometry, eta, tc):
    n = 30
    phi = 0.25 if geometry == "periodic" else 0.2
    params = SimulationParams(n=n, phi=phi, eta=eta, geometry=geometry)
    pos, vel = random_state(n, params.radius, geometry, params.length, seed=7)
    ref = run_reference(
        pos, vel, params.radius, geometry, params.length, eta=eta, tc=tc, n_events=N_EVENTS
    )
    e = _engine_trace(params, pos, vel, tc, N_EVENTS)
    ev = ref["events"]
    assert len(ev) == N_EVENTS
    np.testing.assert_array_equal(e.trace[:, 1:], ev[:, 1:])  # same kinds and partners
    np.testing.assert_allclose(e.trace[:, 0], ev[:, 0], rtol=1e-8, atol=1e-12)
    # final state at the last event's time
    np.testing.assert_allclose(e.vel, ref["velocities"], rtol=0, atol=1e-6)
    assert e.counter(L.C_TC) == ref["tc_events"]
    pos_now = e.positions()
    d = pos_now - ref["positions"]
    if geometry == "periodic":
        d -= params.length * np.round(d / params.length)
    assert np.max(np.abs(d)) < 1e-6
    assert e.acc[L.A_DISSIPATED] == pytest.approx(ref["energy_lost"], rel=1e-8, abs=1e-12)


def test_tc_model_fires_and_matches_reference():
    n = 30
    params = SimulationParams(n=n, phi=0.3, eta=0.3)
    pos, vel = random_state(n, params.radius, "periodic", params.length, seed=3)
    tc = 2.0  # long enough that re-collisions fall inside it
    ref = run_reference(
        pos, vel, params.radius, "periodic", params.length, eta=0.3, tc=tc, n_events=150
    )
    e = _engine_trace(params, pos, vel, tc, 150)
    assert ref["tc_events"] > 0
    assert e.counter(L.C_TC) == ref["tc_events"]
    np.testing.assert_array_equal(e.trace[:, 2:], ref["events"][:, 2:])


def test_boundary_heating_matches_reference_with_the_same_kicks():
    """Wall hits with half-normal inward kicks, drawn from the same stream in both codes."""
    n, kick, eta = 30, 0.7, 0.6
    params = SimulationParams(
        n=n, phi=0.2, eta=eta, geometry="circle", heating="boundary", kick=kick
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
        n_events=N_EVENTS,
        wall_kick=lambda i, n_hat: kick * abs(stream.standard_normal()),
    )
    e = Engine.create(params, np.random.default_rng(1), positions=pos, velocities=vel)
    e.fpar[L.F_TC] = 0.0
    e.enable_trace(N_EVENTS)
    e.run_until()
    ev = ref["events"]
    assert np.count_nonzero(ev[:, 1] == 1) > 10  # the comparison does exercise the wall
    np.testing.assert_array_equal(e.trace[:, 1:], ev[:, 1:])
    np.testing.assert_allclose(e.trace[:, 0], ev[:, 0], rtol=1e-8, atol=1e-12)
    assert e.acc[L.A_INJECTED] == pytest.approx(ref["energy_injected"], rel=1e-8)


@pytest.mark.parametrize("fraction", [1.0, 0.2])
def test_heating_step_shortcut_equals_rebuilding_every_prediction(fraction):
    """Uniform heating in the kernel (half-shell, horizon-limited prediction after a step that
    kicks every disk; per-disk prediction for a subset) against the plain engine with the same
    kicks applied from outside and every prediction rebuilt from scratch after each step."""
    n, dt, kick, eta, n_events = 30, 0.05, 0.5, 0.8, 150
    params = SimulationParams(
        n=n, phi=0.25, eta=eta, heating="uniform", dt=dt, kick=kick, fraction=fraction
    )
    k_heat = params.heated_per_step
    pos, vel = random_state(n, params.radius, "periodic", params.length, seed=2)
    fast = _engine_trace(params, pos, vel, 0.0, n_events)
    plain = Engine.create(
        params.replace(heating="none", dt=None, fraction=1.0, kick=1.0),
        np.random.default_rng(0),
        positions=pos,
        velocities=vel,
    )
    plain.fpar[L.F_TC] = 0.0
    plain.enable_trace(n_events + 1)
    rng = np.random.default_rng(0)  # the stream the fast engine's kicks came from
    # kicking every disk, the kernel draws from its own generator, seeded from that stream
    # (positions and velocities are given, so it is the first thing drawn)
    own = seed_state(np.random.default_rng(0)) if k_heat == n else None
    perm = np.arange(n)
    t_heat = dt
    while plain.counter(L.C_TRACE) < n_events:
        if plain.advance(t_stop=t_heat, event_budget=10**9) == L.S_TRACE_FULL:
            break
        plain.pf[:, 0:2] = plain.positions()  # every disk to t_heat (periodic wrap is harmless)
        if k_heat < n:  # the kernel's partial Fisher-Yates
            for a in range(k_heat):
                b = a + int(rng.random() * (n - a))
                perm[a], perm[b] = perm[b], perm[a]
        kicks = np.empty((k_heat, 2))
        for a in range(k_heat):
            if own is None:
                kicks[a, 0] = kick * rng.standard_normal()
                kicks[a, 1] = kick * rng.standard_normal()
            else:
                zx, zy = normal_pair(own)
                kicks[a] = kick * zx, kick * zy
        mean = [0.0, 0.0]
        for a in range(k_heat):  # summed in the kernel's order, for bit-equal kicks
            mean[0] += kicks[a, 0]
            mean[1] += kicks[a, 1]
        for a in range(k_heat):
            plain.pf[perm[a], L.PF_VX] += kicks[a, 0] - mean[0] / k_heat
            plain.pf[perm[a], L.PF_VY] += kicks[a, 1] - mean[1] / k_heat
        plain.acc[L.A_TIME] = t_heat
        _eng.build(
            plain.pf,
            plain.pi,
            plain.head,
            plain.ev_t,
            plain.qtime,
            plain.qwho,
            plain.fpar,
            plain.ipar,
            plain.acc,
        )
        t_heat = t_heat + dt
    assert fast.counter(L.C_HEAT_STEPS) > 20  # many heating steps inside the compared events
    np.testing.assert_array_equal(fast.trace[:n_events, 1:], plain.trace[:n_events, 1:])
    np.testing.assert_allclose(fast.trace[:n_events, 0], plain.trace[:n_events, 0], rtol=1e-8)


MIXTURE = ((0.5, 1.0, 1.0), (0.5, 2.0, 4.0))  # size ratio 1:2, mass ratio 1:4
# Measured (N = 24): relative event-time differences up to 1e-11 after 100 events, but the
# elastic periodic mixture reaches 1e-7 by event 150 (its large disks amplify round-off
# faster), so 100 events are compared.
N_PARTICLE_EVENTS = 100


def _particle_case(geometry, eta, beta, species, wall_beta=-1.0, seed=5, n=24):
    phi = 0.25 if geometry == "periodic" else 0.2
    params = SimulationParams(
        n=n, phi=phi, eta=eta, geometry=geometry, species=species, beta=beta, wall_beta=wall_beta
    )
    sp = species_of_disks(params)
    radii = np.asarray(params.species_radii)[sp]
    masses = np.asarray(params.species_masses)[sp]
    pos, vel = random_state_radii(radii, masses, geometry, params.length, seed=seed)
    omegas = np.random.default_rng(seed + 1).normal(size=n) if params.rough else None
    return params, radii, masses, pos, vel, omegas


@pytest.mark.parametrize("geometry", ["periodic", "circle"])
@pytest.mark.parametrize(
    "eta,beta,species,wall_beta",
    [
        (1.0, -1.0, MIXTURE, -1.0),  # binary mixture, elastic
        (0.7, -1.0, MIXTURE, -1.0),  # binary mixture, inelastic
        (0.8, -0.5, None, -1.0),  # rough disks
        (1.0, 0.0, None, -1.0),
        (1.0, 1.0, None, -1.0),  # perfectly rough and elastic: energy conserved
        (0.9, 0.5, MIXTURE, 0.3),  # rough mixture; rough wall in the circle
    ],
)
def test_mixtures_and_rough_disks_event_by_event_as_reference(
    geometry, eta, beta, species, wall_beta
):
    if geometry == "periodic" and wall_beta != -1.0:
        wall_beta = -1.0
    params, radii, masses, pos, vel, omegas = _particle_case(
        geometry, eta, beta, species, wall_beta
    )
    ref = run_reference(
        pos,
        vel,
        params.radius,
        geometry,
        params.length,
        eta=eta,
        n_events=N_PARTICLE_EVENTS,
        radii=radii,
        masses=masses,
        omegas=omegas,
        beta=beta,
        wall_beta=wall_beta,
        inertia=params.inertia,
    )
    e = Engine.create(
        params, np.random.default_rng(0), positions=pos, velocities=vel, omegas=omegas
    )
    e.fpar[L.F_TC] = 0.0
    e.enable_trace(N_PARTICLE_EVENTS)
    e0 = e.kinetic_energy(com_frame=False) + e.rotational_energy()
    e.run_until()
    ev = ref["events"]
    assert len(ev) == N_PARTICLE_EVENTS
    if geometry == "circle":
        assert np.count_nonzero(ev[:, 1] == 1) > 5  # the wall is exercised
    np.testing.assert_array_equal(e.trace[:, 1:], ev[:, 1:])
    np.testing.assert_allclose(e.trace[:, 0], ev[:, 0], rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(e.vel, ref["velocities"], rtol=0, atol=1e-6)
    np.testing.assert_allclose(e.omega, ref["omegas"], rtol=0, atol=1e-6)
    d = e.positions() - ref["positions"]
    if geometry == "periodic":
        d -= params.length * np.round(d / params.length)
    assert np.max(np.abs(d)) < 1e-6
    assert e.acc[L.A_DISSIPATED] == pytest.approx(ref["energy_lost"], rel=1e-8, abs=1e-10)
    # bookkeeping: translational + rotational + dissipated is the initial energy to round-off
    e1 = e.kinetic_energy(com_frame=False) + e.rotational_energy()
    assert e1 + e.acc[L.A_DISSIPATED] == pytest.approx(e0, rel=1e-12)
    assert e.acc[L.A_KE] == pytest.approx(e.kinetic_energy(com_frame=False), rel=1e-12)
    assert e.acc[L.A_ROT] == pytest.approx(e.rotational_energy(), rel=1e-12, abs=1e-12)
    if eta == 1.0 and beta in (-1.0, 1.0) and wall_beta in (-1.0, 1.0):
        assert abs(e.acc[L.A_DISSIPATED]) < 1e-12 * e0
    # the counts per species pair add up to the collisions (pcount is symmetric)
    pc = e.pcount[:, : e.spec.shape[0]]
    assert np.array_equal(pc, pc.T)
    assert np.trace(pc) + np.triu(pc, 1).sum() == ref["collisions"]
    assert e.min_gap() > -1e-9
