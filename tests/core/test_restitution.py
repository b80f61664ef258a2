"""Viscoelastic restitution: the contact ODE against its known expansion and exact limits, the
table against the ODE, and the engine's collisions one by one against eps(delta g_n^(1/5)).
"""

import math

import numpy as np
import pytest

import granulargas as gg
from granulargas._core import layout as L
from granulargas._core import restitution as R
from granulargas.api.engine import Engine
from granulargas.api.params import SimulationParams
from granulargas.api.restitution import viscoelastic_restitution, viscoelastic_table
from granulargas.errors import ParameterError


def test_small_x_expansion_gives_schwager_poeschel_c1_c2():
    # eps(x) = 1 - C1 x + C2 x^2 - C3 x^3 + ...: a degree-7 fit on (0, 0.02] determines the
    # first two coefficients to ~1e-9 (ODE error 1e-14 / x^2). The quoted C1 = 1.15344 and
    # C2 = 0.79826 are the true values cut after five decimals (1.1534488..., 0.7982665...), and
    # C1 has the closed form sqrt(pi) Gamma(3/5) / (2^(1/5) 5^(2/5) Gamma(21/10)) (Schwager &
    # Pöschel 1998).
    xs = np.linspace(0.001, 0.02, 20)
    c = np.polyfit(xs, R.contact_eps(xs) - 1.0, 7)[::-1]
    assert abs(c[0]) < 1e-10
    c1, c2 = -c[1], c[2]
    exact_c1 = math.sqrt(math.pi) * math.gamma(0.6) / (2**0.2 * 5**0.4 * math.gamma(2.1))
    assert c1 == pytest.approx(exact_c1, abs=1e-8)
    assert math.floor(c1 * 1e5) / 1e5 == pytest.approx(R.C1, abs=1e-12)
    assert math.floor(c2 * 1e5) / 1e5 == pytest.approx(R.C2, abs=1e-12)


def test_elastic_contact_is_exact_and_lasts_the_hertz_time():
    eps, duration = R.contact(0.0)
    assert eps == pytest.approx(1.0, abs=1e-13)
    # u'' = -u^(3/2), u'(0) = 1: u_max = (5/4)^(2/5), t = 2 u_max int_0^1 ds / sqrt(1 - s^(5/2))
    # = 2 u_max sqrt(pi) Gamma(7/5) / Gamma(9/10)
    exact = 2 * 1.25**0.4 * math.sqrt(math.pi) * math.gamma(1.4) / math.gamma(0.9)
    assert duration == pytest.approx(exact, rel=1e-12)


def test_large_x_is_the_x_to_the_minus_5_law():
    # the overdamped limit: eps x^5 tends to a constant (module docstring); constant to 1e-9 from
    # x = 10 to 300 (beyond, the integration's relative error over the long creep grows: 2e-9 at
    # x = 1000, where eps is 5e-15), and the table's amplitude is that constant
    xs = np.array([10.0, 30.0, 100.0, 300.0])
    amp = R.contact_eps(xs) * xs**5
    np.testing.assert_allclose(amp, amp[0], rtol=1e-9)
    assert viscoelastic_table()[-1] == pytest.approx(amp[0], rel=1e-9)


def test_table_matches_the_ode_within_its_bound():
    tab = viscoelastic_table()
    assert tab.shape == (R.TABLE_LEN,)
    rng = np.random.default_rng(7)
    xs = np.concatenate(
        [rng.uniform(0, 0.05, 100), rng.uniform(0, R.XMAX, 400), rng.uniform(R.XMAX, 200, 50)]
    )
    err = np.abs(R.eps_table_many(xs, tab, R.XMAX, R.K, R.D) - R.contact_eps(xs))
    assert err.max() < R.TABLE_ERROR_BOUND


def test_eps_is_monotone_bounded_and_never_nan():
    g = np.concatenate([[0.0], np.logspace(-300, 300, 2001), [np.inf]])
    e = viscoelastic_restitution(g, 0.7)
    assert np.all(np.isfinite(e))
    assert np.all((e >= 0.0) & (e <= 1.0))
    assert e[0] == pytest.approx(1.0, abs=R.TABLE_ERROR_BOUND)
    assert e[-1] == 0.0
    assert np.all(np.diff(e) <= 1e-15)
    np.testing.assert_array_equal(viscoelastic_restitution(g, 0.0), 1.0)
    with pytest.raises(ParameterError, match="delta"):
        viscoelastic_restitution(1.0, -1.0)


def _collisions_one_by_one(params, n_collisions, seed=2):
    """(normal speed before, after, energy change, dissipation) of each of the next collisions."""
    e = Engine.create(params, np.random.default_rng(seed))
    e.fpar[L.F_TC] = 0.0
    out = []
    for _ in range(n_collisions):
        v0 = e.vel.copy()
        ke0, lost0 = e.kinetic_energy(com_frame=False), e.acc[L.A_DISSIPATED]
        e.enable_trace(1)  # stops after the next event
        e.run_until()
        _, kind, i, j = e.trace[0]
        assert kind == L.KIND_PAIR
        i, j = int(i), int(j)
        d = e.positions()[i] - e.positions()[j]
        d -= params.length * np.round(d / params.length)
        nrm = d / np.linalg.norm(d)
        before = -float(np.dot(v0[i] - v0[j], nrm))
        after = float(np.dot(e.vel[i] - e.vel[j], nrm))
        out.append(
            (before, after, e.kinetic_energy(com_frame=False) - ke0, e.acc[L.A_DISSIPATED] - lost0)
        )
    return np.array(out)


def test_engine_viscoelastic_collisions_one_by_one():
    delta = 0.4
    p = SimulationParams(n=40, phi=0.3, restitution="viscoelastic", delta=delta)
    c = _collisions_one_by_one(p, 300)
    g = c[:, 0]
    # eps from the ODE itself (not the kernel's table): x = delta g^(1/5)
    eps = R.contact_eps(delta * g**0.2)
    assert eps.min() < 0.6 < 0.75 < eps.max()  # a real spread of restitutions
    np.testing.assert_allclose(c[:, 1], eps * g, rtol=1e-9, atol=1e-12)
    # energy bookkeeping exact: each collision dissipates (1 - eps^2) g^2 / 4, which is exactly
    # the kinetic energy lost
    np.testing.assert_allclose(c[:, 3], 0.25 * (1 - eps**2) * g**2, rtol=1e-9)
    np.testing.assert_allclose(c[:, 2], -c[:, 3], rtol=1e-9, atol=1e-13)


def test_viscoelastic_run_conserves_energy_and_momentum_bookkeeping():
    r = gg.simulate(
        n=100, phi=0.2, restitution="viscoelastic", delta=0.3, collisions_per_disk=40, seed=5
    )
    s = r.scalars
    assert s["energy_dissipated"] > 0.5 * 100  # most of the initial energy 100 (T = 1)
    v = r.state["velocities"]
    np.testing.assert_allclose(v.sum(axis=0), 0.0, atol=1e-9)


def test_delta_zero_is_the_elastic_gas_bit_for_bit():
    kw = dict(n=100, phi=0.2, collisions_per_disk=30, seed=4)
    a = gg.simulate(restitution="viscoelastic", delta=0.0, **kw)
    b = gg.simulate(**kw)
    np.testing.assert_array_equal(a.state["velocities"], b.state["velocities"])
    assert a.scalars["energy_dissipated"] == 0.0


def test_viscoelastic_parameters_are_validated():
    with pytest.raises(ParameterError, match="delta"):
        SimulationParams(restitution="viscoelastic")
    with pytest.raises(ParameterError, match="delta"):
        SimulationParams(restitution="viscoelastic", delta=-1.0)
    with pytest.raises(ParameterError, match="delta"):
        SimulationParams(delta=0.3)  # applies only with restitution='viscoelastic'
    with pytest.raises(ParameterError, match="eta"):
        SimulationParams(restitution="viscoelastic", delta=0.3, eta=0.8)
    with pytest.raises(ParameterError, match="eta = 1"):
        SimulationParams(restitution="viscoelastic", delta=0.0, heating="uniform", dt=0.1)
    SimulationParams(restitution="viscoelastic", delta=0.1, heating="uniform", dt=0.1)


@pytest.mark.parametrize("geometry", ["periodic", "circle"])
@pytest.mark.parametrize(
    ("beta", "species"),
    [(-1.0, None), (0.5, ((0.5, 1.0, 1.0), (0.5, 2.0, 4.0)))],  # smooth; rough mixture
)
def test_engine_viscoelastic_event_by_event_as_reference(geometry, beta, species):
    # the reference takes eps from the contact ODE per collision (not the kernel's table; the
    # two differ by < 1e-12); tolerances as in tests/core/test_engine_vs_reference.py (chaotic
    # growth of round-off over 100 events)
    from granulargas.api.engine import species_of_disks
    from tests.reference.edmd_reference import random_state_radii, run_reference

    delta, n, n_events = 0.3, 24, 100
    phi = 0.25 if geometry == "periodic" else 0.2
    p = SimulationParams(
        n=n,
        phi=phi,
        geometry=geometry,
        restitution="viscoelastic",
        delta=delta,
        beta=beta,
        species=species,
    )
    sp = species_of_disks(p)
    radii = np.asarray(p.species_radii)[sp]
    masses = np.asarray(p.species_masses)[sp]
    pos, vel = random_state_radii(radii, masses, geometry, p.length, seed=11)
    omegas = np.random.default_rng(12).normal(size=n) if p.rough else None
    ref = run_reference(
        pos,
        vel,
        p.radius,
        geometry,
        p.length,
        n_events=n_events,
        radii=radii,
        masses=masses,
        omegas=omegas,
        beta=beta,
        inertia=p.inertia,
        restitution=lambda g: R.contact(delta * g**0.2)[0],
    )
    e = Engine.create(p, np.random.default_rng(0), positions=pos, velocities=vel, omegas=omegas)
    e.fpar[L.F_TC] = 0.0
    e.enable_trace(n_events)
    e.run_until()
    ev = ref["events"]
    assert len(ev) == n_events and ref["energy_lost"] > 0.0
    np.testing.assert_array_equal(e.trace[:, 1:], ev[:, 1:])
    np.testing.assert_allclose(e.trace[:, 0], ev[:, 0], rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(e.vel, ref["velocities"], rtol=0, atol=1e-6)
    assert e.acc[L.A_DISSIPATED] == pytest.approx(ref["energy_lost"], rel=1e-8, abs=1e-10)
