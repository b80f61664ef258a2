"""Interactions: the pair rule, its predictor and its executor (DynamO's "interactions").

Today's rule: smooth monodisperse hard disks with a constant normal restitution ``eta``, made
elastic by the TC model inside ``tc`` of either disk's previous collision. The event loop does
not know the rule; it calls :func:`pair_predict` for every candidate pair and
:func:`pair_collide` for a valid contact, so a new pair model replaces these two (and
:func:`restitution`) and nothing else:

- velocity-dependent restitution: :func:`restitution` gets the normal speed ``gn``;
- mixtures: :func:`pair_predict` takes the contact distance of the pair from per-disk radius
  columns, :func:`pair_collide` weighs the impulse by the masses;
- rough disks: :func:`pair_collide` also changes per-disk angular velocity columns
  (tangential restitution ``beta``); the contact time is that of smooth disks.
"""

import math

import numba as nb

from granulargas._core import layout as L
from granulargas._core import restitution as R
from granulargas._core.collision import (
    contact_normal,
    may_touch_within,
    pair_contact_time,
    pair_contact_time_within,
)
from granulargas._core.state import integrate_energy, integrate_rotation


@nb.njit(cache=True, inline="always")
def pair_predict(dx, dy, dvx, dvy, diam2):
    """Time from now until two disks touch, or inf.

    ``(dx, dy)`` is r_i - r_j, ``(dvx, dvy)`` is v_i - v_j, ``diam2`` the squared contact
    distance (a mixture would take it from the two radii).
    """
    return pair_contact_time(dx, dy, dvx, dvy, diam2)


@nb.njit(cache=True, inline="always")
def pair_predict_within(dx, dy, dvx, dvy, diam2, limit):
    """:func:`pair_predict`, or inf for a pair that provably touches later than ``limit`` from
    now.

    For the heating step's scan, whose horizon (the next step) is short against the time most
    pairs need to meet: it drops them before the square root. The event scans keep the plain
    form: there the extra test cost more instructions than it saved (callgrind, issue 12).
    """
    return pair_contact_time_within(dx, dy, dvx, dvy, diam2, limit)


@nb.njit(cache=True, inline="always")
def pair_may_touch_within(dx, dy, dvx, dvy, diam2, limit):
    """False for a pair for which :func:`pair_predict_within` is inf by its cheap tests: a
    scan's filter, taken before the full prediction."""
    return may_touch_within(dx, dy, dvx, dvy, diam2, limit)


@nb.njit(cache=True, inline="always")
def restitution(i, j, t, gn, tlast, fpar, cnt):
    """Normal restitution of the collision of i and j at time t (normal speed ``gn``).

    ``eta``, or 1 (counted in ``C_TC``) when either disk collided less than ``tc`` ago, or 1
    when the approach is slower than ``F_THRESHOLD`` (``restitution="threshold"``; 0 with
    ``"constant"``, which no approaching pair, ``gn < 0``, is below), or, with
    ``restitution="viscoelastic"`` (``F_DELTA > 0``), eps(delta |g_n|^(1/5)) from the table
    at ``fpar[fpar[F_VTAB]:]`` (:mod:`granulargas._core.restitution`).
    """
    tc = fpar[L.F_TC]
    if tc > 0.0 and (t - tlast[i] < tc or t - tlast[j] < tc):
        cnt[L.C_TC] += 1
        return 1.0
    if -gn < fpar[L.F_THRESHOLD]:
        return 1.0
    delta = fpar[L.F_DELTA]
    if delta > 0.0:
        # a receding pair (gn >= 0, round-off at grazing contact) is not changed by the caller
        x = delta * max(-gn, 0.0) ** 0.2
        return R.eps_table(x, fpar, int(fpar[L.F_VTAB]), R.XMAX, R.K, R.D)
    return fpar[L.F_ETA]


@nb.njit(cache=True, inline="always")
def restitution_pair(i, j, si, sj, t, gn, tlast, spec, fpar, ipar, cnt):
    """:func:`restitution` of a mixture's pair of species ``si``, ``sj``.

    With ``eta_species`` (``ipar[I_ETA_SPECIES]`` 1) the pair's entry of the S x S matrix at
    ``fpar[fpar[F_ETA_SP]:]`` replaces eta; the TC rule and the threshold apply as in
    :func:`restitution` (viscoelastic restitution is refused with a matrix).
    """
    if ipar[L.I_ETA_SPECIES] == 0:
        return restitution(i, j, t, gn, tlast, fpar, cnt)
    tc = fpar[L.F_TC]
    if tc > 0.0 and (t - tlast[i] < tc or t - tlast[j] < tc):
        cnt[L.C_TC] += 1
        return 1.0
    if -gn < fpar[L.F_THRESHOLD]:
        return 1.0
    return fpar[int(fpar[L.F_ETA_SP]) + si * spec.shape[0] + sj]


@nb.njit(cache=True, inline="always")
def pair_collide(i, j, t, pf, tlast, pi, omega, spec, pcount, fpar, ipar, acc, cnt):
    """Execute the collision of disks i and j, both already advanced to time t.

    Changes the two velocities (eq. (1) of the paper) and the energy, dissipation and virial
    sums. A pair found receding (round-off at grazing contact) keeps its velocities. Mixtures
    and rough disks go to :func:`pair_collide_particle`; this path is the one-species smooth
    rule, unchanged.
    """
    if ipar[L.I_MIXTURE] + ipar[L.I_ROUGH] > 0:
        pair_collide_particle(i, j, t, pf, tlast, pi, omega, spec, pcount, fpar, ipar, acc, cnt)
        return
    dx = pf[i, L.PF_X] - pf[j, L.PF_X]
    dy = pf[i, L.PF_Y] - pf[j, L.PF_Y]
    if ipar[L.I_GEOM] == L.GEOM_PERIODIC:
        box = fpar[L.F_BOX]
        dx -= box * round(dx / box)
        dy -= box * round(dy / box)
    elif ipar[L.I_GEOM] == L.GEOM_BOX:
        if ipar[L.I_PER_X] == 1:
            dx -= fpar[L.F_BOX] * round(dx / fpar[L.F_BOX])
        if ipar[L.I_PER_Y] == 1:
            dy -= fpar[L.F_BOX_Y] * round(dy / fpar[L.F_BOX_Y])
    dvx = pf[i, L.PF_VX] - pf[j, L.PF_VX]
    dvy = pf[i, L.PF_VY] - pf[j, L.PF_VY]
    nx, ny, gn = contact_normal(dx, dy, dvx, dvy)
    e = restitution(i, j, t, gn, tlast, fpar, cnt)
    s = 0.5 * (1.0 + e) * gn  # eq. (1): v_i' = v_i - s n, v_j' = v_j + s n
    if gn < 0.0:
        integrate_energy(acc, t, fpar[L.F_MTOT])
        pf[i, L.PF_VX] -= s * nx
        pf[i, L.PF_VY] -= s * ny
        pf[j, L.PF_VX] += s * nx
        pf[j, L.PF_VY] += s * ny
        loss = 0.25 * (1.0 - e * e) * gn * gn
        acc[L.A_DISSIPATED] += loss
        acc[L.A_KE] -= loss
        acc[L.A_VIRIAL] -= s * math.sqrt(dx * dx + dy * dy)
    tlast[i] = t
    tlast[j] = t


# Inlined into the two event loops, its only callers (issue 12, eleventh pass): as a call it
# took its thirteen arguments as about 80 words on the stack, some 150 instructions of the 290
# a collision of a mixture cost here.
@nb.njit(cache=True, inline="always")
def pair_collide_particle(i, j, t, pf, tlast, pi, omega, spec, pcount, fpar, ipar, acc, cnt):
    """The collision of disks with their own radius, mass and inertia, smooth or rough.

    With n = (r_i - r_j)/|r_i - r_j|, t = (-n_y, n_x), the reduced mass mu = m_i m_j/(m_i + m_j)
    and the relative velocity of the contact points, whose normal part is g_n = (v_i - v_j).n
    and tangential part g_t = (v_i - v_j).t - (r_i w_i + r_j w_j), the impulse P on i (-P on
    j) is

        P.n = -(1 + e) mu g_n,    P.t = -(1 + beta) g_t / (1/m_i + 1/m_j + r_i^2/I_i + r_j^2/I_j)

    so that g_n' = -e g_n and g_t' = -beta g_t; v_i += P/m_i, v_j -= P/m_j and, since the
    torque of P about either centre is -r P.t, w_i -= r_i P.t / I_i, w_j -= r_j P.t / I_j
    (angular momentum about any point is conserved). Smooth disks (``I_ROUGH`` 0) get no
    tangential impulse. The energy sums take the actual changes of the translational and
    rotational energies, so that kinetic + rotational + dissipated energy is conserved to
    round-off; the species-pair counter ``pcount`` (symmetric) counts the collision.
    """
    dx = pf[i, L.PF_X] - pf[j, L.PF_X]
    dy = pf[i, L.PF_Y] - pf[j, L.PF_Y]
    if ipar[L.I_GEOM] == L.GEOM_PERIODIC:
        box = fpar[L.F_BOX]
        dx -= box * round(dx / box)
        dy -= box * round(dy / box)
    elif ipar[L.I_GEOM] == L.GEOM_BOX:
        if ipar[L.I_PER_X] == 1:
            dx -= fpar[L.F_BOX] * round(dx / fpar[L.F_BOX])
        if ipar[L.I_PER_Y] == 1:
            dy -= fpar[L.F_BOX_Y] * round(dy / fpar[L.F_BOX_Y])
    vxi = pf[i, L.PF_VX]
    vyi = pf[i, L.PF_VY]
    vxj = pf[j, L.PF_VX]
    vyj = pf[j, L.PF_VY]
    nx, ny, gn = contact_normal(dx, dy, vxi - vxj, vyi - vyj)
    si = pi[i, L.PI_SPECIES]
    sj = pi[j, L.PI_SPECIES]
    e = restitution_pair(i, j, si, sj, t, gn, tlast, spec, fpar, ipar, cnt)
    if gn < 0.0:
        integrate_energy(acc, t, fpar[L.F_MTOT])
        mi = spec[si, L.SP_MASS]
        mj = spec[sj, L.SP_MASS]
        mu = mi * mj / (mi + mj)
        pn = -(1.0 + e) * mu * gn
        px = pn * nx
        py = pn * ny
        drot = 0.0
        if ipar[L.I_ROUGH] == 1:
            ri = spec[si, L.SP_RADIUS]
            rj = spec[sj, L.SP_RADIUS]
            ii = spec[si, L.SP_INERTIA]
            ij = spec[sj, L.SP_INERTIA]
            wi = omega[i]
            wj = omega[j]
            tx = -ny
            ty = nx
            gt = (vxi - vxj) * tx + (vyi - vyj) * ty - (ri * wi + rj * wj)
            pt = -(1.0 + fpar[L.F_BETA]) * gt / (1.0 / mi + 1.0 / mj + ri * ri / ii + rj * rj / ij)
            px += pt * tx
            py += pt * ty
            nwi = wi - ri * pt / ii
            nwj = wj - rj * pt / ij
            drot = 0.5 * (ii * (nwi * nwi - wi * wi) + ij * (nwj * nwj - wj * wj))
            integrate_rotation(acc, t)
            omega[i] = nwi
            omega[j] = nwj
            acc[L.A_ROT] += drot
        nvxi = vxi + px / mi
        nvyi = vyi + py / mi
        nvxj = vxj - px / mj
        nvyj = vyj - py / mj
        dtr = 0.5 * (
            mi * (nvxi * nvxi + nvyi * nvyi - vxi * vxi - vyi * vyi)
            + mj * (nvxj * nvxj + nvyj * nvyj - vxj * vxj - vyj * vyj)
        )
        pf[i, L.PF_VX] = nvxi
        pf[i, L.PF_VY] = nvyi
        pf[j, L.PF_VX] = nvxj
        pf[j, L.PF_VY] = nvyj
        acc[L.A_KE] += dtr
        acc[L.A_DISSIPATED] -= dtr + drot
        acc[L.A_VIRIAL] += pn * math.sqrt(dx * dx + dy * dy)
    pcount[si, sj] += 1
    if si != sj:
        pcount[sj, si] += 1
    tlast[i] = t
    tlast[j] = t
