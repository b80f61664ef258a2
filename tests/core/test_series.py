"""A run's series points taken by the event loop (``_core.engine.series_point``).

The loop takes a point right after the collision that brings the count to the next one and
goes on; before, it returned to Python there, which computed the point and called it again.
Both must give the same points and leave the same state bit for bit (the stall check's block
sums included), and each point must be what the engine's own observables say.
"""

import numpy as np
import pytest

from granulargas._core import layout as L
from granulargas.api import simulate as S
from granulargas.api.engine import SERIES_BATCH, Engine
from granulargas.api.params import SimulationParams

try:
    from tests.core.test_structure import brute_counts
except ImportError:  # run from inside tests/
    from core.test_structure import brute_counts

CASES = [
    dict(phi=0.3, eta=0.9),
    dict(geometry="circle", heating="boundary", phi=0.1, eta=0.8),
    dict(heating="uniform", dt=0.05, kick=0.1, phi=0.1, eta=0.8),
    dict(phi=0.3, species=((0.6, 1.0, 1.0), (0.4, 2.0, 3.7)), eta=0.9, beta=0.5),
    dict(
        geometry="box",
        box=(60.0, 50.0),
        walls="x=periodic,bottom=thermal,top=elastic",
        gravity=(0.0, -0.2),
        species=((0.5, 1.0, 1.0), (0.5, 1.5, 2.0)),
    ),
]


def _engine(n, kw):
    p = SimulationParams(n=n, **kw)
    e = Engine.create(p, np.random.default_rng(11))
    e.set_series(S.CLUSTER_CUTOFF * p.radius, S.CLUSTER_NEIGHBOURS)
    e.advance(collision_target=3 * n)
    return e


@pytest.mark.parametrize("kw", CASES)
def test_points_in_the_loop_are_those_of_a_kernel_stopped_at_each(kw):
    n, every, points = 200, 37, 23
    a, b = _engine(n, kw), _engine(n, kw)
    c0 = a.counter(L.C_COLLISIONS) + 5
    # a: the loop takes the points, 10 per call (so that it also stops with a full buffer)
    rows_a = []
    nxt = c0
    while len(rows_a) < points:
        status = a.advance(
            collision_target=c0 + every * (points - 1), series_next=nxt, series_every=every,
            series_capacity=min(10, points - len(rows_a)),
        )  # fmt: skip
        got = a.series_rows().copy()
        assert len(got) >= 1 and status in (L.S_SERIES_FULL, L.S_COLLISIONS)
        rows_a.extend(got)
        nxt = int(got[-1, L.SR_COLLISIONS]) + every
    # b: stopped at each point, which is computed afterwards
    rows_b = []
    for k in range(points):
        b.advance(collision_target=c0 + every * k)
        rows_b.append(b.series_point_now().copy())
    np.testing.assert_array_equal(np.array(rows_a), np.array(rows_b))
    assert [int(r[L.SR_COLLISIONS]) for r in rows_a] == [c0 + every * k for k in range(points)]
    for name in ("pf", "pi", "acc", "cnt", "ev_t", "omega", "moments", "hist"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


@pytest.mark.parametrize("kw", CASES)
def test_a_point_is_the_engines_energy_clusters_and_potential(kw):
    e = _engine(300, kw)
    p = e.params
    for _ in range(3):
        e.advance(collision_target=e.counter(L.C_COLLISIONS) + 400)
        row = e.series_point_now()
        assert row[L.SR_TIME] == e.time
        assert row[L.SR_COLLISIONS] == e.counter(L.C_COLLISIONS)
        assert row[L.SR_KE] == e.kinetic_energy()
        pos = e.positions()
        counts = brute_counts(pos, S.CLUSTER_CUTOFF * p.radius, p.geometry == "periodic", p.length)
        assert row[L.SR_CLUSTER] == float(np.mean(counts >= S.CLUSTER_NEIGHBOURS))
        potential = e.potential_energy() if p.geometry == "box" else 0.0
        assert row[L.SR_POTENTIAL] == potential


def test_the_loop_takes_no_point_unless_asked():
    e = _engine(200, CASES[0])
    before = e.series.copy()
    e.advance(collision_target=e.counter(L.C_COLLISIONS) + 500)
    assert len(e.series_rows()) == 0
    np.testing.assert_array_equal(e.series, before)
    assert e.sctl[L.SC_NEXT] == -1


def test_halving_of_a_long_series_keeps_the_schedule(monkeypatch):
    """With room for 10 points the series halves (every second point kept, the spacing
    doubled after the point that filled it) as it did when Python took each point: the counts
    follow that schedule exactly (the same run before the loop took the points gave
    0, 340, 700, 1100, 1420, 1900)."""
    monkeypatch.setattr(S, "SERIES_MAX", 10)
    n = 40
    p = SimulationParams(n=n, phi=0.2, eta=0.9, collisions=2000)
    sim = S.Simulation(p, seed=3)
    while sim.step():
        pass
    got = sim.driver.series["collisions"]
    expected: list[int] = []
    every, nxt, end = n // 2, 0, sim.engine.counter(L.C_COLLISIONS)
    while nxt <= end:
        c = nxt
        expected.append(c)
        if len(expected) >= 10:
            expected = expected[::2]
            every *= 2
        nxt = c + every
    assert got == expected
    assert len(got) < 10 and SERIES_BATCH >= 10


def _one_point_per_call(monkeypatch):
    """Make every Simulation.step end at the next series point: the old granularity, where
    Python looked at the run after every point."""
    step = S.Simulation.step

    def old_step(self, event_budget=2_000_000, points=None, until_samples=None, **_):
        return step(self, event_budget, points=1)

    monkeypatch.setattr(S.Simulation, "step", old_step)


def _same(a, b):
    np.testing.assert_array_equal(a.histogram.counts, b.histogram.counts)
    np.testing.assert_array_equal(a.histogram.moments, b.histogram.moments)
    assert set(a.series) == set(b.series)
    for k in a.series:
        np.testing.assert_array_equal(np.asarray(a.series[k]), np.asarray(b.series[k]), k)
    for k, v in a.scalars.items():
        if not any(w in k for w in ("wall", "time_s", "per_s", "seconds")):  # timings
            assert v == b.scalars[k] or (v != v and b.scalars[k] != b.scalars[k]), k


@pytest.mark.parametrize(
    "kw",
    [
        dict(geometry="circle", heating="boundary", phi=0.05, eta=0.7, samples=4000),
        dict(heating="uniform", dt=0.05, kick=0.1, phi=0.1, eta=0.8, samples=3000),
    ],
)
def test_a_run_to_a_number_of_samples_ends_where_it_did(monkeypatch, kw):
    """Its kernel stops at the first point with the samples (a small event budget stops it
    between points too, at the same events either way)."""
    p = SimulationParams(n=60, **kw)

    def run():
        sim = S.Simulation(p, seed=5)
        while sim.step(event_budget=900):
            pass
        return sim.result()

    many = run()
    _one_point_per_call(monkeypatch)
    _same(many, run())


BY_LENGTH = [dict(samples=6000), dict(time=2.0), dict(collisions=1700)]


@pytest.mark.parametrize("length", BY_LENGTH)
def test_the_batches_of_a_sweep_task_are_those_of_a_call_per_point(monkeypatch, length):
    """The kernel stops at each batch edge's point (by samples, time or collisions) where
    Python, looking after every point, marked it; the batches themselves differ."""
    from granulargas.sweep.tasks import _batched_edmd

    p = SimulationParams(n=60, geometry="circle", heating="boundary", phi=0.05, eta=0.7, **length)
    many = _batched_edmd(p, 8, 5)
    _one_point_per_call(monkeypatch)
    one = _batched_edmd(p, 8, 5)
    _same(many, one)
    assert many.series["batch_counts"].shape[0] == 5
    assert len({int(c.sum()) for c in many.series["batch_counts"]}) > 1  # not all one batch


@pytest.mark.parametrize("length", BY_LENGTH)
def test_a_step_ends_at_the_first_point_with_the_progress_asked(length):
    """``step(until_progress=x)`` in the sampling phase ends at the first series point whose
    progress is x or more: one point earlier (stepping a point at a time) it was below x."""
    p = SimulationParams(n=60, geometry="circle", heating="boundary", phi=0.05, eta=0.7, **length)
    sim = S.Simulation(p, seed=4)
    while sim.driver.phase == "warmup":
        sim.step()
    ref = S.Simulation(p, seed=4)
    while ref.driver.phase == "warmup":
        ref.step()
    _, total = sim.progress
    for frac in (0.2, 0.5, 0.9):
        x = frac * total
        sim.step(until_progress=x)
        done, _ = sim.progress
        assert done >= x
        before = ref.progress[0]
        while ref.progress[0] < x:
            before = ref.progress[0]
            ref.step(points=1)
        assert before < x <= ref.progress[0] == done
        assert sim.driver.series["collisions"] == ref.driver.series["collisions"]


@pytest.mark.parametrize("length", BY_LENGTH)
def test_an_infinite_progress_is_no_stop(length):
    """``until_progress=inf`` takes the points as a plain step does, in every unit (a run by
    collisions once raised OverflowError from its point count)."""
    p = SimulationParams(n=60, geometry="circle", heating="boundary", phi=0.05, eta=0.7, **length)
    a, b = S.Simulation(p, seed=4), S.Simulation(p, seed=4)
    while a.step(event_budget=5000, until_progress=float("inf")):
        b.step(event_budget=5000)
    assert not b.step(event_budget=5000)
    assert a.driver.series["collisions"] == b.driver.series["collisions"]


def test_a_stalled_run_keeps_the_points_it_took():
    """The kernel stalls (inelastic collapse) after many points of one call: they are all in
    the series, as when it returned at each, and the next point is after the stall."""
    from granulargas.errors import StallError

    p = SimulationParams(n=400, phi=0.5, eta=0.05, tc=0.0, collisions=5_000_000)
    sim = S.Simulation(p, seed=1)
    with pytest.raises(StallError):
        while sim.step():
            pass
    c = sim.engine.counter(L.C_COLLISIONS)
    every = sim.driver.series_every
    assert c > 20 * every  # many points in the call that stalled
    assert sim.driver.series["collisions"] == list(range(0, c + 1, every))
    assert sim.driver.next_series > c


def test_a_step_uses_at_most_twice_its_event_budget():
    """Heating steps far more frequent than collisions (system events between the points):
    a call returns at the first point after its budget, as it returned at every point before."""
    budget = 20_000
    p = SimulationParams(
        n=100, phi=0.1, eta=0.8, heating="uniform", dt=2e-4, kick=0.003, collisions=10**7,
        warmup=0.0,
    )  # fmt: skip
    sim = S.Simulation(p, seed=1)
    e = sim.engine
    sim.step(event_budget=budget)
    worst = 0
    for _ in range(30):
        before = (e.counter(L.C_EVENTS), e.counter(L.C_SAMPLES), e.counter(L.C_KICKS))
        sim.step(event_budget=budget)
        events = (
            e.counter(L.C_EVENTS) - before[0]
            + e.counter(L.C_SAMPLES) - before[1]
            + (e.counter(L.C_KICKS) - before[2]) // p.n  # heating steps: every disk kicked
        )  # fmt: skip
        worst = max(worst, events)
    assert budget // 2 < worst <= 2 * budget + 1


@pytest.mark.parametrize(
    "kw, name",
    [
        (dict(points=0), "points"),
        (dict(points=2.5), "points"),
        (dict(points=True), "points"),
        (dict(until_samples=-1.0), "until_samples"),
        (dict(until_samples=float("nan")), "until_samples"),
        (dict(until_samples="10"), "until_samples"),
        (dict(until_progress=-0.5), "until_progress"),
        (dict(until_progress=None, until_samples=True), "until_samples"),
    ],
)
def test_step_refuses_bad_point_arguments(kw, name):
    from granulargas.errors import ParameterError

    sim = S.Simulation(SimulationParams(n=20, phi=0.1, collisions=100), seed=1)
    with pytest.raises(ParameterError, match=name):
        sim.step(**kw)


@pytest.mark.parametrize(
    "args, name",
    [((0.0, 4), "cutoff"), ((float("inf"), 4), "cutoff"), ((2.5, -1), "min_neighbours")],
)
def test_set_series_refuses_bad_arguments(args, name):
    from granulargas.errors import ParameterError

    e = Engine.create(SimulationParams(n=20, phi=0.1), np.random.default_rng(0))
    with pytest.raises(ParameterError, match=name):
        e.set_series(*args)
