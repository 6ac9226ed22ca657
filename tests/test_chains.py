"""Threads as chains of masses, ``net.thread_segments`` (docs/model.md §14.5): numbering, mass
and length, the deployed net's lowest frequency as the chains refine, a wave's speed along a
chain, and a chained net's capture, in which the threads' interior nodes touch the debris."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import tethernet
from tethernet import runner
from tethernet.model.net import (Net, build_net, chain_topology, initial_state,
                                 lowest_natural_frequency, thread_topology)
from tethernet.model.scenario import ScenarioError, load_scenario
from tethernet.model.system import assemble


def _net(segments: int, name: str = "capture"):
    s = load_scenario(name)
    cfg = dataclasses.replace(s.net, thread_segments=segments)
    return s, cfg, build_net(cfg, s.material_table())


def test_one_segment_is_the_papers_net():
    """``thread_segments = 1`` gives the paper's net, array for array (the check values of
    docs/model.md §2-4: 40 nodes, 64 threads, an inner node of 9.0478e-3 kg)."""
    _, _, net = _net(1)
    ti, tj = thread_topology(6)
    assert net.node_count == 40 and net.interior_node_count == 0
    assert np.array_equal(net.thread_i, ti) and np.array_equal(net.thread_j, tj)
    assert net.node_mass[7] == pytest.approx(9.0478e-3, rel=1e-4)


@pytest.mark.parametrize("n", [2, 3, 5])
def test_chain_numbering_mass_length_and_stiffness(n):
    """Each thread ``p`` becomes segments ``p n .. p n + n - 1`` from its ``i`` end through
    interior nodes ``40 + p (n - 1) ..``; every segment has ``l0 / n``, ``n k`` and
    ``m_t / n``, the net's total mass and thread length are the paper net's, an interior node
    carries ``m_t / n`` and each of the thread's ends ``m_t / (2 n)`` from it."""
    _, _, paper = _net(1)
    _, _, net = _net(n)
    p_count = paper.thread_count
    assert net.node_count == 40 + p_count * (n - 1)
    assert net.thread_count == p_count * n
    assert net.node_mass.sum() == pytest.approx(paper.node_mass.sum(), rel=1e-14)
    assert net.thread_rest_length.sum() == pytest.approx(paper.thread_rest_length.sum(),
                                                          rel=1e-14)
    for p in (0, 17, p_count - 1):  # an inner thread, another, the last corner thread
        seg = np.arange(p * n, p * n + n)
        interior = 40 + p * (n - 1) + np.arange(n - 1)
        chain = np.concatenate([[paper.thread_i[p]], interior, [paper.thread_j[p]]])
        assert np.array_equal(net.thread_i[seg], chain[:-1])
        assert np.array_equal(net.thread_j[seg], chain[1:])
        assert np.allclose(net.thread_rest_length[seg], paper.thread_rest_length[p] / n,
                           rtol=1e-14)
        assert np.allclose(net.thread_stiffness[seg], n * paper.thread_stiffness[p],
                           rtol=1e-12)
        assert np.allclose(net.node_mass[interior], paper.thread_mass[p] / n, rtol=1e-13)
        # the interior nodes lie evenly on the deployed thread
        a, b = paper.deployed_position[paper.thread_i[p]], paper.deployed_position[
            paper.thread_j[p]]
        expected = a + np.arange(1, n)[:, None] / n * (b - a)
        assert np.allclose(net.deployed_position[interior], expected, atol=1e-14)
    # a net node of four inner threads: 4 m_t / 2 in the paper's net, 4 m_t / (2 n) here
    assert net.node_mass[7] == pytest.approx(paper.node_mass[7] / n, rel=1e-13)
    # the corner masses keep their numbers 37..40 and their own mass
    assert not net.is_net_node[36:40].any() and net.is_net_node[40:].all()
    assert np.all(net.node_mass[36:40] > 0.5)


def test_initial_state_of_a_chain_is_straight_and_moving_with_its_ends():
    """The interior nodes start on the straight line between their thread's ends at the start
    (the folded net of the paper's capture), their velocities interpolated linearly between
    the ends' (the corner masses' velocity reaches into their threads)."""
    s, cfg, net = _net(4)
    pos, vel = initial_state(net, cfg, s.initial)
    ti, tj = thread_topology(6)
    for p in (3, 63):
        inner = 40 + 3 * p + np.arange(3)
        f = np.arange(1, 4)[:, None] / 4
        assert np.allclose(pos[inner], pos[ti[p]] + f * (pos[tj[p]] - pos[ti[p]]), atol=1e-14)
        assert np.allclose(vel[inner], vel[ti[p]] + f * (vel[tj[p]] - vel[ti[p]]), atol=1e-14)


def test_lowest_frequency_converges_as_the_chains_refine():
    """omega_1 of the deployed net (docs/model.md §12) with 1, 2, 4, 8 segments per thread:
    381.96, 382.48, 382.72, 382.84 rad/s, each change about half the one before (first
    order in 1 / n), all within 0.3 % of each other."""
    w = np.array([lowest_natural_frequency(_net(n)[2]) for n in (1, 2, 4, 8)])
    assert w[0] == pytest.approx(381.96, abs=0.01)
    steps = np.diff(w)
    assert np.all(steps > 0)
    assert np.all((steps[1:] / steps[:-1] > 0.35) & (steps[1:] / steps[:-1] < 0.65))
    assert (w.max() - w.min()) / w[0] < 3e-3


def test_thread_segments_is_checked():
    with pytest.raises(ScenarioError, match=r"net.thread_segments = 0 .*an integer >= 1"):
        load_scenario({"name": "x", "net": {"thread_segments": 0}})
    # a chained net's interior nodes can carry an applied force; beyond them, a clear error
    load_scenario({"name": "x", "net": {"nodes_per_side": 2, "thread_segments": 2},
                   "applied_forces": [{"node": 16, "force": [1.0, 0.0, 0.0]}]})
    with pytest.raises(ScenarioError, match=r"applied_forces\[0\].node = 17 .*1..16"):
        load_scenario({"name": "x", "net": {"nodes_per_side": 2, "thread_segments": 2},
                       "applied_forces": [{"node": 17, "force": [1.0, 0.0, 0.0]}]})


def test_a_chained_net_defaults_to_the_split_damping_method():
    """A chained net that names no method gets dopri5-rkc (docs/integrators.md, "Chained
    nets"); one that names a method keeps it, and the paper's net keeps dopri5. The scenario
    written back names the method, so that it loads the same."""
    chained = load_scenario("capture", {"net.thread_segments": 2})
    assert chained.integrator.method == "dopri5-rkc"
    assert load_scenario(chained.to_dict()).integrator.method == "dopri5-rkc"
    assert load_scenario("capture", {"net.thread_segments": 2,
                                     "integrator.method": "dopri5"}).integrator.method == "dopri5"
    assert load_scenario("capture").integrator.method == "dopri5"


def test_a_pull_travels_along_a_chain_at_the_bar_wave_speed(tmp_path):
    """One slack-free Kevlar thread of 3 m as a chain of 300 segments, pulled at one end by a
    constant force: the tension front (where a node reaches half the pulled end's speed)
    travels at ``sqrt(E A / (rho A)) = sqrt(E / rho)``, 6972 m/s for the paper's Kevlar
    (measured between 1 m and 2 m from the end, within 1 %)."""
    segments, length = 300, 3.0
    s = tethernet.load_scenario({
        "name": "wave", "duration": 4.5e-4, "net": {"beta": 0.0},
        "contact": {"self_contact": False}, "output": {"interval": 1e-6},
        "integrator": {"dopri5": {"rtol": 1e-8, "atol": 1e-10}},
        "applied_forces": [{"node": 1, "force": [-10.0, 0.0, 0.0]}]})
    kevlar = s.material_table()["kevlar"]
    ti, tj, _ = chain_topology(np.array([0]), np.array([1]), 2, segments)
    h, area = length / segments, math.pi * 1e-3 ** 2
    n = segments + 1
    mass = np.zeros(n)
    np.add.at(mass, ti, kevlar.density * area * h / 2)
    np.add.at(mass, tj, kevlar.density * area * h / 2)
    # along x: end 0 at x = 0, the interior nodes 2.. in order, end 1 at x = length
    x = np.empty(n)
    x[0], x[1], x[2:] = 0.0, length, h * np.arange(1, segments)
    net = Net(nodes_per_side=1, node_count=n, thread_i=ti, thread_j=tj,
              thread_rest_length=np.full(segments, h),
              thread_stiffness=np.full(segments, kevlar.young_modulus * area / h),
              thread_mass=np.full(segments, kevlar.density * area * h), node_mass=mass,
              node_material=("kevlar",) * n, node_radius=np.full(n, 1e-3),
              deployed_position=np.zeros((n, 3)), is_net_node=np.ones(n, bool))
    pos = np.zeros((n, 3))
    pos[:, 0] = x
    r = runner.run_model(assemble(s, net=net, state=(pos, np.zeros((n, 3)))), tmp_path)
    v = -r.node_velocity[:, :, 0]
    v_end = 10.0 / (area * math.sqrt(kevlar.young_modulus * kevlar.density))  # F / impedance
    arrival = {}
    for metres in (1.0, 2.0):
        k = 2 + round(metres / h) - 1  # the interior node at that distance
        assert x[k] == pytest.approx(metres)
        i = int(np.argmax(v[:, k] > 0.5 * v_end))
        # linear interpolation between the samples around the half-speed crossing
        t0, t1, v0, v1 = r.time[i - 1], r.time[i], v[i - 1, k], v[i, k]
        arrival[metres] = t0 + (0.5 * v_end - v0) / (v1 - v0) * (t1 - t0)
    c = 1.0 / (arrival[2.0] - arrival[1.0])
    assert c == pytest.approx(math.sqrt(kevlar.young_modulus / kevlar.density), rel=0.01)
    assert r.summary["energy_balance_error"] < 1e-6


@pytest.mark.slow
def test_a_chained_net_touches_the_debris_with_its_threads(tmp_path):
    """The paper's capture with every thread a chain of two segments, through its first
    impacts (first contact at 1.70 s, run to 2 s): the threads' interior nodes (numbers above
    40) touch the cylinder as the knots do, and the energy balance closes to 1e-4."""
    r = tethernet.run("capture", {"net.thread_segments": 2, "duration": 2.0}, tmp_path)
    ev = r.contact_events
    debris = ev["body_b"] < 0
    assert np.any(debris & (ev["body_a"] <= 36)) and np.any(debris & (ev["body_a"] > 40))
    assert r.summary["energy_balance_error"] < 1e-4
