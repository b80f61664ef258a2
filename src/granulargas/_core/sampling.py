"""Velocity-sample accumulators shared by the event-driven engine and the mean-field model.

A velocity histogram is kept in *raw* velocity units on fixed edges ``lo + k / inv_width``, pooled
over the x and y components, together with raw power sums (``moments``). Because nothing is
rescaled while sampling, two accumulators with the same edges merge exactly by addition; the
analysis layer rescales by the sigma measured from the very same power sums.
"""

import numba as nb
import numpy as np

# Layout of the float64 ``moments`` vector.
M_COUNT = 0  # particle samples (each contributes one vx and one vy)
M_VX = 1
M_VY = 2
M_VX2 = 3
M_VY2 = 4
M_VX4 = 5
M_VY4 = 6
M_V2 = 7  # speed squared, |v|^2
M_V4 = 8  # |v|^4
M_OUTSIDE = 9  # components that fell outside the histogram range
N_MOMENTS = 10

MOMENT_NAMES = (
    "count",
    "sum_vx",
    "sum_vy",
    "sum_vx2",
    "sum_vy2",
    "sum_vx4",
    "sum_vy4",
    "sum_v2",
    "sum_v4",
    "outside",
)


def new_moments():
    """Return a zeroed moment vector of length ``N_MOMENTS``."""
    return np.zeros(N_MOMENTS, dtype=np.float64)


@nb.njit(cache=True, _nrt=False)
def accumulate_rows(v, count, cx, cy, hist, lo, inv_width, moments):
    """Add the velocities ``v[:count] - (cx, cy)`` to a histogram and the power sums.

    The power sums are carried in local scalars and written back once: updating ``moments[k]``
    inside the loop, next to ``hist[k] += 1`` stores that the compiler cannot prove to be
    elsewhere in memory, costs 60-100 ns per particle instead of about 4 ns.

    Returns
    -------
    sum_v2, sum_v4 : float
        sum |v - c|^2 and sum |v - c|^4 over these rows alone.
    """
    # The bin test is one unsigned comparison (a negative bin wraps to a huge one), and the
    # sample and outside counts are integers added to their float sums once: adding 1.0 at a
    # time gives the same exact integers, and the loop keeps two more registers for the power
    # sums (measured: 48 -> 39 instructions per particle).
    nbins = np.uint64(hist.shape[0])
    m_vx = moments[M_VX]
    m_vy = moments[M_VY]
    m_vx2 = moments[M_VX2]
    m_vy2 = moments[M_VY2]
    m_vx4 = moments[M_VX4]
    m_vy4 = moments[M_VY4]
    m_v2 = moments[M_V2]
    m_v4 = moments[M_V4]
    outside = 0
    f_v2 = 0.0
    f_v4 = 0.0
    for i in range(count):
        vx = v[i, 0] - cx
        vy = v[i, 1] - cy
        k = np.uint64(np.int64(np.floor((vx - lo) * inv_width)))
        if k < nbins:
            hist[k] += 1
        else:
            outside += 1
        k = np.uint64(np.int64(np.floor((vy - lo) * inv_width)))
        if k < nbins:
            hist[k] += 1
        else:
            outside += 1
        vx2 = vx * vx
        vy2 = vy * vy
        v2 = vx2 + vy2
        m_vx += vx
        m_vy += vy
        m_vx2 += vx2
        m_vy2 += vy2
        m_vx4 += vx2 * vx2
        m_vy4 += vy2 * vy2
        m_v2 += v2
        m_v4 += v2 * v2
        f_v2 += v2
        f_v4 += v2 * v2
    moments[M_COUNT] += max(count, 0)
    moments[M_VX] = m_vx
    moments[M_VY] = m_vy
    moments[M_VX2] = m_vx2
    moments[M_VY2] = m_vy2
    moments[M_VX4] = m_vx4
    moments[M_VY4] = m_vy4
    moments[M_V2] = m_v2
    moments[M_V4] = m_v4
    moments[M_OUTSIDE] += outside
    return f_v2, f_v4


@nb.njit(cache=True, _nrt=False)
def centre_of_mass_velocity(vel):
    """Mean velocity of all particles, ``vel`` of shape (N, 2)."""
    n = vel.shape[0]
    sx = 0.0
    sy = 0.0
    for i in range(n):
        sx += vel[i, 0]
        sy += vel[i, 1]
    return sx / n, sy / n


@nb.njit(cache=True, _nrt=False)
def accumulate_all(vel, hist, lo, inv_width, moments):
    """Add every particle's velocity, in the centre-of-mass frame, to the accumulators.

    Returns the frame's own sum |v - V|^2 and sum |v - V|^4 (see :func:`accumulate_rows`).
    """
    cx, cy = centre_of_mass_velocity(vel)
    return accumulate_rows(vel, vel.shape[0], cx, cy, hist, lo, inv_width, moments)


@nb.njit(cache=True, _nrt=False)
def kinetic_energy_com(vel):
    """Kinetic energy (m = 1) in the centre-of-mass frame."""
    cx, cy = centre_of_mass_velocity(vel)
    e = 0.0
    for i in range(vel.shape[0]):
        dx = vel[i, 0] - cx
        dy = vel[i, 1] - cy
        e += dx * dx + dy * dy
    return 0.5 * e


@nb.njit(cache=True, inline="always")
def _pairwise_block(a, lo, n):
    """NumPy's ``pairwise_sum`` of a block of at most 128: eight interleaved lanes."""
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    r0 = a[lo]
    r1 = a[lo + 1]
    r2 = a[lo + 2]
    r3 = a[lo + 3]
    r4 = a[lo + 4]
    r5 = a[lo + 5]
    r6 = a[lo + 6]
    r7 = a[lo + 7]
    i = 8
    end = n - n % 8
    while i < end:
        r0 += a[lo + i]
        r1 += a[lo + i + 1]
        r2 += a[lo + i + 2]
        r3 += a[lo + i + 3]
        r4 += a[lo + i + 4]
        r5 += a[lo + i + 5]
        r6 += a[lo + i + 6]
        r7 += a[lo + i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@nb.njit(cache=True)
def pairwise_sum(a):
    """Sum of the 1-D array ``a`` in exactly NumPy's order of additions (the ``pairwise_sum``
    of its ``add`` reduction: blocks of at most 128 summed in eight lanes, larger ranges split
    in two halves at a multiple of 8), so that a compiled sum reproduces ``np.sum`` bit for bit.

    The halving is walked with an explicit stack: Numba's cache of a recursive function can
    crash when it is loaded in another process.
    """
    # tasks: (lo, n) to evaluate, or n = -1 to add the two values on top of the value stack
    task_lo = np.empty(256, dtype=np.int64)
    task_n = np.empty(256, dtype=np.int64)
    vals = np.empty(128)
    nt = 1
    nv = 0
    task_lo[0] = 0
    task_n[0] = a.shape[0]
    while nt > 0:
        nt -= 1
        lo = task_lo[nt]
        n = task_n[nt]
        if n < 0:
            nv -= 1
            vals[nv - 1] = vals[nv - 1] + vals[nv]
        elif n <= 128:
            vals[nv] = _pairwise_block(a, lo, n)
            nv += 1
        else:
            n2 = n // 2
            n2 -= n2 % 8
            task_n[nt] = -1
            task_lo[nt + 1] = lo + n2
            task_n[nt + 1] = n - n2
            task_lo[nt + 2] = lo
            task_n[nt + 2] = n2
            nt += 3
    return vals[0]


@nb.njit(cache=True)
def kinetic_energy_numpy_order(vel, scratch):
    """``0.5 * np.sum((vel - vel.mean(axis=0)) ** 2)`` for ``vel`` (N, 2), bit for bit.

    NumPy's ``mean(axis=0)`` of an (N, 2) array adds the rows in order; its ``np.sum`` over the
    2N squares is the pairwise sum of :func:`pairwise_sum`. ``vel`` may be a strided view
    (the engine's rows); ``scratch`` (2N,) holds the squares. A run records this energy at every
    series point, where NumPy's copies and temporaries cost more than the arithmetic.
    """
    n = vel.shape[0]
    cx, cy = centre_of_mass_velocity(vel)
    for i in range(n):
        dx = vel[i, 0] - cx
        dy = vel[i, 1] - cy
        scratch[2 * i] = dx * dx
        scratch[2 * i + 1] = dy * dy
    return 0.5 * pairwise_sum(scratch[: 2 * n])
