"""``granulargas meanfield``: run the van Zon & MacKintosh mean-field model and print a summary."""

from __future__ import annotations

import click

from granulargas.cli.output import cli_errors, print_summary


@click.command("meanfield")
@click.option("--n", "n", type=int, default=1000, show_default=True, help="Number of disks.")
@click.option(
    "--eta",
    type=float,
    default=0.8,
    show_default=True,
    help="Coefficient of restitution, in [0, 1].",
)
@click.option(
    "--q",
    type=float,
    default=1.0,
    show_default=True,
    help="Heatings per particle collision, heatings / (2 pair collisions).",
)
@click.option(
    "--kick",
    type=float,
    default=1.0,
    show_default=True,
    help="Standard deviation of each component of a heating kick.",
)
@click.option(
    "--kernel",
    type=click.Choice(["maxwell", "hard-disk"]),
    default="maxwell",
    show_default=True,
    help="Pair selection: uniform (the paper's) or weighted by |v_i - v_j|.",
)
@click.option(
    "--collisions",
    type=int,
    default=None,
    help="Pair collisions in the sampling phase [default: 500 n].",
)
@click.option(
    "--sample-every",
    type=int,
    default=None,
    help="Pair collisions between sampling frames [default: n // 2].",
)
@click.option(
    "--warmup",
    type=int,
    default=None,
    help="Pair collisions before sampling [default: n/2 * max(40, 30 / (1 - eta^2))].",
)
@click.option("--seed", type=int, default=None, help="Random seed [default: fresh entropy].")
@click.option("--json", "as_json", is_flag=True, help="Print the summary as one JSON object.")
@click.option(
    "-o",
    "--output",
    type=click.Path(dir_okay=False),
    default=None,
    help="Write the result to this HDF5 file.",
)
@click.option(
    "--progress/--no-progress",
    default=False,
    show_default=True,
    help="Show a progress bar on stderr.",
)
@cli_errors
def meanfield_command(
    n, eta, q, kick, kernel, collisions, sample_every, warmup, seed, as_json, output, progress
):
    """Mean-field model: velocities only, random pair collisions and random Gaussian kicks.

    Prints q (realised), the centre-of-mass temperature with its batch-means error and the
    prediction, and the shape of the velocity distribution (kurtosis, Sonine a2).
    """
    # Imported here so that `granulargas --help` does not load NumPy and Numba.
    from granulargas.api.meanfield import meanfield

    result = meanfield(
        n=n,
        eta=eta,
        q=q,
        kick=kick,
        kernel=kernel,
        collisions=collisions,
        sample_every=sample_every,
        warmup=warmup,
        seed=seed,
        progress=progress,
    )
    summary = result.summary()
    if output is not None:
        from granulargas.io import save

        summary["output"] = str(save(result, output))
    print_summary(summary, as_json, title="meanfield")
