"""Running the validation report: the study's runs and benches, then measure, judge, write.

:func:`generate` runs (or resumes) the model comparison of :mod:`tethernet.compare`, runs the
deployment and ground-impact scenarios and the impact and drag benches (and, unless told not
to, the parameter study), measures them (:mod:`tethernet.report.measure`), judges every claim
(:mod:`tethernet.report.claims`) and writes ``<docs>/validation.md``
(:mod:`tethernet.report.render`) with the figures it uses copied into ``<docs>/figures/``.

Nothing here tunes a parameter: every run uses the scenarios of docs/model.md §11 with the defaults
of docs/model.md §9-12. The parameter study varies parameters on purpose, and the report says so.

    python scripts/make_validation.py          # the full study from scratch, ~5 min on 2 cores
    python -m tethernet.report --quick --docs /tmp/docs
    tethernet report --study runs/validation --docs docs
"""

from __future__ import annotations

import argparse
import dataclasses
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

from .. import compare as cmp
from . import measure
from .claims import HC_NONE, LINEAR, is_measured, judge
from .measure import MODELS, NODE15, Inputs, active_contacts, most_contacts
from .render import Meta, render

#: the shortened study of quick=True (tests): two configurations, a capture just past the
#: first contact (1.82 s)
QUICK_CONFIGS = tuple(c for c in cmp.CONFIGS if c.name in (HC_NONE, LINEAR))
QUICK_OVERRIDES = {"duration": 1.9}
PACKAGE = Path(__file__).resolve().parent.parent      # src/tethernet


# ---------------------------------------------------------------- the runs

def _study_configs(study: Path, quick: bool):
    have = [c for c in cmp.CONFIGS if (study / c.name / "results.h5").is_file()]
    if quick:
        return tuple(have) if have else QUICK_CONFIGS
    return cmp.CONFIGS


def run_study(study: Path, quick: bool, jobs: int | None, stream) -> dict[str, Any]:
    """Run (or resume) the comparison study; the comparison figures go to study/figures."""
    from ..plots.comparison import comparison_figures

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


def run_deployment(out: Path):
    """The deployment scenario and its figures 5, 6 and 7."""
    from .. import plots
    from ..runner import run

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
    """The ground-impact scenario (0.6 s when quick)."""
    from ..runner import run

    return run("ground-impact", overrides={"duration": 0.6} if quick else None, out=out,
               force=True)


def run_benches() -> dict[str, Any]:
    """The impact bench of every normal model at 4 m/s, with its analytic restitution, and
    the drag bench."""
    from ..calibration import drag, impact
    from ..model.scenario import load_scenario

    s = load_scenario("capture")
    pairs = s.pair_table()
    alpha = pairs[tuple(sorted(("kevlar", "aluminium")))].alpha_c \
        if tuple(sorted(("kevlar", "aluminium"))) in pairs else 0.05
    xi = s.contact.linear_damping_ratio
    out = {"impact": [], "alpha_c": alpha, "linear_xi": xi}
    for model in MODELS:
        b = impact(model, 4.0)
        b["analytic_restitution"] = measure.analytic_bench_restitution(model, alpha,
                                                                       b["v0_m_s"], xi)
        out["impact"].append(b)
    out["drag"] = drag()
    return out


def parameter_study(node15_v0: float, study: Path, stream) -> dict[str, Any]:
    """Deliberate parameter variations (not used anywhere else in the report): node 15's
    first impact in short captures under the other ``contact.net_stiffness_reading``
    (``"kbar"``) and vs ``contact.net_stiffness_factor``, the impact bench vs ``alpha_c``, and
    the number of contacts near 1.95 s in the paper's ``faces`` contact geometry."""
    from ..calibration import impact
    from ..runner import run

    res: dict[str, Any] = {"factor": [], "readings": [], "alpha": [], "faces": None}
    base = {"duration": 1.83, "output.interval": 0.01, "output.windows": []}

    def first_impact(label: str, overrides: dict[str, Any]) -> tuple:
        r = run("capture", overrides={**base, **overrides},
                out=study / "parameter-study" / label, raise_on_failure=False, force=True)
        peak, dur = cmp.first_impact(r)
        c = measure.node_debris_contacts(r, NODE15)
        print(f"[param]   {label}: node 15 peak {peak:.4g} N", file=stream, flush=True)
        return peak, dur, c[0]["v0"] if c else math.nan

    for factor in (0.1, 0.17, 0.3, 1.0):
        res["factor"].append((factor, *first_impact(f"factor-{factor:g}",
                                                    {"contact.net_stiffness_factor": factor})))
    res["readings"] = [("young_modulus", *res["factor"][0][1:]),
                       ("kbar", *first_impact("reading-kbar",
                                              {"contact.net_stiffness_reading": "kbar"}))]
    speed = node15_v0 if is_measured(node15_v0) else 4.0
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


# ---------------------------------------------------------------- how the report was made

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


def git_revision() -> str:
    """Short hash of HEAD, and whether tracked files have uncommitted changes."""
    try:
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                             text=True, cwd=PACKAGE, timeout=10)
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, cwd=PACKAGE, timeout=10)
        if rev.returncode == 0:
            return rev.stdout.strip() + (" (with uncommitted changes)" if dirty.stdout.strip()
                                         else "")
    except (OSError, subprocess.SubprocessError):
        pass
    return "unknown"


def source_fingerprint() -> str:
    """The first 12 hex digits of SHA-256 over ``src/tethernet/**/*.py`` (names and bytes)."""
    import hashlib

    h = hashlib.sha256()
    for p in sorted(PACKAGE.rglob("*.py")):
        h.update(str(p.relative_to(PACKAGE)).encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:12]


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
    from .. import __version__
    from ..results import load

    t_start = time.perf_counter()
    study = Path(study_dir)
    docs = Path(docs_dir)
    dep_dir = Path(deployment_dir) if deployment_dir is not None else study / "deployment"
    parameters = (not quick) if parameters is None else parameters

    print(f"[report]  study in {study}", file=stream, flush=True)
    st = run_study(study, quick, jobs, stream)
    print("[report]  deployment", file=stream, flush=True)
    dep, dep_figs = run_deployment(dep_dir)
    print("[report]  ground impact", file=stream, flush=True)
    ground = run_ground(study / "ground-impact", quick)
    print("[report]  impact and drag benches", file=stream, flush=True)
    benches = run_benches()

    inp = Inputs(deployment=dep, rows={r["config"]: r for r in st["rows"]},
                 runs={name: load(p) for name, p in st["paths"].items() if p.is_file()},
                 ground=ground, benches=benches,
                 sensitivity_rows=st.get("sensitivity_rows"), spread=st.get("spread") or {})
    if parameters:
        v0 = inp.node15[0]["v0"] if inp.node15 else math.nan
        inp = dataclasses.replace(inp, params=parameter_study(v0, study, stream))

    figures = _copy_figures(list(st["figures"]) + list(dep_figs.values())
                            + _energy_figure(inp.hc, study), docs / "figures")
    meta = Meta(generated=_dt.datetime.now().strftime("%Y-%m-%d %H:%M"),
                elapsed_s=time.perf_counter() - t_start, version=__version__,
                revision=git_revision(), fingerprint=source_fingerprint(), machine=hardware(),
                jobs=jobs or os.cpu_count() or 1, study=_shown(study), quick=quick,
                figures=figures, figure_warnings=st.get("figure_warnings") or [])
    m = measure.all_measurements(inp)
    text = render(m, judge(m), meta)
    docs.mkdir(parents=True, exist_ok=True)
    path = docs / "validation.md"
    path.write_text(text)
    print(f"[report]  wrote {path} ({len(figures)} figures in {docs / 'figures'})", file=stream,
          flush=True)
    return path


def _shown(folder: Path) -> str:
    """``folder`` as the report shows it: relative to the working folder where it lies in it
    (the report names no path of the machine that made it)."""
    try:
        return str(folder.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return folder.name


def _energy_figure(hc, study: Path) -> list[Path]:
    """The energy figure of HC's capture, drawn into study/figures ([] without that run)."""
    if hc is None:
        return []
    from .. import plots

    try:
        return [plots.make_figure("energy", hc, study / "figures" / "energy_capture.png")]
    except Exception as exc:  # noqa: BLE001
        warnings.warn(f"energy_capture.png not written: {exc}", RuntimeWarning, stacklevel=2)
        return []


def _copy_figures(paths, fig_dir: Path) -> dict[str, str]:
    """Copy the figures into ``fig_dir``; their links from the report, by file name."""
    fig_dir.mkdir(parents=True, exist_ok=True)
    links = {}
    for p in map(Path, paths):
        shutil.copy2(p, fig_dir / p.name)
        links[p.name] = f"figures/{p.name}"
    return links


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
