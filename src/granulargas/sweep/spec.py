"""Sweep files: parsing, validation and expansion into tasks.

A sweep file is TOML::

    [sweep]
    model = "edmd"          # or "meanfield"
    seeds = 3               # replicas per grid point
    root_seed = 2024        # every seed derives from this one

    [fixed]                 # same names as `granulargas run`'s options, '-' or '_'
    geometry = "circle"
    heating = "boundary"
    collisions-per-disk = 200

    [grid]                  # the Cartesian product of these
    n = [100, 200, 400, 800]
    phi = {start = 0.01, stop = 0.2, num = 6, log = true}
    eta = [0.5, 0.8]

``seeds``, ``root_seed``, ``model`` and ``seed_scope`` may also stand at the top level. The whole
file is checked, every grid point included (by constructing its parameter object), before any
work starts; each error names the key at fault.
"""

from __future__ import annotations

import itertools
import math
import numbers
import os
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from granulargas.errors import ParameterError
from granulargas.sweep.models import MODELS, canonical_params, make_params, param_fields
from granulargas.sweep.tasks import Task, derive_seed, point_entropy, task_key

__all__ = ["SEED_SCOPES", "SweepSpec", "load_spec"]

_SETTINGS = ("model", "seeds", "root_seed", "seed_scope")
_TABLES = ("sweep", "fixed", "grid")
_RANGE_KEYS = ("start", "stop", "num", "log")
#: ``seed_scope = "sweep"``: seed k is the same at every grid point (common random numbers);
#: ``"point"``: every grid point has its own stream as well.
SEED_SCOPES = ("sweep", "point")
# Options of `granulargas run` that are not parameters of a run, with what to use instead.
_RUN_ONLY = {
    "seed": "give seeds = K and root_seed = S instead",
    "output": "the sweep names its result files itself (-o DIR chooses the folder)",
    "checkpoint": "a sweep resumes by skipping finished runs",
    "resume": "a sweep resumes by skipping finished runs",
    "progress": "use granulargas sweep --progress",
    "json": "the sweep writes summary.csv",
}
#: Significant digits kept of values computed from a range, so that 0.30000000000000004 is
#: stored (and hashed) as 0.3.
RANGE_DIGITS = 12


def _norm(key: str) -> str:
    return str(key).replace("-", "_")


def _expand_range(name: str, table: dict, is_int: bool, where: str) -> list:
    unknown = sorted(set(table) - set(_RANGE_KEYS))
    if unknown:
        raise ParameterError(
            f"{where}: unknown key(s) {', '.join(unknown)} in the range of "
            f"{name} (allowed: start, stop, num, log)"
        )
    for k in ("start", "stop", "num"):
        if k not in table:
            raise ParameterError(
                f"{where}: the range of {name} needs {k} "
                "(as {start = A, stop = B, num = K, log = false})"
            )
    start, stop, num, log = table["start"], table["stop"], table["num"], table.get("log", False)
    for k, v in (("start", start), ("stop", stop)):
        if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v):
            raise ParameterError(f"{where}: {name}.{k} must be a finite number, got {v!r}")
    if isinstance(num, bool) or not isinstance(num, int) or num < 1:
        raise ParameterError(f"{where}: {name}.num must be an integer >= 1, got {num!r}")
    if not isinstance(log, bool):
        raise ParameterError(f"{where}: {name}.log must be true or false, got {log!r}")
    if log:
        if start <= 0 or stop <= 0:
            raise ParameterError(
                f"{where}: {name}: a log range needs start > 0 and stop > 0, "
                f"got start={start}, stop={stop}"
            )
        values = np.geomspace(start, stop, num)
    else:
        values = np.linspace(start, stop, num)
    if is_int:
        out = [round(float(v)) for v in values]
        if len(set(out)) < len(out):
            raise ParameterError(
                f"{where}: the range of {name} gives repeated integers {out}; "
                "use fewer points or a list"
            )
        return out
    return [float(f"{float(v):.{RANGE_DIGITS}g}") for v in values]


def _check_name(model: str, name: str, fields: dict, where: str) -> None:
    if name in fields:
        return
    if name in _RUN_ONLY:
        raise ParameterError(
            f"{where}: {name} is not a parameter of a sweep run: {_RUN_ONLY[name]}"
        )
    raise ParameterError(
        f"{where}: unknown key {name!r} (parameters of model {model!r}: "
        f"{', '.join(sorted(fields))})"
    )


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep: fixed parameters, a grid of values, seeds.

    Build one with :func:`load_spec` (from a file or a dict); the constructor does not
    validate.

    Parameters
    ----------
    fixed : dict
        Parameters common to every run (names normalised to the parameter class's fields).
    grid : dict of str to list
        Values of each swept parameter; tasks are their Cartesian product, the first key
        varying slowest.
    seeds : int
        Replicas per grid point, >= 1.
    root_seed : int
        Root of the seed derivation (:func:`granulargas.sweep.tasks.derive_seed`).
    model : {"edmd", "meanfield"}
    seed_scope : {"sweep", "point"}
        ``"sweep"``: replica k has the same seed at every grid point. ``"point"``: the seed
        also depends on the point's parameters.
    source : str, optional
        The file the spec came from (for messages only).
    """

    fixed: dict
    grid: dict
    seeds: int = 1
    root_seed: int = 0
    model: str = "edmd"
    seed_scope: str = "sweep"
    source: str | None = field(default=None, compare=False)

    @property
    def _where(self) -> str:
        return f"sweep file {self.source}" if self.source else "sweep"

    def points(self) -> list[dict]:
        """Every grid point as a dict of the grid values, first grid key varying slowest."""
        names = list(self.grid)
        return [
            dict(zip(names, combo, strict=True))
            for combo in itertools.product(*(self.grid[k] for k in names))
        ]

    def _blame(self, message: str, point: dict) -> str:
        """Where a refused value came from: [fixed] if the message names a fixed key."""
        match = re.match(r"[A-Za-z_]+", message)
        name = match.group(0) if match else ""
        if name in self.fixed and name not in point:
            return " [fixed]"
        at = ", ".join(f"{k}={v!r}" for k, v in point.items())
        return f" at grid point {at}" if at else ""

    def tasks(self) -> list[Task]:
        """Every task of the sweep, each grid point validated.

        The order is seed-major: replica 0 of every point, then replica 1, ..., so that an
        interrupted sweep has covered the whole grid as early as possible.

        Raises
        ------
        ValueError
            For a grid point the parameter class refuses (the message names the parameter and
            the point), or two grid points that are the same run.
        """
        base = []
        seen: dict[str, dict] = {}
        for point in self.points():
            values = dict(self.fixed)
            values.update(point)
            try:
                params = make_params(self.model, values)
            except ValueError as exc:
                raise ParameterError(
                    f"{self._where}{self._blame(str(exc), point)}: {exc}"
                ) from None
            canon = canonical_params(params)
            ident = task_key(self.model, canon, 0)
            if ident in seen:
                raise ParameterError(
                    f"{self._where}: grid points {seen[ident]} and {point} are "
                    "the same run (repeated values in [grid]?)"
                )
            seen[ident] = point
            entropy = point_entropy(self.model, canon) if self.seed_scope == "point" else None
            base.append((point, canon, entropy))
        tasks = []
        for k in range(self.seeds):
            for point, canon, entropy in base:
                seed = derive_seed(self.root_seed, k, entropy)
                canon_point = {name: canon.get(name, point[name]) for name in point}
                tasks.append(
                    Task(task_key(self.model, canon, seed), self.model, canon, seed, k, canon_point)
                )
        return tasks

    def to_dict(self) -> dict:
        """The spec as a dict that :func:`load_spec` takes back (for the manifest)."""

        def plain(v):
            return list(v) if isinstance(v, tuple) else v

        return {
            "sweep": {
                "model": self.model,
                "seeds": self.seeds,
                "root_seed": self.root_seed,
                "seed_scope": self.seed_scope,
            },
            "fixed": {k: plain(v) for k, v in self.fixed.items()},
            "grid": {k: [plain(v) for v in vs] for k, vs in self.grid.items()},
        }

    @classmethod
    def from_dict(cls, data: dict, source: str | None = None) -> SweepSpec:
        """Validate the structure of a sweep (as read from TOML) and every grid point."""
        where = f"sweep file {source}" if source else "sweep"
        if not isinstance(data, dict):
            raise ParameterError(f"{where}: expected a table, got {type(data).__name__}")
        data = {_norm(k): v for k, v in data.items()}
        unknown = sorted(set(data) - set(_SETTINGS) - set(_TABLES))
        if unknown:
            raise ParameterError(
                f"{where}: unknown key(s) {', '.join(unknown)} at the top level "
                f"(allowed: [sweep], [fixed], [grid], {', '.join(_SETTINGS)})"
            )
        settings = {k: data[k] for k in _SETTINGS if k in data}
        table = data.get("sweep", {})
        if not isinstance(table, dict):
            raise ParameterError(f"{where}: [sweep] must be a table")
        for k, v in table.items():
            k = _norm(k)
            if k not in _SETTINGS:
                raise ParameterError(
                    f"{where}: unknown key {k!r} in [sweep] (allowed: {', '.join(_SETTINGS)})"
                )
            if k in settings:
                raise ParameterError(f"{where}: {k} is given both in [sweep] and at the top level")
            settings[k] = v

        model = settings.get("model", "edmd")
        if model not in MODELS:
            raise ParameterError(
                f"{where}: model must be one of {', '.join(repr(m) for m in MODELS)}, got {model!r}"
            )
        seeds = settings.get("seeds", 1)
        if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
            raise ParameterError(
                f"{where}: seeds (replicas per grid point) must be an integer >= 1, got {seeds!r}"
            )
        if "root_seed" not in settings:
            raise ParameterError(
                f"{where}: root_seed is required (an integer >= 0): every run's "
                "seed derives from it, which makes the sweep reproducible and "
                "resumable"
            )
        root = settings["root_seed"]
        if isinstance(root, bool) or not isinstance(root, int) or root < 0:
            raise ParameterError(f"{where}: root_seed must be an integer >= 0, got {root!r}")
        scope = settings.get("seed_scope", "sweep")
        if scope not in SEED_SCOPES:
            raise ParameterError(
                f"{where}: seed_scope must be one of "
                f"{', '.join(repr(s) for s in SEED_SCOPES)}, got {scope!r}"
            )

        fields = param_fields(model)  # imports the model: a missing module is refused here
        fixed_in = data.get("fixed", {})
        if not isinstance(fixed_in, dict):
            raise ParameterError(f"{where}: [fixed] must be a table of parameter = value")
        fixed = {}
        for k, v in fixed_in.items():
            name = _norm(k)
            _check_name(model, name, fields, f"{where}: [fixed]")
            if isinstance(v, dict):
                raise ParameterError(
                    f"{where}: [fixed] {name} must be a single value; put ranges in [grid]"
                )
            try:
                fixed[name] = fields[name].convert(v)
            except ValueError as exc:
                raise ParameterError(f"{where}: [fixed] {exc}") from None

        grid_in = data.get("grid")
        grid = {}
        if grid_in is not None:
            if not isinstance(grid_in, dict):
                raise ParameterError(f"{where}: [grid] must be a table of parameter = [values]")
            if not grid_in:
                raise ParameterError(
                    f"{where}: [grid] is empty: give at least one parameter with "
                    "a list or range of values (or leave [grid] out to run seeds "
                    "of a single point)"
                )
            for k, v in grid_in.items():
                name = _norm(k)
                at = f"{where}: [grid] {name}"
                _check_name(model, name, fields, f"{where}: [grid]")
                if name in fixed:
                    raise ParameterError(f"{at} is given both in [fixed] and in [grid]")
                if name in grid:
                    raise ParameterError(f"{at} is given twice")
                if isinstance(v, dict):
                    values = _expand_range(name, v, fields[name].kind == "int", f"{where}: [grid]")
                elif isinstance(v, list):
                    values = list(v)
                else:
                    raise ParameterError(
                        f"{at} must be a list of values or a range "
                        f"{{start, stop, num, log}}, got {v!r}"
                    )
                if not values:
                    raise ParameterError(f"{at} is empty: give at least one value")
                try:
                    values = [fields[name].convert(x) for x in values]
                except ValueError as exc:
                    raise ParameterError(f"{where}: [grid] {exc}") from None
                dup = [x for i, x in enumerate(values) if x in values[:i]]
                if dup:
                    raise ParameterError(f"{at} has repeated value(s) {dup}")
                grid[name] = values

        spec = cls(
            fixed=fixed,
            grid=grid,
            seeds=seeds,
            root_seed=root,
            model=model,
            seed_scope=scope,
            source=source,
        )
        spec.tasks()  # validate every grid point before anyone starts work
        return spec

    @classmethod
    def from_toml(cls, path: str | os.PathLike) -> SweepSpec:
        """Read and validate a sweep file."""
        try:
            with open(path, "rb") as f:
                data = tomllib.load(f)
        except (OSError, tomllib.TOMLDecodeError) as exc:
            raise ParameterError(f"sweep file {path}: {exc}") from exc
        return cls.from_dict(data, source=str(path))


def load_spec(spec_or_path) -> SweepSpec:
    """A validated :class:`SweepSpec` from a TOML file, a dict of the same shape, or a spec.

    Parameters
    ----------
    spec_or_path : SweepSpec, dict, str or path-like

    Returns
    -------
    SweepSpec

    Raises
    ------
    ValueError
        For anything wrong with the sweep, naming the key.
    """
    if isinstance(spec_or_path, SweepSpec):
        spec_or_path.tasks()
        return spec_or_path
    if isinstance(spec_or_path, dict):
        return SweepSpec.from_dict(spec_or_path)
    if isinstance(spec_or_path, str | os.PathLike):
        return SweepSpec.from_toml(Path(spec_or_path))
    raise ParameterError(
        f"a sweep is a TOML file, a dict or a SweepSpec, got {type(spec_or_path).__name__}"
    )
