"""Fixed-step semi-implicit time-stepping (velocity Verlet), for ``integrator.method =
"semi-implicit"``.

With one adaptive step for the whole net, every thread that snaps taut or slack and every
contact that switches between stick and slip, anywhere in the net, shortens the step
everywhere: their kinks cut Runge-Kutta's local error from O(h^5) to O(h^2) (docs/notes.md).
A time-stepping scheme has no error estimate for them to hold; its step ``h`` is set by
stability and by the contacts' resolution. Each step, from ``t_n`` to ``t_(n+1) = t_n + h``,
is the splitting

    y_(n+1) = D(h) o F(h) o V(h) y_n

* ``V`` velocity Verlet on every force but friction and the threads' damping (threads'
  elastic tension, gravity, applied forces, normal contact forces, self-contact), with the
  velocity-dependent forces (the contacts' damping) evaluated at a predicted velocity
  (the "modified velocity Verlet" of molecular dynamics, Groot and Warren 1997):

      x_(n+1) = x_n + h v_n + h^2/2 a_n
      a_(n+1) = M^-1 F(t_(n+1), x_(n+1), v_n + h a_n)
      v_(n+1) = v_n + h/2 (a_n + a_(n+1))

  one evaluation per step (``a_(n+1)`` starts the next step); second order where the forces
  are smooth; stable for ``h omega < 2`` on an undamped oscillator. The step is the
  ``time_step`` (default ``1 / omega_max``, half that bound for the threads' stiffest mode,
  bounded by Gershgorin, ``max_i 2 sum_p k_p / m_i``), cut for the contacts
  (:func:`contact_step_limit`) to ``h (omega + c / m) <= contact_resolution`` (default 0.25:
  an impact's half period in about 13 steps; its restitution within 2 % at 0.5 to 3 m/s,
  0.4 % at 0.1, against 7 % at 0.5, the error falling as ``h^2``). The energies' rates are
  integrated by the trapezoidal rule, and the actuated winches' and the pulleys' blocks
  (lines.py) by Heun's method (:func:`step_winches`).
* ``F`` each node-debris contact's friction as an impulse, implicit (below).
* ``D`` the threads' damping ``beta k`` alone, at fixed positions, by Runge-Kutta-Chebyshev
  (rkc.py, as for ``dopri5-rkc``), one sub-flow over the whole step after it; a thread
  that snapped taut in the step is damped for the part of it after the snap. The splitting
  of ``F`` and ``D`` from ``V`` is first order.

The friction of each node-debris contact is implicit Euler of the bristle (Eqs. 21-27) for
that node alone, at the normal force ``F_n`` at ``x_(n+1)``: the sticking bristle
``k_b = 1.05e8 N/m`` on a 2 g node has ``omega = 2e5 1/s``, far beyond the explicit bound.
With the tangential velocity ``v*_t`` after ``V`` and the deflection ``s``, the trial

    v+_t = (v*_t - (h/m) k s) / (1 + (h/m) c + (h^2/m) k),  F = -k (s + h v+_t) - c v+_t

sticks if ``|F| < mu F_n`` (``mu`` of Eq. 24 at ``|v+_t|``), and then ``s+ = s + h v+_t``.
Otherwise the contact slides: ``F = -mu F_n v*_t/|v*_t|``, ``v+_t = v*_t + h F / m``, unless
that would reverse the sliding, where friction stops the node within the step
(``v+_t = 0``, ``F = -m v*_t / h``, ``|F| <= mu F_n``); the deflection is then ``s+ = -F / k``
(the slip reset ``s_max v_t/|v_t|`` of the modified bristle). The kinetic energy the impulse
removes, less the change of the bristle's elastic energy, is booked as the contacts'
dissipated energy, so the energy balance holds through the friction exactly.

What it gives up against Dormand-Prince (docs/notes.md, ``benchmarks/split.py``): no error
control (the accuracy is the step's), no located contact onsets (a contact begins within
``onset_tolerance`` of the radius, as the step is cut to reach it, but an impact of about
0.1 ms takes tens of steps, so its peak force and restitution are those of that resolution),
first order through the friction and damping splits, and tension peaks as ``dopri5-rkc``
gives them.
"""

import math

from numba import prange

from .. import kernel
from ..bodies import (FIXED, FREE, apply_impulse, body_motion, debris_pose, point_velocity,
                      unit_quaternion)
from ..contact import pair_hertz_stiffness, pair_linear_law
from ..laws import (FRICTION_NONE, LINEAR, STICK_MARGIN, friction_mu, hysteresis_lambda,
                    tangential_law)
from ..layout import (ACCEPTED, BODY_ANGULAR_VELOCITY, BODY_CENTER, BODY_ORIENTATION,
                      BODY_VELOCITY, CLOCK_PREVIOUS, CLOCK_TIME, DONE, ENERGY_CONTACT_DISSIPATED,
                      ENERGY_COUNT, ENERGY_EXTERNAL_WORK, FAIL_OTHER, FAIL_TIME, FAIL_VALUE,
                      FAIL_WHERE, INT_PAIR_COUNT, LOG_FULL, NOT_FINITE, OK, PAUSED, RHS_EVALUATIONS,
                      WINCH_BLOCK, bristle_offset, energy_offset, slot_index, velocity_offset)
from ..rhs import rhs
from ..state import NET_PARTS
from .common import (bounded_step, contacts_possible, land, log_full, settle_contacts,
                     step_done)
from .rkc import damp_state


@kernel(inline="always")
def contact_friction(h, m, kt, ct, sx, sy, sz, vx, vy, vz, fn, mu_s, mu_k, v_d):
    """One contact's friction over a step ``h`` on a node of mass ``m`` (module docstring):
    from the bristle deflection ``s`` (at the step's start) and the tangential velocity
    ``v*_t`` (after velocity Verlet), both in the tangent plane, returns ``(v+_t, s+)`` as six
    numbers."""
    a = h / m
    denom = 1.0 + a * ct + a * h * kt
    wx = (vx - a * kt * sx) / denom
    wy = (vy - a * kt * sy) / denom
    wz = (vz - a * kt * sz) / denom
    fx = -kt * (sx + h * wx) - ct * wx
    fy = -kt * (sy + h * wy) - ct * wy
    fz = -kt * (sz + h * wz) - ct * wz
    bound = friction_mu(math.sqrt(wx * wx + wy * wy + wz * wz), mu_s, mu_k, v_d) * fn
    inner = bound * (1.0 - STICK_MARGIN)
    if fx * fx + fy * fy + fz * fz < inner * inner:
        return wx, wy, wz, sx + h * wx, sy + h * wy, sz + h * wz
    speed = math.sqrt(vx * vx + vy * vy + vz * vz)
    bound = friction_mu(speed, mu_s, mu_k, v_d) * fn
    if speed > a * bound:
        g = 1.0 - a * bound / speed
        wx, wy, wz = g * vx, g * vy, g * vz
        fx, fy, fz = -bound * vx / speed, -bound * vy / speed, -bound * vz / speed
    else:
        wx, wy, wz = 0.0, 0.0, 0.0
        fx, fy, fz = -vx / a, -vy / a, -vz / a
    if kt <= 0.0:
        return wx, wy, wz, 0.0, 0.0, 0.0
    return wx, wy, wz, -fx / kt, -fy / kt, -fz / kt


@kernel
def friction_impulses(h, t, y_new, system, work, extended):
    """Apply :func:`contact_friction` to every node-debris contact of ``work``'s evaluation
    (at the step's end, ``t``) to the node's velocity and bristle deflection in ``y_new``; book
    the dissipated energy. Several contacts of one node are taken one after the other.

    On a moving body the friction acts on the node's velocity relative to the body's point
    ``q`` of the contact, and a free body takes the opposite impulse at ``q``
    (``bodies.apply_impulse``); the dissipated energy is then what the kinetic energies of
    node and body and the bristle's energy do not keep, less the work of a prescribed body's
    impulse ``J . u`` (booked as external work). A prescribed chaser (``node_inverse_mass``
    0) takes no impulse: its contacts with the debris are frictionless in this stepper."""
    n = system.node_count
    s_count = system.slots_per_node
    bristle_at = bristle_offset(n)
    energy_at = energy_offset(n, s_count)
    dissipated = 0.0
    driven = 0.0
    for d in range(system.debris_type.shape[0]):
        motion = system.debris_motion[d]
        cx, cy, cz, _, _, _ = debris_pose(system, d, t, y_new, extended)
        bvx, bvy, bvz, bwx, bwy, bwz = body_motion(system, d, t, y_new, extended)
        for i in range(n):
            for f in range(system.debris_slot_count[d]):
                k = slot_index(i, s_count, system.debris_slot_offset[d], f)
                delta = work.slot_delta[k]
                if not delta > 0.0 or system.node_inverse_mass[i] == 0.0:
                    continue  # no contact, or a prescribed chaser (frictionless here)
                b = bristle_at + 3 * k
                nx, ny, nz = work.slot_normal[k, 0], work.slot_normal[k, 1], work.slot_normal[k, 2]
                kt, ct = tangential_law(system.friction_model, system.node_radius[i], delta,
                                        system.slot_gstar[i, d], system.slot_kb[i, d],
                                        system.slot_cb[i, d])
                sx, sy, sz = y_new[b], y_new[b + 1], y_new[b + 2]
                sn = sx * nx + sy * ny + sz * nz
                sx -= sn * nx
                sy -= sn * ny
                sz -= sn * nz
                v = velocity_offset(n) + 3 * i
                vx, vy, vz = y_new[v], y_new[v + 1], y_new[v + 2]
                ux, uy, uz = 0.0, 0.0, 0.0
                lever = system.node_radius[i] - delta
                rx = y_new[3 * i] - lever * nx - cx
                ry = y_new[3 * i + 1] - lever * ny - cy
                rz = y_new[3 * i + 2] - lever * nz - cz
                if motion != FIXED:
                    ux, uy, uz = point_velocity(bvx, bvy, bvz, bwx, bwy, bwz, rx, ry, rz)
                ax, ay, az = vx - ux, vy - uy, vz - uz
                vn = ax * nx + ay * ny + az * nz
                vtx, vty, vtz = ax - vn * nx, ay - vn * ny, az - vn * nz
                m = system.node_mass[i]
                wx, wy, wz, qx, qy, qz = contact_friction(
                    h, m, kt, ct, sx, sy, sz, vtx, vty, vtz, work.slot_fn[k],
                    system.slot_mu_s[i, d], system.slot_mu_k[i, d], system.velocity_threshold)
                y_new[b] = qx
                y_new[b + 1] = qy
                y_new[b + 2] = qz
                if motion == FIXED:
                    y_new[v] = vx + wx - vtx
                    y_new[v + 1] = vy + wy - vty
                    y_new[v + 2] = vz + wz - vtz
                    dissipated -= 0.5 * m * (wx * wx + wy * wy + wz * wz
                                             - vtx * vtx - vty * vty - vtz * vtz)
                else:
                    dvx, dvy, dvz = wx - vtx, wy - vty, wz - vtz
                    y_new[v] = vx + dvx
                    y_new[v + 1] = vy + dvy
                    y_new[v + 2] = vz + dvz
                    dissipated -= m * (vx * dvx + vy * dvy + vz * dvz
                                       + 0.5 * (dvx * dvx + dvy * dvy + dvz * dvz))
                    jx, jy, jz = m * dvx, m * dvy, m * dvz
                    if motion == FREE:
                        dissipated -= apply_impulse(y_new, system, d, -jx, -jy, -jz, rx, ry, rz)
                    else:
                        work_in = jx * ux + jy * uy + jz * uz
                        dissipated += work_in
                        driven += work_in
                dissipated -= 0.5 * kt * (qx * qx + qy * qy + qz * qz
                                          - sx * sx - sy * sy - sz * sz)
    y_new[energy_at + ENERGY_CONTACT_DISSIPATED] += dissipated
    if system.driven_bodies:
        y_new[energy_at + ENERGY_EXTERNAL_WORK] += driven


@kernel(inline="always")
def contact_rate(model, delta, delta_dot, kbar, lam, n_exp, k_lin, c_lin, mass):
    """``omega + c / m`` of one normal contact of penetration ``delta`` on a body of ``mass``:
    ``omega^2 = (dF_n / d delta) / m`` and ``c = dF_n / d delta_dot`` (Eqs. 10-11), an
    oscillator for which symplectic Euler is stable where ``h (omega + c / m) < 2``."""
    if model == LINEAR:
        return math.sqrt(k_lin / mass) + c_lin / mass
    d_n1 = delta ** (n_exp - 1.0)
    stiffness = n_exp * d_n1 * (kbar + lam * delta_dot)
    return math.sqrt(max(stiffness, 0.0) / mass) + lam * d_n1 * delta / mass


@kernel(inline="always")
def contact_step(h_max, resolution, model, delta, delta_dot, kbar, lam, n_exp, k_lin, c_lin,
                 mass):
    """The step ``h <= h_max`` with ``h (omega + c / m) <= resolution`` at the
    penetration the contact reaches in it, ``delta + h max(delta_dot, 0)``
    (:func:`contact_rate`; fixed-point iteration, taken from the safe side)."""
    approach = max(delta_dot, 0.0)
    h = h_max
    previous = h_max
    for _ in range(4):
        rate = contact_rate(model, delta + approach * h, delta_dot, kbar, lam, n_exp, k_lin,
                            c_lin, mass)
        previous = h
        h = min(h_max, resolution / rate) if rate > 0.0 else h_max
    return min(h, previous)


@kernel
def contact_step_limit(h, resolution, y, system, mem, work):
    """The longest step up to ``h`` that the contacts of the evaluation in ``work`` allow:
    :func:`contact_step` at ``resolution`` (``integrator.contact_resolution``) for each
    (node-debris slots and node pairs), and, for a node approaching the debris or another
    node (a self-contact candidate, state ``y``), the time to close the gap and penetrate
    ``onset_tolerance`` of the radius, so that a contact begins gently whatever the step (as
    Dormand-Prince's located onsets do)."""
    n = system.node_count
    s_count = system.slots_per_node
    for d in range(system.debris_type.shape[0]):
        for i in range(n):
            for f in range(system.debris_slot_count[d]):
                k = slot_index(i, s_count, system.debris_slot_offset[d], f)
                delta = work.slot_delta[k]
                if not delta > 0.0:
                    if delta > -math.inf and work.slot_ddot[k] > 0.0:
                        h = min(h, (system.onset_tolerance * system.node_radius[i] - delta)
                                / work.slot_ddot[k])
                    continue
                kbar = system.slot_kbar[i, d]
                if mem.slot_active[k]:
                    lam = mem.slot_lambda[k]
                else:
                    lam = hysteresis_lambda(system.normal_model, system.slot_alpha[i, d], kbar,
                                            max(work.slot_ddot[k], 0.0))
                h = contact_step(h, resolution, system.normal_model, delta, work.slot_ddot[k],
                                 kbar, lam, system.hertz_exponent, system.slot_k_lin[i, d],
                                 system.slot_c_lin[i, d], system.node_mass[i])
    if system.self_contact:
        pos = y[: velocity_offset(n)].reshape((n, 3))
        vel = y[velocity_offset(n): bristle_offset(n)].reshape((n, 3))
        for c in range(mem.candidate_count[0]):
            i = mem.candidate_i[c]
            j = mem.candidate_j[c]
            dx = pos[j, 0] - pos[i, 0]
            dy = pos[j, 1] - pos[i, 1]
            dz = pos[j, 2] - pos[i, 2]
            dist = math.sqrt(dx * dx + dy * dy + dz * dz)
            gap = dist - system.node_radius[i] - system.node_radius[j]
            if gap <= 0.0:
                continue
            approach = -((vel[j, 0] - vel[i, 0]) * dx + (vel[j, 1] - vel[i, 1]) * dy
                         + (vel[j, 2] - vel[i, 2]) * dz) / dist
            if approach > 0.0:
                tol = system.onset_tolerance * min(system.node_radius[i], system.node_radius[j])
                h = min(h, (gap + tol) / approach)
        for p in range(min(work.ints[INT_PAIR_COUNT], work.pair_i.shape[0])):
            i = work.pair_i[p]
            j = work.pair_j[p]
            kbar = pair_hertz_stiffness(system, i, j)
            k_lin, c_lin = pair_linear_law(system, kbar, i, j)
            m_i, m_j = system.node_mass[i], system.node_mass[j]
            m_red = m_i * m_j / (m_i + m_j)
            alpha = system.pair_alpha[system.node_material[i], system.node_material[j]]
            lam = hysteresis_lambda(system.normal_model, alpha, kbar, max(work.pair_ddot[p], 0.0))
            h = contact_step(h, resolution, system.normal_model, work.pair_delta[p],
                             work.pair_ddot[p], kbar, lam, system.hertz_exponent, k_lin, c_lin,
                             m_red)
    return h


@kernel
def first_non_finite_node(y, n):
    """The first node whose position or velocity is not finite, or -1."""
    for c in range(6 * n):
        if not math.isfinite(y[c]):
            return (c % (3 * n)) // 3
    return -1


@kernel
def nodes_finite(y, n):
    """Whether every position and velocity is finite: ``sum y_c 0`` is 0, or NaN if one is
    not (four sums, so that the loop is not held by one chain of additions)."""
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    s3 = 0.0
    m = 6 * n
    for c in range(0, m - 3, 4):
        s0 += y[c] * 0.0
        s1 += y[c + 1] * 0.0
        s2 += y[c + 2] * 0.0
        s3 += y[c + 3] * 0.0
    for c in range(m - m % 4, m):
        s0 += y[c] * 0.0
    return (s0 + s1 + s2 + s3) == 0.0


@kernel(inline="always")
def _verlet_chunk(k, predict, y_new, y_cur, f, f_new, h, n):
    """Chunk ``k`` of ``NET_PARTS`` of the 3 N positions and velocities, walked from 0 in
    views (numba then tests no index for being negative). ``predict``: V's new positions
    ``x_n + h v_n + h^2/2 a_n`` and predicted velocities ``v_n + h a_n``, and a copy of the
    rest of the state (bristles, energies); otherwise V's velocities ``v_n + h/2 (a_n +
    a_(n+1))``."""
    m = 3 * n
    lo = k * m // NET_PARTS
    hi = (k + 1) * m // NET_PARTS
    v = y_cur[m + lo: m + hi]
    a = f[m + lo: m + hi]
    v_new = y_new[m + lo: m + hi]
    if predict:
        x = y_cur[lo:hi]
        x_new = y_new[lo:hi]
        for c in range(hi - lo):
            x_new[c] = x[c] + h * (v[c] + 0.5 * h * a[c])
            v_new[c] = v[c] + h * a[c]
        rest = y_new.shape[0] - 2 * m
        rest_lo = 2 * m + k * rest // NET_PARTS
        rest_hi = 2 * m + (k + 1) * rest // NET_PARTS
        rest_new = y_new[rest_lo:rest_hi]
        rest_cur = y_cur[rest_lo:rest_hi]
        for c in range(rest_hi - rest_lo):
            rest_new[c] = rest_cur[c]
    else:
        a_new = f_new[m + lo: m + hi]
        for c in range(hi - lo):
            v_new[c] = v[c] + 0.5 * h * (a[c] + a_new[c])


@kernel
def verlet(predict, y_new, y_cur, f, f_new, h, n):
    """:func:`_verlet_chunk` for every chunk."""
    for k in range(NET_PARTS):
        _verlet_chunk(k, predict, y_new, y_cur, f, f_new, h, n)


@kernel(parallel=True)
def verlet_parallel(predict, y_new, y_cur, f, f_new, h, n):
    """:func:`verlet` on all cores (the same values: each component on its own)."""
    for k in prange(NET_PARTS):
        _verlet_chunk(k, predict, y_new, y_cur, f, f_new, h, n)


@kernel
def run_verlet(parallel, predict, y_new, y_cur, f, f_new, h, n):
    """:func:`verlet`, or :func:`verlet_parallel` unless ``parallel`` is None (a compile-time
    switch)."""
    if parallel is not None:
        verlet_parallel(predict, y_new, y_cur, f, f_new, h, n)
    else:
        verlet(predict, y_new, y_cur, f, f_new, h, n)


@kernel
def predict_bodies(y_new, y_cur, f, h, system):
    """V's first half for the free bodies (as :func:`verlet` for the nodes): ``c_(n+1) = c_n +
    h v_n + h^2/2 a_n``, the predicted ``v_n + h a_n`` and ``omega_n + h omega'_n``, and
    ``q_(n+1) = unit(q_n + h/2 q_n (x) (0, omega_n + h/2 omega'_n))``, the quaternion turned
    at the step's mid-point angular velocity."""
    for d in range(system.debris_motion.shape[0]):
        if system.debris_motion[d] != FREE:
            continue
        b = system.debris_block[d]
        for c in range(3):
            v = b + BODY_VELOCITY + c
            w = b + BODY_ANGULAR_VELOCITY + c
            y_new[b + BODY_CENTER + c] = y_cur[b + BODY_CENTER + c] + h * (
                y_cur[v] + 0.5 * h * f[v])
            y_new[v] = y_cur[v] + h * f[v]
            y_new[w] = y_cur[w] + h * f[w]
        o = b + BODY_ORIENTATION
        w = b + BODY_ANGULAR_VELOCITY
        wx = y_cur[w] + 0.5 * h * f[w]
        wy = y_cur[w + 1] + 0.5 * h * f[w + 1]
        wz = y_cur[w + 2] + 0.5 * h * f[w + 2]
        qw, qx, qy, qz = y_cur[o], y_cur[o + 1], y_cur[o + 2], y_cur[o + 3]
        a = 0.5 * h
        y_new[o], y_new[o + 1], y_new[o + 2], y_new[o + 3] = unit_quaternion(
            qw - a * (qx * wx + qy * wy + qz * wz), qx + a * (qw * wx + qy * wz - qz * wy),
            qy + a * (qw * wy + qz * wx - qx * wz), qz + a * (qw * wz + qx * wy - qy * wx))


@kernel
def correct_bodies(y_new, y_cur, f, f_new, h, system):
    """V's second half for the free bodies: ``v_(n+1) = v_n + h/2 (a_n + a_(n+1))``, and the
    same for ``omega``."""
    for d in range(system.debris_motion.shape[0]):
        if system.debris_motion[d] != FREE:
            continue
        b = system.debris_block[d]
        for c in range(3):
            for at in (b + BODY_VELOCITY + c, b + BODY_ANGULAR_VELOCITY + c):
                y_new[at] = y_cur[at] + 0.5 * h * (f[at] + f_new[at])


@kernel
def step_winches(predict, y_new, y_cur, f, f_new, h, system):
    """The actuated winches' blocks (``System.line_block``) and the segment blocks of the lines
    with pulley friction (``System.line_segment_block``) by Heun's method: the predicted ``y_n
    + h f_n``, then ``y_n + h/2 (f_n + f_(n+1))`` (second order; stable for ``h < 2 tau``, the
    winch's time constant or the pulleys' slip time)."""
    for line in range(system.line_block.shape[0]):
        b = system.line_block[line]
        if b >= 0:
            _heun(predict, y_new, y_cur, f, f_new, h, b, b + WINCH_BLOCK)
        b = system.line_segment_block[line]
        if b >= 0:
            count = system.line_start[line + 1] - system.line_start[line] - 1 \
                + system.line_closed[line]
            _heun(predict, y_new, y_cur, f, f_new, h, b, b + count)


@kernel(inline="always")
def _heun(predict, y_new, y_cur, f, f_new, h, first, end):
    """Heun's predictor (``predict``) or corrector over ``y[first:end]``."""
    for c in range(first, end):
        if predict:
            y_new[c] = y_cur[c] + h * f[c]
        else:
            y_new[c] = y_cur[c] + 0.5 * h * (f[c] + f_new[c])


@kernel
def _settle(y, y_cur, f_start, f_cur):
    """Leave the state in ``y`` and its rates in ``f_start`` (``st.k[0]``) where the stepper
    kept them in its other buffers (it swaps them at every step instead of copying)."""
    if y_cur is not y:
        for c in range(y.shape[0]):
            y[c] = y_cur[c]
            f_start[c] = f_cur[c]


@kernel
def integrate_fixed(target, y, system, mem, work, st, smp, split, parallel, extended, shaped):
    """Take steps of ``time_step``, cut by :func:`contact_step_limit`, to keep every node within
    ``max_displacement_fraction`` of its radius, and to land on ``target``, until
    ``t == target``; returns a status code. ``st.k[0]`` holds ``dy/dt`` (friction left out) at
    the step's start and ``work`` that evaluation's contacts; the contact memory is brought up
    to each step's end before its friction (the forces there are evaluated anyway). The state
    and its rates alternate between ``y, st.k[0]`` and ``st.y_new, st.k[1]`` step by step and
    are left in ``y, st.k[0]`` on return. Returns ``PAUSED`` after the step that brings the
    accepted steps to ``st.pause_at[0]``; called again, it goes on as if it had not returned.
    ``split``: None, or the threads' damping as the sub-flow ``D``; ``parallel``: None, or the
    net's passes on all cores (compile-time switches)."""
    n = system.node_count
    resolution = st.settings.contact_resolution
    friction = system.debris_type.shape[0] > 0 and system.friction_model != FRICTION_NONE
    energy_at = energy_offset(n, system.slots_per_node)
    y_cur = y
    y_new = st.y_new
    f = st.k[0]
    f_new = st.k[1]
    f_start = st.k[0]
    clock = st.clock
    while clock[CLOCK_TIME] < target:
        t = clock[CLOCK_TIME]
        if log_full(system, mem):
            _settle(y, y_cur, f_start, f)
            return LOG_FULL
        h = bounded_step(st.settings.time_step, y_cur, system, st.settings, extended)
        if contacts_possible(system):
            h = contact_step_limit(h, resolution, y_cur, system, mem, work)
        h, t_new, _ = land(t, h, target)
        # V: the new positions, and the forces there at the predicted velocities
        run_verlet(parallel, True, y_new, y_cur, f, f_new, h, n)
        if extended is not None:  # the capture system's free bodies and winches (drive.py)
            if system.body_count > 0:
                predict_bodies(y_new, y_cur, f, h, system)
            step_winches(True, y_new, y_cur, f, f_new, h, system)
        rhs(t_new, y_new, f_new, system, mem, work, True, split, parallel, extended, shaped)
        st.counters[RHS_EVALUATIONS] += 1
        status = settle_contacts(t_new, t, y_new, f_new, system, mem, work, st, True, split,
                                 parallel, extended, shaped)
        if status != OK:
            _settle(y, y_cur, f_start, f)
            return status
        run_verlet(parallel, False, y_new, y_cur, f, f_new, h, n)
        if extended is not None:
            if system.body_count > 0:
                correct_bodies(y_new, y_cur, f, f_new, h, system)
            step_winches(False, y_new, y_cur, f, f_new, h, system)
        for c in range(energy_at, energy_at + ENERGY_COUNT):
            y_new[c] += 0.5 * h * (f[c] + f_new[c])
        # F, then D
        if friction:
            friction_impulses(h, t_new, y_new, system, work, extended)
        if split is not None:
            damp_state(h, 0.0, h, y_new, system, st, parallel)
        if not nodes_finite(y_new, n):
            st.fail[FAIL_TIME] = t
            st.fail[FAIL_WHERE] = first_non_finite_node(y_new, n)
            st.fail[FAIL_OTHER] = -1
            st.fail[FAIL_VALUE] = h
            _settle(y, y_cur, f_start, f)
            return NOT_FINITE
        y_cur, y_new = y_new, y_cur
        f, f_new = f_new, f
        clock[CLOCK_PREVIOUS] = t
        clock[CLOCK_TIME] = t_new
        st.counters[ACCEPTED] += 1
        if step_done(y_cur, system, work, st, smp):
            _settle(y, y_cur, f_start, f)
            return PAUSED
    _settle(y, y_cur, f_start, f)
    return DONE
