"""Numba's on-disk cache of the kernels, kept consistent across the package's files.

Numba keys a cached kernel by the content of the one file that defines it (a SHA-256 of the
source, in Numba 0.68). The kernels compile in helpers from other files of this package: an
event loop in ``engine.py`` inlines the predictors of ``events.py``, the generator of ``rng.py``
and the constants of ``layout.py``. A change to a helper alone (an upgrade, an edit, a
``git pull``) would leave every kernel that inlines it cached with the old helper, and runs
would mix old and new code without a sign. So the package keeps one stamp of all its sources
beside the cache, and drops the whole cache (the ``.nbi`` index and ``.nbc`` data files, not
Python's ``.pyc``) when the stamp differs: the next use compiles everything afresh.

The stamp also holds Numba's settings that change the compiled code without changing Numba's
own key (:func:`settings_stamp`). Without them a kernel compiled once with debug information
(``NUMBA_DEBUGINFO``, or ``NUMBA_ENABLE_PROFILING``, which implies it) stayed cached and ran in
every later run: measured, the event loop at N = 10^4, phi = 0.4 ran at 1.13 M coll/s instead of
1.48 until the cache was cleared. Likewise a run with ``NUMBA_BOUNDSCHECK=1`` would have taken
the cached kernels without bounds checks, and one with ``NUMBA_OPT=0`` cached unoptimised ones.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

#: Name of the stamp file in the cache folder.
STAMP_NAME = "granulargas-core.stamp"
#: Suffixes of Numba's cache files.
NUMBA_SUFFIXES = (".nbi", ".nbc")


def sources_stamp(folder: Path) -> str:
    """SHA-256 (hex) of the names and contents of every ``*.py`` file in ``folder``."""
    h = hashlib.sha256()
    for path in sorted(folder.glob("*.py")):
        h.update(path.name.encode())
        h.update(b"\0")
        h.update(path.read_bytes())
        h.update(b"\0")
    return h.hexdigest()


#: Numba settings (``numba.core.config``) that change the compiled code but not Numba's key.
CODEGEN_SETTINGS = (
    "OPT",
    "DEBUGINFO_DEFAULT",
    "BOUNDSCHECK",
    "ENABLE_PROFILING",
    "LOOP_VECTORIZE",
    "SLP_VECTORIZE",
    "ENABLE_AVX",
    "EXTEND_VARIABLE_LIFETIMES",
)


def settings_stamp() -> str:
    """The values of :data:`CODEGEN_SETTINGS` in this process, as text."""
    from numba.core import config

    return ";".join(f"{name}={getattr(config, name, None)!r}" for name in CODEGEN_SETTINGS)


def package_stamp(folder: Path) -> str:
    """The stamp kept beside the cache: :func:`sources_stamp` of ``folder`` and
    :func:`settings_stamp`."""
    return sources_stamp(folder) + "\n" + settings_stamp()


def drop_if_stale(cache_dir: Path, stamp: str) -> bool:
    """Delete Numba's cache files in ``cache_dir`` unless its stamp file holds ``stamp``.

    Writes ``stamp`` (atomically) after deleting. Returns True if the cache was dropped. A folder
    that does not exist yet needs no dropping (its stamp is written when it can be); one that
    cannot be written is left as it is, since Numba cannot cache into it either.

    Another process may be reading or writing the cache meanwhile (a sweep's workers start
    together): Numba treats a file deleted under it as a cache miss and compiles, so the
    worst case is a compilation more.
    """
    marker = cache_dir / STAMP_NAME
    try:
        if marker.read_text() == stamp:
            return False
    except OSError:  # no stamp yet (a fresh cache, or one from before the stamp existed)
        pass
    try:
        cache_dir.mkdir(parents=True, exist_ok=True)
        for path in cache_dir.iterdir():
            if path.suffix in NUMBA_SUFFIXES:
                path.unlink(missing_ok=True)
        fd, tmp = tempfile.mkstemp(dir=cache_dir, prefix=".stamp-")
        with os.fdopen(fd, "w") as fh:
            fh.write(stamp)
        os.replace(tmp, marker)
    except OSError:  # read-only install: Numba caches elsewhere or not at all
        return False
    return True
