"""Cell grid and doubly linked cell lists.

The grid covers the periodic box ``[0, L)^2``, the circle's bounding square ``[-R, R)^2`` or the
box ``[0, W] x [0, H]`` with ``mx x my`` cells (``I_M`` x ``I_MY``) of width and height at least
one disk diameter, so that disks in contact always sit in the same or adjacent cells. A disk's
cell is changed by cell-crossing events, not by re-deriving it from its (rounded) position
(but for :func:`rebin`, which the skin makes safe), so that cell membership is always
consistent. Each axis is periodic or not on its own
(``I_PER_X``, ``I_PER_Y``); a disk crossing a periodic edge is wrapped by that axis's extent
(``F_BOX`` along x, ``F_BOX_Y`` along y).

The skin (``F_SKIN``; the periodic box): a disk leaves its cell only once it is
``F_SKIN`` past a face. Disks in cells that are not adjacent are then at least w - 2 F_SKIN
apart, which the skin keeps above the largest contact distance, so the neighbour scans still
see every pair that can touch. What it saves is crossings: a disk that has just crossed a face
and is turned back by a collision no longer crosses twice more (measured at N = 10^4,
phi = 0.1: 3.03 -> 2.48 crossings per collision). Under uniform heating of every disk each
step also puts every disk back into the cell its position lies in (:func:`rebin`): the step
rebuilds every prediction anyway, and most disks then never reach a face before the next step
(0.22 -> 0.003 crossings per kick at phi = 0.05). Where cells are one diameter wide (dense
gases) the skin is about 0. The circle has none, so that its runs (boundary heating: the
paper's figures and their committed reproduction) keep their results bit for bit; the box's
predictors keep the cells' own faces.
"""

import numba as nb

from granulargas._core import layout as L


@nb.njit(cache=True, inline="always")
def cell_of(x, y, origin, inv_w, m):
    cx = int((x - origin) * inv_w)
    cy = int((y - origin) * inv_w)
    cx = min(max(cx, 0), m - 1)
    cy = min(max(cy, 0), m - 1)
    return cx + m * cy


@nb.njit(cache=True, inline="always")
def cell_of_xy(x, y, fpar, ipar):
    """Cell of (x, y) on the grid of any geometry (``mx x my`` cells, per-axis widths)."""
    mx = ipar[L.I_M]
    my = ipar[L.I_MY]
    cx = int((x - fpar[L.F_ORIGIN]) / fpar[L.F_CELL_W])
    cy = int((y - fpar[L.F_ORIGIN_Y]) / fpar[L.F_CELL_WY])
    cx = min(max(cx, 0), mx - 1)
    cy = min(max(cy, 0), my - 1)
    return cx + mx * cy


@nb.njit(cache=True, inline="always")
def cell_xy(c, m, fpar):
    """Column and row of cell ``c`` on a grid ``m`` cells wide.

    By a multiplication with ``fpar[F_INV_M]`` = 1/m instead of ``c // m``: a 64-bit integer
    division costs tens of cycles, and every prediction needs the cell's row and column. Exact:
    (c + 1/2) / m is at least 1/(2m) away from an integer and the product's rounding error is
    about c / m * 2**-52.
    """
    cy = int((c + 0.5) * fpar[L.F_INV_M])
    return c - cy * m, cy


@nb.njit(cache=True, inline="always")
def cell_insert(pi, head, i, c):
    first = head[c]
    pi[i, L.PI_CELL] = c
    pi[i, L.PI_PREV] = -1
    pi[i, L.PI_NEXT] = first
    if first >= 0:
        pi[first, L.PI_PREV] = i
    head[c] = i


@nb.njit(cache=True, inline="always")
def cell_remove(pi, head, i):
    p = pi[i, L.PI_PREV]
    nx = pi[i, L.PI_NEXT]
    if p >= 0:
        pi[p, L.PI_NEXT] = nx
    else:
        head[pi[i, L.PI_CELL]] = nx
    if nx >= 0:
        pi[nx, L.PI_PREV] = p


@nb.njit(cache=True, _nrt=False)
def move_cell(i, code, pf, pi, head, fpar, ipar):
    """Put disk i into the cell beyond face ``code``, wrapping its position in the periodic box.

    ``code``: 0 = +x, 1 = -x, 2 = +y, 3 = -y (as stored in ``PI_CROSS``).
    """
    m = ipar[L.I_M]
    c = pi[i, L.PI_CELL]
    cx, cy = cell_xy(c, m, fpar)
    box = fpar[L.F_BOX]
    periodic = ipar[L.I_GEOM] == L.GEOM_PERIODIC
    if code == 0:
        cx += 1
        if cx == m:
            cx = 0
            pf[i, L.PF_X] -= box
    elif code == 1:
        cx -= 1
        if cx < 0:
            cx = m - 1
            pf[i, L.PF_X] += box
    elif code == 2:
        cy += 1
        if cy == m:
            cy = 0
            pf[i, L.PF_Y] -= box
    else:
        cy -= 1
        if cy < 0:
            cy = m - 1
            pf[i, L.PF_Y] += box
    if not periodic and (cx < 0 or cx >= m or cy < 0 or cy >= m):
        return  # cannot happen: the wall is hit first; kept as a guard against round-off
    cell_remove(pi, head, i)
    cell_insert(pi, head, i, cx + m * cy)


@nb.njit(cache=True, _nrt=False)
def move_cell_box(i, code, pf, pi, head, fpar, ipar):
    """:func:`move_cell` in the box: ``mx x my`` cells, each axis periodic or walled."""
    mx = ipar[L.I_M]
    my = ipar[L.I_MY]
    c = pi[i, L.PI_CELL]
    cx, cy = cell_xy(c, mx, fpar)
    if code == 0:
        cx += 1
        if cx == mx and ipar[L.I_PER_X] == 1:
            cx = 0
            pf[i, L.PF_X] -= fpar[L.F_BOX]
    elif code == 1:
        cx -= 1
        if cx < 0 and ipar[L.I_PER_X] == 1:
            cx = mx - 1
            pf[i, L.PF_X] += fpar[L.F_BOX]
    elif code == 2:
        cy += 1
        if cy == my and ipar[L.I_PER_Y] == 1:
            cy = 0
            pf[i, L.PF_Y] -= fpar[L.F_BOX_Y]
    else:
        cy -= 1
        if cy < 0 and ipar[L.I_PER_Y] == 1:
            cy = my - 1
            pf[i, L.PF_Y] += fpar[L.F_BOX_Y]
    if cx < 0 or cx >= mx or cy < 0 or cy >= my:
        return  # cannot happen: the wall is hit first; kept as a guard against round-off
    cell_remove(pi, head, i)
    cell_insert(pi, head, i, cx + mx * cy)


#: The skin as a fraction of the room a cell leaves beside the largest contact, (w - 2 r) / 2:
#: far from 1 against round-off, close to it for few crossings.
SKIN_FRACTION = 0.9


@nb.njit(cache=True, _nrt=False)
def rebin(pf, pi, head, fpar, ipar):
    """Put every disk of the periodic box (all at their local times) into the cell its position
    lies in, wrapping a position that the skin let stray past the box's edge."""
    m = ipar[L.I_M]
    box = fpar[L.F_BOX]
    o = fpar[L.F_ORIGIN]
    inv_w = 1.0 / fpar[L.F_CELL_W]
    for i in range(pf.shape[0]):
        rebin_one(i, pf, pi, head, box, o, inv_w, m)


@nb.njit(cache=True, inline="always")
def _into_box(z, box):
    """A coordinate within one box of [0, box) wrapped into it."""
    if z < 0.0:
        return z + box
    if z >= box:
        return z - box
    return z


@nb.njit(cache=True, inline="always")
def rebin_one(i, pf, pi, head, box, o, inv_w, m):
    """:func:`rebin` of disk i; returns its cell."""
    x = _into_box(pf[i, L.PF_X], box)
    y = _into_box(pf[i, L.PF_Y], box)
    pf[i, L.PF_X] = x
    pf[i, L.PF_Y] = y
    c = cell_of(x, y, o, inv_w, m)
    if c != pi[i, L.PI_CELL]:
        cell_remove(pi, head, i)
        cell_insert(pi, head, i, c)
    return c


def skin_width(cell_width, radius_max):
    """The skin of cells ``cell_width`` wide for disks of radius up to ``radius_max``."""
    return SKIN_FRACTION * max(cell_width - 2.0 * radius_max, 0.0) / 2.0
