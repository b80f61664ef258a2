"""Kinetic-theory results for hard disks that the simulations are checked against.

Conventions of the project: m = k_B = 1, disk radius r (diameter sigma = 2 r), T the
temperature per degree of freedom (kinetic energy per disk in 2D), the collision rate omega =
collisions per disk per unit time = 2 C / (N t). The Enskog collision rate is
:func:`granulargas.api.engine.enskog_collision_rate` (the engine uses it for its time scales),
the white-noise-driven Sonine coefficient :func:`granulargas.api.meanfield.hard_disk_sonine_a2`
(the mean-field model uses it).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "barometric_profile",
    "haff_temperature",
    "haff_time",
    "hcs_sonine_a2",
    "henderson_chi",
    "henderson_compressibility",
    "henderson_pressure_slope",
]


def henderson_chi(phi: float) -> float:
    """Henderson's contact value of the pair correlation of hard disks, (1 - 7 phi/16)/(1 - phi)^2.

    D. Henderson, Mol. Phys. 30, 971 (1975); within ~0.5 % of simulations for phi <= 0.5.
    """
    return (1.0 - 7.0 * phi / 16.0) / (1.0 - phi) ** 2


def henderson_compressibility(phi: float) -> float:
    """Henderson's equation of state of hard disks, Z = P A / (N T) = (1 + phi^2 / 8)/(1 - phi)^2.

    Equal to 1 + 2 phi chi(phi) with :func:`henderson_chi`.
    """
    return (1.0 + phi * phi / 8.0) / (1.0 - phi) ** 2


def hcs_sonine_a2(eta: float, d: int = 2) -> float:
    """First-Sonine a2 of the homogeneous cooling state of inelastic hard spheres in d dims.

    a2 = 16 (1 - eta)(1 - 2 eta^2) / (9 + 24 d - eta (41 - 8 d) + 30 (1 - eta) eta^2)
    (T. P. C. van Noije and M. H. Ernst, Granular Matter 1, 57 (1998)), with
    a2 = <v^4> / (2 <v^2>^2) - 1 in 2D.
    """
    a = eta
    return 16.0 * (1 - a) * (1 - 2 * a * a) / (9 + 24 * d - a * (41 - 8 * d) + 30 * (1 - a) * a * a)


def haff_time(eta: float, omega0: float, a2: float = 0.0) -> float:
    """Haff's time t0 of a freely cooling gas: T(t) = T0 / (1 + t / t0)^2.

    Each pair collision removes (1 - eta^2) T (1 + 3 a2 / 16) on average (the loss is weighted
    by the collision flux; the Sonine factor is that of the first Sonine approximation), and
    N omega / 2 collisions happen per unit time with omega proportional to sqrt(T), so
    dT/dt = -(1 - eta^2)(1 + 3 a2 / 16) omega T / 2 and 1 / t0 = (1 - eta^2)(1 + 3 a2/16) omega0/4.
    P. K. Haff, J. Fluid Mech. 134, 401 (1983).

    Parameters
    ----------
    eta : float
        Coefficient of restitution, < 1.
    omega0 : float
        Collision rate per disk at the initial temperature T0.
    a2 : float
        Sonine coefficient of the cooling state (:func:`hcs_sonine_a2`).
    """
    return 4.0 / ((1.0 - eta * eta) * (1.0 + 3.0 * a2 / 16.0) * omega0)


def haff_temperature(t, t0: float, temperature0: float = 1.0):
    """Haff's law T(t) = T0 / (1 + t / t0)^2 (works on arrays)."""
    return temperature0 / (1.0 + t / t0) ** 2


def henderson_pressure_slope(phi):
    """d(n Z)/dn of Henderson's equation of state: Z + phi dZ/dphi (works on arrays).

    The hydrostatic balance dp/dz = -n m g with p = n T Z gives d ln n / dz = -m g / (T times
    this), so it sets the local decay length of a hard-disk gas in a field.
    """
    phi = np.asarray(phi, dtype=float)
    z = (1.0 + phi * phi / 8.0) / (1.0 - phi) ** 2
    dz = (phi / 4.0 * (1.0 - phi) + 2.0 * (1.0 + phi * phi / 8.0)) / (1.0 - phi) ** 3
    return z + phi * dz


def barometric_profile(z, n_per_length: float, g: float, temperature: float, radius: float = 1.0):
    """Number density n(z) of hard disks (m = 1) in equilibrium at ``temperature`` in a field g.

    Local density approximation with Henderson's equation of state:
    d ln n / dz = -g / (T d(nZ)/dn), normalised to ``n_per_length`` = integral of n dz (disks
    per unit length across the field) over the range of ``z`` (an increasing grid, e.g. the
    centres' range [r, H - r], fine enough for the trapezoidal rule). In the dilute limit
    this is the barometric n(z) ~ exp(-g z / T).

    Parameters
    ----------
    z : (K,) ndarray
        Heights, increasing.
    n_per_length : float
    g : float
        Magnitude of gravity (> 0), along -z.
    temperature : float
    radius : float
        Disk radius (phi = pi r^2 n).
    """
    z = np.asarray(z, dtype=float)

    def profile(n0: float) -> np.ndarray:
        # d ln n / dz, integrated with RK4 on the given grid
        def slope(ln_n):
            phi = math.pi * radius**2 * math.exp(ln_n)
            # henderson_pressure_slope(phi), in scalar arithmetic (called ~10^5 times)
            q = 1.0 - phi
            zed = (1.0 + phi * phi / 8.0) / (q * q)
            dzed = (phi / 4.0 * q + 2.0 * (1.0 + phi * phi / 8.0)) / (q * q * q)
            return -g / (temperature * (zed + phi * dzed))

        out = np.empty_like(z)
        y = math.log(n0)
        out[0] = y
        for k in range(1, z.size):
            h = z[k] - z[k - 1]
            k1 = slope(y)
            k2 = slope(y + 0.5 * h * k1)
            k3 = slope(y + 0.5 * h * k2)
            k4 = slope(y + h * k3)
            y += h * (k1 + 2 * k2 + 2 * k3 + k4) / 6.0
            out[k] = y
        return np.exp(out)

    def total(n0: float) -> float:
        p = profile(n0)
        return float(np.sum(0.5 * (p[1:] + p[:-1]) * np.diff(z)))

    lo, hi = 1e-300, 0.9 / (math.pi * radius**2)  # the bottom density is below close packing
    if total(hi) < n_per_length:
        raise ValueError("n_per_length does not fit below close packing at the bottom")
    lo = n_per_length / (z[-1] - z[0]) * 1e-6
    for _ in range(60):  # n0 to 2^-60 on the log scale
        mid = math.sqrt(lo * hi)
        if total(mid) < n_per_length:
            lo = mid
        else:
            hi = mid
    return profile(math.sqrt(lo * hi))
