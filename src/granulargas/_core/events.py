"""Event prediction: pair contacts from the cell neighbourhood, cell crossings, wall hits.

The box (``GEOM_BOX``: an ``mx x my`` grid, each axis periodic or walled, gravity) has its own
compiled variants of the predictors (:func:`predict_box`, :func:`rescan_after_crossing_box`,
:func:`predict_crossing_box`), called by the box's own event loop
(:func:`granulargas._core.engine.run_events_box`), so that the periodic box and the circle run
exactly the code they ran before (same instructions, same results bit for bit).
In a mixture (``ipar[I_MIXTURE]``) the contact distance of a pair is r_i + r_k, the radius of
species s being ``fpar[F_SPECIES_R + s]`` (s = ``PI_SPECIES``); the cells are then at least
one largest diameter wide (see :func:`granulargas.api.engine._grid`). Every prediction has a
one-species and a mixture copy, chosen once per call, so that the one-species scans are the
code they were before mixtures existed (measured: the smooth case's instructions per event
change by less than 1 %, see ``benchmarks/count_instructions.py``).

Each disk keeps exactly one pending event, the earliest of three parts kept separately: its best
pair candidate, its next cell crossing and (in the circle) its next wall hit. Keeping the parts
apart is what makes a cell crossing cheap: the trajectory is unchanged, so only the row or column
of cells that has just become adjacent needs scanning, the rest of the old prediction stands.
"""

import numba as nb
import numpy as np

from granulargas._core import layout as L
from granulargas._core.cells import cell_xy, rebin_one
from granulargas._core.collision import INF, reach_time, search_limit
from granulargas._core.interactions import pair_may_touch_within, pair_predict, pair_predict_within
from granulargas._core.walls import box_wall_time, wall_predict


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
def _face_offsets(code):
    """The cells that became adjacent through face ``code`` (0 = +x, 1 = -x, 2 = +y, 3 = -y)
    are at offsets (fx + s gx, fy + s gy), s = -1, 0, 1: returns (fx, fy, gx, gy).

    Integer arithmetic, no branch: the compiler dispatched on the code with up to three tests
    per crossing (the code is random, so they were mispredicted about once per crossing), and
    in a larger loop body it repeats them in each of the three cells.
    """
    xf = 1 - (code >> 1)  # 1 for an x face, 0 for a y face
    sign = 1 - 2 * (code & 1)
    return xf * sign, (1 - xf) * sign, 1 - xf, xf


@nb.njit(cache=True, inline="always")
def interior(cx, cy, mx, my):
    """True for a cell whose eight neighbours are all on the grid without wrapping: its scan
    needs no periodic image and no bounds test (all but a thin rim of cells)."""
    return cx >= 1 and cx < mx - 1 and cy >= 1 and cy < my - 1


@nb.njit(cache=True, inline="always")
def scan_cell(i, c, shx, shy, t, xi, yi, vxi, vyi, pf, pi, head, diam2, best_t, best_p):
    """Earliest contact of disk i (at time t) with the disks of cell c, seen through a shift."""
    k = head[c]
    while k >= 0:
        if k != i:
            dtk = t - pf[k, L.PF_TLOC]
            vxk = pf[k, L.PF_VX]
            vyk = pf[k, L.PF_VY]
            dx = xi - (pf[k, L.PF_X] + vxk * dtk + shx)
            dy = yi - (pf[k, L.PF_Y] + vyk * dtk + shy)
            tc = t + pair_predict(dx, dy, vxi - vxk, vyi - vyk, diam2)
            if tc < best_t:
                best_t = tc
                best_p = k
        k = pi[k, L.PI_NEXT]
    return best_t, best_p


@nb.njit(cache=True, inline="always")
def scan_cell_mix(i, c, shx, shy, t, xi, yi, vxi, vyi, ri, pf, pi, head, fpar, best_t, best_p):
    """:func:`scan_cell` for a mixture: the contact distance r_i + r_k from the species table.

    A separate copy, not a branch inside :func:`scan_cell`, so that the one-species scan (the
    hot loop of every run) keeps its constant contact distance.
    """
    k = head[c]
    while k >= 0:
        if k != i:
            dtk = t - pf[k, L.PF_TLOC]
            vxk = pf[k, L.PF_VX]
            vyk = pf[k, L.PF_VY]
            dx = xi - (pf[k, L.PF_X] + vxk * dtk + shx)
            dy = yi - (pf[k, L.PF_Y] + vyk * dtk + shy)
            sig = ri + fpar[L.F_SPECIES_R + pi[k, L.PI_SPECIES]]
            tc = t + pair_predict(dx, dy, vxi - vxk, vyi - vyk, sig * sig)
            if tc < best_t:
                best_t = tc
                best_p = k
        k = pi[k, L.PI_NEXT]
    return best_t, best_p


@nb.njit(cache=True, inline="always")
def _store_candidate(i, best_t, best_p, pf, pi):
    pf[i, L.PF_CAND_T] = best_t
    pi[i, L.PI_CAND_P] = best_p
    pi[i, L.PI_CAND_C] = pi[best_p, L.PI_COUNT] if best_p >= 0 else 0


@nb.njit(cache=True, inline="always")
def predict_crossing(i, t, cx, cy, x, y, vx, vy, pf, pi, fpar, ipar):
    """Next time disk i (at its local time t, in cell (cx, cy), at (x, y) with velocity
    (vx, vy)) leaves its cell, and through which face. The caller has all of these at hand;
    reloading them after its stores to ``pf`` and ``pi`` would cost instructions."""
    m = ipar[L.I_M]
    periodic = ipar[L.I_GEOM] == L.GEOM_PERIODIC
    w = fpar[L.F_CELL_W]
    o = fpar[L.F_ORIGIN]
    skin = fpar[L.F_SKIN]  # 0 outside the periodic box (see cells): adding 0.0 changes no bit
    tx, ty, code = _crossing_faces(cx, cy, x, y, vx, vy, m, m, periodic, periodic, w, w, o, o, skin)
    tx = ty if ty < tx else tx
    pf[i, L.PF_CROSS_T] = t + max(tx, 0.0)  # round-off put the centre a hair past: cross now
    pi[i, L.PI_CROSS] = code


@nb.njit(cache=True, inline="always")
def _crossing_faces(cx, cy, x, y, vx, vy, mx, my, perx, pery, w, wy, o, oy, skin):
    """Times to the face ahead on each axis (inf where there is none: a velocity of zero, or
    the grid's edge on an axis that is not periodic) and the code of the earlier face (-1:
    none), on an ``mx x my`` grid of cells ``w x wy`` from (``o``, ``oy``).

    Chosen with selects, not branches: after a collision or a kick the signs of the velocity
    are a coin toss for the branch predictor, and a mispredicted branch costs more than the
    divisions it would save. The face is o + k w +- skin, added in that order, and the time
    (face - x) / v, as a branch for each sign computed them, so the same bits.
    """
    kx = cx + 1 if vx > 0.0 else cx
    ky = cy + 1 if vy > 0.0 else cy
    okx = (vx != 0.0) & (perx | ((kx > 0) & (kx < mx)))
    oky = (vy != 0.0) & (pery | ((ky > 0) & (ky < my)))
    # a velocity of zero divides by 1 instead (the time is not used): no division by zero
    tx = (o + kx * w + (skin if vx > 0.0 else -skin) - x) / (vx if vx != 0.0 else 1.0)
    ty = (oy + ky * wy + (skin if vy > 0.0 else -skin) - y) / (vy if vy != 0.0 else 1.0)
    tx = tx if okx else INF
    ty = ty if oky else INF
    code = (0 if vx > 0.0 else 1) if okx else -1
    code = (2 if vy > 0.0 else 3) if ty < tx else code
    return tx, ty, code


@nb.njit(cache=True, inline="always")
def event_time(i, pf):
    t = pf[i, L.PF_CAND_T]
    if pf[i, L.PF_CROSS_T] < t:
        t = pf[i, L.PF_CROSS_T]
    if pf[i, L.PF_WALL_T] < t:
        t = pf[i, L.PF_WALL_T]
    return t


@nb.njit(cache=True, inline="always")
def predict(i, pf, pi, head, ev_t, fpar, ipar):
    """Recompute every part of disk i's next event from scratch (i must be at its local time).

    One species and mixtures have their own compiled copy (:func:`predict_one`,
    :func:`predict_mix`), chosen here, so that the one-species prediction is the same code as
    before mixtures existed.
    """
    if ipar[L.I_MIXTURE] == 1:
        predict_mix(i, pf, pi, head, ev_t, fpar, ipar)
    else:
        predict_one(i, pf, pi, head, ev_t, fpar, ipar)


@nb.njit(cache=True, _nrt=False)
def predict_one(i, pf, pi, head, ev_t, fpar, ipar):
    """:func:`predict` for one species."""
    t = pf[i, L.PF_TLOC]
    m = ipar[L.I_M]
    periodic = ipar[L.I_GEOM] == L.GEOM_PERIODIC
    box = fpar[L.F_BOX]
    r = fpar[L.F_RADIUS]
    diam2 = 4.0 * r * r
    xi = pf[i, L.PF_X]
    yi = pf[i, L.PF_Y]
    vxi = pf[i, L.PF_VX]
    vyi = pf[i, L.PF_VY]
    c = pi[i, L.PI_CELL]
    cx, cy = cell_xy(c, m, fpar)
    best_t = INF
    best_p = -1
    if interior(cx, cy, m, m):
        for dy in range(-1, 2):
            for dx in range(-1, 2):
                best_t, best_p = scan_cell(
                    i, c + dx + m * dy, 0.0, 0.0, t, xi, yi, vxi, vyi, pf, pi, head, diam2, best_t,
                    best_p,
                )  # fmt: skip
    else:
        for dy in range(-1, 2):
            for dx in range(-1, 2):
                nc, shx, shy = neighbour_cell(cx, cy, dx, dy, m, periodic, box)
                if nc >= 0:
                    best_t, best_p = scan_cell(
                        i, nc, shx, shy, t, xi, yi, vxi, vyi, pf, pi, head, diam2, best_t, best_p
                    )
    _store_candidate(i, best_t, best_p, pf, pi)
    predict_crossing(i, t, cx, cy, xi, yi, vxi, vyi, pf, pi, fpar, ipar)
    pf[i, L.PF_WALL_T] = wall_predict(t, xi, yi, vxi, vyi, r, fpar, ipar)
    ev_t[i] = event_time(i, pf)


@nb.njit(cache=True, _nrt=False)
def predict_mix(i, pf, pi, head, ev_t, fpar, ipar):
    """:func:`predict` for a mixture: contact distances r_i + r_k."""
    t = pf[i, L.PF_TLOC]
    m = ipar[L.I_M]
    periodic = ipar[L.I_GEOM] == L.GEOM_PERIODIC
    box = fpar[L.F_BOX]
    xi = pf[i, L.PF_X]
    yi = pf[i, L.PF_Y]
    vxi = pf[i, L.PF_VX]
    vyi = pf[i, L.PF_VY]
    c = pi[i, L.PI_CELL]
    cx, cy = cell_xy(c, m, fpar)
    best_t = INF
    best_p = -1
    ri = fpar[L.F_SPECIES_R + pi[i, L.PI_SPECIES]]
    inner = interior(cx, cy, m, m)
    if inner:
        for dy in range(-1, 2):
            for dx in range(-1, 2):
                best_t, best_p = scan_cell_mix(
                    i, c + dx + m * dy, 0.0, 0.0, t, xi, yi, vxi, vyi, ri, pf, pi, head, fpar,
                    best_t, best_p,
                )  # fmt: skip
    else:
        for dy in range(-1, 2):
            for dx in range(-1, 2):
                nc, shx, shy = neighbour_cell(cx, cy, dx, dy, m, periodic, box)
                if nc >= 0:
                    best_t, best_p = scan_cell_mix(
                        i, nc, shx, shy, t, xi, yi, vxi, vyi, ri, pf, pi, head, fpar, best_t, best_p
                    )
    _store_candidate(i, best_t, best_p, pf, pi)
    predict_crossing(i, t, cx, cy, xi, yi, vxi, vyi, pf, pi, fpar, ipar)
    pf[i, L.PF_WALL_T] = wall_predict(t, xi, yi, vxi, vyi, ri, fpar, ipar)
    ev_t[i] = event_time(i, pf)


# Inlined into the event loop (issue 12, ninth pass): as a call it took its eight arguments
# as 55 words pushed on the stack (Numba passes an array as its data pointer, shape, strides
# and bookkeeping), once per crossing, the most frequent event. Inlined, the loop's instructions
# per collision fell by 7 % (N = 10^4, phi = 0.1) and its compile time did not grow; inlining
# predict_one as well saved 4 % more but doubled the compile time (it has six call sites).
@nb.njit(cache=True, inline="always")
def rescan_after_crossing(i, code, pf, pi, head, ev_t, fpar, ipar):
    """Update disk i's prediction after it entered a new cell through face ``code``.

    Only the three cells that have just become adjacent are scanned, unless the stored pair
    candidate went stale (its partner changed velocity), in which case the full prediction is
    redone: the stale candidate may have hidden the true next contact among the old cells.
    Mixtures have their own copy, :func:`rescan_mix`.
    """
    if ipar[L.I_MIXTURE] == 1:
        rescan_mix(i, code, pf, pi, head, ev_t, fpar, ipar)
        return
    p = pi[i, L.PI_CAND_P]
    if p >= 0 and pi[p, L.PI_COUNT] != pi[i, L.PI_CAND_C]:
        predict_one(i, pf, pi, head, ev_t, fpar, ipar)
        return
    t = pf[i, L.PF_TLOC]
    m = ipar[L.I_M]
    periodic = ipar[L.I_GEOM] == L.GEOM_PERIODIC
    box = fpar[L.F_BOX]
    r = fpar[L.F_RADIUS]
    diam2 = 4.0 * r * r
    xi = pf[i, L.PF_X]
    yi = pf[i, L.PF_Y]
    vxi = pf[i, L.PF_VX]
    vyi = pf[i, L.PF_VY]
    c = pi[i, L.PI_CELL]
    cx, cy = cell_xy(c, m, fpar)
    best_t = pf[i, L.PF_CAND_T]
    best_p = p
    inner = interior(cx, cy, m, m)
    fx, fy, gx, gy = _face_offsets(code)
    if inner:
        for s in range(-1, 2):
            dx = fx + s * gx
            dy = fy + s * gy
            best_t, best_p = scan_cell(
                i, c + dx + m * dy, 0.0, 0.0, t, xi, yi, vxi, vyi, pf, pi, head, diam2, best_t,
                best_p,
            )  # fmt: skip
    else:
        for s in range(-1, 2):
            dx = fx + s * gx
            dy = fy + s * gy
            nc, shx, shy = neighbour_cell(cx, cy, dx, dy, m, periodic, box)
            if nc >= 0:
                best_t, best_p = scan_cell(
                    i, nc, shx, shy, t, xi, yi, vxi, vyi, pf, pi, head, diam2, best_t, best_p
                )
    _store_candidate(i, best_t, best_p, pf, pi)
    predict_crossing(i, t, cx, cy, xi, yi, vxi, vyi, pf, pi, fpar, ipar)
    ev_t[i] = event_time(i, pf)


@nb.njit(cache=True, inline="always")  # inlined as rescan_after_crossing is
def rescan_mix(i, code, pf, pi, head, ev_t, fpar, ipar):
    """:func:`rescan_after_crossing` for a mixture."""
    p = pi[i, L.PI_CAND_P]
    if p >= 0 and pi[p, L.PI_COUNT] != pi[i, L.PI_CAND_C]:
        predict_mix(i, pf, pi, head, ev_t, fpar, ipar)
        return
    t = pf[i, L.PF_TLOC]
    m = ipar[L.I_M]
    periodic = ipar[L.I_GEOM] == L.GEOM_PERIODIC
    box = fpar[L.F_BOX]
    xi = pf[i, L.PF_X]
    yi = pf[i, L.PF_Y]
    vxi = pf[i, L.PF_VX]
    vyi = pf[i, L.PF_VY]
    c = pi[i, L.PI_CELL]
    cx, cy = cell_xy(c, m, fpar)
    best_t = pf[i, L.PF_CAND_T]
    best_p = p
    ri = fpar[L.F_SPECIES_R + pi[i, L.PI_SPECIES]]
    inner = interior(cx, cy, m, m)
    fx, fy, gx, gy = _face_offsets(code)
    if inner:
        for s in range(-1, 2):
            dx = fx + s * gx
            dy = fy + s * gy
            best_t, best_p = scan_cell_mix(
                i, c + dx + m * dy, 0.0, 0.0, t, xi, yi, vxi, vyi, ri, pf, pi, head, fpar, best_t,
                best_p,
            )  # fmt: skip
    else:
        for s in range(-1, 2):
            dx = fx + s * gx
            dy = fy + s * gy
            nc, shx, shy = neighbour_cell(cx, cy, dx, dy, m, periodic, box)
            if nc >= 0:
                best_t, best_p = scan_cell_mix(
                    i, nc, shx, shy, t, xi, yi, vxi, vyi, ri, pf, pi, head, fpar, best_t, best_p
                )
    _store_candidate(i, best_t, best_p, pf, pi)
    predict_crossing(i, t, cx, cy, xi, yi, vxi, vyi, pf, pi, fpar, ipar)
    ev_t[i] = event_time(i, pf)


def new_sort_buffers(n, ncells):
    """Scratch space of :func:`predict_all_before` for n disks on ``ncells`` cells:
    ``sort_f`` (n, SF_COLS) float64 and ``sort_i`` (2 (ncells + 1) + 3 n,) int64."""
    return np.zeros((n, L.SF_COLS)), np.zeros(2 * (ncells + 1) + 3 * n, dtype=np.int64)


@nb.njit(cache=True, _nrt=False)
def predict_all_before(horizon, pf, pi, head, ev_t, fpar, ipar, sort_f, sort_i):
    """Predict every disk's events afresh, ignoring anything later than ``horizon``.

    Used right after a heating step that kicked every disk: all old predictions are stale, and
    the next heating step (at ``horizon``) will make these stale too, so only events before it
    matter. That allows two savings over calling :func:`predict` N times: each pair is tested
    once (a half shell of neighbour cells), and cell crossings after the horizon are not
    scheduled at all. Every disk must be at the current local time.

    The scan reads a copy of the disks sorted by cell (``sort_f``, ``sort_i`` from
    :func:`new_sort_buffers`), not the cell lists: the sort's loads are independent of one
    another, where walking a linked list waits for each load before the next, and in the
    sorted copy a cell's half shell is two runs of consecutive slots. In the periodic box the
    sort first puts every disk into the cell its position lies in
    (:func:`granulargas._core.cells.rebin`, see the skin there); the pairs tested and their
    times are then those of the cell lists. Each pass over the disks does all it can with the
    disk at hand (rebin and count; copy and predict the crossing; store the candidate and the
    event), since at large N every pass streams the tables from memory.
    """
    if ipar[L.I_MIXTURE] == 1:
        predict_all_before_mix(horizon, pf, pi, head, ev_t, fpar, ipar, sort_f, sort_i)
    else:
        _all_before(horizon, pf, pi, head, ev_t, fpar, ipar, sort_f, sort_i, False)


@nb.njit(cache=True, _nrt=False)
def predict_all_before_mix(horizon, pf, pi, head, ev_t, fpar, ipar, sort_f, sort_i):
    """:func:`predict_all_before` for a mixture."""
    _all_before(horizon, pf, pi, head, ev_t, fpar, ipar, sort_f, sort_i, True)


@nb.njit(cache=True, inline="always")
def _half_shell_cell(s, cx, cy, m, periodic, box):
    """The s-th cell (1..4: E, NE, N, NW) of cell (cx, cy)'s half shell and its image shift."""
    dx = 1 if s <= 2 else (0 if s == 3 else -1)
    dy = 0 if s == 1 else 1
    return neighbour_cell(cx, cy, dx, dy, m, periodic, box)


@nb.njit(cache=True, inline="always")
def _crossing_before(i, t, horizon, pf, pi, fpar, ipar):
    """:func:`predict_crossing` of disk i (at time t) if it leaves its cell before
    ``horizon``, else none (inf, code -1).

    The same faces, divisions and comparisons as :func:`predict_crossing`, so the same
    result bit for bit, but chosen with selects instead of branches: after a kick the signs of
    the velocity are a coin toss for the branch predictor, and a mispredicted branch costs
    more than the division it would save. Not :func:`_crossing_faces`, whose guard against a
    velocity of zero (a disk at rest in the event loop) made this pass over every disk 5-7 %
    slower under uniform heating (issue 12, measured); here every disk has just been kicked.
    """
    m = ipar[L.I_M]
    periodic = ipar[L.I_GEOM] == L.GEOM_PERIODIC
    w = fpar[L.F_CELL_W]
    o = fpar[L.F_ORIGIN]
    cx, cy = cell_xy(pi[i, L.PI_CELL], m, fpar)
    x = pf[i, L.PF_X]
    y = pf[i, L.PF_Y]
    vx = pf[i, L.PF_VX]
    vy = pf[i, L.PF_VY]
    # the face ahead on each axis; one the grid's edge has no cell beyond (the circle's
    # bounding square) or a velocity of zero leaves that axis out
    kx = cx + 1 if vx > 0.0 else cx
    ky = cy + 1 if vy > 0.0 else cy
    okx = (vx != 0.0) & (periodic | ((kx > 0) & (kx < m)))
    oky = (vy != 0.0) & (periodic | ((ky > 0) & (ky < m)))
    skin = fpar[L.F_SKIN]
    tx = (o + kx * w + (skin if vx > 0.0 else -skin) - x) / vx
    ty = (o + ky * w + (skin if vy > 0.0 else -skin) - y) / vy
    tx = tx if okx else INF
    ty = ty if oky else INF
    code = (0 if vx > 0.0 else 1) if okx else -1
    code = (2 if vy > 0.0 else 3) if ty < tx else code
    tx = ty if ty < tx else tx
    tc = t + max(tx, 0.0)  # round-off put the centre a hair past the face: cross now
    due = tc < horizon
    pf[i, L.PF_CROSS_T] = tc if due else INF
    pi[i, L.PI_CROSS] = code if due else -1


@nb.njit(cache=True, inline="always")
def _sort_by_cell(horizon, pf, pi, head, fpar, ipar, ncells, sort_f, sort_i, mix):
    """Counting sort of the disks by cell into ``sort_f``/``sort_i`` (layout: SF_*); within a
    cell the disks keep their index order. Every slot's candidate starts empty. In the periodic
    box with a skin every disk is first rebinned; each disk's crossing (before ``horizon``)
    and wall hit are predicted on the way."""
    n = pf.shape[0]
    cur = ncells + 1
    order = 2 * (ncells + 1)
    cand = order + n
    m = ipar[L.I_M]
    rebinned = ipar[L.I_GEOM] == L.GEOM_PERIODIC and fpar[L.F_SKIN] > 0.0
    box = fpar[L.F_BOX]
    o = fpar[L.F_ORIGIN]
    inv_w = 1.0 / fpar[L.F_CELL_W]
    r = fpar[L.F_RADIUS]
    for c in range(ncells + 1):
        sort_i[c] = 0
    for i in range(n):
        c = rebin_one(i, pf, pi, head, box, o, inv_w, m) if rebinned else pi[i, L.PI_CELL]
        sort_i[c + 1] += 1
    for c in range(ncells):
        sort_i[c + 1] += sort_i[c]
    for c in range(ncells):
        sort_i[cur + c] = sort_i[c]
    for i in range(n):
        c = pi[i, L.PI_CELL]
        a = sort_i[cur + c]
        sort_i[cur + c] = a + 1
        sort_i[order + a] = i
        sort_i[cand + a] = -1
        sort_i[cand + n + a] = c
        sort_f[a, L.SF_X] = pf[i, L.PF_X]
        sort_f[a, L.SF_Y] = pf[i, L.PF_Y]
        sort_f[a, L.SF_VX] = pf[i, L.PF_VX]
        sort_f[a, L.SF_VY] = pf[i, L.PF_VY]
        sort_f[a, L.SF_CAND_T] = INF
        if mix:
            sort_f[a, L.SF_R] = fpar[L.F_SPECIES_R + pi[i, L.PI_SPECIES]]
        t = pf[i, L.PF_TLOC]
        _crossing_before(i, t, horizon, pf, pi, fpar, ipar)
        pf[i, L.PF_WALL_T] = wall_predict(
            t,
            pf[i, L.PF_X],
            pf[i, L.PF_Y],
            pf[i, L.PF_VX],
            pf[i, L.PF_VY],
            fpar[L.F_SPECIES_R + pi[i, L.PI_SPECIES]] if mix else r,
            fpar,
            ipar,
        )


@nb.njit(cache=True, inline="always")
def _scan_slots(
    a, j0, j1, b0, n0, b1, shx, shy, t, lim, horizon, diam2, sort_f, sort_i, cand, mix, best, bp
):
    """Contacts before ``horizon`` of slot a with the slots j + b0 (j < n0) and j + b1
    (j >= n0) for j in j0..j1-1, seen through a shift: two runs of slots in one loop. a's best
    so far is (best, bp), returned updated; each partner's own best is updated in place."""
    xa = sort_f[a, L.SF_X]
    ya = sort_f[a, L.SF_Y]
    vxa = sort_f[a, L.SF_VX]
    vya = sort_f[a, L.SF_VY]
    for j in range(j0, j1):
        b = j + (b0 if j < n0 else b1)
        ddx = xa - (sort_f[b, L.SF_X] + shx)
        ddy = ya - (sort_f[b, L.SF_Y] + shy)
        d2 = diam2
        if mix:
            sig = sort_f[a, L.SF_R] + sort_f[b, L.SF_R]
            d2 = sig * sig
        dvx = vxa - sort_f[b, L.SF_VX]
        dvy = vya - sort_f[b, L.SF_VY]
        # most pairs fail the filter: one rarely taken branch, not the predictor's two
        if not pair_may_touch_within(ddx, ddy, dvx, dvy, d2, lim):
            continue
        tc = t + pair_predict_within(ddx, ddy, dvx, dvy, d2, lim)
        if tc < horizon:
            if tc < best:
                best = tc
                bp = b
            if tc < sort_f[b, L.SF_CAND_T]:
                sort_f[b, L.SF_CAND_T] = tc
                sort_i[cand + b] = a
    return best, bp


@nb.njit(cache=True, inline="always")
def _all_before(horizon, pf, pi, head, ev_t, fpar, ipar, sort_f, sort_i, mix):
    """The body of :func:`predict_all_before`; ``mix`` is a constant in each caller, so the
    compiled one-species copy has no trace of the mixture branch.

    Every disk is at the same local time t (the heating step has just brought it there), so
    a partner's position is its stored one, not advanced by (t - t_k) v_k.
    """
    n = pf.shape[0]
    m = ipar[L.I_M]
    ncells = m * m
    periodic = ipar[L.I_GEOM] == L.GEOM_PERIODIC
    box = fpar[L.F_BOX]
    r = fpar[L.F_RADIUS]
    diam2 = 4.0 * r * r
    order = 2 * (ncells + 1)
    cand = order + n
    cell = cand + n
    _sort_by_cell(horizon, pf, pi, head, fpar, ipar, ncells, sort_f, sort_i, mix)
    t = pf[0, L.PF_TLOC]
    # only contacts before the horizon are kept (see pair_contact_time_within)
    lim = search_limit(horizon, t)
    # slot by slot, not cell by cell: a loop over cells would end at an unpredictable count
    # (0, 1, 2, ... disks) twice per disk
    for a in range(n):
        c = sort_i[cell + a]
        cx, cy = cell_xy(c, m, fpar)
        best = sort_f[a, L.SF_CAND_T]
        bp = sort_i[cand + a]
        if 0 < cx < m - 1 and cy < m - 1:
            # off the grid's last row and first and last columns: the rest of the own cell
            # and the cell E are one run of slots, the cells NW, N, NE another; one loop
            # over both ends once per disk
            b0 = a + 1
            n0 = sort_i[c + 2] - b0
            b1 = sort_i[c + m - 1] - n0
            best, bp = _scan_slots(
                a, 0, n0 + sort_i[c + m + 2] - sort_i[c + m - 1], b0, n0, b1, 0.0, 0.0, t, lim,
                horizon, diam2, sort_f, sort_i, cand, mix, best, bp,
            )  # fmt: skip
        else:
            a1 = sort_i[c + 1]
            best, bp = _scan_slots(
                a, 0, a1 - a - 1, a + 1, a1, 0, 0.0, 0.0, t, lim, horizon, diam2, sort_f,
                sort_i, cand, mix, best, bp,
            )  # fmt: skip
            for s in range(1, 5):
                nc, shx, shy = _half_shell_cell(s, cx, cy, m, periodic, box)
                if nc >= 0:
                    b0 = sort_i[nc]
                    best, bp = _scan_slots(
                        a, 0, sort_i[nc + 1] - b0, b0, n, 0, shx, shy, t, lim, horizon,
                        diam2, sort_f, sort_i, cand, mix, best, bp,
                    )  # fmt: skip
        sort_f[a, L.SF_CAND_T] = best
        sort_i[cand + a] = bp
    for a in range(n):
        i = sort_i[order + a]
        b = sort_i[cand + a]
        pf[i, L.PF_CAND_T] = sort_f[a, L.SF_CAND_T]
        # without a branch on b: slot 0 stands in for no partner, its disk then dropped
        p = sort_i[order + max(b, 0)]
        pi[i, L.PI_CAND_P] = p if b >= 0 else -1
        count = pi[p, L.PI_COUNT]
        pi[i, L.PI_CAND_C] = count if b >= 0 else 0
        ev_t[i] = event_time(i, pf)


# -- the box ---------------------------------------------------------------------------------
@nb.njit(cache=True, inline="always")
def neighbour_cell_box(cx, cy, dx, dy, mx, my, perx, pery, boxx, boxy):
    """Box: index of cell (cx+dx, cy+dy) and the image shift of its disks; -1 if off the grid.

    ``perx``/``pery``: whether each axis is periodic (extents ``boxx``/``boxy``).
    """
    nx = cx + dx
    ny = cy + dy
    shx = 0.0
    shy = 0.0
    if perx:
        if nx < 0:
            nx += mx
            shx = -boxx
        elif nx >= mx:
            nx -= mx
            shx = boxx
    elif nx < 0 or nx >= mx:
        return -1, 0.0, 0.0
    if pery:
        if ny < 0:
            ny += my
            shy = -boxy
        elif ny >= my:
            ny -= my
            shy = boxy
    elif ny < 0 or ny >= my:
        return -1, 0.0, 0.0
    return nx + mx * ny, shx, shy


@nb.njit(cache=True, inline="always")
def scan_cell_field(
    i, c, shx, shy, t, xi, yi, vxi, vyi, pf, pi, head, diam2, best_t, best_p, gx, gy
):
    """:func:`scan_cell` under gravity (gx, gy): each partner is brought to time t on its
    parabola, its velocity too; the relative motion is then straight, so the contact time
    is that of :func:`scan_cell`."""
    k = head[c]
    while k >= 0:
        if k != i:
            dtk = t - pf[k, L.PF_TLOC]
            vxk = pf[k, L.PF_VX]
            vyk = pf[k, L.PF_VY]
            dx = xi - (pf[k, L.PF_X] + (vxk + 0.5 * gx * dtk) * dtk + shx)
            dy = yi - (pf[k, L.PF_Y] + (vyk + 0.5 * gy * dtk) * dtk + shy)
            vxk += gx * dtk
            vyk += gy * dtk
            tc = t + pair_predict(dx, dy, vxi - vxk, vyi - vyk, diam2)
            if tc < best_t:
                best_t = tc
                best_p = k
        k = pi[k, L.PI_NEXT]
    return best_t, best_p


# Inlined, as the crossing solvers below (issue 12, eleventh pass): as calls from the box's
# predictors they cost about 120 instructions per prediction in argument passing alone (box
# with gravity, N = 10^4). The one-species variants call the solver of their own flight.
@nb.njit(cache=True, inline="always")
def predict_crossing_box(i, t, pf, pi, fpar, ipar):
    """:func:`predict_crossing` in the box: ``mx x my`` cells, walled or periodic axes.

    Straight flights: the face ahead on each axis (:func:`_crossing_box_straight`). Under
    gravity (``I_GRAV``) a disk may turn round inside the cell, so both faces of each axis are
    tried, each with the exact root of its quadratic (:func:`_crossing_box_field`).
    """
    if ipar[L.I_GRAV] == 1:
        _crossing_box_field(i, t, pf, pi, fpar, ipar)
    else:
        _crossing_box_straight(i, t, pf, pi, fpar, ipar)


@nb.njit(cache=True, inline="always")
def _crossing_box_straight(i, t, pf, pi, fpar, ipar):
    """:func:`predict_crossing_box` in straight flight."""
    mx = ipar[L.I_M]
    my = ipar[L.I_MY]
    perx = ipar[L.I_PER_X] == 1
    pery = ipar[L.I_PER_Y] == 1
    w = fpar[L.F_CELL_W]
    o = fpar[L.F_ORIGIN]
    wy = fpar[L.F_CELL_WY]
    oy = fpar[L.F_ORIGIN_Y]
    c = pi[i, L.PI_CELL]
    cx, cy = cell_xy(c, mx, fpar)
    # no skin in the box: adding 0.0 to the face changes no bit of the time
    tx, ty, code = _crossing_faces(
        cx, cy, pf[i, L.PF_X], pf[i, L.PF_Y], pf[i, L.PF_VX], pf[i, L.PF_VY], mx, my, perx,
        pery, w, wy, o, oy, 0.0,
    )  # fmt: skip
    tx = ty if ty < tx else tx
    pf[i, L.PF_CROSS_T] = t + max(tx, 0.0)  # round-off put the centre a hair past: cross now
    pi[i, L.PI_CROSS] = code


@nb.njit(cache=True, inline="always")
def _crossing_box_field(i, t, pf, pi, fpar, ipar):
    """:func:`predict_crossing_box` under gravity: the earliest of the four faces' exact
    roots."""
    mx = ipar[L.I_M]
    my = ipar[L.I_MY]
    perx = ipar[L.I_PER_X] == 1
    pery = ipar[L.I_PER_Y] == 1
    w = fpar[L.F_CELL_W]
    o = fpar[L.F_ORIGIN]
    wy = fpar[L.F_CELL_WY]
    oy = fpar[L.F_ORIGIN_Y]
    cx, cy = cell_xy(pi[i, L.PI_CELL], mx, fpar)
    x = pf[i, L.PF_X]
    y = pf[i, L.PF_Y]
    vx = pf[i, L.PF_VX]
    vy = pf[i, L.PF_VY]
    gx = fpar[L.F_GX]
    gy = fpar[L.F_GY]
    best = INF
    code = -1
    if perx or cx + 1 < mx:
        tau = reach_time(o + (cx + 1) * w - x, vx, gx)
        if tau < best:
            best = tau
            code = 0
    if perx or cx > 0:
        tau = reach_time(x - (o + cx * w), -vx, -gx)
        if tau < best:
            best = tau
            code = 1
    if pery or cy + 1 < my:
        tau = reach_time(oy + (cy + 1) * wy - y, vy, gy)
        if tau < best:
            best = tau
            code = 2
    if pery or cy > 0:
        tau = reach_time(y - (oy + cy * wy), -vy, -gy)
        if tau < best:
            best = tau
            code = 3
    pf[i, L.PF_CROSS_T] = t + best
    pi[i, L.PI_CROSS] = code


# The dispatch is inlined into its callers (issue 12, eleventh pass): as a call of its own
# that called the variant, every prediction under gravity passed its seven arguments twice
# (about 100 instructions, 5 % of the event loop's).
@nb.njit(cache=True, inline="always")
def predict_box(i, pf, pi, head, ev_t, fpar, ipar):
    """:func:`predict` in the box: :func:`predict_box_flat` for straight flights, under gravity
    :func:`predict_box_field` (a separate compiled variant, so that straight flights pay one
    branch per call, not one per neighbour), mixtures :func:`predict_box_mix` (with or without
    gravity)."""
    if ipar[L.I_MIXTURE] == 1:
        predict_box_mix(i, pf, pi, head, ev_t, fpar, ipar)
    elif ipar[L.I_GRAV] == 1:
        predict_box_field(i, pf, pi, head, ev_t, fpar, ipar)
    else:
        predict_box_flat(i, pf, pi, head, ev_t, fpar, ipar)


@nb.njit(cache=True, _nrt=False)
def predict_box_flat(i, pf, pi, head, ev_t, fpar, ipar):
    """:func:`predict_box` for one species in straight flight."""
    t = pf[i, L.PF_TLOC]
    mx = ipar[L.I_M]
    my = ipar[L.I_MY]
    perx = ipar[L.I_PER_X] == 1
    pery = ipar[L.I_PER_Y] == 1
    boxx = fpar[L.F_BOX]
    boxy = fpar[L.F_BOX_Y]
    r = fpar[L.F_RADIUS]
    diam2 = 4.0 * r * r
    xi = pf[i, L.PF_X]
    yi = pf[i, L.PF_Y]
    vxi = pf[i, L.PF_VX]
    vyi = pf[i, L.PF_VY]
    c = pi[i, L.PI_CELL]
    cx, cy = cell_xy(c, mx, fpar)
    best_t = INF
    best_p = -1
    # The interior and the rim are two loops here and in every predictor and rescan (issue 12,
    # twelfth pass): one loop that chose each neighbour's cell and shift kept that choice
    # inside each of the nine inlined scans (callgrind, with the rescan inlined: box-flat
    # 328 -> 295 M instructions, box-gravity 417 -> 386 M).
    if interior(cx, cy, mx, my):
        for dy in range(-1, 2):
            for dx in range(-1, 2):
                best_t, best_p = scan_cell(
                    i, c + dx + mx * dy, 0.0, 0.0, t, xi, yi, vxi, vyi, pf, pi, head, diam2, best_t,
                    best_p,
                )  # fmt: skip
    else:
        for dy in range(-1, 2):
            for dx in range(-1, 2):
                nc, shx, shy = neighbour_cell_box(cx, cy, dx, dy, mx, my, perx, pery, boxx, boxy)
                if nc >= 0:
                    best_t, best_p = scan_cell(
                        i, nc, shx, shy, t, xi, yi, vxi, vyi, pf, pi, head, diam2, best_t, best_p,
                    )  # fmt: skip
    _store_candidate(i, best_t, best_p, pf, pi)
    _crossing_box_straight(i, t, pf, pi, fpar, ipar)
    pf[i, L.PF_WALL_T] = t + box_wall_time(
        t, xi, yi, vxi, vyi, r, fpar, ipar, min(pf[i, L.PF_CAND_T], pf[i, L.PF_CROSS_T])
    )
    ev_t[i] = event_time(i, pf)


@nb.njit(cache=True, inline="always")  # inlined as predict_box is
def rescan_after_crossing_box(i, code, pf, pi, head, ev_t, fpar, ipar):
    """:func:`rescan_after_crossing` in the box: the variant of :func:`predict_box`'s choice."""
    if ipar[L.I_MIXTURE] == 1:
        rescan_after_crossing_box_mix(i, code, pf, pi, head, ev_t, fpar, ipar)
    elif ipar[L.I_GRAV] == 1:
        rescan_after_crossing_box_field(i, code, pf, pi, head, ev_t, fpar, ipar)
    else:
        rescan_after_crossing_box_flat(i, code, pf, pi, head, ev_t, fpar, ipar)


# Inlined into the box's event loop, as the periodic box's rescan is (issue 12, twelfth pass):
# as a call it left the box 7 % slower than the periodic box with the same disks (N = 10^4,
# phi = 0.4, all sides periodic); inlined, 4-8 % faster, for 8 s more compile time. The gravity
# and mixture variants stay calls: inlined as well they added 27 s and 44 s of compile time for
# about 2 % under gravity.
@nb.njit(cache=True, inline="always")
def rescan_after_crossing_box_flat(i, code, pf, pi, head, ev_t, fpar, ipar):
    """:func:`rescan_after_crossing_box` for one species in straight flight."""
    p = pi[i, L.PI_CAND_P]
    if p >= 0 and pi[p, L.PI_COUNT] != pi[i, L.PI_CAND_C]:
        predict_box_flat(i, pf, pi, head, ev_t, fpar, ipar)
        return
    t = pf[i, L.PF_TLOC]
    mx = ipar[L.I_M]
    my = ipar[L.I_MY]
    perx = ipar[L.I_PER_X] == 1
    pery = ipar[L.I_PER_Y] == 1
    boxx = fpar[L.F_BOX]
    boxy = fpar[L.F_BOX_Y]
    r = fpar[L.F_RADIUS]
    diam2 = 4.0 * r * r
    xi = pf[i, L.PF_X]
    yi = pf[i, L.PF_Y]
    vxi = pf[i, L.PF_VX]
    vyi = pf[i, L.PF_VY]
    c = pi[i, L.PI_CELL]
    cx, cy = cell_xy(c, mx, fpar)
    inner = interior(cx, cy, mx, my)
    best_t = pf[i, L.PF_CAND_T]
    best_p = p
    fx, fy, ax, ay = _face_offsets(code)
    if inner:
        for s in range(-1, 2):
            dx = fx + s * ax
            dy = fy + s * ay
            best_t, best_p = scan_cell(
                i, c + dx + mx * dy, 0.0, 0.0, t, xi, yi, vxi, vyi, pf, pi, head, diam2, best_t,
                best_p,
            )  # fmt: skip
    else:
        for s in range(-1, 2):
            dx = fx + s * ax
            dy = fy + s * ay
            nc, shx, shy = neighbour_cell_box(cx, cy, dx, dy, mx, my, perx, pery, boxx, boxy)
            if nc >= 0:
                best_t, best_p = scan_cell(
                    i, nc, shx, shy, t, xi, yi, vxi, vyi, pf, pi, head, diam2, best_t, best_p,
                )  # fmt: skip
    _store_candidate(i, best_t, best_p, pf, pi)
    _crossing_box_straight(i, t, pf, pi, fpar, ipar)
    if ipar[L.I_VIB] == 1:
        # a vibrating side was searched only up to the old horizon: search it again
        pf[i, L.PF_WALL_T] = t + box_wall_time(
            t, xi, yi, vxi, vyi, r, fpar, ipar, min(pf[i, L.PF_CAND_T], pf[i, L.PF_CROSS_T])
        )
    ev_t[i] = event_time(i, pf)


@nb.njit(cache=True, _nrt=False)
def predict_box_field(i, pf, pi, head, ev_t, fpar, ipar):
    """:func:`predict_box` under gravity: partners brought to time t on their parabolas."""
    t = pf[i, L.PF_TLOC]
    mx = ipar[L.I_M]
    my = ipar[L.I_MY]
    perx = ipar[L.I_PER_X] == 1
    pery = ipar[L.I_PER_Y] == 1
    boxx = fpar[L.F_BOX]
    boxy = fpar[L.F_BOX_Y]
    gx = fpar[L.F_GX]
    gy = fpar[L.F_GY]
    r = fpar[L.F_RADIUS]
    diam2 = 4.0 * r * r
    xi = pf[i, L.PF_X]
    yi = pf[i, L.PF_Y]
    vxi = pf[i, L.PF_VX]
    vyi = pf[i, L.PF_VY]
    c = pi[i, L.PI_CELL]
    cx, cy = cell_xy(c, mx, fpar)
    inner = interior(cx, cy, mx, my)
    best_t = INF
    best_p = -1
    if inner:
        for dy in range(-1, 2):
            for dx in range(-1, 2):
                best_t, best_p = scan_cell_field(
                    i, c + dx + mx * dy, 0.0, 0.0, t, xi, yi, vxi, vyi, pf, pi, head, diam2, best_t,
                    best_p, gx, gy,
                )  # fmt: skip
    else:
        for dy in range(-1, 2):
            for dx in range(-1, 2):
                nc, shx, shy = neighbour_cell_box(cx, cy, dx, dy, mx, my, perx, pery, boxx, boxy)
                if nc >= 0:
                    best_t, best_p = scan_cell_field(
                        i, nc, shx, shy, t, xi, yi, vxi, vyi, pf, pi, head, diam2, best_t, best_p,
                        gx, gy,
                    )  # fmt: skip
    _store_candidate(i, best_t, best_p, pf, pi)
    _crossing_box_field(i, t, pf, pi, fpar, ipar)
    pf[i, L.PF_WALL_T] = t + box_wall_time(
        t, xi, yi, vxi, vyi, r, fpar, ipar, min(pf[i, L.PF_CAND_T], pf[i, L.PF_CROSS_T])
    )
    ev_t[i] = event_time(i, pf)


@nb.njit(cache=True, _nrt=False)
def rescan_after_crossing_box_field(i, code, pf, pi, head, ev_t, fpar, ipar):
    """:func:`rescan_after_crossing_box` under gravity."""
    p = pi[i, L.PI_CAND_P]
    if p >= 0 and pi[p, L.PI_COUNT] != pi[i, L.PI_CAND_C]:
        predict_box_field(i, pf, pi, head, ev_t, fpar, ipar)
        return
    t = pf[i, L.PF_TLOC]
    mx = ipar[L.I_M]
    my = ipar[L.I_MY]
    perx = ipar[L.I_PER_X] == 1
    pery = ipar[L.I_PER_Y] == 1
    boxx = fpar[L.F_BOX]
    boxy = fpar[L.F_BOX_Y]
    gx = fpar[L.F_GX]
    gy = fpar[L.F_GY]
    r = fpar[L.F_RADIUS]
    diam2 = 4.0 * r * r
    xi = pf[i, L.PF_X]
    yi = pf[i, L.PF_Y]
    vxi = pf[i, L.PF_VX]
    vyi = pf[i, L.PF_VY]
    c = pi[i, L.PI_CELL]
    cx, cy = cell_xy(c, mx, fpar)
    inner = interior(cx, cy, mx, my)
    best_t = pf[i, L.PF_CAND_T]
    best_p = p
    fx, fy, ax, ay = _face_offsets(code)
    if inner:
        for s in range(-1, 2):
            dx = fx + s * ax
            dy = fy + s * ay
            best_t, best_p = scan_cell_field(
                i, c + dx + mx * dy, 0.0, 0.0, t, xi, yi, vxi, vyi, pf, pi, head, diam2, best_t,
                best_p, gx, gy,
            )  # fmt: skip
    else:
        for s in range(-1, 2):
            dx = fx + s * ax
            dy = fy + s * ay
            nc, shx, shy = neighbour_cell_box(cx, cy, dx, dy, mx, my, perx, pery, boxx, boxy)
            if nc >= 0:
                best_t, best_p = scan_cell_field(
                    i, nc, shx, shy, t, xi, yi, vxi, vyi, pf, pi, head, diam2, best_t, best_p, gx,
                    gy,
                )  # fmt: skip
    _store_candidate(i, best_t, best_p, pf, pi)
    _crossing_box_field(i, t, pf, pi, fpar, ipar)
    if ipar[L.I_VIB] == 1:
        # a vibrating side was searched only up to the old horizon: search it again
        pf[i, L.PF_WALL_T] = t + box_wall_time(
            t, xi, yi, vxi, vyi, r, fpar, ipar, min(pf[i, L.PF_CAND_T], pf[i, L.PF_CROSS_T])
        )
    ev_t[i] = event_time(i, pf)


@nb.njit(cache=True, inline="always")
def scan_cell_field_mix(
    i, c, shx, shy, t, xi, yi, vxi, vyi, ri, pf, pi, head, fpar, best_t, best_p, gx, gy
):
    """:func:`scan_cell_field` for a mixture: contact distance r_i + r_k. With (gx, gy) = 0 the
    partner's flight is the straight one (adding 0 changes nothing), so the box's mixtures use
    this one scan with and without gravity."""
    k = head[c]
    while k >= 0:
        if k != i:
            dtk = t - pf[k, L.PF_TLOC]
            vxk = pf[k, L.PF_VX]
            vyk = pf[k, L.PF_VY]
            dx = xi - (pf[k, L.PF_X] + (vxk + 0.5 * gx * dtk) * dtk + shx)
            dy = yi - (pf[k, L.PF_Y] + (vyk + 0.5 * gy * dtk) * dtk + shy)
            vxk += gx * dtk
            vyk += gy * dtk
            sig = ri + fpar[L.F_SPECIES_R + pi[k, L.PI_SPECIES]]
            tc = t + pair_predict(dx, dy, vxi - vxk, vyi - vyk, sig * sig)
            if tc < best_t:
                best_t = tc
                best_p = k
        k = pi[k, L.PI_NEXT]
    return best_t, best_p


@nb.njit(cache=True, _nrt=False)
def predict_box_mix(i, pf, pi, head, ev_t, fpar, ipar):
    """:func:`predict_box` for a mixture (straight or parabolic flights): per-pair contact
    distances and the disk's own radius for the sides."""
    t = pf[i, L.PF_TLOC]
    mx = ipar[L.I_M]
    my = ipar[L.I_MY]
    perx = ipar[L.I_PER_X] == 1
    pery = ipar[L.I_PER_Y] == 1
    boxx = fpar[L.F_BOX]
    boxy = fpar[L.F_BOX_Y]
    gx = 0.0
    gy = 0.0
    if ipar[L.I_GRAV] == 1:
        gx = fpar[L.F_GX]
        gy = fpar[L.F_GY]
    ri = fpar[L.F_SPECIES_R + pi[i, L.PI_SPECIES]]
    xi = pf[i, L.PF_X]
    yi = pf[i, L.PF_Y]
    vxi = pf[i, L.PF_VX]
    vyi = pf[i, L.PF_VY]
    c = pi[i, L.PI_CELL]
    cx, cy = cell_xy(c, mx, fpar)
    inner = interior(cx, cy, mx, my)
    best_t = INF
    best_p = -1
    if inner:
        for dy in range(-1, 2):
            for dx in range(-1, 2):
                best_t, best_p = scan_cell_field_mix(
                    i, c + dx + mx * dy, 0.0, 0.0, t, xi, yi, vxi, vyi, ri, pf, pi, head, fpar,
                    best_t, best_p, gx, gy,
                )  # fmt: skip
    else:
        for dy in range(-1, 2):
            for dx in range(-1, 2):
                nc, shx, shy = neighbour_cell_box(cx, cy, dx, dy, mx, my, perx, pery, boxx, boxy)
                if nc >= 0:
                    best_t, best_p = scan_cell_field_mix(
                        i, nc, shx, shy, t, xi, yi, vxi, vyi, ri, pf, pi, head, fpar, best_t,
                        best_p, gx, gy,
                    )  # fmt: skip
    _store_candidate(i, best_t, best_p, pf, pi)
    predict_crossing_box(i, t, pf, pi, fpar, ipar)
    pf[i, L.PF_WALL_T] = t + box_wall_time(
        t, xi, yi, vxi, vyi, ri, fpar, ipar, min(pf[i, L.PF_CAND_T], pf[i, L.PF_CROSS_T])
    )
    ev_t[i] = event_time(i, pf)


@nb.njit(cache=True, _nrt=False)
def rescan_after_crossing_box_mix(i, code, pf, pi, head, ev_t, fpar, ipar):
    """:func:`rescan_after_crossing_box` for a mixture."""
    p = pi[i, L.PI_CAND_P]
    if p >= 0 and pi[p, L.PI_COUNT] != pi[i, L.PI_CAND_C]:
        predict_box_mix(i, pf, pi, head, ev_t, fpar, ipar)
        return
    t = pf[i, L.PF_TLOC]
    mx = ipar[L.I_M]
    my = ipar[L.I_MY]
    perx = ipar[L.I_PER_X] == 1
    pery = ipar[L.I_PER_Y] == 1
    boxx = fpar[L.F_BOX]
    boxy = fpar[L.F_BOX_Y]
    gx = 0.0
    gy = 0.0
    if ipar[L.I_GRAV] == 1:
        gx = fpar[L.F_GX]
        gy = fpar[L.F_GY]
    ri = fpar[L.F_SPECIES_R + pi[i, L.PI_SPECIES]]
    xi = pf[i, L.PF_X]
    yi = pf[i, L.PF_Y]
    vxi = pf[i, L.PF_VX]
    vyi = pf[i, L.PF_VY]
    c = pi[i, L.PI_CELL]
    cx, cy = cell_xy(c, mx, fpar)
    inner = interior(cx, cy, mx, my)
    best_t = pf[i, L.PF_CAND_T]
    best_p = p
    fx, fy, ax, ay = _face_offsets(code)
    if inner:
        for s in range(-1, 2):
            dx = fx + s * ax
            dy = fy + s * ay
            best_t, best_p = scan_cell_field_mix(
                i, c + dx + mx * dy, 0.0, 0.0, t, xi, yi, vxi, vyi, ri, pf, pi, head, fpar, best_t,
                best_p, gx, gy,
            )  # fmt: skip
    else:
        for s in range(-1, 2):
            dx = fx + s * ax
            dy = fy + s * ay
            nc, shx, shy = neighbour_cell_box(cx, cy, dx, dy, mx, my, perx, pery, boxx, boxy)
            if nc >= 0:
                best_t, best_p = scan_cell_field_mix(
                    i, nc, shx, shy, t, xi, yi, vxi, vyi, ri, pf, pi, head, fpar, best_t, best_p,
                    gx, gy,
                )  # fmt: skip
    _store_candidate(i, best_t, best_p, pf, pi)
    predict_crossing_box(i, t, pf, pi, fpar, ipar)
    if ipar[L.I_VIB] == 1:
        pf[i, L.PF_WALL_T] = t + box_wall_time(
            t, xi, yi, vxi, vyi, ri, fpar, ipar, min(pf[i, L.PF_CAND_T], pf[i, L.PF_CROSS_T])
        )
    ev_t[i] = event_time(i, pf)
