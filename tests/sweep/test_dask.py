"""A real Dask scheduler and worker, started as separate processes on 127.0.0.1."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from granulargas.sweep import run_sweep
from tests.sweep.helpers import assert_same_runs, small_spec, subprocess_env, summary_rows


def _kill_group(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    proc.wait(timeout=30)


def _wait_for(predicate, timeout: float, what: str, procs=()):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return
        for p in procs:
            if p.poll() is not None:
                raise RuntimeError(f"{what}: process exited with {p.returncode}")
        time.sleep(0.1)
    raise TimeoutError(what)


@pytest.fixture
def dask_scheduler(tmp_path):
    """Address of a scheduler with one single-threaded worker; both killed afterwards."""
    sched_file = tmp_path / "scheduler.json"
    env = subprocess_env()
    procs = []
    logs = [open(tmp_path / name, "w") for name in ("scheduler.log", "worker.log")]
    try:
        # start_new_session: each process leads its own group, so killpg takes its children too
        procs.append(
            subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "distributed.cli.dask_scheduler",
                    "--host",
                    "127.0.0.1",
                    "--port",
                    "0",
                    "--no-dashboard",
                    "--scheduler-file",
                    str(sched_file),
                ],
                env=env,
                stdout=logs[0],
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
        )
        _wait_for(sched_file.exists, 60, "scheduler file", procs)
        address = json.loads(sched_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        procs.append(
            subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "distributed.cli.dask_worker",
                    address,
                    "--host",
                    "127.0.0.1",
                    "--nworkers",
                    "1",
                    "--nthreads",
                    "1",
                    "--no-dashboard",
                ],
                env=env,
                stdout=logs[1],
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
        )
        from distributed import Client

        with Client(address, timeout="30s") as client:
            client.wait_for_workers(1, timeout=60)
        yield address
    finally:
        for p in reversed(procs):
            _kill_group(p)
        for f in logs:
            f.close()


def test_external_scheduler_gives_the_same_files(serial_sweep, tmp_path, dask_scheduler):
    out = tmp_path / "out"
    report = run_sweep(small_spec(), out, scheduler=dask_scheduler, progress=False)
    assert report.ok and report.ran == 8, report.failed
    assert report.backend == dask_scheduler
    assert assert_same_runs(serial_sweep, out) == 8
    # the summary rows computed on the worker are those of the serial run, timings aside
    assert summary_rows(out) == summary_rows(serial_sweep)


def _cluster_busy(address: str) -> int:
    """Tasks the scheduler knows plus tasks the workers still execute (a task the scheduler
    forgot runs to its end on its worker)."""
    from distributed import Client

    with Client(address, timeout="30s") as client:
        known = client.run_on_scheduler(lambda dask_scheduler: len(dask_scheduler.tasks))
        running = client.run(lambda dask_worker: len(dask_worker.state.executing))
    return known + sum(running.values())


def test_sweep_on_a_scheduler_stopped_by_sigkill_then_sigterm(tmp_path, dask_scheduler):
    """The command leaves no process of its own and no task on the scheduler; the cluster's
    worker (not the command's) goes on; the finished files survive both interruptions."""
    import granulargas
    from granulargas.sweep import load_spec
    from tests.sweep.helpers import (
        Descendants,
        assert_untouched,
        file_states,
        finish_after_signal,
        run_until,
        start_command,
    )
    from tests.sweep.test_kill import SWEEP

    spec_path = tmp_path / "sweep.toml"
    spec_path.write_text(SWEEP.replace("seeds = 2", "seeds = 3"))
    ntasks = len(load_spec(spec_path).tasks())
    out = tmp_path / "out"
    runs = out / "runs"
    args = ["sweep", str(spec_path), "-o", str(out), "--no-progress", "--scheduler", dask_scheduler]
    done = 0
    for signum in (signal.SIGKILL, signal.SIGTERM):
        proc = start_command(args)
        children = Descendants(proc.pid)
        try:
            run_until(proc, children, lambda n=done: len(list(runs.glob("*.h5"))) >= n + 2)
            finish_after_signal(proc, signum)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        children.assert_all_gone(timeout=5.0)
        # the scheduler forgets the tasks of a client that is gone (a task running on the
        # worker at that moment finishes there and writes its complete file)
        _wait_for(lambda: _cluster_busy(dask_scheduler) == 0, 15, "scheduler forgets tasks")
        done = len(list(runs.glob("*.h5")))
        assert done < ntasks
    for path in runs.glob("*.h5"):
        granulargas.load(path)
    before = file_states(out)
    report = run_sweep(spec_path, out, scheduler=dask_scheduler, progress=False)
    assert report.ok and report.skipped == len(before)
    assert len(list(runs.glob("*.h5"))) == ntasks
    assert_untouched(before, out)
