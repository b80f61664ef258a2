"""`granulargas reproduce` stopped by a signal: no process left, finished runs kept, resumes."""

import signal

import pytest

import granulargas
from tests.sweep.helpers import (
    Descendants,
    assert_untouched,
    file_states,
    finish_after_signal,
    run_until,
    start_command,
)


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGKILL], ids=["TERM", "KILL"])
def test_interrupted_reproduction_resumes(tmp_path, signum, settings):
    from granulargas.figures.reproduce import reproduce

    out = tmp_path / "repro"
    runs = out / "runs"
    # Fig. 3 alone: four runs of under a second each, then the plot and the table
    proc = start_command(
        ["reproduce", "--tiny", "--only", "fig3", "--workers", "2", "-o", str(out)]
    )
    children = Descendants(proc.pid)
    try:
        run_until(proc, children, lambda: runs.is_dir() and any(runs.glob("*.h5")))
        finish_after_signal(proc, signum)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert children.poll() >= 2  # the two workers
    children.assert_all_gone(timeout=5.0)
    finished = sorted(runs.glob("*.h5"))
    assert finished
    for path in finished:
        granulargas.load(path)
    if signum != signal.SIGKILL:
        assert not list(out.rglob(".*.tmp"))
    before = file_states(out)

    res = reproduce(out, settings, workers=1, only=["fig3"])
    assert (out / "fig3.png").stat().st_size > 1000 and "fig3" in res["checks"]
    assert len(list(runs.glob("*.h5"))) == 4
    assert_untouched(before, out)
    assert not list(out.rglob(".*.tmp"))
