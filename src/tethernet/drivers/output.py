"""What a run writes and says: the results file's writer and the samples and contact events
flushed into it, the summary attributes (counters, events, energy balance, momentum drift),
the failure messages, and the errors a run raises."""

from __future__ import annotations

import contextlib
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..kernels import layout
from ..kernels.lines import TRIGGERS
from ..model.clearance import overlap_notes
from ..model.rigid import mass_of
from ..model.system import Model
from ..results import EVENT_DTYPE, Results, ResultsWriter, energy_total


class IntegrationError(RuntimeError):
    """The integration failed; the results file keeps everything computed so far."""


class RunInterrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM stopped a run; the results file keeps everything up to ``time``."""

    def __init__(self, message: str, signum: int, time: float, path: Path | None):
        super().__init__(message)
        self.signum = signum
        self.time = time
        self.path = path


def event_rows(mem, start: int, stop: int) -> np.ndarray:
    rows = np.zeros(stop - start, EVENT_DTYPE)
    for name, src in (("body_a", mem.log_a), ("body_b", mem.log_b),
                      ("debris", mem.log_debris), ("onset_s", mem.log_onset),
                      ("end_s", mem.log_end), ("v0", mem.log_v0),
                      ("restitution", mem.log_restitution),
                      ("exit_speed_ratio", mem.log_exit_ratio),
                      ("peak_normal_force", mem.log_peak_force),
                      ("peak_time_s", mem.log_peak_time), ("point_x", mem.log_point[:, 0]),
                      ("point_y", mem.log_point[:, 1]), ("point_z", mem.log_point[:, 2])):
        rows[name] = src[start:stop]
    return rows


def open_contacts(model: Model, mem) -> np.ndarray:
    """Log rows of the contacts still active at the end (end_s = nan)."""
    system = model.system
    rows = []
    s_count = system.slots_per_node
    for k in np.flatnonzero(mem.slot_active):
        i, local = divmod(int(k), s_count)
        d = int(np.searchsorted(system.debris_slot_offset, local, side="right") - 1)
        v0 = mem.slot_v0[k]
        rows.append((i + 1, -mem.slot_face[k], d, mem.slot_onset[k], math.nan, v0,
                     1.0 - system.slot_alpha[i, d] * v0, math.nan, mem.slot_peak_force[k],
                     mem.slot_peak_time[k], *mem.slot_point[k]))
    n = system.node_count
    for q in range(int(mem.pair_count[0])):
        i, j = divmod(int(mem.pair_key[q]), n)
        v0 = mem.pair_v0[q]
        alpha = system.pair_alpha[system.node_material[i], system.node_material[j]]
        rows.append((i + 1, j + 1, -1, mem.pair_onset[q], math.nan, v0, 1.0 - alpha * v0,
                     math.nan, mem.pair_peak_force[q], mem.pair_peak_time[q], math.nan,
                     math.nan, math.nan))
    return np.array(rows, dtype=EVENT_DTYPE)


def failure_message(status: int, fail: np.ndarray, model: Model) -> str:
    t = fail[layout.FAIL_TIME]
    where_i, other_i, value = (fail[layout.FAIL_WHERE], fail[layout.FAIL_OTHER],
                               fail[layout.FAIL_VALUE])
    if status == layout.STEP_COLLAPSE:
        where = f"node {int(where_i) + 1}" if where_i >= 0 else "contact/energy state"
        return (f"step size collapsed to {value:.3g} s at t = {t:.9g} s; largest error at "
                f"{where}")
    if status == layout.NOT_FINITE:
        where = f"node {int(where_i) + 1}" if where_i >= 0 else "contact/energy state"
        message = f"state became NaN/inf at t = {t:.9g} s (first at {where})"
        if model.scenario.integrator.method == "semi-implicit":
            message += (f"; the fixed step ({value:.3g} s) may be beyond the stability bound:"
                        " lower integrator.semi_implicit.time_step or contact_resolution")
        return message
    if status == layout.TUNNELLING:
        other = f" against node {int(other_i) + 1}" if other_i >= 0 else " into the debris"
        return (f"tunnelling at t = {t:.9g} s: node {int(where_i) + 1} penetrated {value:.3g} "
                f"m{other}, deeper than its radius")
    if status == layout.PAIR_OVERFLOW:
        return (f"{int(where_i)} simultaneous node-node contacts at t = {t:.9g} s exceed the "
                f"capacity {int(other_i)}")
    return f"integration failed with status {status} at t = {t:.9g} s"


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
        writer.append_events(event_rows(mem, 0, int(mem.log_count[0])))
        writer.set_attrs(**summary_attrs(model, st, mem, wall))
    mem.log_count[0] = 0
    smp.count[0] = 0
    if smp.node_thread_force_peak.shape[1]:
        smp.node_thread_force_peak[0, :] = (smp.node_thread_force_peak[count, :]
                                            if count < smp.time.shape[0] else 0.0)


def summary_attrs(model: Model, st, mem, wall: float) -> dict[str, Any]:
    return {"simulated_time_s": float(st.clock[layout.CLOCK_TIME]), "wall_time_s": wall,
            "steps_accepted": int(st.counters[layout.ACCEPTED]),
            "steps_rejected": int(st.counters[layout.REJECTED]),
            "rhs_evaluations": int(st.counters[layout.RHS_EVALUATIONS]),
            "onset_retries": int(st.counters[layout.ONSET_RETRIES]),
            "damping_evaluations": int(st.counters[layout.DAMPING_EVALUATIONS]),
            "thread_snaps": int(st.counters[layout.THREAD_SNAPS]),
            # the semi-implicit method's fixed step (before the contacts cut it); nan otherwise
            "time_step_s": st.settings.time_step if st.settings.time_step > 0.0 else math.nan,
            # whether the net's passes ran on all cores (integrator.parallel, "auto" resolved)
            "parallel": bool(model.system.parallel_threads),
            "event_first_contact": float(mem.events[layout.EVENT_FIRST_CONTACT]),
            "event_closure": float(mem.events[layout.EVENT_CLOSURE]),
            "event_reopen": float(mem.events[layout.EVENT_REOPEN]),
            "event_closing_started": float(mem.events[layout.EVENT_CLOSING_STARTED]),
            "event_mouth_closed": float(mem.events[layout.EVENT_MOUTH_CLOSED]),
            "event_closing_locked": float(mem.events[layout.EVENT_CLOSING_LOCKED]),
            "max_simultaneous_contacts": int(mem.stats[layout.STAT_MOST]),
            "contact_count": int(mem.stats[layout.STAT_BEGUN])}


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
    """Max relative change of the total linear momentum of the nodes and the free bodies, or
    None where an external force acts (gravity, the orbit, applied forces, the force that holds
    a prescribed chaser, or a fixed or prescribed rigid one, on its path, or a contact with a
    fixed or prescribed body), relative
    to the sum of every mass times its initial speed."""
    s = model.scenario
    anchored = any(d.motion != "free" for d in s.debris)
    prescribed = s.tether.enabled and (s.chaser.motion == "prescribed" or (
        s.chaser.body is not None and s.debris[s.chaser.body].motion != "free"))
    if any(g != 0.0 for g in s.environment.gravity) or s.applied_forces or s.chaser.thrust or \
            s.orbit.rate() != 0.0 or prescribed or (anchored and not math.isnan(first_contact)):
        return None
    p0 = momentum[0]
    bodies = sum(mass_of(d) * float(np.linalg.norm(d.velocity)) for d in s.debris
                 if d.motion == "free")
    scale = max(float(np.linalg.norm(p0)),
                float(np.sum(model.net.node_mass * np.linalg.norm(velocity0, axis=1))) + bodies,
                1e-300)
    return float(np.max(np.linalg.norm(momentum - p0, axis=1)) / scale)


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


def winches_not_started(model: Model, mem, t_end: float) -> list[str]:
    """What the summary says of a winch (the drawstring's, the tether's) that never started:
    its trigger never happened, or its delay ran past the run's end."""
    s = model.scenario
    notes = []
    for name, on, trigger, delay in (
            ("closing", s.closing.enabled and s.closing.rate != 0.0, s.closing.trigger,
             s.closing.delay),
            ("the tether's winch", s.tether.enabled and s.tether.winch_rate != 0.0,
             s.tether.winch_trigger, s.tether.winch_delay)):
        if not on:
            continue
        fired = 0.0 if trigger == "time" else float(mem.events[TRIGGERS[trigger]])
        if math.isnan(fired):
            notes.append(f"{name} never started: its trigger ({trigger}) never happened")
        elif fired + delay > t_end:
            notes.append(f"{name} never started: due at {fired + delay:.6g} s, after the "
                         f"run's end ({t_end:.6g} s)")
    return notes


def final_attrs(model: Model, writer: ResultsWriter, st, mem, wall: float, failed: bool,
                message: str) -> dict[str, Any]:
    """The summary of a finished (or failed) run, from the samples already written: the
    counters, the energy balance, the momentum drift, the status and its message (which also
    names a winch that never started)."""
    energy = writer.file["samples"]["energy"][()]
    momentum = writer.file["samples"]["momentum"][()]
    n = model.node_count
    attrs = summary_attrs(model, st, mem, wall)
    attrs["energy_balance_error"] = energy_balance_error(energy) if len(energy) else math.nan
    attrs["momentum_drift"] = (momentum_drift(model, momentum,
                                              model.y0[3 * n: 6 * n].reshape(-1, 3),
                                              mem.events[layout.EVENT_FIRST_CONTACT])
                               if len(momentum) else None)
    attrs["status"] = "failed" if failed else "complete"
    notes = (winches_not_started(model, mem, attrs["simulated_time_s"])
             + bodies_passing_through(model, writer.file["samples"]))
    attrs["message"] = "; ".join(([message] if message else []) + notes)
    return attrs


def bodies_passing_through(model: Model, samples) -> list[str]:
    """What the summary says of two bodies that pass through each other (contact between
    bodies is not modelled, ``model/clearance.py``): from the samples' poses where they were
    recorded, else at the start only (then saying so). A test that cannot be made (a library
    missing, say) is itself a note: it never costs the run its summary."""
    try:
        return _passing_through(model, samples)
    except Exception as exc:  # the summary must be written whatever happens here
        return [f"the test for bodies passing through each other failed ({exc!r})"]


def _passing_through(model: Model, samples) -> list[str]:
    s = model.scenario
    times = samples["time"][()]
    if len(s.debris) < 2 or not len(times):
        return []
    moving = any(d.motion != "fixed" for d in s.debris)
    recorded = "body_position" in samples and "body_orientation" in samples
    if moving and recorded:
        return overlap_notes(s, times, samples["body_position"][()],
                             samples["body_orientation"][()])
    suffix = (" (tested at t = 0 only: body_position and body_orientation were not recorded)"
              if moving else "")
    return [note + suffix for note in overlap_notes(s, times[:1])]


