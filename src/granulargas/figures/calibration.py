"""Choosing the uniform-heating step dt that gives a wanted q.

The paper gives neither dt nor the kick size for its uniform-heating runs. Neither matters on
its own: scaling all velocities by ``s`` and all times by ``1 / s`` maps a run with (kick, dt)
onto one with (s kick, dt / s), so the shape of P(v / sigma) depends on dt and kick only through
``q = 1 / (collision rate x dt)`` (heatings per particle collision; every disk is kicked once
per step). We keep ``kick = 1`` and tune dt.

Energy balance fixes the scaling: a step injects ``kick^2 (1 - 1/N)`` per disk, a collision
removes ``(1 - eta^2) T`` (Maxwellian estimate), so ``T = 2 q kick^2 (1 - 1/N) / (1 - eta^2)``;
the collision rate grows as ``sqrt(T)``, hence ``q ~ dt^(-2/3)`` and ``dt ~ q^(-3/2)``.

Procedure (:func:`calibrate_uniform`): start from the Enskog estimate of dt at the target q;
run a short pilot (``settings.pilot_collisions_per_disk``) starting at the estimated steady
temperature; correct ``dt <- dt (q_measured / q_target)^(3/2)``, or, from the second pilot on,
by the secant of ``ln q`` against ``ln dt`` through the last two pilots (slope clipped to
[-1, -1/2]); stop when a pilot is within ``settings.calibration_tol`` of the target (or after
``MAX_PILOTS``). The production run then uses the last accepted dt and records its own,
realised q, which is the number the figures quote.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from granulargas.api.engine import enskog_collision_rate
from granulargas.api.params import SimulationParams
from granulargas.figures.common import NBINS, VMAX_SIGMA, Runner, Settings, edmd_spec

MAX_PILOTS = 4


@dataclass
class Calibration:
    """Outcome of the dt calibration of one uniform-heating system.

    Attributes
    ----------
    n, phi, eta : int, float, float
    q_target : float
    dt : float
        The step to use.
    temperature : float
        Expected steady temperature at ``dt`` (initial temperature of the production run).
    sample_dt : float
        Half the expected mean time between collisions of a disk at ``dt``.
    converged : bool
        A pilot came within the tolerance.
    pilots : list of dict
        ``dt``, ``q``, ``collision_rate``, ``temperature`` of each pilot, in order.
    """

    n: int
    phi: float
    eta: float
    q_target: float
    dt: float = math.nan
    temperature: float = math.nan
    sample_dt: float = math.nan
    converged: bool = False
    pilots: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def _round(x: float, digits: int = 5) -> float:
    # Round so that dt and the derived parameters print (and hash) as short decimals.
    return float(f"{x:.{digits}g}")


def steady_temperature(n: int, eta: float, q: float, kick: float = 1.0) -> float:
    """Energy-balance estimate ``2 q kick^2 (1 - 1/N) / (1 - eta^2)`` (see module notes)."""
    return 2.0 * q * kick**2 * (1.0 - 1.0 / n) / (1.0 - eta**2)


def initial_guess(n: int, phi: float, eta: float, q: float) -> tuple[float, float]:
    """(dt, T) from the energy balance and the Enskog collision rate at that temperature."""
    p = SimulationParams(n=n, phi=phi, eta=eta, geometry="periodic", heating="uniform", dt=1.0)
    t = steady_temperature(n, eta, q)
    omega = enskog_collision_rate(n / p.box_area, p.radius, phi, t)
    return 1.0 / (q * omega), t


def uniform_params(
    n: int, phi: float, eta: float, dt: float, temperature: float, **length
) -> SimulationParams:
    """Uniform heating in the periodic box: every disk kicked (kick = 1) every ``dt``."""
    return SimulationParams(
        n=n,
        phi=phi,
        eta=eta,
        geometry="periodic",
        heating="uniform",
        dt=dt,
        kick=1.0,
        fraction=1.0,
        temperature=temperature,
        vmax_sigma=VMAX_SIGMA,
        nbins=NBINS,
        **length,
    )


def pilot_spec(cal: Calibration, dt: float, temperature: float, settings: Settings):
    p = uniform_params(
        cal.n,
        cal.phi,
        cal.eta,
        dt,
        temperature,
        collisions_per_disk=settings.pilot_collisions_per_disk,
    )
    return edmd_spec(
        p,
        settings.replace(batches=1),
        label=f"pilot-uniform-n{cal.n}-phi{cal.phi:g}-eta{cal.eta:g}-dt{dt:.4g}",
    )


def _next_dt(cal: Calibration) -> float:
    last = cal.pilots[-1]
    slope = -2.0 / 3.0
    if len(cal.pilots) >= 2:
        prev = cal.pilots[-2]
        if prev["dt"] != last["dt"] and prev["q"] > 0 and last["q"] > 0:
            s = math.log(last["q"] / prev["q"]) / math.log(last["dt"] / prev["dt"])
            slope = min(max(s, -1.0), -0.5)
    return last["dt"] * (cal.q_target / last["q"]) ** (1.0 / slope)


def calibrate_uniform(
    systems, settings: Settings, runner: Runner, q_target: float | None = None
) -> dict:
    """Calibrate dt for several uniform-heating systems at once (their pilots run in parallel).

    Parameters
    ----------
    systems : iterable of (n, phi, eta)
    settings : Settings
        ``pilot_collisions_per_disk``, ``calibration_tol``, ``seed``; ``q_uniform`` is the
        default target.
    runner : Runner
    q_target : float, optional
        Per-particle q wanted.

    Returns
    -------
    dict
        ``(n, phi, eta) -> Calibration``.
    """
    q_target = settings.q_uniform if q_target is None else float(q_target)
    cals = {}
    state = {}
    for n, phi, eta in systems:
        cal = Calibration(int(n), float(phi), float(eta), q_target)
        dt, t = initial_guess(n, phi, eta, q_target)
        cals[(n, phi, eta)] = cal
        state[(n, phi, eta)] = (_round(dt), _round(t))
    active = list(cals)
    for _ in range(MAX_PILOTS):
        if not active:
            break
        specs = [pilot_spec(cals[k], *state[k], settings) for k in active]
        results = runner.run(specs)
        still = []
        for k, r in zip(active, results, strict=True):
            cal = cals[k]
            dt, _ = state[k]
            s = r.scalars
            cal.pilots.append(
                {
                    "dt": dt,
                    "q": s["q"],
                    "collision_rate": s["collision_rate"],
                    "temperature": s["temperature"],
                }
            )
            if abs(s["q"] / q_target - 1.0) <= settings.calibration_tol:
                cal.converged = True
                cal.dt = dt
            else:
                new_dt = _next_dt(cal)
                state[k] = (_round(new_dt), _round(s["temperature"] * q_target / s["q"]))
                cal.dt = state[k][0]
                still.append(k)
        active = still
    for cal in cals.values():
        last = cal.pilots[-1]
        # T ~ q and the collision rate ~ sqrt(T): scale the last pilot's values to the target.
        ratio = q_target / last["q"] if cal.dt != last["dt"] else 1.0
        cal.temperature = _round(last["temperature"] * ratio)
        cal.sample_dt = _round(0.5 / (last["collision_rate"] * math.sqrt(ratio)))
    return cals


def production_spec(cal: Calibration, settings: Settings, **length):
    """The run at the calibrated dt: ``settings.samples`` samples every half collision time.

    Sampling every half mean collision time (rather than every dt, 1/240 of it at q = 120)
    keeps consecutive frames nearly independent, so 10^6 samples mean 10^6 samples' worth of
    tail.
    """
    if not length:
        length = {"samples": settings.samples}
    p = uniform_params(
        cal.n, cal.phi, cal.eta, cal.dt, cal.temperature, sample_dt=cal.sample_dt, **length
    )
    return edmd_spec(p, settings, label=f"uniform-n{cal.n}-phi{cal.phi:g}-eta{cal.eta:g}")
