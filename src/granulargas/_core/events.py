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

from granulargas._core import layout as L
from granulargas._core.cells import cell_xy
from granulargas._core.collision import INF, reach_time, search_limit
from granulargas._core.interactions import pair_predict, pair_predict_within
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
def _face_cell(code, s):
    """Offset of the s-th (-1, 0, 1) cell that became adjacent through face ``code``."""
    if code == 0:
        return 1, s
    if code == 1:
        return -1, s
    if code == 2:
        return s, 1
    return s, -1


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
    tx = INF
    cdx = -1
    if vx > 0.0:
        if periodic or cx + 1 < m:
            tx = (o + (cx + 1) * w - x) / vx
            cdx = 0
    elif vx < 0.0:
        if periodic or cx > 0:
            tx = (o + cx * w - x) / vx
            cdx = 1
    ty = INF
    cdy = -1
    if vy > 0.0:
        if periodic or cy + 1 < m:
            ty = (o + (cy + 1) * w - y) / vy
            cdy = 2
    elif vy < 0.0:
        if periodic or cy > 0:
            ty = (o + cy * w - y) / vy
            cdy = 3
    if ty < tx:
        tx = ty
        cdx = cdy
    if tx < 0.0:
        tx = 0.0  # round-off put the centre a hair past the face: cross now
    pf[i, L.PF_CROSS_T] = t + tx
    pi[i, L.PI_CROSS] = cdx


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
                    i,
                    c + dx + m * dy,
                    0.0,
                    0.0,
                    t,
                    xi,
                    yi,
                    vxi,
                    vyi,
                    pf,
                    pi,
                    head,
                    diam2,
                    best_t,
                    best_p,
                )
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
    for dy in range(-1, 2):
        for dx in range(-1, 2):
            if inner:
                best_t, best_p = scan_cell_mix(
                    i,
                    c + dx + m * dy,
                    0.0,
                    0.0,
                    t,
                    xi,
                    yi,
                    vxi,
                    vyi,
                    ri,
                    pf,
                    pi,
                    head,
                    fpar,
                    best_t,
                    best_p,
                )
                continue
            nc, shx, shy = neighbour_cell(cx, cy, dx, dy, m, periodic, box)
            if nc >= 0:
                best_t, best_p = scan_cell_mix(
                    i, nc, shx, shy, t, xi, yi, vxi, vyi, ri, pf, pi, head, fpar, best_t, best_p
                )
    _store_candidate(i, best_t, best_p, pf, pi)
    predict_crossing(i, t, cx, cy, xi, yi, vxi, vyi, pf, pi, fpar, ipar)
    pf[i, L.PF_WALL_T] = wall_predict(t, xi, yi, vxi, vyi, ri, fpar, ipar)
    ev_t[i] = event_time(i, pf)


@nb.njit(cache=True, _nrt=False)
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
    for s in range(-1, 2):
        dx, dy = _face_cell(code, s)
        if inner:
            best_t, best_p = scan_cell(
                i,
                c + dx + m * dy,
                0.0,
                0.0,
                t,
                xi,
                yi,
                vxi,
                vyi,
                pf,
                pi,
                head,
                diam2,
                best_t,
                best_p,
            )
            continue
        nc, shx, shy = neighbour_cell(cx, cy, dx, dy, m, periodic, box)
        if nc >= 0:
            best_t, best_p = scan_cell(
                i, nc, shx, shy, t, xi, yi, vxi, vyi, pf, pi, head, diam2, best_t, best_p
            )
    _store_candidate(i, best_t, best_p, pf, pi)
    predict_crossing(i, t, cx, cy, xi, yi, vxi, vyi, pf, pi, fpar, ipar)
    ev_t[i] = event_time(i, pf)


@nb.njit(cache=True, _nrt=False)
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
    for s in range(-1, 2):
        dx, dy = _face_cell(code, s)
        if inner:
            best_t, best_p = scan_cell_mix(
                i,
                c + dx + m * dy,
                0.0,
                0.0,
                t,
                xi,
                yi,
                vxi,
                vyi,
                ri,
                pf,
                pi,
                head,
                fpar,
                best_t,
                best_p,
            )
            continue
        nc, shx, shy = neighbour_cell(cx, cy, dx, dy, m, periodic, box)
        if nc >= 0:
            best_t, best_p = scan_cell_mix(
                i, nc, shx, shy, t, xi, yi, vxi, vyi, ri, pf, pi, head, fpar, best_t, best_p
            )
    _store_candidate(i, best_t, best_p, pf, pi)
    predict_crossing(i, t, cx, cy, xi, yi, vxi, vyi, pf, pi, fpar, ipar)
    ev_t[i] = event_time(i, pf)


@nb.njit(cache=True, _nrt=False)
def predict_all_before(horizon, pf, pi, head, ev_t, fpar, ipar):
    """Predict every disk's events afresh, ignoring anything later than ``horizon``.

    Used right after a heating step that kicked every disk: all old predictions are stale, and
    the next heating step (at ``horizon``) will make these stale too, so only events before it
    matter. That allows two savings over calling :func:`predict` N times: each pair is tested
    once (a half shell of neighbour cells), and cell crossings after the horizon are not
    scheduled at all. Every disk must be at the current local time.
    """
    if ipar[L.I_MIXTURE] == 1:
        predict_all_before_mix(horizon, pf, pi, head, ev_t, fpar, ipar)
    else:
        _all_before(horizon, pf, pi, head, ev_t, fpar, ipar, False)


@nb.njit(cache=True, _nrt=False)
def predict_all_before_mix(horizon, pf, pi, head, ev_t, fpar, ipar):
    """:func:`predict_all_before` for a mixture."""
    _all_before(horizon, pf, pi, head, ev_t, fpar, ipar, True)


@nb.njit(cache=True, inline="always")
def _half_shell_cell(s, c, cx, cy, m, interior, periodic, box):
    """The s-th cell (1..4: E, NE, N, NW) of cell c's half shell and its image shift.

    ``interior``: c is neither on the grid's last row nor on its first or last column, so the
    four cells are c + 1, c + 1 + m, c + m, c - 1 + m, unshifted, without the wrap's branches.
    """
    if interior:
        return c + (1 if s == 1 else (1 + m if s == 2 else (m if s == 3 else m - 1))), 0.0, 0.0
    dx = 1 if s <= 2 else (0 if s == 3 else -1)
    dy = 0 if s == 1 else 1
    return neighbour_cell(cx, cy, dx, dy, m, periodic, box)


@nb.njit(cache=True, inline="always")
def _crossing_before(i, horizon, lim, pf, pi, fpar, ipar):
    """:func:`predict_crossing` of disk i if it may leave its cell before ``horizon``, else
    none (inf, code -1).

    A disk that is further from both faces ahead than its speed times ``lim`` (horizon - t
    with a margin far above round-off) cannot cross before the horizon: the divisions of
    :func:`predict_crossing` are skipped for it. Where they are not, its result and the
    cut at the horizon are exactly those of before, so the prefilter changes no bit.
    """
    m = ipar[L.I_M]
    w = fpar[L.F_CELL_W]
    o = fpar[L.F_ORIGIN]
    c = pi[i, L.PI_CELL]
    cx, cy = cell_xy(c, m, fpar)
    vx = pf[i, L.PF_VX]
    vy = pf[i, L.PF_VY]
    # distance to the face ahead on each axis (a grid edge without a face ahead: the
    # division below is done anyway, and predict_crossing leaves that axis out)
    x = pf[i, L.PF_X]
    y = pf[i, L.PF_Y]
    ddx = o + (cx + 1) * w - x if vx > 0.0 else x - (o + cx * w)
    ddy = o + (cy + 1) * w - y if vy > 0.0 else y - (o + cy * w)
    if ddx < abs(vx) * lim or ddy < abs(vy) * lim:
        predict_crossing(i, pf[i, L.PF_TLOC], cx, cy, x, y, vx, vy, pf, pi, fpar, ipar)
        if pf[i, L.PF_CROSS_T] < horizon:
            return
    pf[i, L.PF_CROSS_T] = INF
    pi[i, L.PI_CROSS] = -1


@nb.njit(cache=True, inline="always")
def _all_before(horizon, pf, pi, head, ev_t, fpar, ipar, mix):
    """The body of :func:`predict_all_before`; ``mix`` is a constant in each caller, so the
    compiled one-species copy has no trace of the mixture branch.

    Every disk is at the same local time t (the heating step has just brought it there), so
    a partner's position is its stored one, not advanced by (t - t_k) v_k: adding 0 * v_k
    would change no bit, leaving it out saves a load and two multiply-adds per pair.
    """
    n = pf.shape[0]
    m = ipar[L.I_M]
    periodic = ipar[L.I_GEOM] == L.GEOM_PERIODIC
    box = fpar[L.F_BOX]
    r = fpar[L.F_RADIUS]
    diam2 = 4.0 * r * r
    for i in range(n):
        pf[i, L.PF_CAND_T] = INF
        pi[i, L.PI_CAND_P] = -1
    for cy in range(m):
        for cx in range(m):
            c = cx + m * cy
            i = head[c]
            if i < 0:
                continue
            interior = 0 < cx < m - 1 and cy < m - 1
            while i >= 0:
                t = pf[i, L.PF_TLOC]
                xi = pf[i, L.PF_X]
                yi = pf[i, L.PF_Y]
                vxi = pf[i, L.PF_VX]
                vyi = pf[i, L.PF_VY]
                ri = fpar[L.F_SPECIES_R + pi[i, L.PI_SPECIES]] if mix else r
                # only contacts before the horizon are kept (see pair_contact_time_within)
                lim = search_limit(horizon, t)
                # the rest of the own cell, then the cells E, NE, N, NW: each pair exactly once
                for s in range(5):
                    if s == 0:
                        k = pi[i, L.PI_NEXT]
                        shx = 0.0
                        shy = 0.0
                    else:
                        nc, shx, shy = _half_shell_cell(s, c, cx, cy, m, interior, periodic, box)
                        if nc < 0:
                            continue
                        k = head[nc]
                    while k >= 0:
                        vxk = pf[k, L.PF_VX]
                        vyk = pf[k, L.PF_VY]
                        ddx = xi - (pf[k, L.PF_X] + shx)
                        ddy = yi - (pf[k, L.PF_Y] + shy)
                        d2 = diam2
                        if mix:
                            sig = ri + fpar[L.F_SPECIES_R + pi[k, L.PI_SPECIES]]
                            d2 = sig * sig
                        tc = t + pair_predict_within(ddx, ddy, vxi - vxk, vyi - vyk, d2, lim)
                        if tc < horizon:
                            if tc < pf[i, L.PF_CAND_T]:
                                pf[i, L.PF_CAND_T] = tc
                                pi[i, L.PI_CAND_P] = k
                            if tc < pf[k, L.PF_CAND_T]:
                                pf[k, L.PF_CAND_T] = tc
                                pi[k, L.PI_CAND_P] = i
                        k = pi[k, L.PI_NEXT]
                i = pi[i, L.PI_NEXT]
    for i in range(n):
        p = pi[i, L.PI_CAND_P]
        pi[i, L.PI_CAND_C] = pi[p, L.PI_COUNT] if p >= 0 else 0
        t = pf[i, L.PF_TLOC]
        _crossing_before(
            i, horizon, (horizon - t) * (1.0 + 1e-6) + 1e-12 * abs(horizon), pf, pi, fpar, ipar
        )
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


@nb.njit(cache=True, _nrt=False)
def predict_crossing_box(i, t, pf, pi, fpar, ipar):
    """:func:`predict_crossing` in the box: ``mx x my`` cells, walled or periodic axes.

    Straight flights: the face ahead on each axis. Under gravity (``I_GRAV``) a disk may turn
    round inside the cell, so both faces of each axis are tried, each with the exact root of
    its quadratic (:func:`~granulargas._core.collision.reach_time`).
    """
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
    if ipar[L.I_GRAV] == 1:
        _predict_crossing_field(i, t, cx, cy, mx, my, perx, pery, w, o, wy, oy, pf, pi, fpar)
        return
    vx = pf[i, L.PF_VX]
    vy = pf[i, L.PF_VY]
    tx = INF
    cdx = -1
    if vx > 0.0:
        if perx or cx + 1 < mx:
            tx = (o + (cx + 1) * w - pf[i, L.PF_X]) / vx
            cdx = 0
    elif vx < 0.0:
        if perx or cx > 0:
            tx = (o + cx * w - pf[i, L.PF_X]) / vx
            cdx = 1
    ty = INF
    cdy = -1
    if vy > 0.0:
        if pery or cy + 1 < my:
            ty = (oy + (cy + 1) * wy - pf[i, L.PF_Y]) / vy
            cdy = 2
    elif vy < 0.0:
        if pery or cy > 0:
            ty = (oy + cy * wy - pf[i, L.PF_Y]) / vy
            cdy = 3
    if ty < tx:
        tx = ty
        cdx = cdy
    if tx < 0.0:
        tx = 0.0  # round-off put the centre a hair past the face: cross now
    pf[i, L.PF_CROSS_T] = t + tx
    pi[i, L.PI_CROSS] = cdx


@nb.njit(cache=True, _nrt=False)
def _predict_crossing_field(i, t, cx, cy, mx, my, perx, pery, w, o, wy, oy, pf, pi, fpar):
    """:func:`predict_crossing` under gravity: the earliest of the four faces' exact roots."""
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


@nb.njit(cache=True, _nrt=False)
def predict_box(i, pf, pi, head, ev_t, fpar, ipar):
    """:func:`predict` in the box; under gravity :func:`predict_box_field` does it (a separate
    compiled variant, so that straight flights pay one branch per call, not one per
    neighbour). Mixtures go to :func:`predict_box_mix` (with or without gravity), chosen in
    the same branch, so that the one-species straight-flight box pays no more than it did."""
    if ipar[L.I_GRAV] + ipar[L.I_MIXTURE] > 0:
        if ipar[L.I_MIXTURE] == 1:
            predict_box_mix(i, pf, pi, head, ev_t, fpar, ipar)
        else:
            predict_box_field(i, pf, pi, head, ev_t, fpar, ipar)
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
    best_t = INF
    best_p = -1
    for dy in range(-1, 2):
        for dx in range(-1, 2):
            if interior(cx, cy, mx, my):
                nc, shx, shy = c + dx + mx * dy, 0.0, 0.0
            else:
                nc, shx, shy = neighbour_cell_box(cx, cy, dx, dy, mx, my, perx, pery, boxx, boxy)
            if nc >= 0:
                best_t, best_p = scan_cell(
                    i,
                    nc,
                    shx,
                    shy,
                    t,
                    xi,
                    yi,
                    vxi,
                    vyi,
                    pf,
                    pi,
                    head,
                    diam2,
                    best_t,
                    best_p,
                )
    _store_candidate(i, best_t, best_p, pf, pi)
    predict_crossing_box(i, t, pf, pi, fpar, ipar)
    pf[i, L.PF_WALL_T] = t + box_wall_time(
        t, xi, yi, vxi, vyi, r, fpar, ipar, min(pf[i, L.PF_CAND_T], pf[i, L.PF_CROSS_T])
    )
    ev_t[i] = event_time(i, pf)


@nb.njit(cache=True, _nrt=False)
def rescan_after_crossing_box(i, code, pf, pi, head, ev_t, fpar, ipar):
    """:func:`rescan_after_crossing` in the box (mixtures:
    :func:`rescan_after_crossing_box_mix`)."""
    if ipar[L.I_GRAV] + ipar[L.I_MIXTURE] > 0:
        if ipar[L.I_MIXTURE] == 1:
            rescan_after_crossing_box_mix(i, code, pf, pi, head, ev_t, fpar, ipar)
        else:
            rescan_after_crossing_box_field(i, code, pf, pi, head, ev_t, fpar, ipar)
        return
    p = pi[i, L.PI_CAND_P]
    if p >= 0 and pi[p, L.PI_COUNT] != pi[i, L.PI_CAND_C]:
        predict_box(i, pf, pi, head, ev_t, fpar, ipar)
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
    best_t = pf[i, L.PF_CAND_T]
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
        if interior(cx, cy, mx, my):
            nc, shx, shy = c + dx + mx * dy, 0.0, 0.0
        else:
            nc, shx, shy = neighbour_cell_box(cx, cy, dx, dy, mx, my, perx, pery, boxx, boxy)
        if nc >= 0:
            best_t, best_p = scan_cell(
                i,
                nc,
                shx,
                shy,
                t,
                xi,
                yi,
                vxi,
                vyi,
                pf,
                pi,
                head,
                diam2,
                best_t,
                best_p,
            )
    _store_candidate(i, best_t, best_p, pf, pi)
    predict_crossing_box(i, t, pf, pi, fpar, ipar)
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
    best_t = INF
    best_p = -1
    for dy in range(-1, 2):
        for dx in range(-1, 2):
            if interior(cx, cy, mx, my):
                nc, shx, shy = c + dx + mx * dy, 0.0, 0.0
            else:
                nc, shx, shy = neighbour_cell_box(cx, cy, dx, dy, mx, my, perx, pery, boxx, boxy)
            if nc >= 0:
                best_t, best_p = scan_cell_field(
                    i,
                    nc,
                    shx,
                    shy,
                    t,
                    xi,
                    yi,
                    vxi,
                    vyi,
                    pf,
                    pi,
                    head,
                    diam2,
                    best_t,
                    best_p,
                    gx,
                    gy,
                )
    _store_candidate(i, best_t, best_p, pf, pi)
    predict_crossing_box(i, t, pf, pi, fpar, ipar)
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
    best_t = pf[i, L.PF_CAND_T]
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
        if interior(cx, cy, mx, my):
            nc, shx, shy = c + dx + mx * dy, 0.0, 0.0
        else:
            nc, shx, shy = neighbour_cell_box(cx, cy, dx, dy, mx, my, perx, pery, boxx, boxy)
        if nc >= 0:
            best_t, best_p = scan_cell_field(
                i,
                nc,
                shx,
                shy,
                t,
                xi,
                yi,
                vxi,
                vyi,
                pf,
                pi,
                head,
                diam2,
                best_t,
                best_p,
                gx,
                gy,
            )
    _store_candidate(i, best_t, best_p, pf, pi)
    predict_crossing_box(i, t, pf, pi, fpar, ipar)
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
    best_t = INF
    best_p = -1
    for dy in range(-1, 2):
        for dx in range(-1, 2):
            if interior(cx, cy, mx, my):
                nc, shx, shy = c + dx + mx * dy, 0.0, 0.0
            else:
                nc, shx, shy = neighbour_cell_box(cx, cy, dx, dy, mx, my, perx, pery, boxx, boxy)
            if nc >= 0:
                best_t, best_p = scan_cell_field_mix(
                    i,
                    nc,
                    shx,
                    shy,
                    t,
                    xi,
                    yi,
                    vxi,
                    vyi,
                    ri,
                    pf,
                    pi,
                    head,
                    fpar,
                    best_t,
                    best_p,
                    gx,
                    gy,
                )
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
    best_t = pf[i, L.PF_CAND_T]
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
        if interior(cx, cy, mx, my):
            nc, shx, shy = c + dx + mx * dy, 0.0, 0.0
        else:
            nc, shx, shy = neighbour_cell_box(cx, cy, dx, dy, mx, my, perx, pery, boxx, boxy)
        if nc >= 0:
            best_t, best_p = scan_cell_field_mix(
                i,
                nc,
                shx,
                shy,
                t,
                xi,
                yi,
                vxi,
                vyi,
                ri,
                pf,
                pi,
                head,
                fpar,
                best_t,
                best_p,
                gx,
                gy,
            )
    _store_candidate(i, best_t, best_p, pf, pi)
    predict_crossing_box(i, t, pf, pi, fpar, ipar)
    if ipar[L.I_VIB] == 1:
        pf[i, L.PF_WALL_T] = t + box_wall_time(
            t, xi, yi, vxi, vyi, ri, fpar, ipar, min(pf[i, L.PF_CAND_T], pf[i, L.PF_CROSS_T])
        )
    ev_t[i] = event_time(i, pf)
