"""Shared machinery of the figure recipes: settings, their runs, plot helpers.

A figure needs runs; a run is a sweep task (:class:`granulargas.sweep.Task`: model,
parameters, seed, number of batches, a label) made by :func:`edmd_spec` or
:func:`meanfield_spec`. :class:`Runner` turns tasks into results on the sweep's machinery
(:class:`granulargas.sweep.runner.RunCache`): a task whose file ``DIR/runs/<label>-<hash>.h5``
is there is loaded, the others are computed on the sweep's back-ends (this process, or local
single-threaded worker processes) and written atomically. The hash covers the model, every
parameter, the seed and the number of batches, so a changed recipe never picks up a stale file
and an interrupted reproduction resumes by skipping what exists.

Every run is split into ``batches`` consecutive blocks whose histograms (on the run's own,
identical bin edges) and counters are stored beside the total, in ``result.series`` under the
``batch_*`` keys. :mod:`granulargas.figures.stats` uses them for jackknife errors: velocity
samples taken every half collision time are strongly correlated (for boundary heating the whole
gas breathes slowly), and Poisson errors alone understate the spread of repeated runs by a factor
of about 2 (uniform heating) to 3 (boundary heating at low q).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from granulargas.errors import ParameterError
from granulargas.io.atomic import atomic_path
from granulargas.sweep.runner import RunCache
from granulargas.sweep.tasks import Task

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
        return cls(
            name="full",
            samples=1_000_000,
            model_samples=10_000_000,
            q_collisions_per_disk=400.0,
            pilot_collisions_per_disk=100.0,
            fig1_collisions_per_disk=3000.0,
            snapshots=120,
            inset_phis=5,
            calibration_tol=0.02,
        )

    @classmethod
    def tiny(cls) -> Settings:
        """Test resolution: seconds per figure, enough for the numeric checks of the tests."""
        return cls(
            name="tiny",
            samples=25_000,
            model_samples=400_000,
            q_collisions_per_disk=30.0,
            pilot_collisions_per_disk=20.0,
            fig1_collisions_per_disk=600.0,
            snapshots=12,
            inset_phis=2,
            inset_range=(1e-3, 0.4),
            batches=8,
            replicas=4,
            n_model=500,
            calibration_tol=0.08,
            dpi=60,
        )

    @classmethod
    def named(cls, name: str) -> Settings:
        """The preset called ``name`` ("quick", "full" or "tiny")."""
        presets = {"quick": cls.quick, "full": cls.full, "tiny": cls.tiny}
        if name not in presets:
            raise ParameterError(f"settings must be one of {', '.join(presets)}, got {name!r}")
        return presets[name]()

    def replace(self, **changes) -> Settings:
        """A copy with some fields changed."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        out = dataclasses.asdict(self)
        out["inset_range"] = list(self.inset_range)
        return out


# -- the runs of a figure -------------------------------------------------------------------
def edmd_spec(params, settings: Settings, label: str = "", seed: int | None = None) -> Task:
    """Task of an event-driven run, cut into ``settings.batches`` blocks, with its seed."""
    return Task.make(
        "edmd",
        params,
        settings.seed if seed is None else seed,
        batches=settings.batches,
        label=label or _edmd_label(params),
    )


def _edmd_label(p) -> str:
    return f"{p.heating}-n{p.n}-phi{p.phi:.4g}-eta{p.eta:g}"


def meanfield_spec(params, settings: Settings, label: str = "") -> Task:
    """Task of a mean-field curve: ``settings.replicas`` independent runs merged."""
    return Task.make(
        "meanfield",
        params,
        settings.seed,
        batches=settings.replicas,
        label=label or f"meanfield-eta{params.eta:g}-q{params.q:.4g}",
    )


def estimated_cost(task: Task) -> float:
    """Rough cost of a run in arbitrary units, only used to start the longest runs first.

    EDMD: collisions to be simulated (``samples`` become collisions through the fraction of
    disks sampled per frame), times ``1 + 1 / (N phi)`` for the wall hits and cell crossings
    that dominate dilute boundary-heated gases, times ``1 + q / 30`` for the kicks of uniform
    heating. Mean field: events / 100 (a model event costs ~1 % of an EDMD collision).
    """
    p = task.parameters()
    if task.model == "meanfield":
        return p.collisions_resolved * (1.0 + 2.0 * p.q) * (task.batches or 1) / 100.0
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


class Runner(RunCache):
    """The figures' run cache: :class:`~granulargas.sweep.runner.RunCache`, longest run first.

    Parameters
    ----------
    directory : path
        Output directory; result files go to ``directory/runs``.
    workers : int
        Worker processes (a local Dask cluster of single-threaded workers, one Numba thread
        each); 1 runs in this process, which is what the tests use.
    log : callable, optional
        Called with one line of text per run started / finished (e.g. ``click.echo``).
    scheduler : optional
        An existing Dask scheduler instead of local workers (see
        :func:`granulargas.sweep.run_sweep`).
    """

    def __init__(
        self, directory, workers: int = 1, log: Callable[[str], None] | None = None, scheduler=None
    ):
        super().__init__(
            directory,
            workers=None if scheduler is not None else workers,
            scheduler=scheduler,
            log=log,
            order=estimated_cost,
        )


# -- plotting helpers ------------------------------------------------------------------------
#: The paper's symbols: circle, square, diamond, down-triangle, star, up-triangle.
MARKERS = {"circle": "o", "square": "s", "diamond": "D", "down": "v", "star": "*", "up": "^"}


def pyplot():
    """matplotlib.pyplot on the Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    plt.rcParams.update(
        {
            "font.size": 9,
            "axes.labelsize": 10,
            "legend.fontsize": 7.5,
            "figure.dpi": 100,
            "savefig.bbox": "tight",
        }
    )
    return plt


def save_figure(fig, directory, name: str, dpi: int = 150) -> list[Path]:
    """Write ``name.png`` and ``name.pdf`` into ``directory``; returns both paths."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    paths = [directory / f"{name}.png", directory / f"{name}.pdf"]
    for path, kw in zip(paths, ({"dpi": dpi}, {}), strict=True):
        # through a temporary and a rename: an interrupted reproduction leaves no cut-off figure
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format=path.suffix[1:], **kw)
    pyplot().close(fig)
    return paths


def open_symbol(ax, x, y, marker: str, label: str, color="k", ms: float = 4.0, **kw):
    """Open symbols as in the paper (``*`` has no inside, so it is drawn as is)."""
    face = color if marker == "*" else "none"
    return ax.plot(
        x, y, ls="none", marker=marker, ms=ms, mfc=face, mec=color, mew=0.8, label=label, **kw
    )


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
