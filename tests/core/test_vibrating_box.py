"""The engine with vibrating sides of the box: impact by impact against the high-precision
reference, and long driven runs (high frequency, inelastic gas) without overlap, escape or
stall, with the energy balance to round-off."""

import mpmath as mp
import numpy as np
import pytest

from granulargas._core import layout as L
from granulargas._core import vibration as V
from granulargas.api.engine import Engine
from granulargas.api.params import SimulationParams
from granulargas.errors import ParameterError
from tests.reference.vibration_reference import Ball, Plate


def _wall_hits(e, disk):
    tr = e.trace[: e.counter(L.C_TRACE)]
    return tr[(tr[:, 1] == L.KIND_WALL) & (tr[:, 2] == disk), 0]


def _ball_engine(amp, omega, phase, y0, vy0, waveform="sine", rise=0.5, g=1.0):
    """Two disks far apart on a vibrating floor (n >= 2 is required): they never meet."""
    p = SimulationParams(
        n=2,
        geometry="box",
        box=(40.0, 200.0),
        gravity=(0.0, -g),
        walls="x=periodic,bottom=vibrating",
        amplitude=amp,
        frequency=omega,
        wall_phase=phase,
        waveform=waveform,
        rise=rise,
        eta=0.9,
    )
    pos = np.array([[10.0, y0], [30.0, y0]])
    vel = np.array([[0.0, vy0], [0.0, vy0]])
    return Engine.create(p, np.random.default_rng(0), positions=pos, velocities=vel)


@pytest.mark.parametrize(("waveform", "rise"), [("sine", 0.5), ("triangle", 0.3)])
def test_engine_bouncing_ball_matches_the_reference_trajectory(waveform, rise):
    """Gamma = 0.2, elastic plate: the regular (non-chaotic) regime, where errors grow only
    linearly, so the whole trajectory is compared: the engine's impact times against the
    40-digit reference (the plate's mean plane sits at y = A inside the box)."""
    amp, omega, phase = 0.008, 5.0, 0.3
    e = _ball_engine(amp, omega, phase, 3.0, 0.0, waveform, rise)
    e.enable_trace(200)
    e.run_until()
    hits = _wall_hits(e, 0)
    assert len(hits) >= 90
    ball = Ball(Plate(amp, omega, phase, waveform, rise, zb=amp), -1.0, 1.0, 1.0)
    ref = [float(h[0]) for h in ball.run(0.0, 3.0, 0.0, len(hits), 1e6)]
    # each impact time to 1e-12 relative: round-off ~1e-15 per impact, growing linearly
    np.testing.assert_allclose(hits, ref, rtol=1e-11)
    np.testing.assert_allclose(_wall_hits(e, 1), hits, rtol=0, atol=0)


def test_engine_high_frequency_impacts_match_the_reference_one_by_one():
    """Gamma = 1e4 (chaotic): each impact predicted by a fresh engine started from the
    reference's state just after the previous impact, with the plate's phase carried on."""
    amp, omega, phase = 1e-4, 1e4, 0.3
    ball = Ball(Plate(amp, omega, phase, zb=amp), -1.0, 1.0, 0.9)  # reference plate e = 0.9
    t, z, u = 0.0, 2.0, 0.0
    for _ in range(12):
        tr, zr, ub, uw = ball.next_impact(t, z, u, 1e6)
        # the engine's plate is elastic: compare its first hit, then continue the reference
        # the phase reduced mod 2 pi in 40 digits, so no float error enters with omega t
        psi = float(mp.fmod(mp.mpf(phase) + omega * t, 2 * mp.pi))
        e = _ball_engine(amp, omega, psi, float(z), float(u))
        e.enable_trace(4)
        e.run_until(t_stop=float(tr - t) * 1.5 + 1e-3)
        first = _wall_hits(e, 0)[0]
        flight = float(tr - t)
        assert abs(first - flight) <= 1e-9 * flight + 1e-12
        t, z, u = tr, zr, ball.collide(ub, uw)


def _check_state(e, p):
    """No overlap, no disk beyond a wall or inside a plate at the engine's time."""
    assert e.min_gap() > -1e-9
    pos = e.positions()
    zw, _ = V.wall_motion(
        e.time,
        p.amplitude,
        p.frequency,
        p.wall_phase,
        ("sine", "triangle").index(p.waveform),
        p.rise,
    )
    floor = p.amplitude + zw + 1.0  # the plate's mean plane is at y = A
    assert pos[:, 1].min() >= floor - 1e-9
    assert pos[:, 1].max() <= p.height - 1.0 + 1e-9


VIB_CASES = {
    # Gamma = A omega^2 / g = 360: high frequency, TC model against collapse at eta = 0.5
    "sine-high-frequency": dict(amplitude=0.05, frequency=60.0, eta=0.5),
    "triangle": dict(amplitude=0.2, frequency=10.0, eta=0.7, waveform="triangle", rise=0.7),
}


@pytest.mark.parametrize("name", list(VIB_CASES))
def test_vibrated_gas_no_overlap_no_escape_no_stall_energy_balance(name):
    p = SimulationParams(
        n=300,
        geometry="box",
        box=(80.0, 60.0),
        walls="x=periodic,bottom=vibrating,top=elastic",
        gravity=(0.0, -0.5),
        **VIB_CASES[name],
    )
    e = Engine.create(p, np.random.default_rng(5))
    e0 = e.kinetic_energy(False) + e.potential_energy()
    for _ in range(10):
        e.advance(event_budget=12_000)
        _check_state(e, p)
    assert e.counter(L.C_EVENTS) >= 100_000
    assert e.counter(L.C_SIDE_HITS + L.SIDE_BOTTOM) > 300
    assert e.counter(L.C_COLLISIONS) > 10_000
    # injected (by the plate) = dissipated + change of kinetic + potential energy, to round-off
    e1 = e.kinetic_energy(False) + e.potential_energy()
    inj, diss = e.acc[L.A_INJECTED], e.acc[L.A_DISSIPATED]
    assert inj > 0 and diss > 0
    scale = abs(inj) + abs(diss) + abs(e0)
    assert abs((e1 - e0) - (inj - diss)) < 1e-10 * scale
    assert e.acc[L.A_SIDE_INJ + L.SIDE_BOTTOM] == pytest.approx(inj, rel=1e-12)


def test_vibration_parameters_are_checked():
    base = dict(geometry="box", box=(40.0, 40.0), walls="bottom=vibrating", gravity=(0, -1))
    with pytest.raises(ParameterError, match="amplitude > 0 and frequency > 0"):
        SimulationParams(**base)
    with pytest.raises(ParameterError, match="too large for the box along y"):
        SimulationParams(**base, amplitude=20.0, frequency=1.0)
    with pytest.raises(ParameterError, match="amplitude"):
        SimulationParams(geometry="box", box=(40.0, 40.0), amplitude=0.1)
    with pytest.raises(ParameterError, match="rise"):
        SimulationParams(**base, amplitude=0.1, frequency=1.0, rise=0.3)
    with pytest.raises(ParameterError, match="rise"):
        SimulationParams(**base, amplitude=0.1, frequency=1.0, waveform="triangle", rise=1.0)
    # the placement keeps every disk clear of the plate's sweep
    p = SimulationParams(n=150, **base, amplitude=1.5, frequency=2.0, eta=0.9)
    e = Engine.create(p, np.random.default_rng(2))
    assert e.positions()[:, 1].min() >= 2 * 1.5 + 1.0 - 1e-12
