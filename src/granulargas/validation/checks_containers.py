"""Validation of the box, its walls and gravity (``granulargas validate``; issue 11).

- :func:`check_barometric`: an elastic gas between two thermal walls at one T_w under gravity
  reaches the equilibrium: the barometric profile n(z) ~ exp(-m g z / T_w) in the dilute limit
  (its decay length fitted per replica), the hard-disk local equation of state at a higher
  density (the density profile against the local-density approximation with Henderson's
  equation of state), a Maxwellian at T_w (temperature, isotropy, kurtosis).
- :func:`check_box_energy_balance`: the energy given by the walls equals what the collisions
  dissipated plus the change of kinetic and potential energy, to round-off, with thermal and
  kick floors, inelastic walls and gravity.

Errors are standard errors over replicas (independent seeds); tolerances are the Student-t
factor of the replicas (:func:`~granulargas.validation.checks.student_t_factor`) times the
error plus the stated systematic of the reference (see each row).
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np

from granulargas.analysis import theory
from granulargas.validation.checks import K_SIGMA, Outcome, Row, Settings, _compare, _mean_err

__all__ = ["CHECKS", "check_barometric", "check_box_energy_balance"]

BAROMETRIC = "barometric formula n(z) ~ exp(-m g z / T) (Boltzmann equilibrium)"
LDA = "hydrostatic balance with Henderson's EOS, D. Henderson, Mol. Phys. 30, 971 (1975)"

#: The barometric cells: W x H in disk radii, gravity g along -y, walls at T_w = 1 top and
#: bottom, x periodic. Decay length T_w / g = 10 radii = 5 diameters, H = 5 decay lengths.
#: The dilute one has phi = 0.002 at the floor (EOS correction to the decay length 0.3 %),
#: the dense one 0.12 (11 %).
_G = 0.1
_TW = 1.0
_H = 50.0
_BINS = 24
_CELLS = {"dilute": (400, 40000.0, 10000.0), "dense": (1500, 4000.0, 2000.0)}  # n, W, time


def _fit_decay_length(centres, density, counts, zmin, zmax) -> float:
    """Decay length of ln n(z) = a - z / lambda, least squares weighted by the counts (the
    variance of ln n in a bin is about 1 / count) over the bins with zmin <= z <= zmax."""
    keep = (centres >= zmin) & (centres <= zmax) & (counts > 0)
    x = centres[keep]
    y = np.log(density[keep])
    w = counts[keep]
    xm = np.sum(w * x) / np.sum(w)
    ym = np.sum(w * y) / np.sum(w)
    slope = np.sum(w * (x - xm) * (y - ym)) / np.sum(w * (x - xm) ** 2)
    return float(-1.0 / slope)


def _barometric_runs(settings: Settings, n: int, width: float, time: float):
    import granulargas as gg

    p = gg.SimulationParams(
        n=n,
        geometry="box",
        box=(width, _H),
        walls="x=periodic,bottom=thermal,top=thermal",
        wall_temperature=_TW,
        gravity=(0.0, -_G),
        eta=1.0,
        profile_bins=_BINS,
        warmup=300.0,
        time=settings.length(time),
        sample_dt=2.0,
        snapshots=0,
    )
    return p, [gg.simulate(p, seed=seed) for seed in settings.seeds()]


def check_barometric(settings: Settings) -> Outcome:
    """Elastic disks between thermal walls under gravity: barometric profile, Maxwellian at T_w."""
    rows = []
    figure: dict = {"kind": "barometric", "g": _G, "temperature": _TW}
    # the fit leaves out the layers next to the walls (contact correlations): 2 diameters
    zmin, zmax = 1.0 + 4.0, _H - 1.0 - 4.0
    for label, (n, width, time) in _CELLS.items():
        _, results = _barometric_runs(settings, n, width, time)
        lam, temps, tx, ty, kurt, dens = [], [], [], [], [], []
        for r in results:
            s = r.scalars
            prof = r.profiles
            lam.append(
                _fit_decay_length(
                    prof["centres"], prof["number_density"], prof["counts"], zmin, zmax
                )
            )
            temps.append(s["temperature"])
            c = prof["counts"]
            tx.append(float(np.sum(prof["temperature_x"] * c) / np.sum(c)))
            ty.append(float(np.sum(prof["temperature_y"] * c) / np.sum(c)))
            kurt.append(r.summary()["kurtosis"])
            dens.append(prof["number_density"])
        centres = results[0].profiles["centres"]
        # the theory on a fine grid of the centres' range, averaged over each bin like the data
        edges = results[0].profiles["edges"]
        zf = np.linspace(1.0, _H - 1.0, 961)  # RK4 steps of 0.05 on a decay length of 10
        lda = theory.barometric_profile(zf, n / width, _G, _TW)
        lda_bins = np.array(
            [
                np.mean(lda[(zf >= a) & (zf < b)]) * (min(b, _H - 1) - max(a, 1.0)) / (b - a)
                for a, b in itertools.pairwise(edges)
            ]
        )
        # fitted with the same weights as the data (counts ~ density): the EOS correction
        # weighs most where the gas is densest
        lam_lda = _fit_decay_length(centres, lda_bins, lda_bins, zmin, zmax)
        lam_ideal = _TW / _G
        if label == "dilute":
            # the EOS correction to the decay length, |lambda_LDA - T/g|, is a systematic of
            # the dilute limit
            rows.append(
                _compare(
                    "barometric_decay_length",
                    f"decay length of n(z), phi_floor = {math.pi * lda[0]:.3f}",
                    lam_ideal,
                    BAROMETRIC,
                    lam,
                    abs(lam_lda - lam_ideal),
                    "elastic, thermal walls at T_w = 1 top and bottom, g = 0.1, fit over "
                    f"{zmin:g} <= z <= {zmax:g}; systematic: the EOS correction",
                )
            )
            # c.o.m.-frame temperature: the c.o.m. velocity takes T / N of it in equilibrium
            rows.append(
                _compare(
                    "barometric_temperature",
                    "time-averaged c.o.m. temperature / T_w",
                    1.0 - 1.0 / n,
                    "equilibrium with the walls (Maxwell-Boltzmann at T_w)",
                    [t / _TW for t in temps],
                    0.0,
                )
            )
            rows.append(
                _compare(
                    "barometric_isotropy",
                    "T_x / T_y over the profile",
                    1.0,
                    "Maxwell-Boltzmann (isotropic)",
                    [a / b for a, b in zip(tx, ty, strict=True)],
                    0.0,
                )
            )
            rows.append(
                _compare(
                    "barometric_kurtosis",
                    "kurtosis <v_x^4> / <v_x^2>^2 of the sampled velocities",
                    3.0,
                    "Maxwell-Boltzmann",
                    kurt,
                    0.0,
                )
            )
        else:
            # the local-density approximation neglects gradient terms of relative order
            # (sigma / lambda)^2 = 0.04 in the pressure: allow 2 % of lambda
            rows.append(
                _compare(
                    "barometric_local_eos",
                    f"decay length of n(z), phi_floor = {math.pi * lda[0]:.3f}",
                    lam_lda,
                    LDA,
                    lam,
                    0.02 * lam_lda,
                    f"ideal-gas value T/g = {lam_ideal:g} differs by "
                    f"{100 * (lam_lda / lam_ideal - 1):.1f} %",
                )
            )
        m = np.mean(dens, axis=0)
        e = np.std(dens, axis=0, ddof=1) / math.sqrt(len(dens))
        figure[label] = {
            "z": centres.tolist(),
            "n": m.tolist(),
            "n_err": e.tolist(),
            "lda": lda_bins.tolist(),
        }
    figure["z_theory"] = zf[::8].tolist()
    return Outcome(rows, figure)


def check_box_energy_balance(settings: Settings) -> Outcome:
    """Energy bookkeeping in the box: injected = dissipated + change of kinetic + potential."""
    from granulargas._core import layout as L
    from granulargas.api.engine import Engine
    from granulargas.api.params import SimulationParams

    rows = []
    cases: dict[str, dict[str, Any]] = {
        "thermal_floor": dict(walls="x=periodic,bottom=thermal,top=inelastic", eta=0.8),
        "kick_floor": dict(
            walls="left=inelastic,right=elastic,bottom=kick,top=thermal",
            eta=0.7,
            wall_kick="exponential",
        ),
    }
    events = round(settings.length(4e5))
    for name, kw in cases.items():
        p = SimulationParams(n=500, geometry="box", box=(100.0, 80.0), gravity=(0.0, -0.3), **kw)
        e = Engine.create(p, np.random.default_rng(settings.seed))
        e0 = e.kinetic_energy(False) + e.potential_energy()
        while e.counter(L.C_EVENTS) < events:
            e.advance(event_budget=100_000)
        e1 = e.kinetic_energy(False) + e.potential_energy()
        inj, diss = float(e.acc[L.A_INJECTED]), float(e.acc[L.A_DISSIPATED])
        scale = abs(inj) + abs(diss) + abs(e0)
        rows.append(
            Row(
                f"box_energy_balance_{name}",
                f"|injected - dissipated - change of KE + PE| / scale over {events:.0e} events",
                0.0,
                "exact (energy bookkeeping)",
                abs((e1 - e0) - (inj - diss)) / scale,
                0.0,
                1e-9,
                f"{p.walls}, gravity {p.gravity}, eta = {p.eta}; scale = |inj| + |diss| + |E0|",
            )
        )
    return Outcome(rows)


CHECKS = {
    "barometric": check_barometric,
    "box_energy_balance": check_box_energy_balance,
}

# keep the names the other modules import visible to type checkers
_ = (K_SIGMA, _mean_err)
