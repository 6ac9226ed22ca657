"""The threads' damping as a separate sub-flow, for ``integrator.method = "dopri5-rkc"``.

Stiffness-proportional damping ``beta k`` gives the net's highest mode the real eigenvalue
``-beta omega_max^2`` (about -6.4e6 1/s for the 81 x 81 net), which bounds an explicit step to
a few tenths of a microsecond. The method splits the equations of motion (Strang):

    y_{n+1} = D(h/2) o E(h) o D(h/2) y_n

``E`` is Dormand-Prince on every force but the threads' damping (the elastic tension
``k (l - l0)`` stays); ``D(tau)`` is the damping alone, at fixed positions,

    m_i dv_i/dt = sum_p d_p e_p (+ on node i, - on node j),
    d_p = max(beta k_p v_rp, -k_p (l_p - l_p0))   for a stretched thread, 0 otherwise,

so that the thread's total tension ``k (l - l0) + d`` is never compressive (Eq. 3). ``D`` is
integrated by a damped second-order Runge-Kutta-Chebyshev method (Sommeijer, Shampine and
Verwer 1998) whose stage count grows with ``sqrt(tau rho)``, ``rho`` the spectral radius of
the damping; its large damping parameter ``RKC_DAMPING`` makes it damp the stiff modes by at
least a factor of two per sub-step from four stages on (0.75 with two), as the exact flow does
(by far more). ``D`` conserves linear and angular momentum (central pair forces at fixed
positions) and only removes kinetic energy: that loss is the threads' dissipated energy,
booked exactly. A thread that snaps taut inside a step is damped only after the snap
(:func:`prepare`).

What splitting cannot do (docs/notes.md): an overdamped thread's slow relaxation, a balance of
its elastic and damping forces, comes out right only where ``h beta k / m`` is small, so the
threads' tensions at snaps are not dopri5's.
"""

import math

from . import kernel
from .state import DAMPING_EVALUATIONS
from .threads import add_pair_force, thread_geometry

# the damping parameter epsilon of the Chebyshev polynomial: w0 = 1 + epsilon / s^2.
# 4 gives |R| <= 0.46 on the stiff part of the stability interval (s >= 5), 0.45-0.46 s^2 long
RKC_DAMPING = 4.0
MAX_STAGES = 256


@kernel(inline="always")
def _chebyshev_step(x, t0, t1, d0, d1, e0, e1):
    """``T_(j-1), T_j`` and their first and second derivatives at ``x`` from those of
    ``T_(j-2), T_(j-1)``: ``T_j = 2 x T_(j-1) - T_(j-2)``, differentiated twice."""
    return (t1, 2.0 * x * t1 - t0, d1, 2.0 * t1 + 2.0 * x * d1 - d0,
            e1, 4.0 * d1 + 2.0 * x * e1 - e0)


@kernel
def _chebyshev(s, x):
    """``T_s(x), T_s'(x), T_s''(x)`` by the three-term recurrence."""
    t0, t1 = 1.0, x
    d0, d1 = 0.0, 1.0
    e0, e1 = 0.0, 0.0
    if s == 0:
        return t0, d0, e0
    for _ in range(1, s):
        t0, t1, d0, d1, e0, e1 = _chebyshev_step(x, t0, t1, d0, d1, e0, e1)
    return t1, d1, e1


@kernel
def rkc_parameters(s):
    """``w0, w1`` of the ``s``-stage method and the length of its real stability interval,
    ``(1 + w0) / w1`` (the stability polynomial is ``a_s + b_s T_s(w0 + w1 z)``)."""
    w0 = 1.0 + RKC_DAMPING / (s * s)
    _, d, e = _chebyshev(s, w0)
    w1 = d / e
    return w0, w1, (1.0 + w0) / w1


@kernel
def rkc_stages(z):
    """Fewest stages (>= 2) whose stability interval holds ``[-z, 0]``."""
    s = max(2, int(math.sqrt(z / 0.47)))
    while s < MAX_STAGES and rkc_parameters(s)[2] < z:
        s += 1
    return s


@kernel
def prepare(pos, tail, head, ended, thread_i, thread_j, rest_length, stiffness, beta, node_mass,
            taut, geometry, node_rate, start_stretch):
    """Collect the stretched threads for ``D(tail + head)``: their nodes ``i, j`` into ``taut``
    (P, 2), unit vector ``e`` (i to j), damping ``beta k`` and clip ``k (l - l0)`` into
    ``geometry`` (P, 5); every thread's stretch replaces its ``start_stretch``.

    ``tail`` is the damping of the step that ended here, ``ended`` s long (dopri5-rkc's
    Strang splitting calls with ``tail = 0, head = h / 2`` before a step and ``tail = h / 2,
    head = 0, ended = h`` after it; the semi-implicit stepper with ``tail = ended = h`` after
    its step). The damping force jumps from 0 to ``beta k v_r`` when a thread snaps taut: a
    thread slack at the step's start (``start_stretch`` ``s_0 <= 0``) and stretched now
    (``s_1 > 0``) snapped at ``theta = s_0 / (s_0 - s_1)`` of it (linear in between), so its
    tail is ``(1 - theta) ended`` instead of ``tail``: its ``beta k`` is scaled by
    ``((1 - theta) ended + head) / (tail + head)``. Without this the snap's damping impulse
    is off by up to ``beta k v_r tail`` (first order in h).

    Returns ``(count, rho)``: ``rho = max_i 2 sum_p beta k_p / m_i`` over the stretched
    threads of node ``i`` bounds the spectral radius of the damping (block Gershgorin).
    ``node_rate`` (N) is left holding ``1 / m_i``.
    """
    count = 0
    for i in range(node_rate.shape[0]):
        node_rate[i] = 0.0
    for p in range(thread_i.shape[0]):
        i = thread_i[p]
        j = thread_j[p]
        dx, dy, dz, length, stretch = thread_geometry(pos, i, j, rest_length[p])
        s0 = start_stretch[p]
        start_stretch[p] = stretch
        if stretch <= 0.0:
            continue
        c = beta * stiffness[p]
        if tail > 0.0 and s0 <= 0.0:
            c *= ((1.0 - s0 / (s0 - stretch)) * ended + head) / (tail + head)
        taut[count, 0] = i
        taut[count, 1] = j
        geometry[count, 0] = dx / length
        geometry[count, 1] = dy / length
        geometry[count, 2] = dz / length
        geometry[count, 3] = c
        geometry[count, 4] = stiffness[p] * stretch
        node_rate[i] += c
        node_rate[j] += c
        count += 1
    rho = 0.0
    for i in range(node_rate.shape[0]):
        inv_m = 1.0 / node_mass[i]
        rho = max(rho, 2.0 * node_rate[i] * inv_m)
        node_rate[i] = inv_m
    return count, rho


@kernel
def damping_acceleration(vel, count, taut, geometry, inv_mass, out):
    """``out = M^-1 sum_p d_p (+e_p on i, -e_p on j)`` for the velocities ``vel`` (N, 3)."""
    out[:, :] = 0.0
    for q in range(count):
        i = taut[q, 0]
        j = taut[q, 1]
        ex, ey, ez = geometry[q, 0], geometry[q, 1], geometry[q, 2]
        vr = ((vel[j, 0] - vel[i, 0]) * ex + (vel[j, 1] - vel[i, 1]) * ey
              + (vel[j, 2] - vel[i, 2]) * ez)
        d = max(geometry[q, 3] * vr, -geometry[q, 4])
        add_pair_force(out, i, j, d * ex, d * ey, d * ez)
    for i in range(out.shape[0]):
        out[i, 0] *= inv_mass[i]
        out[i, 1] *= inv_mass[i]
        out[i, 2] *= inv_mass[i]


@kernel
def _kinetic(vel, node_mass):
    e = 0.0
    for i in range(vel.shape[0]):
        e += 0.5 * node_mass[i] * (vel[i, 0] ** 2 + vel[i, 1] ** 2 + vel[i, 2] ** 2)
    return e


@kernel
def damping_substep(tail, head, ended, y, energy_at, sys, taut, geometry, node_rate, buf,
                    start_stretch):
    """Advance the velocities in ``y`` by the damping sub-flow ``D(tau)``, ``tau = tail +
    head`` (module docstring), and add the kinetic energy it removes to the threads'
    dissipated energy ``y[energy_at]``. ``tail``, ``head``, ``ended`` and ``start_stretch``:
    see :func:`prepare`.

    Damped RKC2 (``s`` stages, ``b_0 = b_1 = b_2``, ``b_j = T_j''(w0) / T_j'(w0)^2``):
    ``Y_1 = Y_0 + mu~_1 tau F_0``,
    ``Y_j = (1 - mu_j - nu_j) Y_0 + mu_j Y_(j-1) + nu_j Y_(j-2) + mu~_j tau F(Y_(j-1))
    + gamma~_j tau F_0`` with ``mu~_1 = b_1 w1``, ``mu_j = 2 b_j w0 / b_(j-1)``,
    ``nu_j = -b_j / b_(j-2)``, ``mu~_j = 2 b_j w1 / b_(j-1)``,
    ``gamma~_j = -(1 - b_(j-1) T_(j-1)(w0)) mu~_j``. ``buf`` is (5, N, 3) scratch.

    Returns the number of damping evaluations (0 when no thread is stretched).
    """
    n = sys.node_count
    pos = y[: 3 * n].reshape((n, 3))
    vel = y[3 * n: 6 * n].reshape((n, 3))
    tau = tail + head
    count, rho = prepare(pos, tail, head, ended, sys.thread_i, sys.thread_j,
                         sys.thread_rest_length, sys.thread_stiffness, sys.beta, sys.node_mass,
                         taut, geometry, node_rate, start_stretch)
    if count == 0 or tau <= 0.0:
        return 0
    evaluations = 0
    # an interval beyond MAX_STAGES is split into equal RKC steps
    pieces = 1
    while rkc_stages(tau * rho / pieces) >= MAX_STAGES:
        pieces *= 2
    h = tau / pieces
    s = rkc_stages(h * rho)
    w0, w1, _ = rkc_parameters(s)
    kinetic0 = _kinetic(vel, sys.node_mass)
    y0 = buf[0]
    f0 = buf[1]
    fj = buf[2]
    for _ in range(pieces):
        for i in range(n):
            for c in range(3):
                y0[i, c] = vel[i, c]
        damping_acceleration(y0, count, taut, geometry, node_rate, f0)
        evaluations += 1
        # b_j from T_j(w0), T_j'(w0), T_j''(w0), carried along the stages
        _, d2, e2 = _chebyshev(2, w0)
        b_jm2 = e2 / (d2 * d2)          # b_0 = b_2
        b_jm1 = b_jm2                   # b_1 = b_2
        t_prev, t_cur = 1.0, w0          # T_0, T_1
        d_prev, d_cur = 0.0, 1.0         # T_0', T_1'
        e_prev, e_cur = 0.0, 0.0         # T_0'', T_1''
        # Y_1 into buf[3]; Y_(j-1), Y_(j-2) alternate between buf[3] and buf[4]
        a = 3
        b = 4
        mt = b_jm1 * w1 * h
        for i in range(n):
            for c in range(3):
                buf[a, i, c] = y0[i, c] + mt * f0[i, c]
                buf[b, i, c] = y0[i, c]
        for j in range(2, s + 1):
            # now t_prev = T_(j-1)(w0), t_cur = T_j(w0)
            t_prev, t_cur, d_prev, d_cur, e_prev, e_cur = _chebyshev_step(
                w0, t_prev, t_cur, d_prev, d_cur, e_prev, e_cur)
            b_j = e_cur / (d_cur * d_cur)
            mu = 2.0 * b_j * w0 / b_jm1
            nu = -b_j / b_jm2
            mut = 2.0 * b_j * w1 / b_jm1
            gam = -(1.0 - b_jm1 * t_prev) * mut
            damping_acceleration(buf[a], count, taut, geometry, node_rate, fj)
            evaluations += 1
            keep = 1.0 - mu - nu
            for i in range(n):
                for c in range(3):
                    buf[b, i, c] = (keep * y0[i, c] + mu * buf[a, i, c] + nu * buf[b, i, c]
                                    + h * (mut * fj[i, c] + gam * f0[i, c]))
            a, b = b, a
            b_jm2, b_jm1 = b_jm1, b_j
        for i in range(n):
            for c in range(3):
                vel[i, c] = buf[a, i, c]
    y[energy_at] += kinetic0 - _kinetic(vel, sys.node_mass)
    return evaluations


@kernel
def damp_state(tail, head, ended, y, sys, st):
    """The damping sub-flow ``D(tail + head)`` on ``y`` (:func:`prepare`) with a stepper's
    scratch in ``st``, counting its evaluations."""
    n = sys.node_count
    st.counters[DAMPING_EVALUATIONS] += damping_substep(
        tail, head, ended, y, 6 * n + 3 * n * sys.slots_per_node, sys, st.damp_taut,
        st.damp_geometry, st.damp_rate, st.damp_buf, st.damp_stretch)
