"""The catalogue of a run's outputs: every sample dataset, event, contact-event column and
energy term, with its unit and meaning. The results file (``results.py``), the scenario's
``output.record`` check and the figures read them from here.

Shapes are written with ``K`` samples, ``N`` nodes (net nodes, then the four corner masses),
``P`` threads, ``D`` debris, ``L`` lines and ``S`` the segments of the lines with pulley
friction, in numpy's axis order (MATLAB's ``h5read`` returns the reverse). Nodes are numbered
from 1 in every value (``body_a``, the threads' ends); arrays are indexed from 0.

Plain data, standard library only: importing it loads neither numpy nor the kernels.
"""

from __future__ import annotations

from typing import NamedTuple


class EnergyTerm(NamedTuple):
    """One column of the ``energy`` samples."""

    unit: str
    description: str


# in the order of the ``energy`` columns; the work-energy balance of a run is
# kinetic + thread elastic + contact elastic + thread dissipated + contact dissipated
# - external work - bristle reset work, constant in an exact solution (results.energy_total)
ENERGY_TERMS: dict[str, EnergyTerm] = {
    "kinetic": EnergyTerm("J", "kinetic energy of the nodes and the free bodies"),
    "thread elastic": EnergyTerm("J", "elastic energy of the taut threads"),
    "contact elastic": EnergyTerm("J", "elastic energy of the contacts, bristles included"),
    "thread dissipated": EnergyTerm("J", "energy dissipated by the threads' damping since the "
                                         "start"),
    "contact dissipated": EnergyTerm("J", "energy dissipated by the contacts (hysteresis and "
                                          "friction) since the start"),
    "external work": EnergyTerm("J", "work of gravity, the applied forces and the prescribed "
                                     "bodies since the start"),
    "bristle reset work": EnergyTerm("J", "bristle elastic energy put in (or taken out) by the "
                                          "friction model's slip resets since the start"),
}


class SampleField(NamedTuple):
    """One sample dataset, ``/samples/<name>`` of the results file."""

    unit: str
    description: str
    shape: tuple[str | int, ...]  # in K, N, P
    dtype: str                    # numpy type code
    always: bool = False          # written whatever output.record says (the summary needs it)
    debris_only: bool = False     # node-debris contact data: not written without debris


# in the order of the compiled stepper's sample buffer (kernels' ``Samples``)
SAMPLE_FIELDS: dict[str, SampleField] = {
    "time": SampleField("s", "sample time", ("K",), "f8", always=True),
    "node_position": SampleField("m", "node positions", ("K", "N", 3), "f8"),
    "node_velocity": SampleField("m/s", "node velocities", ("K", "N", 3), "f8"),
    "thread_tension": SampleField("N", "thread tension T_p", ("K", "P"), "f8"),
    "node_thread_force": SampleField("N", "magnitude of the resultant thread force on each "
                                          "node", ("K", "N"), "f8"),
    "node_thread_force_peak": SampleField(
        "N", "maximum of node_thread_force over the accepted steps since the previous sample "
             "(no snap is missed between samples)", ("K", "N"), "f8"),
    "contact_force": SampleField(
        "N", "node-debris contact force: normal, tangential t1, tangential t2 (t1 = frame X on "
             "caps and ground, the body axis on the lateral face; t2 = n x t1)",
        ("K", "N", 3), "f8", debris_only=True),
    "friction_state": SampleField("1", "-1 no debris contact, 0 sticking, 1 slipping",
                                  ("K", "N"), "i1", debris_only=True),
    "friction_limit": SampleField("N", "mu F_n of the node's debris contact", ("K", "N"), "f8",
                                  debris_only=True),
    "tangential_velocity": SampleField("m/s", "tangential velocity v_t at the debris contact",
                                       ("K", "N", 3), "f8", debris_only=True),
    "friction_force": SampleField("N", "friction force F_t on the node", ("K", "N", 3), "f8",
                                  debris_only=True),
    "energy": SampleField("J", "energy terms, one column each: " + ", ".join(ENERGY_TERMS),
                          ("K", len(ENERGY_TERMS)), "f8", always=True),
    "momentum": SampleField("kg m/s", "total linear momentum of the nodes and the free bodies",
                            ("K", 3), "f8", always=True),
    "contact_count": SampleField("1", "simultaneous contacts: node-debris, node-node",
                                 ("K", 2), "i8"),
    "body_position": SampleField("m", "each debris' centre (of mass, for a free body)",
                                 ("K", "D", 3), "f8", debris_only=True),
    "body_orientation": SampleField("1", "each debris' orientation quaternion (w, x, y, z), "
                                         "body frame (z: the axis) to world",
                                    ("K", "D", 4), "f8", debris_only=True),
    "body_velocity": SampleField("m/s", "each debris' velocity", ("K", "D", 3), "f8",
                                 debris_only=True),
    "body_angular_velocity": SampleField("rad/s", "each debris' angular velocity, world frame",
                                         ("K", "D", 3), "f8", debris_only=True),
    "line_state": SampleField("m, m, N", "each line's (the closing drawstring's) length, "
                                         "natural length and tension", ("K", "L", 3), "f8"),
    "line_tension": SampleField("N", "each segment's tension of the lines with pulley "
                                     "friction (the drawstring's, from its first node)",
                                ("K", "S"), "f8"),
}


class Event(NamedTuple):
    """One event of a run: a root attribute ``event_<name>`` of the results file, nan (None in
    ``Results.events``) if it did not happen."""

    unit: str
    description: str


# docs/model.md §12; closure and re-opening are measured on the first cylinder of the scenario
EVENTS: dict[str, Event] = {
    "first_contact": Event("s", "first instant a node touches a debris body"),
    "closure": Event("s", "first instant the four corner masses are all within half the "
                          "cylinder's radius of its axis"),
    "reopen": Event("s", "first instant after closure the four corner masses are all farther "
                         "than the cylinder's radius from its axis"),
    "closing_started": Event("s", "the closing mechanism's winches start reeling in"),
    "mouth_closed": Event("s", "first accepted step at which the closing drawstring's length is "
                               "at most closing.closed_length"),
    "closing_locked": Event("s", "the drawstring's natural length reaches closing.lock_length, "
                                 "where it locks"),
}


class ContactEventField(NamedTuple):
    """One column of the contact-event log, ``/contact_events``: one row per contact."""

    unit: str
    description: str
    dtype: str  # numpy type code


CONTACT_EVENT_FIELDS: dict[str, ContactEventField] = {
    "body_a": ContactEventField("node number", "the node in contact", "i8"),
    "body_b": ContactEventField("node number or face code", "the other node (self-contact) or "
                                "-face code (1 top, 2 lateral, 3 bottom, 4 top rim, 5 bottom "
                                "rim, 6 ground, 7 sphere, 8-10 box face, edge, corner, 11-13 "
                                "mesh face, edge, vertex)", "i8"),
    "debris": ContactEventField("index", "the debris body (0-based), -1 for self-contact",
                                "i8"),
    "onset_s": ContactEventField("s", "start of the contact", "f8"),
    "end_s": ContactEventField("s", "end of the contact, nan if still in contact", "f8"),
    "v0": ContactEventField("m/s", "approach speed at the onset", "f8"),
    "restitution": ContactEventField("1", "1 - alpha_c v0", "f8"),
    "exit_speed_ratio": ContactEventField("1", "separation speed / v0", "f8"),
    "peak_normal_force": ContactEventField("N", "largest normal force of the contact", "f8"),
    "peak_time_s": ContactEventField("s", "time of peak_normal_force", "f8"),
    **{f"point_{c}": ContactEventField("m", f"{c} of the contact point in the debris body's "
                                       "frame at the contact's first accepted step (nan for "
                                       "self-contact)", "f8") for c in "xyz"},
}

# the log's columns in one line: the description attribute of /contact_events
CONTACT_EVENT_DOC = "; ".join(f"{name}: {f.description} ({f.unit})"
                              for name, f in CONTACT_EVENT_FIELDS.items())
