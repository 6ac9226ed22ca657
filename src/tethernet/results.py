"""One HDF5 file per run: written as the run goes, read back with :func:`load`.

Layout (axis order as numpy/h5py see it; MATLAB's ``h5read`` reverses it, so
``node_position`` reads there as ``3 x nodes x samples``):

* ``/samples/<name>``: time series, first axis = sample, chunked and lzf-compressed, each
  with ``units`` and ``description`` attributes (see
  :data:`tethernet.model.outputs.SAMPLE_FIELDS`).
* ``/contact_events``: one row per contact (compound dataset, see
  :data:`tethernet.model.outputs.CONTACT_EVENT_FIELDS`).
* ``/net``: constants (node mass and radius, threads 1-based, ``beta``).
* root attributes: ``scenario`` (resolved TOML), ``status`` (``running``, ``complete``,
  ``failed``), ``message``, ``pid`` and ``hostname`` of the writing process, the summary
  figures and the events ``event_<name>`` (:data:`tethernet.model.outputs.EVENTS`).

The sample datasets carry Fletcher32 checksums: a corrupted chunk is refused on reading
(:class:`ResultsFileError`). The writer flushes after every appended chunk and checks the
free space before it, so a full disk ends a run with :class:`NoSpaceError` and a file
readable up to the last chunk.
"""

from __future__ import annotations

import json
import math
import os
import resource
import socket
import tomllib
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from . import __version__
from .model.outputs import CONTACT_EVENT_DOC, CONTACT_EVENT_FIELDS, EVENTS, SAMPLE_FIELDS
from .model.scenario import Scenario, from_dict

# written whatever output.record says: the summary and the energy balance need them
ALWAYS_RECORDED = tuple(name for name, f in SAMPLE_FIELDS.items() if f.always)


def recorded(scenario, name: str) -> bool:
    """Whether ``output.record`` of ``scenario`` asks for the sample dataset ``name``."""
    record = scenario.output.record
    return "all" in record or name in record or name in ALWAYS_RECORDED


# node-debris contact samples, not written for a run without debris
DEBRIS_CONTACT_FIELDS = tuple(name for name, f in SAMPLE_FIELDS.items() if f.debris_only)

# one row of /contact_events
EVENT_DTYPE = np.dtype([(name, f.dtype) for name, f in CONTACT_EVENT_FIELDS.items()])


class ResultsFileError(ValueError):
    """A results file is missing, not a tethernet results file, or corrupt."""


class NoSpaceError(OSError):
    """The disk (or the file-size limit) has no room for the next chunk; the file is closed,
    marked failed and readable up to the last chunk written."""


# room kept free for the HDF5 metadata and the final attributes beyond a chunk's own bytes
SPACE_MARGIN = 1 << 20


def free_space(folder: Path, file_size: int) -> int:
    """Bytes the run may still write into a file of ``file_size`` bytes in ``folder``: the
    disk's free space, or less under a file-size limit (``ulimit -f``)."""
    st = os.statvfs(folder)
    room = st.f_bavail * st.f_frsize
    limit = resource.getrlimit(resource.RLIMIT_FSIZE)[0]
    if limit != resource.RLIM_INFINITY:
        room = min(room, limit - file_size)
    return room


class ResultsWriter:
    """Append samples and contact events to a results file as the run produces them."""

    def __init__(self, path: str | Path, scenario: Scenario, net_arrays: dict[str, Any],
                 shapes: dict[str, tuple[tuple[int, ...], np.dtype]], chunk_rows_hint: int):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.file = h5py.File(self.path, "w")
        f = self.file
        f.attrs["tethernet_version"] = __version__
        f.attrs["scenario"] = scenario.to_toml()
        f.attrs["scenario_name"] = scenario.name
        f.attrs["status"] = "running"
        f.attrs["message"] = ""
        f.attrs["pid"] = os.getpid()
        f.attrs["hostname"] = socket.gethostname()
        f.attrs["axis_order"] = ("numpy order (samples, nodes, xyz); MATLAB h5read returns "
                                 "the reverse")
        g = f.create_group("net")
        for name, (value, units) in net_arrays.items():
            ds = g.create_dataset(name, data=value)
            ds.attrs["units"] = units
        s = f.create_group("samples")
        for name, (shape, dtype) in shapes.items():
            if 0 in shape:  # e.g. thread_tension of free bodies: nothing to record
                continue
            if name in DEBRIS_CONTACT_FIELDS and not scenario.debris:
                continue  # no debris: these would hold nothing
            if not recorded(scenario, name):
                continue
            # one HDF5 chunk per appended block, so no chunk is recompressed
            chunk_rows = max(1, chunk_rows_hint)
            ds = s.create_dataset(name, shape=(0, *shape), maxshape=(None, *shape),
                                  dtype=dtype, chunks=(chunk_rows, *shape),
                                  compression="lzf", shuffle=True, fletcher32=True)
            ds.attrs["units"] = SAMPLE_FIELDS[name].unit
            ds.attrs["description"] = SAMPLE_FIELDS[name].description
        ev = f.create_dataset("contact_events", shape=(0,), maxshape=(None,), dtype=EVENT_DTYPE,
                              chunks=(4096,), compression="gzip")
        ev.attrs["description"] = CONTACT_EVENT_DOC
        self.kept_time = math.nan  # time of the last sample flushed to disk
        self.file.flush()

    @property
    def is_open(self) -> bool:
        return bool(self.file.id)

    def _make_room(self, nbytes: int) -> None:
        """Raise :class:`NoSpaceError` (closing the file, marked failed) unless ``nbytes``
        more (plus :data:`SPACE_MARGIN`) fit on the disk."""
        if free_space(self.path.parent, self.path.stat().st_size) >= nbytes + SPACE_MARGIN:
            return
        kept = ("no samples kept" if math.isnan(self.kept_time)
                else f"results up to t = {self.kept_time:.6g} s kept")
        message = f"no space left on device writing {self.path}; {kept}"
        self.file.attrs["status"] = "failed"
        self.file.attrs["message"] = message
        self.file.close()
        raise NoSpaceError(message)

    def append_samples(self, arrays: dict[str, np.ndarray], count: int) -> None:
        """Append the first ``count`` rows of ``arrays`` and flush them to disk."""
        group = self.file["samples"]
        written = {name: arr[:count] for name, arr in arrays.items() if name in group}
        self._make_room(sum(a.nbytes for a in written.values()))
        for name, rows in written.items():
            ds = group[name]
            start = ds.shape[0]
            ds.resize(start + count, axis=0)
            ds[start:] = rows
        self.file.flush()
        self.kept_time = float(written["time"][-1])

    def append_events(self, rows: np.ndarray) -> None:
        if len(rows) == 0:
            return
        self._make_room(rows.nbytes)
        ds = self.file["contact_events"]
        start = ds.shape[0]
        ds.resize(start + len(rows), axis=0)
        ds[start:] = rows

    def set_attrs(self, **attrs) -> None:
        for k, v in attrs.items():
            self.file.attrs[k] = _attr(v)
        self.file.flush()

    def close(self) -> None:
        self.file.close()


def _attr(v):
    if v is None:
        return "null"
    if isinstance(v, dict):
        return json.dumps(v)
    return v


def energy_total(energy: np.ndarray) -> np.ndarray:
    """``E_kin + E_el + E_el,contact + E_diss,threads + E_diss,contacts - W_ext - W_reset``
    per sample (J), constant in an exact solution: the work-energy balance of a run.
    ``energy`` is the (samples, 7) ``energy`` array, its columns
    :data:`tethernet.model.outputs.ENERGY_TERMS`."""
    return energy[:, :5].sum(axis=1) - energy[:, 5] - energy[:, 6]


SUMMARY_KEYS = ("simulated_time_s", "wall_time_s", "compile_time_s", "steps_accepted",
                "steps_rejected", "rhs_evaluations", "damping_evaluations", "thread_snaps",
                "onset_retries", "time_step_s", "parallel", "momentum_drift",
                "energy_balance_error", "max_simultaneous_contacts", "contact_count")


class Results:
    """A results file, read lazily: each array is loaded from disk on first access.

    Arrays (SI units, first axis = sample): the recorded sample datasets, by name, with the
    shapes and units of :data:`tethernet.model.outputs.SAMPLE_FIELDS`. :meth:`read` reads a
    slice without loading the rest (large files).
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self._cache: dict[str, np.ndarray] = {}
        with self._open() as f:
            if not {"net", "samples"} <= set(f) or "status" not in f.attrs:
                raise ResultsFileError(f"{self.path} is an HDF5 file but not a tethernet "
                                       "results file")
            self.attrs = {k: (v.decode() if isinstance(v, bytes) else v)
                          for k, v in f.attrs.items()}
            self.net = {k: f["net"][k][()] for k in f["net"]}
            self.sample_names = list(f["samples"].keys())
            self.sample_count = f["samples"]["time"].shape[0]

    def _open(self) -> h5py.File:
        """The file opened for reading, or :class:`ResultsFileError` saying why not."""
        if self.path.is_dir():
            raise ResultsFileError(f"{self.path} is a folder, not a results file (a run's "
                                   "file is <folder>/results.h5)")
        if not self.path.exists():
            raise ResultsFileError(f"{self.path}: no such results file")
        try:
            return h5py.File(self.path, "r")
        except OSError as exc:
            if "lock" in str(exc):
                raise ResultsFileError(f"{self.path} is open for writing by a running run; "
                                       "read it when that run has ended") from None
            raise ResultsFileError(f"{self.path} is not a readable HDF5 results file "
                                   f"({_first_line(exc)})") from None

    def _read(self, where: str, index=()):
        """``/where[index]`` of the file, or :class:`ResultsFileError` if it is corrupt (a
        failed Fletcher32 checksum, an unreadable chunk)."""
        with self._open() as f:
            if where not in f:
                raise ResultsFileError(f"{self.path} has no /{where} (a sample dataset the "
                                       "run did not record: see output.record)")
            try:
                return f[where][index]
            except (OSError, KeyError) as exc:
                raise ResultsFileError(f"{self.path} is corrupt: /{where} cannot be read "
                                       f"({_first_line(exc)})") from None

    def __getattr__(self, name):
        if name.startswith("_") or name not in self.__dict__.get("sample_names", ()):
            raise AttributeError(name)
        if name not in self._cache:
            self._cache[name] = self._read(f"samples/{name}")
        return self._cache[name]

    def read(self, name: str, index) -> np.ndarray:
        """Read ``/samples/name[index]`` without loading the rest."""
        return self._read(f"samples/{name}", index)

    def require_samples(self, what: str) -> None:
        """Raise :class:`ResultsFileError` if the file holds no samples to ``what``."""
        if self.sample_count == 0:
            raise ResultsFileError(f"{self.path} holds no samples to {what} (status "
                                   f"{self.status}{': ' + self.message if self.message else ''})")

    def writer_gone(self) -> bool:
        """Whether the file says ``running`` but its writing process, on this host, is dead
        (killed or crashed: the file keeps the samples up to ``simulated_time_s``)."""
        if self.status != "running" or self.attrs.get("hostname") != socket.gethostname():
            return False
        try:
            os.kill(int(self.attrs["pid"]), 0)
        except ProcessLookupError:
            return True
        except PermissionError:  # alive, another user's
            return False
        return False

    @property
    def scenario(self) -> Scenario:
        return from_dict(tomllib.loads(self.attrs["scenario"]))

    @property
    def status(self) -> str:
        return self.attrs["status"]

    @property
    def message(self) -> str:
        return self.attrs.get("message", "")

    @property
    def contact_events(self) -> dict[str, np.ndarray]:
        rows = self._read("contact_events")
        return {name: rows[name] for name in rows.dtype.names}  # a file's own columns

    @property
    def events(self) -> dict[str, float | None]:
        return {k: _float_or_none(self.attrs.get(f"event_{k}"))
                for k in EVENTS}

    @property
    def summary(self) -> dict[str, Any]:
        message = self.message
        if self.writer_gone():
            message = (f"the run's process {self.attrs['pid']} on {self.attrs['hostname']} is "
                       "gone (killed or crashed) without closing the file; samples up to t = "
                       f"{_float_or_none(self.attrs.get('simulated_time_s')) or 0.0:.6g} s kept")
        out = {"scenario": self.attrs.get("scenario_name"), "status": self.status,
               "message": message}
        for k in SUMMARY_KEYS:
            v = self.attrs.get(k)
            if isinstance(v, (bool, np.bool_)):
                out[k] = bool(v)
            else:
                out[k] = _float_or_none(v) if not isinstance(v, (np.integer, int)) else int(v)
        out["events"] = self.events
        return out


def net_nodes(results) -> tuple[int, np.ndarray, int | None]:
    """How a run's nodes are numbered (docs/model.md §14.5, §14.7): the count of the net's own
    nodes (the paper's, then a chained net's interior ones; a tether's and the chaser follow),
    the four corner masses' 0-based indices ``Ns^2 .. Ns^2 + 3``, and the chaser's (the last
    node; None without a tether, or where the chaser is a rigid body, ``chaser.body``)."""
    ns = int(np.asarray(results.net["nodes_per_side"]).reshape(-1)[0])
    total = len(results.net["node_mass"])
    own = (int(np.asarray(results.net["net_node_count"]).reshape(-1)[0])
           if "net_node_count" in results.net else total)
    point_mass = own < total and results.scenario.chaser.body is None
    return own, np.arange(ns * ns, ns * ns + 4), (total - 1 if point_mass else None)


def moving_debris(results) -> bool:
    """Whether any debris of the run moves (free or prescribed)."""
    return any(d.motion != "fixed" for d in results.scenario.debris)


def debris_at(results, row: int) -> list:
    """The run's debris at sample ``row``: the scenario's, with each moving body's centre,
    axis and x axis from the samples' ``body_position`` and ``body_orientation``."""
    from dataclasses import replace

    from .model.rigid import rotation_matrix

    debris = list(results.scenario.debris)
    if not moving_debris(results):
        return debris
    centers = results.read("body_position", row)
    turns = results.read("body_orientation", row)
    return [d if d.motion == "fixed" else
            replace(d, center=[float(x) for x in centers[k]],
                    axis=[float(x) for x in rotation_matrix(turns[k])[:, 2]],
                    x_axis=[float(x) for x in rotation_matrix(turns[k])[:, 0]])
            for k, d in enumerate(debris)]


def _float_or_none(v):
    if v is None or (isinstance(v, str) and v == "null"):
        return None
    v = float(v)
    return None if math.isnan(v) else v


def _first_line(exc: BaseException) -> str:
    return str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__


def load(path: str | Path) -> Results:
    """Open a results file written by :func:`tethernet.run`.

    Raises
    ------
    ResultsFileError
        The file is missing, a folder, not a tethernet HDF5 results file, or (when an array
        is read) corrupt.
    """
    return Results(path)
