"""Relative orbital motion, Hill / Clohessy-Wiltshire (docs/model.md §14.4): the check value of
the mean motion, a free node against the closed form over one orbit in two mappings of the
world frame, a net's centre of mass (internal forces cancel) and its work-energy balance, and a
free body's rotation in the rotating frame: an inertially still body, and the gravity-gradient
pitch libration at ``n sqrt(3 (I_t - I_a) / I_t)``; with ``orbit.j2``, Schweighart and
Sedwick's coefficients, a free node against their closed form and J2's along-track drift of
Clohessy-Wiltshire's bounded orbit."""

from __future__ import annotations

import math

import numpy as np
import pytest

import tethernet
from tethernet import runner
from tethernet.calibration import point_bodies
from tethernet.model.rigid import rotation_matrix
from tethernet.model.scenario import J2_EARTH, R_EARTH, ScenarioError, load_scenario
from tethernet.model.system import assemble, hill_axes

N_400 = 1.13137e-3  # rad/s at 400 km (docs/model.md §14.4)


def cw(t, n, x0, y0, z0, u0, v0, w0):
    """The closed form of docs/model.md §14.4 (Hill coordinates), positions (..., 3)."""
    s, c = np.sin(n * t), np.cos(n * t)
    x = (4 - 3 * c) * x0 + s / n * u0 + 2 / n * (1 - c) * v0
    y = 6 * (s - n * t) * x0 + y0 - 2 / n * (1 - c) * u0 + (4 * s - 3 * n * t) / n * v0
    z = z0 * c + w0 / n * s
    return np.stack([x, y, z], axis=-1)


def linear_orbit(t, w, kr, kn, x0, y0, z0, u0, v0, w0):
    """The closed form of ``x'' = 2 w y' + kr x``, ``y'' = -2 w x'``, ``z'' = -kn z``
    (docs/model.md §14.4) with ``w^2 > kr / 4``: ``y' + 2 w x = C`` holds, so ``x`` swings at
    ``W = sqrt(4 w^2 - kr)`` about ``2 w C / W^2`` and ``y`` drifts at ``C (1 - 4 w^2 /
    W^2)``. CW's (``w = n, kr = 3 n^2, kn = n^2``) and Schweighart-Sedwick's."""
    big_c = v0 + 2 * w * x0
    W, Wz = math.sqrt(4 * w * w - kr), math.sqrt(kn)
    s, c = np.sin(W * t), np.cos(W * t)
    xc = 2 * w * big_c / W ** 2
    x = xc + (x0 - xc) * c + u0 / W * s
    y = (y0 + (big_c - 2 * w * xc) * t
         - 2 * w * ((x0 - xc) * s / W + u0 * (1 - c) / W ** 2))
    z = z0 * np.cos(Wz * t) + w0 / Wz * np.sin(Wz * t)
    return np.stack([x, y, z], axis=-1)


def test_mean_motion_at_400_km():
    """``n = sqrt(mu / (R_E + 400 km)^3) = 1.13137e-3`` rad/s, a period of 92.56 min."""
    n = load_scenario({"name": "o", "orbit": {"altitude": 400e3}}).orbit.rate()
    assert n == pytest.approx(N_400, rel=1e-5)
    assert 2 * math.pi / n / 60 == pytest.approx(92.56, abs=0.01)
    assert load_scenario({"name": "o"}).orbit.rate() == 0.0  # no orbit by default


def test_orbit_input_is_checked():
    with pytest.raises(ScenarioError, match="give one of the two"):
        load_scenario({"name": "o", "orbit": {"altitude": 4e5, "mean_motion": 1e-3}})
    with pytest.raises(ScenarioError, match=r"orbit.along_track .*orthogonal"):
        load_scenario({"name": "o", "orbit": {"mean_motion": 1e-3, "radial": [1, 0, 0],
                                              "along_track": [1, 1, 0]}})
    with pytest.raises(ScenarioError, match=r"orbit.mean_motion = -1.0 .*> 0"):
        load_scenario({"name": "o", "orbit": {"mean_motion": -1.0}})
    with pytest.raises(ScenarioError, match=r"orbit.j2 = true needs orbit.altitude"):
        load_scenario({"name": "o", "orbit": {"mean_motion": 1e-3, "j2": True}})
    with pytest.raises(ScenarioError, match=r"orbit.inclination_deg = 181.0 .*\[0, 180\]"):
        load_scenario({"name": "o", "orbit": {"altitude": 4e5, "j2": True,
                                              "inclination_deg": 181.0}})
    with pytest.raises(ScenarioError, match=r"orbit.inclination_deg = 51.6 .*orbit.j2 = false"):
        load_scenario({"name": "o", "orbit": {"altitude": 4e5, "inclination_deg": 51.6}})


def test_j2_coefficients():
    """Schweighart and Sedwick's ``s = 3 J2 R_E^2 / (8 r^2) (1 + 3 cos 2i)``, ``c = sqrt(1 +
    s)``: at 780 km (``(R_E / r)^2 = 0.793940``) ``s = 1.5 J2 (R_E / r)^2 = 1.28931e-3``
    equatorial and ``-6.0240e-4`` at 98.5 deg (``1 + 3 cos 197 deg = -1.86891``); the
    coefficients ``n c``, ``(5 c^2 - 2) n^2``, ``(3 c^2 - 2) n^2``, ``3 n^2``. Without
    ``j2`` they are CW's ``n, 3 n^2, n^2, 3 n^2`` to the bit, and all 0 without an orbit."""
    assert (R_EARTH / (R_EARTH + 780e3)) ** 2 == pytest.approx(0.793940, abs=1e-6)
    for inc, s_want in ((0.0, 1.28931e-3), (98.5, -6.0240e-4)):
        o = load_scenario({"name": "o", "orbit": {"altitude": 780e3, "j2": True,
                                                  "inclination_deg": inc}}).orbit
        assert o.j2_factor() == pytest.approx(s_want, rel=1e-4)
        n, c = o.rate(), math.sqrt(1 + s_want)
        assert o.terms() == pytest.approx((n * c, (5 * c * c - 2) * n * n,
                                           (3 * c * c - 2) * n * n, 3 * n * n), rel=1e-7)
    assert 1.5 * J2_EARTH * 0.793940 == pytest.approx(1.28931e-3, rel=1e-5)
    o = load_scenario({"name": "o", "orbit": {"altitude": 780e3}}).orbit
    n = o.rate()
    assert o.j2_factor() == 0.0
    assert o.terms() == (n, 3.0 * n * n, n * n, 3.0 * n * n)
    assert load_scenario({"name": "o"}).orbit.terms() == (0.0, 0.0, 0.0, 0.0)


def _point(s, pos, vel, tmp_path):
    """Run one free point body (no threads) from ``pos``, ``vel`` (world frame)."""
    net = point_bodies([1.0], [0.01], ["kevlar"], [True])
    return runner.run_model(assemble(s, net=net, state=(np.array([pos], float),
                                                        np.array([vel], float))), tmp_path)


@pytest.mark.parametrize("frame", [
    {},  # world = Hill
    {"origin": [5.0, -3.0, 2.0], "radial": [0.0, 0.0, 1.0], "along_track": [1.0, 0.0, 0.0]}])
def test_a_free_node_follows_the_closed_form_over_one_orbit(frame, tmp_path):
    """A node drifting from 100 m off the reference point at centimetres per second, at 400 km,
    over one orbit (92.6 min): its Hill coordinates match the closed form to 1e-9 of the
    trajectory's size, also with the world frame mapped onto Hill's turned and shifted; the
    work-energy balance (the CW forces' power is external work) closes to 1e-9."""
    period = 2 * math.pi / N_400
    s = tethernet.load_scenario({
        "name": "cw", "duration": period, "orbit": {"altitude": 400e3, **frame},
        "net": {"beta": 0.0},  # no threads
        "contact": {"self_contact": False}, "output": {"interval": period / 50},
        "integrator": {"dopri5": {"rtol": 1e-12, "atol": 1e-12}}})
    axes, origin = hill_axes(s.orbit), np.asarray(s.orbit.origin)
    hill0, hill_v0 = np.array([100.0, -40.0, 30.0]), np.array([0.02, -0.15, 0.01])
    r = _point(s, origin + hill0 @ axes, hill_v0 @ axes, tmp_path)
    got = (r.node_position[:, 0, :] - origin) @ axes.T
    n = s.orbit.rate()
    want = cw(r.time[:, None], n, *hill0, *hill_v0)[:, 0, :]
    scale = np.max(np.linalg.norm(want, axis=1))
    assert np.max(np.linalg.norm(got - want, axis=1)) < 1e-9 * scale
    assert r.summary["energy_balance_error"] < 1e-9
    # the general closed form is CW's for CW's coefficients
    assert np.allclose(linear_orbit(r.time[:, None], n, 3 * n * n, n * n, *hill0, *hill_v0),
                       cw(r.time[:, None], n, *hill0, *hill_v0), rtol=0, atol=1e-9 * scale)


def test_j2_free_node_follows_schweighart_sedwick(tmp_path):
    """With ``orbit.j2`` at 400 km and 51.6 deg (``s = 1.1e-4``), over one orbit: a node from
    100 m off follows the closed form of Schweighart and Sedwick's equations to 1e-9 of its
    trajectory's size (and ends 0.62 m from CW's), the work-energy balance closes to 1e-9; and
    a node started on CW's bounded orbit (``y' = -2 n x``) drifts along-track by J2's ``6 pi s
    x0``-like 0.2 m per orbit, while one on Schweighart-Sedwick's (``y' = -2 n c x``) returns
    to 1e-6 m."""
    orbit = {"altitude": 400e3, "j2": True, "inclination_deg": 51.6}
    s = tethernet.load_scenario({"name": "ss", "orbit": orbit, "net": {"beta": 0.0},
                                 "contact": {"self_contact": False}})
    w, kr, kn, _ = s.orbit.terms()
    n = s.orbit.rate()
    period = 2 * math.pi / math.sqrt(4 * w * w - kr)  # the in-plane swing, n sqrt(1 - s)
    s = tethernet.load_scenario({**s.to_dict(), "duration": period,
                                 "output": {"interval": period / 50},
                                 "integrator": {"dopri5": {"rtol": 1e-12, "atol": 1e-12}}})
    assert 1.0e-4 < s.orbit.j2_factor() < 1.2e-4
    hill0, hill_v0 = np.array([100.0, -40.0, 30.0]), np.array([0.02, -0.15, 0.01])
    r = _point(s, hill0, hill_v0, tmp_path / "a")
    got = r.node_position[:, 0, :]
    want = linear_orbit(r.time[:, None], w, kr, kn, *hill0, *hill_v0)[:, 0, :]
    scale = np.max(np.linalg.norm(want, axis=1))
    assert np.max(np.linalg.norm(got - want, axis=1)) < 1e-9 * scale
    off_cw = np.linalg.norm(got[-1] - cw(r.time[-1], n, *hill0, *hill_v0))
    assert 0.5 < off_cw < 0.8
    assert r.summary["energy_balance_error"] < 1e-9
    x0 = 100.0
    for v0, drift in ((-2 * n * x0, (0.15, 0.3)), (-2 * w * x0, (0.0, 1e-6))):
        r = _point(s, [x0, 0.0, 0.0], [0.0, v0, 0.0], tmp_path / f"b{v0}")
        end = r.node_position[-1, 0, :]
        assert drift[0] <= abs(end[1]) < drift[1]
        assert abs(end[0] - x0) < 1e-6


@pytest.mark.parametrize("method", [
    "dopri5", pytest.param("dopri5-rkc", marks=pytest.mark.slow),
    pytest.param("semi-implicit", marks=pytest.mark.slow)])
def test_a_nets_centre_of_mass_follows_the_closed_form(method, tmp_path):
    """The paper's deployment in a fast orbit (n = 0.3 rad/s, so the frame's forces matter in
    2.5 s), by every method: the threads' forces cancel in the sum, so the net's centre of mass
    follows the closed form from its own initial state (to 1e-7 m over metres), while the net
    opens; the work-energy balance, the CW forces' power booked as external work, closes as
    well as the method's own without the orbit, within 1.5 times (dopri5: 1.0e-5 against
    7.2e-6, the threads' snaps set it; semi-implicit 1.1e-2 against 9.3e-3, its fixed step)."""
    base = tethernet.load_scenario("deployment").to_dict()
    base.update(integrator={"method": method}, output={"interval": 0.05})
    s = tethernet.load_scenario({**base, "orbit": {"mean_motion": 0.3}})
    r = runner.run_model(assemble(s), tmp_path / "orbit")
    still = runner.run_model(assemble(tethernet.load_scenario(base)), tmp_path / "still")
    m = np.asarray(r.net["node_mass"])
    com = np.einsum("i,tij->tj", m, r.node_position) / m.sum()
    com_v = np.einsum("i,tij->tj", m, r.node_velocity) / m.sum()
    want = cw(r.time, 0.3, *com[0], *com_v[0])
    assert np.max(np.linalg.norm(com - want, axis=1)) < 1e-7
    assert np.ptp(com[:, 2]) > 1.0  # it did move: the frame's forces were on
    assert r.summary["energy_balance_error"] < 1.5 * still.summary["energy_balance_error"]
    assert r.summary["momentum_drift"] is None  # an external field acts


def _body(tmp_path, n, duration, axis, inertia, angular_velocity, interval):
    """A free body at the reference point, alone (one point node 1 km along-track, at rest
    there: an equilibrium of the CW equations), in an orbit of mean motion ``n`` (or, a dict,
    that ``[orbit]``)."""
    orbit = n if isinstance(n, dict) else {"mean_motion": n}
    s = tethernet.load_scenario({
        "name": "gg", "duration": duration, "orbit": orbit, "net": {"beta": 0.0},
        "contact": {"self_contact": False}, "output": {"interval": interval},
        "integrator": {"dopri5": {"rtol": 1e-11, "atol": 1e-12}},
        "debris": [{"center": [0.0, 0.0, 0.0], "axis": axis, "motion": "free", "mass": 10.0,
                    "inertia": inertia, "angular_velocity": angular_velocity}]})
    return _point(s, [0.0, 1e3, 0.0], [0.0, 0.0, 0.0], tmp_path)


@pytest.mark.parametrize("orbit", [0.05, {"altitude": 780e3, "j2": True}])
def test_a_body_still_in_inertial_space_turns_back_at_the_mean_motion(orbit, tmp_path):
    """A body of isotropic inertia that does not rotate in inertial space turns at ``-n`` about
    the orbit normal in Hill's frame, for ever: started so, its relative angular velocity stays
    ``-n z`` (1e-12 rad/s) and its orientation turns by ``-n t``; with ``orbit.j2`` the frame
    turns at ``n c`` (docs/model.md §14.4), and so the body in it."""
    n = orbit if not isinstance(orbit, dict) else load_scenario(
        {"name": "o", "orbit": orbit}).orbit.terms()[0]
    r = _body(tmp_path, orbit, 20.0, [0.0, 0.0, 1.0], [[2.0, 0, 0], [0, 2.0, 0], [0, 0, 2.0]],
              [0.0, 0.0, -n], 1.0)
    w = r.body_angular_velocity[:, 0, :]
    assert np.max(np.abs(w - [0.0, 0.0, -n])) < 1e-12
    angle = [math.atan2(R[1, 0], R[0, 0]) for R in map(rotation_matrix,
                                                          r.body_orientation[:, 0, :])]
    assert np.allclose(np.unwrap(angle), -n * r.time, atol=1e-9)
    assert np.allclose(r.body_position[:, 0, :], 0.0, atol=1e-12)


def test_gravity_gradient_pitch_libration(tmp_path):
    """A body whose symmetry axis lies in the orbit plane, 2 mrad off the radial, at rest in
    Hill's frame: the gravity-gradient torque ``3 n^2 r x (I r)`` swings it about the radial at
    ``omega_p = n sqrt(3 (I_t - I_a) / I_t)`` (linearised pitch, docs/model.md §14.4), here
    ``n sqrt(3/2)``: its pitch follows ``theta0 cos(omega_p t)`` to 1e-7 rad over one swing
    (the pendulum's own correction is 1e-8 rad); the energy balance, the frame's and the
    torque's power booked as external work, closes to 1e-8."""
    n, theta0 = 0.1, 0.002
    omega_p = n * math.sqrt(3.0 * (2.0 - 1.0) / 2.0)
    period = 2 * math.pi / omega_p
    r = _body(tmp_path, n, period, [math.cos(theta0), math.sin(theta0), 0.0],
              [[2.0, 0, 0], [0, 2.0, 0], [0, 0, 1.0]], [0.0, 0.0, 0.0], period / 100)
    axis = np.array([rotation_matrix(q)[:, 2] for q in r.body_orientation[:, 0, :]])
    pitch = np.arctan2(axis[:, 1], axis[:, 0])
    assert np.max(np.abs(pitch - theta0 * np.cos(omega_p * r.time))) < 1e-7
    assert np.max(np.abs(axis[:, 2])) < 1e-12  # stays in the orbit plane
    assert r.summary["energy_balance_error"] < 1e-8


def test_a_spin_fixed_in_inertial_space_turns_back_in_hills_frame(tmp_path):
    """A body of isotropic inertia spinning at 0.4 rad/s about the radial, as seen in inertial
    space: the spin keeps its inertial direction, so in Hill's frame (which turns at ``n``
    about the orbit normal) the relative angular velocity is ``Rz(-n t) (0.4, 0, 0) - n z``
    (1e-10 rad/s over 30 s; it exercises the frame's term ``n I (omega x z)``)."""
    n, spin = 0.05, 0.4
    r = _body(tmp_path, n, 30.0, [0.0, 0.0, 1.0], [[2.0, 0, 0], [0, 2.0, 0], [0, 0, 2.0]],
              [spin, 0.0, -n], 1.0)
    c, s = np.cos(n * r.time), np.sin(n * r.time)
    want = np.stack([spin * c, -spin * s, np.full_like(c, -n)], axis=1)
    assert np.max(np.abs(r.body_angular_velocity[:, 0, :] - want)) < 1e-10


def test_a_tumbling_body_keeps_the_jacobi_integral(tmp_path):
    """An asymmetric body tumbling in a circular orbit: gravity gradient and the frame's rotation
    exchange energy with its relative rotation, and what stays is Jacobi's integral
    ``1/2 omega . I omega - 1/2 n^2 z . I z + 3/2 n^2 r . I r`` (``omega`` relative to Hill's
    frame, ``r`` and ``z`` the radial and orbit normal in the body frame): to 1e-9 of its
    kinetic part over 60 s, while that kinetic part changes by per cent."""
    n = 0.1
    inertia = np.diag([3.0, 2.0, 1.5])
    r = _body(tmp_path, n, 60.0, [0.3, 0.5, 0.8], inertia.tolist(), [0.2, -0.1, 0.3], 0.5)
    jacobi, kinetic = [], []
    for q, w_world in zip(r.body_orientation[:, 0, :], r.body_angular_velocity[:, 0, :]):
        rot = rotation_matrix(q)
        w, rad, nor = rot.T @ w_world, rot.T @ [1.0, 0.0, 0.0], rot.T @ [0.0, 0.0, 1.0]
        kinetic.append(0.5 * w @ inertia @ w)
        jacobi.append(kinetic[-1] - 0.5 * n * n * nor @ inertia @ nor
                      + 1.5 * n * n * rad @ inertia @ rad)
    jacobi, kinetic = np.array(jacobi), np.array(kinetic)
    assert np.ptp(kinetic) > 0.01 * kinetic[0]
    assert np.ptp(jacobi) < 1e-9 * kinetic[0]
    assert r.summary["energy_balance_error"] < 1e-8
