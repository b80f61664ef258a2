"""Settings shared by the whole suite."""

import os

# One Numba thread per process keeps the suite predictable on small CI machines.
os.environ.setdefault("NUMBA_NUM_THREADS", "1")
