"""Mixtures and rough disks: parameters, geometry, kicks, determinism, state, outputs."""

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

import granulargas as gg
from granulargas._core import layout as L
from granulargas._core.heating import uniform_kicks_mix
from granulargas._core.rng import seed_state
from granulargas.api.engine import Engine, species_of_disks
from granulargas.api.params import SimulationParams
from granulargas.api.simulate import Simulation, run
from granulargas.cli.main import cli
from granulargas.errors import ParameterError

BINARY = ((0.5, 1.0, 1.0), (0.5, 2.0, 4.0))


# -- parameters ------------------------------------------------------------------------------
def test_counts_by_largest_remainder():
    p = SimulationParams(n=10, species=((1 / 3, 1, 1), (1 / 3, 1.5, 2), (1 / 3, 2, 4)))
    assert p.species_counts == (4, 3, 3)  # 3.33 each: the one left over goes to the first
    p = SimulationParams(n=7, species=((0.25, 1, 1), (0.75, 2, 4)))
    assert p.species_counts == (2, 5)  # 1.75 and 5.25: the larger remainder wins
    assert sum(SimulationParams(n=101, species=BINARY).species_counts) == 101


@pytest.mark.parametrize(
    "kw,match",
    [
        (dict(species=((0.5, 1, 1), (0.6, 2, 4))), "sum to 1"),
        (dict(species=((0.5, 1, 1), (0.5, 0.0, 4))), "species"),
        (dict(species=((0.5, 1, 1), (0.5, 2, -1))), "species"),
        (dict(species=[{"fraction": 1.0, "radius": 1}]), "fraction, radius, mass"),
        (dict(n=10, species=((0.99, 1, 1), (0.01, 2, 4))), "at least one disk"),
        (dict(kick_scaling="momentum", heating="uniform", dt=0.1, eta=0.8), "species"),
        (dict(inertia=0.4), "inertia applies only to rough"),
        (dict(wall_beta=0.5), "wall_beta applies only with geometry='circle'"),
        (dict(beta=1.5), "beta must be in"),
        (dict(inertia=0.0, beta=0.5), "inertia must be in"),
    ],
)
def test_bad_particle_parameters_are_refused(kw, match):
    with pytest.raises(ParameterError, match=match):
        SimulationParams(**kw)


def test_species_accepts_records_dicts_and_species():
    a = SimulationParams(species=BINARY)
    b = SimulationParams(species=[{"fraction": 0.5, "radius": 1, "mass": 1}, [0.5, 2, 4]])
    c = SimulationParams(species=(gg.Species(0.5, 1, 1), gg.Species(0.5, 2, 4)))
    assert a == b == c
    assert SimulationParams.from_dict(json.loads(json.dumps(a.to_dict()))) == a


@pytest.mark.parametrize("geometry", ["periodic", "circle"])
def test_area_fraction_counts_every_disk(geometry):
    p = SimulationParams(n=101, phi=0.3, geometry=geometry, species=BINARY)
    e = Engine.create(p, np.random.default_rng(0))
    r = e.radii()
    area = math.pi * float(np.sum(r * r))
    assert area / p.box_area == pytest.approx(0.3, rel=1e-12)
    if geometry == "periodic":
        assert set(np.round(r, 12)) == {1.0, 2.0}  # the first species' radius is the unit
    else:
        assert r.max() / r.min() == pytest.approx(2.0)
    assert np.bincount(e.species_index()).tolist() == list(p.species_counts)
    # cells at least one largest diameter wide
    assert e.fpar[L.F_CELL_W] >= 2.0 * r.max()
    assert e.min_gap() > 0.0


def test_mixture_initial_velocities_are_at_the_temperature_with_zero_momentum():
    p = SimulationParams(n=400, phi=0.1, species=BINARY, temperature=2.0)
    e = Engine.create(p, np.random.default_rng(3))
    m = e.masses()
    assert np.abs((m[:, None] * e.vel).sum(axis=0)).max() < 1e-10
    assert e.kinetic_energy() == pytest.approx(400 * 2.0, rel=1e-12)
    # each species near the temperature: m <v^2>/2 has relative error ~ 1/sqrt(n_s) = 0.07
    assert np.allclose(e.species_temperatures(), 2.0, rtol=0.25)


# -- smooth limit and determinism --------------------------------------------------------------
def test_smooth_disks_have_no_spin_and_draw_no_numbers():
    p = SimulationParams(n=60, phi=0.2, eta=0.9)
    a = Engine.create(p, np.random.default_rng(5))
    b = Engine.create(p.replace(beta=-1.0, wall_beta=-1.0), np.random.default_rng(5))
    assert np.array_equal(a.pf, b.pf)
    assert not np.any(a.omega)
    a.run_until(collision_target=3000)
    assert not np.any(a.omega) and a.acc[L.A_ROT] == 0.0


def test_beta_minus_one_leaves_the_spin_of_a_mixture():
    p = SimulationParams(n=60, phi=0.2, eta=0.9, species=BINARY)
    e = Engine.create(p, np.random.default_rng(5), omegas=np.arange(60.0))
    e.run_until(collision_target=2000)
    assert np.array_equal(e.omega, np.arange(60.0))


def test_same_seed_same_trajectory_and_checkpoint_continues_exactly():
    p = SimulationParams(
        n=80,
        phi=0.2,
        eta=0.8,
        beta=0.3,
        species=BINARY,
        heating="uniform",
        dt=0.1,
        kick_scaling="momentum",
        collisions_per_disk=20,
        snapshots=2,
    )
    full = gg.simulate(p, seed=11)
    again = gg.simulate(p, seed=11)
    assert full.summary()["species"] == again.summary()["species"]
    assert np.array_equal(full.state["omega"], again.state["omega"])
    sim = Simulation(p, seed=11)
    for _ in range(3):
        sim.step(event_budget=500)
    resumed = Simulation.from_state(sim.to_state())
    res = run(resumed)
    assert np.array_equal(res.state["velocities"], full.state["velocities"])
    assert np.array_equal(res.state["omega"], full.state["omega"])
    assert res.scalars["species_pair_collisions"] == full.scalars["species_pair_collisions"]


# -- kicks -----------------------------------------------------------------------------------
@pytest.mark.parametrize("own_generator", [False, True])
@pytest.mark.parametrize("momentum", [0, 1])
def test_kicks_scale_with_the_mass_as_asked(momentum, own_generator):
    """From numpy's Generator and from the in-kernel one (the kicks of every disk)."""
    n, kick = 20000, 0.7
    pf = np.zeros((n, L.PF_COLS))
    pi = np.zeros((n, L.PI_COLS), dtype=np.int32)
    pi[n // 2 :, L.PI_SPECIES] = 1
    spec = np.array([[1.0, 1.0, 0.5, 0.0], [2.0, 4.0, 8.0, 0.0]])
    pcount = np.zeros((2, 3), dtype=np.int64)
    acc = np.zeros(L.A_COLS)
    idx = np.arange(n, dtype=np.int64)
    rng = np.random.default_rng(2)
    kick_rng = seed_state(rng) if own_generator else np.zeros(0, dtype=np.uint64)
    before = kick_rng.copy()
    uniform_kicks_mix(
        idx, n, 0.0, pf, pi, spec, pcount, np.zeros((n, 2)), kick, momentum, acc, rng, kick_rng
    )
    # the generator's state is carried on, so the next step draws new numbers
    assert own_generator == (kick_rng.size > 0 and not np.array_equal(kick_rng, before))
    dv = pf[:, L.PF_VX : L.PF_VY + 1]
    m = spec[pi[:, L.PI_SPECIES], L.SP_MASS]
    # the total momentum is unchanged, to round-off
    assert np.abs((m[:, None] * dv).sum(axis=0)).max() < 1e-9 * kick * n
    for s, mass in enumerate((1.0, 4.0)):
        var = float(np.var(dv[pi[:, L.PI_SPECIES] == s]))
        want = kick**2 / (mass**2 if momentum else 1.0)
        # 20000 Gaussian numbers per species: relative std of the variance sqrt(2/2e4) = 1 %
        assert var == pytest.approx(want, rel=0.04)
    assert pcount[:, 2].tolist() == [n // 2, n // 2]
    ke = 0.5 * float(np.sum(m[:, None] * dv**2))
    assert acc[L.A_INJECTED] == pytest.approx(ke, rel=1e-12)


# -- circle, walls ---------------------------------------------------------------------------
@pytest.mark.parametrize("wall_beta", [-1.0, 0.5])
def test_mixture_in_the_circle_never_escapes_or_overlaps(wall_beta):
    p = SimulationParams(
        n=150,
        phi=0.3,
        eta=0.8,
        geometry="circle",
        heating="boundary",
        species=BINARY,
        beta=0.0,
        wall_beta=wall_beta,
        collisions_per_disk=30,
    )
    sim = Simulation(p, seed=4)
    run(sim)
    e = sim.engine
    assert e.wall_clearance() > -1e-9
    assert e.min_gap() > -1e-9
    assert e.counter(L.C_WALL) > 100


# -- outputs ---------------------------------------------------------------------------------
def test_cli_summary_has_the_particle_keys(tmp_path):
    out = tmp_path / "mix.h5"
    res = CliRunner().invoke(
        cli,
        [
            "run",
            "--n", "80", "--phi", "0.2", "--species", "0.5:1:1,0.5:2:4", "--beta", "0.5",
            "--inertia", "0.4", "--collisions", "3000", "--seed", "2", "--json",
            "-o", str(out),
        ],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    s = json.loads(res.output.strip().splitlines()[-1])
    assert {"rotational_energy_final", "temperature_rotational", "species"} <= set(s)
    assert [row["n"] for row in s["species"]] == [40, 40]
    for row in s["species"]:
        assert {"n", "radius", "mass", "temperature", "temperature_final"} <= set(row)
    assert s["species"][1]["mass"] == 4.0
    loaded = gg.load(out)
    assert loaded.summary()["species"] == s["species"]
    assert loaded.state["omega"].shape == (80,)
    res = CliRunner().invoke(cli, ["analyze", str(out)])
    assert res.exit_code == 0, res.output
    assert "species[1].temperature" in res.output and "rotational_energy_final" in res.output


def test_gsd_has_types_masses_and_angular_momenta(tmp_path):
    from granulargas.io.gsd import read_gsd, write_gsd

    r = gg.simulate(n=60, phi=0.2, species=BINARY, beta=0.0, collisions=500, snapshots=2, seed=1)
    frames = read_gsd(write_gsd(r, tmp_path / "t.gsd"))
    assert len(frames) == 2
    f = frames[-1]
    assert f["types"] == ["disk0", "disk1"]
    sp = r.state["species"]
    assert np.array_equal(f["typeid"], sp)
    assert np.allclose(f["diameters"], 2.0 * r.state["radii"])
    assert np.allclose(f["mass"], r.state["masses"])
    assert np.allclose(f["angmom"][:, 3], 2.0 * r.state["inertias"] * r.state["omega"], rtol=1e-6)


def test_species_of_disks_is_in_input_order():
    p = SimulationParams(n=7, species=((0.25, 1, 1), (0.75, 2, 4)))
    assert species_of_disks(p).tolist() == [0, 0, 1, 1, 1, 1, 1]


def test_a_sweep_grid_over_species_and_beta():
    from granulargas.sweep.spec import SweepSpec

    mix = [{"fraction": 0.5, "radius": 1, "mass": 1}, {"fraction": 0.5, "radius": 2, "mass": 4}]
    spec = SweepSpec.from_dict(
        {
            "model": "edmd",
            "root_seed": 1,
            "fixed": {"n": 40},
            "grid": {"species": [mix, [[1.0, 1.0, 2.0]]], "beta": [-1.0, 0.5]},
        }
    )
    built = [
        SimulationParams(**{k: SimulationParams.PARAMS[k].convert(v) for k, v in t.params.items()})
        for t in spec.tasks()
    ]
    assert sorted((p.species_counts, p.beta) for p in built) == [
        ((20, 20), -1.0),
        ((20, 20), 0.5),
        ((40,), -1.0),
        ((40,), 0.5),
    ]


@pytest.mark.parametrize("species", [None, BINARY])
def test_half_shell_prediction_after_a_heating_step_equals_full_prediction(species):
    """predict_all_before (each pair once, horizon-limited) against predict for every disk."""
    from granulargas._core.cells import rebin
    from granulargas._core.events import new_sort_buffers, predict, predict_all_before

    p = SimulationParams(n=200, phi=0.3, species=species)
    e = Engine.create(p, np.random.default_rng(8))
    e.run_until(collision_target=2000)
    # every disk brought to now along its trajectory, then rebinned (as a heating step does)
    dt = e.time - e.pf[:, L.PF_TLOC]
    e.pf[:, L.PF_X : L.PF_Y + 1] += e.pf[:, L.PF_VX : L.PF_VY + 1] * dt[:, None]
    e.pf[:, L.PF_TLOC] = e.time
    rebin(e.pf, e.pi, e.head, e.fpar, e.ipar)
    horizon = e.time + 0.3
    half, full = e.pf.copy(), e.pf.copy()
    pi_half, pi_full = e.pi.copy(), e.pi.copy()
    sort_f, sort_i = new_sort_buffers(p.n, e.head.shape[0])
    predict_all_before(
        horizon, half, pi_half, e.head, e.ev_t.copy(), e.fpar, e.ipar, sort_f, sort_i
    )
    for i in range(p.n):
        predict(i, full, pi_full, e.head, e.ev_t.copy(), e.fpar, e.ipar)
    due = full[:, L.PF_CAND_T] < horizon
    assert due.sum() > 20  # many contacts inside the horizon are compared
    # the half shell tests each pair from one side: r_i - r_k instead of r_k - r_i, which
    # changes the last bit of some contact times
    np.testing.assert_allclose(half[due, L.PF_CAND_T], full[due, L.PF_CAND_T], rtol=1e-13)
    np.testing.assert_array_equal(pi_half[due, L.PI_CAND_P], pi_full[due, L.PI_CAND_P])
    assert np.all(half[~due, L.PF_CAND_T] >= horizon)
