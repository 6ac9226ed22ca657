"""Tension-only spring-damper threads (docs/model.md §4, paper Eq. 3)."""

import math

from numba import prange

from . import kernel


@kernel(inline="always")
def thread_geometry(pos, i, j, rest_length):
    """``(dx, dy, dz, l, l - l0)`` of the thread from node i to node j."""
    dx = pos[j, 0] - pos[i, 0]
    dy = pos[j, 1] - pos[i, 1]
    dz = pos[j, 2] - pos[i, 2]
    length = math.sqrt(dx * dx + dy * dy + dz * dz)
    return dx, dy, dz, length, length - rest_length


@kernel(inline="always")
def add_pair_force(force, i, j, fx, fy, fz):
    """Newton's third law for a pair force: ``+f`` on node i, ``-f`` on node j."""
    force[i, 0] += fx
    force[i, 1] += fy
    force[i, 2] += fz
    force[j, 0] -= fx
    force[j, 1] -= fy
    force[j, 2] -= fz


@kernel(inline="always")
def add_part_force(force, part, own, node_part, i, j, fx, fy, fz):
    """:func:`add_pair_force` as part ``part`` of a parallel loop sees it (``System.node_part``,
    ``thread_class``): the whole pair force for its own thread (``own``), and only its own
    end of a thread it shares with another part, so that each part writes its own nodes."""
    if own:
        add_pair_force(force, i, j, fx, fy, fz)
    elif node_part[i] == part:
        force[i, 0] += fx
        force[i, 1] += fy
        force[i, 2] += fz
    else:
        force[j, 0] -= fx
        force[j, 1] -= fy
        force[j, 2] -= fz


@kernel(inline="always")
def thread_law(pos, vel, i, j, rest_length, k, beta):
    """One thread of Eq. 3: ``(T, ex, ey, ez, power)``.

    ``T_p = k_p (l_p - l_p0) + beta k_p v_rp`` along ``e_p = (r_j - r_i) / l_p``, zero when
    ``l_p <= l_p0`` or ``T_p <= 0``. ``power`` is the power it dissipates (W): ``beta k v_r^2``
    in tension, and ``-k (l - l0) v_r >= 0`` for a thread stretched but slack because
    ``T <= 0`` (its elastic energy is released without doing work on the nodes).
    """
    dx, dy, dz, length, stretch = thread_geometry(pos, i, j, rest_length)
    if stretch <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0
    ex = dx / length
    ey = dy / length
    ez = dz / length
    vr = ((vel[j, 0] - vel[i, 0]) * ex + (vel[j, 1] - vel[i, 1]) * ey
          + (vel[j, 2] - vel[i, 2]) * ez)
    t = k * (stretch + beta * vr)
    if t <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, -k * stretch * vr
    return t, ex, ey, ez, beta * k * vr * vr


@kernel
def thread_forces(pos, vel, thread_i, thread_j, rest_length, stiffness, beta, force, tension):
    """Add the thread forces (:func:`thread_law`) to ``force`` (N, 3), ``+T e_p`` on node i
    and ``-T e_p`` on node j, and write each thread's tension (P); return the power the
    threads dissipate (W)."""
    power = 0.0
    for p in range(thread_i.shape[0]):
        i = thread_i[p]
        j = thread_j[p]
        t, ex, ey, ez, w = thread_law(pos, vel, i, j, rest_length[p], stiffness[p], beta)
        tension[p] = t
        power += w
        if t == 0.0:
            continue
        add_pair_force(force, i, j, t * ex, t * ey, t * ez)
    return power


@kernel(inline="always")
def _part_thread_forces(part, pos, vel, thread_i, thread_j, rest_length, stiffness, beta,
                        thread_class, class_start, node_part, force, tension):
    """:func:`thread_forces` of part ``part`` (``System.node_part``, ``thread_class``) on its
    own nodes only: all of its own threads, and its ends of the threads it shares with another
    part (each computed by both; the part of the thread's node i writes its tension and power).
    Returns the part's power."""
    power = 0.0
    for c in range(2 * part, 2 * part + 2):
        own = c == 2 * part
        threads = thread_class[class_start[c]:class_start[c + 1]]
        for q in range(threads.shape[0]):
            p = threads[q]
            i = thread_i[p]
            j = thread_j[p]
            t, ex, ey, ez, w = thread_law(pos, vel, i, j, rest_length[p], stiffness[p], beta)
            if own or node_part[i] == part:
                tension[p] = t
                power += w
            if t != 0.0:
                add_part_force(force, part, own, node_part, i, j, t * ex, t * ey, t * ez)
    return power


@kernel(parallel=True)
def thread_forces_parallel(pos, vel, thread_i, thread_j, rest_length, stiffness, beta,
                           thread_class, class_start, node_part, part_power, force, tension):
    """:func:`thread_forces` on all cores, race-free: part by part
    (:func:`_part_thread_forces`), each writing only its own nodes' forces. The same forces
    as the serial kernel to rounding (the sums run in another order), and the same on any
    machine (the parts are fixed)."""
    for part in prange(part_power.shape[0]):
        part_power[part] = _part_thread_forces(part, pos, vel, thread_i, thread_j, rest_length,
                                               stiffness, beta, thread_class, class_start,
                                               node_part, force, tension)
    power = 0.0
    for part in range(part_power.shape[0]):
        power += part_power[part]
    return power


@kernel
def thread_elastic_energy(pos, thread_i, thread_j, rest_length, stiffness):
    """Elastic energy ``sum 1/2 k_p (l_p - l_p0)^2`` over stretched threads (J)."""
    e = 0.0
    for p in range(thread_i.shape[0]):
        stretch = thread_geometry(pos, thread_i[p], thread_j[p], rest_length[p])[4]
        if stretch > 0.0:
            e += 0.5 * stiffness[p] * stretch * stretch
    return e


@kernel
def count_snaps(tension, taut):
    """The threads whose state (taut: ``T > 0``, or slack) differs from ``taut``, which is
    updated. Each kinks the force on its nodes inside the step (Eq. 3 is tension-only), where
    Runge-Kutta's local error is O(h^2) instead of O(h^5): the snaps of a large net's threads,
    not its contacts, hold its deployment's steps (docs/notes.md)."""
    snaps = 0
    for p in range(tension.shape[0]):
        now = 1 if tension[p] > 0.0 else 0
        if now != taut[p]:
            snaps += 1
            taut[p] = now
    return snaps


@kernel
def thread_force_on_nodes(y, system, work):
    """Thread forces alone into ``work.force`` (and tensions into ``work.tension``)."""
    n = system.node_count
    work.force[:, :] = 0.0
    thread_forces(y[: 3 * n].reshape((n, 3)), y[3 * n: 6 * n].reshape((n, 3)), system.thread_i,
                  system.thread_j, system.thread_rest_length, system.thread_stiffness, system.beta,
                  work.force, work.tension)


@kernel
def hold_thread_force_peak(y, system, work, peak_row):
    """Raise ``peak_row`` (N) to the resultant thread force on each node now; nothing where
    the peak is not recorded (an empty row)."""
    if peak_row.shape[0] == 0:
        return
    thread_force_on_nodes(y, system, work)
    for i in range(system.node_count):
        f = math.sqrt(work.force[i, 0] ** 2 + work.force[i, 1] ** 2 + work.force[i, 2] ** 2)
        if f > peak_row[i]:
            peak_row[i] = f
