"""The sweep directory: result files, failure records, manifest, summary, lock.

Layout::

    DIR/sweep.json          manifest: the spec and every planned task with its key
    DIR/summary.csv         one row per task: parameters, status, summary numbers
    DIR/runs/<key>.h5       one result file per finished task (<label>-<key>.h5 with a label)
    DIR/failed/<key>.json   error of a failed task
    DIR/.lock               held (flock) while a sweep runs in DIR

Every file is written under a temporary name (``.<name>.<pid>.tmp``) and renamed when complete,
so a name without the dot prefix is always a complete file; a temporary left by a killed run is
never mistaken for a result and is removed when the next sweep starts.
"""

from __future__ import annotations

import json
import math
import time
from contextlib import contextmanager
from pathlib import Path

from granulargas.errors import ParameterError, ResultFileError
from granulargas.io.atomic import atomic_write_text
from granulargas.sweep.tasks import KEY_DIGITS, RUNS_DIR, Task

__all__ = ["FAILED_DIR", "MANIFEST", "SUMMARY", "SweepDir"]

MANIFEST = "sweep.json"
SUMMARY = "summary.csv"
FAILED_DIR = "failed"
LOCK = ".lock"
MANIFEST_FORMAT = "granulargas-sweep"
MANIFEST_VERSION = 1


def _json_default(value):
    if hasattr(value, "item"):
        return value.item()
    if isinstance(value, tuple):
        return list(value)
    raise TypeError(f"cannot store {type(value).__name__} in JSON")


def _is_key(stem: str) -> bool:
    return len(stem) == KEY_DIGITS and all(c in "0123456789abcdef" for c in stem)


def key_of_file(path) -> str | None:
    """The task key in a result file's name (``<key>.h5`` or ``<label>-<key>.h5``), or None."""
    stem = Path(path).stem
    if _is_key(stem):
        return stem
    label, sep, key = stem.rpartition("-")
    return key if sep and label and not stem.startswith(".") and _is_key(key) else None


class SweepDir:
    """Paths and file operations of one sweep directory.

    Parameters
    ----------
    root : str or path-like
        The directory (created on demand).
    """

    def __init__(self, root):
        self.root = Path(root).expanduser().resolve()
        self._expected: dict = {}

    # -- paths ---------------------------------------------------------------------------------
    @property
    def manifest_path(self) -> Path:
        return self.root / MANIFEST

    @property
    def summary_path(self) -> Path:
        return self.root / SUMMARY

    def result_path(self, key: str) -> Path:
        """Result file of an unlabelled task (a sweep's); :meth:`task_path` for any task."""
        return self.root / RUNS_DIR / f"{key}.h5"

    def task_path(self, task: Task) -> Path:
        return self.root / task.file

    def failure_path(self, key: str) -> Path:
        return self.root / FAILED_DIR / f"{key}.json"

    # -- lock ----------------------------------------------------------------------------------
    @contextmanager
    def lock(self):
        """Hold an exclusive lock on the directory while a sweep runs in it.

        ``flock`` is released by the kernel when the holder dies, so a killed sweep never
        leaves a stale lock behind.

        Raises
        ------
        ValueError
            If another sweep holds the lock.
        """
        self.root.mkdir(parents=True, exist_ok=True)
        try:
            import fcntl
        except ImportError:  # no flock on this platform: run unguarded
            yield
            return
        with open(self.root / LOCK, "a") as f:
            try:
                fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise ParameterError(
                    f"{self.root} is in use by another sweep (it holds "
                    f"{self.root / LOCK}); wait for it or use another -o"
                ) from None
            except OSError:  # a file system without locks (some NFS mounts): run unguarded
                pass
            try:
                yield
            finally:
                fcntl.flock(f, fcntl.LOCK_UN)

    def remove_temporaries(self) -> int:
        """Delete temporary files left by killed writers; returns how many.

        Called with the lock held, before any task of the new sweep has started.
        """
        count = 0
        for sub in (self.root, self.root / RUNS_DIR, self.root / FAILED_DIR):
            if not sub.is_dir():
                continue
            for p in sub.glob(".*.tmp"):
                try:
                    p.unlink()
                    count += 1
                except FileNotFoundError:
                    pass
        return count

    # -- manifest ------------------------------------------------------------------------------
    def write_manifest(self, spec, tasks: list[Task]) -> Path:
        from granulargas import __version__

        data = {
            "format": MANIFEST_FORMAT,
            "format_version": MANIFEST_VERSION,
            "granulargas_version": __version__,
            "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            "source": spec.source,
            "spec": spec.to_dict(),
            "tasks": [t.to_dict() for t in tasks],
        }
        return atomic_write_text(
            self.manifest_path, json.dumps(data, indent=1, default=_json_default) + "\n"
        )

    def read_manifest(self) -> dict | None:
        """The manifest as a dict, or None when the directory has none.

        Raises
        ------
        ValueError
            If the manifest exists but is not a granulargas sweep manifest.
        """
        path = self.manifest_path
        if not path.is_file():
            return None
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError) as exc:
            raise ResultFileError(f"{path}: unreadable sweep manifest ({exc})") from exc
        if not isinstance(data, dict) or data.get("format") != MANIFEST_FORMAT:
            raise ResultFileError(f"{path}: not a granulargas sweep manifest")
        return data

    def planned_tasks(self) -> list[Task]:
        data = self.read_manifest()
        return [] if data is None else [Task.from_dict(t) for t in data["tasks"]]

    # -- results -------------------------------------------------------------------------------
    def load_result(self, task: Task):
        """The task's result if its file exists, is complete and belongs to it; else None.

        A file that does not load (cut off, corrupt) or whose parameters and seed differ from
        the task's is not a result of this task: the task runs again and replaces it.
        """
        from granulargas.io.hdf5 import ResultFileError, load

        path = self.task_path(task)
        if not path.is_file():
            return None
        try:
            result = load(path)
        except ResultFileError:
            return None
        if result.kind != task.model or result.params.get("seed") != task.seed:
            return None
        if result.meta.get("batches") != task.batches and task.batches is not None:
            return None
        # A result file records params.to_dict() (defaults resolved, derived values added):
        # compare with the same dict of the task's parameters, through JSON as the file was.
        expected = json.loads(json.dumps(self._expected_params(task), default=_json_default))
        if any(result.params.get(k) != v for k, v in expected.items()):
            return None
        return result

    def _expected_params(self, task: Task) -> dict:
        from granulargas.sweep.models import make_params

        if task.key not in self._expected:
            params = make_params(task.model, task.params)
            self._expected[task.key] = (
                params.to_dict() if hasattr(params, "to_dict") else dict(task.params)
            )
        return self._expected[task.key]

    def result_files(self) -> list[Path]:
        """Every complete-looking result file name in ``runs/`` (temporaries excluded)."""
        d = self.root / RUNS_DIR
        if not d.is_dir():
            return []
        return sorted(p for p in d.glob("*.h5") if key_of_file(p) is not None)

    # -- failures ------------------------------------------------------------------------------
    def write_failure(self, task: Task, outcome: dict) -> Path:
        data = {
            "key": task.key,
            "model": task.model,
            "seed_index": task.seed_index,
            "seed": task.seed,
            "point": task.point,
            "params": task.params,
            "error": outcome.get("error", ""),
            "error_type": outcome.get("error_type", ""),
            "traceback": outcome.get("traceback", ""),
            "wall_s": outcome.get("wall_s", math.nan),
            "time": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        }
        return atomic_write_text(
            self.failure_path(task.key), json.dumps(data, indent=1, default=_json_default) + "\n"
        )

    def read_failure(self, key: str) -> dict | None:
        path = self.failure_path(key)
        if not path.is_file():
            return None
        try:
            return json.loads(path.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError):
            return None

    def clear_failure(self, key: str) -> None:
        try:
            self.failure_path(key).unlink()
        except FileNotFoundError:
            pass
