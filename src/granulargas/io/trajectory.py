"""Trajectory export: the snapshots of a run as extended XYZ frames (OVITO, ASE, VMD read them).

Each frame is::

    N
    Lattice="Lx 0 0 0 Ly 0 0 0 Lz" Origin="x0 y0 z0" Properties=species:S:1:pos:R:3:velo:R:3:...
    D x y 0 vx vy 0 r
    ...

with ``Properties=species:S:1:pos:R:3:velo:R:3:radius:R:1``, then ``Time=t Step=k pbc="T T F"``
on the same comment line. The disks lie in the plane z = 0. The periodic box is the cell
[0, L)^2 (``pbc="T T F"``); the circle of radius R is drawn as the square cell [-R, R]^2 around
it, not periodic (``pbc="F F F"``). The third cell vector has the length of one disk diameter,
so that viewers that need a 3D cell get a thin slab. ``Time`` is the simulated time of the
snapshot, ``Step`` its index.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from granulargas.errors import ParameterError, ResultFileError
from granulargas.io.atomic import atomic_path

PROPERTIES = "species:S:1:pos:R:3:velo:R:3:radius:R:1"


def _cell(params: dict) -> tuple[list, list, str]:
    geometry = params.get("geometry", "periodic")
    r = float(params["radius"])
    if geometry == "periodic":
        side = float(params["box"])
        return [side, side, 2 * r], [0.0, 0.0, -r], "T T F"
    if geometry == "box":
        w, h = (float(x) for x in params["box"])
        walls = str(params.get("walls") or "")
        pbc = f"{'T' if 'x=periodic' in walls else 'F'} {'T' if 'y=periodic' in walls else 'F'} F"
        return [w, h, 2 * r], [0.0, 0.0, -r], pbc
    big_r = float(params.get("box_radius", params.get("box", 1.0)))
    return [2 * big_r, 2 * big_r, 2 * r], [-big_r, -big_r, -r], "F F F"


def frames_of(result) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(times (S,), positions (S, N, 2), velocities (S, N, 2)) of a result's snapshots.

    Falls back to the final state (one frame) when the run kept no snapshots.
    """
    snaps = result.snapshots or {}
    if snaps.get("positions") is not None and len(snaps["positions"]) > 0:
        return (
            np.asarray(snaps["time"], float),
            np.asarray(snaps["positions"], float),
            np.asarray(snaps["velocities"], float),
        )
    st = result.state or {}
    if "positions" not in st:
        raise ParameterError("result has neither snapshots nor a final state to export")
    return (
        np.atleast_1d(np.asarray(st.get("time", 0.0), float)),
        np.asarray(st["positions"], float)[None],
        np.asarray(st["velocities"], float)[None],
    )


def write_extxyz(result, path: str | os.PathLike, species: str = "D") -> Path:
    """Write every snapshot of ``result`` as one extended-XYZ frame.

    Parameters
    ----------
    result : Result
        An EDMD result (its ``params`` give the geometry and the disk radius); snapshots are
        ``result.snapshots`` (``SimulationParams(snapshots=K)``), else the final state.
    path : str or path-like
        Output file (conventionally ``*.xyz``); written to a temporary name and renamed.
    species : str
        Species name written for every disk; in a mixture the name of species s is this name
        followed by s (``D0``, ``D1``, ...), and each disk gets its own radius.

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    ParameterError
        If the result has no positions to export (e.g. a mean-field result).
    ResultFileError
        If the file cannot be written.
    """
    if result.kind != "edmd":
        raise ParameterError(f"only EDMD results have positions, got kind={result.kind!r}")
    times, pos, vel = frames_of(result)
    p = result.params
    lattice, origin, pbc = _cell(p)
    n = pos.shape[1]
    st = result.state or {}
    if "radii" in st:
        radii = np.asarray(st["radii"], dtype=float)
        kinds = np.asarray(st["species"])
        names = [f"{species}{s}" for s in kinds] if kinds.max() > 0 else [species] * n
    else:
        radii = np.full(n, float(p["radius"]))
        names = [species] * n
    path = Path(path)
    lat = f"{lattice[0]:.15g} 0 0 0 {lattice[1]:.15g} 0 0 0 {lattice[2]:.15g}"
    org = " ".join(f"{x:.15g}" for x in origin)
    try:
        with atomic_path(path) as tmp, open(tmp, "w") as f:
            for k in range(pos.shape[0]):
                f.write(f"{n}\n")
                f.write(
                    f'Lattice="{lat}" Origin="{org}" Properties={PROPERTIES} '
                    f'Time={times[k]:.15g} Step={k} pbc="{pbc}"\n'
                )
                block = np.column_stack(
                    [
                        pos[k, :, 0],
                        pos[k, :, 1],
                        np.zeros(n),
                        vel[k, :, 0],
                        vel[k, :, 1],
                        np.zeros(n),
                        radii,
                    ]
                )
                lines = [
                    name + " " + " ".join(f"{x:.15g}" for x in row)
                    for name, row in zip(names, block, strict=True)
                ]
                f.write("\n".join(lines) + "\n")
    except OSError as exc:
        raise ResultFileError(f"{path}: cannot write the trajectory ({exc})") from exc
    return path


def read_extxyz(path: str | os.PathLike) -> list[dict]:
    """Read back a file written by :func:`write_extxyz` (a minimal parser, for checks).

    Returns
    -------
    list of dict
        Per frame: ``n``, ``info`` (the key=value pairs of the comment line, strings),
        ``species`` (N,), ``positions`` (N, 3), ``velocities`` (N, 3), ``radius`` (N,).

    Raises
    ------
    ResultFileError
        If the file cannot be read or a frame is cut short.
    """
    import shlex

    frames: list[dict] = []
    try:
        with open(path) as f:
            lines = f.read().splitlines()
    except OSError as exc:
        raise ResultFileError(f"{path}: cannot read the trajectory ({exc})") from exc
    i = 0
    while i < len(lines):
        if not lines[i].strip():
            i += 1
            continue
        n = int(lines[i])
        info = dict(tok.split("=", 1) for tok in shlex.split(lines[i + 1]))
        rows = [ln.split() for ln in lines[i + 2 : i + 2 + n]]
        if len(rows) != n:
            raise ResultFileError(f"{path}: frame {len(frames)} has {len(rows)} of {n} lines")
        data = np.array([[float(x) for x in row[1:]] for row in rows]).reshape(n, 7)
        frames.append(
            {
                "n": n,
                "info": info,
                "species": [row[0] for row in rows],
                "positions": data[:, 0:3],
                "velocities": data[:, 3:6],
                "radius": data[:, 6],
            }
        )
        i += 2 + n
    return frames
