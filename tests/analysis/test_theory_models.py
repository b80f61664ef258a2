"""Kinetic theory of the particle models (analysis.theory): exact limits, and each closed form
against an independent numerical route (integrating the cooling equations, Monte Carlo of the
Gaussian collision average)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from granulargas.analysis import theory as th


def test_rough_ratio_exact_limits():
    assert th.rough_hcs(1.0, 1.0)["ratio"] == pytest.approx(1.0, abs=1e-14)
    assert th.rough_hcs(1.0, 1.0)["cooling"] == pytest.approx(0.0, abs=1e-14)
    # Maxwell kernel: elastic rough collisions give r = f = 2/3 (closure, see docstring)
    assert th.rough_hcs(1.0, 1.0, kernel="maxwell")["ratio"] == pytest.approx(2.0 / 3.0)
    # weak roughness with eta < 1: translation cools at (1 - eta^2)/2 per collision, the spins
    # hardly at all, so R / T grows without bound as beta -> -1
    assert th.rough_hcs(0.9, -0.999)["ratio"] > 1e3
    with pytest.raises(ValueError, match="beta"):
        th.rough_hcs(0.9, -1.0)
    with pytest.raises(ValueError, match="inertia"):
        th.rough_hcs(0.9, 0.0, inertia=0.0)


@pytest.mark.parametrize(
    ("eta", "beta", "kappa"), [(0.9, -0.5, 0.5), (0.7, 0.3, 0.4), (0.9, 1.0, 1.0)]
)
def test_rough_ratio_is_the_attractor_of_the_cooling_equations(eta, beta, kappa):
    out = th.rough_hcs(eta, beta, kappa)
    a, b, c = out["A"], out["B"], out["C"]
    # integrate dT/ds = -A T + B R, dR/ds = 2 (B T - C R) (s = collisions per disk) from
    # equipartition with RK4; R / T converges to the root of the quadratic
    y = np.array([1.0, 1.0])

    def f(y):
        return np.array([-a * y[0] + b * y[1], 2.0 * (b * y[0] - c * y[1])])

    h = 0.01
    for _ in range(40_000):
        k1 = f(y)
        k2 = f(y + 0.5 * h * k1)
        k3 = f(y + 0.5 * h * k2)
        k4 = f(y + h * k3)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        y /= y[0]  # the equations are linear: only the ratio matters
    assert y[1] == pytest.approx(out["ratio"], rel=1e-9)


def test_mixture_cooling_rates_against_monte_carlo():
    # Gaussian velocities of two species, collision-flux weighting |g.n| on the unit circle of
    # normals: the mean energy change of a species-1 disk per unit time, by sampling
    rng = np.random.default_rng(1)
    m = np.array([1.0, 3.0])
    temp = np.array([1.3, 0.8])
    r = np.array([1.0, 1.7])
    x = np.array([0.4, 0.6])
    alpha = np.array([[0.7, 0.8], [0.8, 0.9]])
    dens = 0.01
    k = 2_000_000
    z_mc = np.zeros(2)
    var = np.zeros(2)
    for i in range(2):
        for j in range(2):
            vi = rng.standard_normal((k, 2)) * math.sqrt(temp[i] / m[i])
            vj = rng.standard_normal((k, 2)) * math.sqrt(temp[j] / m[j])
            phi = rng.uniform(0, 2 * math.pi, k)
            n = np.column_stack((np.cos(phi), np.sin(phi)))
            gn = np.sum((vi - vj) * n, axis=1)
            hit = gn < 0
            dvi = -(m[j] / (m[i] + m[j])) * (1 + alpha[i, j]) * gn[:, None] * n
            de = 0.5 * m[i] * (np.sum((vi + dvi) ** 2, axis=1) - np.sum(vi**2, axis=1))
            # rate density: n_j sigma_ij |g_n| d(phi) -> 2 pi n_j sigma_ij <|g_n| de>
            w = np.where(hit, -gn * de, 0) * dens * x[j] * (r[i] + r[j]) * 2 * math.pi / temp[i]
            z_mc[i] -= w.mean()
            var[i] += w.var() / k
    z = th.mixture_cooling_rates(temp, x, m, r, alpha, dens)
    # 5 Monte Carlo standard errors (about 0.3 % of the larger rate)
    assert np.all(np.abs(z - z_mc) < 5 * np.sqrt(var)), (z, z_mc, np.sqrt(var))


def test_garzo_dufty_limits():
    assert th.garzo_dufty_temperature_ratio([0.5, 0.5], [1, 1], [1, 1], 0.8) == pytest.approx(1.0)
    assert th.garzo_dufty_temperature_ratio([0.3, 0.7], [1, 5], [1, 2], 1.0) == 1.0
    # the heavier species is hotter; the ratio solves zeta_1 = zeta_2
    g = th.garzo_dufty_temperature_ratio([0.5, 0.5], [4, 1], [1, 1], 0.8)
    assert g > 1.0
    z = th.mixture_cooling_rates([g, 1.0], [0.5, 0.5], [4, 1], [1, 1], 0.8, 1.0)
    assert z[0] == pytest.approx(z[1], rel=1e-12)
    # one species: Haff's zeta = (1 - eta^2) omega / 2, omega = 2 n sigma sqrt(pi T / m)
    z1 = th.mixture_cooling_rates([2.0], [1.0], [1.0], [1.0], 0.8, 0.05)[0]
    assert z1 == pytest.approx(0.5 * 0.36 * 2 * 0.05 * 2 * math.sqrt(math.pi * 2.0))


def test_viscoelastic_cooling_laws():
    omega0 = 1.7
    # the full (exact-eps) Gaussian loss tends to its first order in delta as T -> 0, the
    # relative correction being of order x = delta g^(1/5), i.e. proportional to T^(1/10)
    k = th.viscoelastic_cooling_constant(0.3, omega0)
    dev = []
    for temp in (1e-10, 1e-20):
        rate = 0.5 * omega0 * math.sqrt(temp) * th._viscoelastic_loss(temp, 0.3)
        dev.append(1.0 - rate / (k * temp**1.6))
    assert 0.0 < dev[0] < 0.06
    assert dev[1] / dev[0] == pytest.approx(0.1, rel=0.1)
    t = np.geomspace(1.0, 1e8, 30)
    full = th.viscoelastic_temperature(t, 0.1, omega0)
    late = th.viscoelastic_late_temperature(t, 0.1, omega0)
    ratio = full / late
    assert np.all(np.diff(ratio[8:]) < 0) and ratio[-1] == pytest.approx(1.0, abs=0.05)
    # the t^-5/3 law of the first order
    slope = np.polyfit(np.log(t[-5:]), np.log(late[-5:]), 1)[0]
    assert slope == pytest.approx(-5.0 / 3.0, abs=1e-3)
