"""The arrays the compiled kernels work on, grouped as named tuples (numba-friendly, cacheable).

* :class:`System` -- constants of a run (net, debris, contact tables, model codes).
* :class:`Memory` -- discrete per-contact memory, changed only between accepted steps.
* :class:`Work` -- scratch and per-evaluation outputs of the right-hand side.
* :class:`Damping` -- scratch of the threads' damping sub-flow (steppers/rkc.py).

The state vector ``y`` and the named indices of the small arrays: layout.py.
"""

from typing import NamedTuple

import numpy as np

from .layout import EVENT_COUNT, STAT_COUNT


class System(NamedTuple):
    node_count: int
    slots_per_node: int
    node_mass: np.ndarray            # (N,) kg
    node_inverse_mass: np.ndarray    # (N,) 1/kg: 1 / m_i, 0 for a prescribed chaser
    node_radius: np.ndarray          # (N,) m
    node_material: np.ndarray        # (N,) int index into the pair tables
    node_stiffness_factor: np.ndarray  # (N,) 0.1 for net nodes, 1 for corner masses
    thread_i: np.ndarray             # (P,) uint32 (unsigned: numba then tests no index made of
    thread_j: np.ndarray             #   them for being negative, numba/numba#929)
    thread_rest_length: np.ndarray   # (P,) m
    thread_stiffness: np.ndarray     # (P,) N/m
    beta: float                      # s
    parallel_threads: int            # 1: thread forces, damping and velocity Verlet's passes
    #                                  on all cores (threads.py, steppers/rkc.py, verlet.py)
    node_part: np.ndarray            # (N,) int: i PARTS // N, the part of node i (net_parts)
    thread_class: np.ndarray         # (P + B,) uint32: the threads by class, part k's own
    #                                  threads (class 2 k), then those it shares (2 k + 1; the
    #                                  B threads across two parts are in both)
    class_start: np.ndarray          # (2 PARTS + 1,) int: where each class begins
    gravity: np.ndarray              # (3,) m/s^2
    orbit_terms: np.ndarray          # (4,) the frame's rate (rad/s; 0: no orbit), the radial
    #                                  and normal stiffnesses and 3 n^2 (1/s^2; orbit.py)
    orbit_origin: np.ndarray         # (3,) m, the world point on the reference orbit
    orbit_axes: np.ndarray           # (3, 3) rows: radial, along-track, orbit normal (world)
    force_node: np.ndarray           # (M,) int
    force_value: np.ndarray          # (M, 3) N
    force_rate: np.ndarray           # (M, 3) N/s
    force_start: np.ndarray          # (M,) s
    force_end: np.ndarray            # (M,) s
    force_from: np.ndarray           # (M,) int: -1, world frame; j: force[0] along x_i - x_j;
    #                                  layout.FRAME_BODY: in the body's frame (force_body)
    force_body: np.ndarray           # (M,) int: -1, on force_node; d: on debris d (a rigid chaser)
    force_point: np.ndarray          # (M, 3) m, where on that body (body frame)
    debris_type: np.ndarray          # (D,) int
    debris_center: np.ndarray        # (D, 3) m
    debris_axis: np.ndarray          # (D, 3) unit
    debris_size: np.ndarray          # (D, 3) m: cylinder (R, R, H/2), sphere R, box half edges
    debris_reach: np.ndarray         # (D,) m: farthest point of the body from its centre
    debris_mesh_root: np.ndarray     # (D,) int: a mesh's first hierarchy node, else -1
    debris_slot_offset: np.ndarray   # (D,) int
    debris_slot_count: np.ndarray    # (D,) int
    debris_motion: np.ndarray        # (D,) int: bodies.FIXED, FREE or PRESCRIBED
    debris_orientation: np.ndarray   # (D, 4) the body frame's quaternion (fixed; prescribed at 0)
    debris_block: np.ndarray         # (D,) int: where a free body's block begins in y, else -1
    debris_mass: np.ndarray          # (D,) kg (free bodies)
    debris_inertia: np.ndarray       # (D, 3, 3) kg m^2 about the centre, body frame (free)
    debris_inverse_inertia: np.ndarray  # (D, 3, 3)
    debris_velocity: np.ndarray      # (D, 3) m/s (prescribed)
    debris_spin: np.ndarray          # (D, 3) rad/s, world frame (prescribed)
    # the meshes' triangles and hierarchies, all meshes' one after the other (model/shapes.py)
    mesh_triangle: np.ndarray        # (T, 3, 3) m, body frame
    mesh_normal: np.ndarray          # (T, 7, 3) the features' outward pseudo-normals
    mesh_lo: np.ndarray              # (B, 3) m, each hierarchy node's box
    mesh_hi: np.ndarray              # (B, 3) m
    mesh_node: np.ndarray            # (B, 3) int: first triangle, count (0: inner), skip
    body_count: int                  # free bodies (blocks in y)
    driven_bodies: int               # 1: a prescribed body does work on the net
    geometry_mode: int
    normal_model: int
    friction_model: int
    self_contact: int
    hertz_exponent: float
    slot_kbar: np.ndarray            # (N, D) Hertz stiffness kbar, N/m^n (factor applied)
    slot_alpha: np.ndarray           # (N, D) alpha_c, s/m
    slot_mu_s: np.ndarray            # (N, D)
    slot_mu_k: np.ndarray            # (N, D)
    slot_kb: np.ndarray              # (N, D) bristle stiffness, N/m
    slot_cb: np.ndarray              # (N, D) bristle damping, N s/m
    slot_gstar: np.ndarray           # (N, D) G* for Johnson's k_t, Pa
    slot_k_lin: np.ndarray           # (N, D) linear-model stiffness, N/m
    slot_c_lin: np.ndarray           # (N, D) linear-model damping, N s/m
    pair_estar: np.ndarray           # (nm, nm) E*, Pa
    pair_alpha: np.ndarray           # (nm, nm) alpha_c, s/m
    linear_delta_max: float
    linear_damping_ratio: float
    velocity_threshold: float        # v_d, m/s
    cell_size: float                 # broad-phase cell, m: 2 (1 + skin) max R
    skin: float                      # candidates: pairs closer than (1 + skin) (R_i + R_j)
    step_displacement: float         # most a node moves in one step, in its radii
    onset_tolerance: float           # fraction of the node radius
    bristle_atol: float              # m: the bristle deflection's tolerance, at least
    bristle_rtol: float              # of mu_s F_n / k_t, a contact's own bristle scale
    tunnelling_is_error: int
    closure_debris: int              # debris index whose axis defines closure, or -1
    corner_mass: np.ndarray          # (4,) int node indices
    closure_radius: float            # m
    reopen_radius: float             # m
    # lines (lines.py): massless, tension-only, over frictionless pulleys at the nodes
    line_start: np.ndarray           # (Lc + 1,) int: line l's nodes are line_node[start[l]:start[l+1]]
    line_node: np.ndarray            # (K,) int: a node, or -1 - p for the body point p
    point_body: np.ndarray           # (P,) int: the debris a line's body point p is on
    point_offset: np.ndarray         # (P, 3) m, where on it (body frame)
    line_closed: np.ndarray          # (Lc,) int: 1 where the line runs back to its first node
    line_ea: np.ndarray              # (Lc,) N, E A
    line_length: np.ndarray          # (Lc,) m, natural length L0 before the winch starts
    line_rate: np.ndarray            # (Lc,) m/s, reel-in rate of the natural length
    line_trigger: np.ndarray         # (Lc,) int, lines.TRIGGER_*
    line_delay: np.ndarray           # (Lc,) s after the trigger
    line_lock: np.ndarray            # (Lc,) m, natural length at which it locks
    line_block: np.ndarray           # (Lc,) int: its winch block in the state, -1: ideal winch
    line_time_constant: np.ndarray   # (Lc,) s, an actuated winch's
    line_control: np.ndarray         # (Lc,) int, lines.CONTROL_*
    line_tension: np.ndarray         # (Lc,) N, the commanded tension (tension control)
    line_gain: np.ndarray            # (Lc,) m/s per N (tension control)
    line_max_rate: np.ndarray        # (Lc,) m/s, the reel speed's limit
    line_max_force: np.ndarray       # (Lc,) N, the tension above which it does not reel in
    line_friction: np.ndarray        # (Lc,) mu at its pulleys, 0: frictionless
    line_slip_time: np.ndarray       # (Lc,) s, in which an excess over the capstan bound slips
    line_segment_block: np.ndarray   # (Lc,) int: its segments' natural lengths in y, -1: none
    line_tension_at: np.ndarray      # (Lc,) int: its segments' tensions in Work.line_tension
    closing_line: int                # the closing mechanism's line, -1: none
    closing_length: float            # m: the mouth is closed at this line length


class MeshArrays(NamedTuple):
    """The System's ``mesh_*`` arrays alone, for the contact geometry called from Python."""
    mesh_triangle: np.ndarray
    mesh_normal: np.ndarray
    mesh_lo: np.ndarray
    mesh_hi: np.ndarray
    mesh_node: np.ndarray


class Memory(NamedTuple):
    slot_active: np.ndarray          # (N S,) int8
    slot_v0: np.ndarray              # (N S,) m/s
    slot_lambda: np.ndarray
    slot_onset: np.ndarray           # s
    slot_face: np.ndarray            # (N S,) int face code at onset
    slot_peak_force: np.ndarray      # N
    slot_peak_time: np.ndarray       # s
    slot_point: np.ndarray           # (N S, 3) m: the contact point at registration, body frame
    pair_count: np.ndarray           # (1,) int
    pair_key: np.ndarray             # (C,) int64 i * N + j, sorted
    pair_v0: np.ndarray
    pair_lambda: np.ndarray
    pair_onset: np.ndarray
    pair_peak_force: np.ndarray
    pair_peak_time: np.ndarray
    events: np.ndarray               # (EVENT_COUNT,) s, nan until it happens (layout.EVENT_*)
    stats: np.ndarray                # (STAT_COUNT,) int (layout.STAT_*)
    log_count: np.ndarray            # (1,) int
    log_a: np.ndarray                # (L,) int node number (1-based)
    log_b: np.ndarray                # (L,) int node number, or -face code
    log_debris: np.ndarray           # (L,) int debris index, -1 for self-contact
    log_onset: np.ndarray
    log_end: np.ndarray
    log_v0: np.ndarray
    log_restitution: np.ndarray      # 1 - alpha_c v0
    log_exit_ratio: np.ndarray       # separation speed / v0
    log_peak_force: np.ndarray
    log_peak_time: np.ndarray
    log_point: np.ndarray            # (L, 3) m, body frame; nan for self-contact
    candidate_count: np.ndarray      # (1,) int: node pairs closer than (1 + skin)(R_i + R_j)
    candidate_i: np.ndarray          # (Cc,) int
    candidate_j: np.ndarray
    candidate_origin: np.ndarray     # (N, 3) positions when the candidates were found


class Work(NamedTuple):
    force: np.ndarray                # (N, 3)
    tension: np.ndarray              # (P,)
    slot_delta: np.ndarray           # (N S,)
    slot_ddot: np.ndarray
    slot_fn: np.ndarray
    slot_normal: np.ndarray          # (N S, 3)
    slot_vt: np.ndarray              # (N S, 3)
    slot_ft: np.ndarray              # (N S, 3)
    slot_mufn: np.ndarray
    slot_slip: np.ndarray            # (N S,) int8
    slot_face: np.ndarray            # (N S,) int
    node_cell: np.ndarray            # (N, 3) int
    node_hash: np.ndarray            # (N,) int
    bucket_start: np.ndarray         # (T + 1,) int
    bucket_nodes: np.ndarray         # (N,) int
    pair_i: np.ndarray               # (C,) int
    pair_j: np.ndarray
    pair_delta: np.ndarray
    pair_ddot: np.ndarray
    pair_fn: np.ndarray
    scalars: np.ndarray              # (8,) layout.SCALAR_*
    ints: np.ndarray                 # (8,) layout.INT_*
    merge_key: np.ndarray            # (C,) scratch for the memory update
    merge_order: np.ndarray          # (C,) int
    merge_new_key: np.ndarray        # (C,) int
    merge_seen: np.ndarray           # (C,) bool
    merge_float: np.ndarray          # (C, 6) scratch
    part_power: np.ndarray           # (PARTS,) the threads' power, part by part (threads.py)
    body_force: np.ndarray           # (D, 3) N: the contacts' force on each debris body
    body_torque: np.ndarray          # (D, 3) N m: their torque about the body's centre
    line_state: np.ndarray           # (Lc, 4) each line's length, natural length (m), tension
    #                                  (N), elastic energy (J)
    line_tension: np.ndarray         # (S,) N, each segment's of the lines with pulley friction
    # each node-mesh slot's nearby triangles (geometry.mesh_contact); (N S, 0) without a mesh
    cache_origin: np.ndarray         # (N S, 3) m, body frame: where the slot's list was made
    cache_count: np.ndarray          # (N S,) int: triangles in it; -1 none, -2 too many
    cache_triangle: np.ndarray       # (N S, MESH_CACHE) int, in the hierarchy's walk order



# the thread forces (threads.py) and the damping sub-flow (steppers/rkc.py) split the nodes, by
# index, into this many parts and sum part by part, on all cores with integrator.parallel; a
# fixed number, so that the result does not depend on the machine
NET_PARTS = 4


class Damping(NamedTuple):
    """Scratch of the threads' damping sub-flow (steppers/rkc.py): the stretched threads and the
    nodes they pull, part by part (``System.node_part``, ``thread_class``). Empty for the
    steppers without the sub-flow."""
    buf: np.ndarray             # (5, N, 3) the stages, by the sub-flow's node numbering
    geometry: np.ndarray        # (P, 5) by thread: e (i to j), beta k, clip k (l - l0)
    taut: np.ndarray            # (P,) int8: 1 where the thread is stretched
    rows: np.ndarray            # (P + B, 5) the stretched threads' geometry, by class from
    #                             class_start[c] to class_end[c]
    row_nodes: np.ndarray       # (P + B, 2) uint32: their two nodes, in the sub-flow's numbers
    #                             (unsigned: numba then tests no index for being negative)
    row_thread: np.ndarray      # (P + B,) uint32: their threads
    class_end: np.ndarray       # (2 PARTS,) int
    node: np.ndarray            # (N,) uint32: the node of each of the sub-flow's numbers
    place: np.ndarray           # (N,) int: each node's number in the sub-flow, -1 if none
    node_count: np.ndarray      # (PARTS,) int: part k's nodes are numbered from
    #                             ceil(k N / PARTS) (the first index i with i PARTS // N = k),
    #                             this many
    inv_mass: np.ndarray        # (N, 3) 1 / m by the sub-flow's numbering, once per component
    part_rho: np.ndarray        # (PARTS,) the bound of the spectral radius on each part
    start_stretch: np.ndarray   # (P,) every thread's stretch at the start of the step
    step_stretch: np.ndarray    # (2, P) imex: the stretch at the accepted step before the
    #                             state's time (row 0) and at the state's time (row 1)


def net_parts(node_count: int, thread_i: np.ndarray, thread_j: np.ndarray) -> dict:
    """The net's nodes split by index into ``NET_PARTS`` parts (node ``i`` in part ``i
    PARTS // N``, so a net's neighbours mostly share one) and its threads by class, for the
    race-free parallel loops over threads (threads.py, steppers/rkc.py): ``node_part``,
    ``thread_class`` and ``class_start`` (System)."""
    n, p = node_count, len(thread_i)
    node_part = np.arange(n, dtype=np.int64) * NET_PARTS // max(n, 1)
    part_i = node_part[thread_i] if p else np.zeros(0, np.int64)
    part_j = node_part[thread_j] if p else np.zeros(0, np.int64)
    own = part_i == part_j
    threads = np.arange(p, dtype=np.int64)
    by_class = [c for k in range(NET_PARTS)
                for c in (threads[own & (part_i == k)],
                          threads[~own & ((part_i == k) | (part_j == k))])]
    thread_class = (np.concatenate(by_class) if p else np.zeros(0)).astype(np.uint32)
    class_start = np.concatenate([[0], np.cumsum([len(c) for c in by_class])]).astype(np.int64)
    return {"node_part": node_part, "thread_class": thread_class, "class_start": class_start}


def new_damping(node_count: int, thread_count: int, row_count: int) -> Damping:
    """The scratch for a net of ``node_count`` nodes, ``thread_count`` threads and
    ``row_count`` threads by class (``len(System.thread_class)``)."""
    n, p, b = node_count, thread_count, row_count
    z = np.zeros
    return Damping(
        buf=z((5, n, 3)), geometry=z((p, 5)),
        taut=z(p, np.int8), rows=z((b, 5)), row_nodes=z((b, 2), np.uint32),
        row_thread=z(b, np.uint32), class_end=z(2 * NET_PARTS, np.int64),
        node=z(n, np.uint32), place=z(n, np.int64), node_count=z(NET_PARTS, np.int64),
        inv_mass=z((n, 3)), part_rho=z(NET_PARTS), start_stretch=z(p),
        step_stretch=z((2, p)))


def new_memory(node_count: int, slots_per_node: int, pair_capacity: int,
               log_capacity: int, candidate_capacity: int) -> Memory:
    ns = node_count * slots_per_node
    z = np.zeros
    return Memory(
        slot_active=z(ns, np.int8), slot_v0=z(ns), slot_lambda=z(ns), slot_onset=z(ns),
        slot_face=z(ns, np.int64), slot_peak_force=z(ns), slot_peak_time=z(ns),
        slot_point=z((ns, 3)),
        pair_count=z(1, np.int64), pair_key=z(pair_capacity, np.int64),
        pair_v0=z(pair_capacity), pair_lambda=z(pair_capacity), pair_onset=z(pair_capacity),
        pair_peak_force=z(pair_capacity), pair_peak_time=z(pair_capacity),
        events=np.full(EVENT_COUNT, np.nan), stats=z(STAT_COUNT, np.int64),
        log_count=z(1, np.int64), log_a=z(log_capacity, np.int64),
        log_b=z(log_capacity, np.int64), log_debris=z(log_capacity, np.int64),
        log_onset=z(log_capacity), log_end=z(log_capacity), log_v0=z(log_capacity),
        log_restitution=z(log_capacity), log_exit_ratio=z(log_capacity),
        log_peak_force=z(log_capacity), log_peak_time=z(log_capacity),
        log_point=z((log_capacity, 3)),
        candidate_count=z(1, np.int64), candidate_i=z(candidate_capacity, np.int64),
        candidate_j=z(candidate_capacity, np.int64), candidate_origin=z((node_count, 3)))


# triangles a node-mesh slot keeps from its last walk of the mesh's hierarchy
MESH_CACHE = 48


class MeshCache(NamedTuple):
    """Work's ``cache_*`` arrays alone, for the contact geometry called from Python."""
    cache_origin: np.ndarray
    cache_count: np.ndarray
    cache_triangle: np.ndarray


def new_mesh_cache(slots: int, meshes: bool) -> dict[str, np.ndarray]:
    """Empty ``cache_*`` arrays for ``slots`` contact slots (no room without a mesh)."""
    return {"cache_origin": np.zeros((slots, 3)), "cache_count": np.full(slots, -1, np.int64),
            "cache_triangle": np.zeros((slots, MESH_CACHE if meshes else 0), np.int64)}


def new_work(node_count: int, thread_count: int, slots_per_node: int, pair_capacity: int,
             debris_count: int, line_count: int = 0, meshes: bool = False,
             segment_count: int = 0) -> Work:
    from .broadphase import table_size

    n, ns, c = node_count, node_count * slots_per_node, pair_capacity
    z = np.zeros
    return Work(
        force=z((n, 3)), tension=z(thread_count), slot_delta=z(ns), slot_ddot=z(ns),
        slot_fn=z(ns), slot_normal=z((ns, 3)), slot_vt=z((ns, 3)), slot_ft=z((ns, 3)),
        slot_mufn=z(ns), slot_slip=z(ns, np.int8), slot_face=z(ns, np.int64),
        node_cell=z((n, 3), np.int64), node_hash=z(n, np.int64),
        bucket_start=z(table_size(n) + 1, np.int64), bucket_nodes=z(n, np.int64),
        pair_i=z(c, np.int64), pair_j=z(c, np.int64), pair_delta=z(c), pair_ddot=z(c),
        pair_fn=z(c), scalars=z(8), ints=z(8, np.int64), merge_key=z(c, np.int64),
        merge_order=z(c, np.int64), merge_new_key=z(c, np.int64), merge_seen=z(c, np.bool_),
        merge_float=z((c, 6)), part_power=z(NET_PARTS), body_force=z((debris_count, 3)),
        body_torque=z((debris_count, 3)), line_state=z((line_count, 4)),
        line_tension=z(segment_count),
        **new_mesh_cache(ns, meshes))
