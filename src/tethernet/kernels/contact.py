"""The contact force terms (docs/model.md §6-8): node-debris contact with friction, writing
the nodes' forces and the debris bodies' wrenches, and frictionless node-node self-contact.

Each adds into ``work.force`` and returns the power its contacts dissipate (W); neither changes
``mem``.
"""

import math

from . import kernel

from .bodies import FIXED, PRESCRIBED, body_motion, body_pose, debris_pose, point_velocity
from .geometry import body_contact, debris_gap_bound
from .laws import (FRICTION_NONE, LINEAR, bristle_force, hysteresis_lambda, normal_force,
                   tangential_law)
from .layout import (INT_NEW_A, INT_NEW_B, INT_NEW_KIND, INT_PAIR_COUNT, INT_TUNNEL_NODE,
                     INT_TUNNEL_OTHER, SCALAR_CONTACT_ENERGY, SCALAR_NEW_RATIO,
                     SCALAR_TUNNEL_DEPTH, SCALAR_TUNNEL_RATIO, slot_index)
from .threads import add_pair_force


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


@kernel
def debris_forces(t, pos, vel, y, dydt, bristle_at, system, mem, work, fixed, extended, shaped):
    """Normal and friction forces of every node-debris contact slot (docs/model.md §6-8): on
    node ``i``, ``F = F_n n + F_t``; on the body, ``-F`` at the contact point
    ``q = x_i - (R_i - delta) n`` (the node's closest point on the body's surface), so its
    torque about the body's centre ``c`` is ``(q - c) x (-F)`` (added to ``work.body_force``,
    ``work.body_torque``, which the right-hand side zeroes). Penetration rate and tangential
    velocity are those of the node relative to the body's point ``q``, ``v_i - (v + w x (q -
    c))`` (bodies.py).

    Writes the bristle deflection rates into ``dydt`` and the slot outputs into ``work``;
    returns the power dissipated by these contacts and the power of the prescribed bodies'
    contact forces on the nodes, ``sum F . (v + w x (q - c))`` (external work, W). ``fixed`` not
    None (the compile-time switch of the fixed-step, semi-implicit stepper, which applies the
    friction itself, steppers/verlet.py) leaves the friction out: force, power and bristle
    rates; the slots' friction outputs stay unset. ``extended`` None (the paper's net,
    steppers/drive.py) compiles the fixed bodies' contact only; ``shaped`` None (no sphere,
    box or mesh in the run) the cylinder's and the ground's contact only
    (geometry.body_contact).
    """
    n = system.node_count
    s_count = system.slots_per_node
    power = 0.0
    driven = 0.0
    for k in range(n * s_count):
        work.slot_delta[k] = -math.inf
        work.slot_fn[k] = 0.0
        work.slot_slip[k] = -1
        b = bristle_at + 3 * k
        dydt[b] = 0.0
        dydt[b + 1] = 0.0
        dydt[b + 2] = 0.0
    for d in range(system.debris_type.shape[0]):
        dtype = system.debris_type[d]
        cx, cy, cz, ax, ay, az = debris_pose(system, d, t, y, extended)
        _, _, _, qw, qx, qy, qz = body_pose(system, d, t, y, extended)
        moving = system.debris_motion[d] != FIXED
        bvx, bvy, bvz, bwx, bwy, bwz = body_motion(system, d, t, y, extended)
        size_x, size_y, size_z = (system.debris_size[d, 0], system.debris_size[d, 1],
                                  system.debris_size[d, 2])
        reach = system.debris_reach[d]
        root = system.debris_mesh_root[d]
        bfx, bfy, bfz = 0.0, 0.0, 0.0
        btx, bty, btz = 0.0, 0.0, 0.0
        for i in range(n):
            px, py, pz = pos[i, 0], pos[i, 1], pos[i, 2]
            radius = system.node_radius[i]
            # far from the body: no slot can touch (the margin keeps the slot's gap and rate
            # up to date just after a contact ends, for the event log)
            if debris_gap_bound(dtype, px, py, pz, cx, cy, cz, ax, ay, az, reach) > 2.0 * radius:
                continue
            for f in range(system.debris_slot_count[d]):
                k = slot_index(i, s_count, system.debris_slot_offset[d], f)
                delta, nx, ny, nz, face = body_contact(
                    dtype, system.geometry_mode, f, px, py, pz, radius, cx, cy, cz, ax, ay, az,
                    qw, qx, qy, qz, size_x, size_y, size_z, root, system, work, k, shaped)
                work.slot_delta[k] = delta
                vx, vy, vz = vel[i, 0], vel[i, 1], vel[i, 2]
                lever = radius - delta
                rx = px - lever * nx - cx
                ry = py - lever * ny - cy
                rz = pz - lever * nz - cz
                ux, uy, uz = 0.0, 0.0, 0.0
                if moving and delta > -math.inf:
                    ux, uy, uz = point_velocity(bvx, bvy, bvz, bwx, bwy, bwz, rx, ry, rz)
                    vx -= ux
                    vy -= uy
                    vz -= uz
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
                kbar = system.slot_kbar[i, d]
                if mem.slot_active[k]:
                    lam = mem.slot_lambda[k]
                else:
                    v0 = ddot if ddot > 0.0 else 0.0
                    lam = hysteresis_lambda(system.normal_model, system.slot_alpha[i, d], kbar,
                                            v0)
                    ratio = delta / radius
                    if ratio > work.scalars[SCALAR_NEW_RATIO]:
                        work.scalars[SCALAR_NEW_RATIO] = ratio
                        work.ints[INT_NEW_KIND] = 0
                        work.ints[INT_NEW_A] = k
                fn, fel, eel = normal_force(system.normal_model, delta, ddot, kbar, lam,
                                            system.hertz_exponent, system.slot_k_lin[i, d],
                                            system.slot_c_lin[i, d])
                work.slot_fn[k] = fn
                work.scalars[SCALAR_CONTACT_ENERGY] += eel
                power += (fn - fel) * ddot
                fx = fn * nx
                fy = fn * ny
                fz = fn * nz
                if fixed is None and system.friction_model != FRICTION_NONE:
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
                    kt, ct = tangential_law(system.friction_model, radius, delta,
                                            system.slot_gstar[i, d], system.slot_kb[i, d],
                                            system.slot_cb[i, d])
                    ftx, fty, ftz, sdx, sdy, sdz, slip, mu = bristle_force(
                        sx, sy, sz, vtx, vty, vtz, fn, system.slot_mu_s[i, d],
                        system.slot_mu_k[i, d], system.velocity_threshold, kt, ct)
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
                if system.debris_motion[d] == PRESCRIBED:
                    driven += fx * ux + fy * uy + fz * uz
                bfx -= fx
                bfy -= fy
                bfz -= fz
                btx -= ry * fz - rz * fy
                bty -= rz * fx - rx * fz
                btz -= rx * fy - ry * fx
        work.body_force[d, 0] += bfx
        work.body_force[d, 1] += bfy
        work.body_force[d, 2] += bfz
        work.body_torque[d, 0] += btx
        work.body_torque[d, 1] += bty
        work.body_torque[d, 2] += btz
    return power, driven


@kernel(inline="always")
def pair_hertz_stiffness(system, i, j):
    """``kbar = 4/3 sqrt(R_eq) E* f`` of the node pair ``i, j`` (Eqs. 14-15), ``R_eq =
    R_i R_j / (R_i + R_j)``, ``f`` the smaller of the nodes' stiffness factors
    (docs/model.md §7)."""
    ri = system.node_radius[i]
    rj = system.node_radius[j]
    factor = min(system.node_stiffness_factor[i], system.node_stiffness_factor[j])
    return (4.0 / 3.0 * math.sqrt(ri * rj / (ri + rj))
            * system.pair_estar[system.node_material[i], system.node_material[j]] * factor)


@kernel(inline="always")
def pair_linear_law(system, kbar, i, j):
    """The linear model's ``(k_c, c)`` for the node pair ``i, j`` (Eq. 10): the Hertz
    stiffness's secant at ``2/3 delta_max``, damping ratio ``linear_damping_ratio`` on the
    reduced mass."""
    k_lin = kbar * (2.0 * system.linear_delta_max / 3.0) ** (system.hertz_exponent - 1.0)
    m_red = system.node_mass[i] * system.node_mass[j] / (system.node_mass[i] + system.node_mass[j])
    return k_lin, 2.0 * system.linear_damping_ratio * math.sqrt(m_red * k_lin)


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


@kernel
def self_contact_forces(pos, vel, system, mem, work):
    """Frictionless sphere-sphere contact among all nodes (Eqs. 7-9, 14-15; docs/model.md
    §7); returns the dissipated power (W).

    Only the memory's candidate pairs (closer than ``(1 + skin)(R_i + R_j)`` when found, see
    :func:`memory.refresh_candidates`) are tested; the candidates are refreshed before any node
    can have moved far enough for a pair outside them to touch, so the result is the same as
    testing every pair. The pairs in contact go to ``work.pair_*``.
    """
    n = system.node_count
    capacity = work.pair_i.shape[0]
    count = 0
    power = 0.0
    n_exp = system.hertz_exponent
    for c in range(mem.candidate_count[0]):
        i = mem.candidate_i[c]
        j = mem.candidate_j[c]
        dx = pos[j, 0] - pos[i, 0]
        dy = pos[j, 1] - pos[i, 1]
        dz = pos[j, 2] - pos[i, 2]
        ri = system.node_radius[i]
        rj = system.node_radius[j]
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
        mi = system.node_material[i]
        mj = system.node_material[j]
        kbar = pair_hertz_stiffness(system, i, j)
        idx = find_pair(mem.pair_key, mem.pair_count[0], i * n + j)
        if idx >= 0:
            lam = mem.pair_lambda[idx]
        else:
            v0 = ddot if ddot > 0.0 else 0.0
            lam = hysteresis_lambda(system.normal_model, system.pair_alpha[mi, mj], kbar, v0)
            ratio = delta / min(ri, rj)
            if ratio > work.scalars[SCALAR_NEW_RATIO]:
                work.scalars[SCALAR_NEW_RATIO] = ratio
                work.ints[INT_NEW_KIND] = 1
                work.ints[INT_NEW_A] = i
                work.ints[INT_NEW_B] = j
        k_lin = 0.0
        c_lin = 0.0
        if system.normal_model == LINEAR:
            k_lin, c_lin = pair_linear_law(system, kbar, i, j)
        fn, fel, eel = normal_force(system.normal_model, delta, ddot, kbar, lam, n_exp, k_lin,
                                    c_lin)
        work.pair_fn[p] = fn
        work.scalars[SCALAR_CONTACT_ENERGY] += eel
        power += (fn - fel) * ddot
        add_pair_force(work.force, j, i, fn * nx, fn * ny, fn * nz)
    work.ints[INT_PAIR_COUNT] = count
    return power


