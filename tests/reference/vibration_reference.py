"""Independent high-precision reference: one disk bouncing on a vibrating plate (mpmath).

This module shares no code with ``granulargas._core.vibration``. It works in mpmath at
``DPS`` significant digits and finds each impact by rigorous interval subdivision rather
than by the engine's conservative advancement:

- the gap h(t) = sigma (z(t) - z_w(t)) - r of a disk in free flight under the normal
  gravity g satisfies h'' >= -K on every interval where the wall is smooth, with
  K = |g| + A omega^2 for the sine and K = |g| on one linear piece of the triangle (the
  triangle's corners are made interval ends, so no interval straddles a kink);
- on [a, b] such a function is >= its chord minus K (t - a)(b - t) / 2, so
  min(h(a), h(b)) - K (b - a)^2 / 8 > 0 proves that [a, b] holds no contact;
- otherwise the interval is halved, the left half first, so the first contact is found
  before any later one; a sign change on an interval short enough that h' < 0 throughout
  is refined by mpmath's bracketing root finder (``illinois``);
- flights that stay above the band |z_w - zb| <= A are jumped over with the exact root of
  the parabola against the band's edge.

Semantics (the rule the engine implements): the disk's normal coordinate is
z(t) = z0 + u0 (t - t0) + g (t - t0)^2 / 2; the wall is at zb + A sin(omega t + psi) (sine) or
the triangle wave of rise fraction ``rise`` (-1 -> +1 linearly on phases
[n - rise/2, n + rise/2) of the normalised phase (omega t + psi) / 2 pi, back to -1 on the
rest). At an impact, with relative normal velocity v_rel = u - u_w,
u' = u_w - e' v_rel, e' = 1 if |v_rel| < v_elastic else e.
"""

from __future__ import annotations

from dataclasses import dataclass

import mpmath as mp

DPS = 40


@dataclass(frozen=True)
class Plate:
    """A vibrating wall: z_w(t) = zb + amp f(omega t + phase)."""

    amp: float
    omega: float
    phase: float = 0.0
    wave: str = "sine"  # or "triangle"
    rise: float = 0.5
    zb: float = 0.0
    side: int = 1  # +1 floor, -1 ceiling


def _mpf(x):
    return mp.mpf(x) if not isinstance(x, mp.mpf) else x


def wall(plate: Plate, t):
    """(z_w - zb, dz_w/dt) at time t, in mpmath."""
    a = _mpf(plate.amp)
    w = _mpf(plate.omega)
    th = w * t + _mpf(plate.phase)
    if plate.wave == "sine":
        return a * mp.sin(th), a * w * mp.cos(th)
    rise = _mpf(plate.rise)
    phi = th / (2 * mp.pi) + rise / 2
    f = phi - mp.floor(phi)
    if f < rise:
        return a * (-1 + 2 * f / rise), a * w / (mp.pi * rise)
    return a * (1 - 2 * (f - rise) / (1 - rise)), -a * w / (mp.pi * (1 - rise))


def _breakpoints_after(plate: Plate, t):
    """The triangle's next corner time after t."""
    w = _mpf(plate.omega)
    rise = _mpf(plate.rise)
    phi = (w * t + _mpf(plate.phase)) / (2 * mp.pi) + rise / 2
    n = mp.floor(phi)
    nxt = n + rise if phi - n < rise else n + 1
    tb = (2 * mp.pi * (nxt - rise / 2) - _mpf(plate.phase)) / w
    if tb <= t:
        # t sits on a corner to round-off: the next one
        nxt = nxt + (1 - rise) if nxt == n + rise else nxt + rise
        tb = (2 * mp.pi * (nxt - rise / 2) - _mpf(plate.phase)) / w
    return tb


class Ball:
    """One disk of radius r on a vibrating plate under the normal gravity g, impact by impact."""

    def __init__(self, plate: Plate, g, r, e, v_elastic=0.0, dps: int = DPS):
        self.plate = plate
        self.dps = dps
        with mp.workdps(dps):
            self.g = _mpf(g)
            self.r = _mpf(r)
            self.e = _mpf(e)
            self.v_el = _mpf(v_elastic)
            a = _mpf(plate.amp)
            w = _mpf(plate.omega)
            if plate.wave == "sine":
                self.K = abs(self.g) + a * w * w
            else:
                self.K = abs(self.g)

    # -- the gap along the flight that starts at (t0, z0, u0)
    def _h(self, t0, z0, u0, t):
        s = t - t0
        z = z0 + u0 * s + self.g * s * s / 2
        zw, _ = wall(self.plate, t)
        return self.plate.side * (z - _mpf(self.plate.zb) - zw) - self.r

    def _dh(self, t0, z0, u0, t):
        s = t - t0
        _, vw = wall(self.plate, t)
        return self.plate.side * (u0 + self.g * s - vw)

    def _band_entry(self, t0, z0, u0, t):
        """Earliest time >= t at which the parabola can be inside the wall's band, or None."""
        sd = self.plate.side
        a = _mpf(self.plate.amp)
        s = t - t0
        c = sd * (z0 + u0 * s + self.g * s * s / 2 - _mpf(self.plate.zb)) - self.r - a
        if c <= 0:
            return t
        b = sd * (u0 + self.g * s)
        q = sd * self.g / 2
        # c + b x + q x^2 = 0, first x > 0
        if q == 0:
            return t - c / b if b < 0 else None
        disc = b * b - 4 * q * c
        if disc < 0:
            return None
        roots = sorted([(-b - mp.sqrt(disc)) / (2 * q), (-b + mp.sqrt(disc)) / (2 * q)])
        pos = [x for x in roots if x > 0]
        return t + pos[0] if pos else None

    def _first_root(self, t0, z0, u0, a, b, ha, hb, depth=0):
        if ha <= 0:
            return a
        if min(ha, hb) - self.K * (b - a) ** 2 / 8 > 0:
            return None
        tiny = mp.mpf(10) ** (-(self.dps - 8))
        if hb <= 0 and self._dh(t0, z0, u0, a) + self.K * (b - a) < 0:
            # h' < 0 on all of [a, b] (h'' <= ... is not needed: h' <= h'(a) + K' (b - a)
            # with K' bounding h'' from above, which the sine's K also does)
            return mp.findroot(
                lambda t: self._h(t0, z0, u0, t), (a, b), solver="illinois", tol=tiny**2
            )
        if b - a < tiny:
            return b if hb <= 0 else None
        m = (a + b) / 2
        hm = self._h(t0, z0, u0, m)
        left = self._first_root(t0, z0, u0, a, m, ha, hm, depth + 1)
        if left is not None:
            return left
        return self._first_root(t0, z0, u0, m, b, hm, hb, depth + 1)

    def next_impact(self, t0, z0, u0, t_max):
        """First impact after the flight that leaves (t0, z0, u0); None before ``t_max``.

        Returns ``(t, z, u_before, u_wall)`` at the impact.
        """
        with mp.workdps(self.dps):
            t0 = _mpf(t0)
            z0 = _mpf(z0)
            u0 = _mpf(u0)
            t_max = _mpf(t_max)
            h0 = self._h(t0, z0, u0, t0)
            dh0 = self._dh(t0, z0, u0, t0)
            if h0 <= 0 and dh0 < 0:
                raise ValueError("the disk starts below the wall and approaching it")
            start = t0
            if h0 <= mp.mpf(10) ** (-(self.dps - 10)):
                if dh0 <= 0:
                    raise ValueError("the disk rests on the wall")
                # leaving from contact: h >= dh0 s - K s^2 / 2 > 0 on (0, 2 dh0 / K)
                start = t0 + dh0 / self.K
                if self.plate.wave == "triangle":
                    # the bound needs a smooth wall: stop at the next corner
                    start = min(start, _breakpoints_after(self.plate, t0))
            w = _mpf(self.plate.omega)
            step = 2 * mp.pi / w / 8 if w > 0 else mp.mpf("0.05")
            a = start
            while a < t_max:
                entry = self._band_entry(t0, z0, u0, a)
                if entry is None:
                    return None
                a = max(a, entry)
                b = a + step
                if self.plate.wave == "triangle":
                    b = min(b, _breakpoints_after(self.plate, a))
                ha = self._h(t0, z0, u0, a)
                hb = self._h(t0, z0, u0, b)
                root = self._first_root(t0, z0, u0, a, b, ha, hb)
                if root is not None:
                    s = root - t0
                    z = z0 + u0 * s + self.g * s * s / 2
                    _, vw = wall(self.plate, root)
                    return root, z, u0 + self.g * s, vw
                a = b
            return None

    def collide(self, u, uw):
        """Normal velocity after the impact (the rule in the module docstring)."""
        with mp.workdps(self.dps):
            rel = u - uw
            ee = 1 if abs(rel) < self.v_el else self.e
            return uw - ee * rel

    def run(self, t0, z0, u0, n_impacts, t_max):
        """The sequence of impacts ``[(t, z, u_before, u_wall, u_after), ...]``."""
        out = []
        t, z, u = _mpf(t0), _mpf(z0), _mpf(u0)
        for _ in range(n_impacts):
            hit = self.next_impact(t, z, u, t_max)
            if hit is None:
                break
            t, z, ub, uw = hit
            u = self.collide(ub, uw)
            out.append((t, z, ub, uw, u))
        return out
