"""Locals: the container's walls, their predictor and executor (DynamO's "locals").

Today's wall: the circle of radius R (disk centres stay within R - r), specular, with an
optional inward kick (``I_WALL_KICK``: 0 elastic, 1 half-normal, 2 fixed, 3 exponential), or a
thermal wall (4) that draws the outgoing velocity afresh at the temperature ``scale**2``. The
event loop calls :func:`wall_predict` in every prediction and :func:`wall_hit` for a wall
event, and knows nothing else about walls. A box whose sides are walls of their own kind
(elastic, inelastic, thermal, kicking, vibrating) fits here: :func:`wall_predict` takes the
earliest side and stores which one it is in a per-disk column; :func:`wall_hit` takes the
side's normal and hands the velocity to that side's rule, of which :func:`wall_rule` is
today's only one.

The box (``GEOM_BOX``, ``[0, W] x [0, H]``, disk centres within ``[r, W - r] x [r, H - r]``):
each side s (0 left, 1 right, 2 bottom, 3 top) has its kind in ``ipar[I_SIDE + s]``:
periodic (-1, no wall: the cell grid wraps), elastic, inelastic (restitution ``F_WALL_ETA``),
thermal (at ``F_SIDE_SCALE + s`` = sqrt(T_w)), kick (elastic plus an inward kick of the
distribution ``I_SIDE_KICK`` and scale ``F_SIDE_SCALE + s``), vibrating. The predictor
:func:`box_wall_time` takes the earliest side, each from the exact root of its quadratic under
gravity (:func:`~granulargas._core.collision.reach_time`); the executor
:func:`box_wall_hit` finds the side again as the one whose contact plane the disk is on (no
per-disk column is needed), puts the centre exactly on that plane (so that round-off never
lets a disk sink into a wall nor predicts the hit just done again), and applies the side's
rule. A disk at rest on an elastic or inelastic floor under gravity is hit again at once,
for ever: that is inelastic collapse at a wall, and the stall check reports it; thermal, kick
and vibrating floors give it speed and keep it alive.
"""

import math

import numba as nb

from granulargas._core import layout as L
from granulargas._core.collision import INF, reach_time, wall_contact_time
from granulargas._core.heating import wall_kick_speed
from granulargas._core.state import integrate_energy, integrate_rotation
from granulargas._core.vibration import contact_time, wall_collision, wall_motion


@nb.njit(cache=True, inline="always")
def wall_predict(t, x, y, vx, vy, r, fpar, ipar):
    """Time of the next wall hit of a disk of radius r at (x, y) with velocity (vx, vy) at time
    t; inf if the geometry has no wall."""
    if ipar[L.I_GEOM] == L.GEOM_CIRCLE:
        rw = fpar[L.F_BOX] - r
        return t + wall_contact_time(x, y, vx, vy, rw * rw)
    return INF


@nb.njit(cache=True, inline="always")
def vibrating_side(s, fpar):
    """Axis (0 x, 1 y), side sign (+1: the disks on the plate's + side) and mean plane of a
    vibrating side s. The plate moves inside the box, z_w in [0, 2A] at the left and bottom,
    [extent - 2A, extent] at the right and top, so disk centres stay within [r, extent - r]."""
    amp = fpar[L.F_VIB_AMP]
    if s == L.SIDE_LEFT:
        return 0, 1, amp
    if s == L.SIDE_RIGHT:
        return 0, -1, fpar[L.F_BOX] - amp
    if s == L.SIDE_BOTTOM:
        return 1, 1, amp
    return 1, -1, fpar[L.F_BOX_Y] - amp


@nb.njit(cache=True, inline="always")
def vibrating_time(s, t, x, y, vx, vy, r, fpar, ipar, horizon):
    """Absolute time of the next hit of vibrating side s by a disk of radius r (inf: none
    before ``horizon``)."""
    ax, sg, zb = vibrating_side(s, fpar)
    if ax == 0:
        z, u, g = x, vx, fpar[L.F_GX]
    else:
        z, u, g = y, vy, fpar[L.F_GY]
    return contact_time(
        t,
        z,
        u,
        g,
        sg,
        zb,
        r,
        fpar[L.F_VIB_AMP],
        fpar[L.F_VIB_OMEGA],
        fpar[L.F_VIB_PHASE],
        ipar[L.I_VIB_WAVE],
        fpar[L.F_VIB_RISE],
        horizon,
    )


@nb.njit(cache=True, inline="always")
def side_gap(s, x, y, r, fpar):
    """Distance of the centre at (x, y) of a disk of radius r from side s's contact plane
    (negative: beyond it)."""
    if s == L.SIDE_LEFT:
        return x - r
    if s == L.SIDE_RIGHT:
        return fpar[L.F_BOX] - r - x
    if s == L.SIDE_BOTTOM:
        return y - r
    return fpar[L.F_BOX_Y] - r - y


@nb.njit(cache=True, inline="always")
def side_normal(s):
    """Outward unit normal of side s."""
    if s == L.SIDE_LEFT:
        return -1.0, 0.0
    if s == L.SIDE_RIGHT:
        return 1.0, 0.0
    if s == L.SIDE_BOTTOM:
        return 0.0, -1.0
    return 0.0, 1.0


# Inlined into the box's predictors (issue 12, eleventh pass): a call cost more in argument
# passing than the two sides of a box under gravity cost to solve.
@nb.njit(cache=True, inline="always")
def box_wall_time(t, x, y, vx, vy, r, fpar, ipar, horizon=INF):
    """Time until a disk of radius r at (x, y) with velocity (vx, vy) at time t reaches the
    first wall side of the box (under gravity ``F_GX``, ``F_GY``; 0 without), inf if none lies
    ahead.

    Vibrating sides are solved last, up to the earliest fixed side or ``horizon`` (absolute
    time: the disk's next pair candidate or cell crossing, at which it is predicted again; a
    crossing re-predicts the wall when ``I_VIB`` is set), whichever comes first
    (:func:`~granulargas._core.vibration.contact_time`). Fixed sides ignore ``horizon``."""
    gx = fpar[L.F_GX]
    gy = fpar[L.F_GY]
    best = INF
    vib = False
    for s in range(4):
        kind = ipar[L.I_SIDE + s]
        if kind < 0:
            continue
        if kind == L.SIDE_VIBRATING:
            vib = True
            continue
        nx, ny = side_normal(s)
        tau = reach_time(side_gap(s, x, y, r, fpar), vx * nx + vy * ny, gx * nx + gy * ny)
        if tau < best:
            best = tau
    if vib:
        for s in range(4):
            if ipar[L.I_SIDE + s] == L.SIDE_VIBRATING:
                tc = vibrating_time(s, t, x, y, vx, vy, r, fpar, ipar, min(t + best, horizon))
                if tc - t < best:
                    best = tc - t
    return best


@nb.njit(cache=True, _nrt=False)
def box_wall_hit(i, t, pf, pi, omega, spec, pcount, fpar, ipar, acc, cnt, rng):
    """Execute disk i's wall hit at time t in the box (i already advanced to t).

    In a mixture (``I_MIXTURE``) the side gaps use the disk's own radius and the energy and
    momentum sums its mass; the wall rules act on velocities (kicks are equal velocity kicks,
    the thermal wall draws at T_w / m), as in the circle's :func:`wall_hit_particle`. With one
    species m = 1 and every product by it is exact, so that path is the arithmetic it was.
    The thermal and vibrating sides are smooth (a rough disk keeps its spin there); with
    ``I_ROUGH_WALL`` (``wall_beta`` > -1) the elastic, inelastic and kick sides then also
    reverse the tangential slip of the contact point as the circle's wall does
    (:func:`rough_wall`, after the side's normal rule), the energy lost counted as dissipated.
    """
    sp = 0
    if ipar[L.I_MIXTURE] == 1:
        sp = pi[i, L.PI_SPECIES]
        r = spec[sp, L.SP_RADIUS]
        m = spec[sp, L.SP_MASS]
    else:
        r = fpar[L.F_RADIUS]
        m = 1.0
    x = pf[i, L.PF_X]
    y = pf[i, L.PF_Y]
    s = -1
    best = INF
    for k in range(4):
        kind = ipar[L.I_SIDE + k]
        if kind < 0:
            continue
        if kind == L.SIDE_VIBRATING:
            ax, sg, zb = vibrating_side(k, fpar)
            zw, _ = wall_motion(
                t,
                fpar[L.F_VIB_AMP],
                fpar[L.F_VIB_OMEGA],
                fpar[L.F_VIB_PHASE],
                ipar[L.I_VIB_WAVE],
                fpar[L.F_VIB_RISE],
            )
            d = sg * ((x if ax == 0 else y) - zb - zw) - r
        else:
            d = side_gap(k, x, y, r, fpar)
        if d < best:
            best = d
            s = k
    if s < 0:
        return
    if ipar[L.I_SIDE + s] == L.SIDE_VIBRATING:
        vibrating_hit(i, s, t, r, m, sp, pf, pi, pcount, fpar, ipar, acc, cnt)
        return
    # on the contact plane exactly: the next prediction starts from a gap of 0
    if s == L.SIDE_LEFT:
        pf[i, L.PF_X] = r
    elif s == L.SIDE_RIGHT:
        pf[i, L.PF_X] = fpar[L.F_BOX] - r
    elif s == L.SIDE_BOTTOM:
        pf[i, L.PF_Y] = r
    else:
        pf[i, L.PF_Y] = fpar[L.F_BOX_Y] - r
    nx, ny = side_normal(s)
    vx = pf[i, L.PF_VX]
    vy = pf[i, L.PF_VY]
    vn = vx * nx + vy * ny
    an = fpar[L.F_GX] * nx + fpar[L.F_GY] * ny
    # moving into the wall, or at rest on it and pushed into it by gravity
    if not (vn > 0.0 or (vn == 0.0 and an > 0.0)):
        return
    integrate_energy(acc, t, fpar[L.F_MTOT])
    kind = ipar[L.I_SIDE + s]
    scale = fpar[L.F_SIDE_SCALE + s]
    if kind == L.SIDE_INELASTIC:
        dvn = -(1.0 + fpar[L.F_WALL_ETA]) * vn
        nvx = vx + dvn * nx
        nvy = vy + dvn * ny
    elif kind == L.SIDE_THERMAL:
        if ipar[L.I_MIXTURE] == 1:
            scale /= math.sqrt(m)  # the velocity drawn at T_w / m
        nvx, nvy, dvn = wall_rule(vx, vy, nx, ny, vn, 4, scale, rng)
    elif kind == L.SIDE_KICK:
        nvx, nvy, dvn = wall_rule(vx, vy, nx, ny, vn, ipar[L.I_SIDE_KICK], scale, rng)
    else:
        nvx, nvy, dvn = wall_rule(vx, vy, nx, ny, vn, 0, 0.0, rng)
    de = 0.5 * m * (nvx * nvx + nvy * nvy - vx * vx - vy * vy)
    acc[L.A_KE] += de
    if kind == L.SIDE_INELASTIC:
        acc[L.A_DISSIPATED] -= de
    else:
        acc[L.A_INJECTED] += de
    if ipar[L.I_ROUGH_WALL] == 1 and kind != L.SIDE_THERMAL:
        inertia = spec[sp, L.SP_INERTIA]
        w = omega[i]
        ux, uy, nw = rough_wall(nvx, nvy, w, nx, ny, r, inertia / (m * r * r), fpar[L.F_WALL_BETA])
        dtr = 0.5 * m * (ux * ux + uy * uy - nvx * nvx - nvy * nvy)
        drot = 0.5 * inertia * (nw * nw - w * w)
        integrate_rotation(acc, t)
        acc[L.A_KE] += dtr
        acc[L.A_ROT] += drot
        acc[L.A_DISSIPATED] -= dtr + drot
        omega[i] = nw
        nvx = ux
        nvy = uy
    acc[L.A_PX] += m * (nvx - vx)
    acc[L.A_PY] += m * (nvy - vy)
    acc[L.A_WALL_IMPULSE] -= m * dvn
    acc[L.A_SIDE_INJ + s] += de
    acc[L.A_SIDE_IMP + s] -= m * dvn
    pf[i, L.PF_VX] = nvx
    pf[i, L.PF_VY] = nvy
    pi[i, L.PI_COUNT] += 1
    cnt[L.C_WALL] += 1
    cnt[L.C_SIDE_HITS + s] += 1
    if kind == L.SIDE_THERMAL or kind == L.SIDE_KICK:
        cnt[L.C_KICKS] += 1
        if ipar[L.I_MIXTURE] == 1:
            pcount[sp, pcount.shape[0]] += 1  # per-species kicks: the last column


@nb.njit(cache=True, _nrt=False)
def vibrating_hit(i, s, t, r, m, sp, pf, pi, pcount, fpar, ipar, acc, cnt):
    """Disk i (radius r, mass m) hits vibrating side s at time t: put it on the plate, apply
    the rule in the plate's frame (:func:`~granulargas._core.vibration.wall_collision`, an
    elastic plate) and book the energy the plate gave as injected (m times the velocity
    change's energy); in a mixture the hit counts as a kick of species sp."""
    ax, sg, zb = vibrating_side(s, fpar)
    zw, uw = wall_motion(
        t,
        fpar[L.F_VIB_AMP],
        fpar[L.F_VIB_OMEGA],
        fpar[L.F_VIB_PHASE],
        ipar[L.I_VIB_WAVE],
        fpar[L.F_VIB_RISE],
    )
    col = L.PF_X if ax == 0 else L.PF_Y
    # on the plate exactly: the next prediction starts from a gap of 0, leaving
    pf[i, col] = zb + zw + sg * r
    vx = pf[i, L.PF_VX]
    vy = pf[i, L.PF_VY]
    u = vx if ax == 0 else vy
    un2, _, _ = wall_collision(u, uw, sg, 1.0, 0.0)
    if un2 == u:
        return  # not approaching the plate (a grazing hit, round-off)
    integrate_energy(acc, t, fpar[L.F_MTOT])
    nvx = un2 if ax == 0 else vx
    nvy = un2 if ax == 1 else vy
    nx, ny = side_normal(s)
    dvn = (nvx - vx) * nx + (nvy - vy) * ny
    de = 0.5 * m * (nvx * nvx + nvy * nvy - vx * vx - vy * vy)
    acc[L.A_KE] += de
    acc[L.A_INJECTED] += de
    acc[L.A_PX] += m * (nvx - vx)
    acc[L.A_PY] += m * (nvy - vy)
    acc[L.A_WALL_IMPULSE] -= m * dvn
    acc[L.A_SIDE_INJ + s] += de
    acc[L.A_SIDE_IMP + s] -= m * dvn
    pf[i, L.PF_VX] = nvx
    pf[i, L.PF_VY] = nvy
    pi[i, L.PI_COUNT] += 1
    cnt[L.C_WALL] += 1
    cnt[L.C_SIDE_HITS + s] += 1
    cnt[L.C_KICKS] += 1
    if ipar[L.I_MIXTURE] == 1:
        pcount[sp, pcount.shape[0]] += 1


@nb.njit(cache=True, inline="always")
def wall_rule(vx, vy, nx, ny, vn, kind, scale, rng):
    """Velocity after a hit on a wall of outward normal (nx, ny) by a disk with normal velocity
    vn > 0. Returns (vx', vy', normal velocity change).

    Kinds 0-3: specular, plus an inward kick of the kind ``kind`` and scale ``scale``
    (:func:`~granulargas._core.heating.wall_kick_speed`). Kind 4, the thermal wall at
    T_w = ``scale**2``: the outgoing velocity is drawn afresh, its inward normal speed u from
    the flux-weighted Maxwellian p(u) ~ u exp(-u^2 / 2 T_w) (u^2 / 2 T_w is a standard
    exponential: one draw), then its tangential component from N(0, T_w) (one draw).
    """
    if kind == 4:
        u = scale * math.sqrt(2.0 * rng.standard_exponential())
        w = scale * rng.standard_normal()
        # tangent (-ny, nx): v' = -u n + w t
        return -u * nx - w * ny, -u * ny + w * nx, -u - vn
    kick = wall_kick_speed(kind, scale, rng)
    dvn = -2.0 * vn - kick
    return vx + dvn * nx, vy + dvn * ny, dvn


@nb.njit(cache=True, inline="always")
def wall_hit(i, t, pf, pi, omega, spec, pcount, fpar, ipar, acc, cnt, rng):
    """Execute disk i's wall hit at time t (i already advanced to t).

    A disk found moving inward (round-off at a grazing hit) is left as it is. The box has its
    own executor, :func:`box_wall_hit`, and predictor, :func:`box_wall_time`, which the box's
    event loop calls directly. In a mixture the
    momentum and energy sums are weighted by the disk's mass (the wall rules act on velocities:
    kicks are equal velocity kicks; the thermal wall draws at T_w / m). A rough wall
    (``I_ROUGH_WALL``) then also reverses the tangential slip of the contact point, see
    :func:`rough_wall`.
    """
    x = pf[i, L.PF_X]
    y = pf[i, L.PF_Y]
    inv = 1.0 / math.sqrt(x * x + y * y)
    nx = x * inv
    ny = y * inv
    vx = pf[i, L.PF_VX]
    vy = pf[i, L.PF_VY]
    vn = vx * nx + vy * ny
    if vn > 0.0:
        integrate_energy(acc, t, fpar[L.F_MTOT])
        kind = ipar[L.I_WALL_KICK]
        if ipar[L.I_MIXTURE] == 1 or ipar[L.I_ROUGH_WALL] == 1:
            wall_hit_particle(i, t, pf, pi, omega, spec, pcount, fpar, ipar, acc, cnt, rng)
            return
        nvx, nvy, dvn = wall_rule(vx, vy, nx, ny, vn, kind, fpar[L.F_WALL_KICK], rng)
        de = 0.5 * (nvx * nvx + nvy * nvy - vx * vx - vy * vy)
        acc[L.A_KE] += de
        acc[L.A_INJECTED] += de
        acc[L.A_PX] += nvx - vx
        acc[L.A_PY] += nvy - vy
        acc[L.A_WALL_IMPULSE] -= dvn
        pf[i, L.PF_VX] = nvx
        pf[i, L.PF_VY] = nvy
        pi[i, L.PI_COUNT] += 1
        cnt[L.C_WALL] += 1
        if kind > 0:
            cnt[L.C_KICKS] += 1


@nb.njit(cache=True, inline="always")
def rough_wall(vx, vy, w, nx, ny, r, kappa, beta):
    """Tangential part of a hit on an immobile rough wall of outward normal (nx, ny).

    The contact point of the disk (radius r, I = kappa m r^2) moves along t = (-ny, nx) with
    g_t = v.t + r w; an impulse P_t t (per unit mass) changes g_t by P_t (1 + 1/kappa), so
    g_t' = -beta g_t needs P_t = -(1 + beta) kappa / (1 + kappa) g_t; the spin changes by
    r P_t / (kappa r^2). Returns (vx', vy', w').
    """
    tx = -ny
    ty = nx
    gt = vx * tx + vy * ty + r * w
    pt = -(1.0 + beta) * kappa / (1.0 + kappa) * gt
    return vx + pt * tx, vy + pt * ty, w + pt / (kappa * r)


@nb.njit(cache=True, _nrt=False)
def wall_hit_particle(i, t, pf, pi, omega, spec, pcount, fpar, ipar, acc, cnt, rng):
    """:func:`wall_hit` for a disk with its own mass (mixture) or for a rough wall."""
    x = pf[i, L.PF_X]
    y = pf[i, L.PF_Y]
    inv = 1.0 / math.sqrt(x * x + y * y)
    nx = x * inv
    ny = y * inv
    vx = pf[i, L.PF_VX]
    vy = pf[i, L.PF_VY]
    vn = vx * nx + vy * ny
    s = pi[i, L.PI_SPECIES]
    m = spec[s, L.SP_MASS]
    kind = ipar[L.I_WALL_KICK]
    scale = fpar[L.F_WALL_KICK]
    if kind == 4:
        scale /= math.sqrt(m)  # thermal wall: the velocity drawn at T_w / m
    nvx, nvy, dvn = wall_rule(vx, vy, nx, ny, vn, kind, scale, rng)
    de = 0.5 * m * (nvx * nvx + nvy * nvy - vx * vx - vy * vy)
    acc[L.A_KE] += de
    acc[L.A_INJECTED] += de
    if ipar[L.I_ROUGH_WALL] == 1:
        r = spec[s, L.SP_RADIUS]
        inertia = spec[s, L.SP_INERTIA]
        w = omega[i]
        kappa = inertia / (m * r * r)
        ux, uy, nw = rough_wall(nvx, nvy, w, nx, ny, r, kappa, fpar[L.F_WALL_BETA])
        dtr = 0.5 * m * (ux * ux + uy * uy - nvx * nvx - nvy * nvy)
        drot = 0.5 * inertia * (nw * nw - w * w)
        integrate_rotation(acc, t)
        acc[L.A_KE] += dtr
        acc[L.A_ROT] += drot
        acc[L.A_DISSIPATED] -= dtr + drot
        omega[i] = nw
        nvx = ux
        nvy = uy
    acc[L.A_PX] += m * (nvx - vx)
    acc[L.A_PY] += m * (nvy - vy)
    acc[L.A_WALL_IMPULSE] -= m * dvn
    pf[i, L.PF_VX] = nvx
    pf[i, L.PF_VY] = nvy
    pi[i, L.PI_COUNT] += 1
    cnt[L.C_WALL] += 1
    if kind > 0:
        cnt[L.C_KICKS] += 1
        pcount[s, pcount.shape[0]] += 1  # per-species kicks: the last column
