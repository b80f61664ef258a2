"""Fig. 2: velocity distributions for uniform and boundary heating, N = 350, phi = 0.02.

Paper: uniform heating eta = 0.8 (circle), 0.1 (square); boundary heating eta = 0.9 (diamond),
0.6 (down-triangle), 0.4 (star). (a) P(v_x / sigma_x), log scale; (b) -ln(-ln P) against
ln(v_x / sigma_x) with a Gaussian as a solid line.

Uniform heating: every disk kicked every dt in the periodic box; dt is calibrated to
q = ``settings.q_uniform`` (120, the value the paper quotes for its uniform-heating run in
Fig. 5) by :mod:`granulargas.figures.calibration`. Boundary heating: circle R = 1, half-normal
inward kicks at the wall, velocities sampled in the ring 0.4 < r <= 0.6 (the paper's ring).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from granulargas.api.params import SimulationParams
from granulargas.figures import calibration
from granulargas.figures.common import (
    MARKERS,
    NBINS,
    SYMBOL_SPACING,
    VMAX_SIGMA,
    Runner,
    Settings,
    edmd_spec,
    gaussian_loglog,
    loglog_points,
    open_symbol,
    pyplot,
    save_figure,
)
from granulargas.figures.stats import curve_stats

NAME = "fig2"
N = 350
PHI = 0.02
#: (label, heating, eta, paper's symbol)
CURVES = (
    ("uniform eta=0.8", "uniform", 0.8, MARKERS["circle"]),
    ("uniform eta=0.1", "uniform", 0.1, MARKERS["square"]),
    ("boundary eta=0.9", "boundary", 0.9, MARKERS["diamond"]),
    ("boundary eta=0.6", "boundary", 0.6, MARKERS["down"]),
    ("boundary eta=0.4", "boundary", 0.4, MARKERS["star"]),
)


#: A second low-velocity fit range (reported beside alpha1, which uses 0.5 <= |c| <= 1.5):
#: the crossover of the boundary-heated curves starts near |c| ~ 1.
CORE_FIT = (0.2, 0.8)


def boundary_params(n: int, phi: float, eta: float, **length) -> SimulationParams:
    """Boundary heating in the circle R = 1 (half-normal kicks, ring 0.4 < r <= 0.6)."""
    return SimulationParams(
        n=n,
        phi=phi,
        eta=eta,
        geometry="circle",
        heating="boundary",
        vmax_sigma=VMAX_SIGMA,
        nbins=NBINS,
        **length,
    )


def boundary_spec(n: int, phi: float, eta: float, settings: Settings, **length):
    """Production spec of a boundary-heating curve (``settings.samples`` unless given)."""
    if not length:
        length = {"samples": settings.samples}
    return edmd_spec(
        boundary_params(n, phi, eta, **length),
        settings,
        label=f"boundary-n{n}-phi{phi:.4g}-eta{eta:g}",
    )


def uniform_systems() -> list[tuple]:
    return [(N, PHI, eta) for _, heating, eta, _ in CURVES if heating == "uniform"]


def planned(settings: Settings) -> list:
    """Runs known before anything has run: the boundary curves and the first pilots."""
    specs = [boundary_spec(N, PHI, eta, settings) for _, h, eta, _ in CURVES if h == "boundary"]
    for n, phi, eta in uniform_systems():
        cal = calibration.Calibration(n, phi, eta, settings.q_uniform)
        dt, t = calibration.initial_guess(n, phi, eta, settings.q_uniform)
        specs.append(
            calibration.pilot_spec(cal, calibration._round(dt), calibration._round(t), settings)
        )
    return specs


def uniform_runs(settings: Settings, runner: Runner) -> dict:
    """Calibrated uniform-heating production runs: ``eta -> (Calibration, Result)``."""
    cals = calibration.calibrate_uniform(uniform_systems(), settings, runner)
    keys = list(cals)
    results = runner.run([calibration.production_spec(cals[k], settings) for k in keys])
    return {k[2]: (cals[k], r) for k, r in zip(keys, results, strict=True)}


@dataclass
class Fig2Data:
    curves: list = field(default_factory=list)  # (label, heating, eta, marker, CurveStats)
    calibrations: dict = field(default_factory=dict)
    checks: dict = field(default_factory=dict)


def compute(settings: Settings, runner: Runner) -> Fig2Data:
    """Run (or load) everything Fig. 2 shows and measure it."""
    runner.prefetch(planned(settings))
    uni = uniform_runs(settings, runner)
    bnd = dict(
        zip(
            [eta for _, h, eta, _ in CURVES if h == "boundary"],
            runner.run(
                [boundary_spec(N, PHI, eta, settings) for _, h, eta, _ in CURVES if h == "boundary"]
            ),
            strict=True,
        )
    )
    data = Fig2Data()
    for label, heating, eta, marker in CURVES:
        if heating == "uniform":
            cal, res = uni[eta]
            data.calibrations[label] = cal.to_dict()
        else:
            res = bnd[eta]
        st = curve_stats(res, extra_fits={"core": CORE_FIT})
        data.curves.append((label, heating, eta, marker, st))
        data.checks[label] = {
            "heating": heating,
            "n": N,
            "phi": PHI,
            "eta": eta,
            **st.values,
            "dt": res.params.get("dt"),
            "collision_rate": res.scalars.get("collision_rate"),
            "tc_events": res.scalars.get("tc_events"),
            "cluster_fraction": _mean_cluster(res),
        }
    data.checks["calibration"] = data.calibrations
    return data


def _mean_cluster(res) -> float:
    cf, sampling = res.series.get("cluster_fraction"), res.series.get("sampling")
    if cf is None or len(cf) == 0:
        return float("nan")
    cf = np.asarray(cf, float)
    if sampling is not None and np.any(sampling == 1):
        cf = cf[np.asarray(sampling) == 1]
    return float(cf.mean())


def plot(data: Fig2Data, outdir, settings: Settings) -> list:
    """Panels (a) P(c) and (b) -ln(-ln P~) as in the paper; PNG and PDF."""
    plt = pyplot()
    fig, (ax_a, ax_b) = plt.subplots(1, 2, figsize=(7.2, 3.2))
    for _label, heating, eta, marker, st in data.curves:
        d = st.dist
        keep = d.counts >= 1
        name = f"{heating}, $\\eta={eta:g}$ (q={st['q']:.3g})"
        open_symbol(ax_a, d.c[keep], d.density[keep], marker, name, ms=3)
        x, y = loglog_points(d, SYMBOL_SPACING)
        open_symbol(ax_b, x, y, marker, name, ms=3)
    g = np.linspace(-6, 6, 200)
    ax_a.plot(g, np.exp(-0.5 * g * g) / np.sqrt(2 * np.pi), "k-", lw=1, label="Gaussian")
    ax_a.set_yscale("log")
    ax_a.set_xlim(-8, 8)
    ax_a.set_ylim(1e-7, 1)
    ax_a.set_xlabel(r"$v_x/\sigma_x$")
    ax_a.set_ylabel(r"$P(v_x/\sigma_x)$")
    ax_a.set_title("(a)", loc="left")
    gaussian_loglog(ax_b, (-2.5, 2.2))
    ax_b.set_xlim(-2.5, 2.2)
    ax_b.set_xlabel(r"$\ln(v_x/\sigma_x)$")
    ax_b.set_ylabel(r"$-\ln\{-\ln[P(v_x/\sigma_x)]\}$")
    ax_b.set_title("(b)", loc="left")
    ax_b.legend(loc="upper right", frameon=False)
    fig.suptitle(f"Fig. 2: N = {N}, $\\phi$ = {PHI} ({settings.name})", fontsize=9)
    fig.tight_layout()
    return save_figure(fig, outdir, NAME, settings.dpi)


def make(settings: Settings, outdir, runner: Runner) -> dict:
    """Compute, plot and return the checks of Fig. 2."""
    data = compute(settings, runner)
    files = plot(data, outdir, settings)
    return {"checks": data.checks, "files": [str(f) for f in files]}
