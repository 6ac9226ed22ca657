"""The chaser and its tether (docs/model.md §14.7): a point-mass chaser joined to the net by a
tether, a chain of masses whose first segment is the chaser's winch line.

The tether of natural length ``l`` in ``n`` segments runs from the chaser through ``n - 1``
tether nodes to the net's central node (``attach = "center"``) or to a bridle's apex, which four
bridle threads join to the corner masses (``attach = "bridle"``). Its segments are threads of
the tether's material and radius (``E A / (l / n)``, ``rho A l / n`` lumped half to each end),
but the first: that one is a line (``kernels/lines.py``) from the chaser, its natural length
``l / n`` reeled in or paid out by the winch on a law, its mass lumped like a thread's.

Numbering: after the net's own nodes (the paper's, then a chained net's interior ones), the
tether nodes from the chaser's end, then the bridle's apex, then the chaser; the tether's
threads from the chaser's end, then the bridle's four, follow the net's threads. A rigid
chaser (``chaser.body``) is a body of the debris list, not a node: its winch line starts at
the body's ``chaser.tether_point``, the chaser's node is not there, and the first tether node
takes the whole winch segment's mass (the body's mass is its own).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .materials import Material
from .net import Net, central_node
from .rigid import angular_velocity_of, orientation_of, rotation_matrix
from .scenario import Scenario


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
    segment = t.length / t.segments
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
    winch_mass = mat.density * area * segment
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
    return Tether(extended, -1 if rigid else int(chaser), attach, chain[:2], float(segment),
                  float(mat.young_modulus * area))


def tether_state(tether: Tether, s: Scenario, pos: np.ndarray,
                 vel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The initial state of the net's nodes (``pos``, ``vel``) with the tether's appended: the
    chaser at ``chaser.position`` (default: ``tether.length / 2`` above the attachment, along
    +Z) moving at ``chaser.velocity``; the bridle's apex ``bridle_length / 2`` above the corner
    masses' centre; the tether nodes evenly spaced on the straight line between the chaser and
    the tether's far end (slack where that is shorter than the tether), at rest but for the
    chaser's velocity interpolated along them."""
    t, c = s.tether, s.chaser
    anchor = pos[tether.attach].mean(axis=0)
    far = anchor + (0.0, 0.0, t.bridle_length / 2.0) if t.attach == "bridle" else anchor
    if c.body is not None:
        chaser, v_chaser = chaser_body_point(s)
    else:
        chaser = (np.asarray(c.position, float) if c.position is not None
                  else anchor + (0.0, 0.0, t.length / 2.0))
        v_chaser = np.asarray(c.velocity, float)
    f = np.arange(1, t.segments)[:, None] / t.segments
    nodes = chaser + f * (far - chaser)
    end = [] if c.body is not None else [chaser[None, :]]
    rows = [nodes] + ([far[None, :]] if t.attach == "bridle" else []) + end
    v_end = [] if c.body is not None else [v_chaser[None, :]]
    v_rows = [(1.0 - f) * v_chaser] + ([np.zeros((1, 3))] if t.attach == "bridle" else []) \
        + v_end
    return np.concatenate([pos, *rows]), np.concatenate([vel, *v_rows])


def chaser_body_point(s: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """A rigid chaser's tether point at t = 0: its position and velocity (world frame),
    ``c + R o`` and ``v + w x R o`` of the body ``debris[chaser.body]``."""
    d = s.debris[s.chaser.body]
    r = rotation_matrix(orientation_of(d.axis, d.x_axis)) @ np.asarray(s.chaser.tether_point,
                                                                      float)
    w = angular_velocity_of(d) if d.motion != "fixed" else np.zeros(3)
    v = np.asarray(d.velocity, float) if d.motion != "fixed" else np.zeros(3)
    return np.asarray(d.center, float) + r, v + np.cross(w, r)
