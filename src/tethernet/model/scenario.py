"""Scenarios: TOML files loaded into frozen dataclasses that reject bad input up front.

Every field is checked before any work starts: an unknown key, a wrong type, a non-physical
value or an unknown choice raises :class:`ScenarioError` with one line naming the field, the
value and what is allowed. Built-in scenarios ship as TOML files in ``tethernet/scenarios``.
"""

from __future__ import annotations

import copy
import math
import re
import tomllib
import types
import typing
import warnings
from dataclasses import MISSING, asdict, dataclass, field, fields
from importlib import resources
from pathlib import Path
from typing import Any, Literal, NamedTuple

from .materials import BUILTIN_MATERIALS, BUILTIN_PAIRS, ContactPair, Material, pair_key
from .outputs import SAMPLE_FIELDS


class ScenarioError(ValueError):
    """A scenario field is missing, unknown, of the wrong type or out of range."""


class ScenarioDeprecationWarning(DeprecationWarning):
    """A scenario key of an earlier version, still read: the message names its new form."""


# shown (Python hides DeprecationWarning outside __main__), once per key and process
warnings.filterwarnings("default", category=ScenarioDeprecationWarning)


def _positive(v):
    return v > 0


def _non_negative(v):
    return v >= 0


def _at_least_2(v):
    return v >= 2


def _fraction(v):
    return 0 < v <= 1


def _check(pred, allowed):
    return {"check": pred, "allowed": allowed}


POSITIVE = _check(_positive, "a number > 0")
NON_NEGATIVE = _check(_non_negative, "a number >= 0")
FRACTION = _check(_fraction, "a number in (0, 1]")


@dataclass(frozen=True)
class NetConfig:
    """The square net (docs/model.md §2-4): ``Ns`` nodes per side, mesh length, threads, corner
    masses; ``thread_segments = n`` makes every thread a chain of ``n`` segments through
    ``n - 1`` interior nodes (docs/model.md §14.5; 1, the paper's net, by default)."""

    nodes_per_side: int = field(default=6, metadata=_check(_at_least_2, "an integer >= 2"))
    mesh_length: float = field(default=1.0, metadata=POSITIVE)  # l0, m
    corner_thread_length: float = field(default=1.4142, metadata=POSITIVE)  # lCT0, m
    corner_mass: float = field(default=0.5, metadata=NON_NEGATIVE)  # mCM, kg
    thread_radius: float = field(default=0.001, metadata=POSITIVE)  # Rnet, m
    corner_thread_radius: float = field(default=0.002, metadata=POSITIVE)  # RCT, m
    damping_ratio: float = field(default=0.106, metadata=NON_NEGATIVE)  # xi
    beta: float | Literal["auto"] = field(
        default="auto", metadata=_check(_non_negative, '"auto" or a number >= 0 (s)'))
    material: str = "kevlar"
    corner_material: str = "aluminium"
    thread_segments: int = field(default=1, metadata=_check(lambda v: v >= 1,
                                                            "an integer >= 1"))

    def sizes(self) -> tuple[int, int]:
        """The net's node and thread (segment) counts: ``Ns^2 + 4 + P (n - 1)`` and ``P n``,
        ``P = 2 Ns (Ns - 1) + 4`` the paper's threads."""
        ns, n = self.nodes_per_side, self.thread_segments
        threads = 2 * ns * (ns - 1) + 4
        return ns * ns + 4 + threads * (n - 1), threads * n


@dataclass(frozen=True)
class InitialConfig:
    """Initial state (docs/model.md §11): the net flat in a plane parallel to X-Y.

    ``fold`` is the fraction of the unstretched length at which every thread starts (0.5 is the
    paper's "partially closed" net, 1.0 the fully deployed one). Corner mass ``k`` (1..4) gets
    the velocity ``(sx * v[0], sy * v[1], v[2])`` with ``(sx, sy)`` the signs of its corner, so
    the paper's start is ``corner_mass_velocity = [1, 1, -2]``. Every node also gets the drift
    ``velocity`` plus ``spin_rate x r`` about the net's normal through ``center``.
    """

    fold: float = field(default=0.5, metadata=FRACTION)
    center: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    corner_mass_velocity: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    velocity: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    spin_rate: float = 0.0  # rad/s about +Z


@dataclass(frozen=True)
class EnvironmentConfig:
    """Uniform gravity (m/s^2); zero in the base orbital-frame model."""

    gravity: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])


# the Earth's gravitational parameter (m^3/s^2), equatorial radius (m) and second zonal
# harmonic (EGM2008's unnormalised J2), docs/model.md §14.4
MU_EARTH = 3.986004418e14
R_EARTH = 6378.137e3
J2_EARTH = 1.08262668e-3


@dataclass(frozen=True)
class OrbitConfig:
    """Relative orbital motion (docs/model.md §14.4): the world frame taken as Hill's frame of a
    circular reference orbit, of ``altitude`` (m above the Earth's equatorial radius, mean
    motion ``sqrt(mu / (R_E + altitude)^3)``) or ``mean_motion`` (rad/s); neither (the default)
    is no orbit. ``origin`` is the world point on the reference orbit; ``radial`` (outward) and
    ``along_track`` are Hill's x and y axes as world directions, orthogonal (the orbit normal is
    ``radial x along_track``). ``j2 = true`` adds the Earth's oblateness in Schweighart and
    Sedwick's linearised form, for a reference orbit of ``altitude`` and ``inclination_deg``
    (degrees, 0 to 180; used only with ``j2``)."""

    altitude: float | None = field(default=None, metadata=POSITIVE)  # m
    mean_motion: float | None = field(default=None, metadata=POSITIVE)  # rad/s
    origin: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])  # m
    radial: list[float] = field(default_factory=lambda: [1.0, 0.0, 0.0])
    along_track: list[float] = field(default_factory=lambda: [0.0, 1.0, 0.0])
    j2: bool = False
    inclination_deg: float = 0.0

    def rate(self) -> float:
        """The mean motion ``n`` (rad/s), 0 without an orbit."""
        if self.mean_motion is not None:
            return self.mean_motion
        if self.altitude is not None:
            return math.sqrt(MU_EARTH / (R_EARTH + self.altitude) ** 3)
        return 0.0

    def j2_factor(self) -> float:
        """Schweighart and Sedwick's ``s = 3 J2 R_E^2 / (8 r^2) (1 + 3 cos 2i)`` of the
        reference orbit (radius ``r = R_E + altitude``, inclination ``i``); 0 without ``j2``."""
        if not self.j2:
            return 0.0
        r = R_EARTH + self.altitude
        return (3.0 * J2_EARTH * R_EARTH ** 2 / (8.0 * r * r)
                * (1.0 + 3.0 * math.cos(2.0 * math.radians(self.inclination_deg))))

    def terms(self) -> tuple[float, float, float, float]:
        """The coefficients of the relative motion (docs/model.md §14.4, ``kernels/orbit.py``):
        the frame's rate ``n c`` (rad/s), the radial and normal stiffnesses ``(5 c^2 - 2) n^2``
        and ``(3 c^2 - 2) n^2`` and the gravity gradient's ``3 n^2`` (1/s^2), with ``c =
        sqrt(1 + s)`` (``j2_factor``); without ``j2`` ``c = 1``, so ``n``, ``3 n^2``, ``n^2``,
        ``3 n^2``: the Clohessy-Wiltshire equations. All 0 without an orbit."""
        n = self.rate()
        c = math.sqrt(1.0 + self.j2_factor())
        return (n * c, (5.0 * c * c - 2.0) * n * n, (3.0 * c * c - 2.0) * n * n, 3.0 * n * n)


@dataclass(frozen=True)
class WinchActuator:
    """A winch as a first-order actuator (docs/model.md §14.6), where ``time_constant`` > 0;
    with 0 (the default) the winch is ideal and its line's natural length follows the law
    exactly. The actuated winch's reel speed ``L'`` follows a command ``r`` with that time
    constant (s): ``r`` is the law's ``-rate`` once it has started (``control = "rate"``) or
    ``gain (T - tension)`` (``"tension"``: pay out above the commanded ``tension`` N, reel in
    below it; ``gain`` in m/s per N), at most ``max_rate`` m/s either way; reeling in, it
    slows as ``1 - T / max_force`` (a motor's torque-speed line: at ``max_force`` N it stalls
    and holds), and it stops at the lock length."""

    time_constant: float = field(default=0.0, metadata=NON_NEGATIVE)  # s
    control: Literal["rate", "tension"] = "rate"
    tension: float = field(default=0.0, metadata=NON_NEGATIVE)  # N
    gain: float = field(default=0.01, metadata=POSITIVE)  # m/s per N
    max_rate: float = field(default=math.inf, metadata={**POSITIVE, "infinite": True})  # m/s
    max_force: float = field(default=math.inf, metadata={**POSITIVE, "infinite": True})  # N

    def actuated(self) -> bool:
        """True where the winch has a state of its own (a time constant)."""
        return self.time_constant > 0.0


@dataclass(frozen=True)
class ClosingConfig:
    """The closing mechanism (docs/model.md §14.6), off unless ``enabled``: a drawstring, a
    massless tension-only line of ``material`` and ``radius`` (m) run in a loop through
    ``nodes`` (1-based; empty: the four corner masses in turn round the net, 37, 38, 40, 39 of
    the paper's) over frictionless pulleys, reeled in by winches in them at ``rate`` (m/s of
    the loop's natural length) from ``delay`` s after the ``trigger`` (``"time"``: t = 0;
    ``"first_contact"``; ``"closure"``, the paper's closure event) until its natural length is
    ``lock_length`` (m), where it locks; ``actuator`` makes the winches a first-order actuator
    with tension control and limits (:class:`WinchActuator`). Its natural length before that is ``length`` (m; unset: the loop's length in the fully
    deployed net, so that it is slack until the net has opened). The mouth counts as closed
    (event ``mouth_closed``) once the loop is at most ``closed_length`` long (m; unset: 1.5
    times ``lock_length``). With ``pulley_friction`` mu > 0 the pulleys hold the line by
    Coulomb friction (the capstan relation, regularised: an excess over the bound relaxes by
    slip in ``slip_time`` s), and the winch is at the loop's first node (docs/model.md
    §14.6; the default 10 us holds the bound to a few per cent in the paper's capture)."""

    enabled: bool = False
    nodes: list[int] = field(default_factory=list)
    material: str = "kevlar"
    radius: float = field(default=0.001, metadata=POSITIVE)  # m
    length: float | None = field(default=None, metadata=POSITIVE)  # m
    trigger: Literal["time", "first_contact", "closure"] = "first_contact"
    delay: float = field(default=0.0, metadata=NON_NEGATIVE)  # s
    rate: float = field(default=1.0, metadata=NON_NEGATIVE)  # m/s
    lock_length: float = field(default=4.0, metadata=POSITIVE)  # m
    closed_length: float | None = field(default=None, metadata=POSITIVE)  # m
    actuator: WinchActuator = field(default_factory=WinchActuator)
    pulley_friction: float = field(default=0.0, metadata=NON_NEGATIVE)
    slip_time: float = field(default=1e-5, metadata=POSITIVE)  # s

    def mouth_length(self) -> float:
        """The loop's length (m) at which the mouth counts as closed."""
        return self.closed_length if self.closed_length is not None else 1.5 * self.lock_length


@dataclass(frozen=True)
class ForceLaw:
    """A force in time (world frame): ``F(t) = force + rate (t - start)`` for
    ``start <= t < end``; the chaser's thrust."""

    force: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])  # N
    rate: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])  # N/s
    start: float = field(default=0.0, metadata=NON_NEGATIVE)  # s
    end: float = field(default=math.inf, metadata={**POSITIVE, "infinite": True})  # s


@dataclass(frozen=True)
class ThrustLaw(ForceLaw):
    """The chaser's thrust on the law of :class:`ForceLaw`, in the world ``frame`` or in the
    chaser's own (``"tether"``: ``force = [F, 0, 0]``, ``F`` along the tether, from its first
    node to the chaser, so that ``F > 0`` pulls away from the net; the chaser's attitude held
    along it); with ``acceleration = true`` the law gives the chaser's acceleration (m/s^2,
    ``rate`` m/s^3), times the chaser node's mass (its own and its share of the tether). A
    rigid chaser (``chaser.body``) is pushed at its ``point`` (m, body frame), the law in the
    world frame or in the body's own (``"body"``), an acceleration times the body's mass."""

    frame: Literal["world", "tether", "body"] = "world"
    acceleration: bool = False
    point: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])  # m, body frame


@dataclass(frozen=True)
class ChaserConfig:
    """The chaser (docs/model.md §14.7), with ``tether.enabled``: a point mass of ``mass`` kg
    whose contact sphere is that of its mass in ``material``, at ``position`` (m; unset:
    ``tether.length / 2`` above the tether's attachment) moving at ``velocity`` (m/s), pushed by
    ``thrust`` (:class:`ThrustLaw`); or, with ``motion = "prescribed"``, moving at its
    ``velocity`` whatever pulls on it (its own control holds it on that path: 0 holds
    station; no force moves it, and it takes no thrust). With ``body = k`` the chaser is the
    rigid body ``debris[k]`` instead (0-based; its shape, mass, inertia, pose and motion are
    that entry's; the target is then the first other body), and the tether's winch line
    starts at its ``tether_point`` (m, body frame)."""

    mass: float = field(default=500.0, metadata=POSITIVE)  # kg
    material: str = "aluminium"
    position: list[float] | None = None  # m
    velocity: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])  # m/s
    thrust: list[ThrustLaw] = field(default_factory=list)
    motion: Literal["free", "prescribed"] = "free"
    body: int | None = field(default=None, metadata=_check(lambda v: v >= 0,
                                                           "a debris index >= 0"))
    tether_point: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])  # m, body frame


@dataclass(frozen=True)
class TetherConfig:
    """The tether from the chaser to the net (docs/model.md §14.7), off unless ``enabled``: a
    chain of ``segments`` segments of ``length`` m in all, of ``material`` and ``radius`` (m),
    held by the net's central node (``attach = "center"``) or by a bridle of four threads of
    ``bridle_length`` m to the corner masses (``"bridle"``). Its first segment is the chaser's
    winch line, ``winch_length`` m long at the start (unset: ``length / segments``, as every
    segment; set, the other segments share the rest equally): its natural length changes at
    ``-winch_rate`` (m/s; > 0 reels in, < 0 pays out, 0 holds) from ``winch_delay`` s after
    the ``winch_trigger`` (``"time"``: t = 0, or the instant of the event ``"first_contact"``,
    ``"closure"`` or ``"closing_locked"``) until it is ``winch_lock_length`` m (unset: a tenth
    of its length at the start reeling in, twice it paying out); ``winch_actuator`` makes it a
    first-order actuator (:class:`WinchActuator`).
    ``wound_segments`` of its segments, from the chaser's end, start wound on a rigid chaser
    that is a cylinder (``model/tether.py: wound_layout``)."""

    enabled: bool = False
    length: float = field(default=20.0, metadata=POSITIVE)  # m
    segments: int = field(default=10, metadata=_check(lambda v: v >= 1, "an integer >= 1"))
    material: str = "kevlar"
    radius: float = field(default=0.002, metadata=POSITIVE)  # m
    attach: Literal["center", "bridle"] = "center"
    bridle_length: float = field(default=3.0, metadata=POSITIVE)  # m
    winch_length: float | None = field(default=None, metadata=POSITIVE)  # m
    winch_rate: float = 0.0  # m/s
    winch_trigger: Literal["time", "first_contact", "closure", "closing_locked"] = "time"
    winch_delay: float = field(default=0.0, metadata=NON_NEGATIVE)  # s
    winch_lock_length: float | None = field(default=None, metadata=POSITIVE)  # m
    winch_actuator: WinchActuator = field(default_factory=WinchActuator)
    wound_segments: int = field(default=0, metadata=_check(lambda v: v >= 0, "an integer >= 0"))

    def segment_lengths(self) -> tuple[float, float]:
        """``(w, s)`` (m): the winch line's natural length at the start and every other
        segment's, ``length / segments`` both unless ``winch_length`` sets ``w`` (then ``s =
        (length - w) / (segments - 1)``)."""
        if self.winch_length is None:
            segment = self.length / self.segments
            return segment, segment
        return self.winch_length, (self.length - self.winch_length) / (self.segments - 1)

    def lock_length(self) -> float:
        """The winch line's natural length where it locks (m)."""
        if self.winch_lock_length is not None:
            return self.winch_lock_length
        winch = self.segment_lengths()[0]
        return 0.1 * winch if self.winch_rate >= 0.0 else 2.0 * winch


@dataclass(frozen=True)
class AppliedForce(ForceLaw):
    """A force on one node, on the law of :class:`ForceLaw`."""

    node: int = field(default=1, metadata=_check(lambda v: v >= 1, "a node number >= 1"))


@dataclass(frozen=True)
class DebrisConfig:
    """A body the net can touch (docs/model.md §6, §14).

    ``type = "cylinder"``: ``radius``, ``height``, ``center`` and the ``axis`` direction.
    ``type = "sphere"``: ``radius`` and ``center``. ``type = "box"``: edge lengths ``size``
    along the body frame's x, y and z. ``type = "mesh"``: the closed triangle mesh in the file
    ``mesh`` (a path, relative to the scenario file's folder, or ``"builtin:NAME"`` for one
    shipped with the package), in ``mesh_units``, its centroid at ``center`` (docs/model.md
    §14.8). The body frame's z axis is ``axis``; its x axis is ``x_axis``'s part across it, or
    where no ``x_axis`` is given, the shortest rotation's from the frame's z to ``axis``.
    ``type = "ground"``: the half-space below the plane through ``center`` with normal ``axis``.

    ``motion``: ``"fixed"`` (infinitely massive, at rest), ``"free"`` (a rigid body of
    ``mass`` kg, or ``density`` kg/m^3 times its volume -- a solid cylinder, or with
    ``wall_thickness`` a closed thin-walled shell -- whose inertia about its centre follows from
    the shape unless ``inertia`` gives it, body frame with z along the axis, kg m^2, or
    ``principal_moments`` about ``principal_axes`` (rows, body-frame directions); it starts
    at ``velocity`` and ``angular_velocity``, world frame, or ``tumble_rate_deg_s`` about
    ``tumble_axis``) or ``"prescribed"`` (kinematic: moving at ``velocity`` and spinning at
    ``angular_velocity`` about its centre forever, whatever the net does). The ground is
    always fixed.
    """

    type: Literal["cylinder", "ground", "sphere", "box", "mesh"] = "cylinder"
    center: list[float] = field(default_factory=lambda: [0.0, 0.0, -2.0])
    axis: list[float] = field(default_factory=lambda: [0.0, 0.0, 1.0])
    x_axis: list[float] | None = None
    radius: float = field(default=1.0, metadata=POSITIVE)
    height: float = field(default=2.0, metadata=POSITIVE)
    size: list[float] | None = None  # m, a box's edges along the body's x, y, z
    mesh: str | None = None
    mesh_units: Literal["m", "cm", "mm"] = "m"
    material: str = "aluminium"
    motion: Literal["fixed", "free", "prescribed"] = "fixed"
    mass: float | None = field(default=None, metadata=POSITIVE)  # kg
    density: float | None = field(default=None, metadata=POSITIVE)  # kg/m^3
    wall_thickness: float | None = field(default=None, metadata=POSITIVE)  # m: a thin shell
    inertia: list[list[float]] | None = None  # kg m^2, body frame
    # or the principal moments (kg m^2) about the principal axes (rows, body-frame directions;
    # default the body's own axes)
    principal_moments: list[float] | None = None
    principal_axes: list[list[float]] | None = None
    velocity: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])  # m/s
    angular_velocity: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])  # rad/s
    tumble_rate_deg_s: float | None = None
    tumble_axis: list[float] | None = None


# The linear model's assessed penetration delta_max (docs/model.md §12): the largest
# penetration of Hunt-Crossley's first impact in the paper's capture (node 15 on the top face,
# v0 = 3.604 m/s), which depends on the net nodes' stiffness reading (kbar^-0.4).
LINEAR_DELTA_MAX = {"young_modulus": 1.10e-4, "kbar": 1.41e-4}


@dataclass(frozen=True)
class ContactConfig:
    """Contact models (docs/model.md §6-8)."""

    normal: Literal["linear", "hunt_crossley", "herbert_mcwhannel", "lee_wang",
                    "lankarani_nikravesh", "zhang_sharf"] = "hunt_crossley"
    friction: Literal["bristle", "bristle_undamped", "johnson", "none"] = "bristle"
    self_contact: bool = True
    geometry: Literal["closest_point", "faces"] = "closest_point"
    net_stiffness_factor: float = field(default=0.1, metadata=POSITIVE)
    # what the factor divides (docs/model.md §7): the net nodes' Young's modulus inside Eq. 13,
    # or kbar of every contact with a net node
    net_stiffness_reading: Literal["young_modulus", "kbar"] = "young_modulus"
    hertz_exponent: float = field(default=1.5, metadata=POSITIVE)
    # m; unset: LINEAR_DELTA_MAX of the stiffness reading
    linear_delta_max: float | None = field(default=None, metadata=POSITIVE)
    linear_damping_ratio: float = field(default=0.106, metadata=NON_NEGATIVE)
    velocity_threshold: float = field(default=0.001, metadata=POSITIVE)  # v_d, m/s
    onset_tolerance: float = field(default=1e-4, metadata=POSITIVE)  # of the node radius
    tunnelling: Literal["error", "warn"] = "error"

    def __post_init__(self):
        if self.linear_delta_max is None:
            object.__setattr__(self, "linear_delta_max",
                               LINEAR_DELTA_MAX[self.net_stiffness_reading])


class OptionTable(NamedTuple):
    """A table of method options under ``[integrator]``: the methods it applies to, and what
    the other methods do instead."""

    methods: tuple[str, ...]
    otherwise: str


# [integrator.<name>]: dopri5-rkc is dopri5 plus the damping sub-flow, and scipy's RK45 is also
# Dormand-Prince 5(4) (it reads rtol and atol; its error norm is always RMS, reference.py)
OPTION_TABLES: dict[str, OptionTable] = {
    "dopri5": OptionTable(("dopri5", "dopri5-rkc", "imex", "scipy"),
                          "method 'semi-implicit' takes fixed steps without error control "
                          "(set integrator.semi_implicit.time_step)"),
    "semi_implicit": OptionTable(("semi-implicit",),
                                 "the adaptive methods choose their own steps (bound them "
                                 "with integrator.max_step)"),
}


def _option(table: str, default, check=None):
    """A field of ``IntegratorConfig`` written under ``[integrator.<table>]``."""
    return field(default=default, metadata={**(check or {}), "table": table})


@dataclass(frozen=True)
class IntegratorConfig:
    """Time integration (docs/model.md §10).

    The options of one method family sit in its own table (:data:`OPTION_TABLES`):
    ``[integrator.dopri5]`` (``rtol``, ``atol``, ``norm``) for ``dopri5``, ``dopri5-rkc``
    and ``scipy``; ``[integrator.semi_implicit]`` (``time_step``, ``contact_resolution``) for
    ``semi-implicit``. An option of a table that does not apply to the chosen method is
    refused unless it keeps its default. The object holds them all as flat attributes
    (``integrator.rtol``); the flat keys of earlier versions (``integrator.rtol = 1e-7``) are
    still read, with a :class:`ScenarioDeprecationWarning`.
    """

    method: Literal["dopri5", "dopri5-rkc", "semi-implicit", "imex", "scipy"] = "dopri5"
    # the fixed step (s); default 1 / omega_max, half the threads' stability bound
    # (kernels/semi_implicit.py)
    time_step: float | None = _option("semi_implicit", None, POSITIVE)
    # h (omega + c / m) of the stiffest contact, < 2 for stability
    contact_resolution: float = _option("semi_implicit", 0.25, _check(
        lambda v: 0 < v < 2, "a number in (0, 2)"))
    rtol: float = _option("dopri5", 1e-6, POSITIVE)
    atol: float = _option("dopri5", 1e-6, POSITIVE)
    norm: Literal["max", "rms"] = _option("dopri5", "max")
    # thread forces, the damping sub-flow's stages and velocity Verlet's passes on all cores
    # (numba threads) for nets of 8000 threads or more; off by default: on a machine whose
    # cores are busy with other work it runs ten times slower; "auto": on where the process
    # may use at least 4 cores (model/system.py: uses_all_cores; on 2 it gained nothing)
    parallel: bool | Literal["auto"] = False
    # a contact's bristle deflection: tolerance bristle_rtol mu_s F_n / k_t, at least bristle_atol
    bristle_atol: float = field(default=1e-13, metadata=POSITIVE)  # m
    bristle_rtol: float = field(default=1e-4, metadata=NON_NEGATIVE)
    energy_atol: float = field(default=1e-6, metadata=POSITIVE)  # J
    max_step: float = field(default=math.inf, metadata={**POSITIVE, "infinite": True})  # s
    max_displacement_fraction: float = field(default=0.5, metadata=POSITIVE)
    min_step: float = field(default=1e-13, metadata=POSITIVE)  # s


# option name -> its table under [integrator]
_TABLE_OF_OPTION = {f.name: f.metadata["table"] for f in fields(IntegratorConfig)
                 if "table" in f.metadata}


@dataclass(frozen=True)
class OutputConfig:
    """What is sampled, and when: every ``interval`` s, plus finer ``windows``
    ``[[t_start, t_end, interval], ...]``; the final state is always written. ``record`` names
    the sample datasets to write (``["all"]``, or a list such as ``["node_position",
    "thread_tension", "energy"]``; ``time``, ``energy`` and ``momentum`` are always written, as
    the summary needs them). The contact-event log keeps every impact whatever is recorded."""

    interval: float = field(default=0.01, metadata=POSITIVE)
    windows: list[list[float]] = field(default_factory=list)
    record: list[str] = field(default_factory=lambda: ["all"])
    chunk_samples: int = field(default=0, metadata=_check(_non_negative,
                                                          "an integer >= 0 (0: automatic)"))
    event_log_capacity: int = field(default=4096, metadata=_check(_positive, "an integer > 0"))


@dataclass(frozen=True)
class MaterialConfig:
    density: float = field(default=1000.0, metadata=POSITIVE)
    young_modulus: float = field(default=1e9, metadata=POSITIVE)
    shear_modulus: float = field(default=1e9, metadata=POSITIVE)
    poisson_ratio: float = field(default=0.3, metadata=_check(lambda v: -1 < v < 0.5,
                                                              "a number in (-1, 0.5)"))


@dataclass(frozen=True)
class ContactPairConfig:
    materials: list[str] = field(default_factory=list)
    alpha_c: float = field(default=0.05, metadata=NON_NEGATIVE)
    mu_s: float = field(default=0.2, metadata=NON_NEGATIVE)
    mu_k: float | None = field(default=None, metadata=NON_NEGATIVE)  # default mu_s / 1.25
    bristle_stiffness: float = field(default=1.05e8, metadata=POSITIVE)
    bristle_damping: float = field(default=206.0, metadata=NON_NEGATIVE)


@dataclass(frozen=True)
class Scenario:
    """A complete, validated run description."""

    name: str = "unnamed"
    description: str = ""
    duration: float = field(default=1.0, metadata=POSITIVE)  # s
    net: NetConfig = field(default_factory=NetConfig)
    initial: InitialConfig = field(default_factory=InitialConfig)
    environment: EnvironmentConfig = field(default_factory=EnvironmentConfig)
    orbit: OrbitConfig = field(default_factory=OrbitConfig)
    closing: ClosingConfig = field(default_factory=ClosingConfig)
    tether: TetherConfig = field(default_factory=TetherConfig)
    chaser: ChaserConfig = field(default_factory=ChaserConfig)
    applied_forces: list[AppliedForce] = field(default_factory=list)
    debris: list[DebrisConfig] = field(default_factory=list)
    contact: ContactConfig = field(default_factory=ContactConfig)
    integrator: IntegratorConfig = field(default_factory=IntegratorConfig)
    output: OutputConfig = field(default_factory=OutputConfig)
    materials: dict[str, MaterialConfig] = field(default_factory=dict)
    contact_pairs: list[ContactPairConfig] = field(default_factory=list)

    # -- derived data ------------------------------------------------------------------
    def target_index(self) -> int | None:
        """The index among the debris of the capture's target (its closure event and its
        campaign metrics): the first body that is neither the ground nor a rigid chaser
        (``chaser.body``); None without one."""
        chaser = self.chaser.body if self.tether.enabled else None
        return next((k for k, d in enumerate(self.debris)
                     if d.type != "ground" and k != chaser), None)

    def has_shapes(self) -> bool:
        """Whether a sphere, a box or a mesh is among the debris: only such runs compile those
        shapes' contact (the ``shaped`` switch, kernels/steppers/drive.py)."""
        return any(d.type not in ("cylinder", "ground") for d in self.debris)

    def is_extended(self) -> bool:
        """Whether the run uses the capture system's model beyond the paper's net: a sphere, a
        box or a mesh among the debris, a free or prescribed body, the closing mechanism or
        the tether (their lines, the chaser and its thrust). Only such runs compile that code
        (the ``extended`` switch, kernels/steppers/drive.py)."""
        return (self.closing.enabled or self.tether.enabled or self.has_shapes()
                or any(d.motion != "fixed" for d in self.debris))

    def material_table(self) -> dict[str, Material]:
        """Built-in materials updated with the scenario's own."""
        table = dict(BUILTIN_MATERIALS)
        for name, m in self.materials.items():
            table[name] = Material(name, m.density, m.young_modulus, m.shear_modulus,
                                   m.poisson_ratio)
        return table

    def pair_table(self) -> dict[tuple[str, str], ContactPair]:
        """Built-in contact pairs updated with the scenario's own, keyed by :func:`pair_key`."""
        table = {pair_key(*p.materials): p for p in BUILTIN_PAIRS}
        for p in self.contact_pairs:
            mu_k = p.mu_s / 1.25 if p.mu_k is None else p.mu_k
            key = pair_key(*p.materials)
            table[key] = ContactPair(key, p.alpha_c, p.mu_s, mu_k, p.bristle_stiffness,
                                     p.bristle_damping)
        return table

    def to_dict(self) -> dict[str, Any]:
        """Every field as a TOML-like dict, what :func:`from_dict` reads back; the method
        options in their tables, only those that apply to ``integrator.method`` (the others
        keep their defaults, :func:`validate`)."""
        data = _strip_none(asdict(self))
        integrator = data["integrator"]
        for name, table in _TABLE_OF_OPTION.items():
            if name not in integrator:  # time_step None
                continue
            value = integrator.pop(name)
            if self.integrator.method in OPTION_TABLES[table].methods:
                integrator.setdefault(table, {})[name] = value
        return data

    def to_toml(self) -> str:
        return dumps_toml(self.to_dict())


# -- loading -------------------------------------------------------------------------------

def _strip_none(obj):
    if isinstance(obj, dict):
        return {k: _strip_none(v) for k, v in obj.items() if v is not None}
    if isinstance(obj, list):
        return [_strip_none(v) for v in obj]
    return obj


def _type_name(tp) -> str:
    origin = typing.get_origin(tp)
    if origin is Literal:
        return "one of " + ", ".join(repr(a) for a in typing.get_args(tp))
    if tp is float:
        return "a number"
    if tp is int:
        return "an integer"
    if tp is bool:
        return "true or false"
    if tp is str:
        return "a string"
    return str(tp)


def _convert(tp, value, path: str):
    """Convert ``value`` to annotation ``tp`` or raise ScenarioError naming ``path``."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        errors = []
        for arg in typing.get_args(tp):
            if arg is type(None):
                if value is None:
                    return None
                continue
            try:
                return _convert(arg, value, path)
            except ScenarioError as exc:
                errors.append(exc)
        allowed = " or ".join(_type_name(a) for a in typing.get_args(tp) if a is not type(None))
        raise ScenarioError(f"{path} = {value!r} is not allowed: expected {allowed}")
    if origin is Literal:
        choices = typing.get_args(tp)
        if value not in choices:
            raise ScenarioError(f"{path} = {value!r} is not allowed: expected one of "
                                + ", ".join(repr(c) for c in choices))
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ScenarioError(f"{path} = {value!r} is not allowed: expected true or false")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ScenarioError(f"{path} = {value!r} is not allowed: expected an integer")
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ScenarioError(f"{path} = {value!r} is not allowed: expected a number")
        if math.isnan(value):
            raise ScenarioError(f"{path} = nan is not allowed: expected a number")
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise ScenarioError(f"{path} = {value!r} is not allowed: expected a string")
        return value
    if origin is list:
        (item,) = typing.get_args(tp)
        if not isinstance(value, list):
            raise ScenarioError(f"{path} = {value!r} is not allowed: expected a list")
        return [_convert(item, v, f"{path}[{k}]") for k, v in enumerate(value)]
    if origin is dict:
        _, item = typing.get_args(tp)
        if not isinstance(value, dict):
            raise ScenarioError(f"{path} = {value!r} is not allowed: expected a table")
        return {k: _convert(item, v, f"{path}.{k}") for k, v in value.items()}
    if isinstance(tp, type) and hasattr(tp, "__dataclass_fields__"):
        return _build(tp, value, path)
    raise TypeError(f"unsupported annotation {tp} at {path}")  # programming error


def _field_path(path: str, f) -> str:
    """The dotted key of field ``f`` of the table at ``path``, through its option table."""
    return ".".join(p for p in (path, f.metadata.get("table"), f.name) if p)


def _build(cls, data, path: str = ""):
    """``cls`` from the table ``data`` at ``path``: every key known, every value converted and
    checked. A field with a ``table`` in its metadata is read from that sub-table of ``data``
    (``IntegratorConfig.rtol`` from ``[integrator.dopri5]``)."""
    if not isinstance(data, dict):
        raise ScenarioError(f"{path or 'scenario'} = {data!r} is not allowed: expected a table")
    hints = typing.get_type_hints(cls)
    known = {f.name: f for f in fields(cls)}
    tables: dict[str, list[str]] = {}
    for f in known.values():
        if "table" in f.metadata:
            tables.setdefault(f.metadata["table"], []).append(f.name)
    top = [name for name, f in known.items() if "table" not in f.metadata] + list(tables)
    values = {}
    for key, value in data.items():
        where = f"{path}.{key}" if path else key
        if key in tables:
            if not isinstance(value, dict):
                raise ScenarioError(f"{where} = {value!r} is not allowed: expected a table")
            for name in value:
                if name not in tables[key]:
                    raise ScenarioError(f"{where}.{name} is not a known field; allowed: "
                                        + ", ".join(sorted(tables[key])))
            values.update(value)
        elif key in top:
            values[key] = value
        else:
            raise ScenarioError(f"{where} is not a known field; allowed: "
                                + ", ".join(sorted(top)))
    kwargs = {}
    for name, f in known.items():
        where = _field_path(path, f)
        if name not in values:
            if f.default is MISSING and f.default_factory is MISSING:
                raise ScenarioError(f"{where} is missing")
            continue
        value = _convert(hints[name], values[name], where)
        if isinstance(value, float) and math.isinf(value) and not f.metadata.get("infinite"):
            raise ScenarioError(f"{where} = {value!r} is not allowed: expected a finite number")
        check = f.metadata.get("check")
        if check is not None and isinstance(value, (int, float)) and not isinstance(value, bool):
            if not check(value):
                raise ScenarioError(f"{where} = {value!r} is not allowed: expected "
                                    + f.metadata["allowed"])
        kwargs[name] = value
    return cls(**kwargs)


def _vector(path: str, v, unit: bool = False):
    if len(v) != 3 or not all(math.isfinite(x) for x in v):
        raise ScenarioError(f"{path} = {v!r} is not allowed: expected 3 finite numbers")
    if unit and math.sqrt(sum(x * x for x in v)) == 0:
        raise ScenarioError(f"{path} = {v!r} is not allowed: expected a non-zero vector")


def _either(choices) -> str:
    """``'a', 'b' or 'c'``."""
    quoted = [repr(c) for c in choices]
    if len(quoted) == 1:
        return quoted[0]
    return ", ".join(quoted[:-1]) + " or " + quoted[-1]


def _check_actuator(where: str, a: WinchActuator) -> None:
    """An ideal winch (no time constant) takes no control or limit; a commanded tension is
    below the force limit."""
    if not a.actuated():
        for key, value, default in (("control", a.control, "rate"),
                                    ("max_rate", a.max_rate, math.inf),
                                    ("max_force", a.max_force, math.inf)):
            if value != default:
                raise ScenarioError(f"{where}.time_constant = 0 is not allowed with "
                                    f"{where}.{key} = {value!r}: expected a time constant > 0 "
                                    "(s; with 0 the winch is ideal and holds its law's rate "
                                    "whatever the tension)")
    if a.control == "tension" and a.tension >= a.max_force:
        raise ScenarioError(f"{where}.tension = {a.tension!r} is not allowed: expected less "
                            f"than {where}.max_force ({a.max_force!r} N)")


def _check_closing(c: ClosingConfig, node_count: int, materials) -> None:
    """The drawstring's nodes (at least three distinct, each a node of the net), material and
    lengths (the lock length below the natural length)."""
    if not c.enabled:
        return
    # empty: the corner masses, which every square net has
    if c.nodes and (len(set(c.nodes)) < 3 or len(set(c.nodes)) != len(c.nodes)):
        raise ScenarioError(f"closing.nodes = {c.nodes!r} is not allowed: expected at least "
                            "three distinct node numbers (a loop)")
    for k in c.nodes:
        if not 1 <= k <= node_count:
            raise ScenarioError(f"closing.nodes = {c.nodes!r} is not allowed: node {k} is not "
                                f"a node number in 1..{node_count}")
    if c.material not in materials:
        raise ScenarioError(f"closing.material = {c.material!r} is not a known material; "
                            f"allowed: {', '.join(sorted(materials))}")
    if c.length is not None and c.lock_length >= c.length:
        raise ScenarioError(f"closing.lock_length = {c.lock_length!r} is not allowed: expected "
                            f"less than closing.length ({c.length!r})")
    _check_actuator("closing.actuator", c.actuator)


def _check_tether(t: TetherConfig, c: ChaserConfig, materials, debris) -> None:
    """The chaser only with a tether; materials known; the winch's lock length on the side of
    its natural length it moves to; the thrust's vectors, frames and windows; no thrust on a
    prescribed chaser; a rigid chaser's body (:func:`_check_chaser_body`)."""
    if not t.enabled:
        if c != ChaserConfig():
            raise ScenarioError("chaser is not allowed without tether.enabled = true: the "
                                "chaser exists only at the end of its tether")
        return
    for where, name in (("tether.material", t.material), ("chaser.material", c.material)):
        if name not in materials:
            raise ScenarioError(f"{where} = {name!r} is not a known material; allowed: "
                                f"{', '.join(sorted(materials))}")
    if t.winch_length is not None and t.segments < 2:
        raise ScenarioError(f"tether.winch_length = {t.winch_length!r} is not allowed with "
                            f"tether.segments = {t.segments}: expected tether.segments >= 2 "
                            "(with one segment the winch line is the whole tether; leave "
                            "tether.winch_length unset)")
    if t.winch_length is not None and t.winch_length >= t.length:
        raise ScenarioError(f"tether.winch_length = {t.winch_length!r} is not allowed with "
                            f"tether.length = {t.length!r}: expected less than tether.length "
                            "(the other segments share the rest; or leave it unset)")
    winch = t.segment_lengths()[0]
    source = ("tether.winch_length" if t.winch_length is not None
              else "tether.length / tether.segments")
    lock = t.lock_length()
    if (t.winch_rate > 0.0 and lock >= winch) or (t.winch_rate < 0.0 and lock <= winch):
        raise ScenarioError(f"tether.winch_lock_length = {lock!r} is not allowed with "
                            f"tether.winch_rate = {t.winch_rate!r}: expected "
                            f"{'less' if t.winch_rate > 0.0 else 'more'} than the winch "
                            f"segment's natural length, {winch:.4g} m ({source})")
    if t.winch_actuator.control == "tension" and lock >= winch:
        raise ScenarioError(f"tether.winch_lock_length = {lock!r} is not allowed with "
                            "tether.winch_actuator.control = 'tension': expected less than the "
                            f"winch segment's natural length, {winch:.4g} m (the shortest it "
                            "reels in to)")
    _check_actuator("tether.winch_actuator", t.winch_actuator)
    if c.position is not None:
        _vector("chaser.position", c.position)
    _vector("chaser.velocity", c.velocity)
    if c.body is not None:
        _check_chaser_body(c, debris)
    else:
        _vector("chaser.tether_point", c.tether_point)
        if any(c.tether_point):
            raise ScenarioError(f"chaser.tether_point = {c.tether_point!r} is not allowed "
                                "without chaser.body: a point-mass chaser holds its tether at "
                                "its node (expected [0, 0, 0], or set chaser.body)")
    if t.wound_segments:
        _check_wound(t, c, debris)
    for k, f in enumerate(c.thrust):
        _vector(f"chaser.thrust[{k}].force", f.force)
        _vector(f"chaser.thrust[{k}].rate", f.rate)
        _vector(f"chaser.thrust[{k}].point", f.point)
        if c.body is None and (f.frame == "body" or any(f.point)):
            name, value = ("frame", f.frame) if f.frame == "body" else ("point", f.point)
            raise ScenarioError(f"chaser.thrust[{k}].{name} = {value!r} is not allowed without "
                                "chaser.body: a point-mass chaser has no body frame (expected "
                                "frame 'world' or 'tether' and point [0, 0, 0], or set "
                                "chaser.body)")
        if c.body is not None and f.frame == "tether":
            raise ScenarioError(f"chaser.thrust[{k}].frame = 'tether' is not allowed with "
                                "chaser.body: a rigid chaser's own frame is its body's "
                                "(expected 'world' or 'body')")
        for name in ("force", "rate"):
            if f.frame == "tether" and any(getattr(f, name)[1:]):
                raise ScenarioError(f"chaser.thrust[{k}].{name} = {getattr(f, name)!r} is not "
                                    "allowed with frame = 'tether': expected [F, 0, 0], F along "
                                    "the tether from its first node to the chaser")
        if f.end <= f.start:
            raise ScenarioError(f"chaser.thrust[{k}].end = {f.end} is not allowed: expected a "
                                f"time > start ({f.start})")
    if c.motion == "prescribed" and c.thrust:
        raise ScenarioError("chaser.thrust is not allowed with chaser.motion = 'prescribed': "
                            "a prescribed chaser moves at its velocity whatever acts on it "
                            "(expected no thrust, or motion = 'free')")


def _check_chaser_body(c: ChaserConfig, debris) -> None:
    """A rigid chaser (``chaser.body = k``): ``debris[k]`` exists and is a body (not the
    ground); the point-mass chaser's own fields are left as they are; thrust only on a free
    body."""
    k = c.body
    if k >= len(debris):
        raise ScenarioError(f"chaser.body = {k} is not allowed: expected the index of a "
                            f"[[debris]] entry, 0 to {len(debris) - 1} (0-based)"
                            if debris else f"chaser.body = {k} is not allowed: the scenario "
                            "has no [[debris]] entry to be the chaser")
    if debris[k].type == "ground":
        raise ScenarioError(f"chaser.body = {k} is not allowed: debris[{k}] is the ground "
                            "(expected a body: cylinder, sphere, box or mesh)")
    _vector("chaser.tether_point", c.tether_point)
    default = ChaserConfig()
    for name in ("mass", "material", "position", "velocity", "motion"):
        if getattr(c, name) != getattr(default, name):
            raise ScenarioError(f"chaser.{name} = {getattr(c, name)!r} is not allowed with "
                                f"chaser.body: the rigid chaser's {name} is debris[{k}]'s "
                                "(set it there)")
    if c.thrust and debris[k].motion != "free":
        raise ScenarioError(f"chaser.thrust is not allowed with chaser.body = {k}: debris[{k}] "
                            f"is {debris[k].motion!r} (expected motion = 'free', or no "
                            "thrust)")


def _check_wound(t: TetherConfig, c: ChaserConfig, debris) -> None:
    """A wound tether (``tether.wound_segments``): on a rigid chaser that is a cylinder, its
    tether point on the drum's curved surface, at least one segment left free to reach the net,
    and segments no longer than the drum's radius (a chord of at most 60 deg). Whether the
    wound turns fit the drum's height is checked where the layout is made (``model/tether.py:
    wound_layout``), once the tether nodes' radii are known."""
    n = t.wound_segments
    if c.body is None or debris[c.body].type != "cylinder":
        raise ScenarioError(f"tether.wound_segments = {n} is not allowed: a tether starts wound "
                            "only on a rigid chaser that is a cylinder (expected chaser.body "
                            "naming a [[debris]] entry of type 'cylinder', or wound_segments = 0)")
    if n >= t.segments:
        raise ScenarioError(f"tether.wound_segments = {n} is not allowed: expected 0 to "
                            f"{t.segments - 1} (tether.segments - 1), so that at least one "
                            "segment runs free to the net")
    d = debris[c.body]
    rim = math.hypot(c.tether_point[0], c.tether_point[1])
    if abs(rim - d.radius) > 1e-6 * d.radius or abs(c.tether_point[2]) > d.height / 2.0:
        raise ScenarioError(f"chaser.tether_point = {c.tether_point!r} is not allowed with "
                            f"tether.wound_segments = {n}: expected a point on debris"
                            f"[{c.body}]'s curved surface, at {d.radius!r} m from its axis "
                            f"(body frame z) and within {d.height / 2.0!r} m of its middle")
    winch, segment = t.segment_lengths()
    if max(winch, segment) > d.radius:
        raise ScenarioError(f"tether.wound_segments = {n} is not allowed with segments of "
                            f"{max(winch, segment):.4g} m (tether.length, tether.segments, "
                            f"tether.winch_length) on a drum of radius {d.radius!r} m: expected "
                            "segments no longer than the drum's radius")


def _check_orbit(o: OrbitConfig) -> None:
    """One of ``altitude`` and ``mean_motion``; Hill's axes orthogonal directions."""
    if o.altitude is not None and o.mean_motion is not None:
        raise ScenarioError(f"orbit.mean_motion = {o.mean_motion!r} is not allowed with "
                            f"orbit.altitude = {o.altitude!r}: give one of the two")
    if o.j2 and o.altitude is None:
        raise ScenarioError("orbit.j2 = true needs orbit.altitude (m): J2's terms depend on the "
                            "reference orbit's radius, which orbit.mean_motion alone does not "
                            "give" + (f" (orbit.mean_motion = {o.mean_motion!r})"
                                      if o.mean_motion is not None else ""))
    if not 0.0 <= o.inclination_deg <= 180.0:
        raise ScenarioError(f"orbit.inclination_deg = {o.inclination_deg!r} is not allowed: "
                            "expected a number in [0, 180] (degrees)")
    if o.inclination_deg != 0.0 and not o.j2:
        raise ScenarioError(f"orbit.inclination_deg = {o.inclination_deg!r} is not allowed "
                            "with orbit.j2 = false: the inclination enters only J2's terms "
                            "(set orbit.j2 = true, or leave the inclination out)")
    _vector("orbit.origin", o.origin)
    _vector("orbit.radial", o.radial, unit=True)
    _vector("orbit.along_track", o.along_track, unit=True)
    r, t = (math.sqrt(sum(x * x for x in v)) for v in (o.radial, o.along_track))
    cosine = sum(a * b for a, b in zip(o.radial, o.along_track)) / (r * t)
    if abs(cosine) > 1e-9:
        raise ScenarioError(f"orbit.along_track = {o.along_track!r} is not allowed: expected a "
                            f"direction orthogonal to orbit.radial = {o.radial!r} (their "
                            f"cosine is {cosine:.3g})")


def _check_shape(k: int, d: DebrisConfig) -> None:
    """The shape's fields of ``debris[k]``: a box's ``size``, a mesh's file (loaded and
    checked here, so that a bad mesh stops the run before any work), ``x_axis``."""
    where = f"debris[{k}]"
    if (d.size is not None) != (d.type == "box"):
        raise ScenarioError(f"{where}.size is " + (
            "needed with type = 'box': its edge lengths [x, y, z] in m" if d.size is None else
            f"not allowed with type = {d.type!r}: only a box has a size"))
    if d.size is not None and (len(d.size) != 3 or not all(
            isinstance(v, (int, float)) and math.isfinite(v) and v > 0 for v in d.size)):
        raise ScenarioError(f"{where}.size = {d.size!r} is not allowed: expected 3 positive "
                            "edge lengths [x, y, z] in m")
    if (d.mesh is not None) != (d.type == "mesh"):
        raise ScenarioError(f"{where}.mesh is " + (
            "needed with type = 'mesh': a file (STL, OBJ, PLY, ...) or 'builtin:NAME'"
            if d.mesh is None else f"not allowed with type = {d.type!r}"))
    if d.x_axis is not None:
        _vector(f"{where}.x_axis", d.x_axis, unit=True)
        a = [v / math.hypot(*d.axis) for v in d.axis]
        x = [v / math.hypot(*d.x_axis) for v in d.x_axis]
        if abs(sum(p * q for p, q in zip(a, x))) > 1.0 - 1e-6:
            raise ScenarioError(f"{where}.x_axis = {d.x_axis!r} is not allowed: expected a "
                                f"direction not along {where}.axis = {d.axis!r}")
    if d.type == "mesh":
        from . import shapes

        try:
            shapes.load_mesh(d)
        except ScenarioError as exc:
            raise ScenarioError(f"{where}.mesh = {exc}") from None


def _check_body(k: int, d: DebrisConfig) -> None:
    """The motion's fields of ``debris[k]``: what each motion needs, and nothing it would
    ignore; a mass and an inertia that a body can have."""
    where = f"debris[{k}]"
    _check_shape(k, d)
    given = [name for name in ("mass", "density", "wall_thickness", "inertia",
                               "principal_moments", "principal_axes")
             if getattr(d, name) is not None]
    if d.type == "ground" and d.motion != "fixed":
        raise ScenarioError(f"{where}.motion = {d.motion!r} is not allowed for the ground: "
                            "expected 'fixed'")
    if d.motion != "free" and given:
        raise ScenarioError(f"{where}.{given[0]} is not allowed with {where}.motion = "
                            f"{d.motion!r}: only a 'free' body has a mass")
    moving = any(v != 0.0 for v in (*d.velocity, *d.angular_velocity)) or \
        d.tumble_rate_deg_s is not None
    if d.motion == "fixed" and moving:
        raise ScenarioError(f"{where}: a velocity, angular_velocity or tumble_rate_deg_s is not "
                            f"allowed with {where}.motion = 'fixed': expected 'free' or "
                            "'prescribed'")
    if (d.tumble_rate_deg_s is None) != (d.tumble_axis is None):
        raise ScenarioError(f"{where}.tumble_rate_deg_s and {where}.tumble_axis go together: "
                            "give both or neither")
    if d.tumble_axis is not None:
        if any(v != 0.0 for v in d.angular_velocity):
            raise ScenarioError(f"{where}.angular_velocity is not allowed with "
                                f"{where}.tumble_rate_deg_s: give one of the two")
        if len(d.tumble_axis) != 3 or not math.hypot(*d.tumble_axis) > 0.0:
            raise ScenarioError(f"{where}.tumble_axis = {d.tumble_axis!r} is not allowed: "
                                "expected a non-zero vector of 3 numbers")
    if d.motion != "free":
        return
    if (d.mass is None) == (d.density is None):
        raise ScenarioError(f"{where}.motion = 'free' needs its mass: give {where}.mass (kg) or "
                            f"{where}.density (kg/m^3), one of the two")
    thinnest = {"cylinder": lambda: min(2.0 * d.radius, d.height),
                "sphere": lambda: 2.0 * d.radius, "box": lambda: min(d.size),
                "mesh": lambda: math.inf}[d.type]()
    if d.wall_thickness is not None and 2.0 * d.wall_thickness >= thinnest:
        raise ScenarioError(f"{where}.wall_thickness = {d.wall_thickness!r} is not allowed: "
                            "expected a thin wall, less than half the body's thinnest "
                            f"dimension ({thinnest:g} m)")
    import numpy as np

    if d.principal_axes is not None and d.principal_moments is None:
        raise ScenarioError(f"{where}.principal_axes needs {where}.principal_moments")
    if d.principal_moments is not None:
        if d.inertia is not None:
            raise ScenarioError(f"{where}.principal_moments is not allowed with {where}.inertia:"
                                " give one of the two")
        m = np.asarray(d.principal_moments, dtype=float)
        if m.shape != (3,) or not np.all(np.isfinite(m)):
            raise ScenarioError(f"{where}.principal_moments = {d.principal_moments!r} is not "
                                "allowed: expected 3 numbers (kg m^2)")
        if d.principal_axes is not None:
            a = np.asarray(d.principal_axes, dtype=float)
            if a.shape != (3, 3) or not np.all(np.isfinite(a)) or not np.allclose(
                    a @ a.T, np.eye(3), atol=1e-9):
                raise ScenarioError(f"{where}.principal_axes = {d.principal_axes!r} is not "
                                    "allowed: expected three orthogonal unit vectors (rows, "
                                    "body frame)")
    name, given_inertia = ("principal_moments", d.principal_moments) \
        if d.principal_moments is not None else ("inertia", d.inertia)
    if given_inertia is not None:
        from .rigid import given_inertia as matrix

        i = matrix(d) if name == "principal_moments" else np.asarray(d.inertia, dtype=float)
        if i.shape != (3, 3) or not np.all(np.isfinite(i)) or not np.allclose(i, i.T):
            raise ScenarioError(f"{where}.inertia = {d.inertia!r} is not allowed: expected a "
                                "symmetric 3 x 3 matrix (kg m^2, body frame)")
        p = np.linalg.eigvalsh(i)
        if p[0] <= 0.0 or p[2] > p[0] + p[1] * (1.0 + 1e-12):
            raise ScenarioError(f"{where}.{name} = {given_inertia!r} is not allowed: its "
                                f"principal moments {p.tolist()} must be positive and each at "
                                "most the sum of the other two")


def validate(s: Scenario) -> Scenario:
    """Cross-field checks: vectors, materials, contact pairs, node numbers, the method's
    options and contact, recorded datasets, windows."""
    for p in ("initial.center", "initial.corner_mass_velocity", "initial.velocity",
              "environment.gravity"):
        sec, name = p.split(".")
        _vector(p, getattr(getattr(s, sec), name))
    _check_orbit(s.orbit)
    mats = s.material_table()
    allowed = ", ".join(sorted(mats))
    for where, name in (("net.material", s.net.material),
                        ("net.corner_material", s.net.corner_material),
                        *((f"debris[{k}].material", d.material) for k, d in enumerate(s.debris))):
        if name not in mats:
            raise ScenarioError(f"{where} = {name!r} is not a known material; allowed: {allowed}"
                                " (or define it under [materials])")
    for k, p in enumerate(s.contact_pairs):
        if len(p.materials) != 2 or any(m not in mats for m in p.materials):
            raise ScenarioError(f"contact_pairs[{k}].materials = {p.materials!r} is not allowed: "
                                f"expected two known materials ({allowed})")
    node_count = s.net.sizes()[0]
    _check_closing(s.closing, node_count, mats)
    _check_tether(s.tether, s.chaser, mats, s.debris)
    if s.tether.enabled and s.tether.winch_trigger == "closing_locked" and not s.closing.enabled:
        raise ScenarioError("tether.winch_trigger = 'closing_locked' is not allowed without "
                            "closing.enabled = true: the drawstring never locks")
    for k, f in enumerate(s.applied_forces):
        _vector(f"applied_forces[{k}].force", f.force)
        _vector(f"applied_forces[{k}].rate", f.rate)
        if f.node > node_count:
            raise ScenarioError(f"applied_forces[{k}].node = {f.node} is not allowed: expected "
                                f"a node number in 1..{node_count}")
        if f.end <= f.start:
            raise ScenarioError(f"applied_forces[{k}].end = {f.end} is not allowed: expected "
                                f"a time > start ({f.start})")
    pairs = s.pair_table()
    bodies = {s.net.material, s.net.corner_material}
    for k, d in enumerate(s.debris):
        _vector(f"debris[{k}].center", d.center)
        _vector(f"debris[{k}].axis", d.axis, unit=True)
        _vector(f"debris[{k}].velocity", d.velocity)
        _vector(f"debris[{k}].angular_velocity", d.angular_velocity)
        _check_body(k, d)
        for m in sorted(bodies):
            if pair_key(m, d.material) not in pairs:
                raise ScenarioError(f"debris[{k}].material = {d.material!r}: no contact "
                                    f"properties for the pair ({m}, {d.material}); add a "
                                    "[[contact_pairs]] entry")
    if s.contact.self_contact:
        for a in sorted(bodies):
            for b in sorted(bodies):
                if pair_key(a, b) not in pairs:
                    raise ScenarioError(f"contact.self_contact = true: no contact properties "
                                        f"for the pair ({a}, {b}); add a [[contact_pairs]] entry")
    if s.integrator.max_step < s.integrator.min_step:
        raise ScenarioError(f"integrator.max_step = {s.integrator.max_step!r} is not allowed: "
                            "expected a number >= integrator.min_step "
                            f"({s.integrator.min_step!r})")
    method = s.integrator.method
    for f in fields(IntegratorConfig):
        table = OPTION_TABLES.get(f.metadata.get("table"))
        value = getattr(s.integrator, f.name)
        if table is not None and method not in table.methods and value != f.default:
            raise ScenarioError(
                f"{_field_path('integrator', f)} = {value!r} is not allowed with "
                f"integrator.method = {method!r}: [integrator.{f.metadata['table']}] applies "
                f"only to integrator.method = {_either(table.methods)}; {table.otherwise}")
    if method == "scipy" and (s.debris or s.contact.self_contact):
        given = (["debris"] if s.debris else []) + (
            ["contact.self_contact = true"] if s.contact.self_contact else [])
        raise ScenarioError(
            "integrator.method = 'scipy' is not allowed with " + " and ".join(given)
            + ": scipy's RK45 runs only without contact (no debris, contact.self_contact = "
            "false; contact memory needs the compiled stepper); with contact use 'dopri5', "
            "'dopri5-rkc', 'semi-implicit' or 'imex'")
    for name in s.output.record:
        if name != "all" and name not in SAMPLE_FIELDS:
            raise ScenarioError(f"output.record: {name!r} is not a sample dataset; allowed: "
                                "all, " + ", ".join(SAMPLE_FIELDS))
    for k, w in enumerate(s.output.windows):
        if len(w) != 3 or not (0 <= w[0] < w[1]) or w[2] <= 0:
            raise ScenarioError(f"output.windows[{k}] = {w!r} is not allowed: expected "
                                "[t_start, t_end, interval] with 0 <= t_start < t_end, "
                                "interval > 0")
    return s


def _set_path(data: dict, key: str, value) -> None:
    """Set ``data[key]`` for a dotted key; list items by index, ``debris.0.center.0`` or, as
    campaign files write it, ``debris.0.center[0]``."""
    parts = re.sub(r"\[(\d+)\]", r".\1", key).split(".")
    node = data
    for depth, part in enumerate(parts[:-1]):
        where = ".".join(parts[: depth + 1])
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise ScenarioError(f"override {key!r}: {where} is not an index of the list "
                                    f"(0..{len(node) - 1})")
            node = node[int(part)]
            continue
        if not isinstance(node, dict):
            raise ScenarioError(f"override {key!r}: {'.'.join(parts[:depth])} is a value, "
                                "not a table")
        if part not in node:
            node[part] = {}
        node = node[part]
    last = parts[-1]
    if not isinstance(node, (dict, list)):
        raise ScenarioError(f"override {key!r}: {'.'.join(parts[:-1])} is a value, not a table")
    if isinstance(node, list):
        if not last.isdigit() or int(last) >= len(node):
            raise ScenarioError(f"override {key!r}: not an index of the list")
        node[int(last)] = value
    else:
        node[last] = value


def _deprecated_option(name: str) -> str:
    """The key ``integrator.<table>.<name>`` of the flat option ``integrator.<name>`` of
    earlier versions, with a :class:`ScenarioDeprecationWarning` saying so."""
    new = f"integrator.{_TABLE_OF_OPTION[name]}.{name}"
    warnings.warn(f"integrator.{name} is deprecated: write {new} ({name} under "
                  f"[integrator.{_TABLE_OF_OPTION[name]}] in a scenario file)",
                  ScenarioDeprecationWarning)
    return new


def migrate_key(key: str) -> str:
    """``key`` in the current form: a flat method option ``integrator.rtol`` of earlier
    versions becomes ``integrator.dopri5.rtol`` (with a :class:`ScenarioDeprecationWarning`);
    any other key is returned as it is."""
    section, _, name = key.partition(".")
    if section == "integrator" and name in _TABLE_OF_OPTION:
        return _deprecated_option(name)
    return key


def _migrate_options(data: dict) -> None:
    """Move the flat method options of ``data["integrator"]`` (earlier versions) into their
    tables, with a :class:`ScenarioDeprecationWarning` each; refuse one given both ways."""
    integrator = data.get("integrator")
    if not isinstance(integrator, dict):
        return  # _build says what is wrong
    for name in [k for k in integrator if k in _TABLE_OF_OPTION]:
        new = _deprecated_option(name)
        table = integrator.setdefault(_TABLE_OF_OPTION[name], {})
        if not isinstance(table, dict):
            return  # _build says what is wrong
        if name in table:
            raise ScenarioError(f"integrator.{name} and {new} are both given: keep {new}")
        table[name] = integrator.pop(name)


# the default integrator.method of a net whose threads are chains (net.thread_segments > 1):
# as accurate as dopri5 in the events, energies and the spread of a capture, and 3x (n = 2) to
# 5x (n = 3) faster on the paper's (docs/integrators.md, "Chained nets")
CHAINED_NET_METHOD = "dopri5-rkc"


def from_dict(data: dict, overrides: dict[str, Any] | None = None) -> Scenario:
    """Build and validate a scenario from a TOML-like dictionary plus dotted overrides. A
    scenario that names no ``integrator.method`` gets ``dopri5``, or
    :data:`CHAINED_NET_METHOD` where ``net.thread_segments > 1``."""
    data = copy.deepcopy(data)
    _migrate_options(data)
    for key, value in (overrides or {}).items():
        _set_path(data, migrate_key(key), value)
    net, integrator = data.get("net"), data.get("integrator", {})
    segments = net.get("thread_segments", 1) if isinstance(net, dict) else 1
    if (isinstance(segments, int) and segments > 1 and isinstance(integrator, dict)
            and "method" not in integrator):
        data["integrator"] = {**integrator, "method": CHAINED_NET_METHOD}
    return validate(_build(Scenario, data))


def builtin_names() -> list[str]:
    """Names of the scenarios shipped with the package."""
    root = resources.files("tethernet") / "scenarios"
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".toml"))


def builtin_path(name: str):
    return resources.files("tethernet") / "scenarios" / f"{name}.toml"


def load_scenario(source: str | Path | Scenario | dict,
                  overrides: dict[str, Any] | None = None) -> Scenario:
    """Load a scenario from a built-in name, a TOML path, a dict or a Scenario.

    Raises
    ------
    ScenarioError
        On any bad field, before any work starts.
    """
    if isinstance(source, Scenario):
        return from_dict(source.to_dict(), overrides)
    if isinstance(source, dict):
        return from_dict(source, overrides)
    text_source = str(source)
    if text_source in builtin_names():
        text = builtin_path(text_source).read_text()
    else:
        path = Path(text_source)
        if not path.is_file():
            raise ScenarioError(f"scenario {text_source!r} is neither a built-in scenario ("
                                + ", ".join(builtin_names()) + ") nor a TOML file")
        text = path.read_text()
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"scenario {text_source!r}: invalid TOML: {exc}") from exc
    if text_source not in builtin_names():
        _resolve_meshes(data, Path(text_source).resolve().parent)
    return from_dict(data, overrides)


def _resolve_meshes(data: dict, folder: Path) -> None:
    """Make every debris' relative ``mesh`` path relative to the scenario file's ``folder``
    (absolute, so that the results file's scenario finds it from anywhere)."""
    debris = data.get("debris")
    for d in debris if isinstance(debris, list) else []:
        m = d.get("mesh") if isinstance(d, dict) else None
        if isinstance(m, str) and not m.startswith("builtin:") and not Path(m).is_absolute():
            d["mesh"] = str(folder / m)


def parse_override(item: str) -> tuple[str, Any]:
    """Parse ``KEY=VALUE`` with VALUE read as a TOML value (strings may be bare)."""
    if "=" not in item:
        raise ScenarioError(f"override {item!r} is not allowed: expected KEY=VALUE")
    key, text = item.split("=", 1)
    key, text = key.strip(), text.strip()
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        value = text
    return key, value


# -- writing -------------------------------------------------------------------------------

def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(type(v))


def dumps_toml(data: dict, prefix: str = "") -> str:
    """Write a nested dict (tables, arrays of tables, scalars, lists) as TOML."""
    lines, tables = [], []
    for k, v in data.items():
        if isinstance(v, dict):
            tables.append((k, v))
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            tables.append((k, v))
        elif isinstance(v, list) and not v and k in ("applied_forces", "debris",
                                                      "contact_pairs"):
            continue
        else:
            lines.append(f"{k} = {_toml_value(v)}")
    out = "\n".join(lines)
    for k, v in tables:
        name = f"{prefix}{k}"
        if isinstance(v, dict):
            body = dumps_toml(v, prefix=f"{name}.").rstrip()
            out += f"\n\n[{name}]\n{body}"
        else:
            for item in v:
                out += f"\n\n[[{name}]]\n{dumps_toml(item, prefix=f'{name}.').rstrip()}"
    return out.strip() + "\n"
