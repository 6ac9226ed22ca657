"""Where a run's steps go in simulated time: steps, rejections, thread snaps and contacts per
interval.

    python benchmarks/phases.py SCENARIO [--interval S] [--until S] [KEY=VALUE ...]

Drives the compiled stepper interval by interval and prints, for each, the accepted and
rejected steps and the thread snaps per simulated second, the contact onsets redone, the
contacts begun so far and the wall time. ``KEY=VALUE`` are scenario overrides, the value read
as JSON where it parses (``contact.friction='"none"'``, ``integrator.bristle_atol=1e-11``).
It shows, for example, that the 21 x 21 capture spends most of its steps after the first
contact, and that friction is what makes them (docs/notes.md, "Cost of large nets").
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from tethernet.drivers import buffers
from tethernet.kernels import layout
from tethernet.kernels.memory import active_contact_count
from tethernet.kernels.refs import reference
from tethernet.kernels.steppers import drive
from tethernet.model.scenario import load_scenario
from tethernet.model.system import assemble


def parse_overrides(pairs: list[str]) -> dict:
    out = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep:
            raise SystemExit(f"override {pair!r}: expected KEY=VALUE")
        try:
            out[key] = json.loads(value)
        except ValueError:
            out[key] = value
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("scenario")
    p.add_argument("--interval", type=float, default=0.25, help="simulated s per row")
    p.add_argument("--until", type=float, default=None, help="stop here (default: duration)")
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE")
    args = p.parse_intermixed_args(argv)
    if args.interval <= 0:
        p.error("--interval must be > 0")
    model = assemble(load_scenario(args.scenario, parse_overrides(args.overrides)))
    end = model.scenario.duration if args.until is None else min(args.until,
                                                                  model.scenario.duration)
    n = model.node_count
    mem, work = buffers.new_memory_and_work(model)
    st = buffers.new_stepper(model)
    smp = buffers.new_samples(model, 1)
    y = model.y0.copy()
    fixed, split, parallel, extended, shaped = buffers.model_switches(model)
    stop, no_sample, index = np.zeros(1), np.zeros(1, dtype=bool), np.zeros(1, dtype=np.int64)
    refs = tuple(map(reference, (model.system, mem, work, st, smp)))
    implicit = drive.implicit_switch(drive.METHODS[model.scenario.integrator.method])
    status = drive.advance(True, stop, no_sample, index, y, *refs, fixed, split,
                           parallel, extended, shaped, implicit)  # starts at t = 0: the rates, the contacts
    print(f"{args.scenario}: {n} nodes, {model.net.thread_count} threads, "
          f"method {model.scenario.integrator.method}")
    print(f"{'t (s)':>7} {'accepted/s':>11} {'rejected/s':>11} {'snaps/s':>9} "
          f"{'onset redos':>11} {'contacts':>9} {'wall (s)':>9}")
    t = 0.0
    before = st.counters.copy()
    contacts = 0
    wall0 = time.perf_counter()
    while status >= 0 and t < end - 1e-12:
        t = min(end, t + args.interval)
        stop[0], index[0] = t, 0
        while True:  # a full contact-event log returns early: count it, empty it, go on
            status = drive.advance(False, stop, no_sample, index, y, *refs, fixed, split,
                                   parallel, extended, shaped, implicit)
            contacts += int(mem.log_count[0])  # contacts that ended
            mem.log_count[0] = 0
            if status != layout.LOG_FULL:
                break
        d = st.counters - before
        before = st.counters.copy()
        dt = args.interval
        print(f"{t:7.2f} {d[layout.ACCEPTED] / dt:11.0f} {d[layout.REJECTED] / dt:11.0f} "
              f"{d[layout.THREAD_SNAPS] / dt:9.0f} {d[layout.ONSET_RETRIES]:11d} "
              f"{contacts + int(active_contact_count.py_func(model.system, mem)):9d} "
              f"{time.perf_counter() - wall0:9.1f}", flush=True)
    if status < 0:
        print(f"integration failed (status {status}) at t = {st.fail[layout.FAIL_TIME]:.6g} s")
        return 1
    c = st.counters
    print(f"total: {c[layout.ACCEPTED]} accepted, {c[layout.REJECTED]} rejected, "
          f"{c[layout.RHS_EVALUATIONS]} right-hand sides, {c[layout.THREAD_SNAPS]} snaps")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
