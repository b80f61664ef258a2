"""Statistics of one curve (one run): exponents, kurtosis, a2, q, with jackknife errors.

Each figure run carries ``batches`` per-batch histograms on identical edges (see
:mod:`granulargas.figures.common`). The jackknife estimate of a quantity ``f`` is computed from
the ``B`` leave-one-batch-out histograms ``H - H_b``:
``var = (B - 1) / B * sum_b (f_b - mean f)^2``. Unlike the Poisson errors of the analysis layer
it includes the correlations between samples (consecutive frames, and the slow collective
fluctuations of the gas), as long as a batch is much longer than the correlation time. Both are
reported: ``*_err`` is the jackknife error, ``*_err_poisson`` the analysis layer's own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from granulargas.analysis import ApparentExponents, VelocityDistribution, fit_exponent
from granulargas.api.histogram import VelocityHistogram

_NAN = float("nan")

#: Minimum pooled count of a bin in every distribution the figures analyse (the analysis
#: layer's default).
MIN_COUNT = 10


class JackknifeDistribution(VelocityDistribution):
    """A :class:`VelocityDistribution` whose point errors are jackknife errors.

    ``log_p_tilde_err`` and ``loglog_err`` return the jackknife standard errors over the
    leave-one-batch-out histograms (NaN where any of them has no valid value), so that
    :func:`granulargas.analysis.collapse_measure` compares curves in units of their real
    statistical errors. Everything else (including the covariances used by exponent fits) is
    the parent's.
    """

    def set_jackknife(self, log_p_tilde_err: np.ndarray, loglog_err: np.ndarray) -> None:
        self._jk = (np.asarray(log_p_tilde_err, float), np.asarray(loglog_err, float))

    @property
    def log_p_tilde_err(self) -> np.ndarray:
        jk = getattr(self, "_jk", None)
        return super().log_p_tilde_err if jk is None else jk[0].copy()

    @property
    def loglog_err(self) -> np.ndarray:
        jk = getattr(self, "_jk", None)
        return super().loglog_err if jk is None else jk[1].copy()

    @property
    def log_p_tilde_err_poisson(self) -> np.ndarray:
        return super().log_p_tilde_err


def _jk_error(values: np.ndarray) -> float:
    values = np.asarray(values, dtype=float)
    b = values.size
    if b < 2 or not np.all(np.isfinite(values)):
        return _NAN
    return float(math.sqrt((b - 1) / b * np.sum((values - values.mean()) ** 2)))


def _jk_error_points(values: np.ndarray) -> np.ndarray:
    """Per-column jackknife error of a (B, F) array; NaN where any row is NaN."""
    b = values.shape[0]
    if b < 2:
        return np.full(values.shape[1], _NAN)
    mean = values.mean(axis=0)
    return np.sqrt((b - 1) / b * np.sum((values - mean) ** 2, axis=0))


def leave_one_out(result) -> list[VelocityHistogram]:
    """The leave-one-batch-out histograms of a figure run (empty list without batches)."""
    s = result.series
    if "batch_counts" not in s or result.histogram is None:
        return []
    h = result.histogram
    counts, moments = np.asarray(s["batch_counts"]), np.asarray(s["batch_moments"])
    frames = np.asarray(s["batch_frames"])
    if counts.shape[0] < 2:
        return []
    return [
        VelocityHistogram(
            h.counts - counts[b], h.lo, h.width, h.moments - moments[b], int(h.frames - frames[b])
        )
        for b in range(counts.shape[0])
    ]


def _q_of(collisions, heatings) -> float:
    return 0.5 * heatings / collisions if collisions > 0 else _NAN


@dataclass
class CurveStats:
    """Numbers of one curve with jackknife (``*_err``) and Poisson (``*_err_poisson``) errors.

    Attributes
    ----------
    dist : JackknifeDistribution
        The distribution of the whole run.
    values : dict
        ``alpha1``, ``alpha2``, ``kurtosis``, ``a2``, ``q``, ``samples``, ... and their errors.
    """

    dist: JackknifeDistribution
    values: dict = field(default_factory=dict)

    def __getitem__(self, key):
        return self.values[key]

    def get(self, key, default=None):
        return self.values.get(key, default)


def _exponents(dist) -> tuple[float, float, float, float, float]:
    ae = ApparentExponents().compute(dist)
    return ae.alpha1, ae.alpha2, ae.fit1.alpha_err, ae.fit2.alpha_err, ae.fit2.c_hi


def curve_stats(result, extra_fits: dict | None = None) -> CurveStats:
    """Exponents, moments and q of one run, with jackknife errors over its batches.

    Parameters
    ----------
    result : Result
        A figure run (EDMD or mean field) with ``batch_*`` series; without them only the
        Poisson errors are given.
    extra_fits : dict, optional
        ``name -> (c_min, c_max)``: additional free-exponent fits reported as ``alpha_<name>``.

    Returns
    -------
    CurveStats
    """
    extra_fits = extra_fits or {}
    dist = JackknifeDistribution(MIN_COUNT).compute(result.histogram)
    h = result.histogram
    a1, a2_, e1, e2, c_hi = _exponents(dist)
    v = {
        "samples": h.samples,
        "alpha1": a1,
        "alpha1_err_poisson": e1,
        "alpha2": a2_,
        "alpha2_err_poisson": e2,
        "alpha2_c_max": c_hi,
        "kurtosis": h.kurtosis,
        "a2": h.a2,
        "sigma_x": h.sigma_x,
        "temperature": h.temperature,
        "q": float(result.scalars.get("q", _NAN)),
    }
    extra = {name: fit_exponent(dist, lo, hi) for name, (lo, hi) in extra_fits.items()}
    for name, fit in extra.items():
        v[f"alpha_{name}"] = fit.alpha
        v[f"alpha_{name}_err_poisson"] = fit.alpha_err
    loo = leave_one_out(result)
    if loo:
        rows: dict[str, list[float]] = {k: [] for k in ("alpha1", "alpha2", "kurtosis", "a2", "q")}
        rows.update({f"alpha_{name}": [] for name in extra})
        u_rows, y_rows = [], []
        s = result.series
        coll, heat = np.asarray(s["batch_collisions"]), np.asarray(s["batch_heatings"])
        for b, hb in enumerate(loo):
            db = VelocityDistribution(MIN_COUNT).compute(hb)
            x1, x2, _, _, _ = _exponents(db)
            rows["alpha1"].append(x1)
            rows["alpha2"].append(x2)
            rows["kurtosis"].append(hb.kurtosis)
            rows["a2"].append(hb.a2)
            rows["q"].append(_q_of(coll.sum() - coll[b], heat.sum() - heat[b]))
            for name, (lo, hi) in extra_fits.items():
                rows[f"alpha_{name}"].append(fit_exponent(db, lo, hi).alpha)
            u_rows.append(db.log_p_tilde)
            y_rows.append(db.loglog)
        for key, vals in rows.items():
            v[f"{key}_err"] = _jk_error(np.array(vals))
        if result.kind == "meanfield" or "heatings_sampled" not in result.scalars:
            v["q"] = _q_of(coll.sum(), heat.sum())
        dist.set_jackknife(_jk_error_points(np.array(u_rows)), _jk_error_points(np.array(y_rows)))
        v["batches"] = len(loo)
        # How much the correlations inflate the variance over independent samples: the
        # jackknife over the Poisson variance of ln P~, median over 0.5 <= |c| <= 2.5.
        sel = (dist.c_abs >= 0.5) & (dist.c_abs <= 2.5)
        ratio = (dist.log_p_tilde_err[sel] / dist.log_p_tilde_err_poisson[sel]) ** 2
        ratio = ratio[np.isfinite(ratio)]
        v["inefficiency"] = float(np.median(ratio)) if ratio.size else _NAN
    else:
        for key in ("alpha1", "alpha2"):
            v[f"{key}_err"] = v[f"{key}_err_poisson"]
        for key in ("kurtosis", "a2", "q"):
            v[f"{key}_err"] = _NAN
        for name in extra:
            v[f"alpha_{name}_err"] = v[f"alpha_{name}_err_poisson"]
    return CurveStats(dist, {k: _plain(x) for k, x in v.items()})


def _plain(x):
    if isinstance(x, np.generic):
        return x.item()
    return x


def normal_quantile(p: float) -> float:
    """Standard normal quantile (stdlib; no SciPy needed)."""
    from statistics import NormalDist

    return NormalDist().inv_cdf(p)


def max_z_threshold(npoints: int, level: float = 0.01) -> float:
    """|z| that the largest of ``npoints`` independent normal deviates exceeds with prob. ``level``.

    Bonferroni: ``Phi^-1(1 - level / (2 npoints))``; conservative for correlated points.
    """
    npoints = max(int(npoints), 1)
    return normal_quantile(1.0 - level / (2.0 * npoints))
