"""Running sweeps: back-ends give identical files, resuming keeps them, failures are recorded."""

import csv
import json
import os

import pytest
from click.testing import CliRunner

import granulargas
from granulargas.cli.sweep import sweep_command
from granulargas.sweep import load_spec, rebuild_summary, run_sweep
from tests.sweep.helpers import assert_same_runs, physics, small_spec, summary_rows


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_serial_sweep_writes_one_complete_file_per_task(serial_sweep):
    tasks = load_spec(small_spec()).tasks()
    files = sorted(p.name for p in (serial_sweep / "runs").iterdir())
    assert files == sorted(f"{t.key}.h5" for t in tasks)
    for t in tasks:
        r = granulargas.load(serial_sweep / t.file)
        assert r.params["seed"] == t.seed and r.params["n"] == t.params["n"]
    manifest = json.loads((serial_sweep / "sweep.json").read_text())
    assert [t["key"] for t in manifest["tasks"]] == [t.key for t in tasks]
    assert manifest["spec"]["sweep"]["root_seed"] == 11
    rows = read_csv(serial_sweep / "summary.csv")
    assert [r["task"] for r in rows] == [t.key for t in tasks]
    assert {r["status"] for r in rows} == {"ok"}
    for key in (
        "n",
        "phi",
        "q",
        "sigma_x",
        "a2",
        "kurtosis",
        "alpha1",
        "alpha2",
        "collision_rate",
        "seed",
        "seed_index",
        "file",
        "temperature_result",
    ):
        assert key in rows[0]
    assert not list(serial_sweep.glob("failed/*"))


def test_summary_table_reads_into_pandas_and_matches_the_files(serial_sweep):
    import pandas as pd  # in the test extra

    df = pd.read_csv(serial_sweep / "summary.csv")
    assert len(df) == 8 and df["n"].dtype.kind == "i" and df["q"].dtype.kind == "f"
    for row in df.itertuples():
        r = granulargas.load(serial_sweep / row.file)
        assert row.q == r.scalars["q"]  # floats written exactly
        assert row.seed == r.params["seed"]
    table = df.set_index(["n", "phi", "seed_index"])["q"]
    assert table.index.is_unique


def test_two_local_workers_give_the_same_files(serial_sweep, tmp_path):
    report = run_sweep(small_spec(), tmp_path, workers=2, progress=False)
    assert report.ok and report.ran == 8 and report.backend.startswith("local")
    assert assert_same_runs(serial_sweep, tmp_path) == 8
    assert summary_rows(tmp_path) == summary_rows(serial_sweep)


def test_reordered_grid_gives_the_same_files(serial_sweep, tmp_path):
    spec = small_spec(grid={"phi": [0.08, 0.04], "n": [30, 20]})
    report = run_sweep(spec, tmp_path, workers=1, progress=False)
    assert report.ran == 8
    assert_same_runs(serial_sweep, tmp_path)


def test_rerun_skips_finished_files_and_extends_a_sweep(serial_sweep, tmp_path):
    import shutil

    out = tmp_path / "out"
    shutil.copytree(serial_sweep, out)
    before = {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in (out / "runs").iterdir()}
    report = run_sweep(small_spec(sweep={"seeds": 3}), out, workers=1, progress=False)
    assert report.skipped == 8 and report.ran == 4 and report.ok
    after = {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in (out / "runs").iterdir()}
    assert len(after) == 12
    assert {k: after[k] for k in before} == before


def test_cut_off_and_temporary_files_are_not_taken_for_results(serial_sweep, tmp_path):
    import shutil

    out = tmp_path / "out"
    shutil.copytree(serial_sweep, out)
    tasks = load_spec(small_spec()).tasks()
    victim = out / tasks[0].file
    reference = physics(serial_sweep / tasks[0].file)
    victim.write_bytes(victim.read_bytes()[:1000])  # a file cut off under its final name
    missing = out / tasks[1].file
    tmp = missing.with_name(f".{missing.name}.12345.tmp")
    missing.rename(tmp)  # a result still under its temporary name, as a killed writer leaves it
    report = run_sweep(small_spec(), out, workers=1, progress=False)
    assert report.ran == 2 and report.skipped == 6 and report.ok
    assert not tmp.exists()
    from tests.sweep.helpers import assert_same

    assert_same(physics(victim), reference)
    assert_same_runs(serial_sweep, out)


def test_failing_task_is_recorded_and_the_others_complete(tmp_path):
    # phi = 0.84 passes the parameter checks, but 40 disks cannot be placed at that density in
    # their box: the engine refuses the point when the run starts.
    path = tmp_path / "s.toml"
    path.write_text(
        "[sweep]\nseeds = 1\nroot_seed = 11\n[fixed]\ngeometry = 'periodic'\n"
        "heating = 'uniform'\ndt = 0.5\neta = 0.8\ncollisions = 300\nn = 40\n"
        "[grid]\nphi = [0.84, 0.1, 0.2]\n"
    )
    out = tmp_path / "out"
    res = CliRunner().invoke(sweep_command, [str(path), "-o", str(out), "--workers", "1"])
    assert res.exit_code == 1, res.output
    rows = read_csv(out / "summary.csv")
    assert [r["status"] for r in rows] == ["failed", "ok", "ok"]
    assert "InfeasibleRunError" in rows[0]["error"] and "cannot be placed" in rows[0]["error"]
    assert rows[0]["file"] == "" and rows[0]["q"] == ""
    failed = list((out / "failed").glob("*.json"))
    assert [p.stem for p in failed] == [rows[0]["task"]]
    record = json.loads(failed[0].read_text())
    assert record["params"]["phi"] == 0.84 and "cannot be placed" in record["error"]
    assert "Traceback" in record["traceback"]
    assert len(list((out / "runs").glob("*.h5"))) == 2
    assert "failed" in res.output and "cannot be placed" in res.output
    # --summary rebuilds the same table from the files, and says the sweep is not complete
    res2 = CliRunner().invoke(sweep_command, ["--summary", str(out)])
    assert res2.exit_code == 1 and "1 failed" in res2.output
    assert read_csv(out / "summary.csv") == rows


def test_any_exception_is_a_recorded_failure(tmp_path, monkeypatch):
    from granulargas.api import simulate as simulate_module
    from granulargas.api.engine import StallError

    real = simulate_module.simulate
    victim = load_spec(small_spec()).tasks()[2]

    def flaky(params, seed=None, **kw):
        if (
            seed == victim.seed
            and params.n == victim.params["n"]
            and params.phi == victim.params["phi"]
        ):
            raise StallError("inelastic collapse: events per unit time exploded")
        return real(params, seed, **kw)

    monkeypatch.setattr(simulate_module, "simulate", flaky)
    report = run_sweep(small_spec(), tmp_path, workers=1, progress=False)
    assert list(report.failed) == [victim.key]
    assert report.failed[victim.key].startswith("StallError: inelastic collapse")
    assert report.succeeded == 7
    # fixed (the engine behaves now): the rerun runs only the failed task and clears its record
    monkeypatch.setattr(simulate_module, "simulate", real)
    report = run_sweep(small_spec(), tmp_path, workers=1, progress=False)
    assert report.ran == 1 and report.ok
    assert not list((tmp_path / "failed").glob("*.json"))


def test_summary_rebuilt_from_files_equals_the_sweeps(serial_sweep, tmp_path):
    import shutil

    out = tmp_path / "out"
    shutil.copytree(serial_sweep, out)
    original = (out / "summary.csv").read_text()
    (out / "summary.csv").unlink()
    path, rows = rebuild_summary(out)
    assert path.read_text() == original
    # a task whose file is gone shows as missing
    os.unlink(out / rows[3]["file"])
    res = CliRunner().invoke(sweep_command, ["--summary", str(out)])
    assert res.exit_code == 1 and "1 not run yet" in res.output
    assert read_csv(out / "summary.csv")[3]["status"] == "missing"


def test_cli_runs_a_sweep_file(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(
        "seeds = 1\nroot_seed = 4\n[fixed]\ngeometry = 'periodic'\n"
        "heating = 'uniform'\ndt = 0.5\neta = 0.8\ncollisions = 200\nn = 20\n"
        "[grid]\nphi = [0.04, 0.08]\n"
    )
    out = tmp_path / "out"
    res = CliRunner().invoke(sweep_command, [str(path), "-o", str(out), "--workers", "1"])
    assert res.exit_code == 0, res.output
    assert "2 runs: 2 ok (0 already done, 2 run now on serial), 0 failed" in res.output
    res = CliRunner().invoke(sweep_command, [str(path), "-o", str(out), "--workers", "1"])
    assert res.exit_code == 0 and "2 already done, 0 run now" in res.output


@pytest.mark.parametrize("extra", [["--dry-run"], ["--workers", "2"], ["--scheduler", "x:1"]])
def test_summary_mode_refuses_run_options(tmp_path, extra):
    res = CliRunner().invoke(sweep_command, ["--summary", str(tmp_path), *extra])
    assert res.exit_code == 2 and len(res.output.strip().splitlines()) == 1
    assert "--summary DIR runs nothing" in res.output


def test_bad_backend_arguments_are_refused_before_work(tmp_path):
    with pytest.raises(ValueError, match="workers"):
        run_sweep(small_spec(), tmp_path / "a", workers=0)
    with pytest.raises(ValueError, match="not both"):
        run_sweep(small_spec(), tmp_path / "b", workers=2, scheduler="tcp://127.0.0.1:1")
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def test_a_directory_in_use_is_refused(tmp_path):
    from granulargas.sweep.store import SweepDir

    with SweepDir(tmp_path).lock(), pytest.raises(ValueError, match="in use"):
        run_sweep(small_spec(), tmp_path, workers=1, progress=False)
