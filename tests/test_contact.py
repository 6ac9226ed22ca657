"""Contact in whole runs: detection times, energy balance, the capture's first contact and
closure, sphere-sphere impacts, friction bench, tunnelling (docs/model.md §6-8, 10-13)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import tethernet
from tethernet import calibration, runner
from tethernet.drivers import buffers
from tethernet.kernels import layout
from tethernet.kernels.refs import reference
from tethernet.kernels.steppers import drive
from tethernet.model.scenario import load_scenario
from tethernet.model.system import assemble

G = 9.81


def first_debris_onsets(r):
    """Node number -> onset (s) of its first contact with a debris body."""
    ev = r.contact_events
    first = {}
    order = np.argsort(ev["onset_s"])
    for k in order:
        a, b = int(ev["body_a"][k]), int(ev["body_b"][k])
        if b < 0 and a not in first:
            first[a] = float(ev["onset_s"][k])
    return first


# -- ground impact ----------------------------------------------------------------------------

def test_ground_impact_free_fall_onsets(ground_impact_run):
    """docs/model.md §11: nothing stretches before impact, so node i touches the ground at exactly
    t = sqrt(2 (1 - R_i) / g): corner masses at 0.4415 s, inner nodes at 0.4489 s; every
    node's first contact in the event log is there to 1e-4 s."""
    r = ground_impact_run
    radius = r.net["node_radius"]
    first = first_debris_onsets(r)
    assert sorted(first) == list(range(1, 41))
    for node, onset in first.items():
        expected = math.sqrt(2 * (1 - radius[node - 1]) / G)
        assert onset == pytest.approx(expected, abs=1e-4), node
    assert first[37] == pytest.approx(0.4415, abs=1e-4)
    assert first[8] == pytest.approx(0.4489, abs=1e-4)
    assert r.events["first_contact"] == pytest.approx(min(first.values()), abs=1e-12)
    # the free fall itself: z of node 8 at the last sample before its contact
    t = r.time
    k = np.flatnonzero(t < first[8])[-1]
    assert r.node_position[k, 7, 2] == pytest.approx(1 - 0.5 * G * t[k] ** 2, abs=1e-9)


def test_ground_impact_energy_balance_frictionless(ground_impact_frictionless_run):
    """docs/model.md §5/10: under gravity the work of gravity balances kinetic + elastic +
    dissipated
    energy through 144 impacts (Hunt-Crossley, no friction), to 2e-4 of the energy scale."""
    r = ground_impact_frictionless_run
    assert r.status == "complete"
    assert r.summary["contact_count"] > 40
    assert r.summary["energy_balance_error"] < 2e-4


def test_ground_impact_energy_balance_bristle(ground_impact_run):
    """docs/model.md §8/10: with the damped bristle the energy balance must close as well (< 1e-3).

    BUG (reported): it is 2.3e-2. The slip reset s = smax v_t/|v_t| (kernels/memory.py)
    grows the bristle with F_n during a sliding impact at no cost, and the bristle's elastic
    energy 1/2 k_b s^2 is counted (rhs.debris_forces) only while sticking: when the corner
    masses' 2 m/s impacts (t = 0.8554 s) go from slipping to sticking, about 0.1 J per corner
    mass appears, and the stored bristle throws the node back (v_t from +0.096 to -0.454 m/s
    in 0.2 ms)."""
    r = ground_impact_run
    assert r.status == "complete"
    assert r.summary["energy_balance_error"] < 1e-3


# -- capture ----------------------------------------------------------------------------------

def test_capture_first_contact(capture_short_run):
    """docs/model.md §12/13: Hunt-Crossley without friction: first contact about 1.8 s (within 0.05
    s), made by nodes 15, 16, 21, 22 at once (same onset to 1e-6 s) on the top face."""
    r = capture_short_run
    first = r.events["first_contact"]
    assert first == pytest.approx(1.8, abs=0.05)
    ev = r.contact_events
    order = np.argsort(ev["onset_s"])[:4]
    assert sorted(ev["body_a"][order].tolist()) == [15, 16, 21, 22]
    assert np.all(ev["body_b"][order] == -1)  # face 1: top
    assert np.ptp(ev["onset_s"][order]) < 1e-6
    assert ev["onset_s"][order].min() == pytest.approx(first, abs=1e-12)
    # the four hit at the same speed, and the next contact starts clearly later
    assert np.ptp(ev["v0"][order]) < 1e-4 * ev["v0"][order].mean()
    assert ev["onset_s"][np.argsort(ev["onset_s"])[4]] > first + 1e-3


def test_capture_symmetric_until_2s(capture_short_run, symmetry):
    """docs/model.md §11: the capture starts symmetric (cylinder axis through the net's centre) and
    stays so through its first impacts, up to amplified rounding (< 1e-4 m by 2.0 s; the
    motion is chaotic: a 1e-12 m perturbation grows to 2e-5 m by 2.0 s)."""
    r = capture_short_run
    for op, e in symmetry["mirror_error"](r.node_position, 6).items():
        assert e.max() < 1e-4, (op, e.max())


@pytest.mark.parametrize("fixture", ["capture_short_run", "capture_short_bristle_run"])
def test_capture_energy_balance(fixture, request):
    """docs/model.md §10: the capture's energy balance (kinetic + thread and contact elastic +
    dissipated = initial) closes to 2e-4 over 2.0 s, with and without friction (measured
    2e-5 to 3e-5 without, 8e-5 to 9e-5 with the damped bristle)."""
    r = request.getfixturevalue(fixture)
    assert r.status == "complete"
    assert r.summary["contact_count"] >= 8
    assert r.summary["energy_balance_error"] < 2e-4


def test_capture_friction_respects_coulomb(capture_short_bristle_run):
    """docs/model.md §8: |F_t| <= mu F_n at every sample of the capture, with equality while
    slipping."""
    r = capture_short_bristle_run
    state = r.friction_state
    ft = np.linalg.norm(r.friction_force, axis=2)
    lim = r.friction_limit
    touching = state >= 0
    assert touching.any()
    assert np.all(ft[touching] <= lim[touching] * (1 + 1e-9))
    slip = state == 1
    if slip.any():
        np.testing.assert_allclose(ft[slip], lim[slip], rtol=1e-9)


@pytest.mark.slow
def test_full_capture_closure(capture_full_run, capture_short_run):
    """docs/model.md §12/13: the full 8 s capture (Hunt-Crossley, no friction) closes: all four
    corner masses within Rcyl/2 of the axis at about 4.7 s (here between 4.5 and 5.0 s); the first
    contact is the same as in the shortened run; the corner masses hit each other near 5 s;
    the energy balance still closes (< 2e-4)."""
    r = capture_full_run
    ev = r.events
    assert r.status == "complete"
    assert ev["first_contact"] == pytest.approx(capture_short_run.events["first_contact"],
                                                abs=1e-9)
    assert ev["closure"] is not None and 4.5 < ev["closure"] < 5.0
    if ev["reopen"] is not None:
        assert ev["reopen"] > ev["closure"]
    log = r.contact_events
    cm = (log["body_a"] >= 37) & (log["body_b"] >= 37)
    assert cm.any() and 4.5 < log["onset_s"][cm].min() < 5.5
    # closure really is what the positions say: corner masses within Rcyl/2 = 0.5 of the axis
    k = np.argmin(np.abs(r.time - ev["closure"]) + (r.time < ev["closure"]) * 1e9)
    radial = np.linalg.norm(r.node_position[k, 36:40, :2], axis=1)
    assert np.all(radial < 0.5 + 0.05)
    assert r.summary["energy_balance_error"] < 2e-4


# -- sphere-sphere ------------------------------------------------------------------------------

@pytest.mark.parametrize("speed", [0.5, 3.0])
def test_sphere_sphere_bench_restitution(speed):
    """docs/model.md §6-7 (Eqs. 7-9, 14-15): two equal net nodes in a head-on impact: the 1-DOF
    restitution law holds with the reduced mass (it does not depend on m), Kevlar-Kevlar
    alpha_c = 0.05, to 1e-3; approach speed = the bench's speed."""
    from scipy.optimize import brentq

    r = calibration.impact("hunt_crossley", speed, against="sphere")
    v0 = r["v0_m_s"]
    assert v0 == pytest.approx(speed, rel=1e-4)
    a = 1.5 * 0.05 * v0  # HC: lambda v0 / kbar = 3/2 alpha_c v0
    e = brentq(lambda e: math.log((1 + a) / (1 - e * a)) - (1 + e) * a, 0.0, 1.0, xtol=1e-15)
    assert r["restitution"] == pytest.approx(e, abs=1e-3)


def test_sphere_sphere_oblique_impact_conserves_momentum(tmp_path):
    """docs/model.md §6 (Eqs. 7-9): an oblique impact of a net node and a corner mass (Kevlar
    against aluminium, different masses and radii): total linear momentum conserved (to 1e-12), and
    the impulse acts along the line of centres at contact (no tangential impulse: self-contact
    is frictionless)."""
    s0 = load_scenario("capture")
    from tethernet.model.net import build_net

    net = build_net(s0.net, s0.material_table())
    m = [net.node_mass[7], net.node_mass[36]]
    rad = [net.node_radius[7], net.node_radius[36]]
    bodies = calibration.point_bodies(m, rad, ["kevlar", "aluminium"], [True, False])
    s = load_scenario({"name": "oblique", "duration": 0.06, "net": {"beta": 0.0},
                       "contact": {"friction": "none", "self_contact": True},
                       "output": {"interval": 1e-4}})
    pos = np.array([[0.0, 0.0, 0.0], [0.1, 0.02, 0.004]])
    vel = np.array([[0.3, 0.1, 0.0], [-2.0, -0.2, 0.1]])
    r = runner.run_model(assemble(s, net=bodies, state=(pos, vel)), tmp_path)
    ev = r.contact_events
    assert len(ev["onset_s"]) == 1 and (ev["body_a"][0], ev["body_b"][0]) == (1, 2)
    assert np.isfinite(ev["end_s"][0])
    p = r.momentum
    assert np.max(np.abs(p - p[0])) < 1e-12 * np.abs(p[0]).max() + 1e-15
    assert r.summary["momentum_drift"] < 1e-12
    # the impulse on body 1 lies along the line of centres, which turns a little during the
    # impact (the bodies slide past each other): within the angle it sweeps
    t = r.time
    on, end = ev["onset_s"][0], ev["end_s"][0]
    before = np.flatnonzero(t < on)[-1]
    after = np.flatnonzero(t > end)[0]
    impulse = m[0] * (r.node_velocity[after, 0] - r.node_velocity[before, 0])

    def centres(k, at):
        return (r.node_position[k, 1] - r.node_position[k, 0]
                + (at - t[k]) * (r.node_velocity[k, 1] - r.node_velocity[k, 0]))

    u = centres(before, on) / np.linalg.norm(centres(before, on))
    u_end = centres(after, end) / np.linalg.norm(centres(after, end))
    swept = np.linalg.norm(u_end - u)
    assert swept < 0.01
    assert np.linalg.norm(impulse) > 1e-3
    assert np.linalg.norm(np.cross(impulse, u)) < swept * np.linalg.norm(impulse)
    assert impulse @ u < 0  # body 1 is pushed away from body 2


# -- friction bench --------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def drag_result():
    return calibration.drag("bristle", 0.05)


def test_drag_breakaway_at_mu_s(drag_result):
    """docs/model.md §11 friction check: a node resting on the ground pulled by a force rising at
    0.05 N/s sticks until the pull reaches mu_s F_n (within 1 %)."""
    d = drag_result
    assert d["normal_force_N"] == pytest.approx(9.0478e-3 * G, rel=1e-4)
    assert d["mu_s_Fn"] == pytest.approx(0.19 * d["normal_force_N"], rel=1e-12)
    assert d["breakaway_force_N"] == pytest.approx(d["mu_s_Fn"], rel=1e-2)


def test_drag_sliding_at_mu_k(drag_result):
    """docs/model.md §8/11: then it slides with |F_t| = mu_k F_n exactly (mu_k = mu_s / 1.25)."""
    d = drag_result
    assert d["mu_k_Fn"] == pytest.approx(d["mu_s_Fn"] / 1.25, rel=1e-12)
    assert d["sliding_force_N"] == pytest.approx(d["mu_k_Fn"], rel=1e-5)


def test_drag_coulomb_bound(drag_result):
    """docs/model.md §8: |F_t| <= mu F_n at every sample of the drag (ratio <= 1 + 1e-9)."""
    assert drag_result["max_friction_ratio"] <= 1 + 1e-9
    assert drag_result["max_friction_ratio"] > 0.99  # it did reach the bound


def _pressed_node(press_n: float, lift_speed: float = 0.0):
    """The drag bench's node resting on the ground, pressed down by ``press_n`` (N) on top of
    its weight, started at its rest depth and moving up at ``lift_speed``; returns the
    compiled stepper's model, memory, work and stepper after ``start``."""
    m, r, mat, is_net = calibration._paper_body("inner-node")
    data = {
        "name": "pressed-node", "duration": 0.01, "net": {"beta": 0.0},
        "environment": {"gravity": [0.0, 0.0, -G]},
        "applied_forces": [{"node": 1, "force": [0.0, 0.0, -press_n]}],
        "debris": [{"type": "ground", "center": [0.0, 0.0, 0.0], "axis": [0.0, 0.0, 1.0],
                    "material": "aluminium"}],
        "contact": {"normal": "hunt_crossley", "friction": "bristle", "self_contact": False},
    }
    bodies = calibration.point_bodies([m], [r], [mat], [is_net])
    kbar = assemble(load_scenario(data), net=bodies,
                    state=(np.array([[0.0, 0.0, r]]), np.zeros((1, 3)))).system.slot_kbar[0, 0]
    depth = ((press_n + m * G) / kbar) ** (1.0 / 1.5)  # Hertz rest depth under the load
    model = assemble(load_scenario(data), net=bodies,
                     state=(np.array([[0.0, 0.0, r - depth]]), np.array([[0.0, 0.0, lift_speed]])),
                     allow_initial_contact=True)
    mem, work = buffers.new_memory_and_work(model)
    st = buffers.new_stepper(model)
    y = model.y0.copy()
    _integrate_to(0.0, model, y, mem, work, st, buffers.new_samples(model, 2), begin=True)
    return model, y, mem, work, st


def _integrate_to(target, model, y, mem, work, st, smp, begin=False):
    """Step the dopri5 stepper to ``target`` (one stop, no sample); ``begin``: start it
    first (rates, contacts and first step at ``y``)."""
    status = drive.advance(begin, np.array([target]), np.array([False]),
                           np.zeros(1, dtype=np.int64), y,
                           *map(reference, (model.system, mem, work, st, smp)),
                           *buffers.model_switches(model), None)
    assert status == layout.DONE


@pytest.mark.parametrize("press_n", [0.0, 50.0])
def test_bristle_tolerance_follows_the_contact_load(press_n):
    """docs/model.md §10: the bristle deflection's tolerance is on its own scale, ``bristle_rtol``
    of
    ``mu_s F_n / k_b`` (the deflection at which the contact slips), and at least
    ``bristle_atol``: the bench's resting node keeps the floor (1e-13 m), a node pressed by
    50 N gets 1e-4 * 0.19 * 50 N / 1.05e8 N/m ~ 9e-12 m."""
    model, y, mem, work, st = _pressed_node(press_n)
    smp = buffers.new_samples(model, 2)
    _integrate_to(2e-3, model, y, mem, work, st, smp)
    n = model.node_count
    bristle = slice(6 * n, 6 * n + 3)
    fn = work.slot_fn[0]
    assert mem.slot_active[0] == 1 and fn > 0.9 * (press_n + G * model.system.node_mass[0])
    s = model.scenario.integrator
    expected = max(s.bristle_atol, s.bristle_rtol * 0.19 * fn / 1.05e8)
    assert np.all(st.atol[bristle] == expected)
    if press_n > 0:
        assert expected == pytest.approx(1e-4 * 0.19 * fn / 1.05e8, rel=1e-12)
        assert expected > 50 * s.bristle_atol
    else:
        assert expected == s.bristle_atol
    # every other component keeps its tolerance
    assert np.all(st.atol[:6 * n] == s.atol)


def test_bristle_tolerance_returns_to_the_floor_when_the_contact_ends():
    """A pressed node that leaves the ground: its bristle's tolerance goes back to
    ``bristle_atol`` with the contact. (At 2 m/s it leaves within 10 us; 0.1 ms later it is
    0.17 mm up, before the 50 N press brings it back at about 0.7 ms.)"""
    model, y, mem, work, st = _pressed_node(50.0, lift_speed=2.0)
    n = model.node_count
    assert st.atol[6 * n] > 50 * model.scenario.integrator.bristle_atol
    smp = buffers.new_samples(model, 2)
    _integrate_to(1e-4, model, y, mem, work, st, smp)
    assert mem.slot_active[0] == 0 and y[2] > model.system.node_radius[0]
    assert np.all(st.atol[6 * n: 6 * n + 3] == model.scenario.integrator.bristle_atol)


# -- tunnelling ----------------------------------------------------------------------------------

def test_tunnelling_is_reported_and_keeps_results(tmp_path):
    """docs/model.md §6: a penetration deeper than R_i (here: net contacts 1e6 times too soft in the
    ground impact) is reported (time, node, depth) and ends the run as a failed integration;
    the results so far are kept in a file marked 'failed'."""
    over = {"contact.net_stiffness_factor": 1e-6, "duration": 0.6}
    with pytest.raises(runner.IntegrationError) as info:
        tethernet.run("ground-impact", over, out=tmp_path)
    msg = str(info.value)
    assert "tunnelling" in msg and "node" in msg and " t = " in msg
    r = tethernet.load(tmp_path / "results.h5")
    assert r.status == "failed"
    assert "tunnelling" in r.message
    assert 0.44 < r.time[-1] < 0.6
    assert len(r.time) > 80 and r.node_position.shape[0] == len(r.time)
    assert r.summary["simulated_time_s"] == pytest.approx(float(msg.split(" t = ")[1].split()[0]),
                                                          rel=1e-6)


def test_tunnelling_warn_mode_completes(tmp_path):
    """docs/model.md §6: with contact.tunnelling = "warn" the fault is reported (in the file's
    message) but the run goes on to the end."""
    over = {"contact.net_stiffness_factor": 1e-6, "duration": 0.6,
            "contact.tunnelling": "warn"}
    r = tethernet.run("ground-impact", over, out=tmp_path)
    assert r.status == "complete"
    assert "tunnelling" in r.message
    assert r.time[-1] == pytest.approx(0.6)


def test_fast_point_body_does_not_jump_through_thin_cylinder(tmp_path):
    """docs/model.md §10 (stepping over thin bodies): a node in free flight at 300 m/s towards a
    thin cylinder (0.5 mm high disc) must not skip it: the step limit makes the contact seen (the
    node either bounces or is reported as tunnelling, never silently passes)."""
    s0 = load_scenario("capture")
    from tethernet.model.net import build_net

    net = build_net(s0.net, s0.material_table())
    bodies = calibration.point_bodies([net.node_mass[7]], [net.node_radius[7]], ["kevlar"],
                                      [True])
    s = load_scenario({"name": "thin", "duration": 0.01, "net": {"beta": 0.0},
                       "contact": {"friction": "none", "self_contact": False,
                                   "tunnelling": "warn"},
                       "debris": [{"type": "cylinder", "center": [0.0, 0.0, 0.0],
                                   "radius": 1.0, "height": 5e-4}],
                       "output": {"interval": 1e-3}})
    state = (np.array([[0.0, 0.0, 1.0]]), np.array([[0.0, 0.0, -300.0]]))
    r = runner.run_model(assemble(s, net=bodies, state=state), tmp_path)
    ev = r.contact_events
    assert len(ev["onset_s"]) >= 1
    assert ev["onset_s"][0] == pytest.approx((1.0 - 2.5e-4 - net.node_radius[7]) / 300.0,
                                             abs=1e-6)
