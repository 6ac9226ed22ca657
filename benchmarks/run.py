"""Benchmarks of the tethernet simulator.

    python benchmarks/run.py [--only NAME ...] [--repeat N] [--perturb N] [--json FILE]
                             [--doc FILE]

Prints the machine, the kernel compile time (measured once, apart), then one row per case:
stepper wall time (best of ``--repeat``; every repeat's is kept), simulated time, accepted /
rejected steps, right-hand-side evaluations, contacts, the speed-up over the baseline run in the
same process (where a case has one) and, for the capture cases, the first contact, closure and
re-opening times. ``--perturb N`` adds the spread of steps and wall times over N reruns with
``atol`` (for the semi-implicit cases: ``time_step``) changed by 1-2 %: the captures are chaotic,
and their cost scatters by about 20 %. ``--doc FILE`` also writes the results as a Markdown page
(the date, machine, commit, command line, and wall time min / median / max over the repeats per
case): this is how docs/performance.md is made. See benchmarks/README.md.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shlex
import subprocess
import sys
import tempfile
import textwrap
import time
from datetime import datetime, timezone
from pathlib import Path

import numba
import numpy as np
import scipy

import tethernet
from tethernet.model.scenario import load_scenario
from tethernet.model.system import assemble
from tethernet.drivers.buffers import time_step
from tethernet.drivers.compiled import compile_kernels

sys.path.insert(0, str(Path(__file__).resolve().parent))
from baseline import run_baseline  # noqa: E402

CAPTURE_MODELS = ("lee_wang", "herbert_mcwhannel", "lankarani_nikravesh", "zhang_sharf",
                  "linear")

# name: (scenario, overrides, has a baseline)
CASES: dict[str, tuple[str, dict, bool]] = {
    "deployment": ("deployment", {}, True),
    "capture-hc": ("capture", {}, False),
    "capture-hc-nofriction": ("capture", {"contact.friction": "none"}, False),
    "capture-hc-rkc": ("capture", {"integrator.method": "dopri5-rkc"}, False),
    "capture-hc-semi": ("capture", {"integrator.method": "semi-implicit"}, False),
    "capture-hc-imex": ("capture", {"integrator.method": "imex"}, False),
    "capture-large-21-semi": ("capture-large-21", {"integrator.method": "semi-implicit"}, False),
    **{f"capture-{m}": ("capture", {"contact.normal": m}, False) for m in CAPTURE_MODELS},
    "capture-free": ("capture-free", {}, False),
    "capture-tumbling": ("capture-tumbling", {}, False),
    # a 21 x 21 net at a free, tumbling mesh satellite, dopri5-rkc: about 9 minutes
    "capture-envisat": ("capture-envisat", {}, False),
}


def machine() -> dict:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(),
            "numba_threads": numba.config.NUMBA_NUM_THREADS,
            "python": platform.python_version(), "numpy": np.__version__,
            "scipy": scipy.__version__, "numba": numba.__version__,
            "tethernet": tethernet.__version__}


def run_case(name: str, repeat: int) -> dict:
    scenario, overrides, has_baseline = CASES[name]
    best = None
    walls, totals, counts = [], [], []
    for _ in range(repeat):
        with tempfile.TemporaryDirectory(prefix=f"tethernet-bench-{name}-") as tmp:
            t0 = time.perf_counter()
            res = tethernet.run(scenario, overrides=overrides, out=tmp)
            total = time.perf_counter() - t0
            summary = res.summary
            final_position = res.read("node_position", -1)
        walls.append(summary["wall_time_s"])
        totals.append(total)
        counts.append((summary["steps_accepted"], summary["steps_rejected"],
                       summary["rhs_evaluations"], summary["contact_count"],
                       json.dumps(summary["events"], sort_keys=True)))
        if best is None or summary["wall_time_s"] < best["summary"]["wall_time_s"]:
            best = {"summary": summary, "total_s": total, "final_position": final_position}
    s = best["summary"]
    row = {"case": name, "status": s["status"], "wall_time_s": s["wall_time_s"],
           "run_total_s": best["total_s"], "simulated_time_s": s["simulated_time_s"],
           "steps_accepted": s["steps_accepted"], "steps_rejected": s["steps_rejected"],
           "rhs_evaluations": s["rhs_evaluations"], "contact_count": s["contact_count"],
           "events": s["events"], "baseline": None, "speedup": None,
           "max_position_difference_m": None,
           # every repeat, in run order (the keys above are the fastest repeat's)
           "wall_times_s": walls, "run_totals_s": totals,
           # the repeats took the same steps, evaluations, contacts and events
           "repeats_identical": len(set(counts)) == 1}
    if has_baseline:
        model = assemble(load_scenario(scenario, overrides))
        base = None
        base_walls = []
        for _ in range(repeat):
            b = run_baseline(model, model.scenario.duration)
            base_walls.append(b["wall_time_s"])
            if base is None or b["wall_time_s"] < base["wall_time_s"]:
                base = b
        row["baseline"] = {k: v for k, v in base.items() if k != "final_position"}
        row["baseline"]["wall_times_s"] = base_walls
        row["speedup"] = base["wall_time_s"] / s["wall_time_s"]
        row["max_position_difference_m"] = float(np.max(np.abs(
            base["final_position"] - best["final_position"])))
    return row


def perturbation_factors(count: int) -> list[float]:
    """``integrator.atol`` (or ``time_step``) factors 0.99, 1.01, 0.98, 1.02, ... for
    ``--perturb``."""
    return [1.0 + (-1) ** (k + 1) * 0.01 * (k // 2 + 1) for k in range(count)]


def run_scatter(name: str, count: int) -> dict:
    """The case again with ``atol`` (the semi-implicit method: its ``time_step``) changed by
    1-2 %: a capture is chaotic after its impacts, so its step count is a draw from a
    distribution, and one run says little about a change of 10 %. Returns the nominal and
    perturbed runs' accepted steps and wall times."""
    scenario, overrides, _ = CASES[name]
    model = assemble(load_scenario(scenario, overrides))
    if model.scenario.integrator.method == "semi-implicit":
        key, value = "integrator.semi_implicit.time_step", time_step(model)
    else:
        key, value = "integrator.dopri5.atol", model.scenario.integrator.atol
    runs = []
    for f in [1.0] + perturbation_factors(count):
        with tempfile.TemporaryDirectory(prefix=f"tethernet-bench-{name}-") as tmp:
            s = tethernet.run(scenario, overrides={**overrides, key: value * f},
                              out=tmp).summary
        runs.append({"factor": f, "perturbed": key, "steps_accepted": s["steps_accepted"],
                     "steps_rejected": s["steps_rejected"], "wall_time_s": s["wall_time_s"]})
    return {"case": name, "runs": runs}


def print_scatter(rows: list[dict]) -> None:
    factors = ", ".join(f"{f:g}" for f in perturbation_factors(len(rows[0]["runs"]) - 1))
    print(f"\ncost scatter over atol (semi-implicit: time_step) x {{1, {factors}}}:")
    print(f"{'case':<28} {'accepted min / median / max':>30} {'wall s min / median / max':>28}")
    for r in rows:
        acc = np.array([x["steps_accepted"] for x in r["runs"]])
        wall = np.array([x["wall_time_s"] for x in r["runs"]])
        print(f"{r['case']:<28} {acc.min():>9} / {int(np.median(acc)):>8} / {acc.max():>8} "
              f"{wall.min():>9.3f} / {np.median(wall):>6.3f} / {wall.max():>6.3f}")


def _fmt(v, spec="") -> str:
    if v is None:
        return "-"
    return format(v, spec) if spec else str(v)


def print_table(rows: list[dict]) -> None:
    head = (f"{'case':<28} {'wall s':>8} {'sim s':>6} {'accepted':>9} {'rejected':>8} "
            f"{'rhs evals':>10} {'contacts':>8} {'speed-up':>8} {'max |dr| m':>10}  "
            f"events (first contact / closure / re-opening, s)")
    print(head)
    print("-" * len(head))
    for r in rows:
        ev = r["events"]
        events = " / ".join(_fmt(ev.get(k), ".4f") for k in ("first_contact", "closure",
                                                             "reopen")) \
            if r["contact_count"] else "-"
        status = "" if r["status"] == "complete" else f"  [{r['status']}]"
        print(f"{r['case']:<28} {r['wall_time_s']:>8.3f} {r['simulated_time_s']:>6.2f} "
              f"{r['steps_accepted']:>9} {r['steps_rejected']:>8} {r['rhs_evaluations']:>10} "
              f"{r['contact_count']:>8} {_fmt(r['speedup'], '.1f'):>8} "
              f"{_fmt(r['max_position_difference_m'], '.2e'):>10}  {events}{status}")
        b = r["baseline"]
        if b is not None:
            print(f"{'  baseline numpy+solve_ivp':<28} {b['wall_time_s']:>8.3f} "
                  f"{b['simulated_time_s']:>6.2f} {b['steps_accepted']:>9} "
                  f"{b['steps_rejected']:>8} {b['rhs_evaluations']:>10} {'-':>8} "
                  f"{'1.0':>8} {'':>10}")


def git_state() -> dict:
    """The commit benchmarked: ``git rev-parse --short HEAD``, and whether the tracked files
    differ from it (``git status --porcelain --untracked-files=no`` not empty, as ``git
    describe --dirty``)."""
    root = Path(__file__).resolve().parent.parent

    def git(*args: str) -> str | None:
        try:
            out = subprocess.run(["git", *args], cwd=root, capture_output=True, text=True,
                                 timeout=30)
        except (OSError, subprocess.SubprocessError):
            return None
        return out.stdout.strip() if out.returncode == 0 else None

    commit = git("rev-parse", "--short", "HEAD")
    status = git("status", "--porcelain", "--untracked-files=no")
    return {"commit": commit, "dirty": None if status is None else bool(status)}


def _walls(values: list[float]) -> str:
    v = np.asarray(values, dtype=float)
    return f"{v.min():.3f} / {np.median(v):.3f} / {v.max():.3f}"


def _events_cell(r: dict) -> str:
    if not r["contact_count"]:
        return "-"
    return " / ".join(_fmt(r["events"].get(k), ".4f") for k in ("first_contact", "closure",
                                                                 "reopen"))


def write_doc(path: str, meta: dict, rows: list[dict], scatter: list[dict]) -> None:
    """docs/performance.md: the run's date, machine, commit and command, and one row per
    case with the spread of its wall time over the repeats."""
    m, g = meta["machine"], meta["git"]
    dirty = {True: " (work tree dirty: uncommitted changes to tracked files were measured)",
             False: " (work tree clean)", None: ""}[g["dirty"]]
    ran = [r["case"] for r in rows]
    lines = ["# Performance", "",
             "Written by `benchmarks/run.py --doc`; do not edit by hand, rerun it "
             "(benchmarks/README.md).", ""]
    if set(ran) != set(CASES):
        left = [c for c in CASES if c not in ran]
        lines += [f"**Partial run**: {len(ran)} of the {len(CASES)} cases "
                  f"({', '.join(ran)}); not run: {', '.join(left)}. Rerun "
                  "`python benchmarks/run.py --repeat 3 --doc docs/performance.md` for all.",
                  ""]
    load = max(float(meta["load_before"]), float(meta["load_after"]))
    if m["cores"] and load > 0.75 * m["cores"]:
        lines += [f"**Busy machine**: the load average reached {load:.2f} on {m['cores']} cores "
                  "during the run, so the wall times are those of a loaded machine (the counts "
                  "are not affected).", ""]
    lines += [
        "| | |", "|---|---|",
        f"| date (UTC) | {meta['date_utc']} |",
        f"| machine | {m['cpu']}, {m['cores']} cores, numba threads {m['numba_threads']} |",
        f"| load average (1 min) before / after | {meta['load_before']} / "
        f"{meta['load_after']} |",
        f"| software | Python {m['python']}, numpy {m['numpy']}, scipy {m['scipy']}, "
        f"numba {m['numba']}, tethernet {m['tethernet']} |",
        f"| commit | `{g['commit'] or 'unknown'}`{dirty} |",
        f"| command | `{meta['command']}` |",
        f"| kernel compile / cache load | {meta['compile_time_s']:.2f} s (excluded from the "
        "wall times) |",
        f"| repeats per case | {meta['repeat']} |", "",
        "| case | sim s | wall s min / median / max | steps accepted / rejected "
        "| rhs evaluations | contacts | events: first contact / closure / re-opening, s "
        "| speed-up |",
        "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        flag = "" if r["status"] == "complete" else f" [{r['status']}]"
        same = "" if r["repeats_identical"] else " (repeats differ)"
        lines.append(
            f"| `{r['case']}`{flag} | {r['simulated_time_s']:.2f} | {_walls(r['wall_times_s'])} "
            f"| {r['steps_accepted']} / {r['steps_rejected']}{same} | {r['rhs_evaluations']} "
            f"| {r['contact_count']} | {_events_cell(r)} | {_fmt(r['speedup'], '.1f')} |")
        b = r["baseline"]
        if b is not None:
            lines.append(
                f"| baseline: numpy + `solve_ivp` | {b['simulated_time_s']:.2f} "
                f"| {_walls(b['wall_times_s'])} | {b['steps_accepted']} / "
                f"{b['steps_rejected']} | {b['rhs_evaluations']} | - | - | 1.0 |")
    lines += ["", "Every repeat's wall time, s, in run order:", ""]
    for r in rows:
        w = ", ".join(f"{x:.3f}" for x in r["wall_times_s"])
        lines.append(f"* `{r['case']}`: {w}")
        if r["baseline"] is not None:
            w = ", ".join(f"{x:.3f}" for x in r["baseline"]["wall_times_s"])
            lines.append(f"* `{r['case']}` baseline: {w}")
    if scatter:
        factors = ", ".join(f"{f:g}" for f in perturbation_factors(len(scatter[0]["runs"]) - 1))
        lines += ["", f"Cost scatter: each case again with `atol` (semi-implicit: `time_step`) "
                  f"scaled by {{1, {factors}}}:", "",
                  "| case | accepted steps min / median / max | wall s min / median / max |",
                  "|---|---|---|"]
        for x in scatter:
            acc = np.array([y["steps_accepted"] for y in x["runs"]])
            lines.append(f"| `{x['case']}` | {acc.min()} / {int(np.median(acc))} / "
                         f"{acc.max()} | {_walls([y['wall_time_s'] for y in x['runs']])} |")
    lines += ["", "## The columns", "",
              "**wall s** is the run's `wall_time_s` from its results file: the compiled "
              "stepper and the streaming of samples to the file, with compilation (loading "
              "the kernels' cache) measured once apart and excluded; min / median / max over "
              "the repeats, each a fresh run in a fresh folder. The spread is the machine's, "
              "not the simulator's: the repeats take the same steps, bit for bit (a row says "
              "*repeats differ* if they did not), and on a shared virtual machine the same "
              "run's wall time moves by tens of per cent from hour to hour. **sim s** is the "
              "simulated time. **steps accepted / rejected** are the integrator's steps "
              "(semi-implicit: fixed steps, none rejected); **rhs evaluations** the "
              "right-hand-side evaluations (the samples' diagnostic evaluations not counted); "
              "**contacts** the contacts over the run, node-debris and node-node; **events** "
              "the paper's capture events (`Results.events`). The counts are exact: the same "
              "on the same machine and software, run after run; on another CPU or another "
              "numpy or numba the captures' counts move, since a capture is chaotic after its "
              "first impacts and its cost is one draw (`--perturb N` shows the spread over "
              "reruns with `atol` changed by 1-2 %). **speed-up** is the fastest baseline run's "
              "wall "
              "time over the fastest tethernet run's, both in the same process; the baseline "
              "(`benchmarks/baseline.py`) is the threads of docs/model.md §4 (Eq. 3) as a "
              "vectorised numpy "
              "right-hand side under `scipy.integrate.solve_ivp` (RK45, `rtol = atol = 1e-6`), "
              "and exists only for the deployment, which has no contact. The cases are "
              "described in benchmarks/README.md.", "",
              "Measurements this script does not make (large nets, net-size scaling, the "
              "integrators' accuracy) are in docs/integrators.md, each with its date, commit "
              "and command.", ""]
    out = []
    for line in lines:  # wrap the prose, not the tables and lists
        plain = line and not line.startswith(("|", "*", "#", "-")) or line.startswith("**")
        out += textwrap.wrap(line, 96, break_on_hyphens=False, break_long_words=False) \
            if plain and len(line) > 96 else [line]
    Path(path).write_text("\n".join(out))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--only", nargs="+", metavar="NAME", choices=list(CASES),
                   help=f"cases to run (default all): {', '.join(CASES)}")
    p.add_argument("--repeat", type=int, default=1, metavar="N",
                   help="runs per case; the fastest is reported, and with --doc the "
                        "min / median / max (default 1)")
    p.add_argument("--perturb", type=int, default=0, metavar="N",
                   help="also run each case N more times with atol changed by 1-2 %% and print "
                        "the spread of steps and wall times (default 0)")
    p.add_argument("--json", metavar="FILE", help="also write the table as JSON")
    p.add_argument("--doc", metavar="FILE",
                   help="also write the results as a Markdown page (docs/performance.md)")
    args = p.parse_args(argv)
    if args.repeat < 1:
        p.error("--repeat must be >= 1")
    if args.perturb < 0:
        p.error("--perturb must be >= 0")
    command = " ".join(["python", *map(shlex.quote, [sys.argv[0], *(
        sys.argv[1:] if argv is None else argv)])])
    date_utc = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    load_before = f"{os.getloadavg()[0]:.2f}"
    git = git_state()  # the tree as it is measured, before the cases run
    m = machine()
    print(f"machine: {m['cpu']}, {m['cores']} cores (numba threads {m['numba_threads']})")
    print(f"python {m['python']}, numpy {m['numpy']}, scipy {m['scipy']}, numba {m['numba']}, "
          f"tethernet {m['tethernet']}")
    compile_s = compile_kernels()
    print(f"kernel compile / cache load: {compile_s:.2f} s (excluded from the wall times)")
    print(flush=True)
    rows = []
    for name in args.only or list(CASES):
        rows.append(run_case(name, args.repeat))
        print(f"  done {name}: {rows[-1]['wall_time_s']:.3f} s", file=sys.stderr, flush=True)
    print(file=sys.stderr, flush=True)
    print_table(rows)
    print("\nwall s: the run's wall time from its results file (stepper and sample writing, "
          "compilation excluded),\nbest of --repeat; speed-up: baseline wall / tethernet "
          "wall; max |dr|: largest final node-position\ndifference from the baseline, m.")
    scatter = [run_scatter(name, args.perturb) for name in args.only or list(CASES)] \
        if args.perturb else []
    if scatter:
        print_scatter(scatter)
    meta = {"date_utc": date_utc, "command": command, "git": git,
            "load_before": load_before, "load_after": f"{os.getloadavg()[0]:.2f}"}
    if args.json:
        Path(args.json).write_text(json.dumps({"machine": m, "compile_time_s": compile_s,
                                               "repeat": args.repeat, "cases": rows,
                                               "scatter": scatter, **meta}, indent=2))
    if args.doc:
        write_doc(args.doc, {**meta, "machine": m, "compile_time_s": compile_s,
                             "repeat": args.repeat}, rows, scatter)
        print(f"\nwrote {args.doc}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
