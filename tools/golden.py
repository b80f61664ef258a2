"""Bit-for-bit regression check between two versions of the code (a developer's tool).

A refactor that should change no result (same seed => same result, bit for bit) is checked by
recording fixed-seed runs with the old tree and with the new one and comparing every array::

    python tools/golden.py record before.npz      # with the old tree installed
    python tools/golden.py record after.npz       # with the new tree installed
    python tools/golden.py compare before.npz after.npz

``record`` runs twelve event-driven configurations (elastic, inelastic, uniform heating of
every disk and of a fraction, boundary heating with both wall kicks; the box straight, under
gravity, with a mixture and on a vibrating floor; rough mixtures and polydisperse viscoelastic
disks), three batched run tasks of the figure recipes (by samples, time and collisions) and
both mean-field kernels, and stores their scalars, histograms, moments, final states, series
(the batches' too), snapshots and profiles (about 800 arrays, a few seconds). ``compare`` exits 1
and lists the arrays that differ. It is not a test: results legitimately change when a change
alters the order of floating-point work (and its note says so), and NumPy's reductions may
differ between CPUs.
"""

from __future__ import annotations

import sys

import numpy as np

CASES = {
    "periodic_elastic": dict(n=200, phi=0.2, eta=1.0, collisions_per_disk=50),
    "periodic_inelastic": dict(n=200, phi=0.3, eta=0.8, collisions_per_disk=30, warmup=0.0),
    "uniform": dict(n=100, phi=0.1, eta=0.8, heating="uniform", dt=0.05, collisions_per_disk=40),
    "uniform_frac": dict(
        n=100, phi=0.1, eta=0.7, heating="uniform", dt=0.02, fraction=0.1, collisions_per_disk=40
    ),
    "boundary": dict(
        n=100,
        phi=0.05,
        eta=0.8,
        geometry="circle",
        heating="boundary",
        collisions_per_disk=40,
        snapshots=3,
    ),
    "boundary_fixed": dict(
        n=60,
        phi=0.1,
        eta=0.6,
        geometry="circle",
        heating="boundary",
        wall_kick="fixed",
        samples=20000,
    ),
    # the box's compiled variants (straight flights, gravity, a mixture, a vibrating floor) and
    # the periodic box's particle models
    "box_gravity": dict(
        n=300,
        geometry="box",
        box=(40.0, 60.0),
        walls="x=periodic,bottom=thermal,top=elastic",
        gravity=(0.0, -0.2),
        eta=0.9,
        collisions_per_disk=40,
    ),
    "box_flat": dict(
        n=200,
        phi=0.2,
        geometry="box",
        walls="left=thermal,right=thermal,y=periodic",
        eta=0.9,
        collisions_per_disk=40,
    ),
    "box_vibrating_rough_mixture": dict(
        n=200,
        geometry="box",
        box=(70.0, 60.0),
        species=((0.6, 1.0, 1.0), (0.4, 1.5, 2.5)),
        beta=0.5,
        walls="x=periodic,bottom=vibrating,top=elastic",
        gravity=(0.0, -0.5),
        amplitude=0.2,
        frequency=10.0,
        eta=0.7,
        collisions_per_disk=30,
    ),
    "box_gravity_mixture": dict(
        n=200,
        geometry="box",
        box=(80.0, 60.0),
        species=((0.5, 1.0, 1.0), (0.5, 2.0, 4.0)),
        walls="x=periodic,bottom=thermal,top=elastic",
        gravity=(0.0, -0.2),
        eta=0.9,
        collisions_per_disk=30,
    ),
    "mixture_rough": dict(
        n=300,
        phi=0.3,
        eta=0.9,
        species=((0.5, 1.0, 1.0), (0.5, 2.0, 4.0)),
        beta=0.3,
        heating="uniform",
        dt=0.05,
        collisions_per_disk=30,
    ),
    "polydisperse_viscoelastic": dict(
        n=300,
        phi=0.3,
        polydispersity="lognormal",
        size_spread=0.2,
        restitution="viscoelastic",
        delta=0.05,
        heating="uniform",
        dt=0.05,
        collisions_per_disk=30,
    ),
}
#: Batched run tasks (``sweep.tasks._batched_edmd``, 5 batches), by each unit of length.
BATCHED = {
    f"batched_{unit}": dict(
        n=80, phi=0.05, eta=0.7, geometry="circle", heating="boundary", **{unit: value}
    )
    for unit, value in (("samples", 8000), ("time", 3.0), ("collisions", 2500))
}
#: Scalars that measure the machine, not the physics.
TIMINGS = ("kernel_time_s", "collisions_per_s", "wall_time_s")


def _flat(prefix: str, result, out: dict) -> None:
    for key, value in result.scalars.items():
        if isinstance(value, int | float | bool | np.integer | np.floating) and key not in TIMINGS:
            out[f"{prefix}/s/{key}"] = np.asarray(value)
    if result.histogram is not None:
        out[f"{prefix}/hist"] = np.asarray(result.histogram.counts)
        out[f"{prefix}/moments"] = np.asarray(result.histogram.moments)
    for group in ("state", "series", "snapshots", "profiles"):
        for key, value in (getattr(result, group) or {}).items():
            out[f"{prefix}/{group}/{key}"] = np.asarray(value)


def record(path: str) -> None:
    import granulargas as gg

    out: dict = {}
    for name, kw in CASES.items():
        _flat(name, gg.simulate(seed=7, **kw), out)
    from granulargas.api.params import SimulationParams
    from granulargas.sweep.tasks import _batched_edmd

    for name, kw in BATCHED.items():
        _flat(name, _batched_edmd(SimulationParams(**kw), 7, 5), out)
    for kernel in ("maxwell", "hard-disk"):
        result = gg.meanfield(n=300, eta=0.7, q=0.3, kernel=kernel, collisions=200_000, seed=3)
        _flat(f"mf_{kernel}", result, out)
    np.savez(path, **out)
    print(f"{len(out)} arrays -> {path}")


def compare(path_a: str, path_b: str) -> int:
    a, b = np.load(path_a), np.load(path_b)
    bad = []
    for key in sorted(set(a.files) | set(b.files)):
        if key not in a.files or key not in b.files:
            bad.append(f"{key}: only in {'the first' if key in a.files else 'the second'}")
        elif a[key].dtype != b[key].dtype or a[key].tobytes() != b[key].tobytes():
            bad.append(f"{key}: differs")
    print("\n".join(bad) if bad else f"identical: {len(a.files)} arrays")
    return 1 if bad else 0


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "record":
        record(sys.argv[2])
    elif len(sys.argv) == 4 and sys.argv[1] == "compare":
        sys.exit(compare(sys.argv[2], sys.argv[3]))
    else:
        sys.exit(__doc__)
