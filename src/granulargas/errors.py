"""The project's own exceptions.

Everything a user can cause — a parameter out of range, a run that cannot be done on this
machine, an unreadable result file, a gas that collapsed — raises a subclass of
:class:`GranularGasError`. The command line prints those as one line and exits with status 2;
any other exception is a bug and keeps its traceback.
"""

from __future__ import annotations

__all__ = [
    "GranularGasError",
    "InfeasibleRunError",
    "ParameterError",
    "ResultFileError",
    "StallError",
]


class GranularGasError(Exception):
    """Base class of the errors a user's input or data can cause."""


class ParameterError(GranularGasError, ValueError):
    """A parameter is missing, of the wrong type or out of its allowed range.

    The message names the parameter and the range. A ``ValueError`` too, so that code written
    against the earlier API, which raised ``ValueError``, still catches it.
    """


class InfeasibleRunError(ParameterError):
    """A valid run that cannot be done: too much memory, too many steps; says the estimate."""


class ResultFileError(GranularGasError, OSError):
    """A result file or checkpoint is missing, unwritable, incomplete, or not granulargas's."""


class StallError(GranularGasError, RuntimeError):
    """The event-driven run stalled: events pile up at one instant (inelastic collapse)."""
