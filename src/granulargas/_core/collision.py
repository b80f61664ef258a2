"""Contact-time prediction and collision rules for hard disks (pure arithmetic, no state)."""

import math

import numba as nb

INF = math.inf


@nb.njit(cache=True, inline="always")
def _approach_root(b, c, a):
    """Contact time of an approaching pair (b = r.v < 0, c = |r|^2 - sigma^2, a = |v|^2)."""
    disc = b * b - a * c
    if disc < 0.0:
        return INF
    if c <= 0.0:
        return 0.0
    return c / (-b + math.sqrt(disc))


@nb.njit(cache=True, inline="always")
def pair_contact_time(dx, dy, dvx, dvy, diam2):
    """Time until two disks touch, or inf.

    ``(dx, dy)`` is r_i - r_j and ``(dvx, dvy)`` is v_i - v_j, both at the same instant; ``diam2``
    is the squared contact distance. The root is taken in the cancellation-free form
    c / (-b + sqrt(b^2 - a c)). A pair that already overlaps by round-off and is approaching
    collides at once (0), so round-off can never let disks pass through each other.
    """
    b = dx * dvx + dy * dvy
    c = dx * dx + dy * dy - diam2
    a = dvx * dvx + dvy * dvy
    # Every quantity computed and the answer chosen by selects, not branches: whether a
    # neighbour approaches (b < 0) and then meets (disc >= 0) is a coin toss for the branch
    # predictor. The same operations on the same operands as _approach_root where it answers,
    # so the same bits; the square root and the division never see an argument out of range.
    disc = b * b - a * c
    hit = (b < 0.0) & (disc >= 0.0)
    den = -b + math.sqrt(max(disc, 0.0))
    root = c / (den if hit else 1.0)
    root = 0.0 if c <= 0.0 else root
    return root if hit else INF


@nb.njit(cache=True, inline="always")
def search_limit(best_t, t):
    """The time from t within which a contact must fall to beat the earliest one found so far
    (``best_t``), widened far beyond round-off: see :func:`pair_contact_time_within`."""
    return (best_t - t) * (1.0 + 1e-12) + 1e-13 * abs(best_t)


@nb.njit(cache=True, inline="always")
def pair_contact_time_within(dx, dy, dvx, dvy, diam2, limit):
    """:func:`pair_contact_time`, or inf for a pair that cannot touch within ``limit``.

    The root is at least c / (-2 b), because the square root is at most -b: a pair with
    c > -2 b ``limit`` touches later than ``limit`` and is dropped before its discriminant,
    square root and division. A scan keeps only contacts earlier than its best so far; with
    ``limit`` from :func:`search_limit` (relative margin 1e-12, absolute 1e-13 |best|, both
    far above the few ulps of round-off in either form), every dropped pair is one whose
    computed time would have lost the comparison anyway, so the scan's result is the same,
    bit for bit.
    """
    b = dx * dvx + dy * dvy
    if b >= 0.0:
        return INF
    c = dx * dx + dy * dy - diam2
    if c > -2.0 * b * limit:
        return INF
    return _approach_root(b, c, dvx * dvx + dvy * dvy)


@nb.njit(cache=True, inline="always")
def may_touch_within(dx, dy, dvx, dvy, diam2, limit):
    """False for a pair that :func:`pair_contact_time_within` drops before its square root
    (receding, or touching later than ``limit``), in one comparison: a scan's filter.

    Written ``(b < 0) & (c <= -2 b limit)``, the two tests were split by LLVM into two
    branches, the first (approaching or not) a coin toss mispredicted on about every other
    pair. With ``min(b, 0)`` they are one comparison, one branch that most pairs fail. The
    filter then also passes a receding pair that overlaps by round-off (``c <= 0``), which
    :func:`pair_contact_time_within` drops by its own tests, so a scan's result is unchanged
    (uniform-heating steps: predict_all_before 669 -> 516 us at N = 10^4, issue 12)."""
    b = dx * dvx + dy * dvy
    c = dx * dx + dy * dy - diam2
    return c <= -2.0 * min(b, 0.0) * limit


@nb.njit(cache=True, inline="always")
def wall_contact_time(x, y, vx, vy, rwall2):
    """Time until a disk centre at (x, y) moving with (vx, vy) reaches radius sqrt(rwall2)."""
    a = vx * vx + vy * vy
    if a == 0.0:
        return INF
    b = x * vx + y * vy
    c = x * x + y * y - rwall2
    disc = b * b - a * c
    disc = 0.0 if disc < 0.0 else disc
    sq = math.sqrt(disc)
    # Outward (b > 0): the cancellation-free root -c / (b + sq), or 0 for a centre already at
    # or past the wall by round-off; inward: (-b + sq) / a. Chosen with selects, not branches:
    # outward or inward after a collision is a coin toss for the branch predictor. The same
    # operations as a branch for each case, so the same bits.
    out = b > 0.0
    root = (-c if out else -b + sq) / (b + sq if out else a)
    return 0.0 if out & (c >= 0.0) else root


@nb.njit(cache=True, inline="always")
def contact_normal(dx, dy, dvx, dvy):
    """Unit normal r̂ = (dx, dy) / |(dx, dy)| and normal relative speed gn = (v_i - v_j)·r̂.

    ``(dx, dy)`` is r_i - r_j at contact and ``(dvx, dvy)`` is v_i - v_j; ``gn`` is negative
    for an approaching pair.
    """
    inv = 1.0 / math.sqrt(dx * dx + dy * dy)
    nx = dx * inv
    ny = dy * inv
    return nx, ny, dvx * nx + dvy * ny


@nb.njit(cache=True, inline="always")
def normal_impulse(dx, dy, dvx, dvy, restitution):
    """Eq. (1) of the paper: the velocity change of disk i along the unit normal.

    Returns ``(nx, ny, s, gn)``: r̂ = (nx, ny), the normal relative speed gn = (v_i - v_j)·r̂
    (negative for an approaching pair), and s = (1 + e)/2 gn, so that v_i' = v_i - s r̂ and
    v_j' = v_j + s r̂.
    """
    nx, ny, gn = contact_normal(dx, dy, dvx, dvy)
    return nx, ny, 0.5 * (1.0 + restitution) * gn, gn


@nb.njit(cache=True, inline="always")
def reach_time(d, u, a):
    """Time until a coordinate on a parabola reaches a plane while moving toward it, or inf.

    All three numbers are measured along the direction toward the plane: ``d`` is the distance
    still to go (negative: already past it, by round-off), ``u`` the speed toward it and ``a``
    the acceleration toward it, so the distance left after tau is d - u tau - a tau^2 / 2.
    Returns the first tau >= 0 at which the plane is reached with a velocity toward it, 0 when
    the coordinate is on or past the plane and moving toward it, or past it for good. The two
    roots are taken in the cancellation-free forms: 2 d / (u + s) when moving toward the plane,
    (s - u) / a (u <= 0, both terms >= 0) after turning round, s = sqrt(u^2 + 2 a d).
    """
    if a == 0.0:
        if u > 0.0:
            return d / u if d > 0.0 else 0.0
        return INF
    if u <= 0.0 and a < 0.0:
        # moving away and pulled away: never (the roots below would say so after a square root)
        return INF
    disc = u * u + 2.0 * a * d
    if disc < 0.0:
        # never gets there (a < 0, d > 0), or stays past the plane throughout (a > 0, d < 0)
        return INF if d > 0.0 else 0.0
    s = math.sqrt(disc)
    if u > 0.0:
        if d <= 0.0:
            return 0.0
        return 2.0 * d / (u + s)
    if a > 0.0:
        return (s - u) / a
    return INF
