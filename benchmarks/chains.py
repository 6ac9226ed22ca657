"""What threads as chains of masses cost (docs/model.md §14.5): the paper's capture with every
thread in 1, 2, 3 and 4 segments, by integration method:

    python benchmarks/chains.py [--duration S] [--segments 1 2 3 4] [--methods dopri5 ...]

Prints, per run: accepted / rejected steps, right-hand sides, wall time (compilation
excluded), the first contact and the energy balance. Default: 2.5 s of the capture (through
the first impacts, 1.8 s), dopri5 and dopri5-rkc.
"""

import argparse
import tempfile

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
          f"{'rhs':>10s} {'wall s':>8s} {'contact s':>10s} {'energy':>9s}")
    for method in a.methods:
        for n in a.segments:
            with tempfile.TemporaryDirectory() as tmp:
                r = tethernet.run(a.scenario, {"duration": a.duration, "net.thread_segments": n,
                                               "integrator.method": method}, out=tmp)
                s = r.summary
                first = r.events["first_contact"]
                nodes = len(r.net["node_mass"])
            print(f"{method:12s} {n:2d} {nodes:6d} {s['steps_accepted']:9d} "
                  f"{s['steps_rejected']:9d} {s['rhs_evaluations']:10d} {s['wall_time_s']:8.2f} "
                  f"{first if first is not None else float('nan'):10.4f} "
                  f"{s['energy_balance_error']:9.2e}", flush=True)


if __name__ == "__main__":
    main()
