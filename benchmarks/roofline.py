"""How close one right-hand side of the 81 x 81 net comes to the machine's limits: memory
bandwidth and one core's floating-point rate.

    python benchmarks/roofline.py [--scenario capture-large] [--repeat 5]

Measures, in this process, on one core:

* the memory bandwidth of a STREAM triad ``a = b + s c`` over 3 x 64 MiB (24 bytes moved per
  element, as STREAM counts them), best of ``--repeat``;
* one core's floating-point rate on 8 independent chains of ``x = x * a + b`` (fused where
  the CPU has FMA: 2 flops each), best of ``--repeat``;
* one right-hand side of the scenario's net (``integrator.parallel`` off, compiled, its
  contact candidates found once), at a state where every thread is taut (the fully deployed
  net stretched by 0.1 %, so that every thread does its whole law), best of ``--repeat``.

Its traffic is counted as the arrays one evaluation must read or write once (the state and
its rate, the node forces zeroed and read back, the threads' index, rest-length, stiffness
and tension arrays, the node masses), its arithmetic as the threads' law (36 additions and
multiplications, 3 divisions and a square root per taut thread, ``kernels/threads.py``) and
the nodes' accelerations (a division and 3 multiplications each). The contact checks are not
counted, so the flop rate is a lower bound. The fractions say which limit a step is near.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from numba import njit

import tethernet
from tethernet.model.system import assemble

from scaling import rhs_cost  # benchmarks/scaling.py

THREAD_FLOPS = 40   # per taut thread: 36 + 3 divisions + 1 square root
NODE_FLOPS = 4      # per node: 1 / m and 3 multiplications


@njit(cache=False)
def _triad(a, b, c, s):
    for k in range(a.shape[0]):
        a[k] = b[k] + s * c[k]


@njit(cache=False, fastmath=True)
def _chains(n, a, b):
    x0 = x1 = x2 = x3 = x4 = x5 = x6 = x7 = 1.0
    for _ in range(n):
        x0 = x0 * a + b
        x1 = x1 * a + b
        x2 = x2 * a + b
        x3 = x3 * a + b
        x4 = x4 * a + b
        x5 = x5 * a + b
        x6 = x6 * a + b
        x7 = x7 * a + b
    return x0 + x1 + x2 + x3 + x4 + x5 + x6 + x7


def best(f, repeat: int) -> float:
    """The least of ``repeat`` wall times of ``f()``, s."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


def bandwidth(repeat: int) -> float:
    """STREAM triad bandwidth of one core, bytes/s."""
    n = 64 * 2 ** 20 // 8
    a, b, c = np.zeros(n), np.ones(n), np.full(n, 2.0)
    _triad(a, b, c, 3.0)
    return 24.0 * n / best(lambda: _triad(a, b, c, 3.0), repeat)


def flop_rate(repeat: int) -> float:
    """One core's rate on 8 independent multiply-add chains, flops/s."""
    n = 20_000_000
    _chains(10, 0.999999, 1e-7)
    return 16.0 * n / best(lambda: _chains(n, 0.999999, 1e-7), repeat)


def taut_model(scenario: str):
    """The scenario's model, serial, with every thread taut: the fully deployed net (fold 1)
    stretched by 0.1 % about its centre, at rest."""
    s = tethernet.load_scenario(scenario, {"initial.fold": 1.0, "integrator.parallel": False,
                                           "initial.corner_mass_velocity": [0.0, 0.0, 0.0]})
    model = assemble(s)
    y = model.y0.copy()
    n = model.node_count
    pos = y[: 3 * n].reshape(n, 3)
    pos -= pos.mean(axis=0)
    pos *= 1.001
    pos += model.y0[: 3 * n].reshape(n, 3).mean(axis=0)
    return model, y


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scenario", default="capture-large")
    p.add_argument("--repeat", type=int, default=5)
    a = p.parse_args()
    bw = bandwidth(a.repeat)
    peak = flop_rate(a.repeat)
    model, y = taut_model(a.scenario)
    n, threads = model.node_count, model.net.thread_count
    seconds = min(rhs_cost(model, y) for _ in range(a.repeat))
    moved = (2 * 8 * y.size            # the state read, its rate written
             + 2 * 8 * 3 * n           # the node forces zeroed, then read back
             + threads * (4 + 4 + 8 + 8 + 8)  # i, j, rest length, stiffness; tension written
             + 8 * n)                  # the node masses
    flops = THREAD_FLOPS * threads + NODE_FLOPS * n
    print(f"{a.scenario}: {n} nodes, {threads} threads, state {y.size} doubles")
    print(f"machine (one core): triad {bw / 1e9:.2f} GB/s, multiply-add chains "
          f"{peak / 1e9:.2f} GFLOP/s")
    print(f"one right-hand side, every thread taut: {seconds * 1e6:.1f} us "
          f"({seconds * 1e9 / n:.1f} ns per node)")
    print(f"  traffic {moved / 1e6:.2f} MB: {moved / seconds / 1e9:.2f} GB/s, "
          f"{100 * moved / seconds / bw:.1f} % of the triad's")
    print(f"  arithmetic {flops / 1e6:.2f} Mflop: {flops / seconds / 1e9:.2f} GFLOP/s, "
          f"{100 * flops / seconds / peak:.1f} % of the chains'")


if __name__ == "__main__":
    main()
