"""Scaling of the cost with the net size: 6 x 6 (the paper's capture), 21 x 21, 41 x 41, 81 x 81.

For each net it prints the cost of one right-hand-side evaluation (at the initial state and
in contact), per node, and, for each integration method, a short run from t = 0 that measures
accepted and rejected steps and thread snaps (a thread going taut or slack) per simulated
second, the wall time per simulated second and per attempted step. The cost per evaluation
should grow linearly with the number of nodes; the steps per simulated second tell whether
one global adaptive step is the wall.

    python benchmarks/scaling.py [--sizes 6 21 41 81] [--span 0.6] [--methods ...] [--json F]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time

import numpy as np

import tethernet
from tethernet.kernels import kernel
from tethernet.kernels.refs import reference
from tethernet.kernels.rhs import rhs
from tethernet.kernels.steppers import drive
from tethernet.model.net import highest_natural_frequency_bound
from tethernet.model.system import assemble
from tethernet.drivers.buffers import model_switches, new_memory_and_work
from tethernet.drivers.compiled import compile_kernels

CASES = {6: "capture", 21: "capture-large-21", 41: "capture-large-41", 81: "capture-large"}


@kernel(entry=True)
def _evaluate(t, y, dydt, system, mem, work, reps, split, parallel, extended, shaped):
    """``reps`` right-hand sides; ``system``, ``mem``, ``work``: references."""
    for _ in range(reps):
        rhs(t, y, dydt, system, mem, work, None, split, parallel, extended, shaped)


def rhs_cost(model, y) -> float:
    """Seconds per right-hand-side evaluation at state ``y`` (empty contact memory)."""
    refs = tuple(map(reference, (model.system, *new_memory_and_work(model, 16))))
    dydt = np.zeros_like(y)
    _, split, parallel, extended, shaped = model_switches(model)
    drive.evaluate(0.0, y, dydt, *refs, split, parallel, extended, shaped)  # finds the candidates
    _evaluate(0.0, y, dydt, *refs, 2, split, parallel, extended, shaped)
    reps = max(20, int(2e5 / model.node_count))
    t0 = time.perf_counter()
    _evaluate(0.0, y, dydt, *refs, reps, split, parallel, extended, shaped)
    return (time.perf_counter() - t0) / reps


def damping_step_bound(model) -> float:
    """The explicit stability bound of the threads' damping, s.

    Stiffness-proportional damping ``beta k`` gives the net's highest mode the real
    eigenvalue ``-beta omega_max^2``; Dormand-Prince is stable on the negative real axis to
    about 3.3, so ``h <= 3.3 / (beta omega_max^2)``. ``omega_max^2`` is bounded by
    Gershgorin's ``max_i 2 sum_p k_p / m_i`` over the threads of node i.
    """
    return 3.3 / (model.system.beta * highest_natural_frequency_bound(model.net) ** 2)


def contact_state(model) -> np.ndarray:
    """The initial state moved down so that the net's centre rests on the debris' top."""
    y = model.y0.copy()
    n = model.node_count
    d = model.scenario.debris[0]
    top = d.center[2] + d.height / 2.0
    pos = y[: 3 * n].reshape(n, 3)
    pos[:, 2] += top - pos[:, 2].max() - 0.5 * model.net.node_radius.min()
    return y


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sizes", type=int, nargs="+", default=[6, 21, 41, 81])
    p.add_argument("--span", type=float, default=0.6,
                   help="simulated seconds of the short run from t = 0 (default 0.6: the "
                        "corner threads snap at 0.36 s; dopri5 on the 81 x 81 net takes over "
                        "15 minutes of it)")
    p.add_argument("--methods", nargs="+", default=["dopri5", "dopri5-rkc", "semi-implicit"],
                   choices=["dopri5", "dopri5-rkc", "semi-implicit"])
    p.add_argument("--json", help="also write the table to this file")
    args = p.parse_args()
    for method in args.methods:
        compile_kernels(method)
    rows = []
    print(f"{'net':>8} {'nodes':>6} {'us/eval':>9} {'ns/eval/node':>13} {'us/eval contact':>16}"
          f" {'1/h_damping':>12} {'method':>11} {'steps/s sim':>12} {'rejected/s':>11}"
          f" {'snaps/s sim':>12} {'wall s/s sim':>13} {'ms/step':>8}")
    for ns in args.sizes:
        name = CASES[ns]
        s = tethernet.load_scenario(name)
        model = assemble(s)
        n = model.node_count
        free = rhs_cost(model, model.y0)
        touching = rhs_cost(model, contact_state(model))
        row = {"nodes_per_side": ns, "nodes": n, "us_per_eval": free * 1e6,
               "ns_per_eval_per_node": free * 1e9 / n, "us_per_eval_in_contact": touching * 1e6,
               "damping_bound_steps_per_s": 1.0 / damping_step_bound(model), "methods": {}}
        for method in args.methods:
            with tempfile.TemporaryDirectory() as tmp:
                r = tethernet.run(name, overrides={
                    "duration": args.span, "output.interval": args.span,
                    "output.record": ["node_position"], "output.windows": [],
                    "integrator.method": method}, out=tmp)
                summ = r.summary
            attempts = summ["steps_accepted"] + summ["steps_rejected"]
            m = {"steps_per_sim_s": summ["steps_accepted"] / args.span,
                 "rejected_per_sim_s": summ["steps_rejected"] / args.span,
                 "snaps_per_sim_s": summ["thread_snaps"] / args.span,
                 "wall_s_per_sim_s": summ["wall_time_s"] / args.span,
                 "ms_per_attempted_step": 1e3 * summ["wall_time_s"] / max(attempts, 1)}
            row["methods"][method] = m
            print(f"{ns:>5}^2 {n:>6} {row['us_per_eval']:>9.2f} "
                  f"{row['ns_per_eval_per_node']:>13.1f} {row['us_per_eval_in_contact']:>16.2f}"
                  f" {row['damping_bound_steps_per_s']:>12.0f} {method:>11}"
                  f" {m['steps_per_sim_s']:>12.0f} {m['rejected_per_sim_s']:>11.0f}"
                  f" {m['snaps_per_sim_s']:>12.0f}"
                  f" {m['wall_s_per_sim_s']:>13.2f} {m['ms_per_attempted_step']:>8.3f}",
                  flush=True)
        rows.append(row)
    print("\nThe cost per evaluation per node stays flat (linear scaling). With dopri5 the steps "
          "per simulated second grow with the net: 1/h_damping is the stability bound of the "
          "threads' stiffness-proportional damping, -beta omega_max^2 (beta from the lowest "
          "mode grows with the net, omega_max^2 with 1/mesh^2). dopri5-rkc takes the damping "
          "out of the explicit step (kernels/damping.py); each step costs more (the damping's "
          "Runge-Kutta-Chebyshev stages), and its steps are then held by the threads' snaps: "
          "a thread going taut or slack inside a step kinks its nodes' force (Eq. 3 is "
          "tension-only), where the local error is O(h^2), and the snaps per simulated "
          "second grow with the number of threads (docs/notes.md).")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=2)


if __name__ == "__main__":
    main()
