"""Contact geometry: sphere against the cylinder (both modes) and the ground, and the
broad-phase search of sphere-sphere contacts (docs/model.md §6, paper Table 2 and Eqs. 5-9)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tethernet.kernels import geometry as g
from tethernet.kernels.broadphase import find_contacts, find_contacts_all_pairs, table_size

RC, HH = 1.0, 1.0          # the paper's cylinder: radius 1, height 2
C = np.array([0.3, -0.2, -2.0])
R_NODE = 1.1447e-2


def closest(p, radius=R_NODE, c=C, axis=(0.0, 0.0, 1.0), rc=RC, hh=HH):
    return g.cylinder_closest_point(*p, radius, *c, *axis, rc, hh)


def face(slot, p, radius=R_NODE, c=C, axis=(0.0, 0.0, 1.0), rc=RC, hh=HH):
    return g.cylinder_face(slot, *p, radius, *c, *axis, rc, hh)


def table2(p, radius=R_NODE):
    """Paper Table 2 formulas, written out: (delta, normal) of the top, lateral and bottom
    faces for a node centre ``p`` (axis along Z)."""
    x, y, z = p - C
    d = math.hypot(x, y)
    return {0: (radius - (z - HH), (0.0, 0.0, 1.0)),
            1: (radius + RC - d, (x / d, y / d, 0.0)),
            2: (radius + (z + HH), (0.0, 0.0, -1.0))}


def random_points(rng, region, count):
    """Node centres near one face, away from the rim by more than 2 R."""
    pts = []
    for _ in range(count):
        phi = rng.uniform(0, 2 * math.pi)
        if region == "top":
            rad = rng.uniform(0, RC - 2 * R_NODE)
            z = HH + rng.uniform(-0.9, 0.999) * R_NODE
        elif region == "bottom":
            rad = rng.uniform(0, RC - 2 * R_NODE)
            z = -HH - rng.uniform(-0.9, 0.999) * R_NODE
        else:
            rad = RC + rng.uniform(-0.9, 0.999) * R_NODE
            z = rng.uniform(-HH + 2 * R_NODE, HH - 2 * R_NODE)
        pts.append(C + [rad * math.cos(phi), rad * math.sin(phi), z])
    return pts


@pytest.mark.parametrize("region, slot", [("top", 0), ("lateral", 1), ("bottom", 2)])
def test_modes_agree_with_table2_away_from_rim(region, slot):
    """docs/model.md §6: on a face, away from the rim, closest_point is exactly Table 2, and so is
    the faces mode's slot for that face (penetration and outward normal)."""
    rng = np.random.default_rng(slot)
    for p in random_points(rng, region, 300):
        d_ref, n_ref = table2(p)[slot]
        dc, *nc, fc = closest(p)
        df, *nf, ff = face(slot, p)
        assert dc == pytest.approx(d_ref, abs=1e-14)
        assert df == pytest.approx(d_ref, abs=1e-14)
        np.testing.assert_allclose(nc, n_ref, atol=1e-12)
        np.testing.assert_allclose(nf, n_ref, atol=1e-12)
        assert fc == ff == (g.FACE_TOP, g.FACE_LATERAL, g.FACE_BOTTOM)[slot]
        assert dc > 0  # (deeper than R where the centre is inside: tunnelling)


def test_faces_mode_other_faces_do_not_fire_on_top():
    """docs/model.md §6 faces mode: a node just above the top face's centre touches the top face
    only (the lateral slot needs |z - zc| < h/2; the bottom slot is on the other side)."""
    p = C + [0.1, 0.1, HH + 0.5 * R_NODE]
    assert face(0, p)[0] == pytest.approx(0.5 * R_NODE)
    assert not face(1, p)[0] > 0
    assert not face(2, p)[0] > 0


@pytest.mark.parametrize("height", [0.3, 0.7, 0.95])
def test_rim_contact_continuous_closest_point(height):
    """docs/model.md §6: scanning a node radially across the top rim at a fixed height above the top
    face, the closest_point penetration and normal change continuously (no jump of order R,
    which at this stiffness would be a spurious 1e5 N force)."""
    z = HH + height * R_NODE
    rad = np.linspace(RC - 3 * R_NODE, RC + 1.2 * R_NODE, 20001)
    step = rad[1] - rad[0]
    res = np.array([closest(C + [r, 0.0, z]) for r in rad])
    delta, normal = res[:, 0], res[:, 1:4]
    inside = delta > -1.0  # finite everywhere
    assert inside.all()
    assert np.max(np.abs(np.diff(delta))) <= 1.01 * step
    assert np.max(np.linalg.norm(np.diff(normal, axis=0), axis=1)) < 50 * step / R_NODE
    # on the top face: Table 2; beyond the rim: sphere-edge distance; the contact ends where
    # the node clears the edge, at r = RC + sqrt(R^2 - (z - HH)^2)
    np.testing.assert_allclose(delta[rad < RC], R_NODE - height * R_NODE, atol=1e-14)
    edge = RC + math.sqrt(R_NODE**2 - (height * R_NODE) ** 2)
    assert np.all(delta[rad < edge - 2 * step] > 0)
    assert np.all(delta[rad > edge + 2 * step] < 0)
    np.testing.assert_allclose(normal[rad < RC], [[0.0, 0.0, 1.0]] * int(np.sum(rad < RC)),
                               atol=1e-14)


def test_rim_contact_continuous_down_the_side():
    """docs/model.md §6: scanning a node down over the rim onto the lateral face (radial offset
    fixed), the closest_point penetration is continuous and ends as Table 2's lateral formula."""
    d_off = 0.4 * R_NODE
    zs = np.linspace(HH + 1.2 * R_NODE, HH - 3 * R_NODE, 20001)
    step = abs(zs[1] - zs[0])
    res = np.array([closest(C + [RC + d_off, 0.0, z]) for z in zs])
    assert np.max(np.abs(np.diff(res[:, 0]))) <= 1.01 * step
    below = zs < HH
    np.testing.assert_allclose(res[below, 0], R_NODE - d_off, atol=1e-14)
    np.testing.assert_allclose(res[below, 1:4], [[1.0, 0.0, 0.0]] * int(below.sum()),
                               atol=1e-14)


def test_faces_mode_rim_jump_documented():
    """docs/model.md §6: the faces mode is the paper's Table 2 literally; just beyond the top rim no
    face fires, so its penetration jumps from R - (z - h/2) to nothing there (the flaw that
    closest_point removes)."""
    z = HH + 0.5 * R_NODE
    inside = face(0, C + [RC - 1e-9, 0.0, z])[0]
    outside = [face(s, C + [RC + 1e-9, 0.0, z])[0] for s in range(3)]
    assert inside == pytest.approx(0.5 * R_NODE)
    assert all(not (d > 0) for d in outside)
    assert closest(C + [RC + 1e-9, 0.0, z])[0] == pytest.approx(0.5 * R_NODE, abs=1e-8)


@pytest.mark.parametrize("offset", [
    (0.0, 0.0, 0.5), (0.5, 0.2, 0.9), (0.95, 0.0, 0.0), (0.1, -0.3, -0.8), (0.0, 0.0, 0.0)])
def test_centre_inside_is_tunnelling(offset):
    """docs/model.md §6: a node centre inside the solid cylinder gives delta > R_i (a tunnelling
    fault for the caller to report), never a small or negative penetration."""
    p = C + np.array(offset)
    delta = closest(p)[0]
    assert delta > R_NODE
    # nearest surface distance added to R
    x, y, z = p - C
    depth = min(RC - math.hypot(x, y), HH - abs(z))
    assert delta == pytest.approx(R_NODE + depth, abs=1e-14)


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("mode", ["closest_point", "faces"])
def test_arbitrary_axis_gives_same_penetrations(seed, mode):
    """docs/model.md §6: the geometry depends only on the node's position relative to the body:
    rotating the whole problem (axis along an arbitrary direction, the centre moved) gives the same
    penetrations and rotated normals, in both modes."""
    rng = np.random.default_rng(seed)
    rot = Rotation.random(random_state=seed).as_matrix()
    c2 = rng.normal(size=3) * 3
    axis = rot @ [0.0, 0.0, 1.0]
    pts = (random_points(rng, "top", 40) + random_points(rng, "lateral", 40)
           + random_points(rng, "bottom", 40))
    # the rim region too
    pts += [C + [RC + 0.3 * R_NODE, 0.1, HH + 0.4 * R_NODE],
            C + [0.2, RC + 0.5 * R_NODE, -HH - 0.3 * R_NODE]]
    code = g.GEOMETRY_MODES[mode]
    slots = g.debris_slot_count(g.CYLINDER, code)
    for p in pts:
        q = c2 + rot @ (p - C)
        for s in range(slots):
            a = g.debris_contact(g.CYLINDER, code, s, *p, R_NODE, *C, 0.0, 0.0, 1.0, RC, HH)
            b = g.debris_contact(g.CYLINDER, code, s, *q, R_NODE, *c2, *axis, RC, HH)
            if not math.isfinite(a[0]):
                assert not math.isfinite(b[0])
                continue
            assert b[0] == pytest.approx(a[0], abs=1e-12)
            if a[0] > 0:
                np.testing.assert_allclose(b[1:4], rot @ np.array(a[1:4]), atol=1e-9)
                assert a[4] == b[4]


def test_ground_contact():
    """docs/model.md §6 / 11: the ground is the half-space below the plane through c with normal n:
    delta = R - (p - c) . n, normal n; any orientation."""
    assert g.ground_contact(0.3, 0.4, 0.005, 0.01, 0, 0, 0, 0, 0, 1)[:4] == \
        pytest.approx((0.005, 0.0, 0.0, 1.0))
    assert g.ground_contact(0.0, 0.0, 1.0, 0.01, 0, 0, 0, 0, 0, 1)[0] < 0
    n = np.array([1.0, 2.0, 2.0]) / 3.0
    c = np.array([1.0, -1.0, 0.5])
    p = c + 0.004 * n + np.array([2.0, -1.0, 0.0])  # (2, -1, 0) is perpendicular to n
    delta, *normal, face_code = g.ground_contact(*p, 0.01, *c, *n)
    assert delta == pytest.approx(0.006, abs=1e-14)
    np.testing.assert_allclose(normal, n)
    assert face_code == g.FACE_GROUND


# -- broad phase ---------------------------------------------------------------------------

def broad_phase(pos, radius, reach, cell_size=None):
    n = len(pos)
    if cell_size is None:
        cell_size = 2 * reach * radius.max()
    node_cell = np.zeros((n, 3), np.int64)
    node_hash = np.zeros(n, np.int64)
    bucket_start = np.zeros(table_size(n) + 1, np.int64)
    bucket_nodes = np.zeros(n, np.int64)
    cap = n * (n - 1) // 2 + 100 if n <= 500 else 40 * n + 100
    out_i = np.zeros(cap, np.int64)
    out_j = np.zeros(cap, np.int64)
    count = find_contacts(pos, radius, reach, cell_size, node_cell, node_hash, bucket_start,
                          bucket_nodes, out_i, out_j)
    assert count <= cap
    return sorted(zip(out_i[:count].tolist(), out_j[:count].tolist())), count


CONFIGS = [
    ("spread", 300, 0), ("spread", 2000, 1), ("clustered", 500, 2), ("clustered", 2000, 3),
    ("net-like", 1600, 4), ("far-from-origin", 800, 5), ("one-cell", 200, 6),
]


def make_config(kind, n, rng):
    radius = rng.uniform(0.005, 0.045, size=n)
    if kind == "spread":
        pos = rng.uniform(-0.3, 0.3, size=(n, 3)) * (n / 300) ** (1 / 3)
    elif kind == "clustered":
        centres = rng.uniform(-2, 2, size=(8, 3))
        pos = centres[rng.integers(0, 8, n)] + rng.normal(scale=0.08, size=(n, 3))
    elif kind == "net-like":
        side = int(math.sqrt(n))
        ij = np.stack(np.meshgrid(np.arange(side), np.arange(side)), -1).reshape(-1, 2)
        pos = np.zeros((n, 3))
        pos[: len(ij), :2] = ij * 0.04 - 0.8
        pos[: len(ij)] += rng.normal(scale=0.01, size=(len(ij), 3))
        pos[len(ij):] = rng.uniform(-1, 1, size=(n - len(ij), 3))
    elif kind == "far-from-origin":
        pos = rng.uniform(-1, 1, size=(n, 3)) + [1e4, -3e4, 5e3]
    else:
        pos = rng.uniform(0.0, 0.05, size=(n, 3))
    return pos, radius


@pytest.mark.parametrize("kind, n, seed", CONFIGS)
@pytest.mark.parametrize("reach", [1.0, 1.4])
def test_broad_phase_matches_all_pairs(kind, n, seed, reach):
    """docs/model.md §6 (self-contact among all nodes): the hash-grid search finds exactly the pairs
    i < j with |r_j - r_i| < reach (R_i + R_j) of the all-pairs reference, for spread,
    clustered, net-like, far-from-origin (negative and large cell indices) and single-cell
    configurations."""
    rng = np.random.default_rng(seed)
    pos, radius = make_config(kind, n, rng)
    found, count = broad_phase(pos, radius, reach)
    ref = find_contacts_all_pairs(pos, radius, reach)
    assert len(ref) > 0
    assert count == len(ref)
    assert found == ref


def test_broad_phase_larger_cells_same_pairs():
    """The result does not depend on the cell size as long as it is >= 2 reach max R."""
    rng = np.random.default_rng(11)
    pos, radius = make_config("clustered", 1000, rng)
    ref = find_contacts_all_pairs(pos, radius, 1.1)
    for cell in (2 * 1.1 * radius.max(), 0.2, 1.0):
        assert broad_phase(pos, radius, 1.1, cell)[0] == ref


def test_broad_phase_overflow_reports_count():
    """More pairs than the output arrays hold: the true count is returned (the caller
    reports the overflow), and the first pairs written are real pairs."""
    rng = np.random.default_rng(3)
    n = 300
    pos = rng.uniform(0.0, 0.05, size=(n, 3))
    radius = np.full(n, 0.03)
    ref = find_contacts_all_pairs(pos, radius)
    out_i = np.zeros(10, np.int64)
    out_j = np.zeros(10, np.int64)
    count = find_contacts(pos, radius, 1.0, 0.06, np.zeros((n, 3), np.int64),
                          np.zeros(n, np.int64), np.zeros(table_size(n) + 1, np.int64),
                          np.zeros(n, np.int64), out_i, out_j)
    assert count == len(ref) > 10
    assert set(zip(out_i.tolist(), out_j.tolist())) <= set(ref)
