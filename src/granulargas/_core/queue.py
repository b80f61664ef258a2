"""The event queue: a tournament (winner) tree over the N disks' event times.

The tree is 4-ary: ``P = 4^L >= N`` leaves, leaf ``I + i`` (``I = (P - 1) / 3`` inner nodes)
holding disk i's event time, and every inner node ``k`` the earliest of its four children
``4 k + 1 .. 4 k + 4``, its time with the disk it belongs to, so that the root ``k = 0`` is the
next event. Ties go to the leftmost child, i.e. to the lowest disk index, so the root is the
first minimum over the leaves whatever the tree's arity (the binary tree it replaces picked the
same event, and the engine's results are the same bit for bit), and the whole tree is a pure
function of the leaves: rebuilding it from ``ev_t`` (a checkpoint) gives the tree an
uninterrupted run would hold.

Why not a binary heap: changing a key walks the fixed path from the leaf to the root, whose
addresses do not depend on the comparisons, so the loads of all levels can be in flight at
once and the choice at each level is a select, not a branch to predict. A heap's sift walks a
data-dependent path, one cache miss after the other at large N (measured at N = 10^6: 815 ns
per key change). The walk also stops as soon as a node comes out unchanged, which is the common
case for a disk whose new event is not the earliest around.

The choice must be written so that the compiler emits no branch for it: with a short-circuit
``or`` and the sibling's disk loaded only when it wins, LLVM emitted a branch at every level of
the binary tree, which the processor mispredicted at about every other level (callgrind: 6.6
mispredicted branches per walk at N = 10^4). Here the times go through ``min`` and the winner's
position is integer arithmetic on the comparisons (:func:`_group_min`): ``vminsd``, ``seta``,
``cmov``, and one load of the winner's disk.

Why 4-ary, and the layout: a node is 16 bytes, its time and its disk side by side (``qtime``
and ``qwho`` are a float64 and an int64 view of one buffer: node k at position ``k + 3``, its
time at ``qtime[2 (k + 3)]`` and its disk at ``qwho[2 (k + 3) + 1]``), and the buffer is
aligned so that the four children of a node fill one 64-byte cache line. A walk then touches
one line per level and half as many levels as in the binary tree (10 instead of 20 at
N = 10^6, where the lower levels are misses of every cache). ``benchmarks/bench_queue.py`` (a
root walk and two updates per event, CPU time, best of 5, three interleaved pairs against the
binary tree with time and disk in arrays of their own): 306-310 -> 201-248 ns per event at
N = 10^6, 100-102 -> 97-98 ns at N = 10^4; a rebuild 3.2 -> 2.9 ns per disk at N = 10^4.
"""

import math

import numba as nb
import numpy as np

#: indices of the root's time in ``qtime`` and of its disk in ``qwho`` (node 0 sits at
#: position 3, so that each group of four children starts a cache line)
ROOT_T = 6
ROOT_W = 7
_SHIFT = 3  # position of node k: k + _SHIFT


def new_queue(n):
    """The tree for n disks: ``qtime`` (float64) and ``qwho`` (int64), two views of one buffer
    of 16-byte positions (module docstring), every time infinite and every disk -1.

    With ``P = 4^L >= n`` leaves and ``I = (P - 1) / 3`` inner nodes, the buffer holds
    ``I + P + 3`` positions, aligned so that each group of four children is one 64-byte line.
    """
    p = 1
    while p < n:
        p *= 4
    positions = (p - 1) // 3 + p + _SHIFT
    raw = np.full(2 * positions + 8, -1, dtype=np.int64)
    skip = (-raw.ctypes.data % 64) // 8  # NumPy aligns to 16 bytes; a line is 64
    qwho = raw[skip : skip + 2 * positions]
    qtime = qwho.view(np.float64)
    qtime[0::2] = math.inf
    return qtime, qwho


@nb.njit(cache=True, inline="always")
def queue_root(qtime, qwho):
    """The next event: its disk and its time."""
    return qwho[ROOT_W], qtime[ROOT_T]


@nb.njit(cache=True, inline="always")
def _first_leaf(qtime):
    # positions = I + P + 3 = 4 I + 4: the first leaf is node I
    return (qtime.shape[0] >> 3) - 1


@nb.njit(cache=True, inline="always")
def _group_min(qtime, qwho, parent):
    """The earliest of the four children of ``parent``, ties to the leftmost (the lowest disk
    index): its time and its disk.

    The times go through ``min`` (``vminsd``; equal times are equal, whichever is taken); the
    tie rule only decides *which* child, an integer computed from the comparisons, and the
    winner's disk is then loaded from its slot. With the four disks loaded and selected, LLVM
    turned the selects into branches on the loaded values, mispredicted about every other time
    (the build ran at 7 ns per disk against 3 for the binary tree's)."""
    g = np.uint64(2 * (4 * parent + 1 + _SHIFT))  # unsigned: no wrap-around test on the loads
    t0 = qtime[g]
    t1 = qtime[g + np.uint64(2)]
    t2 = qtime[g + np.uint64(4)]
    t3 = qtime[g + np.uint64(6)]
    a = np.uint64(t1 < t0)
    b = np.uint64(t3 < t2)
    ta = min(t0, t1)
    tb = min(t2, t3)
    c = np.uint64(tb < ta)
    pos = a + c * (np.uint64(2) + b - a)
    return min(ta, tb), qwho[g + np.uint64(1) + np.uint64(2) * pos]


@nb.njit(cache=True, inline="always")
def _walk(qtime, qwho, key, i, stop_early):
    """Recompute the nodes on disk i's leaf-to-root path; ``stop_early`` (a constant in each
    caller, so each compiled copy has or lacks the test) stops at the first unchanged node."""
    c = _first_leaf(qtime) + i
    qtime[2 * (c + _SHIFT)] = key[i]
    while c > 0:
        c = (c - 1) >> 2
        t, w = _group_min(qtime, qwho, c)
        k = np.uint64(2 * (c + _SHIFT))  # unsigned: see _group_min
        if stop_early and qtime[k] == t and qwho[k + np.uint64(1)] == w:
            break  # this node is unchanged, and so is everything above it
        qtime[k] = t
        qwho[k + np.uint64(1)] = w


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
    first = _first_leaf(qtime)
    p = 3 * first + 1
    n = key.shape[0]
    leaf = 2 * (first + _SHIFT)
    for i in range(n):
        qtime[leaf + 2 * i] = key[i]
        qwho[leaf + 2 * i + 1] = i
    for i in range(n, p):
        qtime[leaf + 2 * i] = math.inf
        qwho[leaf + 2 * i + 1] = -1
    for c in range(first - 1, -1, -1):
        t, w = _group_min(qtime, qwho, c)
        k = np.uint64(2 * (c + _SHIFT))
        qtime[k] = t
        qwho[k + np.uint64(1)] = w
