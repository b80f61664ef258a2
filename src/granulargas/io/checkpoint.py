"""Checkpoints: a state dict (e.g. :meth:`granulargas.Simulation.to_state`) in one HDF5 file.

This module stores dicts and knows nothing of what they describe. A state is a dict whose values
are NumPy arrays, dicts (of the same kind) and JSON-able values (numbers, strings, booleans,
None, lists of them). In the file a dict is a group; an array is a dataset of the same dtype and
shape; the JSON-able values of a group are one JSON attribute ``values`` (Python's ``json``,
which carries integers of any size, as the generator's 128-bit state needs, and inf and nan) and
the order of its keys another, ``order``. Loading gives back an equal dict: the same keys in the
same order, arrays with the same bytes, the same values.

Written atomically, like result files: a temporary file beside the target, renamed once complete.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from granulargas.errors import ResultFileError
from granulargas.io.atomic import atomic_path

FORMAT = "granulargas-checkpoint"
#: Version 2: any state dict (version 1 held the fields of a Simulation).
FORMAT_VERSION = 2
_VALUES = "values"
_ORDER = "order"


def _write_group(group: h5py.Group, state: dict[str, Any], where: str) -> None:
    values = {}
    for key, value in state.items():
        if not isinstance(key, str) or not key or "/" in key:
            raise TypeError(f"{where}: cannot store key {key!r} in a checkpoint")
        if isinstance(value, np.ndarray):
            if value.dtype.hasobject:
                raise TypeError(f"{where}/{key}: cannot store an object array in a checkpoint")
            group.create_dataset(key, data=value)
        elif isinstance(value, dict):
            _write_group(group.create_group(key, track_order=True), value, f"{where}/{key}")
        else:
            values[key] = value
    try:
        group.attrs[_VALUES] = json.dumps(values)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{where}: cannot store in a checkpoint ({exc})") from exc
    # Arrays and groups are members, values one attribute: the key order is kept apart.
    group.attrs[_ORDER] = json.dumps(list(state))


def _read_group(group: h5py.Group) -> dict[str, Any]:
    out: dict[str, Any] = json.loads(group.attrs[_VALUES])
    for key, item in group.items():
        out[key] = _read_group(item) if isinstance(item, h5py.Group) else np.asarray(item[...])
    return {key: out[key] for key in json.loads(group.attrs[_ORDER])}


def save_checkpoint(state: dict[str, Any], path: str | os.PathLike) -> Path:
    """Write the dict ``state`` to ``path`` atomically.

    Parameters
    ----------
    state : dict
        Arrays, dicts and JSON-able values (see the module's description).
    path : str or path-like
        The checkpoint file; its folder is created if needed.

    Returns
    -------
    Path
        The path written.

    Raises
    ------
    ResultFileError
        If the file cannot be written (no permission, no such folder, disk full).
    TypeError
        If ``state`` holds something other than arrays, dicts and JSON-able values.
    """
    path = Path(path)
    try:
        with atomic_path(path) as tmp, h5py.File(tmp, "w", track_order=True) as f:
            f.attrs["format"] = FORMAT
            f.attrs["format_version"] = FORMAT_VERSION
            _write_group(f.create_group("state", track_order=True), state, "state")
            f.attrs["complete"] = True
            f.flush()
            os.fsync(f.id.get_vfd_handle())
    except OSError as exc:
        raise ResultFileError(f"{path}: cannot write the checkpoint ({exc})") from exc
    return path


def load_checkpoint(path: str | os.PathLike) -> dict[str, Any] | None:
    """Read the state dict written by :func:`save_checkpoint`; None if ``path`` does not exist.

    Raises
    ------
    ResultFileError
        If the file is unreadable, not a granulargas checkpoint, of a newer format, or was
        never completed.
    """
    path = Path(path)
    if not path.exists():
        return None
    try:
        with h5py.File(path, "r") as f:
            if f.attrs.get("format") != FORMAT:
                raise ResultFileError(f"{path}: not a granulargas checkpoint")
            version = int(f.attrs.get("format_version", 1))
            if version != FORMAT_VERSION:
                raise ResultFileError(
                    f"{path}: checkpoint format {version}, this granulargas reads only "
                    f"{FORMAT_VERSION} (finish the run with the version that wrote it, or "
                    "start it again)"
                )
            if not bool(f.attrs.get("complete", False)):
                raise ResultFileError(f"{path}: incomplete checkpoint (writing it was cut off)")
            return _read_group(f["state"])
    except ResultFileError:
        raise
    except (OSError, KeyError, ValueError) as exc:
        raise ResultFileError(f"{path}: unreadable checkpoint ({exc})") from exc
