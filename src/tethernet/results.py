"""One HDF5 file per run: written as the run goes, read back with :func:`load`.

Layout (axis order as numpy/h5py see it; MATLAB's ``h5read`` reverses it, so
``node_position`` reads there as ``3 x nodes x samples``):

* ``/samples/<name>``: time series, first axis = sample, chunked and gzip-compressed, each
  with ``units`` and ``description`` attributes (see :data:`SAMPLE_FIELDS`).
* ``/contact_events``: one row per contact (compound dataset, see :data:`EVENT_FIELDS`).
* ``/net``: constants (node mass and radius, threads 1-based, ``beta``).
* root attributes: ``scenario`` (resolved TOML), ``status`` (``running``, ``complete``,
  ``failed``), ``message``, the summary figures and the capture events.
"""

from __future__ import annotations

import json
import math
import tomllib
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from . import __version__
from .model.scenario import Scenario, from_dict

# name: (units, description)
SAMPLE_FIELDS: dict[str, tuple[str, str]] = {
    "time": ("s", "sample time"),
    "node_position": ("m", "node positions (samples, nodes, 3)"),
    "node_velocity": ("m/s", "node velocities (samples, nodes, 3)"),
    "thread_tension": ("N", "thread tension T_p (samples, threads)"),
    "node_thread_force": ("N", "magnitude of the resultant thread force on each node"),
    "node_thread_force_peak": ("N", "maximum of node_thread_force over the accepted steps "
                                    "since the previous sample"),
    "contact_force": ("N", "node-debris contact force: normal, tangential t1, tangential t2 "
                           "(t1 = frame X on caps and ground, the body axis on the lateral face;"
                           " t2 = n x t1)"),
    "friction_state": ("1", "-1 no debris contact, 0 sticking, 1 slipping"),
    "friction_limit": ("N", "mu F_n of the node's debris contact"),
    "tangential_velocity": ("m/s", "tangential velocity v_t at the debris contact (3)"),
    "friction_force": ("N", "friction force F_t on the node (3)"),
    "energy": ("J", "kinetic, thread elastic, contact elastic (incl. bristles), thread "
                    "dissipated, contact dissipated, external work, bristle reset work"),
    "momentum": ("kg m/s", "total linear momentum"),
    "contact_count": ("1", "simultaneous contacts: node-debris, node-node"),
}

# written whatever output.record says: the summary and the energy balance need them
ALWAYS_RECORDED = ("time", "energy", "momentum")


def recorded(scenario, name: str) -> bool:
    """Whether ``output.record`` of ``scenario`` asks for the sample dataset ``name``."""
    record = scenario.output.record
    return "all" in record or name in record or name in ALWAYS_RECORDED


# node-debris contact samples, not written for a run without debris
DEBRIS_CONTACT_FIELDS = ("contact_force", "friction_state", "friction_limit",
                         "tangential_velocity", "friction_force")

EVENT_FIELDS = [("body_a", "i8"), ("body_b", "i8"), ("debris", "i8"), ("onset_s", "f8"),
                ("end_s", "f8"), ("v0", "f8"), ("restitution", "f8"),
                ("exit_speed_ratio", "f8"), ("peak_normal_force", "f8"), ("peak_time_s", "f8")]
EVENT_DTYPE = np.dtype(EVENT_FIELDS)
EVENT_DOC = ("body_a: node number; body_b: node number (self-contact) or -face code "
             "(1 top, 2 lateral, 3 bottom, 4 top rim, 5 bottom rim, 6 ground); debris: index or "
             "-1; onset_s, end_s: s (end nan if still in contact); v0: onset approach speed, "
             "m/s; restitution: 1 - alpha_c v0; exit_speed_ratio: separation speed / v0; "
             "peak_normal_force: N; peak_time_s: s")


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
                                  compression="lzf", shuffle=True)
            ds.attrs["units"], ds.attrs["description"] = SAMPLE_FIELDS[name]
        ev = f.create_dataset("contact_events", shape=(0,), maxshape=(None,), dtype=EVENT_DTYPE,
                              chunks=(4096,), compression="gzip")
        ev.attrs["description"] = EVENT_DOC

    def append_samples(self, arrays: dict[str, np.ndarray], count: int) -> None:
        for name, arr in arrays.items():
            if name not in self.file["samples"]:
                continue
            ds = self.file["samples"][name]
            start = ds.shape[0]
            ds.resize(start + count, axis=0)
            ds[start:] = arr[:count]

    def append_events(self, rows: np.ndarray) -> None:
        if len(rows) == 0:
            return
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


ENERGY_TERMS = ("kinetic", "thread elastic", "contact elastic", "thread dissipated",
                "contact dissipated", "external work", "bristle reset work")


def energy_total(energy: np.ndarray) -> np.ndarray:
    """``E_kin + E_el + E_el,contact + E_diss,threads + E_diss,contacts - W_ext - W_reset``
    per sample (J), constant in an exact solution: the work-energy balance of a run.
    ``energy`` is the (samples, 7) ``energy`` array."""
    return energy[:, :5].sum(axis=1) - energy[:, 5] - energy[:, 6]


SUMMARY_KEYS = ("simulated_time_s", "wall_time_s", "compile_time_s", "steps_accepted",
                "steps_rejected", "rhs_evaluations", "damping_evaluations", "thread_snaps",
                "onset_retries", "time_step_s", "momentum_drift",
                "energy_balance_error", "max_simultaneous_contacts", "contact_count")


class Results:
    """A results file, read lazily: each array is loaded from disk on first access.

    Arrays (SI units, first axis = sample): ``time``, ``node_position`` (samples, nodes, 3),
    ``node_velocity``, ``thread_tension`` (samples, threads), ``node_thread_force`` (samples,
    nodes), ``contact_force`` (samples, nodes, 3), ``friction_state``, ``friction_limit``,
    ``tangential_velocity``, ``friction_force``, ``energy`` (samples, 6), ``momentum``,
    ``contact_count``. :meth:`read` reads a slice without loading the rest (large files).
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self._cache: dict[str, np.ndarray] = {}
        with h5py.File(self.path, "r") as f:
            self.attrs = {k: (v.decode() if isinstance(v, bytes) else v)
                          for k, v in f.attrs.items()}
            self.net = {k: f["net"][k][()] for k in f["net"]}
            self.sample_names = list(f["samples"].keys())

    def __getattr__(self, name):
        if name.startswith("_") or name not in self.__dict__.get("sample_names", ()):
            raise AttributeError(name)
        if name not in self._cache:
            with h5py.File(self.path, "r") as f:
                self._cache[name] = f["samples"][name][()]
        return self._cache[name]

    def read(self, name: str, index) -> np.ndarray:
        """Read ``/samples/name[index]`` without loading the rest."""
        with h5py.File(self.path, "r") as f:
            return f["samples"][name][index]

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
        with h5py.File(self.path, "r") as f:
            rows = f["contact_events"][()]
        return {name: rows[name] for name in EVENT_DTYPE.names}

    @property
    def events(self) -> dict[str, float | None]:
        return {k: _float_or_none(self.attrs.get(f"event_{k}"))
                for k in ("first_contact", "closure", "reopen")}

    @property
    def summary(self) -> dict[str, Any]:
        out = {"scenario": self.attrs.get("scenario_name"), "status": self.status,
               "message": self.message}
        for k in SUMMARY_KEYS:
            v = self.attrs.get(k)
            out[k] = _float_or_none(v) if not isinstance(v, (np.integer, int)) else int(v)
        out["events"] = self.events
        return out


def _float_or_none(v):
    if v is None or (isinstance(v, str) and v == "null"):
        return None
    v = float(v)
    return None if math.isnan(v) else v


def load(path: str | Path) -> Results:
    """Open a results file written by :func:`tethernet.run`."""
    return Results(path)
