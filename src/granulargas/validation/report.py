"""Running the checks and writing ``VALIDATION.md``, ``validation.json`` and the figures.

Each finished check is stored at once as ``DIR/checks/<name>.json`` (written atomically), so an
interrupted ``granulargas validate`` loses nothing: run again, and the finished checks are read
back instead of recomputed (unless their settings differ).
"""

from __future__ import annotations

import json
import math
import os
import platform
import time
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np

from granulargas.io.atomic import atomic_write_text
from granulargas.validation.checks import Outcome, Row, Settings, student_t_factor
from granulargas.validation.registry import CHECKS

__all__ = ["run_validation", "write_report"]


def _plain(value):
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


def _write_json(path: Path, data) -> None:
    atomic_write_text(path, json.dumps(_plain(data), indent=1, allow_nan=True))


def _load_cached(path: Path, settings: Settings) -> Outcome | None:
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if data.get("settings") != settings.__dict__:
        return None
    rows = []
    for r in data["rows"]:
        r = dict(r)
        passes = r.pop("passes")
        row = Row(**r)
        if row.passes != passes:  # recomputed from the numbers; a mismatch means a bad file
            return None
        rows.append(row)
    return Outcome(rows, data.get("figure"))


def run_validation(
    out_dir,
    settings: Settings,
    only: Iterable[str] | None = None,
    log: Callable[[str], None] | None = None,
) -> dict[str, Outcome]:
    """Run the checks (or read back those already done with the same settings).

    Parameters
    ----------
    out_dir : path
        Output directory; finished checks go to ``out_dir/checks/<name>.json``.
    settings : Settings
    only : iterable of str, optional
        Names of the checks to run (default: all of :data:`CHECKS`).
    log : callable, optional
        Called with a line of text per check.

    Returns
    -------
    dict of str to Outcome
    """
    names = list(only) if only else list(CHECKS)
    unknown = [n for n in names if n not in CHECKS]
    if unknown:
        from granulargas.errors import ParameterError

        raise ParameterError(
            f"unknown check(s) {', '.join(unknown)}; the checks are {', '.join(CHECKS)}"
        )
    log = log or (lambda line: None)
    cache = Path(out_dir) / "checks"
    cache.mkdir(parents=True, exist_ok=True)
    outcomes = {}
    for name in names:
        path = cache / f"{name}.json"
        cached = _load_cached(path, settings)
        if cached is not None:
            log(f"  kept  {name} ({path})")
            outcomes[name] = cached
            continue
        log(f"  run   {name}")
        t0 = time.perf_counter()
        outcome = CHECKS[name](settings)
        seconds = time.perf_counter() - t0
        _write_json(
            path,
            {
                "settings": settings.__dict__,
                "seconds": seconds,
                "rows": [r.to_dict() for r in outcome.rows],
                "figure": outcome.figure,
            },
        )
        verdict = "all pass" if all(r.passes for r in outcome.rows) else "SOME FAIL"
        log(f"  done  {name} ({seconds:.1f} s, {verdict})")
        outcomes[name] = outcome
    return outcomes


def _fmt(x: float) -> str:
    if not math.isfinite(x):
        return str(x)
    if x == 0:
        return "0"
    if abs(x) < 1e-3 or abs(x) >= 1e5:
        return f"{x:.3e}"
    return f"{x:.5g}"


def _figures(outcomes: dict[str, Outcome], out_dir: Path) -> dict[str, str]:
    from granulargas.figures.common import pyplot, save_figure

    plt = pyplot()
    made = {}
    for name, outcome in outcomes.items():
        fig_data = outcome.figure
        if not fig_data:
            continue
        fig, ax = plt.subplots(figsize=(4.2, 3.2))
        kind = fig_data["kind"]
        if kind == "eos":
            from granulargas.analysis.theory import henderson_compressibility

            phi = np.linspace(0.0, 0.45, 100)
            zh = [henderson_compressibility(float(x)) for x in phi]
            ax.plot(phi, zh, "k-", lw=1, label="Henderson (1975)")
            ax.errorbar(
                fig_data["phi"],
                fig_data["z"],
                yerr=fig_data["z_err"],
                fmt="o",
                mfc="none",
                label="granulargas",
            )
            ax.set(xlabel=r"area fraction $\phi$", ylabel=r"$Z = PA/NT$")
        elif kind == "haff":
            for k, (tau, temp) in enumerate(fig_data["curves"]):
                ax.loglog(
                    np.asarray(tau)[1:],
                    np.asarray(temp)[1:],
                    "-",
                    color="C0",
                    lw=0.6,
                    alpha=0.6,
                    label="granulargas (replicas)" if k == 0 else None,
                )
            tau = np.asarray(fig_data["t_theory"])[1:]
            ax.loglog(
                tau,
                1.0 / (1.0 + tau * fig_data["ref"] / 4.0) ** 2,
                "k--",
                lw=1,
                label="Haff's law, first Sonine",
            )
            ax.set(
                xlabel=r"$t\,\omega_1$ (Enskog rate at $T=1$)",
                ylabel="T",
                title=f"free cooling, eta = {fig_data['eta']}",
            )
        elif kind == "q_scaling":
            x = np.asarray(fig_data["x"])
            ax.errorbar(
                x, fig_data["q"], yerr=fig_data["q_err"], fmt="s", mfc="none", label="granulargas"
            )
            xs = np.geomspace(x.min() * 0.8, x.max() * 1.25, 50)
            ax.loglog(
                xs,
                fig_data["prefactor"] * xs ** fig_data["exponent"],
                "C1-",
                lw=1,
                label=f"fit, slope {fig_data['exponent']:.3f}",
            )
            ax.loglog(xs, fig_data["prefactor"] * xs**-0.5, "k--", lw=1, label="slope -1/2")
            ax.set(xlabel=r"$N\phi$", ylabel="q (per particle)")
        elif kind == "barometric":
            lam = fig_data["temperature"] / fig_data["g"]
            for k, label in enumerate(("dilute", "dense")):
                d = fig_data[label]
                z = np.asarray(d["z"])
                lda = np.asarray(d["lda"])
                ax.errorbar(
                    z,
                    d["n"],
                    yerr=d["n_err"],
                    fmt="os"[k],
                    ms=3,
                    mfc="none",
                    color=f"C{k}",
                    label=f"granulargas, {label}",
                )
                ax.semilogy(z, lda, "k-", lw=0.8, label="Henderson EOS, local" if k == 0 else None)
                # the ideal gas through the first full bin (the first one is half outside)
                ax.semilogy(
                    z,
                    lda[1] * np.exp(-(z - z[1]) / lam),
                    "k:",
                    lw=0.8,
                    label=r"ideal gas $e^{-mgz/T_w}$" if k == 0 else None,
                )
            ax.set(xlabel="height z (disk radii)", ylabel="number density n(z)")
        elif kind == "mixture_eos":
            ax.plot(fig_data["phi"], fig_data["z_ref"], "k-", lw=1, label="SYL (1999)")
            ax.errorbar(
                fig_data["phi"],
                fig_data["z"],
                yerr=fig_data["z_err"],
                fmt="o",
                mfc="none",
                label="granulargas, 1:2 binary mixture",
            )
            ax.set(xlabel=r"area fraction $\phi$", ylabel=r"$Z = PA/NT$")
        elif kind == "xy":
            from granulargas.validation.checks_models import draw_xy

            draw_xy(fig_data, ax)
        else:
            raise ValueError(f"check {name!r}: no drawing for figure kind {kind!r}")
        ax.legend(frameon=False, fontsize=7)
        save_figure(fig, out_dir, f"validation_{name}", dpi=120)
        made[name] = f"validation_{name}.png"
    return made


def write_report(
    outcomes: dict[str, Outcome], out_dir, settings: Settings, wall_seconds: float | None = None
) -> dict:
    """Write ``VALIDATION.md``, ``validation.json`` and the figures; returns the JSON data."""
    from granulargas import __version__

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    figures = _figures(outcomes, out_dir)
    rows = [r for o in outcomes.values() for r in o.rows]
    failed = [r for r in rows if not r.passes]
    data = {
        "version": __version__,
        "settings": settings.__dict__,
        "machine": f"{platform.machine()}, {os.cpu_count()} CPUs, "
        f"Python {platform.python_version()}",
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "wall_time_s": wall_seconds,
        "passed": len(rows) - len(failed),
        "failed": len(failed),
        "checks": [{"group": name, **r.to_dict()} for name, o in outcomes.items() for r in o.rows],
    }
    _write_json(out_dir / "validation.json", data)
    lines = [
        "# Validation",
        "",
        f"`granulargas validate --{settings.name}` (version {__version__}, {data['created']}):"
        f" **{data['passed']} of {len(rows)} checks pass**"
        + (f", {len(failed)} fail: " + ", ".join(f"`{r.check}`" for r in failed) if failed else "")
        + ".",
        "",
        f"Each comparison: our value with its one-sigma error ({settings.replicas} independent "
        "replicas unless the note says otherwise), the reference with its citation, and the "
        "tolerance: the reference's own accuracy plus k standard errors, k the Student-t "
        f"quantile of {settings.replicas - 1} degrees of freedom with the coverage of three "
        f"sigma (k = {student_t_factor(settings.replicas):.2f}; the error bar is itself "
        "estimated from the replicas). Exact laws (conservation) have no statistical error "
        "and a round-off tolerance.",
        "",
        "| check | quantity | reference | ours | error | tolerance | passes | source | note |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        cells = [
            f"`{r.check}`",
            r.quantity,
            _fmt(r.reference),
            _fmt(r.ours),
            _fmt(r.error),
            _fmt(r.tolerance),
            "yes" if r.passes else "**NO**",
            r.citation,
            r.note,
        ]
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    lines.append("")
    for name, png in figures.items():
        doc = (CHECKS[name].__doc__ or name).strip().splitlines()[0]
        lines += [f"### {name}", "", doc, "", f"![{name}]({png})", ""]
    (out_dir / "VALIDATION.md").write_text("\n".join(lines))
    return data
