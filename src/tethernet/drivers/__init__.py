"""The drivers of a run, one per ``integrator.method``, in a registry (:data:`DRIVERS`).

A driver takes an assembled model and the path of its results file and runs it to the end:
``driver(model, path, progress, raise_on_failure, compile_progress) -> Results``.

* compiled.py -- dopri5, dopri5-rkc, semi-implicit: the compiled steppers
  (``kernels/steppers``), paused every ``PAUSE_INTERVAL_S`` to write and heed signals;
* scipy_rk45.py -- scipy: the compiled right-hand side under scipy's RK45 (no contact);
* buffers.py, output.py -- what both share: the run's buffers, the results writer, the
  summary and the failure messages.
"""

from __future__ import annotations

import importlib
from typing import Callable

# method -> (module, function)
DRIVERS: dict[str, tuple[str, str]] = {
    "dopri5": ("compiled", "run_compiled"),
    "dopri5-rkc": ("compiled", "run_compiled"),
    "semi-implicit": ("compiled", "run_compiled"),
    "imex": ("compiled", "run_compiled"),
    "scipy": ("scipy_rk45", "run_scipy"),
}


def driver(method: str) -> Callable:
    """The driver of ``method`` (imported on first use: scipy's only where it runs)."""
    if method not in DRIVERS:
        raise ValueError(f"integrator.method = {method!r}: one of {', '.join(DRIVERS)}")
    module, name = DRIVERS[method]
    return getattr(importlib.import_module(f"{__name__}.{module}"), name)
