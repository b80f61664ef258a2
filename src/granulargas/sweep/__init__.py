"""Parameter sweeps: a grid of (parameters, seed) tasks, one result file each.

Serial, on a local pool of worker processes, or on any Dask scheduler (a SLURM cluster through
dask-jobqueue, for instance). Every task is named by a hash of its parameters and seed and
writes its file atomically, so an interrupted sweep resumes by running only what is missing;
seeds derive from one root seed with :class:`numpy.random.SeedSequence`, so results do not
depend on how many workers ran them or in which order. See ``docs/sweeps.md``.

The figure recipes run on the same machinery: :class:`RunCache` (tasks with ``batches`` and a
``label``, see :class:`Task`). SIGINT, SIGTERM and SIGHUP stop a sweep cleanly
(:class:`Interrupted`), and no worker process outlives the sweep.
"""

from granulargas.sweep.runner import Interrupted, RunCache, SweepReport, plan_sweep, run_sweep
from granulargas.sweep.spec import SweepSpec, load_spec
from granulargas.sweep.table import rebuild_summary
from granulargas.sweep.tasks import Task, derive_seed, run_task, task_key

__all__ = [
    "Interrupted",
    "RunCache",
    "SweepReport",
    "SweepSpec",
    "Task",
    "derive_seed",
    "load_spec",
    "plan_sweep",
    "rebuild_summary",
    "run_sweep",
    "run_task",
    "task_key",
]
