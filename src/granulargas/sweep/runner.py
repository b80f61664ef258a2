"""Running tasks: ``run_sweep`` (plan, skip what is done, run the rest, record everything),
:class:`RunCache` (the figures' cached runs, on the same store and back-ends), and how both
stop on a signal.
"""

from __future__ import annotations

import _weakrefset
import functools
import os
import signal
import sys
import threading
import time
import weakref
from collections.abc import Callable, Iterable, Sequence
from contextlib import AbstractContextManager, contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, overload

from granulargas.errors import Interrupted, RunsFailedError
from granulargas.io.atomic import RETRY_SIGNAL
from granulargas.sweep.backends import check_backend_args, make_backend
from granulargas.sweep.spec import load_spec
from granulargas.sweep.store import SweepDir
from granulargas.sweep.table import collect_rows, row_for, write_summary
from granulargas.sweep.tasks import Task, summary_of

if TYPE_CHECKING:
    from granulargas.api.result import Result
    from granulargas.sweep.backends import DaskBackend, SerialBackend

__all__ = [
    "Interrupted",
    "RunCache",
    "SweepReport",
    "close_backend",
    "interruptible",
    "plan_sweep",
    "run_sweep",
    "stop_on_signals",
]

#: Signals that stop a sweep or a reproduction cleanly (Ctrl-C, kill / scancel, a closed
#: terminal or ssh session).
STOP_SIGNALS = tuple(
    getattr(signal, n) for n in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, n)
)


def _drain(fd) -> list[int]:
    out = []
    while fd is not None:
        try:
            data = os.read(fd, 512)
        except (BlockingIOError, OSError):
            break
        if not data:
            break
        out += list(data)
    return out


#: Code that a raised ``Interrupted`` must not cut off half-way: Numba's compiler and
#: dispatchers, llvmlite, h5py, an import in progress, and the weak-reference callbacks the
#: garbage collector runs anywhere (an exception there is printed and dropped: the signal was
#: lost and a sweep ran to its end, seen once in 150 interrupted sweeps). Cut off half-way,
#: such code may leave C state broken; that is the likeliest cause of the SIGSEGV one
#: interrupted serial sweep of the test suite died of (not reproduced here in 150 tries).
_FRAGILE_PACKAGES = ("numba", "llvmlite", "h5py")
_FRAGILE_FILES = ("<frozen importlib", weakref.__file__, _weakrefset.__file__)
#: Where an interrupt may be raised: this package's own code (every file it writes is written
#: atomically with the stopping signals held back), and the blocking waits of ``threading``
#: (a Dask sweep's main thread waits there for its futures).
_PACKAGE = os.path.dirname(os.path.dirname(__file__))
_INTERRUPTIBLE = (
    _PACKAGE + os.sep,
    str(Path(_PACKAGE).resolve()) + os.sep,
    threading.__file__,
)
#: First and longest wait before a held signal is tried again.
_RETRY_S = (0.01, 0.2)


@functools.cache
def _fragile_prefixes() -> tuple[str, ...]:
    """Folders of the fragile packages (found without importing them) and fragile files."""
    import importlib.util

    out = list(_FRAGILE_FILES)
    for name in _FRAGILE_PACKAGES:
        try:
            spec = importlib.util.find_spec(name)
        except (ImportError, ValueError):
            continue
        for folder in (spec.submodule_search_locations or []) if spec else []:
            out.append(str(Path(folder).resolve()) + os.sep)
            out.append(str(folder) + os.sep)
    return tuple(out)


def interruptible(frame, outer=None) -> bool:
    """Whether a signal's ``Interrupted`` may be raised in ``frame`` (the one it arrived in).

    Yes when that frame is this package's or a ``threading`` wait, no frame on the way out to
    ``outer`` (the frame that entered :func:`stop_on_signals`; the whole stack if None) is
    fragile code (:data:`_FRAGILE_PACKAGES`, an import, a weak-reference callback), and the
    main thread does not hold the stopping signals back (a file being written:
    :func:`granulargas.io.atomic.signals_deferred`). The last test is needed because a
    process-directed signal goes to any thread that does not block it (NumPy's BLAS starts
    some), and Python then runs the handler in the main thread all the same.
    """
    if frame is None or not frame.f_code.co_filename.startswith(_INTERRUPTIBLE):
        return False
    if not signal.pthread_sigmask(signal.SIG_BLOCK, []).isdisjoint(STOP_SIGNALS):
        return False
    fragile = _fragile_prefixes()
    f = frame
    while f is not None and f is not outer:
        if f.f_code.co_filename.startswith(fragile):
            return False
        f = f.f_back
    return True


def _poke(thread_id: int) -> None:
    try:
        signal.pthread_kill(thread_id, RETRY_SIGNAL)
    except (OSError, ValueError):  # the main thread is gone: nothing left to stop
        pass


class _StopRequests:
    """The state of one :func:`stop_on_signals` block: its handlers and the signal it holds."""

    def __init__(self, outer):
        self.outer = outer  # the frame that entered the block
        self.received: list[int] = []
        self.fd_seen: list[int] = []  # stop signals read back from the wakeup fd
        self.pending: list[int] = []  # the signal held until the main thread is interruptible
        self.raised: int | None = None  # the signal last raised as Interrupted
        self.closing = False
        self.delay = _RETRY_S[0]
        self.timer: threading.Timer | None = None
        self.old = {s: signal.getsignal(s) for s in (*STOP_SIGNALS, RETRY_SIGNAL)}
        self.old_hook = sys.unraisablehook
        self.rfd: int | None = None
        self.wfd: int | None = None
        self.old_wakeup = -1

    def install(self) -> None:
        try:
            self.rfd, self.wfd = os.pipe()
            os.set_blocking(self.rfd, False)
            os.set_blocking(self.wfd, False)
            self.old_wakeup = signal.set_wakeup_fd(self.wfd, warn_on_full_buffer=False)
        except (OSError, ValueError):
            for fd in (self.rfd, self.wfd):  # a pipe opened before the failure is not leaked
                if fd is not None:
                    os.close(fd)
            self.rfd = self.wfd = None
        sys.unraisablehook = self.unraisable
        signal.signal(RETRY_SIGNAL, self.poked)
        for s in STOP_SIGNALS:
            signal.signal(s, self.handler)

    def uninstall(self) -> int | None:
        """Restore what :meth:`install` replaced; return the signal still held, if any.

        Never raises for a signal: one arriving now is only noted (and raised by the caller
        after the clean-up)."""
        self.closing = True
        if self.timer is not None:
            self.timer.cancel()
            self.timer.join()
        # Held back while the handlers are swapped, so that none arrives half-way (the old
        # SIGINT handler raising in here, SIGTERM left on this one); one sent meanwhile to this
        # thread is taken from the queue and noted.
        mask = signal.pthread_sigmask(signal.SIG_BLOCK, (*STOP_SIGNALS, RETRY_SIGNAL))
        try:
            for s, h in self.old.items():
                signal.signal(s, h if h is not None else signal.SIG_DFL)
            sys.unraisablehook = self.old_hook
            if self.rfd is not None and self.wfd is not None:  # both or neither
                signal.set_wakeup_fd(self.old_wakeup)
                os.close(self.rfd)
                os.close(self.wfd)
            waiting = signal.sigpending() & set(STOP_SIGNALS)
            while waiting:
                got = signal.sigtimedwait(waiting, 0)
                if got is None:
                    break
                if not self.pending:
                    self.pending.append(got.si_signo)
                waiting.discard(got.si_signo)
            if RETRY_SIGNAL in signal.sigpending():
                signal.sigtimedwait({RETRY_SIGNAL}, 0)
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        return self.pending[0] if self.pending else None

    def seen(self) -> int:
        """The stopping signal that really arrived (read back from the wakeup fd)."""
        self.fd_seen += [n for n in _drain(self.rfd) if n in STOP_SIGNALS]
        got = self.fd_seen + self.received
        return got[0] if got else signal.SIGINT

    def handler(self, signum, frame):
        self.received.append(signum)
        # every signal is written to the wakeup fd, whichever handler took it (simulate's)
        self.fd_seen += [n for n in _drain(self.rfd) if n in STOP_SIGNALS]
        if self.closing:
            if not self.pending:
                self.pending.append(signum)
            return
        if self.pending or len(self.fd_seen) > 1:
            # a second signal while the first is held or acted on: stop at once
            signal.signal(signum, signal.SIG_DFL)
            signal.raise_signal(signum)
            return
        self.pending.append(signum)
        self.attempt(frame)

    def poked(self, signum, frame):
        if self.pending and not self.closing:
            self.attempt(frame)
        elif callable(outer := self.old[RETRY_SIGNAL]):  # an enclosing block's retry
            outer(signum, frame)

    def attempt(self, frame) -> None:
        """Raise the held signal here if it is safe, hand it on, or try again later."""
        current = signal.getsignal(self.pending[0])
        if current != self.handler:  # (a bound method: a new object at each access)
            if callable(current):
                # Code inside installed a handler of its own since (``simulate``, which stops
                # between two steps and checkpoints): the signal is its to act on.
                current(self.pending.pop(), frame)
            return  # (SIG_IGN or SIG_DFL set inside: held until the block ends)
        if not interruptible(frame, self.outer):
            self.retry()
            return
        self.raised = self.pending.pop()
        for s in STOP_SIGNALS:  # a second signal: no more clean-up, just stop
            signal.signal(s, signal.SIG_DFL)
        raise Interrupted(self.raised)

    def retry(self) -> None:
        """Poke the main thread after a while (10 ms, doubling up to 200 ms). Sent to the
        thread, the poke waits while it writes a file (``signals_deferred`` holds it too)."""
        if self.timer is not None:
            self.timer.cancel()
        self.timer = threading.Timer(self.delay, _poke, (threading.main_thread().ident,))
        self.timer.daemon = True
        self.timer.start()
        self.delay = min(2.0 * self.delay, _RETRY_S[1])

    def unraisable(self, info) -> None:
        """An Interrupted raised in a finalizer or callback was dropped: hold it again."""
        if isinstance(info.exc_value, Interrupted) and self.raised is not None:
            if not self.closing and not self.pending:
                for s in STOP_SIGNALS:
                    signal.signal(s, self.handler)
                self.pending.append(self.raised)
                self.raised = None
                self.retry()
            return
        self.old_hook(info)


@contextmanager
def stop_on_signals():
    """SIGINT, SIGTERM and SIGHUP raise :class:`Interrupted` in the main thread.

    The code inside then cleans up on its way out (tasks cancelled, workers stopped, summary
    written). The exception is raised only where it cannot leave another library half-way
    (:func:`interruptible`): a signal that arrives while the main thread runs Numba, h5py, an
    import or a garbage collector's callback, or writes a file, is held and tried again when
    the main thread is poked (:data:`granulargas.io.atomic.RETRY_SIGNAL`, sent to it 10 ms
    later, then after 20, 40, ... up to every 200 ms) until it is back in this package's code;
    code inside that installed a handler of its own since (``simulate``'s, which stops
    between two steps) gets it there. (A Numba compilation holds it to its end.) An
    ``Interrupted`` that a finalizer dropped is held again. A second signal while the first is
    held, or while the code inside cleans up, takes the default action (the process dies at
    once; its workers follow by themselves:
    :func:`granulargas.sweep.backends.die_with_parent`). A signal still held when the block
    ends, normally or by an exception, is raised as :class:`Interrupted` on its way out.

    A plain ``KeyboardInterrupt`` raised inside, e.g. by another handler that turned SIGTERM
    into one, leaves as :class:`Interrupted` with the signal that really arrived: the signal
    numbers are read back from a wakeup fd, which the interpreter writes whichever Python
    handler is installed. Outside the main thread this does nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    # frames: 0 this generator, 1 contextlib's __enter__, 2 the code that entered the block
    stop = _StopRequests(sys._getframe(2))
    stop.install()
    try:
        yield
    except Interrupted:
        raise
    except KeyboardInterrupt:
        raise Interrupted(stop.seen()) from None
    except (Exception, SystemExit) as exc:
        if stop.pending:
            raise Interrupted(stop.pending[0]) from exc
        raise
    finally:
        held = stop.uninstall()
    if held is not None:
        raise Interrupted(held)


def execute_tasks(d: SweepDir, backend, todo: Sequence[Task]):
    """Run ``todo`` on ``backend`` and keep the store's records; yields ``(task, outcome)``.

    A success whose file the client cannot see is turned into a failure (the directory is not
    shared with the workers); a failure is recorded in ``failed/<key>.json``, a success
    clears an earlier record.
    """
    for task, outcome in backend.run(todo, str(d.root)):
        if outcome["status"] == "ok" and not d.task_path(task).is_file():
            outcome = {
                "key": task.key,
                "status": "failed",
                "error": (
                    f"the worker wrote {task.file} but it is not in {d.root}: the "
                    "sweep directory must be on a file system shared by all workers"
                ),
                "wall_s": outcome.get("wall_s", float("nan")),
            }
        if outcome["status"] == "ok":
            d.clear_failure(task.key)
        else:
            d.write_failure(task, outcome)
        yield task, outcome


def stop_backend(d: SweepDir, backend) -> None:
    """After an interrupt: cancel the back-end's tasks, stop its local workers, and remove the
    temporaries they left (only this process's workers wrote them; the workers of an existing
    scheduler may still be finishing a file, so theirs stay until the next sweep starts)."""
    if backend is None:
        return
    local = getattr(backend, "cluster", None) is not None
    pids = backend.local_pids() if local else []
    backend.cancel()
    if local or backend.name == "serial":
        _wait_dead(pids, 5.0)
        d.remove_temporaries()


def close_backend(d: SweepDir, backend) -> None:
    """Close ``backend``; stopped by a signal while it closes, stop it as after an interrupt.

    A LocalCluster's close cut off half-way left its workers running, and distributed's exit
    hook then waited 10 s for them.
    """
    try:
        backend.close()
    except KeyboardInterrupt:
        stop_backend(d, backend)
        raise


def _wait_dead(pids, timeout: float) -> None:
    """Wait until the killed workers stopped running (a zombie writes nothing more)."""
    import psutil  # a dependency of distributed

    end = time.monotonic() + timeout
    for pid in pids:
        while time.monotonic() < end:
            try:
                if psutil.Process(pid).status() == psutil.STATUS_ZOMBIE:
                    break
            except psutil.Error:
                break
            time.sleep(0.02)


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
        assert self.bar is not None  # called only with the bar enabled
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


class RunCache:
    """Results of tasks, each computed once into ``directory/runs`` and loaded thereafter.

    The figure recipes' runs: the same tasks (:class:`~granulargas.sweep.tasks.Task`, usually
    batched and labelled), the same store (:class:`~granulargas.sweep.store.SweepDir`: files
    named by the task hash, written atomically, failures in ``failed/``) and the same
    back-ends as :func:`run_sweep`, without a manifest or a summary table. A task whose file
    is there is loaded; the others are computed, in parallel when ``workers`` > 1.

    Parameters
    ----------
    directory : path
        The output directory; result files go to ``directory/runs``.
    workers : int
        Local worker processes (a Dask ``LocalCluster``, started at the first call that has
        more than one task to compute). 1 runs in this process. Not with ``scheduler``.
    scheduler : str, distributed.Client or cluster, optional
        An existing Dask scheduler instead (see :func:`run_sweep`).
    log : callable, optional
        Called with one line of text per run started / finished.
    order : callable, optional
        ``order(task)`` -> a number; tasks to compute are submitted largest first (e.g. an
        estimate of the run time, so that no core idles on a straggler at the end).

    Notes
    -----
    Used as a context manager it holds the directory's lock (a second reproduction into the
    same directory is refused) and stops its workers on leaving. Results do not depend on
    ``workers``: a run depends only on its task. The attribute ``computed`` lists
    ``(label, seconds)`` of every run computed (not loaded).
    """

    def __init__(
        self,
        directory,
        workers: int | None = 1,
        scheduler=None,
        log: Callable[[str], None] | None = None,
        order: Callable[[Task], float] | None = None,
    ):
        check_backend_args(workers, scheduler)
        self.store = SweepDir(directory)
        self.workers = workers
        self.scheduler = scheduler
        self.log = log or (lambda line: None)
        self.order = order
        self.computed: list[tuple[str, float]] = []
        self._memo: dict[str, Result] = {}
        self._backend: SerialBackend | DaskBackend | None = None
        self._lock: AbstractContextManager[None] | None = None

    @property
    def loaded(self) -> int:
        """Distinct runs held (loaded or computed)."""
        return len(self._memo)

    def path(self, task: Task) -> Path:
        """Where the result file of ``task`` lives."""
        return self.store.task_path(task)

    def __enter__(self) -> RunCache:
        self._lock = self.store.lock()
        self._lock.__enter__()
        self.store.remove_temporaries()
        return self

    def __exit__(self, *exc) -> None:
        try:
            self.close()
        finally:
            if self._lock is not None:
                lock, self._lock = self._lock, None
                lock.__exit__(None, None, None)

    def close(self) -> None:
        """Stop the workers (if any were started)."""
        if self._backend is not None:
            backend, self._backend = self._backend, None
            close_backend(self.store, backend)

    @overload
    def run(self, tasks: Task) -> Result: ...
    @overload
    def run(self, tasks: Sequence[Task]) -> list[Result]: ...

    def run(self, tasks: Sequence[Task] | Task) -> Result | list[Result]:
        """Results of ``tasks`` (loaded when their file is there, else computed), in order."""
        if isinstance(tasks, Task):
            return self.run([tasks])[0]
        tasks = list(tasks)
        todo, seen = [], set()
        for t in tasks:
            if t.key in self._memo or t.key in seen:
                continue
            seen.add(t.key)
            result = self.store.load_result(t)
            if result is None:
                if self.path(t).exists():
                    self.log(f"  rerun {t.label}: {t.file} is not a complete result of it")
                todo.append(t)
            else:
                self._memo[t.key] = result
        self._compute(todo)
        for t in todo:
            result = self.store.load_result(t)
            if result is None:
                raise RuntimeError(f"{t.label or t.key}: no complete result in {self.path(t)}")
            self._memo[t.key] = result
        return [self._memo[t.key] for t in tasks]

    def prefetch(self, tasks: Iterable[Task]) -> None:
        """Compute (in parallel) whatever of ``tasks`` has no file yet, without loading it."""
        todo, seen = [], set()
        for t in tasks:
            if t.key not in seen and t.key not in self._memo and not self.path(t).exists():
                todo.append(t)
            seen.add(t.key)
        self._compute(todo)

    def _compute(self, todo: list[Task]) -> None:
        if not todo:
            return
        if self.order is not None:
            todo = sorted(todo, key=self.order, reverse=True)
        backend: SerialBackend | DaskBackend
        if self._backend is None and len(todo) == 1 and self.scheduler is None:
            from granulargas.sweep.backends import SerialBackend

            backend = SerialBackend()  # one run: not worth starting the workers for
        else:
            if self._backend is None:
                self._backend = make_backend(self.workers, self.scheduler)
            backend = self._backend
        for t in todo:
            self.log(f"  run   {t.label or t.key}")
        errors = []
        try:
            for t, outcome in execute_tasks(self.store, backend, todo):
                if outcome["status"] == "ok":
                    self.computed.append((t.label, outcome["wall_s"]))
                    self.log(f"  done  {t.label or t.key} ({outcome['wall_s']:.1f} s)")
                else:
                    errors.append(f"{t.label or t.key}: {outcome['error']}")
        except KeyboardInterrupt:
            stop_backend(self.store, backend)
            self.close()
            raise
        if errors:  # every failure, not just the first; each traceback is in failed/<key>.json
            raise RunsFailedError(
                f"{len(errors)} run(s) failed (tracebacks in {self.store.root / 'failed'}):\n  "
                + "\n  ".join(errors)
            )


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
    Interrupted
        On SIGINT (Ctrl-C), SIGTERM or SIGHUP, after the unfinished tasks were cancelled, the
        local workers stopped and the summary written (a ``KeyboardInterrupt``; its
        ``exit_status`` is 128 + the signal number).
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
    with stop_on_signals(), d.lock():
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
                for task, outcome in execute_tasks(d, backend, todo):
                    pending -= 1
                    report.ran += 1
                    if outcome["status"] == "ok":
                        rows[task.key] = row_for(task, "ok", outcome["summary"])
                    else:
                        rows[task.key] = row_for(task, "failed", error=outcome["error"])
                        report.failed[task.key] = outcome["error"]
                    bar.update(outcome["status"], min(pending, backend.slots()))
        except KeyboardInterrupt:
            stop_backend(d, backend)
            raise
        finally:
            bar.close()
            try:
                if backend is not None:
                    close_backend(d, backend)
            finally:
                # Also on Ctrl-C: the table then shows what is done and what is missing.
                report.rows = collect_rows(d, tasks, known=rows)
                write_summary(d, report.rows)
    return report
