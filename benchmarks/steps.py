"""What sets a run's steps, step by step: the step sizes, the state component with the largest
scaled error, and the runs of very short steps with the contact switches seen around them.

    python benchmarks/steps.py SCENARIO [--start S] [--until S] [--tiny S] [KEY=VALUE ...]

Drives the compiled stepper, pausing after every accepted step from ``--start`` to
``--until`` (pauses change nothing; the run has no stop but ``--start``, where a plain run
lands on every sample time, so it takes other steps than ``tethernet run``), and after
each reads the step, the error estimate of the step (``Stepper.err``, scaled nearly as the
step control scales it, ``atol + rtol max(|y|, |y_new|)``, with the state after the step for
the one before it; ``imex``'s ``y`` there still owes the damping's tail) and the contact
slots' state from the rates' last evaluation. It prints the steps' percentiles, which block of the state (node
positions, velocities, bristle deflections, energies) and which nodes held the largest scaled
error, and the runs of consecutive steps shorter than ``--tiny`` (until one reaches ten times
it): their number, the longest ones, and, over each run with two steps either side, which
contact switches happened: a contact begun or ended, a switch between sticking and slipping,
a tangential speed across the friction law's ``v_d`` (Eq. 24, where ``mu`` jumps from
``mu_s`` to ``mu_k``). ``KEY=VALUE`` are scenario overrides, as ``phases.py``'s. It showed
that runs of nanosecond steps where a node sticks at ``|v_t| = v_d`` hold about 9 % of
``imex``'s steps on the paper's capture (docs/notes.md).
"""

from __future__ import annotations

import argparse
import collections

import numpy as np

from phases import parse_overrides
from tethernet.drivers import buffers
from tethernet.kernels import layout
from tethernet.kernels.refs import reference
from tethernet.kernels.steppers import drive
from tethernet.model.scenario import load_scenario
from tethernet.model.system import assemble

SWITCHES = ("a contact begun or ended", "stick <-> slip", "|v_t| across v_d")


def _blocks(model) -> list[tuple[str, int, int, int]]:
    """The state's blocks: ``(name, start, end, components per node)``."""
    n, s = model.node_count, model.system.slots_per_node
    b, e = layout.bristle_offset.py_func(n), layout.energy_offset.py_func(n, s)
    return [("node position", 0, 3 * n, 3), ("node velocity", 3 * n, b, 3),
            ("bristle deflection", b, e, 3 * s), ("energy and bodies", e, len(model.y0), 0)]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("scenario")
    p.add_argument("--start", type=float, default=0.0, help="simulated s (default 0)")
    p.add_argument("--until", type=float, default=None, help="simulated s (default: duration)")
    p.add_argument("--tiny", type=float, default=1e-7, help="a very short step, s")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE")
    args = p.parse_intermixed_args(argv)
    model = assemble(load_scenario(args.scenario, parse_overrides(args.overrides)))
    end = model.scenario.duration if args.until is None else min(args.until,
                                                                  model.scenario.duration)
    if not 0.0 <= args.start < end:
        p.error(f"--start must be in [0, {end:g})")
    if args.tiny <= 0:
        p.error("--tiny must be > 0")
    method = model.scenario.integrator.method
    mem, work = buffers.new_memory_and_work(model)
    st = buffers.new_stepper(model)
    smp = buffers.new_samples(model, 1)
    y = model.y0.copy()
    switches = buffers.model_switches(model)
    implicit = drive.implicit_switch(drive.METHODS[method])
    stop, no_sample, index = np.zeros(1), np.zeros(1, dtype=bool), np.zeros(1, dtype=np.int64)
    refs = tuple(map(reference, (model.system, mem, work, st, smp)))

    def advance(until: float, steps: int | None = None) -> int:
        stop[0], index[0] = until, 0
        st.pause_at[0] = (st.counters[layout.ACCEPTED] + steps if steps
                          else np.iinfo(np.int64).max)
        while True:  # a full contact-event log returns early: empty it, go on
            status = drive.advance(False, stop, no_sample, index, y, *refs, *switches,
                                   implicit)
            mem.log_count[0] = 0
            if status != layout.LOG_FULL:
                return status

    drive.advance(True, stop, no_sample, index, y, *refs, *switches, implicit)
    if args.start > 0.0 and advance(args.start) < 0:
        raise SystemExit(f"integration failed before t = {args.start:g} s")

    v_d = model.system.velocity_threshold
    blocks = _blocks(model)
    rtol = st.settings.rtol

    def contacts():
        speed = np.linalg.norm(work.slot_vt, axis=1)
        return work.slot_delta > 0.0, work.slot_slip.copy(), speed > v_d

    steps, flags, times = [], [], []
    largest_block, largest_node = collections.Counter(), collections.Counter()
    rejected0 = st.counters[layout.REJECTED]
    before = contacts()
    status = layout.PAUSED
    while st.clock[layout.CLOCK_TIME] < end and status == layout.PAUSED:
        t = st.clock[layout.CLOCK_TIME]
        status = advance(end, 1)
        if status < 0:
            print(f"integration failed (status {status}) at t = "
                  f"{st.fail[layout.FAIL_TIME]:.9g} s")
            break
        steps.append(st.clock[layout.CLOCK_TIME] - t)
        times.append(t)
        now = contacts()
        both = now[0] & before[0]
        flags.append((bool(np.any(now[0] != before[0])),
                      bool(np.any((now[1] != before[1]) & both)),
                      bool(np.any((now[2] != before[2]) & both))))
        before = now
        scaled = np.abs(st.err) / (st.atol + rtol * np.maximum(np.abs(y), np.abs(st.y_new)))
        if np.any(scaled > 0.0):
            c = int(np.argmax(scaled))
            name, lo, _, per_node = next(b for b in blocks if b[1] <= c < b[2])
            largest_block[name] += 1
            if per_node:
                largest_node[(c - lo) // per_node] += 1
    h = np.array(steps)
    print(f"{args.scenario}, method {method}: {args.start:g}-{st.clock[layout.CLOCK_TIME]:g} s, "
          f"{len(h)} accepted steps, {st.counters[layout.REJECTED] - rejected0} rejected")
    if not len(h):
        return 1
    quantiles = (5, 10, 25, 50, 75, 90)
    print("steps (s) at " + ", ".join(f"{q} %: {np.percentile(h, q):.3g}" for q in quantiles))
    total = sum(largest_block.values())
    if total:
        print("the largest scaled error: " + ", ".join(
            f"{name} {100 * k / total:.0f} %" for name, k in largest_block.most_common()))
        print("  by node (0-based): " + ", ".join(
            f"{node} ({k})" for node, k in largest_node.most_common(8)))
    runs = []
    i = 0
    while i < len(h):
        if h[i] < args.tiny:
            j = i
            while j + 1 < len(h) and h[j + 1] < 10.0 * args.tiny:
                j += 1
            seen = [any(f[s] for f in flags[max(0, i - 2): j + 3]) for s in range(3)]
            runs.append((j - i + 1, times[i], times[j] + h[j], seen))
            i = j + 1
        else:
            i += 1
    short = int(np.sum(h < args.tiny))
    print(f"steps under {args.tiny:g} s: {short} ({100 * short / len(h):.1f} %), in "
          f"{len(runs)} runs of {sum(r[0] for r in runs)} steps (a run ends at a step of "
          f"{10 * args.tiny:g} s or more)")
    for count, t0, t1, seen in sorted(runs, key=lambda r: -r[0])[:5]:
        what = ", ".join(name for name, on in zip(SWITCHES, seen) if on) or "no switch seen"
        print(f"  {count} steps, {t0:.9f}-{t1:.9f} s: {what}")
    kinds = collections.Counter(
        " + ".join(name for name, on in zip(SWITCHES, r[3]) if on) or "no switch seen"
        for r in runs)
    for what, k in kinds.most_common():
        print(f"  runs with {what}: {k}")
    return 0 if status >= 0 else 1


if __name__ == "__main__":
    raise SystemExit(main())
