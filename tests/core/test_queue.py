"""The event queue (_core/queue.py) against a brute-force minimum."""

import numpy as np
import pytest

from granulargas._core.queue import (
    ROOT_T,
    ROOT_W,
    new_queue,
    queue_build,
    queue_update,
    queue_update_root,
)


def _argmin_first(key):
    """The earliest event, ties to the lowest disk index (the queue's documented rule)."""
    t = key.min()
    return int(np.flatnonzero(key == t)[0]), t


@pytest.mark.parametrize("n", [1, 2, 3, 7, 8, 9, 100, 1000])
def test_root_is_the_earliest_event_after_random_updates(n):
    rng = np.random.default_rng(n)
    # a coarse grid of times makes ties common, so that the tie rule is exercised too
    key = rng.integers(0, 20, n).astype(float)
    key[rng.random(n) < 0.1] = np.inf
    qtime, qwho = new_queue(n)
    queue_build(qtime, qwho, key)
    for step in range(3000):
        i = int(qwho[ROOT_W]) if step % 3 == 0 else int(rng.integers(n))
        key[i] = np.inf if rng.random() < 0.05 else float(rng.integers(0, 20))
        queue_update(qtime, qwho, key, i)
        who, t = _argmin_first(key)
        assert qtime[ROOT_T] == t
        if np.isfinite(t):
            assert qwho[ROOT_W] == who


@pytest.mark.parametrize("n", [5, 64, 777])
def test_tree_is_a_function_of_the_keys(n):
    """Incremental updates leave exactly the tree a rebuild gives (what makes it safe not to
    store the queue in checkpoints)."""
    rng = np.random.default_rng(7)
    key = rng.random(n)
    qtime, qwho = new_queue(n)
    queue_build(qtime, qwho, key)
    for _ in range(2000):
        i = int(rng.integers(n))
        key[i] = float(rng.integers(0, 5)) if rng.random() < 0.5 else rng.random()
        queue_update(qtime, qwho, key, i)
    t2, w2 = new_queue(n)
    queue_build(t2, w2, key)
    # the int64 view holds every bit of every node, times included
    assert np.array_equal(qwho, w2)


@pytest.mark.parametrize("n", [1, 2, 9, 100, 777])
def test_root_update_leaves_the_tree_a_rebuild_gives(n):
    """The event loop's update of the disk just processed (``queue_update_root``: no early
    stop), mixed with the ordinary update of other disks, with ties and infinite times: after
    every step the tree equals a rebuild from the keys, node for node."""
    rng = np.random.default_rng(n + 1)
    key = rng.integers(0, 20, n).astype(float)
    qtime, qwho = new_queue(n)
    queue_build(qtime, qwho, key)
    t2, w2 = new_queue(n)
    for step in range(1500):
        if step % 2 == 0:
            i = int(qwho[ROOT_W])  # the root moves later, as a processed event does
            key[i] = np.inf if rng.random() < 0.05 else key[i] + float(rng.integers(0, 6))
            queue_update_root(qtime, qwho, key, i)
        else:
            i = int(rng.integers(n))
            key[i] = float(rng.integers(0, 20))
            queue_update(qtime, qwho, key, i)
        queue_build(t2, w2, key)
        assert np.array_equal(qwho, w2)


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 16, 17, 1000, 4097])
def test_layout_is_aligned_and_within_the_memory_estimate(n):
    """Each node's four children fill one 64-byte line (the point of the layout), and the
    buffer stays within what the feasibility check budgets (api/feasibility.py)."""
    from granulargas.api.feasibility import QUEUE_BYTES_PER_DISK

    qtime, qwho = new_queue(n)
    assert qwho.ctypes.data % 64 == 0
    assert np.shares_memory(qtime, qwho)
    assert qwho.nbytes <= QUEUE_BYTES_PER_DISK * n + 48
