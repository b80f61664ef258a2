"""Fixed workloads for counting the kernels' instructions with callgrind (repeatable under load).

Timings on a shared machine scatter by +-20 %; instruction counts do not. Each case runs a
fixed-seed system for a fixed number of events, so two trees can be compared exactly::

    export NUMBA_CACHE_DIR=/tmp/cg-cache NUMBA_CPU_NAME=haswell PYTHONHASHSEED=0
    f=+64bit,+avx,+avx2,+bmi,+bmi2,+cmov,+cx16,+f16c,+fma,+fxsr,+lzcnt,+mmx,+movbe,+pclmul
    export NUMBA_CPU_FEATURES=$f,+popcnt,+sse,+sse2,+sse3,+sse4.1,+sse4.2,+ssse3,+xsave
    python benchmarks/count_instructions.py            # fills that cache, natively (fast)
    valgrind --tool=callgrind --callgrind-out-file=/tmp/cg.CASE \\
        --toggle-collect='*call_cfunc*' python benchmarks/count_instructions.py CASE

A fixed CPU target (one valgrind can execute: no AVX-512) in its own cache directory keeps
Numba from recompiling everything under valgrind, where the host's CPU looks different.

``--toggle-collect='*call_cfunc*'`` counts only what runs inside Numba's dispatcher call of a
compiled function, i.e. the kernels themselves: the interpreter, the imports and the loading of
cached kernels stay out (``warm_up_compiler`` is called first so that no compilation happens
inside a counted call). ``callgrind_annotate`` or the ``summary:`` line of the output file gives
the total. Without valgrind the script prints the wall time of the same work.
"""

from __future__ import annotations

import sys
import time

import numpy as np


def _engine(n, phi, eta, collisions, **kw):
    from granulargas.api.engine import Engine
    from granulargas.api.params import SimulationParams

    sample_dt = kw.pop("sample_dt", 0.05)
    p = SimulationParams(n=n, phi=phi, eta=eta, **kw)
    e = Engine.create(p, np.random.default_rng(1))
    if kw.get("heating", "none") != "none":
        e.start_sampling(5.0, 100, sample_dt)
    e.run_until(collision_target=collisions)
    return e.cnt.copy()


def _meanfield(kernel, n, collisions, q=2.0):
    from granulargas._core import meanfield as k
    from granulargas._core import rng as r
    from granulargas._core import sampling as s
    from granulargas.api.meanfield import KERNELS, MeanFieldParams

    p = MeanFieldParams(n=n, eta=0.8, q=q, kernel=kernel)
    rng = np.random.Generator(np.random.PCG64(1))
    vel = rng.standard_normal((n, 2)) * np.sqrt(p.temperature_theory)
    rs = r.seed_state(rng)
    istate, fstate = k.new_state()
    every = n // 2
    series = np.zeros((collisions // every + 1, k.N_SERIES))
    k.init_state(vel, istate, fstate, 0, p.bound_every)
    k.run_events(
        vel,
        rs,
        collisions,
        p.p_heat,
        p.kick,
        p.eta,
        KERNELS[kernel],
        p.bound_every,
        every,
        istate,
        fstate,
        np.zeros(p.nbins, dtype=np.int64),
        -5.0,
        p.nbins / 10.0,
        s.new_moments(),
        series,
    )
    return istate.copy()


def _visco_table():
    from granulargas._core import restitution as R

    return R.build_table()[:3]


def _meanfield_models(kernel, n, collisions):
    """The particle-model mean-field kernel with viscoelastic restitution and rough disks."""
    from granulargas.api.meanfield import meanfield

    r = meanfield(
        n=n,
        q=2.0,
        kernel=kernel,
        restitution="viscoelastic",
        delta=0.05,
        beta=0.5,
        collisions=collisions,
        warmup_collisions=0,
        sample_every=collisions,
        initial_temperature=1.0,
        seed=1,
    )
    return np.array([r.scalars["collisions"], r.scalars["heatings"]])


CASES = {
    "dense": lambda: _engine(1000, 0.4, 0.8, 100_000),
    "dilute": lambda: _engine(1000, 0.1, 1.0, 100_000),
    "dilute10k": lambda: _engine(10_000, 0.1, 1.0, 200_000),
    "boundary": lambda: _engine(350, 0.05, 0.8, 50_000, geometry="circle", heating="boundary"),
    "uniform": lambda: _engine(350, 0.05, 0.8, 50_000, heating="uniform", dt=0.05, kick=0.1),
    # issue 12's uniform heating: N = 10^4, phi = 0.05, eta = 0.8, a kick of 0.1 to every disk
    # every 0.1 Enskog collision times at the steady temperature T ~ 0.7 (dt = 0.977, q ~ 11;
    # the row "uniform N=10000 ... dt=0.1*tau" of bench_driven.py)
    # ``granulargas run``'s sampling on the heating clock (sample_dt = dt)
    "uniform10k": lambda: _engine(
        10_000,
        0.05,
        0.8,
        20_000,
        heating="uniform",
        dt=0.9773469725611703,
        kick=0.1,
        sample_dt=0.9773469725611703,
    ),
    "subset": lambda: _engine(
        350, 0.05, 0.8, 50_000, heating="uniform", dt=0.05, kick=0.1, fraction=0.2
    ),
    # particle models (the cost of each against "dense"): binary mixtures of size ratio 1:2
    # and 1:4 (equal numbers, mass ~ area), rough disks
    "mix12": lambda: _engine(1000, 0.4, 0.8, 100_000, species=((0.5, 1, 1), (0.5, 2, 4))),
    "mix14": lambda: _engine(1000, 0.4, 0.8, 100_000, species=((0.5, 1, 1), (0.5, 4, 16))),
    "rough": lambda: _engine(1000, 0.4, 0.8, 100_000, beta=0.5),
    # the box (one species: the cost of H5's mixture/rough branches on it), with gravity and a
    # thermal floor, and without gravity between thermal sides; and a rough mixture in the box
    "box-gravity": lambda: _engine(
        500,
        0.2,
        0.9,
        100_000,
        geometry="box",
        walls="x=periodic,bottom=thermal,top=elastic",
        gravity=(0.0, -0.2),
    ),
    "box-flat": lambda: _engine(
        500, 0.2, 0.9, 100_000, geometry="box", walls="left=thermal,right=thermal,y=periodic"
    ),
    "box-mix-rough": lambda: _engine(
        500,
        0.2,
        0.9,
        100_000,
        geometry="box",
        walls="x=periodic,bottom=thermal,top=elastic",
        gravity=(0.0, -0.2),
        species=((0.5, 1, 1), (0.5, 2, 4)),
        beta=0.5,
    ),
    # restitution per species pair: mix12 with a uniform matrix of 0.8 (the same collisions
    # bit for bit), so that the difference to mix12 is the matrix look-up alone
    "mix12-eta": lambda: _engine(
        1000,
        0.4,
        1.0,
        100_000,
        species=((0.5, 1, 1), (0.5, 2, 4)),
        eta_species=((0.8, 0.8), (0.8, 0.8)),
    ),
    # continuous polydispersity: lognormal radii, 20 % spread, 16 bins, mass ~ r^2
    "poly16": lambda: _engine(1000, 0.4, 0.8, 100_000, polydispersity="lognormal", size_spread=0.2),
    # restitution laws (H2): the viscoelastic table's one-off construction is its own case,
    # to be subtracted from "viscoelastic" and "mf-models"
    "visco-table": lambda: _visco_table(),
    "viscoelastic": lambda: _engine(
        1000, 0.4, 1.0, 100_000, restitution="viscoelastic", delta=0.05
    ),
    "mf-models-maxwell": lambda: _meanfield_models("maxwell", 10_000, 1_000_000),
    "mf-models-hard": lambda: _meanfield_models("hard-disk", 10_000, 1_000_000),
    "mf-maxwell": lambda: _meanfield("maxwell", 10_000, 1_000_000),
    "mf-hard": lambda: _meanfield("hard-disk", 10_000, 1_000_000),
    # the rows of issue 12's goals: N = 10^4, q = 0.1, eta = 0.8, frames every N/2 collisions
    "mf-maxwell-q01": lambda: _meanfield("maxwell", 10_000, 1_000_000, q=0.1),
    "mf-hard-q01": lambda: _meanfield("hard-disk", 10_000, 1_000_000, q=0.1),
}


def main(argv):
    from granulargas.api.engine import warm_up_compiler

    warm_up_compiler()
    _meanfield("maxwell", 10, 10)  # compile or load it too, so no counted call compiles
    _meanfield("hard-disk", 10, 10)
    if any(a.startswith("mf-models") for a in argv or list(CASES)):
        # the particle-model kernel, compiled without the viscoelastic table (whose one-off
        # construction is the case "visco-table"); only when asked, so that the other cases
        # count what they always did
        from granulargas.api.meanfield import meanfield

        meanfield(n=10, q=2.0, beta=0.5, collisions=10, seed=1)
    for name in argv or list(CASES):
        t = time.perf_counter()
        out = CASES[name]()
        print(f"{name:<12} {time.perf_counter() - t:8.3f} s  {out.tolist()}", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
