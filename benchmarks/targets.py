"""Issue 20's targets side by side: every method on each target case against that case's own
``dopri5`` run at ``rtol = atol = 1e-6``, and whether it meets the accuracy criteria and the
wall-time target.

The criteria (docs/integrators.md, "Against the targets"): first contact within 1 ms of the
reference's, closure within 5 ms, the central node's first impact peak (node 15 of the paper's
net) within 2 %, and an energy balance of at most 1e-4. The wall time is the run's own
``wall_time_s`` (compilation excluded), the best of ``--repeat``.

    python benchmarks/targets.py                                  # both cases, every method
    python benchmarks/targets.py --cases capture --methods dopri5 semi-implicit --repeat 3
    python benchmarks/targets.py --markdown targets.md            # also a Markdown table
    python benchmarks/targets.py --cases capture --methods dopri5 imex --draws 5

``--draws N`` runs each method instead at ``integrator.dopri5.atol`` times 1, 0.99, 0.98, 1.01,
1.02, ... (N runs): the capture is chaotic after its first impacts, so one run is one draw of
its cost and events; it prints each method's median wall time, steps and right-hand sides and
the range of its closures (the methods with no ``atol``, the semi-implicit ones, are left out).

The cases are the paper's capture (8 s, target 1.0 s) and its 11 x 11 variant (0.5 m mesh,
target 10 s). ``capture-large``'s target (150 s, against a run at a quarter of the step)
takes hours to measure and is left to ``benchmarks/split.py``.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import tempfile


import tethernet
from tethernet.drivers.buffers import time_step
from tethernet.drivers.compiled import compile_kernels
from tethernet.model.net import central_node
from tethernet.model.scenario import load_scenario
from tethernet.model.system import assemble
from tethernet.report.measure import node_debris_contacts

# name: (scenario, overrides, wall-time target in s)
CASES = {
    "capture": ("capture", {}, 1.0),
    "capture-11x11": ("capture", {"net.nodes_per_side": 11, "net.mesh_length": 0.5,
                                  "net.corner_thread_length": 0.70711}, 10.0),
}
# name: (integrator overrides, fraction of the semi-implicit default step, or None)
METHODS = {
    "dopri5": ({"integrator.method": "dopri5"}, None),
    "dopri5-rkc": ({"integrator.method": "dopri5-rkc"}, None),
    "imex": ({"integrator.method": "imex"}, None),
    "semi-implicit": ({"integrator.method": "semi-implicit"}, None),
    "semi-implicit h/2": ({"integrator.method": "semi-implicit"}, 0.5),
    "semi-implicit h/4": ({"integrator.method": "semi-implicit"}, 0.25),
}
# name: (row key, limit, relative): |row - reference| (relative: / |reference|) <= limit;
# the energy balance is the row's own
CRITERIA = {"first contact": ("first_contact", 1e-3, False),
            "closure": ("closure", 5e-3, False),
            "first peak": ("first_peak", 0.02, True),
            "energy balance": ("energy_balance", 1e-4, None)}


def measure(scenario: str, overrides: dict, fraction: float | None, repeat: int) -> dict:
    """One method on one case: the best of ``repeat`` wall times and the run's figures."""
    overrides = {**overrides, "output.record": ["energy"]}
    if fraction is not None:
        model = assemble(load_scenario(scenario, overrides))
        overrides["integrator.semi_implicit.time_step"] = time_step(model) * fraction
    node = central_node(load_scenario(scenario, overrides).net.nodes_per_side)
    walls = []
    for _ in range(repeat):
        with tempfile.TemporaryDirectory(prefix="tethernet-targets-") as tmp:
            res = tethernet.run(scenario, overrides=overrides, out=tmp)
            s = res.summary
            walls.append(s["wall_time_s"])
            contacts = node_debris_contacts(res, node)  # the node's, by onset
            peak = contacts[0]["peak_normal_force"] if contacts else math.nan
    ev = s["events"]
    return {"wall": min(walls), "accepted": s["steps_accepted"],
            "rejected": s["steps_rejected"], "rhs": s["rhs_evaluations"],
            "first_contact": ev["first_contact"], "closure": ev["closure"],
            "first_peak": peak, "energy_balance": s["energy_balance_error"],
            "node": node + 1}


def draw_factors(count: int) -> list[float]:
    """``atol`` factors of ``count`` draws: 1, 0.99, 0.98, 1.01, 1.02, 0.97, 1.03, ..."""
    steps, k = [0, -1, -2, 1, 2], 3
    while len(steps) < count:
        steps += [-k, k]
        k += 1
    return [1.0 + 0.01 * s for s in steps[:count]]


def draws(scenario: str, overrides: dict, count: int) -> dict:
    """``count`` runs at the :func:`draw_factors` of ``atol``: the medians of wall, accepted
    and rejected steps and right-hand sides, and every run's closure."""
    rows = [measure(scenario, {**overrides, "integrator.dopri5.atol": 1e-6 * f}, None, 1)
            for f in draw_factors(count)]
    med = {k: statistics.median(r[k] for r in rows)
           for k in ("wall", "accepted", "rejected", "rhs")}
    return {**med, "closures": [r["closure"] for r in rows]}


def judge(row: dict, reference: dict, wall_target: float) -> dict[str, bool]:
    """Which criteria ``row`` meets against ``reference`` (:data:`CRITERIA`), and the wall
    time's target; a missing event fails its criterion."""
    out = {}
    for name, (key, limit, relative) in CRITERIA.items():
        value, ref = row[key], reference[key]
        if relative is None:
            out[name] = value is not None and value <= limit
        elif value is None or ref is None or math.isnan(value) or math.isnan(ref):
            out[name] = False
        else:
            gap = abs(value - ref) / (abs(ref) if relative else 1.0)
            out[name] = gap <= limit
    out["wall"] = row["wall"] <= wall_target
    return out


def _gap(row: dict, reference: dict, key: str, relative: bool) -> str:
    value, ref = row[key], reference[key]
    if value is None or ref is None:
        return "-"
    gap = value - ref
    return f"{100.0 * gap / ref:+.2f} %" if relative else f"{1e3 * gap:+.2f} ms"


def table(case: str, rows: dict[str, dict], wall_target: float) -> list[str]:
    """The case's Markdown table: cost, the differences to the reference, the verdicts."""
    ref = rows["dopri5"]
    lines = [f"| {case} (target {wall_target:g} s) | wall s | steps accepted / rejected "
             f"| rhs | first contact | closure | node {ref['node']}'s first peak "
             "| energy balance | meets |",
             "|---|---|---|---|---|---|---|---|---|"]
    for name, row in rows.items():
        ok = judge(row, ref, wall_target)
        missed = [k for k, v in ok.items() if not v]
        verdict = "all" if not missed else "not: " + ", ".join(missed)
        lines.append(
            f"| {name} | {row['wall']:.2f} | {row['accepted']} / {row['rejected']} | "
            f"{row['rhs']} | {_gap(row, ref, 'first_contact', False)} | "
            f"{_gap(row, ref, 'closure', False)} | {_gap(row, ref, 'first_peak', True)} | "
            f"{row['energy_balance']:.1e} | {'reference' if name == 'dopri5' else verdict} |")
    return lines


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--cases", nargs="+", choices=list(CASES), default=list(CASES))
    p.add_argument("--methods", nargs="+", choices=list(METHODS), default=list(METHODS))
    p.add_argument("--repeat", type=int, default=1)
    p.add_argument("--markdown", metavar="FILE")
    p.add_argument("--draws", type=int, default=0, metavar="N",
                   help="N runs per method at perturbed atol: medians and closures")
    args = p.parse_args(argv)
    methods = ["dopri5"] + [m for m in args.methods if m != "dopri5"]  # the reference first
    for method in sorted({METHODS[m][0]["integrator.method"] for m in methods}):
        compile_kernels(method)
    if args.draws > 0:
        for case in args.cases:
            scenario, overrides, _ = CASES[case]
            for m in methods:
                settings = METHODS[m][0]
                if settings["integrator.method"] == "semi-implicit":  # no atol to move
                    continue
                d = draws(scenario, {**overrides, **settings}, args.draws)
                closures = ", ".join(f"{c:.4f}" for c in d["closures"])
                print(f"{case} {m}: median wall {d['wall']:.2f} s, {d['accepted']:.0f} / "
                      f"{d['rejected']:.0f} steps, {d['rhs']:.0f} rhs; closures {closures}")
        return 0
    out = []
    for case in args.cases:
        scenario, overrides, target = CASES[case]
        rows = {}
        for m in methods:
            settings, fraction = METHODS[m]
            rows[m] = measure(scenario, {**overrides, **settings}, fraction, args.repeat)
            print(f"  done {case} {m}: {rows[m]['wall']:.2f} s", file=sys.stderr)
        out += table(case, rows, target) + [""]
        print("\n".join(table(case, rows, target)) + "\n")
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write("\n".join(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
