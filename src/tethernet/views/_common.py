"""What the animation, the HTML viewer and the exports share: which samples to show, reading
them a few at a time, the extent and tension scale of a run, and the debris as triangles.

Samples are read with :meth:`tethernet.Results.read` in small blocks of rows, never as the
full ``(samples, nodes, 3)`` arrays, so that a 6561-node run is shown without loading it whole.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..plots.common import event_style, perpendicular_basis, shown_events, unit

#: rows read from the file at once
BLOCK_ROWS = 16


def sample_times(results, need=("node_position",)) -> np.ndarray:
    """Sample times of a run, s; ValueError if it has no samples or lacks a dataset of
    ``need`` (``output.record`` may leave datasets out; the thread tension, velocities and
    contact forces are optional everywhere here: shown as 0 or left out when missing)."""
    missing = [n for n in need if n not in results.sample_names]
    if missing:
        raise ValueError(f"{results.path} has no {', '.join(missing)} samples (the run's "
                         "output.record left them out)")
    time = np.asarray(results.time, float)
    if len(time) == 0:
        raise ValueError(f"{results.path} has no samples to show")
    return time


def nearest_rows(time: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """Row of the sample nearest to each of ``targets`` (``time`` increasing)."""
    idx = np.clip(np.searchsorted(time, targets), 1, max(len(time) - 1, 1))
    if len(time) == 1:
        return np.zeros(len(targets), dtype=np.int64)
    left = time[idx - 1]
    right = time[idx]
    return np.where(np.abs(targets - left) <= np.abs(right - targets), idx - 1, idx).astype(
        np.int64)


def pick_rows(time: np.ndarray, fps: float, speed: float | None = None,
              max_frames: int = 400) -> tuple[np.ndarray, float]:
    """Sample rows shown by a movie of ``fps`` frames per wall second that plays ``speed``
    simulated seconds per wall second.

    Frame ``k`` shows the sample nearest to ``t0 + k speed / fps`` (a sample is repeated
    where the movie is slower than the output interval, so the movie keeps the run's time
    scale); the last sample is always the last frame. Without ``speed`` the movie plays in
    real time (``speed = 1``), or faster where real time would need more than
    ``max_frames`` frames. Returns the rows and the speed used.
    """
    if not fps > 0:
        raise ValueError(f"fps must be positive, got {fps}")
    span = float(time[-1] - time[0])
    if speed is None:
        speed = 1.0
        if span * fps / speed + 1 > max_frames:
            speed = span * fps / max(max_frames - 1, 1)
    elif not speed > 0:
        raise ValueError(f"speed must be positive (simulated s per wall s), got {speed}")
    count = int(math.floor(span * fps / speed + 1e-9)) + 1
    if count > 20000:
        raise ValueError(f"{count} frames at speed {speed:g} and {fps:g} fps for "
                         f"{span:g} s of run: raise --speed or lower --fps")
    rows = nearest_rows(time, time[0] + np.arange(count) * speed / fps)
    if rows[-1] != len(time) - 1:
        rows = np.append(rows, len(time) - 1)
    return rows, float(speed)


def even_rows(count: int, max_frames: int) -> np.ndarray:
    """At most ``max_frames`` rows evenly spread over ``count`` samples, first and last
    included."""
    if count <= max_frames:
        return np.arange(count)
    return np.unique(np.round(np.linspace(0, count - 1, max(max_frames, 2))).astype(np.int64))


class FrameReader:
    """Sample rows of a few fields, read from the file in blocks of ``block`` of the rows
    to be shown (in the order they are asked for), keeping only the current block."""

    def __init__(self, results, rows, fields=("node_position", "thread_tension"),
                 block: int = BLOCK_ROWS):
        self.results = results
        self.fields = [f for f in fields if f in results.sample_names]
        self.order = np.unique(np.asarray(rows, dtype=np.int64))
        self.block = block
        self._rows: dict[int, int] = {}
        self._data: dict[str, np.ndarray] = {}

    def __call__(self, row: int) -> dict[str, np.ndarray]:
        row = int(row)
        if row not in self._rows:
            start = int(np.searchsorted(self.order, row))
            if start == len(self.order) or self.order[start] != row:
                self.order = np.unique(np.append(self.order, row))
                start = int(np.searchsorted(self.order, row))
            chunk = self.order[start:start + self.block]
            sel = slice(int(chunk[0]), int(chunk[-1]) + 1) if (
                chunk[-1] - chunk[0] + 1 == len(chunk)) else list(map(int, chunk))
            self._data = {f: self.results.read(f, sel) for f in self.fields}
            self._rows = {int(r): i for i, r in enumerate(chunk)}
        i = self._rows[row]
        return {f: d[i] for f, d in self._data.items()}


def scan(results, rows, nodes=None) -> dict:
    """One pass over the shown rows: the bounding box of the nodes (or of ``nodes``, 0-based
    indices) and a tension scale (the largest 99th percentile of the thread tensions of any
    shown sample, so that a single spike does not wash out the colours; 1 N if all slack)."""
    read = FrameReader(results, rows)
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    tmax = 0.0
    for row in np.unique(rows):
        d = read(row)
        p = d["node_position"] if nodes is None else d["node_position"][nodes]
        lo = np.minimum(lo, p.min(0))
        hi = np.maximum(hi, p.max(0))
        if "thread_tension" in d and d["thread_tension"].size:
            tmax = max(tmax, float(np.percentile(d["thread_tension"], 99)))
    return {"lo": lo, "hi": hi, "tension_max": tmax if tmax > 0 else 1.0}


def debris_extent(debris, lo: np.ndarray, hi: np.ndarray, margin: float = 0.5):
    """Centre and half-side of the ground patch drawn under the net's bounding box."""
    center = 0.5 * (lo + hi)
    half = 0.5 * float(np.max(hi - lo)) + margin
    return center, half


def debris_mesh(d, center_hint: np.ndarray, half_size: float, segments: int = 40):
    """Triangulated surface of one debris body at its pose: ``(points (P, 3), triangles
    (F, 3))``.

    A closed body is its shape's surface (model/shapes.py: a cylinder with ``segments``
    around, a sphere, a box, a mesh) turned and moved to ``center``, ``axis`` and ``x_axis``;
    a ground plane is the square of half-side ``half_size`` of the plane under
    ``center_hint``.
    """
    from ..model import shapes
    from ..model.rigid import orientation_of, rotation_matrix

    c, a = np.asarray(d.center, float), unit(d.axis)
    if d.type != "ground":
        pts, tri = shapes.surface(d, segments)
        turn = rotation_matrix(orientation_of(d.axis, d.x_axis))
        return c + pts @ turn.T, tri
    u, v = perpendicular_basis(a)
    o = center_hint - np.dot(center_hint - c, a) * a
    corners = np.array([o + half_size * (su * u + sv * v)
                        for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1))])
    return corners, np.array([[0, 1, 2], [0, 2, 3]], dtype=np.int64)


def event_states(results, t: float) -> list[tuple[str, str, float | None, bool]]:
    """``(key, label, event time or None, reached by t)`` of the capture events."""
    out = []
    for key, t_ev in shown_events(results).items():
        label = event_style(key)[0]
        out.append((key, label, t_ev, t_ev is not None and t >= t_ev - 1e-12))
    return out


def event_caption(results, t: float) -> str:
    """``"first contact 1.823 s, no closure, ..."``: the events reached by ``t``, and those
    to come or absent."""
    parts = []
    for _, label, t_ev, reached in event_states(results, t):
        if t_ev is None:
            parts.append(f"no {label}")
        elif reached:
            parts.append(f"{label} at {t_ev:.3f} s")
        else:
            parts.append(f"{label} at {t_ev:.3f} s (to come)")
    return ", ".join(parts)


def default_out(results, name: str) -> Path:
    """``name`` beside the results file."""
    return Path(results.path).with_name(name)
