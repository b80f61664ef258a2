"""An event-driven run whose state lives in files: checkpoints, resume, the result file.

:func:`simulate` is :func:`granulargas.simulate`. It drives a
:class:`~granulargas.api.simulate.Simulation` with :func:`granulargas.api.simulate.run` and
adds what needs files: a checkpoint (the simulation's :meth:`~Simulation.to_state` written by
:func:`~granulargas.io.checkpoint.save_checkpoint`) every few minutes and on Ctrl-C / SIGTERM, a
resume from it, and the result file. It lives in ``io``, above ``api``: the API layer runs
simulations in memory and imports nothing from ``io``.
"""

from __future__ import annotations

import functools
import os

from granulargas.api.params import SimulationParams
from granulargas.api.result import Result
from granulargas.api.simulate import Simulation, make_params, run
from granulargas.errors import ResultFileError
from granulargas.io.checkpoint import load_checkpoint, save_checkpoint
from granulargas.io.formats import format_of
from granulargas.io.formats import save as save_result

__all__ = ["resume_simulation", "simulate"]


def resume_simulation(
    path: str | os.PathLike, params: SimulationParams | None = None, seed: int | None = None
) -> Simulation | None:
    """The simulation saved in the checkpoint ``path``; None if there is no such file.

    Parameters
    ----------
    path : str or path-like
        Checkpoint written by :func:`simulate`.
    params : SimulationParams, optional
        If given, the checkpoint must have been written for these parameters.
    seed : int, optional
        If given, the checkpoint must have been written for this seed.

    Raises
    ------
    ResultFileError
        If the file is not a complete checkpoint, or was written for other parameters or seed.
    """
    state = load_checkpoint(path)
    if state is None:
        return None
    try:
        sim = Simulation.from_state(state)
    except (KeyError, TypeError, ValueError) as exc:
        raise ResultFileError(f"{path}: not a checkpoint of a simulation ({exc})") from exc
    if params is not None and params != sim.params:
        raise ResultFileError(f"{path}: checkpoint was written for other parameters")
    if seed is not None and int(seed) != sim.seed:
        raise ResultFileError(f"{path}: checkpoint was written for seed {sim.seed}, not {seed}")
    return sim


def simulate(
    params: SimulationParams | None = None,
    seed: int | None = None,
    *,
    progress: bool = False,
    checkpoint: str | os.PathLike | None = None,
    checkpoint_every: float = 300.0,
    resume: bool = False,
    output: str | os.PathLike | None = None,
    **kwargs,
) -> Result:
    """Run an event-driven simulation and return its :class:`Result`.

    Parameters
    ----------
    params : SimulationParams, optional
        The run's parameters; alternatively give them as keyword arguments.
    seed : int, optional
        Root seed (None: drawn from the OS and recorded in the result).
    progress : bool
        Show a progress bar (collisions/s, simulated time, ETA).
    checkpoint : path, optional
        Checkpoint file, written every ``checkpoint_every`` wall-clock seconds and when the run
        is interrupted (Ctrl-C, SIGTERM) or fails.
    checkpoint_every : float
        Wall-clock seconds between two checkpoints.
    resume : bool
        Continue from ``checkpoint`` if it exists; the final result is bit-identical to an
        uninterrupted run with the same parameters and seed.
    output : path, optional
        Write the result here (atomically) when the run ends, in the format its extension
        names: ``.h5`` / ``.hdf5`` result file, ``.gsd`` or ``.xyz`` trajectory of the
        snapshots (:mod:`granulargas.io.formats`); another extension is refused before the
        run starts.
    **kwargs
        Fields of :class:`SimulationParams`, building ``params`` or overriding its fields.

    Returns
    -------
    Result

    Raises
    ------
    Interrupted
        On Ctrl-C or SIGTERM; its ``checkpoint`` names the file saved (None without one).
    ResultFileError
        If the checkpoint to resume from is unreadable or belongs to another run, or a file
        cannot be written.
    """
    params = make_params(params, kwargs)
    if output is not None:
        format_of(output)  # an unknown extension is refused now, not after the run
    sim = None
    if resume and checkpoint is not None:
        sim = resume_simulation(checkpoint, params, seed)
    if sim is None:
        sim = Simulation(params, seed)

    save = functools.partial(_save_state, path=checkpoint) if checkpoint is not None else None
    result = run(sim, progress=progress, save=save, save_every=checkpoint_every)
    if output is not None:
        result.scalars["output"] = str(output)
        save_result(result, output)
    return result


def _save_state(sim: Simulation, path: str | os.PathLike) -> os.PathLike:
    return save_checkpoint(sim.to_state(), path)
