"""Result files (HDF5), checkpoints and trajectory export."""

from granulargas.io.hdf5 import ResultFileError, load, save

__all__ = ["ResultFileError", "load", "save"]
