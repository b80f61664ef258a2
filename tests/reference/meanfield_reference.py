"""Slow plain-Python reference of the mean-field kernel in ``granulargas._core.meanfield``.

It implements the same event rules, consumes the same random stream in the same order and uses
the same floating-point expressions, so that on a small system it reproduces the compiled kernel
*bit for bit*: velocities, counters, energy sums, histogram, power sums and series. It is written
as one naive loop over events with nothing precomputed beyond what the rules need, and it can
record every event, which the tests use to check each collision against eq. (1) of the paper in
its geometric form.

Arrays are the kernel's: ``istate``/``fstate`` laid out by the ``I_*``/``F_*`` constants,
``series`` by the ``S_*`` constants, ``hist``/``moments`` as in ``granulargas._core.sampling``,
the generator state ``rs`` as in ``granulargas._core.rng``. The generator (xoshiro256++, the
ziggurat for normals) is written out here on Python integers from the published algorithms.
"""

from __future__ import annotations

import math

from granulargas._core import meanfield as k
from granulargas._core import rng as R
from granulargas._core import sampling as s

MASK64 = (1 << 64) - 1


def next_u64(rs):
    """xoshiro256++ (Blackman & Vigna) on the (4,) uint64 array ``rs``, with Python integers."""
    s0, s1, s2, s3 = (int(x) for x in rs)
    a = (s0 + s3) & MASK64
    r = ((((a << 23) | (a >> 41)) & MASK64) + s0) & MASK64
    t = (s1 << 17) & MASK64
    s2 ^= s0
    s3 ^= s1
    s1 ^= s2
    s0 ^= s3
    s2 ^= t
    s3 = ((s3 << 45) | (s3 >> 19)) & MASK64
    rs[0], rs[1], rs[2], rs[3] = s0, s1, s2, s3
    return r


def uniform(rs):
    return (next_u64(rs) >> 11) * 2.0**-53


def normal(rs):
    """Ziggurat normal (Marsaglia & Tsang, NumPy's 256-layer layout; tables of the module)."""
    while True:
        r = next_u64(rs)
        idx = r & 0xFF
        r >>= 8
        neg = r & 1
        rabs = (r >> 1) & ((1 << 52) - 1)
        x = rabs * float(R.ZIG_W[idx])
        if neg:
            x = -x
        if rabs < int(R.ZIG_K[idx]):
            return x
        if idx == 0:
            while True:
                xx = -(1.0 / R.ZIG_R) * math.log1p(-uniform(rs))
                yy = -math.log1p(-uniform(rs))
                if yy + yy > xx * xx:
                    return -(R.ZIG_R + xx) if neg else R.ZIG_R + xx
        elif (float(R.ZIG_F[idx - 1]) - float(R.ZIG_F[idx])) * uniform(rs) + float(
            R.ZIG_F[idx]
        ) < math.exp(-0.5 * x * x):
            return x


BOUND_PAD = 1.0 + 1e-12


def reset_bound(vel, fstate):
    """Centre-of-mass velocity and exact max |v - c|^2, as the kernel's bound reset."""
    n = vel.shape[0]
    cx = 0.0
    cy = 0.0
    for i in range(n):
        cx += float(vel[i, 0])
        cy += float(vel[i, 1])
    cx /= n
    cy /= n
    s2 = 0.0
    for i in range(n):
        dx = float(vel[i, 0]) - cx
        dy = float(vel[i, 1]) - cy
        s2 = max(s2, dx * dx + dy * dy)
    fstate[k.FST_CX] = cx
    fstate[k.FST_CY] = cy
    fstate[k.FST_S2] = s2


def init_state(vel, istate, fstate, next_sample, bound_every):
    """Reference of ``granulargas._core.meanfield.init_state``."""
    px = 0.0
    py = 0.0
    for i in range(vel.shape[0]):
        px += float(vel[i, 0])
        py += float(vel[i, 1])
    fstate[k.FST_PX] = px
    fstate[k.FST_PY] = py
    istate[k.IST_NEXT_SAMPLE] = next_sample
    reset_bound(vel, fstate)
    istate[k.IST_NEXT_BOUND] = istate[k.IST_COLLISIONS] + bound_every


def sample_frame(vel, hist, lo, inv_width, moments):
    """All velocities in the c.o.m. frame into ``hist``/``moments``; returns this frame's sums.

    The kernel sums even and odd rows in separate lanes (``sampling._power_lanes``), each in
    row order, and adds the two lanes at the end; so does this loop, row by row. The frame's
    sums then go into ``moments`` at once.
    """
    n = vel.shape[0]
    c = [[0.0, 0.0], [0.0, 0.0]]  # [lane][component]
    for i in range(n):
        c[i % 2][0] += float(vel[i, 0])
        c[i % 2][1] += float(vel[i, 1])
    cx = (c[0][0] + c[1][0]) / n
    cy = (c[0][1] + c[1][1]) / n
    sums = [[0.0] * 8 for _ in range(2)]  # vx, vy, vx2, vy2, vx4, vy4, v2, v4 per lane
    outside = 0
    for i in range(n):
        vx = float(vel[i, 0]) - cx
        vy = float(vel[i, 1]) - cy
        for comp in (vx, vy):
            b = math.floor((comp - lo) * inv_width)
            if 0 <= b < hist.shape[0]:
                hist[b] += 1
            else:
                outside += 1
        vx2 = vx * vx
        vy2 = vy * vy
        v2 = vx2 + vy2
        lane = sums[i % 2]
        for j, x in enumerate((vx, vy, vx2, vy2, vx2 * vx2, vy2 * vy2, v2, v2 * v2)):
            lane[j] += x
    total = [a + b for a, b in zip(sums[0], sums[1], strict=True)]
    moments[s.M_COUNT] += n
    for j, m in enumerate((s.M_VX, s.M_VY, s.M_VX2, s.M_VY2, s.M_VX4, s.M_VY4, s.M_V2, s.M_V4)):
        moments[m] += total[j]
    moments[s.M_OUTSIDE] += outside
    return total[6], total[7]


def _index(u, scale, n):
    i = int(u * scale)
    return n - 1 if i >= n else i


def _partner(rs, i, n):
    """Second particle uniform over j != i, and the leftover fraction of its uniform."""
    y = uniform(rs) * float(n - 1)
    j = int(y)
    frac = y - j
    if j > n - 2:
        j, frac = n - 2, 0.0
    if j >= i:
        j += 1
    return j, frac


def _candidate(rs, n):
    """A hard-disk candidate (i, j, a) from one 64-bit draw, by exact integer products."""
    x = next_u64(rs)
    i, low = divmod(x * n, 1 << 64)
    j, low = divmod(low * (n - 1), 1 << 64)
    if j >= i:
        j += 1
    return i, j, (low >> 11) * 2.0**-53


def run_reference(
    vel,
    rs,
    max_collisions,
    p_heat,
    kick,
    eta,
    kernel,
    bound_every,
    sample_every,
    istate,
    fstate,
    hist,
    lo,
    inv_width,
    moments,
    series,
    log=None,
):
    """Reference of ``granulargas._core.meanfield.run_events`` (same arguments).

    ``log``, if a list, receives one tuple per event: ``("heat", k, dx, dy)`` or
    ``("collide", i, j, s, candidates_examined)`` with ``s = b / 2r``.
    """
    n = vel.shape[0]
    inv_n = 1.0 / n
    hard = kernel == k.KERNEL_HARD_DISK
    done = 0
    while done < max_collisions:
        x = uniform(rs)
        if x < p_heat:
            # the event uniform picks the particle unless heatings are rare (kernel docstring)
            if p_heat >= k.REUSE_MIN:
                kp = _index(x, n / p_heat, n)
            else:
                kp = _index(uniform(rs), float(n), n)
            dx = kick * normal(rs)
            dy = kick * normal(rs)
            # Energy change in the centre-of-mass frame (see docs/meanfield.md).
            ux = float(vel[kp, 0]) - fstate[k.FST_PX] * inv_n
            uy = float(vel[kp, 1]) - fstate[k.FST_PY] * inv_n
            fstate[k.FST_INJECTED] += ux * dx + uy * dy + 0.5 * (1.0 - inv_n) * (dx * dx + dy * dy)
            vel[kp, 0] += dx
            vel[kp, 1] += dy
            fstate[k.FST_PX] += dx
            fstate[k.FST_PY] += dy
            istate[k.IST_HEATINGS] += 1
            if hard:
                ex = float(vel[kp, 0]) - fstate[k.FST_CX]
                ey = float(vel[kp, 1]) - fstate[k.FST_CY]
                fstate[k.FST_S2] = max(fstate[k.FST_S2], ex * ex + ey * ey)
            if log is not None:
                log.append(("heat", kp, dx, dy))
            continue

        if istate[k.IST_COLLISIONS] == istate[k.IST_NEXT_SAMPLE]:
            frame = istate[k.IST_FRAMES]
            if frame >= series.shape[0]:
                raise IndexError("meanfield: series capacity exceeded")
            f_v2, f_v4 = sample_frame(vel, hist, lo, inv_width, moments)
            series[frame, k.SER_COLLISIONS] = istate[k.IST_COLLISIONS]
            series[frame, k.SER_HEATINGS] = istate[k.IST_HEATINGS]
            series[frame, k.SER_KINETIC_ENERGY] = 0.5 * f_v2
            series[frame, k.SER_SUM_V4] = f_v4
            istate[k.IST_FRAMES] += 1
            istate[k.IST_NEXT_SAMPLE] += sample_every

        examined = 0
        if hard:
            if istate[k.IST_COLLISIONS] >= istate[k.IST_NEXT_BOUND]:
                reset_bound(vel, fstate)
                istate[k.IST_NEXT_BOUND] += bound_every
            bound_sq = 4.0 * fstate[k.FST_S2] * BOUND_PAD  # B^2, B = 2 max |v - c|
            while True:
                i, j, a = _candidate(rs, n)
                gx = float(vel[i, 0]) - float(vel[j, 0])
                gy = float(vel[i, 1]) - float(vel[j, 1])
                g2 = gx * gx + gy * gy
                examined += 1
                if a * a * bound_sq <= g2:  # accept with probability |g| / B
                    break
            frac = uniform(rs)
        else:
            if 1.0 - p_heat >= k.REUSE_MIN:
                i = _index(x - p_heat, n / (1.0 - p_heat), n)
            else:
                i = _index(uniform(rs), float(n), n)
            j, frac = _partner(rs, i, n)
            gx = float(vel[i, 0]) - float(vel[j, 0])
            gy = float(vel[i, 1]) - float(vel[j, 1])
            g2 = gx * gx + gy * gy
            examined = 1
        istate[k.IST_CANDIDATES] += examined

        sin_t = 2.0 * frac - 1.0
        cos2 = 1.0 - sin_t * sin_t
        cs = sin_t * math.sqrt(cos2)
        half = 0.5 * (1.0 + eta)
        ddx = half * (cos2 * gx + cs * gy)
        ddy = half * (cos2 * gy - cs * gx)
        vel[i, 0] -= ddx
        vel[i, 1] -= ddy
        vel[j, 0] += ddx
        vel[j, 1] += ddy
        fstate[k.FST_DISSIPATED] += 0.25 * (1.0 - eta * eta) * g2 * cos2
        istate[k.IST_COLLISIONS] += 1
        if hard:
            for p in (i, j):
                ex = float(vel[p, 0]) - fstate[k.FST_CX]
                ey = float(vel[p, 1]) - fstate[k.FST_CY]
                fstate[k.FST_S2] = max(fstate[k.FST_S2], ex * ex + ey * ey)
        if log is not None:
            log.append(("collide", i, j, sin_t, examined))
        done += 1
