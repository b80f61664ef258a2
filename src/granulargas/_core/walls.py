"""Locals: the container's wall, its predictor and its executor (DynamO's "locals").

Today's wall: the circle of radius R (disk centres stay within R - r), specular, with an
optional inward kick (``I_WALL_KICK``: 0 elastic, 1 half-normal, 2 fixed, 3 exponential), or a
thermal wall (4) that draws the outgoing velocity afresh at the temperature ``scale**2``. The
event loop calls :func:`wall_predict` in every prediction and :func:`wall_hit` for a wall
event, and knows nothing else about walls. A box whose sides are walls of their own kind
(elastic, inelastic, thermal, kicking, vibrating) fits here: :func:`wall_predict` takes the
earliest side and stores which one it is in a per-disk column; :func:`wall_hit` takes the
side's normal and hands the velocity to that side's rule, of which :func:`wall_rule` is
today's only one.
"""

import math

import numba as nb

from granulargas._core import layout as L
from granulargas._core.collision import INF, wall_contact_time
from granulargas._core.heating import wall_kick_speed
from granulargas._core.state import integrate_energy, integrate_rotation


@nb.njit(cache=True, inline="always")
def wall_predict(t, x, y, vx, vy, r, fpar, ipar):
    """Time of the next wall hit of a disk of radius r at (x, y) with velocity (vx, vy) at time
    t; inf if the geometry has no wall."""
    if ipar[L.I_GEOM] == L.GEOM_CIRCLE:
        rw = fpar[L.F_BOX] - r
        return t + wall_contact_time(x, y, vx, vy, rw * rw)
    return INF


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

    A disk found moving inward (round-off at a grazing hit) is left as it is. In a mixture the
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


@nb.njit(cache=True)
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
