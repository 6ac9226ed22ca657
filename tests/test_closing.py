"""The closing mechanism (docs/model.md §14.6): a drawstring, a massless tension-only line in a
loop over frictionless pulleys, reeled in by winches on a law. Its force by hand, its natural
length's law, the laws a free loop obeys while it is reeled in (momentum, work and energy), and
the paper's capture closed and held by it."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

import tethernet
from tethernet import runner
from tethernet.calibration import point_bodies
from tethernet.drivers.buffers import evaluate_rhs
from tethernet.kernels import lines
from tethernet.model.scenario import ScenarioError, load_scenario
from tethernet.model.system import assemble

EA = 70e9 * math.pi * 1e-3 ** 2  # Kevlar, 1 mm radius: 2.1991e5 N


def _square(side: float, closing: dict, beta: float = 0.0, speed: float = 0.0,
            drift=(0.0, 0.0, 0.0), duration: float = 1.0, interval: float = 0.01,
            integrator: dict | None = None):
    """Four 0.5 kg point bodies at the corners of a square of ``side`` about the origin,
    moving out from the centre at ``speed`` plus ``drift``, the drawstring round them;
    dopri5 at 1e-10 unless ``integrator`` says otherwise."""
    s = tethernet.load_scenario({
        "name": "loop", "duration": duration, "net": {"beta": beta},
        # an elastic cord a thousand times softer than Kevlar (E = 70 MPa)
        "materials": {"cord": {"density": 1100.0, "young_modulus": 7e7,
                               "shear_modulus": 2.6e7, "poisson_ratio": 0.35}},
        "contact": {"self_contact": False}, "output": {"interval": interval},
        "integrator": integrator or {"dopri5": {"rtol": 1e-10, "atol": 1e-12},
                                     "energy_atol": 1e-12},
        "closing": {"enabled": True, "nodes": [1, 2, 3, 4], **closing}})
    h = side / 2.0
    pos = np.array([[-h, -h, 0.0], [h, -h, 0.0], [h, h, 0.0], [-h, h, 0.0]])
    vel = speed * pos / np.linalg.norm(pos, axis=1)[:, None] + np.asarray(drift)
    net = point_bodies([0.5] * 4, [0.05] * 4, ["aluminium"] * 4, [False] * 4)
    return assemble(s, net=net, state=(pos, vel))


def test_the_drawstrings_force_by_hand():
    """A square loop of side 2 m (length 8 m) on a drawstring of natural length 7.9 m: one
    tension ``T = EA / L (s - L) = 2.7837e3`` N all round, each corner pulled towards the
    centre by ``sqrt(2) T``; moving out at 0.1 m/s with ``beta = 1e-3`` s the tension adds
    ``beta EA / L s'``, ``s' = 4 sqrt(2) 0.1`` m/s. The forces sum to zero."""
    for beta, speed in ((0.0, 0.0), (1e-3, 0.1)):
        model = _square(2.0, {"length": 7.9, "lock_length": 1.0}, beta, speed)
        k = EA / 7.9
        tension = k * (8.0 - 7.9) + beta * k * 4 * math.sqrt(2) * speed
        dydt = evaluate_rhs(model, 0.0, model.y0)
        acc = dydt[12:24].reshape(4, 3)
        pos = model.y0[:12].reshape(4, 3)
        inward = -pos / np.linalg.norm(pos, axis=1)[:, None]
        assert np.allclose(acc * 0.5, math.sqrt(2) * tension * inward, rtol=1e-12)
        assert np.allclose((acc * 0.5).sum(axis=0), 0.0, atol=1e-9)
    assert EA / 7.9 * 0.1 == pytest.approx(2.7837e3, rel=1e-4)
    slack = _square(2.0, {"length": 8.5, "lock_length": 1.0})
    assert np.all(evaluate_rhs(slack, 0.0, slack.y0)[12:24] == 0.0)  # slack: no force


def test_the_natural_length_law():
    """``L0`` until ``t_s``, then ``L0 - rate (t - t_s)``, locked at ``L_lock``; an event's
    trigger waits for the event (nan: not yet); a negative rate pays out."""
    system = SimpleNamespace(line_length=np.array([10.0, 10.0, 10.0, 10.0]),
                             line_rate=np.array([2.0, 2.0, -1.0, 1.0]),
                             line_lock=np.array([4.0, 4.0, 12.0, 4.0]),
                             line_trigger=np.array([lines.TRIGGERS[k] for k in (
                                 "time", "first_contact", "time", "closing_locked")]),
                             line_delay=np.array([1.0, 0.5, 0.0, 0.0]),
                             line_block=np.full(4, -1))
    law = lines.natural_length.py_func
    reel = lines.reel_start.py_func
    lines_reel_start, lines.reel_start = lines.reel_start, reel  # the law calls it
    try:
        no_contact = np.full(6, np.nan)
        contact = no_contact.copy()
        contact[0] = 2.0
        assert law(system, no_contact, 0, 0.5, None) == (10.0, 0.0)
        assert law(system, no_contact, 0, 2.0, None) == (8.0, -2.0)
        assert law(system, no_contact, 0, 5.0, None) == (4.0, 0.0)
        assert law(system, no_contact, 1, 100.0, None) == (10.0, 0.0)
        assert law(system, contact, 1, 3.5, None) == (8.0, -2.0)
        assert law(system, no_contact, 2, 1.0, None) == (11.0, 1.0)
        assert law(system, no_contact, 2, 3.0, None) == (12.0, 0.0)
        locked = contact.copy()
        locked[5] = 3.0  # layout.EVENT_CLOSING_LOCKED
        assert law(system, contact, 3, 4.0, None) == (10.0, 0.0)
        assert law(system, locked, 3, 4.0, None) == (9.0, -1.0)
    finally:
        lines.reel_start = lines_reel_start


def test_reeling_in_a_spinning_loop_spins_it_up(tmp_path):
    """Four 0.5 kg bodies spinning at 2 rad/s round the corners of a 2 m square, held by an
    elastic drawstring (EA = 220 N) at its stretch of equilibrium (``sqrt(2) T = m omega^2
    r``) and drifting at (0.3, -0.2, 0.1) m/s; from 0.1 s the winches reel it in at 0.5 m/s
    to 4 m, where it locks. The line's forces are internal and central: the momentum stays
    (1e-12 of ``sum m |v|``) and the angular momentum about the centre of mass too (1e-9), so
    the loop spins up as ``1 / r^2`` and its kinetic energy of rotation grows as much (1 %,
    2 %: the radial swing); the winches' work, booked as external, closes the work-energy
    balance to 1e-6. Events: started at 0.1 s and locked at ``0.1 + (L0 - 4) / 0.5`` s
    exactly, the mouth closed (5 m) between, and the line taut all along."""
    m, omega, r0 = 0.5, 2.0, math.sqrt(2.0)
    ea = 7e7 * math.pi * 1e-3 ** 2
    tension = m * omega ** 2 * r0 / math.sqrt(2.0)
    length0 = 8.0 / (1.0 + tension / ea)
    model = _square(2.0, {"length": length0, "lock_length": 4.0, "rate": 0.5, "material": "cord",
                          "trigger": "time", "delay": 0.1, "closed_length": 5.0}, beta=1e-3,
                    drift=(0.3, -0.2, 0.1), duration=9.0, interval=0.05)
    pos = model.y0[:12].reshape(4, 3)
    vel = model.y0[12:24].reshape(4, 3)
    vel += omega * np.stack([-pos[:, 1], pos[:, 0], 0 * pos[:, 0]], axis=1)  # the spin
    r = runner.run_model(model, tmp_path)
    p = r.momentum
    assert np.max(np.abs(p - p[0])) < 1e-12 * 4 * m * 2.9
    x, v = r.node_position, r.node_velocity
    c, u = x.mean(axis=1, keepdims=True), v.mean(axis=1, keepdims=True)
    h = (m * np.cross(x - c, v - u)).sum(axis=1)
    assert np.max(np.abs(h - h[0])) < 1e-9 * abs(h[0, 2])
    r2 = np.sum((x - c)[:, :, :2] ** 2, axis=2).mean(axis=1)  # mean squared radius
    assert r2[-1] < 0.35 * r2[0]  # reeled in
    spin = h[:, 2] / (4 * m * r2)
    assert spin[-1] / omega == pytest.approx(r2[0] / r2[-1], rel=0.01)
    kinetic = r.energy[:, 0] - 0.5 * 4 * m * float(np.sum(u[0, 0] ** 2))
    assert kinetic[-1] / kinetic[0] == pytest.approx(r2[0] / r2[-1], rel=0.02)
    assert r.summary["energy_balance_error"] < 1e-6
    assert r.energy[-1, 5] > 0.0  # the winches did work on the loop
    ev = r.events
    assert ev["closing_started"] == pytest.approx(0.1, abs=1e-12)
    assert ev["closing_locked"] == pytest.approx(0.1 + (length0 - 4.0) / 0.5, abs=1e-12)
    assert ev["closing_started"] < ev["mouth_closed"] < ev["closing_locked"]
    assert r.line_state[-1, 0, 1] == 4.0 and np.all(r.line_state[:, 0, 2] > 0.0)


def _reel_law(t, start, rate, tau, length0):
    """The natural length of a first-order winch commanded to reel in at ``rate`` from
    ``start``: ``L0 - rate (u - tau (1 - exp(-u / tau)))``, ``u = t - start``."""
    u = np.maximum(t - start, 0.0)
    return length0 - rate * (u - tau * (1.0 - np.exp(-u / tau)))


@pytest.mark.parametrize("method, rate, limit, tol", [
    ("dopri5", 0.5, math.inf, 1e-9), ("dopri5", 0.5, 0.3, 1e-9),
    ("semi-implicit", 0.5, math.inf, 0.5 * 1e-3 * 0.5 + 2e-6)])
def test_an_actuated_winch_follows_its_first_order_law(tmp_path, method, rate, limit, tol):
    """A slack drawstring (natural length 12 m round an 8 m loop, so no tension) on winches
    with a time constant of 0.2 s, commanded from 0.1 s to reel in at 0.5 m/s (or at the rate
    limit of 0.3 m/s): the natural length follows the closed form of :func:`_reel_law` with
    the smaller of the two rates (dopri5 to 1e-9 m; the semi-implicit method's Heun steps at
    ``h`` = 1 ms to 2e-6 m beyond the ``h rate / 2`` its step onto the start leaves, as every
    breakpoint of a law does there, docs/integrators.md), locks at 9 m (the event within an
    output interval of the crossing) and then stays there."""
    tau, start, length0, lock = 0.2, 0.1, 12.0, 9.0
    closing = {"length": length0, "lock_length": lock, "rate": rate, "trigger": "time",
               "delay": start, "actuator": {"time_constant": tau, "max_rate": limit}}
    model = _square(2.0, closing, duration=13.0, interval=0.01, integrator=None
                    if method == "dopri5" else {"method": method,
                                                "semi_implicit": {"time_step": 1e-3}})
    r = runner.run_model(model, tmp_path)
    t = r.time
    natural = r.line_state[:, 0, 1]
    assert np.all(r.line_state[:, 0, 2] == 0.0)  # slack all along
    speed = min(rate, limit)
    law = _reel_law(t, start, speed, tau, length0)
    crossing = t[np.argmax(law <= lock)]
    before = t < crossing - 0.01
    assert np.max(np.abs(natural[before] - law[before])) < tol
    assert np.max(np.abs(natural[t > crossing + 0.01] - lock)) < 1e-3 * speed
    assert r.events["closing_locked"] == pytest.approx(crossing, abs=0.011)
    assert r.events["closing_started"] == pytest.approx(start, abs=1e-12)


def test_tension_control_lets_a_spinning_loop_out_to_the_commanded_tension(tmp_path):
    """Four 0.5 kg bodies spinning at 2 rad/s round a 2 m square, held by an elastic
    drawstring at its tension of equilibrium ``T0 = m omega^2 r0 / sqrt(2)`` = 2 N, its
    winches (time constant 0.05 s) under tension control at ``T_c`` = 1 N with a gain of
    1 m/s per N: they pay out, the loop widens and, its angular momentum kept, its tension
    falls as ``1 / r^3`` until it is ``T_c``, at ``r = r0 (T0 / T_c)^(1/3)``. Measured at 30
    s (the approach is monotonic, the tension 1.076 N at 6 s, 1.0044 N at 15 s): the tension
    within 0.1 % of 1 N, the mean squared radius within 0.1 % of the prediction; the momenta
    kept and the energy balance (the winches' work external) to 1e-6."""
    m, omega, r0 = 0.5, 2.0, math.sqrt(2.0)
    ea = 7e7 * math.pi * 1e-3 ** 2
    tension0 = m * omega ** 2 * r0 / math.sqrt(2.0)
    model = _square(2.0, {"length": 8.0 / (1.0 + tension0 / ea), "lock_length": 4.0,
                          "material": "cord", "trigger": "time",
                          "actuator": {"time_constant": 0.05, "control": "tension",
                                       "tension": 1.0, "gain": 1.0}},
                    beta=1e-3, duration=30.0, interval=0.1)
    pos = model.y0[:12].reshape(4, 3)
    vel = model.y0[12:24].reshape(4, 3)
    vel += omega * np.stack([-pos[:, 1], pos[:, 0], 0 * pos[:, 0]], axis=1)
    r = runner.run_model(model, tmp_path)
    x, v = r.node_position, r.node_velocity
    h = (m * np.cross(x, v)).sum(axis=1)
    assert np.max(np.abs(h - h[0])) < 1e-9 * abs(h[0, 2])
    assert np.max(np.abs(r.momentum)) < 1e-12
    r2 = np.sum(x[:, :, :2] ** 2, axis=2).mean(axis=1)
    assert r.line_state[-1, 0, 2] == pytest.approx(1.0, rel=1e-3)
    assert r2[-1] == pytest.approx(r0 ** 2 * (tension0 / 1.0) ** (2.0 / 3.0), rel=1e-3)
    assert r.line_state[-1, 0, 1] > model.system.line_length[0] + 1.5  # paid out
    assert r.summary["energy_balance_error"] < 1e-6
    assert r.events["closing_locked"] is None


def test_a_winch_stalls_at_its_force_limit(tmp_path):
    """The spinning loop of the test above (2 N) reeled in at 0.5 m/s by winches of 0.05 s
    with a force limit of 2.5 N: reeling in, the loop spins up and its tension grows as ``1 /
    r^3``, and the winches slow as ``1 - T / 2.5 N`` (the motor's torque-speed line) until
    they stall: the tension rises to the limit and never passes it, and the loop settles at
    ``r = r0 (T0 / 2.5 N)^(1/3)``. Measured at 30 s: the tension within 0.2 % of the limit,
    the mean squared radius within 0.2 % of that prediction, the energy balance to 1e-6."""
    m, omega, r0 = 0.5, 2.0, math.sqrt(2.0)
    ea = 7e7 * math.pi * 1e-3 ** 2
    tension0 = m * omega ** 2 * r0 / math.sqrt(2.0)
    model = _square(2.0, {"length": 8.0 / (1.0 + tension0 / ea), "lock_length": 4.0,
                          "rate": 0.5, "material": "cord", "trigger": "time",
                          "actuator": {"time_constant": 0.05, "max_force": 2.5}},
                    beta=1e-3, duration=30.0, interval=0.05)
    pos = model.y0[:12].reshape(4, 3)
    vel = model.y0[12:24].reshape(4, 3)
    vel += omega * np.stack([-pos[:, 1], pos[:, 0], 0 * pos[:, 0]], axis=1)
    r = runner.run_model(model, tmp_path)
    tension = r.line_state[:, 0, 2]
    assert np.all(tension < 2.5)
    assert tension[-1] == pytest.approx(2.5, rel=2e-3)
    r2 = np.sum(r.node_position[:, :, :2] ** 2, axis=2).mean(axis=1)
    assert r2[-1] == pytest.approx(r0 ** 2 * (tension0 / 2.5) ** (2.0 / 3.0), rel=2e-3)
    assert r.summary["energy_balance_error"] < 1e-6
    assert r.events["closing_locked"] is None


def test_closing_input_is_checked(tmp_path):
    with pytest.raises(ScenarioError, match=r"closing.nodes = \[1, 2\] .*three distinct"):
        load_scenario({"name": "x", "closing": {"enabled": True, "nodes": [1, 2]}})
    with pytest.raises(ScenarioError, match=r"closing.nodes = .*node 41 is not a node"):
        load_scenario({"name": "x", "closing": {"enabled": True, "nodes": [1, 2, 41]}})
    with pytest.raises(ScenarioError, match=r"closing.lock_length = 9.0 .*less than "
                                            r"closing.length"):
        load_scenario({"name": "x", "closing": {"enabled": True, "length": 8.0,
                                                "lock_length": 9.0}})
    s = load_scenario({"name": "x", "closing": {"enabled": True, "lock_length": 30.0}})
    with pytest.raises(ScenarioError, match=r"natural length, 28 m"):
        assemble(s)
    closing = {"enabled": True, "actuator": {"control": "tension"}}
    with pytest.raises(ScenarioError, match=r"closing.actuator.time_constant = 0 is not "
                                            r"allowed with closing.actuator.control = 'tension'"):
        load_scenario({"name": "x", "closing": closing})
    closing = {"enabled": True, "actuator": {"max_force": 10.0}}
    with pytest.raises(ScenarioError, match=r"closing.actuator.max_force = 10.0: expected a "
                                            r"time constant > 0"):
        load_scenario({"name": "x", "closing": closing})
    closing = {"enabled": True, "actuator": {"time_constant": 0.1, "control": "tension",
                                             "tension": 50.0, "max_force": 20.0}}
    with pytest.raises(ScenarioError, match=r"closing.actuator.tension = 50.0 is not allowed: "
                                            r"expected less than closing.actuator.max_force"):
        load_scenario({"name": "x", "closing": closing})
    with pytest.raises(ScenarioError, match=r"closing.actuator.time_constant = -1"):
        load_scenario({"name": "x", "closing": {"enabled": True,
                                                "actuator": {"time_constant": -1.0}}})
    with pytest.raises(ScenarioError, match=r"closing.actuator.time_constant = 1e-05 s is not "
                                            r"allowed with integrator.method = 'semi-implicit'"):
        tethernet.run("capture-closing", {"integrator.method": "semi-implicit",
                                          "closing.actuator.time_constant": 1e-5},
                      out=tmp_path / "run")
    with pytest.raises(ScenarioError, match=r"closing.pulley_friction = -0.1 .*>= 0"):
        load_scenario({"name": "x", "closing": {"enabled": True, "pulley_friction": -0.1}})
    with pytest.raises(ScenarioError, match=r"closing.slip_time = 0.0 .*> 0"):
        load_scenario({"name": "x", "closing": {"enabled": True, "slip_time": 0.0}})
    with pytest.raises(ScenarioError, match=r"closing.slip_time = 1e-05 s is not allowed with "
                                            r"integrator.method = 'semi-implicit'"):
        tethernet.run("capture-closing", {"integrator.method": "semi-implicit",
                                          "closing.pulley_friction": 0.2,
                                          "closing.slip_time": 1e-5}, out=tmp_path / "slip")


@pytest.mark.parametrize("closing, said", [
    ({"trigger": "closure"}, "closing never started: its trigger (closure) never happened"),
    ({"trigger": "time", "delay": 5.0}, "closing never started: due at 5 s, after the run's "
                                        "end (0.2 s)"),
])
def test_a_winch_that_never_starts_is_reported(tmp_path, closing, said):
    """The summary's message names a drawstring whose trigger never came, or came too late."""
    r = tethernet.run("capture-closing", {"duration": 0.2, **{f"closing.{k}": v
                                                              for k, v in closing.items()}},
                      out=tmp_path / "run")
    assert r.status == "complete" and r.summary["message"] == said
    assert r.events["closing_started"] is None


@pytest.mark.slow
def test_the_drawstring_closes_the_paper_capture_and_holds_it(tmp_path):
    """``capture-closing``: the paper's capture with the drawstring reeled in from the first
    contact (1.82 s) at 10 m/s to 3 m: the mouth closes and the corner masses gather round the
    axis earlier than without it (closure 4.81 s in the paper's run), the line locks at
    1.82 + 25 / 10 s, and the net does not re-open (the paper's run re-opens at 6.24 s); the
    energy balance closes to 1e-4."""
    r = tethernet.run("capture-closing", out=tmp_path)
    ev = r.events
    assert ev["closing_started"] == pytest.approx(ev["first_contact"], abs=1e-12)
    assert ev["closing_locked"] == pytest.approx(ev["first_contact"] + (28.0 - 3.0) / 10.0,
                                                 abs=1e-3)
    assert ev["mouth_closed"] is not None and ev["closure"] < 4.81
    assert ev["reopen"] is None
    assert r.summary["energy_balance_error"] < 1e-4


def test_the_pulleys_friction_by_hand():
    """The 2 m square loop with pulley friction ``mu = 0.2`` (a square's corner turns the line
    by ``phi = pi / 2``: the capstan bound ``exp(mu phi) = 1.3691``) and its segments' natural
    lengths set to 1.95, 1.99, 1.98, 1.98 m (the drum at node 1 between the last and the
    first): with ``k_j = EA / lambda_j`` the elastic tensions are 5638.8, 1105.1, 2221.3,
    2221.3 N. At the pulley at node 2 the first segment's tension exceeds the bound on the
    second's, and the line slips into the first at ``(T_0 - 1.3691 T_1) / ((k_0 + k_1) tau)``
    = 18.478 m/s; at node 3 the third's exceeds it on the second's, 3.1969 m/s back; node 4's
    segments are equal. Each node is pulled by its own two segments' tensions."""
    model = _square(2.0, {"length": 7.9, "lock_length": 1.0, "pulley_friction": 0.2,
                          "slip_time": 1e-3})
    b = model.system.line_segment_block[0]
    assert np.allclose(model.y0[b: b + 4], 7.9 / 4, rtol=1e-15)  # the deployed proportions
    y = model.y0.copy()
    natural = np.array([1.95, 1.99, 1.98, 1.98])
    y[b: b + 4] = natural
    dydt = evaluate_rhs(model, 0.0, y)
    k = EA / natural
    te = k * (2.0 - natural)
    bound = math.exp(0.2 * math.pi / 2)
    w1 = (te[0] - bound * te[1]) / ((k[0] + k[1]) * 1e-3)
    w2 = -(te[2] - bound * te[1]) / ((k[1] + k[2]) * 1e-3)
    assert w1 == pytest.approx(18.478, rel=1e-4) and w2 == pytest.approx(-3.1969, rel=1e-4)
    assert np.allclose(dydt[b: b + 4], [w1, w2 - w1, -w2, 0.0], rtol=1e-9, atol=1e-12)
    pos = model.y0[:12].reshape(4, 3)
    force = dydt[12:24].reshape(4, 3) * 0.5
    for node in range(4):  # segment node-1 -> node and node -> node+1
        back, ahead = pos[node - 1] - pos[node], pos[(node + 1) % 4] - pos[node]
        expected = (te[node - 1] * back / np.linalg.norm(back)
                    + te[node] * ahead / np.linalg.norm(ahead))
        assert np.allclose(force[node], expected, rtol=1e-12)


def _reeled_loop(tmp_path, slip_time: float, integrator: dict | None = None, name="run"):
    """The spinning 2 m square loop (2 rad/s) reeled in at 1 m/s from 0.05 s to 5 m over
    pulleys with ``mu = 0.3``, no damping (the capstan bound is the elastic tension's)."""
    model = _square(2.0, {"length": 7.8, "lock_length": 5.0, "rate": 1.0, "material": "cord",
                          "trigger": "time", "delay": 0.05, "pulley_friction": 0.3,
                          "slip_time": slip_time}, duration=2.5, interval=0.01,
                    integrator=integrator)
    pos = model.y0[:12].reshape(4, 3)
    vel = model.y0[12:24].reshape(4, 3)
    vel += 2.0 * np.stack([-pos[:, 1], pos[:, 0], 0 * pos[:, 0]], axis=1)
    r = runner.run_model(model, tmp_path / name)
    x = r.node_position
    u = [x[:, (j + 1) % 4] - x[:, j] for j in range(4)]
    u = [v / np.linalg.norm(v, axis=1)[:, None] for v in u]
    # the bound exp(mu phi) at the pulleys of nodes 2, 3, 4 (between segments p - 1 and p)
    bound = np.stack([np.exp(0.3 * np.arccos(np.clip(np.sum(u[p - 1] * u[p], axis=1), -1, 1)))
                      for p in (1, 2, 3)], axis=1)
    return r, bound


def _excess(r, bound):
    """How far each pulley's tensions go past the capstan bound (N; <= 0 within it)."""
    t = r.line_tension
    return np.maximum(t[:, :3] - bound * t[:, 1:], t[:, 1:] - bound * t[:, :3])


@pytest.mark.parametrize("method", ["dopri5", "semi-implicit"])
def test_a_loop_reeled_in_over_pulleys_with_friction(tmp_path, method):
    """The spinning loop of the test above reeled in over pulleys with Coulomb friction
    (``mu = 0.3``), the drum at node 1 taking the line in from its two segments. Coulomb's
    bound: at every pulley and sample the tensions on either side are within ``exp(mu phi)``
    of each other (``phi`` the corner's turn, measured), to 0.5 % of the peak tension with a
    slip time of 1e-4 s (0.23 % measured: the regularised slip lags by about ``tau dT/dt``,
    and ten times that at 1e-3 s); and the line slips, at the bound, at the pulleys beside the
    drum for a quarter of the run or more. The forces are internal and along the segments:
    the momentum stays (1e-12) and the angular momentum (1e-9); the energy balance, the
    slip's dissipation booked with the damping's and the winch's work as external, to 1e-9
    (the semi-implicit method's, at a 2e-5 s step, 1e-3)."""
    semi = {"method": "semi-implicit", "semi_implicit": {"time_step": 2e-5}}
    r, bound = _reeled_loop(tmp_path, 1e-4, semi if method == "semi-implicit" else None)
    tension = r.line_tension
    assert tension.shape == (len(r.time), 4) and tension.max() > 10.0
    excess = _excess(r, bound)
    assert excess.max() < 5e-3 * tension.max()
    taut = np.all(tension > 0.0, axis=1)
    ratio = np.log(tension[taut, :3] / tension[taut, 1:]) / np.log(bound[taut])
    slipping = np.abs(ratio) > 0.99  # at the bound, either way
    assert slipping[:, 0].mean() > 0.25 and slipping[:, 2].mean() > 0.25
    m = 0.5
    p = r.momentum
    assert np.max(np.abs(p - p[0])) < 1e-12 * 4 * m * 2.9
    x = r.node_position
    h = (m * np.cross(x - x.mean(axis=1, keepdims=True), r.node_velocity)).sum(axis=1)
    assert np.max(np.abs(h - h[0])) < 1e-9 * abs(h[0, 2])
    assert r.summary["energy_balance_error"] < (1e-3 if method == "semi-implicit" else 1e-9)
    assert r.energy[-1, 3] > 0.0  # the slip dissipated (no damping here)
    if method == "dopri5":  # the bound's lag converges with the slip time
        slower, slower_bound = _reeled_loop(tmp_path, 1e-3, name="slower")
        assert 5.0 < _excess(slower, slower_bound).max() / excess.max() < 20.0
