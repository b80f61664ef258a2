"""Numba kernels of the van Zon & MacKintosh mean-field model (velocities only, no positions).

The model (PRL 2004, Fig. 5): ``N`` disks carry velocities only. Events are drawn one at a time;
each is a *heating* with probability ``p_heat = q_pair / (1 + q_pair)`` and otherwise a *pair
collision*, so that heatings / collisions converges to ``q_pair`` (the paper's ``H / C``).

Collision geometry
------------------
Let ``g = v_i - v_j``, ``g_hat = g / |g|`` and ``g_perp = (-g_hat_y, g_hat_x)``. In the rest frame
of ``j`` the centre of ``i`` moves along ``b g_perp + t g_hat`` (``t`` increasing): ``b`` is the
impact parameter. The disks touch when the centres are ``2r`` apart, at ``t = -sqrt(4r^2 - b^2)``,
so the line of centres is ``r_hat = r_ij / 2r = -(cos(theta) g_hat - sin(theta) g_perp)`` with
``sin(theta) = b / 2r``: ``theta`` is the angle between ``r_hat`` and ``-g``. Drawing ``b``
uniformly in ``(-2r, 2r)`` means ``s = sin(theta) = b / 2r`` is uniform in ``(-1, 1)``, and ``r``
drops out. (For hard disks this is exactly the collision flux, which is uniform in ``b`` across
the ``4r`` wide collision cylinder.) Eq. (1) contains ``r_hat`` twice, so its sign is irrelevant:

    (g . r_hat) r_hat = |g| cos(theta) (cos(theta) g_hat - sin(theta) g_perp)
                      = c2 g + cs (g_y, -g_x),     c2 = 1 - s^2,  cs = s sqrt(1 - s^2),

    v_i' = v_i - k (c2 g + cs (g_y, -g_x)),   v_j' = v_j + (the same),   k = (1 + eta) / 2:

no normalisation of ``g`` and one square root per collision. Momentum is conserved and the energy
lost is ``(1 - eta^2) / 4 * (g . r_hat)^2 = (1 - eta^2) / 4 * |g|^2 c2`` exactly.

Pair selection
--------------
``KERNEL_MAXWELL``: the pair is uniform over distinct pairs (the paper's rule; the "Maxwell
molecule" collision rate, independent of ``|g|``). ``KERNEL_HARD_DISK``: candidates are uniform
pairs accepted with probability ``|g| / B`` (DSMC of the homogeneous 2D Boltzmann equation for
hard disks). ``B = 2 S`` where ``S`` bounds ``|v_k - c|`` for *every* particle ``k`` around a fixed
reference velocity ``c``, so ``|g| <= |v_i - c| + |v_j - c| <= B`` always holds: there is never an
``|g| > B`` candidate whose acceptance would have to be clipped (the bias of NTC's running
maximum). ``S`` is raised whenever a velocity moves outside it and is recomputed exactly (``c`` =
centre-of-mass velocity) every ``bound_every`` collisions, at fixed collision counts so that the
random stream does not depend on how a run is cut into chunks. ``B`` only changes when the state
changes, so within the selection of one collision every candidate sees the same ``B`` and the
accepted pair has probability exactly proportional to ``|g|``. Rejected candidates change nothing
and are counted separately (``IST_CANDIDATES``).

Random numbers
--------------
All randomness comes from the xoshiro256++ generator of :mod:`granulargas._core.rng`, whose
state ``rs`` (4 uint64 words, seeded from the run's ``numpy.random.Generator``) the caller keeps
between calls, so that a run cut into chunks draws the numbers of an uninterrupted one. A
uniform costs about 1 ns, a ziggurat normal about 3 ns (Numba's ``numpy.random.Generator``:
about 5 and 6 ns, through the bit generator's function pointers, which bound this kernel). The
uniforms are still drawn only where needed and reused where exact enough:

* Indices are ``int(u * n)`` with ``u`` uniform on the grid ``m / 2**53``, so each index receives
  ``floor`` or ``ceil`` of ``2**53 / n`` values of ``m``: a relative bias of at most
  ``n / 2**53`` (1e-10 for n = 10^6).
* The event uniform ``x`` also picks a particle: given ``x < p`` the value ``x / p`` is uniform
  and picks the heated particle; given ``x >= p``, ``(x - p) / (1 - p)`` picks the first collision
  partner of the Maxwell kernel. Their grid is ``2**-53 / p`` or ``2**-53 / (1 - p)``; this
  reuse is made only when that probability is at least ``REUSE_MIN = 1e-3``, so the index bias
  stays below ``n 2**-53 / 1e-3`` (1e-6 for n = 10^7). The bias concerns only *which label* is
  chosen, independently of the velocities, and the particles are exchangeable.
* Maxwell kernel: ``s = b / 2r`` is ``2 f - 1`` with ``f`` the leftover fraction ``y - int(y)``
  of ``y = u (n - 1)`` that chose the second partner. ``f`` is uniform on [0, 1) on a grid of
  ``(n - 1) 2**-53`` (1e-9 for n = 10^7) and independent of the partner chosen.
* A hard-disk candidate takes one 64-bit draw ``x`` and no float until its test. With
  ``x n = i 2**64 + l`` (:func:`granulargas._core.rng.mul_hi_lo`), ``i`` is the first partner;
  ``l (n - 1) = j' 2**64 + l'`` gives the second, ``j = j' + (j' >= i)``; the 53 high bits of
  ``l'`` are the acceptance uniform ``a``. Each of ``i`` and ``(i, j)`` receives ``floor`` or
  ``ceil`` of ``2**64 / n`` and ``2**64 / (n (n - 1))`` values of ``x``, a relative bias of at
  most ``n (n - 1) / 2**64`` (5e-12 for n = 10^4, 5e-8 for n = 10^6), again only in which labels
  are chosen; given the pair, ``a`` is uniform on a grid of ``max(n (n - 1) 2**-64, 2**-53)``,
  so each pair's acceptance probability ``|g| / B`` is exact to within that spacing
  (absolute), and the accepted pairs' distribution to within that over the mean acceptance
  (about 5e-7 for n = 10^6, where B / <|g|> is about 10). Almost every candidate is rejected,
  so halving its draws (one word instead of a uniform per partner) pays: 8.8 -> 5.6 ns per
  candidate, measured at N = 10^4, q = 0.1. The accepted pair's ``s`` comes from one fresh
  uniform.

Every guard against an index reaching ``n`` through rounding is kept although ``u < 1`` makes
``int(u * n) <= n - 1`` hold in exact arithmetic. A pair needs ``n >= 2`` (the API's bound on
``n``); :func:`run_events` refuses fewer, which no index arithmetic could keep in bounds.

Sampling
--------
A frame is taken just *before* the collision whose zero-based number equals ``IST_NEXT_SAMPLE``,
i.e. after all heatings that followed the previous collision. Read as a continuous-time process
(collisions and heatings as independent Poisson streams), this is a Poisson sampling instant, so
frame averages are time averages (PASTA); for the Maxwell kernel the frame-averaged centre-of-mass
energy then equals the exact steady value derived in ``docs/meanfield.md``.
"""

import numba as nb
import numpy as np

from granulargas._core import rng as _rng
from granulargas._core import sampling as _s

# Numba keys a cached kernel on its own file's timestamp, yet the kernels here carry the
# compiled code of the sampling functions they call: a checkout that changes sampling.py
# (issue 12's eighth pass: the frames' SIMD lanes) must also change this file, or an existing
# cache would keep the old code (README, "clear the cache").

KERNEL_MAXWELL = 0
KERNEL_HARD_DISK = 1

# Layout of the int64 state vector ``istate`` (IST_), the float64 state vector ``fstate``
# (FST_) and the per-frame ``series`` (SER_). The prefixes name the arrays, and differ from the
# event-driven engine's tables (granulargas._core.layout) on purpose.
IST_COLLISIONS = 0  # pair collisions performed (accepted ones only)
IST_HEATINGS = 1  # heating kicks performed
IST_CANDIDATES = 2  # hard-disk kernel: candidate pairs examined (accepted + rejected)
IST_FRAMES = 3  # sampling frames taken (rows of ``series`` filled)
IST_NEXT_SAMPLE = 4  # collision count at which the next frame is taken; < 0: not sampling
IST_NEXT_BOUND = 5  # collision count at which the hard-disk speed bound is recomputed
N_ISTATE = 6

FST_PX = 0  # total momentum, maintained incrementally (only kicks change it)
FST_PY = 1
FST_CX = 2  # reference velocity c of the hard-disk speed bound
FST_CY = 3
FST_S2 = 4  # S^2: upper bound on |v_k - c|^2 for every particle k
FST_INJECTED = 5  # energy injected by kicks, centre-of-mass frame
FST_DISSIPATED = 6  # energy lost in collisions (the same in every frame)
FST_TIME = 7  # model time (the particle-model kernel of meanfield_models only)
N_FSTATE = 8

# ``series``: one row per sampling frame
SER_COLLISIONS = 0
SER_HEATINGS = 1
SER_KINETIC_ENERGY = 2  # centre-of-mass kinetic energy at the frame
SER_SUM_V4 = 3  # sum over particles of |v - V|^4 at the frame
N_SERIES = 4

# The event uniform is reused for an index only if the probability of that event kind is at
# least this, so that the rescaled uniform's grid is at most 2**-53 / REUSE_MIN (module docstring).
REUSE_MIN = 1e-3

# The hard-disk bound is padded by this relative amount so that rounding in |g|^2 can never
# push a candidate above it.
_BOUND_PAD = 1.0 + 1e-12


def new_state():
    """Zeroed ``(istate, fstate)`` vectors of lengths ``N_ISTATE`` and ``N_FSTATE``."""
    return np.zeros(N_ISTATE, dtype=np.int64), np.zeros(N_FSTATE, dtype=np.float64)


@nb.njit(cache=True)
def init_state(vel, istate, fstate, next_sample, bound_every):
    """Set the derived parts of the state from the velocities ``vel`` (N, 2).

    Counters and energy sums are left as they are; momentum and the hard-disk bound are computed
    from ``vel``; the next sampling frame is set to ``next_sample`` (< 0: none).
    """
    n = vel.shape[0]
    px = 0.0
    py = 0.0
    for i in range(n):
        px += vel[i, 0]
        py += vel[i, 1]
    fstate[FST_PX] = px
    fstate[FST_PY] = py
    istate[IST_NEXT_SAMPLE] = next_sample
    _reset_bound(vel, fstate)
    istate[IST_NEXT_BOUND] = istate[IST_COLLISIONS] + bound_every


@nb.njit(cache=True)
def _reset_bound(vel, fstate):
    # Exact max of |v - c|^2 around the current centre-of-mass velocity c.
    n = vel.shape[0]
    cx = 0.0
    cy = 0.0
    for i in range(n):
        cx += vel[i, 0]
        cy += vel[i, 1]
    cx /= n
    cy /= n
    s2 = 0.0
    for i in range(n):
        dx = vel[i, 0] - cx
        dy = vel[i, 1] - cy
        d2 = dx * dx + dy * dy
        if d2 > s2:
            s2 = d2
    fstate[FST_CX] = cx
    fstate[FST_CY] = cy
    fstate[FST_S2] = s2


@nb.njit(cache=True, inline="always")
def _index(u, scale, n):
    """Index ``int(u * scale)`` kept below ``n``, and its leftover fraction (module docstring)."""
    y = u * scale
    i = int(y)
    f = y - i
    if i >= n:  # cannot happen for u < 1 (module docstring); keeps the index valid anyway
        i = n - 1
        f = 0.0
    return i, f


@nb.njit(cache=True, inline="always")
def _partner_t(i, n, nm1, s):
    """A uniform partner j != i, the leftover fraction of the uniform that chose it, and the
    advanced tuple state ``s`` of :mod:`granulargas._core.rng`."""
    # Written out rather than as _index(u, nm1, n - 1): clamping against n - 2 computed from n
    # leaves LLVM one loop invariant (n) in the hard-disk candidate loop instead of three (n,
    # n - 1, n - 2), which spilled registers there (measured: +3 % instructions, hard-disk kernel).
    u, s = _rng.uniform_t(s)
    y = u * nm1
    j = int(y)
    frac = y - j
    if j > n - 2:  # cannot happen (module docstring); keeps j valid anyway
        j = n - 2
        frac = 0.0
    if j >= i:
        j += 1
    return j, frac, s


@nb.njit(cache=True, inline="always")
def _partner(i, n, nm1, rs):
    """:func:`_partner_t` on the state array ``rs``."""
    j, frac, s = _partner_t(i, n, nm1, _rng.load(rs))
    _rng.store(rs, s)
    return j, frac


@nb.njit(cache=True, inline="always")
def _relative(vel, i, j):
    # unsigned indices: i, j are never negative, and Numba then omits its wrap-around test
    iu = np.uint64(i)
    ju = np.uint64(j)
    gx = vel[iu, 0] - vel[ju, 0]
    gy = vel[iu, 1] - vel[ju, 1]
    return gx, gy, gx * gx + gy * gy


@nb.njit(cache=True, inline="always")
def _velocity(v, i):
    """Velocity of particle ``i`` from the flat (2N,) view ``v`` of the (N, 2) array."""
    # The flat view's index is 2 i, a shift; the (N, 2) array's is i times its run-time row
    # length, a multiplication on the way to every load (measured: 1.5 % fewer instructions).
    k = np.uint64(2 * i)  # unsigned: see _relative
    return v[k], v[k + np.uint64(1)]


@nb.njit(cache=True, inline="always")
def _set_velocity(v, i, x, y):
    """Store (x, y) as particle ``i``'s velocity in the flat view ``v``."""
    k = np.uint64(2 * i)
    v[k] = x
    v[k + np.uint64(1)] = y


@nb.njit(cache=True, inline="always")
def _relative_flat(v, i, j):
    """:func:`_relative` on the flat (2N,) view ``v``."""
    vix, viy = _velocity(v, i)
    vjx, vjy = _velocity(v, j)
    gx = vix - vjx
    gy = viy - vjy
    return gx, gy, gx * gx + gy * gy


@nb.njit(cache=True, inline="always")
def _distance2(x, y, cx, cy):
    """|(x, y) - (cx, cy)|^2: a velocity's squared distance from the bound's reference."""
    ex = x - cx
    ey = y - cy
    return ex * ex + ey * ey


@nb.njit(cache=True, inline="always")
def heating_event(vel, kp, kick, px, py, inv_n, half_com, rs):
    """Heating: a Gaussian kick of std ``kick`` per component on particle kp.

    ``vel`` is the flat (2N,) view of the velocities. Returns the energy the kick injects in
    the c.o.m. frame (u.d + |d|^2 (1 - 1/N) / 2, see docs/meanfield.md; ``half_com`` =
    (1 - 1/N) / 2), the kick (dx, dy), the new velocity and the generator's tuple state ``rs``.
    """
    zx, zy, rs = _rng.normal_pair_t(rs)
    dx = kick * zx
    dy = kick * zy
    vx, vy = _velocity(vel, kp)
    ux = vx - px * inv_n
    uy = vy - py * inv_n
    de = ux * dx + uy * dy + half_com * (dx * dx + dy * dy)
    wx = vx + dx
    wy = vy + dy
    _set_velocity(vel, kp, wx, wy)
    return de, dx, dy, wx, wy, rs


@nb.njit(cache=True, inline="always")
def sampling_frame(vel, collisions, heatings, istate, hist, lo, inv_width, moments, series):
    """Take a frame: accumulate every velocity (c.o.m. frame) and fill one row of ``series``."""
    frame = istate[IST_FRAMES]
    if frame >= series.shape[0]:
        raise IndexError("meanfield: series capacity exceeded")
    sum_v2, sum_v4 = _s.accumulate_all(vel, hist, lo, inv_width, moments)
    series[frame, SER_COLLISIONS] = collisions
    series[frame, SER_HEATINGS] = heatings
    series[frame, SER_KINETIC_ENERGY] = 0.5 * sum_v2
    series[frame, SER_SUM_V4] = sum_v4
    istate[IST_FRAMES] = frame + 1


@nb.njit(cache=True, inline="always")
def maxwell_pair(i, n, nm1, vel, rs, candidates):
    """Maxwell kernel: partner uniform among the others, every candidate accepted (``vel``: the
    flat view).

    Returns (i, j, frac, gx, gy, g2), ``candidates`` raised by one and the tuple state.
    """
    j, frac, rs = _partner_t(i, n, nm1, rs)
    gx, gy, g2 = _relative_flat(vel, i, j)
    return i, j, frac, gx, gy, g2, candidates + 1, rs


@nb.njit(cache=True, inline="always")
def _candidate_t(n_u, nm1_u, s):
    """A hard-disk candidate from one 64-bit draw: ``i`` uniform, ``j != i`` uniform, and the
    acceptance uniform ``a``, with the advanced tuple state ``s`` (module docstring)."""
    x, s = _rng.next_u64_t(s)
    hi, lo = _rng.mul_hi_lo(x, n_u)
    i = np.int64(hi)
    hj, lo = _rng.mul_hi_lo(lo, nm1_u)
    j = np.int64(hj)
    j += j >= i
    return i, j, _rng.to_uniform(lo), s


@nb.njit(cache=True, inline="always")
def hard_disk_pair(n_u, nm1_u, bsq, vel, rs, candidates):
    """Hard-disk kernel: candidate pairs accepted with probability |g| / B (B^2 = bsq).

    All candidates of this selection see the same B: nothing changes until one is accepted.
    ``vel`` is the flat (2N,) view of the velocities. Returns (i, j, frac, gx, gy, g2) with
    ``frac`` a fresh uniform for the collision's ``s``, ``candidates`` raised by the candidates
    examined and the generator's tuple state ``rs``.
    """
    while True:
        i, j, a, rs = _candidate_t(n_u, nm1_u, rs)
        gx, gy, g2 = _relative_flat(vel, i, j)
        candidates += 1
        # Accept if a <= |g| / B, without a square root. ``<=`` also ends the loop in the
        # degenerate state where every velocity is equal (B = 0).
        if a * a * bsq <= g2:
            break
    frac, rs = _rng.uniform_t(rs)
    return i, j, frac, gx, gy, g2, candidates, rs


@nb.njit(cache=True, inline="always")
def pair_collision(vel, i, j, gx, gy, frac, k_coll):
    """The pair rule (module docstring): s = sin(theta) = 2 frac - 1 and k = (1 + eta) / 2.

    Updates both velocities (``vel``: the flat view); returns them and c2 = cos^2(theta), the
    energy lost being (1 - eta^2) / 4 |g|^2 c2.
    """
    # sin(theta) = b / 2r, uniform in (-1, 1), from the fractional part of the uniform that
    # chose j: it is independent of j and has at least 53 - log2(N) bits (module docstring).
    s = 2.0 * frac - 1.0
    c2 = 1.0 - s * s
    cs = s * np.sqrt(c2)
    ddx = k_coll * (c2 * gx + cs * gy)
    ddy = k_coll * (c2 * gy - cs * gx)
    vix, viy = _velocity(vel, i)
    vjx, vjy = _velocity(vel, j)
    ax = vix - ddx
    ay = viy - ddy
    bx = vjx + ddx
    by = vjy + ddy
    _set_velocity(vel, i, ax, ay)
    _set_velocity(vel, j, bx, by)
    return ax, ay, bx, by, c2


# No reference counting (_nrt=False, inherited by the helpers it calls): the kernel allocates
# nothing, and the increments that Numba emits when it inlines helpers taking arrays are not
# all pruned (measured: more instructions per event than the one-function loop it replaces).
@nb.njit(cache=True, _nrt=False)
def run_events(
    vel,
    rs,
    max_collisions,
    p_heat,
    kick,
    eta,
    kernel,
    bound_every,
    sample_every,
    istate,
    fstate,
    hist,
    lo,
    inv_width,
    moments,
    series,
):
    """Run events until ``max_collisions`` more pair collisions have happened, then return.

    Parameters
    ----------
    vel : (N, 2) float64 ndarray
        Velocities, updated in place.
    rs : (4,) uint64 ndarray
        State of the xoshiro256++ generator (:mod:`granulargas._core.rng`), advanced in place.
    max_collisions : int
        Pair collisions to perform in this call (heatings are interleaved and not counted).
    p_heat : float
        Probability that an event is a heating, ``q_pair / (1 + q_pair)``, in ``[0, 1)``.
    kick : float
        Standard deviation of each component of a heating kick.
    eta : float
        Coefficient of restitution.
    kernel : int
        ``KERNEL_MAXWELL`` or ``KERNEL_HARD_DISK``.
    bound_every : int
        The hard-disk speed bound is recomputed every ``bound_every`` collisions.
    sample_every : int
        Collisions between sampling frames.
    istate : (N_ISTATE,) int64 ndarray
        Counters, updated in place (see the ``IST_*`` constants).
    fstate : (N_FSTATE,) float64 ndarray
        Momentum, bound and energy sums, updated in place (see the ``FST_*`` constants).
    hist : (nbins,) int64 ndarray
        Velocity-component histogram (shared accumulator), updated at each frame.
    lo, inv_width : float
        Histogram lower edge and inverse bin width.
    moments : (N_MOMENTS,) float64 ndarray
        Raw power sums (shared accumulator), updated at each frame.
    series : (F, N_SERIES) float64 ndarray
        One row per frame (see the ``SER_*`` constants).

    Raises
    ------
    IndexError
        If a frame is due and ``series`` has no free row.
    """
    # The Maxwell kernel has a loop of its own, compiled with ``hard`` a constant, so that the
    # hard-disk branches and state drop out of it (measured: 4 % fewer instructions per Maxwell
    # collision, sampling included). The same specialisation of the hard-disk loop measured
    # +3 % at q = 2, so it keeps the general one.
    if kernel == KERNEL_MAXWELL:
        _events_maxwell(
            vel, rs, max_collisions, p_heat, kick, eta, bound_every, sample_every, istate,
            fstate, hist, lo, inv_width, moments, series,
        )  # fmt: skip
    else:
        _events_general(
            vel, rs, max_collisions, p_heat, kick, eta, kernel == KERNEL_HARD_DISK, bound_every,
            sample_every, istate, fstate, hist, lo, inv_width, moments, series,
        )  # fmt: skip


@nb.njit(cache=True, _nrt=False)
def _events_maxwell(
    vel, rs, max_collisions, p_heat, kick, eta, bound_every, sample_every, istate, fstate,
    hist, lo, inv_width, moments, series,
):  # fmt: skip
    _events(
        vel, rs, max_collisions, p_heat, kick, eta, False, bound_every, sample_every, istate,
        fstate, hist, lo, inv_width, moments, series,
    )  # fmt: skip


@nb.njit(cache=True, _nrt=False)
def _events_general(
    vel, rs, max_collisions, p_heat, kick, eta, hard, bound_every, sample_every, istate,
    fstate, hist, lo, inv_width, moments, series,
):  # fmt: skip
    _events(
        vel, rs, max_collisions, p_heat, kick, eta, hard, bound_every, sample_every, istate,
        fstate, hist, lo, inv_width, moments, series,
    )  # fmt: skip


@nb.njit(cache=True, inline="always")
def _events(
    vel, rs, max_collisions, p_heat, kick, eta, hard, bound_every, sample_every, istate, fstate,
    hist, lo, inv_width, moments, series,
):  # fmt: skip
    """The event loop of :func:`run_events`; ``hard`` selects the hard-disk kernel (a constant
    in the Maxwell kernel's loop)."""
    n = vel.shape[0]
    if n < 2:
        raise ValueError("meanfield: a pair collision needs at least 2 particles")
    nf = float(n)
    inv_n = 1.0 / nf
    k_coll = 0.5 * (1.0 + eta)
    loss = 0.25 * (1.0 - eta * eta)
    half_com = 0.5 * (1.0 - inv_n)
    # Rescale the event uniform into an index where its grid stays fine (module docstring);
    # otherwise that kind of event is rare and a fresh uniform costs nothing.
    reuse_h = p_heat >= REUSE_MIN
    reuse_c = 1.0 - p_heat >= REUSE_MIN
    scale_h = nf / p_heat if reuse_h else nf
    scale_c = nf / (1.0 - p_heat) if reuse_c else nf
    nm1 = float(n - 1)
    n_u = np.uint64(n)
    nm1_u = np.uint64(n - 1)

    # The state lives in local scalars during the loop (registers), and goes back to the
    # state vectors once at the end.
    px = fstate[FST_PX]
    py = fstate[FST_PY]
    cx = fstate[FST_CX]
    cy = fstate[FST_CY]
    s2 = fstate[FST_S2]
    bsq = 4.0 * s2 * _BOUND_PAD
    injected = fstate[FST_INJECTED]
    dissipated = fstate[FST_DISSIPATED]
    collisions = istate[IST_COLLISIONS]
    heatings = istate[IST_HEATINGS]
    candidates = istate[IST_CANDIDATES]
    next_sample = istate[IST_NEXT_SAMPLE]
    next_bound = istate[IST_NEXT_BOUND]
    end = collisions + max_collisions
    st = _rng.load(rs)  # the generator's state in registers (granulargas._core.rng)
    flat = vel.reshape(2 * n)  # a view: see _velocity

    while collisions < end:
        x, st = _rng.uniform_t(st)
        if x < p_heat:
            if not reuse_h:
                x, st = _rng.uniform_t(st)
            kp, _ = _index(x, scale_h, n)
            de, dx, dy, wx, wy, st = heating_event(flat, kp, kick, px, py, inv_n, half_com, st)
            injected += de
            px += dx
            py += dy
            heatings += 1
            if hard:
                e2 = _distance2(wx, wy, cx, cy)
                if e2 > s2:
                    s2 = e2
                    bsq = 4.0 * s2 * _BOUND_PAD
            continue

        # A pair collision. Frames are taken just before it (see module docstring).
        if collisions == next_sample:
            sampling_frame(vel, collisions, heatings, istate, hist, lo, inv_width, moments, series)
            next_sample += sample_every
        if hard:
            if collisions >= next_bound:
                _reset_bound(vel, fstate)
                cx = fstate[FST_CX]
                cy = fstate[FST_CY]
                s2 = fstate[FST_S2]
                bsq = 4.0 * s2 * _BOUND_PAD
                next_bound += bound_every
            # candidates goes through the helpers and is raised there, not summed from a
            # returned count: one counter in the loop instead of two (measured: fewer
            # instructions for both kernels).
            i, j, frac, gx, gy, g2, candidates, st = hard_disk_pair(
                n_u, nm1_u, bsq, flat, st, candidates
            )
        else:
            # i from the event uniform (module docstring)
            if reuse_c:
                x -= p_heat
            else:
                x, st = _rng.uniform_t(st)
            i, _ = _index(x, scale_c, n)
            i, j, frac, gx, gy, g2, candidates, st = maxwell_pair(i, n, nm1, flat, st, candidates)
        ax, ay, bx, by, c2 = pair_collision(flat, i, j, gx, gy, frac, k_coll)
        dissipated += loss * g2 * c2
        collisions += 1
        if hard:
            e2 = _distance2(ax, ay, cx, cy)
            if e2 > s2:
                s2 = e2
            e2 = _distance2(bx, by, cx, cy)
            if e2 > s2:
                s2 = e2
            bsq = 4.0 * s2 * _BOUND_PAD

    _rng.store(rs, st)
    fstate[FST_PX] = px
    fstate[FST_PY] = py
    fstate[FST_CX] = cx
    fstate[FST_CY] = cy
    fstate[FST_S2] = s2
    fstate[FST_INJECTED] = injected
    fstate[FST_DISSIPATED] = dissipated
    istate[IST_COLLISIONS] = collisions
    istate[IST_HEATINGS] = heatings
    istate[IST_CANDIDATES] = candidates
    istate[IST_NEXT_SAMPLE] = next_sample
    istate[IST_NEXT_BOUND] = next_bound
