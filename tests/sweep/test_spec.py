"""Sweep files: format, ranges, validation before any work, seed derivation."""

import numpy as np
import pytest
from click.testing import CliRunner

from granulargas.cli.sweep import sweep_command
from granulargas.sweep import derive_seed, load_spec
from granulargas.sweep.spec import SweepSpec
from tests.sweep.helpers import small_spec, write_toml

EXAMPLE = """
[sweep]
model = "edmd"
seeds = 3
root_seed = 2024

[fixed]
geometry = "circle"
heating = "boundary"
collisions-per-disk = 40
ring = "0.3,0.7"

[grid]
n = {start = 100, stop = 800, num = 4, log = true}
phi = {start = 0.01, stop = 0.05, num = 5}
eta = [0.5, 0.8]
"""


def test_example_file_expands_to_the_cartesian_product(tmp_path):
    spec = load_spec(write_toml(tmp_path / "s.toml", EXAMPLE))
    assert spec.grid["n"] == [100, 200, 400, 800]  # a log range of an int field gives ints
    assert spec.grid["phi"] == [0.01, 0.02, 0.03, 0.04, 0.05]  # rounded: no 0.030000000000000002
    assert spec.fixed["collisions_per_disk"] == 40 and spec.fixed["ring"] == (0.3, 0.7)
    tasks = spec.tasks()
    assert len(tasks) == 4 * 5 * 2 * 3
    assert len({t.key for t in tasks}) == len(tasks)
    # seed-major order: every point with replica 0 first
    assert [t.seed_index for t in tasks[:40]] == [0] * 40
    assert tasks[0].point == {"n": 100, "phi": 0.01, "eta": 0.5}
    assert tasks[0].params["ring"] == [0.3, 0.7] and tasks[0].params["geometry"] == "circle"


def test_top_level_settings_and_dashes(tmp_path):
    a = load_spec(
        {
            "seeds": 2,
            "root-seed": 5,
            "fixed": {"n": 20, "phi": 0.05, "sample-dt": 1},
            "grid": {"eta": [0.5, 1]},
        }
    )
    b = load_spec(
        {
            "sweep": {"seeds": 2, "root_seed": 5},
            "fixed": {"n": 20, "phi": 0.05, "sample_dt": 1.0},
            "grid": {"eta": [0.5, 1.0]},
        }
    )
    assert [t.key for t in a.tasks()] == [t.key for t in b.tasks()]


def test_no_grid_runs_seeds_of_one_point():
    spec = load_spec({"seeds": 3, "root_seed": 1, "fixed": {"n": 20, "phi": 0.05}})
    tasks = spec.tasks()
    assert len(tasks) == 3 and len({t.seed for t in tasks}) == 3


def test_seeds_derive_from_the_root_by_index_not_by_task_order():
    root = 11
    children = np.random.SeedSequence(root).spawn(5)
    for k, child in enumerate(children):
        expected = int(child.generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))
        assert derive_seed(root, k) == expected
    spec = load_spec(small_spec())
    tasks = spec.tasks()
    # replica k has the same seed at every grid point (seed_scope = "sweep")
    assert {t.seed for t in tasks if t.seed_index == 1} == {derive_seed(root, 1)}
    # reordering the grid, adding values and seeds changes no existing task
    bigger = load_spec(
        small_spec(sweep={"seeds": 3}, grid={"phi": [0.08, 0.06, 0.04], "n": [30, 20]})
    )
    big = {t.key: t for t in bigger.tasks()}
    for t in tasks:
        assert big[t.key] == t


def test_seed_scope_point_gives_every_point_its_own_stream():
    spec = load_spec(small_spec(sweep={"seed_scope": "point"}))
    tasks = spec.tasks()
    assert len({t.seed for t in tasks}) == len(tasks)
    again = load_spec(
        small_spec(sweep={"seed_scope": "point"}, grid={"n": [30, 20], "phi": [0.08, 0.04]})
    )
    assert {t.key: t.seed for t in tasks} == {t.key: t.seed for t in again.tasks()}


BAD = [
    # (what is wrong, sweep file text, words the message must contain)
    (
        "unknown key in [fixed]",
        "root_seed = 1\n[fixed]\nn = 20\nphii = 0.1\n[grid]\neta = [0.5]",
        ["phii", "[fixed]"],
    ),
    (
        "unknown key in [grid]",
        "root_seed = 1\n[fixed]\nn = 20\nphi = 0.1\n[grid]\netaa = [0.5]",
        ["etaa", "[grid]"],
    ),
    (
        "unknown top-level key",
        "root_seed = 1\nworkers = 3\n[fixed]\nn = 20\nphi = 0.1",
        ["workers"],
    ),
    (
        "unknown key in [sweep]",
        "[sweep]\nroot_seed = 1\nseed = 3\n[fixed]\nn = 20\nphi = 0.1",
        ["seed", "[sweep]"],
    ),
    ("a run option", "root_seed = 1\n[fixed]\nn = 20\nphi = 0.1\nseed = 4", ["seed", "seeds"]),
    ("empty grid list", "root_seed = 1\n[fixed]\nn = 20\n[grid]\nphi = []", ["phi", "empty"]),
    ("empty [grid]", "root_seed = 1\n[fixed]\nn = 20\nphi = 0.1\n[grid]", ["[grid]", "empty"]),
    (
        "grid value out of range",
        "root_seed = 1\n[fixed]\nn = 20\nphi = 0.1\n[grid]\neta = [0.5, 1.5]",
        ["eta", "1.5"],
    ),
    (
        "fixed value out of range",
        "root_seed = 1\n[fixed]\nn = 20\nphi = 0.9\n[grid]\neta = [0.5]",
        ["phi"],
    ),
    (
        "inconsistent point",
        "root_seed = 1\n[fixed]\nn = 20\nphi = 0.1\neta = 0.8\n"
        "[grid]\nheating = ['none', 'boundary']",
        ["heating", "geometry"],
    ),
    (
        "range out of range",
        "root_seed = 1\n[fixed]\nn = 20\n[grid]\nphi = {start = 0.5, stop = 1.0, num = 3}",
        ["phi", "0.85"],
    ),
    (
        "bad range key",
        "root_seed = 1\n[fixed]\nn = 20\n[grid]\nphi = {start = 0.1, end = 0.2}",
        ["end", "phi"],
    ),
    (
        "range without num",
        "root_seed = 1\n[fixed]\nn = 20\n[grid]\nphi = {start=0.1, stop=0.2}",
        ["num", "phi"],
    ),
    (
        "negative log range",
        "root_seed = 1\n[fixed]\nn = 20\n[grid]\n"
        "phi = {start = 0, stop = 0.2, num = 3, log = true}",
        ["phi", "log"],
    ),
    (
        "both fixed and grid",
        "root_seed = 1\n[fixed]\nn = 20\nphi = 0.1\n[grid]\nphi = [0.2]",
        ["phi", "both"],
    ),
    ("repeated value", "root_seed = 1\n[fixed]\nn = 20\n[grid]\nphi = [0.1, 0.1]", ["phi"]),
    ("no root seed", "seeds = 2\n[fixed]\nn = 20\nphi = 0.1", ["root_seed"]),
    ("bad seeds", "seeds = 0\nroot_seed = 1\n[fixed]\nn = 20\nphi = 0.1", ["seeds"]),
    ("bad model", "model = 'md'\nroot_seed = 1\n[fixed]\nn = 20\nphi = 0.1", ["model"]),
    ("not TOML", "root_seed = = 1", ["sweep file"]),
]


@pytest.mark.parametrize("what,text,needles", BAD, ids=[b[0] for b in BAD])
def test_bad_sweep_file_is_refused_before_any_work(tmp_path, what, text, needles):
    path = write_toml(tmp_path / "bad.toml", text)
    with pytest.raises(ValueError) as info:
        load_spec(path)
    for needle in needles:
        assert needle in str(info.value), (what, str(info.value))
    out = tmp_path / "out"
    res = CliRunner().invoke(sweep_command, [str(path), "-o", str(out), "--workers", "1"])
    assert res.exit_code == 2, res.output
    assert res.output.startswith("error: ") and needles[0] in res.output
    assert "Traceback" not in res.output
    assert not out.exists()  # nothing written, not even the directory


def test_round_trip_through_to_dict():
    spec = load_spec(small_spec())
    again = SweepSpec.from_dict(spec.to_dict())
    assert [t.key for t in again.tasks()] == [t.key for t in spec.tasks()]


def test_dry_run_counts_without_running(tmp_path):
    path = write_toml(tmp_path / "s.toml", EXAMPLE)
    res = CliRunner().invoke(sweep_command, [str(path), "--dry-run", "-o", str(tmp_path / "o")])
    assert res.exit_code == 0, res.output
    assert "40 grid points x 3 seeds = 120 runs, 0 already done" in res.output
    assert not (tmp_path / "o").exists()


def test_the_documented_example_is_a_valid_sweep():
    import re
    import tomllib
    from pathlib import Path

    doc = Path(__file__).resolve().parents[2] / "docs" / "sweeps.md"
    block = re.search(r"```toml\n(.*?)```", doc.read_text(), re.S).group(1)
    spec = load_spec(tomllib.loads(block))
    assert spec.grid["n"] == [100, 200, 400, 800] and len(spec.tasks()) == 4 * 8 * 3
