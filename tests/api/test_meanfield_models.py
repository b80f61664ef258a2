"""The mean-field model with particle models: the pair rule against an independent rigid-body
impulse solve, exact bookkeeping and conservation, and the cooling states against kinetic theory.

Statistical tolerances: the stationary ratios are means over the late frames of independent
replicas; the error is the scatter of the replica means over sqrt(replicas), and the tolerance
is 4 of those plus the stated accuracy of the theory (exact for the Maxwell kernel, whose
second-moment equations close; the Gaussian approximation otherwise).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from granulargas._core import meanfield_models as km
from granulargas.analysis import theory as th
from granulargas.api.meanfield import MeanFieldParams, meanfield
from granulargas.api.restitution import viscoelastic_restitution, viscoelastic_table

MIX = ((0.5, 1.0, 1.0), (0.5, 2.0, 3.0))


def _reference_collision(vi, vj, wi, wj, n, spec_i, spec_j, e, beta):
    """Independent rule: the impulse P on i that makes the contact velocity's normal part
    -e times and its tangential part -beta times what it was, found by solving the 2x2
    linear system of generic rigid-body kinematics (contact points at -r_i n and +r_j n)."""
    mi, ri, ii = spec_i
    mj, rj, ij = spec_j
    n = np.asarray(n, float)
    t = np.array([-n[1], n[0]])

    def after(p):
        p = np.asarray(p, float)
        ci = -ri * n  # contact point relative to centre i
        cj = rj * n
        nwi = wi + (ci[0] * p[1] - ci[1] * p[0]) / ii  # torque z of P at ci
        nwj = wj + (cj[0] * -p[1] - cj[1] * -p[0]) / ij
        nvi = vi + p / mi
        nvj = vj - p / mj
        # velocity of a contact point: v + w z x c = v + w (-c_y, c_x)
        ui = nvi + nwi * np.array([-ci[1], ci[0]])
        uj = nvj + nwj * np.array([-cj[1], cj[0]])
        return nvi, nvj, nwi, nwj, ui - uj

    g0 = after((0.0, 0.0))[4]
    target = np.array([-e * g0 @ n, -beta * g0 @ t])
    a = np.empty((2, 2))
    for k, unit in enumerate(np.eye(2)):
        gk = after(unit)[4] - g0
        a[:, k] = (gk @ n, gk @ t)
    p = np.linalg.solve(a, target - np.array([g0 @ n, g0 @ t]))
    return after(p)[:4]


@pytest.mark.parametrize("law", [km.LAW_CONSTANT, km.LAW_THRESHOLD, km.LAW_VISCOELASTIC])
def test_pair_rule_matches_the_rigid_body_solve(law):
    rng = np.random.default_rng(3)
    # columns: mass, radius, inertia, then the restitution row (eta_species); the pair (0, 1)
    # has 0.7, the diagonal entries must not be read
    spec = np.array([[1.0, 1.0, 0.4, 0.9, 0.7], [3.0, 2.0, 0.5 * 3.0 * 4.0, 0.7, 0.5]])
    mpar = np.zeros(km.N_MPAR)
    mpar[km.MP_ETA] = 0.7
    mpar[km.MP_THRESHOLD] = 1.0
    mpar[km.MP_DELTA] = 0.3
    vtab = viscoelastic_table()
    for _ in range(200):
        beta = rng.uniform(-1, 1)
        mpar[km.MP_BETA] = beta
        vel = rng.standard_normal((2, 2))
        omega = rng.standard_normal(2)
        sp = np.array([0, 1])
        g = vel[0] - vel[1]
        frac = rng.random()
        v0, w0 = vel.copy(), omega.copy()
        loss = km.collide(vel, omega, sp, spec, 0, 1, g[0], g[1], g @ g, frac, law, 1, mpar, vtab)
        # the normal the kernel uses (module docstring), rebuilt here
        s = 2 * frac - 1
        gh = g / np.linalg.norm(g)
        n = -(math.sqrt(1 - s * s) * gh - s * np.array([-gh[1], gh[0]]))
        gn = -(g @ n)
        e = {km.LAW_CONSTANT: 0.7, km.LAW_THRESHOLD: 1.0 if gn < 1.0 else 0.7}.get(
            law, float(viscoelastic_restitution(gn, 0.3)[0])
        )
        nvi, nvj, nwi, nwj = _reference_collision(
            v0[0], v0[1], w0[0], w0[1], n, spec[0, :3], spec[1, :3], e, beta
        )
        np.testing.assert_allclose(vel[0], nvi, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(vel[1], nvj, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(omega, [nwi, nwj], rtol=1e-10, atol=1e-12)

        # the loss formula equals the energy actually lost
        def energy(v, w):
            return 0.5 * (spec[0, 0] * v[0] @ v[0] + spec[1, 0] * v[1] @ v[1]) + 0.5 * (
                spec[0, 2] * w[0] ** 2 + spec[1, 2] * w[1] ** 2
            )

        assert loss == pytest.approx(energy(v0, w0) - energy(vel, omega), rel=1e-9, abs=1e-13)


@pytest.mark.parametrize("kernel", ["maxwell", "hard-disk"])
def test_bookkeeping_is_exact_with_every_model_on(kernel):
    r = meanfield(
        n=300,
        q=0.5,
        kick=0.3,
        restitution="viscoelastic",
        delta=0.2,
        beta=0.3,
        inertia=0.4,
        species=MIX,
        kernel=kernel,
        collisions=30_000,
        seed=8,
    )
    s = r.scalars
    before = s["kinetic_energy_initial"] + s["rotational_energy_initial"]
    after = s["kinetic_energy_final"] + s["rotational_energy_final"]
    change = s["energy_injected"] - s["energy_dissipated"]
    assert after - before == pytest.approx(change, rel=1e-9, abs=1e-9 * before)
    assert s["energy_dissipated"] > 0.1 * before
    assert [row["n"] for row in s["species"]] == [150, 150]


def test_collisions_conserve_momentum_and_perfectly_rough_elastic_energy():
    r = meanfield(n=200, q=0.0, eta=1.0, beta=1.0, species=MIX, collisions=20_000, seed=2)
    s = r.scalars
    assert s["energy_dissipated"] == 0.0  # (1 - e^2) = (1 - beta^2) = 0 in every collision
    total0 = s["kinetic_energy_initial"] + s["rotational_energy_initial"]
    total1 = s["kinetic_energy_final"] + s["rotational_energy_final"]
    assert total1 == pytest.approx(total0, rel=1e-12)
    masses = np.array([1.0, 3.0])[r.state["species"]]
    p = (masses[:, None] * r.state["velocities"]).sum(axis=0)
    np.testing.assert_allclose(p, 0.0, atol=1e-11)
    # energy flows between translation and rotation: the spins did change
    assert s["rotational_energy_final"] != s["rotational_energy_initial"]


def test_defaults_use_the_papers_kernel_and_smooth_models_the_other():
    assert not MeanFieldParams().models
    assert MeanFieldParams(beta=0.0).models
    assert MeanFieldParams(restitution="threshold", threshold_speed=1.0).models
    r = meanfield(n=50, collisions=500, seed=1)
    assert "time" not in r.series


def _late_ratio(kernel, beta, seed, n=4000, per_particle=100, eta=0.9):
    r = meanfield(
        n=n,
        eta=eta,
        q=0.0,
        beta=beta,
        kernel=kernel,
        collisions=per_particle * n // 2,
        sample_every=n // 2,
        initial_temperature=1.0,
        seed=seed,
    )
    ratio = 2.0 * r.series["rotational_energy"] / r.series["kinetic_energy"]
    return float(ratio[per_particle // 2 :].mean())


@pytest.mark.parametrize("beta", [-0.5, 0.0, 0.5, 1.0])
def test_rough_cooling_ratio_of_the_maxwell_kernel_is_the_exact_closure(beta):
    # Maxwell kernel: the equations for T and T_rot close exactly (the pair averages are
    # quadratic in the velocities), so theory.rough_hcs(kernel="maxwell") is exact up to 1/N
    vals = [_late_ratio("maxwell", beta, seed) for seed in (1, 2, 3)]
    ref = th.rough_hcs(0.9, beta, kernel="maxwell")["ratio"]
    err = np.std(vals, ddof=1) / math.sqrt(len(vals))
    assert abs(np.mean(vals) - ref) < 4 * err + 2e-3 * ref, (vals, ref)


@pytest.mark.parametrize("beta", [-0.5, 0.0, 0.5, 1.0])
def test_rough_cooling_ratio_of_hard_disks_is_near_huthmann_zippelius(beta):
    # hard disks: the Gaussian (Huthmann-Zippelius / Luding) theory is an approximation; the
    # measured ratio lies below it by 0.5-7 % (spin-velocity correlations of the cooling state)
    vals = [_late_ratio("hard-disk", beta, seed) for seed in (1, 2, 3)]
    ref = th.rough_hcs(0.9, beta)["ratio"]
    err = np.std(vals, ddof=1) / math.sqrt(len(vals))
    assert abs(np.mean(vals) - ref) < 4 * err + 0.10 * ref, (vals, ref)


def test_elastic_rough_hard_disks_reach_equipartition():
    # eta = beta = 1 with the hard-disk kernel is an equilibrium: T_rot = T exactly
    vals = [_late_ratio("hard-disk", 1.0, seed, eta=1.0) for seed in (4, 5, 6)]
    err = np.std(vals, ddof=1) / math.sqrt(3)
    assert abs(np.mean(vals) - 1.0) < 4 * err + 1e-3


def test_binary_mixture_cooling_ratio_is_garzo_dufty():
    species = ((0.5, 1.0, 1.0), (0.5, 1.0, 4.0))
    vals = []
    for seed in (1, 2, 3):
        n = 4000
        r = meanfield(
            n=n,
            eta=0.8,
            q=0.0,
            species=species,
            kernel="hard-disk",
            collisions=60 * n // 2,
            sample_every=n // 2,
            seed=seed,
        )
        e = r.series["species_kinetic_energy"]
        vals.append(float(np.mean(e[20:, 0] / e[20:, 1])))  # equal counts
    ref = th.garzo_dufty_temperature_ratio([0.5, 0.5], [1, 4], [1, 1], 0.8)
    err = np.std(vals, ddof=1) / math.sqrt(3)
    # zeroth Sonine order of Garzó & Dufty: 2 % (its known accuracy at this inelasticity)
    assert abs(np.mean(vals) - ref) < 4 * err + 0.02 * ref, (vals, ref)


def test_viscoelastic_free_cooling_follows_the_gaussian_theory():
    n, delta = 4000, 0.1
    r = meanfield(
        n=n,
        q=0.0,
        restitution="viscoelastic",
        delta=delta,
        kernel="hard-disk",
        collisions=200 * n // 2,
        sample_every=4 * n,
        initial_temperature=1.0,
        seed=3,
    )
    t = r.series["time"]
    temp = r.series["kinetic_energy"] / n
    # mean-field time unit: the collision rate per particle is <|g|> = sqrt(pi T)
    ref = th.viscoelastic_temperature(t, delta, math.sqrt(math.pi))
    np.testing.assert_allclose(temp, ref, rtol=0.04)
    late = slice(len(t) // 2, None)
    slope = np.polyfit(np.log(t[late]), np.log(temp[late]), 1)[0]
    assert slope == pytest.approx(-5.0 / 3.0, abs=0.03)


@pytest.mark.parametrize("scaling", ["velocity", "momentum"])
def test_kick_scaling_sets_the_energy_each_species_receives(scaling):
    # the energy injected per kick on species s is m_s k_s^2 (1 - m_s/M) on average,
    # k_s = kick (velocity) or kick / m_s (momentum)
    n, kick = 400, 0.2
    r = meanfield(
        n=n,
        eta=0.5,
        q=2.0,
        kick=kick,
        species=MIX,
        kick_scaling=scaling,
        kernel="maxwell",
        collisions=40_000,
        warmup_collisions=0,
        seed=3,
    )
    m = np.array([1.0, 3.0])
    mtot = 200 * m.sum()
    k2 = kick**2 if scaling == "velocity" else (kick / m) ** 2
    per_kick = np.mean(m * k2 * (1 - m / mtot))  # equal numbers: species picked equally often
    heatings = r.scalars["heatings"] + r.scalars["warmup_heatings"]
    # the u.d term averages to zero; its scatter, sqrt(2 T / m) / k_s ~ 2 times the mean per
    # kick at this steady T, gives a relative standard error ~ 2 / sqrt(1.6e5) = 0.5 %: 2 % is
    # four of them
    assert r.scalars["energy_injected"] / heatings == pytest.approx(per_kick, rel=0.02)
    with pytest.raises(ValueError, match="kick_scaling"):
        MeanFieldParams(kick_scaling="momentum")
