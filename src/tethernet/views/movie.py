"""Movies of a run: the net in 3-D, threads coloured by tension, the debris, time and events.

>>> import tethernet
>>> from tethernet.views import animate
>>> animate(tethernet.load("runs/capture/results.h5"), "capture.mp4", speed=0.5)

MP4 is encoded by the ffmpeg that the ``imageio-ffmpeg`` wheel bundles (H.264, yuv420p, plays
everywhere); GIF needs no binary (Pillow). Frames are read from the file a few at a time
(:class:`~tethernet.views._common.FrameReader`), so large nets animate without loading the
run whole. The figure is built without pyplot (Agg canvas), so no display is needed.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import Collection
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator
from mpl_toolkits.mplot3d.art3d import Line3DCollection

from ..plots.common import (EVENT_STYLES, corner_mass_mask, debris_points, draw_debris,
                            nodes_per_side, run_label)
from ..results import debris_at, moving_debris
from ._common import FrameReader, debris_extent, event_states, pick_rows, sample_times, scan

#: --view name -> (elevation, azimuth, projection, zoom): side looks along +Y, top down -Z
VIEWS = {"iso": (24.0, -58.0, "persp", 1.0), "side": (0.0, -90.0, "ortho", 1.35),
         "top": (90.0, -90.0, "ortho", 1.1)}
#: the axis seen end-on in each view (its ticks are hidden)
DEPTH_AXIS = {"iso": None, "side": "y", "top": "z"}
#: colour map of thread tension (0 N = slack)
TENSION_CMAP = "viridis"
FIGSIZE = (8.0, 6.0)


class NetAnimation:
    """A figure of the net that :meth:`draw` sets to one frame after another.

    Parameters
    ----------
    results : tethernet.Results
    rows : sequence of int
        Sample row shown by each frame.
    view : str
        ``"iso"``, ``"side"`` or ``"top"`` (:data:`VIEWS`).
    dpi : float
        Pixels per inch of the rendered frames (the figure is 8 x 6 in, sized to an even
        number of pixels each way, as H.264 wants).
    """

    def __init__(self, results, rows, view: str = "iso", dpi: float = 100.0):
        if view not in VIEWS:
            raise ValueError(f"view must be one of {sorted(VIEWS)}, got {view!r}")
        self.results = results
        self.rows = np.asarray(rows, dtype=np.int64)
        self.time = sample_times(results)
        self.dpi = float(dpi)
        self.ns2 = nodes_per_side(results) ** 2
        self.corner = corner_mass_mask(results)
        ti = np.asarray(results.net["thread_i"], np.int64) - 1
        tj = np.asarray(results.net["thread_j"], np.int64) - 1
        self.ends = (ti, tj)
        self.read = FrameReader(results, self.rows,
                                ("node_position", "thread_tension", "contact_force"))
        ext = scan(results, self.rows)
        self.tension_max = ext["tension_max"]
        debris = results.scenario.debris
        lo, hi = ext["lo"], ext["hi"]
        center, half = debris_extent(debris, lo, hi)
        if debris:
            pts = np.vstack([lo, hi, debris_points(debris, center, half)])
            lo, hi = pts.min(0), pts.max(0)
        pad = 0.05 * float(np.max(hi - lo)) + 0.1
        lo, hi = lo - pad, hi + pad

        w, h = (2 * round(s * self.dpi / 2) for s in FIGSIZE)  # even pixel sizes
        fig = Figure(figsize=(w / self.dpi, h / self.dpi), dpi=self.dpi)
        FigureCanvasAgg(fig)
        elev, azim, proj, zoom = VIEWS[view]
        ax = fig.add_axes((0.0, 0.07, 0.86, 0.83), projection="3d", proj_type=proj)
        # a moving body is drawn again at every frame (draw), a fixed one once
        self.moving = moving_debris(results)
        self.debris_view = (center, half)
        self.debris_artists = draw_debris(ax, debris, center, half) if debris else []
        self.norm = Normalize(0.0, self.tension_max)
        self.threads = Line3DCollection(np.zeros((len(ti), 2, 3)), cmap=TENSION_CMAP,
                                        norm=self.norm, linewidths=1.0 if len(ti) < 2000
                                        else 0.5)
        self.threads.set_array(np.zeros(len(ti)))
        ax.add_collection3d(self.threads)
        # node markers: smaller on bigger nets, none past 2500 nodes (the threads show them)
        small = 3.0 if self.ns2 < 400 else 1.2 if self.ns2 <= 2500 else 0.0
        (self.net_nodes,) = ax.plot([], [], [], "o", ls="", ms=small, color="k", zorder=3)
        (self.corners,) = ax.plot([], [], [], "o", ls="", ms=6, color="tab:blue", mec="k",
                                  mew=0.6, zorder=4)
        (self.touching,) = ax.plot([], [], [], "o", ls="", ms=max(small, 1.2) + 2,
                                   color="tab:red", zorder=5)
        ax.set(xlim=(lo[0], hi[0]), ylim=(lo[1], hi[1]), zlim=(lo[2], hi[2]),
               xlabel="X (m)", ylabel="Y (m)", zlabel="Z (m)")
        ax.set_box_aspect(hi - lo, zoom=zoom)
        ax.view_init(elev, azim)
        ax.tick_params(labelsize=7)
        for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
            axis.set_major_locator(MaxNLocator(5))
        depth = DEPTH_AXIS[view]
        if depth is not None:
            getattr(ax, f"set_{depth}ticks")([])
            getattr(ax, f"set_{depth}label")("")
        cax = fig.add_axes((0.87, 0.2, 0.025, 0.6))
        fig.colorbar(self.threads, cax=cax, extend="max").set_label("thread tension (N)",
                                                                    fontsize=8)
        cax.tick_params(labelsize=7)
        fig.text(0.02, 0.965, run_label(results), fontsize=10, va="top")
        self.clock = fig.text(0.02, 0.925, "", fontsize=10, va="top", family="monospace")
        self.event_texts = {}
        x = 0.02
        for key, (_, color, _) in EVENT_STYLES.items():
            self.event_texts[key] = fig.text(x, 0.03, "", fontsize=9, color=color)
            x += 0.32
        self.fig, self.ax = fig, ax
        self.frame = None
        self._background = None  # the static pixels (render), saved at the first frame

    def __len__(self) -> int:
        return len(self.rows)

    def draw(self, i: int) -> list:
        """Set the artists to frame ``i`` (sample ``rows[i]``) and return them."""
        row = int(self.rows[i])
        d = self.read(row)
        pos = d["node_position"]
        ti, tj = self.ends
        self.threads.set_segments(np.stack([pos[ti], pos[tj]], axis=1))
        tension = d.get("thread_tension", np.zeros(len(ti)))
        self.threads.set_array(np.asarray(tension, float))
        self.net_nodes.set_data_3d(*pos[~self.corner].T)
        self.corners.set_data_3d(*pos[self.corner].T)
        if "contact_force" in d:
            touch = pos[d["contact_force"][:, 0] > 0]
        else:
            touch = np.zeros((0, 3))
        self.touching.set_data_3d(*touch.T)
        if self.moving:
            for artist in self.debris_artists:
                artist.remove()
            self.debris_artists = draw_debris(self.ax, debris_at(self.results, row),
                                              *self.debris_view)
            for artist in self.debris_artists:
                artist.set_animated(self._background is not None)
        t = float(self.time[row])
        self.clock.set_text(f"t = {t:7.3f} s   {len(touch):4d} nodes on the debris")
        for key, label, t_ev, reached in event_states(self.results, t):
            if key not in self.event_texts:  # the caption's row holds the capture events
                continue
            color = EVENT_STYLES[key][1]
            txt = self.event_texts[key]
            if t_ev is None:
                txt.set_text(f"no {label}")
                txt.set(color="0.6", fontweight="normal")
            else:
                txt.set_text(f"{label} {t_ev:.3f} s" + ("" if reached else " (to come)"))
                txt.set(color=color if reached else "0.6",
                        fontweight="bold" if reached else "normal")
        self.frame = i
        return [self.threads, self.net_nodes, self.corners, self.touching, self.clock,
                *self.event_texts.values(), *(self.debris_artists if self.moving else [])]

    def frame_data(self) -> dict:
        """What the artists show now: ``node_position`` (nodes, 3) read back from the node
        markers (net nodes, then corner masses), ``tension`` (threads,) from the thread
        colours, ``time`` (s) and the caption text."""
        net = np.array(self.net_nodes.get_data_3d(), float).T.reshape(-1, 3)
        corners = np.array(self.corners.get_data_3d(), float).T.reshape(-1, 3)
        return {"node_position": np.vstack([net, corners]),
                "tension": np.asarray(self.threads.get_array(), float),
                "time": float(self.time[self.rows[self.frame]]),
                "caption": self.clock.get_text(),
                "events": [t.get_text() for t in self.event_texts.values()]}

    def _moving_artists(self) -> list:
        return [self.threads, self.net_nodes, self.corners, self.touching, *self.debris_artists,
                self.clock, *self.event_texts.values()]

    def render(self) -> np.ndarray:
        """The current frame as an RGBA array (height, width, 4), the pixels of a full draw.

        The first call draws the figure without the artists that change (the net, the debris,
        the caption: ``set_animated``, which a draw leaves out) and keeps those pixels; every
        call then puts them back and draws the changing artists over them, in the order a
        full draw of the 3-D axes gives them (the view is fixed): the collections sorted by
        their projected depth, far to near, as ``Axes3D.draw`` does, then all by z-order.
        The axes, their ticks and labels, the colour bar and the title are drawn once."""
        canvas = self.fig.canvas
        if self._background is None:
            for artist in self._moving_artists():
                artist.set_animated(True)
            canvas.draw()
            self._background = canvas.copy_from_bbox(self.fig.bbox)
        else:
            canvas.restore_region(self._background)
        ax = self.ax
        ax.M = ax.get_proj()
        ax.invM = np.linalg.inv(ax.M)
        depth_sorted = [a for a in ax.get_children()
                        if (a in ax.collections or a in ax.patches) and a.get_visible()]
        collection_z = patch_z = max(axis.get_zorder()
                                     for axis in (ax.xaxis, ax.yaxis, ax.zaxis)) + 1
        for artist in sorted(depth_sorted, key=lambda a: a.do_3d_projection(), reverse=True):
            if isinstance(artist, Collection):
                artist.zorder, collection_z = collection_z, collection_z + 1
            else:
                artist.zorder, patch_z = patch_z, patch_z + 1
        moving = set(self._moving_artists())
        for artist in sorted((a for a in ax.get_children() if a in moving),
                             key=lambda a: a.get_zorder()):
            ax.draw_artist(artist)
        for artist in sorted((a for a in self.fig.texts if a in moving),
                             key=lambda a: a.get_zorder()):
            self.fig.draw_artist(artist)
        return np.asarray(canvas.buffer_rgba()).copy()


class GifWriter:
    """Animated GIF through Pillow alone. Each frame is reduced to a 256-colour palette as it
    is added (a quarter of the memory of matplotlib's PillowWriter, which keeps RGBA)."""

    def __init__(self, path: Path, fps: float):
        self.path, self.fps = path, fps
        self._frames = []

    def add_frame(self, rgba: np.ndarray) -> None:
        """Append a frame given as an RGBA array (``NetAnimation.render``)."""
        from PIL import Image

        img = Image.fromarray(np.ascontiguousarray(rgba[..., :3]))
        self._frames.append(img.quantize(colors=255, method=Image.Quantize.MEDIANCUT))

    def close(self) -> None:
        if self._frames:
            first, *rest = self._frames
            first.save(self.path, save_all=True, append_images=rest,
                       duration=int(round(1000 / self.fps)), loop=0, optimize=False)
        self._frames = []


class Mp4Writer:
    """H.264 MP4 (yuv420p, constant quality 23: plays everywhere) by the ffmpeg that the
    ``imageio-ffmpeg`` wheel bundles, fed the frames' RGBA pixels."""

    def __init__(self, path: Path, fps: float, size: tuple[int, int]):
        import imageio_ffmpeg

        self._frames = imageio_ffmpeg.write_frames(
            str(path), size, pix_fmt_in="rgba", pix_fmt_out="yuv420p", fps=fps,
            codec="libx264", quality=None, macro_block_size=2, output_params=["-crf", "23"])
        self._frames.send(None)  # starts ffmpeg

    def add_frame(self, rgba: np.ndarray) -> None:
        self._frames.send(np.ascontiguousarray(rgba).tobytes())

    def close(self) -> None:
        self._frames.close()


def _check_movie_file(path: Path) -> None:
    """``.gif``, or ``.mp4`` with imageio-ffmpeg installed: else a ValueError that says so."""
    suffix = path.suffix.lower()
    if suffix == ".mp4":
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError:
            raise ValueError("MP4 needs the imageio-ffmpeg package (pip install "
                             "'tethernet[views]'); or write a .gif") from None
    elif suffix != ".gif":
        raise ValueError(f"the movie file must end in .mp4 or .gif, got {path.name!r}")


def animate(results, out, fps: float = 20.0, speed: float | None = None, view: str = "iso",
            dpi: float | None = None, max_frames: int = 400, progress=None) -> Path:
    """Write a movie of a run (MP4 or GIF, by the suffix of ``out``).

    Parameters
    ----------
    results : tethernet.Results
    out : str or Path
        ``.mp4`` or ``.gif`` file (parents created).
    fps : float
        Frames per second of the movie.
    speed : float, optional
        Simulated seconds per wall second (0.25: four times slower than real time). Default:
        real time, or faster where that would take more than ``max_frames`` frames.
    view : str
        ``"iso"``, ``"side"`` (looking along +Y) or ``"top"`` (looking down -Z).
    dpi : float, optional
        Resolution of the 8 x 6 in frames (default 100 for MP4, 800 x 600 pixels; 80 for GIF).
    max_frames : int
        Cap on the number of frames when ``speed`` is not given.
    progress : callable, optional
        Called with (frames done, frames in all) after each frame.

    Returns
    -------
    Path
        ``out``.
    """
    path = Path(out)
    _check_movie_file(path)
    gif = path.suffix.lower() == ".gif"
    if dpi is None:
        dpi = 80.0 if gif else 100.0
    rows, _ = pick_rows(sample_times(results), fps, speed, max_frames)
    anim = NetAnimation(results, rows, view=view, dpi=dpi)
    path.parent.mkdir(parents=True, exist_ok=True)
    writer = (GifWriter(path, fps) if gif
              else Mp4Writer(path, fps, anim.fig.canvas.get_width_height()))
    try:
        for i in range(len(anim)):
            anim.draw(i)
            writer.add_frame(anim.render())  # drawn over the static pixels
            if progress is not None:
                progress(i + 1, len(anim))
    finally:
        writer.close()
    return path
