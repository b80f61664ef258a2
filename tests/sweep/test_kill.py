"""A sweep killed with SIGKILL in the middle resumes, keeping every finished file."""

import os
import signal
import subprocess
import sys
import time

import pytest

import granulargas
from granulargas.sweep import load_spec, run_sweep
from tests.sweep.helpers import subprocess_env

SWEEP = """
[sweep]
seeds = 2
root_seed = 5
[fixed]
geometry = "periodic"
heating = "uniform"
dt = 0.5
eta = 0.8
collisions = 100000  # long enough (~0.3 s a task) that the poll sees a partial sweep
[grid]
n = [20, 30]
phi = [0.04, 0.06, 0.08]
"""


@pytest.mark.parametrize("workers", [1, 2])
def test_killed_sweep_resumes_without_losing_or_redoing_files(tmp_path, workers):
    spec_path = tmp_path / "sweep.toml"
    spec_path.write_text(SWEEP)
    out = tmp_path / "out"
    runs = out / "runs"
    ntasks = len(load_spec(spec_path).tasks())
    code = "from granulargas.cli.sweep import sweep_command; sweep_command()"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-c",
            code,
            str(spec_path),
            "-o",
            str(out),
            "--workers",
            str(workers),
            "--no-progress",
        ],
        env=subprocess_env(),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )  # its own process group: killpg takes the workers along
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and proc.poll() is None:
            if runs.is_dir() and len(list(runs.glob("*.h5"))) >= 3:
                break
            time.sleep(0.02)
        assert proc.poll() is None, proc.stderr.read().decode()
        os.killpg(proc.pid, signal.SIGKILL)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL

    finished = sorted(runs.glob("*.h5"))
    assert 3 <= len(finished) < ntasks
    for path in finished:  # a name without the temporary prefix is always a complete file
        granulargas.load(path)
    before = {p.name: (p.stat().st_ino, p.stat().st_mtime_ns, p.read_bytes()) for p in finished}

    report = run_sweep(spec_path, out, workers=1, progress=False)
    assert report.ok and report.skipped == len(finished)
    assert report.ran == ntasks - len(finished)
    after = {p.name: p for p in runs.glob("*.h5")}
    assert len(after) == ntasks
    for name, (ino, mtime, data) in before.items():
        st = after[name].stat()
        assert (st.st_ino, st.st_mtime_ns) == (ino, mtime)
        assert after[name].read_bytes() == data
    assert not [p for p in out.rglob(".*.tmp")]  # temporaries of the killed run removed
    assert report.rows and {r["status"] for r in report.rows} == {"ok"}
