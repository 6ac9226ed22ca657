"""The named layout of the state vector and of the kernels' small index arrays.

State vector ``y`` of a net of ``N`` nodes with ``S`` contact slots per node and ``B`` free
bodies (docs/model.md#5-equations-of-motion), in this order:

=====================  ===========================  ==========================================
block                  offset                       content
=====================  ===========================  ==========================================
node positions         0                            (N, 3) m
node velocities        :func:`velocity_offset`      (N, 3) m/s
bristle deflections    :func:`bristle_offset`       (N S, 3) m, slot ``k`` = :func:`slot_index`
energy accumulators    :func:`energy_offset`        ``ENERGY_COUNT`` J, ``ENERGY_*`` below
body blocks            :func:`body_offset`          (B, ``BODY_BLOCK``): centre of mass (3),
                                                    orientation quaternion ``(w, x, y, z)`` (4),
                                                    velocity (3), angular velocity (3)
winch blocks           after the body blocks        (W, ``WINCH_BLOCK``): an actuated winch's
                                                    line's natural length ``L`` (m) and its
                                                    reel speed (m/s)
segment blocks         after the winch blocks       a line with pulley friction: each of its
                                                    segments' natural length (m)
=====================  ===========================  ==========================================

Each free debris has a block (bodies.py, docs/model.md §14); fixed and prescribed debris have
none (their pose is a constant, or a law of time, of the run). Each line whose winch is a
first-order actuator has a winch block (lines.py, docs/model.md §14.6, at
``System.line_block``); an ideal winch has none (its natural length is a law of time). Each
line with friction at its pulleys has a segment block (``System.line_segment_block``).

The offsets are kernels (numba inlines them); Python code (the assembly, ``model/system.py``)
calls their ``py_func``, so both compute them from one definition.
"""

from . import kernel

# --- the energy accumulators, in the state from energy_offset on (J)
ENERGY_THREAD_DISSIPATED = 0   # the threads' damping
ENERGY_CONTACT_DISSIPATED = 1  # the contacts' damping and friction
ENERGY_EXTERNAL_WORK = 2       # gravity and the applied forces
ENERGY_BRISTLE_RESET = 3       # the work of the friction model's discrete bristle resets
ENERGY_COUNT = 4

# --- a free body's block (14: rigid bodies; filled by the free-debris work)
BODY_BLOCK = 13
BODY_CENTER = 0
BODY_ORIENTATION = 3
BODY_VELOCITY = 7
BODY_ANGULAR_VELOCITY = 10

# --- an actuated winch's block (lines.py)
WINCH_BLOCK = 2
WINCH_LENGTH = 0   # the line's natural length L, m
WINCH_SPEED = 1    # the reel speed v, m/s (> 0 pays out); L' = v but at the lock

# --- System.force_from of a force on a body (rhs.external_forces): the law in its frame
FRAME_BODY = -2

# --- Stepper.clock
CLOCK_TIME = 0       # t of the last accepted step, s
CLOCK_STEP = 1       # the next step to try, s
CLOCK_PREVIOUS = 2   # t of the accepted step before it, s
CLOCK_ERROR = 3      # the scaled error of the last accepted step (imex's step control)
CLOCK_TAIL = 4       # imex: the damping half-step that y still owes, s (0 at a stop)
CLOCK_PLANNED = 5    # imex: the step that Stepper.base and k[0] were made for, s (0: none)

# --- Stepper.fail: where and why an integration stopped (NaN time while it has not)
FAIL_TIME = 0        # s
FAIL_WHERE = 1       # node (0-based), -1 for the contact/energy state, or a pair count
FAIL_OTHER = 2       # the other node of a pair, -1 for the debris, or the pair capacity
FAIL_VALUE = 3       # the step (s) or the penetration (m)

# --- Stepper.counters
ACCEPTED = 0
REJECTED = 1
RHS_EVALUATIONS = 2
ONSET_RETRIES = 3
SAMPLE_EVALUATIONS = 4
DAMPING_EVALUATIONS = 5   # evaluations of the threads' damping alone (dopri5-rkc, semi-implicit)
THREAD_SNAPS = 6          # threads found taut after a step and slack before it, or the reverse
COUNTER_COUNT = 7

# --- Memory.events (s, NaN until it happens; docs/model.md#12-choices-where-the-paper-is-ambiguous)
EVENT_FIRST_CONTACT = 0
EVENT_CLOSURE = 1
EVENT_REOPEN = 2
EVENT_CLOSING_STARTED = 3   # the closing line's winches start (lines.py)
EVENT_MOUTH_CLOSED = 4      # its length falls to System.closing_length
EVENT_CLOSING_LOCKED = 5    # its natural length reaches the lock length
EVENT_COUNT = 6

# --- Memory.stats
STAT_BEGUN = 0            # contacts begun
STAT_MOST = 1             # most contacts at once
STAT_CURRENT = 2          # contacts now
STAT_COUNT = 3

# --- Work.scalars
SCALAR_NEW_RATIO = 0        # deepest not-yet-registered contact, delta / R
SCALAR_TUNNEL_RATIO = 1     # deepest contact, delta / R
SCALAR_TUNNEL_DEPTH = 2     # its depth, m
SCALAR_CONTACT_ENERGY = 3   # elastic energy stored in contacts, J
# --- Work.ints
INT_PAIR_COUNT = 0          # self-contact pairs found (may exceed capacity)
INT_NEW_KIND = 1            # 0: debris slot, 1: node pair
INT_NEW_A = 2               # slot index, or node i
INT_NEW_B = 3               # node j
INT_TUNNEL_NODE = 4
INT_TUNNEL_OTHER = 5        # other node of a tunnelling pair, or -1

# --- the steppers' status codes
DONE = 0
BUFFER_FULL = 1
LOG_FULL = 2
PAUSED = 3        # the accepted steps reached Stepper.pause_at: back to Python, then on
OK = 0            # the contact memory's update went well
STEP_COLLAPSE = -1
NOT_FINITE = -2
TUNNELLING = -3
PAIR_OVERFLOW = -4

# --- Samples.energy columns: the state's accumulators follow the three stored energies
SAMPLE_KINETIC = 0
SAMPLE_THREAD_ELASTIC = 1
SAMPLE_CONTACT_ELASTIC = 2
SAMPLE_ACCUMULATED = 3      # ENERGY_* + SAMPLE_ACCUMULATED
SAMPLE_ENERGY_COUNT = SAMPLE_ACCUMULATED + ENERGY_COUNT


@kernel(inline="always")
def velocity_offset(node_count):
    return 3 * node_count


@kernel(inline="always")
def bristle_offset(node_count):
    return 6 * node_count


@kernel(inline="always")
def energy_offset(node_count, slots_per_node):
    return 6 * node_count + 3 * node_count * slots_per_node


@kernel(inline="always")
def body_offset(node_count, slots_per_node):
    return 6 * node_count + 3 * node_count * slots_per_node + ENERGY_COUNT


@kernel(inline="always")
def slot_index(node, slots_per_node, debris_slot_offset, face):
    """The contact slot of ``node`` on face slot ``face`` of the debris whose slots begin at
    ``debris_slot_offset`` (``System.debris_slot_offset[d]``)."""
    return node * slots_per_node + debris_slot_offset + face


def state_size(node_count: int, slots_per_node: int, body_count: int = 0,
               winch_count: int = 0, segment_count: int = 0) -> int:
    """Length of the state vector."""
    return (body_offset.py_func(node_count, slots_per_node) + BODY_BLOCK * body_count
            + WINCH_BLOCK * winch_count + segment_count)
