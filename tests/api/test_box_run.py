"""A box run end to end: the names the acceptance check uses (API, TOML, CLI, JSON summary),
the profiles in the summary and the result file, per-side numbers, and resuming."""

import json
import math

import numpy as np
from click.testing import CliRunner

import granulargas as gg
from granulargas.cli.main import cli

BOX = dict(
    n=150,
    geometry="box",
    box=(60.0, 40.0),
    gravity=(0.0, -0.2),
    walls={"x": "periodic", "bottom": "thermal", "top": "elastic"},
    wall_temperature=1.0,
    eta=1.0,
    profile_bins=8,
    collisions_per_disk=60,
)


def test_box_summary_has_the_profiles_and_the_result_file_keeps_them(tmp_path):
    r = gg.simulate(seed=4, output=tmp_path / "box.h5", **BOX)
    s = r.summary()
    assert s["profile_axis"] == "y"
    centres = np.array(s["profile_centres"])
    np.testing.assert_allclose(centres, (np.arange(8) + 0.5) * 5.0)
    dens = np.array(s["profile_number_density"])
    # every disk is in some bin at every sampling instant: the density integrates to N
    assert math.isclose(np.sum(dens * 5.0 * 60.0), 150.0, rel_tol=1e-12)
    assert dens[0] > dens[-1]  # gravity
    assert len(s["profile_temperature"]) == 8
    assert s["wall_bottom_kind"] == "thermal" and s["wall_top_kind"] == "elastic"
    assert "wall_left_hits" not in s  # periodic sides have no wall
    assert s["q_thermal"] > 0 and s["q"] == s["q_thermal"]
    # momentum balance over the sampling phase: floor minus ceiling force = weight N g (to the
    # fluctuation of the gas's momentum over a short run: 15 %)
    weight = 150 * 0.2 / 60.0
    assert math.isclose(s["wall_bottom_pressure"] - s["wall_top_pressure"], weight, rel_tol=0.15)
    back = gg.load(tmp_path / "box.h5")
    assert back.scalars["profile_number_density"] == s["profile_number_density"]
    np.testing.assert_array_equal(back.profiles["number_density"], r.profiles["number_density"])
    params = {k: v for k, v in back.params.items() if k != "seed"}
    assert gg.SimulationParams.from_dict(params) == gg.SimulationParams(**BOX)


def test_box_run_from_the_command_line_and_toml(tmp_path):
    args = [
        "run",
        "--n",
        "100",
        "--geometry",
        "box",
        "--box",
        "50,30",
        "--gravity",
        "0,-0.3",
        "--walls",
        "x=periodic,bottom=thermal,top=elastic",
        "--wall-temperature",
        "1.5",
        "--eta",
        "1",
        "--collisions-per-disk",
        "20",
        "--seed",
        "3",
        "--json",
        "-o",
        str(tmp_path / "a.h5"),
    ]
    res = CliRunner().invoke(cli, args)
    assert res.exit_code == 0, res.output
    out = json.loads(res.output[res.output.index("{") :])
    for key in ("profile_axis", "profile_centres", "profile_number_density", "profile_temperature"):
        assert key in out
    toml = tmp_path / "c.toml"
    toml.write_text(
        'n = 100\ngeometry = "box"\nbox = [50.0, 30.0]\ngravity = [0.0, -0.3]\n'
        'walls = {x = "periodic", bottom = "thermal", top = "elastic"}\n'
        "wall-temperature = 1.5\neta = 1.0\ncollisions-per-disk = 20\n"
    )
    res2 = CliRunner().invoke(
        cli, ["run", str(toml), "--seed", "3", "--json", "-o", str(tmp_path / "b.h5")]
    )
    assert res2.exit_code == 0, res2.output
    out2 = json.loads(res2.output[res2.output.index("{") :])
    assert out2["profile_number_density"] == out["profile_number_density"]  # same run


def test_box_run_resumes_bit_for_bit():
    from granulargas.api.simulate import Simulation

    p = gg.SimulationParams(**{**BOX, "walls": "x=periodic,bottom=thermal"})
    a = Simulation(p, seed=9)
    while a.step(event_budget=3000):
        pass
    b = Simulation(p, seed=9)
    for _ in range(3):
        b.step(event_budget=3000)
    c = Simulation.from_state(b.to_state())
    while c.step(event_budget=3000):
        pass
    np.testing.assert_array_equal(a.result().state["positions"], c.result().state["positions"])
    assert a.result().scalars["profile_temperature"] == c.result().scalars["profile_temperature"]


def test_box_trajectories_have_the_box_shape(tmp_path):
    from granulargas.io.gsd import read_gsd

    r = gg.simulate(seed=2, snapshots=2, **{**BOX, "collisions_per_disk": 10})
    frames = read_gsd(gg.save(r, tmp_path / "box.gsd"))
    # x periodic at its width, y walled: twice its height (no image comes near)
    np.testing.assert_allclose(frames[0]["box"][:2], [60.0, 80.0])
    pos = frames[-1]["positions"][:, :2] + [30.0, 20.0]
    np.testing.assert_allclose(pos, r.snapshots["positions"][-1], atol=1e-4)  # float32
    xyz = gg.save(r, tmp_path / "box.xyz")
    assert 'Lattice="60 0 0 0 40 0 0 0 2"' in xyz.read_text().splitlines()[1]
    assert 'pbc="T F F"' in xyz.read_text().splitlines()[1]
