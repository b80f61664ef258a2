"""Small helpers on the engine's tables that every kind of event uses.

Free flight lives here, in one place, so that a model with a body force (gravity: parabolic
flights) changes how a disk is brought to a time in this module and nowhere else; pair
predictions do not change under a uniform field because relative motion stays linear.

Gravity g = (``F_GX``, ``F_GY``), switched on by ``I_GRAV``: a disk's row holds its position
and velocity at its local time, and :func:`flight` brings both to another time on the
parabola. Without gravity every function here does exactly the arithmetic of the straight
flight (the default path stays bit for bit what it was).
"""

import numba as nb

from granulargas._core import layout as L


@nb.njit(cache=True, inline="always")
def advance(i, t, pf):
    """Bring disk i from its local time to time t (straight free flight, no field)."""
    dt = t - pf[i, L.PF_TLOC]
    pf[i, L.PF_X] += pf[i, L.PF_VX] * dt
    pf[i, L.PF_Y] += pf[i, L.PF_VY] * dt
    pf[i, L.PF_TLOC] = t


@nb.njit(cache=True, inline="always")
def advance_field(i, t, pf, fpar, ipar):
    """Bring disk i from its local time to time t: straight, or on the parabola under gravity
    (then its velocity changes by g (t - t_loc) too)."""
    if ipar[L.I_GRAV] == 0:
        advance(i, t, pf)
        return
    dt = t - pf[i, L.PF_TLOC]
    gx = fpar[L.F_GX]
    gy = fpar[L.F_GY]
    pf[i, L.PF_X] += (pf[i, L.PF_VX] + 0.5 * gx * dt) * dt
    pf[i, L.PF_Y] += (pf[i, L.PF_VY] + 0.5 * gy * dt) * dt
    pf[i, L.PF_VX] += gx * dt
    pf[i, L.PF_VY] += gy * dt
    pf[i, L.PF_TLOC] = t


@nb.njit(cache=True, inline="always")
def flight(x, y, vx, vy, dt, gx, gy):
    """Position and velocity after a flight of duration dt from (x, y) with (vx, vy) under
    gravity (gx, gy): (x', y', vx', vy')."""
    return (
        x + (vx + 0.5 * gx * dt) * dt,
        y + (vy + 0.5 * gy * dt) * dt,
        vx + gx * dt,
        vy + gy * dt,
    )


@nb.njit(cache=True, inline="always")
def integrate_energy(acc, t, mtot):
    """Add the c.o.m.-frame kinetic energy held since the last velocity change to its integral.

    Call it just before any velocity change, with the time of the change; ``mtot`` is the total
    mass (``fpar[F_MTOT]``, n for identical unit-mass disks). Under gravity (``A_GX``, ``A_GY``
    not both 0) the lab-frame kinetic energy and momentum change between events,
    KE += g.P tau + M g^2 tau^2 / 2 and P += M g tau, and are brought to t here; the c.o.m.-frame
    kinetic energy KE - P^2 / 2M does not change in a uniform field (every disk gains the same
    g tau), so its integral is exact.
    """
    ke_com = acc[L.A_KE] - 0.5 * (acc[L.A_PX] * acc[L.A_PX] + acc[L.A_PY] * acc[L.A_PY]) / mtot
    tau = t - acc[L.A_T_KE]
    acc[L.A_KE_INT] += ke_com * tau
    gx = acc[L.A_GX]
    gy = acc[L.A_GY]
    if gx != 0.0 or gy != 0.0:
        acc[L.A_KE] += (gx * acc[L.A_PX] + gy * acc[L.A_PY]) * tau + 0.5 * mtot * (
            gx * gx + gy * gy
        ) * tau * tau
        acc[L.A_PX] += mtot * gx * tau
        acc[L.A_PY] += mtot * gy * tau
    acc[L.A_T_KE] = t


@nb.njit(cache=True, inline="always")
def integrate_rotation(acc, t):
    """Add the rotational energy held since its last change to its time integral (rough disks).

    Call it just before any change of an angular velocity, with the time of the change.
    """
    acc[L.A_ROT_INT] += acc[L.A_ROT] * (t - acc[L.A_T_ROT])
    acc[L.A_T_ROT] = t
