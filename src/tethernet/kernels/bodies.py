"""The debris as bodies (docs/model.md §14): fixed in the frame, free (a 6-DOF rigid body whose
state is a block of ``y``, layout.py), or moving on a prescribed law (kinematic, infinite mass).

A body's frame has its z axis along the cylinder's axis (the ground's normal). A free body's
block holds its centre of mass ``c`` (m), orientation quaternion ``q = (w, x, y, z)``, scalar
first, rotating body-frame vectors into the world frame, velocity ``v`` (m/s, world) and
angular velocity ``omega`` (rad/s, body frame). Its equations (:func:`free_body_rates`):

    c' = v,   q' = 1/2 q (x) (0, omega),   M v' = F + M g,
    I omega' = tau - omega x (I omega),

``F`` and ``tau`` (body frame) the contacts' force and torque about ``c``; in orbit
(``System.orbit_terms[0]`` not 0, orbit.py) ``M v'`` adds the Clohessy-Wiltshire force and
``I omega'`` the terms of the frame's rotation and the gravity-gradient torque, ``omega`` being
relative to Hill's frame. A prescribed body
moves at the constant velocity ``v`` and spins at the constant world angular velocity ``w``
about its centre: ``c(t) = c0 + v t``, ``q(t) = exp(w t / 2) (x) q0``.
"""

import math

from . import kernel
from .layout import BODY_ANGULAR_VELOCITY, BODY_CENTER, BODY_ORIENTATION, BODY_VELOCITY
from .orbit import frame_angular_rate, hill_acceleration

FIXED = 0
FREE = 1
PRESCRIBED = 2
MOTIONS = {"fixed": FIXED, "free": FREE, "prescribed": PRESCRIBED}


@kernel(inline="always")
def rotate(qw, qx, qy, qz, vx, vy, vz):
    """``R(q) v`` for the unit quaternion ``q``."""
    # t = 2 q_v x v, R v = v + w t + q_v x t
    tx = 2.0 * (qy * vz - qz * vy)
    ty = 2.0 * (qz * vx - qx * vz)
    tz = 2.0 * (qx * vy - qy * vx)
    return (vx + qw * tx + qy * tz - qz * ty, vy + qw * ty + qz * tx - qx * tz,
            vz + qw * tz + qx * ty - qy * tx)


@kernel(inline="always")
def rotate_back(qw, qx, qy, qz, vx, vy, vz):
    """``R(q)^T v`` for the unit quaternion ``q``."""
    return rotate(qw, -qx, -qy, -qz, vx, vy, vz)


@kernel(inline="always")
def unit_quaternion(qw, qx, qy, qz):
    m = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    return qw / m, qx / m, qy / m, qz / m


@kernel(inline="always")
def free_orientation(y, b):
    """The unit quaternion of the free body whose block begins at ``y[b]``."""
    o = b + BODY_ORIENTATION
    return unit_quaternion(y[o], y[o + 1], y[o + 2], y[o + 3])


@kernel(inline="always")
def spun(system, d, t):
    """The orientation of the prescribed body ``d`` at ``t``: ``exp(w t / 2) (x) q0``."""
    wx, wy, wz = system.debris_spin[d, 0], system.debris_spin[d, 1], system.debris_spin[d, 2]
    q0w, q0x, q0y, q0z = (system.debris_orientation[d, 0], system.debris_orientation[d, 1],
                          system.debris_orientation[d, 2], system.debris_orientation[d, 3])
    rate = math.sqrt(wx * wx + wy * wy + wz * wz)
    if rate == 0.0:
        return q0w, q0x, q0y, q0z
    half = 0.5 * rate * t
    s = math.sin(half) / rate
    pw, px, py, pz = math.cos(half), s * wx, s * wy, s * wz
    return (pw * q0w - px * q0x - py * q0y - pz * q0z, pw * q0x + px * q0w + py * q0z - pz * q0y,
            pw * q0y - px * q0z + py * q0w + pz * q0x, pw * q0z + px * q0y - py * q0x + pz * q0w)


@kernel(inline="always")
def body_pose(system, d, t, y, extended):
    """Debris ``d``'s centre and orientation at ``t`` (state ``y`` for a free body):
    ``(cx, cy, cz, qw, qx, qy, qz)``, ``q`` a unit quaternion. ``extended`` None (the paper's
    net, steppers/drive.py: every body fixed) compiles the fixed body's pose only; so in
    :func:`debris_pose` and :func:`body_motion`."""
    if extended is not None:
        motion = system.debris_motion[d]
        if motion == FREE:
            b = system.debris_block[d]
            qw, qx, qy, qz = free_orientation(y, b)
            return (y[b + BODY_CENTER], y[b + BODY_CENTER + 1], y[b + BODY_CENTER + 2],
                    qw, qx, qy, qz)
        if motion == PRESCRIBED:
            qw, qx, qy, qz = spun(system, d, t)
            return (system.debris_center[d, 0] + system.debris_velocity[d, 0] * t,
                    system.debris_center[d, 1] + system.debris_velocity[d, 1] * t,
                    system.debris_center[d, 2] + system.debris_velocity[d, 2] * t,
                    qw, qx, qy, qz)
    return (system.debris_center[d, 0], system.debris_center[d, 1], system.debris_center[d, 2],
            system.debris_orientation[d, 0], system.debris_orientation[d, 1],
            system.debris_orientation[d, 2], system.debris_orientation[d, 3])


@kernel(inline="always")
def debris_pose(system, d, t, y, extended):
    """Debris ``d``'s centre and axis (the ground: a point of its plane and its normal) at
    ``t``: ``(cx, cy, cz, ax, ay, az)``. A fixed body's are the run's constants."""
    if extended is not None:
        if system.debris_motion[d] != FIXED:
            cx, cy, cz, qw, qx, qy, qz = body_pose(system, d, t, y, extended)
            ax, ay, az = rotate(qw, qx, qy, qz, 0.0, 0.0, 1.0)
            return cx, cy, cz, ax, ay, az
    return (system.debris_center[d, 0], system.debris_center[d, 1], system.debris_center[d, 2],
            system.debris_axis[d, 0], system.debris_axis[d, 1], system.debris_axis[d, 2])


@kernel(inline="always")
def body_motion(system, d, t, y, extended):
    """Debris ``d``'s velocity and angular velocity, both in the world frame, at ``t``:
    ``(vx, vy, vz, wx, wy, wz)`` (zero for a fixed body)."""
    if extended is not None:
        motion = system.debris_motion[d]
        if motion == FREE:
            b = system.debris_block[d]
            qw, qx, qy, qz = free_orientation(y, b)
            wx, wy, wz = rotate(qw, qx, qy, qz, y[b + BODY_ANGULAR_VELOCITY],
                                y[b + BODY_ANGULAR_VELOCITY + 1],
                                y[b + BODY_ANGULAR_VELOCITY + 2])
            return (y[b + BODY_VELOCITY], y[b + BODY_VELOCITY + 1], y[b + BODY_VELOCITY + 2],
                    wx, wy, wz)
        if motion == PRESCRIBED:
            return (system.debris_velocity[d, 0], system.debris_velocity[d, 1],
                    system.debris_velocity[d, 2], system.debris_spin[d, 0],
                    system.debris_spin[d, 1], system.debris_spin[d, 2])
    return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0


@kernel(inline="always")
def point_velocity(vx, vy, vz, wx, wy, wz, rx, ry, rz):
    """Velocity ``v + w x r`` of the body point at ``r`` from its centre."""
    return vx + wy * rz - wz * ry, vy + wz * rx - wx * rz, vz + wx * ry - wy * rx


@kernel
def body_point(system, d, t, y, ox, oy, oz):
    """The point of debris ``d`` at ``o`` (body frame) at ``t``: its position, velocity and
    offset from the centre ``r = R(q) o`` (world frame), 9 values. Compiled once, not inlined:
    copied into every line vertex and thrust, it cost a cold compile about 40 s."""
    cx, cy, cz, qw, qx, qy, qz = body_pose(system, d, t, y, True)
    rx, ry, rz = rotate(qw, qx, qy, qz, ox, oy, oz)
    vx, vy, vz, wx, wy, wz = body_motion(system, d, t, y, True)
    ux, uy, uz = point_velocity(vx, vy, vz, wx, wy, wz, rx, ry, rz)
    return cx + rx, cy + ry, cz + rz, ux, uy, uz, rx, ry, rz


@kernel(inline="always")
def push_body(body_force, body_torque, d, fx, fy, fz, rx, ry, rz):
    """Add the force ``f`` at ``r`` from debris ``d``'s centre (world frame) to its
    ``body_force`` and its moment ``r x f`` to its ``body_torque``."""
    body_force[d, 0] += fx
    body_force[d, 1] += fy
    body_force[d, 2] += fz
    body_torque[d, 0] += ry * fz - rz * fy
    body_torque[d, 1] += rz * fx - rx * fz
    body_torque[d, 2] += rx * fy - ry * fx


@kernel
def free_body_rates(y, dydt, system, force, torque):
    """Write every free body's block of ``dydt`` (module docstring) from the contacts'
    ``force`` and ``torque`` about its centre (world frame, ``Work.body_force``,
    ``body_torque``), gravity and the orbit (orbit.py); return the power of gravity and of the
    orbit's terms on the bodies (W)."""
    gx, gy, gz = system.gravity[0], system.gravity[1], system.gravity[2]
    power = 0.0
    for d in range(system.debris_motion.shape[0]):
        if system.debris_motion[d] != FREE:
            continue
        b = system.debris_block[d]
        m = system.debris_mass[d]
        qw, qx, qy, qz = (y[b + BODY_ORIENTATION], y[b + BODY_ORIENTATION + 1],
                          y[b + BODY_ORIENTATION + 2], y[b + BODY_ORIENTATION + 3])
        uw, ux, uy, uz = unit_quaternion(qw, qx, qy, qz)
        vx, vy, vz = y[b + BODY_VELOCITY], y[b + BODY_VELOCITY + 1], y[b + BODY_VELOCITY + 2]
        wx, wy, wz = (y[b + BODY_ANGULAR_VELOCITY], y[b + BODY_ANGULAR_VELOCITY + 1],
                      y[b + BODY_ANGULAR_VELOCITY + 2])
        dydt[b + BODY_CENTER] = vx
        dydt[b + BODY_CENTER + 1] = vy
        dydt[b + BODY_CENTER + 2] = vz
        # q' = 1/2 q (x) (0, omega)
        dydt[b + BODY_ORIENTATION] = -0.5 * (qx * wx + qy * wy + qz * wz)
        dydt[b + BODY_ORIENTATION + 1] = 0.5 * (qw * wx + qy * wz - qz * wy)
        dydt[b + BODY_ORIENTATION + 2] = 0.5 * (qw * wy + qz * wx - qx * wz)
        dydt[b + BODY_ORIENTATION + 3] = 0.5 * (qw * wz + qx * wy - qy * wx)
        dydt[b + BODY_VELOCITY] = force[d, 0] / m + gx
        dydt[b + BODY_VELOCITY + 1] = force[d, 1] / m + gy
        dydt[b + BODY_VELOCITY + 2] = force[d, 2] / m + gz
        power += m * (gx * vx + gy * vy + gz * vz)
        orbit = system.orbit_terms[0] != 0.0
        if orbit:
            ax, ay, az = hill_acceleration(system.orbit_terms, system.orbit_axes,
                                           system.orbit_origin,
                                           y[b + BODY_CENTER], y[b + BODY_CENTER + 1],
                                           y[b + BODY_CENTER + 2], vx, vy, vz)
            dydt[b + BODY_VELOCITY] += ax
            dydt[b + BODY_VELOCITY + 1] += ay
            dydt[b + BODY_VELOCITY + 2] += az
            power += m * (ax * vx + ay * vy + az * vz)
        # I omega' = tau - omega x (I omega), in the body frame
        tx, ty, tz = rotate_back(uw, ux, uy, uz, torque[d, 0], torque[d, 1], torque[d, 2])
        inertia = system.debris_inertia[d]
        lx = inertia[0, 0] * wx + inertia[0, 1] * wy + inertia[0, 2] * wz
        ly = inertia[1, 0] * wx + inertia[1, 1] * wy + inertia[1, 2] * wz
        lz = inertia[2, 0] * wx + inertia[2, 1] * wy + inertia[2, 2] * wz
        rx = tx - (wy * lz - wz * ly)
        ry = ty - (wz * lx - wx * lz)
        rz = tz - (wx * ly - wy * lx)
        if orbit:
            axes = system.orbit_axes
            ex, ey, ez = rotate_back(uw, ux, uy, uz, axes[0, 0], axes[0, 1], axes[0, 2])
            nx, ny, nz = rotate_back(uw, ux, uy, uz, axes[2, 0], axes[2, 1], axes[2, 2])
            fx, fy, fz, p_frame = frame_angular_rate(system.orbit_terms, inertia, wx, wy, wz,
                                                     ex, ey, ez, nx, ny, nz)
            rx += fx
            ry += fy
            rz += fz
            power += p_frame
        inverse = system.debris_inverse_inertia[d]
        for c in range(3):
            dydt[b + BODY_ANGULAR_VELOCITY + c] = (inverse[c, 0] * rx + inverse[c, 1] * ry
                                                   + inverse[c, 2] * rz)
    return power


@kernel(inline="always")
def _kinetic_energy(system, d, v, w):
    """``1/2 M |v|^2 + 1/2 omega . I omega`` of the free body ``d`` (J)."""
    inertia = system.debris_inertia[d]
    energy = 0.5 * system.debris_mass[d] * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    for r in range(3):
        for c in range(3):
            energy += 0.5 * w[r] * inertia[r, c] * w[c]
    return energy


@kernel
def body_kinetic_energy(y, system):
    """The free bodies' kinetic energy (J)."""
    energy = 0.0
    for d in range(system.debris_motion.shape[0]):
        if system.debris_motion[d] == FREE:
            b = system.debris_block[d]
            energy += _kinetic_energy(system, d, y[b + BODY_VELOCITY: b + BODY_VELOCITY + 3],
                                      y[b + BODY_ANGULAR_VELOCITY: b + BODY_ANGULAR_VELOCITY + 3])
    return energy


@kernel
def normalise_orientations(y, system):
    """Bring every free body's quaternion back to unit length (after an accepted step)."""
    for d in range(system.debris_motion.shape[0]):
        if system.debris_motion[d] != FREE:
            continue
        qw, qx, qy, qz = free_orientation(y, system.debris_block[d])
        o = system.debris_block[d] + BODY_ORIENTATION
        y[o] = qw
        y[o + 1] = qx
        y[o + 2] = qy
        y[o + 3] = qz


@kernel
def apply_impulse(y, system, d, jx, jy, jz, rx, ry, rz):
    """Apply the impulse ``j`` (N s, world frame) at ``r`` from its centre to the free body
    ``d``'s velocities in ``y``: ``v += j / M``, ``omega += I^-1 R^T (r x j)``; return the
    change of its kinetic energy (J)."""
    b = system.debris_block[d]
    m = system.debris_mass[d]
    v = y[b + BODY_VELOCITY: b + BODY_VELOCITY + 3]
    w = y[b + BODY_ANGULAR_VELOCITY: b + BODY_ANGULAR_VELOCITY + 3]
    before = _kinetic_energy(system, d, v, w)
    v[0] += jx / m
    v[1] += jy / m
    v[2] += jz / m
    qw, qx, qy, qz = free_orientation(y, b)
    lx, ly, lz = rotate_back(qw, qx, qy, qz, ry * jz - rz * jy, rz * jx - rx * jz,
                             rx * jy - ry * jx)
    inverse = system.debris_inverse_inertia[d]
    for c in range(3):
        w[c] += inverse[c, 0] * lx + inverse[c, 1] * ly + inverse[c, 2] * lz
    return _kinetic_energy(system, d, v, w) - before
