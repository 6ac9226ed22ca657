"""The buffers of a compiled run (contact memory, right-hand-side scratch, stepper, samples),
allocated from an assembled model, and the method's compile-time switches."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..kernels import bodies, geometry, layout
from ..kernels.refs import reference
from ..kernels.state import new_damping, new_memory, new_work
from ..kernels.steppers import drive
from ..kernels.steppers.common import NORM_MAX, NORM_RMS, Samples, Settings, Stepper
from ..kernels.steppers.imex import LAW_COLUMNS, RATE_ROWS
from ..model.net import highest_natural_frequency_bound
from ..model.system import Model
from ..results import ResultsWriter, recorded
from .output import IntegrationError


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
            new_work(n, model.net.thread_count, slots, pair_capacity(n),
                     len(model.scenario.debris), len(model.system.line_length),
                     meshes=bool(np.any(model.system.debris_mesh_root >= 0)),
                     segment_count=segment_tension_count(model.system)))


def segment_tension_count(system) -> int:
    """The segments of the lines with pulley friction, whose tensions are their own."""
    return int(np.sum(np.diff(system.line_start)[system.line_segment_block >= 0]
                      - 1 + system.line_closed[system.line_segment_block >= 0]))


def time_step(model: Model) -> float:
    """The semi-implicit method's fixed step (s): ``integrator.semi_implicit.time_step``, or ``1 /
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


def new_stepper(model: Model) -> Stepper:
    s = model.scenario.integrator
    n = len(model.y0)
    h = time_step(model)
    settings = Settings(rtol=float(s.rtol), max_step=float(s.max_step),
                        min_step=float(s.min_step),
                        max_displacement_fraction=float(s.max_displacement_fraction),
                        norm=float(NORM_MAX if s.norm == "max" else NORM_RMS), time_step=h,
                        contact_resolution=float(s.contact_resolution))
    # the damping sub-flow's scratch (dopri5-rkc, semi-implicit), empty for the others
    split = model_switches(model)[1]
    damp = new_damping(*((model.system.node_count, model.net.thread_count,
                          len(model.system.thread_class)) if split else (0, 0, 0)))
    imex = s.method == "imex"
    base = n if s.method == "dopri5-rkc" or imex else 0
    # imex's implicit set: at most every contact slot
    slots = model.node_count * model.system.slots_per_node if imex else 0
    clock = np.array([0.0, h, 0.0, 1.0, 0.0, 0.0])  # layout.CLOCK_*
    rates = RATE_ROWS if imex else 7
    return Stepper(k=np.zeros((rates, n)), y_new=np.zeros(n), y_tmp=np.zeros(n), err=np.zeros(n),
                   atol=model.atol.copy(), settings=settings, clock=clock,
                   counters=np.zeros(layout.COUNTER_COUNT, np.int64),
                   pause_at=np.full(1, np.iinfo(np.int64).max), fail=np.full(4, np.nan),
                   taut=np.zeros(model.net.thread_count, np.int8), base=np.zeros(base),
                   damp=damp, implicit_slots=np.zeros(slots + 1, np.int64),
                   implicit_law=np.zeros((slots, LAW_COLUMNS)))


def switches(method: str, parallel: bool, extended: bool = False, shaped: bool = False) -> tuple:
    """The compiled stepper's compile-time switches ``(fixed, split, parallel, extended,
    shaped)`` of a method (``kernels.steppers.drive.switches``). For ``parallel`` it starts
    numba's thread pool, which numba starts when it compiles a parallel loop but not when it
    loads one from the cache (the loop then crashed)."""
    if parallel:
        import numba

        numba.get_num_threads()
    return drive.switches(drive.METHODS[method], parallel, extended, shaped)


def model_switches(model: Model) -> tuple:
    """The compile-time switches of ``model``'s run; a run whose System has a part of the
    capture system or a shape that its scenario does not declare (``Scenario.is_extended``,
    ``has_shapes``) is refused, since the kernels without it would leave that part out."""
    method = model.scenario.integrator.method
    extended, shaped = model.scenario.is_extended(), model.scenario.has_shapes()
    s = model.system
    if not shaped and np.any((s.debris_type != geometry.CYLINDER)
                             & (s.debris_type != geometry.GROUND)):
        raise RuntimeError("the run has debris shapes other than the cylinder and the ground, "
                           "but Scenario.has_shapes() is False")
    if not extended and (s.line_length.shape[0] or s.body_count or s.driven_bodies
                         or np.any(s.debris_motion != bodies.FIXED) or np.any(s.force_body >= 0)):
        raise RuntimeError("the run has lines or moving bodies beyond the paper's model, but "
                           "Scenario.is_extended() is False")
    return switches("dopri5" if method == "scipy" else method, bool(s.parallel_threads),
                    extended, shaped)


def new_samples(model: Model, rows: int) -> Samples:
    n = model.node_count
    p = model.net.thread_count
    d = len(model.scenario.debris)
    # the peak-hold of the thread force costs a pass over the threads per accepted step: it is
    # kept (and its buffer has columns) only where output.record asks for it
    peak = n if recorded(model.scenario, "node_thread_force_peak") else 0
    z = np.zeros
    return Samples(
        count=z(1, np.int64), time=z(rows), node_position=z((rows, n, 3)),
        node_velocity=z((rows, n, 3)), thread_tension=z((rows, p)),
        node_thread_force=z((rows, n)), node_thread_force_peak=z((rows, peak)),
        contact_force=z((rows, n, 3)), friction_state=z((rows, n), np.int8),
        friction_limit=z((rows, n)), tangential_velocity=z((rows, n, 3)),
        friction_force=z((rows, n, 3)), energy=z((rows, layout.SAMPLE_ENERGY_COUNT)),
        momentum=z((rows, 3)), contact_count=z((rows, 2), np.int64),
        body_position=z((rows, d, 3)), body_orientation=z((rows, d, 4)),
        body_velocity=z((rows, d, 3)), body_angular_velocity=z((rows, d, 3)),
        line_state=z((rows, len(model.system.line_length), 3)),
        line_tension=z((rows, segment_tension_count(model.system))))


def sample_rows(model: Model) -> int:
    """Rows of the sample buffer: ``output.chunk_samples``, or (0) about 16 MB of samples."""
    rows = model.scenario.output.chunk_samples
    if rows == 0:
        row_bytes = sum(a.nbytes for a in new_samples(model, 1)[1:])
        rows = int(min(1024, max(1, (16 << 20) // row_bytes)))
    return rows



def sample_shapes(smp: Samples):
    return {name: (getattr(smp, name).shape[1:], getattr(smp, name).dtype)
            for name in smp._fields if name != "count"}


def grow_log(mem, rows: int):
    """``mem`` with a contact-event log of ``rows`` rows (empty: the driver flushes it before),
    so that no ``output.event_log_capacity`` stalls a run with more contacts in progress than
    the log has rows (the stepper keeps one free per contact in progress)."""
    log = {name: np.zeros((rows,) + getattr(mem, name).shape[1:], getattr(mem, name).dtype)
           for name in mem._fields if name.startswith("log_") and name != "log_count"}
    return mem._replace(**log)


def evaluate_rhs(model: Model, t: float, y: np.ndarray) -> np.ndarray:
    """``f(t, y)`` with empty contact memory (for tests and the scipy reference)."""
    mem, work = new_memory_and_work(model, 16)
    dydt = np.zeros_like(y)
    _, split, parallel, extended, shaped = model_switches(model)
    if not drive.evaluate(t, y, dydt, reference(model.system), reference(mem), reference(work),
                          split, parallel, extended, shaped):
        raise IntegrationError(f"more than {len(mem.candidate_i)} self-contact candidate pairs")
    return dydt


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
        "nodes_per_side": (np.array(net.nodes_per_side), "1"),
        "thread_segments": (np.array(net.thread_segments), "1"),
        # the net's own nodes and threads, before a tether's and the chaser
        "net_node_count": (np.array(net.nodes_per_side ** 2 + 4 + net.interior_node_count),
                           "1"),
        "net_thread_count": (np.array((2 * net.nodes_per_side * (net.nodes_per_side - 1) + 4)
                                      * net.thread_segments), "1")},
        sample_shapes(new_samples(model, 1)), sample_rows(model))
