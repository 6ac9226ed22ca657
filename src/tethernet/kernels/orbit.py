"""Relative orbital motion (docs/model.md §14.4): the world frame is taken as Hill's frame of a
circular reference orbit of mean motion ``n``, so every node and free body feels the
Clohessy-Wiltshire accelerations (with ``orbit.j2``, Schweighart and Sedwick's linearised
``J_2`` form of them), and a free body's rotation, relative to that rotating frame, feels the
frame's rotation and the gravity-gradient torque.

``System.orbit_terms`` holds the equations' coefficients (``model/scenario.py:
OrbitConfig.terms``): the frame's rate ``w`` (rad/s; ``n``, or ``n c`` with ``J_2``), the
radial and normal stiffnesses ``k_r``, ``k_n`` (1/s^2; ``3 n^2`` and ``n^2``, or ``(5 c^2 - 2)
n^2`` and ``(3 c^2 - 2) n^2``) and the gravity gradient's ``3 n^2``. ``System.orbit_axes``
holds the Hill frame's unit axes in world coordinates, one per row -- radial (outward),
along-track, orbit normal -- and ``System.orbit_origin`` the world point on the reference
orbit. ``orbit_terms[0] = 0`` is no orbit: no kernel reads the rest then.
"""

from . import kernel


@kernel(inline="always")
def hill_acceleration(terms, axes, origin, px, py, pz, vx, vy, vz):
    """The Clohessy-Wiltshire acceleration (m/s^2, world frame) at position ``p`` moving at
    ``v`` (world, relative to the rotating frame): with ``x, y, z`` the radial, along-track and
    normal coordinates of ``p - origin`` and ``w, k_r, k_n = terms[:3]``,

        a = (2 w y' + k_r x) e_r - 2 w x' e_t - k_n z e_n,

    which is ``(2 n y' + 3 n^2 x) e_r - 2 n x' e_t - n^2 z e_n`` without ``J_2``. Its power
    ``a . v = k_r x x' - k_n z z'`` per unit mass (the Coriolis part does none)."""
    rx, ry, rz = px - origin[0], py - origin[1], pz - origin[2]
    x = rx * axes[0, 0] + ry * axes[0, 1] + rz * axes[0, 2]
    z = rx * axes[2, 0] + ry * axes[2, 1] + rz * axes[2, 2]
    xd = vx * axes[0, 0] + vy * axes[0, 1] + vz * axes[0, 2]
    yd = vx * axes[1, 0] + vy * axes[1, 1] + vz * axes[1, 2]
    a_r = 2.0 * terms[0] * yd + terms[1] * x
    a_t = -2.0 * terms[0] * xd
    a_n = -terms[2] * z
    return (a_r * axes[0, 0] + a_t * axes[1, 0] + a_n * axes[2, 0],
            a_r * axes[0, 1] + a_t * axes[1, 1] + a_n * axes[2, 1],
            a_r * axes[0, 2] + a_t * axes[1, 2] + a_n * axes[2, 2])


@kernel(inline="always")
def frame_angular_rate(terms, inertia, wx, wy, wz, rx, ry, rz, zx, zy, zz):
    """The part of a free body's ``I omega'`` (body frame, N m) that its rotation relative to
    Hill's frame owes to the orbit, with ``omega`` relative to the frame, ``r`` and ``z`` the
    radial and orbit-normal axes in the body frame, ``n = terms[0]`` the frame's rate, ``3 n^2
    = terms[3]`` and ``Omega = omega + n z`` the body's inertial angular velocity:

        -(Omega x I Omega - omega x I omega) + 3 n^2 r x (I r) + n I (omega x z),

    from Euler's equations for ``Omega`` (``d z / dt = -omega x z`` in the body frame) and the
    gravity-gradient torque of a circular orbit. Returns it and its power on the relative
    rotational energy ``1/2 omega . I omega`` (W), ``omega`` dotted with it."""
    n = terms[0]
    ox, oy, oz = wx + n * zx, wy + n * zy, wz + n * zz
    lx = inertia[0, 0] * ox + inertia[0, 1] * oy + inertia[0, 2] * oz
    ly = inertia[1, 0] * ox + inertia[1, 1] * oy + inertia[1, 2] * oz
    lz = inertia[2, 0] * ox + inertia[2, 1] * oy + inertia[2, 2] * oz
    hx = inertia[0, 0] * wx + inertia[0, 1] * wy + inertia[0, 2] * wz
    hy = inertia[1, 0] * wx + inertia[1, 1] * wy + inertia[1, 2] * wz
    hz = inertia[2, 0] * wx + inertia[2, 1] * wy + inertia[2, 2] * wz
    gx = inertia[0, 0] * rx + inertia[0, 1] * ry + inertia[0, 2] * rz
    gy = inertia[1, 0] * rx + inertia[1, 1] * ry + inertia[1, 2] * rz
    gz = inertia[2, 0] * rx + inertia[2, 1] * ry + inertia[2, 2] * rz
    cx, cy, cz = wy * zz - wz * zy, wz * zx - wx * zz, wx * zy - wy * zx  # omega x z
    k = terms[3]
    tx = (-(oy * lz - oz * ly) + (wy * hz - wz * hy) + k * (ry * gz - rz * gy)
          + n * (inertia[0, 0] * cx + inertia[0, 1] * cy + inertia[0, 2] * cz))
    ty = (-(oz * lx - ox * lz) + (wz * hx - wx * hz) + k * (rz * gx - rx * gz)
          + n * (inertia[1, 0] * cx + inertia[1, 1] * cy + inertia[1, 2] * cz))
    tz = (-(ox * ly - oy * lx) + (wx * hy - wy * hx) + k * (rx * gy - ry * gx)
          + n * (inertia[2, 0] * cx + inertia[2, 1] * cy + inertia[2, 2] * cz))
    return tx, ty, tz, wx * tx + wy * ty + wz * tz
