"""Benchmarks of the tethernet simulator.

    python benchmarks/run.py [--only NAME ...] [--repeat N] [--perturb N] [--json FILE]

Prints the machine, the kernel compile time (measured once, apart), then one row per case:
stepper wall time (best of ``--repeat``), simulated time, accepted / rejected steps,
right-hand-side evaluations, contacts, the speed-up over the baseline run in the same process
(where a case has one) and, for the capture cases, the first contact, closure and re-opening
times. ``--perturb N`` adds the spread of steps and wall times over N reruns with ``atol`` (for
the semi-implicit cases: ``time_step``) changed by 1-2 %: the captures are chaotic, and their
cost scatters by about 20 %. See benchmarks/README.md.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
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
    "capture-large-21-semi": ("capture-large-21", {"integrator.method": "semi-implicit"}, False),
    **{f"capture-{m}": ("capture", {"contact.normal": m}, False) for m in CAPTURE_MODELS},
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
    for _ in range(repeat):
        with tempfile.TemporaryDirectory(prefix=f"tethernet-bench-{name}-") as tmp:
            t0 = time.perf_counter()
            res = tethernet.run(scenario, overrides=overrides, out=tmp)
            total = time.perf_counter() - t0
            summary = res.summary
            final_position = res.read("node_position", -1)
        if best is None or summary["wall_time_s"] < best["summary"]["wall_time_s"]:
            best = {"summary": summary, "total_s": total, "final_position": final_position}
    s = best["summary"]
    row = {"case": name, "status": s["status"], "wall_time_s": s["wall_time_s"],
           "run_total_s": best["total_s"], "simulated_time_s": s["simulated_time_s"],
           "steps_accepted": s["steps_accepted"], "steps_rejected": s["steps_rejected"],
           "rhs_evaluations": s["rhs_evaluations"], "contact_count": s["contact_count"],
           "events": s["events"], "baseline": None, "speedup": None,
           "max_position_difference_m": None}
    if has_baseline:
        model = assemble(load_scenario(scenario, overrides))
        base = None
        for _ in range(repeat):
            b = run_baseline(model, model.scenario.duration)
            if base is None or b["wall_time_s"] < base["wall_time_s"]:
                base = b
        row["baseline"] = {k: v for k, v in base.items() if k != "final_position"}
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


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--only", nargs="+", metavar="NAME", choices=list(CASES),
                   help=f"cases to run (default all): {', '.join(CASES)}")
    p.add_argument("--repeat", type=int, default=1, metavar="N",
                   help="runs per case; the fastest is reported (default 1)")
    p.add_argument("--perturb", type=int, default=0, metavar="N",
                   help="also run each case N more times with atol changed by 1-2 %% and print "
                        "the spread of steps and wall times (default 0)")
    p.add_argument("--json", metavar="FILE", help="also write the table as JSON")
    args = p.parse_args(argv)
    if args.repeat < 1:
        p.error("--repeat must be >= 1")
    if args.perturb < 0:
        p.error("--perturb must be >= 0")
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
    if args.json:
        Path(args.json).write_text(json.dumps({"machine": m, "compile_time_s": compile_s,
                                               "repeat": args.repeat, "cases": rows,
                                               "scatter": scatter}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
