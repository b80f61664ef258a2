"""Validation checks of the restitution laws and of the particle models' cooling states.

Same conventions as :mod:`granulargas.validation.checks`: each check runs the code at the
statistics of a :class:`~granulargas.validation.checks.Settings` and returns rows comparing with
an exact result or an established theory; errors come from independent replicas (seeds
``settings.seeds()``), the tolerance is the stated accuracy of the reference plus the
Student-t factor of the replicas (:func:`~granulargas.validation.checks.student_t_factor`)
times the error. Figures use the generic ``{"kind": "xy", ...}`` format drawn by :func:`draw_xy`.

- ``viscoelastic_table``: the contact ODE's expansion against Schwager & Pöschel's C1, C2, and
  the kernels' table against the ODE;
- ``viscoelastic_bookkeeping``: engine collisions one by one against eps(delta g_n^(1/5)) and
  (1 - eps^2) g_n^2 / 4;
- ``rough_cooling_meanfield``: T_rot / T of rough disks in free cooling, mean-field model,
  against the exact second-moment closure (Maxwell kernel) and Huthmann-Zippelius (hard disks);
- ``mixture_cooling_meanfield``: T_1 / T_2 of binary mixtures against Garzó & Dufty;
- ``viscoelastic_cooling_meanfield``: the t^(-5/3) law;
- ``rough_cooling_engine``, ``mixture_cooling_engine``, ``viscoelastic_cooling_engine``: the
  same in the event-driven engine.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from granulargas.analysis import theory
from granulargas.validation.checks import Outcome, Row, Settings, _compare

__all__ = ["CHECKS", "draw_xy"]

SP98 = "T. Schwager and T. Pöschel, PRE 57, 650 (1998)"
BSHP96 = "N. V. Brilliantov et al., PRE 53, 5382 (1996); contact ODE"
HZ = (
    "M. Huthmann and A. Zippelius, PRE 56, R6275 (1997); S. Luding et al., PRE 58, 3416 "
    "(1998): Gaussian theory, d = 2"
)
MAXWELL_CLOSURE = "second-moment closure of the Maxwell kernel (exact), theory.rough_hcs"
GD99 = "V. Garzó and J. W. Dufty, PRE 60, 5706 (1999), d = 2, zeroth Sonine order"
VISCO_GAUSS = (
    "Schwager & Pöschel (1998) t^(-5/3); Gaussian cooling with the exact eps(g_n) "
    "(theory.viscoelastic_temperature)"
)
#: Accuracy allowed for the Gaussian (Huthmann-Zippelius) ratio against hard-disk dynamics:
#: spin-velocity correlations of the cooling state lower T_rot/T by up to 7 % (measured with
#: the mean-field hard-disk kernel at eta = 0.9, beta = 0), an assumption of this check.
HZ_ACCURACY = 0.10
#: Accuracy of Garzó-Dufty's zeroth Sonine order for the temperature ratio (assumed, 2 %; we
#: measure < 1 % with the mean-field hard-disk kernel at eta = 0.8).
GD_ACCURACY = 0.02
#: Accuracy of the Gaussian viscoelastic cooling law (a2 corrections; measured 1-3 %).
VISCO_ACCURACY = 0.03
BETAS = (-0.5, 0.0, 0.5, 1.0)
ETA_ROUGH = 0.9
#: Mixtures of the cooling checks: (fraction, radius, mass) records.
MIXTURES = (
    ((0.5, 1.0, 1.0), (0.5, 1.0, 4.0)),
    ((0.5, 1.0, 1.0), (0.5, 2.0, 1.0)),
    ((0.3, 1.0, 1.0), (0.7, 1.5, 2.0)),
)
ETA_MIX = 0.8
#: Restitution per species pair (eta_species) of the unequal-restitution checks: two species
#: alike but for their restitution, so that the ratio T_1 / T_2 != 1 comes from it alone
ETA_PAIRS = ((0.9, 0.75), (0.75, 0.6))
MIX_ALIKE = ((0.5, 1.0, 1.0), (0.5, 1.0, 1.0))


def draw_xy(fig_data: dict, ax) -> None:
    """Draw a ``{"kind": "xy"}`` figure: ``series`` of x, y (optional yerr), label, style."""
    for s in fig_data["series"]:
        x, y = np.asarray(s["x"]), np.asarray(s["y"])
        style = s.get("style", "o")
        if s.get("yerr") is not None:
            ax.errorbar(x, y, yerr=s["yerr"], fmt=style, mfc="none", label=s.get("label"))
        else:
            ax.plot(x, y, style, lw=1, label=s.get("label"))
    if fig_data.get("log"):
        ax.set_xscale("log")
        ax.set_yscale("log")
    ax.set(xlabel=fig_data.get("xlabel", ""), ylabel=fig_data.get("ylabel", ""))
    if fig_data.get("title"):
        ax.set_title(fig_data["title"], fontsize=8)


# -- viscoelastic restitution ----------------------------------------------------------------
def check_viscoelastic_table(settings: Settings) -> Outcome:
    """C1 and C2 from the contact ODE, and the kernels' table against the ODE (exact rows)."""
    from granulargas._core import restitution as R
    from granulargas.api.restitution import viscoelastic_table

    xs = np.linspace(0.001, 0.02, 20)
    c = np.polyfit(xs, R.contact_eps(xs) - 1.0, 7)[::-1]
    c1, c2 = -float(c[1]), float(c[2])
    exact_c1 = math.sqrt(math.pi) * math.gamma(0.6) / (2**0.2 * 5**0.4 * math.gamma(2.1))
    rng = np.random.default_rng(settings.seed)
    xt = np.concatenate([rng.uniform(0, R.XMAX, 400), rng.uniform(R.XMAX, 200.0, 50)])
    err = float(
        np.max(
            np.abs(R.eps_table_many(xt, viscoelastic_table(), R.XMAX, R.K, R.D) - R.contact_eps(xt))
        )
    )
    fit_err = 1e-8  # the degree-7 fit's error on the coefficients (ODE error 1e-14 / x^2)
    note = "fit of eps(x) - 1 on 0.001 <= x <= 0.02 (degree 7); quoted values cut after 5 decimals"
    rows = [
        Row(
            "viscoelastic_c1",
            "C1 (slope of eps at x = 0)",
            exact_c1,
            SP98 + ": closed form",
            c1,
            fit_err,
            5 * fit_err,
            note,
        ),
        Row(
            "viscoelastic_c1_quoted",
            "C1, 5 decimals",
            R.C1,
            SP98,
            math.floor(c1 * 1e5) / 1e5,
            0.0,
            1e-12,
            note,
        ),
        Row(
            "viscoelastic_c2_quoted",
            "C2, 5 decimals",
            R.C2,
            SP98,
            math.floor(c2 * 1e5) / 1e5,
            0.0,
            1e-12,
            note + "; end of contact at u = 0 (force = 0 gives 0.8135)",
        ),
        Row(
            "viscoelastic_table",
            "max |eps table - eps ODE|, 0 <= x <= 200",
            0.0,
            BSHP96,
            err,
            0.0,
            R.TABLE_ERROR_BOUND,
            "450 random x; Chebyshev table to x = 12, A / x^5 beyond",
        ),
    ]
    x = np.linspace(0.0, 3.0, 61)
    series = [
        {"x": x.tolist(), "y": R.contact_eps(x).tolist(), "label": "contact ODE", "style": "k-"},
        {
            "x": x.tolist(),
            "y": (1 - R.C1 * x + R.C2 * x * x).tolist(),
            "label": "1 - C1 x + C2 x^2",
            "style": "C1--",
        },
    ]
    fig = {"kind": "xy", "series": series, "xlabel": "x = delta g_n^(1/5)", "ylabel": "eps"}
    return Outcome(rows, fig)


def check_viscoelastic_bookkeeping(settings: Settings) -> Outcome:
    """Engine, restitution='viscoelastic': every collision against the ODE's eps, exactly."""
    from granulargas._core import layout as L
    from granulargas._core import restitution as R
    from granulargas.api.engine import Engine
    from granulargas.api.params import SimulationParams

    delta = 0.4
    p = SimulationParams(n=40, phi=0.3, restitution="viscoelastic", delta=delta)
    e = Engine.create(p, np.random.default_rng(settings.seed))
    e.fpar[L.F_TC] = 0.0
    ke0 = e.kinetic_energy(com_frame=False)
    g, after, lost, sums = [], [], [], []
    for _ in range(max(50, round(200 * settings.scale))):
        v0 = e.vel.copy()
        d0 = e.acc[L.A_DISSIPATED]
        e.enable_trace(1)
        e.run_until()
        _, _kind, i, j = e.trace[0]
        i, j = int(i), int(j)
        d = e.positions()[i] - e.positions()[j]
        d -= p.length * np.round(d / p.length)
        nrm = d / np.linalg.norm(d)
        g.append(-float(np.dot(v0[i] - v0[j], nrm)))
        after.append(float(np.dot(e.vel[i] - e.vel[j], nrm)))
        lost.append(e.acc[L.A_DISSIPATED] - d0)
        sums.append(e.acc[L.A_DISSIPATED])
    g_a = np.array(g)
    eps = R.contact_eps(delta * g_a**0.2)
    dev_e = float(np.max(np.abs(np.array(after) - eps * g_a) / g_a))
    # each loss is read as the change of the dissipation sum D, known only to the spacing of
    # the floats near D (subtracted), and the engine's eps comes from the table, within its
    # tested bound 1e-12 of the ODE's: the loss may differ by 2 eps 1e-12 g_n^2 / 4
    slack = np.abs(np.array(lost) - 0.25 * (1 - eps**2) * g_a**2) - np.spacing(np.array(sums))
    dev_l = float(np.max(np.maximum(slack, 0.0) / (0.25 * g_a**2)))
    balance = abs(ke0 - e.kinetic_energy(com_frame=False) - e.acc[L.A_DISSIPATED]) / ke0
    rows = [
        Row(
            "viscoelastic_eps",
            "max |g_n' / g_n - eps(delta g_n^(1/5))| per collision",
            0.0,
            BSHP96,
            dev_e,
            0.0,
            1e-9,
            f"{len(g)} collisions, eps from the ODE, not the table",
        ),
        Row(
            "viscoelastic_loss",
            "max (|loss - (1 - eps^2) g_n^2 / 4| - ulp(D)) / (g_n^2 / 4) per collision",
            0.0,
            "energy of eq. (1)",
            dev_l,
            0.0,
            2e-12 + 1e-15,
            "D: the dissipation sum the loss is read from; 2e-12: the table's bound on eps",
        ),
        Row(
            "viscoelastic_energy_balance",
            "|KE_0 - KE - dissipated| / KE_0",
            0.0,
            "energy conservation",
            float(balance),
            0.0,
            1e-11,
            "round-off",
        ),
    ]
    return Outcome(rows)


# -- mean-field cooling states ----------------------------------------------------------------
def _mf_rough_ratio(kernel: str, beta: float, seed: int, n: int, per_particle: int) -> float:
    from granulargas.api.meanfield import meanfield

    r = meanfield(
        n=n,
        eta=ETA_ROUGH,
        q=0.0,
        beta=beta,
        kernel=kernel,
        collisions=per_particle * n // 2,
        sample_every=n // 2,
        initial_temperature=1.0,
        seed=seed,
    )
    ratio = 2.0 * r.series["rotational_energy"] / r.series["kinetic_energy"]
    return float(ratio[per_particle // 2 :].mean())  # the second half: stationary


def check_rough_cooling_meanfield(settings: Settings) -> Outcome:
    """Rough disks in free cooling, mean-field model: T_rot / T at eta = 0.9 for four beta."""
    n = max(1000, round(4000 * settings.scale))
    per = 100
    rows = []
    curves: dict[str, list] = {"maxwell": [], "hard-disk": []}
    for kernel in ("maxwell", "hard-disk"):
        for beta in BETAS:
            vals = [_mf_rough_ratio(kernel, beta, s, n, per) for s in settings.seeds()]
            ref = theory.rough_hcs(ETA_ROUGH, beta, kernel=kernel)["ratio"]
            exact = kernel == "maxwell"
            rows.append(
                _compare(
                    f"rough_ratio_mf_{kernel}_beta{beta:g}",
                    f"T_rot / T, free cooling, eta = 0.9, beta = {beta:g}, {kernel} kernel",
                    ref,
                    MAXWELL_CLOSURE if exact else HZ,
                    vals,
                    (2e-3 if exact else HZ_ACCURACY) * ref,
                    f"N = {n}, mean over collisions {per // 2}-{per} per particle; "
                    + ("1/N corrections 0.2 %" if exact else "10 % for the Gaussian theory"),
                )
            )
            curves[kernel].append((beta, rows[-1].ours, rows[-1].error))
    # from beta = -0.6: towards the smooth limit (-1) rotation decouples and the ratio
    # diverges, which would squash the measured points into the axis
    b = np.linspace(-0.6, 1.0, 60)
    series = []
    for kernel, style in (("maxwell", "C0"), ("hard-disk", "C1")):
        pts = np.array(curves[kernel])
        series.append(
            {
                "x": pts[:, 0].tolist(),
                "y": pts[:, 1].tolist(),
                "yerr": pts[:, 2].tolist(),
                "label": f"mean-field, {kernel}",
                "style": style + "o",
            }
        )
        series.append(
            {
                "x": b.tolist(),
                "y": [theory.rough_hcs(ETA_ROUGH, x, kernel=kernel)["ratio"] for x in b],
                "label": f"theory, {kernel}",
                "style": style + "-",
            }
        )
    fig = {
        "kind": "xy",
        "series": series,
        "xlabel": "beta",
        "ylabel": "T_rot / T",
        "title": "rough disks, free cooling, eta = 0.9",
    }
    return Outcome(rows, fig)


def _species_ratio(e_s: np.ndarray, counts) -> np.ndarray:
    return (e_s[:, 0] / counts[0]) / (e_s[:, 1] / counts[1])


def check_mixture_cooling_meanfield(settings: Settings) -> Outcome:
    """Binary mixtures in free cooling, mean-field hard-disk kernel: T_1 / T_2 vs Garzó-Dufty."""
    from granulargas.api.meanfield import meanfield

    n = max(1000, round(4000 * settings.scale))
    per = 60
    rows = []
    for k, mix in enumerate(MIXTURES):
        vals = []
        for seed in settings.seeds():
            r = meanfield(
                n=n,
                eta=ETA_MIX,
                q=0.0,
                species=mix,
                kernel="hard-disk",
                collisions=per * n // 2,
                sample_every=n // 2,
                seed=seed,
            )
            counts = [row["n"] for row in r.scalars["species"]]
            ratio = _species_ratio(r.series["species_kinetic_energy"], counts)
            vals.append(float(ratio[per // 3 :].mean()))
        x, rad, m = zip(*mix, strict=True)
        ref = theory.garzo_dufty_temperature_ratio(x, m, rad, ETA_MIX)
        rows.append(
            _compare(
                f"mixture_ratio_mf_{k}",
                f"T_1 / T_2, free cooling, eta = 0.8, species {mix}",
                ref,
                GD99,
                vals,
                GD_ACCURACY * ref,
                f"N = {n}, hard-disk kernel, mean over collisions {per // 3}-{per} per particle; "
                "2 % for the zeroth Sonine order",
            )
        )
    return Outcome(rows)


def check_eta_species_cooling_meanfield(settings: Settings) -> Outcome:
    """Two species alike but for their restitution (eta_species), mean-field hard-disk kernel,
    free cooling: T_1 / T_2 vs Garzó-Dufty with the matrix."""
    from granulargas.api.meanfield import meanfield

    n = max(1000, round(4000 * settings.scale))
    per = 60
    vals = []
    for seed in settings.seeds():
        r = meanfield(
            n=n,
            q=0.0,
            species=MIX_ALIKE,
            eta_species=ETA_PAIRS,
            kernel="hard-disk",
            collisions=per * n // 2,
            sample_every=n // 2,
            seed=seed,
        )
        counts = [row["n"] for row in r.scalars["species"]]
        ratio = _species_ratio(r.series["species_kinetic_energy"], counts)
        vals.append(float(ratio[per // 3 :].mean()))
    x, rad, m = zip(*MIX_ALIKE, strict=True)
    ref = theory.garzo_dufty_temperature_ratio(x, m, rad, ETA_PAIRS)
    row = _compare(
        "eta_species_ratio_mf",
        f"T_1 / T_2, free cooling, eta_species = {ETA_PAIRS}, equal disks",
        ref,
        GD99,
        vals,
        GD_ACCURACY * ref,
        f"N = {n}, hard-disk kernel, mean over collisions {per // 3}-{per} per particle; "
        "2 % for the zeroth Sonine order",
    )
    return Outcome([row])


def check_viscoelastic_cooling_meanfield(settings: Settings) -> Outcome:
    """Viscoelastic free cooling, mean-field hard-disk kernel: T ~ t^(-5/3) at late times."""
    from granulargas.api.meanfield import meanfield

    n, delta = max(1000, round(4000 * settings.scale)), 0.1
    per = 400
    omega0 = math.sqrt(math.pi)  # collision rate per particle at T = 1 in the model's time unit
    slopes, amps, curve = [], [], None
    for seed in settings.seeds():
        r = meanfield(
            n=n,
            q=0.0,
            restitution="viscoelastic",
            delta=delta,
            kernel="hard-disk",
            collisions=per * n // 2,
            sample_every=2 * n,
            initial_temperature=1.0,
            seed=seed,
        )
        t = r.series["time"]
        temp = r.series["kinetic_energy"] / n
        late = slice(len(t) // 2, None)
        slopes.append(float(np.polyfit(np.log(t[late]), np.log(temp[late]), 1)[0]))
        gauss = theory.viscoelastic_temperature(t, delta, omega0)
        amps.append(float(np.mean(temp[late] / gauss[late])))
        curve = (t, temp, gauss)
    assert curve is not None
    t, temp, gauss = curve
    late = slice(len(t) // 2, None)
    local = float(np.polyfit(np.log(t[late]), np.log(gauss[late]), 1)[0])
    rows = [
        _compare(
            "viscoelastic_slope_mf",
            "late-time d ln T / d ln t, delta = 0.1 (mean-field, hard-disk kernel)",
            -5.0 / 3.0,
            SP98,
            slopes,
            abs(local + 5.0 / 3.0) + 0.005,
            f"second half of {per} collisions per particle, N = {n}; the Gaussian theory's own "
            f"slope over the window is {local:.4f} (the approach to -5/3 is slow, ~T^(1/10)), "
            "plus 0.005 for a2",
        ),
        _compare(
            "viscoelastic_amplitude_mf",
            "T / T_Gaussian(t) over the late half (mean-field)",
            1.0,
            VISCO_GAUSS,
            amps,
            VISCO_ACCURACY,
            "3 % for the Gaussian approximation (a2)",
        ),
    ]
    sel = slice(1, None)
    fig = {
        "kind": "xy",
        "log": True,
        "xlabel": "t (model units)",
        "ylabel": "T",
        "title": f"viscoelastic free cooling, delta = {delta}",
        "series": [
            {"x": t[sel].tolist(), "y": temp[sel].tolist(), "label": "mean-field", "style": "C0-"},
            {
                "x": t[sel].tolist(),
                "y": gauss[sel].tolist(),
                "label": "Gaussian theory",
                "style": "k--",
            },
            {
                "x": t[sel].tolist(),
                "y": theory.viscoelastic_late_temperature(t[sel], delta, omega0).tolist(),
                "label": "first order, t^(-5/3)",
                "style": "C1:",
            },
        ],
    }
    return Outcome(rows, fig)


# -- the engine's cooling states --------------------------------------------------------------
#: Engine cooling runs: dilute and small enough (L about 14 mean free paths) that the cooling
#: state stays homogeneous for the run (the shearing instability needs larger systems).
ENGINE_N = 1000
ENGINE_PHI = 0.02


def check_rough_cooling_engine(settings: Settings) -> Outcome:
    """Rough disks in free cooling, engine: T_rot / T at eta = 0.9 for four beta vs HZ."""
    import granulargas as gg

    per = 60
    rows = []
    for beta in BETAS:
        vals = []
        for seed in settings.seeds():
            p = gg.SimulationParams(
                n=ENGINE_N,
                phi=ENGINE_PHI,
                eta=ETA_ROUGH,
                beta=beta,
                warmup=0.0,
                collisions_per_disk=per,
                snapshots=30,
            )
            r = gg.simulate(p, seed=seed)
            v = np.asarray(r.snapshots["velocities"])
            w = np.asarray(r.snapshots["omega"])
            half = v.shape[0] // 2
            t_tr = np.array([0.5 * np.mean(np.sum((x - x.mean(axis=0)) ** 2, axis=1)) for x in v])
            t_rot = p.inertia * np.mean(w * w, axis=1)  # I = kappa m r^2, m = r = 1
            vals.append(float(np.mean(t_rot[half:] / t_tr[half:])))
        ref = theory.rough_hcs(ETA_ROUGH, beta)["ratio"]
        rows.append(
            _compare(
                f"rough_ratio_engine_beta{beta:g}",
                f"T_rot / T, free cooling, eta = 0.9, beta = {beta:g} (engine)",
                ref,
                HZ,
                vals,
                HZ_ACCURACY * ref,
                f"N = {ENGINE_N}, phi = {ENGINE_PHI}, snapshots over collisions {per // 2}-{per} "
                "per disk; 10 % for the Gaussian theory",
            )
        )
    return Outcome(rows)


def check_mixture_cooling_engine(settings: Settings) -> Outcome:
    """Binary mixture in free cooling, engine: T_1 / T_2 vs Garzó-Dufty (Enskog chi_ij)."""
    import granulargas as gg
    from granulargas.validation.checks_particles import syl_contact_value

    per = 40
    rows = []
    for k, mix in enumerate(MIXTURES[:2]):
        vals = []
        for seed in settings.seeds():
            p = gg.SimulationParams(
                n=ENGINE_N,
                phi=ENGINE_PHI,
                eta=ETA_MIX,
                species=mix,
                warmup=0.0,
                collisions_per_disk=per,
                snapshots=20,
            )
            r = gg.simulate(p, seed=seed)
            sp = np.asarray(r.state["species"])
            m = np.asarray(p.species_masses)[sp]
            ratios = []
            for v in np.asarray(r.snapshots["velocities"])[10:]:
                u = v - (m[:, None] * v).sum(axis=0) / m.sum()
                e = 0.5 * m * np.sum(u * u, axis=1)
                ratios.append(e[sp == 0].mean() / e[sp == 1].mean())
            vals.append(float(np.mean(ratios)))
        x, _rad, masses = zip(*mix, strict=True)
        radii = p.species_radii
        chi = syl_contact_value(ENGINE_PHI, x, 2.0 * np.asarray(radii))
        ref = theory.garzo_dufty_temperature_ratio(x, masses, radii, ETA_MIX, chi=chi)
        rows.append(
            _compare(
                f"mixture_ratio_engine_{k}",
                f"T_1 / T_2, free cooling, eta = 0.8, species {mix} (engine)",
                ref,
                GD99 + "; SYL contact values",
                vals,
                GD_ACCURACY * ref,
                f"N = {ENGINE_N}, phi = {ENGINE_PHI}, snapshots over collisions {per // 2}-{per} "
                "per disk; 2 % for the zeroth Sonine order",
            )
        )
    return Outcome(rows)


def check_eta_species_cooling_engine(settings: Settings) -> Outcome:
    """Two species alike but for their restitution (eta_species), engine, free cooling:
    T_1 / T_2 vs Garzó-Dufty (equal disks: one contact value, which drops out of the ratio)."""
    import granulargas as gg

    per = 40
    vals = []
    for seed in settings.seeds():
        p = gg.SimulationParams(
            n=ENGINE_N,
            phi=ENGINE_PHI,
            species=MIX_ALIKE,
            eta_species=ETA_PAIRS,
            warmup=0.0,
            collisions_per_disk=per,
            snapshots=20,
        )
        r = gg.simulate(p, seed=seed)
        sp = np.asarray(r.state["species"])
        ratios = []
        for v in np.asarray(r.snapshots["velocities"])[10:]:
            u = v - v.mean(axis=0)  # equal masses
            e = 0.5 * np.sum(u * u, axis=1)
            ratios.append(e[sp == 0].mean() / e[sp == 1].mean())
        vals.append(float(np.mean(ratios)))
    x, rad, m = zip(*MIX_ALIKE, strict=True)
    ref = theory.garzo_dufty_temperature_ratio(x, m, rad, ETA_PAIRS)
    row = _compare(
        "eta_species_ratio_engine",
        f"T_1 / T_2, free cooling, eta_species = {ETA_PAIRS}, equal disks (engine)",
        ref,
        GD99,
        vals,
        GD_ACCURACY * ref,
        f"N = {ENGINE_N}, phi = {ENGINE_PHI}, snapshots over collisions {per // 2}-{per} "
        "per disk; 2 % for the zeroth Sonine order",
    )
    return Outcome([row])


def check_viscoelastic_cooling_engine(settings: Settings) -> Outcome:
    """Viscoelastic free cooling, engine: T(t) against the Gaussian theory, late log slope."""
    import granulargas as gg
    from granulargas.api.engine import enskog_collision_rate

    delta, per = 0.1, 150
    slopes, ref_slopes, amps, curve = [], [], [], None
    for seed in settings.seeds():
        p = gg.SimulationParams(
            n=ENGINE_N,
            phi=ENGINE_PHI,
            restitution="viscoelastic",
            delta=delta,
            warmup=0.0,
            collisions_per_disk=per,
        )
        omega0 = enskog_collision_rate(ENGINE_N / p.box_area, p.radius, ENGINE_PHI, 1.0)
        r = gg.simulate(p, seed=seed)
        t = np.asarray(r.series["time"])
        temp = np.asarray(r.series["kinetic_energy"]) / ENGINE_N
        gauss = theory.viscoelastic_temperature(t, delta, omega0)
        late = slice(len(t) // 2, None)
        slopes.append(float(np.polyfit(np.log(t[late]), np.log(temp[late]), 1)[0]))
        ref_slopes.append(float(np.polyfit(np.log(t[late]), np.log(gauss[late]), 1)[0]))
        amps.append(float(np.mean(temp[late] / gauss[late])))
        curve = (t * omega0, temp, gauss)
    assert curve is not None
    local = float(np.mean(ref_slopes))
    rows = [
        _compare(
            "viscoelastic_slope_engine",
            "late-time d ln T / d ln t, delta = 0.1 (engine)",
            local,
            VISCO_GAUSS,
            slopes,
            0.01,
            f"N = {ENGINE_N}, phi = {ENGINE_PHI}, second half of {per} collisions per disk; "
            f"the reference is the Gaussian theory's slope over the same window (-5/3 only "
            "asymptotically); 0.01 for a2",
        ),
        _compare(
            "viscoelastic_amplitude_engine",
            "T / T_Gaussian(t) over the late half (engine)",
            1.0,
            VISCO_GAUSS + "; Enskog rate",
            amps,
            VISCO_ACCURACY,
            "3 % for the Gaussian approximation and the Enskog rate",
        ),
    ]
    tau, temp, gauss = curve
    sel = slice(1, None)
    fig = {
        "kind": "xy",
        "log": True,
        "xlabel": "t omega_1",
        "ylabel": "T",
        "title": f"viscoelastic free cooling (engine), delta = {delta}",
        "series": [
            {"x": tau[sel].tolist(), "y": temp[sel].tolist(), "label": "engine", "style": "C0-"},
            {
                "x": tau[sel].tolist(),
                "y": gauss[sel].tolist(),
                "label": "Gaussian theory",
                "style": "k--",
            },
        ],
    }
    return Outcome(rows, fig)


CHECKS: dict[str, Callable[[Settings], Outcome]] = {
    "viscoelastic_table": check_viscoelastic_table,
    "viscoelastic_bookkeeping": check_viscoelastic_bookkeeping,
    "rough_cooling_meanfield": check_rough_cooling_meanfield,
    "mixture_cooling_meanfield": check_mixture_cooling_meanfield,
    "viscoelastic_cooling_meanfield": check_viscoelastic_cooling_meanfield,
    "rough_cooling_engine": check_rough_cooling_engine,
    "mixture_cooling_engine": check_mixture_cooling_engine,
    "viscoelastic_cooling_engine": check_viscoelastic_cooling_engine,
    "eta_species_cooling_meanfield": check_eta_species_cooling_meanfield,
    "eta_species_cooling_engine": check_eta_species_cooling_engine,
}
