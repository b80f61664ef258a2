"""Indexed binary min-heap of particles keyed by their next event time.

``heap[k]`` is the particle at heap slot k and ``hkey[k]`` its key, stored side by side so that
sifting compares contiguous memory instead of chasing ``key[heap[k]]`` through a large array (at
N = 10^5 that indirection is a cache miss per level). ``slot[i]`` is where particle i sits, so that
the key of any particle can be changed in O(log N) without searching. The authoritative event
times stay in the caller's ``key`` array; :func:`heap_update` copies the new key in.
"""

import numba as nb


@nb.njit(cache=True, inline="always")
def _place(heap, hkey, slot, k, i, t):
    heap[k] = i
    hkey[k] = t
    slot[i] = k


@nb.njit(cache=True)
def sift_up(heap, hkey, slot, k):
    i = heap[k]
    t = hkey[k]
    while k > 0:
        parent = (k - 1) >> 1
        if t < hkey[parent]:
            _place(heap, hkey, slot, k, heap[parent], hkey[parent])
            k = parent
        else:
            break
    _place(heap, hkey, slot, k, i, t)


@nb.njit(cache=True)
def sift_down(heap, hkey, slot, k):
    n = heap.shape[0]
    i = heap[k]
    t = hkey[k]
    while True:
        left = 2 * k + 1
        if left >= n:
            break
        child = left
        right = left + 1
        if right < n and hkey[right] < hkey[left]:
            child = right
        if hkey[child] < t:
            _place(heap, hkey, slot, k, heap[child], hkey[child])
            k = child
        else:
            break
    _place(heap, hkey, slot, k, i, t)


@nb.njit(cache=True)
def heap_update(heap, hkey, slot, key, i):
    """Restore the heap after the key of particle ``i`` changed to ``key[i]`` (up or down)."""
    k = slot[i]
    old = hkey[k]
    hkey[k] = key[i]
    if key[i] < old:
        sift_up(heap, hkey, slot, k)
    else:
        sift_down(heap, hkey, slot, k)


@nb.njit(cache=True)
def heap_build(heap, hkey, slot, key):
    """Heapify all particles in O(N)."""
    n = heap.shape[0]
    for i in range(n):
        heap[i] = i
        hkey[i] = key[i]
        slot[i] = i
    for k in range(n // 2 - 1, -1, -1):
        sift_down(heap, hkey, slot, k)
