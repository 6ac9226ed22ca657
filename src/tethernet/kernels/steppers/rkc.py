"""The threads' damping as a separate sub-flow by Runge-Kutta-Chebyshev, for
``integrator.method = "dopri5-rkc"`` and ``"semi-implicit"``.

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

Only the nodes that a stretched thread pulls change in ``D``; the stages hold those alone. The
nodes are split by index into ``state.NET_PARTS`` parts (a net's neighbours mostly share
one); each part numbers its own pulled nodes and sums, on them, its own threads and its ends
of the threads it shares with another part. So the parts run on all cores with no race
(``integrator.parallel``), and the sums' order, hence the result bit for bit, is fixed by the
parts, not by the cores.

What splitting cannot do (docs/notes.md): an overdamped thread's slow relaxation, a balance of
its elastic and damping forces, comes out right only where ``h beta k / m`` is small, so the
threads' tensions at snaps are not dopri5's.
"""

import math

from numba import prange

from .. import kernel
from ..layout import (DAMPING_EVALUATIONS, ENERGY_THREAD_DISSIPATED, bristle_offset,
                      energy_offset, velocity_offset)
from ..state import NET_PARTS
from ..threads import add_part_force, thread_geometry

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


@kernel(inline="always")
def _measure_thread(p, pos, tail, head, ended, thread_i, thread_j, rest_length, stiffness, beta,
                    geometry, taut, start_stretch):
    """Thread ``p`` for ``D(tail + head)``: if stretched, ``taut[p] = 1`` and its unit vector
    ``e`` (i to j), damping ``beta k`` and clip ``k (l - l0)`` into ``geometry[p]``; its
    stretch replaces ``start_stretch[p]``.

    ``tail`` is the damping of the step that ended here, ``ended`` s long (dopri5-rkc's
    Strang splitting calls with ``tail = 0, head = h / 2`` before a step and ``tail = h / 2,
    head = 0, ended = h`` after it; imex's with ``tail = h / 2, head = h_next / 2, ended = h``
    between two steps; the semi-implicit stepper with ``tail = ended = h`` after its step). The damping force jumps from 0 to ``beta k v_r`` when a thread snaps taut: a
    thread slack at the step's start (``start_stretch`` ``s_0 <= 0``) and stretched now
    (``s_1 > 0``) snapped at ``theta = s_0 / (s_0 - s_1)`` of it (linear in between), so its
    tail is ``(1 - theta) ended`` instead of ``tail``: its ``beta k`` is scaled by
    ``((1 - theta) ended + head) / (tail + head)``. Without this the snap's damping impulse
    is off by up to ``beta k v_r tail`` (first order in h).
    """
    dx, dy, dz, length, stretch = thread_geometry(pos, thread_i[p], thread_j[p],
                                                  rest_length[p])
    s0 = start_stretch[p]
    start_stretch[p] = stretch
    if stretch <= 0.0:
        taut[p] = 0
        return
    taut[p] = 1
    c = beta * stiffness[p]
    if tail > 0.0 and s0 <= 0.0:
        c *= ((1.0 - s0 / (s0 - stretch)) * ended + head) / (tail + head)
    inv_length = 1.0 / length
    geometry[p, 0] = dx * inv_length
    geometry[p, 1] = dy * inv_length
    geometry[p, 2] = dz * inv_length
    geometry[p, 3] = c
    geometry[p, 4] = stiffness[p] * stretch


@kernel(inline="always")
def _first_number(part, n):
    """The first of part ``part``'s numbers: ``ceil(part N / PARTS)``, the first node index
    ``i`` with ``i PARTS // N == part``."""
    return (part * n + NET_PARTS - 1) // NET_PARTS


@kernel(inline="always")
def _numbers(part, node_count, n):
    """``(lo, hi)``: the sub-flow's numbers in use for part ``part``'s pulled nodes."""
    lo = _first_number(part, n)
    return lo, lo + node_count[part]


@kernel(inline="always")
def _number(node, place, number_node, inv_mass, next_number):
    """The sub-flow's number of ``node``, given at its first appearance (``next_number``,
    then the next one); returns ``(number, next_number)``. ``inv_mass`` sums ``beta k`` until
    :func:`_gather_part` ends."""
    a = place[node]
    if a < 0:
        a = next_number
        place[node] = a
        number_node[a] = node
        inv_mass[a, 0] = 0.0
        next_number += 1
    return a, next_number


@kernel(inline="always")
def _gather_part(part, thread_i, thread_j, thread_class, class_start, taut, geometry, place,
                 number_node, node_count, node_part, inv_node_mass, rows, row_nodes,
                 row_thread, class_end, inv_mass, part_rho):
    """Part ``part``'s stretched threads, its own (class ``2 part``) and those it shares
    with another part (``2 part + 1``), into ``rows``, ``row_thread`` and ``row_nodes`` (their
    nodes in the sub-flow's numbers), from ``class_start[c]`` to ``class_end[c]``; the part's
    nodes that they pull, the only ones whose velocities ``D`` changes, numbered in order of
    first appearance from the part's first number (``place``, ``number_node``,
    ``node_count``); ``inv_mass = 1 / m`` by the numbers (per component), and ``part_rho =
    max_i 2 sum_p beta k_p / m_i`` over the part's nodes. A shared thread's other end is
    numbered by its own part: :func:`prepare` fills it in after every part is done."""
    n = place.shape[0]
    lo = _first_number(part, n)
    for i in range(lo, _first_number(part + 1, n)):
        place[i] = -1
    next_number = lo
    for c in range(2 * part, 2 * part + 2):
        # the stretched threads first, without a branch on the data
        q = class_start[c]
        for r in range(class_start[c], class_start[c + 1]):
            p = thread_class[r]
            row_thread[q] = p
            q += taut[p]
        class_end[c] = q
        for q in range(class_start[c], class_end[c]):
            p = row_thread[q]
            for e in range(5):
                rows[q, e] = geometry[p, e]
            rate = geometry[p, 3]
            i = thread_i[p]
            j = thread_j[p]
            if c == 2 * part or node_part[i] == part:
                a, next_number = _number(i, place, number_node, inv_mass, next_number)
                inv_mass[a, 0] += rate
                row_nodes[q, 0] = a
            if c == 2 * part or node_part[j] == part:
                b, next_number = _number(j, place, number_node, inv_mass, next_number)
                inv_mass[b, 0] += rate
                row_nodes[q, 1] = b
    node_count[part] = next_number - lo
    rho = 0.0
    for a in range(lo, next_number):
        inv_m = inv_node_mass[number_node[a]]
        rho = max(rho, 2.0 * inv_mass[a, 0] * inv_m)
        for c in range(3):
            inv_mass[a, c] = inv_m
    part_rho[part] = rho


@kernel
def _finish_prepare(thread_i, thread_j, class_start, class_end, place, row_nodes, row_thread,
                    part_rho):
    """Both ends of every shared thread's rows in the sub-flow's numbers (each part numbered
    its own); returns ``(rows, rho)``: the rows of stretched threads (a shared thread has
    two) and the block Gershgorin bound ``rho`` of the damping's spectral radius."""
    count = 0
    rho = 0.0
    for part in range(NET_PARTS):
        count += class_end[2 * part] - class_start[2 * part]
        count += class_end[2 * part + 1] - class_start[2 * part + 1]
        for q in range(class_start[2 * part + 1], class_end[2 * part + 1]):
            p = row_thread[q]
            row_nodes[q, 0] = place[thread_i[p]]
            row_nodes[q, 1] = place[thread_j[p]]
        rho = max(rho, part_rho[part])
    return count, rho


@kernel
def prepare(pos, tail, head, ended, thread_i, thread_j, rest_length, stiffness, beta,
            geometry, taut, start_stretch, thread_class, class_start, place, number_node,
            node_count, node_part, inv_node_mass, rows, row_nodes, row_thread, class_end,
            inv_mass, part_rho):
    """The stretched threads and the nodes they pull, part by part, for ``D(tail + head)``:
    :func:`_measure_thread` for every thread, :func:`_gather_part` for every part,
    :func:`_finish_prepare`. Returns ``(rows, rho)``."""
    for p in range(thread_i.shape[0]):
        _measure_thread(p, pos, tail, head, ended, thread_i, thread_j, rest_length, stiffness,
                        beta, geometry, taut, start_stretch)
    for part in range(NET_PARTS):
        _gather_part(part, thread_i, thread_j, thread_class, class_start, taut, geometry, place,
                     number_node, node_count, node_part, inv_node_mass, rows, row_nodes,
                     row_thread, class_end, inv_mass, part_rho)
    return _finish_prepare(thread_i, thread_j, class_start, class_end, place, row_nodes,
                           row_thread, part_rho)


@kernel(parallel=True)
def prepare_parallel(pos, tail, head, ended, thread_i, thread_j, rest_length, stiffness, beta,
                     geometry, taut, start_stretch, thread_class, class_start, place,
                     number_node, node_count, node_part, inv_node_mass, rows, row_nodes,
                     row_thread, class_end, inv_mass, part_rho):
    """:func:`prepare` on all cores: the same result, bit for bit (each loop writes only its
    own thread's or part's entries)."""
    for p in prange(thread_i.shape[0]):
        _measure_thread(p, pos, tail, head, ended, thread_i, thread_j, rest_length, stiffness,
                        beta, geometry, taut, start_stretch)
    for part in prange(NET_PARTS):
        _gather_part(part, thread_i, thread_j, thread_class, class_start, taut, geometry, place,
                     number_node, node_count, node_part, inv_node_mass, rows, row_nodes,
                     row_thread, class_end, inv_mass, part_rho)
    return _finish_prepare(thread_i, thread_j, class_start, class_end, place, row_nodes,
                           row_thread, part_rho)


@kernel
def run_prepare(parallel, tail, head, ended, pos, system, damp):
    """:func:`prepare`, or :func:`prepare_parallel` unless ``parallel`` is None (a
    compile-time switch), on the scratch ``damp`` (numba's parallel loops are given arrays: a
    named tuple's arrays written inside them are not written back)."""
    if parallel is not None:
        return prepare_parallel(pos, tail, head, ended, system.thread_i, system.thread_j,
                                system.thread_rest_length, system.thread_stiffness, system.beta,
                                damp.geometry, damp.taut, damp.start_stretch, system.thread_class,
                                system.class_start, damp.place, damp.node, damp.node_count,
                                system.node_part, system.node_inverse_mass, damp.rows,
                                damp.row_nodes, damp.row_thread, damp.class_end, damp.inv_mass,
                                damp.part_rho)
    return prepare(pos, tail, head, ended, system.thread_i, system.thread_j,
                   system.thread_rest_length, system.thread_stiffness, system.beta, damp.geometry,
                   damp.taut, damp.start_stretch, system.thread_class, system.class_start,
                   damp.place, damp.node, damp.node_count, system.node_part,
                   system.node_inverse_mass, damp.rows, damp.row_nodes, damp.row_thread,
                   damp.class_end, damp.inv_mass, damp.part_rho)


@kernel(inline="always")
def _thread_damping(vel, rows, q, i, j):
    """Row ``q``'s thread's damping force on node i, ``d_p e_p`` with ``d_p = max(beta k v_r,
    -k (l - l0))`` (the module docstring); ``-d_p e_p`` acts on node j."""
    ex, ey, ez = rows[q, 0], rows[q, 1], rows[q, 2]
    vr = ((vel[j, 0] - vel[i, 0]) * ex + (vel[j, 1] - vel[i, 1]) * ey
          + (vel[j, 2] - vel[i, 2]) * ez)
    d = max(rows[q, 3] * vr, -rows[q, 4])
    return d * ex, d * ey, d * ez


@kernel(inline="always")
def _part_forces(part, vel, out, rows, row_nodes, class_start, class_end, node_part):
    """``out += sum_p d_p (+e_p on i, -e_p on j)`` on part ``part``'s nodes, for the
    velocities ``vel`` (the sub-flow's numbering): its own threads, and its ends of the
    threads it shares with another part (each computed by both). A node's number is in its
    part's range of indices, so ``node_part`` tells a number's part too.

    The rows are walked from 0 in views of their class and the node numbers are unsigned:
    numba then leaves out its test for a negative index (which wraps around) at every access
    (numba/numba#929). On capture-large's states this loop takes 22 us a stage instead of 34
    (serial)."""
    for c in range(2 * part, 2 * part + 2):
        start = class_start[c]
        stop = class_end[c]
        own = c == 2 * part
        class_rows = rows[start:stop]
        class_nodes = row_nodes[start:stop]
        for q in range(stop - start):
            i = class_nodes[q, 0]
            j = class_nodes[q, 1]
            fx, fy, fz = _thread_damping(vel, class_rows, q, i, j)
            add_part_force(out, part, own, node_part, i, j, fx, fy, fz)


@kernel(inline="always")
def _stage_part(part, first, buf, a, b, h, keep, mu, nu, mut, gam, rows, row_nodes,
                class_start, class_end, node_part, node_count, inv_mass):
    """One Runge-Kutta-Chebyshev stage (:func:`damping_substep`) on part ``part``'s nodes.
    ``first``: ``F_0 = F(Y_0)`` into ``buf[1]``, ``Y_1`` into ``buf[a]`` and ``Y_0`` into
    ``buf[b]``; otherwise ``Y_j`` from ``F(Y_(j-1))`` (``Y_(j-1)`` in ``buf[a]``) over
    ``Y_(j-2)`` in ``buf[b]``. ``buf[0]`` holds ``Y_0``, ``buf[2]`` the forces (zero between
    stages). Reads ``buf[a]`` of other parts' nodes, writes only its own, through flat views
    of them walked from 0 (no negative-index tests, :func:`_part_forces`)."""
    lo, hi = _numbers(part, node_count, inv_mass.shape[0])
    m = 3 * (hi - lo)
    y0 = buf[0, lo:hi].reshape(m)
    f0 = buf[1, lo:hi].reshape(m)
    fj = buf[2, lo:hi].reshape(m)
    ya = buf[a, lo:hi].reshape(m)
    yb = buf[b, lo:hi].reshape(m)
    inv_m = inv_mass[lo:hi].reshape(m)
    if first:
        for k in range(m):
            f0[k] = 0.0
            fj[k] = 0.0
        _part_forces(part, buf[0], buf[1], rows, row_nodes, class_start, class_end, node_part)
        for k in range(m):
            f0[k] *= inv_m[k]
            ya[k] = y0[k] + mut * h * f0[k]
            yb[k] = y0[k]
        return
    _part_forces(part, buf[a], buf[2], rows, row_nodes, class_start, class_end, node_part)
    for k in range(m):
        yb[k] = (keep * y0[k] + mu * ya[k] + nu * yb[k]
                 + h * (mut * (fj[k] * inv_m[k]) + gam * f0[k]))
        fj[k] = 0.0


@kernel
def stage(first, buf, a, b, h, keep, mu, nu, mut, gam, rows, row_nodes, class_start, class_end,
          node_part, node_count, inv_mass):
    """:func:`_stage_part` for every part."""
    for part in range(NET_PARTS):
        _stage_part(part, first, buf, a, b, h, keep, mu, nu, mut, gam, rows, row_nodes,
                    class_start, class_end, node_part, node_count, inv_mass)


@kernel(parallel=True)
def stage_parallel(first, buf, a, b, h, keep, mu, nu, mut, gam, rows, row_nodes, class_start,
                   class_end, node_part, node_count, inv_mass):
    """:func:`stage` on all cores, part by part: the same result, bit for bit."""
    for part in prange(NET_PARTS):
        _stage_part(part, first, buf, a, b, h, keep, mu, nu, mut, gam, rows, row_nodes,
                    class_start, class_end, node_part, node_count, inv_mass)


@kernel
def run_stage(parallel, first, system, damp, a, b, h, keep, mu, nu, mut, gam):
    """:func:`stage`, or :func:`stage_parallel` unless ``parallel`` is None, on the scratch
    ``damp`` (the parts of ``system``)."""
    if parallel is not None:
        stage_parallel(first, damp.buf, a, b, h, keep, mu, nu, mut, gam, damp.rows,
                       damp.row_nodes, system.class_start, damp.class_end, system.node_part,
                       damp.node_count, damp.inv_mass)
    else:
        stage(first, damp.buf, a, b, h, keep, mu, nu, mut, gam, damp.rows, damp.row_nodes,
              system.class_start, damp.class_end, system.node_part, damp.node_count,
              damp.inv_mass)


@kernel
def damping_substep(tail, head, ended, y, energy_at, system, damp, parallel):
    """Advance the velocities in ``y`` by the damping sub-flow ``D(tau)``, ``tau = tail +
    head`` (module docstring), and add the kinetic energy it removes to the threads'
    dissipated energy (``energy_at``: the energy block's offset). ``tail``, ``head`` and
    ``ended``: see :func:`_measure_thread`; ``damp`` is the scratch (``state.Damping``). The
    stages hold only the nodes that a stretched thread pulls, part by part (on all cores unless
    ``parallel`` is None).

    Damped RKC2 (``s`` stages, ``b_0 = b_1 = b_2``, ``b_j = T_j''(w0) / T_j'(w0)^2``):
    ``Y_1 = Y_0 + mu~_1 tau F_0``,
    ``Y_j = (1 - mu_j - nu_j) Y_0 + mu_j Y_(j-1) + nu_j Y_(j-2) + mu~_j tau F(Y_(j-1))
    + gamma~_j tau F_0`` with ``mu~_1 = b_1 w1``, ``mu_j = 2 b_j w0 / b_(j-1)``,
    ``nu_j = -b_j / b_(j-2)``, ``mu~_j = 2 b_j w1 / b_(j-1)``,
    ``gamma~_j = -(1 - b_(j-1) T_(j-1)(w0)) mu~_j``, ``F = M^-1 sum_p d_p e_p``.
    ``parallel``: None, or on all cores (a compile-time switch).

    Returns the number of damping evaluations (0 when no thread is stretched).
    """
    n = system.node_count
    pos = y[: velocity_offset(n)].reshape((n, 3))
    vel = y[velocity_offset(n): bristle_offset(n)].reshape((n, 3))
    tau = tail + head
    count, rho = run_prepare(parallel, tail, head, ended, pos, system, damp)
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
    y0 = damp.buf[0]
    for part in range(NET_PARTS):
        lo, hi = _numbers(part, damp.node_count, n)
        nodes = damp.node[lo:hi]
        part_y0 = y0[lo:hi]
        for q in range(hi - lo):
            for c in range(3):
                part_y0[q, c] = vel[nodes[q], c]
    for _ in range(pieces):
        # b_j from T_j(w0), T_j'(w0), T_j''(w0), carried along the stages
        _, d2, e2 = _chebyshev(2, w0)
        b_jm2 = e2 / (d2 * d2)          # b_0 = b_2
        b_jm1 = b_jm2                   # b_1 = b_2
        t_prev, t_cur = 1.0, w0          # T_0, T_1
        d_prev, d_cur = 0.0, 1.0         # T_0', T_1'
        e_prev, e_cur = 0.0, 0.0         # T_0'', T_1''
        # Y_1 into buf[3]; Y_(j-1), Y_(j-2) alternate between buf[3] and buf[4]. One call
        # site for every stage: a constant argument would compile a specialisation of its own
        a = 3
        b = 4
        b_j = b_jm1
        for j in range(1, s + 1):
            if j == 1:
                keep, mu, nu, mut, gam = 0.0, 0.0, 0.0, b_jm1 * w1, 0.0
            else:
                # now t_prev = T_(j-1)(w0), t_cur = T_j(w0)
                t_prev, t_cur, d_prev, d_cur, e_prev, e_cur = _chebyshev_step(
                    w0, t_prev, t_cur, d_prev, d_cur, e_prev, e_cur)
                b_j = e_cur / (d_cur * d_cur)
                mu = 2.0 * b_j * w0 / b_jm1
                nu = -b_j / b_jm2
                mut = 2.0 * b_j * w1 / b_jm1
                gam = -(1.0 - b_jm1 * t_prev) * mut
                keep = 1.0 - mu - nu
            run_stage(parallel, j == 1, system, damp, a, b, h, keep, mu, nu, mut, gam)
            evaluations += 1
            if j > 1:
                a, b = b, a
                b_jm2, b_jm1 = b_jm1, b_j
        for part in range(NET_PARTS):
            lo, hi = _numbers(part, damp.node_count, n)
            part_y0 = y0[lo:hi]
            part_end = damp.buf[a, lo:hi]
            for q in range(hi - lo):
                for c in range(3):
                    part_y0[q, c] = part_end[q, c]
    # the kinetic energy removed, 1/2 m (v0 - v1).(v0 + v1) on the nodes that changed
    removed = 0.0
    for part in range(NET_PARTS):
        lo, hi = _numbers(part, damp.node_count, n)
        nodes = damp.node[lo:hi]
        part_y0 = y0[lo:hi]
        for q in range(hi - lo):
            node = nodes[q]
            dot = 0.0
            for c in range(3):
                dot += (vel[node, c] - part_y0[q, c]) * (vel[node, c] + part_y0[q, c])
                vel[node, c] = part_y0[q, c]
            removed += 0.5 * system.node_mass[node] * dot
    y[energy_at + ENERGY_THREAD_DISSIPATED] += removed
    return evaluations


@kernel
def damp_state(tail, head, ended, y, system, st, parallel):
    """The damping sub-flow ``D(tail + head)`` on ``y`` (:func:`damping_substep`) with a
    stepper's scratch in ``st.damp``, counting its evaluations."""
    n = system.node_count
    st.counters[DAMPING_EVALUATIONS] += damping_substep(
        tail, head, ended, y, energy_offset(n, system.slots_per_node), system, st.damp, parallel)
