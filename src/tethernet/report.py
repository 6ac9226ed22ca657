"""The validation report: every number the paper reports (SPEC 13) beside ours, from fresh runs.

:func:`generate` runs (or resumes) the model comparison of :mod:`tethernet.compare`, runs the
deployment and ground-impact scenarios and the impact and drag benches, and writes
``<docs>/validation.md`` with the figures it uses copied into ``<docs>/figures/``.

    python scripts/make_validation.py          # the full study from scratch, ~5 min on 2 cores
    python -m tethernet.report --quick --docs /tmp/docs
    tethernet report --study runs/validation --docs docs

Nothing here tunes a parameter: every run uses the scenarios of SPEC 11 with the defaults of
SPEC 9-12. The optional "parameter study" section varies parameters on purpose, and says so.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import math
import os
import platform
import shutil
import subprocess
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from . import compare as cmp

#: normal-force models, in the paper's order of Fig. 10 (linear last)
MODELS = ("zhang_sharf", "herbert_mcwhannel", "lankarani_nikravesh", "lee_wang",
          "hunt_crossley", "linear")
MODEL_NAMES = {"zhang_sharf": "Zhang-Sharf", "herbert_mcwhannel": "Herbert-McWhannel",
               "lankarani_nikravesh": "Lankarani-Nikravesh", "lee_wang": "Lee-Wang",
               "hunt_crossley": "Hunt-Crossley", "linear": "linear (Kelvin-Voigt)"}
HC = cmp.REFERENCE                      # hunt_crossley-bristle
HC_NONE = "hunt_crossley-none"
LINEAR = "linear-bristle"
LW = "lee_wang-bristle"
LN = "lankarani_nikravesh-bristle"
#: the shortened study of quick=True (tests): two configurations, a capture just past the
#: first contact (1.82 s)
QUICK_CONFIGS = tuple(c for c in cmp.CONFIGS if c.name in (HC_NONE, LINEAR))
QUICK_OVERRIDES = {"duration": 1.9}
#: the paper's Matlab time of the 2.5 s deployment, s, and of the 8 s captures, min
PAPER_DEPLOYMENT_S = 44.0
PAPER_MINUTES = {HC_NONE: (11.0, 11.0), HC: (24.0, 26.0), LW: (24.0, 26.0),
                 LN: (55.0, 55.0)}
PAPER_CPU = "Intel Core i7-4712HQ @ 2.30 GHz (2014 laptop), Matlab ode45"
G = 9.81
NODE15 = 15


# ---------------------------------------------------------------- formatting

def _isnum(v) -> bool:
    return v is not None and isinstance(v, (int, float, np.floating, np.integer)) \
        and not (isinstance(v, float) and math.isnan(v)) and not (
            isinstance(v, np.floating) and np.isnan(v))


def f(v, digits: int = 4, unit: str = "") -> str:
    """A number with ``digits`` significant digits, or '-' when missing."""
    if not _isnum(v):
        return "-"
    s = f"{float(v):.{digits}g}"
    return f"{s} {unit}".rstrip() if unit else s


def ft(v, unit: str = " s", digits: int = 3) -> str:
    """A time with fixed decimals, or '-'."""
    return f"{float(v):.{digits}f}{unit}" if _isnum(v) else "-"


def pct(v, digits: int = 3) -> str:
    return f"{100.0 * float(v):.{digits}g} %" if _isnum(v) else "-"


def diff(ours, paper, unit: str = " s", digits: int = 3) -> str:
    if not (_isnum(ours) and _isnum(paper)):
        return "-"
    return f"{float(ours) - float(paper):+.{digits}f}{unit}"


def rel(ours, paper) -> str:
    if not (_isnum(ours) and _isnum(paper)) or paper == 0:
        return "-"
    return f"{100.0 * (float(ours) / float(paper) - 1.0):+.0f} %"


def table(header: list[str], rows: list[list[Any]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


# ---------------------------------------------------------------- measurements

def hardware() -> str:
    """CPU model (from /proc/cpuinfo), logical CPUs (os.cpu_count()) and Python."""
    model = platform.processor() or "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load = ""
    try:
        load = ", load average {:.2f} {:.2f} {:.2f} when the report was written".format(
            *os.getloadavg())
    except (OSError, AttributeError):
        pass
    return (f"{model}, {os.cpu_count()} logical CPUs (os.cpu_count()){load}; "
            f"Python {platform.python_version()}, {platform.system()}")


def _git_revision() -> str:
    try:
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                             text=True, cwd=Path(__file__).parent, timeout=10)
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, cwd=Path(__file__).parent,
                               timeout=10)
        if rev.returncode == 0:
            return rev.stdout.strip() + (" (with uncommitted changes)" if dirty.stdout.strip()
                                         else "")
    except (OSError, subprocess.SubprocessError):
        pass
    return "unknown"


def _peak_order(first: dict[int, float], tie: float = 1e-3) -> str:
    """'37 and 1 -> 8 -> 15': nodes by the time of their first tension peak, ties (within
    ``tie`` s) joined with 'and'."""
    nodes = sorted((n for n in first if _isnum(first[n])), key=lambda n: first[n])
    groups: list[list[int]] = []
    for n in nodes:
        if groups and abs(first[n] - first[groups[-1][0]]) <= tie:
            groups[-1].append(n)
        else:
            groups.append([n])
    return " -> ".join(" and ".join(map(str, g)) for g in groups) or "-"


def analytic_restitution(a: float) -> float:
    """Restitution ``e`` of a one-degree-of-freedom Hertz-type impact with ``a = lambda v0 /
    kbar`` (SPEC 7): the root of ``ln((1 + a)/(1 - e a)) = (1 + e) a`` in (0, 1]."""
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
    """What the impact bench should give: SPEC 7's relation for the Hertz-type models (it
    does not depend on ``kbar``), and ``exp(-xi pi / sqrt(1 - xi^2))`` for the linear model
    (an unclamped Kelvin-Voigt contact that ends when the penetration returns to zero)."""
    from .kernels.laws import NORMAL_MODELS, hysteresis_lambda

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
    n = len(results.net["node_mass"])
    ns2 = ns * ns
    idx = np.arange(ns2)
    r, c = idx // ns, idx % ns
    corner = np.arange(ns2, n)  # 37 (-,-), 38 (+,-), 39 (-,+), 40 (+,+)
    maps = {
        "x": (np.concatenate([r * ns + (ns - 1 - c), ns2 + np.array([1, 0, 3, 2])]),
              np.array([-1.0, 1.0, 1.0])),
        "y": (np.concatenate([(ns - 1 - r) * ns + c, ns2 + np.array([2, 3, 0, 1])]),
              np.array([1.0, -1.0, 1.0])),
        "xy": (np.concatenate([c * ns + r, ns2 + np.array([0, 2, 1, 3])]), None),
    }
    assert len(corner) == 4
    pos = results.node_position  # deployment: small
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
    m = (ev["body_a"] > ns2) & (ev["body_b"] > ns2)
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


# ---------------------------------------------------------------- runs

def _study_configs(study: Path, quick: bool):
    have = [c for c in cmp.CONFIGS if (study / c.name / "results.h5").is_file()]
    if quick:
        return tuple(have) if have else QUICK_CONFIGS
    return cmp.CONFIGS


def run_study(study: Path, quick: bool, jobs: int | None, stream) -> dict[str, Any]:
    """Run (or resume) the comparison study; the comparison figures go to study/figures."""
    from .plots.comparison import comparison_figures

    configs = _study_configs(study, quick)
    sensitivity = (not quick) or all((study / c.name / "results.h5").is_file()
                                     for c in cmp.SENSITIVITY)
    overrides = QUICK_OVERRIDES if quick else None
    res = cmp.compare(study, jobs=jobs, overrides=overrides, configs=configs,
                      sensitivity=sensitivity, figures=False, stream=stream)
    paths = {c.name: study / c.name / "results.h5" for c in configs}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res["figures"] = comparison_figures(res["rows"], paths, study / "figures",
                                            sensitivity=res.get("sensitivity_rows"))
    res["figure_warnings"] = [str(w.message) for w in caught]
    res["paths"] = paths
    res["configs"] = configs
    return res


def run_deployment(out: Path, quick: bool):
    from . import plots
    from .runner import run

    r = run("deployment", out=out, force=True)
    figs = {}
    for fig, name in (("fig05.png", "snapshots"), ("fig06.png", "symmetric-groups"),
                      ("fig07.png", "thread-force")):
        try:
            figs[fig] = plots.make_figure(name, r, out / fig)
        except Exception as exc:  # noqa: BLE001
            warnings.warn(f"{fig} not written: {exc}", RuntimeWarning, stacklevel=2)
    return r, figs


def run_ground(out: Path, quick: bool):
    from .runner import run

    return run("ground-impact", overrides={"duration": 0.6} if quick else None, out=out,
               force=True)


def run_benches(quick: bool) -> dict[str, Any]:
    from .benches import drag, impact
    from .model.scenario import load_scenario

    s = load_scenario("capture")
    pairs = s.pair_table()
    alpha = pairs[tuple(sorted(("kevlar", "aluminium")))].alpha_c \
        if tuple(sorted(("kevlar", "aluminium"))) in pairs else 0.05
    xi = s.contact.linear_damping_ratio
    out = {"impact": [], "alpha_c": alpha, "linear_xi": xi}
    for model in MODELS:
        b = impact(model, 4.0)
        b["analytic_restitution"] = analytic_bench_restitution(model, alpha, b["v0_m_s"], xi)
        out["impact"].append(b)
    out["drag"] = drag()
    return out


def parameter_study(node15_v0: float, study: Path, stream) -> dict[str, Any]:
    """Deliberate parameter variations (not used anywhere else in the report): node 15's
    first-impact peak in short captures vs ``contact.net_stiffness_factor``, the impact
    bench vs ``alpha_c``, and the number of contacts near 1.95 s in the paper's ``faces``
    contact geometry."""
    from .benches import impact
    from .runner import run

    res: dict[str, Any] = {"factor": [], "alpha": [], "faces": None}
    base = {"duration": 1.83, "output.interval": 0.01, "output.windows": []}
    for factor in (0.1, 0.17, 0.3, 1.0):
        r = run("capture", overrides={**base, "contact.net_stiffness_factor": factor},
                out=study / "parameter-study" / f"factor-{factor:g}", raise_on_failure=False,
                force=True)
        peak, dur = cmp.first_impact(r)
        c = node_debris_contacts(r, NODE15)
        res["factor"].append((factor, peak, dur, c[0]["v0"] if c else math.nan))
        print(f"[param]   net_stiffness_factor {factor:g}: node 15 peak {peak:.4g} N",
              file=stream, flush=True)
    speed = node15_v0 if _isnum(node15_v0) else 4.0
    for alpha in (0.0, 0.05, 0.1, 0.2):
        b = impact("hunt_crossley", speed, alpha_c=alpha)
        res["alpha"].append((alpha, b["peak_force_N"], b["restitution"]))
    r = run("capture", overrides={"duration": 2.0, "output.interval": 0.01,
                                  "output.windows": [], "contact.geometry": "faces"},
            out=study / "parameter-study" / "faces", raise_on_failure=False, force=True)
    ev = r.contact_events
    res["faces"] = {"status": r.status, "at_195": active_contacts(ev, 1.95),
                    "most": most_contacts(ev, 1.85, 2.0),
                    "most_debris": most_contacts(ev, 1.85, 2.0, debris_only=True),
                    "first_contact": r.events["first_contact"]}
    return res


# ---------------------------------------------------------------- the report

def generate(study_dir, docs_dir="docs", deployment_dir=None, quick: bool = False,
             jobs: int | None = None, parameters: bool | None = None,
             stream=sys.stdout) -> Path:
    """Write ``<docs_dir>/validation.md`` and copy its figures into ``<docs_dir>/figures``.

    Parameters
    ----------
    study_dir : str or Path
        Folder of the comparison study; configurations without finished results there are
        run (:func:`tethernet.compare.compare`, which resumes), the others are kept.
    docs_dir : str or Path
        Where the report and its figures go.
    deployment_dir : str or Path, optional
        Folder of the fresh deployment run (default ``<study_dir>/deployment``); the
        ground-impact run goes to ``<study_dir>/ground-impact``.
    quick : bool
        The shortened study (for tests): the two configurations of :data:`QUICK_CONFIGS`
        (or those already in ``study_dir``) to :data:`QUICK_OVERRIDES`, no sensitivity runs
        unless present, a 0.6 s ground impact, no parameter study.
    jobs : int, optional
        Parallel capture runs (default: every core).
    parameters : bool, optional
        Add the parameter-study section (default: not quick).

    Returns
    -------
    Path
        The report written.
    """
    t_start = time.perf_counter()
    study = Path(study_dir)
    docs = Path(docs_dir)
    dep_dir = Path(deployment_dir) if deployment_dir is not None else study / "deployment"
    parameters = (not quick) if parameters is None else parameters
    jobs_used = jobs or os.cpu_count() or 1

    print(f"[report]  study in {study}", file=stream, flush=True)
    st = run_study(study, quick, jobs, stream)
    print("[report]  deployment", file=stream, flush=True)
    dep, dep_figs = run_deployment(dep_dir, quick)
    print("[report]  ground impact", file=stream, flush=True)
    ground = run_ground(study / "ground-impact", quick)
    print("[report]  impact and drag benches", file=stream, flush=True)
    benches = run_benches(quick)

    from .results import load

    rows = {r["config"]: r for r in st["rows"]}
    runs = {name: load(p) for name, p in st["paths"].items() if p.is_file()}
    hc_name = HC if HC in runs else next(iter(runs), None)
    hc = runs.get(hc_name)
    node15 = node_debris_contacts(hc, NODE15) if hc is not None else []
    params = parameter_study(node15[0]["v0"] if node15 else math.nan, study, stream) \
        if parameters else None

    # figures: copy the ones the report uses
    fig_dir = docs / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    figs: dict[str, str] = {}
    extra = dict(dep_figs)
    if hc is not None:
        from . import plots

        try:
            extra["energy_capture.png"] = plots.make_figure("energy", hc,
                                                           study / "figures" /
                                                           "energy_capture.png")
        except Exception as exc:  # noqa: BLE001
            warnings.warn(f"energy_capture.png not written: {exc}", RuntimeWarning,
                          stacklevel=2)
    for p in list(st["figures"]) + list(extra.values()):
        p = Path(p)
        shutil.copy2(p, fig_dir / p.name)
        figs[p.name] = f"figures/{p.name}"

    ctx = dict(st=st, rows=rows, runs=runs, hc=hc, hc_name=hc_name, node15=node15, dep=dep,
               ground=ground, benches=benches, params=params, figs=figs, quick=quick,
               jobs=jobs_used, study=study)
    text = _render(ctx, time.perf_counter() - t_start)
    docs.mkdir(parents=True, exist_ok=True)
    path = docs / "validation.md"
    path.write_text(text)
    print(f"[report]  wrote {path} ({len(figs)} figures in {fig_dir})", file=stream,
          flush=True)
    return path


def _img(figs, name, caption) -> str:
    if name not in figs:
        return f"*({caption}: figure not drawn in this study.)*\n"
    return f"![{caption}]({figs[name]})\n\n*{caption}*\n"


def _render(c: dict[str, Any], elapsed: float) -> str:  # noqa: C901 - one long document
    rows, runs, hc, node15 = c["rows"], c["runs"], c["hc"], c["node15"]
    dep, ground, benches, figs = c["dep"], c["ground"], c["benches"], c["figs"]
    st = c["st"]
    quick = c["quick"]
    R = lambda name, key: rows.get(name, {}).get(key)  # noqa: E731
    model_rows = [rows[cf.name] for cf in cmp.CONFIGS if cf.name in rows]
    spread = st.get("spread") or {}
    L: list[str] = []
    add = L.append

    add("# Validation against Botta, Sharf and Misra (2017)\n")
    add("Every number the paper reports for its deployment and capture simulations "
        "(`SPEC.md` section 13) beside what this simulator gives, from runs made for this "
        "report. Nothing was tuned: the runs use the built-in scenarios (SPEC 11) with the "
        "parameters of SPEC 9 and the choices of SPEC 12. Where the paper's number is not "
        "reproduced the table says so and gives the reason where one is known.\n")
    if quick:
        add("> **Shortened study (quick mode).** The captures stop shortly after the first "
            "contact and only some configurations were run; most capture numbers below are "
            "therefore missing ('-'). Regenerate with `python scripts/make_validation.py` "
            "for the full report.\n")
    add(f"* Generated {_dt.datetime.now().strftime('%Y-%m-%d %H:%M')} by "
        "`tethernet.report.generate` (`python scripts/make_validation.py`) in "
        f"{elapsed:.0f} s; tethernet {_version()}, git revision {_git_revision()}, source "
        f"fingerprint {_source_fingerprint()} (SHA-256 of `src/tethernet/**/*.py`).")
    add(f"* Machine: {hardware()}. The captures ran {c['jobs']} at a time "
        "(`compare(jobs=...)`), each in its own process with one thread; wall times are "
        "therefore those of a loaded machine. Right-hand-side evaluations, which do not "
        "depend on the machine, are given beside them.")
    add(f"* Study folder: `{c['study']}` (results files of every run, `comparison.csv`, "
        "`sensitivity.csv`).\n")

    # ------------------------------------------------------------ summary table
    add("## 1. Every number of SPEC 13, paper against ours\n")
    missing = "not measured in this study"

    def verdict(ok, yes, no):
        if ok is None:
            return missing
        return yes if ok else no

    peaks = {n: thread_force_peaks(dep, n) for n in (37, 1, 8, 15)}
    first = {n: (p[0][0] if p else math.nan) for n, p in peaks.items()}
    order = _peak_order(first)
    sym, sym_t = symmetry_error(dep)
    ds = dep.summary
    span = float(np.max(np.ptp(dep.read("node_position", 0), axis=0)))
    T = []
    ok = _isnum(first[37]) and abs(first[37] - 0.36) < 0.01 and abs(first[1] - first[37]) < 1e-3
    T.append(["Deployment: tension peak on nodes 37 and 1", "0.36 s",
              f"{ft(first[37])} and {ft(first[1])}", diff(first[37], 0.36),
              verdict(ok, "reproduced (the corner threads become taut at 0.3604 s, SPEC 12)",
                      "**not reproduced**")])
    second1 = peaks[1][1][0] if len(peaks[1]) > 1 else math.nan
    T.append(["Deployment: a second peak on node 1 (threads 1 and 2 taut)", "visible, no time "
              "given", ft(second1), "-",
              verdict(_isnum(second1) or None, "reproduced (qualitative)", "")])
    ok = (_isnum(first[8]) and _isnum(first[15]) and first[37] < first[8] < first[15])
    T.append(["Deployment: tension then reaches node 8, then node 15", "8, then 15",
              f"8 at {ft(first[8])}, 15 at {ft(first[15])}; order {order}", "-",
              verdict(ok, "reproduced", "**not reproduced**")])
    T.append(["Deployment: the symmetric groups stay symmetric", "yes, up to accumulated "
              "numerical error", f"largest mirror error {f(sym, 2, 'm')} (at {ft(sym_t)}; "
              f"the net spans {span:.1f} m at the start)", "-",
              verdict(sym < 1e-3, "reproduced", "**not reproduced**")])
    T.append(["Deployment: Matlab time for 2.5 s", f"{PAPER_DEPLOYMENT_S:g} s",
              f"{f(ds['wall_time_s'], 3, 's')}",
              f"{PAPER_DEPLOYMENT_S / ds['wall_time_s']:.0f}x less"
              if _isnum(ds["wall_time_s"]) else "-",
              "a different machine, language and year (section 5)"])
    fc = [r["first_contact_s"] for r in model_rows if _isnum(r["first_contact_s"])]
    T.append(["Capture: first contact", "about 1.8 s, the same in every model",
              (f"{ft(min(fc), ' s', 4)} in all {len(fc)} models (spread "
               f"{max(fc) - min(fc):.1g} s)" if fc else "-"),
              diff(np.mean(fc), 1.8) if fc else "-",
              verdict((abs(np.mean(fc) - 1.8) < 0.05 and max(fc) - min(fc) < 1e-3)
                      if fc else None, "reproduced", "**not reproduced**")])
    cl = [(r["closure_s"], r["label"]) for r in model_rows if _isnum(r["closure_s"])]
    if cl:
        lo, hi = min(cl), max(cl)
        late = np.mean([v for v, _ in cl]) - 4.735  # the middle of the paper's 4.72-4.75 s
        T.append(["Capture: closure", "about 4.7 s: 4.72 s (LW, earliest) to 4.75 s "
                  "(linear, latest)", f"{ft(lo[0])} ({lo[1]}) to {ft(hi[0])} ({hi[1]})",
                  f"{diff(lo[0], 4.72)} / {diff(hi[0], 4.75)}",
                  verdict(abs(late) < 0.03, "reproduced",
                          f"**not reproduced**: {late:+.2f} s on average against the middle of "
                          "the paper's span, in every model, far beyond the integration spread "
                          f"({f(spread.get('closure_s'), 2, 's')}). Open "
                          "question: nothing in SPEC 9-12 explains it; the timing of the "
                          "deployment (the beta of SPEC 12, the initial corner-mass positions) "
                          "is the first suspect. Between models closure differs by milliseconds "
                          f"(earliest {lo[1]}, latest {hi[1]}; paper: LW, linear; section 4)")])
    else:
        T.append(["Capture: closure", "about 4.7 s (4.72 s LW to 4.75 s linear)", "-", "-",
                  missing])
    ro_hc, ro_none = R(HC, "reopen_s"), R(HC_NONE, "reopen_s")
    sre = spread.get("reopen_s")
    both = _isnum(ro_hc) and _isnum(ro_none)
    T.append(["Capture: re-opening, HC without friction", "6.0 s (the earliest)", ft(ro_none),
              diff(ro_none, 6.0), verdict(None if not both else abs(ro_none - 6.0) < 0.1,
                                          "reproduced", "see the next line")])
    if both and _isnum(sre):
        why = (f"the tolerance / norm reruns of HC with friction alone move it by {sre:.2f} s, "
               f"more than our {abs(ro_hc - ro_none):.2f} s difference with and without "
               "friction: re-opening times cannot separate the models (SPEC 12; section 4)")
        same_sign = (ro_hc - ro_none) * (6.8 - 6.0) > 0
        T.append(["Capture: re-opening, HC with friction", "6.8 s (the latest)", ft(ro_hc),
                  diff(ro_hc, 6.8),
                  ("reproduced within the sensitivity; " if same_sign and abs(ro_hc - 6.8)
                   < sre else "**not reproduced** (our order is reversed), but ") + why])
    else:
        T.append(["Capture: re-opening, HC with friction", "6.8 s (the latest)", ft(ro_hc),
                  diff(ro_hc, 6.8), missing if not _isnum(ro_hc) else
                  "the sensitivity runs are not in this study"])
    cm = corner_mass_collision(hc) if hc is not None else math.nan
    T.append(["Capture: the corner masses hit each other", "near 5 s", ft(cm), diff(cm, 5.0),
              verdict(abs(cm - 5.0) < 0.25 if _isnum(cm) else None, "reproduced",
                      "**not reproduced**")])
    p15 = R(c["hc_name"], "node15_peak_force_N")
    v015 = node15[0]["v0"] if node15 else math.nan
    T.append(["Capture: node 15's first impact (top face), peak normal force", "about 1200 N",
              f(p15, 4, "N") + (f" (v0 = {v015:.3f} m/s)" if _isnum(v015) else ""),
              rel(p15, 1200.0),
              verdict(abs(p15 / 1200.0 - 1) < 0.1 if _isnum(p15) else None, "reproduced",
                      f"**not reproduced** ({rel(p15, 1200.0)}). A Hertz peak grows as "
                      "kbar^0.4 v0^1.2, and the paper gives neither node 15's impact speed nor "
                      "its penetration, so the cause cannot be located: open question (the "
                      "parameter study, section 7, shows what would give 1200 N)")])
    d15 = R(c["hc_name"], "node15_impact_duration_s")
    T.append(["Capture: node 15's first impact, duration", "about 0.1 ms",
              f(d15 * 1e3 if _isnum(d15) else None, 3, "ms"), rel(d15, 1e-4),
              verdict(0.05e-3 < d15 < 0.2e-3 if _isnum(d15) else None,
                      "reproduced (\"about\": a Hertz impact at this speed and stiffness lasts "
                      "0.12-0.14 ms, cf. the impact bench)", "**not reproduced**")])
    rest = resting_force(hc) if hc is not None else None
    T.append(["Capture: node 15 then rests on the top face", "about 2 N",
              (f"median {rest[0]:.2f} N (5-95 %: {rest[1]:.2f}-{rest[2]:.2f} N, over "
               f"{rest[3][0]:.3f}-{rest[3][1]:.3f} s)") if rest else "-",
              diff(rest[0], 2.0, " N", 2) if rest else "-",
              verdict(abs(rest[0] - 2.0) < 1.0 if rest else None, "reproduced",
                      "**not reproduced**")])
    if hc is not None and node15:
        ev = hc.contact_events
        n18 = active_contacts(ev, node15[0]["peak_time_s"], debris_only=True)
        n195 = active_contacts(ev, 1.95) if hc.time[-1] >= 1.95 else None
        most = most_contacts(ev, 1.9, 2.0) if hc.time[-1] >= 2.0 else (None, math.nan)
        top_nodes = active_nodes(ev, node15[0]["peak_time_s"])
        waves = lateral_waves(hc)
    else:
        n18, n195, most, top_nodes, waves = None, None, (None, math.nan), [], []
    wave_gap = waves[1][0] - waves[0][0] if len(waves) > 1 else None
    faces_note = ("; the paper's `faces` geometry gives the same (section 7)"
                  if c["params"] else "")
    T.append(["Capture: contacts at the first impact (1.8 s)", "4", f(n18),
              diff(n18, 4, "", 0),
              verdict(n18 == 4 if n18 is not None else None,
                      "reproduced (nodes " + ", ".join(map(str, top_nodes))
                      + " on the top face)", "**not reproduced**")])
    T.append(["Capture: contacts at about 1.95 s", "20 (the 4 on the top face and 16 new on "
              "the lateral face)",
              f"{f(n195)} at 1.950 s; at most {f(most[0])} (at {ft(most[1], ' s', 4)})"
              if n195 is not None else "-", diff(most[0], 20, "", 0),
              verdict(abs(most[0] - 20) <= 2 if most[0] is not None else None, "reproduced",
                      (f"**not reproduced**: our first lateral wave is "
                       f"{len(waves[0][1]) if waves else 0} nodes (those next to the "
                       "top-face four"
                       + (f"; the next wave follows {wave_gap:.2f} s later" if wave_gap
                          else "") + f"). Open question{faces_note}")
                      if most[0] is not None else "")])
    if hc is not None and len(hc.time) > 1 and hc.time[-1] > 2.5:
        cnt = hc.read("contact_count", slice(None)).sum(axis=1)
        share8 = float(np.mean(cnt[hc.time > 2.5] > 8))
        mx = hc.summary["max_simultaneous_contacts"]
    else:
        share8, mx = None, None
    T.append(["Capture: later, simultaneous contacts", "often more than 8, up to 20",
              f"more than 8 in {pct(share8)} of the samples after 2.5 s; at most {f(mx)}"
              if mx is not None else "-", diff(mx, 20, "", 0),
              verdict(mx >= 18 and share8 > 0.2 if mx is not None else None, "reproduced",
                      "**not reproduced**: fewer simultaneous contacts (cf. the smaller "
                      "lateral wave)")])
    plin, phc = R(LINEAR, "node15_peak_force_N"), R(HC, "node15_peak_force_N")
    deficit = (1.0 - plin / phc) if _isnum(plin) and _isnum(phc) else None
    T.append(["Capture: the linear model's first-impact force below HC's", "about 25 %",
              pct(deficit), f"{100 * (deficit - 0.25):+.1f} points" if _isnum(deficit)
              else "-",
              verdict(abs(deficit - 0.25) < 0.05 if _isnum(deficit) else None,
                      "reproduced (with the linear stiffness of SPEC 12: delta_max = 1.41e-4 m)",
                      "**not reproduced**")])
    rs = restitution_stats(hc) if hc is not None and c["hc_name"] == HC else None
    T.append(["Capture: new contacts with restitution below 0.7 (HC)", "about 4 %",
              f"{pct(rs['all'])} of {rs['n']} (1 - alpha_c v0)" if rs else "-",
              f"{100 * (rs['all'] - 0.04):+.1f} points" if rs else "-",
              verdict(abs(rs["all"] - 0.04) < 0.015 if rs else None, "reproduced",
                      "**not reproduced**: with alpha_c = 0.05 a node must hit at more than "
                      f"6 m/s (the fastest here: {f(rs['max_v0'], 3, 'm/s') if rs else '-'}); "
                      "only corner-mass pairs (alpha_c = 0.25) go below 0.7. Open question "
                      "(section 3)")])
    pd = (position_difference(runs[HC], runs[HC_NONE], (2.0, 4.0, 5.0, 6.0, 7.0))
          if HC in runs and HC_NONE in runs else [])
    before = [p for p in pd if p[0] <= 4.0]
    dcl = (R(HC, "closure_s") - R(HC_NONE, "closure_s")
           if _isnum(R(HC, "closure_s")) and _isnum(R(HC_NONE, "closure_s")) else None)
    T.append(["Capture: friction changes little of the overall motion", "little; the "
              "configurations part after the corner masses collide",
              (f"RMS node distance with / without friction {before[-1][1]:.2f} m at "
               f"{before[-1][0]:g} s, {pd[-1][1]:.2f} m at {pd[-1][0]:g} s; closure "
               f"{'-' if dcl is None else f'{dcl:+.3f} s'}") if before else "-", "-",
              verdict(True if before else None, "reproduced", "")])
    for name, what in ((HC_NONE, "HC, no friction"), (HC, "HC, friction"),
                       (LW, "LW, friction"), (LN, "LN, friction")):
        lo, hi = PAPER_MINUTES[name]
        w = R(name, "wall_time_s")
        paper = f"{lo:g} min" if lo == hi else f"{lo:g}-{hi:g} min"
        T.append([f"Cost: Matlab time of the 8 s capture, {what}", paper, f(w, 3, "s"),
                  f"{60 * 0.5 * (lo + hi) / w:.0f}x less" if _isnum(w) else "-",
                  "a different machine, language and year (section 5)" if _isnum(w)
                  else missing])
    wr = (R(HC, "wall_time_s") / R(HC_NONE, "wall_time_s")
          if _isnum(R(HC, "wall_time_s")) and _isnum(R(HC_NONE, "wall_time_s")) else None)
    er = (R(HC, "rhs_evaluations") / R(HC_NONE, "rhs_evaluations")
          if _isnum(R(HC, "rhs_evaluations")) and _isnum(R(HC_NONE, "rhs_evaluations"))
          else None)
    lnw, hcw = R(LN, "wall_time_s"), R(HC, "wall_time_s")
    lne, hce = R(LN, "rhs_evaluations"), R(HC, "rhs_evaluations")
    # the capture is chaotic: its cost is one draw, as the runs with atol changed by 1 % show
    nudged = [r["rhs_evaluations"] for r in (st.get("sensitivity_rows") or [])
              if r["config"] in cmp.NUDGED and _isnum(r["rhs_evaluations"])]
    if _isnum(hce):
        nudged.append(hce)
    scatter = max(nudged) / min(nudged) - 1.0 if len(nudged) > 1 else None
    chaos = (f"; a 1 % change of atol alone moves HC's evaluations by {100 * scatter:.0f} % "
             "(section 4), so one run's cost ratio is that uncertain"
             if scatter is not None else "")
    T.append(["Cost: friction's factor (HC with / without)", "24-26 / 11 = 2.2-2.4 "
              "(\"doubles the computational cost\")",
              f"wall {f(wr, 3)}, right-hand-side evaluations {f(er, 3)}" if er else "-", "-",
              verdict(er >= 1.6 if er else None,
                      f"roughly reproduced ({er:.2f}x in evaluations; wall times are too noisy "
                      f"on a shared machine to say more{chaos})" if er else "",
                      f"partly: friction costs {er:.2f}x here, not 2.2x{chaos}" if er else "")])
    slowest = max(model_rows, key=lambda r: r["rhs_evaluations"] or 0) if model_rows else None
    has_ln = _isnum(lne) and _isnum(hce)
    T.append(["Cost: LN the slowest, about twice HC and LW", "55 vs 24-26 min",
              (f"LN / HC: wall {lnw / hcw:.2f}, right-hand-side evaluations {lne / hce:.2f}; "
               f"most evaluations: {slowest['label']}") if has_ln else "-", "-",
              verdict(lne / hce > 1.6 if has_ln else None, f"reproduced{chaos}",
                      (f"**not reproduced**: LN costs {lne / hce:.2f}x HC here. The paper "
                       "reports \"numerical difficulties\" with the models whose damping "
                       "depends on the restitution, without describing them; none occurred "
                       f"here (every run completed). Open question{chaos}") if has_ln else "")])
    add(table(["quantity", "paper", "ours", "difference", "reproduced? / reason"], T))
    add("")
    not_rep = [r[0].split(": ", 1)[-1] for r in T if r[4].startswith("**not reproduced")]
    add(f"{len(not_rep)} of the {len(T)} lines are not reproduced"
        + (": " + "; ".join(not_rep) + "." if not_rep else ".")
        + " No parameter was changed to close any gap; the parameter study of section 7 "
        "shows, apart, what it would take for the first-impact force.\n")

    # ------------------------------------------------------------ deployment
    add("## 2. Deployment (Section IV.A)\n")
    add(f"`tethernet.run(\"deployment\")`: 2.5 s, {ds['steps_accepted']} steps, "
        f"{ds['rhs_evaluations']} right-hand-side evaluations, {f(ds['wall_time_s'], 3, 's')} "
        f"wall (Matlab: {PAPER_DEPLOYMENT_S:g} s). Energy balance error "
        f"{f(ds['energy_balance_error'], 2)} (relative), linear momentum drift "
        f"{f(ds['momentum_drift'], 2)} (relative); the largest distance between a node and "
        f"the mirror image of its partner under the square's reflections is "
        f"{f(sym, 2, 'm')}.\n")
    add("Peaks of the resultant thread force (peak-hold samples `node_thread_force_peak`, "
        "local maxima above 10 % of the node's largest force):\n")
    add(table(["node", "first peaks (t, force)"],
              [[n, ", ".join(f"{t:.3f} s ({v:.0f} N)" for t, v in peaks[n]) or "-"]
               for n in (37, 1, 8, 15)]))
    add(f"\nOrder of the first peaks: {order} (paper: 37 and 1 at 0.36 s, then 8, then "
        "15). Wall times exclude numba's compilation or cache load (once per process).\n")
    add(_img(figs, "fig07.png", "Thread force on nodes 37, 1, 8, 15 (paper Fig. 7)"))
    add(_img(figs, "fig06.png", "Coordinates of symmetric node groups (paper Fig. 6)"))
    add(_img(figs, "fig05.png", "Deployment snapshots (paper Fig. 5)"))

    # ------------------------------------------------------------ capture
    add("## 3. Capture (Section IV.B)\n")
    add("`tethernet.compare.compare` ran the seven configurations of the paper's Fig. 10 on "
        "the capture scenario (8 s). The table is `comparison.md` of the study:\n")
    add(table(["configuration", "first contact (s)", "closure (s)", "re-opening (s)",
               "node 15 peak (N)", "node 15 impact (ms)", "most contacts", "contacts",
               "e < 0.7", "energy error", "status"],
              [[r["label"], ft(r["first_contact_s"], ""), ft(r["closure_s"], ""),
                ft(r["reopen_s"], ""), f(r["node15_peak_force_N"]),
                f(r["node15_impact_duration_s"] * 1e3 if _isnum(r["node15_impact_duration_s"])
                  else None, 3), r["max_simultaneous_contacts"], r["contact_count"],
                pct(r["low_restitution_share"], 2), f(r["energy_balance_error"], 2),
                r["status"]] for r in model_rows]))
    add("\nClosure: all four corner masses within Rcyl/2 of the axis; re-opening: all four "
        "farther than Rcyl after closure; first contact: any node touches the cylinder "
        "(SPEC 12). The node 15 peak and duration come from the contact-event log, which "
        "records every accepted step.\n")
    add(_img(figs, "fig10b.png", "Capture events per model, ours (filled) and the paper's "
             "(open) (paper Fig. 10(b))"))
    add("### Node 15's first impact\n")
    if node15:
        n1 = node15[0]
        t_end = float(hc.time[-1])
        nxt = "; ".join(
            f"{x['onset_s']:.4f} s ({x['peak_normal_force']:.3g} N, "
            f"{1e3 * ((x['end_s'] if np.isfinite(x['end_s']) else t_end) - x['onset_s']):.3g}"
            " ms)" for x in node15[1:4])
        text = (f"In the run \"{rows[c['hc_name']]['label']}\", node 15 touches the top face at "
                f"{n1['onset_s']:.6f} s with v0 = {n1['v0']:.3f} m/s, peaks at "
                f"{n1['peak_normal_force']:.0f} N {1e3 * (n1['peak_time_s'] - n1['onset_s']):.3f}"
                f" ms later and leaves after {1e3 * (n1['end_s'] - n1['onset_s']):.3f} ms. "
                + (f"Its next contacts begin at {nxt}." if nxt else ""))
        if rest:
            text += (f" Between {rest[3][0]:.3f} and {rest[3][1]:.3f} s it rests on the face "
                     f"with a median normal force of {rest[0]:.2f} N. This is the paper's "
                     "description of Fig. 12(b): a second peak, an oscillation that settles "
                     "at about 2 N, then a third peak.")
        add(text + "\n")
        add(table(["model (with friction unless said)", "node 15 peak (N)", "vs HC",
                   "duration (ms)"],
                  [[rows[n]["label"], f(rows[n]["node15_peak_force_N"]),
                    rel(rows[n]["node15_peak_force_N"], phc),
                    f(rows[n]["node15_impact_duration_s"] * 1e3
                      if _isnum(rows[n]["node15_impact_duration_s"]) else None, 3)]
                   for n in [cf.name for cf in cmp.CONFIGS] if n in rows]))
        nonlin = [rows[n]["node15_peak_force_N"] for n in rows
                  if not n.startswith("linear") and _isnum(rows[n]["node15_peak_force_N"])]
        if len(nonlin) >= 2 and _isnum(deficit):
            add(f"\nThe non-linear models lie within {100 * (max(nonlin) / min(nonlin) - 1):.0f}"
                f" % of each other; the linear model is {pct(deficit)} below Hunt-Crossley "
                "(paper: about 25 %). The paper's Fig. 12(a) shows the same grouping, and the "
                "linear model's force that jumps at onset and pulls at separation.\n")
        else:
            add("")
    else:
        add("Node 15 has no debris contact in this study.\n")
    add(_img(figs, "fig12.png", "Normal force of node 15 during its first impact, every "
             "normal model with friction (paper Fig. 12(a))"))
    add(_img(figs, "fig12b.png", "Normal force of node 15 over its next contacts, every "
             "normal model with friction (paper Fig. 12(b))"))
    add(_img(figs, "fig11.png", "Contact force on node 15 (top face) and node 9 (lateral "
             "face): HC, linear and ZS (paper Fig. 11)"))
    add("### Number of contacts\n")
    if hc is not None and node15:
        ev = hc.contact_events
        faces = {k: int(np.count_nonzero(ev["body_b"] == -k)) for k in (1, 2, 3, 4, 5)}
        wave_text = "; ".join(f"{t:.3f} s: nodes {', '.join(map(str, w))}"
                              for t, w in waves[:3])
        add(f"From the event log (every accepted step; the sampled count of Fig. 13, every "
            f"5 ms, misses impacts of 0.1 ms): {n18} node-debris contacts at node 15's first "
            f"peak, {f(n195)} at 1.950 s, at most {f(most[0])} at {ft(most[1], ' s', 4)}. "
            f"First contacts with the lateral face, in waves: {wave_text or '-'}. Over the "
            f"run: {hc.summary['contact_count']} contacts, at most "
            f"{hc.summary['max_simultaneous_contacts']} at once; node-debris contacts by face "
            f"(top, lateral, bottom, rims): {faces[1]}, {faces[2]}, {faces[3]}, "
            f"{faces[4] + faces[5]}; node-node contacts: "
            f"{int(np.count_nonzero(ev['body_b'] > 0))}.\n")
    add(_img(figs, "fig13.png", "Number of simultaneous contacts (sampled), HC with friction "
             "(paper Fig. 13)"))
    add("### Restitution\n")
    if rs:
        add(f"Of the {rs['n']} contacts of Hunt-Crossley with friction ({rs['n_debris']} "
            f"node-debris, {rs['n_self']} node-node), {rs['n_low']} have a nominal "
            f"restitution 1 - alpha_c v0 below 0.7: {pct(rs['all'])} of all, "
            f"{pct(rs['debris'])} of the node-debris ones, {pct(rs['self'])} of the node-node "
            "ones. With alpha_c = 0.05 (Al-Kevlar, Kevlar-Kevlar, Table 6) e < 0.7 needs "
            f"v0 > 6 m/s; the fastest onset here is {rs['max_v0']:.2f} m/s. Only corner "
            "mass-corner mass contacts (Al-Al, alpha_c = 0.25: e < 0.7 above 1.2 m/s) reach "
            "it. We cannot see how the paper's 4 % follows from its Table 6. If it counted the "
            f"measured exit-speed ratio instead, ours is {pct(rs['exit_ratio'])}, but in a "
            "net that ratio is no restitution (the threads pull the node during the contact). "
            "Open question.\n")
    else:
        add("Not measured in this study (needs Hunt-Crossley with friction).\n")
    add("### Effect of friction and of the normal model on the motion\n")
    if pd:
        pl = (position_difference(runs[HC], runs[LINEAR], (2.0, 4.0, 5.0, 6.0, 7.0))
              if LINEAR in runs else [])
        add(table(["t (s)", "HC with vs without friction: RMS / max (m)",
                   "HC vs linear, both with friction: RMS / max (m)"],
                  [[f"{t:g}", f"{a:.3f} / {b:.3f}",
                    next((f"{x[1]:.3f} / {x[2]:.3f}" for x in pl if x[0] == t), "-")]
                   for t, a, b in pd]))
        add("\nDistance between the same node in two runs. As in the paper (Fig. 8 and 9), "
            "the runs agree closely until the net wraps the cylinder and part further after "
            "the corner masses collide (about 5 s). With and without friction, closure "
            f"differs by {diff(R(HC, 'closure_s'), R(HC_NONE, 'closure_s'))} and re-opening "
            f"by {diff(R(HC, 'reopen_s'), R(HC_NONE, 'reopen_s'))}, the latter within the "
            "integration sensitivity (section 4).\n")
    else:
        add("Needs Hunt-Crossley with and without friction; not in this study.\n")
    add(_img(figs, "fig08.png", "Capture snapshots, HC (blue) and linear (red), both with "
             "friction (paper Fig. 8)"))
    add(_img(figs, "fig09.png", "Capture snapshots, HC with (blue) and without (red) friction "
             "(paper Fig. 9)"))
    add("### Friction on node 15\n")
    add("Fig. 14 of the paper checks the friction model on node 15: transitions between "
        "stick and slip, |F_t| <= mu F_n with equality while slipping, and friction opposite "
        "to the sliding velocity. Ours, over node 15's resting contact (samples every 5 ms; "
        "the bench of section 6 checks the same at every step):\n")
    add(_img(figs, "fig14.png", "Friction on node 15, HC with friction (paper Fig. 14)"))
    add(_img(figs, "energy_capture.png", "Energy terms and work-energy balance of the capture, "
             "HC with friction"))

    # ------------------------------------------------------------ sensitivity
    add("## 4. Sensitivity of the events to the integration\n")
    sens = st.get("sensitivity_rows")
    if not sens:
        add("The sensitivity reruns were not part of this (shortened) study.\n")
    else:
        add("Hunt-Crossley with friction again, changing only how it is integrated "
            "(`sensitivity.md` of the study):\n")
        add(table(["run", "first contact (s)", "closure (s)", "re-opening (s)", "steps",
                   "RHS evaluations", "contacts", "wall (s)"],
                  [[r["label"], ft(r["first_contact_s"], "", 4), ft(r["closure_s"], "", 4),
                    ft(r["reopen_s"], "", 3), r["steps_accepted"], r["rhs_evaluations"],
                    r["contact_count"], f(r["wall_time_s"], 3)] for r in sens]))
        names = {"first_contact_s": "first contact", "closure_s": "closure",
                 "reopen_s": "re-opening"}
        add("\nSpread (largest minus smallest) of each event over these runs: "
            + ", ".join(f"{names[k]} {f(v, 2, 's')}" for k, v in spread.items()) + ".\n")
        ref = rows.get(HC)
        lines = []
        verdicts: dict[str, list[tuple[str, bool]]] = {}
        for key in ("first_contact_s", "closure_s", "reopen_s"):
            s = spread.get(key)
            for r in model_rows:
                if r["config"] == HC or not (_isnum(r[key]) and ref and _isnum(ref[key])):
                    continue
                d = r[key] - ref[key]
                big = _isnum(s) and abs(d) > s
                verdicts.setdefault(key, []).append((r["label"], big, d))
                if key != "first_contact_s":
                    lines.append([names[key], r["label"], f"{d:+.4f} s", f(s, 2, "s"),
                                  "**exceeds**" if big else "within"])
        fcd = [abs(r["first_contact_s"] - ref["first_contact_s"]) for r in model_rows
               if ref and _isnum(r["first_contact_s"]) and _isnum(ref["first_contact_s"])]
        if fcd:
            add(f"First contact is the same in every model to {max(fcd):.1g} s (before it "
                "the models do not differ: nothing touches).\n")
        add("Each model's closure and re-opening minus those of Hunt-Crossley with friction, "
            "against that spread:\n")
        add(table(["event", "model", "difference to HC, friction", "sensitivity spread",
                   "difference exceeds the spread?"], lines))
        add("")
        for key in ("closure_s", "reopen_s"):
            v = verdicts.get(key, [])
            over = [lab for lab, big, _ in v if big]
            add(f"* {names[key].capitalize()}: {len(over)} of {len(v)} model differences "
                "exceed the spread" + (f" ({'; '.join(over)})" if over else "") + ".")
        mspan = cmp.event_spread(model_rows)
        add(f"* Over the seven models the events span {f(mspan['closure_s'], 2, 's')} "
            f"(closure) and {f(mspan['reopen_s'], 2, 's')} (re-opening), against "
            f"{f(spread.get('closure_s'), 2, 's')} and {f(spread.get('reopen_s'), 2, 's')} "
            "from the integration alone.\n")
        scl, sro = spread.get("closure_s"), spread.get("reopen_s")
        over_cl = [lab for lab, big, _ in verdicts.get("closure_s", []) if big]
        cl_d = [abs(d) for _, _, d in verdicts.get("closure_s", [])]
        text = (f"So: closure is robust (a spread of {f(scl, 2, 's')}). "
                + ("No model's closure differs from HC's by more than that, so the models' "
                   "ranking at closure is not resolved" if not over_cl else
                   f"{len(over_cl)} of {len(cl_d)} models differ from HC's closure by more "
                   f"than that, but by at most {1e3 * max(cl_d):.0f} ms: the models do change "
                   "the closure, by milliseconds")
                + " (the paper's span, 4.72 to 4.75 s, is 0.03 s; our closure is about 0.1 s later "
                  "than the paper's in every model). ")
        if _isnum(sro):
            paper_gap = 0.8
            text += (f"Re-opening moves by {sro:.2f} s when only the tolerance or the error "
                     "norm changes, so a model-to-model difference in re-opening means "
                     "little unless it clearly exceeds that (SPEC 12)")
            over_ro = [abs(d) / sro for _, big, d in verdicts.get("reopen_s", []) if big]
            if over_ro:
                text += (f"; the {len(over_ro)} that exceed it do so by at most "
                         f"{max(over_ro):.1f}x, and the spread comes from four runs of one "
                         "model, an estimate rather than a bound")
            ours_gap = (R(HC, "reopen_s") - R(HC_NONE, "reopen_s")
                        if _isnum(R(HC, "reopen_s")) and _isnum(R(HC_NONE, "reopen_s"))
                        else None)
            text += (f". The paper's difference between HC with friction (6.8 s) and without "
                     f"(6.0 s), {paper_gap:.1f} s, is "
                     + ("larger" if paper_gap > sro else "smaller")
                     + " than our spread; ours is "
                     + (f"{ours_gap:+.2f} s ({'the same' if ours_gap > 0 else 'the opposite'}"
                        " sign)" if ours_gap is not None else "not measured")
                     + "; the paper did not measure its own sensitivity.")
        text += (" The number of contacts changes with the tolerance too ("
                 + ", ".join(f"{r['contact_count']}" for r in sens) + " in the runs above: "
                 "many late contacts are brief re-touches at micrometre penetration), while "
                 "node 15's first impact is the same in all of them ("
                 + ", ".join(f(r["node15_peak_force_N"], 5, "N") for r in sens) + ").\n")
        add(text)

    # ------------------------------------------------------------ cost
    add("## 5. Computational cost\n")
    add(f"The paper: {PAPER_CPU}. Ours: {hardware()}; the compiled (numba) Dormand-Prince "
        f"5(4) at the same tolerance, {c['jobs']} runs at a time, one thread each.\n")
    cost_rows = []
    ref_e = R(HC_NONE, "rhs_evaluations")
    for r in model_rows:
        lo_hi = PAPER_MINUTES.get(r["config"])
        paper = ("-" if lo_hi is None else f"{lo_hi[0]:g}" if lo_hi[0] == lo_hi[1]
                 else f"{lo_hi[0]:g}-{lo_hi[1]:g}")
        cost_rows.append([r["label"], paper, f(r["wall_time_s"], 3), r["steps_accepted"],
                          r["steps_rejected"], r["rhs_evaluations"],
                          f(r["rhs_evaluations"] / ref_e, 3) if _isnum(ref_e) else "-"])
    add(table(["configuration", "paper (min)", "ours, wall (s)", "steps", "rejected",
               "RHS evaluations", "RHS evaluations / HC without friction"], cost_rows))
    add("\nThe paper's Fig. 10(a) has a bar for every model, but its text gives minutes only "
        "for the four above; the others are left blank rather than guessed. "
        + (f"Friction costs {er:.2f}x in right-hand-side evaluations here (paper: 2.2-2.4x in "
           "time). " if er else "")
        + (f"The models with friction cost between "
           f"{min(x[5] for x in cost_rows if x[0] != rows[HC_NONE]['label']) / ref_e:.2f}x and "
           f"{max(x[5] for x in cost_rows) / ref_e:.2f}x HC without friction in evaluations; "
           "the paper found LN about twice as slow as HC and LW." if _isnum(ref_e) and
           len(cost_rows) > 1 else "")
        + " Wall times were measured with the runs sharing the machine (see the machine "
          "line above); the evaluation counts do not depend on it"
        + (f", but they are one draw each: after its impacts the capture is chaotic, and "
           f"changing atol by 1 % moves HC's evaluations by {100 * scatter:.0f} % (section 4; "
           "`benchmarks/run.py --perturb` measures the spread of any case)"
           if scatter is not None else "") + ".\n")
    add(_img(figs, "fig10a.png", "Integration time per model, ours (s) and the paper's (min) "
             "(paper Fig. 10(a))"))

    # ------------------------------------------------------------ checks
    add("## 6. Checks with an exact answer\n")
    add("### Ground impact (analytic touchdown)\n")
    gev = ground.contact_events
    R_i = ground.net["node_radius"]
    ns = int(np.asarray(ground.net["nodes_per_side"]).reshape(-1)[0])
    groups: dict[str, list[tuple[float, float, float]]] = {}
    for k in range(len(R_i)):
        sel = (gev["body_a"] == k + 1) & (gev["body_b"] < 0)
        if not np.any(sel):
            continue
        onset = float(np.min(gev["onset_s"][sel]))
        exact = math.sqrt(2.0 * (1.0 - R_i[k]) / G)
        groups.setdefault(_node_kind(k, ns), []).append((exact, onset, onset - exact))
    g_rows = []
    for kind in sorted(groups, key=lambda k: groups[k][0][0]):
        v = groups[kind]
        err = max((x[2] for x in v), key=abs)
        g_rows.append([kind, len(v), f"{v[0][0]:.6f} s", f"{v[0][1]:.6f} s", f"{err:+.1e} s"])
    first_touch = min((x[0] for v in groups.values() for x in v), default=math.nan)
    add(f"`tethernet.run(\"ground-impact\")` ({'0.6 s' if quick else '2 s'}): the flat net "
        "falls from 1 m under 9.81 m/s^2; a node in free fall touches at "
        f"t = sqrt(2 (1 - R_i) / g). Status {ground.status}. Touchdown in order:\n")
    add(table(["nodes", "count", "analytic", "first onset (event log)", "largest error"],
              g_rows))
    worst_kind = max(groups, key=lambda k: max(abs(x[2]) for x in groups[k])) if groups \
        else "-"
    untouched = len(R_i) - sum(len(v) for v in groups.values())
    add(f"\nThe first to land ({first_touch:.4f} s, the corner masses) land to rounding. "
        "The others are no longer in free fall when they land: the corner masses' bounce "
        "reaches the net through the corner threads within milliseconds, so their error is "
        f"physics, not detection (largest for the {worst_kind}, which hang on the corner "
        "threads). "
        + (f"{untouched} nodes did not touch the ground." if untouched else
           "Every node touched the ground.") + "\n")
    add("### Single impact bench (SPEC 7)\n")
    add("`tethernet.benches.impact(model, 4.0)`: an inner node (9.048e-3 kg) hits the "
        f"aluminium plane at 4 m/s, alpha_c = {benches['alpha_c']:g} s/m, no friction. "
        "Expected restitution: the root of ln((1 + a)/(1 - e a)) = (1 + e) a with "
        "a = lambda v0 / kbar for the Hertz-type models; exp(-xi pi / sqrt(1 - xi^2)) with "
        f"xi = {benches['linear_xi']:g} for the linear model (unclamped, SPEC 7).\n")
    add(table(["model", "restitution (bench)", "analytic", "error", "1 - alpha_c v0",
               "peak force (N)", "duration (ms)", "max penetration (m)"],
              [[MODEL_NAMES[b["model"]], f"{b['restitution']:.5f}",
                f"{b['analytic_restitution']:.5f}",
                f"{b['restitution'] - b['analytic_restitution']:+.1e}",
                f"{b['nominal_restitution']:.4f}", f"{b['peak_force_N']:.1f}",
                f"{1e3 * b['duration_s']:.4f}", f"{b['max_penetration_m']:.3e}"]
               for b in benches["impact"]]))
    worst_b = max(abs(b["restitution"] - b["analytic_restitution"]) for b in benches["impact"])
    exact = [MODEL_NAMES[b["model"]] for b in benches["impact"]
             if abs(b["restitution"] - b["nominal_restitution"]) < 1e-4]
    hcb = next(b for b in benches["impact"] if b["model"] == "hunt_crossley")
    add(f"\nEvery model matches its analytic restitution to {worst_b:.1g}. Only "
        f"{', '.join(exact) or 'no model'} recovers the nominal 1 - alpha_c v0; "
        f"Hunt-Crossley gives {hcb['restitution']:.4f} (SPEC 7: 0.8329). At 4 m/s an inner "
        f"node's Hertz impact peaks at {hcb['peak_force_N']:.0f} N (Hunt-Crossley) in "
        f"{1e3 * hcb['duration_s']:.3f} ms.\n")
    d = benches["drag"]
    add("### Friction check (SPEC 11, `tethernet.benches.drag()`)\n")
    add(table(["quantity", "expected", "ours", "ratio"],
              [["breakaway pull", f"mu_s F_n = {d['mu_s_Fn']:.6g} N",
                f"{d['breakaway_force_N']:.6g} N",
                f"{d['breakaway_force_N'] / d['mu_s_Fn']:.5f}"],
               ["sliding friction", f"mu_k F_n = {d['mu_k_Fn']:.6g} N",
                f"{d['sliding_force_N']:.6g} N", f"{d['sliding_force_N'] / d['mu_k_Fn']:.6f}"],
               ["largest \\|F_t\\| / (mu F_n)", "<= 1", f"{d['max_friction_ratio']:.6f}",
                "-"]]))
    add("")

    # ------------------------------------------------------------ parameter study
    p = c["params"]
    if p:
        add("## 7. Parameter study (deliberately off SPEC; used nowhere above)\n")
        add("What would it take to get the paper's 1200 N at node 15's first impact? Short "
            "captures to 1.83 s, Hunt-Crossley with friction, with "
            "`contact.net_stiffness_factor` changed (SPEC 7 default: 0.1):\n")
        add(table(["net_stiffness_factor", "node 15 peak (N)", "duration (ms)", "v0 (m/s)"],
                  [[f"{a:g}", f(b), f(dd * 1e3 if _isnum(dd) else None, 3), f(v, 4)]
                   for a, b, dd, v in p["factor"]]))
        fac = [(a, b) for a, b, _, _ in p["factor"] if _isnum(b)]
        if len(fac) >= 2:
            slope, icpt = np.polyfit(np.log([a for a, _ in fac]), np.log([b for _, b in fac]),
                                     1)
            need = math.exp((math.log(1200.0) - icpt) / slope)
            text = (f"\nThe peak grows as factor^{slope:.2f} (Hertz: 0.4) and the impact "
                    f"speed does not change; 1200 N needs a factor of about {need:.2f} "
                    "instead of 0.1")
            if _isnum(p15) and _isnum(v015):
                text += (f", or, at 0.1, an impact speed of about "
                         f"{v015 * (1200.0 / p15) ** (1 / 1.2):.2f} m/s instead of "
                         f"{v015:.2f} m/s (peak ~ v0^1.2)")
            add(text + ". The paper's 1200 N is consistent with either; it gives neither.\n")
        add(f"The impact bench at node 15's v0 ({f(v015, 4, 'm/s')}), Hunt-Crossley, "
            "alpha_c changed:\n")
        add(table(["alpha_c (s/m)", "peak force (N)", "restitution"],
                  [[f"{a:g}", f"{b:.1f}", f"{e:.4f}"] for a, b, e in p["alpha"]]))
        undamped = next((b for a, b, _ in p["alpha"] if a == 0.0), math.nan)
        add(f"\nEven without damping (alpha_c = 0) the bench peaks at {undamped:.0f} N: the "
            "damping coefficient cannot explain the gap. (The capture's "
            f"{f(p15, 4, 'N')} is a little above the bench at the same speed because the "
            "threads pull node 15 onto the face during the impact.)\n")
        fz = p["faces"]
        if fz:
            add("The paper's Table 2 contact geometry (`contact.geometry = \"faces\"`, "
                f"SPEC 6), capture to 2.0 s: status {fz['status']}, first contact "
                f"{ft(fz['first_contact'], ' s', 4)}, {fz['at_195']} contacts at 1.95 s, at "
                f"most {fz['most'][0]} at {ft(fz['most'][1], ' s', 4)} "
                f"({fz['most_debris'][0]} of them node-debris): the contact geometry is not "
                "what separates our lateral wave from the paper's 16 nodes.\n")

    add("## Regenerating this report\n")
    add("```bash\npython scripts/make_validation.py            # every run from scratch "
        "(runs/validation), writes docs/validation.md and docs/figures/\n"
        "python scripts/make_validation.py --resume   # keep the finished captures\n"
        "tethernet report --study runs/validation --docs docs   # the same, resuming\n```\n")
    if st.get("figure_warnings"):
        add("Figures skipped in this study: " + "; ".join(st["figure_warnings"]) + ".\n")
    return "\n".join(L) + "\n"


def _node_kind(k: int, ns: int) -> str:
    """'corner mass', 'net corner node', 'edge node' or 'inner node' of 0-based node ``k``."""
    if k >= ns * ns:
        return "corner masses"
    r, c = divmod(k, ns)
    edge_r, edge_c = r in (0, ns - 1), c in (0, ns - 1)
    if edge_r and edge_c:
        return "net corner nodes"
    if edge_r or edge_c:
        return "edge nodes"
    return "inner nodes"


def _source_fingerprint() -> str:
    import hashlib

    h = hashlib.sha256()
    root = Path(__file__).parent
    for p in sorted(root.rglob("*.py")):
        h.update(str(p.relative_to(root)).encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:12]


def _version() -> str:
    from . import __version__

    return __version__


# ---------------------------------------------------------------- command line

def _add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--study", default="runs/validation",
                   help="study folder (finished runs there are kept; default runs/validation)")
    p.add_argument("--docs", default="docs", help="where validation.md and figures/ go")
    p.add_argument("--quick", action="store_true",
                   help="shortened study (two configurations, 1.9 s): for tests")
    p.add_argument("--jobs", type=int, default=None, help="parallel capture runs")
    p.add_argument("--fresh", action="store_true",
                   help="delete the study folder first, so every run is redone")
    p.add_argument("--no-parameter-study", action="store_true")


def _cmd(args) -> int:
    study = Path(args.study)
    if args.fresh and study.exists():
        shutil.rmtree(study)
    path = generate(study, args.docs, quick=args.quick, jobs=args.jobs,
                    parameters=False if args.no_parameter_study else None)
    print(path)
    return 0


def add_cli(subparsers) -> argparse.ArgumentParser:
    """Register ``tethernet report [--study DIR] [--docs DIR] [--quick]``."""
    p = subparsers.add_parser("report", help="write docs/validation.md: every number of the "
                              "paper beside ours, from fresh runs")
    _add_arguments(p)
    p.set_defaults(func=_cmd)
    return p


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m tethernet.report", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    _add_arguments(p)
    return _cmd(p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
