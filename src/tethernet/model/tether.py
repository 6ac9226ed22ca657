"""The chaser and its tether (docs/model.md §14.7): a point-mass chaser joined to the net by a
tether, a chain of masses whose first segment is the chaser's winch line.

The tether of natural length ``l`` in ``n`` segments runs from the chaser through ``n - 1``
tether nodes to the net's central node (``attach = "center"``) or to a bridle's apex, which four
bridle threads join to the corner masses (``attach = "bridle"``). Its segments are threads of
the tether's material and radius (``E A / s``, ``rho A s`` lumped half to each end, ``s = l /
n``), but the first: that one is a line (``kernels/lines.py``) from the chaser, its natural
length ``w`` (``s``, or ``tether.winch_length``, the others then sharing the rest:
``TetherConfig.segment_lengths``) reeled in or paid out by the winch on a law, its mass ``rho
A w`` lumped like a thread's.

Numbering: after the net's own nodes (the paper's, then a chained net's interior ones), the
tether nodes from the chaser's end, then the bridle's apex, then the chaser; the tether's
threads from the chaser's end, then the bridle's four, follow the net's threads. A rigid
chaser (``chaser.body``) is a body of the debris list, not a node: its winch line starts at
the body's ``chaser.tether_point``, the chaser's node is not there, and the first tether node
takes the whole winch segment's mass (the body's mass is its own).

A tether on a rigid chaser that is a cylinder may start wound on it (``wound_segments``,
:func:`wound_layout`): its first nodes then lie on a helix round the drum, and the rest run
straight from the last of them to the net.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import brentq

from .materials import Material
from .net import Net, central_node
from .rigid import angular_velocity_of, orientation_of, rotation_matrix
from .scenario import Scenario, ScenarioError


# the winch line's first vertex on a rigid chaser: its body point 0 (kernels/lines.py)
BODY_POINT = -1


@dataclass(frozen=True)
class Tether:
    """A net with its tether and chaser appended (:func:`attach_tether`)."""

    net: Net
    chaser: int                # node index; -1: a rigid chaser (chaser.body)
    attach: np.ndarray         # the net nodes the tether (its bridle) holds
    winch_nodes: np.ndarray    # (2,) the winch line's ends (kernels/lines.py vertices): the
    #                            chaser (its node, or BODY_POINT), the first tether node
    winch_length: float        # m, its natural length at the start
    winch_ea: float            # N


def attach_tether(net: Net, s: Scenario, materials: dict[str, Material]) -> Tether:
    """``net`` with the tether's nodes and threads and the chaser appended (module docstring).
    Every node's contact sphere is again that of its lumped mass (docs/model.md §6.1), so the
    nodes that take the tether's mass (the attachment, the corner masses) grow."""
    t, c = s.tether, s.chaser
    mat = materials[t.material]
    area = math.pi * t.radius ** 2
    winch, segment = t.segment_lengths()
    base = net.node_count
    inner = t.segments - 1
    bridle = t.attach == "bridle"
    rigid = c.body is not None
    tether_nodes = base + np.arange(inner + bridle)
    chaser = base + inner + bridle
    attach = net.corner_masses if bridle else np.array([central_node(net.nodes_per_side)])
    end = base + inner if bridle else attach[0]  # the tether's far end: apex or the node
    chain = np.concatenate([[BODY_POINT if rigid else chaser], tether_nodes[:inner],
                            [end]]).astype(np.int64)
    ti, tj = list(chain[1:-1]), list(chain[2:])  # the threads after the winch line
    rest = [segment] * (t.segments - 1)
    if bridle:
        ti += [end] * 4
        tj += list(attach)
        rest += [t.bridle_length] * 4
    rest = np.asarray(rest, float)
    thread_mass = mat.density * area * rest
    stiffness = mat.young_modulus * area / rest
    count = chaser + (not rigid)
    mass = np.concatenate([net.node_mass, np.zeros(count - base)])
    np.add.at(mass, np.asarray(ti, np.int64), thread_mass / 2.0)
    np.add.at(mass, np.asarray(tj, np.int64), thread_mass / 2.0)
    winch_mass = mat.density * area * winch
    if rigid:  # the body's mass is its own: the winch segment's all goes to its far end
        mass[chain[1]] += winch_mass
    else:
        mass[chaser] += c.mass
        mass[chain[:2]] += winch_mass / 2.0
    node_material = net.node_material + (t.material,) * (inner + bridle) + (
        () if rigid else (c.material,))
    density = np.array([materials[m].density for m in node_material])
    radius = np.cbrt(3.0 * mass / (4.0 * math.pi * density))
    grown = np.flatnonzero(mass[:base] != net.node_mass)  # the attachment's nodes
    node_radius = np.concatenate([net.node_radius, radius[base:]])
    node_radius[grown] = radius[grown]
    is_net_node = np.concatenate([net.is_net_node, np.ones(inner + bridle, bool),
                                  np.zeros(count - chaser, bool)])
    extended = replace(
        net, node_count=count,
        thread_i=np.concatenate([net.thread_i, np.asarray(ti, np.int64)]),
        thread_j=np.concatenate([net.thread_j, np.asarray(tj, np.int64)]),
        thread_rest_length=np.concatenate([net.thread_rest_length, rest]),
        thread_stiffness=np.concatenate([net.thread_stiffness, stiffness]),
        thread_mass=np.concatenate([net.thread_mass, thread_mass]), node_mass=mass,
        node_material=node_material, node_radius=node_radius,
        deployed_position=np.concatenate([net.deployed_position,
                                          np.zeros((count - base, 3))]),
        is_net_node=is_net_node)
    return Tether(extended, -1 if rigid else int(chaser), attach, chain[:2], float(winch),
                  float(mat.young_modulus * area))


def tether_state(tether: Tether, s: Scenario, pos: np.ndarray,
                 vel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The initial state of the net's nodes (``pos``, ``vel``) with the tether's appended: the
    chaser at ``chaser.position`` (default: ``tether.length / 2`` above the attachment, along
    +Z) moving at ``chaser.velocity``; the bridle's apex ``bridle_length / 2`` above the corner
    masses' centre; the wound tether nodes on the drum (:func:`wound_layout`), moving with it;
    the others on the straight line from the chaser (or the last wound node) to the tether's
    far end, spaced in proportion to their segments' natural lengths (slack where that line is
    shorter than the tether), their velocities interpolated between the chaser's (the last
    wound node's) and the far end's (the attachment node's own; the bridle's apex is at
    rest)."""
    t, c = s.tether, s.chaser
    anchor = pos[tether.attach].mean(axis=0)
    bridle = t.attach == "bridle"
    far = anchor + (0.0, 0.0, t.bridle_length / 2.0) if bridle else anchor
    v_far = np.zeros(3) if bridle else vel[tether.attach[0]]
    if c.body is not None:
        chaser, v_chaser = body_point(s, np.asarray(c.tether_point, float))
    else:
        chaser = (np.asarray(c.position, float) if c.position is not None
                  else anchor + (0.0, 0.0, t.length / 2.0))
        v_chaser = np.asarray(c.velocity, float)
    m = t.wound_segments
    wound, v_wound = wound_layout(tether, s)
    start, v_start = (wound[-1], v_wound[-1]) if m else (chaser, v_chaser)
    if m or t.winch_length is None:  # equal segments from the start
        f = np.arange(1, t.segments - m)[:, None] / (t.segments - m)
    else:  # the winch line, then equal segments
        winch, segment = t.segment_lengths()
        f = (winch + segment * np.arange(t.segments - 1))[:, None] / t.length
    nodes = start + f * (far - start)
    end = [] if c.body is not None else [chaser[None, :]]
    rows = [wound, nodes] + ([far[None, :]] if bridle else []) + end
    v_end = [] if c.body is not None else [v_chaser[None, :]]
    v_rows = [v_wound, (1.0 - f) * v_start + f * v_far] + (
        [v_far[None, :]] if bridle else []) + v_end
    return np.concatenate([pos, *rows]), np.concatenate([vel, *v_rows])


def body_point(s: Scenario, point: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rigid chaser's body points ``point`` (m, body frame, shape (3,) or (k, 3)) at t = 0:
    their positions and velocities (world frame), ``c + R o`` and ``v + w x R o`` of the body
    ``debris[chaser.body]``."""
    d = s.debris[s.chaser.body]
    r = (rotation_matrix(orientation_of(d.axis, d.x_axis)) @ point.T).T
    w = angular_velocity_of(d) if d.motion != "fixed" else np.zeros(3)
    v = np.asarray(d.velocity, float) if d.motion != "fixed" else np.zeros(3)
    return np.asarray(d.center, float) + r, v + np.cross(w, r)


def wound_layout(tether: Tether, s: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """The first ``m = tether.wound_segments`` tether nodes wound on the rigid chaser's drum
    (a cylinder of radius ``R`` and height ``H``, its axis the body frame's z), their positions
    and velocities at t = 0 (world frame; ``(m, 3)`` each, empty for ``m = 0``).

    From the tether point ``o`` (on the curved surface, at angle ``phi_0`` about the axis) the
    nodes follow a helix in the negative sense about the body's z axis, so that the drum
    spinning positively about its axis unwinds the tether: node ``k`` at ``(rho_k cos phi_k,
    rho_k sin phi_k, o_z + p (phi_0 - phi_k) / 2 pi)`` in the body frame, ``rho_k = R + r_k``
    (its contact sphere touching the drum, plus 1e-9 m so that rounding never starts it in
    contact), the pitch ``p = 2.5 max r_k`` (successive turns clear of each other), and
    ``phi_(k-1) - phi_k`` the angle that makes the chord from the node before (``o`` for the
    first) exactly its segment's natural length (the winch line's for the first), so that
    every wound segment starts unstretched. Each node moves with the drum, ``v + w x R x_k``.
    A tangent start places the net on the line from the last wound node along ``(sin phi_m,
    -cos phi_m, 0)`` (body frame). Refused here, where the nodes' radii are known, naming the
    fields: a first node whose sphere is as long as the winch line or longer (no chord reaches
    it), and turns whose spheres leave the drum's height at either end."""
    t = s.tether
    m = t.wound_segments
    if not m:
        return np.zeros((0, 3)), np.zeros((0, 3))
    d = s.debris[s.chaser.body]
    o = np.asarray(s.chaser.tether_point, float)
    radius = tether.net.node_radius[tether.winch_nodes[1] + np.arange(m)]
    rho = d.radius + radius + 1e-9
    pitch = 2.5 * radius.max()
    winch, segment = t.segment_lengths()
    if radius[0] + 1e-9 >= winch:
        raise ScenarioError(
            f"tether.wound_segments = {m} is not allowed with tether.radius = {t.radius!r} and "
            f"a winch line of {winch:.4g} m (tether.length / tether.segments, or "
            f"tether.winch_length): the first wound node's contact sphere ({radius[0]:.4g} m) "
            "is as large as it, so it cannot reach that node from the tether point on the "
            "drum's surface (expected a longer winch line or a thinner tether)")
    angle = np.empty(m + 1)
    angle[0] = math.atan2(o[1], o[0])
    inner = math.hypot(o[0], o[1])
    for k in range(m):  # the chord from the node before is the segment's length
        r0, r1 = (inner if k == 0 else rho[k - 1]), rho[k]
        c = winch if k == 0 else segment
        chord = lambda a: (r0 * r0 + r1 * r1 - 2.0 * r0 * r1 * math.cos(a)
                           + (pitch * a / (2.0 * math.pi)) ** 2 - c * c)
        angle[k + 1] = angle[k] - brentq(chord, 0.0, math.pi, xtol=1e-15, rtol=1e-15)
    phi = angle[1:]
    height = o[2] + pitch * (angle[0] - phi) / (2.0 * math.pi)
    top, bottom = float(np.max(height + radius)), float(np.min(height - radius))
    if top > d.height / 2.0 or bottom < -d.height / 2.0:
        raise ScenarioError(
            f"tether.wound_segments = {m} is not allowed here: the {m} segments wind "
            f"{(angle[0] - phi[-1]) / (2.0 * math.pi):.3g} turns at a pitch of {pitch:.3g} m "
            f"from chaser.tether_point's z = {float(o[2])!r} m, their nodes' spheres from z = "
            f"{bottom:.4g} to {top:.4g} m, past the drum's ends at +-{d.height / 2.0!r} m "
            f"(debris[{s.chaser.body}].height / 2): expected fewer wound segments or a "
            "tether point further from the drum's ends")
    points = np.column_stack([rho * np.cos(phi), rho * np.sin(phi), height])
    return body_point(s, points)
