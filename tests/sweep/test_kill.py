"""A sweep stopped by a signal leaves no process behind, keeps its finished files, and resumes.

Each command runs as a child process (in its own session) and is signalled alone, as `kill PID`
or a closed terminal would do; every process below it is recorded while it runs and must be
gone a few seconds after it ended, SIGKILL included (the workers watch their parent).
"""

import os
import signal
import sys

import pytest

import granulargas
from granulargas.sweep import load_spec, run_sweep
from tests.sweep.helpers import (
    Descendants,
    assert_untouched,
    file_states,
    finish_after_signal,
    run_until,
    start_command,
)

SWEEP = """
[sweep]
seeds = 2
root_seed = 5
[fixed]
geometry = "periodic"
heating = "uniform"
dt = 0.5
eta = 0.8
collisions = 20000  # long enough (~0.1 s a task) that the poll sees a partial sweep
[grid]
n = [20, 30]
phi = [0.04, 0.08]
"""


def _interrupt_and_resume(tmp_path, args, signum, workers_seen: int):
    spec_path = tmp_path / "sweep.toml"
    spec_path.write_text(SWEEP)
    out = tmp_path / "out"
    runs = out / "runs"
    ntasks = len(load_spec(spec_path).tasks())
    proc = start_command(["sweep", str(spec_path), "-o", str(out), "--no-progress", *args])
    children = Descendants(proc.pid)
    try:
        run_until(proc, children, lambda: runs.is_dir() and len(list(runs.glob("*.h5"))) >= 2)
        finish_after_signal(proc, signum)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert children.poll() >= workers_seen
    children.assert_all_gone(timeout=5.0)

    finished = sorted(runs.glob("*.h5"))
    assert 2 <= len(finished) < ntasks
    for path in finished:  # a name without the temporary prefix is always a complete file
        granulargas.load(path)
    if signum != signal.SIGKILL:  # stopped cleanly: its workers' temporaries are gone too
        assert not list(out.rglob(".*.tmp"))
        assert (out / "summary.csv").is_file()
    before = file_states(out)

    report = run_sweep(spec_path, out, workers=1, progress=False)
    assert report.ok and report.skipped == len(finished)
    assert report.ran == ntasks - len(finished)
    assert len(list(runs.glob("*.h5"))) == ntasks
    assert_untouched(before, out)
    assert not list(out.rglob(".*.tmp"))  # temporaries of a killed run removed
    assert report.rows and {r["status"] for r in report.rows} == {"ok"}


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGKILL], ids=["TERM", "KILL"])
def test_local_pool_stopped_by_a_signal(tmp_path, signum):
    # two workers (and multiprocessing's resource tracker) below the sweep's process
    _interrupt_and_resume(tmp_path, ["--workers", "2"], signum, workers_seen=2)


# One handler serves the three signals; the cheap serial back-end checks each of them. TERM is
# the tricky one here: the task's simulate() has its own SIGTERM handler while it runs.
@pytest.mark.parametrize(
    "signum",
    [signal.SIGINT, signal.SIGTERM, signal.SIGHUP, signal.SIGKILL],
    ids=["INT", "TERM", "HUP", "KILL"],
)
def test_serial_sweep_stopped_by_a_signal(tmp_path, signum):
    _interrupt_and_resume(tmp_path, ["--workers", "1"], signum, workers_seen=0)


def test_a_process_that_watches_its_parent_ends_with_it(tmp_path):
    """die_with_parent: SIGKILL of the parent ends the child within a second or so."""
    import subprocess
    import sys
    import time

    from tests.sweep.helpers import Descendants, subprocess_env

    grandchild = (
        "import time; from granulargas.sweep.backends import die_with_parent; "
        "die_with_parent(); print('ready', flush=True); time.sleep(120)"
    )
    parent = (
        "import subprocess, sys, time; "
        f"p = subprocess.Popen([sys.executable, '-c', {grandchild!r}], stdout=sys.stdout); "
        "time.sleep(120)"
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", parent],
        env=subprocess_env(),
        stdout=subprocess.PIPE,
        start_new_session=True,
    )
    try:
        assert proc.stdout.readline().strip() == b"ready"
        children = Descendants(proc.pid)
        assert children.poll() == 1
        t0 = time.monotonic()
        proc.kill()
        proc.wait()
        children.assert_all_gone(timeout=3.0)
        assert time.monotonic() - t0 < 3.0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def _parent_watch():
    import ctypes
    import threading

    sig = ctypes.c_int(0)
    ctypes.CDLL(None).prctl(2, ctypes.byref(sig), 0, 0, 0)  # PR_GET_PDEATHSIG
    names = [t.name for t in threading.enumerate()]
    return sig.value, "granulargas-parent-watch" in names, os.getppid()


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="prctl is Linux's")
def test_local_workers_watch_the_sweeps_process():
    from granulargas.sweep.backends import DaskBackend

    backend = DaskBackend.local(1)
    try:
        (value,) = backend.client.run(_parent_watch).values()
    finally:
        backend.close()
    assert value == (signal.SIGKILL, True, os.getpid())
