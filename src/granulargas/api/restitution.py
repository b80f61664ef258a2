"""Viscoelastic restitution, eps(delta g_n^(1/5)), for users and for the kernels.

The kernels read eps from a Chebyshev table (:mod:`granulargas._core.restitution`, which
documents the contact ODE, its normalisation, the end-of-contact condition and the error bound);
this module builds that table once per process and evaluates it on arrays.
"""

from __future__ import annotations

import functools

import numpy as np

from granulargas._core import restitution as _r
from granulargas.errors import ParameterError

#: Schwager & Pöschel (PRE 57, 650 (1998)): eps = 1 - C1 x + C2 x^2 - ..., x = delta g_n^(1/5).
C1 = _r.C1
C2 = _r.C2


@functools.lru_cache(maxsize=1)
def _table() -> np.ndarray:
    tab = _r.build_table()
    tab.flags.writeable = False
    return tab


def viscoelastic_table() -> np.ndarray:
    """The kernels' eps table, (TABLE_LEN,) float64, built on first use (about 1 s), read-only."""
    return _table()


def viscoelastic_restitution(g_n, delta: float) -> np.ndarray:
    """Normal restitution of viscoelastic disks at normal approach speeds ``g_n``.

    Parameters
    ----------
    g_n : float or ndarray
        Normal approach speed(s), >= 0.
    delta : float
        Dissipative constant, >= 0 (velocity^(-1/5)).

    Returns
    -------
    ndarray
        eps(delta g_n^(1/5)) (Brilliantov et al., PRE 53, 5382 (1996)), in [0, 1]; from the same
        table as the kernels, within ``TABLE_ERROR_BOUND`` (1e-12) of the contact ODE.
    """
    g = np.atleast_1d(np.asarray(g_n, dtype=np.float64))
    if not delta >= 0.0:
        raise ParameterError(f"delta must be >= 0, got {delta}")
    if np.any(~(g >= 0.0)):
        raise ParameterError("g_n must be >= 0 (a normal approach speed)")
    if delta == 0.0:  # elastic (and 0 * inf would be NaN)
        return np.ones_like(g)
    x = delta * g**0.2
    return _r.eps_table_many(x.ravel(), _table(), _r.XMAX, _r.K, _r.D).reshape(g.shape)


__all__ = ["C1", "C2", "viscoelastic_restitution", "viscoelastic_table"]
