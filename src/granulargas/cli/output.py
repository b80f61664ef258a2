"""How the CLI prints summaries and errors."""

from __future__ import annotations

import functools
import json
import math
import sys

import click

from granulargas.errors import GranularGasError


def fmt_value(value) -> str:
    """A number as the CLI's tables print it."""
    if isinstance(value, float):
        if math.isnan(value) or math.isinf(value):
            return str(value)
        if value != 0 and (abs(value) < 1e-3 or abs(value) >= 1e6):
            return f"{value:.6e}"
        return f"{value:.6g}"
    return str(value)


def print_summary(summary: dict, as_json: bool, title: str = "summary") -> None:
    """Print ``summary`` as one JSON object on stdout, or as an aligned two-column table."""
    if as_json:
        click.echo(json.dumps(summary, allow_nan=True, sort_keys=False))
        return
    rows = []
    for key, value in summary.items():
        if isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            # a table of records (a mixture's species): one row per field of each record
            rows += [(f"{key}[{k}].{f}", x) for k, rec in enumerate(value) for f, x in rec.items()]
        else:
            rows.append((key, value))
    width = max((len(k) for k, _ in rows), default=0)
    click.echo(title)
    for key, value in rows:
        click.echo(f"  {key:<{width}}  {fmt_value(value)}")


def cli_errors(func):
    """Print the errors a user causes as one line and exit with status 2.

    Those are the project's own exceptions (:class:`~granulargas.errors.GranularGasError`: bad
    parameters, a run this machine cannot do, an unreadable or unwritable file, a stalled run).
    Anything else is a bug and propagates with its traceback (exit status 1).
    """

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        try:
            return func(*args, **kwargs)
        except GranularGasError as exc:
            _user_error(exc)

    return wrapper


def _user_error(exc: BaseException) -> None:
    click.echo(f"error: {exc}", err=True)
    sys.exit(2)


def interrupted_exit(exc: BaseException, directory=None, *, message: str | None = None) -> None:
    """One line on stderr saying what was kept and how to resume; exit 128 + the signal.

    Give the ``directory`` that keeps the finished work (runs, checks), or a ``message`` of
    its own (e.g. where a checkpoint went).
    """
    from granulargas.errors import Interrupted

    if not isinstance(exc, Interrupted):
        exc = Interrupted()
    if message is None:
        message = f"finished work is kept in {directory}; run the same command again to resume"
    click.echo(f"interrupted ({exc.signal_name}): {message}", err=True)
    sys.exit(exc.exit_status)
