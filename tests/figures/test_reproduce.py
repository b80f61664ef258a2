"""The reproduction table and the commands."""

import json

import pytest
from click.testing import CliRunner

from granulargas.cli.reproduce import export_command, movie_command, reproduce_command
from granulargas.io.trajectory import read_extxyz, write_extxyz


def test_reproduction_json(tiny_run):
    outdir, _ = tiny_run
    rows = json.loads((outdir / "reproduction.json").read_text())
    assert len(rows) >= 25
    for r in rows:
        assert {"statement", "paper", "ours", "agrees", "criterion"} <= set(r)
        assert isinstance(r["agrees"], bool)
        assert r["statement"] and r["ours"] and r["criterion"]
    text = " ".join(r["statement"] for r in rows)
    for needle in (
        "Panel A",
        "Panel B",
        "Panel C",
        "(Nφ)^(-1/2)",
        "0.7 ≲ α2 < 2",
        "Rouyer-Menon",
        "Uniform heating, η = 0.8",
        "Mean-field model",
        "cluster",
    ):
        assert needle in text
    md = (outdir / "REPRODUCTION.md").read_text()
    assert "| # | Figure | Statement | Paper | Ours | Criterion | Agrees |" in md
    assert md.count("\n| ") >= len(rows)
    checks = json.loads((outdir / "checks.json").read_text())
    assert set(checks["checks"]) == {"fig1", "fig2", "fig3", "fig4", "fig5"}


def test_reproduce_command_uses_the_cache(tiny_run):
    outdir, _ = tiny_run
    res = CliRunner().invoke(
        reproduce_command,
        ["--tiny", "-o", str(outdir), "--workers", "1", "-q", "--only", "fig2,fig3"],
    )
    assert res.exit_code == 0, res.output
    assert "statements agree" in res.output and "finished in" in res.output
    checks = json.loads((outdir / "checks.json").read_text())
    assert checks["computed_runs"] == []


def test_reproduce_command_rejects_unknown_figure(tmp_path):
    res = CliRunner().invoke(reproduce_command, ["--tiny", "-o", str(tmp_path), "--only", "fig9"])
    assert res.exit_code == 2 and "fig9" in res.output


@pytest.mark.parametrize(
    "flags", [["--quick", "--full"], ["--full", "--tiny"], ["--quick", "--tiny"]]
)
def test_reproduce_refuses_exclusive_flags(tmp_path, flags):
    res = CliRunner().invoke(reproduce_command, [*flags, "-o", str(tmp_path / "x")])
    assert res.exit_code == 2
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and "exclude each other" in lines[0] and flags[0] in lines[0]
    assert not (tmp_path / "x").exists()


def _fig1_file(outdir):
    return next((outdir / "runs").glob("fig1-boundary-*.h5"))


def test_movie_gif(tiny_run, tmp_path, settings):
    from PIL import Image

    outdir, _ = tiny_run
    gif = tmp_path / "cluster.gif"
    res = CliRunner().invoke(
        movie_command, [str(_fig1_file(outdir)), "-o", str(gif), "--dpi", "40"]
    )
    assert res.exit_code == 0, res.output
    with Image.open(gif) as im:
        assert im.n_frames == settings.snapshots
    bad = CliRunner().invoke(
        movie_command, [str(_fig1_file(outdir)), "-o", str(tmp_path / "x.avi")]
    )
    assert bad.exit_code == 2


def test_export_xyz_round_trip(tiny_run, tmp_path, settings):
    from granulargas.io.hdf5 import load

    outdir, _ = tiny_run
    path = _fig1_file(outdir)
    xyz = tmp_path / "run.xyz"
    res = CliRunner().invoke(export_command, [str(path), "-o", str(xyz)])
    assert res.exit_code == 0, res.output
    result = load(path)
    frames = read_extxyz(xyz)
    n = result.params["n"]
    assert len(frames) == settings.snapshots
    lines = xyz.read_text().splitlines()
    assert len(lines) == settings.snapshots * (n + 2)
    for k, fr in enumerate(frames):
        assert fr["n"] == n and len(fr["species"]) == n
        assert fr["info"]["Properties"] == "species:S:1:pos:R:3:velo:R:3:radius:R:1"
        assert fr["info"]["pbc"] == "F F F"
        assert abs(float(fr["info"]["Time"]) - result.snapshots["time"][k]) < 1e-6
        assert (fr["positions"][:, 2] == 0).all()
        assert abs(fr["positions"][:, :2] - result.snapshots["positions"][k]).max() < 1e-8
        assert abs(fr["radius"] - result.params["radius"]).max() < 1e-12


def test_export_periodic(tmp_path):
    from granulargas import SimulationParams, simulate

    r = simulate(
        SimulationParams(n=30, phi=0.1, eta=0.9, collisions_per_disk=5, snapshots=3), seed=3
    )
    frames = read_extxyz(write_extxyz(r, tmp_path / "p.xyz"))
    assert len(frames) == 3 and frames[0]["info"]["pbc"] == "T T F"
    lat = [float(x) for x in frames[0]["info"]["Lattice"].split()]
    assert abs(lat[0] - r.params["box"]) < 1e-9
    pos = frames[-1]["positions"][:, :2]
    assert (pos >= 0).all() and (pos <= r.params["box"]).all()
