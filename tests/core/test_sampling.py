"""The frame accumulators (_core/sampling.py): the documented order of additions, bit for bit,
and the sums against NumPy within rounding."""

import math

import numpy as np
import pytest

from granulargas._core import sampling as s


def _lane_sums(d):
    """Plain-Python sums of one frame in the kernel's order: even and odd rows in two lanes,
    each in row order, the lanes added at the end."""
    lanes = [[0.0] * 8 for _ in range(2)]
    for i, (vx, vy) in enumerate(d):
        vx2 = vx * vx
        vy2 = vy * vy
        v2 = vx2 + vy2
        for j, x in enumerate((vx, vy, vx2, vy2, vx2 * vx2, vy2 * vy2, v2, v2 * v2)):
            lanes[i % 2][j] += x
    return [a + b for a, b in zip(lanes[0], lanes[1], strict=True)]


_SUMS = (s.M_VX, s.M_VY, s.M_VX2, s.M_VY2, s.M_VX4, s.M_VY4, s.M_V2, s.M_V4)


@pytest.mark.parametrize("count", [0, 1, 2, 3, 8, 101, 1000])
def test_frame_sums_are_the_lane_sums_bit_for_bit(count):
    rng = np.random.default_rng(count)
    v = rng.standard_normal((1001, 2)) * 1.7 + 0.3
    cx, cy = 0.3, 0.2
    hist = np.zeros(40, dtype=np.int64)
    lo, inv_w = -4.0, 5.0
    moments = s.new_moments()
    moments[s.M_VX] = 2.5  # a running total from earlier frames: the frame's sum is added once
    f_v2, f_v4 = s.accumulate_rows(v, count, cx, cy, hist, lo, inv_w, moments)
    d = [(float(x) - cx, float(y) - cy) for x, y in v[:count]]
    ref = _lane_sums(d)
    assert moments[s.M_COUNT] == count
    assert moments[s.M_VX] == 2.5 + ref[0]
    for m, r in zip(_SUMS[1:], ref[1:], strict=True):
        assert moments[m] == r
    assert (f_v2, f_v4) == (ref[6], ref[7])
    # the histogram: floor((v - c - lo) / width) per component, the rest counted outside
    expect = np.zeros(40, dtype=np.int64)
    outside = 0
    for comp in (c for row in d for c in row):
        b = math.floor((comp - lo) * inv_w)
        if 0 <= b < 40:
            expect[b] += 1
        else:
            outside += 1
    assert np.array_equal(hist, expect)
    assert moments[s.M_OUTSIDE] == outside
    if count:
        # and the lane order is a sum: within rounding of NumPy's
        dd = np.array(d)
        assert f_v2 == pytest.approx(np.sum(dd**2), rel=1e-13)
        assert moments[s.M_VY4] == pytest.approx(np.sum(dd[:, 1] ** 4), rel=1e-13)


@pytest.mark.parametrize("n", [1, 2, 7, 1000])
def test_frame_centre_sums_even_and_odd_rows_apart(n):
    v = np.random.default_rng(n).standard_normal((n, 2)) + np.array([0.5, -0.25])
    sx = [0.0, 0.0]
    sy = [0.0, 0.0]
    for i in range(n):
        sx[i % 2] += float(v[i, 0])
        sy[i % 2] += float(v[i, 1])
    cx, cy = s.frame_centre(v)
    assert (cx, cy) == ((sx[0] + sx[1]) / n, (sy[0] + sy[1]) / n)
    assert cx == pytest.approx(v[:, 0].mean(), rel=1e-14, abs=1e-15)
