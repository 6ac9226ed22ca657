"""Lines (docs/model.md §14.6): massless, tension-only lines run through a sequence of nodes
over frictionless pulleys, so that one tension acts along the whole of a line, and whose
natural length a winch changes -- the closing mechanism's drawstring, the tether's winch.

Line ``l`` runs through the vertices ``System.line_node[line_start[l]:line_start[l + 1]]``
in turn, and back to the first where ``line_closed[l]``: a vertex ``v >= 0`` is node ``v``, a
vertex ``v < 0`` the body point ``p = -1 - v``, the point ``System.point_offset[p]`` (body
frame) of debris ``System.point_body[p]`` (a rigid chaser's winch, docs/model.md §14.7),
which takes the line's force there, and its moment about the body's centre (``r x F``, into
``Work.body_force``, ``body_torque``). Its length ``s`` is the sum of its segments' lengths. An ideal winch's natural length ``L(t)`` (:func:`natural_length`) stays
``L0`` until the winch starts at ``t_s``, then changes at ``-rate`` until it reaches
``L_lock``, where it locks. An actuated winch (``line_block[l] >= 0``) has ``L`` and its reel
speed ``v`` in the state: ``L' = v`` (0 at the lock, moving towards it) and ``tau v' = r - v``,
the command ``r`` of :func:`winch_command`. With ``k = EA / L``, the tension is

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


@kernel(inline="always")
def _segment(pos, vel, system, t, y, line, seg):
    """Segment ``seg`` of line ``line``: its end vertices ``i -> j`` (:func:`_vertex`),
    ``x_j - x_i``, its length and its rate of lengthening ``(x_j - x_i) . (v_j - v_i) / d``
    (0 where ``d`` is 0)."""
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


@kernel
def line_length(pos, vel, system, t, y, line):
    """The length ``s`` (m) of line ``line`` at ``t``, the nodes at ``pos`` (``y`` the state,
    for its body points)."""
    length = 0.0
    for seg in range(_segment_count(system, line)):
        length += _segment(pos, vel, system, t, y, line, seg)[5]
    return length


@kernel
def line_forces(t, pos, vel, y, dydt, system, events, force, body_force, body_torque, state):
    """Add every line's tension to the nodes' ``force`` and its body points' ``body_force``
    and ``body_torque`` (module docstring); write
    ``state[l] = (s, L, T)`` and an actuated winch's ``(L', v')`` into its block of ``dydt``
    (``y`` the state). Returns the power its damping dissipates,
    ``(T - k (s - L)) (s' - L')``, and the winches' power, ``-(T + k (s - L)^2 / (2 L)) L'``
    (external work: with the elastic energy ``k (s - L)^2 / 2`` of ``k = EA / L``, the line's
    power on the nodes, ``-T s'``, is their sum less that energy's rate) with that of the
    forces that hold a fixed or prescribed body's points (:func:`_pull`), both W."""
    dissipated = 0.0
    winch = 0.0
    for line in range(system.line_length.shape[0]):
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
                    f = tension / d
                    winch += _pull(pos, vel, system, t, y, i, f * dx, f * dy, f * dz, force,
                                   body_force, body_torque)
                    winch += _pull(pos, vel, system, t, y, j, -(f * dx), -(f * dy),
                                   -(f * dz), force, body_force, body_torque)
        dissipated += (tension - elastic) * (rate - natural_rate)
        winch -= (tension + 0.5 * elastic * (length - natural) / natural) * natural_rate
        state[line, 0] = length
        state[line, 1] = natural
        state[line, 2] = tension
        b = system.line_block[line]
        if b >= 0:
            command = winch_command(system, events, line, t, natural, tension)
            dydt[b + WINCH_LENGTH] = natural_rate
            dydt[b + WINCH_SPEED] = (command - y[b + WINCH_SPEED]) / system.line_time_constant[
                line]
    return dissipated, winch


@kernel
def line_elastic_energy(state, system):
    """``sum k (s - L)^2 / 2`` over the lines (J), from their ``state`` (:func:`line_forces`)."""
    energy = 0.0
    for line in range(state.shape[0]):
        stretch = state[line, 0] - state[line, 1]
        if stretch > 0.0:
            energy += 0.5 * system.line_ea[line] / state[line, 1] * stretch * stretch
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
