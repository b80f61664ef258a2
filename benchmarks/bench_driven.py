"""Driven-run benchmark: the paper's typical systems, whole runs including heating and sampling.

- boundary heating, N = 350, phi = 0.05, eta = 0.8 (and 0.6, clustered);
- uniform heating, N = 350 and 10^4, phi = 0.05, eta = 0.8, with a kick to every disk every
  0.1 and every 1 mean collision times (q ~ 12 and ~ 2.5), so that the cost of heating steps can
  be read off against the unheated engine;
- the box under gravity, N = 350, eta = 0.8, x periodic: a thermal floor at T_w = 1, and a
  floor vibrating sinusoidally (Gamma = A omega^2 / g = 10).

    python benchmarks/bench_driven.py            # every row
    python benchmarks/bench_driven.py N=10000    # the rows whose name contains each argument

kicks/s is kicks per second of kernel time (``kernel_time_s``: heating steps, sampling on the
heating clock and the collisions and crossings between steps); issue 12's uniform-heating row
is "uniform N=10000 phi=0.05 eta=0.8 dt=0.1*tau" (kick = 0.1, q ~ 11).
"""

from __future__ import annotations

import math
import sys

import granulargas as gg
from granulargas.api.engine import enskog_collision_rate, warm_up_compiler


def main(only: list[str] | None = None) -> list[dict]:
    warm_up_compiler()
    rows = []
    print(f"{'system':<44} {'q':>7} {'coll/s':>10} {'kicks/s':>10}")
    cases = [
        (
            "boundary N=350 phi=0.05 eta=0.8",
            dict(n=350, phi=0.05, eta=0.8, geometry="circle", heating="boundary"),
        ),
        (
            "boundary N=350 phi=0.05 eta=0.6 (cluster)",
            dict(n=350, phi=0.05, eta=0.6, geometry="circle", heating="boundary"),
        ),
    ]
    for n in (350, 10_000):
        # Enskog collision time at the steady temperature (kick = 0.1 gives T ~ 0.7 at q ~ 12)
        for every, temp in ((0.1, 0.7), (1.0, 0.15)):
            tau = 1.0 / enskog_collision_rate(0.05 / math.pi, 1.0, 0.05, temp)
            cases.append(
                (
                    f"uniform N={n} phi=0.05 eta=0.8 dt={every}*tau",
                    dict(n=n, phi=0.05, eta=0.8, heating="uniform", dt=every * tau, kick=0.1),
                )
            )
    box = dict(n=350, eta=0.8, geometry="box", box=(200.0, 100.0), gravity=(0.0, -0.1))
    cases.append(
        (
            "box N=350 eta=0.8 g=0.1 thermal floor",
            dict(box, walls="x=periodic,bottom=thermal,top=elastic"),
        )
    )
    cases.append(
        (
            "box N=350 eta=0.8 g=0.1 vibrating floor",
            dict(
                box,
                walls="x=periodic,bottom=vibrating,top=elastic",
                amplitude=1.0,
                frequency=1.0,
            ),
        )
    )
    for name, kw in cases:
        if only and not all(word in name for word in only):
            continue
        r = gg.simulate(collisions_per_disk=200, seed=1, **kw).summary()
        kicks_per_s = r["heatings"] / r["kernel_time_s"]
        rows.append(dict(system=name, **r))
        print(
            f"{name:<44} {r['q']:>7.3g} {r['collisions_per_s']:>10.3e} {kicks_per_s:>10.3e}",
            flush=True,
        )
    return rows


if __name__ == "__main__":
    main(sys.argv[1:])
