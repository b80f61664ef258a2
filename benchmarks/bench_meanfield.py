"""Benchmark of the mean-field kernel: collisions per second against N, q and the kernel.

Run from the repository root::

    PYTHONPATH=src .venv/bin/python benchmarks/bench_meanfield.py            # full table
    PYTHONPATH=src .venv/bin/python benchmarks/bench_meanfield.py --quick    # N = 1e4 only

Each row times the compiled kernel alone (``run_events``) on a state at the predicted steady
temperature, with eta = 0.8, sampling every N/2 collisions as in a real run ("frames") or not at
all; the best of ``--repeats`` runs is reported, because the machine may be shared
(``--cpu-time``: the process's CPU time instead of the wall clock, steadier when other
processes compete for the cores; say which in a report). The first
lines report the compile time of the kernels in a fresh process with an empty Numba cache, and
with the cache filled (``meta["compile_time_s"]`` of a tiny run, plus the whole process).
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

from granulargas._core import meanfield as k
from granulargas._core import rng as r
from granulargas._core import sampling as s
from granulargas.api.meanfield import KERNELS, MeanFieldParams

_PROBE = (
    "import time; t = time.perf_counter(); "
    "from granulargas.api.meanfield import meanfield; "
    "r = meanfield(n=10, collisions=10, warmup_collisions=0, seed=0); "
    "print(r.meta['compile_time_s'], time.perf_counter() - t)"
)


def compile_times() -> tuple[tuple[float, float], tuple[float, float]]:
    """(kernel first call, whole process) with an empty cache, then with the cache filled."""
    out = []
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        for _ in range(2):
            res = subprocess.run(
                [sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True, check=True
            )
            first, total = map(float, res.stdout.split())
            out.append((first, total))
    return out[0], out[1]


def time_kernel(
    kernel: str,
    n: int,
    q: float,
    frames: bool,
    collisions: int,
    repeats: int,
    clock=time.perf_counter,
):
    """Best (ns per collision, ns per event, candidates per collision) over ``repeats`` runs."""
    p = MeanFieldParams(n=n, eta=0.8, q=q, kernel=kernel)
    t_pred = p.temperature_theory
    every = max(1, n // 2)
    best = None
    for rep in range(repeats):
        rng = np.random.Generator(np.random.PCG64(rep))
        vel = rng.standard_normal((n, 2)) * np.sqrt(t_pred)
        vel -= vel.mean(axis=0)
        rs = r.seed_state(rng)
        istate, fstate = k.new_state()
        hist = np.zeros(p.nbins, dtype=np.int64)
        vmax = p.vmax_sigma * np.sqrt(t_pred)
        moments = s.new_moments()
        series = np.zeros((collisions // every + 1, k.N_SERIES))
        k.init_state(vel, istate, fstate, 0 if frames else -1, p.bound_every)
        args = (p.p_heat, p.kick, p.eta, KERNELS[kernel], p.bound_every, every, istate, fstate,
                hist, -vmax, p.nbins / (2 * vmax), moments, series)  # fmt: skip
        k.run_events(vel, rs, 0, *args)  # compiled already; keeps the timing honest
        t0 = clock()
        k.run_events(vel, rs, collisions, *args)
        dt = clock() - t0
        events = istate[k.IST_COLLISIONS] + istate[k.IST_HEATINGS]
        row = (dt / collisions * 1e9, dt / events * 1e9, istate[k.IST_CANDIDATES] / collisions)
        best = row if best is None or row[0] < best[0] else best
    return best


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", default="1e3,1e4,1e5,1e6", help="comma-separated N values")
    ap.add_argument("--q", default="0.1,1", help="comma-separated per-particle q values")
    ap.add_argument("--kernels", default="maxwell,hard-disk")
    ap.add_argument("--collisions", type=float, default=4e6, help="per timing (Maxwell)")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--quick", action="store_true", help="N = 1e4 only, fewer collisions")
    ap.add_argument("--no-compile", action="store_true", help="skip the compile-time probe")
    ap.add_argument("--cpu-time", action="store_true", help="time by process CPU time")
    a = ap.parse_args(argv)
    ns = [10_000] if a.quick else [int(float(x)) for x in a.n.split(",")]
    qs = [float(x) for x in a.q.split(",")]
    coll = int(a.collisions / (4 if a.quick else 1))

    print(f"# {platform.processor() or platform.machine()}, {os.cpu_count()} logical CPUs, "
          f"Python {platform.python_version()}, NumPy {np.__version__}")  # fmt: skip
    if not a.no_compile:
        (c_first, c_total), (w_first, w_total) = compile_times()
        print(f"# compile, empty cache : kernels {c_first:6.2f} s, process {c_total:6.2f} s")
        print(f"# compile, cache filled: kernels {w_first:6.2f} s, process {w_total:6.2f} s")
    # compile (or load) in this process before any timing
    time_kernel("maxwell", 10, 1.0, True, 10, 1)
    head = (f"{'kernel':<10} {'N':>8} {'q':>5} {'frames':>6} {'Mcoll/s':>8} {'ns/coll':>8} "
            f"{'Mevent/s':>9} {'ns/event':>8} {'cand/coll':>9}")  # fmt: skip
    print(head)
    print("-" * len(head))
    for kernel in a.kernels.split(","):
        for n in ns:
            for q in qs:
                for frames in (True, False):
                    c = coll if kernel == "maxwell" else coll // 4
                    clock = time.process_time if a.cpu_time else time.perf_counter
                    ns_c, ns_e, cand = time_kernel(kernel, n, q, frames, c, a.repeats, clock)
                    print(f"{kernel:<10} {n:>8.0e} {q:>5g} {'yes' if frames else 'no':>6} "
                          f"{1e3 / ns_c:>8.1f} {ns_c:>8.1f} {1e3 / ns_e:>9.1f} {ns_e:>8.1f} "
                          f"{cand:>9.2f}", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
