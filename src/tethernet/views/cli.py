"""The ``animate``, ``view`` and ``export`` subcommands of ``tethernet``.

The main parser registers them with ``add_cli(subparsers)``; each sets ``func`` to a handler
``fn(args) -> int`` that prints the files it wrote. The view packages (plotly, meshio,
imageio-ffmpeg) are imported only when a command runs; a missing one is reported as a
ValueError naming the package.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def _progress(label: str):
    """A tqdm bar on a terminal, nothing otherwise; returns (update(done, total), close)."""
    if not sys.stderr.isatty():
        return None, lambda: None
    from tqdm import tqdm

    state = {}

    def update(done: int, total: int) -> None:
        bar = state.get("bar")
        if bar is None:
            bar = state["bar"] = tqdm(total=total, unit="frame", desc=label, leave=False)
        bar.n = done
        bar.refresh()

    return update, lambda: state.get("bar") and state["bar"].close()


def _load(path, what: str):
    from ..results import load

    results = load(path)
    results.require_samples(what)
    return results


def cmd_animate(args) -> int:
    from .movie import animate

    results = _load(args.results, "animate")
    out = Path(args.out) if args.out else Path(args.results).with_name("animation.mp4")
    update, close = _progress("animate")
    try:
        path = animate(results, out, fps=args.fps, speed=args.speed, view=args.view,
                       dpi=args.dpi, max_frames=args.max_frames, progress=update)
    finally:
        close()
    print(path)
    return 0


def cmd_view(args) -> int:
    from .viewer import view

    results = _load(args.results, "view")
    out = Path(args.out) if args.out else Path(args.results).with_name("view.html")
    print(view(results, out, max_frames=args.max_frames, max_side=args.max_side))
    return 0


def cmd_export(args) -> int:
    from .export import export_mat, export_vtk

    results = _load(args.results, "export")
    here = Path(args.results).parent
    if args.format == "vtk":
        update, close = _progress("export")
        try:
            path = export_vtk(results, Path(args.out) if args.out else here / "paraview",
                              every=args.every, progress=update)
        finally:
            close()
    else:
        out = Path(args.out) if args.out else here
        if out.suffix.lower() != ".mat":
            out = out / f"{results.scenario.name}.mat"
        path = export_mat(results, out, every=args.every)
    print(path)
    return 0


def _positive(kind):
    def parse(text):
        value = kind(text)
        if not value > 0:
            raise argparse.ArgumentTypeError(f"must be positive, got {text}")
        return value
    return parse


def add_cli(subparsers) -> None:
    """Register ``animate``, ``view`` and ``export`` on the main parser's subparsers (the
    choices of ``--view`` are checked by :func:`animate`, so that the parser loads no
    matplotlib)."""

    a = subparsers.add_parser(
        "animate", help="movie of a run (MP4 or GIF): net coloured by tension, debris, "
                        "time and events",
        description="Write a movie of a results file: threads coloured by tension, nodes "
                    "touching the debris in red, the debris, the time and the capture events. "
                    "MP4 uses the ffmpeg bundled with imageio-ffmpeg; GIF needs nothing.")
    a.add_argument("results", help="results.h5 of a run")
    a.add_argument("--out", help="movie file, .mp4 or .gif (default animation.mp4 beside "
                                 "the results)")
    a.add_argument("--fps", type=_positive(float), default=20.0,
                   help="frames per second (default 20)")
    a.add_argument("--speed", type=_positive(float), default=None,
                   help="simulated seconds per wall second, e.g. 0.25 for 4x slow motion "
                        "(default: real time, faster if that needs more than --max-frames)")
    a.add_argument("--view", default="iso",
                   help="camera: iso, side (along +Y) or top (down -Z); default iso")
    a.add_argument("--dpi", type=_positive(float), default=None,
                   help="resolution of the 8 x 6 in frames (default 100 for MP4, 80 for GIF)")
    a.add_argument("--max-frames", type=_positive(int), default=400,
                   help="most frames when --speed is not given (default 400)")
    a.set_defaults(func=cmd_animate)

    v = subparsers.add_parser(
        "view", help="interactive 3-D viewer of a run in one self-contained HTML file",
        description="Write one HTML file (plotly.js inlined: opens without network) with "
                    "rotate, zoom, a time slider and play/pause. At most --max-frames frames "
                    "(evenly spaced in time); nets larger than --max-side nodes per side are "
                    "drawn on a coarser grid. Open it with #frame=N or #t=SECONDS in the URL "
                    "to start at that frame.")
    v.add_argument("results", help="results.h5 of a run")
    v.add_argument("--out", help="HTML file (default view.html beside the results)")
    v.add_argument("--max-frames", type=_positive(int), default=200,
                   help="most frames (default 200)")
    v.add_argument("--max-side", type=_positive(int), default=25,
                   help="most nodes per side drawn (default 25)")
    v.set_defaults(func=cmd_view)

    e = subparsers.add_parser(
        "export", help="export a run for ParaView (.pvd of .vtu) or MATLAB (.mat)",
        description="vtk: a ParaView time series (<scenario>.pvd, net/net_<row>.vtu with "
                    "nodes, threads, velocity, contact force, mass, tension; debris.vtu). "
                    "mat: one MATLAB file of every array with a units struct.")
    e.add_argument("results", help="results.h5 of a run")
    e.add_argument("--format", required=True, choices=["vtk", "mat"])
    e.add_argument("--out", help="folder (vtk: default paraview/ beside the results; mat: "
                                 "default beside the results) or, for mat, a .mat file")
    e.add_argument("--every", type=_positive(int), default=1,
                   help="keep every N-th sample (default 1: all)")
    e.set_defaults(func=cmd_export)
