"""The event queue: a tournament (winner) tree over the N disks' event times.

Leaf ``P + i`` (``P`` the smallest power of two >= N) holds disk i's event time; every inner
node ``k`` holds the earlier of its two children, its time with the disk it belongs to, so the
root ``k = 1`` is the next event. Ties go to the left child, i.e. to the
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

A node is 16 bytes, its time and its disk side by side: ``qtime`` and ``qwho`` are a float64
and an int64 view of one buffer, node k's time at ``qtime[2 k]`` and its disk at
``qwho[2 k + 1]``. A level of the walk reads a node's sibling and writes its parent, and the
two siblings share a 32-byte half of a cache line; with time and disk in arrays of their own,
each level touched two lines, and below the last cache level both were misses (measured at
N = 10^6, phi = 0.4: 5-7 % more collisions per second even through strided views).
"""

import math

import numba as nb
import numpy as np

#: indices of the root's time in ``qtime`` and of its disk in ``qwho``
ROOT_T = 2
ROOT_W = 3


def new_queue(n):
    """The tree for n disks: ``qtime`` (float64) and ``qwho`` (int64), two views of one buffer
    of 2 P nodes (module docstring), every time infinite and every disk -1."""
    p = 1
    while p < n:
        p *= 2
    qwho = np.full(4 * p, -1, dtype=np.int64)
    qtime = qwho.view(np.float64)
    qtime[0::2] = math.inf
    return qtime, qwho


@nb.njit(cache=True, inline="always")
def queue_root(qtime, qwho):
    """The next event: its disk and its time."""
    return qwho[ROOT_W], qtime[ROOT_T]


@nb.njit(cache=True, inline="always")
def _level(qtime, qwho, c, t, w):
    """One level up from node c, whose subtree's winner is (t, w): the parent and its winner."""
    s = c ^ 1
    ts = qtime[2 * s]
    ws = qwho[2 * s + 1]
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
    p = qtime.shape[0] >> 2
    c = p + i
    t = key[i]
    w = i
    qtime[2 * c] = t
    if stop_early:
        while c > 1:
            c, t, w = _level(qtime, qwho, c, t, w)
            if qtime[2 * c] == t and qwho[2 * c + 1] == w:
                break  # this node is unchanged, and so is everything above it
            qtime[2 * c] = t
            qwho[2 * c + 1] = w
        return
    # The full walk has log2(p) levels, taken two at a time: the loop's exit, the one branch
    # left, then comes half as often and is mispredicted less (callgrind, issue 12).
    if (p & 0x5555555555555555) == 0:  # an odd number of levels: one first
        c, t, w = _level(qtime, qwho, c, t, w)
        qtime[2 * c] = t
        qwho[2 * c + 1] = w
    while c > 1:
        c, t, w = _level(qtime, qwho, c, t, w)
        qtime[2 * c] = t
        qwho[2 * c + 1] = w
        c, t, w = _level(qtime, qwho, c, t, w)
        qtime[2 * c] = t
        qwho[2 * c + 1] = w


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
    p = qtime.shape[0] >> 2
    n = key.shape[0]
    for i in range(p):
        qtime[2 * (p + i)] = key[i] if i < n else math.inf
        qwho[2 * (p + i) + 1] = i if i < n else -1
    for k in range(p - 1, 0, -1):
        left = 4 * k  # the first child's time; its disk follows, then the second child
        # ties to the left; branch-free, as in _walk (half of these tests go either way)
        tl = qtime[left]
        tr = qtime[left + 2]
        wl = qwho[left + 1]
        qwho[2 * k + 1] = wl ^ ((wl ^ qwho[left + 3]) & -np.int64(tr < tl))
        qtime[2 * k] = tr if tr < tl else tl
