"""Analysis of velocity data: distributions, apparent exponents, power laws, summaries.

Everything here works on data (a :class:`~granulargas.api.result.Result`, a
:class:`~granulargas.api.histogram.VelocityHistogram`, or plain arrays of velocities), never on
a running simulation. Analysis objects follow freud's pattern: construct with the analysis
parameters, call ``.compute(data)`` (repeated calls accumulate), read results as properties,
draw with ``.plot(ax=None)``.
"""

from granulargas.analysis.distribution import VelocityDistribution, as_distribution
from granulargas.analysis.exponents import (
    ALPHA1_RANGE,
    ALPHA2_RANGE,
    RM_ALPHA,
    RM_RANGE,
    ApparentExponents,
    ExponentFit,
    LocalSlope,
    RouyerMenonFit,
    fit_exponent,
    fit_rouyer_menon,
    local_slope,
)
from granulargas.analysis.scaling import (
    CollapseMeasure,
    PowerLawFit,
    collapse_measure,
    fit_power_law,
)
from granulargas.analysis.summary import EXPONENT_KEYS, summarize

__all__ = [
    "ALPHA1_RANGE",
    "ALPHA2_RANGE",
    "EXPONENT_KEYS",
    "RM_ALPHA",
    "RM_RANGE",
    "ApparentExponents",
    "CollapseMeasure",
    "ExponentFit",
    "LocalSlope",
    "PowerLawFit",
    "RouyerMenonFit",
    "VelocityDistribution",
    "as_distribution",
    "collapse_measure",
    "fit_exponent",
    "fit_power_law",
    "fit_rouyer_menon",
    "local_slope",
    "summarize",
]
