"""Result and trajectory files the user names: errors are the project's own, with the path."""

import numpy as np
import pytest

from granulargas.api.result import Result
from granulargas.errors import GranularGasError, ParameterError, ResultFileError
from granulargas.io import hdf5
from granulargas.io.trajectory import read_extxyz, write_extxyz


def _result():
    return Result(
        kind="edmd",
        params={"geometry": "periodic", "radius": 1.0, "box": 10.0},
        state={"positions": np.ones((3, 2)), "velocities": np.zeros((3, 2)), "time": np.array(1.0)},
    )


def test_result_file_that_cannot_be_written(tmp_path):
    (tmp_path / "a_file").write_text("")
    with pytest.raises(ResultFileError, match="cannot write the result file") as exc:
        hdf5.save(_result(), tmp_path / "a_file" / "r.h5")
    assert isinstance(exc.value, GranularGasError) and isinstance(exc.value, OSError)
    assert str(tmp_path / "a_file" / "r.h5") in str(exc.value)


def test_trajectory_files(tmp_path):
    path = write_extxyz(_result(), tmp_path / "t.xyz")
    assert read_extxyz(path)[0]["n"] == 3
    (tmp_path / "a_file").write_text("")
    with pytest.raises(ResultFileError, match="cannot write the trajectory"):
        write_extxyz(_result(), tmp_path / "a_file" / "t.xyz")
    with pytest.raises(ResultFileError, match="cannot read the trajectory"):
        read_extxyz(tmp_path / "missing.xyz")
    lines = path.read_text().splitlines()
    (tmp_path / "cut.xyz").write_text("\n".join(lines[:-1]) + "\n")
    with pytest.raises(ResultFileError, match="frame 0 has 2 of 3 lines"):
        read_extxyz(tmp_path / "cut.xyz")
    with pytest.raises(ParameterError, match="only EDMD results"):
        write_extxyz(Result(kind="meanfield", params={}), tmp_path / "m.xyz")
