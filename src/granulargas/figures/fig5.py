"""Fig. 5: simulation against the mean-field model at q = 120, 0.08, 0.012 (eta = 0.8).

Paper: -ln(-ln P) against ln(v_x / sigma_x); symbols are simulations at q = 120 (circle), 0.08
(square), 0.012 (diamond), lines the model at the same q (solid, dotted, dashed).

Which simulations:

* q = 120: uniform heating (the Fig. 2 run, N = 350, phi = 0.02, dt calibrated). Boundary
  heating cannot reach q >> 1 at any practical size: q ~ 0.32 (N phi)^(-1/2) would need
  N phi ~ 1e-5, i.e. essentially no collisions at all.
* q = 0.08 and 0.012: boundary heating (circle R = 1, as in the experiments the paper
  addresses), N = ``N_BOUNDARY``. The paper does not say which (N, phi) it used. The
  (N phi)^(-1/2) law overestimates q once the gas clusters (N phi >~ 10), so phi is chosen by
  measurement: starting from the Fig. 4 inset runs at this N, phi is interpolated in ln q
  against ln phi, a short pilot measures q there, and this repeats (at most ``MAX_PILOTS``
  times) until q is within ``PHI_TOL`` of the target. The production run then measures its own
  q, and the model is run at exactly that per-particle q.

The model is :func:`granulargas.api.meanfield.meanfield` with the paper's rule (uniform random
pairs, random impact parameter: ``kernel="maxwell"``), ``settings.n_model`` particles, Gaussian
kicks, ``settings.replicas`` independent replicas merged (jackknife errors over them).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from granulargas.analysis import collapse_measure
from granulargas.api.meanfield import MeanFieldParams, maxwell_a2
from granulargas.figures import fig2, fig4
from granulargas.figures.common import (
    MARKERS,
    NBINS,
    SYMBOL_SPACING,
    VMAX_SIGMA,
    Runner,
    Settings,
    gaussian_loglog,
    loglog_points,
    meanfield_spec,
    open_symbol,
    pyplot,
    save_figure,
)
from granulargas.figures.stats import curve_stats, max_z_threshold

NAME = "fig5"
ETA = 0.8
Q_PAPER = (120.0, 0.08, 0.012)
N_BOUNDARY = 400
PHI_TOL = 0.10
MAX_PILOTS = 4
SYMBOLS = (MARKERS["circle"], MARKERS["square"], MARKERS["diamond"])
LINES = ("-", ":", "--")


def planned(settings: Settings) -> list:
    return [fig4.inset_spec(N_BOUNDARY, phi, settings) for phi in fig4.inset_phis(settings)]


def _interpolate_phi(points: list, q_target: float) -> float:
    """phi at which ln q, linear in ln phi between the bracketing points, reaches q_target."""
    pts = sorted(points)
    phis = np.array([p for p, _ in pts])
    qs = np.array([q for _, q in pts])
    lp, lq, lt = np.log(phis), np.log(qs), math.log(q_target)
    for i in range(len(pts) - 1):
        a, b = lq[i], lq[i + 1]
        if (a - lt) * (b - lt) <= 0 and a != b:
            x = lp[i] + (lt - a) * (lp[i + 1] - lp[i]) / (b - a)
            return float(f"{math.exp(x):.3g}")
    # Outside the measured range: extrapolate from the point nearest the target with the local
    # slope of its neighbour (or the dilute -1/2 law if that slope is not negative).
    k = int(np.argmin(np.abs(lq - lt)))
    m = k + 1 if k + 1 < len(pts) else k - 1
    slope = (lq[m] - lq[k]) / (lp[m] - lp[k]) if m >= 0 and lp[m] != lp[k] else -0.5
    if not slope < 0:
        slope = -0.5
    x = lp[k] + (lt - lq[k]) / slope
    return float(f"{min(math.exp(x), 0.6):.3g}")


def choose_phi(q_target: float, settings: Settings, runner: Runner, n: int = N_BOUNDARY) -> dict:
    """Pick phi at N = ``n`` for a boundary-heated gas with q near ``q_target``."""
    grid = runner.run([fig4.inset_spec(n, phi, settings) for phi in fig4.inset_phis(settings)])
    known = [(r.params["phi"], r.scalars["q"]) for r in grid]
    pilots = []
    phi = _interpolate_phi(known, q_target)
    for _ in range(MAX_PILOTS):
        r = runner.run(fig4.inset_spec(n, phi, settings))
        q = r.scalars["q"]
        pilots.append({"phi": phi, "q": q})
        known.append((phi, q))
        if abs(q / q_target - 1.0) <= PHI_TOL:
            break
        new = _interpolate_phi(known, q_target)
        if new == phi:
            break
        phi = new
    return {"n": n, "phi": phi, "pilots": pilots, "q_target": q_target}


def model_spec(q: float, settings: Settings):
    """Mean-field curve at per-particle q: ``settings.model_samples`` samples in all."""
    collisions = max(1, settings.model_samples // (2 * settings.replicas))
    p = MeanFieldParams(
        n=settings.n_model,
        eta=ETA,
        q=float(f"{q:.4g}"),
        kernel="maxwell",
        collisions=collisions,
        nbins=NBINS,
        vmax_sigma=VMAX_SIGMA,
    )
    return meanfield_spec(p, settings)


@dataclass
class Fig5Data:
    rows: list = field(default_factory=list)  # (q_paper, sim CurveStats, model CurveStats, info)
    checks: dict = field(default_factory=dict)


def compute(settings: Settings, runner: Runner, n_boundary: int = N_BOUNDARY) -> Fig5Data:
    """Run (or load) the three simulations and the three model curves.

    ``n_boundary`` is the N of the boundary-heated systems (the sensitivity study varies it).
    """
    runner.prefetch(planned(settings))
    cal, uni = fig2.uniform_runs(settings, runner)[ETA]
    sims = [
        (
            uni,
            {
                "heating": "uniform",
                "n": uni.params["n"],
                "phi": uni.params["phi"],
                "dt": cal.dt,
                "why": "q >> 1 needs uniform heating",
            },
        )
    ]
    choices = [choose_phi(q, settings, runner, n_boundary) for q in Q_PAPER[1:]]
    bnd = runner.run([fig2.boundary_spec(c["n"], c["phi"], ETA, settings) for c in choices])
    for c, r in zip(choices, bnd, strict=True):
        sims.append(
            (
                r,
                {
                    "heating": "boundary",
                    "n": c["n"],
                    "phi": c["phi"],
                    "pilots": c["pilots"],
                    "why": "boundary heating as in the experiments; (N, phi) by measured q",
                },
            )
        )
    sim_stats = [curve_stats(r) for r, _ in sims]
    models = runner.run([model_spec(st["q"], settings) for st in sim_stats])
    data = Fig5Data()
    for q_paper, (_res, info), st, mres in zip(Q_PAPER, sims, sim_stats, models, strict=True):
        mst = curve_stats(mres)
        info["q_model"] = mres.params["q"]
        cm = collapse_measure([st.dist, mst.dist], c_range=(0.5, 3.0))
        data.rows.append((q_paper, st, mst, info))
        data.checks[f"q={q_paper:g}"] = {
            "q_paper": q_paper,
            "simulation": {**info, **st.values},
            "model": {
                **mst.values,
                "n": mres.params["n"],
                "kernel": mres.params["kernel"],
                "q_input": mres.params["q"],
                "a2_theory": maxwell_a2(ETA, mres.params["q"]),
                "replicas": mres.params.get("replicas"),
            },
            "collapse_max_significance": cm.max_significance,
            "collapse_max_difference": cm.max_difference,
            "collapse_npoints": cm.npoints,
            "collapse_threshold": max_z_threshold(cm.npoints),
        }
    return data


def plot(data: Fig5Data, outdir, settings: Settings) -> list:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(4.4, 3.6))
    for (_q, st, mst, info), marker, ls in zip(data.rows, SYMBOLS, LINES, strict=True):
        x, y = loglog_points(st.dist, SYMBOL_SPACING)
        open_symbol(
            ax,
            x,
            y,
            marker,
            f"simulation q={st['q']:.3g} ({info['heating']}, N={info['n']}, "
            f"$\\phi$={info['phi']:g})",
            ms=3,
        )
        mx, my = loglog_points(mst.dist, SYMBOL_SPACING / 2)
        ax.plot(mx, my, color="k", ls=ls, lw=1.1, zorder=3, label=f"model q={info['q_model']:.4g}")
    gaussian_loglog(ax, (-2.5, 2.2), color="0.6", lw=0.8)
    ax.set_xlim(-2.5, 2.2)
    ax.set_xlabel(r"$\ln(v_x/\sigma_x)$")
    ax.set_ylabel(r"$-\ln\{-\ln[P(v_x/\sigma_x)]\}$")
    ax.set_title(
        f"Fig. 5: simulation vs mean-field model, $\\eta$ = {ETA} ({settings.name})", fontsize=8
    )
    ax.legend(loc="upper right", frameon=False, fontsize=6)
    fig.tight_layout()
    return save_figure(fig, outdir, NAME, settings.dpi)


def make(settings: Settings, outdir, runner: Runner) -> dict:
    """Compute, plot and return the checks of Fig. 5."""
    data = compute(settings, runner)
    files = plot(data, outdir, settings)
    return {"checks": data.checks, "files": [str(f) for f in files]}
