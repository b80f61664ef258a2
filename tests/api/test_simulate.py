"""Driven runs: steady-state sampling, q, shapes of the distributions, resume, result files."""

import dataclasses
import json
import math
import struct

import h5py
import numpy as np
import pytest

import granulargas as gg
from granulargas.api.simulate import Interrupted, Simulation
from granulargas.errors import ParameterError
from granulargas.io.checkpoint import load_checkpoint, save_checkpoint
from granulargas.io.hdf5 import ResultFileError
from granulargas.io.run import resume_simulation


def _batch_kurtosis(seeds, **kw):
    """Mean and standard error of the kurtosis over independent runs."""
    k = [gg.simulate(seed=s, **kw).summary()["kurtosis"] for s in seeds]
    return float(np.mean(k)), float(np.std(k, ddof=1) / math.sqrt(len(k)))


def test_uniform_heating_with_frequent_kicks_is_nearly_gaussian():
    """q >> 1: van Noije & Ernst give a2 = -0.013 at eta = 0.8 (kurtosis 3(1 + a2))."""
    r = gg.simulate(
        n=400,
        phi=0.05,
        eta=0.8,
        heating="uniform",
        dt=0.5,
        kick=0.1,
        collisions_per_disk=150,
        seed=2,
    )
    s = r.summary()
    assert s["q"] > 10
    assert abs(s["a2"]) < 0.04
    assert abs(s["kurtosis"] - 3) < 0.12


def test_boundary_heating_at_eta_06_is_strongly_non_gaussian():
    mean, err = _batch_kurtosis(
        range(3),
        n=350,
        phi=0.05,
        eta=0.6,
        geometry="circle",
        heating="boundary",
        collisions_per_disk=100,
    )
    # a Gaussian has 3; the paper's boundary-heated eta = 0.6 curve has fat tails
    assert mean - 3 > 1.0 and mean - 3 > 5 * err


def test_shape_does_not_depend_on_the_wall_kick_amplitude():
    """Without another velocity scale, kick -> lambda * kick only rescales velocity and time."""
    kw = dict(
        n=200, phi=0.08, eta=0.7, geometry="circle", heating="boundary", collisions_per_disk=150
    )
    k1, e1 = _batch_kurtosis(range(4), kick=1.0, **kw)
    k2, e2 = _batch_kurtosis(range(10, 14), kick=5.0, temperature=25.0, **kw)
    assert abs(k1 - k2) < 3 * math.hypot(e1, e2) + 0.02
    s1 = gg.simulate(kick=1.0, seed=3, **kw).summary()
    s2 = gg.simulate(kick=5.0, temperature=25.0, seed=3, **kw).summary()
    assert s2["sigma_x"] / s1["sigma_x"] == pytest.approx(5.0, rel=0.15)


def test_profiles_and_ring_sampling():
    r = gg.simulate(
        n=300,
        phi=0.1,
        eta=0.7,
        geometry="circle",
        heating="boundary",
        collisions_per_disk=80,
        seed=4,
    )
    prof = r.profiles
    assert len(prof["r_edges"]) == 21
    # total disks counted per frame equals N (every disk is in some radial bin)
    assert np.sum(prof["counts"]) / r.histogram.frames == pytest.approx(300)
    # boundary heating: the gas is hotter near the wall than in the middle
    t = prof["temperature"]
    assert t[-2] > t[2]
    # the ring holds only part of the disks
    per_frame = r.histogram.samples / r.histogram.frames
    assert 0 < per_frame < 300


def test_clustered_state_is_detected():
    """Boundary heating at low eta forms a liquid-like cluster (Fig. 1); at eta ~ 1 it does not.

    Cluster fraction: disks with >= 4 other centres within 2.5 r. In a uniform gas at
    phi = 0.05 the mean number of centres within 2.5 r is 6.25 phi ~ 0.3, so 4 or more is rare.
    """
    kw = dict(
        n=350, phi=0.05, geometry="circle", heating="boundary", collisions_per_disk=300, seed=1
    )
    dense = gg.simulate(eta=0.4, **kw).series["cluster_fraction"]
    dilute = gg.simulate(eta=0.95, **kw).series["cluster_fraction"]
    tail = slice(-len(dense) // 4, None)
    assert np.mean(dense[tail]) > 0.1
    assert np.mean(dilute[tail]) < 0.02


def _physics(result):
    h = result.histogram
    return (
        h.counts,
        h.moments,
        result.state["positions"],
        result.state["velocities"],
        result.series["kinetic_energy"],
        result.series["time"],
        result.snapshots["positions"],
    )


RESUME_CASES = [
    dict(geometry="circle", heating="boundary", eta=0.7, collisions_per_disk=80),
    dict(heating="uniform", dt=0.3, kick=0.2, eta=0.8, time=300.0),
]


def _resumed_equals_uninterrupted(tmp_path, params, sim, full):
    ckpt = tmp_path / "run.ckpt"
    save_checkpoint(sim.to_state(), ckpt)
    del sim
    resumed = gg.simulate(params, seed=9, checkpoint=ckpt, resume=True)
    for a, b in zip(_physics(full), _physics(resumed), strict=True):
        np.testing.assert_array_equal(a, b)
    skip = {"kernel_time_s", "collisions_per_s"}
    assert {k: v for k, v in full.scalars.items() if k not in skip} == {
        k: v for k, v in resumed.scalars.items() if k not in skip
    }


@pytest.mark.parametrize("kw", RESUME_CASES)
def test_interrupted_and_resumed_run_equals_uninterrupted(tmp_path, kw):
    """A checkpoint taken during the warm-up."""
    params = gg.SimulationParams(n=120, phi=0.05, snapshots=3, **kw)
    full = gg.simulate(params, seed=9)
    sim = Simulation(params, seed=9)
    for k in range(25):  # stop in the middle of the warm-up
        sim.step(event_budget=3000 + 17 * k, points=1)
    assert sim.driver.phase == "warmup"
    _resumed_equals_uninterrupted(tmp_path, params, sim, full)


@pytest.mark.parametrize("kw", RESUME_CASES)
def test_run_resumed_in_the_sampling_phase_equals_uninterrupted(tmp_path, kw):
    """A checkpoint taken in the sampling phase, after a snapshot, with samples taken."""
    params = gg.SimulationParams(n=120, phi=0.05, snapshots=3, **kw)
    full = gg.simulate(params, seed=9)
    sim = Simulation(params, seed=9)
    k = 0
    while sim.driver.snap_index < 1 or sim.progress[0] < 0.5 * sim.progress[1]:
        assert sim.step(event_budget=3000 + 17 * k)
        k += 1
    assert sim.driver.phase == "sampling" and sim.driver.snap_index < params.snapshots
    assert sim.engine.moments[0] > 0
    _resumed_equals_uninterrupted(tmp_path, params, sim, full)


def _assert_same(a, b, where="sim"):
    """a and b are the same: types, values bit for bit, attributes recursively."""
    assert type(a) is type(b), f"{where}: {type(a).__name__} != {type(b).__name__}"
    if isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape, where
        assert a.tobytes() == b.tobytes(), where
    elif isinstance(a, dict):
        assert list(a) == list(b), f"{where}: keys {list(a)} != {list(b)}"
        for k in a:
            _assert_same(a[k], b[k], f"{where}[{k!r}]")
    elif isinstance(a, list | tuple):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _assert_same(x, y, f"{where}[{i}]")
    elif isinstance(a, float):
        assert struct.pack("<d", a) == struct.pack("<d", b), f"{where}: {a!r} != {b!r}"
    elif isinstance(a, np.random.Generator):
        _assert_same(a.bit_generator.state, b.bit_generator.state, f"{where}.bit_generator")
    elif dataclasses.is_dataclass(a) and type(a).__dataclass_params__.frozen:
        assert a == b, where  # parameters: compared as values
    elif hasattr(a, "__dict__"):
        da, db = dict(vars(a)), dict(vars(b))
        # scratch space that no result depends on (Engine.SCRATCH): the same arrays, not the
        # same leftovers
        for name in getattr(type(a), "SCRATCH", ()):
            x, y = da.pop(name), db.pop(name)
            assert x.dtype == y.dtype and x.shape == y.shape, f"{where}.{name}"
        _assert_same(da, db, f"{where}.__dict__")
    else:
        assert a == b, f"{where}: {a!r} != {b!r}"


@pytest.mark.parametrize("kw", RESUME_CASES)
@pytest.mark.parametrize("steps", [0, 30, 10_000])
def test_state_rebuilds_every_attribute(tmp_path, kw, steps):
    """from_state(to_state()) rebuilds every attribute, also through a checkpoint file.

    vars() are compared recursively, so an attribute that a later version adds to Simulation,
    its Driver or its Engine and forgets in the state makes this test fail.
    """
    params = gg.SimulationParams(n=120, phi=0.05, snapshots=3, **kw)
    sim = Simulation(params, seed=4)
    for _ in range(steps):  # 0: new; 30: warm-up; 10_000: finished
        if not sim.step(event_budget=5000, points=1):
            break
    assert sim.driver.phase == {0: "warmup", 30: "warmup", 10_000: "done"}[steps]
    state = sim.to_state()
    values = {k: v for k, v in state.items() if k not in ("driver", "engine")}
    json.dumps(values)  # JSON-able
    _assert_same(sim, Simulation.from_state(state))
    save_checkpoint(state, tmp_path / "c")
    _assert_same(sim, Simulation.from_state(load_checkpoint(tmp_path / "c")))
    # the state is a copy: running on does not change it
    before = sim.to_state()
    sim.step()
    _assert_same(before, state)


def test_state_in_the_sampling_phase_rebuilds_every_attribute(tmp_path):
    params = gg.SimulationParams(
        n=120,
        phi=0.05,
        snapshots=3,
        geometry="circle",
        heating="boundary",
        eta=0.7,
        collisions_per_disk=80,
    )
    sim = Simulation(params, seed=4)
    while sim.driver.snap_index < 1:
        sim.step(event_budget=5000)
    assert sim.driver.phase == "sampling"
    save_checkpoint(sim.to_state(), tmp_path / "c")
    _assert_same(sim, Simulation.from_state(load_checkpoint(tmp_path / "c")))


def test_state_of_another_version_is_refused():
    sim = Simulation(gg.SimulationParams(n=50, phi=0.1, collisions=100), seed=1)
    state = sim.to_state()
    state["state_version"] = 99
    with pytest.raises(ParameterError, match="state_version 99"):
        Simulation.from_state(state)
    with pytest.raises(ParameterError, match="not a Simulation state"):
        Simulation.from_state({"params": {}})


def test_checkpoint_refuses_other_parameters(tmp_path):
    params = gg.SimulationParams(n=50, phi=0.1, collisions=1000)
    sim = Simulation(params, seed=1)
    sim.step()
    save_checkpoint(sim.to_state(), tmp_path / "c")
    with pytest.raises(ResultFileError, match="other parameters"):
        resume_simulation(tmp_path / "c", params.replace(eta=0.5), 1)
    with pytest.raises(ResultFileError, match="seed"):
        resume_simulation(tmp_path / "c", params, 2)
    assert resume_simulation(tmp_path / "missing", params, 1) is None
    save_checkpoint({"something": "else"}, tmp_path / "other")
    with pytest.raises(ResultFileError, match="not a checkpoint of a simulation"):
        resume_simulation(tmp_path / "other", params, 1)


def test_interrupt_saves_a_checkpoint(tmp_path, monkeypatch):
    params = gg.SimulationParams(n=60, phi=0.1, collisions=20_000)
    calls = {"n": 0}
    original = Simulation.step

    def step_then_interrupt(self, *a, **k):
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt
        return original(self, *a, **k)

    monkeypatch.setattr(Simulation, "step", step_then_interrupt)
    with pytest.raises(Interrupted):
        gg.simulate(params, seed=1, checkpoint=tmp_path / "c")
    assert (tmp_path / "c").exists()


def test_a_signal_during_the_last_step_is_not_lost(tmp_path, monkeypatch):
    """SIGTERM while the step that ends the run executes: interrupted, with its checkpoint."""
    import signal

    params = gg.SimulationParams(n=60, phi=0.1, collisions=2_000)
    original = Simulation.step

    def step_signalled_at_the_end(self, *a, **k):
        more = original(self, *a, **k)
        if not more:
            signal.raise_signal(signal.SIGTERM)  # simulate's handler notes it
        return more

    monkeypatch.setattr(Simulation, "step", step_signalled_at_the_end)
    with pytest.raises(Interrupted) as caught:
        gg.simulate(params, seed=1, checkpoint=tmp_path / "c")
    assert caught.value.signum == signal.SIGTERM
    assert (tmp_path / "c").exists()


def test_result_file_roundtrip_and_corruption(tmp_path):
    r = gg.simulate(
        n=60,
        phi=0.05,
        eta=0.8,
        geometry="circle",
        heating="boundary",
        collisions_per_disk=30,
        seed=5,
        output=tmp_path / "r.h5",
    )
    back = gg.load(tmp_path / "r.h5")
    assert back.scalars == r.scalars and back.params == r.params
    np.testing.assert_array_equal(back.histogram.counts, r.histogram.counts)
    np.testing.assert_array_equal(back.state["velocities"], r.state["velocities"])
    assert back.params["seed"] == 5 and back.meta["version"] == gg.__version__
    # truncated file
    data = (tmp_path / "r.h5").read_bytes()
    (tmp_path / "cut.h5").write_bytes(data[: len(data) // 2])
    with pytest.raises(ResultFileError):
        gg.load(tmp_path / "cut.h5")
    # not HDF5 at all
    (tmp_path / "junk.h5").write_bytes(b"not a result file")
    with pytest.raises(ResultFileError):
        gg.load(tmp_path / "junk.h5")
    # a file whose writer never finished
    with h5py.File(tmp_path / "r.h5", "a") as f:
        f.attrs["complete"] = False
    with pytest.raises(ResultFileError, match="incomplete"):
        gg.load(tmp_path / "r.h5")
    with pytest.raises(ResultFileError, match="no such"):
        gg.load(tmp_path / "missing.h5")


def test_histograms_of_two_seeds_merge_exactly():
    """Runs given the same vmax share their edges whatever their warm-up."""
    kw = dict(n=100, phi=0.05, heating="uniform", dt=0.5, eta=0.9, collisions=5000, vmax=60.0)
    a = gg.simulate(seed=1, **kw).histogram
    b = gg.simulate(seed=2, **kw).histogram
    m = a.merge(b)
    assert m.counts.sum() == a.counts.sum() + b.counts.sum()
    np.testing.assert_array_equal(m.moments, a.moments + b.moments)
    with pytest.raises(ValueError, match="different edges"):
        a.merge(gg.simulate(seed=1, **{**kw, "nbins": 100}).histogram)


@pytest.mark.parametrize(
    "kw,needle",
    [
        (dict(heating="uniform", dt=0.0), "dt must be a number > 0"),
        (dict(heating="uniform", dt=1.0, kick=-1.0), "kick must be in"),
        (dict(geometry="circle", heating="boundary", ring=(0.4, 1.2)), "r_out <= box_radius"),
        (dict(heating="boundary"), "needs geometry='circle'"),
        (dict(geometry="circle", heating="uniform", dt=1.0), "needs geometry='periodic'"),
        (dict(heating="uniform"), "dt (time between heating steps) is required"),
        (dict(heating="uniform", dt=1.0, fraction=0.001), "fraction * n must be >= 2"),
        (dict(collisions=10, time=1.0), "at most one run length"),
        (dict(samples=-1), "samples must be an integer >= 0"),
        (dict(eta=-0.1), "eta must be in [0, 1]"),
        (dict(heating="uniform", dt=1.0, eta=1.0), "has no steady state"),
        (dict(geometry="square"), "geometry must be one of"),
    ],
)
def test_bad_parameters(kw, needle):
    with pytest.raises(ValueError) as exc:
        gg.SimulationParams(**{"n": 100, "phi": 0.1, "eta": 0.8, **kw})
    assert needle in str(exc.value)


def test_bad_seed():
    with pytest.raises(ParameterError, match="seed must be a non-negative integer"):
        gg.simulate(n=20, phi=0.1, collisions=10, seed=-3)


def test_partial_uniform_heating_keeps_zero_momentum_and_reports_q():
    r = gg.simulate(
        n=200,
        phi=0.05,
        eta=0.8,
        heating="uniform",
        dt=0.2,
        fraction=0.1,
        collisions_per_disk=40,
        seed=3,
    )
    s = r.summary()
    assert s["heatings"] == s["heating_steps"] * 20
    assert np.max(np.abs(r.state["velocities"].sum(axis=0))) < 1e-8
    assert s["q_pair"] == pytest.approx(2 * s["q"])


def test_rare_kicks_to_all_disks_vs_a_small_heated_fraction():
    """What reproduces the paper's remark that rare heatings give the crossover.

    Kicking every disk at once, rarely (q ~ 0.1), makes the temperature cycle: sampled at a
    fixed phase (just before each kick, the default) P(v) is Gaussian, and only the time average
    over the cycle, a mixture of Gaussians of different widths, has fat tails. Kicking a random
    2 % of the disks at the same q keeps the gas stationary, and its P(v) is non-Gaussian at any
    sampling phase: a few hot disks whose energy cascades down.
    """
    kw = dict(
        n=1000, phi=0.05, eta=0.8, heating="uniform", kick=1.0, collisions_per_disk=150, seed=1
    )
    locked = gg.simulate(dt=100.0, fraction=1.0, **kw).summary()
    averaged = gg.simulate(dt=100.0, fraction=1.0, sample_dt=7.31, **kw).summary()
    few = gg.simulate(dt=2.0, fraction=0.02, **kw).summary()
    few_averaged = gg.simulate(dt=2.0, fraction=0.02, sample_dt=0.1462, **kw).summary()
    assert locked["q"] < 0.2 and few["q"] < 0.2
    assert abs(locked["kurtosis"] - 3) < 0.15
    assert averaged["kurtosis"] > 3.3
    assert few["kurtosis"] > 3.5
    assert few_averaged["kurtosis"] == pytest.approx(few["kurtosis"], abs=0.15)
