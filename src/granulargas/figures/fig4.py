"""Fig. 4: distributions at equal q collapse; q against N phi (inset). Boundary heating, eta = 0.8.

Paper panels (N, phi): (A) q = 1.3: (100, 1e-3) circle, (200, 5e-4) square, (800, 1.25e-4)
diamond; (B) q = 0.13: (100, 0.08), (200, 0.04), (400, 0.02); (C) q = 0.013: (100, 0.4),
(200, 0.2), (400, 0.1). Inset: q for N = 800 (circle), 400 (square), 200 (diamond), 100 (star)
at several phi, with a power-law fit. The caption says "(N phi)^{1/2}"; the text's mean-field
argument gives q ~ (N phi)^(-1/2), which is what the fit means. We plot the inset against
N phi (rather than phi) so that all N fall on one line, and draw it as a fourth panel.

q is measured in each run as wall kicks / (2 pair collisions) (heatings per collision of a
typical disk). The panels use ``settings.samples`` samples per curve; the inset runs (a grid of
``settings.inset_phis`` log-spaced area fractions per N over ``settings.inset_range``) only need
q and are short (``settings.q_collisions_per_disk``). The inset fit uses every boundary run of
this figure (grid and panels), unweighted in ln q, so its error reflects the scatter about the
power law (the statistical errors of q, about 1 %, are far smaller than the deviations).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from granulargas.analysis import VelocityDistribution, collapse_measure, fit_power_law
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
from granulargas.figures.stats import MIN_COUNT, curve_stats, max_z_threshold

NAME = "fig4"
ETA = 0.8
#: panel -> (paper's q, [(N, phi), ...]) with the paper's symbols circle, square, diamond
PANELS = {
    "A": (1.3, [(100, 1e-3), (200, 5e-4), (800, 1.25e-4)]),
    "B": (0.13, [(100, 0.08), (200, 0.04), (400, 0.02)]),
    "C": (0.013, [(100, 0.4), (200, 0.2), (400, 0.1)]),
}
PANEL_MARKERS = (MARKERS["circle"], MARKERS["square"], MARKERS["diamond"])
INSET_N = {
    800: MARKERS["circle"],
    400: MARKERS["square"],
    200: MARKERS["diamond"],
    100: MARKERS["star"],
}
#: Range of |c| over which curves of one panel are compared (the analysis layer's default).
COLLAPSE_RANGE = (0.5, 3.0)
#: N phi up to which the mean-field argument (no clustering) is fitted separately.
DILUTE_NPHI = 10.0


def inset_phis(settings: Settings) -> np.ndarray:
    lo, hi = settings.inset_range
    return np.array([float(f"{x:.3g}") for x in np.geomspace(lo, hi, settings.inset_phis)])


def inset_spec(n: int, phi: float, settings: Settings):
    """A short run that measures q at (N, phi) (eta = 0.8)."""
    return boundary_spec(n, phi, ETA, settings, collisions_per_disk=settings.q_collisions_per_disk)


def inset_specs(settings: Settings) -> list:
    return [inset_spec(n, phi, settings) for n in INSET_N for phi in inset_phis(settings)]


def panel_specs(settings: Settings) -> dict:
    return {
        k: [boundary_spec(n, phi, ETA, settings) for n, phi in runs]
        for k, (_, runs) in PANELS.items()
    }


def planned(settings: Settings) -> list:
    specs = [s for v in panel_specs(settings).values() for s in v]
    return specs + inset_specs(settings)


@dataclass
class Fig4Data:
    panels: dict = field(default_factory=dict)  # k -> [(n, phi, marker, CurveStats)]
    inset: list = field(default_factory=list)  # (n, phi, q, q_err)
    fit: Any = None  # PowerLawFit of the inset (None until computed)
    fit_dilute: Any = None
    checks: dict = field(default_factory=dict)


def compute(settings: Settings, runner: Runner) -> Fig4Data:
    """Run (or load) the panels and the inset; measure q, the collapse and the power law."""
    runner.prefetch(planned(settings))
    data = Fig4Data()
    pspecs = panel_specs(settings)
    for key, (q_paper, runs) in PANELS.items():
        results = runner.run(pspecs[key])
        curves = []
        for (n, phi), marker, res in zip(runs, PANEL_MARKERS, results, strict=True):
            st = curve_stats(res)
            curves.append((n, phi, marker, st))
            data.inset.append((n, phi, st["q"], st["q_err"]))
        data.panels[key] = curves
        cm = collapse_measure([c[3].dist for c in curves], c_range=COLLAPSE_RANGE)
        raw = collapse_measure(
            [VelocityDistribution(MIN_COUNT).compute(r.histogram) for r in results],
            c_range=COLLAPSE_RANGE,
        )
        qs = np.array([c[3]["q"] for c in curves])
        data.checks[f"panel {key}"] = {
            "q_paper": q_paper,
            "runs": [
                {
                    "n": n,
                    "phi": phi,
                    "q": st["q"],
                    "q_err": st["q_err"],
                    "alpha1": st["alpha1"],
                    "alpha1_err": st["alpha1_err"],
                    "alpha2": st["alpha2"],
                    "alpha2_err": st["alpha2_err"],
                    "kurtosis": st["kurtosis"],
                    "kurtosis_err": st["kurtosis_err"],
                    "samples": st["samples"],
                    "inefficiency": st.get("inefficiency"),
                }
                for n, phi, _, st in curves
            ],
            "q_mean": float(qs.mean()),
            "q_min": float(qs.min()),
            "q_max": float(qs.max()),
            "q_spread": float(qs.max() / qs.min()),
            "collapse_max_significance": cm.max_significance,
            "collapse_max_significance_poisson": raw.max_significance,
            "collapse_max_difference": cm.max_difference,
            "collapse_c_at_max": cm.c_at_max,
            "collapse_chi2_per_point": cm.chi2 / cm.npoints if cm.npoints else float("nan"),
            "collapse_npoints": cm.npoints,
            "collapse_threshold": max_z_threshold(cm.npoints),
            "collapse_range": list(COLLAPSE_RANGE),
        }
    grid = runner.run(inset_specs(settings))
    pairs = [(n, phi) for n in INSET_N for phi in inset_phis(settings)]
    for (n, phi), res in zip(pairs, grid, strict=True):
        st = curve_stats(res)
        data.inset.append((n, phi, st["q"], st["q_err"]))
    nphi = np.array([n * phi for n, phi, _, _ in data.inset])
    q = np.array([x[2] for x in data.inset])
    data.fit = fit_power_law(nphi, q)
    dilute = nphi <= DILUTE_NPHI
    data.fit_dilute = fit_power_law(nphi[dilute], q[dilute])
    f, fd = data.fit, data.fit_dilute
    data.checks["inset"] = {
        "points": [
            {"n": n, "phi": phi, "n_phi": n * phi, "q": qq, "q_err": e}
            for n, phi, qq, e in data.inset
        ],
        "exponent": f.exponent,
        "exponent_err": f.exponent_err,
        "prefactor": f.prefactor,
        "prefactor_err": f.prefactor_err,
        "npoints": f.npoints,
        "dilute_max_n_phi": DILUTE_NPHI,
        "dilute_exponent": fd.exponent,
        "dilute_exponent_err": fd.exponent_err,
        "dilute_prefactor": fd.prefactor,
        "dilute_npoints": fd.npoints,
        # q = A (N phi)^(-1/2) with the exponent fixed, fitted (in ln q) to the dilute points
        "half_law_prefactor": float(
            np.exp(np.mean(np.log(q[dilute]) + 0.5 * np.log(nphi[dilute])))
        ),
    }
    return data


def plot(data: Fig4Data, outdir, settings: Settings) -> list:
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(7.2, 6.0))
    for ax, (key, curves) in zip(axes.flat, data.panels.items(), strict=False):
        q_paper = PANELS[key][0]
        for n, phi, marker, st in curves:
            x, y = loglog_points(st.dist, SYMBOL_SPACING)
            open_symbol(ax, x, y, marker, f"N={n}, $\\phi$={phi:g} (q={st['q']:.3g})", ms=3)
        gaussian_loglog(ax, (-2.5, 2.0))
        ax.set_xlim(-2.5, 2.0)
        c = data.checks[f"panel {key}"]
        ax.set_title(
            f"({key}) paper q = {q_paper:g}; ours {c['q_min']:.3g}-{c['q_max']:.3g}; "
            f"max |z| = {c['collapse_max_significance']:.1f}",
            fontsize=8,
            loc="left",
        )
        ax.set_xlabel(r"$\ln(v_x/\sigma_x)$")
        ax.set_ylabel(r"$-\ln\{-\ln[P(v_x/\sigma_x)]\}$")
        ax.legend(loc="upper right", frameon=False, fontsize=6.5)
    ax = axes.flat[3]
    for n, marker in INSET_N.items():
        pts = [(a * b, qq, e) for a, b, qq, e in data.inset if a == n]
        if pts:
            x, y, e = (np.array(v) for v in zip(*pts, strict=True))
            ax.errorbar(
                x,
                y,
                yerr=np.nan_to_num(e),
                ls="none",
                marker=marker,
                ms=4,
                mfc="k" if marker == "*" else "none",
                mec="k",
                ecolor="k",
                label=f"N={n}",
            )
    f = data.fit
    if f.ok:
        xs = np.geomspace(
            min(x[0] * x[1] for x in data.inset), max(x[0] * x[1] for x in data.inset), 50
        )
        ax.plot(
            xs,
            f(xs),
            "k-",
            lw=1,
            label=f"fit $q \\propto (N\\phi)^{{{f.exponent:.2f}\\pm{f.exponent_err:.2f}}}$",
        )
        a = data.checks["inset"]["half_law_prefactor"]
        ax.plot(
            xs,
            a * xs**-0.5,
            "k:",
            lw=1,
            label=f"${a:.2f}\\,(N\\phi)^{{-1/2}}$ ($N\\phi \\leq {DILUTE_NPHI:g}$)",
        )
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"$N\phi$")
    ax.set_ylabel(r"$q$")
    ax.set_title("Inset: heating-dissipation ratio q", fontsize=8, loc="left")
    ax.legend(loc="lower left", frameon=False, fontsize=6.5)
    fig.suptitle(f"Fig. 4: boundary heating, $\\eta$ = {ETA} ({settings.name})", fontsize=9)
    fig.tight_layout()
    return save_figure(fig, outdir, NAME, settings.dpi)


def make(settings: Settings, outdir, runner: Runner) -> dict:
    """Compute, plot and return the checks of Fig. 4."""
    data = compute(settings, runner)
    files = plot(data, outdir, settings)
    return {"checks": data.checks, "files": [str(f) for f in files]}
