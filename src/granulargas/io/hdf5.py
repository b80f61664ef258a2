"""Self-describing HDF5 result files.

Layout of a file::

    /                 attrs: format, format_version, kind, complete, params (JSON), meta (JSON),
                             scalars (JSON)
    /histogram        counts (nbins,) int64; attrs lo, width, frames; moments (N_MOMENTS,) float64
    /series/<name>    time series
    /profiles/<name>  radial profiles
    /state/<name>     final state
    /snapshots/<name> snapshots

A file is written to a temporary name beside the target and renamed only once it is complete, so
a reader never sees half a file under the final name. ``complete`` is the last attribute written.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import h5py
import numpy as np

from granulargas._core.sampling import MOMENT_NAMES
from granulargas.api.histogram import VelocityHistogram
from granulargas.api.result import Result
from granulargas.errors import ResultFileError
from granulargas.io.atomic import atomic_path

FORMAT = "granulargas-result"
FORMAT_VERSION = 1
_GROUPS = ("series", "profiles", "state", "snapshots")


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"cannot store {type(value).__name__} in a result file")


def save(result: Result, path: str | os.PathLike) -> Path:
    """Write ``result`` to ``path`` atomically (temporary file, then rename).

    Parameters
    ----------
    result : Result
        The result to store.
    path : str or path-like
        Target file name (conventionally ``*.h5``).

    Returns
    -------
    Path
        The path written.

    Raises
    ------
    ResultFileError
        If the file cannot be written (no permission, a file where a folder should be, disk
        full).
    """
    path = Path(path)
    try:
        with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
            f.attrs["format"] = FORMAT
            f.attrs["format_version"] = FORMAT_VERSION
            f.attrs["kind"] = result.kind
            f.attrs["params"] = json.dumps(result.params, default=_json_default, sort_keys=True)
            f.attrs["scalars"] = json.dumps(result.scalars, default=_json_default, sort_keys=True)
            f.attrs["meta"] = json.dumps(result.meta, default=_json_default, sort_keys=True)
            h = result.histogram
            if h is not None:
                g = f.create_group("histogram")
                g.create_dataset("counts", data=h.counts, compression="gzip")
                g.create_dataset("moments", data=h.moments)
                g.attrs["lo"] = h.lo
                g.attrs["width"] = h.width
                g.attrs["frames"] = h.frames
                g.attrs["moment_names"] = json.dumps(MOMENT_NAMES)
            for name in _GROUPS:
                arrays = getattr(result, name)
                if not arrays:
                    continue
                g = f.create_group(name)
                for key, value in arrays.items():
                    value = np.asarray(value)
                    big = value.size > 1024
                    g.create_dataset(key, data=value, compression="gzip" if big else None)
            f.attrs["complete"] = True
            f.flush()
            os.fsync(f.id.get_vfd_handle())
    except OSError as exc:
        raise ResultFileError(f"{path}: cannot write the result file ({exc})") from exc
    return path


def load(path: str | os.PathLike) -> Result:
    """Read a result file written by :func:`save`.

    Raises
    ------
    ResultFileError
        If the file is missing, not HDF5, truncated, not a granulargas file, or was never
        completed.
    """
    path = Path(path)
    if not path.is_file():
        raise ResultFileError(f"{path}: no such result file")
    try:
        with h5py.File(path, "r") as f:
            if f.attrs.get("format") != FORMAT:
                raise ResultFileError(f"{path}: not a granulargas result file")
            version = int(f.attrs.get("format_version", -1))
            if version > FORMAT_VERSION:
                raise ResultFileError(
                    f"{path}: format version {version} is newer than this granulargas "
                    f"understands ({FORMAT_VERSION})"
                )
            if not bool(f.attrs.get("complete", False)):
                raise ResultFileError(f"{path}: incomplete result file (the run was cut off)")
            result = Result(
                kind=str(f.attrs["kind"]),
                params=json.loads(f.attrs["params"]),
                scalars=json.loads(f.attrs["scalars"]),
                meta=json.loads(f.attrs["meta"]),
            )
            if "histogram" in f:
                g = f["histogram"]
                result.histogram = VelocityHistogram(
                    counts=np.asarray(g["counts"][...], dtype=np.int64),
                    lo=float(g.attrs["lo"]),
                    width=float(g.attrs["width"]),
                    moments=np.asarray(g["moments"][...], dtype=np.float64),
                    frames=int(g.attrs["frames"]),
                )
            for name in _GROUPS:
                if name in f:
                    setattr(result, name, {k: v[...] for k, v in f[name].items()})
    except ResultFileError:
        raise
    except (OSError, KeyError, ValueError) as exc:
        raise ResultFileError(f"{path}: unreadable or corrupt result file ({exc})") from exc
    return result
