"""The in-kernel generator (granulargas._core.rng) against the published algorithm, a plain-Python
reference and the distributions it claims.

Tolerances: sample moments within 5 standard errors (the standard error of the mean of a
variable x over N draws is sqrt(Var x / N), with Var x from the exact distribution, given
in each comment); Kolmogorov-Smirnov distances below 2.0 / sqrt(N) (asymptotic p ~ 5e-4);
chi-square below the value of p ~ 1e-5 for its degrees of freedom. Seeds are fixed, so the
tests are deterministic.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from granulargas._core import rng as R

try:  # rootdir on sys.path (tests/ is a package) ...
    from tests.reference import meanfield_reference as ref
except ImportError:  # ... or tests/ itself on sys.path (pytest "prepend" import mode)
    from reference import meanfield_reference as ref


def _state(seed):
    return R.seed_state(np.random.default_rng(seed))


def _ks(sorted_x, cdf):
    """Kolmogorov-Smirnov distance of a sorted sample from a continuous CDF (vectorised)."""
    n = sorted_x.size
    f = cdf(sorted_x)
    i = np.arange(1, n + 1)
    return max(np.max(i / n - f), np.max(f - (i - 1) / n))


def test_xoshiro256pp_published_outputs_and_python_reference():
    # state (1, 2, 3, 4): the outputs of the authors' C code (xoshiro256plusplus.c)
    st = np.array([1, 2, 3, 4], dtype=np.uint64)
    out = np.zeros(3, dtype=np.uint64)
    R.fill_u64(st, out)
    assert out.tolist() == [41943041, 58720359, 3588806011781223]
    # a seeded state: compiled and plain-Python code give the same stream, word for word
    a = _state(1)
    b = a.copy()
    out = np.zeros(2000, dtype=np.uint64)
    R.fill_u64(a, out)
    assert out.tolist() == [ref.next_u64(b) for _ in range(2000)]
    assert np.array_equal(a, b)


def test_seed_state_is_a_function_of_the_generator_and_never_zero():
    assert np.array_equal(_state(5), _state(5))
    assert not np.array_equal(_state(5), _state(6))
    assert np.any(_state(0) != 0) and _state(0).dtype == np.uint64


def test_uniforms_are_uniform_on_the_53_bit_grid():
    n = 1_000_000
    u = np.zeros(n)
    R.fill_uniform(_state(2), u)
    assert u.min() >= 0.0 and u.max() < 1.0
    assert np.all(u * 2.0**53 == np.floor(u * 2.0**53))
    # Var u = 1/12; Var (u - 1/2)^2 = 1/80 - 1/144 = 1/180
    assert abs(u.mean() - 0.5) < 5 * math.sqrt(1 / 12 / n)
    assert abs(np.mean((u - 0.5) ** 2) - 1 / 12) < 5 * math.sqrt(1 / 180 / n)
    assert _ks(np.sort(u), lambda x: x) < 2.0 / math.sqrt(n)
    # consecutive pairs independent: the lag-1 correlation has standard error 1 / sqrt(n)
    assert abs(np.corrcoef(u[:-1], u[1:])[0, 1]) < 5 / math.sqrt(n)
    st = _state(2)
    assert [ref.uniform(st) for _ in range(1000)] == u[:1000].tolist()


def test_normals_have_the_normal_distribution_body_and_tails():
    n = 2_000_000
    z = np.zeros(n)
    R.fill_normal(_state(3), z)
    # Var z = 1, Var z^2 = 2, Var z^4 = E z^8 - 9 = 96
    assert abs(z.mean()) < 5 * math.sqrt(1 / n)
    assert abs(np.mean(z**2) - 1) < 5 * math.sqrt(2 / n)
    assert abs(np.mean(z**4) - 3) < 5 * math.sqrt(96 / n)
    erf = np.vectorize(math.erf)
    zs = np.sort(z)
    assert _ks(zs, lambda x: 0.5 * (1 + erf(x / math.sqrt(2)))) < 2.0 / math.sqrt(n)
    # the tail beyond the ziggurat's base layer (its own sampler) and far into it, both signs:
    # counts are binomial, standard deviation sqrt(n p (1 - p))
    for cut in (R.ZIG_R, 4.5):
        p = 0.5 * math.erfc(cut / math.sqrt(2))
        sd = math.sqrt(n * p * (1 - p))
        assert abs(np.sum(z > cut) - n * p) < 5 * sd + 1
        assert abs(np.sum(z < -cut) - n * p) < 5 * sd + 1
    # pairs (the kicks' dx, dy) uncorrelated: standard error 1 / sqrt(n / 2)
    assert abs(np.corrcoef(z[0::2], z[1::2])[0, 1]) < 5 / math.sqrt(n / 2)


def test_normals_match_the_python_ziggurat_draw_for_draw():
    # 20000 draws reach the wedges (~1 %) and the tail (~0.03 %) paths many times
    a = _state(4)
    b = a.copy()
    z = np.zeros(20_000)
    R.fill_normal(a, z)
    assert z.tolist() == [ref.normal(b) for _ in range(z.size)]
    assert np.array_equal(a, b)
    assert np.sum(np.abs(z) > R.ZIG_R) >= 1


@nb.njit(cache=True)
def _products(a, b, hi, lo):
    for k in range(a.shape[0]):
        hi[k], lo[k] = R.mul_hi_lo(a[k], b[k])


def test_mul_hi_lo_is_the_exact_128_bit_product():
    edges = [0, 1, 2, 3, 2**32 - 1, 2**32, 2**63 - 1, 2**63, 2**64 - 2, 2**64 - 1]
    a = [x for x in edges for _ in edges]
    b = [y for _ in edges for y in edges]
    g = np.random.default_rng(5)
    a += [int(x) for x in g.integers(0, 2**64, 500, dtype=np.uint64)]
    b += [int(x) for x in g.integers(0, 2**64, 500, dtype=np.uint64)]
    au = np.array(a, dtype=np.uint64)
    bu = np.array(b, dtype=np.uint64)
    hi = np.zeros_like(au)
    lo = np.zeros_like(au)
    _products(au, bu, hi, lo)
    for x, y, h, w in zip(a, b, hi.tolist(), lo.tolist(), strict=True):
        assert (h, w) == divmod(x * y, 2**64)
