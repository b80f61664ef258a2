"""Velocity histograms with the power sums needed for exact merging and moment statistics."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from granulargas._core import sampling as _s
from granulargas.errors import ParameterError


@dataclass
class VelocityHistogram:
    """Pooled histogram of velocity components in raw units, with raw power sums.

    Parameters
    ----------
    counts : (nbins,) int64 ndarray
        Number of velocity components (v_x and v_y pooled) in each bin.
    lo : float
        Lower edge of the first bin, in velocity units.
    width : float
        Bin width, in velocity units.
    moments : (N_MOMENTS,) float64 ndarray
        Raw power sums, laid out as in :mod:`granulargas._core.sampling`.
    frames : int
        Number of sampling instants that contributed.

    Notes
    -----
    Velocities are taken in the centre-of-mass frame of the whole system at each sampling
    instant. The histogram is not rescaled while sampling; :meth:`density` rescales by the sigma
    measured from the same samples, so histograms on identical edges merge exactly (:meth:`merge`).
    """

    counts: np.ndarray
    lo: float
    width: float
    moments: np.ndarray = field(default_factory=_s.new_moments)
    frames: int = 0

    @classmethod
    def empty(cls, vmax: float, nbins: int) -> VelocityHistogram:
        """Zeroed histogram on ``nbins`` equal bins covering ``[-vmax, vmax]``."""
        if not vmax > 0:
            raise ParameterError(f"vmax must be > 0, got {vmax!r}")
        if nbins < 2:
            raise ParameterError(f"nbins must be >= 2, got {nbins!r}")
        return cls(np.zeros(nbins, dtype=np.int64), -float(vmax), 2.0 * vmax / nbins)

    # -- raw data -----------------------------------------------------------------------------
    @property
    def nbins(self) -> int:
        return int(self.counts.shape[0])

    @property
    def edges(self) -> np.ndarray:
        """Bin edges in velocity units, shape (nbins + 1,)."""
        return self.lo + self.width * np.arange(self.nbins + 1)

    @property
    def inv_width(self) -> float:
        return 1.0 / self.width

    @property
    def samples(self) -> int:
        """Number of particle velocity samples (each gives one v_x and one v_y)."""
        return int(self.moments[_s.M_COUNT])

    def merge(self, other: VelocityHistogram) -> VelocityHistogram:
        """Exact sum of two histograms taken on identical edges."""
        if self.nbins != other.nbins or self.lo != other.lo or self.width != other.width:
            raise ParameterError(
                "cannot merge histograms with different edges "
                f"(lo={self.lo}, width={self.width}, nbins={self.nbins} vs "
                f"lo={other.lo}, width={other.width}, nbins={other.nbins})"
            )
        return VelocityHistogram(
            self.counts + other.counts,
            self.lo,
            self.width,
            self.moments + other.moments,
            self.frames + other.frames,
        )

    # -- statistics ---------------------------------------------------------------------------
    def _mean(self, index: int) -> float:
        n = self.moments[_s.M_COUNT]
        return float(self.moments[index] / n) if n > 0 else float("nan")

    @property
    def sigma_x(self) -> float:
        """sqrt(<v_x^2>) pooled over both components (<v_x> is zero in the c.o.m. frame)."""
        return float(np.sqrt(0.5 * (self._mean(_s.M_VX2) + self._mean(_s.M_VY2))))

    @property
    def kurtosis(self) -> float:
        """<v_x^4> / <v_x^2>^2 pooled over components; 3 for a Gaussian."""
        m2 = 0.5 * (self._mean(_s.M_VX2) + self._mean(_s.M_VY2))
        m4 = 0.5 * (self._mean(_s.M_VX4) + self._mean(_s.M_VY4))
        return float(m4 / m2**2)

    @property
    def a2(self) -> float:
        """Sonine coefficient of the 2D speed distribution, <v^4> / (2 <v^2>^2) - 1."""
        return float(self._mean(_s.M_V4) / (2.0 * self._mean(_s.M_V2) ** 2) - 1.0)

    @property
    def temperature(self) -> float:
        """<v^2>/2 of the sampled particles (m = k_B = 1)."""
        return 0.5 * self._mean(_s.M_V2)

    def density(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Probability density of c = v_x / sigma_x.

        Returns
        -------
        c : (nbins,) ndarray
            Bin centres in units of sigma_x.
        p : (nbins,) ndarray
            Density, normalised so that sum(p) * dc equals the fraction of samples in range.
        err : (nbins,) ndarray
            Poisson error of ``p`` (sqrt of the count, same normalisation).
        """
        sigma = self.sigma_x
        total = 2.0 * self.moments[_s.M_COUNT]
        dc = self.width / sigma
        c = (self.edges[:-1] + 0.5 * self.width) / sigma
        norm = 1.0 / (total * dc) if total > 0 else np.nan
        return c, self.counts * norm, np.sqrt(self.counts) * norm
