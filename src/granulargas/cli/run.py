"""``granulargas run``: one event-driven simulation."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from granulargas.api.declare import Param
from granulargas.api.params import SEED, SimulationParams
from granulargas.cli.output import cli_errors, interrupted_exit, print_summary
from granulargas.cli.params import build_params, check_flags, merge_values, param_options

CHECKPOINT_EVERY = Param(
    "checkpoint_every",
    "float",
    300.0,
    "Wall-clock seconds between checkpoints.",
    lo=0.0,
    lo_open=True,
    unit="s",
)


@click.command("run")
@click.argument("config", required=False, type=click.Path(dir_okay=False))
@param_options(SimulationParams.PARAMS.values())
@param_options([SEED, CHECKPOINT_EVERY])
@click.option(
    "-o",
    "--output",
    type=click.Path(dir_okay=False),
    default=None,
    help="Write the result here; the extension chooses the format: .h5/.hdf5 "
    "(result file), .gsd (2D GSD trajectory of the snapshots), .xyz.",
)
@click.option(
    "--trajectory",
    type=click.Path(dir_okay=False),
    default=None,
    help="Also write the snapshots as a trajectory (.gsd or .xyz) here.",
)
@click.option(
    "--checkpoint",
    type=click.Path(dir_okay=False),
    default=None,
    help="Checkpoint file, written periodically and on Ctrl-C/SIGTERM "
    "[OUTPUT.ckpt when -o is given; removed after success].",
)
@click.option("--resume", is_flag=True, default=None, help="Continue from --checkpoint.")
@click.option("--progress/--no-progress", default=None, help="Progress bar on stderr.")
@click.option("--json", "json", is_flag=True, default=None, help="Print JSON.")
@cli_errors
def run_command(config, **options):
    """Run one event-driven simulation and print its summary.

    CONFIG is an optional TOML file whose keys are the names of these options ('-' or '_');
    options given on the command line override it. `granulargas params` lists the parameters.
    """
    from granulargas.analysis.summary import summarize
    from granulargas.errors import Interrupted
    from granulargas.io.formats import TRAJECTORY_FORMATS, format_of, save
    from granulargas.io.run import simulate

    values = merge_values(config, click.get_current_context().command, options)
    p = build_params(SimulationParams, values)
    seed = SEED.check(SEED.convert(values.get("seed")))
    every = CHECKPOINT_EVERY.check(CHECKPOINT_EVERY.convert(values.get("checkpoint_every", 300.0)))
    check_flags(values, ("resume", "progress", "json"))
    trajectory = values.get("trajectory")
    if trajectory is not None:  # refused before the run, not after it
        format_of(trajectory, TRAJECTORY_FORMATS)
    resume = bool(values.get("resume", False))
    checkpoint = values.get("checkpoint")
    auto_checkpoint = checkpoint is None and values.get("output") is not None
    if auto_checkpoint:  # so that an interrupted run with -o FILE loses nothing either
        checkpoint = str(values["output"]) + ".ckpt"
    if resume and checkpoint is None:
        raise click.UsageError("--resume needs --checkpoint FILE (or -o FILE)")
    progress = values.get("progress")
    if progress is None:
        progress = sys.stderr.isatty()
    try:
        result = simulate(
            p,
            seed,
            progress=progress,
            checkpoint=checkpoint,
            resume=resume,
            checkpoint_every=every,
            output=values.get("output"),
        )
    except Interrupted as exc:
        where = (
            f"checkpoint saved to {exc.checkpoint} (continue with --resume)"
            if exc.checkpoint
            else "no --checkpoint or -o given: nothing saved"
        )
        interrupted_exit(exc, message=where)
    if auto_checkpoint and checkpoint is not None:
        Path(checkpoint).unlink(missing_ok=True)
    summary = summarize(result)
    if trajectory is not None:
        summary["trajectory"] = str(save(result, trajectory))
    if values.get("output"):
        summary["output"] = str(Path(values["output"]))
    print_summary(summary, bool(values.get("json")), title="granulargas run")
