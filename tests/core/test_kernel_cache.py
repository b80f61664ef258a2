"""The kernels' on-disk cache is dropped when any source of the compiled core changes
(``_core.kernel_cache``): Numba alone would keep a kernel whose inlined helper, in another
file, has changed."""

import os
from pathlib import Path

import pytest

from granulargas._core import kernel_cache as K
from granulargas._core import rng


def _fill(folder: Path) -> None:
    for name in ("engine.run_events-421.py311.nbi", "engine.run_events-421.py311.1.nbc"):
        (folder / name).write_bytes(b"numba")
    (folder / "engine.cpython-311.pyc").write_bytes(b"python")


def _numba_files(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.suffix in K.NUMBA_SUFFIXES)


def test_a_cache_without_the_stamp_is_dropped_and_stamped(tmp_path):
    _fill(tmp_path)
    assert K.drop_if_stale(tmp_path, "abc")
    assert _numba_files(tmp_path) == []
    assert (tmp_path / "engine.cpython-311.pyc").exists()  # Python's own cache is left alone
    assert (tmp_path / K.STAMP_NAME).read_text() == "abc"


def test_the_same_stamp_keeps_the_cache_and_another_drops_it(tmp_path):
    K.drop_if_stale(tmp_path, "abc")
    _fill(tmp_path)
    assert not K.drop_if_stale(tmp_path, "abc")
    assert len(_numba_files(tmp_path)) == 2
    assert K.drop_if_stale(tmp_path, "abd")
    assert _numba_files(tmp_path) == []
    assert (tmp_path / K.STAMP_NAME).read_text() == "abd"


def test_a_missing_folder_is_created_with_its_stamp(tmp_path):
    folder = tmp_path / "a" / "__pycache__"
    assert K.drop_if_stale(folder, "abc")
    assert (folder / K.STAMP_NAME).read_text() == "abc"


def test_the_stamp_follows_every_source_file(tmp_path):
    (tmp_path / "events.py").write_text("x = 1\n")
    (tmp_path / "rng.py").write_text("y = 2\n")
    (tmp_path / "notes.txt").write_text("not a source\n")
    first = K.sources_stamp(tmp_path)
    (tmp_path / "notes.txt").write_text("changed\n")
    assert K.sources_stamp(tmp_path) == first
    (tmp_path / "rng.py").write_text("y = 3\n")  # a helper's file alone
    second = K.sources_stamp(tmp_path)
    assert second != first
    (tmp_path / "rng.py").rename(tmp_path / "rng2.py")
    assert K.sources_stamp(tmp_path) != second


def test_the_package_cache_carries_the_stamp_of_its_sources():
    """Importing the core stamps its cache folder (where it can be written)."""
    folder = Path(rng.fill_uniform.stats.cache_path)
    stamp = K.package_stamp(Path(K.__file__).parent)
    assert stamp.startswith(K.sources_stamp(Path(K.__file__).parent))
    assert stamp.endswith(K.settings_stamp())
    if not os.access(folder, os.W_OK):
        pytest.skip(f"the cache folder {folder} cannot be written")
    assert (folder / K.STAMP_NAME).read_text() == stamp


def test_the_settings_stamp_follows_the_settings_that_change_the_code(monkeypatch):
    """A kernel compiled with debug information or bounds checks must not be taken from the
    cache by a run without them, nor the other way round (Numba's own key ignores both)."""
    from numba.core import config

    first = K.settings_stamp()
    for name, value in (("DEBUGINFO_DEFAULT", 1), ("BOUNDSCHECK", 1), ("OPT", 0)):
        with monkeypatch.context() as m:
            m.setattr(config, name, value)
            assert K.settings_stamp() != first, name
    assert K.settings_stamp() == first
    assert "DEBUGINFO_DEFAULT=" in first
