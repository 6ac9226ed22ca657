"""Calibration benches for contact parameters, run through the full simulator.

* :func:`impact` -- one body hits a plane (the debris material) or an identical sphere head-on:
  restitution, peak force, duration and maximum penetration of the single impact.
* :func:`drag` -- the paper's friction check (Section III.C.3): an inner node resting on the
  aluminium ground under gravity, pulled along it by a force rising at a constant rate.

Both build a model of free point bodies (no threads) and run it with the same stepper, contact
memory and event log as a net, so they test the simulator, not a separate implementation.
(The performance benchmarks are ``benchmarks/``, outside the package.)
"""

from __future__ import annotations

import contextlib
import functools
import math
import tempfile
from pathlib import Path
from typing import Any, Literal

import numpy as np

from .model.net import Net, build_net
from .model.scenario import load_scenario
from .model.system import assemble, hertz_stiffness

from .runner import run_model

BODIES = ("inner-node", "corner-mass")
TARGETS = ("plane", "sphere")


@functools.cache
def _paper_scenario():
    """The paper's capture scenario: its net, materials, pairs and contact settings."""
    return load_scenario("capture")


def _paper_body(body: str) -> tuple[float, float, str, bool]:
    """Mass, radius, material and whether it is a net node, of a body of the paper's net."""
    if body not in BODIES:
        raise ValueError(f"body = {body!r} is not allowed: expected one of {', '.join(BODIES)}")
    s = _paper_scenario()
    net = build_net(s.net, s.material_table())
    k = net.nodes_per_side + 1 if body == "inner-node" else net.corner_masses[0]
    return float(net.node_mass[k]), float(net.node_radius[k]), net.node_material[k], \
        body == "inner-node"


def point_bodies(mass, radius, material, net_node) -> Net:
    """A 'net' of free point bodies without threads."""
    mass = np.asarray(mass, dtype=float)
    n = len(mass)
    return Net(nodes_per_side=1, node_count=n, thread_i=np.zeros(0, np.int64),
               thread_j=np.zeros(0, np.int64), thread_rest_length=np.zeros(0),
               thread_stiffness=np.zeros(0), thread_mass=np.zeros(0), node_mass=mass,
               node_material=tuple(material), node_radius=np.asarray(radius, dtype=float),
               deployed_position=np.zeros((n, 3)), is_net_node=np.asarray(net_node, dtype=bool))


def impact(model: str = "hunt_crossley", speed: float = 1.0, body: str = "inner-node",
           against: Literal["plane", "sphere"] = "plane", alpha_c: float | None = None,
           method: str = "dopri5", samples: int = 4000, resolution: float | None = None,
           out: str | Path | None = None) -> dict[str, Any]:
    """One head-on impact at ``speed`` (m/s), integrated by ``method`` and sampled ``samples``
    times (every sample is a stop time, which also bounds a fixed-step method's step; the
    semi-implicit method's ``contact_resolution`` is ``resolution``, if given); returns
    ``restitution`` (separation speed over approach speed), ``peak_force_N``, ``duration_s``,
    ``max_penetration_m`` and the model's nominal ``1 - alpha_c v0``."""
    if against not in TARGETS:
        raise ValueError(f"against = {against!r} is not allowed: expected one of "
                         f"{', '.join(TARGETS)}")
    if not speed > 0:
        raise ValueError(f"speed = {speed!r} is not allowed: expected a number > 0 (m/s)")
    m, r, mat, is_net = _paper_body(body)
    gap = 1e-3 * r
    duration = 20.0 * gap / speed + _impact_time_scale(model, m, r, mat, is_net, speed)
    data: dict[str, Any] = {
        "name": "impact-bench", "duration": duration,
        "net": {"beta": 0.0},
        "contact": {"normal": model, "friction": "none", "self_contact": against == "sphere"},
        "integrator": {"method": method},
        "output": {"interval": duration / samples},
    }
    if resolution is not None:
        data["integrator"]["semi_implicit"] = {"contact_resolution": resolution}
    if alpha_c is not None:
        pair = [mat, "aluminium"] if against == "plane" else [mat, mat]
        data["contact_pairs"] = [{"materials": pair, "alpha_c": alpha_c}]
    if against == "plane":
        data["debris"] = [{"type": "ground", "center": [0.0, 0.0, 0.0], "axis": [0.0, 0.0, 1.0],
                           "material": "aluminium"}]
        bodies = point_bodies([m], [r], [mat], [is_net])
        pos = np.array([[0.0, 0.0, r + gap]])
        vel = np.array([[0.0, 0.0, -speed]])
    else:
        bodies = point_bodies([m, m], [r, r], [mat, mat], [is_net, is_net])
        pos = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 2.0 * r + gap]])
        vel = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, -speed]])
    scenario = load_scenario(data)
    with _folder(out) as folder:
        results = run_model(assemble(scenario, net=bodies, state=(pos, vel)), folder)
        ev = results.contact_events
        z = results.node_position[:, :, 2]
    if len(ev["onset_s"]) == 0:
        raise RuntimeError("impact bench: no contact happened")
    depth = (r - z[:, 0]) if against == "plane" else (2.0 * r - (z[:, 1] - z[:, 0]))
    return {"model": model, "speed_m_s": speed, "body": body, "against": against,
            "restitution": float(ev["exit_speed_ratio"][0]),
            "nominal_restitution": float(ev["restitution"][0]),
            "v0_m_s": float(ev["v0"][0]),
            "peak_force_N": float(ev["peak_normal_force"][0]),
            "duration_s": float(ev["end_s"][0] - ev["onset_s"][0]),
            "max_penetration_m": float(np.max(depth))}


def _impact_time_scale(model, m, r, mat, is_net, speed) -> float:
    """A few times the Hertz impact duration ``2.94 (m^2 / (kbar^2 v))^(1/5)``."""
    s = _paper_scenario()
    mats = s.material_table()
    kbar = hertz_stiffness(r, mats[mat], mats["aluminium"],
                           s.contact.net_stiffness_factor if is_net else 1.0, 1.0,
                           s.contact.net_stiffness_reading)
    return 6.0 * 2.94 * (m * m / (kbar * kbar * speed)) ** 0.2


def drag(friction: str = "bristle", rate: float = 0.05, duration: float | None = None,
         bristle_atol: float | None = None, method: str = "dopri5",
         out: str | Path | None = None) -> dict[str, Any]:
    """The friction check: an inner node resting on the ground (g = 9.81, Hunt-Crossley) pulled
    by a force rising at ``rate`` (N/s) along X, integrated by ``method``.

    Returns ``breakaway_force_N`` (the pull at the first sample where the contact slips),
    ``sliding_force_N`` (``|F_t|`` at the end), ``mu_s_Fn``, ``mu_k_Fn``, and the largest
    ``|F_t| / (mu F_n)`` over the run (Coulomb's bound: <= 1).
    """
    m, r, mat, is_net = _paper_body("inner-node")
    g = 9.81
    s0 = _paper_scenario()
    mats = s0.material_table()
    pair = s0.pair_table()[tuple(sorted((mat, "aluminium")))]
    fn = m * g
    breakaway = pair.mu_s * fn / rate
    duration = 1.5 * breakaway if duration is None else duration
    kbar = hertz_stiffness(r, mats[mat], mats["aluminium"], s0.contact.net_stiffness_factor,
                           1.0, s0.contact.net_stiffness_reading)
    rest_depth = (fn / kbar) ** (1.0 / 1.5)
    data: dict[str, Any] = {
        "name": "drag-bench", "duration": duration, "net": {"beta": 0.0},
        "environment": {"gravity": [0.0, 0.0, -g]},
        "applied_forces": [{"node": 1, "rate": [rate, 0.0, 0.0]}],
        "debris": [{"type": "ground", "center": [0.0, 0.0, 0.0], "axis": [0.0, 0.0, 1.0],
                    "material": "aluminium"}],
        "contact": {"normal": "hunt_crossley", "friction": friction, "self_contact": False},
        "integrator": {"method": method},
        "output": {"interval": duration / 2000.0},
    }
    if method != "semi-implicit":
        # positions to 1e-12 m, far below the node's rest penetration (about 2e-6 m): with the
        # default 1e-6 m the sliding node's normal force rings at +-23 % (docs/notes.md, "The
        # net nodes' contact stiffness"), which the bench is not about
        data["integrator"]["dopri5"] = {"atol": 1e-12}
    if bristle_atol is not None:
        data["integrator"]["bristle_atol"] = bristle_atol
    scenario = load_scenario(data)
    bodies = point_bodies([m], [r], [mat], [is_net])
    state = (np.array([[0.0, 0.0, r - rest_depth]]), np.zeros((1, 3)))
    with _folder(out) as folder:
        results = run_model(assemble(scenario, net=bodies, state=state,
                                     allow_initial_contact=True), folder)
        t = results.time
        slip = results.friction_state[:, 0]
        ft = np.linalg.norm(results.friction_force[:, 0], axis=1)
        limit = results.friction_limit[:, 0]
    first = np.flatnonzero(slip == 1)
    breakaway_force = float(rate * t[first[0]]) if len(first) else math.nan
    ratio = np.where(limit > 0, ft / np.where(limit > 0, limit, 1.0), 0.0)
    return {"friction": friction, "rate_N_s": rate, "breakaway_force_N": breakaway_force,
            "sliding_force_N": float(ft[-1]), "mu_s_Fn": pair.mu_s * fn,
            "mu_k_Fn": pair.mu_k * fn, "max_friction_ratio": float(np.max(ratio)),
            "normal_force_N": fn}


@contextlib.contextmanager
def _folder(out):
    """``out`` as a folder, or a temporary one removed afterwards."""
    if out is not None:
        yield Path(out)
        return
    with tempfile.TemporaryDirectory() as tmp:
        yield Path(tmp)
