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
def integrate_energy(acc, t, n):
    """Add the c.o.m.-frame kinetic energy held since the last velocity change to its integral.

    Call it just before any velocity change, with the time of the change.
    """
    ke_com = acc[L.A_KE] - 0.5 * (acc[L.A_PX] * acc[L.A_PX] + acc[L.A_PY] * acc[L.A_PY]) / n
    acc[L.A_KE_INT] += ke_com * (t - acc[L.A_T_KE])
    acc[L.A_T_KE] = t
