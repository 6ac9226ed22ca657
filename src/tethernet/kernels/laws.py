"""Contact force laws (docs/model.md §7-8): normal-force models and friction models.

Pure scalar functions, compiled with numba; model choices are integer codes.
"""

import math

from . import kernel

# normal-force models (docs/model.md §7, paper Table 3)
LINEAR = 0
HUNT_CROSSLEY = 1
HERBERT_MCWHANNEL = 2
LEE_WANG = 3
LANKARANI_NIKRAVESH = 4
ZHANG_SHARF = 5
NORMAL_MODELS = {"linear": LINEAR, "hunt_crossley": HUNT_CROSSLEY,
                 "herbert_mcwhannel": HERBERT_MCWHANNEL, "lee_wang": LEE_WANG,
                 "lankarani_nikravesh": LANKARANI_NIKRAVESH, "zhang_sharf": ZHANG_SHARF}

# friction models (docs/model.md §8)
FRICTION_NONE = 0
BRISTLE = 1
BRISTLE_UNDAMPED = 2
JOHNSON = 3
FRICTION_MODELS = {"none": FRICTION_NONE, "bristle": BRISTLE,
                   "bristle_undamped": BRISTLE_UNDAMPED, "johnson": JOHNSON}

# relative margin inside Coulomb's bound for sticking (see bristle_force)
STICK_MARGIN = 1e-12

# restitution below which the Zhang-Sharf root is taken at this value (e = 1 - alpha v0 <= 0
# has no root: the model is undefined there)
ZS_MIN_RESTITUTION = 0.01


@kernel
def _zs_series(a, e, terms):
    """``g(a) / a^2`` and its derivative, with ``g(a) = ln((1 + a)/(1 - e a)) - (1 + e) a
    = sum_{k>=2} ((-1)^(k+1) + e^k) a^k / k`` (no cancellation for small ``a``)."""
    value = 0.0
    slope = 0.0
    sign = -1.0
    ek = e
    ak = 1.0  # a^(k-2)
    for k in range(2, terms + 2):
        ek *= e
        c = (sign + ek) / k
        value += c * ak
        if k > 2:
            slope += c * (k - 2) * ak / a
        ak *= a
        sign = -sign
    return value, slope


@kernel
def zhang_sharf_root(e):
    """Non-zero root ``a`` of ``ln((1 + a)/(1 - e a)) = (1 + e) a`` on ``(0, 1/e)``.

    ``a = lambda v0 / kbar``: with this ``lambda`` a one-degree-of-freedom Hertz impact has
    restitution exactly ``e`` (docs/model.md §7). For small ``1 - e`` the root is small and the
    closed form cancels, so Newton's method runs on the power series of ``g(a) / a^2`` from its
    leading-order root ``3 (1 - e^2) / (2 (1 + e^3))``; otherwise bisection on the closed form
    (negative just right of 0, +inf at ``1/e``).
    """
    if e >= 1.0:
        return 0.0
    if e < ZS_MIN_RESTITUTION:
        e = ZS_MIN_RESTITUTION
    a = 1.5 * (1.0 - e * e) / (1.0 + e * e * e)
    if a < 0.05:
        for _ in range(50):
            g, dg = _zs_series(a, e, 24)
            step = g / dg
            a -= step
            if abs(step) <= 1e-15 * a:
                break
        return a
    lo = 0.0
    hi = 1.0 / e
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid <= 0.0 or mid >= 1.0 / e:
            break
        g = math.log1p(mid) - math.log1p(-e * mid) - (1.0 + e) * mid
        if g > 0.0:
            hi = mid
        else:
            lo = mid
        if hi - lo <= 1e-15 * hi:
            break
    return 0.5 * (lo + hi)


@kernel
def hysteresis_lambda(model, alpha, kbar, v0):
    """Hysteresis damping factor ``lambda`` of the Hertz-type model ``model`` (docs/model.md §7).

    ``alpha`` is ``alpha_c`` (s/m), ``kbar`` the Hertz stiffness (N/m^n), ``v0`` the onset
    approach speed (m/s). Zhang-Sharf solves its ``lambda`` so that ``e = 1 - alpha v0``
    exactly; it tends to Hunt-Crossley's ``3/2 alpha kbar`` as ``v0 -> 0``.
    """
    if model == HUNT_CROSSLEY:
        return 1.5 * alpha * kbar
    if model == HERBERT_MCWHANNEL:
        av = alpha * v0
        return 1.5 * alpha * kbar / (1.0 - av + av * av)
    if model == LEE_WANG:
        return 0.75 * alpha * kbar
    if model == LANKARANI_NIKRAVESH:
        return 1.5 * alpha * kbar * (1.0 - 0.5 * alpha * v0)
    if model == ZHANG_SHARF:
        if alpha * v0 <= 0.0:
            return 1.5 * alpha * kbar
        a = zhang_sharf_root(1.0 - alpha * v0)
        return a * kbar / v0
    return 0.0


@kernel
def normal_force(model, delta, delta_dot, kbar, lam, n, k_lin, c_lin):
    """Normal contact force for penetration ``delta > 0`` and its rate ``delta_dot``.

    Linear (Eq. 10): ``F = k_c delta + c delta_dot`` (not clamped: it may pull).
    Hertz-type (Eq. 11): ``F = max(0, kbar delta^n + lambda delta^n delta_dot)``.

    Returns
    -------
    force : float
        F_n, N (acts along the outward normal on the node).
    elastic_force : float
        The conservative part (``k_c delta`` or ``kbar delta^n``), N.
    elastic_energy : float
        Its potential (``k_c delta^2 / 2`` or ``kbar delta^(n+1) / (n+1)``), J.
    """
    if model == LINEAR:
        fel = k_lin * delta
        return fel + c_lin * delta_dot, fel, 0.5 * fel * delta
    dn = delta ** n
    fel = kbar * dn
    f = fel + lam * dn * delta_dot
    if f < 0.0:
        f = 0.0
    return f, fel, fel * delta / (n + 1.0)


@kernel
def friction_mu(vt, mu_s, mu_k, v_d):
    """Eq. 24: ``mu_k`` when ``|v_t| > v_d``, else ``mu_s``."""
    return mu_k if vt > v_d else mu_s


@kernel(inline="always")
def tangential_law(model, radius, delta, gstar, kb, cb):
    """``(k_t, c_t)`` of the friction model ``model`` for a node of ``radius`` at penetration
    ``delta``: Johnson's ``k_t = 8 sqrt(R delta) G*`` undamped, the undamped bristle's
    ``k_b``, or the damped bristle's ``k_b, c_b`` (docs/model.md §8)."""
    if model == JOHNSON:
        return 8.0 * math.sqrt(radius * delta) * gstar, 0.0
    if model == BRISTLE_UNDAMPED:
        return kb, 0.0
    return kb, cb


@kernel
def bristle_force(sx, sy, sz, vx, vy, vz, fn, mu_s, mu_k, v_d, k, c):
    """Bristle friction (Eqs. 21-27) for bristle deflection ``s`` and tangential velocity
    ``v_t``, both in the tangent plane.

    Sticking when the trial force ``F = -k s - c v_t`` is inside the bound, ``|F| < mu F_n``:
    then ``F_t = F`` and ``s_dot = v_t``. Otherwise slipping: ``F_t = -mu F_n v_t/|v_t|`` and
    ``s_dot = 0`` (the deflection is reset to ``s_max v_t/|v_t|`` between steps). The bound is
    taken ``STICK_MARGIN`` inside so that a bristle reset to exactly ``s_max`` slips (Eq. 22
    integrates ``s`` only while ``|s| < s_max``) whatever the rounding of the reset.
    ``c = 0`` gives the undamped bristle; Johnson's model passes its ``k_t(delta)``.

    Returns ``(Ftx, Fty, Ftz, sdx, sdy, sdz, slipping, mu)``.
    """
    vt = math.sqrt(vx * vx + vy * vy + vz * vz)
    mu = friction_mu(vt, mu_s, mu_k, v_d)
    bound = mu * fn
    fx = -k * sx - c * vx
    fy = -k * sy - c * vy
    fz = -k * sz - c * vz
    inner = bound * (1.0 - STICK_MARGIN)
    if fx * fx + fy * fy + fz * fz < inner * inner:
        return fx, fy, fz, vx, vy, vz, False, mu
    if vt > 0.0:
        g = -bound / vt
        return g * vx, g * vy, g * vz, 0.0, 0.0, 0.0, True, mu
    # no sliding velocity but the spring exceeds the bound: saturate along the spring force
    fm = math.sqrt(fx * fx + fy * fy + fz * fz)
    if fm == 0.0:  # no bristle force and no bound (F_n = 0): nothing to stick or slip
        return 0.0, 0.0, 0.0, vx, vy, vz, False, mu
    g = bound / fm
    return g * fx, g * fy, g * fz, 0.0, 0.0, 0.0, True, mu
