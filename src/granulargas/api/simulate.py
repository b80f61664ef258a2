"""Running an event-driven simulation from parameters to a :class:`Result`.

A run has two phases.

Warm-up
    With ``warmup="auto"`` and heating on, the run proceeds in windows of 10 collisions per disk
    and records the time-averaged c.o.m. temperature of each window; the warm-up ends at the
    first window k >= 4 for which the mean of windows k-1, k differs from the mean of windows
    k-3, k-2 by less than ``WARMUP_TOL`` (5 %), i.e. once no drift is left at that level, but
    not before ``WARMUP_RELAXATION_TIMES`` energy-relaxation times, 3 / (1 - eta^2) collisions
    per disk each. It gives up after ``WARMUP_MAX_WINDOWS`` windows (or 50 more than that
    minimum) and records ``warmup_converged = False``.
    Without heating, "auto" means no warm-up. A number is a warm-up time to simulate instead.
Sampling
    Velocities are sampled every ``sample_dt`` of simulated time into a histogram on
    ``[-vmax, vmax]``, vmax = ``vmax_sigma`` x the sigma of the sampled population at the end of
    the warm-up. Energy, collisions and a cluster measure are recorded once per collision per
    disk (every N/2 pair collisions) throughout, by the event loop itself
    (``_core.engine.series_point``; docs/engine.md, "Series points").

Every decision of the driver is taken at a collision count or a simulated time fixed in advance,
so that a run stopped and resumed from its checkpoint ends bit for bit where an uninterrupted run
ends.

State is data: :meth:`Simulation.to_state` returns a plain dict of arrays and JSON-able values
and :meth:`Simulation.from_state` rebuilds an identical simulation from it. This module writes no
files; :func:`granulargas.simulate` (``granulargas.io.run``) adds checkpoints and result files.
"""

from __future__ import annotations

import math
import signal
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np

from granulargas._core import layout as L
from granulargas._version import __version__
from granulargas.api.engine import NEVER, Engine, enskog_collision_rate, warm_up_compiler
from granulargas.api.feasibility import check_simulation
from granulargas.api.histogram import VelocityHistogram
from granulargas.api.params import SIDES, SimulationParams
from granulargas.api.result import Result
from granulargas.errors import Interrupted, ParameterError

WARMUP_WINDOW = 10.0  # collisions per disk
WARMUP_TOL = 0.05
WARMUP_MIN_WINDOWS = 3
WARMUP_MAX_WINDOWS = 200
#: The warm-up lasts at least this many energy-relaxation times, 3 / (1 - eta^2) collisions per
#: disk each: the drift test alone can pass early when eta is near 1 and relaxation is slow.
WARMUP_RELAXATION_TIMES = 5.0
#: A disk belongs to a cluster when this many other centres lie within CLUSTER_CUTOFF radii.
CLUSTER_NEIGHBOURS = 4
CLUSTER_CUTOFF = 2.5
SERIES_MAX = 20_000
#: Layout version of :meth:`Simulation.to_state`; a state of another version is refused.
STATE_VERSION = 1


@dataclass
class Driver:
    """The driver's own state (everything besides the engine), saved in checkpoints."""

    phase: str = "warmup"
    windows: list[float] = field(default_factory=list)
    window_end: int = 0
    warmup_time: float = 0.0
    warmup_collisions: int = 0
    warmup_converged: bool = True
    sample_t0: float = 0.0
    sample_dt: float = 0.0
    start_counts: list[int] = field(default_factory=list)
    end_collisions: int = 0
    end_time: float = math.inf
    next_series: int = 0
    series_every: int = 1
    #: name -> list of numbers, one per record
    series: dict[str, list] = field(default_factory=dict)
    snap_index: int = 0
    #: "time" -> list of floats; "positions", "velocities" -> list of (N, 2) arrays
    snapshots: dict[str, list] = field(default_factory=dict)
    kinetic_energy_initial: float = 0.0

    def to_state(self) -> dict[str, Any]:
        """The driver as a dict: JSON-able values, series and snapshots as arrays (copies)."""
        out = {
            k: (list(v) if isinstance(v, list) else v)
            for k, v in vars(self).items()
            if k not in ("series", "snapshots")
        }
        out["series"] = {k: np.array(v) for k, v in self.series.items()}
        out["snapshots"] = {k: np.array(v) for k, v in self.snapshots.items()}
        return out

    @classmethod
    def from_state(cls, state: dict[str, Any]) -> Driver:
        """Rebuild a driver from :meth:`to_state`'s dict."""
        values: dict[str, Any] = {
            k: (list(v) if isinstance(v, list) else v)
            for k, v in state.items()
            if k not in ("series", "snapshots")
        }
        # 1-D arrays held numbers (tolist gives back Python ints and floats); higher ones held
        # one array per record.
        series = {k: np.asarray(v).tolist() for k, v in state["series"].items()}
        snapshots = {
            k: (np.asarray(v).tolist() if np.ndim(v) == 1 else list(np.array(v)))
            for k, v in state["snapshots"].items()
        }
        return cls(**values, series=series, snapshots=snapshots)


def _warm_up_series() -> float:
    """Load (or compile) the series point's kernel now (the event loop's own copy comes with
    warm_up_compiler), so that its first call does not fall in the run's wall-clock time;
    returns the seconds taken."""
    start = time.perf_counter()
    p = SimulationParams(n=4, phi=0.1)
    e = Engine.create(p, np.random.default_rng(0))
    e.set_series(CLUSTER_CUTOFF * p.radius, CLUSTER_NEIGHBOURS)
    e.series_point_now()
    return time.perf_counter() - start


class Simulation:
    """Step-by-step driver of one run; :func:`simulate` is the one-call interface.

    Parameters
    ----------
    params : SimulationParams
    seed : int, optional
        Root seed; None draws one from the operating system (and records it).
    """

    def __init__(self, params: SimulationParams, seed: int | None = None):
        if seed is None:
            seed = cast(int, np.random.SeedSequence().entropy) % (2**63)
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
            raise ParameterError(f"seed must be a non-negative integer, got {seed!r}")
        check_simulation(params)  # before compiling or allocating anything
        self.params = params
        self.seed = int(seed)
        #: wall-clock seconds spent in :meth:`run`, summed over every resumed segment
        self.wall_seconds = 0.0
        self.compile_seconds = warm_up_compiler() + _warm_up_series()
        rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(self.seed)))
        self.engine = Engine.create(params, rng)
        self.driver = Driver(kinetic_energy_initial=self.engine.kinetic_energy())
        self.engine.set_series(CLUSTER_CUTOFF * params.radius, CLUSTER_NEIGHBOURS)
        self.driver.series_every = max(1, params.n // 2)
        self.driver.next_series = 0
        for key in ("time", "collisions", "kinetic_energy", "cluster_fraction", "sampling"):
            self.driver.series[key] = []
        if params.geometry == "box":
            self.driver.series["potential_energy"] = []
        self._begin_warmup()

    # -- state as data -----------------------------------------------------------------------
    def to_state(self) -> dict[str, Any]:
        """The whole simulation as a dict of arrays and JSON-able values (copies).

        Keys: ``state_version``, ``version`` (the package's), ``params`` (``to_dict``), ``seed``,
        ``wall_seconds``, ``compile_seconds``, ``kernel_seconds``, ``driver`` (its fields; its
        series and snapshots as arrays) and ``engine`` (:meth:`Engine.to_state`: its arrays and
        ``rng_state``, the generator's state). :meth:`from_state` rebuilds an identical
        simulation, which continues exactly as this one would.
        """
        return {
            "state_version": STATE_VERSION,
            "version": __version__,
            "params": self.params.to_dict(),
            "seed": self.seed,
            "wall_seconds": self.wall_seconds,
            "compile_seconds": self.compile_seconds,
            "kernel_seconds": self.engine.kernel_seconds,
            "driver": self.driver.to_state(),
            "engine": self.engine.to_state(),
        }

    @classmethod
    def from_state(cls, state: dict[str, Any]) -> Simulation:
        """Rebuild the simulation that :meth:`to_state` described.

        Raises
        ------
        ParameterError
            If ``state`` is not such a dict, or of another ``state_version``.
        """
        try:
            version = state["state_version"]
        except (KeyError, TypeError):
            raise ParameterError("state: not a Simulation state (no state_version)") from None
        if version != STATE_VERSION:
            raise ParameterError(
                f"state: state_version {version!r} is not the {STATE_VERSION} this version of "
                "granulargas reads"
            )
        params = SimulationParams.from_dict(state["params"])
        sim = cls.__new__(cls)
        # Every attribute that __init__ sets is set here too; the state tests compare vars().
        sim.params = params
        sim.seed = int(state["seed"])
        sim.wall_seconds = float(state["wall_seconds"])
        sim.compile_seconds = float(state["compile_seconds"])
        sim.engine = Engine.from_state(params, state["engine"])
        sim.engine.set_series(CLUSTER_CUTOFF * params.radius, CLUSTER_NEIGHBOURS)
        sim.engine.kernel_seconds = float(state["kernel_seconds"])
        sim.driver = Driver.from_state(state["driver"])
        return sim

    # -- phases ------------------------------------------------------------------------------
    def _window_collisions(self) -> int:
        return max(1, round(WARMUP_WINDOW * self.params.n / 2))

    def _begin_warmup(self) -> None:
        p, d = self.params, self.driver
        if (p.warmup == "auto" and not p.driven) or p.warmup == 0.0:
            self._begin_sampling()
            return
        d.phase = "warmup"
        d.window_end = self._window_collisions() if p.warmup == "auto" else NEVER
        self.engine.reset_energy_sums()

    def _finish_window(self) -> bool:
        """Record the window just finished; True when the warm-up has converged."""
        d, e = self.driver, self.engine
        d.windows.append(e.mean_temperature())
        e.reset_energy_sums()
        k = len(d.windows)
        eta = self.params.eta_mean
        # eta = 1 (an elastic gas at a thermal wall): no collisional relaxation time; the
        # drift test alone decides
        relax = (
            WARMUP_RELAXATION_TIMES * 3.0 / (1.0 - eta * eta) / WARMUP_WINDOW if eta < 1.0 else 0.0
        )
        min_windows = max(WARMUP_MIN_WINDOWS + 1, math.ceil(relax))
        if k >= min_windows:
            recent = 0.5 * (d.windows[-1] + d.windows[-2])
            earlier = 0.5 * (d.windows[-3] + d.windows[-4])
            if abs(recent - earlier) < WARMUP_TOL * recent:
                return True
        if k >= max(WARMUP_MAX_WINDOWS, min_windows + 50):
            d.warmup_converged = False
            return True
        d.window_end = e.counter(L.C_COLLISIONS) + self._window_collisions()
        return False

    def _begin_sampling(self) -> None:
        p, d, e = self.params, self.driver, self.engine
        d.phase = "sampling"
        d.warmup_time = e.time
        d.warmup_collisions = e.counter(L.C_COLLISIONS)
        vel = e.velocities()
        vel = vel - vel.mean(axis=0)
        if p.geometry == "box" and p.band is not None:
            z = e.positions()[:, 0 if p.axis == "x" else 1]
            inside = (z > p.band[0]) & (z <= p.band[1])
            if inside.sum() >= 2:
                vel = vel[inside]
        if p.heating == "boundary":
            r = np.hypot(*e.positions().T)
            inside = (r > p.ring[0]) & (r <= p.ring[1])
            if inside.sum() >= 2:
                vel = vel[inside]
        sigma = math.sqrt(np.mean(vel**2))
        if not sigma > 0:
            sigma = math.sqrt(p.temperature)
        if p.sample_dt is not None:
            d.sample_dt = p.sample_dt
        elif p.heating == "uniform":
            d.sample_dt = cast(float, p.dt)  # required with uniform heating
        elif d.warmup_collisions > 0:
            d.sample_dt = 0.5 * p.n * d.warmup_time / (2.0 * d.warmup_collisions)
        else:
            d.sample_dt = 0.5 / enskog_collision_rate(
                p.n / p.box_area, p.radius, p.phi, e.temperature()
            )
        # Round sigma up to a power of sqrt(2): independent runs with the same parameters then
        # usually share their histogram edges and merge exactly (a given vmax guarantees it).
        sigma = 2.0 ** (math.ceil(2.0 * math.log2(sigma)) / 2.0)
        vmax = p.vmax if p.vmax is not None else p.vmax_sigma * sigma
        e.reset_energy_sums()
        # Uniform heating: sample on the heating clock, so that with sample_dt = dt every sample
        # is taken just before a kick (at a fixed phase of the heating cycle, as the paper's
        # "data is taken periodically every dt"). With dt of the order of the collision time the
        # distribution depends on that phase; an arbitrary phase would make it irreproducible.
        first = float(e.acc[L.A_HEAT_NEXT]) if p.heating == "uniform" else None
        e.start_sampling(vmax, p.nbins, d.sample_dt, first)
        d.sample_t0 = e.time
        d.start_counts = [int(c) for c in e.cnt]
        c0 = e.counter(L.C_COLLISIONS)
        d.end_collisions = NEVER
        d.end_time = math.inf
        if p.time is not None:
            d.end_time = e.time + p.time
        elif p.samples is not None:
            pass
        elif p.collisions is not None:
            d.end_collisions = c0 + p.collisions
        else:
            per_disk = 100.0 if p.collisions_per_disk is None else p.collisions_per_disk
            d.end_collisions = c0 + round(per_disk * p.n / 2)
        d.snap_index = 0
        d.snapshots = {"time": [], "positions": [], "velocities": []}

    # -- the loop ----------------------------------------------------------------------------
    def _finished(self) -> bool:
        d, e, p = self.driver, self.engine, self.params
        if d.phase != "sampling":
            return False
        if p.samples is not None:
            return e.moments[0] >= p.samples
        return e.counter(L.C_COLLISIONS) >= d.end_collisions or e.time >= d.end_time

    def _snapshot_due(self) -> tuple[float, int]:
        """(time, collision count) of the next snapshot, inf/max when none is pending."""
        d, p = self.driver, self.params
        big = NEVER
        if d.phase != "sampling" or d.snap_index >= p.snapshots or p.samples is not None:
            return math.inf, big
        frac = (d.snap_index + 1) / p.snapshots
        if math.isfinite(d.end_time):
            return d.sample_t0 + frac * (d.end_time - d.sample_t0), big
        c0 = d.start_counts[L.C_COLLISIONS]
        return math.inf, c0 + round(frac * (d.end_collisions - c0))

    def _append_series(self, row: np.ndarray) -> None:
        """Append one series point (a row of the event loop's, ``layout.SR_*``)."""
        d = self.driver
        s = d.series
        c = int(row[L.SR_COLLISIONS])
        s["time"].append(float(row[L.SR_TIME]))
        s["collisions"].append(c)
        s["kinetic_energy"].append(float(row[L.SR_KE]))
        s["cluster_fraction"].append(float(row[L.SR_CLUSTER]))
        if "potential_energy" in s:
            s["potential_energy"].append(float(row[L.SR_POTENTIAL]))
        s["sampling"].append(1 if d.phase == "sampling" else 0)
        if len(s["time"]) >= SERIES_MAX:  # keep memory bounded: halve the resolution
            for key in s:
                s[key] = s[key][::2]
            d.series_every *= 2
        d.next_series = c + d.series_every

    def _record_snapshot(self) -> None:
        d, e = self.driver, self.engine
        d.snapshots["time"].append(e.time)
        d.snapshots["positions"].append(e.positions())
        d.snapshots["velocities"].append(e.velocities())
        if self.params.rough:
            d.snapshots.setdefault("omega", []).append(e.omega.copy())
        d.snap_index += 1

    def step(
        self,
        event_budget: int = 2_000_000,
        points: int | None = None,
        until_samples: float | None = None,
        until_progress: float | None = None,
    ) -> bool:
        """Advance by one kernel call; False once finished.

        A call takes the series points on its way (one every N/2 collisions), at most
        ``points`` of them (None: as many as the series has room for), and ends at the first
        point after ``event_budget`` events, or after ``event_budget`` events since the last
        point, whichever comes first. It ends at the first point with ``until_samples``
        velocity samples or more, and a run to a number of samples at the first point that
        has them. In the sampling phase it ends at the first point whose :attr:`progress`
        (samples, time or collisions since the sampling began) is ``until_progress`` or more;
        in the warm-up, whose progress is not defined, ``until_progress`` is ignored.
        With ``points=1`` every call ends at the next point at the latest, where a caller can
        look at the run.
        """
        if points is not None and (
            isinstance(points, bool) or not isinstance(points, int | np.integer) or points < 1
        ):
            raise ParameterError(f"points must be an integer >= 1 or None, got {points!r}")
        _check_threshold("until_samples", until_samples)
        _check_threshold("until_progress", until_progress)
        d, e = self.driver, self.engine
        if d.phase == "done":
            return False
        if self._finished():
            self._finish()
            return False
        snap_t, snap_c = self._snapshot_due()
        auto = self.params.warmup == "auto"
        target = NEVER
        t_stop = snap_t
        if d.phase == "warmup":
            if auto:
                target = d.window_end
            else:
                t_stop = float(cast(float, self.params.warmup))
        else:
            target = min(d.end_collisions, snap_c)
            t_stop = min(t_stop, d.end_time)
        c = e.counter(L.C_COLLISIONS)
        if c >= d.next_series:
            # due before the kernel runs on (the first point, at collision 0)
            self._append_series(e.series_point_now())
        elif c < target and e.time < t_stop:
            # The kernel takes the series points on its way (one every N/2 collisions, which
            # at N = 350 cost more in calls than the collisions between them did), as many as
            # fit before the series must halve, and stops at the first that has the samples
            # waited for: where a call ending at every point would have seen them.
            room = SERIES_MAX - len(d.series["time"])
            if points is not None:
                room = min(room, int(points))
            until = math.inf
            if self.params.samples is not None:
                until = float(self.params.samples)
            if until_samples is not None:
                until = min(until, float(until_samples))
            elapsed = (0.0, math.inf)
            if until_progress is not None and d.phase == "sampling":
                x = float(until_progress)
                if self.params.samples is not None:
                    until = min(until, x)
                elif math.isfinite(d.end_time):
                    elapsed = (d.sample_t0, x)  # the kernel's t - t0 is progress's own
                elif math.isfinite(x):
                    # collisions since the start c - c0 (an exact integer) reach x at ceil(x)
                    c_x = d.start_counts[L.C_COLLISIONS] + math.ceil(x)
                    room = min(room, _points_to(d.next_series, d.series_every, c_x))
            try:
                e.advance(
                    t_stop, target, event_budget, d.next_series, d.series_every, room, until,
                    elapsed,
                )  # fmt: skip
            finally:
                # also when the kernel stalled: the points it took before stay in the series
                # (and in the checkpoint written on the way out), as when it returned at each
                for row in e.series_rows():
                    self._append_series(row)
            if e.counter(L.C_COLLISIONS) >= d.next_series:
                # a stop the kernel did not take the point at (a full trace)
                self._append_series(e.series_point_now())
        c = e.counter(L.C_COLLISIONS)
        if d.phase == "warmup":
            if auto and c >= d.window_end and self._finish_window():
                self._begin_sampling()
            elif not auto and e.time >= t_stop:
                self._begin_sampling()
        elif d.phase == "sampling" and (c >= snap_c or e.time >= snap_t):
            self._record_snapshot()
        return True

    def _finish(self) -> None:
        d = self.driver
        while d.phase == "sampling" and d.snap_index < self.params.snapshots:
            self._record_snapshot()  # run-length by samples: snapshots at the end
        d.phase = "done"

    def _state_arrays(self) -> dict[str, np.ndarray]:
        """The final state; with species or rough disks also the per-disk species index,
        radius, mass, moment of inertia and angular velocity (for the result file and GSD)."""
        e, p = self.engine, self.params
        out = {
            "positions": e.positions(),
            "velocities": e.velocities(),
            "time": np.array(e.time),
        }
        if p.mixture is not None or p.rough:
            out["species"] = e.species_index()
            out["radii"] = e.radii()
            out["masses"] = e.masses()
            out["inertias"] = e.inertias()
            out["omega"] = e.omega.copy()
        return out

    @property
    def progress(self) -> tuple[float, float]:
        """(done, total) of the sampling phase in its own unit; total is nan in the warm-up."""
        d, e, p = self.driver, self.engine, self.params
        if d.phase == "warmup":
            return 0.0, math.nan
        if p.samples is not None:
            return float(e.moments[0]), float(p.samples)
        if math.isfinite(d.end_time):
            return e.time - d.sample_t0, d.end_time - d.sample_t0
        c0 = d.start_counts[L.C_COLLISIONS]
        return float(e.counter(L.C_COLLISIONS) - c0), float(d.end_collisions - c0)

    # -- output ------------------------------------------------------------------------------
    def result(self, wall_time: float | None = None) -> Result:
        """Collect everything measured so far into a :class:`Result`."""
        p, d, e = self.params, self.driver, self.engine
        cnt = e.cnt
        start = d.start_counts or [0] * len(cnt)
        span = e.time - d.sample_t0
        coll_s = int(cnt[L.C_COLLISIONS] - start[L.C_COLLISIONS])
        kicks_s = int(cnt[L.C_KICKS] - start[L.C_KICKS])
        t_mean = e.mean_temperature()
        area = p.box_area
        scalars: dict[str, Any] = {
            "collisions": int(cnt[L.C_COLLISIONS]),
            "wall_collisions": int(cnt[L.C_WALL]),
            "cell_crossings": int(cnt[L.C_CROSSINGS]),
            "events": int(cnt[L.C_EVENTS]),
            "stale_events": int(cnt[L.C_STALE]),
            "tc_events": int(cnt[L.C_TC]),
            "heatings": int(cnt[L.C_KICKS]),
            "heating_steps": int(cnt[L.C_HEAT_STEPS]),
            "sim_time": e.time,
            "warmup_time": d.warmup_time,
            "warmup_collisions": d.warmup_collisions,
            "warmup_converged": d.warmup_converged,
            "time_sampled": span,
            "collisions_sampled": coll_s,
            "tc": float(e.fpar[L.F_TC]),
            "sample_dt": d.sample_dt,
            "temperature": t_mean,
            "temperature_final": e.temperature(),
            "collision_rate": 2.0 * coll_s / (p.n * span) if span > 0 else math.nan,
            "kinetic_energy_initial": d.kinetic_energy_initial,
            "kinetic_energy_final": e.kinetic_energy(),
            "energy_dissipated": float(e.acc[L.A_DISSIPATED]),
            "energy_injected": float(e.acc[L.A_INJECTED]),
            "kernel_time_s": e.kernel_seconds,
            "collisions_per_s": (
                int(cnt[L.C_COLLISIONS]) / e.kernel_seconds if e.kernel_seconds > 0 else math.nan
            ),
        }
        if p.driven:
            q_pair = kicks_s / coll_s if coll_s > 0 else math.inf
            scalars["q"] = 0.5 * q_pair
            scalars["q_pair"] = q_pair
            scalars["heatings_sampled"] = kicks_s
            scalars["heating_rate"] = kicks_s / (p.n * span) if span > 0 else math.nan
        if p.rough:
            scalars["rotational_energy_final"] = e.rotational_energy()
            scalars["temperature_rotational"] = e.mean_rotational_temperature()
            scalars["temperature_rotational_final"] = 2.0 * e.rotational_energy() / p.n
        if p.mixture is not None:
            scalars.update(_species_scalars(p, e))
        if p.geometry == "periodic":
            pressure = (
                (p.n * t_mean + e.acc[L.A_VIRIAL] / (2.0 * span)) / area if span > 0 else math.nan
            )
            scalars["pressure"] = pressure
            scalars["compressibility"] = (
                pressure * area / (p.n * t_mean) if t_mean > 0 else math.nan
            )
        elif p.geometry == "box":
            scalars.update(_box_scalars(p, e, start, span, coll_s))
        else:
            scalars["pressure"] = (
                e.acc[L.A_WALL_IMPULSE] / (2 * math.pi * p.length * span) if span > 0 else math.nan
            )
        hist = None
        if d.phase in ("sampling", "done"):
            frames = int(cnt[L.C_SAMPLES] - start[L.C_SAMPLES])
            hist = VelocityHistogram(
                e.hist.copy(),
                float(e.fpar[L.F_HIST_LO]),
                1.0 / float(e.fpar[L.F_HIST_INVW]),
                e.moments.copy(),
                frames,
            )
        profiles = {}
        if e.prof.shape[0] > 0 and hist is not None and hist.frames > 0:
            edges = np.linspace(0.0, p.length, p.profile_bins + 1)
            counts = e.prof[:, 0]
            ring_area = np.pi * np.diff(edges**2)
            with np.errstate(invalid="ignore", divide="ignore"):
                # a mixture's profile counts disks of every size: its area fraction takes the
                # mean r^2 (exact where the composition is uniform)
                mean_r2 = float(np.mean(e.radii() ** 2)) if p.mixture is not None else p.radius**2
                profiles = {
                    "r_edges": edges,
                    "counts": counts.copy(),
                    "area_fraction": counts * np.pi * mean_r2 / (hist.frames * ring_area),
                    "temperature": 0.5 * e.prof[:, 1] / counts,
                }
        if p.geometry == "box" and e.prof.shape[0] > 0 and hist is not None and hist.frames > 0:
            profiles = _box_profiles(p, e.prof, hist.frames)
            scalars["profile_axis"] = p.axis
            scalars["profile_centres"] = profiles["centres"].tolist()
            scalars["profile_number_density"] = profiles["number_density"].tolist()
            scalars["profile_area_fraction"] = profiles["area_fraction"].tolist()
            scalars["profile_temperature"] = profiles["temperature"].tolist()
            scalars["profile_temperature_x"] = profiles["temperature_x"].tolist()
            scalars["profile_temperature_y"] = profiles["temperature_y"].tolist()
        series = {k: np.asarray(v) for k, v in d.series.items()}
        snaps = {}
        if d.snapshots.get("time"):
            snaps = {k: np.asarray(v) for k, v in d.snapshots.items()}
        meta = {
            "version": __version__,
            "seed": self.seed,
            "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            "compile_time_s": self.compile_seconds,
        }
        if wall_time is not None:
            meta["wall_time_s"] = wall_time
        params = p.to_dict()
        params["seed"] = self.seed
        return Result(
            kind="edmd",
            params=params,
            scalars=scalars,
            histogram=hist,
            series=series,
            profiles=profiles,
            state=self._state_arrays(),
            snapshots=snaps,
            meta=meta,
        )


def _check_threshold(name: str, value: object) -> None:
    """Refuse a stop threshold of :meth:`Simulation.step` that is not None or a number >= 0
    (inf: no stop)."""
    if value is not None and (
        isinstance(value, bool)
        or not isinstance(value, int | float | np.integer | np.floating)
        or not value >= 0
    ):
        raise ParameterError(f"{name} must be a number >= 0 or None, got {value!r}")


def _points_to(next_point: int, every: int, count: int) -> int:
    """Series points from the one at ``next_point`` to the first at ``count`` collisions or
    more (points every ``every`` collisions), both included."""
    return 1 + max(0, -((next_point - count) // every))


def _box_scalars(p: SimulationParams, e: Engine, start: list, span: float, coll_s: int) -> dict:
    """The box's numbers per side: hits, energy given, pressure (normal momentum given per
    unit length and time, over the sampling phase), and q per wall kind."""
    out: dict = {
        "walls": p.walls or "elastic",
        "gravity": list(p.gravity),
        "box": [p.length, p.height],
    }
    lengths = {"left": p.height, "right": p.height, "bottom": p.length, "top": p.length}
    impulse = 0.0
    wall_length = 0.0
    per_kind: dict[str, int] = {}
    for k, side in enumerate(SIDES):
        kind = p.sides[side]
        if kind == "periodic":
            continue
        hits_s = int(e.cnt[L.C_SIDE_HITS + k] - start[L.C_SIDE_HITS + k])
        out[f"wall_{side}_kind"] = kind
        out[f"wall_{side}_hits"] = int(e.cnt[L.C_SIDE_HITS + k])
        out[f"wall_{side}_energy"] = float(e.acc[L.A_SIDE_INJ + k])
        imp = float(e.acc[L.A_SIDE_IMP + k])
        out[f"wall_{side}_pressure"] = imp / (lengths[side] * span) if span > 0 else math.nan
        impulse += imp
        wall_length += lengths[side]
        per_kind[kind] = per_kind.get(kind, 0) + hits_s
    out["pressure"] = impulse / (wall_length * span) if span > 0 and wall_length > 0 else math.nan
    for kind, hits_s in per_kind.items():
        # q of the paper: energy-giving events per two pair collisions, here one wall kind's hits
        out[f"q_{kind}"] = 0.5 * hits_s / coll_s if coll_s > 0 else math.inf
    out["potential_energy_final"] = e.potential_energy()
    return out


def _box_profiles(p: SimulationParams, prof: np.ndarray, frames: int) -> dict:
    """Profiles along the box's axis from the sampling sums ``prof`` (bins, 5) over ``frames``.

    ``number_density``: disks per unit area per bin, time-averaged over the sampling instants;
    ``temperature_x``/``_y``: <v_x^2>, <v_y^2> of the disks in the bin (c.o.m. frame of the
    whole gas; the local mean flow, which a steady box has none of, is not subtracted, its
    sums are in ``sum_vx``/``sum_vy``); ``temperature``: their mean, m <v^2> / 2. In a
    mixture the sums are mass-weighted (``temperature_x`` = <m v_x^2>) and the area fraction is
    pi sum r_i^2 per unit area (the sum kept in the profile's column 5).
    """
    extent = p.length if p.axis == "x" else p.height
    across = p.height if p.axis == "x" else p.length
    edges = np.linspace(0.0, extent, p.profile_bins + 1)
    counts = prof[:, 0].copy()
    area = np.diff(edges) * across
    with np.errstate(invalid="ignore", divide="ignore"):
        tx = prof[:, 1] / counts
        ty = prof[:, 2] / counts
        density = counts / (frames * area)
        return {
            "edges": edges,
            "centres": 0.5 * (edges[1:] + edges[:-1]),
            "counts": counts,
            "number_density": density,
            "area_fraction": (
                np.pi * prof[:, 5] / (frames * area)
                if prof.shape[1] > 5
                else density * np.pi * p.radius**2
            ),
            "temperature_x": tx,
            "temperature_y": ty,
            "temperature": 0.5 * (tx + ty),
            "sum_vx": prof[:, 3].copy(),
            "sum_vy": prof[:, 4].copy(),
        }


def _species_scalars(p: SimulationParams, e: Engine) -> dict[str, Any]:
    """The per-species observables of a mixture (JSON summary key ``species`` and friends).

    ``temperature`` of a species is the mean over the sampling instants of m_s <v^2>_s / 2 (c.o.m.
    frame: the mass-weighted mean velocity removed), ``temperature_final`` the same now;
    ``a2`` = <v^4> / (2 <v^2>^2) - 1 and ``kurtosis`` = 3 (1 + a2) (the component kurtosis of an
    isotropic distribution) from the same samples. ``collisions`` counts the sampling phase's
    collisions of the species' disks (a collision of two of its disks counts twice) and ``q``
    its kicks per disk collision.
    """
    s_count = len(p.species_counts)
    pc = e.pcount[:, :s_count]
    kicks = e.pcount[:, s_count]
    final = e.species_temperatures()
    rows = []
    species = p.mixture or ()
    for s, (sp, n_s) in enumerate(zip(species, p.species_counts, strict=True)):
        count, v2, v4, iw2 = (float(x) for x in e.sp_mom[s, : L.SM_COLS])
        mean_v2 = v2 / count if count > 0 else math.nan
        a2 = (v4 / count) / (2.0 * mean_v2**2) - 1.0 if count > 0 else math.nan
        disk_coll = int(pc[s].sum() + pc[s, s])
        row = {
            "n": int(n_s),
            "fraction": sp.fraction,
            "radius": float(e.spec[s, L.SP_RADIUS]),
            "mass": float(e.spec[s, L.SP_MASS]),
            "temperature": 0.5 * sp.mass * mean_v2,
            "temperature_final": float(final[s]),
            "a2": a2,
            "kurtosis": 3.0 * (1.0 + a2),
            "samples": int(count),
            "collisions": disk_coll,
        }
        if p.rough:
            row["temperature_rotational"] = iw2 / count if count > 0 else math.nan
        if p.heating != "none":
            row["heatings"] = int(kicks[s])
            row["q"] = int(kicks[s]) / disk_coll if disk_coll > 0 else math.inf
        rows.append(row)
    return {"species": rows, "species_pair_collisions": pc.tolist()}


@contextmanager
def _stop_requests() -> Iterator[list[int]]:
    """Note Ctrl-C, SIGTERM and SIGHUP instead of raising where they arrive.

    Yields the list of signals received; the run loop stops at its next safe point (between
    two kernel calls) when it is not empty, checkpoints, and raises :class:`Interrupted`. A
    ``KeyboardInterrupt`` raised wherever the signal lands can fall inside h5py, which then
    swallowed it (the run went on) or left HDF5 broken for the checkpoint written on the way
    out (the process died by SIGSEGV). Outside the main thread signals are left alone.
    """
    received: list[int] = []

    def handler(signum, frame):
        received.append(signum)

    caught = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
    try:
        old = {s: signal.signal(s, handler) for s in caught}
    except ValueError:  # not in the main thread
        yield received
        return
    try:
        yield received
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def run(
    sim: Simulation,
    *,
    progress: bool = False,
    save: Callable[[Simulation], object] | None = None,
    save_every: float = 300.0,
) -> Result:
    """Drive ``sim`` to its end and return its :class:`Result`.

    Parameters
    ----------
    sim : Simulation
        A new simulation, or one rebuilt with :meth:`Simulation.from_state`.
    progress : bool
        Show a progress bar (collisions/s, simulated time, ETA).
    save : callable, optional
        ``save(sim)`` stores the simulation (e.g. writes a checkpoint of ``sim.to_state()``) and
        returns where; called every ``save_every`` wall-clock seconds, and when the run is
        interrupted (Ctrl-C, SIGTERM) or fails.
    save_every : float
        Wall-clock seconds between two calls of ``save``.

    Returns
    -------
    Result

    Raises
    ------
    Interrupted
        On Ctrl-C or SIGTERM, after ``save``; its ``checkpoint`` is what ``save`` returned.
    """
    bar = _ProgressBar(sim) if progress else None
    wall0 = last_save = time.perf_counter()
    wall_before = sim.wall_seconds

    def save_now():
        sim.wall_seconds = wall_before + time.perf_counter() - wall0
        return save(sim) if save is not None else None

    try:
        with _stop_requests() as stop:
            while sim.step():
                if stop:
                    raise Interrupted(stop[0])
                if bar is not None:
                    bar.update()
                if save is not None and time.perf_counter() - last_save > save_every:
                    save_now()
                    last_save = time.perf_counter()
        # after the handlers are restored: one that came during the last step, or was handed
        # over by an enclosing sweep's handler just before, must not be lost
        if stop:
            raise Interrupted(stop[0])
    except KeyboardInterrupt as exc:
        signum = exc.signum if isinstance(exc, Interrupted) else signal.SIGINT
        raise Interrupted(signum, checkpoint=save_now()) from None
    except Exception:
        save_now()
        raise
    finally:
        if bar is not None:
            bar.close()
    sim.wall_seconds = wall_before + time.perf_counter() - wall0
    return sim.result(wall_time=sim.wall_seconds)


def simulate(
    params: SimulationParams | None = None,
    seed: int | None = None,
    *,
    progress: bool = False,
    **kwargs,
) -> Result:
    """Run an event-driven simulation in memory and return its :class:`Result`.

    :func:`granulargas.simulate` is this function with checkpoints and a result file
    (``checkpoint=``, ``resume=``, ``output=``).

    Parameters
    ----------
    params : SimulationParams, optional
        The run's parameters; alternatively give them as keyword arguments.
    seed : int, optional
        Root seed (None: drawn from the OS and recorded in the result).
    progress : bool
        Show a progress bar (collisions/s, simulated time, ETA).
    **kwargs
        Fields of :class:`SimulationParams`, building ``params`` or overriding its fields.

    Returns
    -------
    Result
    """
    return run(Simulation(make_params(params, kwargs), seed), progress=progress)


def make_params(params: SimulationParams | None, changes: dict) -> SimulationParams:
    """``params`` with ``changes`` applied, or new parameters from ``changes``."""
    if params is None:
        return SimulationParams(**changes)
    return params.replace(**changes) if changes else params


class _ProgressBar:
    def __init__(self, sim: Simulation):
        from tqdm import tqdm

        self.sim = sim
        self.bar = tqdm(total=None, unit="", dynamic_ncols=True, leave=False, desc="warm-up")
        self.t0 = time.perf_counter()
        self.c0 = sim.engine.counter(L.C_COLLISIONS)
        self.last = 0.0

    def update(self) -> None:
        now = time.perf_counter()
        if now - self.last < 0.2:
            return
        self.last = now
        done, total = self.sim.progress
        e = self.sim.engine
        if math.isfinite(total):
            if self.bar.total != total:
                self.bar.reset(total=total)
                self.bar.set_description("sampling")
            self.bar.n = min(done, total)
        rate = (e.counter(L.C_COLLISIONS) - self.c0) / max(now - self.t0, 1e-9)
        self.bar.set_postfix_str(f"coll/s={rate:.3g} t={e.time:.4g}", refresh=False)
        self.bar.refresh()

    def close(self) -> None:
        self.bar.close()
