"""Files written whole or not at all: a temporary name beside the target, then a rename.

Every file the project writes goes through :func:`atomic_path`, so that an interrupted or
failed write never leaves a cut-off file under the real name (readers, and sweeps that resume
by skipping finished files, can trust any file that exists). The temporary is named
``.<name>.<pid>.tmp``; :func:`granulargas.sweep.store.SweepDir.remove_temporaries` clears those
a killed process left behind.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = ["atomic_path", "atomic_write_text", "temporary_name"]


def temporary_name(path: Path) -> Path:
    """The temporary beside ``path`` that this process writes before renaming."""
    return path.with_name(f".{path.name}.{os.getpid()}.tmp")


@contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path to write; rename it onto ``path`` if the block succeeds.

    The folder of ``path`` is created. Whatever happens, the temporary is gone afterwards.
    """
    path = Path(path)
    tmp = temporary_name(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        yield tmp
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` to ``path`` (UTF-8, flushed to disk) through a temporary and a rename."""
    with atomic_path(path) as tmp:
        with open(tmp, "w", encoding="utf-8", newline="") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
    return Path(path)
