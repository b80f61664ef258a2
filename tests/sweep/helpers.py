"""Helpers of the sweep tests: tiny sweeps, child-process environment, result comparison."""

import os
from pathlib import Path

import numpy as np

import granulargas

SRC = Path(granulargas.__file__).resolve().parents[1]
#: Scalars that measure the machine, not the physics: they differ from run to run.
TIMING_SCALARS = {"kernel_time_s", "collisions_per_s", "wall_time_s", "compile_time_s"}


def small_spec(**changes) -> dict:
    """8 runs of 20-30 uniformly heated disks, 300 sampled collisions each (~0.03 s a run)."""
    spec = {
        "sweep": {"seeds": 2, "root_seed": 11},
        "fixed": {
            "geometry": "periodic",
            "heating": "uniform",
            "dt": 0.5,
            "eta": 0.8,
            "collisions": 300,
        },
        "grid": {"n": [20, 30], "phi": [0.04, 0.08]},
    }
    for table, values in changes.items():
        if isinstance(values, dict) and isinstance(spec.get(table), dict):
            spec[table] = {**spec[table], **values}
        else:
            spec[table] = values
    return spec


def write_toml(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def subprocess_env() -> dict:
    """Environment for child processes: this checkout importable, one Numba thread."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(SRC), *filter(None, [env.get("PYTHONPATH")])])
    env["NUMBA_NUM_THREADS"] = "1"
    return env


def physics(path: Path) -> dict:
    """Everything in a result file that the physics determines (timings and meta left out)."""
    r = granulargas.load(path)
    out = {
        "kind": r.kind,
        "params": r.params,
        "scalars": {k: v for k, v in r.scalars.items() if k not in TIMING_SCALARS},
    }
    h = r.histogram
    out["histogram"] = (
        None
        if h is None
        else {
            "counts": h.counts,
            "moments": h.moments,
            "lo": h.lo,
            "width": h.width,
            "frames": h.frames,
        }
    )
    for group in ("series", "profiles", "state", "snapshots"):
        out[group] = getattr(r, group)
    return out


def assert_same(a, b, where=""):
    """Bit-for-bit equality of nested dicts of arrays and scalars (NaN equal to NaN)."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), f"{where}: keys {set(a) ^ set(b)}"
        for k in a:
            assert_same(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        assert a.shape == b.shape and a.dtype == b.dtype, where
        assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), where
    elif isinstance(a, float) and np.isnan(a):
        assert isinstance(b, float) and np.isnan(b), where
    else:
        assert a == b, f"{where}: {a!r} != {b!r}"


def assert_same_runs(dir_a: Path, dir_b: Path) -> int:
    """The two sweep directories hold the same result files, identical in physics content."""
    a = sorted(p.name for p in (dir_a / "runs").glob("*.h5"))
    b = sorted(p.name for p in (dir_b / "runs").glob("*.h5"))
    assert a == b and a
    for name in a:
        assert_same(physics(dir_a / "runs" / name), physics(dir_b / "runs" / name), name)
    return len(a)


def summary_rows(sweep_dir: Path) -> list[dict]:
    """summary.csv as dicts, without the columns that measure the machine."""
    import csv

    with open(sweep_dir / "summary.csv", newline="") as f:
        return [
            {k: v for k, v in row.items() if k not in TIMING_SCALARS} for row in csv.DictReader(f)
        ]
