"""Non-overlapping initial positions: random sequential addition, then a jittered lattice.

The acceptance grid has cells of width sqrt(2) r, so that one cell holds at most one disk centre
and a trial position is checked against the 5 x 5 block of cells around it in O(1).
"""

import math

import numba as nb
import numpy as np


@nb.njit(cache=True)
def _fits(x, y, pos, grid, g, gw, go, periodic, box, diam2):
    gx = int((x - go) / gw)
    gy = int((y - go) / gw)
    for dy in range(-2, 3):
        for dx in range(-2, 3):
            cx = gx + dx
            cy = gy + dy
            if periodic:
                cx %= g
                cy %= g
            elif cx < 0 or cy < 0 or cx >= g or cy >= g:
                continue
            k = grid[cx + g * cy]
            if k >= 0:
                ddx = x - pos[k, 0]
                ddy = y - pos[k, 1]
                if periodic:
                    ddx -= box * round(ddx / box)
                    ddy -= box * round(ddy / box)
                if ddx * ddx + ddy * ddy < diam2:
                    return False
    return True


@nb.njit(cache=True)
def random_sequential(n, radius, periodic, box, max_attempts, rng, pos):
    """Place up to n disks uniformly at random without overlap; return how many were placed.

    Periodic: positions in [0, box)^2. Circle: centres within box - radius of the origin.
    A small relative margin keeps initial gaps above round-off.
    """
    diam2 = (2.0 * radius * (1.0 + 1e-9)) ** 2
    if periodic:
        side = box
        go = 0.0
    else:
        side = 2.0 * box
        go = -box
    # ceil: cells no wider than sqrt(2) r, so two non-overlapping centres never share one
    g = max(1, math.ceil(side / (math.sqrt(2.0) * radius)))
    if periodic and g < 5:
        g = 5  # the 5 x 5 neighbourhood must not wrap onto itself
    gw = side / g
    grid = np.full(g * g, -1, dtype=np.int64)
    rw = box - radius * (1.0 + 1e-9)
    placed = 0
    attempts = 0
    while placed < n and attempts < max_attempts:
        attempts += 1
        if periodic:
            x = rng.random() * box
            y = rng.random() * box
        else:
            x = (2.0 * rng.random() - 1.0) * rw
            y = (2.0 * rng.random() - 1.0) * rw
            if x * x + y * y > rw * rw:
                continue
        if _fits(x, y, pos, grid, g, gw, go, periodic, box, diam2):
            pos[placed, 0] = x
            pos[placed, 1] = y
            gx = min(int((x - go) / gw), g - 1)
            gy = min(int((y - go) / gw), g - 1)
            grid[gx + g * gy] = placed
            placed += 1
    return placed


@nb.njit(cache=True)
def min_gap(pos, radius, periodic, box):
    """Smallest surface-to-surface distance between any two disks (O(N) with a cell grid)."""
    n = pos.shape[0]
    if periodic:
        side = box
        go = 0.0
    else:
        side = 2.0 * box
        go = -box
    g = max(1, int(side / (2.0 * radius)))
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
    best = np.inf
    for c in range(g * g):
        cx = c % g
        cy = c // g
        i = head[c]
        while i >= 0:
            for dy in range(-1, 2):
                for dx in range(-1, 2):
                    nx = cx + dx
                    ny = cy + dy
                    if periodic:
                        nx %= g
                        ny %= g
                    elif nx < 0 or ny < 0 or nx >= g or ny >= g:
                        continue
                    j = head[nx + g * ny]
                    while j >= 0:
                        if j > i:
                            ddx = pos[i, 0] - pos[j, 0]
                            ddy = pos[i, 1] - pos[j, 1]
                            if periodic:
                                ddx -= box * round(ddx / box)
                                ddy -= box * round(ddy / box)
                            d = math.sqrt(ddx * ddx + ddy * ddy) - 2.0 * radius
                            if d < best:
                                best = d
                        j = nxt[j]
                    if g == 1:
                        break
                if g == 1:
                    break
            i = nxt[i]
    return best


@nb.njit(cache=True)
def _fits_box(x, y, pos, grid, gx_n, gy_n, gwx, gwy, perx, pery, w, h, diam2):
    gx = int(x / gwx)
    gy = int(y / gwy)
    for dy in range(-2, 3):
        for dx in range(-2, 3):
            cx = gx + dx
            cy = gy + dy
            if perx:
                cx %= gx_n
            elif cx < 0 or cx >= gx_n:
                continue
            if pery:
                cy %= gy_n
            elif cy < 0 or cy >= gy_n:
                continue
            k = grid[cx + gx_n * cy]
            if k >= 0:
                ddx = x - pos[k, 0]
                ddy = y - pos[k, 1]
                if perx:
                    ddx -= w * round(ddx / w)
                if pery:
                    ddy -= h * round(ddy / h)
                if ddx * ddx + ddy * ddy < diam2:
                    return False
    return True


@nb.njit(cache=True)
def random_sequential_box(n, radius, w, h, perx, pery, max_attempts, rng, pos):
    """:func:`random_sequential` in the box [0, W] x [0, H]: on a periodic axis anywhere in
    [0, extent), on an axis with walls within [r, extent - r]; returns how many were placed."""
    diam2 = (2.0 * radius * (1.0 + 1e-9)) ** 2
    cw = math.sqrt(2.0) * radius
    gx_n = max(1, math.ceil(w / cw))
    gy_n = max(1, math.ceil(h / cw))
    if perx and gx_n < 5:
        gx_n = 5
    if pery and gy_n < 5:
        gy_n = 5
    gwx = w / gx_n
    gwy = h / gy_n
    grid = np.full(gx_n * gy_n, -1, dtype=np.int64)
    m = radius * (1.0 + 1e-9)
    placed = 0
    attempts = 0
    while placed < n and attempts < max_attempts:
        attempts += 1
        x = rng.random() * w if perx else m + rng.random() * (w - 2.0 * m)
        y = rng.random() * h if pery else m + rng.random() * (h - 2.0 * m)
        if _fits_box(x, y, pos, grid, gx_n, gy_n, gwx, gwy, perx, pery, w, h, diam2):
            pos[placed, 0] = x
            pos[placed, 1] = y
            cx = min(int(x / gwx), gx_n - 1)
            cy = min(int(y / gwy), gy_n - 1)
            grid[cx + gx_n * cy] = placed
            placed += 1
    return placed


@nb.njit(cache=True)
def min_gap_box(pos, radius, w, h, perx, pery):
    """Smallest surface gap between two disks in the box (all pairs: O(N^2), for checks)."""
    n = pos.shape[0]
    best = np.inf
    for i in range(n):
        for j in range(i + 1, n):
            ddx = pos[i, 0] - pos[j, 0]
            ddy = pos[i, 1] - pos[j, 1]
            if perx:
                ddx -= w * round(ddx / w)
            if pery:
                ddy -= h * round(ddy / h)
            d = math.sqrt(ddx * ddx + ddy * ddy) - 2.0 * radius
            if d < best:
                best = d
    return best


@nb.njit(cache=True)
def random_sequential_radii(radii, periodic, box, max_attempts, rng, pos):
    """Random sequential addition of disks of the given radii, in the given order.

    The caller orders the disks largest first: the big ones find room while the box is empty,
    the small ones fill the gaps. Acceptance uses a grid of cells at least one largest
    diameter wide with linked lists, so that a trial is checked against the 3 x 3 cells around
    it. Returns how many disks were placed (the first ``placed`` rows of ``pos``).
    """
    n = radii.shape[0]
    rmax = 0.0
    for i in range(n):
        rmax = max(rmax, radii[i])
    if periodic:
        side = box
        go = 0.0
    else:
        side = 2.0 * box
        go = -box
    g = max(1, int(side / (2.0 * rmax * (1.0 + 1e-9))))
    if periodic and g < 3:
        g = 1
    gw = side / g
    head = np.full(g * g, -1, dtype=np.int64)
    nxt = np.full(n, -1, dtype=np.int64)
    placed = 0
    attempts = 0
    while placed < n and attempts < max_attempts:
        attempts += 1
        r = radii[placed]
        rw = box - r * (1.0 + 1e-9)
        if periodic:
            x = rng.random() * box
            y = rng.random() * box
        else:
            x = (2.0 * rng.random() - 1.0) * rw
            y = (2.0 * rng.random() - 1.0) * rw
            if x * x + y * y > rw * rw:
                continue
        gx = min(max(int((x - go) / gw), 0), g - 1)
        gy = min(max(int((y - go) / gw), 0), g - 1)
        ok = True
        for dy in range(-1, 2):
            for dx in range(-1, 2):
                cx = gx + dx
                cy = gy + dy
                if periodic:
                    cx %= g
                    cy %= g
                elif cx < 0 or cy < 0 or cx >= g or cy >= g:
                    continue
                k = head[cx + g * cy]
                while k >= 0 and ok:
                    ddx = x - pos[k, 0]
                    ddy = y - pos[k, 1]
                    if periodic:
                        ddx -= box * round(ddx / box)
                        ddy -= box * round(ddy / box)
                    sig = (r + radii[k]) * (1.0 + 1e-9)
                    if ddx * ddx + ddy * ddy < sig * sig:
                        ok = False
                    k = nxt[k]
                if g == 1:
                    break
            if g == 1:
                break
        if ok:
            pos[placed, 0] = x
            pos[placed, 1] = y
            c = gx + g * gy
            nxt[placed] = head[c]
            head[c] = placed
            placed += 1
    return placed


@nb.njit(cache=True)
def min_gap_radii(pos, radii, periodic, box):
    """Smallest surface-to-surface distance between two disks of the given radii (cell grid)."""
    n = pos.shape[0]
    rmax = 0.0
    for i in range(n):
        rmax = max(rmax, radii[i])
    if periodic:
        side = box
        go = 0.0
    else:
        side = 2.0 * box
        go = -box
    g = max(1, int(side / (2.0 * rmax)))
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
    best = np.inf
    for c in range(g * g):
        cx = c % g
        cy = c // g
        i = head[c]
        while i >= 0:
            for dy in range(-1, 2):
                for dx in range(-1, 2):
                    nx = cx + dx
                    ny = cy + dy
                    if periodic:
                        nx %= g
                        ny %= g
                    elif nx < 0 or ny < 0 or nx >= g or ny >= g:
                        continue
                    j = head[nx + g * ny]
                    while j >= 0:
                        if j > i:
                            ddx = pos[i, 0] - pos[j, 0]
                            ddy = pos[i, 1] - pos[j, 1]
                            if periodic:
                                ddx -= box * round(ddx / box)
                                ddy -= box * round(ddy / box)
                            d = math.sqrt(ddx * ddx + ddy * ddy) - radii[i] - radii[j]
                            if d < best:
                                best = d
                        j = nxt[j]
                    if g == 1:
                        break
                if g == 1:
                    break
            i = nxt[i]
    return best


@nb.njit(cache=True)
def random_sequential_box_radii(radii, w, h, perx, pery, max_attempts, rng, pos):
    """:func:`random_sequential_radii` in the box [0, W] x [0, H] (disks in the given order,
    the caller puts the largest first): on a periodic axis anywhere in [0, extent), on an axis
    with walls within [r_i, extent - r_i]. Trials are checked against the 3 x 3 cells (at
    least one largest diameter wide; one cell along a periodic axis too short for 3) around
    them. Returns how many disks were placed."""
    n = radii.shape[0]
    rmax = 0.0
    for i in range(n):
        rmax = max(rmax, radii[i])
    gxn = max(1, int(w / (2.0 * rmax * (1.0 + 1e-9))))
    gyn = max(1, int(h / (2.0 * rmax * (1.0 + 1e-9))))
    if gxn < 3:
        gxn = 1
    if gyn < 3:
        gyn = 1
    gwx = w / gxn
    gwy = h / gyn
    sx = 1 if gxn >= 3 else 0
    sy = 1 if gyn >= 3 else 0
    head = np.full(gxn * gyn, -1, dtype=np.int64)
    nxt = np.full(n, -1, dtype=np.int64)
    placed = 0
    attempts = 0
    while placed < n and attempts < max_attempts:
        attempts += 1
        r = radii[placed]
        m = r * (1.0 + 1e-9)
        x = rng.random() * w if perx else m + rng.random() * (w - 2.0 * m)
        y = rng.random() * h if pery else m + rng.random() * (h - 2.0 * m)
        gx = min(max(int(x / gwx), 0), gxn - 1)
        gy = min(max(int(y / gwy), 0), gyn - 1)
        ok = True
        for dy in range(-sy, sy + 1):
            for dx in range(-sx, sx + 1):
                cx = gx + dx
                cy = gy + dy
                if perx:
                    cx %= gxn
                elif cx < 0 or cx >= gxn:
                    continue
                if pery:
                    cy %= gyn
                elif cy < 0 or cy >= gyn:
                    continue
                k = head[cx + gxn * cy]
                while k >= 0 and ok:
                    ddx = x - pos[k, 0]
                    ddy = y - pos[k, 1]
                    if perx:
                        ddx -= w * round(ddx / w)
                    if pery:
                        ddy -= h * round(ddy / h)
                    sig = (r + radii[k]) * (1.0 + 1e-9)
                    if ddx * ddx + ddy * ddy < sig * sig:
                        ok = False
                    k = nxt[k]
        if ok:
            pos[placed, 0] = x
            pos[placed, 1] = y
            c = gx + gxn * gy
            nxt[placed] = head[c]
            head[c] = placed
            placed += 1
    return placed


@nb.njit(cache=True)
def min_gap_box_radii(pos, radii, w, h, perx, pery):
    """:func:`min_gap_box` for disks of the given radii (all pairs: O(N^2), for checks)."""
    n = pos.shape[0]
    best = np.inf
    for i in range(n):
        for j in range(i + 1, n):
            ddx = pos[i, 0] - pos[j, 0]
            ddy = pos[i, 1] - pos[j, 1]
            if perx:
                ddx -= w * round(ddx / w)
            if pery:
                ddy -= h * round(ddy / h)
            d = math.sqrt(ddx * ddx + ddy * ddy) - radii[i] - radii[j]
            if d < best:
                best = d
    return best
