"""``granulargas run``: one event-driven simulation."""

from __future__ import annotations

import sys
import tomllib
from pathlib import Path

import click

from granulargas.cli.output import cli_errors, print_summary

# CLI option name -> SimulationParams field, for the options that map one to one.
_PARAM_OPTIONS = (
    "n", "phi", "eta", "geometry", "heating", "dt", "kick", "fraction", "wall_kick", "tc",
    "temperature", "collisions", "collisions_per_disk", "time", "samples", "sample_dt",
    "nbins", "vmax_sigma", "vmax", "profile_bins", "snapshots", "box_radius",
)
_RUN_OPTIONS = ("seed", "output", "checkpoint", "checkpoint_every", "resume", "progress", "json",
                "warmup", "ring")


def read_config(path: str) -> dict:
    """Parameters from a TOML file (keys as the CLI's long options, '-' or '_')."""
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise ValueError(f"config file {path}: {exc}") from exc
    data = {k.replace("-", "_"): v for k, v in data.items()}
    unknown = set(data) - set(_PARAM_OPTIONS) - set(_RUN_OPTIONS)
    if unknown:
        raise ValueError(f"config file {path}: unknown key(s): {', '.join(sorted(unknown))}")
    return data


def parse_ring(value) -> tuple[float, float]:
    if isinstance(value, list | tuple):
        parts = list(value)
    else:
        parts = str(value).replace(":", ",").split(",")
    try:
        r_in, r_out = (float(x) for x in parts)
    except (TypeError, ValueError):
        raise ValueError(f"ring must be 'R_IN,R_OUT', got {value!r}") from None
    return r_in, r_out


def parse_warmup(value):
    if value is None or value == "auto":
        return "auto"
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ValueError(f"warmup must be 'auto' or a simulated time >= 0, got {value!r}") from None


@click.command("run")
@click.argument("config", required=False, type=click.Path(dir_okay=False))
@click.option("--geometry", type=click.Choice(["periodic", "circle"]), default=None,
              help="Periodic square box or circle of radius 1. [periodic]")
@click.option("--heating", type=click.Choice(["none", "uniform", "boundary"]), default=None,
              help="Energy input. [none]")
@click.option("--n", type=int, default=None, help="Number of disks. [350]")
@click.option("--phi", type=float, default=None, help="Area fraction. [0.05]")
@click.option("--eta", type=float, default=None, help="Coefficient of restitution. [1.0]")
@click.option("--dt", type=float, default=None, help="Time between uniform-heating steps.")
@click.option("--kick", type=float, default=None,
              help="Kick: std per component (uniform) or inward scale (boundary). [1.0]")
@click.option("--fraction", type=float, default=None,
              help="Fraction of disks kicked per uniform-heating step. [1.0]")
@click.option("--wall-kick", type=click.Choice(["halfnormal", "fixed"]), default=None,
              help="Distribution of the inward wall kick. [halfnormal]")
@click.option("--ring", default=None, help="Sampling ring 'R_IN,R_OUT' (boundary). [0.4,0.6]")
@click.option("--tc", type=float, default=None,
              help="TC-model time (0 = off). [1e-5 initial mean free times]")
@click.option("--temperature", type=float, default=None, help="Initial temperature. [1.0]")
@click.option("--warmup", default=None, help="'auto' or a simulated time. [auto]")
@click.option("--collisions", type=int, default=None, help="Pair collisions to sample.")
@click.option("--collisions-per-disk", type=float, default=None,
              help="Collisions per disk to sample. [100]")
@click.option("--time", type=float, default=None, help="Simulated time to sample.")
@click.option("--samples", type=int, default=None, help="Velocity samples to collect.")
@click.option("--sample-dt", type=float, default=None, help="Time between sampling instants.")
@click.option("--nbins", type=int, default=None, help="Velocity-histogram bins. [480]")
@click.option("--vmax-sigma", type=float, default=None, help="Histogram half-range / sigma.")
@click.option("--vmax", type=float, default=None,
              help="Histogram half-range in velocity units (same vmax: runs merge exactly).")
@click.option("--profile-bins", type=int, default=None, help="Radial profile bins. [20]")
@click.option("--snapshots", type=int, default=None, help="Snapshots to keep. [1]")
@click.option("--box-radius", type=float, default=None, help="Circle radius R. [1]")
@click.option("--seed", type=int, default=None, help="Root seed (default: random, recorded).")
@click.option("-o", "--output", type=click.Path(dir_okay=False), default=None,
              help="Write the result file (HDF5) here.")
@click.option("--checkpoint", type=click.Path(dir_okay=False), default=None,
              help="Checkpoint file, written periodically and on Ctrl-C/SIGTERM "
                   "[OUTPUT.ckpt when -o is given; removed after success].")
@click.option("--checkpoint-every", type=float, default=None,
              help="Seconds of wall time between checkpoints. [300]")
@click.option("--resume", is_flag=True, default=None, help="Continue from --checkpoint.")
@click.option("--progress/--no-progress", default=None, help="Progress bar on stderr.")
@click.option("--json", "as_json", is_flag=True, default=False, help="Print JSON.")
@cli_errors
def run_command(config, as_json, **options):
    """Run one event-driven simulation and print its summary.

    CONFIG is an optional TOML file with the same parameters as the options (which override it).
    """
    from granulargas.analysis.summary import summarize
    from granulargas.api.params import SimulationParams
    from granulargas.api.simulate import Interrupted
    from granulargas.io.run import simulate

    values = read_config(config) if config else {}
    if values.pop("json", False):
        as_json = True
    values.update({k: v for k, v in options.items() if v is not None})
    values.setdefault("n", 350)
    values.setdefault("phi", 0.05)
    params = {k: values[k] for k in _PARAM_OPTIONS if k in values}
    if "ring" in values:
        params["ring"] = parse_ring(values["ring"])
    params["warmup"] = parse_warmup(values.get("warmup"))
    p = SimulationParams(**params)
    resume = bool(values.get("resume", False))
    checkpoint = values.get("checkpoint")
    auto_checkpoint = checkpoint is None and values.get("output") is not None
    if auto_checkpoint:  # so that an interrupted run with -o FILE loses nothing either
        checkpoint = str(values["output"]) + ".ckpt"
    if resume and checkpoint is None:
        raise ValueError("--resume needs --checkpoint FILE (or -o FILE)")
    progress = values.get("progress")
    if progress is None:
        progress = sys.stderr.isatty()
    try:
        result = simulate(p, values.get("seed"), progress=progress,
                          checkpoint=checkpoint, resume=resume,
                          checkpoint_every=float(values.get("checkpoint_every", 300.0)),
                          output=values.get("output"))
    except Interrupted as exc:
        where = f"; checkpoint saved to {exc.checkpoint} (continue with --resume)" \
            if exc.checkpoint else " (no --checkpoint given: nothing saved)"
        click.echo(f"interrupted{where}", err=True)
        sys.exit(130)
    if auto_checkpoint:
        Path(checkpoint).unlink(missing_ok=True)
    summary = summarize(result)
    if values.get("output"):
        summary["output"] = str(Path(values["output"]))
    print_summary(summary, as_json, title="granulargas run")
