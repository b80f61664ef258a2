"""Validated, frozen parameter objects for event-driven runs."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import ClassVar

from granulargas.api.declare import Param, Species, check_fields, declared, param  # noqa: F401
from granulargas.errors import ParameterError

GEOMETRIES = ("periodic", "circle")
HEATINGS = ("none", "uniform", "boundary")
WALL_KICKS = ("halfnormal", "fixed", "exponential", "thermal")
#: The engine's code of each wall rule (``_core.layout.I_WALL_KICK``; 0 is the elastic wall).
WALL_KICK_CODES = {"halfnormal": 1, "fixed": 2, "exponential": 3, "thermal": 4}
RESTITUTIONS = ("constant", "threshold", "viscoelastic")
KICK_SCALINGS = ("velocity", "momentum")
#: Largest area fraction accepted at all (hexagonal close packing is pi / sqrt(12) = 0.9069).
PHI_MAX = 0.85
#: The ways to give the length of the sampling phase; at most one may be given.
RUN_LENGTHS = ("collisions", "collisions_per_disk", "time", "samples")
#: The root seed of a run (event-driven or mean-field); not a field of the parameter classes,
#: so that one parameter set can be run with many seeds.
SEED = Param(
    "seed",
    "int",
    None,
    "Root seed of the run's random streams.",
    lo=0,
    none_means="drawn from the operating system and recorded",
)


@declared
@dataclass(frozen=True)
class SimulationParams:
    """Everything that defines an event-driven run (the seed is passed separately).

    Every field is declared once, with :func:`granulargas.api.declare.param`; the
    ``Parameters`` section below, the command-line options, the TOML and sweep keys and the
    table in ``docs/parameters.md`` are generated from those declarations.
    """

    #: The declarations of the fields, by name (set by :func:`~granulargas.api.declare.declared`).
    PARAMS: ClassVar[dict[str, Param]]

    n: int = param(350, "int", "Number of disks.", lo=2)
    phi: float = param(
        0.05,
        "float",
        "Area fraction: sum of pi r_i^2 / L^2 (periodic) or of r_i^2 / R^2 (circle).",
        lo=0.0,
        hi=PHI_MAX,
        lo_open=True,
    )
    eta: float = param(1.0, "float", "Coefficient of (normal) restitution.", lo=0.0, hi=1.0)
    geometry: str = param(
        "periodic",
        "choice",
        "Periodic square box, or circle of radius box_radius.",
        choices=GEOMETRIES,
    )
    heating: str = param(
        "none",
        "choice",
        "Energy input: none, random kicks to the disks "
        "(needs periodic), or kicks at the wall (needs circle).",
        choices=HEATINGS,
    )
    dt: float | None = param(
        None,
        "float",
        "Time between uniform-heating steps.",
        lo=0.0,
        lo_open=True,
        none_means="required for uniform heating",
        unit="time",
        applies={"heating": ("uniform",)},
    )
    kick: float = param(
        1.0,
        "float",
        "Uniform heating: std of a kick per velocity component; "
        "boundary heating: scale of the inward wall kick.",
        lo=0.0,
        hi=1e100,
        lo_open=True,
        unit="velocity",
        applies={"heating": ("uniform", "boundary")},
    )
    fraction: float = param(
        1.0,
        "float",
        "Fraction of the disks kicked at each uniform-heating "
        "step (a new random subset each step).",
        lo=0.0,
        hi=1.0,
        lo_open=True,
        applies={"heating": ("uniform",)},
    )
    wall_kick: str = param(
        "halfnormal",
        "choice",
        "Wall rule: specular reflection plus an "
        "inward kick |N(0, kick^2)|, exactly kick, or exponential of mean "
        "kick; or 'thermal': the outgoing velocity drawn afresh at "
        "wall_temperature (normal speed from the flux-weighted Maxwellian, "
        "tangential N(0, T_w)).",
        choices=WALL_KICKS,
        applies={"heating": ("boundary",)},
    )
    wall_temperature: float = param(
        1.0,
        "float",
        "Temperature T_w of the thermal wall (wall_kick='thermal').",
        lo=0.0,
        hi=1e200,
        lo_open=True,
        unit="energy",
        applies={"wall_kick": ("thermal",)},
    )
    ring: tuple = param(
        (0.4, 0.6),
        "pair",
        "Sampling ring R_IN,R_OUT: boundary heating samples the disks with R_IN < r <= R_OUT.",
        lo=0.0,
        unit="length",
        applies={"heating": ("boundary",)},
    )
    box_radius: float = param(
        1.0,
        "float",
        "Radius R of the circular container.",
        lo=0.0,
        hi=1e300,
        lo_open=True,
        unit="length",
        applies={"geometry": ("circle",)},
    )
    temperature: float = param(
        1.0,
        "float",
        "Initial temperature (Maxwellian, zero total momentum).",
        lo=0.0,
        hi=1e200,
        lo_open=True,
        unit="energy",
    )
    tc: float | None = param(
        None,
        "float",
        "TC-model time: a collision within tc of either "
        "disk's previous one is elastic; 0 switches it off.",
        lo=0.0,
        none_means="1e-5 initial Enskog mean free times",
        unit="time",
    )
    restitution: str = param(
        "constant",
        "choice",
        "Restitution law: eta for every "
        "collision, or 'threshold': collisions whose normal relative "
        "speed is below threshold_speed are elastic, or 'viscoelastic': "
        "eps(delta g_n^(1/5)) of viscoelastic disks (Brilliantov et al. 1996), "
        "eta unused.",
        choices=RESTITUTIONS,
    )
    delta: float | None = param(
        None,
        "float",
        "Dissipative constant delta of viscoelastic restitution: eps = 1 - C1 x + C2 x^2 - ... "
        "with x = delta g_n^(1/5) (units velocity^(-1/5)); 0 is elastic.",
        lo=0.0,
        hi=1e100,
        none_means="required with restitution='viscoelastic'",
        applies={"restitution": ("viscoelastic",)},
    )
    threshold_speed: float | None = param(
        None,
        "float",
        "Normal relative speed below which a collision is elastic (restitution='threshold').",
        lo=0.0,
        hi=1e200,
        lo_open=True,
        unit="velocity",
        none_means="required with restitution='threshold'",
        applies={"restitution": ("threshold",)},
    )
    warmup: object = param(
        "auto",
        "auto_float",
        "Simulated time discarded before sampling; "
        "'auto': until the temperature stops drifting (heated runs), none "
        "otherwise.",
        lo=0.0,
        unit="time",
    )
    collisions: int | None = param(
        None,
        "int",
        "Length of the sampling phase in pair collisions.",
        lo=0,
        none_means="see collisions_per_disk",
    )
    collisions_per_disk: float | None = param(
        None,
        "float",
        "Length of the sampling phase in collisions per disk, 2 C / N.",
        lo=0.0,
        none_means="100 unless another length is given",
    )
    time: float | None = param(
        None,
        "float",
        "Length of the sampling phase in simulated time.",
        lo=0.0,
        none_means="see collisions_per_disk",
        unit="time",
    )
    samples: int | None = param(
        None,
        "int",
        "Length of the sampling phase in velocity samples.",
        lo=0,
        none_means="see collisions_per_disk",
    )
    sample_dt: float | None = param(
        None,
        "float",
        "Interval between sampling instants.",
        lo=0.0,
        lo_open=True,
        none_means="dt (uniform heating), else half the mean time "
        "between collisions of a disk after the warm-up",
        unit="time",
    )
    nbins: int = param(480, "int", "Velocity-histogram bins over [-vmax, vmax].", lo=2)
    vmax_sigma: float = param(
        12.0,
        "float",
        "Histogram half-range in units of the sigma after "
        "the warm-up (rounded up to a power of sqrt 2).",
        lo=0.0,
        hi=1e6,
        lo_open=True,
    )
    vmax: float | None = param(
        None,
        "float",
        "Histogram half-range in velocity units (runs with the same vmax and nbins merge exactly).",
        lo=0.0,
        hi=1e200,
        lo_open=True,
        none_means="vmax_sigma sigmas",
        unit="velocity",
    )
    profile_bins: int = param(
        20,
        "int",
        "Radial bins of the area-fraction and temperature profiles.",
        lo=1,
        applies={"geometry": ("circle",)},
    )
    snapshots: int = param(
        1,
        "int",
        "Position/velocity snapshots spread evenly over the sampling phase (the last at its end).",
        lo=0,
    )
    species: tuple | None = param(
        None,
        "species",
        "Mixture: species as fraction:radius:mass records (TOML [[species]] tables); counts "
        "by largest remainder of fraction * n; periodic: radii in units of the first "
        "species' radius; circle: radii scaled together to give phi.",
        none_means="one species, radius 1 (periodic length unit), mass 1",
    )
    kick_scaling: str = param(
        "velocity",
        "choice",
        "Uniform heating of disks of unequal mass: equal velocity kicks (std kick), or equal "
        "momentum kicks (velocity kick std kick / m).",
        choices=KICK_SCALINGS,
        applies={"heating": ("uniform",)},
    )
    beta: float = param(
        -1.0,
        "float",
        "Tangential restitution of rough disks: -1 smooth (no spin), +1 perfectly rough.",
        lo=-1.0,
        hi=1.0,
    )
    inertia: float = param(
        0.5,
        "float",
        "Moment of inertia of a disk in units of m r^2 (kappa; 1/2 for a uniform disk).",
        lo=0.0,
        hi=1.0,
        lo_open=True,
    )
    wall_beta: float = param(
        -1.0,
        "float",
        "Tangential restitution at the circle's wall: -1 smooth, +1 perfectly rough.",
        lo=-1.0,
        hi=1.0,
        applies={"geometry": ("circle",)},
    )
    stall_ratio: float = param(
        1e-7,
        "float",
        "A block of events lasting less than this "
        "fraction of the running average block means inelastic "
        "collapse: the run stops with an error.",
        lo=0.0,
        hi=1.0,
    )

    def __post_init__(self):
        check_fields(self)
        if self.kick_scaling != "velocity" and self.species is None:
            raise ParameterError(
                "kick_scaling='momentum' applies only with species (disks of unequal mass): "
                "leave it out"
            )
        if self.inertia != 0.5 and self.beta == -1.0 and self.wall_beta == -1.0:
            raise ParameterError(
                f"inertia applies only to rough disks (beta > -1 or wall_beta > -1), got "
                f"inertia={self.inertia!r}: leave it out"
            )
        if self.wall_beta != -1.0 and self.wall_kick == "thermal" and self.heating == "boundary":
            raise ParameterError(
                "wall_beta applies only to reflecting walls, not to the thermal wall "
                "(wall_kick='thermal'): leave it out"
            )
        if self.species is not None:
            counts = self.species_counts
            if min(counts) < 1:
                raise ParameterError(
                    f"species: every species needs at least one disk, got counts {counts} "
                    f"for n={self.n}; increase n or the small fractions"
                )
        if self.heating != "none" and self.elastic and self.wall_kick != "thermal":
            raise ParameterError(
                "heating with eta = 1 has no steady state (the energy grows without bound): "
                "give eta in [0, 1), or a thermal wall (wall_kick='thermal')"
            )
        if self.restitution == "threshold" and self.threshold_speed is None:
            raise ParameterError("restitution='threshold' needs threshold_speed (a speed > 0)")
        if self.restitution == "viscoelastic":
            if self.delta is None:
                raise ParameterError("restitution='viscoelastic' needs delta (a number >= 0)")
            if self.eta != self.PARAMS["eta"].default:
                raise ParameterError(
                    "eta does not apply with restitution='viscoelastic' (delta sets the "
                    f"restitution): leave eta at {self.PARAMS['eta'].default}, got {self.eta}"
                )
        if self.heating == "uniform" and self.geometry != "periodic":
            raise ParameterError("heating='uniform' needs geometry='periodic'")
        if self.heating == "boundary" and self.geometry != "circle":
            raise ParameterError("heating='boundary' needs geometry='circle'")
        if self.heating == "uniform" and self.dt is None:
            raise ParameterError(
                "dt (time between heating steps) is required for uniform heating: give a number > 0"
            )
        if self.heating == "uniform" and self.fraction < 1.0 and self.heated_per_step < 2:
            raise ParameterError(
                f"fraction * n must be >= 2 (kicks sum to zero momentum), got "
                f"fraction={self.fraction}, n={self.n}"
            )
        r_in, r_out = self.ring
        if not r_in < r_out <= self.box_radius:
            raise ParameterError(
                f"ring must satisfy 0 <= r_in < r_out <= box_radius={self.box_radius}, "
                f"got {self.ring}"
            )
        if self.geometry == "circle" and not r_in < self.box_radius - self.radius:
            raise ParameterError(
                f"ring inner radius must be < R - r = {self.box_radius - self.radius:.6g} "
                f"(no disk centre lies beyond it), got {r_in}"
            )
        if self.geometry == "periodic" and self.box < 6.0 * self.radius_max * (1.0 + 1e-9):
            raise ParameterError(
                f"periodic box too small for its cell list: L = {self.box:.3g} r, need "
                f"L >= 6 r_max = {6.0 * self.radius_max:.3g}; increase n (now {self.n}) or "
                f"decrease phi (now {self.phi})"
            )
        lengths = [k for k in RUN_LENGTHS if getattr(self, k) is not None]
        if len(lengths) > 1:
            raise ParameterError(f"give at most one run length, got {', '.join(lengths)}")

    @property
    def elastic(self) -> bool:
        """Whether every pair collision is elastic (eta = 1, or viscoelastic with delta = 0)."""
        if self.restitution == "viscoelastic":
            return self.delta == 0.0
        return self.eta == 1.0

    # -- derived geometry ---------------------------------------------------------------------
    @property
    def radius(self) -> float:
        """Disk radius r that gives the requested area fraction (mixture: the first species')."""
        if self.species is not None:
            return self.species_radii[0]
        if self.geometry == "periodic":
            return 1.0  # length unit of the periodic box
        return self.box_radius * math.sqrt(self.phi / self.n)

    @property
    def species_counts(self) -> tuple[int, ...]:
        """Disks per species: floor(fraction * n), the remaining disks going one each to the
        largest remainders (ties: the earlier species); one species: (n,)."""
        if self.species is None:
            return (self.n,)
        exact = [sp.fraction * self.n for sp in self.species]
        counts = [math.floor(x) for x in exact]
        left = self.n - sum(counts)
        order = sorted(range(len(exact)), key=lambda k: (-(exact[k] - counts[k]), k))
        for k in order[: max(left, 0)]:
            counts[k] += 1
        return tuple(counts)

    @property
    def species_radii(self) -> tuple[float, ...]:
        """Radius of each species in the simulation's units."""
        if self.species is None:
            return (self.radius,)
        rel = [sp.radius / self.species[0].radius for sp in self.species]
        if self.geometry == "periodic":
            return tuple(rel)
        area = sum(c * r * r for c, r in zip(self.species_counts, rel, strict=True))
        scale = self.box_radius * math.sqrt(self.phi / area)
        return tuple(scale * r for r in rel)

    @property
    def species_masses(self) -> tuple[float, ...]:
        """Mass of each species (1 without species)."""
        if self.species is None:
            return (1.0,)
        return tuple(sp.mass for sp in self.species)

    @property
    def radius_max(self) -> float:
        """Largest disk radius."""
        return max(self.species_radii)

    @property
    def rough(self) -> bool:
        """Whether angular velocities matter (rough pair collisions or a rough wall)."""
        return self.beta > -1.0 or self.wall_beta > -1.0

    @property
    def box(self) -> float:
        """Side L of the periodic box, or radius R of the circle."""
        if self.geometry == "periodic":
            if self.species is not None:
                area = sum(
                    c * r * r for c, r in zip(self.species_counts, self.species_radii, strict=True)
                )
                return math.sqrt(math.pi * area / self.phi)
            return math.sqrt(self.n * math.pi / self.phi) * self.radius
        return self.box_radius

    @property
    def box_area(self) -> float:
        if self.geometry == "periodic":
            return self.box**2
        return math.pi * self.box_radius**2

    @property
    def heated_per_step(self) -> int:
        return max(1, round(self.fraction * self.n))

    def replace(self, **changes) -> SimulationParams:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        """Plain dict of the fields and the derived geometry, for result files and summaries."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.init}
        out["ring"] = list(self.ring)
        if self.species is not None:
            out["species"] = [sp._asdict() for sp in self.species]
        out["radius"] = self.radius
        out["box"] = self.box
        out["box_area"] = self.box_area
        return out

    @classmethod
    def from_dict(cls, data: dict) -> SimulationParams:
        """Rebuild from :meth:`to_dict`'s output (derived geometry keys are ignored)."""
        unknown = set(data) - set(cls.PARAMS) - {"radius", "box", "box_area"}
        if unknown:
            raise ParameterError(f"unknown parameter(s): {', '.join(sorted(unknown))}")
        return cls(**{k: cls.PARAMS[k].convert(v) for k, v in data.items() if k in cls.PARAMS})
