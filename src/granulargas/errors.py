"""The project's own exceptions.

Everything a user can cause — a parameter out of range, a run that cannot be done on this
machine, an unreadable result file, a gas that collapsed — raises a subclass of
:class:`GranularGasError`. The command line prints those as one line and exits with status 2;
any other exception is a bug and keeps its traceback.
"""

from __future__ import annotations

import signal

__all__ = [
    "GranularGasError",
    "InfeasibleRunError",
    "Interrupted",
    "ParameterError",
    "ResultFileError",
    "RunsFailedError",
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


class RunsFailedError(GranularGasError, RuntimeError):
    """Runs of a reproduction failed; the message lists each, the tracebacks are on file."""


class StallError(GranularGasError, RuntimeError):
    """The event-driven run stalled: events pile up at one instant (inelastic collapse)."""


class Interrupted(KeyboardInterrupt):
    """A run, sweep, reproduction or validation was stopped by a signal; nothing is lost.

    A ``KeyboardInterrupt``, not an error: whoever catches it has kept what was finished (a
    checkpoint, the finished result files) and the same call again resumes.

    Parameters
    ----------
    signum : int
        The signal (``signal.SIGINT`` for Ctrl-C).
    checkpoint : path, optional
        Where a single run saved its checkpoint (None: none was asked for).
    """

    def __init__(self, signum: int = signal.SIGINT, checkpoint: object = None):
        self.signum = int(signum)
        self.checkpoint = checkpoint
        super().__init__(self.signal_name)

    @property
    def signal_name(self) -> str:
        try:
            return signal.Signals(self.signum).name
        except ValueError:
            return f"signal {self.signum}"

    @property
    def exit_status(self) -> int:
        """``128 + signum``, the shell's convention (130 for Ctrl-C, 143 for SIGTERM)."""
        return 128 + self.signum
