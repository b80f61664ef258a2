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
    nbins = hist.shape[0]
    m_count = moments[M_COUNT]
    m_vx = moments[M_VX]
    m_vy = moments[M_VY]
    m_vx2 = moments[M_VX2]
    m_vy2 = moments[M_VY2]
    m_vx4 = moments[M_VX4]
    m_vy4 = moments[M_VY4]
    m_v2 = moments[M_V2]
    m_v4 = moments[M_V4]
    m_out = moments[M_OUTSIDE]
    f_v2 = 0.0
    f_v4 = 0.0
    for i in range(count):
        vx = v[i, 0] - cx
        vy = v[i, 1] - cy
        k = int(np.floor((vx - lo) * inv_width))
        if 0 <= k < nbins:
            hist[k] += 1
        else:
            m_out += 1.0
        k = int(np.floor((vy - lo) * inv_width))
        if 0 <= k < nbins:
            hist[k] += 1
        else:
            m_out += 1.0
        vx2 = vx * vx
        vy2 = vy * vy
        v2 = vx2 + vy2
        m_count += 1.0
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
    moments[M_COUNT] = m_count
    moments[M_VX] = m_vx
    moments[M_VY] = m_vy
    moments[M_VX2] = m_vx2
    moments[M_VY2] = m_vy2
    moments[M_VX4] = m_vx4
    moments[M_VY4] = m_vy4
    moments[M_V2] = m_v2
    moments[M_V4] = m_v4
    moments[M_OUTSIDE] = m_out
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
