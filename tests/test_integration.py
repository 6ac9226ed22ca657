"""Time integration and conservation laws of whole runs (docs/model.md §5, 10, 11, 12, 13)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tethernet import runner
from tethernet.drivers.buffers import evaluate_rhs
from tethernet.model.net import Net
from tethernet.model.scenario import load_scenario
from tethernet.model.system import assemble
from tethernet.report import claims, measure


def total_momentum(r):
    return np.einsum("n,snk->sk", r.net["node_mass"], r.node_velocity)


def angular_momentum_about_com(r):
    m = r.net["node_mass"]
    pos, vel = r.node_position, r.node_velocity
    com = np.einsum("n,snk->sk", m, pos) / m.sum()
    return np.einsum("n,snk->sk", m, np.cross(pos - com[:, None, :], vel))


# -- free flight ----------------------------------------------------------------------------

def test_free_flight_linear_momentum(free_flight_run):
    """docs/model.md §5/11: no external force: total linear momentum is conserved (to 1e-10
    relative),
    in the recorded series, from the node velocities, and in the summary's momentum_drift."""
    r = free_flight_run
    assert r.status == "complete"
    p = total_momentum(r)
    p0 = np.linalg.norm(p[0])
    assert p0 > 0.1
    assert np.max(np.linalg.norm(p - p[0], axis=1)) / p0 < 1e-10
    np.testing.assert_allclose(r.momentum, p, rtol=1e-12, atol=1e-12 * p0)
    assert r.summary["momentum_drift"] < 1e-10


def test_free_flight_angular_momentum(free_flight_run):
    """docs/model.md §11: the spinning net's angular momentum about its centre of mass is conserved
    (central, internal thread forces), to 1e-8 relative."""
    r = free_flight_run
    L = angular_momentum_about_com(r)
    L0 = np.linalg.norm(L[0])
    assert L0 > 10.0  # 2 rad/s about the normal
    assert np.max(np.linalg.norm(L - L[0], axis=1)) / L0 < 1e-8


def test_free_flight_threads_work(free_flight_run):
    """The spin stretches the threads (centrifugal load), so the run is not trivially
    force-free: tensions are non-zero and damping dissipates a little energy; the balance
    kinetic + elastic + dissipated = initial closes to 1e-6."""
    r = free_flight_run
    assert r.thread_tension.max() > 1.0
    assert r.energy[-1, 3] > 0.0
    assert r.summary["energy_balance_error"] < 1e-6


def test_free_flight_undamped_conserves_energy(free_flight_undamped_run):
    """docs/model.md §11: without thread damping (net.beta = 0) the mechanical energy (kinetic +
    thread elastic) is conserved, and nothing is recorded as dissipated."""
    r = free_flight_undamped_run
    e = r.energy
    assert np.all(e[:, 3] == 0.0) and np.all(e[:, 4] == 0.0)
    mech = e[:, 0] + e[:, 1]
    assert e[:, 1].max() > 1e-4  # the threads do store energy
    assert np.max(np.abs(mech - mech[0])) / mech[0] < 1e-8
    assert r.summary["energy_balance_error"] < 1e-8
    L = angular_momentum_about_com(r)
    assert np.max(np.linalg.norm(L - L[0], axis=1)) / np.linalg.norm(L[0]) < 1e-8


# -- deployment -----------------------------------------------------------------------------

def test_deployment_energy_and_momentum(deployment_run):
    """docs/model.md §11: the deployment closes its energy balance (kinetic + elastic + dissipated =
    initial, 0 g) to 1e-4, and its linear momentum drifts less than 1e-10."""
    r = deployment_run
    s = r.summary
    assert s["status"] == "complete"
    assert s["simulated_time_s"] == pytest.approx(2.5)
    assert s["energy_balance_error"] < 1e-4
    assert s["momentum_drift"] < 1e-10
    assert r.energy[-1, 3] > 0.1 * r.energy[0, 0]  # the threads' damping did real work


def test_deployment_corner_threads_taut_at_0_3604(deployment_run):
    """docs/model.md §12: every thread is slack until the corner threads become taut at t = 0.3604 s
    (root of 6 t^2 + 2 t - 1.5 = 0); then the corner masses are pulled (the snap is over in
    well under a sample interval, so it shows in node_thread_force_peak, the maximum since
    the previous sample)."""
    r = deployment_run
    t = r.time
    t_taut = (-2 + math.sqrt(4 + 36)) / 12
    assert t_taut == pytest.approx(0.3604, abs=1e-4)
    before = t < t_taut - 1e-6
    assert np.all(r.thread_tension[before] == 0.0)
    assert np.all(r.node_thread_force_peak[before] == 0.0)
    after = np.flatnonzero(t > t_taut)[0]          # the sample that covers the snap
    assert t[after] - t_taut < 1e-3
    assert np.all(r.node_thread_force_peak[after, 36:40] > 100.0)
    assert np.all(r.node_thread_force_peak[after, [0, 5, 30, 35]] > 100.0)
    assert np.all(r.node_thread_force_peak[after, 7] == 0.0)  # inner node 8 not yet


def test_deployment_symmetry(deployment_run, symmetry):
    """docs/model.md §11: the start is symmetric under x -> -x, y -> -y and x <-> y, so mirrored
    nodes keep mirrored coordinates, up to accumulated rounding: to 1e-6 m through 2.0 s (in fact
    bit-exact until about 1.3 s), and to 2e-5 m over the whole 2.5 s (the threads' snaps
    amplify rounding; measured 7e-7 to 5e-6 m at 2.5 s, depending on the build)."""
    r = deployment_run
    err = symmetry["mirror_error"](r.node_position, 6)
    early = r.time <= 2.0
    for op, e in err.items():
        assert e[early].max() < 1e-6, (op, e[early].max())
        assert e.max() < 2e-5, (op, e.max())
    # the paper's groups (Fig. 6): 1, 6, 31, 36 and 8, 11, 26, 29, and the corner masses
    p = r.node_position
    for group in ([1, 6, 31, 36], [8, 11, 26, 29], [37, 38, 39, 40]):
        idx = np.array(group) - 1
        absxy = np.abs(p[:, idx, :2])
        np.testing.assert_allclose(absxy[early], np.repeat(absxy[early, :1, :1], 4, 1)
                                   .repeat(2, 2), atol=1e-6)
        np.testing.assert_allclose(p[early][:, idx, 2], np.repeat(p[early][:, idx[:1], 2], 4, 1),
                                   atol=1e-6)


@pytest.fixture(scope="module")
def deployment_measured(deployment_run):
    """The validation report's measurement of the deployment (tethernet.report.measure)."""
    return measure.deployment(measure.Inputs(deployment=deployment_run))


@pytest.mark.parametrize("claim", [c for c in claims.CLAIMS
                                   if c.section == "deployment" and not c.no_verdict],
                         ids=lambda c: c.id)
def test_deployment_reproduces_the_paper(deployment_measured, claim):
    """docs/model.md §13, with the validation report's claims and tolerances
    (tethernet.report.claims): the first tension peak on nodes 37 and 1 at 0.36 s, a second peak on
    node 1, tension then
    reaching node 8 and then node 15, the symmetric groups staying symmetric."""
    got = {c.name: deployment_measured[c.name] for c in claim.checks}
    assert claims.outcome(claim, deployment_measured) == claims.REPRODUCED, got


def test_thread_force_peak_holds_the_maximum(deployment_run):
    """node_thread_force_peak is the maximum since the previous sample: never below the
    sample."""
    r = deployment_run
    peak = r.node_thread_force_peak
    assert np.all(peak >= r.node_thread_force - 1e-9 * r.node_thread_force.max())


def test_thread_force_peak_only_where_recorded(tmp_path):
    """The peak-hold of the thread force (a pass over the threads per accepted step) runs only
    where ``output.record`` asks for it; leaving it out changes nothing else of the run."""
    base = {"duration": 0.5, "output.interval": 0.05}
    every = runner.run("deployment", overrides=base, out=tmp_path / "all")
    some = runner.run("deployment", overrides={**base, "output.record": ["node_position"]},
                      out=tmp_path / "some")
    assert "node_thread_force_peak" in every.sample_names
    assert "node_thread_force_peak" not in some.sample_names
    for key in ("steps_accepted", "steps_rejected", "rhs_evaluations"):
        assert some.summary[key] == every.summary[key]
    np.testing.assert_array_equal(some.node_position, every.node_position)
    assert np.max(every.node_thread_force_peak) > 0


@pytest.fixture(scope="module")
def deployment_half_second():
    return assemble(load_scenario("deployment", {"duration": 0.5}))


@pytest.fixture(scope="module")
def scipy_reference(deployment_half_second):
    """scipy's RK45 at rtol = atol = 1e-10 on the same right-hand side, sampled every 1 ms."""
    model = deployment_half_second
    n = model.node_count
    t_eval = np.linspace(0.0, 0.5, 501)
    sol = solve_ivp(lambda t, y: evaluate_rhs(model, t, y), (0.0, 0.5), model.y0,
                    method="RK45", rtol=1e-10, atol=1e-10, t_eval=t_eval)
    assert sol.status == 0
    return t_eval, sol.y[: 3 * n].T.reshape(len(t_eval), n, 3)


@pytest.mark.parametrize("tol, bound", [(None, 1e-5), (1e-10, 1e-8)])
def test_compiled_stepper_matches_scipy(scipy_reference, tmp_path, tol, bound):
    """docs/model.md §10: the compiled Dormand-Prince agrees with scipy's solve_ivp (RK45, rtol =
    atol = 1e-10) on the same right-hand side over 0.5 s of deployment (corner threads snapping at
    0.36 s): to 1e-5 m at the default tolerance 1e-6, to 1e-8 m at 1e-10."""
    t_ref, p_ref = scipy_reference
    over = {"duration": 0.5}
    if tol is not None:
        over.update({"integrator.dopri5.rtol": tol, "integrator.dopri5.atol": tol})
    model = assemble(load_scenario("deployment", over))
    r = runner.run_model(model, tmp_path)
    np.testing.assert_allclose(r.time, t_ref, atol=1e-12)
    assert np.max(np.abs(r.node_position - p_ref)) < bound
    assert np.max(np.abs(r.node_position[-1] - r.node_position[0])) > 0.5  # it did move


def test_evaluate_rhs_is_newton(deployment_half_second):
    """docs/model.md §5: dy/dt = (v, F / m) with F the thread forces (nothing else in 0 g without
    contact), checked at a stretched state against a direct computation."""
    model = deployment_half_second
    net = model.net
    n = net.node_count
    rng = np.random.default_rng(0)
    y = model.y0.copy()
    pos = net.deployed_position * 1.001 + rng.normal(scale=1e-4, size=(n, 3))
    vel = rng.normal(scale=0.1, size=(n, 3))
    y[: 3 * n] = pos.ravel()
    y[3 * n: 6 * n] = vel.ravel()
    dydt = evaluate_rhs(model, 0.0, y)
    force = np.zeros((n, 3))
    beta = model.system.beta
    for i, j, l0, k in zip(net.thread_i, net.thread_j, net.thread_rest_length,
                           net.thread_stiffness):
        d = pos[j] - pos[i]
        length = np.linalg.norm(d)
        e = d / length
        t = k * (length - l0) + beta * k * (vel[j] - vel[i]) @ e
        if length > l0 and t > 0:
            force[i] += t * e
            force[j] -= t * e
    np.testing.assert_allclose(dydt[: 3 * n], vel.ravel(), rtol=1e-15)
    np.testing.assert_allclose(dydt[3 * n: 6 * n].reshape(n, 3), force / net.node_mass[:, None],
                               rtol=1e-9, atol=1e-9 * np.abs(force / net.node_mass[:, None]).max())


def test_two_node_thread_oscillator(tmp_path):
    """An analytic check of the stepper and Eq. 3: two masses on one undamped thread at its
    rest length, pulled apart at relative speed v: the thread carries T = k (v / w) sin(w t),
    w = sqrt(k (1/m1 + 1/m2)), for half a period, then goes slack and the bodies separate at
    -v (elastic), momentum conserved throughout."""
    m1, m2, k, l0, v = 9.0478e-3, 0.51280, 2.1991e5, 1.0, 1.0
    net = Net(nodes_per_side=1, node_count=2, thread_i=np.array([0]), thread_j=np.array([1]),
              thread_rest_length=np.array([l0]), thread_stiffness=np.array([k]),
              thread_mass=np.zeros(1), node_mass=np.array([m1, m2]),
              node_material=("kevlar", "kevlar"), node_radius=np.array([0.01, 0.04]),
              deployed_position=np.zeros((2, 3)), is_net_node=np.array([True, True]))
    w = math.sqrt(k * (1 / m1 + 1 / m2))
    half = math.pi / w
    s = load_scenario({"name": "oscillator", "duration": 1.5 * half,
                       "net": {"beta": 0.0}, "contact": {"self_contact": False},
                       "integrator": {"dopri5": {"rtol": 1e-10, "atol": 1e-12}},
                       "output": {"interval": half / 200}})
    pos = np.array([[0.0, 0.0, 0.0], [l0, 0.0, 0.0]])
    vel = np.array([[-v * m2 / (m1 + m2), 0, 0], [v * m1 / (m1 + m2), 0, 0]])
    r = runner.run_model(assemble(s, net=net, state=(pos, vel)), tmp_path)
    t = r.time
    tension = r.thread_tension[:, 0]
    expected = np.where(t < half, k * v / w * np.sin(w * np.minimum(t, half)), 0.0)
    amp = k * v / w
    assert np.max(np.abs(tension - expected)) < 1e-5 * amp
    rel = r.node_velocity[:, 1, 0] - r.node_velocity[:, 0, 0]
    np.testing.assert_allclose(rel[t > 1.01 * half], -v, rtol=1e-6)
    p = total_momentum(r)
    np.testing.assert_allclose(p, 0.0, atol=1e-12)
