"""The physics checks of ``granulargas validate``: each runs the code and compares with theory.

A check is a function ``check(settings) -> Outcome``: it runs simulations or the mean-field
model at the statistics of ``settings``, and returns rows (one comparison each: the reference
value with its citation, our value with its one-sigma error, the tolerance and the verdict) and,
where a curve says more than a number, the data of a figure. Errors come from independent
replicas (different seeds) unless a row says otherwise; a tolerance is ``k`` standard errors
plus the stated accuracy of the reference, ``k`` the Student-t quantile of the replicas with
the coverage of three sigma (:func:`student_t_factor`), so a pass means agreement within the
statistics and the reference's own precision. Rows are never dropped: a check that fails says so.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from granulargas.analysis import theory

__all__ = ["CHECKS", "Outcome", "Row", "Settings", "student_t_factor"]

#: Standard errors allowed in a comparison whose error is known exactly (a fit's error from
#: the Poisson counts, say): three sigma, two-sided coverage 99.73 %.
K_SIGMA = 3.0
#: One-sided tail probability of three sigma, 0.00135: the level of every comparison.
TAIL = 0.5 * math.erfc(K_SIGMA / math.sqrt(2.0))


def student_t_factor(replicas: int, tail: float = TAIL) -> float:
    """Standard errors allowed when the error itself is estimated from ``replicas`` values.

    The mean of n replicas, less the truth, over their standard error follows Student's t with
    n - 1 degrees of freedom, whose tails are far heavier than the normal's for a few replicas;
    using 3 standard errors there would flag a true agreement far more often than 0.27 % of the
    time (2 % for n = 8, 6 % for n = 4). This returns the t quantile k with P(T > k) = ``tail``
    (3 standard errors' coverage at any n). The tail is the integral of the t density written
    in x = sqrt(nu) tan(theta), C cos(theta)^(nu - 1), by Simpson's rule, and k is found by
    bisection.
    """
    nu = replicas - 1
    if nu < 1:
        raise ValueError(f"a standard error needs at least 2 replicas, got {replicas}")
    c = math.exp(math.lgamma((nu + 1) / 2) - math.lgamma(nu / 2)) / math.sqrt(math.pi)

    def upper_tail(k: float) -> float:
        a, b = math.atan(k / math.sqrt(nu)), 0.5 * math.pi
        m = 2000  # even; the integrand is smooth on [a, pi/2]: Simpson's error ~1e-13
        h = (b - a) / m
        total = math.cos(a) ** (nu - 1) + math.cos(b) ** (nu - 1)
        for i in range(1, m):
            total += (4 if i % 2 else 2) * math.cos(a + i * h) ** (nu - 1)
        return c * total * h / 3.0

    lo, hi = 0.0, 1e4
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        if upper_tail(mid) > tail:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@dataclass(frozen=True)
class Settings:
    """How much statistics the checks get.

    Parameters
    ----------
    name : str
        "quick", "full" or "tiny" (the tests).
    replicas : int
        Independent runs per measured point (the error bars).
    scale : float
        Multiplies the run lengths.
    seed : int
        Root seed; replica k of every check uses seed ``seed + k``.
    """

    name: str = "quick"
    replicas: int = 4
    scale: float = 1.0
    seed: int = 2026

    @classmethod
    def named(cls, name: str) -> Settings:
        """The preset ``"quick"`` (minutes on 2 cores), ``"full"`` or ``"tiny"`` (tests)."""
        presets = {
            "tiny": cls("tiny", replicas=3, scale=0.25),
            "quick": cls("quick", replicas=6, scale=1.0),
            "full": cls("full", replicas=12, scale=4.0),
        }
        return presets[name]

    def seeds(self) -> list[int]:
        return [self.seed + k for k in range(self.replicas)]

    def length(self, base: float) -> float:
        return base * self.scale


@dataclass
class Row:
    """One comparison of the validation report (the keys of ``validation.json``)."""

    check: str
    quantity: str
    reference: float
    citation: str
    ours: float
    error: float
    tolerance: float
    passes: bool = field(init=False)
    note: str = ""

    def __post_init__(self):
        self.passes = bool(
            math.isfinite(self.ours) and abs(self.ours - self.reference) <= self.tolerance
        )

    def to_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass
class Outcome:
    """What one check produced: its rows and, optionally, the data of its figure."""

    rows: list
    figure: dict | None = None


def _mean_err(values) -> tuple[float, float]:
    v = np.asarray(values, dtype=float)
    return float(v.mean()), float(v.std(ddof=1) / math.sqrt(v.size)) if v.size > 1 else math.nan


def _compare(check, quantity, reference, citation, values, systematic, note=""):
    mean, err = _mean_err(values)
    k = student_t_factor(len(values)) if len(values) > 1 else K_SIGMA
    return Row(check, quantity, reference, citation, mean, err, k * err + systematic, note)


def _sonine_a2(velocities) -> float:
    """a2 = <v^4> / (2 <v^2>^2) - 1 of 2D velocities in their centre-of-mass frame."""
    v = np.asarray(velocities, dtype=float)
    v = v - v.mean(axis=0)
    v2 = np.sum(v * v, axis=1)
    return float(np.mean(v2 * v2) / (2.0 * np.mean(v2) ** 2) - 1.0)


# -- equilibrium -----------------------------------------------------------------------------
HENDERSON = "D. Henderson, Mol. Phys. 30, 971 (1975)"
ENSKOG = "Enskog collision rate 2 sigma n chi sqrt(pi T) with Henderson's chi"


def check_hard_disk_equilibrium(settings: Settings) -> Outcome:
    """Elastic disks: Henderson's equation of state, Enskog's collision rate, a Maxwellian."""
    import granulargas as gg
    from granulargas.api.engine import enskog_collision_rate

    rows = []
    curve: dict[str, list[float]] = {"phi": [], "z": [], "z_err": []}
    n = 1000
    for phi in (0.1, 0.25, 0.4):
        z, rate, a2 = [], [], []
        # the same for every replica
        p = gg.SimulationParams(n=n, phi=phi, eta=1.0, collisions_per_disk=settings.length(100.0))
        omega = enskog_collision_rate(n / p.box_area, p.radius, phi, 1.0)
        for seed in settings.seeds():
            r = gg.simulate(p.replace(warmup=20.0 / omega), seed=seed)
            s = r.scalars
            z.append(s["compressibility"])
            rate.append(s["collision_rate"] / math.sqrt(s["temperature"]))
            a2.append(r.summary()["a2"])  # every sampled velocity, c.o.m. frame
        zref = theory.henderson_compressibility(phi)
        rows.append(
            _compare(
                f"hard_disk_eos_phi{phi:g}",
                f"Z = PA/NT at phi = {phi:g}",
                zref,
                HENDERSON,
                z,
                0.005 * zref,
                "elastic, periodic, N = 1000; Henderson within 0.5 % for phi <= 0.5",
            )
        )
        if phi == 0.1:
            rows.append(
                _compare(
                    "enskog_rate_phi0.1",
                    "collisions per disk per sqrt(T) time",
                    omega,
                    ENSKOG,
                    rate,
                    0.005 * omega,
                    "Enskog (molecular chaos) is within 0.5 % at phi = 0.1",
                )
            )
            rows.append(
                _compare(
                    "maxwellian_phi0.1",
                    "Sonine a2 of the final velocities",
                    0.0,
                    "Maxwell-Boltzmann (equilibrium)",
                    a2,
                    2.0 / n,
                    "fixed total energy shifts a2 by O(1/N)",
                )
            )
        m, e = _mean_err(z)
        curve["phi"].append(phi)
        curve["z"].append(m)
        curve["z_err"].append(e)
    return Outcome(rows, {"kind": "eos", **curve})


def check_conservation(settings: Settings) -> Outcome:
    """Exact conservation: elastic energy and momentum; the energy bookkeeping of heated runs."""
    import granulargas as gg

    rows = []
    c = round(settings.length(4e5))
    r = gg.simulate(n=1000, phi=0.2, eta=1.0, collisions=c, seed=settings.seed)
    s = r.scalars
    e0 = s["kinetic_energy_initial"]
    drift = abs(s["kinetic_energy_final"] - e0) / e0
    rows.append(
        Row(
            "energy_conservation",
            f"relative energy drift over {c:.1e} elastic collisions",
            0.0,
            "exact (elastic collisions)",
            drift,
            0.0,
            1e-10,
            "round-off only; tolerance 1e-10",
        )
    )
    v = r.state["velocities"]
    mom = float(np.hypot(*v.sum(axis=0)) / (v.shape[0] * math.sqrt(s["temperature_final"])))
    rows.append(
        Row(
            "momentum_conservation",
            "|P| / (N sqrt(T)) after the run",
            0.0,
            "exact (periodic box)",
            mom,
            0.0,
            1e-10,
            "started at zero momentum",
        )
    )
    # Any: with mixed values the dicts would be dict[str, object], which no keyword accepts
    heated: tuple[tuple[str, dict[str, Any]], ...] = (
        ("boundary", dict(geometry="circle", heating="boundary", n=200, phi=0.1, eta=0.7)),
        ("uniform", dict(heating="uniform", dt=0.2, n=300, phi=0.1, eta=0.7)),
    )
    for label, kw in heated:
        r = gg.simulate(collisions_per_disk=settings.length(50.0), seed=settings.seed, **kw)
        s = r.scalars
        ke_final = 0.5 * float(np.sum(r.state["velocities"] ** 2))  # lab frame
        change = ke_final - s["kinetic_energy_initial"]  # the initial momentum is zero
        balance = abs(change - (s["energy_injected"] - s["energy_dissipated"]))
        rows.append(
            Row(
                f"energy_bookkeeping_{label}",
                "|dE - (injected - dissipated)| / injected",
                0.0,
                "exact (every kick and collision accounted)",
                balance / s["energy_injected"],
                0.0,
                1e-10,
                f"{label} heating",
            )
        )
    return Outcome(rows)


# -- cooling ---------------------------------------------------------------------------------
HAFF = "P. K. Haff, J. Fluid Mech. 134, 401 (1983); Sonine factor 1 + 3 a2 / 16"
VNE = "T. P. C. van Noije and M. H. Ernst, Granular Matter 1, 57 (1998), first Sonine"


def check_homogeneous_cooling(settings: Settings) -> Outcome:
    """Free cooling at eta = 0.8: Haff's law and the Sonine coefficient of the cooling state.

    1/sqrt(T) grows linearly in time under Haff's law with slope (1 - eta^2)(1 + 3 a2/16)
    omega_1 / 4, omega_1 the Enskog rate at T = 1; the fitted slope times 4 / omega_1 is the
    quantity compared, from the 2nd collision per disk on (the Maxwellian start relaxes to the
    cooling state within a few collisions). The gas cools for 12 collisions per disk only,
    whatever the settings (more statistics means more replicas): later, velocity correlations
    and the clustering instability of the cooling state slow the cooling below Haff's law
    (by 10 % after 40 collisions per disk at N = 1000, phi = 0.05).
    """
    import granulargas as gg
    from granulargas.api.engine import enskog_collision_rate

    eta, n, phi = 0.8, 4000, 0.02
    a2_hcs = theory.hcs_sonine_a2(eta)
    kappa, a2s, curves = [], [], []
    length = 12.0
    # never fewer than 8 replicas: the error bar is their scatter
    count = max(8, round(2 * settings.replicas * settings.scale))
    seeds = [settings.seed + k for k in range(count)]
    for seed in seeds:
        p = gg.SimulationParams(
            n=n, phi=phi, eta=eta, warmup=0.0, collisions_per_disk=length, snapshots=60
        )
        omega1 = enskog_collision_rate(n / p.box_area, p.radius, phi, 1.0)
        r = gg.simulate(p, seed=seed)
        coll = np.asarray(r.series["collisions"]) * 2.0 / n
        t_start = np.interp(2.0, coll, np.asarray(r.series["time"]))
        t = np.asarray(r.snapshots["time"])
        snaps = np.asarray(r.snapshots["velocities"])
        temp = np.array([0.5 * np.mean(np.sum((v - v.mean(axis=0)) ** 2, axis=1)) for v in snaps])
        late = t >= t_start
        slope = np.polyfit(t[late], 1.0 / np.sqrt(temp[late]), 1)[0]
        kappa.append(4.0 * slope / omega1)
        a2s.append(np.mean([_sonine_a2(v) for v in snaps[late]]))
        curves.append((np.concatenate([[0.0], t * omega1]), np.concatenate([[1.0], temp])))
    ref = (1 - eta * eta) * (1 + 3 * a2_hcs / 16)
    rows = [
        _compare(
            "haff_law",
            "cooling constant 4 d(T^-1/2)/dt / omega_1 (eta = 0.8)",
            ref,
            HAFF,
            kappa,
            0.01 * ref,
            "N = 4000, phi = 0.02, 12 collisions per disk; 1 % "
            "for the Enskog rate and the Sonine approximation",
        ),
        _compare(
            "hcs_a2",
            "Sonine a2 of the homogeneous cooling state (eta = 0.8)",
            a2_hcs,
            VNE,
            a2s,
            0.005,
            "the first Sonine approximation is good to ~0.005 at eta = 0.8",
        ),
    ]
    t_theory = np.linspace(0.0, max(c[0][-1] for c in curves), 200)
    return Outcome(
        rows, {"kind": "haff", "eta": eta, "ref": ref, "curves": curves, "t_theory": t_theory}
    )


def check_white_noise_driving(settings: Settings) -> Outcome:
    """Uniform heating with frequent small kicks: the driven Sonine a2 of van Noije & Ernst."""
    import granulargas as gg
    from granulargas.api.meanfield import hard_disk_sonine_a2

    eta, kick = 0.8, 0.1
    a2s, eps = [], []
    for seed in settings.seeds():
        r = gg.simulate(
            n=400,
            phi=0.05,
            eta=eta,
            heating="uniform",
            dt=0.5,
            kick=kick,
            collisions_per_disk=settings.length(150.0),
            seed=seed,
        )
        s = r.summary()
        a2s.append(s["a2"])
        eps.append(kick * kick / (2.0 * s["temperature"]))
    ref = hard_disk_sonine_a2(eta, float(np.mean(eps)))
    return Outcome(
        [
            _compare(
                "white_noise_a2",
                "Sonine a2 under uniform heating (eta = 0.8)",
                ref,
                VNE + ", with the discrete-kick correction",
                a2s,
                0.005,
                f"q >> 1; kick^2 / 2T = {np.mean(eps):.2g}",
            )
        ]
    )


# -- mean-field model ------------------------------------------------------------------------
def check_meanfield(settings: Settings) -> Outcome:
    """The mean-field model: exact steady temperature and a2 of the Maxwell kernel."""
    import granulargas as gg
    from granulargas.api.meanfield import maxwell_a2, steady_temperature

    n, eta, q = 2000, 0.8, 0.5
    temps, a2s = [], []
    for seed in settings.seeds():
        r = gg.meanfield(n=n, eta=eta, q=q, collisions=round(settings.length(2e6)), seed=seed)
        temps.append(r.scalars["temperature"])
        a2s.append(r.summary()["a2"])
    t_ref = steady_temperature(n, eta, q, 1.0)
    return Outcome(
        [
            _compare(
                "meanfield_temperature",
                "steady temperature, Maxwell kernel",
                t_ref,
                "exact balance of kicks and collisions (docs/meanfield.md)",
                temps,
                0.0,
                f"N = {n}, eta = {eta}, q = {q}",
            ),
            _compare(
                "meanfield_a2",
                "Sonine a2, Maxwell kernel",
                maxwell_a2(eta, q),
                "exact fourth-moment balance, N -> infinity (docs/meanfield.md)",
                a2s,
                4.0 / n,
                "finite N: O(1/N)",
            ),
        ]
    )


def check_q_scaling(settings: Settings) -> Outcome:
    """Boundary heating at low density: q proportional to (N phi)^(-1/2)."""
    import granulargas as gg
    from granulargas.analysis.scaling import fit_power_law

    points = [(100, 0.001), (100, 0.004), (200, 0.002), (400, 0.001), (400, 0.004)]
    x, q, q_err = [], [], []
    for n, phi in points:
        s = gg.simulate(
            n=n,
            phi=phi,
            eta=0.9,
            geometry="circle",
            heating="boundary",
            collisions_per_disk=settings.length(100.0),
            seed=settings.seed,
        ).summary()
        x.append(n * phi)
        q.append(s["q"])
        q_err.append(s["q"] * math.sqrt(1 / s["heatings_sampled"] + 1 / s["collisions_sampled"]))
    fit = fit_power_law(np.array(x), np.array(q), np.array(q_err))
    row = Row(
        "q_scaling",
        "exponent of q vs N phi (boundary heating, N phi <= 1.6)",
        -0.5,
        "van Zon & MacKintosh, PRL 93, 038001 (2004)",
        fit.exponent,
        fit.exponent_err,
        K_SIGMA * fit.exponent_err + 0.02,
        "counting errors; 0.02 for the fit window",
    )
    return Outcome(
        [row],
        {
            "kind": "q_scaling",
            "x": x,
            "q": q,
            "q_err": q_err,
            "prefactor": fit.prefactor,
            "exponent": fit.exponent,
        },
    )


# -- interoperability ------------------------------------------------------------------------
def check_gsd_contact_value(settings: Settings) -> Outcome:
    """Our GSD file read by freud: the contact value of g(r) of elastic disks at phi = 0.3."""
    import tempfile
    from pathlib import Path

    import freud

    import granulargas as gg
    from granulargas.io.gsd import read_gsd

    phi = 0.3
    r = gg.simulate(
        n=2000,
        phi=phi,
        collisions_per_disk=settings.length(400.0),
        snapshots=200,
        warmup=20.0,
        seed=settings.seed,
    )
    with tempfile.TemporaryDirectory() as tmp:
        frames = read_gsd(gg.save(r, Path(tmp) / "gas.gsd"))
    sigma = frames[0]["diameters"][0]
    box = freud.box.Box.from_box(frames[0]["box"])
    contact = []
    for block in np.array_split(np.arange(len(frames)), 10):
        rdf = freud.density.RDF(bins=40, r_max=1.4 * sigma, r_min=sigma)
        for i in block:
            rdf.compute(system=(box, frames[i]["positions"]), reset=False)
        contact.append(np.polyfit(rdf.bin_centers - sigma, rdf.rdf, 2)[-1])
    chi = theory.henderson_chi(phi)
    return Outcome(
        [
            _compare(
                "gsd_freud_contact_value",
                "g(sigma+) from freud's RDF of our GSD",
                chi,
                HENDERSON,
                contact,
                0.005 * chi,
                "10 blocks of frames; quadratic fit over sigma < r < 1.4 sigma",
            )
        ]
    )


#: Every check, by name, in report order.
CHECKS: dict[str, Callable[[Settings], Outcome]] = {
    "hard_disk_equilibrium": check_hard_disk_equilibrium,
    "conservation": check_conservation,
    "homogeneous_cooling": check_homogeneous_cooling,
    "white_noise_driving": check_white_noise_driving,
    "meanfield": check_meanfield,
    "q_scaling": check_q_scaling,
    "gsd_contact_value": check_gsd_contact_value,
}
