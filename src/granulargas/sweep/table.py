"""The summary table of a sweep: one CSV row per task, parameters then summary numbers.

CSV, because it needs no dependency beyond the standard library, every tool reads it
(``pandas.read_csv``, then ``.to_xarray()``; R; a spreadsheet; ``grep``), and floats written by
``repr`` read back to the same bits. Missing values are empty cells (NaN for pandas); lists
(``ring``) are JSON text.
"""

from __future__ import annotations

import csv
import io
import json
import math

from granulargas.errors import ParameterError
from granulargas.sweep.store import SweepDir
from granulargas.sweep.tasks import Task

__all__ = ["ID_COLUMNS", "collect_rows", "rebuild_summary", "row_for", "write_summary"]

#: Columns that open every row, in this order.
ID_COLUMNS = ("task", "status", "model", "seed_index", "seed")
#: Columns that close every row.
TAIL_COLUMNS = ("error", "file")
#: Summary numbers placed right after the swept parameters: the ones a reader looks for first.
#: The other parameters and numbers follow.
HEADLINE = (
    "q",
    "q_pair",
    "sigma_x",
    "a2",
    "kurtosis",
    "alpha1",
    "alpha1_err",
    "alpha2",
    "alpha2_err",
    "c_crossover",
    "collision_rate",
    "temperature",
    "pressure",
)
#: Summary keys that are copies of parameters (see Result.summary): dropped from the row.
_PARAM_COPIES = {"kind", "n", "phi", "eta", "geometry", "heating", "seed", "kernel"}
#: Suffix of a summary number whose name is also a parameter's, e.g. the measured mean
#: ``temperature_result`` beside the initial ``temperature``, or the realised ``q_result`` of a
#: mean-field run beside the ``q`` it was given. Parameters keep the names of the sweep file.
RESULT_SUFFIX = "_result"


def _result_name(key: str, params: dict) -> str:
    return f"{key}{RESULT_SUFFIX}" if key in params and key not in _PARAM_COPIES else key


def row_for(task: Task, status: str, summary: dict | None = None, error: str = "") -> dict:
    """One row of the summary table.

    Columns: ``task, status, model, seed_index, seed``, the swept parameters, the headline
    numbers (:data:`HEADLINE`), every other parameter, every other summary number, ``error``,
    ``file``. A summary number named like a parameter gets the suffix ``_result``.

    Parameters
    ----------
    task : Task
    status : {"ok", "failed", "missing"}
    summary : dict, optional
        The run's summary (for ``"ok"``).
    error : str, optional
        The error message (for ``"failed"``).
    """
    params = task.params
    numbers = {
        _result_name(k, params): v
        for k, v in (summary or {}).items()
        if k not in _PARAM_COPIES and k not in TAIL_COLUMNS
    }
    row = {
        "task": task.key,
        "status": status,
        "model": task.model,
        "seed_index": task.seed_index,
        "seed": task.seed,
    }
    for k in task.point:  # the swept parameters first: what a reader scans for
        row[k] = params.get(k, task.point[k])
    for k in HEADLINE:  # always present, empty when not measured: the same columns each time
        name = _result_name(k, params)
        row.setdefault(name, numbers.get(name))
    for k, v in params.items():
        row.setdefault(k, v)
    for k, v in numbers.items():
        row.setdefault(k, v)
    row["error"] = error
    row["file"] = task.file if status == "ok" else ""
    return row


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "True" if value else "False"
    if isinstance(value, float):
        return (
            repr(value)
            if math.isfinite(value)
            else ("nan" if math.isnan(value) else ("inf" if value > 0 else "-inf"))
        )
    if isinstance(value, list | tuple | dict):
        return json.dumps(value)
    return str(value)


def to_csv(rows: list[dict]) -> str:
    """Rows as CSV text: the columns are the union of the rows' keys, in order of appearance."""
    columns: list[str] = list(ID_COLUMNS)
    seen = set(columns) | set(TAIL_COLUMNS)
    for row in rows:
        for k in row:
            if k not in seen:
                seen.add(k)
                columns.append(k)
    columns += TAIL_COLUMNS
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([_cell(row.get(c)) for c in columns])
    return buf.getvalue()


def write_summary(sweep_dir: SweepDir, rows: list[dict]):
    """Write ``summary.csv`` atomically; returns its path."""
    from granulargas.io.atomic import atomic_write_text

    return atomic_write_text(sweep_dir.summary_path, to_csv(rows))


def _extra_task(result, key: str, name: str = "") -> Task:
    """A Task rebuilt from a result file that no manifest lists (from an earlier sweep)."""
    params = {
        k: v for k, v in result.params.items() if k not in ("seed", "radius", "box", "box_area")
    }
    return Task(
        key=key,
        model=result.kind,
        params=dict(sorted(params.items())),
        seed=int(result.params.get("seed", -1)),
        seed_index=-1,
        point={},
        label=name[: -len(f"-{key}.h5")] if name.endswith(f"-{key}.h5") else "",
    )


def collect_rows(
    sweep_dir: SweepDir, tasks: list[Task], known: dict | None = None, extras: bool = True
) -> list[dict]:
    """Rows for ``tasks`` (planned order), then for result files that no task names.

    Parameters
    ----------
    sweep_dir : SweepDir
    tasks : list of Task
    known : dict, optional
        key -> row already at hand (from this sweep's workers), not re-read from disk.
    extras : bool
        Also list result files in ``runs/`` that are not among ``tasks``.
    """
    from granulargas.sweep.tasks import summary_of

    known = known or {}
    rows = []
    for task in tasks:
        if task.key in known:
            rows.append(known[task.key])
            continue
        result = sweep_dir.load_result(task)
        if result is not None:
            rows.append(row_for(task, "ok", summary_of(result)))
            continue
        fail = sweep_dir.read_failure(task.key)
        if fail is not None:
            rows.append(row_for(task, "failed", error=fail.get("error", "")))
        else:
            rows.append(row_for(task, "missing"))
    if extras:
        from granulargas.io.hdf5 import ResultFileError, load

        planned = {t.key for t in tasks}
        from granulargas.sweep.store import key_of_file

        for path in sweep_dir.result_files():
            key = key_of_file(path)
            assert key is not None  # result_files() lists only names that hold a key
            if key in planned:
                continue
            try:
                result = load(path)
            except ResultFileError:
                continue
            task = _extra_task(result, key, path.name)
            rows.append(row_for(task, "ok", summary_of(result)))
    return rows


def rebuild_summary(out_dir) -> tuple:
    """Rebuild ``DIR/summary.csv`` from the manifest and the result files alone.

    Every planned task gets a row: ``ok`` (its result file is complete), ``failed`` (a failure
    record and no result) or ``missing`` (not run yet). Result files that the manifest does
    not list (from an earlier sweep into the same directory) follow as ``ok`` rows with
    ``seed_index`` -1.

    Parameters
    ----------
    out_dir : str or path-like
        The sweep directory.

    Returns
    -------
    (Path, list of dict)
        The summary file and its rows.

    Raises
    ------
    ValueError
        If the directory holds neither a manifest nor result files.
    """
    d = SweepDir(out_dir)
    if not d.root.is_dir():
        raise ParameterError(f"{d.root}: no such sweep directory")
    tasks = d.planned_tasks()
    if not tasks and not d.result_files():
        raise ParameterError(
            f"{d.root}: no sweep here (no {d.manifest_path.name}, no result files)"
        )
    rows = collect_rows(d, tasks)
    return write_summary(d, rows), rows
