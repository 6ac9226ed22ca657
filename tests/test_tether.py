"""The chaser and its tether (docs/model.md §14.7): the chain's numbering and masses, the
laws of a tethered net in free flight (momentum kept with the winch reeling, the thrust's
impulse, the work-energy balance) and the towing of a captured free body."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

import tethernet
from tethernet import runner
from tethernet.model.net import build_net
from tethernet.model.scenario import ScenarioError, load_scenario
from tethernet.model.system import assemble

KEVLAR_2MM = 1440.0 * math.pi * 0.002 ** 2  # kg/m


def _tethered(tether: dict, chaser: dict | None = None, base: str = "deployment", **extra):
    data = load_scenario(base).to_dict()
    data.update({"tether": {"enabled": True, **tether}, **extra})
    if chaser is not None:
        data["chaser"] = chaser
    return tethernet.load_scenario(data)


@pytest.mark.parametrize("attach", ["center", "bridle"])
def test_tether_numbering_and_masses(attach):
    """8 m of 2 mm Kevlar in 4 segments (2 m, 0.0362 kg each) from a 500 kg chaser: the tether
    nodes 41, 42, 43 from the chaser's end (each one segment's mass), then the bridle's apex
    (half a segment and half of its four 3 m threads), then the chaser (500 kg and half a
    segment); threads 65.. from the chaser's end, the first segment being the winch line from
    the chaser (node 44 or 45) to node 41; the tether holds node 15, or the corner masses by the
    bridle; the total mass is the net's, the chaser's and the tether's."""
    s = _tethered({"length": 8.0, "segments": 4, "attach": attach}, {"mass": 500.0})
    model = assemble(s)
    sys = model.system
    net = build_net(s.net, s.material_table())
    seg = 2.0 * KEVLAR_2MM
    bridle = attach == "bridle"
    chaser = 43 + bridle
    assert sys.node_count == 44 + bridle
    assert list(sys.line_node) == [chaser, 40] and sys.line_length[0] == pytest.approx(2.0)
    assert np.allclose(sys.node_mass[40:43], seg, rtol=1e-12)
    assert sys.node_mass[chaser] == pytest.approx(500.0 + seg / 2, rel=1e-12)
    ends = list(zip(sys.thread_i[64:].tolist(), sys.thread_j[64:].tolist()))
    if bridle:
        assert ends == [(40, 41), (41, 42), (42, 43)] + [(43, k) for k in range(36, 40)]
        assert sys.node_mass[43] == pytest.approx(seg / 2 + 4 * 3.0 * KEVLAR_2MM / 2)
        assert np.allclose(sys.node_mass[36:40] - net.node_mass[36:40], 3.0 * KEVLAR_2MM / 2)
    else:
        assert ends == [(40, 41), (41, 42), (42, 14)]
        assert sys.node_mass[14] - net.node_mass[14] == pytest.approx(seg / 2, rel=1e-12)
        assert sys.node_radius[14] > net.node_radius[14]  # its sphere grows with its mass
    tether_mass = 8.0 * KEVLAR_2MM + (4 * 3.0 * KEVLAR_2MM if bridle else 0.0)
    assert sys.node_mass.sum() == pytest.approx(net.node_mass.sum() + 500.0 + tether_mass,
                                                rel=1e-13)


def test_a_long_winch_line_takes_its_own_length_and_mass():
    """``winch_length = 5`` on the 8 m tether in 4 segments: the winch line 5 m long (natural
    length and mass ``5 rho A``, half of it on the chaser), the other three segments 1 m
    each; the first tether node 5/8 of the way from the chaser to node 15, the next ones 1 m
    further each, all on the straight line; the total mass unchanged; unset, every segment is
    ``l / n`` (the test above)."""
    s = _tethered({"length": 8.0, "segments": 4, "winch_length": 5.0}, {"mass": 500.0})
    model = assemble(s)
    sys = model.system
    pos = _positions(model)[0]
    assert sys.line_length[0] == 5.0 and np.allclose(sys.thread_rest_length[64:], 1.0)
    assert sys.node_mass[40] == pytest.approx(3.0 * KEVLAR_2MM, rel=1e-12)
    assert sys.node_mass[43] == pytest.approx(500.0 + 2.5 * KEVLAR_2MM, rel=1e-12)
    chaser, end = pos[43], pos[14]
    f = (np.array([5.0, 6.0, 7.0]) / 8.0)[:, None]
    assert np.allclose(pos[40:43], chaser + f * (end - chaser), rtol=0.0, atol=1e-12)
    net = build_net(s.net, s.material_table())
    assert sys.node_mass.sum() == pytest.approx(net.node_mass.sum() + 500.0 + 8.0 * KEVLAR_2MM,
                                                rel=1e-13)


def test_a_long_winch_line_reels_in_many_segments_keeping_the_momentum(tmp_path):
    """The tethered deployment on a 12 m tether whose winch line holds 9 m (the three other
    segments 1 m), the winch reeling in at 3 m/s from 0.5 s: its natural length is ``9 - 3 (t
    - 0.5)`` to rounding, 6 m reeled in by 2.5 s (six of the other segments' lengths), and
    the net is drawn to within that of the chaser; all forces internal, the momentum stays
    to 1e-13 of ``sum m |v|``, and the winch's work closes the energy balance to 1e-4."""
    s = _tethered({"length": 12.0, "segments": 4, "attach": "bridle", "winch_length": 9.0,
                   "winch_rate": 3.0, "winch_delay": 0.5}, {"mass": 50.0},
                  output={"interval": 0.01})
    r = runner.run_model(assemble(s), tmp_path)
    t, length, natural = r.time, r.line_state[:, -1, 0], r.line_state[:, -1, 1]
    reeling = t >= 0.5
    assert np.max(np.abs(natural[reeling] - (9.0 - 3.0 * (t[reeling] - 0.5)))) < 1e-12
    assert natural[-1] == pytest.approx(3.0, abs=1e-12) and np.all(natural[~reeling] == 9.0)
    assert length[-1] < natural[-1] + 0.01  # drawn in with it, taut at most by a centimetre
    assert r.summary["momentum_drift"] < 1e-13
    assert r.summary["energy_balance_error"] < 1e-4


def test_tether_input_is_checked():
    with pytest.raises(ScenarioError, match="chaser is not allowed without tether.enabled"):
        load_scenario({"name": "x", "chaser": {"mass": 100.0}})
    with pytest.raises(ScenarioError, match=r"tether.winch_lock_length = 3.0 .*less than the "
                                            r"winch segment's natural length, 2 m"):
        load_scenario({"name": "x", "tether": {"enabled": True, "length": 20.0,
                                               "winch_rate": 1.0, "winch_lock_length": 3.0}})
    for winch, segments, expected in (
            (20.0, 10, "tether.length = 20.0: expected less than tether.length"),
            (25.0, 10, "tether.length = 20.0: expected less than tether.length"),
            (5.0, 1, "tether.segments = 1: expected tether.segments >= 2")):
        with pytest.raises(ScenarioError, match=re.escape(
                f"tether.winch_length = {winch!r} is not allowed with {expected}")):
            load_scenario({"name": "x", "tether": {"enabled": True, "length": 20.0,
                                                   "segments": segments,
                                                   "winch_length": winch}})
    with pytest.raises(ScenarioError, match=r"tether.winch_length = -1.0 is not allowed: "
                                            r"expected a number > 0"):
        load_scenario({"name": "x", "tether": {"enabled": True, "winch_length": -1.0}})
    with pytest.raises(ScenarioError, match=r"tether.winch_lock_length = 6.0 .*less than the "
                                            r"winch segment's natural length, 5 m "
                                            r"\(tether.winch_length\)"):
        load_scenario({"name": "x", "tether": {"enabled": True, "length": 20.0,
                                               "winch_length": 5.0, "winch_rate": 1.0,
                                               "winch_lock_length": 6.0}})
    with pytest.raises(ScenarioError, match=r"winch_trigger = 'closing_locked' .*closing"):
        load_scenario({"name": "x", "tether": {"enabled": True,
                                               "winch_trigger": "closing_locked"}})
    with pytest.raises(ScenarioError, match=r"tether.winch_lock_length = 3.0 .*tension.: "
                                            r"expected less than the winch segment"):
        load_scenario({"name": "x", "tether": {
            "enabled": True, "length": 20.0, "winch_lock_length": 3.0,
            "winch_actuator": {"time_constant": 0.1, "control": "tension"}}})
    with pytest.raises(ScenarioError, match=r"chaser.thrust\[0\].force = \[1.0, 2.0, 0.0\] "
                                            r"is not allowed with frame = 'tether'"):
        load_scenario({"name": "x", "tether": {"enabled": True},
                       "chaser": {"thrust": [{"force": [1.0, 2.0, 0.0], "frame": "tether"}]}})
    with pytest.raises(ScenarioError, match=r"chaser.thrust\[0\].end"):
        load_scenario({"name": "x", "tether": {"enabled": True},
                       "chaser": {"thrust": [{"force": [1, 0, 0], "start": 2.0, "end": 1.0}]}})
    with pytest.raises(ScenarioError, match=r"chaser.thrust is not allowed with chaser.motion "
                                            r"= 'prescribed'"):
        load_scenario({"name": "x", "tether": {"enabled": True},
                       "chaser": {"motion": "prescribed", "thrust": [{"force": [1, 0, 0]}]}})
    with pytest.raises(ScenarioError, match=r"chaser.motion.*'free', 'prescribed'"):
        load_scenario({"name": "x", "tether": {"enabled": True}, "chaser": {"motion": "held"}})


def test_a_tethered_net_keeps_its_momentum_while_the_winch_reels(tmp_path):
    """The paper's deployment on an 8 m tether in 4 segments from a 50 kg chaser on a bridle,
    the winch reeling in 0.5 m/s from 1 s: the tether snaps taut and pulls net and chaser
    together, every force internal, so the momentum of all the nodes stays (1e-13 of
    ``sum m |v|``); the winch's work closes the energy balance to 1e-4."""
    s = _tethered({"length": 8.0, "segments": 4, "attach": "bridle", "winch_rate": 0.5,
                   "winch_delay": 1.0}, {"mass": 50.0}, output={"interval": 0.01})
    r = runner.run_model(assemble(s), tmp_path)
    p = r.momentum
    assert r.summary["momentum_drift"] < 1e-13
    assert np.max(np.abs(p - p[0])) < 1e-13 * 4 * 0.5 * math.sqrt(6.0)
    tension = r.thread_tension[:, 64:]
    assert tension.max() > 0.0 and r.line_state[:, -1, 2].max() > 0.0  # taut, both parts
    assert r.line_state[-1, -1, 1] < 2.0  # reeled in
    assert r.summary["energy_balance_error"] < 1e-4


def test_a_tension_controlled_winch_takes_in_the_slack_tether(tmp_path):
    """The tethered deployment with the chaser's winch under tension control (2 N, a gain of
    0.5 m/s per N, a time constant of 0.05 s): while the tether is slack the winch reels in at
    ``gain T_c`` = 1 m/s (after its first-order rise: 0.9975 m/s at 0.3 s, ``1 - exp(-6)``),
    pays out while the tension it meets is above 2 N, and stops at its lock length (a tenth
    of the 2 m segment). All forces internal: the momentum stays to 1e-13; the winch's work,
    external, closes the energy balance to 1e-4."""
    s = _tethered({"length": 8.0, "segments": 4, "attach": "bridle",
                   "winch_actuator": {"time_constant": 0.05, "control": "tension",
                                      "tension": 2.0, "gain": 0.5}},
                  {"mass": 50.0}, output={"interval": 0.01})
    r = runner.run_model(assemble(s), tmp_path)
    t, natural, tension = r.time, r.line_state[:, -1, 1], r.line_state[:, -1, 2]
    speed = np.gradient(natural, t)
    slack = (t > 0.3) & (t < 1.0)
    assert np.all(tension[slack] == 0.0)
    assert np.all(np.abs(speed[slack] + 1.0) < 1e-2)
    assert speed[(t > 0.4) & (t < 0.5)] == pytest.approx(-1.0, abs=1e-3)
    assert np.any((tension > 2.0) & (speed > 0.0))  # paid out against the load
    assert natural[-1] == pytest.approx(0.2, abs=1e-4) and natural.min() >= 0.2 - 1e-4
    assert r.summary["momentum_drift"] < 1e-13
    assert r.summary["energy_balance_error"] < 1e-4


def test_the_chasers_thrust_is_the_systems_impulse(tmp_path):
    """The same tethered net with the chaser thrusting (0.2, 0, 3) N from 0.5 s to 2 s: the
    momentum of all the nodes changes by the thrust's impulse, ``F (2 - 0.5)``, to 1e-12 of
    it, and not before 0.5 s; the thrust's work closes the energy balance as well."""
    force = np.array([0.2, 0.0, 3.0])
    s = _tethered({"length": 8.0, "segments": 4, "attach": "bridle"},
                  {"mass": 50.0, "thrust": [{"force": force.tolist(), "start": 0.5,
                                             "end": 2.0}]}, output={"interval": 0.01})
    r = runner.run_model(assemble(s), tmp_path)
    p = r.momentum
    before = r.time <= 0.5
    assert np.max(np.abs(p[before] - p[0])) < 1e-12
    assert np.max(np.abs(p[-1] - p[0] - force * 1.5)) < 1e-12 * np.linalg.norm(force * 1.5)
    assert r.summary["momentum_drift"] is None  # an external force acts
    assert r.summary["energy_balance_error"] < 1e-4


def test_thrust_in_the_chasers_own_frame(tmp_path):
    """Thrust along the tether (``frame = "tether"``): on the symmetric tethered deployment, whose
    tether hangs straight along +Z, 3 N along the tether from 0.5 s to 2 s is 3 N along +Z (the
    momenta of the two runs within 1e-9 of the impulse); with the chaser 4 m off the axis the
    momentum grows by the integral of 3 N along the tether's first segment (the trapezoidal
    rule over the samples, to 1e-3); given as an acceleration (``acceleration = true``), the
    impulse is the chaser node's mass times it, to 1e-12."""
    def run(thrust, position=None, name="run"):
        chaser = {"mass": 50.0, "thrust": [{"start": 0.5, "end": 2.0, **thrust}]}
        if position is not None:
            chaser["position"] = position
        s = _tethered({"length": 8.0, "segments": 4, "attach": "bridle"}, chaser,
                      output={"interval": 0.01})
        model = assemble(s)
        return model, runner.run_model(model, tmp_path / name)

    _, along = run({"force": [3.0, 0.0, 0.0], "frame": "tether"}, name="along")
    _, world = run({"force": [0.0, 0.0, 3.0]}, name="world")
    assert np.max(np.abs(along.momentum - world.momentum)) < 1e-9 * 4.5
    model, tilted = run({"force": [3.0, 0.0, 0.0], "frame": "tether"}, [4.0, 0.0, 5.0], "tilted")
    chaser, first = model.system.force_node[0], model.system.force_from[0]
    x = tilted.node_position
    u = x[:, chaser] - x[:, first]
    u /= np.linalg.norm(u, axis=1)[:, None]
    on = (tilted.time >= 0.5) & (tilted.time <= 2.0)
    impulse = np.trapezoid(3.0 * u[on], tilted.time[on], axis=0)
    assert abs(u[on][0, 0]) > 0.3  # tilted
    p = tilted.momentum
    assert np.allclose(p[on][-1] - p[on][0], impulse, atol=1e-3 * 4.5)
    model, pushed = run({"force": [0.0, 0.0, 0.2], "acceleration": True}, name="accel")
    mass = model.net.node_mass[model.system.force_node[0]]
    assert mass > 50.0  # the chaser's own mass and its share of the tether
    assert pushed.momentum[-1, 2] - pushed.momentum[0, 2] == pytest.approx(mass * 0.2 * 1.5,
                                                                          rel=1e-12)



@pytest.mark.parametrize("method", ["dopri5", "dopri5-rkc", "semi-implicit"])
def test_a_chaser_holding_station_stays_put_and_takes_the_tethers_pull(tmp_path, method):
    """The tethered deployment of the momentum test above with the chaser prescribed at rest
    (``chaser.motion = "prescribed"``, holding station) 4 m off the net's axis: the winch
    reels in from 1 s, the tether snaps taut and pulls the net back, and the chaser does not
    move by a bit, by every method. The force that holds it is the only external force, and
    it acts at the chaser: the angular momentum of all the nodes about the chaser stays, to
    1e-9 of ``sum m |r x v|`` (a quadratic invariant, which Runge-Kutta steps keep to their
    truncation error: 5e-12 here with dopri5), while the momentum changes (the net stopped
    and pulled back); acting on a point at rest, the force does no work, and the energy
    balance closes as with a free chaser (1e-4; the semi-implicit method, without error
    control, to its step's 1e-2)."""
    s = _tethered({"length": 8.0, "segments": 4, "attach": "bridle", "winch_rate": 0.5,
                   "winch_delay": 1.0}, {"mass": 50.0, "motion": "prescribed",
                                         "position": [4.0, 0.0, 5.0]},
                  output={"interval": 0.01}, integrator={"method": method})
    model = assemble(s)
    r = runner.run_model(model, tmp_path)
    chaser = model.system.line_node[0]
    x, v, m = r.node_position, r.node_velocity, model.net.node_mass
    assert np.array_equal(x[:, chaser], np.broadcast_to(x[0, chaser], x[:, chaser].shape))
    assert not np.any(v[:, chaser])
    assert r.line_state[:, 0, 2].max() > 10.0  # taut, pulling on the chaser
    arm = np.cross(x - x[0, chaser], v) * m[None, :, None]
    h = arm.sum(axis=1)
    scale = np.linalg.norm(arm, axis=2).sum(axis=1).max()
    assert np.linalg.norm(h[0]) > 0.1 * scale
    assert np.max(np.linalg.norm(h - h[0], axis=1)) < 1e-9 * scale
    assert np.abs(r.momentum - r.momentum[0]).max() > 0.5  # kg m/s
    assert r.summary["momentum_drift"] is None  # an external force acts
    assert r.summary["energy_balance_error"] < (1e-2 if method == "semi-implicit" else 1e-4)


@pytest.mark.parametrize("method", ["dopri5", "dopri5-rkc", "semi-implicit"])
def test_a_prescribed_chaser_flies_its_path_and_tows(tmp_path, method):
    """The chaser prescribed at 1.5 m/s along +Z, away from the deploying net: it flies
    ``x0 + v t`` (to 1e-9 m) at exactly its velocity while the tether snaps taut and tows the
    net after it (the net's momentum along +Z, -4.24 kg m/s, is taken to about 0); the power of
    the force that holds it on its path, ``-F . v``, is booked as external work, and the energy
    balance closes (1e-4; the semi-implicit method's 1e-2)."""
    velocity = np.array([0.0, 0.0, 1.5])
    s = _tethered({"length": 8.0, "segments": 4, "attach": "bridle"},
                  {"mass": 50.0, "motion": "prescribed", "velocity": velocity.tolist()},
                  output={"interval": 0.01}, integrator={"method": method})
    model = assemble(s)
    r = runner.run_model(model, tmp_path)
    chaser = model.system.line_node[0]
    x, v = r.node_position[:, chaser], r.node_velocity[:, chaser]
    assert np.array_equal(v, np.broadcast_to(velocity, v.shape))
    assert np.max(np.abs(x - (x[0] + r.time[:, None] * velocity))) < 1e-9
    assert r.line_state[:, 0, 2].max() > 10.0  # the tether taut: towing
    net = r.momentum[:, 2] - model.net.node_mass[chaser] * velocity[2]  # less the chaser's
    assert net[0] < -4.0 and net[-1] - net[0] > 3.5  # stopped and towed after the chaser
    assert r.summary["energy_balance_error"] < (1e-2 if method == "semi-implicit" else 1e-4)


@pytest.mark.slow
def test_a_tumbling_capture_carries_the_tether_round_and_keeps_the_angular_momentum(
        tmp_path, system_angular_momentum):
    """``capture-tow`` without thrust and without friction, its free shell tumbling at 1 rad/s
    about X, across the tether: the net captures the shell and the drawstring closes it, and
    the tumbling shell carries net, bridle and tether round its centre (the bridle's apex more
    than 90 deg about X by 10 s, where it was straight above). Nothing external acts, and
    without friction every contact force passes through the node's centre and the contact
    point, so the angular momentum of the whole system (every node, the tether's and the
    chaser too, and the shell) about its centre of mass stays, to 1e-12 of its value, and the
    momentum to rounding. (With friction the nodes, points without rotation, do not take the
    friction's moment about their centres, and it moves by 4e-5 of its value.)"""
    r = tethernet.run("capture-tow", {"duration": 10.0, "chaser.thrust": [],
                                      "contact.friction": "none", "output.interval": 0.05,
                                      "debris.0.angular_velocity": [1.0, 0.0, 0.0]},
                      out=tmp_path)
    h, _ = system_angular_momentum(r, assemble(r.scenario))
    assert h[0, 0] > 100.0  # the shell's tumble, kg m^2/s
    assert np.max(np.linalg.norm(h - h[0], axis=1)) < 1e-12 * np.linalg.norm(h[0])
    assert r.summary["momentum_drift"] < 1e-12
    apex = r.node_position[:, -2] - r.body_position[:, 0]  # the bridle's apex (the chaser last)
    turned = np.unwrap(np.arctan2(apex[:, 2], apex[:, 1]))
    assert np.degrees(turned.max() - turned[0]) > 90.0
    assert r.events["mouth_closed"] is not None


@pytest.mark.slow
def test_towing_a_captured_free_body(tmp_path):
    """``capture-tow``: the net on its tether captures the free 153 kg shell, the drawstring
    closes it, and from 6 s the 200 kg chaser thrusts 20 N away from it: the slack tether
    snaps taut and tows net and body (the body moves along +Z, faster than 1 m/s, by the end),
    the body stays enclosed, and the metrics give the tether's peak tension (about 2 kN), the
    chaser's distance, the drawstring's closing of the mouth and its peak tension."""
    from tethernet.campaign.metrics import run_metrics

    r = tethernet.run("capture-tow", out=tmp_path)
    m = run_metrics(r)
    assert m["captured"] and r.events["mouth_closed"] is not None
    assert r.body_velocity[-1, 0, 2] > 1.0  # towed away from where the net pushed it
    assert m["peak_tether_tension_N"] > 500.0 and 5.0 < m["chaser_distance_m"] < 25.0
    assert m["mouth_closed_s"] == r.events["mouth_closed"]
    assert m["peak_drawstring_tension_N"] == r.line_state[:, 0, 2].max() > 1.0
    assert r.summary["energy_balance_error"] < 1e-3


def test_figures_name_the_tether_and_the_chaser():
    """Figures label nodes by their part of the numbering (docs/model.md §14.7): the paper's
    net of 40 nodes, a tether of 3 nodes after it, the chaser last; and a chained net's
    interior nodes by their thread."""
    from types import SimpleNamespace

    from tethernet.plots.common import corner_mass_mask, node_name

    point_mass = SimpleNamespace(chaser=SimpleNamespace(body=None))
    fake = SimpleNamespace(net={"nodes_per_side": 6, "node_mass": np.ones(44),
                                "net_node_count": 40, "thread_segments": 1},
                           scenario=point_mass)
    names = [node_name(fake, k) for k in (14, 36, 40, 43)]
    assert names == ["node 15", "node 37 (corner mass)", "node 41 (tether)", "node 44 (chaser)"]
    assert np.flatnonzero(corner_mass_mask(fake)).tolist() == [36, 37, 38, 39]
    chained = SimpleNamespace(net={"nodes_per_side": 6, "node_mass": np.ones(104 + 1),
                                   "net_node_count": 104, "thread_segments": 2},
                              scenario=point_mass)
    assert node_name(chained, 41) == "node 42 (interior of thread 2)"
    assert node_name(chained, 104) == "node 105 (chaser)"
    rigid = SimpleNamespace(net=fake.net, scenario=SimpleNamespace(
        chaser=SimpleNamespace(body=0)))
    assert node_name(rigid, 43) == "node 44 (tether)"  # a rigid chaser is a body, no node


# a rigid chaser (docs/model.md §14.7): a 50 kg cube of 1 m, debris[0] of the tethered
# deployment, 6.5 m above the net, its tether held 0.3 m off its axis on its lower face
CUBE = {"type": "box", "center": [0.0, 0.0, 6.5], "size": [1.0, 1.0, 1.0], "motion": "free",
        "mass": 50.0, "material": "aluminium"}
# the same as a drum of 1 m (a cylinder: the capture system's kernels without the other
# shapes', which the suite compiles for every method anyway)
DRUM = {"type": "cylinder", "center": [0.0, 0.0, 6.5], "axis": [0.0, 0.0, 1.0], "radius": 0.5,
        "height": 1.0, "motion": "free", "mass": 50.0, "material": "aluminium"}


def _rigid_chaser(tether: dict | None = None, chaser: dict | None = None, body: dict | None = None,
                  shape: dict = CUBE, **extra):
    return _tethered({"length": 8.0, "segments": 4, "attach": "bridle", **(tether or {})},
                     {"body": 0, "tether_point": [0.3, 0.0, -0.5], **(chaser or {})},
                     debris=[{**shape, **(body or {})}], output={"interval": 0.01}, **extra)


def test_a_rigid_chasers_numbering_and_masses():
    """With ``chaser.body`` the chaser is a body, not a node: the tether's nodes 41-43 and the
    bridle's apex 44 follow the net, no chaser node after them; the winch line runs from the
    body's point 0 (line vertex -1) to node 41, which takes its whole segment's mass (the
    body's 50 kg are its own): node 41 one and a half segments'; the total is the net's and
    the tether's; the tether starts on the straight line from the body's point to the
    apex."""
    model = assemble(_rigid_chaser())
    sys = model.system
    seg = 2.0 * KEVLAR_2MM
    assert sys.node_count == 44 and list(sys.line_node) == [-1, 40]
    assert list(sys.point_body) == [0] and np.array_equal(sys.point_offset, [[0.3, 0.0, -0.5]])
    assert sys.node_mass[40] == pytest.approx(1.5 * seg, rel=1e-12)
    assert np.allclose(sys.node_mass[41:43], seg, rtol=1e-12)
    net = build_net(model.scenario.net, model.scenario.material_table())
    tether_mass = 8.0 * KEVLAR_2MM + 4 * 3.0 * KEVLAR_2MM
    assert sys.node_mass.sum() == pytest.approx(net.node_mass.sum() + tether_mass, rel=1e-13)
    assert sys.debris_mass[0] == 50.0 and sys.body_count == 1
    assert sys.closure_debris == -1  # the chaser is no target
    point, apex = np.array([0.3, 0.0, 6.0]), model.y0[3 * 43: 3 * 44]
    assert model.y0[3 * 40: 3 * 41] == pytest.approx(point + 0.25 * (apex - point), abs=1e-12)


def test_the_target_is_the_first_body_neither_ground_nor_chaser():
    """The capture's target (its closure event, its campaign metrics) is the first body that is
    neither the ground nor a rigid chaser: none beside a lone chaser; debris 0 of
    ``capture-tow-rigid``, whose chaser is debris 1; the cylinder behind a ground listed
    first."""
    from tethernet.campaign.metrics import target_body

    assert _rigid_chaser().target_index() is None
    s = load_scenario("capture-tow-rigid")
    assert s.chaser.body == 1 and s.target_index() == 0 and target_body(s) is s.debris[0]
    assert assemble(s).system.closure_debris == 0
    cylinder = load_scenario("capture").debris[0]
    ground = {"type": "ground", "center": [0.0, 0.0, -5.0], "axis": [0.0, 0.0, 1.0]}
    s = load_scenario("capture", {"debris": [ground, {"type": "cylinder",
                                                      "center": list(cylinder.center),
                                                      "radius": cylinder.radius,
                                                      "height": cylinder.height}]})
    assert s.target_index() == 1 and target_body(s) is s.debris[1]
    assert assemble(s).system.closure_debris == 1


def test_a_rigid_chasers_input_is_checked():
    base = {"name": "x", "tether": {"enabled": True}}
    with pytest.raises(ScenarioError, match=r"chaser.body = 1 is not allowed: expected the "
                                            r"index of a \[\[debris\]\] entry, 0 to 0"):
        load_scenario({**base, "debris": [CUBE], "chaser": {"body": 1}})
    with pytest.raises(ScenarioError, match=r"chaser.body = 0 is not allowed: the scenario has "
                                            r"no \[\[debris\]\]"):
        load_scenario({**base, "chaser": {"body": 0}})
    with pytest.raises(ScenarioError, match=r"debris\[0\] is the ground"):
        load_scenario({**base, "debris": [{"type": "ground", "center": [0, 0, -3.0]}],
                       "chaser": {"body": 0}})
    with pytest.raises(ScenarioError, match=r"chaser.mass = 80.0 is not allowed with "
                                            r"chaser.body: .*debris\[0\]'s"):
        load_scenario({**base, "debris": [CUBE], "chaser": {"body": 0, "mass": 80.0}})
    with pytest.raises(ScenarioError, match=r"frame = 'tether' is not allowed with chaser.body"):
        load_scenario({**base, "debris": [CUBE], "chaser": {
            "body": 0, "thrust": [{"force": [1.0, 0.0, 0.0], "frame": "tether"}]}})
    with pytest.raises(ScenarioError, match=r"chaser.thrust\[0\].frame = 'body' is not "
                                            r"allowed without chaser.body"):
        load_scenario({**base, "chaser": {"thrust": [{"force": [1.0, 0, 0], "frame": "body"}]}})
    with pytest.raises(ScenarioError, match=r"chaser.thrust\[0\].point = \[0.0, 1.0, 0.0\] is not "
                                            r"allowed"):
        load_scenario({**base, "chaser": {"thrust": [{"force": [1.0, 0, 0],
                                                      "point": [0, 1.0, 0]}]}})
    with pytest.raises(ScenarioError, match=r"chaser.tether_point = \[0.0, 0.0, 1.0\] is not "
                                            r"allowed without chaser.body"):
        load_scenario({**base, "chaser": {"tether_point": [0.0, 0.0, 1.0]}})
    with pytest.raises(ScenarioError, match=r"chaser.thrust is not allowed with chaser.body = "
                                            r"0: debris\[0\] is 'fixed'"):
        load_scenario({**base, "debris": [{**CUBE, "motion": "fixed"}], "chaser": {
            "body": 0, "thrust": [{"force": [1.0, 0.0, 0.0]}]}})


@pytest.mark.parametrize("method", ["dopri5", "dopri5-rkc", "semi-implicit"])
def test_a_rigid_chaser_keeps_the_momenta_and_is_turned_by_its_tether(
        tmp_path, method, system_angular_momentum):
    """The rigid chaser, a drum, on the tethered deployment, the winch reeling in from 1 s:
    the tether snaps taut and pulls at the body's point 0.3 m off its axis, so the drum turns
    (its spin goes from 0 to 0.106 rad/s) as well as being pulled towards the net. Every force
    is internal: the momentum of the nodes and the body stays to 1e-13 of ``sum m |v|``, and
    their angular momentum about the system's centre of mass, the body's own ``R I omega``
    included, to 1e-9 of ``sum m |r x v|`` (measured: 1.8e-12 dopri5, 7.8e-13 dopri5-rkc, 6.5e-14
    semi-implicit); the energy balance, with the drum's kinetic energy, closes to 1e-4
    (semi-implicit, 1e-2)."""
    s = _rigid_chaser({"winch_rate": 0.5, "winch_delay": 1.0}, shape=DRUM,
                      integrator={"method": method})
    model = assemble(s)
    r = runner.run_model(model, tmp_path)
    assert r.line_state[:, 0, 2].max() > 1.0  # taut (the sampled peak: 3 to 190 N by method)
    assert np.linalg.norm(r.body_angular_velocity[-1, 0]) > 0.05
    assert r.summary["momentum_drift"] < 1e-13
    h, cs = system_angular_momentum(r, model)
    m = model.net.node_mass
    arm = np.linalg.norm(np.cross(r.node_position - cs[:, None], r.node_velocity), axis=2) @ m
    assert np.max(np.linalg.norm(h - h[0], axis=1)) < 1e-9 * arm.max()
    assert r.summary["energy_balance_error"] < (1e-2 if method == "semi-implicit" else 1e-4)


@pytest.mark.slow
def test_a_tether_winds_onto_a_spinning_drum_as_a_line_on_a_cylinder(
        tmp_path, system_angular_momentum):
    """The rigid chaser a free 2000 kg drum (radius R = 0.5 m, axis X) spinning at 3 rad/s, its
    3 m tether in 12 segments from the lowest point of its rim straight down to a 3 x 3 net at
    rest, no friction: the turning drum winds the tether on (by 2 s more than 250 deg of it
    lies on the drum, and the net is drawn in from 3.5 m to under 1 m of the axis), and the
    tether keeps the kinematics of an inextensible line on a cylinder: with ``psi`` the angle
    from the tether's point on the drum back to where the tether leaves it (the tangent point
    seen from the net's centre node, at distance ``D`` from the axis), the free length ``sqrt(D^2
    - rho^2)`` is ``L - rho psi`` to 0.07 m (2 % of ``L``: 0.25 m chords on the curve, and the
    net's own extent), ``rho`` the radius of the tether nodes' centres on the drum (``R`` plus
    their sphere's). No node enters the drum, and nothing external acts: the momentum and the
    angular momentum of net, tether and drum about their centre of mass stay to rounding, and
    the energy balance closes to 1e-6."""
    from tethernet.model.rigid import rotation_matrix

    length, radius = 3.0, 0.5
    s = load_scenario({
        "name": "winding", "duration": 2.0,
        "net": {"nodes_per_side": 3, "mesh_length": 0.5, "corner_thread_length": 0.70711},
        "initial": {"corner_mass_velocity": [0.0, 0.0, 0.0], "center": [0.0, 0.0, 0.0]},
        "debris": [{"type": "cylinder", "center": [0.0, 0.0, length + radius],
                    "axis": [1.0, 0.0, 0.0], "x_axis": [0.0, 0.0, -1.0], "radius": radius,
                    "height": 0.6, "material": "aluminium", "motion": "free", "mass": 2000.0,
                    "angular_velocity": [3.0, 0.0, 0.0]}],
        "tether": {"enabled": True, "length": length, "segments": 12, "attach": "center"},
        "chaser": {"body": 0, "tether_point": [radius, 0.0, 0.0]},
        "contact": {"friction": "none", "self_contact": False},
        "output": {"interval": 0.01}})
    model = assemble(s)
    r = runner.run_model(model, tmp_path)
    tether = np.arange(13, r.node_position.shape[1])  # after the 9 nodes and 4 corner masses
    rho = radius + model.system.node_radius[tether[0]]
    axis = r.body_position[:, 0, 1:]  # the drum's axis in the Y-Z plane
    point = np.array([rotation_matrix(q)[1:, 0] for q in r.body_orientation[:, 0]])
    far = r.node_position[:, 4, 1:] - axis  # the net's centre node from the axis
    dist = np.linalg.norm(far, axis=1)
    spin = np.unwrap(np.arctan2(point[:, 1], point[:, 0]))  # the tether's point on the drum
    leaves = np.unwrap(np.arctan2(far[:, 1], far[:, 0])) + np.arccos(rho / dist)
    psi = spin - leaves
    wound = r.time >= 1.2  # three nodes and more on the drum
    off_axis = np.linalg.norm(r.node_position[:, tether, 1:] - axis[:, None], axis=2)
    assert (off_axis < rho + 0.005)[wound].sum(axis=1).min() >= 3
    assert np.degrees(psi[-1]) > 250.0 and dist[0] == pytest.approx(3.5) and dist[-1] < 1.0
    free = np.sqrt(dist ** 2 - rho ** 2)
    assert np.max(np.abs(free - (length - rho * psi))[wound]) < 0.07
    assert off_axis.min() > radius
    assert r.summary["momentum_drift"] < 1e-10
    h, _ = system_angular_momentum(r, model)
    assert np.max(np.linalg.norm(h - h[0], axis=1)) < 1e-10 * np.linalg.norm(h[0])
    assert r.summary["energy_balance_error"] < 1e-6


def _wound(center=(6.0, 0.0, 0.0), velocity=(0.0, 0.0, 0.0), duration=0.01, tether=None,
           chaser=None, drum=None, net_mesh=0.1, spin=3.0):
    """A 2000 kg drum (radius 1 m, height 0.6 m, axis Z, ``I_zz`` = 30 kg m^2) spinning at
    ``spin`` about +Z, its 4.5 m tether in 18 segments (0.25 m) with 12 wound on it from the
    tether point (1, 0, 0), to a 3 x 3 net flat at ``center``."""
    mesh = {"nodes_per_side": 3, "mesh_length": net_mesh,
            "corner_thread_length": net_mesh * math.sqrt(2.0)}
    body = {"type": "cylinder", "center": [0.0, 0.0, 0.0], "axis": [0.0, 0.0, 1.0],
            "radius": 1.0, "height": 0.6, "material": "aluminium", "motion": "free",
            "mass": 2000.0, "inertia": [[1000.0, 0.0, 0.0], [0.0, 1000.0, 0.0],
                                        [0.0, 0.0, 30.0]],
            "angular_velocity": [0.0, 0.0, spin], **(drum or {})}
    return load_scenario({
        "name": "yo-yo", "duration": duration, "net": mesh,
        "initial": {"fold": 1.0, "center": list(center), "velocity": list(velocity),
                    "spin_rate": spin},
        "debris": [body],
        "tether": {"enabled": True, "length": 4.5, "segments": 18, "attach": "center",
                   "wound_segments": 12, **(tether or {})},
        "chaser": {"body": 0, "tether_point": [1.0, 0.0, 0.0], **(chaser or {})},
        "contact": {"friction": "none", "self_contact": False},
        "output": {"interval": 0.01}})


def _positions(model):
    n = model.node_count
    return model.y0[:3 * n].reshape(n, 3), model.y0[3 * n:6 * n].reshape(n, 3)


def _yo_yo(duration=0.01, spin=3.0):
    """:func:`_wound` with the net's centre 1.5 m from the last wound node along the tangent
    the tether leaves the drum on, everything turning rigidly with the drum."""
    probe = assemble(_wound(), allow_initial_contact=True)
    last = _positions(probe)[0][24]
    phi = math.atan2(last[1], last[0])
    center = last + 1.5 * np.array([math.sin(phi), -math.cos(phi), 0.0])
    return _wound(center, np.cross([0.0, 0.0, spin], center), duration=duration, spin=spin)


def test_a_wound_tether_lies_on_its_drum_unstretched():
    """12 of the 18 segments wound from the tether point (1, 0, 0): the wound nodes 14-25 on a
    helix of the drum's radius plus their sphere's (the first node's, which takes the winch
    segment's mass, the larger), their angle falling from the tether point (the negative sense
    about the axis, so that the drum's positive spin unwinds it), rising by the pitch 2.5 r per
    turn; every wound chord, the winch line's included, is the segment's natural length to
    1e-12 m; the nodes move with the drum (``w x r``); the free nodes run straight from the last
    wound one to the net's centre node, their velocities interpolated between the two."""
    model = assemble(_yo_yo())
    pos, vel = _positions(model)
    r = model.system.node_radius
    wound = np.arange(13, 25)
    off = np.hypot(pos[wound, 0], pos[wound, 1])
    assert np.allclose(off, 1.0 + r[wound] + 1e-9, rtol=0.0, atol=1e-12)
    assert r[13] > r[14] == pytest.approx(r[24], rel=1e-15)
    turn = -np.unwrap(np.arctan2(pos[wound, 1], pos[wound, 0]))
    assert np.all(np.diff(turn) > 0.0) and turn[-1] / (2.0 * math.pi) == pytest.approx(
        3.0 / (2.0 * math.pi), rel=0.02)  # 3 m on about a 1 m radius
    assert np.allclose(pos[wound, 2], 2.5 * r[13:25].max() * turn / (2.0 * math.pi), rtol=0.0,
                       atol=1e-12)
    chain = np.vstack([[1.0, 0.0, 0.0], pos[wound]])
    assert np.allclose(np.linalg.norm(np.diff(chain, axis=0), axis=1), 0.25, rtol=0.0,
                       atol=1e-12)
    assert np.allclose(vel[wound], np.cross([0.0, 0.0, 3.0], pos[wound]), rtol=0.0, atol=1e-14)
    free = np.vstack([pos[24], pos[25:30], pos[4]])
    step = np.diff(free, axis=0)
    assert np.allclose(step, step[0], rtol=0.0, atol=1e-12)
    f = np.arange(1, 6)[:, None] / 6.0
    assert np.allclose(vel[25:30], (1.0 - f) * vel[24] + f * vel[4], rtol=0.0, atol=1e-14)


def test_a_wound_tether_with_a_bridle_runs_from_the_drum_to_the_apex():
    """The same wound segments with a bridle: the wound nodes as with ``attach = "center"``,
    bit for bit (the bridle's threads come after the tether's); the free tether nodes straight
    from the last wound one to the bridle's apex, ``bridle_length / 2`` above the corner
    masses' centre, which starts at rest, their velocities falling linearly to it."""
    start = _yo_yo()
    center = assemble(start)
    bridle = assemble(_wound(tether={"attach": "bridle", "bridle_length": 0.4},
                             center=start.initial.center, velocity=start.initial.velocity))
    (pos_c, vel_c), (pos, vel) = _positions(center), _positions(bridle)
    assert np.array_equal(pos[13:25], pos_c[13:25]) and np.array_equal(vel[13:25],
                                                                         vel_c[13:25])
    apex = pos[9:13].mean(axis=0) + (0.0, 0.0, 0.2)
    assert np.array_equal(pos[30], apex) and not vel[30].any()
    free = np.vstack([pos[24], pos[25:30], apex])
    step = np.diff(free, axis=0)
    assert np.allclose(step, step[0], rtol=0.0, atol=1e-12)
    f = np.arange(1, 6)[:, None] / 6.0
    assert np.allclose(vel[25:30], (1.0 - f) * vel[24], rtol=0.0, atol=1e-14)


@pytest.mark.parametrize("change, message", [
    ({"chaser": {"body": None, "tether_point": [0.0, 0.0, 0.0]}},
     "tether.wound_segments = 12 is not allowed: a tether starts wound only on a rigid chaser"),
    ({"drum": {"type": "sphere"}}, "only on a rigid chaser that is a cylinder"),
    ({"tether": {"wound_segments": 18}}, "expected 0 to 17"),
    ({"tether": {"wound_segments": -1}}, "tether.wound_segments"),
    ({"chaser": {"tether_point": [0.9, 0.0, 0.0]}}, "expected a point on debris[0]'s curved "
                                                      "surface, at 1.0 m from its axis"),
    ({"chaser": {"tether_point": [1.0, 0.0, 0.4]}}, "within 0.3 m of its middle"),
    ({"tether": {"segments": 4, "wound_segments": 2}}, "expected segments no longer than the "
                                                       "drum's radius"),
    ({"tether": {"length": 20.0, "segments": 80, "wound_segments": 79, "radius": 0.002},
      "chaser": {"tether_point": [1.0, 0.0, 0.25]}}, "past the drum's ends at +-0.3 m"),
    ({"tether": {"wound_segments": 2, "radius": 0.002},
      "chaser": {"tether_point": [1.0, 0.0, -0.295]}}, "their nodes' spheres from z = -0.3"),
    ({"tether": {"radius": 0.3}}, "the first wound node's contact sphere"),
])
def test_a_wound_tether_is_refused_where_it_cannot_lie(change, message):
    """Wound segments need a rigid chaser that is a cylinder, at least one free segment, the
    tether point on the drum's curved surface, segments no longer than its radius and longer
    than the first node's sphere, and turns that fit its height at both ends: each refused,
    naming the field, when the scenario is loaded or (the last three, which need the nodes'
    radii) assembled, before the run starts."""
    with pytest.raises(ScenarioError, match=re.escape(message)):
        assemble(_wound(**change))


@pytest.mark.slow
def test_a_spinning_drum_unwinds_its_tether_and_despins_as_a_yo_yo(
        tmp_path, system_angular_momentum):
    """The yo-yo de-spin. The drum of :func:`_wound` spins at 3 rad/s with 3 m of its tether
    wound on it and the rest straight along the tangent, where the net's 2 kg hang 1.5 m
    from the tangent point, everything turning rigidly with the drum, no friction: the net
    flies out, the tether unwinds as an inextensible line off a cylinder (the free length
    ``sqrt(D^2 - rho^2)`` is ``l_0 + rho u``, ``u`` the angle the tangent point has moved back
    on the drum, to 0.07 m, as the winding's, the 0.25 m chords on the curve), and the drum
    gives its spin to the net: a point mass ``m`` on a massless line stops the drum (``I_zz``) when the free length
    reaches ``sqrt((I_zz + m rho^2) / m + l_0^2)`` (angular momentum and energy kept; Kaplan,
    *Modern Spacecraft Dynamics and Control*, the yo-yo de-spinner). The net is not a point:
    the free lengths of its centre node and of its centre of mass at the instant the drum
    stops lie on either side of that length, each within 6 % of it. No node enters the drum,
    the momentum and angular momentum are kept to rounding and the energy balance to 1e-6."""
    model = assemble(_yo_yo(duration=1.6))
    r = runner.run_model(model, tmp_path)
    rho = 1.0 + model.system.node_radius[14] + 1e-9
    m = model.net.node_mass[:13].sum()
    axis = r.body_position[:, 0, :2]
    spin = r.body_angular_velocity[:, 0, 2]
    turned = np.concatenate([[0.0], np.cumsum(0.5 * (spin[1:] + spin[:-1]) * np.diff(r.time))])

    def free_length(points):
        d = np.linalg.norm(points - axis, axis=1)
        return np.sqrt(d ** 2 - rho ** 2), d

    free, dist = free_length(r.node_position[:, 4, :2])
    far = r.node_position[:, 4, :2] - axis
    leaves = np.unwrap(np.arctan2(far[:, 1], far[:, 0])) + np.arccos(rho / dist) - turned
    unwound = leaves - leaves[0]
    stop = np.flatnonzero(spin <= 0.0)[0]  # the first sample after the drum stops
    before = slice(0, stop)
    assert free[0] == pytest.approx(1.5, abs=1e-9) and np.degrees(unwound[stop]) > 120.0
    assert np.max(np.abs(free - (1.5 + rho * unwound))[before]) < 0.07
    mass_centre = np.einsum("i,kij->kj", model.net.node_mass[:13],
                            r.node_position[:, :13, :2]) / m
    at = spin[stop - 1] / (spin[stop - 1] - spin[stop])  # where between the samples it stops

    def at_stop(x):
        return x[stop - 1] + at * (x[stop] - x[stop - 1])

    yo_yo = math.sqrt((30.0 + m * rho ** 2) / m + 1.5 ** 2)
    low, high = at_stop(free), at_stop(free_length(mass_centre)[0])
    assert low < yo_yo < high
    assert abs(low / yo_yo - 1.0) < 0.06 and abs(high / yo_yo - 1.0) < 0.06
    off_axis = np.linalg.norm(r.node_position[:, 13:, :2] - axis[:, None], axis=2)
    assert off_axis.min() > 1.0
    assert r.summary["momentum_drift"] < 1e-10
    h, _ = system_angular_momentum(r, model)
    assert np.max(np.linalg.norm(h - h[0], axis=1)) < 1e-10 * np.linalg.norm(h[0])
    assert r.summary["energy_balance_error"] < 1e-6


def test_a_rigid_chasers_thrust_pushes_and_turns_it(tmp_path):
    """1 N along the body's x axis at its point (0, 0.5, 0), from 0.5 s, while the 20 m
    tether is slack: the torque ``r x F = (0, 0, -0.5)`` N m spins the cube about z at
    ``alpha = -0.5 / I_zz`` (``I_zz = m (a^2 + b^2) / 12 = 8.33`` kg m^2), ``omega = alpha u``
    after ``u`` s of thrust, and the force turns with it, ``F (cos theta, sin theta, 0)``,
    ``theta = alpha u^2 / 2``: the body's velocity is ``F / m`` times the Fresnel-like
    integral of that direction, computed by quadrature; both to 1e-9; the thrust's work
    ``F . (v + w x r)`` closes the energy balance (1e-4). As an acceleration
    (``acceleration = true``) the law is the body's mass times it."""
    from scipy.integrate import quad

    def run(thrust, name):
        s = _rigid_chaser({"length": 20.0}, {"tether_point": [0.0, 0.0, -0.5],
                                             "thrust": [{"start": 0.5, **thrust}]},
                          duration=2.0)
        return runner.run_model(assemble(s), tmp_path / name)

    r = run({"force": [1.0, 0.0, 0.0], "frame": "body", "point": [0.0, 0.5, 0.0]}, "force")
    assert r.line_state[:, 0, 2].max() == 0.0 and r.thread_tension[:, 64:67].max() == 0.0
    alpha = -0.5 / (50.0 * 2.0 / 12.0)
    u = np.clip(r.time - 0.5, 0.0, None)
    w = r.body_angular_velocity[:, 0]
    assert np.max(np.abs(w[:, 2] - alpha * u)) < 1e-9 and np.max(np.abs(w[:, :2])) < 1e-12
    expected = np.array([[quad(lambda x: math.cos(alpha * x * x / 2), 0.0, t)[0] / 50.0,
                          quad(lambda x: math.sin(alpha * x * x / 2), 0.0, t)[0] / 50.0]
                         for t in u])
    assert np.max(np.abs(r.body_velocity[:, 0, :2] - expected)) < 1e-9
    assert r.summary["energy_balance_error"] < 1e-4  # the thrust's work F . (v + w x r)
    pushed = run({"force": [0.0, 0.0, 0.2], "acceleration": True}, "accel")
    assert pushed.body_velocity[-1, 0, 2] == pytest.approx(0.2 * 1.5, rel=1e-12)


@pytest.mark.parametrize("motion", ["fixed", "prescribed"])
def test_a_held_rigid_chaser_takes_the_tethers_pull(tmp_path, motion):
    """The rigid chaser fixed in place, or prescribed at 1.5 m/s away from the net and spinning
    at 0.5 rad/s about z: it keeps its path whatever the tether does (its pose is the law's),
    the tether snaps taut and pulls the net after it, and the power of the force that holds the
    body's point on its path against the line, ``-F . u``, is external work, which closes the
    energy balance (1e-4); the momentum drift is then not given (an external force acts)."""
    body = ({"motion": "prescribed", "velocity": [0.0, 0.0, 1.5],
             "angular_velocity": [0.0, 0.0, 0.5]} if motion == "prescribed"
            else {"motion": "fixed"})
    body = {k: v for k, v in {**CUBE, **body}.items() if motion == "free" or k != "mass"}
    s = _tethered({"length": 8.0, "segments": 4, "attach": "bridle", "winch_rate": 0.5,
                   "winch_delay": 1.0}, {"body": 0, "tether_point": [0.3, 0.0, -0.5]},
                  debris=[body], output={"interval": 0.01})
    r = runner.run_model(assemble(s), tmp_path)
    c = r.body_position[:, 0]
    v = np.array(body.get("velocity", [0.0, 0.0, 0.0]))
    assert np.max(np.abs(c - (np.array(CUBE["center"]) + r.time[:, None] * v))) < 1e-12
    assert r.line_state[:, 0, 2].max() > 10.0
    assert r.summary["momentum_drift"] is None
    assert r.summary["energy_balance_error"] < 1e-4
