"""Helpers shared by every figure: figures without pyplot, node numbers, partial reads.

Figures are built on :class:`matplotlib.figure.Figure` directly and written with the Agg
renderer, so no display and no global backend switch are needed. Node numbers given by users
are the paper's 1-based numbers (docs/model.md §2); arrays are 0-based, so node ``k`` is index ``k -
1``. Time series of a few nodes are read with :meth:`tethernet.Results.read`, never the full arrays,
so that large results files are not loaded whole.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from numbers import Integral
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from ..model.rigid import orientation_of
from ..results import debris_at, net_nodes

#: colours of successive runs in overlays (the first run is always the first colour)
RUN_COLORS = ("tab:blue", "tab:red", "tab:green", "tab:orange", "tab:purple", "tab:brown")
#: line styles of successive nodes that should coincide (symmetric groups)
NODE_STYLES = (dict(ls="-", lw=2.6), dict(ls="--", lw=1.8), dict(ls="-.", lw=1.3),
               dict(ls=":", lw=1.0))
#: capture events (docs/model.md §12): attribute key -> (label, colour, line style)
EVENT_STYLES = {"first_contact": ("first contact", "tab:green", "--"),
                "closure": ("closure", "tab:purple", "-."),
                "reopen": ("re-opening", "tab:brown", ":")}
#: the closing mechanism's events (docs/model.md §14.6), shown where a run has a drawstring
CLOSING_EVENT_STYLES = {"closing_started": ("closing started", "tab:olive", "--"),
                        "mouth_closed": ("mouth closed", "tab:cyan", "-."),
                        "closing_locked": ("closing locked", "tab:gray", ":")}


def event_style(key: str) -> tuple[str, str, str]:
    """(label, colour, line style) of an event."""
    return {**EVENT_STYLES, **CLOSING_EVENT_STYLES}[key]


def shown_events(results) -> dict[str, float | None]:
    """The events a figure shows: the capture events, and the closing mechanism's where the
    run has a drawstring (``closing.enabled``)."""
    closing = results.scenario.closing.enabled
    return {k: t for k, t in results.events.items() if k in EVENT_STYLES or closing}
TIME_LABEL = "t (s)"


# ---------------------------------------------------------------- figures

def new_figure(nrows: int = 1, ncols: int = 1, *, sharex: bool = True,
               panel_size: tuple[float, float] = (5.0, 2.4)):
    """A constrained-layout figure and its ``(nrows, ncols)`` array of axes."""
    fig = Figure(figsize=(panel_size[0] * ncols, panel_size[1] * nrows + 0.6),
                 layout="constrained")
    axes = fig.subplots(nrows, ncols, sharex=sharex, squeeze=False)
    for ax in axes.flat:
        ax.grid(True, alpha=0.3)
    return fig, axes


def save(fig: Figure, out_path: str | Path, dpi: int = 110) -> Path:
    """Write ``fig`` as PNG to ``out_path`` (parents created) and return the path."""
    path = Path(out_path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi, format="png")
    return path


def title(fig: Figure, results, text: str) -> None:
    """Figure title: what it shows, and which run."""
    fig.suptitle(f"{text}\n{run_label(results)}", fontsize=10)


def finish_time_axes(axes, results=None, legend_cols: int = 1) -> None:
    """Label the bottom row with time, mark the capture events on every panel (their
    legend entries on the first panel only) and draw the legend of every labelled panel."""
    for ax in axes[-1, :]:
        ax.set_xlabel(TIME_LABEL)
    for i, ax in enumerate(axes.flat):
        if results is not None:
            mark_events(ax, results, label=(i == 0))
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7, ncols=legend_cols)


def mark_events(ax, results, label: bool = True) -> None:
    """Vertical lines at the first contact, closure and re-opening (docs/model.md §12), where
    known."""
    for key, t in shown_events(results).items():
        if t is None:
            continue
        name, color, ls = event_style(key)
        ax.axvline(t, color=color, ls=ls, lw=1.0, label=f"{name} {t:.3f} s" if label else None)


# ---------------------------------------------------------------- runs

def run_label(results) -> str:
    """Short name of a run: scenario, and its contact models if it has debris."""
    s = results.scenario
    if not s.debris:
        return s.name
    friction = "no friction" if s.contact.friction == "none" else s.contact.friction
    return f"{s.name}, {s.contact.normal}, {friction}"


def model_label(results) -> str:
    """Label of a run in an overlay: its normal and friction models."""
    s = results.scenario
    friction = "no friction" if s.contact.friction == "none" else s.contact.friction
    return f"{s.contact.normal}, {friction}"


def collect_runs(results, others=None, label: str | None = None) -> list[tuple[str, object]]:
    """``[(label, results), *others]`` for overlays; ``others`` is a list of
    ``(label, Results)`` pairs (a bare Results gets its model label)."""
    runs = [(label or model_label(results), results)]
    for item in others or ():
        runs.append(item if isinstance(item, tuple) else (model_label(item), item))
    return runs


# ---------------------------------------------------------------- node numbers

def node_total(results) -> int:
    """Number of nodes: net nodes, corner masses and a chained net's interior nodes."""
    return len(results.net["node_mass"])


def nodes_per_side(results) -> int:
    return int(np.asarray(results.net["nodes_per_side"]).reshape(-1)[0])


def thread_segments(results) -> int:
    """Segments per thread (``net.thread_segments``; 1 in files written before chains)."""
    if "thread_segments" not in results.net:
        return 1
    return int(np.asarray(results.net["thread_segments"]).reshape(-1)[0])


def corner_mass_mask(results) -> np.ndarray:
    """(N,) bool: the four corner masses, 0-based ``Ns^2 .. Ns^2 + 3``; a chained net's
    interior nodes, numbered after them (docs/model.md §14.5), are net nodes."""
    mask = np.zeros(node_total(results), bool)
    mask[net_nodes(results)[1]] = True
    return mask


def node_indices(results, nodes) -> list[int]:
    """0-based indices of the paper's 1-based node numbers ``nodes``; ValueError if any is
    not an integer in ``1 .. node_total``."""
    n, ns2 = node_total(results), nodes_per_side(results) ** 2
    if isinstance(nodes, Integral):
        nodes = [nodes]
    nodes = list(nodes)
    if not nodes:
        raise ValueError(f"no node numbers given; allowed: 1 to {n}")
    for k in nodes:
        if isinstance(k, bool) or not isinstance(k, Integral) or not 1 <= k <= n:
            raise ValueError(f"node {k!r} does not exist: node numbers are the paper's "
                             f"1-based numbers, 1 to {n} (net nodes 1 to {ns2}, then the "
                             f"corner masses" + (", then the threads' interior nodes)"
                                                 if n > ns2 + 4 else ")"))
    return [int(k) - 1 for k in nodes]


def one_node(results, nodes, default: int) -> int:
    """The single 0-based node of a one-node figure (``default`` is 0-based too)."""
    if nodes is None:
        return default
    idx = node_indices(results, nodes)
    if len(idx) != 1:
        raise ValueError(f"this figure takes one node, got {len(idx)}: {list(nodes)}")
    return idx[0]


def corner_nodes(ns: int) -> list[int]:
    """0-based corner nodes of the net: 1, Ns, Ns^2-Ns+1, Ns^2 in paper numbering."""
    return [0, ns - 1, ns * ns - ns, ns * ns - 1]


def inner_corner_nodes(ns: int) -> list[int]:
    """0-based nodes one in from each corner along the diagonals (8, 11, 26, 29 for Ns=6)."""
    return list(dict.fromkeys([ns + 1, 2 * ns - 2, ns * ns - 2 * ns + 1, ns * ns - ns - 2]))


def diagonal_nodes(ns: int, count: int) -> list[int]:
    """0-based nodes on the main diagonal from node 1 inwards (1, 8, 15 for Ns=6)."""
    return [r * (ns + 1) for r in range(min(count, (ns + 1) // 2))]


def node_name(results, k: int) -> str:
    """``"node 15"``, ``"node 37 (corner mass)"``, ``"node 41 (interior of thread 1)"``,
    ``"node 105 (tether)"`` or ``"node 110 (chaser)"`` for 0-based index ``k``."""
    ns2 = nodes_per_side(results) ** 2
    own, _, chaser = net_nodes(results)
    if k < ns2:
        return f"node {k + 1}"
    if k < ns2 + 4:
        return f"node {k + 1} (corner mass)"
    if k < own:
        thread = (k - ns2 - 4) // (thread_segments(results) - 1) + 1
        return f"node {k + 1} (interior of thread {thread})"
    return f"node {k + 1} ({'chaser' if k == chaser else 'tether'})"


# ---------------------------------------------------------------- partial reads

def read_nodes(results, name: str, idx: list[int], rows=slice(None)) -> np.ndarray:
    """``/samples/name[rows][:, idx]`` in the order of ``idx``, read in one h5py selection
    (h5py wants increasing, distinct indices, so they are sorted first)."""
    order = sorted(set(idx))
    data = results.read(name, (rows, order))
    return data[:, [order.index(k) for k in idx]]


def time_slice(time: np.ndarray, t0: float, t1: float) -> slice:
    """Sample rows with ``t0 <= time <= t1`` (``time`` is increasing)."""
    return slice(int(np.searchsorted(time, t0, "left")), int(np.searchsorted(time, t1, "right")))


def window_rows(time: np.ndarray, window) -> slice:
    """Sample rows inside ``window = (t0, t1)`` in s (every row for ``None``)."""
    if window is None:
        return slice(None)
    try:
        t0, t1 = map(float, window)
    except (TypeError, ValueError):
        raise ValueError(f"window must be (t0, t1) in s, got {window!r}") from None
    rows = time_slice(time, t0, t1)
    if not t0 < t1 or rows.stop <= rows.start:
        span = f"{time[0]:g} to {time[-1]:g} s" if len(time) else "no samples"
        raise ValueError(f"window {window!r} holds no samples: the run has {span}")
    return rows


def nearest_sample(time: np.ndarray, t: float) -> int:
    """Row of the sample nearest to ``t``; ValueError if ``t`` is outside the run."""
    if len(time) == 0:
        raise ValueError("the results file has no samples")
    slack = 0.5 * (time[-1] - time[0]) / max(len(time) - 1, 1) + 1e-12
    if not time[0] - slack <= t <= time[-1] + slack:
        raise ValueError(f"time {t} s is outside the run ({time[0]:g} to {time[-1]:g} s)")
    return int(np.argmin(np.abs(time - t)))


# ---------------------------------------------------------------- contact events

@dataclass(frozen=True)
class Impact:
    """One node-debris contact from the event log (times in s, force in N)."""

    onset: float
    end: float
    peak_force: float
    peak_time: float
    debris: int
    face: int


def debris_contacts(results, k: int) -> list[Impact]:
    """Node-debris contacts of 0-based node ``k`` in onset order (contacts still going on at
    the end of the run get ``end`` = the last sample time)."""
    ev = results.contact_events
    sel = np.flatnonzero((ev["body_a"] == k + 1) & (ev["body_b"] < 0))
    sel = sel[np.argsort(ev["onset_s"][sel], kind="stable")]
    t_last = float(results.time[-1]) if len(results.time) else math.nan
    return [Impact(float(ev["onset_s"][i]),
                   float(ev["end_s"][i]) if np.isfinite(ev["end_s"][i]) else t_last,
                   float(ev["peak_normal_force"][i]), float(ev["peak_time_s"][i]),
                   int(ev["debris"][i]), int(-ev["body_b"][i])) for i in sel]


def mark_impact_peaks(ax, impacts: list[Impact], color: str, label: str | None = None,
                      t_offset: float = 0.0, t_scale: float = 1.0) -> None:
    """Stars at the event log's peak normal forces, recorded at every accepted step, so that
    impacts shorter than the output interval are not missed."""
    if impacts:
        ax.plot([(i.peak_time - t_offset) * t_scale for i in impacts],
                [i.peak_force for i in impacts], "*", color=color, ms=8, mec="k", mew=0.4,
                label=label, zorder=5)


# ---------------------------------------------------------------- geometry

def unit(v) -> np.ndarray:
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def perpendicular_basis(a) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors completing the unit vector ``a`` to a right-handed frame."""
    a = unit(a)
    ref = np.array([1.0, 0.0, 0.0]) if abs(a[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = unit(np.cross(a, ref))
    return u, np.cross(a, u)


def tangent_bases(results, positions: np.ndarray, k: int, debris_index: int, rows=None):
    """Contact normal ``n`` and the tangent directions ``t1``, ``t2`` of the stored
    ``contact_force`` components (SAMPLE_FIELDS: the body axis on a cylinder's lateral face and
    rims, else frame X; t2 = n x t1) for node ``k`` at each row of ``positions`` (rows, 3),
    against debris ``debris_index`` (at its pose of the sample ``rows``, when given); each
    result is (rows, 3)."""
    from types import SimpleNamespace

    from ..kernels import geometry
    from ..kernels.steppers.common import tangent_basis
    from ..model.system import contact_at, shape_arrays

    debris = results.scenario.debris
    shaped = SimpleNamespace(**shape_arrays(debris, geometry.CLOSEST_POINT))
    radius = float(results.net["node_radius"][k])
    n = np.empty_like(positions)
    t1 = np.empty_like(positions)
    t2 = np.empty_like(positions)
    for row, p in enumerate(np.asarray(positions, float)):
        d = (debris_at(results, int(rows[row])) if rows is not None else debris)[debris_index]
        q = orientation_of(d.axis, d.x_axis)
        _, nx, ny, nz, face = contact_at(shaped, debris_index, 0, p, radius, d.center, q)
        n[row] = nx, ny, nz
        basis = tangent_basis(nx, ny, nz, face, *unit(d.axis))
        t1[row], t2[row] = basis[:3], basis[3:]
    return n, t1, t2


def debris_points(debris, center_hint: np.ndarray, half_size: float) -> np.ndarray:
    """Points bounding each debris body, for the axis limits of 3-D views (a ground plane
    contributes the point of the plane nearest to ``center_hint``)."""
    from ..views._common import debris_mesh

    pts = []
    for d in debris:
        c, a = np.asarray(d.center, float), unit(d.axis)
        if d.type == "ground":
            pts.append(center_hint - np.dot(center_hint - c, a) * a)
        else:
            pts.extend(debris_mesh(d, center_hint, half_size, segments=8)[0])
    return np.array(pts).reshape(-1, 3)


def draw_debris(ax, debris, center_hint: np.ndarray, half_size: float) -> list:
    """Draw the debris on a 3-D axes: a cylinder (lateral surface and caps), another body's
    triangulated surface, or a square patch of ground plane of half-side ``half_size`` under
    ``center_hint``; return the artists."""
    artists = []
    for d in debris:
        c, a = np.asarray(d.center, float), unit(d.axis)
        u, v = perpendicular_basis(a)
        ang = np.linspace(0, 2 * np.pi, 41)
        ring = np.cos(ang)[:, None] * u + np.sin(ang)[:, None] * v  # (41, 3)
        if d.type == "cylinder":
            s = np.array([-0.5, 0.5]) * d.height
            side = c + d.radius * ring[None, :, :] + s[:, None, None] * a  # (2, 41, 3)
            artists.append(ax.plot_surface(*np.moveaxis(side, -1, 0), color="0.55", alpha=0.35,
                                           linewidth=0, shade=True))
            r = np.array([0.0, d.radius])
            for cap in s:
                disk = c + cap * a + r[:, None, None] * ring[None, :, :]
                artists.append(ax.plot_surface(*np.moveaxis(disk, -1, 0), color="0.45",
                                               alpha=0.35, linewidth=0))
                artists += ax.plot(*(c + cap * a + d.radius * ring).T, color="0.3", lw=0.6)
        elif d.type != "ground":
            from mpl_toolkits.mplot3d.art3d import Poly3DCollection

            from ..views._common import debris_mesh

            pts, tri = debris_mesh(d, center_hint, half_size)
            artists.append(ax.add_collection3d(Poly3DCollection(
                pts[tri], facecolor="0.55", edgecolor="0.35", linewidths=0.2, alpha=0.35)))
        else:
            o = center_hint - np.dot(center_hint - c, a) * a
            g = np.linspace(-half_size, half_size, 2)
            plane = o + g[:, None, None] * u + g[None, :, None] * v
            artists.append(ax.plot_surface(*np.moveaxis(plane, -1, 0), color="tan", alpha=0.3,
                                           linewidth=0))
    return artists
