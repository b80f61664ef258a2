"""The fast engine against the brute-force NumPy reference, event by event.

Hard-disk dynamics is chaotic: round-off differences grow by a factor of order (mean free
path / diameter) per collision, so the exact comparison is limited to a few hundred events on
small systems; longer runs are compared statistically elsewhere. Measured here (N = 30,
phi = 0.25): event-time differences start at 1e-15 and grow about tenfold every 25 events, so
after 150 events they are near 1e-10, which sets the tolerances below.
"""

import numpy as np
import pytest

from granulargas._core import layout as L
from granulargas.api.engine import Engine
from granulargas.api.params import SimulationParams
from tests.reference.edmd_reference import random_state, run_reference

N_EVENTS = 150


def _engine_trace(params, pos, vel, tc, n_events):
    e = Engine.create(params, np.random.default_rng(0), positions=pos, velocities=vel)
    e.fpar[L.F_TC] = tc
    e.ipar[L.I_TRACE] = 1
    e.trace = np.zeros((n_events, 4))
    e.run_until()  # returns when the trace buffer is full
    return e


@pytest.mark.parametrize("geometry", ["periodic", "circle"])
@pytest.mark.parametrize("eta,tc", [(1.0, 0.0), (0.7, 0.0), (0.5, 0.05)])
def test_same_events_and_state_as_reference(geometry, eta, tc):
    n = 30
    phi = 0.25 if geometry == "periodic" else 0.2
    params = SimulationParams(n=n, phi=phi, eta=eta, geometry=geometry)
    pos, vel = random_state(n, params.radius, geometry, params.box, seed=7)
    ref = run_reference(pos, vel, params.radius, geometry, params.box, eta=eta, tc=tc,
                        n_events=N_EVENTS)
    e = _engine_trace(params, pos, vel, tc, N_EVENTS)
    ev = ref["events"]
    assert len(ev) == N_EVENTS
    np.testing.assert_array_equal(e.trace[:, 1:], ev[:, 1:])  # same kinds and partners
    np.testing.assert_allclose(e.trace[:, 0], ev[:, 0], rtol=1e-8, atol=1e-12)
    # final state at the last event's time
    np.testing.assert_allclose(e.vel, ref["velocities"], rtol=0, atol=1e-6)
    assert e.counter(L.C_TC) == ref["tc_events"]
    pos_now = e.positions()
    d = pos_now - ref["positions"]
    if geometry == "periodic":
        d -= params.box * np.round(d / params.box)
    assert np.max(np.abs(d)) < 1e-6
    assert e.acc[L.A_DISSIPATED] == pytest.approx(ref["energy_lost"], rel=1e-8, abs=1e-12)


def test_tc_model_fires_and_matches_reference():
    n = 30
    params = SimulationParams(n=n, phi=0.3, eta=0.3)
    pos, vel = random_state(n, params.radius, "periodic", params.box, seed=3)
    tc = 2.0  # long enough that re-collisions fall inside it
    ref = run_reference(pos, vel, params.radius, "periodic", params.box, eta=0.3, tc=tc,
                        n_events=150)
    e = _engine_trace(params, pos, vel, tc, 150)
    assert ref["tc_events"] > 0
    assert e.counter(L.C_TC) == ref["tc_events"]
    np.testing.assert_array_equal(e.trace[:, 2:], ref["events"][:, 2:])
