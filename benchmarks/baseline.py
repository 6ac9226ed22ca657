"""A straightforward baseline: the thread model of docs/model.md §4 (Eq. 3) in vectorised numpy,
under
``scipy.integrate.solve_ivp`` (RK45, ``rtol = atol = 1e-6``, scipy's RMS norm).

Tension-only spring-dashpot threads and nothing else: no contact, no gravity, no applied
forces, no energy accumulators. It is built from the same :class:`tethernet.model.system.Model`
(net topology, stiffnesses, rest lengths, node masses, ``beta`` and the initial state), so on
the deployment it integrates the same ODE as tethernet.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.integrate import solve_ivp


def thread_rhs(model):
    """``f(t, y)`` for ``y = [positions (3n), velocities (3n)]``, numpy only."""
    net = model.net
    n = net.node_count
    i, j = net.thread_i, net.thread_j
    l0 = net.thread_rest_length
    k = net.thread_stiffness
    beta = float(model.system.beta)
    inv_m = 1.0 / net.node_mass[:, None]

    def f(t, y):
        pos = y[: 3 * n].reshape(n, 3)
        vel = y[3 * n:].reshape(n, 3)
        d = pos[j] - pos[i]
        length = np.sqrt(np.einsum("pc,pc->p", d, d))
        e = d / length[:, None]
        v_r = np.einsum("pc,pc->p", vel[j] - vel[i], e)
        tension = k * (length - l0) + beta * k * v_r
        tension[(length <= l0) | (tension <= 0.0)] = 0.0
        f_thread = tension[:, None] * e
        force = np.zeros((n, 3))
        np.add.at(force, i, f_thread)
        np.add.at(force, j, -f_thread)
        return np.concatenate([y[3 * n:], (force * inv_m).ravel()])

    return f


def run_baseline(model, duration: float, rtol: float = 1e-6, atol: float = 1e-6) -> dict:
    """Integrate the threads alone over ``[0, duration]``; returns the final positions
    ``(n, 3)``, the wall time and scipy's counters."""
    n = model.node_count
    y0 = np.array(model.y0[: 6 * n], dtype=float)
    f = thread_rhs(model)
    t0 = time.perf_counter()
    # no t_eval: sol.t holds every accepted step (a few thousand states, a few MB)
    sol = solve_ivp(f, (0.0, duration), y0, method="RK45", rtol=rtol, atol=atol)
    wall = time.perf_counter() - t0
    if sol.status != 0:
        raise RuntimeError(f"baseline failed: {sol.message}")
    accepted = len(sol.t) - 1
    # RK45 spends 2 evaluations starting (f0 and the initial-step guess) and 6 per attempt
    attempts = (sol.nfev - 2) // 6
    return {"final_position": sol.y[: 3 * n, -1].reshape(n, 3), "wall_time_s": wall,
            "simulated_time_s": float(sol.t[-1]), "steps_accepted": accepted,
            "steps_rejected": attempts - accepted, "rhs_evaluations": int(sol.nfev)}
