"""3-D snapshots of the net (paper Fig. 5 for the deployment, Fig. 8 and 9 for the capture)."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator
from mpl_toolkits.mplot3d.art3d import Line3DCollection

from .common import (RUN_COLORS, collect_runs, corner_mass_mask, debris_points, draw_debris,
                     nearest_sample, node_indices, run_label, save)


def default_times(t_end: float) -> list[float]:
    """``0, dt, 2 dt, ...`` up to ``t_end`` and ``t_end`` itself, with ``dt`` the smallest
    1, 2 or 5 times a power of ten not below ``t_end / 4`` (0, 1, 2, 2.5 s for the 2.5 s
    deployment as in Fig. 5; 0, 2, 4, 6, 8 s for the 8 s capture as in Fig. 8)."""
    if t_end <= 0:
        return [0.0]
    raw = t_end / 4
    exp = 10.0 ** math.floor(math.log10(raw))
    dt = next(m * exp for m in (1, 2, 5, 10) if m * exp >= raw * (1 - 1e-9))
    times = list(np.arange(0.0, t_end * (1 - 1e-9), dt))
    return [round(t, 12) for t in times] + [t_end]


def snapshots(results, out_path, nodes=None, *, times=None, other=None, others=None,
              label=None, view=(18.0, -60.0)):
    """Snapshots of the net at several times: nodes as points, threads as lines, corner
    masses as larger points, and the debris (cylinder or ground), as in the paper's Fig. 5
    (deployment) and Fig. 8 (capture, linear and Hunt-Crossley runs overlaid).

    Parameters
    ----------
    results : tethernet.Results
        The run; one sample is read per snapshot.
    out_path : str or Path
        PNG file to write.
    nodes : list of int, optional
        Paper node numbers to annotate with their number on the first run's net.
    times : list of float, optional
        Snapshot times, s (the nearest sample is drawn); default :func:`default_times`.
    other : tethernet.Results, optional
        A second run overlaid in another colour (Fig. 8: linear against Hunt-Crossley).
    others : list of (str, Results), optional
        Further labelled runs to overlay.
    label : str, optional
        Legend label of ``results`` (default: its contact models).
    view : (float, float)
        Elevation and azimuth of the 3-D view, degrees.

    Returns
    -------
    Path
        ``out_path``.
    """
    runs = collect_runs(results, ([other] if other is not None else []) + list(others or ()),
                        label)
    annotate = node_indices(results, nodes) if nodes is not None else []
    time = results.time
    if times is None:  # default times that fall on one sample (a very short run) once
        times = default_times(float(time[-1]) if len(time) else 0.0)
        times = list({nearest_sample(time, t): t for t in reversed(times)}.values())[::-1]
    thread_i = results.net["thread_i"] - 1
    thread_j = results.net["thread_j"] - 1
    corner = corner_mass_mask(results)
    debris = results.scenario.debris

    # read the snapshots first: the axis limits are common to all panels
    frames = []
    for t in times:
        frames.append([(r, r.time[row], r.read("node_position", row)) for _, r in runs
                       for row in [nearest_sample(r.time, t)]])
    pts = np.concatenate([p for frame in frames for _, _, p in frame])
    center = 0.5 * (pts.min(0) + pts.max(0))
    half = 0.5 * float(np.max(pts.max(0) - pts.min(0))) + 0.5
    if debris:
        pts = np.concatenate([pts, debris_points(debris, center, half)])
    lo, hi = pts.min(0) - 0.2, pts.max(0) + 0.2

    ncols = min(len(times), 3 if len(times) in (5, 6, 9) else 2 if len(times) == 4 else 4)
    nrows = math.ceil(len(times) / ncols)
    fig = Figure(figsize=(4.2 * ncols, 3.8 * nrows + 0.5), layout="constrained")
    for p, (t, frame) in enumerate(zip(times, frames)):
        ax = fig.add_subplot(nrows, ncols, p + 1, projection="3d")
        if debris:
            draw_debris(ax, debris, center, half)
        for (lab, _), (r, t_row, pos), color in zip(runs, frame, RUN_COLORS):
            segs = np.stack([pos[thread_i], pos[thread_j]], axis=1)
            ax.add_collection3d(Line3DCollection(segs, colors=color, linewidths=0.8,
                                                 label=lab if len(runs) > 1 else None))
            ax.scatter(*pos[~corner].T, s=5, color=color, depthshade=False)
            ax.scatter(*pos[corner].T, s=28, color=color, edgecolors="k", linewidths=0.5,
                       depthshade=False)
        for k in annotate:
            ax.text(*frame[0][2][k], f" {k + 1}", fontsize=7)
        ax.set(xlim=(lo[0], hi[0]), ylim=(lo[1], hi[1]), zlim=(lo[2], hi[2]),
               xlabel="X (m)", ylabel="Y (m)", zlabel="Z (m)")
        ax.set_box_aspect(hi - lo, zoom=0.82)
        ax.view_init(*view)
        ax.tick_params(labelsize=7)
        for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
            axis.set_major_locator(MaxNLocator(5))
        ax.set_title(f"t = {frame[0][1]:.3g} s", fontsize=9)
        if p == 0 and len(runs) > 1:
            ax.legend(fontsize=7, loc="upper left")
    fig.suptitle(f"Net snapshots (paper Fig. 5 / Fig. 8)\n{run_label(results)}", fontsize=10)
    return save(fig, out_path)
