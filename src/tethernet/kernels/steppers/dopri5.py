"""Adaptive Dormand-Prince 5(4) with contact-onset location (docs/model.md §10): its tableau, error
norm, starting step, dense output and :func:`integrate_to`, the stepping loop (with the
threads' damping as a Strang-split sub-flow around each step where ``split`` is on: dopri5-rkc,
rkc.py). Per-contact memory is updated between accepted steps only, so a rejected step leaves
no trace.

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

import numpy as np

from .. import kernel
from ..geometry import body_contact
from ..bodies import FREE, body_pose, debris_pose, rotate, unit_quaternion
from ..layout import (ACCEPTED, BODY_CENTER, BODY_ORIENTATION, CLOCK_PREVIOUS, CLOCK_STEP,
                      CLOCK_TIME, DONE, FAIL_OTHER, FAIL_TIME, FAIL_VALUE, FAIL_WHERE, INT_NEW_A,
                      INT_NEW_B, INT_NEW_KIND, LOG_FULL, NOT_FINITE, ONSET_RETRIES, OK, PAUSED,
                      REJECTED, RHS_EVALUATIONS, SCALAR_NEW_RATIO, STEP_COLLAPSE)
from ..rhs import rhs
from .common import (NORM_MAX, NORM_RMS, bounded_step, land, log_full, settle_contacts,
                     step_done)
from .rkc import damp_state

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

MAX_ONSET_RETRIES = 8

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
def initial_step(t, y, f0, system, mem, work, st, norm, split, parallel, extended, shaped):
    """Hairer-Norsett-Wanner starting step (as scipy's ``select_initial_step``, order 4)."""
    rtol = st.settings.rtol
    # error_norm(x, y, y) is the norm of x scaled by atol + rtol |y|
    d0 = error_norm(y, y, y, st.atol, rtol, norm)
    d1 = error_norm(f0, y, y, st.atol, rtol, norm)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    y1 = st.y_tmp
    for c in range(y.shape[0]):
        y1[c] = y[c] + h0 * f0[c]
    f1 = st.k[1]
    rhs(t + h0, y1, f1, system, mem, work, None, split, parallel, extended, shaped)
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
def _dense(y, k, h, theta, c, dense):
    """Component ``c`` of the dense output at ``t + theta h``: ``y + h sum_s k_s (dense_s .
    [theta, theta^2, theta^3, theta^4])``, ``dense`` the method's table (:data:`P` here, the
    IMEX stepper's Hermite table in imex.py), one row per stage in ``k``."""
    acc = 0.0
    for s in range(dense.shape[0]):
        b = theta * (dense[s, 0] + theta * (dense[s, 1] + theta * (dense[s, 2]
                                                                  + theta * dense[s, 3])))
        acc += k[s, c] * b
    return y[c] + h * acc


@kernel
def _dense_pose(system, d, t, y, k, h, theta, extended, dense):
    """Debris ``d``'s centre, axis and orientation at ``t + theta h``, a free body's on the
    dense output: ``(cx, cy, cz, ax, ay, az, qw, qx, qy, qz)``. ``extended`` None (the paper's
    net, drive.py: no free body) compiles the other bodies' pose only."""
    if extended is not None:
        if system.debris_motion[d] == FREE:
            b = system.debris_block[d]
            o = b + BODY_ORIENTATION
            qw, qx, qy, qz = unit_quaternion(
                _dense(y, k, h, theta, o, dense), _dense(y, k, h, theta, o + 1, dense),
                _dense(y, k, h, theta, o + 2, dense), _dense(y, k, h, theta, o + 3, dense))
            ax, ay, az = rotate(qw, qx, qy, qz, 0.0, 0.0, 1.0)
            return (_dense(y, k, h, theta, b + BODY_CENTER, dense),
                    _dense(y, k, h, theta, b + BODY_CENTER + 1, dense),
                    _dense(y, k, h, theta, b + BODY_CENTER + 2, dense), ax, ay, az, qw, qx, qy,
                    qz)
    cx, cy, cz, ax, ay, az = debris_pose(system, d, t + theta * h, y, extended)
    _, _, _, qw, qx, qy, qz = body_pose(system, d, t + theta * h, y, extended)
    return cx, cy, cz, ax, ay, az, qw, qx, qy, qz


@kernel
def _onset_penetration(theta, t, y, k, h, system, work, extended, shaped, dense):
    """Penetration of the newest contact at ``t + theta h`` on the dense output (``dense``:
    :func:`_dense`)."""
    if work.ints[INT_NEW_KIND] == 1:
        i = work.ints[INT_NEW_A]
        j = work.ints[INT_NEW_B]
        dx = _dense(y, k, h, theta, 3 * j, dense) - _dense(y, k, h, theta, 3 * i, dense)
        dy = (_dense(y, k, h, theta, 3 * j + 1, dense)
              - _dense(y, k, h, theta, 3 * i + 1, dense))
        dz = (_dense(y, k, h, theta, 3 * j + 2, dense)
              - _dense(y, k, h, theta, 3 * i + 2, dense))
        return (system.node_radius[i] + system.node_radius[j]
                - math.sqrt(dx * dx + dy * dy + dz * dz))
    slot = work.ints[INT_NEW_A]
    i = slot // system.slots_per_node
    local = slot % system.slots_per_node
    d = 0
    while d + 1 < system.debris_slot_offset.shape[0] and system.debris_slot_offset[d + 1] <= local:
        d += 1
    f = local - system.debris_slot_offset[d]
    cx, cy, cz, ax, ay, az, qw, qx, qy, qz = _dense_pose(system, d, t, y, k, h, theta,
                                                         extended, dense)
    size = system.debris_size
    delta, _, _, _, _ = body_contact(
        system.debris_type[d], system.geometry_mode, f, _dense(y, k, h, theta, 3 * i, dense),
        _dense(y, k, h, theta, 3 * i + 1, dense), _dense(y, k, h, theta, 3 * i + 2, dense),
        system.node_radius[i], cx, cy, cz, ax, ay, az, qw, qx, qy, qz, size[d, 0], size[d, 1],
        size[d, 2], system.debris_mesh_root[d], system, work, slot, shaped)
    return delta


@kernel
def locate_onset(t, y, k, h, system, work, extended, shaped, dense):
    """Step fraction ``theta`` at which the newest contact's penetration reaches half the
    onset tolerance, by bisection on the dense output (``dense``: :func:`_dense`); -1 if it
    cannot be bracketed."""
    if work.ints[INT_NEW_KIND] == 1:
        radius = min(system.node_radius[work.ints[INT_NEW_A]],
                     system.node_radius[work.ints[INT_NEW_B]])
    else:
        radius = system.node_radius[work.ints[INT_NEW_A] // system.slots_per_node]
    target = 0.5 * system.onset_tolerance * radius
    lo = 0.0
    hi = 1.0
    if _onset_penetration(lo, t, y, k, h, system, work, extended, shaped, dense) >= target:
        return -1.0
    if _onset_penetration(hi, t, y, k, h, system, work, extended, shaped, dense) <= target:
        return -1.0
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        if _onset_penetration(mid, t, y, k, h, system, work, extended, shaped, dense) > target:
            hi = mid
        else:
            lo = mid
    return hi


@kernel
def largest_error_node(err, y, y_new, atol, rtol, n):
    """The node (0-based) whose position or velocity has the largest scaled error, or -1 where
    it is another component (where a failed step says it failed)."""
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
def integrate_to(target, y, system, mem, work, st, smp, split, parallel, extended, shaped):
    """Take accepted steps until ``t == target``; returns a status code. Returns ``PAUSED``
    after the step that brings the accepted steps to ``st.pause_at[0]``; called again, it goes
    on as if it had not returned. ``split``: None, or the damping's sub-flow around each step
    (dopri5-rkc); ``parallel``: None, or on all cores (compile-time switches)."""
    n_state = y.shape[0]
    n = system.node_count
    rtol = st.settings.rtol
    min_step = st.settings.min_step
    norm = int(st.settings.norm)
    k = st.k
    y_new = st.y_new
    y_tmp = st.y_tmp
    err = st.err
    clock = st.clock
    retries = 0
    rejected_last = False
    while clock[CLOCK_TIME] < target:
        t = clock[CLOCK_TIME]
        if log_full(system, mem):
            return LOG_FULL
        h, t_new, landing = land(
            t, bounded_step(clock[CLOCK_STEP], y, system, st.settings, extended), target)
        base = y
        if split is not None:
            # Strang splitting: the damping's first half-step, then the explicit step from it
            base = st.base
            for c in range(n_state):
                base[c] = y[c]
            damp_state(0.0, 0.5 * h, 0.0, base, system, st, parallel)
            rhs(t, base, k[0], system, mem, work, None, split, parallel, extended, shaped)
            st.counters[RHS_EVALUATIONS] += 1
        # stages 2..6, then the first-same-as-last stage at y_new (row 6 of A is B). A step
        # that lands on a stop takes its sixth stage (c = 1, in the solution) just before it:
        # a stop may be a breakpoint of a law in time (an applied force, a winch), whose
        # value from the right belongs to the next step, as does the last stage, its first
        last = np.nextafter(t_new, -np.inf) if landing else t + C[5] * h
        for s in range(1, 7):
            stage_y = y_new if s == 6 else y_tmp
            for c in range(n_state):
                stage_y[c] = base[c]
            for q in range(s):  # component loop innermost, so it vectorises
                a = h * A[s, q]
                if a != 0.0:
                    for c in range(n_state):
                        stage_y[c] += a * k[q, c]
            rhs(t_new if s == 6 else last if s == 5 else t + C[s] * h, stage_y, k[s], system,
                mem, work, None, split, parallel, extended, shaped)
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
            if work.scalars[SCALAR_NEW_RATIO] > system.onset_tolerance and \
                    retries < MAX_ONSET_RETRIES:
                theta = locate_onset(t, base, k, h, system, work, extended, shaped, P)
                if 0.0 < theta < 1.0 and theta * h > min_step:
                    clock[CLOCK_STEP] = theta * h
                    retries += 1
                    st.counters[ONSET_RETRIES] += 1
                    continue
            clock[CLOCK_PREVIOUS] = t
            clock[CLOCK_TIME] = t_new
            if split is not None:
                # the damping's second half-step (two half-steps damp the stiff modes more
                # than one sub-step over both would, which the explicit step needs)
                damp_state(0.5 * h, 0.0, h, y_new, system, st, parallel)
            for c in range(n_state):
                y[c] = y_new[c]
                k[0, c] = k[6, c]
            st.counters[ACCEPTED] += 1
            status = settle_contacts(t_new, t, y, k[0], system, mem, work, st, None, split,
                                     parallel, extended, shaped)
            if status != OK:
                return status
            pause = step_done(y, system, work, st, smp)
            factor = 10.0 if e == 0.0 else min(10.0, max(0.2, 0.9 * e ** -0.2))
            if rejected_last:
                factor = min(factor, 1.0)
            # a step cut short to land on a stop time does not shrink the next one
            if not landing or h * factor > clock[CLOCK_STEP]:
                clock[CLOCK_STEP] = h * factor
            retries = 0
            rejected_last = False
            if pause:
                return PAUSED
        else:
            st.counters[REJECTED] += 1
            rejected_last = True
            if math.isfinite(e):
                clock[CLOCK_STEP] = h * max(0.2, 0.9 * e ** -0.2)
            else:
                clock[CLOCK_STEP] = 0.25 * h
            if clock[CLOCK_STEP] < min_step:
                st.fail[FAIL_TIME] = t
                st.fail[FAIL_WHERE] = largest_error_node(err, y, y_new, st.atol, rtol, n)
                st.fail[FAIL_OTHER] = -1
                st.fail[FAIL_VALUE] = clock[CLOCK_STEP]
                return NOT_FINITE if not math.isfinite(e) else STEP_COLLAPSE
    return DONE
