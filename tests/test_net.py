"""The lumped-parameter net: numbering, topology, masses, stiffness, radii, omega_1 (docs/model.md
§2-4, 6, 12; paper Eqs. 1-3 and Table 1)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from tethernet.model.materials import BUILTIN_MATERIALS
from tethernet.model.net import (build_net, initial_state, lowest_natural_frequency,
                                 stiffness_matrix, thread_damping, thread_topology)
from tethernet.model.scenario import load_scenario


def links(ns):
    """Threads as 1-based (i, j) tuples."""
    ti, tj = thread_topology(ns)
    return list(zip((ti + 1).tolist(), (tj + 1).tolist()))


def test_table1_links():
    """docs/model.md §2 / Table 1 check values: links 1..5, 60 and the corner threads 61..64 (Ns =
    6)."""
    lk = links(6)
    assert len(lk) == 64
    assert lk[:5] == [(1, 2), (1, 7), (2, 3), (2, 8), (3, 4)]
    assert lk[59] == (35, 36)
    assert lk[60:] == [(1, 37), (6, 38), (31, 39), (36, 40)]


def test_two_by_two_net_links():
    """docs/model.md §2, Eq. 1 by hand for Ns = 2: 1-2, 1-3, 2-4, 3-4, then the corner threads."""
    assert links(2) == [(1, 2), (1, 3), (2, 4), (3, 4), (1, 5), (2, 6), (3, 7), (4, 8)]


@pytest.mark.parametrize("ns", [2, 3, 4, 6, 7, 11, 20])
def test_thread_count_and_eq1_rule(ns):
    """docs/model.md §2: 2 Ns (Ns - 1) inner threads built by Eq. 1's loop (in loop order), + 4."""
    lk = links(ns)
    n2 = ns * ns
    assert len(lk) == 2 * ns * (ns - 1) + 4
    expected = [(i, j) for i in range(1, n2 + 1) for j in range(i + 1, n2 + 1)
                if (j == i + 1 and i % ns != 0) or j == i + ns]
    assert lk[:-4] == expected
    assert lk[-4:] == [(1, n2 + 1), (ns, n2 + 2), (n2 - ns + 1, n2 + 3), (n2, n2 + 4)]
    assert len(set(lk)) == len(lk)


def test_node_positions_numbering(paper_net):
    """docs/model.md §2: node 1 at (-X,-Y), Ns at (+X,-Y), Ns^2-Ns+1 at (-X,+Y), Ns^2 at (+X,+Y);
    x = -L/2 + c l0, y = -L/2 + r l0; corner masses on the outward diagonals at lCT0."""
    p = paper_net.deployed_position
    ns = 6
    for i in range(36):
        c, r = i % ns, i // ns
        np.testing.assert_allclose(p[i], [-2.5 + c, -2.5 + r, 0.0], atol=1e-15)
    np.testing.assert_allclose(p[0, :2], [-2.5, -2.5])
    np.testing.assert_allclose(p[5, :2], [2.5, -2.5])
    np.testing.assert_allclose(p[30, :2], [-2.5, 2.5])
    np.testing.assert_allclose(p[35, :2], [2.5, 2.5])
    for k, corner in enumerate([0, 5, 30, 35]):
        d = p[36 + k] - p[corner]
        assert np.linalg.norm(d) == pytest.approx(1.4142, rel=1e-12)
        # outward diagonal: same signs as the corner node's coordinates
        assert np.all(np.sign(d[:2]) == np.sign(p[corner, :2]))
        assert abs(abs(d[0]) - abs(d[1])) < 1e-12


def test_deployed_threads_straight(paper_net):
    """docs/model.md §12: in the fully deployed net every thread is straight at its unstretched
    length."""
    p = paper_net.deployed_position
    length = np.linalg.norm(p[paper_net.thread_j] - p[paper_net.thread_i], axis=1)
    np.testing.assert_allclose(length, paper_net.thread_rest_length, rtol=1e-12)


def test_thread_masses(paper_net):
    """docs/model.md §3 check values: m_p = rho pi R^2 l0: inner 4.5239e-3 kg, corner 2.5591e-2
    kg."""
    m = paper_net.thread_mass
    assert m[:60] == pytest.approx(np.full(60, 4.5239e-3), rel=5e-5)
    assert m[60:] == pytest.approx(np.full(4, 2.5591e-2), rel=5e-5)


def test_node_masses(paper_net):
    """docs/model.md §3 check values (Eq. 2): inner 9.0478e-3, edge 6.7858e-3, net corner 1.7319e-2,
    corner mass 0.51280, whole system 2.3738 kg."""
    m = paper_net.node_mass
    assert m[7] == pytest.approx(9.0478e-3, rel=5e-5)      # node 8: 4 inner threads
    assert m[14] == pytest.approx(9.0478e-3, rel=5e-5)     # node 15
    assert m[1] == pytest.approx(6.7858e-3, rel=5e-5)      # node 2: edge, 3 threads
    assert m[6] == pytest.approx(6.7858e-3, rel=5e-5)      # node 7: edge
    for corner in (0, 5, 30, 35):
        assert m[corner] == pytest.approx(1.7319e-2, rel=5e-5)
    for cm in range(36, 40):
        assert m[cm] == pytest.approx(0.51280, rel=5e-5)
    assert m.sum() == pytest.approx(2.3738, rel=5e-5)


def test_thread_stiffness(paper_net):
    """docs/model.md §4 check values: k = E A / l0: inner 2.1991e5 N/m, corner 6.2201e5 N/m."""
    k = paper_net.thread_stiffness
    assert k[:60] == pytest.approx(np.full(60, 2.1991e5), rel=5e-5)
    assert k[60:] == pytest.approx(np.full(4, 6.2201e5), rel=5e-5)


def test_contact_radii(paper_net):
    """docs/model.md §6 check values: R = (3 m / (4 pi rho))^(1/3): inner node 1.1447e-2 m, corner
    mass 4.3971e-2 m (rho = 1440 for both, as printed)."""
    r = paper_net.node_radius
    assert r[7] == pytest.approx(1.1447e-2, rel=5e-5)
    assert r[36:] == pytest.approx(np.full(4, 4.3971e-2), rel=5e-5)
    rho = np.array([BUILTIN_MATERIALS[m].density for m in paper_net.node_material])
    np.testing.assert_allclose(r, np.cbrt(3 * paper_net.node_mass / (4 * math.pi * rho)),
                               rtol=1e-14)


def test_omega1_and_beta(paper_net):
    """docs/model.md §4/12 check values: omega_1 = 381.96 rad/s, beta = 2 xi / omega_1 = 5.5504e-4
    s."""
    s = load_scenario("deployment")
    assert lowest_natural_frequency(paper_net) == pytest.approx(381.96, abs=0.005)
    assert thread_damping(paper_net, s.net) == pytest.approx(5.5504e-4, rel=5e-5)


def test_omega1_from_full_3d_problem(paper_net):
    """docs/model.md §12: the 3-D linearisation (120 dof) has 56 zero modes (64 threads), and its
    lowest non-zero frequency is omega_1 = 381.96 rad/s (independent of the in-plane reduction)."""
    k = stiffness_matrix(paper_net, paper_net.deployed_position, dims=3).toarray()
    m = np.repeat(paper_net.node_mass, 3)
    w2 = scipy.linalg.eigh(k, np.diag(m), eigvals_only=True)
    scale = k.max() / m.min()
    zero = np.abs(w2) < 1e-9 * scale
    assert np.count_nonzero(zero) == 56
    assert math.sqrt(np.min(w2[~zero])) == pytest.approx(381.96, abs=0.005)


def test_beta_given_directly(paper_net):
    """docs/model.md §4: ``beta`` may be given directly (a number overrides "auto")."""
    s = load_scenario("deployment", {"net.beta": 1.25e-3})
    assert thread_damping(paper_net, s.net) == 1.25e-3


@pytest.mark.parametrize("seed", range(6))
def test_mass_conservation_random_nets(seed):
    """docs/model.md §3 (Eq. 2): lumping conserves mass: sum of node masses = sum of thread masses +
    4 mCM, for any Ns >= 2, mesh length, thread radii and corner mass."""
    rng = np.random.default_rng(seed)
    ns = int(rng.integers(2, 16))
    over = {"net.nodes_per_side": ns, "net.mesh_length": float(rng.uniform(0.05, 3.0)),
            "net.corner_thread_length": float(rng.uniform(0.05, 3.0)),
            "net.thread_radius": float(rng.uniform(1e-4, 5e-3)),
            "net.corner_thread_radius": float(rng.uniform(1e-4, 5e-3)),
            "net.corner_mass": float(rng.uniform(0.0, 2.0))}
    s = load_scenario("deployment", over)
    net = build_net(s.net, s.material_table())
    assert net.node_count == ns * ns + 4
    assert net.thread_count == 2 * ns * (ns - 1) + 4
    assert net.node_mass.sum() == pytest.approx(net.thread_mass.sum() + 4 * s.net.corner_mass,
                                                rel=1e-12)
    rho = BUILTIN_MATERIALS["kevlar"].density
    radius = np.where(np.arange(net.thread_count) < net.thread_count - 4, s.net.thread_radius,
                      s.net.corner_thread_radius)
    np.testing.assert_allclose(net.thread_mass,
                               rho * math.pi * radius**2 * net.thread_rest_length, rtol=1e-13)
    # each node carries half of every attached thread
    half = np.zeros(net.node_count)
    np.add.at(half, net.thread_i, net.thread_mass / 2)
    np.add.at(half, net.thread_j, net.thread_mass / 2)
    half[ns * ns:] += s.net.corner_mass
    np.testing.assert_allclose(net.node_mass, half, rtol=1e-13)


def test_deployment_initial_state(paper_net):
    """docs/model.md §11: partially closed net (every thread at l0 / 2, corner threads too), all at
    rest but the corner masses: (-1,-1,-2), (1,-1,-2), (-1,1,-2), (1,1,-2) m/s."""
    s = load_scenario("deployment")
    pos, vel = initial_state(paper_net, s.net, s.initial)
    length = np.linalg.norm(pos[paper_net.thread_j] - pos[paper_net.thread_i], axis=1)
    np.testing.assert_allclose(length, 0.5 * paper_net.thread_rest_length, rtol=1e-12)
    np.testing.assert_allclose(pos[:, 2], 0.0, atol=0)
    np.testing.assert_array_equal(vel[:36], 0.0)
    np.testing.assert_array_equal(vel[36:], [[-1, -1, -2], [1, -1, -2], [-1, 1, -2], [1, 1, -2]])
    # corner masses at (+-lCT0 / (2 sqrt 2)) beyond their corner nodes
    d = 1.4142 / (2 * math.sqrt(2))
    np.testing.assert_allclose(pos[36, :2], pos[0, :2] - d, rtol=1e-12)
    np.testing.assert_allclose(pos[39, :2], pos[35, :2] + d, rtol=1e-12)
