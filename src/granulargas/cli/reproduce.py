"""``granulargas reproduce``, ``granulargas movie`` and ``granulargas export``.

The lead registers the three commands in :mod:`granulargas.cli.main`::

    from granulargas.cli.reproduce import export_command, movie_command, reproduce_command
    cli.add_command(reproduce_command)
    cli.add_command(movie_command)
    cli.add_command(export_command)
"""

from __future__ import annotations

import time

import click

from granulargas.cli.output import cli_errors, interrupted_exit
from granulargas.errors import ParameterError


@click.command(
    "reproduce", short_help="Re-create every figure of the paper and the reproduction table."
)
@click.option("--quick", is_flag=True, help="Reduced statistics, minutes (the default).")
@click.option("--full", is_flag=True, help="Publication quality: 10^6 samples per curve.")
@click.option("--tiny", is_flag=True, hidden=True, help="Test resolution (seconds).")
@click.option(
    "-o",
    "--output",
    "outdir",
    default="reproduction",
    show_default=True,
    type=click.Path(file_okay=False),
    help="Output directory (runs are cached in DIR/runs and reused).",
)
@click.option(
    "--workers", type=int, default=None, help="Worker processes for the runs. [all CPUs available]"
)
@click.option("--only", default=None, help="Comma-separated subset, e.g. 'fig2,fig4'.")
@click.option("--seed", type=int, default=None, help="Root seed of every run. [2004]")
@click.option(
    "--sensitivity",
    is_flag=True,
    help="Also rerun each disagreeing or narrowly agreeing statement under the "
    "modelling choices the paper leaves open (wall kick, TC time, sampling "
    "ring, fit windows, run length, warm-up, Fig. 5 system): SENSITIVITY.md, "
    "sensitivity.json, sensitivity/*.png.",
)
@click.option("-q", "--quiet", is_flag=True, help="Only print the summary.")
@cli_errors
def reproduce_command(quick, full, tiny, outdir, workers, only, seed, sensitivity, quiet):
    """Re-create Figs. 1-5 of van Zon & MacKintosh (PRL 2004) and the reproduction table.

    Writes fig1.png/.pdf ... fig5.png/.pdf, REPRODUCTION.md, reproduction.json and
    checks.json into the output directory (with --sensitivity also SENSITIVITY.md,
    sensitivity.json and sensitivity/*.png). Interrupted (Ctrl-C, SIGTERM, SIGHUP), it stops
    its workers and keeps the finished runs; the same command again resumes.

    Exit status: 0 done, 2 a bad option, 128 + the signal number when interrupted (130 for
    Ctrl-C).
    """
    from granulargas.figures.common import Settings
    from granulargas.figures.reproduce import reproduce
    from granulargas.sweep.backends import default_workers

    given = [f"--{n}" for n, on in (("quick", quick), ("full", full), ("tiny", tiny)) if on]
    if len(given) > 1:
        raise ParameterError(f"{' and '.join(given)} exclude each other: give one of them")
    settings = Settings.tiny() if tiny else (Settings.full() if full else Settings.quick())
    if seed is not None:
        settings = settings.replace(seed=seed)
    workers = default_workers() if workers is None else workers
    if workers < 1:
        raise ParameterError(f"--workers must be >= 1, got {workers}")
    names = [s for s in only.split(",") if s.strip()] if only else None
    t0 = time.perf_counter()
    log = (lambda line: None) if quiet else click.echo
    try:
        out = reproduce(
            outdir, settings, workers=workers, only=names, log=log, sensitivity=sensitivity
        )
    except KeyboardInterrupt as exc:
        interrupted_exit(exc, outdir)
    rows = out["rows"]
    n_ok = sum(r["agrees"] for r in rows)
    click.echo(f"{n_ok} of {len(rows)} statements agree; see {outdir}/REPRODUCTION.md")
    for r in rows:
        if not r["agrees"]:
            click.echo(f"  disagrees: {r['figure']}: {r['statement']}")
    sens = out.get("sensitivity")
    if sens is not None:
        click.echo(f"sensitivity ({sens['seconds']:.1f} s): see {outdir}/SENSITIVITY.md")
        for sid, text in sens["verdicts"].items():
            click.echo(f"  {sid}: {text}")
    click.echo(
        f"{settings.name} reproduction finished in {time.perf_counter() - t0:.1f} s "
        f"({workers} worker(s))"
    )


@click.command("movie", short_help="Animate the snapshots of a result file (GIF).")
@click.argument("result", type=click.Path(dir_okay=False, exists=True))
@click.option(
    "-o",
    "--output",
    "path",
    required=True,
    type=click.Path(dir_okay=False),
    help="Output file: .gif (Pillow) or .mp4 (needs ffmpeg).",
)
@click.option("--fps", type=float, default=8.0, show_default=True, help="Frames per second.")
@click.option("--dpi", type=int, default=80, show_default=True, help="Frame resolution.")
@cli_errors
def movie_command(result, path, fps, dpi):
    """Animate the snapshots of a result file (e.g. the Fig. 1 run forming a cluster)."""
    from granulargas.figures.movie import write_movie
    from granulargas.io.hdf5 import load

    res = load(result)
    write_movie(res, path, fps=fps, dpi=dpi)
    click.echo(f"wrote {path} ({len(res.snapshots.get('time', []))} frames)")


@click.command("export")
@click.argument("result", type=click.Path(dir_okay=False, exists=True))
@click.option(
    "-o",
    "--output",
    "path",
    required=True,
    type=click.Path(dir_okay=False),
    help="Output file; the extension chooses the format: .gsd (2D GSD: OVITO, "
    "freud, HOOMD) or .xyz (extended XYZ).",
)
@cli_errors
def export_command(result, path):
    """Write the snapshots of a result file as a trajectory: GSD or extended XYZ."""
    from granulargas.io.formats import TRAJECTORY_FORMATS, format_of, save
    from granulargas.io.hdf5 import load
    from granulargas.io.trajectory import frames_of

    format_of(path, TRAJECTORY_FORMATS)
    res = load(result)
    save(res, path)
    click.echo(f"wrote {path} ({frames_of(res)[0].size} frames)")
