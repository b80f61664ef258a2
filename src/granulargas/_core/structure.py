"""Local structure: neighbour counts, for detecting clusters."""

import numba as nb
import numpy as np


@nb.njit(cache=True)
def neighbour_counts(pos, cutoff, periodic, box, out):
    """Number of other disk centres within ``cutoff`` of each disk, written to ``out`` (N,).

    Periodic: positions in [0, box)^2. Circle: within [-box, box]^2.
    """
    n = pos.shape[0]
    if periodic:
        side = box
        go = 0.0
    else:
        side = 2.0 * box
        go = -box
    g = max(1, int(side / cutoff))
    if periodic and g < 3:
        g = 1
    gw = side / g
    head = np.full(g * g, -1, dtype=np.int64)
    nxt = np.full(n, -1, dtype=np.int64)
    for i in range(n):
        cx = min(max(int((pos[i, 0] - go) / gw), 0), g - 1)
        cy = min(max(int((pos[i, 1] - go) / gw), 0), g - 1)
        c = cx + g * cy
        nxt[i] = head[c]
        head[c] = i
        out[i] = 0
    cut2 = cutoff * cutoff
    span = 1 if g > 1 else 0
    for i in range(n):
        cx = min(max(int((pos[i, 0] - go) / gw), 0), g - 1)
        cy = min(max(int((pos[i, 1] - go) / gw), 0), g - 1)
        for dy in range(-span, span + 1):
            for dx in range(-span, span + 1):
                nx = cx + dx
                ny = cy + dy
                if periodic:
                    nx %= g
                    ny %= g
                elif nx < 0 or ny < 0 or nx >= g or ny >= g:
                    continue
                j = head[nx + g * ny]
                while j >= 0:
                    if j != i:
                        ddx = pos[i, 0] - pos[j, 0]
                        ddy = pos[i, 1] - pos[j, 1]
                        if periodic:
                            ddx -= box * round(ddx / box)
                            ddy -= box * round(ddy / box)
                        if ddx * ddx + ddy * ddy < cut2:
                            out[i] += 1
                    j = nxt[j]


@nb.njit(cache=True)
def neighbour_counts_box(pos, cutoff, w, h, out):
    """:func:`neighbour_counts` in the box [0, W] x [0, H] (no wrap: a cluster across a
    periodic edge counts as two), on a grid of the box's own shape."""
    n = pos.shape[0]
    gx = max(1, int(w / cutoff))
    gy = max(1, int(h / cutoff))
    wx = w / gx
    wy = h / gy
    head = np.full(gx * gy, -1, dtype=np.int64)
    nxt = np.full(n, -1, dtype=np.int64)
    for i in range(n):
        cx = min(max(int(pos[i, 0] / wx), 0), gx - 1)
        cy = min(max(int(pos[i, 1] / wy), 0), gy - 1)
        c = cx + gx * cy
        nxt[i] = head[c]
        head[c] = i
        out[i] = 0
    cut2 = cutoff * cutoff
    for i in range(n):
        cx = min(max(int(pos[i, 0] / wx), 0), gx - 1)
        cy = min(max(int(pos[i, 1] / wy), 0), gy - 1)
        for dy in range(-1, 2):
            for dx in range(-1, 2):
                nx = cx + dx
                ny = cy + dy
                if nx < 0 or ny < 0 or nx >= gx or ny >= gy:
                    continue
                j = head[nx + gx * ny]
                while j >= 0:
                    if j != i:
                        ddx = pos[i, 0] - pos[j, 0]
                        ddy = pos[i, 1] - pos[j, 1]
                        if ddx * ddx + ddy * ddy < cut2:
                            out[i] += 1
                    j = nxt[j]
