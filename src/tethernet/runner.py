"""Run a scenario: build the model, drive the compiled stepper, write the results file."""

from __future__ import annotations

import contextlib
import logging
import math
import signal
import threading
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np

from .kernels import CACHE, compiled_marker, dopri
from .kernels.memory import PAIR_OVERFLOW, TUNNELLING, find_candidates
from .kernels.rhs import rhs
from .kernels.state import new_damping, new_memory, new_work
from .model.scenario import Scenario, load_scenario
from .model.net import highest_natural_frequency_bound
from .model.system import Model, assemble
from .precheck import check_resources, check_time_step
from .results import EVENT_DTYPE, Results, ResultsWriter, energy_total, recorded
from .rundir import claimed

log = logging.getLogger(__name__)


class IntegrationError(RuntimeError):
    """The integration failed; the results file keeps everything computed so far."""


class RunInterrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM stopped a run; the results file keeps everything up to ``time``."""

    def __init__(self, message: str, signum: int, time: float, path: Path | None):
        super().__init__(message)
        self.signum = signum
        self.time = time
        self.path = path


# the driver takes the compiled stepper back about this often (wall seconds), to write, report
# progress and heed signals; and writes the samples buffered so far at least this often
PAUSE_INTERVAL_S = 0.2
FLUSH_INTERVAL_S = 2.0


def pair_capacity(node_count: int) -> int:
    """Most node-node contacts at once."""
    return 6 * node_count + 64


def candidate_capacity(node_count: int) -> int:
    """Most self-contact candidate pairs."""
    return 32 * node_count + 256


def new_memory_and_work(model: Model, log_capacity: int | None = None):
    """The contact memory and the right-hand side's scratch for ``model``; the contact-event
    log holds ``log_capacity`` rows (default ``output.event_log_capacity``)."""
    n = model.node_count
    slots = model.system.slots_per_node
    if log_capacity is None:
        log_capacity = model.scenario.output.event_log_capacity
    return (new_memory(n, slots, pair_capacity(n), log_capacity, candidate_capacity(n)),
            new_work(n, model.net.thread_count, slots, pair_capacity(n)))


def time_step(model: Model) -> float:
    """The semi-implicit method's fixed step (s): ``integrator.time_step``, or ``1 /
    omega_max``, half the symplectic Euler bound ``2 / omega_max`` of the undamped threads (inf
    without threads: the contacts and the stop times alone set the steps); 0 for the adaptive
    methods."""
    s = model.scenario.integrator
    if s.method != "semi-implicit":
        return 0.0
    if s.time_step is not None:
        return float(s.time_step)
    omega = highest_natural_frequency_bound(model.net)
    return 1.0 / omega if omega > 0.0 else math.inf


def new_stepper(model: Model) -> dopri.Stepper:
    s = model.scenario.integrator
    n = len(model.y0)
    h = time_step(model)
    settings = np.array([s.rtol, s.max_step, s.min_step, s.max_displacement_fraction,
                         dopri.NORM_MAX if s.norm == "max" else dopri.NORM_RMS, h,
                         s.contact_resolution])
    # the damping sub-flow's scratch (dopri5-rkc, semi-implicit), empty for the others
    split = model.system.damping_split
    damp = new_damping(*((model.system.node_mass, model.net.thread_count,
                          len(model.system.thread_class)) if split else ((), 0, 0)))
    base = n if model.scenario.integrator.method == "dopri5-rkc" else 0
    clock = np.array([0.0, h, 0.0])
    return dopri.Stepper(np.zeros((7, n)), np.zeros(n), np.zeros(n), np.zeros(n),
                         model.atol.copy(),
                         settings, clock, np.zeros(7, np.int64),
                         np.full(1, np.iinfo(np.int64).max), np.full(4, np.nan),
                         np.zeros(model.net.thread_count, np.int8), np.zeros(base), damp)


def switches(method: str, parallel: bool) -> tuple:
    """The compiled stepper's compile-time switches ``(fixed, split, parallel)`` of a method
    (kernels/dopri.py): each True, or None where the method does not use it. For ``parallel``
    it starts numba's thread pool, which numba starts when it compiles a parallel loop but not
    when it loads one from the cache (the loop then crashed)."""
    if parallel:
        import numba

        numba.get_num_threads()
    on = lambda flag: True if flag else None  # noqa: E731
    return (on(method == "semi-implicit"), on(method in ("dopri5-rkc", "semi-implicit")),
            on(parallel))


def model_switches(model: Model) -> tuple:
    return switches(model.scenario.integrator.method, bool(model.system.parallel_threads))


def new_samples(model: Model, rows: int) -> dopri.Samples:
    n = model.node_count
    p = model.net.thread_count
    # the peak-hold of the thread force costs a pass over the threads per accepted step: it is
    # kept (and its buffer has columns) only where output.record asks for it
    peak = n if recorded(model.scenario, "node_thread_force_peak") else 0
    return dopri.Samples(
        np.zeros(1, np.int64), np.zeros(rows), np.zeros((rows, n, 3)), np.zeros((rows, n, 3)),
        np.zeros((rows, p)), np.zeros((rows, n)), np.zeros((rows, peak)), np.zeros((rows, n, 3)),
        np.zeros((rows, n), np.int8), np.zeros((rows, n)), np.zeros((rows, n, 3)),
        np.zeros((rows, n, 3)), np.zeros((rows, 7)), np.zeros((rows, 3)),
        np.zeros((rows, 2), np.int64))


def sample_rows(model: Model) -> int:
    """Rows of the sample buffer: ``output.chunk_samples``, or (0) about 16 MB of samples."""
    rows = model.scenario.output.chunk_samples
    if rows == 0:
        row_bytes = sum(a.nbytes for a in new_samples(model, 1)[1:])
        rows = int(min(1024, max(1, (16 << 20) // row_bytes)))
    return rows


def new_writer(model: Model, path: Path) -> ResultsWriter:
    """Open the results file of ``model`` with its constants and sample datasets."""
    net = model.net
    return ResultsWriter(path, model.scenario, {
        "node_mass": (net.node_mass, "kg"), "node_radius": (net.node_radius, "m"),
        "thread_i": (net.thread_i + 1, "node number"),
        "thread_j": (net.thread_j + 1, "node number"),
        "thread_rest_length": (net.thread_rest_length, "m"),
        "thread_stiffness": (net.thread_stiffness, "N/m"),
        "beta": (np.array(model.system.beta), "s"),
        "nodes_per_side": (np.array(net.nodes_per_side), "1")},
        sample_shapes(new_samples(model, 1)), sample_rows(model))


def sample_shapes(smp: dopri.Samples):
    return {name: (getattr(smp, name).shape[1:], getattr(smp, name).dtype)
            for name in smp._fields if name != "count"}


_compiled: dict[tuple, float] = {}


def compile_kernels(method: str = "dopri5", parallel: bool = False,
                    progress: Callable[[str], None] | None = None) -> float:
    """Compile (or load from the kernels' cache, ``kernels.CACHE``) the stepper of ``method``
    (serial, or on all cores) by running a tiny capture with it once.

    Returns the seconds spent; later calls for the same variant return 0. ``progress`` is
    called with a line of text when compiling starts (not when the cache has every kernel) and
    as each kernel is compiled.
    """
    key = switches(method, parallel)
    if key in _compiled:
        return 0.0
    marker = compiled_marker(variant_name(method, parallel))
    t0 = time.perf_counter()
    tiny = load_scenario({
        "name": "warm-up", "duration": 2e-3,
        "net": {"nodes_per_side": 2},
        "initial": {"corner_mass_velocity": [0.0, 0.0, -5.0], "center": [0.0, 0.0, 0.0]},
        "debris": [{"type": "cylinder", "center": [0.0, 0.0, -1.017], "radius": 1.0,
                    "height": 2.0}],
        "integrator": {"method": method},
        "output": {"interval": 1e-3}})
    with _compile_progress(variant_name(method, parallel), progress):
        if _drive(assemble(tiny), None, None, key)[-1]:
            raise KeyboardInterrupt  # a signal while compiling: it stops the run to come
    _compiled[key] = time.perf_counter() - t0
    if marker is not None:
        with contextlib.suppress(OSError):
            marker.touch()
    return _compiled[key]


def compile_for(scenarios) -> float:
    """:func:`compile_kernels` for every method, serial or on all cores, that the runs of
    ``scenarios`` use (a campaign's parent fills the cache before its workers start)."""
    seen: dict[tuple, float] = {}
    for s in scenarios:
        key = (s.integrator.method, s.integrator.parallel, s.net.nodes_per_side)
        if key not in seen and s.integrator.method != "scipy":
            parallel = bool(s.integrator.parallel and assemble(s).system.parallel_threads)
            seen[key] = compile_kernels(s.integrator.method, parallel)
    return sum(seen.values())


def variant_name(method: str, parallel: bool) -> str:
    return f"{method}{'-parallel' if parallel else ''}"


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


def _event_rows(mem, start: int, stop: int) -> np.ndarray:
    rows = np.zeros(stop - start, EVENT_DTYPE)
    for name, src in (("body_a", mem.log_a), ("body_b", mem.log_b),
                      ("debris", mem.log_debris), ("onset_s", mem.log_onset),
                      ("end_s", mem.log_end), ("v0", mem.log_v0),
                      ("restitution", mem.log_restitution),
                      ("exit_speed_ratio", mem.log_exit_ratio),
                      ("peak_normal_force", mem.log_peak_force),
                      ("peak_time_s", mem.log_peak_time)):
        rows[name] = src[start:stop]
    return rows


def _open_contacts(model: Model, mem) -> np.ndarray:
    """Log rows of the contacts still active at the end (end_s = nan)."""
    sys = model.system
    rows = []
    s_count = sys.slots_per_node
    for k in np.flatnonzero(mem.slot_active):
        i, local = divmod(int(k), s_count)
        d = int(np.searchsorted(sys.debris_slot_offset, local, side="right") - 1)
        v0 = mem.slot_v0[k]
        rows.append((i + 1, -mem.slot_face[k], d, mem.slot_onset[k], math.nan, v0,
                     1.0 - sys.slot_alpha[i, d] * v0, math.nan, mem.slot_peak_force[k],
                     mem.slot_peak_time[k]))
    n = sys.node_count
    for q in range(int(mem.pair_count[0])):
        i, j = divmod(int(mem.pair_key[q]), n)
        v0 = mem.pair_v0[q]
        alpha = sys.pair_alpha[sys.node_material[i], sys.node_material[j]]
        rows.append((i + 1, j + 1, -1, mem.pair_onset[q], math.nan, v0, 1.0 - alpha * v0,
                     math.nan, mem.pair_peak_force[q], mem.pair_peak_time[q]))
    return np.array(rows, dtype=EVENT_DTYPE)


def _failure_message(status: int, fail: np.ndarray, model: Model) -> str:
    t = fail[0]
    if status == dopri.STEP_COLLAPSE:
        where = f"node {int(fail[1]) + 1}" if fail[1] >= 0 else "contact/energy state"
        return (f"step size collapsed to {fail[3]:.3g} s at t = {t:.9g} s; largest error at "
                f"{where}")
    if status == dopri.NOT_FINITE:
        where = f"node {int(fail[1]) + 1}" if fail[1] >= 0 else "contact/energy state"
        message = f"state became NaN/inf at t = {t:.9g} s (first at {where})"
        if model.scenario.integrator.method == "semi-implicit":
            message += (f"; the fixed step ({fail[3]:.3g} s) may be beyond the stability bound:"
                        " lower integrator.time_step or integrator.contact_resolution")
        return message
    if status == TUNNELLING:
        other = f" against node {int(fail[2]) + 1}" if fail[2] >= 0 else " into the debris"
        return (f"tunnelling at t = {t:.9g} s: node {int(fail[1]) + 1} penetrated {fail[3]:.3g} "
                f"m{other}, deeper than its radius")
    if status == PAIR_OVERFLOW:
        return (f"{int(fail[1])} simultaneous node-node contacts at t = {t:.9g} s exceed the "
                f"capacity {int(fail[2])}")
    return f"integration failed with status {status} at t = {t:.9g} s"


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


def flush_samples(model: Model, writer: ResultsWriter | None, st, mem, smp,
                  wall: float) -> None:
    """Write the buffered samples and contact events, and the summary so far, and empty the
    buffers (the thread-force peak held for the next sample moves to the buffer's first
    row)."""
    count = int(smp.count[0])
    if writer is not None:
        if count:
            writer.append_samples({k: getattr(smp, k) for k in smp._fields if k != "count"},
                                  count)
        writer.append_events(_event_rows(mem, 0, int(mem.log_count[0])))
        writer.set_attrs(**summary_attrs(model, st, mem, wall))
    mem.log_count[0] = 0
    smp.count[0] = 0
    if smp.node_thread_force_peak.shape[1]:
        smp.node_thread_force_peak[0, :] = (smp.node_thread_force_peak[count, :]
                                            if count < smp.time.shape[0] else 0.0)


def _drive(model: Model, writer: ResultsWriter | None, progress: Callable[[float], None] | None,
           switch: tuple | None = None):
    """Run the compiled stepper to the end, streaming samples and events to ``writer``.

    The stepper comes back every ``PAUSE_INTERVAL_S`` or so (``Stepper.pause_at``, a number of
    accepted steps set from the speed so far; where it pauses changes nothing it computes);
    then the progress is reported, the samples are written if ``FLUSH_INTERVAL_S`` has passed
    since they last were, and a SIGINT or SIGTERM stops the run. Returns ``(status, st, mem,
    y, wall, signum)``, ``signum`` the signal that stopped it, or 0."""
    fixed, split, parallel = switch if switch is not None else model_switches(model)
    mem, work = new_memory_and_work(model)
    st = new_stepper(model)
    smp = new_samples(model, sample_rows(model))
    y = model.y0.copy()
    stop_index = np.zeros(1, np.int64)
    status = dopri.start(y, model.system, mem, work, st, fixed, parallel)
    t_wall = time.perf_counter()
    flushed = t_wall
    budget = 256
    signum = 0
    with _signals_noted() as caught:
        while status >= 0:
            st.pause_at[0] = st.counters[dopri.ACCEPTED] + budget
            t_call = time.perf_counter()
            status = dopri.advance(model.stop_time, model.stop_is_sample, stop_index, y,
                                   model.system, mem, work, st, smp, fixed, split, parallel)
            now = time.perf_counter()
            if status == dopri.PAUSED:
                # aim the next pause at PAUSE_INTERVAL_S, changing the budget tenfold at most
                budget = int(min(max(budget * PAUSE_INTERVAL_S / max(now - t_call, 1e-6),
                                     budget / 10, 1), budget * 10))
            if status != dopri.PAUSED or caught or now - flushed >= FLUSH_INTERVAL_S:
                flush_samples(model, writer, st, mem, smp, now - t_wall)
                flushed = now
            if status == dopri.LOG_FULL and \
                    dopri.active_contact_count(model.system, mem) + 1 > len(mem.log_a):
                mem = grow_log(mem, 2 * len(mem.log_a))
            if progress is not None:
                progress(float(st.clock[0]))
            if caught:
                signum = caught[0]
                break
            if status == dopri.DONE:
                break
    if writer is not None:
        writer.append_events(_open_contacts(model, mem))
    return status, st, mem, y, time.perf_counter() - t_wall, signum


def grow_log(mem, rows: int):
    """``mem`` with a contact-event log of ``rows`` rows (empty: the driver flushes it before),
    so that no ``output.event_log_capacity`` stalls a run with more contacts in progress than
    the log has rows (the stepper keeps one free per contact in progress)."""
    log = {name: np.zeros(rows, getattr(mem, name).dtype)
           for name in mem._fields if name.startswith("log_") and name != "log_count"}
    return mem._replace(**log)


def summary_attrs(model: Model, st, mem, wall: float) -> dict[str, Any]:
    return {"simulated_time_s": float(st.clock[0]), "wall_time_s": wall,
            "steps_accepted": int(st.counters[dopri.ACCEPTED]),
            "steps_rejected": int(st.counters[dopri.REJECTED]),
            "rhs_evaluations": int(st.counters[dopri.RHS_EVALUATIONS]),
            "onset_retries": int(st.counters[dopri.ONSET_RETRIES]),
            "damping_evaluations": int(st.counters[dopri.DAMPING_EVALUATIONS]),
            "thread_snaps": int(st.counters[dopri.THREAD_SNAPS]),
            # the semi-implicit method's fixed step (before the contacts cut it); nan otherwise
            "time_step_s": float(st.settings[5]) if st.settings[5] > 0.0 else math.nan,
            "event_first_contact": float(mem.events[0]), "event_closure": float(mem.events[1]),
            "event_reopen": float(mem.events[2]),
            "max_simultaneous_contacts": int(mem.stats[1]), "contact_count": int(mem.stats[0])}


def energy_balance_error(energy: np.ndarray) -> float:
    """``max |E_kin + E_el + E_diss - W_ext - W_reset - E0| / scale`` over the samples (see
    :func:`results.energy_total`), with ``E0`` the initial total and
    ``scale = max(|E0|, max |W_ext|, max E_kin)`` (so a run that starts at rest under gravity
    is measured against the energy it gains)."""
    total = energy_total(energy)
    e0 = total[0]
    scale = max(abs(e0), float(np.max(np.abs(energy[:, 5]))), float(np.max(energy[:, 0])))
    if scale == 0.0:
        return 0.0
    return float(np.max(np.abs(total - e0)) / scale)


def momentum_drift(model: Model, momentum: np.ndarray, velocity0: np.ndarray,
                   first_contact: float) -> float | None:
    """Max relative change of total linear momentum, or None where an external force acts
    (gravity, applied forces, or any node-debris contact)."""
    s = model.scenario
    if any(g != 0.0 for g in s.environment.gravity) or s.applied_forces or \
            not math.isnan(first_contact):
        return None
    p0 = momentum[0]
    scale = max(float(np.linalg.norm(p0)),
                float(np.sum(model.net.node_mass * np.linalg.norm(velocity0, axis=1))), 1e-300)
    return float(np.max(np.linalg.norm(momentum - p0, axis=1)) / scale)


def run(scenario: str | Path | Scenario | dict, overrides: dict[str, Any] | None = None,
        out: str | Path = "runs/out", progress: Callable[[float], None] | None = None,
        raise_on_failure: bool = True, force: bool = False,
        compile_progress: Callable[[str], None] | None = None) -> Results:
    """Run a scenario and write ``out/results.h5``.

    Before any work, the run is checked against the machine (memory, disk: see
    :mod:`tethernet.precheck`) and ``out`` is claimed for it (see :mod:`tethernet.rundir`).

    Parameters
    ----------
    scenario
        A built-in name (``tethernet scenarios``), a TOML path, a dict or a Scenario.
    overrides
        Dotted keys, e.g. ``{"net.nodes_per_side": 11, "contact.normal": "lee_wang"}``.
    out
        Output folder.
    progress
        Called with the simulated time, about every ``PAUSE_INTERVAL_S`` of wall time.
    raise_on_failure
        Raise :class:`IntegrationError` when the integration fails (the file is kept,
        marked ``failed``); otherwise return the partial results.
    force
        Replace a run already in ``out`` (its results, figures and animation); without it
        such a folder raises :class:`tethernet.rundir.RunFolderError`.
    compile_progress
        Called with a line of text where the kernels compile (:func:`compile_kernels`).

    Raises
    ------
    ScenarioError
        A bad setting, or a run beyond the machine's memory or disk.
    RunFolderError
        ``out`` is not a writable folder, is in use by another run, or holds a run.
    NoSpaceError
        The disk filled during the run (the file is kept up to its last chunk).
    RunInterrupted
        SIGINT or SIGTERM stopped the run, within about ``PAUSE_INTERVAL_S``: the samples so
        far are written and the file is marked ``interrupted``.
    """
    s = load_scenario(scenario, overrides)
    check_resources(s, Path(out))
    return run_model(assemble(s), Path(out), progress, raise_on_failure, force,
                     compile_progress)


def run_model(model: Model, out: Path, progress: Callable[[float], None] | None = None,
              raise_on_failure: bool = True, force: bool = False,
              compile_progress: Callable[[str], None] | None = None) -> Results:
    """Run an assembled model into ``out/results.h5`` (see :func:`run`)."""
    check_time_step(model.scenario, model.net)
    with claimed(Path(out), force) as folder:
        return _run_claimed(model, folder / "results.h5", progress, raise_on_failure,
                            compile_progress)


def _run_claimed(model: Model, path: Path, progress: Callable[[float], None] | None,
                 raise_on_failure: bool,
                 compile_progress: Callable[[str], None] | None) -> Results:
    if model.scenario.integrator.method == "scipy":
        from .reference import run_scipy

        return run_scipy(model, path, progress, raise_on_failure)
    compile_s = compile_kernels(model.scenario.integrator.method,
                                bool(model.system.parallel_threads),
                                compile_progress)
    writer = new_writer(model, path)
    writer.set_attrs(compile_time_s=compile_s)
    with marked_failed_if_interrupted(writer):
        status, st, mem, y, wall, signum = _drive(model, writer, progress)
        failed = status < 0
        message = _failure_message(status, st.fail, model) if failed else ""
        if not failed and not math.isnan(st.fail[0]):
            message = _failure_message(TUNNELLING, st.fail, model) + " (contact.tunnelling = warn)"
            log.warning(message)
        if signum:
            message = (f"interrupted at t = {st.clock[0]:.9g} s by "
                       f"{signal.Signals(signum).name}")
        writer.set_attrs(**final_attrs(model, writer, st, mem, wall, failed, message))
        if signum:
            writer.set_attrs(status="interrupted")
    if signum:
        writer.close()
        raise RunInterrupted(f"{message}; results so far kept in {writer.path}", signum,
                             float(st.clock[0]), writer.path)
    return close_run(writer, failed, message, raise_on_failure)


@contextlib.contextmanager
def marked_failed_if_interrupted(writer: ResultsWriter):
    """Mark the results file failed (keeping what it holds) if anything interrupts the run."""
    try:
        yield
    except BaseException as exc:
        if writer.is_open:  # a full disk has closed it already, marked failed
            writer.set_attrs(status="failed", message=f"interrupted: {exc!r}")
            writer.close()
        raise


def close_run(writer: ResultsWriter, failed: bool, message: str,
              raise_on_failure: bool) -> Results:
    """Close a finished run's file; raise :class:`IntegrationError` if it failed and asked."""
    writer.close()
    if failed and raise_on_failure:
        raise IntegrationError(f"{message} (results so far kept in {writer.path})")
    return Results(writer.path)


def final_attrs(model: Model, writer: ResultsWriter, st, mem, wall: float, failed: bool,
                message: str) -> dict[str, Any]:
    """The summary of a finished (or failed) run, from the samples already written: the
    counters, the energy balance, the momentum drift, the status and its message."""
    energy = writer.file["samples"]["energy"][()]
    momentum = writer.file["samples"]["momentum"][()]
    n = model.node_count
    attrs = summary_attrs(model, st, mem, wall)
    attrs["energy_balance_error"] = energy_balance_error(energy) if len(energy) else math.nan
    attrs["momentum_drift"] = (momentum_drift(model, momentum,
                                              model.y0[3 * n: 6 * n].reshape(-1, 3),
                                              mem.events[0])
                               if len(momentum) else None)
    attrs["status"] = "failed" if failed else "complete"
    attrs["message"] = message
    return attrs


def evaluate_rhs(model: Model, t: float, y: np.ndarray) -> np.ndarray:
    """``f(t, y)`` with empty contact memory (for tests and the scipy reference)."""
    mem, work = new_memory_and_work(model, 16)
    dydt = np.zeros_like(y)
    if model.system.self_contact and not find_candidates(y, model.system, mem, work):
        raise IntegrationError(f"more than {len(mem.candidate_i)} self-contact candidate pairs")
    rhs(t, y, dydt, model.system, mem, work, model_switches(model)[2])
    return dydt
