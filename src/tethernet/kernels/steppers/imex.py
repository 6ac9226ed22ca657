"""An additive Runge-Kutta stepper with the contacts' friction implicit, ``integrator.method =
"imex"`` (docs/integrators.md, "imex"): Kennedy and Carpenter's ARK4(3)6L[2]SA pair (Appl.
Numer. Math. 44, 2003), an explicit and an L-stable, stiffly accurate singly diagonally implicit
Runge-Kutta method of order 4 that share their weights, with an embedded method of order 3;
the threads' damping is dopri5-rkc's Strang-split sub-flow around each step (rkc.py), the
half-steps of consecutive steps merged into one call (:func:`integrate_imex`).

What holds dopri5's step in a capture is friction, one node at a time: a sticking contact's
bristle (``k_b = 1.05e8 N/m`` on a node of grams, about 1e5 rad/s), and above all a contact
that slips slowly, whose Coulomb force ``-mu F_n v_t / |v_t|`` turns with the sliding
direction: its Jacobian ``-mu F_n (P - u u^T) / |v_t|`` (``P`` the tangent plane, ``u`` the
sliding direction) grows without bound as ``|v_t|`` falls, and a node creeping at 5e-5 m/s
holds the whole net at steps of 1 us (docs/notes.md). Both are local to the node. The method
splits the rates ``f = f_E + f_I`` with

    f_I(y) = L (y - y_n),

``L`` the friction's Jacobian at the step's start ``y_n``, node by node, on every contact with
friction with a fixed body (the implicit set, :func:`implicit_set`): for a sticking contact
``d s/dt = P v``, ``m dv/dt = -k_t P s - c_t P v``; for a slipping one ``m dv/dt = -g (P - u
u^T) v`` with ``g = mu F_n / |v_t|``. ``f_E = f - f_I`` is every other force and what the
linearisation leaves of the friction. ``L`` is a constant of the step, so the split is exact
(``f_E + f_I = f``) and each stage's implicit equation ``w = R + h gamma L w`` (``w = z -
y_n``) is linear and local: one 3 x 3 solve per node in contact (:func:`solve_stage`). The
stages' rates are the full right-hand side (``rhs.rhs``, dopri5's), so

    y_(n+1) = y_n + h sum_i b_i f(z_i),   error  h sum_i (b_i - b^_i) f(z_i).

(``y_n`` is the state after the damping's half-steps, where the rates that classify the
contacts are evaluated anyway.) The error is filtered by ``(I - h gamma L)^-1`` on the
implicit set, so that a stiff component's estimate is damped as the
method damps it. The step follows the error as dopri5's does, with exponent 1/4 (the
embedded order 3) and a proportional-integral memory of the last accepted step's error
(:data:`CONTROL_BETA`), within the same displacement bound; a contact that begins in a step is
located on the cubic Hermite interpolant of ``y_n``, ``f(y_n)``, the step's end and the rates
at the next step's start (:data:`HERMITE`) and the step redone to end there. Where a contact
switches between sticking and slipping or ends inside a step, ``L`` no longer fits and the explicit rest is stiff: the error estimate rejects the step, and the
step shrinks to the switch as dopri5's does. Contacts with a free or prescribed body stay
explicit: with them in the set (the body's velocity and the friction's reaction on it in
``f_E``) more steps were rejected, not fewer (docs/notes.md).
"""

import math

import numpy as np

from .. import kernel
from ..bodies import FIXED
from ..layout import (ACCEPTED, CLOCK_ERROR, CLOCK_PLANNED, CLOCK_PREVIOUS, CLOCK_STEP,
                      CLOCK_TAIL, CLOCK_TIME, DONE, ENERGY_THREAD_DISSIPATED, FAIL_OTHER,
                      FAIL_TIME, FAIL_VALUE, FAIL_WHERE, LOG_FULL, NOT_FINITE, OK,
                      ONSET_RETRIES, PAUSED, REJECTED, RHS_EVALUATIONS, SCALAR_NEW_RATIO,
                      STEP_COLLAPSE, bristle_offset, energy_offset, velocity_offset)
from ..laws import FRICTION_NONE, tangential_law
from ..rhs import rhs
from .common import bounded_step, land, log_full, settle_contacts, step_done
from .dopri5 import MAX_ONSET_RETRIES, error_norm, largest_error_node, locate_onset
from .rkc import damp_state

GAMMA = 0.25
# the explicit and the implicit tableau, their shared weights and the embedded weights
A_EXPLICIT = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.5, 0.0, 0.0, 0.0, 0.0, 0.0],
    [13861 / 62500, 6889 / 62500, 0.0, 0.0, 0.0, 0.0],
    [-116923316275 / 2393684061468, -2731218467317 / 15368042101831,
     9408046702089 / 11113171139209, 0.0, 0.0, 0.0],
    [-451086348788 / 2902428689909, -2682348792572 / 7519795681897,
     12662868775082 / 11960479115383, 3355817975965 / 11060851509271, 0.0, 0.0],
    [647845179188 / 3216320057751, 73281519250 / 8382639484533,
     552539513391 / 3454668386233, 3354512671639 / 8306763924573, 4040 / 17871, 0.0]])
B = np.array([82889 / 524892, 0.0, 15625 / 83664, 69875 / 102672, -2260 / 8211, 0.25])
A_IMPLICIT = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.25, GAMMA, 0.0, 0.0, 0.0, 0.0],
    [8611 / 62500, -1743 / 31250, GAMMA, 0.0, 0.0, 0.0],
    [5012029 / 34652500, -654441 / 2922500, 174375 / 388108, GAMMA, 0.0, 0.0],
    [15267082809 / 155376265600, -71443401 / 120774400, 730878875 / 902184768,
     2285395 / 8070912, GAMMA, 0.0],
    list(B)])
B_EMBEDDED = np.array([4586570599 / 29645900160, 0.0, 178811875 / 945068544,
                       814220225 / 1159782912, -3700637 / 11593932, 61727 / 225920])
C = np.array([0.0, 0.5, 83 / 250, 31 / 50, 17 / 20, 1.0])
STAGES = B.shape[0]
# the step's error is of the embedded method's order 3 plus one
ERROR_EXPONENT = -1.0 / 4.0
# the proportional-integral step control's memory of the last accepted step's error (Hairer,
# Norsett and Wanner, Solving ODEs I, II.4, as their DOPRI5's "beta"): fewer steps rejected
# where stability, not accuracy, bounds the step
CONTROL_BETA = 0.08
# st.k: the stages' rates (rows 0 to STAGES - 1), the rates at the step's end (STAGES), and
# L w of stages 1 to STAGES - 2 (STAGES + s), which later stages read
RATE_ROWS = 2 * STAGES - 1
# the cubic Hermite interpolant y(t + theta h) = y_n + h sum_s k_s (HERMITE_s . [theta ..
# theta^4]) with k_s the stages' rates (k_0 = f(y_n), sum_s b_s k_s = D = (y_(n+1) - y_n) / h)
# and k_STAGES the rates at the step's end (integrate_imex: at the next step's start, the
# damping between the steps applied): theta f_n + theta^2 (3 D - 2 f_n - f_(n+1)) + theta^3 (f_n +
# f_(n+1) - 2 D)
HERMITE = np.zeros((STAGES + 1, 4))
HERMITE[:STAGES, 1] = 3.0 * B
HERMITE[:STAGES, 2] = -2.0 * B
HERMITE[0, :3] += [1.0, -2.0, 1.0]
HERMITE[STAGES, 1:3] = [-1.0, 1.0]
# implicit_law's columns: the normal, k_t, c_t, g and the sliding direction u
LAW_COLUMNS = 9


@kernel
def implicit_set(system, work, slots, law):
    """The implicit set of the next step from the rates' evaluation at its start (in ``work``):
    each contact slot with friction on a fixed body, of a node that forces move (inverse mass
    not 0), into ``slots[1:]`` (``slots[0]`` the count, a node's slots consecutive) with its
    law in ``law``: normal ``n``; sticking, ``k_t, c_t`` (``laws.tangential_law``) and ``g =
    0``; slipping with ``|v_t| > 0`` and ``mu F_n > 0``, ``g = mu F_n / |v_t|`` and ``u = v_t /
    |v_t|`` (so ``g = 0`` tells a sticking contact)."""
    count = 0
    if system.friction_model != FRICTION_NONE:
        n = system.node_count
        s_count = system.slots_per_node
        offsets = system.debris_slot_offset
        for k in range(n * s_count):
            delta = work.slot_delta[k]
            slip = work.slot_slip[k]
            if not delta > 0.0 or slip < 0:
                continue
            i = k // s_count
            if system.node_inverse_mass[i] == 0.0:
                continue
            local = k % s_count
            d = 0
            while d + 1 < offsets.shape[0] and offsets[d + 1] <= local:
                d += 1
            if system.debris_motion[d] != FIXED:
                continue
            row = law[count]
            for c in range(3):
                row[c] = work.slot_normal[k, c]
            if slip == 0:
                kt, ct = tangential_law(system.friction_model, system.node_radius[i], delta,
                                        system.slot_gstar[i, d], system.slot_kb[i, d],
                                        system.slot_cb[i, d])
                row[3] = kt
                row[4] = ct
                row[5] = 0.0
            else:
                vx, vy, vz = work.slot_vt[k, 0], work.slot_vt[k, 1], work.slot_vt[k, 2]
                vt = math.sqrt(vx * vx + vy * vy + vz * vz)
                if vt == 0.0 or work.slot_mufn[k] == 0.0:  # no slip, or no force to turn
                    continue
                row[3] = 0.0
                row[4] = 0.0
                row[5] = work.slot_mufn[k] / vt
                row[6] = vx / vt
                row[7] = vy / vt
                row[8] = vz / vt
            slots[count + 1] = k
            count += 1
    slots[0] = count


@kernel(inline="always")
def _node_run(slots, q, s_count, n):
    """The run of the implicit set's entries from ``q`` that share its node: ``(end, i, v)``,
    the run's end, the node and the offset of its velocity in the state."""
    count = slots[0]
    i = slots[q + 1] // s_count
    end = q + 1
    while end < count and slots[end + 1] // s_count == i:
        end += 1
    return end, i, velocity_offset(n) + 3 * i


@kernel
def solve_stage(a, w, fi, system, slots, law):
    """Solve ``w = R + a L w`` for the implicit set's components of ``w`` (``w`` holds ``R``
    and keeps it elsewhere; ``a = h gamma``) and write ``L w`` into ``fi`` there.

    Per node ``i`` with inverse mass ``1/m``: the bristles ``s_k = R_k + a P_k v`` of its
    sticking contacts substituted,

        (I + (a/m) [sum_stick (a k_t + c_t) P_k + sum_slip g_k (P_k - u_k u_k^T)]) v
            = R_v - (a/m) sum_stick k_t P_k R_k,

    a symmetric positive definite 3 x 3 system (``P_k = I - n_k n_k^T``)."""
    n = system.node_count
    s_count = system.slots_per_node
    bristle_at = bristle_offset(n)
    count = slots[0]
    q = 0
    while q < count:
        end, i, v = _node_run(slots, q, s_count, n)
        inv_m = system.node_inverse_mass[i]
        m00, m01, m02, m11, m12, m22 = 1.0, 0.0, 0.0, 1.0, 0.0, 1.0
        r0, r1, r2 = w[v], w[v + 1], w[v + 2]
        for p in range(q, end):
            b = bristle_at + 3 * slots[p + 1]
            nx, ny, nz = law[p, 0], law[p, 1], law[p, 2]
            ux, uy, uz = 0.0, 0.0, 0.0
            if law[p, 5] == 0.0:
                c = a * inv_m * (a * law[p, 3] + law[p, 4])
                e = a * inv_m * law[p, 3]
                sx, sy, sz = w[b], w[b + 1], w[b + 2]
                sn = sx * nx + sy * ny + sz * nz
                r0 -= e * (sx - sn * nx)
                r1 -= e * (sy - sn * ny)
                r2 -= e * (sz - sn * nz)
            else:
                c = a * inv_m * law[p, 5]
                ux, uy, uz = law[p, 6], law[p, 7], law[p, 8]
            m00 += c * (1.0 - nx * nx - ux * ux)
            m01 -= c * (nx * ny + ux * uy)
            m02 -= c * (nx * nz + ux * uz)
            m11 += c * (1.0 - ny * ny - uy * uy)
            m12 -= c * (ny * nz + uy * uz)
            m22 += c * (1.0 - nz * nz - uz * uz)
        # Cramer's rule on the symmetric matrix
        c00 = m11 * m22 - m12 * m12
        c01 = m02 * m12 - m01 * m22
        c02 = m01 * m12 - m02 * m11
        det = m00 * c00 + m01 * c01 + m02 * c02
        c11 = m00 * m22 - m02 * m02
        c12 = m01 * m02 - m00 * m12
        c22 = m00 * m11 - m01 * m01
        dx = (c00 * r0 + c01 * r1 + c02 * r2) / det
        dy = (c01 * r0 + c11 * r1 + c12 * r2) / det
        dz = (c02 * r0 + c12 * r1 + c22 * r2) / det
        w[v] = dx
        w[v + 1] = dy
        w[v + 2] = dz
        fx, fy, fz = 0.0, 0.0, 0.0
        for p in range(q, end):
            b = bristle_at + 3 * slots[p + 1]
            nx, ny, nz = law[p, 0], law[p, 1], law[p, 2]
            dn = dx * nx + dy * ny + dz * nz
            px, py, pz = dx - dn * nx, dy - dn * ny, dz - dn * nz
            if law[p, 5] == 0.0:
                w[b] += a * px
                w[b + 1] += a * py
                w[b + 2] += a * pz
                fi[b] = px
                fi[b + 1] = py
                fi[b + 2] = pz
                sx, sy, sz = w[b], w[b + 1], w[b + 2]
                sn = sx * nx + sy * ny + sz * nz
                fx -= law[p, 3] * (sx - sn * nx) + law[p, 4] * px
                fy -= law[p, 3] * (sy - sn * ny) + law[p, 4] * py
                fz -= law[p, 3] * (sz - sn * nz) + law[p, 4] * pz
            else:  # a slipping contact's deflection is explicit: L w has no part there
                fi[b] = 0.0
                fi[b + 1] = 0.0
                fi[b + 2] = 0.0
                ux, uy, uz = law[p, 6], law[p, 7], law[p, 8]
                du = px * ux + py * uy + pz * uz
                fx -= law[p, 5] * (px - du * ux)
                fy -= law[p, 5] * (py - du * uy)
                fz -= law[p, 5] * (pz - du * uz)
        fi[v] = inv_m * fx
        fi[v + 1] = inv_m * fy
        fi[v + 2] = inv_m * fz
        q = end


@kernel
def add_implicit(coefficient, fi, w, system, slots):
    """``w += coefficient fi`` on the implicit set's components (each node's velocity once,
    each sticking bristle)."""
    n = system.node_count
    s_count = system.slots_per_node
    bristle_at = bristle_offset(n)
    count = slots[0]
    q = 0
    while q < count:
        end, _, v = _node_run(slots, q, s_count, n)
        for c in range(3):
            w[v + c] += coefficient * fi[v + c]
        for p in range(q, end):
            b = bristle_at + 3 * slots[p + 1]
            for c in range(3):
                w[b + c] += coefficient * fi[b + c]
        q = end


@kernel
def start_step(t, h, y, system, mem, work, st, split, parallel, extended, shaped):
    """The start ``y_n`` of a step ``h`` from ``(t, y)``: ``st.base = D(tail + h/2) y`` (the
    damping's half-step that ``y`` still owes, ``clock[CLOCK_TAIL]``, and the step's own first
    half, in one call of the sub-flow: rkc.py), the rates there into ``st.k[0]`` and the
    implicit set from them (:func:`implicit_set`). The threads' stretch at the accepted step
    before ``y``'s is put back first (``damp.step_stretch[0]``), so that a step tried again
    finds the tail's snaps as its first try did."""
    tail = st.clock[CLOCK_TAIL]
    stretch = st.damp.start_stretch
    for p in range(stretch.shape[0]):
        stretch[p] = st.damp.step_stretch[0, p]
    base = st.base
    for c in range(y.shape[0]):
        base[c] = y[c]
    damp_state(tail, 0.5 * h, 2.0 * tail, base, system, st, parallel)
    rhs(t, base, st.k[0], system, mem, work, None, split, parallel, extended, shaped)
    st.counters[RHS_EVALUATIONS] += 1
    implicit_set(system, work, st.implicit_slots, st.implicit_law)
    st.clock[CLOCK_PLANNED] = h


@kernel
def end_step(t_new, h, h_next, y_new, z, system, mem, work, st, split, parallel, extended,
             shaped):
    """The end of a step ``h`` at ``(t_new, y_new)``: ``z = D(h/2 + h_next/2) y_new``, the
    damping's second half-step and, unless the step ends on a stop (``h_next = 0``), the next
    step's first, in one call; the rates at ``z`` into ``st.k[STAGES]``. The threads' stretch
    at the step's start is kept first (``damp.step_stretch[1]``), the call overwriting it."""
    stretch = st.damp.start_stretch
    for p in range(stretch.shape[0]):
        st.damp.step_stretch[1, p] = stretch[p]
    for c in range(y_new.shape[0]):
        z[c] = y_new[c]
    damp_state(0.5 * h, 0.5 * h_next, h, z, system, st, parallel)
    rhs(t_new, z, st.k[STAGES], system, mem, work, None, split, parallel, extended, shaped)
    st.counters[RHS_EVALUATIONS] += 1


@kernel(inline="always")
def _owing_tail(y, y_new, z, system):
    """``y = z`` but for what the damping changed, the node velocities and the threads'
    dissipated energy, which are ``y_new``'s: the state at the step's end that still owes the
    damping's tail, with the contact memory's changes to ``z`` (the bristles' resets, the
    energy they book, the bodies' quaternions) carried over."""
    n = system.node_count
    dissipated = energy_offset(n, system.slots_per_node) + ENERGY_THREAD_DISSIPATED
    for c in range(y.shape[0]):
        y[c] = z[c]
    for c in range(velocity_offset(n), bristle_offset(n)):
        y[c] = y_new[c]
    y[dissipated] = y_new[dissipated]


@kernel
def integrate_imex(target, y, system, mem, work, st, smp, split, parallel, extended, shaped):
    """Take accepted steps of the ARK pair until ``t == target`` (module docstring); returns a
    status code, ``PAUSED`` as dopri5's ``integrate_to`` (``split``, always on: the damping's
    sub-flow, rkc.py). ``st.k`` holds the rates (:data:`RATE_ROWS`); ``st.implicit_slots``
    and ``st.implicit_law`` the implicit set (:func:`implicit_set`, made at each step's start
    from the rates there).

    The damping's half-steps of consecutive steps are one call of the sub-flow (Strang's
    splitting with its halves merged): between stops ``y`` is the explicit flow's end, owing
    the damping's tail ``h/2`` (``clock[CLOCK_TAIL]``), and the next step's start ``D(h/2 +
    h_next/2) y``, with its rates, is made at the end of the step before, where they are also
    what the contact memory and the onset test read. A step that ends on a stop takes the
    tail alone, so that ``y`` is the state there. A step tried again with another length makes
    its start anew (:func:`start_step`)."""
    n_state = y.shape[0]
    n = system.node_count
    rtol = st.settings.rtol
    min_step = st.settings.min_step
    norm = int(st.settings.norm)
    k = st.k
    y_new = st.y_new
    z = st.y_tmp
    err = st.err
    clock = st.clock
    slots = st.implicit_slots
    law = st.implicit_law
    base = st.base
    retries = 0
    rejected_last = False
    while clock[CLOCK_TIME] < target:
        t = clock[CLOCK_TIME]
        if log_full(system, mem):
            return LOG_FULL
        h, t_new, landing = land(
            t, bounded_step(clock[CLOCK_STEP], y, system, st.settings, extended), target)
        a = h * GAMMA
        if h != clock[CLOCK_PLANNED]:
            start_step(t, h, y, system, mem, work, st, split, parallel, extended, shaped)
        # a step that lands on a stop takes its last stage (c = 1) just before it, as dopri5's
        last = np.nextafter(t_new, -np.inf) if landing else t + h
        for s in range(1, STAGES):
            # R = h sum_q (a^E_sq f_E,q + a^I_sq L w_q), f_E = f - L w (the component loop
            # innermost, so that it vectorises)
            for c in range(n_state):
                z[c] = 0.0
            for q in range(s):
                coefficient = h * A_EXPLICIT[s, q]
                if coefficient != 0.0:
                    for c in range(n_state):
                        z[c] += coefficient * k[q, c]
            for q in range(1, s):
                add_implicit(h * (A_IMPLICIT[s, q] - A_EXPLICIT[s, q]), k[STAGES + q], z,
                             system, slots)
            # the last stage's L w is not read again: y_new is its scratch
            solve_stage(a, z, k[STAGES + s] if s < STAGES - 1 else y_new, system, slots, law)
            for c in range(n_state):
                z[c] += base[c]
            rhs(last if s == STAGES - 1 else t + C[s] * h, z, k[s], system, mem, work, None,
                split, parallel, extended, shaped)
        st.counters[RHS_EVALUATIONS] += STAGES - 1
        for c in range(n_state):
            y_new[c] = base[c]
            err[c] = 0.0
        for q in range(STAGES):
            weight = h * B[q]
            estimate = h * (B[q] - B_EMBEDDED[q])
            if weight != 0.0:
                for c in range(n_state):
                    y_new[c] += weight * k[q, c]
            if estimate != 0.0:
                for c in range(n_state):
                    err[c] += estimate * k[q, c]
        # the error estimate filtered by (I - h gamma L)^-1 on the implicit set (Hairer and
        # Wanner, Solving ODEs II, IV.8): the stiff components' estimate is damped as the
        # method damps them; the others are left as they are (z is the solve's scratch)
        solve_stage(a, err, z, system, slots, law)
        e = error_norm(err, base, y_new, st.atol, rtol, norm)
        if e <= 1.0:
            factor = 10.0 if e == 0.0 else min(10.0, max(0.2, 0.9 * e ** (
                ERROR_EXPONENT + 0.75 * CONTROL_BETA) * clock[CLOCK_ERROR] ** CONTROL_BETA))
            if rejected_last:
                factor = min(factor, 1.0)
            # the next step as the loop's head will take it (the tail alone before a stop)
            h_next = 0.0 if landing else land(t_new, bounded_step(
                h * factor, y_new, system, st.settings, extended), target)[0]
            end_step(t_new, h, h_next, y_new, z, system, mem, work, st, split, parallel,
                     extended, shaped)
            if work.scalars[SCALAR_NEW_RATIO] > system.onset_tolerance and \
                    retries < MAX_ONSET_RETRIES:
                # the interpolant's end slope is the rates at z: the velocities after the
                # damping between the steps, to the onset's tolerance, which the retry tests
                theta = locate_onset(t, base, k, h, system, work, extended, shaped, HERMITE)
                if 0.0 < theta < 1.0 and theta * h > min_step:
                    clock[CLOCK_STEP] = theta * h
                    clock[CLOCK_PLANNED] = 0.0
                    retries += 1
                    st.counters[ONSET_RETRIES] += 1
                    continue
            clock[CLOCK_PREVIOUS] = t
            clock[CLOCK_TIME] = t_new
            for c in range(n_state):
                k[0, c] = k[STAGES, c]
            for p in range(st.damp.start_stretch.shape[0]):
                st.damp.step_stretch[0, p] = st.damp.step_stretch[1, p]
            st.counters[ACCEPTED] += 1
            # the contact memory at z, where the rates were evaluated: the next step's start
            status = settle_contacts(t_new, t, z, k[0], system, mem, work, st, None, split,
                                     parallel, extended, shaped)
            if status != OK:
                return status
            if landing:
                for c in range(n_state):
                    y[c] = z[c]
                clock[CLOCK_TAIL] = 0.0
                clock[CLOCK_PLANNED] = 0.0
            else:
                _owing_tail(y, y_new, z, system)
                for c in range(n_state):
                    base[c] = z[c]
                implicit_set(system, work, slots, law)
                clock[CLOCK_TAIL] = 0.5 * h
                clock[CLOCK_PLANNED] = h_next
            pause = step_done(y, system, work, st, smp)
            if not landing:  # a step cut short to land on a stop says little of the next
                clock[CLOCK_ERROR] = max(e, 1e-4)
            if not landing or h * factor > clock[CLOCK_STEP]:
                clock[CLOCK_STEP] = h * factor
            retries = 0
            rejected_last = False
            if pause:
                return PAUSED
        else:
            st.counters[REJECTED] += 1
            rejected_last = True
            clock[CLOCK_PLANNED] = 0.0
            if math.isfinite(e):
                clock[CLOCK_STEP] = h * max(0.2, 0.9 * e ** ERROR_EXPONENT)
            else:
                clock[CLOCK_STEP] = 0.25 * h
            if clock[CLOCK_STEP] < min_step:
                st.fail[FAIL_TIME] = t
                st.fail[FAIL_WHERE] = largest_error_node(err, base, y_new, st.atol, rtol, n)
                st.fail[FAIL_OTHER] = -1
                st.fail[FAIL_VALUE] = clock[CLOCK_STEP]
                return NOT_FINITE if not math.isfinite(e) else STEP_COLLAPSE
    return DONE
