"""Slow, independent NumPy reference for hard disks in a box with walls per side and gravity.

A brute-force implementation written from the definitions, used to check the engine's box
(cell grid per axis, per-side walls, parabolic flights) event by event on small systems. It
shares no code with the engine: one global clock, every pair and wall time recomputed from
scratch after each event (O(N^2)), no cells, no local times, no heap.

Semantics (equal radius ``r``, unit mass)
-----------------------------------------
Box
    ``[0, W] x [0, H]``. An axis is periodic (positions kept in ``[0, extent)``, pair
    separations by the minimum image along it) or has a wall on each side; a disk centre stays
    within ``[r, W - r]`` (``[r, H - r]``) on a walled axis.
Gravity
    Every disk has the acceleration ``g``: between events ``x(t) = x + v t + g t^2 / 2``,
    ``v(t) = v + g t``. Relative motion is straight, so pair times are those without gravity.
Pair collision time and rule
    As :mod:`tests.reference.edmd_reference`: ``b = dr.dv < 0`` and ``disc = b^2 - |dv|^2 c
    >= 0`` give ``c / (-b + sqrt(disc))``; v_i' = v_i - (1+e)/2 g_n n, TC model with ``tc``.
Wall time
    For side s with outward normal ``n`` and contact plane at distance ``d`` from the centre
    (``x - r`` for the left side, ...), the gap ``d - u t - a t^2 / 2`` with ``u = v.n``,
    ``a = g.n`` is zero at the real roots of ``a/2 t^2 + u t - d = 0`` (``t = d / u`` if
    ``a = 0``); a root counts if it is > 0 and the disk moves into the wall there,
    ``u + a t > 0``. The earliest over sides and roots is the disk's wall time.
Wall rules (``v_n = v.n > 0`` before)
    ``elastic``: v' = v - 2 v_n n. ``inelastic``: v' = v - (1 + e_w) v_n n.
    ``thermal`` at T_w: u = sqrt(T_w) sqrt(2 E), E = ``rng.standard_exponential()``, then
    w = sqrt(T_w) ``rng.standard_normal()``, v' = -u n + w t with t = (-n_y, n_x).
    ``kick``: elastic, then v' -= k n with k = s |N| (``halfnormal``, N =
    ``rng.standard_normal()``), s (``fixed``) or s E (``exponential``).
Mixtures and rough disks (``radii``, ``masses``, ``omega``, ``inertia``, ``beta``)
    Per-disk radius r_i: pair contact at |dr| = r_i + r_j, side gaps ``x - r_i``, ...
    The pair impulse is found generically by
    :func:`tests.reference.edmd_reference.collide_general` (contact velocities by numpy cross
    products, the 2 x 2 impulse-response matrix from unit impulses, a linear solve) so that
    the normal and tangential contact velocities become -e g_n and -beta g_t; smooth disks
    (beta = -1) get no torque. The sides are smooth and act on velocities (a kick is a
    velocity kick, the thermal wall draws at T_w / m_i); energies are weighted by m_i.
Event order
    The earliest pair or wall time; all disks advanced to it; ties by the lowest key
    (i, j), a wall hit of i being (i, -1).
Periodic images
    As in :mod:`tests.reference.edmd_reference`: predictions are trusted only within a horizon
    ``0.9 (L_p / 2 - 2 r) / max |v_i - v_j|`` (L_p the shortest periodic extent; relative
    speeds do not change in flight), beyond which all disks take an unrecorded idle step.
"""

from __future__ import annotations

import math

import numpy as np

from tests.reference.edmd_reference import collide_general

__all__ = ["SIDE_NAMES", "random_box_state", "run_box_reference"]

SIDE_NAMES = ("left", "right", "bottom", "top")
_NORMALS = {"left": (-1.0, 0.0), "right": (1.0, 0.0), "bottom": (0.0, -1.0), "top": (0.0, 1.0)}


def random_box_state(
    n, radius, w, h, periodic_x, periodic_y, temperature=1.0, seed=0, radii=None, masses=None
):
    """Non-overlapping random positions (gap > 1e-9) in the box and Gaussian velocities
    (per-disk ``radii`` and ``masses`` optional: velocities then at T / m_i)."""
    rng = np.random.default_rng(seed)
    rad = np.full(n, float(radius)) if radii is None else np.asarray(radii, dtype=float)
    pos = np.zeros((n, 2))
    k = 0
    tries = 0
    while k < n:
        tries += 1
        if tries > 1_000_000:
            raise RuntimeError("could not place the disks")
        r = rad[k]
        x = rng.random() * w if periodic_x else r + rng.random() * (w - 2 * r)
        y = rng.random() * h if periodic_y else r + rng.random() * (h - 2 * r)
        d = pos[:k] - (x, y)
        if periodic_x:
            d[:, 0] -= w * np.round(d[:, 0] / w)
        if periodic_y:
            d[:, 1] -= h * np.round(d[:, 1] / h)
        if k == 0 or np.min(np.hypot(d[:, 0], d[:, 1]) - rad[:k]) > r + 1e-9:
            pos[k] = x, y
            k += 1
    vel = rng.standard_normal((n, 2)) * math.sqrt(temperature)
    if masses is not None:
        vel /= np.sqrt(np.asarray(masses, dtype=float))[:, None]
    return pos, vel


def _wall_time(d, u, a):
    """Earliest t > 0 at which d - u t - a t^2 / 2 = 0 with u + a t > 0, or inf."""
    if a == 0.0:
        if u > 0.0:
            return max(d / u, 0.0)
        return math.inf
    disc = u * u + 2.0 * a * d
    if disc < 0.0:
        return math.inf
    s = math.sqrt(disc)
    best = math.inf
    for t in ((-u + s) / a, (-u - s) / a):
        if t > 0.0 and u + a * t > 0.0 and t < best:
            best = t
    if best == math.inf and d <= 0.0 and u > 0.0:
        return 0.0
    return best


def run_box_reference(
    pos,
    vel,
    radius,
    w,
    h,
    sides,
    gravity=(0.0, 0.0),
    eta=1.0,
    tc=0.0,
    wall_eta=1.0,
    wall_temperature=1.0,
    kick=1.0,
    wall_kick="halfnormal",
    rng=None,
    n_events=100,
    radii=None,
    masses=None,
    omega=None,
    inertia=None,
    beta=-1.0,
    wall_beta=-1.0,
):
    """Run ``n_events`` pair and wall events from (pos, vel) at t = 0.

    Parameters
    ----------
    pos, vel : (N, 2) ndarray
    radius, w, h : float
    sides : dict
        Kind of each side (``SIDE_NAMES``): periodic (both sides of an axis), elastic,
        inelastic, thermal, kick.
    gravity : (float, float)
    eta, tc, wall_eta, wall_temperature, kick, wall_kick
        Pair restitution and TC time; the walls' parameters.
    rng : numpy.random.Generator, optional
        Source of the random wall rules (thermal, kick).
    radii, masses, omega, inertia : (N,) ndarray, optional
        Per-disk radius (default ``radius``), mass (1), angular velocity (0) and moment of
        inertia (needed with ``beta > -1``).
    beta : float
        Tangential restitution of the pair collisions (-1: smooth).
    wall_beta : float
        Tangential restitution of the elastic, inelastic and kick sides (-1: smooth): after
        the side's normal rule, a tangential impulse from the generic solve (normal part
        unchanged, e = -1) makes the contact point's slip -wall_beta times what it was.

    Returns
    -------
    dict
        ``events`` (n_events, 4): time, kind (0 pair, 1 wall), i, j (-1 for a wall);
        ``positions``, ``velocities``, ``omega`` at the last event; ``dissipated``,
        ``injected``.
    """
    general = radii is not None or masses is not None or beta > -1.0
    x = np.array(pos, dtype=float)
    v = np.array(vel, dtype=float)
    n = len(x)
    rad = np.full(n, float(radius)) if radii is None else np.array(radii, dtype=float)
    mass = np.ones(n) if masses is None else np.array(masses, dtype=float)
    w_ang = np.zeros(n) if omega is None else np.array(omega, dtype=float)
    rough = beta > -1.0 or wall_beta > -1.0
    inert = np.full(n, math.inf) if inertia is None or not rough else np.array(inertia)
    g = np.array(gravity, dtype=float)
    perx = sides["left"] == "periodic"
    pery = sides["bottom"] == "periodic"
    walls = [s for s in SIDE_NAMES if sides[s] != "periodic"]
    tlast = np.full(n, -np.inf)
    t = 0.0
    events = []
    dissipated = 0.0
    injected = 0.0
    diam2 = (2.0 * radius) ** 2
    periodic_extents = [e for e, p in ((w, perx), (h, pery)) if p]

    def gap(s, xi, r):
        if s == "left":
            return xi[0] - r
        if s == "right":
            return w - r - xi[0]
        if s == "bottom":
            return xi[1] - r
        return h - r - xi[1]

    while len(events) < n_events:
        best = (math.inf, n, n)
        for i in range(n):
            for s in walls:
                nx, ny = _NORMALS[s]
                dt = _wall_time(
                    gap(s, x[i], rad[i]), v[i, 0] * nx + v[i, 1] * ny, g[0] * nx + g[1] * ny
                )
                if (dt, i, -1) < best:
                    best = (dt, i, -1)
            for j in range(i + 1, n):
                dr = x[i] - x[j]
                if perx:
                    dr[0] -= w * round(dr[0] / w)
                if pery:
                    dr[1] -= h * round(dr[1] / h)
                dv = v[i] - v[j]
                b = float(dr @ dv)
                if b >= 0.0:
                    continue
                c = float(dr @ dr) - (diam2 if not general else (rad[i] + rad[j]) ** 2)
                a = float(dv @ dv)
                disc = b * b - a * c
                if disc < 0.0:
                    continue
                dt = 0.0 if c <= 0.0 else c / (-b + math.sqrt(disc))
                if (dt, i, j) < best:
                    best = (dt, i, j)
        dt, i, j = best
        if periodic_extents:
            vmax = 0.0
            for a_ in range(n):
                vmax = max(vmax, float(np.max(np.hypot(*(v - v[a_]).T))))
            horizon = 0.9 * (min(periodic_extents) / 2 - 2 * rad.max()) / max(vmax, 1e-300)
            if dt > horizon:
                x += v * horizon + 0.5 * g * horizon**2
                v += g * horizon
                t += horizon
                if perx:
                    x[:, 0] %= w
                if pery:
                    x[:, 1] %= h
                continue
        x += v * dt + 0.5 * g * dt**2
        v += g * dt
        t += dt
        if perx:
            x[:, 0] %= w
        if pery:
            x[:, 1] %= h
        if j >= 0:
            dr = x[i] - x[j]
            if perx:
                dr[0] -= w * round(dr[0] / w)
            if pery:
                dr[1] -= h * round(dr[1] / h)
            nrm = dr / np.linalg.norm(dr)
            gn = float((v[i] - v[j]) @ nrm)
            e = eta
            if tc > 0 and (t - tlast[i] < tc or t - tlast[j] < tc):
                e = 1.0
            if gn < 0 and general:
                bodies = [
                    (v[i], w_ang[i], mass[i], inert[i], -rad[i] * nrm, 1.0),
                    (v[j], w_ang[j], mass[j], inert[j], rad[j] * nrm, -1.0),
                ]
                new, loss = collide_general(bodies, nrm, e, beta)
                (v[i], wi), (v[j], wj) = new
                if beta > -1.0:
                    w_ang[i], w_ang[j] = wi, wj
                dissipated += loss
            elif gn < 0:
                v[i] -= 0.5 * (1 + e) * gn * nrm
                v[j] += 0.5 * (1 + e) * gn * nrm
                dissipated += 0.25 * (1 - e * e) * gn * gn
            tlast[i] = tlast[j] = t
            events.append((t, 0, i, j))
        else:
            # the side hit: the one whose contact plane the centre is on
            s = min(walls, key=lambda s_: abs(gap(s_, x[i], rad[i])))
            nrm = np.array(_NORMALS[s])
            vn = float(v[i] @ nrm)
            before = 0.5 * mass[i] * float(v[i] @ v[i])
            kind = sides[s]
            if kind == "elastic":
                v[i] -= 2 * vn * nrm
            elif kind == "inelastic":
                v[i] -= (1 + wall_eta) * vn * nrm
            elif kind == "thermal":
                sc = math.sqrt(wall_temperature / mass[i])
                u = sc * math.sqrt(2.0 * rng.standard_exponential())
                wt = sc * rng.standard_normal()
                v[i] = -u * nrm + wt * np.array((-nrm[1], nrm[0]))
            elif kind == "kick":
                if wall_kick == "halfnormal":
                    k = kick * abs(rng.standard_normal())
                elif wall_kick == "fixed":
                    k = kick
                else:
                    k = kick * rng.standard_exponential()
                v[i] -= (2 * vn + k) * nrm
            de = 0.5 * mass[i] * float(v[i] @ v[i]) - before
            if kind == "inelastic":
                dissipated -= de
            else:
                injected += de
            if wall_beta > -1.0 and kind != "thermal":
                body = [(v[i].copy(), w_ang[i], mass[i], inert[i], rad[i] * nrm, 1.0)]
                new, loss = collide_general(body, nrm, -1.0, wall_beta)
                v[i], w_ang[i] = new[0]
                dissipated += loss
            events.append((t, 1, i, -1))
    return {
        "events": np.array(events, dtype=float),
        "positions": x,
        "velocities": v,
        "omega": w_ang,
        "dissipated": dissipated,
        "injected": injected,
        "time": t,
    }
