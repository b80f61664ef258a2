"""Slow plain-Python reference of the mean-field kernel in ``granulargas._core.meanfield``.

It implements the same event rules, consumes the same random stream in the same order and uses
the same floating-point expressions, so that on a small system it reproduces the compiled kernel
*bit for bit*: velocities, counters, energy sums, histogram, power sums and series. It is written
as one naive loop over events with nothing precomputed beyond what the rules need, and it can
record every event, which the tests use to check each collision against eq. (1) of the paper in
its geometric form.

Arrays are the kernel's: ``istate``/``fstate`` laid out by the ``I_*``/``F_*`` constants,
``series`` by the ``S_*`` constants, ``hist``/``moments`` as in ``granulargas._core.sampling``,
the generator state ``rs`` and the speed classes ``hd``/``hdf`` as in
``granulargas._core.rng``/``granulargas._core.meanfield``. The generator (xoshiro256++, the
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


def below(rs, m):
    """Uniform integer in [0, m): the low bits under the smallest all-ones mask >= m - 1."""
    mask = (1 << (m - 1).bit_length()) - 1
    while True:
        r = next_u64(rs) & mask
        if r < m:
            return r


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


def n_classes(n):
    """K: n 2^(K-1) < 2^62, at most HD_KMAX."""
    return min(k.HD_KMAX, 62 - n.bit_length())


def reset_bound(vel, istate, fstate, hd, hdf):
    """Centre-of-mass velocity r, exact max |v - r|^2 and the speed classes rebuilt from them,
    as the kernel's bound reset (laid out as ``granulargas._core.meanfield.new_classes``)."""
    n = vel.shape[0]
    cx = 0.0
    cy = 0.0
    for i in range(n):
        cx += float(vel[i, 0])
        cy += float(vel[i, 1])
    cx /= n
    cy /= n
    d2 = []
    for i in range(n):
        dx = float(vel[i, 0]) - cx
        dy = float(vel[i, 1]) - cy
        d2.append(dx * dx + dy * dy)
    s2 = max([*d2, 0.0])
    fstate[k.FST_CX] = cx
    fstate[k.FST_CY] = cy
    fstate[k.FST_S2] = s2
    kk = n_classes(n)
    if hd.shape[0] < 3 * n + kk + 1:
        return
    b2 = s2
    for _ in range(kk - 1 - k._HD_HEAD):
        b2 *= 0.25
    fstate[k.FST_BASE2] = b2
    thr = []
    t = b2
    for c in range(kk):
        thr.append(t)
        hdf[c] = t
        hdf[k.HD_KMAX + c] = math.sqrt(t) * BOUND_PAD
        t *= 4.0
    # class: the smallest c with d2 <= b2 4^c; members grouped by class in index order
    cls = [next(c for c in range(kk) if d2[i] <= thr[c] or c == kk - 1) for i in range(n)]
    members = sorted(range(n), key=lambda i: (cls[i], i))
    for p, i in enumerate(members):
        hd[2 * n + p] = i
        hd[n + i] = p
        hd[i] = cls[i]
    for c in range(kk + 1):
        hd[3 * n + c] = sum(1 for x in cls if x < c)
    istate[k.IST_TOP] = max(cls)
    istate[k.IST_WEIGHT] = sum(1 << c for c in cls)


def reclass(p, e2, n, hd, hdf, istate):
    """Move particle p into the class of e2 = |v_p - r|^2 by the kernel's swaps; False if e2
    is above the top class (nothing moved)."""
    kk = n_classes(n)
    thr = [float(hdf[c]) for c in range(kk)]
    if e2 > thr[kk - 1]:
        return False
    b = next(c for c in range(kk) if e2 <= thr[c])
    a = int(hd[p])
    if a == b:
        return True
    istate[k.IST_WEIGHT] += (1 << b) - (1 << a)
    st = 3 * n
    pp = int(hd[n + p])
    step = 1 if b > a else -1
    for c in range(a, b, step):
        # up: swap into the last slot of class c, which becomes the first of c + 1;
        # down: into the first slot of class c, which becomes the last of c - 1
        slot = int(hd[st + c + 1]) - 1 if step == 1 else int(hd[st + c])
        q = int(hd[2 * n + slot])
        hd[2 * n + pp] = q
        hd[n + q] = pp
        pp = slot
        if step == 1:
            hd[st + c + 1] = slot
        else:
            hd[st + c] = slot + 1
    hd[2 * n + pp] = p
    hd[n + p] = pp
    hd[p] = b
    istate[k.IST_TOP] = max(int(istate[k.IST_TOP]), b)
    return True


def init_state(vel, istate, fstate, next_sample, bound_every, hd, hdf):
    """Reference of ``granulargas._core.meanfield.init_state``."""
    px = 0.0
    py = 0.0
    for i in range(vel.shape[0]):
        px += float(vel[i, 0])
        py += float(vel[i, 1])
    fstate[k.FST_PX] = px
    fstate[k.FST_PY] = py
    istate[k.IST_NEXT_SAMPLE] = next_sample
    reset_bound(vel, istate, fstate, hd, hdf)
    istate[k.IST_NEXT_BOUND] = istate[k.IST_COLLISIONS] + bound_every


def sample_frame(vel, hist, lo, inv_width, moments):
    """All velocities in the c.o.m. frame into ``hist``/``moments``; returns this frame's sums."""
    n = vel.shape[0]
    cx = 0.0
    cy = 0.0
    for i in range(n):
        cx += float(vel[i, 0])
        cy += float(vel[i, 1])
    cx /= n
    cy /= n
    f_v2 = 0.0
    f_v4 = 0.0
    for i in range(n):
        vx = float(vel[i, 0]) - cx
        vy = float(vel[i, 1]) - cy
        for comp in (vx, vy):
            b = math.floor((comp - lo) * inv_width)
            if 0 <= b < hist.shape[0]:
                hist[b] += 1
            else:
                moments[s.M_OUTSIDE] += 1.0
        vx2 = vx * vx
        vy2 = vy * vy
        v2 = vx2 + vy2
        moments[s.M_COUNT] += 1.0
        moments[s.M_VX] += vx
        moments[s.M_VY] += vy
        moments[s.M_VX2] += vx2
        moments[s.M_VY2] += vy2
        moments[s.M_VX4] += vx2 * vx2
        moments[s.M_VY4] += vy2 * vy2
        moments[s.M_V2] += v2
        moments[s.M_V4] += v2 * v2
        f_v2 += v2
        f_v4 += v2 * v2
    return f_v2, f_v4


def _index(u, scale, n):
    i = int(u * scale)
    return n - 1 if i >= n else i


def _index_and_fraction(u, scale, n):
    y = u * scale
    i = int(y)
    if i >= n:
        return n - 1, 0.0
    return i, y - i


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


def _rebuild_if(ok, vel, istate, fstate, hd, hdf):
    if not ok:  # a speed above the top class: the classes are rebuilt at once
        reset_bound(vel, istate, fstate, hd, hdf)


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
    hd,
    hdf,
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
                ok = reclass(kp, ex * ex + ey * ey, n, hd, hdf, istate)
                _rebuild_if(ok, vel, istate, fstate, hd, hdf)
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
                reset_bound(vel, istate, fstate, hd, hdf)
                istate[k.IST_NEXT_BOUND] += bound_every
            kk = n_classes(n)
            counts = [int(hd[3 * n + c + 1] - hd[3 * n + c]) for c in range(kk)]
            while True:
                # i with probability U_i / sum U: t uniform on [0, W), W = sum_c n_c 2^c,
                # read off from the top class down
                t = below(rs, int(istate[k.IST_WEIGHT]))
                c = int(istate[k.IST_TOP])
                while t >= counts[c] << c:
                    t -= counts[c] << c
                    c -= 1
                i = int(hd[2 * n + int(hd[3 * n + c]) + (t >> c)])
                j, frac = _partner(rs, i, n)
                gx = float(vel[i, 0]) - float(vel[j, 0])
                gy = float(vel[i, 1]) - float(vel[j, 1])
                g2 = gx * gx + gy * gy
                examined += 1
                u = float(hdf[k.HD_KMAX + c]) + float(hdf[k.HD_KMAX + int(hd[j])])
                f = uniform(rs)
                if f * f * (u * u) <= g2:  # accept with probability |g| / (U_i + U_j)
                    break
        else:
            if 1.0 - p_heat >= k.REUSE_MIN:
                i, _ = _index_and_fraction(x - p_heat, n / (1.0 - p_heat), n)
            else:
                i, _ = _index_and_fraction(uniform(rs), float(n), n)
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
            ok = True
            for p in (i, j):
                if ok:
                    ex = float(vel[p, 0]) - fstate[k.FST_CX]
                    ey = float(vel[p, 1]) - fstate[k.FST_CY]
                    ok = reclass(p, ex * ex + ey * ey, n, hd, hdf, istate)
            _rebuild_if(ok, vel, istate, fstate, hd, hdf)
        if log is not None:
            log.append(("collide", i, j, sin_t, examined))
        done += 1
    if hard:
        fstate[k.FST_S2] = hdf[int(istate[k.IST_TOP])]
