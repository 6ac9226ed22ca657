"""Lines (docs/model.md §14.6): massless, tension-only lines run through a sequence of nodes
over pulleys, frictionless, so that one tension acts along the whole of a line, or holding it
by Coulomb friction, and whose natural length a winch changes -- the closing mechanism's
drawstring, the tether's winch.

Line ``l`` runs through the vertices ``System.line_node[line_start[l]:line_start[l + 1]]``
in turn, and back to the first where ``line_closed[l]``: a vertex ``v >= 0`` is node ``v``, a
vertex ``v < 0`` the body point ``p = -1 - v``, the point ``System.point_offset[p]`` (body
frame) of debris ``System.point_body[p]`` (a rigid chaser's winch, docs/model.md §14.7),
which takes the line's force there, and its moment about the body's centre (``r x F``, into
``Work.body_force``, ``body_torque``). Its length ``s`` is the sum of its segments' lengths.
Where ``line_segment_block[l] >= 0`` its pulleys hold it by Coulomb friction instead, each
segment with its own natural length and tension (:func:`pulley_line_forces`); the rest of
this docstring is the frictionless line's. An ideal winch's natural length ``L(t)``
(:func:`natural_length`) stays ``L0`` until the winch starts at ``t_s``, then changes at
``-rate`` until it reaches ``L_lock``, where it locks. An actuated winch (``line_block[l] >=
0``) has ``L`` and its reel speed ``v`` in the state: ``L' = v`` (0 at the lock, moving
towards it) and ``tau v' = r - v``, the command ``r`` of :func:`winch_command`. With ``k = EA
/ L``, the tension is

    T = max(0, k (s - L) + beta k (s' - L'))   where s > L, else 0,

``beta`` the net's threads' (docs/model.md §4), and it pulls each node towards its neighbours
along the line: ``T (u_out - u_in)``, ``u`` the segments' unit vectors.
"""

import math

from . import kernel
from .bodies import FREE, body_point, push_body
from .layout import (EVENT_CLOSING_LOCKED, EVENT_CLOSING_STARTED, EVENT_CLOSURE,
                     EVENT_FIRST_CONTACT, EVENT_MOUTH_CLOSED, WINCH_LENGTH, WINCH_SPEED)

# a winch's trigger: t = 0, or an event of Memory.events (its index)
TRIGGER_TIME = -1
TRIGGERS = {"time": TRIGGER_TIME, "first_contact": EVENT_FIRST_CONTACT,
            "closure": EVENT_CLOSURE, "closing_locked": EVENT_CLOSING_LOCKED}
# an actuated winch's command: the law's rate, or the commanded tension
CONTROL_RATE = 0
CONTROL_TENSION = 1
CONTROLS = {"rate": CONTROL_RATE, "tension": CONTROL_TENSION}


@kernel(inline="always")
def reel_start(system, events, line):
    """``t_s`` (s): the line's ``delay`` after its trigger, t = 0 or an event's instant (nan
    until it happens, ``Memory.events``)."""
    trigger = system.line_trigger[line]
    if trigger == TRIGGER_TIME:
        return system.line_delay[line]
    return events[trigger] + system.line_delay[line]


@kernel(inline="always")
def _locked(system, line, length):
    """True where an actuated winch's natural ``length`` is at or past its lock length (on the
    side of ``L0`` the winch reels to: a floor reeling in, a ceiling paying out)."""
    return (length - system.line_lock[line]) * (
        system.line_length[line] - system.line_lock[line]) <= 0.0


@kernel(inline="always")
def _at_lock(system, line, length, speed):
    """True where the winch is :func:`_locked` and ``speed`` would take it further."""
    return _locked(system, line, length) and speed * (
        system.line_length[line] - system.line_lock[line]) < 0.0


@kernel(inline="always")
def natural_length(system, events, line, t, y):
    """``(L, L')`` at ``t``. Ideal winch: ``L0`` before ``t_s``, ``L0 - rate (t - t_s)`` after,
    held at ``L_lock`` once it gets there (a negative rate pays the line out). Actuated winch:
    ``L`` and ``v`` from its block of ``y``, ``L' = v`` but 0 at the lock."""
    b = system.line_block[line]
    if b >= 0:
        length = y[b + WINCH_LENGTH]
        speed = y[b + WINCH_SPEED]
        return length, 0.0 if _at_lock(system, line, length, speed) else speed
    length0 = system.line_length[line]
    rate = system.line_rate[line]
    ts = reel_start(system, events, line)
    if rate == 0.0 or not t >= ts:  # not started (ts nan: no contact yet)
        return length0, 0.0
    length = length0 - rate * (t - ts)
    lock = system.line_lock[line]
    if (rate > 0.0 and length <= lock) or (rate < 0.0 and length >= lock):
        return lock, 0.0
    return length, -rate


@kernel(inline="always")
def winch_command(system, events, line, t, length, tension):
    """An actuated winch's commanded reel speed ``r`` (m/s, > 0 pays out) at ``t``: 0 before
    ``t_s``; then ``-rate`` (rate control) or ``gain (T - T_c)`` (tension control), within
    ``+-max_rate``; reeling in, times ``max(0, 1 - T / max_force)``, a motor's torque-speed
    line (the winch stalls and holds at ``max_force``, continuously, so a step never chatters
    on a switch); 0 where it would take ``L`` past the lock."""
    if not t >= reel_start(system, events, line):
        return 0.0
    if system.line_control[line] == CONTROL_TENSION:
        r = system.line_gain[line] * (tension - system.line_tension[line])
    else:
        r = -system.line_rate[line]
    limit = system.line_max_rate[line]
    r = min(max(r, -limit), limit)
    if r < 0.0:
        r *= max(0.0, 1.0 - tension / system.line_max_force[line])
    if _at_lock(system, line, length, r):
        return 0.0
    return r


@kernel(inline="always")
def _segment_count(system, line):
    count = system.line_start[line + 1] - system.line_start[line]
    return count if system.line_closed[line] else count - 1


@kernel(inline="always")
def _vertex(pos, vel, system, t, y, v):
    """Vertex ``v`` of a line (module docstring): its position, its velocity and, for a body
    point, its offset from the body's centre ``r`` (world frame; zeros for a node)."""
    if v >= 0:
        return (pos[v, 0], pos[v, 1], pos[v, 2], vel[v, 0], vel[v, 1], vel[v, 2],
                0.0, 0.0, 0.0)
    p = -1 - v
    return body_point(system, system.point_body[p], t, y, system.point_offset[p, 0],
                      system.point_offset[p, 1], system.point_offset[p, 2])


@kernel
def _segment(pos, vel, system, t, y, line, seg):
    """Segment ``seg`` of line ``line``: its end vertices ``i -> j`` (:func:`_vertex`),
    ``x_j - x_i``, its length and its rate of lengthening ``(x_j - x_i) . (v_j - v_i) / d``
    (0 where ``d`` is 0). Compiled once and called, not inlined (as ``bodies.body_point``):
    inlined into every use it made the lines' kernels a cold compile's largest part."""
    first = system.line_start[line]
    count = system.line_start[line + 1] - first
    i = system.line_node[first + seg]
    j = system.line_node[first + (seg + 1) % count]
    xi, yi, zi, uix, uiy, uiz, _, _, _ = _vertex(pos, vel, system, t, y, i)
    xj, yj, zj, ujx, ujy, ujz, _, _, _ = _vertex(pos, vel, system, t, y, j)
    dx, dy, dz = xj - xi, yj - yi, zj - zi
    d = math.sqrt(dx * dx + dy * dy + dz * dz)
    rate = 0.0
    if d > 0.0:
        rate = (dx * (ujx - uix) + dy * (ujy - uiy) + dz * (ujz - uiz)) / d
    return i, j, dx, dy, dz, d, rate


@kernel(inline="always")
def _pull(pos, vel, system, t, y, v, fx, fy, fz, force, body_force, body_torque):
    """Add the force ``f`` to vertex ``v``: to node ``v``'s ``force``, or to its body's
    ``body_force`` with its moment ``r x f`` about the centre in ``body_torque``. Returns the
    power of the force that holds a fixed or prescribed body's point on its path against
    ``f``, ``-f . u`` (external work, W; 0 for a node or a free body)."""
    if v >= 0:
        force[v, 0] += fx
        force[v, 1] += fy
        force[v, 2] += fz
        return 0.0
    d = system.point_body[-1 - v]
    _, _, _, ux, uy, uz, rx, ry, rz = _vertex(pos, vel, system, t, y, v)
    push_body(body_force, body_torque, d, fx, fy, fz, rx, ry, rz)
    if system.debris_motion[d] == FREE:
        return 0.0
    return -(fx * ux + fy * uy + fz * uz)


@kernel(inline="always")
def _pull_ends(pos, vel, system, t, y, i, j, f, dx, dy, dz, force, body_force, body_torque,
               holding):
    """Pull the ends of a segment ``i -> j`` (``x_j - x_i = (dx, dy, dz)``) towards each other
    by ``f`` times it (``f = T / d``): ``+f (x_j - x_i)`` on ``i``, the opposite on ``j``
    (:func:`_pull`). Returns ``holding`` plus the power of the forces that hold fixed or
    prescribed body points against them."""
    holding += _pull(pos, vel, system, t, y, i, f * dx, f * dy, f * dz, force, body_force,
                     body_torque)
    holding += _pull(pos, vel, system, t, y, j, -(f * dx), -(f * dy), -(f * dz), force,
                     body_force, body_torque)
    return holding


@kernel
def line_length(pos, vel, system, t, y, line):
    """The length ``s`` (m) of line ``line`` at ``t``, the nodes at ``pos`` (``y`` the state,
    for its body points)."""
    length = 0.0
    for seg in range(_segment_count(system, line)):
        length += _segment(pos, vel, system, t, y, line, seg)[5]
    return length


@kernel(inline="always")
def _stretched(pos, vel, system, t, y, line, seg, natural):
    """Segment ``seg`` of line ``line`` (:func:`_segment`) at its own ``natural`` length
    ``lambda``: with it, its stiffness ``k = EA / lambda`` and elastic tension ``k (d -
    lambda)`` (0 where it is slack); both infinite where ``lambda`` has run out (<= 0: the run
    then stops on a force that is not finite)."""
    i, j, dx, dy, dz, d, rate = _segment(pos, vel, system, t, y, line, seg)
    if natural <= 0.0:
        return i, j, dx, dy, dz, d, rate, math.inf, math.inf
    k = system.line_ea[line] / natural
    elastic = k * (d - natural) if d > natural else 0.0
    return i, j, dx, dy, dz, d, rate, k, elastic


@kernel(inline="always")
def _winch_share(system, line, seg, natural_rate):
    """The part of ``L'`` that the winch, at the line's first node, takes from segment
    ``seg``: half from each of a loop's segments beside it, all from an open line's first."""
    if system.line_closed[line]:
        last = _segment_count(system, line) - 1
        if seg == 0 and last == 0:
            return natural_rate
        return 0.5 * natural_rate if seg == 0 or seg == last else 0.0
    return natural_rate if seg == 0 else 0.0


@kernel
def pulley_line_forces(t, pos, vel, y, dydt, system, line, natural_rate, force, body_force,
                       body_torque, tensions):
    """A line whose pulleys hold it by Coulomb friction (docs/model.md §14.6), its segments'
    natural lengths ``lambda_j`` in its segment block of ``y``. The winch at its first node
    changes them by its share of ``L'`` (:func:`_winch_share`); at every other node, a pulley
    between segments ``a`` (in) and ``b`` (out) turning the line by ``phi`` (the angle between
    them), the line slips where the capstan bound ``T_a <= exp(mu phi) T_b`` (or the reverse)
    is exceeded, the elastic tensions' excess relaxing in the slip time ``tau``:

        w = (T_a - exp(mu phi) T_b) / ((k_a + k_b) tau)  into a (> 0), the reverse alike,

    ``lambda_a' += w``, ``lambda_b' -= w``. Each segment pulls its ends with ``T_j = max(0, k_j
    (d_j - lambda_j) + beta k_j (d_j' - lambda_j'))`` (0 slack), written to ``tensions``
    (``System.line_tension_at``). Returns the power dissipated (the damping's, and the slip's
    ``sum_j h_j lambda_j'`` less the winch's share, ``h_j = T_j + k_j (d_j - lambda_j)^2 / (2
    lambda_j)``), the winch's power ``-sum_j h_j`` times its share (with the holding power of
    fixed or prescribed body points, :func:`_pull`), the line's length, the winch's tension
    (the mean of the segments at it) and the elastic energy ``sum k_j (d_j - lambda_j)^2 /
    2``."""
    b = system.line_segment_block[line]
    at = system.line_tension_at[line]
    segments = _segment_count(system, line)
    mu = system.line_friction[line]
    tau = system.line_slip_time[line]
    for seg in range(segments):
        dydt[b + seg] = _winch_share(system, line, seg, natural_rate)
    after = _stretched(pos, vel, system, t, y, line, 0, y[b])
    for p in range(1, segments):
        before = after  # segment p - 1, into the pulley
        after = _stretched(pos, vel, system, t, y, line, p, y[b + p])
        _, _, ax, ay, az, da, _, ka, ta = before
        _, _, bx, by, bz, db, _, kb, tb = after
        phi = 0.0
        if da > 0.0 and db > 0.0:
            phi = math.acos(min(1.0, max(-1.0, (ax * bx + ay * by + az * bz) / (da * db))))
        bound = math.exp(mu * phi)
        w = 0.0
        if ta > bound * tb:
            w = (ta - bound * tb) / ((ka + kb) * tau)
        elif tb > bound * ta:
            w = -(tb - bound * ta) / ((ka + kb) * tau)
        dydt[b + p - 1] += w
        dydt[b + p] -= w
    dissipated = 0.0
    winch = 0.0
    length = 0.0
    energy = 0.0
    for seg in range(segments):
        natural = y[b + seg]
        natural_rate_seg = dydt[b + seg]
        i, j, dx, dy, dz, d, rate, k, elastic = _stretched(pos, vel, system, t, y, line, seg,
                                                           natural)
        length += d
        tension = 0.0
        h = 0.0
        if d > natural:
            tension = max(0.0, elastic + system.beta * k * (rate - natural_rate_seg))
            energy += 0.5 * elastic * (d - natural)
            h = tension + 0.5 * elastic * (d - natural) / natural
        tensions[at + seg] = tension
        if tension > 0.0:
            winch = _pull_ends(pos, vel, system, t, y, i, j, tension / d, dx, dy, dz, force,
                               body_force, body_torque, winch)
        share = _winch_share(system, line, seg, natural_rate)
        dissipated += (tension - elastic) * (rate - natural_rate_seg)
        dissipated += h * (natural_rate_seg - share)
        winch -= h * share
    drum = tensions[at]
    if system.line_closed[line] and segments > 1:
        drum = 0.5 * (tensions[at] + tensions[at + segments - 1])
    return dissipated, winch, length, drum, energy


@kernel
def line_forces(t, pos, vel, y, dydt, system, events, force, body_force, body_torque, state,
                tensions):
    """Add every line's tension to the nodes' ``force`` and its body points' ``body_force``
    and ``body_torque`` (module docstring); write ``state[l] = (s, L, T, E)``, ``E`` its elastic
    energy ``k (s - L)^2 / 2``, and an actuated winch's ``(L', v')`` into its block of ``dydt``
    (``y`` the state); a line with pulley friction is :func:`pulley_line_forces`'s. Returns
    the power its damping dissipates, ``(T - k (s - L)) (s' - L')``, and the winches' power,
    ``-(T + k (s - L)^2 / (2 L)) L'`` (external work: with the elastic energy ``k (s - L)^2 /
    2`` of ``k = EA / L``, the line's power on the nodes, ``-T s'``, is their sum less that
    energy's rate) with that of the forces that hold a fixed or prescribed body's points
    (:func:`_pull`), both W."""
    dissipated = 0.0
    winch = 0.0
    for line in range(system.line_length.shape[0]):
        if system.line_segment_block[line] >= 0:
            natural, natural_rate = natural_length(system, events, line, t, y)
            d_line, w_line, length, tension, energy = pulley_line_forces(
                t, pos, vel, y, dydt, system, line, natural_rate, force, body_force,
                body_torque, tensions)
            dissipated += d_line
            winch += w_line
        else:
            segments = _segment_count(system, line)
            length = 0.0
            rate = 0.0
            for seg in range(segments):
                i, j, dx, dy, dz, d, r = _segment(pos, vel, system, t, y, line, seg)
                if d > 0.0:
                    length += d
                    rate += r
            natural, natural_rate = natural_length(system, events, line, t, y)
            k = system.line_ea[line] / natural
            elastic = 0.0
            tension = 0.0
            if length > natural:
                elastic = k * (length - natural)
                tension = max(0.0, elastic + system.beta * k * (rate - natural_rate))
            if tension > 0.0:
                for seg in range(segments):
                    i, j, dx, dy, dz, d, _ = _segment(pos, vel, system, t, y, line, seg)
                    if d > 0.0:
                        winch = _pull_ends(pos, vel, system, t, y, i, j, tension / d, dx, dy,
                                           dz, force, body_force, body_torque, winch)
            dissipated += (tension - elastic) * (rate - natural_rate)
            winch -= (tension + 0.5 * elastic * (length - natural) / natural) * natural_rate
            stretch = length - natural
            energy = 0.5 * system.line_ea[line] / natural * stretch * stretch if stretch > 0.0 \
                else 0.0
        state[line, 0] = length
        state[line, 1] = natural
        state[line, 2] = tension
        state[line, 3] = energy
        b = system.line_block[line]
        if b >= 0:
            command = winch_command(system, events, line, t, natural, tension)
            dydt[b + WINCH_LENGTH] = natural_rate
            dydt[b + WINCH_SPEED] = (command - y[b + WINCH_SPEED]) / system.line_time_constant[
                line]
    return dissipated, winch


@kernel
def line_elastic_energy(state, system):
    """The lines' elastic energy (J), from their ``state`` (:func:`line_forces`)."""
    energy = 0.0
    for line in range(state.shape[0]):
        energy += state[line, 3]
    return energy


@kernel
def closing_events(t, y, system, events):
    """The closing line's events (``System.closing_line``, -1: none), after the accepted step
    to ``t``: started at ``t_s`` (exact); locked when ``L`` reaches ``L_lock`` (exact for an
    ideal winch, at the first step that gets there for an actuated one); the mouth closed at
    the first step where the line's length is at most ``System.closing_length``."""
    line = system.closing_line
    if line < 0:
        return
    ts = reel_start(system, events, line)
    if math.isnan(events[EVENT_CLOSING_STARTED]) and t >= ts:
        events[EVENT_CLOSING_STARTED] = ts
    rate = system.line_rate[line]
    b = system.line_block[line]
    if b >= 0:
        if math.isnan(events[EVENT_CLOSING_LOCKED]) and _locked(system, line,
                                                                 y[b + WINCH_LENGTH]):
            events[EVENT_CLOSING_LOCKED] = t
    elif rate != 0.0 and math.isnan(events[EVENT_CLOSING_LOCKED]):
        locked = ts + (system.line_length[line] - system.line_lock[line]) / rate
        if t >= locked:
            events[EVENT_CLOSING_LOCKED] = locked
    if math.isnan(events[EVENT_MOUTH_CLOSED]):
        n = system.node_count
        if line_length(y[: 3 * n].reshape((n, 3)), y[3 * n: 6 * n].reshape((n, 3)), system,
                       t, y, line) <= system.closing_length:
            events[EVENT_MOUTH_CLOSED] = t
