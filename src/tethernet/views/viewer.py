"""An interactive 3-D viewer of a run in one self-contained HTML file (plotly).

>>> import tethernet
>>> from tethernet.views import view
>>> view(tethernet.load("runs/capture/results.h5"), "capture.html")

The page needs no network: plotly.js is inlined (``include_plotlyjs=True``, about 4.7 MB).
It shows the net (threads coloured by tension, nodes touching the debris in red, corner
masses in blue) and the debris (a cylinder as a mesh, a ground plane as a square patch),
with rotate and zoom (mouse), a time slider and play / pause buttons.

Big runs are thinned so the page stays light:

* at most ``max_frames`` frames (default :data:`MAX_FRAMES` = 200), at evenly spaced times
  over the run (the nearest sample to each), the first and last samples included;
* nets of more than ``max_side`` (default :data:`MAX_SIDE` = 25) nodes per side are drawn on
  a coarser grid of at most ``max_side`` x ``max_side`` nodes (every s-th row and column, the
  edges kept): each drawn segment joins two kept nodes along a row or column and is coloured
  by the largest tension of the threads it stands for. The corner masses and their threads
  are always drawn.

The page reads ``#frame=N`` (0-based frame) or ``#t=SECONDS`` (nearest frame) from its URL,
at load and whenever the fragment changes, and shows that frame; ``window.tethernetView``
has ``times`` (s), ``rows`` (sample rows) and ``show(k)``.
"""

from __future__ import annotations

import itertools
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..plots.common import corner_mass_mask, nodes_per_side, run_label, thread_segments
from ..results import debris_at, moving_debris
from ._common import (FrameReader, debris_extent, debris_mesh, event_caption, nearest_rows,
                      sample_times, scan)

MAX_FRAMES = 200
MAX_SIDE = 25
#: plotly colour scale of thread tension (0 N = slack)
TENSION_SCALE = "Viridis"
#: milliseconds per frame when playing
FRAME_MS = 50


@dataclass(frozen=True)
class Shown:
    """What the viewer draws of a net: segments ``a -> b`` (0-based nodes), each standing for
    the threads ``order[starts[s]:starts[s+1]]``, and the nodes shown."""

    a: np.ndarray
    b: np.ndarray
    order: np.ndarray
    starts: np.ndarray
    net_nodes: np.ndarray
    corners: np.ndarray
    stride: int

    def tension(self, thread_tension: np.ndarray) -> np.ndarray:
        """Tension of each segment: the largest of its threads', N."""
        if len(self.a) == 0:
            return np.zeros(0)
        return np.maximum.reduceat(np.asarray(thread_tension, float)[self.order], self.starts)


def shown_net(results, max_side: int = MAX_SIDE) -> Shown:
    """The segments and nodes drawn for a net (all of them up to ``max_side`` nodes per
    side; a coarser grid beyond, see the module's docstring)."""
    ns = nodes_per_side(results)
    ti = np.asarray(results.net["thread_i"], np.int64) - 1
    tj = np.asarray(results.net["thread_j"], np.int64) - 1
    ns2 = ns * ns
    corners = np.flatnonzero(corner_mass_mask(results))
    if ns <= max_side:
        p = np.arange(len(ti))
        net_nodes = np.flatnonzero(~corner_mass_mask(results))
        return Shown(ti, tj, p, p, net_nodes, corners, 1)
    # the paper's threads, each standing for its segments (docs/model.md §14.5)
    seg = thread_segments(results)
    paper_i, paper_j = ti[::seg], tj[seg - 1::seg]
    stride = math.ceil((ns - 1) / max(max_side - 1, 1))
    keep = sorted(set(range(0, ns, stride)) | {ns - 1})
    lookup = {(min(i, j), max(i, j)): p for p, (i, j) in enumerate(zip(paper_i, paper_j))}
    a, b, groups = [], [], []
    for fixed in keep:
        for k0, k1 in itertools.pairwise(keep):
            # along row `fixed` (node = fixed ns + k), then along column `fixed` (k ns + fixed)
            for first, step in ((fixed * ns, 1), (fixed, ns)):
                a.append(first + k0 * step)
                b.append(first + k1 * step)
                groups.append([seg * lookup[(first + k * step, first + (k + 1) * step)] + s
                               for k in range(k0, k1) for s in range(seg)])
    for p in range(len(paper_i)):  # corner threads (not between two net nodes)
        if paper_i[p] >= ns2 or paper_j[p] >= ns2:
            a.append(int(paper_i[p]))
            b.append(int(paper_j[p]))
            groups.append([seg * p + s for s in range(seg)])
    lengths = np.array([len(g) for g in groups])
    starts = np.concatenate([[0], np.cumsum(lengths)[:-1]])
    net_nodes = np.array([r * ns + c for r in keep for c in keep], dtype=np.int64)
    return Shown(np.array(a), np.array(b), np.concatenate(groups).astype(np.int64), starts,
                 net_nodes, corners, stride)


def frame_rows(time: np.ndarray, max_frames: int = MAX_FRAMES) -> np.ndarray:
    """Rows of at most ``max_frames`` samples nearest to evenly spaced times over the run."""
    if len(time) <= max_frames:
        return np.arange(len(time))
    return np.unique(nearest_rows(time, np.linspace(time[0], time[-1], max(max_frames, 2))))


def _segments_xyz(pos: np.ndarray, shown: Shown) -> np.ndarray:
    """(3 S, 3) float32 vertices: each segment's two ends, then a NaN gap."""
    seg = np.full((len(shown.a), 3, 3), np.nan, np.float32)
    seg[:, 0] = pos[shown.a]
    seg[:, 1] = pos[shown.b]
    return seg.reshape(-1, 3)


def build_figure(results, max_frames: int = MAX_FRAMES, max_side: int = MAX_SIDE):
    """The plotly figure of the viewer (see the module's docstring). Returns
    ``(figure, times of the frames, sample rows of the frames)``."""
    import plotly.graph_objects as go

    time = sample_times(results)
    rows = frame_rows(time, max_frames)
    shown = shown_net(results, max_side)
    nodes_drawn = np.concatenate([shown.net_nodes, shown.corners])
    ext = scan(results, rows, nodes_drawn)
    tmax = ext["tension_max"]
    lo, hi = ext["lo"], ext["hi"]
    debris = results.scenario.debris
    center, half = debris_extent(debris, lo, hi)
    traces = []
    for n, d in enumerate(debris):
        pts, tri = debris_mesh(d, center, half)
        traces.append(go.Mesh3d(
            x=pts[:, 0], y=pts[:, 1], z=pts[:, 2], i=tri[:, 0], j=tri[:, 1], k=tri[:, 2],
            color="tan" if d.type == "ground" else "lightslategray", opacity=0.45,
            flatshading=True, name=f"debris {n} ({d.type})", hoverinfo="name",
            showlegend=True))
        lo, hi = np.minimum(lo, pts.min(0)), np.maximum(hi, pts.max(0))
    pad = 0.05 * float(np.max(hi - lo)) + 0.1
    lo, hi = lo - pad, hi + pad

    read = FrameReader(results, rows, ("node_position", "thread_tension", "contact_force"))

    def frame_traces(row):
        d = read(row)
        pos = d["node_position"]
        seg = _segments_xyz(pos, shown)
        tension = (shown.tension(d["thread_tension"]) if "thread_tension" in d
                   else np.zeros(len(shown.a)))
        color = np.repeat(tension.astype(np.float32), 3)
        touch = (d["contact_force"][shown.net_nodes, 0] > 0 if "contact_force" in d
                 else np.zeros(len(shown.net_nodes), bool)).astype(np.float32)
        net = pos[shown.net_nodes].astype(np.float32)
        cor = pos[shown.corners].astype(np.float32)
        t = float(time[row])
        caption = (f"t = {t:.3f} s, {int(touch.sum())} of {len(touch)} shown nodes on the "
                   f"debris<br>{event_caption(results, t)}")
        return ([dict(type="scatter3d", x=seg[:, 0], y=seg[:, 1], z=seg[:, 2],
                      line=dict(color=color)),
                 dict(type="scatter3d", x=net[:, 0], y=net[:, 1], z=net[:, 2],
                      marker=dict(color=touch)),
                 dict(type="scatter3d", x=cor[:, 0], y=cor[:, 1], z=cor[:, 2])], caption)

    first, caption0 = frame_traces(rows[0])
    k0 = len(traces)
    small = len(shown.net_nodes) > 400
    traces.append(go.Scatter3d(
        x=first[0]["x"], y=first[0]["y"], z=first[0]["z"], mode="lines", name="threads",
        hoverinfo="skip", connectgaps=False,
        line=dict(color=first[0]["line"]["color"], colorscale=TENSION_SCALE, cmin=0.0,
                  cmax=tmax, width=3 if not small else 2, showscale=True,
                  colorbar=dict(title=dict(text="tension (N)"), len=0.6, x=0.88))))
    traces.append(go.Scatter3d(
        x=first[1]["x"], y=first[1]["y"], z=first[1]["z"], mode="markers", name="net nodes",
        text=[f"node {k + 1}" for k in shown.net_nodes],
        hovertemplate="%{text}<br>(%{x:.3f}, %{y:.3f}, %{z:.3f}) m<extra></extra>",
        marker=dict(size=2 if small else 3, color=first[1]["marker"]["color"], cmin=0, cmax=1,
                    colorscale=[[0, "black"], [1, "red"]])))
    traces.append(go.Scatter3d(
        x=first[2]["x"], y=first[2]["y"], z=first[2]["z"], mode="markers", name="corner masses",
        text=[f"node {k + 1} (corner mass)" for k in shown.corners],
        hovertemplate="%{text}<br>(%{x:.3f}, %{y:.3f}, %{z:.3f}) m<extra></extra>",
        marker=dict(size=6, color="royalblue", line=dict(color="black", width=1))))

    def annotation(text):
        return [dict(text=text, x=0.0, y=1.0, xref="paper", yref="paper", xanchor="left",
                     yanchor="top", showarrow=False, align="left", font=dict(size=13))]

    frames, steps = [], []
    moving = moving_debris(results)
    for n, row in enumerate(rows):
        data, caption = (first, caption0) if n == 0 else frame_traces(row)
        moved = []
        if moving:
            # the debris meshes (traces 0 .. k0 - 1) at this sample's poses
            for d in debris_at(results, int(row)):
                pts, _ = debris_mesh(d, center, half)
                moved.append(dict(type="mesh3d", x=pts[:, 0], y=pts[:, 1], z=pts[:, 2]))
        frames.append(go.Frame(name=str(n), data=moved + data,
                               traces=list(range(len(moved))) + [k0, k0 + 1, k0 + 2],
                               layout=dict(annotations=annotation(caption))))
        steps.append(dict(method="animate", label=f"{time[row]:.3f}",
                          args=[[str(n)], dict(mode="immediate", transition=dict(duration=0),
                                               frame=dict(duration=0, redraw=True))]))
    span = hi - lo
    thinned = (f", net thinned to 1 node in {shown.stride} along each side"
               if shown.stride > 1 else "")
    fig = go.Figure(data=traces, frames=frames)
    fig.update_layout(
        title=dict(text=f"tethernet: {run_label(results)} ({len(rows)} frames of "
                        f"{len(time)} samples{thinned})", x=0.5, font=dict(size=15)),
        annotations=annotation(caption0),
        margin=dict(l=0, r=0, t=50, b=0), paper_bgcolor="white",
        modebar=dict(orientation="v"),
        legend=dict(x=0.0, y=0.85),
        scene=dict(xaxis=dict(range=[lo[0], hi[0]], title="X (m)"),
                   yaxis=dict(range=[lo[1], hi[1]], title="Y (m)"),
                   zaxis=dict(range=[lo[2], hi[2]], title="Z (m)"),
                   aspectmode="manual",
                   aspectratio=dict(zip("xyz", (span / span.max()).tolist())),
                   camera=dict(eye=dict(x=1.25, y=-1.25, z=0.9))),
        sliders=[dict(active=0, steps=steps, x=0.08, len=0.9, y=0.02,
                      currentvalue=dict(prefix="t (s) = ", font=dict(size=13)),
                      pad=dict(t=10, b=10))],
        updatemenus=[dict(type="buttons", direction="left", x=0.0, y=0.02, xanchor="left",
                          yanchor="bottom", pad=dict(r=10, t=10), showactive=False, buttons=[
                              dict(label="play", method="animate",
                                   args=[None, dict(mode="immediate", fromcurrent=True,
                                                    transition=dict(duration=0),
                                                    frame=dict(duration=FRAME_MS,
                                                               redraw=True))]),
                              dict(label="pause", method="animate",
                                   args=[[None], dict(mode="immediate",
                                                      transition=dict(duration=0),
                                                      frame=dict(duration=0, redraw=False))]),
                          ])])
    return fig, time[rows], rows


#: run after the plot is made: show the frame named in the URL (#frame=N or #t=SECONDS)
_URL_FRAME_JS = """
var gd = document.getElementById('{plot_id}');
var times = __TIMES__, rows = __ROWS__;
function show(k) {
  k = Math.max(0, Math.min(times.length - 1, k | 0));
  return Plotly.animate(gd, [String(k)], {mode: 'immediate', transition: {duration: 0},
                                          frame: {duration: 0, redraw: true}});
}
function fromUrl() {
  var q = (location.hash || '').replace(/^#/, '') + '&' +
          (location.search || '').replace(/^\\?/, '');
  var m = /(?:^|&)frame=(\\d+)/.exec(q), mt = /(?:^|&)t=([-+0-9.eE]+)/.exec(q);
  if (m) return show(parseInt(m[1], 10));
  if (mt) {
    var t = parseFloat(mt[1]), best = 0;
    for (var i = 1; i < times.length; i++)
      if (Math.abs(times[i] - t) < Math.abs(times[best] - t)) best = i;
    return show(best);
  }
}
window.tethernetView = {times: times, rows: rows, show: show};
window.addEventListener('hashchange', fromUrl);
return fromUrl();
"""


def view(results, out, max_frames: int = MAX_FRAMES, max_side: int = MAX_SIDE) -> Path:
    """Write the interactive viewer of a run to the HTML file ``out`` (parents created).

    Parameters
    ----------
    results : tethernet.Results
    out : str or Path
        HTML file.
    max_frames : int
        Most frames in the page (default 200), evenly spaced in time.
    max_side : int
        Most nodes per side drawn (default 25); bigger nets are drawn on a coarser grid.

    Returns
    -------
    Path
        ``out``.
    """
    fig, times, rows = build_figure(results, max_frames, max_side)
    script = (_URL_FRAME_JS.replace("__TIMES__", json.dumps([round(float(t), 9) for t in times]))
              .replace("__ROWS__", json.dumps([int(r) for r in rows])))
    path = Path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.write_html(path, include_plotlyjs=True, full_html=True, auto_play=False,
                   post_script=script, config=dict(displaylogo=False, scrollZoom=True),
                   default_width="100%", default_height="96vh")
    return path
