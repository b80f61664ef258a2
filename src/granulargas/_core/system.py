"""System events: uniform-heating steps and sampling instants (DynamO's "system events").

They happen at fixed times for the whole system, not for one disk, so they are kept out of the
particle event queue as clocks in ``acc`` (``A_HEAT_NEXT``, ``A_SAMPLE_NEXT``); :func:`next_heating`
and :func:`next_sampling` read the clocks, :func:`heating_step` and :func:`sampling_instant`
execute the events and set the clocks on. A new system event (a vibrating wall's phase, a
thermostat rescaling) is a clock and an executor here plus one branch of the loop's dispatch.
This module also holds the loop's bookkeeping events that are not physics: the stall check
and the event trace.
"""

import math

import numba as nb

from granulargas._core import layout as L
from granulargas._core.collision import INF
from granulargas._core.events import predict, predict_all_before
from granulargas._core.heating import choose_subset, uniform_kicks, uniform_kicks_mix
from granulargas._core.queue import queue_build, queue_update
from granulargas._core.sampling import accumulate_rows
from granulargas._core.state import integrate_energy

# Numba keys a cached kernel on its own file's timestamp, yet the kernels here carry the
# compiled code of the queue, sampling and event-prediction functions they call: a checkout
# that changes those modules (issue 12's eighth pass: the 4-ary queue, the frames' SIMD lanes;
# the ninth: the crossing's rescan) must also change this file, or an existing cache would keep
# the old code (README, "clear the cache").


@nb.njit(cache=True, inline="always")
def next_heating(ipar, acc):
    """Time of the next uniform-heating step, inf without uniform heating."""
    return acc[L.A_HEAT_NEXT] if ipar[L.I_HEAT] > 0 else INF


@nb.njit(cache=True, inline="always")
def next_sampling(ipar, acc):
    """Time of the next sampling instant, inf while sampling is off."""
    return acc[L.A_SAMPLE_NEXT] if ipar[L.I_SAMPLING] == 1 else INF


@nb.njit(cache=True, inline="always")
def heating_step(
    t,
    pf,
    pi,
    head,
    ev_t,
    qtime,
    qwho,
    perm,
    kick_buf,
    sort_f,
    sort_i,
    kick_rng,
    spec,
    pcount,
    fpar,
    ipar,
    acc,
    cnt,
    rng,
):
    """Uniform heating at time t: kick every disk (``I_HEAT`` 1) or a random subset of
    ``I_HEAT_K`` disks (``I_HEAT`` 2), then repredict the kicked disks."""
    n = pf.shape[0]
    heat_dt = fpar[L.F_HEAT_DT]
    integrate_energy(acc, t, fpar[L.F_MTOT])
    mix = ipar[L.I_MIXTURE] == 1
    if ipar[L.I_HEAT] == 1:
        if mix:
            uniform_kicks_mix(
                perm,
                n,
                t,
                pf,
                pi,
                spec,
                pcount,
                kick_buf,
                fpar[L.F_KICK],
                ipar[L.I_KICK_MOMENTUM],
                acc,
                rng,
                kick_rng,
            )
        else:
            uniform_kicks(perm, n, t, pf, pi, kick_buf, fpar[L.F_KICK], acc, rng, kick_rng)
        cnt[L.C_KICKS] += n
        # every prediction is now stale: redo all up to the next step (rebinning every disk
        # on the way), rebuild the queue
        predict_all_before(t + heat_dt, pf, pi, head, ev_t, fpar, ipar, sort_f, sort_i)
        queue_build(qtime, qwho, ev_t)
    else:
        k_heat = ipar[L.I_HEAT_K]
        choose_subset(perm, k_heat, rng)
        if mix:
            uniform_kicks_mix(
                perm,
                k_heat,
                t,
                pf,
                pi,
                spec,
                pcount,
                kick_buf,
                fpar[L.F_KICK],
                ipar[L.I_KICK_MOMENTUM],
                acc,
                rng,
                kick_rng,
            )
        else:
            uniform_kicks(perm, k_heat, t, pf, pi, kick_buf, fpar[L.F_KICK], acc, rng, kick_rng)
        cnt[L.C_KICKS] += k_heat
        for a in range(k_heat):
            k = perm[a]
            predict(k, pf, pi, head, ev_t, fpar, ipar)
            queue_update(qtime, qwho, ev_t, k)
    cnt[L.C_HEAT_STEPS] += 1
    acc[L.A_HEAT_NEXT] = t + heat_dt


@nb.njit(cache=True, _nrt=False)
def sample(t, pf, buf, hist, moments, prof, fpar, ipar):
    """Gather the sampled disks' c.o.m.-frame velocities at time t, then bin them.

    ``buf`` (N, 2) is scratch space; with ``I_RING`` only the disks in the sampling ring count;
    ``prof`` (bins, 2) collects the radial profile (count, sum |v|^2) when it has rows.
    """
    n = pf.shape[0]
    cx = 0.0
    cy = 0.0
    for i in range(n):
        cx += pf[i, L.PF_VX]
        cy += pf[i, L.PF_VY]
    cx /= n
    cy /= n
    ring = ipar[L.I_RING] == 1
    r_in2 = fpar[L.F_RING_IN2]
    r_out2 = fpar[L.F_RING_OUT2]
    nprof = prof.shape[0]
    need_r = ring or nprof > 0
    inv_dr = 1.0 / fpar[L.F_PROF_DR] if nprof > 0 else 0.0
    count = 0
    for i in range(n):
        vx = pf[i, L.PF_VX] - cx
        vy = pf[i, L.PF_VY] - cy
        if need_r:
            dt = t - pf[i, L.PF_TLOC]
            x = pf[i, L.PF_X] + pf[i, L.PF_VX] * dt
            y = pf[i, L.PF_Y] + pf[i, L.PF_VY] * dt
            r2 = x * x + y * y
            if nprof > 0:
                k = int(math.sqrt(r2) * inv_dr)
                if k < nprof:
                    prof[k, 0] += 1.0
                    prof[k, 1] += vx * vx + vy * vy
            if ring and not (r_in2 < r2 <= r_out2):
                continue
        buf[count, 0] = vx
        buf[count, 1] = vy
        count += 1
    accumulate_rows(buf, count, 0.0, 0.0, hist, fpar[L.F_HIST_LO], fpar[L.F_HIST_INVW], moments)


@nb.njit(cache=True, _nrt=False)
def sample_box(t, pf, buf, hist, moments, prof, fpar, ipar):
    """:func:`sample` in the box: velocities and positions at t on the parabolas, the profile
    along the axis ``I_PROF_AXIS`` and, with ``I_BAND``, velocities only from the band
    ``F_BAND_LO < z <= F_BAND_HI`` of that axis.

    ``prof`` (bins, 5) collects per bin of width 1 / ``F_PROF_INVW`` from z = 0: count,
    sum vx^2, sum vy^2, sum vx, sum vy (c.o.m.-frame velocities).
    """
    n = pf.shape[0]
    gx = fpar[L.F_GX]
    gy = fpar[L.F_GY]
    cx = 0.0
    cy = 0.0
    for i in range(n):
        dt = t - pf[i, L.PF_TLOC]
        vx = pf[i, L.PF_VX] + gx * dt
        vy = pf[i, L.PF_VY] + gy * dt
        buf[i, 0] = vx
        buf[i, 1] = vy
        cx += vx
        cy += vy
    cx /= n
    cy /= n
    axis = ipar[L.I_PROF_AXIS]
    ext = fpar[L.F_BOX] if axis == 0 else fpar[L.F_BOX_Y]
    per = ipar[L.I_PER_X] == 1 if axis == 0 else ipar[L.I_PER_Y] == 1
    g = gx if axis == 0 else gy
    band = ipar[L.I_BAND] == 1
    lo = fpar[L.F_BAND_LO]
    hi = fpar[L.F_BAND_HI]
    nprof = prof.shape[0]
    inv = fpar[L.F_PROF_INVW]
    count = 0
    for i in range(n):
        vx = buf[i, 0] - cx
        vy = buf[i, 1] - cy
        dt = t - pf[i, L.PF_TLOC]
        if axis == 0:
            z = pf[i, L.PF_X] + (pf[i, L.PF_VX] + 0.5 * g * dt) * dt
        else:
            z = pf[i, L.PF_Y] + (pf[i, L.PF_VY] + 0.5 * g * dt) * dt
        if per:
            z -= ext * math.floor(z / ext)
        if nprof > 0:
            k = min(max(int(z * inv), 0), nprof - 1)
            prof[k, 0] += 1.0
            prof[k, 1] += vx * vx
            prof[k, 2] += vy * vy
            prof[k, 3] += vx
            prof[k, 4] += vy
        if band and not (lo < z <= hi):
            continue
        buf[count, 0] = vx
        buf[count, 1] = vy
        count += 1
    accumulate_rows(buf, count, 0.0, 0.0, hist, fpar[L.F_HIST_LO], fpar[L.F_HIST_INVW], moments)


@nb.njit(cache=True, _nrt=False)
def sample_box_mix(t, pf, pi, spec, buf, hist, moments, prof, fpar, ipar):
    """:func:`sample_box` for a mixture: the c.o.m. velocity is mass-weighted, the profile's
    columns 1, 2 sum m v_x^2, m v_y^2 (so that their mean per disk is a temperature) and its
    column 5 sums r_i^2 (the area fraction of a bin is pi sum r_i^2 / area). The velocity
    histogram takes the c.o.m.-frame velocities, as for one species."""
    n = pf.shape[0]
    gx = fpar[L.F_GX]
    gy = fpar[L.F_GY]
    cx = 0.0
    cy = 0.0
    for i in range(n):
        dt = t - pf[i, L.PF_TLOC]
        vx = pf[i, L.PF_VX] + gx * dt
        vy = pf[i, L.PF_VY] + gy * dt
        buf[i, 0] = vx
        buf[i, 1] = vy
        m = spec[pi[i, L.PI_SPECIES], L.SP_MASS]
        cx += m * vx
        cy += m * vy
    cx /= fpar[L.F_MTOT]
    cy /= fpar[L.F_MTOT]
    axis = ipar[L.I_PROF_AXIS]
    ext = fpar[L.F_BOX] if axis == 0 else fpar[L.F_BOX_Y]
    per = ipar[L.I_PER_X] == 1 if axis == 0 else ipar[L.I_PER_Y] == 1
    g = gx if axis == 0 else gy
    band = ipar[L.I_BAND] == 1
    lo = fpar[L.F_BAND_LO]
    hi = fpar[L.F_BAND_HI]
    nprof = prof.shape[0]
    inv = fpar[L.F_PROF_INVW]
    count = 0
    for i in range(n):
        vx = buf[i, 0] - cx
        vy = buf[i, 1] - cy
        dt = t - pf[i, L.PF_TLOC]
        if axis == 0:
            z = pf[i, L.PF_X] + (pf[i, L.PF_VX] + 0.5 * g * dt) * dt
        else:
            z = pf[i, L.PF_Y] + (pf[i, L.PF_VY] + 0.5 * g * dt) * dt
        if per:
            z -= ext * math.floor(z / ext)
        if nprof > 0:
            s = pi[i, L.PI_SPECIES]
            m = spec[s, L.SP_MASS]
            r = spec[s, L.SP_RADIUS]
            k = min(max(int(z * inv), 0), nprof - 1)
            prof[k, 0] += 1.0
            prof[k, 1] += m * vx * vx
            prof[k, 2] += m * vy * vy
            prof[k, 3] += vx
            prof[k, 4] += vy
            prof[k, 5] += r * r
        if band and not (lo < z <= hi):
            continue
        buf[count, 0] = vx
        buf[count, 1] = vy
        count += 1
    accumulate_rows(buf, count, 0.0, 0.0, hist, fpar[L.F_HIST_LO], fpar[L.F_HIST_INVW], moments)


@nb.njit(cache=True, _nrt=False)
def sample_species(t, pf, pi, omega, spec, sp_mom, fpar, ipar):
    """Per-species sums of |v|^2, |v|^4 (c.o.m. frame: mass-weighted mean velocity removed)
    and I w^2 over every disk at time t, added to ``sp_mom`` (mixtures and rough disks).

    Under gravity (the box) each velocity is brought to t, v + g (t - t_loc); without it g = 0
    and the velocities are the stored ones."""
    n = pf.shape[0]
    mix = ipar[L.I_MIXTURE] == 1
    gx = 0.0
    gy = 0.0
    if ipar[L.I_GRAV] == 1:
        gx = fpar[L.F_GX]
        gy = fpar[L.F_GY]
    cx = 0.0
    cy = 0.0
    for i in range(n):
        m = spec[pi[i, L.PI_SPECIES], L.SP_MASS] if mix else 1.0
        dt = t - pf[i, L.PF_TLOC]
        cx += m * (pf[i, L.PF_VX] + gx * dt)
        cy += m * (pf[i, L.PF_VY] + gy * dt)
    cx /= fpar[L.F_MTOT]
    cy /= fpar[L.F_MTOT]
    for i in range(n):
        s = pi[i, L.PI_SPECIES]
        dt = t - pf[i, L.PF_TLOC]
        vx = pf[i, L.PF_VX] + gx * dt - cx
        vy = pf[i, L.PF_VY] + gy * dt - cy
        v2 = vx * vx + vy * vy
        sp_mom[s, L.SM_COUNT] += 1.0
        sp_mom[s, L.SM_V2] += v2
        sp_mom[s, L.SM_V4] += v2 * v2
        sp_mom[s, L.SM_IW2] += spec[s, L.SP_INERTIA] * omega[i] * omega[i]


@nb.njit(cache=True, inline="always")
def sampling_instant(
    t, pf, pi, omega, spec, sp_mom, buf, hist, moments, prof, fpar, ipar, acc, cnt
):
    """A sampling instant at time t: sample, count it, set the clock on."""
    if ipar[L.I_GEOM] == L.GEOM_BOX:
        if ipar[L.I_MIXTURE] == 1:
            sample_box_mix(t, pf, pi, spec, buf, hist, moments, prof, fpar, ipar)
        else:
            sample_box(t, pf, buf, hist, moments, prof, fpar, ipar)
    else:
        sample(t, pf, buf, hist, moments, prof, fpar, ipar)
    if ipar[L.I_MIXTURE] + ipar[L.I_ROUGH] > 0:
        sample_species(t, pf, pi, omega, spec, sp_mom, fpar, ipar)
    cnt[L.C_SAMPLES] += 1
    acc[L.A_SAMPLE_NEXT] = t + fpar[L.F_SAMPLE_DT]


@nb.njit(cache=True, inline="always")
def stalled(t, fpar, ipar, acc, cnt):
    """Count one particle event at time t; True if the last block of events shows a stall.

    Inelastic collapse shows as a block of ``I_STALL_BLOCK`` events taking ever less simulated
    time: a block shorter than ``F_STALL_RATIO`` times the moving average of blocks is a stall.
    """
    cnt[L.C_BLOCK_EVENTS] += 1
    if cnt[L.C_BLOCK_EVENTS] >= ipar[L.I_STALL_BLOCK]:
        span = t - acc[L.A_BLOCK_T0]
        ema = acc[L.A_BLOCK_EMA]
        if span <= 0.0 or (ema > 0.0 and span < fpar[L.F_STALL_RATIO] * ema):
            return True
        acc[L.A_BLOCK_EMA] = span if ema == 0.0 else 0.8 * ema + 0.2 * span
        acc[L.A_BLOCK_T0] = t
        cnt[L.C_BLOCK_EVENTS] = 0
    return False


@nb.njit(cache=True, inline="always")
def trace_full(trace, cnt, t, kind, a, b):
    """Append the event (t, kind, a, b) to the trace; True once the buffer is full."""
    w = cnt[L.C_TRACE]
    trace[w, 0] = t
    trace[w, 1] = kind
    trace[w, 2] = a
    trace[w, 3] = b
    cnt[L.C_TRACE] = w + 1
    return w + 1 >= trace.shape[0]
