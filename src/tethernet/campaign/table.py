"""The campaign's summary table: one row per run, as netCDF (xarray) and CSV.

Dimension ``run``; coordinates ``run``, ``sample`` (the design point: runs of a grid that share
it share the sampled values) and one per varied parameter (named as in the campaign file, with
``key``, ``label`` and ``distribution`` attributes); data variables ``status`` (``ok`` or the
error's class, e.g. ``IntegrationError``), ``error`` (its message), the metrics of
:mod:`tethernet.campaign.metrics`, ``wall_time_s`` (the whole run in its worker) and
``overrides`` (the run's scenario overrides as JSON: ``tethernet.run(base, overrides=...)``
repeats it).
"""

from __future__ import annotations

import csv
import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from .metrics import BOOL_COLUMNS, INT_COLUMNS, METRIC_COLUMNS

UNITS = {"first_contact_s": "s", "closure_s": "s", "reopen_s": "s", "centre_depth_m": "m",
         "peak_thread_tension_N": "N", "peak_tether_tension_N": "N", "chaser_distance_m": "m",
         "mouth_closed_s": "s", "peak_drawstring_tension_N": "N",
         "peak_contact_force_N": "N",
         "peak_self_contact_force_N": "N", "simulated_time_s": "s", "integration_time_s": "s",
         "compile_time_s": "s", "wall_time_s": "s", "capture_index": "1",
         "hull_volume_ratio": "1", "opening_ratio": "1", "energy_balance_error": "1"}
DESCRIPTIONS = {
    "status": "ok, or the class of the error that stopped the run",
    "error": "the error's message (empty when ok)",
    "first_contact_s": "first node-debris contact (nan: none)",
    "closure_s": "closure: all corner masses within Rcyl/2 of the debris axis (nan: none)",
    "reopen_s": "re-opening after closure (nan: none)",
    "closed": "the closure event occurred",
    "enclosed": "the debris centre is inside the convex hull of the net's nodes at the end",
    "captured": "closed and enclosed",
    "held": "captured, and no re-opening by the end",
    "capture_index": "fraction of the debris volume inside the net's convex hull at the end",
    "centre_depth_m": "depth of the debris centre inside the hull (negative: outside)",
    "hull_volume_ratio": "hull volume / debris volume at the end",
    "opening_ratio": "largest corner-mass distance from the debris axis / Rcyl at the end",
    "peak_thread_tension_N": "largest sampled thread tension",
    "peak_tether_tension_N": "largest sampled tension of the tether and its winch (nan: none)",
    "chaser_distance_m": "distance from the chaser to the debris centre at the end (nan: none)",
    "mouth_closed_s": "the drawstring closed the mouth (nan: none, or no drawstring)",
    "peak_drawstring_tension_N": "largest sampled tension of the drawstring, of any of its "
                                 "segments with pulley friction (nan: none)",
    "peak_contact_force_N": "largest node-debris normal contact force",
    "peak_self_contact_force_N": "largest node-node normal contact force",
    "contact_count": "contacts in all (-1: run failed)",
    "steps_accepted": "accepted integration steps (-1: run failed)",
    "simulated_time_s": "simulated time reached",
    "energy_balance_error": "relative energy balance error",
    "integration_time_s": "wall time of the integration",
    "compile_time_s": "kernel compilation/cache loading in this run (first run of a worker)",
    "wall_time_s": "wall time of the whole run in its worker",
    "overrides": "the run's scenario overrides (JSON)",
}
METRICS_NOTE = ("closed: the closure event occurred; enclosed: at the end the debris centre is "
                "inside the convex hull of the net's nodes and corner masses; captured: closed "
                "and enclosed; capture_index: share of the debris volume inside that hull (the "
                "volume term of Endo, Kojima, Trivailo 2022's MCQI); opening_ratio: largest "
                "corner-mass distance from the debris axis / Rcyl at the end; see "
                "tethernet.campaign.metrics")
TIME_COLUMNS = ("wall_time_s", "integration_time_s", "compile_time_s")
OUTCOME_COLUMNS = ("status", "error", *METRIC_COLUMNS, "wall_time_s", "overrides")


def _json_text(v) -> str:
    return json.dumps(v, separators=(", ", ": "), allow_nan=True)


def parameter_column(param: dict, rows: list[dict]) -> np.ndarray:
    """The values of one parameter (a manifest dict) over ``rows``, typed for the table."""
    vals = [r["values"][param["name"]] for r in rows]
    if all(isinstance(v, bool) for v in vals):
        return np.array(vals, dtype=bool)
    if all(isinstance(v, int) and not isinstance(v, bool) for v in vals) and vals:
        return np.array(vals, dtype=np.int64)
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals):
        return np.array(vals, dtype=float)
    if all(isinstance(v, str) for v in vals):
        return np.array(vals, dtype=object)
    return np.array([_json_text(v) for v in vals], dtype=object)


def columns(manifest: dict, rows: list[dict]) -> dict[str, np.ndarray]:
    """Every column, in table order, over ``rows`` sorted by run."""
    rows = sorted(rows, key=lambda r: r["run"])
    out: dict[str, np.ndarray] = {"run": np.array([r["run"] for r in rows], np.int64),
                                  "sample": np.array([r["sample"] for r in rows], np.int64)}
    for p in manifest["parameters"]:
        out[p["name"]] = parameter_column(p, rows)
    for name in OUTCOME_COLUMNS:
        vals = [r.get(name) for r in rows]
        if name in BOOL_COLUMNS:
            out[name] = np.array([bool(v) for v in vals], dtype=bool)
        elif name in INT_COLUMNS:
            out[name] = np.array([-1 if v is None else int(v) for v in vals], np.int64)
        elif name in ("status", "error"):
            out[name] = np.array(["" if v is None else str(v) for v in vals], dtype=object)
        elif name == "overrides":
            out[name] = np.array([_json_text(v) for v in vals], dtype=object)
        else:
            out[name] = np.array([math.nan if v is None else float(v) for v in vals], float)
    return out


def _csv_cell(v) -> str:
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, (float, np.floating)):
        return "" if math.isnan(v) else repr(float(v))
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return str(v)


def _replace(tmp: Path, path: Path) -> None:
    os.replace(tmp, path)


def write_csv(cols: dict[str, np.ndarray], path: Path) -> Path:
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(list(cols))
        n = len(cols["run"])
        for k in range(n):
            w.writerow([_csv_cell(c[k]) for c in cols.values()])
    _replace(tmp, path)
    return path


def to_dataset(manifest: dict, cols: dict[str, np.ndarray]):
    """The table as an :class:`xarray.Dataset` (dimension ``run``, parameters as coordinates)."""
    import xarray as xr

    params = {p["name"]: p for p in manifest["parameters"]}
    coords: dict[str, Any] = {"run": ("run", cols["run"]), "sample": ("run", cols["sample"])}
    data_vars: dict[str, Any] = {}
    for name, arr in cols.items():
        if name in ("run", "sample"):
            continue
        if name in params:
            p = params[name]
            attrs = {"key": p["key"] + (f"[{p['index']}]" if p["index"] is not None else ""),
                     "label": p["label"], "distribution": p["distribution"],
                     "apply": p["apply"]}
            for k in ("low", "high", "mean", "std"):
                if k in p:
                    attrs[k] = float(p[k])
            if "values" in p:
                attrs["values"] = _json_text(p["values"])
            coords[name] = ("run", arr, attrs)
        else:
            attrs = {"description": DESCRIPTIONS.get(name, "")}
            if name in UNITS:
                attrs["units"] = UNITS[name]
            data_vars[name] = ("run", arr, attrs)
    c = manifest["campaign"]
    attrs = {"title": f"tethernet campaign {manifest['name']}",
             "campaign": manifest["name"], "description": manifest.get("description", ""),
             "scenario": manifest["scenario"], "design": c["design"],
             "seed": -1 if c["seed"] is None else int(c["seed"]),
             "runs_total": int(manifest["total_runs"]), "runs_done": len(cols["run"]),
             "tethernet_version": manifest.get("tethernet_version", ""),
             "campaign_toml": manifest.get("text", ""),
             "overrides": _json_text(c["overrides"]),
             "parameters": _json_text([p["name"] for p in manifest["parameters"]]),
             "metrics": METRICS_NOTE}
    return xr.Dataset(data_vars, coords, attrs)


def write_table(manifest: dict, rows: list[dict], out: Path) -> list[Path]:
    """Write ``summary.nc`` and ``summary.csv`` in ``out``."""
    cols = columns(manifest, rows)
    paths = [write_csv(cols, out / "summary.csv")]
    ds = to_dataset(manifest, cols)
    tmp = out / "summary.nc.tmp"
    ds.to_netcdf(tmp, engine="scipy", format="NETCDF3_64BIT")
    _replace(tmp, out / "summary.nc")
    return [out / "summary.nc", *paths]


def read_table(folder: str | Path):
    """The summary table of a campaign folder as an :class:`xarray.Dataset` (in memory)."""
    import xarray as xr

    path = Path(folder) / "summary.nc"
    with xr.open_dataset(path, engine="scipy") as ds:
        return ds.load()
