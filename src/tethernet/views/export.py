"""Export a run for ParaView (VTK XML time series) and MATLAB (``.mat``).

>>> import tethernet
>>> from tethernet.views import export_vtk, export_mat
>>> r = tethernet.load("runs/capture/results.h5")
>>> export_vtk(r, "runs/capture/paraview")     # open paraview/capture.pvd in ParaView
>>> export_mat(r, "runs/capture/capture.mat")   # load('capture.mat') in MATLAB

**ParaView.** ``<name>.pvd`` is a collection (File > Open, then Apply) with two parts: part 0,
the net at each sample, ``net/net_<row>.vtu`` (written by meshio), and part 1, the debris,
``debris.vtu``, one static file listed at every time step. Net files hold every node as a
point (net nodes 1..Ns^2, then the corner masses, in the paper's numbering: point ``k`` is
node ``k + 1``) and every thread as a line cell (cell ``p`` is thread ``p + 1``):

* point data: ``velocity`` (m/s), ``contact_force`` (N; components normal, t1, t2 in the
  contact frame of ``tethernet.model.outputs.SAMPLE_FIELDS``, not X, Y, Z), ``contact_normal_force``
  (N), ``node_thread_force`` (N), ``mass`` (kg), ``radius`` (m), ``node`` (1-based number),
  ``corner_mass`` (1 for corner masses);
* cell data: ``tension`` (N), ``thread`` (1-based number).

The debris file holds the cylinder's surface (or a square patch of the ground plane under the
net) as triangles with cell data ``debris`` (index). Samples are read a block at a time.

**MATLAB.** One ``.mat`` file (``scipy.io.savemat``, compressed) with every sample array under
its results-file name (``time`` a column, ``node_position`` samples x nodes x 3, indices as
in numpy), the net's arrays in the struct ``net`` (``thread_i``, ``thread_j`` 1-based),
``units`` and ``descriptions`` structs (``units.node_position = 'm'``), the capture events in
``events`` (NaN when absent, s), the contact-event log in ``contact_events`` (struct of
columns), the scenario TOML in ``scenario`` and the summary in ``summary``. The arrays are
loaded whole to be written (MATLAB can also read the HDF5 results file itself with
``h5read``; its axes come out reversed there).
"""

from __future__ import annotations

import math
from pathlib import Path
from xml.sax.saxutils import quoteattr

import h5py
import numpy as np

from ..model.outputs import CONTACT_EVENT_DOC as EVENT_DOC, SAMPLE_FIELDS
from ..plots.common import corner_mass_mask
from ..results import debris_at, moving_debris
from ._common import BLOCK_ROWS, debris_extent, debris_mesh, sample_times

#: units of the net arrays (kept in the file's /net attributes; these are the fallbacks)
NET_UNITS = {"thread_i": "1", "thread_j": "1", "node_mass": "kg", "node_radius": "m",
             "nodes_per_side": "1"}


def _meshio():
    try:
        import meshio
    except ImportError:
        raise ValueError("VTK export needs the meshio package (pip install "
                         "'tethernet[views]')") from None
    return meshio


def export_vtk(results, out_dir, every: int = 1, name: str | None = None,
               progress=None) -> Path:
    """Write a ParaView time series of a run (see the module's docstring).

    Parameters
    ----------
    results : tethernet.Results
    out_dir : str or Path
        Folder for ``<name>.pvd``, ``debris.vtu`` and ``net/`` (created).
    every : int
        Keep every ``every``-th sample (1: all).
    name : str, optional
        Stem of the ``.pvd`` file (default: the scenario's name).
    progress : callable, optional
        Called with (samples done, samples in all).

    Returns
    -------
    Path
        The ``.pvd`` file.
    """
    meshio = _meshio()
    if int(every) < 1:
        raise ValueError(f"every must be a positive integer, got {every}")
    every = int(every)
    out = Path(out_dir)
    (out / "net").mkdir(parents=True, exist_ok=True)
    time = sample_times(results)
    rows = np.arange(0, len(time), every)
    ti = np.asarray(results.net["thread_i"], np.int64) - 1
    tj = np.asarray(results.net["thread_j"], np.int64) - 1
    lines = np.stack([ti, tj], axis=1)
    n_nodes = len(results.net["node_mass"])
    static = {"mass": np.asarray(results.net["node_mass"], float),
              "radius": np.asarray(results.net["node_radius"], float),
              "node": np.arange(1, n_nodes + 1, dtype=np.int32),
              "corner_mass": corner_mass_mask(results).astype(np.int32)}
    thread_numbers = np.arange(1, len(ti) + 1, dtype=np.int32)
    names = set(results.sample_names)
    width = max(6, len(str(len(time) - 1)))
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    entries = []
    for start in range(0, len(rows), BLOCK_ROWS):
        block = rows[start:start + BLOCK_ROWS]
        sel = slice(int(block[0]), int(block[-1]) + 1, every)
        data = {f: results.read(f, sel) for f in ("node_position", "node_velocity",
                                                  "contact_force", "node_thread_force",
                                                  "thread_tension") if f in names}
        for i, row in enumerate(block):
            pos = data["node_position"][i]
            lo, hi = np.minimum(lo, pos.min(0)), np.maximum(hi, pos.max(0))
            point_data = dict(static)
            if "node_velocity" in data:
                point_data["velocity"] = data["node_velocity"][i]
            if "contact_force" in data:
                point_data["contact_force"] = data["contact_force"][i]
                point_data["contact_normal_force"] = data["contact_force"][i][:, 0]
            if "node_thread_force" in data:
                point_data["node_thread_force"] = data["node_thread_force"][i]
            tension = (data["thread_tension"][i] if "thread_tension" in data
                       else np.zeros(len(ti)))
            mesh = meshio.Mesh(pos, [("line", lines)], point_data=point_data,
                               cell_data={"tension": [np.asarray(tension, float)],
                                          "thread": [thread_numbers]})
            rel = f"net/net_{int(row):0{width}d}.vtu"
            meshio.write(out / rel, mesh, file_format="vtu")
            entries.append((float(time[row]), rel))
        if progress is not None:
            progress(min(start + BLOCK_ROWS, len(rows)), len(rows))

    debris = results.scenario.debris
    parts = [entries]
    if debris:
        center, half = debris_extent(debris, lo, hi)

        def write_debris(bodies, rel: str) -> None:
            pts, cells, index = [], [], []
            for n, d in enumerate(bodies):
                p, tri = debris_mesh(d, center, half)
                cells.append(tri + sum(len(q) for q in pts))
                pts.append(p)
                index.append(np.full(len(tri), n, np.int32))
            meshio.write(out / rel,
                         meshio.Mesh(np.vstack(pts), [("triangle", np.vstack(cells))],
                                     cell_data={"debris": [np.concatenate(index)]}),
                         file_format="vtu")

        if moving_debris(results):
            # a moving body: one file per frame, at that sample's poses
            (out / "debris").mkdir(exist_ok=True)
            frames = []
            for row, (t, _) in zip(rows, entries):
                rel = f"debris/debris_{int(row):0{width}d}.vtu"
                write_debris(debris_at(results, int(row)), rel)
                frames.append((t, rel))
            parts.append(frames)
        else:
            write_debris(debris, "debris.vtu")
            parts.append([(t, "debris.vtu") for t, _ in entries])
    pvd = out / f"{name or results.scenario.name}.pvd"
    pvd.write_text(_pvd(parts))
    return pvd


def _pvd(parts) -> str:
    """A ParaView collection: ``parts[k]`` is the (time, file) list of part ``k``."""
    lines = ['<?xml version="1.0"?>',
             '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
             "  <Collection>"]
    for part, entries in enumerate(parts):
        for t, rel in entries:
            lines.append(f'    <DataSet timestep="{t!r}" group="" part="{part}" '
                         f"file={quoteattr(rel)}/>")
    lines += ["  </Collection>", "</VTKFile>", ""]
    return "\n".join(lines)


def _nan_none(v):
    return math.nan if v is None else v


def export_mat(results, out, every: int = 1) -> Path:
    """Write a run's arrays, with their units, to a MATLAB ``.mat`` file (see the module's
    docstring).

    Parameters
    ----------
    results : tethernet.Results
    out : str or Path
        ``.mat`` file (parents created).
    every : int
        Keep every ``every``-th sample (1: all).

    Returns
    -------
    Path
        ``out``.
    """
    from scipy.io import savemat

    if int(every) < 1:
        raise ValueError(f"every must be a positive integer, got {every}")
    rows = slice(None, None, int(every))
    data: dict = {}
    units: dict = {}
    descriptions: dict = {}
    net_units = dict(NET_UNITS)
    with h5py.File(results.path, "r") as f:
        for k in f["net"]:
            u = f["net"][k].attrs.get("units")
            if u is not None:
                net_units[k] = u.decode() if isinstance(u, bytes) else str(u)
        sample_units = {k: f["samples"][k].attrs.get("units", SAMPLE_FIELDS.get(k, ("",))[0])
                        for k in f["samples"]}
    for name in results.sample_names:
        arr = results.read(name, rows)
        data[name] = arr.reshape(-1, 1) if arr.ndim == 1 else arr
        u = sample_units[name]
        units[name] = u.decode() if isinstance(u, bytes) else str(u)
        descriptions[name] = SAMPLE_FIELDS.get(name, ("", ""))[1]
    data["net"] = {k: np.asarray(v) for k, v in results.net.items()}
    units["net"] = {k: net_units.get(k, "") for k in results.net}
    data["units"] = units
    data["descriptions"] = descriptions
    data["events"] = {k: _nan_none(v) for k, v in results.events.items()}
    units["events"] = "s"
    data["contact_events"] = results.contact_events
    descriptions["contact_events"] = EVENT_DOC
    data["scenario"] = results.attrs.get("scenario", "")
    summary = results.summary
    summary.pop("events", None)
    data["summary"] = {k: (math.nan if v is None else v) for k, v in summary.items()}
    data["every"] = float(every)
    descriptions["every"] = "every how many samples of the results file are kept"
    data["source"] = str(results.path)
    data["axis_order"] = ("as in numpy: node_position(sample, node, xyz); threads and nodes "
                          "are numbered from 1 as in the paper (thread_i, thread_j)")
    path = Path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    savemat(path, data, do_compression=True, long_field_names=True, oned_as="column")
    return path
