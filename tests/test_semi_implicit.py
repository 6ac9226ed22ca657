"""The fixed-step semi-implicit method (``integrator.method = "semi-implicit"``,
kernels/semi_implicit.py): its implicit friction by hand, and the laws its runs obey
(momentum, energy, symmetry, Coulomb's bound, single-impact restitution)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

import tethernet
from tethernet import calibration
from tethernet.drivers.buffers import time_step
from tethernet.kernels.steppers.verlet import contact_friction
from tethernet.model.scenario import ScenarioError, load_scenario
from tethernet.model.system import assemble
from tethernet.results import energy_total

pytestmark = pytest.mark.slow  # the semi-implicit stepper: its own compilation and whole runs

SEMI = {"integrator.method": "semi-implicit"}
# h, m, k_b, c_b of the hand checks: h k_b / m = 1e-3 * 1e8 * 1e-5 = 1, so the implicit
# stick denominator is 1 + (h/m) c + h^2 k / m = 2 without damping
H, M, KB = 1e-5, 0.01, 1e8
MU_S, MU_K, V_D = 0.3, 0.24, 1e-3


def _friction(fn, s=(0.0, 0.0, 0.0), v=(0.1, 0.0, 0.0), c=0.0):
    return np.array(contact_friction(H, M, KB, c, *s, *v, fn, MU_S, MU_K, V_D))


def test_implicit_friction_sticks_by_hand():
    """Stick (the trial force inside mu_s F_n): v+ = v / (1 + (h/m) c + h^2 k / m), s+ = h v+;
    with k s+ = 50 N against a bound of 300 N."""
    np.testing.assert_allclose(_friction(1000.0), [0.05, 0, 0, 5e-7, 0, 0], rtol=1e-14)
    damped = 0.1 / (1.0 + H / M * 206.0 + 1.0)
    np.testing.assert_allclose(_friction(1000.0, c=206.0), [damped, 0, 0, H * damped, 0, 0],
                               rtol=1e-14)


def test_implicit_friction_slides_at_mu_k_by_hand():
    """Slip (the 50 N trial beyond mu_s F_n = 3 N): the node slides at 0.1 m/s > v_d, so
    |F| = mu_k F_n = 2.4 N takes h |F| / m = 2.4e-3 m/s off its speed, and the bristle is at
    s_max = mu_k F_n / k_b along the sliding."""
    np.testing.assert_allclose(_friction(10.0), [0.1 - 2.4e-3, 0, 0, 2.4e-8, 0, 0], rtol=1e-14)


def test_implicit_friction_stops_a_slow_node_within_the_step():
    """A bristle deflected far beyond the bound (k s = 100 N against mu_s F_n = 3 N) on a
    node sliding at 1e-4 m/s (below v_d: mu_s): the bound would reverse the sliding within
    the step, so friction stops it (v+ = 0) with F = -m v / h = -0.1 N, inside the bound, and
    the bristle relaxes to s = -F / k_b."""
    out = _friction(10.0, s=(1e-6, 0.0, 0.0), v=(1e-4, 0.0, 0.0))
    np.testing.assert_allclose(out, [0, 0, 0, 1e-9, 0, 0], rtol=1e-14, atol=1e-20)


def test_time_step_rejected_for_adaptive_methods():
    with pytest.raises(ScenarioError, match="integrator.semi_implicit.time_step"):
        load_scenario("capture", {"integrator.semi_implicit.time_step": 1e-5})
    with pytest.raises(ScenarioError, match="integrator.semi_implicit.contact_resolution"):
        load_scenario("capture", {**SEMI, "integrator.semi_implicit.contact_resolution": 2.0})


def test_default_time_step_is_half_the_threads_bound():
    """1 / omega_max with omega_max^2 = max_i 2 sum_p k_p / m_i (Gershgorin): 7.2e-5 s for the
    paper's net, 4x shorter for the 0.25 m mesh of capture-large."""
    paper = assemble(load_scenario("capture", SEMI))
    sys = paper.system
    k = np.zeros(sys.node_count)
    np.add.at(k, sys.thread_i, sys.thread_stiffness)
    np.add.at(k, sys.thread_j, sys.thread_stiffness)
    assert time_step(paper) == pytest.approx(1 / math.sqrt(np.max(2 * k / sys.node_mass)),
                                                    rel=1e-12)
    assert time_step(paper) == pytest.approx(7.17e-5, rel=1e-2)
    large = assemble(load_scenario("capture-large", SEMI))
    assert time_step(large) == pytest.approx(1.79e-5, rel=1e-2)
    assert time_step(assemble(load_scenario("capture"))) == 0.0


# -- whole runs -------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def free_flight(tmp_path_factory):
    return tethernet.run("free-flight", overrides={**SEMI, "duration": 0.3},
                         out=tmp_path_factory.mktemp("si-free"))


def test_free_flight_conserves_momentum(free_flight):
    """No external force: Verlet's pair forces and the damping's central impulses conserve
    linear momentum to rounding, and angular momentum about the centre of mass to 1e-6."""
    r = free_flight
    assert r.status == "complete"
    step = time_step(assemble(load_scenario("free-flight", SEMI)))
    assert r.summary["time_step_s"] == pytest.approx(step, rel=1e-15)
    # 30 sample intervals of 0.01 s, each ending in a step cut to land on its sample
    assert r.summary["steps_accepted"] == 30 * math.ceil(0.01 / step)
    assert r.summary["momentum_drift"] < 1e-12
    m = r.net["node_mass"]
    pos, vel = r.node_position, r.node_velocity
    com = (m[None, :, None] * pos).sum(1) / m.sum()
    ang = (m[None, :, None] * np.cross(pos - com[:, None], vel)).sum(1)
    assert np.max(np.linalg.norm(ang - ang[0], axis=1)) / np.linalg.norm(ang[0]) < 1e-6
    assert r.thread_tension.max() > 1.0


@pytest.fixture(scope="module")
def deployment(tmp_path_factory):
    return tethernet.run("deployment", overrides=SEMI, out=tmp_path_factory.mktemp("si-dep"))


def test_deployment_symmetry_snap_and_path(deployment, symmetry, deployment_run):
    """The paper's deployment: the square's mirror symmetry to 1e-9 m through 1.2 s (then the
    threads' snaps amplify rounding, as with dopri5: measured bit-exact to 1.24 s, 2e-3 m at
    2.5 s), the corner threads snap taut at 0.3604 s as with dopri5, and the 5 m net ends
    within 3 cm of dopri5's (measured 2.2 cm at the worst node, a few mm at most; dopri5-rkc:
    6 mm)."""
    r = deployment
    assert r.status == "complete"
    assert r.summary["momentum_drift"] < 1e-12
    early = r.time <= 1.2
    for op, e in symmetry["mirror_error"](r.node_position, 6).items():
        assert e[early].max() < 1e-9, (op, e[early].max())
    t = r.time
    peak = r.node_thread_force_peak  # the snap is over within a sample interval
    assert np.all(peak[t < 0.3604 - 1e-4] == 0.0)
    assert np.all(peak[np.flatnonzero(t > 0.3604)[0], 36:40] > 100.0)
    assert np.max(np.linalg.norm(r.node_position[-1] - deployment_run.node_position[-1],
                                 axis=1)) < 0.03


def test_deployment_energy_balance_is_second_order(deployment, tmp_path):
    """The deployment's energy balance closes to 1.2e-2 at the default step (measured 9e-3,
    lost at the threads' snaps) and four times better at half the step: the error is the
    step's, O(h^2), not a bookkeeping gap."""
    e1 = deployment.summary["energy_balance_error"]
    half = time_step(assemble(load_scenario("deployment", SEMI))) / 2
    r = tethernet.run("deployment",
                      overrides={**SEMI, "integrator.semi_implicit.time_step": half},
                      out=tmp_path)
    e2 = r.summary["energy_balance_error"]
    assert e1 < 1.2e-2
    assert 3.0 < e1 / e2 < 5.0


@pytest.mark.parametrize("against", ["plane", "sphere"])
@pytest.mark.parametrize("speed", [0.5, 3.0])
def test_single_impact_restitution(speed, against):
    """A head-on Hunt-Crossley impact with the step set by the contact alone (4 samples): the
    restitution is the 1-DOF law's (root of ln((1 + a)/(1 - e a)) = (1 + e) a, a = 3/2 alpha_c
    v0) to 2.5 % at the default contact_resolution 0.25, and the error falls as h^2 (to 0.5 %
    at 0.1); the onset speed is the approach speed (the step is cut to begin the contact within
    onset_tolerance)."""
    errors = []
    for resolution in (0.25, 0.1):
        r = calibration.impact("hunt_crossley", speed, against=against,
                               method="semi-implicit", samples=4, resolution=resolution)
        assert r["v0_m_s"] == pytest.approx(speed, rel=1e-3)
        a = 1.5 * 0.05 * r["v0_m_s"]
        e = brentq(lambda e: math.log((1 + a) / (1 - e * a)) - (1 + e) * a, 0.0, 1.0,
                   xtol=1e-15)
        errors.append(abs(r["restitution"] - e) / e)
    assert errors[0] < 0.025
    assert errors[1] < 0.005
    assert errors[1] < errors[0] * (0.1 / 0.25) ** 2 * 1.5


def test_drag_coulomb_and_breakaway():
    """The friction bench: the implicit friction holds the node until the pull reaches
    mu_s F_n (to 1 %), then slides it at |F_t| = mu_k F_n, never beyond Coulomb's bound."""
    d = calibration.drag("bristle", 0.05, method="semi-implicit")
    assert d["breakaway_force_N"] == pytest.approx(d["mu_s_Fn"], rel=1e-2)
    assert d["sliding_force_N"] == pytest.approx(d["mu_k_Fn"], rel=1e-5)
    assert 0.99 < d["max_friction_ratio"] <= 1 + 1e-9


def test_capture_with_friction_balances_energy_and_bounds_friction(tmp_path):
    """The paper's capture with the damped bristle, 2.3 s (first contact 1.82 s): the first
    contact within 1 ms of dopri5's 1.8225 s (measured 1.8227 s; the snaps before it make it
    chaotic: a step 1e-9 longer or shorter gives 1.8225 or 1.8232 s); through the impacts,
    from 1.82 s on, the energy balance moves by less than 2.5e-3 of the initial energy
    (measured 1.3e-3, and 1.6e-3 without friction: the friction's impulses book what they
    remove; the deployment before has the step's own 1e-2,
    test_deployment_energy_balance_is_second_order); and |F_t| <= mu F_n at every sample."""
    r = tethernet.run("capture", overrides={**SEMI, "duration": 2.3,
                                            "contact.friction": "bristle"}, out=tmp_path)
    assert r.status == "complete"
    assert r.events["first_contact"] == pytest.approx(1.8225, abs=1e-3)
    assert r.summary["contact_count"] >= 8
    total = energy_total(r.energy)
    k = np.flatnonzero(r.time < 1.82)[-1]
    assert np.max(np.abs(total[k:] - total[k])) < 2.5e-3 * total[0]
    assert r.energy[-1, 4] > 0.1  # the contacts did dissipate
    touching = r.friction_state >= 0
    assert touching.any()
    ft = np.linalg.norm(r.friction_force, axis=2)
    assert np.all(ft[touching] <= r.friction_limit[touching] * (1 + 1e-9))


def test_step_beyond_the_stability_bound_is_refused_before_work(tmp_path):
    """A step far beyond the threads' stability bound (h omega_max = 14) would diverge or,
    worse, report garbage as complete: it is refused before any work, naming the bound."""
    bound = 2 * time_step(assemble(load_scenario("deployment", SEMI)))
    with pytest.raises(ScenarioError, match="integrator.semi_implicit.time_step = 0.001 s") as info:
        tethernet.run("deployment", overrides={**SEMI, "integrator.semi_implicit.time_step": 1e-3},
                      out=tmp_path)
    assert f"{bound:.4g} s" in str(info.value)
    assert not (tmp_path / "results.h5").exists()
