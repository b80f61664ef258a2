"""Energy input: uniform-heating kicks and the inward kick at a wall hit."""

import math

import numba as nb
import numpy as np

from granulargas._core import layout as L
from granulargas._core import rng as R


@nb.njit(cache=True, _nrt=False)
def choose_subset(perm, k, rng):
    """Move k distinct random particles to the front of ``perm`` (partial Fisher-Yates, O(k))."""
    n = perm.shape[0]
    for a in range(k):
        # floor(u * (n - a)) has a bias of order n / 2**53: far below any statistical error here.
        b = a + int(rng.random() * (n - a))
        tmp = perm[a]
        perm[a] = perm[b]
        perm[b] = tmp


@nb.njit(cache=True, inline="always")
def _raw_kick(rng, s, own):
    """Two standard normals for one kick and the in-kernel generator's state ``s``: from that
    generator when ``own`` (a constant of each compiled loop), else from ``rng``."""
    if own:
        zx, zy, s = R.normal_pair_t(s)
        return zx, zy, s
    zx = rng.standard_normal()
    zy = rng.standard_normal()
    return zx, zy, s


@nb.njit(cache=True, _nrt=False)
def uniform_kicks(idx, k, t, pf, pi, kick_buf, kick_std, acc, rng, kick_rng):
    """Give the disks ``idx[:k]`` Gaussian kicks that sum to zero momentum, at time t.

    Each disk is first brought to time t (its trajectory changes there). The mean of the k raw
    kicks is subtracted so that the heating never moves the centre of mass; this multiplies the
    per-component kick variance by (1 - 1/k), which the energy bookkeeping accounts for exactly
    because it sums the actual kinetic-energy changes.

    The normals come from the in-kernel generator ``kick_rng`` (:mod:`granulargas._core.rng`,
    a seeded (4,) uint64 state) where it has one, else from ``rng``: through the Generator's
    function pointers two normals cost about 22 ns per disk, most of a kick.
    """
    if kick_rng.shape[0] == R.N_STATE:
        _uniform_kicks(idx, k, t, pf, pi, kick_buf, kick_std, acc, rng, kick_rng, True)
    else:
        _uniform_kicks(idx, k, t, pf, pi, kick_buf, kick_std, acc, rng, kick_rng, False)


@nb.njit(cache=True, inline="always")
def _uniform_kicks(idx, k, t, pf, pi, kick_buf, kick_std, acc, rng, kick_rng, own):
    mx = 0.0
    my = 0.0
    s = R.load(kick_rng) if own else (np.uint64(0), np.uint64(0), np.uint64(0), np.uint64(0))
    for a in range(k):
        zx, zy, s = _raw_kick(rng, s, own)
        kx = kick_std * zx
        ky = kick_std * zy
        kick_buf[a, 0] = kx
        kick_buf[a, 1] = ky
        mx += kx
        my += ky
    if own:
        R.store(kick_rng, s)
    mx /= k
    my /= k
    de = 0.0
    for a in range(k):
        i = idx[a]
        dt = t - pf[i, L.PF_TLOC]
        pf[i, L.PF_X] += pf[i, L.PF_VX] * dt
        pf[i, L.PF_Y] += pf[i, L.PF_VY] * dt
        pf[i, L.PF_TLOC] = t
        vx = pf[i, L.PF_VX]
        vy = pf[i, L.PF_VY]
        nvx = vx + kick_buf[a, 0] - mx
        nvy = vy + kick_buf[a, 1] - my
        de += 0.5 * (nvx * nvx + nvy * nvy - vx * vx - vy * vy)
        acc[L.A_PX] += nvx - vx
        acc[L.A_PY] += nvy - vy
        pf[i, L.PF_VX] = nvx
        pf[i, L.PF_VY] = nvy
        pi[i, L.PI_COUNT] += 1
    acc[L.A_KE] += de
    acc[L.A_INJECTED] += de


@nb.njit(cache=True, inline="always")
def wall_kick_speed(mode, scale, rng):
    """Inward normal speed added at a wall hit: half-normal(scale) (mode 1), fixed (mode 2) or
    exponential of mean scale (mode 3)."""
    if mode == 1:
        return scale * math.fabs(rng.standard_normal())
    if mode == 2:
        return scale
    if mode == 3:
        return scale * rng.standard_exponential()
    return 0.0


@nb.njit(cache=True, _nrt=False)
def uniform_kicks_mix(
    idx, k, t, pf, pi, spec, pcount, kick_buf, kick_std, momentum, acc, rng, kick_rng
):
    """:func:`uniform_kicks` for disks of several masses.

    The raw Gaussian kicks k_a (the same draws, in the same order, as for one species) are
    equal velocity kicks (``momentum`` 0: dv_a = k_a - sum m k / sum m) or equal momentum kicks
    (``momentum`` 1: dv_a = (k_a - mean k) / m_a); both subtract what keeps the total momentum
    unchanged. Counts the kicks per species in the last column of ``pcount``.
    """
    if kick_rng.shape[0] == R.N_STATE:
        _uniform_kicks_mix(
            idx, k, t, pf, pi, spec, pcount, kick_buf, kick_std, momentum, acc, rng, kick_rng, True
        )
    else:
        _uniform_kicks_mix(
            idx, k, t, pf, pi, spec, pcount, kick_buf, kick_std, momentum, acc, rng, kick_rng, False
        )


@nb.njit(cache=True, inline="always")
def _uniform_kicks_mix(
    idx, k, t, pf, pi, spec, pcount, kick_buf, kick_std, momentum, acc, rng, kick_rng, own
):
    S = pcount.shape[0]
    mx = 0.0
    my = 0.0
    msum = 0.0
    s = R.load(kick_rng) if own else (np.uint64(0), np.uint64(0), np.uint64(0), np.uint64(0))
    for a in range(k):
        zx, zy, s = _raw_kick(rng, s, own)
        kx = kick_std * zx
        ky = kick_std * zy
        kick_buf[a, 0] = kx
        kick_buf[a, 1] = ky
        w = 1.0 if momentum == 1 else spec[pi[idx[a], L.PI_SPECIES], L.SP_MASS]
        mx += w * kx
        my += w * ky
        msum += w
    if own:
        R.store(kick_rng, s)
    mx /= msum
    my /= msum
    de = 0.0
    for a in range(k):
        i = idx[a]
        s = pi[i, L.PI_SPECIES]
        m = spec[s, L.SP_MASS]
        dt = t - pf[i, L.PF_TLOC]
        pf[i, L.PF_X] += pf[i, L.PF_VX] * dt
        pf[i, L.PF_Y] += pf[i, L.PF_VY] * dt
        pf[i, L.PF_TLOC] = t
        vx = pf[i, L.PF_VX]
        vy = pf[i, L.PF_VY]
        dvx = kick_buf[a, 0] - mx
        dvy = kick_buf[a, 1] - my
        if momentum == 1:
            dvx /= m
            dvy /= m
        nvx = vx + dvx
        nvy = vy + dvy
        de += 0.5 * m * (nvx * nvx + nvy * nvy - vx * vx - vy * vy)
        acc[L.A_PX] += m * dvx
        acc[L.A_PY] += m * dvy
        pf[i, L.PF_VX] = nvx
        pf[i, L.PF_VY] = nvy
        pi[i, L.PI_COUNT] += 1
        pcount[s, S] += 1
    acc[L.A_KE] += de
    acc[L.A_INJECTED] += de
