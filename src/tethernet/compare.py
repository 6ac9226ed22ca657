"""The paper's model comparison (Section IV.B, Fig. 10) and the sensitivity of its events.

:func:`compare` runs the seven configurations of Fig. 10 on the capture scenario in parallel
processes, each into its own results file (a finished run is not redone, so an interrupted
study resumes), then writes a table (CSV and Markdown) and the comparison figures.
:data:`SENSITIVITY` repeats Hunt-Crossley with friction at tighter tolerances and with the
other error norm, to measure how far each event moves for reasons that are not the model.
"""

from __future__ import annotations

import csv
import logging
import math
import os
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Config:
    """One run of the study: a name and scenario overrides."""

    name: str
    label: str
    overrides: dict[str, Any] = field(default_factory=dict)


def _model(normal: str, friction: str, label: str) -> Config:
    return Config(f"{normal}-{friction}", label,
                  {"contact.normal": normal, "contact.friction": friction})


# Fig. 10 of the paper, in its order
CONFIGS: tuple[Config, ...] = (
    _model("zhang_sharf", "bristle", "ZS, friction"),
    _model("herbert_mcwhannel", "bristle", "HM, friction"),
    _model("lankarani_nikravesh", "bristle", "LN, friction"),
    _model("lee_wang", "bristle", "LW, friction"),
    _model("hunt_crossley", "bristle", "HC, friction"),
    _model("hunt_crossley", "none", "HC, no friction"),
    _model("linear", "bristle", "linear, friction"),
)
REFERENCE = "hunt_crossley-bristle"


def _rerun(name: str, label: str, integrator: dict[str, Any]) -> Config:
    """The reference configuration (Hunt-Crossley with friction) with ``integrator`` settings
    changed."""
    reference = _model("hunt_crossley", "bristle", label).overrides
    return Config(name, label, {**reference,
                                **{f"integrator.dopri5.{k}": v for k, v in integrator.items()}})


# the reference configuration again, changing only how it is integrated
SENSITIVITY: tuple[Config, ...] = (
    _rerun("hc-rtol1e-7", "HC, friction, rtol 1e-7", {"rtol": 1e-7}),
    _rerun("hc-rtol1e-8", "HC, friction, rtol 1e-8", {"rtol": 1e-8}),
    _rerun("hc-rms-norm", "HC, friction, RMS norm", {"norm": "rms"}),
    # atol changed by 1 %: what the capture's chaos alone does to the events and the cost
    _rerun("hc-atol0.99", "HC, friction, atol 0.99e-6", {"atol": 0.99e-6}),
    _rerun("hc-atol1.01", "HC, friction, atol 1.01e-6", {"atol": 1.01e-6}),
)
# the reruns that differ from the reference only in atol (cost scatter, report section 5)
NUDGED = tuple(c.name for c in SENSITIVITY if "integrator.dopri5.atol" in c.overrides)

COLUMNS = ("config", "label", "wall_time_s", "steps_accepted", "steps_rejected",
           "rhs_evaluations", "first_contact_s", "closure_s", "reopen_s",
           "node15_peak_force_N", "node15_impact_duration_s", "max_simultaneous_contacts",
           "contact_count", "low_restitution_share", "energy_balance_error", "status")


def _run_one(config: Config, scenario: str, overrides: dict[str, Any], out: str) -> str:
    """Worker: one run in its own process (one numba thread, no oversubscription)."""
    from .runner import run

    path = Path(out) / "results.h5"
    # only runs that are not complete come here: a failed or shortened one is replaced
    run(scenario, overrides={**overrides, **config.overrides}, out=out, raise_on_failure=False,
        force=True)
    return str(path)


def _is_complete(path: Path, expected_toml: str | None = None) -> bool:
    """A finished run of exactly the requested scenario (so a study folder of shortened runs is
    not taken for a full study)."""
    if not path.is_file():
        return False
    from .results import ResultsFileError, load

    try:
        r = load(path)
    except ResultsFileError:
        return False
    return r.status == "complete" and (expected_toml is None
                                       or r.attrs.get("scenario") == expected_toml)


def _worker_init() -> None:
    """One numba thread per worker process: the runs, not the threads, use the cores."""
    import numba

    numba.set_num_threads(1)


def run_configs(configs, out: Path, scenario: str = "capture",
                overrides: dict[str, Any] | None = None, jobs: int | None = None,
                stream=sys.stdout) -> dict[str, Path]:
    """Run every configuration not already complete under ``out/<name>/``, ``jobs`` at once.

    Prints one line per run as it starts and as it ends.
    """
    from .drivers.compiled import compile_kernels

    from .model.scenario import load_scenario

    overrides = dict(overrides or {})
    jobs = jobs or os.cpu_count() or 1
    paths = {c.name: out / c.name / "results.h5" for c in configs}
    expected = {c.name: load_scenario(scenario, {**overrides, **c.overrides}).to_toml()
                for c in configs}
    todo = [c for c in configs if not _is_complete(paths[c.name], expected[c.name])]
    for c in configs:
        if c not in todo:
            print(f"[done]    {c.name:32s} (kept from an earlier run)", file=stream)
    if not todo:
        return paths
    compile_kernels()  # fill numba's cache once, before the workers start
    with ProcessPoolExecutor(max_workers=min(jobs, len(todo)), initializer=_worker_init) as pool:
        futures = {}
        for c in todo:
            futures[pool.submit(_run_one, c, scenario, overrides, str(out / c.name))] = c
            print(f"[queued]  {c.name:32s}", file=stream, flush=True)
        for fut in as_completed(futures):
            c = futures[fut]
            try:
                fut.result()
                from .results import load

                s = load(paths[c.name]).summary
                print(f"[{s['status']:8s}] {c.name:32s} wall {s['wall_time_s']:7.2f} s, "
                      f"{s['steps_accepted']} steps", file=stream, flush=True)
            except Exception as exc:  # a failed run is reported, the study goes on
                print(f"[error]   {c.name:32s} {exc}", file=stream, flush=True)
    return paths


def first_impact(results, node: int = 15) -> tuple[float, float]:
    """Peak normal force (N) and duration (s) of ``node``'s first contact with the debris."""
    ev = results.contact_events
    mine = np.flatnonzero((ev["body_a"] == node) & (ev["debris"] >= 0))
    if len(mine) == 0:
        return math.nan, math.nan
    k = mine[np.argmin(ev["onset_s"][mine])]
    return float(ev["peak_normal_force"][k]), float(ev["end_s"][k] - ev["onset_s"][k])


def row(config: Config, path: Path) -> dict[str, Any]:
    """The table row of one finished run."""
    from .results import load

    r = load(path)
    s = r.summary
    ev = r.contact_events
    peak, duration = first_impact(r)
    restitution = ev["restitution"]
    return {"config": config.name, "label": config.label, "wall_time_s": s["wall_time_s"],
            "steps_accepted": s["steps_accepted"], "steps_rejected": s["steps_rejected"],
            "rhs_evaluations": s["rhs_evaluations"],
            "first_contact_s": s["events"]["first_contact"], "closure_s": s["events"]["closure"],
            "reopen_s": s["events"]["reopen"], "node15_peak_force_N": peak,
            "node15_impact_duration_s": duration,
            "max_simultaneous_contacts": s["max_simultaneous_contacts"],
            "contact_count": s["contact_count"],
            "low_restitution_share": (float(np.mean(restitution < 0.7)) if len(restitution)
                                      else math.nan),
            "energy_balance_error": s["energy_balance_error"], "status": s["status"]}


def _fmt(v) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def write_table(rows: list[dict[str, Any]], out: Path, stem: str) -> tuple[Path, Path]:
    """Write ``stem.csv`` and ``stem.md`` with :data:`COLUMNS`."""
    out.mkdir(parents=True, exist_ok=True)
    csv_path = out / f"{stem}.csv"
    with open(csv_path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if r[k] is None else r[k]) for k in COLUMNS})
    md_path = out / f"{stem}.md"
    lines = ["| " + " | ".join(COLUMNS[1:]) + " |", "|" + "---|" * (len(COLUMNS) - 1)]
    lines += ["| " + " | ".join(_fmt(r[k]) for k in COLUMNS[1:]) + " |" for r in rows]
    md_path.write_text("\n".join(lines) + "\n")
    return csv_path, md_path


def event_spread(rows: list[dict[str, Any]]) -> dict[str, float]:
    """Largest minus smallest time of each event over the rows (s)."""
    out = {}
    for key in ("first_contact_s", "closure_s", "reopen_s"):
        vals = [r[key] for r in rows if r[key] is not None and not math.isnan(r[key])]
        out[key] = (max(vals) - min(vals)) if len(vals) >= 2 else math.nan
    return out


def compare(out: str | Path = "runs/compare", jobs: int | None = None,
            overrides: dict[str, Any] | None = None, configs=CONFIGS,
            sensitivity: bool = True, figures: bool = True,
            stream=sys.stdout) -> dict[str, Any]:
    """Run the comparison study and write its table and figures under ``out``.

    Returns ``{"rows", "sensitivity_rows", "spread", "tables", "figures"}``.
    """
    out = Path(out)
    all_configs = tuple(configs) + (SENSITIVITY if sensitivity else ())
    paths = run_configs(all_configs, out, overrides=overrides, jobs=jobs, stream=stream)
    rows = [row(c, paths[c.name]) for c in configs if paths[c.name].is_file()]
    result: dict[str, Any] = {"rows": rows, "tables": write_table(rows, out, "comparison")}
    if sensitivity:
        ref = [c for c in configs if c.name == REFERENCE]
        sens_configs = ref + list(SENSITIVITY)
        sens_rows = [row(c, paths[c.name]) for c in sens_configs if paths[c.name].is_file()]
        result["sensitivity_rows"] = sens_rows
        result["spread"] = event_spread(sens_rows)
        result["sensitivity_tables"] = write_table(sens_rows, out, "sensitivity")
    if figures:
        from .plots.comparison import comparison_figures

        result["figures"] = comparison_figures(rows, {c.name: paths[c.name] for c in configs},
                                               out / "figures",
                                               sensitivity=result.get("sensitivity_rows"))
    return result
