"""Shared fixtures: small systems and engines built from explicit states."""

import os

import numpy as np
import pytest

# One Numba thread per process keeps the suite predictable on small CI machines.
os.environ.setdefault("NUMBA_NUM_THREADS", "1")


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
