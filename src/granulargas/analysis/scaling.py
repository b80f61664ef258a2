"""Power laws (q against N phi) and the collapse of distributions with the same q.

The paper's mean-field argument gives ``q ~ (N phi)^(-1/2)`` (Fig. 4 inset); :func:`fit_power_law`
measures the exponent with its error. Fig. 4 claims that distributions with the same q but
different N and phi fall on top of each other; :func:`collapse_measure` turns "on top of each
other" into a number in units of the statistical error.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from granulargas.analysis.distribution import as_distribution
from granulargas.errors import ParameterError

__all__ = ["CollapseMeasure", "PowerLawFit", "collapse_measure", "fit_power_law"]

_NAN = float("nan")


@dataclass(frozen=True, eq=False)
class PowerLawFit:
    """``y = prefactor * x^exponent`` fitted in log-log coordinates.

    Attributes
    ----------
    exponent, exponent_err : float
    prefactor, prefactor_err : float
    log_prefactor : float
        ``ln(prefactor)``.
    cov : (2, 2) ndarray
        Covariance of ``(ln prefactor, exponent)``.
    chi2 : float
        Weighted residual sum of squares (with ``y_err``) or plain residual sum of squares of
        ``ln y`` (without).
    dof : int
        ``npoints - 2``.
    npoints : int
    scatter_estimated : bool
        True when the errors come from the residual scatter (``y_err`` not given).
    """

    exponent: float
    exponent_err: float
    prefactor: float
    prefactor_err: float
    log_prefactor: float
    cov: np.ndarray
    chi2: float
    dof: int
    npoints: int
    scatter_estimated: bool

    @property
    def ok(self) -> bool:
        """True when the fit could be made."""
        return bool(np.isfinite(self.exponent))

    def __call__(self, x) -> np.ndarray:
        """The fitted power law at ``x`` (array_like, shape (M,)) -> (M,) ndarray."""
        return self.prefactor * np.asarray(x, dtype=np.float64) ** self.exponent


def fit_power_law(x, y, y_err=None) -> PowerLawFit:
    """Weighted least-squares fit of ``ln y = ln A + k ln x``.

    Parameters
    ----------
    x, y : array_like, shape (M,)
        Positive data. Points where either is NaN (or ``y_err`` is NaN) are left out.
    y_err : array_like, shape (M,), optional
        Standard errors of ``y``; they become ``y_err / y`` on ``ln y`` (valid for relative
        errors well below 1) and are taken as absolute: the covariance is ``(X^T W X)^-1``
        and is not rescaled by ``chi2 / dof``, so ``chi2`` tests them. Without ``y_err`` all
        points get the same weight and the variance of ``ln y`` is estimated from the
        residuals, ``s^2 = RSS / (M - 2)``.

    Returns
    -------
    PowerLawFit
        All NaN if fewer than 2 points with ``y_err`` (3 without) remain.

    Raises
    ------
    ValueError
        If shapes differ, or a non-NaN x, y or y_err is not positive.

    Notes
    -----
    Without ``y_err`` the interval ``exponent +- t * exponent_err`` should use Student's t with
    ``M - 2`` degrees of freedom; for few points the normal 95 % factor 1.96 undercovers.
    """
    x = np.asarray(x, dtype=np.float64).ravel()
    y = np.asarray(y, dtype=np.float64).ravel()
    if x.shape != y.shape:
        raise ParameterError(f"x and y must have the same length, got {x.size} and {y.size}")
    keep = ~(np.isnan(x) | np.isnan(y))
    if y_err is not None:
        e = np.asarray(y_err, dtype=np.float64).ravel()
        if e.shape != y.shape:
            raise ParameterError(f"y_err must have the length of y ({y.size}), got {e.size}")
        keep &= ~np.isnan(e)
        if np.any(e[keep] <= 0) or not np.all(np.isfinite(e[keep])):
            raise ParameterError("y_err must be positive and finite")
    if np.any(x[keep] <= 0) or np.any(y[keep] <= 0):
        raise ParameterError("x and y must be positive for a log-log fit")
    if not (np.all(np.isfinite(x[keep])) and np.all(np.isfinite(y[keep]))):
        raise ParameterError("x and y must be finite")
    m = int(keep.sum())
    need = 3 if y_err is None else 2
    failed = PowerLawFit(
        _NAN, _NAN, _NAN, _NAN, _NAN, np.full((2, 2), _NAN), _NAN, max(m - 2, 0), m, y_err is None
    )
    lx, ly = np.log(x[keep]), np.log(y[keep])
    if m < need or np.ptp(lx) == 0:
        return failed
    w = np.ones(m) if y_err is None else (y[keep] / e[keep]) ** 2
    design = np.column_stack([np.ones(m), lx])
    cov = np.linalg.inv(design.T @ (design * w[:, None]))
    theta = cov @ (design.T @ (w * ly))
    r = ly - design @ theta
    chi2 = float(np.sum(w * r * r))
    if y_err is None:
        cov = cov * (chi2 / (m - 2))
    la, k = float(theta[0]), float(theta[1])
    a = float(np.exp(la))
    return PowerLawFit(
        exponent=k,
        exponent_err=float(np.sqrt(cov[1, 1])),
        prefactor=a,
        prefactor_err=a * float(np.sqrt(cov[0, 0])),
        log_prefactor=la,
        cov=cov,
        chi2=chi2,
        dof=m - 2,
        npoints=m,
        scatter_estimated=y_err is None,
    )


@dataclass(frozen=True)
class CollapseMeasure:
    """How far apart a set of distributions are, in units of their statistical errors.

    Attributes
    ----------
    max_significance : float
        Largest ``|y_i - y_j| / sqrt(err_i^2 + err_j^2)`` over all pairs and compared points.
        For data that do collapse this is the maximum of ``npoints`` roughly normal deviates:
        about 2 to 3.5 for 10 to 100 points. NaN if nothing could be compared.
    max_difference : float
        Largest raw ``|y_i - y_j|`` over the same points.
    c_at_max : float
        ``|c|`` where ``max_significance`` occurs.
    chi2 : float
        Sum of the squared significances.
    npoints : int
        Number of compared (pair, point) combinations. ``chi2 / npoints`` near 1 means
        collapse; it is only a rough guide, since the points of one pair share the
        ``P(0)`` error (see Notes of :func:`collapse_measure`).
    quantity : str
        ``"log_p_tilde"`` or ``"loglog"``.
    c_range : (float, float)
    """

    max_significance: float
    max_difference: float
    c_at_max: float
    chi2: float
    npoints: int
    quantity: str
    c_range: tuple


def collapse_measure(
    dists, c_range=(0.5, 3.0), quantity: str = "log_p_tilde", **dist_kwargs
) -> CollapseMeasure:
    """Largest pairwise difference between distributions over a range of ``|c|``.

    Parameters
    ----------
    dists : sequence of VelocityDistribution (or anything it accepts)
        At least two distributions.
    c_range : (float, float), optional
        ``|c|`` range compared. The default (0.5, 3) avoids c < 0.5, where ``-ln(-ln P~)``
        is dominated by the ``P(0)`` estimate, and stays where runs of ~10^5 samples still have
        many counts per bin.
    quantity : {"log_p_tilde", "loglog"}, optional
        Compare ``ln P~`` (default; defined even where ``P~`` is close to 1) or
        ``-ln(-ln P~)`` (the quantity on the paper's plots).
    **dist_kwargs
        Parameters of :class:`VelocityDistribution` for entries that are not one already.

    Returns
    -------
    CollapseMeasure

    Notes
    -----
    The bins of different runs sit at different ``c = v / sigma`` because each run has its own
    ``sigma``. Each pair is compared at the folded points of the first member inside
    ``c_range``; the second member is linearly interpolated in ``ln |c|`` between its two
    neighbouring valid points, and so is its variance. Interpolating the variance rather than
    combining the two neighbours' errors overstates the interpolated error a little (by up to
    ``sqrt(2)`` midway), which makes the measure slightly conservative. The errors include each
    distribution's ``P(0)`` uncertainty, which is common to all its points, so differences at
    different ``c`` of one pair are not fully independent.
    """
    if quantity not in ("log_p_tilde", "loglog"):
        raise ParameterError(f"quantity must be 'log_p_tilde' or 'loglog', got {quantity!r}")
    lo, hi = c_range
    if not (0 <= lo < hi):
        raise ParameterError(f"c_range must be (lo, hi) with 0 <= lo < hi, got {c_range!r}")
    ds = [as_distribution(d, **dist_kwargs) for d in dists]
    if len(ds) < 2:
        raise ParameterError("dists: need at least two distributions")
    series = []
    for d in ds:
        if quantity == "loglog":
            y, e = d.loglog, d.loglog_err
        else:
            y, e = d.log_p_tilde, d.log_p_tilde_err
        ok = np.isfinite(y) & np.isfinite(e)
        series.append((d.log_c[ok], y[ok], e[ok] ** 2))

    best_z, best_c = -np.inf, _NAN
    max_diff, chi2, npts = _NAN, 0.0, 0
    for i in range(len(ds)):
        xi, yi, vi = series[i]
        inside = (xi >= np.log(lo) if lo > 0 else np.ones(xi.size, bool)) & (xi <= np.log(hi))
        xi, yi, vi = xi[inside], yi[inside], vi[inside]
        for j in range(i + 1, len(ds)):
            xj, yj, vj = series[j]
            if xj.size < 2 or xi.size == 0:
                continue
            cover = (xi >= xj[0]) & (xi <= xj[-1])
            if not cover.any():
                continue
            yj_i = np.interp(xi[cover], xj, yj)
            vj_i = np.interp(xi[cover], xj, vj)
            diff = yi[cover] - yj_i
            z = np.abs(diff) / np.sqrt(vi[cover] + vj_i)
            k = int(np.argmax(z))
            if z[k] > best_z:
                best_z, best_c = float(z[k]), float(np.exp(xi[cover][k]))
            md = float(np.max(np.abs(diff)))
            max_diff = md if not np.isfinite(max_diff) else max(max_diff, md)
            chi2 += float(np.sum(z * z))
            npts += int(z.size)
    if npts == 0:
        return CollapseMeasure(_NAN, _NAN, _NAN, _NAN, 0, quantity, (float(lo), float(hi)))
    return CollapseMeasure(best_z, max_diff, best_c, chi2, npts, quantity, (float(lo), float(hi)))
