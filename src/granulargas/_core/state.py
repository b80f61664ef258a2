"""Small helpers on the engine's tables that every kind of event uses.

Free flight lives here, in one place, so that a model with a body force (gravity: parabolic
flights) changes how a disk is brought to a time in this module and nowhere else; pair
predictions do not change under a uniform field because relative motion stays linear.
"""

import numba as nb

from granulargas._core import layout as L


@nb.njit(cache=True, inline="always")
def advance(i, t, pf):
    """Bring disk i from its local time to time t (free flight); its velocity is unchanged."""
    dt = t - pf[i, L.PF_TLOC]
    pf[i, L.PF_X] += pf[i, L.PF_VX] * dt
    pf[i, L.PF_Y] += pf[i, L.PF_VY] * dt
    pf[i, L.PF_TLOC] = t


@nb.njit(cache=True, inline="always")
def integrate_energy(acc, t, mtot):
    """Add the c.o.m.-frame kinetic energy held since the last velocity change to its integral.

    Call it just before any velocity change, with the time of the change; ``mtot`` is the total
    mass (``fpar[F_MTOT]``, n for identical unit-mass disks).
    """
    ke_com = acc[L.A_KE] - 0.5 * (acc[L.A_PX] * acc[L.A_PX] + acc[L.A_PY] * acc[L.A_PY]) / mtot
    acc[L.A_KE_INT] += ke_com * (t - acc[L.A_T_KE])
    acc[L.A_T_KE] = t


@nb.njit(cache=True, inline="always")
def integrate_rotation(acc, t):
    """Add the rotational energy held since its last change to its time integral (rough disks).

    Call it just before any change of an angular velocity, with the time of the change.
    """
    acc[L.A_ROT_INT] += acc[L.A_ROT] * (t - acc[L.A_T_ROT])
    acc[L.A_T_ROT] = t
