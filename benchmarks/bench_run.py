"""What a user's run costs beyond the bare event loop: ``simulate`` against ``Engine.run_until``.

For each system, two runs of one seed that differ only in length (``collisions_per_disk`` A
and B) are timed whole, from ``run(sim)`` to its :class:`Result` (sampling instants, series
points with the cluster measure, kernel calls, the result); the difference of their wall-clock
times over the difference of their collisions is the rate of a run as a user calls it, free of
start-up and compile time. The bare engine (no sampling, no series) runs the same system for
the same two collision counts. N = 10^4, periodic; uniform heating kicks every disk every 0.1
collision times and starts sampling at once (``warmup = 0``), so that both runs are sampling.

    python benchmarks/bench_run.py [--per-disk A B] [--repeat K]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from granulargas._core import layout as L
from granulargas.api.engine import Engine, enskog_collision_rate, warm_up_compiler
from granulargas.api.params import SimulationParams
from granulargas.api.simulate import Simulation, run

_TAU = 1.0 / enskog_collision_rate(0.1 / math.pi, 1.0, 0.1, 0.7)
CASES = {
    "phi=0.1 elastic": dict(n=10_000, phi=0.1),
    "phi=0.4 elastic": dict(n=10_000, phi=0.4),
    "phi=0.1 eta=0.8": dict(n=10_000, phi=0.1, eta=0.8),
    "phi=0.4 eta=0.8": dict(n=10_000, phi=0.4, eta=0.8),
    "phi=0.1 eta=0.8 uniform": dict(
        n=10_000, phi=0.1, eta=0.8, heating="uniform", dt=0.1 * _TAU, kick=0.1, warmup=0.0
    ),
}


def _user(kw: dict, per_disk: float) -> tuple[float, int]:
    sim = Simulation(SimulationParams(collisions_per_disk=per_disk, **kw), 1)
    start = time.perf_counter()
    result = run(sim)
    return time.perf_counter() - start, int(result.scalars["collisions"])


def _bare(kw: dict, collisions: int) -> tuple[float, int]:
    p = SimulationParams(**kw)
    e = Engine.create(p, np.random.Generator(np.random.PCG64(np.random.SeedSequence(1))))
    start = time.perf_counter()
    e.run_until(collision_target=collisions)
    return time.perf_counter() - start, e.counter(L.C_COLLISIONS)


def bench_one(kw: dict, a: float, b: float, repeat: int) -> dict:
    """Best (fastest) of ``repeat`` differences, for the run and for the bare engine."""
    run_rate = bare_rate = 0.0
    for _ in range(repeat):
        wa, ca = _user(kw, a)
        wb, cb = _user(kw, b)
        run_rate = max(run_rate, (cb - ca) / (wb - wa))
        va, _ = _bare(kw, ca)
        vb, _ = _bare(kw, cb)
        bare_rate = max(bare_rate, (cb - ca) / (vb - va))
    return dict(
        run_collisions_per_s=run_rate,
        bare_collisions_per_s=bare_rate,
        overhead=1.0 - run_rate / bare_rate,
    )


def main(argv=None) -> list[dict]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--per-disk", type=float, nargs=2, default=(10.0, 40.0), metavar=("A", "B"))
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args(argv)
    warm_up_compiler()
    print(f"{'system (N = 10^4)':<26} {'run coll/s':>11} {'bare coll/s':>12} {'lost':>6}")
    rows = []
    for name, kw in CASES.items():
        r = bench_one(kw, *args.per_disk, args.repeat)
        rows.append(dict(system=name, **r))
        print(
            f"{name:<26} {r['run_collisions_per_s']:>11.3e} {r['bare_collisions_per_s']:>12.3e} "
            f"{100 * r['overhead']:>5.1f}%",
            flush=True,
        )
    return rows


if __name__ == "__main__":
    main()
