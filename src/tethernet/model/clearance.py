"""Where two bodies pass through each other (docs/model.md §14.9).

Contact between two bodies is not modelled: a rigid chaser, a target, a free body and the
ground pass through one another as if the other were not there. So that a run never shows
such a motion as if it were physical, :func:`overlap_notes` looks for it in the samples and
the run summary's ``message`` names every pair that interpenetrates, from when and how deep.

Each body's surface is sampled (:func:`surface_samples`: its surface's vertices, subdivided
until no edge is longer than a tenth of the body's reach), and every sample point of one body
is tested against the other's solid by its signed distance (:func:`signed_distance`: exact
for the cylinder, the sphere, the box and the ground; for a mesh, the distance to its nearest
triangle, negative inside by the winding number). So an overlap is found once a sample point
of one body is inside the other, which every overlap deeper than about the sample spacing
makes happen; a shallower one, an edge through an edge between the points, may go unseen.
"""

from __future__ import annotations

import time
from typing import NamedTuple

import numpy as np

from .rigid import orientation_of, rotation_matrix
from .scenario import DebrisConfig, Scenario
from .shapes import load_mesh, reach, surface, winding_number

# an overlap deeper than this (m) is reported: a body resting on another touches at 0
DEPTH_TOLERANCE = 1e-6
# the test's wall-time budget (s): past it, the samples after are left untested, and said so
TIME_BUDGET = 5.0
# the meshes' nearest-triangle queries (trimesh objects with their trees), by load_mesh's
# cached Mesh (held here, so that its id stays its own)
_QUERIES: dict[int, tuple] = {}


class Overlap(NamedTuple):
    """Bodies ``a`` and ``b`` (0-based debris indices) interpenetrate from sample time
    ``first`` (s), ``depth`` (m) deep at most, at ``deepest`` (s)."""

    a: int
    b: int
    first: float
    depth: float
    deepest: float


def surface_samples(d: DebrisConfig) -> np.ndarray:
    """Points on ``d``'s surface, body frame (m): its surface's vertices (``shapes.surface``)
    subdivided until every edge is at most a tenth of its reach, those of the sphere and of the
    cylinder's side put back on the curved surface (the views' facets cut inside it); none for
    the ground."""
    import trimesh

    if d.type == "ground":
        return np.zeros((0, 3))
    points, triangles = surface(d)
    vertices, _ = trimesh.remesh.subdivide_to_size(points, triangles, max_edge=reach(d) / 10.0)
    p = np.unique(np.asarray(vertices, float), axis=0)
    if d.type == "sphere":
        p *= d.radius / np.linalg.norm(p, axis=1)[:, None]
    elif d.type == "cylinder":
        side = np.abs(p[:, 2]) < d.height / 2.0
        p[side, :2] *= d.radius / np.hypot(p[side, 0], p[side, 1])[:, None]
    return p


def signed_distance(d: DebrisConfig, p: np.ndarray) -> np.ndarray:
    """The signed distance (m) of the points ``p`` (body frame, (k, 3)) from ``d``'s solid:
    negative inside. The cylinder (axis z): ``min(max(e_r, e_z), 0) + |max((e_r, e_z), 0)|``,
    ``e_r = sqrt(x^2 + y^2) - R``, ``e_z = |z| - H/2``; the sphere ``|p| - R``; the box the
    same with its half edges; the ground ``z`` (the half-space below its plane); a mesh the
    distance to its nearest triangle (trimesh), negative where its winding number is 1."""
    if d.type == "ground":
        return p[:, 2].copy()
    if d.type == "sphere":
        return np.linalg.norm(p, axis=1) - d.radius
    if d.type in ("cylinder", "box"):
        if d.type == "cylinder":
            e = np.c_[np.hypot(p[:, 0], p[:, 1]) - d.radius, np.abs(p[:, 2]) - d.height / 2.0]
        else:
            e = np.abs(p) - 0.5 * np.asarray(d.size, float)
        return (np.minimum(e.max(axis=1), 0.0)
                + np.linalg.norm(np.maximum(e, 0.0), axis=1))
    distance = _mesh_distance(d, p)
    return np.where(_inside_mesh(d, p), -distance, distance)


def _inside_mesh(d: DebrisConfig, p: np.ndarray) -> np.ndarray:
    """Where the points ``p`` (body frame) lie inside ``d``'s mesh: its winding number 1."""
    return winding_number(p, load_mesh(d).triangles) > 0.5


def _mesh_distance(d: DebrisConfig, p: np.ndarray) -> np.ndarray:
    """The distance (m) of the points ``p`` (body frame) from ``d``'s mesh's nearest triangle
    (trimesh's query, made once per mesh)."""
    import trimesh

    m = load_mesh(d)
    if id(m) not in _QUERIES:
        _QUERIES[id(m)] = (m, trimesh.Trimesh(m.vertices, m.faces, process=False))
    return trimesh.proximity.closest_point(_QUERIES[id(m)][1], p)[1]


def penetration(d: DebrisConfig, p: np.ndarray) -> float:
    """How deep the deepest of the points ``p`` (body frame) lies inside ``d``'s solid (m; 0
    where none is inside): ``max(0, -min signed_distance)``, a mesh's nearest-triangle query
    made for the points inside it only (by the winding number)."""
    if d.type != "mesh":
        return max(0.0, float(-signed_distance(d, p).min()))
    inside = p[_inside_mesh(d, p)]
    return float(_mesh_distance(d, inside).max()) if len(inside) else 0.0


def _poses(s: Scenario, centers, turns) -> tuple[np.ndarray, np.ndarray]:
    """Every debris' centre (S, D, 3) and rotation (S, D, 3, 3) at the samples: the moving
    ones' from ``centers`` and ``turns`` (the samples' ``body_position``, ``body_orientation``;
    None: the start only), the fixed ones' from the scenario."""
    count = 1 if centers is None else len(centers)
    c = np.empty((count, len(s.debris), 3))
    r = np.empty((count, len(s.debris), 3, 3))
    for k, d in enumerate(s.debris):
        if d.motion == "fixed" or centers is None:
            c[:, k] = d.center
            r[:, k] = rotation_matrix(orientation_of(d.axis, d.x_axis))
        else:
            c[:, k] = centers[:, k]
            r[:, k] = [rotation_matrix(q) for q in turns[:, k]]
    return c, r


def _depths(d_a, points, d_b, c_a, r_a, c_b, r_b, deadline: float) -> tuple[np.ndarray, int]:
    """The deepest any of ``d_a``'s surface ``points`` lies inside ``d_b`` at each sample
    (m; 0 where none is), the samples whose bounding spheres are apart skipped and, in the
    others, the points outside ``d_b``'s; and how many samples were tested before the
    ``deadline`` (``time.perf_counter``) passed."""
    out = np.zeros(len(c_a))
    if not len(points):  # the ground: no surface samples
        return out, len(c_a)
    near = (np.einsum("si,si->s", c_b - c_a, r_b[:, :, 2]) > -reach(d_a)
            if d_b.type == "ground"
            else np.linalg.norm(c_a - c_b, axis=1) < reach(d_a) + reach(d_b))
    for k in np.flatnonzero(near):
        if time.perf_counter() > deadline:
            return out, int(k)
        local = (c_a[k] + points @ r_a[k].T - c_b[k]) @ r_b[k]
        if d_b.type != "ground":
            local = local[np.linalg.norm(local, axis=1) <= reach(d_b)]
        if len(local):
            out[k] = penetration(d_b, local)
    return out, len(c_a)


def overlaps(s: Scenario, times: np.ndarray, centers=None, turns=None,
             budget: float = TIME_BUDGET) -> tuple[list[Overlap], float | None]:
    """Every pair of bodies of ``s`` that interpenetrate by more than
    :data:`DEPTH_TOLERANCE` at one of the sample ``times`` (``centers``, ``turns``: the
    samples' ``body_position`` and ``body_orientation``; None: the start only), and the sample
    time from which the test ran out of its ``budget`` of wall time (s; None: every sample
    tested). Pairs of two fixed bodies, and of a fixed body and the ground, are tested at the
    start only."""
    c, r = _poses(s, centers, turns)
    samples = {k: surface_samples(d) for k, d in enumerate(s.debris)}
    deadline = time.perf_counter() + budget
    found, until = [], len(c)
    for a in range(len(s.debris)):
        for b in range(a + 1, len(s.debris)):
            da, db = s.debris[a], s.debris[b]
            rows = (slice(0, 1) if da.motion == "fixed" and db.motion == "fixed"
                    else slice(None))
            ab, tested_ab = _depths(da, samples[a], db, c[rows, a], r[rows, a], c[rows, b],
                                    r[rows, b], deadline)
            ba, tested_ba = _depths(db, samples[b], da, c[rows, b], r[rows, b], c[rows, a],
                                    r[rows, a], deadline)
            if rows == slice(None):
                until = min(until, tested_ab, tested_ba)
            depth = np.maximum(ab, ba)
            hit = np.flatnonzero(depth > DEPTH_TOLERANCE)
            if len(hit):
                deepest = int(np.argmax(depth))
                found.append(Overlap(a, b, float(times[rows][hit[0]]), float(depth[deepest]),
                                     float(times[rows][deepest])))
    return found, (None if until >= len(c) else float(times[until]))


def overlap_notes(s: Scenario, times, centers=None, turns=None,
                  budget: float = TIME_BUDGET) -> list[str]:
    """The run summary's words for :func:`overlaps`: one per pair, and one where the test
    ran out of its time budget."""
    found, until = overlaps(s, times, centers, turns, budget)
    notes = [f"debris[{o.a}] and debris[{o.b}] pass through each other from t = {o.first:.6g} "
             f"s (up to {o.depth:.3g} m deep, at {o.deepest:.6g} s): contact between two "
             "bodies is not modelled, so their motion from then on is not physical"
             for o in found]
    if until is not None:
        notes.append(f"bodies passing through each other were looked for up to t = {until:.6g}"
                     f" s only (the test's {budget:g} s budget ran out)")
    return notes
