"""One run: a (model, parameters, seed) triple, its hash, and the function that runs it.

A task is plain, JSON-able data. :func:`run_task` is the only thing a worker executes: it builds
the parameter object, runs the model, writes the result file atomically, and returns a small
dict (the summary row, or the error) rather than the result itself, so that only a few
kilobytes per task travel back to the client.

The sweeps and the figure recipes share this one task type. A figure's run differs from a
sweep's in two optional fields: ``batches`` (the run is cut into consecutive blocks, or made of
merged replicas, whose per-block histograms and counters go into ``result.series["batch_*"]``
for jackknife errors; it is part of the hash), and ``label`` (a readable prefix of the file
name, not part of the hash). A sweep task has neither, and its key and file name are what they
always were.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from granulargas.errors import ParameterError

__all__ = ["RUNS_DIR", "Task", "derive_seed", "execute", "point_entropy", "run_task", "task_key"]

#: Folder of the result files inside a sweep directory.
RUNS_DIR = "runs"
#: Hex digits of the SHA-256 kept in a task's key (64 bits: no collision in any sweep).
KEY_DIGITS = 16


def _canonical_json(data) -> str:
    # sort_keys and fixed separators make the text, hence the hash, independent of the order
    # in which the sweep file listed the parameters; floats are written by repr (exact).
    return json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=True)


def task_key(model: str, params: dict, seed: int, batches: int | None = None) -> str:
    """Hash naming a run: the first 16 hex digits of SHA-256 of its canonical description.

    Parameters
    ----------
    model : str
        ``"edmd"`` or ``"meanfield"``.
    params : dict
        Canonical parameters (:func:`granulargas.sweep.models.canonical_params`).
    seed : int
        The run's seed.
    batches : int, optional
        Blocks (EDMD) or replicas (mean field) of a batched run; None for a plain run, whose
        description (hence key) is the same as before batched runs existed.

    Returns
    -------
    str
        16 lowercase hex digits.
    """
    desc = {"model": model, "params": params, "seed": int(seed)}
    if batches is not None:
        desc["batches"] = int(batches)
    text = _canonical_json(desc)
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


def _slug(label: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.=-]+", "_", str(label)).strip("_")


@dataclass(frozen=True)
class Task:
    """One run: of a sweep, or of a figure recipe.

    Parameters
    ----------
    key : str
        :func:`task_key` of (model, params, seed[, batches]); names the result file
        ``runs/<key>.h5`` (``runs/<label>-<key>.h5`` with a label).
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
    batches : int, optional
        Batched run (see the module notes): blocks of an EDMD run, replicas of a mean-field
        curve, >= 1. None: a plain run.
    label : str
        Readable prefix of the file name (letters, digits, ``_.=-``); not hashed.

    Notes
    -----
    Use :meth:`make` to build a task from a parameter object: it computes the key.
    """

    key: str
    model: str
    params: dict
    seed: int
    seed_index: int
    point: dict = field(default_factory=dict)
    batches: int | None = None
    label: str = ""

    @classmethod
    def make(
        cls,
        model: str,
        params,
        seed: int,
        *,
        batches: int | None = None,
        label: str = "",
        seed_index: int = 0,
        point: dict | None = None,
    ) -> Task:
        """A task with its key, from a parameter object (or a dict of its fields).

        Parameters
        ----------
        model : {"edmd", "meanfield"}
        params : SimulationParams, MeanFieldParams or dict
            Validated by constructing the parameter object when a dict is given.
        seed : int
        batches : int, optional
            >= 1 for a batched run.
        label : str, optional
            Readable prefix of the file name.
        seed_index : int, optional
        point : dict, optional

        Raises
        ------
        ParameterError
            For ``batches`` < 1 (or not an integer).
        """
        from granulargas.errors import ParameterError
        from granulargas.sweep.models import canonical_params, make_params, params_class

        cls_ = params_class(model)  # refuses an unknown model
        if not isinstance(params, dict | cls_):
            raise ParameterError(
                f"params of a {model} task must be a {cls_.__name__} or a "
                f"dict, got {type(params).__name__}"
            )
        if batches is not None:
            if isinstance(batches, bool) or int(batches) != batches or batches < 1:
                raise ParameterError(f"batches must be an integer >= 1, got {batches!r}")
            batches = int(batches)
        if isinstance(params, dict):
            params = make_params(model, params)
        canon = canonical_params(params)
        return cls(
            task_key(model, canon, seed, batches),
            model,
            canon,
            int(seed),
            int(seed_index),
            dict(point or {}),
            batches,
            _slug(label),
        )

    @property
    def file(self) -> str:
        """Result file relative to the sweep directory."""
        name = f"{self.label}-{self.key}" if self.label else self.key
        return f"{RUNS_DIR}/{name}.h5"

    def parameters(self):
        """The parameter object (:func:`granulargas.sweep.models.make_params`)."""
        from granulargas.sweep.models import make_params

        return make_params(self.model, self.params)

    def to_dict(self) -> dict:
        out = {
            "key": self.key,
            "file": self.file,
            "model": self.model,
            "seed_index": self.seed_index,
            "seed": self.seed,
            "point": self.point,
            "params": self.params,
        }
        # Only when set: a sweep's manifest keeps exactly its old form.
        if self.batches is not None:
            out["batches"] = self.batches
        if self.label:
            out["label"] = self.label
        return out

    @classmethod
    def from_dict(cls, data: dict) -> Task:
        batches = data.get("batches")
        return cls(
            key=data["key"],
            model=data["model"],
            params=data["params"],
            seed=int(data["seed"]),
            seed_index=int(data["seed_index"]),
            point=data.get("point", {}),
            batches=None if batches is None else int(batches),
            label=data.get("label", ""),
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
    t0 = time.perf_counter()
    try:
        result = execute(task)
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


def execute(task: Task):
    """Run ``task`` here and return its :class:`~granulargas.api.result.Result` (no file).

    A plain task calls the model's run function. A batched EDMD task drives one
    :class:`~granulargas.api.simulate.Simulation` exactly as
    :func:`~granulargas.api.simulate.simulate` does, reading the cumulative histogram and
    counters at ``batches`` evenly spaced points of the sampling phase; their differences are
    the per-batch arrays. A batched mean-field task is ``batches`` runs with seeds spawned from
    ``seed``, on identical bin edges (the model's range depends only on its parameters),
    merged exactly.
    """
    from granulargas.sweep.models import make_params, model_runner

    params = make_params(task.model, task.params)
    if task.batches is None:
        return model_runner(task.model)(params, seed=task.seed)
    if task.model == "edmd":
        return _batched_edmd(params, task.seed, task.batches)
    if task.model == "meanfield":
        return _replicated_meanfield(params, task.seed, task.batches)
    raise ParameterError(f"model {task.model!r} has no batched runs")


#: Keys of the per-batch arrays in ``result.series`` (``batch_time``: EDMD only).
BATCH_SERIES = (
    "batch_counts",
    "batch_moments",
    "batch_frames",
    "batch_collisions",
    "batch_heatings",
    "batch_time",
)


def _batched_edmd(params, seed: int, nb: int):
    import numpy as np

    from granulargas.api.simulate import Simulation

    wall0 = time.perf_counter()
    sim = Simulation(params, seed)
    marks = []

    def mark(r):
        h, s = r.histogram, r.scalars
        marks.append(
            (
                h.counts.copy(),
                h.moments.copy(),
                h.frames,
                s["collisions_sampled"],
                s.get("heatings_sampled", 0),
                s["time_sampled"],
            )
        )

    def step() -> bool:
        # Batch edges at fixed fractions of the sampling phase, marked at the first series
        # point (fixed collision counts) at or past each, where the kernel stops (the test
        # below is the one it makes), so the edges are reproducible from the seed.
        _, total = sim.progress
        if next_b < nb and math.isfinite(total) and total > 0:
            return sim.step(until_progress=next_b * total / nb)
        return sim.step()

    next_b = 1
    while step():
        done, total = sim.progress
        while next_b < nb and math.isfinite(total) and total > 0 and done >= next_b * total / nb:
            mark(sim.result())
            next_b += 1
    while len(marks) < nb - 1:  # a run shorter than its batch grid: empty batches
        mark(sim.result())
    result = sim.result(wall_time=time.perf_counter() - wall0)
    mark(result)
    cum = [np.array([m[k] for m in marks]) for k in range(len(BATCH_SERIES))]
    for name, c in zip(BATCH_SERIES, cum, strict=True):
        result.series[name] = np.diff(c, axis=0, prepend=np.zeros_like(c[:1]))
    result.meta["batches"] = nb
    return result


def _replicated_meanfield(params, seed: int, nb: int):
    import numpy as np

    from granulargas.api.meanfield import meanfield
    from granulargas.api.result import Result

    wall0 = time.perf_counter()
    seeds = [
        int(s.generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))
        for s in np.random.SeedSequence(seed).spawn(nb)
    ]
    runs = [meanfield(params, seed=s) for s in seeds]
    hists = []
    for r in runs:
        assert r.histogram is not None  # meanfield() always returns its histogram
        hists.append(r.histogram)
    hist = hists[0]
    for h in hists[1:]:
        hist = hist.merge(h)
    collisions = sum(int(r.scalars["collisions"]) for r in runs)
    heatings = sum(int(r.scalars["heatings"]) for r in runs)
    q_pair = heatings / collisions if collisions > 0 else math.nan
    first = runs[0].scalars
    scalars = {
        "q": 0.5 * q_pair,
        "q_pair": q_pair,
        "collisions": collisions,
        "heatings": heatings,
        "temperature": hist.temperature,
        "temperature_theory": first["temperature_theory"],
        "a2_theory": first["a2_theory"],
        "replicas": nb,
        "replica_seeds": seeds,
        "wall_time_s": time.perf_counter() - wall0,
    }
    series = {
        "batch_counts": np.array([h.counts for h in hists]),
        "batch_moments": np.array([h.moments for h in hists]),
        "batch_frames": np.array([h.frames for h in hists]),
        "batch_collisions": np.array([r.scalars["collisions"] for r in runs]),
        "batch_heatings": np.array([r.scalars["heatings"] for r in runs]),
    }
    out_params = {**params.to_dict(), "seed": seed, "replicas": nb}
    meta = dict(runs[0].meta)
    meta.update(wall_time_s=scalars["wall_time_s"], batches=nb)
    return Result(
        kind="meanfield",
        params=out_params,
        scalars=scalars,
        histogram=hist,
        series=series,
        meta=meta,
    )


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
