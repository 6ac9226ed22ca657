"""Lines (docs/model.md §14.6): massless, tension-only lines run through a sequence of nodes
over frictionless pulleys, so that one tension acts along the whole of a line, and whose
natural length a winch changes -- the closing mechanism's drawstring, the tether's winch.

Line ``l`` runs through the nodes ``System.line_node[line_start[l]:line_start[l + 1]]`` in
turn, and back to the first where ``line_closed[l]``. Its length ``s`` is the sum of its
segments' lengths. An ideal winch's natural length ``L(t)`` (:func:`natural_length`) stays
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
def _segment(pos, system, line, seg):
    """Segment ``seg`` of line ``line``: its end nodes ``i -> j``, ``x_j - x_i`` and its
    length."""
    first = system.line_start[line]
    count = system.line_start[line + 1] - first
    i = system.line_node[first + seg]
    j = system.line_node[first + (seg + 1) % count]
    dx, dy, dz = pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1], pos[j, 2] - pos[i, 2]
    return i, j, dx, dy, dz, math.sqrt(dx * dx + dy * dy + dz * dz)


@kernel
def line_length(pos, system, line):
    """The length ``s`` (m) of line ``line`` through the nodes at ``pos``."""
    length = 0.0
    for seg in range(_segment_count(system, line)):
        length += _segment(pos, system, line, seg)[5]
    return length


@kernel
def line_forces(t, pos, vel, y, dydt, system, events, force, state):
    """Add every line's tension to the nodes' ``force`` (module docstring); write
    ``state[l] = (s, L, T)`` and an actuated winch's ``(L', v')`` into its block of ``dydt``
    (``y`` the state). Returns the power its damping dissipates,
    ``(T - k (s - L)) (s' - L')``, and the winches' power, ``-(T + k (s - L)^2 / (2 L)) L'``
    (external work: with the elastic energy ``k (s - L)^2 / 2`` of ``k = EA / L``, the line's
    power on the nodes, ``-T s'``, is their sum less that energy's rate), both W."""
    dissipated = 0.0
    winch = 0.0
    for line in range(system.line_length.shape[0]):
        segments = _segment_count(system, line)
        length = 0.0
        rate = 0.0
        for seg in range(segments):
            i, j, dx, dy, dz, d = _segment(pos, system, line, seg)
            if d > 0.0:
                length += d
                rate += (dx * (vel[j, 0] - vel[i, 0]) + dy * (vel[j, 1] - vel[i, 1])
                         + dz * (vel[j, 2] - vel[i, 2])) / d
        natural, natural_rate = natural_length(system, events, line, t, y)
        k = system.line_ea[line] / natural
        elastic = 0.0
        tension = 0.0
        if length > natural:
            elastic = k * (length - natural)
            tension = max(0.0, elastic + system.beta * k * (rate - natural_rate))
        if tension > 0.0:
            for seg in range(segments):
                i, j, dx, dy, dz, d = _segment(pos, system, line, seg)
                if d > 0.0:
                    f = tension / d
                    force[i, 0] += f * dx
                    force[i, 1] += f * dy
                    force[i, 2] += f * dz
                    force[j, 0] -= f * dx
                    force[j, 1] -= f * dy
                    force[j, 2] -= f * dz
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
        if line_length(y[: 3 * n].reshape((n, 3)), system, line) <= system.closing_length:
            events[EVENT_MOUTH_CLOSED] = t
