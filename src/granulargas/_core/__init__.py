"""Compiled core of granulargas: Numba kernels over plain NumPy arrays.

Nothing in this sub-package knows about files, plots or parameter objects. Every function takes
arrays and scalars, writes into preallocated arrays, and raises (or returns a status code) when a
capacity would be exceeded.

The kernels of the event loop and every non-inline function they call are compiled without
reference counting (``_nrt=False``): they allocate nothing, and with it each call of a function
that takes arrays pays an atomic increment and decrement per array (a prediction, taking six
arrays, spent about a third of its time on them). Functions that allocate (placement, tables
built once) keep it.
"""

from pathlib import Path as _Path

from granulargas._core import kernel_cache as _kernel_cache
from granulargas._core import rng as _rng

# Before any kernel loads its cache (Numba reads it at a kernel's first call): a kernel cached
# with helpers of another file that has changed since would run stale (see kernel_cache). Every
# kernel of this folder caches into the same place as rng's. The stamp holds Numba's settings
# that change the compiled code too (debug information, bounds checks, optimisation level).
_kernel_cache.drop_if_stale(
    _Path(_rng.fill_uniform.stats.cache_path),
    _kernel_cache.package_stamp(_Path(__file__).parent),
)
