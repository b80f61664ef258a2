"""The engine's box (walls per side, periodic axes, gravity) against the brute-force reference
of tests/reference/box_reference.py, event by event.

As for the periodic box and the circle (tests/core/test_engine_vs_reference.py), chaos limits
an exact comparison to some hundred events: event-time differences start at round-off (1e-15)
and grow about tenfold every 25 collisions, so after 120 events they stay below 1e-9, which
sets the tolerances below. The random wall rules (thermal, kick) draw from generators with the
same seed in the same order, so they too are compared event by event.
"""

import numpy as np
import pytest

from granulargas._core import layout as L
from granulargas.api.engine import Engine
from granulargas.api.params import SimulationParams
from tests.reference.box_reference import random_box_state, run_box_reference

N_EVENTS = 120

CASES = {
    "walls-elastic": dict(walls="left=elastic,right=elastic,bottom=elastic,top=elastic"),
    "walls-elastic-gravity": dict(
        walls="left=elastic,right=elastic,bottom=elastic,top=elastic", gravity=(0.0, -1.0)
    ),
    "periodic-x-thermal-floor-gravity": dict(
        walls="x=periodic,bottom=thermal,top=elastic", gravity=(0.0, -0.7), wall_temperature=2.0
    ),
    "mixed-oblique-gravity": dict(
        walls="left=inelastic,right=thermal,bottom=kick,top=elastic",
        gravity=(0.4, -1.0),
        eta=0.8,
        wall_eta=0.7,
        wall_kick="exponential",
        kick=0.5,
    ),
    "periodic-y-gravity-along-walls": dict(
        walls="left=kick,right=inelastic,y=periodic", gravity=(-0.5, 0.0), eta=0.9, kick=0.3
    ),
    "periodic-both": dict(walls="x=periodic,y=periodic", eta=0.7),
}


def _run(name, seed=5):
    kw = dict(CASES[name])
    params = SimulationParams(n=24, geometry="box", box=(22.0, 16.0), **kw)
    sides = params.sides
    pos, vel = random_box_state(
        params.n,
        params.radius,
        params.length,
        params.height,
        sides["left"] == "periodic",
        sides["bottom"] == "periodic",
        seed=seed,
    )
    e = Engine.create(params, np.random.default_rng(seed), positions=pos, velocities=vel)
    e.fpar[L.F_TC] = 0.0
    e.enable_trace(N_EVENTS)
    e.run_until()
    ref = run_box_reference(
        pos,
        vel,
        params.radius,
        params.length,
        params.height,
        sides,
        gravity=params.gravity,
        eta=params.eta,
        wall_eta=params.wall_eta,
        wall_temperature=params.wall_temperature,
        kick=params.kick,
        wall_kick=params.wall_kick,
        rng=np.random.default_rng(seed),
        n_events=N_EVENTS,
    )
    return params, e, ref


@pytest.mark.parametrize("name", list(CASES))
def test_box_same_events_and_state_as_reference(name):
    params, e, ref = _run(name)
    ev = ref["events"]
    assert e.counter(L.C_TRACE) == N_EVENTS
    np.testing.assert_array_equal(e.trace[:, 1:], ev[:, 1:])  # same kinds and partners
    np.testing.assert_allclose(e.trace[:, 0], ev[:, 0], rtol=1e-9, atol=1e-12)
    assert e.time == pytest.approx(ref["time"], rel=1e-9)
    np.testing.assert_allclose(e.velocities(), ref["velocities"], rtol=0, atol=1e-7)
    d = e.positions() - ref["positions"]
    for axis, extent, side in ((0, params.length, "left"), (1, params.height, "bottom")):
        if params.sides[side] == "periodic":
            d[:, axis] -= extent * np.round(d[:, axis] / extent)
    assert np.max(np.abs(d)) < 1e-7
    assert e.acc[L.A_DISSIPATED] == pytest.approx(ref["dissipated"], rel=1e-8, abs=1e-12)
    assert e.acc[L.A_INJECTED] == pytest.approx(ref["injected"], rel=1e-8, abs=1e-12)


def test_box_cases_exercise_walls_and_pairs():
    """Each case has both kinds of event among its first events (else it tests little)."""
    for name in CASES:
        _, e, _ = _run(name)
        kinds = set(e.trace[:, 1].astype(int).tolist())
        expected = {L.KIND_PAIR} if name == "periodic-both" else {L.KIND_PAIR, L.KIND_WALL}
        assert kinds == expected, name
