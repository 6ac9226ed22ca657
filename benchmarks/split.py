"""Accuracy and cost of the methods for large nets against plain ``dopri5``.

``dopri5-rkc`` splits the threads' damping off into a Runge-Kutta-Chebyshev sub-flow (see
``tethernet/kernels/damping.py``); ``semi-implicit`` is fixed-step time-stepping with implicit
friction (``tethernet/kernels/semi_implicit.py``), at its default step and at a quarter of it.
This runs the same capture with each (the adaptive ones at ``rtol = atol = 1e-6``), and with
dopri5 at ``1e-7`` to show how far the reference itself moves, and prints, side by side: cost
(wall, steps, evaluations), the capture events, the impacts (the first node-debris impacts
one by one, and the distribution of every impact's peak force and onset speed), the energy
balance and the energies at the end, and the largest thread tension.

    python benchmarks/split.py [--scenario capture-large-21] [--duration 10] [--json FILE]
                               [--runs dopri5 semi-implicit ...]
    python benchmarks/split.py --scenario capture          # the paper's 6 x 6 capture

A chaotic run (a capture is one: 0.5 s of re-opening time separate two dopri5 runs at
rtol 1e-6 and 1e-7, docs/validation.md) cannot agree contact by contact late in the run;
the impacts are compared one by one in the first ``--window`` seconds of contact, and as
distributions over the whole run.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

import tethernet
from tethernet.model.scenario import load_scenario
from tethernet.model.system import assemble
from tethernet.drivers.buffers import time_step
from tethernet.drivers.compiled import compile_kernels

# label: integrator settings. The first is the reference the others are compared against;
# the last measures how far dopri5 itself moves when only its tolerance changes.
RUNS = {"dopri5": {"integrator.method": "dopri5"},
        "dopri5-rkc": {"integrator.method": "dopri5-rkc"},
        "semi-implicit": {"integrator.method": "semi-implicit"},
        "semi-impl h/4": {"integrator.method": "semi-implicit", "integrator.semi_implicit.time_step": "quarter"},
        "dopri5 1e-7": {"integrator.method": "dopri5", "integrator.dopri5.rtol": 1e-7,
                        "integrator.dopri5.atol": 1e-7}}


def run_method(scenario: str, label: str, duration: float | None) -> dict:
    overrides = {**RUNS[label], "output.record": ["node_position", "thread_tension", "energy"]}
    if overrides.get("integrator.semi_implicit.time_step") == "quarter":
        model = assemble(load_scenario(scenario, {"integrator.method": "semi-implicit"}))
        overrides["integrator.semi_implicit.time_step"] = time_step(model) / 4
    if duration is not None:
        overrides["duration"] = duration
    with tempfile.TemporaryDirectory(prefix="tethernet-split-") as tmp:
        res = tethernet.run(scenario, overrides=overrides, out=tmp)
        s = res.summary
        events = res.contact_events
        energy = res.energy
        tension_max = float(np.max(res.thread_tension))
        position = res.read("node_position", -1)
        damping = s["damping_evaluations"] or 0
    debris = events["debris"] >= 0
    order = np.argsort(events["onset_s"][debris], kind="stable")
    impacts = {k: v[debris][order] for k, v in events.items()}
    return {"method": label, "summary": s, "damping_evaluations": damping,
            "impacts": impacts, "self_contacts": int(np.count_nonzero(~debris)),
            "energy_end": energy[-1].tolist(), "tension_max": tension_max,
            "final_position": position}


def _q(a, q):
    return float(np.quantile(a, q)) if len(a) else float("nan")


def print_report(rows: list[dict], first: int, window: float) -> dict:
    out = {}
    print(f"{'run':<12} {'wall s':>8} {'accepted':>9} {'rejected':>9} {'rhs evals':>10} "
          f"{'damping ev':>10} {'first contact':>13} {'closure':>8} {'re-open':>8} "
          f"{'contacts':>8} {'energy err':>10}")
    for r in rows:
        s = r["summary"]
        ev = s["events"]

        def f(v):
            return "-" if v is None else f"{v:.4f}"
        print(f"{r['method']:<12} {s['wall_time_s']:>8.2f} {s['steps_accepted']:>9} "
              f"{s['steps_rejected']:>9} {s['rhs_evaluations']:>10} "
              f"{r['damping_evaluations']:>10} {f(ev['first_contact']):>13} "
              f"{f(ev['closure']):>8} {f(ev['reopen']):>8} {s['contact_count']:>8} "
              f"{s['energy_balance_error']:>10.2e}")
    a = rows[0]
    for b in rows[1:]:
        out[b["method"]] = compare(a, b, first, window)

    print("\nevery node-debris impact of the run: count, peak normal force and onset speed "
          "(median / 95 % / max):")
    for r in rows:
        im = r["impacts"]
        p, v = im["peak_normal_force"], im["v0"]
        print(f"{r['method']:<12} {len(p):>6} impacts, peak {_q(p, .5):8.3f} / "
              f"{_q(p, .95):8.3f} / {np.max(p) if len(p) else float('nan'):8.3f} N, v0 "
              f"{_q(v, .5):.4f} / {_q(v, .95):.4f} / {np.max(v) if len(v) else float('nan'):.4f}"
              f" m/s; {r['self_contacts']} node-node contacts")

    names = ("kinetic", "thread elastic", "contact elastic", "thread dissipated",
             "contact dissipated", "external work", "bristle reset")
    print("\nenergies at the end, J:")
    print(f"{'':<12} " + " ".join(f"{n:>18}" for n in names))
    for r in rows:
        print(f"{r['method']:<12} " + " ".join(f"{e:>18.6g}" for e in r["energy_end"]))
    print("\nlargest thread tension sampled: " + ", ".join(
        f"{r['method']} {r['tension_max']:.2f} N" for r in rows))
    for b in rows[1:]:
        dr = float(np.max(np.linalg.norm(a["final_position"] - b["final_position"], axis=1)))
        print(f"largest final node-position difference, {b['method']} - {a['method']}: "
              f"{dr:.3e} m")
        out[b["method"]]["final_position_difference_m"] = dr
    return out


def compare(a: dict, b: dict, first: int, window: float) -> dict:
    """Speed-up of ``b`` over ``a`` and their impacts one by one (printed); the figures."""
    out = {"speedup": a["summary"]["wall_time_s"] / b["summary"]["wall_time_s"],
           "step_ratio": a["summary"]["steps_accepted"] / b["summary"]["steps_accepted"]}
    print(f"\n{b['method']} against {a['method']}: {out['speedup']:.2f} x faster (wall), "
          f"{out['step_ratio']:.2f} x fewer steps")
    ia, ib = a["impacts"], b["impacts"]
    start = a["summary"]["events"]["first_contact"] or 0.0
    until = start + window
    # the k-th impact of a node on a face in one run against the k-th of the same in the other
    seen: dict[tuple[int, int], int] = {}
    where_b: dict[tuple[int, int, int], int] = {}
    for q in range(len(ib["onset_s"])):
        key = (int(ib["body_a"][q]), int(ib["body_b"][q]))
        seen[key] = seen.get(key, 0) + 1
        where_b[key + (seen[key],)] = q
    seen.clear()
    print(f"\nthe first {first} node-debris impacts of {a['method']} (onset order) against the "
          f"same node's same impact on the same face in {b['method']}:")
    print(f"{'node':>5} {'face':>5} {'onset s':>10} {'d onset s':>10} {'v0 m/s':>8} "
          f"{'d v0 %':>7} {'peak N':>9} {'d peak %':>8}")
    matched = []
    for k in range(len(ia["onset_s"])):
        key = (int(ia["body_a"][k]), int(ia["body_b"][k]))
        seen[key] = seen.get(key, 0) + 1
        q = where_b.get(key + (seen[key],))
        if q is None or ia["onset_s"][k] >= until:
            continue
        dt = ib["onset_s"][q] - ia["onset_s"][k]
        dv = 100 * (ib["v0"][q] / ia["v0"][k] - 1) if ia["v0"][k] > 0 else float("nan")
        dp = 100 * (ib["peak_normal_force"][q] / ia["peak_normal_force"][k] - 1)
        matched.append((dt, dv, dp, ia["peak_normal_force"][k]))
        if len(matched) <= first:
            print(f"{key[0]:>5} {-key[1]:>5} {ia['onset_s'][k]:>10.5f} {dt:>10.2e} "
                  f"{ia['v0'][k]:>8.4f} {dv:>7.2f} {ia['peak_normal_force'][k]:>9.3f} {dp:>8.2f}")
    if matched:
        m = np.array(matched)
        big = m[:, 3] >= 0.1 * m[:, 3].max()
        out["matched_impacts"] = len(m)
        out["median_abs_onset_shift_s"] = float(np.median(np.abs(m[:, 0])))
        out["max_abs_peak_diff_pct_large_impacts"] = float(np.max(np.abs(m[big, 2])))
        out["median_abs_peak_diff_pct"] = float(np.median(np.abs(m[:, 2])))
        print(f"{len(m)} impacts matched in the first {window:g} s of contact: median |onset "
              f"shift| "
              f"{out['median_abs_onset_shift_s']:.2e} s, median |peak difference| "
              f"{out['median_abs_peak_diff_pct']:.2f} %, largest |peak difference| of the "
              f"{int(big.sum())} impacts above a tenth of the largest peak "
              f"{out['max_abs_peak_diff_pct_large_impacts']:.2f} %")
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scenario", default="capture-large-21")
    p.add_argument("--duration", type=float, default=None,
                   help="simulated time, s (default: the scenario's)")
    p.add_argument("--first", type=int, default=12, help="impacts listed one by one")
    p.add_argument("--window", type=float, default=0.1,
                   help="impacts compared one by one in this long after the first contact, s")
    p.add_argument("--json", metavar="FILE")
    p.add_argument("--runs", nargs="+", choices=list(RUNS), default=list(RUNS),
                   help="the runs (the first is the reference)")
    args = p.parse_args(argv)
    compile_kernels()
    rows = []
    for label in args.runs:
        rows.append(run_method(args.scenario, label, args.duration))
        print(f"  done {label}: {rows[-1]['summary']['wall_time_s']:.2f} s", file=sys.stderr,
              flush=True)
    print(f"scenario {args.scenario}, {rows[0]['summary']['simulated_time_s']:.3g} s simulated, "
          f"rtol = atol = 1e-6 unless the run's label says otherwise\n")
    out = print_report(rows, args.first, args.window)
    if args.json:
        keep = [{k: v for k, v in r.items() if k not in ("impacts", "final_position")}
                for r in rows]
        Path(args.json).write_text(json.dumps({"scenario": args.scenario, "runs": keep,
                                               "comparison": out}, indent=2, default=float))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
