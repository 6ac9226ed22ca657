"""What threads as chains of masses cost (docs/model.md §14.5): the paper's capture with every
thread in 1, 2, 3 and 4 segments, by integration method:

    python benchmarks/chains.py [--duration S] [--segments 1 2 3 4] [--methods dopri5 ...]

Prints, per run: accepted / rejected steps, right-hand sides, wall time (compilation
excluded), the first contact, the energy balance and, for every method after the first, the
largest distance of a node at the end from where the first method's run put it (the first
method is the reference; give ``dopri5`` first). ``METHOD@TOL`` runs a method at ``rtol =
atol = TOL`` (``dopri5@1e-7``: the reference's own spread). Default: 2.5 s of the capture
(through the first impacts, 1.8 s), dopri5 and dopri5-rkc.
"""

import argparse
import tempfile

import numpy as np

import tethernet


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--duration", type=float, default=2.5)
    p.add_argument("--segments", type=int, nargs="+", default=[1, 2, 3, 4])
    p.add_argument("--methods", nargs="+", default=["dopri5", "dopri5-rkc"])
    p.add_argument("--scenario", default="capture")
    a = p.parse_args(argv)
    print(f"{a.scenario}, {a.duration} s")
    print(f"{'method':12s} {'n':>2s} {'nodes':>6s} {'accepted':>9s} {'rejected':>9s} "
          f"{'rhs':>10s} {'wall s':>8s} {'contact s':>10s} {'energy':>9s} {'max dx m':>9s}")
    reference = {}
    for method in a.methods:
        for n in a.segments:
            name, _, tol = method.partition("@")
            overrides = {"duration": a.duration, "net.thread_segments": n,
                         "integrator.method": name}
            if tol:
                overrides.update({"integrator.dopri5.rtol": float(tol),
                                  "integrator.dopri5.atol": float(tol)})
            with tempfile.TemporaryDirectory() as tmp:
                r = tethernet.run(a.scenario, overrides, out=tmp)
                s = r.summary
                first = r.events["first_contact"]
                nodes = len(r.net["node_mass"])
                final = r.node_position[-1]
            dx = (np.linalg.norm(final - reference[n], axis=1).max() if n in reference
                  else float("nan"))
            reference.setdefault(n, final)
            print(f"{method:12s} {n:2d} {nodes:6d} {s['steps_accepted']:9d} "
                  f"{s['steps_rejected']:9d} {s['rhs_evaluations']:10d} {s['wall_time_s']:8.2f} "
                  f"{first if first is not None else float('nan'):10.4f} "
                  f"{s['energy_balance_error']:9.2e} {dx:9.2e}", flush=True)


if __name__ == "__main__":
    main()
