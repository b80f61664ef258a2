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
    "garzo_dufty_temperature_ratio",
    "haff_temperature",
    "haff_time",
    "hcs_sonine_a2",
    "henderson_chi",
    "henderson_compressibility",
    "henderson_pressure_slope",
    "mixture_cooling_rates",
    "rough_hcs",
    "viscoelastic_cooling_constant",
    "viscoelastic_late_temperature",
    "viscoelastic_temperature",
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


# -- rough disks: homogeneous cooling (Huthmann & Zippelius 1997; Luding et al. 1998) ------------


def _rough_coefficients(eta: float, beta: float, inertia: float) -> tuple[float, float, float]:
    """(A, B, C) of the rough-disk cooling equations; see :func:`rough_hcs`."""
    if not 0.0 <= eta <= 1.0:
        raise ValueError(f"eta must be in [0, 1], got {eta}")
    if not -1.0 <= beta <= 1.0:
        raise ValueError(f"beta must be in [-1, 1], got {beta}")
    if not 0.0 < inertia <= 1.0:
        raise ValueError(f"inertia must be in (0, 1], got {inertia}")
    q = inertia
    h = q * (1.0 + beta) / (2.0 * (1.0 + q))  # eta_t of Luding et al.: J_t = -m h g_t
    a = 0.5 * (1.0 - eta * eta) + h * (1.0 - h)
    b = h * h / q
    c = (h / q) * (1.0 - h / q)
    return a, b, c


def rough_hcs(eta: float, beta: float, inertia: float = 0.5, kernel: str = "hard-disk") -> dict:
    """Homogeneous cooling state of rough inelastic disks (d = 2), Gaussian approximation.

    Disks of mass m, radius a, moment of inertia I = kappa m a^2 (``inertia`` = kappa), normal
    restitution ``eta`` and tangential restitution ``beta`` (-1 smooth, +1 perfectly rough).
    With the translational temperature T = m<v^2>/2 (per degree of freedom) and the rotational
    one R = I<omega^2>, molecular chaos and Gaussian velocity and spin distributions give

        dT/dt = w (-A f T + B R),   dR/dt = 2 w (B f T - C R),

    with h = kappa (1 + beta) / (2 (1 + kappa)) (the tangential impulse is -m h g_t, g_t the
    tangential velocity of the contact point), A = (1 - eta^2)/2 + h (1 - h), B = h^2 / kappa,
    C = (h / kappa)(1 - h / kappa), and w the collision rate per disk. This is the 2D form of
    S. Luding, M. Huthmann, S. McNamara and A. Zippelius, PRE 58, 3416 (1998) (M. Huthmann and A.
    Zippelius, PRE 56, R6275 (1997) in 3D), derived independently here: the collision-weighted
    averages are <g_n^2> = 4 f T / m and <(g . t)^2> = 2 f T / m, with f = 1 for hard disks
    (rate proportional to |g_n|) and f = 2/3 for the Maxwell kernel of the mean-field model
    (every pair equally likely, impact parameter uniform), while the spins enter unweighted.
    In 3D the tangential plane has two directions, which turns the (1 - eta^2)/2 above into
    the (1 - eta^2)/4 of the 3D papers.

    The ratio r = R / T is stationary where d(R/T)/dt = 0:
    B r^2 + (2 C - A f) r - 2 B f = 0, r = [(A f - 2 C) + sqrt((A f - 2 C)^2 + 8 B^2 f)] / (2 B).
    Elastic and perfectly rough (eta = beta = 1), hard disks: r = 1 (equipartition).

    Parameters
    ----------
    eta : float
        Normal restitution, in [0, 1].
    beta : float
        Tangential restitution, in (-1, 1] (at -1 spin and translation decouple and R/T grows
        without bound as T cools).
    inertia : float
        kappa = I / (m a^2), in (0, 1] (1/2: uniform disk).
    kernel : {"hard-disk", "maxwell"}
        Collision rule of the averages (f = 1 or 2/3, see above).

    Returns
    -------
    dict
        ``ratio``: stationary R / T; ``cooling``: the rate zeta / w of dT/dt = -zeta T in that
        state, per collision per disk, (A f - B r); ``A``, ``B``, ``C``, ``f``.
    """
    if kernel not in ("hard-disk", "maxwell"):
        raise ValueError(f"kernel must be 'hard-disk' or 'maxwell', got {kernel!r}")
    if beta == -1.0:
        raise ValueError("beta = -1 (smooth disks): no stationary R / T (spins do not cool)")
    a, b, c = _rough_coefficients(eta, beta, inertia)
    f = 1.0 if kernel == "hard-disk" else 2.0 / 3.0
    p = a * f - 2.0 * c
    r = (p + math.sqrt(p * p + 8.0 * b * b * f)) / (2.0 * b)
    return {"ratio": r, "cooling": a * f - b * r, "A": a, "B": b, "C": c, "f": f}


# -- binary mixtures: homogeneous cooling (Garzó & Dufty 1999) -----------------------------------


def mixture_cooling_rates(temperatures, fractions, masses, radii, alpha, density, chi=None):
    """Cooling rates zeta_i (dT_i/dt = -zeta_i T_i) of a mixture of inelastic disks, d = 2.

    Gaussian velocity distributions of temperature T_i (m_i<v^2>/2 per disk) and molecular chaos
    (times Enskog's contact values ``chi_ij``): the zeroth Sonine order of V. Garzó and J. W.
    Dufty, PRE 60, 5706 (1999), derived independently here for d = 2:

        zeta_i = sum_j nu_ij 2 mu_ji (1 + a_ij) [1 - mu_ji (1 + a_ij) / 2 (1 + m_i T_j/(m_j T_i))],

    mu_ji = m_j / (m_i + m_j), nu_ij = n_j chi_ij sigma_ij sqrt(2 pi) s_ij the rate at which one
    disk of species i meets species j (sigma_ij = r_i + r_j, s_ij^2 = T_i/m_i + T_j/m_j). One
    species reduces to Haff's zeta = (1 - eta^2) omega / 2.

    Parameters
    ----------
    temperatures, fractions, masses, radii : (S,) array_like
        Per species: T_i, number fraction x_i (summing to 1), m_i, r_i.
    alpha : float or (S, S) array_like
        Normal restitution per species pair (symmetric).
    density : float
        Total number density n (disks per unit area).
    chi : (S, S) array_like, optional
        Pair correlation at contact; 1 (dilute) if omitted.

    Returns
    -------
    (S,) ndarray
        zeta_i.
    """
    t = np.asarray(temperatures, dtype=float)
    x = np.asarray(fractions, dtype=float)
    m = np.asarray(masses, dtype=float)
    r = np.asarray(radii, dtype=float)
    s_ = t.size
    a = np.broadcast_to(np.asarray(alpha, dtype=float), (s_, s_))
    c = np.ones((s_, s_)) if chi is None else np.asarray(chi, dtype=float)
    sig = r[:, None] + r[None, :]
    mu_ji = m[None, :] / (m[:, None] + m[None, :])  # [i, j] = m_j / (m_i + m_j)
    s2 = t[:, None] / m[:, None] + t[None, :] / m[None, :]
    nu = density * x[None, :] * c * sig * math.sqrt(2.0 * math.pi) * np.sqrt(s2)
    ratio = 1.0 + (m[:, None] * t[None, :]) / (m[None, :] * t[:, None])
    z = nu * 2.0 * mu_ji * (1.0 + a) * (1.0 - 0.5 * mu_ji * (1.0 + a) * ratio)
    return z.sum(axis=1)


def garzo_dufty_temperature_ratio(fractions, masses, radii, alpha, density=1.0, chi=None):
    """T_1 / T_2 of a binary mixture of inelastic disks in the homogeneous cooling state.

    Garzó & Dufty, PRE 60, 5706 (1999), d = 2, zeroth Sonine order: the two species cool at the
    same rate, zeta_1(T_1, T_2) = zeta_2(T_1, T_2) (:func:`mixture_cooling_rates`), solved for
    gamma = T_1 / T_2 by bisection in log(gamma) (both rates scale as sqrt(T), so only gamma
    matters; the density drops out of the ratio when ``chi`` is 1). Equal species give 1; an
    elastic mixture gives 1 (equipartition).

    Parameters
    ----------
    fractions, masses, radii : (2,) array_like
        Number fractions, masses and radii of the two species.
    alpha : float or (2, 2) array_like
        Normal restitution (scalar, or per species pair).
    density : float
        Total number density (matters only through ``chi``).
    chi : (2, 2) array_like, optional
        Contact values of the pair correlation (1 if omitted: dilute).

    Returns
    -------
    float
        T_1 / T_2.
    """
    a = np.broadcast_to(np.asarray(alpha, dtype=float), (2, 2))
    if np.all(a == 1.0):
        return 1.0

    def f(lg: float) -> float:
        z = mixture_cooling_rates(
            [math.exp(lg), 1.0], fractions, masses, radii, alpha, density, chi
        )
        return z[0] - z[1]

    lo, hi = -30.0, 30.0
    flo, fhi = f(lo), f(hi)
    if not flo * fhi < 0.0:
        raise ValueError("no homogeneous cooling state: zeta_1 - zeta_2 does not change sign")
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        fm = f(mid)
        if fm == 0.0 or hi - lo < 1e-15:
            break
        if (fm < 0.0) == (flo < 0.0):
            lo, flo = mid, fm
        else:
            hi = mid
    return math.exp(0.5 * (lo + hi))


# -- viscoelastic disks: free cooling (Schwager & Pöschel 1998) ----------------------------------


def _viscoelastic_loss(temperature: float, delta: float, mass: float = 1.0) -> float:
    """<(1 - eps^2) g_n^2>_c m / 4: energy lost per collision, Gaussian, collision-weighted."""
    from granulargas.api.restitution import viscoelastic_restitution

    # g_n has the density g exp(-g^2 / 2 s^2) / s^2 (s^2 = 2 T / m) over approaching pairs;
    # with g^2 = 2 s^2 w^10 the integrand is smooth in w (eps depends on g^(1/5) = c w^2)
    w = np.linspace(0.0, 1.6, 4001)  # exp(-1.6^10) = 1e-48
    s2 = 2.0 * temperature / mass
    g = np.sqrt(2.0 * s2) * w**5
    eps = viscoelastic_restitution(g, delta)
    integrand = (1.0 - eps * eps) * g * g * 10.0 * w**9 * np.exp(-(w**10))
    h = w[1] - w[0]
    simpson = (
        h
        / 3.0
        * (integrand[0] + integrand[-1] + 4 * integrand[1:-1:2].sum() + 2 * integrand[2:-1:2].sum())
    )
    return 0.25 * mass * float(simpson)


def viscoelastic_cooling_constant(
    delta: float, omega0: float, temperature0: float = 1.0, mass: float = 1.0
) -> float:
    """K of the late-time law dT/dt = -K T^(8/5) of viscoelastic disks (d = 2).

    To first order in delta (eps = 1 - C1 delta g_n^(1/5)), with a Gaussian distribution and the
    collision rate omega = omega0 sqrt(T / T0) per disk, each collision loses
    (m/4) 2 C1 delta <g_n^(11/5)>_c and <g_n^k>_c = (4 T / m)^(k/2) Gamma(1 + k/2), so

        K = (omega0 / sqrt(T0)) (m / 4) C1 delta (4 / m)^(11/10) Gamma(21/10)

    (N. V. Brilliantov and T. Pöschel, PRE 61, 5573 (2000); T. Schwager and T. Pöschel, PRE 57,
    650 (1998): T ~ t^(-5/3)). The first order becomes exact as T -> 0 (x = delta g^(1/5) -> 0).
    """
    from granulargas.api.restitution import C1

    return (
        (omega0 / math.sqrt(temperature0))
        * 0.25
        * mass
        * C1
        * delta
        * (4.0 / mass) ** 1.1
        * math.gamma(2.1)
    )


def viscoelastic_late_temperature(
    t, delta: float, omega0: float, temperature0: float = 1.0, mass: float = 1.0
):
    """First-order (small delta) free cooling T(t) = T0 (1 + t / tau)^(-5/3) of viscoelastic disks.

    The solution of dT/dt = -K T^(8/5) (:func:`viscoelastic_cooling_constant`) from T(0) = T0:
    tau = 5 / (3 K T0^(3/5)); at late times T -> (3 K t / 5)^(-5/3), the t^(-5/3) law of
    Schwager & Pöschel (1998) with its prefactor. Works on arrays.
    """
    k = viscoelastic_cooling_constant(delta, omega0, temperature0, mass)
    tau = 5.0 / (3.0 * k * temperature0**0.6)
    return temperature0 * (1.0 + np.asarray(t, dtype=float) / tau) ** (-5.0 / 3.0)


def viscoelastic_temperature(
    t, delta: float, omega0: float, temperature0: float = 1.0, mass: float = 1.0
):
    """Free cooling T(t) of viscoelastic disks with the exact eps(g_n), Gaussian approximation.

    dT/dt = -(omega0 sqrt(T / T0) / 2) L(T), L(T) = <(1 - eps^2) g_n^2>_c m / 4 the energy lost
    per collision with the full restitution law (no expansion in delta), integrated as
    t(T) = int_T^T0 dT' / rate(T') on a logarithmic grid of T (Simpson) and inverted by
    interpolation. Tends to :func:`viscoelastic_late_temperature` as T -> 0. Works on arrays of
    t >= 0.
    """
    t = np.asarray(t, dtype=float)
    tmax = float(np.max(t)) if t.size else 0.0
    late = viscoelastic_late_temperature(tmax, delta, omega0, temperature0, mass)
    lo = math.log(float(late)) - 2.0
    lt = np.linspace(math.log(temperature0), lo, 1201)
    temps = np.exp(lt)
    rate = np.array(
        [
            0.5 * omega0 * math.sqrt(T / temperature0) * _viscoelastic_loss(T, delta, mass)
            for T in temps
        ]
    )
    # dt = -dT / rate = -T dlnT / rate
    f = temps / rate
    h = lt[0] - lt[1]
    times = np.concatenate([[0.0], np.cumsum(0.5 * h * (f[1:] + f[:-1]))])
    return np.exp(np.interp(t, times, lt))
