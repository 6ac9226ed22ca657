"""What every stepper shares: its buffers and settings (:class:`Stepper`, :class:`Settings`),
the sample buffer (:class:`Samples`, :func:`record_sample`), and the pieces of a step that do not
depend on the method -- the step's bound and its landing on a stop time, and what happens
after an accepted step (the contact memory, the threads' snaps, the peak hold, the pause).
"""

import math
from typing import NamedTuple

import numpy as np

from .. import kernel
from ..bodies import FREE, body_kinetic_energy, body_motion, body_pose, debris_pose
from ..geometry import FACE_BOTTOM_RIM, FACE_LATERAL, FACE_TOP_RIM, displacement_limit
from ..layout import (ACCEPTED, ENERGY_COUNT, INT_PAIR_COUNT, OK, RHS_EVALUATIONS,
                      SAMPLE_ACCUMULATED, SAMPLE_CONTACT_ELASTIC, SAMPLE_EVALUATIONS,
                      SAMPLE_KINETIC, SAMPLE_THREAD_ELASTIC, SCALAR_CONTACT_ENERGY,
                      THREAD_SNAPS, bristle_offset, energy_offset, velocity_offset)
from ..lines import line_elastic_energy
from ..memory import active_contact_count, update_memory
from ..rhs import rhs
from ..state import Damping
from ..threads import (count_snaps, hold_thread_force_peak, thread_elastic_energy,
                       thread_force_on_nodes)

NORM_MAX = 0
NORM_RMS = 1


class Settings(NamedTuple):
    """A run's stepper settings (floats; ``integrator.*`` of the scenario)."""
    rtol: float
    max_step: float                   # s
    min_step: float                   # s
    max_displacement_fraction: float  # of a node's radius, per step
    norm: float                       # NORM_MAX or NORM_RMS (dopri5)
    time_step: float                  # s (semi-implicit; 0 for the adaptive steppers)
    contact_resolution: float         # h (omega + c / m) per step in a contact (semi-implicit)


class Stepper(NamedTuple):
    k: np.ndarray          # (7, n) stages (the semi-implicit stepper: rows 0, 1 the rates;
    #                        imex: (imex.RATE_ROWS, n))
    y_new: np.ndarray      # (n,)
    y_tmp: np.ndarray      # (n,)
    err: np.ndarray        # (n,) error estimate
    atol: np.ndarray       # (n,) per-component absolute tolerance
    settings: Settings
    clock: np.ndarray      # (6,) layout.CLOCK_*
    counters: np.ndarray   # (COUNTER_COUNT,) int64, layout.ACCEPTED..
    pause_at: np.ndarray   # (1,) int64: return PAUSED once counters[ACCEPTED] reaches it
    fail: np.ndarray       # (4,) layout.FAIL_*
    taut: np.ndarray       # (P,) int8: 1 where the thread was taut (T > 0) after the last step
    # the damping sub-flow of dopri5-rkc and semi-implicit (rkc.py); empty otherwise
    base: np.ndarray       # (n,) the step's start after the damping's half-step (dopri5-rkc,
    #                        imex: after the merged half-steps)
    damp: Damping
    # imex's implicit set (imex.py: implicit_set); empty for the other methods
    implicit_slots: np.ndarray  # (S + 1,) int64: the count, then the contact slots
    implicit_law: np.ndarray    # (S, imex.LAW_COLUMNS) their friction laws


class Samples(NamedTuple):
    """The sample buffer; its fields are the output catalogue's sample fields."""
    count: np.ndarray            # (1,) rows filled
    time: np.ndarray             # (K,) s
    node_position: np.ndarray    # (K, N, 3) m
    node_velocity: np.ndarray    # (K, N, 3) m/s
    thread_tension: np.ndarray   # (K, P) N
    node_thread_force: np.ndarray  # (K, N) N, magnitude of the resultant thread force
    node_thread_force_peak: np.ndarray  # (K, N or 0) N, its maximum over the accepted steps since
    #   the previous sample (no snap is missed between samples); 0 columns where not recorded
    contact_force: np.ndarray    # (K, N, 3) N: normal, tangential 1, tangential 2
    friction_state: np.ndarray   # (K, N) int8: -1 no contact, 0 stick, 1 slip
    friction_limit: np.ndarray   # (K, N) N, mu F_n
    tangential_velocity: np.ndarray  # (K, N, 3) m/s
    friction_force: np.ndarray   # (K, N, 3) N
    energy: np.ndarray           # (K, SAMPLE_ENERGY_COUNT) J, layout.SAMPLE_*
    momentum: np.ndarray         # (K, 3) kg m/s, of the nodes and the free bodies
    contact_count: np.ndarray    # (K, 2) int: node-debris, node-node
    body_position: np.ndarray    # (K, D, 3) m, each debris' centre
    body_orientation: np.ndarray  # (K, D, 4) its quaternion (w, x, y, z), body to world
    body_velocity: np.ndarray    # (K, D, 3) m/s
    body_angular_velocity: np.ndarray  # (K, D, 3) rad/s, world frame
    line_state: np.ndarray       # (K, Lc, 3) each line's length, natural length (m), tension (N)
    line_tension: np.ndarray     # (K, S) N, the segments' of the lines with pulley friction


@kernel(inline="always")
def contacts_possible(system):
    """Whether any contact can happen: a debris, or self-contact."""
    return system.debris_type.shape[0] > 0 or system.self_contact


@kernel(inline="always")
def bounded_step(h, y, system, settings, extended):
    """``h`` within ``max_step`` and, where contacts are possible, so short that no node moves
    more than ``max_displacement_fraction`` of its radius (no step jumps across a thin body)."""
    h = min(h, settings.max_step)
    if contacts_possible(system):
        h = min(h, displacement_limit(y, system, settings.max_displacement_fraction,
                                         extended))
    return h


@kernel(inline="always")
def land(t, h, target):
    """The step ``h`` from ``t``, taken to ``target`` where it would reach it (within 1e-12
    relative): returns ``(h, t_new, landing)``."""
    if t + h >= target - 1e-12 * max(1.0, abs(target)):
        return target - t, target, True
    return h, t + h, False


@kernel(inline="always")
def log_full(system, mem):
    """Whether the contact-event log might not hold the contacts that could end in the next
    step (every active one and one more)."""
    return mem.log_count[0] + active_contact_count(system, mem) + 1 > mem.log_a.shape[0]


@kernel
def settle_contacts(t_new, t, y, dydt, system, mem, work, st, fixed, split, parallel, extended,
                    shaped):
    """After the step ``t -> t_new`` to ``y`` (``work`` holding the rates' evaluation there):
    bring the contact memory up to date (``memory.update_memory``), evaluate the rates
    ``dydt`` again where that changed ``y``, and count the threads' snaps. Returns a status
    code (``OK`` or a failure)."""
    status, refresh = update_memory(t_new, t, y, system, mem, work, st.fail, st.atol, extended)
    if status != OK:
        return status
    if refresh:
        rhs(t_new, y, dydt, system, mem, work, fixed, split, parallel, extended, shaped)
        st.counters[RHS_EVALUATIONS] += 1
    st.counters[THREAD_SNAPS] += count_snaps(work.tension, st.taut)
    return OK


@kernel
def step_done(y, system, work, st, smp):
    """The end of an accepted step at state ``y``: hold the threads' peak force for the next
    sample; returns whether the accepted steps reached ``st.pause_at``."""
    if smp.count[0] < smp.time.shape[0]:
        hold_thread_force_peak(y, system, work, smp.node_thread_force_peak[smp.count[0]])
    return st.counters[ACCEPTED] >= st.pause_at[0]


@kernel
def tangent_basis(nx, ny, nz, face, ax, ay, az):
    """``t1``: the body axis on a cylinder's lateral face and rims, else the frame X axis
    (Y where the normal is within 26 degrees of X), projected on the tangent plane;
    ``t2 = n x t1``."""
    if face == FACE_LATERAL or face == FACE_TOP_RIM or face == FACE_BOTTOM_RIM:
        rx, ry, rz = ax, ay, az
    else:
        rx, ry, rz = 1.0, 0.0, 0.0
        if abs(nx) > 0.9:
            rx, ry, rz = 0.0, 1.0, 0.0
    rn = rx * nx + ry * ny + rz * nz
    tx, ty, tz = rx - rn * nx, ry - rn * ny, rz - rn * nz
    m = math.sqrt(tx * tx + ty * ty + tz * tz)
    tx, ty, tz = tx / m, ty / m, tz / m
    return tx, ty, tz, ny * tz - nz * ty, nz * tx - nx * tz, nx * ty - ny * tx


@kernel(inline="always")
def sample_rates(t, y, system, mem, work, st, split, parallel, extended, shaped):
    """The rates at a sample's ``(t, y)``, friction included (``rhs.rhs`` into ``st.y_tmp``):
    the forces and contact outputs in ``work`` that :func:`record_sample` then writes. Apart
    from it, so that the sample's kernel does not link the right-hand side's code (numba
    optimises and emits a callee's code again in every kernel that calls it, docs/notes.md,
    "Compile time")."""
    rhs(t, y, st.y_tmp, system, mem, work, None, split, parallel, extended, shaped)
    st.counters[SAMPLE_EVALUATIONS] += 1


@kernel
def record_sample(t, y, system, work, smp, extended):
    """Write the state and diagnostics at ``t`` into the next row of ``smp``, from the rates
    at ``(t, y)`` in ``work`` (:func:`sample_rates`)."""
    row = smp.count[0]
    n = system.node_count
    s_count = system.slots_per_node
    pos = y[: velocity_offset(n)].reshape((n, 3))
    vel = y[velocity_offset(n): bristle_offset(n)].reshape((n, 3))
    smp.time[row] = t
    for i in range(n):
        for c in range(3):
            smp.node_position[row, i, c] = pos[i, c]
            smp.node_velocity[row, i, c] = vel[i, c]
    contact_energy = work.scalars[SCALAR_CONTACT_ENERGY]
    debris_contacts = 0
    for i in range(n):
        best = -1
        for s in range(s_count):
            kk = i * s_count + s
            if work.slot_delta[kk] > 0.0:
                debris_contacts += 1
                if best < 0 or work.slot_fn[kk] > work.slot_fn[best]:
                    best = kk
        for c in range(3):  # loops, not slice assignments: far less code for numba to compile
            smp.contact_force[row, i, c] = 0.0
            smp.tangential_velocity[row, i, c] = 0.0
            smp.friction_force[row, i, c] = 0.0
        smp.friction_state[row, i] = -1
        smp.friction_limit[row, i] = 0.0
        if best < 0:
            continue
        local = best % s_count
        d = 0
        while d + 1 < system.debris_slot_offset.shape[0] and \
                system.debris_slot_offset[d + 1] <= local:
            d += 1
        _, _, _, ax, ay, az = debris_pose(system, d, t, y, extended)
        nx, ny, nz = work.slot_normal[best, 0], work.slot_normal[best, 1], work.slot_normal[best, 2]
        t1x, t1y, t1z, t2x, t2y, t2z = tangent_basis(nx, ny, nz, work.slot_face[best], ax, ay,
                                                      az)
        fx, fy, fz = work.slot_ft[best, 0], work.slot_ft[best, 1], work.slot_ft[best, 2]
        smp.contact_force[row, i, 0] = work.slot_fn[best]
        if work.slot_slip[best] >= 0:
            smp.contact_force[row, i, 1] = fx * t1x + fy * t1y + fz * t1z
            smp.contact_force[row, i, 2] = fx * t2x + fy * t2y + fz * t2z
            smp.friction_state[row, i] = work.slot_slip[best]
            smp.friction_limit[row, i] = work.slot_mufn[best]
            for c in range(3):
                smp.tangential_velocity[row, i, c] = work.slot_vt[best, c]
                smp.friction_force[row, i, c] = work.slot_ft[best, c]
    smp.contact_count[row, 0] = debris_contacts
    smp.contact_count[row, 1] = (min(work.ints[INT_PAIR_COUNT], work.pair_i.shape[0])
                                  if system.self_contact else 0)
    # thread forces alone, for the per-node resultant (paper Fig. 7)
    thread_force_on_nodes(y, system, work)
    for p in range(work.tension.shape[0]):
        smp.thread_tension[row, p] = work.tension[p]
    peak = smp.node_thread_force_peak.shape[1] > 0
    kinetic = 0.0
    px = 0.0
    py = 0.0
    pz = 0.0
    for i in range(n):
        m = system.node_mass[i]
        fx, fy, fz = work.force[i, 0], work.force[i, 1], work.force[i, 2]
        smp.node_thread_force[row, i] = math.sqrt(fx * fx + fy * fy + fz * fz)
        if peak:
            smp.node_thread_force_peak[row, i] = max(smp.node_thread_force_peak[row, i],
                                                     smp.node_thread_force[row, i])
        kinetic += 0.5 * m * (vel[i, 0] ** 2 + vel[i, 1] ** 2 + vel[i, 2] ** 2)
        px += m * vel[i, 0]
        py += m * vel[i, 1]
        pz += m * vel[i, 2]
    e_at = energy_offset(n, s_count)
    for d in range(system.debris_motion.shape[0]):
        cx, cy, cz, qw, qx, qy, qz = body_pose(system, d, t, y, extended)
        bvx, bvy, bvz, bwx, bwy, bwz = body_motion(system, d, t, y, extended)
        smp.body_position[row, d, 0] = cx
        smp.body_position[row, d, 1] = cy
        smp.body_position[row, d, 2] = cz
        smp.body_orientation[row, d, 0] = qw
        smp.body_orientation[row, d, 1] = qx
        smp.body_orientation[row, d, 2] = qy
        smp.body_orientation[row, d, 3] = qz
        smp.body_velocity[row, d, 0] = bvx
        smp.body_velocity[row, d, 1] = bvy
        smp.body_velocity[row, d, 2] = bvz
        smp.body_angular_velocity[row, d, 0] = bwx
        smp.body_angular_velocity[row, d, 1] = bwy
        smp.body_angular_velocity[row, d, 2] = bwz
        if system.debris_motion[d] == FREE:
            px += system.debris_mass[d] * bvx
            py += system.debris_mass[d] * bvy
            pz += system.debris_mass[d] * bvz
    if extended is not None:
        if system.body_count > 0:
            kinetic += body_kinetic_energy(y, system)
    smp.energy[row, SAMPLE_KINETIC] = kinetic
    smp.energy[row, SAMPLE_THREAD_ELASTIC] = thread_elastic_energy(
        pos, system.thread_i, system.thread_j, system.thread_rest_length,
        system.thread_stiffness)
    if extended is not None:  # the lines' tension, a thread's elastic energy
        if system.line_length.shape[0] > 0:
            smp.energy[row, SAMPLE_THREAD_ELASTIC] += line_elastic_energy(work.line_state,
                                                                          system)
            for line in range(work.line_state.shape[0]):
                for c in range(3):
                    smp.line_state[row, line, c] = work.line_state[line, c]
            for seg in range(work.line_tension.shape[0]):
                smp.line_tension[row, seg] = work.line_tension[seg]
    smp.energy[row, SAMPLE_CONTACT_ELASTIC] = contact_energy
    for e in range(ENERGY_COUNT):
        smp.energy[row, SAMPLE_ACCUMULATED + e] = y[e_at + e]
    smp.momentum[row, 0] = px
    smp.momentum[row, 1] = py
    smp.momentum[row, 2] = pz
    smp.count[0] = row + 1
    if row + 1 < smp.time.shape[0]:
        for i in range(smp.node_thread_force_peak.shape[1]):
            smp.node_thread_force_peak[row + 1, i] = 0.0
