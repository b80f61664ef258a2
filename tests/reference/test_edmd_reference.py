"""Exact checks of the slow NumPy event-driven reference in ``tests/reference``.

The reference is what the fast engine is validated against, so it is itself checked here
against hand-solved configurations and exact conservation laws.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

try:  # rootdir on sys.path (tests/ is a package) ...
    from tests.reference.edmd_reference import (
        kinetic_energy,
        min_pair_distance,
        min_wall_distance,
        minimum_image,
        pair_collision_time,
        random_state,
        run_reference,
        wall_collision_time,
    )
except ImportError:  # ... or tests/ itself on sys.path (pytest "prepend" import mode)
    from reference.edmd_reference import (
        kinetic_energy,
        min_pair_distance,
        min_wall_distance,
        minimum_image,
        pair_collision_time,
        random_state,
        run_reference,
        wall_collision_time,
    )

R_DISK = 0.5
PAIR, WALL = 0, 1


def _pairs(res):
    """Event rows as a list of ``(kind, i, j)`` integer tuples."""
    return [tuple(int(q) for q in row[1:]) for row in res["events"]]


# --------------------------------------------------------------------------- unit pieces


def test_pair_collision_time_cases():
    sigma = 1.0
    dr = np.array(
        [
            [-3.0, 0.0],  # head-on, closing speed 2: (3 - 1) / 2
            [3.0, 0.0],  # receding
            [-3.0, 2.0],  # misses (impact parameter 2 > sigma)
            [-1.0 + 1e-13, 0.0],  # round-off overlap, approaching
            [1.0 - 1e-13, 0.0],  # round-off overlap, receding
            [-3.0, 0.5],  # oblique
        ]
    )
    dv = np.array([[2.0, 0.0]] * 6)
    dt = pair_collision_time(dr, dv, sigma)
    assert dt[0] == pytest.approx(1.0, rel=1e-15)
    assert np.isinf(dt[1]) and np.isinf(dt[2]) and np.isinf(dt[4])
    assert dt[3] == 0.0
    assert dt[5] == pytest.approx((3.0 - math.sqrt(0.75)) / 2.0, rel=1e-14)
    # zero relative velocity never collides
    assert np.isinf(pair_collision_time([-3.0, 0.0], [0.0, 0.0], sigma)[0])


def test_pair_collision_time_is_round_off_stable():
    # nearly touching, slow approach: the naive root (-b - sqrt(disc)) / |dv|^2 cancels.
    gap = 1e-10
    dr = np.array([-(1.0 + gap), 0.0])
    dv = np.array([1e-3, 0.0])
    dt = pair_collision_time(dr, dv, 1.0)[0]
    assert dt == pytest.approx(gap / 1e-3, rel=1e-6)


def test_wall_collision_time_cases():
    rw = 4.5
    x = np.array([[1.0, 0.0], [1.0, 0.0], [0.0, 1.0], [rw + 1e-13, 0.0], [3.0, 3.0]])
    v = np.array([[2.0, 0.0], [-2.0, 0.0], [1.0, 0.0], [1.0, 0.0], [0.0, 0.0]])
    dt = wall_collision_time(x, v, rw)
    assert dt[0] == pytest.approx(1.75, rel=1e-15)  # radial outward
    assert dt[1] == pytest.approx(2.75, rel=1e-15)  # radial inward: through the centre
    assert dt[2] == pytest.approx(math.sqrt(rw**2 - 1.0), rel=1e-15)  # chord
    assert dt[3] == 0.0  # round-off outside, moving out
    assert np.isinf(dt[4])  # at rest


def test_minimum_image_and_helpers():
    d = minimum_image(np.array([[9.0, -6.0], [4.9, 5.1]]), 10.0)
    np.testing.assert_allclose(d, [[-1.0, 4.0], [4.9, -4.9]], atol=1e-14)
    x = np.array([[0.2, 5.0], [9.5, 5.0], [5.0, 5.0]])
    assert min_pair_distance(x, R_DISK, "periodic", 10.0) == pytest.approx(-0.3, abs=1e-14)
    assert min_pair_distance(x, R_DISK, "circle", 10.0) == pytest.approx(3.5, abs=1e-14)
    assert min_pair_distance(x[:1], R_DISK, "periodic", 10.0) == math.inf
    assert min_wall_distance(np.array([[3.0, 4.0]]), R_DISK, 6.0) == pytest.approx(0.5)
    assert kinetic_energy(np.array([[1.0, 2.0], [0.0, -1.0]])) == pytest.approx(3.0)


@pytest.mark.parametrize(("geometry", "box"), [("periodic", 10.0), ("circle", 6.0)])
def test_random_state_is_valid(geometry, box):
    x, v = random_state(30, R_DISK, geometry, box, seed=3, temperature=2.0)
    assert x.shape == v.shape == (30, 2)
    assert min_pair_distance(x, R_DISK, geometry, box) >= 1e-9
    if geometry == "periodic":
        assert np.all((x >= 0.0) & (x < box))
    else:
        assert min_wall_distance(x, R_DISK, box) >= 1e-9
    np.testing.assert_allclose(v.sum(axis=0), 0.0, atol=1e-12)
    x2, v2 = random_state(30, R_DISK, geometry, box, seed=3, temperature=2.0)
    np.testing.assert_array_equal(x, x2)
    np.testing.assert_array_equal(v, v2)
    with pytest.raises(RuntimeError):  # 10 unit disks cannot fit
        random_state(10, R_DISK, geometry, 2.1 if geometry == "periodic" else 1.2, seed=0)


def test_invalid_arguments():
    x = np.array([[2.0, 5.0], [6.0, 5.0]])
    v = np.zeros((2, 2))
    with pytest.raises(ValueError):
        run_reference(x, v, R_DISK, "periodic", 10.0, eta=0.0)
    with pytest.raises(ValueError):
        run_reference(x, v, R_DISK, "periodic", 2.0)  # L <= 4 r
    with pytest.raises(ValueError):
        run_reference(x, v, R_DISK, "square", 10.0)
    with pytest.raises(ValueError):
        run_reference(np.array([[2.0, 5.0], [2.5, 5.0]]), v, R_DISK, "periodic", 10.0)


# --------------------------------------------------------------------------- two disks


def _head_on():
    return np.array([[2.0, 5.0], [6.0, 5.0]]), np.array([[1.0, 0.0], [-1.0, 0.0]])


def test_head_on_periodic_elastic():
    x0, v0 = _head_on()
    x_in, v_in = x0.copy(), v0.copy()
    res = run_reference(x0, v0, R_DISK, "periodic", 10.0, n_events=1)
    np.testing.assert_array_equal(x0, x_in)  # inputs untouched
    np.testing.assert_array_equal(v0, v_in)
    np.testing.assert_array_equal(res["events"], [[1.5, PAIR, 0, 1]])
    np.testing.assert_allclose(res["positions"], [[3.5, 5.0], [4.5, 5.0]], atol=1e-15)
    np.testing.assert_allclose(res["velocities"], [[-1.0, 0.0], [1.0, 0.0]], atol=1e-15)
    assert res["time"] == 1.5
    assert res["energy_lost"] == 0.0
    assert res["collisions"] == 1 and res["wall_collisions"] == 0 and res["tc_events"] == 0

    # They separate and meet again "around the back" (through another periodic image):
    # closing distance L - 2*sigma = 8 at relative speed 2.
    res = run_reference(x0, v0, R_DISK, "periodic", 10.0, n_events=4)
    np.testing.assert_allclose(res["events"][:, 0], [1.5, 5.5, 9.5, 13.5], rtol=1e-13)
    assert _pairs(res) == [(PAIR, 0, 1)] * 4
    res2 = run_reference(x0, v0, R_DISK, "periodic", 10.0, n_events=2)
    np.testing.assert_allclose(res2["positions"], [[9.5, 5.0], [8.5, 5.0]], atol=1e-12)
    np.testing.assert_allclose(res2["velocities"], v0, atol=1e-15)


@pytest.mark.parametrize("eta", [0.5, 0.8])
def test_head_on_periodic_inelastic(eta):
    x0, v0 = _head_on()
    res = run_reference(x0, v0, R_DISK, "periodic", 10.0, eta=eta, n_events=2)
    # g_n = -2 along rhat = (-1, 0): v0' = (-eta, 0), v1' = (eta, 0); loss (1-e^2)/4 g_n^2.
    np.testing.assert_allclose(res["events"][:, 0], [1.5, 1.5 + 8.0 / (2.0 * eta)], rtol=1e-13)
    assert res["events"][0, 0] == 1.5
    expected_v = [[eta**2, 0.0], [-(eta**2), 0.0]]  # two inelastic collisions
    np.testing.assert_allclose(res["velocities"], expected_v, atol=1e-15)
    loss_1 = 1.0 - eta**2
    loss_2 = (1.0 - eta**2) / 4.0 * (2.0 * eta) ** 2
    assert res["energy_lost"] == pytest.approx(loss_1 + loss_2, rel=1e-14)
    assert res["energy_lost"] == pytest.approx(
        kinetic_energy(v0) - kinetic_energy(res["velocities"]), rel=1e-14
    )
    one = run_reference(x0, v0, R_DISK, "periodic", 10.0, eta=eta, n_events=1)
    np.testing.assert_allclose(one["velocities"], [[-eta, 0.0], [eta, 0.0]], atol=1e-15)


def test_oblique_collision_periodic():
    x0 = np.array([[2.0, 5.0], [5.0, 4.5]])
    v0 = np.array([[1.0, 0.0], [-1.0, 0.0]])
    res = run_reference(x0, v0, R_DISK, "periodic", 10.0, n_events=1)
    s = math.sqrt(0.75)
    assert res["events"][0, 0] == pytest.approx((3.0 - s) / 2.0, rel=1e-14)
    rhat = np.array([-s, 0.5])  # (x0 - x1)/|x0 - x1| at contact
    g_n = 2.0 * rhat[0]
    np.testing.assert_allclose(res["velocities"][0], v0[0] - g_n * rhat, atol=1e-14)
    np.testing.assert_allclose(res["velocities"][1], v0[1] + g_n * rhat, atol=1e-14)


def test_round_off_overlap_collides_at_once():
    x0 = np.array([[2.0, 5.0], [3.0 - 1e-12, 5.0]])
    v0 = np.array([[1.0, 0.0], [0.0, 0.0]])
    res = run_reference(x0, v0, R_DISK, "periodic", 10.0, n_events=1)
    np.testing.assert_array_equal(res["events"], [[0.0, PAIR, 0, 1]])
    np.testing.assert_allclose(res["velocities"], [[0.0, 0.0], [1.0, 0.0]], atol=1e-15)


def test_never_meeting_pair_stops_early():
    x0 = np.array([[2.0, 2.0], [2.0, 7.0]])
    v0 = np.array([[1.0, 0.0], [-1.0, 0.0]])
    res = run_reference(x0, v0, R_DISK, "periodic", 10.0, n_events=5, max_idle_steps=50)
    assert res["events"].shape == (0, 4)
    assert res["time"] == 0.0
    np.testing.assert_array_equal(res["positions"], x0)


# --------------------------------------------------------------------------- one disk in a circle


def test_single_disk_radial_bounces():
    x0 = np.array([[1.0, 0.0]])
    v0 = np.array([[2.0, 0.0]])
    res = run_reference(x0, v0, R_DISK, "circle", 5.0, n_events=3)
    # R_w = 4.5: first hit after 3.5/2, then a full diameter 9 at speed 2 each time.
    np.testing.assert_allclose(res["events"][:, 0], [1.75, 6.25, 10.75], rtol=1e-15)
    assert _pairs(res) == [(WALL, 0, -1)] * 3
    np.testing.assert_allclose(res["positions"], [[4.5, 0.0]], atol=1e-14)
    np.testing.assert_allclose(res["velocities"], [[-2.0, 0.0]], atol=1e-15)
    assert res["wall_collisions"] == 3 and res["collisions"] == 0


def test_single_disk_chord_bounces():
    rw = 4.5
    x0 = np.array([[0.0, 1.0]])  # impact parameter d = 1
    v0 = np.array([[1.0, 0.0]])
    res = run_reference(x0, v0, R_DISK, "circle", rw + R_DISK, n_events=6, record=True)
    half = math.sqrt(rw**2 - 1.0)  # half chord length
    expected = half * (1.0 + 2.0 * np.arange(6))
    np.testing.assert_allclose(res["events"][:, 0], expected, rtol=1e-13)
    np.testing.assert_allclose(res["events"][0, 0], half, rtol=1e-15)
    xs, vs = res["event_positions"][:, 0], res["event_velocities"][:, 0]
    np.testing.assert_allclose(np.hypot(xs[:, 0], xs[:, 1]), rw, rtol=1e-13)
    np.testing.assert_allclose(np.hypot(vs[:, 0], vs[:, 1]), 1.0, rtol=1e-13)
    ang_mom = xs[:, 0] * vs[:, 1] - xs[:, 1] * vs[:, 0]  # conserved by specular reflection
    np.testing.assert_allclose(ang_mom, -1.0, rtol=1e-12)
    # first reflection by hand
    n = np.array([half, 1.0]) / rw
    np.testing.assert_allclose(vs[0], v0[0] - 2.0 * np.dot(v0[0], n) * n, atol=1e-15)


def test_wall_kick_hook():
    calls = []

    def kick(i, n_hat):
        calls.append((i, n_hat))
        return 0.5

    x0, v0 = np.array([[1.0, 0.0]]), np.array([[2.0, 0.0]])
    res = run_reference(x0, v0, R_DISK, "circle", 5.0, n_events=2, wall_kick=kick)
    assert len(calls) == 2 and calls[0][0] == 0
    np.testing.assert_allclose(calls[0][1], [1.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(calls[1][1], [-1.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(res["events"][:, 0], [1.75, 1.75 + 9.0 / 2.5], rtol=1e-15)
    np.testing.assert_allclose(res["velocities"], [[3.0, 0.0]], atol=1e-14)
    assert res["energy_injected"] == pytest.approx(0.5 * (3.0**2 - 2.0**2), rel=1e-14)
    assert res["energy_lost"] == 0.0


# --------------------------------------------------------------------------- three disks by hand


def _line_of_three():
    """B at rest at the centre, A and C approach it symmetrically; both contacts at t = 1."""
    x0 = np.array([[-2.0, 0.0], [0.0, 0.0], [2.0, 0.0]])
    v0 = np.array([[1.0, 0.0], [0.0, 0.0], [-1.0, 0.0]])
    return x0, v0


def test_three_disks_simultaneous_elastic():
    x0, v0 = _line_of_three()
    res = run_reference(x0, v0, R_DISK, "circle", 5.0, n_events=8, record=True)
    # t = 1: exact tie of (0,1) and (1,2) -> (0,1) first; then the chain resolves at dt = 0:
    # (1,2) swaps B and C, (0,1) swaps A and B.  A and C then fly to the wall (R_w = 4.5,
    # 3.5 away) at t = 4.5 (tie -> disk 0 first), come back and hit B again at t = 8.
    assert _pairs(res) == [
        (PAIR, 0, 1),
        (PAIR, 1, 2),
        (PAIR, 0, 1),
        (WALL, 0, -1),
        (WALL, 2, -1),
        (PAIR, 0, 1),
        (PAIR, 1, 2),
        (PAIR, 0, 1),
    ]
    np.testing.assert_array_equal(res["events"][:, 0], [1, 1, 1, 4.5, 4.5, 8, 8, 8])
    vx = res["event_velocities"][:, :, 0]
    np.testing.assert_array_equal(vx[0], [0.0, 1.0, -1.0])
    np.testing.assert_array_equal(vx[1], [0.0, -1.0, 1.0])
    np.testing.assert_array_equal(vx[2], [-1.0, 0.0, 1.0])
    np.testing.assert_array_equal(vx[4], [1.0, 0.0, -1.0])
    np.testing.assert_array_equal(vx[7], [-1.0, 0.0, 1.0])
    np.testing.assert_array_equal(res["positions"], [[-1.0, 0.0], [0.0, 0.0], [1.0, 0.0]])
    assert res["collisions"] == 6 and res["wall_collisions"] == 2


def test_three_disks_simultaneous_tc():
    # eta = 0.5, tc = 0.1: the first collision (0,1) is inelastic, the two dt = 0 follow-ups
    # involve disk 1, which collided 0 < tc ago -> elastic (TC events).
    x0, v0 = _line_of_three()
    res = run_reference(x0, v0, R_DISK, "circle", 5.0, eta=0.5, tc=0.1, n_events=3, record=True)
    assert _pairs(res) == [(PAIR, 0, 1), (PAIR, 1, 2), (PAIR, 0, 1)]
    vx = res["event_velocities"][:, :, 0]
    np.testing.assert_allclose(vx[0], [0.25, 0.75, -1.0], atol=1e-15)  # inelastic
    np.testing.assert_allclose(vx[1], [0.25, -1.0, 0.75], atol=1e-15)  # elastic swap
    np.testing.assert_allclose(vx[2], [-1.0, 0.25, 0.75], atol=1e-15)  # elastic swap
    assert res["tc_events"] == 2
    assert res["energy_lost"] == pytest.approx(0.1875, rel=1e-15)
    assert res["energy_lost"] == pytest.approx(
        kinetic_energy(v0) - kinetic_energy(res["velocities"]), rel=1e-14
    )
    np.testing.assert_array_equal(res["t_last"], [1.0, 1.0, 1.0])
    # without TC all three are inelastic
    res0 = run_reference(x0, v0, R_DISK, "circle", 5.0, eta=0.5, tc=0.0, n_events=3)
    assert res0["tc_events"] == 0
    assert res0["energy_lost"] > res["energy_lost"]


@pytest.mark.parametrize("tc", [0.0, 0.5, 0.6])
def test_tc_triple_on_a_line(tc):
    """A hits B at rest (t = 1), B then hits C at rest (gap 0.2), then A catches B."""
    eta = 0.5
    x0 = np.array([[2.0, 5.0], [4.0, 5.0], [5.2, 5.0]])
    v0 = np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 0.0]])
    res = run_reference(x0, v0, R_DISK, "periodic", 20.0, eta=eta, tc=tc, n_events=3, record=True)
    assert _pairs(res) == [(PAIR, 0, 1), (PAIR, 1, 2), (PAIR, 0, 1)]
    t = res["events"][:, 0]
    vx = res["event_velocities"][:, :, 0]
    # event 1, inelastic: a = (1-e)/2, b = (1+e)/2
    assert t[0] == 1.0
    np.testing.assert_allclose(vx[0], [0.25, 0.75, 0.0], atol=1e-15)
    # event 2 at 1 + 0.2/0.75 = 1.2667: disk 1 collided 0.2667 ago
    t2 = 1.0 + 0.2 / 0.75
    assert t[1] == pytest.approx(t2, rel=1e-13)
    tc2 = t2 - 1.0 < tc
    v_b, v_c = (0.0, 0.75) if tc2 else (0.1875, 0.5625)
    np.testing.assert_allclose(vx[1], [0.25, v_b, v_c], atol=1e-14)
    # event 3: A (0.25) catches B; their gap opened at rate 0.75 - 0.25 since t = 1
    gap = (t2 - 1.0) * (0.75 - 0.25)
    t3 = t2 + gap / (0.25 - v_b)
    assert t[2] == pytest.approx(t3, rel=1e-12)
    tc3 = (t3 - t2 < tc) or (t3 - 1.0 < tc)
    e3 = 1.0 if tc3 else eta
    g = 0.25 - v_b
    np.testing.assert_allclose(
        vx[2], [0.25 - (1 + e3) / 2 * g, v_b + (1 + e3) / 2 * g, v_c], atol=1e-14
    )
    assert res["tc_events"] == int(tc2) + int(tc3)
    assert res["tc_events"] == {0.0: 0, 0.5: 1, 0.6: 2}[tc]
    assert res["energy_lost"] == pytest.approx(
        kinetic_energy(v0) - kinetic_energy(res["velocities"]), rel=1e-13
    )


# --------------------------------------------------------------------------- many disks


def _check_no_overlap(res, geometry, box):
    for xk in res["event_positions"]:
        assert min_pair_distance(xk, R_DISK, geometry, box) > -1e-9
        if geometry == "circle":
            assert min_wall_distance(xk, R_DISK, box) > -1e-9
        else:
            assert np.all((xk >= 0.0) & (xk < box))


def _check_contacts(res, geometry, box):
    """Every recorded event really is a contact (pair gap or wall gap zero)."""
    for (_, kind, i, j), xk in zip(res["events"], res["event_positions"], strict=True):
        i, j = int(i), int(j)
        if kind == PAIR:
            d = xk[i] - xk[j]
            if geometry == "periodic":
                d = minimum_image(d, box)
            assert abs(math.hypot(*d) - 2.0 * R_DISK) < 1e-9
        else:
            assert abs(math.hypot(*xk[i]) - (box - R_DISK)) < 1e-9


@pytest.mark.parametrize(("geometry", "box"), [("periodic", 10.0), ("circle", 6.0)])
def test_elastic_many_disks_conservation(geometry, box):
    x0, v0 = random_state(30, R_DISK, geometry, box, seed=11)
    x_in, v_in = x0.copy(), v0.copy()
    res = run_reference(x0, v0, R_DISK, geometry, box, n_events=300, record=True)
    np.testing.assert_array_equal(x0, x_in)
    np.testing.assert_array_equal(v0, v_in)
    assert res["events"].shape == (300, 4)
    assert np.all(np.diff(res["events"][:, 0]) >= 0.0)
    assert res["collisions"] + res["wall_collisions"] == 300
    ke0 = kinetic_energy(v0)
    for vk in res["event_velocities"]:
        assert kinetic_energy(vk) == pytest.approx(ke0, rel=1e-12)
    assert res["energy_lost"] == 0.0
    if geometry == "periodic":
        assert res["wall_collisions"] == 0
        np.testing.assert_allclose(res["event_velocities"].sum(axis=1), 0.0, atol=1e-12)
    else:
        assert res["wall_collisions"] > 0
    pair_rows = res["events"][res["events"][:, 1] == PAIR]
    assert np.all(pair_rows[:, 2] < pair_rows[:, 3])
    _check_no_overlap(res, geometry, box)
    _check_contacts(res, geometry, box)


@pytest.mark.parametrize(("geometry", "box"), [("periodic", 10.0), ("circle", 6.0)])
@pytest.mark.parametrize("tc", [0.0, 0.05])
def test_inelastic_many_disks_energy_balance(geometry, box, tc):
    eta = 0.7
    x0, v0 = random_state(30, R_DISK, geometry, box, seed=5)
    res = run_reference(x0, v0, R_DISK, geometry, box, eta=eta, tc=tc, n_events=200, record=True)
    ke0, ke1 = kinetic_energy(v0), kinetic_energy(res["velocities"])
    assert res["energy_lost"] > 0.0
    assert res["energy_lost"] == pytest.approx(ke0 - ke1, rel=1e-11)
    if geometry == "periodic":
        np.testing.assert_allclose(res["velocities"].sum(axis=0), 0.0, atol=1e-12)
    _check_no_overlap(res, geometry, box)
    _check_contacts(res, geometry, box)

    # TC bookkeeping recomputed independently from the event list.
    last = np.full(30, -np.inf)
    n_tc = 0
    for t, kind, i, j in res["events"]:
        if kind == PAIR:
            i, j = int(i), int(j)
            n_tc += (t - last[i] < tc) or (t - last[j] < tc)
            last[i] = last[j] = t
    assert res["tc_events"] == n_tc
    np.testing.assert_array_equal(res["t_last"], last)
    if tc == 0.0:
        assert n_tc == 0
    assert res["collisions"] == int(np.sum(res["events"][:, 1] == PAIR))


def test_tc_infinite_makes_repeat_collisions_elastic():
    x0, v0 = random_state(20, R_DISK, "periodic", 8.0, seed=2)
    res = run_reference(x0, v0, R_DISK, "periodic", 8.0, eta=0.5, tc=math.inf, n_events=150)
    seen = set()
    first_both = 0
    for _, _, i, j in res["events"]:
        first_both += int(i) not in seen and int(j) not in seen
        seen.update((int(i), int(j)))
    assert res["tc_events"] == res["collisions"] - first_both


def test_time_reversal_elastic():
    box = 8.0
    x0, v0 = random_state(20, R_DISK, "periodic", box, seed=7)
    fwd = run_reference(x0, v0, R_DISK, "periodic", box, n_events=40, record=True)
    bwd = run_reference(fwd["positions"], -fwd["velocities"], R_DISK, "periodic", box, n_events=40)
    t_end = fwd["time"]
    # same collisions in reverse order, at mirrored times
    assert _pairs(bwd) == _pairs(fwd)[::-1]
    np.testing.assert_allclose(bwd["events"][:, 0], t_end - fwd["events"][::-1, 0], atol=1e-9)
    # right after the last reversed event we are at the first forward contact with the
    # reversed initial velocities
    d = minimum_image(bwd["positions"] - fwd["event_positions"][0], box)
    np.testing.assert_allclose(d, 0.0, atol=1e-9)
    np.testing.assert_allclose(bwd["velocities"], -v0, atol=1e-9)
