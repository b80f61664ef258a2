"""Velocity distributions P(c) of c = v_x / sigma_x and the stretched-exponential plot.

The central object is :class:`VelocityDistribution`. It accumulates a histogram of velocity
components in *raw* velocity units together with raw power sums, and derives from them

* the density ``P(c)`` of ``c = v_x / sigma_x`` with ``sigma_x = <v_x^2>^(1/2)`` (the paper's
  sigma; no mean is subtracted, the engine already samples in the centre-of-mass frame),
* ``P~(c) = P(c) / P(0)`` with ``P(0)`` from a weighted fit over the central bins, and
* ``-ln(-ln P~)`` against ``ln |c|``, on which ``P = C exp(-beta c^alpha)`` is a straight line of
  slope ``-alpha`` and intercept ``-ln beta`` (a unit Gaussian: slope -2, intercept ln 2),

with a full covariance matrix of the plotted points, so that exponent fits can be done by
generalised least squares (see :mod:`granulargas.analysis.exponents`).
"""

from __future__ import annotations

from typing import Self

import numpy as np

from granulargas.api.histogram import VelocityHistogram
from granulargas.api.result import Result
from granulargas.errors import ParameterError

__all__ = ["VelocityDistribution", "as_distribution"]

_NAN = float("nan")


class VelocityDistribution:
    """Distribution of one velocity component in units of its r.m.s. value.

    Parameters
    ----------
    min_count : int, optional
        Smallest number of samples in a (pooled) bin for it to enter ``loglog`` and the
        ``log_p_tilde`` arrays; sparser bins are NaN there. At 10 counts the Poisson error of
        ``ln P`` is 0.32 and its bias, about ``-1 / (2 n) = -0.05``, is well below it.
    nbins : int, optional
        Number of bins used when raw velocity samples (not a histogram) are given.
    vmax : float, optional
        Half-width of the histogram range, in raw velocity units, used for raw samples. ``None``
        takes ``10 * sigma`` of the first batch, so the bins have width ``20 sigma / nbins``.
    p0_range : float, optional
        ``P(0)`` is fitted over bins with ``|c| < p0_range``.
    p0_shape : float, optional
        Exponent ``gamma`` of the central model ``ln P = a + b |c|^gamma`` used to estimate
        ``P(0) = exp(a)``. The default 2 is right for any distribution that is smooth at the
        origin (the velocity distributions of gases, whose centre is near Gaussian). A
        distribution with a cusp at c = 0 (a pure exponential, ``gamma = 1``; a stretched
        exponential all the way down, ``gamma = alpha``) needs its own ``gamma``: with the
        quadratic model its ``P(0)`` comes out low by a factor of about ``exp(-0.09 beta)`` for
        ``gamma = 1`` (0.88 for a unit-variance exponential).

    Notes
    -----
    *Accumulation.* Each :meth:`compute` adds raw counts and raw power sums (number of
    components, sum v, sum v^2, sum v^4, components outside the range), so a sequence of calls
    gives the same counts as one call on all the data, and the same sums up to rounding. Edges
    are fixed by the first call; later data must come on the same edges (histograms) or are
    binned onto them (raw samples).

    *Normalisation.* ``density`` is normalised by the total number of components, including
    those outside the range, so ``sum(density) * dc`` is the fraction inside.

    *P(0).* A single central bin would carry its own Poisson noise into every point of the
    ``-ln(-ln P~)`` plot, and that noise is amplified where ``-ln P~`` is small. A weighted
    least-squares fit of ``ln P`` (weights = counts, the inverse variance of ``ln n``) to
    ``a + b |c|^gamma`` over ``|c| < p0_range`` uses every central bin. If fewer than three
    non-empty bins lie in that range (coarse bins), the four bins nearest c = 0 are used. If
    no fit is possible (empty bins, a single distinct ``|c|``), ``p0`` is NaN and so is
    everything derived from it.

    *Folding.* The distributions are symmetric, so bins at ``+c`` and ``-c`` are pooled (counts
    added) into one point at ``|c|``; this halves the relative variance. Pooling needs the bin
    edges to be mirror images (``2 lo / width`` an integer, true for ``VelocityHistogram.empty``
    and for raw samples here); bins without a mirror stay single. A bin centred on c = 0 is left
    out of the folded arrays (``ln 0`` is not defined). If no edge is mirrored, every bin is its
    own point at ``|c|``.

    *Which points are kept.* ``log_p_tilde`` is defined where the pooled count is at least
    ``min_count``; ``loglog`` additionally needs ``P~ < 1`` (near c = 0 noise can push ``P~``
    above 1, where ``-ln(-ln P~)`` does not exist). Everything else is NaN, never a fake number.
    Dropping the ``P~ >= 1`` points biases the surviving points very near c = 0 downwards; the
    default fit ranges start at c = 0.5, where ``P~ < 1`` by many standard errors.

    *Errors.* ``loglog_cov`` is the full covariance of the folded points from linear error
    propagation of independent Poisson counts, including the ``P(0)`` fit, which is shared by
    all points and dominates the error at small c (``d[-ln(-ln P~)] = d ln P~ / (-ln P~)``).
    The uncertainty of the measured ``sigma_x`` moves every ``ln c`` by the same amount; it
    changes the intercept ``-ln beta`` of a fit by ``alpha * d sigma / sigma`` and not the slope,
    and is not included.

    Examples
    --------
    >>> import numpy as np
    >>> v = np.random.default_rng(0).normal(size=100_000)
    >>> dist = VelocityDistribution().compute(v)
    >>> x, y = dist.log_c, dist.loglog   # -ln(-ln P~) against ln|c|: about ln 2 - 2 x
    """

    def __init__(
        self,
        min_count: int = 10,
        *,
        nbins: int = 200,
        vmax: float | None = None,
        p0_range: float = 0.5,
        p0_shape: float = 2.0,
    ) -> None:
        if int(min_count) != min_count or min_count < 1:
            raise ParameterError(f"min_count must be an integer >= 1, got {min_count!r}")
        if int(nbins) != nbins or nbins < 2:
            raise ParameterError(f"nbins must be an integer >= 2, got {nbins!r}")
        if vmax is not None and not (np.isfinite(vmax) and vmax > 0):
            raise ParameterError(f"vmax must be > 0 (or None), got {vmax!r}")
        if not (np.isfinite(p0_range) and p0_range > 0):
            raise ParameterError(f"p0_range must be > 0, got {p0_range!r}")
        if not (np.isfinite(p0_shape) and p0_shape > 0):
            raise ParameterError(f"p0_shape must be > 0, got {p0_shape!r}")
        self.min_count = int(min_count)
        self.nbins = int(nbins)
        self.vmax = None if vmax is None else float(vmax)
        self.p0_range = float(p0_range)
        self.p0_shape = float(p0_shape)
        self.reset()

    # -- accumulation ---------------------------------------------------------------------------
    def reset(self) -> VelocityDistribution:
        """Forget all accumulated data (and the bin edges)."""
        self._counts: np.ndarray | None = None
        self._lo = _NAN
        self._width = _NAN
        # components, sum v, sum v^2, sum v^4, components outside the range
        self._sums = np.zeros(5, dtype=np.float64)
        self._frames = 0
        self._cache: dict = {}
        return self

    def compute(self, data) -> Self:
        """Add data to the distribution.

        Parameters
        ----------
        data : VelocityHistogram, Result, or array_like
            A histogram (counts and power sums are added), a :class:`Result` (its
            ``histogram`` is used), or raw velocity components of any shape, e.g. ``(M,)`` or a
            frame of velocities ``(N, 2)``, all components pooled. Raw samples are used in the
            frame they are given in; they are binned on ``nbins`` bins over ``[-vmax, vmax]``
            (set by the first batch, see ``vmax``).

        Returns
        -------
        self : VelocityDistribution

        Raises
        ------
        ValueError
            If a histogram's edges differ from those accumulated so far, a Result has no
            histogram, or raw samples are not finite.
        """
        if isinstance(data, Result):
            if data.histogram is None:
                raise ParameterError("data: this Result has no velocity histogram")
            data = data.histogram
        if isinstance(data, VelocityHistogram):
            self._add_histogram(data)
        else:
            self._add_samples(np.asarray(data, dtype=np.float64))
        self._cache = {}
        return self

    def _set_edges(self, lo: float, width: float, nbins: int) -> None:
        if self._counts is None:
            self._counts = np.zeros(nbins, dtype=np.int64)
            self._lo, self._width = float(lo), float(width)
        elif nbins != self._counts.shape[0] or lo != self._lo or width != self._width:
            raise ParameterError(
                "data: histogram edges differ from the accumulated ones "
                f"(lo={lo}, width={width}, nbins={nbins} vs lo={self._lo}, "
                f"width={self._width}, nbins={self._counts.shape[0]})"
            )

    def _add_histogram(self, h: VelocityHistogram) -> None:
        from granulargas._core import sampling as s

        self._set_edges(h.lo, h.width, h.nbins)
        assert self._counts is not None  # set by _set_edges
        m = np.asarray(h.moments, dtype=np.float64)
        self._counts += np.asarray(h.counts, dtype=np.int64)
        self._sums += (
            2.0 * m[s.M_COUNT],
            m[s.M_VX] + m[s.M_VY],
            m[s.M_VX2] + m[s.M_VY2],
            m[s.M_VX4] + m[s.M_VY4],
            m[s.M_OUTSIDE],
        )
        self._frames += int(h.frames)

    def _add_samples(self, v: np.ndarray) -> None:
        v = v.ravel()
        if not np.all(np.isfinite(v)):
            raise ParameterError("data: velocity samples must be finite")
        if self._counts is None:
            vmax = self.vmax
            if vmax is None:
                if v.size == 0:
                    return
                vmax = 10.0 * float(np.sqrt(np.mean(v * v)))
                if not vmax > 0:
                    raise ParameterError("data: the first batch has sigma = 0; give vmax")
            self._set_edges(-vmax, 2.0 * vmax / self.nbins, self.nbins)
        assert self._counts is not None  # set by _set_edges
        # Same binning rule as the engine's kernel (floor of (v - lo) / width), so raw samples
        # and engine histograms on the same edges agree bin for bin.
        k = np.floor((v - self._lo) / self._width)
        inside = (k >= 0) & (k < self._counts.shape[0])
        self._counts += np.bincount(k[inside].astype(np.int64), minlength=self._counts.shape[0])
        v2 = v * v
        self._sums += np.array(
            (v.size, v.sum(), v2.sum(), (v2 * v2).sum(), np.count_nonzero(~inside)),
            dtype=np.float64,
        )
        self._frames += 1

    # -- raw accumulators -----------------------------------------------------------------------
    @property
    def edges(self) -> np.ndarray:
        """Bin edges in raw velocity units, shape (nbins + 1,) (empty before any data)."""
        if self._counts is None:
            return np.zeros(0)
        return self._lo + self._width * np.arange(self._counts.shape[0] + 1)

    @property
    def counts(self) -> np.ndarray:
        """Number of velocity components per bin, shape (nbins,), int64."""
        if self._counts is None:
            return np.zeros(0, dtype=np.int64)
        return self._counts.copy()

    @property
    def power_sums(self) -> np.ndarray:
        """Raw sums ``(n, sum v, sum v^2, sum v^4, n_outside)`` over components, shape (5,)."""
        return self._sums.copy()

    @property
    def samples(self) -> int:
        """Number of velocity components accumulated (inside and outside the range)."""
        return int(self._sums[0])

    @property
    def outside(self) -> int:
        """Number of components that fell outside the histogram range."""
        return int(self._sums[4])

    @property
    def frames(self) -> int:
        """Number of histograms / sample batches added."""
        return self._frames

    @property
    def sigma_x(self) -> float:
        """``sqrt(<v_x^2>)`` over all pooled components; NaN without data."""
        n = self._sums[0]
        return float(np.sqrt(self._sums[2] / n)) if n > 0 else _NAN

    @property
    def kurtosis(self) -> float:
        """``<v_x^4> / <v_x^2>^2``; 3 for a Gaussian, NaN without data."""
        n, s2, s4 = self._sums[0], self._sums[2], self._sums[3]
        return float((s4 / n) / (s2 / n) ** 2) if n > 0 and s2 > 0 else _NAN

    # -- derived quantities (cached until the next compute) -------------------------------------
    def _derived(self) -> dict:
        if not self._cache:
            self._cache = _derive(self)
        return self._cache

    @property
    def c(self) -> np.ndarray:
        """Bin centres in units of sigma_x, shape (nbins,)."""
        return self._derived()["c"].copy()

    @property
    def dc(self) -> float:
        """Bin width in units of sigma_x."""
        return float(self._derived()["dc"])

    @property
    def density(self) -> np.ndarray:
        """Probability density ``P(c)``, shape (nbins,)."""
        return self._derived()["density"].copy()

    @property
    def density_err(self) -> np.ndarray:
        """Poisson error of ``density`` (``sqrt(count)``, same normalisation), shape (nbins,)."""
        return self._derived()["density_err"].copy()

    @property
    def p0(self) -> float:
        """Fitted ``P(0)`` (see Notes of the class); NaN when it cannot be estimated."""
        return float(self._derived()["p0"])

    @property
    def p0_err(self) -> float:
        """Standard error of ``p0`` from Poisson counts."""
        return float(self._derived()["p0_err"])

    @property
    def p_tilde(self) -> np.ndarray:
        """``P(c) / P(0)`` on the full grid, shape (nbins,)."""
        return self._derived()["density"] / self._derived()["p0"]

    @property
    def p_tilde_err(self) -> np.ndarray:
        """Poisson error of ``p_tilde`` from its own bin only (not ``P(0)``), shape (nbins,)."""
        return self._derived()["density_err"] / self._derived()["p0"]

    @property
    def c_abs(self) -> np.ndarray:
        """``|c|`` of the folded (+c and -c pooled) points, increasing, shape (F,)."""
        return self._derived()["c_abs"].copy()

    @property
    def counts_abs(self) -> np.ndarray:
        """Pooled counts of the folded points, shape (F,)."""
        return self._derived()["counts_abs"].copy()

    @property
    def p_tilde_abs(self) -> np.ndarray:
        """``P~`` of the folded points (mean density of the pooled bins / P(0)), shape (F,).

        Unlike ``log_p_tilde`` it is given wherever the count is non-zero.
        """
        return self._derived()["p_tilde_abs"].copy()

    @property
    def log_c(self) -> np.ndarray:
        """``ln |c|`` of the folded points, shape (F,)."""
        return np.log(self._derived()["c_abs"])

    @property
    def log_p_tilde(self) -> np.ndarray:
        """``ln P~`` of the folded points; NaN where the count is below ``min_count``, (F,)."""
        return self._derived()["u"].copy()

    @property
    def log_p_tilde_err(self) -> np.ndarray:
        """Standard error of ``log_p_tilde`` including the ``P(0)`` fit, shape (F,)."""
        return np.sqrt(np.diag(self._derived()["u_cov"]))

    @property
    def log_p_tilde_cov(self) -> np.ndarray:
        """Covariance of ``log_p_tilde``, shape (F, F); NaN rows/columns for missing points."""
        return self._derived()["u_cov"].copy()

    @property
    def loglog(self) -> np.ndarray:
        """``-ln(-ln P~)`` of the folded points, shape (F,).

        NaN where the pooled count is below ``min_count`` or ``P~ >= 1``.
        """
        return self._derived()["y"].copy()

    @property
    def loglog_err(self) -> np.ndarray:
        """Standard error of ``loglog`` (Poisson counts and the ``P(0)`` fit), shape (F,)."""
        return np.sqrt(np.diag(self._derived()["y_cov"]))

    @property
    def loglog_cov(self) -> np.ndarray:
        """Covariance of ``loglog``, shape (F, F); NaN rows/columns for missing points.

        The off-diagonal part comes from the shared ``P(0)``.
        """
        return self._derived()["y_cov"].copy()

    # -- plotting -------------------------------------------------------------------------------
    def plot(self, ax=None, kind: str = "density", **kwargs):
        """Plot the distribution with a unit-Gaussian reference.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Axes to draw on; a new figure is made if omitted.
        kind : {"density", "loglog"}
            ``"density"``: ``P(c)`` against ``c`` on a log scale, reference
            ``exp(-c^2/2) / sqrt(2 pi)``. ``"loglog"``: ``-ln(-ln P~)`` against ``ln |c|``,
            reference ``ln 2 - 2 ln |c|``.
        **kwargs
            Passed to ``ax.errorbar`` for the data.

        Returns
        -------
        ax : matplotlib.axes.Axes
        """
        import matplotlib.pyplot as plt

        if kind not in ("density", "loglog"):
            raise ParameterError(f"kind must be 'density' or 'loglog', got {kind!r}")
        if ax is None:
            _, ax = plt.subplots()
        style = {"fmt": "o", "ms": 3, "capsize": 0, "label": "data"} | kwargs
        if kind == "density":
            c, p, e = self.c, self.density, self.density_err
            keep = self.counts > 0
            ax.errorbar(c[keep], p[keep], yerr=e[keep], **style)
            lim = np.nanmax(np.abs(c[keep])) if keep.any() else 5.0
            g = np.linspace(-lim, lim, 400)
            ax.plot(g, np.exp(-0.5 * g * g) / np.sqrt(2 * np.pi), "k-", lw=1, label="Gaussian")
            ax.set_yscale("log")
            ax.set_xlabel(r"$c = v_x/\sigma_x$")
            ax.set_ylabel(r"$P(c)$")
        else:
            x, y, e = self.log_c, self.loglog, self.loglog_err
            keep = np.isfinite(y)
            ax.errorbar(x[keep], y[keep], yerr=e[keep], **style)
            lo, hi = (x[keep].min(), x[keep].max()) if keep.any() else (-2.0, 1.5)
            g = np.linspace(lo, hi, 2)
            ax.plot(g, np.log(2.0) - 2.0 * g, "k-", lw=1, label="Gaussian")
            ax.set_xlabel(r"$\ln(v_x/\sigma_x)$")
            ax.set_ylabel(r"$-\ln[-\ln \tilde P]$")
        ax.legend()
        return ax


def as_distribution(data, **kwargs) -> VelocityDistribution:
    """Return ``data`` if it is a :class:`VelocityDistribution`, else build one from it.

    Parameters
    ----------
    data : VelocityDistribution, VelocityHistogram, Result, or array_like
        Anything :meth:`VelocityDistribution.compute` accepts.
    **kwargs
        Parameters of :class:`VelocityDistribution` (ignored if ``data`` already is one).

    Returns
    -------
    VelocityDistribution
    """
    if isinstance(data, VelocityDistribution):
        return data
    return VelocityDistribution(**kwargs).compute(data)


# -- the derivation, kept out of the class so that it reads top to bottom ------------------------
def _fold_groups(lo: float, width: float, nbins: int) -> list[list[int]]:
    """Bins pooled into each folded point, ordered by increasing |c| (centre-zero bins dropped)."""
    centre = lo + width * (np.arange(nbins) + 0.5)
    m = -2.0 * lo / width
    mirrored = abs(m - round(m)) < 1e-6
    groups: list[list[int]] = []
    for k in range(nbins):
        if abs(centre[k]) < 1e-9 * width:
            continue
        j = round(m) - k - 1 if mirrored else -1
        if 0 <= j < nbins and j != k:
            if centre[k] > 0:
                groups.append([k, j])
        else:
            groups.append([k])
    groups.sort(key=lambda g: abs(centre[g[0]]))
    return groups


def _p0_weights(c: np.ndarray, counts: np.ndarray, p0_range: float, gamma: float) -> np.ndarray:
    """Weights w (nbins,) with ``ln P(0) = sum_k w_k ln P_k``, or an empty array if impossible."""
    ac = np.abs(c)
    sel = np.flatnonzero((ac < p0_range) & (counts > 0))
    if sel.size < 3:
        sel = np.argsort(ac, kind="stable")[:4]
        sel = sel[counts[sel] > 0]
    if sel.size < 2:
        return np.zeros(0)
    t = ac[sel] ** gamma
    if np.ptp(t) <= 1e-12 * max(t.max(), 1.0):
        return np.zeros(0)
    x = np.column_stack([np.ones(sel.size), t])
    wt = counts[sel].astype(np.float64)
    gram = x.T @ (x * wt[:, None])
    row = np.linalg.solve(gram, x.T * wt)[0]  # intercept row of (X'WX)^-1 X'W
    w = np.zeros(c.shape[0])
    w[sel] = row
    return w


def _derive(d: VelocityDistribution) -> dict:
    counts = d.counts.astype(np.float64)
    nb = counts.shape[0]
    n, sigma = d._sums[0], d.sigma_x
    c: np.ndarray
    if nb == 0:
        c = np.zeros(0)
        dc = _NAN
    else:
        c = (d._lo + d._width * (np.arange(nb) + 0.5)) / sigma
        dc = d._width / sigma
    norm = 1.0 / (n * dc) if n > 0 else _NAN
    density = counts * norm
    density_err = np.sqrt(counts) * norm

    groups = _fold_groups(d._lo, d._width, nb) if nb else []
    nf = len(groups)
    member = np.zeros((nf, nb))
    for g, ks in enumerate(groups):
        member[g, ks] = 1.0
    sides = member.sum(axis=1)
    n_g = member @ counts
    c_abs = (member @ np.abs(c)) / sides if nf else np.zeros(0)

    w = _p0_weights(c, counts, d.p0_range, d.p0_shape) if n > 0 else np.zeros(0)
    out = {
        "c": c,
        "dc": dc,
        "density": density,
        "density_err": density_err,
        "c_abs": c_abs,
        "counts_abs": n_g.astype(np.int64),
    }
    nan_f = np.full(nf, _NAN)
    nan_ff = np.full((nf, nf), _NAN)
    if w.size == 0:
        out |= {
            "p0": _NAN,
            "p0_err": _NAN,
            "p_tilde_abs": nan_f,
            "u": nan_f,
            "u_cov": nan_ff,
            "y": nan_f.copy(),
            "y_cov": nan_ff.copy(),
        }
        return out

    used = w != 0
    ln_n0 = float(w[used] @ np.log(counts[used]))  # sum w = 1, so normalisations cancel
    p0 = float(np.exp(ln_n0) * norm)
    p0_err = p0 * float(np.sqrt(np.sum(w[used] ** 2 / counts[used])))

    with np.errstate(divide="ignore", invalid="ignore"):
        p_tilde_abs = np.where(n_g > 0, n_g / sides, _NAN) / np.exp(ln_n0)
        u_all = np.log(p_tilde_abs)
    ok_u = n_g >= d.min_count
    u = np.where(ok_u, u_all, _NAN)

    # Linear propagation from independent Poisson counts n_m, with
    # d ln P~_g / d n_m = [m in g] / n_g - w_m / n_m, summed in closed form:
    # cov_gh = delta_gh / n_g - r_g - r_h + var(ln P0),  r_g = sum_{m in g} w_m / n_g.
    cov = np.full((nf, nf), _NAN)
    idx = np.flatnonzero(ok_u)
    if idx.size:
        var_ln_p0 = float(np.sum(w[used] ** 2 / counts[used]))
        r = (member[idx] @ w) / n_g[idx]
        cov[np.ix_(idx, idx)] = np.diag(1.0 / n_g[idx]) - r[:, None] - r[None, :] + var_ln_p0

    ok_y = ok_u & (u_all < 0)
    big_l = -u
    y = np.where(ok_y, -np.log(np.where(ok_y, big_l, 1.0)), _NAN)
    y_cov = np.full((nf, nf), _NAN)
    iy = np.flatnonzero(ok_y)
    if iy.size:
        # d(-ln(-u)) = du / (-u)
        y_cov[np.ix_(iy, iy)] = cov[np.ix_(iy, iy)] / np.outer(big_l[iy], big_l[iy])
    out |= {
        "p0": p0,
        "p0_err": p0_err,
        "p_tilde_abs": p_tilde_abs,
        "u": u,
        "u_cov": cov,
        "y": y,
        "y_cov": y_cov,
    }
    return out
