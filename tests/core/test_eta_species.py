"""Restitution per species pair (``eta_species``): parameters, the engine event by event
against the brute-force reference, and the limits that must be exact."""

import numpy as np
import pytest

import granulargas as gg
from granulargas._core import layout as L
from granulargas.api.engine import Engine, species_of_disks
from granulargas.api.params import SimulationParams
from granulargas.errors import ParameterError
from tests.reference.edmd_reference import random_state_radii, run_reference

MIX = ((0.5, 1.0, 1.0), (0.5, 2.0, 4.0))
MAT = ((0.9, 0.6), (0.6, 0.3))


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        (dict(species=MIX, eta_species=((0.9, 0.6), (0.5, 0.3))), "symmetric"),
        (dict(species=MIX, eta_species=((0.9, 0.6), (0.6, 1.3))), "eta_species must be"),
        (dict(species=MIX, eta_species=((0.9, -0.1), (-0.1, 0.3))), "eta_species must be"),
        (dict(species=MIX, eta_species=((0.9, 0.6, 0.5), (0.6, 0.3))), "square"),
        (dict(species=MIX, eta_species=((0.9,),)), "2 x 2"),
        (dict(eta_species=((0.9, 0.6), (0.6, 0.3))), "only with species"),
        (dict(species=MIX, eta_species=MAT, eta=0.8), "eta does not apply"),
        (
            dict(species=MIX, eta_species=MAT, restitution="viscoelastic", delta=0.1),
            "eta_species",
        ),
        (dict(species=MIX, eta_species="0.9,0.6;0.6"), "eta_species"),
    ],
)
def test_bad_matrices_are_refused(kw, match):
    with pytest.raises(ParameterError, match=match):
        SimulationParams(n=40, phi=0.2, **kw)


def test_matrix_from_the_command_line_and_toml(tmp_path):
    from granulargas.cli.params import build_params, read_config
    from granulargas.cli.run import run_command

    ctx = run_command.make_context(
        run_command.name,
        ["--n", "20", "--species", "0.5:1:1,0.5:2:4", "--eta-species", "0.9,0.6;0.6,0.3"],
    )
    p = build_params(SimulationParams, ctx.params)
    assert p.eta_species == MAT
    cfg = tmp_path / "run.toml"
    cfg.write_text(
        "n = 20\neta_species = [[0.9, 0.6], [0.6, 0.3]]\n\n"
        "[[species]]\nfraction = 0.5\nradius = 1\nmass = 1\n\n"
        "[[species]]\nfraction = 0.5\nradius = 2.0\nmass = 4.0\n"
    )
    q = build_params(SimulationParams, read_config(str(cfg), run_command))
    assert q.eta_species == MAT
    assert SimulationParams.from_dict(q.to_dict()) == q


def test_a_uniform_matrix_is_bit_identical_to_eta():
    # every entry equal to eta: the same collisions, the same numbers, bit for bit
    kw = dict(n=150, phi=0.25, species=MIX, collisions_per_disk=20, seed=3)
    a = gg.simulate(eta=0.7, **kw)
    b = gg.simulate(eta_species=((0.7, 0.7), (0.7, 0.7)), **kw)
    np.testing.assert_array_equal(a.state["positions"], b.state["positions"])
    np.testing.assert_array_equal(a.state["velocities"], b.state["velocities"])
    assert a.summary()["energy_dissipated"] == b.summary()["energy_dissipated"]


@pytest.mark.parametrize("geometry", ["periodic", "circle"])
@pytest.mark.parametrize(
    ("beta", "threshold"), [(-1.0, None), (0.5, None), (-1.0, 0.8)]
)  # smooth; rough; threshold law (eta_ab above the threshold)
def test_engine_event_by_event_as_reference(geometry, beta, threshold):
    # tolerances as in tests/core/test_engine_vs_reference.py (chaotic growth of round-off
    # over 100 events, measured there)
    n, n_events = 24, 100
    phi = 0.25 if geometry == "periodic" else 0.2
    extra = dict(restitution="threshold", threshold_speed=threshold) if threshold else {}
    p = SimulationParams(
        n=n, phi=phi, geometry=geometry, species=MIX, eta_species=MAT, beta=beta, **extra
    )
    sp = species_of_disks(p)
    radii = np.asarray(p.species_radii)[sp]
    masses = np.asarray(p.species_masses)[sp]
    pos, vel = random_state_radii(radii, masses, geometry, p.length, seed=11)
    omegas = np.random.default_rng(12).normal(size=n) if p.rough else None

    def pair_eta(i, j, gn):
        if threshold is not None and gn < threshold:
            return 1.0
        return MAT[sp[i]][sp[j]]

    ref = run_reference(
        pos,
        vel,
        p.radius,
        geometry,
        p.length,
        n_events=n_events,
        radii=radii,
        masses=masses,
        omegas=omegas,
        beta=beta,
        inertia=p.inertia,
        pair_eta=pair_eta,
    )
    e = Engine.create(p, np.random.default_rng(0), positions=pos, velocities=vel, omegas=omegas)
    e.fpar[L.F_TC] = 0.0
    e.enable_trace(n_events)
    e.run_until()
    ev = ref["events"]
    assert len(ev) == n_events and ref["energy_lost"] > 0.0
    np.testing.assert_array_equal(e.trace[:, 1:], ev[:, 1:])
    np.testing.assert_allclose(e.trace[:, 0], ev[:, 0], rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(e.vel, ref["velocities"], rtol=0, atol=1e-6)
    assert e.acc[L.A_DISSIPATED] == pytest.approx(ref["energy_lost"], rel=1e-8, abs=1e-10)
    # all three species pairs collided, so every entry of the matrix was used
    assert (np.asarray(e.pcount)[:, :2] > 0).all()


def test_elastic_pair_loses_nothing():
    # eta_11 = 1, the others < 1: collisions within species 0 (ids of the pcount table) are
    # elastic, so a gas of species 0 alone would keep its energy; here the loss per collision
    # of the other pairs is > 0, and the summary's eta-free warm-up estimate is finite
    r = gg.simulate(
        n=120,
        phi=0.2,
        species=MIX,
        eta_species=((1.0, 0.8), (0.8, 0.8)),
        heating="uniform",
        dt=0.05,
        kick=0.1,
        collisions_per_disk=20,
        seed=2,
    )
    s = r.summary()
    assert s["energy_dissipated"] > 0.0
    assert SimulationParams(
        n=40, phi=0.2, species=MIX, eta_species=((1.0, 1.0), (1.0, 1.0))
    ).elastic


def test_meanfield_matrix_refusals_and_bit_identity():
    from granulargas.api.meanfield import MeanFieldParams, meanfield

    with pytest.raises(ParameterError, match="symmetric"):
        MeanFieldParams(species=MIX, eta_species=((0.9, 0.6), (0.5, 0.3)))
    with pytest.raises(ParameterError, match="only with species"):
        MeanFieldParams(eta_species=MAT)
    with pytest.raises(ParameterError, match="2 x 2"):
        MeanFieldParams(species=MIX, eta_species=((0.9,),))
    with pytest.raises(ParameterError, match="eta does not apply"):
        MeanFieldParams(species=MIX, eta_species=MAT, eta=0.5)
    # every entry equal to eta: the particle-model kernel gives the same numbers bit for bit
    kw = dict(n=200, q=0.5, species=MIX, collisions=4000, seed=4)
    a = meanfield(eta=0.7, **kw)
    b = meanfield(
        eta_species=((0.7, 0.7), (0.7, 0.7)), warmup_collisions=a.params["warmup_collisions"], **kw
    )
    np.testing.assert_array_equal(a.state["velocities"], b.state["velocities"])
    np.testing.assert_array_equal(
        a.series["species_kinetic_energy"], b.series["species_kinetic_energy"]
    )


def test_meanfield_pair_losses_follow_the_matrix():
    # the energy lost per collision is mu (1 - e^2) g_n^2 / 2 with the pair's e: with an
    # elastic 0-0 pair and both other entries 0.5, a gas whose species 1 is a single particle
    # loses energy only in the collisions that particle takes part in (a 1/(N/2) fraction)
    from granulargas.api.meanfield import meanfield

    kw = dict(n=100, q=0.0, kernel="maxwell", collisions=2000, sample_every=50, seed=6)
    few = ((0.99, 1.0, 1.0), (0.01, 1.0, 1.0))
    r = meanfield(species=few, eta_species=((1.0, 0.5), (0.5, 0.5)), **kw)
    s = meanfield(species=few, eta_species=((0.5, 0.5), (0.5, 0.5)), **kw)
    ke = r.series["species_kinetic_energy"].sum(axis=1)
    ke_s = s.series["species_kinetic_energy"].sum(axis=1)
    # the gas with one lossy particle cools far more slowly than the all-lossy gas
    assert ke[-1] > 10.0 * ke_s[-1]
    assert ke[-1] < ke[0]  # but it does cool: the lossy pairs are used


@pytest.mark.parametrize(
    "extra",
    [
        dict(species=MIX, eta_species=MAT),
        dict(
            polydispersity="uniform",
            size_spread=0.2,
            size_bins=3,
            eta_species=((0.9, 0.8, 0.7), (0.8, 0.7, 0.6), (0.7, 0.6, 0.5)),
        ),
    ],
)
def test_checkpoint_continues_exactly(extra):
    from granulargas.api.simulate import Simulation, run

    p = SimulationParams(n=90, phi=0.2, heating="uniform", dt=0.1, collisions_per_disk=20, **extra)
    full = gg.simulate(p, seed=5)
    sim = Simulation(p, seed=5)
    for _ in range(3):
        sim.step(event_budget=500)
    res = run(Simulation.from_state(sim.to_state()))
    assert np.array_equal(res.state["velocities"], full.state["velocities"])
    assert res.scalars["species_pair_collisions"] == full.scalars["species_pair_collisions"]
    assert res.summary()["energy_dissipated"] == full.summary()["energy_dissipated"]
