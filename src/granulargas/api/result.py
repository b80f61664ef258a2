"""The result of one run: parameters, counters, histograms, time series and final state."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from granulargas.api.histogram import VelocityHistogram

# Parameter names copied into every summary, in this order, when the run has them.
_SUMMARY_PARAMS = (
    "kind",
    "n",
    "phi",
    "eta",
    "geometry",
    "heating",
    "radius",
    "box_area",
    "seed",
    "kernel",
)


@dataclass
class Result:
    """Everything one run produced, independent of how it is stored.

    Parameters
    ----------
    kind : {"edmd", "meanfield"}
        Which model produced the result.
    params : dict
        All parameters of the run (JSON-serialisable scalars and short lists).
    scalars : dict
        Counters and measured numbers (collisions, heatings, sim_time, temperature, q, ...).
    histogram : VelocityHistogram or None
        Velocity distribution accumulated during the sampling phase.
    series : dict of str to ndarray
        Time series, all of the same length (``time``, ``kinetic_energy``, ...).
    profiles : dict of str to ndarray
        Radial profiles (boundary heating): ``r_edges``, ``area_fraction``, ``temperature``, ...
    state : dict of str to ndarray
        Final state (``positions`` (N, 2), ``velocities`` (N, 2), ...).
    snapshots : dict of str to ndarray
        ``time`` (S,), ``positions`` (S, N, 2), ``velocities`` (S, N, 2).
    meta : dict
        Package version, creation time, wall-clock times.
    """

    kind: str
    params: dict
    scalars: dict = field(default_factory=dict)
    histogram: VelocityHistogram | None = None
    series: dict = field(default_factory=dict)
    profiles: dict = field(default_factory=dict)
    state: dict = field(default_factory=dict)
    snapshots: dict = field(default_factory=dict)
    meta: dict = field(default_factory=dict)

    def summary(self) -> dict:
        """Flat dict of the numbers a user quotes (the CLI's ``--json`` object)."""
        out: dict = {}
        for key in _SUMMARY_PARAMS:
            if key == "kind":
                out["kind"] = self.kind
            elif key in self.params:
                out[key] = self.params[key]
        out.update(self.scalars)
        h = self.histogram
        if h is not None and h.samples > 0:
            out["sigma_x"] = h.sigma_x
            out["kurtosis"] = h.kurtosis
            out["a2"] = h.a2
            out["samples"] = h.samples
            out["sample_frames"] = h.frames
        for key in ("wall_time_s", "compile_time_s", "version"):
            if key in self.meta and key not in out:
                out[key] = self.meta[key]
        return {k: _plain(v) for k, v in out.items()}


def _plain(value):
    """Turn NumPy scalars into Python ones so that the summary is JSON-serialisable."""
    if isinstance(value, np.generic):
        return value.item()
    return value
