"""The event loop of the event-driven engine.

One call of :func:`run_events` processes events in time order until the simulated time reaches
``t_stop``, a collision target, or an event budget, and returns a status code. The Python layer
calls it in chunks, which is what makes progress bars, checkpoints and Ctrl-C possible; since all
of the engine's state lives in the arrays passed in, chunking never changes the trajectory.

Events follow DynamO's taxonomy, each kind with its predictor and executor in its own module:

- *interactions* (:mod:`.interactions`): pair contacts, the pair rule;
- *locals* (:mod:`.walls`): wall hits;
- *globals* (:mod:`.cells`, :mod:`.events`): cell crossings;
- *system events* (:mod:`.system`): uniform-heating steps and sampling instants.

Particle events (the first three) come from the event queue (:mod:`.queue`, a tournament tree
with one leaf per disk); a prediction is stale when the partner's velocity-change counter moved
on. System events are kept outside the queue, as clocks. The loop only picks the earliest event
and dispatches it to one of the ``*_event`` handlers below, which execute it, repredict the disks
it changed and update the queue. The handlers return ``S_NONE`` to continue, or the status with
which the kernel returns.
"""

import math

import numba as nb
import numpy as np

from granulargas._core import layout as L
from granulargas._core.cells import cell_insert, cell_of, cell_of_xy, move_cell, move_cell_box
from granulargas._core.events import (
    predict,
    predict_box,
    rescan_after_crossing,
    rescan_after_crossing_box,
)
from granulargas._core.interactions import pair_collide
from granulargas._core.queue import queue_build, queue_root, queue_update, queue_update_root
from granulargas._core.sampling import (
    PAIRWISE_TASKS,
    PAIRWISE_VALUES,
    kinetic_energy_mixture_numpy_order_into,
    kinetic_energy_numpy_order_into,
    pairwise_sum_into,
)
from granulargas._core.state import advance, advance_field, flight
from granulargas._core.structure import (
    count_at_least,
    neighbour_counts_box_into,
    neighbour_counts_into,
)
from granulargas._core.system import (
    heating_step,
    next_heating,
    next_sampling,
    sampling_instant,
    stalled,
    trace_full,
)
from granulargas._core.walls import box_wall_hit, wall_hit

# Numba keys a cached kernel on its own file's timestamp, yet the kernels here carry the
# compiled code of the functions they inline from events, queue and the other modules: a
# checkout that changes those (issue 12's ninth pass: the crossing's rescan, inlined) must also
# change this file, or an existing cache would keep the old code (README, "clear the cache").


@nb.njit(cache=True)
def build(pf, pi, head, ev_t, qtime, qwho, fpar, ipar, acc):
    """(Re)build cells, all predictions and the event queue for positions valid at
    ``acc[A_TIME]``."""
    n = pf.shape[0]
    m = ipar[L.I_M]
    inv_w = 1.0 / fpar[L.F_CELL_W]
    t = acc[L.A_TIME]
    head[:] = -1
    box = ipar[L.I_GEOM] == L.GEOM_BOX
    for i in range(n):
        pf[i, L.PF_TLOC] = t
        if box:
            c = cell_of_xy(pf[i, L.PF_X], pf[i, L.PF_Y], fpar, ipar)
        else:
            c = cell_of(pf[i, L.PF_X], pf[i, L.PF_Y], fpar[L.F_ORIGIN], inv_w, m)
        cell_insert(pi, head, i, c)
    for i in range(n):
        if box:
            predict_box(i, pf, pi, head, ev_t, fpar, ipar)
        else:
            predict(i, pf, pi, head, ev_t, fpar, ipar)
    queue_build(qtime, qwho, ev_t)


@nb.njit(cache=True)
def positions_at(pf, t, fpar, ipar, out):
    """Positions of all disks at time t, written to ``out`` (the state itself is not touched)."""
    if ipar[L.I_GEOM] == L.GEOM_BOX:
        _box_positions_at(pf, t, fpar, ipar, out)
        return
    periodic = ipar[L.I_GEOM] == L.GEOM_PERIODIC
    box = fpar[L.F_BOX]
    for i in range(pf.shape[0]):
        dt = t - pf[i, L.PF_TLOC]
        x = pf[i, L.PF_X] + pf[i, L.PF_VX] * dt
        y = pf[i, L.PF_Y] + pf[i, L.PF_VY] * dt
        if periodic:
            x -= box * math.floor(x / box)
            y -= box * math.floor(y / box)
        out[i, 0] = x
        out[i, 1] = y


@nb.njit(cache=True)
def _box_positions_at(pf, t, fpar, ipar, out):
    """:func:`positions_at` in the box: parabolas under gravity, wrapped on periodic axes."""
    gx = fpar[L.F_GX]
    gy = fpar[L.F_GY]
    w = fpar[L.F_BOX]
    h = fpar[L.F_BOX_Y]
    perx = ipar[L.I_PER_X] == 1
    pery = ipar[L.I_PER_Y] == 1
    for i in range(pf.shape[0]):
        x, y, _, _ = flight(
            pf[i, L.PF_X],
            pf[i, L.PF_Y],
            pf[i, L.PF_VX],
            pf[i, L.PF_VY],
            t - pf[i, L.PF_TLOC],
            gx,
            gy,
        )
        if perx:
            x -= w * math.floor(x / w)
        if pery:
            y -= h * math.floor(y / h)
        out[i, 0] = x
        out[i, 1] = y


@nb.njit(cache=True)
def velocities_at(pf, t, fpar, out):
    """Velocities of all disks at time t (they change in flight under gravity)."""
    gx = fpar[L.F_GX]
    gy = fpar[L.F_GY]
    for i in range(pf.shape[0]):
        dt = t - pf[i, L.PF_TLOC]
        out[i, 0] = pf[i, L.PF_VX] + gx * dt
        out[i, 1] = pf[i, L.PF_VY] + gy * dt


def new_series_scratch(n, gravity):
    """Scratch of :func:`series_point` for n disks: positions (n, 2), velocities (n, 2) under
    gravity (else (0, 2)), int64 (counts, the neighbour count's scratch, the pairwise sums'
    stack) and float64 (sums, sorted coordinates, partial sums) arrays."""
    return (
        np.empty((n, 2)),
        np.empty((n if gravity else 0, 2)),
        np.empty(6 * n + 2 + 2 * PAIRWISE_TASKS, dtype=np.int64),
        np.empty(2 * n + PAIRWISE_VALUES),
    )


@nb.njit(cache=True, _nrt=False)
def series_point(t, pf, pi, spec, fpar, ipar, cnt, sctl, sctf, series, spos, svel, siscr, sfscr):
    """Take a run's series point at time t into row ``sctl[SC_ROWS]`` of ``series`` and move
    ``SC_ROWS`` and ``SC_NEXT`` on (``SC_EVERY``).

    The row holds what the Python layer computed before the loop took the points
    (``granulargas.api.simulate``), bit for bit: the time, the collision count, the kinetic
    energy in the c.o.m. frame (:meth:`Engine.kinetic_energy`'s NumPy order of additions), the
    fraction of disks with at least ``sctl[SC_KMIN]`` others within ``sctf[ST_CUT]``, and in
    the box the potential energy ``-sum m g . r`` (NumPy's pairwise sums). Nothing is
    allocated: ``spos``, ``svel``, ``siscr``, ``sfscr`` come from :func:`new_series_scratch`.
    """
    n = pf.shape[0]
    positions_at(pf, t, fpar, ipar, spos)
    counts = siscr[:n]
    nscr = siscr[n : 6 * n + 2]
    tasks = siscr[6 * n + 2 :]
    fscr = sfscr[: 2 * n]
    vals = sfscr[2 * n :]
    mix = ipar[L.I_MIXTURE] == 1
    if ipar[L.I_GRAV] == 1:
        velocities_at(pf, t, fpar, svel)
        if mix:
            ke = kinetic_energy_mixture_numpy_order_into(
                svel, pi[:, L.PI_SPECIES], spec[:, L.SP_MASS], fscr, tasks, vals
            )
        else:
            ke = kinetic_energy_numpy_order_into(svel, fscr, tasks, vals)
    else:
        vel = pf[:, L.PF_VX : L.PF_VY + 1]
        if mix:
            ke = kinetic_energy_mixture_numpy_order_into(
                vel, pi[:, L.PI_SPECIES], spec[:, L.SP_MASS], fscr, tasks, vals
            )
        else:
            ke = kinetic_energy_numpy_order_into(vel, fscr, tasks, vals)
    geom = ipar[L.I_GEOM]
    if geom == L.GEOM_BOX:
        neighbour_counts_box_into(
            spos, sctf[L.ST_CUT], sctf[L.ST_LENGTH], sctf[L.ST_HEIGHT], counts, nscr, fscr
        )
    else:
        neighbour_counts_into(
            spos, sctf[L.ST_CUT], geom == L.GEOM_PERIODIC, sctf[L.ST_LENGTH], counts, nscr, fscr
        )
    cluster = count_at_least(counts, sctl[L.SC_KMIN]) / n
    potential = 0.0
    gx = fpar[L.F_GX]
    gy = fpar[L.F_GY]
    if geom == L.GEOM_BOX and not (gx == 0.0 and gy == 0.0):
        if mix:
            for i in range(n):
                fscr[i] = spec[pi[i, L.PI_SPECIES], L.SP_MASS] * spos[i, 0]
            sx = pairwise_sum_into(fscr[:n], tasks, vals)
            for i in range(n):
                fscr[i] = spec[pi[i, L.PI_SPECIES], L.SP_MASS] * spos[i, 1]
            sy = pairwise_sum_into(fscr[:n], tasks, vals)
        else:
            sx = pairwise_sum_into(spos[:, 0], tasks, vals)
            sy = pairwise_sum_into(spos[:, 1], tasks, vals)
        potential = -(gx * sx + gy * sy)
    r = sctl[L.SC_ROWS]
    series[r, L.SR_TIME] = t
    series[r, L.SR_COLLISIONS] = cnt[L.C_COLLISIONS]
    series[r, L.SR_KE] = ke
    series[r, L.SR_CLUSTER] = cluster
    series[r, L.SR_POTENTIAL] = potential
    sctl[L.SC_ROWS] = r + 1
    sctl[L.SC_NEXT] += sctl[L.SC_EVERY]


@nb.njit(cache=True, inline="always")
def interaction_event(
    i,
    t,
    pf,
    tlast,
    pi,
    omega,
    spec,
    pcount,
    head,
    ev_t,
    qtime,
    qwho,
    trace,
    fpar,
    ipar,
    acc,
    cnt,
    collision_target,
):
    """Disk i's pair candidate is due at t: collide, or repredict i if the partner moved on."""
    j = pi[i, L.PI_CAND_P]
    advance(i, t, pf)
    if j < 0 or pi[j, L.PI_COUNT] != pi[i, L.PI_CAND_C]:
        cnt[L.C_STALE] += 1
        predict(i, pf, pi, head, ev_t, fpar, ipar)
        queue_update_root(qtime, qwho, ev_t, i)
        return L.S_NONE
    advance(j, t, pf)
    pair_collide(i, j, t, pf, tlast, pi, omega, spec, pcount, fpar, ipar, acc, cnt)
    pi[i, L.PI_COUNT] += 1
    pi[j, L.PI_COUNT] += 1
    cnt[L.C_COLLISIONS] += 1
    predict(i, pf, pi, head, ev_t, fpar, ipar)
    queue_update_root(qtime, qwho, ev_t, i)
    predict(j, pf, pi, head, ev_t, fpar, ipar)
    queue_update(qtime, qwho, ev_t, j)
    if ipar[L.I_TRACE] == 1 and trace_full(trace, cnt, t, L.KIND_PAIR, min(i, j), max(i, j)):
        return L.S_TRACE_FULL
    if cnt[L.C_COLLISIONS] >= collision_target:
        return L.S_COLLISIONS
    return L.S_NONE


@nb.njit(cache=True, inline="always")
def local_event(
    i,
    t,
    pf,
    pi,
    omega,
    spec,
    pcount,
    head,
    ev_t,
    qtime,
    qwho,
    trace,
    fpar,
    ipar,
    acc,
    cnt,
    rng,
):
    """Disk i hits the wall at t."""
    advance(i, t, pf)
    wall_hit(i, t, pf, pi, omega, spec, pcount, fpar, ipar, acc, cnt, rng)
    predict(i, pf, pi, head, ev_t, fpar, ipar)
    queue_update_root(qtime, qwho, ev_t, i)
    if ipar[L.I_TRACE] == 1 and trace_full(trace, cnt, t, L.KIND_WALL, i, -1):
        return L.S_TRACE_FULL
    return L.S_NONE


@nb.njit(cache=True, inline="always")
def global_event(i, t, pf, pi, head, ev_t, qtime, qwho, fpar, ipar, cnt):
    """Disk i leaves its cell at t: move it to the next cell, scan the cells now adjacent."""
    code = pi[i, L.PI_CROSS]
    advance(i, t, pf)
    move_cell(i, code, pf, pi, head, fpar, ipar)
    cnt[L.C_CROSSINGS] += 1
    rescan_after_crossing(i, code, pf, pi, head, ev_t, fpar, ipar)
    queue_update_root(qtime, qwho, ev_t, i)


@nb.njit(cache=True, inline="always")
def system_event(
    t,
    t_heat,
    t_samp,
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
    hist,
    moments,
    prof,
    omega,
    spec,
    sp_mom,
    pcount,
    fpar,
    ipar,
    acc,
    cnt,
    rng,
):
    """The earlier of the heating step (at t_heat) and the sampling instant (at t_samp), at t;
    sampling first when both fall together."""
    if t_samp <= t_heat:
        sampling_instant(
            t, pf, pi, omega, spec, sp_mom, kick_buf, hist, moments, prof, fpar, ipar, acc, cnt
        )
    else:
        heating_step(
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
        )


@nb.njit(cache=True, inline="always")
def _first_target(collision_target, sctl):
    """The collision count at which the loop next stops: the caller's target or the next
    series point, whichever comes first."""
    nxt = sctl[L.SC_NEXT]
    if nxt >= 0 and nxt < collision_target:
        return nxt
    return collision_target


@nb.njit(cache=True, inline="always")
def _at_series_point(
    t, pf, pi, spec, fpar, ipar, cnt, moments, sctl, sctf, series, spos, svel, siscr, sfscr,
    collision_target, spent, event_budget,
):  # fmt: skip
    """Take the series point due now; return the loop's status: the caller's target reached,
    the buffer full, the samples or the time the caller waits for reached, the call's event
    budget used
    (``spent`` events before this point), or S_NONE to go on.

    Going on is exactly what a return to the caller at the point and a new call would do: the
    event at the point is not counted in the stall check's block (whose sums are part of the
    state), and the event budget starts afresh (the caller sets ``done`` to 0), so that a
    budget's stops fall on the same events as before the loop took the points; a call that has
    used a budget's worth of events returns at the point, so that it takes at most two budgets.
    """
    series_point(t, pf, pi, spec, fpar, ipar, cnt, sctl, sctf, series, spos, svel, siscr, sfscr)
    if cnt[L.C_COLLISIONS] >= collision_target:
        return L.S_COLLISIONS
    if (
        sctl[L.SC_ROWS] >= sctl[L.SC_CAP]
        or moments[0] >= sctf[L.ST_SAMPLES]
        or t - sctf[L.ST_T0] >= sctf[L.ST_ELAPSED]
    ):
        return L.S_SERIES_FULL
    if spent >= event_budget:
        return L.S_BUDGET
    return L.S_NONE


# No reference counting (_nrt=False, as every non-inline helper it calls, see _core/__init__):
# the loop allocates nothing, and Numba's refcount pruning leaves in place many of the increments
# that inlining the event handlers (which take arrays) creates: measured +13 % instructions per
# event with them.
@nb.njit(cache=True, _nrt=False)
def run_events(
    pf,
    tlast,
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
    hist,
    moments,
    prof,
    trace,
    omega,
    spec,
    sp_mom,
    pcount,
    fpar,
    ipar,
    acc,
    cnt,
    rng,
    series,
    sctl,
    sctf,
    spos,
    svel,
    siscr,
    sfscr,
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
    ev_t : (N,) float64 ndarray
        Event time of each disk.
    qtime, qwho : (2 P,) float64 and int64 ndarray
        The event queue over ``ev_t`` (:mod:`granulargas._core.queue`, P >= N a power of 2).
    perm, kick_buf : (N,) int64 and (N, 2) float64 ndarray
        Scratch space for uniform heating and sampling.
    sort_f, sort_i : float64 and int64 ndarray
        Scratch space of the prediction after a step that kicks every disk
        (:func:`granulargas._core.events.new_sort_buffers`; any size without such steps).
    kick_rng : (4,) or (0,) uint64 ndarray
        State of the in-kernel generator of the kicks of every disk (:mod:`_core.rng`), or
        empty: those kicks, and any others, then come from ``rng``.
    hist, moments, prof : ndarray
        Velocity histogram and power sums, radial profile (0 rows when unused).
    trace : (K, 4) float64 ndarray
        Event trace buffer (time, kind, i, j), used when ``ipar[I_TRACE]`` is 1.
    omega : (N,) float64 ndarray
        Angular velocity of each disk (changed only by rough collisions).
    spec : (S, SP_COLS) float64 ndarray
        Species table: radius, mass, moment of inertia of each species (``PI_SPECIES``).
    sp_mom : (S, SM_COLS) float64 ndarray
        Per-species sums over the sampling instants (mixtures and rough disks).
    pcount : (S, S + 1) int64 ndarray
        Pair collisions per species pair (symmetric) and, in the last column, kicks per
        species (mixtures only; one species leaves it alone).
    fpar, ipar, acc, cnt : ndarray
        Parameters, running sums and counters.
    rng : numpy.random.Generator
        Source of all randomness (kicks, heated subsets).
    series, sctl, sctf : ndarray
        A run's series points (:func:`series_point`): rows (K, SR_COLS), control (SC_*) and
        the cluster measure's geometry (ST_*). With ``sctl[SC_NEXT]`` >= 0 the loop takes a
        point right after the collision that brings the count to it, at most ``SC_CAP`` in
        this call, and returns at the first point with ``moments[0] >= sctf[ST_SAMPLES]``
        or ``t - sctf[ST_T0] >= sctf[ST_ELAPSED]``; -1 takes none. After a point the loop
        goes on as a new call would (the event budget counts from there), unless the call has
        used ``event_budget`` events by then: it returns at that point (S_BUDGET), so a call
        takes at most twice the budget.
    spos, svel, siscr, sfscr : ndarray
        Scratch of the series points (:func:`new_series_scratch`).
    t_stop : float
        Simulated time at which to stop.
    collision_target : int
        Stop right after the collision counter reaches this value.
    event_budget : int
        Stop after this many events (particle and system events) in this call.

    Returns
    -------
    int
        Status: S_TIME, S_COLLISIONS, S_BUDGET, S_TRACE_FULL, S_STALL or S_SERIES_FULL.
    """
    done = 0
    spent = 0  # events before the last series point of this call
    target = _first_target(collision_target, sctl)
    # only a system event moves the next system event (the loop's stores to the other arrays
    # could alias acc, so the compiler would reload it after every event)
    t_heat = next_heating(ipar, acc)
    t_samp = next_sampling(ipar, acc)
    t_sys = min(t_heat, t_samp)
    while True:
        i, t_part = queue_root(qtime, qwho)
        if min(t_part, t_sys) > t_stop:
            acc[L.A_TIME] = t_stop
            return L.S_TIME
        if t_sys <= t_part:
            acc[L.A_TIME] = t_sys
            system_event(
                t_sys,
                t_heat,
                t_samp,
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
                hist,
                moments,
                prof,
                omega,
                spec,
                sp_mom,
                pcount,
                fpar,
                ipar,
                acc,
                cnt,
                rng,
            )
            t_heat = next_heating(ipar, acc)
            t_samp = next_sampling(ipar, acc)
            t_sys = min(t_heat, t_samp)
            # system events count against the budget too, so that the kernel returns (progress,
            # Ctrl-C, checkpoints) even when heating or sampling is far more frequent than events
            done += 1
            if done >= event_budget:
                return L.S_BUDGET
            continue

        t = t_part
        acc[L.A_TIME] = t
        cnt[L.C_EVENTS] += 1
        done += 1
        # which of disk i's three predictions is due (see events.event_time)
        if t == pf[i, L.PF_CAND_T]:
            status = interaction_event(
                i,
                t,
                pf,
                tlast,
                pi,
                omega,
                spec,
                pcount,
                head,
                ev_t,
                qtime,
                qwho,
                trace,
                fpar,
                ipar,
                acc,
                cnt,
                target,
            )
        elif t == pf[i, L.PF_WALL_T]:
            status = local_event(
                i,
                t,
                pf,
                pi,
                omega,
                spec,
                pcount,
                head,
                ev_t,
                qtime,
                qwho,
                trace,
                fpar,
                ipar,
                acc,
                cnt,
                rng,
            )
        else:
            global_event(i, t, pf, pi, head, ev_t, qtime, qwho, fpar, ipar, cnt)
            status = L.S_NONE
        if status != L.S_NONE:
            if status == L.S_COLLISIONS and cnt[L.C_COLLISIONS] == sctl[L.SC_NEXT]:
                spent += done
                status = _at_series_point(
                    t, pf, pi, spec, fpar, ipar, cnt, moments, sctl, sctf, series, spos, svel,
                    siscr, sfscr, collision_target, spent, event_budget,
                )  # fmt: skip
                if status == L.S_NONE:  # on, as a new call would (_at_series_point)
                    target = _first_target(collision_target, sctl)
                    done = 0
                    continue
            return status
        if stalled(t, fpar, ipar, acc, cnt):
            return L.S_STALL
        if done >= event_budget:
            return L.S_BUDGET


@nb.njit(cache=True, inline="always")
def interaction_event_box(
    i,
    t,
    pf,
    tlast,
    pi,
    omega,
    spec,
    pcount,
    head,
    ev_t,
    qtime,
    qwho,
    trace,
    fpar,
    ipar,
    acc,
    cnt,
    collision_target,
):
    """:func:`interaction_event` in the box (parabolic flights, the box's predictors)."""
    j = pi[i, L.PI_CAND_P]
    advance_field(i, t, pf, fpar, ipar)
    if j < 0 or pi[j, L.PI_COUNT] != pi[i, L.PI_CAND_C]:
        cnt[L.C_STALE] += 1
        predict_box(i, pf, pi, head, ev_t, fpar, ipar)
        queue_update_root(qtime, qwho, ev_t, i)
        return L.S_NONE
    advance_field(j, t, pf, fpar, ipar)
    pair_collide(i, j, t, pf, tlast, pi, omega, spec, pcount, fpar, ipar, acc, cnt)
    pi[i, L.PI_COUNT] += 1
    pi[j, L.PI_COUNT] += 1
    cnt[L.C_COLLISIONS] += 1
    predict_box(i, pf, pi, head, ev_t, fpar, ipar)
    queue_update_root(qtime, qwho, ev_t, i)
    predict_box(j, pf, pi, head, ev_t, fpar, ipar)
    queue_update(qtime, qwho, ev_t, j)
    if ipar[L.I_TRACE] == 1 and trace_full(trace, cnt, t, L.KIND_PAIR, min(i, j), max(i, j)):
        return L.S_TRACE_FULL
    if cnt[L.C_COLLISIONS] >= collision_target:
        return L.S_COLLISIONS
    return L.S_NONE


@nb.njit(cache=True, inline="always")
def local_event_box(
    i,
    t,
    pf,
    pi,
    omega,
    spec,
    pcount,
    head,
    ev_t,
    qtime,
    qwho,
    trace,
    fpar,
    ipar,
    acc,
    cnt,
    rng,
):
    """Disk i hits a side of the box at t."""
    advance_field(i, t, pf, fpar, ipar)
    box_wall_hit(i, t, pf, pi, omega, spec, pcount, fpar, ipar, acc, cnt, rng)
    predict_box(i, pf, pi, head, ev_t, fpar, ipar)
    queue_update_root(qtime, qwho, ev_t, i)
    if ipar[L.I_TRACE] == 1 and trace_full(trace, cnt, t, L.KIND_WALL, i, -1):
        return L.S_TRACE_FULL
    return L.S_NONE


@nb.njit(cache=True, inline="always")
def global_event_box(i, t, pf, pi, head, ev_t, qtime, qwho, fpar, ipar, cnt):
    """:func:`global_event` in the box."""
    code = pi[i, L.PI_CROSS]
    advance_field(i, t, pf, fpar, ipar)
    move_cell_box(i, code, pf, pi, head, fpar, ipar)
    cnt[L.C_CROSSINGS] += 1
    rescan_after_crossing_box(i, code, pf, pi, head, ev_t, fpar, ipar)
    queue_update_root(qtime, qwho, ev_t, i)


# As run_events: no reference counting.
@nb.njit(cache=True, _nrt=False)
def run_events_box(
    pf,
    tlast,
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
    hist,
    moments,
    prof,
    trace,
    omega,
    spec,
    sp_mom,
    pcount,
    fpar,
    ipar,
    acc,
    cnt,
    rng,
    series,
    sctl,
    sctf,
    spos,
    svel,
    siscr,
    sfscr,
    t_stop,
    collision_target,
    event_budget,
):
    """:func:`run_events` for the box (``GEOM_BOX``): the same loop with the box's handlers,
    and the same arguments.

    A separate compiled variant, selected once per call by the Python layer, so that the
    periodic box and the circle keep their instructions: the box's predictors (``mx x my``
    cells, per-axis periodicity, per-side walls, parabolic flights) are called from here only.
    A change to the loop or to a handler above is to be made in both variants.
    """
    done = 0
    spent = 0  # events before the last series point of this call
    target = _first_target(collision_target, sctl)
    # only a system event moves the next system event (the loop's stores to the other arrays
    # could alias acc, so the compiler would reload it after every event)
    t_heat = next_heating(ipar, acc)
    t_samp = next_sampling(ipar, acc)
    t_sys = min(t_heat, t_samp)
    while True:
        i, t_part = queue_root(qtime, qwho)
        if min(t_part, t_sys) > t_stop:
            acc[L.A_TIME] = t_stop
            return L.S_TIME
        if t_sys <= t_part:
            acc[L.A_TIME] = t_sys
            system_event(
                t_sys,
                t_heat,
                t_samp,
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
                hist,
                moments,
                prof,
                omega,
                spec,
                sp_mom,
                pcount,
                fpar,
                ipar,
                acc,
                cnt,
                rng,
            )
            t_heat = next_heating(ipar, acc)
            t_samp = next_sampling(ipar, acc)
            t_sys = min(t_heat, t_samp)
            # system events count against the budget too, so that the kernel returns (progress,
            # Ctrl-C, checkpoints) even when heating or sampling is far more frequent than events
            done += 1
            if done >= event_budget:
                return L.S_BUDGET
            continue

        t = t_part
        acc[L.A_TIME] = t
        cnt[L.C_EVENTS] += 1
        done += 1
        # which of disk i's three predictions is due (see events.event_time)
        if t == pf[i, L.PF_CAND_T]:
            status = interaction_event_box(
                i,
                t,
                pf,
                tlast,
                pi,
                omega,
                spec,
                pcount,
                head,
                ev_t,
                qtime,
                qwho,
                trace,
                fpar,
                ipar,
                acc,
                cnt,
                target,
            )
        elif t == pf[i, L.PF_WALL_T]:
            status = local_event_box(
                i,
                t,
                pf,
                pi,
                omega,
                spec,
                pcount,
                head,
                ev_t,
                qtime,
                qwho,
                trace,
                fpar,
                ipar,
                acc,
                cnt,
                rng,
            )
        else:
            global_event_box(i, t, pf, pi, head, ev_t, qtime, qwho, fpar, ipar, cnt)
            status = L.S_NONE
        if status != L.S_NONE:
            if status == L.S_COLLISIONS and cnt[L.C_COLLISIONS] == sctl[L.SC_NEXT]:
                spent += done
                status = _at_series_point(
                    t, pf, pi, spec, fpar, ipar, cnt, moments, sctl, sctf, series, spos, svel,
                    siscr, sfscr, collision_target, spent, event_budget,
                )  # fmt: skip
                if status == L.S_NONE:  # on, as a new call would (_at_series_point)
                    target = _first_target(collision_target, sctl)
                    done = 0
                    continue
            return status
        if stalled(t, fpar, ipar, acc, cnt):
            return L.S_STALL
        if done >= event_budget:
            return L.S_BUDGET


def new_tables(n, m, my=None):
    """Allocate the engine's per-disk tables for n disks on an m x m (or m x my) grid."""
    pf = np.zeros((n, L.PF_COLS))
    pf[:, L.PF_CAND_T] = np.inf
    pf[:, L.PF_CROSS_T] = np.inf
    pf[:, L.PF_WALL_T] = np.inf
    pi = np.zeros((n, L.PI_COLS), dtype=np.int32)
    pi[:, L.PI_CAND_P] = -1
    pi[:, L.PI_CAND_C] = 0
    pi[:, L.PI_CROSS] = -1
    return pf, np.full(n, -np.inf), pi, np.full(m * (m if my is None else my), -1, dtype=np.int64)


__all__ = ["build", "new_tables", "positions_at", "run_events", "run_events_box", "velocities_at"]
