"""Compiled adaptive Dormand-Prince 5(4) with contact-onset location (SPEC 10).

:func:`advance` steps inside compiled code (by this module's Dormand-Prince, or the fixed
step of ``semi_implicit.py``) through a list of stop times (output samples and force-law
breakpoints) and returns to Python only when its sample buffer is full, the contact-event log
needs flushing, the accepted steps reach ``Stepper.pause_at`` (so that the driver can write,
report progress and heed signals), the run ends, or the integration fails. Which stepper runs,
with or without the damping sub-flow, serial or on all cores, are compile-time switches
(``fixed``, ``split``, ``parallel``: None or not, see ``kernels/__init__.py``): a run compiles
its own method's code only. Per-contact memory
is updated between accepted steps only, so a rejected step leaves no trace.

Step control follows ``ode45``/scipy's ``RK45``: error estimate ``h sum E_s k_s``, scaled by
``atol + rtol max(|y|, |y_new|)`` per component, max-norm (``ode45``) or RMS norm (scipy),
factor ``0.9 err^(-1/5)`` within ``[0.2, 10]``. Two limits are added for contact:

* no node moves more than ``max_displacement_fraction`` of its radius in one step, so no step
  jumps across a thin body or a rim;
* a step that ends with a contact that began inside it and already penetrates deeper than
  ``onset_tolerance`` of the node radius is redone, shortened to end just after the onset
  (located on the step's dense output), so the onset speed ``v0`` is the approach rate at the
  onset, not at the end of a deep first step.
"""

import math
from typing import NamedTuple

import numpy as np
from . import kernel
from .damping import damp_state
from .geometry import (FACE_BOTTOM, FACE_GROUND, FACE_TOP, debris_contact,
                       displacement_limit)
from .memory import OK, PAIR_OVERFLOW, active_contact_count, find_candidates, update_memory
from .rhs import rhs, rhs_inline, rhs_without_friction
from .semi_implicit import integrate_fixed
from .state import (  # noqa: F401 (the status codes and counters are read as dopri.X)
                    ACCEPTED, BUFFER_FULL, DAMPING_EVALUATIONS, DONE, INT_NEW_A, INT_NEW_B,
                    INT_NEW_KIND, INT_PAIR_COUNT, LOG_FULL, NOT_FINITE, ONSET_RETRIES, PAUSED,
                    REJECTED,
                    RHS_EVALUATIONS, SAMPLE_EVALUATIONS, SCALAR_CONTACT_ENERGY,
                    SCALAR_NEW_RATIO, STEP_COLLAPSE, THREAD_SNAPS, Damping)
from .threads import (count_snaps, hold_thread_force_peak, thread_elastic_energy,
                      thread_force_on_nodes)

C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0])
B = np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])
A = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [1 / 5, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3 / 40, 9 / 40, 0.0, 0.0, 0.0, 0.0],
    [44 / 45, -56 / 15, 32 / 9, 0.0, 0.0, 0.0],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0.0, 0.0],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656, 0.0],
    list(B)])
E = np.array([-71 / 57600, 0.0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
# dense output (Shampine's, as scipy's RK45): y(t + theta h) = y + h K^T (P [theta..theta^4])
P = np.array([
    [1.0, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 131558114200 / 32700410799, -68118460800 / 10900136933,
     87487479700 / 32700410799],
    [0.0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
    [0.0, 127303824393 / 49829197408, -318862633887 / 49829197408,
     701980252875 / 199316789632],
    [0.0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
    [0.0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423]])

NORM_MAX = 0
NORM_RMS = 1
MAX_ONSET_RETRIES = 8

class Stepper(NamedTuple):
    k: np.ndarray          # (7, n) stages
    y_new: np.ndarray      # (n,)
    y_tmp: np.ndarray      # (n,)
    err: np.ndarray        # (n,) error estimate
    atol: np.ndarray       # (n,) per-component absolute tolerance
    settings: np.ndarray   # (7,) rtol, max_step, min_step, max_displacement_fraction, norm,
    #                        time_step (semi-implicit; 0 for the adaptive steppers),
    #                        contact_resolution (semi-implicit)
    clock: np.ndarray      # (3,) t, h, previous t
    counters: np.ndarray   # (7,) int64, see state.ACCEPTED..
    pause_at: np.ndarray   # (1,) int64: return PAUSED once counters[ACCEPTED] reaches it
    fail: np.ndarray       # (4,) time, node (0-based) or count, other, value
    taut: np.ndarray       # (P,) int8: 1 where the thread was taut (T > 0) after the last step
    # the damping sub-flow of dopri5-rkc and semi-implicit (damping.py); empty otherwise
    base: np.ndarray       # (n,) the state after the first damping half-step (dopri5-rkc)
    damp: Damping


class Samples(NamedTuple):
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
    energy: np.ndarray           # (K, 7) J: kinetic, thread elastic, contact elastic,
    #                              thread dissipated, contact dissipated, external work,
    #                              bristle reset work
    momentum: np.ndarray         # (K, 3) kg m/s
    contact_count: np.ndarray    # (K, 2) int: node-debris, node-node


@kernel
def error_norm(err, y, y_new, atol, rtol, norm):
    """Scaled error norm (max or RMS); returns inf if anything is not finite."""
    acc = 0.0
    for c in range(err.shape[0]):
        scale = atol[c] + rtol * max(abs(y[c]), abs(y_new[c]))
        e = abs(err[c]) / scale
        if not math.isfinite(e):
            return math.inf
        if norm == NORM_MAX:
            if e > acc:
                acc = e
        else:
            acc += e * e
    if norm == NORM_RMS:
        acc = math.sqrt(acc / max(err.shape[0], 1))
    return acc


@kernel
def initial_step(t, y, f0, sys, mem, work, st, norm, parallel):
    """Hairer-Norsett-Wanner starting step (as scipy's ``select_initial_step``, order 4)."""
    rtol = st.settings[0]
    # error_norm(x, y, y) is the norm of x scaled by atol + rtol |y|
    d0 = error_norm(y, y, y, st.atol, rtol, norm)
    d1 = error_norm(f0, y, y, st.atol, rtol, norm)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    y1 = st.y_tmp
    for c in range(y.shape[0]):
        y1[c] = y[c] + h0 * f0[c]
    f1 = st.k[1]
    rhs(t + h0, y1, f1, sys, mem, work, parallel)
    st.counters[RHS_EVALUATIONS] += 1
    diff = st.y_new
    for c in range(y.shape[0]):
        diff[c] = f1[c] - f0[c]
    d2 = error_norm(diff, y, y, st.atol, rtol, norm) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 5.0)
    return min(100.0 * h0, h1)


@kernel
def _dense(y, k, h, theta, c):
    """Component ``c`` of the dense output at ``t + theta h``."""
    acc = 0.0
    for s in range(7):
        b = theta * (P[s, 0] + theta * (P[s, 1] + theta * (P[s, 2] + theta * P[s, 3])))
        acc += k[s, c] * b
    return y[c] + h * acc


@kernel
def _onset_penetration(theta, y, k, h, sys, work):
    """Penetration of the newest contact at ``t + theta h`` on the dense output."""
    if work.ints[INT_NEW_KIND] == 1:
        i = work.ints[INT_NEW_A]
        j = work.ints[INT_NEW_B]
        dx = _dense(y, k, h, theta, 3 * j) - _dense(y, k, h, theta, 3 * i)
        dy = _dense(y, k, h, theta, 3 * j + 1) - _dense(y, k, h, theta, 3 * i + 1)
        dz = _dense(y, k, h, theta, 3 * j + 2) - _dense(y, k, h, theta, 3 * i + 2)
        return sys.node_radius[i] + sys.node_radius[j] - math.sqrt(dx * dx + dy * dy + dz * dz)
    slot = work.ints[INT_NEW_A]
    i = slot // sys.slots_per_node
    local = slot % sys.slots_per_node
    d = 0
    while d + 1 < sys.debris_slot_offset.shape[0] and sys.debris_slot_offset[d + 1] <= local:
        d += 1
    f = local - sys.debris_slot_offset[d]
    delta, _, _, _, _ = debris_contact(
        sys.debris_type[d], sys.geometry_mode, f, _dense(y, k, h, theta, 3 * i),
        _dense(y, k, h, theta, 3 * i + 1), _dense(y, k, h, theta, 3 * i + 2),
        sys.node_radius[i], sys.debris_center[d, 0], sys.debris_center[d, 1],
        sys.debris_center[d, 2], sys.debris_axis[d, 0], sys.debris_axis[d, 1],
        sys.debris_axis[d, 2], sys.debris_radius[d], sys.debris_half_height[d])
    return delta


@kernel
def locate_onset(y, k, h, sys, work):
    """Step fraction ``theta`` at which the newest contact's penetration reaches half the
    onset tolerance, by bisection on the dense output; -1 if it cannot be bracketed."""
    if work.ints[INT_NEW_KIND] == 1:
        radius = min(sys.node_radius[work.ints[INT_NEW_A]], sys.node_radius[work.ints[INT_NEW_B]])
    else:
        radius = sys.node_radius[work.ints[INT_NEW_A] // sys.slots_per_node]
    target = 0.5 * sys.onset_tolerance * radius
    lo = 0.0
    hi = 1.0
    if _onset_penetration(lo, y, k, h, sys, work) >= target:
        return -1.0
    if _onset_penetration(hi, y, k, h, sys, work) <= target:
        return -1.0
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        if _onset_penetration(mid, y, k, h, sys, work) > target:
            hi = mid
        else:
            lo = mid
    return hi


@kernel
def _largest_error_node(err, y, y_new, atol, rtol, n):
    worst = 0.0
    where = 0
    for c in range(err.shape[0]):
        e = abs(err[c]) / (atol[c] + rtol * max(abs(y[c]), abs(y_new[c])))
        if not math.isfinite(e) or e > worst:
            worst = e if math.isfinite(e) else math.inf
            where = c
            if not math.isfinite(e):
                break
    if where < 6 * n:
        return (where % (3 * n)) // 3
    return -1


@kernel
def integrate_to(target, y, sys, mem, work, st, smp, split, parallel):
    """Take accepted steps until ``t == target``; returns a status code. Returns ``PAUSED``
    after the step that brings the accepted steps to ``st.pause_at[0]``; called again, it goes
    on as if it had not returned. ``split``: None, or the damping's sub-flow around each step
    (dopri5-rkc); ``parallel``: None, or on all cores (compile-time switches)."""
    n_state = y.shape[0]
    n = sys.node_count
    rtol = st.settings[0]
    max_step = st.settings[1]
    min_step = st.settings[2]
    disp_fraction = st.settings[3]
    norm = int(st.settings[4])
    contacts_possible = sys.debris_type.shape[0] > 0 or sys.self_contact
    k = st.k
    y_new = st.y_new
    y_tmp = st.y_tmp
    err = st.err
    log_capacity = mem.log_a.shape[0]
    retries = 0
    rejected_last = False
    while st.clock[0] < target:
        t = st.clock[0]
        if mem.log_count[0] + active_contact_count(sys, mem) + 1 > log_capacity:
            return LOG_FULL
        h = min(st.clock[1], max_step)
        if contacts_possible:
            h = min(h, displacement_limit(y, sys, disp_fraction))
        landing = False
        if t + h >= target - 1e-12 * max(1.0, abs(target)):
            h = target - t
            landing = True
        t_new = target if landing else t + h
        base = y
        if split is not None:
            # Strang splitting: the damping's first half-step, then the explicit step from it
            base = st.base
            for c in range(n_state):
                base[c] = y[c]
            damp_state(0.0, 0.5 * h, 0.0, base, sys, st, parallel)
            rhs_inline(t, base, k[0], sys, mem, work, parallel)
            st.counters[RHS_EVALUATIONS] += 1
        # stages 2..6, then the first-same-as-last stage at y_new (row 6 of A is B)
        for s in range(1, 7):
            stage_y = y_new if s == 6 else y_tmp
            for c in range(n_state):
                stage_y[c] = base[c]
            for q in range(s):  # component loop innermost, so it vectorises
                a = h * A[s, q]
                if a != 0.0:
                    for c in range(n_state):
                        stage_y[c] += a * k[q, c]
            rhs_inline(t_new if s == 6 else t + C[s] * h, stage_y, k[s], sys, mem, work,
                       parallel)
        st.counters[RHS_EVALUATIONS] += 6
        for c in range(n_state):
            err[c] = 0.0
        for q in range(7):
            a = h * E[q]
            if a != 0.0:
                for c in range(n_state):
                    err[c] += a * k[q, c]
        e = error_norm(err, base, y_new, st.atol, rtol, norm)
        if e <= 1.0:
            if work.scalars[SCALAR_NEW_RATIO] > sys.onset_tolerance and \
                    retries < MAX_ONSET_RETRIES:
                theta = locate_onset(base, k, h, sys, work)
                if 0.0 < theta < 1.0 and theta * h > min_step:
                    st.clock[1] = theta * h
                    retries += 1
                    st.counters[ONSET_RETRIES] += 1
                    continue
            st.clock[2] = t
            st.clock[0] = t_new
            if split is not None:
                # the damping's second half-step (two half-steps damp the stiff modes more
                # than one sub-step over both would, which the explicit step needs)
                damp_state(0.5 * h, 0.0, h, y_new, sys, st, parallel)
            for c in range(n_state):
                y[c] = y_new[c]
                k[0, c] = k[6, c]
            st.counters[ACCEPTED] += 1
            status, refresh = update_memory(t_new, t, y, sys, mem, work, st.fail, st.atol)
            if status != OK:
                return status
            if refresh:
                rhs(t_new, y, k[0], sys, mem, work, parallel)
                st.counters[RHS_EVALUATIONS] += 1
            st.counters[THREAD_SNAPS] += count_snaps(work.tension, st.taut)
            if smp.count[0] < smp.time.shape[0]:
                hold_thread_force_peak(y, sys, work, smp.node_thread_force_peak[smp.count[0]])
            factor = 10.0 if e == 0.0 else min(10.0, max(0.2, 0.9 * e ** -0.2))
            if rejected_last:
                factor = min(factor, 1.0)
            # a step cut short to land on a stop time does not shrink the next one
            if not landing or h * factor > st.clock[1]:
                st.clock[1] = h * factor
            retries = 0
            rejected_last = False
            if st.counters[ACCEPTED] >= st.pause_at[0]:
                return PAUSED
        else:
            st.counters[REJECTED] += 1
            rejected_last = True
            if math.isfinite(e):
                st.clock[1] = h * max(0.2, 0.9 * e ** -0.2)
            else:
                st.clock[1] = 0.25 * h
            if st.clock[1] < min_step:
                st.fail[0] = t
                st.fail[1] = _largest_error_node(err, y, y_new, st.atol, rtol, n)
                st.fail[2] = -1
                st.fail[3] = st.clock[1]
                return NOT_FINITE if not math.isfinite(e) else STEP_COLLAPSE
    return DONE


@kernel
def tangent_basis(nx, ny, nz, face, ax, ay, az):
    """``t1``: the frame X axis on caps and the ground, the body axis on the lateral face and
    rims, projected on the tangent plane; ``t2 = n x t1``."""
    if face == FACE_TOP or face == FACE_BOTTOM or face == FACE_GROUND:
        rx, ry, rz = 1.0, 0.0, 0.0
        if abs(nx) > 0.9:
            rx, ry, rz = 0.0, 1.0, 0.0
    else:
        rx, ry, rz = ax, ay, az
    rn = rx * nx + ry * ny + rz * nz
    tx, ty, tz = rx - rn * nx, ry - rn * ny, rz - rn * nz
    m = math.sqrt(tx * tx + ty * ty + tz * tz)
    tx, ty, tz = tx / m, ty / m, tz / m
    return tx, ty, tz, ny * tz - nz * ty, nz * tx - nx * tz, nx * ty - ny * tx


@kernel
def record_sample(t, y, sys, mem, work, st, smp, parallel):
    """Write the state and diagnostics at ``t`` into the next row of ``smp``."""
    row = smp.count[0]
    n = sys.node_count
    s_count = sys.slots_per_node
    rhs(t, y, st.y_tmp, sys, mem, work, parallel)
    st.counters[SAMPLE_EVALUATIONS] += 1
    pos = y[: 3 * n].reshape((n, 3))
    vel = y[3 * n: 6 * n].reshape((n, 3))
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
        smp.contact_force[row, i, :] = 0.0
        smp.friction_state[row, i] = -1
        smp.friction_limit[row, i] = 0.0
        smp.tangential_velocity[row, i, :] = 0.0
        smp.friction_force[row, i, :] = 0.0
        if best < 0:
            continue
        local = best % s_count
        d = 0
        while d + 1 < sys.debris_slot_offset.shape[0] and sys.debris_slot_offset[d + 1] <= local:
            d += 1
        nx, ny, nz = work.slot_normal[best, 0], work.slot_normal[best, 1], work.slot_normal[best, 2]
        t1x, t1y, t1z, t2x, t2y, t2z = tangent_basis(nx, ny, nz, work.slot_face[best],
                                                      sys.debris_axis[d, 0],
                                                      sys.debris_axis[d, 1],
                                                      sys.debris_axis[d, 2])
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
                                  if sys.self_contact else 0)
    # thread forces alone, for the per-node resultant (paper Fig. 7)
    thread_force_on_nodes(y, sys, work)
    for p in range(work.tension.shape[0]):
        smp.thread_tension[row, p] = work.tension[p]
    peak = smp.node_thread_force_peak.shape[1] > 0
    kinetic = 0.0
    px = 0.0
    py = 0.0
    pz = 0.0
    for i in range(n):
        m = sys.node_mass[i]
        fx, fy, fz = work.force[i, 0], work.force[i, 1], work.force[i, 2]
        smp.node_thread_force[row, i] = math.sqrt(fx * fx + fy * fy + fz * fz)
        if peak:
            smp.node_thread_force_peak[row, i] = max(smp.node_thread_force_peak[row, i],
                                                     smp.node_thread_force[row, i])
        kinetic += 0.5 * m * (vel[i, 0] ** 2 + vel[i, 1] ** 2 + vel[i, 2] ** 2)
        px += m * vel[i, 0]
        py += m * vel[i, 1]
        pz += m * vel[i, 2]
    e_at = 6 * n + 3 * n * s_count
    smp.energy[row, 0] = kinetic
    smp.energy[row, 1] = thread_elastic_energy(pos, sys.thread_i, sys.thread_j,
                                               sys.thread_rest_length, sys.thread_stiffness)
    smp.energy[row, 2] = contact_energy
    smp.energy[row, 3] = y[e_at]
    smp.energy[row, 4] = y[e_at + 1]
    smp.energy[row, 5] = y[e_at + 2]
    smp.energy[row, 6] = y[e_at + 3]
    smp.momentum[row, 0] = px
    smp.momentum[row, 1] = py
    smp.momentum[row, 2] = pz
    smp.count[0] = row + 1
    if row + 1 < smp.time.shape[0]:
        smp.node_thread_force_peak[row + 1, :] = 0.0


@kernel(inline="always")
def _start_rates(t, y, sys, mem, work, st, fixed, parallel):
    if fixed is None:
        rhs(t, y, st.k[0], sys, mem, work, parallel)
    else:
        rhs_without_friction(t, y, st.k[0], sys, mem, work, parallel)
    st.counters[RHS_EVALUATIONS] += 1


@kernel
def start(y, sys, mem, work, st, fixed, parallel):
    """Evaluate ``f(t0, y0)`` (without the friction for the semi-implicit stepper, ``fixed``
    not None, which applies it as impulses), register contacts present at ``t0`` and pick the
    first step."""
    t = st.clock[0]
    if sys.self_contact and not find_candidates(y, sys, mem, work):
        st.fail[0] = t
        st.fail[1] = mem.candidate_i.shape[0]
        st.fail[2] = mem.candidate_i.shape[0]
        return PAIR_OVERFLOW
    _start_rates(t, y, sys, mem, work, st, fixed, parallel)
    count_snaps(work.tension, st.taut)  # sets the threads' state at t0; no snap yet
    status, refresh = update_memory(t, t, y, sys, mem, work, st.fail, st.atol)
    if refresh:
        _start_rates(t, y, sys, mem, work, st, fixed, parallel)
    if st.clock[1] <= 0.0:
        st.clock[1] = initial_step(t, y, st.k[0], sys, mem, work, st, int(st.settings[4]),
                                   parallel)
    return status


@kernel
def advance(stop_time, stop_is_sample, stop_index, y, sys, mem, work, st, smp, fixed, split,
            parallel):
    """Integrate through ``stop_time[stop_index[0]:]``, recording samples at the stops flagged
    in ``stop_is_sample``, by :func:`integrate_to` (``fixed`` None) or
    ``semi_implicit.integrate_fixed``; return a status code (``DONE``, ``BUFFER_FULL``,
    ``LOG_FULL``, ``PAUSED`` or a negative failure). ``fixed``, ``split``, ``parallel``: the
    method's compile-time switches (module docstring)."""
    capacity = smp.time.shape[0]
    while stop_index[0] < stop_time.shape[0]:
        if stop_is_sample[stop_index[0]] and smp.count[0] >= capacity:
            return BUFFER_FULL
        if fixed is None:
            status = integrate_to(stop_time[stop_index[0]], y, sys, mem, work, st, smp, split,
                                  parallel)
        else:
            status = integrate_fixed(stop_time[stop_index[0]], y, sys, mem, work, st, smp,
                                     parallel)
        if status != DONE:
            return status
        if stop_is_sample[stop_index[0]]:
            record_sample(st.clock[0], y, sys, mem, work, st, smp, parallel)
        stop_index[0] += 1
    return DONE
