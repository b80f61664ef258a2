"""Result files (HDF5), checkpoints and trajectory export (GSD, extended XYZ)."""

from granulargas.io.formats import save
from granulargas.io.hdf5 import ResultFileError, load

__all__ = ["ResultFileError", "load", "save"]
