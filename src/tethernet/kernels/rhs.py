"""The right-hand side of the equations of motion (docs/model.md §5, paper Eq. 4): the sum of
the force terms, each its own kernel -- the threads (threads.py), gravity, the orbit's
Clohessy-Wiltshire accelerations (orbit.py) and the applied forces (:func:`external_forces`),
node-debris contact and self-contact (contact.py).

``rhs(t, y, dydt, system, mem, work, fixed, split, parallel, extended, shaped)`` is a pure
function of ``(t, y, mem)``: it writes ``dydt`` and per-evaluation outputs into ``work`` and
never changes ``mem``.
"""

import math

from . import kernel

from .bodies import body_point, body_pose, free_body_rates, push_body, rotate
from .contact import debris_forces, self_contact_forces
from .layout import (ENERGY_BRISTLE_RESET, ENERGY_CONTACT_DISSIPATED, ENERGY_EXTERNAL_WORK,
                     ENERGY_THREAD_DISSIPATED, FRAME_BODY, INT_PAIR_COUNT, SCALAR_CONTACT_ENERGY,
                     SCALAR_NEW_RATIO, SCALAR_TUNNEL_RATIO, bristle_offset, energy_offset,
                     velocity_offset)
from .lines import line_forces
from .orbit import hill_acceleration
from .threads import thread_forces, thread_forces_parallel


@kernel
def external_forces(t, pos, vel, y, system, force, body_force, body_torque, extended):
    """Add gravity ``m g``, the orbit's ``m a`` (``orbit.hill_acceleration``, where
    ``system.orbit_terms[0]`` is not 0) and the applied forces active at ``t``: on node
    ``system.force_node[a]``, in the world frame or, where ``system.force_from[a] = j >= 0``,
    its first component along ``x_i - x_j`` (the chaser's thrust along its tether); or, where
    ``system.force_body[a] = d >= 0`` (a rigid chaser's thrust), on debris ``d`` at its point
    ``system.force_point[a]`` (body frame), the law in the world frame or, where ``force_from[a]
    = FRAME_BODY``, in the body's (``R(q) F`` at ``r = R(q) o``: ``body_force`` and the moment
    ``r x R(q) F`` in ``body_torque``). Return their power (W; on a body ``F . (v + w x
    r)``). ``extended`` None (the paper's net: no thrust on a body) compiles the forces on
    nodes only."""
    gx, gy, gz = system.gravity[0], system.gravity[1], system.gravity[2]
    power = 0.0
    pos_count = pos.shape[0]
    if gx != 0.0 or gy != 0.0 or gz != 0.0:
        for i in range(pos_count):
            m = system.node_mass[i]
            force[i, 0] += m * gx
            force[i, 1] += m * gy
            force[i, 2] += m * gz
            power += m * (gx * vel[i, 0] + gy * vel[i, 1] + gz * vel[i, 2])
    if system.orbit_terms[0] != 0.0:
        for i in range(pos_count):
            m = system.node_mass[i]
            ax, ay, az = hill_acceleration(system.orbit_terms, system.orbit_axes,
                                           system.orbit_origin, pos[i, 0], pos[i, 1],
                                           pos[i, 2], vel[i, 0], vel[i, 1], vel[i, 2])
            force[i, 0] += m * ax
            force[i, 1] += m * ay
            force[i, 2] += m * az
            power += m * (ax * vel[i, 0] + ay * vel[i, 1] + az * vel[i, 2])
    for a in range(system.force_node.shape[0]):
        if system.force_start[a] <= t < system.force_end[a]:
            dt = t - system.force_start[a]
            fx = system.force_value[a, 0] + system.force_rate[a, 0] * dt
            fy = system.force_value[a, 1] + system.force_rate[a, 1] * dt
            fz = system.force_value[a, 2] + system.force_rate[a, 2] * dt
            if extended is not None:
                d = system.force_body[a]
                if d >= 0:
                    if system.force_from[a] == FRAME_BODY:
                        qw, qx, qy, qz = body_pose(system, d, t, y, extended)[3:]
                        fx, fy, fz = rotate(qw, qx, qy, qz, fx, fy, fz)
                    _, _, _, ux, uy, uz, rx, ry, rz = body_point(
                        system, d, t, y, system.force_point[a, 0], system.force_point[a, 1],
                        system.force_point[a, 2])
                    push_body(body_force, body_torque, d, fx, fy, fz, rx, ry, rz)
                    power += fx * ux + fy * uy + fz * uz
                    continue
            i = system.force_node[a]
            j = system.force_from[a]
            if j >= 0:  # the first component along x_i - x_j (the chaser's own frame)
                ux, uy, uz = pos[i, 0] - pos[j, 0], pos[i, 1] - pos[j, 1], pos[i, 2] - pos[j, 2]
                dist = math.sqrt(ux * ux + uy * uy + uz * uz)
                along = fx / dist if dist > 0.0 else 0.0
                fx, fy, fz = along * ux, along * uy, along * uz
            force[i, 0] += fx
            force[i, 1] += fy
            force[i, 2] += fz
            power += fx * vel[i, 0] + fy * vel[i, 1] + fz * vel[i, 2]
    return power


@kernel
def rhs(t, y, dydt, system, mem, work, fixed, split, parallel, extended, shaped):
    """``dy/dt`` of the net: ``m_i a_i = sum of thread, external and contact forces``; the
    method's compile-time switches (``kernels/__init__.py``, steppers/drive.py) leave out the
    friction forces where ``fixed`` is not None (the fixed-step stepper applies them as
    impulses, steppers/verlet.py) and the threads' damping where ``split`` is not None (it is
    then a sub-flow of the stepper, steppers/rkc.py), and put the thread forces on all cores
    where ``parallel`` is not None; ``extended`` not None compiles the capture system's parts
    (steppers/drive.py): the lines, the free bodies' rates and the thrust on bodies; ``shaped``
    not None the contact of spheres, boxes and meshes (``contact.debris_forces``). A node of
    inverse mass 0 (a prescribed chaser) keeps its velocity, and the power of the force that
    holds it, ``-F . v``, is external work."""
    n = system.node_count
    pos = y[: velocity_offset(n)].reshape((n, 3))
    vel = y[velocity_offset(n): bristle_offset(n)].reshape((n, 3))
    force = work.force
    force[:, :] = 0.0
    work.scalars[SCALAR_NEW_RATIO] = 0.0
    work.scalars[SCALAR_TUNNEL_RATIO] = 0.0
    work.scalars[SCALAR_CONTACT_ENERGY] = 0.0
    work.ints[INT_PAIR_COUNT] = 0
    work.body_force[:, :] = 0.0
    work.body_torque[:, :] = 0.0
    beta = system.beta if split is None else 0.0
    if parallel is not None:
        p_thread = thread_forces_parallel(
            pos, vel, system.thread_i, system.thread_j, system.thread_rest_length,
            system.thread_stiffness, beta, system.thread_class, system.class_start,
            system.node_part, work.part_power, force, work.tension)
    else:
        p_thread = thread_forces(pos, vel, system.thread_i, system.thread_j,
                                 system.thread_rest_length, system.thread_stiffness, beta, force,
                                 work.tension)
    p_ext = external_forces(t, pos, vel, y, system, force, work.body_force, work.body_torque,
                            extended)
    if extended is not None:
        if system.line_length.shape[0] > 0:
            p_line, p_winch = line_forces(t, pos, vel, y, dydt, system, mem.events, force,
                                          work.body_force, work.body_torque, work.line_state,
                                          work.line_tension)
            p_thread += p_line
            p_ext += p_winch
    p_contact = 0.0
    if system.debris_type.shape[0] > 0:
        p_debris, p_driven = debris_forces(t, pos, vel, y, dydt, bristle_offset(n), system, mem,
                                           work, fixed, extended, shaped)
        p_contact += p_debris
        if extended is not None:
            if system.body_count > 0:
                p_ext += free_body_rates(y, dydt, system, work.body_force, work.body_torque)
            if system.driven_bodies:
                p_ext += p_driven
    if system.self_contact:
        p_contact += self_contact_forces(pos, vel, system, mem, work)
    for i in range(n):
        inv_m = system.node_inverse_mass[i]
        for c in range(3):
            dydt[3 * i + c] = vel[i, c]
            dydt[3 * n + 3 * i + c] = force[i, c] * inv_m
        if inv_m == 0.0:  # a prescribed chaser: the force that holds it, -F, does work
            p_ext -= force[i, 0] * vel[i, 0] + force[i, 1] * vel[i, 1] + force[i, 2] * vel[i, 2]
    energy_at = energy_offset(n, system.slots_per_node)
    dydt[energy_at + ENERGY_THREAD_DISSIPATED] = p_thread
    dydt[energy_at + ENERGY_CONTACT_DISSIPATED] = p_contact
    dydt[energy_at + ENERGY_EXTERNAL_WORK] = p_ext
    dydt[energy_at + ENERGY_BRISTLE_RESET] = 0.0  # changes only at the resets between steps
