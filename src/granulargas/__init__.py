"""granulargas: driven, dissipative granular gases in 2D.

Event-driven simulation of inelastic hard disks under uniform or boundary heating, the
van Zon & MacKintosh mean-field model, the analysis of their velocity distributions and the
reproduction of the figures of van Zon & MacKintosh, PRL 93, 038001 (2004).
"""

from granulargas._version import __version__
from granulargas.api.meanfield import MeanFieldParams, meanfield
from granulargas.api.params import SimulationParams, Species
from granulargas.api.result import Result
from granulargas.api.simulate import Simulation
from granulargas.errors import Interrupted, StallError
from granulargas.io.formats import save
from granulargas.io.hdf5 import ResultFileError, load
from granulargas.io.run import simulate

__all__ = [
    "Interrupted",
    "MeanFieldParams",
    "Result",
    "ResultFileError",
    "Simulation",
    "SimulationParams",
    "Species",
    "StallError",
    "__version__",
    "load",
    "meanfield",
    "save",
    "simulate",
]
