"""Rigid-body data of the debris (docs/model.md §14): mass and inertia from the shape, the body
frame's orientation, the initial angular velocity.

A body's frame has its origin at the centre, its z axis along ``axis`` (the cylinder's axis)
and, where ``x_axis`` is given, its x axis along that direction's part across ``axis``.
"""

from __future__ import annotations

import math

import numpy as np

from . import shapes
from .scenario import DebrisConfig


def _shell_fractions(radius: float, height: float) -> tuple[float, float]:
    """The shares of a closed thin cylindrical shell's area in its lateral face (``2 pi R H``)
    and in its two caps (``2 pi R^2``)."""
    lateral, caps = 2.0 * math.pi * radius * height, 2.0 * math.pi * radius ** 2
    return lateral / (lateral + caps), caps / (lateral + caps)


def mass_of(d: DebrisConfig) -> float:
    """``mass``, or ``density`` times the solid's volume (the cylinder's ``pi R^2 H``) or, with
    ``wall_thickness`` t, the shell's area (the cylinder's ``2 pi R (H + R)``) times t, kg."""
    if d.mass is not None:
        return d.mass
    if d.type != "cylinder":
        volume, area = shapes.volume_and_area(d)
        return d.density * (area * d.wall_thickness if d.wall_thickness is not None else volume)
    if d.wall_thickness is not None:
        return d.density * 2.0 * math.pi * d.radius * (d.height + d.radius) * d.wall_thickness
    return d.density * math.pi * d.radius ** 2 * d.height


def inertia_of(d: DebrisConfig) -> np.ndarray:
    """The inertia about the centre in the body frame (kg m^2): ``inertia``, or that of the
    shape with its mass. Solid cylinder: ``Ixx = Iyy = M (3 R^2 + H^2) / 12``,
    ``Izz = M R^2 / 2``. Closed thin shell (lateral mass ``M_l``, caps ``M_c`` in proportion to
    their areas): ``Izz = M_l R^2 + M_c R^2 / 2``,
    ``Ixx = Iyy = M_l (R^2 / 2 + H^2 / 12) + M_c (R^2 / 4 + H^2 / 4)`` (or what
    :func:`given_inertia` gives). Sphere: ``2 M R^2 / 5``
    solid, ``2 M R^2 / 3`` shell. Box of edges ``a, b, c``: solid ``Ixx = M (b^2 + c^2) / 12``
    and so on; a box's or a mesh's shell: :func:`shapes.shell_inertia` of its triangles; a solid
    mesh: trimesh's volume integrals, scaled to ``M``."""
    given = given_inertia(d)
    if given is not None:
        return given
    if d.type != "cylinder":
        return _shape_inertia(d, mass_of(d))
    m, r, h = mass_of(d), d.radius, d.height
    if d.wall_thickness is None:
        ixx, izz = m * (3.0 * r * r + h * h) / 12.0, 0.5 * m * r * r
    else:
        f_lateral, f_caps = _shell_fractions(r, h)
        ml, mc = m * f_lateral, m * f_caps
        ixx = ml * (r * r / 2.0 + h * h / 12.0) + mc * (r * r / 4.0 + h * h / 4.0)
        izz = ml * r * r + mc * r * r / 2.0
    return np.diag([ixx, ixx, izz])


def given_inertia(d: DebrisConfig) -> np.ndarray | None:
    """The inertia the scenario gives (kg m^2, body frame), or None: ``inertia``, or
    ``sum_k I_k a_k a_k^T`` of the ``principal_moments`` ``I_k`` about the
    ``principal_axes`` ``a_k`` (default the body's axes)."""
    if d.inertia is not None:
        return np.array(d.inertia, dtype=float)
    if d.principal_moments is None:
        return None
    axes = np.eye(3) if d.principal_axes is None else np.asarray(d.principal_axes, float)
    return axes.T @ np.diag(np.asarray(d.principal_moments, float)) @ axes


def _shape_inertia(d: DebrisConfig, m: float) -> np.ndarray:
    """The inertia about the centre of a sphere, a box or a mesh of mass ``m`` (inertia_of)."""
    shell = d.wall_thickness is not None
    if d.type == "sphere":
        return np.eye(3) * (2.0 / 3.0 if shell else 0.4) * m * d.radius ** 2
    if d.type == "box" and not shell:
        a2, b2, c2 = (float(x) ** 2 for x in d.size)
        return np.diag([b2 + c2, a2 + c2, a2 + b2]) * m / 12.0
    if d.type == "box":
        return shapes.shell_inertia(*shapes.box_mesh(d.size), m)
    mesh = shapes.load_mesh(d)
    if shell:
        return shapes.shell_inertia(mesh.vertices, mesh.faces, m)
    import trimesh

    tm = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
    return np.asarray(tm.moment_inertia, dtype=float) * (m / tm.volume)


def orientation_of(axis, x_axis=None) -> np.ndarray:
    """The unit quaternion ``(w, x, y, z)`` of the rotation taking the body's z axis to
    ``axis``: the shortest one, or, with ``x_axis``, the one that also takes the body's x axis
    to ``x_axis``'s part across ``axis``."""
    if x_axis is not None:
        from scipy.spatial.transform import Rotation

        z = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
        x = np.asarray(x_axis, dtype=float)
        x = x - np.dot(x, z) * z
        x /= np.linalg.norm(x)
        xyzw = Rotation.from_matrix(np.c_[x, np.cross(z, x), z]).as_quat()
        return np.array([xyzw[3], xyzw[0], xyzw[1], xyzw[2]])
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    c = float(a[2])  # e_z . a
    # (1 + e_z . a, e_z x a), with 1 + c = (ax^2 + ay^2) / (1 - c) where it cancels
    w = 1.0 + c if c >= 0.0 else (a[0] ** 2 + a[1] ** 2) / (1.0 - c)
    q = np.array([w, -a[1], a[0], 0.0])
    m = np.linalg.norm(q)
    return q / m if m > 0.0 else np.array([0.0, 1.0, 0.0, 0.0])  # z to -z: half a turn about x


def rotation_matrix(q) -> np.ndarray:
    """``R(q)``: body-frame vectors to world, for the unit quaternion ``(w, x, y, z)``."""
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def angular_velocity_of(d: DebrisConfig) -> np.ndarray:
    """The world-frame angular velocity at t = 0 (rad/s): ``angular_velocity``, or
    ``tumble_rate_deg_s`` about ``tumble_axis``."""
    if d.tumble_rate_deg_s is None:
        return np.asarray(d.angular_velocity, dtype=float)
    axis = np.asarray(d.tumble_axis, dtype=float)
    return math.radians(d.tumble_rate_deg_s) * axis / np.linalg.norm(axis)
