"""Event prediction: pair contacts from the cell neighbourhood, cell crossings, wall hits.

Each disk keeps exactly one pending event, the earliest of three parts kept separately: its best
pair candidate, its next cell crossing and (in the circle) its next wall hit. Keeping the parts
apart is what makes a cell crossing cheap: the trajectory is unchanged, so only the row or column
of cells that has just become adjacent needs scanning, the rest of the old prediction stands.
"""

import numba as nb

from granulargas._core.collision import INF, pair_contact_time, wall_contact_time
from granulargas._core.layout import (
    F_BOX,
    F_CELL_W,
    F_ORIGIN,
    F_RADIUS,
    GEOM_CIRCLE,
    GEOM_PERIODIC,
    I_GEOM,
    I_M,
    PF_CAND_T,
    PF_CROSS_T,
    PF_TLOC,
    PF_WALL_T,
    PI_CAND_C,
    PI_CAND_P,
    PI_CELL,
    PI_COUNT,
    PI_CROSS,
    PI_NEXT,
)


@nb.njit(cache=True, inline="always")
def neighbour_cell(cx, cy, dx, dy, m, periodic, box):
    """Index of cell (cx+dx, cy+dy) and the image shift of its disks; -1 if off the grid."""
    nx = cx + dx
    ny = cy + dy
    shx = 0.0
    shy = 0.0
    if periodic:
        if nx < 0:
            nx += m
            shx = -box
        elif nx >= m:
            nx -= m
            shx = box
        if ny < 0:
            ny += m
            shy = -box
        elif ny >= m:
            ny -= m
            shy = box
    elif nx < 0 or nx >= m or ny < 0 or ny >= m:
        return -1, 0.0, 0.0
    return nx + m * ny, shx, shy


@nb.njit(cache=True, inline="always")
def scan_cell(i, c, shx, shy, t, xi, yi, vxi, vyi, pos, vel, pf, pi, head, diam2, best_t, best_p):
    """Earliest contact of disk i (at time t) with the disks of cell c, seen through a shift."""
    k = head[c]
    while k >= 0:
        if k != i:
            dtk = t - pf[k, PF_TLOC]
            vxk = vel[k, 0]
            vyk = vel[k, 1]
            dx = xi - (pos[k, 0] + vxk * dtk + shx)
            dy = yi - (pos[k, 1] + vyk * dtk + shy)
            tc = t + pair_contact_time(dx, dy, vxi - vxk, vyi - vyk, diam2)
            if tc < best_t:
                best_t = tc
                best_p = k
        k = pi[k, PI_NEXT]
    return best_t, best_p


@nb.njit(cache=True, inline="always")
def _store_candidate(i, best_t, best_p, pf, pi):
    pf[i, PF_CAND_T] = best_t
    pi[i, PI_CAND_P] = best_p
    pi[i, PI_CAND_C] = pi[best_p, PI_COUNT] if best_p >= 0 else 0


@nb.njit(cache=True, inline="always")
def predict_crossing(i, t, pos, vel, pf, pi, fpar, ipar):
    """Next time disk i (at its local time t) leaves its cell, and through which face."""
    m = ipar[I_M]
    periodic = ipar[I_GEOM] == GEOM_PERIODIC
    w = fpar[F_CELL_W]
    o = fpar[F_ORIGIN]
    c = pi[i, PI_CELL]
    cx = c % m
    cy = c // m
    vx = vel[i, 0]
    vy = vel[i, 1]
    tx = INF
    cdx = -1
    if vx > 0.0:
        if periodic or cx + 1 < m:
            tx = (o + (cx + 1) * w - pos[i, 0]) / vx
            cdx = 0
    elif vx < 0.0:
        if periodic or cx > 0:
            tx = (o + cx * w - pos[i, 0]) / vx
            cdx = 1
    ty = INF
    cdy = -1
    if vy > 0.0:
        if periodic or cy + 1 < m:
            ty = (o + (cy + 1) * w - pos[i, 1]) / vy
            cdy = 2
    elif vy < 0.0:
        if periodic or cy > 0:
            ty = (o + cy * w - pos[i, 1]) / vy
            cdy = 3
    if ty < tx:
        tx = ty
        cdx = cdy
    if tx < 0.0:
        tx = 0.0  # round-off put the centre a hair past the face: cross now
    pf[i, PF_CROSS_T] = t + tx
    pi[i, PI_CROSS] = cdx


@nb.njit(cache=True, inline="always")
def event_time(i, pf):
    t = pf[i, PF_CAND_T]
    if pf[i, PF_CROSS_T] < t:
        t = pf[i, PF_CROSS_T]
    if pf[i, PF_WALL_T] < t:
        t = pf[i, PF_WALL_T]
    return t


@nb.njit(cache=True)
def predict(i, pos, vel, pf, pi, head, ev_t, fpar, ipar):
    """Recompute every part of disk i's next event from scratch (i must be at its local time)."""
    t = pf[i, PF_TLOC]
    m = ipar[I_M]
    periodic = ipar[I_GEOM] == GEOM_PERIODIC
    box = fpar[F_BOX]
    r = fpar[F_RADIUS]
    diam2 = 4.0 * r * r
    xi = pos[i, 0]
    yi = pos[i, 1]
    vxi = vel[i, 0]
    vyi = vel[i, 1]
    c = pi[i, PI_CELL]
    cx = c % m
    cy = c // m
    best_t = INF
    best_p = -1
    for dy in range(-1, 2):
        for dx in range(-1, 2):
            nc, shx, shy = neighbour_cell(cx, cy, dx, dy, m, periodic, box)
            if nc >= 0:
                best_t, best_p = scan_cell(
                    i, nc, shx, shy, t, xi, yi, vxi, vyi, pos, vel, pf, pi, head, diam2,
                    best_t, best_p,
                )
    _store_candidate(i, best_t, best_p, pf, pi)
    predict_crossing(i, t, pos, vel, pf, pi, fpar, ipar)
    if ipar[I_GEOM] == GEOM_CIRCLE:
        rw = box - r
        pf[i, PF_WALL_T] = t + wall_contact_time(xi, yi, vxi, vyi, rw * rw)
    else:
        pf[i, PF_WALL_T] = INF
    ev_t[i] = event_time(i, pf)


@nb.njit(cache=True)
def rescan_after_crossing(i, code, pos, vel, pf, pi, head, ev_t, fpar, ipar):
    """Update disk i's prediction after it entered a new cell through face ``code``.

    Only the three cells that have just become adjacent are scanned, unless the stored pair
    candidate went stale (its partner changed velocity), in which case the full prediction is
    redone: the stale candidate may have hidden the true next contact among the old cells.
    """
    p = pi[i, PI_CAND_P]
    if p >= 0 and pi[p, PI_COUNT] != pi[i, PI_CAND_C]:
        predict(i, pos, vel, pf, pi, head, ev_t, fpar, ipar)
        return
    t = pf[i, PF_TLOC]
    m = ipar[I_M]
    periodic = ipar[I_GEOM] == GEOM_PERIODIC
    box = fpar[F_BOX]
    r = fpar[F_RADIUS]
    diam2 = 4.0 * r * r
    xi = pos[i, 0]
    yi = pos[i, 1]
    vxi = vel[i, 0]
    vyi = vel[i, 1]
    c = pi[i, PI_CELL]
    cx = c % m
    cy = c // m
    best_t = pf[i, PF_CAND_T]
    best_p = p
    for s in range(-1, 2):
        if code == 0:
            dx, dy = 1, s
        elif code == 1:
            dx, dy = -1, s
        elif code == 2:
            dx, dy = s, 1
        else:
            dx, dy = s, -1
        nc, shx, shy = neighbour_cell(cx, cy, dx, dy, m, periodic, box)
        if nc >= 0:
            best_t, best_p = scan_cell(
                i, nc, shx, shy, t, xi, yi, vxi, vyi, pos, vel, pf, pi, head, diam2,
                best_t, best_p,
            )
    _store_candidate(i, best_t, best_p, pf, pi)
    predict_crossing(i, t, pos, vel, pf, pi, fpar, ipar)
    ev_t[i] = event_time(i, pf)
