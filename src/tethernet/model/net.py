"""The lumped-parameter square net (docs/model.md §2-4, paper Eqs. 1-3 and Table 1), its
threads optionally chains of masses (``net.thread_segments``, docs/model.md §14.5).

Arrays here are 0-based; outputs label nodes and threads with the paper's 1-based numbers
(node ``i`` in the paper is index ``i - 1``). A chained net keeps the paper's nodes first, then
the threads' interior nodes thread by thread; thread ``p``'s segments are ``p n .. p n + n - 1``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

from .materials import Material
from .scenario import InitialConfig, NetConfig


@dataclass(frozen=True)
class Net:
    """Constants of a net: topology, masses, stiffnesses (SI units, 0-based indices).

    Attributes
    ----------
    nodes_per_side : int
    node_count : int
        ``Ns^2 + 4`` (net nodes, then the four corner masses), then the threads' interior
        nodes of a chained net.
    thread_i, thread_j : (P,) int64
        End nodes of each thread, directed from i to j (Eq. 1, then the corner threads); of a
        chained net, of each segment, thread by thread from its i end.
    thread_rest_length : (P,) float64
        Unstretched length ``l_p0``, m.
    thread_stiffness : (P,) float64
        ``k_p = (E A)_p / l_p0``, N/m.
    thread_mass : (P,) float64
        ``m_p = rho A_p l_p0``, kg.
    node_mass : (N,) float64
        Lumped mass (Eq. 2), kg.
    node_material : (N,) list of str
        Material of each node's contact sphere.
    node_radius : (N,) float64
        Contact-sphere radius ``(3 m / (4 pi rho))^(1/3)``, m.
    deployed_position : (N, 3) float64
        Every thread straight at its unstretched length, centred on the origin, z = 0.
    """

    nodes_per_side: int
    node_count: int
    thread_i: np.ndarray
    thread_j: np.ndarray
    thread_rest_length: np.ndarray
    thread_stiffness: np.ndarray
    thread_mass: np.ndarray
    node_mass: np.ndarray
    node_material: tuple[str, ...]
    node_radius: np.ndarray
    deployed_position: np.ndarray
    is_net_node: np.ndarray  # (N,) bool: net (thread) node, not a corner mass
    thread_segments: int = 1  # n: segments per thread (docs/model.md §14.5)
    interior_node_count: int = 0  # the threads' interior nodes, P_paper (n - 1), numbered last

    @property
    def thread_count(self) -> int:
        return len(self.thread_i)

    @property
    def corner_masses(self) -> np.ndarray:
        """0-based indices of the four corner masses."""
        n2 = self.nodes_per_side ** 2
        return np.arange(n2, n2 + 4)

    @property
    def corner_nodes(self) -> np.ndarray:
        """0-based indices of the net's corner nodes 1, Ns, Ns^2-Ns+1, Ns^2."""
        ns = self.nodes_per_side
        return np.array([0, ns - 1, ns * ns - ns, ns * ns - 1])



def thread_topology(nodes_per_side: int) -> tuple[np.ndarray, np.ndarray]:
    """Thread end nodes, 0-based, in the paper's order (Eq. 1, then the four corner threads).

    For ``i = 1..Ns^2`` and ``j = i+1..Ns^2`` a link i -> j is appended when
    ``(j = i + 1 and i mod Ns != 0) or j = i + Ns``; then ``1 -> Ns^2+1``, ``Ns -> Ns^2+2``,
    ``Ns^2-Ns+1 -> Ns^2+3``, ``Ns^2 -> Ns^2+4`` (1-based).
    """
    ns = nodes_per_side
    n2 = ns * ns
    ii, jj = [], []
    for i in range(1, n2 + 1):
        # the loop over j of Eq. 1 hits only j = i + 1 and j = i + Ns, in that order
        if i % ns != 0:
            ii.append(i)
            jj.append(i + 1)
        if i + ns <= n2:
            ii.append(i)
            jj.append(i + ns)
    ii += [1, ns, n2 - ns + 1, n2]
    jj += [n2 + 1, n2 + 2, n2 + 3, n2 + 4]
    return np.array(ii, dtype=np.int64) - 1, np.array(jj, dtype=np.int64) - 1


def grid_positions(nodes_per_side: int, spacing: float, corner_offset: float) -> np.ndarray:
    """Flat net positions (z = 0) with node ``spacing`` and the corner masses at
    ``corner_offset`` along the outward diagonals from the corner nodes (docs/model.md §2, 11)."""
    ns = nodes_per_side
    n2 = ns * ns
    idx = np.arange(n2)
    half = (ns - 1) * spacing / 2.0
    pos = np.zeros((n2 + 4, 3))
    pos[:n2, 0] = -half + (idx % ns) * spacing
    pos[:n2, 1] = -half + (idx // ns) * spacing
    d = corner_offset / math.sqrt(2.0)
    for k, (sx, sy) in enumerate(corner_signs()):
        pos[n2 + k, 0] = sx * (half + d)
        pos[n2 + k, 1] = sy * (half + d)
    return pos


def central_node(nodes_per_side: int) -> int:
    """0-based index of the net node at row and column ``(Ns - 1) // 2``: the centre of an odd
    net, the nearest node to it of an even one (node 15 of the paper's Ns = 6 net, one of the
    first to touch the cylinder's top face)."""
    return ((nodes_per_side - 1) // 2) * (nodes_per_side + 1)


def corner_signs() -> tuple[tuple[int, int], ...]:
    """(sx, sy) of corner masses Ns^2+1..Ns^2+4: (-,-), (+,-), (-,+), (+,+)."""
    return ((-1, -1), (1, -1), (-1, 1), (1, 1))


def chain_topology(thread_i: np.ndarray, thread_j: np.ndarray, node_count: int,
                   segments: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every thread ``i -> j`` of a net of ``node_count`` nodes split into ``segments``
    segments through ``segments - 1`` new interior nodes (docs/model.md §14.5): thread ``p``'s
    interior nodes are ``node_count + p (n - 1) ..`` from its ``i`` end, its segments
    ``p n .. p n + n - 1``. Returns the segments' end nodes and each segment's thread."""
    n = segments
    p = len(thread_i)
    chain = np.empty((p, n + 1), dtype=np.int64)
    chain[:, 0] = thread_i
    chain[:, n] = thread_j
    chain[:, 1:n] = node_count + np.arange(p * (n - 1)).reshape(p, n - 1)
    return chain[:, :-1].ravel(), chain[:, 1:].ravel(), np.repeat(np.arange(p), n)


def chain_positions(position: np.ndarray, thread_i: np.ndarray, thread_j: np.ndarray,
                    segments: int) -> np.ndarray:
    """``position`` (N, 3) of the paper's nodes (or their velocities) with every thread's
    interior nodes appended, evenly spaced on the straight line between its ends (or
    interpolated linearly between the ends' velocities), in :func:`chain_topology`'s order."""
    f = np.arange(1, segments)[None, :, None] / segments
    a, b = position[thread_i][:, None, :], position[thread_j][:, None, :]
    return np.concatenate([position, (a + f * (b - a)).reshape(-1, 3)])


def build_net(cfg: NetConfig, materials: dict[str, Material]) -> Net:
    """Build the net's constants from its configuration (docs/model.md §2-4, 6, 14.5).

    Threads as chains (``thread_segments = n``): each segment has the rest length ``l0 / n``,
    the stiffness ``E A / (l0 / n) = n k`` and the mass ``m_t / n``, lumped half to each of its
    ends like a thread's (Eq. 2), so an interior node carries ``m_t / n``; ``n = 1`` is the
    paper's net."""
    ns = cfg.nodes_per_side
    n2 = ns * ns
    seg = cfg.thread_segments
    paper_i, paper_j = thread_topology(ns)
    interior = len(paper_i) * (seg - 1)
    node_count = n2 + 4 + interior
    ti, tj, parent = chain_topology(paper_i, paper_j, n2 + 4, seg)
    net_mat = materials[cfg.material]
    inner = len(paper_i) - 4
    rest = np.full(len(paper_i), cfg.mesh_length)
    rest[inner:] = cfg.corner_thread_length
    radius = np.full(len(paper_i), cfg.thread_radius)
    radius[inner:] = cfg.corner_thread_radius
    rest = rest[parent] / seg
    area = math.pi * radius[parent]**2
    thread_mass = net_mat.density * area * rest
    stiffness = net_mat.young_modulus * area / rest
    node_mass = np.zeros(node_count)
    np.add.at(node_mass, ti, thread_mass / 2.0)
    np.add.at(node_mass, tj, thread_mass / 2.0)
    node_mass[n2:n2 + 4] += cfg.corner_mass
    node_material = tuple([cfg.material] * n2 + [cfg.corner_material] * 4
                          + [cfg.material] * interior)
    density = np.array([materials[m].density for m in node_material])
    node_radius = np.cbrt(3.0 * node_mass / (4.0 * math.pi * density))
    deployed = chain_positions(grid_positions(ns, cfg.mesh_length, cfg.corner_thread_length),
                               paper_i, paper_j, seg)
    is_net_node = np.ones(node_count, dtype=bool)
    is_net_node[n2:n2 + 4] = False
    return Net(ns, node_count, ti, tj, rest, stiffness, thread_mass, node_mass, node_material,
               node_radius, deployed, is_net_node, seg, interior)


def stiffness_matrix(net: Net, position: np.ndarray, dims: int = 3) -> scipy.sparse.csr_matrix:
    """Sparse tangent stiffness ``sum_p k_p e_p e_p^T`` of taut threads at ``position``
    (restricted to the first ``dims`` coordinates)."""
    d = position[net.thread_j, :dims] - position[net.thread_i, :dims]
    e = d / np.linalg.norm(d, axis=1)[:, None]
    rows, cols, vals = [], [], []
    for a in range(dims):
        for b in range(dims):
            kab = net.thread_stiffness * e[:, a] * e[:, b]
            for (ni, nj, sign) in ((net.thread_i, net.thread_i, 1.0),
                                   (net.thread_j, net.thread_j, 1.0),
                                   (net.thread_i, net.thread_j, -1.0),
                                   (net.thread_j, net.thread_i, -1.0)):
                rows.append(ni * dims + a)
                cols.append(nj * dims + b)
                vals.append(sign * kab)
    n = net.node_count * dims
    return scipy.sparse.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n))


def lowest_natural_frequency(net: Net) -> float:
    """``omega_1`` (rad/s): the lowest non-zero natural frequency of the fully deployed net,
    linearised about every thread straight at its unstretched length (docs/model.md §12).

    The deployed net is flat, so out-of-plane motion has no stiffness and the in-plane
    problem ``K v = omega^2 M v`` (2N degrees of freedom) holds every non-zero mode.
    """
    k = stiffness_matrix(net, net.deployed_position, dims=2)
    m = np.repeat(net.node_mass, 2)
    n = k.shape[0]
    scale = float(np.max(net.thread_stiffness) / np.min(net.node_mass))
    if n <= 3000:
        w2 = scipy.linalg.eigh(k.toarray(), np.diag(m), eigvals_only=True)
    else:
        # shift-invert just below zero: K + |sigma| M is SPD; |sigma| far below omega_1^2 keeps
        # the zero modes (1/|sigma|) well apart from the lowest elastic ones
        want = 2 * net.nodes_per_side + 16
        # a fixed start vector: ARPACK's default is random, and the last digits of omega_1
        # (so of beta) would change from run to run, and with them every snap after
        start = np.random.default_rng(0).standard_normal(n)
        while True:
            w2 = scipy.sparse.linalg.eigsh(k, k=want, M=scipy.sparse.diags(m),
                                           sigma=-1e-8 * scale, which="LM", v0=start,
                                           return_eigenvectors=False)
            w2 = np.sort(w2)
            if np.sum(w2 > 1e-9 * scale) >= 2 or want >= n - 1:
                break
            want = min(2 * want, n - 1)
    nonzero = w2[w2 > 1e-9 * scale]
    return float(math.sqrt(nonzero[0]))


def thread_damping(net: Net, cfg: NetConfig) -> float:
    """``beta = 2 xi / omega_1`` (s) when ``beta = "auto"``, else the given number."""
    if cfg.beta == "auto":
        return 2.0 * cfg.damping_ratio / lowest_natural_frequency(net)
    return float(cfg.beta)


def highest_natural_frequency_bound(net: Net) -> float:
    """``omega_max`` (rad/s) bounded by Gershgorin over the threads' stiffness:
    ``omega_max^2 <= max_i 2 sum_p k_p / m_i``, the sum over node i's threads (exact for a
    taut square grid's highest mode)."""
    k_sum = np.zeros(net.node_count)
    np.add.at(k_sum, net.thread_i, net.thread_stiffness)
    np.add.at(k_sum, net.thread_j, net.thread_stiffness)
    return float(np.sqrt((2.0 * k_sum / net.node_mass).max()))


def initial_state(net: Net, cfg: NetConfig, init: InitialConfig) -> tuple[np.ndarray, np.ndarray]:
    """Initial positions and velocities (N, 3) per docs/model.md §11; a chained thread's
    interior nodes evenly spaced on the straight line between its ends, their velocities
    interpolated linearly between the ends' (docs/model.md §14.5)."""
    pos = grid_positions(net.nodes_per_side, init.fold * cfg.mesh_length,
                         init.fold * cfg.corner_thread_length)
    pos += np.asarray(init.center, dtype=float)
    vel = np.zeros_like(pos)
    vel += np.asarray(init.velocity, dtype=float)
    rel = pos - np.asarray(init.center, dtype=float)
    vel[:, 0] += -init.spin_rate * rel[:, 1]
    vel[:, 1] += init.spin_rate * rel[:, 0]
    cmv = init.corner_mass_velocity
    for k, (sx, sy) in enumerate(corner_signs()):
        vel[net.corner_masses[k]] += (sx * cmv[0], sy * cmv[1], cmv[2])
    if net.thread_segments > 1:
        paper_i, paper_j = thread_topology(net.nodes_per_side)
        pos = chain_positions(pos, paper_i, paper_j, net.thread_segments)
        vel = chain_positions(vel, paper_i, paper_j, net.thread_segments)
    return pos, vel
