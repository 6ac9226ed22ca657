"""Large nets (the capture-large scenarios): the scaling code paths give the forces of the
simple all-pairs computation, and a 21 x 21 capture obeys the conservation laws."""

import numpy as np
import pytest

import tethernet
from tethernet.kernels.layout import bristle_offset
from tethernet.model.system import assemble, hertz_stiffness
from tethernet.drivers.buffers import evaluate_rhs

pytestmark = pytest.mark.slow  # large nets


def _all_pairs_contact_force(model, pos, vel):
    """Hunt-Crossley sphere-sphere forces of every touching pair, by brute force (Eqs. 7-15)."""
    s = model.scenario
    mats = s.material_table()
    pairs = s.pair_table()
    net = model.net
    n = net.node_count
    force = np.zeros((n, 3))
    for i in range(n):
        for j in range(i + 1, n):
            d = pos[j] - pos[i]
            dist = np.linalg.norm(d)
            ri, rj = net.node_radius[i], net.node_radius[j]
            if dist >= ri + rj:
                continue
            u = d / dist
            delta = ri + rj - dist
            ddot = -np.dot(vel[j] - vel[i], u)
            mi, mj = net.node_material[i], net.node_material[j]
            f = s.contact.net_stiffness_factor
            kbar = hertz_stiffness(ri * rj / (ri + rj), mats[mi], mats[mj],
                                   f if net.is_net_node[i] else 1.0,
                                   f if net.is_net_node[j] else 1.0,
                                   s.contact.net_stiffness_reading)
            lam = 1.5 * pairs[tuple(sorted((mi, mj)))].alpha_c * kbar
            fn = max(0.0, kbar * delta**1.5 + lam * delta**1.5 * ddot)
            force[j] += fn * u
            force[i] -= fn * u
    return force


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_self_contact_forces_match_all_pairs(seed):
    """The hash-grid candidates of the right-hand side give, to rounding, the node-node forces
    of testing every pair (a crumpled 21 x 21 net: hundreds of contacts)."""
    model = assemble(tethernet.load_scenario(
        "capture-large-21", {"debris": [], "contact.normal": "hunt_crossley"}))
    n = model.node_count
    rng = np.random.default_rng(seed)
    # crumple the net into a ball a few node radii across per node: many overlaps
    pos = rng.normal(scale=0.12, size=(n, 3))
    vel = rng.normal(scale=0.5, size=(n, 3))
    y = model.y0.copy()
    y[: 3 * n] = pos.ravel()
    y[3 * n: 6 * n] = vel.ravel()
    # the thread forces alone: the same state without self-contact
    no_self = assemble(tethernet.load_scenario(
        "capture-large-21", {"debris": [], "contact.self_contact": False}))
    total = evaluate_rhs(model, 0.0, y)[3 * n: 6 * n].reshape(n, 3)
    threads = evaluate_rhs(no_self, 0.0, y)[3 * n: 6 * n].reshape(n, 3)
    contact = (total - threads) * model.net.node_mass[:, None]
    expected = _all_pairs_contact_force(model, pos, vel)
    assert np.count_nonzero(np.linalg.norm(expected, axis=1)) > 50
    scale = np.max(np.abs(expected))
    np.testing.assert_allclose(contact, expected, rtol=0, atol=1e-9 * scale)


@pytest.fixture(scope="module")
def large21(tmp_path_factory):
    out = tmp_path_factory.mktemp("large21")
    return tethernet.run("capture-large-21", overrides={
        "duration": 0.4, "output.interval": 0.02, "output.record": ["node_position"]}, out=out)


def test_capture_large_21_conserves_momentum_and_energy(large21):
    """A 21 x 21 capture, before any contact: linear momentum conserved to 1e-10 (no external
    force), work-energy balance closed to 1e-4 (docs/model.md §5, issue 5)."""
    s = large21.summary
    assert s["status"] == "complete"
    assert s["events"]["first_contact"] is None
    assert s["momentum_drift"] < 1e-10
    assert s["energy_balance_error"] < 1e-4


def test_large_scenarios_assemble():
    """Every capture-large scenario assembles (beta from the eigenproblem of the 41 x 41 net
    by the sparse path) with the documented sizes."""
    for name, ns in (("capture-large-21", 21), ("capture-large-41", 41)):
        m = assemble(tethernet.load_scenario(name))
        assert m.node_count == ns * ns + 4
        assert m.net.thread_count == 2 * ns * (ns - 1) + 4
        assert 1e-3 < m.system.beta < 1e-2
        assert len(m.y0) == 6 * m.node_count + 3 * m.node_count + 4
        assert bristle_offset.py_func(m.node_count) == 6 * m.node_count
    s = tethernet.load_scenario("capture-large")
    assert s.net.nodes_per_side == 81 and s.debris[0].radius == 1.95
    assert s.debris[0].height == 10.4
    b = tethernet.load_scenario("capture-large-broadside")
    assert b.debris[0].axis == [1.0, 0.0, 0.0]


def test_large_net_beta_is_reproducible():
    """The sparse eigensolver for big nets starts from a fixed vector: ``beta`` (and so every
    run of a big net) is the same at every assembly, to the last bit (ARPACK's default random
    start moved its last digits, and the snaps amplified that into different runs)."""
    a = assemble(tethernet.load_scenario("capture-large-41")).system.beta
    b = assemble(tethernet.load_scenario("capture-large-41")).system.beta
    assert a == b


def test_parallel_run_loaded_from_the_cache(tmp_path):
    """capture-large (integrator.parallel = true, 12 964 threads: the parallel loops) for 0.01 s in
    two processes, the second loading every kernel from the cache: both complete with the
    same steps (loaded parallel code needs numba's thread pool started by hand; without it
    the second process crashed)."""
    import subprocess
    import sys

    steps = []
    for k in range(2):
        out = tmp_path / f"run{k}"
        p = subprocess.run([sys.executable, "-m", "tethernet", "run", "capture-large", "-q",
                            "--no-figures", "--set", "duration=0.01", "--set",
                            "integrator.parallel=true", "--out", str(out)],
                           capture_output=True, text=True, timeout=900)
        assert p.returncode == 0, p.stderr
        summary = tethernet.load(out / "results.h5").summary
        assert summary["parallel"] is True
        steps.append(summary["steps_accepted"])
    assert steps[0] == steps[1] > 0


@pytest.mark.parametrize("cores, used", [(2, False), (3, False), (4, True), (16, True)])
def test_parallel_auto_uses_all_cores_from_four(monkeypatch, cores, used):
    """``integrator.parallel = "auto"``: all cores where the process may use at least 4 (on 2
    the parallel path gained nothing idle and lost badly busy); true and false force it."""
    from tethernet.model import system

    monkeypatch.setattr(system, "usable_cores", lambda: cores)
    assert system.uses_all_cores("auto") is used
    assert system.uses_all_cores(True) is True and system.uses_all_cores(False) is False


def test_the_parallel_setting_reaches_the_assembled_net(monkeypatch):
    """capture-large's ``"auto"`` on 8 cores and on 2, and ``true``, in the assembled System
    (``net.beta`` given, so that the 81 x 81 net's eigensolve is skipped); a net below the
    threads' threshold is serial whatever the setting."""
    from tethernet.model import system

    quick = {"net.beta": 1e-4}
    s = tethernet.load_scenario("capture-large", quick)
    assert s.integrator.parallel == "auto"
    monkeypatch.setattr(system, "usable_cores", lambda: 8)
    assert assemble(s).system.parallel_threads == 1
    monkeypatch.setattr(system, "usable_cores", lambda: 2)
    assert assemble(s).system.parallel_threads == 0
    forced = tethernet.load_scenario("capture-large", {**quick, "integrator.parallel": True})
    assert assemble(forced).system.parallel_threads == 1
    small = tethernet.load_scenario("capture", {"integrator.parallel": True})
    assert assemble(small).system.parallel_threads == 0


def test_usable_cores_are_the_affinity_within_numbas_threads():
    import os

    import numba

    from tethernet.model.system import usable_cores

    assert 1 <= usable_cores() <= min(len(os.sched_getaffinity(0)),
                                      numba.config.NUMBA_NUM_THREADS)
