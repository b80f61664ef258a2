"""Compiled core of granulargas: Numba kernels over plain NumPy arrays.

Nothing in this sub-package knows about files, plots or parameter objects. Every function takes
arrays and scalars, writes into preallocated arrays, and raises (or returns a status code) when a
capacity would be exceeded.
"""
