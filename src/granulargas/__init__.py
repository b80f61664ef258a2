"""granulargas: driven, dissipative granular gases in 2D.

Event-driven simulation of inelastic hard disks under uniform or boundary heating, the
van Zon & MacKintosh mean-field model, the analysis of their velocity distributions and the
reproduction of the figures of van Zon & MacKintosh, PRL 93, 038001 (2004).
"""

__version__ = "0.1.0"

from granulargas.api.engine import StallError
from granulargas.api.meanfield import MeanFieldParams, meanfield
from granulargas.api.params import SimulationParams
from granulargas.api.result import Result
from granulargas.api.simulate import Interrupted, Simulation, simulate
from granulargas.io.formats import save
from granulargas.io.hdf5 import ResultFileError, load

__all__ = [
    "Interrupted",
    "MeanFieldParams",
    "Result",
    "ResultFileError",
    "Simulation",
    "SimulationParams",
    "StallError",
    "__version__",
    "load",
    "meanfield",
    "save",
    "simulate",
]
