"""One flat dict of the numbers a user quotes for a run, exponent fits included."""

from __future__ import annotations

import math

import numpy as np

from granulargas.analysis.distribution import VelocityDistribution
from granulargas.analysis.exponents import ALPHA1_RANGE, ALPHA2_RANGE, ApparentExponents
from granulargas.api.result import Result
from granulargas.errors import ParameterError

__all__ = ["EXPONENT_KEYS", "summarize"]

EXPONENT_KEYS = (
    "alpha1",
    "alpha1_err",
    "alpha1_chi2_dof",
    "alpha1_c_min",
    "alpha1_c_max",
    "alpha2",
    "alpha2_err",
    "alpha2_chi2_dof",
    "alpha2_c_min",
    "alpha2_c_max",
    "c_crossover",
    "c_crossover_err",
    "alpha_errors",
)


def summarize(
    result,
    alpha1_range=ALPHA1_RANGE,
    alpha2_range=ALPHA2_RANGE,
    *,
    min_count: int = 10,
    p0_shape: float = 2.0,
) -> dict:
    """``result.summary()`` plus the apparent exponents of its velocity distribution.

    Parameters
    ----------
    result : Result, VelocityHistogram, or VelocityDistribution
        For a :class:`Result` the summary starts from ``result.summary()``; for the others it
        holds only the exponent keys.
    alpha1_range, alpha2_range : (float, float or None), optional
        Fit ranges in ``|c|``, as for :class:`ApparentExponents` (defaults (0.5, 1.5) and
        (2.0, None), the latter running to the last bin with ``min_count`` counts).
    min_count : int, optional
        Fewest pooled counts for a bin to enter the fits.
    p0_shape : float, optional
        Shape of the central fit for ``P(0)``, see :class:`VelocityDistribution`.
        ``min_count`` and ``p0_shape`` are ignored when ``result`` already is a distribution.

    Returns
    -------
    dict
        JSON-serialisable, flat. Added keys (``EXPONENT_KEYS``): ``alpha1``, ``alpha1_err``,
        ``alpha1_chi2_dof``, ``alpha2``, ``alpha2_err``, ``alpha2_chi2_dof``,
        ``c_crossover``, ``c_crossover_err``, and the ranges actually fitted
        ``alpha1_c_min``, ``alpha1_c_max``, ``alpha2_c_min``, ``alpha2_c_max`` (the ``|c|`` of
        the first and last points used; the requested ones when a fit failed, with ``None``
        for an open upper end). Anything that cannot be measured (no histogram, too few
        counts) is NaN rather than an exception.
    """
    out = dict(result.summary()) if isinstance(result, Result) else {}
    ae = ApparentExponents(alpha1_range, alpha2_range)
    try:
        if isinstance(result, Result):
            if result.histogram is None:
                raise ParameterError("no histogram")
            data = result.histogram
        else:
            data = result
        if not isinstance(data, VelocityDistribution):
            dist = VelocityDistribution(min_count, p0_shape=p0_shape).compute(data)
        else:
            dist = data
        ae.compute(dist)
    except (ValueError, np.linalg.LinAlgError):
        pass  # the NaN fits ApparentExponents starts with stand
    for tag, fit in (("alpha1", ae.fit1), ("alpha2", ae.fit2)):
        out[tag] = fit.alpha
        out[f"{tag}_err"] = fit.alpha_err
        out[f"{tag}_chi2_dof"] = fit.chi2_dof
        lo, hi = (fit.c_lo, fit.c_hi) if fit.ok else (fit.c_min, fit.c_max)
        out[f"{tag}_c_min"] = lo
        out[f"{tag}_c_max"] = None if math.isinf(hi) else hi
    out["c_crossover"] = ae.c_crossover
    out["c_crossover_err"] = ae.c_crossover_err
    # The errors above propagate counting (Poisson) errors only. Successive samples of one run
    # are correlated, so the true errors are larger (2-8x for the paper's systems; the figures
    # use jackknife errors over blocks of the run instead). Say so in the output itself.
    out["alpha_errors"] = "poisson (counting only; underestimates correlated samples)"
    return {k: (v.item() if isinstance(v, np.generic) else v) for k, v in out.items()}
