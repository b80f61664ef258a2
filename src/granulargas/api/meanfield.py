"""The mean-field model of van Zon & MacKintosh (PRL 2004, Fig. 5): parameters, run, theory.

``N`` disks carry velocities only. Each event is a heating (a Gaussian kick of standard deviation
``kick`` per component on a random particle) with probability ``q_pair / (1 + q_pair)`` and
otherwise an inelastic collision of a pair, eq. (1) of the paper with a random impact parameter.
Conventions (shared by the whole project): ``m = k_B = 1``; the temperature is the kinetic energy
per disk in the centre-of-mass frame, ``T = <|v - V|^2> / 2``; the user's ``q`` is per particle,
``q = heatings / (2 collisions)``, and ``q_pair = 2 q`` is the paper's ``H / C``.

See ``docs/meanfield.md`` for the geometry and the derivations of the theory functions here.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import ClassVar, cast

import numpy as np

from granulargas import __version__
from granulargas._core import meanfield as _k
from granulargas._core import meanfield_models as _km
from granulargas._core import rng as _rng
from granulargas._core import sampling as _s
from granulargas.api import particle_params as shared
from granulargas.api.declare import Param, check_fields, declared, param
from granulargas.api.feasibility import check_meanfield
from granulargas.api.histogram import VelocityHistogram
from granulargas.api.params import KICK_SCALINGS, SEED
from granulargas.api.restitution import viscoelastic_table
from granulargas.api.result import Result
from granulargas.errors import ParameterError

KERNELS = {"maxwell": _k.KERNEL_MAXWELL, "hard-disk": _k.KERNEL_HARD_DISK}
#: The normal restitution laws (the names of the engine's ``restitution``).
LAWS = {
    "constant": _km.LAW_CONSTANT,
    "threshold": _km.LAW_THRESHOLD,
    "viscoelastic": _km.LAW_VISCOELASTIC,
}
INITIAL_STATES = ("gaussian", "monokinetic")

# Above this q the collision probability per event, 1 / (1 + 2q), is too small to be worth
# simulating (and p_heat rounds towards 1).
Q_MAX = 1e9
# Pair collisions per kernel call; fixed, so that chunking (and hence the progress bar) never
# changes a result.
CHUNK_COLLISIONS = 1 << 20
# Default sampling-phase length and minimum warm-up, in collisions per particle.
DEFAULT_COLLISIONS_PER_PARTICLE = 1000
MIN_WARMUP_PER_PARTICLE = 40
# Warm-up length in units of the energy relaxation time 3 / (1 - eta^2) (collisions/particle).
WARMUP_RELAXATION_TIMES = 10
# Batches for the batch-means error bars of the temperature and a2.
N_BATCHES = 20
# The first-Sonine a2 of the hard-disk kernel is quoted only for kicks small against the
# thermal speed, kick^2 / 2T <= this (large q); beyond it the linear Sonine theory does not apply.
SONINE_EPS_MAX = 0.1


@declared
@dataclass(frozen=True)
class MeanFieldParams:
    """Validated parameters of one mean-field run.

    Declared once, like :class:`granulargas.SimulationParams`: the section below, the options
    of ``granulargas meanfield``, the sweep keys and ``docs/parameters.md`` come from the
    declarations. ``q = 0`` is the undriven gas: elastic (``eta = 1``) or freely cooling
    (homogeneous cooling state: the series records its decay); ``eta = 1`` with ``q > 0`` has
    no steady state and is refused.

    The particle models (``restitution``, ``beta``/``inertia``, ``species``) share the
    engine's names and meanings; any of them selects the particle-model kernel
    (:mod:`granulargas._core.meanfield_models`), the defaults keep the paper's kernel.
    """

    #: The declarations of the fields, by name (set by :func:`~granulargas.api.declare.declared`).
    PARAMS: ClassVar[dict[str, Param]]

    n: int = param(1000, "int", "Number of disks.", lo=2)
    eta: float = param(0.8, "float", "Coefficient of restitution.", lo=0.0, hi=1.0)
    q: float = param(
        1.0,
        "float",
        "Heatings per particle collision, heatings / (2 pair collisions).",
        lo=0.0,
        hi=Q_MAX,
    )
    kick: float = param(
        1.0,
        "float",
        "Standard deviation of each velocity component of a heating kick.",
        lo=0.0,
        hi=1e100,
        lo_open=True,
        unit="velocity",
    )
    kernel: str = param(
        "maxwell",
        "choice",
        "Pair selection: uniform over pairs (the paper's) "
        "or with probability proportional to |v_i - v_j| (hard disks).",
        choices=tuple(KERNELS),
    )
    collisions: int | None = param(
        None,
        "int",
        "Pair collisions in the sampling phase.",
        lo=0,
        none_means="500 n (1000 per particle)",
    )
    sample_every: int | None = param(
        None,
        "int",
        "Pair collisions between sampling frames.",
        lo=1,
        none_means="n // 2 (one collision per particle)",
    )
    warmup_collisions: int | None = param(
        None,
        "int",
        "Pair collisions before sampling starts.",
        lo=0,
        none_means="n/2 max(40, 30 / (1 - eta^2)): ten energy relaxation times",
    )
    nbins: int = param(400, "int", "Velocity-histogram bins.", lo=2)
    vmax_sigma: float = param(
        10.0,
        "float",
        "Histogram half-range in units of the predicted sigma_x = sqrt(T) (particle models: "
        "the T after the warm-up, or the initial T in free cooling).",
        lo=0.0,
        hi=1e6,
        lo_open=True,
    )
    initial: str = param(
        "gaussian",
        "choice",
        "Initial velocities: Gaussian, or one speed in "
        "random directions (then zero momentum and the initial temperature "
        "exactly).",
        choices=INITIAL_STATES,
    )
    initial_temperature: float | None = param(
        None,
        "float",
        "Initial temperature.",
        lo=0.0,
        hi=1e200,
        lo_open=True,
        none_means="the predicted steady temperature (1 without a prediction)",
        unit="energy",
    )
    restitution: str = shared.restitution()
    threshold_speed: float | None = shared.threshold_speed()
    delta: float | None = shared.delta()
    beta: float = shared.beta()
    inertia: float = shared.inertia()
    species: tuple | None = param(
        None,
        "species",
        "Mixture: species as fraction:radius:mass records (TOML [[species]] tables); counts "
        "by largest remainder of fraction * n; radii relative to the first species' (a "
        "pair's collision rate is proportional to r_i + r_j).",
        none_means="one species, radius 1, mass 1",
    )

    eta_species: tuple | None = shared.eta_species()
    kick_scaling: str = param(
        "velocity",
        "choice",
        "Heating of particles of unequal mass: equal velocity kicks (std kick), or equal "
        "momentum kicks (velocity kick std kick / m).",
        choices=KICK_SCALINGS,
    )

    def __post_init__(self):
        check_fields(self)
        if self.kick_scaling != "velocity" and self.species is None:
            raise ParameterError(
                "kick_scaling='momentum' applies only with species (particles of unequal "
                "mass): leave it out"
            )
        if self.q > 0.0 and self.elastic:
            raise ParameterError(
                f"eta = 1 with q = {self.q!r} > 0 has no steady state (the energy grows without "
                "bound); use eta in [0, 1), or q = 0 for the undriven gas"
            )
        if self.restitution == "threshold" and self.threshold_speed is None:
            raise ParameterError("restitution='threshold' needs threshold_speed (a speed > 0)")
        if self.inertia != 0.5 and self.beta == -1.0:
            raise ParameterError(
                f"inertia applies only to rough disks (beta > -1), got inertia={self.inertia!r}: "
                "leave it out"
            )
        if self.restitution == "viscoelastic":
            if self.delta is None:
                raise ParameterError("restitution='viscoelastic' needs delta (a number >= 0)")
            if self.eta != self.PARAMS["eta"].default:
                raise ParameterError(
                    "eta does not apply with restitution='viscoelastic' (delta sets the "
                    f"restitution): leave eta at {self.PARAMS['eta'].default}, got {self.eta}"
                )
        if self.eta_species is not None:
            _check_eta_species(self)
        if self.species is not None and min(self.species_counts) < 1:
            raise ParameterError(
                f"species: every species needs at least one particle, got counts "
                f"{self.species_counts} for n={self.n}; increase n or the small fractions"
            )

    # -- derived values ----------------------------------------------------------------------
    @property
    def eta_mean(self) -> float:
        """The typical normal restitution, for the warm-up length: ``eta``, or with
        ``eta_species`` sqrt(sum_ab x_a x_b eta_ab^2) (as ``SimulationParams.eta_mean``)."""
        if self.eta_species is None or self.species is None:
            return self.eta
        x = [sp.fraction for sp in self.species]
        size = len(x)
        mean2 = math.fsum(
            x[a] * x[b] * self.eta_species[a][b] ** 2 for a in range(size) for b in range(size)
        )
        return math.sqrt(min(mean2, 1.0))

    @property
    def elastic(self) -> bool:
        """Whether every collision conserves energy (eta = 1 or delta = 0, and beta = +-1)."""
        if self.restitution == "viscoelastic":
            normal = self.delta == 0.0
        elif self.eta_species is not None:
            normal = all(e == 1.0 for row in self.eta_species for e in row)
        else:
            normal = self.eta == 1.0
        return normal and abs(self.beta) == 1.0

    @property
    def models(self) -> bool:
        """Whether a particle model is on (then the particle-model kernel runs)."""
        return self.restitution != "constant" or self.beta > -1.0 or self.species is not None

    @property
    def species_counts(self) -> tuple[int, ...]:
        """Particles per species: floor(fraction * n), the remainder by largest remainders
        (ties: the earlier species), as the engine's; one species: (n,)."""
        if self.species is None:
            return (self.n,)
        exact = [sp.fraction * self.n for sp in self.species]
        counts = [math.floor(x) for x in exact]
        order = sorted(range(len(exact)), key=lambda k: (-(exact[k] - counts[k]), k))
        for k in order[: max(self.n - sum(counts), 0)]:
            counts[k] += 1
        return tuple(counts)

    @property
    def species_table(self) -> np.ndarray:
        """(S, 3 + S) mass, radius (first species' = 1), moment of inertia kappa m r^2, and
        the row of the restitution matrix (``eta_species``, or ``eta`` for every pair)."""
        if self.species is None:
            rows = [(1.0, 1.0)]
        else:
            r0 = self.species[0].radius
            rows = [(sp.mass, sp.radius / r0) for sp in self.species]
        size = len(rows)
        etas = (
            np.asarray(self.eta_species, dtype=np.float64)
            if self.eta_species is not None
            else np.full((size, size), self.eta)
        )
        base = np.array([(m, r, self.inertia * m * r * r) for m, r in rows], dtype=np.float64)
        return np.concatenate([base, etas], axis=1)

    @property
    def q_pair(self) -> float:
        """Heatings per pair collision, ``2 q`` (the paper's ``H / C``)."""
        return 2.0 * self.q

    @property
    def p_heat(self) -> float:
        """Probability that an event is a heating, ``q_pair / (1 + q_pair)``."""
        return self.q_pair / (1.0 + self.q_pair)

    @property
    def collisions_resolved(self) -> int:
        if self.collisions is not None:
            return self.collisions
        return DEFAULT_COLLISIONS_PER_PARTICLE * self.n // 2

    @property
    def sample_every_resolved(self) -> int:
        return self.sample_every if self.sample_every is not None else max(1, self.n // 2)

    @property
    def warmup_resolved(self) -> int:
        if self.warmup_collisions is not None:
            return self.warmup_collisions
        if self.q == 0.0 and not self.elastic:
            return 0  # free cooling: the decay from the initial state is what is sampled
        per_particle = float(MIN_WARMUP_PER_PARTICLE)
        eta = self.eta_mean
        if eta < 1.0:
            per_particle = max(per_particle, WARMUP_RELAXATION_TIMES * 3.0 / (1.0 - eta**2))
        return math.ceil(per_particle * self.n / 2)

    @property
    def bound_every(self) -> int:
        """Collisions between exact recomputations of the hard-disk speed bound (O(N) each)."""
        return self.n

    @property
    def temperature_theory(self) -> float:
        """Predicted steady temperature: exact for "maxwell", first Sonine for "hard-disk"."""
        if self.q == 0.0 or self.models:
            return float("nan")
        if self.kernel == "maxwell":
            return steady_temperature(self.n, self.eta, self.q, self.kick)
        return hard_disk_temperature(self.n, self.eta, self.q, self.kick)

    def to_dict(self) -> dict:
        """All parameters with the defaults resolved (what a result file records)."""
        return {
            "n": self.n,
            "eta": self.eta,
            "q": self.q,
            "q_pair": self.q_pair,
            "p_heat": self.p_heat,
            "kick": self.kick,
            "kernel": self.kernel,
            "collisions": self.collisions_resolved,
            "sample_every": self.sample_every_resolved,
            "warmup_collisions": self.warmup_resolved,
            "nbins": self.nbins,
            "vmax_sigma": self.vmax_sigma,
            "initial": self.initial,
            "initial_temperature": self.initial_temperature,
            "bound_every": self.bound_every,
            "restitution": self.restitution,
            "threshold_speed": self.threshold_speed,
            "delta": self.delta,
            "beta": self.beta,
            "inertia": self.inertia,
            "species": None if self.species is None else [sp._asdict() for sp in self.species],
            "eta_species": None
            if self.eta_species is None
            else [list(row) for row in self.eta_species],
        }


def _check_eta_species(params) -> None:
    """The restitution matrix needs species and one row per species; it replaces eta.

    Shared by :class:`MeanFieldParams` and :class:`~granulargas.api.params.SimulationParams`.
    """
    if params.species is None:
        raise ParameterError(
            "eta_species applies only with species (a mixture): give species, or use eta"
        )
    size = len(params.species)
    matrix = params.eta_species or ()
    if len(matrix) != size:
        raise ParameterError(
            f"eta_species must be a {size} x {size} matrix (one row and column per species), "
            f"got {len(matrix)} x {len(matrix)}"
        )
    if params.eta != params.PARAMS["eta"].default:
        raise ParameterError(
            "eta does not apply with eta_species (the matrix sets every pair's restitution): "
            f"leave eta at {params.PARAMS['eta'].default}, got {params.eta}"
        )


# -- theory ----------------------------------------------------------------------------------
def steady_temperature(n: int, eta: float, q: float, kick: float) -> float:
    """Exact steady centre-of-mass temperature of the Maxwell-kernel model.

    ``T = 3 q_pair kick^2 (n - 1)^2 / (2 (1 - eta^2) n^2)`` with ``q_pair = 2 q``: every
    collision removes on average ``2 (1 - eta^2) E / (3 (n - 1))`` of the centre-of-mass energy
    ``E`` and every kick adds ``kick^2 (n - 1) / n`` to it (derivation in ``docs/meanfield.md``).
    It is the mean over frames taken just before collisions, i.e. the time average.

    Parameters
    ----------
    n : int
        Number of disks.
    eta : float
        Coefficient of restitution, < 1.
    q : float
        Heatings per particle collision.
    kick : float
        Kick standard deviation per component.

    Returns
    -------
    float
        The temperature ``<|v - V|^2> / 2``.
    """
    return 3.0 * (2.0 * q) * kick**2 * (n - 1) ** 2 / (2.0 * (1.0 - eta**2) * n**2)


def maxwell_a2(eta: float, q: float) -> float:
    """Sonine coefficient a2 of the Maxwell-kernel model for N -> infinity, exact.

    For uniform pair selection the fourth-moment equation closes; with Gaussian kicks,
    ``a2 = (1 + eta) (1 - eta)^2 (2 + 10 / (3 q_pair)) / (10 - 8 eta + eta^2 - eta^3)``,
    ``q_pair = 2 q`` (derivation in ``docs/meanfield.md``). It grows like ``1 / q`` as q -> 0.

    Parameters
    ----------
    eta : float
        Coefficient of restitution.
    q : float
        Heatings per particle collision, > 0.

    Returns
    -------
    float
        ``a2 = <v^4> / (2 <v^2>^2) - 1``; the kurtosis of one component is ``3 (1 + a2)``.
    """
    q_pair = 2.0 * q
    a = eta
    return (1 + a) * (1 - a) ** 2 * (2.0 + 10.0 / (3.0 * q_pair)) / (10 - 8 * a + a**2 - a**3)


def hard_disk_sonine_a2(eta: float, eps: float = 0.0) -> float:
    """First-Sonine a2 of driven inelastic hard disks (van Noije & Ernst 1998, d = 2).

    ``a2 = 16 (1 - eta) (1 - 2 eta^2 + 8 eps) / (185 - 153 eta + 30 eta^2 (1 - eta)
    - 24 (1 - eta) eps)``. ``eps = 0`` is white-noise heating, van Noije & Ernst's
    ``16 (1-a)(1-2a^2) / (73 + 56d - 24 d a - 105 a + 30 (1-a) a^2)`` at d = 2; ``eps =
    kick^2 / (2 T)`` corrects for discrete Gaussian kicks, whose fourth moment adds
    ``8 kick^4`` per kick beyond the white-noise value (derivation in ``docs/meanfield.md``).

    Parameters
    ----------
    eta : float
        Coefficient of restitution.
    eps : float
        ``kick^2 / (2 T)``; 0 for white noise.

    Returns
    -------
    float
        The Sonine coefficient a2 (linearised first Sonine approximation).
    """
    a = eta
    return (
        16.0
        * (1 - a)
        * (1 - 2 * a**2 + 8 * eps)
        / (185 - 153 * a + 30 * a**2 * (1 - a) - 24 * (1 - a) * eps)
    )


def hard_disk_temperature(n: int, eta: float, q: float, kick: float) -> float:
    """Steady temperature of the hard-disk-kernel model in the first Sonine approximation.

    Balance of ``kick^2 (n - 1) / n`` per kick against ``(1 - eta^2) T (1 + 3 a2 / 16) /
    (1 - a2 / 16)`` per collision (the loss is weighted by ``<|g|^3> / <|g|>``), with a2 from
    :func:`hard_disk_sonine_a2`; finite-N corrections to pair averages are neglected. Where the
    kicks are not small (``kick^2 / 2T > SONINE_EPS_MAX``, i.e. small q) the Sonine a2 is
    meaningless and the Gaussian value (a2 = 0) is used. An estimate for the histogram range and
    the initial state (within a few per cent at large q), not an exact result.
    """
    base = 2.0 * q * kick**2 * (n - 1) / (n * (1.0 - eta**2))
    t = base
    for _ in range(4):  # a2 depends on T only through eps = kick^2 / 2T; converges at once
        eps = kick**2 / (2.0 * t)
        a2 = hard_disk_sonine_a2(eta, eps) if eps <= SONINE_EPS_MAX else 0.0
        t = base * (1.0 - a2 / 16.0) / (1.0 + 3.0 * a2 / 16.0)
    return t


# -- the run ---------------------------------------------------------------------------------
def initial_velocities(params: MeanFieldParams, rng: np.random.Generator) -> np.ndarray:
    """Initial velocities (n, 2): zero total momentum, exactly the initial temperature.

    Parameters
    ----------
    params : MeanFieldParams
        Uses ``n``, ``initial`` and ``initial_temperature``.
    rng : numpy.random.Generator
        Consumed: ``2 n`` normals ("gaussian") or ``n`` uniforms ("monokinetic").

    Returns
    -------
    (n, 2) float64 ndarray
    """
    n = params.n
    t0 = params.initial_temperature
    if t0 is None:
        t0 = params.temperature_theory if params.q > 0 else 1.0
    if params.initial == "gaussian":
        vel = rng.standard_normal((n, 2))
    else:
        phi = 2.0 * np.pi * rng.random(n)
        vel = np.column_stack((np.cos(phi), np.sin(phi)))
    vel -= vel.mean(axis=0)
    ke = 0.5 * float(np.sum(vel * vel))
    if ke > 0.0:
        vel *= math.sqrt(n * t0 / ke)
    return np.ascontiguousarray(vel, dtype=np.float64)


def _batch_means(x: np.ndarray, nbatches: int = N_BATCHES) -> np.ndarray:
    """Means of ``nbatches`` equal consecutive blocks of the rows of ``x`` (leftover dropped)."""
    size = x.shape[0] // nbatches
    return x[: size * nbatches].reshape(nbatches, size, *x.shape[1:]).mean(axis=1)


def _statistics(series: np.ndarray, n: int) -> dict:
    """Batch-means standard errors of T and a2 from the per-frame sums."""
    out = {"temperature_stderr": float("nan"), "a2_stderr": float("nan")}
    if series.shape[0] < 2 * N_BATCHES:
        return out
    ke = series[:, _k.SER_KINETIC_ENERGY]
    v4 = series[:, _k.SER_SUM_V4]
    b_ke = _batch_means(ke)
    b_v4 = _batch_means(v4)
    t_b = b_ke / n
    m2 = 2.0 * b_ke / n
    a2_b = (b_v4 / n) / (2.0 * m2**2) - 1.0
    out["temperature_stderr"] = float(np.std(t_b, ddof=1) / math.sqrt(N_BATCHES))
    out["a2_stderr"] = float(np.std(a2_b, ddof=1) / math.sqrt(N_BATCHES))
    return out


def meanfield(
    params: MeanFieldParams | None = None,
    *,
    seed: int | None = None,
    progress: bool = False,
    **kwargs,
) -> Result:
    """Run the van Zon & MacKintosh mean-field model.

    Parameters
    ----------
    params : MeanFieldParams, optional
        Parameters; ``kwargs`` (the fields of :class:`MeanFieldParams`) build them or override
        fields of ``params``.
    seed : int, optional
        Non-negative seed of ``numpy.random.SeedSequence``. None draws fresh entropy; the seed
        used is recorded in ``result.params["seed"]`` either way.
    progress : bool
        Show a progress bar (tqdm, on stderr). It never changes the result.
    **kwargs
        Fields of :class:`MeanFieldParams`.

    Returns
    -------
    Result
        ``kind = "meanfield"``. ``scalars``: ``q`` and ``q_pair`` (realised in the sampling
        phase), ``collisions`` and ``heatings`` (sampling phase), ``warmup_collisions``,
        ``warmup_heatings``, ``temperature`` (centre-of-mass frame, mean over frames) with
        ``temperature_stderr`` (batch means) and ``temperature_theory``, ``a2_stderr`` and
        ``a2_theory``, ``kinetic_energy_initial``, ``kinetic_energy_final``, ``energy_injected``
        and ``energy_dissipated`` (whole run, centre-of-mass frame, so that final - initial =
        injected - dissipated), ``candidates`` and ``acceptance`` (pair candidates examined),
        ``collisions_per_s`` (kernel time of warm-up and sampling, compilation excluded),
        ``kernel_time_s``, ``wall_time_s``. ``histogram``: pooled v_x, v_y in the c.o.m. frame on
        ``nbins`` bins over ``±vmax_sigma * sqrt(temperature_theory)``. ``series`` (one entry per
        frame): ``collisions``, ``heatings`` (counted from the start of the run),
        ``kinetic_energy`` and ``sum_v4`` (c.o.m. frame). ``state``: ``velocities`` (n, 2).

    Raises
    ------
    ParameterError
        If a parameter is outside its allowed range (the message names it); a ``ValueError``.
    """
    t_start = time.perf_counter()
    if params is None:
        params = MeanFieldParams(**kwargs)
    elif kwargs:
        params = dataclasses.replace(params, **kwargs)
    if not isinstance(params, MeanFieldParams):
        raise TypeError(f"params must be a MeanFieldParams, got {type(params).__name__}")
    check_meanfield(params)
    if seed is None:
        seed = int(cast(int, np.random.SeedSequence().entropy))
    else:
        seed = SEED.check(seed)
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed)))

    n = params.n
    warmup = params.warmup_resolved
    collisions = params.collisions_resolved
    every = params.sample_every_resolved
    t_theory = params.temperature_theory
    t_scale = t_theory if math.isfinite(t_theory) else (params.initial_temperature or 1.0)
    vmax = params.vmax_sigma * math.sqrt(t_scale)
    hist = VelocityHistogram.empty(vmax, params.nbins)
    frames = -(-collisions // every)  # ceil: frames at warmup + k * every < warmup + collisions
    series = np.zeros((frames, _k.N_SERIES), dtype=np.float64)

    models = params.models
    kernel = KERNELS[params.kernel]
    istate, fstate = _k.new_state()
    if models:
        spec = params.species_table
        sp = np.repeat(np.arange(spec.shape[0], dtype=np.int64), params.species_counts)
        series = np.zeros((frames, _km.n_series(spec.shape[0])), dtype=np.float64)
        vel, omega = initial_state_models(params, sp, spec, rng)
        ebuf = np.zeros(spec.shape[0] + 1)
        _km.energies(vel, omega, sp, spec, int(params.beta > -1.0), ebuf)
        ke_initial = float(ebuf[1:].sum())
        rot_initial = float(ebuf[0])
        law = LAWS[params.restitution]
        mpar = np.zeros(_km.N_MPAR)
        mpar[_km.MP_ETA] = params.eta
        mpar[_km.MP_THRESHOLD] = params.threshold_speed or 0.0
        mpar[_km.MP_DELTA] = params.delta or 0.0
        mpar[_km.MP_BETA] = params.beta
        vtab = viscoelastic_table() if law == _km.LAW_VISCOELASTIC else np.zeros(1)
        rough = int(params.beta > -1.0)
    else:
        vel = initial_velocities(params, rng)
        ke_initial = float(_s.kinetic_energy_com(vel))
        rot_initial = 0.0
    # the kernels' own generator, seeded from this run's Generator after the initial state
    rs = _rng.seed_state(rng)

    def kernel_call(count: int) -> None:
        if models:
            _km.run_events_models(
                vel,
                omega,
                sp,
                spec,
                rs,
                count,
                params.p_heat,
                params.kick,
                kernel,
                law,
                rough,
                mpar,
                vtab,
                params.bound_every,
                every,
                istate,
                fstate,
                hist.counts,
                hist.lo,
                hist.inv_width,
                hist.moments,
                series,
                ebuf,
                int(params.kick_scaling == "momentum"),
            )
            return
        _k.run_events(
            vel,
            rs,
            count,
            params.p_heat,
            params.kick,
            params.eta,
            kernel,
            params.bound_every,
            every,
            istate,
            fstate,
            hist.counts,
            hist.lo,
            hist.inv_width,
            hist.moments,
            series,
        )

    def run(count: int, bar) -> float:
        spent = 0.0
        while count > 0:
            chunk = min(count, CHUNK_COLLISIONS)
            t0 = time.perf_counter()
            kernel_call(chunk)
            spent += time.perf_counter() - t0
            count -= chunk
            if bar is not None:
                bar.update(chunk)
        return spent

    # First calls compile or load the kernels from Numba's cache: timed apart.
    t0 = time.perf_counter()
    if models:
        _km.init_state_models(vel, sp, spec, istate, fstate, -1, params.bound_every)
    else:
        _k.init_state(vel, istate, fstate, -1, params.bound_every)
    kernel_call(0)
    compile_time = time.perf_counter() - t0

    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=warmup + collisions, unit="coll", unit_scale=True, file=sys.stderr)
    try:
        kernel_time = run(warmup, bar)
        warmup_heatings = int(istate[_k.IST_HEATINGS])
        if models and params.q > 0.0 and warmup > 0:
            # no predicted steady temperature: the histogram's range from the warmed-up one
            t_warm = float(_km.energies(vel, omega, sp, spec, 0, ebuf)) / n
            if t_warm > 0.0:
                hist = VelocityHistogram.empty(params.vmax_sigma * math.sqrt(t_warm), params.nbins)
        istate[_k.IST_NEXT_SAMPLE] = istate[_k.IST_COLLISIONS] if collisions > 0 else -1
        kernel_time += run(collisions, bar)
    finally:
        if bar is not None:
            bar.close()
    if istate[_k.IST_FRAMES] != frames:  # the kernel raises on overflow; this catches underflow
        raise RuntimeError(f"meanfield: {istate[_k.IST_FRAMES]} frames taken, {frames} expected")
    hist.frames = frames

    total_collisions = int(istate[_k.IST_COLLISIONS])
    heatings = int(istate[_k.IST_HEATINGS]) - warmup_heatings
    q_pair = heatings / collisions if collisions > 0 else float("nan")
    temperature = hist.temperature if hist.samples > 0 else float("nan")
    candidates = int(istate[_k.IST_CANDIDATES])
    if params.q == 0.0 and not params.elastic:
        a2_theory = float("nan")  # free cooling: frames of a cooling gas, no steady a2
    elif params.q == 0.0:
        a2_theory = 0.0  # the undriven elastic gas relaxes to a Maxwellian
    elif params.eta_species is not None:
        a2_theory = float("nan")  # the one-species theories have one eta
    elif params.kernel == "maxwell":
        a2_theory = maxwell_a2(params.eta, params.q)
    elif math.isfinite(temperature) and params.kick**2 / (2.0 * temperature) <= SONINE_EPS_MAX:
        a2_theory = hard_disk_sonine_a2(params.eta, params.kick**2 / (2.0 * temperature))
    else:
        a2_theory = float("nan")  # no theory quoted: Sonine needs small kicks (large q)

    stats = _statistics(series, n)
    scalars = {
        "q": q_pair / 2.0,
        "q_pair": q_pair,
        "collisions": collisions,
        "heatings": heatings,
        "warmup_collisions": warmup,
        "warmup_heatings": warmup_heatings,
        "temperature": temperature,
        "temperature_stderr": stats["temperature_stderr"],
        "temperature_theory": t_theory,
        "a2_stderr": stats["a2_stderr"],
        "a2_theory": a2_theory,
        "kinetic_energy_initial": ke_initial,
        "kinetic_energy_final": float(_s.kinetic_energy_com(vel)),
        "energy_injected": float(fstate[_k.FST_INJECTED]),
        "energy_dissipated": float(fstate[_k.FST_DISSIPATED]),
        "candidates": candidates,
        "acceptance": total_collisions / candidates if candidates > 0 else float("nan"),
        "collisions_per_s": total_collisions / kernel_time if kernel_time > 0 else float("nan"),
        "kernel_time_s": kernel_time,
    }
    extra_series = {}
    if models:
        # the mass-weighted c.o.m. kinetic energy per particle (the histogram's moments are
        # unweighted)
        if frames:
            scalars["temperature"] = float(series[:, _k.SER_KINETIC_ENERGY].mean() / n)
        scalars.update(_model_scalars(params, vel, omega, sp, spec, series, fstate, rot_initial))
        scalars["kinetic_energy_final"] = float(_km.energies(vel, omega, sp, spec, 1, ebuf))
        extra_series = {
            "time": series[:, _km.SER_TIME].copy(),
            "rotational_energy": series[:, _km.SER_ROTATIONAL].copy(),
            "species_kinetic_energy": series[:, _km.SER_SPECIES :].copy(),
        }
    wall = time.perf_counter() - t_start
    scalars["wall_time_s"] = wall
    return Result(
        kind="meanfield",
        params={**params.to_dict(), "seed": seed},
        scalars=scalars,
        histogram=hist,
        series={
            "collisions": series[:, _k.SER_COLLISIONS].astype(np.int64),
            "heatings": series[:, _k.SER_HEATINGS].astype(np.int64),
            "kinetic_energy": series[:, _k.SER_KINETIC_ENERGY].copy(),
            "sum_v4": series[:, _k.SER_SUM_V4].copy(),
            **extra_series,
        },
        state={"velocities": vel, **({"omega": omega, "species": sp} if models else {})},
        meta={
            "version": __version__,
            "created": datetime.now(UTC).isoformat(timespec="seconds"),
            "wall_time_s": wall,
            "compile_time_s": compile_time,
            "numba_version": _numba_version(),
            "numpy_version": np.__version__,
        },
    )


def initial_state_models(
    params: MeanFieldParams, sp: np.ndarray, spec: np.ndarray, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Velocities (n, 2) and spins (n,) of the particle-model kernel.

    Every species at the initial temperature T0 (Gaussian with variance T0 / m per component,
    or one speed sqrt(2 T0 / m) in random directions), zero total momentum sum m v, rescaled
    to the c.o.m. kinetic energy n T0 exactly; rough disks get Gaussian spins with I<w^2> = T0
    (equipartition), drawn after the velocities; smooth disks zero spins (never used).
    """
    n = params.n
    t0 = params.initial_temperature
    if t0 is None:
        t0 = 1.0
    m = spec[sp, 0]
    if params.initial == "gaussian":
        vel = rng.standard_normal((n, 2)) / np.sqrt(m)[:, None]
    else:
        phi = 2.0 * np.pi * rng.random(n)
        vel = np.column_stack((np.cos(phi), np.sin(phi))) / np.sqrt(m)[:, None]
    vel -= (m[:, None] * vel).sum(axis=0) / m.sum()
    ke = 0.5 * float(np.sum(m[:, None] * vel * vel))
    if ke > 0.0:
        vel *= math.sqrt(n * t0 / ke)
    omega = np.zeros(n)
    if params.beta > -1.0:
        inertia = spec[sp, 2]
        omega = rng.standard_normal(n) * np.sqrt(t0 / inertia)
    return np.ascontiguousarray(vel, dtype=np.float64), omega


def _model_scalars(params, vel, omega, sp, spec, series, fstate, rot_initial) -> dict:
    """Summary keys of the particle models (the engine's names)."""
    frames = series.shape[0]
    rough = params.beta > -1.0
    ebuf = np.zeros(spec.shape[0] + 1)
    _km.energies(vel, omega, sp, spec, 1, ebuf)
    counts = params.species_counts
    out: dict = {
        "time": float(fstate[_k.FST_TIME]),
        "rotational_energy_initial": rot_initial,
        "rotational_energy_final": float(ebuf[0]),
        # I<w^2> per rotational degree of freedom (one per disk), mean over frames
        "temperature_rotational": float(
            2.0 * series[:, _km.SER_ROTATIONAL].mean() / params.n if frames and rough else "nan"
        ),
        "temperature_rotational_final": 2.0 * float(ebuf[0]) / params.n if rough else math.nan,
    }
    rows = []
    for s in range(spec.shape[0]):
        e_s = series[:, _km.SER_SPECIES + s]
        rows.append(
            {
                "n": int(counts[s]),
                "radius": float(spec[s, 1]),
                "mass": float(spec[s, 0]),
                # m<|v - V|^2>/2 of the species per particle (kinetic energy per particle)
                "temperature": float(e_s.mean() / counts[s]) if frames else math.nan,
                "temperature_final": float(ebuf[1 + s] / counts[s]),
            }
        )
    out["species"] = rows
    return out


def _numba_version() -> str:
    import numba

    return numba.__version__
