"""Contact geometry between a node's sphere and a debris body (docs/model.md §6, §14.8).

Every function returns ``(delta, nx, ny, nz, face)``: the penetration (m, positive in
contact, ``-inf`` where a face does not apply or the body is farther than the query's reach),
the unit normal pointing out of the debris, and the face code. The cylinder and the ground are
met in the world frame, the box and the mesh in their body frame (:func:`body_contact`).
"""

import math

from . import kernel
from .bodies import FIXED, body_motion, rotate, rotate_back

CYLINDER = 0
GROUND = 1
SPHERE = 2
BOX = 3
MESH = 4
DEBRIS_TYPES = {"cylinder": CYLINDER, "ground": GROUND, "sphere": SPHERE, "box": BOX,
                "mesh": MESH}

CLOSEST_POINT = 0
FACES = 1
GEOMETRY_MODES = {"closest_point": CLOSEST_POINT, "faces": FACES}

# face codes (stored in the contact-event log as body_b = -code)
FACE_TOP = 1
FACE_LATERAL = 2
FACE_BOTTOM = 3
FACE_TOP_RIM = 4
FACE_BOTTOM_RIM = 5
FACE_GROUND = 6
FACE_SPHERE = 7
# a box's or a mesh's face, edge and vertex (corner)
FACE_BOX = 8
FACE_BOX_EDGE = 9
FACE_BOX_CORNER = 10
FACE_MESH = 11
FACE_MESH_EDGE = 12
FACE_MESH_VERTEX = 13
FACE_NAMES = {FACE_TOP: "top", FACE_LATERAL: "lateral", FACE_BOTTOM: "bottom",
              FACE_TOP_RIM: "top rim", FACE_BOTTOM_RIM: "bottom rim", FACE_GROUND: "ground",
              FACE_SPHERE: "sphere", FACE_BOX: "box face", FACE_BOX_EDGE: "box edge",
              FACE_BOX_CORNER: "box corner", FACE_MESH: "mesh face", FACE_MESH_EDGE: "mesh edge",
              FACE_MESH_VERTEX: "mesh vertex"}


@kernel
def _radial(px, py, pz, cx, cy, cz, ax, ay, az):
    """Axial coordinate ``z`` and radial vector ``(rx, ry, rz)`` of ``p`` about the axis."""
    wx = px - cx
    wy = py - cy
    wz = pz - cz
    z = wx * ax + wy * ay + wz * az
    return z, wx - z * ax, wy - z * ay, wz - z * az


@kernel
def _perpendicular(ax, ay, az):
    """Some unit vector perpendicular to the unit vector ``a``."""
    if abs(ax) < 0.9:
        ux, uy, uz = 0.0, -az, ay
    else:
        ux, uy, uz = az, 0.0, -ax
    m = math.sqrt(ux * ux + uy * uy + uz * uz)
    return ux / m, uy / m, uz / m


@kernel
def cylinder_closest_point(px, py, pz, radius_node, cx, cy, cz, ax, ay, az, rc, hh):
    """Sphere against the solid cylinder (centre ``c``, unit axis ``a``, radius ``rc``,
    half-height ``hh``), the ``closest_point`` mode of docs/model.md §6.

    The contact point is the point of the solid nearest the node centre, ``u_n`` points from
    it to the centre and ``delta = R_i - distance``. On a face this is Table 2; at the rim it is
    the sphere-edge contact. A centre inside the solid gives ``delta > R_i`` with the normal of
    the nearest face (a tunnelling fault for the caller to report).
    """
    z, rx, ry, rz = _radial(px, py, pz, cx, cy, cz, ax, ay, az)
    d = math.sqrt(rx * rx + ry * ry + rz * rz)
    if d > 0.0:
        ex, ey, ez = rx / d, ry / d, rz / d
    else:
        ex, ey, ez = _perpendicular(ax, ay, az)
    inside_z = -hh < z < hh
    if d <= rc and inside_z:  # centre inside the solid: nearest face
        to_cap = hh - abs(z)
        to_side = rc - d
        if to_side < to_cap:
            return radius_node + to_side, ex, ey, ez, FACE_LATERAL
        if z >= 0.0:
            return radius_node + to_cap, ax, ay, az, FACE_TOP
        return radius_node + to_cap, -ax, -ay, -az, FACE_BOTTOM
    if d <= rc:  # above or below a cap
        if z >= hh:
            return radius_node - (z - hh), ax, ay, az, FACE_TOP
        return radius_node - (-hh - z), -ax, -ay, -az, FACE_BOTTOM
    if inside_z:  # beside the lateral face
        return radius_node - (d - rc), ex, ey, ez, FACE_LATERAL
    # beyond a rim: nearest point is on the edge circle
    zc = hh if z > 0.0 else -hh
    qx = (z - zc) * ax + (d - rc) * ex
    qy = (z - zc) * ay + (d - rc) * ey
    qz = (z - zc) * az + (d - rc) * ez
    dist = math.sqrt(qx * qx + qy * qy + qz * qz)
    face = FACE_TOP_RIM if z > 0.0 else FACE_BOTTOM_RIM
    return radius_node - dist, qx / dist, qy / dist, qz / dist, face


@kernel
def cylinder_face(face_slot, px, py, pz, radius_node, cx, cy, cz, ax, ay, az, rc, hh):
    """One face of the cylinder as in the paper's Table 2 (the ``faces`` mode of docs/model.md §6).

    ``face_slot`` 0, 1, 2 is the top, lateral and bottom face. A face applies when the node
    centre is within its footprint (``d < Rcyl`` for a cap, ``|z| < h/2`` for the lateral
    face) and, for a cap, on that cap's side of the mid-plane (so that a node below the
    cylinder does not touch the top face from inside). The caller keeps ``0 < delta``.
    """
    z, rx, ry, rz = _radial(px, py, pz, cx, cy, cz, ax, ay, az)
    d = math.sqrt(rx * rx + ry * ry + rz * rz)
    if face_slot == 0:
        if d < rc and z > 0.0:
            return radius_node - (z - hh), ax, ay, az, FACE_TOP
        return -math.inf, 0.0, 0.0, 0.0, FACE_TOP
    if face_slot == 2:
        if d < rc and z < 0.0:
            return radius_node + (z + hh), -ax, -ay, -az, FACE_BOTTOM
        return -math.inf, 0.0, 0.0, 0.0, FACE_BOTTOM
    if -hh < z < hh and d > 0.0:
        return radius_node + rc - d, rx / d, ry / d, rz / d, FACE_LATERAL
    return -math.inf, 0.0, 0.0, 0.0, FACE_LATERAL


@kernel
def ground_contact(px, py, pz, radius_node, cx, cy, cz, nx, ny, nz):
    """Sphere against the half-space below the plane through ``c`` with unit normal ``n``:
    ``delta = R_i - (p - c) . n``."""
    h = (px - cx) * nx + (py - cy) * ny + (pz - cz) * nz
    return radius_node - h, nx, ny, nz, FACE_GROUND


@kernel(inline="always")
def sphere_contact(px, py, pz, radius_node, cx, cy, cz, rs):
    """Sphere against the solid sphere of radius ``rs`` about ``c``:
    ``delta = R_i + r_s - |p - c|``, ``n = (p - c) / |p - c|``."""
    wx, wy, wz = px - cx, py - cy, pz - cz
    d = math.sqrt(wx * wx + wy * wy + wz * wz)
    if d == 0.0:
        return radius_node + rs, 0.0, 0.0, 1.0, FACE_SPHERE
    return radius_node + rs - d, wx / d, wy / d, wz / d, FACE_SPHERE


@kernel(inline="always")
def box_contact(px, py, pz, radius_node, hx, hy, hz):
    """Sphere against the solid box ``|x| <= hx, |y| <= hy, |z| <= hz`` (the body frame).

    Outside, the contact point ``q`` is ``p`` clamped to the box, ``n = (p - q) / |p - q|`` and
    ``delta = R_i - |p - q|`` (a face, an edge or a corner as one, two or three coordinates are
    clamped: the normal turns smoothly round an edge). A centre inside takes the nearest
    face: ``delta = R_i + (h_k - |p_k|)``, ``n = sign(p_k) e_k``.
    """
    qx = min(max(px, -hx), hx)
    qy = min(max(py, -hy), hy)
    qz = min(max(pz, -hz), hz)
    wx, wy, wz = px - qx, py - qy, pz - qz
    clamped = int(wx != 0.0) + int(wy != 0.0) + int(wz != 0.0)
    if clamped > 0:
        d = math.sqrt(wx * wx + wy * wy + wz * wz)
        face = FACE_BOX if clamped == 1 else (FACE_BOX_EDGE if clamped == 2 else FACE_BOX_CORNER)
        return radius_node - d, wx / d, wy / d, wz / d, face
    gx, gy, gz = hx - abs(px), hy - abs(py), hz - abs(pz)
    if gx <= gy and gx <= gz:
        return radius_node + gx, math.copysign(1.0, px), 0.0, 0.0, FACE_BOX
    if gy <= gz:
        return radius_node + gy, 0.0, math.copysign(1.0, py), 0.0, FACE_BOX
    return radius_node + gz, 0.0, 0.0, math.copysign(1.0, pz), FACE_BOX


@kernel(inline="always")
def closest_on_triangle(px, py, pz, tri, t):
    """The point of triangle ``tri[t]`` (vertices a, b, c) nearest ``p`` and its feature: 0
    the face, 1-3 the edges ab, bc, ca, 4-6 the vertices a, b, c (Ericson, Real-Time Collision
    Detection, 5.1.5: the Voronoi regions by barycentric tests)."""
    ax, ay, az = tri[t, 0, 0], tri[t, 0, 1], tri[t, 0, 2]
    abx, aby, abz = tri[t, 1, 0] - ax, tri[t, 1, 1] - ay, tri[t, 1, 2] - az
    acx, acy, acz = tri[t, 2, 0] - ax, tri[t, 2, 1] - ay, tri[t, 2, 2] - az
    apx, apy, apz = px - ax, py - ay, pz - az
    d1 = abx * apx + aby * apy + abz * apz
    d2 = acx * apx + acy * apy + acz * apz
    if d1 <= 0.0 and d2 <= 0.0:
        return ax, ay, az, 4
    bpx, bpy, bpz = apx - abx, apy - aby, apz - abz
    d3 = abx * bpx + aby * bpy + abz * bpz
    d4 = acx * bpx + acy * bpy + acz * bpz
    if d3 >= 0.0 and d4 <= d3:
        return ax + abx, ay + aby, az + abz, 5
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
        v = d1 / (d1 - d3)
        return ax + v * abx, ay + v * aby, az + v * abz, 1
    cpx, cpy, cpz = apx - acx, apy - acy, apz - acz
    d5 = abx * cpx + aby * cpy + abz * cpz
    d6 = acx * cpx + acy * cpy + acz * cpz
    if d6 >= 0.0 and d5 <= d6:
        return ax + acx, ay + acy, az + acz, 6
    vb = d5 * d2 - d1 * d6
    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
        w = d2 / (d2 - d6)
        return ax + w * acx, ay + w * acy, az + w * acz, 3
    va = d3 * d6 - d5 * d4
    if va <= 0.0 and d4 - d3 >= 0.0 and d5 - d6 >= 0.0:
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        return (ax + abx + w * (acx - abx), ay + aby + w * (acy - aby),
                az + abz + w * (acz - abz), 2)
    denom = 1.0 / (va + vb + vc)
    v = vb * denom
    w = vc * denom
    return ax + v * abx + w * acx, ay + v * aby + w * acy, az + v * abz + w * acz, 0


@kernel(inline="always")
def _box_gap2(lo, hi, k, px, py, pz):
    """The squared distance from ``p`` to node ``k``'s box (0 inside)."""
    gx = max(lo[k, 0] - px, px - hi[k, 0], 0.0)
    gy = max(lo[k, 1] - py, py - hi[k, 1], 0.0)
    gz = max(lo[k, 2] - pz, pz - hi[k, 2], 0.0)
    return gx * gx + gy * gy + gz * gz


@kernel(inline="always")
def _walk_step(lo, hi, nodes, k, px, py, pz, bound):
    """One step of the depth-first walk from hierarchy node ``k``: ``(the node to visit next,
    first and count of the triangles to try now)``; a box farther than ``sqrt(bound)`` is
    skipped with its subtree, an inner node goes on to its first child, a leaf to the node
    after it."""
    if _box_gap2(lo, hi, k, px, py, pz) > bound:
        return nodes[k, 2], 0, 0
    count = nodes[k, 1]
    if count == 0:
        return k + 1, 0, 0
    return nodes[k, 2], nodes[k, 0], count


@kernel(inline="always")
def _nearer(px, py, pz, tri, t, best, best_t, bqx, bqy, bqz, feature):
    """The nearest so far, ``(dist^2, t, qx, qy, qz, feature)``, after trying triangle ``t``:
    it takes the place only if strictly nearer."""
    qx, qy, qz, f = closest_on_triangle(px, py, pz, tri, t)
    wx, wy, wz = px - qx, py - qy, pz - qz
    dist2 = wx * wx + wy * wy + wz * wz
    if dist2 < best:
        return dist2, t, qx, qy, qz, f
    return best, best_t, bqx, bqy, bqz, feature


@kernel
def mesh_nearest(px, py, pz, reach, root, tri, lo, hi, nodes):
    """The nearest triangle to ``p`` within ``reach`` of the mesh whose hierarchy begins at
    node ``root`` (model/shapes.py's :class:`Mesh`), walking it depth-first and skipping every
    box farther than the best so far: ``(t, dist^2, qx, qy, qz, feature)``, the first nearest
    in the walk's order (``t = -1``: none)."""
    best = reach * reach
    best_t = -1
    bqx, bqy, bqz = 0.0, 0.0, 0.0
    feature = 0
    k = root
    end = nodes[root, 2]
    while k < end:
        k, first, count = _walk_step(lo, hi, nodes, k, px, py, pz, best)
        for t in range(first, first + count):
            best, best_t, bqx, bqy, bqz, feature = _nearer(px, py, pz, tri, t, best, best_t,
                                                           bqx, bqy, bqz, feature)
    return best_t, best, bqx, bqy, bqz, feature


@kernel
def mesh_gather(px, py, pz, reach, root, tri, lo, hi, nodes, out):
    """Every triangle within ``reach`` of ``p``, in the walk's order, into ``out``; returns how
    many, or -2 if more than ``out`` holds."""
    bound = reach * reach
    count_out = 0
    k = root
    end = nodes[root, 2]
    while k < end:
        k, first, count = _walk_step(lo, hi, nodes, k, px, py, pz, bound)
        for t in range(first, first + count):
            qx, qy, qz, _ = closest_on_triangle(px, py, pz, tri, t)
            wx, wy, wz = px - qx, py - qy, pz - qz
            if wx * wx + wy * wy + wz * wz <= bound:
                if count_out == out.shape[0]:
                    return -2
                out[count_out] = t
                count_out += 1
    return count_out


@kernel
def mesh_contact(px, py, pz, radius_node, root, tri, normals, lo, hi, nodes, cache, slot):
    """Sphere against the closed triangle mesh whose hierarchy begins at node ``root``
    (model/shapes.py's :class:`Mesh`; the body frame), within ``2 R_i`` of the centre ``p``.

    The nearest triangle's closest point ``q`` gives ``|p - q|``; the outward pseudo-normal
    ``n_f`` of ``q``'s feature says the side: outside (``(p - q) . n_f >= 0``)
    ``delta = R_i - |p - q|``, ``n = (p - q) / |p - q|``, which turns smoothly round edges and
    vertices; inside ``delta = R_i + |p - q|``, ``n = (q - p) / |p - q|``. No triangle within
    ``2 R_i``: ``delta = -inf``.

    The nearest is sought among the slot's cached triangles (``cache``: Work's ``cache_*``,
    or a :class:`~tethernet.kernels.state.MeshCache`): every one within ``3 R_i`` of the
    point where the list was made, in the walk's order, kept while ``p`` stays within
    ``R_i`` of it (so that every triangle within ``2 R_i`` of ``p`` is in it) and made again
    when it leaves; the first nearest in that order is the walk's (:func:`mesh_nearest`, which
    a slot whose list would overflow ``MESH_CACHE`` uses at every query): the same answer, bit
    for bit, at the cost of a few triangles a query.
    """
    reach = 2.0 * radius_node
    listed = cache.cache_triangle.shape[1] > 0
    if listed:
        ox = px - cache.cache_origin[slot, 0]
        oy = py - cache.cache_origin[slot, 1]
        oz = pz - cache.cache_origin[slot, 2]
        if cache.cache_count[slot] == -1 or \
                ox * ox + oy * oy + oz * oz > radius_node * radius_node:
            cache.cache_origin[slot, 0] = px
            cache.cache_origin[slot, 1] = py
            cache.cache_origin[slot, 2] = pz
            cache.cache_count[slot] = mesh_gather(px, py, pz, reach + radius_node, root, tri, lo,
                                                  hi, nodes, cache.cache_triangle[slot])
        listed = cache.cache_count[slot] >= 0
    if listed:
        best = reach * reach
        best_t = -1
        bqx, bqy, bqz = 0.0, 0.0, 0.0
        feature = 0
        for c in range(cache.cache_count[slot]):
            best, best_t, bqx, bqy, bqz, feature = _nearer(
                px, py, pz, tri, cache.cache_triangle[slot, c], best, best_t, bqx, bqy, bqz,
                feature)
    else:
        best_t, best, bqx, bqy, bqz, feature = mesh_nearest(px, py, pz, reach, root, tri, lo, hi,
                                                            nodes)
    if best_t < 0:
        return -math.inf, 0.0, 0.0, 0.0, FACE_MESH
    face = FACE_MESH if feature == 0 else (FACE_MESH_EDGE if feature < 4 else FACE_MESH_VERTEX)
    fx, fy, fz = (normals[best_t, feature, 0], normals[best_t, feature, 1],
                  normals[best_t, feature, 2])
    wx, wy, wz = px - bqx, py - bqy, pz - bqz
    dist = math.sqrt(best)
    if dist == 0.0:
        return radius_node, fx, fy, fz, face
    if wx * fx + wy * fy + wz * fz >= 0.0:
        return radius_node - dist, wx / dist, wy / dist, wz / dist, face
    return radius_node + dist, -wx / dist, -wy / dist, -wz / dist, face


@kernel
def debris_slot_count(debris_type, geometry_mode):
    """Number of contact slots (faces that may touch at once) one node has with one body."""
    if debris_type == CYLINDER and geometry_mode == FACES:
        return 3
    return 1


@kernel
def debris_contact(debris_type, geometry_mode, face_slot, px, py, pz, radius_node,
                   cx, cy, cz, ax, ay, az, rc, hh):
    """Dispatch to the geometry of one contact slot of one debris body."""
    if debris_type == GROUND:
        return ground_contact(px, py, pz, radius_node, cx, cy, cz, ax, ay, az)
    if geometry_mode == FACES:
        return cylinder_face(face_slot, px, py, pz, radius_node, cx, cy, cz, ax, ay, az, rc, hh)
    return cylinder_closest_point(px, py, pz, radius_node, cx, cy, cz, ax, ay, az, rc, hh)


@kernel
def shape_contact(debris_type, px, py, pz, radius_node, cx, cy, cz, qw, qx, qy, qz, sx, sy, sz,
                  root, meshes, cache, slot):
    """One node with a sphere, a box or a mesh (:func:`body_contact`); compiled apart, so that
    the cylinder's loop does not carry its code."""
    if debris_type == SPHERE:
        return sphere_contact(px, py, pz, radius_node, cx, cy, cz, sx)
    bx, by, bz = rotate_back(qw, qx, qy, qz, px - cx, py - cy, pz - cz)
    if debris_type == BOX:
        delta, nx, ny, nz, face = box_contact(bx, by, bz, radius_node, sx, sy, sz)
    else:
        delta, nx, ny, nz, face = mesh_contact(bx, by, bz, radius_node, root,
                                               meshes.mesh_triangle, meshes.mesh_normal,
                                               meshes.mesh_lo, meshes.mesh_hi, meshes.mesh_node,
                                               cache, slot)
    wx, wy, wz = rotate(qw, qx, qy, qz, nx, ny, nz)
    return delta, wx, wy, wz, face


@kernel(inline="always")
def body_contact(debris_type, geometry_mode, face_slot, px, py, pz, radius_node, cx, cy, cz,
                 ax, ay, az, qw, qx, qy, qz, sx, sy, sz, root, meshes, cache, slot, shaped):
    """One contact slot of a node with a body whose centre is ``c``, axis ``a`` and
    orientation ``q`` (``a = R(q) e_z``), of size ``s`` (``System.debris_size``): the cylinder
    and the ground as in :func:`debris_contact`, the sphere about ``c``; the box and the mesh
    (hierarchy ``root`` of ``meshes``' ``mesh_*`` arrays: the System, or a
    :class:`~tethernet.kernels.state.MeshArrays` from Python; within ``2 R_i``; slot ``slot``'s
    list of nearby triangles in ``cache``, :func:`mesh_contact`) with ``p`` taken into the body
    frame, ``R(q)^T (p - c)``, and the normal back, ``R(q) n``. ``shaped``: the compile-time
    switch (steppers/drive.py) without which only the cylinder and the ground are compiled
    (None: the run has no other shape)."""
    if shaped is not None:
        if debris_type != CYLINDER and debris_type != GROUND:
            return shape_contact(debris_type, px, py, pz, radius_node, cx, cy, cz, qw, qx, qy,
                                 qz, sx, sy, sz, root, meshes, cache, slot)
    return debris_contact(debris_type, geometry_mode, face_slot, px, py, pz, radius_node,
                          cx, cy, cz, ax, ay, az, sx, sz)


@kernel
def debris_gap_bound(debris_type, px, py, pz, cx, cy, cz, ax, ay, az, reach):
    """A lower bound of the distance from ``p`` to the body (m), for cheap pruning: the
    height above the ground, else the distance to the centre less the body's ``reach``
    (``System.debris_reach``, its farthest point from the centre)."""
    if debris_type == GROUND:
        return (px - cx) * ax + (py - cy) * ay + (pz - cz) * az
    dx = px - cx
    dy = py - cy
    dz = pz - cz
    return math.sqrt(dx * dx + dy * dy + dz * dz) - reach


@kernel
def displacement_limit(y, system, fraction, extended):
    """Largest step for which no node moves more than ``fraction`` of its radius relative to
    any body: its speed plus the fastest moving body's surface speed, ``|v| + |w| r`` with
    ``r`` the distance from the body's centre to its farthest point."""
    n = system.node_count
    surface = 0.0
    for d in range(system.debris_motion.shape[0]):
        if system.debris_motion[d] != FIXED:
            vx, vy, vz, wx, wy, wz = body_motion(system, d, 0.0, y, extended)
            surface = max(surface, math.sqrt(vx * vx + vy * vy + vz * vz)
                          + math.sqrt(wx * wx + wy * wy + wz * wz) * system.debris_reach[d])
    h = math.inf
    for i in range(n):
        vx = y[3 * n + 3 * i]
        vy = y[3 * n + 3 * i + 1]
        vz = y[3 * n + 3 * i + 2]
        speed = math.sqrt(vx * vx + vy * vy + vz * vz) + surface
        if speed > 0.0:
            h = min(h, fraction * system.node_radius[i] / speed)
    return h
