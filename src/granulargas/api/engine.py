"""A thin, stateful Python handle on the compiled event-driven engine.

:class:`Engine` owns every array the kernel works on, so its whole state is data: ``to_state``
returns a dict of arrays (plus the generator's state), ``from_state`` rebuilds an identical
engine, and continuing from that gives the same trajectory as never stopping.
"""

from __future__ import annotations

import math
import time

import numpy as np

from granulargas._core import engine as _eng
from granulargas._core import layout as L
from granulargas._core.cells import skin_width
from granulargas._core.events import new_sort_buffers
from granulargas._core.placement import (
    min_gap,
    min_gap_box,
    min_gap_box_radii,
    min_gap_radii,
    random_sequential,
    random_sequential_box,
    random_sequential_box_radii,
    random_sequential_radii,
)
from granulargas._core.queue import new_queue, queue_build
from granulargas._core.rng import seed_state
from granulargas.api.params import (
    SIDE_CODES,
    SIDES,
    WALL_KICK_CODES,
    WAVEFORMS,
    SimulationParams,
)
from granulargas.api.restitution import viscoelastic_table
from granulargas.errors import InfeasibleRunError, ParameterError, StallError


def enskog_collision_rate(n_density: float, radius: float, phi: float, temperature: float):
    """Enskog collision frequency of one disk, 2 sigma n chi(phi) sqrt(pi T) (m = 1).

    ``chi`` is Henderson's contact value of the pair correlation for hard disks,
    (1 - 7 phi / 16) / (1 - phi)^2.
    """
    chi = (1.0 - 7.0 * phi / 16.0) / (1.0 - phi) ** 2
    return 2.0 * (2.0 * radius) * n_density * chi * math.sqrt(math.pi * temperature)


def _grid(params: SimulationParams) -> tuple[int, float, float]:
    """Cells per side, cell width and grid origin for the geometry.

    Cells are at least one largest diameter wide, so that disks in contact are in the same or
    adjacent cells. In a mixture of size ratio 1:k this puts about k^2 small disks in a cell
    where one species would have one; the cap near 2 N cells below still applies.
    """
    r = params.radius_max
    if params.geometry == "periodic":
        side, origin = params.length, 0.0
    else:
        side, origin = 2.0 * params.length, -params.length
    m = int(side / (2.0 * r * (1.0 + 1e-9)))
    # At low density cells of one diameter are mostly empty and crossings dominate; cap the
    # number of cells near 2 N (the benchmark's optimum), which keeps scans short as well.
    m = max(1, min(m, int(math.sqrt(2.0 * params.n)) + 1))
    if params.geometry == "periodic" and m < 3:
        raise ParameterError(
            f"periodic box too small for its cell list: L = {params.length:.3g} r, need L >= 6 r; "
            f"increase n (now {params.n}) or decrease phi (now {params.phi})"
        )
    return m, side / m, origin


def _grid_box(params: SimulationParams) -> tuple[int, int, float, float]:
    """Cells along x and y and their width and height for the box (origin at its corner).

    Cells are at least one diameter wide each way, no more than about 2 N in all (as
    :func:`_grid`), and at least 3 along a periodic axis (the neighbour scan must not see a
    cell twice through the wrap). In a mixture the width is that of the largest disks.
    """
    r, n = params.radius_max, params.n
    w, h = params.length, params.height
    mx = max(1, int(w / (2.0 * r * (1.0 + 1e-9))))
    my = max(1, int(h / (2.0 * r * (1.0 + 1e-9))))
    cap = 2.0 * n + 1.0
    if mx * my > cap:
        f = math.sqrt(cap / (mx * my))
        mx = max(1, int(mx * f))
        my = max(1, int(my * f))
    sides = params.sides
    if sides["left"] == "periodic":
        mx = max(mx, 3)
    if sides["bottom"] == "periodic":
        my = max(my, 3)
    return mx, my, w / mx, h / my


MELT_COLLISIONS_PER_DISK = 20


def place_disks(params: SimulationParams, rng: np.random.Generator) -> np.ndarray:
    """Random non-overlapping positions.

    Random sequential addition is tried first (it jams near phi = 0.55). Beyond that, disks start
    on a jittered triangular lattice that is then melted: elastic dynamics for
    ``MELT_COLLISIONS_PER_DISK`` collisions per disk erases the lattice order.
    """
    if params.vibrating_wall:
        return _place_beside_plates(params, rng)
    periodic = params.geometry == "periodic"
    if params.mixture is not None:
        return _place_mixture(params, rng)
    r = params.radius
    pos = np.zeros((params.n, 2))
    attempts = 200 * params.n + 10_000
    if params.geometry == "box":
        perx, pery = (params.sides[s] == "periodic" for s in ("left", "bottom"))
        w, h = params.length, params.height
        placed = random_sequential_box(params.n, r, w, h, perx, pery, attempts, rng, pos)
    else:
        placed = random_sequential(params.n, r, periodic, params.length, attempts, rng, pos)
    if placed == params.n:
        return pos
    lattice = _lattice_box(params, rng) if params.geometry == "box" else _lattice(params, rng)
    if lattice is None:
        raise InfeasibleRunError(
            f"phi={params.phi} cannot be placed for n={params.n} in the {params.geometry} "
            "geometry (random placement and the lattice fallback both failed); use a smaller phi"
        )
    melt = params.replace(
        eta=1.0,
        heating="none",
        tc=0.0,
        temperature=1.0,
        restitution="constant",
        threshold_speed=None,
        delta=None,
    )
    if params.geometry == "box":
        # melt in a box of the same shape, without gravity, between elastic walls
        walls = {s: "elastic" if k != "periodic" else "periodic" for s, k in params.sides.items()}
        melt = melt.replace(
            gravity=(0.0, 0.0),
            walls=",".join(f"{s}={k}" for s, k in walls.items() if k != "periodic")
            + "".join(
                f",{a}=periodic"
                for a, s in (("x", "left"), ("y", "bottom"))
                if walls[s] == "periodic"
            ),
            band=None,
        )
    engine = Engine.create(melt, rng, positions=lattice)
    engine.run_until(collision_target=MELT_COLLISIONS_PER_DISK * params.n // 2)
    return engine.positions()


def _place_beside_plates(params: SimulationParams, rng: np.random.Generator) -> np.ndarray:
    """Placement in a box with vibrating sides: in the box less the band [0, 2A] each plate
    sweeps (there elastic walls), shifted back, so no disk meets a plate at any phase."""
    sides = params.sides
    a2 = 2.0 * params.amplitude
    lo = [a2 if sides[s] == "vibrating" else 0.0 for s in ("left", "bottom")]
    hi = [a2 if sides[s] == "vibrating" else 0.0 for s in ("right", "top")]
    walls = {s: "elastic" if k == "vibrating" else k for s, k in sides.items()}
    spec = ",".join(f"{s}={k}" for s, k in walls.items() if k != "periodic") + "".join(
        f",{a}=periodic" for a, s in (("x", "left"), ("y", "bottom")) if walls[s] == "periodic"
    )
    inner = params.replace(
        box=(params.length - lo[0] - hi[0], params.height - lo[1] - hi[1]),
        phi=type(params).PARAMS["phi"].default,
        walls=spec.lstrip(","),
        amplitude=0.0,
        frequency=0.0,
        wall_phase=0.0,
        waveform="sine",
        rise=0.5,
        band=None,
    )
    pos = place_disks(inner, rng)
    pos[:, 0] += lo[0]
    pos[:, 1] += lo[1]
    return pos


def species_of_disks(params: SimulationParams) -> np.ndarray:
    """Species index of each disk before any reordering: the first n_0 disks species 0, ..."""
    return np.repeat(np.arange(len(params.species_counts)), params.species_counts)


def _place_mixture(params: SimulationParams, rng: np.random.Generator) -> np.ndarray:
    """Random sequential addition of a mixture, the largest disks first.

    Returns positions in the order of :func:`species_of_disks`. Mixtures have no lattice
    fallback: a packing too dense for random addition is refused.
    """
    radii = np.asarray(params.species_radii)[species_of_disks(params)]
    order = np.argsort(-radii, kind="stable")
    pos = np.zeros((params.n, 2))
    attempts = 200 * params.n + 10_000
    if params.geometry == "box":
        perx, pery = (params.sides[s] == "periodic" for s in ("left", "bottom"))
        placed = random_sequential_box_radii(
            radii[order], params.length, params.height, perx, pery, attempts, rng, pos
        )
    else:
        placed = random_sequential_radii(
            radii[order], params.geometry == "periodic", params.length, attempts, rng, pos
        )
    if placed < params.n:
        raise InfeasibleRunError(
            f"phi={params.phi} cannot be placed for this mixture of n={params.n} in the "
            f"{params.geometry} geometry (random sequential addition placed {placed}); use a "
            "smaller phi"
        )
    out = np.empty_like(pos)
    out[order] = pos
    return out


def _lattice(params: SimulationParams, rng: np.random.Generator) -> np.ndarray | None:
    """A jittered triangular lattice with the largest spacing that still holds n disks."""
    periodic = params.geometry == "periodic"
    r, box, n = params.radius, params.length, params.n

    def sites(a: float) -> np.ndarray:
        if periodic:
            ncol = int(box / a)
            nrow = int(box / (a * math.sqrt(3) / 2))
            nrow -= nrow % 2  # an even number of rows keeps the stagger periodic
            if ncol < 1 or nrow < 2:
                return np.zeros((0, 2))
            dx, dy = box / ncol, box / nrow
            if dx < 2 * r or math.hypot(dx / 2, dy) < 2 * r:
                return np.zeros((0, 2))
            j, i = (g.ravel() for g in np.mgrid[0:nrow, 0:ncol])
            return np.column_stack(((i + 0.5 * (j % 2) + 0.25) * dx, (j + 0.5) * dy))
        rw = box - r
        k = int(rw / a) + 1
        j, i = np.mgrid[-2 * k : 2 * k + 1, -2 * k : 2 * k + 1]
        x = (i + 0.5 * (j % 2)) * a
        y = j * a * math.sqrt(3) / 2
        keep = x**2 + y**2 <= (rw * (1 - 1e-9)) ** 2
        return np.column_stack((x[keep], y[keep]))

    lo, hi = 2 * r * (1 + 1e-7), 2 * box
    if len(sites(lo)) < n:
        return None
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if len(sites(mid)) >= n:
            lo = mid
        else:
            hi = mid
    pts = sites(lo)
    pts = pts[rng.permutation(len(pts))[:n]]
    jitter = 0.45 * (lo - 2 * r)
    if jitter > 0:
        ang = rng.random(n) * 2 * np.pi
        rad = jitter * rng.random(n)
        trial = pts + np.column_stack((rad * np.cos(ang), rad * np.sin(ang)))
        if not periodic:
            inside = np.hypot(trial[:, 0], trial[:, 1]) <= (box - r) * (1 - 1e-9)
            trial[~inside] = pts[~inside]
        else:
            trial %= box
        pts = trial
    if min_gap(pts, r, periodic, box) <= 0:
        return None
    return pts


def _lattice_box(params: SimulationParams, rng: np.random.Generator) -> np.ndarray | None:
    """A jittered square lattice with the largest spacing that still holds n disks in the box."""
    r, n = params.radius, params.n
    w, h = params.length, params.height
    perx, pery = (params.sides[s] == "periodic" for s in ("left", "bottom"))

    def sites(a: float) -> np.ndarray:
        # along a periodic axis: extent / a sites at spacing >= a; between walls: the
        # centres' range [r, extent - r] holds floor(range / a) + 1
        nx = int(w / a) if perx else int((w - 2 * r) / a) + 1
        ny = int(h / a) if pery else int((h - 2 * r) / a) + 1
        if nx < 1 or ny < 1:
            return np.zeros((0, 2))
        xs = (np.arange(nx) + 0.5) * (w / nx) if perx else r + np.arange(nx) * a
        ys = (np.arange(ny) + 0.5) * (h / ny) if pery else r + np.arange(ny) * a
        gx, gy = np.meshgrid(xs, ys)
        return np.column_stack((gx.ravel(), gy.ravel()))

    lo, hi = 2 * r * (1 + 1e-7), max(w, h)
    if len(sites(lo)) < n:
        return None
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if len(sites(mid)) >= n:
            lo = mid
        else:
            hi = mid
    pts = sites(lo)
    pts = pts[rng.permutation(len(pts))[:n]]
    if min_gap_box(pts, r, w, h, perx, pery) <= 0:
        return None
    return pts


def maxwellian(
    n: int, temperature: float, rng: np.random.Generator, masses: np.ndarray | None = None
) -> np.ndarray:
    """Gaussian velocities with zero total momentum and kinetic energy exactly n * temperature.

    With ``masses`` (per disk) each velocity is drawn at temperature / m, the mass-weighted
    mean is removed and sum m v^2 / 2 is scaled to n * temperature.
    """
    vel = rng.standard_normal((n, 2))
    if masses is None:
        vel -= vel.mean(axis=0)
        vel *= math.sqrt(temperature / (0.5 * np.sum(vel**2) / n))
        return vel
    vel /= np.sqrt(masses)[:, None]
    vel -= (masses[:, None] * vel).sum(axis=0) / masses.sum()
    vel *= math.sqrt(temperature / (0.5 * np.sum(masses[:, None] * vel**2) / n))
    return vel


#: A collision count never reached: "no collision target" (np.iinfo built on every call cost a
#: microsecond).
NEVER = int(np.iinfo(np.int64).max)
#: Series points one kernel call may take before it hands them to the Python layer.
SERIES_BATCH = 1024

_STATE_ARRAYS = (
    "pf",
    "tlast",
    "pi",
    "head",
    "ev_t",
    "perm",
    "kick_buf",
    "kick_rng",
    "hist",
    "moments",
    "prof",
    "omega",
    "spec",
    "sp_mom",
    "pcount",
    "fpar",
    "ipar",
    "acc",
    "cnt",
)


class Engine:
    """Event-driven engine for one system; see :func:`Engine.create`.

    Attributes
    ----------
    params : SimulationParams
    pf : (N, PF_COLS) ndarray
        Per-disk table holding positions, velocities, local times and predictions.
    """

    #: Scratch arrays written in full before they are read (by every heating step, by every
    #: series point of a run): rebuilt by __init__, not stored in the state (their contents
    #: never change a result).
    SCRATCH = (
        "sort_f",
        "sort_i",
        "series",
        "sctl",
        "sctf",
        "spos",
        "svel",
        "siscr",
        "sfscr",
    )

    # The arrays of _STATE_ARRAYS, set by __init__ (declared for type checkers).
    pf: np.ndarray
    tlast: np.ndarray
    pi: np.ndarray
    head: np.ndarray
    ev_t: np.ndarray
    qtime: np.ndarray
    qwho: np.ndarray
    perm: np.ndarray
    kick_buf: np.ndarray
    kick_rng: np.ndarray
    hist: np.ndarray
    moments: np.ndarray
    prof: np.ndarray
    omega: np.ndarray
    spec: np.ndarray
    sp_mom: np.ndarray
    pcount: np.ndarray
    fpar: np.ndarray
    ipar: np.ndarray
    acc: np.ndarray
    cnt: np.ndarray

    def __init__(self, params: SimulationParams, arrays: dict, rng: np.random.Generator):
        self.params = params
        for name in _STATE_ARRAYS:
            setattr(self, name, arrays[name])
        # set here rather than at creation so that a checkpoint written before the slot existed
        # reads correctly (the kernels find a cell's row as (c + 1/2) * fpar[F_INV_M])
        self.fpar[L.F_INV_M] = 1.0 / self.ipar[L.I_M]
        # the queue is a function of ev_t alone (see _core.queue), so it is rebuilt, not stored
        self.qtime, self.qwho = new_queue(self.ev_t.shape[0])
        queue_build(self.qtime, self.qwho, self.ev_t)
        # scratch of the prediction after a step that kicks every disk (rebuilt, not stored)
        if self.ipar[L.I_HEAT] == 1:
            self.sort_f, self.sort_i = new_sort_buffers(self.pf.shape[0], self.head.shape[0])
        else:
            self.sort_f, self.sort_i = np.zeros((0, L.SF_COLS)), np.zeros(0, dtype=np.int64)
        # a run's series points, taken by the event loop (_core.engine.series_point): rows,
        # control (off until advance is asked for points) and scratch
        n = self.pf.shape[0]
        self.series = np.zeros((SERIES_BATCH, L.SR_COLS))
        self.sctl = np.zeros(L.SC_COLS, dtype=np.int64)
        self.sctl[L.SC_NEXT] = -1
        self.sctf = np.zeros(L.ST_COLS)
        self.sctf[L.ST_SAMPLES] = math.inf
        self.sctf[L.ST_ELAPSED] = math.inf
        self.spos, self.svel, self.siscr, self.sfscr = _eng.new_series_scratch(
            n, bool(self.ipar[L.I_GRAV] == 1)
        )
        self.rng = rng
        self.trace = np.zeros((1, 4))
        self.kernel_seconds = 0.0

    @property
    def pos(self) -> np.ndarray:
        """(N, 2) view of the raw positions, each valid at its disk's local time."""
        return self.pf[:, L.PF_X : L.PF_Y + 1]

    @property
    def vel(self) -> np.ndarray:
        """(N, 2) view of the velocities."""
        return self.pf[:, L.PF_VX : L.PF_VY + 1]

    # -- construction ------------------------------------------------------------------------
    @classmethod
    def create(
        cls,
        params: SimulationParams,
        rng: np.random.Generator,
        positions: np.ndarray | None = None,
        velocities: np.ndarray | None = None,
        omegas: np.ndarray | None = None,
    ) -> Engine:
        """A new engine with random (or given) positions and a Maxwellian at ``temperature``.

        In a mixture, given positions belong to the disks in the order of
        :func:`species_of_disks` (species 0 first), and so do given velocities. Rough disks
        (``params.rough``) start with angular velocities drawn at ``temperature``
        (I w^2 ~ T), after the velocities, unless ``omegas`` are given; smooth disks start with
        none and draw nothing, so that their random stream is that of today's engine.
        """
        n = params.n
        if params.geometry == "box":
            m, my, w, wy = _grid_box(params)
            origin = origin_y = 0.0
        else:
            m, w, origin = _grid(params)
            my, wy, origin_y = m, w, origin
        sp_of = species_of_disks(params)
        if positions is None:
            positions = place_disks(params, rng)
            # Number the disks along the cell grid (row by row, serpentine) so that neighbours
            # in space are neighbours in memory: the neighbour scans then hit the cache.
            cx = ((positions[:, 0] - origin) / w).astype(np.int64)
            cy = ((positions[:, 1] - origin_y) / wy).astype(np.int64)
            cx = np.where(cy % 2 == 1, m - 1 - cx, cx)
            order = np.lexsort((cx, cy))
            positions = positions[order]
            sp_of = sp_of[order]
        else:
            positions = np.array(positions, dtype=np.float64)
            if positions.shape != (n, 2):
                raise ParameterError(f"positions must have shape ({n}, 2), got {positions.shape}")
            _check_inside(params, positions)
        s_count = len(params.species_counts)
        radii = np.asarray(params.species_radii)
        masses = np.asarray(params.species_masses)
        disk_mass = masses[sp_of] if params.mixture is not None else None
        if velocities is None:
            velocities = maxwellian(n, params.temperature, rng, disk_mass)
        else:
            velocities = np.array(velocities, dtype=np.float64)
            if velocities.shape != (n, 2):
                raise ParameterError(f"velocities must have shape ({n}, 2), got {velocities.shape}")
        spec = np.zeros((s_count, L.SP_COLS))
        spec[:, L.SP_RADIUS] = radii
        spec[:, L.SP_MASS] = masses
        spec[:, L.SP_INERTIA] = params.inertia * masses * radii**2
        if omegas is not None:
            omega = np.array(omegas, dtype=np.float64)
            if omega.shape != (n,):
                raise ParameterError(f"omegas must have shape ({n},), got {omega.shape}")
        elif params.rough:
            omega = rng.standard_normal(n) * np.sqrt(params.temperature / spec[sp_of, L.SP_INERTIA])
        else:
            omega = np.zeros(n)
        pf, tlast, pi, head = _eng.new_tables(n, m, my)
        pi[:, L.PI_SPECIES] = sp_of
        pf[:, L.PF_X : L.PF_Y + 1] = positions
        pf[:, L.PF_VX : L.PF_VY + 1] = velocities
        arrays = dict(
            pf=pf,
            tlast=tlast,
            pi=pi,
            head=head,
            ev_t=np.full(n, np.inf),
            perm=np.arange(n, dtype=np.int64),
            kick_buf=np.zeros((n, 2)),
            # the in-kernel generator of the kicks of every disk, seeded last from rng (so
            # every other run draws what it drew before); other runs kick from rng itself
            kick_rng=(
                seed_state(rng)
                if params.heating == "uniform" and params.fraction >= 1.0
                else np.zeros(0, dtype=np.uint64)
            ),
            hist=np.zeros(1, dtype=np.int64),
            moments=np.zeros(10),
            prof=np.zeros((0, 2)),
            omega=omega,
            spec=spec,
            sp_mom=np.zeros((s_count, L.SM_COLS)),
            pcount=np.zeros((s_count, s_count + 1), dtype=np.int64),
            fpar=np.zeros(L.F_COLS + s_count + (s_count**2 if params.eta_species else 0)),
            ipar=np.zeros(L.I_COLS, dtype=np.int64),
            acc=np.zeros(L.A_COLS),
            cnt=np.zeros(L.C_COLS, dtype=np.int64),
        )
        fp, ip = arrays["fpar"], arrays["ipar"]
        p = params
        fp[L.F_BOX] = p.length
        fp[L.F_RADIUS] = p.radius
        fp[L.F_CELL_W] = w
        # the periodic box only (see _core.cells): the circle's runs (boundary heating, the
        # paper's figures) keep their results bit for bit, the box has its own predictors
        fp[L.F_SKIN] = skin_width(w, p.radius_max) if p.geometry == "periodic" else 0.0
        fp[L.F_ORIGIN] = origin
        fp[L.F_ETA] = p.eta
        fp[L.F_TC] = (
            p.tc
            if p.tc is not None
            else 1e-5 / enskog_collision_rate(n / p.box_area, p.radius, p.phi, p.temperature)
        )
        fp[L.F_HEAT_DT] = p.dt if p.dt is not None else np.inf
        fp[L.F_KICK] = p.kick
        # the wall rule's velocity scale: the kick, or the thermal speed sqrt(T_w)
        fp[L.F_WALL_KICK] = math.sqrt(p.wall_temperature) if p.wall_kick == "thermal" else p.kick
        fp[L.F_THRESHOLD] = p.threshold_speed if p.restitution == "threshold" else 0.0
        if p.eta_species is not None:
            # the matrix follows the species radii (and precedes a viscoelastic table)
            fp[L.F_ETA_SP] = L.F_SPECIES_R + s_count
            fp[L.F_SPECIES_R + s_count : L.F_SPECIES_R + s_count + s_count**2] = np.asarray(
                p.eta_species, dtype=np.float64
            ).ravel()
            ip[L.I_ETA_SPECIES] = 1
        if p.restitution == "viscoelastic":
            # delta = 0 is elastic: eta (at its default 1) then applies, the table is not read
            fp[L.F_ETA] = 1.0
            fp[L.F_DELTA] = p.delta
            # the table goes after everything else fpar holds (the species radii)
            fp[L.F_VTAB] = fp.shape[0]
            fp = arrays["fpar"] = np.concatenate([fp, viscoelastic_table()])
        fp[L.F_RING_IN2] = p.ring[0] ** 2
        fp[L.F_RING_OUT2] = p.ring[1] ** 2
        fp[L.F_HIST_INVW] = 1.0
        fp[L.F_PROF_DR] = p.length / p.profile_bins
        fp[L.F_STALL_RATIO] = p.stall_ratio
        fp[L.F_MTOT] = float(n) if p.mixture is None else float(np.sum(masses[sp_of]))
        fp[L.F_BETA] = p.beta
        fp[L.F_WALL_BETA] = p.wall_beta
        fp[L.F_SPECIES_R : L.F_SPECIES_R + s_count] = radii
        fp[L.F_SAMPLE_DT] = np.inf
        ip[L.I_GEOM] = {"periodic": L.GEOM_PERIODIC, "circle": L.GEOM_CIRCLE, "box": L.GEOM_BOX}[
            p.geometry
        ]
        ip[L.I_M] = m
        ip[L.I_MY] = my
        fp[L.F_BOX_Y] = p.height
        fp[L.F_CELL_WY] = wy
        fp[L.F_ORIGIN_Y] = origin_y
        ip[L.I_PER_X] = ip[L.I_PER_Y] = 1 if p.geometry == "periodic" else 0
        if p.geometry == "box":
            _box_tables(p, fp, ip, arrays["acc"])
        if p.heating == "uniform":
            ip[L.I_HEAT] = 1 if p.fraction >= 1.0 else 2
            ip[L.I_HEAT_K] = n if p.fraction >= 1.0 else p.heated_per_step
        ip[L.I_WALL_KICK] = 0 if p.heating != "boundary" else WALL_KICK_CODES[p.wall_kick]
        ip[L.I_RING] = 1 if p.heating == "boundary" else 0
        ip[L.I_STALL_BLOCK] = max(10_000, 20 * n)
        ip[L.I_MIXTURE] = 1 if p.mixture is not None else 0
        ip[L.I_ROUGH] = 1 if p.beta > -1.0 else 0
        ip[L.I_ROUGH_WALL] = 1 if p.wall_beta > -1.0 and p.geometry != "periodic" else 0
        ip[L.I_KICK_MOMENTUM] = 1 if p.kick_scaling == "momentum" else 0
        acc = arrays["acc"]
        acc[L.A_HEAT_NEXT] = p.dt if p.heating == "uniform" else np.inf
        acc[L.A_SAMPLE_NEXT] = np.inf
        engine = cls(params, arrays, rng)
        engine.reset_energy_sums()
        _eng.build(
            engine.pf,
            engine.pi,
            engine.head,
            engine.ev_t,
            engine.qtime,
            engine.qwho,
            engine.fpar,
            engine.ipar,
            engine.acc,
        )
        return engine

    # -- state as data -----------------------------------------------------------------------
    def to_state(self) -> dict:
        """Copy of every array of the engine, plus the generator state (for checkpoints)."""
        out = {name: getattr(self, name).copy() for name in _STATE_ARRAYS}
        out["rng_state"] = self.rng.bit_generator.state
        return out

    @classmethod
    def from_state(cls, params: SimulationParams, state: dict) -> Engine:
        # a state written before the kicks' own generator existed goes on drawing from rng
        state = {"kick_rng": np.zeros(0, dtype=np.uint64), **state}
        arrays = {name: np.array(state[name]) for name in _STATE_ARRAYS}
        rng = np.random.Generator(np.random.PCG64())
        rng.bit_generator.state = state["rng_state"]
        return cls(params, arrays, rng)

    # -- running -----------------------------------------------------------------------------
    def advance(
        self,
        t_stop: float = np.inf,
        collision_target: int | None = None,
        event_budget: int = 2_000_000,
        series_next: int = -1,
        series_every: int = 1,
        series_capacity: int = 0,
        until_samples: float = math.inf,
        until_elapsed: tuple[float, float] = (0.0, math.inf),
    ) -> int:
        """Run the kernel once; returns the kernel's status code (see ``layout.S_*``).

        With ``series_next`` >= 0 the kernel also takes series points (:meth:`set_series`):
        one right after the collision that brings the count to ``series_next``, then every
        ``series_every`` collisions, at most ``series_capacity`` (<= ``SERIES_BATCH``) in
        this call (none if that is below 1), and it returns at the first point with at least
        ``until_samples`` velocity samples, or with ``t - t0 >= elapsed`` for
        ``until_elapsed = (t0, elapsed)``; :meth:`series_rows` gives them. ``series_next``
        must lie beyond the current count. After a point the kernel goes on as a new call
        would (the event budget counts from the last point), unless the call has used
        ``event_budget`` events: it then returns at that point, so that one call takes at most
        twice the budget.
        """
        if collision_target is None:
            collision_target = NEVER
        sctl = self.sctl
        sctl[L.SC_NEXT] = series_next if series_capacity >= 1 else -1
        sctl[L.SC_EVERY] = series_every
        sctl[L.SC_CAP] = min(series_capacity, SERIES_BATCH)
        sctl[L.SC_ROWS] = 0
        self.sctf[L.ST_SAMPLES] = until_samples
        self.sctf[L.ST_T0], self.sctf[L.ST_ELAPSED] = until_elapsed
        start = time.perf_counter()
        kernel = _eng.run_events_box if self.params.geometry == "box" else _eng.run_events
        status = kernel(
            self.pf,
            self.tlast,
            self.pi,
            self.head,
            self.ev_t,
            self.qtime,
            self.qwho,
            self.perm,
            self.kick_buf,
            self.sort_f,
            self.sort_i,
            self.kick_rng,
            self.hist,
            self.moments,
            self.prof,
            self.trace,
            self.omega,
            self.spec,
            self.sp_mom,
            self.pcount,
            self.fpar,
            self.ipar,
            self.acc,
            self.cnt,
            self.rng,
            self.series,
            sctl,
            self.sctf,
            self.spos,
            self.svel,
            self.siscr,
            self.sfscr,
            float(t_stop),
            int(collision_target),
            int(event_budget),
        )
        self.kernel_seconds += time.perf_counter() - start
        sctl[L.SC_NEXT] = -1
        if status == L.S_STALL:
            hint = ""
            if self.params.geometry == "box" and self.ipar[L.I_GRAV] == 1:
                hint = (
                    " In a box under gravity a disk pressed against a side that gives no energy "
                    "(elastic, inelastic) comes to rest there, which an event-driven run cannot "
                    "follow: make that side thermal or kick."
                )
            raise StallError(
                f"inelastic collapse at t = {self.time:.6g}: a block of "
                f"{int(self.ipar[L.I_STALL_BLOCK])} events took less than "
                f"{self.params.stall_ratio:g} of the usual simulated time. Use the TC model "
                f"(tc > 0; now tc = {self.fpar[L.F_TC]:.3g}) or a larger tc." + hint
            )
        return int(status)

    def run_until(
        self,
        t_stop: float = np.inf,
        collision_target: int | None = None,
        on_chunk=None,
        event_budget: int = 2_000_000,
    ) -> int:
        """Advance until ``t_stop`` or ``collision_target``; ``on_chunk()`` after every chunk."""
        while True:
            status = self.advance(t_stop, collision_target, event_budget)
            if on_chunk is not None:
                on_chunk()
            if status != L.S_BUDGET:
                return status

    def reset_energy_sums(self) -> None:
        """Restart the measurement window: energy integral, virial and wall impulses."""
        acc = self.acc
        vel = self.velocities()
        if self.params.mixture is None:
            acc[L.A_KE] = 0.5 * float(np.sum(vel**2))
            acc[L.A_PX], acc[L.A_PY] = vel.sum(axis=0)
        else:
            m = self.masses()
            acc[L.A_KE] = 0.5 * float(np.sum(m[:, None] * vel**2))
            acc[L.A_PX], acc[L.A_PY] = (m[:, None] * vel).sum(axis=0)
        acc[L.A_ROT] = self.rotational_energy()
        acc[L.A_ROT_INT] = 0.0
        acc[L.A_T_ROT] = acc[L.A_TIME]
        acc[L.A_KE_INT] = 0.0
        acc[L.A_T_KE] = acc[L.A_TIME]
        acc[L.A_MEAS_T0] = acc[L.A_TIME]
        acc[L.A_VIRIAL] = 0.0
        acc[L.A_WALL_IMPULSE] = 0.0
        acc[L.A_SIDE_IMP : L.A_SIDE_IMP + 4] = 0.0

    # -- observables -------------------------------------------------------------------------
    @property
    def n(self) -> int:
        return self.params.n

    @property
    def time(self) -> float:
        return float(self.acc[L.A_TIME])

    def counter(self, index: int) -> int:
        return int(self.cnt[index])

    def set_series(self, cutoff: float, min_neighbours: int) -> None:
        """Define the series points' cluster measure: a disk with at least ``min_neighbours``
        other centres within ``cutoff`` is clustered (the periodic box: nearest images)."""
        if not (isinstance(cutoff, int | float) and math.isfinite(cutoff) and cutoff > 0.0):
            raise ParameterError(f"cutoff must be a finite number > 0, got {cutoff!r}")
        if isinstance(min_neighbours, bool) or not isinstance(min_neighbours, int | np.integer):
            raise ParameterError(f"min_neighbours must be an integer >= 0, got {min_neighbours!r}")
        if min_neighbours < 0:
            raise ParameterError(f"min_neighbours must be an integer >= 0, got {min_neighbours!r}")
        p = self.params
        self.sctf[L.ST_CUT] = cutoff
        self.sctf[L.ST_LENGTH] = p.length
        self.sctf[L.ST_HEIGHT] = p.height if p.geometry == "box" else p.length
        self.sctl[L.SC_KMIN] = min_neighbours

    def series_point_now(self) -> np.ndarray:
        """The series point at the current time and count (the row the kernel takes)."""
        sctl = self.sctl
        sctl[L.SC_ROWS] = 0
        sctl[L.SC_EVERY] = 0
        _eng.series_point(
            self.time, self.pf, self.pi, self.spec, self.fpar, self.ipar, self.cnt, sctl,
            self.sctf, self.series, self.spos, self.svel, self.siscr, self.sfscr,
        )  # fmt: skip
        sctl[L.SC_NEXT] = -1
        return self.series[0]

    def series_rows(self) -> np.ndarray:
        """The series points the last :meth:`advance` took, one row each (``layout.SR_*``)."""
        return self.series[: self.sctl[L.SC_ROWS]]

    def positions(self, out: np.ndarray | None = None) -> np.ndarray:
        """Positions of all disks at the current time (periodic: wrapped into the box), in a new
        array or in ``out`` (a C-contiguous (N, 2) float64 array)."""
        if out is None:
            out = np.empty_like(self.pos)
        _eng.positions_at(self.pf, self.time, self.fpar, self.ipar, out)
        return out

    def velocities(self) -> np.ndarray:
        """Velocities of all disks at the current time (under gravity they change in flight;
        :attr:`vel` holds each at its disk's local time)."""
        if self.ipar[L.I_GRAV] == 0:
            return self.vel.copy()
        out = np.empty_like(self.vel)
        _eng.velocities_at(self.pf, self.time, self.fpar, out)
        return out

    def potential_energy(self) -> float:
        """Potential energy in the field, -sum m_i g . r_i (positions now; 0 without gravity)."""
        gx, gy = float(self.fpar[L.F_GX]), float(self.fpar[L.F_GY])
        if gx == 0.0 and gy == 0.0:
            return 0.0
        pos = self.positions()
        if self.params.mixture is not None:
            m = self.masses()
            return -float(gx * (m * pos[:, 0]).sum() + gy * (m * pos[:, 1]).sum())
        return -float(gx * pos[:, 0].sum() + gy * pos[:, 1].sum())

    def species_index(self) -> np.ndarray:
        """(N,) species of each disk (rows of :attr:`spec`; all 0 for one species)."""
        return self.pi[:, L.PI_SPECIES].astype(np.int64)

    def masses(self) -> np.ndarray:
        """(N,) mass of each disk."""
        return self.spec[self.species_index(), L.SP_MASS]

    def radii(self) -> np.ndarray:
        """(N,) radius of each disk."""
        return self.spec[self.species_index(), L.SP_RADIUS]

    def inertias(self) -> np.ndarray:
        """(N,) moment of inertia of each disk."""
        return self.spec[self.species_index(), L.SP_INERTIA]

    def kinetic_energy(self, com_frame: bool = True) -> float:
        """Translational kinetic energy sum m v^2 / 2 (by default in the c.o.m. frame)."""
        vel = self.velocities()
        if self.params.mixture is None:
            v = vel - vel.mean(axis=0) if com_frame else vel
            return 0.5 * float(np.sum(v**2))
        m = self.masses()
        v = vel
        if com_frame:
            v = v - (m[:, None] * v).sum(axis=0) / m.sum()
        return 0.5 * float(np.sum(m[:, None] * v**2))

    def rotational_energy(self) -> float:
        """Rotational kinetic energy sum I w^2 / 2."""
        return 0.5 * float(np.sum(self.inertias() * self.omega**2))

    def mean_rotational_temperature(self) -> float:
        """Time average of I w^2 per disk since the measurement window started."""
        acc = self.acc
        span = acc[L.A_TIME] - acc[L.A_MEAS_T0]
        if span <= 0:
            return 2.0 * self.rotational_energy() / self.n
        rot_int = acc[L.A_ROT_INT] + acc[L.A_ROT] * (acc[L.A_TIME] - acc[L.A_T_ROT])
        return float(2.0 * rot_int / span / self.n)

    def species_temperatures(self) -> np.ndarray:
        """(S,) m <v^2> / 2 of each species now, in the (mass-weighted) c.o.m. frame."""
        m = self.masses()
        vel = self.velocities()
        v = vel - (m[:, None] * vel).sum(axis=0) / m.sum()
        sp = self.species_index()
        s_count = self.spec.shape[0]
        ke = np.bincount(sp, weights=0.5 * m * np.sum(v**2, axis=1), minlength=s_count)
        return ke / np.bincount(sp, minlength=s_count)

    def temperature(self) -> float:
        """Kinetic energy per disk in the centre-of-mass frame."""
        return self.kinetic_energy() / self.n

    def mean_temperature(self) -> float:
        """Time average of the c.o.m. temperature since the measurement window started."""
        acc = self.acc
        span = acc[L.A_TIME] - acc[L.A_MEAS_T0]
        if span <= 0:
            return self.temperature()
        ke_int = acc[L.A_KE_INT] + (
            acc[L.A_KE] - 0.5 * (acc[L.A_PX] ** 2 + acc[L.A_PY] ** 2) / self.fpar[L.F_MTOT]
        ) * (acc[L.A_TIME] - acc[L.A_T_KE])
        return float(ke_int / span / self.n)

    def min_gap(self) -> float:
        """Smallest surface gap between two disks now (negative means overlap)."""
        if self.params.geometry == "box" and self.params.mixture is not None:
            return float(
                min_gap_box_radii(
                    self.positions(),
                    self.radii(),
                    self.params.length,
                    self.params.height,
                    bool(self.ipar[L.I_PER_X]),
                    bool(self.ipar[L.I_PER_Y]),
                )
            )
        if self.params.geometry == "box":
            return float(
                min_gap_box(
                    self.positions(),
                    self.params.radius,
                    self.params.length,
                    self.params.height,
                    bool(self.ipar[L.I_PER_X]),
                    bool(self.ipar[L.I_PER_Y]),
                )
            )
        if self.params.mixture is not None:
            return float(
                min_gap_radii(
                    self.positions(),
                    self.radii(),
                    self.params.geometry == "periodic",
                    self.params.length,
                )
            )
        return float(
            min_gap(
                self.positions(),
                self.params.radius,
                self.params.geometry == "periodic",
                self.params.length,
            )
        )

    def max_radius(self) -> float:
        """Largest distance of a disk centre from the origin (circle)."""
        return float(np.max(np.hypot(*self.positions().T)))

    def wall_clearance(self) -> float:
        """Smallest R - r_i - |x_i| over the disks (circle; negative means an escape)."""
        return float(np.min(self.params.length - self.radii() - np.hypot(*self.positions().T)))

    # -- event trace -------------------------------------------------------------------------
    def enable_trace(self, capacity: int) -> None:
        """Record the next ``capacity`` pair collisions and wall hits in :attr:`trace`.

        Each row of ``trace`` (a new ``(capacity, 4)`` array) is ``(time, kind, i, j)``, with
        kind ``layout.KIND_PAIR`` (``i < j``) or ``layout.KIND_WALL`` (``j = -1``); stale events
        and cell crossings are not recorded. When the buffer is full the kernel stops and
        :meth:`advance` returns ``layout.S_TRACE_FULL``; the count so far is
        ``counter(layout.C_TRACE)``. Used to compare the engine event by event with a reference.

        Parameters
        ----------
        capacity : int
            Number of events to record, >= 1.

        Raises
        ------
        ParameterError
            If ``capacity`` is not an integer >= 1.
        """
        if (
            isinstance(capacity, bool)
            or not isinstance(capacity, (int, np.integer))
            or capacity < 1
        ):
            raise ParameterError(f"capacity must be an integer >= 1, got {capacity!r}")
        self.trace = np.zeros((int(capacity), 4))
        self.cnt[L.C_TRACE] = 0
        self.ipar[L.I_TRACE] = 1

    # -- sampling ----------------------------------------------------------------------------
    def start_sampling(
        self, vmax: float, nbins: int, sample_dt: float, first: float | None = None
    ) -> None:
        """Switch velocity sampling on, on ``[-vmax, vmax]``, every ``sample_dt`` from ``first``.

        ``first`` defaults to one ``sample_dt`` from now.
        """
        self.hist = np.zeros(nbins, dtype=np.int64)
        self.moments = np.zeros(10)
        # the per-species sums and pair counts cover the sampling phase
        self.sp_mom = np.zeros_like(self.sp_mom)
        self.pcount[:] = 0
        self.fpar[L.F_HIST_LO] = -vmax
        self.fpar[L.F_HIST_INVW] = nbins / (2.0 * vmax)
        self.fpar[L.F_SAMPLE_DT] = sample_dt
        if self.params.geometry == "circle":
            self.prof = np.zeros((self.params.profile_bins, 2))
        elif self.params.geometry == "box":
            # a mixture's profile also sums r_i^2 per bin (column 5), for its area fraction
            cols = 6 if self.params.mixture is not None else 5
            self.prof = np.zeros((self.params.profile_bins, cols))
        self.ipar[L.I_SAMPLING] = 1
        self.acc[L.A_SAMPLE_NEXT] = self.time + sample_dt if first is None else first


def _box_tables(p: SimulationParams, fp: np.ndarray, ip: np.ndarray, acc: np.ndarray) -> None:
    """The box's sides, gravity, profile axis and band in the kernel's parameter tables."""
    sides = p.sides
    ip[L.I_PER_X] = 1 if sides["left"] == "periodic" else 0
    ip[L.I_PER_Y] = 1 if sides["bottom"] == "periodic" else 0
    ip[L.I_SIDE_KICK] = WALL_KICK_CODES.get(p.wall_kick, 1)
    for k, name in enumerate(SIDES):
        kind = sides[name]
        ip[L.I_SIDE + k] = SIDE_CODES[kind]
        fp[L.F_SIDE_SCALE + k] = math.sqrt(p.wall_temperature) if kind == "thermal" else p.kick
    fp[L.F_WALL_ETA] = p.wall_eta
    fp[L.F_VIB_AMP] = p.amplitude
    fp[L.F_VIB_OMEGA] = p.frequency
    fp[L.F_VIB_PHASE] = p.wall_phase
    fp[L.F_VIB_RISE] = p.rise
    ip[L.I_VIB_WAVE] = WAVEFORMS.index(p.waveform)
    ip[L.I_VIB] = 1 if p.vibrating_wall else 0
    gx, gy = p.gravity
    fp[L.F_GX], fp[L.F_GY] = gx, gy
    acc[L.A_GX], acc[L.A_GY] = gx, gy
    ip[L.I_GRAV] = 1 if (gx != 0.0 or gy != 0.0) else 0
    ip[L.I_PROF_AXIS] = 0 if p.axis == "x" else 1
    extent = p.length if p.axis == "x" else p.height
    fp[L.F_PROF_INVW] = p.profile_bins / extent
    if p.band is not None:
        ip[L.I_BAND] = 1
        fp[L.F_BAND_LO], fp[L.F_BAND_HI] = p.band


def _check_inside(params: SimulationParams, positions: np.ndarray) -> None:
    if params.geometry == "box":
        sides = params.sides
        r, w, h = params.radius, params.length, params.height
        rd = np.asarray(params.species_radii)[species_of_disks(params)]
        for axis, extent, side in ((0, w, "left"), (1, h, "bottom")):
            z = positions[:, axis]
            if sides[side] == "periodic":
                ok = np.all((z >= 0) & (z < extent))
                where = f"[0, {extent:.6g})"
            else:
                ok = np.all((z >= rd) & (z <= extent - rd))
                where = f"[r_i, {extent:.6g} - r_i]"
            if not ok:
                raise ParameterError(f"positions: {'xy'[axis]} must lie in {where}")
        perx, pery = sides["left"] == "periodic", sides["bottom"] == "periodic"
        if params.mixture is not None:
            gap = min_gap_box_radii(positions, rd, w, h, perx, pery)
        else:
            gap = min_gap_box(positions, r, w, h, perx, pery)
        if gap < -1e-9 * r:
            raise ParameterError(f"positions: disks overlap (smallest gap {gap:.3g})")
        return
    radii = np.asarray(params.species_radii)[species_of_disks(params)]
    if params.geometry == "circle":
        excess = float(np.max(np.hypot(positions[:, 0], positions[:, 1]) + radii - params.length))
        if excess > 0:
            raise ParameterError(
                f"positions: a disk reaches beyond the wall (by {excess:.3g}): need |x| <= R - r"
            )
    elif np.any(positions < 0) or np.any(positions >= params.length):
        raise ParameterError(f"positions must lie in [0, L) with L = {params.length:.6g}")
    periodic = params.geometry == "periodic"
    if params.mixture is not None:
        gap = min_gap_radii(positions, radii, periodic, params.length)
    else:
        gap = min_gap(positions, params.radius, periodic, params.length)
    if gap < -1e-9 * params.radius:  # contacts to round-off are fine, overlaps are not
        raise ParameterError(f"positions: disks overlap (smallest gap {gap:.3g})")


def warm_up_compiler() -> float:
    """Compile (or load from cache) every kernel on a tiny system; returns the seconds it took."""
    start = time.perf_counter()
    for geometry, heating in (("periodic", "uniform"), ("circle", "boundary")):
        p = SimulationParams(
            n=16,
            phi=0.1,
            geometry=geometry,
            heating=heating,
            dt=0.1 if heating == "uniform" else None,
            eta=0.9,
        )
        e = Engine.create(p, np.random.default_rng(0))
        e.start_sampling(5.0, 10, 0.1)
        e.advance(collision_target=5, event_budget=1000)
        e.positions()
    p = SimulationParams(
        n=16, geometry="box", box=(12.0, 12.0), walls="x=periodic,bottom=thermal", gravity=(0, -1)
    )
    e = Engine.create(p, np.random.default_rng(0))
    e.start_sampling(5.0, 10, 0.1)
    e.advance(collision_target=5, event_budget=1000)
    e.positions()
    return time.perf_counter() - start
