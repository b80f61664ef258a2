"""Apparent exponents of stretched-exponential velocity distributions.

For ``P(c) = C exp(-beta |c|^alpha)`` the plot of ``y = -ln(-ln P~)`` against ``x = ln |c|`` is a
straight line ``y = -ln beta - alpha x``. Every fit here is a generalised least-squares (GLS) fit
of that line with the full covariance of the points from
:attr:`VelocityDistribution.loglog_cov` (the shared ``P(0)`` makes neighbouring points
correlated, and it dominates the error below c ~ 1), so the quoted errors are statistical
errors of the exponent over the chosen range. A ``chi2 / dof`` well above 1 says that the
distribution is not a single stretched exponential over that range (the exponent is then an
*apparent* one and its error does not cover the curvature).

Known small bias: points enter a fit only with at least ``min_count`` counts, and their weights
come from the observed counts, so sparse tail bins that fluctuate up count more. For 2 x 10^5
Gaussian samples (200 repetitions) this pulls ``alpha2`` low by 0.30 standard errors at
``min_count=10``, 0.21 at 30 and 0.04 at 100; raise ``min_count`` when the tail error matters.
The pulls of ``alpha1``, of the intercepts and of ``P(0)`` have mean ~0 and width ~1 there.

Defaults (all settable):

* ``alpha1`` over ``0.5 <= |c| <= 1.5``. Below 0.5, ``-ln P~ < 0.13`` and the points are
  dominated by the ``P(0)`` uncertainty and by bin-width curvature; 1.5 stays below the crossover,
  which the paper's Fig. 2 shows at ``ln c`` of about 0.5 to 1 (c of 1.6 to 2.7).
* ``alpha2`` from ``|c| = 2`` (the "2 sigma" where the paper's tails depart from Gaussian) to the
  largest ``|c|`` whose pooled bin still holds ``min_count`` samples.
* The Rouyer-Menon form ``C exp(-beta |c|^1.52)`` fitted over ``|c| <= 2.5``. Rouyer and Menon
  fitted their distributions out to ``|c|`` of about 5; the paper's Fig. 3 draws the line over
  half that range, which we read as ``|c| <= 2.5``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from granulargas.analysis.distribution import VelocityDistribution, as_distribution
from granulargas.errors import ParameterError

__all__ = [
    "ALPHA1_RANGE",
    "ALPHA2_RANGE",
    "RM_ALPHA",
    "RM_RANGE",
    "ApparentExponents",
    "ExponentFit",
    "LocalSlope",
    "RouyerMenonFit",
    "fit_exponent",
    "fit_rouyer_menon",
    "local_slope",
]

ALPHA1_RANGE = (0.5, 1.5)
ALPHA2_RANGE = (2.0, None)
RM_ALPHA = 1.52
RM_RANGE = 2.5

_NAN = float("nan")


@dataclass(frozen=True, eq=False)
class ExponentFit:
    """A straight-line fit ``-ln(-ln P~) = -ln beta - alpha ln|c|`` over a range of ``|c|``.

    Attributes
    ----------
    alpha, alpha_err : float
        Apparent exponent and its standard error.
    beta, beta_err : float
        ``beta = exp(-intercept)`` and its standard error.
    intercept, intercept_err : float
        ``-ln beta`` and its standard error.
    cov : (2, 2) ndarray
        Covariance of ``(intercept, alpha)``.
    chi2 : float
        Generalised chi-square of the residuals.
    dof : int
        ``npoints - 2``.
    npoints : int
        Number of folded points used.
    c_min, c_max : float
        Requested range (``c_max`` may be inf: "as far as there are counts").
    c_lo, c_hi : float
        ``|c|`` of the first and last point actually used.
    """

    alpha: float
    alpha_err: float
    beta: float
    beta_err: float
    intercept: float
    intercept_err: float
    cov: np.ndarray
    chi2: float
    dof: int
    npoints: int
    c_min: float
    c_max: float
    c_lo: float
    c_hi: float
    _index: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64), repr=False)
    _gain: np.ndarray = field(default_factory=lambda: np.zeros((2, 0)), repr=False)

    @property
    def ok(self) -> bool:
        """True when the fit could be made."""
        return bool(np.isfinite(self.alpha))

    @property
    def chi2_dof(self) -> float:
        """``chi2 / dof`` (NaN for dof = 0)."""
        return self.chi2 / self.dof if self.dof > 0 else _NAN

    def line(self, c) -> np.ndarray:
        """The fitted ``-ln(-ln P~)`` at ``|c|``.

        Parameters
        ----------
        c : array_like, shape (M,)

        Returns
        -------
        (M,) ndarray
        """
        return self.intercept - self.alpha * np.log(np.abs(np.asarray(c, dtype=np.float64)))

    @classmethod
    def _failed(cls, c_min: float, c_max: float, npoints: int = 0) -> ExponentFit:
        return cls(
            _NAN,
            _NAN,
            _NAN,
            _NAN,
            _NAN,
            _NAN,
            np.full((2, 2), _NAN),
            _NAN,
            0,
            npoints,
            c_min,
            c_max,
            _NAN,
            _NAN,
        )


def _gls(x: np.ndarray, y: np.ndarray, cov: np.ndarray):
    """GLS of y = a + b x; returns (theta (2,), cov_theta (2, 2), gain (2, M), chi2)."""
    design = np.column_stack([np.ones_like(x), x])
    chol = np.linalg.cholesky(cov)
    wx = np.linalg.solve(chol, design)
    wy = np.linalg.solve(chol, y)
    cov_theta = np.linalg.inv(wx.T @ wx)
    # gain G with theta = G y, needed for covariances between fits on the same data
    gain = cov_theta @ np.linalg.solve(chol.T, wx).T
    theta = gain @ y
    r = wy - wx @ theta
    return theta, cov_theta, gain, float(r @ r)


def _fit_on(dist: VelocityDistribution, c_min: float, c_max: float, min_points: int) -> ExponentFit:
    c_abs, y = dist.c_abs, dist.loglog
    sel = np.flatnonzero(np.isfinite(y) & (c_abs >= c_min) & (c_abs <= c_max))
    if sel.size < max(min_points, 2):
        return ExponentFit._failed(c_min, c_max, int(sel.size))
    x = np.log(c_abs[sel])
    if np.ptp(x) <= 0:
        return ExponentFit._failed(c_min, c_max, int(sel.size))
    cov = dist.loglog_cov[np.ix_(sel, sel)]
    try:
        theta, ct, gain, chi2 = _gls(x, y[sel], cov)
    except np.linalg.LinAlgError:
        return ExponentFit._failed(c_min, c_max, int(sel.size))
    a, b = theta
    a_err, b_err = np.sqrt(np.diag(ct))
    # report (intercept, alpha) with alpha = -slope
    flip = np.array([[1.0, 0.0], [0.0, -1.0]])
    beta = float(np.exp(-a))
    return ExponentFit(
        alpha=float(-b),
        alpha_err=float(b_err),
        beta=beta,
        beta_err=beta * float(a_err),
        intercept=float(a),
        intercept_err=float(a_err),
        cov=flip @ ct @ flip,
        chi2=chi2,
        dof=int(sel.size - 2),
        npoints=int(sel.size),
        c_min=float(c_min),
        c_max=float(c_max),
        c_lo=float(c_abs[sel[0]]),
        c_hi=float(c_abs[sel[-1]]),
        _index=sel,
        _gain=gain,
    )


def fit_exponent(
    data, c_min: float, c_max: float | None = None, *, min_points: int = 3, **dist_kwargs
) -> ExponentFit:
    """Fit the apparent exponent over ``c_min <= |c| <= c_max``.

    Parameters
    ----------
    data : VelocityDistribution, VelocityHistogram, Result, or array_like
        The distribution, or anything :meth:`VelocityDistribution.compute` accepts.
    c_min : float
        Smallest ``|c|`` (bin centre) included.
    c_max : float, optional
        Largest ``|c|`` included; ``None`` means up to the last point with ``min_count``
        counts.
    min_points : int, optional
        Fewest points for a fit; with fewer the result is all NaN.
    **dist_kwargs
        Parameters of :class:`VelocityDistribution` when ``data`` is not one already.

    Returns
    -------
    ExponentFit
        NaN fields (``ok`` False) when there are too few points.
    """
    if c_max is None:
        c_max = np.inf
    if not (c_min >= 0 and c_max > c_min):
        raise ParameterError(f"need 0 <= c_min < c_max, got c_min={c_min!r}, c_max={c_max!r}")
    return _fit_on(as_distribution(data, **dist_kwargs), float(c_min), float(c_max), min_points)


@dataclass(frozen=True, eq=False)
class LocalSlope:
    """Local exponent ``alpha(c) = -d(-ln(-ln P~)) / d ln|c|``.

    Attributes
    ----------
    c : (M,) ndarray
        Geometric mean ``|c|`` of each window.
    alpha : (M,) ndarray
        Slope of the GLS line through the window, with the sign flipped.
    alpha_err : (M,) ndarray
        Its standard error. Neighbouring windows share points, so their errors are correlated.
    window : int
        Points per window.
    """

    c: np.ndarray
    alpha: np.ndarray
    alpha_err: np.ndarray
    window: int


def local_slope(data, window: int = 7, **dist_kwargs) -> LocalSlope:
    """Local exponent from GLS lines through sliding windows of consecutive valid points.

    Parameters
    ----------
    data : VelocityDistribution, VelocityHistogram, Result, or array_like
    window : int, optional
        Number of consecutive valid ``loglog`` points per window (at least 3). With the default
        bins (``dc = 0.1``) 7 points span 0.6 in ``|c|``, which resolves a crossover while
        keeping the error of each slope a few times that of a whole-range fit.
    **dist_kwargs
        Parameters of :class:`VelocityDistribution` when ``data`` is not one already.

    Returns
    -------
    LocalSlope
        Empty arrays when there are fewer valid points than ``window``.
    """
    if int(window) != window or window < 3:
        raise ParameterError(f"window must be an integer >= 3, got {window!r}")
    dist = as_distribution(data, **dist_kwargs)
    y = dist.loglog
    valid = np.flatnonzero(np.isfinite(y))
    x_all = dist.log_c
    cov_all = dist.loglog_cov
    cs, al, er = [], [], []
    for start in range(valid.size - window + 1):
        sel = valid[start : start + window]
        x = x_all[sel]
        try:
            theta, ct, _, _ = _gls(x, y[sel], cov_all[np.ix_(sel, sel)])
        except np.linalg.LinAlgError:
            continue
        cs.append(np.exp(x.mean()))
        al.append(-theta[1])
        er.append(np.sqrt(ct[1, 1]))
    return LocalSlope(np.asarray(cs), np.asarray(al), np.asarray(er), int(window))


class ApparentExponents:
    """Low- and high-velocity exponents alpha1, alpha2 and the crossover velocity.

    Parameters
    ----------
    alpha1_range : (float, float), optional
        ``(c_min, c_max)`` of the low-velocity fit; default (0.5, 1.5), see the module notes.
    alpha2_range : (float, float or None), optional
        ``(c_min, c_max)`` of the tail fit; ``c_max=None`` runs to the last point with
        ``min_count`` counts. Default (2.0, None).
    min_points : int, optional
        Fewest points per fit.
    **dist_kwargs
        Parameters of the :class:`VelocityDistribution` built when raw data are given
        (``min_count``, ``nbins``, ``p0_shape``, ...).

    Notes
    -----
    :meth:`compute` given a :class:`VelocityDistribution` analyses that distribution as it is;
    given anything else (histograms, Results, samples) it accumulates it into its own
    distribution, so repeated calls fit all data seen so far.

    The crossover ``c_x`` is where the two fitted lines meet,
    ``ln c_x = (a2 - a1) / (alpha2 - alpha1)`` with ``a = -ln beta``. Its error comes from the
    joint covariance of the two fits, which are correlated through ``P(0)``. When the two
    exponents agree within errors the crossover is ill-defined and its error is huge.
    """

    def __init__(
        self,
        alpha1_range=ALPHA1_RANGE,
        alpha2_range=ALPHA2_RANGE,
        *,
        min_points: int = 3,
        **dist_kwargs,
    ) -> None:
        self.alpha1_range = _check_range("alpha1_range", alpha1_range)
        self.alpha2_range = _check_range("alpha2_range", alpha2_range)
        self.min_points = int(min_points)
        self._dist_kwargs = dist_kwargs
        self._own = VelocityDistribution(**dist_kwargs)
        self._dist: VelocityDistribution | None = None
        self.fit1 = ExponentFit._failed(*self.alpha1_range)
        self.fit2 = ExponentFit._failed(*self.alpha2_range)
        self._cross = (_NAN, _NAN)

    def compute(self, data) -> ApparentExponents:
        """Fit both ranges to ``data`` (see Notes).

        Parameters
        ----------
        data : VelocityDistribution, VelocityHistogram, Result, or array_like

        Returns
        -------
        self : ApparentExponents
        """
        if isinstance(data, VelocityDistribution):
            dist = data
        else:
            dist = self._own.compute(data)
        self._dist = dist
        self.fit1 = _fit_on(dist, *self.alpha1_range, self.min_points)
        self.fit2 = _fit_on(dist, *self.alpha2_range, self.min_points)
        self._cross = _crossover(dist, self.fit1, self.fit2)
        return self

    @property
    def distribution(self) -> VelocityDistribution | None:
        """The distribution fitted last."""
        return self._dist

    @property
    def alpha1(self) -> float:
        """Low-velocity exponent."""
        return self.fit1.alpha

    @property
    def alpha1_err(self) -> float:
        """Standard error of ``alpha1``."""
        return self.fit1.alpha_err

    @property
    def alpha2(self) -> float:
        """High-velocity (tail) exponent."""
        return self.fit2.alpha

    @property
    def alpha2_err(self) -> float:
        """Standard error of ``alpha2``."""
        return self.fit2.alpha_err

    @property
    def c_crossover(self) -> float:
        """``|c|`` where the two fitted lines intersect (NaN if either fit failed)."""
        return self._cross[0]

    @property
    def c_crossover_err(self) -> float:
        """Standard error of ``c_crossover``."""
        return self._cross[1]

    def plot(self, ax=None, rouyer_menon: bool = False):
        """Plot ``-ln(-ln P~)`` with both fitted lines (over their ranges) and the crossover.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
        rouyer_menon : bool, optional
            Also draw the Rouyer-Menon ``alpha = 1.52`` fit (:func:`fit_rouyer_menon`).

        Returns
        -------
        ax : matplotlib.axes.Axes
        """
        if self._dist is None:
            raise ParameterError("nothing computed yet")
        ax = self._dist.plot(ax=ax, kind="loglog")
        for fit, name, style in ((self.fit1, r"\alpha_1", "r-"), (self.fit2, r"\alpha_2", "b-")):
            if fit.ok:
                x = np.log([fit.c_lo, fit.c_hi])
                ax.plot(
                    x,
                    fit.intercept - fit.alpha * x,
                    style,
                    lw=2,
                    label=rf"${name} = {fit.alpha:.3f} \pm {fit.alpha_err:.3f}$",
                )
        if np.isfinite(self.c_crossover) and self.c_crossover > 0:
            ax.axvline(np.log(self.c_crossover), color="0.5", ls=":", label=r"$c_\times$")
        if rouyer_menon:
            rm = fit_rouyer_menon(self._dist)
            if rm.ok:
                x, y = rm.loglog_line()
                ax.plot(x, y, "g--", label=r"Rouyer-Menon $\alpha=1.52$")
        ax.legend()
        return ax


def _check_range(name: str, rng) -> tuple[float, float]:
    lo, hi = rng
    hi = np.inf if hi is None else float(hi)
    if not (lo >= 0 and hi > lo):
        raise ParameterError(f"{name} must be (c_min, c_max) with 0 <= c_min < c_max, got {rng!r}")
    return float(lo), hi


def _crossover(dist: VelocityDistribution, f1: ExponentFit, f2: ExponentFit):
    if not (f1.ok and f2.ok) or f1.alpha == f2.alpha:
        return _NAN, _NAN
    d_slope = f2.alpha - f1.alpha
    x = (f2.intercept - f1.intercept) / d_slope
    cov = dist.loglog_cov
    c11 = f1.cov
    c22 = f2.cov
    flip = np.array([[1.0, 0.0], [0.0, -1.0]])
    c12 = flip @ f1._gain @ cov[np.ix_(f1._index, f2._index)] @ f2._gain.T @ flip
    joint = np.block([[c11, c12], [c12.T, c22]])
    # x = (a2 - a1) / (alpha2 - alpha1) in (a1, alpha1, a2, alpha2)
    grad = np.array([-1.0, x, 1.0, -x]) / d_slope
    var = float(grad @ joint @ grad)
    c_x = float(np.exp(x))
    return c_x, c_x * float(np.sqrt(max(var, 0.0)))


@dataclass(frozen=True)
class RouyerMenonFit:
    """``P(c) = C exp(-beta |c|^alpha)`` with alpha fixed (Rouyer and Menon's 1.52).

    Attributes
    ----------
    C, C_err : float
        Prefactor (a density, same normalisation as ``VelocityDistribution.density``).
    beta, beta_err : float
    alpha : float
        The fixed exponent.
    c_max : float
        Fit range ``|c| <= c_max``.
    chi2 : float
    dof : int
    npoints : int
    p0 : float
        ``P(0)`` of the distribution, used to draw the fit on the ``-ln(-ln P~)`` axes.
    """

    C: float
    C_err: float
    beta: float
    beta_err: float
    alpha: float
    c_max: float
    chi2: float
    dof: int
    npoints: int
    p0: float

    @property
    def ok(self) -> bool:
        """True when the fit could be made."""
        return bool(np.isfinite(self.beta))

    def density(self, c) -> np.ndarray:
        """``C exp(-beta |c|^alpha)`` at ``c`` (array_like, shape (M,)) -> (M,) ndarray."""
        c = np.abs(np.asarray(c, dtype=np.float64))
        return self.C * np.exp(-self.beta * c**self.alpha)

    def loglog_line(self, c=None) -> tuple[np.ndarray, np.ndarray]:
        """The fit on the axes of Fig. 3: ``(ln|c|, -ln(-ln(P_fit / P(0))))``.

        Parameters
        ----------
        c : array_like, shape (M,), optional
            Where to evaluate; default 100 points from 0.2 to ``c_max`` (the fit range).

        Returns
        -------
        x, y : (M,) ndarray
            ``y`` is NaN where the fit exceeds ``P(0)``. Because ``C`` need not equal ``P(0)``
            the line is straight only when it does: ``y = -ln(beta c^alpha - ln(C / P0))``.
        """
        if c is None:
            c = np.geomspace(0.2, self.c_max, 100)
        c = np.abs(np.asarray(c, dtype=np.float64))
        with np.errstate(divide="ignore", invalid="ignore"):
            big_l = self.beta * c**self.alpha - np.log(self.C / self.p0)
            y = np.where(big_l > 0, -np.log(big_l), _NAN)
        return np.log(c), y


def fit_rouyer_menon(
    data, c_max: float = RM_RANGE, alpha: float = RM_ALPHA, **dist_kwargs
) -> RouyerMenonFit:
    """Fit ``ln P = ln C - beta |c|^alpha`` with ``alpha`` fixed over ``|c| <= c_max``.

    Weighted linear least squares on the folded points with at least ``min_count`` counts
    (weight = pooled count, the inverse variance of ``ln n``), as in the paper's Fig. 3.

    Parameters
    ----------
    data : VelocityDistribution, VelocityHistogram, Result, or array_like
    c_max : float, optional
        Upper end of the fit range; default 2.5 (see the module notes).
    alpha : float, optional
        The fixed exponent; default 1.52.
    **dist_kwargs
        Parameters of :class:`VelocityDistribution` when ``data`` is not one already.

    Returns
    -------
    RouyerMenonFit
        NaN fields when fewer than 3 points are usable.
    """
    if not c_max > 0:
        raise ParameterError(f"c_max must be > 0, got {c_max!r}")
    if not alpha > 0:
        raise ParameterError(f"alpha must be > 0, got {alpha!r}")
    dist = as_distribution(data, **dist_kwargs)
    c_abs, n_g = dist.c_abs, dist.counts_abs
    sel = np.flatnonzero((n_g >= dist.min_count) & (c_abs <= c_max) & np.isfinite(c_abs))
    failed = RouyerMenonFit(
        _NAN, _NAN, _NAN, _NAN, float(alpha), float(c_max), _NAN, 0, int(sel.size), dist.p0
    )
    if sel.size < 3:
        return failed
    ln_p = np.log(dist.p_tilde_abs[sel] * dist.p0)
    t = c_abs[sel] ** alpha
    wt = n_g[sel].astype(np.float64)
    design = np.column_stack([np.ones_like(t), -t])
    gram = design.T @ (design * wt[:, None])
    try:
        cov = np.linalg.inv(gram)
    except np.linalg.LinAlgError:
        return failed
    theta = cov @ (design.T @ (wt * ln_p))
    r = ln_p - design @ theta
    C = float(np.exp(theta[0]))
    return RouyerMenonFit(
        C=C,
        C_err=C * float(np.sqrt(cov[0, 0])),
        beta=float(theta[1]),
        beta_err=float(np.sqrt(cov[1, 1])),
        alpha=float(alpha),
        c_max=float(c_max),
        chi2=float(np.sum(wt * r * r)),
        dof=int(sel.size - 2),
        npoints=int(sel.size),
        p0=dist.p0,
    )
