"""Figures of the model comparison (paper Section IV.B): cost and events per model (Fig. 10),
capture snapshots overlaid (Fig. 8, 9), contact forces (Fig. 11), first-impact zoom with every
model (Fig. 12), contact count (Fig. 13) and friction on node 15 (Fig. 14).

:func:`comparison_figures` takes the rows of :func:`tethernet.compare.compare` and the results
file of each configuration. It reuses the single-run figures of this package
(:data:`tethernet.plots.FIGURES`); only Fig. 10, which compares configurations, is drawn here.
A figure whose runs are missing or too short (a shortened study) is skipped with a warning.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from .capture import contact_count, contact_forces, friction, impact_zoom
from matplotlib.figure import Figure

from .common import (EVENT_STYLES, RUN_COLORS, debris_contacts, mark_impact_peaks,
                     new_figure, save, time_slice)
from .snapshots import snapshots

HC = "hunt_crossley-bristle"
HC_NONE = "hunt_crossley-none"
LINEAR = "linear-bristle"
ZS = "zhang_sharf-bristle"
#: normal models of Fig. 12(a), all with friction, in the paper's order (six, one colour each)
IMPACT_MODELS = ("zhang_sharf-bristle", "herbert_mcwhannel-bristle",
                 "lankarani_nikravesh-bristle", "lee_wang-bristle", HC, LINEAR)

#: Matlab integration time of the 8 s capture on the paper's 2014 laptop (i7-4712HQ), min,
#: where the text gives it (docs/model.md §13): (low, high)
PAPER_MINUTES = {HC_NONE: (11.0, 11.0), HC: (24.0, 26.0), "lee_wang-bristle": (24.0, 26.0),
                 "lankarani_nikravesh-bristle": (55.0, 55.0)}
#: events the paper reports (docs/model.md §13), s: key -> {config: (low, high)}; "*" = every model
PAPER_EVENTS = {
    "first_contact": {"*": (1.8, 1.8)},
    "closure": {"*": (4.7, 4.7), "lee_wang-bristle": (4.72, 4.72), LINEAR: (4.75, 4.75)},
    "reopen": {HC_NONE: (6.0, 6.0), HC: (6.8, 6.8)},
}
#: snapshot times of Fig. 8 and 9
SNAPSHOT_TIMES = (0.0, 2.0, 4.0, 5.0, 6.0, 7.0)
NODE15 = 15


def _num(v) -> float:
    return math.nan if v is None else float(v)


def _skip(name: str, why: str) -> None:
    warnings.warn(f"{name} not written: {why}", RuntimeWarning, stacklevel=3)


def cost_figure(rows: list[dict[str, Any]], out_path) -> Path:
    """Fig. 10(a): integration wall time of each configuration (s, ours) beside the paper's
    Matlab minutes where its text gives them, and each time relative to HC without friction."""
    fig, axes = new_figure(1, 2, sharex=False, panel_size=(5.2, 0.42 * len(rows) + 1.6))
    ax, axp = axes[0]
    y = np.arange(len(rows))[::-1]
    wall = np.array([_num(r["wall_time_s"]) for r in rows])
    ax.barh(y, wall, color="tab:blue", alpha=0.8)
    ref = next((r for r in rows if r["config"] == HC_NONE), None)
    ref_wall = _num(ref["wall_time_s"]) if ref else math.nan
    for yi, w, r in zip(y, wall, rows):
        text = f"{w:.1f} s"
        if np.isfinite(ref_wall) and ref_wall > 0:
            text += f"  ({w / ref_wall:.2f}x)"
        if r.get("status") not in (None, "complete"):
            text += f"  [{r['status']}]"
        ax.text(w, yi, " " + text, va="center", fontsize=7)
    ax.set_yticks(y, [r["label"] for r in rows], fontsize=8)
    ax.set_xlabel("wall time, this simulator (s)")
    ax.set_xlim(0, 1.45 * np.nanmax(wall) if np.isfinite(wall).any() else 1)
    ax.set_title("ours (ratio to HC without friction)", fontsize=9)
    for yi, r in zip(y, rows):
        if r["config"] in PAPER_MINUTES:
            lo, hi = PAPER_MINUTES[r["config"]]
            mid = 0.5 * (lo + hi)
            axp.barh(yi, mid, color="0.5", alpha=0.8,
                     xerr=[[mid - lo], [hi - mid]] if hi > lo else None, capsize=3)
            axp.text(hi, yi, f"  {lo:g}" + (f"-{hi:g}" if hi > lo else "") + " min",
                     va="center", fontsize=7)
        else:
            axp.text(1, yi, "not given in the text", va="center", fontsize=7, color="0.4")
    axp.set_yticks(y, [r["label"] for r in rows], fontsize=8)
    axp.set_xlim(0, 70)
    axp.set_xlabel("Matlab integration time, paper (min)")
    axp.set_title("paper, i7-4712HQ laptop (2014)", fontsize=9)
    fig.suptitle("Integration time of the 8 s capture per model (paper Fig. 10(a))",
                 fontsize=10)
    return save(fig, out_path)


def events_figure(rows: list[dict[str, Any]], out_path,
                  sensitivity: list[dict[str, Any]] | None = None) -> Path:
    """Fig. 10(b): first contact, closure and re-opening of each configuration (filled
    markers) and the paper's values (open markers); a second panel zooms on the closure. Where
    ``sensitivity`` rows (Hunt-Crossley with friction at other tolerances and norms) are
    given, the range of each event over them is shaded on the Hunt-Crossley-with-friction
    row: model differences smaller than that range are not meaningful (docs/model.md §12)."""
    height = 0.42 * len(rows) + 1.6
    fig = Figure(figsize=(11.0, height + 0.9), layout="constrained")
    ax, az = fig.subplots(1, 2, sharey=True, width_ratios=[3, 1.3])
    y = np.arange(len(rows))[::-1]
    markers = {"first_contact": "o", "closure": "s", "reopen": "D"}
    ranges = {}
    for key in markers:
        vals = [_num(r.get(f"{key}_s")) for r in sensitivity or ()]
        vals = [v for v in vals if np.isfinite(v)]
        if len(vals) >= 2:
            ranges[key] = (min(vals), max(vals))
    for a in (ax, az):
        a.grid(True, alpha=0.3)
    for key, (name, color, _) in EVENT_STYLES.items():
        col = f"{key}_s"
        t = np.array([_num(r.get(col)) for r in rows])
        paper = PAPER_EVENTS[key]
        for a in ((ax, az) if key == "closure" else (ax,)):
            a.plot(t, y, markers[key], color=color, ms=7, ls="none",
                   label=f"{name} (ours)" if a is ax else None)
            labelled = False
            for yi, r in zip(y, rows):
                if r["config"] in paper or "*" in paper:
                    lo, hi = paper.get(r["config"], paper.get("*"))
                    a.plot([lo, hi], [yi, yi], markers[key], mfc="none", mec=color, ms=11,
                           mew=1.2, label=None if labelled or a is az else f"{name} (paper)")
                    labelled = True
            if key in ranges:
                for yi, r in zip(y, rows):
                    if r["config"] == HC:
                        lo, hi = ranges[key]
                        a.fill_betweenx([yi - 0.3, yi + 0.3], lo, max(hi, lo + 1e-4),
                                        color=color, alpha=0.25, lw=0,
                                        label=(f"{name}: range over the tolerance / norm "
                                               "reruns") if a is ax else None)
        for yi, ti in zip(y, t):
            if np.isfinite(ti):
                ax.annotate(f"{ti:.3f}", (ti, yi), xytext=(0, 6), textcoords="offset points",
                            ha="center", fontsize=6, color=color)
                if key == "closure":
                    az.annotate(f"{ti:.3f}", (ti, yi), xytext=(0, 6),
                                textcoords="offset points", ha="center", fontsize=6,
                                color=color)
    fig.legend(*ax.get_legend_handles_labels(), fontsize=7, ncols=3, loc="outside lower center")
    ax.set_yticks(y, [r["label"] for r in rows], fontsize=8)
    ax.set_xlabel("t (s)")
    ax.set_xlim(left=0)
    az.set_xlabel("t (s), closure only")
    az.set_title("closure, zoomed", fontsize=9)
    closure = [_num(r.get("closure_s")) for r in rows] + [4.7, 4.75]
    closure = [v for v in closure if np.isfinite(v)]
    az.set_xlim(min(closure) - 0.02, max(closure) + 0.02)
    fig.suptitle("Capture events per model (paper Fig. 10(b)); open markers: the paper",
                 fontsize=10)
    return save(fig, out_path)


def later_impacts_figure(runs: list[tuple[str, Any]], out_path, node: int = NODE15,
                         span: float = 0.45) -> Path:
    """Fig. 12(b): the normal force of ``node`` over its first debris contacts (sampled
    force as lines, the event log's peak of every impact as stars), every model overlaid;
    the lower panel zooms on the resting contact (a few N) between the impacts."""
    label0, r0 = runs[0]
    window = _after_first_contact(r0, span)
    if window is None:
        raise ValueError(f"node {node} has no debris contact in {label0}")
    fig, axes = new_figure(2, 1, panel_size=(8.0, 2.6))
    for (lab, r), color in zip(runs, RUN_COLORS):
        rows = time_slice(r.time, *window)
        t = r.time[rows]
        fn = r.read("contact_force", (rows, node - 1, 0))
        hits = [h for h in debris_contacts(r, node - 1) if window[0] <= h.peak_time <= window[1]]
        for ax in axes[:, 0]:
            ax.plot(t, fn, color=color, lw=0.9, label=lab)
            mark_impact_peaks(ax, hits, color)
    axes[0, 0].set_ylabel("$F_n$ (N)")
    axes[0, 0].set_title(f"node {node}: sampled normal force (lines) and the event log's peak "
                         "of every impact (stars)", fontsize=8)
    axes[1, 0].set_ylim(-1.0, 10.0)
    axes[1, 0].set_ylabel("$F_n$ (N), zoom")
    axes[1, 0].set_xlabel("t (s)")
    axes[1, 0].set_xlim(*window)
    axes[0, 0].legend(fontsize=7, ncols=3)
    fig.suptitle(f"Normal force of node {node} over its first debris contacts, every normal "
                 "model with friction (paper Fig. 12(b))", fontsize=10)
    return save(fig, out_path)


def _snapshot_times(results) -> list[float] | None:
    t_end = float(results.time[-1]) if len(results.time) else 0.0
    times = [t for t in SNAPSHOT_TIMES if t <= t_end + 1e-9]
    return times if len(times) >= 3 else None  # a short run: the default times


def comparison_figures(rows: list[dict[str, Any]], paths: dict[str, Path], out_dir,
                       sensitivity: list[dict[str, Any]] | None = None) -> list[Path]:
    """Write the comparison figures of the study into ``out_dir`` and return their paths.

    Parameters
    ----------
    rows : list of dict
        Table rows of :func:`tethernet.compare.row` (keys :data:`tethernet.compare.COLUMNS`).
    paths : dict
        Configuration name -> its ``results.h5`` (missing files are allowed).
    out_dir : str or Path
        Folder for ``fig10a.png``, ``fig10b.png``, ``fig08.png`` ... ``fig14.png``.
    sensitivity : list of dict, optional
        Rows of the sensitivity runs (``compare(...)["sensitivity_rows"]``): the range of
        each event over them is drawn on Fig. 10(b).

    Returns
    -------
    list of Path
        The files written, in figure order (10a, 10b, 8, 9, 11, 12, 12b, 13, 14); a figure that
        cannot be drawn is skipped with a RuntimeWarning.
    """
    from ..results import ResultsFileError, load

    out_dir = Path(out_dir)
    written: list[Path] = []
    runs = {}
    for name, p in paths.items():
        p = Path(p)
        if p.is_file():
            try:
                r = load(p)
                if len(r.time):
                    runs[name] = r
            except ResultsFileError as exc:
                _skip(f"results of {name}", str(exc))
    labels = {r["config"]: r["label"] for r in rows}

    def lab(name):
        return labels.get(name, name)

    def attempt(fname, why_missing, fn):
        if why_missing:
            _skip(fname, why_missing)
            return
        try:
            written.append(fn(out_dir / fname))
        except Exception as exc:  # noqa: BLE001 - one figure must not stop the others
            _skip(fname, f"{type(exc).__name__}: {exc}")

    def need(*names):
        missing = [n for n in names if n not in runs]
        return f"no results for {', '.join(missing)}" if missing else None

    attempt("fig10a.png", None if rows else "no rows", lambda p: cost_figure(rows, p))
    attempt("fig10b.png", None if rows else "no rows",
            lambda p: events_figure(rows, p, sensitivity))
    attempt("fig08.png", need(HC, LINEAR),
            lambda p: snapshots(runs[HC], p, label=lab(HC), others=[(lab(LINEAR), runs[LINEAR])],
                                times=_snapshot_times(runs[HC])))
    attempt("fig09.png", need(HC, HC_NONE),
            lambda p: snapshots(runs[HC], p, label=lab(HC),
                                others=[(lab(HC_NONE), runs[HC_NONE])],
                                times=_snapshot_times(runs[HC])))
    others11 = [(lab(n), runs[n]) for n in (LINEAR, ZS) if n in runs]
    attempt("fig11.png", need(HC),
            lambda p: contact_forces(runs[HC], p, nodes=[NODE15, 9], label=lab(HC),
                                     others=others11))
    impact_runs = [n for n in IMPACT_MODELS if n in runs]
    first = impact_runs[0] if impact_runs else None
    attempt("fig12.png", None if first else "no results of any normal model with friction",
            lambda p: impact_zoom(runs[first], p, nodes=[NODE15], label=lab(first),
                                  others=[(lab(n), runs[n]) for n in impact_runs[1:]]))
    attempt("fig12b.png", None if first else "no results of any normal model with friction",
            lambda p: later_impacts_figure([(lab(n), runs[n]) for n in impact_runs], p))
    attempt("fig13.png", need(HC), lambda p: contact_count(runs[HC], p))
    attempt("fig14.png", need(HC),
            lambda p: friction(runs[HC], p, nodes=[NODE15], window=_resting_window(runs[HC])))
    return written


def _node_contacts(results, node: int = NODE15):
    """(onset, end) of ``node``'s debris contacts in onset order (end = last sample time for
    a contact still on)."""
    ev = results.contact_events
    sel = np.flatnonzero((ev["body_a"] == node) & (ev["body_b"] < 0))
    sel = sel[np.argsort(ev["onset_s"][sel], kind="stable")]
    t_end = float(results.time[-1])
    return [(float(ev["onset_s"][i]),
             float(ev["end_s"][i]) if np.isfinite(ev["end_s"][i]) else t_end) for i in sel]


def _after_first_contact(results, span: float):
    """Window from just before node 15's first debris contact, ``span`` long (Fig. 12(b):
    its next impacts and the resting contact between them), or None (the whole run)."""
    contacts = _node_contacts(results)
    if not contacts:
        return None
    t0 = contacts[0][0] - 0.01
    t1 = min(t0 + span, float(results.time[-1]))
    return (t0, t1) if t1 - t0 > 0.02 else None


def _resting_window(results, min_duration: float = 0.02):
    """Window around node 15's first sustained debris contact (at least ``min_duration`` s),
    where the friction model works in stick and slip (Fig. 14), or None (the default: the
    0.2 s after its first contact)."""
    t_end = float(results.time[-1])
    for onset, end in _node_contacts(results):
        if end - onset >= min_duration:
            return (onset - 0.005, min(end + 0.005, t_end))
    return None
