"""The driver of the compiled steppers (dopri5, dopri5-rkc, semi-implicit): compile or load
the method's kernels, then step in compiled code, back in Python at every pause to write,
report progress and heed signals."""

from __future__ import annotations

import contextlib
import logging
import math
import signal
import threading
import time
from pathlib import Path
from typing import Callable

import numpy as np

from ..kernels import CACHE, compiled_marker, layout
from ..kernels.memory import active_contact_count
from ..kernels.refs import reference
from ..kernels.steppers import drive as steppers
from ..model.scenario import load_scenario
from ..model.system import Model, assemble
from ..results import Results, ResultsWriter
from .compile_plan import available_workers, compile_planned, usable_plan, variant_name
from .buffers import (grow_log, model_switches, new_memory_and_work, new_samples, new_stepper,
                      new_writer, sample_rows, switches)
from .output import (RunInterrupted, close_run, failure_message, final_attrs, flush_samples,
                     marked_failed_if_interrupted, open_contacts)

log = logging.getLogger(__name__)

# the driver takes the compiled stepper back about this often (wall seconds), to write, report
# progress and heed signals; and writes the samples buffered so far at least this often
PAUSE_INTERVAL_S = 0.2
FLUSH_INTERVAL_S = 2.0


_compiled: dict[tuple, float] = {}


def compile_kernels(method: str = "dopri5", parallel: bool = False,
                    progress: Callable[[str], None] | None = None,
                    extended: bool = False, shaped: bool = False) -> float:
    """Compile (or load from the kernels' cache, ``kernels.CACHE``) the stepper of ``method``
    (serial, or on all cores; with the capture system's model beyond the paper's net where
    ``extended``, ``Scenario.is_extended``; with the other debris shapes' contact where
    ``shaped``, ``Scenario.has_shapes``) by running a tiny capture with it once.

    Returns the seconds spent; later calls for the same variant return 0. ``progress`` is
    called with a line of text when compiling starts (not when the cache has every kernel) and
    as each kernel is compiled.
    """
    switch = switches(method, parallel, extended, shaped)
    # the stepper switch too: imex has dopri5-rkc's switches and a stepper of its own
    key = (*switch, steppers.implicit_switch(steppers.METHODS[method]))
    if key in _compiled:
        return 0.0
    variant = variant_name(method, parallel, extended, shaped)
    marker = compiled_marker(variant)
    t0 = time.perf_counter()
    tiny = load_scenario({
        "name": "warm-up", "duration": 2e-3,
        "net": {"nodes_per_side": 2},
        "initial": {"corner_mass_velocity": [0.0, 0.0, -5.0], "center": [0.0, 0.0, 0.0]},
        "debris": [{"type": "cylinder", "center": [0.0, 0.0, -1.017], "radius": 1.0,
                    "height": 2.0}],
        "integrator": {"method": method},
        "output": {"interval": 1e-3}})
    if marker is not None and not marker.exists():
        _compile_on_cores(variant, progress)
    with _compile_progress(variant, progress):
        if drive(assemble(tiny), None, None, switch)[-1]:
            raise KeyboardInterrupt  # a signal while compiling: it stops the run to come
    _compiled[key] = time.perf_counter() - t0
    if marker is not None:
        with contextlib.suppress(OSError):
            marker.touch()
    return _compiled[key]


def _compile_on_cores(variant: str, progress: Callable[[str], None] | None) -> None:
    """Compile ``variant``'s kernels in worker processes by its plan (compile_plan.py), where
    the cache can be written, there is a plan for these versions and more than one core; any
    failure leaves the kernels to the serial pass that follows."""
    workers = available_workers()
    plan = usable_plan(variant) if workers and CACHE.path is not None else None
    if plan is None:
        return
    if progress is not None:
        progress(f"compiling the {variant} kernels once, in {workers} processes "
                 f"(cache: {CACHE.path})")
    try:
        with _terminate_as_interrupt():
            failed = compile_planned(plan, workers, str(Path(CACHE.path).parent), progress)
    except OSError as exc:
        log.warning("compiling in %d processes failed (%s); compiling here", workers, exc)
        return
    if failed:
        log.info("the %s plan is older than the kernels (%d signatures failed, the first: "
                 "%s); the serial pass compiles them", variant, len(failed), failed[0])


def compile_for(scenarios) -> float:
    """:func:`compile_kernels` for every method, serial or on all cores, that the runs of
    ``scenarios`` use (a campaign's parent fills the cache before its workers start)."""
    seen: dict[tuple, float] = {}
    for s in scenarios:
        key = (s.integrator.method, s.integrator.parallel, s.net.nodes_per_side,
               s.is_extended(), s.has_shapes())
        if key not in seen and s.integrator.method != "scipy":
            parallel = bool(s.integrator.parallel and assemble(s).system.parallel_threads)
            seen[key] = compile_kernels(s.integrator.method, parallel,
                                        extended=s.is_extended(), shaped=s.has_shapes())
    return sum(seen.values())



@contextlib.contextmanager
def _compile_progress(variant: str, progress: Callable[[str], None] | None):
    """Report numba's compilations of the kernels to ``progress`` while the block runs."""
    if progress is None:
        yield
        return
    from numba.core import event

    t0 = time.perf_counter()
    done = []
    where = CACHE.path or "not cached: " + CACHE.hint

    class Listener(event.Listener):
        def on_start(self, ev):
            if not done:
                progress(f"compiling the {variant} kernels once (cache: {where})")
            done.append(ev.data["dispatcher"].py_func.__name__)

        def on_end(self, ev):
            progress(f"  compiled {len(done)} kernels, {time.perf_counter() - t0:.0f} s "
                     f"({ev.data['dispatcher'].py_func.__name__})")

    with event.install_listener("numba:compile", Listener()):
        yield
    if done:
        progress(f"compiled {len(done)} kernels in {time.perf_counter() - t0:.1f} s")



@contextlib.contextmanager
def _terminate_as_interrupt():
    """SIGTERM raises KeyboardInterrupt while the block runs (as SIGINT does), so that the
    block's cleanup runs (the compile's workers stopped) and the run stops as on Ctrl-C."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum, frame):
        raise KeyboardInterrupt

    kept = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, kept)


@contextlib.contextmanager
def _signals_noted():
    """SIGINT and SIGTERM, while the block runs, only noted in the yielded list (the driver
    stops at its next pause); the previous handlers are restored after it. Outside the main
    thread (where no handler can be set) the list stays empty."""
    caught: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield caught
        return
    kept = {sig: signal.signal(sig, lambda signum, frame: caught.append(signum))
            for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield caught
    finally:
        for sig, handler in kept.items():
            signal.signal(sig, handler)



def drive(model: Model, writer: ResultsWriter | None, progress: Callable[[float], None] | None,
           switch: tuple | None = None):
    """Run the compiled stepper to the end, streaming samples and events to ``writer``.

    The stepper comes back every ``PAUSE_INTERVAL_S`` or so (``Stepper.pause_at``, a number of
    accepted steps set from the speed so far; where it pauses changes nothing it computes);
    then the progress is reported, the samples are written if ``FLUSH_INTERVAL_S`` has passed
    since they last were, and a SIGINT or SIGTERM stops the run. Returns ``(status, st, mem,
    y, wall, signum)``, ``signum`` the signal that stopped it, or 0."""
    fixed, split, parallel, extended, shaped = (switch if switch is not None
                                                else model_switches(model))
    implicit = steppers.implicit_switch(steppers.METHODS[model.scenario.integrator.method])
    mem, work = new_memory_and_work(model)
    st = new_stepper(model)
    smp = new_samples(model, sample_rows(model))
    y = model.y0.copy()
    stop_index = np.zeros(1, np.int64)
    t_wall = time.perf_counter()
    flushed = t_wall
    budget = 256
    signum = 0
    status = layout.PAUSED
    begin = True
    system_ref, work_ref, st_ref, smp_ref = map(reference, (model.system, work, st, smp))
    mem_ref = reference(mem)  # made again when the event log grows
    with _signals_noted() as caught:
        while status >= 0:
            st.pause_at[0] = st.counters[layout.ACCEPTED] + budget
            t_call = time.perf_counter()
            status = steppers.advance(begin, model.stop_time, model.stop_is_sample, stop_index,
                                      y, system_ref, mem_ref, work_ref, st_ref, smp_ref, fixed,
                                      split, parallel, extended, shaped, implicit)
            begin = False
            now = time.perf_counter()
            if status == layout.PAUSED:
                # aim the next pause at PAUSE_INTERVAL_S, changing the budget tenfold at most
                budget = int(min(max(budget * PAUSE_INTERVAL_S / max(now - t_call, 1e-6),
                                     budget / 10, 1), budget * 10))
            if status != layout.PAUSED or caught or now - flushed >= FLUSH_INTERVAL_S:
                flush_samples(model, writer, st, mem, smp, now - t_wall)
                flushed = now
            if status == layout.LOG_FULL and \
                    active_contact_count.py_func(model.system, mem) + 1 > len(mem.log_a):
                mem = grow_log(mem, 2 * len(mem.log_a))
                mem_ref = reference(mem)
            if progress is not None:
                progress(float(st.clock[layout.CLOCK_TIME]))
            if caught:
                signum = caught[0]
                break
            if status == layout.DONE:
                break
    if writer is not None:
        writer.append_events(open_contacts(model, mem))
    return status, st, mem, y, time.perf_counter() - t_wall, signum



def run_compiled(model: Model, path: Path, progress: Callable[[float], None] | None,
                 raise_on_failure: bool,
                 compile_progress: Callable[[str], None] | None) -> Results:
    """Run ``model`` with its compiled stepper into the results file ``path`` (see
    ``runner.run``)."""
    compile_s = compile_kernels(model.scenario.integrator.method,
                                bool(model.system.parallel_threads),
                                compile_progress, model.scenario.is_extended(),
                                model.scenario.has_shapes())
    writer = new_writer(model, path)
    writer.set_attrs(compile_time_s=compile_s)
    with marked_failed_if_interrupted(writer):
        status, st, mem, y, wall, signum = drive(model, writer, progress)
        failed = status < 0
        message = failure_message(status, st.fail, model) if failed else ""
        if not failed and not math.isnan(st.fail[layout.FAIL_TIME]):
            message = (failure_message(layout.TUNNELLING, st.fail, model)
                       + " (contact.tunnelling = warn)")
            log.warning(message)
        if signum:
            message = (f"interrupted at t = {st.clock[layout.CLOCK_TIME]:.9g} s by "
                       f"{signal.Signals(signum).name}")
        writer.set_attrs(**final_attrs(model, writer, st, mem, wall, failed, message))
        if signum:
            writer.set_attrs(status="interrupted")
    if signum:
        writer.close()
        raise RunInterrupted(f"{message}; results so far kept in {writer.path}", signum,
                             float(st.clock[layout.CLOCK_TIME]), writer.path)
    return close_run(writer, failed, message, raise_on_failure)



