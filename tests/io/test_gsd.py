"""GSD trajectories as other tools read them: the gsd package, freud and OVITO.

freud's g(r) of our files against Henderson's contact value is a check of
``granulargas validate`` (``validation/checks.py``), run by ``tests/validation``."""

import math

import freud
import numpy as np
import pytest
from click.testing import CliRunner

import granulargas as gg
from granulargas.cli.main import cli
from granulargas.errors import ParameterError
from granulargas.io.gsd import read_gsd


def test_gsd_frames_are_2d_and_hold_the_snapshots(tmp_path):
    r = gg.simulate(n=120, phi=0.2, collisions_per_disk=20, snapshots=4, seed=3)
    path = gg.save(r, tmp_path / "run.gsd")
    frames = read_gsd(path)
    assert len(frames) == 4
    side = r.params["box"]
    for k, f in enumerate(frames):
        assert f["dimensions"] == 2
        np.testing.assert_allclose(f["box"], [side, side, 0, 0, 0, 0], rtol=1e-7)  # float32
        assert f["types"] == ["disk"]
        np.testing.assert_allclose(f["diameters"], 2 * r.params["radius"])
        back = (f["positions"][:, :2] + side / 2) % side  # float32, as GSD stores them
        d = np.abs(back - r.snapshots["positions"][k])
        assert np.all(np.minimum(d, side - d) < 1e-5 * side)
        np.testing.assert_array_equal(f["positions"][:, 2], 0)
        np.testing.assert_allclose(
            f["velocities"][:, :2], r.snapshots["velocities"][k], rtol=1e-6, atol=1e-6
        )
        assert f["time"] == pytest.approx(r.snapshots["time"][k], rel=1e-15)
        half = np.float32(f["box"][0]) / 2
        assert np.all((f["positions"][:, :2] >= -half) & (f["positions"][:, :2] < half))
    # freud takes the box as a 2D box without being told
    assert freud.box.Box.from_box(frames[0]["box"]).is2D


def test_circle_is_centred_in_a_box_with_no_images_nearby(tmp_path):
    r = gg.simulate(n=60, phi=0.1, geometry="circle", collisions_per_disk=10, seed=1)
    frames = read_gsd(gg.save(r, tmp_path / "c.gsd"))
    f = frames[-1]
    assert f["box"][0] == pytest.approx(4.0)  # 4 R, R = 1
    radius = np.hypot(f["positions"][:, 0], f["positions"][:, 1])
    assert radius.max() <= 1.0 - r.params["radius"] + 1e-6


def test_unknown_extension_is_refused(tmp_path):
    r = gg.simulate(n=50, phi=0.1, collisions_per_disk=2, seed=1)
    with pytest.raises(ParameterError, match=r"extension chooses the format"):
        gg.save(r, tmp_path / "run.dat")
    assert not list(tmp_path.iterdir())


def test_the_command_line_writes_gsd_by_extension_and_refuses_others_before_running(tmp_path):
    out, traj = tmp_path / "run.gsd", tmp_path / "run.xyz"
    args = [
        "run",
        "--n",
        "80",
        "--phi",
        "0.2",
        "--collisions-per-disk",
        "5",
        "--snapshots",
        "3",
        "--seed",
        "2",
        "-o",
        str(out),
        "--trajectory",
        str(traj),
    ]
    res = CliRunner().invoke(cli, args)
    assert res.exit_code == 0, res.output
    assert len(read_gsd(out)) == 3 and traj.read_text().count("Lattice=") == 3
    for bad in (["-o", str(tmp_path / "run.dat")], ["--trajectory", str(tmp_path / "t.h5")]):
        res = CliRunner().invoke(cli, ["run", "--n", "80", "--phi", "0.2", *bad])
        assert res.exit_code == 2 and "extension chooses the format" in res.output
        assert "collisions" not in res.output  # refused before running
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.gsd", "run.xyz"]


def test_export_converts_a_result_file_to_gsd(tmp_path):
    r = gg.simulate(n=60, phi=0.1, collisions_per_disk=4, snapshots=2, seed=5)
    h5 = gg.save(r, tmp_path / "run.h5")
    res = CliRunner().invoke(cli, ["export", str(h5), "-o", str(tmp_path / "run.gsd")])
    assert res.exit_code == 0, res.output
    frames = read_gsd(tmp_path / "run.gsd")
    assert len(frames) == 2 and frames[0]["dimensions"] == 2
    res = CliRunner().invoke(cli, ["export", str(h5), "-o", str(tmp_path / "run.h5x")])
    assert res.exit_code == 2 and "extension chooses the format" in res.output


PHI_GAS = 0.3


@pytest.fixture(scope="module")
def gas_gsd(tmp_path_factory):
    """200 frames of 2000 elastic disks at phi = 0.3, 2 collisions per disk apart, as GSD."""
    r = gg.simulate(
        n=2000, phi=PHI_GAS, collisions_per_disk=400, snapshots=200, warmup=20.0, seed=11
    )
    return gg.save(r, tmp_path_factory.mktemp("gas") / "gas.gsd")


def _contact(values) -> tuple[float, float]:
    values = np.asarray(values)
    return values.mean(), values.std(ddof=1) / math.sqrt(values.size)


def test_ovito_reads_our_gsd_as_a_2d_system(gas_gsd):
    """OVITO marks the cell 2D by itself, and its RDF (normalised by rings, not spherical
    shells, only in 2D) gives Henderson's contact value: 20 frames, bins of 0.035 sigma."""
    from ovito.io import import_file
    from ovito.modifiers import CoordinationAnalysisModifier

    pipe = import_file(str(gas_gsd))
    assert pipe.source.num_frames == 200
    data = pipe.compute(0)
    assert data.cell.is2D
    assert data.particles.count == 2000
    np.testing.assert_allclose(data.particles["Radius"][...], 1.0, rtol=1e-6)
    sigma = 2.0
    pipe.modifiers.append(CoordinationAnalysisModifier(cutoff=1.4 * sigma, number_of_bins=40))
    contact = []
    for frame in range(0, 200, 10):
        xy = pipe.compute(frame).tables["coordination-rdf"].xy()
        r, g = xy[:, 0], xy[:, 1]
        near = r > sigma
        contact.append(np.polyfit(r[near] - sigma, g[near], 2)[-1])
    mean, err = _contact(contact)
    chi = (1 - 7 * PHI_GAS / 16) / (1 - PHI_GAS) ** 2
    assert abs(mean - chi) < 3 * err + 0.005 * chi, (mean, err, chi)
