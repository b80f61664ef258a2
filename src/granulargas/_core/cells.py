"""Cell grid and doubly linked cell lists.

The grid covers the periodic box ``[0, L)^2`` or the circle's bounding square ``[-R, R)^2`` with
``m x m`` square cells of width at least one disk diameter, so that disks in contact always sit in
the same or adjacent cells. A disk's cell is changed only by cell-crossing events, never by
re-deriving it from its (rounded) position, so that cell membership is always consistent.
"""

import numba as nb

from granulargas._core.layout import PI_CELL, PI_NEXT, PI_PREV


@nb.njit(cache=True, inline="always")
def cell_of(x, y, origin, inv_w, m):
    cx = int((x - origin) * inv_w)
    cy = int((y - origin) * inv_w)
    cx = min(max(cx, 0), m - 1)
    cy = min(max(cy, 0), m - 1)
    return cx + m * cy


@nb.njit(cache=True, inline="always")
def cell_insert(pi, head, i, c):
    first = head[c]
    pi[i, PI_CELL] = c
    pi[i, PI_PREV] = -1
    pi[i, PI_NEXT] = first
    if first >= 0:
        pi[first, PI_PREV] = i
    head[c] = i


@nb.njit(cache=True, inline="always")
def cell_remove(pi, head, i):
    p = pi[i, PI_PREV]
    nx = pi[i, PI_NEXT]
    if p >= 0:
        pi[p, PI_NEXT] = nx
    else:
        head[pi[i, PI_CELL]] = nx
    if nx >= 0:
        pi[nx, PI_PREV] = p
