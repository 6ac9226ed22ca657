"""Contact geometry between a node's sphere and a static debris body (docs/model.md §6).

Every function returns ``(delta, nx, ny, nz, face)``: the penetration (m, positive in
contact, ``-inf`` where a face does not apply), the unit normal pointing out of the debris, and
the face code.
"""

import math

from . import kernel
from .bodies import FIXED, body_motion

CYLINDER = 0
GROUND = 1
DEBRIS_TYPES = {"cylinder": CYLINDER, "ground": GROUND}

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
FACE_NAMES = {FACE_TOP: "top", FACE_LATERAL: "lateral", FACE_BOTTOM: "bottom",
              FACE_TOP_RIM: "top rim", FACE_BOTTOM_RIM: "bottom rim", FACE_GROUND: "ground"}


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
def debris_gap_bound(debris_type, px, py, pz, cx, cy, cz, ax, ay, az, rc, hh):
    """A lower bound of the distance from ``p`` to the body (m), for cheap pruning."""
    if debris_type == GROUND:
        return (px - cx) * ax + (py - cy) * ay + (pz - cz) * az
    dx = px - cx
    dy = py - cy
    dz = pz - cz
    return math.sqrt(dx * dx + dy * dy + dz * dz) - math.sqrt(rc * rc + hh * hh)


@kernel
def displacement_limit(y, system, fraction):
    """Largest step for which no node moves more than ``fraction`` of its radius relative to
    any body: its speed plus the fastest moving body's surface speed, ``|v| + |w| r`` with
    ``r`` the distance from the body's centre to its farthest point."""
    n = system.node_count
    surface = 0.0
    for d in range(system.debris_motion.shape[0]):
        if system.debris_motion[d] != FIXED:
            vx, vy, vz, wx, wy, wz = body_motion(system, d, 0.0, y)
            reach = math.sqrt(system.debris_radius[d] ** 2 + system.debris_half_height[d] ** 2)
            surface = max(surface, math.sqrt(vx * vx + vy * vy + vz * vz)
                          + math.sqrt(wx * wx + wy * wy + wz * wz) * reach)
    h = math.inf
    for i in range(n):
        vx = y[3 * n + 3 * i]
        vy = y[3 * n + 3 * i + 1]
        vz = y[3 * n + 3 * i + 2]
        speed = math.sqrt(vx * vx + vy * vy + vz * vz) + surface
        if speed > 0.0:
            h = min(h, fraction * system.node_radius[i] / speed)
    return h
