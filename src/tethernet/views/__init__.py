"""Seeing a run: movies, an interactive HTML viewer, and exports for ParaView and MATLAB.

>>> import tethernet
>>> from tethernet import views
>>> r = tethernet.load("runs/capture/results.h5")
>>> views.animate(r, "capture.mp4", speed=0.5)    # or .gif; --view iso|side|top
>>> views.view(r, "capture.html")                 # self-contained, opens offline
>>> views.export_vtk(r, "paraview/")              # capture.pvd + net/*.vtu + debris.vtu
>>> views.export_mat(r, "capture.mat")

Command line: ``tethernet animate``, ``tethernet view``, ``tethernet export`` (see
:mod:`tethernet.views.cli`). The optional packages (``pip install 'tethernet[views]'``):
plotly for the viewer, meshio for VTK, imageio-ffmpeg for MP4; GIF and .mat need none.
"""

# imported on first use, so that the command line's parser (views/cli.py) loads no matplotlib
_PUBLIC = {"NetAnimation": "movie", "animate": "movie", "export_mat": "export",
           "export_vtk": "export", "view": "viewer"}

__all__ = sorted(_PUBLIC)


def __getattr__(name: str):
    if name in _PUBLIC:
        import importlib

        return getattr(importlib.import_module(f".{_PUBLIC[name]}", __name__), name)
    raise AttributeError(f"module 'tethernet.views' has no attribute {name!r}")
