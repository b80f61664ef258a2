"""Entry point of the ``granulargas`` command."""

from __future__ import annotations

import click

from granulargas import __version__
from granulargas.cli.meanfield import meanfield_command
from granulargas.cli.output import cli_errors, print_summary
from granulargas.cli.reproduce import export_command, movie_command, reproduce_command
from granulargas.cli.run import run_command
from granulargas.cli.sweep import sweep_command
from granulargas.cli.validate import validate_command


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="granulargas")
def cli():
    """Driven, dissipative granular gases: event-driven simulation and mean-field model."""


@cli.command("analyze")
@click.argument("path", type=click.Path(dir_okay=False))
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
@cli_errors
def analyze_command(path, as_json):
    """Print the summary of a result file (with apparent exponents)."""
    from granulargas.analysis.summary import summarize
    from granulargas.io.hdf5 import load

    print_summary(summarize(load(path)), as_json, title=f"granulargas analyze {path}")


@cli.command("params")
@click.option(
    "--model",
    type=click.Choice(["edmd", "meanfield"]),
    default=None,
    help="Only this model's parameters. [both]",
)
@click.option("--markdown", is_flag=True, help="Print the Markdown table of docs/parameters.md.")
@cli_errors
def params_command(model, markdown):
    """List every parameter: option, default, allowed values, unit, where it applies."""
    from granulargas.cli.params import parameter_tables

    click.echo(parameter_tables(model, markdown), nl=False)


cli.add_command(run_command)
cli.add_command(meanfield_command, "meanfield")
cli.add_command(sweep_command, "sweep")
cli.add_command(reproduce_command, "reproduce")
cli.add_command(movie_command, "movie")
cli.add_command(export_command, "export")
cli.add_command(validate_command, "validate")


def main():
    cli()
