"""Validated, frozen parameter objects for event-driven runs."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from granulargas.api.validation import (
    require_choice,
    require_float,
    require_int,
)

GEOMETRIES = ("periodic", "circle")
HEATINGS = ("none", "uniform", "boundary")
WALL_KICKS = ("halfnormal", "fixed")
#: Largest area fraction accepted at all (hexagonal close packing is pi / sqrt(12) = 0.9069).
PHI_MAX = 0.85


@dataclass(frozen=True)
class SimulationParams:
    """Everything that defines an event-driven run (the seed is passed separately).

    Parameters
    ----------
    n : int
        Number of disks, >= 2.
    phi : float
        Area fraction in (0, 0.85]: N pi r^2 / L^2 (periodic) or N r^2 / R^2 (circle, R = 1).
    eta : float
        Coefficient of restitution in [0, 1].
    geometry : {"periodic", "circle"}
        Periodic square box, or circular container of radius ``box_radius``.
    heating : {"none", "uniform", "boundary"}
        Uniform heating needs the periodic box, boundary heating the circle.
    dt : float, optional
        Time between uniform-heating steps (> 0). Required for ``heating="uniform"``.
    kick : float
        Uniform heating: standard deviation of a kick per velocity component. Boundary heating:
        scale of the inward normal kick at each wall hit. > 0.
    fraction : float
        Uniform heating: fraction of the disks kicked at each step, in (0, 1]; the heated disks
        are a new random subset each step (at least 2, so the kicks can sum to zero momentum).
    wall_kick : {"halfnormal", "fixed"}
        Distribution of the inward wall kick: |N(0, kick^2)| or exactly ``kick``.
    ring : tuple of float
        (r_in, r_out): boundary heating samples velocities of disks with r_in < r <= r_out.
    box_radius : float
        Radius R of the circular container (the paper's R = 1).
    temperature : float
        Initial temperature (Maxwellian, zero total momentum).
    tc : float, optional
        Duration of the TC model (Luding & McNamara 1998): a collision within ``tc`` of either
        disk's previous collision is elastic. None: 1e-5 of the initial Enskog mean free time.
        0 disables it.
    warmup : "auto" or float
        Simulated time to discard before sampling, or "auto" (see :mod:`granulargas.api.simulate`).
    collisions, collisions_per_disk, time, samples : optional
        Length of the sampling phase: pair collisions, collisions per disk (2 C / N), simulated
        time, or number of velocity samples in the histogram. At most one may be given; none
        means ``collisions_per_disk=100``.
    sample_dt : float, optional
        Interval between sampling instants. None: ``dt`` for uniform heating, else half the mean
        time between collisions of a disk as measured at the end of the warm-up.
    nbins : int
        Histogram bins over [-vmax, vmax].
    vmax_sigma : float
        Default half-range of the velocity histogram, in units of the sigma at the end of the
        warm-up rounded up to a power of sqrt(2) (so that runs usually share edges).
    vmax : float, optional
        Half-range of the velocity histogram in velocity units; runs with the same ``vmax`` and
        ``nbins`` always merge exactly.
    profile_bins : int
        Radial bins of the area-fraction and temperature profiles (circle).
    snapshots : int
        Number of position/velocity snapshots spread evenly over the sampling phase (the last
        at its end), >= 0.
    stall_ratio : float
        A block of events lasting less than this fraction of the running average block means
        inelastic collapse: the run stops with an error.
    """

    n: int
    phi: float
    eta: float = 1.0
    geometry: str = "periodic"
    heating: str = "none"
    dt: float | None = None
    kick: float = 1.0
    fraction: float = 1.0
    wall_kick: str = "halfnormal"
    ring: tuple = (0.4, 0.6)
    box_radius: float = 1.0
    temperature: float = 1.0
    tc: float | None = None
    warmup: object = "auto"
    collisions: int | None = None
    collisions_per_disk: float | None = None
    time: float | None = None
    samples: int | None = None
    sample_dt: float | None = None
    nbins: int = 480
    vmax_sigma: float = 12.0
    vmax: float | None = None
    profile_bins: int = 20
    snapshots: int = 1
    stall_ratio: float = 1e-7
    _derived: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "n", require_int("n", self.n, 2))
        set_(self, "phi", require_float("phi", self.phi, 0.0, PHI_MAX, lo_open=True))
        set_(self, "eta", require_float("eta", self.eta, 0.0, 1.0))
        require_choice("geometry", self.geometry, GEOMETRIES)
        require_choice("heating", self.heating, HEATINGS)
        require_choice("wall_kick", self.wall_kick, WALL_KICKS)
        if self.heating != "none" and self.eta == 1.0:
            raise ValueError(
                "heating with eta = 1 has no steady state (the energy grows without bound): "
                "give eta in [0, 1)"
            )
        if self.heating == "uniform" and self.geometry != "periodic":
            raise ValueError("heating='uniform' needs geometry='periodic'")
        if self.heating == "boundary" and self.geometry != "circle":
            raise ValueError("heating='boundary' needs geometry='circle'")
        if self.heating == "uniform":
            if self.dt is None:
                raise ValueError("dt (time between heating steps) is required for uniform heating")
            set_(self, "dt", require_float("dt", self.dt, 0.0, None, lo_open=True))
            if math.isinf(self.dt):
                raise ValueError("dt must be finite")
        elif self.dt is not None:
            set_(self, "dt", require_float("dt", self.dt, 0.0, None, lo_open=True))
        set_(self, "kick", require_float("kick", self.kick, 0.0, 1e100, lo_open=True))
        set_(self, "fraction", require_float("fraction", self.fraction, 0.0, 1.0, lo_open=True))
        if self.heating == "uniform" and self.fraction < 1.0 and self.heated_per_step < 2:
            raise ValueError(
                f"fraction * n must be >= 2 (kicks sum to zero momentum), got "
                f"fraction={self.fraction}, n={self.n}"
            )
        set_(self, "box_radius", require_float("box_radius", self.box_radius, 0.0, 1e300,
                                              lo_open=True))
        ring = tuple(self.ring)
        if len(ring) != 2:
            raise ValueError(f"ring must be (r_in, r_out), got {self.ring!r}")
        r_in = require_float("ring inner radius", ring[0], 0.0, self.box_radius)
        r_out = require_float("ring outer radius", ring[1], 0.0, self.box_radius)
        if not r_in < r_out:
            raise ValueError(
                f"ring must satisfy 0 <= r_in < r_out <= box_radius={self.box_radius}, "
                f"got {ring}"
            )
        if self.geometry == "circle" and not r_in < self.box_radius - self.radius:
            raise ValueError(
                f"ring inner radius must be < R - r = {self.box_radius - self.radius:.6g} "
                f"(no disk centre lies beyond it), got {r_in}"
            )
        set_(self, "ring", (r_in, r_out))
        if self.geometry == "periodic" and self.box < 6.0 * self.radius * (1.0 + 1e-9):
            raise ValueError(
                f"periodic box too small for its cell list: L = {self.box:.3g} r, need "
                f"L >= 6 r; increase n (now {self.n}) or decrease phi (now {self.phi})"
            )
        set_(self, "temperature", require_float("temperature", self.temperature, 0.0, 1e200,
                                               lo_open=True))
        if self.tc is not None:
            set_(self, "tc", require_float("tc", self.tc, 0.0, 1e300))
        if self.warmup != "auto":
            set_(self, "warmup", require_float("warmup", self.warmup, 0.0, 1e300))
        lengths = [k for k in ("collisions", "collisions_per_disk", "time", "samples")
                   if getattr(self, k) is not None]
        if len(lengths) > 1:
            raise ValueError(f"give at most one run length, got {', '.join(lengths)}")
        if self.collisions is not None:
            set_(self, "collisions", require_int("collisions", self.collisions, 0))
        if self.samples is not None:
            set_(self, "samples", require_int("samples", self.samples, 0))
        if self.collisions_per_disk is not None:
            set_(self, "collisions_per_disk",
                 require_float("collisions_per_disk", self.collisions_per_disk, 0.0, 1e300))
        if self.time is not None:
            set_(self, "time", require_float("time", self.time, 0.0, 1e300))
        if self.sample_dt is not None:
            set_(self, "sample_dt", require_float("sample_dt", self.sample_dt, 0.0, 1e300,
                                                 lo_open=True))
        set_(self, "nbins", require_int("nbins", self.nbins, 2))
        set_(self, "vmax_sigma", require_float("vmax_sigma", self.vmax_sigma, 0.0, 1e6,
                                              lo_open=True))
        if self.vmax is not None:
            set_(self, "vmax", require_float("vmax", self.vmax, 0.0, 1e200, lo_open=True))
        set_(self, "profile_bins", require_int("profile_bins", self.profile_bins, 1))
        set_(self, "snapshots", require_int("snapshots", self.snapshots, 0))
        set_(self, "stall_ratio", require_float("stall_ratio", self.stall_ratio, 0.0, 1.0))

    # -- derived geometry ---------------------------------------------------------------------
    @property
    def radius(self) -> float:
        """Disk radius r that gives the requested area fraction."""
        if self.geometry == "periodic":
            return 1.0  # length unit of the periodic box
        return self.box_radius * math.sqrt(self.phi / self.n)

    @property
    def box(self) -> float:
        """Side L of the periodic box, or radius R of the circle."""
        if self.geometry == "periodic":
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
        out["radius"] = self.radius
        out["box"] = self.box
        out["box_area"] = self.box_area
        return out

    @classmethod
    def from_dict(cls, data: dict) -> SimulationParams:
        names = {f.name for f in dataclasses.fields(cls) if f.init}
        unknown = set(data) - names - {"radius", "box", "box_area"}
        if unknown:
            raise ValueError(f"unknown parameter(s): {', '.join(sorted(unknown))}")
        kwargs = {k: v for k, v in data.items() if k in names}
        if "ring" in kwargs:
            kwargs["ring"] = tuple(kwargs["ring"])
        return cls(**kwargs)
