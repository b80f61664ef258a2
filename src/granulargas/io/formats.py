"""The extension of an output file chooses its format; an unknown extension is refused.

``.h5`` / ``.hdf5``: the result file (everything a run measured, :mod:`granulargas.io.hdf5`);
``.gsd``: the snapshots as a 2D HOOMD-blue GSD trajectory (:mod:`granulargas.io.gsd`);
``.xyz``: the snapshots as extended XYZ (:mod:`granulargas.io.trajectory`).
"""

from __future__ import annotations

import os
from pathlib import Path

from granulargas.errors import ParameterError

__all__ = ["RESULT_FORMATS", "TRAJECTORY_FORMATS", "format_of", "save"]

#: Extension -> format of the files :func:`save` writes.
RESULT_FORMATS = {".h5": "hdf5", ".hdf5": "hdf5"}
TRAJECTORY_FORMATS = {".gsd": "gsd", ".xyz": "xyz"}


def format_of(path: str | os.PathLike, allowed=None) -> str:
    """The format named by ``path``'s extension.

    Raises
    ------
    ParameterError
        For an extension that is not one of ``allowed`` (default: every format).
    """
    formats = allowed if allowed is not None else {**RESULT_FORMATS, **TRAJECTORY_FORMATS}
    ext = Path(path).suffix.lower()
    if ext not in formats:
        names = ", ".join(f"{e} ({f})" for e, f in formats.items())
        raise ParameterError(
            f"output {os.fspath(path)!r}: the extension chooses the format, and "
            f"{ext or 'no extension'!r} is none of {names}"
        )
    return formats[ext]


def save(result, path: str | os.PathLike) -> Path:
    """Write ``result`` in the format its extension names (atomically: temporary file, rename).

    Parameters
    ----------
    result : Result
    path : str or path-like
        ``*.h5`` / ``*.hdf5`` (result file), ``*.gsd`` or ``*.xyz`` (trajectory of the
        snapshots; event-driven results only).

    Returns
    -------
    Path
        The path written.
    """
    fmt = format_of(path)
    if fmt == "hdf5":
        from granulargas.io.hdf5 import save as save_hdf5

        return save_hdf5(result, path)
    if fmt == "gsd":
        from granulargas.io.gsd import write_gsd

        return write_gsd(result, path)
    from granulargas.io.trajectory import write_extxyz

    return write_extxyz(result, path)
