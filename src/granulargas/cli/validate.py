"""``granulargas validate``: run every physics check and write the validation report."""

from __future__ import annotations

import sys
import time

import click

from granulargas.cli.output import cli_errors, interrupted_exit


@click.command("validate")
@click.option(
    "--quick", is_flag=True, help="Reduced statistics, about a minute on 2 cores (the default)."
)
@click.option("--full", is_flag=True, help="Eight replicas and four times longer runs per check.")
@click.option("--tiny", is_flag=True, hidden=True, help="Test resolution (seconds).")
@click.option(
    "-o",
    "--output",
    "out_dir",
    type=click.Path(file_okay=False),
    required=True,
    help="Directory for VALIDATION.md, validation.json and the figures.",
)
@click.option("--only", multiple=True, help="Run only this check (repeatable).")
@click.option(
    "--seed",
    type=click.IntRange(min=0),
    default=2026,
    show_default=True,
    help="Root seed of every check.",
)
@cli_errors
def validate_command(quick, full, tiny, out_dir, only, seed):
    """Compare the simulations with kinetic theory and exact laws; report every check.

    Finished checks are kept in OUTPUT/checks/: an interrupted run resumes where it stopped.
    Exits with status 1 if any check fails (the report lists it).
    """
    from granulargas.sweep.runner import stop_on_signals
    from granulargas.validation.checks import Settings
    from granulargas.validation.report import run_validation, write_report

    presets = [name for name, on in (("quick", quick), ("full", full), ("tiny", tiny)) if on]
    if len(presets) > 1:
        raise click.UsageError(f"--{' and --'.join(presets)} exclude each other: give one")
    settings = Settings.named(presets[0] if presets else "quick")
    settings = Settings(settings.name, settings.replicas, settings.scale, seed)
    t0 = time.perf_counter()
    try:
        with stop_on_signals():
            outcomes = run_validation(
                out_dir, settings, only or None, log=lambda line: click.echo(line, err=True)
            )
    except KeyboardInterrupt as exc:
        interrupted_exit(exc, f"{out_dir}/checks")
    data = write_report(outcomes, out_dir, settings, time.perf_counter() - t0)
    click.echo(
        f"{data['passed']} of {data['passed'] + data['failed']} checks pass; report: "
        f"{out_dir}/VALIDATION.md"
    )
    if data["failed"]:
        sys.exit(1)
