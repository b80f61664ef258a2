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
