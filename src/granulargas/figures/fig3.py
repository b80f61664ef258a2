"""Fig. 3: boundary heating near the parameters of Rouyer and Menon, with their alpha = 1.52 fit.

Paper: -ln(-ln P) against ln(v_x / sigma_x) for (N, phi, eta) = (350, 0.05, 0.9) (circle),
(500, 0.05, 0.9) (square), (350, 0.05, 0.8) (diamond), (350, 0.25, 0.9) (up-triangle); the solid
lines are Rouyer and Menon's form C exp(-beta c^1.52) over half their fit range, which the paper
says contains about 80 % of their data points; we read that as |c| <= 2.5
(:data:`granulargas.analysis.RM_RANGE`) and fit C and beta to each curve with the exponent
fixed (:func:`granulargas.analysis.fit_rouyer_menon`).

Checks: the Rouyer-Menon fit (chi^2 per degree of freedom with Poisson weights), and the free
apparent exponent over the range the lines cover, ``RM_FIT`` = 1 <= |c| <= 2.5 (below c = 1 the
-ln(-ln P) points are dominated by P(0) and the low-velocity Gaussian core), with jackknife
errors. The paper's claim is that this exponent is about 1.5.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from granulargas.analysis import RM_ALPHA, RM_RANGE, fit_rouyer_menon
from granulargas.figures.common import (
    MARKERS,
    SYMBOL_SPACING,
    Runner,
    Settings,
    gaussian_loglog,
    loglog_points,
    open_symbol,
    pyplot,
    save_figure,
)
from granulargas.figures.fig2 import boundary_spec
from granulargas.figures.stats import curve_stats

NAME = "fig3"
#: (N, phi, eta, paper's symbol)
CURVES = (
    (350, 0.05, 0.9, MARKERS["circle"]),
    (500, 0.05, 0.9, MARKERS["square"]),
    (350, 0.05, 0.8, MARKERS["diamond"]),
    (350, 0.25, 0.9, MARKERS["up"]),
)
#: Range of the free-exponent fit compared with 1.52.
RM_FIT = (1.0, RM_RANGE)


def planned(settings: Settings) -> list:
    return [boundary_spec(n, phi, eta, settings) for n, phi, eta, _ in CURVES]


@dataclass
class Fig3Data:
    curves: list = field(default_factory=list)  # (n, phi, eta, marker, CurveStats, RM fit)
    checks: dict = field(default_factory=dict)


def label(n: int, phi: float, eta: float) -> str:
    return f"N={n} phi={phi:g} eta={eta:g}"


def compute(settings: Settings, runner: Runner) -> Fig3Data:
    """Run (or load) the four boundary-heating curves and fit them."""
    results = runner.run(planned(settings))
    data = Fig3Data()
    for (n, phi, eta, marker), res in zip(CURVES, results, strict=True):
        st = curve_stats(res, extra_fits={"rm_range": RM_FIT})
        rm = fit_rouyer_menon(st.dist)
        data.curves.append((n, phi, eta, marker, st, rm))
        data.checks[label(n, phi, eta)] = {
            "n": n,
            "phi": phi,
            "eta": eta,
            **st.values,
            "rm_beta": rm.beta,
            "rm_beta_err": rm.beta_err,
            "rm_chi2_dof": rm.chi2 / rm.dof if rm.dof > 0 else float("nan"),
            "rm_npoints": rm.npoints,
            "rm_c_max": rm.c_max,
            "rm_alpha": RM_ALPHA,
            "fit_range": list(RM_FIT),
        }
    return data


def plot(data: Fig3Data, outdir, settings: Settings) -> list:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(4.2, 3.4))
    for n, phi, eta, marker, st, rm in data.curves:
        x, y = loglog_points(st.dist, SYMBOL_SPACING)
        name = (
            f"N={n}, $\\phi$={phi:g}, $\\eta$={eta:g}: "
            f"$\\alpha$={st['alpha_rm_range']:.2f}$\\pm${st['alpha_rm_range_err']:.2f}"
        )
        open_symbol(ax, x, y, marker, name, ms=3)
        if rm.ok:
            lx, ly = rm.loglog_line(np.geomspace(0.5, rm.c_max, 60))
            ax.plot(lx, ly, "k-", lw=0.9)
    ax.plot([], [], "k-", lw=0.9, label=f"Rouyer-Menon $\\alpha$ = {RM_ALPHA}")
    gaussian_loglog(ax, (-2.0, 2.0), ls=":", color="0.5")
    ax.set_xlim(-2.0, 2.0)
    ax.set_xlabel(r"$\ln(v_x/\sigma_x)$")
    ax.set_ylabel(r"$-\ln\{-\ln[P(v_x/\sigma_x)]\}$")
    ax.set_ylim(-3.0, 6.0)
    ax.set_title(
        f"Fig. 3: boundary heating ({settings.name}); "
        f"$\\alpha$ fitted over {RM_FIT[0]:g} ≤ |c| ≤ {RM_FIT[1]:g}",
        fontsize=8,
    )
    ax.legend(loc="upper right", frameon=False, fontsize=6.5)
    fig.tight_layout()
    return save_figure(fig, outdir, NAME, settings.dpi)


def make(settings: Settings, outdir, runner: Runner) -> dict:
    """Compute, plot and return the checks of Fig. 3."""
    data = compute(settings, runner)
    files = plot(data, outdir, settings)
    return {"checks": data.checks, "files": [str(f) for f in files]}
