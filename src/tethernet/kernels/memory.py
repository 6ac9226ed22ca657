"""Per-contact memory, updated only between accepted steps (SPEC 10).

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

from . import kernel

from .laws import BRISTLE_UNDAMPED, FRICTION_NONE, JOHNSON, hysteresis_lambda, tangential_law
from .broadphase import find_contacts
from .rhs import find_pair, pair_hertz_stiffness
from .state import (INT_PAIR_COUNT, INT_TUNNEL_NODE, INT_TUNNEL_OTHER, SCALAR_TUNNEL_DEPTH,
                    SCALAR_TUNNEL_RATIO)

OK = 0
TUNNELLING = -3
PAIR_OVERFLOW = -4


@kernel
def _log(mem, a, b, debris, onset, end, v0, restitution, exit_ratio, peak, peak_time):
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
    mem.log_count[0] = c + 1


@kernel
def _crossing(t, t_prev, delta, ddot):
    """Time where the linearised ``delta(t')`` crosses zero, clamped to ``[t_prev, t]``."""
    if math.isfinite(delta) and ddot != 0.0:
        tc = t - delta / ddot
        return min(max(tc, t_prev), t)
    return t


@kernel
def active_contact_count(sys, mem):
    count = mem.pair_count[0]
    for k in range(mem.slot_active.shape[0]):
        count += mem.slot_active[k]
    return count


@kernel
def update_memory(t, t_prev, y, sys, mem, work, fail, atol):
    """Update the contact memory after the accepted step ``t_prev -> t``, and the absolute
    tolerance ``atol`` of each contact's bristle deflection: ``bristle_rtol`` of its own scale
    ``mu_s F_n / k_t`` (the deflection at which it slips), at least ``bristle_atol``, so that
    the friction force is controlled to ``bristle_rtol mu_s F_n`` whatever the contact's load.

    Returns ``(status, refresh)``: a status code (``OK``, ``TUNNELLING``, ``PAIR_OVERFLOW``;
    ``fail`` then holds time, node, other node and depth) and whether ``y`` changed in a way
    that changes ``f(t, y)`` (so the stepper must re-evaluate its first stage).
    """
    n = sys.node_count
    s_count = sys.slots_per_node
    bristle_at = 6 * n
    reset_at = bristle_at + 3 * n * s_count + 3  # the bristle reset work, J
    refresh = False
    current = 0
    for d in range(sys.debris_type.shape[0]):
        for i in range(n):
            for f in range(sys.debris_slot_count[d]):
                k = i * s_count + sys.debris_slot_offset[d] + f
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
                        mem.slot_lambda[k] = hysteresis_lambda(sys.normal_model,
                                                               sys.slot_alpha[i, d],
                                                               sys.slot_kbar[i, d], v0)
                        onset = _crossing(t, t_prev, delta, ddot)
                        mem.slot_onset[k] = onset
                        mem.slot_face[k] = work.slot_face[k]
                        mem.slot_peak_force[k] = fn
                        mem.slot_peak_time[k] = t
                        mem.stats[0] += 1
                        if math.isnan(mem.events[0]) or onset < mem.events[0]:
                            mem.events[0] = onset
                    elif fn > mem.slot_peak_force[k]:
                        mem.slot_peak_force[k] = fn
                        mem.slot_peak_time[k] = t
                    if sys.friction_model == FRICTION_NONE:
                        continue
                    nx, ny, nz = (work.slot_normal[k, 0], work.slot_normal[k, 1],
                                  work.slot_normal[k, 2])
                    kt = tangential_law(sys.friction_model, sys.node_radius[i], delta,
                                        sys.slot_gstar[i, d], sys.slot_kb[i, d],
                                        sys.slot_cb[i, d])[0]
                    before = y[b] * y[b] + y[b + 1] * y[b + 1] + y[b + 2] * y[b + 2]
                    vtx, vty, vtz = work.slot_vt[k, 0], work.slot_vt[k, 1], work.slot_vt[k, 2]
                    vt = math.sqrt(vtx * vtx + vty * vty + vtz * vtz)
                    if work.slot_slip[k] == 1 and vt > 0.0:
                        # slip reset s = s_max v_t/|v_t|
                        g = work.slot_mufn[k] / kt / vt
                        y[b] = g * vtx
                        y[b + 1] = g * vty
                        y[b + 2] = g * vtz
                        if sys.friction_model == JOHNSON or \
                                sys.friction_model == BRISTLE_UNDAMPED:
                            refresh = True
                    else:
                        sn = y[b] * nx + y[b + 1] * ny + y[b + 2] * nz
                        y[b] -= sn * nx
                        y[b + 1] -= sn * ny
                        y[b + 2] -= sn * nz
                    after = y[b] * y[b] + y[b + 1] * y[b + 1] + y[b + 2] * y[b + 2]
                    y[reset_at] += 0.5 * kt * (after - before)
                    atol[b: b + 3] = max(sys.bristle_atol,
                                         sys.bristle_rtol * sys.slot_mu_s[i, d] * fn / kt)
                elif mem.slot_active[k]:
                    ddot = work.slot_ddot[k]
                    v0 = mem.slot_v0[k]
                    exit_ratio = -ddot / v0 if (v0 > 0.0 and math.isfinite(delta)) else math.nan
                    _log(mem, i + 1, -mem.slot_face[k], d, mem.slot_onset[k],
                         _crossing(t, t_prev, delta, ddot), v0,
                         1.0 - sys.slot_alpha[i, d] * v0, exit_ratio,
                         mem.slot_peak_force[k], mem.slot_peak_time[k])
                    mem.slot_active[k] = 0
                    if sys.friction_model != FRICTION_NONE:
                        # the bristle and its stored energy go with the contact
                        kt = sys.slot_kb[i, d] if sys.friction_model != JOHNSON else 0.0
                        y[reset_at] -= 0.5 * kt * (y[b] * y[b] + y[b + 1] * y[b + 1]
                                                   + y[b + 2] * y[b + 2])
                    y[b] = 0.0
                    y[b + 1] = 0.0
                    y[b + 2] = 0.0
                    atol[b: b + 3] = sys.bristle_atol
    status = OK
    if sys.self_contact:
        found = work.ints[INT_PAIR_COUNT]
        capacity = work.pair_i.shape[0]
        if found > capacity:
            fail[0] = t
            fail[1] = found
            fail[2] = capacity
            return PAIR_OVERFLOW, refresh
        current += found
        _merge_pairs(t, t_prev, y, found, sys, mem, work)
        if not refresh_candidates(y, sys, mem, work):
            fail[0] = t
            fail[1] = mem.candidate_i.shape[0]
            fail[2] = mem.candidate_i.shape[0]
            return PAIR_OVERFLOW, refresh
    mem.stats[2] = current
    if current > mem.stats[1]:
        mem.stats[1] = current
    _closure_events(t, y, sys, mem)
    if work.scalars[SCALAR_TUNNEL_RATIO] > 1.0:
        fail[0] = t
        fail[1] = work.ints[INT_TUNNEL_NODE]
        fail[2] = work.ints[INT_TUNNEL_OTHER]
        fail[3] = work.scalars[SCALAR_TUNNEL_DEPTH]
        if sys.tunnelling_is_error:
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
def _merge_pairs(t, t_prev, y, found, sys, mem, work):
    """Replace the memory's sorted pair list by the pairs in contact now, carrying over the
    memory of continuing contacts, registering new ones and logging the ended ones."""
    n = sys.node_count
    pos = y[: 3 * n].reshape((n, 3))
    vel = y[3 * n: 6 * n].reshape((n, 3))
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
            mi = sys.node_material[i]
            mj = sys.node_material[j]
            kbar = pair_hertz_stiffness(sys, i, j)
            new[q, 0] = v0
            new[q, 1] = hysteresis_lambda(sys.normal_model, sys.pair_alpha[mi, mj], kbar, v0)
            new[q, 2] = _crossing(t, t_prev, work.pair_delta[p], ddot)
            new[q, 3] = fn
            new[q, 4] = t
            mem.stats[0] += 1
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
        delta = sys.node_radius[i] + sys.node_radius[j] - dist
        ddot = -((vel[j, 0] - vel[i, 0]) * dx + (vel[j, 1] - vel[i, 1]) * dy
                 + (vel[j, 2] - vel[i, 2]) * dz) / dist
        v0 = mem.pair_v0[o]
        alpha = sys.pair_alpha[sys.node_material[i], sys.node_material[j]]
        _log(mem, i + 1, j + 1, -1, mem.pair_onset[o], _crossing(t, t_prev, delta, ddot), v0,
             1.0 - alpha * v0, -ddot / v0 if v0 > 0.0 else math.nan, mem.pair_peak_force[o],
             mem.pair_peak_time[o])
    for q in range(found):
        mem.pair_key[q] = new_keys[q]
        mem.pair_v0[q] = new[q, 0]
        mem.pair_lambda[q] = new[q, 1]
        mem.pair_onset[q] = new[q, 2]
        mem.pair_peak_force[q] = new[q, 3]
        mem.pair_peak_time[q] = new[q, 4]
    mem.pair_count[0] = found


@kernel
def refresh_candidates(y, sys, mem, work):
    """Find the candidate pairs for self-contact again (:func:`find_candidates`) when a node
    has moved so far since the last search that, within one more step, a pair outside the
    candidates could touch.

    Candidates are pairs closer than ``(1 + skin) (R_i + R_j)``. The stepper moves each node
    ``i`` at most ``f R_i`` per step (``f = step_displacement``), so a pair outside the
    candidates cannot touch while every node has moved less than ``(skin - 2 f) R_i`` since the
    search. Returns False on overflow.
    """
    limit = sys.skin - 2.0 * sys.step_displacement
    for i in range(sys.node_count):
        dx = y[3 * i] - mem.candidate_origin[i, 0]
        dy = y[3 * i + 1] - mem.candidate_origin[i, 1]
        dz = y[3 * i + 2] - mem.candidate_origin[i, 2]
        reach = limit * sys.node_radius[i]
        if dx * dx + dy * dy + dz * dz >= reach * reach:
            return find_candidates(y, sys, mem, work)
    return True


@kernel
def find_candidates(y, sys, mem, work):
    """The candidate pairs for self-contact at ``y`` (:func:`refresh_candidates`), by the
    broad phase; returns False on overflow."""
    n = sys.node_count
    pos = y[: 3 * n].reshape((n, 3))
    count = find_contacts(pos, sys.node_radius, 1.0 + sys.skin, sys.cell_size, work.node_cell,
                          work.node_hash, work.bucket_start, work.bucket_nodes,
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
def _closure_events(t, y, sys, mem):
    """Closure: first instant all four corner masses are within ``closure_radius`` of the
    debris axis; re-opening: first instant after closure all are beyond ``reopen_radius``
    (SPEC 12)."""
    d = sys.closure_debris
    if d < 0:
        return
    inside = 0
    outside = 0
    for c in range(4):
        i = sys.corner_mass[c]
        wx = y[3 * i] - sys.debris_center[d, 0]
        wy = y[3 * i + 1] - sys.debris_center[d, 1]
        wz = y[3 * i + 2] - sys.debris_center[d, 2]
        z = wx * sys.debris_axis[d, 0] + wy * sys.debris_axis[d, 1] + wz * sys.debris_axis[d, 2]
        rx = wx - z * sys.debris_axis[d, 0]
        ry = wy - z * sys.debris_axis[d, 1]
        rz = wz - z * sys.debris_axis[d, 2]
        r = math.sqrt(rx * rx + ry * ry + rz * rz)
        if r < sys.closure_radius:
            inside += 1
        if r > sys.reopen_radius:
            outside += 1
    if math.isnan(mem.events[1]):
        if inside == 4:
            mem.events[1] = t
    elif math.isnan(mem.events[2]) and outside == 4:
        mem.events[2] = t
