"""The cost of the particle models: mixtures (size ratio 1:2 and 1:4) and rough disks.

Elastic periodic systems at the same area fraction and N, equilibrated for 40 collisions per
disk, then the event loop alone is timed (best of five pieces, as in ``bench_engine.py``).
A mixture's cells are one *largest* diameter wide, so at size ratio 1:k a cell holds about
k^2 times as many small disks as a one-species cell would: this table measures what that
choice costs per collision. Rough disks change only the collision rule.

    python benchmarks/bench_particles.py [--per-disk K] [--n N]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from granulargas._core import layout as L
from granulargas.api.engine import Engine, warm_up_compiler
from granulargas.api.params import SimulationParams

sys.path.insert(0, str(Path(__file__).parent))
from bench_engine import best_segment

#: (label, extra parameters); masses grow with the area of the disk
MODELS = (
    ("smooth, one species", {}),
    ("mixture 1:2", {"species": ((0.5, 1.0, 1.0), (0.5, 2.0, 4.0))}),
    ("mixture 1:4", {"species": ((0.5, 1.0, 1.0), (0.5, 4.0, 16.0))}),
    ("mixture 1:4, 90 % small", {"species": ((0.9, 1.0, 1.0), (0.1, 4.0, 16.0))}),
    ("rough beta = 1", {"beta": 1.0}),
    ("rough mixture 1:2, beta = 1", {"beta": 1.0, "species": ((0.5, 1.0, 1.0), (0.5, 2.0, 4.0))}),
)


def bench_one(n: int, phi: float, per_disk: float, kw: dict, seed: int = 1, segments: int = 5):
    p = SimulationParams(n=n, phi=phi, eta=1.0, **kw)
    e = Engine.create(p, np.random.default_rng(seed))
    e.run_until(collision_target=int(40 * n / 2))
    piece = max(1, int(per_disk * n / 2 / segments))
    secs, coll, events = best_segment(e, piece, segments)
    return {
        "ns_per_collision": 1e9 * secs / coll,
        "events_per_collision": events / coll,
        "cells": int(e.ipar[L.I_M]) ** 2,
    }


def main(argv=None) -> list[dict]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--per-disk", type=float, default=20.0, help="timed collisions per disk")
    ap.add_argument("--n", type=int, default=10_000, help="number of disks (default 10^4)")
    args = ap.parse_args(argv)
    warm_up_compiler()
    rows = []
    print(f"{'model':<30} {'phi':>5} {'ns/coll':>8} {'ev/coll':>7} {'cells':>7}")
    for phi in (0.1, 0.4):
        for label, kw in MODELS:
            t = time.perf_counter()
            r = bench_one(args.n, phi, args.per_disk, kw)
            rows.append({"model": label, "phi": phi, **r})
            print(
                f"{label:<30} {phi:>5} {r['ns_per_collision']:>8.0f} "
                f"{r['events_per_collision']:>7.2f} {r['cells']:>7}   "
                f"({time.perf_counter() - t:.0f} s)",
                flush=True,
            )
    return rows


if __name__ == "__main__":
    main()
