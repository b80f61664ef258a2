"""Checkpoint files: any state dict back exactly, written atomically, refused when wrong."""

import h5py
import numpy as np
import pytest

from granulargas.errors import ResultFileError
from granulargas.io import checkpoint as ck


def _state():
    return {
        "state_version": 1,
        "name": "a run",
        "inf": float("inf"),
        "nan_list": [1.5, float("nan"), None, True],
        "big": 2**127 + 12345,  # the generator's state has 128-bit integers
        "floats": np.array([0.1, -0.0, np.inf, np.nan]),
        "ints": np.arange(6, dtype=np.int32).reshape(2, 3),
        "empty": np.zeros((0, 2)),
        "scalar": np.array(7.25),
        "nested": {
            "z_first": np.ones(3, dtype=np.int64),
            "a": {"deep": "yes", "x": [1, 2]},
            "empty": {},
        },
        "last": 0,
    }


def _same(a, b):
    assert list(a) == list(b)  # same keys in the same order
    for k in a:
        assert type(a[k]) is type(b[k]), k
        if isinstance(a[k], np.ndarray):
            assert a[k].dtype == b[k].dtype and a[k].shape == b[k].shape, k
            assert a[k].tobytes() == b[k].tobytes(), k
        elif isinstance(a[k], dict):
            _same(a[k], b[k])
        elif k == "nan_list":
            assert repr(a[k]) == repr(b[k])
        else:
            assert a[k] == b[k], k


def test_any_state_dict_comes_back_exactly(tmp_path):
    state = _state()
    path = ck.save_checkpoint(state, tmp_path / "sub" / "c.ckpt")
    assert path == tmp_path / "sub" / "c.ckpt"
    _same(state, ck.load_checkpoint(path))
    assert [p.name for p in (tmp_path / "sub").iterdir()] == ["c.ckpt"]  # no temporary left


def test_missing_checkpoint_is_none(tmp_path):
    assert ck.load_checkpoint(tmp_path / "nothing") is None


def test_a_failed_write_keeps_the_previous_checkpoint(tmp_path):
    path = tmp_path / "c.ckpt"
    ck.save_checkpoint({"step": 1}, path)
    with pytest.raises(TypeError, match="cannot store"):
        ck.save_checkpoint({"step": 2, "bad": object()}, path)
    with pytest.raises(TypeError, match="object array"):
        ck.save_checkpoint({"bad": np.array([object()])}, path)
    with pytest.raises(TypeError, match="key"):
        ck.save_checkpoint({"a/b": 1}, path)
    assert ck.load_checkpoint(path) == {"step": 1}
    assert [p.name for p in tmp_path.iterdir()] == ["c.ckpt"]


def test_unwritable_place_is_a_result_file_error(tmp_path):
    (tmp_path / "a_file").write_text("")
    with pytest.raises(ResultFileError, match="cannot write the checkpoint"):
        ck.save_checkpoint({"x": 1}, tmp_path / "a_file" / "c.ckpt")


def test_wrong_files_are_refused(tmp_path):
    (tmp_path / "junk").write_bytes(b"not hdf5 at all")
    with pytest.raises(ResultFileError, match="unreadable checkpoint"):
        ck.load_checkpoint(tmp_path / "junk")
    with h5py.File(tmp_path / "other.h5", "w") as f:
        f.attrs["format"] = "something else"
    with pytest.raises(ResultFileError, match="not a granulargas checkpoint"):
        ck.load_checkpoint(tmp_path / "other.h5")
    path = ck.save_checkpoint({"x": 1}, tmp_path / "c")
    with h5py.File(path, "a") as f:
        f.attrs["complete"] = False
    with pytest.raises(ResultFileError, match="incomplete"):
        ck.load_checkpoint(path)
    with h5py.File(path, "a") as f:
        f.attrs["complete"] = True
        f.attrs["format_version"] = 1  # the layout before states were dicts
    with pytest.raises(ResultFileError, match="checkpoint format 1"):
        ck.load_checkpoint(path)
