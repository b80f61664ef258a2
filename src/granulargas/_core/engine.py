"""The event loop of the event-driven engine.

One call of :func:`run_events` processes events in time order until the simulated time reaches
``t_stop``, a collision target, or an event budget, and returns a status code. The Python layer
calls it in chunks, which is what makes progress bars, checkpoints and Ctrl-C possible; since all
of the engine's state lives in the arrays passed in, chunking never changes the trajectory.

Particle events (pair contacts, cell crossings, wall hits) come from an indexed binary heap with
one entry per disk; a prediction is stale when the partner's velocity-change counter moved on.
Global events (uniform-heating steps, sampling instants) are kept outside the heap, as two clocks.
"""

import math

import numba as nb
import numpy as np

from granulargas._core.cells import cell_insert, cell_of, cell_remove
from granulargas._core.collision import INF, normal_impulse
from granulargas._core.events import predict, predict_all_before, rescan_after_crossing
from granulargas._core.heap import heap_build, heap_update
from granulargas._core.heating import choose_subset, uniform_kicks, wall_kick_speed
from granulargas._core.layout import (
    A_BLOCK_EMA,
    A_BLOCK_T0,
    A_DISSIPATED,
    A_HEAT_NEXT,
    A_INJECTED,
    A_KE,
    A_KE_INT,
    A_PX,
    A_PY,
    A_SAMPLE_NEXT,
    A_T_KE,
    A_TIME,
    A_VIRIAL,
    A_WALL_IMPULSE,
    C_BLOCK_EVENTS,
    C_COLLISIONS,
    C_CROSSINGS,
    C_EVENTS,
    C_HEAT_STEPS,
    C_KICKS,
    C_SAMPLES,
    C_STALE,
    C_TC,
    C_TRACE,
    C_WALL,
    F_BOX,
    F_CELL_W,
    F_ETA,
    F_HEAT_DT,
    F_HIST_INVW,
    F_HIST_LO,
    F_KICK,
    F_ORIGIN,
    F_PROF_DR,
    F_RING_IN2,
    F_RING_OUT2,
    F_SAMPLE_DT,
    F_STALL_RATIO,
    F_TC,
    F_WALL_KICK,
    GEOM_CIRCLE,
    GEOM_PERIODIC,
    I_GEOM,
    I_HEAT,
    I_HEAT_K,
    I_M,
    I_RING,
    I_SAMPLING,
    I_STALL_BLOCK,
    I_TRACE,
    I_WALL_KICK,
    KIND_PAIR,
    KIND_WALL,
    PF_CAND_T,
    PF_CROSS_T,
    PF_TLOC,
    PF_VX,
    PF_VY,
    PF_WALL_T,
    PF_X,
    PF_Y,
    PI_CAND_C,
    PI_CAND_P,
    PI_CELL,
    PI_COUNT,
    PI_CROSS,
    S_BUDGET,
    S_COLLISIONS,
    S_STALL,
    S_TIME,
    S_TRACE_FULL,
)
from granulargas._core.sampling import accumulate_rows


@nb.njit(cache=True)
def build(pf, pi, head, ev_t, heap, hkey, slot, fpar, ipar, acc):
    """(Re)build cells, all predictions and the heap for positions valid at ``acc[A_TIME]``."""
    n = pf.shape[0]
    m = ipar[I_M]
    inv_w = 1.0 / fpar[F_CELL_W]
    t = acc[A_TIME]
    head[:] = -1
    for i in range(n):
        pf[i, PF_TLOC] = t
        cell_insert(pi, head, i, cell_of(pf[i, PF_X], pf[i, PF_Y], fpar[F_ORIGIN], inv_w, m))
    for i in range(n):
        predict(i, pf, pi, head, ev_t, fpar, ipar)
    heap_build(heap, hkey, slot, ev_t)


@nb.njit(cache=True)
def positions_at(pf, t, fpar, ipar, out):
    """Positions of all disks at time t, written to ``out`` (the state itself is not touched)."""
    periodic = ipar[I_GEOM] == GEOM_PERIODIC
    box = fpar[F_BOX]
    for i in range(pf.shape[0]):
        dt = t - pf[i, PF_TLOC]
        x = pf[i, PF_X] + pf[i, PF_VX] * dt
        y = pf[i, PF_Y] + pf[i, PF_VY] * dt
        if periodic:
            x -= box * math.floor(x / box)
            y -= box * math.floor(y / box)
        out[i, 0] = x
        out[i, 1] = y


@nb.njit(cache=True, inline="always")
def _advance(i, t, pf):
    dt = t - pf[i, PF_TLOC]
    pf[i, PF_X] += pf[i, PF_VX] * dt
    pf[i, PF_Y] += pf[i, PF_VY] * dt
    pf[i, PF_TLOC] = t


@nb.njit(cache=True, inline="always")
def _integrate_energy(acc, t, n):
    """Add the c.o.m.-frame kinetic energy held since the last velocity change to its integral."""
    ke_com = acc[A_KE] - 0.5 * (acc[A_PX] * acc[A_PX] + acc[A_PY] * acc[A_PY]) / n
    acc[A_KE_INT] += ke_com * (t - acc[A_T_KE])
    acc[A_T_KE] = t


@nb.njit(cache=True)
def _sample(t, pf, buf, hist, moments, prof, fpar, ipar):
    """One sampling instant: gather the sampled disks' c.o.m.-frame velocities, then bin them."""
    n = pf.shape[0]
    cx = 0.0
    cy = 0.0
    for i in range(n):
        cx += pf[i, PF_VX]
        cy += pf[i, PF_VY]
    cx /= n
    cy /= n
    ring = ipar[I_RING] == 1
    r_in2 = fpar[F_RING_IN2]
    r_out2 = fpar[F_RING_OUT2]
    nprof = prof.shape[0]
    need_r = ring or nprof > 0
    inv_dr = 1.0 / fpar[F_PROF_DR] if nprof > 0 else 0.0
    count = 0
    for i in range(n):
        vx = pf[i, PF_VX] - cx
        vy = pf[i, PF_VY] - cy
        if need_r:
            dt = t - pf[i, PF_TLOC]
            x = pf[i, PF_X] + pf[i, PF_VX] * dt
            y = pf[i, PF_Y] + pf[i, PF_VY] * dt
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
    accumulate_rows(buf, count, 0.0, 0.0, hist, fpar[F_HIST_LO], fpar[F_HIST_INVW], moments)


@nb.njit(cache=True)
def _move_cell(i, code, pf, pi, head, fpar, ipar):
    """Put disk i into the cell beyond face ``code``, wrapping its position in the periodic box."""
    m = ipar[I_M]
    c = pi[i, PI_CELL]
    cx = c % m
    cy = c // m
    box = fpar[F_BOX]
    periodic = ipar[I_GEOM] == GEOM_PERIODIC
    if code == 0:
        cx += 1
        if cx == m:
            cx = 0
            pf[i, PF_X] -= box
    elif code == 1:
        cx -= 1
        if cx < 0:
            cx = m - 1
            pf[i, PF_X] += box
    elif code == 2:
        cy += 1
        if cy == m:
            cy = 0
            pf[i, PF_Y] -= box
    else:
        cy -= 1
        if cy < 0:
            cy = m - 1
            pf[i, PF_Y] += box
    if not periodic and (cx < 0 or cx >= m or cy < 0 or cy >= m):
        return  # cannot happen: the wall is hit first; kept as a guard against round-off
    cell_remove(pi, head, i)
    cell_insert(pi, head, i, cx + m * cy)


@nb.njit(cache=True)
def run_events(
    pf,
    tlast,
    pi,
    head,
    ev_t,
    heap,
    hkey,
    slot,
    perm,
    kick_buf,
    hist,
    moments,
    prof,
    trace,
    fpar,
    ipar,
    acc,
    cnt,
    rng,
    t_stop,
    collision_target,
    event_budget,
):
    """Process events until ``t_stop``, ``collision_target`` or ``event_budget``.

    Parameters
    ----------
    pf, pi : (N, PF_COLS) float64 and (N, PI_COLS) int32 ndarray
        Per-disk state and event data: positions (valid at each disk's local time),
        velocities, local times, predictions (see :mod:`granulargas._core.layout`).
    tlast : (N,) float64 ndarray
        Time of each disk's last pair collision (TC model).
    head : (m*m,) int64 ndarray
        First disk of each cell, -1 if empty.
    ev_t, heap, hkey, slot : (N,) ndarray
        Event time of each disk, and the indexed heap over them (particles, keys, slots).
    perm, kick_buf : (N,) int64 and (N, 2) float64 ndarray
        Scratch space for uniform heating.
    hist, moments, prof : ndarray
        Velocity histogram and power sums, radial profile (0 rows when unused).
    trace : (K, 4) float64 ndarray
        Event trace buffer (time, kind, i, j), used when ``ipar[I_TRACE]`` is 1.
    fpar, ipar, acc, cnt : ndarray
        Parameters, running sums and counters.
    rng : numpy.random.Generator
        Source of all randomness (kicks, heated subsets).
    t_stop : float
        Simulated time at which to stop.
    collision_target : int
        Stop right after the collision counter reaches this value.
    event_budget : int
        Stop after this many particle events in this call.

    Returns
    -------
    int
        Status: S_TIME, S_COLLISIONS, S_BUDGET, S_TRACE_FULL or S_STALL.
    """
    n = pf.shape[0]
    eta = fpar[F_ETA]
    tc = fpar[F_TC]
    heat_mode = ipar[I_HEAT]
    heat_dt = fpar[F_HEAT_DT]
    wall_mode = ipar[I_WALL_KICK]
    wall_scale = fpar[F_WALL_KICK]
    box = fpar[F_BOX]
    periodic = ipar[I_GEOM] == GEOM_PERIODIC
    tracing = ipar[I_TRACE] == 1
    block = ipar[I_STALL_BLOCK]
    stall_ratio = fpar[F_STALL_RATIO]
    done = 0
    while True:
        i = heap[0]
        t_part = hkey[0]
        t_heat = acc[A_HEAT_NEXT] if heat_mode > 0 else INF
        t_samp = acc[A_SAMPLE_NEXT] if ipar[I_SAMPLING] == 1 else INF
        t_glob = min(t_heat, t_samp)
        if min(t_part, t_glob) > t_stop:
            acc[A_TIME] = t_stop
            return S_TIME
        if t_glob <= t_part:
            t = t_glob
            acc[A_TIME] = t
            if t_samp <= t_heat:
                _sample(t, pf, kick_buf, hist, moments, prof, fpar, ipar)
                cnt[C_SAMPLES] += 1
                acc[A_SAMPLE_NEXT] = t + fpar[F_SAMPLE_DT]
            else:
                _integrate_energy(acc, t, n)
                if heat_mode == 1:
                    uniform_kicks(perm, n, t, pf, pi, kick_buf, fpar[F_KICK], acc, rng)
                    cnt[C_KICKS] += n
                    # every prediction is now stale: redo all up to the next step, heapify
                    predict_all_before(t + heat_dt, pf, pi, head, ev_t, fpar, ipar)
                    heap_build(heap, hkey, slot, ev_t)
                else:
                    k_heat = ipar[I_HEAT_K]
                    choose_subset(perm, k_heat, rng)
                    uniform_kicks(perm, k_heat, t, pf, pi, kick_buf, fpar[F_KICK],
                                  acc, rng)
                    cnt[C_KICKS] += k_heat
                    for a in range(k_heat):
                        k = perm[a]
                        predict(k, pf, pi, head, ev_t, fpar, ipar)
                        heap_update(heap, hkey, slot, ev_t, k)
                cnt[C_HEAT_STEPS] += 1
                acc[A_HEAT_NEXT] = t + heat_dt
            # global events count against the budget too, so that the kernel returns (progress,
            # Ctrl-C, checkpoints) even when heating or sampling is far more frequent than events
            done += 1
            if done >= event_budget:
                return S_BUDGET
            continue

        t = t_part
        acc[A_TIME] = t
        cnt[C_EVENTS] += 1
        done += 1
        if t == pf[i, PF_CAND_T]:
            j = pi[i, PI_CAND_P]
            _advance(i, t, pf)
            if j < 0 or pi[j, PI_COUNT] != pi[i, PI_CAND_C]:
                cnt[C_STALE] += 1
                predict(i, pf, pi, head, ev_t, fpar, ipar)
                heap_update(heap, hkey, slot, ev_t, i)
            else:
                _advance(j, t, pf)
                dx = pf[i, PF_X] - pf[j, PF_X]
                dy = pf[i, PF_Y] - pf[j, PF_Y]
                if periodic:
                    dx -= box * round(dx / box)
                    dy -= box * round(dy / box)
                e = eta
                if tc > 0.0 and (t - tlast[i] < tc or t - tlast[j] < tc):
                    e = 1.0
                    cnt[C_TC] += 1
                dvx = pf[i, PF_VX] - pf[j, PF_VX]
                dvy = pf[i, PF_VY] - pf[j, PF_VY]
                nx, ny, s, gn = normal_impulse(dx, dy, dvx, dvy, e)
                if gn < 0.0:
                    _integrate_energy(acc, t, n)
                    pf[i, PF_VX] -= s * nx
                    pf[i, PF_VY] -= s * ny
                    pf[j, PF_VX] += s * nx
                    pf[j, PF_VY] += s * ny
                    loss = 0.25 * (1.0 - e * e) * gn * gn
                    acc[A_DISSIPATED] += loss
                    acc[A_KE] -= loss
                    acc[A_VIRIAL] -= s * math.sqrt(dx * dx + dy * dy)
                tlast[i] = t
                tlast[j] = t
                pi[i, PI_COUNT] += 1
                pi[j, PI_COUNT] += 1
                cnt[C_COLLISIONS] += 1
                predict(i, pf, pi, head, ev_t, fpar, ipar)
                heap_update(heap, hkey, slot, ev_t, i)
                predict(j, pf, pi, head, ev_t, fpar, ipar)
                heap_update(heap, hkey, slot, ev_t, j)
                if tracing:
                    w = cnt[C_TRACE]
                    trace[w, 0] = t
                    trace[w, 1] = KIND_PAIR
                    trace[w, 2] = min(i, j)
                    trace[w, 3] = max(i, j)
                    cnt[C_TRACE] = w + 1
                    if w + 1 >= trace.shape[0]:
                        return S_TRACE_FULL
                if cnt[C_COLLISIONS] >= collision_target:
                    return S_COLLISIONS
        elif t == pf[i, PF_WALL_T]:
            _advance(i, t, pf)
            x = pf[i, PF_X]
            y = pf[i, PF_Y]
            inv = 1.0 / math.sqrt(x * x + y * y)
            nx = x * inv
            ny = y * inv
            vx = pf[i, PF_VX]
            vy = pf[i, PF_VY]
            vn = vx * nx + vy * ny
            if vn > 0.0:
                _integrate_energy(acc, t, n)
                kick = wall_kick_speed(wall_mode, wall_scale, rng)
                dvn = -2.0 * vn - kick
                nvx = vx + dvn * nx
                nvy = vy + dvn * ny
                de = 0.5 * (nvx * nvx + nvy * nvy - vx * vx - vy * vy)
                acc[A_KE] += de
                acc[A_INJECTED] += de
                acc[A_PX] += nvx - vx
                acc[A_PY] += nvy - vy
                acc[A_WALL_IMPULSE] -= dvn
                pf[i, PF_VX] = nvx
                pf[i, PF_VY] = nvy
                pi[i, PI_COUNT] += 1
                cnt[C_WALL] += 1
                if wall_mode > 0:
                    cnt[C_KICKS] += 1
            predict(i, pf, pi, head, ev_t, fpar, ipar)
            heap_update(heap, hkey, slot, ev_t, i)
            if tracing:
                w = cnt[C_TRACE]
                trace[w, 0] = t
                trace[w, 1] = KIND_WALL
                trace[w, 2] = i
                trace[w, 3] = -1
                cnt[C_TRACE] = w + 1
                if w + 1 >= trace.shape[0]:
                    return S_TRACE_FULL
        else:
            code = pi[i, PI_CROSS]
            _advance(i, t, pf)
            _move_cell(i, code, pf, pi, head, fpar, ipar)
            cnt[C_CROSSINGS] += 1
            rescan_after_crossing(i, code, pf, pi, head, ev_t, fpar, ipar)
            heap_update(heap, hkey, slot, ev_t, i)

        cnt[C_BLOCK_EVENTS] += 1
        if cnt[C_BLOCK_EVENTS] >= block:
            # Inelastic collapse shows as a block of events taking ever less simulated time.
            span = t - acc[A_BLOCK_T0]
            ema = acc[A_BLOCK_EMA]
            if span <= 0.0 or (ema > 0.0 and span < stall_ratio * ema):
                return S_STALL
            acc[A_BLOCK_EMA] = span if ema == 0.0 else 0.8 * ema + 0.2 * span
            acc[A_BLOCK_T0] = t
            cnt[C_BLOCK_EVENTS] = 0
        if done >= event_budget:
            return S_BUDGET


def new_tables(n, m):
    """Allocate the engine's per-disk tables for n disks on an m x m grid."""
    from granulargas._core.layout import PF_COLS, PI_COLS

    pf = np.zeros((n, PF_COLS))
    pf[:, PF_CAND_T] = np.inf
    pf[:, PF_CROSS_T] = np.inf
    pf[:, PF_WALL_T] = np.inf
    pi = np.zeros((n, PI_COLS), dtype=np.int32)
    pi[:, PI_CAND_P] = -1
    pi[:, PI_CAND_C] = 0
    pi[:, PI_CROSS] = -1
    return pf, np.full(n, -np.inf), pi, np.full(m * m, -1, dtype=np.int64)


__all__ = ["GEOM_CIRCLE", "build", "new_tables", "positions_at", "run_events"]
