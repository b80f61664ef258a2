"""Benchmark of the event queue alone (``_core/queue.py``) against N.

Run from the repository root::

    PYTHONPATH=src .venv/bin/python benchmarks/bench_queue.py [--sizes 1e4,1e6] [--events 1e6]

Each simulated event does what the engine's loop does to the queue for a pair collision: it
reads the root, gives that disk a later time and walks its path to the root
(``queue_update_root``), then gives two disks of neighbouring index (the engine numbers disks
along the cell grid, so spatial neighbours are near in index) a new time and updates them
(``queue_update``, with its early stop). The new times are exponential, drawn in the loop from
the project's generator; the figure includes those draws (a few ns). Reported: process CPU ns per
event, the best of ``--repeats`` runs (CPU time: steadier than the wall clock on a shared VM).
"""

from __future__ import annotations

import argparse
import math
import time

import numba as nb
import numpy as np

from granulargas._core import rng as R
from granulargas._core.queue import (
    new_queue,
    queue_build,
    queue_root,
    queue_update,
    queue_update_root,
)


@nb.njit(cache=True)
def churn(qtime, qwho, key, events, st):
    """``events`` steps of root walk plus two neighbour updates (module docstring); ``st`` is
    the state of the project's xoshiro256++ generator."""
    n = key.shape[0]
    s = R.load(st)
    for _ in range(events):
        i, t = queue_root(qtime, qwho)
        u, s = R.uniform_t(s)
        key[i] = t - math.log1p(-u)
        queue_update_root(qtime, qwho, key, i)
        for d in (1, 2):
            j = i + d
            if j < n:
                u, s = R.uniform_t(s)
                key[j] = min(key[j], t - math.log1p(-u))
                queue_update(qtime, qwho, key, j)
    R.store(st, s)
    return 0


def ns_per_event(n: int, events: int, repeats: int) -> float:
    key = np.random.default_rng(0).exponential(1.0, n)
    qtime, qwho = new_queue(n)
    queue_build(qtime, qwho, key)
    st = R.seed_state(np.random.default_rng(1))
    churn(qtime, qwho, key, min(events, 1000), st)  # compile, warm the caches
    best = float("inf")
    for _ in range(repeats):
        t0 = time.process_time()
        churn(qtime, qwho, key, events, st)
        best = min(best, time.process_time() - t0)
    return best / events * 1e9


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", default="1e3,1e4,1e5,1e6")
    ap.add_argument("--events", type=float, default=1e6)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args(argv)
    print(f"{'N':>9} {'ns/event':>9}")
    for n in (int(float(x)) for x in a.sizes.split(",")):
        print(f"{n:9d} {ns_per_event(n, int(a.events), a.repeats):9.1f}", flush=True)


if __name__ == "__main__":
    main()
