"""Refuse up front a run that this machine cannot do: too much memory, too many steps.

Valid parameters can still describe a run that would end in a ``MemoryError`` after minutes of
set-up, or never end: ``n = 10**9`` disks, a uniform-heating step every ``1e-300`` time units, a
mean-field run of ``10**18`` collisions. :func:`check_simulation` and :func:`check_meanfield`
estimate the memory and the number of steps before anything is allocated or compiled and raise
:class:`~granulargas.errors.InfeasibleRunError` with the estimate when it is out of reach.

The memory estimate is what the engine allocates at the least; the step estimate is good to a
factor of two or so (the tests compare it with runs). The limit ``MAX_STEPS`` is far beyond any
run this package is meant for (10^12 events take days on one core), so that a refused run is
certainly out of reach.
"""

from __future__ import annotations

import math
import os

from granulargas._core import layout as L
from granulargas._core.meanfield import N_SERIES
from granulargas._core.sampling import PAIRWISE_TASKS, PAIRWISE_VALUES
from granulargas.api.engine import SERIES_BATCH, enskog_collision_rate
from granulargas.errors import InfeasibleRunError

#: Most heating steps, pair collisions or mean-field events a run may need.
MAX_STEPS = 1e12
#: Bytes per disk of the engine's tables: ``pf`` and ``pi`` rows, ``tlast``, the event times,
#: the heating permutation, the angular velocities and the kick buffer (api/engine.py).
ENGINE_BYTES_PER_DISK = 8 * L.PF_COLS + 4 * L.PI_COLS + 8 * 4 + 16
#: Bytes per disk of the event queue at the most: P + (P - 1) / 3 + 3 positions of 16 bytes with
#: P = 4^L < 4 N leaves (_core/queue.py), under 85.4 N + 48; it is rebuilt from the event times,
#: not part of the engine's state.
QUEUE_BYTES_PER_DISK = 86
#: Bytes per disk held besides the tables: positions and velocities at placement and in the
#: result's final state.
STATE_BYTES_PER_DISK = 4 * 16
#: Bytes per disk of one snapshot (positions and velocities).
SNAPSHOT_BYTES_PER_DISK = 32
#: Bytes per disk of the series points' scratch (``Engine.spos``, ``svel`` under gravity,
#: ``siscr``, ``sfscr``: _core.engine.new_series_scratch), and the bytes besides (the rows
#: of one kernel call and the pairwise sums' stack).
SERIES_BYTES_PER_DISK = 16 + 16 + 6 * 8 + 2 * 8
SERIES_BYTES = 8 * (SERIES_BATCH * L.SR_COLS + 2 + 2 * PAIRWISE_TASKS + PAIRWISE_VALUES)


def physical_memory() -> int | None:
    """Bytes of physical memory of this machine, or None where the OS does not say."""
    try:
        pages = os.sysconf("SC_PHYS_PAGES")
        size = os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, OSError, ValueError):
        return None
    if pages <= 0 or size <= 0:
        return None
    return int(pages) * int(size)


def _gb(nbytes: float) -> str:
    return f"{nbytes / 1e9:.3g} GB"


def simulation_memory(params) -> int:
    """Bytes an event-driven run of ``params`` (a SimulationParams) allocates at the least.

    The engine's per-disk tables and cell list, the positions and velocities, the snapshots and
    the histogram; at placement, the random-sequential-addition grid of cells no wider than
    sqrt(2) r (``_core.placement``) while only the positions exist.
    """
    n, r = params.n, params.radius
    side = params.length if params.geometry == "periodic" else 2.0 * params.length
    cells = min(int(side / (2.0 * params.radius_max)), int(math.sqrt(2.0 * n)) + 1) ** 2
    running = (
        n
        * (
            ENGINE_BYTES_PER_DISK
            + QUEUE_BYTES_PER_DISK
            + STATE_BYTES_PER_DISK
            + SERIES_BYTES_PER_DISK
        )
        + SERIES_BYTES
        + 8 * cells
        + 8 * params.nbins
        + n * SNAPSHOT_BYTES_PER_DISK * params.snapshots
    )
    grid = math.ceil(side / (math.sqrt(2.0) * r)) ** 2
    if params.geometry == "box":  # a W x H grid, cells at most about 2 N
        cells = min(int(params.length * params.height / (4.0 * r * r)), 2 * n + 1)
        running = running - 8 * min(int(side / (2.0 * r)), int(math.sqrt(2.0 * n)) + 1) ** 2
        running += 8 * cells
        w = math.ceil(params.length / (math.sqrt(2.0) * r))
        grid = w * math.ceil(params.height / (math.sqrt(2.0) * r))
    placing = 8 * grid + 16 * n
    return int(max(running, placing))


def _log_collision_rate(params, log_temperature: float) -> float:
    """log of the Enskog collision rate per disk at temperature exp(log_temperature)."""
    rate_at_1 = enskog_collision_rate(params.n / params.box_area, params.radius, params.phi, 1.0)
    return math.log(rate_at_1) + 0.5 * log_temperature


def uniform_heating_steps(params) -> float:
    """Estimated heating steps of a uniformly heated run (a SimulationParams); 0 otherwise.

    The run lasts its warm-up (the fixed time given; an automatic warm-up counts as none, its
    length is not known in advance) and its sampling phase (the time given, the collisions given
    at the Enskog rate, or the samples at ``n`` per sampling instant). The collision rate is the
    one at the larger of the initial temperature and the steady one, where the energy ``f kick^2
    / dt`` a disk receives per unit time balances the ``(1 - eta^2) T omega(T) / 2`` it loses in
    collisions (a hotter gas collides faster, so this is the shorter estimate). Computed in
    logarithms: ``dt`` may be 1e-300 and ``kick`` 1e100.
    """
    if params.heating != "uniform":
        return 0.0
    log_dt = math.log(params.dt)
    f = params.heated_per_step / params.n
    if params.restitution == "viscoelastic":
        # eps at the typical normal speed of the initial temperature (delta = 0, elastic, is
        # refused with heating by the parameters)
        from granulargas.api.restitution import viscoelastic_restitution

        g = math.sqrt(2.0 * params.temperature)
        loss = 1.0 - float(viscoelastic_restitution(g, params.delta)[0]) ** 2
        loss = max(loss, 1e-300)
    else:
        loss = 1.0 - params.eta_mean**2  # > 0: heating with eta = 1 is refused by the parameters
    log_rate_1 = _log_collision_rate(params, 0.0)
    log_t_steady = (2.0 / 3.0) * (
        math.log(2.0 * f) + 2.0 * math.log(params.kick) - log_dt - math.log(loss) - log_rate_1
    )
    log_rate = _log_collision_rate(params, max(math.log(params.temperature), log_t_steady))
    rate = math.exp(min(log_rate, 700.0))

    def collision_time(per_disk: float) -> float:
        return per_disk / rate

    warm = 0.0 if params.warmup == "auto" else float(params.warmup)
    if params.time is not None:
        run = params.time
    elif params.samples is not None:
        sample_dt = params.sample_dt if params.sample_dt is not None else params.dt
        run = math.ceil(params.samples / params.n) * sample_dt
    elif params.collisions is not None:
        run = collision_time(2.0 * params.collisions / params.n)
    else:
        per_disk = 100.0 if params.collisions_per_disk is None else params.collisions_per_disk
        run = collision_time(per_disk)
    total = warm + run
    if total <= 0.0:
        return 0.0
    return math.exp(min(math.log(total) - log_dt, 700.0))


def check_simulation(params) -> None:
    """Raise InfeasibleRunError if the event-driven run of ``params`` cannot be done here.

    Parameters
    ----------
    params : SimulationParams

    Raises
    ------
    InfeasibleRunError
        If the estimated memory exceeds the machine's physical memory, or the run needs more
        than ``MAX_STEPS`` heating steps or pair collisions.
    """
    need = simulation_memory(params)
    have = physical_memory()
    if have is not None and need > have:
        raise InfeasibleRunError(
            f"n = {params.n} disks need at least {_gb(need)} of memory ({need / params.n:.0f} "
            f"bytes per disk at phi = {params.phi:g} with snapshots = {params.snapshots}), more "
            f"than this machine's {_gb(have)}: reduce n"
        )
    collisions = None
    if params.collisions is not None:
        collisions = float(params.collisions)
    elif params.collisions_per_disk is not None:
        collisions = params.collisions_per_disk * params.n / 2.0
    if collisions is not None and collisions > MAX_STEPS:
        raise InfeasibleRunError(
            f"the run asks for {collisions:.3g} pair collisions, more than {MAX_STEPS:.0e} "
            "(days of computing): reduce collisions or collisions_per_disk"
        )
    steps = uniform_heating_steps(params)
    if steps > MAX_STEPS:
        raise InfeasibleRunError(
            f"uniform heating every dt = {params.dt:.3g} needs about {steps:.3g} heating steps "
            f"for this run (estimated from its length and the Enskog collision rate), more than "
            f"{MAX_STEPS:.0e}: increase dt or shorten the run"
        )


def meanfield_memory(params) -> int:
    """Bytes a mean-field run of ``params`` (a MeanFieldParams) allocates at the least."""
    frames = -(-params.collisions_resolved // params.sample_every_resolved)
    return int(16 * params.n + 8 * N_SERIES * frames + 8 * params.nbins)


def meanfield_events(params) -> float:
    """Events (pair collisions and heatings) of a mean-field run of ``params``."""
    collisions = float(params.warmup_resolved) + float(params.collisions_resolved)
    return collisions * (1.0 + params.q_pair)


def check_meanfield(params) -> None:
    """Raise InfeasibleRunError if the mean-field run of ``params`` cannot be done here.

    Parameters
    ----------
    params : MeanFieldParams

    Raises
    ------
    InfeasibleRunError
        If the estimated memory (velocities, the per-frame series) exceeds the machine's
        physical memory, or the run has more than ``MAX_STEPS`` events.
    """
    need = meanfield_memory(params)
    have = physical_memory()
    if have is not None and need > have:
        raise InfeasibleRunError(
            f"the mean-field run needs at least {_gb(need)} of memory (n = {params.n} "
            f"velocities and one frame every sample_every = {params.sample_every_resolved} "
            f"collisions of {params.collisions_resolved}), more than this machine's "
            f"{_gb(have)}: reduce n or collisions, or increase sample_every"
        )
    events = meanfield_events(params)
    if events > MAX_STEPS:
        raise InfeasibleRunError(
            f"the mean-field run has about {events:.3g} events (warm-up {params.warmup_resolved}"
            f" and collisions {params.collisions_resolved} pair collisions, q_pair = "
            f"{params.q_pair:.3g} heatings each), more than {MAX_STEPS:.0e}: reduce collisions "
            "or q"
        )
