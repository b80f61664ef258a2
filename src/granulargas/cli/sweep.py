"""``granulargas sweep``: a grid of runs, one result file each, on a laptop or a cluster."""

from __future__ import annotations

import math
import sys

import click

from granulargas.cli.output import cli_errors, fmt_value, interrupted_exit
from granulargas.errors import ParameterError

#: Columns of the table printed at the end (the whole table is DIR/summary.csv).
_SHOWN = ("q", "sigma_x", "a2", "kurtosis", "alpha1", "alpha2", "collision_rate")
_MAX_PRINTED_ROWS = 40


def _print_table(rows: list[dict], grid_keys: list[str]) -> None:
    if not rows:
        return
    if len(rows) > _MAX_PRINTED_ROWS:
        click.echo(f"({len(rows)} rows: see the summary file)")
        return
    cols = [
        "task",
        "status",
        "seed_index",
        *grid_keys,
        *(c for c in _SHOWN if any(r.get(c) is not None for r in rows)),
    ]

    def cell(row, c):
        v = row.get(c)
        if v is None or (isinstance(v, float) and math.isnan(v) and row["status"] != "ok"):
            return "-"
        return fmt_value(v)

    table = [[cell(r, c) for c in cols] for r in rows]
    widths = [max(len(c), *(len(t[i]) for t in table)) for i, c in enumerate(cols)]
    click.echo("  ".join(c.ljust(w) for c, w in zip(cols, widths, strict=True)).rstrip())
    for t in table:
        click.echo("  ".join(v.ljust(w) for v, w in zip(t, widths, strict=True)).rstrip())


def _report_failures(rows: list[dict], grid_keys: list[str]) -> None:
    for r in rows:
        if r["status"] == "failed":
            at = ", ".join(f"{k}={r.get(k)}" for k in grid_keys)
            at = f"{at}, " if at else ""
            click.echo(
                f"failed {r['task']} ({at}seed_index={r['seed_index']}): {r['error']}", err=True
            )


def _grid_keys(rows: list[dict], manifest_grid: dict | None) -> list[str]:
    return [k for k in (manifest_grid or {}) if any(k in r for r in rows)]


def _summary_mode(directory: str) -> None:
    from granulargas.sweep.store import SweepDir
    from granulargas.sweep.table import rebuild_summary

    path, rows = rebuild_summary(directory)
    manifest = SweepDir(directory).read_manifest() or {}
    grid = _grid_keys(rows, manifest.get("spec", {}).get("grid"))
    _print_table(rows, grid)
    counts = {s: sum(r["status"] == s for r in rows) for s in ("ok", "failed", "missing")}
    click.echo(
        f"{len(rows)} runs: {counts['ok']} ok, {counts['failed']} failed, "
        f"{counts['missing']} not run yet -> {path}"
    )
    _report_failures(rows, grid)
    sys.exit(1 if counts["failed"] or counts["missing"] else 0)


@click.command("sweep")
@click.argument("sweep_file", required=False, type=click.Path(dir_okay=False))
@click.option(
    "-o",
    "--output",
    "out_dir",
    type=click.Path(file_okay=False),
    default=None,
    help="Sweep directory: result files, summary.csv, sweep.json.",
)
@click.option(
    "--workers",
    type=int,
    default=None,
    help="Local worker processes (1: run in this process). [cores available]",
)
@click.option(
    "--scheduler",
    default=None,
    metavar="ADDRESS",
    help="Run on an existing Dask scheduler: tcp://HOST:PORT or a scheduler file.",
)
@click.option(
    "--progress/--no-progress",
    default=None,
    help="Progress bar on stderr. [when stderr is a terminal]",
)
@click.option(
    "--retry-failed/--keep-failed",
    default=True,
    help="Run tasks that failed before again, or keep their failure. [retry]",
)
@click.option("--dry-run", is_flag=True, help="Check the sweep and count its tasks; run nothing.")
@click.option(
    "--summary",
    "summary_dir",
    type=click.Path(file_okay=False),
    default=None,
    metavar="DIR",
    help="Rebuild DIR/summary.csv from the result files; run nothing.",
)
@cli_errors
def sweep_command(
    sweep_file, out_dir, workers, scheduler, progress, retry_failed, dry_run, summary_dir
):
    """Run every (parameters, seed) point of SWEEP_FILE, one result file each, into -o DIR.

    SWEEP_FILE is TOML: [fixed] parameters (the names of `granulargas run`'s options),
    [grid] lists or ranges {start, stop, num, log} of the swept ones, and seeds = K,
    root_seed = S (top level or in [sweep], with model = "edmd" | "meanfield"). Running
    the same command again resumes: finished runs are kept, the rest runs.

    Exit status: 0 all runs done, 1 some failed (see DIR/summary.csv and DIR/failed/),
    2 a bad sweep file or option (nothing was run), 128 + the signal number when
    interrupted (130 Ctrl-C, 143 SIGTERM, 129 SIGHUP; the finished runs are kept).
    """
    if summary_dir is not None:
        if sweep_file is not None or out_dir is not None:
            raise ParameterError("--summary DIR takes no sweep file and no -o")
        if dry_run or workers is not None or scheduler is not None:
            raise ParameterError(
                "--summary DIR runs nothing: it takes no --dry-run, --workers or --scheduler"
            )
        _summary_mode(summary_dir)
        return
    if sweep_file is None:
        raise ParameterError("give a sweep file (or --summary DIR)")
    if dry_run:
        from granulargas.sweep import plan_sweep

        plan = plan_sweep(sweep_file, out_dir)
        spec, tasks = plan["spec"], plan["tasks"]
        points = len(tasks) // spec.seeds
        done = f", {len(plan['done'])} already done in {out_dir}" if out_dir else ""
        click.echo(
            f"{sweep_file}: model {spec.model}, {points} grid points x {spec.seeds} "
            f"seeds = {len(tasks)} runs{done}"
        )
        return
    if out_dir is None:
        raise ParameterError("give the sweep directory with -o DIR")
    from granulargas.sweep import run_sweep

    try:
        report = run_sweep(
            sweep_file,
            out_dir,
            workers=workers,
            scheduler=scheduler,
            progress=progress,
            retry_failed=retry_failed,
        )
    except KeyboardInterrupt as exc:
        interrupted_exit(exc, out_dir)
    grid = report.grid
    _print_table(report.rows, grid)
    where = f" on {report.backend}" if report.backend else ""
    click.echo(
        f"{report.planned} runs: {report.succeeded} ok ({report.skipped} already done, "
        f"{report.ran} run now{where}), {len(report.failed)} failed -> "
        f"{report.summary_path}"
    )
    _report_failures([r for r in report.rows if r["task"] in report.failed], grid)
    sys.exit(1 if report.failed else 0)
