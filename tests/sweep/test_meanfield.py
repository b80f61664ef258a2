"""Sweeps of the mean-field model."""

import pytest

from granulargas.sweep import load_spec, rebuild_summary, run_sweep
from tests.sweep.helpers import assert_same, physics

SPEC = {
    "sweep": {"model": "meanfield", "seeds": 2, "root_seed": 3},
    "fixed": {"n": 40, "eta": 0.8, "collisions": 1000, "warmup_collisions": 400},
    "grid": {"q": {"start": 0.5, "stop": 2.0, "num": 2, "log": True}},
}


def test_meanfield_sweep_runs_resumes_and_reproduces(tmp_path):
    tasks = load_spec(SPEC).tasks()
    assert [t.point["q"] for t in tasks] == [0.5, 2.0, 0.5, 2.0]
    report = run_sweep(SPEC, tmp_path / "a", workers=1, progress=False)
    assert report.ok and report.ran == 4
    rows = report.rows
    assert {r["model"] for r in rows} == {"meanfield"}
    # the q the run was given and the q it realised are separate columns
    assert [r["q"] for r in rows] == [0.5, 2.0, 0.5, 2.0]
    assert all(abs(r["q_result"] / r["q"] - 1) < 0.3 for r in rows)
    again = run_sweep(SPEC, tmp_path / "a", workers=1, progress=False)
    assert again.skipped == 4 and again.ran == 0  # defaults resolved in the file still match
    _, rebuilt = rebuild_summary(tmp_path / "a")
    assert [r["status"] for r in rebuilt] == ["ok"] * 4
    # same task, same file: rerun one point of it elsewhere
    one = dict(SPEC, grid={"q": [2.0]}, sweep={**SPEC["sweep"], "seeds": 1})
    run_sweep(one, tmp_path / "b", workers=1, progress=False)
    key = tasks[1].key
    assert_same(physics(tmp_path / "a" / tasks[1].file), physics(tmp_path / "b" / f"runs/{key}.h5"))


def test_meanfield_parameters_are_validated_up_front():
    bad = dict(SPEC, grid={"q": [0.5, -1.0]})
    with pytest.raises(ValueError, match="q"):
        load_spec(bad)
    with pytest.raises(ValueError, match="phi"):
        load_spec(dict(SPEC, grid={"phi": [0.1]}))
