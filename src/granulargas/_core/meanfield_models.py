"""The mean-field model with the engine's particle models: species, rough disks, restitution laws.

A separate compiled kernel (selected once per run by the API) so that the paper's model,
:func:`granulargas._core.meanfield.run_events`, keeps its instructions and its results bit for
bit. The event scheme is the same (heating with probability ``p_heat``, else a pair collision;
Maxwell or hard-disk pair selection; the impact parameter ``s = sin(theta)`` uniform in (-1, 1)
from the leftover fraction of the partner's uniform; frames just before a collision; random
numbers from the xoshiro256++ state ``rs`` of :mod:`granulargas._core.rng`), with:

Species
-------
Particle k has species ``sp[k]``; ``spec[s]`` holds mass, radius and moment of inertia
``I = kappa m r^2``. A pair's collision rate is proportional to its contact distance
``sigma_ij = r_i + r_j`` (the cross-section of disks in 2D): candidates (uniform pairs) are
accepted with probability ``sigma_ij |g| / (sigma_max B)`` (hard-disk kernel) or
``sigma_ij / sigma_max`` (Maxwell kernel), with the leftover fraction of the first partner's
uniform as the acceptance uniform, as in the one-species kernel. With one species the Maxwell
kernel accepts every candidate.

Collision
---------
With ``g = v_i - v_j``, ``g_hat = g / |g|``, ``g_perp = (-g_hat_y, g_hat_x)``, the line of
centres is ``n = r_hat = -(c g_hat - s g_perp)`` (``c = sqrt(1 - s^2)``, see the module
docstring of :mod:`granulargas._core.meanfield`), so ``g_n = g . n = -c |g| < 0``. The tangent
is ``t = (-n_y, n_x)`` and the tangential velocity of the contact points
``g_t = g . t - (r_i w_i + r_j w_j)``. The impulse on i (minus it on j) is

    P = -(1 + e) mu g_n n - (1 + beta) m_t g_t t,
    mu = m_i m_j / (m_i + m_j),   1 / m_t = 1 / m_i + 1 / m_j + r_i^2 / I_i + r_j^2 / I_j,

so that ``g_n' = -e g_n`` and ``g_t' = -beta g_t``; ``v_i += P / m_i``, ``v_j -= P / m_j``,
``w_i -= r_i (P . t) / I_i``, ``w_j -= r_j (P . t) / I_j`` (the torque of P about either centre
is ``-r P . t``). The energy lost is ``mu (1 - e^2) g_n^2 / 2 + m_t (1 - beta^2) g_t^2 / 2``,
accumulated from this formula (not from the velocity changes), so that the bookkeeping test
``final - initial = injected - dissipated`` checks the update itself. Smooth disks
(``rough = 0``) get no tangential impulse and their spins are never read.

Restitution ``e``: constant ``eta`` (the pair's ``spec[s_i, SPC_ETA + s_j]``: ``eta`` for every
pair, or the matrix ``eta_species``); ``eta`` above the normal speed ``threshold`` and 1 below;
or viscoelastic, ``eps(delta |g_n|^(1/5))`` from the table of :mod:`granulargas._core.restitution`.

Time
----
``FST_TIME`` carries the model's time, in units where a pair collides at the rate
``(sigma_ij / sigma_0) |g_ij| / (N - 1)`` (hard-disk kernel; ``sigma_0`` the first species'
contact distance) or ``(sigma_ij / sigma_0) / (N - 1)`` (Maxwell): every candidate advances it
by ``2 sigma_0 / (N sigma_max B)`` or ``2 sigma_0 / (N sigma_max)``, the mean waiting time of the
candidate process. For one species of hard disks the collision rate per particle is then
``<|g|>`` (``sqrt(pi T / m)`` for a Maxwellian): the time of a 2D gas measured in units of
``1 / (2 n sigma chi)``. For the Maxwell kernel it is collisions per particle.

Heating: a Gaussian kick of standard deviation ``kick`` per velocity component (equal velocity
kicks for every species) or ``kick / m`` (equal momentum kicks), translational only. Frames
record, besides the one-species columns, the time, the rotational energy and each species'
translational energy (centre-of-mass frame, mass-weighted centre of mass).
"""

import numba as nb
import numpy as np

from granulargas._core import meanfield as _m
from granulargas._core import restitution as _r
from granulargas._core import rng as _rng
from granulargas._core import sampling as _s

# Numba keys a cached kernel on its own file's timestamp, yet the kernels here carry the
# compiled code of the sampling functions they call: a checkout that changes sampling.py
# (issue 12's eighth pass: the frames' SIMD lanes) must also change this file, or an existing
# cache would keep the old code (README, "clear the cache").

LAW_CONSTANT = 0
LAW_THRESHOLD = 1
LAW_VISCOELASTIC = 2

# float model parameters ``mpar``
MP_ETA = 0
MP_THRESHOLD = 1
MP_DELTA = 2
MP_BETA = 3
N_MPAR = 4

# integer model parameters ``ipm``
IM_LAW = 0
IM_ROUGH = 1  # 1: tangential impulses and spins
N_IPM = 2

# ``spec`` columns
SPC_MASS = 0
SPC_RADIUS = 1
SPC_INERTIA = 2  # I = kappa m r^2
SPC_ETA = 3  # + s: the normal restitution of this species with species s (eta_species, or eta)
N_SPC = 3  # columns before the restitution row (``spec`` has N_SPC + S columns)

# ``series`` columns beyond the one-species kernel's (collisions, heatings, kinetic energy,
# sum |v - V|^4)
SER_TIME = _m.N_SERIES
SER_ROTATIONAL = _m.N_SERIES + 1  # sum I w^2 / 2
SER_SPECIES = _m.N_SERIES + 2  # + s: translational kinetic energy of species s (c.o.m. frame)


def n_series(n_species):
    """Columns of a frame row for ``n_species`` species."""
    return SER_SPECIES + n_species


@nb.njit(cache=True)
def init_state_models(vel, sp, spec, istate, fstate, next_sample, bound_every):
    """As :func:`granulargas._core.meanfield.init_state`, with masses: ``FST_PX``/``FST_PY``
    hold the total momentum sum m v, the bound's reference is the mass-weighted c.o.m."""
    px = 0.0
    py = 0.0
    for i in range(vel.shape[0]):
        m = spec[sp[i], SPC_MASS]
        px += m * vel[i, 0]
        py += m * vel[i, 1]
    fstate[_m.FST_PX] = px
    fstate[_m.FST_PY] = py
    istate[_m.IST_NEXT_SAMPLE] = next_sample
    _reset_bound_models(vel, sp, spec, fstate)
    istate[_m.IST_NEXT_BOUND] = istate[_m.IST_COLLISIONS] + bound_every


@nb.njit(cache=True)
def _com(vel, sp, spec):
    sx = 0.0
    sy = 0.0
    mt = 0.0
    for i in range(vel.shape[0]):
        m = spec[sp[i], SPC_MASS]
        sx += m * vel[i, 0]
        sy += m * vel[i, 1]
        mt += m
    return sx / mt, sy / mt, mt


@nb.njit(cache=True)
def _reset_bound_models(vel, sp, spec, fstate):
    cx, cy, _mt = _com(vel, sp, spec)
    s2 = 0.0
    for i in range(vel.shape[0]):
        dx = vel[i, 0] - cx
        dy = vel[i, 1] - cy
        d2 = dx * dx + dy * dy
        if d2 > s2:
            s2 = d2
    fstate[_m.FST_CX] = cx
    fstate[_m.FST_CY] = cy
    fstate[_m.FST_S2] = s2


@nb.njit(cache=True)
def energies(vel, omega, sp, spec, rough, out):
    """Translational energy per species (c.o.m. frame) into ``out[1:]``, rotational into
    ``out[0]``; returns the total translational energy."""
    cx, cy, _mt = _com(vel, sp, spec)
    out[:] = 0.0
    tot = 0.0
    for i in range(vel.shape[0]):
        s = sp[i]
        m = spec[s, SPC_MASS]
        dx = vel[i, 0] - cx
        dy = vel[i, 1] - cy
        e = 0.5 * m * (dx * dx + dy * dy)
        out[1 + s] += e
        tot += e
        if rough:
            out[0] += 0.5 * spec[s, SPC_INERTIA] * omega[i] * omega[i]
    return tot


@nb.njit(cache=True)
def _frame(
    vel,
    omega,
    sp,
    spec,
    rough,
    t,
    collisions,
    heatings,
    istate,
    hist,
    lo,
    inv_width,
    moments,
    series,
    ebuf,
):
    frame = istate[_m.IST_FRAMES]
    if frame >= series.shape[0]:
        raise IndexError("meanfield: series capacity exceeded")
    cx, cy, _mt = _com(vel, sp, spec)
    _sv2, sum_v4 = _s.accumulate_rows(vel, vel.shape[0], cx, cy, hist, lo, inv_width, moments)
    ke = energies(vel, omega, sp, spec, rough, ebuf)
    series[frame, _m.SER_COLLISIONS] = collisions
    series[frame, _m.SER_HEATINGS] = heatings
    series[frame, _m.SER_KINETIC_ENERGY] = ke
    series[frame, _m.SER_SUM_V4] = sum_v4
    series[frame, SER_TIME] = t
    series[frame, SER_ROTATIONAL] = ebuf[0]
    for s in range(spec.shape[0]):
        series[frame, SER_SPECIES + s] = ebuf[1 + s]
    istate[_m.IST_FRAMES] = frame + 1


@nb.njit(cache=True, inline="always")
def normal_restitution(gn_abs, eta, law, mpar, vtab):
    """e for a normal approach speed |g_n| of a pair whose constant restitution is ``eta``
    (module docstring)."""
    if law == LAW_CONSTANT:
        return eta
    if law == LAW_THRESHOLD:
        if gn_abs < mpar[MP_THRESHOLD]:
            return 1.0
        return eta
    delta = mpar[MP_DELTA]
    if delta == 0.0:
        return 1.0
    return _r.eps_table(delta * gn_abs**0.2, vtab, 0, _r.XMAX, _r.K, _r.D)


@nb.njit(cache=True, inline="always")
def collide(vel, omega, sp, spec, i, j, gx, gy, g2, frac, law, rough, mpar, vtab):
    """The pair rule of the module docstring; returns the energy lost."""
    s = 2.0 * frac - 1.0
    c = np.sqrt(1.0 - s * s)
    g = np.sqrt(g2)
    if g > 0.0:
        hx = gx / g
        hy = gy / g
    else:  # equal velocities: any normal (only spins can make this contact matter)
        hx = 1.0
        hy = 0.0
    # n = -(c g_hat - s g_perp), g_perp = (-hy, hx)
    nx = -(c * hx + s * hy)
    ny = -(c * hy - s * hx)
    gn = gx * nx + gy * ny
    si = sp[i]
    sj = sp[j]
    mi = spec[si, SPC_MASS]
    mj = spec[sj, SPC_MASS]
    mu = mi * mj / (mi + mj)
    e = normal_restitution(-gn, spec[si, SPC_ETA + sj], law, mpar, vtab)
    pn = -(1.0 + e) * mu * gn
    px = pn * nx
    py = pn * ny
    loss = 0.5 * mu * (1.0 - e * e) * gn * gn
    if rough:
        tx = -ny
        ty = nx
        ri = spec[si, SPC_RADIUS]
        rj = spec[sj, SPC_RADIUS]
        ii = spec[si, SPC_INERTIA]
        ij = spec[sj, SPC_INERTIA]
        gt = gx * tx + gy * ty - (ri * omega[i] + rj * omega[j])
        mt = 1.0 / (1.0 / mi + 1.0 / mj + ri * ri / ii + rj * rj / ij)
        beta = mpar[MP_BETA]
        pt = -(1.0 + beta) * mt * gt
        px += pt * tx
        py += pt * ty
        omega[i] -= ri * pt / ii
        omega[j] -= rj * pt / ij
        loss += 0.5 * mt * (1.0 - beta * beta) * gt * gt
    vel[i, 0] += px / mi
    vel[i, 1] += py / mi
    vel[j, 0] -= px / mj
    vel[j, 1] -= py / mj
    return loss


# No reference counting, as the one-species kernel (same reason).
@nb.njit(cache=True, _nrt=False)
def run_events_models(
    vel,
    omega,
    sp,
    spec,
    rs,
    max_collisions,
    p_heat,
    kick,
    kernel,
    law,
    rough,
    mpar,
    vtab,
    bound_every,
    sample_every,
    istate,
    fstate,
    hist,
    lo,
    inv_width,
    moments,
    series,
    ebuf,
    momentum,
):
    """Run events until ``max_collisions`` more pair collisions (module docstring).

    Parameters
    ----------
    vel : (N, 2) float64 ndarray
        Velocities, updated in place.
    omega : (N,) float64 ndarray
        Angular velocities (read and changed only when ``rough`` is 1).
    sp : (N,) int64 ndarray
        Species of each particle.
    spec : (S, N_SPC) float64 ndarray
        Mass, radius and moment of inertia of each species.
    rs : (4,) uint64 ndarray
        State of the xoshiro256++ generator (:mod:`granulargas._core.rng`), advanced in place.
    max_collisions, p_heat, kick, kernel, bound_every, sample_every :
        As for :func:`granulargas._core.meanfield.run_events`.
    law : int
        ``LAW_CONSTANT``, ``LAW_THRESHOLD`` or ``LAW_VISCOELASTIC``.
    rough : int
        1: rough disks (tangential restitution ``mpar[MP_BETA]``).
    mpar : (N_MPAR,) float64 ndarray
        eta, threshold speed, delta, beta.
    vtab : (TABLE_LEN,) float64 ndarray
        The viscoelastic table (any array when ``law`` is not viscoelastic).
    istate, fstate, hist, lo, inv_width, moments :
        As for the one-species kernel; ``fstate[FST_TIME]`` is the model time and
        ``FST_PX``/``FST_PY`` the total momentum sum m v.
    series : (F, n_series(S)) float64 ndarray
        One row per frame.
    ebuf : (S + 1,) float64 ndarray
        Scratch space for the frame energies.
    momentum : int
        0: heating kicks of standard deviation ``kick`` per velocity component for every
        species (equal velocity kicks); 1: ``kick / m`` (equal momentum kicks).
    """
    n = vel.shape[0]
    nf = float(n)
    nm1 = float(n - 1)
    ns = spec.shape[0]
    mtot = 0.0
    for k in range(n):
        mtot += spec[sp[k], SPC_MASS]
    rmax = 0.0
    for s in range(ns):
        if spec[s, SPC_RADIUS] > rmax:
            rmax = spec[s, SPC_RADIUS]
    sig0 = 2.0 * spec[0, SPC_RADIUS]
    sigmax = 2.0 * rmax
    mixture = ns > 1
    reuse_h = p_heat >= _m.REUSE_MIN
    reuse_c = 1.0 - p_heat >= _m.REUSE_MIN
    scale_h = nf / p_heat if reuse_h else nf
    scale_c = nf / (1.0 - p_heat) if reuse_c else nf
    hard = kernel == _m.KERNEL_HARD_DISK
    pad = 1.0 + 1e-12

    px = fstate[_m.FST_PX]
    py = fstate[_m.FST_PY]
    cx = fstate[_m.FST_CX]
    cy = fstate[_m.FST_CY]
    s2 = fstate[_m.FST_S2]
    bsq = 4.0 * s2 * pad
    dt_cand = 2.0 * sig0 / (nf * sigmax)  # Maxwell; hard: divided by B
    dt_hard = dt_cand / np.sqrt(bsq) if bsq > 0.0 else 0.0
    t = fstate[_m.FST_TIME]
    injected = fstate[_m.FST_INJECTED]
    dissipated = fstate[_m.FST_DISSIPATED]
    collisions = istate[_m.IST_COLLISIONS]
    heatings = istate[_m.IST_HEATINGS]
    candidates = istate[_m.IST_CANDIDATES]
    next_sample = istate[_m.IST_NEXT_SAMPLE]
    next_bound = istate[_m.IST_NEXT_BOUND]
    end = collisions + max_collisions

    while collisions < end:
        x = _rng.uniform(rs)
        if x < p_heat:
            kp, _ = _m._index(x if reuse_h else _rng.uniform(rs), scale_h, n)
            m = spec[sp[kp], SPC_MASS]
            kv = kick / m if momentum == 1 else kick
            zx, zy = _rng.normal_pair(rs)
            dx = kv * zx
            dy = kv * zy
            # energy change in the c.o.m. frame: m u.d + m |d|^2 (1 - m / M) / 2
            ux = vel[kp, 0] - px / mtot
            uy = vel[kp, 1] - py / mtot
            injected += m * (ux * dx + uy * dy) + 0.5 * m * (1.0 - m / mtot) * (dx * dx + dy * dy)
            vel[kp, 0] += dx
            vel[kp, 1] += dy
            px += m * dx
            py += m * dy
            heatings += 1
            if hard:
                e2 = _m._distance2(vel[kp, 0], vel[kp, 1], cx, cy)
                if e2 > s2:
                    s2 = e2
                    bsq = 4.0 * s2 * pad
                    dt_hard = dt_cand / np.sqrt(bsq)
            continue

        if collisions == next_sample:
            _frame(
                vel,
                omega,
                sp,
                spec,
                rough,
                t,
                collisions,
                heatings,
                istate,
                hist,
                lo,
                inv_width,
                moments,
                series,
                ebuf,
            )
            next_sample += sample_every
        i, fi = _m._index((x - p_heat) if reuse_c else _rng.uniform(rs), scale_c, n)
        if hard and collisions >= next_bound:
            _reset_bound_models(vel, sp, spec, fstate)
            cx = fstate[_m.FST_CX]
            cy = fstate[_m.FST_CY]
            s2 = fstate[_m.FST_S2]
            bsq = 4.0 * s2 * pad
            dt_hard = dt_cand / np.sqrt(bsq) if bsq > 0.0 else 0.0
            next_bound += bound_every
        while True:
            j, frac = _m._partner(i, n, nm1, rs)
            gx, gy, g2 = _m._relative(vel, i, j)
            candidates += 1
            sig = spec[sp[i], SPC_RADIUS] + spec[sp[j], SPC_RADIUS] if mixture else sigmax
            if hard:
                t += dt_hard
                # accept with probability sigma_ij |g| / (sigma_max B); ``<=`` ends the loop
                # in the degenerate all-equal state (B = 0)
                if fi * fi * bsq * sigmax * sigmax <= sig * sig * g2:
                    break
            else:
                t += dt_cand
                if not mixture or fi * sigmax <= sig:
                    break
            i, fi = _m._index(_rng.uniform(rs), nf, n)
        dissipated += collide(vel, omega, sp, spec, i, j, gx, gy, g2, frac, law, rough, mpar, vtab)
        collisions += 1
        if hard:
            e2 = _m._distance2(vel[i, 0], vel[i, 1], cx, cy)
            if e2 > s2:
                s2 = e2
            e2 = _m._distance2(vel[j, 0], vel[j, 1], cx, cy)
            if e2 > s2:
                s2 = e2
            bsq = 4.0 * s2 * pad
            dt_hard = dt_cand / np.sqrt(bsq) if bsq > 0.0 else 0.0

    fstate[_m.FST_PX] = px
    fstate[_m.FST_PY] = py
    fstate[_m.FST_CX] = cx
    fstate[_m.FST_CY] = cy
    fstate[_m.FST_S2] = s2
    fstate[_m.FST_TIME] = t
    fstate[_m.FST_INJECTED] = injected
    fstate[_m.FST_DISSIPATED] = dissipated
    istate[_m.IST_COLLISIONS] = collisions
    istate[_m.IST_HEATINGS] = heatings
    istate[_m.IST_CANDIDATES] = candidates
    istate[_m.IST_NEXT_SAMPLE] = next_sample
    istate[_m.IST_NEXT_BOUND] = next_bound


__all__ = [
    "LAW_CONSTANT",
    "LAW_THRESHOLD",
    "LAW_VISCOELASTIC",
    "collide",
    "energies",
    "init_state_models",
    "n_series",
    "normal_restitution",
    "run_events_models",
]
