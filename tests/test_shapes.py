"""Debris of any shape (docs/model.md §14.8): the sphere, the box and the triangle mesh; the
mesh's checks, its hierarchy against brute force, its contact against the analytic box's and
sphere's, mass properties by hand, and a node's impact on a mesh and on a box alike."""

import math

import numpy as np
import pytest
import trimesh

import tethernet
from tethernet.calibration import point_bodies
from tethernet.kernels import geometry as g
from tethernet.model import shapes
from tethernet.model.rigid import inertia_of, mass_of, orientation_of, rotation_matrix
from tethernet.model.scenario import DebrisConfig, ScenarioError, load_scenario
from tethernet.kernels.state import MeshCache, new_mesh_cache
from tethernet.model.system import assemble, contact_at, shape_arrays
from tethernet.runner import run_model

R = 0.0114  # about the paper's inner node radius, m
RNG = np.random.default_rng(7)


def _mesh_file(tmp_path, tm, name="body.stl"):
    path = tmp_path / name
    tm.export(path)
    return str(path)


def _shaped(debris):
    from types import SimpleNamespace

    return SimpleNamespace(**shape_arrays(debris, g.CLOSEST_POINT))


def test_sphere_by_hand():
    """delta = R_i + r - |p - c|, n = (p - c) / |p - c|."""
    delta, nx, ny, nz, face = g.sphere_contact(0.0, 0.0, 1.005, R, 0.0, 0.0, 0.0, 1.0)
    assert delta == pytest.approx(R - 0.005, abs=1e-15)
    assert (nx, ny, nz, face) == (0.0, 0.0, 1.0, g.FACE_SPHERE)


@pytest.mark.parametrize("p, delta, normal, face", [
    ((0.0, 0.0, 0.505), R - 0.005, (0, 0, 1), g.FACE_BOX),          # above the top face
    ((1.003, 0.0, 0.0), R - 0.003, (1, 0, 0), g.FACE_BOX),          # beside the +x face
    ((1.003, 0.754, 0.0), R - 0.005, (0.6, 0.8, 0), g.FACE_BOX_EDGE),
    ((1.002, 0.754, 0.504), R - 0.006, (1 / 3, 2 / 3, 2 / 3), g.FACE_BOX_CORNER),
    ((0.0, 0.0, 0.498), R + 0.002, (0, 0, 1), g.FACE_BOX),          # centre inside: nearest
    ((-0.999, 0.1, 0.0), R + 0.001, (-1, 0, 0), g.FACE_BOX),
])
def test_box_by_hand(p, delta, normal, face):
    """The box 2 x 1.5 x 1 m: outside, p clamped to the box is the contact point (face, edge or
    corner); inside, the nearest face."""
    got = g.box_contact(*p, R, 1.0, 0.75, 0.5)
    assert got[0] == pytest.approx(delta, abs=1e-12)
    np.testing.assert_allclose(got[1:4], normal, atol=1e-9)
    assert got[4] == face


def test_box_turned_by_x_axis():
    """A box of edges 2, 1, 0.5 m along its body x, y, z with axis = world Y and x_axis =
    world Z: its long edge stands along world Z, so a point 1.01 m above the centre touches the
    end face with the normal +Z; its thin side (0.25 m) faces world Y."""
    d = DebrisConfig(type="box", size=[2.0, 1.0, 0.5], center=[0.0, 0.0, 0.0],
                     axis=[0.0, 1.0, 0.0], x_axis=[0.0, 0.0, 1.0])
    shaped = _shaped([d])
    delta, *n, face = contact_at(shaped, 0, 0, [0.0, 0.0, 1.0 + 0.5 * R], R)
    assert delta == pytest.approx(0.5 * R, abs=1e-12)
    np.testing.assert_allclose(n, [0.0, 0.0, 1.0], atol=1e-12)
    delta, *n, _ = contact_at(shaped, 0, 0, [0.0, 0.25 + 0.5 * R, 0.0], R)
    assert delta == pytest.approx(0.5 * R, abs=1e-12)
    np.testing.assert_allclose(n, [0.0, 1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(rotation_matrix(orientation_of(d.axis, d.x_axis)),
                               [[0, 1, 0], [0, 0, 1], [1, 0, 0]], atol=1e-12)


def test_closest_point_on_a_triangle_against_brute_force():
    """Ericson's Voronoi-region tests give the nearest point of the triangle: never farther
    than the best of 20 000 points spread over it, and on the triangle."""
    tri = np.array([[[0.0, 0.0, 0.0], [1.0, 0.2, 0.0], [0.3, 0.9, 0.1]]])
    u, v = RNG.random((2, 20000))
    flip = u + v > 1.0
    u[flip], v[flip] = 1.0 - u[flip], 1.0 - v[flip]
    samples = tri[0, 0] + u[:, None] * (tri[0, 1] - tri[0, 0]) + v[:, None] * (tri[0, 2] - tri[0, 0])
    for p in RNG.uniform(-1.0, 2.0, (200, 3)):
        qx, qy, qz, feature = g.closest_on_triangle(*p, tri, 0)
        best = np.min(np.linalg.norm(samples - p, axis=1))
        assert np.linalg.norm(p - [qx, qy, qz]) <= best + 1e-12
        assert 0 <= feature <= 6


def _brute(tri, p):
    """The distance from ``p`` to the nearest of all the triangles ``tri``."""
    q = np.array([g.closest_on_triangle(*p, tri, t)[:3] for t in range(len(tri))])
    return float(np.min(np.linalg.norm(q - p, axis=1)))


def test_hierarchy_finds_the_nearest_triangle(tmp_path):
    """On a 20 480-triangle sphere the hierarchy's walk gives the brute-force nearest
    distance, for points outside and inside, within and beyond the query's reach; the node's
    query (within 2 R_i) sees the side."""
    path = _mesh_file(tmp_path, trimesh.creation.icosphere(subdivisions=5, radius=1.0))
    m = shapes.load_mesh(DebrisConfig(type="mesh", mesh=path))
    assert len(m.triangles) == 20480
    assert m.nodes[0, 2] == len(m.nodes) and np.all(m.nodes[m.nodes[:, 1] > 0, 1] <= 4)
    nocache = MeshCache(**new_mesh_cache(1, False))
    for p in RNG.normal(size=(40, 3)):
        p = p / np.linalg.norm(p) * RNG.uniform(0.97, 1.03)
        dist = _brute(m.triangles, p)
        t, dist2 = g.mesh_nearest(*p, 0.1, 0, m.triangles, m.lo, m.hi, m.nodes)[:2]
        assert (t < 0) == (dist > 0.1)
        if t >= 0:
            assert abs(math.sqrt(dist2) - dist) < 1e-12
        delta = g.mesh_contact(*p, R, 0, m.triangles, m.normals, m.lo, m.hi, m.nodes, nocache,
                               0)[0]
        if dist < 2 * R:
            assert abs(delta - (R + dist if delta > R else R - dist)) < 1e-12
        else:
            assert delta == -math.inf


def test_a_slots_triangle_list_changes_no_answer(tmp_path):
    """A node carried along a path near a mesh (in and out of contact, over faces, edges and
    vertices) gets, from its slot's list of nearby triangles, remade as it moves, the answer of
    the full walk at every point, bit for bit; a list that would overflow falls back to the
    walk."""
    path = _mesh_file(tmp_path, trimesh.creation.icosphere(subdivisions=4, radius=1.0))
    m = shapes.load_mesh(DebrisConfig(type="mesh", mesh=path))
    args = (m.triangles, m.normals, m.lo, m.hi, m.nodes)
    listed = MeshCache(**new_mesh_cache(1, True))
    small = MeshCache(np.zeros((1, 3)), np.full(1, -1, np.int64), np.zeros((1, 2), np.int64))
    walk = MeshCache(**new_mesh_cache(1, False))
    remade = 0
    origin = None
    for s_ in np.linspace(0.0, 1.0, 2000):
        p = np.array([math.cos(3 * s_), math.sin(3 * s_), 0.3 * s_])
        p = p / np.linalg.norm(p) * (1.0 + R * math.sin(40 * s_))
        want = g.mesh_contact(*p, R, 0, *args, walk, 0)
        assert g.mesh_contact(*p, R, 0, *args, listed, 0) == want
        assert g.mesh_contact(*p, R, 0, *args, small, 0) == want
        remade += origin is None or not np.array_equal(origin, listed.cache_origin[0])
        origin = listed.cache_origin[0].copy()
    assert 10 < remade < 1000 and small.cache_count[0] == -2 and listed.cache_count[0] > 0


def test_mesh_of_a_box_is_the_box(tmp_path):
    """A box's 12-triangle mesh gives the analytic box's penetration and normal everywhere
    near it: over faces, edges and corners, outside and inside (to rounding)."""
    size = [2.0, 1.5, 1.0]
    path = _mesh_file(tmp_path, trimesh.creation.box(extents=size))
    box = DebrisConfig(type="box", size=size, center=[0.1, -0.2, 0.3], axis=[0.2, 0.3, 1.0],
                       x_axis=[1.0, 0.0, 0.0])
    mesh = DebrisConfig(type="mesh", mesh=path, center=box.center, axis=box.axis,
                        x_axis=box.x_axis)
    shaped = _shaped([box, mesh])
    turn = rotation_matrix(orientation_of(box.axis, box.x_axis))
    half = 0.5 * np.asarray(size)
    for _ in range(400):
        # within 1.5 R of a face's plane (and so of the surface, or near an edge or corner)
        local = RNG.uniform(-1.0, 1.0, 3) * (half + 1.5 * R)
        c = RNG.integers(3)
        local[c] = RNG.choice([-1.0, 1.0]) * (half[c] + RNG.uniform(-1.5, 1.5) * R)
        p = box.center + turn @ local
        a = contact_at(shaped, 0, 0, p, R)
        b = contact_at(shaped, 1, 0, p, R)
        if a[0] < -R:  # beyond the mesh query's reach (2 R)
            assert b[0] == -math.inf
            continue
        assert b[0] == pytest.approx(a[0], abs=1e-12)
        np.testing.assert_allclose(b[1:4], a[1:4], atol=1e-9)


def test_sliding_across_a_mesh_edge_stays_smooth(tmp_path):
    """A node carried round a mesh box's edge at 0.5 R_i from the surface: its penetration
    stays 0.5 R_i and its normal turns smoothly from the top face's to the side's (no snag at
    the edge, no jump between the two faces)."""
    path = _mesh_file(tmp_path, trimesh.creation.box(extents=[1.0, 1.0, 1.0]))
    shaped = _shaped([DebrisConfig(type="mesh", mesh=path, center=[0.0, 0.0, 0.0])])
    gap = 0.5 * R
    normals = []
    for ang in np.linspace(0.0, 0.5 * np.pi, 91):
        off = np.array([math.sin(ang), 0.0, math.cos(ang)])
        p = np.array([0.5, 0.1, 0.5]) + gap * off
        delta, *n, face = contact_at(shaped, 0, 0, p, R)
        assert delta == pytest.approx(R - gap, abs=1e-12)
        np.testing.assert_allclose(n, off, atol=1e-9)
        normals.append(n)
    turns = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", normals[1:], normals[:-1]),
                                         -1, 1)))
    assert turns.max() < 1.01


def test_mesh_sphere_against_the_sphere(tmp_path):
    """An icosphere's (5 subdivisions) penetration is the sphere's to the polyhedron's
    deviation from it (at most 2e-4 of the radius, here 2.4e-4 m)."""
    path = _mesh_file(tmp_path, trimesh.creation.icosphere(subdivisions=5, radius=1.0))
    sphere = DebrisConfig(type="sphere", radius=1.0, center=[0.0, 0.0, 0.0])
    mesh = DebrisConfig(type="mesh", mesh=path, center=[0.0, 0.0, 0.0])
    shaped = _shaped([sphere, mesh])
    for p in RNG.normal(size=(50, 3)):
        p = p / np.linalg.norm(p) * (1.0 + RNG.uniform(-0.5, 0.5) * R)
        a, b = contact_at(shaped, 0, 0, p, R), contact_at(shaped, 1, 0, p, R)
        assert abs(a[0] - b[0]) < 4e-4
        assert np.dot(a[1:4], b[1:4]) > 0.999


@pytest.mark.parametrize("defect, message", [
    ("open", "is not closed"),
    ("inward", "normals inward"),
    ("missing", "no such file"),
    ("garbage", "cannot be read|holds no triangles"),
])
def test_bad_mesh_is_refused(tmp_path, defect, message):
    """A mesh with a hole, turned inside out, missing or unreadable stops the scenario with
    the file and the defect named."""
    box = trimesh.creation.box(extents=[1.0, 1.0, 1.0])
    if defect == "open":
        box = trimesh.Trimesh(box.vertices, box.faces[1:], process=False)
    elif defect == "inward":
        box = trimesh.Trimesh(box.vertices, box.faces[:, ::-1], process=False)
    path = tmp_path / "bad.stl"
    if defect == "garbage":
        path.write_text("this is no mesh")
    elif defect != "missing":
        box.export(path)
    data = load_scenario("capture").to_dict()
    data["debris"] = [{"type": "mesh", "mesh": str(path), "center": [0.0, 0.0, -2.0]}]
    with pytest.raises(ScenarioError, match=message) as err:
        load_scenario(data)
    assert str(err.value).startswith("debris[0].mesh = '") and "bad.stl" in str(err.value)


def test_inconsistent_winding_is_refused(tmp_path):
    """One triangle listed the wrong way round: the mesh is not consistently oriented."""
    box = trimesh.creation.box(extents=[1.0, 1.0, 1.0])
    faces = box.faces.copy()
    faces[0] = faces[0, ::-1]
    tm = trimesh.Trimesh(box.vertices, faces, process=False)
    path = tmp_path / "flipped.obj"
    tm.export(path)
    with pytest.raises(ScenarioError, match="consistently oriented|not closed"):
        shapes.load_mesh(DebrisConfig(type="mesh", mesh=str(path)))


@pytest.mark.parametrize("change, message", [
    ({"type": "box"}, "size is needed"),
    ({"size": [1.0, 1.0, 1.0]}, "only a box has a size"),
    ({"type": "box", "size": [1.0, -1.0, 1.0]}, "3 positive edge lengths"),
    ({"type": "mesh"}, "mesh is needed"),
    ({"mesh": "x.stl"}, "mesh is not allowed"),
    ({"type": "mesh", "mesh": "builtin:nothing.stl"}, "no such built-in mesh; allowed: builtin:"),
    ({"x_axis": [0.0, 0.0, 2.0]}, "not along"),
    ({"type": "sphere", "motion": "free", "density": 10.0, "wall_thickness": 1.0},
     "thin wall"),
])
def test_bad_shape_is_refused(change, message):
    data = load_scenario("capture").to_dict()
    data["debris"][0].update(change)
    with pytest.raises(ScenarioError, match=message):
        load_scenario(data)


def test_relative_mesh_path_is_the_scenario_files(tmp_path, monkeypatch):
    """A relative ``mesh`` in a scenario file names a file beside it, from any folder."""
    folder = tmp_path / "case"
    folder.mkdir()
    trimesh.creation.box(extents=[1.0, 1.0, 1.0]).export(folder / "cube.stl")
    text = load_scenario("capture").to_toml().replace('type = "cylinder"', 'type = "mesh"\n'
                                                      'mesh = "cube.stl"')
    (folder / "s.toml").write_text(text)
    monkeypatch.chdir(tmp_path)
    s = load_scenario(str(folder / "s.toml"))
    assert s.debris[0].mesh == str(folder / "cube.stl")


def test_mass_properties_by_hand(tmp_path):
    """Box 2 x 1 x 0.5 m of 1000 kg/m^3: M = 1000 kg, solid Ixx = M (1 + 0.25) / 12; its 1 cm
    shell: M = 1000 x 7 x 0.01 = 70 kg, from its six plates; the sphere's 2/5 and 2/3 M R^2;
    a mesh of the box has the box's mass and inertia, solid or shell."""
    solid = DebrisConfig(type="box", size=[2.0, 1.0, 0.5], motion="free", density=1000.0)
    assert mass_of(solid) == pytest.approx(1000.0)
    np.testing.assert_allclose(np.diag(inertia_of(solid)),
                               np.array([1.25, 4.25, 5.0]) * 1000.0 / 12.0, rtol=1e-12)
    shell = DebrisConfig(type="box", size=[2.0, 1.0, 0.5], motion="free", density=1000.0,
                         wall_thickness=0.01)
    m = mass_of(shell)
    assert m == pytest.approx(70.0)

    def plate(mass, a, b, offset):  # about its own axes, then moved by offset along the third
        return np.array([mass * (b * b / 12 + offset ** 2), mass * (a * a / 12 + offset ** 2),
                         mass * (a * a + b * b) / 12])

    sigma = m / 7.0
    # plates normal to z (2 x 1 at z = +-0.25), to y (2 x 0.5 at y = +-0.5), to x (1 x 0.5)
    iz = 2 * plate(2.0 * sigma, 2.0, 1.0, 0.25)
    iy = 2 * plate(1.0 * sigma, 2.0, 0.5, 0.5)[[0, 2, 1]]
    ix = 2 * plate(0.5 * sigma, 1.0, 0.5, 1.0)[[2, 0, 1]]
    np.testing.assert_allclose(np.diag(inertia_of(shell)), iz + iy + ix, rtol=1e-12)
    path = _mesh_file(tmp_path, trimesh.creation.box(extents=[2.0, 1.0, 0.5]))
    for given in (solid, shell):
        mesh = DebrisConfig(type="mesh", mesh=path, motion="free", density=1000.0,
                            wall_thickness=given.wall_thickness)
        assert mass_of(mesh) == pytest.approx(mass_of(given), rel=1e-12)
        np.testing.assert_allclose(inertia_of(mesh), inertia_of(given), rtol=1e-9,
                                   atol=1e-9 * inertia_of(given).max())
    ball = DebrisConfig(type="sphere", radius=0.5, motion="free", mass=10.0)
    np.testing.assert_allclose(inertia_of(ball), np.eye(3) * 0.4 * 10.0 * 0.25)
    hollow = DebrisConfig(type="sphere", radius=0.5, motion="free", mass=10.0,
                          wall_thickness=0.01)
    np.testing.assert_allclose(inertia_of(hollow), np.eye(3) * 10.0 * 0.25 * 2 / 3)


def test_off_centre_mesh_is_centred_on_its_centroid(tmp_path):
    """A mesh drawn away from its file's origin: the body frame's origin is its centroid, so
    ``center`` places the centroid."""
    tm = trimesh.creation.box(extents=[1.0, 2.0, 3.0])
    tm.apply_translation([5.0, -1.0, 2.0])
    m = shapes.load_mesh(DebrisConfig(type="mesh", mesh=_mesh_file(tmp_path, tm)))
    np.testing.assert_allclose(m.vertices.min(axis=0), [-0.5, -1.0, -1.5], atol=1e-12)
    np.testing.assert_allclose(m.vertices.max(axis=0), [0.5, 1.0, 1.5], atol=1e-12)


def _impact(tmp_path, debris: dict, name: str):
    """One inner node hitting a fixed body's top face obliquely (friction on), 20 ms."""
    data = load_scenario("capture").to_dict()
    data.update(name=name, duration=0.02)
    data["net"]["beta"] = 0.0  # a point body: no threads
    data["contact"].update(self_contact=False)
    data["output"] = {"interval": 1e-4}
    data["debris"] = [{"center": [0.0, 0.0, 0.0], "material": "aluminium", **debris}]
    s = load_scenario(data)
    net = point_bodies([9.05e-3], [R], ["kevlar"], [True])
    state = (np.array([[0.1, 0.2, 0.5 + R + 1e-3]]), np.array([[0.5, 0.3, -2.0]]))
    return run_model(assemble(s, net=net, state=state), tmp_path / name)


def test_node_on_a_mesh_face_is_the_node_on_the_box(tmp_path):
    """A node falling obliquely on a mesh box's top face, and on the same box as a `box`:
    the same force history (normal and friction), the same rebound and restitution."""
    size = [2.0, 1.5, 1.0]
    path = _mesh_file(tmp_path, trimesh.creation.box(extents=size))
    box = _impact(tmp_path, {"type": "box", "size": size}, "box")
    mesh = _impact(tmp_path, {"type": "mesh", "mesh": path}, "mesh")
    fb, fm = box.contact_force[:, 0], mesh.contact_force[:, 0]
    assert fb[:, 0].max() > 10.0  # it did hit
    np.testing.assert_allclose(fm, fb, rtol=1e-6, atol=1e-6 * fb[:, 0].max())
    np.testing.assert_allclose(mesh.node_velocity[-1], box.node_velocity[-1], rtol=1e-8)
    assert mesh.contact_events["exit_speed_ratio"][0] == pytest.approx(
        box.contact_events["exit_speed_ratio"][0], rel=1e-8)
    # the event log's body_b is minus the face code; the contact point (body frame) on the top
    for r, face in ((mesh, g.FACE_MESH), (box, g.FACE_BOX)):
        ev = r.contact_events
        assert -int(ev["body_b"][0]) == face
        assert ev["point_z"][0] == pytest.approx(0.5, abs=1e-12)
        assert ev["point_x"][0] == pytest.approx(0.1 + 0.5 * ev["onset_s"][0], abs=1e-4)
        assert ev["point_y"][0] == pytest.approx(0.2 + 0.3 * ev["onset_s"][0], abs=1e-4)


@pytest.mark.slow
def test_two_free_bodies(tmp_path):
    """The paper's net falls on a free box and a free hollow sphere side by side, no friction,
    no gravity: each body is pushed (the event log names both), the nodes' and bodies' linear
    momentum is kept and the energy balance closes."""
    data = load_scenario("capture", {"duration": 2.3, "contact.friction": "none"}).to_dict()
    data["environment"] = {"gravity": [0.0, 0.0, 0.0]}
    data["debris"] = [
        {"type": "box", "size": [2.0, 1.0, 1.0], "center": [0.0, 1.2, -1.5],
         "x_axis": [1.0, 0.2, 0.0], "motion": "free", "density": 500.0},
        {"type": "sphere", "radius": 0.6, "center": [0.0, -1.0, -1.6], "motion": "free",
         "mass": 40.0, "wall_thickness": 0.01},
    ]
    r = tethernet.run(data, out=tmp_path / "run")
    assert r.status == "complete"
    assert {0, 1} <= set(np.unique(r.contact_events["debris"]).tolist())
    assert np.linalg.norm(r.body_velocity[-1, 0]) > 1e-3
    assert np.linalg.norm(r.body_velocity[-1, 1]) > 1e-3
    assert r.summary["momentum_drift"] < 1e-10
    assert r.summary["energy_balance_error"] < 1e-4


def test_shipped_meshes_are_the_scripts(tmp_path):
    """``scripts/make_meshes.py`` makes the shipped meshes, byte for byte; each is closed and
    outward, and the satellite is 26.04 m long."""
    import importlib.util
    from pathlib import Path

    script = Path(__file__).resolve().parents[1] / "scripts" / "make_meshes.py"
    spec = importlib.util.spec_from_file_location("make_meshes", script)
    make = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(make)
    for name in make.BUILDERS:
        shipped = shapes.mesh_path(DebrisConfig(type="mesh", mesh="builtin:" + name))
        assert shipped.read_bytes() == make.build(name)
        m = shapes.load_mesh(DebrisConfig(type="mesh", mesh="builtin:" + name))
        assert m.volume > 0
    m = shapes.load_mesh(DebrisConfig(type="mesh", mesh="builtin:envisat-like.stl"))
    assert np.ptp(m.vertices[:, 2]) == pytest.approx(26.04, abs=1e-5)


@pytest.mark.slow
def test_views_draw_a_turning_mesh(tmp_path):
    """The movie, the HTML viewer and the VTK export draw a mesh body at each frame's pose: the
    shipped satellite, prescribed to turn a quarter turn about X (its long body z axis from
    world Z to -Y), far below the net."""
    pytest.importorskip("plotly")
    meshio = pytest.importorskip("meshio")
    from tethernet.views.export import export_vtk
    from tethernet.views.movie import animate
    from tethernet.views.viewer import view

    data = load_scenario("capture", {"duration": 0.5}).to_dict()
    data["debris"] = [{"type": "mesh", "mesh": "builtin:envisat-like.stl",
                       "center": [0.0, 0.0, -40.0], "motion": "prescribed",
                       "angular_velocity": [math.pi, 0.0, 0.0]}]
    data["output"] = {"interval": 0.05}
    r = tethernet.run(data, out=tmp_path / "run")
    html = view(r, tmp_path / "run.html").read_text()
    assert html.count('"type":"mesh3d"') >= len(r.time)
    export_vtk(r, tmp_path / "vtk")
    files = sorted((tmp_path / "vtk" / "debris").glob("debris_*.vtu"))
    first, last = meshio.read(files[0]), meshio.read(files[-1])
    assert len(first.cells_dict["triangle"]) == 36
    assert np.ptp(first.points[:, 2]) == pytest.approx(26.04, abs=1e-4)  # long along Z
    assert np.ptp(last.points[:, 1]) == pytest.approx(26.04, abs=1e-4)   # along Y at the end
    assert animate(r, tmp_path / "run.gif", fps=4, speed=1.0, dpi=30).stat().st_size > 0


@pytest.mark.slow
def test_tumbling_mesh_satellite_keeps_the_laws(tmp_path):
    """capture-envisat on an 11 x 11 net (2 m mesh) to 3.5 s with dopri5 (error-controlled):
    the free, tumbling 8 t mesh is hit and spun, no external force so the linear momentum stays
    to 1e-10, the energy balance closes to 1e-4, and every logged contact point lies on the
    mesh in its own frame."""
    from types import SimpleNamespace

    over = {"duration": 3.5, "net.nodes_per_side": 11, "net.mesh_length": 2.0,
            "net.corner_thread_length": 2.828427, "integrator.method": "dopri5",
            "output.interval": 0.05}
    r = tethernet.run("capture-envisat", over, out=tmp_path / "run")
    assert r.status == "complete"
    assert r.events["first_contact"] is not None
    assert r.summary["momentum_drift"] < 1e-10
    assert r.summary["energy_balance_error"] < 1e-4
    w0 = r.body_angular_velocity[0, 0]
    assert np.linalg.norm(r.body_angular_velocity[-1, 0] - w0) > 1e-6  # the net spun it
    ev = r.contact_events
    shaped = SimpleNamespace(**shape_arrays(r.scenario.debris, g.CLOSEST_POINT))
    assert ev["point_x"].size > 10
    for p in zip(ev["point_x"], ev["point_y"], ev["point_z"]):  # a 1 mm probe sphere at p
        delta = contact_at(shaped, 0, 0, p, 1e-3, [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0])[0]
        assert abs(delta - 1e-3) < 1e-9


def test_interior_points_and_winding_number(tmp_path):
    """The capture index's points fill each solid: all of a box's 12^3 grid cells, of a
    sphere's and of its 1 280-triangle mesh the same ones (the winding number: 1 inside, 0
    outside; the mesh is within 0.5 % of the sphere, the cells' centres 1 % off it or more),
    about pi/6 of the cube; and a hull round the whole satellite holds all of it."""
    from tethernet.campaign.metrics import body_points, enclosure

    box = DebrisConfig(type="box", size=[2.0, 1.0, 0.5])
    assert len(shapes.interior_points(box)) == 12 ** 3
    sphere = DebrisConfig(type="sphere", radius=1.0)
    path = _mesh_file(tmp_path, trimesh.creation.icosphere(subdivisions=3, radius=1.0))
    mesh = DebrisConfig(type="mesh", mesh=path)
    a, b = shapes.interior_points(sphere), shapes.interior_points(mesh)
    assert len(a) == len(b) and abs(len(a) / 12 ** 3 - math.pi / 6) < 0.02
    m = shapes.load_mesh(mesh)
    np.testing.assert_allclose(shapes.winding_number(np.array([[0.0, 0.0, 0.0],
                                                               [0.0, 0.0, 1.5]]), m.triangles),
                               [1.0, 0.0], atol=1e-9)
    sat = DebrisConfig(type="mesh", mesh="builtin:envisat-like.stl", center=[1.0, 2.0, 3.0],
                       axis=[1.0, 0.0, 0.0])
    pts, volume = body_points(sat)
    assert volume == pytest.approx(167.32, abs=0.01)
    # the bus (96 % of the volume), its long axis turned onto X; the 0.1 m array falls between
    # the grid's cell centres, as a volume measure may let it
    assert np.ptp(pts[:, 0]) > 6.0 and np.ptp(pts[:, 1]) < 4.0 and np.ptp(pts[:, 2]) < 4.0
    net = np.array([[x, y, z] for x in (-15, 17) for y in (-5, 9) for z in (-5, 11)], float)
    out = enclosure(net, sat.center, pts, volume)
    assert out["enclosed"] and out["capture_index"] == 1.0
