"""Locals: a vibrating wall, its motion, its contact-time solver and its collision rule.

A vibrating side is a flat wall normal to a coordinate axis ("z": y for a floor or a ceiling,
x for a left or right side) whose position along that axis is

    z_w(t) = zb + A f(omega t + psi)

with f one of two periodic waveforms of unit amplitude:

- ``WAVE_SINE`` (0): f(theta) = sin(theta);
- ``WAVE_TRIANGLE`` (1): piecewise linear, rising from -1 to +1 during the fraction ``rise`` of
  each period and falling back during the rest; f = 0 rising at theta = 0 as the sine
  (``rise = 0.5`` is the symmetric triangle, ``rise -> 1`` a sawtooth; 0 < rise < 1 keeps both
  speeds finite, so a wall never jumps into a disk).

A disk of radius r with normal coordinate z(t) = z0 + u0 (t - t0) + g (t - t0)^2 / 2 (g the
normal component of gravity, possibly 0) stays on the open side of the wall; with the side
``sigma`` = +1 for a floor (the disk above the wall: z >= z_w + r) and -1 for a ceiling (the
disk below: z <= z_w - r), the gap is

    h(t) = sigma (z(t) - z_w(t)) - r >= 0.

:func:`contact_time` returns the first time after t0 at which h reaches 0 with the disk
approaching (dh/dt < 0), or inf when there is none before a horizon. It is robust by
construction: it only ever advances through intervals proved free of contact. Writing
h = p - w, with p the disk's exact parabola about the wall's mean line and w = sigma (z_w - zb)
the wall's excursion, three rigorous lower bounds hold for s >= 0:

- amplitude: w <= A, so h(tau + s) >= p(tau + s) - A;
- speed: w' <= A omega, so h(tau + s) >= h + (p' - A omega) s + sigma g s^2 / 2;
- curvature: w'' <= A omega^2, so h(tau + s) >= h + h' s + (sigma g - A omega^2) s^2 / 2.

Each is a quadratic in s whose first root is a time before which no contact can happen, so the
solver steps by the largest of the three (the amplitude bound jumps exactly over a flight that
does not reach the wall's band; the curvature bound converges quadratically onto a simple
root, as Newton's method from the safe side). For the triangle the gap is an exact quadratic on
each linear piece of the wall, solved in closed form piece by piece. Round-off: the gap is
known to within ``gap_tolerance`` (a bound on the float error of h); a gap below it with the
disk approaching is a contact, a gap below it with the disk leaving (just after a hit) is
stepped over by the leaving bound, so the contact just executed is never returned again.

:func:`wall_collision` is the collision rule in the wall's frame: the normal relative
velocity is reversed and multiplied by the wall's restitution e, or by 1 when the approach is
slower than ``v_elastic`` (the collapse remedy against the wall: with e < 1 and no threshold a
ball chatters into rest on the plate in a finite time, which a parabolic-flight engine cannot
carry; with the threshold it keeps hopping with relative speeds below about ``v_elastic``,
riding the plate within a gap of order v_elastic^2 / |g|).

Everything here is pure arithmetic on scalars (Numba, no state).
"""

import math

import numba as nb

INF = math.inf
EPS = 2.220446049250313e-16
TWO_PI = 2.0 * math.pi

WAVE_SINE = 0
WAVE_TRIANGLE = 1


@nb.njit(cache=True, inline="always")
def _tri_piece(t, omega, phase, rise):
    """Index n, kind (0 rising, 1 falling) and start/end times of the triangle piece at t.

    The normalised phase phi = (omega t + phase) / 2 pi + rise / 2 has its rising pieces on
    [n, n + rise) and its falling ones on [n + rise, n + 1).
    """
    phi = (omega * t + phase) / TWO_PI + 0.5 * rise
    n = math.floor(phi)
    kind = 0 if phi - n < rise else 1
    return n, kind


@nb.njit(cache=True, inline="always")
def _tri_times(n, kind, omega, phase, rise):
    """Start and end times of piece (n, kind) of the triangle wave."""
    if kind == 0:
        p0 = n
        p1 = n + rise
    else:
        p0 = n + rise
        p1 = n + 1.0
    t0 = (TWO_PI * (p0 - 0.5 * rise) - phase) / omega
    t1 = (TWO_PI * (p1 - 0.5 * rise) - phase) / omega
    return t0, t1


@nb.njit(cache=True, _nrt=False)
def wall_motion(t, amp, omega, phase, wave, rise):
    """Excursion and velocity of a vibrating wall at time t.

    Parameters
    ----------
    t : float
        Time.
    amp, omega, phase : float
        Amplitude A >= 0, angular frequency omega >= 0 and phase psi of the motion.
    wave : int
        ``WAVE_SINE`` or ``WAVE_TRIANGLE``.
    rise : float
        Triangle only: fraction of the period spent rising, 0 < rise < 1.

    Returns
    -------
    (float, float)
        z_w(t) - zb = A f(omega t + psi) and its time derivative.
    """
    if amp == 0.0 or omega == 0.0:
        if wave == WAVE_SINE:
            return amp * math.sin(phase), 0.0
        return amp * _tri_value(phase, rise), 0.0
    if wave == WAVE_SINE:
        th = omega * t + phase
        return amp * math.sin(th), amp * omega * math.cos(th)
    phi = (omega * t + phase) / TWO_PI + 0.5 * rise
    n = math.floor(phi)
    f = phi - n
    if f < rise:
        return amp * (-1.0 + 2.0 * f / rise), amp * omega / (math.pi * rise)
    return amp * (1.0 - 2.0 * (f - rise) / (1.0 - rise)), -amp * omega / (math.pi * (1.0 - rise))


@nb.njit(cache=True, inline="always")
def _tri_value(theta, rise):
    phi = theta / TWO_PI + 0.5 * rise
    f = phi - math.floor(phi)
    if f < rise:
        return -1.0 + 2.0 * f / rise
    return 1.0 - 2.0 * (f - rise) / (1.0 - rise)


@nb.njit(cache=True, inline="always")
def first_descent(c, b, a):
    """First s >= 0 at which c + b s + a s^2 / 2 falls through 0 (derivative <= 0 there), inf if
    it never does.

    A value already <= 0 with a negative slope falls through at once (0). A value <= 0 with a
    non-negative slope is a disk leaving the wall (round-off just after a hit): its rise
    through 0 is not a descent, and the later descent, if any, is returned. Roots are taken in
    the cancellation-free form.
    """
    if c <= 0.0 and b < 0.0:
        return 0.0
    ha = 0.5 * a
    if ha == 0.0:
        if b < 0.0:
            return -c / b
        return INF
    disc = b * b - 4.0 * ha * c
    if disc < 0.0:
        # no real root: a concave quadratic always has two, so this is a convex one that
        # stays above zero (or round-off at a grazing minimum)
        if ha < 0.0:
            disc = 0.0
        else:
            return INF
    sq = math.sqrt(disc)
    q = -0.5 * (b + sq) if b >= 0.0 else -0.5 * (b - sq)
    # the two roots, q / ha and c / q (q == 0 only when b == 0 and c == 0)
    r1 = q / ha
    r2 = c / q if q != 0.0 else 0.0
    lo = r1 if r1 < r2 else r2
    hi = r1 if r1 >= r2 else r2
    if ha < 0.0:
        # concave: the descent is through the larger root
        return hi if hi > 0.0 else 0.0
    # convex: the descent is through the smaller root, in the future only while b < 0
    if b >= 0.0:
        return INF
    return lo if lo > 0.0 else 0.0


@nb.njit(cache=True, inline="always")
def gap_tolerance(z0, u0, g, tau, zb, r, amp, omega, t, phase):
    """A bound on the float error of the computed gap h at t = t0 + tau (absolute units).

    Sums the magnitudes of every term that enters h (disk parabola, wall offset, radius) and
    the wall's phase error A * eps * (|omega t| + |psi|); eight ulps of that sum cover the few
    roundings of each term.
    """
    s = (
        abs(z0)
        + abs(zb)
        + r
        + amp
        + abs(u0) * tau
        + 0.5 * abs(g) * tau * tau
        + amp * (abs(omega * t) + abs(phase))
    )
    return 8.0 * EPS * s


@nb.njit(cache=True, _nrt=False)
def contact_time(t0, z0, u0, g, side, zb, r, amp, omega, phase, wave, rise, horizon):
    """First time t > t0 at which a disk meets a vibrating wall while approaching it.

    Parameters
    ----------
    t0 : float
        Time at which the disk's normal coordinate is ``z0`` and its normal velocity ``u0``.
    z0, u0, g : float
        The disk's normal coordinate z(t) = z0 + u0 (t - t0) + g (t - t0)^2 / 2 (g: the normal
        component of gravity along the same axis, possibly 0).
    side : int
        +1 for a floor (the disk stays at z >= z_w + r), -1 for a ceiling (z <= z_w - r).
    zb : float
        Mean position of the wall on the axis.
    r : float
        The disk's radius (contact distance from the wall).
    amp, omega, phase, wave, rise : float, float, float, int, float
        The wall's motion (see :func:`wall_motion`).
    horizon : float
        Latest time of interest: a contact after it is not searched for (inf is returned),
        so the caller bounds the work by its next other event.

    Returns
    -------
    float
        The contact time (>= t0; t0 itself only for a disk found overlapping the wall by
        round-off while approaching it), or inf.
    """
    if wave == WAVE_TRIANGLE and amp > 0.0 and omega > 0.0:
        return _contact_triangle(t0, z0, u0, g, side, zb, r, amp, omega, phase, rise, horizon)
    return _contact_smooth(t0, z0, u0, g, side, zb, r, amp, omega, phase, wave, rise, horizon)


@nb.njit(cache=True, _nrt=False)
def _contact_smooth(t0, z0, u0, g, side, zb, r, amp, omega, phase, wave, rise, horizon):
    """Sine wave (or a wall at rest) by conservative advancement on three lower bounds."""
    sg = side * g
    dz = side * (z0 - zb) - r  # gap to the mean line at t0
    su = side * u0
    aw = amp * omega  # bound on |w'|
    kw = aw * omega  # bound on |w''|
    tau = 0.0
    while True:
        t = t0 + tau
        if t > horizon:
            return INF
        p = dz + tau * (su + 0.5 * sg * tau)
        dp = su + sg * tau
        if omega == 0.0 or amp == 0.0:
            if wave == WAVE_SINE:
                w = side * amp * math.sin(phase)
            else:
                w = side * amp * _tri_value(phase, rise)
            dw = 0.0
        else:
            th = omega * t + phase
            w = side * amp * math.sin(th)
            dw = side * aw * math.cos(th)
        h = p - w
        dh = dp - dw
        tol = gap_tolerance(z0, u0, g, tau, zb, r, amp, omega, t, phase)
        c = h - tol
        if c <= 0.0:
            if dh < 0.0:
                if h > 0.0 and tau > 0.0:
                    # one Newton step onto the root, taken only where it cannot overshoot
                    # by more than the round-off of h (K d^2 / 2 <= tol)
                    d = -h / dh
                    if 0.5 * (kw + abs(sg)) * d * d <= tol:
                        return t0 + (tau + d)
                return t
            # leaving or grazing within round-off: the gap is taken as 0 and only the
            # leaving bound (speed dh, worst curvature) says how long it stays open
            s = first_descent(0.0, dh, sg - kw)
            if s == 0.0 or s == INF:
                # dh == 0 exactly on a wall at rest or pressed flat: the smallest step
                # that moves the clock (a resting disk is an inelastic collapse)
                s = 4.0 * EPS * (abs(t) + 1.0) if s == 0.0 else s
            if s == INF:
                return INF
        else:
            # inside the band the amplitude bound says nothing (0); above it, it is the
            # exact time of entry, inf when the flight never comes back to the band
            ca = p - amp - tol
            s_amp = first_descent(ca, dp, sg) if ca > 0.0 else 0.0
            if s_amp == INF:
                return INF
            s_vel = first_descent(c, dp - aw, sg)
            s_cur = first_descent(c, dh, sg - kw)
            s = s_amp
            if s_vel > s:
                s = s_vel
            if s_cur > s:
                s = s_cur
        tn = tau + s
        if tn == tau:
            # the step is below the clock's resolution: the contact is here to round-off
            tn = tau + 4.0 * EPS * (abs(t) + abs(tau) + 1.0)
        tau = tn


@nb.njit(cache=True, _nrt=False)
def _contact_triangle(t0, z0, u0, g, side, zb, r, amp, omega, phase, rise, horizon):
    """Triangle wave: exact quadratic roots on each linear piece, pieces in order."""
    sg = side * g
    dz = side * (z0 - zb) - r
    su = side * u0
    n, kind = _tri_piece(t0, omega, phase, rise)
    first = True
    t = t0
    while True:
        if t > horizon:
            return INF
        tau = t - t0
        p = dz + tau * (su + 0.5 * sg * tau)
        dp = su + sg * tau
        tol = gap_tolerance(z0, u0, g, tau, zb, r, amp, omega, t, phase)
        if not first:
            # jump over flights that stay above the wall's band
            ca = p - amp - tol
            s_amp = first_descent(ca, dp, sg) if ca > 0.0 else 0.0
            if s_amp == INF:
                return INF
            if s_amp > 0.0:
                tn = t + s_amp
                n2, k2 = _tri_piece(tn, omega, phase, rise)
                if n2 > n or (n2 == n and k2 > kind):
                    n = n2
                    kind = k2
                    t = tn
                    continue
        ta, tb = _tri_times(n, kind, omega, phase, rise)
        if tb <= t:
            # round-off put t at (or past) the end of the piece: go to the next one
            if kind == 0:
                kind = 1
            else:
                kind = 0
                n += 1
            first = False
            continue
        # the wall on this piece: w = side * amp * (f_a + slope (t' - ta)), exactly linear
        if kind == 0:
            fa = -1.0
            fb = 1.0
        else:
            fa = 1.0
            fb = -1.0
        slope = (fb - fa) / (tb - ta)
        w = side * amp * (fa + slope * (t - ta))
        dw = side * amp * slope
        h = p - w
        dh = dp - dw
        if first:
            first = False
            c = h if h > tol else (h if dh < 0.0 else 0.0)
            if h <= tol and dh < 0.0:
                return t
        else:
            c = h
        s = first_descent(c, dh, sg)
        if t + s <= tb:
            return t + s if t + s <= horizon else INF
        t = tb
        if kind == 0:
            kind = 1
        else:
            kind = 0
            n += 1


@nb.njit(cache=True, inline="always")
def wall_collision(un, uw, side, e, v_elastic):
    """Normal velocity after a hit on a moving wall, and the energy exchanged (per unit mass).

    Parameters
    ----------
    un : float
        The disk's normal velocity (lab frame, along +z) at contact.
    uw : float
        The wall's velocity at contact.
    side : int
        +1 floor, -1 ceiling (as in :func:`contact_time`).
    e : float
        The wall's restitution, 0 <= e <= 1.
    v_elastic : float
        Approaches slower than this (relative normal speed) are elastic; 0 for none.

    Returns
    -------
    (float, float, float)
        ``(un', work, dissipated)``: the new normal velocity un' = uw - e' (un - uw), the work
        done by the wall m (un' - un) uw and the energy lost in the wall's frame
        m (1 - e'^2) (un - uw)^2 / 2, with m = 1: the kinetic energy changes by
        work - dissipated. A disk not approaching the wall (a grazing hit found leaving by
        round-off) is returned unchanged with zero work.
    """
    rel = un - uw
    if side * rel >= 0.0:
        return un, 0.0, 0.0
    ee = 1.0 if abs(rel) < v_elastic else e
    un2 = uw - ee * rel
    return un2, (un2 - un) * uw, 0.5 * (1.0 - ee * ee) * rel * rel
