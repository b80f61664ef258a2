"""Animation of a run's snapshots: disks, velocity lines, clustered disks shaded.

GIF through Pillow (always available); MP4 through matplotlib's ffmpeg writer when the file name
ends in ``.mp4`` and ``ffmpeg`` is on the PATH. The Fig. 1 run (no warm-up, many snapshots) shows
a boundary-heated gas collapsing into a cluster: ``granulargas movie DIR/runs/fig1-...h5 -o
cluster.gif``.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from granulargas.errors import ParameterError
from granulargas.figures.common import pyplot
from granulargas.figures.fig1 import clustered_mask, draw_state
from granulargas.io.trajectory import frames_of


def _render(fig, ax, result, k, times, pos, vel, scale, box) -> None:
    ax.clear()
    p = result.params
    shade = clustered_mask(pos[k], p["radius"], box)
    draw_state(ax, pos[k], vel[k], p, shade=shade, speed_scale=scale)
    ax.set_title(
        f"N = {p['n']}, φ = {p['phi']:g}, η = {p['eta']:g}, {p.get('heating')} heating"
        f"\nt = {times[k]:.1f}   clustered fraction {shade.mean():.2f}",
        fontsize=8,
    )


def write_movie(result, path, fps: float = 8.0, dpi: int = 80) -> Path:
    """Animate ``result.snapshots`` into ``path`` (``.gif``, or ``.mp4`` with ffmpeg).

    Parameters
    ----------
    result : Result
        An EDMD result with snapshots (``SimulationParams(snapshots=K)``).
    path : str or path-like
        Output file; the suffix picks the format.
    fps : float
        Frames per second.
    dpi : int
        Resolution of the frames (the figure is 4 x 4.2 inches).

    Returns
    -------
    Path

    Raises
    ------
    ValueError
        No snapshots, or ``.mp4`` asked for without ffmpeg, or an unknown suffix.
    """
    if result.kind != "edmd":
        raise ParameterError(f"only EDMD results have positions, got kind={result.kind!r}")
    times, pos, vel = frames_of(result)
    if pos.shape[0] < 2:
        raise ParameterError(
            "the result has fewer than 2 snapshots; run with SimulationParams(snapshots=K), K >= 2"
        )
    if not fps > 0:
        raise ParameterError(f"fps must be > 0, got {fps!r}")
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ParameterError(f"movie file must end in .gif or .mp4, got {path.name!r}")
    if suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise ParameterError("writing .mp4 needs ffmpeg on the PATH; use a .gif file name instead")
    p = result.params
    box = float(p["box"]) if p.get("geometry") == "periodic" else None
    # One speed scale for the whole movie (median r.m.s. speed -> 4 radii), so that the lines
    # show the gas cooling or heating up rather than being renormalised frame by frame.
    vrms = np.median(np.sqrt(np.mean(np.sum(vel**2, axis=2), axis=1))) or 1.0
    scale = 4.0 * float(p["radius"]) / float(vrms)
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(4.0, 4.2))
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        if suffix == ".mp4":
            from matplotlib.animation import FFMpegWriter

            # matplotlib's stub says int; ffmpeg takes any positive frame rate
            writer = FFMpegWriter(fps=fps)  # type: ignore[arg-type]
            with writer.saving(fig, str(path), dpi):
                for k in range(pos.shape[0]):
                    _render(fig, ax, result, k, times, pos, vel, scale, box)
                    writer.grab_frame()
            return path
        from PIL import Image

        fig.set_dpi(dpi)
        images = []
        for k in range(pos.shape[0]):
            _render(fig, ax, result, k, times, pos, vel, scale, box)
            fig.canvas.draw()
            rgba = np.asarray(fig.canvas.buffer_rgba())
            images.append(
                Image.fromarray(rgba[..., :3].copy()).convert(
                    "P", palette=Image.Palette.ADAPTIVE, colors=64
                )
            )
        images[0].save(
            path,
            save_all=True,
            append_images=images[1:],
            duration=max(1, round(1000.0 / fps)),
            loop=0,
        )
    finally:
        plt.close(fig)
    return path
