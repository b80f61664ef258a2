"""A plate vibrating at high frequency under an inelastic gas, 10^7 events: robustness and speed.

N = 1000 disks (eta = 0.5, TC model at its default t_c) in a 200 x 150 box, periodic along x,
elastic ceiling, gravity g = 1 along -y, the floor vibrating as A sin(omega t) with A = 0.02,
omega = 200 (Gamma = A omega^2 / g = 800, plate speed A omega = 4). The run is checked every
10^6 events: no overlap (smallest gap > -1e-9), no disk below the plate or above the ceiling,
no stall (the engine raises StallError), and at the end the energy balance
injected = dissipated + change of kinetic + potential energy to round-off. Prints one table row
(events/s, ns per event, plate hits, TC events) and the checks.

    python benchmarks/vibrated_long_run.py [events]       # default 10^7
"""

from __future__ import annotations

import sys
import time

import numpy as np

from granulargas._core import layout as L
from granulargas._core.vibration import WAVE_SINE, wall_motion
from granulargas.api.engine import Engine, warm_up_compiler
from granulargas.api.params import SimulationParams


def main(events: int = 10_000_000) -> dict:
    warm_up_compiler()
    p = SimulationParams(
        n=1000,
        geometry="box",
        box=(200.0, 150.0),
        walls="x=periodic,bottom=vibrating,top=elastic",
        gravity=(0.0, -1.0),
        amplitude=0.02,
        frequency=200.0,
        eta=0.5,
    )
    e = Engine.create(p, np.random.default_rng(7))
    e0 = e.kinetic_energy(False) + e.potential_energy()
    worst_gap, worst_floor, worst_top = np.inf, np.inf, np.inf
    block = 1_000_000
    start = time.perf_counter()
    done = 0
    while done < events:
        e.advance(event_budget=min(block, events - done))
        done = e.counter(L.C_EVENTS)
        pos = e.positions()
        zw, _ = wall_motion(e.time, p.amplitude, p.frequency, p.wall_phase, WAVE_SINE, 0.5)
        worst_gap = min(worst_gap, e.min_gap())
        worst_floor = min(worst_floor, float(pos[:, 1].min() - (p.amplitude + zw + p.radius)))
        worst_top = min(worst_top, float(p.height - p.radius - pos[:, 1].max()))
    wall = time.perf_counter() - start
    e1 = e.kinetic_energy(False) + e.potential_energy()
    inj, diss = e.acc[L.A_INJECTED], e.acc[L.A_DISSIPATED]
    balance = abs((e1 - e0) - (inj - diss)) / (abs(inj) + abs(diss) + abs(e0))
    row = dict(
        events=done,
        seconds=wall,
        events_per_s=done / wall,
        ns_per_event=1e9 * wall / done,
        plate_hits=e.counter(L.C_SIDE_HITS + L.SIDE_BOTTOM),
        collisions=e.counter(L.C_COLLISIONS),
        tc_events=e.counter(L.C_TC),
        sim_time=e.time,
        min_gap=worst_gap,
        min_gap_to_plate=worst_floor,
        min_gap_to_ceiling=worst_top,
        energy_balance_rel=balance,
    )
    print(f"{'system':<52} {'events/s':>10} {'ns/event':>9} {'plate hits':>11} {'TC':>9}")
    print(
        f"{'vibrated floor N=1000 eta=0.5 Gamma=800 (TC)':<52} {row['events_per_s']:>10.3e} "
        f"{row['ns_per_event']:>9.0f} {row['plate_hits']:>11d} {row['tc_events']:>9d}"
    )
    print(
        f"events = {done}, simulated time = {e.time:.4g}, collisions = {row['collisions']}\n"
        f"smallest gap = {worst_gap:.3e}, to the plate = {worst_floor:.3e}, "
        f"to the ceiling = {worst_top:.3e}\n"
        f"energy balance |dE - (injected - dissipated)| / scale = {balance:.2e}"
    )
    ok = worst_gap > -1e-9 and worst_floor > -1e-9 and worst_top > -1e-9 and balance < 1e-9
    print("checks:", "pass" if ok else "FAIL")
    if not ok:
        raise SystemExit(1)
    return row


if __name__ == "__main__":
    main(int(float(sys.argv[1])) if len(sys.argv) > 1 else 10_000_000)
