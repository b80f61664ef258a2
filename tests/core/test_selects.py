"""The contact and crossing times chosen with selects (issue 12) against the branching forms
they replaced, written out here: the same bits for every input, edge cases included (zero
velocities and distances, grazing discriminants, overlaps, both signs)."""

import math

import numpy as np
import pytest

from granulargas._core import collision as C
from granulargas._core import events as E
from granulargas._core import rng

INF = math.inf


def old_pair_contact_time(dx, dy, dvx, dvy, diam2):
    b = dx * dvx + dy * dvy
    if b >= 0.0:
        return INF
    c = dx * dx + dy * dy - diam2
    a = dvx * dvx + dvy * dvy
    disc = b * b - a * c
    if disc < 0.0:
        return INF
    if c <= 0.0:
        return 0.0
    return c / (-b + math.sqrt(disc))


def old_wall_contact_time(x, y, vx, vy, rwall2):
    a = vx * vx + vy * vy
    if a == 0.0:
        return INF
    b = x * vx + y * vy
    c = x * x + y * y - rwall2
    disc = b * b - a * c
    if disc < 0.0:
        disc = 0.0
    if b > 0.0:
        if c >= 0.0:
            return 0.0
        return -c / (b + math.sqrt(disc))
    return (-b + math.sqrt(disc)) / a


def old_crossing_faces(cx, cy, x, y, vx, vy, mx, my, perx, pery, w, wy, o, oy, skin):
    tx, cdx = INF, -1
    if vx > 0.0:
        if perx or cx + 1 < mx:
            tx, cdx = (o + (cx + 1) * w + skin - x) / vx, 0
    elif vx < 0.0:
        if perx or cx > 0:
            tx, cdx = (o + cx * w - skin - x) / vx, 1
    ty, cdy = INF, -1
    if vy > 0.0:
        if pery or cy + 1 < my:
            ty, cdy = (oy + (cy + 1) * wy + skin - y) / vy, 2
    elif vy < 0.0:
        if pery or cy > 0:
            ty, cdy = (oy + cy * wy - skin - y) / vy, 3
    if ty < tx:
        tx, cdx = ty, cdy
    return max(tx, 0.0), cdx


def _same(a, b):
    return (a == b and math.copysign(1.0, a) == math.copysign(1.0, b)) or (a != a and b != b)


def _values(rng_, k):
    """Random numbers of both signs and several scales, with exact zeros and repeats."""
    v = rng_.standard_normal(k) * 10.0 ** rng_.integers(-3, 3, k)
    v[rng_.random(k) < 0.1] = 0.0
    return v


def test_pair_contact_time_is_the_branching_form():
    g = np.random.default_rng(1)
    n = 20000
    dx, dy, dvx, dvy = (_values(g, n) for _ in range(4))
    diam2 = np.where(g.random(n) < 0.5, 4.0, dx * dx + dy * dy)  # half of them in contact
    for k in range(n):
        args = (dx[k], dy[k], dvx[k], dvy[k], diam2[k])
        assert _same(C.pair_contact_time(*args), old_pair_contact_time(*args)), args


def test_the_scan_filter_drops_only_pairs_that_cannot_touch_within_the_limit():
    """may_touch_within, one comparison, is a filter for pair_contact_time_within: every pair
    it drops gets inf there (so a scan's result cannot change), and it drops every pair that
    recedes without overlapping and every approaching one its old form dropped."""
    g = np.random.default_rng(3)
    n = 20000
    dx, dy, dvx, dvy = (_values(g, n) for _ in range(4))
    r2 = dx * dx + dy * dy
    # in contact, overlapping by a hair, or apart
    diam2 = np.where(g.random(n) < 0.4, r2 * (1.0 + 1e-15 * g.standard_normal(n)), 4.0)
    limit = 10.0 ** g.uniform(-4.0, 2.0, n)
    passed = 0
    for k in range(n):
        args = (dx[k], dy[k], dvx[k], dvy[k], diam2[k], limit[k])
        b = dx[k] * dvx[k] + dy[k] * dvy[k]
        c = r2[k] - diam2[k]
        keep = C.may_touch_within(*args)
        passed += keep
        if not keep:
            assert C.pair_contact_time_within(*args) == INF, args
        want = (b < 0.0 and c <= -2.0 * b * limit[k]) or (b >= 0.0 and c <= 0.0)
        assert keep == want, args
    assert 0 < passed < n


def test_wall_contact_time_is_the_branching_form():
    g = np.random.default_rng(2)
    n = 20000
    x, y, vx, vy = (_values(g, n) for _ in range(4))
    rw2 = np.where(g.random(n) < 0.3, x * x + y * y, g.random(n) * 4.0)  # on the wall
    for k in range(n):
        args = (x[k], y[k], vx[k], vy[k], rw2[k])
        assert _same(C.wall_contact_time(*args), old_wall_contact_time(*args)), args


@pytest.mark.parametrize("periodic", [True, False])
def test_crossing_faces_are_the_branching_form(periodic):
    g = np.random.default_rng(4)
    m, w, o = 7, 2.25, -7.875
    for _ in range(20000):
        cx, cy = (int(c) for c in g.integers(0, m, 2))
        x = o + (cx + g.random()) * w
        y = o + (cy + g.random()) * w
        vx, vy = (0.0 if g.random() < 0.1 else v for v in g.standard_normal(2))
        skin = 0.0 if g.random() < 0.5 else 0.1
        args = (cx, cy, x, y, vx, vy, m, m, periodic, periodic, w, w, o, o, skin)
        tx, ty, code = E._crossing_faces(*args)
        want_t, want_code = old_crossing_faces(*args)
        assert _same(max(ty if ty < tx else tx, 0.0), want_t) and code == want_code, args


def test_a_normal_has_the_stream_of_the_branching_sign():
    """The ziggurat's sign as a factor: 200 000 normals from a fixed state are those the
    branching form gave (recorded with it, at 23a6add: their first values, their number of
    negative signs and their sum, to the bit)."""
    st = np.array([1, 2, 3, 4], dtype=np.uint64)
    out = np.empty(200_000)
    rng.fill_normal(st, out)
    first = ["0x1.138276e661fafp-38", "0x1.170014af321b6p-9", "-0x1.415a1db90271ap-8"]
    assert [float(v).hex() for v in out[[0, 1, 3]]] == first
    assert int(np.signbit(out).sum()) == 100471
    assert float(out.sum()).hex() == "-0x1.a5381fe860f80p+9"
