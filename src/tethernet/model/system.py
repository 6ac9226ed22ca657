"""Assemble a validated scenario into the arrays the compiled kernels run on."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, replace
from typing import NamedTuple

import numba
import numpy as np

from ..kernels import bodies, geometry, laws
from ..kernels import lines as lines_kernel
from ..kernels.layout import (BODY_ANGULAR_VELOCITY, BODY_BLOCK, BODY_CENTER, BODY_ORIENTATION,
                              BODY_VELOCITY, ENERGY_COUNT, FRAME_BODY, WINCH_BLOCK, WINCH_LENGTH,
                              body_offset, bristle_offset, energy_offset, state_size)
from ..kernels.state import MeshArrays, MeshCache, System, net_parts, new_mesh_cache
from .materials import Material, effective_shear_modulus, effective_young_modulus, pair_key
from .net import Net, build_net, initial_state, thread_damping
from . import shapes
from .rigid import angular_velocity_of, inertia_of, mass_of, orientation_of, rotation_matrix
from .scenario import OrbitConfig, Scenario, ScenarioError, WinchActuator
from .tether import Tether, attach_tether, tether_state


@dataclass(frozen=True)
class Model:
    """Everything a run needs: the scenario, the net, the kernel constants, the initial state,
    per-component tolerances and the stop times."""

    scenario: Scenario
    net: Net
    system: System
    y0: np.ndarray
    atol: np.ndarray
    stop_time: np.ndarray
    stop_is_sample: np.ndarray
    stop_is_break: np.ndarray  # a force-law breakpoint (start or end of an applied force)

    @property
    def node_count(self) -> int:
        return self.net.node_count

    @property
    def sample_count(self) -> int:
        return int(np.count_nonzero(self.stop_is_sample))


def _unit(v) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    return a / np.linalg.norm(a)


# with integrator.parallel, thread forces on all cores from this many threads (measured on 2
# idle cores, a whole right-hand side: 81 x 81 net, 12 964 threads, 165 -> 136 us; 41 x 41,
# 3 284 threads, 39.8 -> 40.3 us; 21 x 21 slower)
PARALLEL_THREADS_MIN = 8000
# integrator.parallel = "auto" uses all cores only where the process may use this many: on 2
# cores (2026-12-17, AMD EPYC, capture-large's first 0.4 s) the parallel path took 0.99 of the
# serial time idle, and about 4 times it with the other core busy (docs/integrators.md)
PARALLEL_CORES_MIN = 4


def process_cores() -> int:
    """The cores this process may run on: its CPU affinity (the machine's count where the
    platform has none)."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def usable_cores() -> int:
    """The cores this process may run its numba threads on: :func:`process_cores`, at most
    numba's thread count."""
    return min(process_cores(), numba.config.NUMBA_NUM_THREADS)


def uses_all_cores(parallel: bool | str) -> bool:
    """``integrator.parallel``: ``True``, ``False``, or ``"auto"``: True where
    :func:`usable_cores` is at least :data:`PARALLEL_CORES_MIN`."""
    if parallel == "auto":
        return usable_cores() >= PARALLEL_CORES_MIN
    return bool(parallel)


def hill_axes(orbit: OrbitConfig) -> np.ndarray:
    """(3, 3): Hill's radial, along-track and orbit-normal unit axes in world coordinates, one
    per row (docs/model.md §14.4)."""
    radial, along = _unit(orbit.radial), _unit(orbit.along_track)
    return np.array([radial, along, np.cross(radial, along)])


def _stiffness_materials(a: Material, b: Material, factor_a: float, factor_b: float,
                         reading: str) -> tuple[Material, Material]:
    """The materials that enter Eq. 13 for bodies of stiffness factors ``factor_a``,
    ``factor_b``: under the reading ``"young_modulus"`` each body's Young's modulus times its
    factor; under ``"kbar"`` the materials themselves (the factor then scales ``kbar``)."""
    if reading == "kbar":
        return a, b
    return (replace(a, young_modulus=a.young_modulus * factor_a),
            replace(b, young_modulus=b.young_modulus * factor_b))


def hertz_stiffness(radius: float, a: Material, b: Material, factor_a: float, factor_b: float,
                    reading: str) -> float:
    """``kbar = 4/3 sqrt(R) E*`` (Eqs. 12-15, docs/model.md §7) of a contact between bodies of
    materials ``a`` and ``b`` (``R``: the node's radius on a debris face, ``R_eq`` for two
    spheres) with stiffness factors ``factor_a``, ``factor_b`` (``contact.net_stiffness_factor``
    for a net node, 1 otherwise). ``reading`` (``contact.net_stiffness_reading``):
    ``"young_modulus"``, each body's Young's modulus times its factor inside Eq. 13;
    ``"kbar"``, ``kbar`` times the smaller factor."""
    estar = effective_young_modulus(*_stiffness_materials(a, b, factor_a, factor_b, reading))
    kbar = 4.0 / 3.0 * math.sqrt(radius) * estar
    if reading == "kbar":
        kbar *= min(factor_a, factor_b)
    return kbar


def output_times(s: Scenario, laws: list[float]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Stop times (the samples and ``laws``, the breakpoints of the laws in time: the applied
    forces' and the thrust's start and end, the winches' start and lock), which of them are
    samples and which are breakpoints."""
    dt = s.output.interval
    count = int(math.floor(s.duration / dt + 1e-9))
    samples = [np.arange(count + 1) * dt, [s.duration]]
    for t0, t1, w_dt in s.output.windows:
        t1 = min(t1, s.duration)
        if t0 < t1:
            samples.append(t0 + np.arange(int(math.floor((t1 - t0) / w_dt + 1e-9)) + 1) * w_dt)
    sample_times = np.unique(np.round(np.concatenate(samples), 12))
    sample_times = sample_times[sample_times <= s.duration]
    breaks = [t for t in laws if 0.0 < t < s.duration]
    stops = np.unique(np.concatenate([sample_times, np.asarray(breaks, dtype=float)]))
    return stops, np.isin(stops, sample_times), np.isin(stops, np.asarray(breaks, dtype=float))


def assemble(s: Scenario, net: Net | None = None,
             state: tuple[np.ndarray, np.ndarray] | None = None,
             allow_initial_contact: bool = False) -> Model:
    """Build the kernel arrays of a run from its scenario (docs/model.md §2-9).

    ``net`` and ``state`` (positions, velocities (N, 3)) replace the scenario's square net and
    initial state, for bodies that are not a square net (the calibration benches, ``tethernet.calibration``).
    """
    materials = s.material_table()
    pairs = s.pair_table()
    if net is None:
        net = build_net(s.net, materials)
    beta = thread_damping(net, s.net)  # of the net alone, also with a tether
    tether = None
    if s.tether.enabled:
        if state is not None:
            raise ScenarioError("tether.enabled = true is not allowed with a net given "
                                "apart: the tether joins the scenario's own square net")
        tether = attach_tether(net, s, materials)
        net = tether.net
    n = net.node_count
    mode = geometry.GEOMETRY_MODES[s.contact.geometry]

    reading = s.contact.net_stiffness_reading
    factor = np.where(net.is_net_node, s.contact.net_stiffness_factor, 1.0)
    # the nodes' contact classes: a material and a stiffness factor (the node-pair tables'
    # index, System.node_material)
    classes = sorted(set(zip(net.node_material, factor.tolist())))
    class_index = {c: k for k, c in enumerate(classes)}
    node_material = np.array([class_index[c] for c in zip(net.node_material, factor.tolist())],
                             dtype=np.int64)

    nm = len(classes)
    pair_estar = np.zeros((nm, nm))
    pair_alpha = np.zeros((nm, nm))
    for a, (ma, fa) in enumerate(classes):
        for b, (mb, fb) in enumerate(classes):
            pair_estar[a, b] = effective_young_modulus(*_stiffness_materials(
                materials[ma], materials[mb], fa, fb, reading))
            p = pairs.get(pair_key(ma, mb))
            pair_alpha[a, b] = p.alpha_c if p is not None else 0.0

    d_count = len(s.debris)
    shaped = shape_arrays(s.debris, mode)
    d_type = shaped["debris_type"]
    d_slots = np.array([geometry.debris_slot_count(t, mode) for t in d_type], dtype=np.int64)
    d_offset = np.concatenate([[0], np.cumsum(d_slots)[:-1]]).astype(np.int64) \
        if d_count else np.zeros(0, np.int64)
    slots_per_node = int(d_slots.sum())
    bodies_at = body_offset.py_func(n, slots_per_node)
    d_motion = np.array([bodies.MOTIONS[d.motion] for d in s.debris], dtype=np.int64)
    d_orientation = shaped["debris_orientation"]
    free = [k for k, d in enumerate(s.debris) if d.motion == "free"]
    d_block = np.full(d_count, -1, np.int64)
    d_block[free] = bodies_at + BODY_BLOCK * np.arange(len(free), dtype=np.int64)
    d_mass = np.array([mass_of(d) if d.motion == "free" else 0.0 for d in s.debris])
    d_inertia = np.array([inertia_of(d) if d.motion == "free" else np.eye(3)
                          for d in s.debris]).reshape(d_count, 3, 3)
    prescribed = [d.motion == "prescribed" for d in s.debris]
    d_velocity = np.array([d.velocity if p else [0.0] * 3
                           for d, p in zip(s.debris, prescribed)], dtype=float).reshape(d_count, 3)
    d_spin = np.array([angular_velocity_of(d) if p else np.zeros(3)
                       for d, p in zip(s.debris, prescribed)], dtype=float).reshape(d_count, 3)

    shape = (n, d_count)
    tables = {k: np.zeros(shape) for k in ("kbar", "alpha", "mu_s", "mu_k", "kb", "cb", "gstar",
                                           "k_lin", "c_lin")}
    n_exp = s.contact.hertz_exponent
    for d, deb in enumerate(s.debris):
        dm = materials[deb.material]
        for i in range(n):
            nmat = materials[net.node_material[i]]
            p = pairs[pair_key(net.node_material[i], deb.material)]
            kbar = hertz_stiffness(net.node_radius[i], nmat, dm, factor[i], 1.0, reading)
            k_lin = kbar * (2.0 * s.contact.linear_delta_max / 3.0) ** (n_exp - 1.0)
            tables["kbar"][i, d] = kbar
            tables["alpha"][i, d] = p.alpha_c
            tables["mu_s"][i, d] = p.mu_s
            tables["mu_k"][i, d] = p.mu_k
            tables["kb"][i, d] = p.bristle_stiffness
            tables["cb"][i, d] = p.bristle_damping
            tables["gstar"][i, d] = effective_shear_modulus(nmat, dm)
            tables["k_lin"][i, d] = k_lin
            tables["c_lin"][i, d] = (2.0 * s.contact.linear_damping_ratio
                                     * math.sqrt(net.node_mass[i] * k_lin))

    # closure: the corner masses about the target's axis (a net with corner masses)
    has_corners = net.nodes_per_side >= 2 and net.node_count >= net.nodes_per_side ** 2 + 4
    target = s.target_index()
    closure = target if target is not None and has_corners else -1
    closure_radius = shapes.closure_radius(s.debris[closure]) if closure >= 0 else 0.0

    closing = closing_line(s, net, materials)
    lines = [x for x in (closing, winch_line(s, tether)) if x is not None]
    closing_arrays = line_arrays(lines, 0 if closing is not None else -1,
                                 s.closing.mouth_length(), bodies_at + BODY_BLOCK * len(free))
    # the applied forces, then the chaser's thrust: (node, law, the node it points from or -1
    # for the world frame, the factor of the law: 1, or the node's mass for an acceleration,
    # the body it pushes or -1, where on it)
    forces = [(f.node - 1, f, -1, 1.0, -1, (0.0, 0.0, 0.0)) for f in s.applied_forces] + (
        chaser_thrust(s, net, tether) if tether is not None else [])
    m_forces = len(forces)
    rigid = tether is not None and s.chaser.body is not None

    # self-contact candidates: pairs within (1 + skin)(R_i + R_j), refreshed as nodes move
    r_max = float(net.node_radius.max())
    step_displacement = s.integrator.max_displacement_fraction
    skin = 6.0 * step_displacement
    system = System(
        node_count=int(n), slots_per_node=slots_per_node,
        node_mass=net.node_mass.copy(), node_inverse_mass=_inverse_masses(s, net, tether),
        node_radius=net.node_radius.copy(),
        node_material=node_material,
        node_stiffness_factor=(factor if reading == "kbar" else np.ones(n)).astype(float),
        thread_i=net.thread_i.astype(np.uint32), thread_j=net.thread_j.astype(np.uint32),
        thread_rest_length=net.thread_rest_length.copy(),
        thread_stiffness=net.thread_stiffness.copy(), beta=float(beta),
        parallel_threads=int(uses_all_cores(s.integrator.parallel)
                             and len(net.thread_i) >= PARALLEL_THREADS_MIN),
        **net_parts(n, net.thread_i, net.thread_j),
        gravity=np.asarray(s.environment.gravity, dtype=float),
        orbit_terms=np.array(s.orbit.terms(), dtype=float),
        orbit_origin=np.asarray(s.orbit.origin, dtype=float),
        orbit_axes=hill_axes(s.orbit),
        force_node=np.array([i for i, *_ in forces], dtype=np.int64),
        force_value=np.array([np.multiply(f.force, m) for _, f, _, m, *_ in forces],
                             dtype=float).reshape(m_forces, 3),
        force_rate=np.array([np.multiply(f.rate, m) for _, f, _, m, *_ in forces],
                            dtype=float).reshape(m_forces, 3),
        force_start=np.array([f.start for _, f, *_ in forces], dtype=float),
        force_end=np.array([f.end for _, f, *_ in forces], dtype=float),
        force_from=np.array([j for _, _, j, *_ in forces], dtype=np.int64),
        force_body=np.array([b for *_, b, _ in forces], dtype=np.int64),
        force_point=np.array([p for *_, p in forces], dtype=float).reshape(m_forces, 3),
        point_body=np.array([s.chaser.body] if rigid else [], dtype=np.int64),
        point_offset=np.array([s.chaser.tether_point] if rigid else [],
                              dtype=float).reshape(int(rigid), 3),
        **shaped, debris_slot_offset=d_offset, debris_slot_count=d_slots,
        debris_motion=d_motion, debris_block=d_block, debris_mass=d_mass, debris_inertia=d_inertia,
        debris_inverse_inertia=np.linalg.inv(d_inertia), debris_velocity=d_velocity,
        debris_spin=d_spin, body_count=len(free), driven_bodies=int(any(prescribed)),
        normal_model=int(laws.NORMAL_MODELS[s.contact.normal]),
        friction_model=int(laws.FRICTION_MODELS[s.contact.friction]),
        self_contact=int(s.contact.self_contact), hertz_exponent=float(n_exp),
        slot_kbar=tables["kbar"], slot_alpha=tables["alpha"], slot_mu_s=tables["mu_s"],
        slot_mu_k=tables["mu_k"], slot_kb=tables["kb"], slot_cb=tables["cb"],
        slot_gstar=tables["gstar"], slot_k_lin=tables["k_lin"], slot_c_lin=tables["c_lin"],
        pair_estar=pair_estar, pair_alpha=pair_alpha,
        linear_delta_max=float(s.contact.linear_delta_max),
        linear_damping_ratio=float(s.contact.linear_damping_ratio),
        velocity_threshold=float(s.contact.velocity_threshold),
        cell_size=float(2.0 * (1.0 + skin) * r_max * (1.0 + 1e-9)), skin=float(skin),
        step_displacement=float(step_displacement),
        onset_tolerance=float(s.contact.onset_tolerance),
        bristle_atol=float(s.integrator.bristle_atol),
        bristle_rtol=float(s.integrator.bristle_rtol),
        tunnelling_is_error=int(s.contact.tunnelling == "error"),
        closure_debris=int(closure),
        corner_mass=(net.corner_masses if closure >= 0 else np.zeros(4)).astype(np.int64),
        closure_radius=float(closure_radius / 2.0), reopen_radius=float(closure_radius),
        **closing_arrays)

    pos, vel = initial_state(net, s.net, s.initial) if state is None else state
    if tether is not None:
        pos, vel = tether_state(tether, s, pos, vel)
    if not allow_initial_contact:
        _check_initial_overlap(s, system, pos)
    size = state_size(n, slots_per_node, len(free),
                      int(np.count_nonzero(closing_arrays["line_block"] >= 0)),
                      sum(len(x.shares) for x in lines if x.friction > 0.0))
    bristle_at = bristle_offset.py_func(n)
    energy_at = energy_offset.py_func(n, slots_per_node)
    y0 = np.zeros(size)
    y0[: 3 * n] = pos.ravel()
    y0[3 * n: bristle_at] = vel.ravel()
    for k in free:
        d, b = s.debris[k], d_block[k]
        y0[b + BODY_CENTER: b + BODY_CENTER + 3] = d.center
        y0[b + BODY_ORIENTATION: b + BODY_ORIENTATION + 4] = d_orientation[k]
        y0[b + BODY_VELOCITY: b + BODY_VELOCITY + 3] = d.velocity
        y0[b + BODY_ANGULAR_VELOCITY: b + BODY_ANGULAR_VELOCITY + 3] = (
            rotation_matrix(d_orientation[k]).T @ angular_velocity_of(d))
    for line, b in zip(lines, closing_arrays["line_block"]):
        if b >= 0:  # an actuated winch starts at its natural length, at rest
            y0[b + WINCH_LENGTH] = line.length
    for line, b in zip(lines, closing_arrays["line_segment_block"]):
        if b >= 0:  # the segments' natural lengths
            y0[b: b + len(line.shares)] = line.shares
    atol = np.full(size, s.integrator.atol)
    atol[bristle_at: energy_at] = s.integrator.bristle_atol
    atol[energy_at: energy_at + ENERGY_COUNT] = s.integrator.energy_atol
    law_times = ([t for _, f, *_ in forces for t in (f.start, f.end)]
                 + [t for x in lines for t in x.law_times()])
    stops, is_sample, is_break = output_times(s, law_times)
    return Model(s, net, system, y0, atol, stops, is_sample, is_break)


class Line(NamedTuple):
    """One line of ``kernels/lines.py``: its nodes (0-based), loop or not, ``E A`` (N), natural
    length (m), its winch's law (rate m/s, trigger, delay s, lock length m) and actuator."""

    nodes: np.ndarray
    closed: bool
    ea: float
    length: float
    rate: float
    trigger: str
    delay: float
    lock: float
    actuator: WinchActuator
    friction: float = 0.0                  # mu at its pulleys (0: frictionless)
    slip_time: float = 1e-5                # s
    shares: np.ndarray | None = None       # its segments' natural lengths at the start (m)

    def law_times(self) -> tuple[float, ...]:
        """The law's breakpoints (s) where they are known in advance (a time trigger): its
        start, and an ideal winch's lock."""
        if self.trigger != "time":
            return ()
        if self.actuator.actuated():
            return (self.delay,)
        if self.rate == 0.0:
            return ()
        return (self.delay, self.delay + (self.length - self.lock) / self.rate)


def chaser_thrust(s: Scenario, net: Net, tether: Tether) -> list[tuple]:
    """The chaser's thrust laws as applied forces (node, law, the node its first component
    points from or -1 (world frame) or FRAME_BODY, the law's factor, the body or -1, the body
    point): on the chaser's node, in the world frame or along the tether; on a rigid chaser
    (``chaser.body``), at its ``point``, in the world frame or its body's; an acceleration
    times the node's, or the body's, mass (docs/model.md §14.7)."""
    c = s.chaser
    if c.body is not None:
        return [(-1, f, FRAME_BODY if f.frame == "body" else -1,
                 mass_of(s.debris[c.body]) if f.acceleration else 1.0, int(c.body),
                 tuple(f.point)) for f in c.thrust]
    return [(tether.chaser, f, int(tether.winch_nodes[1]) if f.frame == "tether" else -1,
             float(net.node_mass[tether.chaser]) if f.acceleration else 1.0, -1,
             (0.0, 0.0, 0.0)) for f in c.thrust]


def _inverse_masses(s: Scenario, net: Net, tether: Tether | None) -> np.ndarray:
    """``1 / m_i`` of every node, and 0 for a prescribed chaser (``chaser.motion =
    "prescribed"``): the right-hand side's ``a_i = F_i / m_i`` leaves its velocity as it is
    whatever pulls on it, and books the power of the force that holds it on its path,
    ``-F_i . v_i``, as external work (docs/model.md §14.7)."""
    inverse = 1.0 / net.node_mass
    if tether is not None and s.chaser.motion == "prescribed":
        inverse[tether.chaser] = 0.0
    return inverse


def closing_line(s: Scenario, net: Net, materials: dict[str, Material]) -> Line | None:
    """The closing mechanism's drawstring (docs/model.md §14.6), or None."""
    c = s.closing
    if not c.enabled:
        return None
    corner = net.corner_masses
    nodes = (np.asarray(c.nodes, np.int64) - 1 if c.nodes
             else corner[[0, 1, 3, 2]])  # (-,-), (+,-), (+,+), (-,+): round the net
    loop = net.deployed_position[np.append(nodes, nodes[0])]
    length = c.length if c.length is not None else float(
        np.linalg.norm(np.diff(loop, axis=0), axis=1).sum())
    if c.lock_length >= length:
        raise ScenarioError(f"closing.lock_length = {c.lock_length!r} is not allowed: expected "
                            f"less than the drawstring's natural length, {length:.4g} m (the "
                            "loop's length in the deployed net; or set closing.length)")
    # its segments' natural lengths in the deployed net's proportions (equal where it has none)
    segments = np.linalg.norm(np.diff(loop, axis=0), axis=1)
    shares = (length * segments / segments.sum() if segments.sum() > 0.0
              else np.full(len(segments), length / len(segments)))
    return Line(nodes, True, materials[c.material].young_modulus * math.pi * c.radius ** 2,
                float(length), c.rate, c.trigger, c.delay, c.lock_length, c.actuator,
                float(c.pulley_friction), float(c.slip_time), shares)


def winch_line(s: Scenario, tether: Tether | None) -> Line | None:
    """The tether's first segment, the chaser's winch (docs/model.md §14.7), or None."""
    if tether is None:
        return None
    t = s.tether
    return Line(tether.winch_nodes, False, tether.winch_ea, tether.winch_length,
                t.winch_rate, t.winch_trigger, t.winch_delay, t.lock_length(), t.winch_actuator)


def line_arrays(lines: list[Line], closing: int, closing_length: float,
                winch_at: int) -> dict:
    """The System's ``line_*`` arrays of ``lines`` and its ``closing_*`` fields; the actuated
    winches' blocks follow one another in the state from ``winch_at``, then the segment blocks
    of the lines with pulley friction (one natural length per segment)."""
    actuated = np.array([x.actuator.actuated() for x in lines], bool)
    block = np.full(len(lines), -1, np.int64)
    block[actuated] = winch_at + WINCH_BLOCK * np.arange(actuated.sum(), dtype=np.int64)
    segment_block = np.full(len(lines), -1, np.int64)
    tension_at = np.full(len(lines), -1, np.int64)
    at = winch_at + WINCH_BLOCK * int(actuated.sum())
    tensions = 0
    for k, x in enumerate(lines):
        if x.friction > 0.0:
            segment_block[k], tension_at[k] = at, tensions
            at += len(x.shares)
            tensions += len(x.shares)
    a = [x.actuator for x in lines]
    return {"line_start": np.concatenate([[0], np.cumsum([len(x.nodes) for x in lines])
                                          ]).astype(np.int64),
            "line_node": np.concatenate([x.nodes for x in lines] + [np.zeros(0)]).astype(
                np.int64),
            "line_closed": np.array([int(x.closed) for x in lines], np.int64),
            "line_ea": np.array([x.ea for x in lines], float),
            "line_length": np.array([x.length for x in lines], float),
            "line_rate": np.array([x.rate for x in lines], float),
            "line_trigger": np.array([lines_kernel.TRIGGERS[x.trigger] for x in lines],
                                     np.int64),
            "line_delay": np.array([x.delay for x in lines], float),
            "line_lock": np.array([x.lock for x in lines], float),
            "line_block": block,
            "line_time_constant": np.array([x.time_constant for x in a], float),
            "line_control": np.array([lines_kernel.CONTROLS[x.control] for x in a], np.int64),
            "line_tension": np.array([x.tension for x in a], float),
            "line_gain": np.array([x.gain for x in a], float),
            "line_max_rate": np.array([x.max_rate for x in a], float),
            "line_max_force": np.array([x.max_force for x in a], float),
            "line_friction": np.array([x.friction for x in lines], float),
            "line_slip_time": np.array([x.slip_time for x in lines], float),
            "line_segment_block": segment_block, "line_tension_at": tension_at,
            "closing_line": int(closing), "closing_length": float(closing_length)}


def shape_arrays(debris, mode: int) -> dict:
    """The System's fields of the debris' shapes and poses at t = 0 (``debris_type``, centre,
    axis, orientation, size, reach, the meshes and ``geometry_mode``): what
    :func:`contact_at` needs."""
    count = len(debris)
    return {"debris_type": np.array([geometry.DEBRIS_TYPES[d.type] for d in debris], np.int64),
            "debris_center": np.array([d.center for d in debris], float).reshape(count, 3),
            "debris_axis": np.array([_unit(d.axis) for d in debris], float).reshape(count, 3),
            "debris_orientation": np.array([orientation_of(d.axis, d.x_axis)
                                            for d in debris]).reshape(count, 4),
            "debris_size": np.array([shapes.half_size(d) for d in debris],
                                    float).reshape(count, 3),
            "debris_reach": np.array([shapes.reach(d) for d in debris], float),
            "geometry_mode": int(mode), **_mesh_arrays(debris)}


def _mesh_arrays(debris) -> dict[str, np.ndarray]:
    """The System's ``mesh_*`` arrays and ``debris_mesh_root``: every mesh body's triangles and
    hierarchy (model/shapes.py) one after the other, each mesh's node indices shifted to its
    place."""
    roots = np.full(len(debris), -1, np.int64)
    parts = []
    triangles = nodes = 0
    for k, d in enumerate(debris):
        if d.type != "mesh":
            continue
        m = shapes.load_mesh(d)
        roots[k] = nodes
        parts.append((m, m.nodes + [triangles, 0, nodes]))
        triangles += len(m.triangles)
        nodes += len(m.nodes)
    return {"debris_mesh_root": roots,
            "mesh_triangle": np.concatenate([m.triangles for m, _ in parts]
                                            + [np.zeros((0, 3, 3))]),
            "mesh_normal": np.concatenate([m.normals for m, _ in parts]
                                          + [np.zeros((0, 7, 3))]),
            "mesh_lo": np.concatenate([m.lo for m, _ in parts] + [np.zeros((0, 3))]),
            "mesh_hi": np.concatenate([m.hi for m, _ in parts] + [np.zeros((0, 3))]),
            "mesh_node": np.concatenate([n for _, n in parts]
                                        + [np.zeros((0, 3), np.int64)]).astype(np.int64)}


def contact_at(shaped, d: int, slot: int, p, radius: float, center=None, orientation=None):
    """``(delta, nx, ny, nz, face)`` of a node at ``p`` (radius ``radius``) with debris ``d``
    in its contact slot ``slot`` (geometry.body_contact), the body at ``center`` and
    ``orientation`` (its quaternion), by default its pose at t = 0. ``shaped``: the System, or
    anything with the attributes of :func:`shape_arrays`."""
    c = shaped.debris_center[d] if center is None else np.asarray(center, float)
    q = shaped.debris_orientation[d] if orientation is None else np.asarray(orientation, float)
    a = shaped.debris_axis[d] if orientation is None else rotation_matrix(q)[:, 2]
    kind = int(shaped.debris_type[d])
    size = shaped.debris_size[d]
    # body_contact's two branches, called apart, so that a run without the other shapes does
    # not compile their code for Python as well (its initial overlap check)
    if kind in (geometry.CYLINDER, geometry.GROUND):
        return geometry.debris_contact(kind, shaped.geometry_mode, slot, *map(float, p),
                                       float(radius), *map(float, c), *map(float, a),
                                       float(size[0]), float(size[2]))
    return geometry.shape_contact(
        kind, *map(float, p), float(radius), *map(float, c), *map(float, q),
        *map(float, size), int(shaped.debris_mesh_root[d]),
        MeshArrays(*(getattr(shaped, name) for name in MeshArrays._fields)),
        MeshCache(**new_mesh_cache(1, False)), 0)


def _check_initial_overlap(s: Scenario, sys: System, pos: np.ndarray) -> None:
    """Debris that overlaps the net at t = 0 is an input error: a contact needs an onset
    (docs/model.md §6)."""
    for d in range(len(s.debris)):
        for i in range(sys.node_count):
            for f in range(int(sys.debris_slot_count[d])):
                delta = contact_at(sys, d, f, pos[i], sys.node_radius[i])[0]
                if delta > 0.0:
                    raise ScenarioError(
                        f"debris[{d}] overlaps node {i + 1} at t = 0 (penetration "
                        f"{delta:.3g} m): move debris[{d}].center or the net (initial.center)")
