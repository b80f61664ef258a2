"""Checkpoints: the complete state of a running simulation, in one HDF5 file.

A checkpoint holds every array of the engine, the generator's state and the driver's own state,
so that :func:`load_checkpoint` rebuilds a :class:`~granulargas.api.simulate.Simulation` that
continues exactly as the original would have. Written atomically, like result files.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import h5py
import numpy as np

from granulargas.api.engine import Engine
from granulargas.api.params import SimulationParams
from granulargas.io.hdf5 import ResultFileError

FORMAT = "granulargas-checkpoint"


def save_checkpoint(sim, path) -> Path:
    """Write the full state of ``sim`` (a Simulation) to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    state = sim.engine.to_state()
    driver = sim.driver.to_dict()
    series = driver.pop("series")
    snapshots = driver.pop("snapshots")
    try:
        with h5py.File(tmp, "w") as f:
            f.attrs["format"] = FORMAT
            f.attrs["params"] = json.dumps(sim.params.to_dict())
            f.attrs["seed"] = sim.seed
            f.attrs["compile_seconds"] = sim.compile_seconds
            f.attrs["kernel_seconds"] = sim.engine.kernel_seconds
            f.attrs["rng_state"] = json.dumps(state.pop("rng_state"))
            f.attrs["driver"] = json.dumps(driver)
            g = f.create_group("engine")
            for k, v in state.items():
                g.create_dataset(k, data=v)
            g = f.create_group("series")
            for k, v in series.items():
                g.create_dataset(k, data=np.asarray(v))
            g = f.create_group("snapshots")
            for k, v in snapshots.items():
                g.create_dataset(k, data=np.asarray(v))
            f.attrs["complete"] = True
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def load_checkpoint(path, params: SimulationParams | None = None, seed: int | None = None):
    """Rebuild a Simulation from a checkpoint; None if ``path`` does not exist.

    Raises
    ------
    ResultFileError
        If the file is not a complete checkpoint, or was written for other parameters or seed.
    """
    from granulargas.api.simulate import Driver, Simulation

    path = Path(path)
    if not path.exists():
        return None
    try:
        with h5py.File(path, "r") as f:
            if f.attrs.get("format") != FORMAT or not f.attrs.get("complete", False):
                raise ResultFileError(f"{path}: not a complete granulargas checkpoint")
            stored = SimulationParams.from_dict(json.loads(f.attrs["params"]))
            stored_seed = int(f.attrs["seed"])
            if params is not None and params != stored:
                raise ResultFileError(f"{path}: checkpoint was written for other parameters")
            if seed is not None and int(seed) != stored_seed:
                raise ResultFileError(
                    f"{path}: checkpoint was written for seed {stored_seed}, not {seed}")
            state = {k: v[...] for k, v in f["engine"].items()}
            state["rng_state"] = json.loads(f.attrs["rng_state"])
            driver = Driver(**json.loads(f.attrs["driver"]))
            driver.series = {k: list(v[...]) for k, v in f["series"].items()}
            driver.snapshots = {k: list(v[...]) for k, v in f["snapshots"].items()}
            kernel_seconds = float(f.attrs["kernel_seconds"])
            compile_seconds = float(f.attrs["compile_seconds"])
    except (OSError, KeyError, ValueError) as exc:
        raise ResultFileError(f"{path}: unreadable checkpoint ({exc})") from exc
    sim = Simulation.__new__(Simulation)
    sim.params = stored
    sim.seed = stored_seed
    sim.compile_seconds = compile_seconds
    sim.engine = Engine.from_state(stored, state)
    sim.engine.kernel_seconds = kernel_seconds
    sim.driver = driver
    return sim
