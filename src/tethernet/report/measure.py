"""What the validation report measures: pure functions of the runs' results and the benches.

The building blocks (:func:`thread_force_peaks`, :func:`symmetry_error`, the contact-log
counts, ...) take a results file or an event log. The measure functions below them take the
:class:`Inputs` of a study and return a dict of named quantities, None (or NaN) where the study
lacks what a quantity needs; :mod:`tethernet.report.claims` names them as the measurements
of its claims, and :mod:`tethernet.report.render` writes them out. Nothing here judges a
claim.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from .. import compare as cmp
from . import claims
from .claims import HC, HC_NONE, LINEAR, LN, is_measured

#: normal-force models, in the paper's order of Fig. 10 (linear last)
MODELS = ("zhang_sharf", "herbert_mcwhannel", "lankarani_nikravesh", "lee_wang",
          "hunt_crossley", "linear")
G = 9.81
NODE15 = 15
#: a bench restitution this close to 1 - alpha_c v0 "recovers the nominal restitution"
NOMINAL_MATCH = 1e-4


@dataclass(frozen=True)
class Inputs:
    """What a study gives the measure functions; any part may be missing (a test passes only
    the runs it has).

    rows: the comparison table's rows by configuration name (:func:`tethernet.compare.row`);
    runs: the loaded results by configuration name; deployment, ground: the deployment and
    ground-impact results; benches: :func:`tethernet.report.run.run_benches`; params:
    :func:`tethernet.report.run.parameter_study`; sensitivity_rows and spread: the
    sensitivity reruns' rows and :func:`tethernet.compare.event_spread` of them.
    """

    deployment: Any = None
    rows: dict[str, dict[str, Any]] = field(default_factory=dict)
    runs: dict[str, Any] = field(default_factory=dict)
    ground: Any = None
    benches: dict[str, Any] | None = None
    params: dict[str, Any] | None = None
    sensitivity_rows: list[dict[str, Any]] | None = None
    spread: dict[str, float] = field(default_factory=dict)

    @property
    def hc_name(self) -> str | None:
        """The run that stands for Hunt-Crossley with friction: that one, or the first run."""
        return HC if HC in self.runs else next(iter(self.runs), None)

    @property
    def hc(self):
        """The results of :attr:`hc_name`, None without runs."""
        return self.runs.get(self.hc_name)

    @cached_property
    def node15(self) -> list[dict[str, float]]:
        """Node 15's debris contacts in :attr:`hc`, in order."""
        return node_debris_contacts(self.hc, NODE15) if self.hc is not None else []

    @property
    def model_rows(self) -> list[dict[str, Any]]:
        """The comparison rows in the paper's order of Fig. 10."""
        return [self.rows[c.name] for c in cmp.CONFIGS if c.name in self.rows]

    def row(self, name: str, key: str):
        """Column ``key`` of configuration ``name``'s row, None if absent."""
        return self.rows.get(name, {}).get(key)


def _num(v) -> float | None:
    """``v`` if it is a number, else None."""
    return v if is_measured(v) else None


def _ratio(a, b) -> float | None:
    """a / b, or None when either is missing."""
    return a / b if is_measured(a) and is_measured(b) else None


# ---------------------------------------------------------------- building blocks

def peak_order(first: dict[int, float], tie: float = 1e-3) -> str:
    """'37 and 1 -> 8 -> 15': nodes by the time of their first tension peak, ties (within
    ``tie`` s) joined with 'and'."""
    nodes = sorted((n for n in first if is_measured(first[n])), key=lambda n: first[n])
    groups: list[list[int]] = []
    for n in nodes:
        if groups and abs(first[n] - first[groups[-1][0]]) <= tie:
            groups[-1].append(n)
        else:
            groups.append([n])
    return " -> ".join(" and ".join(map(str, g)) for g in groups) or "-"


def analytic_restitution(a: float) -> float:
    """Restitution ``e`` of a one-degree-of-freedom Hertz-type impact with ``a = lambda v0 /
    kbar`` (docs/model.md §7): the root of ``ln((1 + a)/(1 - e a)) = (1 + e) a`` in (0, 1]."""
    from scipy.optimize import brentq

    if a <= 0.0:
        return 1.0

    def g(e):
        return math.log((1.0 + a) / (1.0 - e * a)) - (1.0 + e) * a

    hi = min(1.0, (1.0 - 1e-12) / a)
    if g(hi) <= 0.0:
        return hi
    return float(brentq(g, 1e-12, hi, xtol=1e-14, rtol=1e-13))


def analytic_bench_restitution(model: str, alpha_c: float, v0: float,
                               damping_ratio: float) -> float:
    """What the impact bench should give: docs/model.md §7's relation for the Hertz-type models (it
    does not depend on ``kbar``), and ``exp(-xi pi / sqrt(1 - xi^2))`` for the linear model
    (an unclamped Kelvin-Voigt contact that ends when the penetration returns to zero)."""
    from ..kernels.laws import NORMAL_MODELS, hysteresis_lambda

    if model == "linear":
        xi = damping_ratio
        return math.exp(-xi * math.pi / math.sqrt(1.0 - xi * xi))
    lam = hysteresis_lambda(NORMAL_MODELS[model], alpha_c, 1.0, v0)
    return analytic_restitution(lam * v0)


def thread_force_peaks(results, node: int, fraction: float = 0.1, count: int = 3):
    """The first ``count`` local maxima of ``node_thread_force_peak`` on ``node`` (paper
    number) above ``fraction`` of that node's largest value: [(t, force)]."""
    name = ("node_thread_force_peak" if "node_thread_force_peak" in results.sample_names
            else "node_thread_force")
    x = results.read(name, (slice(None), node - 1))
    t = results.time
    if len(x) < 3 or not np.any(x > 0):
        return []
    top = fraction * float(np.max(x))
    i = np.flatnonzero((x[1:-1] >= x[:-2]) & (x[1:-1] > x[2:]) & (x[1:-1] > top)) + 1
    return [(float(t[k]), float(x[k])) for k in i[:count]]


def symmetry_error(results) -> tuple[float, float]:
    """Largest distance (m) between a node and the mirror image of its partner under the
    square's reflections (x -> -x, y -> -y, x <-> y), over all nodes and samples, and the time
    where it occurs."""
    ns = int(np.asarray(results.net["nodes_per_side"]).reshape(-1)[0])
    ns2 = ns * ns
    idx = np.arange(ns2)
    r, c = idx // ns, idx % ns
    corner = np.arange(ns2, ns2 + 4)  # 37 (-,-), 38 (+,-), 39 (-,+), 40 (+,+)
    maps = {
        "x": (np.concatenate([r * ns + (ns - 1 - c), ns2 + np.array([1, 0, 3, 2])]),
              np.array([-1.0, 1.0, 1.0])),
        "y": (np.concatenate([(ns - 1 - r) * ns + c, ns2 + np.array([2, 3, 0, 1])]),
              np.array([1.0, -1.0, 1.0])),
        "xy": (np.concatenate([c * ns + r, ns2 + np.array([0, 2, 1, 3])]), None),
    }
    assert len(corner) == 4
    pos = results.node_position[:, :ns2 + 4]  # deployment: small; the paper's nodes
    worst, when = 0.0, math.nan
    for key, (perm, sign) in maps.items():
        if key == "xy":
            image = pos[:, :, [1, 0, 2]]
        else:
            image = pos * sign
        d = np.linalg.norm(pos[:, perm, :] - image, axis=2).max(axis=1)
        k = int(np.argmax(d))
        if d[k] > worst:
            worst, when = float(d[k]), float(results.time[k])
    return worst, when


def active_contacts(ev: dict[str, np.ndarray], t: float, debris_only: bool = False) -> int:
    """Contacts of the event log that are on at time ``t`` (onset <= t < end)."""
    end = np.where(np.isnan(ev["end_s"]), np.inf, ev["end_s"])
    m = (ev["onset_s"] <= t) & (end > t)
    if debris_only:
        m &= ev["body_b"] < 0
    return int(np.count_nonzero(m))


def most_contacts(ev, t0: float, t1: float, debris_only: bool = False):
    """Largest number of simultaneous contacts (event log) with an onset in [t0, t1], and
    when."""
    onsets = ev["onset_s"][(ev["onset_s"] >= t0) & (ev["onset_s"] <= t1)]
    best = (0, math.nan)
    for t in onsets:
        n = active_contacts(ev, float(t), debris_only)
        if n > best[0]:
            best = (n, float(t))
    return best


def active_nodes(ev: dict[str, np.ndarray], t: float) -> list[int]:
    """Nodes in a node-debris contact at time ``t`` (event log)."""
    end = np.where(np.isnan(ev["end_s"]), np.inf, ev["end_s"])
    m = (ev["onset_s"] <= t) & (end > t) & (ev["body_b"] < 0)
    return sorted({int(a) for a in ev["body_a"][m]})


def lateral_waves(results, gap: float = 0.01) -> list[tuple[float, list[int]]]:
    """First contacts of each node with the lateral face, grouped into waves (onsets less than
    ``gap`` s apart): [(time of the wave, nodes)]."""
    ev = results.contact_events
    first: dict[int, float] = {}
    for a, b, t in zip(ev["body_a"], ev["body_b"], ev["onset_s"]):
        if b == -2:
            first[int(a)] = min(first.get(int(a), math.inf), float(t))
    waves: list[tuple[float, list[int]]] = []
    for n, t in sorted(first.items(), key=lambda x: x[1]):
        if waves and t - waves[-1][0] < gap:
            waves[-1][1].append(n)
        else:
            waves.append((t, [n]))
    return [(t, sorted(nodes)) for t, nodes in waves]


def node_debris_contacts(results, node: int) -> list[dict[str, float]]:
    """The event-log rows of ``node``'s contacts with the debris, by onset."""
    ev = results.contact_events
    sel = np.flatnonzero((ev["body_a"] == node) & (ev["body_b"] < 0))
    sel = sel[np.argsort(ev["onset_s"][sel], kind="stable")]
    return [{k: float(ev[k][i]) for k in ev} for i in sel]


def resting_force(results, node: int = NODE15, min_duration: float = 0.02):
    """Normal force of ``node`` while it rests on the debris: the ``contact_force`` samples of
    its first debris contact that lasts at least ``min_duration`` (s), leaving out its first
    fifth and last 5 ms (the settling and the next impact). Returns (median, 5th and 95th
    percentile, (t0, t1)) or None."""
    t_end = float(results.time[-1])
    for c in node_debris_contacts(results, node):
        end = c["end_s"] if np.isfinite(c["end_s"]) else t_end
        if end - c["onset_s"] < min_duration:
            continue
        t0 = c["onset_s"] + 0.2 * (end - c["onset_s"])
        t1 = end - 0.005
        rows = np.flatnonzero((results.time >= t0) & (results.time <= t1))
        if len(rows) < 3:
            continue
        fn = results.read("contact_force", (slice(int(rows[0]), int(rows[-1]) + 1), node - 1,
                                            0))
        return (float(np.median(fn)), float(np.percentile(fn, 5)),
                float(np.percentile(fn, 95)), (t0, t1))
    return None


def corner_mass_collision(results) -> float:
    """First contact between two corner masses (s), or nan."""
    ev = results.contact_events
    ns2 = int(np.asarray(results.net["nodes_per_side"]).reshape(-1)[0]) ** 2
    corner = [(ev[k] > ns2) & (ev[k] <= ns2 + 4) for k in ("body_a", "body_b")]
    m = corner[0] & corner[1]
    return float(np.min(ev["onset_s"][m])) if np.any(m) else math.nan


def position_difference(a, b, times) -> list[tuple[float, float, float]]:
    """(t, RMS over nodes, max over nodes) of the distance between two runs' nodes (m)."""
    out = []
    for t in times:
        if t > min(a.time[-1], b.time[-1]) + 1e-9:
            continue
        ra = a.read("node_position", int(np.argmin(np.abs(a.time - t))))
        rb = b.read("node_position", int(np.argmin(np.abs(b.time - t))))
        d = np.linalg.norm(ra - rb, axis=1)
        out.append((t, float(np.sqrt(np.mean(d * d))), float(d.max())))
    return out


def restitution_stats(results) -> dict[str, float]:
    """Shares of contacts whose restitution is below 0.7: nominal ``1 - alpha_c v0`` (all,
    node-debris, node-node) and the measured exit-speed ratio."""
    ev = results.contact_events
    e = ev["restitution"]
    deb = ev["body_b"] < 0
    ratio = ev["exit_speed_ratio"]
    fin = np.isfinite(ratio)

    def share(mask):
        return float(np.mean(e[mask] < 0.7)) if np.any(mask) else math.nan

    return {"n": int(len(e)), "n_debris": int(deb.sum()), "n_self": int((~deb).sum()),
            "all": share(np.ones(len(e), bool)), "debris": share(deb), "self": share(~deb),
            "exit_ratio": float(np.mean(ratio[fin] < 0.7)) if fin.any() else math.nan,
            "max_v0": float(np.max(ev["v0"])) if len(e) else math.nan,
            "n_low": int(np.count_nonzero(e < 0.7))}


def node_kind(k: int, ns: int) -> str:
    """'corner masses', 'net corner nodes', 'edge nodes' or 'inner nodes' for 0-based node
    ``k`` of a net with ``ns`` nodes a side."""
    if k >= ns * ns:
        return "corner masses"
    r, c = divmod(k, ns)
    edge_r, edge_c = r in (0, ns - 1), c in (0, ns - 1)
    if edge_r and edge_c:
        return "net corner nodes"
    if edge_r or edge_c:
        return "edge nodes"
    return "inner nodes"


# ---------------------------------------------------------------- deployment (docs/model.md §13)

def deployment(inp: Inputs) -> dict[str, Any]:
    """The deployment's tension peaks on nodes 37, 1, 8 and 15 (the first three of each, the
    first's time, node 1's second), the delays between the first peaks, the largest mirror
    error and when, the net's initial span (m) and the run's summary numbers."""
    dep = inp.deployment
    peaks = {n: thread_force_peaks(dep, n) for n in (37, 1, 8, 15)}
    first = {n: (p[0][0] if p else math.nan) for n, p in peaks.items()}
    sym, sym_t = symmetry_error(dep)
    s = dep.summary
    return {"peaks": peaks, "first_peak_37": first[37], "first_peak_1": first[1],
            "first_peak_8": first[8], "first_peak_15": first[15],
            "second_peak_1": peaks[1][1][0] if len(peaks[1]) > 1 else math.nan,
            "order": peak_order(first),
            "delay_37_to_8": first[8] - first[37], "delay_8_to_15": first[15] - first[8],
            "mirror_error": sym, "mirror_error_time": sym_t,
            "span": float(np.max(np.ptp(dep.read("node_position", 0), axis=0))),
            "steps": s["steps_accepted"], "rhs_evaluations": s["rhs_evaluations"],
            "wall_time_s": s["wall_time_s"], "energy_balance_error": s["energy_balance_error"],
            "momentum_drift": s["momentum_drift"]}


# ---------------------------------------------------------------- capture (docs/model.md §13)

def first_contact(inp: Inputs) -> dict[str, Any]:
    """First contact of every model: the earliest, the mean, the spread (s) and how many."""
    fc = [r["first_contact_s"] for r in inp.model_rows if is_measured(r["first_contact_s"])]
    if not fc:
        return {}
    return {"earliest": min(fc), "mean": np.mean(fc), "spread": max(fc) - min(fc),
            "models": len(fc)}


def closure(inp: Inputs) -> dict[str, Any]:
    """Closure of every model: the earliest and latest time and the models', the mean, and the
    integration's spread of it (s)."""
    cl = [(r["closure_s"], r["label"]) for r in inp.model_rows if is_measured(r["closure_s"])]
    if not cl:
        return {}
    (lo, lo_label), (hi, hi_label) = min(cl), max(cl)
    return {"earliest": lo, "earliest_model": lo_label, "latest": hi, "latest_model": hi_label,
            "mean": np.mean([v for v, _ in cl]), "spread": inp.spread.get("closure_s")}


def reopening(inp: Inputs) -> dict[str, Any]:
    """Re-opening of HC with and without friction, the delay friction adds and the
    integration's spread of the re-opening (s)."""
    with_f, without = inp.row(HC, "reopen_s"), inp.row(HC_NONE, "reopen_s")
    return {"with_friction": with_f, "without_friction": without,
            "friction_delay": with_f - without if is_measured(with_f) and is_measured(without)
            else None,
            "spread": inp.spread.get("reopen_s")}


def corner_collision(inp: Inputs) -> dict[str, Any]:
    """When two corner masses first touch, in :attr:`Inputs.hc` (s)."""
    return {"time": corner_mass_collision(inp.hc) if inp.hc is not None else math.nan}


def node15(inp: Inputs) -> dict[str, Any]:
    """Node 15's first impact in :attr:`Inputs.hc` (peak normal force, duration, speed), its
    debris contacts and the force while it rests on the top face (:func:`resting_force`)."""
    rest = resting_force(inp.hc) if inp.hc is not None else None
    contacts = inp.node15
    return {"peak": inp.row(inp.hc_name, "node15_peak_force_N"),
            "duration": inp.row(inp.hc_name, "node15_impact_duration_s"),
            "v0": contacts[0]["v0"] if contacts else math.nan, "contacts": contacts,
            "rest": rest, "resting_force": rest[0] if rest else None,
            "label": inp.row(inp.hc_name, "label"),
            "t_end": float(inp.hc.time[-1]) if inp.hc is not None else math.nan}


def contacts(inp: Inputs) -> dict[str, Any]:
    """Contacts of :attr:`Inputs.hc` (event log): node-debris contacts at node 15's first
    peak and the nodes in them, all contacts at 1.95 s, the most at once with an onset in
    1.9-2.0 s and when, the waves of first lateral-face contacts, the share of samples after
    2.5 s with more than 8 contacts, the most at once, and counts by face."""
    hc, n15 = inp.hc, inp.node15
    out: dict[str, Any] = {"at_first_impact": None, "at_195": None, "most_near_195": None,
                           "most_near_195_time": math.nan, "top_nodes": [], "waves": []}
    if hc is not None and n15:
        ev = hc.contact_events
        out["at_first_impact"] = active_contacts(ev, n15[0]["peak_time_s"], debris_only=True)
        out["at_195"] = active_contacts(ev, 1.95) if hc.time[-1] >= 1.95 else None
        if hc.time[-1] >= 2.0:
            out["most_near_195"], out["most_near_195_time"] = most_contacts(ev, 1.9, 2.0)
        out["top_nodes"] = active_nodes(ev, n15[0]["peak_time_s"])
        out["waves"] = lateral_waves(hc)
        out["by_face"] = {k: int(np.count_nonzero(ev["body_b"] == -k)) for k in (1, 2, 3, 4, 5)}
        out["node_node"] = int(np.count_nonzero(ev["body_b"] > 0))
        out["total"] = hc.summary["contact_count"]
        out["most_at_once"] = hc.summary["max_simultaneous_contacts"]
    waves = out["waves"]
    out["first_wave_size"] = len(waves[0][1]) if waves else 0
    out["wave_gap"] = waves[1][0] - waves[0][0] if len(waves) > 1 else None
    out["later_share_over_8"] = out["later_most"] = None
    if hc is not None and len(hc.time) > 1 and hc.time[-1] > 2.5:
        cnt = hc.read("contact_count", slice(None)).sum(axis=1)
        out["later_share_over_8"] = float(np.mean(cnt[hc.time > 2.5] > 8))
        out["later_most"] = hc.summary["max_simultaneous_contacts"]
    return out


def linear_deficit(inp: Inputs) -> dict[str, Any]:
    """Node 15's first-impact peak force with the linear model and with HC (both with
    friction), and the linear model's shortfall 1 - linear / HC."""
    plin, phc = inp.row(LINEAR, "node15_peak_force_N"), inp.row(HC, "node15_peak_force_N")
    return {"linear": plin, "hc": phc,
            "deficit": (1.0 - plin / phc) if is_measured(plin) and is_measured(phc) else None}


def restitution(inp: Inputs) -> dict[str, Any]:
    """:func:`restitution_stats` of HC with friction; empty without that run."""
    return restitution_stats(inp.hc) if inp.hc is not None and inp.hc_name == HC else {}


def friction_motion(inp: Inputs) -> dict[str, Any]:
    """Distance between the same nodes of HC with and without friction, and of HC and the
    linear model, at 2, 4, 5, 6, 7 s (:func:`position_difference`); the RMS distance at 4 s
    (before the corner masses collide); and how much friction moves closure (s)."""
    times = (2.0, 4.0, 5.0, 6.0, 7.0)
    pd = (position_difference(inp.runs[HC], inp.runs[HC_NONE], times)
          if HC in inp.runs and HC_NONE in inp.runs else [])
    before = [p for p in pd if p[0] <= 4.0]
    pl = position_difference(inp.runs[HC], inp.runs[LINEAR], times) \
        if pd and LINEAR in inp.runs else []
    cl, cl0 = inp.row(HC, "closure_s"), inp.row(HC_NONE, "closure_s")
    ro, ro0 = inp.row(HC, "reopen_s"), inp.row(HC_NONE, "reopen_s")
    return {"with_without": pd, "hc_linear": pl, "before": before[-1] if before else None,
            "rms_before_collision": before[-1][1] if before else None,
            "last": pd[-1] if pd else None,
            "closure_change": cl - cl0 if is_measured(cl) and is_measured(cl0) else None,
            "reopen_change": ro - ro0 if is_measured(ro) and is_measured(ro0) else None}


def comparison(inp: Inputs) -> dict[str, Any]:
    """The comparison table's rows, in the paper's order of Fig. 10."""
    return {"rows": inp.model_rows}


def node15_by_model(inp: Inputs) -> dict[str, Any]:
    """Node 15's first-impact peak (N) and duration (s) per model as (label, peak, duration),
    HC's peak, and the spread of the non-linear models' peaks (largest / smallest - 1)."""
    rows = [(r["label"], r["node15_peak_force_N"], r["node15_impact_duration_s"])
            for r in inp.model_rows]
    nonlin = [inp.rows[n]["node15_peak_force_N"] for n in inp.rows
              if not n.startswith("linear") and is_measured(inp.rows[n]["node15_peak_force_N"])]
    return {"rows": rows, "hc": inp.row(HC, "node15_peak_force_N"),
            "nonlinear_spread": max(nonlin) / min(nonlin) - 1 if len(nonlin) >= 2 else None}


# ---------------------------------------------------------------- cost

def wall_times(inp: Inputs) -> dict[str, Any]:
    """Wall time (s) of each configuration's capture."""
    return {name: _num(r["wall_time_s"]) for name, r in inp.rows.items()}


def cost(inp: Inputs) -> dict[str, Any]:
    """Cost ratios: HC with / without friction in wall time and right-hand-side evaluations,
    LN / HC in both, the configuration with the most evaluations, each configuration's
    evaluations relative to HC without friction (and the smallest and largest of those with
    friction), and the scatter of HC's evaluations when atol moves by 1 % (the largest /
    smallest of those runs, minus 1)."""
    hce, ref = inp.row(HC, "rhs_evaluations"), inp.row(HC_NONE, "rhs_evaluations")
    nudged = [r["rhs_evaluations"] for r in (inp.sensitivity_rows or [])
              if r["config"] in cmp.NUDGED and is_measured(r["rhs_evaluations"])]
    if is_measured(hce):
        nudged.append(hce)
    rows = inp.model_rows
    slowest = max(rows, key=lambda r: r["rhs_evaluations"] or 0) if rows else None
    relative_e = {r["config"]: _ratio(r["rhs_evaluations"], ref) for r in rows}
    with_friction = [r["rhs_evaluations"] for r in rows if r["config"] != HC_NONE]
    return {"wall_ratio": _ratio(inp.row(HC, "wall_time_s"), inp.row(HC_NONE, "wall_time_s")),
            "evaluation_ratio": _ratio(hce, ref),
            "ln_wall_ratio": _ratio(inp.row(LN, "wall_time_s"), inp.row(HC, "wall_time_s")),
            "ln_evaluation_ratio": _ratio(inp.row(LN, "rhs_evaluations"), hce),
            "most_evaluations": slowest["label"] if slowest else None,
            "relative_evaluations": relative_e,
            "least_with_friction": (min(with_friction) / ref
                                    if is_measured(ref) and len(rows) > 1 else None),
            "most_relative": (max(r["rhs_evaluations"] for r in rows) / ref
                              if is_measured(ref) and len(rows) > 1 else None),
            "atol_scatter": max(nudged) / min(nudged) - 1.0 if len(nudged) > 1 else None}


# ---------------------------------------------------------------- sensitivity

EVENTS = ("first_contact_s", "closure_s", "reopen_s")


def sensitivity(inp: Inputs) -> dict[str, Any]:
    """The sensitivity reruns' rows and their spread of each event; each model's events minus
    HC-with-friction's, against that spread: per event [(label, exceeds the spread,
    difference)]; the largest first-contact
    difference; the seven models' own span of each event; the largest multiple of the spread
    by which a re-opening difference exceeds it; and the paper's and our re-opening delay
    from friction."""
    spread, ref = inp.spread, inp.rows.get(HC)
    differences: dict[str, list[tuple[str, bool, float]]] = {}
    for key in EVENTS:
        s = spread.get(key)
        for r in inp.model_rows:
            if r["config"] == HC or not (is_measured(r[key]) and ref and is_measured(ref[key])):
                continue
            d = r[key] - ref[key]
            differences.setdefault(key, []).append((r["label"], is_measured(s) and abs(d) > s,
                                                    d))
    fcd = [abs(r["first_contact_s"] - ref["first_contact_s"]) for r in inp.model_rows
           if ref and is_measured(r["first_contact_s"]) and is_measured(ref["first_contact_s"])]
    sro = spread.get("reopen_s")
    over_ro = [abs(d) / sro for _, big, d in differences.get("reopen_s", []) if big]
    paper_delay = (claims.paper_value("capture.reopen_with_friction", "with_friction")
                   - claims.paper_value("capture.reopen_without_friction", "without_friction"))
    ours = reopening(inp)["friction_delay"]
    return {"rows": inp.sensitivity_rows or [], "spread": spread,
            "differences": differences, "first_contact_max": max(fcd) if fcd else None,
            "model_span": cmp.event_spread(inp.model_rows),
            "reopen_excess": max(over_ro) if over_ro else None,
            "paper_delay": paper_delay,
            "paper_delay_exceeds_spread": paper_delay > sro if is_measured(sro) else None,
            "delay": ours, "delay_same_sign": ours > 0 if ours is not None else None}


# ---------------------------------------------------------------- checks with an exact answer

def ground(inp: Inputs) -> dict[str, Any]:
    """Ground impact: per kind of node (corner masses, ...) the analytic free-fall touchdown
    t = sqrt(2 (1 - R_i) / g) and the first onset in the event log of each node that touched,
    in the order they land; the earliest analytic touchdown; the kind with the largest error;
    how many nodes never touched."""
    g = inp.ground
    ev = g.contact_events
    radius = g.net["node_radius"]
    ns = int(np.asarray(g.net["nodes_per_side"]).reshape(-1)[0])
    groups: dict[str, list[tuple[float, float, float]]] = {}
    for k in range(len(radius)):
        sel = (ev["body_a"] == k + 1) & (ev["body_b"] < 0)
        if not np.any(sel):
            continue
        onset = float(np.min(ev["onset_s"][sel]))
        exact = math.sqrt(2.0 * (1.0 - radius[k]) / G)
        groups.setdefault(node_kind(k, ns), []).append((exact, onset, onset - exact))
    kinds = sorted(groups, key=lambda k: groups[k][0][0])
    return {"status": g.status,
            "rows": [(k, len(groups[k]), groups[k][0][0], groups[k][0][1],
                      max((x[2] for x in groups[k]), key=abs)) for k in kinds],
            "first_touch": min((x[0] for v in groups.values() for x in v), default=math.nan),
            "worst_kind": max(groups, key=lambda k: max(abs(x[2]) for x in groups[k]))
            if groups else "-",
            "untouched": len(radius) - sum(len(v) for v in groups.values())}


def impact_bench(inp: Inputs) -> dict[str, Any]:
    """The impact bench of every model: its rows, the largest error against the analytic
    restitution, the models within :data:`NOMINAL_MATCH` of 1 - alpha_c v0, Hunt-Crossley's
    row; and the drag bench."""
    b = inp.benches
    rows = b["impact"]
    return {"alpha_c": b["alpha_c"], "linear_xi": b["linear_xi"], "rows": rows,
            "worst_error": max(abs(r["restitution"] - r["analytic_restitution"]) for r in rows),
            "at_nominal": [r["model"] for r in rows
                           if abs(r["restitution"] - r["nominal_restitution"]) < NOMINAL_MATCH],
            "hunt_crossley": next(r for r in rows if r["model"] == "hunt_crossley"),
            "drag": b["drag"]}


def parameters(inp: Inputs) -> dict[str, Any]:
    """The parameter study: node 15's first impact under both readings of the net nodes'
    stiffness factor, its peak against ``contact.net_stiffness_factor`` with the power-law
    fit and the factor that would give the paper's peak, the impact speed that would give it
    at the default factor (peak ~ v0^1.2), the bench against alpha_c and its undamped
    peak, and the ``faces`` geometry's contacts; empty without a parameter study."""
    p = inp.params
    if not p:
        return {}
    target = claims.paper_value("capture.node15_peak", "peak")
    out: dict[str, Any] = {"factor": p["factor"], "readings": p["readings"],
                           "alpha": p["alpha"], "faces": p["faces"],
                           "slope": None, "factor_for_paper": None, "speed_for_paper": None,
                           "target": target}
    fac = [(a, b) for a, b, _, _ in p["factor"] if is_measured(b)]
    if len(fac) >= 2:
        slope, icpt = np.polyfit(np.log([a for a, _ in fac]), np.log([b for _, b in fac]), 1)
        out["slope"] = slope
        out["factor_for_paper"] = math.exp((math.log(target) - icpt) / slope)
    peak = inp.row(inp.hc_name, "node15_peak_force_N")
    v0 = inp.node15[0]["v0"] if inp.node15 else math.nan
    if is_measured(peak) and is_measured(v0):
        out["speed_for_paper"] = v0 * (target / peak) ** (1 / 1.2)
    out["undamped_peak"] = next((b for a, b, _ in p["alpha"] if a == 0.0), math.nan)
    return out


#: the measure functions, by the name a claim gives as its ``measure``
MEASURES = {fn.__name__: fn for fn in (
    deployment, first_contact, closure, reopening, corner_collision, node15, contacts,
    linear_deficit, restitution, friction_motion, comparison, node15_by_model, wall_times, cost,
    sensitivity, ground, impact_bench, parameters)}


def all_measurements(inp: Inputs) -> dict[str, dict[str, Any]]:
    """Every measure function of :data:`MEASURES` on ``inp``, by name (``ground`` and
    ``impact_bench`` only where ``inp`` has that run and those benches)."""
    skip = {"ground": inp.ground is None, "impact_bench": inp.benches is None}
    return {name: fn(inp) for name, fn in MEASURES.items() if not skip.get(name)}


def measure_claim(claim: claims.Claim, inp: Inputs) -> dict[str, Any]:
    """The measurement of one claim: its measure function on ``inp``."""
    return MEASURES[claim.measure](inp)
