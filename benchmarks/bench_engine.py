"""Event-driven engine benchmark: collisions/s and ns per collision against N, phi and eta.

Periodic box, no heating. Each system is equilibrated for 40 collisions per disk from its
initial state; then only the event loop is timed (compile time excluded, reported apart).

    python benchmarks/bench_engine.py [--quick] [--per-disk K]
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import tempfile
import time

import numpy as np

from granulargas._core import layout as L
from granulargas.api.engine import Engine, warm_up_compiler
from granulargas.api.params import SimulationParams


def compile_times() -> tuple[float, float]:
    """(cold, warm) seconds to compile the kernels: empty cache dir vs the normal cache."""
    code = "from granulargas.api.engine import warm_up_compiler as w; print(w())"
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, NUMBA_CACHE_DIR=tmp)
        cold = float(subprocess.check_output([sys.executable, "-c", code], env=env))
    warm = float(subprocess.check_output([sys.executable, "-c", code]))
    return cold, warm


def best_segment(e: Engine, piece: int, segments: int) -> tuple[float, int, int]:
    """(kernel seconds, collisions, events) of the fastest of ``segments`` runs of ``piece``
    collisions each: other load only ever makes a piece slower."""
    best = None
    for _ in range(segments):
        c0, ev0, k0 = e.counter(L.C_COLLISIONS), e.counter(L.C_EVENTS), e.kernel_seconds
        e.run_until(collision_target=c0 + piece)
        secs = e.kernel_seconds - k0
        coll = e.counter(L.C_COLLISIONS) - c0
        events = e.counter(L.C_EVENTS) - ev0
        if best is None or secs < best[0]:
            best = (secs, coll, events)
    assert best is not None  # segments >= 1
    return best


def bench_one(
    n: int, phi: float, eta: float, per_disk: float, seed: int = 1, segments: int = 5
) -> dict:
    """Equilibrate, then time ``segments`` equal pieces; report the best piece.

    The best of several pieces is the most repeatable figure on a shared machine: other load
    only ever makes a piece slower.
    """
    p = SimulationParams(n=n, phi=phi, eta=eta)
    e = Engine.create(p, np.random.default_rng(seed))
    e.run_until(collision_target=int(40 * n / 2))
    piece = max(1, int(per_disk * n / 2 / segments))
    secs, coll, events = best_segment(e, piece, segments)
    return dict(
        n=n,
        phi=phi,
        eta=eta,
        collisions=coll,
        seconds=secs,
        collisions_per_s=coll / secs,
        events_per_s=events / secs,
        ns_per_collision=1e9 * secs / coll,
        events_per_collision=events / coll,
    )


def main(argv=None) -> list[dict]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="N up to 10^4 only")
    ap.add_argument(
        "--per-disk", type=float, default=20.0, help="timed collisions per disk (default 20)"
    )
    args = ap.parse_args(argv)
    cold, warm = compile_times()
    warm_up_compiler()
    print(
        f"# machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"python {platform.python_version()}, numpy {np.__version__}"
    )
    print(f"# compile time: {cold:.1f} s first call (empty cache), {warm:.2f} s cached")
    sizes = (1_000, 10_000) if args.quick else (1_000, 10_000, 100_000)
    rows = []
    print(
        f"{'N':>7} {'phi':>5} {'eta':>4} {'coll/s':>10} {'events/s':>10} "
        f"{'ns/coll':>8} {'ev/coll':>7}"
    )
    for n in sizes:
        for phi in (0.1, 0.4):
            for eta in (1.0, 0.8):
                t = time.perf_counter()
                r = bench_one(n, phi, eta, args.per_disk)
                rows.append(r)
                print(
                    f"{n:>7} {phi:>5} {eta:>4} {r['collisions_per_s']:>10.3e} "
                    f"{r['events_per_s']:>10.3e} {r['ns_per_collision']:>8.0f} "
                    f"{r['events_per_collision']:>7.2f}   ({time.perf_counter() - t:.0f} s)",
                    flush=True,
                )
    return rows


if __name__ == "__main__":
    main()
