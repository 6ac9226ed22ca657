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

from typing import NamedTuple

import numpy as np

from .rigid import orientation_of, rotation_matrix
from .scenario import DebrisConfig, Scenario
from .shapes import load_mesh, reach, surface, winding_number

# an overlap deeper than this (m) is reported: a body resting on another touches at 0
DEPTH_TOLERANCE = 1e-6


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
    import trimesh

    m = load_mesh(d)
    tm = trimesh.Trimesh(m.vertices, m.faces, process=False)
    distance = trimesh.proximity.closest_point(tm, p)[1]
    return np.where(winding_number(p, m.triangles) > 0.5, -distance, distance)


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


def _depths(d_a, points, d_b, c_a, r_a, c_b, r_b) -> np.ndarray:
    """The deepest any of ``d_a``'s surface ``points`` lies inside ``d_b`` at each sample
    (m; 0 where none is), the samples whose bounding spheres are apart skipped."""
    out = np.zeros(len(c_a))
    if not len(points):  # the ground: no surface samples
        return out
    near = (np.einsum("si,si->s", c_b - c_a, r_b[:, :, 2]) > -reach(d_a)
            if d_b.type == "ground"
            else np.linalg.norm(c_a - c_b, axis=1) < reach(d_a) + reach(d_b))
    for k in np.flatnonzero(near):
        world = c_a[k] + points @ r_a[k].T
        inside = -signed_distance(d_b, (world - c_b[k]) @ r_b[k])
        out[k] = max(0.0, float(inside.max()))
    return out


def overlaps(s: Scenario, times: np.ndarray, centers=None, turns=None) -> list[Overlap]:
    """Every pair of bodies of ``s`` that interpenetrate by more than
    :data:`DEPTH_TOLERANCE` at one of the sample ``times`` (``centers``, ``turns``: the
    samples' ``body_position`` and ``body_orientation``; None: the start only). Pairs of two
    fixed bodies, and of a fixed body and the ground, are tested at the start only."""
    c, r = _poses(s, centers, turns)
    samples = {k: surface_samples(d) for k, d in enumerate(s.debris)}
    found = []
    for a in range(len(s.debris)):
        for b in range(a + 1, len(s.debris)):
            da, db = s.debris[a], s.debris[b]
            rows = (slice(0, 1) if da.motion == "fixed" and db.motion == "fixed"
                    else slice(None))
            depth = np.maximum(
                _depths(da, samples[a], db, c[rows, a], r[rows, a], c[rows, b], r[rows, b]),
                _depths(db, samples[b], da, c[rows, b], r[rows, b], c[rows, a], r[rows, a]))
            hit = np.flatnonzero(depth > DEPTH_TOLERANCE)
            if len(hit):
                deepest = int(np.argmax(depth))
                found.append(Overlap(a, b, float(times[rows][hit[0]]), float(depth[deepest]),
                                     float(times[rows][deepest])))
    return found


def overlap_notes(s: Scenario, times, centers=None, turns=None) -> list[str]:
    """The run summary's words for :func:`overlaps`, one per pair."""
    return [f"debris[{o.a}] and debris[{o.b}] pass through each other from t = {o.first:.6g} s "
            f"(up to {o.depth:.3g} m deep, at {o.deepest:.6g} s): contact between two bodies "
            "is not modelled, so their motion from then on is not physical"
            for o in overlaps(s, times, centers, turns)]
