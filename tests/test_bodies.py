"""Free and prescribed debris (docs/model.md §14): the rigid body's own motion, the laws a net
and a free body obey together, and what the bristle does on a spinning body."""

import math

import numpy as np
import pytest

import tethernet
from tethernet.calibration import point_bodies
from tethernet.model.rigid import inertia_of, mass_of, orientation_of, rotation_matrix
from tethernet.model.scenario import DebrisConfig, ScenarioError, load_scenario
from tethernet.model.system import assemble
from tethernet.runner import run_model

pytestmark = pytest.mark.slow

# the paper's inner node (docs/model.md §3)
NODE_MASS = 9.047786842338604e-3
NODE_RADIUS = 0.011447142425533319


def _body_frame(r, name):
    """A sample field of debris 0 in its own frame (angular velocity)."""
    q = r.body_orientation[:, 0]
    return np.einsum("kji,kj->ki", np.array([rotation_matrix(x) for x in q]),
                     getattr(r, name)[:, 0])


def _alone(tmp_path, body: dict, duration: float, rtol: float = 1e-12, **more):
    """A free body and, 100 m away, a net at rest that never touches it."""
    data = {"name": "body-alone", "duration": duration,
            "net": {"nodes_per_side": 2},
            "initial": {"center": [100.0, 0.0, 0.0], "fold": 1.0,
                        "corner_mass_velocity": [0.0, 0.0, 0.0]},
            "debris": [{"type": "cylinder", "center": [0.0, 0.0, 0.0], "radius": 1.0,
                        "height": 2.0, "motion": "free", **body}],
            "contact": {"self_contact": False},
            "integrator": {"dopri5": {"rtol": rtol, "atol": rtol}},
            "output": {"interval": duration / 200}, **more}
    return tethernet.run(data, out=tmp_path / "run")


def test_shape_mass_and_inertia_by_hand():
    """docs/model.md §14: a solid cylinder R = 1, H = 2 of 1000 kg/m^3: M = 2000 pi kg,
    Ixx = M (3 + 4) / 12, Izz = M / 2; a closed 3 mm shell of 2700 kg/m^3: M = 2700 x 2 pi x
    (2 + 1) x 0.003 = 152.68 kg, lateral share 2/3, Izz = M (2/3 + 1/6), Ixx = M (2/3 (1/2 +
    1/3) + 1/3 (1/4 + 1))."""
    solid = DebrisConfig(motion="free", density=1000.0)
    m = 2000.0 * math.pi
    assert mass_of(solid) == pytest.approx(m, rel=1e-12)
    np.testing.assert_allclose(np.diag(inertia_of(solid)), [7 * m / 12, 7 * m / 12, m / 2])
    shell = DebrisConfig(motion="free", density=2700.0, wall_thickness=0.003)
    m = mass_of(shell)
    assert m == pytest.approx(152.68, rel=1e-4)
    np.testing.assert_allclose(np.diag(inertia_of(shell)),
                               [m * (2 / 3 * 5 / 6 + 1 / 3 * 5 / 4)] * 2 + [m * 5 / 6],
                               rtol=1e-12)


@pytest.mark.parametrize("change, message", [
    ({"motion": "free"}, "debris\\[0\\].motion = 'free' needs its mass"),
    ({"motion": "free", "mass": 1.0, "density": 1.0}, "one of the two"),
    ({"mass": 10.0}, "debris\\[0\\].mass is not allowed with debris\\[0\\].motion = 'fixed'"),
    ({"velocity": [1.0, 0.0, 0.0]}, "not allowed with debris\\[0\\].motion = 'fixed'"),
    ({"type": "ground", "motion": "prescribed"}, "not allowed for the ground"),
    ({"motion": "free", "mass": 1.0, "inertia": [[1, 0, 0], [0, 1, 0], [0, 0, 3]]},
     "at most the sum of the other two"),
    ({"motion": "free", "mass": 1.0, "inertia": [[1, 2, 0], [0, 1, 0], [0, 0, 1]]},
     "symmetric 3 x 3"),
    ({"motion": "free", "mass": 1.0, "principal_moments": [1.0, 1.0, 3.0]},
     "principal_moments = \\[1.0, 1.0, 3.0\\] is not allowed: .*at most the sum"),
    ({"motion": "free", "mass": 1.0, "principal_moments": [1.0, 1.0, 1.0],
      "principal_axes": [[1, 0, 0], [1, 1, 0], [0, 0, 1]]}, "three orthogonal unit vectors"),
    ({"motion": "free", "mass": 1.0, "principal_moments": [1.0, 1.0, 1.0],
      "inertia": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}, "give one of the two"),
    ({"motion": "free", "mass": 1.0, "tumble_rate_deg_s": 5.0}, "go together"),
    ({"motion": "free", "mass": 1.0, "wall_thickness": 1.0}, "a thin wall"),
    ({"motion": "sliding"}, "motion = 'sliding' is not allowed: expected one of"),
])
def test_bad_body_is_refused(change, message):
    data = load_scenario("capture").to_dict()
    data["debris"][0].update(change)
    with pytest.raises(ScenarioError, match=message):
        load_scenario(data)


def test_principal_moments_about_given_axes():
    """``principal_moments`` about ``principal_axes`` give ``sum I_k a_k a_k^T``: its
    eigenvalues the moments, each axis an eigenvector."""
    c, s_ = math.cos(0.3), math.sin(0.3)
    axes = [[c, s_, 0.0], [-s_, c, 0.0], [0.0, 0.0, 1.0]]
    d = DebrisConfig(motion="free", mass=5.0, principal_moments=[2.0, 3.0, 4.0],
                     principal_axes=axes)
    i = inertia_of(d)
    for moment, axis in zip([2.0, 3.0, 4.0], np.array(axes)):
        np.testing.assert_allclose(i @ axis, moment * axis, atol=1e-14)
    plain = DebrisConfig(motion="free", mass=5.0, principal_moments=[2.0, 3.0, 4.0])
    np.testing.assert_allclose(inertia_of(plain), np.diag([2.0, 3.0, 4.0]))
    load_scenario({"name": "x", "debris": [{"motion": "free", "mass": 5.0,
                                            "principal_moments": [2.0, 3.0, 4.0],
                                            "principal_axes": axes}]})


def test_orientation_takes_z_to_the_axis():
    for axis in ([0, 0, 1], [1, 0, 0], [0, 1, 1], [0, 0, -1], [1e-9, 0, -1]):
        a = np.asarray(axis, float) / np.linalg.norm(axis)
        np.testing.assert_allclose(rotation_matrix(orientation_of(axis)) @ [0, 0, 1], a,
                                   atol=1e-12)


def test_torque_free_axisymmetric_body_precesses_at_the_analytic_rate(tmp_path):
    """Euler's equations for I1 = I2: in the body frame omega's transverse part turns about z
    at Omega = (I3 - I1) / I1 omega_z, its length and omega_z constant; kinetic energy and
    the world angular momentum constant. 100 s, rtol 1e-12."""
    inertia = [[2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 3.0]]
    r = _alone(tmp_path, {"mass": 10.0, "inertia": inertia,
                          "angular_velocity": [0.3, 0.0, 0.5]}, 100.0)
    assert r.status == "complete"
    w = _body_frame(r, "body_angular_velocity")
    t = r.time
    rate = (3.0 - 2.0) / 2.0 * 0.5
    np.testing.assert_allclose(w[:, 0], 0.3 * np.cos(rate * t), atol=1e-9)
    np.testing.assert_allclose(w[:, 1], 0.3 * np.sin(rate * t), atol=1e-9)
    np.testing.assert_allclose(w[:, 2], 0.5, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(r.body_orientation[:, 0], axis=1), 1.0,
                               atol=1e-14)


def test_torque_free_asymmetric_body_keeps_energy_and_angular_momentum(tmp_path):
    """An asymmetric body tumbling near its intermediate axis (the most sensitive case): its
    kinetic energy and world angular momentum stay constant to 1e-9 relative over 100 s."""
    inertia = np.diag([1.0, 2.0, 3.0])
    r = _alone(tmp_path, {"mass": 10.0, "inertia": inertia.tolist(),
                          "angular_velocity": [0.05, 0.4, 0.05]}, 100.0)
    w = _body_frame(r, "body_angular_velocity")
    energy = 0.5 * np.einsum("ki,ij,kj->k", w, inertia, w)
    momentum = np.array([rotation_matrix(q) @ inertia @ x
                         for q, x in zip(r.body_orientation[:, 0], w)])
    assert np.ptp(energy) / energy[0] < 1e-9
    assert np.max(np.linalg.norm(momentum - momentum[0], axis=1)) / \
        np.linalg.norm(momentum[0]) < 1e-9
    # it did tumble: the intermediate-axis rotation flips within the 100 s
    assert w[:, 1].min() < 0.0 < w[:, 1].max()


def _head_on(tmp_path, mass, speed=2.0):
    """One inner node hitting a free (or, mass None, fixed) cylinder's lateral face head-on,
    along X through its centre, no friction; returns the results."""
    data = load_scenario("capture").to_dict()
    data.update(name="head-on", duration=0.02)
    data["net"]["beta"] = 0.0  # a point body: no threads
    data["contact"].update(friction="none", self_contact=False)
    data["output"] = {"interval": 1e-4}
    body = data["debris"][0]
    body.update(center=[0.0, 0.0, 0.0], axis=[0.0, 0.0, 1.0])
    if mass is not None:
        body.update(motion="free", mass=mass)
    s = load_scenario(data)
    m, r, mat, is_net = NODE_MASS, NODE_RADIUS, "kevlar", True
    net = point_bodies([m], [r], [mat], [is_net])
    start = 1.0 + r + 1e-3
    state = (np.array([[start, 0.0, 0.0]]), np.array([[-speed, 0.0, 0.0]]))
    return run_model(assemble(s, net=net, state=state), tmp_path / "run")


@pytest.mark.parametrize("mass", [0.05, 5.0])
def test_head_on_impact_on_a_free_body(tmp_path, mass):
    """The restitution against a free body is the fixed body's (it depends on v0 and alpha_c
    only: Hunt-Crossley's relation holds for the relative motion), and node and body share
    the momentum: m v_i + M v_b stays m v0."""
    fixed = _head_on(tmp_path / "fixed", None)
    free = _head_on(tmp_path / "free", mass)
    e_fixed = fixed.contact_events["exit_speed_ratio"][0]
    e_free = free.contact_events["exit_speed_ratio"][0]
    assert e_free == pytest.approx(e_fixed, rel=1e-4)
    m = NODE_MASS
    p = m * free.node_velocity[:, 0, 0] + mass * free.body_velocity[:, 0, 0]
    np.testing.assert_allclose(p, -m * 2.0, rtol=1e-10)
    # the relative separation speed is e times the approach speed
    rel = free.node_velocity[-1, 0, 0] - free.body_velocity[-1, 0, 0]
    assert rel == pytest.approx(2.0 * e_free, rel=1e-3)


def test_massive_free_body_is_a_fixed_body(tmp_path):
    """A free body of 1e12 kg gives the fixed body's events (first contact within 1e-6 s) and
    nearly its first contacts (the capture to 2.0 s, without friction)."""
    over = {"duration": 2.0, "contact.friction": "none"}
    fixed = tethernet.run("capture", over, out=tmp_path / "fixed")
    data = load_scenario("capture", over).to_dict()
    data["debris"][0].update(motion="free", mass=1e12)
    heavy = tethernet.run(data, out=tmp_path / "heavy")
    assert heavy.events["first_contact"] == pytest.approx(fixed.events["first_contact"],
                                                          abs=1e-6)
    assert np.max(np.abs(heavy.body_velocity)) < 1e-9


def test_off_centre_impact_spins_the_body_the_right_way(tmp_path):
    """A node falling on the top face at x = 0.5 m (no friction: the force on the body is
    vertical, along -z, at r = (0.5, 0, 1) from its centre): the body's angular momentum changes
    by r x (linear impulse) = (0, +0.5 |J|, 0), so it turns about +y (its +x side goes down)."""
    data = load_scenario("capture").to_dict()
    data.update(name="off-centre", duration=0.01)
    data["net"]["beta"] = 0.0  # a point body: no threads
    data["contact"].update(friction="none", self_contact=False)
    data["output"] = {"interval": 1e-4}
    data["debris"][0].update(center=[0.0, 0.0, 0.0], motion="free", mass=5.0)
    s = load_scenario(data)
    m, r = NODE_MASS, NODE_RADIUS
    net = point_bodies([m], [r], ["kevlar"], [True])
    state = (np.array([[0.5, 0.0, 1.0 + r + 1e-3]]), np.array([[0.0, 0.0, -2.0]]))
    res = run_model(assemble(s, net=net, state=state), tmp_path / "run")
    impulse = 5.0 * res.body_velocity[-1, 0]            # the body's momentum gained
    inertia = inertia_of(s.debris[0])
    spin = rotation_matrix(res.body_orientation[-1, 0]) @ inertia @ (
        rotation_matrix(res.body_orientation[-1, 0]).T @ res.body_angular_velocity[-1, 0])
    lever = np.array([0.5, 0.0, 1.0])                  # the contact point from the centre
    np.testing.assert_allclose(spin, np.cross(lever, impulse), rtol=2e-2,
                               atol=1e-3 * np.linalg.norm(np.cross(lever, impulse)))
    assert res.body_angular_velocity[-1, 0, 1] > 0.0 and impulse[2] < 0.0


@pytest.mark.parametrize("spin, sticks", [(0.5, True), (20.0, False)])
def test_node_on_a_spinning_prescribed_cylinder(tmp_path, spin, sticks):
    """A node resting (gravity 9.81 down) on the top face of a cylinder spinning about its
    axis: slow, the bristle holds it and carries it round at omega x r; fast, it slips and the
    friction is mu_k m g."""
    data = {"name": "turntable", "duration": 0.8, "net": {"beta": 0.0},
            "environment": {"gravity": [0.0, 0.0, -9.81]},
            "debris": [{"type": "cylinder", "center": [0.0, 0.0, -1.0], "radius": 1.0,
                        "height": 2.0, "motion": "prescribed",
                        "angular_velocity": [0.0, 0.0, spin]}],
            "contact": {"self_contact": False, "friction": "bristle"},
            "output": {"interval": 1e-3}}
    s = load_scenario(data)
    m, r = NODE_MASS, NODE_RADIUS
    net = point_bodies([m], [r], ["kevlar"], [True])
    kbar = assemble(s, net=net, state=(np.array([[0.5, 0.0, r]]), np.zeros((1, 3))),
                    allow_initial_contact=True).system.slot_kbar[0, 0]
    depth = (m * 9.81 / kbar) ** (2 / 3)
    state = (np.array([[0.5, 0.0, r - depth]]), np.zeros((1, 3)))
    res = run_model(assemble(s, net=net, state=state,
                                              allow_initial_contact=True), tmp_path / "run")
    assert res.status == "complete"
    late = res.time > 0.4
    fn = res.contact_force[late, 0, 0]
    ft = np.linalg.norm(res.friction_force[late, 0], axis=1)
    if sticks:
        speed = np.linalg.norm(res.node_velocity[late, 0, :2], axis=1)
        radius = np.linalg.norm(res.node_position[late, 0, :2], axis=1)
        np.testing.assert_allclose(speed, spin * radius, rtol=1e-3)
        assert np.all(res.friction_state[late, 0] == 0)
    else:
        assert np.all(res.friction_state[late, 0] == 1)
        np.testing.assert_allclose(ft, 0.152 * fn, rtol=2e-2)


@pytest.fixture(scope="module")
def capture_free_run(tmp_path_factory):
    return tethernet.run("capture-free", out=tmp_path_factory.mktemp("capture-free"))


def test_capture_free_conserves_momentum(capture_free_run):
    """No external force: the nodes' and the body's linear momentum stays P0 (Runge-Kutta
    keeps linear first integrals), and the system's centre of mass moves at P0 / (M + m)."""
    r = capture_free_run
    assert r.status == "complete"
    assert r.summary["momentum_drift"] < 1e-10
    model = assemble(r.scenario)
    m_nodes = model.net.node_mass
    big = model.system.debris_mass[0]
    centre = (np.einsum("i,kij->kj", m_nodes, r.node_position)
              + big * r.body_position[:, 0]) / (m_nodes.sum() + big)
    velocity = r.momentum[0] / (m_nodes.sum() + big)
    np.testing.assert_allclose(centre - centre[0], np.outer(r.time, velocity), atol=1e-9)


def test_event_log_points_lie_on_the_body(capture_free_run):
    """Every node-debris contact's logged point, in the moving body's own frame, lies on the
    cylinder's surface (its penetration as a point is 0 to rounding), the caps' points at
    z = +-H/2 and the lateral face's at r = R."""
    from types import SimpleNamespace

    from tethernet.kernels import geometry
    from tethernet.model.system import contact_at, shape_arrays

    r = capture_free_run
    ev = r.contact_events
    on_body = ev["debris"] >= 0
    assert on_body.sum() > 20
    d = r.scenario.debris[0]
    shaped = SimpleNamespace(**shape_arrays([d], geometry.CLOSEST_POINT))
    for x, y, z in zip(ev["point_x"][on_body], ev["point_y"][on_body], ev["point_z"][on_body]):
        delta = contact_at(shaped, 0, 0, [x, y, z], 0.0, [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0])[0]
        assert abs(delta) < 1e-9
    assert np.all(np.isnan(ev["point_x"][~on_body]))


def test_capture_free_balances_energy_and_moves_the_body(capture_free_run):
    r = capture_free_run
    assert r.summary["energy_balance_error"] < 1e-4
    assert np.linalg.norm(r.body_velocity[-1, 0]) > 1e-3       # pushed
    assert np.linalg.norm(r.body_angular_velocity[-1, 0]) > 1e-4  # and spun
    assert r.events["first_contact"] == pytest.approx(1.8225, abs=2e-3)


@pytest.mark.parametrize("method", ["dopri5-rkc", "semi-implicit"])
def test_every_method_runs_a_free_body(tmp_path, method):
    """The other steppers integrate the free body too: the first impacts of capture-free to
    2.1 s, its momentum kept and its energy balanced."""
    r = tethernet.run("capture-free", {"duration": 2.1, "integrator.method": method},
                      out=tmp_path)
    assert r.status == "complete"
    assert r.summary["momentum_drift"] < 1e-9
    assert r.summary["energy_balance_error"] < 2e-2
    assert np.linalg.norm(r.body_velocity[-1, 0]) > 1e-4


def test_capture_tumbling(tmp_path):
    """The tumbling shell: it turns at 7 deg/s before the net arrives, the net closes (or
    not) against its current pose, and the energy balance holds."""
    r = tethernet.run("capture-tumbling", out=tmp_path)
    assert r.status == "complete"
    assert r.summary["energy_balance_error"] < 1e-4
    assert r.summary["momentum_drift"] < 1e-10
    early = r.time < r.events["first_contact"]
    w = r.body_angular_velocity[early, 0]
    np.testing.assert_allclose(w, [[math.radians(7.0), 0.0, 0.0]] * int(early.sum()),
                               atol=1e-9)


def test_views_draw_the_moving_body(tmp_path):
    """The movie, the HTML viewer and the VTK export draw a moving body at each frame's pose:
    a cylinder spun (prescribed) a quarter turn about X over the run."""
    pytest.importorskip("plotly")
    pytest.importorskip("meshio")
    from tethernet.views.export import export_vtk
    from tethernet.views.movie import animate
    from tethernet.views.viewer import view

    data = load_scenario("capture", {"duration": 0.5}).to_dict()
    data["debris"][0].update(motion="prescribed", angular_velocity=[math.pi, 0.0, 0.0])
    data["output"] = {"interval": 0.05}
    r = tethernet.run(data, out=tmp_path / "run")
    axis = [rotation_matrix(q) @ [0, 0, 1] for q in r.body_orientation[:, 0]]
    np.testing.assert_allclose(axis[-1], [0.0, -1.0, 0.0], atol=1e-12)  # pi/2 about X
    html = view(r, tmp_path / "run.html").read_text()
    assert html.count('"type":"mesh3d"') >= len(r.time)   # a debris mesh in every frame
    import meshio

    pvd = export_vtk(r, tmp_path / "vtk")
    files = sorted((tmp_path / "vtk" / "debris").glob("debris_*.vtu"))
    assert len(files) == len(r.time) and "debris/debris_" in pvd.read_text()
    first, last = meshio.read(files[0]).points, meshio.read(files[-1]).points
    assert np.ptp(first[:, 2]) == pytest.approx(2.0, abs=1e-9)   # axis along Z at t = 0
    assert np.ptp(last[:, 1]) == pytest.approx(2.0, abs=1e-9)    # along Y at the end
    assert animate(r, tmp_path / "run.gif", fps=4, speed=1.0, dpi=30).stat().st_size > 0


def test_capture_free_without_friction_keeps_angular_momentum(tmp_path,
                                                              system_angular_momentum):
    """docs/model.md §14.3: without friction every contact force passes through the node's
    centre and the contact point, so the angular momentum about the system's centre of mass,
    sum m (x - c_s) x v + M (c - c_s) x V + R I omega, stays what it was (zero: the capture
    starts symmetric), to 1e-8 of sum m |(x - c_s) x v| at the start, over the whole capture."""
    r = tethernet.run("capture-free", {"contact.friction": "none"}, out=tmp_path)
    model = assemble(r.scenario)
    h, cs = system_angular_momentum(r, model)
    x, v = r.node_position, r.node_velocity
    scale = np.sum(model.net.node_mass * np.linalg.norm(np.cross(x[0] - cs[0], v[0]), axis=1))
    assert np.max(np.linalg.norm(h - h[0], axis=1)) < 1e-8 * scale
    assert r.events["first_contact"] is not None
