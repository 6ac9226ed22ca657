"""Tension-only spring-damper threads (docs/model.md §4, paper Eq. 3)."""

from __future__ import annotations

import numpy as np
import pytest

from tethernet.kernels.threads import thread_elastic_energy, thread_forces

K, L0, BETA = 2.1991e5, 1.0, 5.5504e-4


def one_thread(ri, rj, vi, vj, k=K, l0=L0, beta=BETA):
    pos = np.array([ri, rj], dtype=float)
    vel = np.array([vi, vj], dtype=float)
    force = np.zeros((2, 3))
    tension = np.full(1, np.nan)
    power = thread_forces(pos, vel, np.array([0]), np.array([1]), np.array([l0]),
                          np.array([k]), beta, force, tension)
    return force, tension[0], power


def test_slack_thread_has_no_tension():
    """Eq. 3: a thread with l <= l0 carries nothing, whatever its rate (also exactly at l0)."""
    for length in (0.3, 0.999999, 1.0):
        for vrel in (-3.0, 0.0, 5.0):
            f, t, p = one_thread([0, 0, 0], [length, 0, 0], [0, 0, 0], [vrel, 0, 0])
            assert t == 0.0
            assert np.all(f == 0.0)
            assert p == 0.0


def test_stretched_thread_tension_value():
    """Eq. 3: T = k (l - l0) + beta k v_r along e = (r_j - r_i)/l; +T e on node i, -T e on
    node j (the pair's forces sum to zero)."""
    ri = np.array([0.1, -0.2, 0.3])
    d = np.array([0.6, 0.64, 0.48])        # |d| = 1.0
    d *= 1.002 / np.linalg.norm(d)         # stretched by 2 mm
    vi = np.array([0.5, 0.1, -0.3])
    vj = np.array([0.2, 0.4, 0.1])
    e = d / np.linalg.norm(d)
    vr = (vj - vi) @ e
    f, t, p = one_thread(ri, ri + d, vi, vj)
    expected = K * (np.linalg.norm(d) - L0) + BETA * K * vr
    assert expected > 0
    assert t == pytest.approx(expected, rel=1e-12)
    np.testing.assert_allclose(f[0], expected * e, rtol=1e-12)
    np.testing.assert_allclose(f[1], -expected * e, rtol=1e-12)
    np.testing.assert_allclose(f.sum(axis=0), 0.0, atol=1e-12 * expected)
    # dissipated power: the damper's beta k v_r^2
    assert p == pytest.approx(BETA * K * vr * vr, rel=1e-12)


def test_compressing_fast_gives_zero_tension():
    """Eq. 3: stretched (l > l0) but closing so fast that T <= 0: no force (a thread cannot
    push); the elastic energy k (l - l0) |v_r| released per second is dissipated, so the
    power is -k (l - l0) v_r >= 0."""
    stretch = 1e-4
    vr = -2 * stretch / BETA           # k (l - l0) + beta k v_r = -k stretch < 0
    f, t, p = one_thread([0, 0, 0], [0, 0, L0 + stretch], [0, 0, 0], [0, 0, vr])
    assert t == 0.0
    assert np.all(f == 0.0)
    assert p == pytest.approx(-K * stretch * vr, rel=1e-12)
    assert p > 0


def test_tension_continuous_at_zero():
    """Eq. 3: the tension goes to zero continuously as T -> 0+ (no jump at the slack
    boundary of the damper)."""
    stretch = 1e-4
    vr_zero = -stretch / BETA
    f_hi, t_hi, _ = one_thread([0, 0, 0], [L0 + stretch, 0, 0], [0, 0, 0],
                               [vr_zero * (1 - 1e-9), 0, 0])
    assert 0.0 < t_hi < 1e-9 * K * stretch * 10


def test_many_threads_momentum_and_superposition():
    """docs/model.md §5: the thread forces of a random net of stretched and slack threads sum to
    zero (internal forces), and each node gets the sum of its threads' forces; the dissipated
    power is the sum of the per-thread powers; the elastic energy sums 1/2 k (l - l0)^2 over
    stretched threads."""
    rng = np.random.default_rng(0)
    n, p_count = 30, 80
    pos = rng.normal(size=(n, 3))
    vel = rng.normal(size=(n, 3))
    ti = rng.integers(0, n, p_count)
    tj = (ti + rng.integers(1, n, p_count)) % n
    length = np.linalg.norm(pos[tj] - pos[ti], axis=1)
    l0 = length * rng.uniform(0.8, 1.2, p_count)
    k = rng.uniform(1e4, 1e6, p_count)
    force = np.zeros((n, 3))
    tension = np.zeros(p_count)
    power = thread_forces(pos, vel, ti, tj, l0, k, BETA, force, tension)
    np.testing.assert_allclose(force.sum(axis=0), 0.0, atol=1e-9 * np.abs(force).max())
    ref = np.zeros((n, 3))
    ref_power = 0.0
    for p in range(p_count):
        f1, t1, pw = one_thread(pos[ti[p]], pos[tj[p]], vel[ti[p]], vel[tj[p]], k[p], l0[p])
        assert tension[p] == pytest.approx(t1, rel=1e-12, abs=0)
        ref[ti[p]] += f1[0]
        ref[tj[p]] += f1[1]
        ref_power += pw
    np.testing.assert_allclose(force, ref, rtol=1e-10, atol=1e-10 * np.abs(ref).max())
    assert power == pytest.approx(ref_power, rel=1e-10)
    assert (tension > 0).any() and (tension == 0).any()
    stretch = np.maximum(length - l0, 0.0)
    assert thread_elastic_energy(pos, ti, tj, l0, k) == pytest.approx(
        np.sum(0.5 * k * stretch ** 2), rel=1e-12)


def test_adds_to_existing_forces():
    """The kernel adds to ``force`` (other forces are accumulated in the same array)."""
    pos = np.array([[0.0, 0, 0], [1.01, 0, 0]])
    force = np.ones((2, 3))
    tension = np.zeros(1)
    thread_forces(pos, np.zeros((2, 3)), np.array([0]), np.array([1]), np.array([1.0]),
                  np.array([K]), 0.0, force, tension)
    assert tension[0] == pytest.approx(K * 0.01)
    np.testing.assert_allclose(force, [[1 + K * 0.01, 1, 1], [1 - K * 0.01, 1, 1]], rtol=1e-12)


@pytest.mark.slow
def test_parallel_thread_forces_match_serial():
    """Issue 5: the race-free parallel thread forces (part by part, each part summing on its own
    nodes only: its threads, and its ends of the threads it shares with another part) are
    the serial kernel's to rounding, on a randomly crumpled 41 x 41 net (3 284 threads) with
    random velocities: forces, tensions and dissipated power. The 81 x 81 net is past the
    threshold with ``integrator.parallel``; the paper's net never is."""
    import dataclasses

    import tethernet
    from tethernet.model.system import PARALLEL_THREADS_MIN, assemble
    from tethernet.drivers.buffers import evaluate_rhs

    base = assemble(tethernet.load_scenario("capture-large-41", {
        "debris": [], "contact.self_contact": False, "integrator.parallel": True}))
    model = dataclasses.replace(base, system=base.system._replace(parallel_threads=1))
    serial = dataclasses.replace(base, system=base.system._replace(parallel_threads=0))
    big = tethernet.load_scenario("capture-large", {"integrator.parallel": True})
    assert big.net.nodes_per_side ** 2 * 2 > PARALLEL_THREADS_MIN > 60
    rng = np.random.default_rng(11)
    n = model.node_count
    y = model.y0.copy()
    y[: 3 * n] = (model.net.deployed_position * (1.0 + 2e-3 * rng.random((n, 1)))
                  + 1e-3 * rng.normal(size=(n, 3))).ravel()
    y[3 * n: 6 * n] = rng.normal(size=3 * n)
    a = evaluate_rhs(model, 0.0, y)
    b = evaluate_rhs(serial, 0.0, y)
    acc_a, acc_b = a[3 * n: 6 * n], b[3 * n: 6 * n]
    assert np.count_nonzero(acc_b) > n
    np.testing.assert_allclose(acc_a, acc_b, rtol=0, atol=1e-12 * np.abs(acc_b).max())
    e = len(y) - 4
    assert a[e] == pytest.approx(b[e], rel=1e-12)
    np.testing.assert_array_equal(a[: 3 * n], b[: 3 * n])


def test_count_snaps_counts_changes_of_state_and_updates_it():
    from tethernet.kernels.threads import count_snaps

    taut = np.array([1, 1, 0, 0], np.int8)
    # thread 0 went slack, 1 stays taut, 2 stays slack, 3 snapped taut
    assert count_snaps(np.array([0.0, 2.0, 0.0, 1.0]), taut) == 2
    assert taut.tolist() == [0, 1, 0, 1]
    assert count_snaps(np.array([0.0, 2.0, 0.0, 1.0]), taut) == 0


def test_thread_snaps_parity_in_the_deployment(deployment_run):
    """Every thread of the folded net starts slack, so the snaps counted over the run have the
    parity of the number of threads taut at the end (each taut one snapped an odd number of
    times, each slack one an even number)."""
    s = deployment_run.summary
    taut_at_end = int(np.count_nonzero(deployment_run.read("thread_tension", -1) > 0.0))
    assert taut_at_end > 0
    assert s["thread_snaps"] >= taut_at_end
    assert s["thread_snaps"] % 2 == taut_at_end % 2
