"""The event queue: a tournament (winner) tree over the N disks' event times.

Leaf ``P + i`` (``P`` the smallest power of two >= N) holds disk i's event time; every inner
node ``k`` holds the earlier of its two children, ``qtime[k]`` with the disk ``qwho[k]`` it
belongs to, so the root ``k = 1`` is the next event. Ties go to the left child, i.e. to the
lower disk index, which makes the whole tree a pure function of the leaves: rebuilding it from
``ev_t`` (a checkpoint) gives the tree an uninterrupted run would hold.

Why not the binary heap it replaces: changing a key walks the fixed path from the leaf to the
root, whose addresses do not depend on the comparisons, so the loads of all levels can be in
flight at once and the choice at each level is a select, not a branch to predict. A heap's
sift walks a data-dependent path, one cache miss after the other at large N (measured at
N = 10^6: 815 ns per key change). The walk also stops as soon as a node comes out unchanged,
which is the common case for a disk whose new event is not the earliest around.

The selects must be written so that the compiler keeps them: with a short-circuit ``or`` and
the sibling's disk loaded only when it wins, LLVM emitted a branch at every level, which the
processor mispredicted at about every other level (callgrind: 6.6 mispredicted branches per
walk at N = 10^4). Loading both and choosing with integer masks and a float ``min`` gives
``cmov`` and ``vminsd``; the engine then ran 23-27 % faster at N = 10^4 and 20-27 % faster at
N = 10^5, phi = 0.1 (interleaved pairs), with the same tree and the same results bit for bit
(issue 12).
"""

import math

import numba as nb
import numpy as np


def new_queue(n):
    """Arrays of the tree for n disks: ``qtime`` (float64) and ``qwho`` (int64), 2 P each."""
    p = 1
    while p < n:
        p *= 2
    qtime = np.full(2 * p, math.inf)
    qwho = np.full(2 * p, -1, dtype=np.int64)
    return qtime, qwho


@nb.njit(cache=True, inline="always")
def _level(qtime, qwho, c, t, w):
    """One level up from node c, whose subtree's winner is (t, w): the parent and its winner."""
    s = c ^ 1
    ts = qtime[s]
    ws = qwho[s]
    # the sibling wins when earlier, or equal and on the left (the lower disk index); the
    # non-short-circuit | and & and the loads above make both outcomes branch-free selects
    # (a branch here is mispredicted about every other level)
    take = (ts < t) | ((ts == t) & (s < c))
    w ^= (w ^ ws) & -np.int64(take)
    t = ts if ts < t else t
    return c >> 1, t, w


@nb.njit(cache=True, inline="always")
def _walk(qtime, qwho, key, i, stop_early):
    """Recompute the nodes on disk i's leaf-to-root path; ``stop_early`` (a constant in each
    caller, so each compiled copy has or lacks the test) stops at the first unchanged node."""
    p = qtime.shape[0] >> 1
    c = p + i
    t = key[i]
    w = i
    qtime[c] = t
    if stop_early:
        while c > 1:
            c, t, w = _level(qtime, qwho, c, t, w)
            if qtime[c] == t and qwho[c] == w:
                break  # this node is unchanged, and so is everything above it
            qtime[c] = t
            qwho[c] = w
        return
    # The full walk has log2(p) levels, taken two at a time: the loop's exit, the one branch
    # left, then comes half as often and is mispredicted less (callgrind, issue 12).
    if (p & 0x5555555555555555) == 0:  # an odd number of levels: one first
        c, t, w = _level(qtime, qwho, c, t, w)
        qtime[c] = t
        qwho[c] = w
    while c > 1:
        c, t, w = _level(qtime, qwho, c, t, w)
        qtime[c] = t
        qwho[c] = w
        c, t, w = _level(qtime, qwho, c, t, w)
        qtime[c] = t
        qwho[c] = w


@nb.njit(cache=True, _nrt=False)
def queue_update(qtime, qwho, key, i):
    """Restore the tree after disk ``i``'s event time changed to ``key[i]``."""
    _walk(qtime, qwho, key, i, True)


@nb.njit(cache=True, _nrt=False)
def queue_update_root(qtime, qwho, key, i):
    """:func:`queue_update` for the disk at the root (the event just processed).

    Every node on its path held it, and its new time is later, so every node changes and the
    early stop of :func:`queue_update` would never fire: this walk leaves out its test. It is
    exact for any disk (it recomputes every node of the path from its children); it only
    does needless writes for one that was not at the root.
    """
    _walk(qtime, qwho, key, i, False)


@nb.njit(cache=True, _nrt=False)
def queue_build(qtime, qwho, key):
    """Fill the tree from every disk's event time in O(N)."""
    p = qtime.shape[0] >> 1
    n = key.shape[0]
    for i in range(p):
        qtime[p + i] = key[i] if i < n else math.inf
        qwho[p + i] = i if i < n else -1
    for k in range(p - 1, 0, -1):
        left = 2 * k
        right = left + 1
        # ties to the left; branch-free, as in _walk (half of these tests go either way)
        tl = qtime[left]
        tr = qtime[right]
        wl = qwho[left]
        qwho[k] = wl ^ ((wl ^ qwho[right]) & -np.int64(tr < tl))
        qtime[k] = tr if tr < tl else tl
