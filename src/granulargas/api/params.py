"""Validated, frozen parameter objects for event-driven runs."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import ClassVar

from granulargas.api import particle_params as shared
from granulargas.api.declare import (
    Param,
    Species,
    check_fields,
    declared,
    param,
    walls_sides,
)
from granulargas.api.particle_params import RESTITUTIONS  # noqa: F401 (re-exported)
from granulargas.errors import ParameterError

GEOMETRIES = ("periodic", "circle", "box")
HEATINGS = ("none", "uniform", "boundary")
WALL_KICKS = ("halfnormal", "fixed", "exponential", "thermal")
#: The engine's code of each wall rule (``_core.layout.I_WALL_KICK``; 0 is the elastic wall).
WALL_KICK_CODES = {"halfnormal": 1, "fixed": 2, "exponential": 3, "thermal": 4}
#: The kinds of a side of the box (``walls``); "periodic" only as a pair (``x`` or ``y``).
SIDE_KINDS = ("periodic", "elastic", "inelastic", "thermal", "kick", "vibrating")
#: The engine's code of each side kind (``_core.layout.SIDE_*``).
SIDE_CODES = {"periodic": -1, "elastic": 0, "inelastic": 1, "thermal": 2, "kick": 3, "vibrating": 4}
#: The sides of the box in the engine's order (``_core.layout.SIDE_LEFT`` ...).
SIDES = ("left", "right", "bottom", "top")
#: Side kinds that give the gas energy (a box with one is driven, like heating != 'none').
DRIVING_SIDES = ("thermal", "kick", "vibrating")
PROFILE_AXES = ("auto", "x", "y")
#: Waveforms of the vibrating sides (``_core.vibration.WAVE_*``, in this order).
WAVEFORMS = ("sine", "triangle")
KICK_SCALINGS = ("velocity", "momentum")
POLYDISPERSITIES = ("none", "uniform", "lognormal")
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
        "Periodic square box, circle of radius box_radius, or a W x H box whose sides are "
        "chosen one by one (walls).",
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
        applies={"kicked": (True,)},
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
        "tangential N(0, T_w)); also the kick of the box's kick sides.",
        choices=WALL_KICKS,
        applies={"kick_wall": (True,)},
    )
    wall_temperature: float = param(
        1.0,
        "float",
        "Temperature T_w of the thermal wall (wall_kick='thermal'), and of every thermal "
        "side of the box.",
        lo=0.0,
        hi=1e200,
        lo_open=True,
        unit="energy",
        applies={"thermal_wall": (True,)},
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
    box: tuple | None = param(
        None,
        "pair",
        "Box sides W,H in disk radii (geometry='box'); phi then follows from n and is not given.",
        lo=0.0,
        lo_open=True,
        none_means="a square of the area n pi r^2 / phi",
        unit="length",
        applies={"geometry": ("box",)},
    )
    walls: str | None = param(
        None,
        "walls",
        "Kind of each side of the box: x/y for both sides of an axis (periodic only so), "
        "left/right/bottom/top for one; sides left out are elastic. thermal sides are at "
        "wall_temperature, inelastic ones have restitution wall_eta, kick sides kick as "
        "wall_kick and kick say, vibrating ones move as amplitude, frequency, wall_phase and "
        "waveform say.",
        choices=SIDE_KINDS,
        none_means="elastic on every side",
        applies={"geometry": ("box",)},
    )
    gravity: tuple = param(
        (0.0, 0.0),
        "pair",
        "Gravity GX,GY: the acceleration of every disk (geometry='box').",
        unit="length/time^2",
        applies={"geometry": ("box",)},
    )
    wall_eta: float = param(
        0.9,
        "float",
        "Normal restitution of the box's inelastic sides.",
        lo=0.0,
        hi=1.0,
        applies={"inelastic_wall": (True,)},
    )
    amplitude: float = param(
        0.0,
        "float",
        "Amplitude A of the box's vibrating sides: each plate moves along its normal as "
        "A f(frequency t + wall_phase) about a mean plane A inside its side (so it sweeps "
        "[0, 2A] from the side), all sides in phase; elastic in the plate's frame.",
        lo=0.0,
        hi=1e300,
        unit="length",
        applies={"vibrating_wall": (True,)},
    )
    frequency: float = param(
        0.0,
        "float",
        "Angular frequency omega of the box's vibrating sides (Gamma = A omega^2 / |g|).",
        lo=0.0,
        hi=1e300,
        unit="1/time",
        applies={"vibrating_wall": (True,)},
    )
    wall_phase: float = param(
        0.0,
        "float",
        "Phase psi (rad) of the vibrating sides at t = 0.",
        lo=-1e6,
        hi=1e6,
        applies={"vibrating_wall": (True,)},
    )
    waveform: str = param(
        "sine",
        "choice",
        "Waveform f of the vibrating sides: sine, or triangle (piecewise linear, rising from "
        "-1 to 1 during the fraction rise of each period, 0 rising at phase 0).",
        choices=WAVEFORMS,
        applies={"vibrating_wall": (True,)},
    )
    rise: float = param(
        0.5,
        "float",
        "Triangle waveform: fraction of the period spent rising (0.5 symmetric, near 1 a "
        "sawtooth).",
        lo=0.0,
        hi=1.0,
        lo_open=True,
        hi_open=True,
        applies={"waveform": ("triangle",)},
    )
    profile_axis: str = param(
        "auto",
        "choice",
        "Axis of the box's profiles (number density, temperatures per bin) and of band: "
        "'auto' is the axis gravity mostly points along, y without gravity.",
        choices=PROFILE_AXES,
        applies={"geometry": ("box",)},
    )
    band: tuple | None = param(
        None,
        "pair",
        "Band Z0,Z1 of the profile axis (coordinates from the box's lower-left corner) in "
        "which the box's velocities are sampled, Z0 < z <= Z1.",
        lo=0.0,
        none_means="every disk",
        unit="length",
        applies={"geometry": ("box",)},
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
    restitution: str = shared.restitution()
    delta: float | None = shared.delta()
    threshold_speed: float | None = shared.threshold_speed()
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
        "Bins of the area-fraction and temperature profiles: radial (circle), along "
        "profile_axis (box).",
        lo=1,
        applies={"geometry": ("circle", "box")},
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
    beta: float = shared.beta()
    inertia: float = shared.inertia()
    wall_beta: float = param(
        -1.0,
        "float",
        "Tangential restitution at the circle's wall and at the box's elastic, inelastic and "
        "kick sides: -1 smooth, +1 perfectly rough.",
        lo=-1.0,
        hi=1.0,
        applies={"geometry": ("circle", "box")},
    )
    polydispersity: str = param(
        "none",
        "choice",
        "Continuous size distribution of the disks (mean radius = length unit), discretised "
        "into size_bins species of equal number: 'uniform' or 'lognormal' radii of relative "
        "std size_spread; excludes species.",
        choices=POLYDISPERSITIES,
    )
    size_spread: float = param(
        0.1,
        "float",
        "Relative standard deviation std(r) / mean(r) of the size distribution (uniform: "
        "< 1/sqrt(3), so that every radius is > 0).",
        lo=0.0,
        hi=10.0,
        lo_open=True,
        applies={"polydispersity": ("uniform", "lognormal")},
    )
    size_bins: int = param(
        16,
        "int",
        "Number of species the size distribution is discretised into (equal-number quantile "
        "bins, each at its bin's mean radius).",
        lo=1,
        hi=256,
        applies={"polydispersity": ("uniform", "lognormal")},
    )
    mass_exponent: float = param(
        2.0,
        "float",
        "Mass of a polydisperse disk (r / mean r)^mass_exponent (2: disks of one material "
        "in 2D; 3: spheres' masses).",
        lo=0.0,
        hi=10.0,
        applies={"polydispersity": ("uniform", "lognormal")},
    )
    eta_species: tuple | None = shared.eta_species()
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
        if self.polydispersity != "none":
            if self.species is not None:
                raise ParameterError(
                    f"species and polydispersity={self.polydispersity!r} exclude each other: "
                    "give a species table or a size distribution"
                )
            if self.polydispersity == "uniform" and self.size_spread * math.sqrt(3.0) >= 1.0:
                raise ParameterError(
                    f"size_spread must be < 1/sqrt(3) = {1.0 / math.sqrt(3.0):.6g} with "
                    f"polydispersity='uniform' (radii in (1 - sqrt(3) s, 1 + sqrt(3) s) must be "
                    f"> 0), got {self.size_spread}"
                )
            if self.geometry == "box":
                raise ParameterError(
                    "polydispersity is not available with geometry='box' yet (as species): "
                    "use the periodic box or the circle"
                )
            if self.size_bins > self.n:
                raise ParameterError(
                    f"size_bins must be <= n = {self.n} (every bin needs a disk), got "
                    f"{self.size_bins}"
                )
        if self.geometry == "box":
            self._check_box()
        if self.kick_scaling != "velocity" and self.mixture is None:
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
        if self.mixture is not None:
            counts = self.species_counts
            if min(counts) < 1:
                raise ParameterError(
                    f"species: every species needs at least one disk, got counts {counts} "
                    f"for n={self.n}; increase n or the small fractions"
                )
        if self.eta_species is not None:
            self._check_eta_species()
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
        if self.geometry == "periodic" and self.length < 6.0 * self.radius_max * (1.0 + 1e-9):
            raise ParameterError(
                f"periodic box too small for its cell list: L = {self.length:.3g} r, need "
                f"L >= 6 r_max = {6.0 * self.radius_max:.3g}; increase n (now {self.n}) or "
                f"decrease phi (now {self.phi})"
            )
        lengths = [k for k in RUN_LENGTHS if getattr(self, k) is not None]
        if len(lengths) > 1:
            raise ParameterError(f"give at most one run length, got {', '.join(lengths)}")

    def _check_eta_species(self) -> None:
        """The restitution matrix needs species and one row per species; it replaces eta."""
        if self.mixture is None:
            raise ParameterError(
                "eta_species applies only with species (a mixture): give species, or use eta"
            )
        size = len(self.mixture)
        matrix = self.eta_species or ()
        if len(matrix) != size:
            raise ParameterError(
                f"eta_species must be a {size} x {size} matrix (one row and column per "
                f"species), got {len(matrix)} x {len(matrix)}"
            )
        if self.eta != self.PARAMS["eta"].default:
            raise ParameterError(
                "eta does not apply with eta_species (the matrix sets every pair's "
                f"restitution): leave eta at {self.PARAMS['eta'].default}, got {self.eta}"
            )

    def _check_box(self) -> None:
        """The box's own consistency; sets phi from n and box when box is given."""
        if self.wall_beta != -1.0 and not set(self.sides.values()) & {
            "elastic",
            "inelastic",
            "kick",
        }:
            raise ParameterError(
                "wall_beta applies to the box's elastic, inelastic and kick sides; this box has "
                f"none (sides {self.sides}): leave wall_beta out"
            )
        phi_default = type(self).PARAMS["phi"].default
        if self.box is not None:
            w, h = self.box
            phi = math.pi * self._disk_area_r2 / (w * h)
            if self.phi != phi_default and not math.isclose(self.phi, phi, rel_tol=1e-12):
                raise ParameterError(
                    f"phi follows from n and box (here {phi:.6g}): give box or phi, not both "
                    f"(got phi={self.phi})"
                )
            if not phi <= PHI_MAX:
                raise ParameterError(
                    f"box={self.box} holds n={self.n} disks at phi = {phi:.4g} > {PHI_MAX}: "
                    "make the box larger or n smaller"
                )
            object.__setattr__(self, "phi", phi)
        sides = self.sides
        for axis, (a, b), extent in (
            ("x", ("left", "right"), self.length),
            ("y", ("bottom", "top"), self.height),
        ):
            need = 6.0 if sides[a] == "periodic" else 2.0
            if extent < need * self.radius_max * (1.0 + 1e-9):
                raise ParameterError(
                    f"box too small along {axis}: {extent:.4g} r, need >= {need:g} r with "
                    f"{'a periodic' if need == 6.0 else 'wall'} sides {a}/{b}"
                )
        kinds = set(sides.values())
        if "vibrating" in kinds:
            if not (self.amplitude > 0.0 and self.frequency > 0.0):
                raise ParameterError(
                    "a vibrating side needs amplitude > 0 and frequency > 0, got "
                    f"amplitude={self.amplitude}, frequency={self.frequency}"
                )
            for axis, (a, b), extent in (
                ("x", ("left", "right"), self.length),
                ("y", ("bottom", "top"), self.height),
            ):
                plates = (sides[a] == "vibrating") + (sides[b] == "vibrating")
                need = 2.0 * self.radius_max + 2.0 * plates * self.amplitude
                if plates and extent < need * (1.0 + 1e-9):
                    most = (extent - 2 * self.radius_max) / (2 * plates)
                    raise ParameterError(
                        f"amplitude={self.amplitude} too large for the box along {axis}: "
                        f"{plates} vibrating side(s) sweep {2 * plates * self.amplitude:.4g} of "
                        f"{extent:.4g}; need amplitude < {most:.4g}"
                    )
        if self.elastic and kinds & {"kick", "vibrating"} and not kinds & {"inelastic", "thermal"}:
            raise ParameterError(
                "kick sides with eta = 1 and no inelastic or thermal side have no steady state "
                "(the energy grows without bound): give eta in [0, 1), an inelastic or a "
                "thermal side"
            )
        if self.band is not None:
            z0, z1 = self.band
            extent = self.length if self.axis == "x" else self.height
            if not z0 < z1 <= extent:
                raise ParameterError(
                    f"band must satisfy 0 <= z0 < z1 <= {extent:.6g} (the box along "
                    f"{self.axis}), got {self.band}"
                )

    @property
    def elastic(self) -> bool:
        """Whether every pair collision is elastic (eta = 1, or viscoelastic with delta = 0)."""
        if self.restitution == "viscoelastic":
            return self.delta == 0.0
        if self.eta_species is not None:
            return all(e == 1.0 for row in self.eta_species for e in row)
        return self.eta == 1.0

    @property
    def mixture(self) -> tuple | None:
        """The species the engine runs: ``species``, or the discretised size distribution
        (:func:`size_distribution_species`); ``None`` for one species."""
        if self.polydispersity != "none":
            return size_distribution_species(
                self.polydispersity, self.size_spread, self.size_bins, self.mass_exponent
            )
        return self.species

    @property
    def eta_mean(self) -> float:
        """The typical normal restitution, for estimates (warm-up length, feasibility).

        ``eta``; with ``eta_species`` the root mean square over pairs weighted by the number
        fractions, sqrt(sum_ab x_a x_b eta_ab^2) (1 - eta_mean^2 is then the mean loss of
        energy of a collision, ignoring the pairs' different rates).
        """
        if self.eta_species is None or self.mixture is None:
            return self.eta
        x = [sp.fraction for sp in self.mixture]
        mean2 = math.fsum(
            x[a] * x[b] * self.eta_species[a][b] ** 2 for a in range(len(x)) for b in range(len(x))
        )
        return math.sqrt(min(mean2, 1.0))

    # -- derived geometry ---------------------------------------------------------------------
    @property
    def radius(self) -> float:
        """Disk radius r that gives the requested area fraction (mixture: the first species')."""
        if self.mixture is not None:
            return self.species_radii[0]
        if self.geometry in ("periodic", "box"):
            return 1.0  # length unit of the periodic box and of the box
        return self.box_radius * math.sqrt(self.phi / self.n)

    @property
    def species_counts(self) -> tuple[int, ...]:
        """Disks per species: floor(fraction * n), the remaining disks going one each to the
        largest remainders (ties: the earlier species); one species: (n,)."""
        if self.mixture is None:
            return (self.n,)
        exact = [sp.fraction * self.n for sp in self.mixture]
        counts = [math.floor(x) for x in exact]
        left = self.n - sum(counts)
        order = sorted(range(len(exact)), key=lambda k: (-(exact[k] - counts[k]), k))
        for k in order[: max(left, 0)]:
            counts[k] += 1
        return tuple(counts)

    @property
    def species_radii(self) -> tuple[float, ...]:
        """Radius of each species in the simulation's units (periodic: the first species'
        radius, or with a size distribution its mean radius, is the length unit)."""
        mix = self.mixture
        if mix is None:
            return (self.radius,)
        unit = 1.0 if self.polydispersity != "none" else mix[0].radius
        rel = [sp.radius / unit for sp in mix]
        if self.geometry in ("periodic", "box"):
            return tuple(rel)
        area = sum(c * r * r for c, r in zip(self.species_counts, rel, strict=True))
        scale = self.box_radius * math.sqrt(self.phi / area)
        return tuple(scale * r for r in rel)

    @property
    def species_masses(self) -> tuple[float, ...]:
        """Mass of each species (1 without species)."""
        if self.mixture is None:
            return (1.0,)
        return tuple(sp.mass for sp in self.mixture)

    @property
    def radius_max(self) -> float:
        """Largest disk radius."""
        return max(self.species_radii)

    @property
    def rough(self) -> bool:
        """Whether angular velocities matter (rough pair collisions or a rough wall)."""
        return self.beta > -1.0 or self.wall_beta > -1.0

    @property
    def length(self) -> float:
        """Side L of the periodic box, radius R of the circle, or width W of the box."""
        if self.geometry == "periodic":
            if self.mixture is not None:
                area = sum(
                    c * r * r for c, r in zip(self.species_counts, self.species_radii, strict=True)
                )
                return math.sqrt(math.pi * area / self.phi)
            return math.sqrt(self.n * math.pi / self.phi) * self.radius
        if self.geometry == "box":
            if self.box is not None:
                return float(self.box[0])
            return math.sqrt(math.pi * self._disk_area_r2 / self.phi)
        return self.box_radius

    @property
    def _disk_area_r2(self) -> float:
        """Sum of r_i^2 over the disks (n r^2 for one species), in the box's units."""
        if self.mixture is None:
            return self.n * self.radius**2
        return sum(c * r * r for c, r in zip(self.species_counts, self.species_radii, strict=True))

    @property
    def height(self) -> float:
        """Height H of the box (the periodic box: L, the circle: R)."""
        if self.geometry == "box" and self.box is not None:
            return float(self.box[1])
        return self.length

    @property
    def box_area(self) -> float:
        if self.geometry == "periodic":
            return self.length**2
        if self.geometry == "box":
            return self.length * self.height
        return math.pi * self.box_radius**2

    # -- the box's sides ------------------------------------------------------------------------
    @property
    def sides(self) -> dict[str, str]:
        """Kind of each side of the box, by name (left, right, bottom, top); {} elsewhere."""
        if self.geometry != "box":
            return {}
        if self.walls is None:
            return dict.fromkeys(SIDES, "elastic")
        return walls_sides(self.walls)

    @property
    def axis(self) -> str:
        """The box's profile axis, 'x' or 'y' (``profile_axis`` with 'auto' resolved)."""
        if self.profile_axis != "auto":
            return self.profile_axis
        gx, gy = self.gravity
        return "x" if abs(gx) > abs(gy) else "y"

    @property
    def driven(self) -> bool:
        """Whether energy is put in: heating, or a thermal, kick or vibrating side of the box."""
        return self.heating != "none" or bool(set(self.sides.values()) & set(DRIVING_SIDES))

    @property
    def kicked(self) -> bool:
        """Whether ``kick`` has an effect: uniform or boundary heating, or a kick side."""
        return self.heating in ("uniform", "boundary") or "kick" in self.sides.values()

    @property
    def kick_wall(self) -> bool:
        """Whether ``wall_kick`` has an effect: boundary heating, or a kick side of the box."""
        return self.heating == "boundary" or "kick" in self.sides.values()

    @property
    def thermal_wall(self) -> bool:
        """Whether ``wall_temperature`` has an effect: the circle's thermal wall, or a thermal
        side of the box."""
        return (
            self.heating == "boundary" and self.wall_kick == "thermal"
        ) or "thermal" in self.sides.values()

    @property
    def vibrating_wall(self) -> bool:
        """Whether the vibration parameters have an effect: a vibrating side of the box."""
        return self.geometry == "box" and "vibrating" in self.sides.values()

    @property
    def inelastic_wall(self) -> bool:
        """Whether ``wall_eta`` has an effect: an inelastic side of the box."""
        return "inelastic" in self.sides.values()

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
        if self.eta_species is not None:
            out["eta_species"] = [list(row) for row in self.eta_species]
        out["radius"] = self.radius
        # "box": the side L (periodic) or radius R (circle) as always; the box's W, H
        out["box"] = [self.length, self.height] if self.geometry == "box" else self.length
        out["box_area"] = self.box_area
        out["gravity"] = list(self.gravity)
        if self.band is not None:
            out["band"] = list(self.band)
        if self.geometry == "box":
            out["box_given"] = self.box is not None  # else W = H follow from phi
        return out

    @classmethod
    def from_dict(cls, data: dict) -> SimulationParams:
        """Rebuild from :meth:`to_dict`'s output (derived geometry keys are ignored)."""
        unknown = set(data) - set(cls.PARAMS) - {"radius", "box", "box_area", "box_given"}
        if unknown:
            raise ParameterError(f"unknown parameter(s): {', '.join(sorted(unknown))}")
        data = dict(data)
        # to_dict writes phi and box both, one derived from the other
        if data.get("geometry") == "box" and data.pop("box_given", True):
            data.pop("phi", None)
        else:
            data.pop("box", None)
            data.pop("box_given", None)
        return cls(**{k: cls.PARAMS[k].convert(v) for k, v in data.items() if k in cls.PARAMS})


def size_distribution_species(
    kind: str, spread: float, bins: int, mass_exponent: float = 2.0
) -> tuple[Species, ...]:
    """Discretise a continuous distribution of radii (mean 1) into ``bins`` species.

    The bins are equal-number quantile bins, [F^-1(k/B), F^-1((k+1)/B)], each of fraction 1/B
    and at its bin's conditional mean radius, so that the mean radius is exactly that of the
    distribution and the std slightly smaller (the spread within bins is dropped: for the
    uniform law the variance is s^2 (1 - 1/B^2) exactly). It is a discretisation because the
    engine keeps per-species tables (radius, mass, inertia, temperature sums) and counts
    collisions per species pair (O(S^2)); 16 bins keep them small while the bins' mean and
    variance match the distribution's to O(1/B^2).

    Parameters
    ----------
    kind : {"uniform", "lognormal"}
        Uniform radii on (1 - sqrt(3) s, 1 + sqrt(3) s), or lognormal radii with mean 1 and
        std s (sigma^2 = ln(1 + s^2), mu = -sigma^2 / 2).
    spread : float
        Relative std s of the radius.
    bins : int
        Number of species B.
    mass_exponent : float
        Masses r^mass_exponent (the mean radius has mass 1).

    Returns
    -------
    tuple of Species
        In increasing radius.
    """
    from statistics import NormalDist

    if kind == "uniform":
        half = math.sqrt(3.0) * spread
        radii = [1.0 - half + half * (2 * k + 1) / bins for k in range(bins)]
    elif kind == "lognormal":
        sigma = math.sqrt(math.log1p(spread * spread))
        unit = NormalDist()
        # E[R; z_k < Z < z_k+1] = exp(mu + sigma^2/2) [Phi(z_k+1 - sigma) - Phi(z_k - sigma)],
        # with exp(mu + sigma^2 / 2) = 1; Phi(+-inf) at the outer bins' ends
        z = [-math.inf] + [unit.inv_cdf(k / bins) for k in range(1, bins)] + [math.inf]

        def cdf(x: float) -> float:
            return 0.0 if x == -math.inf else 1.0 if x == math.inf else unit.cdf(x)

        radii = [bins * (cdf(z[k + 1] - sigma) - cdf(z[k] - sigma)) for k in range(bins)]
    else:
        raise ParameterError(f"polydispersity must be 'uniform' or 'lognormal', got {kind!r}")
    return tuple(Species(1.0 / bins, r, r**mass_exponent) for r in radii)
