"""Checks of the vibrating wall for ``granulargas validate``: the bouncing ball's exact orbits
and the energy balance of a vibrated gas.

One ball on a plate z_w = A sin(omega t) under gravity g, with restitution e, has an exact
period-1 orbit: it leaves the plate at the phase theta* with the speed g T / 2 and lands one
plate period T = 2 pi / omega later at the same phase. From u' = u_w - e (u - u_w) with
u = -g T / 2, u' = g T / 2 and u_w = A omega cos(theta*):

    cos(theta*) = pi (1 - e) / ((1 + e) Gamma),    Gamma = A omega^2 / g,

which exists for Gamma >= pi (1 - e) / (1 + e) and attracts, on the branch sin(theta*) > 0,
up to a period-doubling Gamma (Luck & Mehta 1993; below Gamma = 2 at e = 0.5, where the
solver finds it unstable). The check starts the
ball off the orbit, follows it impact by impact with the engine's solver
(:mod:`granulargas._core.vibration`) and compares the phase and speed it settles on with the
formula. No statistics enter: the tolerance is the float64 round-off of the orbit
(the phase is found to ~1e-12 rad; 1e-9 leaves room for the contraction's last digits).
"""

from __future__ import annotations

import math

import numpy as np

from granulargas._core import layout as L
from granulargas._core import vibration as V
from granulargas.api.engine import Engine
from granulargas.api.params import SimulationParams
from granulargas.validation.checks import Outcome, Row, Settings

__all__ = ["CHECKS", "check_bouncing_ball_period1", "check_vibrated_energy_balance"]

LUCK_MEHTA = (
    "exact period-1 orbit cos(theta*) = pi(1-e)/((1+e)Gamma); "
    "J. M. Luck and A. Mehta, Phys. Rev. E 48, 3988 (1993)"
)


def _settle(gamma: float, e: float, impacts: int) -> tuple[float, float]:
    """Phase (rad, in (-pi, pi]) and take-off speed / (g T / 2) after ``impacts`` impacts."""
    g = 1.0
    omega = 2.0 * math.pi
    amp = gamma * g / omega**2
    period = 2.0 * math.pi / omega
    theta = math.acos(math.pi * (1 - e) / ((1 + e) * gamma))
    # off the orbit: 10 % faster, 0.05 rad late
    t = (theta + 0.05) / omega
    z, _ = V.wall_motion(t, amp, omega, 0.0, V.WAVE_SINE, 0.5)
    u = 1.1 * g * period / 2
    for _ in range(impacts):
        tc = V.contact_time(t, z, u, -g, 1, 0.0, 0.0, amp, omega, 0.0, V.WAVE_SINE, 0.5, math.inf)
        s = tc - t
        z = z + u * s - 0.5 * g * s * s
        _, uw = V.wall_motion(tc, amp, omega, 0.0, V.WAVE_SINE, 0.5)
        u, _, _ = V.wall_collision(u - g * s, uw, 1, e, 0.0)
        t = tc
    return math.remainder(omega * t, 2.0 * math.pi), u / (g * period / 2)


def check_bouncing_ball_period1(settings: Settings) -> Outcome:
    """The bouncing ball settles on its exact period-1 orbit (phase and take-off speed)."""
    impacts = max(200, int(400 * min(settings.scale, 1.0)))
    rows = []
    for gamma, e in ((1.1, 0.5), (1.5, 0.5), (0.8, 0.8)):
        phase, speed = _settle(gamma, e, impacts)
        ref = math.acos(math.pi * (1 - e) / ((1 + e) * gamma))
        label = f"Gamma={gamma:g}, e={e:g}"
        rows.append(
            Row(
                "bouncing_ball_period1",
                f"impact phase theta* (rad), {label}",
                ref,
                LUCK_MEHTA,
                phase,
                0.0,
                1e-9,
                f"after {impacts} impacts from off the orbit",
            )
        )
        rows.append(
            Row(
                "bouncing_ball_period1",
                f"take-off speed / (g T/2), {label}",
                1.0,
                LUCK_MEHTA,
                speed,
                0.0,
                1e-9,
                f"after {impacts} impacts from off the orbit",
            )
        )
    return Outcome(rows)


def check_vibrated_energy_balance(settings: Settings) -> Outcome:
    """A gas shaken by a vibrating floor: injected = dissipated + change of energy, to round-off.

    Energy conservation is exact in the arithmetic of the engine's bookkeeping (each plate hit
    books the kinetic energy it changes, each pair collision its loss); the float sums differ
    from the change of kinetic plus potential energy only by round-off, ~1e-15 of the energy
    throughput per event, so 1e-10 of the throughput bounds it for 10^5 to 10^6 events.
    """
    rows = []
    events = max(20_000, int(200_000 * settings.scale))
    for waveform, amp, omega in (("sine", 0.05, 60.0), ("triangle", 0.2, 10.0)):
        p = SimulationParams(
            n=300,
            geometry="box",
            box=(80.0, 60.0),
            walls="x=periodic,bottom=vibrating,top=elastic",
            gravity=(0.0, -0.5),
            amplitude=amp,
            frequency=omega,
            waveform=waveform,
            eta=0.6,
        )
        e = Engine.create(p, np.random.default_rng(settings.seed))
        e0 = e.kinetic_energy(False) + e.potential_energy()
        e.advance(event_budget=events)
        e1 = e.kinetic_energy(False) + e.potential_energy()
        inj, diss = float(e.acc[L.A_INJECTED]), float(e.acc[L.A_DISSIPATED])
        scale = abs(inj) + abs(diss) + abs(e0)
        rows.append(
            Row(
                "vibrated_energy_balance",
                f"(dE - (injected - dissipated)) / throughput, {waveform} floor",
                0.0,
                "energy conservation (exact bookkeeping)",
                ((e1 - e0) - (inj - diss)) / scale,
                0.0,
                1e-10,
                f"{e.counter(L.C_EVENTS)} events, "
                f"{e.counter(L.C_SIDE_HITS + L.SIDE_BOTTOM)} plate hits",
            )
        )
    return Outcome(rows)


CHECKS = {
    "bouncing_ball_period1": check_bouncing_ball_period1,
    "vibrated_energy_balance": check_vibrated_energy_balance,
}
