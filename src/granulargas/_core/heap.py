"""Indexed binary min-heap of particles keyed by their next event time.

``heap[k]`` is the particle at heap slot k; ``slot[i]`` is where particle i sits, so that the key
of any particle can be changed in O(log N) without searching. Keys live outside the heap, in the
caller's event-time column, so updating a key is: write the new time, then :func:`heap_update`.
"""

import numba as nb


@nb.njit(cache=True, inline="always")
def _swap(heap, slot, a, b):
    pa = heap[a]
    pb = heap[b]
    heap[a] = pb
    heap[b] = pa
    slot[pb] = a
    slot[pa] = b


@nb.njit(cache=True)
def sift_up(heap, slot, key, k):
    while k > 0:
        parent = (k - 1) >> 1
        if key[heap[k]] < key[heap[parent]]:
            _swap(heap, slot, k, parent)
            k = parent
        else:
            break


@nb.njit(cache=True)
def sift_down(heap, slot, key, k):
    n = heap.shape[0]
    while True:
        left = 2 * k + 1
        if left >= n:
            break
        smallest = left
        right = left + 1
        if right < n and key[heap[right]] < key[heap[left]]:
            smallest = right
        if key[heap[smallest]] < key[heap[k]]:
            _swap(heap, slot, k, smallest)
            k = smallest
        else:
            break


@nb.njit(cache=True)
def heap_update(heap, slot, key, i):
    """Restore the heap after the key of particle ``i`` changed (up or down)."""
    k = slot[i]
    if k > 0 and key[i] < key[heap[(k - 1) >> 1]]:
        sift_up(heap, slot, key, k)
    else:
        sift_down(heap, slot, key, k)


@nb.njit(cache=True)
def heap_build(heap, slot, key):
    """Heapify all particles in O(N)."""
    n = heap.shape[0]
    for i in range(n):
        heap[i] = i
        slot[i] = i
    for k in range(n // 2 - 1, -1, -1):
        sift_down(heap, slot, key, k)
