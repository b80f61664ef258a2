"""Validation checks of the particle models: mixtures and rough disks (``granulargas validate``).

Same conventions as :mod:`granulargas.validation.checks`: each check runs the engine at the
statistics of a :class:`~granulargas.validation.checks.Settings` and returns rows comparing
with an exact result or an established theory; errors come from independent replicas, the
tolerance is the reference's stated accuracy plus the Student-t factor of the replicas
(:func:`~granulargas.validation.checks.student_t_factor`, three sigma's coverage) times the error.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from granulargas._core import layout as L
from granulargas.analysis import theory
from granulargas.validation.checks import Outcome, Row, Settings, _compare, _mean_err

__all__ = ["CHECKS", "syl_compressibility", "syl_contact_value"]

SYL = (
    "A. Santos, S. B. Yuste, M. Lopez de Haro, Mol. Phys. 96, 1 (1999), with Henderson's "
    "one-component contact value"
)
#: Accuracy allowed for the SYL equation of state: an assumption of this check (1 %), about
#: twice the accuracy of Henderson's one-component value that it is built on.
SYL_ACCURACY = 0.01
#: The binary mixture of the checks: size ratio 1:2, mass ratio 1:4, equal numbers.
BINARY = ((0.5, 1.0, 1.0), (0.5, 2.0, 4.0))


def syl_contact_value(
    phi: float, fractions: Sequence[float] | np.ndarray, diameters: Sequence[float] | np.ndarray
) -> np.ndarray:
    """Contact values g_ij of a hard-disk mixture (SYL ansatz, d = 2).

    g_ij = 1/(1 - phi) + [g_s(phi) - 1/(1 - phi)] z_ij with z_ij = (s_i s_j / s_ij) M1 / M2,
    s_ij = (s_i + s_j)/2, M_k = sum_i x_i s_i^k, and g_s Henderson's one-component contact
    value (:func:`granulargas.analysis.theory.henderson_chi`). One species gives g_s.

    Parameters
    ----------
    phi : float
        Total area fraction.
    fractions, diameters : sequence of float
        Number fractions x_i (summing to 1) and diameters s_i.

    Returns
    -------
    ndarray (S, S)
    """
    x = np.asarray(fractions, dtype=float)
    s = np.asarray(diameters, dtype=float)
    m1, m2 = float(np.sum(x * s)), float(np.sum(x * s * s))
    sij = 0.5 * (s[:, None] + s[None, :])
    zij = s[:, None] * s[None, :] / sij * m1 / m2
    g0 = 1.0 / (1.0 - phi)
    return g0 + (theory.henderson_chi(phi) - g0) * zij


def syl_compressibility(
    phi: float, fractions: Sequence[float] | np.ndarray, diameters: Sequence[float] | np.ndarray
) -> float:
    """Z = P A / (N T) of a hard-disk mixture: 1 + (2 phi / M2) sum_ij x_i x_j s_ij^2 g_ij.

    The virial (contact) route with :func:`syl_contact_value`; for one species it is
    Henderson's 1 + 2 phi g_s.
    """
    x = np.asarray(fractions, dtype=float)
    s = np.asarray(diameters, dtype=float)
    m2 = float(np.sum(x * s * s))
    sij = 0.5 * (s[:, None] + s[None, :])
    g = syl_contact_value(phi, x, s)
    return float(1.0 + 2.0 * phi / m2 * np.sum(x[:, None] * x[None, :] * sij**2 * g))


def check_mixture_equilibrium(settings: Settings) -> Outcome:
    """Elastic binary mixture (1:2 in size, 1:4 in mass): equipartition and the SYL pressure."""
    import granulargas as gg

    rows = []
    curve: dict[str, list[float]] = {"phi": [], "z": [], "z_err": [], "z_ref": []}
    n = 500
    x = [sp[0] for sp in BINARY]
    diameters = [2.0 * sp[1] for sp in BINARY]
    for phi in (0.25, 0.4):
        # warm-up of 20 time units: about 20 collisions per disk at T = 1 for these densities,
        # long enough to forget the random-sequential-addition structure
        p = gg.SimulationParams(
            n=n,
            phi=phi,
            eta=1.0,
            species=BINARY,
            warmup=20.0,
            collisions_per_disk=settings.length(100.0),
        )
        z, ratio = [], []
        for seed in settings.seeds():
            s = gg.simulate(p, seed=seed).scalars
            z.append(s["compressibility"])
            ratio.append(s["species"][1]["temperature"] / s["species"][0]["temperature"])
        zref = syl_compressibility(phi, x, diameters)
        rows.append(
            _compare(
                f"mixture_eos_phi{phi:g}",
                f"Z = PA/NT of the 1:2 binary mixture at phi = {phi:g}",
                zref,
                SYL,
                z,
                SYL_ACCURACY * zref,
                "elastic, periodic, N = 500, equal numbers; 1 % allowed for the theory",
            )
        )
        rows.append(
            _compare(
                f"mixture_equipartition_phi{phi:g}",
                "T_big / T_small (sampled m <v^2> / 2 of each species)",
                1.0,
                "equipartition (elastic equilibrium)",
                ratio,
                0.0,
                "mass ratio 4: equal temperatures, not equal speeds",
            )
        )
        m, e = _mean_err(z)
        curve["phi"].append(phi)
        curve["z"].append(m)
        curve["z_err"].append(e)
        curve["z_ref"].append(zref)
    return Outcome(rows, {"kind": "mixture_eos", **curve})


def _energy(e) -> float:
    return e.kinetic_energy(com_frame=False) + e.rotational_energy()


def check_rough_conservation(settings: Settings) -> Outcome:
    """Perfectly rough elastic disks (beta = +1, eta = 1): energy conserved, equipartition.

    The run starts with no spin, so that the rotational temperature has to reach the
    translational one through the collisions (equipartition of the elastic rough gas, whose
    collisions conserve energy for beta = +1 only: any other beta > -1 dissipates tangential
    energy and the gas cools). The circle run adds a perfectly rough wall (wall_beta = +1),
    which conserves energy too.
    """
    from granulargas.api.engine import Engine
    from granulargas.api.params import SimulationParams

    rows = []
    n = 400
    ratio = []
    for seed in settings.seeds():
        p = SimulationParams(n=n, phi=0.2, eta=1.0, beta=1.0)
        e = Engine.create(p, np.random.default_rng(seed), omegas=np.zeros(n))
        e0 = _energy(e)
        e.run_until(collision_target=round(settings.length(20.0) * n / 2))  # relax
        e.reset_energy_sums()
        e.run_until(collision_target=round(settings.length(100.0) * n / 2))
        drift = abs(_energy(e) - e0) / e0
        ratio.append(e.mean_rotational_temperature() / e.mean_temperature())
        if seed == settings.seed:
            rows.append(
                Row(
                    "rough_energy_conservation",
                    f"relative drift of translational + rotational energy, "
                    f"{e.counter(L.C_EVENTS):.1e} events, beta = +1",
                    0.0,
                    "exact (beta = +1, eta = 1)",
                    drift,
                    0.0,
                    1e-10,
                    "round-off only; tolerance 1e-10",
                )
            )
    rows.append(
        _compare(
            "rough_equipartition",
            "T_rot / T_tr (time averages), beta = +1, eta = 1, started without spin",
            1.0,
            "equipartition (energy-conserving collisions)",
            ratio,
            0.0,
            "periodic, N = 400, phi = 0.2, kappa = 1/2",
        )
    )
    p = SimulationParams(
        n=200, phi=0.2, eta=1.0, beta=1.0, wall_beta=1.0, geometry="circle", inertia=0.4
    )
    e = Engine.create(p, np.random.default_rng(settings.seed))
    e0 = _energy(e)
    e.run_until(collision_target=round(settings.length(100.0) * p.n / 2))
    rows.append(
        Row(
            "rough_wall_energy_conservation",
            f"relative energy drift in the circle, rough wall, {e.counter(L.C_WALL)} wall hits",
            0.0,
            "exact (beta = wall_beta = +1, eta = 1)",
            abs(_energy(e) - e0) / e0,
            0.0,
            1e-10,
            "round-off only; kappa = 0.4",
        )
    )
    return Outcome(rows)


def check_mixture_conservation(settings: Settings) -> Outcome:
    """Heated rough mixture: energy bookkeeping (rotation included) and momentum, exact."""
    from granulargas.api.params import SimulationParams
    from granulargas.api.simulate import Simulation, run

    rows = []
    p = SimulationParams(
        n=300,
        phi=0.2,
        eta=0.8,
        beta=0.3,
        species=BINARY,
        heating="uniform",
        dt=0.1,
        kick_scaling="momentum",
        collisions_per_disk=settings.length(40.0),
    )
    sim = Simulation(p, settings.seed)
    e = sim.engine
    e0 = _energy(e)
    s = run(sim).scalars
    balance = _energy(e) + s["energy_dissipated"] - s["energy_injected"] - e0
    rows.append(
        Row(
            "mixture_energy_balance",
            "|E_tr + E_rot + dissipated - injected - E_0| / injected",
            0.0,
            "exact bookkeeping",
            abs(balance) / s["energy_injected"],
            0.0,
            1e-10,
            "rough (beta = 0.3) binary mixture, momentum kicks; round-off only",
        )
    )
    m = e.masses()
    p_tot = float(np.hypot(*(m[:, None] * e.vel).sum(axis=0)))
    rows.append(
        Row(
            "mixture_momentum",
            "|sum m v| / (N sqrt(m_max T)) after the run",
            0.0,
            "exact (collisions and zero-sum kicks)",
            p_tot / (p.n * math.sqrt(m.max() * s["temperature_final"])),
            0.0,
            1e-10,
            "started at zero momentum",
        )
    )
    return Outcome(rows)


CHECKS: dict[str, Callable[[Settings], Outcome]] = {
    "mixture_equilibrium": check_mixture_equilibrium,
    "rough_conservation": check_rough_conservation,
    "mixture_conservation": check_mixture_conservation,
}
