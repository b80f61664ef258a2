"""Slow, independent NumPy reference for event-driven dynamics of (inelastic) hard disks.

This module is a deliberately simple brute-force implementation used by the test suite to
check the fast Numba event-driven engine event by event on small systems (N of order
20-50).  It uses a single global clock, recomputes every pair and wall time from scratch
after each event (O(N^2) per event) and has no cell lists, priority queue or local times.

Semantics (all disks have equal radius ``r`` and unit mass)
----------------------------------------------------------
Geometries
    ``"periodic"``: square box of side ``L`` (``box = L``), positions kept in ``[0, L)^2``,
    pair separations by the minimum-image convention (requires ``L > 4 r``).
    ``"circle"``: circular container of radius ``R`` (``box = R``) centred at the origin;
    a disk centre stays within ``R_w = R - r``.
Pair collision time
    ``dr = x_i - x_j`` (minimum image), ``dv = v_i - v_j``, ``b = dr.dv``,
    ``c = |dr|^2 - (2r)^2``, ``disc = b^2 - |dv|^2 c``.  Only if ``b < 0`` and
    ``disc >= 0``: ``dt = c / (-b + sqrt(disc))``; if ``c < 0`` (round-off overlap) and
    ``b < 0``: ``dt = 0``.
Wall collision time (circle)
    ``a = |v|^2``, ``b = x.v``, ``c = |x|^2 - R_w^2``; only for moving disks; if ``b > 0``:
    ``dt = -c / (b + sqrt(b^2 - a c))`` (``dt = 0`` if ``c > 0``), else
    ``dt = (-b + sqrt(b^2 - a c)) / a``.  The discriminant is clipped at zero.
Pair collision rule
    ``n = dr/|dr|`` at contact, ``g_n = (v_i - v_j).n``,
    ``v_i' = v_i - (1+e)/2 g_n n``, ``v_j' = v_j + (1+e)/2 g_n n``, energy loss
    ``(1 - e^2)/4 g_n^2``.
TC model (Luding & McNamara)
    ``e = 1`` if ``t - t_last[i] < tc`` or ``t - t_last[j] < tc`` (a "TC event"), else
    ``e = eta``.  ``t_last`` of both partners is set to ``t`` after every pair collision
    (wall collisions do not count) and starts at ``-inf``.  TC events are counted whenever
    the condition fires, also when ``eta == 1``.
Wall collision rule
    ``v' = v - 2 (v.n) n`` with ``n = x/|x|``, then optionally ``v' += -kick n`` with
    ``kick = wall_kick(i, n)``.
Event order
    The next event is the global minimum over all pair and wall times.  Exactly equal
    times are resolved by the lowest key ``(i, j)`` in lexicographic order, where a wall
    event of disk ``i`` has the key ``(i, -1)`` (so it precedes every pair ``(i, j)``).
    All disks are advanced to the event time.

Disks of several sizes and masses, rough disks
----------------------------------------------
With ``radii``, ``masses`` (per disk) the contact distance of a pair is ``r_i + r_j`` and the
wall radius of disk i is ``R - r_i``. With ``beta > -1`` (pair) or ``wall_beta > -1`` (circle
wall) disks carry angular velocities ``omega`` and moments of inertia ``I = inertia m r^2``.
A collision is then computed generically, without the closed forms of the engine: the
velocity of each contact point is ``v + omega z x a`` (``a`` the arm from the centre to the
contact point, in 3D with numpy cross products), the 2 x 2 matrix ``K`` that maps an impulse
``J`` on disk i (``-J`` on j; a wall takes nothing) to the change of the relative contact
velocity is built column by column from unit impulses along ``n`` and ``t = z x n``, and
``J`` solves ``K J = -(1 + e) g_n n - (1 + beta) g_t t`` (``np.linalg.solve``). Equal radii,
unit masses and ``beta = -1`` reduce this to the rule above. The energy loss is the change of
the total (translational + rotational) kinetic energy.

Periodic images
---------------
Predicting only with the minimum image at the current time would miss a collision that
happens through a different image after the minimum image of the pair has changed (two
disks in a box moving apart collide again "around the back").  To stay exact, the
reference never trusts its predictions beyond a horizon
``T = 0.9 (L/2 - 2r) / (2 max|v|)``: within ``T`` the relative displacement of any pair is
smaller than ``L/2 - 2r``, so no contact through a non-minimum image can occur.  If no
event occurs within ``T``, all disks are advanced by ``T`` (an unrecorded "idle step")
and all times are recomputed.  Idle steps do not change velocities; they only split a
free flight into pieces (round-off level differences in positions).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = [
    "GEOMETRIES",
    "collide_general",
    "collide_pair",
    "kinetic_energy",
    "min_pair_distance",
    "min_wall_distance",
    "minimum_image",
    "pair_collision_time",
    "random_state",
    "random_state_radii",
    "run_reference",
    "wall_collision_time",
]

GEOMETRIES = ("periodic", "circle")

#: Minimum surface gap used by :func:`random_state`.
PLACEMENT_GAP = 1e-9


def _check_geometry(geometry: str, radius: float, box: float) -> None:
    """Validate the geometry name and the container size.

    Parameters
    ----------
    geometry : str
        ``"periodic"`` or ``"circle"``.
    radius : float
        Disk radius.
    box : float
        Box side ``L`` (periodic) or container radius ``R`` (circle).

    Raises
    ------
    ValueError
        If the geometry is unknown or the container is too small.
    """
    if geometry not in GEOMETRIES:
        raise ValueError(f"geometry must be one of {GEOMETRIES}, got {geometry!r}")
    if not radius > 0:
        raise ValueError(f"radius must be positive, got {radius}")
    if geometry == "periodic" and not box > 4.0 * radius:
        raise ValueError(f"periodic box side L={box} must exceed 4 r = {4.0 * radius}")
    if geometry == "circle" and not box > radius:
        raise ValueError(f"container radius R={box} must exceed the disk radius {radius}")


def kinetic_energy(velocities: np.ndarray) -> float:
    """Total kinetic energy of unit-mass disks.

    Parameters
    ----------
    velocities : ndarray, shape (N, 2)
        Disk velocities.

    Returns
    -------
    float
        ``0.5 * sum_i |v_i|^2``.
    """
    v = np.asarray(velocities, dtype=np.float64)
    return 0.5 * float(np.sum(v * v))


def minimum_image(dr: np.ndarray, box: float) -> np.ndarray:
    """Apply the minimum-image convention of a square periodic box.

    Parameters
    ----------
    dr : ndarray, shape (..., 2)
        Separation vectors.
    box : float
        Box side ``L``.

    Returns
    -------
    ndarray, shape (..., 2)
        ``dr - L * rint(dr / L)``, components in ``[-L/2, L/2]``.
    """
    dr = np.asarray(dr, dtype=np.float64)
    return dr - box * np.rint(dr / box)


def _pair_separations(
    positions: np.ndarray, geometry: str, box: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Separations ``x_i - x_j`` of all pairs ``i < j``.

    Parameters
    ----------
    positions : ndarray, shape (N, 2)
        Disk centres.
    geometry : str
        ``"periodic"`` (minimum image) or ``"circle"``.
    box : float
        Box side ``L`` or container radius ``R``.

    Returns
    -------
    i, j : ndarray of int, shape (M,)
        Pair indices with ``i < j`` in lexicographic order, ``M = N (N - 1) / 2``.
    dr : ndarray, shape (M, 2)
        ``x_i - x_j`` (minimum image for periodic boxes).
    """
    x = np.asarray(positions, dtype=np.float64)
    i, j = np.triu_indices(x.shape[0], 1)
    dr = x[i] - x[j]
    if geometry == "periodic":
        dr = minimum_image(dr, box)
    return i, j, dr


def min_pair_distance(positions: np.ndarray, radius: float, geometry: str, box: float) -> float:
    """Smallest surface-to-surface gap between any two disks.

    Parameters
    ----------
    positions : ndarray, shape (N, 2)
        Disk centres.
    radius : float
        Disk radius ``r``.
    geometry : str
        ``"periodic"`` (minimum image) or ``"circle"``.
    box : float
        Box side ``L`` or container radius ``R``.

    Returns
    -------
    float
        ``min_{i<j} |x_i - x_j| - 2 r``; negative values mean overlap; ``inf`` if ``N < 2``.
        Contact is ``0`` up to round-off.
    """
    _check_geometry(geometry, radius, box)
    _, _, dr = _pair_separations(positions, geometry, box)
    if dr.shape[0] == 0:
        return float("inf")
    return float(np.sqrt(np.min(np.sum(dr * dr, axis=1))) - 2.0 * radius)


def min_wall_distance(positions: np.ndarray, radius: float, box: float) -> float:
    """Smallest gap between a disk and the wall of a circular container.

    Parameters
    ----------
    positions : ndarray, shape (N, 2)
        Disk centres.
    radius : float
        Disk radius ``r``.
    box : float
        Container radius ``R``.

    Returns
    -------
    float
        ``min_i (R - r - |x_i|)``; negative values mean a disk pokes through the wall;
        ``inf`` if ``N == 0``.
    """
    x = np.asarray(positions, dtype=np.float64)
    if x.shape[0] == 0:
        return float("inf")
    return float(box - radius - np.max(np.sqrt(np.sum(x * x, axis=1))))


def pair_collision_time(dr: np.ndarray, dv: np.ndarray, sigma: float) -> np.ndarray:
    """Time until two disks touch (vectorised over pairs).

    Parameters
    ----------
    dr : ndarray, shape (M, 2) or (2,)
        Separations ``x_i - x_j`` (already minimum-imaged where relevant).
    dv : ndarray, shape (M, 2) or (2,)
        Relative velocities ``v_i - v_j``.
    sigma : float
        Contact distance ``2 r``.

    Returns
    -------
    ndarray, shape (M,)
        Collision time ``dt >= 0``, ``inf`` for pairs that do not collide.  With
        ``b = dr.dv``, ``c = |dr|^2 - sigma^2`` and ``disc = b^2 - |dv|^2 c``, a finite
        time requires ``b < 0`` and ``disc >= 0`` and equals ``c / (-b + sqrt(disc))``;
        approaching pairs that overlap by round-off (``c < 0``) get ``dt = 0``.
    """
    dr = np.atleast_2d(np.asarray(dr, dtype=np.float64))
    dv = np.atleast_2d(np.asarray(dv, dtype=np.float64))
    b = np.sum(dr * dv, axis=1)
    c = np.sum(dr * dr, axis=1) - sigma * sigma
    dv2 = np.sum(dv * dv, axis=1)
    disc = b * b - dv2 * c
    dt = np.full(b.shape, np.inf)
    ok = (b < 0.0) & (disc >= 0.0)
    dt[ok] = c[ok] / (-b[ok] + np.sqrt(disc[ok]))
    dt[ok & (c < 0.0)] = 0.0
    return dt


def wall_collision_time(x: np.ndarray, v: np.ndarray, r_wall: float) -> np.ndarray:
    """Time until disk centres reach the circle ``|x| = r_wall`` moving outwards.

    Parameters
    ----------
    x : ndarray, shape (N, 2) or (2,)
        Disk centres (container centred at the origin).
    v : ndarray, shape (N, 2) or (2,)
        Disk velocities.
    r_wall : float
        Radius ``R_w = R - r`` reachable by a centre.

    Returns
    -------
    ndarray, shape (N,)
        Smallest ``dt >= 0`` with ``|x + v dt| = r_wall`` (the outward crossing),
        ``inf`` for disks at rest.  With ``a = |v|^2``, ``b = x.v``,
        ``c = |x|^2 - r_wall^2`` and ``D = max(b^2 - a c, 0)``: if ``b > 0``,
        ``dt = -c / (b + sqrt(D))`` (``0`` if ``c > 0``, round-off outside); otherwise
        ``dt = (-b + sqrt(D)) / a``.
    """
    x = np.atleast_2d(np.asarray(x, dtype=np.float64))
    v = np.atleast_2d(np.asarray(v, dtype=np.float64))
    a = np.sum(v * v, axis=1)
    b = np.sum(x * v, axis=1)
    c = np.sum(x * x, axis=1) - r_wall * r_wall
    sq = np.sqrt(np.maximum(b * b - a * c, 0.0))
    dt = np.full(a.shape, np.inf)
    moving = a > 0.0
    out = moving & (b > 0.0)
    dt[out] = -c[out] / (b[out] + sq[out])
    dt[out & (c > 0.0)] = 0.0
    inward = moving & (b <= 0.0)
    dt[inward] = (-b[inward] + sq[inward]) / a[inward]
    return dt


def collide_pair(
    v_i: np.ndarray, v_j: np.ndarray, rhat: np.ndarray, e: float
) -> tuple[np.ndarray, np.ndarray, float]:
    """Post-collision velocities of two unit-mass disks (paper eq. 1).

    Parameters
    ----------
    v_i, v_j : ndarray, shape (2,)
        Pre-collision velocities.
    rhat : ndarray, shape (2,)
        Unit vector ``(x_i - x_j)/|x_i - x_j|`` at contact.
    e : float
        Normal restitution coefficient.

    Returns
    -------
    v_i_new, v_j_new : ndarray, shape (2,)
        ``v_i - (1+e)/2 g_n rhat`` and ``v_j + (1+e)/2 g_n rhat`` with
        ``g_n = (v_i - v_j).rhat``.
    loss : float
        Kinetic energy lost, ``(1 - e^2)/4 g_n^2``.
    """
    g_n = float(np.dot(v_i - v_j, rhat))
    dp = 0.5 * (1.0 + e) * g_n * rhat
    return v_i - dp, v_j + dp, 0.25 * (1.0 - e * e) * g_n * g_n


def _cross_z(w: float, a: np.ndarray) -> np.ndarray:
    """(w z) x a for a 2D vector a, through numpy's 3D cross product."""
    return np.cross(np.array([0.0, 0.0, w]), np.array([a[0], a[1], 0.0]))[:2]


def _torque_z(a: np.ndarray, j: np.ndarray) -> float:
    """z component of a x J."""
    return float(np.cross(np.array([a[0], a[1], 0.0]), np.array([j[0], j[1], 0.0]))[2])


def collide_general(
    bodies: list[tuple[np.ndarray, float, float, float, np.ndarray, float]],
    nhat: np.ndarray,
    e: float,
    beta: float,
) -> tuple[list[tuple[np.ndarray, float]], float]:
    """Impulsive collision of one or two bodies at one contact point (see the module docs).

    Parameters
    ----------
    bodies : list
        One (a wall collision) or two entries ``(v, omega, m, I, arm, sign)``: velocity,
        angular velocity, mass, moment of inertia (``inf`` for no rotation), arm from the
        centre to the contact point and the sign with which the body receives ``J``.
    nhat : ndarray (2,)
        Contact normal; the relative contact velocity is that of body 0 minus that of
        body 1 (or minus 0 for a wall).
    e, beta : float
        Normal and tangential restitution.

    Returns
    -------
    new : list of (v', omega')
    loss : float
        Kinetic energy (translational + rotational) lost.
    """
    t_hat = np.array([-nhat[1], nhat[0]])

    def contact_velocity(state):
        g = np.zeros(2)
        for (_, _, _, _, arm, sign), (v, w) in zip(bodies, state, strict=True):
            g += sign * (v + _cross_z(w, arm))
        return g

    def apply(state, jvec):
        out = []
        for (_, _, m, inertia, arm, sign), (v, w) in zip(bodies, state, strict=True):
            out.append((v + sign * jvec / m, w + sign * _torque_z(arm, jvec) / inertia))
        return out

    state = [(b[0].copy(), float(b[1])) for b in bodies]
    g = contact_velocity(state)
    zero = contact_velocity([(np.zeros(2), 0.0) for _ in bodies])
    k = np.column_stack(
        [
            contact_velocity(apply([(np.zeros(2), 0.0) for _ in bodies], u)) - zero
            for u in (nhat, t_hat)
        ]
    )
    target = -(1.0 + e) * np.dot(g, nhat) * nhat - (1.0 + beta) * np.dot(g, t_hat) * t_hat
    coef = np.linalg.solve(k, target)
    jvec = coef[0] * nhat + coef[1] * t_hat
    new = apply(state, jvec)

    def energy(st):
        tot = 0.0
        for (_, _, m, inertia, _, _), (v, w) in zip(bodies, st, strict=True):
            tot += 0.5 * m * float(np.dot(v, v))
            if np.isfinite(inertia):
                tot += 0.5 * inertia * w * w
        return tot

    return new, energy(state) - energy(new)


def random_state(
    n: int,
    radius: float,
    geometry: str,
    box: float,
    seed: int | None,
    temperature: float = 1.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Random non-overlapping initial state with Maxwellian velocities.

    Disks are placed one at a time uniformly in the accessible region (``[0, L)^2``, or
    the disk ``|x| <= R - r - 1e-9``) and rejected if their surface gap to an already
    placed disk is below ``1e-9``.

    Parameters
    ----------
    n : int
        Number of disks.
    radius : float
        Disk radius ``r``.
    geometry : str
        ``"periodic"`` or ``"circle"``.
    box : float
        Box side ``L`` or container radius ``R``.
    seed : int or None
        Seed for :func:`numpy.random.default_rng`.
    temperature : float, optional
        Variance of each velocity component (unit mass, ``k_B = 1``) before the mean
        is removed.

    Returns
    -------
    positions : ndarray, shape (n, 2)
        Disk centres.
    velocities : ndarray, shape (n, 2)
        Gaussian velocities with the mean subtracted (zero total momentum for ``n > 1``;
        a single disk keeps its drawn velocity).

    Raises
    ------
    RuntimeError
        If the disks cannot be placed within ``1000 n + 10000`` attempts (too dense).
    """
    _check_geometry(geometry, radius, box)
    rng = np.random.default_rng(seed)
    sigma = 2.0 * radius
    pos = np.empty((n, 2), dtype=np.float64)
    r_max = box - radius - PLACEMENT_GAP
    if geometry == "circle" and r_max < 0.0:
        raise ValueError("container too small for a single disk")
    placed = 0
    attempts = 0
    max_attempts = 1000 * n + 10000
    while placed < n:
        attempts += 1
        if attempts > max_attempts:
            raise RuntimeError(f"could only place {placed} of {n} disks")
        if geometry == "periodic":
            p = rng.uniform(0.0, box, size=2)
        else:
            rho = r_max * np.sqrt(rng.uniform())
            phi = rng.uniform(0.0, 2.0 * np.pi)
            p = np.array([rho * np.cos(phi), rho * np.sin(phi)])
        if placed:
            d = pos[:placed] - p
            if geometry == "periodic":
                d = minimum_image(d, box)
            if np.min(np.sqrt(np.sum(d * d, axis=1))) < sigma + PLACEMENT_GAP:
                continue
        pos[placed] = p
        placed += 1
    vel = rng.normal(0.0, np.sqrt(temperature), size=(n, 2))
    if n > 1:
        vel -= vel.mean(axis=0)
    return pos, vel


def random_state_radii(
    radii: np.ndarray,
    masses: np.ndarray,
    geometry: str,
    box: float,
    seed: int | None,
    temperature: float = 1.0,
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`random_state` for disks of the given radii and masses (per disk).

    Disks are placed in the given order by rejection (surface gap >= ``1e-9``) and get
    velocities of variance ``temperature / m`` per component, with the mass-weighted mean
    removed.
    """
    radii = np.asarray(radii, dtype=np.float64)
    masses = np.asarray(masses, dtype=np.float64)
    n = radii.size
    rng = np.random.default_rng(seed)
    pos = np.empty((n, 2), dtype=np.float64)
    placed = attempts = 0
    while placed < n:
        attempts += 1
        if attempts > 1000 * n + 10000:
            raise RuntimeError(f"could only place {placed} of {n} disks")
        r = radii[placed]
        if geometry == "periodic":
            p = rng.uniform(0.0, box, size=2)
        else:
            rho = (box - r - PLACEMENT_GAP) * np.sqrt(rng.uniform())
            ang = rng.uniform(0.0, 2.0 * np.pi)
            p = np.array([rho * np.cos(ang), rho * np.sin(ang)])
        if placed:
            d = pos[:placed] - p
            if geometry == "periodic":
                d = minimum_image(d, box)
            gap = np.sqrt(np.sum(d * d, axis=1)) - radii[:placed] - r
            if np.min(gap) < PLACEMENT_GAP:
                continue
        pos[placed] = p
        placed += 1
    vel = rng.normal(0.0, 1.0, size=(n, 2)) * np.sqrt(temperature / masses)[:, None]
    vel -= (masses[:, None] * vel).sum(axis=0) / masses.sum()
    return pos, vel


def _wrap(x: np.ndarray, box: float) -> np.ndarray:
    """Wrap positions into ``[0, L)`` in place (guarding ``mod`` returning ``L``).

    Parameters
    ----------
    x : ndarray
        Positions, modified in place.
    box : float
        Box side ``L``.

    Returns
    -------
    ndarray
        The same array.
    """
    np.mod(x, box, out=x)
    x[x >= box] -= box
    return x


def run_reference(
    positions: np.ndarray,
    velocities: np.ndarray,
    radius: float,
    geometry: str,
    box: float,
    eta: float = 1.0,
    tc: float = 0.0,
    n_events: int = 100,
    wall_kick: Callable[[int, np.ndarray], float] | None = None,
    *,
    record: bool = False,
    max_idle_steps: int = 10_000,
    max_zero_time_events: int = 10_000,
    radii: np.ndarray | None = None,
    masses: np.ndarray | None = None,
    omegas: np.ndarray | None = None,
    beta: float = -1.0,
    wall_beta: float = -1.0,
    inertia: float = 0.5,
    restitution: Callable[[float], float] | None = None,
    pair_eta: Callable[[int, int, float], float] | None = None,
) -> dict:
    """Run brute-force event-driven dynamics of hard disks for ``n_events`` events.

    See the module docstring for the exact semantics.

    Parameters
    ----------
    positions : ndarray, shape (N, 2)
        Disk centres at ``t = 0`` (not modified).  Periodic positions are wrapped into
        ``[0, L)``.
    velocities : ndarray, shape (N, 2)
        Velocities at ``t = 0`` (not modified).
    radius : float
        Disk radius ``r`` (all disks equal, unit mass).
    geometry : str
        ``"periodic"`` or ``"circle"``.
    box : float
        Box side ``L`` (periodic) or container radius ``R`` (circle).
    eta : float, optional
        Restitution coefficient of inelastic collisions, ``0 < eta <= 1``.
    tc : float, optional
        TC-model time: a pair collision is elastic if either partner had a pair
        collision less than ``tc`` ago.  ``0`` disables the TC rule.
    n_events : int, optional
        Number of (pair + wall) events to process.
    wall_kick : callable, optional
        ``wall_kick(i, n_hat) -> float``, called after the elastic reflection of disk
        ``i`` at the wall with outward unit normal ``n_hat`` (a copy); the returned
        speed is added inwards, ``v' += -kick * n_hat``.  Circle geometry only.
    record : bool, optional
        If true, also return the positions and velocities right after every event.
    max_idle_steps : int, optional
        Periodic boxes only: stop early after this many consecutive horizon steps
        without an event (e.g. two disks that never meet).
    max_zero_time_events : int, optional
        Raise if more than this many consecutive events occur at ``dt = 0`` (guards
        against a round-off livelock).
    radii, masses : ndarray (N,), optional
        Per-disk radius and mass (default: ``radius`` and 1 for every disk).
    omegas : ndarray (N,), optional
        Initial angular velocities (default 0).
    beta, wall_beta : float, optional
        Tangential restitution of pair and wall collisions (-1: smooth, the default).
    inertia : float, optional
        Moment of inertia in units of ``m r^2``.
    restitution : callable, optional
        ``restitution(g_n) -> e``: the normal restitution as a function of the normal
        approach speed ``g_n >= 0`` (velocity-dependent laws); replaces ``eta`` where the TC
        rule does not fire.
    pair_eta : callable, optional
        ``pair_eta(i, j, g_n) -> e``: the restitution of the pair of disks ``i``, ``j`` (e.g. by
        species) at normal approach speed ``g_n``; replaces ``eta`` where the TC rule does
        not fire (``restitution`` wins).

    Returns
    -------
    dict
        ``events`` : ndarray (K, 4) of float64, rows ``[time, kind, i, j]`` with
        ``kind = 0`` for a pair collision (``i < j``) and ``kind = 1`` for a wall
        collision (``j = -1``); ``K < n_events`` only if the system has no further
        events.
        ``positions``, ``velocities`` : ndarray (N, 2), state right after the last event
        (post-collision velocities; positions wrapped for periodic boxes); the initial
        state if there was no event.
        ``time`` : float, time of the last event (``0.0`` if none).
        ``energy_lost`` : float, sum of ``(1 - e^2)/4 g_n^2`` over pair collisions.
        ``energy_injected`` : float, kinetic energy added by ``wall_kick``.
        ``tc_events`` : int, pair collisions made elastic by the TC rule.
        ``collisions`` : int, pair collisions.
        ``wall_collisions`` : int, wall collisions.
        ``t_last`` : ndarray (N,), time of the last pair collision of each disk
        (``-inf`` if none).
        ``idle_steps`` : int, horizon steps taken (periodic only).
        ``omegas`` : ndarray (N,), angular velocities after the last event.
        ``rotational_energy`` : float, sum of ``I omega^2 / 2`` after the last event.
        If ``record``: ``event_positions``, ``event_velocities`` : ndarray (K, N, 2).

    Raises
    ------
    ValueError
        For invalid arguments or an initial overlap larger than ``1e-9``.
    RuntimeError
        If more than ``max_zero_time_events`` consecutive events happen at ``dt = 0``.
    """
    _check_geometry(geometry, radius, box)
    if not 0.0 < eta <= 1.0:
        raise ValueError(f"eta must be in (0, 1], got {eta}")
    if tc < 0.0:
        raise ValueError(f"tc must be non-negative, got {tc}")
    x = np.array(positions, dtype=np.float64, copy=True)
    v = np.array(velocities, dtype=np.float64, copy=True)
    if x.ndim != 2 or x.shape[1] != 2 or v.shape != x.shape:
        raise ValueError("positions and velocities must both have shape (N, 2)")
    n = x.shape[0]
    periodic = geometry == "periodic"
    if wall_kick is not None and periodic:
        raise ValueError("wall_kick requires the circle geometry")
    rad = np.full(n, float(radius)) if radii is None else np.asarray(radii, dtype=np.float64)
    mass = np.ones(n) if masses is None else np.asarray(masses, dtype=np.float64)
    w = np.zeros(n) if omegas is None else np.array(omegas, dtype=np.float64, copy=True)
    inert = inertia * mass * rad * rad
    general = radii is not None or masses is not None or beta > -1.0 or wall_beta > -1.0
    if radii is None:
        if periodic:
            _wrap(x, box)
        elif n and min_wall_distance(x, radius, box) < -1e-9:
            raise ValueError("a disk starts outside the container")
        if min_pair_distance(x, radius, geometry, box) < -1e-9:
            raise ValueError("initial configuration has overlapping disks")
    else:
        if periodic:
            _wrap(x, box)
        elif n and np.max(np.sqrt(np.sum(x * x, axis=1)) + rad) - box > 1e-9:
            raise ValueError("a disk starts outside the container")
    r_wall = box - rad

    pi, pj = np.triu_indices(n, 1)
    sigma = rad[pi] + rad[pj]
    if radii is not None:
        dr0 = x[pi] - x[pj]
        if periodic:
            dr0 = minimum_image(dr0, box)
        if n > 1 and np.min(np.sqrt(np.sum(dr0 * dr0, axis=1)) - sigma) < -1e-9:
            raise ValueError("initial configuration has overlapping disks")
    sigma_max = float(sigma.max()) if sigma.size else 2.0 * radius
    # Candidate keys for tie-breaking: pairs (i, j), then walls (i, -1).
    if periodic:
        key_i, key_j = pi, pj
    else:
        key_i = np.concatenate([pi, np.arange(n)])
        key_j = np.concatenate([pj, np.full(n, -1)])

    t = 0.0
    t_last = np.full(n, -np.inf)
    events: list[tuple[float, int, int, int]] = []
    rec_x: list[np.ndarray] = []
    rec_v: list[np.ndarray] = []
    last_x, last_v, last_t = x.copy(), v.copy(), 0.0
    energy_lost = 0.0
    energy_injected = 0.0
    tc_events = collisions = wall_collisions = 0
    idle_steps = idle_run = zero_run = 0

    while len(events) < n_events:
        dr = x[pi] - x[pj]
        if periodic:
            dr = minimum_image(dr, box)
        times = pair_collision_time(dr, v[pi] - v[pj], sigma)
        if not periodic:
            times = np.concatenate([times, wall_collision_time(x, v, r_wall)])
        t_min = float(times.min()) if times.size else np.inf

        if periodic:
            v_max = float(np.sqrt(np.max(np.sum(v * v, axis=1)))) if n else 0.0
            if n < 2 or v_max == 0.0:
                break
            horizon = 0.9 * (0.5 * box - sigma_max) / (2.0 * v_max)
            if t_min > horizon:
                idle_run += 1
                if idle_run > max_idle_steps:
                    break
                idle_steps += 1
                x += v * horizon
                _wrap(x, box)
                t += horizon
                continue
        if not np.isfinite(t_min):
            break
        idle_run = 0
        zero_run = zero_run + 1 if t_min == 0.0 else 0
        if zero_run > max_zero_time_events:
            raise RuntimeError("too many consecutive zero-time events (round-off livelock)")

        tied = np.flatnonzero(times == t_min)
        k = int(tied[np.lexsort((key_j[tied], key_i[tied]))[0]])
        i, j = int(key_i[k]), int(key_j[k])

        x += v * t_min
        if periodic:
            _wrap(x, box)
        t += t_min

        if j >= 0:
            d = x[i] - x[j]
            if periodic:
                d = minimum_image(d, box)
            rhat = d / np.sqrt(np.dot(d, d))
            tc_fired = (t - t_last[i] < tc) or (t - t_last[j] < tc)
            e = 1.0 if tc_fired else eta
            if pair_eta is not None and not tc_fired:
                e = float(pair_eta(i, j, max(-float(np.dot(v[i] - v[j], rhat)), 0.0)))
            if restitution is not None and not tc_fired:
                e = float(restitution(max(-float(np.dot(v[i] - v[j], rhat)), 0.0)))
            if general:
                bodies = [
                    (v[i].copy(), w[i], mass[i], inert[i], -rad[i] * rhat, 1.0),
                    (v[j].copy(), w[j], mass[j], inert[j], rad[j] * rhat, -1.0),
                ]
                loss = 0.0
                if np.dot(v[i] - v[j], rhat) < 0.0:  # a receding pair keeps its velocities
                    new, loss = collide_general(bodies, rhat, e, beta)
                    (v[i], w[i]), (v[j], w[j]) = new
            else:
                v[i], v[j], loss = collide_pair(v[i].copy(), v[j].copy(), rhat, e)
            energy_lost += loss
            tc_events += int(tc_fired)
            collisions += 1
            t_last[i] = t_last[j] = t
            events.append((t, 0, i, j))
        else:
            nhat = x[i] / np.sqrt(np.dot(x[i], x[i]))
            v[i] = v[i] - 2.0 * np.dot(v[i], nhat) * nhat
            if wall_beta > -1.0:
                # the normal part is reflected already; e = -1 keeps it (no normal impulse),
                # so that only the tangential rule acts
                new, wall_loss = collide_general(
                    [(v[i].copy(), w[i], mass[i], inert[i], rad[i] * nhat, 1.0)],
                    nhat,
                    -1.0,
                    wall_beta,
                )
                (v[i], w[i]) = new[0]
                energy_lost += wall_loss
            if wall_kick is not None:
                ke0 = 0.5 * float(np.dot(v[i], v[i]))
                kick = float(wall_kick(i, nhat.copy()))
                v[i] = v[i] - kick * nhat
                energy_injected += 0.5 * float(np.dot(v[i], v[i])) - ke0
            wall_collisions += 1
            events.append((t, 1, i, -1))

        last_x, last_v, last_t = x.copy(), v.copy(), t
        if record:
            rec_x.append(last_x)
            rec_v.append(last_v)

    out = {
        "events": np.array(events, dtype=np.float64).reshape(-1, 4),
        "positions": last_x,
        "velocities": last_v,
        "time": last_t,
        "energy_lost": energy_lost,
        "energy_injected": energy_injected,
        "tc_events": tc_events,
        "collisions": collisions,
        "wall_collisions": wall_collisions,
        "t_last": t_last.copy(),
        "idle_steps": idle_steps,
        "omegas": w.copy(),
        "rotational_energy": float(0.5 * np.sum(inert * w * w)),
    }
    if record:
        out["event_positions"] = np.array(rec_x, dtype=np.float64).reshape(-1, n, 2)
        out["event_velocities"] = np.array(rec_v, dtype=np.float64).reshape(-1, n, 2)
    return out
