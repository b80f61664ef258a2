"""Trajectories in HOOMD-blue's GSD schema, marked two-dimensional.

OVITO, freud, HOOMD-blue and the ``gsd`` package read these files as 2D systems with no fix-up:
``configuration.dimensions = 2`` and a box with ``Lz = 0`` (HOOMD's convention for 2D), disks
in the plane z = 0 with their diameters, velocities and a type per species; mixtures and rough
disks also carry masses, moments of inertia and angular momenta (``angmom``).

Geometry. GSD boxes are periodic and centred on the origin. The periodic box of side L is
written as it is, the positions shifted by -L/2 into [-L/2, L/2) (image flags zero: the engine
keeps positions wrapped). The circular container of radius R is written centred on the origin
in a box of side 4 R: no periodic image of a disk then comes within 2 R of any disk, so an
analysis that believes the box (g(r), neighbour lists) sees only real neighbours; the radius
R is recorded in ``log/granulargas/box_radius``.

Per frame, ``configuration.step`` is the snapshot's index and ``log/granulargas/time`` its
simulated time (event-driven runs have no time step).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from granulargas.errors import ResultFileError
from granulargas.io.atomic import atomic_path

__all__ = ["read_gsd", "write_gsd"]

#: Type name of the disks (one species; a mixture's types are disk0, disk1, ...).
TYPE_NAME = "disk"


def _box(params: dict) -> tuple[tuple[float, float], np.ndarray]:
    """(sides of the GSD box, shift added to the positions)."""
    if params.get("geometry", "periodic") == "periodic":
        side = float(params["box"])
        return (side, side), np.full(2, -0.5 * side)
    if params.get("geometry") == "box":
        # W x H, centred; walled axes get twice their extent, as the circle, so that no
        # periodic image comes near (periodic axes stay periodic at their own extent)
        w, h = (float(x) for x in params["box"])
        walls = str(params.get("walls") or "")
        lx = w if "x=periodic" in walls else 2.0 * w
        ly = h if "y=periodic" in walls else 2.0 * h
        return (lx, ly), np.array([-0.5 * w, -0.5 * h])
    big_r = float(params.get("box_radius", params.get("box", 1.0)))
    return (4.0 * big_r, 4.0 * big_r), np.zeros(2)


def write_gsd(result, path: str | os.PathLike) -> Path:
    """Write the snapshots of an event-driven result as a 2D GSD trajectory.

    Parameters
    ----------
    result : Result
        An EDMD result; its snapshots (``SimulationParams(snapshots=K)``) become the frames,
        or its final state when it kept none.
    path : str or path-like
        Output file (``*.gsd``), written to a temporary name and renamed.

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    ResultFileError
        If the result has no positions (a mean-field result).
    """
    import gsd.hoomd

    from granulargas.io.trajectory import frames_of

    if result.kind != "edmd":
        raise ResultFileError(
            f"only event-driven results have positions to export, got kind={result.kind!r}"
        )
    times, pos, vel = frames_of(result)
    p = result.params
    side, shift = _box(p)
    n = pos.shape[1]
    diameter = np.full(n, 2.0 * float(p["radius"]), dtype=np.float32)
    types, typeid, mass, inertia, omegas = _particle_data(result, n, pos.shape[0])
    if "radii" in (result.state or {}):
        diameter = (2.0 * np.asarray(result.state["radii"])).astype(np.float32)
    path = Path(path)
    try:
        with atomic_path(path) as tmp:
            with gsd.hoomd.open(str(tmp), mode="w") as traj:
                for k in range(pos.shape[0]):
                    frame = gsd.hoomd.Frame()
                    frame.configuration.step = k
                    frame.configuration.dimensions = 2
                    frame.configuration.box = [side[0], side[1], 0.0, 0.0, 0.0, 0.0]
                    frame.particles.N = n
                    frame.particles.types = types
                    frame.particles.typeid = typeid
                    if mass is not None:
                        frame.particles.mass = mass
                    if inertia is not None and omegas is not None:
                        # HOOMD's angular momentum is the quaternion p = 2 q (0, L_body); with
                        # the orientation q = 1 of a disk in the plane: (0, 0, 0, 2 I w)
                        frame.particles.moment_inertia = inertia
                        am = np.zeros((n, 4), dtype=np.float32)
                        am[:, 3] = 2.0 * inertia[:, 2] * omegas[k]
                        frame.particles.angmom = am
                    xyz = np.zeros((n, 3), dtype=np.float32)
                    xyz[:, :2] = pos[k] + shift
                    # GSD stores float32: a disk just below L/2 can round onto the box's edge,
                    # which readers take as outside the box; it is the same point as -L/2.
                    for axis in range(2):
                        full = np.float32(side[axis])
                        col = xyz[:, axis]
                        col[col >= full / np.float32(2.0)] -= full
                    frame.particles.position = xyz
                    v = np.zeros((n, 3), dtype=np.float32)
                    v[:, :2] = vel[k]
                    frame.particles.velocity = v
                    frame.particles.diameter = diameter
                    frame.log["granulargas/time"] = np.array([times[k]], dtype=np.float64)
                    if k == 0:
                        frame.log["granulargas/box_radius"] = np.array(
                            [
                                float(p.get("box_radius", 0.0))
                                if p.get("geometry") == "circle"
                                else 0.0
                            ]
                        )
                        text = json.dumps(p, default=str)
                        frame.log["granulargas/params_json"] = np.frombuffer(
                            text.encode(), dtype=np.uint8
                        )
                    traj.append(frame)
            # the gsd library creates files readable by their owner only; follow the umask instead
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o666 & ~umask)
    except OSError as exc:
        raise ResultFileError(f"{path}: cannot write the trajectory ({exc})") from exc
    return path


def _particle_data(result, n: int, frames: int):
    """(types, typeid, mass, moment_inertia (N, 3), angular velocities (frames, N)) of a result;
    None where the run had one species of unit mass or smooth disks."""
    st = result.state or {}
    if "species" not in st:
        return [TYPE_NAME], np.zeros(n, dtype=np.uint32), None, None, None
    species = np.asarray(st["species"], dtype=np.int64)
    n_types = int(species.max()) + 1
    types = [TYPE_NAME] if n_types == 1 else [f"{TYPE_NAME}{s}" for s in range(n_types)]
    mass = np.asarray(st["masses"], dtype=np.float32)
    inertia = np.zeros((n, 3), dtype=np.float32)
    inertia[:, 2] = np.asarray(st["inertias"])
    snaps = result.snapshots or {}
    if snaps.get("omega") is not None and len(snaps["omega"]) == frames:
        omegas = np.asarray(snaps["omega"], dtype=np.float64)
    elif frames == 1:
        omegas = np.asarray(st["omega"], dtype=np.float64)[None]
    else:
        omegas = None
    return types, species.astype(np.uint32), mass, inertia, omegas


def read_gsd(path: str | os.PathLike) -> list[dict]:
    """The frames of a GSD file: ``time``, ``box`` (6,), ``positions`` (N, 3), ``velocities``,
    ``diameters`` (N,), ``dimensions``, read with the ``gsd`` package (as other tools do)."""
    import gsd.hoomd

    frames = []
    with gsd.hoomd.open(str(path), mode="r") as traj:
        for frame in traj:
            t = frame.log.get("granulargas/time")
            frames.append(
                {
                    "time": float(t[0]) if t is not None else float(frame.configuration.step),
                    "dimensions": int(frame.configuration.dimensions),
                    "box": np.asarray(frame.configuration.box, dtype=float),
                    "positions": np.asarray(frame.particles.position, dtype=float),
                    "velocities": np.asarray(frame.particles.velocity, dtype=float),
                    "diameters": np.asarray(frame.particles.diameter, dtype=float),
                    "types": list(frame.particles.types),
                    "typeid": np.asarray(frame.particles.typeid, dtype=np.int64),
                    "mass": np.asarray(frame.particles.mass, dtype=float),
                    "angmom": np.asarray(frame.particles.angmom, dtype=float),
                    "moment_inertia": np.asarray(frame.particles.moment_inertia, dtype=float),
                }
            )
    return frames
