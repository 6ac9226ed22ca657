"""The right-hand side of the equations of motion (SPEC 5, paper Eq. 4).

``rhs(t, y, dydt, sys, mem, work)`` is a pure function of ``(t, y, mem)``: it writes ``dydt``
and per-evaluation outputs into ``work`` and never changes ``mem``.
"""

import math

from . import kernel

from .geometry import debris_contact, debris_gap_bound
from .laws import (FRICTION_NONE, LINEAR, bristle_force, hysteresis_lambda, normal_force,
                   tangential_law)
from .state import (INT_NEW_A, INT_NEW_B, INT_NEW_KIND, INT_PAIR_COUNT, INT_TUNNEL_NODE,
                    INT_TUNNEL_OTHER, SCALAR_CONTACT_ENERGY, SCALAR_NEW_RATIO,
                    SCALAR_TUNNEL_DEPTH, SCALAR_TUNNEL_RATIO)
from .threads import add_pair_force, thread_forces, thread_forces_parallel


@kernel(inline="always")
def external_forces(t, pos_count, vel, sys, force):
    """Add gravity ``m g`` and the applied forces active at ``t``; return their power (W)."""
    gx, gy, gz = sys.gravity[0], sys.gravity[1], sys.gravity[2]
    power = 0.0
    if gx != 0.0 or gy != 0.0 or gz != 0.0:
        for i in range(pos_count):
            m = sys.node_mass[i]
            force[i, 0] += m * gx
            force[i, 1] += m * gy
            force[i, 2] += m * gz
            power += m * (gx * vel[i, 0] + gy * vel[i, 1] + gz * vel[i, 2])
    for a in range(sys.force_node.shape[0]):
        if sys.force_start[a] <= t < sys.force_end[a]:
            i = sys.force_node[a]
            dt = t - sys.force_start[a]
            fx = sys.force_value[a, 0] + sys.force_rate[a, 0] * dt
            fy = sys.force_value[a, 1] + sys.force_rate[a, 1] * dt
            fz = sys.force_value[a, 2] + sys.force_rate[a, 2] * dt
            force[i, 0] += fx
            force[i, 1] += fy
            force[i, 2] += fz
            power += fx * vel[i, 0] + fy * vel[i, 1] + fz * vel[i, 2]
    return power


@kernel(inline="always")
def _note_penetration(scalars, ints, delta, radius, node, other):
    """Keep the deepest penetration relative to the radius (a tunnelling check).

    Takes ``work.scalars`` and ``work.ints``, not ``work``: a named tuple passed to a function
    inside a loop is copied whole on every evaluation of the enclosing function.
    """
    ratio = delta / radius
    if ratio > scalars[SCALAR_TUNNEL_RATIO]:
        scalars[SCALAR_TUNNEL_RATIO] = ratio
        scalars[SCALAR_TUNNEL_DEPTH] = delta
        ints[INT_TUNNEL_NODE] = node
        ints[INT_TUNNEL_OTHER] = other


@kernel(inline="always")
def debris_forces(pos, vel, y, dydt, bristle_at, sys, mem, work, friction):
    """Normal and friction forces of every node-debris contact slot (SPEC 6-8).

    Writes the bristle deflection rates into ``dydt`` and the slot outputs into ``work``;
    returns the power dissipated by these contacts (W). ``friction = False`` leaves the
    friction out (force, power and bristle rates; the slots' friction outputs stay unset):
    the semi-implicit stepper applies it itself (semi_implicit.py).
    """
    n = sys.node_count
    s_count = sys.slots_per_node
    power = 0.0
    for k in range(n * s_count):
        work.slot_delta[k] = -math.inf
        work.slot_fn[k] = 0.0
        work.slot_slip[k] = -1
        b = bristle_at + 3 * k
        dydt[b] = 0.0
        dydt[b + 1] = 0.0
        dydt[b + 2] = 0.0
    for d in range(sys.debris_type.shape[0]):
        dtype = sys.debris_type[d]
        cx, cy, cz = sys.debris_center[d, 0], sys.debris_center[d, 1], sys.debris_center[d, 2]
        ax, ay, az = sys.debris_axis[d, 0], sys.debris_axis[d, 1], sys.debris_axis[d, 2]
        rc = sys.debris_radius[d]
        hh = sys.debris_half_height[d]
        for i in range(n):
            px, py, pz = pos[i, 0], pos[i, 1], pos[i, 2]
            radius = sys.node_radius[i]
            # far from the body: no slot can touch (the margin keeps the slot's gap and rate
            # up to date just after a contact ends, for the event log)
            if debris_gap_bound(dtype, px, py, pz, cx, cy, cz, ax, ay, az, rc, hh) > 2.0 * radius:
                continue
            for f in range(sys.debris_slot_count[d]):
                k = i * s_count + sys.debris_slot_offset[d] + f
                delta, nx, ny, nz, face = debris_contact(dtype, sys.geometry_mode, f, px, py,
                                                         pz, radius, cx, cy, cz, ax, ay, az,
                                                         rc, hh)
                work.slot_delta[k] = delta
                vx, vy, vz = vel[i, 0], vel[i, 1], vel[i, 2]
                vn = vx * nx + vy * ny + vz * nz
                ddot = -vn
                work.slot_ddot[k] = ddot
                if delta <= 0.0:
                    continue
                work.slot_normal[k, 0] = nx
                work.slot_normal[k, 1] = ny
                work.slot_normal[k, 2] = nz
                work.slot_face[k] = face
                _note_penetration(work.scalars, work.ints, delta, radius, i, -1)
                kbar = sys.slot_kbar[i, d]
                if mem.slot_active[k]:
                    lam = mem.slot_lambda[k]
                else:
                    v0 = ddot if ddot > 0.0 else 0.0
                    lam = hysteresis_lambda(sys.normal_model, sys.slot_alpha[i, d], kbar, v0)
                    ratio = delta / radius
                    if ratio > work.scalars[SCALAR_NEW_RATIO]:
                        work.scalars[SCALAR_NEW_RATIO] = ratio
                        work.ints[INT_NEW_KIND] = 0
                        work.ints[INT_NEW_A] = k
                fn, fel, eel = normal_force(sys.normal_model, delta, ddot, kbar, lam,
                                            sys.hertz_exponent, sys.slot_k_lin[i, d],
                                            sys.slot_c_lin[i, d])
                work.slot_fn[k] = fn
                work.scalars[SCALAR_CONTACT_ENERGY] += eel
                power += (fn - fel) * ddot
                fx = fn * nx
                fy = fn * ny
                fz = fn * nz
                if friction and sys.friction_model != FRICTION_NONE:
                    vtx = vx - vn * nx
                    vty = vy - vn * ny
                    vtz = vz - vn * nz
                    b = bristle_at + 3 * k
                    # the bristle lies in the tangent plane: project it as the normal turns
                    sx, sy, sz = y[b], y[b + 1], y[b + 2]
                    sn = sx * nx + sy * ny + sz * nz
                    sx -= sn * nx
                    sy -= sn * ny
                    sz -= sn * nz
                    kt, ct = tangential_law(sys.friction_model, radius, delta,
                                            sys.slot_gstar[i, d], sys.slot_kb[i, d],
                                            sys.slot_cb[i, d])
                    ftx, fty, ftz, sdx, sdy, sdz, slip, mu = bristle_force(
                        sx, sy, sz, vtx, vty, vtz, fn, sys.slot_mu_s[i, d], sys.slot_mu_k[i, d],
                        sys.velocity_threshold, kt, ct)
                    dydt[b] = sdx
                    dydt[b + 1] = sdy
                    dydt[b + 2] = sdz
                    # dissipation = -F_t . v_t minus the rate of the bristle's elastic energy
                    power -= ftx * vtx + fty * vty + ftz * vtz
                    power -= kt * (sx * sdx + sy * sdy + sz * sdz)
                    work.scalars[SCALAR_CONTACT_ENERGY] += 0.5 * kt * (sx * sx + sy * sy
                                                                      + sz * sz)
                    work.slot_slip[k] = 1 if slip else 0
                    work.slot_mufn[k] = mu * fn
                    work.slot_vt[k, 0] = vtx
                    work.slot_vt[k, 1] = vty
                    work.slot_vt[k, 2] = vtz
                    work.slot_ft[k, 0] = ftx
                    work.slot_ft[k, 1] = fty
                    work.slot_ft[k, 2] = ftz
                    fx += ftx
                    fy += fty
                    fz += ftz
                work.force[i, 0] += fx
                work.force[i, 1] += fy
                work.force[i, 2] += fz
    return power


@kernel(inline="always")
def pair_hertz_stiffness(sys, i, j):
    """``kbar = 4/3 sqrt(R_eq) E* f`` of the node pair ``i, j`` (Eqs. 14-15), ``R_eq =
    R_i R_j / (R_i + R_j)``, ``f`` the smaller of the nodes' stiffness factors (SPEC 7)."""
    ri = sys.node_radius[i]
    rj = sys.node_radius[j]
    factor = min(sys.node_stiffness_factor[i], sys.node_stiffness_factor[j])
    return (4.0 / 3.0 * math.sqrt(ri * rj / (ri + rj))
            * sys.pair_estar[sys.node_material[i], sys.node_material[j]] * factor)


@kernel(inline="always")
def pair_linear_law(sys, kbar, i, j):
    """The linear model's ``(k_c, c)`` for the node pair ``i, j`` (Eq. 10): the Hertz
    stiffness's secant at ``2/3 delta_max``, damping ratio ``linear_damping_ratio`` on the
    reduced mass."""
    k_lin = kbar * (2.0 * sys.linear_delta_max / 3.0) ** (sys.hertz_exponent - 1.0)
    m_red = sys.node_mass[i] * sys.node_mass[j] / (sys.node_mass[i] + sys.node_mass[j])
    return k_lin, 2.0 * sys.linear_damping_ratio * math.sqrt(m_red * k_lin)


@kernel
def find_pair(keys, count, key):
    """Index of ``key`` in the sorted ``keys[:count]``, or -1."""
    lo = 0
    hi = count
    while lo < hi:
        mid = (lo + hi) // 2
        if keys[mid] < key:
            lo = mid + 1
        else:
            hi = mid
    if lo < count and keys[lo] == key:
        return lo
    return -1


@kernel(inline="always")
def self_contact_forces(pos, vel, sys, mem, work):
    """Frictionless sphere-sphere contact among all nodes (Eqs. 7-9, 14-15); returns the
    dissipated power (W).

    Only the memory's candidate pairs (closer than ``(1 + skin)(R_i + R_j)`` when found, see
    :func:`memory.refresh_candidates`) are tested; the candidates are refreshed before any node
    can have moved far enough for a pair outside them to touch, so the result is the same as
    testing every pair. The pairs in contact go to ``work.pair_*``.
    """
    n = sys.node_count
    capacity = work.pair_i.shape[0]
    count = 0
    power = 0.0
    n_exp = sys.hertz_exponent
    for c in range(mem.candidate_count[0]):
        i = mem.candidate_i[c]
        j = mem.candidate_j[c]
        dx = pos[j, 0] - pos[i, 0]
        dy = pos[j, 1] - pos[i, 1]
        dz = pos[j, 2] - pos[i, 2]
        ri = sys.node_radius[i]
        rj = sys.node_radius[j]
        reach = ri + rj
        dist2 = dx * dx + dy * dy + dz * dz
        if dist2 >= reach * reach:
            continue
        p = count
        count += 1
        if p >= capacity:
            continue
        work.pair_i[p] = i
        work.pair_j[p] = j
        dist = math.sqrt(dist2)
        if dist > 0.0:
            nx, ny, nz = dx / dist, dy / dist, dz / dist
        else:
            nx, ny, nz = 0.0, 0.0, 1.0
        delta = ri + rj - dist
        ddot = -((vel[j, 0] - vel[i, 0]) * nx + (vel[j, 1] - vel[i, 1]) * ny
                 + (vel[j, 2] - vel[i, 2]) * nz)
        work.pair_delta[p] = delta
        work.pair_ddot[p] = ddot
        _note_penetration(work.scalars, work.ints, delta, min(ri, rj), i, j)
        mi = sys.node_material[i]
        mj = sys.node_material[j]
        kbar = pair_hertz_stiffness(sys, i, j)
        idx = find_pair(mem.pair_key, mem.pair_count[0], i * n + j)
        if idx >= 0:
            lam = mem.pair_lambda[idx]
        else:
            v0 = ddot if ddot > 0.0 else 0.0
            lam = hysteresis_lambda(sys.normal_model, sys.pair_alpha[mi, mj], kbar, v0)
            ratio = delta / min(ri, rj)
            if ratio > work.scalars[SCALAR_NEW_RATIO]:
                work.scalars[SCALAR_NEW_RATIO] = ratio
                work.ints[INT_NEW_KIND] = 1
                work.ints[INT_NEW_A] = i
                work.ints[INT_NEW_B] = j
        k_lin = 0.0
        c_lin = 0.0
        if sys.normal_model == LINEAR:
            k_lin, c_lin = pair_linear_law(sys, kbar, i, j)
        fn, fel, eel = normal_force(sys.normal_model, delta, ddot, kbar, lam, n_exp, k_lin,
                                    c_lin)
        work.pair_fn[p] = fn
        work.scalars[SCALAR_CONTACT_ENERGY] += eel
        power += (fn - fel) * ddot
        add_pair_force(work.force, j, i, fn * nx, fn * ny, fn * nz)
    work.ints[INT_PAIR_COUNT] = count
    return power


@kernel(inline="always")
def equations_of_motion(t, y, dydt, sys, mem, work, friction, parallel):
    """``dy/dt`` of the net: ``m_i a_i = sum of thread, external and contact forces``, the
    friction forces left out where ``friction`` is False; the thread forces on all cores
    unless ``parallel`` is None (a compile-time switch, see ``kernels/__init__.py``)."""
    n = sys.node_count
    pos = y[: 3 * n].reshape((n, 3))
    vel = y[3 * n: 6 * n].reshape((n, 3))
    force = work.force
    force[:, :] = 0.0
    work.scalars[SCALAR_NEW_RATIO] = 0.0
    work.scalars[SCALAR_TUNNEL_RATIO] = 0.0
    work.scalars[SCALAR_CONTACT_ENERGY] = 0.0
    work.ints[INT_PAIR_COUNT] = 0
    # with dopri5-rkc the threads' damping is a separate sub-flow (damping.py)
    beta = 0.0 if sys.damping_split else sys.beta
    if parallel is not None:
        p_thread = thread_forces_parallel(
            pos, vel, sys.thread_i, sys.thread_j, sys.thread_rest_length, sys.thread_stiffness,
            beta, sys.thread_class, sys.class_start, sys.node_part, work.part_power, force,
            work.tension)
    else:
        p_thread = thread_forces(pos, vel, sys.thread_i, sys.thread_j, sys.thread_rest_length,
                                 sys.thread_stiffness, beta, force, work.tension)
    p_ext = external_forces(t, n, vel, sys, force)
    bristle_at = 6 * n
    energy_at = bristle_at + 3 * n * sys.slots_per_node
    p_contact = 0.0
    if sys.debris_type.shape[0] > 0:
        p_contact += debris_forces(pos, vel, y, dydt, bristle_at, sys, mem, work, friction)
    if sys.self_contact:
        p_contact += self_contact_forces(pos, vel, sys, mem, work)
    for i in range(n):
        inv_m = 1.0 / sys.node_mass[i]
        for c in range(3):
            dydt[3 * i + c] = vel[i, c]
            dydt[3 * n + 3 * i + c] = force[i, c] * inv_m
    dydt[energy_at] = p_thread
    dydt[energy_at + 1] = p_contact
    dydt[energy_at + 2] = p_ext
    dydt[energy_at + 3] = 0.0  # changes only at the resets between steps


@kernel
def rhs(t, y, dydt, sys, mem, work, parallel):
    """``dy/dt`` of the net (:func:`equations_of_motion`, friction included)."""
    equations_of_motion(t, y, dydt, sys, mem, work, True, parallel)


@kernel
def rhs_without_friction(t, y, dydt, sys, mem, work, parallel):
    """``dy/dt`` of the net without the friction forces, which the semi-implicit stepper
    applies as impulses (semi_implicit.py)."""
    equations_of_motion(t, y, dydt, sys, mem, work, False, parallel)


# The same right-hand side, inlined where the stepper evaluates its stages: a call would pass
# every array of sys, mem and work as separate arguments (about a microsecond per call).
rhs_inline = kernel(rhs.py_func, inline="always")
