"""Re-create every figure of the paper and write the reproduction table.

:func:`reproduce` is what ``granulargas reproduce`` runs: it starts all runs that the figures
know in advance at once (so that every worker is busy from the start), then makes the figures
in order (each computes the runs that depend on earlier ones: calibration pilots, the Fig. 5
choice of phi), and writes ``fig1.png/.pdf`` ... ``fig5.png/.pdf``, ``checks.json`` (every
number the figures measured), ``reproduction.json`` and ``REPRODUCTION.md`` into the output
directory. Runs are cached in ``DIR/runs``; a second call with the same settings only re-plots.
SIGINT, SIGTERM and SIGHUP stop it cleanly (workers stopped, finished runs kept):
:class:`granulargas.sweep.runner.Interrupted` is raised, and the same call again resumes.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path

from granulargas import __version__
from granulargas.errors import ParameterError
from granulargas.figures import fig1, fig2, fig3, fig4, fig5, table
from granulargas.figures.common import Runner, Settings
from granulargas.figures.table import _clean
from granulargas.sweep.runner import stop_on_signals
from granulargas.sweep.store import atomic_write_text

FIGURES = {"fig1": fig1, "fig2": fig2, "fig3": fig3, "fig4": fig4, "fig5": fig5}


def _notes(checks: dict, settings: Settings) -> list[str]:
    notes = [
        f"Settings ({settings.name}): {settings.samples:,} velocity samples per EDMD curve, "
        f"{settings.model_samples:,} per model curve ({settings.replicas} replicas of "
        f"{settings.n_model} particles), {settings.batches} batches per run for the jackknife, "
        f"seed {settings.seed}.",
        "q is per particle: heatings / (2 pair collisions); the paper's H/C of the model is "
        "2q. Boundary heating: circle R = 1, elastic wall plus a half-normal inward kick, "
        "velocities sampled in the ring 0.4 < r ≤ 0.6.",
    ]
    cal = checks.get("fig2", {}).get("calibration", {})
    for label, c in cal.items():
        pilots = "; ".join(f"dt = {p['dt']:.4g} → q = {p['q']:.4g}" for p in c["pilots"])
        q = checks["fig2"][label]["q"]
        notes.append(
            f"Uniform heating {label.split()[-1]} (N = {c['n']}, φ = {c['phi']:g}): "
            f"the paper gives neither dt nor the kick; with kick = 1 (only q = "
            f"1/(collision rate · dt) matters) dt was calibrated to q = "
            f"{c['q_target']:g} by pilots ({pilots}); production dt = {c['dt']:.5g}, "
            f"realised q = {q:.4g}."
        )
    for key, row in checks.get("fig5", {}).items():
        s = row["simulation"]
        extra = ""
        if s.get("pilots"):
            extra = (
                " φ chosen from pilots "
                + ", ".join(f"φ = {p['phi']:g} → q = {p['q']:.3g}" for p in s["pilots"])
                + "."
            )
        notes.append(
            f"Fig. 5 {key}: {s['heating']} heating, N = {s['n']}, φ = {s['phi']:g}, "
            f"measured q = {s['q']:.4g} ({s['why']}).{extra} Model: meanfield(n = "
            f"{row['model']['n']}, eta = 0.8, q = {row['model']['q_input']:g}, "
            f"kernel = '{row['model']['kernel']}')."
        )
    f4 = checks.get("fig4", {})
    if "panel C" in f4:
        notes.append(
            "Fig. 4 C: at N φ = 40 the gas clusters and q is no longer a function of "
            "N φ alone (see the q values of its three runs); the collapse fails "
            "accordingly."
        )
    return notes


def _previous_checks(outdir: Path, settings: Settings, names: list) -> dict:
    """Checks of the figures not made this time, from an earlier ``checks.json`` in ``outdir``.

    Only taken when that file was written with the same settings, so that ``--only fig5`` after
    a full reproduction updates Fig. 5's rows and keeps the others.
    """
    path = outdir / "checks.json"
    if not path.exists():
        return {}
    try:
        old = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    if old.get("settings") != _clean(settings.to_dict()):
        return {}
    return {k: _nan(v) for k, v in old.get("checks", {}).items() if k not in names and k in FIGURES}


def _nan(x):
    """Undo :func:`_clean`: None (a NaN in strict JSON) back to NaN, recursively."""
    if x is None:
        return float("nan")
    if isinstance(x, dict):
        return {k: _nan(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_nan(v) for v in x]
    return x


def reproduce(
    outdir,
    settings: Settings | None = None,
    workers: int = 1,
    only=None,
    log: Callable[[str], None] | None = None,
    sensitivity: bool | dict = False,
) -> dict:
    """Make the figures and the reproduction table in ``outdir``.

    Parameters
    ----------
    outdir : path
        Output directory (created).
    settings : Settings, optional
        Statistics; default :meth:`Settings.quick`.
    workers : int
        Worker processes for the runs.
    only : iterable of str, optional
        Subset of ``"fig1"`` ... ``"fig5"``.
    log : callable, optional
        Receives progress lines.
    sensitivity : bool or dict
        Also rerun the disagreeing and narrowly agreeing statements under the modelling
        choices the paper leaves open (:func:`granulargas.figures.sensitivity.run`, on the
        same runner), writing ``SENSITIVITY.md``, ``sensitivity.json`` and
        ``sensitivity/*.png``; a dict gives its keyword arguments (``statements``,
        ``groups``). The reproduction's own outputs do not change, except for a link to
        ``SENSITIVITY.md`` in the notes of ``REPRODUCTION.md``.

    Returns
    -------
    dict
        ``checks`` (per figure), ``rows`` (the table), ``files``, ``seconds``, and with
        ``sensitivity`` its output under ``"sensitivity"``.

    Raises
    ------
    granulargas.sweep.runner.Interrupted
        On SIGINT, SIGTERM or SIGHUP, after the workers were stopped; every finished run is
        kept in ``outdir/runs``.
    """
    with stop_on_signals():
        return _reproduce(outdir, settings, workers, only, log, sensitivity)


def _reproduce(outdir, settings, workers, only, log, sensitivity=False) -> dict:
    settings = settings or Settings.quick()
    log = log or (lambda line: None)
    names = list(FIGURES) if not only else [n.strip() for n in only]
    unknown = [n for n in names if n not in FIGURES]
    if unknown:
        raise ParameterError(
            f"unknown figure(s) {', '.join(unknown)}; choose from {', '.join(FIGURES)}"
        )
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    checks, files = {}, []
    with Runner(outdir, workers=workers, log=log) as runner:
        planned = [s for n in names for s in FIGURES[n].planned(settings)]
        log(f"starting {len(planned)} planned runs on {workers} worker(s)")
        runner.prefetch(planned)
        for n in names:
            log(f"{n}:")
            out = FIGURES[n].make(settings, outdir, runner)
            checks[n] = out["checks"]
            files += out["files"]
        computed = len(runner.computed)
        cached = runner.loaded - computed
        computed_runs = list(runner.computed)
        seconds = time.perf_counter() - t0
        merged = {**_previous_checks(outdir, settings, names), **checks}
        sens = None
        if sensitivity:
            from granulargas.figures import sensitivity as sensitivity_study

            kw = sensitivity if isinstance(sensitivity, dict) else {}
            sens = sensitivity_study.run(settings, outdir, runner, merged, log=log, **kw)
            files += sens["files"]
    rows = table.build({n: merged[n] for n in FIGURES if n in merged})
    atomic_write_text(
        outdir / "checks.json",
        json.dumps(
            _clean(
                {
                    "settings": settings.to_dict(),
                    "seconds": seconds,
                    "computed_runs": [{"label": k, "seconds": s} for k, s in computed_runs],
                    "checks": merged,
                }
            ),
            indent=1,
            ensure_ascii=False,
        )
        + "\n",
    )
    header = {
        "mode": settings.name,
        "seconds": seconds,
        "workers": workers,
        "computed": computed,
        "cached": max(cached, 0),
        "version": __version__,
    }
    notes = _notes(merged, settings)
    if (outdir / "SENSITIVITY.md").exists():
        notes.append(
            "Which modelling choices the paper leaves open move each disagreement "
            "(wall kick, collapse remedy, sampling ring, fit windows, run length, "
            "warm-up, Fig. 5 system): [SENSITIVITY.md](SENSITIVITY.md)."
        )
    files += [str(p) for p in table.write(rows, outdir, header, notes)]
    out = {"checks": checks, "rows": rows, "files": files, "seconds": seconds}
    if sens is not None:
        out["sensitivity"] = sens
    return out
