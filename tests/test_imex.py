"""The IMEX stepper (``integrator.method = "imex"``, kernels/steppers/imex.py): the ARK pair's
order conditions and the Hermite table by hand, the node's implicit solve against a dense
solve, and the laws of whole runs: a single impact's restitution, Coulomb's bound and the
breakaway on the friction bench, the deployment's momentum, energy and symmetry, and the
capture's first contact against dopri5's."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy.optimize import brentq

import tethernet
from tethernet import calibration
from tethernet.kernels import kernel, layout
from tethernet.drivers import buffers
from tethernet.kernels.refs import reference
from tethernet.kernels.steppers import drive, imex
from tethernet.kernels.steppers.imex import solve_stage
from tethernet.model.scenario import load_scenario
from tethernet.model.system import assemble
from tethernet.results import energy_total

IMEX = {"integrator.method": "imex"}
pytestmark = pytest.mark.slow  # its own compilation and whole runs


@pytest.mark.parametrize("a", ["explicit", "implicit"])
def test_each_tableau_is_of_order_4_and_its_embedding_of_order_3(a):
    """The eight conditions of order 4 on each tableau with the shared weights, the four of
    order 3 with the embedded weights (Kennedy and Carpenter's coefficients are rationals
    that meet them to rounding)."""
    A = imex.A_EXPLICIT if a == "explicit" else imex.A_IMPLICIT
    c = imex.C
    assert np.allclose(A.sum(axis=1), c, rtol=0, atol=1e-12)
    for b, order in ((imex.B, 4), (imex.B_EMBEDDED, 3)):
        conditions = [(b.sum(), 1.0), (b @ c, 1 / 2), (b @ c ** 2, 1 / 3),
                      (b @ A @ c, 1 / 6)]
        if order == 4:
            conditions += [(b @ c ** 3, 1 / 4), (b @ (c * (A @ c)), 1 / 8),
                           (b @ A @ c ** 2, 1 / 12), (b @ A @ A @ c, 1 / 24)]
        for value, exact in conditions:
            assert value == pytest.approx(exact, abs=1e-12)


def test_the_pair_meets_the_coupling_conditions_of_order_4():
    """The conditions that mix the two tableaux (an additive method's order needs them too):
    ``b A^X c = 1/6``, ``b (c A^X c) = 1/8``, ``b A^X c^2 = 1/12`` and ``b A^X A^Y c = 1/24``
    for every choice of X, Y."""
    b, c = imex.B, imex.C
    tables = (imex.A_EXPLICIT, imex.A_IMPLICIT)
    for x in tables:
        assert b @ x @ c == pytest.approx(1 / 6, abs=1e-12)
        assert b @ (c * (x @ c)) == pytest.approx(1 / 8, abs=1e-12)
        assert b @ x @ c ** 2 == pytest.approx(1 / 12, abs=1e-12)
    for x, y in itertools.product(tables, tables):
        assert b @ x @ y @ c == pytest.approx(1 / 24, abs=1e-12)


def test_the_implicit_method_is_l_stable():
    """Its stability function ``R(z) = 1 + z b (I - z A)^-1 1`` vanishes as ``z -> -inf``: a
    stiff mode is damped in one step, not carried as dopri5 must carry it."""
    A, b = imex.A_IMPLICIT, imex.B
    for z in (-1e3, -1e6, -1e9):
        r = 1.0 + z * b @ np.linalg.solve(np.eye(6) - z * A, np.ones(6))
        assert abs(r) < 10.0 / abs(z)
    assert abs(1.0 + (-2.0) * b @ np.linalg.solve(np.eye(6) + 2.0 * A, np.ones(6))) < 1.0


def test_the_hermite_table_interpolates_values_and_rates():
    """``y(theta)`` from :data:`imex.HERMITE` takes ``y_n`` and ``y_(n+1) = y_n + h sum b_s k_s``
    at 0 and 1, and its derivative ``f(y_n) = k_0`` and ``f(y_(n+1)) = k_6`` there."""
    rng = np.random.default_rng(3)
    k = rng.normal(size=(imex.STAGES + 1, 2))
    y0, h = rng.normal(size=2), 0.37
    powers = lambda t: np.array([t, t ** 2, t ** 3, t ** 4])  # noqa: E731
    rates = lambda t: np.array([1.0, 2 * t, 3 * t ** 2, 4 * t ** 3])  # noqa: E731
    y = lambda t: y0 + h * k.T @ (imex.HERMITE @ powers(t))  # noqa: E731
    assert np.allclose(y(0.0), y0, rtol=0, atol=1e-15)
    assert np.allclose(y(1.0), y0 + h * imex.B @ k[:-1], rtol=0, atol=1e-14)
    assert np.allclose(k.T @ (imex.HERMITE @ rates(0.0)), k[0], rtol=0, atol=1e-14)
    assert np.allclose(k.T @ (imex.HERMITE @ rates(1.0)), k[-1], rtol=0, atol=1e-14)


@kernel(entry=True)
def _solve_stage(a, w, fi, system, slots, law):
    solve_stage(a, w, fi, system, slots, law)


def test_a_node_s_implicit_solve_is_the_dense_solve():
    """A node with a sticking contact (normal ``n1``, ``k_t``, ``c_t``) and a slipping one
    (normal ``n2``, ``g``, direction ``u``), and the next node with one sticking contact: ``w =
    R + a L w`` solved node by node is the dense solve of each node's system in its velocity
    and sticking bristles, ``fi = L w`` on every component of the set (0 on the slipping
    contact's deflection), and nothing else is touched."""
    model = assemble(load_scenario("capture-tow-rigid", IMEX))  # two bodies: two slots a node
    system = model.system
    n, s_count = system.node_count, system.slots_per_node
    assert s_count >= 2
    node = 14
    m = 1.0 / system.node_inverse_mass[node]
    k1, k2 = node * s_count, node * s_count + 1
    n1 = np.array([0.0, 0.6, 0.8])
    n2 = np.array([1.0, 0.0, 0.0])
    u = np.array([0.0, 0.8, -0.6])
    kt, ct, g, a = 1.05e8, 206.0, 3.0e3, 2.5e-6
    k3 = (node + 1) * s_count
    slots = np.array([3, k1, k2, k3], np.int64)
    law = np.zeros((3, imex.LAW_COLUMNS))
    law[0, :6] = [*n1, kt, ct, 0.0]
    law[1, :9] = [*n2, 0.0, 0.0, g, *u]
    law[2, :6] = [*n2, kt, ct, 0.0]
    rng = np.random.default_rng(7)
    r = rng.normal(size=len(model.y0)) * 1e-3
    w, fi = r.copy(), np.full_like(r, np.nan)
    _solve_stage(a, w, fi, reference(system), slots, law)

    def vel(i):
        return slice(3 * n + 3 * i, 3 * n + 3 * i + 3)

    def bristle(k):
        b = layout.bristle_offset(n) + 3 * k
        return slice(b, b + 3)

    def check(i, L, parts):
        expected = np.linalg.solve(np.eye(len(L)) - a * L,
                                   np.concatenate([r[q] for q in parts]))
        assert np.allclose(np.concatenate([w[q] for q in parts]), expected, rtol=1e-10,
                           atol=1e-18)
        assert np.allclose(np.concatenate([fi[q] for q in parts]), L @ expected, rtol=1e-9,
                           atol=1e-12)

    p1 = np.eye(3) - np.outer(n1, n1)
    p2 = np.eye(3) - np.outer(n2, n2)
    q2 = p2 - np.outer(u, u)
    L = np.zeros((6, 6))
    L[:3, :3] = -(ct * p1 + g * q2) / m
    L[:3, 3:] = -kt * p1 / m
    L[3:, :3] = p1
    check(node, L, [vel(node), bristle(k1)])
    m3 = 1.0 / system.node_inverse_mass[node + 1]
    L = np.zeros((6, 6))
    L[:3, :3] = -ct * p2 / m3
    L[:3, 3:] = -kt * p2 / m3
    L[3:, :3] = p2
    check(node + 1, L, [vel(node + 1), bristle(k3)])
    assert np.array_equal(w[bristle(k2)], r[bristle(k2)])  # a slip's deflection is explicit
    assert np.array_equal(fi[bristle(k2)], np.zeros(3))
    touched = np.zeros(len(r), bool)
    for q in (vel(node), vel(node + 1), bristle(k1), bristle(k2), bristle(k3)):
        touched[q] = True
    assert np.array_equal(w[~touched], r[~touched])  # the explicit components as given
    assert np.all(np.isnan(fi[~touched]))


@pytest.mark.parametrize("speed", [0.5, 3.0])
def test_single_impact_restitution(speed):
    """A head-on Hunt-Crossley impact on a plane: the restitution is the 1-DOF law's (root of
    ln((1 + a)/(1 - e a)) = (1 + e) a, a = 3/2 alpha_c v0) to 0.1 %, and the onset speed is
    the approach speed."""
    r = calibration.impact("hunt_crossley", speed, method="imex", samples=400)
    assert r["v0_m_s"] == pytest.approx(speed, rel=1e-4)
    a = 1.5 * 0.05 * r["v0_m_s"]
    e = brentq(lambda e: math.log((1 + a) / (1 - e * a)) - (1 + e) * a, 0.0, 1.0, xtol=1e-15)
    assert r["restitution"] == pytest.approx(e, rel=1e-3)


def test_drag_coulomb_and_breakaway(tmp_path):
    """The friction bench with the friction implicit: the node sticks until the pull reaches
    mu_s F_n (to 1 %), holding it with ``F_t = -pull`` (to 1e-6 of it, measured 1.3e-7: the
    node at rest), then slides at |F_t| = mu_k F_n, never beyond Coulomb's bound; and the
    node's path is dopri5's at the same tolerance, through the stick, the breakaway and the
    slide (to 1e-6 m, measured 9.1e-10 m; the breakaway at the same sample)."""
    d = calibration.drag("bristle", 0.05, method="imex", out=tmp_path / "imex")
    assert d["breakaway_force_N"] == pytest.approx(d["mu_s_Fn"], rel=1e-2)
    assert d["sliding_force_N"] == pytest.approx(d["mu_k_Fn"], rel=1e-5)
    assert 0.99 < d["max_friction_ratio"] <= 1 + 1e-9
    r = tethernet.load(tmp_path / "imex" / "results.h5")
    sticking = (r.friction_state[:, 0] == 0) & (r.time > 0.1)
    assert sticking.sum() > 100
    pull = 0.05 * r.time[sticking]
    assert np.allclose(r.friction_force[sticking, 0, 0], -pull, rtol=1e-6, atol=0)
    calibration.drag("bristle", 0.05, method="dopri5", out=tmp_path / "dopri5")
    ref = tethernet.load(tmp_path / "dopri5" / "results.h5")
    assert np.array_equal(ref.time, r.time)
    assert np.max(np.abs(r.node_position - ref.node_position)) < 1e-6


@pytest.fixture(scope="module")
def deployment(tmp_path_factory):
    return tethernet.run("deployment", overrides=IMEX, out=tmp_path_factory.mktemp("imex-dep"))


def test_deployment_momentum_energy_and_symmetry(deployment, symmetry, deployment_run):
    """The paper's deployment (no contact, so no implicit set: the explicit tableau and the
    damping's sub-flow): momentum kept to rounding, the energy balance of the error control
    (below 1e-4), the square's mirror symmetry to 1e-9 m through 1.2 s, and the net within 2
    cm of dopri5's at the end."""
    r = deployment
    assert r.status == "complete"
    assert r.summary["momentum_drift"] < 1e-12
    assert r.summary["energy_balance_error"] < 1e-4
    early = r.time <= 1.2
    for op, e in symmetry["mirror_error"](r.node_position, 6).items():
        assert e[early].max() < 1e-9, (op, e[early].max())
    assert np.max(np.linalg.norm(r.node_position[-1] - deployment_run.node_position[-1],
                                 axis=1)) < 0.02


def test_capture_first_contact_energy_and_coulomb(tmp_path):
    """The paper's capture to 2.3 s, through the first impacts and the central nodes' slow
    slips that hold dopri5 at 1 us steps (docs/notes.md): first contact within 1 ms of
    dopri5's 1.8225 s, the energy balance within 1e-4, and |F_t| <= mu F_n at every sample."""
    r = tethernet.run("capture", overrides={**IMEX, "duration": 2.3}, out=tmp_path)
    assert r.status == "complete"
    assert r.events["first_contact"] == pytest.approx(1.8225, abs=1e-3)
    assert r.summary["contact_count"] >= 8
    assert r.summary["energy_balance_error"] < 1e-4
    total = energy_total(r.energy)
    assert np.max(np.abs(total - total[0])) < 1e-4 * total[0]
    touching = r.friction_state >= 0
    assert touching.any() and (r.friction_state == 0).any() and (r.friction_state == 1).any()
    ft = np.linalg.norm(r.friction_force, axis=2)
    assert np.all(ft[touching] <= r.friction_limit[touching] * (1 + 1e-9))


def _drive_capture(until: float, fresh_starts: bool) -> tuple:
    """The paper's capture to ``until`` through ``drive.advance``, with a stop (no sample) at
    half of it, pausing after every accepted step where ``fresh_starts``, and then marking the
    next step's start as not made (``clock[CLOCK_PLANNED] = 0``), so that every step makes it
    anew from ``y``."""
    model = assemble(load_scenario("capture", {**IMEX, "duration": until}))
    mem, work = buffers.new_memory_and_work(model)
    st, smp, y = buffers.new_stepper(model), buffers.new_samples(model, 1), model.y0.copy()
    switches = buffers.model_switches(model)
    stop, no_sample, index = np.zeros(1), np.zeros(1, bool), np.zeros(1, np.int64)
    refs = tuple(map(reference, (model.system, mem, work, st, smp)))
    implicit = drive.implicit_switch(drive.IMEX)
    drive.advance(True, stop, no_sample, index, y, *refs, *switches, implicit)
    stop, no_sample, index = np.array([until / 2, until]), np.zeros(2, bool), np.zeros(1, np.int64)
    while True:
        st.pause_at[0] = st.counters[layout.ACCEPTED] + 1 if fresh_starts else 2 ** 62
        status = drive.advance(False, stop, no_sample, index, y, *refs, *switches, implicit)
        mem.log_count[0] = 0
        if fresh_starts:
            st.clock[layout.CLOCK_PLANNED] = 0.0
        if status == layout.DONE:
            return y, st.counters.copy()
        assert status in (layout.PAUSED, layout.LOG_FULL), status


def test_a_merged_step_start_is_the_one_made_anew():
    """A step's start ``D(h/2 + h_next/2) y_new`` made at the end of the step before (the
    damping's half-steps merged, imex.py) is the one the step would make from ``y`` itself
    (:func:`imex.start_step`, the threads' stretch put back for the tail's snaps): the capture
    to 1.9 s (the deployment's snaps, a stop at 0.95 s, the first impacts, rejected steps and
    onsets located) every step made anew gives the same steps, snaps and state, bit for bit,
    at one more right-hand side a step. (What merging changes against the unmerged splitting,
    another method, is measured in docs/notes.md.)"""
    y_merged, merged = _drive_capture(1.9, False)
    y_fresh, fresh = _drive_capture(1.9, True)
    for counter in (layout.ACCEPTED, layout.REJECTED, layout.ONSET_RETRIES,
                    layout.THREAD_SNAPS):
        assert fresh[counter] == merged[counter]
    assert min(merged[layout.REJECTED], merged[layout.THREAD_SNAPS],
               merged[layout.ONSET_RETRIES]) > 0
    np.testing.assert_array_equal(y_fresh, y_merged)
    extra = fresh[layout.RHS_EVALUATIONS] - merged[layout.RHS_EVALUATIONS]
    # all but the starts made anyway: the first step's and the one after the stop
    assert extra == fresh[layout.ACCEPTED] - 2
