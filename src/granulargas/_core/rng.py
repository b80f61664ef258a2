"""An in-kernel random-number generator: xoshiro256++ on a (4,) uint64 state array.

The mean-field kernels are bound by random-number generation; Numba's ``numpy.random.Generator``
costs about 5 ns per uniform and 6 ns per normal, because every draw goes through the bit
generator's function pointers. xoshiro256++ (Blackman & Vigna, "Scrambled linear pseudorandom
number generators", ACM TOMS 47, 2021; period 2^256 - 1, passes BigCrush in every bit) is a few
integer instructions inlined into the loop. Its whole state is the array ``st``: a kernel call
advances it in place, so a run cut into chunks, or stopped and continued with the same state,
draws exactly the numbers of an uninterrupted run.

The state is seeded from the run's ``numpy.random.Generator`` (:func:`seed_state`), so a run is
still a function of its seed alone.

* :func:`uniform`: ``(x >> 11) * 2**-53``, the 53 high bits: uniform on the grid
  ``{0, 1, ..., 2**53 - 1} / 2**53`` in ``[0, 1)``.
* :func:`normal`: a standard normal by the ziggurat method of Marsaglia & Tsang (J. Stat. Softw.
  5, 2000) in NumPy's 256-layer, 64-bit form: 8 bits choose the layer, 1 the sign and 52 the
  abscissa; inside the layer's inner rectangle (98.8 % of draws) that is the value, otherwise
  the wedge is accepted against ``exp(-x^2 / 2)`` exactly, and the base layer's tail beyond
  ``R`` is drawn by Marsaglia's exact exponential rejection. The layers are exact rectangles of
  equal area ``V`` (tables built below from ``R`` and ``V``), so the method is exact up to the
  rounding of the tables, like NumPy's own. Measured here: about 3 ns, against about 9 ns for
  one logarithm (which the polar method needs per pair, plus 27 % rejections).
* :func:`normal_pair`: two such normals.
* :func:`mul_hi_lo`: the 128-bit product of two 64-bit words, for indices drawn by
  multiplication (``floor(x n / 2**64)``, Lemire's method without its rejection step) rather
  than through a float.
"""

import numba as nb
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

N_STATE = 4

_U11 = np.uint64(11)
_U17 = np.uint64(17)
_U23 = np.uint64(23)
_U41 = np.uint64(41)
_U45 = np.uint64(45)
_U19 = np.uint64(19)
_INV53 = 2.0**-53


def seed_state(rng):
    """A xoshiro256++ state (4 uint64 words, not all zero) drawn from a numpy Generator."""
    while True:
        st = np.ascontiguousarray(rng.bit_generator.random_raw(N_STATE), dtype=np.uint64)
        if np.any(st != 0):  # the all-zero state is the one fixed point of xoshiro
            return st


# Each draw exists in two forms: on the state array ``st`` (advanced in place), and on the
# state as a tuple of four uint64 values ``s``, returned advanced (the ``_t`` functions). A
# kernel loads the array into a tuple once (:func:`load`), draws on the tuple, which then lives
# in registers, and stores it back at the end (:func:`store`): on the array every draw loads and
# stores the four words, because the compiler cannot prove that the kernel's other array
# stores leave them alone (measured: about 15 % of the hard-disk selection). Both forms give the
# same stream.


@nb.njit(cache=True, inline="always")
def load(st):
    """The state array as a tuple."""
    return (st[0], st[1], st[2], st[3])


@nb.njit(cache=True, inline="always")
def store(st, s):
    """Write the tuple state ``s`` back into the array ``st``."""
    st[0] = s[0]
    st[1] = s[1]
    st[2] = s[2]
    st[3] = s[3]


@nb.njit(cache=True, inline="always")
def next_u64_t(s):
    """The next 64-bit output of xoshiro256++ and the advanced tuple state."""
    s0, s1, s2, s3 = s
    a = s0 + s3
    r = ((a << _U23) | (a >> _U41)) + s0
    t = s1 << _U17
    s2 ^= s0
    s3 ^= s1
    s1 ^= s2
    s0 ^= s3
    s2 ^= t
    s3 = (s3 << _U45) | (s3 >> _U19)
    return r, (s0, s1, s2, s3)


@nb.njit(cache=True, inline="always")
def to_uniform(r):
    """The uniform on [0, 1) of the 64-bit word ``r``: its 53 high bits times 2**-53."""
    # through int64: the uint64 -> float conversion has no single instruction before AVX-512
    return np.int64(r >> _U11) * _INV53


@nb.njit(cache=True, inline="always")
def uniform_t(s):
    """A uniform on [0, 1) (the 53 high bits of the next output times 2**-53), and the state."""
    r, s = next_u64_t(s)
    return to_uniform(r), s


@intrinsic
def mul_hi_lo(typingctx, a, b):
    """``(a * b) >> 64`` and ``(a * b) mod 2**64`` of two uint64 values, as two uint64.

    One widening multiplication (x86-64 ``mul``/``mulx``): Numba has no 128-bit integer type,
    so the product is written in LLVM's IR.
    """
    u64 = types.uint64
    if a != u64 or b != u64:
        return None
    sig = types.UniTuple(u64, 2)(u64, u64)

    def codegen(context, builder, signature, args):
        wide = ir.IntType(128)
        p = builder.mul(builder.zext(args[0], wide), builder.zext(args[1], wide))
        hi = builder.trunc(builder.lshr(p, ir.Constant(wide, 64)), ir.IntType(64))
        lo = builder.trunc(p, ir.IntType(64))
        return context.make_tuple(builder, signature.return_type, (hi, lo))

    return sig, codegen


@nb.njit(cache=True, inline="always")
def next_u64(st):
    """The next 64-bit output of xoshiro256++; advances ``st``."""
    r, s = next_u64_t(load(st))
    store(st, s)
    return r


@nb.njit(cache=True, inline="always")
def uniform(st):
    """A uniform on [0, 1): the 53 high bits of the next output times 2**-53."""
    u, s = uniform_t(load(st))
    store(st, s)
    return u


def _ziggurat_tables():
    """Layer tables (k, w, f) of the 256-layer ziggurat for exp(-x^2 / 2), abscissae in units
    of 2**-52 (Marsaglia & Tsang's recurrence: layer i spans x_i..x_(i-1) with
    x_i (f(x_(i-1)) - f(x_i)) = V; layer 0 is the base rectangle x < R plus the tail)."""
    m1 = 2.0**52
    r = ZIG_R
    q = ZIG_V / np.exp(-0.5 * r * r)
    k = np.zeros(256, dtype=np.int64)
    w = np.zeros(256)
    f = np.zeros(256)
    k[0] = int(r / q * m1)
    k[1] = 0
    w[0] = q / m1
    w[255] = r / m1
    f[0] = 1.0
    f[255] = np.exp(-0.5 * r * r)
    dn = tn = r
    for i in range(254, 0, -1):
        dn = np.sqrt(-2.0 * np.log(ZIG_V / dn + np.exp(-0.5 * dn * dn)))
        k[i + 1] = int(dn / tn * m1)
        tn = dn
        f[i] = np.exp(-0.5 * dn * dn)
        w[i] = dn / m1
    return k, w, f


#: Start of the tail and area of each layer of the 256-layer ziggurat (Marsaglia & Tsang 2000).
ZIG_R = 3.6541528853610088
ZIG_V = 0.00492867323399
ZIG_K, ZIG_W, ZIG_F = _ziggurat_tables()
_M52 = np.uint64((1 << 52) - 1)
_U1 = np.uint64(1)
_U8 = np.uint64(8)
_UFF = np.uint64(0xFF)
_INV_R = 1.0 / ZIG_R


@nb.njit(cache=True, inline="always")
def normal_t(s):
    """A standard normal (ziggurat, module docstring) and the advanced tuple state."""
    while True:
        r, s = next_u64_t(s)
        idx = np.int64(r & _UFF)
        r >>= _U8
        # the sign as a factor of +-1 (exact, so the same bits as negating), not a branch: it
        # is a coin toss for the branch predictor (measured: 6.5 -> 3.5 ns per normal)
        sign = 1.0 - 2.0 * np.float64(np.int64(r & _U1))
        rabs = np.int64((r >> _U1) & _M52)
        x = (rabs * ZIG_W[idx]) * sign
        if rabs < ZIG_K[idx]:
            return x, s
        neg = sign < 0.0
        if idx == 0:
            # the tail |x| > R: x = R + E / R, accepted with probability exp(-E^2 / 2R^2)
            while True:
                u1, s = uniform_t(s)
                u2, s = uniform_t(s)
                xx = -_INV_R * np.log1p(-u1)
                yy = -np.log1p(-u2)
                if yy + yy > xx * xx:
                    return (-(ZIG_R + xx) if neg else ZIG_R + xx), s
        else:
            u1, s = uniform_t(s)
            if (ZIG_F[idx - 1] - ZIG_F[idx]) * u1 + ZIG_F[idx] < np.exp(-0.5 * x * x):
                return x, s


@nb.njit(cache=True, inline="always")
def normal_pair_t(s):
    """Two independent standard normals, drawn in this order, and the state."""
    a, s = normal_t(s)
    b, s = normal_t(s)
    return a, b, s


@nb.njit(cache=True, inline="always")
def normal(st):
    """A standard normal (ziggurat, module docstring)."""
    z, s = normal_t(load(st))
    store(st, s)
    return z


@nb.njit(cache=True, inline="always")
def normal_pair(st):
    """Two independent standard normals, drawn in this order."""
    a, b, s = normal_pair_t(load(st))
    store(st, s)
    return a, b


@nb.njit(cache=True)
def fill_uniform(st, out):
    """``out[:] = uniform(st)`` one after another (tests and tools)."""
    for i in range(out.shape[0]):
        out[i] = uniform(st)


@nb.njit(cache=True)
def fill_normal(st, out):
    """``out`` (even length) filled with normal pairs in order (tests and tools)."""
    for i in range(0, out.shape[0] - 1, 2):
        a, b = normal_pair(st)
        out[i] = a
        out[i + 1] = b


@nb.njit(cache=True)
def fill_u64(st, out):
    """``out[:]`` = raw 64-bit outputs (tests against the published algorithm)."""
    for i in range(out.shape[0]):
        out[i] = next_u64(st)
