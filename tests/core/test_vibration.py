"""The vibrating wall: its motion, contact solver and collision rule.

The solver is checked impact by impact against the independent mpmath reference
(tests/reference/vibration_reference.py: rigorous interval subdivision at 40 digits) on the
bouncing-ball problem, one disk on a vibrated plate under gravity, and against dense sampling
of the gap from random states.

Tolerances. The float64 gap h is known to within ``gap_tolerance`` (tol, a few ulps of the
magnitudes of its terms), so a contact time is determined to within tol / |v_rel| (v_rel the
normal approach speed in the wall's frame): each impact time must agree to
1e-9 * (flight time) + 64 tol / |v_rel|, the velocity at impact to 1e-9 (|u| + A omega) +
64 tol / (flight time) (the slope error of the same rounding). The one-step comparison starts
each prediction from the reference's own state, so the chaos of the bouncing-ball map
(errors growing by a factor per impact) does not enter.
"""

import math

import mpmath as mp
import numpy as np
import pytest

from granulargas._core import vibration as V
from tests.reference.vibration_reference import Ball, Plate

WAVES = {"sine": V.WAVE_SINE, "triangle": V.WAVE_TRIANGLE}


def _wall_np(t, amp, omega, phase, wave, rise):
    """Vectorised wall excursion (NumPy), written from the definitions in the module docs."""
    th = omega * t + phase
    if wave == V.WAVE_SINE or amp == 0.0 or omega == 0.0:
        if wave == V.WAVE_SINE:
            return amp * np.sin(th)
    phi = th / (2 * np.pi) + 0.5 * rise
    f = phi - np.floor(phi)
    return np.where(
        f < rise, amp * (-1.0 + 2.0 * f / rise), amp * (1.0 - 2.0 * (f - rise) / (1.0 - rise))
    )


def _one_step(plate, g, r, e, v_el, z0, u0, n):
    """Reference impacts, and the solver's prediction of each from the reference's state."""
    ball = Ball(plate, g, r, e, v_el)
    ref = ball.run(0.0, z0, u0, n, 1e7)
    assert len(ref) == n
    wave = WAVES[plate.wave]
    t, z, u = 0.0, z0, u0
    rows = []
    for tr, zr, ubr, uwr, uar in ref:
        tc = V.contact_time(
            t, z, u, g, plate.side, plate.zb, r, plate.amp, plate.omega, plate.phase,
            wave, plate.rise, math.inf,
        )  # fmt: skip
        s = tc - t
        zc = z + u * s + 0.5 * g * s * s
        tol = V.gap_tolerance(
            z, u, g, s, plate.zb, r, plate.amp, plate.omega, tc, plate.phase
        )  # fmt: skip
        rows.append((t, tc, float(tr), u + g * s, float(ubr), float(uwr), zc, float(zr), tol))
        t, z, u = float(tr), float(zr), float(uar)
    return rows


CASES = [
    # (amp, omega, e, v_elastic, wave, rise, z0): Gamma = A omega^2 / |g|
    (0.1, 5.0, 0.9, 0.0, "sine", 0.5, 2.0),  # Gamma 2.5, chaotic bouncing
    (0.1, 5.0, 1.0, 0.0, "sine", 0.5, 2.0),  # elastic: energy pumped up
    (0.01, 100.0, 0.8, 0.0, "sine", 0.5, 2.0),  # Gamma 100
    (1e-4, 1e4, 0.9, 0.0, "sine", 0.5, 1.0),  # Gamma 1e4: high frequency
    (0.1, 5.0, 0.9, 0.0, "triangle", 0.3, 2.0),
    (0.1, 5.0, 0.7, 0.0, "triangle", 0.5, 2.0),
    (1e-4, 1e4, 0.9, 0.0, "triangle", 0.8, 1.0),
    (0.05, 3.0, 0.5, 1e-3, "sine", 0.5, 2.0),  # Gamma 0.45: settles, hops below v_elastic
]


@pytest.mark.parametrize(("amp", "omega", "e", "v_el", "wave", "rise", "z0"), CASES)
def test_impacts_match_high_precision_reference(amp, omega, e, v_el, wave, rise, z0):
    plate = Plate(amp, omega, 0.3, wave, rise)
    g, r = -1.0, 0.5
    rows = _one_step(plate, g, r, e, v_el, z0, 0.0, 200)
    for t, tc, tr, ub, ubr, uwr, zc, zr, tol in rows:
        flight = tr - t
        vrel = abs(ubr - uwr)
        assert abs(tc - tr) <= 1e-9 * flight + 64 * tol / vrel, (t, tc, tr)
        assert abs(ub - ubr) <= 1e-9 * (abs(ubr) + amp * omega) + 64 * tol / flight
        assert abs(zc - zr) <= 1e-9 * (abs(zr) + 1.0)


def test_ceiling_mirrors_floor():
    """A ceiling with gravity pointing at it is the floor mirrored: z -> -z."""
    g, r = 1.0, 0.5
    plate = Plate(0.1, 5.0, 0.3, "sine", 0.5, zb=0.0, side=-1)
    rows = _one_step(plate, g, r, 0.9, 0.0, -2.0, 0.0, 100)
    for t, tc, tr, _ub, ubr, uwr, _zc, _zr, tol in rows:
        assert abs(tc - tr) <= 1e-9 * (tr - t) + 64 * tol / abs(ubr - uwr)
    # the same trajectory mirrored on a floor (amplitude -A is A with phase + pi); the float
    # phase 0.3 + pi differs from the exact one by ~1e-16, which the chaotic map amplifies by
    # a factor of order 10 per impact: compare the first 10 impacts
    mirror = _one_step(Plate(0.1, 5.0, 0.3 + math.pi), -1.0, r, 0.9, 0.0, 2.0, 0.0, 10)
    for a, b in zip(rows[:10], mirror, strict=True):
        assert abs(a[2] - b[2]) <= 1e-9 * b[2]


def test_collapse_without_threshold_is_geometric_and_never_repeats():
    """e < 1, Gamma < 1, no threshold: the ball chatters into rest on the plate.

    The impacts accumulate at a finite time (inelastic collapse against the wall); the solver
    follows the reference while the approach speed is well above round-off, and then still
    returns strictly increasing times with the disk never below the plate. An engine sees the
    accumulation as a stall; the ``v_elastic`` threshold is its remedy (next test).
    """
    amp, omega, e, g, r = 0.05, 3.0, 0.5, -1.0, 0.5
    plate = Plate(amp, omega, 0.3)
    rows = _one_step(plate, g, r, e, 0.0, 2.0, 0.0, 30)
    flights = []
    for t, tc, tr, _ub, ubr, uwr, _zc, _zr, tol in rows:
        vrel = abs(ubr - uwr)
        if vrel > 1e-6:
            assert abs(tc - tr) <= 1e-9 * (tr - t) + 64 * tol / vrel
        flights.append(tr - t)
    # flights shrink by about e per impact once the hops are short against the period
    ratios = np.array(flights[-10:]) / np.array(flights[-11:-1])
    assert np.all(np.abs(ratios - e) < 0.05)
    # the float solver carried on alone: increasing times, never below the plate
    t, z, u = rows[-1][2], rows[-1][7], 0.0
    _, uw = V.wall_motion(t, amp, omega, 0.3, V.WAVE_SINE, 0.5)
    u = float(Ball(plate, g, r, e).collide(mp.mpf(rows[-1][4]), mp.mpf(rows[-1][5])))
    stuck = 0
    for _ in range(200):
        tc = V.contact_time(t, z, u, g, 1, 0.0, r, amp, omega, 0.3, V.WAVE_SINE, 0.5, t + 10)
        _, uw = V.wall_motion(t, amp, omega, 0.3, V.WAVE_SINE, 0.5)
        if u - uw > 1e-13:
            # hops longer than the clock's resolution: strictly later
            assert t < tc < math.inf
        else:
            # collapsed below the clock's resolution: the clock stops (an engine's stall)
            assert t <= tc < math.inf
            stuck += tc == t
        s = tc - t
        z, ub = z + u * s + 0.5 * g * s * s, u + g * s
        zw, uw = V.wall_motion(tc, amp, omega, 0.3, V.WAVE_SINE, 0.5)
        assert z - r - zw >= -1e-12
        u, _, _ = V.wall_collision(ub, uw, 1, e, 0.0)
        t = tc
    assert stuck > 0


def test_threshold_keeps_a_settled_ball_riding_the_plate():
    """With v_elastic the settled ball hops on the plate forever: no stall, never below it.

    Gamma = 0.5 < 1: the plate never pulls away faster than gravity, so the relative motion
    has h'' in [-|g| (1 + Gamma), -|g| (1 - Gamma)]; a hop leaving at speed v lasts at least
    2 v / (|g| (1 + Gamma)) and rises at most v^2 / (2 |g| (1 - Gamma)).
    """
    amp, omega, e, g, r, v_el = 0.05, math.sqrt(10.0), 0.5, -1.0, 0.5, 1e-3
    gam = amp * omega**2 / abs(g)
    t, z, u = 0.0, 1.0, 0.0
    n = 0
    vout = []
    while t < 30.0:
        tc = V.contact_time(t, z, u, g, 1, 0.0, r, amp, omega, 0.0, V.WAVE_SINE, 0.5, math.inf)
        assert t < tc < math.inf
        s = tc - t
        # dense check of this flight: never below the plate
        ts = np.linspace(t, tc, 64)
        gap = z + u * (ts - t) + 0.5 * g * (ts - t) ** 2 - r - _wall_np(ts, amp, omega, 0, 0, 0.5)
        assert gap.min() >= -1e-12
        z, ub = z + u * s + 0.5 * g * s * s, u + g * s
        _, uw = V.wall_motion(tc, amp, omega, 0.0, V.WAVE_SINE, 0.5)
        u, _, _ = V.wall_collision(ub, uw, 1, e, v_el)
        vout.append(u - uw)
        if t > 20.0:
            assert gap.max() <= 1.1 * (u - uw) ** 2 / (2 * abs(g) * (1 - gam)) + 1e-12
        t = tc
        n += 1
    vout = np.array(vout[len(vout) // 2 :])
    # settled: hops leave below the threshold and do not creep to zero
    assert vout.max() < 1.5 * v_el
    assert np.median(vout) > 0.1 * v_el
    assert n < 30.0 * abs(g) * (1 + gam) / (2 * 0.01 * v_el)


def test_never_misses_a_contact_against_dense_sampling():
    """Random states and walls: no sampled contact before the returned time, a real contact at
    it (gap 0 to round-off, approaching), and none up to the horizon when inf is returned."""
    rng = np.random.default_rng(11)
    for _ in range(400):
        wave = int(rng.integers(2))
        rise = float(rng.uniform(0.05, 0.95))
        amp = float(rng.choice([0.0, 10 ** rng.uniform(-4, 0)]))
        omega = float(10 ** rng.uniform(-2, 4))
        phase = float(rng.uniform(-10, 10))
        g = float(rng.choice([0.0, -1.0, 1.0, -(10 ** rng.uniform(-2, 2))]))
        side = int(rng.choice([1, -1]))
        zb, r = float(rng.uniform(-3, 3)), float(rng.uniform(0.1, 1.0))
        t0 = float(rng.uniform(0, 100))
        w0 = _wall_np(np.array([t0]), amp, omega, phase, wave, rise)[0]
        gap0 = float(rng.choice([0.0, 10 ** rng.uniform(-6, 0.5)]))
        z0 = zb + w0 + side * (r + gap0)
        u0 = float(rng.normal(0, 1)) * float(rng.choice([1e-3, 1.0, 3.0]))
        if gap0 == 0.0:
            # on the wall just after a hit: leaving it
            _, uw0 = V.wall_motion(t0, amp, omega, phase, wave, rise)
            u0 = uw0 + side * abs(u0)
        horizon = t0 + min(20.0, 50 * 2 * math.pi / omega)
        tc = V.contact_time(t0, z0, u0, g, side, zb, r, amp, omega, phase, wave, rise, horizon)
        assert tc > t0
        end = min(tc, horizon)
        ts = np.linspace(t0, end, 20001)
        s = ts - t0
        gap = (
            side
            * (z0 + u0 * s + 0.5 * g * s * s - zb - _wall_np(ts, amp, omega, phase, wave, rise))
            - r
        )
        tol = 64 * V.gap_tolerance(z0, u0, g, end - t0, zb, r, amp, omega, end, phase)
        assert gap.min() >= -tol, (wave, amp, omega, g, side, tc)
        if tc < math.inf:
            assert abs(gap[-1]) <= tol
            s = tc - t0
            _, uw = V.wall_motion(tc, amp, omega, phase, wave, rise)
            assert side * (u0 + g * s - uw) <= 1e-12 * (abs(u0) + abs(uw) + abs(g) * s)


def test_contact_just_executed_is_not_returned_again():
    """Starting on the wall: leaving gives a later contact (or inf), approaching gives t0."""
    amp, omega, phase, r = 0.2, 7.0, 0.1, 0.5
    for wave in (V.WAVE_SINE, V.WAVE_TRIANGLE):
        for t0 in np.linspace(0.0, 2.0, 37):
            zw, uw = V.wall_motion(t0, amp, omega, phase, wave, 0.4)
            z0 = zw + r
            up = V.contact_time(
                t0, z0, uw + 0.7, -1.0, 1, 0.0, r, amp, omega, phase, wave, 0.4, 1e9
            )
            assert t0 < up < math.inf
            down = V.contact_time(
                t0, z0, uw - 0.7, -1.0, 1, 0.0, r, amp, omega, phase, wave, 0.4, 1e9
            )
            assert down == t0


def test_horizon_and_flights_that_never_return():
    # no gravity, leaving: never comes back
    assert V.contact_time(0.0, 2.0, 1.0, 0.0, 1, 0.0, 0.5, 0.1, 3.0, 0.0, 0, 0.5, 1e9) == math.inf
    # falls back at about t = 2 + ...: beyond a horizon of 1 -> inf, within 10 -> finite
    args = (0.0, 2.0, 0.0, -1.0, 1, 0.0, 0.5, 0.1, 3.0, 0.0, 0, 0.5)
    assert V.contact_time(*args, 1.0) == math.inf
    assert 1.0 < V.contact_time(*args, 10.0) < 10.0
    # a wall at rest: the exact parabola root
    tc = V.contact_time(0.0, 2.0, 0.0, -1.0, 1, 0.0, 0.5, 0.0, 3.0, 0.0, 0, 0.5, 1e9)
    assert tc == pytest.approx(math.sqrt(3.0), rel=1e-15)


def test_wall_motion_waveforms():
    t = np.linspace(-3.0, 3.0, 4001)
    amp, omega, phase = 0.3, 2.5, 0.7
    for wave, rise in ((V.WAVE_SINE, 0.5), (V.WAVE_TRIANGLE, 0.5), (V.WAVE_TRIANGLE, 0.2)):
        z = np.array([V.wall_motion(x, amp, omega, phase, wave, rise)[0] for x in t])
        v = np.array([V.wall_motion(x, amp, omega, phase, wave, rise)[1] for x in t])
        assert np.all(np.abs(z) <= amp * (1 + 1e-15))
        assert z.max() > 0.99 * amp and z.min() < -0.99 * amp
        # the velocity is the derivative (central differences away from the corners)
        dz = np.gradient(z, t)
        smooth = np.abs(np.gradient(v, t)) < 10 * amp * omega**2
        assert np.allclose(dz[1:-1][smooth[1:-1]], v[1:-1][smooth[1:-1]], atol=1e-3)
        # zero and rising at theta = 0
        z0, v0 = V.wall_motion(-phase / omega, amp, omega, phase, wave, rise)
        assert abs(z0) < 1e-12 and v0 > 0
    # the triangle's speeds: up 2A over rise * period, down over the rest
    _, vup = V.wall_motion(-phase / omega, amp, omega, phase, V.WAVE_TRIANGLE, 0.2)
    assert vup == pytest.approx(2 * amp / (0.2 * 2 * math.pi / omega))


def test_wall_collision_rule_and_energy():
    rng = np.random.default_rng(3)
    for _ in range(200):
        un, uw = rng.normal(0, 2, 2)
        side = 1 if un - uw < 0 else -1  # approaching from whichever side
        e = float(rng.uniform(0, 1))
        un2, work, diss = V.wall_collision(un, uw, side, e, 0.0)
        # in the wall frame the normal velocity is reversed and scaled by e
        assert un2 - uw == pytest.approx(-e * (un - uw), rel=1e-13, abs=1e-15)
        assert 0.5 * (un2**2 - un**2) == pytest.approx(work - diss, rel=1e-12, abs=1e-14)
        assert diss >= 0.0
        # a disk leaving the wall is left as it is
        assert V.wall_collision(un, uw, -side, e, 0.0) == (un, 0.0, 0.0)
    # the threshold: slower approaches are elastic
    un2, _, diss = V.wall_collision(0.1, 0.3, 1, 0.5, 0.5)
    assert un2 == pytest.approx(0.5) and diss == 0.0
    # an elastic wall moving into the disk gives it energy
    un2, work, diss = V.wall_collision(-1.0, 0.5, 1, 1.0, 0.0)
    assert un2 == pytest.approx(2.0) and work == pytest.approx(1.5) and diss == 0.0
