"""Fig. 1: snapshot of the clustered state, N = 350, phi = 0.05, eta = 0.6, boundary heating.

The run starts from the engine's homogeneous initial state with no warm-up (``warmup=0``), so
that its snapshots (``settings.snapshots`` of them, evenly spread) show the cluster forming; the
same run is what ``granulargas movie`` animates. The figure shows the snapshot with the largest
cluster fraction in the second half of the run: disks as circles of their true radius, lines
from each centre along its velocity, of length proportional to the speed (as in the paper).
Disks with at least ``CLUSTER_NEIGHBOURS`` other centres within ``CLUSTER_CUTOFF`` radii (the
rule behind ``result.series["cluster_fraction"]``) are shaded.

The paper's statement that clusters "do not occur in our simulations with uniform heating" is
checked with a uniform-heating run of the same N, phi and eta at q = ``settings.q_uniform``.
The cluster fraction of a homogeneous gas at phi = 0.05 is ~1e-5 (four centres in the annulus
2r..2.5r), so any value above a few per cent is clustering.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from granulargas._core.structure import neighbour_counts as _neighbour_counts
from granulargas.api.params import SimulationParams
from granulargas.api.simulate import CLUSTER_CUTOFF, CLUSTER_NEIGHBOURS
from granulargas.figures import calibration
from granulargas.figures.common import Runner, Settings, edmd_spec, pyplot, save_figure

NAME = "fig1"
N, PHI, ETA = 350, 0.05, 0.6
#: Clustering criterion of the reproduction table: mean cluster fraction over the second half.
CLUSTERED = 0.02
HOMOGENEOUS = 0.01
#: A looser "dense region" measure for the persistence of the cluster: at least
#: DENSE_NEIGHBOURS other centres within DENSE_CUTOFF radii, i.e. a local area fraction of about
#: 0.3 or more (6x the mean; a homogeneous gas at phi = 0.05 has 0.1 % of such disks).
DENSE_NEIGHBOURS = 5
DENSE_CUTOFF = 4.0
#: The dense region "persists" in a snapshot when it holds at least this fraction of the disks.
DENSE_PRESENT = 0.10


def boundary_spec(settings: Settings):
    """The Fig. 1 run (also the movie's): no warm-up, ``settings.snapshots`` snapshots."""
    p = SimulationParams(
        n=N,
        phi=PHI,
        eta=ETA,
        geometry="circle",
        heating="boundary",
        warmup=0.0,
        collisions_per_disk=settings.fig1_collisions_per_disk,
        snapshots=settings.snapshots,
    )
    return edmd_spec(p, settings, label=f"fig1-boundary-n{N}-phi{PHI:g}-eta{ETA:g}")


def planned(settings: Settings) -> list:
    dt, t = calibration.initial_guess(N, PHI, ETA, settings.q_uniform)
    cal = calibration.Calibration(N, PHI, ETA, settings.q_uniform)
    return [
        boundary_spec(settings),
        calibration.pilot_spec(cal, calibration._round(dt), calibration._round(t), settings),
    ]


def neighbour_counts(positions: np.ndarray, cutoff: float, box: float | None = None):
    """Number of other centres within ``cutoff`` of each disk (periodic if ``box`` is given).

    Parameters
    ----------
    positions : (N, 2) ndarray
        Periodic box: in [0, box)^2. Otherwise centred on the origin (the circle).
    cutoff : float
    box : float, optional
        Side of a periodic square box.

    Returns
    -------
    (N,) int ndarray
    """
    positions = np.ascontiguousarray(positions, dtype=np.float64)
    out = np.empty(len(positions), dtype=np.int64)
    if box is None:
        extent = max(1.0, float(np.max(np.abs(positions))) * (1 + 1e-12)) if len(positions) else 1.0
        _neighbour_counts(positions, cutoff, False, extent, out)
    else:
        _neighbour_counts(positions, cutoff, True, float(box), out)
    return out


def clustered_mask(positions: np.ndarray, radius: float, box: float | None = None):
    """Disks that count as clustered (the rule of ``series["cluster_fraction"]``)."""
    return neighbour_counts(positions, CLUSTER_CUTOFF * radius, box) >= CLUSTER_NEIGHBOURS


def dense_mask(positions: np.ndarray, radius: float, box: float | None = None):
    """Disks in a dense region (at least DENSE_NEIGHBOURS centres within DENSE_CUTOFF radii)."""
    return neighbour_counts(positions, DENSE_CUTOFF * radius, box) >= DENSE_NEIGHBOURS


def second_half(series: dict, key: str = "cluster_fraction") -> np.ndarray:
    """Values of ``series[key]`` over the second half of the run's simulated time."""
    t = np.asarray(series["time"], float)
    x = np.asarray(series[key], float)
    if t.size == 0:
        return x
    return x[t >= 0.5 * t[-1]]


def block_error(x: np.ndarray, blocks: int = 10) -> float:
    """Standard error of the mean of a correlated series from ``blocks`` block means."""
    x = np.asarray(x, float)
    size = x.size // blocks
    if size < 1:
        return math.nan
    means = x[: size * blocks].reshape(blocks, size).mean(axis=1)
    return float(means.std(ddof=1) / math.sqrt(blocks))


@dataclass
class Fig1Data:
    result: Any = None  # the Result of the boundary-heated run (None until computed)
    frame: int = -1
    uniform: Any = None
    calibration: dict = field(default_factory=dict)
    checks: dict = field(default_factory=dict)


def compute(settings: Settings, runner: Runner) -> Fig1Data:
    """Run (or load) the boundary-heating run and the uniform-heating comparison."""
    runner.prefetch(planned(settings))
    res = runner.run(boundary_spec(settings))
    cals = calibration.calibrate_uniform([(N, PHI, ETA)], settings, runner)
    cal = cals[(N, PHI, ETA)]
    uni = runner.run(
        calibration.production_spec(
            cal, settings, collisions_per_disk=max(50.0, settings.fig1_collisions_per_disk / 10)
        )
    )
    p = res.params
    snaps = res.snapshots
    fractions = np.array([clustered_mask(x, p["radius"]).mean() for x in snaps["positions"]])
    dense = np.array([dense_mask(x, p["radius"]).mean() for x in snaps["positions"]])
    late = np.flatnonzero(snaps["time"] >= 0.5 * snaps["time"][-1])
    frame = int(late[np.argmax(fractions[late])])
    cf = second_half(res.series)
    ucf = second_half(uni.series)
    up = uni.params
    udense = dense_mask(uni.state["positions"], up["radius"], up["box"]).mean()
    checks = {
        "n": N,
        "phi": PHI,
        "eta": ETA,
        "cluster_fraction_mean": float(cf.mean()),
        "cluster_fraction_err": block_error(cf),
        "cluster_fraction_max": float(cf.max()),
        "snapshot_time": float(snaps["time"][frame]),
        "snapshot_cluster_fraction": float(fractions[frame]),
        "snapshot_fractions": fractions.tolist(),
        "cluster_present_fraction": float(np.mean(cf > 0.05)),
        "dense_fractions": dense.tolist(),
        "dense_persistence": float(np.mean(dense[late] >= DENSE_PRESENT)),
        "dense_snapshots": int(late.size),
        "uniform_dense_fraction_final": float(udense),
        "q": res.scalars["q"],
        "uniform_q": uni.scalars["q"],
        "uniform_cluster_fraction_mean": float(ucf.mean()),
        "uniform_cluster_fraction_max": float(ucf.max()),
        "uniform_dt": cal.dt,
        "clustered": bool(cf.mean() > CLUSTERED),
        "uniform_clustered": bool(ucf.mean() > HOMOGENEOUS),
    }
    return Fig1Data(res, frame, uni, cal.to_dict(), checks)


def draw_state(
    ax, positions, velocities, params: dict, shade=None, speed_scale: float | None = None
) -> float:
    """Disks as circles of their true radius and velocity lines, inside the container.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    positions, velocities : (N, 2) ndarray
    params : dict
        ``result.params`` of the run: ``radius``, ``geometry``, ``box`` / ``box_radius``.
    shade : (N,) bool ndarray, optional
        Disks to fill in grey.
    speed_scale : float, optional
        Time by which each velocity line extends (line = v * speed_scale). Default: the r.m.s.
        speed maps to four disk radii, which keeps the lines readable at any temperature.

    Returns
    -------
    float
        The speed scale used.
    """
    import matplotlib.pyplot as plt
    from matplotlib.collections import EllipseCollection, LineCollection

    radius = float(params["radius"])
    n = positions.shape[0]
    if speed_scale is None:
        vrms = float(np.sqrt(np.mean(np.sum(velocities**2, axis=1)))) or 1.0
        speed_scale = 4.0 * radius / vrms
    face = np.where(shade, "0.7", "none") if shade is not None else "none"
    ax.add_collection(
        EllipseCollection(
            np.full(n, 2 * radius),
            np.full(n, 2 * radius),
            np.zeros(n),
            units="x",
            offsets=positions,
            offset_transform=ax.transData,
            facecolors=face,
            edgecolors="k",
            linewidths=0.5,
        )
    )
    seg = np.stack([positions, positions + speed_scale * velocities], axis=1)
    ax.add_collection(LineCollection(list(seg), colors="C3", linewidths=0.6))
    if params.get("geometry") == "periodic":
        side = float(params["box"])
        ax.add_patch(plt.Rectangle((0, 0), side, side, fill=False, color="k", lw=1.0))
        lo, hi = -0.02 * side, 1.02 * side
    else:
        big_r = float(params.get("box_radius", 1.0))
        ax.add_patch(plt.Circle((0, 0), big_r, fill=False, color="k", lw=1.0))
        lo, hi = -1.03 * big_r, 1.03 * big_r
    ax.set_xlim(lo, hi)
    ax.set_ylim(lo, hi)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    return speed_scale


def plot(data: Fig1Data, outdir, settings: Settings) -> list:
    plt = pyplot()
    res, k = data.result, data.frame
    p = res.params
    pos = res.snapshots["positions"][k]
    vel = res.snapshots["velocities"][k]
    fig, ax = plt.subplots(figsize=(4.2, 4.4))
    draw_state(ax, pos, vel, p, shade=clustered_mask(pos, p["radius"]))
    c = data.checks
    ax.set_title(
        f"Fig. 1: N = {N}, $\\phi$ = {PHI}, $\\eta$ = {ETA}, boundary heating\n"
        f"t = {c['snapshot_time']:.1f}; clustered (shaded) "
        f"{c['snapshot_cluster_fraction']:.2f}; mean cluster fraction "
        f"{c['cluster_fraction_mean']:.3f}",
        fontsize=8,
    )
    return save_figure(fig, outdir, NAME, settings.dpi)


def make(settings: Settings, outdir, runner: Runner) -> dict:
    """Compute, plot and return the checks of Fig. 1."""
    data = compute(settings, runner)
    files = plot(data, outdir, settings)
    return {"checks": data.checks, "files": [str(f) for f in files]}
