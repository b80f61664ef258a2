"""Shared machinery of the figure recipes: settings, cached runs, a process pool, plot helpers.

A figure needs runs; a run is a :class:`RunSpec` (model, parameters, seed, number of batches).
:class:`Runner` turns specs into results: a spec whose file ``DIR/runs/<label>-<hash>.h5``
exists is loaded, the others are computed in a pool of worker processes (one Numba thread
each) and written atomically with :func:`granulargas.io.hdf5.save`. The hash covers the
parameters, the seed, the number of batches and :data:`SCHEMA`, so a changed recipe never picks
up a stale file and an interrupted reproduction resumes by skipping what exists.

Every run is split into ``batches`` consecutive blocks whose histograms (on the run's own,
identical bin edges) and counters are stored beside the total, in ``result.series`` under the
``batch_*`` keys. :mod:`granulargas.figures.stats` uses them for jackknife errors: velocity
samples taken every half collision time are strongly correlated (for boundary heating the whole
gas breathes slowly), and Poisson errors alone understate the spread of repeated runs by a factor
of about 2 (uniform heating) to 3 (boundary heating at low q).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import multiprocessing
import os
import re
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

#: Version of what a cached run file holds (bump when the runner's output changes).
SCHEMA = 1
#: Hex digits of the SHA-256 kept in a run's file name.
KEY_DIGITS = 16
RUNS_DIR = "runs"

#: Histogram of every EDMD production run: 16 warm-up sigmas on each side in bins of 0.1 sigma
#: (the resolution the analysis layer's defaults assume); 16 rather than the engine's default
#: 12 because the tails at low q (kurtosis 10-25) reach beyond 12 sigma in 10^6 samples.
VMAX_SIGMA = 16.0
NBINS = 320


# -- settings --------------------------------------------------------------------------------
@dataclass(frozen=True)
class Settings:
    """How much statistics every figure gets (the physics settings live in the figure modules).

    Parameters
    ----------
    name : str
        Label written into the outputs ("quick", "full", "tiny", ...).
    samples : int
        Velocity samples per EDMD curve (disks in the sampling ring for boundary heating, all
        disks for uniform heating), ``SimulationParams(samples=...)``.
    model_samples : int
        Velocity samples per mean-field curve (particles x frames, summed over replicas).
    q_collisions_per_disk : float
        Sampling length of the runs that only measure q (the Fig. 4 inset, the Fig. 5 pilots).
    pilot_collisions_per_disk : float
        Sampling length of the uniform-heating calibration pilots.
    fig1_collisions_per_disk : float
        Length of the Fig. 1 run (no warm-up, so that its snapshots show the cluster forming).
    snapshots : int
        Snapshots kept by the Fig. 1 run (frames of the movie).
    inset_phis : int
        Area fractions per N in the Fig. 4 inset, log-spaced over ``inset_range``.
    inset_range : (float, float)
        Smallest and largest area fraction of the inset.
    batches : int
        Blocks per EDMD run for jackknife errors.
    replicas : int
        Independent mean-field runs per model curve (merged exactly; jackknife over them).
    n_model : int
        Particles in the mean-field model.
    q_uniform : float
        Target per-particle q of the uniform-heating runs (the paper's Fig. 5 value).
    calibration_tol : float
        Relative tolerance on q at which the dt calibration stops.
    seed : int
        Root seed; every run of a reproduction uses it (the runs differ by their parameters).
    dpi : int
        Resolution of the PNG files.
    """

    name: str = "quick"
    samples: int = 200_000
    model_samples: int = 2_000_000
    q_collisions_per_disk: float = 100.0
    pilot_collisions_per_disk: float = 40.0
    fig1_collisions_per_disk: float = 1500.0
    snapshots: int = 60
    inset_phis: int = 3
    inset_range: tuple = (1e-4, 0.4)
    batches: int = 16
    replicas: int = 8
    n_model: int = 1000
    q_uniform: float = 120.0
    calibration_tol: float = 0.03
    seed: int = 2004
    dpi: int = 150

    @classmethod
    def quick(cls) -> Settings:
        """Reduced statistics: a first look in a few minutes on two cores."""
        return cls()

    @classmethod
    def full(cls) -> Settings:
        """Publication quality: 10^6 samples per EDMD curve, 10^7 per model curve."""
        return cls(name="full", samples=1_000_000, model_samples=10_000_000,
                   q_collisions_per_disk=400.0, pilot_collisions_per_disk=100.0,
                   fig1_collisions_per_disk=3000.0, snapshots=120, inset_phis=5,
                   calibration_tol=0.02)

    @classmethod
    def tiny(cls) -> Settings:
        """Test resolution: seconds per figure, enough for the numeric checks of the tests."""
        return cls(name="tiny", samples=25_000, model_samples=400_000,
                   q_collisions_per_disk=30.0, pilot_collisions_per_disk=20.0,
                   fig1_collisions_per_disk=600.0, snapshots=12, inset_phis=2,
                   inset_range=(1e-3, 0.4), batches=8, replicas=4, n_model=500,
                   calibration_tol=0.08, dpi=60)

    @classmethod
    def named(cls, name: str) -> Settings:
        """The preset called ``name`` ("quick", "full" or "tiny")."""
        presets = {"quick": cls.quick, "full": cls.full, "tiny": cls.tiny}
        if name not in presets:
            raise ValueError(f"settings must be one of {', '.join(presets)}, got {name!r}")
        return presets[name]()

    def replace(self, **changes) -> Settings:
        """A copy with some fields changed."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        out = dataclasses.asdict(self)
        out["inset_range"] = list(self.inset_range)
        return out


# -- run specifications ----------------------------------------------------------------------
def _canonical_json(data) -> str:
    # sorted keys and fixed separators: the hash does not depend on dict order; floats are
    # written by repr, which round-trips exactly.
    return json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=True)


@dataclass(frozen=True, eq=False)
class RunSpec:
    """One run a figure needs.

    Parameters
    ----------
    kind : {"edmd", "meanfield"}
        Event-driven simulation or mean-field model.
    params : SimulationParams or MeanFieldParams
        The run's parameters.
    seed : int
        Seed (the mean-field replicas use ``SeedSequence(seed).spawn``).
    batches : int
        Blocks (EDMD) or replicas (mean field) for jackknife errors, >= 1.
    label : str
        Human-readable part of the file name.
    """

    kind: str
    params: object
    seed: int
    batches: int = 16
    label: str = ""

    def __post_init__(self):
        if self.kind not in ("edmd", "meanfield"):
            raise ValueError(f"kind must be 'edmd' or 'meanfield', got {self.kind!r}")
        if int(self.batches) != self.batches or self.batches < 1:
            raise ValueError(f"batches must be an integer >= 1, got {self.batches!r}")

    def description(self) -> dict:
        """Everything that determines the run's output (what the hash covers)."""
        return {"schema": SCHEMA, "kind": self.kind, "params": self.params.to_dict(),
                "seed": int(self.seed), "batches": int(self.batches)}

    @property
    def key(self) -> str:
        """First 16 hex digits of SHA-256 of :meth:`description`."""
        text = _canonical_json(self.description())
        return hashlib.sha256(text.encode()).hexdigest()[:KEY_DIGITS]

    @property
    def filename(self) -> str:
        slug = re.sub(r"[^A-Za-z0-9_.=-]+", "_", self.label or self.kind).strip("_")
        return f"{slug}-{self.key}.h5"


def edmd_spec(params, settings: Settings, label: str = "", seed: int | None = None) -> RunSpec:
    """Spec of an event-driven run with the settings' seed and batches."""
    return RunSpec("edmd", params, settings.seed if seed is None else seed,
                   batches=settings.batches, label=label or _edmd_label(params))


def _edmd_label(p) -> str:
    return f"{p.heating}-n{p.n}-phi{p.phi:.4g}-eta{p.eta:g}"


def meanfield_spec(params, settings: Settings, label: str = "") -> RunSpec:
    """Spec of a mean-field curve: ``settings.replicas`` independent runs merged."""
    return RunSpec("meanfield", params, settings.seed, batches=settings.replicas,
                   label=label or f"meanfield-eta{params.eta:g}-q{params.q:.4g}")


def estimated_cost(spec: RunSpec) -> float:
    """Rough cost of a run in arbitrary units, only used to start the longest runs first.

    EDMD: collisions to be simulated (``samples`` become collisions through the fraction of
    disks sampled per frame), times ``1 + 1 / (N phi)`` for the wall hits and cell crossings
    that dominate dilute boundary-heated gases, times ``1 + q / 30`` for the kicks of uniform
    heating. Mean field: events / 100 (a model event costs ~1 % of an EDMD collision).
    """
    p = spec.params
    if spec.kind == "meanfield":
        return p.collisions_resolved * (1.0 + 2.0 * p.q) * spec.batches / 100.0
    if p.samples is not None:
        sampled = 0.2 if p.heating == "boundary" else 1.0  # fraction of disks in the ring
        collisions = p.samples / (4.0 * sampled)  # a frame every half collision time
    elif p.collisions is not None:
        collisions = float(p.collisions)
    elif p.collisions_per_disk is not None:
        collisions = p.collisions_per_disk * p.n / 2.0
    else:
        collisions = 100.0 * p.n / 2.0
    collisions += 50.0 * p.n  # warm-up
    factor = 1.0 + 1.0 / (p.n * p.phi) if p.heating == "boundary" else 1.0
    if p.heating == "uniform" and p.dt is not None:
        factor *= 1.0 + 1.0 / (30.0 * p.dt)  # ~ q / 30 at the calibrated collision rates
    return collisions * factor


# -- executing one spec (runs in the worker processes) ---------------------------------------
def execute(spec: RunSpec):
    """Run ``spec`` and return its :class:`~granulargas.api.result.Result`.

    EDMD: one :class:`~granulargas.api.simulate.Simulation`, driven exactly as
    :func:`~granulargas.api.simulate.simulate` drives it, with the cumulative histogram and
    counters read at ``batches`` evenly spaced points of the sampling phase; their differences
    are the per-batch arrays. Mean field: ``batches`` runs with seeds spawned from ``seed``,
    on identical bin edges (the model's range depends only on its parameters), merged.
    """
    if spec.kind == "edmd":
        return _execute_edmd(spec)
    return _execute_meanfield(spec)


def _execute_edmd(spec: RunSpec):
    from granulargas.api.simulate import Simulation

    wall0 = time.perf_counter()
    sim = Simulation(spec.params, spec.seed)
    marks = []
    nb = spec.batches

    def mark():
        r = sim.result()
        h = r.histogram
        s = r.scalars
        marks.append((h.counts.copy(), h.moments.copy(), h.frames,
                      s["collisions_sampled"], s.get("heatings_sampled", 0), s["time_sampled"]))

    next_b = 1
    while sim.step():
        done, total = sim.progress
        # Batch edges at fixed fractions of the sampling phase; the driver's steps end at fixed
        # collision counts, so the edges (hence the batches) are reproducible from the seed.
        while next_b < nb and math.isfinite(total) and total > 0 and done >= next_b * total / nb:
            mark()
            next_b += 1
    while len(marks) < nb - 1:  # a run shorter than its batch grid: empty batches
        mark()
    result = sim.result(wall_time=time.perf_counter() - wall0)
    h, s = result.histogram, result.scalars
    marks.append((h.counts.copy(), h.moments.copy(), h.frames, s["collisions_sampled"],
                  s.get("heatings_sampled", 0), s["time_sampled"]))
    cum = [np.array([m[k] for m in marks]) for k in range(6)]
    per = [np.diff(c, axis=0, prepend=np.zeros_like(c[:1])) for c in cum]
    names = ("batch_counts", "batch_moments", "batch_frames", "batch_collisions",
             "batch_heatings", "batch_time")
    for name, arr in zip(names, per, strict=True):
        result.series[name] = arr
    result.meta["batches"] = nb
    result.meta["figure_schema"] = SCHEMA
    return result


def _execute_meanfield(spec: RunSpec):
    from granulargas.api.meanfield import meanfield
    from granulargas.api.result import Result

    wall0 = time.perf_counter()
    seeds = [int(s.generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))
             for s in np.random.SeedSequence(spec.seed).spawn(spec.batches)]
    runs = [meanfield(spec.params, seed=s) for s in seeds]
    hist = runs[0].histogram
    for r in runs[1:]:
        hist = hist.merge(r.histogram)
    collisions = sum(int(r.scalars["collisions"]) for r in runs)
    heatings = sum(int(r.scalars["heatings"]) for r in runs)
    q_pair = heatings / collisions if collisions > 0 else math.nan
    first = runs[0].scalars
    scalars = {
        "q": 0.5 * q_pair, "q_pair": q_pair, "collisions": collisions, "heatings": heatings,
        "temperature": hist.temperature,
        "temperature_theory": first["temperature_theory"], "a2_theory": first["a2_theory"],
        "replicas": spec.batches, "replica_seeds": seeds,
        "wall_time_s": time.perf_counter() - wall0,
    }
    series = {
        "batch_counts": np.array([r.histogram.counts for r in runs]),
        "batch_moments": np.array([r.histogram.moments for r in runs]),
        "batch_frames": np.array([r.histogram.frames for r in runs]),
        "batch_collisions": np.array([r.scalars["collisions"] for r in runs]),
        "batch_heatings": np.array([r.scalars["heatings"] for r in runs]),
    }
    params = {**spec.params.to_dict(), "seed": spec.seed, "replicas": spec.batches}
    meta = dict(runs[0].meta)
    meta.update(wall_time_s=scalars["wall_time_s"], batches=spec.batches,
                figure_schema=SCHEMA)
    return Result(kind="meanfield", params=params, scalars=scalars, histogram=hist,
                  series=series, meta=meta)


def _execute_to_file(spec: RunSpec, path: str) -> tuple[str, float]:
    """Worker entry point: run, write atomically, return (path, seconds)."""
    from granulargas.io.hdf5 import save

    t0 = time.perf_counter()
    result = execute(spec)
    save(result, path)
    return path, time.perf_counter() - t0


def _init_worker() -> None:
    os.environ["NUMBA_NUM_THREADS"] = "1"


# -- the runner ------------------------------------------------------------------------------
class Runner:
    """Cached, parallel execution of run specs.

    Parameters
    ----------
    directory : path
        Output directory; result files go to ``directory/runs``.
    workers : int
        Worker processes (``spawn`` start method, one Numba thread each). 1 runs in this
        process, which is what the tests use.
    log : callable, optional
        Called with one line of text per run started/finished (e.g. ``click.echo``).

    Notes
    -----
    Results do not depend on ``workers``: a run depends only on its spec (parameters and
    seed), and every spec is executed by exactly one process.
    """

    def __init__(self, directory, workers: int = 1, log: Callable[[str], None] | None = None):
        if int(workers) != workers or workers < 1:
            raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
        self.directory = Path(directory)
        self.runs_dir = self.directory / RUNS_DIR
        self.workers = int(workers)
        self.log = log or (lambda line: None)
        self._pool: ProcessPoolExecutor | None = None
        self._memo: dict[str, object] = {}
        self.computed: list[tuple[str, float]] = []

    def path(self, spec: RunSpec) -> Path:
        """Where the result file of ``spec`` lives."""
        return self.runs_dir / spec.filename

    def _pool_get(self) -> ProcessPoolExecutor:
        if self._pool is None:
            # Workers read NUMBA_NUM_THREADS when they import numba, before any initializer
            # could run (the package imports numba): it must be in the environment they inherit.
            os.environ.setdefault("NUMBA_NUM_THREADS", "1")
            ctx = multiprocessing.get_context("spawn")
            self._pool = ProcessPoolExecutor(self.workers, mp_context=ctx,
                                             initializer=_init_worker)
        return self._pool

    def close(self) -> None:
        """Shut the worker pool down."""
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None

    def __enter__(self) -> Runner:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def run(self, specs: Sequence[RunSpec] | RunSpec) -> list:
        """Results of ``specs`` (loaded when cached, else computed), in the order given."""
        from granulargas.io.hdf5 import ResultFileError, load

        single = isinstance(specs, RunSpec)
        specs = [specs] if single else list(specs)
        unique: dict[str, RunSpec] = {}
        for s in specs:
            unique.setdefault(s.key, s)
        todo = []
        for key, s in unique.items():
            if key in self._memo:
                continue
            path = self.path(s)
            if path.exists():
                try:
                    self._memo[key] = load(path)
                    continue
                except ResultFileError:
                    self.log(f"  rerun {s.label}: unreadable cached file {path.name}")
            todo.append(s)
        if todo:
            self._compute(todo)
            for s in todo:
                self._memo[s.key] = load(self.path(s))
        out = [self._memo[s.key] for s in specs]
        return out[0] if single else out

    def prefetch(self, specs: Iterable[RunSpec]) -> None:
        """Compute (in parallel) whatever of ``specs`` is not cached yet, without loading it."""
        todo, seen = [], set()
        for s in specs:
            if s.key not in seen and s.key not in self._memo and not self.path(s).exists():
                todo.append(s)
            seen.add(s.key)
        if todo:
            self._compute(todo)

    def _compute(self, todo: list[RunSpec]) -> None:
        self.runs_dir.mkdir(parents=True, exist_ok=True)
        # Longest first: the pool then ends with short runs and no core idles on a straggler.
        todo = sorted(todo, key=estimated_cost, reverse=True)
        if self.workers == 1 or (len(todo) == 1 and self._pool is None):
            for s in todo:
                self.log(f"  run   {s.label}")
                _, dt = _execute_to_file(s, str(self.path(s)))
                self._done(s, dt)
            return
        pool = self._pool_get()
        futures = {}
        for s in todo:
            self.log(f"  run   {s.label}")
            futures[pool.submit(_execute_to_file, s, str(self.path(s)))] = s
        errors = []
        for fut, s in futures.items():
            try:
                _, dt = fut.result()
                self._done(s, dt)
            except Exception as exc:  # report every failure, not just the first
                errors.append(f"{s.label}: {type(exc).__name__}: {exc}")
        if errors:
            raise RuntimeError("run(s) failed:\n  " + "\n  ".join(errors))

    def _done(self, spec: RunSpec, seconds: float) -> None:
        self.computed.append((spec.label, seconds))
        self.log(f"  done  {spec.label} ({seconds:.1f} s)")


# -- plotting helpers ------------------------------------------------------------------------
#: The paper's symbols: circle, square, diamond, down-triangle, star, up-triangle.
MARKERS = {"circle": "o", "square": "s", "diamond": "D", "down": "v", "star": "*", "up": "^"}


def pyplot():
    """matplotlib.pyplot on the Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    plt.rcParams.update({"font.size": 9, "axes.labelsize": 10, "legend.fontsize": 7.5,
                         "figure.dpi": 100, "savefig.bbox": "tight"})
    return plt


def save_figure(fig, directory, name: str, dpi: int = 150) -> list[Path]:
    """Write ``name.png`` and ``name.pdf`` into ``directory``; returns both paths."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    paths = [directory / f"{name}.png", directory / f"{name}.pdf"]
    fig.savefig(paths[0], dpi=dpi)
    fig.savefig(paths[1])
    pyplot().close(fig)
    return paths


def open_symbol(ax, x, y, marker: str, label: str, color="k", ms: float = 4.0, **kw):
    """Open symbols as in the paper (``*`` has no inside, so it is drawn as is)."""
    face = color if marker == "*" else "none"
    return ax.plot(x, y, ls="none", marker=marker, ms=ms, mfc=face, mec=color, mew=0.8,
                   label=label, **kw)


def gaussian_loglog(ax, x_range=(-2.5, 1.7), **kw):
    """The unit Gaussian on the -ln(-ln P~) axes: ``ln 2 - 2 ln c``."""
    x = np.array(x_range, dtype=float)
    style = {"color": "k", "lw": 1.0, "label": "Gaussian"} | kw
    return ax.plot(x, math.log(2.0) - 2.0 * x, **style)


def loglog_points(dist, spacing: float = 0.0):
    """(ln c, -ln(-ln P~)) of the valid folded points of a distribution.

    ``spacing > 0`` keeps only points at least that far apart in ln c: the bins are uniform in
    c, so at large c they crowd together on a log axis and the symbols of several curves merge
    into one band (every point still enters every fit; this is for drawing only).
    """
    x, y = dist.log_c, dist.loglog
    ok = np.isfinite(y)
    x, y = x[ok], y[ok]
    if spacing > 0 and x.size:
        keep, last = [], -np.inf
        for i, xi in enumerate(x):
            if xi - last >= spacing:
                keep.append(i)
                last = xi
        x, y = x[keep], y[keep]
    return x, y


#: ln c spacing of the symbols on the -ln(-ln P) plots.
SYMBOL_SPACING = 0.05


def fmt_pm(value: float, err: float | None = None, digits: int = 2) -> str:
    """``value ± err`` with the error's leading digits setting the precision."""
    if value is None or not np.isfinite(value):
        return "n/a"
    if err is None or not np.isfinite(err) or err <= 0:
        return f"{value:.{digits + 1}g}"
    decimals = max(0, -math.floor(math.log10(err)) + digits - 1)
    return f"{value:.{decimals}f} ± {err:.{decimals}f}"
