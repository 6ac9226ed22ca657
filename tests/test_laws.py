"""Contact force laws: normal models and their restitution, friction bristles (docs/model.md §7-8,
paper Table 3 and Eqs. 10-11, 21-27)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from tethernet import calibration
from tethernet.kernels import laws

HERTZ_MODELS = ["hunt_crossley", "herbert_mcwhannel", "lee_wang", "lankarani_nikravesh",
                "zhang_sharf"]
CODE = laws.NORMAL_MODELS


def lam(model, alpha, kbar, v0):
    return laws.hysteresis_lambda(CODE[model], alpha, kbar, v0)


def analytic_restitution(a: float) -> float:
    """Root e of ``ln((1 + a)/(1 - e a)) = (1 + e) a`` (docs/model.md §7), ``a = lambda v0 /
    kbar``."""
    if a == 0.0:
        return 1.0

    def g(e):
        return math.log((1.0 + a) / (1.0 - e * a)) - (1.0 + e) * a

    hi = min(1.0, (1.0 - 1e-14) / a)
    return brentq(g, 0.0, hi, xtol=1e-15, rtol=1e-15)


def model_restitution(model, alpha, v0, kbar=7.3e8):
    return analytic_restitution(lam(model, alpha, kbar, v0) * v0 / kbar)


# -- lambda of Table 3 -------------------------------------------------------------------

@pytest.mark.parametrize("alpha, v0", [(0.05, 0.5), (0.05, 4.0), (0.25, 1.0), (0.1, 3.3)])
def test_lambda_table3(alpha, v0):
    """Table 3: lambda of HC, HM, LW, LN by their formulas; ZS solves its own equation
    ``kbar ln((kbar + l v0)/(kbar - l (1 - a v0) v0)) - 2 l v0 + a l v0^2 = 0``."""
    kbar = 3.1e8
    av = alpha * v0
    assert lam("hunt_crossley", alpha, kbar, v0) == pytest.approx(1.5 * alpha * kbar, rel=1e-14)
    assert lam("herbert_mcwhannel", alpha, kbar, v0) == pytest.approx(
        1.5 * alpha * kbar / (1 - av + av * av), rel=1e-14)
    assert lam("lee_wang", alpha, kbar, v0) == pytest.approx(0.75 * alpha * kbar, rel=1e-14)
    assert lam("lankarani_nikravesh", alpha, kbar, v0) == pytest.approx(
        1.5 * alpha * kbar * (1 - av / 2), rel=1e-14)
    zs = lam("zhang_sharf", alpha, kbar, v0)
    assert zs > 0
    residual = (kbar * math.log((kbar + zs * v0) / (kbar - zs * (1 - av) * v0))
                - 2 * zs * v0 + alpha * zs * v0 ** 2)
    assert abs(residual) < 1e-9 * zs * v0


@pytest.mark.parametrize("alpha_v0", [1e-3, 1e-4, 1e-5, 1e-6, 1e-7])
def test_zhang_sharf_tends_to_hunt_crossley(alpha_v0):
    """docs/model.md §7: ZS's lambda tends to HC's 3/2 alpha kbar as alpha_c v0 -> 0 (the ZS root
    a = 3 (1 - e^2) / (2 (1 + e^3)) + ..., so lambda / (3/2 alpha kbar) = 1 + O(alpha v0)).

    BUG (reported): kernels/laws.py::zhang_sharf_root evaluates
    ln((1 + a)/(1 - e a)) - (1 + e) a, which cancels catastrophically for small a; below
    alpha_c v0 ~ 3e-5 the root is noise (lambda is 0.95x HC at 1e-5, 2.4x at 1e-6, 24x at
    1e-7). Contacts with v0 < 1e-3 m/s (alpha_c = 0.05) get a wrong damping."""
    kbar, v0 = 1e8, 0.5
    alpha = alpha_v0 / v0
    ratio = lam("zhang_sharf", alpha, kbar, v0) / (1.5 * alpha * kbar)
    assert abs(ratio - 1.0) < 2 * alpha_v0 + 1e-6


# -- restitution of the 1-DOF impact -------------------------------------------------------

@pytest.mark.parametrize("alpha, v0", [(0.05, 0.1), (0.05, 2.0), (0.05, 4.0), (0.25, 1.0),
                                       (0.25, 3.0), (0.1, 9.0), (0.5, 1.9)])
def test_zhang_sharf_restitution_exact(alpha, v0):
    """docs/model.md §7: ZS's lambda gives exactly e = 1 - alpha_c v0 in the 1-DOF impact."""
    assert model_restitution("zhang_sharf", alpha, v0) == pytest.approx(1 - alpha * v0,
                                                                        abs=1e-10)


def test_hunt_crossley_restitution_check_value():
    """docs/model.md §7 check value: HC at v0 = 4 m/s, alpha_c = 0.05 gives e = 0.8329 (not 0.8)."""
    assert model_restitution("hunt_crossley", 0.05, 4.0) == pytest.approx(0.8329, abs=5e-5)


@pytest.mark.parametrize("model", ["hunt_crossley", "herbert_mcwhannel",
                                   "lankarani_nikravesh", "zhang_sharf"])
def test_small_alpha_v0_restitution_near_nominal(model):
    """docs/model.md §7: the Hertz-type models with lambda -> 3/2 alpha kbar give e close to
    1 - alpha_c v0 for small alpha_c v0."""
    e = model_restitution(model, 0.05, 0.2)  # alpha v0 = 0.01
    assert e == pytest.approx(0.99, abs=5e-4)


def test_lee_wang_small_alpha_v0_restitution():
    """Table 3: Lee-Wang's lambda is half of HC's (3/4 alpha kbar), so its restitution is
    about 1 - alpha_c v0 / 2 for small alpha_c v0 (not 1 - alpha_c v0)."""
    e = model_restitution("lee_wang", 0.05, 0.2)
    assert e == pytest.approx(0.995, abs=5e-4)


@pytest.mark.parametrize("model", ["hunt_crossley", "lankarani_nikravesh", "zhang_sharf"])
def test_restitution_law_by_direct_integration(model):
    """docs/model.md §7: integrating m x'' = F_n(delta, delta_dot) of normal_force over one impact
    gives the separation/approach ratio that solves ln((1 + a)/(1 - e a)) = (1 + e) a (n = 1.5)."""
    m, kbar, alpha, v0, n = 0.01, 5e8, 0.05, 4.0, 1.5
    lm = lam(model, alpha, kbar, v0)

    def f(t, y):
        delta, ddot = y
        fn, _, _ = laws.normal_force(CODE[model], max(delta, 0.0), ddot, kbar, lm, n, 0.0, 0.0)
        return [ddot, -fn / m]

    def out(t, y):
        return y[0]
    out.terminal, out.direction = True, -1
    sol = solve_ivp(f, (0.0, 1.0), [0.0, v0], events=out, rtol=1e-12, atol=1e-15,
                    first_step=1e-9, method="DOP853")
    assert sol.status == 1
    e = -sol.y_events[0][0][1] / v0
    assert e == pytest.approx(analytic_restitution(lm * v0 / kbar), abs=1e-7)


# -- the full simulator's impact bench -------------------------------------------------------

@pytest.mark.parametrize("alpha_c", [None, 0.1])
@pytest.mark.parametrize("speed", [0.5, 2.0, 4.0])
@pytest.mark.parametrize("model", HERTZ_MODELS)
def test_impact_bench_matches_analytic_restitution(model, speed, alpha_c):
    """docs/model.md §7 through the whole simulator (stepper, onset location, contact memory, event
    log): a node hitting the aluminium plane separates at e times its approach speed, e from
    the 1-DOF restitution law with this model's lambda, to 1e-3."""
    r = calibration.impact(model, speed, alpha_c=alpha_c)
    alpha = 0.05 if alpha_c is None else alpha_c   # Al-Kevlar, Table 6
    v0 = r["v0_m_s"]
    assert v0 == pytest.approx(speed, rel=1e-4)
    assert r["nominal_restitution"] == pytest.approx(1 - alpha * v0, rel=1e-12)
    assert r["restitution"] == pytest.approx(model_restitution(model, alpha, v0), abs=1e-3)


@pytest.mark.parametrize("speed", [0.5, 2.0, 4.0])
def test_linear_model_restitution(speed):
    """docs/model.md §7 (Eq. 10): the linear spring-damper with c = 2 xi sqrt(m k_c) has a
    restitution near exp(-pi xi / sqrt(1 - xi^2)) (xi = 0.106), whatever the speed (within 2 %; the
    force jumps at onset and is not clamped)."""
    xi = 0.106
    expected = math.exp(-math.pi * xi / math.sqrt(1 - xi * xi))
    r = calibration.impact("linear", speed)
    assert r["restitution"] == pytest.approx(expected, rel=2e-2)


def test_elastic_impact_matches_hertz_theory():
    """Hertz theory for an elastic impact (alpha_c = 0): delta_max = (5 m v^2 / (4 kbar))^(2/5),
    duration 2 (delta_max / v) sqrt(pi) Gamma(7/5) / Gamma(9/10), peak kbar delta_max^1.5,
    restitution 1; kbar = 4/3 sqrt(R) E* with the net node's Young's modulus divided by 10 in
    E* (docs/model.md §7, Eqs. 12-13)."""
    from scipy.special import gamma

    from tethernet.model.materials import BUILTIN_MATERIALS as mats
    from tethernet.model.net import build_net
    from tethernet.model.scenario import load_scenario

    s = load_scenario("capture")
    net = build_net(s.net, s.material_table())
    m, radius = net.node_mass[7], net.node_radius[7]
    kevlar, aluminium = mats["kevlar"], mats["aluminium"]
    estar = 1 / ((1 - kevlar.poisson_ratio ** 2) / (0.1 * kevlar.young_modulus)
                 + (1 - aluminium.poisson_ratio ** 2) / aluminium.young_modulus)
    kbar = 4 / 3 * math.sqrt(radius) * estar
    r = calibration.impact("hunt_crossley", 1.5, alpha_c=0.0)
    v = r["v0_m_s"]
    dmax = (5 * m * v * v / (4 * kbar)) ** 0.4
    duration = 2 * dmax / v * math.sqrt(math.pi) * gamma(1.4) / gamma(0.9)
    assert r["restitution"] == pytest.approx(1.0, abs=1e-6)
    assert r["duration_s"] == pytest.approx(duration, rel=1e-4)
    assert r["peak_force_N"] == pytest.approx(kbar * dmax ** 1.5, rel=1e-4)
    assert r["max_penetration_m"] == pytest.approx(dmax, rel=1e-4)


# -- force-law shape ------------------------------------------------------------------------

@pytest.mark.parametrize("model", HERTZ_MODELS)
def test_nonlinear_force_starts_at_zero_and_never_pulls(model):
    """docs/model.md §7 (Eq. 11): F_n = kbar delta^n + lambda delta^n delta_dot is zero at delta = 0
    (for any delta_dot), positive while compressing, clamped at 0 (never pulls) for a fast
    separation; the elastic part and its energy are kbar delta^n, kbar delta^(n+1)/(n+1)."""
    kbar, n = 4e8, 1.5
    lm = lam(model, 0.05, kbar, 3.0)
    code = CODE[model]
    for ddot in (-50.0, -1.0, 0.0, 1.0, 50.0):
        f, fel, eel = laws.normal_force(code, 0.0, ddot, kbar, lm, n, 0.0, 0.0)
        assert f == 0.0 and fel == 0.0 and eel == 0.0
    delta = 2e-5
    f, fel, eel = laws.normal_force(code, delta, 1.0, kbar, lm, n, 0.0, 0.0)
    assert f == pytest.approx(kbar * delta ** n + lm * delta ** n * 1.0, rel=1e-14)
    assert fel == pytest.approx(kbar * delta ** n, rel=1e-14)
    assert eel == pytest.approx(kbar * delta ** (n + 1) / (n + 1), rel=1e-14)
    # dE/d(delta) is the elastic force
    h = 1e-9
    de = (laws.normal_force(code, delta + h, 0.0, kbar, lm, n, 0, 0)[2]
          - laws.normal_force(code, delta - h, 0.0, kbar, lm, n, 0, 0)[2]) / (2 * h)
    assert de == pytest.approx(fel, rel=1e-6)
    # separating fast: kbar + lambda delta_dot < 0 would pull; clamped to 0
    fast = -10.0 * kbar / lm
    f, _, _ = laws.normal_force(code, delta, fast, kbar, lm, n, 0.0, 0.0)
    assert f == 0.0
    # separating slowly: still pushes, less than the elastic part
    f, fel, _ = laws.normal_force(code, delta, -0.5, kbar, lm, n, 0.0, 0.0)
    assert 0.0 < f < fel


def test_linear_force_jumps_and_pulls():
    """docs/model.md §7 (Eq. 10): the linear law F = k_c delta + c delta_dot jumps at onset (F(0) =
    c delta_dot) and goes negative at a fast separation (not clamped by default)."""
    k, c = 2e6, 30.0
    f, fel, eel = laws.normal_force(CODE["linear"], 0.0, 2.0, 0.0, 0.0, 1.5, k, c)
    assert f == pytest.approx(60.0) and fel == 0.0
    f, fel, eel = laws.normal_force(CODE["linear"], 1e-5, -5.0, 0.0, 0.0, 1.5, k, c)
    assert f == pytest.approx(k * 1e-5 - c * 5.0)
    assert f < 0.0
    assert eel == pytest.approx(0.5 * k * 1e-10)


# -- friction -----------------------------------------------------------------------------------

MU_S, MU_K, V_D = 0.19, 0.19 / 1.25, 1e-3


@pytest.mark.parametrize("c", [206.0, 0.0])
def test_bristle_coulomb_bound_random(c):
    """docs/model.md §8: |F_t| <= mu F_n at every instant, for random deflections and velocities
    (damped c = 206 and undamped bristle); mu = mu_k above v_d, mu_s below (Eq. 24);
    sticking: F_t = -k s - c v_t and s_dot = v_t; slipping: F_t = -mu F_n v_t/|v_t|,
    s_dot = 0."""
    rng = np.random.default_rng(1)
    k = 1.05e8
    for _ in range(4000):
        fn = 10 ** rng.uniform(-3, 4)
        smax = MU_S * fn / k
        s = rng.normal(size=3) * smax * 10 ** rng.uniform(-2, 0.5)
        v = rng.normal(size=3) * 10 ** rng.uniform(-5, 0)
        fx, fy, fz, sdx, sdy, sdz, slip, mu = laws.bristle_force(*s, *v, fn, MU_S, MU_K, V_D,
                                                                 k, c)
        ft = np.array([fx, fy, fz])
        vt = np.linalg.norm(v)
        assert mu == (MU_K if vt > V_D else MU_S)
        assert np.linalg.norm(ft) <= mu * fn * (1 + 1e-12)
        if slip:
            np.testing.assert_allclose(ft, -mu * fn * v / vt, rtol=1e-12, atol=1e-14 * fn)
            assert (sdx, sdy, sdz) == (0.0, 0.0, 0.0)
        else:
            np.testing.assert_allclose(ft, -k * s - c * v, rtol=1e-12, atol=1e-14 * fn)
            np.testing.assert_array_equal([sdx, sdy, sdz], v)


def test_bristle_slipping_force():
    """docs/model.md §8 (Eqs. 25-27): a deflection beyond smax while sliding above v_d slips with
    F_t = -mu_k F_n v_t / |v_t| exactly, opposite to v_t."""
    fn, k = 2.0, 1.05e8
    v = np.array([0.3, -0.4, 0.0])
    s = 3 * MU_S * fn / k * v / 0.5
    fx, fy, fz, *_, slip, mu = laws.bristle_force(*s, *v, fn, MU_S, MU_K, V_D, k, 206.0)
    assert slip and mu == MU_K
    np.testing.assert_allclose([fx, fy, fz], -MU_K * fn * v / 0.5, rtol=1e-14)
    assert np.dot([fx, fy, fz], v) < 0


def test_bristle_sticking_below_bound():
    """docs/model.md §8: a small deflection at rest sticks with F_t = -k_b s (mu = mu_s below
    v_d)."""
    fn, k = 2.0, 1.05e8
    s = np.array([1e-10, 2e-10, 0.0])
    v = np.array([1e-5, 0.0, 0.0])
    fx, fy, fz, sdx, sdy, sdz, slip, mu = laws.bristle_force(*s, *v, fn, MU_S, MU_K, V_D, k,
                                                             206.0)
    assert not slip and mu == MU_S
    np.testing.assert_allclose([fx, fy, fz], -k * s - 206.0 * v, rtol=1e-14)
    assert (sdx, sdy, sdz) == tuple(v)


def test_undamped_bristle_does_not_grow_beyond_smax():
    """docs/model.md §8, undamped bristle (Eqs. 21-23): ``s`` integrates v_t only while |s| < smax;
    at the saturated deflection ``s = smax v_t/|v_t|`` (the slip reset) with the node still
    sliding the same way, the bristle must not deflect further (s . s_dot <= 0).

    BUG (reported): laws.bristle_force sticks when |F| <= mu F_n, so at the reset
    deflection it returns s_dot = v_t, the next stage slips, the next reset sticks again: a
    stick-slip transition every step (``calibration.drag("bristle_undamped")`` does not finish
    in 10 minutes; steps grow to ~1e7 per simulated second right after breakaway)."""
    rng = np.random.default_rng(7)
    k = 1.05e8
    bad = 0
    for _ in range(200):
        fn = 10 ** rng.uniform(-2, 3)
        v = rng.normal(size=3) * 10 ** rng.uniform(-2, 0)
        vt = np.linalg.norm(v)
        mu = MU_K if vt > V_D else MU_S
        g = mu * fn / k / vt          # the reset of kernels/memory.py: s = (mu F_n / k) v/|v|
        s = g * v
        *_, sdx, sdy, sdz, slip, _ = laws.bristle_force(*s, *v, fn, MU_S, MU_K, V_D, k, 0.0)
        if np.dot(s, [sdx, sdy, sdz]) > 0:
            bad += 1
    assert bad == 0, f"{bad}/200 saturated undamped bristles keep growing"


def test_friction_mu_threshold():
    """docs/model.md §8 (Eq. 24): mu = mu_k when v_t > v_d, else mu_s (v_t = v_d is static)."""
    assert laws.friction_mu(2e-3, MU_S, MU_K, V_D) == MU_K
    assert laws.friction_mu(1e-3, MU_S, MU_K, V_D) == MU_S
    assert laws.friction_mu(0.0, MU_S, MU_K, V_D) == MU_S


@pytest.mark.parametrize("e", [0.05, 0.3, 0.6, 0.8, 0.95, 0.999])
def test_zhang_sharf_root(e):
    """The root a of g(a) = ln((1 + a)/(1 - e a)) - (1 + e) a on (0, 1/e) used by ZS's
    lambda: g changes sign within 1e-6 (relative) of it."""
    a = laws.zhang_sharf_root(e)
    assert 0 < a < 1 / e

    def g(x):
        return math.log((1 + x) / (1 - e * x)) - (1 + e) * x

    hi = min(a * (1 + 1e-6), 0.5 * (a + 1 / e))
    assert g(a * (1 - 1e-6)) < 0 < g(hi)


@pytest.mark.parametrize("reading, inner_on_al, net_net, net_corner", [
    # E*(Kevlar/10, Al) = 7.2856e9 Pa; kbar = 4/3 sqrt(0.0114471 m) E* = 1.0393e9 N/m^1.5
    ("young_modulus", 1.0393e9, 4.0211e9, 7.2856e9),
    # E*(Kevlar, Al) = 3.9450e10 Pa; kbar = 0.1 x 4/3 sqrt(R) E* = 5.6277e8 N/m^1.5
    ("kbar", 5.6277e8, 4.0211e9, 3.9450e9),
])
def test_net_stiffness_readings(reading, inner_on_al, net_net, net_corner):
    """docs/model.md §7: the paper divides "the contact stiffness of the net nodes" by 10.
    Reading "young_modulus" (the default) divides the net nodes' E inside Eq. 13: a net node
    on aluminium 1.85x stiffer than reading "kbar", which divides kbar; two net nodes the same
    (E* of Kevlar on Kevlar, 4.0211e10 Pa, 10x lower either way); a corner mass (aluminium, 1.0825e10
    N/m^1.5 on the cylinder) unchanged."""
    from tethernet.model.scenario import load_scenario
    from tethernet.model.system import assemble

    system = assemble(load_scenario(
        "capture", {"contact.net_stiffness_reading": reading})).system
    corner = system.corner_mass[0]
    assert system.slot_kbar[7, 0] == pytest.approx(inner_on_al, rel=1e-4)
    assert system.slot_kbar[corner, 0] == pytest.approx(1.0825e10, rel=1e-4)

    def effective_estar(i, j):  # the node pair's E* times its stiffness factor (contact.py)
        f = min(system.node_stiffness_factor[i], system.node_stiffness_factor[j])
        return system.pair_estar[system.node_material[i], system.node_material[j]] * f

    assert effective_estar(7, 8) == pytest.approx(net_net, rel=1e-4)
    assert effective_estar(7, corner) == pytest.approx(net_corner, rel=1e-4)
    assert effective_estar(corner, system.corner_mass[1]) == pytest.approx(
        system.pair_estar[0, 0], rel=0)
