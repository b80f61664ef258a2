"""One task of a sweep: a (model, parameters, seed) triple, its hash, and the function that runs it.

A task is plain, JSON-able data. :func:`run_task` is the only thing a worker executes: it builds
the parameter object, runs the model, writes the result file atomically, and returns a small
dict (the summary row, or the error) rather than the result itself, so that only a few
kilobytes per task travel back to the client.
"""

from __future__ import annotations

import hashlib
import json
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["RUNS_DIR", "Task", "derive_seed", "point_entropy", "run_task", "task_key"]

#: Folder of the result files inside a sweep directory.
RUNS_DIR = "runs"
#: Hex digits of the SHA-256 kept in a task's key (64 bits: no collision in any sweep).
KEY_DIGITS = 16


def _canonical_json(data) -> str:
    # sort_keys and fixed separators make the text, hence the hash, independent of the order
    # in which the sweep file listed the parameters; floats are written by repr (exact).
    return json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=True)


def task_key(model: str, params: dict, seed: int) -> str:
    """Hash naming a run: the first 16 hex digits of SHA-256 of its canonical description.

    Parameters
    ----------
    model : str
        ``"edmd"`` or ``"meanfield"``.
    params : dict
        Canonical parameters (:func:`granulargas.sweep.models.canonical_params`).
    seed : int
        The run's seed.

    Returns
    -------
    str
        16 lowercase hex digits.
    """
    text = _canonical_json({"model": model, "params": params, "seed": int(seed)})
    return hashlib.sha256(text.encode()).hexdigest()[:KEY_DIGITS]


def point_entropy(model: str, params: dict) -> int:
    """64-bit integer identifying a parameter point (seed excluded), for ``seed_scope="point"``."""
    text = _canonical_json({"model": model, "params": params})
    return int(hashlib.sha256(text.encode()).hexdigest()[:16], 16)


def derive_seed(root_seed: int, seed_index: int, point: int | None = None) -> int:
    """The integer seed of replica ``seed_index``, derived with :class:`numpy.random.SeedSequence`.

    Seed ``k`` is the ``k``-th child of ``SeedSequence(root_seed)`` (spawn key ``(k,)``), i.e.
    ``SeedSequence(root_seed).spawn(K)[k]`` for any ``K > k``. It depends on the root seed and
    the seed index only, never on the task's position in the sweep, so results are the same
    whatever the number of workers, the order of execution, or the grid around the point.

    Parameters
    ----------
    root_seed : int
        The sweep's root seed, >= 0.
    seed_index : int
        Replica number, 0 ... seeds - 1.
    point : int, optional
        Extra entropy (:func:`point_entropy`) so that every grid point gets its own stream.

    Returns
    -------
    int
        A seed in [0, 2**63) for :func:`granulargas.simulate` (which seeds its generator with
        ``SeedSequence(seed)``).
    """
    entropy = int(root_seed) if point is None else [int(root_seed), int(point)]
    ss = np.random.SeedSequence(entropy, spawn_key=(int(seed_index),))
    # 63 bits: an int64-safe seed that pandas, HDF5 attributes and --seed all take as it is.
    return int(ss.generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))


@dataclass(frozen=True)
class Task:
    """One run of a sweep.

    Parameters
    ----------
    key : str
        :func:`task_key` of (model, params, seed); names the result file ``runs/<key>.h5``.
    model : str
        ``"edmd"`` or ``"meanfield"``.
    params : dict
        Canonical parameters: every field of the parameter object, validated.
    seed : int
        Seed passed to the model.
    seed_index : int
        Replica number within the sweep.
    point : dict
        The grid values of this task (a subset of ``params``), in grid order.
    """

    key: str
    model: str
    params: dict
    seed: int
    seed_index: int
    point: dict = field(default_factory=dict)

    @property
    def file(self) -> str:
        """Result file relative to the sweep directory."""
        return f"{RUNS_DIR}/{self.key}.h5"

    def to_dict(self) -> dict:
        return {
            "key": self.key,
            "file": self.file,
            "model": self.model,
            "seed_index": self.seed_index,
            "seed": self.seed,
            "point": self.point,
            "params": self.params,
        }

    @classmethod
    def from_dict(cls, data: dict) -> Task:
        return cls(
            key=data["key"],
            model=data["model"],
            params=data["params"],
            seed=int(data["seed"]),
            seed_index=int(data["seed_index"]),
            point=data.get("point", {}),
        )


def _error_text(exc: BaseException) -> str:
    # One line: the summary table holds it in a cell, the progress report prints it.
    msg = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {msg}" if msg else type(exc).__name__


def failure(task: Task, exc: BaseException, wall_s: float = float("nan"), tb: str = "") -> dict:
    """The outcome dict of a failed task."""
    return {
        "key": task.key,
        "status": "failed",
        "error": _error_text(exc),
        "error_type": type(exc).__name__,
        "traceback": tb,
        "wall_s": wall_s,
    }


def run_task(task: Task, out_dir: str) -> dict:
    """Run one task and write its result file; never raises for a failed run.

    Executed by the workers (or in-process by the serial back-end).

    Parameters
    ----------
    task : Task
    out_dir : str
        Absolute path of the sweep directory (shared by all workers).

    Returns
    -------
    dict
        ``key``, ``status`` (``"ok"`` or ``"failed"``), ``wall_s``; for a success ``summary``
        (the flat dict of :func:`granulargas.analysis.summary.summarize`); for a failure
        ``error`` (one line, "Type: message"), ``error_type`` and ``traceback``.
        KeyboardInterrupt (Ctrl-C, SIGTERM) is not caught: it stops the sweep.
    """
    # One Numba thread per worker is set in the environment of the processes the sweep starts
    # (backends.WORKER_ENV); Numba reads it at import, so it cannot be set from here.
    from granulargas.sweep.models import make_params, model_runner

    t0 = time.perf_counter()
    try:
        params = make_params(task.model, task.params)
        result = model_runner(task.model)(params, seed=task.seed)
        path = Path(out_dir) / task.file
        from granulargas.io.hdf5 import save

        save(result, path)
    except Exception as exc:
        return failure(task, exc, time.perf_counter() - t0, traceback.format_exc())
    return {
        "key": task.key,
        "status": "ok",
        "summary": summary_of(result),
        "wall_s": time.perf_counter() - t0,
    }


def summary_of(result) -> dict:
    """:func:`~granulargas.analysis.summary.summarize`, falling back to ``result.summary()``.

    The run itself succeeded and its file is written; an analysis that cannot cope with an odd
    histogram should not turn it into a failure.
    """
    import dataclasses

    from granulargas.analysis.summary import summarize

    # A result file stores its scalars sorted by name; sorting them here too makes the row of
    # a run just finished identical, column order included, to the row rebuilt from its file.
    result = dataclasses.replace(result, scalars=dict(sorted(result.scalars.items())))
    try:
        return summarize(result)
    except Exception as exc:
        out = result.summary()
        out["summary_error"] = _error_text(exc)
        return out
