"""The threads' damping as a Runge-Kutta-Chebyshev sub-flow (``integrator.method =
"dopri5-rkc"``, kernels/steppers/rkc.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.polynomial import chebyshev

import tethernet
from tethernet.kernels import kernel
from tethernet.kernels.refs import reference
from tethernet.kernels.steppers import rkc as damping
from tethernet.kernels.layout import energy_offset
from tethernet.kernels.state import net_parts, new_damping
from tethernet.model.scenario import ScenarioError
from tethernet.model.system import assemble
from tethernet.drivers.buffers import new_stepper

pytestmark = pytest.mark.slow  # the dopri5-rkc damping sub-flow: its own compilation and whole runs


# entries for the tests: the sub-flow's kernels take the model's tuples, so they have no
# Python wrapper of their own (tethernet.kernels.kernel); they take references to the tuples
# (tethernet.kernels.refs)
@kernel(entry=True)
def damping_substep(tail, head, ended, y, energy_at, system, damp, parallel):
    return damping.damping_substep(tail, head, ended, y, energy_at, system, damp, parallel)


@kernel(entry=True)
def run_prepare(parallel, tail, head, ended, pos, system, damp):
    return damping.run_prepare(parallel, tail, head, ended, pos, system, damp)


@kernel(entry=True)
def run_stage(parallel, first, system, damp, a, b, h, keep, mu, nu, mut, gam):
    damping.run_stage(parallel, first, system, damp, a, b, h, keep, mu, nu, mut, gam)


def _stability_polynomial(s, z):
    """``R(z) = a_s + b_s T_s(w0 + w1 z)``, ``b_s = T_s''(w0) / T_s'(w0)^2``,
    ``a_s = 1 - b_s T_s(w0)``: the damped RKC2 polynomial (Sommeijer et al. 1998)."""
    c = np.zeros(s + 1)
    c[s] = 1.0
    w0 = 1.0 + damping.RKC_DAMPING / s**2
    d1 = chebyshev.chebval(w0, chebyshev.chebder(c, 1))
    d2 = chebyshev.chebval(w0, chebyshev.chebder(c, 2))
    w1 = d1 / d2
    b = d2 / d1**2
    a = 1.0 - b * chebyshev.chebval(w0, c)
    return a + b * chebyshev.chebval(w0 + w1 * z, c)


def _two_nodes(stretch=1e-3, v_rel=0.3, beta=5.5504e-4, k=2.1991e5, m=(0.01, 0.02)):
    """A model of one thread along x between two free nodes (no contact, no gravity)."""
    s = tethernet.load_scenario("free-flight", {"net.nodes_per_side": 2,
                                                "integrator.method": "dopri5-rkc"})
    model = assemble(s)
    sys = model.system._replace(
        node_count=2, node_mass=np.array(m, float), node_inverse_mass=1.0 / np.array(m, float),
        node_radius=np.full(2, 0.01),
        thread_i=np.array([0], np.uint32), thread_j=np.array([1], np.uint32),
        thread_rest_length=np.array([1.0]), thread_stiffness=np.array([k]), beta=beta,
        slots_per_node=0, **net_parts(2, np.array([0]), np.array([1])))
    y = np.zeros(6 * 2 + 4)
    y[3] = 1.0 + stretch
    y[6:9] = [0.0, 0.1, 0.0]
    y[9:12] = [v_rel, 0.1, 0.0]
    return sys, y


def _scratch(sys):
    return new_damping(sys.node_count, len(sys.thread_i), len(sys.thread_class))


def _substep(sys, y, tau, parallel=None):
    n = sys.node_count
    return damping_substep(0.0, tau, 0.0, y, energy_offset.py_func(n, sys.slots_per_node),
                           reference(sys), reference(_scratch(sys)), parallel)


@pytest.mark.parametrize("s", [2, 3, 7, 20, 60])
def test_stability_interval(s):
    """``rkc_parameters`` gives the interval on which ``|R| <= 1`` (its end is where
    ``T_s = -1``); past it ``|R|`` grows beyond one. The stiff part (beyond a fifth of the
    interval) is damped at least twofold from four stages on (0.75 with two)."""
    _, _, length = damping.rkc_parameters(s)
    z = -np.linspace(0.0, length, 20001)
    r = np.abs(_stability_polynomial(s, z))
    assert r.max() <= 1.0 + 1e-12
    assert r[z < -0.2 * length].max() < (0.5 if s >= 4 else 0.75)
    assert abs(_stability_polynomial(s, -1.5 * length)) > 1.0
    assert 0.37 * s * s < length < 0.47 * s * s
    assert damping.rkc_stages(length * 0.999) <= s
    assert damping.rkc_parameters(damping.rkc_stages(length * 1.001))[2] >= length * 1.001


def test_one_thread_matches_the_exact_decay():
    """One stretched thread at fixed positions: the relative velocity along it decays as
    ``exp(-beta k (1/m_i + 1/m_j) tau)`` (the clip not reached), the transverse velocity and
    the momentum are untouched, and the kinetic energy lost is booked as dissipation. Second
    order: halving ``tau`` cuts the one-step error about eightfold."""
    sys, y0 = _two_nodes()
    m_i, m_j = sys.node_mass
    rate = sys.beta * sys.thread_stiffness[0] * (1 / m_i + 1 / m_j)
    errors = []
    for tau in (0.4 / rate, 0.2 / rate, 0.1 / rate):
        y = y0.copy()
        evaluations = _substep(sys, y, tau)
        assert evaluations >= 2
        v = y[6:12].reshape(2, 3)
        v_rel = v[1, 0] - v[0, 0]
        errors.append(abs(v_rel / 0.3 - math.exp(-rate * tau)))
        np.testing.assert_allclose(v[:, 1], 0.1, rtol=0, atol=1e-15)
        p0 = m_j * 0.3
        assert m_i * v[0, 0] + m_j * v[1, 0] == pytest.approx(p0, rel=1e-13)
        ke0 = 0.5 * m_i * 0.01 + 0.5 * m_j * (0.09 + 0.01)
        ke1 = 0.5 * float(np.sum(sys.node_mass[:, None] * v**2))
        assert y[-4] == pytest.approx(ke0 - ke1, rel=1e-12)
        assert y[-4] > 0.0
    assert errors[0] < 1.5e-2
    assert 6.0 < errors[0] / errors[1] < 10.0 and 6.0 < errors[1] / errors[2] < 10.0


def test_stiff_mode_is_damped_not_amplified():
    """``tau`` far beyond the explicit bound (``tau * rate = 1e4``): the stages adapt to the
    spectral radius and the relative velocity is damped (the exact flow removes it)."""
    sys, y = _two_nodes()
    rate = sys.beta * sys.thread_stiffness[0] * (1 / sys.node_mass[0] + 1 / sys.node_mass[1])
    evaluations = _substep(sys, y, 1e4 / rate)
    v = y[6:12].reshape(2, 3)
    assert abs(v[1, 0] - v[0, 0]) < 0.5 * 0.3
    assert 100 < evaluations < 400


def test_clip_keeps_tension_non_negative():
    """A stretched thread closing fast (``beta v_r < -(l - l0)``): the damping is clipped at
    ``-k (l - l0)``, so the total tension is zero, not compressive, and the velocities change
    by the clipped impulse exactly, ``k (l - l0) tau`` (Eq. 3)."""
    stretch = 1e-4
    sys, y = _two_nodes(stretch=stretch, v_rel=-5.0)
    k = sys.thread_stiffness[0]
    assert sys.beta * k * -5.0 < -k * stretch
    tau = 1e-6
    _substep(sys, y, tau)
    v = y[6:12].reshape(2, 3)
    impulse = k * stretch * tau
    # the clipped force pushes the nodes apart: -k s e on node i, +k s e on node j
    assert v[0, 0] == pytest.approx(-impulse / sys.node_mass[0], rel=1e-12)
    assert v[1, 0] == pytest.approx(-5.0 + impulse / sys.node_mass[1], rel=1e-12)


def test_slack_threads_are_left_alone():
    sys, y = _two_nodes(stretch=-1e-3, v_rel=2.0)
    before = y.copy()
    assert _substep(sys, y, 1e-3) == 0
    np.testing.assert_array_equal(y, before)


def test_random_net_conserves_momenta():
    """A crumpled 11 x 11 net with random velocities: one sub-step at the stiff limit keeps the
    linear and angular momentum (central pair forces at fixed positions) and only removes
    kinetic energy, which it books as the threads' dissipation."""
    rng = np.random.default_rng(7)
    s = tethernet.load_scenario("free-flight", {"net.nodes_per_side": 11,
                                                "integrator.method": "dopri5-rkc"})
    model = assemble(s)
    sys = model.system
    n = sys.node_count
    y = model.y0.copy()
    pos = y[: 3 * n].reshape(n, 3)
    pos *= 1.0 + 0.01 * rng.random((n, 1))      # stretch most threads
    y[3 * n: 6 * n] = rng.normal(size=3 * n)
    vel = y[3 * n: 6 * n].reshape(n, 3)
    m = sys.node_mass[:, None]
    p0 = (m * vel).sum(axis=0)
    l0 = (m * np.cross(pos, vel)).sum(axis=0)
    ke0 = 0.5 * float((m * vel**2).sum())
    e_at = energy_offset.py_func(n, sys.slots_per_node)
    assert _substep(sys, y, 1e-4) >= 5
    vel = y[3 * n: 6 * n].reshape(n, 3)
    np.testing.assert_allclose((m * vel).sum(axis=0), p0, rtol=0, atol=1e-12 * np.abs(p0).max())
    np.testing.assert_allclose((m * np.cross(pos, vel)).sum(axis=0), l0, rtol=0,
                               atol=1e-11 * np.abs(l0).max())
    ke1 = 0.5 * float((m * vel**2).sum())
    assert 0.0 < ke0 - ke1 == pytest.approx(y[e_at], rel=1e-10)


def _crumpled_net(nodes_per_side, seed, stretched=0.5):
    """A net with random velocities, about ``stretched`` of its threads stretched (positions
    scattered around the deployed ones)."""
    rng = np.random.default_rng(seed)
    s = tethernet.load_scenario("free-flight", {"net.nodes_per_side": nodes_per_side,
                                                "initial.fold": 1.0,
                                                "integrator.method": "dopri5-rkc"})
    model = assemble(s)
    sys = model.system
    n = sys.node_count
    y = model.y0.copy()
    mesh = np.min(sys.thread_rest_length)
    y[: 3 * n] += (0.02 * mesh * rng.normal(size=(n, 3))).ravel()
    y[3 * n: 6 * n] = rng.normal(size=3 * n)
    taut = np.linalg.norm(y[3 * sys.thread_j[:, None] + np.arange(3)]
                          - y[3 * sys.thread_i[:, None] + np.arange(3)], axis=1)
    assert 0.2 < np.mean(taut > sys.thread_rest_length) < 0.8
    return sys, y


def test_parts_give_the_forces_of_all_threads_at_once():
    """The sub-flow's first stage, part by part (each part's own threads and its ends of those
    it shares, on its own nodes, in its own numbering), gives ``F_0 = M^-1 sum_p d_p e_p`` of
    the plain all-threads sum to rounding, on every pulled node, serial and on all cores; the
    nodes no stretched thread pulls are not in the sub-flow."""
    sys, y = _crumpled_net(21, 3)
    n = sys.node_count
    pos = y[: 3 * n].reshape(n, 3)
    vel = y[3 * n: 6 * n].reshape(n, 3)
    # the plain sum over every thread
    d_ij = pos[sys.thread_j] - pos[sys.thread_i]
    length = np.linalg.norm(d_ij, axis=1)
    e = d_ij / length[:, None]
    stretch = length - sys.thread_rest_length
    vr = np.einsum("pc,pc->p", vel[sys.thread_j] - vel[sys.thread_i], e)
    k = sys.thread_stiffness
    d = np.where(stretch > 0, np.maximum(sys.beta * k * vr, -k * stretch), 0.0)
    force = np.zeros((n, 3))
    np.add.at(force, sys.thread_i, d[:, None] * e)
    np.add.at(force, sys.thread_j, -d[:, None] * e)
    expected = force / sys.node_mass[:, None]
    pulled = np.zeros(n, bool)
    pulled[sys.thread_i[stretch > 0]] = True
    pulled[sys.thread_j[stretch > 0]] = True
    scale = np.abs(expected).max()
    for parallel in (None, True):
        scratch = _scratch(sys)
        rows, _ = run_prepare(parallel, 0.0, 1e-6, 0.0, pos, reference(sys), reference(scratch))
        assert rows >= np.count_nonzero(stretch > 0)
        numbers = np.concatenate([
            np.arange(damping._first_number(k, n), damping._first_number(k, n) + count)
            for k, count in enumerate(scratch.node_count)])
        nodes = scratch.node[numbers]
        np.testing.assert_array_equal(np.sort(nodes), np.flatnonzero(pulled))
        scratch.buf[0, numbers] = vel[nodes]
        run_stage(parallel, True, reference(sys), reference(scratch), 3, 4, 1e-6, 0.0, 0.0, 0.0,
                  1.0, 0.0)
        np.testing.assert_allclose(scratch.buf[1, numbers], expected[nodes], rtol=0,
                                   atol=1e-12 * scale)
        np.testing.assert_array_equal(np.abs(expected[~pulled]), 0.0)


def test_parallel_substep_is_the_serial_one_bit_for_bit():
    """The whole sub-step on all cores (``integrator.parallel``) is the serial one, bit for
    bit: the parts, not the cores, fix every sum's order. Nodes no stretched thread pulls keep
    their velocities exactly."""
    sys, y = _crumpled_net(41, 5)
    n = sys.node_count
    results = []
    for parallel in (None, True):
        y1 = y.copy()
        evaluations = _substep(sys, y1, 2e-4, parallel)
        assert evaluations >= 10
        results.append(y1)
    np.testing.assert_array_equal(results[0], results[1])
    pos = y[: 3 * n].reshape(n, 3)
    length = np.linalg.norm(pos[sys.thread_j] - pos[sys.thread_i], axis=1)
    taut = length > sys.thread_rest_length
    pulled = np.zeros(n, bool)
    pulled[sys.thread_i[taut]] = True
    pulled[sys.thread_j[taut]] = True
    assert not pulled.all()
    v0 = y[3 * n: 6 * n].reshape(n, 3)
    v1 = results[0][3 * n: 6 * n].reshape(n, 3)
    np.testing.assert_array_equal(v1[~pulled], v0[~pulled])
    assert (v1[pulled] != v0[pulled]).any(axis=1).all()


def test_method_is_validated():
    with pytest.raises(ScenarioError, match="integrator.method.*dopri5-rkc"):
        tethernet.load_scenario("capture", {"integrator.method": "rkc"})


def test_stepper_has_scratch_only_when_split():
    split = assemble(tethernet.load_scenario("capture", {"integrator.method": "dopri5-rkc"}))
    plain = assemble(tethernet.load_scenario("capture"))
    assert new_stepper(split).damp.buf.shape == (5, split.node_count, 3)
    assert new_stepper(plain).damp.buf.size == 0


# -- whole runs ------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def deployment_rkc(tmp_path_factory):
    return tethernet.run("deployment", {"integrator.method": "dopri5-rkc"},
                         out=tmp_path_factory.mktemp("deployment-rkc"))


def test_deployment_conservation(deployment_rkc, symmetry):
    """The paper's deployment with the split damping: momentum conserved (the sub-flow's
    pair forces are internal), the energy balance closed (its dissipation is booked as the
    kinetic energy it removes), and the square's symmetry kept to the method's accuracy.

    The symmetry is not asserted to rounding over the run: the sub-flow sums each node's
    threads part by part (parts by node index, which no mirror maps onto themselves), and the
    snaps amplify those roundings chaotically, to different figures on different CPUs (3.4e-6
    m through 2.0 s on an Intel Xeon, 3.9e-4 m on an AMD EPYC). A single sub-step is mirror
    symmetric to rounding (:func:`test_substep_is_mirror_symmetric`); the run stays within
    the 1 cm to which it matches dopri5 (:func:`test_deployment_against_dopri5`)."""
    s = deployment_rkc.summary
    assert s["status"] == "complete"
    assert s["momentum_drift"] < 1e-10
    assert s["energy_balance_error"] < 1e-4
    assert s["damping_evaluations"] > 2 * s["steps_accepted"]
    err = symmetry["mirror_error"](deployment_rkc.node_position, 6)
    for op, e in err.items():
        assert e.max() < 1e-2, (op, e.max())


@pytest.mark.parametrize("op", ["x", "y", "d"])
def test_substep_is_mirror_symmetric(deployment_rkc, symmetry, op):
    """One damping sub-step from an exactly mirror-symmetric state of the deployed net (the
    run's state at 1.2 s averaged with its image, which addition's commutativity makes
    exactly symmetric, then stretched by 1 %) is symmetric to rounding: the parts change the
    order of each node's sum, nothing else. Machine-independent: one step, no chaos to amplify
    it."""
    from tethernet.model.system import assemble

    model = assemble(tethernet.load_scenario("deployment", {"integrator.method": "dopri5-rkc"}))
    sys, n = model.system, model.node_count
    row = int(np.searchsorted(deployment_rkc.time, 1.2))
    m = {"x": np.diag([-1.0, 1.0, 1.0]), "y": np.diag([1.0, -1.0, 1.0]),
         "d": np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])}[op]
    perm = [symmetry["node_image"](i, op, 6) for i in range(n)]
    pos = deployment_rkc.node_position[row]
    vel = deployment_rkc.node_velocity[row]
    # stretched by 1 % about the axis of the mirrors (which keeps the symmetry exact), so that
    # the threads near their rest length are taut and the sub-step damps whatever the
    # chaotic run's state at 1.2 s on this CPU
    pos = 1.01 * (0.5 * (pos + pos[perm] @ m.T))
    vel = 0.5 * (vel + vel[perm] @ m.T)
    y = model.y0.copy()
    y[: 3 * n] = pos.ravel()
    y[3 * n: 6 * n] = vel.ravel()
    assert _substep(sys, y, 1e-4) > 0
    v = y[3 * n: 6 * n].reshape(n, 3)
    assert np.abs(v - vel).max() > 1e-6  # the threads were stretched: the step did damp
    assert np.abs(v[perm] @ m.T - v).max() < 1e-12 * np.abs(v).max()


def test_deployment_against_dopri5(deployment_rkc, deployment_run):
    """Against plain dopri5 at the same tolerances: the same run to 1 cm on the 5 m net over
    2.5 s (measured 6e-3 m; dopri5's own error is 9e-5 m), the corner threads' snap at the
    same sample, the dissipated energy to 0.1 % (measured 1e-4), in about a third of the
    steps. The gap is the splitting's: an overdamped thread's slow relaxation (rate 1/beta) is
    a balance of its elastic and damping forces, which the split method resolves only once
    ``h beta k / m`` is small (docs/notes.md)."""
    a, b = deployment_run, deployment_rkc
    np.testing.assert_array_equal(a.time, b.time)
    dr = np.linalg.norm(a.node_position - b.node_position, axis=2).max()
    assert dr < 1e-2
    snap_a = np.flatnonzero(a.node_thread_force_peak[:, 36] > 100.0)[0]
    snap_b = np.flatnonzero(b.node_thread_force_peak[:, 36] > 100.0)[0]
    assert snap_a == snap_b
    assert b.energy[-1, 3] == pytest.approx(a.energy[-1, 3], rel=1e-3)
    assert b.summary["steps_accepted"] < 0.5 * a.summary["steps_accepted"]


def test_snap_onset_is_corrected(tmp_path):
    """Two masses closing a slack thread's last millimetre at 1.5 m/s: the damping force jumps
    to ``beta k v_r`` at the snap. Damped for the part of the step after the snap (and the
    step held to the snap's error), the split run's relative speed stays within 2 % of the
    initial speed of the exact one (scipy at 1e-12) through the snap and the overdamped
    recoil, and the energy balance closes to 1e-3 (measured 1.3e-4)."""
    from scipy.integrate import solve_ivp

    from tethernet import runner
    from tethernet.model.net import Net

    m1, m2, k, beta, v, gap = 6.8e-3, 0.5, 8.8e5, 5.5504e-4, 1.5, 1e-3
    net = Net(nodes_per_side=1, node_count=2, thread_i=np.array([0]), thread_j=np.array([1]),
              thread_rest_length=np.array([1.0]), thread_stiffness=np.array([k]),
              thread_mass=np.zeros(1), node_mass=np.array([m1, m2]),
              node_material=("kevlar", "kevlar"), node_radius=np.array([0.01, 0.04]),
              deployed_position=np.zeros((2, 3)), is_net_node=np.array([True, True]))
    mu = m1 * m2 / (m1 + m2)

    def f(t, y):
        x, xd = y
        return [xd, -max(k * (x + beta * xd), 0.0) / mu if x > 0 else 0.0]

    dur = 2e-3
    ref = solve_ivp(f, (0, dur), [-gap, v], rtol=1e-12, atol=1e-14, dense_output=True,
                    max_step=dur / 20000)
    s = tethernet.load_scenario({"name": "snap", "duration": dur, "net": {"beta": beta},
                                 "contact": {"self_contact": False},
                                 "integrator": {"method": "dopri5-rkc"},
                                 "output": {"interval": dur / 8}})
    pos = np.array([[0.0, 0.0, 0.0], [1.0 - gap, 0.0, 0.0]])
    vel = np.array([[-v * m2 / (m1 + m2), 0, 0], [v * m1 / (m1 + m2), 0, 0]])
    r = runner.run_model(assemble(s, net=net, state=(pos, vel)), tmp_path)
    rel = r.node_velocity[:, 1, 0] - r.node_velocity[:, 0, 0]
    assert np.max(np.abs(rel - ref.sol(r.time)[1])) < 0.02 * v
    assert r.summary["energy_balance_error"] < 1e-3
