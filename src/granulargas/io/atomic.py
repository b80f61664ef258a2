"""Files written whole or not at all: a temporary name beside the target, then a rename.

Every file the project writes goes through :func:`atomic_path`, so that an interrupted or
failed write never leaves a cut-off file under the real name (readers, and sweeps that resume
by skipping finished files, can trust any file that exists). The temporary is named
``.<name>.<pid>.tmp``; :func:`granulargas.sweep.store.SweepDir.remove_temporaries` clears those
a killed process left behind.

Ctrl-C, SIGTERM and SIGHUP are held back while a file is written and delivered right after it
(:func:`signals_deferred`). Raised inside the HDF5 library, the ``KeyboardInterrupt`` of a
signal can leave it in a broken state: the checkpoint written next on the way out then hung or
crashed the process (seen: exit by SIGSEGV, and a SIGTERM swallowed by h5py so that the run
went on).
"""

from __future__ import annotations

import os
import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = [
    "RETRY_SIGNAL",
    "atomic_path",
    "atomic_write_text",
    "signals_deferred",
    "temporary_name",
]

#: The signals that stop a command (and raise KeyboardInterrupt or Interrupted in Python).
DEFERRED_SIGNALS = frozenset({signal.SIGINT, signal.SIGTERM, signal.SIGHUP})
#: The signal by which a sweep tries a held stop again (:mod:`granulargas.sweep.runner`): sent
#: to the main thread alone, and ignored by default, so that one arriving late is harmless.
RETRY_SIGNAL = signal.SIGURG


@contextmanager
def signals_deferred() -> Iterator[None]:
    """Hold SIGINT, SIGTERM and SIGHUP back inside the block; a pending one arrives after it.

    Works in the main thread (the only one Python delivers signals to); elsewhere it does
    nothing. SIGKILL cannot be held back: a killed writer leaves only its temporary.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    # the retry poke too: it must not interrupt a system call inside HDF5 either
    old = signal.pthread_sigmask(signal.SIG_BLOCK, DEFERRED_SIGNALS | {RETRY_SIGNAL})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def temporary_name(path: Path) -> Path:
    """The temporary beside ``path`` that this process writes before renaming."""
    return path.with_name(f".{path.name}.{os.getpid()}.tmp")


@contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path to write; rename it onto ``path`` if the block succeeds.

    The folder of ``path`` is created. Whatever happens, the temporary is gone afterwards.
    Stopping signals wait until the file is complete (:func:`signals_deferred`).
    """
    path = Path(path)
    tmp = temporary_name(path)
    with signals_deferred():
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
