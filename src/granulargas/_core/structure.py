"""Local structure: neighbour counts, for detecting clusters.

The counts come from a cell grid of side >= the cutoff: the disks are sorted into cells by a
counting sort (so that a cell's disks lie next to each other in memory) and every unordered pair
of neighbouring cells is visited once (a cell, then four of its eight neighbours), each pair of
disks tested once and counted for both. The scan goes slot by slot: off the grid's edges a
cell's half shell is two runs of consecutive slots, two loops per disk instead of five of about
one disk each, which end at unpredictable counts (measured at N = 10^4, cutoff 2.5: 50 -> 30 ns
per disk at phi = 0.1, 59 -> 27 at phi = 0.4). A run records the cluster fraction once per
collision per disk; scanning all nine cells around every disk, in the disks' own (random)
order, cost more than the collisions themselves at phi = 0.4.

The distance of a pair is computed exactly as a scan from either disk would compute it
(``d = x_i - x_j``, minus the nearest periodic image ``box * round(d / box)``: both are odd in
``d``), so the counts do not depend on the order of the scan.
"""

import math

import numba as nb
import numpy as np


@nb.njit(cache=True)
def new_scratch(n):
    """The (int64, float64) scratch arrays of :func:`neighbour_counts_into` for n disks."""
    return np.empty(5 * n + 2, dtype=np.int64), np.empty(2 * n)


@nb.njit(cache=True, inline="always")
def _sort_into_cells(cell, ncells, pos, order, xs, ys, start, fill):
    """Counting sort of the disks by ``cell`` (N,): fills ``start`` (ncells + 1,), ``order``
    (disk of each sorted slot) and the sorted coordinates ``xs``, ``ys``; ``fill`` (ncells,)
    is scratch."""
    n = cell.shape[0]
    for c in range(ncells + 1):
        start[c] = 0
    for i in range(n):
        start[cell[i] + 1] += 1
    for c in range(ncells):
        start[c + 1] += start[c]
    for c in range(ncells):
        fill[c] = start[c]
    for i in range(n):
        c = cell[i]
        a = fill[c]
        fill[c] = a + 1
        order[a] = i
        xs[a] = pos[i, 0]
        ys[a] = pos[i, 1]


@nb.njit(cache=True, inline="always")
def _run(a, b0, b1, xs, ys, wrap, box, cut2, cnt):
    """Count the pairs within the cutoff of slot a with the slots [b0, b1), for both disks
    (a's own count is returned, to be added once)."""
    xa = xs[a]
    ya = ys[a]
    ca = 0
    for b in range(b0, b1):
        ddx = xa - xs[b]
        ddy = ya - ys[b]
        if wrap:
            ddx -= box * round(ddx / box)
            ddy -= box * round(ddy / box)
        # counted without a branch: whether a pair is within the cutoff is a coin toss
        hit = np.int64(ddx * ddx + ddy * ddy < cut2)
        ca += hit
        cnt[b] += hit
    return ca


@nb.njit(cache=True, _nrt=False)
def _count_on_grid(pos, gx, gy, periodic, box, cutoff, out, iscr, fscr):
    """Neighbour counts of disks already assigned to cells ``iscr[:N]`` of a gx x gy grid
    (at most N cells) whose cells are at least ``cutoff`` wide (periodic: wrapped, and
    gx = gy = 1 or both >= 3); the rest of ``iscr``, ``fscr`` (:func:`new_scratch`) is
    scratch."""
    n = pos.shape[0]
    ncells = gx * gy
    cell = iscr[:n]
    order = iscr[n : 2 * n]
    cnt = iscr[2 * n : 3 * n]
    start = iscr[3 * n : 3 * n + ncells + 1]
    fill = iscr[3 * n + ncells + 1 : 3 * n + 2 * ncells + 1]
    xs = fscr[:n]
    ys = fscr[n : 2 * n]
    _sort_into_cells(cell, ncells, pos, order, xs, ys, start, fill)
    for a in range(n):
        cnt[a] = 0
    cut2 = cutoff * cutoff
    # Periodic: two disks in one cell, or in neighbouring cells that do not straddle an edge,
    # are less than 2 box / g <= box / 2 apart (g >= 4) in each coordinate, where the nearest
    # image is the pair itself (round(d / box) = 0): the wrap is only computed where it can
    # matter, and gives the same bits where it is skipped.
    near = periodic and (gx == 1 or gx == 3)
    # Slot by slot (the disks sorted by cell), each pair once: the rest of the slot's own cell
    # and the cell E are one run of slots, the cells NW, N, NE another (off the grid's edges),
    # so a disk costs two loops, not five of about one disk each.
    c = 0
    for a in range(n):
        while start[c + 1] <= a:
            c += 1
        cy = c // gx
        cx = c - gx * cy
        if not near and 0 < cx < gx - 1 and cy < gy - 1:
            ca = _run(a, a + 1, start[c + 2], xs, ys, False, box, cut2, cnt)
            ca += _run(a, start[c + gx - 1], start[c + gx + 2], xs, ys, False, box, cut2, cnt)
            cnt[a] += ca
            continue
        ca = _run(a, a + 1, start[c + 1], xs, ys, near, box, cut2, cnt)
        if not (periodic and gx == 1):
            # half of the eight neighbours: (+1, 0), (-1, +1), (0, +1), (+1, +1)
            for k in range(4):
                if k == 0:
                    nx = cx + 1
                    ny = cy
                else:
                    nx = cx + k - 2
                    ny = cy + 1
                wrap = near
                if periodic:
                    if nx >= gx:
                        nx -= gx
                        wrap = True
                    elif nx < 0:
                        nx += gx
                        wrap = True
                    if ny >= gy:
                        ny -= gy
                        wrap = True
                elif nx < 0 or nx >= gx or ny >= gy:
                    continue
                c2 = nx + gx * ny
                ca += _run(a, start[c2], start[c2 + 1], xs, ys, wrap, box, cut2, cnt)
        cnt[a] += ca
    for a in range(n):
        out[order[a]] = cnt[a]


@nb.njit(cache=True, _nrt=False)
def count_at_least(counts, k):
    """How many entries of ``counts`` are at least ``k``."""
    total = 0
    for c in counts:
        total += c >= k
    return total


@nb.njit(cache=True)
def neighbour_counts(pos, cutoff, periodic, box, out):
    """Number of other disk centres within ``cutoff`` of each disk, written to ``out`` (N,).

    Periodic: positions in [0, box)^2, distances to the nearest image. Circle: within
    [-box, box]^2.
    """
    iscr, fscr = new_scratch(pos.shape[0])
    neighbour_counts_into(pos, cutoff, periodic, box, out, iscr, fscr)


@nb.njit(cache=True, _nrt=False)
def neighbour_counts_into(pos, cutoff, periodic, box, out, iscr, fscr):
    """:func:`neighbour_counts` with the scratch arrays of :func:`new_scratch` (nothing is
    allocated: the event loop takes a run's series points with it)."""
    n = pos.shape[0]
    if periodic:
        side = box
        go = 0.0
    else:
        side = 2.0 * box
        go = -box
    g = max(1, int(side / cutoff))
    # no more cells than disks: wider cells still find every pair within the cutoff, and a
    # dilute gas would otherwise spend its time on empty cells
    g = min(g, max(1, int(math.sqrt(n))))
    if periodic and g < 3:
        g = 1
    gw = side / g
    for i in range(n):
        cx = min(max(int((pos[i, 0] - go) / gw), 0), g - 1)
        cy = min(max(int((pos[i, 1] - go) / gw), 0), g - 1)
        iscr[i] = cx + g * cy
    _count_on_grid(pos, g, g, periodic, box, cutoff, out, iscr, fscr)


@nb.njit(cache=True)
def neighbour_counts_box(pos, cutoff, w, h, out):
    """:func:`neighbour_counts` in the box [0, W] x [0, H] (no wrap: a cluster across a
    periodic edge counts as two), on a grid of the box's own shape."""
    iscr, fscr = new_scratch(pos.shape[0])
    neighbour_counts_box_into(pos, cutoff, w, h, out, iscr, fscr)


@nb.njit(cache=True, _nrt=False)
def neighbour_counts_box_into(pos, cutoff, w, h, out, iscr, fscr):
    """:func:`neighbour_counts_box` with the scratch arrays of :func:`new_scratch`."""
    n = pos.shape[0]
    gx = max(1, int(w / cutoff))
    gy = max(1, int(h / cutoff))
    if gx * gy > n:  # no more cells than disks, as in neighbour_counts
        f = math.sqrt(n / (gx * gy))
        gx = max(1, int(gx * f))
        gy = max(1, int(gy * f))
        # a long thin box can keep more than n after rounding up to one cell across: the
        # long side gives way (wider cells find the same pairs)
        gx = min(gx, n)
        gy = min(gy, max(1, n // gx))
    wx = w / gx
    wy = h / gy
    for i in range(n):
        cx = min(max(int(pos[i, 0] / wx), 0), gx - 1)
        cy = min(max(int(pos[i, 1] / wy), 0), gy - 1)
        iscr[i] = cx + gx * cy
    _count_on_grid(pos, gx, gy, False, 0.0, cutoff, out, iscr, fscr)
