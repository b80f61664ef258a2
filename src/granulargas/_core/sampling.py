"""Velocity-sample accumulators shared by the event-driven engine and the mean-field model.

A velocity histogram is kept in *raw* velocity units on fixed edges ``lo + k / inv_width``, pooled
over the x and y components, together with raw power sums (``moments``). Because nothing is
rescaled while sampling, two accumulators with the same edges merge exactly by addition; the
analysis layer rescales by the sigma measured from the very same power sums.
"""

import numba as nb
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

# Layout of the float64 ``moments`` vector.
M_COUNT = 0  # particle samples (each contributes one vx and one vy)
M_VX = 1
M_VY = 2
M_VX2 = 3
M_VY2 = 4
M_VX4 = 5
M_VY4 = 6
M_V2 = 7  # speed squared, |v|^2
M_V4 = 8  # |v|^4
M_OUTSIDE = 9  # components that fell outside the histogram range
N_MOMENTS = 10

MOMENT_NAMES = (
    "count",
    "sum_vx",
    "sum_vy",
    "sum_vx2",
    "sum_vy2",
    "sum_vx4",
    "sum_vy4",
    "sum_v2",
    "sum_v4",
    "outside",
)


def new_moments():
    """Return a zeroed moment vector of length ``N_MOMENTS``."""
    return np.zeros(N_MOMENTS, dtype=np.float64)


# The power sums of a frame run in SIMD lanes, written in LLVM's IR with explicit 4-wide
# vectors: the order of every addition is then fixed by this source, on every machine (the
# compiler's own vectorisation would pick the lanes by the processor it compiles for, and only
# when allowed to reassociate). Over the flat (x0, y0, x1, y1, ...) view, the lanes of one
# vector are (x, y) of an even row and (x, y) of the next odd row; each lane is a sequential
# sum. Measured at N = 10^4 (per row): 1.9 ns for the scalar sums, 0.6 ns in lanes.
_V4 = ir.VectorType(ir.DoubleType(), 4)
_V2 = ir.VectorType(ir.DoubleType(), 2)
#: the lanes that :func:`_power_lanes` returns, in this order (4 + 4 + 4 + 2 + 2 values)
N_LANES = 16


def _splat(builder, vtype, x):
    v = ir.Constant(vtype, ir.Undefined)
    for k in range(vtype.count):
        v = builder.insert_element(v, x, ir.Constant(ir.IntType(32), k))
    return v


def _lane(builder, v, k):
    return builder.extract_element(v, ir.Constant(ir.IntType(32), k))


def _lane_loop(builder, vf_data, npairs, accs, step):
    """Emit ``for k in range(npairs): accs = step(builder, row_pair_k, accs)``, the row pair a
    4-vector loaded from ``vf_data``; returns the accumulators after the loop."""
    data = builder.bitcast(vf_data, _V4.as_pointer())
    i64 = ir.IntType(64)
    pre = builder.block
    head = builder.append_basic_block("lanes.head")
    body = builder.append_basic_block("lanes.body")
    done = builder.append_basic_block("lanes.done")
    builder.branch(head)
    builder.position_at_end(head)
    k = builder.phi(i64)
    k.add_incoming(ir.Constant(i64, 0), pre)
    phis = []
    for a in accs:
        phi = builder.phi(a.type)
        phi.add_incoming(a, pre)
        phis.append(phi)
    builder.cbranch(builder.icmp_signed("<", k, npairs), body, done)
    builder.position_at_end(body)
    new = step(builder, builder.load(builder.gep(data, [k]), align=8), phis)
    tail = builder.block
    for phi, x in zip(phis, new, strict=True):
        phi.add_incoming(x, tail)
    k.add_incoming(builder.add(k, ir.Constant(i64, 1)), tail)
    builder.branch(head)
    builder.position_at_end(done)
    return phis


def _unpack(context, builder, signature, vectors):
    out = []
    for v in vectors:
        out.extend(_lane(builder, v, j) for j in range(v.type.count))
    return context.make_tuple(builder, signature.return_type, out)


def _flat_view(vf):
    return isinstance(vf, types.Array) and vf.dtype == types.float64 and vf.layout == "C"


@intrinsic
def _sum_lanes(typingctx, vf, npairs):
    """Sums of x and y of the even and the odd rows ``0 .. 2 npairs - 1`` of the flat velocity
    view ``vf`` (lanes x0, y0, x1, y1)."""
    if not _flat_view(vf) or npairs != types.int64:
        return None
    sig = types.UniTuple(types.float64, 4)(vf, npairs)

    def codegen(context, builder, signature, args):
        arr = context.make_array(signature.args[0])(context, builder, args[0])
        zero4 = ir.Constant(_V4, [0.0] * 4)
        (acc,) = _lane_loop(builder, arr.data, args[1], [zero4], lambda b, v, a: [b.fadd(a[0], v)])
        return _unpack(context, builder, signature, [acc])

    return sig, codegen


@intrinsic
def _power_lanes(typingctx, vf, npairs, cx, cy):
    """Lane sums over the rows ``0 .. 2 npairs - 1`` of the flat velocity view ``vf``, about
    ``(cx, cy)``: sum dx, dy of even and odd rows (lanes x0, y0, x1, y1), the same of dx^2,
    dy^2 and of dx^4, dy^4, then sum |d|^2 and sum |d|^4 of even and odd rows (``N_LANES``
    values; ``|d|^2 = dx^2 + dy^2``, the scalar loop's order)."""
    if not _flat_view(vf) or npairs != types.int64:
        return None
    if cx != types.float64 or cy != types.float64:
        return None
    sig = types.UniTuple(types.float64, N_LANES)(vf, npairs, cx, cy)
    pick = ir.VectorType(ir.IntType(32), 2)

    def codegen(context, builder, signature, args):
        arr = context.make_array(signature.args[0])(context, builder, args[0])
        c4 = _splat(builder, _V4, args[2])
        c4 = builder.insert_element(c4, args[3], ir.Constant(ir.IntType(32), 1))
        c4 = builder.insert_element(c4, args[3], ir.Constant(ir.IntType(32), 3))
        zero4 = ir.Constant(_V4, [0.0] * 4)
        zero2 = ir.Constant(_V2, [0.0] * 2)

        def step(b, v, a):
            d = b.fsub(v, c4)
            d2 = b.fmul(d, d)
            x2 = b.shuffle_vector(d2, d2, ir.Constant(pick, [0, 2]))
            y2 = b.shuffle_vector(d2, d2, ir.Constant(pick, [1, 3]))
            r = b.fadd(x2, y2)  # |d|^2 of the even and the odd row
            return [
                b.fadd(a[0], d),
                b.fadd(a[1], d2),
                b.fadd(a[2], b.fmul(d2, d2)),
                b.fadd(a[3], r),
                b.fadd(a[4], b.fmul(r, r)),
            ]

        accs = _lane_loop(builder, arr.data, args[1], [zero4] * 3 + [zero2] * 2, step)
        return _unpack(context, builder, signature, accs)

    return sig, codegen


@nb.njit(cache=True, _nrt=False, inline="always")
def frame_centre(vel):
    """Mean velocity of all rows of ``vel`` (N, 2), summed in the lanes of :func:`_sum_lanes`
    (even and odd rows apart): the centre of a frame. Four chains of additions instead of two
    sequential ones (1.0 -> 0.4 ns per row at N = 10^4); :func:`centre_of_mass_velocity`
    keeps NumPy's order for the energies that must match it."""
    n = vel.shape[0]
    vf = vel.reshape(2 * n)
    x0, y0, x1, y1 = _sum_lanes(vf, np.int64(n // 2))
    if n % 2 == 1:
        x0 += vf[2 * n - 2]
        y0 += vf[2 * n - 1]
    return (x0 + x1) / n, (y0 + y1) / n


@nb.njit(cache=True, _nrt=False)
def accumulate_rows(v, count, cx, cy, hist, lo, inv_width, moments):
    """Add the velocities ``v[:count] - (cx, cy)`` to a histogram and the power sums.

    ``v`` is C-contiguous (N, 2). The frame's power sums are taken in SIMD lanes (even and
    odd rows apart, each lane a sequential sum, lanes added at the end: :func:`_power_lanes`)
    and then added to ``moments`` once.

    Returns
    -------
    sum_v2, sum_v4 : float
        sum |v - c|^2 and sum |v - c|^4 over these rows alone.
    """
    vf = v.reshape(2 * v.shape[0])  # a view: (x0, y0, x1, y1, ...)
    count = max(count, 0)
    # The bin test is one unsigned comparison (a negative bin wraps to a huge one), and the
    # outside count is an integer added to its float sum once.
    nbins = np.uint64(hist.shape[0])
    outside = 0
    for i in range(count):
        kx = np.uint64(np.int64(np.floor(((vf[2 * i] - cx) - lo) * inv_width)))
        ky = np.uint64(np.int64(np.floor(((vf[2 * i + 1] - cy) - lo) * inv_width)))
        if kx < nbins:
            hist[kx] += 1
        else:
            outside += 1
        if ky < nbins:
            hist[ky] += 1
        else:
            outside += 1
    ln = _power_lanes(vf, np.int64(count // 2), cx, cy)
    sx0, sy0, sx1, sy1 = ln[0], ln[1], ln[2], ln[3]
    qx0, qy0, qx1, qy1 = ln[4], ln[5], ln[6], ln[7]
    fx0, fy0, fx1, fy1 = ln[8], ln[9], ln[10], ln[11]
    w0, w1, z0, z1 = ln[12], ln[13], ln[14], ln[15]
    if count % 2 == 1:  # the last row joins the even lanes
        dx = vf[2 * count - 2] - cx
        dy = vf[2 * count - 1] - cy
        dx2 = dx * dx
        dy2 = dy * dy
        r = dx2 + dy2
        sx0 += dx
        sy0 += dy
        qx0 += dx2
        qy0 += dy2
        fx0 += dx2 * dx2
        fy0 += dy2 * dy2
        w0 += r
        z0 += r * r
    f_v2 = w0 + w1
    f_v4 = z0 + z1
    moments[M_COUNT] += count
    moments[M_VX] += sx0 + sx1
    moments[M_VY] += sy0 + sy1
    moments[M_VX2] += qx0 + qx1
    moments[M_VY2] += qy0 + qy1
    moments[M_VX4] += fx0 + fx1
    moments[M_VY4] += fy0 + fy1
    moments[M_V2] += f_v2
    moments[M_V4] += f_v4
    moments[M_OUTSIDE] += outside
    return f_v2, f_v4


@nb.njit(cache=True, _nrt=False)
def centre_of_mass_velocity(vel):
    """Mean velocity of all particles, ``vel`` of shape (N, 2)."""
    n = vel.shape[0]
    sx = 0.0
    sy = 0.0
    for i in range(n):
        sx += vel[i, 0]
        sy += vel[i, 1]
    return sx / n, sy / n


@nb.njit(cache=True, _nrt=False)
def accumulate_all(vel, hist, lo, inv_width, moments):
    """Add every particle's velocity, in the centre-of-mass frame, to the accumulators.

    Returns the frame's own sum |v - V|^2 and sum |v - V|^4 (see :func:`accumulate_rows`).
    """
    cx, cy = frame_centre(vel)
    return accumulate_rows(vel, vel.shape[0], cx, cy, hist, lo, inv_width, moments)


@nb.njit(cache=True, _nrt=False)
def kinetic_energy_com(vel):
    """Kinetic energy (m = 1) in the centre-of-mass frame."""
    cx, cy = centre_of_mass_velocity(vel)
    e = 0.0
    for i in range(vel.shape[0]):
        dx = vel[i, 0] - cx
        dy = vel[i, 1] - cy
        e += dx * dx + dy * dy
    return 0.5 * e


@nb.njit(cache=True, inline="always")
def _pairwise_block(a, lo, n):
    """NumPy's ``pairwise_sum`` of a block of at most 128: eight interleaved lanes."""
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    r0 = a[lo]
    r1 = a[lo + 1]
    r2 = a[lo + 2]
    r3 = a[lo + 3]
    r4 = a[lo + 4]
    r5 = a[lo + 5]
    r6 = a[lo + 6]
    r7 = a[lo + 7]
    i = 8
    end = n - n % 8
    while i < end:
        r0 += a[lo + i]
        r1 += a[lo + i + 1]
        r2 += a[lo + i + 2]
        r3 += a[lo + i + 3]
        r4 += a[lo + i + 4]
        r5 += a[lo + i + 5]
        r6 += a[lo + i + 6]
        r7 += a[lo + i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


#: Stack of :func:`pairwise_sum_into`: ``PAIRWISE_TASKS`` (lo, n) task slots in an int64 array
#: of twice that length, ``PAIRWISE_VALUES`` partial sums in a float64 array. Each halving of a
#: range of more than 128 values takes three task slots and one value slot; 256 and 128 cover
#: every length below 2**80.
PAIRWISE_TASKS = 256
PAIRWISE_VALUES = 128


def new_pairwise_stack():
    """The (int64, float64) stack arrays of :func:`pairwise_sum_into`."""
    return np.empty(2 * PAIRWISE_TASKS, dtype=np.int64), np.empty(PAIRWISE_VALUES)


@nb.njit(cache=True, _nrt=False)
def pairwise_sum_into(a, tasks, vals):
    """Sum of the 1-D array ``a`` in exactly NumPy's order of additions (the ``pairwise_sum``
    of its ``add`` reduction: blocks of at most 128 summed in eight lanes, larger ranges split
    in two halves at a multiple of 8), so that a compiled sum reproduces ``np.sum`` bit for bit.

    The halving is walked with an explicit stack (``tasks``, ``vals`` from
    :func:`new_pairwise_stack`): Numba's cache of a recursive function can crash when it is
    loaded in another process, and the caller's arrays let the event loop, which allocates
    nothing, take a run's series points.
    """
    # tasks: (lo, n) to evaluate, or n = -1 to add the two values on top of the value stack
    task_lo = tasks[:PAIRWISE_TASKS]
    task_n = tasks[PAIRWISE_TASKS:]
    nt = 1
    nv = 0
    task_lo[0] = 0
    task_n[0] = a.shape[0]
    while nt > 0:
        nt -= 1
        lo = task_lo[nt]
        n = task_n[nt]
        if n < 0:
            nv -= 1
            vals[nv - 1] = vals[nv - 1] + vals[nv]
        elif n <= 128:
            vals[nv] = _pairwise_block(a, lo, n)
            nv += 1
        else:
            n2 = n // 2
            n2 -= n2 % 8
            task_n[nt] = -1
            task_lo[nt + 1] = lo + n2
            task_n[nt + 1] = n - n2
            task_lo[nt + 2] = lo
            task_n[nt + 2] = n2
            nt += 3
    return vals[0]


@nb.njit(cache=True)
def pairwise_sum(a):
    """:func:`pairwise_sum_into` with a stack of its own."""
    return pairwise_sum_into(
        a, np.empty(2 * PAIRWISE_TASKS, dtype=np.int64), np.empty(PAIRWISE_VALUES)
    )


@nb.njit(cache=True)
def kinetic_energy_numpy_order(vel, scratch):
    """:func:`kinetic_energy_numpy_order_into` with a stack of its own."""
    tasks, vals = np.empty(2 * PAIRWISE_TASKS, dtype=np.int64), np.empty(PAIRWISE_VALUES)
    return kinetic_energy_numpy_order_into(vel, scratch, tasks, vals)


@nb.njit(cache=True, _nrt=False)
def kinetic_energy_numpy_order_into(vel, scratch, tasks, vals):
    """``0.5 * np.sum((vel - vel.mean(axis=0)) ** 2)`` for ``vel`` (N, 2), bit for bit.

    NumPy's ``mean(axis=0)`` of an (N, 2) array adds the rows in order; its ``np.sum`` over the
    2N squares is the pairwise sum of :func:`pairwise_sum`. ``vel`` may be a strided view
    (the engine's rows); ``scratch`` (2N,) holds the squares. A run records this energy at every
    series point, where NumPy's copies and temporaries cost more than the arithmetic.
    """
    n = vel.shape[0]
    cx, cy = centre_of_mass_velocity(vel)
    for i in range(n):
        dx = vel[i, 0] - cx
        dy = vel[i, 1] - cy
        scratch[2 * i] = dx * dx
        scratch[2 * i + 1] = dy * dy
    return 0.5 * pairwise_sum_into(scratch[: 2 * n], tasks, vals)


@nb.njit(cache=True)
def kinetic_energy_mixture_numpy_order(vel, species, mass, scratch):
    """:func:`kinetic_energy_mixture_numpy_order_into` with a stack of its own."""
    tasks, vals = np.empty(2 * PAIRWISE_TASKS, dtype=np.int64), np.empty(PAIRWISE_VALUES)
    return kinetic_energy_mixture_numpy_order_into(vel, species, mass, scratch, tasks, vals)


@nb.njit(cache=True, _nrt=False)
def kinetic_energy_mixture_numpy_order_into(vel, species, mass, scratch, tasks, vals):
    """:meth:`Engine.kinetic_energy` of a mixture, bit for bit: with m = ``mass[species]``,
    ``v = vel - (m[:, None] * vel).sum(axis=0) / m.sum()`` and
    ``0.5 * np.sum(m[:, None] * v**2)``.

    The momentum's rows are added in order (NumPy's reduction over the first axis of an (N, 2)
    array), the total mass and the 2N energies pairwise (:func:`pairwise_sum`). ``species``
    (N,) indexes ``mass``; ``scratch`` (2N,) holds the energies. A mixture's run records this
    at every series point, where NumPy's gather, copies and temporaries cost 0.5 ms at
    N = 10^4, about 10 % of the run.
    """
    n = vel.shape[0]
    px = 0.0
    py = 0.0
    for i in range(n):
        m = mass[species[i]]
        scratch[i] = m
        px += m * vel[i, 0]
        py += m * vel[i, 1]
    total = pairwise_sum_into(scratch[:n], tasks, vals)
    cx = px / total
    cy = py / total
    for i in range(n):
        m = mass[species[i]]
        dx = vel[i, 0] - cx
        dy = vel[i, 1] - cy
        scratch[2 * i] = m * (dx * dx)
        scratch[2 * i + 1] = m * (dy * dy)
    return 0.5 * pairwise_sum_into(scratch[: 2 * n], tasks, vals)
