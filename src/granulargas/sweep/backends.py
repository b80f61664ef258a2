"""Where the tasks run: in this process, on a local Dask cluster, or on an existing scheduler.

Every back-end has the same shape: ``run(tasks, out_dir)`` yields ``(task, outcome)`` pairs as
tasks finish, in whatever order they finish. The sweep never depends on that order: each task
carries its own seed and writes its own file.

The local pool is a Dask :class:`~distributed.LocalCluster` of single-threaded worker
processes rather than :mod:`concurrent.futures`: a worker that dies (a crash, the OOM killer)
is restarted by its nanny and costs only the task it was running, where a
``ProcessPoolExecutor`` breaks and fails every pending task.

No worker outlives the command that started it. Stopped (Ctrl-C, SIGTERM, SIGHUP), the sweep
cancels its tasks and kills the local workers (:meth:`DaskBackend.cancel`) before closing the
cluster. Killed without warning (SIGKILL, a crash), it cannot, so every local worker watches
its parent (:func:`die_with_parent`, run in the worker at start-up as a Dask preload): on
Linux the kernel sends it SIGKILL when the parent dies (``prctl(PR_SET_PDEATHSIG)``), and
everywhere a thread polls the parent's pid.
"""

from __future__ import annotations

import logging
import os
import signal
import sys
import threading
import time
import uuid

from granulargas.errors import ParameterError
from granulargas.sweep.tasks import failure, run_task

__all__ = ["DaskBackend", "SerialBackend", "default_workers", "die_with_parent", "make_backend"]

#: Environment of the worker processes the sweep starts: one thread per process for Numba and
#: for any BLAS, since the parallelism is across processes.
WORKER_ENV = {
    "NUMBA_NUM_THREADS": "1",
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
}
#: Environment variable naming the process whose death ends a local worker.
PARENT_ENV = "GRANULARGAS_PARENT_PID"
#: Seconds between two checks of the parent's pid by the watching thread.
PARENT_POLL_S = 0.5
_PR_SET_PDEATHSIG = 1


def die_with_parent(parent: int | None = None) -> None:
    """End this process as soon as its parent process ends.

    On Linux ``prctl(PR_SET_PDEATHSIG, SIGKILL)`` makes the kernel kill it the moment the
    parent exits, even while a compiled kernel holds the GIL; a daemon thread also polls
    ``os.getppid()`` (the only means on other systems, effective between kernel calls).

    Parameters
    ----------
    parent : int, optional
        The pid to watch; default ``$GRANULARGAS_PARENT_PID``, else the current parent. If the
        parent is already gone (the process was re-parented), exit at once.
    """
    if parent is None:
        parent = int(os.environ.get(PARENT_ENV) or os.getppid())
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):  # no prctl: the thread below still watches
            pass
    if os.getppid() != parent:  # died before prctl took effect
        os._exit(1)

    def watch():
        while os.getppid() == parent:
            time.sleep(PARENT_POLL_S)
        os._exit(1)

    threading.Thread(target=watch, name="granulargas-parent-watch", daemon=True).start()


def dask_setup(worker) -> None:
    """Dask preload hook of the local workers: they end with the sweep's process."""
    die_with_parent()


def default_workers() -> int:
    """Cores this process may use (its CPU affinity, which SLURM and cgroups restrict)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


class SerialBackend:
    """Run every task in this process, one after the other (``workers=1``)."""

    name = "serial"

    def slots(self) -> int:
        return 1

    def run(self, tasks, out_dir: str):
        for task in tasks:
            yield task, run_task(task, out_dir)

    def cancel(self) -> None:
        pass

    def close(self) -> None:
        pass


class DaskBackend:
    """Run tasks through a :class:`distributed.Client`.

    Parameters
    ----------
    client : distributed.Client
    owned : list
        Objects to close with the back-end (the client and cluster it created), in order.
    name : str
        For messages: ``"local (K workers)"`` or the scheduler address.
    """

    def __init__(self, client, owned=(), name: str = "dask", cluster=None):
        self.client = client
        self.owned = list(owned)
        self.name = name
        self.cluster = cluster  # a LocalCluster this back-end started (its workers are ours)
        self._futures: dict = {}
        self._slots: tuple[int, float | None] = (0, None)  # (value, when measured)
        # Keys are unique per sweep call: two sweeps of the same task into different
        # directories must both run it, and a task that erred for a killed client must not be
        # answered from the scheduler's memory.
        self._token = uuid.uuid4().hex[:8]

    @classmethod
    def local(cls, workers: int) -> DaskBackend:
        """A LocalCluster of ``workers`` single-threaded processes on 127.0.0.1."""
        from distributed import Client, LocalCluster

        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            silence_logs=logging.ERROR,
            env={**WORKER_ENV, PARENT_ENV: str(os.getpid())},
            preload=[__name__],  # dask_setup: the workers die with this process
        )
        client = Client(cluster)
        return cls(client, [client, cluster], name=f"local ({workers} workers)", cluster=cluster)

    @classmethod
    def connect(cls, scheduler) -> DaskBackend:
        """Connect to an existing scheduler.

        Parameters
        ----------
        scheduler : str, distributed.Client or a cluster object
            An address (``tcp://host:port``), a scheduler file (a path to the JSON file that
            ``dask scheduler --scheduler-file`` writes), a client (used as it is, not closed),
            or a cluster (``LocalCluster``, ``dask_jobqueue.SLURMCluster``, ...).
        """
        from distributed import Client

        if isinstance(scheduler, Client):
            if scheduler.scheduler is None:  # a closed Client, or an asynchronous one not awaited
                raise ParameterError(
                    f"scheduler: the Dask Client {scheduler.id} is not connected to a scheduler "
                    f"(status {scheduler.status!r})"
                )
            return cls(scheduler, [], name=str(scheduler.scheduler.address))
        if isinstance(scheduler, str | os.PathLike):
            text = os.fspath(scheduler)
            if os.path.isfile(text):
                client = Client(scheduler_file=text, timeout="30s")
            else:
                if "://" not in text and ":" not in text:
                    raise ParameterError(
                        f"scheduler must be an address tcp://HOST:PORT or a "
                        f"scheduler file, got {text!r}"
                    )
                try:
                    client = Client(text, timeout="30s")
                except OSError as exc:
                    raise ParameterError(
                        f"cannot connect to the Dask scheduler at {text} ({exc})"
                    ) from exc
            assert client.scheduler is not None  # Client() returned: it is connected
            return cls(client, [client], name=str(client.scheduler.address))
        if hasattr(scheduler, "scheduler_address"):  # a cluster object
            client = Client(scheduler)
            return cls(client, [client], name=str(scheduler.scheduler_address))
        raise ParameterError(
            f"scheduler must be an address, a scheduler file, a Client or a "
            f"cluster, got {type(scheduler).__name__}"
        )

    def slots(self) -> int:
        """Worker threads of the cluster (re-read every few seconds: clusters scale)."""
        value, when = self._slots
        now = time.monotonic()
        if when is None or now - when > 5.0:
            try:
                value = sum(self.client.nthreads().values())
            except Exception:  # a lost scheduler shows up in the futures, not here
                pass
            self._slots = (value, now)
        return value

    def run(self, tasks, out_dir: str):
        from distributed import as_completed

        futures = {}
        for task in tasks:
            fut = self.client.submit(
                run_task, task, out_dir, pure=False, key=f"granulargas-{task.key}-{self._token}"
            )
            futures[fut] = task
        self._futures = futures
        for fut in as_completed(list(futures)):
            task = futures.pop(fut)
            try:
                outcome = fut.result()
            except Exception as exc:  # KilledWorker, a lost connection, ...
                outcome = failure(task, exc)
            fut.release()
            yield task, outcome

    def cancel(self) -> None:
        """Withdraw the tasks not finished yet and stop the local workers (Ctrl-C, SIGTERM).

        A task already running on a worker of an existing scheduler cannot be stopped from
        here: it runs to its end there and writes its (complete) file, which the next sweep
        then finds. The local workers are this process's own: they are killed (their
        unfinished files are temporaries, removed by the caller), rather than asked to close,
        which waits for the running tasks' kernels to return.
        """
        # The workers are killed on purpose below: this process's comms to them then close,
        # which distributed logs (at INFO, with a traceback) from its background threads while
        # the command is printing its interruption message. That is shutdown noise, not news.
        for name in ("distributed", "distributed.batched", "distributed.comm"):
            logging.getLogger(name).setLevel(logging.CRITICAL)
        if self._futures:
            try:
                self.client.cancel(list(self._futures), force=True)
            except Exception:
                pass
            self._futures = {}
        if self.cluster is not None:
            for nanny in list(getattr(self.cluster, "workers", {}).values()):
                try:
                    nanny.auto_restart = False
                    pid = nanny.pid
                    if pid:
                        os.kill(pid, signal.SIGKILL)
                except (AttributeError, ProcessLookupError, PermissionError):
                    pass

    def local_pids(self) -> list[int]:
        """Pids of the local worker processes (empty for an existing scheduler)."""
        if self.cluster is None:
            return []
        return [n.pid for n in getattr(self.cluster, "workers", {}).values() if n.pid]

    def close(self) -> None:
        for obj in self.owned:
            try:
                obj.close()
            except Exception:  # closing a half-dead cluster must not hide the real error
                pass


def make_backend(workers: int | None = None, scheduler=None, ntasks: int | None = None):
    """The back-end for ``workers`` / ``scheduler`` (see :func:`granulargas.sweep.run_sweep`).

    Raises
    ------
    ValueError
        For ``workers`` < 1, or both ``workers`` and ``scheduler``.
    """
    check_backend_args(workers, scheduler)
    if scheduler is not None:
        return DaskBackend.connect(scheduler)
    if workers is None:
        workers = default_workers()
    if ntasks is not None:
        workers = min(workers, max(1, ntasks))  # no idle processes for a short sweep
    if workers == 1:
        return SerialBackend()
    return DaskBackend.local(workers)


def check_backend_args(workers, scheduler) -> None:
    """Refuse impossible back-end arguments before any work starts."""
    if workers is not None:
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise ParameterError(f"workers must be an integer >= 1, got {workers!r}")
        if scheduler is not None:
            raise ParameterError(
                "give workers or scheduler, not both (an existing scheduler has its own workers)"
            )
