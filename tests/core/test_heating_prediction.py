"""The prediction after a uniform-heating step (``predict_all_before``) against the full
per-disk prediction (``predict``) and against a brute-force all-pairs search (the slow
reference in tests/reference), at several steps dt: short (reach |v| dt far below a diameter,
the issue-12 regime), about one cell, and several cells."""

import numpy as np
import pytest

from granulargas._core import layout as L
from granulargas._core.cells import rebin
from granulargas._core.events import new_sort_buffers, predict, predict_all_before
from granulargas.api.engine import Engine
from granulargas.api.params import SimulationParams
from tests.reference.edmd_reference import minimum_image, pair_collision_time

BINARY = ((0.5, 1.0, 1.0), (0.5, 2.0, 4.0))


def _state_after_kicks(phi, species, seed):
    """An engine mid-run under uniform heating, every disk brought to the current time (as a
    heating step leaves them), with its cell lists still valid."""
    p = SimulationParams(
        n=300, phi=phi, eta=0.8, heating="uniform", dt=0.05, kick=0.2, species=species
    )
    e = Engine.create(p, np.random.default_rng(seed))
    e.run_until(collision_target=3000)
    # every disk brought to now along its trajectory, then rebinned: what the step does after
    # its kicks (the skin lets a disk stray past its cell's faces and the box's edge)
    assert e.fpar[L.F_SKIN] > 0.0
    dt = e.time - e.pf[:, L.PF_TLOC]
    e.pf[:, L.PF_X : L.PF_Y + 1] += e.pf[:, L.PF_VX : L.PF_VY + 1] * dt[:, None]
    e.pf[:, L.PF_TLOC] = e.time
    rebin(e.pf, e.pi, e.head, e.fpar, e.ipar)
    return e


def _brute_force_times(e):
    """(N, N) contact times from now of every pair by the reference's minimum-image search
    over all pairs (no cells), inf on the diagonal."""
    x = e.pf[:, L.PF_X : L.PF_Y + 1]
    v = e.pf[:, L.PF_VX : L.PF_VY + 1]
    n = x.shape[0]
    r = e.radii()
    a, b = np.triu_indices(n, 1)
    dr = minimum_image(x[a] - x[b], e.params.length)
    tau = pair_collision_time(dr, v[a] - v[b], r[a] + r[b])
    out = np.full((n, n), np.inf)
    out[a, b] = tau
    out[b, a] = tau
    return out


@pytest.mark.parametrize("species", [None, BINARY])
@pytest.mark.parametrize("phi", [0.05, 0.3])
@pytest.mark.parametrize("dt", [0.01, 0.2, 1.0, 5.0])
def test_prediction_after_a_heating_step_finds_the_same_events(species, phi, dt):
    e = _state_after_kicks(phi, species, seed=int(100 * phi + 10 * dt))
    n, t = e.params.n, e.time
    horizon = t + dt
    half, full = e.pf.copy(), e.pf.copy()
    pi_half, pi_full = e.pi.copy(), e.pi.copy()
    ev_half, ev_full = e.ev_t.copy(), e.ev_t.copy()
    sort_f, sort_i = new_sort_buffers(n, e.head.shape[0])
    predict_all_before(horizon, half, pi_half, e.head, ev_half, e.fpar, e.ipar, sort_f, sort_i)
    for i in range(n):
        predict(i, full, pi_full, e.head, ev_full, e.fpar, e.ipar)

    # pair candidates before the horizon: the same partner, the same time up to the last bits
    # (the half shell computes r_i - r_k from one side only, which may round differently)
    due = full[:, L.PF_CAND_T] < horizon
    np.testing.assert_allclose(half[due, L.PF_CAND_T], full[due, L.PF_CAND_T], rtol=1e-13)
    np.testing.assert_array_equal(pi_half[due, L.PI_CAND_P], pi_full[due, L.PI_CAND_P])
    assert np.all(half[~due, L.PF_CAND_T] == np.inf)
    assert np.all(pi_half[~due, L.PI_CAND_P] == -1)
    # cell crossings before the horizon: bit for bit those of the full prediction, none after
    cross = full[:, L.PF_CROSS_T] < horizon
    assert np.array_equal(half[cross, L.PF_CROSS_T], full[cross, L.PF_CROSS_T])
    assert np.array_equal(pi_half[cross, L.PI_CROSS], pi_full[cross, L.PI_CROSS])
    assert np.all(half[~cross, L.PF_CROSS_T] == np.inf)
    assert np.all(pi_half[~cross, L.PI_CROSS] == -1)
    assert np.array_equal(ev_half, np.minimum(half[:, L.PF_CAND_T], half[:, L.PF_CROSS_T]))
    if dt >= 1.0:
        assert cross.sum() > 30 and due.sum() > 10  # the comparison is not empty
    if dt == 0.01:
        # the short-step regime: few disks have anything to do before the next step
        assert (cross | due).sum() < 0.2 * n

    # brute force over all pairs: a contact of i and k before the horizon and before either
    # leaves its cell is between adjacent cells, so the half shell must have found it (or an
    # earlier one); every candidate it reports is a real contact at the time it says
    tau = _brute_force_times(e)
    leave = np.minimum(half[:, L.PF_CROSS_T], horizon) - t
    reachable = np.where(tau < np.minimum(leave[:, None], leave[None, :]), tau, np.inf)
    first = reachable.min(axis=1)
    found = half[:, L.PF_CAND_T] - t
    # times differ from the reference only by the rounding of t + tau (|t| <~ 100 here)
    tol = 1e-12 * (1.0 + abs(t))
    assert np.all(found <= first + tol)
    has = pi_half[:, L.PI_CAND_P] >= 0
    idx = np.nonzero(has)[0]
    np.testing.assert_allclose(found[idx], tau[idx, pi_half[idx, L.PI_CAND_P]], rtol=0, atol=tol)
    if dt >= 1.0:
        assert np.isfinite(first).sum() > 10


@pytest.mark.parametrize("species", [None, BINARY])
def test_small_steps_conserve_and_never_overlap(species):
    """Uniform heating with steps far shorter than a collision time (q ~ 30): no overlap,
    zero total momentum, energy change = injected - dissipated."""
    p = SimulationParams(
        n=400, phi=0.3, eta=0.8, heating="uniform", dt=0.005, kick=0.05, species=species
    )
    e = Engine.create(p, np.random.default_rng(4))
    ke0 = e.kinetic_energy(com_frame=False)
    p0 = e.masses() @ e.velocities()
    for _ in range(10):
        e.run_until(collision_target=e.counter(L.C_COLLISIONS) + 2000)
        assert e.min_gap() > -1e-9
    assert e.counter(L.C_KICKS) > 20 * e.counter(L.C_COLLISIONS)
    ke1 = e.kinetic_energy(com_frame=False)
    injected, lost = e.acc[L.A_INJECTED], e.acc[L.A_DISSIPATED]
    # round-off of the running sums: ~1e-16 per term, ~1e6 terms
    assert ke1 - ke0 == pytest.approx(injected - lost, abs=1e-9 * (injected + lost))
    # the kicks sum to zero momentum and collisions conserve it: round-off only
    assert np.max(np.abs(e.masses() @ e.velocities() - p0)) < 1e-9


def test_contact_time_within_a_limit_drops_only_pairs_that_would_lose():
    """``pair_contact_time_within`` against ``pair_contact_time`` on random approaching pairs,
    with the limit of a scan whose best so far lies at, just above or just below the pair's
    own time or the lower bound c / (-2 b) the test uses (the near ties where a careless
    bound would drop a winner), also for pairs almost in contact, where the bound and the time
    nearly coincide: a pair is dropped only if its computed time loses the scan's comparison,
    and a kept pair's time is bit for bit that of the plain form."""
    from granulargas._core.collision import (
        pair_contact_time,
        pair_contact_time_within,
        search_limit,
    )

    rng = np.random.default_rng(12)
    kept = dropped = 0
    for t in (0.0, 3.7, 1.0e4):
        for k in range(6000):
            d = rng.uniform(-6.0, 6.0, 2)
            if k % 3 == 0:  # almost touching: |d| = 2 (1 + 1e-9 .. 1e-3)
                d *= 2.0 * (1.0 + 10.0 ** rng.uniform(-9, -3)) / np.hypot(*d)
            dv = rng.normal(size=2)
            tau = pair_contact_time(d[0], d[1], dv[0], dv[1], 4.0)
            if not np.isfinite(tau):
                continue
            b = d @ dv
            bound = (d @ d - 4.0) / (-2.0 * b)
            around = tau if k % 2 else bound
            best = t + around * (1.0 + rng.choice([-1e-12, -1e-15, 0.0, 1e-15, 1e-12, -0.1]))
            best += rng.integers(-3, 4) * np.spacing(best)
            got = pair_contact_time_within(d[0], d[1], dv[0], dv[1], 4.0, search_limit(best, t))
            if got == np.inf:
                dropped += 1
                assert not t + tau < best
            else:
                kept += 1
                assert got == tau
    assert kept > 1000 and dropped > 300  # both sides of the bound were exercised


def test_kicks_of_every_disk_come_from_the_in_kernel_generator():
    """Uniform heating of every disk draws its kicks from the engine's own generator (a seeded
    xoshiro state, carried in the state); a fraction draws from the run's Generator. A state
    written before that generator existed still loads, and goes on kicking from the
    Generator."""
    p = SimulationParams(n=200, phi=0.1, eta=0.8, heating="uniform", dt=0.1, kick=0.2)
    e = Engine.create(p, np.random.default_rng(5))
    assert e.kick_rng.dtype == np.uint64 and e.kick_rng.shape == (4,)
    rng_before = e.rng.bit_generator.state
    st_before = e.kick_rng.copy()
    e.run_until(t_stop=10 * p.dt)
    assert e.counter(L.C_HEAT_STEPS) == 10
    assert not np.array_equal(e.kick_rng, st_before)
    assert e.rng.bit_generator.state == rng_before  # nothing drawn from the Generator
    frac = Engine.create(
        SimulationParams(
            n=200, phi=0.1, eta=0.8, heating="uniform", dt=0.1, kick=0.2, fraction=0.5
        ),
        np.random.default_rng(5),
    )
    assert frac.kick_rng.size == 0
    old = e.to_state()
    del old["kick_rng"]
    back = Engine.from_state(p, old)
    assert back.kick_rng.size == 0
    rng_before = back.rng.bit_generator.state
    back.run_until(t_stop=back.time + 3 * p.dt)
    assert back.rng.bit_generator.state != rng_before
    assert back.min_gap() > -1e-9
