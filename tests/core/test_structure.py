"""Neighbour counts and the compiled series reductions against independent NumPy results.

Both are exact computations (integer counts; a sum in a fixed order of additions), so the
comparisons are for equality, not within a tolerance.
"""

import numpy as np
import pytest

from granulargas._core.sampling import (
    kinetic_energy_mixture_numpy_order,
    kinetic_energy_numpy_order,
    pairwise_sum,
)
from granulargas._core.structure import count_at_least, neighbour_counts, neighbour_counts_box


def brute_counts(pos, cutoff, periodic=False, box=None):
    """O(N^2) neighbour counts from the definition (minimum image where periodic)."""
    d = pos[:, None, :] - pos[None, :, :]
    if periodic:
        d -= box * np.round(d / box)
    r2 = np.sum(d**2, axis=-1)
    np.fill_diagonal(r2, np.inf)
    return np.sum(r2 < cutoff**2, axis=1)


def clustered(rng, n, extent):
    """Points in a few tight clumps plus a uniform background, so that cells hold from none
    to dozens of points and pairs lie across cell edges and the periodic edge."""
    centres = rng.uniform(0, extent, (5, 2))
    k = n // 2
    clump = centres[rng.integers(0, 5, k)] + rng.normal(0, 0.02 * extent, (k, 2))
    return np.concatenate([clump, rng.uniform(0, extent, (n - k, 2))])


@pytest.mark.parametrize("seed", range(6))
def test_periodic_counts_match_brute_force(seed):
    rng = np.random.default_rng(seed)
    box = float(rng.uniform(4.0, 60.0))
    # cutoffs giving a 1 x 1 grid, the smallest wrapped grid (3 x 3) and many cells
    for cutoff in (0.6 * box, box / 3.2, box / 4.0, float(rng.uniform(0.5, 3.0))):
        pos = clustered(rng, int(rng.integers(2, 600)), box) % box
        out = np.empty(len(pos), dtype=np.int64)
        neighbour_counts(pos, cutoff, True, box, out)
        np.testing.assert_array_equal(out, brute_counts(pos, cutoff, True, box))


@pytest.mark.parametrize("seed", range(4))
def test_circle_counts_match_brute_force(seed):
    rng = np.random.default_rng(100 + seed)
    radius = float(rng.uniform(3.0, 40.0))
    for cutoff in (1.5 * radius, radius, float(rng.uniform(0.3, 3.0))):
        n = int(rng.integers(2, 600))
        r = radius * np.sqrt(rng.uniform(0, 1, n))
        a = rng.uniform(0, 2 * np.pi, n)
        pos = np.c_[r * np.cos(a), r * np.sin(a)]
        out = np.empty(n, dtype=np.int64)
        neighbour_counts(pos, cutoff, False, radius, out)
        np.testing.assert_array_equal(out, brute_counts(pos, cutoff))


@pytest.mark.parametrize("seed", range(4))
def test_box_counts_match_brute_force(seed):
    rng = np.random.default_rng(200 + seed)
    w, h = float(rng.uniform(3.0, 80.0)), float(rng.uniform(3.0, 80.0))
    for cutoff in (1.2 * max(w, h), float(rng.uniform(0.3, 3.0))):
        n = int(rng.integers(2, 600))
        pos = np.c_[rng.uniform(0, w, n), rng.uniform(0, h, n)]
        out = np.empty(n, dtype=np.int64)
        neighbour_counts_box(pos, cutoff, w, h, out)
        np.testing.assert_array_equal(out, brute_counts(pos, cutoff))


@pytest.mark.parametrize("n", [0, 1, 7, 8, 9, 127, 128, 129, 136, 1000, 8191, 20_000, 100_001])
def test_pairwise_sum_is_numpys(n):
    # values over many decades, so that a different order of additions changes the last bits
    rng = np.random.default_rng(n)
    a = rng.standard_normal(n) * 10.0 ** rng.uniform(-8, 8, n)
    assert pairwise_sum(a) == np.sum(a)


@pytest.mark.parametrize("n", [1, 2, 50, 333, 10_000, 65_537])
def test_kinetic_energy_is_the_numpy_expression_bit_for_bit(n):
    rng = np.random.default_rng(n)
    rows = rng.standard_normal((n, 8)) * 3.0 + 0.7
    vel = rows[:, 2:4]  # a strided view, as the engine's rows give it
    expected = 0.5 * float(np.sum((vel - vel.mean(axis=0)) ** 2))
    assert kinetic_energy_numpy_order(vel, np.empty(2 * n)) == expected


@pytest.mark.parametrize("n", [1, 2, 50, 333, 10_000, 65_537])
def test_mixture_kinetic_energy_is_the_numpy_expression_bit_for_bit(n):
    rng = np.random.default_rng(n)
    rows = rng.standard_normal((n, 8)) * 3.0 + 0.7
    vel = rows[:, 2:4]  # a strided view, as the engine's rows give it
    ints = rng.integers(0, 3, (n, 8)).astype(np.int32)
    species = ints[:, 7]  # strided int32, as the engine's species column
    mass = 10.0 ** rng.uniform(-3, 3, 3)  # masses over decades: the order of sums shows
    m = mass[species]
    v = vel - (m[:, None] * vel).sum(axis=0) / m.sum()
    expected = 0.5 * float(np.sum(m[:, None] * v**2))
    got = kinetic_energy_mixture_numpy_order(vel, species, mass, np.empty(2 * n))
    assert got == expected


@pytest.mark.parametrize("n", [1, 2, 7, 350, 10_001])
def test_cluster_fraction_is_numpys_mean_of_the_mask_bit_for_bit(n):
    """count_at_least / N is the float np.mean(counts >= k) gives, for every k."""
    rng = np.random.default_rng(n)
    counts = rng.poisson(2.0, n).astype(np.int64)
    for k in range(0, 8):
        assert count_at_least(counts, k) == int(np.sum(counts >= k))
        assert count_at_least(counts, k) / n == float(np.mean(counts >= k))


@pytest.mark.parametrize("shape", [(1.0, 900.0), (900.0, 1.0), (3.0, 400.0)])
def test_long_thin_box_counts_match_brute_force(shape):
    """A box whose grid, capped at N cells, still rounds up to one cell across: the long side
    gives way, and the counts are those of the definition."""
    rng = np.random.default_rng(7)
    w, h = shape
    n = 12
    pos = np.c_[rng.uniform(0, w, n), rng.uniform(0, h, n)]
    pos[1] = pos[0] + 0.3  # some pairs within the cutoff
    out = np.empty(n, dtype=np.int64)
    neighbour_counts_box(pos, 2.5, w, h, out)
    np.testing.assert_array_equal(out, brute_counts(pos, 2.5))


@pytest.mark.parametrize("n", [1, 129, 1000, 20_001])
def test_pairwise_sum_of_a_column_is_numpys(n):
    """A strided column (the potential energy's sum of positions) in NumPy's order too."""
    rng = np.random.default_rng(n)
    pos = rng.standard_normal((n, 2)) * 10.0 ** rng.uniform(-6, 6, (n, 2))
    assert pairwise_sum(pos[:, 0]) == pos[:, 0].sum()
    assert pairwise_sum(pos[:, 1]) == pos[:, 1].sum()
