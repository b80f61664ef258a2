"""`granulargas validate` stopped by a signal: finished checks kept, no temporary file, resumes."""

import json
import signal

import pytest

from granulargas.validation.checks import Settings
from granulargas.validation.report import run_validation
from tests.sweep.helpers import Descendants, run_until, start_command


@pytest.mark.parametrize(
    "signum", [signal.SIGTERM, signal.SIGHUP, signal.SIGKILL], ids=["TERM", "HUP", "KILL"]
)
def test_interrupted_validation_resumes(tmp_path, signum):
    out = tmp_path / "val"
    done = out / "checks" / "conservation.json"
    proc = start_command(
        [
            "validate",
            "--tiny",
            "--only",
            "conservation",
            "--only",
            "hard_disk_equilibrium",
            "-o",
            str(out),
        ]
    )
    children = Descendants(proc.pid)
    try:
        run_until(proc, children, done.exists)
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    children.assert_all_gone(timeout=5.0)
    if signum == signal.SIGKILL:
        assert proc.returncode == -signal.SIGKILL
    else:
        text = err.decode()
        assert proc.returncode == 128 + signum, text
        assert "Traceback" not in text
        assert "again to resume" in text.strip().splitlines()[-1]
        assert not list(out.rglob(".*.tmp"))
    assert not (out / "checks" / "hard_disk_equilibrium.json").exists()  # stopped mid-way
    kept = done.stat().st_mtime_ns, done.read_bytes()
    json.loads(kept[1])  # complete
    logged = []
    run_validation(
        out,
        Settings.named("tiny"),
        only=["conservation", "hard_disk_equilibrium"],
        log=logged.append,
    )
    assert logged[0].startswith("  kept  conservation")
    assert (done.stat().st_mtime_ns, done.read_bytes()) == kept
    assert (out / "checks" / "hard_disk_equilibrium.json").exists()
