"""The debris' shapes (docs/model.md §14.8): their size and reach, their surfaces for the
views, their mass properties, and a triangle mesh's bounding-volume hierarchy for the
compiled node-triangle queries (kernels/geometry.py).

Every shape is given in its body frame: origin at the body's centre (a mesh's centroid: of
its volume, or of its surface for a thin-walled shell), z along ``axis`` and x along
``x_axis`` in the world. A cylinder and a box are centred on the origin, a box's edges along
the frame's axes.

A mesh is read by trimesh (STL, OBJ, PLY, OFF, GLB, ...), in the file's ``mesh_units``, and
checked when it is loaded: it must be closed (watertight), consistently oriented, with its
normals outward (positive volume), and its triangles not degenerate.
"""

from __future__ import annotations

import functools
import math
from importlib import resources
from pathlib import Path
from typing import NamedTuple

import numpy as np

from .scenario import DebrisConfig, ScenarioError

UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001}
BUILTIN_PREFIX = "builtin:"
# triangles per leaf of the hierarchy
LEAF_SIZE = 4


class Mesh(NamedTuple):
    """A closed triangle mesh in its body frame (m), its triangles in the hierarchy's order.

    ``normals[t]`` holds the outward pseudo-normals of triangle ``t``'s seven features (its
    face, its edges ab, bc, ca, its vertices a, b, c): the face's normal, the normalised sum of
    the two faces' normals at an edge, the angle-weighted sum at a vertex (Baerentzen and
    Aanaes 2005), so that the sign of ``(p - q) . n`` at the closest point ``q``'s feature says
    whether ``p`` is inside. The hierarchy's nodes are in depth-first order, ``lo`` and ``hi``
    bounding each node's triangles, ``nodes[k] = (first, count, skip)``: a leaf when
    ``count > 0`` (triangles ``first .. first + count - 1``), else its first child is
    ``k + 1``; ``skip`` is the node after ``k``'s subtree, so that a query walks the tree
    without a stack.
    """

    triangles: np.ndarray   # (T, 3, 3) vertex coordinates
    normals: np.ndarray     # (T, 7, 3)
    lo: np.ndarray          # (B, 3)
    hi: np.ndarray          # (B, 3)
    nodes: np.ndarray       # (B, 3) int64
    vertices: np.ndarray    # (V, 3) for the views
    faces: np.ndarray       # (T, 3) int64 into vertices, for the views (the same order)
    volume: float           # m^3
    area: float             # m^2


def mesh_path(d: DebrisConfig) -> Path:
    """The file of ``d.mesh``: ``builtin:NAME`` is a mesh shipped with the package
    (``tethernet/meshes``), any other a path (made absolute when the scenario is loaded)."""
    if d.mesh.startswith(BUILTIN_PREFIX):
        name = d.mesh[len(BUILTIN_PREFIX):]
        path = Path(str(resources.files("tethernet") / "meshes" / name))
        if not path.is_file():
            shipped = sorted(p.name for p in path.parent.iterdir() if not p.name.startswith("_"))
            raise ScenarioError(f"{d.mesh!r}: no such built-in mesh; allowed: "
                                + ", ".join(BUILTIN_PREFIX + s for s in shipped))
        return path
    return Path(d.mesh)


def _load_trimesh(path: Path, scale: float):
    """The triangle mesh in the file ``path`` (which :func:`load_mesh` has found), scaled."""
    import trimesh

    try:
        tm = trimesh.load(path, force="mesh", process=True)
    except Exception as exc:  # trimesh raises many kinds for a file it cannot read
        raise ScenarioError(f"{str(path)!r}: cannot be read as a triangle mesh "
                            f"({type(exc).__name__}: {exc})") from exc
    if len(tm.faces) == 0:
        raise ScenarioError(f"{str(path)!r}: the file holds no triangles")
    tm.apply_scale(scale)
    return tm


def check_mesh(tm, name: str) -> None:
    """A mesh a node can touch from outside: closed, consistently oriented, outward, no
    degenerate triangle; else a ScenarioError naming ``name`` and the defect."""
    areas = tm.area_faces
    if np.any(areas <= 1e-12 * max(float(areas.max()), 1e-300)):
        bad = int(np.argmin(areas))
        raise ScenarioError(f"{name!r}: triangle {bad} is degenerate (area "
                            f"{areas[bad]:.3g} m^2)")
    if not tm.is_watertight:
        raise ScenarioError(f"{name!r} is not closed: an edge belongs to only one "
                            "triangle (or to more than two); a node could pass through the hole")
    if not tm.is_winding_consistent:
        raise ScenarioError(f"{name!r} is not consistently oriented: neighbouring "
                            "triangles list their shared edge in the same direction")
    if not tm.volume > 0.0:
        raise ScenarioError(f"{name!r} has its normals inward (volume "
                            f"{tm.volume:.4g} m^3): reverse its triangles' winding")


def _pseudo_normals(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    """The seven outward pseudo-normals of every triangle (:class:`Mesh`)."""
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    face = np.cross(b - a, c - a)
    face /= np.linalg.norm(face, axis=1)[:, None]
    # edges: the sum of the two faces' normals (each edge in exactly two triangles)
    edge_keys = np.sort(np.stack([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]], axis=1), axis=2)
    flat = edge_keys.reshape(-1, 2)
    _, inverse = np.unique(flat, axis=0, return_inverse=True)
    inverse = inverse.ravel()
    edge_sum = np.zeros((inverse.max() + 1, 3))
    np.add.at(edge_sum, inverse, np.repeat(face, 3, axis=0))
    edge_n = edge_sum[inverse].reshape(-1, 3, 3)
    # vertices: weighted by each triangle's angle there
    vertex_sum = np.zeros_like(v)
    for k in range(3):
        p, q, r = v[f[:, k]], v[f[:, (k + 1) % 3]], v[f[:, (k + 2) % 3]]
        e1, e2 = q - p, r - p
        cos = np.einsum("ij,ij->i", e1, e2) / (np.linalg.norm(e1, axis=1)
                                                * np.linalg.norm(e2, axis=1))
        np.add.at(vertex_sum, f[:, k], np.arccos(np.clip(cos, -1.0, 1.0))[:, None] * face)
    vertex_n = vertex_sum[f]
    out = np.concatenate([face[:, None, :], edge_n, vertex_n], axis=1)
    return out / np.linalg.norm(out, axis=2)[:, :, None]


def _hierarchy(tri: np.ndarray):
    """An axis-aligned bounding-box tree over the triangles ``tri`` (T, 3, 3): each node split
    at the median of its triangles' centroids along its box's longest side, down to
    ``LEAF_SIZE`` triangles; nodes in depth-first order (:class:`Mesh`). Returns ``(order,
    lo, hi, nodes)``, ``order`` the triangles' permutation that makes every leaf's triangles
    consecutive."""
    centroid = tri.mean(axis=1)
    tmin, tmax = tri.min(axis=1), tri.max(axis=1)
    order = np.arange(len(tri))
    lo, hi, nodes = [], [], []

    def build(first: int, count: int) -> int:
        k = len(nodes)
        ids = order[first: first + count]
        lo.append(tmin[ids].min(axis=0))
        hi.append(tmax[ids].max(axis=0))
        nodes.append([first, count, -1])
        if count > LEAF_SIZE:
            nodes[k][1] = 0
            span = centroid[ids].max(axis=0) - centroid[ids].min(axis=0)
            axis = int(np.argmax(span))
            half = count // 2
            part = np.argpartition(centroid[ids, axis], half)
            order[first: first + count] = ids[part]
            build(first, half)
            build(first + half, count - half)
        nodes[k][2] = len(nodes)

    build(0, len(tri))
    return order, np.array(lo), np.array(hi), np.array(nodes, dtype=np.int64)


@functools.lru_cache(maxsize=8)
def _mesh_cached(path: str, mtime_ns: int, scale: float, shell: bool) -> Mesh:
    tm = _load_trimesh(Path(path), scale)
    check_mesh(tm, path)
    v = np.asarray(tm.vertices, dtype=float)
    f = np.asarray(tm.faces, dtype=np.int64)
    v = v - (surface_centroid(v, f) if shell else np.asarray(tm.center_mass, dtype=float))
    tri = v[f]
    order, lo, hi, nodes = _hierarchy(tri)
    f = f[order]
    return Mesh(triangles=np.ascontiguousarray(v[f]), normals=_pseudo_normals(v, f), lo=lo,
                hi=hi, nodes=nodes, vertices=v, faces=f, volume=float(tm.volume),
                area=float(tm.area))


def load_mesh(d: DebrisConfig) -> Mesh:
    """``d``'s mesh in its body frame (checked, with its hierarchy; cached per file)."""
    path = mesh_path(d)
    if not path.is_file():
        raise ScenarioError(f"{d.mesh!r}: no such file")
    return _mesh_cached(str(path), path.stat().st_mtime_ns, UNITS[d.mesh_units],
                        d.wall_thickness is not None)


def surface_centroid(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    """The area-weighted centroid of the triangles (a thin shell's centre of mass)."""
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    return (area[:, None] * (a + b + c) / 3.0).sum(axis=0) / area.sum()


def shell_inertia(v: np.ndarray, f: np.ndarray, mass: float) -> np.ndarray:
    """The inertia about the origin (kg m^2) of a thin shell of ``mass`` spread uniformly over
    the triangles: ``I = tr(S) 1 - S`` with the second moment ``S = sum_t sigma A_t / 12
    (sum_k v_k v_k^T + (sum_k v_k)(sum_k v_k)^T)`` of each triangle (vertices ``v_k``, area
    ``A_t``, areal density ``sigma = mass / sum A_t``)."""
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    sigma = mass / area.sum()
    s = a + b + c
    second = (np.einsum("ti,tj->tij", a, a) + np.einsum("ti,tj->tij", b, b)
              + np.einsum("ti,tj->tij", c, c) + np.einsum("ti,tj->tij", s, s))
    moment = (sigma * area / 12.0)[:, None, None] * second
    moment = moment.sum(axis=0)
    return np.trace(moment) * np.eye(3) - moment


def box_mesh(size) -> tuple[np.ndarray, np.ndarray]:
    """The box of edge lengths ``size`` centred on the origin: 8 vertices, 12 outward
    triangles."""
    import trimesh

    tm = trimesh.creation.box(extents=np.asarray(size, dtype=float))
    return np.asarray(tm.vertices, float), np.asarray(tm.faces, np.int64)


def half_size(d: DebrisConfig) -> np.ndarray:
    """The shape's three size parameters for the kernels (``System.debris_size``): the
    cylinder ``(R, R, H / 2)``, the sphere ``(R, R, R)``, the box its half edges, a mesh the
    half sides of its bounding box about the centre; the ground zeros."""
    if d.type == "cylinder":
        return np.array([d.radius, d.radius, d.height / 2.0])
    if d.type == "sphere":
        return np.full(3, d.radius)
    if d.type == "box":
        return 0.5 * np.asarray(d.size, dtype=float)
    if d.type == "mesh":
        v = load_mesh(d).vertices
        return np.abs(v).max(axis=0)
    return np.zeros(3)


def reach(d: DebrisConfig) -> float:
    """The distance from the centre to the shape's farthest point (m; the ground: 0):
    ``sqrt(R^2 + (H/2)^2)`` for the cylinder."""
    if d.type == "cylinder":
        return math.sqrt(d.radius * d.radius + (d.height / 2.0) ** 2)
    if d.type == "sphere":
        return d.radius
    if d.type == "box":
        return float(np.linalg.norm(0.5 * np.asarray(d.size, dtype=float)))
    if d.type == "mesh":
        return float(np.linalg.norm(load_mesh(d).vertices, axis=1).max())
    return 0.0


def closure_radius(d: DebrisConfig) -> float:
    """The radius about the body's z axis that defines closure (docs/model.md §12, §14.8):
    the cylinder's and the sphere's radius, a box's half diagonal across z, a mesh's farthest
    vertex from its z axis."""
    if d.type in ("cylinder", "sphere"):
        return d.radius
    if d.type == "box":
        return 0.5 * math.hypot(d.size[0], d.size[1])
    return float(np.hypot(*load_mesh(d).vertices[:, :2].T).max())


def volume_and_area(d: DebrisConfig) -> tuple[float, float]:
    """The solid's volume (m^3) and its surface's area (m^2)."""
    if d.type == "cylinder":
        r, h = d.radius, d.height
        return math.pi * r * r * h, 2.0 * math.pi * r * (h + r)
    if d.type == "sphere":
        r = d.radius
        return 4.0 / 3.0 * math.pi * r ** 3, 4.0 * math.pi * r * r
    if d.type == "box":
        a, b, c = d.size
        return a * b * c, 2.0 * (a * b + b * c + c * a)
    m = load_mesh(d)
    return m.volume, m.area


def winding_number(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """The generalised winding number of a closed outward mesh about each point: the sum of
    its triangles' solid angles over 4 pi (Van Oosterom and Strackee 1983:
    ``tan(Omega / 2) = a . (b x c) / (|a||b||c| + (a . b)|c| + (a . c)|b| + (b . c)|a|)``,
    ``a, b, c`` the vertices from the point); 1 inside, 0 outside."""
    out = np.zeros(len(points))
    for start in range(0, len(points), 256):
        p = points[start: start + 256, None, None, :]
        a, b, c = (triangles[None, :, k, :] - p[:, :, 0, :] for k in range(3))
        la, lb, lc = (np.linalg.norm(v, axis=2) for v in (a, b, c))
        det = np.einsum("ptk,ptk->pt", a, np.cross(b, c))
        dot = (la * lb * lc + np.einsum("ptk,ptk->pt", a, b) * lc
               + np.einsum("ptk,ptk->pt", a, c) * lb + np.einsum("ptk,ptk->pt", b, c) * la)
        out[start: start + 256] = (2.0 * np.arctan2(det, dot)).sum(axis=1) / (4.0 * np.pi)
    return out


def interior_points(d: DebrisConfig, per_axis: int = 12) -> np.ndarray:
    """Points spread evenly through the solid, in its body frame (the capture metrics'
    ``capture_index``): the centres of a ``per_axis``-cube grid of cells over the bounding box
    that lie inside (a sphere, a box, a mesh by its winding number)."""
    h = half_size(d)
    g = (np.arange(per_axis) + 0.5) / per_axis * 2.0 - 1.0
    grid = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3) * h
    if d.type == "sphere":
        return grid[np.linalg.norm(grid, axis=1) <= d.radius]
    if d.type == "box":
        return grid
    if d.type != "mesh":
        raise ValueError(f"no interior points for the {d.type}")
    return grid[winding_number(grid, load_mesh(d).triangles) > 0.5]


def surface(d: DebrisConfig, segments: int = 40) -> tuple[np.ndarray, np.ndarray]:
    """The shape's surface in its body frame for the views: ``(points (P, 3), triangles
    (F, 3))``, outward. The cylinder with ``segments`` around; the sphere an icosphere."""
    if d.type == "cylinder":
        ang = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
        ring = d.radius * np.c_[np.cos(ang), np.sin(ang), np.zeros(segments)]
        hz = np.array([0.0, 0.0, 0.5 * d.height])
        pts = np.vstack([ring - hz, ring + hz, [-hz], [hz]])
        n = segments
        k = np.arange(n)
        k1 = (k + 1) % n
        side = np.vstack([np.c_[k, k1, n + k], np.c_[k1, n + k1, n + k]])
        caps = np.vstack([np.c_[np.full(n, 2 * n), k1, k],
                          np.c_[np.full(n, 2 * n + 1), n + k, n + k1]])
        return pts, np.vstack([side, caps]).astype(np.int64)
    if d.type == "sphere":
        import trimesh

        tm = trimesh.creation.icosphere(subdivisions=3, radius=d.radius)
        return np.asarray(tm.vertices, float), np.asarray(tm.faces, np.int64)
    if d.type == "box":
        return box_mesh(d.size)
    if d.type == "mesh":
        m = load_mesh(d)
        return m.vertices, m.faces
    raise ValueError(f"the {d.type} has no closed surface")
