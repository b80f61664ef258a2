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


@nb.njit(cache=True, inline="always")
def _bin_component(v, hist, lo, inv_width, moments):
    k = int(np.floor((v - lo) * inv_width))
    if 0 <= k < hist.shape[0]:
        hist[k] += 1
    else:
        moments[M_OUTSIDE] += 1.0


@nb.njit(cache=True, inline="always")
def add_velocity_sample(vx, vy, hist, lo, inv_width, moments):
    """Add one particle's velocity (already in the frame wanted) to a histogram and power sums."""
    _bin_component(vx, hist, lo, inv_width, moments)
    _bin_component(vy, hist, lo, inv_width, moments)
    vx2 = vx * vx
    vy2 = vy * vy
    v2 = vx2 + vy2
    moments[M_COUNT] += 1.0
    moments[M_VX] += vx
    moments[M_VY] += vy
    moments[M_VX2] += vx2
    moments[M_VY2] += vy2
    moments[M_VX4] += vx2 * vx2
    moments[M_VY4] += vy2 * vy2
    moments[M_V2] += v2
    moments[M_V4] += v2 * v2


@nb.njit(cache=True)
def centre_of_mass_velocity(vel):
    """Mean velocity of all particles, ``vel`` of shape (N, 2)."""
    n = vel.shape[0]
    sx = 0.0
    sy = 0.0
    for i in range(n):
        sx += vel[i, 0]
        sy += vel[i, 1]
    return sx / n, sy / n


@nb.njit(cache=True)
def accumulate_all(vel, hist, lo, inv_width, moments):
    """Add every particle's velocity, taken in the centre-of-mass frame, to the accumulators."""
    cx, cy = centre_of_mass_velocity(vel)
    for i in range(vel.shape[0]):
        add_velocity_sample(vel[i, 0] - cx, vel[i, 1] - cy, hist, lo, inv_width, moments)


@nb.njit(cache=True)
def kinetic_energy_com(vel):
    """Kinetic energy (m = 1) in the centre-of-mass frame."""
    cx, cy = centre_of_mass_velocity(vel)
    e = 0.0
    for i in range(vel.shape[0]):
        dx = vel[i, 0] - cx
        dy = vel[i, 1] - cy
        e += dx * dx + dy * dy
    return 0.5 * e
