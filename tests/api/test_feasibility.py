"""Runs this machine cannot do are refused up front, with the estimate, before any work."""

import time

import numpy as np
import pytest

import granulargas as gg
from granulargas.api import feasibility as F
from granulargas.errors import GranularGasError, InfeasibleRunError, ParameterError


def test_infeasible_is_a_parameter_error_of_the_project():
    assert issubclass(InfeasibleRunError, ParameterError)
    assert issubclass(InfeasibleRunError, GranularGasError)


def test_a_billion_disks_are_refused_before_anything_is_allocated():
    p = gg.SimulationParams(n=10**9, phi=0.05)
    t0 = time.perf_counter()
    with pytest.raises(InfeasibleRunError, match=r"n = 1000000000 disks need at least .* GB"):
        gg.Simulation(p, seed=1)
    assert time.perf_counter() - t0 < 1.0  # refused before compiling or placing disks


def test_memory_limit_is_the_machines(monkeypatch):
    p = gg.SimulationParams(n=2000, phi=0.05, collisions=10)
    need = F.simulation_memory(p)
    monkeypatch.setattr(F, "physical_memory", lambda: need - 1)
    with pytest.raises(InfeasibleRunError, match="more than this machine's"):
        F.check_simulation(p)
    monkeypatch.setattr(F, "physical_memory", lambda: need)
    F.check_simulation(p)
    monkeypatch.setattr(F, "physical_memory", lambda: None)  # the OS does not say: no check
    F.check_simulation(gg.SimulationParams(n=10**9, phi=0.05))


def test_physical_memory_is_the_os_figure():
    import os

    assert F.physical_memory() == os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")


@pytest.mark.parametrize(
    "kw",
    [
        dict(n=300, phi=0.05),
        dict(n=300, phi=0.3, geometry="circle", heating="boundary", eta=0.8, snapshots=4),
    ],
)
def test_memory_estimate_counts_every_per_disk_array_of_the_engine(kw):
    """A per-disk array added to the engine and not to the estimate makes this fail."""
    p = gg.SimulationParams(collisions=10, **kw)
    sim = gg.Simulation(p, seed=1)
    state = sim.engine.to_state()
    per_disk = sum(
        a.nbytes
        for a in state.values()
        if isinstance(a, np.ndarray) and a.ndim >= 1 and a.shape[0] == p.n
    )
    assert per_disk == p.n * F.ENGINE_BYTES_PER_DISK
    e = sim.engine
    series = sum(a.nbytes for a in (e.spos, e.svel, e.siscr, e.sfscr, e.series, e.sctl, e.sctf))
    assert series <= p.n * F.SERIES_BYTES_PER_DISK + F.SERIES_BYTES
    queue = sim.engine.qwho.nbytes  # qtime is a view of the same nodes (_core/queue.py)
    assert queue <= p.n * F.QUEUE_BYTES_PER_DISK
    total = sum(a.nbytes for a in state.values() if isinstance(a, np.ndarray))
    assert total <= F.simulation_memory(p)


@pytest.mark.parametrize(
    "kw",
    [
        dict(n=400, eta=0.8, dt=0.5, kick=0.1, collisions_per_disk=100),
        dict(n=400, eta=0.1, dt=0.01, kick=0.1, collisions_per_disk=100),
        dict(n=300, eta=0.8, dt=2.0, fraction=0.02, warmup=50.0, collisions=20_000),
        dict(n=120, eta=0.8, dt=0.3, kick=0.2, time=300.0),
        dict(n=120, eta=0.8, dt=0.3, kick=0.2, warmup=30.0, samples=60_000),
    ],
)
def test_heating_step_estimate_is_of_the_right_size(kw):
    """Within a factor of 2.5 of the steps taken (the automatic warm-up is not counted)."""
    p = gg.SimulationParams(phi=0.05, heating="uniform", **kw)
    estimate = F.uniform_heating_steps(p)
    steps = gg.simulate(p, seed=1).scalars["heating_steps"]
    assert steps / 2.5 < estimate < 2.5 * steps, (estimate, steps)


@pytest.mark.parametrize(
    "kw,needle",
    [
        (dict(dt=1e-300), "heating steps"),
        (dict(dt=1e-300, kick=1e100), "heating steps"),  # no overflow on the way
        (dict(dt=1e-9, time=1e6), "heating steps"),
        (dict(dt=1.0, collisions_per_disk=1e300), "pair collisions"),
        (dict(dt=1.0, collisions=10**13), "pair collisions"),
    ],
)
def test_runs_of_too_many_steps_are_refused(kw, needle):
    p = gg.SimulationParams(n=350, phi=0.05, eta=0.8, heating="uniform", **kw)
    with pytest.raises(InfeasibleRunError, match=needle):
        gg.Simulation(p, seed=1)


def test_a_long_but_possible_run_passes():
    F.check_simulation(
        gg.SimulationParams(
            n=350, phi=0.05, eta=0.8, heating="uniform", dt=0.01, collisions_per_disk=1e6
        )
    )
    assert F.uniform_heating_steps(gg.SimulationParams(n=50, phi=0.1)) == 0.0


@pytest.mark.parametrize(
    "kw,needle",
    [
        (dict(collisions=10**15), "memory"),
        (dict(collisions=10**15, sample_every=10**9), "events"),
        (dict(q=1e9), "events"),
    ],
)
def test_absurd_meanfield_runs_are_refused(kw, needle):
    t0 = time.perf_counter()
    with pytest.raises(InfeasibleRunError, match=needle):
        gg.meanfield(n=1000, eta=0.8, seed=1, **kw)
    assert time.perf_counter() - t0 < 1.0


def test_meanfield_estimates():
    p = gg.MeanFieldParams(n=1000, eta=0.8, q=0.5, collisions=10_000, sample_every=100)
    assert F.meanfield_events(p) == pytest.approx((p.warmup_resolved + 10_000) * 2.0)
    r = gg.meanfield(p, seed=1)
    assert r.scalars["collisions"] + r.scalars["heatings"] + r.scalars[
        "warmup_collisions"
    ] + r.scalars["warmup_heatings"] == pytest.approx(F.meanfield_events(p), rel=0.05)
    assert F.meanfield_memory(p) >= r.state["velocities"].nbytes + r.histogram.counts.nbytes
