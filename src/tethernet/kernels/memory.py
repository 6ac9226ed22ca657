"""Per-contact memory, updated only between accepted steps (docs/model.md §10).

After an accepted step to time ``t`` (``work`` holding the right-hand side's outputs at the new
state), :func:`update_memory` registers the contacts that began (onset speed ``v0`` and the
model's ``lambda`` frozen), logs those that ended, applies the bristle slip reset
``s = s_max v_t/|v_t|`` and the projection of ``s`` on the tangent plane, and records the
capture events.

The resets change the bristle's elastic energy ``k |s|^2 / 2`` without any force doing work:
the modified bristle model of the paper creates (or removes) that energy. It is booked as the
bristle reset work (the last energy component of the state), so the energy balance closes and
the model's own contribution is measured, not hidden.
"""

import math

import numpy as np

from . import kernel

from .laws import BRISTLE_UNDAMPED, FRICTION_NONE, JOHNSON, hysteresis_lambda, tangential_law
from .broadphase import find_contacts
from .bodies import body_pose, debris_pose, normalise_orientations, rotate_back
from .contact import find_pair, pair_hertz_stiffness
from .lines import closing_events
from .layout import (ENERGY_BRISTLE_RESET, EVENT_CLOSURE, EVENT_FIRST_CONTACT, EVENT_REOPEN,
                     FAIL_OTHER, FAIL_TIME, FAIL_VALUE, FAIL_WHERE, INT_PAIR_COUNT,
                     INT_TUNNEL_NODE, INT_TUNNEL_OTHER, OK, PAIR_OVERFLOW, SCALAR_TUNNEL_DEPTH,
                     SCALAR_TUNNEL_RATIO, STAT_BEGUN, STAT_CURRENT, STAT_MOST, TUNNELLING,
                     bristle_offset, energy_offset, slot_index, velocity_offset)


@kernel
def _log(mem, a, b, debris, onset, end, v0, restitution, exit_ratio, peak, peak_time, px, py,
         pz):
    c = mem.log_count[0]
    mem.log_a[c] = a
    mem.log_b[c] = b
    mem.log_debris[c] = debris
    mem.log_onset[c] = onset
    mem.log_end[c] = end
    mem.log_v0[c] = v0
    mem.log_restitution[c] = restitution
    mem.log_exit_ratio[c] = exit_ratio
    mem.log_peak_force[c] = peak
    mem.log_peak_time[c] = peak_time
    mem.log_point[c, 0] = px
    mem.log_point[c, 1] = py
    mem.log_point[c, 2] = pz
    mem.log_count[0] = c + 1


@kernel
def _crossing(t, t_prev, delta, ddot):
    """Time where the linearised ``delta(t')`` crosses zero, clamped to ``[t_prev, t]``."""
    if math.isfinite(delta) and ddot != 0.0:
        tc = t - delta / ddot
        return min(max(tc, t_prev), t)
    return t


@kernel
def _note_point(t, y, system, mem, work, i, d, k, extended):
    """Keep slot ``k``'s contact point ``x_i - (R_i - delta) n`` in debris ``d``'s body frame,
    ``R^T (q - c)``, at ``t`` (its first accepted step in contact), for the event log."""
    radius = system.node_radius[i]
    lever = radius - work.slot_delta[k]
    cx, cy, cz, qw, qx, qy, qz = body_pose(system, d, t, y, extended)
    bx, by, bz = rotate_back(qw, qx, qy, qz,
                             y[3 * i] - lever * work.slot_normal[k, 0] - cx,
                             y[3 * i + 1] - lever * work.slot_normal[k, 1] - cy,
                             y[3 * i + 2] - lever * work.slot_normal[k, 2] - cz)
    mem.slot_point[k, 0] = bx
    mem.slot_point[k, 1] = by
    mem.slot_point[k, 2] = bz


@kernel
def active_contact_count(system, mem):
    """The contacts now active: node-debris slots and node-node pairs (Python calls its
    ``py_func``, numpy's sum over the slots)."""
    return mem.pair_count[0] + np.sum(mem.slot_active)


@kernel
def update_memory(t, t_prev, y, system, mem, work, fail, atol, extended):
    """Update the contact memory after the accepted step ``t_prev -> t``, and the absolute
    tolerance ``atol`` of each contact's bristle deflection: ``bristle_rtol`` of its own scale
    ``mu_s F_n / k_t`` (the deflection at which it slips), at least ``bristle_atol``, so that
    the friction force is controlled to ``bristle_rtol mu_s F_n`` whatever the contact's load.

    Returns ``(status, refresh)``: a status code (``OK``, ``TUNNELLING``, ``PAIR_OVERFLOW``;
    ``fail`` then holds time, node, other node and depth) and whether ``y`` changed in a way
    that changes ``f(t, y)`` (so the stepper must re-evaluate its first stage). The free bodies'
    quaternions are brought back to unit length first (a change at the level of the step's
    error, which does not call for re-evaluating the first stage). ``extended`` None (the paper's
    net, steppers/drive.py: no free body, no line) compiles neither the quaternions' nor the
    closing mechanism's part.
    """
    n = system.node_count
    s_count = system.slots_per_node
    if extended is not None:
        if system.body_count > 0:
            normalise_orientations(y, system)
    bristle_at = bristle_offset(n)
    reset_at = energy_offset(n, s_count) + ENERGY_BRISTLE_RESET
    refresh = False
    current = 0
    for d in range(system.debris_type.shape[0]):
        for i in range(n):
            for f in range(system.debris_slot_count[d]):
                k = slot_index(i, s_count, system.debris_slot_offset[d], f)
                delta = work.slot_delta[k]
                b = bristle_at + 3 * k
                if delta > 0.0:
                    current += 1
                    fn = work.slot_fn[k]
                    if not mem.slot_active[k]:
                        ddot = work.slot_ddot[k]
                        v0 = ddot if ddot > 0.0 else 0.0
                        mem.slot_active[k] = 1
                        mem.slot_v0[k] = v0
                        mem.slot_lambda[k] = hysteresis_lambda(system.normal_model,
                                                               system.slot_alpha[i, d],
                                                               system.slot_kbar[i, d], v0)
                        onset = _crossing(t, t_prev, delta, ddot)
                        mem.slot_onset[k] = onset
                        mem.slot_face[k] = work.slot_face[k]
                        mem.slot_peak_force[k] = fn
                        mem.slot_peak_time[k] = t
                        _note_point(t, y, system, mem, work, i, d, k, extended)
                        mem.stats[STAT_BEGUN] += 1
                        first = mem.events[EVENT_FIRST_CONTACT]
                        if math.isnan(first) or onset < first:
                            mem.events[EVENT_FIRST_CONTACT] = onset
                    elif fn > mem.slot_peak_force[k]:
                        mem.slot_peak_force[k] = fn
                        mem.slot_peak_time[k] = t
                    if system.friction_model == FRICTION_NONE:
                        continue
                    nx, ny, nz = (work.slot_normal[k, 0], work.slot_normal[k, 1],
                                  work.slot_normal[k, 2])
                    kt = tangential_law(system.friction_model, system.node_radius[i], delta,
                                        system.slot_gstar[i, d], system.slot_kb[i, d],
                                        system.slot_cb[i, d])[0]
                    before = y[b] * y[b] + y[b + 1] * y[b + 1] + y[b + 2] * y[b + 2]
                    vtx, vty, vtz = work.slot_vt[k, 0], work.slot_vt[k, 1], work.slot_vt[k, 2]
                    vt = math.sqrt(vtx * vtx + vty * vty + vtz * vtz)
                    if work.slot_slip[k] == 1 and vt > 0.0:
                        # slip reset s = s_max v_t/|v_t|
                        g = work.slot_mufn[k] / kt / vt
                        y[b] = g * vtx
                        y[b + 1] = g * vty
                        y[b + 2] = g * vtz
                        if system.friction_model == JOHNSON or \
                                system.friction_model == BRISTLE_UNDAMPED:
                            refresh = True
                    else:
                        sn = y[b] * nx + y[b + 1] * ny + y[b + 2] * nz
                        y[b] -= sn * nx
                        y[b + 1] -= sn * ny
                        y[b + 2] -= sn * nz
                    after = y[b] * y[b] + y[b + 1] * y[b + 1] + y[b + 2] * y[b + 2]
                    y[reset_at] += 0.5 * kt * (after - before)
                    atol[b: b + 3] = max(system.bristle_atol,
                                         system.bristle_rtol * system.slot_mu_s[i, d] * fn / kt)
                elif mem.slot_active[k]:
                    ddot = work.slot_ddot[k]
                    v0 = mem.slot_v0[k]
                    exit_ratio = -ddot / v0 if (v0 > 0.0 and math.isfinite(delta)) else math.nan
                    _log(mem, i + 1, -mem.slot_face[k], d, mem.slot_onset[k],
                         _crossing(t, t_prev, delta, ddot), v0,
                         1.0 - system.slot_alpha[i, d] * v0, exit_ratio,
                         mem.slot_peak_force[k], mem.slot_peak_time[k], mem.slot_point[k, 0],
                         mem.slot_point[k, 1], mem.slot_point[k, 2])
                    mem.slot_active[k] = 0
                    if system.friction_model != FRICTION_NONE:
                        # the bristle and its stored energy go with the contact
                        kt = system.slot_kb[i, d] if system.friction_model != JOHNSON else 0.0
                        y[reset_at] -= 0.5 * kt * (y[b] * y[b] + y[b + 1] * y[b + 1]
                                                   + y[b + 2] * y[b + 2])
                    y[b] = 0.0
                    y[b + 1] = 0.0
                    y[b + 2] = 0.0
                    atol[b: b + 3] = system.bristle_atol
    status = OK
    if system.self_contact:
        found = work.ints[INT_PAIR_COUNT]
        capacity = work.pair_i.shape[0]
        if found > capacity:
            fail[FAIL_TIME] = t
            fail[FAIL_WHERE] = found
            fail[FAIL_OTHER] = capacity
            return PAIR_OVERFLOW, refresh
        current += found
        _merge_pairs(t, t_prev, y, found, system, mem, work)
        if not refresh_candidates(y, system, mem, work):
            fail[FAIL_TIME] = t
            fail[FAIL_WHERE] = mem.candidate_i.shape[0]
            fail[FAIL_OTHER] = mem.candidate_i.shape[0]
            return PAIR_OVERFLOW, refresh
    mem.stats[STAT_CURRENT] = current
    if current > mem.stats[STAT_MOST]:
        mem.stats[STAT_MOST] = current
    _closure_events(t, y, system, mem, extended)
    if extended is not None:
        closing_events(t, y, system, mem.events)
    if work.scalars[SCALAR_TUNNEL_RATIO] > 1.0:
        fail[FAIL_TIME] = t
        fail[FAIL_WHERE] = work.ints[INT_TUNNEL_NODE]
        fail[FAIL_OTHER] = work.ints[INT_TUNNEL_OTHER]
        fail[FAIL_VALUE] = work.scalars[SCALAR_TUNNEL_DEPTH]
        if system.tunnelling_is_error:
            status = TUNNELLING
    return status, refresh


@kernel
def _sort_order(keys, order, count):
    """``order[:count]`` = indices sorting ``keys[:count]`` (insertion sort, in place: the
    pairs come grouped by their first node, so this is close to linear)."""
    for p in range(count):
        order[p] = p
    for a in range(1, count):
        item = order[a]
        key = keys[item]
        b = a - 1
        while b >= 0 and keys[order[b]] > key:
            order[b + 1] = order[b]
            b -= 1
        order[b + 1] = item


@kernel
def _merge_pairs(t, t_prev, y, found, system, mem, work):
    """Replace the memory's sorted pair list by the pairs in contact now, carrying over the
    memory of continuing contacts, registering new ones and logging the ended ones."""
    n = system.node_count
    pos = y[: velocity_offset(n)].reshape((n, 3))
    vel = y[velocity_offset(n): bristle_offset(n)].reshape((n, 3))
    keys = work.merge_key
    order = work.merge_order
    for p in range(found):
        keys[p] = work.pair_i[p] * n + work.pair_j[p]
    _sort_order(keys, order, found)
    old_count = mem.pair_count[0]
    new = work.merge_float  # columns: v0, lambda, onset, peak force, peak time
    new_keys = work.merge_new_key
    seen = work.merge_seen
    for o in range(old_count):
        seen[o] = False
    for q in range(found):
        p = order[q]
        key = keys[p]
        new_keys[q] = key
        i = work.pair_i[p]
        j = work.pair_j[p]
        fn = work.pair_fn[p]
        lo = find_pair(mem.pair_key, old_count, key)
        if lo >= 0:
            seen[lo] = True
            new[q, 0] = mem.pair_v0[lo]
            new[q, 1] = mem.pair_lambda[lo]
            new[q, 2] = mem.pair_onset[lo]
            if fn > mem.pair_peak_force[lo]:
                new[q, 3] = fn
                new[q, 4] = t
            else:
                new[q, 3] = mem.pair_peak_force[lo]
                new[q, 4] = mem.pair_peak_time[lo]
        else:
            ddot = work.pair_ddot[p]
            v0 = ddot if ddot > 0.0 else 0.0
            mi = system.node_material[i]
            mj = system.node_material[j]
            kbar = pair_hertz_stiffness(system, i, j)
            new[q, 0] = v0
            new[q, 1] = hysteresis_lambda(system.normal_model, system.pair_alpha[mi, mj], kbar,
                                          v0)
            new[q, 2] = _crossing(t, t_prev, work.pair_delta[p], ddot)
            new[q, 3] = fn
            new[q, 4] = t
            mem.stats[STAT_BEGUN] += 1
    for o in range(old_count):
        if seen[o]:
            continue
        key = mem.pair_key[o]
        i = key // n
        j = key % n
        dx = pos[j, 0] - pos[i, 0]
        dy = pos[j, 1] - pos[i, 1]
        dz = pos[j, 2] - pos[i, 2]
        dist = math.sqrt(dx * dx + dy * dy + dz * dz)
        delta = system.node_radius[i] + system.node_radius[j] - dist
        ddot = -((vel[j, 0] - vel[i, 0]) * dx + (vel[j, 1] - vel[i, 1]) * dy
                 + (vel[j, 2] - vel[i, 2]) * dz) / dist
        v0 = mem.pair_v0[o]
        alpha = system.pair_alpha[system.node_material[i], system.node_material[j]]
        _log(mem, i + 1, j + 1, -1, mem.pair_onset[o], _crossing(t, t_prev, delta, ddot), v0,
             1.0 - alpha * v0, -ddot / v0 if v0 > 0.0 else math.nan, mem.pair_peak_force[o],
             mem.pair_peak_time[o], math.nan, math.nan, math.nan)
    for q in range(found):
        mem.pair_key[q] = new_keys[q]
        mem.pair_v0[q] = new[q, 0]
        mem.pair_lambda[q] = new[q, 1]
        mem.pair_onset[q] = new[q, 2]
        mem.pair_peak_force[q] = new[q, 3]
        mem.pair_peak_time[q] = new[q, 4]
    mem.pair_count[0] = found


@kernel
def refresh_candidates(y, system, mem, work):
    """Find the candidate pairs for self-contact again (:func:`find_candidates`) when a node
    has moved so far since the last search that, within one more step, a pair outside the
    candidates could touch.

    Candidates are pairs closer than ``(1 + skin) (R_i + R_j)``. The stepper moves each node
    ``i`` at most ``f R_i`` per step (``f = step_displacement``), so a pair outside the
    candidates cannot touch while every node has moved less than ``(skin - 2 f) R_i`` since the
    search. Returns False on overflow.
    """
    limit = system.skin - 2.0 * system.step_displacement
    for i in range(system.node_count):
        dx = y[3 * i] - mem.candidate_origin[i, 0]
        dy = y[3 * i + 1] - mem.candidate_origin[i, 1]
        dz = y[3 * i + 2] - mem.candidate_origin[i, 2]
        reach = limit * system.node_radius[i]
        if dx * dx + dy * dy + dz * dz >= reach * reach:
            return find_candidates(y, system, mem, work)
    return True


@kernel
def find_candidates(y, system, mem, work):
    """The candidate pairs for self-contact at ``y`` (:func:`refresh_candidates`), by the
    broad phase; returns False on overflow."""
    n = system.node_count
    pos = y[: velocity_offset(n)].reshape((n, 3))
    count = find_contacts(pos, system.node_radius, 1.0 + system.skin, system.cell_size,
                          work.node_cell, work.node_hash, work.bucket_start, work.bucket_nodes,
                          mem.candidate_i, mem.candidate_j)
    for i in range(n):
        for c in range(3):
            mem.candidate_origin[i, c] = pos[i, c]
    if count > mem.candidate_i.shape[0]:
        mem.candidate_count[0] = mem.candidate_i.shape[0]
        return False
    mem.candidate_count[0] = count
    return True


@kernel
def _closure_events(t, y, system, mem, extended):
    """Closure: first instant all four corner masses are within ``closure_radius`` of the
    debris axis; re-opening: first instant after closure all are beyond ``reopen_radius``
    (docs/model.md §12)."""
    d = system.closure_debris
    if d < 0:
        return
    cx, cy, cz, ax, ay, az = debris_pose(system, d, t, y, extended)
    inside = 0
    outside = 0
    for c in range(4):
        i = system.corner_mass[c]
        wx = y[3 * i] - cx
        wy = y[3 * i + 1] - cy
        wz = y[3 * i + 2] - cz
        z = wx * ax + wy * ay + wz * az
        rx = wx - z * ax
        ry = wy - z * ay
        rz = wz - z * az
        r = math.sqrt(rx * rx + ry * ry + rz * rz)
        if r < system.closure_radius:
            inside += 1
        if r > system.reopen_radius:
            outside += 1
    if math.isnan(mem.events[EVENT_CLOSURE]):
        if inside == 4:
            mem.events[EVENT_CLOSURE] = t
    elif math.isnan(mem.events[EVENT_REOPEN]) and outside == 4:
        mem.events[EVENT_REOPEN] = t
