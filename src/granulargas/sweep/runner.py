"""``run_sweep``: plan, skip what is done, run the rest, record everything."""

from __future__ import annotations

import signal
import sys
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from granulargas.sweep.backends import check_backend_args, make_backend
from granulargas.sweep.spec import load_spec
from granulargas.sweep.store import SweepDir
from granulargas.sweep.table import collect_rows, row_for, write_summary
from granulargas.sweep.tasks import summary_of

__all__ = ["SweepReport", "plan_sweep", "run_sweep"]


@dataclass
class SweepReport:
    """What a sweep did.

    Parameters
    ----------
    out_dir : Path
        The sweep directory.
    summary_path : Path
        ``out_dir / "summary.csv"``.
    rows : list of dict
        The rows of the summary table (planned tasks in order, then files of earlier sweeps).
    planned : int
        Tasks in the sweep.
    skipped : int
        Tasks whose complete result file was already there.
    ran : int
        Tasks run by this call.
    failed : dict of str to str
        key -> error of every planned task without a result.
    backend : str
        Where the tasks ran ("" when nothing had to run).
    grid : list of str
        The swept parameters.
    """

    out_dir: Path
    summary_path: Path
    rows: list = field(default_factory=list)
    planned: int = 0
    skipped: int = 0
    ran: int = 0
    failed: dict = field(default_factory=dict)
    backend: str = ""
    grid: list = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """True when every planned task has its result file."""
        return not self.failed

    @property
    def succeeded(self) -> int:
        return self.planned - len(self.failed)


class _Progress:
    """tqdm over tasks on stderr: done / failed / running and the ETA of what runs now."""

    def __init__(self, total: int, done: int, enabled: bool):
        self.ok = done
        self.failed = 0
        self.bar = None
        if enabled:
            from tqdm import tqdm

            # initial=done: tasks skipped as finished do not inflate the rate, hence the ETA.
            self.bar = tqdm(
                total=total,
                initial=done,
                unit="run",
                desc="sweep",
                file=sys.stderr,
                dynamic_ncols=True,
                smoothing=0.1,
            )
            self._post(0)

    def _post(self, running: int) -> None:
        self.bar.set_postfix_str(
            f"ok={self.ok} failed={self.failed} running={running}", refresh=False
        )

    def update(self, status: str, running: int) -> None:
        if status == "ok":
            self.ok += 1
        else:
            self.failed += 1
        if self.bar is not None:
            self._post(running)
            self.bar.update(1)

    def start(self, running: int) -> None:
        if self.bar is not None:
            self._post(running)
            self.bar.refresh()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


@contextmanager
def _sigterm_as_interrupt():
    """SIGTERM (kill, scancel) ends the sweep like Ctrl-C: tasks cancelled, workers stopped,
    summary written, instead of leaving worker processes behind."""

    def handler(signum, frame):
        raise KeyboardInterrupt

    try:
        old = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread: leave signals alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def plan_sweep(spec_or_path, out_dir=None) -> dict:
    """Validate a sweep and say what a run would do, without running or writing anything.

    Parameters
    ----------
    spec_or_path : SweepSpec, dict, str or path-like
    out_dir : str or path-like, optional
        If given, count the tasks already finished there.

    Returns
    -------
    dict
        ``spec`` (the :class:`SweepSpec`), ``tasks`` (list of :class:`Task`), ``done``
        (keys with a complete result file in ``out_dir``).
    """
    spec = load_spec(spec_or_path)
    tasks = spec.tasks()
    done = set()
    if out_dir is not None:
        d = SweepDir(out_dir)
        done = {t.key for t in tasks if d.load_result(t) is not None}
    return {"spec": spec, "tasks": tasks, "done": done}


def run_sweep(
    spec_or_path,
    out_dir,
    *,
    workers: int | None = None,
    scheduler=None,
    progress: bool | None = None,
    retry_failed: bool = True,
) -> SweepReport:
    """Run every task of a sweep that has no complete result file in ``out_dir`` yet.

    The sweep is validated completely (every grid point) before anything is written. Each task
    writes ``out_dir/runs/<key>.h5`` atomically; a task that fails is recorded in
    ``out_dir/failed/<key>.json`` and in the summary and does not stop the others. At the end
    (and on Ctrl-C) ``out_dir/summary.csv`` lists every planned task. Running the same sweep
    again resumes it: finished files are kept as they are, only the rest runs.

    Parameters
    ----------
    spec_or_path : SweepSpec, dict, str or path-like
        The sweep: a TOML sweep file, or a dict of the same shape (see
        :mod:`granulargas.sweep.spec`).
    out_dir : str or path-like
        The sweep directory (created if needed). With a Dask scheduler it must be on a file
        system that every worker sees under the same path.
    workers : int, optional
        Local worker processes; default: the cores this process may use. 1 runs everything
        in this process. Not with ``scheduler``.
    scheduler : str, distributed.Client or cluster, optional
        Run on an existing Dask scheduler: its address (``tcp://host:8786``), its scheduler
        file, a ``Client``, or a cluster object (``dask_jobqueue.SLURMCluster(...)``).
    progress : bool, optional
        Progress bar on stderr; default: when stderr is a terminal.
    retry_failed : bool
        Run tasks that failed in an earlier call again (default). False keeps their failure.

    Returns
    -------
    SweepReport

    Raises
    ------
    ValueError
        For a bad sweep or bad arguments, before any work starts.
    KeyboardInterrupt
        On Ctrl-C, after the unfinished tasks were cancelled and the summary written.
    """
    spec = load_spec(spec_or_path)
    tasks = spec.tasks()
    check_backend_args(workers, scheduler)
    if progress is None:
        progress = sys.stderr.isatty()
    d = SweepDir(out_dir)
    report = SweepReport(
        out_dir=d.root, summary_path=d.summary_path, planned=len(tasks), grid=list(spec.grid)
    )
    with d.lock(), _sigterm_as_interrupt():
        d.remove_temporaries()
        d.write_manifest(spec, tasks)
        rows: dict[str, dict] = {}
        todo = []
        for task in tasks:
            result = d.load_result(task)
            if result is not None:
                rows[task.key] = row_for(task, "ok", summary_of(result))
                d.clear_failure(task.key)
                continue
            if not retry_failed:
                fail = d.read_failure(task.key)
                if fail is not None:
                    rows[task.key] = row_for(task, "failed", error=fail.get("error", ""))
                    report.failed[task.key] = fail.get("error", "")
                    continue
            todo.append(task)
        report.skipped = len(tasks) - len(todo) - len(report.failed)
        bar = _Progress(len(tasks), report.skipped, progress)
        backend = None
        try:
            if todo:
                backend = make_backend(workers, scheduler, len(todo))
                report.backend = backend.name
                pending = len(todo)
                bar.start(min(pending, backend.slots()))
                for task, outcome in backend.run(todo, str(d.root)):
                    pending -= 1
                    report.ran += 1
                    if outcome["status"] == "ok" and not d.result_path(task.key).is_file():
                        outcome = {
                            "status": "failed",
                            "error": (
                                f"the worker wrote {task.file} but it is not in {d.root}: the "
                                "sweep directory must be on a file system shared by all workers"
                            ),
                        }
                    if outcome["status"] == "ok":
                        d.clear_failure(task.key)
                        rows[task.key] = row_for(task, "ok", outcome["summary"])
                    else:
                        d.write_failure(task, outcome)
                        rows[task.key] = row_for(task, "failed", error=outcome["error"])
                        report.failed[task.key] = outcome["error"]
                    bar.update(outcome["status"], min(pending, backend.slots()))
        except KeyboardInterrupt:
            if backend is not None:
                backend.cancel()
            raise
        finally:
            bar.close()
            if backend is not None:
                backend.close()
            # Also on Ctrl-C: the table then shows what is done and what is missing.
            report.rows = collect_rows(d, tasks, known=rows)
            write_summary(d, report.rows)
    return report
