"""``granulargas meanfield``: run the van Zon & MacKintosh mean-field model and print a summary."""

from __future__ import annotations

import click

from granulargas.api.meanfield import MeanFieldParams
from granulargas.api.params import SEED
from granulargas.cli.output import cli_errors, print_summary
from granulargas.cli.params import build_params, check_flags, merge_values, param_options


@click.command("meanfield")
@click.argument("config", required=False, type=click.Path(dir_okay=False))
@param_options(MeanFieldParams.PARAMS.values())
@param_options([SEED])
@click.option(
    "--json", "json", is_flag=True, default=None, help="Print the summary as one JSON object."
)
@click.option(
    "-o",
    "--output",
    type=click.Path(dir_okay=False),
    default=None,
    help="Write the result to this HDF5 file.",
)
@click.option("--progress/--no-progress", default=None, help="Progress bar on stderr. [off]")
@cli_errors
def meanfield_command(config, **options):
    """Mean-field model: velocities only, random pair collisions and random Gaussian kicks.

    Prints q (realised), the centre-of-mass temperature with its batch-means error and the
    prediction, and the shape of the velocity distribution (kurtosis, Sonine a2). CONFIG is an
    optional TOML file whose keys are the names of these options.
    """
    # Imported here so that `granulargas --help` does not load NumPy and Numba.
    from granulargas.api.meanfield import meanfield

    values = merge_values(config, click.get_current_context().command, options)
    check_flags(values, ("json", "progress"))
    params = build_params(MeanFieldParams, values)
    seed = SEED.check(SEED.convert(values.get("seed")))
    result = meanfield(params, seed=seed, progress=bool(values.get("progress", False)))
    summary = result.summary()
    if values.get("output") is not None:
        from granulargas.io import save

        summary["output"] = str(save(result, values["output"]))
    print_summary(summary, bool(values.get("json")), title="meanfield")
